"""Benchmark of chapter 6 (people from D435 depth frames) for ``pointloc bench``.

:func:`bench_people` times the whole per-frame chain with the floor cached, stage by stage, on
640x480 D435 frames (the bundled ``people-d435`` dataset, or studio frames when it is not
built), beside the report's Appendix 2 times; in the same run it times an Open3D-built
equivalent (``create_from_depth_image``, ``voxel_down_sample``, ``segment_plane`` once,
``cluster_dbscan``) on the same frames, the RealSense SDK's conversion (``rs.pointcloud`` on the
same frames fed through a ``software_device``) beside ours, and the process's memory over
1,000 frames. Times are process CPU time (one core: the caller limits thread pools), so other
processes sharing the machine do not inflate them; wall-clock medians are given too. The numba
kernels (:mod:`pointloc.humans.kernels`) are compiled, or loaded from their on-disk cache, by
:func:`~pointloc.humans.kernels.warm_up` before anything is timed, and the first pass over the
frames (which fits the floors) is not timed either.

Notebook: ``notebooks/06-human-detection.ipynb``.
"""
from __future__ import annotations

import os
import statistics
import time
from collections.abc import Sequence
from typing import Any

import numpy as np

__all__ = ["REPORT_MS", "bench_folders", "bench_people", "bench_section", "default_frames", "folder_inputs",
           "open3d_chain", "sdk_conversion_ms"]

#: The report's Appendix 2 (C++ and PCL on the robot's computer), milliseconds per frame.
REPORT_MS: dict[str, float] = {
    "conversion (custom)": 5.45,
    "conversion (SDK)": 16.66,
    "voxel": 4.77,
    "floor": 39.0,
    "cluster": 17.91,
    "subcluster": 0.54,
    "total": 28.67,
}


def default_frames(n: int = 6) -> list[Any]:
    """D435 frames for the benchmark: ``people-d435`` when built, else studio ``people`` frames."""
    from .datasets import load
    from .errors import DatasetError

    try:
        return list(load("people-d435", check=False, limit=n))
    except DatasetError:
        from .studio.scenes import people

        return [people.generate(9000 + i, sensor="d435") for i in range(n)]


def _rss_mb() -> float:
    try:
        with open("/proc/self/statm") as f:
            pages = int(f.read().split()[1])
        return pages * os.sysconf("SC_PAGE_SIZE") / 2**20
    except (OSError, ValueError):  # pragma: no cover - not Linux
        import resource

        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def open3d_chain(depth: np.ndarray, intrinsics: Any, floor: Any, params: Any = None) -> dict[str, float]:
    """One frame through the Open3D-built equivalent; returns per-stage CPU ms.

    Conversion and cut-off by ``create_from_depth_image`` (``depth_trunc``), a 5 cm
    ``voxel_down_sample``, the floor given (fitted once by ``segment_plane``), height filtering
    with ``select_by_index``, Euclidean clustering as ``cluster_dbscan(eps=5 cm, min_points=1)``
    then the 100-point minimum, and our head sub-clustering on each cluster.
    """
    import open3d as o3d

    from .humans import stages as S

    p = params or S.REPORT_PARAMS
    t = time.process_time
    out: dict[str, float] = {}
    t0 = t()
    d = np.nan_to_num(depth, nan=0.0).astype(np.float32)
    img = o3d.geometry.Image(d)
    h, w = d.shape
    pin = o3d.camera.PinholeCameraIntrinsic(w, h, intrinsics.fx, intrinsics.fy, intrinsics.cx, intrinsics.cy)
    pc = o3d.geometry.PointCloud.create_from_depth_image(img, pin, depth_scale=1.0, depth_trunc=p.cutoff_m)
    t1 = t()
    out["convert"] = (t1 - t0) * 1e3
    v = pc.voxel_down_sample(p.voxel_m)
    t2 = t()
    out["voxel"] = (t2 - t1) * 1e3
    pts = np.asarray(v.points)
    hgt = pts @ floor.normal + floor.d
    keep = np.flatnonzero((hgt >= p.min_height_m) & (hgt <= p.max_height_m))
    v2 = v.select_by_index(keep.tolist())
    t3 = t()
    out["height"] = (t3 - t2) * 1e3
    labels = np.asarray(v2.cluster_dbscan(eps=p.cluster_tolerance_m, min_points=1))
    t4 = t()
    out["cluster"] = (t4 - t3) * 1e3
    q = np.asarray(v2.points)
    if labels.size:
        sizes = np.bincount(labels[labels >= 0]) if (labels >= 0).any() else np.zeros(0, int)
        for c in np.flatnonzero((sizes >= p.min_cluster_points) & (sizes <= p.max_cluster_points)):
            S.head_subclusters(q[labels == c], floor)
    out["subcluster"] = (t() - t4) * 1e3
    out["total"] = (t() - t0) * 1e3
    return out


