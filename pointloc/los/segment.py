"""Chapter 3 - the object where the ray hits: its seed (:func:`object_seed`), the blob grown from
it in the rectified pair (:func:`segment_at`), objects in 3D, and the object whose line of sight
passes through the hand (:func:`pointed_through_hand`).

Part of :mod:`pointloc.los`; notebook ``notebooks/03-line-of-sight.ipynb``.
Pixels are (u, v) floats; 3D points are metres in the (rectified) left camera frame.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import cv2
import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError
from ..features import mask_pixels
from ..skin import components
from .objects import Blob, classify_color, classify_shape
from .stereo import RayCast, StereoView

__all__ = ["segment_at", "classify_blob", "object_seed", "Object3D", "objects_3d", "pointed_through_hand"]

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
    n, lab, stats, cents = components(m8)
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
        ys_, xs_ = mask_pixels(m)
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
    s = f[:, :, 0] + f[:, :, 1] + f[:, :, 2]  # exact (integers), faster than a sum over the channels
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
    by_pair: dict[int, list[tuple[NDArray[np.float64], float]]] = {}
    for pair_r, cr, _, area_r, _ in right:  # the right components of each hue pair, in order
        by_pair.setdefault(pair_r, []).append((cr, area_r))
    for pair, cl, box, area, detail in left:
        best, best_cost = None, np.inf
        for cr, area_r in by_pair.get(pair, ()):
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
    hb8 = np.where(sat, hb, 255).astype(np.uint8)  # 255: not saturated
    k3 = np.ones((3, 3), np.uint8)
    out = []
    counts = np.bincount(hb[sat], minlength=12)
    for b in range(12):
        if int(counts[b] + counts[(b + 1) % 12]) < min_area_px:
            continue
        m = cv2.inRange(hb8, b, b + 1) if b < 11 else cv2.inRange(hb8, 11, 11) | cv2.inRange(hb8, 0, 0)
        # the pair's pixels' box with 2 px of margin (the opening and the components of the
        # whole mask are those of this part)
        px, py, pw, ph = cv2.boundingRect(m)  # of the nonzero pixels
        bx0, by0 = max(px - 2, 0) // 2 * 2, max(py - 2, 0) // 2 * 2  # even: the same label order
        bx1, by1 = min(px + pw + 2, m.shape[1]), min(py + ph + 2, m.shape[0])
        part = cv2.morphologyEx((m[by0:by1, bx0:bx1] > 0).astype(np.uint8), cv2.MORPH_OPEN, k3)
        n, lab_p, stats, cents = components(part)
        if n <= 1:
            continue
        stats[:, 0] += bx0
        stats[:, 1] += by0
        cents = cents + np.array([bx0, by0], float)
        for i in range(1, n):
            if stats[i, 4] < min_area_px:
                continue
            bx, by, bw, bh = [int(v) for v in stats[i, :4]]

            def detail(lab: NDArray[np.int32] = lab_p, i: int = i, bx: int = bx, by: int = by, bw: int = bw,
                       bh: int = bh, ox: int = bx0, oy: int = by0) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
                sm = lab[by - oy:by - oy + bh, bx - ox:bx - ox + bw] == i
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
