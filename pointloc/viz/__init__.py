"""Figure helpers (kept apart from the computation: chapter modules never import this).

Every plotting function takes ``ax=`` (a matplotlib Axes; a new figure when omitted), labels
its axes with units and returns the Axes. :func:`setup_notebook` applies the headless settings
every notebook shares (matplotlib inline, pyvista offscreen and static, stable numpy printing),
so nbval sees the same text on every machine.
"""
from __future__ import annotations

import os
from typing import Any

__all__ = ["label_image_axes", "new_axes", "setup_notebook"]


def setup_notebook(dpi: int = 80) -> None:
    """Headless, deterministic settings for notebooks (call once in the first cell).

    - matplotlib: non-interactive figures rendered inline, a fixed DPI and font size;
    - pyvista/VTK: offscreen through EGL, static images in notebooks;
    - numpy: 4 significant decimals and no scientific surprises in printed arrays.
    """
    os.environ.setdefault("PYVISTA_OFF_SCREEN", "true")
    os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")
    import matplotlib
    import numpy as np

    try:  # inside a Jupyter kernel: always inline, whatever MPLBACKEND says
        from IPython import get_ipython

        ip = get_ipython()
        if ip is not None and getattr(ip, "kernel", None) is not None:
            ip.run_line_magic("matplotlib", "inline")
    except ImportError:  # pragma: no cover - no IPython: plain scripts
        pass
    matplotlib.rcParams.update({"figure.dpi": dpi, "font.size": 9, "figure.max_open_warning": 0})
    np.set_printoptions(precision=4, suppress=True, linewidth=100)
    try:  # pyvista is optional at notebook run time
        import pyvista as pv

        pv.OFF_SCREEN = True
        pv.set_jupyter_backend("static")
    except Exception:  # pragma: no cover - pyvista missing or no EGL
        pass


def new_axes(ax: Any = None, figsize: tuple[float, float] = (6.4, 4.8), **kwargs: Any) -> Any:
    """Return ``ax`` or, when None, the Axes of a new figure of ``figsize`` inches."""
    if ax is not None:
        return ax
    import matplotlib.pyplot as plt

    _, ax = plt.subplots(figsize=figsize, **kwargs)
    return ax


def label_image_axes(ax: Any, title: str = "") -> Any:
    """Label an image's axes in pixels (u across, v down) and give it ``title``; returns ``ax``."""
    ax.set_xlabel("u (px)")
    ax.set_ylabel("v (px)")
    ax.set_title(title)
    return ax
