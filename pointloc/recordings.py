"""Depth inputs for people detection: PNG frames, point clouds, RealSense recordings, live camera.

Chapter 6 (``notebooks/06-human-detection.ipynb``). Every reader yields :class:`Frame` objects
(depth in float32 metres with NaN where unknown, or a point cloud, with intrinsics and an
optional colour image), so :class:`pointloc.humans.PeopleDetector` sees one kind of input:

- 16-bit depth PNG or PGM (binary P5, big-endian, as NYU and Kinect tools write) plus intrinsics and depth scale (``intrinsics.json`` next to the file, or
  given), and studio sample folders (``depth.png``, ``intrinsics.json``, ``color.png``,
  ``truth.json``);
- PCD/PLY clouds, organised or not (:func:`pointloc.io.read_point_cloud`);
- RealSense recordings: ``.bag`` (ROS 1) and ``.db3`` (ROS 2, what librealsense 2.59's
  recorder writes) played back by pyrealsense2, or ``.db3`` read by the pure-Python rosbags
  library (``backend="rosbags"``, the fallback when pyrealsense2 is missing or fails);
- a live RealSense camera (:func:`live_frames`), when one is connected.

:func:`write_realsense_recording` writes a ``.db3`` recording from depth frames through
pyrealsense2's ``software_device`` and ``recorder`` (the tests use it; so can a user turning
studio frames into a recording).
"""
from __future__ import annotations

import os
import sqlite3
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .errors import DataFileError, DeviceError, InputError
from .io import DepthIntrinsics, depth_from_units, load_intrinsics, read_depth_units, read_image, read_point_cloud

__all__ = [
    "Frame",
    "open_source",
    "iter_frames",
    "count_frames",
    "read_depth_frame",
    "read_cloud_frame",
    "read_sample_folder",
    "read_realsense",
    "read_db3_rosbags",
    "write_realsense_recording",
    "live_frames",
    "RECORDING_SUFFIXES",
    "CLOUD_SUFFIXES",
]

RECORDING_SUFFIXES = (".bag", ".db3")
CLOUD_SUFFIXES = (".pcd", ".ply")
DEPTH_SUFFIXES = (".png", ".pgm")


@dataclass
class Frame:
    """One input frame.

    Attributes
    ----------
    source : str
        File (or device) it came from.
    index : int
        Frame number within the source (0-based).
    depth : (H, W) float32 or None
        Metres, NaN where unknown.
    points : (H, W, 3) or (N, 3) float32 or None
        A point cloud (camera frame, metres) when the source is a cloud.
    intrinsics : DepthIntrinsics or None
    color : (H, W, 3) uint8 or None
        RGB registered to the depth frame, when the source has one.
    timestamp_s : float or None
    truth : dict
        Ground truth of a studio sample (empty otherwise).
    """

    source: str
    index: int
    depth: NDArray[np.float32] | None = None
    points: NDArray[np.float32] | None = None
    intrinsics: DepthIntrinsics | None = None
    color: NDArray[np.uint8] | None = None
    timestamp_s: float | None = None
    truth: dict[str, Any] = field(default_factory=dict)


# --------------------------------------------------------------------------------------------
# files
# --------------------------------------------------------------------------------------------
def _intrinsics_for(
    path: Path, intrinsics: Any, depth_scale: float | None, shape: tuple[int, int] | None
) -> DepthIntrinsics:
    """Intrinsics from the argument, or ``intrinsics.json`` beside ``path``."""
    if intrinsics is None:
        side = path.parent / "intrinsics.json"
        if not side.exists():
            raise InputError(
                f"{path}: depth frames need intrinsics (--intrinsics fx,fy,cx,cy or an "
                f"intrinsics.json beside the file)"
            )
        intr = load_intrinsics(side)
    elif isinstance(intrinsics, DepthIntrinsics):
        intr = intrinsics
    else:
        vals = [float(v) for v in intrinsics]
        if len(vals) != 4:
            raise InputError(f"intrinsics must be fx, fy, cx, cy, got {intrinsics!r}")
        h, w = shape if shape is not None else (480, 640)
        intr = DepthIntrinsics(*vals, width=w, height=h, depth_scale=depth_scale or 0.001)
    if depth_scale is not None:
        intr = DepthIntrinsics(intr.fx, intr.fy, intr.cx, intr.cy, intr.width, intr.height, float(depth_scale))
    if shape is not None and (intr.height, intr.width) != tuple(shape):
        if intrinsics is not None and not isinstance(intrinsics, DepthIntrinsics):
            intr = DepthIntrinsics(intr.fx, intr.fy, intr.cx, intr.cy, shape[1], shape[0], intr.depth_scale)
        else:
            raise InputError(
                f"{path}: intrinsics are for {intr.width}x{intr.height} but the frame is {shape[1]}x{shape[0]}"
            )
    return intr


