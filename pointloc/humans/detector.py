"""The people detector: the whole depth chain with a cached floor (chapter 6).

:class:`PeopleDetector` runs the stages of :mod:`pointloc.humans.stages` on a depth frame (or
a point cloud) and returns a :class:`Detection`: the people found (floor position, centroid,
height, point count, confidence, optionally their points), the floor, a status and the time
each stage took.

Two chains. ``method="grid"`` (default, ours): once the floor is known, the frame goes through
:class:`pointloc.humans.floorgrid.FloorGrid` (cut-off and height band per pixel, floor-aligned
voxels under one integer key, walls and tall furniture dropped as floor cells holding a point
above 2.4 m, 26-connected clustering, head sub-clusters). ``method="report"``: the report's
order on camera-aligned voxel centroids, kept as the baseline and described below.

Speed of the report's chain. The floor is fitted once (RANSAC on the voxel centroids) and cached. With a cached
floor and known intrinsics, a pixel's height above the floor is ``z G(u, v) + d`` with
``G = a (u - cx)/fx + b (v - cy)/fy + c`` precomputed, so the cut-off and a height band
``[min_h - sqrt(3) s, max_h + sqrt(3) s]`` (``s`` the voxel edge) become two per-pixel depth
limits. A pixel outside that band lies in a voxel whose every point is outside
``[min_h, max_h]``, so its voxel's centroid would be removed by the height filter anyway:
dropping it before voxelising changes no output (checked by the tests against the full
chain). Conversion and voxelisation run in one pass over the kept pixels
(:func:`stages.voxel_grid_image`: one vectorised sort of 64-bit keys packing voxel index and
point position), and clustering runs on the sorted voxel keys (26-connectivity,
:func:`stages.grid_clusters`).
Each frame also checks the cached floor on a sparse pixel grid and re-fits it when the floor
no longer fits (the camera moved).

Notebook: ``notebooks/06-human-detection.ipynb``.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import DegenerateError, InputError
from . import classify as C
from . import kernels as _K
from . import stages as S
from .boost import BoostedTrees, feature_matrix, load_model
from .classify import FrameView
from .config import PeopleConfig
from .floorgrid import FloorGrid
from .shape import SCORE_CHECKS, hog_box, hog_score

__all__ = ["Person", "Detection", "PeopleDetector", "STAGES", "json_ready"]

#: Stage names of ``Detection.timing_ms``, in chain order (``edges``: the grid chain's
#: depth-step mask, :attr:`CutoffConfig.edge_ratio <pointloc.humans.config.CutoffConfig>`).
STAGES = ("edges", "cutoff", "convert", "voxel", "floor", "height", "cluster", "subcluster", "classify")

_SQRT3 = float(np.sqrt(3.0))
_CHECK_KEYS = tuple("check_" + k for k in SCORE_CHECKS)


#: Decimals of the JSON results (0.1 mm, 1e-4 of a confidence or a millisecond).
JSON_DIGITS = 4


def json_ready(value: Any, digits: int = JSON_DIGITS) -> Any:
    """``value`` with every float (also inside arrays, lists, tuples and dicts) rounded to
    ``digits`` decimals and numpy scalars made Python numbers: the one rounding of the people
    results (:meth:`Person.to_dict`, :meth:`Detection.to_dict`)."""
    if isinstance(value, dict):
        return {k: json_ready(v, digits) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [json_ready(v, digits) for v in (value.tolist() if isinstance(value, np.ndarray) else value)]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return round(float(value), digits)
    return value


@dataclass
class Person:
    """One detected person (or a rejected candidate).

    Attributes
    ----------
    position_m : (3,) float64
        Centroid of the person's points, camera frame, metres.
    floor_position_m : (3,) float64
        Where the person stands: the centroid dropped onto the floor plane, camera frame,
        metres; the grid chain moves it ``GridConfig.surface_offset_m`` (6.4 cm) farther from
        the camera along the floor, since the points are the surface the camera sees.
    head_m : (3,) float64
        Head-top point, camera frame, metres.
    height_m : float
        Head-top height above the floor, metres.
    points : int
        Voxel centroids in the person's sub-cluster.
    confidence : float
        0..1 (shape checks, and the HOG check when used); 1 when classification is off.
    id : int or None
        Track id (set by :class:`pointloc.humans.Tracker`).
    features : dict
        Shape measures and check scores.
    cloud : (N, 3) float32 or None
        The sub-cluster's points when the detector keeps them.
    """

    position_m: NDArray[np.float64]
    floor_position_m: NDArray[np.float64]
    head_m: NDArray[np.float64]
    height_m: float
    points: int
    confidence: float = 1.0
    id: int | None = None
    features: dict[str, float] = field(default_factory=dict)
    cloud: NDArray[np.float32] | None = None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict: ``id``, ``position_m``, ``floor_position_m``, ``height_m``, ``points``, ``confidence``."""
        return json_ready({"id": self.id, "position_m": self.position_m, "floor_position_m": self.floor_position_m,
                           "height_m": self.height_m, "points": self.points, "confidence": self.confidence})


