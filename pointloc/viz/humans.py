"""Figures of chapter 6 (people detection from depth); every function takes ``ax=``.

Used by ``notebooks/06-human-detection.ipynb`` to redraw the report's Figures 9 to 21: the
cloud after conversion, people stretched at 2, 4 and 6 m, the cloud after the cut-off and the
voxel grid, clusters before floor removal, the floor segmentation, height filtering, the
Euclidean clusters and the head sub-clusters; and the timing and accuracy charts.
"""
from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from . import label_image_axes, new_axes

__all__ = [
    "plot_cloud_side",
    "plot_cloud_top",
    "plot_labels_top",
    "plot_person_profile",
    "plot_depth",
    "plot_detections_image",
    "plot_stage_times",
    "plot_recall_by_range",
]


def _subsample(p: np.ndarray, n: int, seed: int = 0) -> np.ndarray:
    if len(p) <= n:
        return np.arange(len(p))
    return np.sort(np.random.default_rng(seed).choice(len(p), n, replace=False))


def plot_depth(depth: ArrayLike, ax: Any = None, title: str = "", vmax: float = 8.0) -> Any:
    """A depth frame in metres (NaN shown blank) with a colour bar."""
    ax = new_axes(ax)
    im = ax.imshow(np.asarray(depth), cmap="viridis", vmin=0, vmax=vmax)
    ax.figure.colorbar(im, ax=ax, label="depth z (m)", fraction=0.035)
    label_image_axes(ax, title)
    return ax


def _plot_cloud_view(points: ArrayLike, ax: Any, title: str, color: Any, max_points: int, s: float,
                     horizontal: int, up: bool, color_axis: int, default_cmap: str, xlabel: str, ylabel: str,
                     **kw: Any) -> Any:
    """Scatter one view of a camera-frame cloud: coordinate ``horizontal`` across, z (top view)
    or -y (side view, ``up``) upwards, coloured by coordinate ``color_axis`` by default."""
    ax = new_axes(ax)
    p = np.asarray(points).reshape(-1, 3)
    p = p[np.isfinite(p).all(1)]
    i = _subsample(p, max_points)
    c = p[i, color_axis] if color is None else (np.asarray(color)[i] if np.ndim(color) else color)
    ax.scatter(p[i, horizontal], -p[i, 1] if up else p[i, 2], s=s, c=c, cmap=kw.pop("cmap", default_cmap), **kw)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_aspect("equal")
    ax.set_title(title)
    return ax


def plot_cloud_top(points: ArrayLike, ax: Any = None, title: str = "", color: Any = None, max_points: int = 40000,
                   s: float = 0.5, **kw: Any) -> Any:
    """Top view of a camera-frame cloud: x (right) against z (forward), metres."""
    return _plot_cloud_view(points, ax, title, color, max_points, s, horizontal=0, up=False, color_axis=1,
                            default_cmap="viridis_r", xlabel="x (m)", ylabel="z, forward (m)", **kw)


def plot_cloud_side(points: ArrayLike, ax: Any = None, title: str = "", color: Any = None, max_points: int = 40000,
                    s: float = 0.5, **kw: Any) -> Any:
    """Side view of a camera-frame cloud: z (forward) against -y (up), metres."""
    return _plot_cloud_view(points, ax, title, color, max_points, s, horizontal=2, up=True, color_axis=0,
                            default_cmap="viridis", xlabel="z, forward (m)", ylabel="-y, up (m)", **kw)


def plot_labels_top(points: ArrayLike, labels: ArrayLike, ax: Any = None, title: str = "",
                    max_points: int = 40000, s: float = 1.0) -> Any:
    """Top view coloured by integer labels (-1 grey): clusters or sub-clusters."""
    ax = new_axes(ax)
    p = np.asarray(points).reshape(-1, 3)
    lab = np.asarray(labels).ravel()
    i = _subsample(p, max_points)
    p, lab = p[i], lab[i]
    bg = lab < 0
    ax.scatter(p[bg, 0], p[bg, 2], s=s * 0.5, c="0.8")
    if (~bg).any():
        ax.scatter(p[~bg, 0], p[~bg, 2], s=s, c=lab[~bg] % 20, cmap="tab20", vmin=0, vmax=19)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("z, forward (m)")
    ax.set_aspect("equal")
    ax.set_title(title)
    return ax


