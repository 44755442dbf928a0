"""Chapter 2 - the pointing hand's fingertip in an image, and the whole chain in one image.

Notebook: ``notebooks/02-feature-detection.ipynb``; chapter text:
``docs/chapters/02-feature-detection.md``. Faces and eyes are :mod:`pointloc.features`', skin
and the hand blob :mod:`pointloc.skin`'s, the fingertip in 3D :mod:`pointloc.hands`'.

The report took the fingertip as the extreme boundary point of the hand in the pointing
direction (straight, left or right: :func:`fingertip_boundary`). The default here is the
extreme point of the hand blob along the arm's pointing axis (principal axis of the blob,
oriented away from the body and by the eye-to-hand direction), refined on the contour
(:func:`fingertip_axis`). :func:`detect_hand_and_fingertip` chains skin, hand and fingertip
given the face and the eye; :func:`detect_features` adds the face and the eye;
:func:`fingertip_in_rectified_right` finds the fingertip again in the right image of a
rectified pair.

Pixels are (u, v) = (column, row) floats; boxes ``[x, y, w, h]`` integers; images (H, W, 3)
uint8 RGB.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any, Literal

import cv2
import numpy as np
from numpy.typing import ArrayLike, NDArray

from .errors import InputError
from .features import as_rgb, detect_face_and_eye, mask_pixels
from .skin import _CACHE as _skin_cache
from .skin import (Hand, SkinModel, _roi_components, _roi_label_mask, _skin_roi, clothes_color, shared_distances,
                   complete_hand_mask, components, find_hand, fit_skin_model, skin_in_roi)

__all__ = [
    "Features",
    "fingertip_boundary",
    "fingertip_axis",
    "end_taper",
    "fingertip_ends",
    "find_fingertip",
    "hand_blob_in_rectified_right",
    "detect_hand_and_fingertip",
    "fingertip_in_rectified_right",
    "detect_features",
]


def fingertip_boundary(hand_mask: ArrayLike, direction: Literal["left", "right", "straight"]) -> NDArray[np.float64]:
    """The report's fingertip: the extreme boundary point of the hand in the pointing direction.

    Left: the leftmost hand pixel; right: the rightmost; straight (pointing at the camera,
    hand in front of the body): the topmost. Ties are averaged.

    Parameters
    ----------
    hand_mask : (H, W) bool
    direction : {"left", "right", "straight"}

    Returns
    -------
    (2,) float64 ``(u, v)``
    """
    vs, us = mask_pixels(hand_mask)
    if len(us) == 0:
        raise InputError("hand_mask is empty")
    if direction == "left":
        sel = us == us.min()
    elif direction == "right":
        sel = us == us.max()
    elif direction == "straight":
        sel = vs == vs.min()
    else:
        raise InputError(f"direction must be 'left', 'right' or 'straight', got {direction!r}")
    return np.array([us[sel].mean(), vs[sel].mean()], float)


def fingertip_axis(
    hand_mask: ArrayLike,
    toward: ArrayLike | None = None,
    origin: ArrayLike | None = None,
    band_frac: float = 0.12,
    image: ArrayLike | None = None,
    sleeve_rgb: ArrayLike | None = None,
    cues: bool = True,
) -> NDArray[np.float64]:
    """Fingertip as the extreme point of the hand blob along its pointing axis, refined.

    The axis is the blob's principal axis (PCA of its pixels); for a compact, roundish blob it
    is the direction from ``origin`` (the eye, or the body) to the blob centroid. An elongated
    blob (forearm and hand) is oriented toward its tapering end (the finger; the elbow end is
    cut square by the sleeve) when the two ends differ clearly in width, otherwise to agree with
    ``toward`` (a direction away from the body) or away from ``origin``. The fingertip is the contour
    point farthest along that axis, refined as the mean of the contour points within 1.5 px of
    that extreme and within a lateral band of the axis (the finger, not a knuckle corner).

    Parameters
    ----------
    hand_mask : (H, W) bool
    toward : (2,) direction (du, dv), optional
        Pointing sense; default: away from ``origin``.
    origin : (2,) ``(u, v)``, optional
        The eye (or face centre); the ray origin the finger points away from.
    band_frac : float
        Half-width of the lateral band, as a fraction of the blob's length along the axis.
    image : (H, W, 3) uint8 RGB, optional
    sleeve_rgb : (3,), optional
        Colour of the clothes (0..255). With ``image``, an elongated blob's end that runs into
        a sleeve of this colour is the elbow; the other end is the finger's (the strongest cue:
        it decides before the taper and the orientation).
    cues : bool
        Use the taper and sleeve cues; False: orient by ``toward`` / ``origin`` only.

    Returns
    -------
    (2,) float64 ``(u, v)``
    """
    m = np.asarray(hand_mask, bool)
    vs, us = mask_pixels(m)
    if len(us) == 0:
        raise InputError("hand_mask is empty")
    pts = np.stack([us, vs], axis=1).astype(np.float64)
    c = pts.mean(axis=0)
    cov = np.cov((pts - c).T) if len(pts) > 2 else np.eye(2)
    evals, evecs = np.linalg.eigh(cov)
    axis = evecs[:, 1]
    elong = float(np.sqrt(max(evals[1], 1e-9) / max(evals[0], 1e-9)))
    ref = None
    if origin is not None:
        ref = c - np.asarray(origin, float).reshape(2)
        nr = np.linalg.norm(ref)
        ref = ref / nr if nr > 1e-9 else None
    if toward is not None:
        t = np.asarray(toward, float).reshape(2)
        ref = t / max(np.linalg.norm(t), 1e-12)
    if elong >= 1.6 and cues:
        # an elongated blob is a forearm and hand: the finger end tapers, the elbow end is cut
        # square by the sleeve, so the end with the narrower tip is the fingertip's
        s_all = (pts - c) @ axis
        lat_all = (pts - c) @ np.array([-axis[1], axis[0]])
        span = float(s_all.max() - s_all.min()) + 1.0
        k = 0.12 * span
        w_pos = np.ptp(lat_all[s_all >= s_all.max() - k]) + 1.0
        w_neg = np.ptp(lat_all[s_all <= s_all.min() + k]) + 1.0
        taper = float(np.log(w_neg / w_pos))  # > 0: the + end is narrower
    else:
        taper = 0.0
    sleeve = 0.0
    if elong >= 1.6 and cues and image is not None and sleeve_rgb is not None:
        img = np.asarray(image)
        Hh, Ww = img.shape[:2]
        s_all = (pts - c) @ axis
        span = float(s_all.max() - s_all.min()) + 1.0
        rad = max(3.0, 0.12 * span)
        dists = []
        for sign in (1.0, -1.0):
            end = c + sign * axis * (sign * s_all).max()
            q = end + sign * axis * (rad + 2.0)
            x0, x1 = int(max(0, q[0] - rad)), int(min(Ww, q[0] + rad + 1))
            y0, y1 = int(max(0, q[1] - rad)), int(min(Hh, q[1] + rad + 1))
            if x1 <= x0 or y1 <= y0:
                dists.append(np.inf)
                continue
            patch = img[y0:y1, x0:x1].reshape(-1, 3).astype(float)
            outside = ~m[y0:y1, x0:x1].reshape(-1)
            if outside.sum() < 3:
                dists.append(np.inf)
                continue
            dists.append(float(np.median(np.linalg.norm(patch[outside] - np.asarray(sleeve_rgb, float), axis=1))))
        if np.isfinite(dists).all() and min(dists) < 40.0 and max(dists) > 2.0 * min(dists):
            sleeve = 1.0 if dists[1] < dists[0] else -1.0  # +: the - end runs into the sleeve
    if sleeve != 0.0:
        axis = axis if sleeve > 0 else -axis
    elif ref is not None:
        if elong < 1.6:
            axis = ref  # roundish blob: PCA is unreliable, the eye-to-hand direction is not
        elif abs(taper) > 0.4:
            axis = axis if taper > 0 else -axis
        elif float(axis @ ref) < 0:
            axis = -axis
    elif abs(taper) > 0.4 and taper < 0:
        axis = -axis
    # contour points of the blob (the largest outer contour)
    x0, y0 = int(us.min()), int(vs.min())
    sub = m[y0:int(vs.max()) + 1, x0:int(us.max()) + 1].astype(np.uint8)
    contours, _ = cv2.findContours(np.pad(sub, 1), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    cnt = max(contours, key=len).reshape(-1, 2).astype(np.float64) + np.array([x0 - 1, y0 - 1])
    s = (cnt - c) @ axis
    lat = (cnt - c) @ np.array([-axis[1], axis[0]])
    length = float(s.max() - s.min()) + 1.0
    band = np.abs(lat - lat[np.argmax(s)]) <= max(2.0, band_frac * length)
    near = band & (s >= s.max() - 1.5)
    tip = cnt[near].mean(axis=0)
    # contour pixels are on the blob; the fingertip truth is on the silhouette edge
    return tip + 0.5 * axis


def end_taper(hand_mask: ArrayLike) -> float:
    """How clearly one end of a hand blob tapers (the finger): ``|log(w_a / w_b)|`` of the blob's
    widths over the last 12 % of its length at each end of the principal axis (0: no cue; the
    fingertip methods trust the taper above 0.4)."""
    m = np.asarray(hand_mask, bool)
    vs, us = mask_pixels(m)
    if len(us) < 3:
        return 0.0
    pts = np.stack([us, vs], axis=1).astype(np.float64)
    c = pts.mean(axis=0)
    axis = np.linalg.eigh(np.cov((pts - c).T))[1][:, 1]
    s_all = (pts - c) @ axis
    lat = (pts - c) @ np.array([-axis[1], axis[0]])
    k = 0.12 * (float(np.ptp(s_all)) + 1.0)
    w_pos = np.ptp(lat[s_all >= s_all.max() - k]) + 1.0
    w_neg = np.ptp(lat[s_all <= s_all.min() + k]) + 1.0
    return float(abs(np.log(w_neg / w_pos)))


def fingertip_ends(hand_mask: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Both ends of a hand blob along its principal axis, refined like :func:`fingertip_axis`.

    Returns
    -------
    end_plus, end_minus : (2,) ``(u, v)`` the refined extreme points along ``+axis`` and ``-axis``
    axis : (2,) the unit principal axis
    """
    m = np.asarray(hand_mask, bool)
    vs, us = mask_pixels(m)
    if len(us) < 3:
        raise InputError("hand_mask has fewer than 3 pixels")
    pts = np.stack([us, vs], axis=1).astype(np.float64)
    c = pts.mean(axis=0)
    axis = np.linalg.eigh(np.cov((pts - c).T))[1][:, 1]
    return (fingertip_axis(m, toward=axis, cues=False), fingertip_axis(m, toward=-axis, cues=False), axis)


