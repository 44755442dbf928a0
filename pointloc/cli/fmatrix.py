"""``pointloc fmatrix``: estimate a fundamental matrix from a match file (chapter 4).

The file has one match per line, ``x1 y1 x2 y2`` (left pixel, right pixel), ``#`` comments.
Prints F (``x2^T F x1 = 0``), the number of inliers and the median symmetric epipolar distance
(over the inliers), or the same as JSON with ``--json``.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import numpy as np

from .. import fmatrix
from ..errors import InputError

METHODS = ("eight-point", "normalized", "ransac")


def register(sub: Any) -> None:
    p = sub.add_parser(
        "fmatrix", help="fundamental matrix from point matches (chapter 4)",
        description="Estimate F (x2^T F x1 = 0, OpenCV's convention) from a file of matches "
        "'x1 y1 x2 y2' (one per line, # comments).",
    )
    p.add_argument("--matches", type=Path, required=True, metavar="FILE", help="match file")
    p.add_argument("--method", choices=METHODS, default="normalized",
                   help="eight-point (the report's plain version), normalized (Hartley, default) "
                   "or ransac (robust to outliers)")
    p.add_argument("--threshold", type=float, default=1.0, metavar="PX",
                   help="RANSAC inlier threshold, pixels (default 1.0)")
    p.add_argument("--seed", type=int, default=0, help="RANSAC seed (default 0)")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    x1, x2 = fmatrix.load_matches(args.matches)
    if args.method == "ransac":
        if not args.threshold > 0:
            raise InputError(f"--threshold must be positive, got {args.threshold}")
        F, inliers = fmatrix.ransac(x1, x2, args.threshold, seed=args.seed)
    else:
        F = fmatrix.eight_point(x1, x2, normalize=args.method == "normalized")
        inliers = np.ones(len(x1), dtype=bool)
    d = fmatrix.symmetric_epipolar_distance(F, x1, x2)
    med = float(np.median(d[inliers]))
    if args.json:
        print(json.dumps({
            "F": F.tolist(),
            "inliers": inliers.astype(bool).tolist(),
            "inlier_count": int(inliers.sum()),
            "median_epipolar_px": med,
            "method": args.method,
            "matches": len(x1),
        }, indent=2))
        return 0
    print(f"method: {args.method}   matches: {len(x1)}   inliers: {int(inliers.sum())}")
    print("F (x2^T F x1 = 0, unit norm):")
    for row in F:
        print("  " + "  ".join(f"{v: .6e}" for v in row))
    print(f"median symmetric epipolar distance: {med:.4f} px")
    return 0
