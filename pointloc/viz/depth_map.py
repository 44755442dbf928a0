"""Figure helpers for dense disparity and depth maps and matcher comparisons (chapter 5).

Used by ``pointloc disparity --out`` (the PNG beside the map) and
``notebooks/05-depth.ipynb``. Every function takes ``ax=`` (a new figure when omitted),
labels its axes with units and returns the Axes.
"""
from __future__ import annotations

import io
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from . import label_image_axes, new_axes

__all__ = ["show_depth_map", "depth_map_png", "plot_accuracy_vs_time"]


def show_depth_map(disparity: ArrayLike, ax: Any = None, f_px: float | None = None, baseline_m: float | None = None,
                   doffs_px: float = 0.0, title: str | None = None) -> Any:
    """A disparity map (H, W, pixels) colour-mapped with a colour bar: depth ``Z = f T / (d +
    doffs)`` in metres when ``f_px`` and ``baseline_m`` are given (near = bright), else the
    disparity in pixels; unknown pixels (NaN) black. Colour limits: 1st-99th percentile."""
    import matplotlib.pyplot as plt

    ax = new_axes(ax)
    D = np.asarray(disparity, dtype=float)
    if f_px is not None and baseline_m is not None:
        with np.errstate(divide="ignore", invalid="ignore"):
            X = np.where(D + doffs_px > 0, f_px * baseline_m / (D + doffs_px), np.nan)
        label, cmap = "depth (m)", plt.get_cmap("magma_r")
    else:
        X, label, cmap = D, "disparity (px)", plt.get_cmap("viridis")
    cmap = cmap.with_extremes(bad="black")
    ok = np.isfinite(X)
    lo, hi = (np.percentile(X[ok], [1, 99]) if ok.any() else (0.0, 1.0))
    im = ax.imshow(np.ma.masked_invalid(X), cmap=cmap, vmin=lo, vmax=hi if hi > lo else lo + 1.0)
    ax.figure.colorbar(im, ax=ax, label=label)
    label_image_axes(ax, title or "")
    return ax


def depth_map_png(disparity: ArrayLike, f_px: float | None = None, baseline_m: float | None = None,
                  doffs_px: float = 0.0, title: str | None = None) -> bytes:
    """PNG bytes of :func:`show_depth_map` on its own figure (Agg, no display needed)."""
    from matplotlib.figure import Figure

    D = np.asarray(disparity)
    h, w = D.shape[:2]
    fig = Figure(figsize=(min(12.0, 2.0 + 8.0 * w / max(h, 1) * 0.75), 6.0), dpi=100)
    ax = fig.add_subplot(1, 1, 1)
    show_depth_map(D, ax=ax, f_px=f_px, baseline_m=baseline_m, doffs_px=doffs_px, title=title)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    return buf.getvalue()


def plot_accuracy_vs_time(rows: Sequence[dict[str, Any]], ax: Any = None, metric: str = "within_1px") -> Any:
    """Accuracy (``metric``, a fraction, shown in %) against time per pair (ms, log scale), one
    marker per matcher row (``method``, ``ms_per_pair``, ``metric``); legend outside the axes."""
    ax = new_axes(ax, figsize=(9.0, 4.8))
    markers = "osD^v<>Pp*hX"
    for i, r in enumerate(rows):
        ax.semilogx(r["ms_per_pair"], 100 * r[metric], markers[i % len(markers)], ms=8, label=r["method"])
    ax.set_xlabel("time per pair, one core (ms, log scale)")
    ax.set_ylabel(f"{metric.replace('_', ' ').replace('px', ' px')} (% of textured pixels)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)
    ax.figure.tight_layout()
    return ax
