"""Chapter 7: the NXT car's kinematics, the floor frame, obstacle maps, the planner, the simulator
and `pointloc drive`."""
import json
import math

import numpy as np
import pytest

from pointloc.cli import main
from pointloc.errors import DataFileError, DegenerateError, InputError
from pointloc.robot import (
    FloorFrame,
    FloorMap,
    NxtCar,
    Pose2D,
    SimRobot,
    example_layout,
    integrate_wheels,
    load_floor,
    load_obstacles,
    obstacles_from_points,
    plan_course,
    plan_from_scene,
    plan_straight,
    plane_from_dict,
    save_obstacles,
    segment_point_distance,
    wrap_angle,
)
from pointloc.transforms import look_at

CAR = NxtCar()
# Whole encoder degrees: one motor degree more on one wheel turns the car by
# pi * 0.056 / 360 / 0.12 rad = 0.23 deg, i.e. 5 mm sideways (half a step with an arc) at 2.6 m.
RESOLUTION_M = 3e-3
QUIET = dict(slip=0.0, slip_sd=0.0, motor_noise_deg=0.0, speed_sd=0.0, track_noise_deg=0.0)


# --- car and kinematics -------------------------------------------------------------------

def test_motor_degrees_of_a_wheel_turn_and_a_spin():
    # one wheel circumference (pi * 56 mm) is one motor turn
    assert CAR.drive_motor_deg(math.pi * 0.056) == pytest.approx((360.0, 360.0))
    # a full spin rolls each wheel around the track circle (pi * 0.12 m): 0.12 / 0.056 turns
    left, right = CAR.turn_motor_deg(2 * math.pi)
    assert right == pytest.approx(360.0 * 0.12 / 0.056) and left == pytest.approx(-right)
    ds, dth = CAR.motion_from_motor_deg(left, right)
    assert ds == pytest.approx(0.0) and dth == pytest.approx(2 * math.pi)
    geared = NxtCar(gear_ratio=3.0)
    assert geared.drive_motor_deg(math.pi * 0.056)[0] == pytest.approx(1080.0)


def test_integrate_wheels_quarter_circle():
    R, w = 0.5, CAR.track_width_m
    p = integrate_wheels(Pose2D(), (R - w / 2) * math.pi / 2, (R + w / 2) * math.pi / 2, w)
    assert (p.x, p.z) == pytest.approx((-R, R), abs=1e-12)  # a left turn from facing +Z
    assert p.heading == pytest.approx(wrap_angle(math.pi), abs=1e-12)
    s = integrate_wheels(Pose2D.from_deg(1.0, 2.0, 0.0), 0.3, 0.3, w)
    assert (s.x, s.z, s.heading) == pytest.approx((1.3, 2.0, 0.0))


def test_pose_robot2floor_and_validation():
    T = Pose2D.from_deg(1.0, 2.0, 0.0).robot2floor()  # facing +X
    assert T.apply([0, 0, 1.0]) == pytest.approx([2.0, 0.0, 2.0])  # forward is +X
    assert T.apply([1.0, 0, 0]) == pytest.approx([1.0, 0.0, 1.0])  # the car's right is -Z
    assert Pose2D.from_dict(Pose2D.from_deg(0.1, 0.2, 33.0).to_dict()).heading_deg == pytest.approx(33.0)
    with pytest.raises(InputError):
        NxtCar(left_port="B", right_port="B")
    with pytest.raises(InputError):
        NxtCar(power=120)
    with pytest.raises(InputError):
        NxtCar.from_dict({"wheel_diameter": 0.05})
    assert NxtCar.from_dict(CAR.to_dict()) == CAR


# --- floor frame ---------------------------------------------------------------------------

def _studio_camera(eye, target):
    """cam2world of a camera in a studio world (origin on the floor, y down) and its floor plane
    in the camera frame the way the studio writes it (unit normal up, d = camera height)."""
    cam2world = look_at(eye, target)
    world2cam = cam2world.inverse()
    n = world2cam.R @ np.array([0.0, -1.0, 0.0])
    d = -float(n @ world2cam.t)
    return cam2world, [*n, d]


