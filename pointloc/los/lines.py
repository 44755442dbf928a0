"""Chapter 3 - the line of sight as a line: the 2D ray through eye and fingertip, the report's SSD
search along it (the baseline), and the 3D ray with object-level tests against it.

Part of :mod:`pointloc.los`; notebook ``notebooks/03-line-of-sight.ipynb``.
Pixels are (u, v) floats; 3D points are metres in the left camera frame.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import DegenerateError, InputError
from ..features import as_rgb

__all__ = ["Ray2D", "SearchResult", "fit_line_2d", "line_of_sight_2d", "ssd_search", "line_of_sight_3d",
           "ray_point_distance", "first_object_3d", "ray_roi"]

# --------------------------------------------------------------------------------------------
# 2D line of sight
# --------------------------------------------------------------------------------------------
def fit_line_2d(points: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Total least-squares line through 2D points.

    Parameters
    ----------
    points : (N, 2), N >= 2, pixels

    Returns
    -------
    centroid : (2,) a point of the line
    direction : (2,) unit direction (principal axis), sign: from the first point to the last

    Raises
    ------
    DegenerateError
        Fewer than two distinct points.
    """
    p = np.asarray(points, float)
    if p.ndim != 2 or p.shape[1] != 2 or len(p) < 2:
        raise InputError(f"points must be (N, 2) with N >= 2, got shape {p.shape}")
    c = p.mean(axis=0)
    _, s, vt = np.linalg.svd(p - c, full_matrices=False)
    if s[0] < 1e-9:
        raise DegenerateError("points are all the same: no line through them")
    d = vt[0]
    if float((p[-1] - p[0]) @ d) < 0:
        d = -d
    return c, d / np.linalg.norm(d)


