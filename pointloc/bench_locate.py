"""Timing of the ``locate`` pipeline per stage (``pointloc bench``; chapters 2, 3 and 5).

:func:`bench_locate` runs :func:`pointloc.pipeline.locate` on stereo samples several times,
with OpenCV on one thread (the budget is one core), and returns one row per stage with the
median and the 90th percentile in milliseconds; the lead's ``pointloc bench`` prints them.
"""
from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from .errors import InputError
from .pipeline import locate

__all__ = ["bench_locate", "bench_section", "STAGES"]

#: Stages of :func:`pointloc.pipeline.locate`, in order (``total`` last).
STAGES = ("face_eye", "hand", "rectify", "stereo", "los", "triangulate", "total")


def bench_locate(samples: Sequence[Any], repeats: int = 5, warmup: int = 1, threads: int = 1,
                 **locate_kwargs: Any) -> list[dict[str, Any]]:
    """Per-stage wall time of :func:`pointloc.pipeline.locate`.

    Parameters
    ----------
    samples : sequence of StereoSample (or objects with ``left``, ``right``, ``rig``)
    repeats : int
        Timed runs per sample.
    warmup : int
        Untimed runs first (cascade loading, rectification maps).
    threads : int
        ``cv2.setNumThreads`` during the benchmark (restored afterwards).
    **locate_kwargs
        Passed to :func:`locate`.

    Returns
    -------
    list of dict
        One row per stage of :data:`STAGES`: ``stage``, ``median_ms``, ``p90_ms``, ``mean_ms``,
        ``runs`` (number of timed runs that reached the stage), plus a last row
        ``{"stage": "image", "width": W, "height": H, "samples": n, "repeats": r}``.
    """
    import cv2

    if repeats < 1:
        raise InputError(f"repeats must be >= 1, got {repeats}")
    if not samples:
        raise InputError("bench_locate needs at least one sample")
    old = cv2.getNumThreads()
    cv2.setNumThreads(int(threads))
    times: dict[str, list[float]] = {s: [] for s in STAGES}
    try:
        for smp in samples:
            for _ in range(warmup):
                locate(smp.left, smp.right, smp.rig, **locate_kwargs)
            for _ in range(repeats):
                r = locate(smp.left, smp.right, smp.rig, **locate_kwargs)
                for k, v in r.timing_ms.items():
                    times.setdefault(k, []).append(float(v))
    finally:
        cv2.setNumThreads(old)
    rows = []
    for st in STAGES:
        v = np.asarray(times.get(st, []), float)
        rows.append({
            "stage": st,
            "median_ms": float(np.median(v)) if len(v) else float("nan"),
            "p90_ms": float(np.percentile(v, 90)) if len(v) else float("nan"),
            "mean_ms": float(v.mean()) if len(v) else float("nan"),
            "runs": int(len(v)),
        })
    H, W = samples[0].left.shape[:2]
    rows.append({"stage": "image", "width": int(W), "height": int(H), "samples": len(samples), "repeats": int(repeats)})
    return rows


def bench_section(quick: bool = False) -> list[dict[str, Any]]:
    """The ``locate`` section of ``pointloc bench``: :func:`bench_locate` on the bundled
    ``pointing-30`` trials (``quick``: the first 6 trials, one timed run each; else all 30,
    three timed runs each)."""
    from . import datasets

    samples = datasets.load("pointing-30")
    if quick:
        samples = samples[:6]
    return bench_locate(samples, repeats=1 if quick else 3, warmup=1)
