"""``pointloc disparity``: dense disparity of a rectified pair with OpenCV SGBM (chapter 5).

Writes a float32 ``.npy`` (H, W) of disparities ``u_left - u_right`` in pixels with NaN where
unknown; ``--wls`` adds the contrib weighted-least-squares filter.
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
        description="Dense disparity (OpenCV SGBM) of a rectified pair; float32 .npy, NaN = unknown.",
    )
    p.add_argument("left", type=Path, help="left image (rectified)")
    p.add_argument("right", type=Path, help="right image (rectified, same size)")
    p.add_argument("--max-disparity", type=int, required=True, metavar="N",
                   help="largest disparity searched, pixels")
    p.add_argument("--min-disparity", type=int, default=0, metavar="N",
                   help="smallest disparity, pixels (default 0)")
    p.add_argument("--block-size", type=int, default=5, metavar="PX", help="odd block size (default 5)")
    p.add_argument("--wls", action="store_true", help="apply the WLS filter (smooths and fills holes)")
    p.add_argument("--out", type=Path, required=True, metavar="FILE", help="output .npy file")
    p.add_argument("--json", action="store_true", help="print a machine-readable summary")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if args.out.suffix.lower() != ".npy":
        raise InputError(f"--out must be a .npy file, got {args.out}")
    check_output_file(args.out, "--out")
    left = read_image(args.left, "gray")
    right = read_image(args.right, "gray")
    if left.shape != right.shape:
        raise InputError(
            f"left and right images differ in size: {left.shape[1]}x{left.shape[0]} "
            f"({args.left}) vs {right.shape[1]}x{right.shape[0]} ({args.right})"
        )
    disp = depth.dense_disparity(left, right, args.max_disparity, args.min_disparity,
                                 block_size=args.block_size, wls=args.wls)
    buf = _io.BytesIO()
    np.save(buf, disp.astype(np.float32))
    atomic_write_bytes(args.out, buf.getvalue())
    valid = np.isfinite(disp)
    summary = {
        "out": str(args.out),
        "width": int(disp.shape[1]),
        "height": int(disp.shape[0]),
        "valid_fraction": float(valid.mean()),
        "min_px": float(np.nanmin(disp)) if valid.any() else None,
        "max_px": float(np.nanmax(disp)) if valid.any() else None,
    }
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print(f"wrote {args.out}: {summary['width']}x{summary['height']} float32, "
              f"{100 * summary['valid_fraction']:.1f} % known")
    return 0
