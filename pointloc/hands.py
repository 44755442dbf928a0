"""Chapter 2 in stereo - the pointing hand's fingertip in 3D (``locate``'s stereo stages).

Notebook: ``notebooks/02-feature-detection.ipynb``; chapter text:
``docs/chapters/02-feature-detection.md``. The left image's hand and fingertip are
:mod:`pointloc.fingertip`'; here the fingertip is found in the rectified right image and in 3D:
the eye and the fingertip matched along their rows (:func:`pointloc.los_target.match_row`), the fingertip end chosen
by its reach from the eye (:func:`fingertip_by_reach`), a finger pointing at the cameras found in
depth (:func:`fingertip_by_depth`) or from the object pointed through the hand
(:func:`fingertip_by_hull`); :func:`eye_3d` and :func:`fingertip_3d` are the stages
:func:`pointloc.pipeline.locate` calls.

Points are in the rectified left camera frame (metres) unless a name says ``raw``; pixels are
(u, v).
"""
from __future__ import annotations

from collections.abc import Callable
from typing import Any

import cv2
import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import features as feat
from . import fingertip as fing
from . import los, skin
from .los_target import first_object_3d, match_row

__all__ = ["hand_in_stereo", "hand_in_front", "fingertip_by_depth", "reach_disparities", "fingertip_by_reach", "rect_mask",
           "fingertip_by_hull", "eye_3d", "fingertip_3d", "Fingertip3D", "blob_disparity"]


def fingertip_by_depth(
    view: los.StereoView, hand_mask: NDArray[np.bool_], E: NDArray[np.float64], d_guess: float,
    top_percent: float = 3.0, block: int = 5, disparity_range: tuple[float, float] = (0.6, 2.0),
    max_behind_eye_m: float | None = 0.0,
    uniqueness: int = 5,
    speckle_px: int = 0,
    lr_check_px: int = -1,
    min_z_m: float | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64], float, Callable[[ArrayLike], float],
           Callable[[ArrayLike], float]] | None:
    """The fingertip as the hand's point farthest from the eye in 3D (stereo in the hand's ROI).

    When the finger points toward the cameras it is foreshortened and its tip lies inside the
    hand's silhouette, where no 2D contour method can find it; in depth it is still the hand
    point at arm's length. The rectified pair is matched by semi-global block matching
    (``cv2.StereoSGBM``) in the hand's bounding box only, with disparities from
    ``disparity_range[0]`` to ``disparity_range[1]`` times ``d_guess``; the hand pixels' 3D
    points are ranked by their distance from the eye (their reach) and the farthest
    ``top_percent`` are averaged.

    Parameters
    ----------
    view : StereoView
    hand_mask : (H, W) bool
        The hand blob in the raw left image.
    E : (3,) float
        The eye, rectified left frame, metres.
    d_guess : float
        A disparity near the hand's (the eye's), pixels.
    top_percent : float
        Share of the farthest hand pixels averaged into the tip, percent.
    block : int
        SGBM block size, pixels.
    disparity_range : (float, float)
        Disparities searched, as multiples of ``d_guess`` (0.6-2.0 with the eye's disparity: the
        hand is at most twice as near as the eye).
    max_behind_eye_m : float or None
        Matched hand points farther from the cameras than the eye by more than this (metres)
        are mismatches and dropped (the pointing hand is in front of the body); None keeps all.
    uniqueness, speckle_px, lr_check_px : int
        ``cv2.StereoSGBM`` ``uniquenessRatio`` (percent), ``speckleWindowSize`` (pixels, 0: no
        speckle filter) and ``disp12MaxDiff`` (pixels, -1: no left-right check).
    min_z_m : float or None
        Matched hand points nearer the cameras than this (metres) are mismatches and dropped
        (farther forward than the forearm reaches from the hand); None keeps all.

    Returns
    -------
    (tip raw left (2,), tip rectified-left-frame point (3,) metres, tip reach (m: the
    ``100 - top_percent`` percentile of the hand's reach), reach_at, disparity_at) or None when too few hand pixels are matched. ``reach_at(uv_raw)`` and
    ``disparity_at(uv_raw)`` are the median reach (m) and disparity (px) of the matched hand
    pixels within 4 px of a raw left pixel (NaN when none): they score the 2D tip.
    """
    ys, xs = feat.mask_pixels(hand_mask)
    if len(xs) < 20 or not np.isfinite(d_guess) or d_guess <= 2:
        return None
    raw = np.column_stack([xs, ys]).astype(np.float64)
    R = view.to_rect(raw)
    H, W = view.gray_left.shape
    u0, v0 = np.floor(R.min(0)).astype(int) - block - 1
    u1, v1 = np.ceil(R.max(0)).astype(int) + block + 2
    v0, v1, u1 = max(int(v0), 0), min(int(v1), H), min(int(u1), W)
    d_lo = max(int(disparity_range[0] * d_guess), 1)
    n_d = 16 * int(np.ceil((disparity_range[1] - disparity_range[0]) * d_guess / 16))
    c0 = max(int(u0) - d_lo - n_d, 0)
    if v1 - v0 < block + 2 or u1 - c0 < n_d + d_lo + block:
        return None
    sgbm = cv2.StereoSGBM_create(minDisparity=d_lo, numDisparities=n_d, blockSize=block,
                                 P1=8 * 3 * block * block, P2=32 * 3 * block * block, uniquenessRatio=uniqueness,
                                 speckleWindowSize=speckle_px, speckleRange=2, disp12MaxDiff=lr_check_px)
    D = sgbm.compute(np.ascontiguousarray(view.left[v0:v1, c0:u1]),
                     np.ascontiguousarray(view.right[v0:v1, c0:u1])).astype(np.float32) / 16.0
    ri = np.clip(np.round(R[:, 1]).astype(int) - v0, 0, v1 - v0 - 1)
    ci = np.clip(np.round(R[:, 0]).astype(int) - c0, 0, u1 - c0 - 1)
    d = D[ri, ci]
    ok = d >= d_lo
    if ok.sum() < 10:
        return None
    P = view.point(R[ok], d[ok])
    if max_behind_eye_m is not None:  # the hand is in front of the body: farther is a mismatch
        front = P[:, 2] <= E[2] + max_behind_eye_m
        if front.sum() < 10:
            return None
        ok[ok] = front
        P = P[front]
    if min_z_m is not None:
        near_ok = P[:, 2] >= min_z_m
        if near_ok.sum() < 10:
            return None
        ok[ok] = near_ok
        P = P[near_ok]
    reach = np.linalg.norm(P - E, axis=1)
    thr = float(np.percentile(reach, 100.0 - top_percent))
    sel = reach >= thr
    raw_ok = raw[ok]
    d_ok = d[ok]

    def near(q: ArrayLike) -> NDArray[np.bool_]:
        return np.hypot(*(raw_ok - np.asarray(q, float).reshape(1, 2)).T) <= 4.0

    def reach_at(q: ArrayLike) -> float:
        n = near(q)
        return float(np.median(reach[n])) if n.sum() >= 3 else float("nan")

    def disparity_at(q: ArrayLike) -> float:
        n = near(q)
        return float(np.median(d_ok[n])) if n.sum() >= 3 else float("nan")

    return raw_ok[sel].mean(0), P[sel].mean(0), thr, reach_at, disparity_at


