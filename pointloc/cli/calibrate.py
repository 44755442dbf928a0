"""``pointloc calibrate``: stereo calibration from chessboard views or a Rubik's cube (chapter 1).

::

    pointloc calibrate chessboard --left 'left*.jpg' --right 'right*.jpg' --pattern 9x6 \\
        --square 0.025 --out rig.json [--fix-aspect-ratio] [--json]
    pointloc calibrate chessboard --live --left SRC --right SRC --pattern 9x6 --square 0.025 \\
        --out rig.json [--poses 12] [--min-move 0.05]
    pointloc calibrate cube --left L.png --right R.png [--points FILE] --out rig.json \\
        [--distortion none|k1|k1k2] [--json]

The rig file is :func:`pointloc.camera.save_rig`'s format (loads back with
:func:`pointloc.camera.load_rig`) with ``rms``, ``left``/``right`` (``K``, ``dist``, ...),
``R``, ``T`` and ``baseline_m``; ``--json`` prints the same object on stdout.

``chessboard --live``: ``--left``/``--right`` are sources (camera index, video file or
image-sequence pattern) read as timestamp-paired pairs; a pair is kept when the board is found in
both images in a new pose (its four outer corners moved on average more than ``--min-move`` of
the image diagonal from every kept view), until ``--poses`` views are kept, then the pair is
calibrated from them (:func:`pointloc.live.collect_chessboard_views`). At the end of the streams
or on Ctrl-C it calibrates from the views kept so far (at least 3).
"""
from __future__ import annotations

import argparse
import glob
import json
from pathlib import Path
from typing import Any

from .._fs import check_output_file
from ..errors import DataFileError, InputError


def register(sub: Any) -> None:
    p = sub.add_parser(
        "calibrate",
        help="calibrate a stereo pair (chessboard views or a Rubik's cube)",
        description="Stereo calibration: Zhang's method on chessboard views (OpenCV), or a DLT on "
        "the sticker corners of a Rubik's cube (automatic detection, or hand-picked points).",
    )
    csub = p.add_subparsers(dest="target", metavar="TARGET")
    p.set_defaults(func=lambda a: (p.print_help(), 0)[1])

    pc = csub.add_parser("chessboard", help="Zhang calibration from chessboard image pairs",
                         description="Calibrate each camera with cv2.calibrateCamera, then the pair "
                         "with cv2.stereoCalibrate (CALIB_FIX_INTRINSIC).")
    pc.add_argument("--left", nargs="+", required=True, metavar="GLOB",
                    help="left images (files or quoted glob patterns)")
    pc.add_argument("--right", nargs="+", required=True, metavar="GLOB",
                    help="right images, paired with the left ones in sorted order")
    pc.add_argument("--pattern", default="9x6", help="inner corners COLSxROWS (default 9x6)")
    pc.add_argument("--square", type=float, default=0.025, help="square side in metres (default 0.025)")
    pc.add_argument("--fix-aspect-ratio", action="store_true",
                    help="fx = fy (CALIB_FIX_ASPECT_RATIO, as OpenCV's published intrinsics)")
    pc.add_argument("--out", required=True, help="rig JSON file to write")
    pc.add_argument("--json", action="store_true", help="print the calibration as JSON")
    pc.add_argument("--live", action="store_true",
                    help="--left/--right are live sources (camera index, video file or image-sequence "
                    "pattern): grab views until the board has been seen in --poses poses")
    pc.add_argument("--poses", type=int, default=12, metavar="N",
                    help="with --live: distinct board poses to collect (default 12)")
    pc.add_argument("--min-move", type=float, default=0.05, metavar="F",
                    help="with --live: a new pose moves the board's outer corners by this fraction of "
                    "the image diagonal on average (default 0.05)")
    pc.set_defaults(func=_chessboard)

    pk = csub.add_parser("cube", help="DLT calibration from one stereo view of a Rubik's cube",
                         description="Detect the cube's sticker corners in both images (or read "
                         "hand-picked points), DLT + RQ + Levenberg-Marquardt per camera, stereo "
                         "extrinsics from the two cube poses.")
    pk.add_argument("--left", type=Path, required=True, metavar="IMG", help="left image")
    pk.add_argument("--right", type=Path, required=True, metavar="IMG", help="right image")
    pk.add_argument("--points", type=Path, metavar="FILE",
                    help="hand-picked points: one per line 'X Y Z u_left v_left u_right v_right' "
                    "(m, px), '#' comments; default: detect the sticker corners automatically")
    pk.add_argument("--cube-size", type=float, default=None,
                    help="cube edge in metres for automatic detection, stickers in standard "
                    "proportions (default 0.057, the standard and studio cube)")
    pk.add_argument("--distortion", choices=["none", "k1", "k1k2"], default="none",
                    help="radial distortion terms to estimate (default none)")
    pk.add_argument("--out", required=True, help="rig JSON file to write")
    pk.add_argument("--json", action="store_true", help="print the calibration as JSON")
    pk.set_defaults(func=_cube)