def open3d_floor_ms(depth: np.ndarray, intrinsics: Any, params: Any = None) -> float:
    """CPU ms of Open3D's ``segment_plane`` (RANSAC) on one frame's voxel cloud."""
    import open3d as o3d

    from .humans import stages as S

    p = params or S.REPORT_PARAMS
    d = np.nan_to_num(depth, nan=0.0).astype(np.float32)
    h, w = d.shape
    pin = o3d.camera.PinholeCameraIntrinsic(w, h, intrinsics.fx, intrinsics.fy, intrinsics.cx, intrinsics.cy)
    pc = o3d.geometry.PointCloud.create_from_depth_image(o3d.geometry.Image(d), pin, depth_scale=1.0,
                                                         depth_trunc=p.cutoff_m)
    v = pc.voxel_down_sample(p.voxel_m)
    t0 = time.process_time()
    v.segment_plane(p.floor_threshold_m, 3, 256)
    return (time.process_time() - t0) * 1e3


def sdk_conversion_ms(frames: Sequence[Any], repeats: int = 10) -> float | None:
    """Median CPU ms of pyrealsense2's ``rs.pointcloud().calculate`` (with the vertices copied
    to numpy) on the frames, fed through a ``software_device``; None without pyrealsense2."""
    try:
        import pyrealsense2 as rs
    except ImportError:  # pragma: no cover
        return None
    intr = frames[0].intrinsics
    w, h = int(intr.width), int(intr.height)
    dev = rs.software_device()
    sensor = dev.add_sensor("Depth")
    ri = rs.intrinsics()
    ri.width, ri.height, ri.fx, ri.fy, ri.ppx, ri.ppy = w, h, intr.fx, intr.fy, intr.cx, intr.cy
    ri.model = rs.distortion.brown_conrady
    ri.coeffs = [0.0] * 5
    vs = rs.video_stream()
    vs.type, vs.width, vs.height, vs.fps, vs.bpp = rs.stream.depth, w, h, 30, 2
    vs.fmt, vs.intrinsics, vs.index, vs.uid = rs.format.z16, ri, 0, 0
    prof = sensor.add_video_stream(vs)
    sensor.add_read_only_option(rs.option.depth_units, float(intr.depth_scale))
    q = rs.frame_queue(len(frames) + 2, keep_frames=True)
    sensor.open(prof)
    sensor.start(q)
    held = []
    raws = []
    try:
        for i, s in enumerate(frames):
            with np.errstate(invalid="ignore"):
                u = np.where(np.isfinite(s.depth), np.round(s.depth / intr.depth_scale), 0)
            raw = np.ascontiguousarray(np.clip(u, 0, 65535).astype(np.uint16))
            raws.append(raw)
            f = rs.software_video_frame()
            f.pixels, f.stride, f.bpp = raw, w * 2, 2
            f.timestamp, f.domain, f.frame_number = i * 33.3, rs.timestamp_domain.hardware_clock, i
            f.profile = prof.as_video_stream_profile()
            sensor.on_video_frame(f)
            held.append(q.wait_for_frame(5000).as_depth_frame())
        pc = rs.pointcloud()
        ts = []
        for _ in range(repeats):
            for fr in held:
                t0 = time.process_time()
                pts = pc.calculate(fr)
                np.asanyarray(pts.get_vertices()).view(np.float32).reshape(-1, 3).copy()
                ts.append((time.process_time() - t0) * 1e3)
        return statistics.median(ts)
    finally:
        del held
        sensor.stop()
        sensor.close()