def _first_within_reach(
    view: los.StereoView, tl: NDArray[np.float64], E: NDArray[np.float64],
    cands: list[NDArray[np.float64] | None], reach_m: tuple[float, float], max_z: float | None = None,
    min_z: float | None = None,
) -> NDArray[np.float64] | None:
    """Among right-image fingertip candidates (in order of preference), the first whose 3D
    fingertip is at arm's length from the eye (and no farther from the cameras than ``max_z``
    metres); None when there is none."""
    for c in cands:
        if _within_reach(view, tl, E, c, reach_m, max_z, min_z):
            return c
    return None


def reach_disparities(view: los.StereoView, tl: NDArray[np.float64], E: NDArray[np.float64],
                      reach_m: tuple[float, float], d_range: tuple[float, float],
                      step_px: float = 0.5) -> tuple[float, float] | None:
    """The disparities at which the left fingertip's viewing ray is at arm's length from the eye.

    Parameters
    ----------
    view : StereoView
    tl : (2,) float
        The fingertip in the rectified left image, pixels.
    E : (3,) float
        The eye, rectified left camera frame, metres.
    reach_m : (float, float)
        Plausible eye-to-fingertip distances, metres.
    d_range : (float, float)
        The disparity range searched, pixels.
    step_px : float
        Sampling step of the disparities, pixels.

    Returns
    -------
    (d_lo, d_hi) pixels, the smallest and largest sampled disparity whose point on the ray lies
    within ``reach_m`` of the eye, or None when no point of the ray is within reach.
    """
    d = np.arange(max(d_range[0], 0.5), d_range[1] + step_px, step_px)
    if d.size == 0:
        return None
    T = view.point(np.repeat(np.asarray(tl, float)[None], d.size, 0), d)
    r = np.linalg.norm(T - np.asarray(E, float), axis=1)
    ok = (r >= reach_m[0]) & (r <= reach_m[1])
    if not ok.any():
        return None
    return float(d[ok].min()), float(d[ok].max())


def _within_reach(view: los.StereoView, tl: NDArray[np.float64], E: NDArray[np.float64],
                  c: NDArray[np.float64] | None, reach_m: tuple[float, float], max_z: float | None = None,
                  min_z: float | None = None) -> bool:
    """Whether the right-image fingertip ``c`` puts the 3D fingertip at arm's length from the eye
    (and no farther from the cameras than ``max_z`` metres, no nearer than ``min_z``)."""
    if c is None or not np.all(np.isfinite(c)) or tl[0] - c[0] <= 0:
        return False
    T = view.point(tl, tl[0] - c[0])[0]
    reach = float(np.linalg.norm(T - E))
    return (reach_m[0] <= reach <= reach_m[1] and (max_z is None or float(T[2]) <= max_z)
            and (min_z is None or float(T[2]) >= min_z))


