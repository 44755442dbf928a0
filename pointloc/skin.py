"""Chapter 2 - skin: the report's fixed thresholds, a skin model learnt from the face, the
boundary check, and the pointing hand's skin blob.

Notebook: ``notebooks/02-feature-detection.ipynb``; chapter text:
``docs/chapters/02-feature-detection.md``. The face and the eye are :mod:`pointloc.features`';
the fingertip in the image is :mod:`pointloc.fingertip`'s.

The report segmented skin with fixed YCbCr/HSV thresholds (:func:`skin_mask_report`) and
dropped skin-coloured background blobs with a boundary check (:func:`boundary_check`). Here an
adaptive skin model (:class:`SkinModel`), a Gaussian in normalised (r, g) chromaticity learnt
from the detected face (:func:`fit_skin_model`), makes lighting and skin tone matter less, and
the pointing hand is chosen among skin blobs below the face and within a radius of it, for
either arm (:func:`find_hand`).

Pixels are (u, v) = (column, row) floats; boxes ``[x, y, w, h]`` integers; images (H, W, 3)
uint8 RGB.
"""
from __future__ import annotations

import threading
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any, Iterator

import cv2
import numpy as np
from numpy.typing import ArrayLike, NDArray

from .errors import InputError
from .features import as_rgb

__all__ = [
    "REPORT_CR_RANGES",
    "REPORT_HUE_RANGE",
    "SkinModel",
    "Hand",
    "skin_mask_report",
    "fit_skin_model",
    "skin_mask_adaptive",
    "shared_distances",
    "boundary_check",
    "skin_in_roi",
    "complete_hand_mask",
    "person_mask",
    "clothes_color",
    "find_hand",
    "components",
]

#: The report's two Cr (YCbCr, 0..255 scale) ranges for skin.
REPORT_CR_RANGES: dict[str, tuple[float, float]] = {"narrow": (140.0, 165.0), "wide": (140.0, 195.0)}
#: The report's HSV hue range for skin (hue scaled to 0..1).
REPORT_HUE_RANGE: tuple[float, float] = (0.01, 0.1)


def components(mask: NDArray[Any]) -> tuple[int, NDArray[np.int32], NDArray[np.int32], NDArray[np.float64]]:
    """``cv2.connectedComponentsWithStats(mask, connectivity=8)`` by Grana's block-based
    algorithm (``cv2.CCL_GRANA``): the same labels, statistics and centroids as OpenCV's
    default for 8-connectivity (Spaghetti, also scanning 2x2 blocks), at about a third of its
    time when statistics are asked for (OpenCV 5.1, one thread).

    Parameters
    ----------
    mask : (H, W) uint8 (or a bool mask viewed as uint8); nonzero pixels are foreground

    Returns
    -------
    n, labels (H, W) int32, stats (n, 5) int32, centroids (n, 2) float
    """
    return cv2.connectedComponentsWithStatsWithAlgorithm(mask, 8, cv2.CV_32S, cv2.CCL_GRANA)


def _roi_components(mask: NDArray[np.bool_], roi: tuple[int, int, int, int]) -> tuple[int, NDArray[np.int32], NDArray[np.int32], NDArray[np.float64]]:
    """``cv2.connectedComponentsWithStats`` (8-connected) of a full-size mask that is empty
    outside ``roi`` = (x0, y0, x1, y1): labels of the ROI only, stats and centroids in full-image
    pixels (the same components as the full mask's, at the ROI's cost)."""
    x0, y0, x1, y1 = roi
    n, lab, stats, cents = components(np.ascontiguousarray(mask[y0:y1, x0:x1]).view(np.uint8))
    stats = stats.copy()
    stats[:, 0] += x0
    stats[:, 1] += y0
    return n, lab, stats, cents + np.array([x0, y0], float)


def _roi_label_mask(shape: tuple[int, int], lab: NDArray[np.int32], roi: tuple[int, int, int, int], i: int) -> NDArray[np.bool_]:
    """Full-size (H, W) mask of ROI label ``i`` (see :func:`_roi_components`)."""
    x0, y0, x1, y1 = roi
    out = np.zeros(shape, bool)
    out[y0:y1, x0:x1] = lab == i
    return out


