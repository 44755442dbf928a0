"""Figures of chapter 7 (robot motion): top-down floor maps with courses, arrival errors.

Every function takes ``ax=`` (a new figure when omitted), labels its axes in metres and returns
the Axes. The top view has X to the right and Z (the camera's forward direction) up, which is
the view from above the floor.

Notebook: ``notebooks/07-robot-motion.ipynb``.
"""
from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from . import legend_outside, new_axes

__all__ = ["plot_floor_map", "plot_course", "plot_arrival_errors", "plot_pose"]


def plot_floor_map(
    floor_map: Any, ax: Any = None, clearance_m: float | None = None, target_xz: ArrayLike | None = None,
    color: str = "0.45",
) -> Any:
    """Draw the obstacles of a :class:`pointloc.robot.FloorMap` from above.

    Parameters
    ----------
    floor_map : FloorMap
        Circles are filled discs, point obstacles small dots.
    clearance_m : float, optional
        Draw each circle's clearance boundary (radius + clearance) dashed.
    target_xz : array_like, shape (2,), optional
        Mark the target with a star.
    """
    import matplotlib.patches as mpatches

    ax = new_axes(ax)
    for x, z, r in floor_map.circles:
        ax.add_patch(mpatches.Circle((x, z), r, color=color, alpha=0.8, lw=0))
        if clearance_m:
            ax.add_patch(mpatches.Circle((x, z), r + clearance_m, fill=False, ls="--", lw=0.7, color=color))
    if len(floor_map.points):
        ax.plot(floor_map.points[:, 0], floor_map.points[:, 1], ".", ms=1.5, color=color, label="obstacle points")
    if target_xz is not None:
        t = np.asarray(target_xz, dtype=float)
        ax.plot([t[0]], [t[1]], "*", ms=12, color="tab:red", label="target")
    ax.set_aspect("equal")
    ax.set_xlabel("X (m, right)")
    ax.set_ylabel("Z (m, forward)")
    return ax


def plot_pose(pose: Any, ax: Any = None, length_m: float = 0.15, color: str = "k", label: str | None = None) -> Any:
    """Draw a :class:`pointloc.robot.Pose2D` as an arrow of ``length_m`` metres."""
    ax = new_axes(ax)
    d = pose.direction * length_m
    ax.annotate("", xy=(pose.x + d[0], pose.z + d[1]), xytext=(pose.x, pose.z),
                arrowprops={"arrowstyle": "->", "color": color, "lw": 1.5})
    ax.plot([pose.x], [pose.z], "o", ms=4, color=color, label=label)
    return ax


def plot_course(
    plan: Any, execution: Any = None, ax: Any = None, color: str = "tab:blue", label: str | None = None,
) -> Any:
    """Draw a :class:`pointloc.robot.Plan` (waypoints, goal) and optionally the driven path.

    Parameters
    ----------
    plan : Plan
    execution : Execution, optional
        Its trajectory is drawn as a thin line and its final pose as an arrow.
    """
    ax = new_axes(ax)
    w = plan.waypoints
    ax.plot(w[:, 0], w[:, 1], "-o", ms=3, lw=1.5, color=color, label=label or f"plan ({plan.method})")
    g = plan.goal_xz
    ax.plot([g[0]], [g[1]], "x", ms=8, mew=2, color=color)
    if execution is not None:
        tr = execution.trajectory
        ax.plot(tr[:, 0], tr[:, 1], "-", lw=0.8, color=color, alpha=0.7)
        plot_pose(execution.final_pose, ax=ax, color=color)
    ax.set_aspect("equal")
    ax.set_xlabel("X (m, right)")
    ax.set_ylabel("Z (m, forward)")
    return ax


def plot_arrival_errors(
    errors_m: Sequence[float] | ArrayLike, ax: Any = None, bar_m: float = 0.05,
    labels: Sequence[str] | None = None, series: dict[str, ArrayLike] | None = None,
) -> Any:
    """Bar chart of arrival errors (centimetres) per trial with the bar drawn as a line.

    Parameters
    ----------
    errors_m : array_like, shape (N,)
        Arrival errors, metres.
    bar_m : float
        The acceptance bar, metres.
    labels : sequence of str, optional
        Trial names for the x ticks.
    series : dict, optional
        Extra named error series (N,) to draw beside ``errors_m`` (e.g. the straight drive).
    """
    ax = new_axes(ax, figsize=(8, 3.2))
    all_series = {"planned course": np.asarray(errors_m, dtype=float)}
    if series:
        all_series.update({k: np.asarray(v, dtype=float) for k, v in series.items()})
    n = len(all_series["planned course"])
    width = 0.8 / len(all_series)
    x = np.arange(n)
    for i, (name, e) in enumerate(all_series.items()):
        ax.bar(x + (i - (len(all_series) - 1) / 2) * width, e * 100, width, label=name)
    ax.axhline(bar_m * 100, color="tab:red", ls="--", lw=1, label=f"bar {bar_m * 100:.0f} cm")
    ax.set_xlabel("trial")
    ax.set_ylabel("arrival error (cm)")
    if labels is not None:
        ax.set_xticks(x)
        ax.set_xticklabels(labels, rotation=90, fontsize=6)
    legend_outside(ax)
    return ax
