"""Pipelines (chapters chained): :func:`locate`, the object a person points at, in 3D.

``pointloc locate`` (``pointloc/cli/locate.py``) calls :func:`locate_files`; notebooks 02 and 03
and ``pointloc bench`` (:mod:`pointloc.bench_locate`) call :func:`locate`.

Stages (each timed in ``timing_ms``):

1. ``face_eye``: face (Haar in skin windows) and the line-of-sight eye, refined to the iris
   (chapter 2, :mod:`pointloc.features`);
2. ``hand``: skin model from the face, the pointing hand and its fingertip (chapter 2);
3. ``rectify``: the pair warped to rectified geometry (maps cached per rig);
4. ``stereo``: the eye matched along its epipolar line (chapter 5,
   :func:`pointloc.depth.match_along_epipolar`), the fingertip from the hand segmented again in
   the right image, the fingertip end chosen by its distance from the eye in 3D; a finger
   pointing at the cameras (its tip inside the hand's silhouette) is found in depth instead:
   the hand's point farthest from the eye in a semi-global match of the hand's box
   (:func:`fingertip_by_depth`); for a hand blob without a clear finger end, the object whose
   line of sight from the eye runs through the hand in both views fixes the fingertip and is the
   target (:func:`fingertip_by_hull`);
5. ``los``: the 3D line of sight cast into the stereo depth along the 2D line, the first surface
   it meets and the object there (chapter 3, :mod:`pointloc.los`), or the first object on the 2D
   line;
6. ``triangulate``: the target's centre on the 3D ray (or, for a line of sight nearly along the
   viewing direction, from the blob's own stereo), its pixels, disparity and distance.

A scene without a face, an eye, a hand or a target is a normal result with that ``status``;
images that are not (H, W, 3) uint8 or a rig whose image size differs from the images raise
:class:`pointloc.errors.InputError`.
"""
from __future__ import annotations

import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Literal

import cv2
import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import features as feat
from . import los
from .camera import StereoRig
from .errors import DegenerateError, InputError

__all__ = ["LocateResult", "locate", "fingertip_by_depth", "fingertip_by_hull", "locate_files", "evaluate_locate", "evaluate_pixel", "feature_table", "STATUSES"]

#: Every status :func:`locate` can return.
STATUSES = ("ok", "no-face", "no-eye", "no-hand", "no-target")


@dataclass
class LocateResult:
    """Result of :func:`locate` (JSON via :meth:`to_dict`).

    Attributes
    ----------
    status : str
        One of :data:`STATUSES`.
    face : (4,) int ``[x, y, w, h]`` or None, left image
    eye, fingertip : (2,) float (u, v) or None, left image
    eye_right, fingertip_right : (2,) or None, right image
    eye_m, fingertip_m : (3,) metres or None, left camera frame
    target : dict or None
        ``pixel`` [u, v] (object centroid, left), ``pixel_right``, ``disparity_px``,
        ``position_m`` [X, Y, Z] (object centre, left camera frame), ``distance_m`` (from the
        left camera), ``label`` ("<colour> <shape>"), ``color``, ``shape``, ``method``
        ("3d" or "2d": which line of sight chose it; "hull": the object pointed through the hand,
        :func:`fingertip_by_hull`), ``box`` [x, y, w, h], ``color_rgb`` (the
        blob's median colour), ``position_source`` ("ray": the line of sight's point at the
        blob centroid, "stereo": the blob's own stereo centre, or "hit": the ray's point at its
        hit pushed on, with ``object_behind_m``), ``position_ray_m`` and
        ``position_stereo_m`` (both estimates; the latter None when the blob is not matched).
    timing_ms : dict
        Milliseconds per stage and ``total``.
    candidates : list of dict
        The objects located (``pixel``, ``label``, ``position_m``, ``method``): the chosen
        target (empty without one).
    """

    status: str
    face: NDArray[np.int64] | None = None
    eye: NDArray[np.float64] | None = None
    fingertip: NDArray[np.float64] | None = None
    eye_right: NDArray[np.float64] | None = None
    fingertip_right: NDArray[np.float64] | None = None
    eye_m: NDArray[np.float64] | None = None
    fingertip_m: NDArray[np.float64] | None = None
    target: dict[str, Any] | None = None
    timing_ms: dict[str, float] = field(default_factory=dict)
    candidates: list[dict[str, Any]] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (arrays as lists, None kept as null)."""

        def lst(a: Any) -> Any:
            return None if a is None else [float(x) for x in np.asarray(a).reshape(-1)]

        return {
            "status": self.status,
            "face": None if self.face is None else [int(x) for x in self.face],
            "eye": lst(self.eye),
            "fingertip": lst(self.fingertip),
            "eye_right": lst(self.eye_right),
            "fingertip_right": lst(self.fingertip_right),
            "eye_m": lst(self.eye_m),
            "fingertip_m": lst(self.fingertip_m),
            "target": self.target,
            "candidates": self.candidates,
            "timing_ms": {k: round(float(v), 3) for k, v in self.timing_ms.items()},
        }


def _check_inputs(left: ArrayLike, right: ArrayLike, rig: StereoRig) -> tuple[NDArray[np.uint8], NDArray[np.uint8]]:
    lf = feat.as_rgb(left, "left")
    rt = feat.as_rgb(right, "right")
    if not isinstance(rig, StereoRig):
        raise InputError(f"rig must be a StereoRig, got {type(rig).__name__}")
    if lf.shape != rt.shape:
        raise InputError(f"left and right images differ in size: {lf.shape[1]}x{lf.shape[0]} vs "
                         f"{rt.shape[1]}x{rt.shape[0]}")
    for name, cam, im in (("left", rig.left, lf), ("right", rig.right, rt)):
        if (cam.width, cam.height) != (im.shape[1], im.shape[0]):
            raise InputError(f"rig {name} camera is {cam.width}x{cam.height} but the {name} image is "
                             f"{im.shape[1]}x{im.shape[0]}")
    return lf, rt


def _ray_point_at_pixel(view: los.StereoView, origin: NDArray[np.float64], direction: NDArray[np.float64],
                        uv_rect: ArrayLike) -> NDArray[np.float64]:
    """The point of a 3D ray (rectified left frame) nearest the viewing ray of a rectified pixel."""
    p = np.asarray(uv_rect, float).reshape(2)
    ray = np.array([(p[0] - view.cx) / view.f, (p[1] - view.cy) / view.f, 1.0])
    ray /= np.linalg.norm(ray)
    b = float(ray @ direction)
    den = 1.0 - b * b
    if den < 1e-9:
        return origin.copy()
    s = (b * float(ray @ origin) - float(origin @ direction)) / den
    return origin + s * direction


def _match_row(view: los.StereoView, uv: NDArray[np.float64], window: int, d_min: float,
               d_max: float) -> NDArray[np.float64]:
    """:func:`pointloc.depth.match_along_epipolar` (rectified, NCC) of one rectified left pixel,
    on the band of rows its window needs (the whole image need not be converted per call)."""
    from .depth import match_along_epipolar

    H = view.gray_left.shape[0]
    r = window // 2 + 2
    v0 = int(max(0, np.floor(uv[1]) - r))
    v1 = int(min(H, np.ceil(uv[1]) + r + 1))
    if v1 - v0 < window or d_max < d_min:
        # no disparity to search (a right-image candidate on the wrong side of the left pixel)
        return np.array([np.nan, np.nan])
    p = np.array([[uv[0], uv[1] - v0]])
    m, _ = match_along_epipolar(view.gray_left[v0:v1], view.gray_right[v0:v1], p, rectified=True,
                                window=window, min_disparity=d_min, max_disparity=d_max)
    return m[0] + np.array([0.0, v0])


def _blob_center_stereo(view: los.StereoView, blob: los.Blob, d_guess: float) -> NDArray[np.float64] | None:
    """An object's centre from its own blob (rectified left frame): the centroid matched along
    its row (window about half the blob, disparity within 30 % of ``d_guess``), pushed back
    along the viewing ray by half the blob's smaller side. None when it cannot be matched."""
    w, h = int(blob.box[2]), int(blob.box[3])
    if min(w, h) < 6 or not np.isfinite(d_guess) or d_guess <= 0:
        return None
    win = int(np.clip(0.5 * min(w, h), 7, 31)) | 1
    m = _match_row(view, blob.centroid, win, max(1.0, 0.7 * d_guess), 1.3 * d_guess)
    if not np.all(np.isfinite(m)):
        return None
    d = float(blob.centroid[0] - m[0])
    if d <= 0:
        return None
    S = view.point(blob.centroid, d)[0]
    r = 0.5 * min(w, h) * S[2] / view.f
    return S + r * S / np.linalg.norm(S)


