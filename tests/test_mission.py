"""The whole mission: locate, plan and drive from a bundled stereo pair (and `pointloc run`)."""
import json
import subprocess
import sys

import numpy as np
import pytest

from pointloc import datasets
from pointloc.mission import run_mission
from pointloc.robot import FloorFrame, load_floor


@pytest.fixture(scope="module")
def trial():
    return datasets.load("pointing-30")[1]


def test_bundled_rig_files_carry_the_floor(trial):
    plane = load_floor(trial.path / "rig.json").plane_up
    np.testing.assert_allclose(plane, trial.truth["floor"], atol=1e-12)
    # the floor is 1.45 m below the rig, normal up (toward the camera's -y)
    assert plane[1] < -0.9 and plane[3] == pytest.approx(1.45, abs=0.05)


def test_mission_reaches_the_true_goal(trial):
    m = run_mission(trial.left, trial.right, trial.rig, trial.truth["floor"], seed=3)
    assert m.status == "ok"
    true_c = np.asarray(trial.truth["target_position_m"])
    assert np.linalg.norm(np.asarray(m.located.target["position_m"]) - true_c) < 0.03
    frame = FloorFrame.from_plane(trial.truth["floor"])
    true_xz = frame.floor_xz(true_c[None])[0]
    assert m.execution.arrival_error_to(true_xz) < 0.05
    assert m.plan.clearance_m >= m.plan.car.radius_m + 0.02
    d = m.to_dict()
    assert {"steps", "goal_m", "final_pose", "arrival_error_m", "timing_ms"} <= set(d)
    for s in d["steps"]:
        assert {"turn_deg", "drive_m"} <= set(s)


def test_straight_drive_baseline_stops_short_of_an_off_axis_target(trial):
    m = run_mission(trial.left, trial.right, trial.rig, trial.truth["floor"], straight=True, seed=3)
    frame = FloorFrame.from_plane(trial.truth["floor"])
    true_xz = frame.floor_xz(np.asarray(trial.truth["target_position_m"])[None])[0]
    # the report's robot "simply proceeds forward": with the target 0.47 m to the side it misses
    assert m.plan.method == "straight"
    assert m.execution.arrival_error_to(true_xz) > 0.2


def _run(*args):
    return subprocess.run([sys.executable, "-m", "pointloc", "run", *args], capture_output=True, text=True, timeout=300)


def test_cli_run_json_and_errors(trial, tmp_path):
    p = trial.path
    left = next(p.glob("left.*"))
    right = next(p.glob("right.*"))
    r = _run("--left", str(left), "--right", str(right), "--rig", str(p / "rig.json"), "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["status"] == "ok" and d["floor_source"] == "given"
    assert d["arrival_error_m"] < 0.05 and len(d["steps"]) >= 1
    # a rig without a floor entry, and an unreadable image: one line, exit 2
    rig = json.loads((p / "rig.json").read_text())
    rig.pop("floor")
    (tmp_path / "rig.json").write_text(json.dumps(rig))
    r = _run("--left", str(left), "--right", str(right), "--rig", str(tmp_path / "rig.json"))
    assert r.returncode == 2 and "rig.json: no floor plane found" in r.stderr and "Traceback" not in r.stderr
    (tmp_path / "bad.png").write_bytes(b"nope")
    r = _run("--left", str(tmp_path / "bad.png"), "--right", str(right), "--rig", str(p / "rig.json"))
    assert r.returncode == 2 and "bad.png" in r.stderr and "Traceback" not in r.stderr
