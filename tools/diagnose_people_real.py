"""Diagnose the people chain on the real frames (issue 15): every candidate with its measures,
the floor fit of the frames without a floor, and the frames with nobody in them.

::

    python tools/diagnose_people_real.py [--data DIR] [--iterations 256 4096]

For each ``uc3m-people`` frame it prints the candidates (accepted ``ACC`` or rejected ``rej``),
labelled by :func:`pointloc.humans.evaluate.label_real_candidates` (``person``, ``thing``,
``-`` neither), with the classifier's probability and the measures that tell people from
things (height, widths, head and neck ratios, leg runs, distance, voxels); then, for every
frame whose status is not ``ok``, the near-horizontal planes RANSAC found (angle, offset,
inliers, points below) and the floor fitted with more hypotheses; then the ``depth-no-people``
frames. Reads the shared data only; writes nothing.
"""
from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from pointloc.errors import DegenerateError
from pointloc.humans import PeopleDetector
from pointloc.humans import stages as S
from pointloc.humans.evaluate import label_real_candidates
from pointloc.recordings import read_cloud_frame, read_depth_frame, read_sample_folder

MEASURES = ("height_m", "width_m", "head_width_m", "shoulder_width_m", "head_ratio", "i_head_w", "i_head_ratio",
            "i_neck_ratio", "p_neck", "i_leg_runs", "head_points", "range_m", "points")
NAMES = {1: "person", 0: "thing", -1: "-"}


def _row(acc: str, lab: str, p: object) -> str:
    f = dict(p.features, points=p.points, height_m=p.height_m)  # type: ignore[attr-defined]
    vals = " ".join(f"{k}={f.get(k, float('nan')):.2f}" for k in MEASURES)
    return f"    {acc} {lab:6} p={p.confidence:.2f} {vals}"  # type: ignore[attr-defined]


def candidates(folder: Path) -> None:
    """Every frame's candidates with labels and measures."""
    for d in sorted(x for x in folder.iterdir() if x.is_dir()):
        fr = read_sample_folder(d)
        det = PeopleDetector(intrinsics=fr.intrinsics).detect(fr.depth, fr.color)
        cands = det.people + det.rejected
        labs = label_real_candidates(cands, fr.truth, fr.intrinsics) if cands else []
        print(f"## {d.name}: {det.status}, {len(det.people)} accepted, {len(det.rejected)} rejected")
        for i, c in enumerate(cands):
            print(_row("ACC" if i < len(det.people) else "rej", NAMES[int(labs[i])], c))


def floors(folder: Path, iterations: list[int]) -> None:
    """For frames without a floor: the planes found, and the fit with more RANSAC hypotheses."""
    P = S.REPORT_PARAMS
    for d in sorted(x for x in folder.iterdir() if x.is_dir()):
        fr = read_sample_folder(d)
        det = PeopleDetector(intrinsics=fr.intrinsics, debug=True).detect(fr.depth)
        if det.status == "ok":
            continue
        vox = det.stage_data["voxels"]
        print(f"## {d.name}: {det.message}; {len(vox)} voxels")
        for q in S.floor_planes(vox, P.floor_threshold_m, P.floor_max_angle_deg, P.floor_iterations,
                                P.floor_min_support, P.floor_planes, seed=0):
            print(f"    plane: angle {q.angle_deg:5.1f} deg, d {q.d:.2f} m, {q.inliers} inliers, "
                  f"{q.below} points below ({100 * q.below_fraction:.1f} %)")
        for it in iterations:
            try:
                f = S.fit_floor(vox, P.floor_threshold_m, P.floor_max_angle_deg, it, P.floor_min_support,
                                P.floor_planes, seed=0)
                print(f"    {it} hypotheses: floor at {f.angle_deg:.1f} deg, d {f.d:.2f} m, {f.inliers} inliers")
            except DegenerateError:
                print(f"    {it} hypotheses: no floor")


def empty_frames(folder: Path) -> None:
    """The frames with nobody in them: every accepted candidate is a false person."""
    tum = (525.0, 525.0, 319.5, 239.5)
    frames = [read_cloud_frame(folder / "office1.pcd"), read_cloud_frame(folder / "laptop_on_carpet.pcd"),
              read_depth_frame(folder / "TUM_depth.png", tum, 0.0002)]
    for fr in frames:
        det = PeopleDetector(intrinsics=fr.intrinsics)
        r = det.detect(fr.depth, fr.color) if fr.depth is not None else det.detect_points(fr.points, fr.color)
        print(f"## {Path(fr.source).name}: {r.status} {r.message} {len(r.people)} false people, {len(r.rejected)} rejected")
        for c in r.people:
            print(_row("ACC", "thing", c))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--data", default=os.environ.get("POINTLOC_SHARED_DATA")
                    or str(Path(__file__).resolve().parents[1].parent / "shared" / "data"),
                    help="the shared data (default $POINTLOC_SHARED_DATA or ../shared/data)")
    ap.add_argument("--iterations", type=int, nargs="*", default=[256, 1024, 4096])
    a = ap.parse_args(argv)
    root = Path(a.data)
    if not (root / "uc3m-people").is_dir():
        print(f"diagnose_people_real: no {root / 'uc3m-people'}", file=sys.stderr)
        return 2
    candidates(root / "uc3m-people")
    floors(root / "uc3m-people", a.iterations)
    if (root / "depth-no-people").is_dir():
        empty_frames(root / "depth-no-people")
    return 0


if __name__ == "__main__":
    sys.exit(main())