def fingertip_by_reach(
    view: los.StereoView, hand: skin.Hand, model: Any, tl: NDArray[np.float64], E: NDArray[np.float64],
    d_range: tuple[float, float], face_w: int, guess_d: float | None, reach_m: tuple[float, float],
    margin_m: float = 0.08,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]] | None:
    """Choose the end of the hand blob that is the fingertip by its 3D distance from the eye.

    Both ends of the left blob and of the right-image blob (rectified) are paired (by row, or by
    column order for a horizontal arm) and triangulated; the end at arm's length wins when it is
    at least ``margin_m`` farther from the eye than the other. Returns (raw left tip, rectified
    left tip, rectified right tip) or None when undecided.
    """
    try:
        lp, lm, _ = fing.fingertip_ends(hand.mask)
    except Exception:
        return None
    blob_r = fing.hand_blob_in_rectified_right(view.right, model, tl, d_range, face_w, hand.area_px, guess_d)
    if blob_r is None or blob_r.sum() < 3:
        return None
    rp, rm, _ = fing.fingertip_ends(blob_r)
    L = view.to_rect(np.vstack([lp, lm]))
    R = np.vstack([rp, rm])
    dl = L[0] - L[1]
    if abs(dl[1]) > 0.5 * abs(dl[0]):
        pair = [int(np.argmin(np.abs(R[:, 1] - L[k, 1]))) for k in range(2)]
    else:
        pair = [0, 1] if (R[0, 0] - R[1, 0]) * dl[0] > 0 else [1, 0]
    if pair[0] == pair[1]:
        return None
    reach = []
    for k in range(2):
        d = L[k, 0] - R[pair[k], 0]
        if not d_range[0] - 5 <= d <= d_range[1] + 5:
            return None
        reach.append(float(np.linalg.norm(view.point(L[k], d)[0] - E)))
    k = int(np.argmax(reach))
    if reach[k] - reach[1 - k] < margin_m or not reach_m[0] <= reach[k] <= reach_m[1]:
        return None
    raw = lp if k == 0 else lm
    return raw.copy(), L[k].copy(), np.array([R[pair[k], 0], L[k, 1]])


def rect_mask(view: los.StereoView, mask: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """A raw left-image mask mapped to the rectified left image (pixels moved, 3x3 closed).

    Parameters
    ----------
    view : StereoView
    mask : (H, W) bool, raw left image

    Returns
    -------
    (H, W) bool, rectified left image
    """
    H, W = view.gray_left.shape
    ys, xs = feat.mask_pixels(mask)
    out = np.zeros((H, W), np.uint8)
    if len(xs) == 0:
        return out.astype(bool)
    q = np.round(view.to_rect(np.column_stack([xs, ys]).astype(np.float64))).astype(int)
    q = q[(q[:, 0] >= 0) & (q[:, 0] < W) & (q[:, 1] >= 0) & (q[:, 1] < H)]
    if len(q) == 0:
        return out.astype(bool)
    x0, y0 = np.maximum(q.min(0) - 2, 0)
    x1, y1 = np.minimum(q.max(0) + 3, [W, H])
    crop = np.zeros((y1 - y0, x1 - x0), np.uint8)
    crop[q[:, 1] - y0, q[:, 0] - x0] = 1
    out[y0:y1, x0:x1] = cv2.morphologyEx(crop, cv2.MORPH_CLOSE, np.ones((3, 3), np.uint8))
    return out.astype(bool)


def _cone_roi(view: los.StereoView, eye_rect: NDArray[np.float64], hand_rect: NDArray[np.bool_],
              margin_px: int = 24) -> tuple[int, int, int, int] | None:
    """Bounding box ``(x, y, w, h)`` of the image region beyond the hand as seen from the eye: the
    lines from the eye pixel through the hand's box corners, to the image border."""
    H, W = hand_rect.shape
    ys, xs = feat.mask_pixels(hand_rect)
    if len(xs) == 0:
        return None
    corners = np.array([[xs.min(), ys.min()], [xs.max(), ys.min()], [xs.min(), ys.max()], [xs.max(), ys.max()]], float)
    pts = [corners]
    for c in corners:
        d = c - eye_rect
        n = float(np.linalg.norm(d))
        if n < 1e-6:
            continue
        d /= n
        ts = [t for k, lim in ((0, W - 1), (1, H - 1)) if abs(d[k]) > 1e-9
              for t in ((0.0 - c[k]) / d[k], (lim - c[k]) / d[k]) if t > 0]
        pts.append((c + min(ts) * d)[None] if ts else c[None])
    P = np.vstack(pts)
    x0, y0 = np.floor(P.min(0)).astype(int) - margin_px
    x1, y1 = np.ceil(P.max(0)).astype(int) + margin_px
    x0, y0, x1, y1 = max(0, x0), max(0, y0), min(W, x1), min(H, y1)
    if x1 - x0 < 4 or y1 - y0 < 4:
        return None
    return int(x0), int(y0), int(x1 - x0), int(y1 - y0)


def _whole_object(view: los.StereoView, o: los.Object3D, size_m: tuple[float, float]) -> bool:
    """Whether a located object is of an object's size (its box sides at its depth, metres)
    and lies wholly inside the rectified left image (not cut by its border)."""
    x, y, w, h = [int(v) for v in o.blob.box]
    H, W = view.gray_left.shape
    if x <= 1 or y <= 1 or x + w >= W - 1 or y + h >= H - 1:
        return False
    k = max(float(o.center[2]), 0.05) / view.f
    return size_m[0] <= min(w, h) * k and max(w, h) * k <= size_m[1]


def fingertip_by_hull(
    view: los.StereoView, hand: skin.Hand, model: Any, face_box: ArrayLike, E: NDArray[np.float64],
    tip_rect: NDArray[np.float64], d_range: tuple[float, float], guess_d: float | None,
    reach_m: tuple[float, float] = (0.35, 1.1), object_size_m: tuple[float, float] = (0.03, 0.25),
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], Callable[[ArrayLike], float],
           los.Object3D] | None:
    """The fingertip of a hand without a clear finger end, from the object pointed through it.

    A finger pointing toward the cameras lies inside the hand's silhouette and, on skin without
    texture, is invisible to stereo. But the line of sight from the eye through the fingertip
    reaches the target: of the objects located in 3D (:func:`pointloc.los.objects_3d`, in the
    image region beyond the hand as seen from the eye), those whose ray from the eye runs inside
    the hand's silhouettes in both rectified views (:func:`pointloc.los.pointed_through_hand`)
    are the candidates; the fingertip, the hand's point farthest from the eye, is on the ray of
    the one whose run inside the hand reaches farthest (the nearer object on a tie), at the end
    of that run.

    Parameters
    ----------
    view : StereoView
    hand : Hand (raw left image)
    model : SkinModel or None
        The skin model (segments the hand again in the right image).
    face_box : (4,) raw left face box
    E : (3,) the eye, rectified left frame, metres
    tip_rect : (2,) the fingertip found so far, rectified left pixels (finds the right hand)
    d_range : (d_min, d_max) disparities searched, pixels
    guess_d : float or None
        A disparity near the hand's.
    reach_m : (float, float)
        Eye-to-fingertip distances searched, metres.
    object_size_m : (float, float)
        Smallest and largest box side of an object, metres: a blob of another size, or one cut
        by the image's border (a strip of the table's or the floor's edge), is not a candidate.

    Returns
    -------
    (tip raw left (2,), tip rectified left (2,), tip rectified-left-frame point (3,) m,
    off_ray(uv_raw) -> float (pixels from a raw left pixel to the ray's image), the object) or
    None when no object's ray runs through the hand.
    """
    fw = int(np.asarray(face_box).reshape(4)[2])
    hl = rect_mask(view, hand.mask)
    hr = fing.hand_blob_in_rectified_right(view.right, model, tip_rect, d_range, fw, hand.area_px, guess_d)
    if hr is None or not hl.any():
        return None
    el = view.project_rect(E[None])[0]
    roi = _cone_roi(view, el, hl)
    if roi is None:
        return None
    H, W = hl.shape
    fr = np.round(np.r_[view.to_rect(np.asarray(face_box, float).reshape(4)[:2][None])[0],
                        np.asarray(face_box).reshape(4)[2:]]).astype(int)
    person = skin.person_mask((H, W), fr) | cv2.dilate(hl.astype(np.uint8), np.ones((5, 5), np.uint8)).astype(bool)
    # objects in front of the person (no farther from the cameras than the eye, by 0.3 m): the
    # clothes and the room behind are not pointed at through the hand
    found = los.objects_3d(view, exclude=person, roi=roi, disparity_range=d_range, scale=2, classify=False)
    objs = [o for o in found if o.center[2] <= E[2] + 0.3 and _whole_object(view, o, object_size_m)]
    hits = los.pointed_through_hand(view, E, objs, hl, hr, reach_m=reach_m)
    if not hits:
        return None
    k, _, _, s_out = max(hits, key=lambda h: (round(h[3], 3), -float(np.linalg.norm(objs[h[0]].center - E))))
    u = objs[k].center - E
    u = u / np.linalg.norm(u)
    T = E + s_out * u
    tl = view.project_rect(T[None])[0]
    tip = view.from_rect(tl, "left")[0]
    line = view.from_rect(view.project_rect(E[None] + np.linspace(0.2, 1.2, 200)[:, None] * u[None]), "left")

    def off_ray(q: ArrayLike) -> float:
        return float(np.min(np.hypot(*(line - np.asarray(q, float).reshape(1, 2)).T)))

    return tip, tl, T, off_ray, objs[k]



