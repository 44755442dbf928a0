"""``pointloc drive``: plan a course to a floor target and drive it (chapter 7).

``pointloc drive --target X,Z [--obstacles FILE] [--robot sim|nxt] [--json]`` plans a course
from the car's start (by default the floor point below the left camera, facing the camera's
forward direction) to ``--standoff`` metres short of the target at floor (X, Z) (metres, the
left camera's frame levelled onto the floor: X right, Z forward), around the obstacles of
FILE (format: :mod:`pointloc.robot.obstacles`; an obstacle circle that contains the target is
the target object itself and is left out), then runs it on the simulator (seeded) or on an NXT
brick found over USB or Bluetooth, and prints the plan, the final pose (simulated, or
reported by the brick's odometry) and the arrival error (distance from the final position to
the goal point).

Notebook: ``notebooks/07-robot-motion.ipynb``.
"""
from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import DataFileError, InputError
from ._args import parse_numbers
from ..robot import (
    Execution,
    FloorMap,
    NxtCar,
    NxtRobot,
    Plan,
    Pose2D,
    SimRobot,
    load_obstacles,
    plan_course,
    plan_straight,
)


def register(sub: Any) -> None:
    p = sub.add_parser(
        "drive",
        help="plan a course to a floor target around obstacles and drive it (simulator or NXT)",
        description="Plan a course from the car's start to STANDOFF metres short of the target at "
        "floor (X, Z) -- metres, left camera frame levelled onto the floor, X right, Z forward -- around "
        "the obstacles of FILE, then drive it on the simulator or an NXT brick. Obstacles FILE: one "
        "'x z radius' per line (metres, '#' comments) or a JSON list of [x, z, radius].",
    )
    p.add_argument("--target", required=True, metavar="X,Z", help="target on the floor, metres (write --target=-0.3,2.0 when X is negative)")
    p.add_argument("--obstacles", type=Path, metavar="FILE", help="obstacles file (x z radius per line, or JSON)")
    p.add_argument("--robot", choices=["sim", "nxt"], default="sim", help="simulator (default) or NXT brick")
    p.add_argument("--standoff", type=float, default=0.25, metavar="M",
                   help="stop this far short of the target, metres (default 0.25)")
    p.add_argument("--margin", type=float, default=0.03, metavar="M",
                   help="clearance kept beyond the car's radius, metres (default 0.03)")
    p.add_argument("--start", metavar="X,Z[,DEG]",
                   help="start pose: floor position (m) and heading (degrees counter-clockwise from +X; "
                   "default 0,0,90 = below the camera, facing forward; --start=-0.2,0,90 when X < 0)")
    p.add_argument("--straight", action="store_true",
                   help="the report's baseline: drive straight ahead by the target's depth less the stand-off")
    p.add_argument("--car", type=Path, metavar="FILE",
                   help="JSON of NxtCar parameters (wheel_diameter_m, track_width_m, left_port, right_port, "
                   "power, turn_power, max_speed_deg_s, gear_ratio, reverse, radius_m)")
    p.add_argument("--seed", type=int, default=0, help="simulator seed (default 0)")
    p.add_argument("--backend", action="append", choices=["usb", "bluetooth"], dest="backends",
                   help="NXT link to try (repeatable; default usb then bluetooth)")
    p.add_argument("--nxt-name", help="NXT brick name to match")
    p.add_argument("--nxt-host", help="NXT brick Bluetooth address to match")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=_drive)


def _load_car(path: Path | None) -> NxtCar:
    if path is None:
        return NxtCar()
    try:
        d = json.loads(path.read_text(encoding="utf-8"))
    except OSError as e:
        raise DataFileError(path, f"cannot read ({e.strerror or e})") from None
    except json.JSONDecodeError as e:
        raise DataFileError(path, f"not valid JSON ({e.msg}, line {e.lineno})") from None
    if not isinstance(d, dict):
        raise DataFileError(path, "must hold a JSON object of NxtCar parameters")
    try:
        return NxtCar.from_dict(d)
    except (InputError, TypeError) as e:
        raise DataFileError(path, str(e)) from None