def test_floor_frame_from_plane_matches_the_world():
    cam2world, plane = _studio_camera([0.5, -1.1, 0.0], [0.5, 0.0, 3.0])  # level yaw, tilted down
    ff = FloorFrame.from_plane(plane)
    assert ff.camera_height_m == pytest.approx(1.1)
    assert ff.pitch_deg == pytest.approx(math.degrees(math.atan2(1.1, 3.0)))
    world = np.array([[1.0, 0.0, 2.5], [0.2, -0.4, 1.0], [0.5, 0.0, 0.0]])
    cam = cam2world.inverse().apply(world)
    assert ff.floor_xz(cam) == pytest.approx(world[:, [0, 2]] - [0.5, 0.0], abs=1e-9)
    assert ff.height(cam) == pytest.approx([0.0, 0.4, 0.0], abs=1e-9)
    # the opposite sign of the plane is the same floor
    assert FloorFrame.from_plane(-np.asarray(plane)).cam2floor.allclose(ff.cam2floor)
    # back to the camera
    assert ff.to_camera(world[:, [0, 2]] - [0.5, 0.0], [0.0, 0.4, 0.0]) == pytest.approx(cam, abs=1e-9)


def test_floor_frame_of_a_yawed_rolled_camera_keeps_distances_and_heights():
    cam2world, plane = _studio_camera([0.0, -0.9, 0.0], [1.2, -0.3, 2.0])
    ff = FloorFrame.from_plane(plane)
    rng = np.random.default_rng(3)
    world = np.column_stack([rng.uniform(-1, 1, 20), -rng.uniform(0, 0.5, 20), rng.uniform(0.5, 3, 20)])
    cam = cam2world.inverse().apply(world)
    xz = ff.floor_xz(cam)
    d_floor = np.hypot(*(xz[:, None] - xz[None]).transpose(2, 0, 1))
    d_world = np.hypot(*(world[:, None][..., [0, 2]] - world[None][..., [0, 2]]).transpose(2, 0, 1))
    assert d_floor == pytest.approx(d_world, abs=1e-9)
    assert ff.height(cam) == pytest.approx(-world[:, 1], abs=1e-9)
    # forward on the floor is the optical axis's direction on the floor
    fwd = cam2world.R[:, 2][[0, 2]]
    foot = ff.floor_xz(cam2world.inverse().apply(np.array([fwd[0], 0.0, fwd[1]]) * 1.0 + [0, 0, 0]))
    assert foot[0, 0] == pytest.approx(0.0, abs=1e-9) and foot[0, 1] > 0


def test_floor_frame_from_height_tilt_and_cam2robot():
    ff = FloorFrame.from_height_tilt(1.2, pitch_deg=20.0)
    assert ff.camera_height_m == pytest.approx(1.2) and ff.pitch_deg == pytest.approx(20.0)
    # the optical axis meets the floor 1.2 / tan(20 deg) ahead
    hit = np.array([0.0, 0.0, 1.2 / math.sin(math.radians(20.0))])
    assert ff.floor_xz(hit)[0] == pytest.approx([0.0, 1.2 / math.tan(math.radians(20.0))])
    assert ff.cam2robot().apply([0.0, 0.0, 0.0]) == pytest.approx([0.0, -1.2, 0.0])
    moved = ff.cam2robot(Pose2D.from_deg(0.0, 1.0, 90.0)).apply(hit)
    assert moved == pytest.approx([0.0, 0.0, 1.2 / math.tan(math.radians(20.0)) - 1.0])
    assert plane_from_dict({"floor": list(ff.plane)}) == pytest.approx(ff.plane)
    assert FloorFrame.from_dict({"camera_height_m": 1.2, "pitch_deg": 20.0}).cam2floor.allclose(ff.cam2floor)
    with pytest.raises(DegenerateError):
        FloorFrame.from_plane([0, 0, 1.0, -1.0])  # looking straight down
    with pytest.raises(DegenerateError):
        FloorFrame.from_plane([0, 1.0, 0, 0.0])  # camera on the floor
    with pytest.raises(InputError):
        plane_from_dict({"nothing": 1})


# --- obstacle maps -------------------------------------------------------------------------