def eye_3d(view: los.StereoView, eye: ArrayLike, tip: ArrayLike, window: int,
           d_range: tuple[float, float]) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64],
                                                  NDArray[np.float64], NDArray[np.float64]] | None:
    """Stage: the eye in 3D, the eye and the 2D fingertip matched along their rectified rows.

    Parameters
    ----------
    view : StereoView
    eye, tip : (2,) raw left pixels
    window : int
        Odd matching window side, pixels.
    d_range : (d_min, d_max)
        Disparities searched, pixels.

    Returns
    -------
    (eye rectified left (2,), tip rectified left (2,), eye rectified right (2,), the eye (3,)
    metres, the tip's window match in the right image (2,), NaN when unmatched) or None when
    the eye is not matched.
    """
    el, tl = view.to_rect(np.vstack([np.asarray(eye, float), np.asarray(tip, float)]))
    er = match_row(view, el, window, *d_range)
    if not np.all(np.isfinite(er)):
        return None
    E = view.point(el, el[0] - er[0])[0]
    return el, tl, er, E, match_row(view, tl, window, *d_range)


class Fingertip3D:
    """The fingertip in both rectified views (result of :func:`fingertip_3d`).

    Attributes
    ----------
    tip : (2,) raw left pixels (may differ from the 2D tip: chosen in stereo)
    tip_left, tip_right : (2,) rectified left and right pixels (same row)
    point : (3,) metres, rectified left camera frame
    hull_object : Object3D or None
        The object pointed through the hand (:func:`fingertip_by_hull`), the target, when it
        fixed the tip or when the tip lies on its line of sight (within ``hull_offset_px``).
    """

    def __init__(self, view: los.StereoView, tip: NDArray[np.float64], tl: NDArray[np.float64],
                 tr: NDArray[np.float64], hull_object: los.Object3D | None = None) -> None:
        self.tip = tip
        self.tip_left = tl
        self.tip_right = np.array([tr[0], tl[1]])
        self.point = view.point(tl, tl[0] - tr[0])[0]
        self.hull_object = hull_object


