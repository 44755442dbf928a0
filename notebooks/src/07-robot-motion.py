# %% [markdown]
# # 07 · Robot motion: turn toward the object, chart a course, drive there
#
# The pointing report's robot "simply proceeds forward" by the estimated depth; its future work
# was to turn toward the object first and chart a course. This notebook does that with
# `pointloc.robot`: a LEGO NXT two-wheel car, the floor frame under the stereo rig, a planner
# that goes around obstacles keeping the car's radius plus a margin, and a seeded simulator of
# the car (encoder-counted, open-loop moves; slip and motor noise). It plans from the **true**
# object positions of every `pointing-30` trial (the end-to-end run from the images is
# `pointloc run` / `pointloc demo`) and measures where the simulated car stops.

# %%
from pointloc.viz import legend_outside, setup_notebook; setup_notebook()
import json
import math
import numpy as np
import matplotlib.pyplot as plt
from pointloc import datasets
from pointloc.robot import (FloorFrame, FloorMap, NxtCar, Pose2D, SimRobot, example_layout,
                            floor_map_from_truth, plan_course, plan_straight)
from pointloc.viz.robot import plot_arrival_errors, plot_course, plot_floor_map, plot_pose

# %% [markdown]
# ## The car
# Two NXT motors drive 56 mm wheels 12 cm apart (left on port B, right on port C); a castor
# holds the back. A course is a list of steps, each a turn in place and a straight drive. The
# planner turns them into whole motor degrees: one wheel turn (360 motor degrees) rolls
# pi x 56 mm = 17.6 cm.

# %%
car = NxtCar()
for k, v in car.to_dict().items():
    print(f"{k:>18}: {v}")
print(f"motor degrees per metre: {1 / car.metres_per_motor_deg:.1f}")
print("a 90 degree left turn, motor degrees (left, right):", tuple(round(v, 1) for v in car.turn_motor_deg(math.pi / 2)))
print(f"heading change per motor degree on one wheel: {math.degrees(car.metres_per_motor_deg / car.track_width_m):.3f} deg")

# %% [markdown]
# ## The trials and the floor
# The 30 trials of `pointing-30`: their ground truth holds the floor plane in the left camera
# frame, the objects' positions and which one is the target. (Without the bundled data the
# same scenes are built, without rendering, from the studio seeds the dataset uses.)
#
# The floor frame is the left camera's frame levelled onto the floor: origin below the left
# camera, X right, Z the optical axis projected on the floor. The car starts there, facing +Z
# (heading 90 degrees, counted counter-clockwise from +X seen from above).

# %%
dirs = datasets.sample_dirs("pointing-30")
if dirs:
    truths = [json.loads((d / "truth.json").read_text()) for d in dirs]
    names = [d.name for d in dirs]
else:
    from pointloc.studio.build import RIG_SEED
    from pointloc.studio.scenes.pointing import build_scene
    truths = [build_scene(3000 + i, rig_seed=RIG_SEED).truth for i in range(30)]
    names = [f"{i:04d}" for i in range(30)]
print(len(truths), "trials")
floor = FloorFrame.from_dict(truths[0])
print(f"camera height {floor.camera_height_m:.3f} m, tilted {floor.pitch_deg:.2f} deg down")
print("cam2floor R:\n", floor.cam2floor.R, "\nt:", floor.cam2floor.t)

# %% [markdown]
# ## One trial: the straight drive against the planned course
# The floor map of a trial: the other objects that reach the floor (those on stands; the
# stand is 14 cm square) and the person (a 25 cm circle), each drawn with its clearance ring
# (the car's 10 cm radius plus the 3 cm margin). Objects on the table are above the car. We
# pick the trial whose straight drive passes closest to an obstacle.

# %%
rows = []
for i, t in enumerate(truths):
    fl, target, fmap = floor_map_from_truth(t)
    rows.append((plan_straight(target, car, obstacles=fmap).clearance_m, i))