def find_fingertip(
    hand: Hand,
    eye: ArrayLike | None = None,
    method: Literal["axis", "boundary"] = "axis",
    face_box: ArrayLike | None = None,
    image: ArrayLike | None = None,
) -> NDArray[np.float64]:
    """Fingertip of a :class:`pointloc.skin.Hand` with the chosen method.

    Parameters
    ----------
    hand : Hand
    eye : (2,), optional
        Line-of-sight eye (the axis method orients the finger away from it).
    method : {"axis", "boundary"}
        ``"axis"`` (default, :func:`fingertip_axis`) or the report's ``"boundary"``
        (:func:`fingertip_boundary` in the direction ``hand.side``).
    face_box : (4,), optional
        Used as the origin when no eye is given, and to sample the clothes' colour.
    image : (H, W, 3) uint8 RGB, optional
        With ``face_box``: the end of the forearm that runs into a sleeve of the clothes'
        colour is the elbow (:func:`pointloc.skin.clothes_color`).

    Returns
    -------
    (2,) float64 ``(u, v)``
    """
    if method == "boundary":
        return fingertip_boundary(hand.mask, hand.side)  # type: ignore[arg-type]
    if method != "axis":
        raise InputError(f"method must be 'axis' or 'boundary', got {method!r}")
    origin = eye
    sleeve = None
    if face_box is not None:
        x, y, w, h = [float(v) for v in np.asarray(face_box).reshape(4)]
        if origin is None:
            origin = (x + w / 2, y + h / 2)
        if image is not None:
            sleeve = clothes_color(image, face_box, hand.mask)
    return fingertip_axis(hand.mask, origin=origin, image=image, sleeve_rgb=sleeve)


