"""Timing of the ``locate`` pipeline per stage beside an OpenCV peer (``pointloc bench``;
chapters 2, 3 and 5), and the spacing sweep on fresh studio trials (chapter 3,
``notebooks/03-line-of-sight.ipynb``).

:func:`bench_locate` runs :func:`pointloc.pipeline.locate` and :class:`OpenCVPeer` (Haar
cascades and a full-frame SGBM doing the same measuring steps) on stereo samples several times,
alternating, with OpenCV on one thread (the budget is one core), and returns one row per stage
with the median and the 90th percentile in milliseconds; ``pointloc bench`` prints them.
:func:`spacing_sweep` measures the rate of right targets against the gap between objects on
freshly generated trials (the bundled ``pointing-sweep`` has three per gap).
"""
from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from .errors import InputError
from .pipeline import STAGES, locate

__all__ = ["bench_locate", "bench_section", "spacing_sweep", "spacing_seed", "STAGES", "OpenCVPeer", "DEPTH_STAGES"]


#: Our stages that the peer's full-frame SGBM stands for (the depth of the eye, the fingertip and
#: the target): their sum is the ``depth_3d`` row.
DEPTH_STAGES = ("eye_3d", "fingertip_3d", "ray", "first_object", "triangulate")


class OpenCVPeer:
    """OpenCV alone doing :func:`pointloc.pipeline.locate`'s measuring steps on a pair: the
    frontal-face Haar cascade (``haarcascade_frontalface_alt2``, the whole equalised grey image,
    scale step 1.1, 3 neighbours, faces from 20 px) and the eye cascade in the upper half of the
    largest face; both images rectified (``cv2.remap``, maps made once per rig); and
    ``cv2.StereoSGBM`` (block 5) over the whole rectified pair for the disparities of
    ``locate``'s depths (0.3-6 m, at most half the image width), from which the eye, the
    fingertip and the target are read."""

    def __init__(self) -> None:
        import cv2

        self.face = cv2.CascadeClassifier(cv2.data.haarcascades + "haarcascade_frontalface_alt2.xml")
        self.eye = cv2.CascadeClassifier(cv2.data.haarcascades + "haarcascade_eye.xml")
        self._maps: dict[str, Any] = {}

    def _rect(self, rig: Any) -> Any:
        import json

        import cv2

        key = json.dumps(rig.to_dict(), sort_keys=True)
        if key not in self._maps:
            r = rig.rectify(alpha=0.0)
            fB = float(r.P1[0, 0]) * r.baseline_m
            d_lo = int(fB / 6.0)
            n_d = 16 * max(1, int(min(fB / 0.3, rig.left.width / 2) - d_lo) // 16)
            self._maps[key] = ([cv2.convertMaps(*m, cv2.CV_16SC2) for m in (r.maps_left, r.maps_right)],
                               cv2.StereoSGBM_create(minDisparity=d_lo, numDisparities=n_d, blockSize=5,
                                                     P1=8 * 3 * 25, P2=32 * 3 * 25, uniquenessRatio=10))
        return self._maps[key]

    def run(self, left: Any, right: Any, rig: Any) -> dict[str, float]:
        """Milliseconds of ``face_eye``, ``rectify``, ``depth_3d`` (the SGBM), ``total`` and
        ``cpu_total`` (the thread's CPU time)."""
        import time

        import cv2

        (ml, mr), sgbm = self._rect(rig)
        c0 = time.thread_time()
        t0 = time.perf_counter()
        g = cv2.equalizeHist(cv2.cvtColor(left, cv2.COLOR_RGB2GRAY))
        faces = self.face.detectMultiScale(g, scaleFactor=1.1, minNeighbors=3, minSize=(20, 20))
        if len(faces):
            x, y, w, h = max(faces, key=lambda f: f[2])
            self.eye.detectMultiScale(g[y:y + h // 2, x:x + w], scaleFactor=1.1, minNeighbors=3)
        t1 = time.perf_counter()
        L = cv2.remap(left, ml[0], ml[1], cv2.INTER_LINEAR)
        R = cv2.remap(right, mr[0], mr[1], cv2.INTER_LINEAR)
        t2 = time.perf_counter()
        sgbm.compute(cv2.cvtColor(L, cv2.COLOR_RGB2GRAY), cv2.cvtColor(R, cv2.COLOR_RGB2GRAY))
        t3 = time.perf_counter()
        return {"face_eye": (t1 - t0) * 1e3, "rectify": (t2 - t1) * 1e3, "depth_3d": (t3 - t2) * 1e3,
                "total": (t3 - t0) * 1e3, "cpu_total": (time.thread_time() - c0) * 1e3}


def bench_locate(samples: Sequence[Any], repeats: int = 5, warmup: int = 1, threads: int = 1,
                 peer: bool = True, **locate_kwargs: Any) -> list[dict[str, Any]]:
    """Per-stage wall time of :func:`pointloc.pipeline.locate`, beside :class:`OpenCVPeer`.

    Parameters
    ----------
    samples : sequence of StereoSample (or objects with ``left``, ``right``, ``rig``)
    repeats : int
        Timed runs per sample (ours and the peer's, alternating).
    warmup : int
        Untimed runs first (networks and cascades loading, rectification maps).
    threads : int
        ``cv2.setNumThreads`` during the benchmark (restored afterwards).
    peer : bool
        Time the OpenCV peer too.
    **locate_kwargs
        Passed to :func:`locate`.

    Returns
    -------
    list of dict
        One row per stage of :data:`STAGES`, a ``depth_3d`` row (the sum of
        :data:`DEPTH_STAGES`) and a ``cpu_total`` row (the thread's CPU time per call,
        ``time.thread_time``: the one-core cost where other processes share the core; the
        stages are wall time): ``stage``, ``median_ms``, ``p90_ms``, ``mean_ms``, ``runs``
        (timed runs that reached the stage), ``peer_median_ms`` and ``peer_p90_ms`` (the
        peer's same step, None where it has none), plus a last row ``{"stage": "image",
        "width": W, "height": H, "samples": n, "repeats": r}``.
    """
    import time

    import cv2

    if repeats < 1:
        raise InputError(f"repeats must be >= 1, got {repeats}")
    if not samples:
        raise InputError("bench_locate needs at least one sample")
    old = cv2.getNumThreads()
    cv2.setNumThreads(int(threads))
    times: dict[str, list[float]] = {s: [] for s in (*STAGES, "depth_3d", "cpu_total")}
    ptimes: dict[str, list[float]] = {}
    opencv = OpenCVPeer() if peer else None
    try:
        for smp in samples:
            for _ in range(warmup):
                locate(smp.left, smp.right, smp.rig, **locate_kwargs)
                if opencv is not None:
                    opencv.run(smp.left, smp.right, smp.rig)
            for _ in range(repeats):
                c0 = time.thread_time()
                r = locate(smp.left, smp.right, smp.rig, **locate_kwargs)
                times["cpu_total"].append((time.thread_time() - c0) * 1e3)
                for k, v in r.timing_ms.items():
                    times.setdefault(k, []).append(float(v))
                if any(k in r.timing_ms for k in DEPTH_STAGES):
                    times["depth_3d"].append(sum(float(r.timing_ms.get(k, 0.0)) for k in DEPTH_STAGES))
                if opencv is not None:
                    for k, v in opencv.run(smp.left, smp.right, smp.rig).items():
                        ptimes.setdefault(k, []).append(v)
    finally:
        cv2.setNumThreads(old)
    rows = []
    for st in (*STAGES, "depth_3d", "cpu_total"):
        v = np.asarray(times.get(st, []), float)
        pv = np.asarray(ptimes.get(st, []), float)
        rows.append({
            "stage": st,
            "median_ms": float(np.median(v)) if len(v) else float("nan"),
            "p90_ms": float(np.percentile(v, 90)) if len(v) else float("nan"),
            "mean_ms": float(v.mean()) if len(v) else float("nan"),
            "runs": int(len(v)),
            "peer_median_ms": float(np.median(pv)) if len(pv) else None,
            "peer_p90_ms": float(np.percentile(pv, 90)) if len(pv) else None,
        })
    H, W = samples[0].left.shape[:2]
    rows.append({"stage": "image", "width": int(W), "height": int(H), "samples": len(samples), "repeats": int(repeats)})
    return rows


def bench_section(quick: bool = False) -> list[dict[str, Any]]:
    """The ``locate`` section of ``pointloc bench``: :func:`bench_locate` beside the OpenCV peer
    on the bundled ``pointing-30`` trials (``quick``: the first 6 trials, one timed run each;
    else all 30, three timed runs each)."""
    from . import datasets

    samples = datasets.load("pointing-30")
    if quick:
        samples = samples[:6]
    return bench_locate(samples, repeats=1 if quick else 3, warmup=1)


def spacing_seed(gap_cm: int, trial: int) -> int:
    """Studio seed of trial ``trial`` at a gap of ``gap_cm`` cm in :func:`spacing_sweep`:
    ``21000 + 100 * gap_cm + trial`` (trials 0-15 were looked at when the chapter's fifth-round
    failures were fixed; 16-29 were not)."""
    return 21000 + 100 * int(gap_cm) + int(trial)


def spacing_sweep(gaps_cm: Sequence[int] = (2, 4, 6, 8, 10, 12, 16), trials: Sequence[int] = range(16),
                  jpeg_quality: int = 92, **locate_kwargs: Any) -> list[dict[str, Any]]:
    """Rate of right targets against the gap between objects, on fresh spacing-sweep trials.

    Each trial is the studio's ``pointing`` scene with the bundled sweep's rig
    (``pointloc.studio.build.RIG_SEED``), the target between two neighbours ``gap_cm`` apart
    surface to surface (``row_gap_m``, ``sweep="spacing"``), seed :func:`spacing_seed`; it is
    written and read back as ``pointloc data build`` does (JPEG, ``jpeg_quality``) and located
    with :func:`pointloc.pipeline.locate`, scored by :func:`pointloc.pipeline.evaluate_locate`.

    Parameters
    ----------
    gaps_cm : sequence of int
        Gaps between neighbouring objects, centimetres.
    trials : sequence of int
        Trial numbers per gap (seeds :func:`spacing_seed`).
    jpeg_quality : int
        JPEG quality of the images (92: the bundled sweep's).
    **locate_kwargs
        Passed to :func:`locate`.

    Returns
    -------
    list of dict
        One row per gap: ``gap_cm``, ``trials``, ``right`` (count), ``rate`` (0..1),
        ``fingertip_ok`` (fingertip within 5 px), ``median_error_m`` (over right targets),
        ``wrong`` (seeds of the trials without the right target).
    """
    import tempfile
    from pathlib import Path

    from . import datasets
    from .pipeline import evaluate_locate
    from .studio import generate
    from .studio.build import RIG_SEED

    if not gaps_cm or not len(trials):
        raise InputError("spacing_sweep needs at least one gap and one trial")
    rows: list[dict[str, Any]] = []
    with tempfile.TemporaryDirectory() as tmp:
        for g in gaps_cm:
            right, tips, errs, wrong = 0, 0, [], []
            for r in trials:
                seed = spacing_seed(int(g), int(r))
                smp = generate("pointing", seed, rig_seed=RIG_SEED, row_gap_m=int(g) / 100.0, sweep="spacing")
                folder = datasets.write_stereo_sample(Path(tmp) / str(seed), smp.left, smp.right, smp.rig,
                                                      smp.truth, image_format="jpg", jpeg_quality=jpeg_quality)
                s = datasets.read_stereo_sample(folder)
                e = evaluate_locate(locate(s.left, s.right, s.rig, **locate_kwargs), s.truth)
                right += int(e["correct"])
                tips += int(e["fingertip_err_px"] <= 5.0)
                if e["correct"]:
                    errs.append(e["error_m"])
                else:
                    wrong.append(seed)
            n = len(trials)
            rows.append({"gap_cm": int(g), "trials": n, "right": right, "rate": right / n,
                         "fingertip_ok": tips,
                         "median_error_m": float(np.median(errs)) if errs else float("nan"),
                         "wrong": wrong})
    return rows
