"""Live stereo (pipeline layer): two captures paired by timestamp, every pair located, a target
confirmed over a few frames, an overlay video, and chessboard views collected for calibration.

Used by ``pointloc locate --live``, ``pointloc run --live`` and ``pointloc calibrate chessboard
--live`` (the CLI only parses arguments). A source ``SRC`` is what ``cv2.VideoCapture`` opens: a
camera index (``0``), a video file (``left.avi``) or an image-sequence pattern
(``left_%04d.png``).

Capture and pairing (:class:`StereoCapture`)
    Both captures are ``grab()``-bed first and only then ``retrieve()``-d (decoded), so the two
    exposures are as close in time as the devices allow. Each grabbed frame carries a
    timestamp: the backend's ``CAP_PROP_POS_MSEC`` (a file's presentation time; a V4L2
    camera's buffer time, monotonic clock), or for a camera whose backend gives none the host's
    monotonic clock at ``grab()``. Two frames are a pair when their timestamps differ by at most
    ``max_skew_ms`` (default half the frame period of the faster stream); otherwise the older
    frame is dropped and its side grabbed again, until they agree or a stream ends.

Confirmation (:class:`TargetConfirmer`)
    A target is *confirmed* when the last ``n_frames`` pairs (default :data:`CONFIRM_FRAMES` = 5,
    a quarter of a second at 20 pairs a second) all located a target of the same colour at
    positions within ``tolerance_m`` (default 5 cm) of their median; its label is the run's most
    frequent one. The shape word of a label is not compared: it is judged from the object's
    outline in each frame and flickers between frames of one still object ("yellow ball",
    "yellow cylinder"), which kept such a target from ever being confirmed. A pair without a
    target breaks the run.

Chessboard views (:func:`collect_chessboard_views`)
    A pair is kept when the board is found in both images and its pose is new: the four outer
    corners of the left view lie on average more than ``min_move`` (default 5 %) of the image
    diagonal from those of every view kept so far. Collection stops at ``n_poses`` views
    (default 12) or at the end of the streams.

The overlay drawn on each frame of the video is the caller's (``pointloc locate --live`` passes
:func:`pointloc.viz.live.draw_overlay`): this module draws nothing. Drawing and encoding run in a
background thread fed through a bounded queue (:data:`OVERLAY_QUEUE` pairs): the loop that
captures and locates never waits for the video unless the queue is full, and no frame is ever
dropped. Where the time of a pair goes is measured per stage in CPU time of the thread doing it
(:attr:`LiveSummary.stage_ms`: capture, locate, json; overlay and video in the writer thread).

Ctrl-C (:func:`stop_on_interrupt`) ends the loop after the current pair: the JSON lines written
so far are whole and the overlay video is finalised and moved into place.
"""
from __future__ import annotations

import contextlib
import glob
import json
import math
import os
import queue
import re
import signal
import sys
import threading
import time
from collections import deque
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

import cv2
import numpy as np
from numpy.typing import NDArray

from .camera import StereoRig
from .errors import DataFileError, DegenerateError, InputError

__all__ = ["CONFIRM_FRAMES", "OVERLAY_QUEUE", "FramePair", "StereoCapture", "TargetConfirmer", "OverlayWriter",
           "LiveSummary", "stop_on_interrupt", "run_live", "collect_chessboard_views"]

#: Pairs a target must stay the same over to be confirmed (:class:`TargetConfirmer`).
CONFIRM_FRAMES = 5
#: Pairs waiting for the overlay thread before the locate loop blocks (back-pressure, no drops).
OVERLAY_QUEUE = 4
_DEFAULT_FPS = 30.0


@contextlib.contextmanager
def _quiet_opencv() -> Iterator[None]:
    """OpenCV's own log lowered to errors (a missing camera or an unwritable video: our one-line
    error, not the backends' warnings)."""
    log = cv2.utils.logging
    level = log.getLogLevel()
    log.setLogLevel(log.LOG_LEVEL_ERROR)
    try:
        yield
    finally:
        log.setLogLevel(level)