def _right_skin_components(
    rgb: NDArray[np.uint8], roi: tuple[int, int, int, int], model: SkinModel | None, face_w: int,
    threshold_scale: float = 1.0,
) -> tuple[int, NDArray[np.int32], NDArray[np.int32], NDArray[np.float64]]:
    """:func:`pointloc.skin.skin_in_roi` and :func:`pointloc.skin._roi_components` of a region of the right image (with
    the model's threshold times ``threshold_scale``), the last two results kept: within one
    :func:`pointloc.pipeline.locate` the right hand is segmented for several fingertip
    candidates on the same row. The cache (the calling thread's, :data:`pointloc.skin._CACHE`)
    holds the image and the model themselves (compared by identity, so an entry can never be
    taken for another image); as for the skin distances, a plain array is kept only inside
    :func:`pointloc.skin.shared_distances` (its buffer may be written afterwards), a rectified
    image (never written after its warp) always."""
    c = _skin_cache
    key = (roi, int(face_w), float(threshold_scale))
    for im, mdl, k, val in c.right_skin:
        if im is rgb and mdl is model and k == key:
            return val
    m_used = model if model is None or threshold_scale == 1.0 else replace(model, threshold=threshold_scale * model.threshold)
    mask = skin_in_roi(rgb, roi, m_used, face_w)
    val = _roi_components(mask, roi)
    if c.scope or not isinstance(rgb, np.ndarray):
        c.right_skin = [(rgb, model, key, val)] + c.right_skin[:1]
    return val