def drop_target_object(fmap: FloorMap, target_xz: np.ndarray) -> FloorMap:
    """``fmap`` less the circles that contain ``target_xz`` (the target object itself)."""
    if not len(fmap.circles):
        return fmap
    d = np.hypot(*(fmap.circles[:, :2] - target_xz).T)
    return FloorMap(fmap.circles[d > fmap.circles[:, 2]], fmap.points)


def run_drive(
    target_xz: np.ndarray, fmap: FloorMap, car: NxtCar, start: Pose2D, standoff_m: float, margin_m: float,
    straight: bool, robot_kind: str, seed: int = 0, nxt_kwargs: dict[str, Any] | None = None,
) -> tuple[Plan, Execution]:
    """Plan and execute; the work of ``pointloc drive`` without the printing."""
    if straight:
        plan = plan_straight(target_xz, car, start, standoff_m, fmap)
    else:
        plan = plan_course(target_xz, fmap, car, start, standoff_m, margin_m)
    if robot_kind == "nxt":
        with NxtRobot.connect(car, **(nxt_kwargs or {})) as robot:
            return plan, robot.execute(plan)
    return plan, SimRobot(car, seed=seed).execute(plan)


def _drive(args: argparse.Namespace) -> int:
    target = np.array(parse_numbers(args.target, "--target", (2,)))
    if not (math.isfinite(args.standoff) and args.standoff >= 0):
        raise InputError(f"--standoff must be >= 0, got {args.standoff}")
    if not (math.isfinite(args.margin) and args.margin >= 0):
        raise InputError(f"--margin must be >= 0, got {args.margin}")
    start = Pose2D()
    if args.start:
        s = parse_numbers(args.start, "--start", (2, 3))
        start = Pose2D.from_deg(s[0], s[1], s[2] if len(s) == 3 else 90.0)
    car = _load_car(args.car)
    fmap = load_obstacles(args.obstacles) if args.obstacles else FloorMap()
    fmap = drop_target_object(fmap, target)
    nxt_kwargs = {"backends": args.backends, "name": args.nxt_name, "host": args.nxt_host}
    plan, ex = run_drive(target, fmap, car, start, args.standoff, args.margin, args.straight, args.robot,
                         args.seed, nxt_kwargs)
    out = plan.to_dict()
    out.update(ex.to_dict())
    out["robot"] = args.robot
    if args.json:
        print(json.dumps(out, indent=2))
        return 0
    clear = "no obstacles" if math.isinf(plan.clearance_m) else f"clearance {plan.clearance_m:.3f} m"
    if plan.method != "straight":
        clear += f" (kept >= {plan.required_clearance_m:.3f} m)"
    elif plan.collides:
        clear += f" -- the car (radius {car.radius_m:.2f} m) hits an obstacle"
    print(f"course: {plan.method}, {len(plan.steps)} step(s), {plan.path_length_m:.3f} m, {clear}")
    L, R = car.left_port, car.right_port
    print(f"{'step':>4}  {'turn_deg':>9}  {'drive_m':>8}  {L + ' turn':>7}  {R + ' turn':>7}  "
          f"{L + ' drive':>8}  {R + ' drive':>8}")
    for i, st in enumerate(plan.steps, 1):
        print(f"{i:>4}  {st.turn_deg:>9.2f}  {st.drive_m:>8.4f}  {st.turn_motor_deg[0]:>7d}  "
              f"{st.turn_motor_deg[1]:>7d}  {st.drive_motor_deg[0]:>8d}  {st.drive_motor_deg[1]:>8d}")
    g = plan.goal_xz
    print(f"target (x, z): ({target[0]:.3f}, {target[1]:.3f}) m; goal, {plan.standoff_m:.2f} m short: "
          f"({g[0]:.3f}, {g[1]:.3f}) m")
    fp = ex.final_pose
    kind = "simulated" if ex.source == "simulated" else "reported by the NXT odometry"
    print(f"final pose ({kind}): x {fp.x:.3f} m, z {fp.z:.3f} m, heading {fp.heading_deg:.1f} deg")
    print(f"arrival error: {ex.arrival_error_m:.3f} m (heading off the target by {ex.heading_error_deg:.1f} deg)")
    return 0
