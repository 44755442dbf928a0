"""``bash scripts/run.sh lab`` runs ``tools/lab.py``; its ``--check`` starts JupyterLab on a free
localhost port without a browser, waits for ``/lab`` and the notebook listing, and stops it."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent


def test_lab_answers_and_lists_the_notebooks() -> None:
    out = subprocess.run([sys.executable, str(REPO / "tools" / "lab.py"), "--check"],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    n = len(list((REPO / "notebooks").glob("*.ipynb")))
    assert "answered 200" in out.stdout and f"{n} notebooks listed" in out.stdout