@dataclass
class Detection:
    """Result of one frame.

    Attributes
    ----------
    people : list of Person
        Accepted people, nearest first.
    status : str
        ``"ok"``, ``"no-floor"`` (no floor in view and none cached or given) or ``"no-data"``
        (no valid depth within the cut-off).
    floor : Plane or None
    timing_ms : dict
        Milliseconds per stage (:data:`STAGES`) and ``total``.
    rejected : list of Person
        Candidates (a head was found) that failed the shape or colour checks.
    clusters : int
        Euclidean clusters kept (size limits applied).
    message : str
        Why the status is not ``"ok"``.
    floor_refit : bool
        The floor was (re-)fitted on this frame.
    stage_data : dict
        Intermediate arrays when the detector was asked to keep them (``debug=True``): for
        ``method="report"`` ``voxels``, ``kept`` (height filter mask), ``labels``; for
        ``"grid"`` ``voxels`` (non-wall in-band voxel centroids), ``labels``, ``wall_cells``,
        ``x0``, ``y0``, ``cell_m`` (see :meth:`pointloc.humans.floorgrid.FloorGrid.candidates`).
    """

    people: list[Person]
    status: str = "ok"
    floor: S.Plane | None = None
    timing_ms: dict[str, float] = field(default_factory=dict)
    rejected: list[Person] = field(default_factory=list)
    clusters: int = 0
    message: str = ""
    floor_refit: bool = False
    stage_data: dict[str, Any] = field(default_factory=dict)

    @property
    def count(self) -> int:
        """Number of people."""
        return len(self.people)

    def to_dict(self, source: str = "", frame: int = 0) -> dict[str, Any]:
        """The CLI's JSON object for this frame."""
        out: dict[str, Any] = {
            "source": source,
            "frame": int(frame),
            "status": self.status,
            "count": self.count,
            "people": [p.to_dict() for p in self.people],
            "floor": None if self.floor is None else json_ready(self.floor.to_list(), 6),
            "timing_ms": json_ready(self.timing_ms),
        }
        if self.message:
            out["message"] = self.message
        return out


class _Clock:
    def __init__(self, timer: str = "wall") -> None:
        self.now = time.thread_time if timer == "cpu" else time.perf_counter
        self.t = self.now()
        self.t0 = self.t
        self.times: dict[str, float] = {k: 0.0 for k in STAGES}

    def lap(self, name: str) -> None:
        now = self.now()
        self.times[name] = self.times.get(name, 0.0) + (now - self.t) * 1e3
        self.t = now


