"""The `pointloc` command: help, version, data list, demo, and error handling."""
import json
import subprocess
import sys

import pytest

from pointloc import __version__
from pointloc.cli import main


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "pointloc", *args], capture_output=True, text=True, timeout=300)


def test_help_and_version(capsys):
    assert main([]) == 0
    assert "COMMAND" in capsys.readouterr().out
    with pytest.raises(SystemExit) as e:
        main(["--version"])
    assert e.value.code == 0
    assert capsys.readouterr().out.strip() == f"pointloc {__version__}"


def test_data_list_shows_location_and_licence():
    r = run("data", "list", "--json")
    assert r.returncode == 0, r.stderr
    rows = {d["name"]: d for d in json.loads(r.stdout)}
    assert rows["motorcycle"]["available"] and "scikit-image" in rows["motorcycle"]["location"]
    assert rows["astronaut"]["licence"].startswith("public domain")
    assert {"pointing-30", "people-d435", "opencv-stereo-chessboard"} <= set(rows)
    txt = run("data", "list")
    assert txt.returncode == 0 and "licence:" in txt.stdout


def test_errors_are_one_line_exit_2_no_traceback():
    r = run("data", "verify", "no-such-set")
    assert r.returncode == 2
    assert r.stderr.strip() == "pointloc data: error: unknown dataset 'no-such-set'; known: " + r.stderr.split("known: ")[1].strip()
    assert "Traceback" not in r.stderr
    r = run("data", "build", "pointing")
    assert r.returncode == 2 and "--out is required" in r.stderr and "Traceback" not in r.stderr
    r = run("no-such-command")
    assert r.returncode == 2


def test_demo_writes_figures_and_summary(tmp_path):
    r = run("demo", "--out", str(tmp_path / "out"), "--json")
    assert r.returncode == 0, r.stderr
    res = json.loads(r.stdout)
    assert res["figures"], "the demo wrote no figure"
    for f in res["figures"]:
        with open(f, "rb") as fh:
            assert fh.read(8) == b"\x89PNG\r\n\x1a\n"
    assert "motorcycle depth range (m)" in res["results"]
    # frames 30-32 of people-d435: five people to find (one more hidden), all found, nothing else
    assert res["results"]["people found / to find (3 frames)"] == ", ".join(["5/5 (0 false)"] * 3)
    assert not list((tmp_path / "out").glob(".*tmp*")), "a temporary file was left behind"
