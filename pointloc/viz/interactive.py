"""Interactive views for notebooks, each with a static fallback.

In JupyterLab started by ``bash scripts/run.sh lab`` (``POINTLOC_INTERACTIVE=1``, see
:func:`pointloc.viz.setup_notebook`) the 3D scene is a pyvista view you can turn (trame backend)
and a threshold is an ipywidgets slider. Everywhere else (nbval, ``nbconvert --execute``, the
docs) the same calls draw a static picture with matplotlib, so the saved notebook shows an image
and its text output stays the same on every machine.
"""
from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InputError
from . import new_axes

__all__ = ["is_interactive", "stereo_scene_plotter", "show_3d", "threshold_slider"]


def is_interactive() -> bool:
    """True in a kernel of ``bash scripts/run.sh lab`` (``POINTLOC_INTERACTIVE=1``)."""
    return os.environ.get("POINTLOC_INTERACTIVE", "") == "1"


def _frustum(pv: Any, camera: Any, cam2left: Any, depth_m: float) -> Any:
    """Lines of a camera's viewing pyramid (apex and image corners at ``depth_m``), left frame."""
    w, h = camera.width, camera.height
    corners = np.array([[0, 0], [w, 0], [w, h], [0, h]], float)
    rays = np.column_stack([(corners[:, 0] - camera.cx) / camera.fx, (corners[:, 1] - camera.cy) / camera.fy,
                            np.ones(4)]) * depth_m
    pts = cam2left.apply(np.vstack([np.zeros((1, 3)), rays]))
    lines = [2, 0, 1, 2, 0, 2, 2, 0, 3, 2, 0, 4, 5, 1, 2, 3, 4, 1]
    return pv.PolyData(pts, lines=np.array(lines))


def stereo_scene_plotter(rig: Any, eye_m: ArrayLike | None = None, fingertip_m: ArrayLike | None = None,
                         target_m: ArrayLike | None = None, objects_m: ArrayLike | None = None,
                         frustum_m: float = 0.4, window_size: tuple[int, int] = (800, 520)) -> tuple[Any, list[tuple[str, str]]]:
    """A pyvista scene of the stereo rig, the line of sight and the target (left camera frame).

    Parameters
    ----------
    rig : StereoRig
    eye_m, fingertip_m, target_m : (3,) metres, optional
        The located eye, fingertip and target (left camera frame: x right, y down, z forward).
    objects_m : (N, 3) metres, optional
        Other objects' centres (e.g. a studio sample's truth).
    frustum_m : float
        Depth at which the cameras' viewing pyramids are cut, metres.

    Returns
    -------
    plotter : pyvista.Plotter
        Camera looking forward from behind and above the rig, y down.
    legend : list of (label, colour)
        What each colour shows (used by :func:`show_3d`).
    """
    import pyvista as pv

    pl = pv.Plotter(off_screen=not is_interactive(), window_size=list(window_size))
    pl.set_background("white")
    legend: list[tuple[str, str]] = []
    from ..transforms import Transform

    left2left = Transform(np.eye(3), np.zeros(3))
    pl.add_mesh(_frustum(pv, rig.left, left2left, frustum_m), color="tab:blue", line_width=2)
    pl.add_mesh(_frustum(pv, rig.right, rig.left2right.inverse(), frustum_m), color="tab:cyan", line_width=2)
    legend += [("left camera", "tab:blue"), ("right camera", "tab:cyan")]
    if objects_m is not None and len(np.atleast_2d(objects_m)):
        pl.add_mesh(pv.PolyData(np.atleast_2d(np.asarray(objects_m, float))), color="gray", point_size=14,
                    render_points_as_spheres=True)
        legend.append(("objects", "gray"))
    if eye_m is not None:
        E = np.asarray(eye_m, float)
        pl.add_mesh(pv.Sphere(radius=0.03, center=E), color="orange")
        legend.append(("eye", "orange"))
        if fingertip_m is not None:
            Ft = np.asarray(fingertip_m, float)
            pl.add_mesh(pv.Sphere(radius=0.02, center=Ft), color="magenta")
            legend.append(("fingertip", "magenta"))
            end = np.asarray(target_m, float) if target_m is not None else E + 3.0 * (Ft - E) / np.linalg.norm(Ft - E)
            pl.add_mesh(pv.Line(E, end), color="red", line_width=3)
            legend.append(("line of sight", "red"))
    if target_m is not None:
        pl.add_mesh(pv.Sphere(radius=0.05, center=np.asarray(target_m, float)), color="gold")
        legend.append(("target", "gold"))
    pl.add_axes(xlabel="x (m)", ylabel="y (m)", zlabel="z (m)")
    pts = [np.zeros(3), rig.left2right.inverse().apply(np.zeros((1, 3)))[0]]
    pts += [np.asarray(p, float) for p in (eye_m, fingertip_m, target_m) if p is not None]
    c = np.mean(pts, axis=0)
    pl.camera.focal_point = c
    pl.camera.position = c + np.array([1.6, -1.4, -2.2])
    pl.camera.up = (0.0, -1.0, 0.0)
    return pl, legend


def show_3d(plotter: Any, legend: Sequence[tuple[str, str]] = (), ax: Any = None, title: str = "") -> Any:
    """Show a pyvista scene: an interactive view in ``run.sh lab``, else a static image on ``ax``.

    The static image is the off-screen render drawn with matplotlib, its legend outside the
    picture on the right. Returns the Axes of the still image, or None once the interactive
    view is displayed.
    """
    if is_interactive():
        if legend:
            plotter.add_legend([[label, color] for label, color in legend], bcolor="white", size=(0.22, 0.25),
                               loc="upper right")
        return plotter.show(jupyter_backend="trame")
    from matplotlib.patches import Patch

    img = plotter.screenshot(return_img=True)
    plotter.close()
    ax = new_axes(ax, figsize=(8.5, 5))
    ax.imshow(img)
    ax.set_axis_off()
    ax.set_title(title)
    if legend:
        ax.legend(handles=[Patch(color=c, label=l) for l, c in legend], loc="upper left",
                  bbox_to_anchor=(1.01, 1.0), frameon=False)
    return ax


def threshold_slider(update: Callable[..., Any], values: Sequence[float], value: float,
                     description: str = "threshold", static_values: Sequence[float] | None = None) -> Any:
    """Run ``update(v=...)`` under a slider over ``values`` (``run.sh lab``) or, statically, for
    ``static_values`` (default ``[value]``) one after the other.

    ``update`` draws or prints what the threshold changes (a figure, a count); in the static
    fallback its outputs simply follow each other in the cell. Returns the ipywidgets control
    (``ipywidgets.interactive``: the slider and ``update``'s output; a cell ending with the call
    shows it) when interactive, else None.
    """
    vals = [float(v) for v in values]
    if float(value) not in vals:
        raise InputError(f"value {value} is not one of the slider's values {vals}")
    if is_interactive():
        import ipywidgets as widgets

        slider = widgets.SelectionSlider(options=vals, value=float(value), description=description,
                                         continuous_update=False)
        return widgets.interactive(update, v=slider)
    for v in static_values if static_values is not None else [value]:
        update(float(v))
    return None