def folder_inputs(n: int = 40) -> list[tuple[str, list[str]]]:
    """Unrelated frames for the folder row: ``(name, inputs)`` per set that is present.

    The first ``n`` bundled ``people-d435`` sample folders (when built), the first ``n`` shared
    ``uc3m-people`` sample folders and the shared ``depth-no-people`` PCD clouds (each set
    skipped when absent).
    """
    from pathlib import Path

    from .datasets import data_dir

    sets: list[tuple[str, list[str]]] = []
    d435 = data_dir() / "people-d435"
    if d435.is_dir():
        subs = sorted(str(d) for d in d435.iterdir() if (d / "depth.png").exists())[:n]
        if subs:
            sets.append(("people-d435", subs))
    shared = Path(os.environ.get("POINTLOC_SHARED_DATA", Path(__file__).resolve().parent.parent / "../shared/data"))
    uc3m = shared / "uc3m-people"
    if uc3m.is_dir():
        subs = sorted(str(d) for d in uc3m.iterdir() if (d / "depth.png").exists())[:n]
        if subs:
            sets.append(("uc3m-people", subs))
    nop = shared / "depth-no-people"
    if nop.is_dir():
        clouds = sorted(str(f) for f in nop.iterdir() if f.suffix.lower() == ".pcd")
        if clouds:
            sets.append(("depth-no-people (PCD)", clouds))
    return sets


def _open3d_folder_frame(path: str, out: Any, params: Any = None) -> tuple[float, float]:
    """One sample folder through Open3D as ``pointloc people`` runs it: the depth PNG read, the
    floor fitted by ``segment_plane`` (256 iterations), the chain of :func:`open3d_chain`, one
    JSON line written. Returns (CPU ms, wall ms)."""
    import json
    from pathlib import Path

    import open3d as o3d

    from .humans import stages as S
    from .io import load_intrinsics

    p = params or S.REPORT_PARAMS
    o3d.utility.set_verbosity_level(o3d.utility.VerbosityLevel.Error)  # empty-cluster warnings
    t0, w0 = time.process_time(), time.perf_counter()
    intr = load_intrinsics(Path(path) / "intrinsics.json")
    raw = np.asarray(o3d.io.read_image(str(Path(path) / "depth.png")))
    depth = raw.astype(np.float32) * float(intr.depth_scale)
    depth[raw == 0] = np.nan
    d = np.nan_to_num(depth, nan=0.0)
    h, w = d.shape
    pin = o3d.camera.PinholeCameraIntrinsic(w, h, intr.fx, intr.fy, intr.cx, intr.cy)
    pc = o3d.geometry.PointCloud.create_from_depth_image(o3d.geometry.Image(d), pin, depth_scale=1.0,
                                                         depth_trunc=p.cutoff_m)
    v = pc.voxel_down_sample(p.voxel_m)
    plane, _ = v.segment_plane(p.floor_threshold_m, 3, 256)
    n = np.asarray(plane[:3], float)
    s = 1.0 / np.linalg.norm(n)
    if n[1] > 0:  # floor normal up (camera y down)
        s = -s
    floor = S.Plane.from_coefficients(np.asarray(plane, float) * s)
    open3d_chain(depth, intr, floor, p)
    out.write(json.dumps({"source": path, "floor": [float(c) for c in floor.coefficients]}) + "\n")
    return (time.process_time() - t0) * 1e3, (time.perf_counter() - w0) * 1e3


