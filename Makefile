# Shortcuts for scripts/run.sh, which README's two commands call directly (no make needed).
.PHONY: install demo test docs bench data clean
install:
	bash scripts/run.sh install
demo:
	bash scripts/run.sh demo
test:
	bash scripts/run.sh test
docs:
	bash scripts/run.sh docs
bench: install
	.venv/bin/pointloc bench
data: install
	.venv/bin/pointloc data build
clean:
	rm -rf .venv site pointloc-demo
