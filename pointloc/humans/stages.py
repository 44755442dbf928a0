"""The stages of the depth people-detection chain, each a function on arrays (chapter 6).

The report's chain (a RealSense D435 at 640x480, C++ and PCL) is, in order: depth to points,
a 6 m cut-off, a 5 cm voxel grid, a RANSAC floor, height filtering against the floor,
Euclidean clustering (5 cm tolerance, at least 100 points) and head-based sub-clustering.
Every stage here takes and returns plain numpy arrays, so each can be used, tested and timed
alone; :class:`pointloc.humans.PeopleDetector` chains them. The defaults are the report's
Appendix 1 values where the report gives one, and ours (marked so in :class:`Params`) where it
does not.

Conventions: camera frame x right, y down, z forward, metres; the floor is a plane
``a x + b y + c z + d = 0`` with a unit normal ``(a, b, c)`` pointing up (toward the camera's
-y), so ``n . p + d`` is a point's height above the floor and ``d`` is the camera's height.

Notebook: ``notebooks/06-human-detection.ipynb``.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray


from .config import PeopleConfig
from ..errors import DegenerateError, InputError

__all__ = [
    "Params",
    "REPORT_PARAMS",
    "as_intrinsics",
    "check_depth",
    "depth_to_points",
    "cutoff",
    "depth_edges",
    "mask_depth_edges",
    "voxel_grid",
    "voxel_keys",
    "voxel_grid_image",
    "Plane",
    "fit_floor",
    "refine_floor",
    "floor_planes",
    "height_above",
    "height_filter",
    "floor_basis",
    "euclidean_clusters",
    "grid_clusters",
    "segment_graph",
    "union_find",
    "head_subclusters",
    "head_split",
    "head_split_groups",
    "head_subclusters_bins",
    "intrinsics_from_organized",
]

#: Bits per voxel axis in the packed int64 key (indices are offset by half the range).
_KEY_BITS = 20
_KEY_HALF = 1 << (_KEY_BITS - 1)
_KEY_MASK = (1 << _KEY_BITS) - 1


@dataclass(frozen=True)
class Params:
    """The stage functions' parameters, a flat view of a
    :class:`~pointloc.humans.config.PeopleConfig` (:func:`params_of`; the settings, their units
    and the report's values are documented there).

    Attributes
    ----------
    cutoff_m : float
        Report: 6 m. Points farther than this along the optical axis (z) are dropped.
    voxel_m : float
        Report: 5 cm voxel grid (one centroid per occupied voxel).
    floor_threshold_m : float
        Ours: RANSAC inlier distance to the floor plane (report: not stated; 3 cm).
    floor_iterations : int
        Ours: RANSAC hypotheses per plane.
    floor_max_angle_deg : float
        Report: 30 degrees; only planes whose normal is within this of the camera's up (-y)
        are floor candidates.
    floor_min_support : int
        Ours: a floor candidate needs at least this many voxel centroids (about 0.4 m2 of
        floor at the 5 cm grid).
    floor_planes : int
        Ours: near-horizontal planes extracted one after the other; the lowest well-supported
        one is the floor (the largest one may be a desk or a wall).
    min_height_m, max_height_m : float
        Height filtering against the floor: voxels lower than ``min_height_m`` (the floor and
        what lies on it) or higher than ``max_height_m`` (ceiling, lamps) are dropped.
    cluster_tolerance_m : float
        Report: 5 cm Euclidean-clustering tolerance.
    min_cluster_points : int
        Report: at least 100 points (voxel centroids) per cluster.
    max_cluster_points : int
        Ours: clusters larger than this (walls, furniture runs) are not people.
    head_bin_points : int
        Report: the height profile of a cluster is taken in bins of 100 points.
    head_min_m, head_max_m : float
        Report: a head is a local height maximum between 1.3 and 2.3 m.
    subcluster_width_m : float
        Report: 30 cm wide sub-clusters (two heads are at least this far apart).
    person_radius_m : float
        Ours: cluster points farther than this (horizontally) from every head are left out of
        the sub-clusters.
    head_peak_m : float
        Ours, grid chain only (:func:`head_split_groups` ``peak_m``): a head is the highest
        point of the square window of this half-width around it (10 cm; the report's 3D chain
        keeps half the sub-cluster width, 15 cm). Depth noise smears a head along the view by
        more than 10 cm at 4 m, so a taller neighbour's head standing 35-45 cm behind reaches
        into a 15 cm window and hides the nearer head of a touching group; heads still have to
        be ``subcluster_width_m`` apart.
    """

    cutoff_m: float
    voxel_m: float
    floor_threshold_m: float
    floor_iterations: int
    floor_max_angle_deg: float
    floor_min_support: int
    floor_planes: int
    min_height_m: float
    max_height_m: float
    cluster_tolerance_m: float
    min_cluster_points: int
    max_cluster_points: int
    head_bin_points: int
    head_min_m: float
    head_max_m: float
    subcluster_width_m: float
    person_radius_m: float
    head_peak_m: float

    def to_dict(self) -> dict[str, Any]:
        """The parameters as a plain dict."""
        return asdict(self)


def params_of(config: PeopleConfig) -> Params:
    """The stage parameters of a config."""
    c, g, f = config, config.grid, config.floor
    return Params(cutoff_m=c.cutoff.max_z_m, voxel_m=c.voxel.edge_m, floor_threshold_m=f.threshold_m,
                  floor_iterations=f.iterations, floor_max_angle_deg=f.max_angle_deg, floor_min_support=f.min_support,
                  floor_planes=f.planes, min_height_m=g.min_height_m, max_height_m=g.max_height_m,
                  cluster_tolerance_m=g.cluster_tolerance_m, min_cluster_points=g.min_cluster_points,
                  max_cluster_points=g.max_cluster_points, head_bin_points=g.head_bin_points,
                  head_min_m=g.head_min_m, head_max_m=g.head_max_m, subcluster_width_m=g.subcluster_width_m,
                  person_radius_m=g.person_radius_m, head_peak_m=g.head_peak_m)


#: The report's values (and ours where it gives none): :func:`params_of` the default config.
REPORT_PARAMS = params_of(PeopleConfig())


# --------------------------------------------------------------------------------------------
# input checks
# --------------------------------------------------------------------------------------------
def as_intrinsics(intrinsics: Any) -> tuple[float, float, float, float]:
    """(fx, fy, cx, cy) from a :class:`pointloc.io.DepthIntrinsics`, a camera or a 4-sequence.

    Raises
    ------
    InputError
        When the values are not finite or a focal length is not positive.
    """
    if intrinsics is None:
        raise InputError("intrinsics are required (fx, fy, cx, cy in pixels)")
    if all(hasattr(intrinsics, k) for k in ("fx", "fy", "cx", "cy")):
        vals = [intrinsics.fx, intrinsics.fy, intrinsics.cx, intrinsics.cy]
    else:
        try:
            vals = [float(v) for v in intrinsics]
        except (TypeError, ValueError):
            raise InputError(f"intrinsics must be fx, fy, cx, cy, got {intrinsics!r}") from None
        if len(vals) != 4:
            raise InputError(f"intrinsics must be 4 numbers fx, fy, cx, cy, got {len(vals)}")
    fx, fy, cx, cy = (float(v) for v in vals)
    if not (math.isfinite(fx) and math.isfinite(fy) and math.isfinite(cx) and math.isfinite(cy)) or fx <= 0 or fy <= 0:
        raise InputError(f"intrinsics need finite fx, fy > 0, got fx={fx} fy={fy} cx={cx} cy={cy}")
    return fx, fy, cx, cy


def check_depth(
    depth: ArrayLike, intrinsics: Any = None, depth_scale: float | None = None
) -> NDArray[np.float32]:
    """Validate a depth frame and return it as float32 metres, NaN where unknown.

    Parameters
    ----------
    depth : (H, W) uint16 or float array
        Raw sensor units (uint16, needs ``depth_scale``; 0 = unknown) or metres (float; 0, NaN
        and negative values are unknown).
    intrinsics : optional
        When given, checked against the frame: the principal point must lie inside the image
        and, for a :class:`~pointloc.io.DepthIntrinsics`, its size must match the frame.
    depth_scale : float, optional
        Metres per unit of a uint16 frame.

    Raises
    ------
    InputError
        Wrong dimensionality, dtype, an empty frame, or intrinsics that do not fit the frame.
    """
    d = np.asarray(depth)
    if d.ndim != 2 or d.size == 0:
        raise InputError(f"depth must be a non-empty (H, W) array, got shape {d.shape}")
    if d.dtype == np.uint16:
        if depth_scale is None:
            raise InputError("a uint16 depth frame needs depth_scale (metres per unit)")
        if not np.isfinite(depth_scale) or depth_scale <= 0:
            raise InputError(f"depth_scale must be > 0, got {depth_scale}")
        out = d.astype(np.float32) * np.float32(depth_scale)
        out[d == 0] = np.nan
    elif d.dtype.kind == "f":
        out = d.astype(np.float32, copy=True)
        with np.errstate(invalid="ignore"):
            out[~(out > 0) | ~np.isfinite(out)] = np.nan
    else:
        raise InputError(
            f"depth must be uint16 (sensor units) or float (metres), got dtype {d.dtype}"
        )
    if intrinsics is not None:
        fx, fy, cx, cy = as_intrinsics(intrinsics)
        h, w = d.shape
        w_i, h_i = getattr(intrinsics, "width", None), getattr(intrinsics, "height", None)
        if w_i is not None and h_i is not None and (int(w_i), int(h_i)) != (w, h):
            raise InputError(
                f"intrinsics are for a {w_i}x{h_i} image but the depth frame is {w}x{h}"
            )
        if not (-0.5 <= cx <= w - 0.5 and -0.5 <= cy <= h - 0.5):
            raise InputError(
                f"principal point ({cx:.1f}, {cy:.1f}) lies outside the {w}x{h} depth frame"
            )
    return out


# --------------------------------------------------------------------------------------------
# 1. depth to points, 2. cut-off
# --------------------------------------------------------------------------------------------
def depth_to_points(
    depth: ArrayLike,
    intrinsics: Any,
    depth_scale: float | None = None,
    principal_point: str = "camera",
    organized: bool = False,
) -> NDArray[np.float32]:
    """Back-project a depth frame to 3D points in the camera frame.

    ``X = (u - cx) z / fx``, ``Y = (v - cy) z / fy``, ``Z = z`` for pixel ``(u, v)``.

    Parameters
    ----------
    depth : (H, W) uint16 or float array
        Depth (sensor units with ``depth_scale``, or metres).
    intrinsics : DepthIntrinsics or (fx, fy, cx, cy)
        Pinhole intrinsics in pixels.
    depth_scale : float, optional
        Metres per unit for a uint16 frame (defaults to ``intrinsics.depth_scale``).
    principal_point : {"camera", "center"}
        ``"camera"`` uses the camera's real principal point; ``"center"`` the report's
        variant, the image centre ``(W / 2, H / 2)``.
    organized : bool
        False: (N, 3) of the valid pixels in raster order; True: (H, W, 3) with NaN rows for
        unknown depth.

    Returns
    -------
    (N, 3) or (H, W, 3) float32
        Points in metres.
    """
    if depth_scale is None:
        depth_scale = getattr(intrinsics, "depth_scale", None)
    d = np.asarray(depth)
    if organized and d.dtype == np.float32 and d.ndim == 2 and d.size:
        # one pass over the pixels (numba kernel): unknown depths become NaN rows on the fly
        from . import kernels

        fx, fy, cx, cy = as_intrinsics(intrinsics)
        h, w = d.shape
        if principal_point == "center":
            cx, cy = w / 2.0, h / 2.0
        elif principal_point != "camera":
            raise InputError(f"principal_point must be 'camera' or 'center', got {principal_point!r}")
        rays = _ray_tables(h, w, fx, fy, cx, cy)
        out = np.empty((h, w, 3), np.float32)
        kernels.organized_points(np.ascontiguousarray(d), rays["ku"][0], rays["kv"][:, 0], out)
        return out
    if d.dtype == np.float32 and d.ndim == 2 and d.size:
        # metres already: only 0, negative and infinite depths need turning into NaN
        bad = (d <= 0) | (d == np.inf)
        if bad.any():
            d = d.copy()
            d[bad] = np.nan
        z = d
    else:
        z = check_depth(d, None, depth_scale)
    fx, fy, cx, cy = as_intrinsics(intrinsics)
    h, w = z.shape
    if principal_point == "center":
        cx, cy = w / 2.0, h / 2.0
    elif principal_point != "camera":
        raise InputError(f"principal_point must be 'camera' or 'center', got {principal_point!r}")
    rays = _ray_tables(h, w, fx, fy, cx, cy)
    if organized:
        import cv2

        z = np.ascontiguousarray(z)
        return cv2.merge((cv2.multiply(z, rays["ku"]), cv2.multiply(z, rays["kv"]), z))
    zf = z.ravel()
    idx = np.flatnonzero(np.isfinite(zf))  # NaN is the only unknown left
    zz = zf.take(idx)
    k = rays["kuv"].take(idx).view(np.float32).reshape(-1, 2)
    out = np.empty((idx.size, 3), np.float32)
    np.multiply(zz, k[:, 0], out=out[:, 0])
    np.multiply(zz, k[:, 1], out=out[:, 1])
    out[:, 2] = zz
    return out


_RAYS: dict[tuple[int, int, float, float, float, float], dict[str, NDArray[np.float32]]] = {}


def _ray_tables(h: int, w: int, fx: float, fy: float, cx: float, cy: float) -> dict[str, NDArray[Any]]:
    """Per-pixel ray slopes ``(u - cx) / fx`` and ``(v - cy) / fy`` (float32), cached.

    ``ku`` and ``kv`` are (H, W) images; ``kuv`` holds both per pixel as one complex64 (the
    pair gathered by a single ``take``).
    """
    key = (h, w, fx, fy, cx, cy)
    t = _RAYS.get(key)
    if t is None:
        ku = ((np.arange(w, dtype=np.float64) - cx) / fx).astype(np.float32)
        kv = ((np.arange(h, dtype=np.float64) - cy) / fy).astype(np.float32)
        pair = np.empty((h, w, 2), np.float32)
        pair[..., 0] = ku[None, :]
        pair[..., 1] = kv[:, None]
        t = {"ku": np.ascontiguousarray(pair[..., 0]), "kv": np.ascontiguousarray(pair[..., 1]),
             "kuv": pair.view(np.complex64).reshape(-1)}
        if len(_RAYS) >= 8:
            _RAYS.clear()
        _RAYS[key] = t
    return t


def _as_cloud(points: ArrayLike, name: str = "points") -> NDArray[np.float32]:
    p = np.asarray(points)
    if p.ndim == 3 and p.shape[-1] == 3:
        p = p.reshape(-1, 3)
    if p.ndim != 2 or p.shape[1] != 3:
        raise InputError(f"{name} must be (N, 3) or (H, W, 3), got shape {p.shape}")
    if p.dtype.kind != "f":
        raise InputError(f"{name} must be floating point metres, got dtype {p.dtype}")
    p = p.astype(np.float32, copy=False)
    ok = _finite_rows(p)
    return p if ok.all() else p[ok]


def _finite_rows(p: NDArray[np.floating]) -> NDArray[np.bool_]:
    """Rows (N,) of ``p`` (N, 3) whose three coordinates are finite (three column tests: much
    faster than ``np.isfinite(p).all(axis=1)``)."""
    return np.isfinite(p[:, 0]) & np.isfinite(p[:, 1]) & np.isfinite(p[:, 2])


def _cloud64(points: ArrayLike) -> NDArray[np.float64]:
    """``points`` as a C-contiguous float64 (N, 3) cloud without its non-finite rows (the floor
    fit's input; float64 (N, 3) input is used as it is, anything else through :func:`_as_cloud`)."""
    p = np.asarray(points)
    if p.dtype == np.float64 and p.ndim == 2 and p.shape[1] == 3:
        ok = _finite_rows(p)
        return np.ascontiguousarray(p if ok.all() else p[ok])
    return np.ascontiguousarray(_as_cloud(p), np.float64)


def depth_edges(depth: ArrayLike, ratio: float) -> NDArray[np.bool_]:
    """Pixels on a depth step: the valid depths of their 3x3 neighbourhood span more than ``ratio`` of theirs.

    Ours (the report has no such stage). Where a near surface ends in front of a far one the
    sensor mixes the two: the pixels along the step get depths in between ("flying pixels")
    that join a person to the person or wall behind in 3D, so the Euclidean clustering puts
    both in one cluster and the head split cuts it at the half-way line between the heads. A
    pixel whose neighbourhood spans more than ``ratio`` of its depth is on such a step (the
    detector's 9 %, :attr:`CutoffConfig.edge_ratio <pointloc.humans.config.CutoffConfig>`, is
    36 cm at 4 m: a person standing right behind another is about 40 cm farther; in studio
    D435 frames 1 to 3 % of the pixels at 4-6 m, outlines included, span more than 6 %).

    Parameters
    ----------
    depth : (H, W) float array
        Depth, metres; NaN, inf, 0 and negative values are unknown.
    ratio : float
        Largest spread (max - min) of the valid depths in a pixel's 3x3 neighbourhood (itself
        included; neighbours outside the image do not count), as a fraction of its depth.

    Returns
    -------
    (H, W) bool
        True at valid pixels on a step. Computed in float32:
        ``(max - min) > float32(ratio) * z``.
    """
    z = np.asarray(depth, np.float32)
    if z.ndim != 2:
        raise InputError(f"depth must be an (H, W) array, got shape {z.shape}")
    with np.errstate(invalid="ignore"):
        valid = (z > 0) & (z < np.inf)
    hi = np.where(valid, z, np.float32(-np.inf))
    lo = np.where(valid, z, np.float32(np.inf))
    # the 3x3 max / min over a border of "no depth"
    from scipy.ndimage import maximum_filter, minimum_filter

    hi = maximum_filter(hi, size=3, mode="constant", cval=-np.inf)
    lo = minimum_filter(lo, size=3, mode="constant", cval=np.inf)
    with np.errstate(invalid="ignore"):
        return valid & ((hi - lo) > np.float32(ratio) * z)


def mask_depth_edges(depth: ArrayLike, ratio: float) -> NDArray[np.float32]:
    """A float32 copy of ``depth`` with the :func:`depth_edges` pixels set to NaN (unknown)."""
    z = np.array(depth, np.float32)
    z[depth_edges(z, ratio)] = np.nan
    return z


def cutoff(points: ArrayLike, max_z_m: float = REPORT_PARAMS.cutoff_m, min_z_m: float = 0.0) -> NDArray[np.float32]:
    """Keep points with ``min_z_m < z <= max_z_m`` (the report's 6 m pass-through).

    Parameters
    ----------
    points : (N, 3) or (H, W, 3) float array
        Camera-frame points, metres; non-finite rows are dropped.
    max_z_m, min_z_m : float
        Depth limits along the optical axis, metres.

    Returns
    -------
    (M, 3) float32
    """
    p = _as_cloud(points)
    keep = (p[:, 2] > min_z_m) & (p[:, 2] <= max_z_m)
    return p[keep]


# --------------------------------------------------------------------------------------------
# 3. voxel grid
# --------------------------------------------------------------------------------------------
def voxel_keys(points: NDArray[np.floating], voxel_m: float) -> NDArray[np.int64]:
    """Packed int64 keys of the voxels holding ``points``, (N,), ordered as (ix, iy, iz).

    Each axis index ``floor(coord / voxel_m)`` is offset by 2**19 and packed in 20 bits, so the
    key of the voxel ``(ix + dx, iy + dy, iz + dz)`` is ``key + dx 2**40 + dy 2**20 + dz``
    (indices stay within +-2**19 voxels, i.e. +-26 km at 5 cm).
    """
    # float32 arithmetic, as in voxel_grid_image, so both assign boundary points alike
    q = np.floor(np.asarray(points, dtype=np.float32) * np.float32(1.0 / voxel_m)).astype(np.int64) + _KEY_HALF
    if q.size and (q.min() < 0 or q.max() > _KEY_MASK):
        raise InputError("points are too far from the camera for the voxel grid")
    return (q[:, 0] << (2 * _KEY_BITS)) | (q[:, 1] << _KEY_BITS) | q[:, 2]


def _keys_to_index(keys: NDArray[np.int64]) -> NDArray[np.int64]:
    out = np.empty((keys.size, 3), np.int64)
    out[:, 0] = (keys >> (2 * _KEY_BITS)) & _KEY_MASK
    out[:, 1] = (keys >> _KEY_BITS) & _KEY_MASK
    out[:, 2] = keys & _KEY_MASK
    return out - _KEY_HALF


def _group_sums(
    keys: NDArray[np.int64], xyz: NDArray[np.float32], weights: NDArray[np.int64] | None = None
) -> tuple[NDArray[np.int64], NDArray[np.float64], NDArray[np.int64]]:
    """Sum rows of ``xyz`` (and weights) per key; returns sorted unique keys, sums, counts."""
    if keys.size == 0:
        return keys, np.zeros((0, 3)), np.zeros(0, np.int64)
    order = np.argsort(keys, kind="quicksort")
    ks = keys[order]
    starts = np.flatnonzero(np.r_[True, ks[1:] != ks[:-1]])
    sums = np.add.reduceat(xyz[order].astype(np.float64, copy=False), starts, axis=0)
    if weights is None:
        counts = np.diff(np.r_[starts, ks.size])
    else:
        counts = np.add.reduceat(weights[order], starts)
    return ks[starts], sums, counts


def voxel_grid(
    points: ArrayLike,
    voxel_m: float = REPORT_PARAMS.voxel_m,
    return_keys: bool = False,
    raster_ordered: bool = False,
) -> Any:
    """Down-sample to one centroid per occupied voxel (PCL's VoxelGrid).

    Parameters
    ----------
    points : (N, 3) float array
        Metres; non-finite rows are dropped.
    voxel_m : float
        Voxel edge, metres (report: 5 cm).
    return_keys : bool
        Also return the voxel keys (sorted, see :func:`voxel_keys`) and point counts.
    raster_ordered : bool
        The points come from an image in raster order (as :func:`depth_to_points` returns
        them): runs of consecutive points in one voxel are summed first, which gives the same
        centroids with far less sorting.

    Returns
    -------
    centroids : (M, 3) float32
        Voxel centroids sorted by key.
    keys : (M,) int64, counts : (M,) int64
        Only with ``return_keys``.
    """
    if not np.isfinite(voxel_m) or voxel_m <= 0:
        raise InputError(f"voxel_m must be > 0, got {voxel_m}")
    p = _as_cloud(points)
    keys = voxel_keys(p, voxel_m)
    if raster_ordered and keys.size:
        starts = np.flatnonzero(np.r_[True, keys[1:] != keys[:-1]])
        run_sums = np.add.reduceat(p.astype(np.float64), starts, axis=0)
        run_counts = np.diff(np.r_[starts, keys.size])
        ukeys, sums, counts = _group_sums(keys[starts], run_sums, run_counts)
    else:
        ukeys, sums, counts = _group_sums(keys, p)
    cent = (sums / np.maximum(counts, 1)[:, None]).astype(np.float32)
    if return_keys:
        return cent, ukeys, counts
    return cent


# --------------------------------------------------------------------------------------------
# 4. floor by RANSAC, 5. height filtering
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Plane:
    """A plane ``n . p + d = 0`` with unit normal ``n`` pointing up (toward the camera's -y).

    Attributes
    ----------
    coefficients : (4,) float64
        ``[a, b, c, d]``; ``d`` is the camera's height above the plane, metres.
    inliers : int
        Points within the RANSAC threshold when it was fitted.
    angle_deg : float
        Angle between the normal and the camera's up axis (-y), degrees.
    rms_m : float
        RMS distance of the inliers to the plane, metres.
    below_fraction : float
        Fraction of the fitted points lying clearly below the plane (a real floor has none).
    below : int
        Number of those points.
    """

    coefficients: NDArray[np.float64]
    inliers: int = 0
    angle_deg: float = 0.0
    rms_m: float = 0.0
    below_fraction: float = 0.0
    below: int = 0

    @property
    def normal(self) -> NDArray[np.float64]:
        """Unit normal (3,), pointing up."""
        return np.asarray(self.coefficients[:3], dtype=np.float64)

    @property
    def d(self) -> float:
        """Offset: the camera's height above the plane, metres."""
        return float(self.coefficients[3])

    def height(self, points: ArrayLike) -> NDArray[np.float64]:
        """Signed heights (N,) of ``points`` (N, 3) above the plane, metres."""
        return height_above(points, self.coefficients)

    def to_list(self) -> list[float]:
        """``[a, b, c, d]`` as floats (JSON-ready)."""
        return [float(v) for v in self.coefficients]

    @classmethod
    def from_coefficients(cls, coeffs: ArrayLike) -> "Plane":
        """A plane from ``[a, b, c, d]``; the normal is normalised and turned to point up.

        Raises
        ------
        InputError
            When there are not 4 finite numbers or the normal is zero.
        """
        c = np.asarray(coeffs, dtype=np.float64).ravel()
        if c.size != 4 or not np.isfinite(c).all():
            raise InputError(f"a plane needs 4 finite numbers a, b, c, d, got {coeffs!r}")
        norm = np.linalg.norm(c[:3])
        if norm < 1e-12:
            raise InputError(f"plane normal (a, b, c) must be non-zero, got {coeffs!r}")
        c = c / norm
        if c[1] > 0:  # point the normal toward the camera's -y (up)
            c = -c
        angle = float(np.degrees(np.arccos(np.clip(-c[1], -1.0, 1.0))))
        return cls(c, angle_deg=angle)


def height_above(points: ArrayLike, plane: ArrayLike | Plane) -> NDArray[np.float64]:
    """Signed height (N,) of ``points`` (N, 3) above ``plane`` ([a, b, c, d], unit normal up)."""
    c = plane.coefficients if isinstance(plane, Plane) else np.asarray(plane, dtype=np.float64)
    p = np.asarray(points)
    return p @ c[:3] + c[3]


def _plane_from_triplets(p: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Normals (K, 3), unit, up, and offsets (K,) of planes through triplets p (K, 3, 3)."""
    n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    norm = np.linalg.norm(n, axis=1)
    good = norm > 1e-9
    n = n / np.where(good, norm, 1.0)[:, None]
    n[n[:, 1] > 0] *= -1.0
    n[~good] = 0.0
    d = -np.einsum("ij,ij->i", n, p[:, 0])
    return n, d


def _band_refit(points: NDArray[np.float64], coeffs: NDArray[np.float64], band: float,
                backend: str = "numba") -> NDArray[np.float64] | None:
    """Least-squares plane (4,), normal up, through the ``points`` (N, 3) within ``band`` of
    the plane ``coeffs``; None when fewer than three are.

    The normal is the least eigenvector of the points' 3x3 scatter matrix (the last right
    singular vector of the centred points), the scatter from the kernel
    :func:`~pointloc.humans.kernels.band_scatter` or from numpy (its reference).
    """
    if backend == "numba":
        from .kernels import band_scatter

        n_in, c, sc = band_scatter(np.ascontiguousarray(points), np.ascontiguousarray(coeffs), float(band))
    else:
        sel = points[np.abs(points @ coeffs[:3] + coeffs[3]) < band]
        n_in = len(sel)
        c = sel.mean(axis=0) if n_in else np.zeros(3)
        q = sel - c
        sc = q.T @ q
    if n_in < 3:
        return None
    _, vec = np.linalg.eigh(sc)
    n = vec[:, 0]
    if n[1] > 0:
        n = -n
    return np.append(n, -(n @ c))


def _lowest_per_column(points: NDArray[np.float64], column_m: float) -> NDArray[np.float64]:
    """The lowest point (largest y, camera y down) of each ``column_m`` x ``column_m`` column
    of (x, z), metres; (K, 3)."""
    cx = np.floor(points[:, 0] / column_m).astype(np.int64)
    cz = np.floor(points[:, 2] / column_m).astype(np.int64)
    col = (cx - cx.min()) * (int(cz.max() - cz.min()) + 1) + (cz - cz.min())
    low = np.full(int(col.max()) + 1, -np.inf)
    np.maximum.at(low, col, points[:, 1])
    return points[points[:, 1] == low[col]]


def floor_planes(
    points: ArrayLike,
    threshold_m: float = REPORT_PARAMS.floor_threshold_m,
    max_angle_deg: float = REPORT_PARAMS.floor_max_angle_deg,
    iterations: int = REPORT_PARAMS.floor_iterations,
    min_support: int = REPORT_PARAMS.floor_min_support,
    max_planes: int = REPORT_PARAMS.floor_planes,
    seed: int | np.random.Generator | None = 0,
    score_points: int = 6000,
    backend: str = "numba",
    low_iterations: int = 0,
    column_m: float = 0.2,
) -> list[Plane]:
    """Near-horizontal planes found one after the other by RANSAC, largest first.

    Each round draws ``iterations`` random triplets (and ``low_iterations`` among the lowest
    points), keeps the planes whose normal is within
    ``max_angle_deg`` of the camera's up (-y), scores them on a random subset of the remaining
    points, refines the best on all its inliers by least squares, then removes those inliers.
    Rounds stop when the best plane has fewer than ``min_support`` inliers.

    Parameters
    ----------
    points : (N, 3) float array
        Metres (voxel centroids in the detector).
    threshold_m : float
        Inlier distance, metres.
    max_angle_deg : float
        Largest angle between a candidate's normal and -y, degrees.
    iterations : int
        Hypotheses per round.
    min_support : int
        Fewest inliers of an accepted plane.
    max_planes : int
        Most planes returned.
    seed : int or Generator
        Random source (deterministic by default).
    score_points : int
        Points used to score hypotheses (all are used to refine).
    low_iterations : int
        More hypotheses per round drawn from the lowest scoring point (largest y) of each
        ``column_m`` x ``column_m`` column of (x, z): the floor where it is a small share of the
        points (a cluttered room seen from low down), where ``iterations`` random triplets
        rarely fall on it.
    column_m : float
        Column side, metres.
    backend : {"numba", "numpy"}
        Inlier counts of the hypotheses by the kernel
        :func:`~pointloc.humans.kernels.plane_inlier_counts` or by numpy (its reference).

    Returns
    -------
    list of Plane
        Possibly empty.
    """
    p = _cloud64(points)
    fast = backend == "numba"
    if fast:
        from . import kernels as K
    rng = np.random.default_rng(seed)
    cos_max = np.cos(np.radians(max_angle_deg))
    remaining = p
    total = len(p)
    planes: list[Plane] = []
    for _ in range(max_planes):
        m = len(remaining)
        if m < max(3, min_support):
            break
        tri = rng.integers(0, m, size=(iterations, 3))
        n, d = K.triplet_planes(remaining, tri) if fast else _plane_from_triplets(remaining[tri])
        ok = -n[:, 1] >= cos_max
        if not ok.any():
            break
        n, d = n[ok], d[ok]
        sub = remaining if m <= score_points else remaining[rng.choice(m, score_points, replace=False)]
        if low_iterations > 0:
            # more hypotheses from the lowest scoring point (largest y) of each column_m column:
            # in a cluttered room the floor is a small share of the points but most of these
            lo = K.lowest_per_column(sub, column_m) if fast else _lowest_per_column(sub, column_m)
            if len(lo) >= 3:
                tri = rng.integers(0, len(lo), size=(low_iterations, 3))
                n2, d2 = K.triplet_planes(lo, tri) if fast else _plane_from_triplets(lo[tri])
                ok2 = -n2[:, 1] >= cos_max
                n, d = np.concatenate((n, n2[ok2])), np.concatenate((d, d2[ok2]))
        if fast:
            counts = K.plane_inlier_counts(np.ascontiguousarray(sub), np.ascontiguousarray(n), d, threshold_m)
        else:
            counts = (np.abs(sub @ n.T + d) < threshold_m).sum(axis=0)
        best = int(np.argmax(counts))
        coeffs = np.append(n[best], d[best])
        for _refit in range(2):
            refit = _band_refit(remaining, coeffs, threshold_m, backend)
            if refit is None:
                break
            coeffs = refit
        if fast:
            ninl, ss, _, rest = K.plane_split(remaining, coeffs, threshold_m, -3 * threshold_m, True)
        else:
            dist = remaining @ coeffs[:3] + coeffs[3]
            inl = np.abs(dist) < threshold_m
            ninl, ss, rest = int(inl.sum()), float(np.sum(dist[inl] ** 2)), remaining[~inl]
        angle = float(np.degrees(np.arccos(np.clip(-coeffs[1], -1.0, 1.0))))
        if ninl < min_support:
            break
        if angle <= max_angle_deg:
            if fast:
                nbelow = K.plane_split(p, coeffs, threshold_m, -3 * threshold_m, False)[2]
            else:
                nbelow = int(np.count_nonzero(p @ coeffs[:3] + coeffs[3] < -3 * threshold_m))
            planes.append(Plane(coeffs, inliers=ninl, angle_deg=angle, rms_m=float(np.sqrt(ss / ninl)),
                                below_fraction=nbelow / total if total else 0.0, below=nbelow))
        remaining = rest
    return planes


def fit_floor(
    points: ArrayLike,
    threshold_m: float = REPORT_PARAMS.floor_threshold_m,
    max_angle_deg: float = REPORT_PARAMS.floor_max_angle_deg,
    iterations: int = REPORT_PARAMS.floor_iterations,
    min_support: int = REPORT_PARAMS.floor_min_support,
    max_planes: int = REPORT_PARAMS.floor_planes,
    seed: int | np.random.Generator | None = 0,
    rule: str = "lowest",
    max_below_fraction: float = 0.05,
    max_below_ratio: float = 0.1,
    backend: str = "numba",
    low_iterations: int = 0,
    column_m: float = 0.2,
) -> Plane:
    """The floor: the lowest well-supported near-horizontal plane.

    The report took the largest plane within 30 degrees of horizontal, which fails when a desk
    or a wall is the largest such plane (PCL's ``office1`` frame). Here several planes are
    extracted (:func:`floor_planes`) and the one farthest below the camera (largest ``d``) is
    kept among those with at least ``min_support`` inliers; ``rule="largest"`` gives the
    report's choice.

    Parameters
    ----------
    points : (N, 3) float array
        Metres.
    rule : {"lowest", "largest"}
        Which candidate is the floor.
    max_below_fraction : float
        A "lowest" candidate may have at most this fraction of the points more than three
        thresholds below it (walls and furniture seen through a slanted plane fail this).
    max_below_ratio : float
        ... and at most this many points below it per inlier (a plane cutting through the floor
        at a small angle has the floor on one side below it). Among the candidates left, a
        plane within 5 degrees and 10 cm of a better-supported one is taken for its remnant.
    threshold_m, max_angle_deg, iterations, min_support, max_planes, seed, backend, low_iterations, column_m
        As for :func:`floor_planes`.

    Returns
    -------
    Plane

    Raises
    ------
    DegenerateError
        No near-horizontal plane has enough support (no floor in view); the message says so.
    """
    if rule not in ("lowest", "largest"):
        raise InputError(f"rule must be 'lowest' or 'largest', got {rule!r}")
    points = _cloud64(points)  # once for the planes and the refit
    planes = floor_planes(
        points, threshold_m, max_angle_deg, iterations, min_support, max_planes, seed, backend=backend,
        low_iterations=low_iterations, column_m=column_m,
    )
    if not planes:
        raise DegenerateError(
            f"no floor in view: no plane within {max_angle_deg:g} deg of horizontal has "
            f"{min_support} supporting points"
        )
    if rule == "largest":
        return max(planes, key=lambda pl: pl.inliers)
    # a floor has (almost) nothing below it; among such planes the lowest is the floor
    clean = [pl for pl in planes
             if pl.below_fraction <= max_below_fraction and pl.below <= max_below_ratio * pl.inliers]
    if not clean:
        raise DegenerateError(
            f"no floor in view: every near-horizontal plane has more than "
            f"{100 * max_below_fraction:g} % of the points below it"
        )
    # a weaker plane within a few degrees and centimetres of a stronger one is a remnant of the
    # same surface (its fringe inliers), not another floor
    kept: list[Plane] = []
    for pl in sorted(clean, key=lambda q: -q.inliers):
        if not any(float(np.degrees(np.arccos(min(1.0, abs(float(pl.normal @ k.normal)))))) < 5.0
                   and abs(pl.d - k.d) < 0.1 for k in kept):
            kept.append(pl)
    return refine_floor(points, max(kept, key=lambda pl: pl.d), threshold_m, backend=backend)


def refine_floor(
    points: ArrayLike, plane: Plane, threshold_m: float = REPORT_PARAMS.floor_threshold_m,
    bands_m: tuple[float, ...] = (0.12, 0.08, 0.05, 0.03), backend: str = "numba",
) -> Plane:
    """Least-squares re-fit of a floor on the points within shrinking bands around it.

    Depth noise grows with range (15 cm at 6 m for the D435), so RANSAC at a few centimetres
    may split one floor into two slightly tilted planes, one fitting the near floor and one the
    far floor. Re-fitting on every point within ``bands_m`` (widest first) of the chosen plane
    recovers the plane through the whole floor. ``backend`` as for :func:`floor_planes`.

    Returns
    -------
    Plane
        With inliers, rms and below counts recomputed at ``threshold_m``.
    """
    p = _cloud64(points)
    coeffs = plane.coefficients.copy()
    for band in bands_m:
        refit = _band_refit(p, coeffs, band, backend)
        if refit is None:
            break
        coeffs = refit
    if backend == "numba":
        from .kernels import plane_split

        ninl, ss, nbelow, _ = plane_split(np.ascontiguousarray(p), coeffs, threshold_m, -3 * threshold_m, False)
    else:
        dist = p @ coeffs[:3] + coeffs[3]
        inl = np.abs(dist) < threshold_m
        ninl, ss, nbelow = int(inl.sum()), float(np.sum(dist[inl] ** 2)), int(np.count_nonzero(dist < -3 * threshold_m))
    return Plane(
        coeffs,
        inliers=ninl,
        angle_deg=float(np.degrees(np.arccos(np.clip(-coeffs[1], -1.0, 1.0)))),
        rms_m=float(np.sqrt(ss / ninl)) if ninl else 0.0,
        below_fraction=nbelow / len(p) if len(p) else 0.0,
        below=nbelow,
    )


def height_filter(
    points: ArrayLike,
    floor: ArrayLike | Plane,
    min_height_m: float = REPORT_PARAMS.min_height_m,
    max_height_m: float = REPORT_PARAMS.max_height_m,
    return_mask: bool = False,
) -> Any:
    """Keep points whose height above the floor is within ``[min_height_m, max_height_m]``.

    Parameters
    ----------
    points : (N, 3) float array
        Metres.
    floor : Plane or (4,) [a, b, c, d]
        Unit normal pointing up.
    min_height_m, max_height_m : float
        Height band, metres.
    return_mask : bool
        Return the boolean mask (N,) instead of the kept points.

    Returns
    -------
    (M, 3) float32 or (N,) bool
    """
    p = np.asarray(points)
    h = height_above(p, floor)
    keep = (h >= min_height_m) & (h <= max_height_m)
    return keep if return_mask else p[keep]


def floor_basis(floor: ArrayLike | Plane) -> NDArray[np.float64]:
    """Rotation (3, 3) whose rows are the floor frame's axes in the camera frame.

    Row 0 is the camera's x projected on the floor, row 1 the floor's forward axis (the
    camera's z projected on the floor), row 2 the up normal; ``points @ B.T`` gives (right,
    forward, up) coordinates, the last one being height minus ``d``.
    """
    c = floor.coefficients if isinstance(floor, Plane) else np.asarray(floor, dtype=np.float64)
    key = tuple(float(v) for v in c[:3])
    B = _BASIS_CACHE.get(key)
    if B is None:
        n = np.asarray(key) / np.linalg.norm(key)
        ex = np.array([1.0, 0.0, 0.0]) - n[0] * n
        if np.linalg.norm(ex) < 1e-6:
            ex = np.array([0.0, 0.0, 1.0]) - n[2] * n
        ex /= np.linalg.norm(ex)
        ey = np.array([n[1] * ex[2] - n[2] * ex[1], n[2] * ex[0] - n[0] * ex[2], n[0] * ex[1] - n[1] * ex[0]])
        B = np.stack([ex, ey, n])  # forward = up x right
        B.setflags(write=False)
        if len(_BASIS_CACHE) > 64:
            _BASIS_CACHE.clear()
        _BASIS_CACHE[key] = B
    return B


_BASIS_CACHE: dict[tuple[float, ...], NDArray[np.float64]] = {}


def intrinsics_from_organized(
    points: ArrayLike, max_rms_px: float = 0.5
) -> tuple[float, float, float, float] | None:
    """Pinhole intrinsics (fx, fy, cx, cy) that produced an organised cloud, or None.

    Fits ``u = fx X / Z + cx`` and ``v = fy Y / Z + cy`` by least squares over the valid
    pixels of an (H, W, 3) cloud; None when fewer than 100 pixels are valid or the fit's RMS
    residual exceeds ``max_rms_px`` (the cloud is not a plain pinhole back-projection).
    """
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 3 or p.shape[2] != 3:
        return None
    h, w = p.shape[:2]
    v, u = np.mgrid[0:h, 0:w]
    ok = np.isfinite(p).all(axis=2) & (p[..., 2] > 1e-6)
    if ok.sum() < 100:
        return None
    sel = np.flatnonzero(ok.ravel())
    if sel.size > 20000:
        sel = sel[:: sel.size // 20000]
    X = p.reshape(-1, 3)[sel]
    uu, vv = u.ravel()[sel].astype(float), v.ravel()[sel].astype(float)
    out = []
    for coord, pix in ((X[:, 0] / X[:, 2], uu), (X[:, 1] / X[:, 2], vv)):
        A = np.stack([coord, np.ones_like(coord)], axis=1)
        sol, *_ = np.linalg.lstsq(A, pix, rcond=None)
        rms = float(np.sqrt(np.mean((A @ sol - pix) ** 2)))
        if not np.isfinite(rms) or rms > max_rms_px or sol[0] <= 0:
            return None
        out.append(sol)
    return float(out[0][0]), float(out[1][0]), float(out[0][1]), float(out[1][1])


# the clustering stages live in clusters.py (imported last: it uses the definitions above)
from .clusters import (  # noqa: E402
    _filter_sizes, _voxel_components, euclidean_clusters, grid_clusters, head_split, head_split_groups,
    head_subclusters, head_subclusters_bins, segment_graph, union_find, voxel_grid_image,
)
