"""``pointloc run``: the whole mission for one stereo pair: locate, plan, drive.

``--live`` (:mod:`pointloc.live`): ``--left``/``--right`` are sources (camera index, video file
or image-sequence pattern); every pair is located and printed as one JSON line, and each time a
new target is confirmed (the same over ``--confirm`` pairs) the mission is run on that pair and
its result added to the line as ``mission``; ``--out`` writes an overlay video; Ctrl-C ends
after the current pair with everything so far saved.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from ..errors import InputError, PointlocError
from ._args import parse_numbers, read_colour_image
from .locate import add_live_arguments, run_live_command


def register(sub: Any) -> None:
    p = sub.add_parser(
        "run", help="the whole mission: locate the object pointed at, plan a course, drive there",
        description="Locate the object the person points at (face, eye, fingertip, line of sight, "
        "epipolar match, triangulation), plan a course around the other objects and the person, "
        "and drive it on the simulator or an NXT brick. The floor plane under the rig (camera "
        "height and tilt, measured at set-up) comes from --floor or from a 'floor' entry of the "
        "rig file.")
    p.add_argument("--left", required=True, type=Path,
                   help="left image (with --live: camera index, video file or image-sequence pattern)")
    p.add_argument("--right", required=True, type=Path, help="right image (with --live: as --left)")
    p.add_argument("--rig", required=True, type=Path, help="rig JSON (pointloc calibrate)")
    p.add_argument("--floor", metavar="A,B,C,D",
                   help="floor plane in the left camera frame, metres, normal up (--floor=-0.0,-0.99,... "
                   "when A is negative); default: the rig file's 'floor' entry")
    p.add_argument("--robot", choices=["sim", "nxt"], default="sim", help="simulator (default) or NXT brick")
    p.add_argument("--standoff", type=float, default=0.25, metavar="M", help="stop this far short, metres (default 0.25)")
    p.add_argument("--straight", action="store_true", help="the report's straight drive instead of a planned course")
    p.add_argument("--seed", type=int, default=0, help="simulator seed (default 0)")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    add_live_arguments(p)
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from ..camera import load_rig
    from ..mission import run_mission
    from ..robot import FloorFrame, NxtRobot, load_floor

    # the floor under the rig: --floor, else the rig file's 'floor' entry
    if args.floor is not None:
        floor = parse_numbers(args.floor, "--floor", (4,))
        try:
            FloorFrame.from_plane(floor)
        except PointlocError as e:
            raise InputError(f"--floor {args.floor}: {e}") from None
    else:
        floor = load_floor(args.rig).plane_up
    if args.live:
        def mission(pair: Any, rig: Any) -> Any:
            if args.robot == "nxt":
                with NxtRobot.connect() as robot:
                    return run_mission(pair.left, pair.right, rig, floor, robot=robot, standoff_m=args.standoff,
                                       straight=args.straight, seed=args.seed)
            return run_mission(pair.left, pair.right, rig, floor, standoff_m=args.standoff,
                               straight=args.straight, seed=args.seed)

        return run_live_command(args, mission=mission)
    if args.out is not None:
        raise InputError("--out (an overlay video) needs --live")
    left, right = read_colour_image(args.left, "--left"), read_colour_image(args.right, "--right")
    rig = load_rig(args.rig)
    if args.robot == "nxt":
        with NxtRobot.connect() as robot:
            res = run_mission(left, right, rig, floor, robot=robot, standoff_m=args.standoff,
                              straight=args.straight, seed=args.seed)
    else:
        res = run_mission(left, right, rig, floor, standoff_m=args.standoff, straight=args.straight, seed=args.seed)
    if args.json:
        print(json.dumps(res.to_dict(), indent=2))
        return 0
    loc = res.located
    print(f"status: {res.status}")
    if loc.target is not None:
        t = loc.target
        print(f"target: {t.get('label')} at {[round(v, 3) for v in t['position_m']]} m "
              f"(distance {t['distance_m']:.3f} m)")
    if res.plan is not None:
        print(f"course: {res.plan.method}, {len(res.plan.steps)} step(s), {res.plan.path_length_m:.3f} m")
        for i, s in enumerate(res.plan.to_dict()["steps"], 1):
            print(f"  {i}. turn {s['turn_deg']:+.1f} deg, drive {s['drive_m']:.3f} m")
    if res.execution is not None:
        fp = res.execution.final_pose
        print(f"final pose: x {fp.x:.3f} m, z {fp.z:.3f} m ({res.execution.source}); "
              f"arrival error {res.execution.arrival_error_m * 100:.1f} cm")
    return 0
