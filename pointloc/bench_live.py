"""The ``live`` section of ``pointloc bench``: live stereo on a studio-made video pair.

A 60-frame Motion-JPEG video pair is made from the bundled ``pointing-30`` trials (each trial held
for 10 frames with fresh read noise per frame, as two still webcams record it) and run through
:func:`pointloc.live.run_live` with the overlay video and the JSON lines of
``pointloc locate --live --out``. The peer, in the same run on the same files, is the plain OpenCV
loop doing the same steps one after another: ``VideoCapture.read`` of both files, locate, the
same overlay drawing, ``cv2.VideoWriter``'s own MJPEG encoder, one JSON line a pair.

Each row gives pairs a second of wall time and of process CPU time, and where a pair's CPU time
goes: ``locate ms`` (its thread's CPU time) and ``other ms`` (the rest of the process's CPU time
a pair: capture, decode, overlay, encoding, JSON).
"""
from __future__ import annotations

import json
import os
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["studio_video_pair", "bench_section"]


def studio_video_pair(folder: str | os.PathLike[str], trials: Sequence[int] = (3, 10), hold: int = 10,
                      n_frames: int = 60, fps: float = 20.0, seed: int = 17) -> tuple[Path, Path, Path]:
    """Write ``left.avi`` and ``right.avi`` (Motion JPEG, quality 95) into ``folder``.

    The bundled ``pointing-30`` trials ``trials`` in turn, each held ``hold`` frames, until
    ``n_frames`` frames; every frame gets new Gaussian read noise (2 grey levels, seeded).

    Returns
    -------
    left, right, rig : Path
        The two videos and the trials' rig file (the bundled trials share one rig).
    """
    import cv2

    from . import datasets
    from .errors import DataFileError

    samples = datasets.load("pointing-30")
    rng = np.random.default_rng(seed)
    folder = Path(folder)
    paths = (folder / "left.avi", folder / "right.avi")
    h, w0 = samples[trials[0]].left.shape[:2]  # the trials' size (a writer drops other sizes silently)
    writers = []
    for p in paths:
        w = cv2.VideoWriter(str(p), cv2.CAP_FFMPEG, cv2.VideoWriter_fourcc(*"MJPG"), fps, (w0, h))
        if not w.isOpened():
            for o in writers:
                o.release()
            raise DataFileError(p, "cannot be written as a Motion JPEG video")
        w.set(cv2.VIDEOWRITER_PROP_QUALITY, 95)
        writers.append(w)
    for k in range(n_frames):
        s = samples[trials[(k // hold) % len(trials)]]
        for w, im in zip(writers, (s.left, s.right)):
            noisy = np.clip(im + rng.normal(0.0, 2.0, im.shape), 0, 255).astype(np.uint8)
            w.write(cv2.cvtColor(noisy, cv2.COLOR_RGB2BGR))
    for w in writers:
        w.release()
    return paths[0], paths[1], datasets.sample_dirs("pointing-30")[trials[0]] / "rig.json"


def _run_live(left: Path, right: Path, rig: Any, out: Path) -> dict[str, float]:
    from .live import OverlayWriter, StereoCapture, run_live
    from .viz.live import draw_overlay

    with StereoCapture(str(left), str(right)) as cap, open(out.with_suffix(".jsonl"), "w") as lines:
        video = OverlayWriter(out, cap.fps, (rig.left.width, rig.left.height))
        s = run_live(cap, rig, lines=lines, video=video, overlay=draw_overlay, progress=False)
    return {"pairs": s.pairs, "seconds": s.seconds, "cpu": s.cpu_seconds, "locate": s.stage_ms["locate"]}


def _serial_peer(left: Path, right: Path, rig: Any, out: Path) -> dict[str, float]:
    """The plain OpenCV loop: read both, locate, draw, ``cv2.VideoWriter`` MJPEG, a JSON line."""
    import cv2

    from .pipeline import locate
    from .viz.live import draw_overlay

    cl, cr = cv2.VideoCapture(str(left)), cv2.VideoCapture(str(right))
    writer = cv2.VideoWriter(str(out), cv2.CAP_FFMPEG, cv2.VideoWriter_fourcc(*"MJPG"),
                             cl.get(cv2.CAP_PROP_FPS), (rig.left.width, rig.left.height))
    pairs, locate_s = 0, 0.0
    t0, c0 = time.perf_counter(), time.process_time()
    with open(out.with_suffix(".jsonl"), "w") as lines:
        while True:
            ok_l, bl = cl.read()
            ok_r, br = cr.read()
            if not (ok_l and ok_r):
                break
            rgb_l, rgb_r = cv2.cvtColor(bl, cv2.COLOR_BGR2RGB), cv2.cvtColor(br, cv2.COLOR_BGR2RGB)
            ta = time.thread_time()
            res = locate(rgb_l, rgb_r, rig)
            locate_s += time.thread_time() - ta
            pairs += 1
            writer.write(draw_overlay(rgb_l, res, None, pairs / (time.perf_counter() - t0)))
            lines.write(json.dumps({"pair": pairs - 1, **res.to_dict()}) + "\n")
            lines.flush()
    writer.release()
    cl.release()
    cr.release()
    return {"pairs": pairs, "seconds": time.perf_counter() - t0, "cpu": time.process_time() - c0,
            "locate": 1e3 * locate_s / max(pairs, 1)}


def bench_section(quick: bool = False) -> list[dict[str, Any]]:
    """The ``live`` section: :func:`pointloc.live.run_live` and the serial OpenCV peer on one
    60-frame studio video pair, alternating, medians of three runs each (``quick``: 20 frames,
    one run each)."""
    from tqdm import tqdm

    from .camera import load_rig

    n_frames, repeats = (20, 1) if quick else (60, 3)
    loops = {"pointloc.live.run_live (overlay thread)": _run_live, "serial OpenCV loop (peer)": _serial_peer}
    with tempfile.TemporaryDirectory(prefix="pointloc-bench-live-") as tmp:
        left, right, rig_path = studio_video_pair(tmp, n_frames=n_frames)
        rig = load_rig(rig_path)
        runs: dict[str, list[dict[str, float]]] = {k: [] for k in loops}
        with tqdm(total=repeats * len(loops), unit="run", desc="bench live", leave=False) as bar:
            for r in range(repeats):
                for name, fn in loops.items():
                    runs[name].append(fn(left, right, rig, Path(tmp) / f"overlay-{r}.avi"))
                    bar.update(1)
    rows = []
    for name, rs in runs.items():
        pairs = int(rs[0]["pairs"])
        cpu_ms = [1e3 * x["cpu"] / x["pairs"] for x in rs]
        rows.append({"loop": name, "pairs": pairs,
                     "pairs/s": float(np.median([x["pairs"] / x["seconds"] for x in rs])),
                     "pairs/CPU s": float(np.median([1e3 / c for c in cpu_ms])),
                     "locate ms": float(np.median([x["locate"] for x in rs])),
                     "other ms": float(np.median([c - x["locate"] for c, x in zip(cpu_ms, rs)]))})
    return rows
