"""Accuracy and time per pair of every stereo matcher on Motorcycle (``pointloc bench depth``;
chapter 5).

:func:`bench_matching` scores scikit-image's Middlebury 2014 Motorcycle pair (741x500 px,
ground truth) with each matcher, OpenCV's SGBM beside them in the same run (the peer of every
``x_sgbm`` ratio). Dense matchers (ours: the refined semi-global default, also on a 200x200 px
region of interest, and the plain semi-global one; SGBM with and without the WLS filter) are
scored over all textured pixels (:func:`pointloc.depth.disparity_eval_masks`); the window
matchers of :func:`pointloc.depth.match_along_epipolar` (the report's SSD among them) over
``n_points`` seeded textured pixels, their time per pair extrapolated from the time per point
to all textured pixels. Accuracy: ``within_1px`` and ``within_2px`` (unknown counts as a miss),
``bad_2`` (a disparity off by more than 2 px) and ``known`` (a disparity returned), shares of
the scored pixels. Run on one core by :func:`pointloc.bench.run_bench`; times are medians of
``repeats`` runs after a warm-up (the numba kernels compile or load on their first call).
"""
from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from . import datasets
from . import depth as dp
from .errors import InputError

__all__ = ["WINDOW_METHODS", "ROI", "bench_matching", "bench_section"]

#: label -> keyword arguments of :func:`pointloc.depth.match_along_epipolar` (rectified pairs).
WINDOW_METHODS: dict[str, dict[str, Any]] = {
    "adaptive NCC (9 px shift 4 + ASW 11, 35)": {"window": 9, "shift": 4, "support": "adaptive"},
    "box NCC 9 px shift 4": {"window": 9, "shift": 4},
    "box NCC 11 px": {"window": 11},
    "report SSD 11 px": {"window": 11, "score": "ssd"},
}
#: Region of interest (u, v, width, height) of the ``roi`` row: 200x200 px around the motorcycle.
ROI = (270, 150, 200, 200)
#: Disparity range of the rows that are given one (SGBM's, and ours beside it): 0..80 px.
MAX_DISPARITY = 80


def _timed(f: Callable[[], Any], repeats: int) -> tuple[Any, float]:
    out, times = None, []
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = f()
        times.append(time.perf_counter() - t0)
    return out, 1e3 * float(np.median(times))


def _scores(err: NDArray[np.float64]) -> dict[str, float]:
    known = np.isfinite(err)
    e = np.where(known, err, np.inf)
    return {"within_1px": float(np.mean(e <= 1.0)), "within_2px": float(np.mean(e <= 2.0)),
            "bad_2": float(np.mean(known & (e > 2.0))), "known": float(np.mean(known))}


def bench_matching(n_points: int = 500, seed: int = 0, repeats: int = 3,
                   window_methods: dict[str, dict[str, Any]] | None = None) -> list[dict[str, Any]]:
    """Accuracy and time per Motorcycle pair of every matcher, SGBM beside them.

    Parameters
    ----------
    n_points : int
        Textured pixels sampled (11 px window, ``margin`` 20 px) with ``seed`` for the window
        matchers.
    seed : int
        Sampling seed.
    repeats : int
        Timed runs of each dense matcher (medians); the window matchers run once.
    window_methods : dict, optional
        Label -> keyword arguments of the window matchers; :data:`WINDOW_METHODS` by default
        (``{}``: none).

    Returns
    -------
    list of dict
        One row per matcher: ``method``, ``scored`` (``"all textured"``, ``"N points"`` or
        ``"ROI textured"``), ``pixels`` scored, ``ms_per_pair`` (window matchers:
        extrapolated; the ROI row: the region), ``x_sgbm`` (that time over SGBM's),
        ``within_1px``, ``within_2px``, ``bad_2``, ``known``.
    """
    if n_points < 1 or repeats < 1:
        raise InputError(f"n_points and repeats must be >= 1, got {n_points} and {repeats}")
    mc = datasets.motorcycle()
    gt = np.where(np.isfinite(mc.disparity), mc.disparity, np.nan).astype(np.float64)
    textured = dp.disparity_eval_masks(mc.left, gt, 11)["textured"]
    n_textured = int(textured.sum())
    L, R = mc.left, mc.right
    # warm-ups outside the timed runs
    dp.sgm_refined_disparity(L[:64, :128], R[:64, :128], 16)
    dp.dense_disparity(L, R, MAX_DISPARITY)
    dense: list[tuple[str, Callable[[], Any]]] = [
        ("OpenCV SGBM (peer)", lambda: dp.dense_disparity(L, R, MAX_DISPARITY)),
        ("OpenCV SGBM + WLS", lambda: dp.dense_disparity(L, R, MAX_DISPARITY, wls=True)),
        ("ours: refined SGM, default (auto range)", lambda: dp.sgm_refined_disparity(L, R)),
        (f"ours: refined SGM, range 0..{MAX_DISPARITY}", lambda: dp.sgm_refined_disparity(L, R, MAX_DISPARITY)),
        ("ours: plain SGM census + NCC (numpy)", lambda: dp.sgm_disparity(L, R, MAX_DISPARITY)),
    ]
    rows: list[dict[str, Any]] = []
    for label, f in dense:
        D, ms = _timed(f, repeats if "numpy" not in label else 1)
        rows.append({"method": label, "scored": "all textured", "pixels": n_textured, "ms_per_pair": ms,
                     **_scores(np.abs(D - gt)[textured])})
    u, v, w, h = ROI
    D, ms = _timed(lambda: dp.sgm_refined_disparity(L, R, MAX_DISPARITY, roi=ROI), repeats)
    inside = np.zeros(textured.shape, bool)
    inside[v : v + h, u : u + w] = True
    rows.append({"method": f"ours: refined SGM, {w}x{h} px region", "scored": "ROI textured",
                 "pixels": int((textured & inside).sum()), "ms_per_pair": ms,
                 **_scores(np.abs(D - gt)[textured & inside])})
    methods = WINDOW_METHODS if window_methods is None else window_methods
    if methods:
        pts = dp.sample_pixels(textured, n_points, seed=seed, margin=20)
        truth = gt[pts[:, 1].astype(int), pts[:, 0].astype(int)]
        for label, kw in methods.items():
            dp.match_along_epipolar(L[:48, :96], R[:48, :96], [[60.0, 24.0]], rectified=True, max_disparity=16, **kw)
            (m, _), ms = _timed(lambda kw=kw: dp.match_along_epipolar(L, R, pts, rectified=True,
                                                                       max_disparity=MAX_DISPARITY, **kw), 1)
            rows.append({"method": label, "scored": f"{len(pts)} points", "pixels": len(pts),
                         "ms_per_pair": ms * n_textured / len(pts), **_scores(np.abs(pts[:, 0] - m[:, 0] - truth))})
    peer = rows[0]["ms_per_pair"]
    for r in rows:
        r["x_sgbm"] = r["ms_per_pair"] / peer
    keys = ("method", "scored", "pixels", "ms_per_pair", "x_sgbm", "within_1px", "within_2px", "bad_2", "known")
    return [{k: r[k] for k in keys} for r in rows]


def bench_section(quick: bool = False) -> list[dict[str, Any]]:
    """The ``depth`` section of ``pointloc bench``: :func:`bench_matching` (``quick``: 100
    points, one run each)."""
    return bench_matching(100 if quick else 500, repeats=1 if quick else 5)