def _open(spec: str, side: str) -> tuple[cv2.VideoCapture, bool]:
    """A ``cv2.VideoCapture`` of a camera index, a video file or an image-sequence pattern;
    also whether it is a camera."""
    spec = str(spec)
    is_camera = spec.isdigit()
    if not is_camera:
        if "%" not in spec and not Path(spec).is_file():
            raise DataFileError(spec, f"no such {side} video file (SRC is a camera index, a video "
                                      "file or an image-sequence pattern like left_%04d.png)")
        numbered = re.sub(r"%0?\d*d", "*", glob.escape(spec))
        if "%" in spec and numbered != glob.escape(spec) and not glob.glob(numbered):
            raise DataFileError(spec, f"no file matches the {side} image-sequence pattern")
    with _quiet_opencv():
        cap = cv2.VideoCapture(int(spec) if is_camera else spec)
    if not cap.isOpened():
        what = f"camera {spec}" if is_camera else spec
        raise DataFileError(what, f"cannot open the {side} source")
    return cap, is_camera


def _fps(cap: cv2.VideoCapture) -> float:
    f = float(cap.get(cv2.CAP_PROP_FPS))
    return f if math.isfinite(f) and 1.0 <= f <= 1000.0 else _DEFAULT_FPS


@dataclass
class FramePair:
    """One simultaneous stereo pair.

    Attributes
    ----------
    index : int
        Pair number from 0.
    t_left_ms, t_right_ms : float
        The two frames' timestamps, milliseconds.
    left, right : (H, W, 3) uint8 RGB
    """

    index: int
    t_left_ms: float
    t_right_ms: float
    left: NDArray[np.uint8]
    right: NDArray[np.uint8]


class StereoCapture:
    """Two ``cv2.VideoCapture`` sources read as timestamp-paired stereo pairs.

    Parameters
    ----------
    left, right : str
        Camera index, video file or image-sequence pattern.
    max_skew_ms : float, optional
        Largest timestamp difference of a pair (default half the frame period of the faster
        stream).

    Raises
    ------
    pointloc.errors.InputError
        ``max_skew_ms`` is negative or not a number (checked before anything is opened).
    pointloc.errors.DataFileError
        A source does not exist or cannot be opened.
    """

    def __init__(self, left: str, right: str, max_skew_ms: float | None = None) -> None:
        if max_skew_ms is not None and not max_skew_ms >= 0:
            raise InputError(f"--max-skew-ms must be >= 0, got {max_skew_ms}")
        self._caps: list[cv2.VideoCapture] = []
        cl, self._cam_l = _open(left, "left")
        self._caps.append(cl)
        try:
            cr, self._cam_r = _open(right, "right")
        except Exception:
            cl.release()
            raise
        self._caps.append(cr)
        self.fps = max(_fps(cl), _fps(cr))
        self.max_skew_ms = 0.5e3 / self.fps if max_skew_ms is None else float(max_skew_ms)
        self.dropped = [0, 0]
        self._count = 0

    def _grab(self, side: int) -> float | None:
        cap = self._caps[side]
        if not cap.grab():
            return None
        host = time.monotonic() * 1e3
        t = float(cap.get(cv2.CAP_PROP_POS_MSEC))
        camera = self._cam_l if side == 0 else self._cam_r
        if camera and not t > 0:
            return host
        return t

    def read(self) -> FramePair | None:
        """The next pair, or None at the end of either stream."""
        tl, tr = self._grab(0), self._grab(1)
        while tl is not None and tr is not None and abs(tl - tr) > self.max_skew_ms:
            if tl < tr:  # the left frame is older: drop it
                self.dropped[0] += 1
                tl = self._grab(0)
            else:
                self.dropped[1] += 1
                tr = self._grab(1)
        if tl is None or tr is None:
            return None
        ims = []
        for cap in self._caps:
            ok, bgr = cap.retrieve()
            if not ok or bgr is None:
                return None
            ims.append(cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB))
        pair = FramePair(self._count, tl, tr, ims[0], ims[1])
        self._count += 1
        return pair

    def __iter__(self) -> Iterator[FramePair]:
        while (p := self.read()) is not None:
            yield p

    def release(self) -> None:
        for c in self._caps:
            c.release()

    def __enter__(self) -> StereoCapture:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.release()