def _right_hand_blob(
    right_rect: ArrayLike,
    model: SkinModel | None,
    tip_left: ArrayLike,
    disparity_range: tuple[float, float],
    face_w: int,
    hand_area_px: int,
    guess_disparity: float | None,
    row_must_cross: bool,
    tight_skin: float = 0.7,
) -> tuple[NDArray[np.bool_], float] | None:
    """The right-image skin blob most like the left hand, and the left fingertip's row.

    The search region spans the rows around the left fingertip and the columns its disparity
    range allows; blobs of 0.25 to 4 times the left hand's area qualify, the one of most
    similar area (nearest ``guess_disparity`` when given) wins. ``row_must_cross`` demands
    that the fingertip's row crosses the blob (else a band of half a blob above to 1.5 blobs
    below will do). When no blob qualifies, the search is repeated once with the skin model's
    threshold times ``tight_skin`` (a wall skin-coloured in this view, merged with the hand).
    """
    rgb = as_rgb(right_rect, "right")
    H, W = rgb.shape[:2]
    u, v = [float(x) for x in np.asarray(tip_left, float).reshape(2)]
    r = int(1.5 * face_w)
    x0, x1 = int(max(0, u - disparity_range[1] - r)), int(min(W, u - disparity_range[0] + r))
    y0, y1 = int(max(0, v - r)), int(min(H, v + r))
    if x1 - x0 < 4 or y1 - y0 < 4:
        return None
    scales = [1.0] if model is None or tight_skin >= 1.0 else [1.0, float(tight_skin)]
    best = -1
    for scale in scales:
        # a wall that is skin-coloured in this view merges with the hand, and the boundary
        # check drops them together: then the model's tighter core (as in the left image,
        # :func:`detect_hand_and_fingertip`'s ``tight_skin``)
        n, lab, stats, cents = _right_skin_components(rgb, (x0, y0, x1, y1), model, face_w, scale)
        best, best_cost = -1, np.inf
        for i in range(1, n):
            a = stats[i, 4]
            if a < 0.25 * hand_area_px or a > 4.0 * hand_area_px:
                continue
            by, bh = stats[i, 1], stats[i, 3]
            inside = (by - 2 <= v <= by + bh + 2) if row_must_cross else (by - 0.5 * bh <= v <= by + 1.5 * bh)
            if not inside:
                continue
            cost = abs(np.log(a / hand_area_px))
            if guess_disparity is not None and np.isfinite(guess_disparity):
                cost += abs((u - guess_disparity) - cents[i][0]) / face_w
            if cost < best_cost:
                best, best_cost = i, cost
        if best >= 0:
            break
    if best < 0:
        return None
    return _roi_label_mask((H, W), lab, (x0, y0, x1, y1), best), v


