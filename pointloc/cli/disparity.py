"""``pointloc disparity``: dense disparity of a rectified pair (chapter 5).

By default our refined semi-global matcher (:func:`pointloc.depth.sgm_refined_disparity`,
disparity range from a coarse pass, or from ``--rig`` and ``--depth-range``); ``--matcher
sgbm`` runs OpenCV's SGBM (``--wls`` adds the contrib weighted-least-squares filter). Writes a
float32 ``.npy`` (H, W) of disparities ``u_left - u_right`` in pixels with NaN where unknown,
beside it ``NAME.confidence.npy`` (0..1; SGBM: 1 where known) and ``NAME.png``, the map
colour-mapped with a colour bar (depth in metres when the rig is known).
"""
from __future__ import annotations

import argparse
import io as _io
import json
from pathlib import Path
from typing import Any

import numpy as np

from .. import depth
from .._fs import check_output_file
from ..errors import InputError
from ..io import atomic_write_bytes, read_image


def register(sub: Any) -> None:
    p = sub.add_parser(
        "disparity", help="dense disparity of a rectified stereo pair (chapter 5)",
        description="Dense disparity of a rectified pair (our refined semi-global matcher, or OpenCV SGBM); "
                    "float32 .npy, NaN = unknown, plus its confidence and a colour-mapped PNG.",
    )
    p.add_argument("left", type=Path, help="left image (rectified)")
    p.add_argument("right", type=Path, help="right image (rectified, same size)")
    p.add_argument("--matcher", choices=("refined", "sgbm"), default="refined",
                   help="refined: our semi-global matcher (default); sgbm: OpenCV's")
    p.add_argument("--max-disparity", type=int, default=None, metavar="N",
                   help="largest disparity searched, pixels, below the image width (default: from --rig and "
                        "--depth-range, else a coarse pass)")
    p.add_argument("--min-disparity", type=int, default=None, metavar="N",
                   help="smallest disparity, pixels (default 0 with --max-disparity)")
    p.add_argument("--rig", type=Path, default=None, metavar="FILE",
                   help="rectified rig (.json): depth in metres in the PNG, range from --depth-range")
    p.add_argument("--depth-range", type=float, nargs=2, default=None, metavar=("NEAR", "FAR"),
                   help="nearest and farthest depth, metres (with --rig)")
    p.add_argument("--block-size", type=int, default=5, metavar="PX", help="SGBM's odd block size (default 5)")
    p.add_argument("--wls", action="store_true", help="SGBM: apply the WLS filter (smooths and fills holes)")
    p.add_argument("--out", type=Path, required=True, metavar="FILE", help="output .npy file")
    p.add_argument("--json", action="store_true", help="print a machine-readable summary")
    p.set_defaults(func=run)


def _save_npy(path: Path, a: np.ndarray) -> None:
    buf = _io.BytesIO()
    np.save(buf, a.astype(np.float32))
    atomic_write_bytes(path, buf.getvalue())


def _check_writable(out: Path) -> None:
    if out.suffix.lower() != ".npy":
        raise InputError(f"--out must be a .npy file, got {out}")
    check_output_file(out, "--out")


def _range(args: argparse.Namespace, rig: Any, left: np.ndarray) -> tuple[int | None, int | None]:
    width = left.shape[1]
    if args.max_disparity is not None:
        lo = 0 if args.min_disparity is None else args.min_disparity
        try:
            return depth.check_disparity_range(lo, args.max_disparity, width)
        except InputError as e:
            raise InputError(f"--max-disparity/--min-disparity: {e}") from None
    if args.min_disparity is not None:
        raise InputError("--min-disparity needs --max-disparity")
    if args.depth_range is not None:
        if rig is None:
            raise InputError("--depth-range needs --rig")
        return depth.disparity_range(left, rig=rig, depth_range=tuple(args.depth_range))
    return None, None


def run(args: argparse.Namespace) -> int:
    _check_writable(args.out)
    rig = None
    if args.rig is not None:
        from ..camera import load_rig

        rig = load_rig(args.rig)
    left = read_image(args.left, "rgb")
    right = read_image(args.right, "rgb")
    if left.shape != right.shape:
        raise InputError(
            f"left and right images differ in size: {left.shape[1]}x{left.shape[0]} "
            f"({args.left}) vs {right.shape[1]}x{right.shape[0]} ({args.right})"
        )
    h, w = left.shape[:2]
    if rig is not None and rig.left.size != (w, h):
        raise InputError(f"--rig {args.rig}: cameras are {rig.left.width}x{rig.left.height} px, images {w}x{h} px")
    lo, hi = _range(args, rig, left)
    if args.matcher == "sgbm":
        if hi is None:
            lo, hi = depth.disparity_range(left, right)
        disp = depth.dense_disparity(left, right, hi, lo, block_size=args.block_size, wls=args.wls)
        conf = np.isfinite(disp).astype(np.float32)
    else:
        disp, conf = depth.sgm_refined_disparity(left, right, hi, lo, return_confidence=True)
    stem = args.out.with_suffix("")
    conf_path, png_path = Path(f"{stem}.confidence.npy"), Path(f"{stem}.png")
    _save_npy(args.out, disp)
    _save_npy(conf_path, conf)
    from ..viz.depth_map import depth_map_png

    f_px = T = None
    doffs = 0.0
    if rig is not None:
        f_px, T, doffs = float(rig.left.fx), float(rig.baseline), float(rig.right.cx - rig.left.cx)
    atomic_write_bytes(png_path, depth_map_png(disp, f_px, T, doffs, title=f"{args.left.name} ({args.matcher})"))
    valid = np.isfinite(disp)
    summary = {
        "out": str(args.out), "confidence": str(conf_path), "png": str(png_path), "matcher": args.matcher,
        "width": int(w), "height": int(h), "valid_fraction": float(valid.mean()),
        "min_px": float(np.nanmin(disp)) if valid.any() else None,
        "max_px": float(np.nanmax(disp)) if valid.any() else None,
    }
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print(f"wrote {args.out}: {w}x{h} float32, {100 * summary['valid_fraction']:.1f} % known "
              f"(+ {conf_path.name}, {png_path.name})")
    return 0
