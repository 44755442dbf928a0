"""Figures of the overview notebook and the demo: datasets and camera conventions."""
from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from . import label_image_axes, new_axes

__all__ = ["show_depth", "show_image", "show_camera_frame", "save_figure"]


def show_image(image: NDArray[Any], ax: Any = None, title: str = "") -> Any:
    """Show an RGB or grey image with pixel axes (u right, v down)."""
    ax = new_axes(ax)
    ax.imshow(image, cmap="gray" if image.ndim == 2 else None)
    label_image_axes(ax, title)
    return ax


def show_depth(depth_m: NDArray[Any], ax: Any = None, title: str = "", vmax: float | None = None) -> Any:
    """Show a depth map in metres with a labelled colour bar; unknown pixels (NaN/inf) are grey."""
    ax = new_axes(ax)
    d = np.where(np.isfinite(depth_m), depth_m, np.nan)
    import matplotlib.pyplot as plt

    cmap = plt.get_cmap("viridis").copy()
    cmap.set_bad("0.6")
    im = ax.imshow(d, cmap=cmap, vmin=np.nanmin(d) if np.isfinite(d).any() else 0, vmax=vmax)
    ax.figure.colorbar(im, ax=ax, label="depth Z (m)", shrink=0.8)
    label_image_axes(ax, title)
    return ax


def show_camera_frame(ax: Any = None) -> Any:
    """Sketch the camera frame convention: x right, y down, z forward, and the image plane."""
    ax = new_axes(ax, figsize=(4.5, 4.0))
    ax.annotate("", xy=(1, 0), xytext=(0, 0), arrowprops=dict(arrowstyle="->", color="C3", lw=2))
    ax.annotate("", xy=(0, -1), xytext=(0, 0), arrowprops=dict(arrowstyle="->", color="C2", lw=2))
    ax.plot(0, 0, "o", color="C0", ms=10, mfc="none", mew=2)
    ax.plot(0, 0, ".", color="C0", ms=6)
    ax.text(1.05, 0, "x (right, m)", color="C3", va="center")
    ax.text(0.05, -1.05, "y (down, m)", color="C2", va="top")
    ax.text(0.1, 0.12, "z (forward, out of the page, m)", color="C0")
    ax.add_patch(__import__("matplotlib").patches.Rectangle((-0.6, -0.45), 1.2, 0.9, fill=False, ls="--", color="0.5"))
    ax.text(-0.6, 0.5, "image: u right (px), v down (px), (0,0) top-left pixel centre", fontsize=7, color="0.3")
    ax.set_xlim(-0.8, 1.8)
    ax.set_ylim(-1.3, 0.8)
    ax.set_aspect("equal")
    ax.axis("off")
    ax.set_title("camera frame (y drawn downward)")
    return ax


def save_figure(fig: Any, path: str | os.PathLike[str], dpi: int = 100) -> Path:
    """Save a figure atomically (temporary file, then rename); returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.tmp{os.getpid()}{path.suffix}")
    try:
        fig.savefig(tmp, dpi=dpi, bbox_inches="tight")
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path