def test_load_obstacles_text_and_json(tmp_path):
    txt = tmp_path / "obs.txt"
    txt.write_text("# x z radius\n0.0 1.0 0.10\n\n0.3, 1.6, 0.08  # a box\n")
    assert load_obstacles(txt).circles == pytest.approx(np.array([[0.0, 1.0, 0.1], [0.3, 1.6, 0.08]]))
    js = tmp_path / "obs.json"
    js.write_text(json.dumps({"obstacles": [{"x": 0.1, "z": 2.0, "radius": 0.2}, [0.0, 1.0, 0.05]]}))
    assert load_obstacles(js).circles == pytest.approx(np.array([[0.1, 2.0, 0.2], [0.0, 1.0, 0.05]]))
    out = tmp_path / "again.txt"
    save_obstacles(out, load_obstacles(js))
    assert load_obstacles(out).circles == pytest.approx(load_obstacles(js).circles)
    bad = tmp_path / "bad.txt"
    bad.write_text("0 1 0.1\n0 1\n")
    with pytest.raises(DataFileError, match="line 2"):
        load_obstacles(bad)
    with pytest.raises(DataFileError):
        load_obstacles(tmp_path / "missing.txt")
    neg = tmp_path / "neg.json"
    neg.write_text("[[0, 1, -0.1]]")
    with pytest.raises(DataFileError):
        load_obstacles(neg)


def test_distances_match_brute_force():
    rng = np.random.default_rng(0)
    fmap = FloorMap(circles=[[0.0, 1.0, 0.1], [0.5, 2.0, 0.2]], points=rng.uniform(-1, 1, (50, 2)))
    q = rng.uniform(-1, 2, (40, 2))
    brute = np.minimum(
        (np.hypot(*(q[:, None] - fmap.circles[None, :, :2]).transpose(2, 0, 1)) - fmap.circles[:, 2]).min(1),
        np.hypot(*(q[:, None] - fmap.points[None]).transpose(2, 0, 1)).min(1),
    )
    assert fmap.distance(q) == pytest.approx(brute)
    a, b = np.array([-1.0, 0.0]), np.array([1.0, 3.0])
    dense = a + np.linspace(0, 1, 20001)[:, None] * (b - a)
    assert fmap.segment_distance(a, b) == pytest.approx(fmap.distance(dense).min(), abs=2e-4)
    assert segment_point_distance([0, 0], [1, 0], [[0.5, 1.0], [2.0, 0.0], [-1.0, -1.0]]) == pytest.approx(
        [1.0, 1.0, math.sqrt(2)])


def test_obstacles_from_points_keeps_what_stands_on_the_floor():
    ff = FloorFrame.from_height_tilt(1.0, pitch_deg=25.0)
    rng = np.random.default_rng(1)
    floor_pts = np.column_stack([rng.uniform(-1, 1, 4000), np.zeros(4000), rng.uniform(0.5, 3, 4000)])
    box = np.column_stack([rng.uniform(0.2, 0.4, 800), -rng.uniform(0.0, 0.3, 800), rng.uniform(1.5, 1.7, 800)])
    stray = np.array([[-0.8, -0.5, 2.5]])  # one lone stereo outlier
    floor_xyz = np.vstack([floor_pts, box, stray])
    cam = ff.floor2cam.apply(floor_xyz)
    cam = np.vstack([cam, [[np.nan, np.nan, np.nan]]])
    fmap = obstacles_from_points(cam, ff, min_height_m=0.03)
    assert len(fmap.points) > 20 and not len(fmap.circles)
    assert np.all((fmap.points[:, 0] >= 0.2 - 1e-9) & (fmap.points[:, 0] <= 0.4 + 1e-9))
    assert np.all((fmap.points[:, 1] >= 1.5 - 1e-9) & (fmap.points[:, 1] <= 1.7 + 1e-9))
    # and the planner goes round it
    plan = plan_course((0.3, 2.4), fmap, CAR, standoff_m=0.2)
    assert plan.method == "astar" and plan.clearance_m >= CAR.radius_m + 0.02


# --- planner -------------------------------------------------------------------------------

