"""``pointloc locate``: the object a person points at, from a stereo pair (chapters 2, 3, 5).

::

    pointloc locate --left L.png --right R.png --rig rig.json [--eye right|left]
        [--fingertip axis|boundary] [--skin adaptive|report] [--los 3d|2d] [--json]

Runs :func:`pointloc.pipeline.locate_files`. A scene without a face, eye, hand or target is a
normal result (exit 0) with ``status`` ``no-face``, ``no-eye``, ``no-hand`` or ``no-target``; an
unreadable file or a rig that does not fit the images is an error (exit 2). ``--json`` prints
``status``, ``face`` [x, y, w, h], ``eye`` [u, v], ``fingertip`` [u, v], ``target`` (``pixel``,
``pixel_right``, ``disparity_px``, ``position_m`` [X, Y, Z] left camera frame, ``distance_m``,
``label``) and ``timing_ms`` per stage.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any


def register(sub: Any) -> None:
    p = sub.add_parser(
        "locate",
        help="find the object a person points at, and its 3D position",
        description="Face, eye, hand and fingertip in the left image; the line of sight from the "
        "eye through the fingertip; the first object it meets; the match on the epipolar line in "
        "the right image, disparity and triangulation.",
    )
    p.add_argument("--left", type=Path, required=True, metavar="IMG", help="left image")
    p.add_argument("--right", type=Path, required=True, metavar="IMG", help="right image")
    p.add_argument("--rig", type=Path, required=True, metavar="JSON",
                   help="stereo rig (pointloc calibrate's output, or a sample's rig.json)")
    p.add_argument("--eye", choices=["right", "left"], default="right",
                   help="the subject's eye the line of sight starts from (default right)")
    p.add_argument("--fingertip", choices=["axis", "boundary"], default="axis",
                   help="fingertip method: principal axis (default) or the report's boundary")
    p.add_argument("--skin", choices=["adaptive", "report"], default="adaptive",
                   help="skin model learnt from the face (default) or the report's thresholds")
    p.add_argument("--los", choices=["3d", "2d"], default="3d",
                   help="pick the target with the 3D line of sight (default) or the 2D line")
    p.add_argument("--json", action="store_true", help="machine-readable output on stdout")
    p.set_defaults(func=_run)


def _fmt(v: Any, nd: int = 1) -> str:
    if v is None:
        return "-"
    return "[" + ", ".join(f"{x:.{nd}f}" for x in v) + "]"


def _run(args: argparse.Namespace) -> int:
    from ..pipeline import locate_files
    from ._args import read_colour_image

    read_colour_image(args.left, "--left")
    read_colour_image(args.right, "--right")
    res = locate_files(args.left, args.right, args.rig, eye_side=args.eye,
                       fingertip_method=args.fingertip, skin=args.skin, los_method=args.los)
    d = res.to_dict()
    if args.json:
        print(json.dumps(d, indent=2))
        return 0
    print(f"status     {d['status']}")
    print(f"face       {d['face'] if d['face'] is not None else '-'}  (x, y, w, h px)")
    print(f"eye        {_fmt(d['eye'])} px")
    print(f"fingertip  {_fmt(d['fingertip'])} px")
    t = d["target"]
    if t is not None:
        print(f"target     {t['label']} at {_fmt(t['pixel'])} px (left), {_fmt(t['pixel_right'])} px (right)")
        if t.get("position_m") is not None:
            print(f"           disparity {t['disparity_px']:.2f} px, position {_fmt(t['position_m'], 3)} m, "
                  f"distance {t['distance_m']:.3f} m  (chosen by the {t['method']} line of sight)")
    print("timing     " + ", ".join(f"{k} {v:.1f} ms" for k, v in d["timing_ms"].items()))
    return 0