class TargetConfirmer:
    """Confirms a target that stays the same (colour and position) over ``n_frames`` consecutive
    pairs (the rule in the module docstring).

    Parameters
    ----------
    n_frames : int
        Pairs in a row (default :data:`CONFIRM_FRAMES`).
    tolerance_m : float
        Largest distance of a pair's target position from the run's median, metres.
    """

    def __init__(self, n_frames: int = CONFIRM_FRAMES, tolerance_m: float = 0.05) -> None:
        if n_frames < 1:
            raise InputError(f"confirmation needs at least 1 frame, got {n_frames}")
        if not tolerance_m > 0:
            raise InputError(f"confirmation tolerance must be positive, got {tolerance_m}")
        self.n_frames, self.tolerance_m = int(n_frames), float(tolerance_m)
        self._run: deque[tuple[str, str, NDArray[np.float64]]] = deque(maxlen=self.n_frames)

    def update(self, target: dict[str, Any] | None) -> dict[str, Any] | None:
        """Add one pair's target (:attr:`pointloc.pipeline.LocateResult.target` or None).

        Returns
        -------
        dict or None
            ``label`` (the run's most frequent, the latest among equals), ``color``,
            ``position_m`` (the median of the run, metres) and ``frames`` when the last
            ``n_frames`` targets agree; None otherwise.
        """
        pos = None if target is None else target.get("position_m")
        if pos is None:
            self._run.clear()
            return None
        p = np.asarray(pos, dtype=np.float64)
        label = str(target.get("label"))
        colour = str(target.get("color") or label)  # a label without a colour: the whole label
        if self._run and self._run[-1][0] != colour:
            self._run.clear()
        self._run.append((colour, label, p))
        if len(self._run) < self.n_frames:
            return None
        P = np.array([q for _, _, q in self._run])
        med = np.median(P, axis=0)
        if np.max(np.linalg.norm(P - med, axis=1)) > self.tolerance_m:
            return None
        labels = [lab for _, lab, _ in self._run]
        best = max(labels, key=lambda lab: (labels.count(lab), len(labels) - labels[::-1].index(lab)))
        return {"label": best, "color": colour, "position_m": [round(float(v), 4) for v in med],
                "frames": self.n_frames}


def _same_target(a: dict[str, Any] | None, b: dict[str, Any] | None, tol: float) -> bool:
    """Two confirmed targets are one object: the same colour within ``tol`` metres."""
    if a is None or b is None:
        return a is b
    d = np.linalg.norm(np.subtract(a["position_m"], b["position_m"]))
    return a["color"] == b["color"] and bool(d <= tol)


class OverlayWriter:
    """An overlay video written to a temporary file beside ``path`` and moved into place by
    :meth:`close` (so an interrupted run leaves a finished, playable file).

    The video is opened at construction, so an ``--out`` that cannot be written fails before any
    work.

    Parameters
    ----------
    path : path
        ``.avi`` (Motion JPEG) or ``.mp4`` (MPEG-4 part 2); its folder is made when missing.
        An ``.avi`` frame is JPEG-encoded by ``cv2.imencode`` (libjpeg-turbo, quality
        :attr:`JPEG_QUALITY`) and handed to FFmpeg's AVI muxer as it is
        (``VIDEOWRITER_PROP_RAW_VIDEO``): a third of the time of FFmpeg's own MJPEG encoder.
    fps : float
        Frame rate written in the file.
    size : (int, int)
        Frame width and height, pixels (the left camera's image size).

    Raises
    ------
    pointloc.errors.InputError
        ``path`` does not end in ``.avi`` or ``.mp4``.
    pointloc.errors.DataFileError
        The folder cannot be made or written, or OpenCV cannot write the file there.
    """

    _FOURCC = {".avi": "MJPG", ".mp4": "mp4v"}
    #: JPEG quality of the ``.avi`` frames.
    JPEG_QUALITY = 90

    def __init__(self, path: str | os.PathLike[str], fps: float, size: tuple[int, int]) -> None:
        self.path = Path(path)
        suffix = self.path.suffix.lower()
        if suffix not in self._FOURCC:
            raise InputError(f"--out {self.path}: the video must end in .avi or .mp4")
        folder = self.path.parent
        try:
            folder.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise DataFileError(folder, f"cannot make the overlay video's folder ({e.strerror})") from None
        if not os.access(folder, os.W_OK):
            raise DataFileError(folder, "folder of the overlay video is not writable")
        self._tmp = folder / f".{self.path.stem}.part{suffix}"
        self.fps = float(fps)
        self.size = (int(size[0]), int(size[1]))
        self.frames = 0
        self._jpeg = suffix == ".avi"
        params = [cv2.VIDEOWRITER_PROP_RAW_VIDEO, 1] if self._jpeg else []
        with _quiet_opencv():
            writer = cv2.VideoWriter(str(self._tmp), cv2.CAP_FFMPEG, cv2.VideoWriter_fourcc(*self._FOURCC[suffix]),
                                     self.fps, self.size, params)
        if not writer.isOpened():
            writer.release()
            self._tmp.unlink(missing_ok=True)
            raise DataFileError(self.path, "cannot write the overlay video there")
        self._writer: cv2.VideoWriter | None = writer

    def write(self, bgr: NDArray[np.uint8]) -> None:
        """Append one (H, W, 3) uint8 BGR frame of the video's size."""
        if self._writer is None:
            raise InputError(f"the overlay video {self.path} is closed")
        if (bgr.shape[1], bgr.shape[0]) != self.size:
            raise InputError(f"overlay frame of {bgr.shape[1]}x{bgr.shape[0]} px for a video of "
                             f"{self.size[0]}x{self.size[1]} px ({self.path})")
        if self._jpeg:
            ok, jpeg = cv2.imencode(".jpg", bgr, [cv2.IMWRITE_JPEG_QUALITY, self.JPEG_QUALITY])
            if not ok:
                raise InputError(f"cannot JPEG-encode an overlay frame of shape {bgr.shape} ({self.path})")
            self._writer.write(jpeg.reshape(1, -1))
        else:
            self._writer.write(bgr)
        self.frames += 1

    def close(self) -> None:
        """Finalise the file and move it into place (without frames nothing is left behind)."""
        if self._writer is None:
            return
        self._writer.release()
        self._writer = None
        if self.frames:
            os.replace(self._tmp, self.path)
        else:
            self._tmp.unlink(missing_ok=True)

    def __enter__(self) -> OverlayWriter:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()