def _dense_clearance(plan, fmap):
    """Clearance sampled every millimetre along the plan (independent of segment_distance)."""
    pts = []
    for a, b in zip(plan.waypoints[:-1], plan.waypoints[1:]):
        n = max(2, int(np.hypot(*(b - a)) / 0.001))
        pts.append(a + np.linspace(0, 1, n)[:, None] * (b - a))
    return float(fmap.distance(np.vstack(pts)).min())


def test_direct_course_when_nothing_is_in_the_way():
    plan = plan_course((0.5, 2.0), FloorMap(circles=[[-0.8, 1.0, 0.1]]), CAR, standoff_m=0.3)
    assert plan.method == "direct" and len(plan.steps) == 1
    bearing = math.degrees(math.atan2(2.0, 0.5))
    assert plan.steps[0].turn_deg == pytest.approx(bearing - 90.0)
    assert plan.steps[0].drive_m == pytest.approx(math.hypot(0.5, 2.0) - 0.3)
    assert np.hypot(*(plan.goal_xz - [0.5, 2.0])) == pytest.approx(0.3)
    tl, tr = CAR.turn_motor_deg(math.radians(bearing - 90.0))
    # whole degrees within one of the exact turn on each wheel, net turn within one degree
    assert np.abs(np.subtract(plan.steps[0].turn_motor_deg, (tl, tr))).max() < 1.5
    assert abs(sum(np.abs(plan.steps[0].turn_motor_deg)) - 2 * abs(tl)) <= 1.0
    end = plan.end_pose()
    assert np.hypot(*(end.xz - plan.goal_xz)) < RESOLUTION_M
    d = plan.to_dict()
    assert {"steps", "goal_m", "waypoints_m", "clearance_m"} <= set(d)
    assert set(d["steps"][0]) == {"turn_deg", "drive_m", "turn_motor_deg", "drive_motor_deg"}
    assert set(d["steps"][0]["drive_motor_deg"]) == {"B", "C"}


def test_course_goes_round_an_obstacle_and_arrives_facing_the_target():
    fmap = FloorMap(circles=[[0.0, 1.0, 0.12]])
    plan = plan_course((0.0, 2.0), fmap, CAR, standoff_m=0.25)
    assert plan.method == "astar"
    assert plan.clearance_m >= CAR.radius_m + 0.03 - 1e-9
    assert _dense_clearance(plan, fmap) >= CAR.radius_m + 0.03 - 1e-6
    assert np.hypot(*(plan.goal_xz - [0.0, 2.0])) == pytest.approx(0.25, abs=0.03)
    end = plan.end_pose()
    bearing = math.atan2(2.0 - end.z, 0.0 - end.x)
    assert abs(math.degrees(wrap_angle(bearing - end.heading))) < 0.5
    assert np.hypot(*(end.xz - plan.goal_xz)) < RESOLUTION_M
    straight = plan_straight((0.0, 2.0), CAR, standoff_m=0.25, obstacles=fmap)
    assert straight.collides and plan.path_length_m > 1.75


def test_course_round_obstacles_ends_the_standoff_short_on_a_leg_aimed_at_the_target():
    # obstacles on the direct line and beside the stand-off point
    fmap = FloorMap(circles=[[0.0, 1.0, 0.12], [0.22, 1.55, 0.06], [-0.22, 1.55, 0.06]])
    target = np.array([0.0, 2.0])
    plan = plan_course(target, fmap, CAR, standoff_m=0.25)
    assert plan.method == "astar" and plan.clearance_m >= CAR.radius_m + 0.03 - 1e-9
    assert _dense_clearance(plan, fmap) >= CAR.radius_m + 0.03 - 1e-6
    prev, goal = plan.waypoints[-2], plan.waypoints[-1]
    assert np.hypot(*(goal - target)) == pytest.approx(0.25, abs=1e-9)
    # the last leg points at the target: goal, prev and target on one line
    u, v = goal - prev, target - prev
    assert abs(u[0] * v[1] - u[1] * v[0]) / (np.hypot(*u) * np.hypot(*v)) < 1e-9


