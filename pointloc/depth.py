"""Chapter 5: depth from disparity (notebook ``notebooks/05-depth.ipynb``).

The report finds, for a pixel of the left image, its match on the epipolar line of the right
image by comparing square windows with the sum of squared differences (SSD), then turns the
disparity ``d`` into depth with ``Z = f T / d``. Here:

- :func:`match_along_epipolar` searches the epipolar line (a row of a rectified pair, the line
  ``F x1`` of an unrectified pair, or, given a calibrated :class:`~pointloc.camera.StereoRig`,
  the exact epipolar *curve* of the distorted right image) with zero-mean normalised
  cross-correlation (NCC, default) or the report's SSD over a square, shiftable or
  adaptive-support-weight window (``support="adaptive"``), refines the best match to sub-pixel
  precision with a parabola, returns a confidence and optionally applies the left-right
  consistency check;
- :func:`depth_from_disparity` (``Z = f T / (d + doffs)``), :func:`triangulate` (full (X, Y, Z)
  from unrectified pairs) and the error model :func:`depth_sigma`
  (``sigma_Z = Z^2 sigma_d / (f T)``);
- :func:`dense_disparity`: OpenCV's semi-global matcher (optionally with the contrib WLS filter)
  for rectified pairs, float32 with NaN where unknown;
- :func:`sgm_disparity`: our own semi-global matcher (Hirschmuller 2008) of a census + NCC cost
  volume (:func:`sgm_cost_volume`, :func:`sgm_aggregate`), also behind
  ``match_along_epipolar(..., rectified=True, support="sgm")``; :func:`sgm_refined_disparity`
  (``support="sgm-refined"``): the same with a sharper cost, repaired at depth edges by a
  left-right check and a colour-guided weighted median (:func:`sgm_refine`);
- evaluation helpers: :func:`textured_mask`, :func:`nonoccluded_mask`,
  :func:`sample_pixels`, :func:`target_depth_errors` (the ``pointing-sweep`` accuracy study).

Pixels are (u, v) with (0, 0) the centre of the top-left pixel; disparities are ``u_left -
u_right`` in pixels; depths are metres along the left camera's z axis.
"""
from __future__ import annotations

import warnings
from collections.abc import Sequence
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .camera import PinholeCamera, StereoRig
from .errors import DegenerateError, InputError
from .transforms import as_points

__all__ = [
    "to_gray",
    "to_lab",
    "match_along_epipolar",
    "left_right_check",
    "depth_from_disparity",
    "disparity_from_depth",
    "depth_sigma",
    "points_from_disparity",
    "triangulate",
    "dense_disparity",
    "sgm_cost_volume",
    "sgm_aggregate",
    "sgm_disparity",
    "sgm_refine",
    "sgm_refined_disparity",
    "textured_mask",
    "nonoccluded_mask",
    "sample_pixels",
    "disparity_eval_masks",
    "visible_surface_depth",
    "target_depth_errors",
]

Score = Literal["ncc", "ssd"]
Support = Literal["box", "adaptive", "sgm", "sgm-refined"]

#: Window sizes tried, in order, by ``window="auto"`` (odd, pixels).
AUTO_WINDOWS = (11, 21, 41, 81)
#: Minimum grey-level standard deviation (0..255 scale) of a left window for ``window="auto"``.
AUTO_MIN_STD = 6.0
#: Adaptive-support windows of ``support="adaptive"``: (odd size px, colour gamma in CIELab
#: units, distance gamma px) of each Yoon & Kweon (2006) weighted window added to the box score.
ADAPTIVE_WINDOWS: tuple[tuple[int, float, float], ...] = ((11, 7.0, 10.0), (35, 5.0, 17.5))


# --------------------------------------------------------------------------------------------
# images and patches
# --------------------------------------------------------------------------------------------
def to_gray(image: ArrayLike, name: str = "image") -> NDArray[np.float32]:
    """Grey-level float32 image (H, W) on a 0..255 scale from (H, W) or (H, W, 3) RGB input.

    uint8 and uint16 keep their values (uint16 divided by 257); float input in 0..1 is scaled
    by 255, other float input is kept as is.
    """
    img = np.asarray(image)
    if img.ndim == 3 and img.shape[2] in (3, 4):
        img = img[..., :3]
        weights = np.array([0.299, 0.587, 0.114], dtype=np.float64)
        g = img.astype(np.float64) @ weights
    elif img.ndim == 2:
        g = img.astype(np.float64)
    else:
        raise InputError(f"{name} must be an (H, W) or (H, W, 3) image, got shape {img.shape}")
    if img.dtype == np.uint16:
        g = g / 257.0
    elif np.issubdtype(img.dtype, np.floating) and g.size and np.nanmax(g) <= 1.0:
        g = g * 255.0
    if g.shape[0] < 3 or g.shape[1] < 3:
        raise InputError(f"{name} is too small ({g.shape[1]}x{g.shape[0]} px)")
    return np.ascontiguousarray(g, dtype=np.float32)


def _offsets(window: int) -> NDArray[np.float32]:
    r = window // 2
    dv, du = np.mgrid[-r : r + 1, -r : r + 1]
    return np.column_stack([du.ravel(), dv.ravel()]).astype(np.float32)


def _patches(img: NDArray[np.float32], centers: NDArray[np.float64], offs: NDArray[np.float32]) -> NDArray[np.float32]:
    """Bilinearly sampled windows (K, M) of ``img`` around sub-pixel ``centers`` (K, 2)."""
    import cv2

    c = centers.astype(np.float32)
    mx = np.ascontiguousarray(c[:, 0:1] + offs[None, :, 0])
    my = np.ascontiguousarray(c[:, 1:2] + offs[None, :, 1])
    out = np.empty(mx.shape, dtype=np.float32)
    # cv2.remap limits each map dimension to 32767: process in chunks of rows
    step = 32000
    for i in range(0, len(c), step):
        out[i : i + step] = cv2.remap(img, mx[i : i + step], my[i : i + step], cv2.INTER_LINEAR,
                                      borderMode=cv2.BORDER_REPLICATE)
    return out


def _inside(pts: NDArray[np.float64], shape: tuple[int, int], margin: float) -> NDArray[np.bool_]:
    h, w = shape
    return (
        np.isfinite(pts).all(axis=1)
        & (pts[:, 0] >= margin)
        & (pts[:, 0] <= w - 1 - margin)
        & (pts[:, 1] >= margin)
        & (pts[:, 1] <= h - 1 - margin)
    )


def _scores(P: NDArray[np.float32], q: NDArray[np.float32], score: str) -> NDArray[np.float64]:
    """Similarity of candidate windows P (K, M) to the reference window q (M,).

    NCC in [-1, 1] (higher is better, NaN for flat windows); SSD >= 0 (lower is better).
    """
    P = P.astype(np.float64)
    q = q.astype(np.float64)
    if score == "ssd":
        return np.sum((P - q[None, :]) ** 2, axis=1)
    Pc = P - P.mean(axis=1, keepdims=True)
    qc = q - q.mean()
    den = np.linalg.norm(Pc, axis=1) * np.linalg.norm(qc)
    with np.errstate(divide="ignore", invalid="ignore"):
        s = (Pc @ qc) / den
    return np.where(den > 1e-9, s, np.nan)


def to_lab(image: ArrayLike, name: str = "image") -> NDArray[np.float32]:
    """CIELab float32 image (H, W, 3) (L in 0..100) of an RGB image, or (H, W, 1) lightness
    ``L = 100 g / 255`` of a grey one (same value scaling as :func:`to_gray`)."""
    import cv2

    img = np.asarray(image)
    if img.ndim == 3 and img.shape[2] in (3, 4):
        rgb = img[..., :3].astype(np.float32)
        if img.dtype == np.uint16:
            rgb = rgb / 65535.0
        elif not (np.issubdtype(img.dtype, np.floating) and rgb.size and np.nanmax(rgb) <= 1.0):
            rgb = rgb / 255.0
        return np.ascontiguousarray(cv2.cvtColor(np.clip(rgb, 0.0, 1.0), cv2.COLOR_RGB2Lab))
    return np.ascontiguousarray((to_gray(img, name) * (100.0 / 255.0))[..., None])


class _Support:
    """Images and window specs of the adaptive support weights (``support="adaptive"``): per
    image one float32 stack (H, W, 1 + C) of the grey level (0..255) and the C CIELab channels
    (:func:`to_lab`), sampled with a single ``cv2.remap`` per window set."""

    def __init__(self, stack_left: NDArray[np.float32], stack_right: NDArray[np.float32],
                 specs: tuple[tuple[int, float, float], ...]) -> None:
        self.stack_left, self.stack_right, self.specs = stack_left, stack_right, specs

    @classmethod
    def from_images(cls, L: NDArray[np.float32], R: NDArray[np.float32], left: ArrayLike, right: ArrayLike,
                    specs: tuple[tuple[int, float, float], ...]) -> _Support:
        lab_l, lab_r = to_lab(left, "left"), to_lab(right, "right")
        if lab_l.shape[2] != lab_r.shape[2]:  # one colour, one grey image: grey both
            lab_l, lab_r = to_lab(L, "left"), to_lab(R, "right")
        return cls(np.ascontiguousarray(np.dstack([L, lab_l]), dtype=np.float32),
                   np.ascontiguousarray(np.dstack([R, lab_r]), dtype=np.float32), specs)

    def swapped(self) -> _Support:
        return _Support(self.stack_right, self.stack_left, self.specs)


