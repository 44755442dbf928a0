"""Figures of chapters 2 and 3 (notebooks 02 and 03): detections, the line of sight, Figure 6.

Every function takes ``ax=`` (a new figure when omitted), labels its axes with units and
returns the Axes.
"""
from __future__ import annotations

from typing import Any, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import label_image_axes, legend_outside, new_axes

__all__ = ["show_features", "show_locate", "plot_rate_vs", "show_ray_profile", "show_fingertip_depth"]


def _box(ax: Any, box: Sequence[float], color: str, label: str | None = None) -> None:
    from matplotlib.patches import Rectangle

    x, y, w, h = [float(v) for v in box]
    ax.add_patch(Rectangle((x - 0.5, y - 0.5), w, h, fill=False, edgecolor=color, linewidth=1.5, label=label))


def show_features(image: NDArray[Any], features: Any, truth: dict[str, Any] | None = None, ax: Any = None,
                  title: str = "", show_skin: bool = True) -> Any:
    """Chapter 2 detections on an image: face box, eye, skin mask, hand and fingertip.

    Parameters
    ----------
    image : (H, W, 3) uint8 RGB
    features : pointloc.fingertip.Features
    truth : dict, optional
        A pointing sample's truth: its ``face_box``, ``eye_px`` and ``fingertip_px`` are drawn
        as dashed / hollow markers.
    """
    ax = new_axes(ax)
    im = image.astype(float) / 255.0
    if show_skin and features.skin is not None:
        im = im.copy()
        im[features.skin] = 0.5 * im[features.skin] + 0.5 * np.array([0.0, 1.0, 0.0])
    if features.hand is not None:
        im[features.hand.mask] = 0.5 * im[features.hand.mask] + 0.5 * np.array([1.0, 0.0, 1.0])
    ax.imshow(im)
    if features.face is not None:
        _box(ax, features.face, "yellow", "face")
    for b in features.eye_boxes:
        _box(ax, b, "cyan")
    if features.eye is not None:
        ax.plot(*features.eye, "c+", ms=10, mew=2, label="eye")
    if features.fingertip is not None:
        ax.plot(*features.fingertip, "m+", ms=10, mew=2, label="fingertip")
    if truth is not None:
        ax.plot(*truth["eye_px"], "wo", mfc="none", ms=8, label="true eye")
        ax.plot(*truth["fingertip_px"], "ws", mfc="none", ms=8, label="true fingertip")
    label_image_axes(ax, title)
    legend_outside(ax)
    return ax


def show_locate(image: NDArray[Any], result: Any, ax: Any = None, title: str = "Figure 6",
                truth: dict[str, Any] | None = None) -> Any:
    """The report's Figure 6: eye, fingertip, line of sight and the detected object.

    Parameters
    ----------
    image : (H, W, 3) uint8 RGB left image
    result : pointloc.pipeline.LocateResult (or its ``to_dict()``)
    truth : dict, optional
        Draws the true target centre.
    """
    ax = new_axes(ax)
    d = result if isinstance(result, dict) else result.to_dict()
    ax.imshow(image)
    H, W = image.shape[:2]
    if d.get("face") is not None:
        _box(ax, d["face"], "yellow", "face")
    if d.get("eye") is not None and d.get("fingertip") is not None:
        e = np.asarray(d["eye"], float)
        f = np.asarray(d["fingertip"], float)
        end = None
        if d.get("target") is not None:
            end = np.asarray(d["target"]["pixel"], float)
        else:
            v = f - e
            end = f + v / max(np.linalg.norm(v), 1e-9) * max(H, W)
        ax.plot([e[0], end[0]], [e[1], end[1]], "-", color="orange", lw=1.5, label="line of sight")
        ax.plot(*e, "c+", ms=12, mew=2, label="eye")
        ax.plot(*f, "m+", ms=12, mew=2, label="fingertip")
    t = d.get("target")
    if t is not None:
        ax.plot(*t["pixel"], "rx", ms=12, mew=2, label="target")
        txt = t["label"]
        if t.get("distance_m") is not None:
            txt += f"\n{t['distance_m']:.2f} m"
        ax.annotate(txt, t["pixel"], xytext=(8, -8), textcoords="offset points", color="white",
                    fontsize=8, bbox={"facecolor": "black", "alpha": 0.6, "pad": 2})
    if truth is not None and "target_px" in truth:
        ax.plot(*truth["target_px"], "wo", mfc="none", ms=10, label="true target")
    ax.set_xlim(-0.5, W - 0.5)
    ax.set_ylim(H - 0.5, -0.5)
    label_image_axes(ax, f"{title}: status {d['status']}")
    legend_outside(ax)
    return ax


