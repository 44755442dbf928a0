# pointloc: the two commands of README's quick start are `make demo` and `make test`.
# Both install what is missing first (Debian packages, then a virtual environment in .venv).
VENV    ?= .venv
PYTHON  ?= python3
PY      := $(VENV)/bin/python
STAMP   := $(VENV)/.pointloc-installed
export PYVISTA_OFF_SCREEN := true
export VTK_DEFAULT_OPENGL_WINDOW := vtkEGLRenderWindow
export NO_MKDOCS_2_WARNING := 1

PYTEST_ARGS := tests notebooks --nbval --nbval-current-env \
	--nbval-sanitize-with notebooks/sanitize.cfg --nbval-cell-timeout=900 \
	-p no:cacheprovider -q

.PHONY: install demo test docs bench data clean

install: $(STAMP)

$(STAMP): pyproject.toml scripts/setup-system.sh
	bash scripts/setup-system.sh
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --disable-pip-version-check -e ".[test,docs,devices]"
	touch $(STAMP)

demo: install
	$(VENV)/bin/pointloc demo

test: install
	$(PY) -m pytest $(PYTEST_ARGS)
	$(VENV)/bin/mkdocs build --strict --quiet --site-dir $(VENV)/site

docs: install
	$(VENV)/bin/mkdocs build --strict --site-dir site

bench: install
	$(VENV)/bin/pointloc bench

data: install
	$(VENV)/bin/pointloc data build

clean:
	rm -rf $(VENV) site pointloc-demo