def read_depth_frame(
    path: str | os.PathLike[str], intrinsics: Any = None, depth_scale: float | None = None, index: int = 0,
    color: bool = True,
) -> Frame:
    """A 16-bit depth PNG or PGM as a :class:`Frame`.

    Parameters
    ----------
    path : path-like
        The PNG or binary PGM (uint16, 0 = unknown; PGM 16-bit big-endian, maxval up to 65535).
    intrinsics : DepthIntrinsics or (fx, fy, cx, cy), optional
        Default: ``intrinsics.json`` in the same folder.
    depth_scale : float, optional
        Metres per unit (default: the intrinsics' scale, else 0.001).
    color : bool
        Also read the colour image beside a ``depth.png`` (False: ``Frame.color`` is None).
    """
    p = Path(path)
    if not p.is_file():
        raise DataFileError(p, "no such depth image")
    raw = read_depth_units(p)
    intr = _intrinsics_for(p, intrinsics, depth_scale, raw.shape)
    depth = depth_from_units(raw, intr.depth_scale)
    rgb = None
    for name in ("color.png", "color.jpg") if color else ():
        c = p.parent / name
        if p.name == "depth.png" and c.exists():
            rgb = read_image(c)
            if rgb.shape[:2] != depth.shape:
                rgb = None
            break
    return Frame(str(p), index, depth=depth, intrinsics=intr, color=rgb)


def read_cloud_frame(path: str | os.PathLike[str], index: int = 0) -> Frame:
    """A PCD/PLY point cloud as a :class:`Frame` (organised clouds keep their (H, W, 3) shape)."""
    pc = read_point_cloud(path)
    color = None
    if pc.colors is not None and pc.organized:
        color = np.clip(np.nan_to_num(pc.colors) * 255.0 + 0.5, 0, 255).astype(np.uint8)
    return Frame(str(path), index, points=np.asarray(pc.points, np.float32), color=color)


def read_sample_folder(path: str | os.PathLike[str], index: int = 0, color: bool = True) -> Frame:
    """A studio depth sample folder (``depth.png``, ``intrinsics.json``, colour unless
    ``color=False``, truth)."""
    from .datasets import read_depth_sample

    s = read_depth_sample(path, color=color)
    return Frame(str(path), index, depth=s.depth, intrinsics=s.intrinsics, color=s.color, truth=dict(s.truth))


# --------------------------------------------------------------------------------------------
# RealSense recordings
# --------------------------------------------------------------------------------------------
def _check_recording(path: Path) -> None:
    if not path.is_file():
        raise DataFileError(path, "no such recording")
    size = path.stat().st_size
    if size == 0:
        raise DataFileError(path, "empty recording")
    with open(path, "rb") as f:
        head = f.read(16)
    if path.suffix == ".db3":
        if not head.startswith(b"SQLite format 3"):
            raise DataFileError(path, "not a ROS 2 (.db3 SQLite) recording")
        try:
            con = sqlite3.connect(f"file:{path}?mode=ro", uri=True)
            try:
                con.execute("PRAGMA quick_check").fetchall()
                names = [r[0] for r in con.execute("SELECT name FROM topics")]
            finally:
                con.close()
        except sqlite3.DatabaseError as e:
            raise DataFileError(path, f"corrupt or truncated recording ({e})") from None
        if not any("Depth" in n and "/image/data" in n for n in names):
            raise DataFileError(path, "recording holds no depth stream")
    elif path.suffix == ".bag":
        if not head.startswith(b"#ROSBAG V2.0"):
            raise DataFileError(path, "not a ROS 1 (.bag) recording")
    else:
        raise DataFileError(path, f"unknown recording type {path.suffix!r} (want .bag or .db3)")


def _rs_intrinsics(profile: Any, depth_scale: float) -> DepthIntrinsics:
    i = profile.as_video_stream_profile().get_intrinsics()
    r = lambda v: float(f"{float(v):.7g}")  # the SDK stores float32: 0.001 -> 0.0010000000475
    return DepthIntrinsics(r(i.fx), r(i.fy), r(i.ppx), r(i.ppy), int(i.width), int(i.height), r(depth_scale))