def plot_rate_vs(x: ArrayLike, rates: dict[str, ArrayLike], xlabel: str, ax: Any = None,
                 bar: float | None = 0.9, title: str = "") -> Any:
    """Correct-target rate (0..1) of one or more methods against a swept variable."""
    ax = new_axes(ax)
    xs = np.asarray(x, float)
    for name, r in rates.items():
        ax.plot(xs, np.asarray(r, float) * 100, "o-", label=name)
    if bar is not None:
        ax.axhline(bar * 100, color="grey", ls="--", lw=1, label=f"{bar * 100:.0f} % bar")
    ax.set_ylim(-5, 105)
    ax.set_xlabel(xlabel)
    ax.set_ylabel("correct target (%)")
    if title:
        ax.set_title(title)
    legend_outside(ax, fontsize=8)
    ax.grid(alpha=0.3)
    return ax


def show_ray_profile(cast: Any, ax: Any = None, title: str = "3D line of sight cast into the scene") -> Any:
    """Depth of the 3D ray and of the surface seen along the 2D line (a :class:`pointloc.los.RayCast`)."""
    ax = new_axes(ax)
    ax.plot(cast.ts, cast.ray_points[:, 2], "-", color="orange", label="ray depth")
    ax.plot(cast.ts, cast.points[:, 2], ".", ms=3, color="tab:blue", label="surface depth (stereo)")
    if cast.hit >= 0:
        ax.axvline(cast.ts[cast.hit], color="red", ls="--", label="hit")
    ax.set_xlabel("position along the 2D line of sight (px from the eye)")
    ax.set_ylabel("depth Z (m)")
    ax.set_title(title)
    legend_outside(ax, fontsize=8)
    return ax


def show_fingertip_depth(image: NDArray[Any], hand_mask: NDArray[Any], tips: dict[str, ArrayLike],
                         truth_tip: ArrayLike | None = None, half_px: int = 40, ax: Any = None,
                         title: str = "fingertip: 2D outline against depth") -> Any:
    """A crop around the hand: its outline, fingertip estimates and the true fingertip.

    Parameters
    ----------
    image : (H, W, 3) uint8 RGB (left image)
    hand_mask : (H, W) bool, the hand blob
    tips : dict name -> (2,) pixel (u, v), e.g. the 2D tip and the depth tip
    truth_tip : (2,) the true fingertip pixel, optional
    half_px : int, half side of the crop (px) around the true tip (or the first estimate)
    """
    ax = new_axes(ax)
    c = np.asarray(truth_tip if truth_tip is not None else next(iter(tips.values())), float).reshape(2)
    H, W = image.shape[:2]
    x0, x1 = int(max(0, c[0] - half_px)), int(min(W, c[0] + half_px))
    y0, y1 = int(max(0, c[1] - half_px)), int(min(H, c[1] + half_px))
    ax.imshow(image[y0:y1, x0:x1], extent=(x0 - 0.5, x1 - 0.5, y1 - 0.5, y0 - 0.5))
    ax.contour(np.arange(x0, x1), np.arange(y0, y1), np.asarray(hand_mask, float)[y0:y1, x0:x1],
               levels=[0.5], colors="cyan", linewidths=1)
    markers = ["x", "+", "s", "^"]
    for k, (name, uv) in enumerate(tips.items()):
        u, v = np.asarray(uv, float).reshape(2)
        ax.plot(u, v, markers[k % len(markers)], ms=10, mew=2, mfc="none", label=name)
    if truth_tip is not None:
        ax.plot(*c, "o", ms=9, mfc="none", mec="red", mew=1.5, label="true fingertip")
    ax.set_xlim(x0 - 0.5, x1 - 0.5)
    ax.set_ylim(y1 - 0.5, y0 - 0.5)
    label_image_axes(ax, title)
    legend_outside(ax)
    return ax