def fingertip_by_depth(
    view: los.StereoView, hand_mask: NDArray[np.bool_], E: NDArray[np.float64], d_guess: float,
    top_percent: float = 3.0, block: int = 5, disparity_range: tuple[float, float] = (0.6, 2.0),
    max_behind_eye_m: float | None = 0.0,
    uniqueness: int = 5,
    speckle_px: int = 0,
    lr_check_px: int = -1,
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
    cands: list[NDArray[np.float64] | None], reach_m: tuple[float, float],
) -> NDArray[np.float64] | None:
    """Among right-image fingertip candidates (in order of preference), the first whose 3D
    fingertip is at arm's length from the eye; None when there is none."""
    for c in cands:
        if _within_reach(view, tl, E, c, reach_m):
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
                  c: NDArray[np.float64] | None, reach_m: tuple[float, float]) -> bool:
    """Whether the right-image fingertip ``c`` puts the 3D fingertip at arm's length from the eye."""
    if c is None or not np.all(np.isfinite(c)) or tl[0] - c[0] <= 0:
        return False
    reach = float(np.linalg.norm(view.point(tl, tl[0] - c[0])[0] - E))
    return reach_m[0] <= reach <= reach_m[1]


def _fingertip_by_reach(
    view: los.StereoView, hand: feat.Hand, model: Any, tl: NDArray[np.float64], E: NDArray[np.float64],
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
        lp, lm, _ = feat.fingertip_ends(hand.mask)
    except Exception:
        return None
    blob_r = feat.hand_blob_in_rectified_right(view.right, model, tl, d_range, face_w, hand.area_px, guess_d)
    if blob_r is None or blob_r.sum() < 3:
        return None
    rp, rm, _ = feat.fingertip_ends(blob_r)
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


def _rect_mask(view: los.StereoView, mask: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """A raw left-image mask mapped to the rectified left image (pixels moved, 3x3 closed)."""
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


def fingertip_by_hull(
    view: los.StereoView, hand: feat.Hand, model: Any, face_box: ArrayLike, E: NDArray[np.float64],
    tip_rect: NDArray[np.float64], d_range: tuple[float, float], guess_d: float | None,
    reach_m: tuple[float, float] = (0.35, 1.1),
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

    Returns
    -------
    (tip raw left (2,), tip rectified left (2,), tip rectified-left-frame point (3,) m,
    off_ray(uv_raw) -> float (pixels from a raw left pixel to the ray's image), the object) or
    None when no object's ray runs through the hand.
    """
    fw = int(np.asarray(face_box).reshape(4)[2])
    hl = _rect_mask(view, hand.mask)
    hr = feat.hand_blob_in_rectified_right(view.right, model, tip_rect, d_range, fw, hand.area_px, guess_d)
    if hr is None or not hl.any():
        return None
    el = view.project_rect(E[None])[0]
    roi = _cone_roi(view, el, hl)
    if roi is None:
        return None
    H, W = hl.shape
    fr = np.round(np.r_[view.to_rect(np.asarray(face_box, float).reshape(4)[:2][None])[0],
                        np.asarray(face_box).reshape(4)[2:]]).astype(int)
    person = feat.person_mask((H, W), fr) | cv2.dilate(hl.astype(np.uint8), np.ones((5, 5), np.uint8)).astype(bool)
    # objects in front of the person (no farther from the cameras than the eye, by 0.3 m): the
    # clothes and the room behind are not pointed at through the hand
    found = los.objects_3d(view, exclude=person, roi=roi, disparity_range=d_range, scale=2, classify=False)
    objs = [o for o in found if o.center[2] <= E[2] + 0.3]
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


def _blob_size_m(view: los.StereoView, blob: los.Blob, depth_m: float) -> tuple[float, float]:
    """The blob's box sides (smaller, larger) in metres at ``depth_m``."""
    w, h = float(blob.box[2]), float(blob.box[3])
    k = max(depth_m, 0.05) / view.f
    return min(w, h) * k, max(w, h) * k


def _reaches_window_edge(view: los.StereoView, uv_seed: NDArray[np.float64], size_px: float,
                         blob: los.Blob) -> bool:
    """Whether a blob of :func:`pointloc.los.segment_at` (seed ``uv_seed``, rectified left px;
    ``size_px``) touches the edge of the window it searched, where that edge is not the
    image's (the blob is larger than the window: a stand, the table or the wall)."""
    H, W = view.gray_left.shape
    u0, v0 = (round(float(x)) for x in uv_seed)
    half = int(max(12, 1.6 * size_px))
    x0, x1 = max(0, u0 - half), min(W, u0 + half + 1)
    y0, y1 = max(0, v0 - half), min(H, v0 + half + 1)
    bx, by, bw, bh = (int(x) for x in blob.box)
    return bool((bx <= x0 and x0 > 0) or (bx + bw >= x1 and x1 < W)
                or (by <= y0 and y0 > 0) or (by + bh >= y1 and y1 < H))


def _grow_at(view: los.StereoView, cast: los.RayCast, hit: int,
             saturated: bool = False) -> tuple[los.Blob | None, bool]:
    """:func:`pointloc.los.segment_at` of the object seeded at the ray's hit ``hit``
    (:func:`pointloc.los.object_seed`): the blob (None when it has no seed or cannot be grown)
    and whether it reaches the edge of the window searched (it is larger than the window: a
    stand, the table or the wall)."""
    seed = los.object_seed(view, cast, hit=hit, saturated=saturated)
    if seed is None:
        return None, False
    uv_s, c0, i0, d0 = seed
    size_px = 0.1 * view.f / max(float(cast.points[hit, 2]), 0.1)
    blob = los.segment_at(view, uv_s, d0, size_px, seed_chroma=c0, seed_intensity=i0, classify=False)
    if blob is None:
        return None, False
    return blob, _reaches_window_edge(view, uv_s, size_px, blob)


def _grow_dark_at(view: los.StereoView, cast: los.RayCast, hit: int, reach_m: float,
                  dark_max: float = 150.0, run: int = 3) -> tuple[los.Blob | None, bool]:
    """A plain dark object on the ray beyond the hit ``hit``, within ``reach_m`` metres along
    the ray: the first run of ``run`` samples whose R + G + B is below ``dark_max`` seeds a
    blob of that brightness, grown without a depth test (a plain black surface has no texture
    to match, so the ray's depth never meets it). Returns the blob (or None) and whether it
    reaches the edge of the window searched."""
    P = cast.ray_points
    if len(P) == 0:
        return None, False
    s_ray = (P - cast.origin) @ cast.direction
    idx = np.flatnonzero((np.arange(len(P)) >= hit) & (s_ray - s_ray[hit] <= reach_m))
    if len(idx) < run:
        return None, False
    H, W = view.gray_left.shape
    ij = np.clip(np.round(cast.uv[idx]).astype(int), 0, [W - 1, H - 1])
    ssum = view.left[ij[:, 1], ij[:, 0]].astype(np.float64).sum(axis=1)
    dark = ssum < dark_max
    k = next((j for j in range(len(idx) - run + 1) if dark[j:j + run].all()), None)
    if k is None:
        return None, False
    j = idx[k + run // 2]
    z = float(P[j, 2])
    if z <= 0.05:
        return None, False
    size_px = 0.1 * view.f / max(z, 0.1)
    uv_s = cast.uv[j]
    blob = los.segment_at(view, uv_s, view.f * view.baseline / z, size_px,
                          seed_chroma=np.array([1 / 3, 1 / 3]), seed_intensity=float(np.median(ssum[k:k + run])),
                          depth_check=False, classify=False)
    if blob is None:
        return None, False
    return blob, _reaches_window_edge(view, uv_s, size_px, blob)


def _first_object_3d(view: los.StereoView, el: NDArray[np.float64], tl: NDArray[np.float64], E: NDArray[np.float64],
                     T: NDArray[np.float64], hand_mask: NDArray[np.bool_] | None,
                     object_size_m: tuple[float, float] | None = None,
                     next_hits_m: float = 0.2, max_next_hits: int = 3, hand_hit_m: float = 0.0,
                     centre_out: list[NDArray[np.float64]] | None = None,
                     behind_m: float = 0.0) -> los.Blob | None:
    """The object the 3D line of sight from ``E`` through ``T`` (rectified left frame) meets
    first: :func:`pointloc.los.cast_ray` (the hand's pixels, dilated by 3 px, skipped: the line of
    sight of a finger pointing at the cameras crosses its own hand in the image), then
    :func:`pointloc.los.object_seed` and :func:`pointloc.los.segment_at` (a 5x5 blob of the hit's
    median colour when the object cannot be grown). None without a hit.

    With ``object_size_m = (smallest, largest)``, a blob whose box sides (metres at the hit's
    depth) are not both within that range, or that reaches the edge of the window
    :func:`pointloc.los.segment_at` searched, is not an object on its own (a thin strip of the
    table top or of the background just behind the object's top, a sliver of a stand, or the
    stand or the table with the object merged into it). The candidates then are: the object
    grown from the coloured samples at the same hit (``object_seed(saturated=True)``: an
    object hit on its white stripes or at its edge), the objects at the ray's next hits within
    ``next_hits_m`` metres along it (at most ``max_next_hits``: the ray grazed the table top or
    the wall just behind the object), and a plain dark object on the ray within the same reach
    (:func:`_grow_dark_at`: no texture, so the ray's depth never meets it). Of those of an
    object's size, the one whose centroid lies nearest the 2D line of sight relative to its
    half-size, and within it, is the object (the line of sight passes through the target's
    centre); without one, the first blob stands."""
    hand_rect = None
    if hand_mask is not None:
        H, W = view.gray_left.shape
        ys, xs = feat.mask_pixels(hand_mask)
        q = np.round(view.to_rect(np.column_stack([xs, ys]).astype(np.float64))).astype(int)
        q = q[(q[:, 0] >= 0) & (q[:, 0] < W) & (q[:, 1] >= 0) & (q[:, 1] < H)]
        hand_rect = np.zeros((H, W), bool)
        if len(q):
            x0, y0 = np.maximum(q.min(0) - 4, 0)
            x1, y1 = np.minimum(q.max(0) + 5, [W, H])
            crop = np.zeros((y1 - y0, x1 - x0), np.uint8)
            crop[q[:, 1] - y0, q[:, 0] - x0] = 1
            hand_rect[y0:y1, x0:x1] = cv2.dilate(crop, np.ones((7, 7), np.uint8)) > 0
    cast = los.cast_ray(view, el, tl, E, T, exclude=hand_rect)
    if cast.hit < 0:
        return None
    blob, cut = _grow_at(view, cast, cast.hit)

    def plausible(b: los.Blob | None, b_cut: bool, hit: int) -> bool:
        if b is None or object_size_m is None:
            return b is not None
        lo, hi = _blob_size_m(view, b, float(cast.points[hit, 2]))
        return not b_cut and lo >= object_size_m[0] and hi <= object_size_m[1]

    if object_size_m is not None and hand_hit_m > 0:
        # the hand's own edge, just beyond the fingertip: the next hit is the first
        while (len(cast.hits) > 1 and float(cast.s[cast.hit]) < hand_hit_m
               and not plausible(blob, cut, cast.hit)):
            cast.hits = cast.hits[1:]
            cast.hit = cast.hits[0]
            blob, cut = _grow_at(view, cast, cast.hit)

    if object_size_m is not None and not plausible(blob, cut, cast.hit):
        # not an object's size: the object by its own colour at the same hit, the object at
        # the next hits, or a plain dark object; of those of an object's size, the one whose
        # centroid lies nearest the 2D line of sight relative to its half-size, within it (the
        # line of sight passes through the object's centre)
        ray2 = los.line_of_sight_2d(el, tl)
        nrm = np.array([-ray2.direction[1], ray2.direction[0]])
        best: tuple[float, los.Blob | None] = (1.0, None)

        def consider(b: los.Blob | None, b_cut: bool, hit: int) -> None:
            nonlocal best
            if not plausible(b, b_cut, hit):
                return
            assert b is not None
            off = abs(float((b.centroid - ray2.origin) @ nrm)) / max(0.5 * float(min(b.box[2:])), 1.0)
            if off <= best[0]:
                best = (off, b)

        plain = los.object_seed(view, cast)
        sat = los.object_seed(view, cast, saturated=True)
        if sat is not None and plain is not None and not (
                np.allclose(sat[0], plain[0]) and np.allclose(sat[1], plain[1], atol=0.01)):
            consider(*_grow_at(view, cast, cast.hit, saturated=True), cast.hit)  # else: the same blob
        s0 = float(cast.s[cast.hit])
        for h in cast.hits[1:1 + max_next_hits]:
            if float(cast.s[h]) - s0 > next_hits_m:
                break
            consider(*_grow_at(view, cast, h), h)
        consider(*_grow_dark_at(view, cast, cast.hit, next_hits_m), cast.hit)
        if best[1] is not None:
            return best[1]
        if centre_out is not None and behind_m > 0:
            centre_out.append(cast.ray_points[cast.hit] + behind_m * cast.direction)
    if blob is None:  # keep the hit: a small blob around the seed, its median colour
        seed = los.object_seed(view, cast)
        assert seed is not None
        uv_s = seed[0]
        H, W = view.gray_left.shape
        u, v = int(round(uv_s[0])), int(round(uv_s[1]))
        patch = view.left[max(v - 2, 0):min(v + 3, H), max(u - 2, 0):min(u + 3, W)].reshape(-1, 3)
        col = np.median(patch, axis=0) if len(patch) else np.zeros(3)
        blob = los.Blob(1, uv_s.copy(), 1, np.array([u - 2, v - 2, 5, 5]), col.astype(np.float64),
                        "unknown", "box", np.zeros((0, 2), np.int64))
    return blob


def locate(
    left: ArrayLike,
    right: ArrayLike,
    rig: StereoRig,
    eye_side: Literal["right", "left"] = "right",
    fingertip_method: Literal["axis", "boundary"] = "axis",
    skin: Literal["adaptive", "report"] = "adaptive",
    los_method: Literal["3d", "2d"] = "3d",
    min_depth_m: float = 0.3,
    max_depth_m: float = 6.0,
    window: int = 9,
    reach_m: tuple[float, float] = (0.35, 1.1),
    stereo_tip_m: float = 0.06,
    color_names: tuple[str, ...] | None = los.OBJECT_COLOR_NAMES,
    exclude_hand: bool = True,
    stereo_center_cos: float = 0.6,
    stereo_center_max_m: float = 0.2,
    same_finger_m: float = 0.1,
    hull_offset_px: float = 2.0,
    hull_keep_unsaturated_m: float = 0.15,
    object_size_m: tuple[float, float] | None = (0.03, 0.25),
    hand_hit_m: float = 0.12,
    object_behind_m: float = 0.0,
) -> LocateResult:
    """Find the pointing person's eye and fingertip, the object pointed at and its 3D position.

    Parameters
    ----------
    left, right : (H, W, 3) uint8 RGB
        The stereo pair as captured (lens distortion is handled through the rig).
    rig : StereoRig
        Calibration of the pair; its image size must be the images' size.
    eye_side : {"right", "left"}
        The subject's eye the line of sight starts from.
    fingertip_method : {"axis", "boundary"}
        Chapter 2 fingertip method (default: the principal-axis method).
    skin : {"adaptive", "report"}
        Skin model learnt from the face, or the report's fixed thresholds.
    los_method : {"3d", "2d"}
        ``"3d"`` (default): cast the 3D line of sight into the scene's depth and take the first
        surface it meets (falls back to 2D when it meets none); ``"2d"``: the first segmented
        object on the 2D line after the fingertip.
    min_depth_m, max_depth_m : float
        Depth range searched along epipolar lines, metres.
    window : int
        Odd window side for matching the eye along its epipolar line, pixels (9: larger
        windows take in the nose and cheeks, nearer the cameras than the eye, and bias the
        disparity by up to 1.6 px at 21 px).
    reach_m : (float, float)
        Plausible eye-to-fingertip distances, metres (chooses between fingertip matches).
    stereo_tip_m : float
        With the ``"axis"`` method, the fingertip is taken from depth
        (:func:`fingertip_by_depth`) when the hand's farthest point from the eye is this much
        farther than the 2D tip (a finger pointing toward the cameras) and the blob has no clear
        finger end (:func:`pointloc.features.end_taper` < 0.5), metres; 0 disables it.
    same_finger_m : float
        The 2D tip is kept against the depth tip when, triangulated from the hand segmented
        again in the right image, it is at least as far from the eye as the depth tip's reach
        and within this distance of the depth tip in 3D (the same finger: SGBM is unreliable
        at the silhouette's tip, where the background shows behind the finger), metres.
    hull_offset_px : float
        With the ``"axis"`` method and a blob without a clear finger end
        (:func:`pointloc.features.end_taper` < 0.5), the fingertip is taken from
        :func:`fingertip_by_hull` (the object whose line of sight from the eye runs through the
        hand in both views; the tip where that ray leaves the hand) when the fingertip found
        so far lies more than this many pixels off that ray; 0 disables it. Only with
        ``los_method="3d"`` (the 2D method stays the plain 2D search).
    hull_keep_unsaturated_m : float
        When the hull's tip is farther from the eye than the tip found so far by more than this
        (metres) and that tip's own line of sight meets a white, grey or black object (which
        :func:`pointloc.los.objects_3d` does not see), the tip found so far stays.
    color_names : tuple of str or None
        Vocabulary of the target's colour name (default: the studio objects' colours,
        :data:`pointloc.los.OBJECT_COLOR_NAMES`, where an unsaturated object is black or white);
        None: any name of :func:`pointloc.los.classify_color` (with grey).
    exclude_hand : bool
        The hand blob's pixels (dilated by 3 px) are not searched by the 3D line of sight (a
        finger pointing toward the cameras has its line of sight cross its own hand).
    stereo_center_cos, stereo_center_max_m : float
        The target's centre is the blob's own stereo centre (centroid matched along its row,
        pushed back by half its smaller side) instead of the line of sight's point at the
        centroid when the line of sight makes an angle with the centroid's viewing ray whose
        cosine exceeds ``stereo_center_cos`` (the ray then fixes the depth badly) and the two
        agree within ``stereo_center_max_m`` metres.

    object_size_m : (float, float) or None
        Smallest and largest box side of an object, metres: with the 3D line of sight, a blob
        grown at the ray's first hit that is not of an object's size (a strip of the table's
        edge or the background, a stand, or an object merged into its stand) gives way to the
        object grown by its own colour there or at the ray's next hits
        (:func:`_first_object_3d`); None: the first blob always stands.
    hand_hit_m : float
        With ``object_size_m``, a first hit of the 3D line of sight within this distance of
        the fingertip whose blob is not of an object's size is the hand's own edge (beyond the
        dilated hand mask) and is passed over, metres; 0 disables it.
    object_behind_m : float
        When the first blob stands although it is not of an object's size (no candidate
        found), the target's centre is the ray's point at the hit pushed this far on along
        the ray (``position_source="hit"``) instead of the ray's point at the blob's centroid,
        metres; 0 (default) disables it (a fixed 4 cm helped six trials and hurt six of the
        tuning trials: the depth from the surface hit to the centre varies with the object).

    Returns
    -------
    LocateResult
    """
    t_all = time.perf_counter()
    if not 0 < min_depth_m < max_depth_m:
        raise InputError(f"depths must be 0 < min_depth_m < max_depth_m, got {min_depth_m} and {max_depth_m} m")
    lf, rt = _check_inputs(left, right, rig)
    timing: dict[str, float] = {}

    def tick(name: str, t0: float) -> float:
        t1 = time.perf_counter()
        timing[name] = (t1 - t0) * 1e3
        return t1

    def done(res: LocateResult) -> LocateResult:
        timing["total"] = (time.perf_counter() - t_all) * 1e3
        res.timing_ms = timing
        return res

    # 1-2. chapter 2 features in the left image
    t0 = time.perf_counter()
    fe = feat.detect_face_and_eye(lf, which=eye_side)
    t0 = tick("face_eye", t0)
    if fe.face is None:
        return done(LocateResult("no-face"))
    if fe.eye is None:
        return done(LocateResult("no-eye", face=fe.face))
    ft = feat.detect_hand_and_fingertip(lf, fe.face, fe.eye, skin=skin, fingertip_method=fingertip_method)
    t0 = tick("hand", t0)
    res = LocateResult("ok", face=fe.face, eye=fe.eye)
    if ft is None:
        res.status = "no-hand"
        return done(res)
    hand, tip, model, _ = ft
    res.fingertip = tip

    # 3. rectified pair; eye and fingertip matched along their epipolar lines (rows)
    view = los.stereo_view(rig, lf, rt)
    t0 = tick("rectify", t0)
    fB = view.f * view.baseline
    d_min, d_max = fB / max_depth_m, fB / min_depth_m
    el, tl = view.to_rect(np.vstack([fe.eye, tip]))
    m = np.vstack([_match_row(view, el, window, d_min, d_max), _match_row(view, tl, window, d_min, d_max)])
    er = m[0]
    if not np.all(np.isfinite(er)):
        res.status = "no-eye"
        return done(res)
    E = view.point(el, el[0] - er[0])[0]
    # which end of the hand blob is the fingertip: the one at arm's length from the eye (the
    # elbow end is nearer), found by pairing the blob's ends with those of the right-image blob
    guess_d = float(tl[0] - m[1, 0]) if np.all(np.isfinite(m[1])) else None
    cands: list[NDArray[np.float64] | None] = []
    by_reach = None
    by_depth = None
    sgbm_cand: NDArray[np.float64] | None = None  # the 2D tip's disparity in the hand's SGBM
    confirmed = False  # the 2D tip confirmed at the hand's far end in 3D
    taper = feat.end_taper(hand.mask) if fingertip_method == "axis" else 1.0
    if fingertip_method == "axis" and stereo_tip_m > 0 and taper < 0.5:
        # no clear finger end in 2D; a finger pointing at the cameras has its tip inside the
        # silhouette, farther from the eye in 3D than the 2D tip by more than stereo_tip_m
        dep = fingertip_by_depth(view, hand.mask, E, float(el[0] - er[0]))
        if dep is not None:
            r2 = dep[3](tip)
            if not np.isfinite(r2) or dep[2] - r2 > stereo_tip_m:
                by_depth = dep
                # SGBM is unreliable at the silhouette's tip (the background behind the finger):
                # the 2D tip stands when the right image's hand, segmented again, puts it on the
                # same finger as the depth tip (within same_finger_m in 3D) and not nearer the eye
                c2 = feat.fingertip_in_rectified_right(view.right, model, tl, er, (d_min, d_max),
                                                       int(fe.face[2]), hand.area_px, guess_d)
                if c2 is not None and np.all(np.isfinite(c2)) and tl[0] - c2[0] > 0:
                    T2 = view.point(tl, tl[0] - c2[0])[0]
                    if (float(np.linalg.norm(T2 - E)) >= dep[2]
                            and float(np.linalg.norm(T2 - dep[1])) <= same_finger_m):
                        by_depth, confirmed = None, True
            else:
                d2 = dep[4](tip)
                sgbm_cand = None if not np.isfinite(d2) else np.array([tl[0] - d2, tl[1]])
    if by_depth is not None:
        tip = by_depth[0]
        res.fingertip = tip
        tl = view.to_rect(tip[None])[0]
        Tp = by_depth[1]
        cands.append(np.array([tl[0] - fB / Tp[2], tl[1]]))
    elif fingertip_method == "axis" and taper < 0.4 and not confirmed:  # no clear finger end in 2D
        by_reach = _fingertip_by_reach(view, hand, model, tl, E, (d_min, d_max), int(fe.face[2]), guess_d, reach_m)
    if by_reach is not None:
        tip_raw, tl_new, tr_new = by_reach
        if float(np.hypot(*(tip_raw - tip))) > 3.0:
            tip, tl = tip_raw, tl_new
            res.fingertip = tip
        cands.append(tr_new)
    if by_depth is not None:
        tr = cands[0]
    else:
        # the fingertip of the hand segmented again in the right image (window matching at a
        # silhouette is unreliable: the background behind the finger shifts differently)
        cands.append(feat.fingertip_in_rectified_right(view.right, model, tl, er, (d_min, d_max),
                                                       int(fe.face[2]), hand.area_px, guess_d))
        # each silhouette estimate refined to sub-pixel by a window match within 4 px of it
        refined: list[NDArray[np.float64] | None] = []
        for c in cands:
            if c is None:
                continue
            g = float(tl[0] - c[0])
            mt = _match_row(view, tl, 11, max(1.0, g - 4.0), g + 4.0)
            refined.append(mt if np.all(np.isfinite(mt)) and abs(mt[0] - c[0]) <= 3.0 else c)
        extra = [] if sgbm_cand is None else [sgbm_cand]
        found = refined + extra + [m[1]]
        tr = _first_within_reach(view, tl, E, found, reach_m)
        if tr is None:
            # no candidate at arm's length from the eye (the right-image hand not found and the
            # window match on the background): the search again, restricted to the
            # disparities that put the fingertip within reach
            dr = reach_disparities(view, tl, E, reach_m, (d_min, d_max))
            if dr is not None:
                g = 0.5 * (dr[0] + dr[1])
                c2 = feat.fingertip_in_rectified_right(view.right, model, tl, er, dr, int(fe.face[2]),
                                                       hand.area_px, g)
                mt = _match_row(view, tl, 11, dr[0], dr[1])
                tr = _first_within_reach(view, tl, E, [c2, mt], reach_m)
        if tr is None:  # nothing within reach: the first usable candidate found
            tr = next((c for c in found if c is not None and np.all(np.isfinite(c)) and tl[0] - c[0] > 0), None)
    hull_obj: los.Object3D | None = None
    if fingertip_method == "axis" and hull_offset_px > 0 and taper < 0.5 and los_method == "3d":
        # no clear finger end in 2D: the object whose line of sight from the eye runs through
        # the hand in both views fixes the ray, and the fingertip is where it leaves the hand
        hull = fingertip_by_hull(view, hand, model, fe.face, E, tl, (d_min, d_max), guess_d, reach_m)
        reach_now = float("nan")
        if tr is not None and tl[0] - tr[0] > 0:
            reach_now = float(np.linalg.norm(view.point(tl, tl[0] - tr[0])[0] - E))
        # the hull's tip wins when the tip found so far is off its ray
        use = hull is not None and hull[3](tip) > hull_offset_px
        if use and hull is not None and los_method == "3d" and np.isfinite(reach_now) \
                and float(np.linalg.norm(hull[2] - E)) - reach_now > hull_keep_unsaturated_m:
            # the hull's tip far beyond the tip found so far (floating in front of the hand):
            # when that tip's own line of sight meets a white, grey or black object (no
            # candidate of the hull), it stands
            T_now = view.point(tl, tl[0] - tr[0])[0]
            b_now = _first_object_3d(view, el, tl, E, T_now, hand.mask if exclude_hand else None)
            if b_now is not None and los.classify_color(b_now.color_rgb) in ("white", "grey", "black"):
                use = False
        if use and hull is not None:
            tip, tl, T_h, hull_obj = hull[0], hull[1], hull[2], hull[4]
            res.fingertip = tip
            tr = np.array([tl[0] - fB / T_h[2], tl[1]])
    t0 = tick("stereo", t0)
    if tr is None:
        res.status = "no-hand"
        return done(res)
    T = view.point(tl, tl[0] - tr[0])[0]
    res.eye_right = view.from_rect(er, "right")[0]
    res.fingertip_right = view.from_rect(np.array([tr[0], tl[1]]), "right")[0]
    res.eye_m, res.fingertip_m = view.to_left_frame(E)[0], view.to_left_frame(T)[0]

    # 4. the line of sight: 3D ray cast into the scene, or the 2D first object
    try:
        o, dvec = los.line_of_sight_3d(E, T)
        ray2 = los.line_of_sight_2d(el, tl)
    except DegenerateError:
        res.status = "no-hand"
        return done(res)
    blob: los.Blob | None = None
    hit_centre: list[NDArray[np.float64]] = []
    method = los_method
    if hull_obj is not None:
        # the object pointed through the hand is the target: grown at full resolution around
        # its centroid (its half-resolution silhouette when that fails)
        method = "hull"
        c = hull_obj.center
        blob = los.segment_at(view, hull_obj.blob.centroid, fB / c[2], 0.1 * view.f / max(float(c[2]), 0.1))
        if blob is None or float(np.hypot(*(blob.centroid - hull_obj.blob.centroid))) > 0.5 * max(hull_obj.blob.box[2:]):
            blob = hull_obj.describe()
    elif los_method == "3d":
        blob = _first_object_3d(view, el, tl, E, T, hand.mask if exclude_hand else None, object_size_m,
                                hand_hit_m=hand_hit_m, centre_out=hit_centre, behind_m=object_behind_m)
    if blob is None:
        method = "2d"
        H, W = view.gray_left.shape
        person = feat.person_mask((H, W), np.round(np.r_[view.to_rect(fe.face[:2][None])[0], fe.face[2:]]).astype(int))
        labels, blobs = los.segment_objects(view.left, exclude=person, roi=los.ray_roi(ray2, W, H))
        blob, _ = los.first_object_on_ray(labels, blobs, ray2)
    if blob is not None:
        los.classify_blob(blob)  # the candidates were grown unclassified: only the target's shape
    t0 = tick("los", t0)
    if blob is None:
        res.status = "no-target"
        return done(res)

    if color_names is not None and blob.area_px > 0:
        blob.color_name = los.classify_color(blob.color_rgb, names=color_names)
    # 5. the target's centre: the ray passes through it, at the blob centroid's pixel (with the
    # hull's object, its silhouettes' triangulated centroids)
    C = hull_obj.center.copy() if hull_obj is not None else _ray_point_at_pixel(view, o, dvec, blob.centroid)
    if hit_centre and method == "3d":
        C = hit_centre[0].copy()
    if not (np.all(np.isfinite(C)) and C[2] > 0.05):
        res.status = "no-target"
        tick("triangulate", t0)
        return done(res)
    # the blob's own stereo: its centroid matched along its row, pushed back by its radius
    C_blob = C.copy() if hull_obj is not None else _blob_center_stereo(view, blob, fB / C[2])
    C_ray = _ray_point_at_pixel(view, o, dvec, blob.centroid) if hull_obj is not None or (hit_centre and method == "3d") else C
    # along a line of sight nearly parallel to the centroid's viewing ray, the ray fixes the
    # depth badly (a small angular error slides the point along the ray): the blob's own stereo
    # is the centre there, when it agrees with the ray's point
    cos_view = abs(float(dvec @ C)) / float(np.linalg.norm(C))
    source = "ray"
    if hull_obj is not None:
        source = "stereo"
    elif hit_centre and method == "3d":
        source = "hit"
    elif C_blob is not None and cos_view > stereo_center_cos and float(np.linalg.norm(C_blob - C)) < stereo_center_max_m:
        C, source = C_blob, "stereo"
    d_c = fB / C[2]
    uv_c = view.project_rect(C[None])[0]
    res.target = {
        "pixel": [float(x) for x in view.from_rect(uv_c, "left")[0]],
        "pixel_right": [float(x) for x in view.from_rect(np.array([uv_c[0] - d_c, uv_c[1]]), "right")[0]],
        "disparity_px": float(d_c),
        "position_m": [float(x) for x in view.to_left_frame(C)[0]],
        "distance_m": float(np.linalg.norm(C)),
        "label": blob.label,
        "color": blob.color_name,
        "color_rgb": [float(x) for x in blob.color_rgb],
        "shape": blob.shape,
        "box": [int(x) for x in blob.box],
        "method": method,
        "position_source": source,
        "position_ray_m": [float(x) for x in view.to_left_frame(C_ray)[0]],
        "position_stereo_m": None if C_blob is None else [float(x) for x in view.to_left_frame(C_blob)[0]],
    }
    res.candidates = [{k: res.target[k] for k in ("pixel", "label", "position_m", "method")}]
    tick("triangulate", t0)
    return done(res)


def evaluate_locate(result: LocateResult, truth: dict[str, Any]) -> dict[str, Any]:
    """Score a :func:`locate` result against a studio sample's truth.

    The chosen object is the truth object whose centre is nearest the located position; it is
    right when that is ``truth["target_id"]``.

    Returns
    -------
    dict
        ``status``, ``correct`` (bool), ``chosen_id``, ``error_m`` (distance from the located
        position to the true target centre, NaN without a target), ``color_ok``, ``shape_ok``
        (label parts against the truth object's ``color_name`` and ``shape``), ``eye_err_px``,
        ``fingertip_err_px``.
    """
    out: dict[str, Any] = {"status": result.status, "correct": False, "chosen_id": None,
                           "error_m": float("nan"), "color_ok": False, "shape_ok": False,
                           "eye_err_px": float("nan"), "fingertip_err_px": float("nan")}
    if result.eye is not None:
        out["eye_err_px"] = float(np.hypot(*(np.asarray(result.eye) - truth["eye_px"])))
    if result.fingertip is not None:
        out["fingertip_err_px"] = float(np.hypot(*(np.asarray(result.fingertip) - truth["fingertip_px"])))
    if result.target is None or result.target.get("position_m") is None:
        return out
    X = np.asarray(result.target["position_m"], float)
    objs = truth["objects"]
    P = np.array([o["position_m"] for o in objs], float)
    k = int(np.argmin(np.linalg.norm(P - X, axis=1)))
    tgt = next(o for o in objs if o["id"] == truth["target_id"])
    out.update({
        "chosen_id": int(objs[k]["id"]),
        "correct": int(objs[k]["id"]) == int(truth["target_id"]),
        "error_m": float(np.linalg.norm(X - np.asarray(truth["target_position_m"], float))),
        "color_ok": result.target.get("color") == tgt["color_name"],
        "shape_ok": result.target.get("shape") == tgt["shape"],
    })
    return out


def locate_files(
    left_path: str | os.PathLike[str],
    right_path: str | os.PathLike[str],
    rig_path: str | os.PathLike[str],
    **kwargs: Any,
) -> LocateResult:
    """:func:`locate` on image files and a rig JSON file (``pointloc locate``).

    Raises
    ------
    pointloc.errors.DataFileError
        A file is missing or unreadable.
    pointloc.errors.InputError
        The rig does not fit the images.
    """
    from .camera import load_rig
    from .io import read_image

    left = read_image(left_path)
    right = read_image(right_path)
    rig = load_rig(rig_path)
    return locate(left, right, rig, **kwargs)


def evaluate_pixel(pixel: ArrayLike | None, truth: dict[str, Any], rig: StereoRig) -> bool:
    """Whether a left-image pixel picks the true target: the truth object whose projected centre
    is nearest the pixel is ``truth["target_id"]`` (for the 2D searches, which give no 3D point)."""
    if pixel is None:
        return False
    objs = truth["objects"]
    uv = rig.left.project(np.array([o["position_m"] for o in objs], float))
    k = int(np.argmin(np.linalg.norm(uv - np.asarray(pixel, float).reshape(1, 2), axis=1)))
    return int(objs[k]["id"]) == int(truth["target_id"])


def feature_table(samples: Any, stereo: bool = False, **detect_kwargs: Any) -> dict[str, int]:
    """Chapter 2's table: in how many samples the face, the eye and the fingertip are found.

    Criteria (the issue's): the face box has IoU >= 0.5 with the true ``face_box``; the eye and
    the fingertip are within 5 px of ``eye_px`` / ``fingertip_px`` (and their face was found).

    Parameters
    ----------
    samples : sequence of StereoSample (pointing truth)
    stereo : bool
        Take the detections of :func:`locate` (the fingertip end chosen with both views)
        instead of the left image alone.
    **detect_kwargs
        Passed to :func:`pointloc.features.detect_features` (e.g. the report's
        ``skin="report", fingertip_method="boundary"``), or to :func:`locate` with ``stereo``.

    Returns
    -------
    dict with ``face``, ``eye``, ``fingertip`` counts and ``trials``.
    """
    face = eye = tip = 0
    n = 0
    for s in samples:
        n += 1
        t = s.truth
        r = locate(s.left, s.right, s.rig, **detect_kwargs) if stereo else feat.detect_features(s.left, **detect_kwargs)
        fok = r.face is not None and feat.box_iou(r.face, t["face_box"]) >= 0.5
        face += int(fok)
        eye += int(fok and r.eye is not None and float(np.hypot(*(r.eye - t["eye_px"]))) <= 5.0)
        tip += int(fok and r.fingertip is not None and float(np.hypot(*(r.fingertip - t["fingertip_px"]))) <= 5.0)
    return {"face": face, "eye": eye, "fingertip": tip, "trials": n}
