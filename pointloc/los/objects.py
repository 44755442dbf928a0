"""Chapter 3 - object candidates: saturated, colour-uniform blobs with a colour name and a shape
class, the first one a 2D ray meets, and an object's blob matched to the right view and
triangulated to its 3D centre.

Part of :mod:`pointloc.los`; notebook ``notebooks/03-line-of-sight.ipynb``.
Pixels are (u, v) floats; 3D points are metres in the left camera frame.
"""
from __future__ import annotations

from dataclasses import dataclass
from collections.abc import Sequence
from typing import Any

import cv2
import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import DegenerateError
from ..features import as_rgb
from ..skin import components
from .lines import Ray2D

__all__ = ["COLOR_NAMES", "OBJECT_COLOR_NAMES", "Blob", "classify_color", "classify_shape", "segment_objects",
           "first_object_on_ray", "blobs_near_ray", "match_blobs", "object_center_3d"]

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
    # the two lines' least-squares residuals from prefix sums (samples 0..j and j..end share j)
    js = np.unique(np.linspace(2, len(t) - 3, 12).astype(int))
    c = [np.concatenate([[0.0], np.cumsum(q)]) for q in (np.ones_like(t), t, t * t, ys, t * ys, ys * ys)]
    res = _line_residual([q[js + 1] for q in c]) + _line_residual([q[-1] - q[js] for q in c])
    best_v = float(np.sqrt(np.maximum(res, 0.0) / len(t)).min())
    return bulge, r_quad, best_v


def _line_residual(sums: list[NDArray[np.float64]]) -> NDArray[np.float64]:
    """Sum of squared residuals of the least-squares lines ``y = a t + b`` of point sets given by
    their sums ``(n, St, Stt, Sy, Sty, Syy)`` (arrays, one entry per set)."""
    n, st, stt, sy, sty, syy = sums
    vt = stt - st * st / n
    cov = sty - st * sy / n
    vy = syy - sy * sy / n
    return vy - np.where(vt > 1e-12, cov * cov / np.where(vt > 1e-12, vt, 1.0), 0.0)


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
        n, lab, stats, cents = components(mb)
        for i in range(1, n):
            if stats[i, 4] < min_area_px:
                continue
            m = lab == i
            labels[y0:y1, x0:x1][m] = nxt
            nxt += 1
    # neighbouring hue bins of one object (shading) are merged by re-labelling the union
    union = (labels > 0).astype(np.uint8)
    union = cv2.morphologyEx(union, cv2.MORPH_CLOSE, k3)
    n, lab, stats, cents = components(union)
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