def test_every_planned_path_keeps_the_radius_plus_2cm():
    worst, n_astar = np.inf, 0
    for seed in range(25):
        objs, ti = example_layout(seed, n_objects=6)
        fmap = FloorMap(circles=np.delete(objs, ti, axis=0))
        plan = plan_course(objs[ti, :2], fmap, CAR, standoff_m=0.25)
        n_astar += plan.method == "astar"
        worst = min(worst, _dense_clearance(plan, fmap))
        assert np.hypot(*(plan.end_pose().xz - plan.goal_xz)) < RESOLUTION_M
        assert np.hypot(*(plan.goal_xz - objs[ti, :2])) == pytest.approx(0.25, abs=0.03)
    assert worst >= CAR.radius_m + 0.02
    assert n_astar >= 3  # the layouts do put obstacles in the way


def test_no_course_and_blocked_start_are_degenerate():
    ring = [[0.6 * math.cos(a), 2.0 + 0.6 * math.sin(a), 0.2] for a in np.linspace(0, 2 * math.pi, 12, endpoint=False)]
    with pytest.raises(DegenerateError, match="no collision-free course"):
        plan_course((0.0, 2.0), FloorMap(circles=ring), CAR, standoff_m=0.1)
    with pytest.raises(DegenerateError, match="start pose"):
        plan_course((0.0, 2.0), FloorMap(circles=[[0.0, 0.15, 0.05]]), CAR)
    with pytest.raises(InputError):
        plan_course((0.0, float("nan")), None, CAR)


def test_unreachable_standoff_stops_at_the_nearest_reachable_point():
    ring = [[0.6 * math.cos(a), 2.0 + 0.6 * math.sin(a), 0.2] for a in np.linspace(0, 2 * math.pi, 12, endpoint=False)]
    fmap = FloorMap(circles=ring)
    plan = plan_course((0.0, 2.0), fmap, CAR, standoff_m=0.1, allow_nearer=True)
    assert plan.method == "astar-nearest"
    assert _dense_clearance(plan, fmap) >= CAR.radius_m + 0.03 - 1e-6
    # as near as the clearance allows: the nearest point outside the ring that keeps 0.13 m from
    # every circle, found by dense polar sampling (the grid may stop up to two cells further)
    theta, rho = np.meshgrid(np.linspace(0, 2 * math.pi, 721), np.arange(0.6, 1.2, 0.001))
    pts = np.column_stack([(rho * np.cos(theta)).ravel(), 2.0 + (rho * np.sin(theta)).ravel()])
    free = (fmap.distance(pts) >= 0.13).reshape(rho.shape)
    outer = np.array([rho[np.nonzero(~free[:, j])[0].max() + 1, j] for j in range(theta.shape[1])])
    nearest = outer.min()
    assert nearest > 0.8
    assert nearest - 2e-3 <= np.hypot(*(plan.goal_xz - [0.0, 2.0])) <= nearest + 0.04
    end = plan.end_pose()
    assert abs(math.degrees(wrap_angle(math.atan2(2.0 - end.z, -end.x) - end.heading))) < 0.5


def test_plan_from_scene_points_and_floor_file(tmp_path):
    ff = FloorFrame.from_height_tilt(1.45, pitch_deg=4.0)
    rng = np.random.default_rng(5)
    box = np.column_stack([rng.uniform(-0.1, 0.1, 600), -rng.uniform(0.0, 0.6, 600), rng.uniform(0.9, 1.1, 600)])
    stand = np.column_stack([rng.uniform(0.25, 0.35, 300), -rng.uniform(0.0, 1.0, 300), rng.uniform(1.95, 2.05, 300)])
    target_floor = np.array([0.3, -1.05, 2.0])
    cam = ff.floor2cam.apply(np.vstack([box, stand]))
    plan, fmap = plan_from_scene(ff.floor2cam.apply(target_floor), ff, cam, car=CAR, standoff_m=0.25)
    assert plan.method == "astar"
    assert np.hypot(*(plan.target_xz - [0.3, 2.0])) < 1e-9
    assert fmap.distance(np.array([[0.3, 2.0]]))[0] > 0.15  # the target's own stand is off the map
    assert _dense_clearance(plan, fmap) >= CAR.radius_m + 0.02
    straight, _ = plan_from_scene(ff.floor2cam.apply(target_floor), ff, cam, straight=True)
    assert straight.method == "straight"
    rig_json = tmp_path / "rig.json"
    rig_json.write_text(json.dumps({"left": {}, "floor": list(ff.plane)}))
    assert load_floor(rig_json).cam2floor.allclose(ff.cam2floor)
    bad = tmp_path / "nofloor.json"
    bad.write_text("{}")
    with pytest.raises(DataFileError, match="no floor plane"):
        load_floor(bad)