def bench_folders(sets: Sequence[tuple[str, list[str]]] | None = None) -> list[dict[str, Any]]:
    """Rows: unrelated frames through ``pointloc people INPUT... --json --out DIR`` in-process.

    Each frame is read from its files, its floor fitted (nothing cached: every input is its
    own task with a new detector, as in the CLI), its JSON object serialised to stdout's place
    and, at the end, ``detections.jsonl`` and ``summary.json`` written, exactly by
    :func:`pointloc.cli.people.run` (one task at a time: no Dask, one core). Per-frame CPU and
    wall times are the intervals between consecutive frames' JSON lines; Open3D's peer reads
    the same sample folders and fits its floor per frame too.
    """
    import argparse
    import contextlib
    import io
    import tempfile

    from .cli import people as cli_people
    from .humans.kernels import warm_up

    warm_up()
    sets = list(sets) if sets is not None else folder_inputs()
    rows: list[dict[str, Any]] = []
    for name, inputs in sets:
        stamps: list[tuple[float, float]] = []

        class _Stamp(io.StringIO):
            def write(self, s: str) -> int:  # one JSON line per frame (print writes it, then "\n")
                if s.endswith("\n") or s == "\n":
                    stamps.append((time.process_time(), time.perf_counter()))
                return len(s)

        with tempfile.TemporaryDirectory() as tmp:
            args = argparse.Namespace(inputs=inputs, intrinsics=None, depth_scale=None, floor=None, repeat=1,
                                      json=True, out=tmp, scheduler=None, workers=None, track=False,
                                      config="", classifier=None, method=None, hog=False, backend="auto", truth=False,
                                      no_progress=True)
            t0, w0 = time.process_time(), time.perf_counter()
            stamps.append((t0, w0))
            with contextlib.redirect_stdout(_Stamp()), _no_dask():
                cli_people.run(args)
            t1, w1 = time.process_time(), time.perf_counter()
        cpu = [1e3 * (b[0] - a[0]) for a, b in zip(stamps, stamps[1:])]
        wall = [1e3 * (b[1] - a[1]) for a, b in zip(stamps, stamps[1:])]
        k = len(cpu)
        o3: list[float] = []
        if name != "depth-no-people (PCD)":
            with tempfile.TemporaryDirectory() as tmp, open(os.path.join(tmp, "o3d.jsonl"), "w") as f:
                o3 = [_open3d_folder_frame(p, f)[0] for p in inputs]
        o3m = statistics.median(o3) if o3 else None
        med = statistics.median(cpu) if cpu else float("nan")
        rows.append(_row(f"folder of unrelated frames: {name}", med, o3m, None,
                         f"pointloc people DIR... --json --out (floor fitted per frame, files read, JSON written), "
                         f"{k} frames, whole run {1e3 * (t1 - t0) / max(k, 1):.1f} CPU ms / "
                         f"{1e3 * (w1 - w0) / max(k, 1):.1f} wall ms a frame; bar <= 20 ms",
                         statistics.median(wall) if wall else None))
    return rows


@__import__("contextlib").contextmanager
def _no_dask() -> Any:
    """Run :func:`pointloc.humans.batch.run_inputs` in this process (one task at a time)."""
    from .humans import batch

    orig = batch.run_inputs

    def serial(*a: Any, **kw: Any) -> Any:
        kw["parallel"] = False
        return orig(*a, **kw)

    batch.run_inputs = serial
    try:
        yield
    finally:
        batch.run_inputs = orig



def _row(stage: str, ours: float | None, o3d: float | None, report: float | None, note: str = "",
         ours_wall: float | None = None) -> dict[str, Any]:
    """One table row; ``open3d_x`` is Open3D's time over ours (same run, same frames)."""
    return {"stage": stage, "ours_ms": ours, "ours_wall_ms": ours_wall, "open3d_ms": o3d,
            "open3d_x": (o3d / ours) if (o3d is not None and ours) else None, "report_ms": report,
            "note": note}


