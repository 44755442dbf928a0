"""Chapter 3 - the 3D line of sight on the rectified pair: the pair rectified
(:func:`stereo_view`), eye and fingertip triangulated, the ray cast into the scene's stereo depth
along its 2D line (:func:`cast_ray`) to the first surface it meets.

Part of :mod:`pointloc.los`; notebook ``notebooks/03-line-of-sight.ipynb``.
Pixels are (u, v) floats; 3D points are metres in the (rectified) left camera frame.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import cv2
import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..features import as_rgb
from .lines import line_of_sight_2d, line_of_sight_3d

__all__ = ["StereoView", "RectifiedImage", "stereo_view", "ncc_at_disparities", "RayCast", "cast_ray"]

# --------------------------------------------------------------------------------------------
# Stereo geometry for the 3D line of sight (rectified pair)
# --------------------------------------------------------------------------------------------
_RECT_CACHE: dict[str, Any] = {}
_LAST_KEY: list[Any] = [None]  # (rig, its cache key), swapped as one tuple


def _index_span(item: Any, n: int) -> tuple[int, int]:
    """The range ``[lo, hi)`` of positions an index ``item`` reads on an axis of length ``n``
    (the whole axis for what it cannot bound)."""
    if isinstance(item, slice):
        lo, hi, step = item.indices(n)
        if step < 0:
            lo, hi = hi + 1, lo + 1
        return (lo, hi) if hi > lo else (0, 0)
    if isinstance(item, (int, np.integer)):
        i = int(item) % n if n else 0
        return i, i + 1
    a = np.asarray(item)
    if a.dtype.kind in "iu" and a.size:
        a = np.where(a < 0, a + n, a)
        return max(int(a.min()), 0), min(int(a.max()) + 1, n)
    if a.dtype.kind in "iu":
        return 0, 0
    return 0, n


class RectifiedImage:
    """One rectified image of a pair, warped tile by tile as it is read.

    Indexing (``im[v0:v1, u0:u1]``, integer arrays, ``im.shape``) warps the 64x64 tiles the
    index reaches and not yet warped (``cv2.remap`` of the tiles' part of the rectification
    maps: the same pixels as the whole image's warp), then reads them; ``np.asarray(im)`` warps
    the rest (OpenCV functions take ``np.asarray(im)`` or a slice, not the object itself).
    What it returns is read-only (``np.array(im)`` for a copy to write into): the skin caches
    (:func:`pointloc.skin.shared_distances`) keep a rectified image's results by identity.
    ``gray`` images are the float32 grey of their colour image's tiles.

    Parameters
    ----------
    source : (H, W, 3) uint8 raw image, or the colour :class:`RectifiedImage` of a grey one
    maps : (map1, map2) ``cv2.CV_16SC2`` rectification maps (None for a grey image)
    gray : bool
    """

    TILE = 64

    def __init__(self, source: Any, maps: tuple[NDArray[Any], NDArray[Any]] | None, gray: bool = False) -> None:
        self._src, self._maps, self._gray = source, maps, gray
        H, W = (source.shape[:2] if gray else maps[0].shape[:2])  # type: ignore[index]
        self.shape: tuple[int, ...] = (H, W) if gray else (H, W, 3)
        self.dtype = np.dtype(np.float32 if gray else np.uint8)
        self.ndim = len(self.shape)
        self._buf = np.empty(self.shape, self.dtype)
        self._ro = self._buf.view()  # what readers get: the caches keyed on this image rely on it
        self._ro.flags.writeable = False
        t = self.TILE
        self._done = np.zeros(((H + t - 1) // t, (W + t - 1) // t), bool)

    def _ensure(self, v0: int, v1: int, u0: int, u1: int) -> None:
        """Warp the missing tiles over rows ``v0:v1`` and columns ``u0:u1``."""
        if v1 <= v0 or u1 <= u0:
            return
        t = self.TILE
        H, W = self.shape[:2]
        ty0, ty1, tx0, tx1 = v0 // t, (v1 - 1) // t + 1, u0 // t, (u1 - 1) // t + 1
        if self._done[ty0:ty1, tx0:tx1].all():
            return
        for ty in range(ty0, ty1):
            row = self._done[ty, tx0:tx1]
            if row.all():
                continue
            missing = np.flatnonzero(~row) + tx0
            # runs of consecutive missing tiles, one warp each
            runs = [missing] if missing[-1] - missing[0] == len(missing) - 1 else \
                np.split(missing, np.flatnonzero(np.diff(missing) > 1) + 1)
            for run in runs:
                ya, yb, xa, xb = ty * t, min(H, ty * t + t), int(run[0]) * t, min(W, int(run[-1]) * t + t)
                if self._gray:
                    self._src._ensure(ya, yb, xa, xb)
                    self._buf[ya:yb, xa:xb] = cv2.cvtColor(self._src._buf[ya:yb, xa:xb], cv2.COLOR_RGB2GRAY)
                else:
                    m1, m2 = self._maps  # type: ignore[misc]
                    self._buf[ya:yb, xa:xb] = cv2.remap(self._src, m1[ya:yb, xa:xb], m2[ya:yb, xa:xb], cv2.INTER_LINEAR)
                self._done[ty, run] = True

    def __getitem__(self, key: Any) -> Any:
        k = key if isinstance(key, tuple) else (key,)
        if any(x is Ellipsis or x is None for x in k):
            k = ()
        H, W = self.shape[:2]
        if len(k) >= 2 and all(isinstance(x, np.ndarray) and x.dtype.kind in "iu" for x in k[:2]):
            # pixels picked by (row, column) arrays: their tiles only
            vv, uu = np.broadcast_arrays(k[0] % H, k[1] % W)
            t, nx = self.TILE, self._done.shape[1]
            need = np.zeros(self._done.size, bool)
            need[(vv // t) * nx + uu // t] = True
            for tile in np.flatnonzero(need & ~self._done.ravel()):
                ty, tx = divmod(int(tile), nx)
                self._ensure(ty * t, ty * t + 1, tx * t, tx * t + 1)
            return self._ro[key]
        v0, v1 = _index_span(k[0], H) if len(k) > 0 else (0, H)
        u0, u1 = _index_span(k[1], W) if len(k) > 1 else (0, W)
        self._ensure(v0, v1, u0, u1)
        return self._ro[key]

    def __array__(self, dtype: Any = None, copy: Any = None) -> NDArray[Any]:
        self._ensure(0, self.shape[0], 0, self.shape[1])
        if dtype is not None and np.dtype(dtype) != self.dtype:
            return self._buf.astype(dtype)
        return self._buf.copy() if copy else self._ro

    def __len__(self) -> int:
        return self.shape[0]

    def warped_fraction(self) -> float:
        """Fraction of the image's tiles warped so far (0..1)."""
        return float(self._done.mean())


@dataclass
class StereoView:
    """A rectified stereo pair and the conversions between raw and rectified pixels.

    In the rectified pair the epipolar lines are image rows, both cameras have focal ``f`` and
    principal point ``(cx, cy)``, and a left pixel ``(u, v)`` with disparity ``d`` is the point
    ``Z = f B / d``, ``X = (u - cx) Z / f``, ``Y = (v - cy) Z / f`` of the rectified left frame
    (rotated from the left camera frame by ``R1``).

    Attributes
    ----------
    rig : StereoRig
    R1, R2 : (3, 3) rotations raw-to-rectified of the left and right cameras
    f, cx, cy, baseline : float
        Rectified focal (px), principal point (px) and baseline (m).
    left, right : (H, W, 3) uint8 rectified images (:class:`RectifiedImage`: warped where read)
    gray_left, gray_right : (H, W) float32 rectified grey images (:class:`RectifiedImage`)
    """

    rig: Any
    R1: NDArray[np.float64]
    R2: NDArray[np.float64]
    f: float
    cx: float
    cy: float
    baseline: float
    left: RectifiedImage
    right: RectifiedImage
    gray_left: RectifiedImage
    gray_right: RectifiedImage
    P1: NDArray[np.float64] = field(repr=False, default_factory=lambda: np.zeros((3, 4)))
    P2: NDArray[np.float64] = field(repr=False, default_factory=lambda: np.zeros((3, 4)))

    def to_rect(self, uv: ArrayLike, side: str = "left") -> NDArray[np.float64]:
        """Raw pixels (N, 2) of one camera to rectified pixels (N, 2)."""
        cam = self.rig.left if side == "left" else self.rig.right
        R, P = (self.R1, self.P1) if side == "left" else (self.R2, self.P2)
        p = np.asarray(uv, np.float64).reshape(-1, 1, 2)
        return cv2.undistortPoints(p, cam.K, cam.dist, R=R, P=P).reshape(-1, 2)

    def from_rect(self, uv: ArrayLike, side: str = "left") -> NDArray[np.float64]:
        """Rectified pixels (N, 2) back to raw pixels (N, 2) of one camera (with distortion)."""
        cam = self.rig.left if side == "left" else self.rig.right
        R = self.R1 if side == "left" else self.R2
        p = np.asarray(uv, np.float64).reshape(-1, 2)
        rays = np.column_stack([(p[:, 0] - self.cx) / self.f, (p[:, 1] - self.cy) / self.f, np.ones(len(p))])
        return cam.project(rays @ R)  # R.T @ ray, row-wise

    def point(self, uv: ArrayLike, disparity: ArrayLike) -> NDArray[np.float64]:
        """Rectified-left-frame 3D points (N, 3) of rectified left pixels and disparities."""
        p = np.asarray(uv, np.float64).reshape(-1, 2)
        d = np.asarray(disparity, np.float64).reshape(-1)
        Z = self.f * self.baseline / np.where(d > 1e-9, d, np.nan)
        return np.column_stack([(p[:, 0] - self.cx) * Z / self.f, (p[:, 1] - self.cy) * Z / self.f, Z])

    def to_left_frame(self, X_rect: ArrayLike) -> NDArray[np.float64]:
        """Rectified-left-frame points (N, 3) to the (raw) left camera frame."""
        return np.asarray(X_rect, float).reshape(-1, 3) @ self.R1  # R1.T @ X

    def project_rect(self, X_rect: ArrayLike) -> NDArray[np.float64]:
        """Rectified-left-frame points (N, 3) to rectified left pixels (N, 2)."""
        X = np.asarray(X_rect, float).reshape(-1, 3)
        return np.column_stack([self.cx + self.f * X[:, 0] / X[:, 2], self.cy + self.f * X[:, 1] / X[:, 2]])


def stereo_view(rig: Any, left: ArrayLike, right: ArrayLike) -> StereoView:
    """Rectify a raw stereo pair (maps cached per rig; the images warped where they are read,
    :class:`RectifiedImage`, so a frame costs the regions its stages look at).

    Parameters
    ----------
    rig : StereoRig
    left, right : (H, W, 3) uint8 RGB raw images of the rig's size

    Returns
    -------
    StereoView
    """
    import json

    lf = as_rgb(left, "left")
    rt = as_rgb(right, "right")
    last = _LAST_KEY[0]  # read once: another thread may swap it
    if last is not None and last[0] is rig:  # the same (frozen) rig as the last call
        key = last[1]
    else:
        key = json.dumps(rig.to_dict(), sort_keys=True)
        _LAST_KEY[0] = (rig, key)
    entry = _RECT_CACHE.get(key)
    if entry is None:
        rect = rig.rectify(alpha=0.0)
        ml = cv2.convertMaps(rect.maps_left[0], rect.maps_left[1], cv2.CV_16SC2)
        mr = cv2.convertMaps(rect.maps_right[0], rect.maps_right[1], cv2.CV_16SC2)
        if len(_RECT_CACHE) > 16:
            _RECT_CACHE.clear()
        entry = _RECT_CACHE[key] = (rect, ml, mr)
    rect, ml, mr = entry
    L, R = RectifiedImage(lf, ml), RectifiedImage(rt, mr)
    gl, gr = RectifiedImage(L, None, gray=True), RectifiedImage(R, None, gray=True)
    return StereoView(rig, rect.R1, rect.R2, float(rect.P1[0, 0]), float(rect.P1[0, 2]), float(rect.P1[1, 2]),
                      rect.baseline_m, L, R, gl, gr, rect.P1, rect.P2)


def ncc_at_disparities(
    gray_left: NDArray[np.float32],
    gray_right: NDArray[np.float32],
    uv: ArrayLike,
    first_disparity: ArrayLike,
    n_disparities: int,
    window: int = 9,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Zero-mean NCC between left windows and right windows shifted by consecutive disparities.

    Each left window is correlated with one strip of the right image's rows (the windows of
    all its disparities together), its box sums from cumulative sums: the cost grows with the
    number of disparities plus the window, not with their product.

    Parameters
    ----------
    gray_left, gray_right : (H, W) float32 rectified grey images
    uv : (N, 2) rectified left pixels (rounded to integers)
    first_disparity : (N,) integer first candidate disparity of each pixel, px
    n_disparities : int
        Candidates per pixel: ``first_disparity + k`` for ``k = 0 .. n_disparities - 1``.
    window : int
        Odd window side, pixels.

    Returns
    -------
    ncc : (N, n_disparities) in [-1, 1] (-1 where a window leaves the image)
    std_left : (N,) grey-level standard deviation of each left window (texture)
    """
    H, W = gray_left.shape
    p = np.round(np.asarray(uv, float)).astype(np.int64).reshape(-1, 2)
    d0 = np.asarray(first_disparity, np.int64).reshape(len(p))
    K, r = int(n_disparities), window // 2
    off = np.arange(-r, r + 1)
    rows = np.clip(p[:, 1:2] + off[None, :], 0, H - 1)                         # (N, w)
    cols = np.clip(p[:, 0:1] + off[None, :], 0, W - 1)
    L = gray_left[rows[:, :, None], cols[:, None, :]].astype(np.float64)       # (N, w, w)
    Lz = L - L.mean(axis=(1, 2), keepdims=True)
    Ln = np.sqrt((Lz ** 2).sum(axis=(1, 2))) + 1e-6
    # strip column j is u - d0 - (K - 1) - r + j; the window of disparity d0 + K - 1 - m
    # starts at column m of the strip
    sc = np.clip(p[:, 0:1] - d0[:, None] - (K - 1) - r + np.arange(K - 1 + window)[None, :], 0, W - 1)
    S = gray_right[rows[:, :, None], sc[:, None, :]].astype(np.float64)        # (N, w, K - 1 + w)
    c1 = np.concatenate([np.zeros(S.shape[:2] + (1,)), np.cumsum(S, axis=2)], axis=2)
    c2 = np.concatenate([np.zeros(S.shape[:2] + (1,)), np.cumsum(S * S, axis=2)], axis=2)
    Rs = (c1[:, :, window:] - c1[:, :, :K]).sum(axis=1)                       # (N, K) window sums
    Rq = (c2[:, :, window:] - c2[:, :, :K]).sum(axis=1)
    X = np.zeros((len(p), K))
    for j in range(window):  # sum of Lz * R over the window (Lz sums to zero: R need not be centred)
        X += np.einsum("ni,nim->nm", Lz[:, :, j], S[:, :, j:j + K])
    Rn = np.sqrt(np.maximum(Rq - Rs * Rs / (window * window), 0.0)) + 1e-6
    ncc = (X / (Rn * Ln[:, None]))[:, ::-1]                                     # (N, K) by k
    d = d0[:, None] + np.arange(K)[None, :]
    ok = (p[:, 0:1] - d - r >= 0) & (p[:, 0:1] - d + r <= W - 1)
    inside = (p[:, 0] >= r) & (p[:, 0] < W - r) & (p[:, 1] >= r) & (p[:, 1] < H - r)
    ncc = np.where(ok & inside[:, None], ncc, -1.0)
    return ncc, Ln / window


@dataclass
class RayCast:
    """Result of :func:`cast_ray`: the 3D line of sight cast into the scene's 3D points.

    Attributes
    ----------
    origin, direction : (3,) the 3D ray (fingertip, unit direction), rectified left frame, m
    ts : (N,) 2D ray parameters of the samples (rectified left image, px from the eye)
    uv : (N, 2) rectified left pixels of the samples
    disparity : (N,) best disparity (px, sub-pixel), NaN where not matched
    ncc : (N,) its NCC score
    points : (N, 3) the scene points seen along the 2D ray (rectified left frame, m)
    distance : (N,) distance of each scene point to the 3D ray, m
    s : (N,) position of each scene point along the 3D ray, m from the fingertip
    hit : int
        Index of the sample where the ray meets the scene (-1: none).
    segments : list of (start, stop) index ranges of depth-continuous surface runs
    depth_gap : (N,) depth of the ray's point minus depth of the surface seen, m
    ray_points : (N, 3) the ray's points that project onto the samples, m
    hits : list of int
        Every sample where the ray meets the scene (the first of two consecutive samples in
        reach of the surface, one per run), in order along the ray; ``hit`` is the first.
    """

    origin: NDArray[np.float64]
    direction: NDArray[np.float64]
    ts: NDArray[np.float64]
    uv: NDArray[np.float64]
    disparity: NDArray[np.float64]
    ncc: NDArray[np.float64]
    points: NDArray[np.float64]
    distance: NDArray[np.float64]
    s: NDArray[np.float64]
    hit: int = -1
    segments: list[tuple[int, int]] = field(default_factory=list)
    depth_gap: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    ray_points: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 3)))
    hits: list[int] = field(default_factory=list)


def cast_ray(
    view: StereoView,
    eye_rect: ArrayLike,
    tip_rect: ArrayLike,
    eye_m: ArrayLike,
    tip_m: ArrayLike,
    skip_px: float = 6.0,
    window: int = 7,
    step_px: float = 2.0,
    search_px: float = 8.0,
    search_frac: float = 0.1,
    min_ncc: float = 0.6,
    min_std: float = 3.0,
    tolerance_m: float = 0.015,
    tolerance_per_m: float = 0.02,
    back_tolerance_m: float = 0.08,
    min_s_m: float = 0.06,
    max_range_m: float = 4.0,
    exclude: ArrayLike | None = None,
) -> RayCast:
    """Cast the 3D line of sight into the scene seen by the rectified pair.

    For every pixel of the 2D line of sight beyond the fingertip (rectified left image), the
    3D ray predicts a disparity (the disparity of the ray's point that projects onto that
    pixel); the right image is searched within ``search_px + search_frac * d`` pixels of it, and
    the best NCC match gives the scene point that pixel sees. The ray meets the scene at the
    first two consecutive samples where the ray's depth reaches the depth of the surface seen
    there (ray marching against the measured depth). Pixels in ``exclude`` (the person) are
    skipped.

    Parameters
    ----------
    view : StereoView
    eye_rect, tip_rect : (2,) rectified left pixels of the eye and the fingertip
    eye_m, tip_m : (3,) rectified-left-frame points of the eye and the fingertip, m
    skip_px : float
        Pixels skipped beyond the fingertip.
    window : int
        NCC window side, px.
    step_px : float
        Step between samples along the 2D ray, px.
    search_px, search_frac : float
        Disparity search half-range around the prediction: ``search_px + search_frac * d``.
    min_ncc, min_std : float
        Accepted NCC and left-window texture (grey-level standard deviation).
    tolerance_m, tolerance_per_m : float
        The ray's depth at a pixel may be up to ``tolerance_m + tolerance_per_m * s`` in front
        of the surface seen there (its uncertainty grows with the distance ``s`` from the
        fingertip).
    back_tolerance_m : float
        ... and up to ``back_tolerance_m + tolerance_per_m * s`` behind it (the ray runs inside
        the object, behind its visible surface, by up to the object's thickness).
    min_s_m : float
        Surfaces nearer than this to the fingertip (the hand itself) are ignored, m.
    max_range_m : float
        Farthest point of the ray searched (from the fingertip), m.
    exclude : (H, W) bool, optional
        Rectified left pixels that cannot be the target.

    Returns
    -------
    RayCast
    """
    o, dvec = line_of_sight_3d(eye_m, tip_m)
    empty = RayCast(o, dvec, np.zeros(0), np.zeros((0, 2)), np.zeros(0), np.zeros(0), np.zeros((0, 3)), np.zeros(0),
                    np.zeros(0))
    samples = _ray_samples(view, o, dvec, eye_rect, tip_rect, skip_px, step_px, max_range_m, exclude)
    if samples is None:
        return empty
    ts, uv, P, s_ray, ok = samples
    disp, best = _match_samples(view, uv, P, ok, window, search_px, search_frac, min_ncc, min_std)
    pts = view.point(uv, disp)
    rel = pts - o[None, :]
    s_pt = rel @ dvec
    foot = o[None, :] + np.maximum(s_pt, 0)[:, None] * dvec[None, :]
    dist = np.linalg.norm(pts - foot, axis=1)
    res = RayCast(o, dvec, ts, uv, disp, best, pts, dist, s_pt)
    res.ray_points = P
    res.segments = _depth_runs(disp, pts)
    # the ray meets the scene where it passes from in front of the visible surface to behind
    # it: the depth of the ray's point at a pixel reaches the depth of the surface seen there
    # (within the ray's uncertainty in front, and the object's thickness behind)
    res.depth_gap = P[:, 2] - pts[:, 2]
    front = tolerance_m + tolerance_per_m * np.maximum(s_ray, 0)
    back = back_tolerance_m + tolerance_per_m * np.maximum(s_ray, 0)
    on = np.isfinite(res.depth_gap) & (res.depth_gap >= -front) & (res.depth_gap <= back) & (s_ray > min_s_m)
    both = on[:-1] & on[1:]
    starts = np.flatnonzero(both & ~np.r_[False, both[:-1]])
    res.hits = [int(i) for i in starts]
    res.hit = res.hits[0] if res.hits else -1
    return res


def _ray_samples(view: StereoView, o: NDArray[np.float64], dvec: NDArray[np.float64], eye_rect: ArrayLike,
                 tip_rect: ArrayLike, skip_px: float, step_px: float, max_range_m: float,
                 exclude: ArrayLike | None) -> tuple[NDArray[np.float64], ...] | None:
    """:func:`cast_ray`'s samples along the 2D line beyond the fingertip and the 3D ray's point
    that projects onto each: ``(ts, uv, points, s along the ray, searchable)``, up to the last
    searchable one (None without one)."""
    ray2 = line_of_sight_2d(eye_rect, tip_rect)
    H, W = view.gray_left.shape
    ts, uv = ray2.sample(W, H, step_px, ray2.t_start + skip_px)
    if len(ts) == 0:
        return None
    # intersect each pixel's viewing ray with the 3D line (closest points of two lines)
    rays = np.column_stack([(uv[:, 0] - view.cx) / view.f, (uv[:, 1] - view.cy) / view.f, np.ones(len(uv))])
    rays /= np.linalg.norm(rays, axis=1, keepdims=True)
    b = rays @ dvec
    dd = rays @ o
    e = o @ dvec
    den = 1.0 - b * b
    s_ray = np.where(den > 1e-9, (b * dd - e) / np.maximum(den, 1e-9), np.nan)
    P = o[None, :] + s_ray[:, None] * dvec[None, :]
    ok = np.isfinite(s_ray) & (s_ray > -0.05) & (P[:, 2] > 0.1) & (s_ray < max_range_m)
    if exclude is not None:
        ex = np.asarray(exclude, bool)
        ij = np.clip(np.round(uv).astype(int), 0, [W - 1, H - 1])
        ok &= ~ex[ij[:, 1], ij[:, 0]]
    # stop where the ray leaves the searched range for good
    if not ok.any():
        return None
    last = int(np.flatnonzero(ok)[-1]) + 1
    return ts[:last], uv[:last], P[:last], s_ray[:last], ok[:last]


def _match_samples(view: StereoView, uv: NDArray[np.float64], P: NDArray[np.float64], ok: NDArray[np.bool_],
                   window: int, search_px: float, search_frac: float, min_ncc: float,
                   min_std: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """:func:`cast_ray`'s samples matched in the right image near the disparity the ray
    predicts (NCC, parabolic sub-pixel): disparities (NaN where unmatched) and best NCC."""
    d_pred = np.where(ok, view.f * view.baseline / np.maximum(P[:, 2], 1e-6), 0.0)
    half = np.ceil(search_px + search_frac * d_pred).astype(int)
    K = int(half.max()) * 2 + 1
    offs = np.arange(K) - K // 2
    cand = np.round(d_pred).astype(int)[:, None] + offs[None, :]
    valid_c = (np.abs(offs)[None, :] <= half[:, None]) & (cand > 0)
    ncc, std = ncc_at_disparities(view.gray_left, view.gray_right, uv, cand[:, 0], K, window)
    ncc[~valid_c] = -1.0
    j = np.argmax(ncc, axis=1)
    best = ncc[np.arange(len(j)), j]
    jm, jp = np.clip(j - 1, 0, K - 1), np.clip(j + 1, 0, K - 1)
    sm, sp = ncc[np.arange(len(j)), jm], ncc[np.arange(len(j)), jp]
    denom = sm - 2 * best + sp
    frac = np.where((j > 0) & (j < K - 1) & (denom < -1e-9), 0.5 * (sm - sp) / np.where(denom < -1e-9, denom, -1.0), 0.0)
    disp = cand[np.arange(len(j)), j] + np.clip(frac, -0.5, 0.5)
    good = ok & (best >= min_ncc) & (std >= min_std)
    return np.where(good, disp, np.nan), best


def _depth_runs(disp: NDArray[np.float64], pts: NDArray[np.float64]) -> list[tuple[int, int]]:
    """Depth-continuous runs ``(start, stop)`` of matched samples along the ray."""
    segs: list[tuple[int, int]] = []
    start = None
    for i in range(len(disp)):
        if not np.isfinite(disp[i]):
            if start is not None and i - start >= 1:
                segs.append((start, i))
            start = None
            continue
        if start is None:
            start = i
        elif abs(pts[i, 2] - pts[i - 1, 2]) > 0.03 + 0.02 * pts[i, 2]:
            segs.append((start, i))
            start = i
    if start is not None:
        segs.append((start, len(disp)))
    return segs