def hand_blob_in_rectified_right(
    right_rect: ArrayLike,
    model: SkinModel | None,
    tip_left: ArrayLike,
    disparity_range: tuple[float, float],
    face_w: int,
    hand_area_px: int,
    guess_disparity: float | None = None,
) -> NDArray[np.bool_] | None:
    """The hand's skin blob in the right image of a rectified pair (see
    :func:`fingertip_in_rectified_right`; without its retry with the skin model's tight core,
    which made `pointing-sweep` trial 17's hull tip 53 px off), or None."""
    found = _right_hand_blob(right_rect, model, tip_left, disparity_range, face_w, hand_area_px,
                             guess_disparity, row_must_cross=False, tight_skin=1.0)
    return None if found is None else found[0]


def fingertip_in_rectified_right(
    right_rect: ArrayLike,
    model: SkinModel | None,
    tip_left: ArrayLike,
    eye_right: ArrayLike,
    disparity_range: tuple[float, float],
    face_w: int,
    hand_area_px: int,
    guess_disparity: float | None = None,
) -> NDArray[np.float64] | None:
    """The fingertip in the right image of a rectified pair, found as in the left image.

    Window matching at a fingertip is unreliable (the window straddles the finger and a
    background that shifts differently between the views), so the hand is segmented again in
    the right image, in the rows around the left fingertip and the columns its disparity range
    allows; the skin blob of most similar area (nearest ``guess_disparity`` when given) is the
    hand, and its fingertip is found with :func:`fingertip_axis` oriented away from the
    right-image eye. The result is put on the left fingertip's row (the epipolar line).

    Parameters
    ----------
    right_rect : (H, W, 3) uint8, rectified right image
    model : SkinModel or None (report thresholds)
    tip_left : (2,) fingertip in the rectified left image
    eye_right : (2,) the eye in the rectified right image
    disparity_range : (d_min, d_max) px
    face_w : int
        Face width, pixels.
    hand_area_px : int
        Area of the left hand blob.
    guess_disparity : float, optional
        A first estimate of the fingertip's disparity (e.g. a window match).

    Returns
    -------
    (2,) float (u, v) rectified right pixels, or None when no similar blob is found.
    """
    found = _right_hand_blob(right_rect, model, tip_left, disparity_range, face_w, hand_area_px,
                             guess_disparity, row_must_cross=True)
    if found is None:
        return None
    tip = fingertip_axis(found[0], origin=eye_right)
    return np.array([tip[0], found[1]])