def _cached_chain(frames: Sequence[Any], repeats: int) -> tuple[dict[str, list[float]], list[float], list[float]]:
    """Per-stage CPU ms of the whole chain with each frame's floor cached (the first pass, which
    fits the floors, untimed), wall ms per frame, and the first-frame floor stage of fresh
    detectors (three per frame)."""
    from .humans import STAGES, PeopleDetector

    dets = [PeopleDetector(s.intrinsics, timer="cpu") for s in frames]
    for d, s in zip(dets, frames):
        d.detect(s.depth)
    floor_ms = [PeopleDetector(s.intrinsics, timer="cpu").detect(s.depth).timing_ms["floor"]
                for s in frames for _ in range(3)]
    cpu: dict[str, list[float]] = {k: [] for k in (*STAGES, "total")}
    wall: list[float] = []
    for _ in range(repeats):
        for d, s in zip(dets, frames):
            t0 = time.perf_counter()
            r = d.detect(s.depth)
            wall.append((time.perf_counter() - t0) * 1e3)
            for k in cpu:
                cpu[k].append(r.timing_ms.get(k, 0.0))
    return cpu, wall, floor_ms


def _open3d_rows(frames: Sequence[Any], floors: Sequence[Any], reps: int) -> dict[str, list[float]]:
    out: dict[str, list[float]] = {}
    for _ in range(reps):
        for fl, s in zip(floors, frames):
            if fl is None:
                continue
            for k, v in open3d_chain(s.depth, s.intrinsics, fl).items():
                out.setdefault(k, []).append(v)
    return out


def kinect_frames(n: int = 8) -> list[tuple[str, list[Any]]]:
    """Real 640x480 Kinect v1 frames for the bench, when ``../shared/data`` is there:
    ``uc3m-people`` depth frames with people, and ``office1.pcd`` (an organised Kinect cloud,
    PCL's test frame, no people) as its depth image.

    Parameters
    ----------
    n : int
        Most ``uc3m-people`` frames taken.

    Returns
    -------
    list of (name, frames)
        Each set's row label and its :class:`pointloc.recordings.Frame` list (depth (480, 640)
        metres, intrinsics); empty without the shared data.
    """
    from pathlib import Path

    from .recordings import iter_frames

    shared = Path(os.environ.get("POINTLOC_SHARED_DATA", Path(__file__).resolve().parent.parent / "../shared/data"))
    sets: list[tuple[str, list[Any]]] = []
    uc3m = shared / "uc3m-people"
    if uc3m.is_dir():
        fr = [f for f in iter_frames([str(uc3m)]) if f.depth is not None][:n]
        if fr:
            sets.append(("Kinect v1, uc3m-people", fr))
    office = shared / "depth-no-people" / "office1.pcd"
    if office.exists():
        from .humans.stages import intrinsics_from_organized
        from .io import DepthIntrinsics
        from .recordings import read_cloud_frame

        f = read_cloud_frame(office)
        intr = intrinsics_from_organized(f.points) if f.points.ndim == 3 else None
        if intr is not None:
            z = np.ascontiguousarray(f.points[..., 2], np.float32)
            f.depth = np.where(np.isfinite(z) & (z > 0), z, np.nan).astype(np.float32)
            f.intrinsics = DepthIntrinsics(*intr, width=z.shape[1], height=z.shape[0], depth_scale=0.001)
            sets.append(("Kinect cloud, office1.pcd (organised 640x480)", [f]))
    return sets