def _stack_patches(stack: NDArray[np.float32], centers: NDArray[np.float64], offs: NDArray[np.float32]) -> tuple[NDArray[np.float32], NDArray[np.bool_]]:
    """Windows (K, M, 1 + C) of a grey + Lab stack around sub-pixel ``centers`` (K, 2),
    bilinearly sampled, and which samples lie inside the image (K, M)."""
    import cv2

    h, w = stack.shape[:2]
    c = centers.astype(np.float32)
    mx = np.ascontiguousarray(c[:, 0:1] + offs[None, :, 0])
    my = np.ascontiguousarray(c[:, 1:2] + offs[None, :, 1])
    inside = (mx >= 0) & (mx <= w - 1) & (my >= 0) & (my <= h - 1)
    out = np.empty(mx.shape + (stack.shape[2],), dtype=np.float32)
    step = 32000  # cv2.remap limits each map dimension to 32767
    for i in range(0, len(c), step):
        r = cv2.remap(stack, mx[i : i + step], my[i : i + step], cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
        out[i : i + step] = r.reshape(out[i : i + step].shape)
    return out, inside


def _adaptive_scores(
    sup: _Support, p: NDArray[np.float64], cands: NDArray[np.float64], w: int, gamma_c: float,
    gamma_p: float, score: str,
) -> NDArray[np.float64]:
    """Adaptive-support-weight score (K,) of the candidates (Yoon & Kweon 2006).

    Each window pixel q gets the weight ``exp(-dE(q, p) / gamma_c - |q - p| / gamma_p)`` in
    the left window times ``exp(-dE(q', c) / gamma_c)`` in the candidate's window (dE the
    CIELab distance to the window's centre pixel, |q - p| in pixels), so that pixels unlike
    the centre - most often on another surface - hardly count; samples outside the image get
    weight 0. ``score="ncc"``: weighted zero-mean NCC of the grey levels; ``"ssd"``: their
    weighted mean squared difference.
    """
    offs = _offsets(w)
    Q, in_q = _stack_patches(sup.stack_left, p[None, :], offs)
    P, in_P = _stack_patches(sup.stack_right, cands, offs)
    r = w // 2
    centre = r * w + r  # index of the (0, 0) offset
    dist = np.hypot(offs[:, 0], offs[:, 1])
    lab_q, lab_P = Q[0, :, 1:], P[:, :, 1:]
    eq = lab_q - lab_q[centre]
    dq = np.sqrt(np.einsum("mc,mc->m", eq, eq))
    wq = np.exp(-dq / np.float32(gamma_c) - dist / np.float32(gamma_p)) * in_q[0]
    eP = lab_P - lab_P[:, centre : centre + 1, :]
    dP = np.sqrt(np.einsum("kmc,kmc->km", eP, eP))
    W = wq[None, :] * np.exp(-dP / np.float32(gamma_c)) * in_P
    g = P[:, :, 0].astype(np.float64)
    gq = Q[0, :, 0].astype(np.float64)
    W = W.astype(np.float64)
    sw = W.sum(axis=1)
    Wg = W * g
    with np.errstate(divide="ignore", invalid="ignore"):
        if score == "ssd":  # sum w (g - q)^2 / sum w
            ssd = np.einsum("km,km->k", Wg, g) - 2.0 * (Wg @ gq) + W @ (gq * gq)
            return np.where(sw > 0, np.maximum(ssd, 0.0) / sw, np.nan)
        # weighted moments: means, variances and covariance of the two windows
        mp = Wg.sum(axis=1) / sw
        mq = (W @ gq) / sw
        vp = np.einsum("km,km->k", Wg, g) / sw - mp * mp
        vq = (W @ (gq * gq)) / sw - mq * mq
        cov = (Wg @ gq) / sw - mp * mq
        den = np.sqrt(np.maximum(vp, 0.0) * np.maximum(vq, 0.0))
        s = cov / den
    return np.where((sw > 0) & (den > 1e-6), np.clip(s, -1.0, 1.0), np.nan)


def _parabola(s_m: float, s_0: float, s_p: float) -> float:
    """Vertex offset in [-0.5, 0.5] of the parabola through three equally spaced samples."""
    den = s_m - 2.0 * s_0 + s_p
    if not np.isfinite(den) or den == 0:
        return 0.0
    return float(np.clip(0.5 * (s_m - s_p) / den, -0.5, 0.5))


# --------------------------------------------------------------------------------------------
# candidate positions along the epipolar line or curve
# --------------------------------------------------------------------------------------------
def _line_box_range(p0: NDArray[np.float64], d: NDArray[np.float64], shape: tuple[int, int], margin: float) -> tuple[float, float]:
    """Parameter interval [s0, s1] of p0 + s d inside the image shrunk by ``margin``."""
    h, w = shape
    lo, hi = -np.inf, np.inf
    for k, (a, b) in enumerate(((margin, w - 1 - margin), (margin, h - 1 - margin))):
        if abs(d[k]) < 1e-12:
            if not a <= p0[k] <= b:
                return 1.0, 0.0
            continue
        t0, t1 = (a - p0[k]) / d[k], (b - p0[k]) / d[k]
        lo, hi = max(lo, min(t0, t1)), min(hi, max(t0, t1))
    return lo, hi


def _candidates_rectified(p: NDArray[np.float64], dmin: float, dmax: float, sign: float) -> NDArray[np.float64]:
    d = np.arange(np.floor(dmin), np.ceil(dmax) + 1.0)
    return np.column_stack([p[0] - sign * d, np.full(len(d), p[1])])


def _candidates_line(
    F: NDArray[np.float64], p: NDArray[np.float64], shape: tuple[int, int], margin: float,
    dmin: float | None, dmax: float | None,
) -> NDArray[np.float64]:
    line = F @ np.array([p[0], p[1], 1.0])
    n = np.hypot(line[0], line[1])
    if not np.isfinite(n) or n < 1e-15:
        return np.empty((0, 2))
    a, b, c = line / n
    foot = p - (a * p[0] + b * p[1] + c) * np.array([a, b])
    direction = np.array([-b, a])
    if direction[0] > 0 or (direction[0] == 0 and direction[1] > 0):
        direction = -direction  # s grows toward -u, like a disparity
    lo, hi = _line_box_range(foot, direction, shape, margin)
    if dmin is not None:
        lo = max(lo, dmin)
    if dmax is not None:
        hi = min(hi, dmax)
    if not hi >= lo:
        return np.empty((0, 2))
    s = np.arange(np.ceil(lo), np.floor(hi) + 1.0)
    return foot[None, :] + s[:, None] * direction[None, :]


def _candidates_curve(
    rig: StereoRig, p: NDArray[np.float64], shape: tuple[int, int], margin: float,
    depth_range: tuple[float, float],
) -> NDArray[np.float64]:
    """Right-image pixels of the left ray through ``p``, about 1 px apart, ordered far to near.

    The ray's points ``Z * x_n`` (``x_n`` the undistorted normalised left pixel) are sent to the
    right camera as ``R x_n + w T`` with inverse depth ``w = 1 / Z`` and projected with the right
    camera's distortion, so lens distortion bends the search path exactly as it bends the image.
    """
    xn = rig.left.normalize(p[None, :])[0]
    ray = np.array([xn[0], xn[1], 1.0])
    zmin, zmax = depth_range
    w = np.linspace(1.0 / zmax, 1.0 / zmin, 4097)
    pts_r = (rig.R @ ray)[None, :] + w[:, None] * rig.T[None, :]
    uv = rig.right.project(pts_r)
    ok = _inside(uv, shape, margin)
    if ok.sum() < 2:
        return np.empty((0, 2))
    idx = np.flatnonzero(ok)
    uv = uv[idx[0] : idx[-1] + 1]
    seg = np.linalg.norm(np.diff(uv, axis=0), axis=1)
    arc = np.concatenate([[0.0], np.cumsum(seg)])
    if arc[-1] < 1.0:
        return uv[:1]
    s = np.arange(0.0, arc[-1] + 1e-9, 1.0)
    out = np.column_stack([np.interp(s, arc, uv[:, 0]), np.interp(s, arc, uv[:, 1])])
    return out[_inside(out, shape, margin)]


# --------------------------------------------------------------------------------------------
# matching
# --------------------------------------------------------------------------------------------
#: Search radius (candidates, about 1 px apart) of each refining stage of a coarse-to-fine window.
REFINE_RADIUS = 3


def _check_window(window: int | str | Sequence[int]) -> tuple[str, tuple[int, ...]]:
    """("single" | "auto" | "coarse-to-fine", window sizes)."""
    if isinstance(window, str):
        if window != "auto":
            raise InputError(f"window must be an odd integer, a sequence of them or 'auto', got {window!r}")
        return "auto", AUTO_WINDOWS
    seq = tuple(window) if isinstance(window, (tuple, list)) else (window,)
    if not seq:
        raise InputError("window sequence is empty")
    for w in seq:
        if isinstance(w, bool) or int(w) != w or w < 3 or int(w) % 2 == 0:
            raise InputError(f"window must be an odd integer >= 3, got {w!r}")
    sizes = tuple(int(w) for w in seq)
    return ("single" if len(sizes) == 1 else "coarse-to-fine"), sizes


def _stage_scores(
    L: NDArray[np.float32], R: NDArray[np.float32], p: NDArray[np.float64], cands: NDArray[np.float64],
    w: int, score: str, shift: int, sup: _Support | None = None,
) -> NDArray[np.float64]:
    offs = _offsets(w)
    placements = [(0, 0)] if shift <= 0 else [(du, dv) for dv in (-shift, 0, shift) for du in (-shift, 0, shift)]
    per_shift = []
    for du, dv in placements:
        o = offs + np.array([du, dv], dtype=np.float32)
        per_shift.append(_scores(_patches(R, cands, o), _patches(L, p[None, :], o)[0], score))
    S = np.array(per_shift)
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        box = np.nanmin(S, axis=0) if score == "ssd" else np.nanmax(S, axis=0)
        if sup is None:
            return box
        # multiple windows: the box (or shiftable) window and the adaptive-support windows
        members = [box / len(offs) if score == "ssd" else box]
        members += [_adaptive_scores(sup, p, cands, ws, gc, gp, score) for ws, gc, gp in sup.specs]
        return np.nanmean(np.array(members), axis=0)


def _match_one(
    L: NDArray[np.float32], R: NDArray[np.float32], p: NDArray[np.float64],
    cands_for: Any, windows: tuple[str, tuple[int, ...]], score: str, subpixel: bool, shift: int = 0,
    sup: _Support | None = None,
) -> tuple[NDArray[np.float64], float]:
    """Best match of left pixel p among candidate right positions; (uv (2,), confidence)."""
    nan = np.array([np.nan, np.nan])
    mode, sizes = windows
    if mode == "auto":
        chosen = None
        for w in sizes:
            if not _inside(p[None, :], L.shape, w // 2)[0]:
                break
            chosen = w
            if _patches(L, p[None, :], _offsets(w))[0].std() >= AUTO_MIN_STD:
                break
        if chosen is None:
            return nan, 0.0
        stages: tuple[int, ...] = (chosen,)
    else:
        stages = tuple(w for w in sizes if _inside(p[None, :], L.shape, w // 2)[0])
        if not stages:
            return nan, 0.0
    margin = max(stages) // 2
    if shift > 0 and not _inside(p[None, :], L.shape, margin + shift)[0]:
        shift = 0
    cands = cands_for(margin + shift)
    if len(cands) == 0:
        return nan, 0.0
    lo, hi = 0, len(cands)
    s = np.empty(0)
    k = 0
    for i, w in enumerate(stages):
        if i > 0:  # refine around the previous stage's best candidate
            lo, hi = max(0, lo + k - REFINE_RADIUS), min(len(cands), lo + k + REFINE_RADIUS + 1)
        s = _stage_scores(L, R, p, cands[lo:hi], w, score, shift, sup)
        if not np.isfinite(s).any():
            return nan, 0.0
        k = int(np.nanargmin(s)) if score == "ssd" else int(np.nanargmax(s))
        if i == 0:
            s_full, k_full = s, k
    if score == "ssd":  # distinctiveness over the whole search (the first stage)
        best = s_full[k_full]
        far = np.abs(np.arange(len(s_full)) - k_full) > 2
        second = np.nanmin(s_full[far]) if far.any() and np.isfinite(s_full[far]).any() else np.inf
        conf = float(1.0 - best / second) if second > 0 and np.isfinite(second) else (1.0 if best == 0 else 0.0)
    else:
        conf = float(max(s[k], 0.0))
    frac = 0.0
    if subpixel and 0 < k < len(s) - 1 and np.isfinite(s[k - 1]) and np.isfinite(s[k + 1]):
        frac = _parabola(s[k - 1], s[k], s[k + 1])
    c = cands[lo:hi]
    j = k + 1 if frac >= 0 else k - 1
    uv = c[k] + abs(frac) * (c[j] - c[k]) if frac != 0 else c[k].copy()
    return uv, conf


def _gray_pair(left: ArrayLike, right: ArrayLike) -> tuple[NDArray[np.float32], NDArray[np.float32]]:
    """Both images in grey, float32, checked to be the same size."""
    L = to_gray(left, "left")
    R = to_gray(right, "right")
    if L.shape != R.shape:
        raise InputError(
            f"left and right images differ in size: {L.shape[1]}x{L.shape[0]} vs {R.shape[1]}x{R.shape[0]} px"
        )
    return L, R


def _check_integer_range(min_disparity: float, max_disparity: float) -> None:
    if int(max_disparity) != max_disparity or int(min_disparity) != min_disparity:
        raise InputError("max_disparity and min_disparity must be integers (pixels)")


def _prepare(left: ArrayLike, right: ArrayLike, points: ArrayLike) -> tuple[NDArray[np.float32], NDArray[np.float32], NDArray[np.float64]]:
    L, R = _gray_pair(left, right)
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim == 1 and pts.shape == (2,):
        pts = pts[None, :]
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise InputError(f"points must have shape (N, 2) (pixels u, v), got {pts.shape}")
    if not np.all(np.isfinite(pts)):
        raise InputError("points hold NaN or infinite coordinates")
    return L, R, pts


def match_along_epipolar(
    left: ArrayLike,
    right: ArrayLike,
    points: ArrayLike,
    F: ArrayLike | None = None,
    rectified: bool = False,
    window: int | str | Sequence[int] = 11,
    score: Score = "ncc",
    *,
    rig: StereoRig | None = None,
    min_disparity: float = 0.0,
    max_disparity: float | None = None,
    depth_range: tuple[float, float] = (0.1, 100.0),
    subpixel: bool = True,
    shift: int = 0,
    lr_check: bool = False,
    lr_tolerance_px: float = 1.0,
    support: Support = "box",
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Find the match of each left pixel on its epipolar line in the right image.

    Exactly one geometry is used:

    - ``rectified=True``: the line is the same row; candidates ``u - d`` for integer
      disparities ``d`` in ``[min_disparity, max_disparity]`` (``max_disparity`` defaults to
      the whole row);
    - ``F`` given: the straight line ``F x1`` (the report's method), sampled 1 px apart; with
      ``max_disparity`` the search runs from ``min_disparity`` to ``max_disparity`` pixels
      along the line toward smaller u from the foot of the perpendicular through ``x1``;
    - ``rig`` given: the exact epipolar curve of the calibrated pair (lens distortion
      included), for depths in ``depth_range``, sampled 1 px apart.

    Windows of ``window`` x ``window`` pixels around the left pixel and each candidate (sampled
    bilinearly) are compared with ``score``; the best candidate is refined to sub-pixel
    precision with a parabola through the scores at its neighbours.

    Parameters
    ----------
    left, right : array_like, shape (H, W) or (H, W, 3)
        The two images (uint8 RGB or grey), the same size.
    points : array_like, shape (N, 2)
        Left pixels (u, v) to match.
    F : array_like, shape (3, 3), optional
        Fundamental matrix with ``x2^T F x1 = 0``.
    rectified : bool
        Search rows of a rectified pair.
    window : int, sequence of int, or "auto"
        Odd window size in pixels. A sequence such as ``(41, 11)`` matches coarse to fine: the
        first window searches the whole line, each later one only the 3 candidates on either
        side of the previous best (the large window finds the object, the small one places
        it without mixing in the background). ``"auto"`` grows a single window through 11, 21,
        41, 81 until the left window's grey-level standard deviation reaches 6.
    score : {"ncc", "ssd"}
        Zero-mean normalised cross-correlation (default, robust to gain and offset between the
        cameras) or the report's sum of squared differences.
    rig : StereoRig, optional
        Calibrated rig (keyword only); images as captured (distorted).
    min_disparity, max_disparity : float
        Search range, pixels (rectified pairs and ``F`` lines).
    depth_range : (float, float)
        Nearest and farthest depth searched with ``rig``, metres.
    subpixel : bool
        Parabolic sub-pixel refinement.
    shift : int
        Shiftable windows: when > 0, each candidate is also scored with the window moved by
        ``shift`` pixels in u and/or v (9 placements, the pixel staying inside every one) and
        keeps its best score, so that near a depth edge one placement lies on the pixel's own
        surface. 0 (default) is the plain centred window.
    lr_check : bool
        Match each result back into the left image and reject it (NaN, confidence 0) unless it
        lands within ``lr_tolerance_px`` of the starting pixel.
    lr_tolerance_px : float
        Tolerance of the left-right check, pixels.
    support : {"box", "adaptive", "sgm", "sgm-refined"}
        ``"box"`` (default): the square (or shiftable) window alone. ``"adaptive"``: multiple
        windows; each candidate's score is the mean of that box score and of
        adaptive-support-weight scores (Yoon & Kweon 2006) over the windows of
        :data:`ADAPTIVE_WINDOWS` (11 and 35 px), in which every pixel is weighted by its
        CIELab colour distance to the window's centre pixel, in both images, and by its
        distance to the centre, so that pixels of another surface hardly count near a depth
        edge. Colour images give the weights their colour; grey ones use lightness only.
        About 5 to 10 times slower than ``"box"`` (a few ms per point on a 741x500 pair with
        80 disparities); the pipeline keeps ``"box"``. ``"sgm"`` (rectified pairs with
        ``max_disparity`` only; ``window`` is not used, ``score`` must stay ``"ncc"`` and
        ``shift`` 0): semi-global matching, the whole pair's census + NCC cost volume for the
        integer disparities of the range aggregated along 8 scanline directions
        (:func:`sgm_disparity`, Hirschmuller 2008), read at each point's nearest pixel; the
        match keeps the point's v and its sub-pixel u minus the refined disparity. Costs one
        dense computation (a few seconds for 741x500 px and 81 disparities) whatever N.
        ``"sgm-refined"`` (same conditions): :func:`sgm_refined_disparity` read the same way,
        semi-global matching of a sharper census + NCC + colour cost from both images, then
        the left-right check and the colour-guided weighted median of the consistent
        disparities (:func:`sgm_refine`), which repairs the disparities smeared across depth
        edges; about 2.3 times ``"sgm"``.

    Returns
    -------
    matches : ndarray, shape (N, 2)
        Right pixels (u, v); NaN where no candidate lay inside the image or the check failed.
    confidence : ndarray, shape (N,)
        0..1: the NCC peak value of the last window (``"ncc"``; with ``support="adaptive"``
        the peak of the mean score) or ``1 - best / second best`` SSD more than 2 candidates
        from the peak, over the first window's whole search (``"ssd"``; with ``support="sgm"``
        the same ratio of aggregated costs; with ``"sgm-refined"`` the weighted median's
        support, :func:`sgm_refine`); 0 for failed points.

    Raises
    ------
    InputError
        Bad shapes, mismatched image sizes, several or no geometries, unknown score or window.
    """
    L, R, pts = _prepare(left, right, points)
    windows = _check_window(window)
    if score not in ("ncc", "ssd"):
        raise InputError(f"score must be 'ncc' or 'ssd', got {score!r}")
    modes = int(bool(rectified)) + int(F is not None) + int(rig is not None)
    if modes != 1:
        raise InputError("give exactly one geometry: rectified=True, F=... or rig=...")
    if support not in ("box", "adaptive", "sgm", "sgm-refined"):
        raise InputError(f"support must be 'box', 'adaptive', 'sgm' or 'sgm-refined', got {support!r}")
    if support in ("sgm", "sgm-refined"):
        if not rectified:
            raise InputError(f"support={support!r} needs a rectified pair (rectified=True)")
        if max_disparity is None:
            raise InputError(f"support={support!r} needs max_disparity (the cost volume spans the whole range)")
        if score != "ncc" or shift != 0:
            raise InputError(f"support={support!r} uses its own census + NCC cost: leave score='ncc' and shift=0")
    if int(shift) != shift or shift < 0:
        raise InputError(f"shift must be a non-negative integer (pixels), got {shift!r}")
    if shift > min(windows[1]) // 2:
        raise InputError(f"shift ({shift} px) must not exceed half the window ({min(windows[1]) // 2} px)")
    if max_disparity is not None and max_disparity < min_disparity:
        raise InputError(f"max_disparity {max_disparity} is below min_disparity {min_disparity}")
    zmin, zmax = depth_range
    if not 0 < zmin < zmax:
        raise InputError(f"depth_range must be 0 < near < far, got {depth_range}")
    if rig is not None and (rig.left.size != (L.shape[1], L.shape[0]) or rig.right.size != (R.shape[1], R.shape[0])):
        raise InputError(
            f"rig cameras are {rig.left.width}x{rig.left.height} px but the images are "
            f"{L.shape[1]}x{L.shape[0]} px"
        )
    Fm = None
    if F is not None:
        Fm = np.asarray(F, dtype=np.float64)
        if Fm.shape != (3, 3) or not np.all(np.isfinite(Fm)) or not np.any(Fm):
            raise InputError(f"F must be a finite, non-zero (3, 3) matrix, got shape {Fm.shape}")

    if support in ("sgm", "sgm-refined"):
        assert max_disparity is not None
        return _sgm_match_points(left, right, pts, min_disparity, max_disparity, subpixel, lr_check, lr_tolerance_px,
                                 refine=support == "sgm-refined")
    sup = None
    if support == "adaptive":
        sup = _Support.from_images(L, R, left, right, ADAPTIVE_WINDOWS)
    matches = np.full((len(pts), 2), np.nan)
    conf = np.zeros(len(pts))
    for i, p in enumerate(pts):
        if rectified:
            dmax = max_disparity if max_disparity is not None else p[0]

            def cands_for(r: int, p: NDArray[np.float64] = p, dmax: float = dmax) -> NDArray[np.float64]:
                c = _candidates_rectified(p, min_disparity, dmax, 1.0)
                return c[_inside(c, R.shape, r)]
        elif Fm is not None:
            dmin = min_disparity if max_disparity is not None else None

            def cands_for(r: int, p: NDArray[np.float64] = p, dmin: float | None = dmin) -> NDArray[np.float64]:
                return _candidates_line(Fm, p, R.shape, r, dmin, max_disparity)
        else:
            assert rig is not None

            def cands_for(r: int, p: NDArray[np.float64] = p) -> NDArray[np.float64]:
                return _candidates_curve(rig, p, R.shape, r, (zmin, zmax))
        matches[i], conf[i] = _match_one(L, R, p, cands_for, windows, score, subpixel, int(shift), sup)

    if lr_check:
        ok = np.isfinite(matches).all(axis=1)
        back = np.full_like(matches, np.nan)
        if ok.any():
            if rectified:
                back[ok] = _match_back_rectified(L, R, matches[ok], windows, score, subpixel,
                                                 min_disparity, max_disparity, int(shift),
                                                 None if sup is None else sup.swapped())
            elif Fm is not None:
                back_range: dict[str, Any] = {}
                if max_disparity is not None:  # back along the line, toward larger u
                    back_range = {"min_disparity": -max_disparity, "max_disparity": -min_disparity}
                back[ok], _ = match_along_epipolar(
                    right, left, matches[ok], F=Fm.T, window=window, score=score, subpixel=subpixel,
                    shift=shift, support=support, **back_range)
            else:
                assert rig is not None
                inv = StereoRig(rig.right, rig.left, rig.left2right.inverse())
                back[ok], _ = match_along_epipolar(
                    right, left, matches[ok], rig=inv, window=window, score=score, subpixel=subpixel,
                    shift=shift, support=support, depth_range=(max(zmin - rig.baseline, 1e-3), zmax + rig.baseline))
        good = left_right_check(pts, back, lr_tolerance_px)
        matches[~good] = np.nan
        conf[~good] = 0.0
    return matches, conf


def _match_back_rectified(
    L: NDArray[np.float32], R: NDArray[np.float32], pts_r: NDArray[np.float64],
    windows: tuple[str, tuple[int, ...]], score: str, subpixel: bool, dmin: float, dmax: float | None,
    shift: int = 0, sup: _Support | None = None,
) -> NDArray[np.float64]:
    out = np.full_like(pts_r, np.nan)
    for i, p in enumerate(pts_r):
        hi = dmax if dmax is not None else L.shape[1] - 1 - p[0]

        def cands_for(r: int, p: NDArray[np.float64] = p, hi: float = hi) -> NDArray[np.float64]:
            c = _candidates_rectified(p, dmin, hi, -1.0)
            return c[_inside(c, L.shape, r)]
        out[i], _ = _match_one(R, L, p, cands_for, windows, score, subpixel, shift, sup)
    return out


def left_right_check(points: ArrayLike, back: ArrayLike, tolerance_px: float = 1.0) -> NDArray[np.bool_]:
    """Left-right consistency: True where matching the right match back into the left image
    (``back``, (N, 2)) lands within ``tolerance_px`` of the original left pixel (``points``,
    (N, 2)); False where it does not or either is NaN."""
    a = np.asarray(points, dtype=np.float64)
    b = np.asarray(back, dtype=np.float64)
    if a.shape != b.shape or a.ndim != 2 or a.shape[1] != 2:
        raise InputError(f"points and back must both be (N, 2), got {a.shape} and {b.shape}")
    with np.errstate(invalid="ignore"):
        d = np.linalg.norm(a - b, axis=1)
    return np.isfinite(d) & (d <= tolerance_px)


# --------------------------------------------------------------------------------------------
# disparity, depth and 3D points
# --------------------------------------------------------------------------------------------
def _check_ft(f_px: float, baseline_m: float) -> None:
    if not (np.isfinite(f_px) and f_px > 0):
        raise InputError(f"focal length f_px must be positive, got {f_px}")
    if not (np.isfinite(baseline_m) and baseline_m > 0):
        raise InputError(f"baseline_m must be positive, got {baseline_m}")


def depth_from_disparity(disparity: ArrayLike, f_px: float, baseline_m: float, doffs: float = 0.0) -> NDArray[np.float64]:
    """Depth ``Z = f T / (d + doffs)`` in metres, NaN where ``d + doffs <= 0`` or d is NaN/inf.

    Parameters
    ----------
    disparity : array_like, any shape
        Disparities ``u_left - u_right`` in pixels.
    f_px : float
        Focal length of the rectified pair, pixels.
    baseline_m : float
        Baseline, metres (positive).
    doffs : float
        Difference of the principal points ``cx_right - cx_left`` (Middlebury's ``doffs``),
        pixels; 0 for pairs rectified with zero-disparity principal points.
    """
    _check_ft(f_px, baseline_m)
    d = np.asarray(disparity, dtype=np.float64) + doffs
    with np.errstate(divide="ignore", invalid="ignore"):
        z = f_px * baseline_m / d
    return np.where(np.isfinite(d) & (d > 0), z, np.nan)


def disparity_from_depth(depth_m: ArrayLike, f_px: float, baseline_m: float, doffs: float = 0.0) -> NDArray[np.float64]:
    """Inverse of :func:`depth_from_disparity`: ``d = f T / Z - doffs`` pixels, NaN for Z <= 0."""
    _check_ft(f_px, baseline_m)
    z = np.asarray(depth_m, dtype=np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        d = f_px * baseline_m / z - doffs
    return np.where(np.isfinite(z) & (z > 0), d, np.nan)


def depth_sigma(depth_m: ArrayLike, f_px: float, baseline_m: float, sigma_d_px: float) -> NDArray[np.float64]:
    """Depth standard deviation ``sigma_Z = Z^2 sigma_d / (f T)`` in metres.

    First-order propagation of a disparity error ``sigma_d_px`` through ``Z = f T / d``: the
    error grows with the square of the distance.
    """
    _check_ft(f_px, baseline_m)
    if not sigma_d_px >= 0:
        raise InputError(f"sigma_d_px must be >= 0, got {sigma_d_px}")
    z = np.asarray(depth_m, dtype=np.float64)
    return z * z * sigma_d_px / (f_px * baseline_m)


def points_from_disparity(
    uv: ArrayLike, disparity: ArrayLike, camera: PinholeCamera, baseline_m: float, doffs: float = 0.0
) -> NDArray[np.float64]:
    """(X, Y, Z) in the left camera frame (N, 3), metres, from left pixels of a rectified pair.

    Parameters
    ----------
    uv : array_like, shape (N, 2)
        Left pixels.
    disparity : array_like, shape (N,)
        Their disparities, pixels.
    camera : PinholeCamera
        The rectified left camera (no distortion).
    baseline_m, doffs : float
        As in :func:`depth_from_disparity`.
    """
    pts = as_points(uv, 2, "uv")
    d = np.asarray(disparity, dtype=np.float64).reshape(-1)
    if len(d) != len(pts):
        raise InputError(f"uv and disparity differ in length: {len(pts)} vs {len(d)}")
    z = depth_from_disparity(d, camera.fx, baseline_m, doffs)
    return camera.backproject(pts, z)


def triangulate(
    rig: StereoRig, uv_left: ArrayLike, uv_right: ArrayLike, method: Literal["dlt", "midpoint"] = "dlt"
) -> NDArray[np.float64]:
    """(X, Y, Z) of matched pixels (N, 2) of a calibrated, possibly unrectified pair (N, 3), m.

    Distortion is removed first. ``"dlt"`` is the linear method of
    :meth:`pointloc.camera.StereoRig.triangulate`; ``"midpoint"`` takes the middle of the
    shortest segment between the two viewing rays. Rows with NaN pixels give NaN points;
    parallel rays raise :class:`~pointloc.errors.DegenerateError` for ``"midpoint"``.
    """
    if not isinstance(rig, StereoRig):
        raise InputError(f"rig must be a StereoRig, got {type(rig).__name__}")
    a = as_points(uv_left, 2, "uv_left") if np.size(uv_left) else np.empty((0, 2))
    b = as_points(uv_right, 2, "uv_right") if np.size(uv_right) else np.empty((0, 2))
    if len(a) != len(b):
        raise InputError(f"uv_left and uv_right differ in length: {len(a)} vs {len(b)}")
    out = np.full((len(a), 3), np.nan)
    ok = np.isfinite(a).all(axis=1) & np.isfinite(b).all(axis=1)
    if not ok.any():
        return out
    if method == "dlt":
        out[ok] = rig.triangulate(a[ok], b[ok])
        return out
    if method != "midpoint":
        raise InputError(f"method must be 'dlt' or 'midpoint', got {method!r}")
    d1 = rig.left.pixel_rays(a[ok])
    d2 = rig.right.pixel_rays(b[ok]) @ rig.R  # right rays in the left frame (R^T d)
    c2 = rig.right_center_in_left
    w0 = -c2[None, :]
    aa = np.sum(d1 * d1, 1)
    bb = np.sum(d1 * d2, 1)
    cc = np.sum(d2 * d2, 1)
    dd = np.sum(d1 * w0, 1)
    ee = np.sum(d2 * w0, 1)
    den = aa * cc - bb * bb
    if np.any(den < 1e-14):
        raise DegenerateError("parallel viewing rays: the point is at infinity")
    s = (bb * ee - cc * dd) / den
    t = (aa * ee - bb * dd) / den
    out[ok] = 0.5 * (s[:, None] * d1 + (c2[None, :] + t[:, None] * d2))
    return out


# --------------------------------------------------------------------------------------------
# dense disparity (OpenCV SGBM)
# --------------------------------------------------------------------------------------------
def dense_disparity(
    left: ArrayLike,
    right: ArrayLike,
    max_disparity: int,
    min_disparity: int = 0,
    block_size: int = 5,
    wls: bool = False,
    wls_lambda: float = 8000.0,
    wls_sigma: float = 1.5,
    uniqueness: int = 10,
) -> NDArray[np.float32]:
    """Dense disparity of a rectified pair with OpenCV's semi-global block matcher.

    Parameters
    ----------
    left, right : array_like, shape (H, W) or (H, W, 3)
        Rectified images (uint8 RGB or grey), the same size.
    max_disparity : int
        Largest disparity searched, pixels (the range is rounded up to a multiple of 16).
    min_disparity : int
        Smallest disparity, pixels.
    block_size : int
        Odd matching block size, pixels.
    wls : bool
        Smooth and fill the result with the contrib weighted-least-squares filter guided by the
        left image (uses a right-to-left matcher as well).
    wls_lambda, wls_sigma : float
        The filter's smoothness and colour sensitivity.
    uniqueness : int
        SGBM's uniqueness ratio, percent.

    Returns
    -------
    ndarray, shape (H, W), float32
        Disparity in pixels (``u_left - u_right``), NaN where unknown.
    """
    import cv2

    L, R = _gray_pair(left, right)
    _check_integer_range(min_disparity, max_disparity)
    if max_disparity <= min_disparity:
        raise InputError(f"max_disparity ({max_disparity}) must exceed min_disparity ({min_disparity})")
    if block_size < 1 or block_size % 2 == 0:
        raise InputError(f"block_size must be a positive odd integer, got {block_size}")
    num = int(np.ceil((max_disparity - min_disparity) / 16.0) * 16)
    L8 = np.clip(np.round(L), 0, 255).astype(np.uint8)
    R8 = np.clip(np.round(R), 0, 255).astype(np.uint8)
    matcher = cv2.StereoSGBM_create(
        minDisparity=int(min_disparity), numDisparities=num, blockSize=int(block_size),
        P1=8 * block_size * block_size, P2=32 * block_size * block_size, disp12MaxDiff=1,
        uniquenessRatio=int(uniqueness), speckleWindowSize=100, speckleRange=2,
        mode=cv2.STEREO_SGBM_MODE_SGBM_3WAY,
    )
    raw = matcher.compute(L8, R8)
    if wls:
        if not hasattr(cv2, "ximgproc"):  # pragma: no cover - contrib is a dependency
            raise InputError("wls=True needs opencv-contrib (cv2.ximgproc)")
        right_matcher = cv2.ximgproc.createRightMatcher(matcher)
        raw_r = right_matcher.compute(R8, L8)
        filt = cv2.ximgproc.createDisparityWLSFilter(matcher)
        filt.setLambda(float(wls_lambda))
        filt.setSigmaColor(float(wls_sigma))
        raw = filt.filter(raw, L8, disparity_map_right=raw_r)
    disp = raw.astype(np.float32) / 16.0
    disp[raw < min_disparity * 16] = np.nan
    return disp


# --------------------------------------------------------------------------------------------
# semi-global matching with our census + NCC cost (Hirschmuller 2008)
# --------------------------------------------------------------------------------------------
#: Largest cost volume (H x W x number of disparities, float32 elements) that
#: :func:`sgm_disparity` builds: 100 million elements, 400 MB.
SGM_MAX_VOLUME = 100_000_000
#: Cost of a disparity whose right window lies outside the image (the costs are in 0..0.75).
_SGM_INVALID = 1.0
#: Default SGM penalties (cost units) and the grey-level difference that halves P2, chosen on
#: Motorcycle samples with seeds 1 to 3 (see :func:`sgm_aggregate`).
SGM_P1, SGM_P2, SGM_P2_GRADIENT = 0.3, 3.0, 10.0
#: Refinement of ``sgm_disparity(..., refine=True)``: window half size (px), colour gamma
#: (CIELab units), distance gamma (px) of the colour-guided weighted median, and its passes.
#: Chosen on Motorcycle's textured pixels outside the reported samples (seeds 0 to 4).
WMF_RADIUS, WMF_GAMMA_C, WMF_GAMMA_P, WMF_PASSES = 5, 5.0, 5.0, 2
#: Semi-global matcher of :func:`sgm_refined_disparity` (``support="sgm-refined"``): a 3 px
#: census (weight 0.5) plus ``0.1 (1 - NCC)`` over 3 px plus the robust RGB difference
#: ``0.2 (1 - exp(-AD / 10))`` of AD-census, and P2 halved by a CIELab colour difference of 2
#: between neighbours. It smears less across depth edges than the plain matcher's 7 px
#: census, at the price of noise that the weighted median of :func:`sgm_refine` removes.
#: Chosen, like :data:`WMF_RADIUS`, on Motorcycle's textured pixels outside the reported
#: samples (seeds 0 to 4).
SGM_REFINED: dict[str, Any] = {"census_window": 3, "ncc_window": 3, "census_weight": 0.5, "ncc_weight": 0.1,
                               "colour_weight": 0.2, "colour_lambda": 10.0,
                               "p1": 0.3, "p2": 3.0, "p2_gradient": 2.0, "p2_colour": True}


def _shift_cols(a: NDArray[Any], d: int) -> NDArray[Any]:
    """``out[:, u] = a[:, u - d]`` for d >= 0, the first ``d`` columns copied from column 0."""
    if d == 0:
        return a
    out = np.empty_like(a)
    out[:, d:] = a[:, : a.shape[1] - d]
    out[:, :d] = a[:, :1]
    return out


def _colour_planes(image: ArrayLike, gray: NDArray[np.float32]) -> NDArray[np.float32]:
    """(H, W, 3) float32 RGB of a colour image on the 0..255 scale of :func:`to_gray` (uint16
    divided by 257, float 0..1 times 255), or the grey image as (H, W, 1)."""
    img = np.asarray(image)
    if img.ndim != 3 or img.shape[2] not in (3, 4):
        return gray[..., None]
    rgb = img[..., :3].astype(np.float32)
    if img.dtype == np.uint16:
        rgb = rgb / np.float32(257.0)
    elif np.issubdtype(img.dtype, np.floating) and rgb.size and np.nanmax(rgb) <= 1.0:
        rgb = rgb * np.float32(255.0)
    return np.ascontiguousarray(rgb)


def _census_codes(g: NDArray[np.float32], window: int) -> NDArray[np.uint64]:
    """Census transform (H, W) uint64: bit k set where the k-th neighbour of the window
    (``window`` <= 7 px, centre excluded) is brighter than the centre pixel."""
    h, w = g.shape
    r = window // 2
    p = np.pad(g, r, mode="edge")
    code = np.zeros((h, w), dtype=np.uint64)
    bit = 0
    for dv in range(-r, r + 1):
        for du in range(-r, r + 1):
            if dv == 0 and du == 0:
                continue
            code |= (p[r + dv : r + dv + h, r + du : r + du + w] > g).astype(np.uint64) << np.uint64(bit)
            bit += 1
    return code


def sgm_cost_volume(
    left: ArrayLike, right: ArrayLike, max_disparity: int, min_disparity: int = 0,
    census_window: int = 7, ncc_window: int = 3, census_weight: float = 0.5, ncc_weight: float = 0.25,
    colour_weight: float = 0.0, colour_lambda: float = 10.0,
) -> NDArray[np.float32]:
    """Matching cost volume of a rectified pair: census Hamming distance plus ``1 - NCC``
    (plus, optionally, a robust colour difference).

    ``C[v, u, j] = census_weight * hamming(u, u - d) / (census_window^2 - 1)
    + ncc_weight * (1 - ncc(u, u - d)) + colour_weight * (1 - exp(-AD(u, u - d) /
    colour_lambda))`` for ``d = min_disparity + j``, with the zero-mean NCC of ``ncc_window`` x
    ``ncc_window`` grey-level windows computed with box filters and AD the mean absolute
    difference of the two pixels' RGB values (0..255; grey levels for grey images), the
    robust colour term of AD-census (Mei et al., "On building an accurate stereo matching
    system on graphics hardware", ICCV workshops 2011). Disparities whose right pixel
    ``u - d`` lies outside the image get the cost 1, which must stay above any valid cost
    (``census_weight + 2 ncc_weight + colour_weight <= 1``).

    Parameters
    ----------
    left, right : array_like, shape (H, W) or (H, W, 3)
        Rectified images (uint8 RGB or grey), the same size.
    max_disparity, min_disparity : int
        Disparity range, pixels (``u_left - u_right``), inclusive.
    census_window, ncc_window : int
        Odd window sizes, pixels (census at most 7 px: 48 bits).
    census_weight, ncc_weight : float
        Weights of the two costs.
    colour_weight, colour_lambda : float
        Weight of the colour term (0, the default, leaves it out) and its scale (0..255 units).

    Returns
    -------
    ndarray, shape (H, W, max_disparity - min_disparity + 1), float32
        Costs, lower is better, 0..``census_weight + 2 ncc_weight + colour_weight`` where valid.
    """
    import cv2

    L, R = _gray_pair(left, right)
    _check_integer_range(min_disparity, max_disparity)
    dmin, dmax = int(min_disparity), int(max_disparity)
    h, w = L.shape
    if dmin < 0 or dmax < dmin or dmax >= w:
        raise InputError(f"disparity range must satisfy 0 <= min_disparity <= max_disparity < image width ({w} px), "
                         f"got {dmin}..{dmax}")
    for name, win, top in (("census_window", census_window, 7), ("ncc_window", ncc_window, 99)):
        if isinstance(win, bool) or int(win) != win or win < 3 or win % 2 == 0 or win > top:
            raise InputError(f"{name} must be an odd integer in 3..{top}, got {win!r}")
    if min(census_weight, ncc_weight, colour_weight) < 0 or census_weight + 2 * ncc_weight + colour_weight > _SGM_INVALID:
        raise InputError(f"cost weights must be >= 0 with census + 2 ncc + colour <= {_SGM_INVALID}, got "
                         f"{census_weight}, {ncc_weight}, {colour_weight}")
    if not colour_lambda > 0:
        raise InputError(f"colour_lambda must be positive, got {colour_lambda}")
    n_d = dmax - dmin + 1
    if h * w * n_d > SGM_MAX_VOLUME:
        raise InputError(f"cost volume of {w}x{h} px x {n_d} disparities exceeds {SGM_MAX_VOLUME} elements; "
                         "narrow the disparity range or downsample")
    k = (int(ncc_window), int(ncc_window))

    def box(x: NDArray[np.float32]) -> NDArray[np.float32]:
        return cv2.boxFilter(x, cv2.CV_32F, k, normalize=True, borderType=cv2.BORDER_REFLECT)

    mL, mR = box(L), box(R)
    vL = np.maximum(box(L * L) - mL * mL, 0.0)
    vR = np.maximum(box(R * R) - mR * mR, 0.0)
    cl, cr = _census_codes(L, int(census_window)), _census_codes(R, int(census_window))
    cw = np.float32(census_weight / (census_window * census_window - 1))
    nw = np.float32(ncc_weight)
    if colour_weight > 0:
        Lc, Rc = _colour_planes(left, L), _colour_planes(right, R)
        if Lc.shape[2] != Rc.shape[2]:  # one colour, one grey image: grey both
            Lc, Rc = L[..., None], R[..., None]
    C = np.empty((h, w, n_d), dtype=np.float32)
    for j, d in enumerate(range(dmin, dmax + 1)):
        Rs = _shift_cols(R, d)
        cov = box(L * Rs) - mL * _shift_cols(mR, d)
        ncc = cov / np.sqrt(vL * _shift_cols(vR, d) + np.float32(1e-2))
        c = cw * np.bitwise_count(cl ^ _shift_cols(cr, d)).astype(np.float32) + nw * (1.0 - ncc)
        if colour_weight > 0:
            ad = np.abs(Lc - _shift_cols(Rc, d)).mean(axis=2)
            c += np.float32(colour_weight) * (1.0 - np.exp(-ad / np.float32(colour_lambda)))
        c[:, :d] = _SGM_INVALID
        C[:, :, j] = c
    return C


def _sgm_step(prev: NDArray[np.float32], cost: NDArray[np.float32], p1: float,
              p2: NDArray[np.float32]) -> NDArray[np.float32]:
    """One SGM recursion step over a whole line of pixels: ``prev`` and ``cost`` (N, D), ``p2``
    (N, 1); returns ``cost + min(prev_d, prev_d-1 + P1, prev_d+1 + P1, min prev + P2) - min prev``."""
    m = prev.min(axis=1, keepdims=True)
    t = np.minimum(prev, m + p2)
    np.minimum(t[:, 1:], prev[:, :-1] + np.float32(p1), out=t[:, 1:])
    np.minimum(t[:, :-1], prev[:, 1:] + np.float32(p1), out=t[:, :-1])
    t -= m
    t += cost
    return t


def sgm_aggregate(
    cost: NDArray[np.float32], guide: ArrayLike, p1: float = SGM_P1, p2: float = SGM_P2,
    p2_gradient: float = SGM_P2_GRADIENT, paths: int = 8, p2_colour: bool = False,
) -> NDArray[np.float32]:
    """Semi-global aggregation of a cost volume along 8 (or 4) scanline directions.

    For each direction r, ``L_r(p, d) = C(p, d) + min(L_r(p - r, d), L_r(p - r, d +- 1) + P1,
    min_k L_r(p - r, k) + P2(p)) - min_k L_r(p - r, k)`` (Hirschmuller 2008), with
    ``P2(p) = max(P1, p2 / (1 + |I(p) - I(p - r)| / p2_gradient))``, so that disparity jumps
    cost less across intensity edges; the result is ``sum_r L_r``. Each recursion step runs
    vectorised over a whole column (horizontal paths) or row (vertical and diagonal paths).

    Parameters
    ----------
    cost : ndarray, shape (H, W, D), float32
        Matching costs (lower is better), e.g. :func:`sgm_cost_volume`.
    guide : array_like, shape (H, W) or (H, W, 3)
        The reference image of the volume (grey levels set ``P2``).
    p1, p2 : float
        Penalties of a 1 px disparity change and of a larger jump, in cost units.
    p2_gradient : float
        Grey-level difference (0..255) that halves ``P2``; 0 keeps ``P2`` constant.
    paths : {8, 4}
        Horizontal and vertical paths, plus the four diagonals for 8.
    p2_colour : bool
        Take ``|I(p) - I(p - r)|`` as the CIELab colour difference of the guide (:func:`to_lab`;
        ``p2_gradient`` then in CIELab units) instead of the grey-level one, so that jumps are
        also cheap between surfaces of equal brightness but different colour.

    Returns
    -------
    ndarray, shape (H, W, D), float32
        Aggregated costs.

    References
    ----------
    H. Hirschmuller, "Stereo processing by semiglobal matching and mutual information",
    IEEE TPAMI 30(2), 328-341, 2008.
    """
    C = np.asarray(cost, dtype=np.float32)
    if C.ndim != 3:
        raise InputError(f"cost must be an (H, W, D) volume, got shape {C.shape}")
    if paths not in (4, 8):
        raise InputError(f"paths must be 4 or 8, got {paths!r}")
    if not 0 <= p1 <= p2:
        raise InputError(f"penalties must satisfy 0 <= p1 <= p2, got {p1} and {p2}")
    h, w, _ = C.shape
    I: NDArray[np.float32] = to_lab(guide, "guide") if p2_colour else to_gray(guide, "guide")
    if I.shape[:2] != (h, w):
        raise InputError(f"guide is {I.shape[1]}x{I.shape[0]} px but the volume is {w}x{h} px")
    f1 = np.float32(p1)

    def pen(a: NDArray[np.float32], b: NDArray[np.float32]) -> NDArray[np.float32]:
        if p2_gradient <= 0:
            return np.full((len(a), 1), p2, dtype=np.float32)
        diff = np.sqrt(np.square(a - b).sum(axis=-1)) if a.ndim == 2 else np.abs(a - b)
        return np.maximum(np.float32(p2) / (1.0 + diff / np.float32(p2_gradient)), f1)[:, None]

    S = np.zeros_like(C)
    for sgn in (1, -1):  # along rows, all rows at once
        cols = range(w) if sgn > 0 else range(w - 1, -1, -1)
        prev = None
        for u in cols:
            prev = C[:, u, :].copy() if prev is None else _sgm_step(prev, C[:, u, :], f1, pen(I[:, u], I[:, u - sgn]))
            S[:, u, :] += prev
    col_steps = (0, 1, -1) if paths == 8 else (0,)
    for sv in (1, -1):  # along columns and diagonals, all columns at once
        rows = range(h) if sv > 0 else range(h - 1, -1, -1)
        for du in col_steps:
            prev = None
            for v in rows:
                if prev is None:
                    prev = C[v].copy()
                else:
                    # predecessor of (v, u) is (v - sv, u - du); a path entering the image starts at 0
                    q, Iq = prev, I[v - sv]
                    if du != 0:
                        q = np.zeros_like(prev)
                        Iq = I[v].copy()
                        if du > 0:
                            q[1:], Iq[1:] = prev[:-1], I[v - sv, :-1]
                        else:
                            q[:-1], Iq[:-1] = prev[1:], I[v - sv, 1:]
                    prev = _sgm_step(q, C[v], f1, pen(I[v], Iq))
                S[v] += prev
    return S


def _wta(S: NDArray[np.float32], subpixel: bool, confidence: bool = True) -> tuple[NDArray[np.float64], NDArray[np.float64] | None]:
    """Winner-take-all index (...) of aggregated costs (..., D) with a parabolic sub-pixel
    offset, and (``confidence``) ``1 - best / second best`` with the second best more than 2
    disparities from the best, 0..1."""
    D = S.shape[-1]
    k = S.argmin(axis=-1)
    conf = None
    if confidence:
        best = np.take_along_axis(S, k[..., None], -1)[..., 0].astype(np.float64)
        far = np.abs(np.arange(D) - k[..., None]) > 2
        second = np.where(far, S, np.inf).min(axis=-1).astype(np.float64)
        with np.errstate(divide="ignore", invalid="ignore"):
            conf = np.clip(np.where(np.isfinite(second) & (second > 0), 1.0 - best / second, 1.0), 0.0, 1.0)
    d = k.astype(np.float64)
    if subpixel and D >= 3:
        kk = np.clip(k, 1, D - 2)
        a = np.take_along_axis(S, (kk - 1)[..., None], -1)[..., 0].astype(np.float64)
        b = np.take_along_axis(S, kk[..., None], -1)[..., 0].astype(np.float64)
        c = np.take_along_axis(S, (kk + 1)[..., None], -1)[..., 0].astype(np.float64)
        den = a - 2.0 * b + c
        ok = (k == kk) & (den > 0)
        d = d + np.where(ok, 0.5 * (a - c) / np.where(ok, den, 1.0), 0.0)
    return d, conf


def _right_view(C: NDArray[np.float32], dmin: int) -> NDArray[np.float32]:
    """The cost volume referenced to the right image: ``CR[v, x, j] = C[v, x + d, j]``."""
    _, w, D = C.shape
    CR = np.full_like(C, _SGM_INVALID)
    for j in range(D):
        d = j + dmin
        CR[:, : w - d, j] = C[:, d:, j]
    return CR


def sgm_disparity(
    left: ArrayLike, right: ArrayLike, max_disparity: int, min_disparity: int = 0, *,
    census_window: int = 7, ncc_window: int = 3, p1: float = SGM_P1, p2: float = SGM_P2,
    p2_gradient: float = SGM_P2_GRADIENT, paths: int = 8, subpixel: bool = True, lr_check: bool = False,
    lr_tolerance_px: float = 1.0, return_confidence: bool = False, refine: bool = False,
    census_weight: float = 0.5, ncc_weight: float = 0.25, p2_colour: bool = False,
    colour_weight: float = 0.0, colour_lambda: float = 10.0,
) -> NDArray[np.float32] | tuple[NDArray[np.float32], NDArray[np.float32]]:
    """Dense disparity of a rectified pair by semi-global matching of our census + NCC cost.

    :func:`sgm_cost_volume` (census over ``census_window`` px plus ``1 - NCC`` over
    ``ncc_window`` px) is aggregated by :func:`sgm_aggregate` (Hirschmuller 2008, ``paths``
    directions, intensity-adapted ``P2``), each pixel takes the disparity of least aggregated
    cost (winner-take-all) refined with a parabola. ``lr_check`` aggregates the volume seen
    from the right image too and sets NaN where the two disparity maps disagree by more than
    ``lr_tolerance_px``. On the 741x500 Motorcycle pair with 81 disparities: a 120 MB volume,
    a few seconds on one core (twice that with ``lr_check``).

    Parameters
    ----------
    left, right : array_like, shape (H, W) or (H, W, 3)
        Rectified images (uint8 RGB or grey), the same size.
    max_disparity, min_disparity : int
        Disparity range searched, pixels (``u_left - u_right``), inclusive.
    census_window, ncc_window, p1, p2, p2_gradient, paths
        See :func:`sgm_cost_volume` and :func:`sgm_aggregate`. The defaults were chosen on
        Motorcycle samples with seeds 1 to 3 (costs in 0..1, penalties in the same units).
    census_weight, ncc_weight, colour_weight, colour_lambda, p2_colour
        See :func:`sgm_cost_volume` and :func:`sgm_aggregate`
        (:func:`sgm_refined_disparity` sets them with :data:`SGM_REFINED`).
    subpixel : bool
        Parabolic sub-pixel refinement.
    lr_check : bool
        Left-right consistency check (NaN where it fails).
    lr_tolerance_px : float
        Its tolerance, pixels.
    return_confidence : bool
        Also return the confidence ``1 - best / second best`` aggregated cost (second best
        more than 2 disparities away), 0..1; with ``refine`` the weighted median's support
        (:func:`sgm_refine`).
    refine : bool
        Repair depth edges (:func:`sgm_refine`): aggregate the right view too, keep the pixels
        passing the left-right check (1 px) and replace every disparity by the colour-guided
        weighted median of the consistent ones around it (:data:`WMF_RADIUS`, two passes).
        About 1.7 times the plain run. With ``lr_check`` the check is then applied to the
        refined map.

    Returns
    -------
    disparity : ndarray, shape (H, W), float32
        Pixels; NaN where no disparity of the range fits in the right image or the check
        failed.
    confidence : ndarray, shape (H, W), float32
        Only with ``return_confidence``.

    References
    ----------
    H. Hirschmuller, "Stereo processing by semiglobal matching and mutual information",
    IEEE TPAMI 30(2), 328-341, 2008.
    """
    C = sgm_cost_volume(left, right, max_disparity, min_disparity, census_window, ncc_window, census_weight,
                        ncc_weight, colour_weight, colour_lambda)
    dmin = int(min_disparity)
    S = sgm_aggregate(C, left, p1, p2, p2_gradient, paths, p2_colour)
    k, conf = _wta(S, subpixel, return_confidence and not refine)  # refine: the median's support instead
    del S
    disp = (k + dmin).astype(np.float32)
    disp[:, : min(dmin, disp.shape[1])] = np.nan  # no candidate inside the right image
    if lr_check or refine:
        disp_r = _sgm_right_disparity(C, right, dmin, subpixel, p1, p2, p2_gradient, paths, p2_colour)
        del C
        if refine:
            ref, support = sgm_refine(disp, disp_r, left)
            disp = ref.astype(np.float32)
            conf = support
        if lr_check:
            with np.errstate(invalid="ignore"):
                disp[~(np.abs(disp - _back_disparity(disp, disp_r)) <= lr_tolerance_px)] = np.nan
    if return_confidence:
        assert conf is not None
        conf = conf.astype(np.float32)
        conf[np.isnan(disp)] = 0.0
        return disp, conf
    return disp


def sgm_refined_disparity(
    left: ArrayLike, right: ArrayLike, max_disparity: int, min_disparity: int = 0, *,
    lr_check: bool = False, lr_tolerance_px: float = 1.0, return_confidence: bool = False,
) -> NDArray[np.float32] | tuple[NDArray[np.float32], NDArray[np.float32]]:
    """Dense disparity of a rectified pair, repaired at depth edges: our semi-global matcher
    with the sharper cost and colour-adapted P2 of :data:`SGM_REFINED`, left and right maps,
    then :func:`sgm_refine` (left-right check and the colour-guided weighted median of the
    consistent disparities).

    This is ``sgm_disparity(left, right, max_disparity, min_disparity, refine=True,
    **SGM_REFINED)`` and what ``match_along_epipolar(..., rectified=True,
    support="sgm-refined")`` reads at its points. On the 741x500 Motorcycle pair with 81
    disparities, one core: 10 to 12 s (two aggregations and the dense median filter; the
    point matcher filters only around its points: 5 s), 240 MB of volumes.

    Parameters
    ----------
    left, right : array_like, shape (H, W) or (H, W, 3)
        Rectified images (uint8 RGB or grey), the same size.
    max_disparity, min_disparity : int
        Disparity range searched, pixels (``u_left - u_right``), inclusive.
    lr_check, lr_tolerance_px : bool, float
        Set NaN where the refined map and the right map disagree by more than the tolerance
        (pixels).
    return_confidence : bool
        Also return the weighted median's support (:func:`sgm_refine`), 0..1.

    Returns
    -------
    disparity : ndarray, shape (H, W), float32
        Pixels; NaN where unknown.
    confidence : ndarray, shape (H, W), float32
        Only with ``return_confidence``.
    """
    return sgm_disparity(left, right, max_disparity, min_disparity, refine=True, lr_check=lr_check,
                         lr_tolerance_px=lr_tolerance_px, return_confidence=return_confidence, **SGM_REFINED)


def _sgm_right_disparity(C: NDArray[np.float32], right: ArrayLike, dmin: int, subpixel: bool, p1: float,
                         p2: float, p2_gradient: float, paths: int, p2_colour: bool = False) -> NDArray[np.float64]:
    """Disparity map (H, W) of the right image from the same cost volume, for the left-right
    check (``u_left = x_right + d``)."""
    SR = sgm_aggregate(_right_view(C, dmin), right, p1, p2, p2_gradient, paths, p2_colour)
    kr, _ = _wta(SR, subpixel, False)
    disp_r = kr + dmin
    w = disp_r.shape[1]
    disp_r[np.arange(w)[None, :].repeat(disp_r.shape[0], 0) + dmin > w - 1] = np.nan
    return disp_r


def _back_disparity(disp: NDArray[Any], disp_r: NDArray[np.float64]) -> NDArray[np.float64]:
    """Right-map disparity (H, W) at each left pixel's match ``u - disp`` (nearest pixel), NaN
    where the match is unknown or outside the image."""
    h, w = disp.shape
    x = np.arange(w, dtype=np.float64)[None, :] - disp.astype(np.float64)
    return _read_rows(disp_r, x, np.arange(h)[:, None].repeat(w, 1))


def sgm_refine(
    disparity: ArrayLike, disparity_right: ArrayLike, guide: ArrayLike, *, tolerance_px: float = 1.0,
    radius: int = WMF_RADIUS, gamma_c: float = WMF_GAMMA_C, gamma_p: float = WMF_GAMMA_P,
    passes: int = WMF_PASSES, pixels: ArrayLike | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Repair a left disparity map at depth edges: left-right check, then a colour-guided
    weighted median of the consistent disparities.

    A left pixel (u, v) is consistent when the right map at its match ``round(u - d)`` differs
    from d by at most ``tolerance_px``. Then, ``passes`` times, every pixel's disparity becomes
    the weighted median of the consistent pixels q in the ``(2 radius + 1)^2`` window around
    it, weighted by ``exp(-dE(p, q) / gamma_c - |p - q| / gamma_p)`` with dE the CIELab
    distance in the guide (the weighted median filter used to post-process stereo maps, e.g.
    Ma et al., "Constant time weighted median filtering for stereo matching and beyond",
    ICCV 2013). Near a depth edge the pixels of the pixel's own colour, and thus most often of
    its own surface, outvote the disparities that semi-global matching smeared across the
    edge ("foreground fattening"); inconsistent pixels (mismatches) never vote. Later passes
    filter the previous pass's output with the same consistent set.

    Parameters
    ----------
    disparity : array_like, shape (H, W)
        Left disparity map, pixels (``u_left - u_right``), NaN where unknown.
    disparity_right : array_like, shape (H, W)
        Right disparity map of the same pair (``u_left = u_right + d``), NaN where unknown.
    guide : array_like, shape (H, W, 3) or (H, W)
        The left image (RGB; grey images use lightness only).
    tolerance_px : float
        Left-right check tolerance, pixels.
    radius : int
        Window half size, pixels.
    gamma_c, gamma_p : float
        Colour (CIELab units) and distance (pixels) scales of the weights.
    passes : int
        Filter passes (>= 1).
    pixels : array_like, shape (N, 2), optional
        (u, v) integer pixels: the last pass is computed only there and the result is (N,).

    Returns
    -------
    disparity : ndarray, shape (H, W) or (N,)
        Refined disparity, pixels; NaN where the input is NaN.
    support : ndarray, same shape
        Share of the last median's weight within 1 px of it, 0..1 (0 where no consistent
        pixel voted or the input is NaN): a confidence.
    """
    from .depth_kernels import weighted_median

    D = np.asarray(disparity, dtype=np.float64)
    DR = np.asarray(disparity_right, dtype=np.float64)
    if D.ndim != 2 or D.shape != DR.shape:
        raise InputError(f"disparity maps must both be (H, W), got {D.shape} and {DR.shape}")
    if isinstance(radius, bool) or int(radius) != radius or radius < 1:
        raise InputError(f"radius must be a positive integer (pixels), got {radius!r}")
    if isinstance(passes, bool) or int(passes) != passes or passes < 1:
        raise InputError(f"passes must be a positive integer, got {passes!r}")
    if not (gamma_c > 0 and gamma_p > 0):
        raise InputError(f"gamma_c and gamma_p must be positive, got {gamma_c} and {gamma_p}")
    lab = to_lab(guide, "guide").astype(np.float64)
    if lab.shape[:2] != D.shape:
        raise InputError(f"guide is {lab.shape[1]}x{lab.shape[0]} px but the maps are {D.shape[1]}x{D.shape[0]} px")
    if lab.shape[2] == 1:
        lab = np.concatenate([lab, np.zeros(lab.shape[:2] + (2,))], axis=2)
    known = np.isfinite(D)
    with np.errstate(invalid="ignore"):
        valid = known & (np.abs(D - _back_disparity(D, DR)) <= tolerance_px)
    last: NDArray[np.int64] | None = None
    if pixels is not None:
        last = np.asarray(pixels, dtype=np.int64).reshape(-1, 2)
        h, w = D.shape
        if len(last) and (last.min() < 0 or (last[:, 0] >= w).any() or (last[:, 1] >= h).any()):
            raise InputError("pixels must lie inside the maps")
    if last is None:  # every known pixel, every pass
        vs, us = np.nonzero(known)
        every = np.column_stack([us, vs]).astype(np.int64)
    cur = D.copy()
    for i in range(int(passes)):
        if i == passes - 1 and last is not None:
            med, sup = weighted_median(cur, valid, lab, last, int(radius), gamma_c, gamma_p)
            bad = ~known[last[:, 1], last[:, 0]]
            med[bad], sup[bad] = np.nan, 0.0
            return med, sup
        if last is None:
            todo = every
        else:  # only the pixels that the remaining passes read (same values)
            from scipy.ndimage import binary_dilation

            seed = np.zeros(D.shape, dtype=bool)
            seed[last[:, 1], last[:, 0]] = True
            reach = 2 * int(radius) * (int(passes) - 1 - i) + 1
            need = binary_dilation(seed, structure=np.ones((reach, reach), dtype=bool)) & known
            todo = np.column_stack(np.nonzero(need)[::-1]).astype(np.int64)
        med, sup = weighted_median(cur, valid, lab, todo, int(radius), gamma_c, gamma_p)
        nxt = np.full_like(cur, np.nan)
        nxt[todo[:, 1], todo[:, 0]] = med
        cur = nxt
    support = np.zeros_like(cur)
    support[vs, us] = sup
    return cur, support


def _read_rows(img: NDArray[np.float64], u: NDArray[np.float64], v: NDArray[np.int64]) -> NDArray[np.float64]:
    """``img[v, round(u)]`` (same shape as ``u``), NaN where ``u`` is NaN or outside the image."""
    w = img.shape[1]
    with np.errstate(invalid="ignore"):
        ui = np.round(np.nan_to_num(u, nan=-1.0)).astype(np.int64)
    ok = np.isfinite(u) & (ui >= 0) & (ui < w)
    out = np.full(u.shape, np.nan)
    out[ok] = img[v[ok], ui[ok]]
    return out


def _sgm_match_points(
    left: ArrayLike, right: ArrayLike, pts: NDArray[np.float64], min_disparity: float, max_disparity: float,
    subpixel: bool, lr_check: bool, lr_tolerance_px: float, refine: bool = False,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``match_along_epipolar(..., rectified=True, support="sgm")``: the aggregated volume of
    :func:`sgm_disparity` (default parameters) read at the points' nearest pixels;
    ``support="sgm-refined"`` (``refine``): the map of ``sgm_disparity(..., refine=True)``
    there, its weighted median's support as the confidence."""
    h, w = to_gray(left, "left").shape
    dmin, dmax = int(np.ceil(min_disparity)), int(np.floor(max_disparity))
    if dmin < 0:
        raise InputError(f"support='sgm' needs min_disparity >= 0, got {min_disparity}")
    dmax = min(dmax, w - 1)
    if dmax < dmin:
        raise InputError(f"no integer disparity in [{min_disparity}, {max_disparity}] for support='sgm'")
    iu = np.round(pts[:, 0]).astype(np.int64)
    iv = np.round(pts[:, 1]).astype(np.int64)
    ok = (iu >= dmin) & (iu < w) & (iv >= 0) & (iv < h)
    matches = np.full((len(pts), 2), np.nan)
    conf = np.zeros(len(pts))
    if refine:
        cfg = SGM_REFINED
        C = sgm_cost_volume(left, right, dmax, dmin, cfg["census_window"], cfg["ncc_window"],
                            cfg["census_weight"], cfg["ncc_weight"], cfg["colour_weight"], cfg["colour_lambda"])
        pen = (cfg["p1"], cfg["p2"], cfg["p2_gradient"], 8, cfg["p2_colour"])
        k, _ = _wta(sgm_aggregate(C, left, *pen), subpixel, False)
        disp = k + dmin
        disp[:, : min(dmin, w)] = np.nan
        disp_r = _sgm_right_disparity(C, right, dmin, subpixel, *pen)
        del C
        if ok.any():
            d, c = sgm_refine(disp, disp_r, left, pixels=np.column_stack([iu[ok], iv[ok]]))
            matches[ok, 0] = pts[ok, 0] - d
            matches[ok, 1] = pts[ok, 1]
            conf[ok] = c
        matches[~np.isfinite(matches[:, 0])] = np.nan
    else:
        C = sgm_cost_volume(left, right, dmax, dmin)
        S = sgm_aggregate(C, left)
        if ok.any():
            k, c = _wta(S[iv[ok], iu[ok]], subpixel, True)
            assert c is not None
            matches[ok, 0] = pts[ok, 0] - (k + dmin)
            matches[ok, 1] = pts[ok, 1]
            conf[ok] = c
        del S
        disp_r = None
    if lr_check:
        if disp_r is None:
            disp_r = _sgm_right_disparity(C, right, dmin, subpixel, SGM_P1, SGM_P2, SGM_P2_GRADIENT, 8)
        back = matches.copy()
        back[:, 0] = matches[:, 0] + _read_rows(disp_r, matches[:, 0], np.clip(iv, 0, h - 1))
        good = left_right_check(pts, back, lr_tolerance_px)
        matches[~good] = np.nan
        conf[~good] = 0.0
    return matches, conf


# --------------------------------------------------------------------------------------------
# evaluation helpers
# --------------------------------------------------------------------------------------------
def textured_mask(image: ArrayLike, window: int = 11, min_std: float = 8.0) -> NDArray[np.bool_]:
    """True (H, W) where the grey-level standard deviation in a ``window`` box reaches
    ``min_std`` (0..255 scale): pixels where window matching is well posed."""
    import cv2

    g = to_gray(image).astype(np.float64)
    k = (int(window), int(window))
    m = cv2.blur(g, k)
    m2 = cv2.blur(g * g, k)
    std = np.sqrt(np.maximum(m2 - m * m, 0.0))
    return std >= min_std


def nonoccluded_mask(disparity: ArrayLike, tolerance_px: float = 1.0) -> NDArray[np.bool_]:
    """True (H, W) where a left pixel with known disparity is also visible in the right image.

    Each left pixel is sent to ``u - d`` in the right image; a pixel is occluded when another
    pixel of the same row lands within half a pixel of it with a disparity larger by more than
    ``tolerance_px`` (it is nearer and hides it), or when it lands outside the right image.
    """
    D = np.asarray(disparity, dtype=np.float64)
    if D.ndim != 2:
        raise InputError(f"disparity must be (H, W), got shape {D.shape}")
    h, w = D.shape
    valid = np.isfinite(D)
    u = np.arange(w, dtype=np.float64)[None, :].repeat(h, 0)
    target = np.where(valid, np.round(u - np.where(valid, D, 0.0)), -1).astype(np.int64)
    inside = valid & (target >= 0) & (target < w)
    zbuf = np.full((h, w), -np.inf)
    rows = np.nonzero(inside)[0]
    np.maximum.at(zbuf, (rows, target[inside]), D[inside])
    out = np.zeros((h, w), dtype=bool)
    out[inside] = D[inside] >= zbuf[rows, target[inside]] - tolerance_px
    return out


def sample_pixels(mask: ArrayLike, n: int, seed: int | np.random.Generator | None = 0, margin: int = 0) -> NDArray[np.float64]:
    """``n`` distinct pixels (n, 2) as (u, v) drawn uniformly from the True pixels of ``mask``
    (H, W), at least ``margin`` pixels from the border (fewer when fewer qualify)."""
    M = np.asarray(mask, dtype=bool).copy()
    if M.ndim != 2:
        raise InputError(f"mask must be (H, W), got shape {M.shape}")
    if margin > 0:
        M[:margin] = M[-margin:] = False
        M[:, :margin] = M[:, -margin:] = False
    vs, us = np.nonzero(M)
    if len(us) == 0:
        raise DegenerateError("no pixel of the mask qualifies for sampling")
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    idx = rng.choice(len(us), size=min(n, len(us)), replace=False)
    idx.sort()
    return np.column_stack([us[idx], vs[idx]]).astype(np.float64)


def disparity_eval_masks(
    left: ArrayLike, disparity: ArrayLike, window: int = 11, min_std: float = 8.0, max_range_px: float = 3.0
) -> dict[str, NDArray[np.bool_]]:
    """Pixel sets (H, W) of a rectified pair with ground-truth disparity, for scoring matchers.

    ``"textured"``: known, non-occluded (:func:`nonoccluded_mask`) disparity whose true match
    lies inside the right image with half a window to spare, and a left window of
    ``window`` pixels with grey-level standard deviation >= ``min_std`` (:func:`textured_mask`).
    ``"continuous"``: those of them whose whole window has known disparity spanning at most
    ``max_range_px`` pixels, i.e. the window lies on one surface (no depth edge in it).

    Parameters
    ----------
    left : array_like, shape (H, W) or (H, W, 3)
        Left image.
    disparity : array_like, shape (H, W)
        Ground-truth left disparity, pixels; NaN or inf where unknown.
    """
    from scipy.ndimage import maximum_filter, minimum_filter

    D = np.asarray(disparity, dtype=np.float64)
    D = np.where(np.isfinite(D), D, np.nan)
    h, w = D.shape
    known = np.isfinite(D)
    r = int(window) // 2
    u = np.arange(w, dtype=np.float64)[None, :]
    with np.errstate(invalid="ignore"):
        inside = known & (u - np.where(known, D, 0.0) >= r + 1)
    base = inside & nonoccluded_mask(D) & textured_mask(left, window, min_std)
    hi = maximum_filter(np.where(known, D, np.inf), size=window)
    lo = minimum_filter(np.where(known, D, -np.inf), size=window)
    flat = np.isfinite(hi) & np.isfinite(lo) & (hi - lo <= max_range_px)
    return {"textured": base, "continuous": base & flat}


def _ray_hit_local(shape: str, size: NDArray[np.float64], o: NDArray[np.float64], d: NDArray[np.float64]) -> float:
    """First ray parameter t >= 0 of o + t d hitting an object centred at the local origin."""
    if shape == "ball":
        r = size[0] / 2
        b = o @ d
        c = o @ o - r * r
        disc = b * b - (d @ d) * c
        if disc < 0:
            return np.inf
        t = (-b - np.sqrt(disc)) / (d @ d)
        return t if t >= 0 else np.inf
    if shape == "box":
        half = size / 2
        with np.errstate(divide="ignore", invalid="ignore"):
            t1 = (-half - o) / d
            t2 = (half - o) / d
        lo = np.nanmax(np.minimum(t1, t2))
        hi = np.nanmin(np.maximum(t1, t2))
        return lo if hi >= lo >= 0 else np.inf
    if shape == "cylinder":  # axis local y, radius size[0] / 2, height size[1]
        r, hh = size[0] / 2, size[1] / 2
        cands = []
        a = d[0] ** 2 + d[2] ** 2
        b = o[0] * d[0] + o[2] * d[2]
        c = o[0] ** 2 + o[2] ** 2 - r * r
        disc = b * b - a * c
        if a > 0 and disc >= 0:
            for t in ((-b - np.sqrt(disc)) / a, (-b + np.sqrt(disc)) / a):
                if t >= 0 and abs(o[1] + t * d[1]) <= hh:
                    cands.append(t)
        if abs(d[1]) > 0:
            for y in (-hh, hh):
                t = (y - o[1]) / d[1]
                q = o + t * d
                if t >= 0 and q[0] ** 2 + q[2] ** 2 <= r * r:
                    cands.append(t)
        return min(cands) if cands else np.inf
    raise InputError(f"unknown object shape {shape!r} (ball, box or cylinder)")


def visible_surface_depth(truth: dict[str, Any], rig: StereoRig | None = None) -> float:
    """True depth (m, left camera z) of the target surface seen at the target centre pixel.

    A matcher started at the projection of the target's centre measures the depth of the
    surface point that pixel sees, which lies in front of the centre by up to the object's
    half-depth (a 5 cm ball at 0.4 m: 12 %). This casts the left ray through the centre
    against the target's own shape (``truth["objects"]`` entry of ``truth["target_id"]``:
    ``shape``, ``size_m``, ``position_m``, ``yaw_rad`` about the world's vertical, with
    ``truth["world2left"]``). Other objects are ignored. Returns NaN when the truth lacks
    the object description or the ray misses it.
    """
    from .transforms import Transform, rotation_y

    try:
        tid = truth["target_id"]
        obj = next(o for o in truth["objects"] if o["id"] == tid)
        w2l = Transform.from_dict(truth["world2left"])
        shape = str(obj["shape"])
        size = np.asarray(obj["size_m"], dtype=np.float64)
        centre_l = np.asarray(obj["position_m"], dtype=np.float64)
        yaw = float(obj.get("yaw_rad", 0.0))
    except (KeyError, StopIteration, TypeError):
        return float("nan")
    target = np.asarray(truth.get("target_position_m", centre_l), dtype=np.float64)
    # object2left = world2left @ object2world; object2world = (rotation_y(yaw), centre_world)
    R_o2l = w2l.R @ rotation_y(yaw)
    o_local = R_o2l.T @ (np.zeros(3) - centre_l)
    d_local = R_o2l.T @ (target / np.linalg.norm(target))
    t = _ray_hit_local(shape, size, o_local, d_local)
    if not np.isfinite(t):
        return float("nan")
    return float(t * target[2] / np.linalg.norm(target))


def target_depth_errors(
    samples: Sequence[Any],
    window: int | str | Sequence[int] = (41, 11),
    score: Score = "ncc",
    depth_range: tuple[float, float] = (0.2, 10.0),
    use_rig_curve: bool = True,
) -> dict[str, NDArray[Any]]:
    """Depth accuracy at the pointing target of stereo samples (the ``pointing-sweep`` study).

    For each sample, the TRUE target centre pixel in the left image (the projection of
    ``truth["target_position_m"]``, left camera frame) is matched along its epipolar curve
    (``use_rig_curve=True``; the straight line of the rig's F otherwise, the report's method),
    triangulated with the sample's rig and compared with the true depth.

    Parameters
    ----------
    samples : sequence of pointloc.datasets.StereoSample
        Samples with ``left``, ``right``, ``rig`` and ``truth["target_position_m"]``.
    window, score, depth_range
        As in :func:`match_along_epipolar`.
    use_rig_curve : bool
        Exact distorted epipolar curve (True) or straight F line (False).

    Returns
    -------
    dict of ndarray
        ``z_true`` (depth of the target centre), ``z_surface`` (:func:`visible_surface_depth`,
        the depth of the surface the centre pixel sees, NaN when the truth lacks the object),
        ``z_est`` (m); ``rel_error`` = ``|z_est - z_surface| / z_surface`` (``z_true`` when no
        surface depth is known) and ``rel_error_centre`` = ``|z_est - z_true| / z_true``, NaN
        when the match failed; ``disparity_px`` (true disparity ``f T / Z``), ``confidence``,
        ``name``.
    """
    from .fmatrix import fundamental_from_rig

    keys = ("name", "z_true", "z_surface", "z_est", "rel_error", "rel_error_centre", "disparity_px", "confidence")
    rows: dict[str, list[Any]] = {k: [] for k in keys}
    for s in samples:
        truth = s.truth
        if "target_position_m" not in truth:
            raise InputError(f"sample {getattr(s, 'name', '?')} has no truth['target_position_m']")
        X = np.asarray(truth["target_position_m"], dtype=np.float64)
        uv = s.rig.left.project(X[None, :])
        if use_rig_curve:
            m, c = match_along_epipolar(s.left, s.right, uv, rig=s.rig, window=window, score=score, depth_range=depth_range)
        else:
            m, c = match_along_epipolar(s.left, s.right, uv, F=fundamental_from_rig(s.rig), window=window, score=score)
        P = triangulate(s.rig, uv, m)
        z_surf = visible_surface_depth(truth)
        z_ref = z_surf if np.isfinite(z_surf) else X[2]
        rows["name"].append(getattr(s, "name", ""))
        rows["z_true"].append(X[2])
        rows["z_surface"].append(z_surf)
        rows["z_est"].append(P[0, 2])
        rows["rel_error"].append(abs(P[0, 2] - z_ref) / z_ref)
        rows["rel_error_centre"].append(abs(P[0, 2] - X[2]) / X[2])
        rows["disparity_px"].append(s.rig.left.fx * s.rig.baseline / z_ref)
        rows["confidence"].append(c[0])
    return {k: np.asarray(v) for k, v in rows.items()}
