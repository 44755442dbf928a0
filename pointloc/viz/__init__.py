"""Figure helpers (kept apart from the computation: chapter modules never import this).

Every plotting function takes ``ax=`` (a matplotlib Axes; a new figure when omitted), labels
its axes with units and returns the Axes. :func:`setup_notebook` applies the headless settings
every notebook shares (matplotlib inline, pyvista offscreen, stable numpy printing), so nbval
sees the same text on every machine; in JupyterLab started by ``bash scripts/run.sh lab`` it
keeps pyvista interactive (:mod:`pointloc.viz.interactive`). :func:`shared_data` finds a folder
of the real recordings for a notebook cell, or says what the cell needs.
"""
from __future__ import annotations

import os
from pathlib import Path
from typing import Any

__all__ = ["label_image_axes", "legend_outside", "new_axes", "setup_notebook", "shared_data"]


def setup_notebook(dpi: int = 80, interactive: bool | None = None) -> None:
    """Deterministic settings for notebooks (call once in the first cell).

    - matplotlib: figures rendered inline, a fixed DPI and font size;
    - pyvista/VTK: offscreen through EGL; its Jupyter backend ``"trame"`` (a view you can turn)
      when interactive, else ``"static"`` (images);
    - numpy: 4 significant decimals and no scientific surprises in printed arrays.

    Parameters
    ----------
    dpi : int
        Figure resolution.
    interactive : bool, optional
        Default: ``POINTLOC_INTERACTIVE=1`` in the environment, which ``bash scripts/run.sh lab``
        sets for its kernels (nbval, ``nbconvert --execute`` and the docs build run static).
    """
    if interactive is not None:
        os.environ["POINTLOC_INTERACTIVE"] = "1" if interactive else "0"
    live = os.environ.get("POINTLOC_INTERACTIVE", "") == "1"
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
        pv.set_jupyter_backend("trame" if live else "static")
    except Exception:  # pragma: no cover - pyvista missing, no EGL or no trame
        pass


def shared_data(name: str, what: str = "") -> Path | None:
    """The folder ``name`` of the real recordings, or None after printing what a cell needs.

    The recordings live in ``$POINTLOC_SHARED_DATA`` or in ``shared/data`` beside the repository
    (a notebook runs in ``notebooks/``, so ``../../shared/data``); a fresh clone has none, and a
    cell that needs them prints one line and does nothing else.
    """
    env = os.environ.get("POINTLOC_SHARED_DATA")
    root = Path(env) if env else Path.cwd().resolve().parent.parent / "shared" / "data"
    folder = root / name
    if folder.is_dir():
        return folder
    print(f"skipped: this cell needs the real recordings {folder}{' (' + what + ')' if what else ''}; "
          "a fresh clone has none (set POINTLOC_SHARED_DATA to their folder)")
    return None


def new_axes(ax: Any = None, figsize: tuple[float, float] = (6.4, 4.8), **kwargs: Any) -> Any:
    """Return ``ax`` or, when None, the Axes of a new figure of ``figsize`` inches."""
    if ax is not None:
        return ax
    import matplotlib.pyplot as plt

    _, ax = plt.subplots(figsize=figsize, **kwargs)
    return ax


def legend_outside(ax: Any, fontsize: float = 7, **kwargs: Any) -> Any:
    """The Axes' legend outside its data, to the right of the plot (so it never covers the data);
    ``tight_layout`` and ``bbox_inches="tight"`` make room for it. A light grey box, so white
    markers (the truth drawn on images) stay visible. Returns the legend."""
    kw = {"loc": "upper left", "bbox_to_anchor": (1.01, 1.0), "borderaxespad": 0.0, "fontsize": fontsize,
          "facecolor": "0.82", "framealpha": 1.0}
    return ax.legend(**{**kw, **kwargs})


def label_image_axes(ax: Any, title: str = "") -> Any:
    """Label an image's axes in pixels (u across, v down) and give it ``title``; returns ``ax``."""
    ax.set_xlabel("u (px)")
    ax.set_ylabel("v (px)")
    ax.set_title(title)
    return ax