def bench_kinect(repeats: int = 10, sets: Sequence[tuple[str, list[Any]]] | None = None) -> list[dict[str, Any]]:
    """Rows: the whole chain with a cached floor on real 640x480 Kinect frames
    (:func:`kinect_frames`), beside Open3D's chain on the same frames in the same run.

    Parameters
    ----------
    repeats : int
        Timed passes over each set's frames (Open3D's: a quarter of them, at least one).
    sets : sequence of (name, frames), optional
        The frame sets (default :func:`kinect_frames`).

    Returns
    -------
    list of dict
        Two bench rows a set: the total per frame and the first frame's floor RANSAC (CPU ms,
        ours and Open3D's).
    """
    rows = []
    for name, frames in (sets if sets is not None else kinect_frames()):
        cpu, wall, floor_ms = _cached_chain(frames, repeats)
        from .humans import PeopleDetector

        dets = [PeopleDetector(s.intrinsics) for s in frames]
        floors = [d.detect(s.depth).floor for d, s in zip(dets, frames)]
        o3 = _open3d_rows(frames, floors, max(1, repeats // 4))
        o3t = statistics.median(o3["total"]) if o3 else None
        med = statistics.median(cpu["total"])
        cls = statistics.median(cpu["classify"])
        rows.append(_row(f"total per frame, {name}", med, o3t, None,
                         f"{len(frames)} frames x {repeats}, floor cached (classification {cls:.2f} ms); "
                         "bar <= 3.5 ms", statistics.median(wall)))
        rows.append(_row(f"floor RANSAC (first frame), {name}", statistics.median(floor_ms),
                         statistics.median(open3d_floor_ms(s.depth, s.intrinsics) for s in frames), None,
                         "bar <= 10 ms"))
    return rows


def bench_people(frames: Sequence[Any] | None = None, repeats: int = 20, memory_frames: int = 1000) -> list[dict[str, Any]]:
    """Rows for ``pointloc bench``: per-stage times of ours, Open3D's and the report's.

    Parameters
    ----------
    frames : sequence of DepthSample, optional
        640x480 D435 frames (default :func:`default_frames`).
    repeats : int
        Timed passes over the frames (the first, which fits the floor, is not timed).
    memory_frames : int
        Frames run for the memory check (0 to skip).

    Returns
    -------
    list of dict
        Rows with ``stage``, ``ours_ms`` (median CPU ms), ``ours_wall_ms``, ``open3d_ms``,
        ``report_ms`` and ``note``.
    """
    from .humans import PeopleConfig, PeopleDetector
    from .humans.kernels import warm_up

    frames = list(frames) if frames is not None else default_frames()
    warm_up()  # numba kernels compiled (or loaded from their on-disk cache) before any timing
    cpu, wall, floor_ms = _cached_chain(frames, repeats)
    dets = [PeopleDetector(s.intrinsics, timer="cpu") for s in frames]
    for d, s in zip(dets, frames):
        d.detect(s.depth)
    o3d_rows = _open3d_rows(frames, [d.floor for d in dets], max(1, repeats // 4))
    o3d_floor = statistics.median(open3d_floor_ms(s.depth, s.intrinsics) for s in frames)
    # our conversion of the whole frame (the report's custom conversion) and the SDK's
    from .humans.stages import depth_to_points

    conv: list[float] = []
    conv_org: list[float] = []
    for _ in range(max(1, repeats // 2)):
        for s in frames:
            t0 = time.process_time()
            depth_to_points(s.depth, s.intrinsics, organized=True)
            t1 = time.process_time()
            depth_to_points(s.depth, s.intrinsics)
            conv_org.append((t1 - t0) * 1e3)
            conv.append((time.process_time() - t1) * 1e3)
    sdk = sdk_conversion_ms(frames, max(1, repeats // 2))
    med = {k: statistics.median(v) for k, v in cpu.items()}
    o3 = {k: statistics.median(v) for k, v in o3d_rows.items()}
    rows: list[dict[str, Any]] = []

    def row(stage: str, ours: float | None, o3d: float | None, report: float | None, note: str = "",
            ours_wall: float | None = None) -> None:
        rows.append(_row(stage, ours, o3d, report, note, ours_wall))

    org_ms = statistics.median(conv_org)
    row("conversion, whole frame", org_ms, None, REPORT_MS["conversion (custom)"],
        "depth_to_points(organized=True): 640x480x3, as rs.pointcloud; one numba pass"
        + (f"; SDK / ours = {sdk / org_ms:.1f}x" if sdk else ""))
    row("conversion, RealSense SDK", sdk, None, REPORT_MS["conversion (SDK)"], "rs.pointcloud().calculate + vertices")
    row("conversion, valid points", statistics.median(conv), None, None, "depth_to_points: (N, 3) of the known pixels")
    row("depth-step mask", med["edges"], None, None,
        f"not in the report; pixels whose 3x3 neighbourhood spans > {100 * PeopleConfig().cutoff.edge_ratio:g} % of their depth made unknown (numba)")
    row("cut-off + height band", med["cutoff"], None, None, "per-pixel height z G + d (floor cached) and the kept pixels' floor-frame points; one numba pass")
    row("conversion + voxel grid", med["convert"] + med["voxel"], o3.get("convert", 0) + o3.get("voxel", 0),
        REPORT_MS["voxel"], "floor points in the pass above; int32 keys, numba table sums, one sort of the voxel keys")
    row("floor check", med["floor"], None, None, "cached floor verified on a sparse grid")
    row("floor RANSAC (first frame)", statistics.median(floor_ms), o3d_floor, REPORT_MS["floor"],
        "once, then cached")
    row("wall cells / height filter", med["height"], o3.get("height"), None,
        "floor cells with a point above 2.4 m dropped (numba)")
    row("Euclidean clustering", med["cluster"], o3.get("cluster"), REPORT_MS["cluster"],
        "26-connected 5 cm voxels: vertical segments + union-find, fragment join (numba) / cluster_dbscan")
    row("head sub-clustering", med["subcluster"], o3.get("subcluster"), REPORT_MS["subcluster"],
        "per cluster: floor-plane peaks, greedy 30 cm heads, nearest head (numba)")
    row("shape classification", med["classify"], None, None,
        "not in the report; measures, profiles, context, support, checks and trees per frame (numba / arrays)")
    row("total per frame", med["total"], o3.get("total"), REPORT_MS["total"],
        f"people-d435, {len(frames)} frames x {repeats}, floor cached; bar <= 3 ms", statistics.median(wall))
    front = statistics.median(t - c for t, c in zip(cpu["total"], cpu["classify"]))
    row("  of which the front (to candidates)", front, o3.get("total"), None,
        "depth-step mask, cut-off, voxels, walls, clusters, heads, bookkeeping: total minus classification")
    row("  of which classification", med["classify"], None, None, "the candidates' measures and the trees")
    nocls = statistics.median(t - c - e for t, c, e in zip(cpu["total"], cpu["classify"], cpu["edges"]))
    row("total, report's stages only", nocls, o3.get("total"), REPORT_MS["total"],
        "total without the depth-step mask and shape classification")
    rows.extend(bench_kinect(max(2, repeats // 2)))
    rdets = [PeopleDetector(s.intrinsics, PeopleConfig(method="report"), timer="cpu") for s in frames]
    for d, s in zip(rdets, frames):
        d.detect(s.depth)
    rep = [d.detect(s.depth).timing_ms["total"] for _ in range(max(1, repeats // 2)) for d, s in zip(rdets, frames)]
    row("total, report's 3D chain", statistics.median(rep), None, REPORT_MS["total"], "method='report' (baseline)")
    if memory_frames:
        d = PeopleDetector(frames[0].intrinsics)
        for i in range(50):
            d.detect(frames[i % len(frames)].depth)
        before = _rss_mb()
        for i in range(memory_frames):
            d.detect(frames[i % len(frames)].depth)
        after = _rss_mb()
        rows.append({"stage": f"memory over {memory_frames} frames", "ours_ms": None, "ours_wall_ms": None,
                     "open3d_ms": None, "report_ms": None,
                     "note": f"RSS {before:.0f} -> {after:.0f} MB ({after - before:+.1f} MB)"})
    return rows


def bench_section(quick: bool = False) -> list[dict[str, Any]]:
    """The ``people`` section of ``pointloc bench`` (``quick``: fewer frames and passes)."""
    frames = default_frames(2 if quick else 6)
    rows = bench_people(frames, repeats=3 if quick else 20, memory_frames=100 if quick else 1000)
    return rows + bench_folders(folder_inputs(6 if quick else 40))
