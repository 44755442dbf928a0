#!/usr/bin/env bash
# pointloc's set-up and jobs, needing nothing but bash and (as root or with sudo) apt-get:
#   bash scripts/run.sh demo    install what is missing, then `pointloc demo` on the bundled data
#   bash scripts/run.sh test    install what is missing, then the tests, the notebooks (nbval)
#                               and the strict docs build
#   bash scripts/run.sh install only the set-up
#   bash scripts/run.sh docs    build the site into ./site
#   bash scripts/run.sh lab     install what is missing, then JupyterLab on notebooks/ (tools/lab.py;
#                               extra arguments go to it, e.g. --no-browser --port 8890, or --check)
# The set-up: the Debian packages open3d and offscreen VTK need (scripts/setup-system.sh), then
# a virtual environment in .venv (or $VENV) with the package and its extras, re-done whenever
# pyproject.toml changes.
set -euo pipefail
cd "$(dirname "$0")/.."
VENV="${VENV:-.venv}"
PY="$VENV/bin/python"
STAMP="$VENV/.pointloc-installed"
export PYVISTA_OFF_SCREEN=true VTK_DEFAULT_OPENGL_WINDOW=vtkEGLRenderWindow NO_MKDOCS_2_WARNING=1

install() {
    if [ -f "$STAMP" ] && [ "$STAMP" -nt pyproject.toml ] && [ "$STAMP" -nt scripts/setup-system.sh ]; then
        return 0
    fi
    bash scripts/setup-system.sh
    [ -x "$PY" ] || python3 -m venv "$VENV"
    "$PY" -m pip install -q --disable-pip-version-check -e ".[test,docs,devices,notebooks]"
    touch "$STAMP"
}

case "${1:-}" in
    install) install ;;
    demo) install; "$VENV/bin/pointloc" demo "${@:2}" ;;
    test)
        install
        "$PY" -m pytest tests notebooks --nbval --nbval-current-env \
            --nbval-sanitize-with notebooks/sanitize.cfg --nbval-cell-timeout=900 -p no:cacheprovider -q
        "$VENV/bin/mkdocs" build --strict --quiet --site-dir "$VENV/site"
        ;;
    docs) install; "$VENV/bin/mkdocs" build --strict --site-dir site ;;
    lab) install; exec "$PY" tools/lab.py "${@:2}" ;;
    *) echo "usage: bash scripts/run.sh install|demo|test|docs|lab" >&2; exit 2 ;;
esac
