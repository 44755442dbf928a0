"""Figure helpers for chapters 4 and 5 (fundamental matrix, depth from disparity).

Used by ``notebooks/04-fundamental-matrix.ipynb`` and ``notebooks/05-depth.ipynb``. Every
function takes ``ax=`` (a new figure when omitted), labels its axes with units and returns
the Axes.
"""
from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from . import label_image_axes, legend_outside, new_axes

__all__ = ["show_epipolar_lines", "plot_disparity_depth", "plot_error_curves", "show_disparity"]


def _line_segment(line: np.ndarray, width: int, height: int) -> np.ndarray | None:
    """End points (2, 2) of the line a u + b v + c = 0 clipped to the image, or None."""
    a, b, c = line
    pts = []
    if abs(b) > 1e-12:
        for u in (-0.5, width - 0.5):
            v = -(a * u + c) / b
            if -0.5 <= v <= height - 0.5:
                pts.append((u, v))
    if abs(a) > 1e-12:
        for v in (-0.5, height - 0.5):
            u = -(b * v + c) / a
            if -0.5 <= u <= width - 0.5:
                pts.append((u, v))
    if len(pts) < 2:
        return None
    pts_arr = np.array(pts)
    i, j = np.unravel_index(np.argmax(np.linalg.norm(pts_arr[:, None] - pts_arr[None], axis=2)), (len(pts), len(pts)))
    return pts_arr[[i, j]]


def show_epipolar_lines(
    image: ArrayLike,
    F: ArrayLike,
    points_other: ArrayLike,
    points_here: ArrayLike | None = None,
    image_side: str = "right",
    ax: Any = None,
    colors: Sequence[Any] | None = None,
    title: str | None = None,
    linewidth: float = 1.0,
) -> Any:
    """Draw an image with the epipolar lines of points of the other image (and, optionally,
    the points of this image that should lie on them).

    Parameters
    ----------
    image : array_like, shape (H, W) or (H, W, 3)
        The image the lines are drawn in.
    F : array_like, shape (3, 3)
        Fundamental matrix with ``x2^T F x1 = 0``.
    points_other : array_like, shape (N, 2)
        Pixels in the other image (left pixels when ``image_side="right"``).
    points_here : array_like, shape (N, 2), optional
        Matching pixels in this image, drawn as crosses.
    image_side : {"right", "left"}
        Which image of the pair ``image`` is.
    """
    from ..fmatrix import epipolar_lines

    img = np.asarray(image)
    ax = new_axes(ax)
    h, w = img.shape[:2]
    ax.imshow(img, cmap="gray" if img.ndim == 2 else None, extent=(-0.5, w - 0.5, h - 0.5, -0.5))
    pts = np.asarray(points_other, dtype=float).reshape(-1, 2)
    lines = epipolar_lines(F, pts, image_side)
    n = len(lines)
    if colors is None:
        import matplotlib.pyplot as plt

        cmap = plt.get_cmap("tab10")
        colors = [cmap(i % 10) for i in range(n)]
    for i, line in enumerate(lines):
        seg = _line_segment(line, w, h)
        if seg is not None:
            ax.plot(seg[:, 0], seg[:, 1], "-", color=colors[i % len(colors)], lw=linewidth)
    if points_here is not None:
        ph = np.asarray(points_here, dtype=float).reshape(-1, 2)
        for i, p in enumerate(ph):
            ax.plot(p[0], p[1], "x", color=colors[i % len(colors)], ms=8, mew=2)
    ax.set_xlim(-0.5, w - 0.5)
    ax.set_ylim(h - 0.5, -0.5)
    label_image_axes(ax, title)
    return ax


def plot_disparity_depth(
    depth_m: ArrayLike,
    disparity_px: ArrayLike,
    f_px: float,
    baseline_m: float,
    sigma_d_px: float = 0.5,
    ax: Any = None,
    label: str = "measured",
    title: str | None = None,
) -> Any:
    """Measured (disparity, depth) points over the curve ``Z = f T / d`` with the error band of
    the model ``sigma_Z = Z^2 sigma_d / (f T)``.

    Parameters
    ----------
    depth_m : array_like, shape (N,)
        Measured depths, metres.
    disparity_px : array_like, shape (N,)
        Their disparities, pixels.
    f_px, baseline_m : float
        Focal length (px) and baseline (m) of the curve.
    sigma_d_px : float
        Disparity standard deviation of the error bars, pixels.
    """
    ax = new_axes(ax)
    z = np.asarray(depth_m, dtype=float)
    d = np.asarray(disparity_px, dtype=float)
    ok = np.isfinite(z) & np.isfinite(d) & (d > 0)
    dmin = max(np.nanmin(d[ok]) * 0.8, 1.0) if ok.any() else 10.0
    dmax = np.nanmax(d[ok]) * 1.1 if ok.any() else 500.0
    dd = np.linspace(dmin, dmax, 300)
    zz = f_px * baseline_m / dd
    sz = zz * zz * sigma_d_px / (f_px * baseline_m)
    ax.plot(dd, zz, "-", color="C0", label=f"Z = fT/d (f = {f_px:.0f} px, T = {100 * baseline_m:.1f} cm)")
    ax.fill_between(dd, zz - 2 * sz, zz + 2 * sz, color="C0", alpha=0.2,
                    label=f"model ±2σ_Z (σ_d = {sigma_d_px:g} px)")
    sig = z[ok] ** 2 * sigma_d_px / (f_px * baseline_m)
    ax.errorbar(d[ok], z[ok], yerr=2 * sig, fmt="o", color="C3", ms=4, capsize=2, label=label)
    ax.set_xlabel("disparity d (px)")
    ax.set_ylabel("depth Z (m)")
    ax.grid(True, alpha=0.3)
    legend_outside(ax, fontsize=8)
    if title:
        ax.set_title(title)
    return ax


def plot_error_curves(
    x: ArrayLike,
    curves: dict[str, ArrayLike],
    xlabel: str,
    ylabel: str,
    ax: Any = None,
    logy: bool = True,
    title: str | None = None,
) -> Any:
    """Several error curves over a common x axis (e.g. epipolar error against point count)."""
    ax = new_axes(ax)
    xs = np.asarray(x, dtype=float)
    for i, (name, ys) in enumerate(curves.items()):
        ax.plot(xs, np.asarray(ys, dtype=float), "o-", color=f"C{i}", label=name)
    if logy:
        ax.set_yscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(True, which="both", alpha=0.3)
    legend_outside(ax, fontsize=8)
    if title:
        ax.set_title(title)
    return ax


def show_disparity(disparity: ArrayLike, ax: Any = None, title: str | None = None, vmax: float | None = None) -> Any:
    """A disparity map (H, W) in pixels with a colour bar; NaN (unknown) drawn black."""
    import matplotlib.pyplot as plt

    ax = new_axes(ax)
    D = np.asarray(disparity, dtype=float)
    cmap = plt.get_cmap("viridis").copy()
    cmap.set_bad("black")
    im = ax.imshow(np.ma.masked_invalid(D), cmap=cmap, vmin=0, vmax=vmax)
    ax.figure.colorbar(im, ax=ax, label="disparity (px)")
    label_image_axes(ax, title)
    return ax
