"""Benchmarks (pipeline layer): ``pointloc bench`` prints one table per section.

Speed targets live here, never in timed unit tests. Each section compares against a peer
measured in the same run where the issue asks for one (OpenCV, Open3D, the RealSense SDK), so
noisy machines shift both sides alike. Work runs on one core: BLAS/OpenMP thread pools are
limited to one thread while a benchmark runs.
"""
from __future__ import annotations

import importlib
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

__all__ = ["SECTIONS", "BenchSection", "run_bench", "format_table"]


@dataclass
class BenchSection:
    """One benchmark table: a title, rows (dicts with the same keys) and notes."""

    name: str
    title: str
    rows: list[dict[str, Any]] = field(default_factory=list)
    seconds: float = 0.0
    error: str | None = None


#: section name -> (title, "module:function"); each function takes ``quick: bool`` and
#: returns a list of row dicts.
SECTIONS: dict[str, tuple[str, str]] = {
    "render": ("Studio: 640x480 stereo pair render (one core)", "pointloc.bench_studio:bench_section"),
    "locate": ("Pointing pipeline: locate on a 640x480 pair, per stage (one core)", "pointloc.bench_locate:bench_section"),
    "people": ("People from D435 depth frames, per stage, floor cached (one core)", "pointloc.bench_humans:bench_section"),
    "live": ("Live stereo: a 60-frame studio video pair, overlay video + JSON lines (one core)", "pointloc.bench_live:bench_section"),
    "depth": ("Epipolar matching at Motorcycle's textured pixels, against SGBM (one core)", "pointloc.bench_depth:bench_section"),
}


def format_table(rows: list[dict[str, Any]]) -> str:
    """Rows of dicts as an aligned text table (floats to 3 significant decimals)."""
    if not rows:
        return "(no rows)"
    keys: list[str] = []
    for r in rows:
        keys.extend(k for k in r if k not in keys)

    def cell(v: Any) -> str:
        if isinstance(v, float):
            return f"{v:.3f}" if abs(v) < 1000 else f"{v:.0f}"
        return "" if v is None else str(v)

    cols = [[k] + [cell(r.get(k)) for r in rows] for k in keys]
    widths = [max(len(c) for c in col) for col in cols]
    lines = []
    for i in range(len(rows) + 1):
        lines.append("  ".join(col[i].rjust(w) if i else col[i].ljust(w) for col, w in zip(cols, widths)))
        if i == 0:
            lines.append("  ".join("-" * w for w in widths))
    return "\n".join(lines)


def run_bench(names: list[str] | None = None, quick: bool = False,
              progress: Callable[[str], None] | None = None) -> list[BenchSection]:
    """Run the benchmark sections (all by default) on one core and return their tables."""
    from threadpoolctl import threadpool_limits

    out = []
    for name in names or list(SECTIONS):
        title, target = SECTIONS[name]
        mod, func = target.split(":")
        sec = BenchSection(name, title)
        if progress:
            progress(f"bench {name}: {title}")
        t0 = time.perf_counter()
        with threadpool_limits(limits=1):
            import cv2

            threads = cv2.getNumThreads()
            cv2.setNumThreads(1)
            try:
                sec.rows = getattr(importlib.import_module(mod), func)(quick=quick)
            finally:
                cv2.setNumThreads(threads)
        sec.seconds = time.perf_counter() - t0
        out.append(sec)
    return out
