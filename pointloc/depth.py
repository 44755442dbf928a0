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

The semi-global matchers live in :mod:`pointloc.depth_sgm` (their kernels in
:mod:`pointloc.depth_kernels`) and the evaluation helpers in :mod:`pointloc.depth_eval`; their
names are read through this module. For rectified pairs the default matcher is
:func:`sgm_refined_disparity` (``match_along_epipolar(..., rectified=True)`` with no window
asked for), its range from :func:`disparity_range` when not given.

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


def _check_match_settings(L: NDArray[np.float32], R: NDArray[np.float32], window: Any, score: str, support: str,
                          rectified: bool, F: ArrayLike | None, rig: StereoRig | None, shift: int,
                          min_disparity: float, max_disparity: float | None,
                          depth_range: tuple[float, float]) -> tuple[Any, NDArray[np.float64] | None]:
    """The settings of :func:`match_along_epipolar` checked against each other and the images.

    Returns
    -------
    windows
        The checked window sizes (:func:`_check_window`).
    F : ndarray, shape (3, 3), or None
        The fundamental matrix as floats, when one was given.

    Raises
    ------
    InputError
        The first setting that is out of range or contradicts another, named.
    """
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
        if score != "ncc" or shift != 0:
            raise InputError(f"support={support!r} uses its own census + NCC cost: leave score='ncc' and shift=0")
    if int(shift) != shift or shift < 0:
        raise InputError(f"shift must be a non-negative integer (pixels), got {shift!r}")
    if shift > min(windows[1]) // 2:
        raise InputError(f"shift ({shift} px) must not exceed half the window ({min(windows[1]) // 2} px)")
    if max_disparity is not None and max_disparity < min_disparity:
        raise InputError(f"max_disparity {max_disparity} is below min_disparity {min_disparity}")
    if rectified and min_disparity < 0:
        raise InputError(f"min_disparity must be >= 0 px for a rectified pair, got {min_disparity}")
    if rectified and support in ("sgm", "sgm-refined") and max_disparity is not None and max_disparity >= L.shape[1]:
        raise InputError(f"max_disparity must be below the image width ({L.shape[1]} px), got {max_disparity}")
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

    return windows, Fm