@dataclass(frozen=True)
class Ray2D:
    """A 2D ray in the image: ``origin + t * direction``, ``t >= 0`` in pixels.

    Attributes
    ----------
    origin : (2,) the eye, pixels
    direction : (2,) unit vector toward the fingertip
    t_start : float
        Parameter of the fingertip (the search starts beyond it).
    """

    origin: NDArray[np.float64]
    direction: NDArray[np.float64]
    t_start: float

    def point(self, t: ArrayLike) -> NDArray[np.float64]:
        """Points (N, 2) at parameters ``t`` (N,) pixels."""
        tt = np.atleast_1d(np.asarray(t, float))
        return self.origin[None, :] + tt[:, None] * self.direction[None, :]

    def t_exit(self, width: int, height: int) -> float:
        """Parameter where the ray leaves the image ``[0, width-1] x [0, height-1]``."""
        ts = []
        for k, lim in ((0, width - 1), (1, height - 1)):
            d = self.direction[k]
            if abs(d) > 1e-12:
                for b in (0.0, float(lim)):
                    t = (b - self.origin[k]) / d
                    if t > 0:
                        ts.append(t)
        inside = [t for t in ts if np.all((self.point(t)[0] >= -1e-6)
                                          & (self.point(t)[0] <= np.array([width - 1, height - 1]) + 1e-6))]
        return float(max(inside)) if inside else 0.0

    def sample(self, width: int, height: int, step: float = 1.0, t0: float | None = None) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Points along the ray from ``t0`` (default: the fingertip) to the image edge.

        Returns
        -------
        t : (N,) parameters, pixels
        points : (N, 2) pixels
        """
        a = self.t_start if t0 is None else t0
        b = self.t_exit(width, height)
        if b <= a:
            return np.zeros(0), np.zeros((0, 2))
        t = np.arange(a, b, step)
        return t, self.point(t)


def line_of_sight_2d(eye: ArrayLike, fingertip: ArrayLike, extra_points: ArrayLike | None = None) -> Ray2D:
    """The 2D line of sight from the eye through the fingertip.

    With ``extra_points`` (more points known to lie on the line, e.g. a finger's joints, ordered
    from the eye outward) the line is the total least-squares fit of all points (the report's
    step 3), with its origin the eye's projection on that line.

    Parameters
    ----------
    eye, fingertip : (2,) pixels
    extra_points : (K, 2), optional

    Returns
    -------
    Ray2D
    """
    e = np.asarray(eye, float).reshape(2)
    f = np.asarray(fingertip, float).reshape(2)
    if extra_points is None:
        d = f - e
        n = float(np.linalg.norm(d))
        if n < 1e-6:
            raise DegenerateError("eye and fingertip coincide: no line of sight")
        return Ray2D(e, d / n, n)
    pts = np.vstack([e, np.asarray(extra_points, float).reshape(-1, 2), f])
    c, d = fit_line_2d(pts)
    if float((f - e) @ d) < 0:
        d = -d
    o = c + float((e - c) @ d) * d
    return Ray2D(o, d, float((f - o) @ d))


# --------------------------------------------------------------------------------------------
# The report's SSD search (baseline)
# --------------------------------------------------------------------------------------------
@dataclass
class SearchResult:
    """Result of a search along the 2D ray.

    Attributes
    ----------
    pixel : (2,) or None
        Where the object was found (u, v).
    t : float
        Ray parameter of that point (pixels), NaN when nothing was found.
    profile : (N,) float
        The score along the ray (SSD of the window, for :func:`ssd_search`).
    ts : (N,) float
        Ray parameters of the profile.
    """

    pixel: NDArray[np.float64] | None
    t: float
    profile: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    ts: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))


def ssd_search(
    image: ArrayLike,
    ray: Ray2D,
    window: int = 7,
    step: float = 2.0,
    skip_px: float = 12.0,
    uniform_ssd: float = 60.0,
    change_ssd: float = 900.0,
    run: int = 3,
) -> SearchResult:
    """The report's search: walk the ray with an SSD window until a colour-uniform object.

    At each step the window's *uniformity* is the mean squared deviation of its pixels from
    the window's mean colour (SSD per pixel, 0..255 units squared), and its *change* is the
    SSD between its mean colour and the background colour (the mean of the first uniform
    windows after the fingertip). The object is the first run of ``run`` consecutive windows that
    are uniform (SSD below ``uniform_ssd``) and differ from the background (change above
    ``change_ssd``); the result is the centre of that run.

    Parameters
    ----------
    image : (H, W, 3) uint8 RGB
    ray : Ray2D
    window : int
        Odd window side, pixels.
    step : float
        Step along the ray, pixels.
    skip_px : float
        Distance beyond the fingertip where the search starts (clears the finger).
    uniform_ssd, change_ssd : float
    run : int

    Returns
    -------
    SearchResult
    """
    rgb = as_rgb(image).astype(np.float32)
    H, W = rgb.shape[:2]
    r = window // 2
    ts, pts = ray.sample(W, H, step, ray.t_start + skip_px)
    if len(ts) == 0:
        return SearchResult(None, float("nan"))
    # box-filtered mean and mean of squares give the window SSD at every pixel cheaply
    k = (2 * r + 1, 2 * r + 1)
    mean = cv2.blur(rgb, k)
    sq = cv2.blur(rgb * rgb, k)
    ij = np.clip(np.round(pts).astype(int), 0, [W - 1, H - 1])
    m = mean[ij[:, 1], ij[:, 0]]
    var = (sq[ij[:, 1], ij[:, 0]] - m * m).sum(axis=1)
    uniform = var < uniform_ssd
    if not uniform.any():
        return SearchResult(None, float("nan"), var, ts)
    first = np.flatnonzero(uniform)[: max(run, 3)]
    bg = m[first].mean(axis=0)
    change = ((m - bg) ** 2).sum(axis=1)
    ok = uniform & (change > change_ssd)
    count = 0
    for i, good in enumerate(ok):
        count = count + 1 if good else 0
        if count == run:
            j = i - run // 2
            return SearchResult(pts[j].copy(), float(ts[j]), var, ts)
    return SearchResult(None, float("nan"), var, ts)



# --------------------------------------------------------------------------------------------
# 3D line of sight
# --------------------------------------------------------------------------------------------
def line_of_sight_3d(eye_m: ArrayLike, fingertip_m: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The 3D ray from the eye through the fingertip.

    Parameters
    ----------
    eye_m, fingertip_m : (3,) metres, left camera frame

    Returns
    -------
    origin : (3,) the fingertip (the search starts there)
    direction : (3,) unit vector from the eye toward the fingertip
    """
    e = np.asarray(eye_m, float).reshape(3)
    f = np.asarray(fingertip_m, float).reshape(3)
    d = f - e
    n = float(np.linalg.norm(d))
    if n < 1e-6 or not np.all(np.isfinite(d)):
        raise DegenerateError("eye and fingertip coincide (or are not finite): no 3D line of sight")
    return f.copy(), d / n


