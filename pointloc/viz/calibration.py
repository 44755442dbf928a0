"""Figures of chapter 1 (stereo calibration, ``notebooks/01-calibration.ipynb``).

Every function takes ``ax=`` (a new figure when omitted), labels its axes with units and
returns the Axes (or the array of Axes for multi-panel figures).
"""
from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from . import label_image_axes, new_axes

__all__ = [
    "plot_corners",
    "plot_cube_views",
    "plot_residuals",
    "plot_chessboard_corners",
    "plot_rig_top_view",
]


def plot_corners(
    image: ArrayLike,
    detected: ArrayLike | None = None,
    reprojected: ArrayLike | None = None,
    quads: ArrayLike | None = None,
    ax: Any = None,
    title: str | None = None,
    zoom: bool = True,
) -> Any:
    """An image with detected corners (circles), reprojected points (crosses) and sticker quads.

    Parameters
    ----------
    image : ndarray (H, W, 3) or (H, W)
    detected, reprojected : array_like (N, 2), optional
        Pixels (u, v).
    quads : array_like (Q, 4, 2), optional
        Sticker outlines.
    zoom : bool
        Crop the view to the points (with a margin).
    """
    ax = new_axes(ax)
    img = np.asarray(image)
    ax.imshow(img, cmap="gray" if img.ndim == 2 else None, interpolation="nearest")
    if quads is not None:
        for q in np.asarray(quads):
            qq = np.vstack([q, q[:1]])
            ax.plot(qq[:, 0], qq[:, 1], "-", color="magenta", lw=0.8)
    pts = []
    if detected is not None:
        d = np.asarray(detected)
        ax.plot(d[:, 0], d[:, 1], "o", mfc="none", mec="yellow", ms=4, mew=0.8, label="detected")
        pts.append(d)
    if reprojected is not None:
        r = np.asarray(reprojected)
        ax.plot(r[:, 0], r[:, 1], "+", color="cyan", ms=5, mew=0.8, label="reprojected")
        pts.append(r)
    if zoom and pts:
        allp = np.vstack(pts)
        lo, hi = allp.min(axis=0), allp.max(axis=0)
        m = 0.15 * float(np.max(hi - lo)) + 10
        ax.set_xlim(max(lo[0] - m, -0.5), min(hi[0] + m, img.shape[1] - 0.5))
        ax.set_ylim(min(hi[1] + m, img.shape[0] - 0.5), max(lo[1] - m, -0.5))
    if pts:
        ax.legend(loc="lower right", fontsize=7)
    label_image_axes(ax, title)
    return ax


def plot_cube_views(
    left: ArrayLike,
    right: ArrayLike,
    calib: Any,
    detections: tuple[Any, Any] | None = None,
    axes: Any = None,
) -> Any:
    """The report's Figure 3: the cube in both views, detected corners and reprojected points.

    Parameters
    ----------
    left, right : ndarray (H, W, 3)
        The stereo pair.
    calib : pointloc.calibration.StereoCalibration
        Calibration of the pair from this view (its first view is drawn).
    detections : (CubeDetection, CubeDetection), optional
        Detections in the left and right images (quads and the matched corners); without them
        only the reprojections are drawn.
    axes : array of two Axes, optional
    """
    if axes is None:
        import matplotlib.pyplot as plt

        _, axes = plt.subplots(1, 2, figsize=(10, 4.2))
    for k, (img, cam_cal, cam) in enumerate(((left, calib.left, calib.rig.left),
                                             (right, calib.right, calib.rig.right))):
        det = None if detections is None else detections[k]
        name = "left" if k == 0 else "right"
        if det is not None:
            rep = cam.project(det.world, cam_cal.extrinsics[0])
            plot_corners(img, det.pixels, rep, det.quads, ax=axes[k],
                         title=f"{name}: {len(det.pixels)} corners, RMS {cam_cal.rms_px:.2f} px")
        else:
            plot_corners(img, ax=axes[k], title=name, zoom=False)
    return axes


def plot_residuals(residuals: ArrayLike, ax: Any = None, label: str | None = None,
                   title: str | None = None) -> Any:
    """Scatter of reprojection residuals (N, 2) in pixels, with the RMS in the legend."""
    ax = new_axes(ax, figsize=(4, 4))
    r = np.asarray(residuals, dtype=float)
    rms = float(np.sqrt(np.mean(np.sum(r ** 2, axis=1))))
    ax.plot(r[:, 0], r[:, 1], ".", ms=3, label=f"{label + ': ' if label else ''}RMS {rms:.3f} px")
    lim = max(0.5, float(np.max(np.abs(r))) * 1.1)
    ax.set_xlim(-lim, lim)
    ax.set_ylim(-lim, lim)
    ax.axhline(0, color="0.6", lw=0.5)
    ax.axvline(0, color="0.6", lw=0.5)
    ax.set_aspect("equal")
    ax.set_xlabel("du (px)")
    ax.set_ylabel("dv (px)")
    ax.legend(loc="upper right", fontsize=7)
    if title:
        ax.set_title(title)
    return ax


def plot_chessboard_corners(image: ArrayLike, corners: ArrayLike, pattern: tuple[int, int] = (9, 6),
                            ax: Any = None, title: str | None = None) -> Any:
    """A chessboard view with its detected inner corners (OpenCV's drawing order as a path)."""
    ax = new_axes(ax)
    img = np.asarray(image)
    ax.imshow(img, cmap="gray" if img.ndim == 2 else None)
    c = np.asarray(corners)
    ax.plot(c[:, 0], c[:, 1], "-", color="orange", lw=0.6)
    ax.plot(c[:, 0], c[:, 1], "o", mfc="none", mec="red", ms=3)
    ax.plot(c[0, 0], c[0, 1], "s", mfc="none", mec="lime", ms=6, label="first corner")
    ax.legend(loc="lower right", fontsize=7)
    label_image_axes(ax, title)
    return ax


def plot_rig_top_view(rig: Any, target2left: Any = None, ax: Any = None, size_m: float = 0.05,
                      title: str | None = None) -> Any:
    """Bird's-eye view (x-z plane of the left camera, metres) of both cameras and the target.

    Parameters
    ----------
    rig : StereoRig
    target2left : Transform, optional
        Pose of the calibration target in the left frame (its origin is drawn).
    size_m : float
        Length of the drawn optical axes, metres.
    """
    ax = new_axes(ax, figsize=(5, 4))
    right2left = rig.left2right.inverse()
    for name, R, c, col in (("left", np.eye(3), np.zeros(3), "C0"),
                            ("right", right2left.R, right2left.t, "C1")):
        z = R @ np.array([0, 0, size_m])
        x = R @ np.array([size_m / 2, 0, 0])
        ax.plot([c[0], c[0] + z[0]], [c[2], c[2] + z[2]], "-", color=col, lw=1.5)
        ax.plot([c[0] - x[0], c[0] + x[0]], [c[2] - x[2], c[2] + x[2]], "-", color=col, lw=3,
                label=f"{name} camera")
    if target2left is not None:
        t = target2left.t
        ax.plot(t[0], t[2], "ks", ms=6, label="target")
    ax.set_aspect("equal")
    ax.set_xlabel("x, left camera frame (m)")
    ax.set_ylabel("z, left camera frame (m)")
    ax.legend(fontsize=7)
    ax.set_title(title or f"baseline {rig.baseline * 1000:.1f} mm")
    return ax