@contextlib.contextmanager
def stop_on_interrupt() -> Iterator[threading.Event]:
    """While active, Ctrl-C (SIGINT) sets the yielded event instead of raising, so a loop can end
    after the current item; a second Ctrl-C interrupts at once."""
    stop = threading.Event()
    if threading.current_thread() is not threading.main_thread():
        yield stop
        return

    def handler(signum: int, frame: Any) -> None:
        if stop.is_set():
            raise KeyboardInterrupt
        stop.set()

    old = signal.signal(signal.SIGINT, handler)
    try:
        yield stop
    finally:
        signal.signal(signal.SIGINT, old)


@dataclass
class LiveSummary:
    """What :func:`run_live` did: ``pairs`` located, ``seconds`` of wall time and
    ``cpu_seconds`` of process CPU time (the steadier figure on a shared machine), ``fps``
    (pairs a second), ``locate_ms`` (the median :func:`pointloc.pipeline.locate` wall time of a
    pair), ``stage_ms`` (the mean CPU time a pair of each stage, milliseconds, in the thread
    that runs it: ``capture`` (grab, decode, RGB), ``locate``, ``json``, and with a video
    ``overlay`` (drawing) and ``video`` (encoding and writing)), ``dropped`` frames [left,
    right], ``confirmed`` targets (each new one once, with its first ``pair``), ``missions``
    run, and whether it was ``interrupted``."""

    pairs: int = 0
    seconds: float = 0.0
    cpu_seconds: float = 0.0
    locate_ms: float = float("nan")
    stage_ms: dict[str, float] = field(default_factory=dict)
    dropped: list[int] = field(default_factory=lambda: [0, 0])
    confirmed: list[dict[str, Any]] = field(default_factory=list)
    missions: int = 0
    interrupted: bool = False

    @property
    def fps(self) -> float:
        return self.pairs / self.seconds if self.seconds > 0 else 0.0

    @property
    def other_ms(self) -> float:
        """Process CPU milliseconds a pair of everything but locate's own thread time: capture,
        JSON, overlay, video, and whatever threads of their own the codecs run."""
        if not self.pairs:
            return float("nan")
        return 1e3 * self.cpu_seconds / self.pairs - self.stage_ms.get("locate", 0.0)


