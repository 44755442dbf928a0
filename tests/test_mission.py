"""The whole mission: locate, plan and drive from a bundled stereo pair (and `pointloc run`)."""
import json
import subprocess
import sys

import numpy as np
import pytest

from pointloc import datasets
from pointloc.mission import evaluate_scene_map, run_mission, true_floor_map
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


# --- the obstacle map from the images, against the true obstacles ---------------------------
# Trials 6, 9 and 21 are those whose courses cut a true stand when the map held only the person
# and the located target; 5, 8, 24 and 27 have two stands each (8 and 27 with the target on a
# stand next to another one; 24 with a dark table top).
MAP_TRIALS = (5, 6, 8, 9, 21, 24, 27)


@pytest.fixture(scope="module")
def mapped():
    """Every pointing-30 trial run end to end from its images: {trial: (sample, mission)}."""
    samples = datasets.load("pointing-30")
    return {i: (s, run_mission(s.left, s.right, s.rig, s.truth["floor"], seed=i)) for i, s in enumerate(samples)}


def test_issue_bars_end_to_end_over_pointing_30(mapped):
    """Issue 7's bars over all 30 trials, from the images: the car stops within 5 cm of the true
    goal (the true target less the stand-off, on the car's final heading) in at least 90 % of the
    trials, and every course keeps the car's radius plus 2 cm from every true obstacle."""
    arrived, clear = [], []
    for s, m in mapped.values():
        assert m.status == "ok"
        _, target_xz, truth_map = true_floor_map(s.truth)
        arrived.append(m.execution.arrival_error_to(target_xz, along="heading") <= 0.05)
        clear.append(truth_map.path_distance(m.plan.waypoints) >= m.plan.car.radius_m + 0.02)
    assert len(arrived) == 30
    assert sum(arrived) >= 27, f"{sum(arrived)} of 30 within 5 cm of the true goal"
    assert all(clear), [i for i, c in enumerate(clear) if not c]


def test_true_floor_map_adds_the_four_table_legs(trial):
    _, _, no_legs = true_floor_map(trial.truth, table_legs=False)
    frame, target_xz, full = true_floor_map(trial.truth)
    legs = full.circles[len(no_legs.circles):]
    assert len(legs) == 4
    np.testing.assert_allclose(legs[:, 2], np.hypot(0.04, 0.04) / 2)
    # the legs stand at the corners of a table in front of the person, beyond the cameras' feet
    person = frame.floor_xz(np.asarray(trial.truth["person"]["floor_position_m"])[None])[0]
    assert np.all(legs[:, 1] > 1.3) and legs[:, 1].max() < person[1]


@pytest.mark.parametrize("i", MAP_TRIALS)
def test_courses_keep_radius_plus_2cm_from_every_true_obstacle(mapped, i):
    s, m = mapped[i]
    assert m.status == "ok" and m.scene_map is not None
    _, _, truth_map = true_floor_map(s.truth)  # stands, person, table legs: unknown to the robot
    assert truth_map.path_distance(m.plan.waypoints) >= m.plan.car.radius_m + 0.02


# (not 21: its blue mug's stand stands right behind the white mug's and is hidden from both
# cameras; the course keeps its clearance all the same, test above)
@pytest.mark.parametrize("i", (5, 6, 8, 9, 24, 27))
def test_the_map_holds_every_stand_and_the_person(mapped, i):
    s, m = mapped[i]
    rows = evaluate_scene_map(m.floor_map, s.truth, target_xz=m.plan.target_xz)
    needed = [r for r in rows if r["kind"] in ("object", "person")]
    assert needed and all(r["found"] for r in needed), needed
    # a stand the map holds is within 16 cm of a circle centre (one circle per stand-sized piece)
    assert max(r["error_m"] for r in needed if r["kind"] == "object") < 0.16


@pytest.mark.parametrize("i", MAP_TRIALS)
def test_planning_and_drive_reach_the_located_goal(mapped, i):
    _, m = mapped[i]
    # the car stops within 5 cm of the goal of the located target (its own share of the error)
    assert m.plan.method in ("direct", "astar")
    assert m.execution.arrival_error_to(m.plan.target_xz) < 0.05
    assert m.execution.arrival_error_to(m.plan.target_xz, along="heading") < 0.05  # and faces it


@pytest.mark.parametrize("i", (5, 6, 8, 24))
def test_end_to_end_arrival_at_the_true_goal_where_the_target_is_located_well(mapped, i):
    s, m = mapped[i]
    frame, target_xz, _ = true_floor_map(s.truth, table_legs=False)
    assert np.hypot(*(m.plan.target_xz - target_xz)) < 0.05
    assert m.execution.arrival_error_to(target_xz) < 0.05
    assert m.execution.arrival_error_to(target_xz, along="heading") < 0.05


@pytest.mark.parametrize("i", (5, 9, 24))
def test_table_top_is_found_and_what_rests_on_it_is_no_obstacle(mapped, i):
    s, m = mapped[i]
    (table,) = m.scene_map.tables
    assert 0.86 - 0.02 <= table.height_m <= 0.92 + 0.02  # the studio's counter-height tables
    frame = FloorFrame.from_plane(s.truth["floor"])
    on_table = [o for o in s.truth["objects"] if o["support"] == "table"]
    xz = frame.floor_xz(np.array([o["position_m"] for o in on_table]))
    assert np.mean(table.contains(xz, 0.05)) >= 0.5  # the top's rectangle (a part may be hidden)
    # the car passes under the top: nothing resting on it is inside a footprint (legs aside)
    circles = np.array([[*f.xz, f.radius_m] for f in m.scene_map.footprints if f.source != "leg"])
    for p in xz:
        assert np.all(np.hypot(*(circles[:, :2] - p).T) > circles[:, 2] - 0.02)


def test_scene_map_of_blank_images_is_empty_and_bad_target_is_an_input_error(trial):
    from pointloc.errors import InputError
    from pointloc.robot import map_scene

    frame = FloorFrame.from_plane(trial.truth["floor"])
    blank = np.zeros_like(trial.left)
    sm = map_scene(blank, blank, trial.rig, frame)
    assert sm.floor_map.empty and sm.footprints == [] and sm.tables == []
    with pytest.raises(InputError, match="target_m"):
        map_scene(trial.left, trial.right, trial.rig, frame, target_m=[np.nan, 0.0, 1.0])