def _tip_in_depth(view: los.StereoView, hand: skin.Hand, model: Any, face_w: int, tip: NDArray[np.float64],
                  tl: NDArray[np.float64], el: NDArray[np.float64], er: NDArray[np.float64], E: NDArray[np.float64],
                  d_range: tuple[float, float], guess_d: float | None, stereo_tip_m: float,
                  same_finger_m: float, min_z: float | None = None) -> tuple[Any, NDArray[np.float64] | None, bool]:
    """A finger pointing at the cameras (its tip inside the silhouette): the tip in depth.

    Returns ``(by_depth, sgbm_cand, confirmed)``: the :func:`fingertip_by_depth` result when its
    tip is farther from the eye than the 2D tip by more than ``stereo_tip_m`` (None otherwise),
    the 2D tip's right-image candidate from the hand's SGBM, and whether the 2D tip was
    confirmed at the hand's far end in 3D (the right image's hand, segmented again, puts it on
    the same finger as the depth tip, within ``same_finger_m``, and not nearer the eye)."""
    dep = fingertip_by_depth(view, hand.mask, E, float(el[0] - er[0]), min_z_m=min_z)
    if dep is None:
        return None, None, False
    r2 = dep[3](tip)
    if np.isfinite(r2) and dep[2] - r2 <= stereo_tip_m:
        d2 = dep[4](tip)
        return None, (None if not np.isfinite(d2) else np.array([tl[0] - d2, tl[1]])), False
    # SGBM is unreliable at the silhouette's tip (the background behind the finger)
    c2 = fing.fingertip_in_rectified_right(view.right, model, tl, er, d_range, face_w, hand.area_px, guess_d)
    if c2 is not None and np.all(np.isfinite(c2)) and tl[0] - c2[0] > 0:
        T2 = view.point(tl, tl[0] - c2[0])[0]
        if float(np.linalg.norm(T2 - E)) >= dep[2] and float(np.linalg.norm(T2 - dep[1])) <= same_finger_m:
            return None, None, True
    return dep, None, False


def _right_tip(view: los.StereoView, hand: skin.Hand, model: Any, face_w: int, tl: NDArray[np.float64],
               er: NDArray[np.float64], E: NDArray[np.float64], cands: list[NDArray[np.float64] | None],
               extra: list[NDArray[np.float64]], m_tip: NDArray[np.float64], d_range: tuple[float, float],
               guess_d: float | None, reach_m: tuple[float, float],
               max_z: float | None = None, min_z: float | None = None) -> NDArray[np.float64] | None:
    """The fingertip in the rectified right image among the candidates: each silhouette
    estimate refined to sub-pixel by a window match within 4 px of it, the first at arm's
    length from the eye, no farther from the cameras than ``max_z`` and no nearer than
    ``min_z`` (metres, None: any); else the search again within the disparities that put the
    tip there; else the first usable candidate within those depths, else the first usable."""
    # the fingertip of the hand segmented again in the right image (window matching at a
    # silhouette is unreliable: the background behind the finger shifts differently)
    cands = cands + [fing.fingertip_in_rectified_right(view.right, model, tl, er, d_range, face_w,
                                                       hand.area_px, guess_d)]
    refined: list[NDArray[np.float64] | None] = []
    for c in cands:
        if c is None:
            continue
        g = float(tl[0] - c[0])
        mt = match_row(view, tl, 11, max(1.0, g - 4.0), g + 4.0)
        refined.append(mt if np.all(np.isfinite(mt)) and abs(mt[0] - c[0]) <= 3.0 else c)
    found = refined + extra + [m_tip]
    tr = _first_within_reach(view, tl, E, found, reach_m, max_z, min_z)
    if tr is None:
        # no candidate at arm's length (the right-image hand not found and the window match on
        # the background): the search again within the disparities that put the tip in reach
        dr = reach_disparities(view, tl, E, reach_m, d_range)
        if dr is not None and max_z is not None:
            lo = max(dr[0], view.f * view.baseline / max_z)
            dr = (lo, dr[1]) if lo <= dr[1] else None
        if dr is not None and min_z is not None and min_z > 0:
            hi = min(dr[1], view.f * view.baseline / min_z)
            dr = (dr[0], hi) if dr[0] <= hi else None
        if dr is not None:
            g = 0.5 * (dr[0] + dr[1])
            c2 = fing.fingertip_in_rectified_right(view.right, model, tl, er, dr, face_w, hand.area_px, g)
            tr = _first_within_reach(view, tl, E, [c2, match_row(view, tl, 11, dr[0], dr[1])], reach_m, max_z, min_z)
    usable = [c for c in found if c is not None and np.all(np.isfinite(c)) and tl[0] - c[0] > 0]
    if tr is None:  # nothing within reach: the first usable candidate within the depths found
        tr = next((c for c in usable if _within_reach(view, tl, E, c, (0.0, np.inf), max_z, min_z)), None)
    if tr is None:
        tr = next(iter(usable), None)
    return tr