class _OverlayThread:
    """Overlay drawing and video encoding in a background thread, fed through a bounded queue.

    :meth:`put` blocks only while ``depth`` pairs wait (the video never drops a frame);
    :meth:`close` drains the queue, finalises the video and re-raises an error of the thread.
    ``cpu_ms`` sums the thread's CPU time of each stage.
    """

    def __init__(self, video: OverlayWriter, overlay: Callable[..., NDArray[np.uint8]] | None,
                 depth: int = OVERLAY_QUEUE) -> None:
        self.video, self.overlay = video, overlay
        self.cpu_ms = {"overlay": 0.0, "video": 0.0}
        self._queue: queue.Queue[tuple[Any, ...] | None] = queue.Queue(maxsize=depth)
        self._error: BaseException | None = None
        self._thread = threading.Thread(target=self._work, name="pointloc-overlay", daemon=True)
        self._thread.start()

    def _work(self) -> None:
        buf: NDArray[np.uint8] | None = None
        while (item := self._queue.get()) is not None:
            if self._error is not None:
                continue  # keep draining so that put() never blocks forever
            try:
                left, res, conf, fps = item
                t0 = time.thread_time()
                if self.overlay is not None:
                    frame = self.overlay(left, res, conf, fps)
                else:
                    frame = buf = cv2.cvtColor(left, cv2.COLOR_RGB2BGR, dst=buf)
                t1 = time.thread_time()
                self.video.write(frame)
                self.cpu_ms["overlay"] += 1e3 * (t1 - t0)
                self.cpu_ms["video"] += 1e3 * (time.thread_time() - t1)
            except BaseException as e:  # handed to the locate loop by put() / close()
                self._error = e

    def put(self, left: NDArray[np.uint8], res: Any, conf: dict[str, Any] | None, fps: float) -> None:
        if self._error is not None:
            raise self._error
        self._queue.put((left, res, conf, fps))

    def close(self) -> None:
        if self._thread.is_alive():
            self._queue.put(None)
            self._thread.join()
        self.video.close()
        if self._error is not None:
            raise self._error


def run_live(
    capture: StereoCapture,
    rig: StereoRig,
    lines: IO[str] | None = None,
    video: OverlayWriter | None = None,
    overlay: Callable[[NDArray[np.uint8], Any, dict[str, Any] | None, float], NDArray[np.uint8]] | None = None,
    confirm_frames: int = CONFIRM_FRAMES,
    confirm_tolerance_m: float = 0.05,
    mission: Callable[[FramePair], Any] | None = None,
    stop: threading.Event | None = None,
    max_pairs: int | None = None,
    progress: bool = True,
    **locate_kwargs: Any,
) -> LiveSummary:
    """Locate every pair of a stereo capture (:func:`pointloc.pipeline.locate`).

    Parameters
    ----------
    capture : StereoCapture
    rig : StereoRig
        Calibration of the pair (its image size must be the frames').
    lines : text stream, optional
        Receives one JSON object a pair (flushed): ``pair``, ``t_left_ms``, ``t_right_ms``,
        the :meth:`pointloc.pipeline.LocateResult.to_dict` keys, ``confirmed`` (see
        :class:`TargetConfirmer`) and, when a mission ran on this pair, ``mission``.
    video : OverlayWriter, optional
        Receives a frame a pair, drawn and encoded in a background thread (a queue of
        :data:`OVERLAY_QUEUE` pairs); closed (finalised) at the end, after the last frame.
    overlay : callable, optional
        ``overlay(left, result, confirmed, fps)`` -> the (H, W, 3) uint8 BGR frame written to
        ``video`` (``left`` (H, W, 3) uint8 RGB, the pair's
        :class:`pointloc.pipeline.LocateResult`, the confirmed target or None, pairs a second so
        far), e.g. :func:`pointloc.viz.live.draw_overlay`; without it the left frames are written
        as they are.
    confirm_frames, confirm_tolerance_m
        :class:`TargetConfirmer` settings.
    mission : callable, optional
        Called with the pair each time a *new* target is confirmed (``pointloc run --live``:
        plan and drive there); its result's ``to_dict()`` goes in that pair's line.
    stop : threading.Event, optional
        Checked before each pair (:func:`stop_on_interrupt`).
    max_pairs : int, optional
        Stop after this many pairs.
    progress : bool
        A tqdm bar with the rate on stderr.
    **locate_kwargs
        Passed to :func:`pointloc.pipeline.locate`.

    Returns
    -------
    LiveSummary
    """
    from tqdm import tqdm

    from .pipeline import locate

    confirmer = TargetConfirmer(confirm_frames, confirm_tolerance_m)
    summary = LiveSummary()
    last: dict[str, Any] | None = None
    bar = tqdm(unit="pair", file=sys.stderr, disable=not progress, desc="live")
    times: list[float] = []
    cpu = {"capture": 0.0, "locate": 0.0, "json": 0.0}
    writer = _OverlayThread(video, overlay) if video is not None else None
    t0, c0 = time.perf_counter(), time.process_time()
    try:
        while not (stop is not None and stop.is_set()):
            if max_pairs is not None and summary.pairs >= max_pairs:
                break
            ta = time.thread_time()
            pair = capture.read()
            tb = time.thread_time()
            cpu["capture"] += 1e3 * (tb - ta)
            if pair is None:
                break
            res = locate(pair.left, pair.right, rig, **locate_kwargs)
            tc = time.thread_time()
            cpu["locate"] += 1e3 * (tc - tb)
            times.append(res.timing_ms.get("total", float("nan")))
            conf = confirmer.update(res.target)
            d: dict[str, Any] = {"pair": pair.index, "t_left_ms": round(pair.t_left_ms, 3),
                                 "t_right_ms": round(pair.t_right_ms, 3), **res.to_dict(),
                                 "confirmed": conf}
            if conf is not None and not _same_target(conf, last, confirm_tolerance_m):
                summary.confirmed.append({**conf, "pair": pair.index})
                if mission is not None:
                    d["mission"] = mission(pair).to_dict()
                    summary.missions += 1
            if conf is not None:
                last = conf
            summary.pairs += 1
            if writer is not None:
                writer.put(pair.left, res, conf, summary.pairs / (time.perf_counter() - t0))
            td = time.thread_time()
            if lines is not None:
                lines.write(json.dumps(d) + "\n")
                lines.flush()
            cpu["json"] += 1e3 * (time.thread_time() - td)
            bar.update(1)
    finally:
        bar.close()
        try:
            if writer is not None:
                writer.close()  # the frames still queued are drawn and written first
                cpu.update(writer.cpu_ms)
        finally:
            summary.seconds = time.perf_counter() - t0
            summary.cpu_seconds = time.process_time() - c0
            if times:
                summary.locate_ms = float(np.median(times))
            if summary.pairs:
                summary.stage_ms = {k: v / summary.pairs for k, v in cpu.items()}
            summary.dropped = list(capture.dropped)
            summary.interrupted = stop is not None and stop.is_set()
    return summary