def read_realsense(
    path: str | os.PathLike[str], backend: str = "auto", max_frames: int | None = None
) -> Iterator[Frame]:
    """Frames of a RealSense recording (``.bag`` or ``.db3``).

    Parameters
    ----------
    path : path-like
        The recording.
    backend : {"auto", "pyrealsense2", "rosbags"}
        ``"pyrealsense2"`` plays it back with the SDK (non-real-time, every frame);
        ``"rosbags"`` reads a ``.db3`` with the pure-Python rosbags library; ``"auto"`` tries
        pyrealsense2 and falls back to rosbags for ``.db3``.
    max_frames : int, optional
        Stop after this many frames.

    Yields
    ------
    Frame
        Depth in metres (the recording's depth units), intrinsics from the stream profile,
        colour when the recording has a colour stream of the same size.

    Raises
    ------
    DataFileError
        Missing, empty, truncated or foreign file, or no depth stream.
    """
    p = Path(path)
    _check_recording(p)
    if backend not in ("auto", "pyrealsense2", "rosbags"):
        raise InputError(f"backend must be 'auto', 'pyrealsense2' or 'rosbags', got {backend!r}")
    if backend == "rosbags":
        yield from read_db3_rosbags(p, max_frames)
        return
    try:
        frames = list(_read_rs(p, max_frames))
    except (ImportError, RuntimeError) as e:
        if backend == "auto" and p.suffix == ".db3":
            yield from read_db3_rosbags(p, max_frames)
            return
        raise DataFileError(p, f"pyrealsense2 cannot play this recording ({e})") from None
    if not frames:
        raise DataFileError(p, "recording holds no depth frames")
    yield from frames


def _read_rs(p: Path, max_frames: int | None) -> Iterator[Frame]:
    import pyrealsense2 as rs

    ctx = rs.context()
    dev = ctx.load_device(str(p))
    pb = dev.as_playback()
    pb.set_real_time(False)
    sensors = dev.query_sensors()
    depth_sensor = None
    depth_profile = None
    for s in sensors:
        for prof in s.get_stream_profiles():
            if prof.stream_type() == rs.stream.depth and prof.format() == rs.format.z16:
                depth_sensor, depth_profile = s, prof
                break
        if depth_sensor is not None:
            break
    if depth_sensor is None:
        raise RuntimeError("no z16 depth stream")
    scale = 0.001
    try:
        scale = float(depth_sensor.as_depth_sensor().get_depth_scale())
    except Exception:
        pass
    intr = _rs_intrinsics(depth_profile, scale)
    q = rs.frame_queue(1000, keep_frames=True)
    depth_sensor.open(depth_profile)
    depth_sensor.start(q)
    n = 0
    try:
        while max_frames is None or n < max_frames:
            ok, fr = q.try_wait_for_frame(2000)
            if not ok:
                break
            raw = np.asanyarray(fr.get_data()).copy()
            units = intr.depth_scale
            depth = raw.astype(np.float32) * np.float32(units)
            depth[raw == 0] = np.nan
            yield Frame(str(p), n, depth=depth, intrinsics=intr, timestamp_s=fr.get_timestamp() / 1e3)
            n += 1
    finally:
        try:
            depth_sensor.stop()
            depth_sensor.close()
        except Exception:
            pass


def _decode_compressed_depth(data: bytes, path: Path) -> NDArray[np.uint16]:
    """The ROS ``compressedDepth`` payload: a 12-byte header then a 16-bit PNG."""
    import cv2

    buf = np.frombuffer(data, np.uint8)
    start = data.find(b"\x89PNG")
    if start < 0:
        raise DataFileError(path, "compressed depth message holds no PNG")
    img = cv2.imdecode(buf[start:], cv2.IMREAD_UNCHANGED)
    if img is None or img.dtype != np.uint16:
        raise DataFileError(path, "cannot decode a compressed depth image (truncated?)")
    return img