def _hull_tip(view: los.StereoView, hand: skin.Hand, model: Any, face: ArrayLike, E: NDArray[np.float64],
              el: NDArray[np.float64], tip: NDArray[np.float64], tl: NDArray[np.float64],
              tr: NDArray[np.float64] | None, d_range: tuple[float, float], guess_d: float | None,
              reach_m: tuple[float, float], offset_px: float, keep_unsaturated_m: float,
              exclude_hand: bool) -> tuple[Any, ...] | None:
    """:func:`fingertip_by_hull`'s result and whether its tip replaces the tip found so far.

    Returns ``(hull, True)`` when that tip lies more than ``offset_px`` off the hull's ray,
    unless the hull's tip floats in front of the hand (farther from the eye by more than
    ``keep_unsaturated_m``) and the tip's own line of sight meets a white, grey or black object
    (which the hull's objects do not include): then None. Returns ``(hull, False)`` when the tip
    lies on the hull's ray: the tip stays and the hull's object is the target (the object no
    longer depends on which side of ``offset_px`` the tip falls: a 0.1 px shift of the eye
    flipped two of 40 fresh trials). None without a hull."""
    hull = fingertip_by_hull(view, hand, model, face, E, tl, d_range, guess_d, reach_m)
    if hull is None:
        return None
    if not hull[3](tip) > offset_px:
        # the tip agrees with the hull's ray: the tip stays, the hull's object is the target
        return hull, False
    if tr is not None and tl[0] - tr[0] > 0:
        T_now = view.point(tl, tl[0] - tr[0])[0]
        if float(np.linalg.norm(hull[2] - E)) - float(np.linalg.norm(T_now - E)) > keep_unsaturated_m:
            b_now = first_object_3d(view, el, tl, E, T_now, hand.mask if exclude_hand else None)
            if b_now is not None and los.classify_color(b_now.color_rgb) in ("white", "grey", "black"):
                return None
    return hull, True


def fingertip_3d(
    view: los.StereoView, hand: skin.Hand, tip: NDArray[np.float64], model: Any, face: ArrayLike,
    eye3: tuple[NDArray[np.float64], ...], d_range: tuple[float, float], fingertip_method: str = "axis",
    reach_m: tuple[float, float] = (0.35, 1.1), stereo_tip_m: float = 0.06, same_finger_m: float = 0.1,
    hull_offset_px: float = 2.0, hull_keep_unsaturated_m: float = 0.15, use_hull: bool = True,
    exclude_hand: bool = True, max_tip_z_m: float | None = None, min_tip_z_m: float | None = None,
    depth_over_hull_m: float = 0.05,
) -> Fingertip3D | None:
    """Stage: the fingertip in the rectified right image and in 3D.

    The 2D tip's end is chosen by its reach from the eye (:func:`fingertip_by_reach`); a blob
    without a clear finger end (:func:`pointloc.fingertip.end_taper` < 0.5) is searched in
    depth (:func:`fingertip_by_depth`) and through the hand (:func:`fingertip_by_hull`); the
    right-image tip is the first candidate at arm's length from the eye (:func:`_right_tip`).
    The parameters are :class:`pointloc.pipeline.LocateConfig`'s.

    Parameters
    ----------
    view : StereoView
    hand : Hand (raw left image)
    tip : (2,) the 2D fingertip, raw left pixels
    model : SkinModel or None
    face : (4,) raw left face box
    eye3 : the result of :func:`eye_3d`
    d_range : (d_min, d_max) pixels
    max_tip_z_m : float, optional
        A right-image candidate putting the tip farther from the cameras than this is passed
        over (a mismatch behind the hand), metres.
    depth_over_hull_m : float
        The tip in depth stands against the tip through the object (:func:`fingertip_by_hull`)
        when it is farther from the eye by more than this, metres.
    min_tip_z_m : float, optional
        The same for a candidate nearer the cameras than this (a mismatch in front of the
        hand, farther than a forearm reaches), metres.

    Returns
    -------
    Fingertip3D or None when no right-image fingertip is found.
    """
    el, tl, er, E, m_tip = eye3
    fw = int(np.asarray(face).reshape(4)[2])
    guess_d = float(tl[0] - m_tip[0]) if np.all(np.isfinite(m_tip)) else None
    axis = fingertip_method == "axis"
    taper = fing.end_taper(hand.mask) if axis else 1.0
    by_depth, sgbm_cand, confirmed = None, None, False
    if axis and stereo_tip_m > 0 and taper < 0.5:
        by_depth, sgbm_cand, confirmed = _tip_in_depth(view, hand, model, fw, tip, tl, el, er, E, d_range,
                                                       guess_d, stereo_tip_m, same_finger_m, min_tip_z_m)
    cands: list[NDArray[np.float64] | None] = []
    if by_depth is not None:
        tip = by_depth[0]
        tl = view.to_rect(tip[None])[0]
        tr: NDArray[np.float64] | None = np.array([tl[0] - view.f * view.baseline / by_depth[1][2], tl[1]])
    else:
        if axis and taper < 0.4 and not confirmed:  # no clear finger end in 2D
            by_reach = fingertip_by_reach(view, hand, model, tl, E, d_range, fw, guess_d, reach_m)
            if by_reach is not None:
                if float(np.hypot(*(by_reach[0] - tip))) > 3.0:
                    tip, tl = by_reach[0], by_reach[1]
                cands.append(by_reach[2])
        tr = _right_tip(view, hand, model, fw, tl, er, E, cands, [] if sgbm_cand is None else [sgbm_cand],
                        m_tip, d_range, guess_d, reach_m, max_tip_z_m, min_tip_z_m)
    if axis and use_hull and hull_offset_px > 0 and taper < 0.5:
        hull = _hull_tip(view, hand, model, face, E, el, tip, tl, tr, d_range, guess_d, reach_m, hull_offset_px,
                         hull_keep_unsaturated_m, exclude_hand)
        if (hull is not None and hull[1] and by_depth is not None
                and float(np.linalg.norm(by_depth[1] - E)) - float(np.linalg.norm(hull[0][2] - E)) > depth_over_hull_m):
            # the depth tip reaches farther from the eye than the hull's: SGBM falls short of a
            # fingertip's reach, never beyond it, so the hull's tip is not the finger's end
            hull = None
        if hull is not None and hull[1]:
            tl = hull[0][1]
            return Fingertip3D(view, hull[0][0], tl, np.array([tl[0] - view.f * view.baseline / hull[0][2][2], tl[1]]),
                               hull[0][4])
        hull_object = hull[0][4] if hull is not None else None
    else:
        hull_object = None
    if tr is None:
        return None
    return Fingertip3D(view, tip, tl, tr, hull_object)


