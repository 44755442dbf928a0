"""``pointloc people``: detect people in depth frames, clouds and RealSense recordings (ch. 6).

::

    pointloc people INPUT... [--intrinsics fx,fy,cx,cy] [--depth-scale S] [--floor a,b,c,d]
                    [--repeat N] [--json] [--out DIR] [--scheduler ADDRESS] [--workers N]
                    [--track] [--classifier model|rules|none] [--hog] [--method grid|report]
                    [--backend B] [--truth]

INPUT: 16-bit depth PNGs or PGMs (with ``--intrinsics`` or an ``intrinsics.json`` beside them), PCD/PLY
clouds, ``.bag``/``.db3`` RealSense recordings, studio sample folders (or a dataset folder of
them), or ``realsense`` for a live camera. With ``--json`` one JSON object per frame goes to
stdout (``source``, ``frame``, ``status``, ``count``, ``people`` [``id``, ``position_m``,
``height_m``, ``points``, ``confidence``...], ``floor`` [a, b, c, d], ``timing_ms``); otherwise a
line per frame. Many files run in parallel on Dask (local processes, or ``--scheduler``).
``--out DIR`` also writes ``DIR/detections.jsonl`` and ``DIR/summary.json``.

Notebook: ``notebooks/06-human-detection.ipynb``.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any

from ..errors import InputError
from ._args import parse_numbers

__all__ = ["register", "run"]


def register(subparsers: Any) -> None:
    """Add the ``people`` subcommand."""
    p = subparsers.add_parser(
        "people",
        help="detect people in depth frames, point clouds or RealSense recordings",
        description="Detect people (position on the floor, height) in depth frames: conversion, "
        "6 m cut-off, 5 cm voxel grid, RANSAC floor, height filter, Euclidean clustering, "
        "head sub-clustering and shape checks.",
    )
    p.add_argument("inputs", nargs="+", metavar="INPUT",
                   help="depth PNG or PGM, PCD/PLY cloud, .bag/.db3 recording, sample folder, or 'realsense'")
    p.add_argument("--intrinsics", metavar="fx,fy,cx,cy", help="pinhole intrinsics of PNG frames (pixels)")
    p.add_argument("--depth-scale", type=float, metavar="S", help="metres per depth unit of PNG frames")
    p.add_argument("--floor", metavar="a,b,c,d", help="known floor plane (camera frame, metres); no RANSAC")
    p.add_argument("--repeat", type=int, default=1, metavar="N", help="run each frame N times, report median timings")
    p.add_argument("--json", action="store_true", help="one JSON object per frame on stdout")
    p.add_argument("--out", metavar="DIR", help="also write DIR/detections.jsonl and DIR/summary.json")
    p.add_argument("--scheduler", metavar="ADDRESS", help="address of an existing Dask scheduler")
    p.add_argument("--workers", type=int, metavar="N", help="local Dask worker processes (default: up to 2)")
    p.add_argument("--track", action="store_true", help="track people across the list of input files")
    p.add_argument("--config", default="", help="people config: a JSON file (PeopleConfig.to_json) or the name "
                   "of one beside the models (default: the built-in settings)")
    p.add_argument("--classifier", choices=("model", "rules", "none"), default=None,
                   help="how people are told from human-sized things (default: model)")
    p.add_argument("--method", choices=("grid", "report"), default=None,
                   help="our floor-grid chain (default) or the report's 3D chain (baseline)")
    p.add_argument("--hog", action="store_true", help="add OpenCV's HOG check on the colour image when present")
    p.add_argument("--backend", choices=("auto", "pyrealsense2", "rosbags"), default="auto",
                   help="RealSense recording reader")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--truth", action="store_true",
                   help="score sample folders against their truth.json (studio or real layout): precision, "
                   "recall, false people per frame, the misses")
    p.set_defaults(func=run)


def _line(d: dict[str, Any]) -> str:
    t = d.get("timing_ms", {}).get("total")
    head = f"{d['source']} [{d['frame']}]"
    if d.get("status") != "ok":
        return f"{head}: {d.get('status')}: {d.get('message', '')}"
    ppl = "; ".join(
        f"#{p['id']} at ({p['position_m'][0]:+.2f}, {p['position_m'][1]:+.2f}, {p['position_m'][2]:.2f}) m, "
        f"{p['height_m']:.2f} m tall, conf {p['confidence']:.2f}"
        for p in d["people"]
    )
    return f"{head}: {d['count']} people" + (f": {ppl}" if ppl else "") + (f" ({t:.1f} ms)" if t is not None else "")


def run(args: argparse.Namespace) -> int:
    """Handler of ``pointloc people``; returns the exit status (0, or 2 for bad input)."""
    from ..humans.batch import run_inputs
    from ..humans.stages import Plane

    if args.repeat < 1:
        raise InputError(f"--repeat must be >= 1, got {args.repeat}")
    if args.workers is not None and args.workers < 1:
        raise InputError(f"--workers must be at least 1, got {args.workers}")
    intr = parse_numbers(args.intrinsics, "--intrinsics", (4,)) if args.intrinsics is not None else None
    if args.depth_scale is not None and not args.depth_scale > 0:
        raise InputError(f"--depth-scale must be > 0, got {args.depth_scale}")
    from ..humans.config import PeopleConfig, load_config

    base = load_config(args.config) if args.config else PeopleConfig()
    cfg = base.replace(method=args.method or base.method,
                       classifier={"kind": args.classifier or base.classifier.kind,
                                   "hog": bool(args.hog or base.classifier.hog)})
    kw: dict[str, Any] = {"config": cfg}
    if args.floor is not None:
        kw["floor"] = _floor(Plane.from_coefficients(parse_numbers(args.floor, "--floor", (4,))), args.floor)
    if args.truth:
        return _score(args, kw, intr)
    out_dir = Path(args.out) if args.out is not None else None
    if out_dir is not None:
        from .._fs import check_output_dir

        check_output_dir(out_dir, "--out")
    records: list[dict[str, Any]] = []
    errors = 0
    interrupted = False
    try:
        for d in run_inputs(args.inputs, kw, intrinsics=intr, depth_scale=args.depth_scale, repeat=args.repeat,
                            track=args.track, scheduler=args.scheduler, workers=args.workers,
                            progress=not args.no_progress, backend=args.backend):
            records.append(d)  # before printing: a frame shown is a frame saved, even after Ctrl-C
            if d.get("status") == "error":
                errors += 1
                print(f"pointloc people: error: {d.get('message')}", file=sys.stderr)
            if args.json:
                print(json.dumps(d), flush=True)
            else:
                print(_line(d), flush=True)
    except KeyboardInterrupt:
        interrupted = True
        raise
    finally:  # also after Ctrl-C or an error: the frames done are saved
        if out_dir is not None and (records or not sys.exc_info()[0]):
            _save(out_dir, records, errors, interrupted)
    return 2 if errors else 0


def _floor(plane: Any, text: str) -> Any:
    """``plane`` (normal turned up) if the camera is above it on a floor, not a wall."""
    if not plane.d > 0:
        raise InputError(f"--floor {text}: the camera would be {-plane.d:.3g} m below that floor; give the floor "
                         "under the camera, normal up (camera -y) and d = camera height, e.g. 0,-1,0,1.45")
    if plane.angle_deg > 75:
        raise InputError(f"--floor {text}: the normal is {plane.angle_deg:.0f} deg off the camera's up axis (-y); "
                         "that is a wall, not a floor under the camera")
    return plane


def _save(out_dir: Path, records: list[dict[str, Any]], errors: int, interrupted: bool) -> None:
    """Write ``detections.jsonl`` and ``summary.json`` (atomically) into ``out_dir``."""
    from .._fs import atomic_write_text

    atomic_write_text(out_dir / "detections.jsonl", "".join(json.dumps(r) + "\n" for r in records))
    ok = [r for r in records if r.get("status") == "ok"]
    totals = sorted(r["timing_ms"]["total"] for r in ok if "total" in r.get("timing_ms", {}))
    summary = {
        "frames": len(records),
        "ok": len(ok),
        "no_floor": sum(r.get("status") == "no-floor" for r in records),
        "errors": errors,
        "people": sum(r["count"] for r in records),
        "median_total_ms": totals[len(totals) // 2] if totals else None,
        "interrupted": interrupted,
    }
    atomic_write_text(out_dir / "summary.json", json.dumps(summary, indent=2) + "\n")


def _score(args: argparse.Namespace, kw: dict[str, Any], intr: Any) -> int:
    """``--truth``: the report of :func:`pointloc.humans.evaluate.report_lines` (``--json``: the summary)."""
    from dataclasses import asdict

    from ..humans.evaluate import evaluate_inputs, report_lines, summarize

    other = [o for o, on in (("--out", args.out), ("--track", args.track), ("--repeat", args.repeat > 1),
                             ("--scheduler", args.scheduler)) if on]
    if other:
        raise InputError(f"--truth scores sample folders one by one; it does not take {', '.join(other)}")
    scores = evaluate_inputs(args.inputs, kw, intr, args.depth_scale, progress=not args.no_progress)
    if args.json:
        doc = {"summary": summarize(scores), "frames": [asdict(s) for s in scores]}
        print(json.dumps(_nan_to_null(doc), allow_nan=False))
    else:
        print("\n".join(report_lines(scores)))
    return 0


def _nan_to_null(obj: Any) -> Any:
    """``obj`` with every NaN or infinite float (an undefined precision, recall or median) as None,
    so that ``--json`` writes valid JSON (null)."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _nan_to_null(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_nan_to_null(v) for v in obj]
    return obj
