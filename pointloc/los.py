"""Chapter 3 - the line of sight: from the eye through the fingertip to the pointed object.

Notebook: ``notebooks/03-line-of-sight.ipynb``; chapter text: ``docs/chapters/03-line-of-sight.md``.

The report drew the 2D line from the eye through the fingertip (least squares when several
points are available, its step 3) and searched along it with an SSD window for a colour-uniform
region, a search it called "not functioning optimally", with no recognition of the object.
This module keeps that search as the baseline (:func:`ssd_search`) and adds:

- :func:`segment_objects`: candidate objects as saturated, colour-uniform blobs, with colour
  name and shape class (:func:`classify_color`, :func:`classify_shape`);
- :func:`first_object_on_ray`: the first candidate the 2D ray meets after the fingertip (the
  "2D" method);
- the 3D line of sight on the rectified pair (:func:`stereo_view`, :func:`cast_ray`, the
  default of :func:`pointloc.pipeline.locate`): eye and fingertip triangulated from both views,
  the ray cast into the scene's stereo depth along the 2D line, the first surface it meets;
  :func:`object_seed` and :func:`segment_at` grow the object there;
- object-level 3D tools: :func:`line_of_sight_3d`, :func:`ray_point_distance`,
  :func:`first_object_3d` (first object centre within a tolerance of the ray),
  :func:`match_blobs` and :func:`object_center_3d` (an object's centre from its blob in both
  views).

Pixels are (u, v) floats; 3D points are metres in the left camera frame.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from collections.abc import Sequence
from typing import Any

import cv2
import numpy as np
from numpy.typing import ArrayLike, NDArray

from .errors import DegenerateError, InputError
from .features import as_rgb

__all__ = [
    "COLOR_NAMES",
    "Ray2D",
    "Blob",
    "SearchResult",
    "fit_line_2d",
    "line_of_sight_2d",
    "ssd_search",
    "segment_objects",
    "first_object_on_ray",
    "classify_color",
    "OBJECT_COLOR_NAMES",
    "classify_shape",
    "classify_blob",
    "line_of_sight_3d",
    "ray_point_distance",
    "first_object_3d",
    "object_center_3d",
    "match_blobs",
    "StereoView",
    "stereo_view",
    "ncc_at_disparities",
    "RayCast",
    "cast_ray",
    "segment_at",
    "object_seed",
    "ray_roi",
    "blobs_near_ray",
    "Object3D",
    "objects_3d",
    "pointed_through_hand",
]

#: Hue centres (degrees, HSV) of the colour names :func:`classify_color` returns for saturated
#: colours; unsaturated colours are "white", "grey" or "black".
COLOR_NAMES: dict[str, float] = {
    "red": 0.0,
    "orange": 28.0,
    "yellow": 55.0,
    "green": 120.0,
    "cyan": 180.0,
    "blue": 225.0,
    "purple": 275.0,
    "magenta": 310.0,
}

#: The colour names of the studio's pointing objects (:mod:`pointloc.studio.scenes.pointing`):
#: the vocabulary :func:`pointloc.pipeline.locate` labels targets with (no grey objects).
OBJECT_COLOR_NAMES: tuple[str, ...] = ("red", "orange", "yellow", "green", "cyan", "blue", "purple",
                                       "white", "black")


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
# Object candidates
# --------------------------------------------------------------------------------------------
@dataclass
class Blob:
    """A candidate object in one image.

    Attributes
    ----------
    index : int
        Label in the label image (1-based).
    centroid : (2,) float (u, v)
    area_px : int
    box : (4,) int ``[x, y, w, h]``
    color_rgb : (3,) float, the median colour 0..255
    color_name : str
    shape : str
        ``"box"``, ``"cylinder"`` or ``"ball"``.
    contour : (K, 2) int
        Outer contour, pixels.
    """

    index: int
    centroid: NDArray[np.float64]
    area_px: int
    box: NDArray[np.int64]
    color_rgb: NDArray[np.float64]
    color_name: str
    shape: str
    contour: NDArray[np.int64]

    @property
    def label(self) -> str:
        """``"<color> <shape>"``, e.g. ``"red ball"``."""
        return f"{self.color_name} {self.shape}"


def classify_color(rgb: ArrayLike, names: Sequence[str] | None = None, black_below: float = 70.0) -> str:
    """Colour name of an RGB colour (0..255): the nearest hue of :data:`COLOR_NAMES`.

    Colours with low saturation are ``"white"``, ``"grey"`` or ``"black"`` by brightness.

    Parameters
    ----------
    rgb : (3,) colour, 0..255
    names : sequence of str, optional
        The vocabulary to answer from (e.g. :data:`OBJECT_COLOR_NAMES`, the studio objects'
        colours). Saturated colours take the nearest hue among its hue names; without
        ``"grey"`` in it, an unsaturated colour is ``"black"`` below ``black_below`` (HSV value)
        and ``"white"`` above (a white object in shade is a mid grey).
    black_below : float
        HSV value (0..255) under which an unsaturated colour is black when grey is not a name.

    Returns
    -------
    str
    """
    c = np.clip(np.asarray(rgb, float).reshape(3), 0, 255).astype(np.uint8).reshape(1, 1, 3)
    h, s, v = cv2.cvtColor(c, cv2.COLOR_RGB2HSV_FULL)[0, 0].astype(float)
    hues = [n for n in COLOR_NAMES if names is None or n in names]
    if s < 60 or v < 40 or not hues:
        if names is None or "grey" in names:
            return "black" if v < 55 else ("white" if v > 185 else "grey")
        return "black" if v < black_below else "white"
    hue = h * 360.0 / 256.0
    d = [min(abs(hue - COLOR_NAMES[n]), 360 - abs(hue - COLOR_NAMES[n])) for n in hues]
    return hues[int(np.argmin(d))]


def classify_shape(contour: ArrayLike) -> str:
    """Shape class of an object's silhouette: ``"ball"``, ``"cylinder"`` or ``"box"``.

    A ball's silhouette is a disc (circularity near 1, the fitted ellipse nearly round, filling
    its enclosing circle); a standing cylinder is taller than wide with rounded top and bottom
    (an ellipse arc: the convex polygon needs many vertices) and straight vertical sides; a box
    is a polygon with few sharp corners (4 to 6 vertices after simplification).

    Parameters
    ----------
    contour : (K, 2) outer contour, pixels

    Returns
    -------
    str
    """
    c = np.asarray(contour, np.int32).reshape(-1, 1, 2)
    if len(c) < 5:
        return "box"
    hull = cv2.convexHull(c)
    harea = float(cv2.contourArea(hull)) + 1e-9
    circ = 4 * np.pi * harea / max(cv2.arcLength(hull, True), 1e-9) ** 2
    (_, _), rad = cv2.minEnclosingCircle(c)
    fill_circle = harea / (np.pi * rad * rad + 1e-9)
    # the hull's corners after simplification (4 to 6 for a box)
    approx = cv2.approxPolyDP(hull, 0.04 * cv2.arcLength(hull, True), True)
    nv = len(approx)
    if circ > 0.86 and fill_circle > 0.78:
        return "ball"
    x, y, w, h = cv2.boundingRect(c)
    rect_fill = harea / max(w * h, 1)
    # cylinders: rounded ends make the hull fill less of its bounding box than a box's front
    # face does, but more than a disc; boxes seen at an angle are hexagons with sharp corners
    if _bottom_is_elliptic(c):
        return "cylinder"  # the near half of a round base bulges smoothly downward
    if _upright_cylinder_profile(c, w, h, rect_fill):
        return "cylinder"
    if nv <= 6 and rect_fill > 0.80:
        return "box"
    return "cylinder" if rect_fill > 0.72 else "box"


def _edge_arc_fit(contour: NDArray[np.int32], top: bool, keep: float = 0.8) -> tuple[float, float, float] | None:
    """Fit of a silhouette's upper (``top``) or lower edge: ``(bulge px, rms of the parabola,
    rms of the best two-segment polyline)``.

    The extreme contour row of each column (the central ``keep`` of the columns) is fitted by a
    parabola in the column normalised to [-1, 1] and by the best two-segment polyline (corner at
    one of 12 places). ``bulge`` is the parabola's rise at the centre over its ends, pixels,
    positive outward (up for the upper edge, down for the lower). None for a narrow silhouette.
    """
    pts = contour.reshape(-1, 2)
    x0, x1 = int(pts[:, 0].min()), int(pts[:, 0].max())
    w = x1 - x0 + 1
    if w < 12:
        return None
    ext = np.full(w, np.inf if top else -np.inf)
    (np.minimum if top else np.maximum).at(ext, pts[:, 0] - x0, pts[:, 1].astype(float))
    k0, k1 = int(0.5 * (1 - keep) * w), int(np.ceil((1 - 0.5 * (1 - keep)) * w))
    xs = np.arange(k0, k1, dtype=float)
    ys = ext[k0:k1]
    ok = np.isfinite(ys)
    xs, ys = xs[ok], ys[ok]
    if len(xs) < 8:
        return None
    t = (xs - xs.mean()) / max(np.ptp(xs) / 2.0, 1.0)
    A = np.column_stack([t * t, t, np.ones_like(t)])
    coef, *_ = np.linalg.lstsq(A, ys, rcond=None)
    r_quad = float(np.sqrt(np.mean((A @ coef - ys) ** 2)))
    bulge = float(coef[0]) if top else -float(coef[0])  # image rows grow downward
    best_v = np.inf
    for j in np.unique(np.linspace(2, len(t) - 3, 12).astype(int)):
        res = 0.0
        for seg in (slice(0, j + 1), slice(j, len(t))):
            B = np.column_stack([t[seg], np.ones(len(t[seg]))])
            cf, *_ = np.linalg.lstsq(B, ys[seg], rcond=None)
            res += float(np.sum((B @ cf - ys[seg]) ** 2))
        best_v = min(best_v, float(np.sqrt(res / len(t))))
    return bulge, r_quad, best_v


def _upright_cylinder_profile(contour: NDArray[np.int32], w: int, h: int, rect_fill: float) -> bool:
    """A standing mug-like cylinder seen from a little above: taller than wide (h >= 1.15 w),
    straight sides (the hull fills >= 85 % of the bounding box), the lower edge bulging down by
    3.5-10 % of the width (the base's near half) and the upper edge up by 1.5-6.5 % (the rim's
    far half). A box's top and bottom corners bulge more; a phone's thin edges less."""
    if h < 1.15 * w or rect_fill < 0.85:
        return False
    bottom = _edge_arc_fit(contour, top=False)
    upper = _edge_arc_fit(contour, top=True)
    if bottom is None or upper is None:
        return False
    rb, ru = bottom[0] / w, upper[0] / w
    return 0.035 <= rb <= 0.1 and 0.015 <= ru <= 0.065


def _bottom_is_elliptic(contour: NDArray[np.int32], min_bulge_px: float = 1.0) -> bool:
    """Whether a silhouette's edges are those of a standing cylinder seen from a little above:
    the lower edge an ellipse arc (the near half of the round base) bulging down by at least
    ``min_bulge_px`` and fitted better by a parabola than by any two-segment 'V' (a box's bottom
    edges meet at a corner), and the upper edge fitted by a parabola at least as well as by a
    'V' (the rim's arc, or a straight edge; a box's top face shows a corner)."""
    bottom = _edge_arc_fit(contour, top=False)
    if bottom is None:
        return False
    bulge, r_quad, r_v = bottom
    if bulge < min_bulge_px or r_quad >= 0.9 * r_v:
        return False
    upper = _edge_arc_fit(contour, top=True)
    return upper is not None and upper[1] <= upper[2]


def segment_objects(
    image: ArrayLike,
    exclude: ArrayLike | None = None,
    min_area_px: int = 40,
    min_saturation: int = 70,
    roi: tuple[int, int, int, int] | None = None,
) -> tuple[NDArray[np.int32], list[Blob]]:
    """Candidate objects: saturated, colour-uniform blobs, split by colour.

    Pixels with HSV saturation above ``min_saturation`` and enough brightness are grouped by
    hue (12 bins, merged circularly) and connected components of each hue group are blobs.

    Parameters
    ----------
    image : (H, W, 3) uint8 RGB
    exclude : (H, W) bool, optional
        Pixels that are not objects (the person: skin, face).
    min_area_px : int
    min_saturation : int
        0..255.
    roi : (x, y, w, h), optional
        Only this part of the image is segmented (speed); label coordinates stay full-image.

    Returns
    -------
    labels : (H, W) int32, 0 = background, blob ``k`` has label ``blobs[k-1].index``
    blobs : list of Blob
    """
    rgb = as_rgb(image)
    H, W = rgb.shape[:2]
    x0, y0, x1, y1 = 0, 0, W, H
    if roi is not None:
        x, y, w, h = [int(v) for v in roi]
        x0, y0, x1, y1 = max(0, x), max(0, y), min(W, x + w), min(H, y + h)
    sub = rgb[y0:y1, x0:x1]
    hsv = cv2.cvtColor(sub, cv2.COLOR_RGB2HSV_FULL)
    sat = (hsv[:, :, 1] >= min_saturation) & (hsv[:, :, 2] >= 45)
    if exclude is not None:
        sat &= ~np.asarray(exclude, bool)[y0:y1, x0:x1]
    hue_bin = (hsv[:, :, 0].astype(np.int32) * 12 + 128) // 256 % 12
    labels = np.zeros((H, W), np.int32)
    blobs: list[Blob] = []
    nxt = 1
    k3 = np.ones((3, 3), np.uint8)
    for b in range(12):
        mb = (sat & (hue_bin == b)).astype(np.uint8)
        if int(mb.sum()) < min_area_px:
            continue
        mb = cv2.morphologyEx(mb, cv2.MORPH_OPEN, k3)
        n, lab, stats, cents = cv2.connectedComponentsWithStats(mb, connectivity=8)
        for i in range(1, n):
            if stats[i, 4] < min_area_px:
                continue
            m = lab == i
            labels[y0:y1, x0:x1][m] = nxt
            nxt += 1
    # neighbouring hue bins of one object (shading) are merged by re-labelling the union
    union = (labels > 0).astype(np.uint8)
    union = cv2.morphologyEx(union, cv2.MORPH_CLOSE, k3)
    n, lab, stats, cents = cv2.connectedComponentsWithStats(union, connectivity=8)
    labels = np.zeros((H, W), np.int32)
    for i in range(1, n):
        if stats[i, 4] < min_area_px:
            continue
        idx = len(blobs) + 1
        m = lab == i
        labels[m] = idx
        bx, by, bw, bh = [int(v) for v in stats[i, :4]]
        sub_m = m[by:by + bh, bx:bx + bw].astype(np.uint8)
        cnts, _ = cv2.findContours(np.pad(sub_m, 1), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
        cnt = max(cnts, key=len).reshape(-1, 2) + np.array([bx - 1, by - 1])
        col = np.median(rgb[m], axis=0)
        blobs.append(Blob(idx, np.asarray(cents[i], float), int(stats[i, 4]),
                          np.array([bx, by, bw, bh], np.int64), col.astype(float),
                          classify_color(col), classify_shape(cnt), cnt.astype(np.int64)))
    return labels, blobs


def first_object_on_ray(
    labels: ArrayLike,
    blobs: list[Blob],
    ray: Ray2D,
    tolerance_px: float = 4.0,
    skip_px: float = 6.0,
) -> tuple[Blob | None, float]:
    """The first candidate object the 2D ray meets after the fingertip.

    Walks the ray pixel by pixel beyond the fingertip (plus ``skip_px``); a blob is hit when
    a labelled pixel lies within ``tolerance_px`` of the ray (the label image is dilated).

    Parameters
    ----------
    labels : (H, W) int32 from :func:`segment_objects`
    blobs : list of Blob
    ray : Ray2D
    tolerance_px, skip_px : float

    Returns
    -------
    blob : Blob or None
    t : float
        Ray parameter (pixels from the eye) of the first hit, NaN with no hit.
    """
    lab = np.asarray(labels)
    H, W = lab.shape
    ts, pts = ray.sample(W, H, 1.0, ray.t_start + skip_px)
    if len(ts) == 0 or not blobs:
        return None, float("nan")
    ij = np.round(pts).astype(int)
    r = int(np.ceil(tolerance_px))
    # the labels along a band of the ray: take, for each sample, any label within r pixels
    offs = [(du, dv) for du in range(-r, r + 1) for dv in range(-r, r + 1) if du * du + dv * dv <= tolerance_px ** 2]
    hit = np.zeros(len(ts), np.int32)
    for du, dv in offs:
        u = np.clip(ij[:, 0] + du, 0, W - 1)
        v = np.clip(ij[:, 1] + dv, 0, H - 1)
        lv = lab[v, u]
        hit = np.where((hit == 0) & (lv > 0), lv, hit)
    nz = np.flatnonzero(hit)
    if len(nz) == 0:
        return None, float("nan")
    by_index = {b.index: b for b in blobs}
    for j in nz:
        b = by_index.get(int(hit[j]))
        if b is not None:
            return b, float(ts[j])
    return None, float("nan")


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


def blobs_near_ray(
    labels: ArrayLike,
    blobs: list[Blob],
    ray: Ray2D,
    tolerance_px: float = 6.0,
    skip_px: float = 6.0,
) -> list[Blob]:
    """The blobs the 2D ray passes through (within ``tolerance_px``) beyond the fingertip, in
    the order the ray meets them.

    The 3D line of sight projects onto the 2D line, so the pointed object is one of these.
    """
    lab = np.asarray(labels)
    H, W = lab.shape
    ts, pts = ray.sample(W, H, 1.0, ray.t_start + skip_px)
    if len(ts) == 0 or not blobs:
        return []
    ij = np.round(pts).astype(int)
    r = int(np.ceil(tolerance_px))
    order: dict[int, float] = {}
    for du in range(-r, r + 1):
        for dv in range(-r, r + 1):
            if du * du + dv * dv > tolerance_px ** 2:
                continue
            u = np.clip(ij[:, 0] + du, 0, W - 1)
            v = np.clip(ij[:, 1] + dv, 0, H - 1)
            lv = lab[v, u]
            for j in np.flatnonzero(lv):
                k = int(lv[j])
                if k not in order or ts[j] < order[k]:
                    order[k] = float(ts[j])
    by_index = {b.index: b for b in blobs}
    return [by_index[k] for k in sorted(order, key=order.__getitem__) if k in by_index]


def match_blobs(
    right: ArrayLike,
    blobs: list[Blob],
    F: ArrayLike,
    disparity_range: tuple[float, float] | None = None,
    min_saturation: int = 70,
) -> list[NDArray[np.float64] | None]:
    """The centroids of the same objects' blobs in the right image.

    The right image is segmented (:func:`segment_objects`) once, in the rows of the left blobs'
    epipolar lines; for each left blob, the right blob of most similar colour and area whose
    centroid lies near the epipolar line (and within the disparity range, ``u_left - u_right``
    for a rig whose right camera is to the right) wins. The match is then moved onto the
    epipolar line.

    Parameters
    ----------
    right : (H, W, 3) uint8 RGB
    blobs : list of Blob (left image)
    F : (3, 3) fundamental matrix, ``x_r^T F x_l = 0``
    disparity_range : (d_min, d_max) pixels, optional
    min_saturation : int

    Returns
    -------
    list of (2,) float (u, v) or None, one per left blob
    """
    if not blobs:
        return []
    rgt = as_rgb(right, "right")
    H, W = rgt.shape[:2]
    Fm = np.asarray(F, float)
    lines = []
    for b in blobs:
        ln = Fm @ np.array([b.centroid[0], b.centroid[1], 1.0])
        n = float(np.hypot(ln[0], ln[1]))
        if n < 1e-12 or abs(ln[1]) / n < 0.2:
            raise DegenerateError("steep epipolar lines: match_blobs expects a side-by-side rig")
        lines.append(ln / n)
    ys = []
    for b, ln in zip(blobs, lines):
        for u in (0.0, float(W - 1)):
            ys.append(-(ln[0] * u + ln[2]) / ln[1])
    pad = int(max(b.box[3] for b in blobs)) + 6
    y0, y1 = int(max(0, min(ys) - pad)), int(min(H, max(ys) + pad))
    if disparity_range is not None:
        umin = min(b.centroid[0] for b in blobs) - disparity_range[1] - pad
        umax = max(b.centroid[0] for b in blobs) - disparity_range[0] + pad
        x0, x1 = int(max(0, umin)), int(min(W, umax))
    else:
        x0, x1 = 0, W
    if x1 - x0 < 4 or y1 - y0 < 4:
        return [None] * len(blobs)
    _, cands = segment_objects(rgt, roi=(x0, y0, x1 - x0, y1 - y0),
                               min_area_px=max(10, min(b.area_px for b in blobs) // 4),
                               min_saturation=min_saturation)
    out: list[NDArray[np.float64] | None] = []
    for b, ln in zip(blobs, lines):
        best, best_cost = None, np.inf
        for c in cands:
            dv = abs(float(ln @ np.array([c.centroid[0], c.centroid[1], 1.0])))
            if dv > max(4.0, 0.25 * b.box[3]):
                continue
            if disparity_range is not None:
                d = b.centroid[0] - c.centroid[0]
                if not disparity_range[0] - 2 <= d <= disparity_range[1] + 2:
                    continue
            dcol = float(np.linalg.norm(c.color_rgb - b.color_rgb)) / 40.0
            darea = abs(np.log(c.area_px / b.area_px))
            dshape = abs(np.log((c.box[2] / max(c.box[3], 1)) / (b.box[2] / max(b.box[3], 1))))
            cost = dcol + 2.0 * darea + 2.0 * dshape + dv / max(b.box[3], 1)
            if cost < best_cost:
                best, best_cost = c, cost
        if best is None or best_cost > 3.0:
            out.append(None)
            continue
        p = best.centroid.copy()
        dist = float(ln @ np.array([p[0], p[1], 1.0]))
        out.append(p - dist * ln[:2])
    return out


def object_center_3d(rig: Any, uv_left: ArrayLike, uv_right: ArrayLike, size_px: float) -> tuple[NDArray[np.float64], float]:
    """An object's 3D centre and radius from its blob centroids in both views.

    The two silhouette centroids are (very nearly) the projections of the object's centre, so
    their triangulation is the centre itself, not a surface point.

    Parameters
    ----------
    rig : pointloc.camera.StereoRig
    uv_left, uv_right : (2,) pixels
    size_px : float
        Blob width in the left image, pixels (for the radius).

    Returns
    -------
    center : (3,) metres, left camera frame
    radius : float, metres (half the blob width at the object's depth)
    """
    X = rig.triangulate(np.asarray(uv_left, float).reshape(1, 2), np.asarray(uv_right, float).reshape(1, 2))[0]
    radius = 0.5 * float(size_px) * float(X[2]) / rig.left.fx
    return X, radius


# --------------------------------------------------------------------------------------------
# Stereo geometry for the 3D line of sight (rectified pair)
# --------------------------------------------------------------------------------------------
_RECT_CACHE: dict[str, Any] = {}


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
    left, right : (H, W, 3) uint8 rectified images
    gray_left, gray_right : (H, W) float32 rectified grey images
    """

    rig: Any
    R1: NDArray[np.float64]
    R2: NDArray[np.float64]
    f: float
    cx: float
    cy: float
    baseline: float
    left: NDArray[np.uint8]
    right: NDArray[np.uint8]
    gray_left: NDArray[np.float32]
    gray_right: NDArray[np.float32]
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
    """Rectify a raw stereo pair (maps cached per rig, so only the warps cost per frame).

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
    key = json.dumps(rig.to_dict(), sort_keys=True)
    if key not in _RECT_CACHE:
        rect = rig.rectify(alpha=0.0)
        ml = cv2.convertMaps(rect.maps_left[0], rect.maps_left[1], cv2.CV_16SC2)
        mr = cv2.convertMaps(rect.maps_right[0], rect.maps_right[1], cv2.CV_16SC2)
        if len(_RECT_CACHE) > 16:
            _RECT_CACHE.clear()
        _RECT_CACHE[key] = (rect, ml, mr)
    rect, ml, mr = _RECT_CACHE[key]
    L = cv2.remap(lf, ml[0], ml[1], cv2.INTER_LINEAR)
    R = cv2.remap(rt, mr[0], mr[1], cv2.INTER_LINEAR)
    gl = cv2.cvtColor(L, cv2.COLOR_RGB2GRAY).astype(np.float32)
    gr = cv2.cvtColor(R, cv2.COLOR_RGB2GRAY).astype(np.float32)
    return StereoView(rig, rect.R1, rect.R2, float(rect.P1[0, 0]), float(rect.P1[0, 2]), float(rect.P1[1, 2]),
                      rect.baseline_m, L, R, gl, gr, rect.P1, rect.P2)


def _patch_offsets(window: int) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    r = window // 2
    dv, du = np.mgrid[-r:r + 1, -r:r + 1]
    return du.ravel(), dv.ravel()


def ncc_at_disparities(
    gray_left: NDArray[np.float32],
    gray_right: NDArray[np.float32],
    uv: ArrayLike,
    disparities: ArrayLike,
    window: int = 9,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Zero-mean NCC between left windows and right windows shifted by candidate disparities.

    Parameters
    ----------
    gray_left, gray_right : (H, W) float32 rectified grey images
    uv : (N, 2) rectified left pixels (rounded to integers)
    disparities : (N, K) integer candidate disparities per pixel
    window : int
        Odd window side, pixels.

    Returns
    -------
    ncc : (N, K) in [-1, 1] (-1 where the window leaves the image)
    std_left : (N,) grey-level standard deviation of each left window (texture)
    """
    H, W = gray_left.shape
    p = np.round(np.asarray(uv, float)).astype(np.int64).reshape(-1, 2)
    d = np.asarray(disparities, np.int64).reshape(len(p), -1)
    du, dv = _patch_offsets(window)
    r = window // 2
    uu = np.clip(p[:, 0:1] + du[None, :], 0, W - 1)
    vv = np.clip(p[:, 1:2] + dv[None, :], 0, H - 1)
    # gathers through flat indices (one index array: the same values, faster than two)
    Lp = np.asarray(np.ravel(gray_left).take(vv * W + uu), np.float32)      # (N, P)
    Lz = Lp - Lp.mean(axis=1, keepdims=True)
    Ln = np.sqrt((Lz ** 2).sum(axis=1)) + 1e-6
    # window columns ur = u - d + du (N, K, P): inside the image when its extremes are
    u_lo = p[:, None, 0] - d + int(du.min())                                  # (N, K)
    u_hi = p[:, None, 0] - d + int(du.max())
    ok = (u_lo >= 0) & (u_hi <= W - 1)
    ur = np.clip(p[:, None, 0:1] - d[:, :, None] + du[None, None, :], 0, W - 1)
    Rp = np.asarray(np.ravel(gray_right).take(vv[:, None, :] * W + ur), np.float32)
    Rz = Rp - Rp.mean(axis=2, keepdims=True)
    Rn = np.sqrt((Rz ** 2).sum(axis=2)) + 1e-6
    ncc = np.einsum("nkp,np->nk", Rz, Lz) / (Rn * Ln[:, None])
    ncc[~ok] = -1.0
    inside = (p[:, 0] >= r) & (p[:, 0] < W - r) & (p[:, 1] >= r) & (p[:, 1] < H - r)
    ncc[~inside] = -1.0
    return ncc, Ln / np.sqrt(len(du))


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
    ncc, std = ncc_at_disparities(view.gray_left, view.gray_right, uv, np.maximum(cand, 1), window)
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


def segment_at(
    view: StereoView,
    uv_rect: ArrayLike,
    disparity: float,
    size_px: float,
    window: int = 7,
    depth_tolerance_px: float | None = None,
    min_ncc: float = 0.5,
    chroma_tolerance: float = 0.035,
    seed_chroma: ArrayLike | None = None,
    seed_intensity: float | None = None,
    tints: bool = True,
    tint_reach_px: int = 3,
    fill_holes: bool = True,
    depth_check: bool = True,
    classify: bool = True,
) -> Blob | None:
    """The object around a rectified left pixel: depth-consistent pixels of similar colour.

    In a window of about ``3 * size_px`` around the pixel, a pixel belongs to the object when
    its NCC between the left and the right image, at the object's disparity (within
    ``depth_tolerance_px``), reaches ``min_ncc`` (it lies at the object's depth) and, for a
    coloured object, its chromaticity is within ``chroma_tolerance`` of the object's; the
    connected component holding the seed pixel is the object.

    Parameters
    ----------
    view : StereoView
    uv_rect : (2,) seed pixel (rectified left)
    disparity : float
        Disparity at the seed, px.
    size_px : float
        Rough object size, px (sets the window).
    window : int
        NCC window side.
    depth_tolerance_px : float, optional
        Disparity half-range of the object (default: from ``size_px``, about its depth extent).
    min_ncc, chroma_tolerance : float
    seed_chroma : (2,), optional
        The object's (r, g) chromaticity (default: the median around the seed pixel).
    seed_intensity : float, optional
        The object's R + G + B (default: the median around the seed pixel).
    tints : bool
        For a coloured object, also take the pixels whose chromaticity lies on the segment from
        grey to the object's (30 % to 140 % of its saturation, within ``chroma_tolerance`` of
        the segment: its colour mixed with white, the light squares of a two-tone texture)
        within ``tint_reach_px`` of the object's pixels.
    tint_reach_px : int
        See ``tints``, pixels.
    fill_holes : bool
        The blob is its outer contour filled (centroid and area of the filled silhouette).
    depth_check : bool
        For a white, grey or black object, pixels must lie at the object's depth (NCC at its
        disparities); False: brightness and chromaticity only (a plain black object, whose
        surface has no texture to match).
    classify : bool
        Fill in the blob's shape class (:func:`classify_shape` of its contour); False leaves
        ``shape`` empty (``""``) for the caller to classify only the blob it keeps
        (:func:`classify_blob`), which saves about 1-2 ms per candidate.

    Returns
    -------
    Blob (in rectified left pixels) or None
    """
    H, W = view.gray_left.shape
    u0, v0 = [int(round(x)) for x in np.asarray(uv_rect, float).reshape(2)]
    half = int(max(12, 1.6 * size_px))
    x0, x1 = max(0, u0 - half), min(W, u0 + half + 1)
    y0, y1 = max(0, v0 - half), min(H, v0 + half + 1)
    if x1 - x0 < 5 or y1 - y0 < 5:
        return None
    if depth_tolerance_px is None:
        # an object of size S pixels spans about d * S / f of disparity in depth
        depth_tolerance_px = max(1.5, 0.5 * disparity * size_px / view.f)
    rgb = view.left[y0:y1, x0:x1]
    rg, ssum = _chroma(rgb)
    seed_r = 2
    sl = (slice(max(0, v0 - y0 - seed_r), v0 - y0 + seed_r + 1), slice(max(0, u0 - x0 - seed_r), u0 - x0 + seed_r + 1))
    c0 = np.median(rg[sl].reshape(-1, 2), axis=0) if seed_chroma is None else np.asarray(seed_chroma, float)
    sat = float(np.hypot(c0[0] - 1 / 3, c0[1] - 1 / 3))
    if sat > 0.05:
        mask = _colour_mask(rg, ssum, c0, sat, chroma_tolerance, tints, tint_reach_px)
    else:
        # white, grey or black: brightness near the seed's and the object's depth
        bright = float(np.median(ssum[sl])) if seed_intensity is None else float(seed_intensity)
        mask = (ssum > 0.6 * bright) & (ssum < 1.6 * bright)
        if depth_check:
            mask &= _depth_consistent(view, (x0, y0, x1, y1), disparity, depth_tolerance_px, window, min_ncc)
        mask &= np.hypot(rg[..., 0] - 1 / 3, rg[..., 1] - 1 / 3) <= 0.05
    return _blob_at_seed(mask, rgb, (u0 - x0, v0 - y0), (x0, y0), size_px, fill_holes, classify)


def _depth_consistent(view: StereoView, box: tuple[int, int, int, int], disparity: float, tolerance_px: float,
                      window: int, min_ncc: float) -> NDArray[np.bool_]:
    """Pixels of the window ``box = (x0, y0, x1, y1)`` at the object's depth: the NCC between
    the left window and the right window at the disparities ``disparity +- tolerance_px``
    reaches ``min_ncc`` (and the left window has texture)."""
    x0, y0, x1, y1 = box
    W = view.gray_left.shape[1]
    L = view.gray_left[y0:y1, x0:x1]
    k = (window, window)
    muL = cv2.blur(L, k)
    sdL = np.sqrt(np.maximum(cv2.blur(L * L, k) - muL * muL, 0)) + 1e-3
    best = np.full(L.shape, -1.0, np.float32)
    dc = int(round(disparity))
    r = int(np.ceil(tolerance_px))
    for d in range(dc - r, dc + r + 1):
        if x0 - d < 0 or x1 - d > W:
            continue
        Rr = view.gray_right[y0:y1, x0 - d:x1 - d]
        muR = cv2.blur(Rr, k)
        sdR = np.sqrt(np.maximum(cv2.blur(Rr * Rr, k) - muR * muR, 0)) + 1e-3
        best = np.maximum(best, (cv2.blur(L * Rr, k) - muL * muR) / (sdL * sdR))
    return (best >= min_ncc) & (sdL >= 2.0)


def _colour_mask(rg: NDArray[np.float32], ssum: NDArray[np.float32], c0: NDArray[np.float64], sat: float,
                 chroma_tolerance: float, tints: bool, tint_reach_px: int) -> NDArray[np.bool_]:
    """A coloured object's pixels: its texture's shades share one chromaticity ``c0`` (and,
    with ``tints``, its colour mixed with white next to them)."""
    mask = np.hypot(rg[..., 0] - c0[0], rg[..., 1] - c0[1]) <= chroma_tolerance + 0.2 * sat
    mask &= ssum > 40
    if tints:
        # the lighter squares or stripes of a two-tone texture are the colour mixed with
        # white: their chromaticity lies on the segment from grey to the object's, nearer
        # grey; they join the object where they are at its depth
        o0 = np.asarray(c0, np.float32) - 1 / 3
        o = rg - np.float32(1 / 3)
        ratio = (o[..., 0] * o0[0] + o[..., 1] * o0[1]) / float(o0 @ o0)
        perp = np.abs(o[..., 0] * o0[1] - o[..., 1] * o0[0]) / float(np.linalg.norm(o0))
        tint = (ratio >= 0.3) & (ratio <= 1.4) & (perp <= chroma_tolerance) & ~mask & (ssum > 40)
        if tint.any():
            near = cv2.dilate(mask.astype(np.uint8), np.ones((2 * tint_reach_px + 1,) * 2, np.uint8)) > 0
            mask |= tint & near
    return mask


def _blob_at_seed(mask: NDArray[np.bool_], rgb: NDArray[np.uint8], seed: tuple[int, int], offset: tuple[int, int],
                  size_px: float, fill_holes: bool, classify: bool) -> Blob | None:
    """The connected part of ``mask`` (opened 3x3, closed 5x5) holding the ``seed`` pixel (or the
    nearest, within half the object's size), as a :class:`Blob` in image pixels (``offset``:
    the window's corner)."""
    su, sv = seed
    x0, y0 = offset
    m8 = cv2.morphologyEx(mask.astype(np.uint8), cv2.MORPH_OPEN, np.ones((3, 3), np.uint8))
    m8 = cv2.morphologyEx(m8, cv2.MORPH_CLOSE, np.ones((5, 5), np.uint8))
    n, lab, stats, cents = cv2.connectedComponentsWithStats(m8, connectivity=8)
    if n <= 1:
        return None
    li = int(lab[min(max(sv, 0), lab.shape[0] - 1), min(max(su, 0), lab.shape[1] - 1)])
    if li == 0:
        # the seed fell on a hole: the largest component near the seed
        yy, xx = np.mgrid[0:lab.shape[0], 0:lab.shape[1]]
        dist = np.where(lab > 0, (yy - sv) ** 2 + (xx - su) ** 2, 10 ** 9)
        j = np.argmin(dist)
        if dist.flat[j] > (0.5 * size_px + 4) ** 2:
            return None
        li = int(lab.flat[j])
    m = lab == li
    bx, by, bw, bh = [int(v) for v in stats[li, :4]]
    sub = m[by:by + bh, bx:bx + bw].astype(np.uint8)
    cnts, _ = cv2.findContours(np.pad(sub, 1), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    big = max(cnts, key=len)
    cnt = big.reshape(-1, 2) + np.array([bx - 1 + x0, by - 1 + y0])
    if fill_holes:
        # the silhouette is the outer contour filled (texture squares the colour test missed)
        filled = np.zeros((bh + 2, bw + 2), np.uint8)
        cv2.drawContours(filled, [big], -1, 1, -1)
        m = np.zeros_like(m)
        m[by:by + bh, bx:bx + bw] = filled[1:-1, 1:-1] > 0
        ys_, xs_ = np.nonzero(m)
        cents = cents.copy()
        cents[li] = (xs_.mean(), ys_.mean())
        stats = stats.copy()
        stats[li, 4] = len(xs_)
    vals = rgb[m]
    bright_half = vals[vals.sum(axis=1) >= np.median(vals.sum(axis=1))]
    col = np.median(bright_half, axis=0)
    return Blob(1, np.asarray(cents[li], float) + np.array([x0, y0]), int(stats[li, 4]),
                np.array([bx + x0, by + y0, bw, bh], np.int64), col.astype(float),
                classify_color(col), classify_shape(cnt) if classify else "", cnt.astype(np.int64))


def classify_blob(blob: Blob) -> Blob:
    """Fill in the shape class of a blob left unclassified (``shape == ""``, from
    :func:`segment_at` with ``classify=False``): :func:`classify_shape` of its contour, the same
    class ``classify=True`` gives. Returns the blob (changed in place)."""
    if blob.shape == "":
        blob.shape = classify_shape(blob.contour)
    return blob


def _chroma(rgb: NDArray[np.uint8]) -> tuple[NDArray[np.float32], NDArray[np.float32]]:
    f = rgb.astype(np.float32)
    s = f.sum(axis=2)
    return f[:, :, :2] / np.maximum(s, 1.0)[:, :, None], s


def object_seed(view: StereoView, cast: RayCast, span: int = 10, radius_m: float = 0.1,
                hit: int | None = None, saturated: bool = False,
                min_saturation: float = 0.035, min_samples: int = 2,
                ) -> tuple[NDArray[np.float64], NDArray[np.float64], float, float] | None:
    """Seed pixel, chromaticity, intensity and disparity of the object a :class:`RayCast` hit.

    The samples from the hit on (up to ``span`` of them) whose scene points lie within
    ``radius_m`` of the hit point are the object's surface along the ray; their median
    chromaticity and intensity describe it, and the sample closest to that colour is the seed.

    Parameters
    ----------
    view : StereoView
    cast : RayCast
    span : int
        Samples examined from the hit on.
    radius_m : float
        Their scene points lie within this distance of the hit point, m.
    hit : int, optional
        Sample index of the hit (default: ``cast.hit``, the first one).
    saturated : bool
        Only the samples whose chromaticity is at least ``min_saturation`` from grey describe
        the object (a two-tone object hit on its white stripes or squares, or at the edge of a
        white stand or the background); None when fewer than ``min_samples`` are.
    min_saturation : float
        Chromaticity distance from grey of a coloured sample (r, g units).
    min_samples : int
        Fewest coloured samples with ``saturated=True``.

    Returns
    -------
    (uv (2,), chroma (2,), intensity, disparity) or None without a hit.
    """
    h = cast.hit if hit is None else int(hit)
    if h < 0 or h >= len(cast.ts) or not np.isfinite(cast.disparity[h]):
        return None
    H = cast.points[h]
    idx = [i for i in range(h, min(len(cast.ts), h + span + 1))
           if np.isfinite(cast.disparity[i]) and np.linalg.norm(cast.points[i] - H) < radius_m]
    ij = np.round(cast.uv[idx]).astype(int)
    rgb = view.left[ij[:, 1], ij[:, 0]].astype(np.float64)
    ssum = rgb.sum(axis=1)
    rg = rgb[:, :2] / np.maximum(ssum, 1.0)[:, None]
    if saturated:
        keep = np.hypot(rg[:, 0] - 1 / 3, rg[:, 1] - 1 / 3) >= min_saturation
        if int(keep.sum()) < min_samples:
            return None
        idx = [i for i, k in zip(idx, keep) if k]
        rg, ssum = rg[keep], ssum[keep]
    c0 = np.median(rg, axis=0)
    k = int(np.argmin(np.linalg.norm(rg - c0, axis=1)))
    return cast.uv[idx[k]].copy(), c0, float(np.median(ssum)), float(cast.disparity[idx[k]])


# --------------------------------------------------------------------------------------------
# Objects in 3D, and the object whose line of sight passes through the hand
# --------------------------------------------------------------------------------------------
@dataclass
class Object3D:
    """A candidate object located in 3D from its silhouettes in both rectified views.

    Attributes
    ----------
    blob : Blob
        The left silhouette (rectified left pixels).
    uv_right : (2,) float
        Its centroid in the rectified right image.
    center : (3,) float
        Triangulated silhouette centroids (very nearly the object's centre), rectified left
        frame, metres.
    """

    blob: Blob
    uv_right: NDArray[np.float64]
    center: NDArray[np.float64]
    _detail: Any = field(default=None, repr=False, compare=False)

    def describe(self) -> Blob:
        """The blob with its median colour, colour name, outer contour and shape class filled
        in (:func:`objects_3d` with ``classify=False`` leaves them to this call)."""
        if self._detail is not None:
            rgb, cnt, k, off = self._detail()
            self.blob.color_rgb = rgb
            self.blob.color_name = classify_color(rgb)
            self.blob.shape = classify_shape(cnt * k)
            self.blob.contour = (cnt * k + int(off)).astype(np.int64)
            self._detail = None
        return self.blob


def objects_3d(
    view: StereoView,
    exclude: ArrayLike | None = None,
    roi: tuple[int, int, int, int] | None = None,
    disparity_range: tuple[float, float] | None = None,
    scale: int = 2,
    min_area_px: int = 40,
    classify: bool = True,
) -> list[Object3D]:
    """Saturated colour objects of a rectified pair, located in 3D (half resolution: speed).

    The rectified left image (shrunk ``scale`` times) is segmented with
    :func:`segment_objects`, the blobs are matched in the shrunk right image with
    :func:`match_blobs` (epipolar lines are rows) and their centroids triangulated: silhouette
    centroids of both views are the projections of (very nearly) the object's centre.

    Parameters
    ----------
    view : StereoView
    exclude : (H, W) bool, optional
        Rectified left pixels that are not objects (the person).
    roi : (x, y, w, h), optional
        Part of the rectified left image searched, full-resolution pixels.
    disparity_range : (d_min, d_max), optional
        Full-resolution disparities accepted, pixels.
    scale : int
        Shrinking factor (1: full resolution).
    min_area_px : int
        Smallest blob, full-resolution pixels.
    classify : bool
        Describe every blob (median colour, colour name, contour, shape class); False leaves
        that to :meth:`Object3D.describe` (speed: the caller describes the object it keeps).

    Returns
    -------
    list of Object3D (blobs in full-resolution rectified left pixels)
    """
    k = int(scale)
    if k < 1:
        raise InputError(f"scale must be >= 1, got {scale}")
    H, W = view.gray_left.shape
    # the searched band of the pair (the ROI, and for the right image its columns shifted by
    # the disparity range), cut on the k-pixel grid and shrunk
    fx0, fy0, fx1, fy1 = 0, 0, W, H
    if roi is not None:
        rx, ry, rw, rh = [int(v) for v in roi]
        fx0, fy0, fx1, fy1 = max(0, rx), max(0, ry), min(W, rx + rw), min(H, ry + rh)
    d_lo, d_hi = (0.0, float(W)) if disparity_range is None else (float(disparity_range[0]), float(disparity_range[1]))
    fx0, fy0 = fx0 // k * k, fy0 // k * k
    rx0 = int(max(0, fx0 - d_hi - 2 * k)) // k * k
    fx1, fy1 = fx0 + (fx1 - fx0) // k * k, fy0 + (fy1 - fy0) // k * k
    if fx1 - fx0 < 3 * k or fy1 - fy0 < 3 * k:
        return []

    def shrink(im: NDArray[Any], x0: int, interp: int) -> NDArray[Any]:
        part = np.ascontiguousarray(im[fy0:fy1, x0:fx1])
        if k == 1:
            return part
        return cv2.resize(part, ((fx1 - x0) // k, (fy1 - fy0) // k), interpolation=interp)

    L = shrink(view.left, fx0, cv2.INTER_AREA)
    R = shrink(view.right, rx0, cv2.INTER_AREA)
    ex = None if exclude is None else shrink(np.asarray(exclude, np.uint8), fx0, cv2.INTER_NEAREST).astype(bool)
    amin = max(6, min_area_px // (k * k))
    # components in shrunk-band pixels, moved to shrunk-image pixels
    left = [(b, c + np.array([fx0 // k, fy0 // k]), box + np.array([fx0 // k, fy0 // k, 0, 0]), a, det)
            for b, c, box, a, det in _hue_pair_components(L, ex, (0, 0, L.shape[1], L.shape[0]), amin)]
    if not left:
        return []
    d_lo, d_hi = d_lo / k, d_hi / k
    right = [(b, c + np.array([rx0 // k, fy0 // k]), box, a, det)
             for b, c, box, a, det in _hue_pair_components(R, None, (0, 0, R.shape[1], R.shape[0]), max(4, amin // 3))]
    shift = np.array([fx0 // k, fy0 // k])
    out: list[Object3D] = []
    off = 0.5 * (k - 1)  # small pixel centre -> full-resolution pixel centre
    for pair, cl, box, area, detail in left:
        best, best_cost = None, np.inf
        for pair_r, cr, box_r, area_r, _ in right:
            if pair_r != pair:
                continue
            d = float(cl[0] - cr[0])
            dv = abs(float(cl[1] - cr[1]))
            if not d_lo - 2 <= d <= d_hi + 2 or dv > max(3.0, 0.25 * box[3]):
                continue
            cost = abs(np.log(area_r / area)) + dv / max(box[3], 1)
            if cost < best_cost:
                best, best_cost = cr, cost
        if best is None or best_cost > 1.2:
            continue
        uvl = cl * k + off
        uvr = np.array([best[0], cl[1]]) * k + off
        d = float(uvl[0] - uvr[0])
        if d <= 0:
            continue
        def full_detail(detail: Any = detail) -> tuple[NDArray[np.float64], NDArray[np.int64], int, float]:
            rgb, cnt = detail()
            return rgb, cnt + shift, k, off

        blob = Blob(len(out) + 1, uvl, int(area * k * k), np.asarray(box, np.int64) * k, np.zeros(3), "", "",
                    np.zeros((0, 2), np.int64))
        ob = Object3D(blob, uvr, view.point(uvl, d)[0], full_detail)
        if classify:
            ob.describe()
        out.append(ob)
    return out


def _hue_pair_components(
    rgb: NDArray[np.uint8], exclude: NDArray[np.bool_] | None, roi: tuple[int, int, int, int], min_area_px: int,
) -> list[tuple[int, NDArray[np.float64], NDArray[np.int64], int, Any]]:
    """Connected components of saturated pixels in each pair of neighbouring hue bins (12 bins:
    shading of one object spans two; objects of different colours that touch stay apart).

    Returns (pair index, centroid (2,), box [x, y, w, h], area, detail) per component, image
    pixels, ``detail()`` giving its median colour (3,) and outer contour (K, 2) (computed on
    demand); components may overlap between neighbouring pairs."""
    x0, y0, x1, y1 = roi
    if x1 - x0 < 3 or y1 - y0 < 3:
        return []
    sub = np.ascontiguousarray(rgb[y0:y1, x0:x1])
    hsv = cv2.cvtColor(sub, cv2.COLOR_RGB2HSV_FULL)
    sat = (hsv[:, :, 1] >= 70) & (hsv[:, :, 2] >= 45)
    if exclude is not None:
        sat &= ~np.asarray(exclude, bool)[y0:y1, x0:x1]
    hb = (hsv[:, :, 0].astype(np.int32) * 12 + 128) // 256 % 12
    k3 = np.ones((3, 3), np.uint8)
    out = []
    counts = np.bincount(hb[sat], minlength=12)
    for b in range(12):
        if int(counts[b] + counts[(b + 1) % 12]) < min_area_px:
            continue
        m = (sat & ((hb == b) | (hb == (b + 1) % 12))).astype(np.uint8)
        m = cv2.morphologyEx(m, cv2.MORPH_OPEN, k3)
        n, lab, stats, cents = cv2.connectedComponentsWithStats(m, connectivity=8)
        for i in range(1, n):
            if stats[i, 4] < min_area_px:
                continue
            bx, by, bw, bh = [int(v) for v in stats[i, :4]]

            def detail(lab: NDArray[np.int32] = lab, i: int = i, bx: int = bx, by: int = by, bw: int = bw,
                       bh: int = bh) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
                sm = lab[by:by + bh, bx:bx + bw] == i
                cnts, _ = cv2.findContours(np.pad(sm.astype(np.uint8), 1), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
                cnt = max(cnts, key=len).reshape(-1, 2) + np.array([bx - 1 + x0, by - 1 + y0])
                col = np.median(sub[by:by + bh, bx:bx + bw][sm], axis=0).astype(np.float64)
                return col, cnt.astype(np.int64)

            out.append((b, np.asarray(cents[i], float) + np.array([x0, y0]),
                        np.array([bx + x0, by + y0, bw, bh], np.int64), int(stats[i, 4]), detail))
    return out


def pointed_through_hand(
    view: StereoView,
    eye: ArrayLike,
    objects: list[Object3D],
    hand_left: ArrayLike,
    hand_right: ArrayLike,
    reach_m: tuple[float, float] = (0.25, 1.0),
    step_m: float = 0.005,
    tolerance_px: float = 0.5,
    min_beyond_m: float = 0.1,
) -> list[tuple[int, float, float, float]]:
    """The objects whose line of sight from the eye passes through the hand in both views.

    The eye's ray to an object's centre is sampled from ``reach_m[0]`` to ``reach_m[1]`` from
    the eye; at each sample, the distances (pixels) of its projections in the rectified left and
    right images to the hand's silhouettes are taken, and the larger of the two is the ray's
    miss there. An object is pointed through the hand when its smallest miss is at most
    ``tolerance_px`` (the fingertip lies on that ray, inside both silhouettes) and it is at
    least ``min_beyond_m`` beyond that point.

    Parameters
    ----------
    view : StereoView
    eye : (3,) the eye, rectified left frame, metres
    objects : list of Object3D
    hand_left, hand_right : (H, W) bool
        The hand's silhouette in the rectified left and right images.
    reach_m : (float, float)
        Eye-to-fingertip distances searched, metres.
    step_m : float
        Sampling step along the ray, metres.
    tolerance_px : float
        Largest miss accepted, pixels.
    min_beyond_m : float
        The object must be this much farther from the eye than the hand's far end, metres.

    Returns
    -------
    list of (index in ``objects``, miss px, s_in m, s_out m), ordered by the miss: ``s_in``
    and ``s_out`` bound the samples inside both silhouettes (within the tolerance).
    """
    E = np.asarray(eye, float).reshape(3)
    hl = np.asarray(hand_left, bool)
    hr = np.asarray(hand_right, bool)
    if not hl.any() or not hr.any():
        return []
    H, W = hl.shape
    pad = int(np.ceil(tolerance_px)) + 2

    def crop_dt(m: NDArray[np.bool_]) -> tuple[NDArray[np.float32], int, int]:
        # distance to the silhouette, in its padded bounding box only (inf outside)
        pts = cv2.findNonZero(m.view(np.uint8)).reshape(-1, 2)
        xs, ys = pts[:, 0], pts[:, 1]
        x0, y0 = max(int(xs.min()) - pad, 0), max(int(ys.min()) - pad, 0)
        x1, y1 = min(int(xs.max()) + pad + 1, W), min(int(ys.max()) + pad + 1, H)
        full = np.full((H, W), np.inf, np.float32)
        full[y0:y1, x0:x1] = cv2.distanceTransform((~m[y0:y1, x0:x1]).astype(np.uint8), cv2.DIST_L2, 3)
        return full, x0, y0

    dtl = crop_dt(np.ascontiguousarray(hl))[0]
    dtr = crop_dt(np.ascontiguousarray(hr))[0]
    s = np.arange(reach_m[0], reach_m[1] + 1e-9, step_m)
    fB = view.f * view.baseline
    out: list[tuple[int, float, float, float]] = []
    for i, ob in enumerate(objects):
        u = ob.center - E
        n = float(np.linalg.norm(u))
        if n < 1e-6:
            continue
        u = u / n
        P = E[None, :] + s[:, None] * u[None, :]
        okz = P[:, 2] > 0.05
        if not okz.any():
            continue
        uvl = view.project_rect(P[okz])
        uvr = uvl - np.column_stack([fB / P[okz, 2], np.zeros(int(okz.sum()))])
        il = np.round(uvl).astype(int)
        ir = np.round(uvr).astype(int)
        inside = ((il[:, 0] >= 0) & (il[:, 0] < W) & (il[:, 1] >= 0) & (il[:, 1] < H)
                  & (ir[:, 0] >= 0) & (ir[:, 0] < W) & (ir[:, 1] >= 0) & (ir[:, 1] < H))
        if not inside.any():
            continue
        miss = np.full(len(il), np.inf)
        q = inside
        miss[q] = np.maximum(dtl[il[q, 1], il[q, 0]], dtr[ir[q, 1], ir[q, 0]])
        m = float(miss.min())
        if m > tolerance_px:
            continue
        ss = s[okz][miss <= tolerance_px]
        if n < float(ss.max()) + min_beyond_m:
            continue
        out.append((i, m, float(ss.min()), float(ss.max())))
    out.sort(key=lambda x: x[1])
    return out