def _expand(patterns: list[str], side: str) -> list[str]:
    files: list[str] = []
    for pat in patterns:
        if any(c in pat for c in "*?["):
            hits = sorted(glob.glob(pat))
            if not hits:
                raise DataFileError(pat, f"no {side} image matches this pattern")
            files += hits
        else:
            if not Path(pat).is_file():
                raise DataFileError(pat, "no such file")
            files.append(pat)
    return files


def _report(calib: Any, args: argparse.Namespace) -> int:
    from ..calibration import save_calibration

    save_calibration(args.out, calib)
    d = calib.to_dict()
    d["out"] = str(args.out)
    if args.json:
        print(json.dumps(d, indent=2))
        return 0
    rig = calib.rig
    print(f"method {calib.method}, {calib.n_views} view(s), RMS reprojection error {calib.rms_px:.4f} px")
    for name, cam, c in (("left", rig.left, calib.left), ("right", rig.right, calib.right)):
        print(f"{name:5s}: fx {cam.fx:.2f} fy {cam.fy:.2f} cx {cam.cx:.2f} cy {cam.cy:.2f} px, "
              f"dist {' '.join(f'{v:.4g}' for v in cam.dist)}, RMS {c.rms_px:.4f} px")
    T = rig.T
    print(f"T = [{T[0]:.5f}, {T[1]:.5f}, {T[2]:.5f}] m, baseline {rig.baseline * 1000:.2f} mm")
    print(f"wrote {args.out}")
    return 0


def _chessboard(args: argparse.Namespace) -> int:
    from ..calibration_chessboard import calibrate_chessboard_stereo

    check_output_file(args.out, "--out")
    if not args.square > 0:
        raise InputError(f"--square must be positive, got {args.square}")
    if args.live:
        return _chessboard_live(args)
    left = _expand(args.left, "left")
    right = _expand(args.right, "right")
    if len(left) != len(right):
        raise InputError(f"--left gives {len(left)} images but --right gives {len(right)}")
    calib = calibrate_chessboard_stereo(left, right, args.pattern, args.square,
                                        fix_aspect_ratio=args.fix_aspect_ratio)
    return _report(calib, args)


def _chessboard_live(args: argparse.Namespace) -> int:
    """``--live``: views grabbed from two sources (``--out`` was checked by :func:`_chessboard`)."""
    import sys

    from ..calibration_chessboard import calibrate_chessboard_stereo
    from ..live import StereoCapture, collect_chessboard_views, stop_on_interrupt

    if len(args.left) != 1 or len(args.right) != 1:
        raise InputError("with --live, --left and --right take one source each")
    if args.poses < 3:
        raise InputError(f"--poses must be at least 3, got {args.poses}")
    if not 0 <= args.min_move < 1:
        raise InputError(f"--min-move must be a fraction in [0, 1), got {args.min_move}")
    with StereoCapture(args.left[0], args.right[0]) as cap, stop_on_interrupt() as stop:
        lefts, rights, seen = collect_chessboard_views(cap, args.pattern, args.poses, args.min_move, stop=stop)
    print(f"chessboard seen in {len(lefts)} distinct pose(s) of {seen} pair(s)", file=sys.stderr)
    calib = calibrate_chessboard_stereo(lefts, rights, args.pattern, args.square,
                                        fix_aspect_ratio=args.fix_aspect_ratio)
    return _report(calib, args)


def _cube(args: argparse.Namespace) -> int:
    from ..calibration_cube import calibrate_cube_images

    check_output_file(args.out, "--out")
    calib = calibrate_cube_images(args.left, args.right, points_file=args.points,
                                  cube_size_m=args.cube_size, distortion=args.distortion)
    return _report(calib, args)
