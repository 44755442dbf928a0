"""JupyterLab on pointloc's notebooks (``bash scripts/run.sh lab``), and its headless check.

Usage::

    python tools/lab.py [JUPYTER-LAB-ARGS...]   # JupyterLab rooted at notebooks/, interactive views on
    python tools/lab.py --check                 # start it on a free localhost port without a browser,
                                                # wait for /lab and the notebook listing, stop it

The server's kernels get ``POINTLOC_INTERACTIVE=1``: :func:`pointloc.viz.setup_notebook` then
keeps pyvista's interactive (trame) backend and :mod:`pointloc.viz.interactive` shows sliders
and 3D views; without it (nbval, ``nbconvert --execute``, the docs) they fall back to static
output.
"""
from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
NOTEBOOKS = REPO / "notebooks"


def lab_command(extra: list[str]) -> list[str]:
    """The ``jupyter lab`` command line: this Python's JupyterLab rooted at ``notebooks/``
    (``--allow-root`` when run as root, as in containers and CI)."""
    root = ["--allow-root"] if hasattr(os, "geteuid") and os.geteuid() == 0 else []
    return [sys.executable, "-m", "jupyterlab", f"--ServerApp.root_dir={NOTEBOOKS}", *root, *extra]


def lab_env() -> dict[str, str]:
    env = dict(os.environ, POINTLOC_INTERACTIVE="1")
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(REPO), env.get("PYTHONPATH", "")) if p)
    return env


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _get(url: str) -> tuple[int, bytes]:
    try:
        with urllib.request.urlopen(url, timeout=5) as r:
            return r.status, r.read()
    except urllib.error.HTTPError as e:
        return e.code, b""
    except (urllib.error.URLError, ConnectionError, TimeoutError, OSError):
        return 0, b""


def check(timeout_s: float = 120.0) -> int:
    """Start JupyterLab headless on a free port, poll ``/lab`` and ``/api/contents``, stop it.

    Returns 0 when ``/lab`` answered 200 and the listing holds the notebooks, else 1.
    """
    port, token = _free_port(), os.urandom(12).hex()
    cmd = lab_command(["--no-browser", "--ServerApp.ip=127.0.0.1", f"--ServerApp.port={port}",
                       f"--IdentityProvider.token={token}", "--ServerApp.open_browser=False"])
    base = f"http://127.0.0.1:{port}"
    proc = subprocess.Popen(cmd, env=lab_env(), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    t0 = time.monotonic()
    status, names = 0, []
    try:
        while time.monotonic() - t0 < timeout_s and proc.poll() is None:
            status, _ = _get(f"{base}/lab?token={token}")
            if status == 200:
                code, body = _get(f"{base}/api/contents?token={token}")
                if code == 200:
                    names = sorted(c["name"] for c in json.loads(body)["content"] if c["name"].endswith(".ipynb"))
                break
            time.sleep(0.5)
    finally:
        proc.terminate()
        try:
            _, err = proc.communicate(timeout=30)
        except subprocess.TimeoutExpired:
            proc.kill()
            _, err = proc.communicate()
    took = time.monotonic() - t0
    if status != 200 or not names:
        print(f"lab check: {base}/lab answered {status or 'nothing'} after {took:.1f} s; "
              f"server said: {(err or '').strip().splitlines()[-1:]}", file=sys.stderr)
        return 1
    print(f"lab check: {base}/lab answered 200 after {took:.1f} s; {len(names)} notebooks listed "
          f"({names[0]} ... {names[-1]}); server stopped")
    return 0


def main(argv: list[str]) -> int:
    if argv[:1] == ["--check"]:
        return check()
    os.execve(sys.executable, lab_command(argv), lab_env())
    return 0  # pragma: no cover


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
