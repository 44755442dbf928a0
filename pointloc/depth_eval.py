"""Chapter 5: evaluation helpers of stereo matching (notebook ``notebooks/05-depth.ipynb``),
re-exported by :mod:`pointloc.depth`: :func:`textured_mask`, :func:`nonoccluded_mask`,
:func:`sample_pixels`, :func:`disparity_eval_masks`, :func:`visible_surface_depth` and
:func:`target_depth_errors` (the ``pointing-sweep`` accuracy study).
"""
from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .camera import StereoRig
from .depth import Score, match_along_epipolar, to_gray, triangulate
from .errors import DegenerateError, InputError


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
