"""The demo (pipeline layer): run the package's main jobs on the bundled data.

``pointloc demo`` calls :func:`run_demo`. It summarises every dataset of the registry, runs the
chapters that are available on one bundled sample each, writes labelled figures to an output
folder (atomically) and returns a summary table (also printed by the CLI).
"""
from __future__ import annotations

import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from . import datasets
from ._fs import check_output_dir
from .errors import InputError

__all__ = ["DemoResult", "run_demo"]


@dataclass
class DemoResult:
    """What the demo did.

    Attributes
    ----------
    out_dir : Path
        Folder the figures were written to.
    figures : list of Path
        The figures written.
    datasets : list of dict
        One row per registry entry: ``name``, ``kind``, ``samples``, ``status``.
    rows : list of (str, str)
        Summary table: what was measured and its value.
    seconds : float
        Wall time of the demo.
    """

    out_dir: Path
    figures: list[Path] = field(default_factory=list)
    datasets: list[dict[str, Any]] = field(default_factory=list)
    rows: list[tuple[str, str]] = field(default_factory=list)
    seconds: float = 0.0

    def table(self) -> str:
        """The summary as aligned text."""
        lines = ["datasets:"]
        w = max(len(d["name"]) for d in self.datasets)
        for d in self.datasets:
            lines.append(f"  {d['name']:<{w}}  {d['kind']:<8}  {d['samples']:>5}  {d['status']}")
        lines.append("results:")
        w = max((len(k) for k, _ in self.rows), default=0)
        for k, v in self.rows:
            lines.append(f"  {k:<{w}}  {v}")
        lines.append("figures:")
        lines.extend(f"  {p}" for p in self.figures)
        lines.append(f"done in {self.seconds:.1f} s")
        return "\n".join(lines)


def _dataset_rows() -> list[dict[str, Any]]:
    rows = []
    for entry in datasets.list_datasets():
        if entry.kind == "studio":
            n = len(datasets.sample_dirs(entry.name))
            if n == 0:
                status = "not built (pointloc data build)"
            else:
                problems = datasets.verify(entry.name)
                status = "manifest ok" if not problems else f"MANIFEST MISMATCH: {problems[0]}"
        elif entry.kind == "package":
            n, status = 1, "shipped by scikit-image"
        else:
            n = len(datasets.OPENCV_STEREO_SHA256) if entry.available() else 0
            status = "downloaded" if n else "not downloaded (pointloc data fetch)"
        rows.append({"name": entry.name, "kind": entry.kind, "samples": n, "status": status})
    return rows


def run_demo(out_dir: str | os.PathLike[str] = "pointloc-demo", trial: int = 1, people_frame: int = 30) -> DemoResult:
    """Run the demo and write its figures to ``out_dir``.

    Parameters
    ----------
    out_dir : path-like
        Folder for the figures (created).
    trial : int
        Which ``pointing-30`` trial the mission runs on.
    people_frame : int
        First of the three ``people-d435`` frames the detector runs on (frame 30 starts a
        sequence with six people, five of them to find: the sixth, 6 m away, is 17 % visible
        with its head out of view).

    Returns
    -------
    DemoResult
        Figures written, dataset table and the summary rows.
    """
    # every argument and the output folder are checked before any work or figure
    n_trials = len(datasets.sample_dirs("pointing-30"))
    if n_trials and not 0 <= trial < n_trials:
        raise InputError(f"trial (--trial) must be 0..{n_trials - 1}, got {trial}")
    n_frames = len(datasets.sample_dirs("people-d435"))
    if n_frames and not 0 <= people_frame <= n_frames - 3:
        raise InputError(f"people_frame (--people-frame) must be 0..{n_frames - 3}, got {people_frame}")
    check_output_dir(out_dir, "--out")
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    from .viz.overview import save_figure, show_depth, show_image

    t0 = time.perf_counter()
    res = DemoResult(Path(out_dir))
    res.datasets = _dataset_rows()

    # Real rectified pair shipped by scikit-image: depth from ground-truth disparity.
    m = datasets.motorcycle()
    z = m.depth_m
    known = np.isfinite(z)
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.8))
    show_image(m.left, ax=axes[0], title="Middlebury 2014 Motorcycle, left")
    show_depth(z, ax=axes[1], title="depth Z = f B / (d + doffs)")
    res.figures.append(save_figure(fig, res.out_dir / "motorcycle-depth.png"))
    plt.close(fig)
    res.rows.append(("motorcycle depth range (m)", f"{np.min(z[known]):.3f} .. {np.max(z[known]):.3f}"))
    res.rows.append(("motorcycle pixels with truth", f"{known.mean() * 100:.1f} %"))

    if datasets.sample_dirs("pointing-30"):
        _demo_mission(res, plt, trial)
    if datasets.sample_dirs("people-d435"):
        _demo_people(res, plt, people_frame)
    res.seconds = time.perf_counter() - t0
    return res