trial = min(rows)[1]
fl, target, fmap = floor_map_from_truth(truths[trial])
straight = plan_straight(target, car, standoff_m=0.25, obstacles=fmap)
course = plan_course(target, fmap, car, standoff_m=0.25)
ex_straight = SimRobot(car, seed=trial).execute(straight)
ex_course = SimRobot(car, seed=trial).execute(course)
print(f"trial {names[trial]}: target at floor (X, Z) = ({target[0]:.3f}, {target[1]:.3f}) m, "
      f"{len(fmap.circles)} obstacles")
for name, p, e in (("straight", straight, ex_straight), ("course", course, ex_course)):
    print(f"{name:>9}: {p.method:<8} {len(p.steps)} steps, {p.path_length_m:.3f} m, clearance "
          f"{p.clearance_m:.3f} m ({'hits' if p.collides else 'clears'} an obstacle), arrival error "
          f"{e.arrival_error_m * 100:.1f} cm")
print("course steps:")
print(json.dumps([s.to_dict(car) for s in course.steps], indent=1))

# %%
fig, ax = plt.subplots(figsize=(6, 6))
plot_floor_map(fmap, ax=ax, clearance_m=course.required_clearance_m, target_xz=target)
plot_course(straight, ex_straight, ax=ax, color="tab:orange", label="report: straight ahead")
plot_course(course, ex_course, ax=ax, color="tab:blue", label="planned course")
plot_pose(course.start_pose, ax=ax, label="start (below the left camera)")
ax.set_title(f"trial {names[trial]}: top view (x = goal, arrow = simulated final pose)")
legend_outside(ax)
ax.set_xlim(-1.2, 1.2)
plt.show()

# %% [markdown]
# ## Around many obstacles
# A seeded layout of eight objects shows the A* course: the grid search keeps every cell centre
# 13 cm plus 0.71 cell from every obstacle, the shortcut pass straightens it with exact
# clearance checks, and the last leg points at the target.

# %%
objs, ti = example_layout(5, n_objects=8, half_width_m=0.8)
busy = FloorMap(circles=np.delete(objs, ti, axis=0))
busy_course = plan_course(objs[ti, :2], busy, car, standoff_m=0.25)
busy_ex = SimRobot(car, seed=5).execute(busy_course)
busy_straight = plan_straight(objs[ti, :2], car, obstacles=busy)
print(busy_course.method, f"{len(busy_course.steps)} steps, {busy_course.path_length_m:.3f} m, "
      f"clearance {busy_course.clearance_m:.3f} m (needs {car.radius_m + 0.02:.2f}), "
      f"arrival error {busy_ex.arrival_error_m * 100:.1f} cm")
print(f"straight ahead instead: clearance {busy_straight.clearance_m:.3f} m, "
      f"{'hits' if busy_straight.collides else 'clears'} an obstacle")
fig, ax = plt.subplots(figsize=(6, 6))
plot_floor_map(busy, ax=ax, clearance_m=busy_course.required_clearance_m, target_xz=objs[ti, :2])
plot_course(busy_straight, ax=ax, color="tab:orange",
            label="report: straight ahead")
plot_course(busy_course, busy_ex, ax=ax, color="tab:blue", label="planned course")
legend_outside(ax)
ax.set_title("seeded layout: A* course with the car's radius + 3 cm clearance")
plt.show()

# %% [markdown]
# ## A floor map from the scene's 3D points
# End to end, the map comes from the scene's 3D points in the left camera frame, not from
# the truth: every point 3 cm to 1.2 m above the floor is dropped onto it and binned into 2 cm
# cells (a cell needs two points), and the points within 15 cm of the target's floor position
# (the target and its stand) are taken off. Here the points are the studio's exact depth of
# trial 0001 at half resolution (what a perfect dense stereo would give); the camera, 1.45 m
# up, sees the tops of stands, boxes, the table and the person's legs, not the floor right in
# front of the car. The table top counts as solid (the camera cannot tell it from a box), so
# the course goes round the table; and what the camera does not see -- behind the table --
# counts as free, which a real car would have to check again on its way.