def skin_mask_report(
    image: ArrayLike,
    cr_range: tuple[float, float] | str = "narrow",
    hue_range: tuple[float, float] = REPORT_HUE_RANGE,
) -> NDArray[np.bool_]:
    """The report's fixed-threshold skin mask: YCbCr Cr in range and HSV hue in range.

    Parameters
    ----------
    image : (H, W, 3) uint8 RGB
    cr_range : (lo, hi) or {"narrow", "wide"}
        Cr bounds on the 0..255 scale; the report used [140, 165] ("narrow") or [140, 195]
        ("wide").
    hue_range : (lo, hi)
        HSV hue bounds on the 0..1 scale (report: [0.01, 0.1]).

    Returns
    -------
    (H, W) bool
    """
    rgb = as_rgb(image)
    lo, hi = REPORT_CR_RANGES[cr_range] if isinstance(cr_range, str) else cr_range
    ycc = cv2.cvtColor(rgb, cv2.COLOR_RGB2YCrCb)
    cr = ycc[:, :, 1]
    hsv = cv2.cvtColor(rgb, cv2.COLOR_RGB2HSV_FULL)  # hue 0..255 for 0..1 turn
    hue = hsv[:, :, 0].astype(np.float32) / 256.0
    return (cr >= lo) & (cr <= hi) & (hue >= hue_range[0]) & (hue <= hue_range[1])


def _chromaticity(rgb: NDArray[np.uint8]) -> tuple[NDArray[np.float32], NDArray[np.float32], NDArray[np.float32]]:
    """Normalised chromaticity planes r and g (H, W) in 0..1 and the intensity R + G + B (H, W).

    The planes are computed one by one (a reduction over the colour axis is four times slower
    on a whole frame); the sum of three integers is exact in float32, so the values equal those
    of an (H, W, 2) computation bit for bit.
    """
    f0, f1 = rgb[:, :, 0].astype(np.float32), rgb[:, :, 1].astype(np.float32)
    s = f0 + f1
    s += rgb[:, :, 2]
    den = np.maximum(s, 1.0)
    f0 /= den
    f1 /= den
    return f0, f1, s


@dataclass(frozen=True)
class SkinModel:
    """Gaussian skin-colour model in normalised (r, g) chromaticity, learnt from the face.

    Chromaticity ``r = R / (R + G + B)``, ``g = G / (R + G + B)`` does not change when the light
    gets brighter or dimmer (a gain on all three channels), unlike YCbCr's Cr and Cb, so a hand in
    the shade of the arm keeps the face's colour.

    Attributes
    ----------
    mean : (2,) float, (r, g) in 0..1
    cov : (2, 2) float
    threshold : float
        Largest Mahalanobis distance accepted as skin.
    min_intensity, max_intensity : float
        Range of R + G + B (0..765) accepted: chroma is noise in deep shadow, and a bright
        beige wall has the chromaticity of skin but not its brightness (the bounds are set
        from the face, loosely enough for a hand in light or shade).
    """

    mean: NDArray[np.float64]
    cov: NDArray[np.float64]
    threshold: float = 2.5
    min_intensity: float = 60.0
    max_intensity: float = 765.0

    def mahalanobis(self, image: ArrayLike) -> NDArray[np.float32]:
        """Mahalanobis distance (H, W) of every pixel's chromaticity to the model.

        float32 throughout, in place: ``c00 d0^2 + 2 c01 d0 d1 + c11 d1^2`` summed in that
        order (the same values bit for bit as the plain expression, with fewer temporaries)."""
        r, g, s = _chromaticity(as_rgb(image))
        mean = self.mean.astype(np.float32)
        r -= mean[0]
        g -= mean[1]
        d0, d1 = r, g
        ci = np.linalg.inv(self.cov).astype(np.float32)
        m2 = np.multiply(d0, d0)
        m2 *= ci[0, 0]
        t = np.multiply(d0, 2 * ci[0, 1])
        t *= d1
        m2 += t
        np.multiply(d1, d1, out=t)
        t *= ci[1, 1]
        m2 += t
        np.maximum(m2, 0, out=m2)
        np.sqrt(m2, out=m2)
        m2[(s < self.min_intensity) | (s > self.max_intensity)] = np.inf
        return m2