def _demo_mission(res: DemoResult, plt: Any, trial: int) -> None:
    """Locate, plan and drive on one bundled pointing trial; three figures."""
    from .fmatrix import fundamental_from_rig
    from matplotlib.patches import Circle

    from .mission import run_mission, true_floor_map
    from .robot import FloorFrame
    from .viz import legend_outside
    from .viz.overview import save_figure
    from .viz.pointing import show_locate
    from .viz.robot import plot_course, plot_floor_map
    from .viz.stereo import show_epipolar_lines

    samples = datasets.load("pointing-30")
    if not 0 <= trial < len(samples):
        raise InputError(f"trial must be 0..{len(samples) - 1}, got {trial}")
    s = samples[trial]
    truth = s.truth
    floor = truth["floor"]  # the rig's set-up calibration (also in rig.json as "floor")
    m = run_mission(s.left, s.right, s.rig, floor, seed=0)
    loc = m.located
    res.rows.append((f"{s.name}: locate status", loc.status))
    fig, ax = plt.subplots(figsize=(7, 5.2))
    show_locate(s.left, loc, ax=ax, truth=truth, title=f"{s.name}: eye, fingertip, line of sight, target")
    res.figures.append(save_figure(fig, res.out_dir / "locate-left.png"))
    plt.close(fig)
    if loc.target is None:
        return
    t = loc.target
    true_c = np.asarray(truth["target_position_m"], dtype=float)
    pos = np.asarray(t["position_m"], dtype=float)
    res.rows.append(("target found", f"{t.get('label')} at {np.round(pos, 3).tolist()} m"))
    res.rows.append(("target truth", f"{np.round(true_c, 3).tolist()} m (id {truth['target_id']})"))
    res.rows.append(("target 3D error (cm)", f"{np.linalg.norm(pos - true_c) * 100:.1f}"))
    res.rows.append(("target distance (m)", f"{t['distance_m']:.3f} (truth {np.linalg.norm(true_c):.3f})"))
    # the target's epipolar line in the right image (the report's Figure 7)
    F = fundamental_from_rig(s.rig)
    fig, ax = plt.subplots(figsize=(7, 5.2))
    pr = None if t.get("pixel_right") is None else np.asarray(t["pixel_right"], float)[None]
    show_epipolar_lines(s.right, F, np.asarray(t["pixel"], float)[None], pr, ax=ax,
                        colors=["yellow"], linewidth=1.5, title="right image: the target's epipolar line and match")
    res.figures.append(save_figure(fig, res.out_dir / "epipolar-right.png"))
    plt.close(fig)
    if m.plan is not None and m.execution is not None:
        frame = FloorFrame.from_plane(floor)
        true_xz = frame.floor_xz(true_c[None])[0]
        _, _, true_map = true_floor_map(truth)
        fig, ax = plt.subplots(figsize=(6, 6))
        plot_floor_map(m.floor_map, ax=ax, clearance_m=m.plan.required_clearance_m, target_xz=m.plan.target_xz)
        ax.plot([], [], "o", color="0.45", label="obstacles from the images (dashed: + clearance)")
        if m.scene_map is not None:
            for k, table in enumerate(m.scene_map.tables):
                ax.plot(*np.vstack([table.corners_xz, table.corners_xz[:1]]).T, "-", color="tab:green", lw=1.2,
                        label=f"table top {table.height_m:.2f} m up (legs at its corners)" if k == 0 else None)
        for k, (x, z, r) in enumerate(true_map.circles):
            ax.add_patch(Circle((x, z), r, fill=False, color="k", lw=1.0,
                                label="true obstacles (not known to the robot)" if k == 0 else None))
        plot_course(m.plan, m.execution, ax=ax)
        ax.plot(*true_xz, "*", color="gold", ms=14, mec="k", label="true target")
        ax.set_xlabel("x on the floor (m)")
        ax.set_ylabel("z on the floor (m)")
        ax.set_aspect("equal")
        legend_outside(ax)
        ax.set_title("top-down course: obstacles, plan, simulated drive")
        res.figures.append(save_figure(fig, res.out_dir / "course-top-down.png"))
        plt.close(fig)
        steps = ", ".join(f"turn {st.turn_deg:+.1f} deg / drive {st.drive_m:.3f} m" for st in m.plan.steps)
        res.rows.append(("course", f"{m.plan.method}: {steps}"))
        res.rows.append(("arrival error to planned goal (cm)", f"{m.execution.arrival_error_m * 100:.2f}"))
        res.rows.append(("arrival error to true goal (cm)", f"{m.execution.arrival_error_to(true_xz) * 100:.2f}"))
        n_fp = 0 if m.scene_map is None else len(m.scene_map.footprints)
        res.rows.append(("obstacle map from the images", f"{n_fp} footprints, {len(m.floor_map.circles)} circles planned on"))
        res.rows.append(("course clearance from true obstacles (m)",
                         f"{true_map.path_distance(m.plan.waypoints):.3f} (needs radius + 2 cm = {m.plan.car.radius_m + 0.02:.2f})"))
    res.rows.append(("locate time (ms)", f"{loc.timing_ms.get('total', float('nan')):.0f}"))