def read_db3_rosbags(path: str | os.PathLike[str], max_frames: int | None = None) -> Iterator[Frame]:
    """Frames of a librealsense ``.db3`` recording read with rosbags (no pyrealsense2 needed).

    The depth topic ``/device_*/sensor_*/Depth_*/image/data[/compressedDepth]`` holds
    ``sensor_msgs/Image`` (16UC1) or ``sensor_msgs/CompressedImage`` (compressedDepth PNG)
    messages; intrinsics come from the ``.../camera_info`` topic and depth units from the
    ``Depth_Units`` option (default 0.001).
    """
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore

    p = Path(path)
    _check_recording(p)
    ts = get_typestore(Stores.ROS2_HUMBLE)
    units = 0.001
    intr: DepthIntrinsics | None = None
    n = 0
    try:
        reader = Reader(p)
        reader.open()
    except Exception as e:  # rosbags raises its own ReaderError on bad files
        raise DataFileError(p, f"cannot open recording ({e})") from None
    try:
        conns = list(reader.connections)
        for c in conns:
            if c.topic.endswith("option/Depth_Units/value"):
                for _, _, raw in reader.messages(connections=[c]):
                    try:
                        units = float(ts.deserialize_cdr(raw, c.msgtype).data)
                    except (ValueError, AttributeError):
                        pass
                    break
        info = [c for c in conns if "Depth" in c.topic and c.topic.endswith("/image/camera_info")]
        data = [c for c in conns if "Depth" in c.topic and "/image/data" in c.topic]
        if not data:
            raise DataFileError(p, "recording holds no depth stream")
        for c in info:
            for _, _, raw in reader.messages(connections=[c]):
                m = ts.deserialize_cdr(raw, c.msgtype)
                k = np.asarray(m.k, float)
                intr = DepthIntrinsics(float(k[0]), float(k[4]), float(k[2]), float(k[5]), int(m.width),
                                       int(m.height), float(units))
                break
        for c, stamp, raw in reader.messages(connections=data):
            if max_frames is not None and n >= max_frames:
                break
            m = ts.deserialize_cdr(raw, c.msgtype)
            if c.msgtype.endswith("CompressedImage"):
                img = _decode_compressed_depth(bytes(m.data), p)
            else:
                if m.encoding not in ("16UC1", "mono16"):
                    raise DataFileError(p, f"depth encoding {m.encoding!r} is not 16-bit")
                img = np.frombuffer(bytes(m.data), np.uint16).reshape(m.height, m.step // 2)[:, : m.width]
            if intr is None:
                raise DataFileError(p, "recording holds no depth camera_info (intrinsics)")
            depth = img.astype(np.float32) * np.float32(units)
            depth[img == 0] = np.nan
            yield Frame(str(p), n, depth=depth, intrinsics=intr, timestamp_s=stamp / 1e9)
            n += 1
    except (sqlite3.DatabaseError, KeyError, ValueError) as e:
        raise DataFileError(p, f"corrupt or truncated recording ({e})") from None
    finally:
        reader.close()
    if n == 0:
        raise DataFileError(p, "recording holds no depth frames")


def write_realsense_recording(
    path: str | os.PathLike[str],
    depth_frames: Sequence[NDArray[Any]],
    intrinsics: DepthIntrinsics,
    fps: int = 30,
    device_name: str = "pointloc software D435",
) -> Path:
    """Write depth frames as a RealSense recording through ``software_device`` + ``recorder``.

    Parameters
    ----------
    path : path-like
        Output ``.db3`` (librealsense 2.59 records ROS 2 bags only).
    depth_frames : sequence of (H, W) arrays
        uint16 depth units, or float metres (converted with ``intrinsics.depth_scale``).
    intrinsics : DepthIntrinsics
        Written to the stream profile and the ``Depth_Units`` option.
    fps : int
        Stream rate; timestamps are ``i / fps``.

    Returns
    -------
    Path
    """
    import pyrealsense2 as rs

    p = Path(path)
    if p.suffix != ".db3":
        raise InputError(f"{p}: librealsense records .db3 (ROS 2) files only")
    if not depth_frames:
        raise InputError("no depth frames to record")
    w, h = int(intrinsics.width), int(intrinsics.height)
    frames16 = []
    for d in depth_frames:
        d = np.asarray(d)
        if d.shape != (h, w):
            raise InputError(f"depth frame is {d.shape[::-1]} but intrinsics are {w}x{h}")
        if d.dtype != np.uint16:
            with np.errstate(invalid="ignore"):
                u = np.where(np.isfinite(d) & (d > 0), np.round(d / intrinsics.depth_scale), 0)
            d = np.clip(u, 0, 65535).astype(np.uint16)
        frames16.append(np.ascontiguousarray(d))
    if p.exists():
        p.unlink()
    p.parent.mkdir(parents=True, exist_ok=True)
    sdev = rs.software_device()
    sensor = sdev.add_sensor("Depth")
    ri = rs.intrinsics()
    ri.width, ri.height = w, h
    ri.fx, ri.fy, ri.ppx, ri.ppy = intrinsics.fx, intrinsics.fy, intrinsics.cx, intrinsics.cy
    ri.model = rs.distortion.brown_conrady
    ri.coeffs = [0.0] * 5
    vs = rs.video_stream()
    vs.type = rs.stream.depth
    vs.width, vs.height, vs.fps, vs.bpp = w, h, int(fps), 2
    vs.fmt = rs.format.z16
    vs.intrinsics = ri
    vs.index = 0
    vs.uid = 0
    profile = sensor.add_video_stream(vs)
    sensor.add_read_only_option(rs.option.depth_units, float(intrinsics.depth_scale))
    sdev.register_info(rs.camera_info.name, device_name)
    rec = rs.recorder(str(p), sdev)
    rsens = rec.query_sensors()[0]
    q = rs.frame_queue(len(frames16) + 1)
    rsens.open(profile)
    rsens.start(q)
    vprof = profile.as_video_stream_profile()
    for i, d in enumerate(frames16):
        f = rs.software_video_frame()
        f.pixels = d
        f.stride = w * 2
        f.bpp = 2
        f.timestamp = i * 1000.0 / fps
        f.domain = rs.timestamp_domain.hardware_clock
        f.frame_number = i
        f.profile = vprof
        sensor.on_video_frame(f)
        q.wait_for_frame(5000)
    rsens.stop()
    rsens.close()
    del rsens, rec, sensor, sdev
    import gc

    gc.collect()
    if not p.exists() or p.stat().st_size == 0:
        raise DataFileError(p, "the recorder wrote nothing")
    return p


# --------------------------------------------------------------------------------------------
# live camera
# --------------------------------------------------------------------------------------------
def live_frames(
    width: int = 640, height: int = 480, fps: int = 30, max_frames: int | None = None, with_color: bool = True
) -> Iterator[Frame]:
    """Frames from a connected RealSense camera (depth aligned colour when ``with_color``).

    Raises
    ------
    DeviceError
        No RealSense device is connected (or pyrealsense2 is missing).
    """
    try:
        import pyrealsense2 as rs
    except ImportError:
        raise DeviceError("pyrealsense2 is not installed; no live RealSense camera") from None
    ctx = rs.context()
    if len(ctx.query_devices()) == 0:
        raise DeviceError("no RealSense camera is connected")
    pipe = rs.pipeline(ctx)
    cfg = rs.config()
    cfg.enable_stream(rs.stream.depth, width, height, rs.format.z16, fps)
    if with_color:
        cfg.enable_stream(rs.stream.color, width, height, rs.format.rgb8, fps)
    try:
        prof = pipe.start(cfg)
    except RuntimeError as e:
        raise DeviceError(f"cannot start the RealSense camera ({e})") from None
    scale = float(prof.get_device().first_depth_sensor().get_depth_scale())
    intr = _rs_intrinsics(prof.get_stream(rs.stream.depth), scale)
    align = rs.align(rs.stream.depth) if with_color else None
    n = 0
    try:
        while max_frames is None or n < max_frames:
            fs = pipe.wait_for_frames()
            if align is not None:
                fs = align.process(fs)
            d = fs.get_depth_frame()
            raw = np.asanyarray(d.get_data()).copy()
            depth = raw.astype(np.float32) * np.float32(scale)
            depth[raw == 0] = np.nan
            color = None
            if with_color:
                c = fs.get_color_frame()
                if c:
                    color = np.asanyarray(c.get_data()).copy()
            yield Frame("realsense", n, depth=depth, intrinsics=intr, color=color, timestamp_s=d.get_timestamp() / 1e3)
            n += 1
    finally:
        pipe.stop()


# --------------------------------------------------------------------------------------------
# dispatch
# --------------------------------------------------------------------------------------------
def _expand(inputs: Sequence[str | os.PathLike[str]]) -> list[Any]:
    """Input specs -> list of (kind, path) in order; folders expand to their sample folders."""
    out: list[Any] = []
    for raw in inputs:
        s = str(raw)
        if s in ("realsense", "live", "camera"):
            out.append(("live", s))
            continue
        p = Path(s)
        if p.is_dir():
            if (p / "depth.png").exists():
                out.append(("sample", p))
                continue
            subs = sorted(d for d in p.iterdir() if d.is_dir() and (d / "depth.png").exists())
            if subs:
                out.extend(("sample", d) for d in subs)
                continue
            files = sorted(f for f in p.iterdir() if f.suffix.lower() in DEPTH_SUFFIXES + CLOUD_SUFFIXES + RECORDING_SUFFIXES)
            if not files:
                raise DataFileError(p, "folder holds no depth frames, clouds or recordings")
            out.extend(_expand(files))
            continue
        if not p.exists():
            raise DataFileError(p, "no such file or folder")
        suf = p.suffix.lower()
        if suf in DEPTH_SUFFIXES:
            out.append(("png", p))
        elif suf in CLOUD_SUFFIXES:
            out.append(("cloud", p))
        elif suf in RECORDING_SUFFIXES:
            out.append(("recording", p))
        else:
            raise DataFileError(p, f"unknown input type {suf!r} (want .png, .pgm, .pcd, .ply, .bag, .db3 or a sample folder)")
    return out


def open_source(item: Any, intrinsics: Any = None, depth_scale: float | None = None,
                backend: str = "auto", max_frames: int | None = None, color: bool = True) -> Iterator[Frame]:
    """Frames of one expanded input ``(kind, path)`` (see :func:`iter_frames`; ``color=False``:
    depth PNGs and sample folders without their colour image)."""
    kind, p = item
    if kind == "png":
        yield read_depth_frame(p, intrinsics, depth_scale, color=color)
    elif kind == "sample":
        f = read_sample_folder(p, color=color)
        if depth_scale is not None or intrinsics is not None:
            f.intrinsics = _intrinsics_for(Path(p) / "depth.png", intrinsics or f.intrinsics, depth_scale, f.depth.shape)
        yield f
    elif kind == "cloud":
        yield read_cloud_frame(p)
    elif kind == "recording":
        yield from read_realsense(p, backend, max_frames)
    elif kind == "live":
        yield from live_frames(max_frames=max_frames)
    else:  # pragma: no cover - _expand makes only these kinds
        raise InputError(f"unknown input kind {kind!r}")


def iter_frames(
    inputs: Sequence[str | os.PathLike[str]] | str | os.PathLike[str],
    intrinsics: Any = None,
    depth_scale: float | None = None,
    backend: str = "auto",
    max_frames: int | None = None,
) -> Iterator[Frame]:
    """Every frame of the inputs, in order.

    Parameters
    ----------
    inputs : path(s)
        Depth PNGs, PCD/PLY clouds, ``.bag``/``.db3`` recordings, studio sample folders (or a
        dataset folder of them), folders of such files, or ``"realsense"`` for a live camera.
    intrinsics : DepthIntrinsics or (fx, fy, cx, cy), optional
        For PNGs without an ``intrinsics.json``; overrides a sample's own.
    depth_scale : float, optional
        Metres per depth unit of PNG frames.
    backend : str
        Recording reader (:func:`read_realsense`).
    max_frames : int, optional
        Per recording / live camera.
    """
    if isinstance(inputs, (str, os.PathLike)):
        inputs = [inputs]
    for item in _expand(inputs):
        yield from open_source(item, intrinsics, depth_scale, backend, max_frames)


def count_frames(inputs: Sequence[str | os.PathLike[str]]) -> int | None:
    """Number of frames the inputs hold (None when a live camera is among them)."""
    total = 0
    for kind, p in _expand(inputs):
        if kind == "live":
            return None
        if kind == "recording":
            total += _count_recording(Path(p))
        else:
            total += 1
    return total


def _count_recording(p: Path) -> int:
    _check_recording(p)
    if p.suffix == ".db3":
        con = sqlite3.connect(f"file:{p}?mode=ro", uri=True)
        try:
            ids = [r[0] for r in con.execute("SELECT id, name FROM topics") if "Depth" in r[1] and "/image/data" in r[1]]
            if not ids:
                return 0
            q = "SELECT COUNT(*) FROM messages WHERE topic_id IN (%s)" % ",".join("?" * len(ids))
            return int(con.execute(q, ids).fetchone()[0])
        finally:
            con.close()
    return sum(1 for _ in read_realsense(p))