class PeopleDetector:
    """Detect people in depth frames: conversion, cut-off, voxel grid, floor, height filter,
    Euclidean clustering, head sub-clustering and shape classification.

    Parameters
    ----------
    intrinsics : DepthIntrinsics or (fx, fy, cx, cy), optional
        Needed for depth frames (not for point clouds).
    config : PeopleConfig, optional
        Every setting of the chain (:class:`~pointloc.humans.config.PeopleConfig`; default: the
        report's values where it gives one, ours elsewhere).
    model : BoostedTrees, optional
        The ``classifier.kind == "model"`` classifier (default: the model file named by
        ``config.classifier.model``, :func:`~pointloc.humans.boost.load_model`).
    floor : Plane or (4,), optional
        A known floor; it is then never fitted nor checked.
    backend : {"numba", "numpy"}
        ``"numba"`` (default): the per-frame stages and measures in the compiled kernels of
        :mod:`pointloc.humans.kernels`; ``"numpy"``: their plain numpy references
        (:data:`pointloc.humans.reference.REFERENCES`; the same detections, slower).
    keep_points : bool
        Keep each person's points (``Person.cloud``).
    debug : bool
        Keep the intermediate arrays in ``Detection.stage_data``.
    timer : {"wall", "cpu"}
        Stage timings in wall-clock time or in this thread's CPU time (the latter is not
        inflated when other processes share the core).
    """

    def __init__(
        self,
        intrinsics: Any = None,
        config: PeopleConfig | None = None,
        model: BoostedTrees | None = None,
        *,
        floor: S.Plane | ArrayLike | None = None,
        backend: str = "numba",
        keep_points: bool = False,
        debug: bool = False,
        timer: str = "wall",
    ) -> None:
        self.intrinsics = intrinsics
        if intrinsics is not None:
            S.as_intrinsics(intrinsics)
        cfg = config if config is not None else PeopleConfig()
        if not isinstance(cfg, PeopleConfig):
            raise InputError(f"config must be a PeopleConfig, got {type(cfg).__name__}")
        self.config = cfg
        #: The ``grid`` section and the voxel edge and cut-off (metres), read once.
        self.grid, self.voxel_m, self.cutoff_m = cfg.grid, float(cfg.voxel.edge_m), float(cfg.cutoff.max_z_m)
        self.shape_limits = cfg.shape
        self.classifier = cfg.classifier.kind
        self.classify = self.classifier != "none"
        self.use_hog = cfg.classifier.hog
        self.principal_point = cfg.cutoff.principal_point
        self.method = cfg.method
        self.seed = cfg.floor.seed
        self.model = model if model is not None else load_model(cfg.classifier.model)
        if backend not in ("numba", "numpy"):
            raise InputError(f"backend must be 'numba' or 'numpy', got {backend!r}")
        self.backend = backend
        self.keep_points = keep_points
        self.debug = debug
        if timer not in ("wall", "cpu"):
            raise InputError(f"timer must be 'wall' or 'cpu', got {timer!r}")
        self.timer = timer
        self._fg: FloorGrid | None = None
        self._fg_key: Any = None
        self._edge_buf: NDArray[np.float32] | None = None  # the masked frame (cutoff.edge_ratio), reused
        self.fixed_floor = floor is not None
        self._floor: S.Plane | None = None
        if floor is not None:
            self._floor = floor if isinstance(floor, S.Plane) else S.Plane.from_coefficients(floor)
        self._geom: dict[str, Any] = {}
        self._z: NDArray[np.float32] | None = None
        self._z_img: NDArray[np.float32] | None = None
        self._floor_ref_grid: float = 0.0
        self._floor_ref_vox: float = 0.0
        self.refits = 0
        self._cols_key: Any = None
        self._cols: NDArray[np.int64] = np.zeros(0, np.int64)

    # ------------------------------------------------------------------ floor cache
    @property
    def floor(self) -> S.Plane | None:
        """The cached (or given) floor."""
        return self._floor

    def reset_floor(self) -> None:
        """Forget the cached floor (the next frame fits a new one)."""
        if not self.fixed_floor:
            self._floor = None
            self._geom.pop("bounds", None)

    def _pixel_geometry(self, shape: tuple[int, int]) -> dict[str, Any]:
        g = self._geom
        if g.get("shape") != shape:
            fx, fy, cx, cy = S.as_intrinsics(self.intrinsics)
            h, w = shape
            if self.principal_point == "center":
                cx, cy = w / 2.0, h / 2.0
            g.clear()
            g["shape"] = shape
            g["ku"] = ((np.arange(w) - cx) / fx).astype(np.float32)
            g["kv"] = ((np.arange(h) - cy) / fy).astype(np.float32)
            sub = (slice(4, None, 8), slice(4, None, 8))
            g["sub"] = sub
        return g

    def _floor_gain(self, shape: tuple[int, int]) -> NDArray[np.float64]:
        """Height per metre of depth of every pixel under the cached floor, ``G = a ku + b kv + c``
        (float32 in ``self._geom["G"]`` for the per-frame floor check); float64 returned."""
        g = self._pixel_geometry(shape)
        key = (tuple(self._floor.coefficients), shape)
        if g.get("G_key") != key:
            a, b, c, _ = self._floor.coefficients
            g["G64"] = a * g["ku"][None, :].astype(np.float64) + b * g["kv"][:, None] + c
            g["G"] = g["G64"].astype(np.float32)
            g["G_key"] = key
        return g["G64"]

    def _flat_rays(self, shape: tuple[int, int]) -> tuple[NDArray[np.float32], NDArray[np.float32]]:
        """``ku``, ``kv`` of every pixel, raveled (the numpy voxel grid's input)."""
        g = self._pixel_geometry(shape)
        if "ku_flat" not in g:
            g["ku_flat"] = np.ascontiguousarray(np.broadcast_to(g["ku"][None, :], shape)).ravel()
            g["kv_flat"] = np.ascontiguousarray(np.broadcast_to(g["kv"][:, None], shape)).ravel()
        return g["ku_flat"], g["kv_flat"]

    def _bounds(self, shape: tuple[int, int]) -> tuple[NDArray[np.float32], NDArray[np.float32]]:
        """Per-pixel depth limits for the cut-off and the (widened) height band (the report's
        chain with a cached floor)."""
        g = self._pixel_geometry(shape)
        key = (tuple(self._floor.coefficients), shape) if self._floor is not None else None
        if g.get("bounds_key") == key and "bounds" in g:
            return g["bounds"]
        d = self._floor.d
        G = self._floor_gain(shape)
        p = self.grid
        margin = _SQRT3 * self.voxel_m
        lo_h, hi_h = p.min_height_m - margin, p.max_height_m + margin
        with np.errstate(divide="ignore", invalid="ignore"):
            za = (lo_h - d) / G
            zb = (hi_h - d) / G
        zmin = np.where(G > 0, za, np.where(G < 0, zb, 0.0))
        zmax = np.where(G > 0, zb, np.where(G < 0, za, np.inf))
        if not (lo_h <= d <= hi_h):  # G == 0 pixels see a constant height d
            zmax = np.where(G == 0, -np.inf, zmax)
        zmin = np.maximum(zmin, 1e-6)
        zmax = np.minimum(zmax, self.cutoff_m)
        bounds = (zmin.astype(np.float32), zmax.astype(np.float32))
        g["bounds"] = bounds
        g["bounds_key"] = key
        return bounds

    def _floor_fit_fraction(self, depth: NDArray[np.float32]) -> tuple[float, float]:
        """(inlier fraction, below fraction) of the cached floor on a sparse pixel grid."""
        g = self._geom
        if self.backend == "numba" and depth.dtype == np.float32 and g["G"].shape == depth.shape:
            fc = self.config.floor
            thr = fc.check_inlier_factor * fc.threshold_m
            return _K.floor_fit_fraction(depth, g["G"], np.float32(self._floor.d),
                                         np.float32(min(fc.check_max_z_m, self.cutoff_m)),
                                         np.float32(thr), np.float32(-fc.check_below_factor * thr))
        sub = g["sub"]
        z = depth[sub]
        G = g["G"][sub]
        fc = self.config.floor
        ok = np.isfinite(z) & (z <= min(fc.check_max_z_m, self.cutoff_m))
        n = int(ok.sum())
        if n == 0:
            return 0.0, 0.0
        h = z[ok] * G[ok] + np.float32(self._floor.d)
        thr = fc.check_inlier_factor * fc.threshold_m
        return float(np.mean(np.abs(h) < thr)), float(np.mean(h < -fc.check_below_factor * thr))

    # ------------------------------------------------------------------ main entry points
    def detect(
        self, depth: ArrayLike, color: NDArray[np.uint8] | None = None, depth_scale: float | None = None
    ) -> Detection:
        """Detect people in one depth frame.

        Parameters
        ----------
        depth : (H, W) uint16 (with ``depth_scale``) or float (metres, NaN/0 unknown)
            The frame.
        color : (H, W, 3) uint8, optional
            RGB registered to the depth frame (used by the HOG check).
        depth_scale : float, optional
            Metres per unit of a uint16 frame (default: the intrinsics' ``depth_scale``).

        Returns
        -------
        Detection

        Raises
        ------
        InputError
            Bad frame, dtype or intrinsics (missing, or not fitting the frame).
        """
        clock = _Clock(self.timer)
        t0 = clock.t
        if self.intrinsics is None:
            raise InputError("PeopleDetector needs intrinsics to convert depth frames to points")
        if depth_scale is None:
            depth_scale = getattr(self.intrinsics, "depth_scale", None)
        d = np.asarray(depth)
        if d.dtype == np.float32 and d.ndim == 2 and d.size:
            z = d  # NaN / <= 0 are rejected by the masks below (check_depth has nothing to reject here)
            self._check_intrinsics(d.shape)
        else:
            z = S.check_depth(d, self.intrinsics, depth_scale)
        if color is not None:
            color = self._check_color(color, z.shape)
        clock.lap("convert")
        # the depth-image measures (profiles, occlusion, support) read the frame as it came;
        # the chain (floor check, band, voxels, clusters) reads it with its depth steps masked
        self._z_img = z
        if self.method == "grid" and self.config.cutoff.edge_ratio > 0:
            z = self._mask_edges(z)
            clock.lap("edges")
        self._z = z
        self._px_cache = None  # pixel intrinsics, once per frame
        shape = z.shape
        refit = False
        if self._floor is not None and not self.fixed_floor:
            self._floor_gain(shape)
            inl, below = self._floor_fit_fraction(z)
            fc = self.config.floor
            if below > fc.refit_below or inl < fc.refit_inliers * self._floor_ref_grid:
                self._floor = None
                refit = True
            clock.lap("floor")
        if self._floor is None:
            det = self._detect_full(z, color, clock, t0)
            if self._floor is not None and not self.fixed_floor:
                # reference inlier fraction on the sparse pixel grid of the per-frame check
                self._floor_gain(shape)
                self._floor_ref_grid = self._floor_fit_fraction(z)[0]
            det.floor_refit = det.floor_refit or refit
            return det
        if self.method == "grid":
            det = self._grid_chain(z, color, clock, t0)
            det.floor_refit = refit
            return det
        zmin, zmax = self._bounds(shape)
        with np.errstate(invalid="ignore"):
            mask = (z >= zmin) & (z <= zmax)
        idx = np.flatnonzero(mask)
        clock.lap("cutoff")
        g = self._geom
        vox, keys, _, strides = S.voxel_grid_image(z.ravel(), idx, *self._flat_rays(shape), self.voxel_m)
        clock.lap("voxel")
        det = self._cluster_and_split(vox, keys, strides, color, clock, t0)
        det.floor_refit = refit
        return det

    def _mask_edges(self, z: NDArray[np.float32]) -> NDArray[np.float32]:
        """The frame with its depth-step pixels unknown (``grid.edge_ratio``; the caller's array is not changed).

        With ``backend="numba"`` one pass of :func:`pointloc.humans.kernels.mask_depth_edges` into a
        buffer kept between frames of one size; otherwise
        :func:`pointloc.humans.stages.mask_depth_edges` (the same values).
        """
        ratio = float(self.config.cutoff.edge_ratio)
        if not (self.backend == "numba" and z.dtype == np.float32 and z.flags.c_contiguous):
            return S.mask_depth_edges(z, ratio)
        buf = self._edge_buf
        if buf is None or buf.shape != z.shape:
            buf = self._edge_buf = np.empty(z.shape, np.float32)
        _K.mask_depth_edges(z, ratio, buf)
        return buf

    def detect_points(self, points: ArrayLike, color: NDArray[np.uint8] | None = None) -> Detection:
        """Detect people in a point cloud (camera frame, metres).

        Parameters
        ----------
        points : (H, W, 3) organised or (N, 3) float array
            NaN rows are unknown points.
        color : (H, W, 3) uint8, optional
            Registered colour image (organised clouds only; needs intrinsics for HOG).
        """
        p = np.asarray(points)
        if p.dtype.kind != "f":
            raise InputError(f"points must be floating point metres, got dtype {p.dtype}")
        if not ((p.ndim == 2 and p.shape[1] == 3) or (p.ndim == 3 and p.shape[2] == 3)) or p.size == 0:
            raise InputError(f"points must be a non-empty (N, 3) or (H, W, 3) array, got {p.shape}")
        if p.ndim == 3:
            # an organised cloud is a depth frame: recover its intrinsics and use the fast path
            intr = S.intrinsics_from_organized(p)
            if intr is not None:
                if self.intrinsics is None or S.as_intrinsics(self.intrinsics) != intr:
                    self.intrinsics = intr
                    self._geom.clear()
                z = np.ascontiguousarray(p[..., 2], dtype=np.float32)
                return self.detect(z, color)
        clock = _Clock(self.timer)
        t0 = clock.t
        flat = p.reshape(-1, 3).astype(np.float32, copy=False)
        ok = np.isfinite(flat).all(axis=1)
        flat = flat[ok]
        clock.lap("convert")
        flat = S.cutoff(flat, self.cutoff_m)
        clock.lap("cutoff")
        self._z = None
        self._z_img = None
        self._px_cache = None
        return self._from_cloud(flat, False, color, clock, t0, refit_check=True)

    # ------------------------------------------------------------------ internals
    def _check_intrinsics(self, shape: tuple[int, ...]) -> None:
        fx, fy, cx, cy = S.as_intrinsics(self.intrinsics)
        h, w = shape
        w_i, h_i = getattr(self.intrinsics, "width", None), getattr(self.intrinsics, "height", None)
        if w_i is not None and h_i is not None and (int(w_i), int(h_i)) != (w, h):
            raise InputError(f"intrinsics are for a {w_i}x{h_i} image but the depth frame is {w}x{h}")
        if not (-0.5 <= cx <= w - 0.5 and -0.5 <= cy <= h - 0.5):
            raise InputError(f"principal point ({cx:.1f}, {cy:.1f}) lies outside the {w}x{h} depth frame")

    @staticmethod
    def _check_color(color: Any, shape: tuple[int, int]) -> NDArray[np.uint8]:
        c = np.asarray(color)
        if c.dtype != np.uint8 or c.ndim != 3 or c.shape[2] != 3:
            raise InputError(f"color must be (H, W, 3) uint8 RGB, got {c.dtype} {c.shape}")
        if c.shape[:2] != tuple(shape):
            raise InputError(f"color image is {c.shape[1]}x{c.shape[0]} but depth is {shape[1]}x{shape[0]}")
        return c

    def _detect_full(self, z: NDArray[np.float32], color: Any, clock: _Clock, t0: float) -> Detection:
        """The report's order: convert all pixels, cut off, voxelise, fit the floor."""
        g = self._pixel_geometry(z.shape)
        got = self._frame_voxels(z, clock)
        if got is not None:
            vox, keys, _, strides = got
            if len(vox) == 0:
                return self._finish([], [], 0, "no-data", f"no valid depth within the {self.cutoff_m:g} m "
                                    "cut-off", clock, t0, {})
            clock.lap("voxel")
            return self._with_voxels(vox, keys, strides, color, clock, t0, refit_check=False)
        with np.errstate(invalid="ignore"):
            mask = (z > 0) & (z <= self.cutoff_m)
        idx = np.flatnonzero(mask)
        clock.lap("cutoff")
        if idx.size == 0:
            return self._finish([], [], 0, "no-data", f"no valid depth within the {self.cutoff_m:g} m cut-off",
                                clock, t0, {})
        vox, keys, _, strides = S.voxel_grid_image(z.ravel(), idx, *self._flat_rays(z.shape), self.voxel_m)
        clock.lap("voxel")
        return self._with_voxels(vox, keys, strides, color, clock, t0, refit_check=False)

    def _frame_voxels(self, z: NDArray[np.float32], clock: _Clock) -> tuple[Any, ...] | None:
        """The whole frame's voxel centroids by the kernel :func:`~pointloc.humans.kernels.image_voxels`
        (None: take the reference, :func:`~pointloc.humans.stages.voxel_grid_image`)."""
        if not (self.backend == "numba" and z.dtype == np.float32 and z.flags.c_contiguous):
            return None
        from .clusters import _DENSE_TABLE_MAX, _lookup_table

        g = self._pixel_geometry(z.shape)
        got = _K.image_voxels(z, g["ku"], g["kv"], self.cutoff_m, self.voxel_m,
                              _lookup_table(_DENSE_TABLE_MAX))
        if got is not None:
            clock.lap("cutoff")
        return got

    def _from_cloud(
        self, pts: NDArray[np.float32], raster: bool, color: Any, clock: _Clock, t0: float, refit_check: bool
    ) -> Detection:
        if len(pts) == 0:
            clock.lap("voxel")
            return self._finish([], [], 0, "no-data", f"no valid depth within the {self.cutoff_m:g} m cut-off",
                                clock, t0, {})
        vox, keys, _ = S.voxel_grid(pts, self.voxel_m, return_keys=True, raster_ordered=raster)
        clock.lap("voxel")
        return self._with_voxels(vox, keys, None, color, clock, t0, refit_check)

    def _with_voxels(
        self, vox: NDArray[np.float32], keys: NDArray[np.int64], strides: Any, color: Any, clock: _Clock,
        t0: float, refit_check: bool,
    ) -> Detection:
        refit = False
        if self._floor is not None and refit_check and not self.fixed_floor:
            h = S.height_above(vox, self._floor)
            fc = self.config.floor
            thr = fc.check_inlier_factor * fc.threshold_m
            inl = float(np.mean(np.abs(h) < thr))
            below = float(np.mean(h < -fc.check_below_factor * thr))
            if below > fc.refit_below or inl < fc.refit_inliers * self._floor_ref_vox:
                self._floor = None
        if self._floor is None:
            try:
                fc = self.config.floor
                floor = S.fit_floor(vox, fc.threshold_m, fc.max_angle_deg, fc.iterations, fc.min_support, fc.planes,
                                    seed=fc.seed, backend=self.backend, low_iterations=fc.low_iterations,
                                    column_m=fc.column_m)
            except DegenerateError as e:
                clock.lap("floor")
                return self._finish([], [], 0, "no-floor", str(e), clock, t0, {"voxels": vox})
            self._floor = floor
            self.refits += 1
            refit = True
            h = S.height_above(vox, floor)
            fc = self.config.floor
            self._floor_ref_vox = float(np.mean(np.abs(h) < fc.check_inlier_factor * fc.threshold_m))
            clock.lap("floor")
        if self.method == "grid" and self._z is not None:
            det = self._grid_chain(self._z, color, clock, t0)
        else:
            det = self._cluster_and_split(vox, keys, strides, color, clock, t0)
        det.floor_refit = refit
        return det

    def _grid_chain(self, z: NDArray[np.float32], color: Any, clock: _Clock, t0: float) -> Detection:
        """Our chain (:class:`~pointloc.humans.floorgrid.FloorGrid`) on a frame, floor known."""
        intr = S.as_intrinsics(self.intrinsics)
        if self.principal_point == "center":
            intr = (intr[0], intr[1], z.shape[1] / 2.0, z.shape[0] / 2.0)
        key = (z.shape, intr, tuple(self._floor.coefficients), self.backend)
        if self._fg is None or self._fg_key != key:
            self._fg = FloorGrid(z.shape, intr, self._floor, self.config, backend=self.backend)
            self._fg_key = key
        clock.t = clock.now()
        cands, nclusters, data, laps = self._fg.candidates(z, keep_debug=self.debug, now=clock.now)
        for k, v in laps.items():
            clock.times[k] = clock.times.get(k, 0.0) + v * 1e3
        clock.t = clock.now()
        people, rejected = self._classify(cands, color)
        clock.lap("classify")
        return self._finish(people, rejected, nclusters, "ok", "", clock, t0, data)

    def _classify(
        self, cands: list[tuple[NDArray[np.float32], NDArray[np.float64]]], color: Any
    ) -> tuple[list[Person], list[Person]]:
        """Candidates (points, head) -> accepted people (nearest first) and rejected ones.

        The measures of all candidates of the frame (:mod:`pointloc.humans.classify`) by the
        numba kernels (``backend="numba"``; the numpy reference where a candidate is outside
        their case) or by the numpy reference (``backend="numpy"``), then the confidences.
        """
        cands = [(pts, head) for pts, head in cands if len(pts)]
        if not cands:
            return [], []
        floor = self._floor
        n = len(cands)
        rows: list[dict[str, float]] = [{} for _ in range(n)]
        conf = np.ones(n)
        if self.classify:
            intr = self._pixel_intrinsics() if self._z_img is not None and self.intrinsics is not None else None
            fv = FrameView(self._z_img, intr, floor, self.voxel_m, self.shape_limits)
            got = C.measure_numba(cands, fv) if self.backend == "numba" else None
            if got is not None:
                keys, M, cen, fpos = got
                X = self._columns(keys, M)
                rows = [dict(zip(keys, r)) for r in M.tolist()]
            else:
                rows, cen, fpos = C.measure_numpy(cands, fv)
                X = feature_matrix(rows, self.model.inputs) if self.classifier == "model" else None
            if self.classifier == "model":
                conf = C.probabilities(self.model, X, self.backend)
            else:  # the range checks: the smallest check score
                conf = np.array([min(r[k] for k in _CHECK_KEYS if k in r) for r in rows])
            heights = [r["height_m"] for r in rows]
        else:
            cen, fpos = C._bases([p for p, _ in cands], floor)
            heights = [float(S.height_above(np.asarray(h, np.float64)[None], floor)[0]) for _, h in cands]
        if self.use_hog and color is not None and self.intrinsics is not None:
            for i, (pts, _) in enumerate(cands):
                box = hog_box(pts, self.intrinsics, color.shape[:2])
                score = hog_score(color, box) if box is not None else float("-inf")
                cc = self.config.classifier
                hog_conf = float(1.0 / (1.0 + np.exp(-(score - cc.hog_threshold) / cc.hog_softness)))
                rows[i]["hog_score"] = score
                rows[i]["check_hog"] = hog_conf
                conf[i] = 0.5 * (conf[i] + hog_conf) if self.classify else hog_conf
        people: list[Person] = []
        rejected: list[Person] = []
        for i, ((pts, head), cf) in enumerate(zip(cands, conf.tolist())):
            q = Person(position_m=cen[i], floor_position_m=fpos[i], head_m=np.asarray(head, np.float64),
                       height_m=float(heights[i]), points=int(len(pts)), confidence=float(cf), features=rows[i],
                       cloud=pts.copy() if self.keep_points else None)
            (people if q.confidence >= self.config.classifier.accept else rejected).append(q)
        people.sort(key=lambda q: float(np.linalg.norm(q.floor_position_m)))
        return people, rejected

    def _columns(self, keys: tuple[str, ...], M: NDArray[np.float64]) -> NDArray[np.float64]:
        """The model's inputs as columns of the measures ``M`` (a missing measure: -1)."""
        ck = (keys, self.model.inputs)
        if self._cols_key != ck:
            where = dict(zip(keys, range(len(keys))))  # a repeated key: its last column, as dict updates keep
            self._cols = np.array([where.get(k, len(keys)) for k in self.model.inputs], np.int64)
            self._cols_key = ck
        return np.concatenate([M, np.full((len(M), 1), -1.0)], axis=1).take(self._cols, axis=1)

    def _cluster_and_split(
        self, vox: NDArray[np.float32], keys: NDArray[np.int64], strides: Any, color: Any, clock: _Clock,
        t0: float,
    ) -> Detection:
        p = self.grid
        floor = self._floor
        h = S.height_above(vox, floor)
        keep = (h >= p.min_height_m) & (h <= p.max_height_m)
        kv, kk, kh = vox[keep], keys[keep], h[keep]
        clock.lap("height")
        labels = S.grid_clusters(kk, p.min_cluster_points, p.max_cluster_points, strides)
        nclusters = int(labels.max() + 1) if labels.size else 0
        clock.lap("cluster")
        cands: list[tuple[NDArray[np.float32], NDArray[np.float64]]] = []
        if nclusters:
            order = np.argsort(labels, kind="stable")
            ls = labels[order]
            bounds = np.searchsorted(ls, np.arange(nclusters + 1))
            for c in range(nclusters):
                members = order[bounds[c] : bounds[c + 1]]
                if kh[members].max() < p.head_min_m:
                    continue
                cp = kv[members]
                sub, heads = S.head_subclusters(
                    cp, floor, p.head_min_m, p.head_max_m, p.subcluster_width_m, p.person_radius_m, self.voxel_m
                )
                for k in range(len(heads)):
                    cands.append((cp[sub == k], heads[k]))
        clock.lap("subcluster")
        people, rejected = self._classify(cands, color)
        clock.lap("classify")
        data = {"voxels": vox, "kept": keep, "labels": labels} if self.debug else {}
        return self._finish(people, rejected, nclusters, "ok", "", clock, t0, data)

    def _pixel_intrinsics(self) -> tuple[float, float, float, float]:
        """(fx, fy, cx, cy) in pixels for the current depth frame, with the principal point the
        detector uses (the image centre when ``principal_point == "center"``); computed once per
        frame (``detect`` clears it)."""
        assert self._z_img is not None
        key = (self.intrinsics, self.principal_point, self._z_img.shape)
        cached = getattr(self, "_px_cache", None)
        if cached is not None and cached[0][0] is key[0] and cached[0][1:] == key[1:]:
            return cached[1]
        fx, fy, cx, cy = S.as_intrinsics(self.intrinsics)
        if self.principal_point == "center":
            h, w = self._z_img.shape
            cx, cy = w / 2.0, h / 2.0
        self._px_cache = (key, (fx, fy, cx, cy))
        return fx, fy, cx, cy

    def _finish(
        self, people: list[Person], rejected: list[Person], nclusters: int, status: str, message: str,
        clock: _Clock, t0: float, data: dict[str, Any],
    ) -> Detection:
        off = float(self.grid.surface_offset_m)
        if off and self.method == "grid" and self._floor is not None and (people or rejected):
            # the visible surface's foot -> where the person stands: off metres farther along
            # the floor, away from the camera's foot (-d n)
            cands = people + rejected
            n = self._floor.normal
            F = np.array([q.floor_position_m for q in cands], np.float64)
            h = F + self._floor.d * n
            r = np.sqrt(np.einsum("ij,ij->i", h, h))
            F = F + (off / np.maximum(r, 1e-9))[:, None] * h
            for q, f in zip(cands, F):
                q.floor_position_m = f
        times = dict(clock.times)
        times["total"] = (clock.now() - clock.t0) * 1e3
        return Detection(
            people=people, status=status, floor=self._floor, timing_ms=times, rejected=rejected,
            clusters=nclusters, message=message, stage_data=data if self.debug else {},
        )
