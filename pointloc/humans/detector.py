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

import math

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import DegenerateError, InputError
from . import kernels as _K
from . import stages as S
from .boost import BoostedTrees, feature_matrix
from .floorgrid import FloorGrid, GridParams
from .groups import context_features
from .shape import IMAGE_PROFILE_KEYS, LEG_PROFILE_KEYS, image_profile, image_profile_batch, leg_profile, leg_profile_batch, DEFAULT_MODEL, HOG_MODEL, REPORT_MODEL, ShapeLimits, ShapeModel, percentiles, _median, hog_box, hog_score, shape_features, shape_features_batch, shape_score, shape_score_batch, shape_feature_matrix, shape_score_matrix, SCORE_CHECKS

__all__ = ["Person", "Detection", "PeopleDetector", "STAGES"]

#: Stage names of ``Detection.timing_ms``, in chain order (``edges``: the grid chain's
#: depth-step mask, :attr:`GridParams.edge_ratio <pointloc.humans.floorgrid.GridParams>`).
STAGES = ("edges", "cutoff", "convert", "voxel", "floor", "height", "cluster", "subcluster", "classify")

_SQRT3 = float(np.sqrt(3.0))
_IM_SH_W = _K.IMAGE_GROUP_COLUMNS.index("i_sh_w")
_CHECK_KEYS = tuple("check_" + k for k in SCORE_CHECKS)


def _pack(pts: list[NDArray[np.float32]]) -> tuple[NDArray[np.float32], NDArray[np.int64], NDArray[np.int64]]:
    """Candidates' points packed for the kernels: (N, 3) float32 points, each candidate's start
    and count."""
    cnt = np.array([len(p) for p in pts], np.int64)
    starts = np.zeros(len(pts), np.int64)
    np.cumsum(cnt[:-1], out=starts[1:])
    P = np.ascontiguousarray(np.concatenate(pts) if len(pts) > 1 else pts[0])
    return P, starts, cnt


def _rescale(p: float, at: float) -> float:
    """Map a probability so that ``at`` becomes 0.5 (piecewise linear, 0 and 1 fixed)."""
    if at == 0.5:
        return p
    return 0.5 * p / at if p < at else 0.5 + 0.5 * (p - at) / (1.0 - at)