# %%
from pointloc.robot import plan_from_scene
from pointloc.studio.build import RIG_SEED
from pointloc.studio.render import render
from pointloc.studio.scenes.pointing import build_scene
scene = build_scene(3001, rig_seed=RIG_SEED)
cam = scene.rig.left.scaled(0.5)
view = render(scene.scene, cam, scene.world2left, shadows=False)
ok = np.isfinite(view.depth.reshape(-1))
points = cam.backproject(cam.pixel_grid().reshape(-1, 2)[ok], view.depth.reshape(-1)[ok])
floor7 = FloorFrame.from_dict(scene.truth)
target7_m = np.array(scene.truth["target_position_m"])
plan7, map7 = plan_from_scene(target7_m, floor7, points, car=car, standoff_m=0.25, allow_nearer=True)
ex7 = SimRobot(car, seed=1).execute(plan7)
print(f"{len(points)} scene points -> {len(map7.points)} obstacle cells; course {plan7.method}, "
      f"{len(plan7.steps)} steps, clearance {plan7.clearance_m:.3f} m, arrival error {ex7.arrival_error_m * 100:.1f} cm")
fig, ax = plt.subplots(figsize=(6, 6))
plot_floor_map(map7, ax=ax, target_xz=plan7.target_xz)
plot_course(plan_straight(plan7.target_xz, car, obstacles=map7), ax=ax, color="tab:orange", label="report: straight ahead")
plot_course(plan7, ex7, ax=ax, color="tab:blue", label="planned course")
ax.set_xlim(-1.5, 1.5); ax.set_ylim(-0.2, 3.0)
legend_outside(ax)
ax.set_title("trial 0001: obstacles from the scene's 3D points (2 cm cells)")
plt.show()

# %% [markdown]
# ## Every pointing-30 trial
# Plan from the true positions, run the simulated car (seed = trial index), measure the arrival
# error (final position to the goal point, the target less the 25 cm stand-off) and the
# clearance of every planned course. The straight drive is the report's behaviour.

# %%
results = []
for i, t in enumerate(truths):
    fl, target, fmap = floor_map_from_truth(t)
    c = plan_course(target, fmap, car, standoff_m=0.25)
    s = plan_straight(target, car, standoff_m=0.25, obstacles=fmap)
    ec = SimRobot(car, seed=i).execute(c)
    es = SimRobot(car, seed=i).execute(s)
    results.append(dict(trial=names[i], method=c.method, target_m=float(np.hypot(*target)),
                        clearance=c.clearance_m, err=ec.arrival_error_m, err_straight=es.arrival_error_m,
                        straight_hits=s.collides, heading=ec.heading_error_deg))
print(f"{'trial':>5} {'method':>7} {'floor dist m':>12} {'clearance m':>11} {'error cm':>8} {'straight cm':>11}")
for r in results:
    clr = "-" if math.isinf(r["clearance"]) else f"{r['clearance']:.3f}"
    print(f"{r['trial']:>5} {r['method']:>7} {r['target_m']:>12.3f} {clr:>11} {r['err'] * 100:>8.2f} "
          f"{r['err_straight'] * 100:>11.1f}{'  (hits)' if r['straight_hits'] else ''}")

# %%
err = np.array([r["err"] for r in results])
err_s = np.array([r["err_straight"] for r in results])
clear = np.array([r["clearance"] for r in results])
print(f"planned course: arrival error median {np.median(err) * 100:.2f} cm, 90th percentile "
      f"{np.percentile(err, 90) * 100:.2f} cm, max {err.max() * 100:.2f} cm; "
      f"within 5 cm: {np.mean(err <= 0.05) * 100:.0f} % of {len(err)}")
print(f"straight drive: arrival error median {np.median(err_s) * 100:.1f} cm; within 5 cm: "
      f"{np.mean(err_s <= 0.05) * 100:.0f} %; hits an obstacle in {sum(r['straight_hits'] for r in results)} trials")
print(f"smallest course clearance: {clear.min():.3f} m (bar: radius + 2 cm = {car.radius_m + 0.02:.2f} m)")
print(f"heading off the target at the end: max {max(abs(r['heading']) for r in results):.2f} deg")
fig, ax = plt.subplots(figsize=(8, 3.2))
plot_arrival_errors(err, ax=ax, labels=[r["trial"] for r in results], series={"straight ahead": err_s})
ax.set_yscale("log")
ax.set_title("pointing-30, planned from true positions: where the simulated car stops")
plt.show()