def _demo_people(res: DemoResult, plt: Any, first: int) -> None:
    """The people detector on three frames of the bundled D435 sequences; one figure."""
    from .humans import PeopleDetector
    from .humans.evaluate import score_frame
    from .viz.humans import plot_detections_image
    from .viz.overview import save_figure

    frames = datasets.load("people-d435")
    if not 0 <= first <= len(frames) - 3:
        raise InputError(f"people_frame must be 0..{len(frames) - 3}, got {first}")
    frames = frames[first:first + 3]
    det = PeopleDetector(frames[0].intrinsics)
    found = [det.detect(f.depth, f.color) for f in frames]
    scores = [score_frame(x, f.truth) for x, f in zip(found, frames)]
    s, d, sc = frames[-1], found[-1], scores[-1]
    truth = s.truth.get("people", [])
    fig, ax = plt.subplots(figsize=(7, 5.2))
    plot_detections_image(s.color if s.color is not None else s.depth, d.people, s.intrinsics, ax=ax,
                          title=f"{s.name}: {sc.tp} of {sc.expected} people to find found, {sc.fp} false",
                          truth=truth)
    res.figures.append(save_figure(fig, res.out_dir / "people-found.png"))
    plt.close(fig)
    # "to find": the truth people whose head is in view, at least 30 % visible, within 6 m
    counts = ", ".join(f"{x.tp}/{x.expected} ({x.fp} false)" for x in scores)
    res.rows.append(("people found / to find (3 frames)", counts))
    res.rows.append(("people chain, cached floor (ms)", f"{d.timing_ms.get('total', float('nan')):.1f}"))