@dataclass
class Person:
    """One detected person (or a rejected candidate).

    Attributes
    ----------
    position_m : (3,) float64
        Centroid of the person's points, camera frame, metres.
    floor_position_m : (3,) float64
        Where the person stands: the centroid dropped onto the floor plane, camera frame,
        metres; the grid chain moves it ``GridParams.surface_offset_m`` (6.4 cm) farther from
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
        return {
            "id": self.id,
            "position_m": [round(float(v), 4) for v in self.position_m],
            "floor_position_m": [round(float(v), 4) for v in self.floor_position_m],
            "height_m": round(float(self.height_m), 4),
            "points": int(self.points),
            "confidence": round(float(self.confidence), 4),
        }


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
            "floor": None if self.floor is None else [round(v, 6) for v in self.floor.to_list()],
            "timing_ms": {k: round(float(v), 4) for k, v in self.timing_ms.items()},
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
    params : Params
        Chain parameters (the report's values by default).
    floor : Plane or (4,), optional
        A known floor; it is then never fitted nor checked.
    classifier : {"model", "rules", "none"}
        How candidates are told from human-sized things: ``"model"`` (default) a model on the
        shape measures (``model``), ``"rules"``
        the hand-set range checks (:func:`~pointloc.humans.shape.shape_score`), ``"none"``
        every head sub-cluster is a person (the report's behaviour).
    use_hog : bool
        Also run OpenCV's HOG people detector on each candidate's box in the colour image when
        one is passed to :meth:`detect`; the confidence is then the mean of the shape and HOG
        confidences.
    hog_threshold : float
        SVM score at which the HOG confidence is 0.5.
    keep_points : bool
        Keep each person's points (``Person.cloud``).
    principal_point : {"camera", "center"}
        See :func:`stages.depth_to_points`.
    shape_limits : ShapeLimits
        Ranges of the shape checks.
    debug : bool
        Keep the intermediate arrays in ``Detection.stage_data``.
    seed : int
        RANSAC seed.
    timer : {"wall", "cpu"}
        Stage timings in wall-clock time or in this thread's CPU time (the latter is not
        inflated when other processes share the core).
    method : {"grid", "report"}
        ``"grid"`` (default): our chain on the top-down floor grid
        (:mod:`pointloc.humans.floorgrid`) once the floor is known; ``"report"``: the report's
        order (voxel grid, 3D Euclidean clustering, head sub-clustering) on voxel centroids.
        Point clouds without pixel structure always use ``"report"``.
    grid : GridParams
        Parameters of the grid chain.
    model : BoostedTrees or ShapeModel, optional
        The ``"model"`` classifier (default: the boosted trees
        :data:`~pointloc.humans.people_model.PEOPLE_MODEL` for ``method="grid"``, the first
        version's logistic :data:`~pointloc.humans.shape.REPORT_MODEL` for ``"report"``;
        :data:`~pointloc.humans.shape.DEFAULT_MODEL` is the previous grid-chain model). Hard
        gates apply to the logistic models only.
    hog_model : ShapeModel, optional
        The model used with ``use_hog`` (shape measures plus the HOG score as inputs; default
        :data:`~pointloc.humans.shape.HOG_MODEL` for ``"grid"``; for ``"report"``, or when
        None, the shape and HOG confidences are averaged).
    """

    def __init__(
        self,
        intrinsics: Any = None,
        params: S.Params = S.REPORT_PARAMS,
        floor: S.Plane | ArrayLike | None = None,
        classifier: str = "model",
        use_hog: bool = False,
        hog_threshold: float = 0.0,
        keep_points: bool = False,
        principal_point: str = "camera",
        shape_limits: ShapeLimits = ShapeLimits(),
        debug: bool = False,
        seed: int = 0,
        timer: str = "wall",
        method: str = "grid",
        grid: GridParams = GridParams(),
        model: ShapeModel | None = None,
        hog_model: ShapeModel | None = None,
    ) -> None:
        self.intrinsics = intrinsics
        if intrinsics is not None:
            S.as_intrinsics(intrinsics)
        if principal_point not in ("camera", "center"):
            raise InputError(f"principal_point must be 'camera' or 'center', got {principal_point!r}")
        self.params = params
        if classifier not in ("model", "rules", "none"):
            raise InputError(f"classifier must be 'model', 'rules' or 'none', got {classifier!r}")
        self.classifier = classifier
        self.classify = classifier != "none"
        if model is None:
            if method == "grid":
                from .boost import load_model

                model = load_model("people")
            else:
                model = REPORT_MODEL
        self.model = model
        self.hog_model = hog_model if hog_model is not None else (HOG_MODEL if method == "grid" else None)
        self.use_hog = use_hog
        self.hog_threshold = hog_threshold
        self.keep_points = keep_points
        self.principal_point = principal_point
        self.shape_limits = shape_limits
        self.debug = debug
        self.seed = seed
        if timer not in ("wall", "cpu"):
            raise InputError(f"timer must be 'wall' or 'cpu', got {timer!r}")
        self.timer = timer
        if method not in ("grid", "report"):
            raise InputError(f"method must be 'grid' or 'report', got {method!r}")
        self.method = method
        self.grid = grid
        #: Run the per-frame stages as numba kernels (:mod:`pointloc.humans.kernels`; the same
        #: results as the numpy paths, which run when this is set False).
        self.kernels = True
        self._fg: FloorGrid | None = None
        self._fg_key: Any = None
        self._edge_buf: NDArray[np.float32] | None = None  # the masked frame (grid.edge_ratio), reused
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
        self._frame_cands: tuple[list[NDArray[np.float64]], list[NDArray[np.float64]]] = ([], [])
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
            g["ku_flat"] = np.ascontiguousarray(np.broadcast_to(g["ku"][None, :], (h, w))).ravel()
            g["kv_flat"] = np.ascontiguousarray(np.broadcast_to(g["kv"][:, None], (h, w))).ravel()
            sub = (slice(4, None, 8), slice(4, None, 8))
            g["sub"] = sub
        return g

    def _bounds(self, shape: tuple[int, int]) -> tuple[NDArray[np.float32], NDArray[np.float32]]:
        """Per-pixel depth limits for the cut-off and the (widened) height band."""
        g = self._pixel_geometry(shape)
        key = (tuple(self._floor.coefficients), shape) if self._floor is not None else None
        if g.get("bounds_key") == key and "bounds" in g:
            return g["bounds"]
        a, b, c, d = self._floor.coefficients
        G = (a * g["ku"][None, :].astype(np.float64) + b * g["kv"][:, None] + c)
        p = self.params
        margin = _SQRT3 * p.voxel_m
        lo_h, hi_h = p.min_height_m - margin, p.max_height_m + margin
        with np.errstate(divide="ignore", invalid="ignore"):
            za = (lo_h - d) / G
            zb = (hi_h - d) / G
        zmin = np.where(G > 0, za, np.where(G < 0, zb, 0.0))
        zmax = np.where(G > 0, zb, np.where(G < 0, za, np.inf))
        if not (lo_h <= d <= hi_h):  # G == 0 pixels see a constant height d
            zmax = np.where(G == 0, -np.inf, zmax)
        zmin = np.maximum(zmin, 1e-6)
        zmax = np.minimum(zmax, p.cutoff_m)
        bounds = (zmin.astype(np.float32), zmax.astype(np.float32))
        g["bounds"] = bounds
        g["bounds_key"] = key
        g["G"] = G.astype(np.float32)
        return bounds

    def _floor_fit_fraction(self, depth: NDArray[np.float32]) -> tuple[float, float]:
        """(inlier fraction, below fraction) of the cached floor on a sparse pixel grid."""
        g = self._geom
        if self.kernels and depth.dtype == np.float32 and g["G"].shape == depth.shape:
            thr = 2.0 * self.params.floor_threshold_m
            return _K.floor_fit_fraction(depth, g["G"], np.float32(self._floor.d), np.float32(min(4.0, self.params.cutoff_m)),
                                         np.float32(thr), np.float32(-3.0 * thr))
        sub = g["sub"]
        z = depth[sub]
        G = g["G"][sub]
        ok = np.isfinite(z) & (z <= min(4.0, self.params.cutoff_m))
        n = int(ok.sum())
        if n == 0:
            return 0.0, 0.0
        h = z[ok] * G[ok] + np.float32(self._floor.d)
        thr = 2.0 * self.params.floor_threshold_m
        return float(np.mean(np.abs(h) < thr)), float(np.mean(h < -3.0 * thr))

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
        if self.method == "grid" and self.grid.edge_ratio > 0:
            z = self._mask_edges(z)
            clock.lap("edges")
        self._z = z
        self._px_cache = None  # pixel intrinsics, once per frame
        shape = z.shape
        refit = False
        if self._floor is not None and not self.fixed_floor:
            self._bounds(shape)
            inl, below = self._floor_fit_fraction(z)
            if below > 0.03 or inl < 0.35 * self._floor_ref_grid:
                self._floor = None
                refit = True
            clock.lap("floor")
        if self._floor is None:
            det = self._detect_full(z, color, clock, t0)
            if self._floor is not None and not self.fixed_floor:
                # reference inlier fraction on the sparse pixel grid of the per-frame check
                self._bounds(shape)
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
        vox, keys, _, strides = S.voxel_grid_image(z.ravel(), idx, g["ku_flat"], g["kv_flat"], self.params.voxel_m)
        clock.lap("voxel")
        det = self._cluster_and_split(vox, keys, strides, color, clock, t0)
        det.floor_refit = refit
        return det

    def _mask_edges(self, z: NDArray[np.float32]) -> NDArray[np.float32]:
        """The frame with its depth-step pixels unknown (``grid.edge_ratio``; the caller's array is not changed).

        With ``kernels`` one pass of :func:`pointloc.humans.kernels.mask_depth_edges` into a
        buffer kept between frames of one size; otherwise
        :func:`pointloc.humans.stages.mask_depth_edges` (the same values).
        """
        ratio = float(self.grid.edge_ratio)
        if not (self.kernels and z.dtype == np.float32 and z.flags.c_contiguous):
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
        flat = S.cutoff(flat, self.params.cutoff_m)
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
        with np.errstate(invalid="ignore"):
            mask = (z > 0) & (z <= self.params.cutoff_m)
        idx = np.flatnonzero(mask)
        clock.lap("cutoff")
        if idx.size == 0:
            return self._finish([], [], 0, "no-data", f"no valid depth within the {self.params.cutoff_m:g} m cut-off",
                                clock, t0, {})
        vox, keys, _, strides = S.voxel_grid_image(z.ravel(), idx, g["ku_flat"], g["kv_flat"], self.params.voxel_m)
        clock.lap("voxel")
        return self._with_voxels(vox, keys, strides, color, clock, t0, refit_check=False)

    def _from_cloud(
        self, pts: NDArray[np.float32], raster: bool, color: Any, clock: _Clock, t0: float, refit_check: bool
    ) -> Detection:
        p = self.params
        if len(pts) == 0:
            clock.lap("voxel")
            return self._finish([], [], 0, "no-data", f"no valid depth within the {p.cutoff_m:g} m cut-off",
                                clock, t0, {})
        vox, keys, _ = S.voxel_grid(pts, p.voxel_m, return_keys=True, raster_ordered=raster)
        clock.lap("voxel")
        return self._with_voxels(vox, keys, None, color, clock, t0, refit_check)

    def _with_voxels(
        self, vox: NDArray[np.float32], keys: NDArray[np.int64], strides: Any, color: Any, clock: _Clock,
        t0: float, refit_check: bool,
    ) -> Detection:
        p = self.params
        refit = False
        if self._floor is not None and refit_check and not self.fixed_floor:
            h = S.height_above(vox, self._floor)
            inl = float(np.mean(np.abs(h) < 2 * p.floor_threshold_m))
            below = float(np.mean(h < -6 * p.floor_threshold_m))
            if below > 0.03 or inl < 0.35 * self._floor_ref_vox:
                self._floor = None
        if self._floor is None:
            try:
                floor = S.fit_floor(
                    vox, p.floor_threshold_m, p.floor_max_angle_deg, p.floor_iterations,
                    p.floor_min_support, p.floor_planes, seed=self.seed,
                )
            except DegenerateError as e:
                clock.lap("floor")
                return self._finish([], [], 0, "no-floor", str(e), clock, t0, {"voxels": vox})
            self._floor = floor
            self.refits += 1
            refit = True
            h = S.height_above(vox, floor)
            self._floor_ref_vox = float(np.mean(np.abs(h) < 2 * p.floor_threshold_m))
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
        key = (z.shape, intr, tuple(self._floor.coefficients), self.params, self.grid, self.kernels)
        if self._fg is None or self._fg_key != key:
            self._fg = FloorGrid(z.shape, intr, self._floor, self.params, self.grid, kernels=self.kernels)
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

        Each candidate's measures are its shape features, its depth-image profiles and the
        frame's context measures (:func:`~pointloc.humans.groups.context_features`: occlusion
        of its strip, nearest other candidate), all measured for the frame's candidates at once.
        """
        people: list[Person] = []
        rejected: list[Person] = []
        batch = self._batched(color)
        cands = [(pts, head) for pts, head in cands if len(pts)]
        made: list[Person] | None = None
        if batch and self.kernels and cands:
            made = self._classify_arrays(cands)
        if made is not None:
            for person in made:
                (people if person.confidence >= 0.5 else rejected).append(person)
            people.sort(key=lambda q: float(np.linalg.norm(q.floor_position_m)))
            return people, rejected
        shapes: list[dict[str, float] | None] = [None] * len(cands)
        if self.classify and cands:
            # the shape measures of all candidates of the frame in one vectorised pass
            shapes = shape_features_batch([q[0] for q in cands], [q[1] for q in cands], self._floor,
                                          self.params.voxel_m, kernels=self.kernels)  # type: ignore[assignment]
        bases, packed = self._bases([pts for pts, _ in cands])
        images: list[dict[str, float] | None] = [None] * len(cands)
        if self.classify and cands:
            images = self._image_profiles([q[1] for q in cands], [b[1] for b in bases])  # type: ignore[assignment]
        self._frame_cands = ([q[1] for q in cands], [b[1] for b in bases])
        if self.classify and cands:
            for im, cx in zip(images, self._context(*self._frame_cands)):
                im.update(cx)  # type: ignore[union-attr]
        scored: list[tuple[dict[str, float], float] | None] = [None] * len(cands)
        if self.classify and cands:
            # support checks, then the range checks of all candidates in one vectorised pass
            feats_all = []
            sup = self._supports([pts for pts, _ in cands], shapes, packed)  # type: ignore[arg-type]
            for sh, im, su in zip(shapes, images, sup):
                f = sh  # the frame's fresh shape dicts become the candidates' feature dicts
                f["support"] = su  # type: ignore[index]
                f.update(im)  # type: ignore[arg-type]
                feats_all.append(f)
            for i, (f, (conf, checks)) in enumerate(zip(feats_all, shape_score_batch(feats_all, self.shape_limits))):
                f.update(zip(["check_" + k for k in checks], checks.values()))
                scored[i] = (f, conf)
        made = [self._make_person(pts, head, color, sh, im, base, sc)
                for (pts, head), sh, im, base, sc in zip(cands, shapes, images, bases, scored)]
        if batch and made:
            # the boosted trees score all candidates of the frame in one call
            m = self.model
            X = feature_matrix([q.features for q in made], m.inputs)
            z = np.clip(m.decision(X, kernels=self.kernels), -50.0, 50.0)
            # element-wise, the same values as one candidate at a time
            for q, pz in zip(made, (1.0 / (1.0 + np.exp(-z))).tolist()):
                q.confidence = _rescale(pz, m.threshold_p)
        for person in made:
            (people if person.confidence >= 0.5 else rejected).append(person)
        people.sort(key=lambda q: float(np.linalg.norm(q.floor_position_m)))
        return people, rejected

    def _classify_arrays(self, cands: list[tuple[NDArray[np.float32], NDArray[np.float64]]]) -> list[Person] | None:
        """The batched boosted-trees path of :meth:`_classify` (``kernels``) on arrays: the same
        measures, checks and confidences, held as one (candidates, measures) array from which
        the model's inputs are columns and each candidate's ``features`` dict is built once.

        Returns the candidates as :class:`Person` (in order), or None when a candidate falls
        outside the array path (the caller then runs the dict path, the same values).
        """
        # the depth-image profiles and support checks need the frame and its pixel geometry (a
        # given floor that was never checked has none: the dict path's _support skips them)
        z = self._z_img
        if z is None or self.intrinsics is None or "ku" not in self._geom or z.dtype != np.float32 or z.ndim != 2:
            return None
        pts = [q[0] for q in cands]
        if not all(p.dtype == np.float32 and p.ndim == 2 and p.shape[1] == 3 for p in pts):
            return None
        floor = self._floor
        heads = [q[1] for q in cands]
        G = len(cands)
        shp = shape_feature_matrix(pts, heads, floor, self.params.voxel_m)
        if shp is None:
            return None
        skeys, SM = shp
        P, starts, cnt = _pack(pts)
        C = _K.centroids32(P, starts, cnt)
        cf = floor.coefficients
        Fp = C - (C @ cf[:3] + cf[3])[:, None] * floor.normal
        H = np.array(heads, np.float64).reshape(G, 3)
        fpos = list(Fp)
        fx, fy, cx, cy = self._pixel_intrinsics()
        lim = self.shape_limits
        sz = lim.sigma_z(H[:, 2])  # the depth noise at each head's z
        up = floor.normal
        ks = np.arange(0.0, 0.6 + 1e-9, 0.02)
        kl = np.arange(0.3, 0.9 + 1e-9, 0.05)
        IM, done = _K.image_profile_groups(z, float(fx), float(fy), float(cx), float(cy), H, up, sz, ks, 0.3)
        if not done.all():
            return None
        LG, done = _K.leg_profile_groups(z, float(fx), float(fy), float(cx), float(cy), Fp, up, sz,
                                         np.ascontiguousarray(IM[:, _IM_SH_W]), kl, 0.35, 0.3)
        if not done.all():
            return None
        if all(isinstance(h, np.ndarray) and h.ndim == 1 and h.dtype == np.float64 for h in heads):
            rh = np.sqrt(np.einsum("ij,ij->i", H, H))
            ctx = context_features(z, (fx, fy, cx, cy), floor, heads, fpos,
                                   lim.sigma_z(rh), kernels=True)
        else:
            ctx = self._context(heads, fpos)
        ckeys = tuple(ctx[0])
        if any(tuple(d) != ckeys for d in ctx):
            return None
        CX = np.array([list(d.values()) for d in ctx], np.float64).reshape(G, len(ckeys))
        # support checks of the candidates that do not reach the floor
        low = SM[:, skeys.index("low_m")]
        need = np.flatnonzero(low > lim.support_height_m)
        sup = np.ones(G)
        if need.size:
            got = _K.support_checks(P, starts, cnt, need.astype(np.int64), z, fx, fy, cx, cy, float(lim.occluder_gap_m))
            if (got < 0.0).any():
                return None
            sup[need] = got
        keys = skeys + ("support",) + _K.IMAGE_GROUP_COLUMNS + _K.LEG_GROUP_COLUMNS + ckeys
        M = np.concatenate([SM, sup[:, None], IM, LG, CX], axis=1)
        where = dict(zip(keys, range(len(keys))))  # a repeated key: its last column, as dict updates keep
        checks, _ = shape_score_matrix(M, where, lim)
        keys = keys + _CHECK_KEYS
        M = np.concatenate([M, checks], axis=1)
        where = dict(zip(keys, range(len(keys))))
        m = self.model
        ck = (keys, m.inputs)
        if self._cols_key != ck:  # the model's inputs as columns of M (-1: a missing measure)
            self._cols = np.array([where.get(k, len(keys)) for k in m.inputs], np.int64)
            self._cols_key = ck
        X = np.concatenate([M, np.full((G, 1), -1.0)], axis=1).take(self._cols, axis=1)
        X[~np.isfinite(X)] = -1.0
        zd = np.clip(m.decision(X, kernels=True), -50.0, 50.0)
        pz = 1.0 / (1.0 + np.exp(-zd))
        at = m.threshold_p
        if at == 0.5:
            conf = pz
        else:
            with np.errstate(divide="ignore", invalid="ignore"):
                conf = np.where(pz < at, 0.5 * pz / at, 0.5 + 0.5 * (pz - at) / (1.0 - at))
        rows = M.tolist()
        hi = where["height_m"]
        out = []
        for i, ((p, head), row, cf) in enumerate(zip(cands, rows, conf.tolist())):
            feats = dict(zip(keys, row))
            out.append(Person(position_m=C[i], floor_position_m=Fp[i], head_m=np.asarray(head, np.float64),
                              height_m=float(row[hi]), points=int(len(p)), confidence=float(cf), features=feats,
                              cloud=p.copy() if self.keep_points else None))
        self._frame_cands = (heads, fpos)
        return out

    def _cluster_and_split(
        self, vox: NDArray[np.float32], keys: NDArray[np.int64], strides: Any, color: Any, clock: _Clock,
        t0: float,
    ) -> Detection:
        p = self.params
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
                    cp, floor, p.head_min_m, p.head_max_m, p.subcluster_width_m, p.person_radius_m, p.voxel_m
                )
                for k in range(len(heads)):
                    cands.append((cp[sub == k], heads[k]))
        clock.lap("subcluster")
        people, rejected = self._classify(cands, color)
        clock.lap("classify")
        data = {"voxels": vox, "kept": keep, "labels": labels} if self.debug else {}
        return self._finish(people, rejected, nclusters, "ok", "", clock, t0, data)

    def _batched(self, color: Any) -> bool:
        """The confidences come from one batched call of the boosted trees (no HOG input)."""
        return (self.classifier == "model" and isinstance(self.model, BoostedTrees)
                and not (self.use_hog and color is not None and self.intrinsics is not None))

    def _bases(self, pts: list[NDArray[np.float32]]) -> tuple[
            list[tuple[NDArray[np.float64], NDArray[np.float64]]], tuple[Any, ...] | None]:
        """:meth:`_base` of a frame's candidates (the same values; the centroids by
        :func:`pointloc.humans.kernels.centroids32` when ``kernels``), and the candidates' points
        packed for the kernels ((N, 3) float32, starts, counts; None without kernels)."""
        if not (self.kernels and pts and all(p.dtype == np.float32 and p.ndim == 2 and p.shape[1] == 3 for p in pts)):
            return [self._base(p) for p in pts], None
        floor = self._floor
        P, starts, cnt = _pack(pts)
        C = _K.centroids32(P, starts, cnt)
        # one (1, 3) product per centroid, as _base takes it (a stacked product rounds differently)
        cf = floor.coefficients
        c3, c4 = cf[:3], cf[3]
        hc = np.array([(c[None] @ c3 + c4)[0] for c in C])  # height_above's product
        F = C - hc[:, None] * floor.normal
        return list(zip(C, F)), (P, starts, cnt)

    def _supports(self, pts: list[NDArray[np.float32]], shapes: list[dict[str, float]],
                  packed: tuple[Any, ...] | None) -> list[float]:
        """:meth:`_support` of a frame's candidates (the same values): the image checks of the
        candidates that do not reach the floor in one :func:`pointloc.humans.kernels.support_checks`
        call when ``packed`` (from :meth:`_bases`) is given."""
        lim = self.shape_limits
        need = [i for i, sh in enumerate(shapes) if sh.get("low_m", 0.0) > lim.support_height_m]
        out = [1.0] * len(pts)
        if not need:
            return out
        z = self._z_img
        if packed is None or z is None or "ku" not in self._geom or z.dtype != np.float32:
            for i in need:
                out[i] = self._support(pts[i], shapes[i])
            return out
        fx, fy, cx, cy = self._pixel_intrinsics()
        P, starts, cnt = packed
        got = _K.support_checks(P, starts, cnt, np.array(need, np.int64), z, fx, fy, cx, cy,
                                float(lim.occluder_gap_m)).tolist()
        for i, g in zip(need, got):
            out[i] = g if g >= 0.0 else self._support(pts[i], shapes[i])
        return out

    def _base(self, pts: NDArray[np.float32]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """A candidate's centroid (3,) and the centroid dropped onto the floor (3,), metres."""
        floor = self._floor
        c = pts.mean(axis=0, dtype=np.float64)
        hc = float(S.height_above(c[None], floor)[0])
        return c, c - hc * floor.normal

    def _make_person(self, pts: NDArray[np.float32], head: NDArray[np.float64], color: Any,
                     shape: dict[str, float] | None = None, image: dict[str, float] | None = None,
                     base: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None,
                     scored: tuple[dict[str, float], float] | None = None) -> Person:
        """One candidate -> a :class:`Person` with its measures and confidence.

        ``shape``, ``image`` and ``base`` are the candidate's
        :func:`~pointloc.humans.shape.shape_features`, depth-image profiles
        (:meth:`_image_profile`) and :meth:`_base` when already computed for the whole frame
        (:meth:`_classify`); they are measured here otherwise. ``scored``: the candidate's
        measures with its support and check scores already added, and its
        :func:`~pointloc.humans.shape.shape_score` confidence (:meth:`_classify` scores the
        frame's candidates at once).
        """
        floor = self._floor
        c, fpos = base if base is not None else self._base(pts)
        # the shape measures' height_m is this same product (shape_features / shape_features_batch)
        height = (float(shape["height_m"]) if shape is not None and shape.get("points", 0.0) > 0
                  else float(S.height_above(head[None], floor)[0]))
        conf = 1.0
        gated = False
        feats: dict[str, float] = {}
        if self.classify and scored is not None:
            feats, conf = scored
        elif self.classify:
            feats = dict(shape) if shape is not None else shape_features(pts, floor, head, self.params.voxel_m)
            feats["support"] = self._support(pts, feats)
            if image is None:
                image = self._image_profile(head, fpos, feats)
                # the neighbours are the other candidates of the frame being classified
                hs, bs = self._frame_cands
                others = [i for i, hd in enumerate(hs) if not np.array_equal(hd, head)]
                image.update(self._context([head] + [hs[i] for i in others], [fpos] + [bs[i] for i in others])[0])
            feats.update(image)
            conf, checks = shape_score(feats, self.shape_limits)
            feats.update({f"check_{k}": v for k, v in checks.items()})
        if self.classify:
            if self._batched(color):
                conf = 0.0  # set by _classify, for all candidates at once
            elif self.classifier == "model":
                conf = self.model.probability(feats, self.shape_limits)
                if isinstance(self.model, BoostedTrees):
                    # the trees were trained on every candidate, gates and all: no hard gates;
                    # their acceptance probability maps to the detector's 0.5
                    conf = _rescale(conf, self.model.threshold_p)
                # hard gates of the logistic models: shapes no person has (floating, head wider than shoulders, a pole,
                # a wide flat top, a flat top no narrower than the shoulders)
                lim = self.shape_limits
                if not isinstance(self.model, BoostedTrees) and (feats["support"] < 0.5 or feats["head_ratio"] > lim.gate_head_ratio
                        or feats["width_m"] < lim.gate_width_m
                        or (feats["head_width_m"] > lim.gate_head_width_m and feats["head_ratio"] > 0.7)
                        or (feats["top_ratio"] >= lim.gate_top_ratio and feats["head_ratio"] >= 1.0)):
                    conf = min(conf, 0.25)
                    gated = True
        if self.use_hog and color is not None and self.intrinsics is not None:
            box = hog_box(pts, self.intrinsics, color.shape[:2])
            score = hog_score(color, box) if box is not None else float("-inf")
            hog_conf = float(1.0 / (1.0 + np.exp(-(score - self.hog_threshold) / 0.5)))
            feats["hog_score"] = score
            feats["check_hog"] = hog_conf
            if self.classifier == "model" and self.hog_model is not None:
                # the model trained with the HOG score as one more input
                conf = self.hog_model.probability(feats, self.shape_limits)
                if gated:
                    conf = min(conf, 0.25)
            else:
                conf = 0.5 * (conf + hog_conf) if self.classify else hog_conf
        return Person(
            position_m=c,
            floor_position_m=fpos,
            head_m=np.asarray(head, np.float64),
            height_m=height,
            points=int(len(pts)),
            confidence=float(conf),
            features=feats,
            cloud=pts.copy() if self.keep_points else None,
        )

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

    def _image_profile(self, head: NDArray[np.float64], base: NDArray[np.float64],
                       feats: dict[str, float]) -> dict[str, float]:
        """:func:`~pointloc.humans.shape.image_profile` and :func:`~pointloc.humans.shape.leg_profile`
        of a candidate on the depth image (-1s without one)."""
        if self._z_img is None or self.intrinsics is None:
            return {k: -1.0 for k in IMAGE_PROFILE_KEYS + LEG_PROFILE_KEYS}
        fx, fy, cx, cy = self._pixel_intrinsics()
        sz = self.shape_limits.sigma_z(float(head[2]))
        out = image_profile(self._z_img, (fx, fy, cx, cy), head, self._floor.normal, sigma_z=sz)
        out.update(leg_profile(self._z_img, (fx, fy, cx, cy), base, self._floor.normal, sigma_z=sz,
                               shoulder_w=out["i_sh_w"]))
        return out

    def _image_profiles(self, heads: list[NDArray[np.float64]],
                        bases: list[NDArray[np.float64]]) -> list[dict[str, float]]:
        """:meth:`_image_profile` of all candidates of a frame at once (the same values)."""
        if self._z_img is None or self.intrinsics is None:
            return [{k: -1.0 for k in IMAGE_PROFILE_KEYS + LEG_PROFILE_KEYS} for _ in heads]
        fx, fy, cx, cy = self._pixel_intrinsics()
        sz = [self.shape_limits.sigma_z(float(hd[2])) for hd in heads]
        up = self._floor.normal
        ims = image_profile_batch(self._z_img, (fx, fy, cx, cy), np.array(heads, np.float64), up, sz, kernels=self.kernels)
        legs = leg_profile_batch(self._z_img, (fx, fy, cx, cy), np.array(bases, np.float64), up, sz,
                                 [im["i_sh_w"] for im in ims], kernels=self.kernels)
        for im, lg in zip(ims, legs):
            im.update(lg)
        return ims

    def _context(self, heads: list[NDArray[np.float64]], bases: list[NDArray[np.float64]]) -> list[dict[str, float]]:
        """:func:`~pointloc.humans.groups.context_features` of a frame's candidates (occlusion of
        their strips on the depth image, nearest neighbours)."""
        intr = None
        if self._z_img is not None and self.intrinsics is not None:
            intr = self._pixel_intrinsics()
        # np.linalg.norm of a 1-D float64 vector is sqrt(x.dot(x)): the same value without its overhead
        sz = [self.shape_limits.sigma_z(math.sqrt(float(hd.dot(hd))) if isinstance(hd, np.ndarray) and hd.ndim == 1
                                        and hd.dtype == np.float64 else float(np.linalg.norm(hd))) for hd in heads]
        return context_features(self._z_img if intr is not None else None, intr, self._floor, heads, bases, sz,
                                kernels=self.kernels)

    def _support(self, pts: NDArray[np.float32], feats: dict[str, float]) -> float:
        """1 when the candidate stands on the floor or its lower part is hidden, else 0.

        A person's points reach down to the floor unless something in front hides the legs;
        a candidate that floats (a window, a picture, a coat on a hook) has neither. The check
        looks at the depth pixels just below the candidate's lowest image row: hidden when most
        of them are clearly nearer than the candidate.
        """
        lim = self.shape_limits
        if feats.get("low_m", 0.0) <= lim.support_height_m:
            return 1.0
        if self._z_img is None or "ku" not in self._geom:
            return 0.0
        fx, fy, cx, cy = self._pixel_intrinsics()
        z = self._z_img
        H, W = z.shape
        if self.kernels and z.dtype == np.float32:
            got = _K.support_check(np.ascontiguousarray(pts, np.float32), z, fx, fy, cx, cy, float(lim.occluder_gap_m))
            if got >= 0.0:
                return got
        p = pts[pts[:, 2] > 1e-3]
        u = fx * p[:, 0] / p[:, 2] + cx
        v = fy * p[:, 1] / p[:, 2] + cy
        zc = _median(p[:, 2])  # np.median's value
        u0, u1 = (int(round(q)) for q in percentiles(u, (25.0, 75.0)))
        v0 = int(np.ceil(v.max())) + 1
        v1 = v0 + int(np.ceil(0.3 * fy / max(zc, 0.1)))
        u0, u1 = max(0, u0), min(W, u1 + 1)
        v0, v1 = max(0, v0), min(H, v1)
        if u1 <= u0 or v1 <= v0:
            return 1.0  # the lower body is out of the image: not evidence against a person
        strip = z[v0:v1, u0:u1]
        fin = np.isfinite(strip)
        if fin.sum() < 5:
            return 1.0  # no depth there (holes, out of range): unknown, not evidence
        hidden = float(np.mean(strip[fin] < zc - lim.occluder_gap_m))
        return 1.0 if hidden >= 0.5 else 0.0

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