# %% [markdown]
# ## How much of the error is the car's
# The same courses with each noise source of the simulator alone. Slip is the only error the
# encoders cannot see; the motor's stop error (counted by the encoders) is taken back because
# each drive is aimed from the counted end of the turn before it.

# %%
quiet = dict(slip=0.0, slip_sd=0.0, motor_noise_deg=0.0, speed_sd=0.0, track_noise_deg=0.0)
plans = [plan_course(*floor_map_from_truth(t)[1:], car, standoff_m=0.25) for t in truths]
cases = {"none (whole encoder degrees only)": {}, "mean slip 0.2 %": {"slip": 0.002},
         "slip spread 0.05 %": {"slip_sd": 0.0005}, "motor stop 1 deg": {"motor_noise_deg": 1.0},
         "speed tracking 1.5 deg": {"track_noise_deg": 1.5}, "all (default)": None}
for name, kw in cases.items():
    sim = (lambda i: SimRobot(car, seed=i)) if kw is None else (lambda i, kw=kw: SimRobot(car, seed=i, **{**quiet, **kw}))
    e = np.array([sim(i).execute(p).arrival_error_m for i, p in enumerate(plans)])
    print(f"{name:>34}: median {np.median(e) * 1000:5.1f} mm, 90th percentile {np.percentile(e, 90) * 1000:5.1f} mm")

# %% [markdown]
# ## End to end from images: locate, plan, simulated drive
# The whole mission (`pointloc.mission.run_mission`, what `pointloc run` does) on every
# `pointing-30` trial: the target is located from the stereo pair (chapters 2-5), the floor
# obstacle map is built from the same two images and the rig (`pointloc.robot.map_scene`: dense
# stereo points on the floor, the table top found and taken off -- the car passes under it --
# with a leg circle at each corner of its rectangle, everything else taken to reach the floor,
# clustered and cut into stand-sized pieces, each a footprint circle from its width and depth;
# coloured blobs matched on their epipolar lines add stand-sized circles; the person is also a
# circle under the triangulated eye), the course is planned on that map and the simulated car
# drives it.
#
# The **true** obstacles, which the robot never sees, are those of `floor_map_from_truth` (the
# objects on stands with their stands, the person) plus the table's four legs, which the truth
# does not list: `pointloc.mission.true_floor_map` rebuilds the studio scene from the seed in
# the truth to read them.
#
# The arrival error is measured against the goal of the TRUE target, so it includes the
# location error, and separately against the goal of the LOCATED target (the share of
# planning and driving). Around obstacles the car may come to the target from any side, so
# the goal point is 25 cm short of the target on the line of the car's final heading
# (`Execution.arrival_error_to(..., along="heading")`): the car must stand the stand-off from
# the target AND face it. The course's last-leg line (`along="last-leg"`, the default) is
# printed too; it is lenient when the car was sent to the wrong object and happens to stop
# 25 cm from the true one (trials 7, 13, 16 below).

# %%
from pointloc.mission import evaluate_scene_map, run_mission, true_floor_map

samples = datasets.load("pointing-30")
truths = [s.truth for s in samples]
e2e, found = [], []
for i, (s, t) in enumerate(zip(samples, truths)):
    m = run_mission(s.left, s.right, s.rig, t["floor"], seed=i)
    fr, txz, truth_map = true_floor_map(t)
    if m.execution is None:
        e2e.append(dict(trial=i, status=m.status, method="-", loc_cm=np.nan, err=np.inf, err_leg=np.inf,
                        err_loc=np.inf, clear=np.nan, table=0))
        continue
    loc = np.linalg.norm(np.asarray(m.located.target["position_m"]) - np.asarray(t["target_position_m"]))
    ex = m.execution
    e2e.append(dict(trial=i, status=m.status, method=m.plan.method, loc_cm=loc * 100,
                    err=ex.arrival_error_to(txz, along="heading"), err_leg=ex.arrival_error_to(txz),
                    err_loc=ex.arrival_error_to(m.plan.target_xz, along="heading"),
                    clear=truth_map.path_distance(m.plan.waypoints), table=len(m.scene_map.tables)))
    found += [dict(r, trial=i) for r in evaluate_scene_map(m.floor_map, t, target_xz=m.plan.target_xz)]
    if i == 5:
        m5, map5 = m, truth_map