@dataclass
class Features:
    """Result of :func:`detect_features`.

    Attributes
    ----------
    status : str
        ``"ok"``, ``"no-face"``, ``"no-eye"`` or ``"no-hand"``.
    face : (4,) int or None
    eye : (2,) float or None
    eye_source : str
    eye_boxes : (M, 4) int
    hand : Hand or None
    fingertip : (2,) float or None
    skin : (H, W) bool or None
        The skin mask after the boundary check (inside the search region).
    skin_model : SkinModel or None
    """

    status: str
    face: NDArray[np.int64] | None = None
    eye: NDArray[np.float64] | None = None
    eye_source: str = "none"
    eye_boxes: NDArray[np.int64] = field(default_factory=lambda: np.zeros((0, 4), np.int64))
    hand: Hand | None = None
    fingertip: NDArray[np.float64] | None = None
    skin: NDArray[np.bool_] | None = None
    skin_model: SkinModel | None = None


def _complete_finger(rgb: NDArray[np.uint8], hm: NDArray[np.bool_], model: SkinModel,
                     roi: tuple[int, int, int, int], w: int, complete_px: int) -> NDArray[np.bool_]:
    """The hand blob ``hm`` completed by :func:`pointloc.skin.complete_hand_mask` (see
    :func:`detect_hand_and_fingertip`'s ``complete_px``), or as it was."""
    x0, y0, x1, y1 = roi
    # kept only when it reveals a finger: a clear finger end (end_taper >= 0.5), more
    # tapered than the blob's, from a small addition (a finger, not the arm or the
    # background)
    hc = complete_hand_mask(rgb, hm, model, roi, max_grow_px=complete_px)
    # the addition must be one piece (a finger), not speckle along the outline: its
    # largest connected part alone is added, when it holds most of the growth
    add = (hc & ~hm)[y0:y1, x0:x1].astype(np.uint8)
    na, alab, ast, _ = components(add)
    hc = hm
    if na > 1:
        k = 1 + int(np.argmax(ast[1:, 4]))
        if ast[k, 4] >= max(0.6 * int(add.sum()), 0.02 * w * w):
            hc = hm.copy()
            hc[y0:y1, x0:x1] |= alab == k
    n0, n1 = int(hm.sum()), int(hc.sum())
    if n0 < n1 <= 1.5 * n0:
        t1 = end_taper(hc)
        if t1 >= 0.5 and t1 > end_taper(hm):
            hm = hc
    return hm


def detect_hand_and_fingertip(
    image: ArrayLike,
    face_box: ArrayLike,
    eye: ArrayLike,
    skin: Literal["adaptive", "report"] = "adaptive",
    fingertip_method: Literal["axis", "boundary"] = "axis",
    radius_faces: float = 6.5,
    coarse: bool = True,
    complete_px: int = 12,
    tight_skin: float = 0.7,
    wall_skin_frac: float = 0.08,
    exclude: ArrayLike | None = None,
) -> tuple[Hand, NDArray[np.float64], SkinModel | None, NDArray[np.bool_]] | None:
    """Skin, the pointing hand and its fingertip, given the face and the eye.

    Parameters
    ----------
    image : (H, W, 3) uint8 RGB
    face_box : (4,) ``[x, y, w, h]``
    eye : (2,) the line-of-sight eye, pixels
    skin : {"adaptive", "report"}
    fingertip_method : {"axis", "boundary"}
    radius_faces : float
        Hand search radius, face widths.
    coarse : bool
        Search the hand on a half-size image and segment only its neighbourhood at full size
        (4x less work; the fingertip is still found at full resolution).
    complete_px : int
        With the adaptive model and ``coarse``, the blob is completed by
        :func:`pointloc.skin.complete_hand_mask` growing at most this many pixels; the completion is kept when
        its largest connected part (alone added) holds at least 60 % of the growth and 2 % of
        the squared face width, adds at most half the blob's area and gives the blob a clear
        finger end (:func:`end_taper` >= 0.5), more tapered than before (0: never completed).
    tight_skin : float
        With the adaptive model and ``coarse``, when no hand is found or skin covers more than
        ``wall_skin_frac`` of the (half-size) search area, the search is repeated with the
        model's threshold times this (a skin-coloured wall, accepted near the threshold, merges
        with the hand or breaks into hand-sized blobs; the hand is nearer the face's colour);
        when it finds a hand, the tighter model is the one used and returned (1: no retry).
    wall_skin_frac : float
        Share of the search area above which the background is taken as skin-coloured (a hand
        and a neck cover 1-7 % of it on the studio trials).
    exclude : (H, W) bool, optional
        Pixels that are not the hand (a skin blob already rejected, e.g. behind the body in
        stereo): no hand is searched there.

    Returns
    -------
    (hand, fingertip (2,), skin model or None, skin mask (H, W)) or None when no hand is found.
    """
    with shared_distances():  # the half-size search area and the hand's region thresholded more than once
        return _hand_and_fingertip(image, face_box, eye, skin, fingertip_method, radius_faces, coarse,
                                   complete_px, tight_skin, wall_skin_frac, exclude)