_BLOB_CACHE: list[Any] = []


def _blob_disparities(view: los.StereoView, mask: NDArray[np.bool_], d_range: tuple[float, float],
                      block: int = 5) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float32], float] | None:
    """Disparities of a raw left-image blob's pixels: the rectified pair matched by semi-global
    block matching (``cv2.StereoSGBM``, uniqueness 10 %, left-right check 1 px) in the blob's
    box only, over the whole disparity range ``d_range`` (pixels). Returns ``(raw (N, 2),
    rectified (N, 2), disparities (N,), smallest valid disparity)`` (a pixel is matched when its
    disparity is at least the last), or None when the box is too small for the range. The last
    result is kept (:func:`hand_in_stereo` and :func:`hand_in_front` match the same blob): the
    view compared by identity (its images are read-only), the mask by a copy of its pixels (a
    mask written in place between two calls is another blob)."""
    key = (tuple(float(x) for x in d_range), int(block))
    for v, m, k, val in _BLOB_CACHE:
        if v is view and k == key and m.shape == mask.shape and np.array_equal(m, mask):
            return val
    val = _match_blob(view, mask, d_range, block)
    _BLOB_CACHE[:] = [(view, np.array(mask, dtype=bool), key, val)]
    return val


def _match_blob(view: los.StereoView, mask: NDArray[np.bool_], d_range: tuple[float, float],
                block: int) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float32], float] | None:
    """:func:`_blob_disparities` without the cache."""
    ys, xs = feat.mask_pixels(mask)
    raw = np.column_stack([xs, ys]).astype(np.float64)
    R = view.to_rect(raw)
    H, W = view.gray_left.shape
    d_lo = max(int(np.floor(d_range[0])), 0)
    n_d = 16 * int(np.ceil((d_range[1] - d_lo) / 16))
    u0, v0 = np.floor(R.min(0)).astype(int) - block
    u1, v1 = np.ceil(R.max(0)).astype(int) + block + 1
    v0, v1, u1 = max(int(v0), 0), min(int(v1), H), min(int(u1), W)
    c0 = max(int(u0) - d_lo - n_d, 0)
    if v1 - v0 < block + 2 or u1 - c0 < n_d + d_lo + block:
        return None
    sgbm = cv2.StereoSGBM_create(minDisparity=d_lo, numDisparities=n_d, blockSize=block,
                                 P1=8 * 3 * block * block, P2=32 * 3 * block * block, uniquenessRatio=10,
                                 disp12MaxDiff=1)
    D = sgbm.compute(np.ascontiguousarray(view.left[v0:v1, c0:u1]),
                     np.ascontiguousarray(view.right[v0:v1, c0:u1])).astype(np.float32) / 16.0
    ri = np.clip(np.round(R[:, 1]).astype(int) - v0, 0, v1 - v0 - 1)
    ci = np.clip(np.round(R[:, 0]).astype(int) - c0, 0, u1 - c0 - 1)
    return raw, R, D[ri, ci], float(d_lo)


def blob_disparity(view: los.StereoView, mask: NDArray[np.bool_], d_range: tuple[float, float],
                   block: int = 5, min_matched: int = 20) -> float:
    """The median disparity of a raw left-image blob (pixels): the rectified pair matched by
    semi-global block matching (``cv2.StereoSGBM``, uniqueness 10 %, left-right check 1 px) in
    the blob's box only, over the whole disparity range (no prior on where the blob is).

    Parameters
    ----------
    view : StereoView
    mask : (H, W) bool, the blob in the raw left image
    d_range : (d_min, d_max) pixels
    block : int
        SGBM block size, pixels.
    min_matched : int
        Fewest matched blob pixels for a disparity.

    Returns
    -------
    float, NaN when fewer than ``min_matched`` blob pixels are matched.
    """
    if int(np.count_nonzero(mask)) < min_matched:
        return float("nan")
    found = _blob_disparities(view, mask, d_range, block)
    if found is None:
        return float("nan")
    d = found[2][found[2] >= found[3]]
    return float(np.median(d)) if len(d) >= min_matched else float("nan")


