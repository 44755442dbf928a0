"""Figures of the studio's samples with their ground truth drawn on (chapter 0).

Used by ``notebooks/00-studio.ipynb``; docs ``docs/chapters/00-studio.md``. Every function takes
``ax=`` (a new figure when omitted), labels its axes in pixels and returns the Axes.
"""
from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from . import label_image_axes, legend_outside, new_axes

__all__ = ["show_stereo_truth", "show_depth_truth", "show_render_depth"]


def _image(ax: Any, image: NDArray[Any], title: str) -> None:
    ax.imshow(image)
    label_image_axes(ax, title)


def _pointing(ax: Any, sample: Any, right: bool) -> None:
    import matplotlib.patches as mpatches

    tr = sample.truth
    sfx = "_right" if right else ""
    x, y, w, h = tr[f"face_box{sfx}"] if f"face_box{sfx}" in tr else tr["face_box"]
    ax.add_patch(mpatches.Rectangle((x, y), w, h, fill=False, ec="yellow", lw=1.2, label="face box"))
    eye = np.asarray(tr[f"eye_px{sfx}"])
    tip = np.asarray(tr[f"fingertip_px{sfx}"])
    tgt = np.asarray(tr[f"target_px{sfx}"])
    ax.plot(*np.column_stack([eye, tgt]), "--", color="w", lw=0.8, label="eye -> target")
    ax.plot(*eye, "+", color="red", ms=9, mew=1.5, label=f"{tr.get('eye', 'right')} eye")
    ax.plot(*tip, "x", color="lime", ms=8, mew=1.5, label="fingertip")
    ax.plot(*tgt, "o", mfc="none", mec="cyan", ms=10, mew=1.5, label="target centre")
    cam = sample.rig.right if right else sample.rig.left
    for o in tr["objects"]:
        p = np.asarray(o["position_m"], float)
        if right:
            p = sample.rig.left2right.apply(p)
        u, v = cam.project(p)
        if np.isfinite(u):
            ax.annotate(f"{o['id']} {o['color_name']} {o['label']}", (u, v), xytext=(4, -8),
                        textcoords="offset points", color="w", fontsize=6)


def _points(ax: Any, uv: NDArray[Any], color: str, label: str, ordered: bool) -> None:
    uv = np.asarray(uv, float).reshape(-1, 2)
    if ordered:
        ax.plot(uv[:, 0], uv[:, 1], "-", color=color, lw=0.5, alpha=0.6)
        ax.plot(*uv[0], "s", mfc="none", mec="red", ms=7, label="first corner")
    ax.plot(uv[:, 0], uv[:, 1], ".", color=color, ms=2.5, label=label)


def show_stereo_truth(sample: Any, view: str = "left", ax: Any = None, title: str | None = None) -> Any:
    """Show one view of a studio stereo sample with its ground truth drawn on.

    Pointing samples: face box, eye, fingertip, target centre, the eye-to-target line and the
    objects' labels. Cube samples: the true sticker corners. Chessboard samples: the true inner
    corners in ``findChessboardCorners`` order.

    Parameters
    ----------
    sample : pointloc.datasets.StereoSample
    view : {"left", "right"}
    ax : matplotlib Axes, optional
    title : str, optional
        Default: the sample name and the view.
    """
    if view not in ("left", "right"):
        raise ValueError(f"view must be 'left' or 'right', got {view!r}")
    ax = new_axes(ax)
    right = view == "right"
    _image(ax, sample.right if right else sample.left, f"{sample.name}: {view}" if title is None else title)
    tr = sample.truth
    if "fingertip_px" in tr:
        _pointing(ax, sample, right)
    elif "world_points_m" in tr:
        _points(ax, tr["right_px" if right else "left_px"], "magenta", "sticker corners", False)
    elif "pattern" in tr:
        _points(ax, tr["right_px" if right else "left_px"], "red", "inner corners", True)
    ax.set_xlim(-0.5, sample.left.shape[1] - 0.5)
    ax.set_ylim(sample.left.shape[0] - 0.5, -0.5)
    legend_outside(ax, fontsize=6)
    return ax


def show_render_depth(render: Any, ax: Any = None, title: str = "depth (render)") -> Any:
    """Show the true depth (camera z, metres) of a :class:`pointloc.studio.render.Render`."""
    from .overview import show_depth

    return show_depth(render.depth, ax=ax, title=title)


def show_depth_truth(sample: Any, ax: Any = None, title: str | None = None) -> Any:
    """Show a depth sample (metres) with its people (centroid, id, height) and distractors marked."""
    from .overview import show_depth

    ax = show_depth(sample.depth, ax=ax, title=sample.name if title is None else title)
    cam = sample.intrinsics.to_camera()
    for p in sample.truth.get("people", []):
        uv = cam.project(np.asarray(p["position_m"], float))
        if np.all(np.isfinite(uv)) and cam.in_image(uv)[0]:
            ax.plot(*uv, "o", mfc="none", mec="red", ms=9, mew=1.5)
            ax.annotate(f"person {p['id']}, {p['height_m']:.2f} m", uv, xytext=(5, 5),
                        textcoords="offset points", color="red", fontsize=7)
    for d in sample.truth.get("distractors", []):
        pos = d.get("position_m")
        if pos is None:
            continue
        uv = cam.project(np.asarray(pos, float))
        if np.all(np.isfinite(uv)) and cam.in_image(uv)[0]:
            ax.plot(*uv, "s", mfc="none", mec="white", ms=7)
            ax.annotate(d.get("label", ""), uv, xytext=(5, -9), textcoords="offset points", color="w", fontsize=6)
    h, w = sample.depth.shape
    ax.set_xlim(-0.5, w - 0.5)
    ax.set_ylim(h - 0.5, -0.5)
    return ax