def ray_point_distance(origin: ArrayLike, direction: ArrayLike, points: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Distance of 3D points to a ray and their parameter along it.

    Parameters
    ----------
    origin, direction : (3,) metres, unit direction
    points : (N, 3) metres

    Returns
    -------
    distance : (N,) metres, perpendicular distance to the line (to the origin when ``t < 0``)
    t : (N,) metres along the ray
    """
    o = np.asarray(origin, float).reshape(3)
    d = np.asarray(direction, float).reshape(3)
    d = d / np.linalg.norm(d)
    p = np.asarray(points, float).reshape(-1, 3)
    t = (p - o) @ d
    foot = o + np.maximum(t, 0)[:, None] * d
    return np.linalg.norm(p - foot, axis=1), t


def first_object_3d(
    origin: ArrayLike,
    direction: ArrayLike,
    centers_m: ArrayLike,
    radii_m: ArrayLike,
    tolerance_m: float = 0.04,
    angular_tolerance: float = 0.06,
) -> int | None:
    """Index of the first object the 3D ray passes within a tolerance of.

    An object is hit when its centre is beyond the origin and within ``radius + tolerance_m +
    angular_tolerance * t`` of the ray (the ray's uncertainty grows with distance: the eye and
    fingertip are triangulated a few decimetres apart). Among the hits the nearest along the ray
    wins; with no hit, the object of smallest angular offset if it is within twice the tolerance.

    Parameters
    ----------
    origin, direction : (3,)
    centers_m : (K, 3)
    radii_m : (K,)
    tolerance_m, angular_tolerance : float

    Returns
    -------
    int or None
    """
    c = np.asarray(centers_m, float).reshape(-1, 3)
    if len(c) == 0:
        return None
    r = np.asarray(radii_m, float).reshape(-1)
    dist, t = ray_point_distance(origin, direction, c)
    ok = np.isfinite(dist) & (t > 0)
    lim = r + tolerance_m + angular_tolerance * np.maximum(t, 0)
    hit = ok & (dist <= lim)
    if hit.any():
        idx = np.flatnonzero(hit)
        return int(idx[np.argmin(t[idx])])
    rel = np.where(ok, dist / lim, np.inf)
    j = int(np.argmin(rel))
    return j if rel[j] <= 2.0 else None


def ray_roi(ray: Ray2D, width: int, height: int, margin_px: int = 60) -> tuple[int, int, int, int]:
    """Bounding box ``(x, y, w, h)`` of the ray from the fingertip to the image edge, enlarged.

    Object segmentation is limited to it (speed: the objects that matter lie along the ray).
    """
    _, pts = ray.sample(width, height, 4.0)
    if len(pts) == 0:
        return (0, 0, 0, 0)
    x0, y0 = np.floor(pts.min(axis=0)).astype(int) - margin_px
    x1, y1 = np.ceil(pts.max(axis=0)).astype(int) + margin_px
    x0, y0 = max(0, x0), max(0, y0)
    x1, y1 = min(width, x1), min(height, y1)
    return (int(x0), int(y0), int(x1 - x0), int(y1 - y0))
