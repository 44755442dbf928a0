"""``pointloc locate``: the object a person points at, from a stereo pair (chapters 2, 3, 5).

::

    pointloc locate --left L.png --right R.png --rig rig.json [--eye right|left]
        [--fingertip axis|boundary] [--skin adaptive|report] [--los 3d|2d] [--json]

    pointloc locate --live --left SRC --right SRC --rig rig.json [--out overlay.avi]
        [--confirm N] [--max-pairs N]

Runs :func:`pointloc.pipeline.locate_files`. A scene without a face, eye, hand or target is a
normal result (exit 0) with ``status`` ``no-face``, ``no-eye``, ``no-hand`` or ``no-target``; an
unreadable file or a rig that does not fit the images is an error (exit 2). ``--json`` prints
``status``, ``face`` [x, y, w, h], ``eye`` [u, v], ``fingertip`` [u, v], ``target`` (``pixel``,
``pixel_right``, ``disparity_px``, ``position_m`` [X, Y, Z] left camera frame, ``distance_m``,
``label``) and ``timing_ms`` per stage.

``--live``: ``--left`` and ``--right`` are sources (camera index, video file or image-sequence
pattern such as ``left_%04d.png``) read as timestamp-paired stereo pairs; every pair is located
and printed as one JSON line on stdout (the keys above plus ``pair``, ``t_left_ms``,
``t_right_ms`` and ``confirmed``: the target once it stayed the same over ``--confirm`` pairs),
the frame rate goes to stderr, ``--out`` writes an overlay video, and Ctrl-C ends after the
current pair with everything so far saved (:mod:`pointloc.live`).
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
    p.add_argument("--left", type=Path, required=True, metavar="IMG",
                   help="left image (with --live: camera index, video file or image-sequence pattern)")
    p.add_argument("--right", type=Path, required=True, metavar="IMG",
                   help="right image (with --live: as --left)")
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
    add_live_arguments(p)
    p.set_defaults(func=_run)


def add_live_arguments(p: argparse.ArgumentParser) -> None:
    """The ``--live`` options shared by ``locate`` and ``run``."""
    from ..live import CONFIRM_FRAMES

    g = p.add_argument_group("live stereo (--live)")
    g.add_argument("--live", action="store_true",
                   help="read --left/--right as live sources and locate every pair (JSON lines on stdout)")
    g.add_argument("--out", type=Path, metavar="VIDEO", help="overlay video to write (.avi or .mp4)")
    g.add_argument("--confirm", type=int, default=CONFIRM_FRAMES, metavar="N",
                   help=f"pairs a target must stay the same over to be confirmed (default {CONFIRM_FRAMES})")
    g.add_argument("--max-pairs", type=int, metavar="N", help="stop after N pairs (default: end of the streams)")
    g.add_argument("--max-skew-ms", type=float, metavar="MS",
                   help="largest timestamp difference of a pair (default half a frame period)")


def run_live_command(args: argparse.Namespace, mission: Any = None, **locate_kwargs: Any) -> int:
    """``--live`` of ``locate`` and ``run``: :func:`pointloc.live.run_live` on the two sources."""
    import sys

    from ..camera import load_rig
    from ..errors import InputError
    from ..live import OverlayWriter, StereoCapture, run_live, stop_on_interrupt
    from ..viz.live import draw_overlay

    if args.confirm < 1:
        raise InputError(f"--confirm must be at least 1, got {args.confirm}")
    if args.max_pairs is not None and args.max_pairs < 1:
        raise InputError(f"--max-pairs must be at least 1, got {args.max_pairs}")
    rig = load_rig(args.rig)
    with StereoCapture(str(args.left), str(args.right), args.max_skew_ms) as cap:
        size = (rig.left.width, rig.left.height)
        video = OverlayWriter(args.out, cap.fps, size) if args.out is not None else None
        with stop_on_interrupt() as stop:
            s = run_live(cap, rig, lines=sys.stdout, video=video, overlay=draw_overlay, confirm_frames=args.confirm,
                         mission=mission and (lambda pair: mission(pair, rig)), stop=stop,
                         max_pairs=args.max_pairs, **locate_kwargs)
    per_cpu = s.pairs / s.cpu_seconds if s.cpu_seconds > 0 else 0.0
    stages = ", ".join(f"{k} {v:.1f}" for k, v in s.stage_ms.items() if k != "locate")
    print(f"{s.pairs} pairs in {s.seconds:.2f} s: {s.fps:.1f} pairs/s, {per_cpu:.1f} per CPU second; "
          f"CPU a pair: locate {s.stage_ms.get('locate', float('nan')):.1f} ms, the rest "
          f"{s.other_ms:.1f} ms ({stages} ms); locate {s.locate_ms:.1f} ms wall, median; "
          f"dropped {s.dropped[0]} left, {s.dropped[1]} right frame(s); {len(s.confirmed)} target(s) confirmed"
          + (f", {s.missions} mission(s)" if mission else "")
          + (f"; wrote {args.out}" if args.out is not None and s.pairs else "")
          + ("; interrupted" if s.interrupted else ""), file=sys.stderr)
    return 0


def _fmt(v: Any, nd: int = 1) -> str:
    if v is None:
        return "-"
    return "[" + ", ".join(f"{x:.{nd}f}" for x in v) + "]"


def _run(args: argparse.Namespace) -> int:
    from ..pipeline import locate_files
    from ._args import read_colour_image

    kwargs = dict(eye_side=args.eye, fingertip_method=args.fingertip, skin=args.skin, los_method=args.los)
    if args.live:
        return run_live_command(args, **kwargs)
    if args.out is not None:
        from ..errors import InputError

        raise InputError("--out (an overlay video) needs --live")
    read_colour_image(args.left, "--left")
    read_colour_image(args.right, "--right")
    res = locate_files(args.left, args.right, args.rig, **kwargs)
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