def plot_person_profile(points: ArrayLike, floor: Any, ax: Any = None, title: str = "") -> Any:
    """A cluster seen from the camera's side: horizontal offset across the view against height
    above the floor (m), coloured by depth along the view (shows the stretching of far people)."""
    from ..humans.stages import floor_basis, height_above

    ax = new_axes(ax, figsize=(3, 5))
    p = np.asarray(points, float)
    B = floor_basis(floor)
    f = p @ B.T
    c2 = f[:, :2].mean(0)
    v = c2 / max(np.linalg.norm(c2), 1e-9)
    w = np.array([-v[1], v[0]])
    across = f[:, :2] @ w
    along = f[:, :2] @ v
    sc = ax.scatter(across - np.median(across), height_above(p, floor), s=2, c=along - np.median(along),
                    cmap="coolwarm", vmin=-0.4, vmax=0.4)
    ax.figure.colorbar(sc, ax=ax, label="along view (m)", fraction=0.05)
    ax.set_xlabel("across view (m)")
    ax.set_ylabel("height above floor (m)")
    ax.set_xlim(-0.6, 0.6)
    ax.set_ylim(0, 2.3)
    ax.set_aspect("equal")
    ax.set_title(title)
    return ax


def plot_detections_image(image: ArrayLike, people: Sequence[Any], intrinsics: Any, ax: Any = None,
                          title: str = "", truth: Sequence[dict[str, Any]] | None = None) -> Any:
    """Colour (or depth) image with each detected person's head marked and labelled with id and
    height; truth floor positions as white crosses when given."""
    ax = new_axes(ax)
    img = np.asarray(image)
    ax.imshow(img if img.ndim == 3 else img, cmap=None if img.ndim == 3 else "viridis")
    fx, fy, cx, cy = intrinsics.fx, intrinsics.fy, intrinsics.cx, intrinsics.cy

    def proj(q: Any) -> tuple[float, float]:
        q = np.asarray(q, float)
        return fx * q[0] / q[2] + cx, fy * q[1] / q[2] + cy

    for p in people:
        u, v = proj(p.head_m)
        uf, vf = proj(p.floor_position_m)
        ax.plot([u, uf], [v, vf], "-", color="yellow", lw=1.5)
        ax.plot(u, v, "o", color="yellow", ms=5)
        ax.text(u, v - 8, f"#{p.id if p.id is not None else '?'} {p.height_m:.2f} m", color="yellow",
                fontsize=7, ha="center")
    for t in truth or []:
        u, v = proj(t["floor_position_m"])
        ax.plot(u, v, "x", color="white", ms=7, mew=2)
    ax.set_xlim(0, img.shape[1])
    ax.set_ylim(img.shape[0], 0)
    label_image_axes(ax, title)
    return ax


def plot_stage_times(rows: Sequence[dict[str, Any]], ax: Any = None, title: str = "") -> Any:
    """Horizontal bars of per-stage ms: ours, Open3D's and the report's (rows of
    :func:`pointloc.bench_humans.bench_people`)."""
    ax = new_axes(ax, figsize=(7, 4))
    rows = [r for r in rows if any(r.get(k) is not None for k in ("ours_ms", "open3d_ms", "report_ms"))]
    y = np.arange(len(rows))
    for k, (key, lab) in enumerate((("ours_ms", "ours (CPU)"), ("open3d_ms", "Open3D (CPU)"), ("report_ms", "report (C++/PCL)"))):
        vals = [r.get(key) if r.get(key) is not None else 0.0 for r in rows]
        ax.barh(y + (k - 1) * 0.27, vals, height=0.27, label=lab)
    ax.set_yticks(y)
    ax.set_yticklabels([r["stage"] for r in rows], fontsize=7)
    ax.invert_yaxis()
    ax.set_xlabel("time per frame (ms)")
    ax.legend(fontsize=7)
    ax.set_title(title)
    return ax


def plot_recall_by_range(by_range: Sequence[dict[str, Any]], ax: Any = None, title: str = "", label: str = "") -> Any:
    """Recall and precision per distance bin (``summarize(...)["by_range"]``)."""
    ax = new_axes(ax, figsize=(5, 3.5))
    mids = [0.5 * (r["range_m"][0] + r["range_m"][1]) for r in by_range]
    ax.plot(mids, [r["recall"] for r in by_range], "o-", label=f"recall {label}".strip())
    ax.plot(mids, [r["precision"] for r in by_range], "s--", label=f"precision {label}".strip())
    ax.set_ylim(0, 1.05)
    ax.set_xlabel("distance from the camera, on the floor (m)")
    ax.set_ylabel("rate")
    ax.legend(fontsize=7)
    ax.set_title(title)
    return ax
