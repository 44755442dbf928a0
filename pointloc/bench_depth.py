"""Timing and accuracy of epipolar matching on Motorcycle (``pointloc bench``; chapter 5).

:func:`bench_matching` runs :func:`pointloc.depth.match_along_epipolar` (rectified) with each
method on seeded textured pixels of scikit-image's Middlebury 2014 Motorcycle pair (the
semi-global ``support="sgm"`` row times one dense aggregation of the pair, whatever the number of
points, and the ``support="sgm-refined"`` row the left and right aggregations and the weighted
median of :func:`pointloc.depth.sgm_refined_disparity`) and times
OpenCV's semi-global matcher (:func:`pointloc.depth.dense_disparity`, one dense map of the
pair) in the same run as the peer; each row also gives the share of the points within 1 and
2 px of the ground truth. Run on one core by :func:`pointloc.bench.run_bench`.
"""
from __future__ import annotations

import time
from typing import Any

import numpy as np

from . import datasets
from . import depth as dp
from .errors import InputError

__all__ = ["METHODS", "bench_matching", "bench_section"]

#: label -> keyword arguments of :func:`pointloc.depth.match_along_epipolar` (rectified pairs).
METHODS: dict[str, dict[str, Any]] = {
    "adaptive NCC (9 px shift 4 + ASW 11, 35)": {"window": 9, "shift": 4, "support": "adaptive"},
    "semi-global census + NCC (dense, read at the points)": {"support": "sgm"},
    "semi-global refined: LR check + colour weighted median (dense)": {"support": "sgm-refined"},
    "box NCC 9 px shift 4": {"window": 9, "shift": 4},
    "box NCC 11 px": {"window": 11},
    "report SSD 11 px": {"window": 11, "score": "ssd"},
}


def bench_matching(n_points: int = 500, seed: int = 0, repeats: int = 1,
                   methods: dict[str, dict[str, Any]] | None = None) -> list[dict[str, Any]]:
    """Matching time per 1000 points and accuracy at Motorcycle's textured pixels.

    Parameters
    ----------
    n_points : int
        Textured pixels sampled (:func:`pointloc.depth.disparity_eval_masks`, 11 px window,
        ``margin`` 20 px) with ``seed``.
    seed : int
        Sampling seed.
    repeats : int
        Timed runs per method; the median is reported.
    methods : dict, optional
        Label -> keyword arguments; :data:`METHODS` by default.

    Returns
    -------
    list of dict
        One row per method and a last one for SGBM: ``method``, ``ms_per_1000_points`` (SGBM:
        ``ms_per_pair`` for the dense map), ``within_1px`` and ``within_2px`` (fractions).
    """
    if n_points < 1 or repeats < 1:
        raise InputError(f"n_points and repeats must be >= 1, got {n_points} and {repeats}")
    mc = datasets.motorcycle()
    gt = np.where(np.isfinite(mc.disparity), mc.disparity, np.nan).astype(np.float64)
    pts = dp.sample_pixels(dp.disparity_eval_masks(mc.left, gt, 11)["textured"], n_points, seed=seed, margin=20)
    iu, iv = pts[:, 0].astype(int), pts[:, 1].astype(int)
    truth = gt[iv, iu]
    rows = []
    for label, kw in (methods or METHODS).items():
        # warm up outside the timed runs (numba kernels compile or load on their first call)
        dp.match_along_epipolar(mc.left[:48, :96], mc.right[:48, :96], [[60.0, 24.0]], rectified=True,
                                max_disparity=16, **kw)
        times = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            m, _ = dp.match_along_epipolar(mc.left, mc.right, pts, rectified=True, max_disparity=80, **kw)
            times.append(time.perf_counter() - t0)
        e = np.abs(pts[:, 0] - m[:, 0] - truth)
        rows.append({"method": label, "points": len(pts),
                     "ms_per_1000_points": 1e6 * float(np.median(times)) / len(pts),
                     "within_1px": float(np.mean(e <= 1.0)), "within_2px": float(np.mean(e <= 2.0))})
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        D = dp.dense_disparity(mc.left, mc.right, max_disparity=80)
        times.append(time.perf_counter() - t0)
    e = np.abs(D[iv, iu] - truth)
    rows.append({"method": "OpenCV SGBM (dense map)", "points": len(pts), "ms_per_pair": 1e3 * float(np.median(times)),
                 "within_1px": float(np.mean(e <= 1.0)), "within_2px": float(np.mean(e <= 2.0))})
    return rows


def bench_section(quick: bool = False) -> list[dict[str, Any]]:
    """The ``depth`` section of ``pointloc bench``: :func:`bench_matching` over 500 textured
    Motorcycle pixels (``quick``: 100)."""
    return bench_matching(100 if quick else 500)