def test_straight_baseline_is_the_reports_drive():
    plan = plan_straight((0.4, 2.0), CAR, standoff_m=0.25)
    assert plan.method == "straight" and len(plan.steps) == 1
    assert plan.steps[0].turn_deg == 0.0 and plan.steps[0].drive_m == pytest.approx(1.75)
    ex = SimRobot(CAR, seed=0, **QUIET).execute(plan)
    assert ex.final_pose.x == pytest.approx(0.0, abs=2e-3) and ex.final_pose.z == pytest.approx(1.75, abs=2e-3)
    # it stops off the goal by the target's sideways offset
    assert ex.arrival_error_m == pytest.approx(np.hypot(*(plan.goal_xz - [0.0, 1.75])), abs=3e-3)


# --- simulator -----------------------------------------------------------------------------

def test_quiet_simulator_follows_the_plan_exactly():
    plan = plan_course((0.0, 2.0), FloorMap(circles=[[0.0, 1.0, 0.12]]), CAR, standoff_m=0.25)
    ex = SimRobot(CAR, seed=0, **QUIET).execute(plan)
    assert ex.arrival_error_m < 2e-3
    assert np.hypot(*(ex.final_pose.xz - ex.odometry_pose.xz)) < 1e-9
    assert abs(ex.heading_error_deg) < 0.5
    assert ex.trajectory.shape[1] == 3 and len(ex.trajectory) > 100


def test_slip_shortens_a_drive_by_its_fraction_and_odometry_does_not_see_it():
    plan = plan_course((0.0, 2.25), None, CAR, standoff_m=0.25)  # straight ahead 2 m
    ex = SimRobot(CAR, seed=0, **{**QUIET, "slip": 0.05}).execute(plan)
    assert ex.final_pose.z == pytest.approx(0.95 * 2.0, abs=1e-3)
    assert ex.odometry_pose.z == pytest.approx(2.0, abs=1e-3)
    assert ex.arrival_error_m == pytest.approx(0.1, abs=1e-3)


def test_motor_noise_is_counted_by_the_encoders():
    plan = plan_course((0.6, 2.0), FloorMap(circles=[[0.3, 1.0, 0.1]]), CAR, standoff_m=0.25)
    errs = []
    for seed in range(5):
        ex = SimRobot(CAR, seed=seed, **{**QUIET, "motor_noise_deg": 3.0}).execute(plan)
        # the stop errors are in the counts: odometry and truth part only by the 1-degree encoder
        assert np.hypot(*(ex.final_pose.xz - ex.odometry_pose.xz)) < 0.01
        errs.append(ex.arrival_error_m)
    assert max(errs) < 0.02


def test_arrival_error_to_the_true_target():
    true_target = np.array([0.5, 2.0])
    located = true_target + [0.03, -0.04]  # a locate error of 5 cm
    plan = plan_course(located, None, CAR, standoff_m=0.25)
    ex = SimRobot(CAR, seed=0, **QUIET).execute(plan)
    assert ex.arrival_error_m < 2e-3  # it reached the goal it was given...
    true_goal = true_target - 0.25 * true_target / np.hypot(*true_target)
    assert ex.arrival_error_to(true_target) == pytest.approx(np.hypot(*(plan.goal_xz - true_goal)), abs=2e-3)
    assert 0.04 < ex.arrival_error_to(true_target) < 0.06  # ...which is off by about the locate error