def _window_matches(left: ArrayLike, right: ArrayLike, L: NDArray[np.float32], R: NDArray[np.float32],
                   pts: NDArray[np.float64], window: Any, windows: Any, score: str, support: str,
                   rectified: bool, Fm: NDArray[np.float64] | None, rig: StereoRig | None, shift: int,
                   min_disparity: float, max_disparity: float | None, depth_range: tuple[float, float],
                   subpixel: bool, lr_check: bool,
                   lr_tolerance_px: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The window matchers of :func:`match_along_epipolar` (``support`` "box" or "adaptive"),
    point by point along each point's epipolar line, row or curve, then the left-right check.

    Returns
    -------
    matches : ndarray, shape (N, 2)
        Right pixels (u, v); NaN where no candidate lay inside the image or the check failed.
    confidence : ndarray, shape (N,)
        As in :func:`match_along_epipolar`.
    """
    zmin, zmax = depth_range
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


def match_along_epipolar(
    left: ArrayLike, right: ArrayLike, points: ArrayLike, F: ArrayLike | None = None,
    rectified: bool = False, window: int | str | Sequence[int] | None = None, score: Score = "ncc", *,
    rig: StereoRig | None = None, min_disparity: float = 0.0, max_disparity: float | None = None,
    depth_range: tuple[float, float] = (0.1, 100.0), subpixel: bool = True, shift: int = 0,
    lr_check: bool = False, lr_tolerance_px: float = 1.0, support: Support | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Find the match of each left pixel on its epipolar line in the right image.

    By default a rectified pair is matched with our refined semi-global matcher
    (``support="sgm-refined"``, :func:`sgm_refined_disparity` over the points' bounding box, disparity
    range from a coarse pass unless given), the most accurate here; asking for a window (``window``,
    ``score="ssd"``, ``shift``) or ``support="box"`` / ``"adaptive"`` gives the window matchers (the
    report's SSD among them), and unrectified pairs (``F``, ``rig``) always use them.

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
    bilinearly) are compared with ``score``; the best candidate is refined to sub-pixel precision with a
    parabola through the scores at its neighbours.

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
    window : int, sequence of int, or "auto", optional
        Odd window size in pixels (window matchers; 11 when not given). A sequence such as ``(41, 11)``
        matches coarse to fine: the first window searches the whole line, each later one only the 3
        candidates on either side of the previous best (the large window finds the object, the small one
        places it without mixing in the background). ``"auto"`` grows a single window through 11, 21,
        41, 81 until the left window's grey-level standard deviation reaches 6.
    score : {"ncc", "ssd"}
        Zero-mean normalised cross-correlation (default, robust to gain and offset between the cameras)
        or the report's sum of squared differences.
    rig : StereoRig, optional
        Calibrated rig (keyword only); images as captured (distorted).
    min_disparity, max_disparity : float
        Search range, pixels (rectified pairs and ``F`` lines); rectified pairs need ``min_disparity >=
        0``, the semi-global matchers ``max_disparity < width`` too (the window matchers search the
        candidates inside the image). ``max_disparity`` defaults to the whole row (window matchers) or
        to :func:`disparity_range`'s coarse pass (semi-global ones).
    depth_range : (float, float)
        Nearest and farthest depth searched with ``rig``, metres.
    subpixel : bool
        Parabolic sub-pixel refinement.
    shift : int
        Shiftable windows: when > 0, each candidate is also scored with the window moved by ``shift``
        pixels in u and/or v (9 placements, the pixel staying inside every one) and keeps its best
        score, so that near a depth edge one placement lies on the pixel's own surface. 0 (default) is
        the plain centred window.
    lr_check : bool
        Match each result back into the left image and reject it (NaN, confidence 0) unless it lands
        within ``lr_tolerance_px`` of the starting pixel.
    lr_tolerance_px : float
        Tolerance of the left-right check, pixels.
    support : {"box", "adaptive", "sgm", "sgm-refined"}, optional
        Default: ``"sgm-refined"`` for a rectified pair unless a window, ``score="ssd"`` or ``shift``
        asks for a window matcher, else ``"box"``. ``"box"``: the square (or shiftable) window alone.
        ``"adaptive"``: the mean of the box score and of adaptive-support-weight scores (Yoon & Kweon
        2006) over the windows of :data:`ADAPTIVE_WINDOWS` (11 and 35 px), each pixel weighted by its
        CIELab colour distance to the centre pixel in both images and by its distance to the centre (5
        to 10 times slower than ``"box"``). ``"sgm"`` (rectified pairs only; ``window`` unused,
        ``score="ncc"``, ``shift=0``): :func:`sgm_disparity`, the census + NCC cost aggregated along 8
        scanlines (Hirschmuller 2008), read at each point's nearest pixel (its v kept, its sub-pixel u
        less the disparity): one dense computation whatever N. ``"sgm-refined"`` (same conditions):
        :func:`sgm_refined_disparity` over the points' bounding box, a sharper census + NCC + colour
        cost, then the left-right check and the colour-guided weighted median that repairs disparities
        smeared across depth edges.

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
    if support is None:
        asks_window = window is not None or score != "ncc" or shift != 0
        support = "sgm-refined" if rectified and not asks_window else "box"
    window = 11 if window is None else window
    windows, Fm = _check_match_settings(L, R, window, score, support, rectified, F, rig, shift,
                                        min_disparity, max_disparity, depth_range)
    if support in ("sgm", "sgm-refined"):
        from .depth_sgm import _sgm_match_points

        return _sgm_match_points(left, right, pts, min_disparity, max_disparity, subpixel, lr_check, lr_tolerance_px,
                                 refine=support == "sgm-refined")
    return _window_matches(left, right, L, R, pts, window, windows, score, support, rectified, Fm, rig,
                           int(shift), min_disparity, max_disparity, depth_range, subpixel, lr_check,
                           lr_tolerance_px)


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
        Largest disparity, pixels, below the image width (SGBM searches a multiple of 16;
        larger results are set NaN).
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

    from .depth_sgm import check_disparity_range

    L, R = _gray_pair(left, right)
    min_disparity, max_disparity = check_disparity_range(min_disparity, max_disparity, L.shape[1])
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
    # SGBM searches a multiple of 16 disparities: keep the range asked for
    disp[(raw < min_disparity * 16) | (raw > max_disparity * 16)] = np.nan
    return disp


# semi-global matching lives in pointloc.depth_sgm and the evaluation helpers in
# pointloc.depth_eval, which import the helpers above: their names are read from them on
# first use (PEP 562), so that any of the modules may be imported first.
_EVAL_NAMES = frozenset({"textured_mask", "nonoccluded_mask", "sample_pixels", "disparity_eval_masks",
                         "visible_surface_depth", "target_depth_errors"})
_SGM_NAMES = frozenset({
    "COST_SCALE", "ROI_MARGIN", "SGM_MAX_BYTES", "SGM_MAX_VOLUME", "SGM_P1", "SGM_P2", "SGM_P2_GRADIENT",
    "SGM_REFINED", "WMF_GAMMA_C", "WMF_GAMMA_P", "WMF_PASSES", "WMF_RADIUS", "check_disparity_range",
    "disparity_range", "sgm_aggregate", "sgm_cost_volume", "sgm_disparity", "sgm_refine", "sgm_refined_disparity",
})


def __getattr__(name: str) -> Any:
    if name in _SGM_NAMES:
        from . import depth_sgm

        return getattr(depth_sgm, name)
    if name in _EVAL_NAMES:
        from . import depth_eval

        return getattr(depth_eval, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