def hand_in_front(view: los.StereoView, hand: skin.Hand, eye3: tuple[NDArray[np.float64], ...],
                  face_w: int, behind_eye_m: float = 0.15, body_front_m: float = 0.08,
                  body_half_width_m: float = 0.25, min_body_share: float = 0.1,
                  min_keep_share: float = 0.25) -> tuple[skin.Hand, float] | None:
    """The hand blob without what stereo puts at the body or behind it (clothes, neck, wall).

    A skin-coloured stripe of the clothes, the neck or a wall merges with the hand in colour;
    in depth the hand is held in front of the body. The blob's pixels are matched in stereo
    (:func:`_blob_disparities`, from half to 2.2 times the eye's disparity); a matched pixel is
    the body's when it is no nearer the cameras than the eye less ``body_front_m`` and within
    ``body_half_width_m`` of the eye sideways (the neck and the torso), or behind the eye by
    more than ``behind_eye_m`` (the background). When such pixels hold at least
    ``min_body_share`` of the blob, the hand is the connected part of the rest (opened by 3x3)
    with the most pixels in front of the body, kept when it holds at least ``min_keep_share``
    of the blob and 10 % of the squared face width.

    Parameters
    ----------
    view : StereoView
    hand : Hand (raw left image)
    eye3 : the result of :func:`eye_3d`
    face_w : int
        Face width, pixels.
    behind_eye_m, body_front_m, body_half_width_m : float
        Metres (see above).
    min_body_share, min_keep_share : float
        Shares of the blob's pixels.

    Returns
    -------
    (the trimmed blob, its depth in metres at its matched pixels' median disparity, NaN with
    fewer than 20) or None when nothing is trimmed.
    """
    el, er, E = eye3[0], eye3[2], eye3[3]
    d_eye = float(el[0] - er[0])
    if hand.area_px < 20 or not d_eye > 0:
        return None
    found = _blob_disparities(view, hand.mask, (0.5 * d_eye, 2.2 * d_eye))
    if found is None:
        return None
    raw, R, d, d_lo = found
    ok = d >= d_lo
    if ok.sum() < 20:
        return None
    P = view.point(R[ok], d[ok])
    body = (P[:, 2] > E[2] + behind_eye_m) | ((P[:, 2] > E[2] - body_front_m)
                                               & (np.abs(P[:, 0] - E[0]) < body_half_width_m))
    if body.sum() < min_body_share * len(raw):
        return None
    H, W = hand.mask.shape
    cut = hand.mask.copy()
    front = np.zeros((H, W), bool)
    bi = raw[ok][body].astype(int)
    cut[bi[:, 1], bi[:, 0]] = False
    fi = raw[ok][~body].astype(int)
    front[fi[:, 1], fi[:, 0]] = True
    cut = cv2.morphologyEx(cut.astype(np.uint8), cv2.MORPH_OPEN, np.ones((3, 3), np.uint8))
    n, lab, stats, _ = skin.components(cut)
    if n < 2:
        return None
    votes = np.bincount(lab[front], minlength=n)
    votes[0] = 0
    k = int(np.argmax(votes))
    area = int(stats[k, 4])
    if votes[k] == 0 or area < min_keep_share * hand.area_px or area < 0.1 * face_w * face_w:
        return None
    m = lab == k
    x, y, w, h = [int(v) for v in stats[k, :4]]
    ys, xs = feat.mask_pixels(m)
    rk = raw[ok].astype(int)
    d_kept = d[ok][m[rk[:, 1], rk[:, 0]]]
    z = view.f * view.baseline / float(np.median(d_kept)) if len(d_kept) >= 20 else float("nan")
    return skin.Hand(m, np.array([xs.mean(), ys.mean()], float), area, hand.side, np.array([x, y, w, h], np.int64)), z


def hand_in_stereo(view: los.StereoView, hand: skin.Hand, eye3: tuple[NDArray[np.float64], ...],
                   behind_eye_m: float = 0.15, max_reach_m: float = 1.1) -> tuple[float, str]:
    """Whether a skin blob can be the pointing hand, from where stereo puts it.

    The hand is held in front of the body and within arm's reach of the eye; a skin-coloured
    wall, floor or piece of furniture is behind the person or far to the side. The blob's
    median disparity (:func:`blob_disparity`) is searched from half to 2.2 times the eye's
    (as far as twice the eye's depth, as near as the cameras allow).

    Parameters
    ----------
    view : StereoView
    hand : Hand (raw left image)
    eye3 : the result of :func:`eye_3d`
    behind_eye_m : float
        A blob this much farther from the cameras than the eye is behind the body, metres.
    max_reach_m : float
        A blob whose centre is farther than this from the eye is out of arm's reach, metres.

    Returns
    -------
    (z, verdict) : the blob's median depth (metres, NaN when unmatched) and ``"ok"``,
    ``"behind"`` (behind the body), ``"out-of-reach"`` or ``"unplaced"`` (no disparity in the
    range: nothing in front of twice the eye's depth, or no texture to match).
    """
    el, er, E = eye3[0], eye3[2], eye3[3]
    d_eye = float(el[0] - er[0])
    d = blob_disparity(view, hand.mask, (0.5 * d_eye, 2.2 * d_eye))
    if not (np.isfinite(d) and d > 0):
        return float("nan"), "unplaced"
    z = view.f * view.baseline / d
    if z > float(E[2]) + behind_eye_m:
        return z, "behind"
    c = view.point(view.to_rect(np.asarray(hand.centroid, float)[None])[0], d)[0]
    if float(np.linalg.norm(c - E)) > max_reach_m:
        return z, "out-of-reach"
    return z, "ok"