def _hand_and_fingertip(
    image: ArrayLike, face_box: ArrayLike, eye: ArrayLike, skin: str, fingertip_method: Any,
    radius_faces: float, coarse: bool, complete_px: int, tight_skin: float, wall_skin_frac: float,
    exclude: ArrayLike | None,
) -> tuple[Hand, NDArray[np.float64], SkinModel | None, NDArray[np.bool_]] | None:
    """:func:`detect_hand_and_fingertip` inside :func:`pointloc.skin.shared_distances`."""
    rgb = as_rgb(image)
    if skin not in ("adaptive", "report"):
        raise InputError(f"skin must be 'adaptive' or 'report', got {skin!r}")
    model = fit_skin_model(rgb, face_box) if skin == "adaptive" else None
    w = int(np.asarray(face_box).reshape(4)[2])
    keep = None if exclude is None else ~np.asarray(exclude, bool)
    if keep is not None and keep.shape != rgb.shape[:2]:
        raise InputError(f"exclude must be {rgb.shape[0]}x{rgb.shape[1]}, got {keep.shape}")
    keep_s = None if keep is None else cv2.resize(keep.astype(np.uint8), (rgb.shape[1] // 2, rgb.shape[0] // 2),
                                                   interpolation=cv2.INTER_NEAREST).astype(bool)
    fb = np.asarray(face_box, float).reshape(4)
    if coarse and w >= 24:
        # find the hand on a half-size image (4x fewer pixels), then redo its blob at full size
        small = cv2.resize(rgb, (rgb.shape[1] // 2, rgb.shape[0] // 2), interpolation=cv2.INTER_AREA)
        fs = np.round(fb / 2).astype(int)
        roi_s = _skin_roi(small, fs, radius_faces)
        mask_s = skin_in_roi(small, roi_s, model, int(fs[2]))
        if keep_s is not None:
            mask_s &= keep_s
        hs = find_hand(mask_s, fs, radius_faces=radius_faces, eye=np.asarray(eye, float) / 2)
        wall = float(mask_s[roi_s[1]:roi_s[3], roi_s[0]:roi_s[2]].mean()) > wall_skin_frac
        if (hs is None or wall) and model is not None and tight_skin < 1.0:
            # a skin-coloured wall merges with the hand or breaks into blobs the size of one
            # (a hand and a neck cover a few % of the search area): the skin model's tighter
            # core, the hand being nearer the face's colour than the wall
            tight = replace(model, threshold=tight_skin * model.threshold)
            mask_t = skin_in_roi(small, roi_s, tight, int(fs[2]))
            if keep_s is not None:
                mask_t &= keep_s
            ht = find_hand(mask_t, fs, radius_faces=radius_faces, eye=np.asarray(eye, float) / 2)
            if ht is not None:
                hs, model = ht, tight
        if hs is None:
            return None
        H, W = rgb.shape[:2]
        bx, by, bw, bh = [int(v) * 2 for v in hs.box]
        pad = max(6, w // 2)  # the thin finger may be missing from the half-size blob
        roi = (max(0, bx - pad), max(0, by - pad), min(W, bx + bw + pad), min(H, by + bh + pad))
        mask = skin_in_roi(rgb, roi, model, w)
        if keep is not None:
            mask &= keep
        up = cv2.resize(hs.mask.astype(np.uint8), (small.shape[1] * 2, small.shape[0] * 2),
                        interpolation=cv2.INTER_NEAREST)
        coarse_m = np.zeros((H, W), np.uint8)
        coarse_m[:up.shape[0], :up.shape[1]] = up
        # the full-size blob overlapping the coarse hand most (components of the ROI only)
        x0, y0, x1, y1 = roi
        n, lab, _, _ = components(np.ascontiguousarray(mask[y0:y1, x0:x1]).view(np.uint8))
        ov = np.bincount(lab[coarse_m[y0:y1, x0:x1] > 0], minlength=n)
        ov[0] = 0
        best = int(np.argmax(ov)) if n > 1 and ov.max() > 0 else -1
        if best < 0:
            return None
        hm = np.zeros((H, W), bool)
        hm[y0:y1, x0:x1] = lab == best
        if model is not None and complete_px > 0:
            hm = _complete_finger(rgb, hm, model, roi, w, complete_px)
        ys_, xs_ = mask_pixels(hm)
        hand = Hand(hm, np.array([xs_.mean(), ys_.mean()], float), len(xs_), hs.side,
                    np.array([xs_.min(), ys_.min(), xs_.max() - xs_.min() + 1, ys_.max() - ys_.min() + 1], np.int64))
    else:
        mask = skin_in_roi(rgb, _skin_roi(rgb, face_box, radius_faces), model, w)
        if keep is not None:
            mask &= keep
        found = find_hand(mask, face_box, radius_faces=radius_faces, eye=eye)
        if found is None:
            return None
        hand = found
    return hand, find_fingertip(hand, eye, fingertip_method, face_box, rgb), model, mask


def detect_features(
    image: ArrayLike,
    eye_side: Literal["right", "left"] = "right",
    skin: Literal["adaptive", "report"] = "adaptive",
    fingertip_method: Literal["axis", "boundary"] = "axis",
    detector: Literal["mtcnn", "haar"] = "mtcnn",
    radius_faces: float = 6.5,
    **face_kwargs: Any,
) -> Features:
    """Face, eye, skin, pointing hand and fingertip in one image (chapter 2 chained).

    The skin search is limited to a region of ``radius_faces`` face widths around the face
    (speed, and fewer background blobs).

    Parameters
    ----------
    image : (H, W, 3) uint8 RGB
    eye_side : {"right", "left"}
        The subject's eye the line of sight starts from.
    skin : {"adaptive", "report"}
        Skin model learnt from the face (default) or the report's fixed thresholds.
    fingertip_method : {"axis", "boundary"}
    detector : {"mtcnn", "haar"}
        The face and eye detector (:func:`pointloc.features.detect_face_and_eye`; "haar" is the report's).
    radius_faces : float
        Search radius for the hand, in face widths.
    **face_kwargs
        Passed to :func:`pointloc.features.detect_face_and_eye` (e.g. ``prior``, or the Haar cascade's settings).

    Returns
    -------
    Features
    """
    rgb = as_rgb(image)
    fe = detect_face_and_eye(rgb, which=eye_side, detector=detector, **face_kwargs)
    if fe.face is None:
        return Features("no-face")
    out = Features("ok", fe.face, fe.eye, fe.eye_source, fe.eye_boxes)
    if fe.eye is None:
        out.status = "no-eye"
        return out
    found = detect_hand_and_fingertip(rgb, fe.face, fe.eye, skin=skin,
                                      fingertip_method=fingertip_method, radius_faces=radius_faces)
    if found is None:
        out.status = "no-hand"
        if skin == "adaptive":
            out.skin_model = fit_skin_model(rgb, fe.face)
        return out
    out.hand, out.fingertip, out.skin_model, out.skin = found
    return out