def fit_skin_model(
    image: ArrayLike,
    face_box: ArrayLike,
    threshold: float = 2.5,
    min_sigma: float = 0.008,
    intensity_range: tuple[float, float] = (0.45, 1.85),
) -> SkinModel:
    """Learn a :class:`SkinModel` from the central part of the detected face.

    The central ellipse of the face box (cheeks, nose, forehead) is sampled; pixels that are
    very dark or very bright (eyes, hair, highlights) and pixels far from the robust chroma
    median (lips, eyebrows) are dropped before the mean and covariance are estimated.

    Parameters
    ----------
    image : (H, W, 3) uint8 RGB
    face_box : (4,) ``[x, y, w, h]``
    threshold : float
        Mahalanobis distance accepted as skin.
    min_sigma : float
        Standard-deviation floor on each chromaticity axis, so a very uniform face still
        accepts the hand's slightly different shading.
    intensity_range : (lo, hi)
        Accepted R + G + B as multiples of the face's median.

    Returns
    -------
    SkinModel
    """
    rgb = as_rgb(image)
    x, y, w, h = [int(v) for v in np.asarray(face_box).reshape(4)]
    H, W = rgb.shape[:2]
    x0, x1 = max(0, x + w // 5), min(W, x + w - w // 5)
    y0, y1 = max(0, y + h // 5), min(H, y + h - h // 8)
    if x1 - x0 < 3 or y1 - y0 < 3:
        raise InputError(f"face_box {[x, y, w, h]} is too small or outside the image")
    r, g, s = _chromaticity(rgb[y0:y1, x0:x1])
    rg = np.stack([r, g], axis=-1)
    yy, xx = np.mgrid[0:rg.shape[0], 0:rg.shape[1]]
    ell = (((xx - (rg.shape[1] - 1) / 2) / (rg.shape[1] / 2)) ** 2
           + ((yy - (rg.shape[0] - 1) / 2) / (rg.shape[0] / 2)) ** 2) <= 1.0
    sel = ell & (s > np.percentile(s[ell], 15)) & (s < np.percentile(s[ell], 97))
    c = rg[sel].astype(np.float64)
    if len(c) < 10:
        c = rg.reshape(-1, 2).astype(np.float64)
    med = np.median(c, axis=0)
    mad = np.median(np.abs(c - med), axis=0) * 1.4826 + 1e-3
    c = c[np.all(np.abs(c - med) <= 3.0 * mad, axis=1)]
    mean = c.mean(axis=0)
    cov = np.cov(c.T) if len(c) > 2 else np.zeros((2, 2))
    cov = cov + np.eye(2) * min_sigma ** 2
    med_s = float(np.median(s[sel])) if sel.any() else float(np.median(s))
    return SkinModel(mean, cov, float(threshold), float(max(45.0, intensity_range[0] * med_s)),
                     float(min(765.0, intensity_range[1] * med_s)))


class _ThreadCache(threading.local):
    """The skin caches of one thread (each thread that locates keeps its own entries and
    scope, so one thread's plain images are never kept or dropped by another's block)."""

    def __init__(self) -> None:
        self.distances: list[Any] = []  # (image, key, distance), newest first
        self.scope = 0  # depth of nested shared_distances() blocks
        self.right_skin: list[Any] = []  # pointloc.fingertip's right-image components


_CACHE = _ThreadCache()


@contextmanager
def shared_distances() -> Iterator[None]:
    """Within the block, :func:`skin_in_roi` and :func:`complete_hand_mask` share the skin
    distances of a region of a plain image (:func:`_roi_distance`); the entries of plain images
    are dropped when the block ends (the caller's buffer may change afterwards). Rectified
    images (:class:`pointloc.los.RectifiedImage`, never written after their warp) share them
    always."""
    c = _CACHE
    c.scope += 1
    try:
        yield
    finally:
        c.scope -= 1
        if not c.scope:
            c.distances = [e for e in c.distances if not isinstance(e[0], np.ndarray)]
            c.right_skin = [e for e in c.right_skin if not isinstance(e[0], np.ndarray)]


def _roi_distance(rgb: Any, roi: tuple[int, int, int, int], model: SkinModel) -> NDArray[np.float32]:
    """``model.mahalanobis`` of ``rgb[y0:y1, x0:x1]`` (``roi = (x0, y0, x1, y1)``), the last
    three results kept: within one :func:`pointloc.pipeline.locate` the same region is
    thresholded several times (the model's tight core retried, the finger completed at a looser
    threshold), and the distance does not depend on the threshold. Kept for rectified images,
    and for plain ones inside :func:`shared_distances`; the cache holds the image itself
    (compared by identity, so an entry can never be taken for another image) and the model's
    colour and intensity bounds (compared by value). The entries are the calling thread's
    (:class:`_ThreadCache`). Do not write into the result."""
    key = (tuple(int(v) for v in roi), model.mean.tobytes(), model.cov.tobytes(),
           float(model.min_intensity), float(model.max_intensity))
    c = _CACHE
    for im, k, val in c.distances:
        if im is rgb and k == key:
            return val
    x0, y0, x1, y1 = roi
    val = model.mahalanobis(rgb[y0:y1, x0:x1])
    if c.scope or not isinstance(rgb, np.ndarray):
        c.distances = [(rgb, key, val)] + c.distances[:2]
    return val


def skin_mask_adaptive(image: ArrayLike, model: SkinModel) -> NDArray[np.bool_]:
    """Skin mask (H, W) bool from a :class:`SkinModel` (Mahalanobis distance <= threshold)."""
    return model.mahalanobis(image) <= model.threshold


def boundary_check(
    mask: ArrayLike,
    min_area_px: int = 30,
    border_px: int = 1,
    image: ArrayLike | None = None,
    max_ring_similarity: float = 0.75,
    offset: tuple[int, int] = (0, 0),
    image_shape: tuple[int, int] | None = None,
) -> NDArray[np.bool_]:
    """The report's boundary check: drop skin-coloured blobs that belong to the background.

    A blob is dropped when it touches the image border (the background continues beyond the
    frame), when it is smaller than ``min_area_px``, or - given the image - when the ring just
    outside it is skin-coloured too on more than ``max_ring_similarity`` of its length under
    the same fixed thresholds (a skin-tone wall or floor region with no boundary of its own, the
    report's Figure 5).

    Parameters
    ----------
    mask : (H, W) bool
    min_area_px : int
    border_px : int
        Width of the image border a blob must not touch.
    image : (H, W, 3) uint8 RGB, optional
    max_ring_similarity : float
    offset, image_shape : (x0, y0) and (H, W), optional
        When ``mask`` is a window of a larger image: the window's top-left corner and the
        image's size (only the image's own border counts).

    Returns
    -------
    (H, W) bool, the mask without the dropped blobs.
    """
    m = np.asarray(mask, bool)
    n, lab, stats, _ = components(m.astype(np.uint8))
    H, W = m.shape
    ox, oy = offset
    IH, IW = (H, W) if image_shape is None else image_shape
    # big enough and off the image's border, all components at once
    bx, by = stats[:, 0] + ox, stats[:, 1] + oy
    keep = ((stats[:, 4] >= min_area_px) & (bx >= border_px) & (by >= border_px)
            & (bx + stats[:, 2] <= IW - border_px) & (by + stats[:, 3] <= IH - border_px))
    keep[0] = False
    if image is not None:
        wide = skin_mask_report(image, "wide", (0.0, 0.14))
        for i in np.flatnonzero(keep):
            x, y, w, h, _ = stats[i]
            x0, y0, x1, y1 = max(0, x - 3), max(0, y - 3), min(W, x + w + 3), min(H, y + h + 3)
            blob = (lab[y0:y1, x0:x1] == i).astype(np.uint8)
            ring = cv2.dilate(blob, np.ones((5, 5), np.uint8)).astype(bool) & ~blob.astype(bool)
            if ring.any() and float(wide[y0:y1, x0:x1][ring].mean()) > max_ring_similarity:
                keep[i] = False
    return keep[lab]


def _skin_roi(rgb: NDArray[np.uint8], face_box: ArrayLike, radius_faces: float) -> tuple[int, int, int, int]:
    x, y, w, h = [int(v) for v in np.asarray(face_box).reshape(4)]
    H, W = rgb.shape[:2]
    r = int(radius_faces * w)
    return max(0, x + w // 2 - r), max(0, y - h // 2), min(W, x + w // 2 + r), min(H, y + h // 2 + r)


def skin_in_roi(
    rgb: NDArray[np.uint8],
    roi: tuple[int, int, int, int],
    model: SkinModel | None,
    face_w: int,
    edge_threshold: float | None = None,
) -> NDArray[np.bool_]:
    """Skin mask (H, W) of the whole image, computed inside ``roi = (x0, y0, x1, y1)`` only.

    Uses ``model`` (adaptive) or, when None, the report's narrow thresholds. With
    ``edge_threshold``, pixels on strong grey-level edges are removed before the blobs are
    formed (a hand in front of a skin-coloured wall is cut from it along its outline, at the
    price of thin fingers) and the kept blobs grow back by one pixel into them. The blobs are
    passed through :func:`boundary_check` (those touching the image border, and tiny ones, are
    dropped).

    Parameters
    ----------
    rgb : (H, W, 3) uint8
    roi : (x0, y0, x1, y1) pixels
    model : SkinModel or None
    face_w : int
        Face width, pixels (sets the smallest blob kept).
    edge_threshold : float or None
        Sobel gradient magnitude (|gx| + |gy| of the 0..255 grey image) that cuts; None: no cut.

    Returns
    -------
    (H, W) bool
    """
    x0, y0, x1, y1 = roi
    H, W = rgb.shape[:2]
    sub = rgb[y0:y1, x0:x1]
    raw = _roi_distance(rgb, roi, model) <= model.threshold if model is not None else skin_mask_report(sub, "narrow")
    cut = raw
    if edge_threshold is not None:
        g = cv2.cvtColor(sub, cv2.COLOR_RGB2GRAY)
        grad = cv2.convertScaleAbs(cv2.Sobel(g, cv2.CV_16S, 1, 0, ksize=3), alpha=0.25)
        grad = cv2.add(grad, cv2.convertScaleAbs(cv2.Sobel(g, cv2.CV_16S, 0, 1, ksize=3), alpha=0.25))
        cut = raw & (grad < 0.25 * edge_threshold)  # grad holds (|gx| + |gy|) / 4
    cut = cv2.morphologyEx(cut.astype(np.uint8), cv2.MORPH_OPEN, np.ones((3, 3), np.uint8)).astype(bool)
    kept = boundary_check(cut, min_area_px=max(12, int(0.02 * face_w * face_w)), offset=(x0, y0),
                          image_shape=(H, W))
    grown = cv2.dilate(kept.astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool) & raw
    blobs = grown | kept
    # the boundary check once more on the grown blobs: a blob that the one-pixel growth
    # carries onto the image's border is background continuing beyond the frame (a
    # skin-coloured wall at the image's edge that the opening cut from the border)
    edges = []
    if x0 == 0:
        edges.append(blobs[:, 0])
    if x1 == W:
        edges.append(blobs[:, -1])
    if y0 == 0:
        edges.append(blobs[0, :])
    if y1 == H:
        edges.append(blobs[-1, :])
    if any(e.any() for e in edges):
        n, lab = cv2.connectedComponents(blobs.astype(np.uint8), connectivity=8)
        bad = np.zeros(n, bool)
        if x0 == 0:
            bad[lab[:, 0]] = True
        if x1 == W:
            bad[lab[:, -1]] = True
        if y0 == 0:
            bad[lab[0, :]] = True
        if y1 == H:
            bad[lab[-1, :]] = True
        bad[0] = False
        blobs &= ~bad[lab]
    out = np.zeros((H, W), bool)
    out[y0:y1, x0:x1] = blobs
    return out


def complete_hand_mask(
    rgb: NDArray[np.uint8],
    hand_mask: NDArray[np.bool_],
    model: SkinModel,
    roi: tuple[int, int, int, int],
    loose: float = 1.3,
    max_grow_px: int = 12,
) -> NDArray[np.bool_]:
    """Grow the hand blob back into the thin finger that the mask's opening removed.

    A finger a few pixels wide, seen at an angle, does not survive the 3x3 opening of
    :func:`skin_in_roi`, and the blob loses its tip. The blob is grown by geodesic dilation
    (3x3 steps, at most ``max_grow_px``) into the pixels of ``roi`` that the skin model accepts
    at ``loose`` times its threshold (hysteresis: only skin connected to the hand is added).

    Parameters
    ----------
    rgb : (H, W, 3) uint8
    hand_mask : (H, W) bool
        The hand blob.
    model : SkinModel
    roi : (x0, y0, x1, y1) pixels
        Where the blob may grow.
    loose : float
        Multiple of ``model.threshold`` accepted while growing.
    max_grow_px : int
        Largest growth from the blob, pixels.

    Returns
    -------
    (H, W) bool, the completed blob (a superset of ``hand_mask``).
    """
    x0, y0, x1, y1 = roi
    sub = np.ascontiguousarray(rgb[y0:y1, x0:x1])
    if sub.size == 0:
        return hand_mask
    allowed = (_roi_distance(rgb, (x0, y0, x1, y1), model) <= loose * model.threshold).astype(np.uint8)
    cur = np.ascontiguousarray(hand_mask[y0:y1, x0:x1]).astype(np.uint8)
    allowed |= cur
    k = np.ones((3, 3), np.uint8)
    for _ in range(int(max_grow_px)):
        nxt = cv2.dilate(cur, k) & allowed
        if np.array_equal(nxt, cur):
            break
        cur = nxt
    out = hand_mask.copy()
    out[y0:y1, x0:x1] |= cur.astype(bool)
    return out


def person_mask(shape: tuple[int, int], face_box: ArrayLike, hand: Hand | None = None) -> NDArray[np.bool_]:
    """Pixels that belong to the person, so object search ignores them: face, hair, hand.

    Parameters
    ----------
    shape : (H, W)
    face_box : (4,) ``[x, y, w, h]``
    hand : Hand, optional

    Returns
    -------
    (H, W) bool
    """
    H, W = shape
    m = np.zeros((H, W), bool)
    x, y, w, h = [int(v) for v in np.asarray(face_box).reshape(4)]
    m[max(0, y - h // 2):min(H, y + h + h // 3), max(0, x - w // 4):min(W, x + w + w // 4)] = True
    if hand is not None:
        m |= cv2.dilate(hand.mask.astype(np.uint8), np.ones((5, 5), np.uint8)).astype(bool)
    return m


def clothes_color(image: ArrayLike, face_box: ArrayLike, hand_mask: ArrayLike | None = None) -> NDArray[np.float64] | None:
    """Median colour (3,) 0..255 of the torso's clothes: a patch about 2 face heights below the
    face centre (hand pixels excluded); None when the patch is outside the image."""
    img = np.asarray(image)
    Hh, Ww = img.shape[:2]
    x, y, w, h = [float(v) for v in np.asarray(face_box).reshape(4)]
    cx, cy = x + w / 2, y + 2.1 * h
    x0, x1 = int(max(0, cx - 0.4 * w)), int(min(Ww, cx + 0.4 * w))
    y0, y1 = int(max(0, cy - 0.3 * h)), int(min(Hh, cy + 0.3 * h))
    if x1 <= x0 or y1 <= y0:
        return None
    patch = img[y0:y1, x0:x1].reshape(-1, 3).astype(float)
    if hand_mask is not None:
        keep = ~np.asarray(hand_mask, bool)[y0:y1, x0:x1].reshape(-1)
        if keep.sum() < 5:
            return None
        patch = patch[keep]
    return np.median(patch, axis=0)


@dataclass
class Hand:
    """A skin blob taken as the pointing hand.

    Attributes
    ----------
    mask : (H, W) bool
        The blob.
    centroid : (2,) float (u, v)
    area_px : int
    side : str
        ``"left"`` or ``"right"`` of the face in the image, or ``"straight"`` when the hand is
        in front of the face column.
    box : (4,) int ``[x, y, w, h]``
    """

    mask: NDArray[np.bool_]
    centroid: NDArray[np.float64]
    area_px: int
    side: str
    box: NDArray[np.int64]


def find_hand(
    skin: ArrayLike,
    face_box: ArrayLike,
    radius_faces: float = 6.5,
    below_faces: float = -0.3,
    min_area_frac: float = 0.1,
    max_area_frac: float = 5.0,
    eye: ArrayLike | None = None,
) -> Hand | None:
    """The pointing hand: a skin blob below the face and within a radius of it, either side.

    Candidates are skin blobs outside the (slightly enlarged) face box whose centroid is lower
    than ``below_faces`` face heights under the face centre (negative lets a raised hand be a
    little above it) and within ``radius_faces`` face widths of the face centre, with an area of
    at least ``min_area_frac`` of the face area. The pointing hand is the candidate farthest from
    the body's vertical axis relative to its drop below the face: an extended arm holds the hand
    out to the side and up, a resting hand hangs below.

    Parameters
    ----------
    skin : (H, W) bool
        Skin mask (after :func:`boundary_check`).
    face_box : (4,) ``[x, y, w, h]``
    radius_faces, below_faces, min_area_frac, max_area_frac : float
        Search radius and height (face sizes), smallest and largest blob (face areas).
    eye : (2,), optional
        The line-of-sight eye; used to say whether the hand points straight (in the face column).

    Returns
    -------
    Hand or None
    """
    m = np.asarray(skin, bool).copy()
    x, y, w, h = [int(v) for v in np.asarray(face_box).reshape(4)]
    H, W = m.shape
    # blank out the face (slightly enlarged)
    m[max(0, y - h // 6):min(H, y + h + h // 10), max(0, x - w // 10):min(W, x + w + w // 10)] = False
    n, lab, stats, cents = components(m.astype(np.uint8))
    fcx, fcy = x + w / 2.0, y + h / 2.0
    best, best_score = -1, -np.inf
    for i in range(1, n):
        area = stats[i, 4]
        if area < min_area_frac * w * h or area > max_area_frac * w * h:
            continue  # too small, or a skin-coloured piece of the background
        cu, cv = cents[i]
        du, dv = cu - fcx, cv - fcy
        if dv < below_faces * h or np.hypot(du, dv) > radius_faces * w:
            continue
        bx, by, bw, bh = stats[i, :4]
        # the neck: a narrow blob hanging from the chin in the face's column
        if abs(du) < 0.35 * w and bw < 0.75 * w and by <= y + 1.25 * h and by + bh <= y + 2.4 * h:
            continue
        # extended, raised hands win over hands hanging at the side
        score = abs(du) / w - 0.6 * max(dv, 0.0) / h + 0.5 * np.sqrt(area / (w * h))
        if score > best_score:
            best, best_score = i, score
    if best < 0:
        return None
    bx, by, bw, bh = [int(v) for v in stats[best, :4]]
    cu, cv = cents[best]
    ref = float(eye[0]) if eye is not None else fcx
    side = "straight" if abs(cu - ref) < 0.35 * w else ("left" if cu < ref else "right")
    return Hand(lab == best, np.array([cu, cv], float), int(stats[best, 4]), side,
                np.array([bx, by, bw, bh], np.int64))