def test_simulator_is_seeded():
    plan = plan_course((0.6, 2.0), FloorMap(circles=[[0.3, 1.0, 0.1]]), CAR, standoff_m=0.25)
    a = SimRobot(CAR, seed=7).execute(plan).final_pose
    b = SimRobot(CAR, seed=7).execute(plan).final_pose
    c = SimRobot(CAR, seed=8).execute(plan).final_pose
    assert a == b and a != c


def test_default_simulator_arrives_within_5cm_from_true_positions():
    errs = []
    for seed in range(20):
        objs, ti = example_layout(100 + seed)
        plan = plan_course(objs[ti, :2], FloorMap(circles=np.delete(objs, ti, axis=0)), CAR, standoff_m=0.25)
        errs.append(SimRobot(CAR, seed=seed).execute(plan).arrival_error_m)
    errs = np.asarray(errs)
    assert np.mean(errs <= 0.05) >= 0.9
    assert np.median(errs) > 1e-3  # the noise is really there


def test_interrupt_in_the_simulator_calls_stop():
    class Flaky(SimRobot):
        stops = 0

        def move_wheels(self, left, right, power):
            if self.motions:
                raise KeyboardInterrupt
            return super().move_wheels(left, right, power)

        def stop(self):
            Flaky.stops += 1

    plan = plan_course((0.6, 2.0), None, CAR, standoff_m=0.25)
    with pytest.raises(KeyboardInterrupt):
        Flaky(CAR, seed=0).execute(plan)
    assert Flaky.stops == 1


# --- command line --------------------------------------------------------------------------

