"""The demo (pipeline layer): run the package's main jobs on the bundled data.

``pointloc demo`` calls :func:`run_demo`. It summarises every dataset of the registry, runs the
chapters that are available on one bundled sample each, writes labelled figures to an output
folder (atomically) and returns a summary table (also printed by the CLI).
"""
from __future__ import annotations

import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from . import datasets

__all__ = ["DemoResult", "run_demo"]


@dataclass
class DemoResult:
    """What the demo did.

    Attributes
    ----------
    out_dir : Path
        Folder the figures were written to.
    figures : list of Path
        The figures written.
    datasets : list of dict
        One row per registry entry: ``name``, ``kind``, ``samples``, ``status``.
    rows : list of (str, str)
        Summary table: what was measured and its value.
    seconds : float
        Wall time of the demo.
    """

    out_dir: Path
    figures: list[Path] = field(default_factory=list)
    datasets: list[dict[str, Any]] = field(default_factory=list)
    rows: list[tuple[str, str]] = field(default_factory=list)
    seconds: float = 0.0

    def table(self) -> str:
        """The summary as aligned text."""
        lines = ["datasets:"]
        w = max(len(d["name"]) for d in self.datasets)
        for d in self.datasets:
            lines.append(f"  {d['name']:<{w}}  {d['kind']:<8}  {d['samples']:>5}  {d['status']}")
        lines.append("results:")
        w = max((len(k) for k, _ in self.rows), default=0)
        for k, v in self.rows:
            lines.append(f"  {k:<{w}}  {v}")
        lines.append("figures:")
        lines.extend(f"  {p}" for p in self.figures)
        lines.append(f"done in {self.seconds:.1f} s")
        return "\n".join(lines)


def _dataset_rows() -> list[dict[str, Any]]:
    rows = []
    for entry in datasets.list_datasets():
        if entry.kind == "studio":
            n = len(datasets.sample_dirs(entry.name))
            if n == 0:
                status = "not built (pointloc data build)"
            else:
                problems = datasets.verify(entry.name)
                status = "manifest ok" if not problems else f"MANIFEST MISMATCH: {problems[0]}"
        elif entry.kind == "package":
            n, status = 1, "shipped by scikit-image"
        else:
            n = len(datasets.OPENCV_STEREO_SHA256) if entry.available() else 0
            status = "downloaded" if n else "not downloaded (pointloc data fetch)"
        rows.append({"name": entry.name, "kind": entry.kind, "samples": n, "status": status})
    return rows


def run_demo(out_dir: str | os.PathLike[str] = "pointloc-demo") -> DemoResult:
    """Run the demo and write its figures to ``out_dir``.

    Returns
    -------
    DemoResult
        Figures written, dataset table and the summary rows.
    """
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    from .viz.overview import save_figure, show_depth, show_image

    t0 = time.perf_counter()
    res = DemoResult(Path(out_dir))
    res.datasets = _dataset_rows()

    # Real rectified pair shipped by scikit-image: depth from ground-truth disparity.
    m = datasets.motorcycle()
    z = m.depth_m
    known = np.isfinite(z)
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.8))
    show_image(m.left, ax=axes[0], title="Middlebury 2014 Motorcycle, left")
    show_depth(z, ax=axes[1], title="depth Z = f B / (d + doffs)")
    res.figures.append(save_figure(fig, res.out_dir / "motorcycle-depth.png"))
    plt.close(fig)
    res.rows.append(("motorcycle depth range (m)", f"{np.min(z[known]):.3f} .. {np.max(z[known]):.3f}"))
    res.rows.append(("motorcycle pixels with truth", f"{known.mean() * 100:.1f} %"))

    # Bundled studio data, where built.
    if datasets.sample_dirs("pointing-30"):
        s = datasets.load("pointing-30", limit=1)[0]
        t = s.truth
        fig, axes = plt.subplots(1, 2, figsize=(11, 3.8))
        show_image(s.left, ax=axes[0], title=f"{s.name} left (truth)")
        show_image(s.right, ax=axes[1], title=f"{s.name} right")
        for key, style in (("eye_px", "c+"), ("fingertip_px", "m+")):
            if key in t:
                axes[0].plot(*t[key], style, ms=12, mew=2, label=key.replace("_px", ""))
        tgt = t.get("target_position_m")
        if tgt is not None:
            uv = s.rig.left.project(np.asarray(tgt, float))
            axes[0].plot(*uv, "yx", ms=12, mew=2, label="target")
            res.rows.append(("pointing-30/0 target distance (m)", f"{float(np.linalg.norm(tgt)):.3f}"))
        axes[0].legend(loc="lower right", fontsize=7)
        res.figures.append(save_figure(fig, res.out_dir / "pointing-trial.png"))
        plt.close(fig)
        res.rows.append(("stereo baseline (m)", f"{s.rig.baseline:.4f}"))
    if datasets.sample_dirs("people-d435"):
        s = datasets.load("people-d435", limit=1)[0]
        fig, ax = plt.subplots(figsize=(6.5, 4.2))
        show_depth(s.depth, ax=ax, title=f"{s.name}: D435 depth")
        res.figures.append(save_figure(fig, res.out_dir / "people-depth.png"))
        plt.close(fig)
        res.rows.append(("people-d435/0 people (truth)", str(len(s.truth.get("people", [])))))
    res.seconds = time.perf_counter() - t0
    return res