def _outer_corners(corners: NDArray[np.float64], pattern: tuple[int, int]) -> NDArray[np.float64]:
    cols, rows = pattern
    g = corners.reshape(rows, cols, 2)
    return np.array([g[0, 0], g[0, -1], g[-1, -1], g[-1, 0]])


def collect_chessboard_views(
    capture: StereoCapture,
    pattern: tuple[int, int] | str = (9, 6),
    n_poses: int = 12,
    min_move: float = 0.05,
    stop: threading.Event | None = None,
    progress: bool = True,
) -> tuple[list[NDArray[np.uint8]], list[NDArray[np.uint8]], int]:
    """Pairs showing a chessboard in ``n_poses`` distinct poses (rule in the module docstring).

    Parameters
    ----------
    capture : StereoCapture
    pattern : (int, int) or "9x6"
        Inner corners (columns, rows).
    n_poses : int
        Views to collect.
    min_move : float
        Mean displacement of the board's four outer corners (left image) from every kept view,
        as a fraction of the image diagonal, for a view to count as a new pose.
    stop : threading.Event, optional
        Checked before each pair.
    progress : bool
        A tqdm bar of the views kept, on stderr.

    Returns
    -------
    left, right : lists of (H, W, 3) uint8 RGB
        The kept pairs.
    seen : int
        Pairs looked at.
    """
    from tqdm import tqdm

    from .calibration_chessboard import find_chessboard_corners, parse_pattern

    pat = parse_pattern(pattern)
    if n_poses < 3:
        raise InputError(f"a stereo calibration needs at least 3 poses, got {n_poses}")
    kept: list[NDArray[np.float64]] = []
    lefts: list[NDArray[np.uint8]] = []
    rights: list[NDArray[np.uint8]] = []
    seen = 0
    with tqdm(total=n_poses, unit="pose", file=sys.stderr, disable=not progress, desc="chessboard") as bar:
        while len(kept) < n_poses and not (stop is not None and stop.is_set()):
            pair = capture.read()
            if pair is None:
                break
            seen += 1
            cl = find_chessboard_corners(pair.left, pat)
            if cl is None:
                continue
            diag = math.hypot(*pair.left.shape[:2])
            q = _outer_corners(cl, pat) / diag
            if any(np.mean(np.linalg.norm(q - k, axis=1)) <= min_move for k in kept):
                continue
            if find_chessboard_corners(pair.right, pat) is None:
                continue
            kept.append(q)
            lefts.append(pair.left)
            rights.append(pair.right)
            bar.update(1)
    if len(lefts) < 3:
        raise DegenerateError(f"the chessboard {pat[0]}x{pat[1]} was seen in {len(lefts)} distinct "
                              f"pose(s) of {seen} pair(s); a calibration needs at least 3")
    return lefts, rights, seen