print(f"{'trial':>5} {'method':>8} {'target error cm':>15} {'arrival cm':>10} {'(last leg) cm':>13} "
      f"{'to located goal cm':>18} {'true clearance m':>16}")
for r in e2e:
    print(f"{r['trial']:>5} {r['method']:>8} {r['loc_cm']:>15.1f} {r['err'] * 100:>10.1f} {r['err_leg'] * 100:>13.1f} "
          f"{r['err_loc'] * 100:>18.1f} {r['clear']:>16.3f}")
err_e2e = np.array([r["err"] for r in e2e])
err_leg = np.array([r["err_leg"] for r in e2e])
err_loc = np.array([r["err_loc"] for r in e2e])
clear_e2e = np.array([r["clear"] for r in e2e])
print(f"end to end: within 5 cm of the true goal in {int(np.sum(err_e2e <= 0.05))} of {len(e2e)} trials "
      f"({np.mean(err_e2e <= 0.05) * 100:.0f} %; bar 90 %), median {np.median(err_e2e) * 100:.1f} cm; "
      f"on the last-leg line {int(np.sum(err_leg <= 0.05))} of {len(e2e)}")
print(f"target located within 5 cm in {int(np.sum(np.array([r['loc_cm'] for r in e2e]) <= 5))} of {len(e2e)}")
print(f"planning + drive: within 5 cm of the located goal in {int(np.sum(err_loc <= 0.05))} of {len(e2e)}, "
      f"max {err_loc.max() * 100:.1f} cm")
print(f"courses keeping radius + 2 cm ({car.radius_m + 0.02:.2f} m) from every true obstacle: "
      f"{int(np.sum(clear_e2e >= car.radius_m + 0.02))} of {len(e2e)}; smallest clearance {np.nanmin(clear_e2e):.3f} m")

# %% [markdown]
# ## The obstacle map against the truth
# Every true obstacle except the target, per kind: on the map when its true floor position lies
# within 3 cm of a circle of the map the course was planned on; the floor position error is the
# distance to the nearest circle centre (a stand-sized piece of a cluster). The table top is
# found when the map has one; the studio's tables are 0.86 to 0.92 m high.

# %%
for kind in ("object", "person", "leg"):
    rows = [r for r in found if r["kind"] == kind]
    e = np.array([r["error_m"] for r in rows if r["found"]])
    print(f"{kind:>6}: on the map {sum(r['found'] for r in rows)} of {len(rows)}; floor position error median "
          f"{np.median(e) * 100:.1f} cm, 90th percentile {np.percentile(e, 90) * 100:.1f} cm")
missed = [(r["trial"], r["label"]) for r in found if r["kind"] in ("object", "person") and not r["found"]]
print("objects and people not on the map:", missed)
print("objects that were the located target instead of the true one:",
      [(r["trial"], r["label"]) for r in found if r["kind"] == "located-target"])
print(f"table top found in {sum(r.get('table', 0) for r in e2e)} of {len(e2e)} trials")

# %%
fig, ax = plt.subplots(figsize=(6, 6))
plot_floor_map(m5.floor_map, ax=ax, clearance_m=m5.plan.required_clearance_m, target_xz=m5.plan.target_xz)
for table in m5.scene_map.tables:
    ax.plot(*np.vstack([table.corners_xz, table.corners_xz[:1]]).T, "-", color="tab:green", lw=1.2,
            label=f"table top, {table.height_m:.2f} m up")
for k, (x, z, r) in enumerate(map5.circles):
    ax.add_patch(plt.Circle((x, z), r, fill=False, color="k", lw=1.2, label="true obstacles" if k == 0 else None))
plot_course(m5.plan, m5.execution, ax=ax, color="tab:blue", label="planned course (from the images)")
ax.set_xlim(-1.5, 1.5); ax.set_ylim(-0.2, 3.0)
legend_outside(ax)
ax.set_title("trial 0005: obstacle map from the images (grey) and the true obstacles (black)")
plt.show()