def test_drive_json(tmp_path, capsys):
    obs = tmp_path / "obs.txt"
    obs.write_text("0.0 1.0 0.10\n0.3 1.6 0.08\n0.1 2.2 0.05  # the target object itself\n")
    assert main(["drive", "--target", "0.1,2.2", "--obstacles", str(obs), "--json", "--seed", "3"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert {"steps", "goal_m", "final_pose", "arrival_error_m"} <= set(out)
    assert out["method"] == "astar" and out["robot"] == "sim"
    for s in out["steps"]:
        assert {"turn_deg", "drive_m", "turn_motor_deg", "drive_motor_deg"} <= set(s)
        assert set(s["turn_motor_deg"]) == {"B", "C"}
    assert out["clearance_m"] >= 0.12
    assert out["arrival_error_m"] < 0.05
    assert np.hypot(out["goal_m"][0] - 0.1, out["goal_m"][1] - 2.2) == pytest.approx(0.25, abs=0.03)
    assert {"x_m", "z_m", "heading_deg"} <= set(out["final_pose"])


def test_drive_text_and_straight(capsys):
    assert main(["drive", "--target", "0.4,2.0", "--straight"]) == 0
    text = capsys.readouterr().out
    assert "course: straight" in text and "arrival error:" in text and "final pose (simulated)" in text
    # a negative X and a start pose
    assert main(["drive", "--target=-0.4,2.0", "--start=0.1,0.2,80", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["start_pose"] == {"x_m": 0.1, "z_m": 0.2, "heading_deg": pytest.approx(80.0)}
    assert out["target_m"] == [-0.4, 2.0] and out["arrival_error_m"] < 0.05


def test_drive_errors_exit_2(tmp_path, capsys):
    assert main(["drive", "--target", "1"]) == 2
    assert "--target" in capsys.readouterr().err
    bad = tmp_path / "bad.txt"
    bad.write_text("1 2\n")
    assert main(["drive", "--target", "0,2", "--obstacles", str(bad)]) == 2
    assert "bad.txt" in capsys.readouterr().err
    car = tmp_path / "car.json"
    car.write_text(json.dumps({"left_port": "A", "right_port": "B", "wheel_diameter_m": 0.043}))
    assert main(["drive", "--target", "0.3,1.5", "--car", str(car), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out["steps"][0]["drive_motor_deg"]) == {"A", "B"}
    # a smaller wheel needs proportionally more degrees: 360 per pi * 43 mm
    assert out["steps"][0]["drive_motor_deg"]["A"] == pytest.approx(out["steps"][0]["drive_m"] / (math.pi * 0.043) * 360, abs=3)
    car.write_text(json.dumps({"wheels": 2}))
    assert main(["drive", "--target", "0.3,1.5", "--car", str(car)]) == 2
    assert "unknown NxtCar parameter" in capsys.readouterr().err


def test_drive_nxt_without_a_brick_is_a_clear_error(capsys):
    # no NXT is plugged into a test machine: nxt-python's locator finds none
    assert main(["drive", "--target", "0,2", "--robot", "nxt"]) == 2
    err = capsys.readouterr().err
    assert "no NXT brick found" in err and "Traceback" not in err


def test_figures_label_their_axes_in_metres():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from pointloc.viz.robot import plot_arrival_errors, plot_course, plot_floor_map

    fmap = FloorMap(circles=[[0.0, 1.0, 0.12]], points=[[0.5, 1.5], [0.52, 1.5]])
    plan = plan_course((0.0, 2.0), fmap, CAR, standoff_m=0.25)
    ex = SimRobot(CAR, seed=0).execute(plan)
    ax = plot_floor_map(fmap, clearance_m=plan.required_clearance_m, target_xz=plan.target_xz)
    assert plot_course(plan, ex, ax=ax) is ax
    assert ax.get_xlabel() == "X (m, right)" and ax.get_ylabel() == "Z (m, forward)"
    assert len(ax.patches) == 2  # the obstacle and its clearance ring
    ax2 = plot_arrival_errors([0.01, 0.02], series={"straight": [0.1, 0.2]})
    assert ax2.get_ylabel() == "arrival error (cm)" and len(ax2.patches) == 4
    plt.close("all")


def test_arrival_error_along_the_final_heading_counts_facing_the_wrong_way():
    plan = plan_course((0.0, 2.0), FloorMap(), CAR, standoff_m=0.25)
    ex = SimRobot(CAR, seed=0, **QUIET).execute(plan)
    assert ex.arrival_error_to((0.0, 2.0), along="heading") < RESOLUTION_M
    assert ex.arrival_error_to((0.0, 2.0), along="start") < RESOLUTION_M
    # a true target 25 cm from where the car stands but 10 cm to the side of its heading: the
    # car is the stand-off from it, but does not face it; the heading goal is 10 cm away
    t = np.array([0.1, 1.75 + np.sqrt(0.25 ** 2 - 0.1 ** 2)])
    assert ex.arrival_error_to(t, along="heading") == pytest.approx(0.1, abs=RESOLUTION_M)
    with pytest.raises(InputError):
        ex.arrival_error_to(t, along="sideways")


def test_find_table_picks_the_wide_horizontal_surface_not_a_stand_or_a_person():
    from pointloc.robot import find_table

    g = np.arange(0.0, 1.0, 0.01)
    X, Z = np.meshgrid(g - 0.5, 1.5 + 0.5 * g)
    top = np.column_stack([X.ravel(), np.full(X.size, 0.9), Z.ravel()])  # 1 m x 0.5 m at 0.9 m
    s = np.arange(0.0, 0.14, 0.005)
    SX, SZ = np.meshgrid(s + 0.4, s + 1.0)  # a stand's top, many more points per area, nearer
    stand = np.column_stack([SX.ravel(), np.full(SX.size, 1.1), SZ.ravel()])
    stand = np.repeat(stand, 8, axis=0)
    H, PX = np.meshgrid(np.arange(0.3, 1.6, 0.01), np.arange(-0.2, 0.2, 0.01))  # a person's front
    person = np.column_stack([PX.ravel(), H.ravel(), np.full(H.size, 2.2)])
    t = find_table(np.vstack([top, stand, person]))
    assert t is not None and t.height_m == pytest.approx(0.9, abs=0.005)
    lo, hi = t.corners_xz.min(axis=0), t.corners_xz.max(axis=0)
    np.testing.assert_allclose(lo, [-0.5, 1.5], atol=0.03)
    np.testing.assert_allclose(hi, [0.5, 2.0], atol=0.03)
    assert t.contains([[0.0, 1.7], [0.47, 1.52]]).tolist() == [True, True]
    assert t.contains([[0.45, 1.05], [0.0, 2.2]]).tolist() == [False, False]
    assert find_table(np.vstack([stand, person])) is None  # a stand's top is not a table
