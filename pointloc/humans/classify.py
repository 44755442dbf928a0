"""Candidates to people: every candidate's measures, and its confidence (chapter 6).

A candidate is a head sub-cluster (its voxel centroids and head-top point). Its measures are
the shape measures (:func:`~pointloc.humans.shape.shape_features`), ``support`` (it reaches the
floor, or something nearer hides its legs), the depth-image profiles
(:func:`~pointloc.humans.shape.image_profile`, :func:`~pointloc.humans.shape.leg_profile`), the
frame's context measures (:func:`~pointloc.humans.groups.context_features`) and the range
checks (:func:`~pointloc.humans.shape.shape_score`). The confidence comes from the boosted
trees (``classifier="model"``), from the range checks (``"rules"``) or is 1 (``"none"``).

Two backends compute the same measures: :func:`measure_numba` (the implementation: all
candidates of a frame at once, in the numba kernels) and :func:`measure_numpy` (the readable
reference, one candidate at a time, and the fallback where a candidate is outside the kernels'
case).

Notebook: ``notebooks/06-human-detection.ipynb``.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from . import kernels as _K
from .groups import context_features
from .shape import (
    IMAGE_PROFILE_KEYS, LEG_PROFILE_KEYS, SCORE_CHECKS, ShapeConfig, image_profile, leg_profile, percentiles,
    shape_feature_matrix, shape_features, shape_score, shape_score_matrix,
)
from .stages import Plane

__all__ = ["FrameView", "measure_numba", "measure_numpy", "support", "probabilities"]

Cand = tuple[NDArray[np.float32], NDArray[np.float64]]
_IM_SH_W = _K.IMAGE_GROUP_COLUMNS.index("i_sh_w")
_CHECK_KEYS = tuple("check_" + k for k in SCORE_CHECKS)


@dataclass
class FrameView:
    """What the measures read of a frame.

    Attributes
    ----------
    depth : (H, W) float32 or None
        The depth frame as it came (metres, NaN unknown); None for a point cloud.
    intrinsics : (fx, fy, cx, cy) or None
        Pixels, with the principal point the detector uses.
    floor : Plane
    voxel_m : float
        Voxel edge, metres.
    limits : ShapeConfig
    """

    depth: NDArray[np.float32] | None
    intrinsics: tuple[float, float, float, float] | None
    floor: Plane
    voxel_m: float
    limits: ShapeConfig

    @property
    def has_image(self) -> bool:
        return self.depth is not None and self.intrinsics is not None


def _pack(pts: list[NDArray[np.float32]]) -> tuple[NDArray[np.float32], NDArray[np.int64], NDArray[np.int64]]:
    """Candidates' points packed for the kernels: (N, 3) float32 points, each candidate's start
    and count."""
    cnt = np.array([len(p) for p in pts], np.int64)
    starts = np.zeros(len(pts), np.int64)
    np.cumsum(cnt[:-1], out=starts[1:])
    P = np.ascontiguousarray(np.concatenate(pts) if len(pts) > 1 else pts[0], np.float32)
    return P, starts, cnt


def support(pts: NDArray[np.float32], low_m: float, fv: FrameView) -> float:
    """1 when the candidate stands on the floor or its lower part is hidden, else 0.

    A person's points reach down to the floor unless something in front hides the legs; a
    candidate that floats (a window, a picture, a coat on a hook) has neither. The check looks
    at the depth pixels just below the candidate's lowest image row: hidden when most of them
    are clearly nearer than the candidate (the reference of
    :func:`pointloc.humans.kernels.support_checks`).
    """
    lim = fv.limits
    if low_m <= lim.support_height_m:
        return 1.0
    if not fv.has_image:
        return 0.0
    fx, fy, cx, cy = fv.intrinsics  # type: ignore[misc]
    z = fv.depth
    H, W = z.shape  # type: ignore[union-attr]
    p = pts[pts[:, 2] > 1e-3]
    u = fx * p[:, 0] / p[:, 2] + cx
    v = fy * p[:, 1] / p[:, 2] + cy
    zc = float(np.median(p[:, 2]))
    u0, u1 = (int(round(q)) for q in percentiles(u, (25.0, 75.0)))
    v0 = int(np.ceil(v.max())) + 1
    v1 = v0 + int(np.ceil(lim.support_strip_m * fy / max(zc, 0.1)))
    u0, u1 = max(0, u0), min(W, u1 + 1)
    v0, v1 = max(0, v0), min(H, v1)
    if u1 <= u0 or v1 <= v0:
        return 1.0  # the lower body is out of the image: not evidence against a person
    strip = z[v0:v1, u0:u1]  # type: ignore[index]
    fin = np.isfinite(strip)
    if fin.sum() < 5:
        return 1.0  # no depth there (holes, out of range): unknown, not evidence
    hidden = float(np.mean(strip[fin] < zc - lim.occluder_gap_m))
    return 1.0 if hidden >= 0.5 else 0.0


def _bases(pts: list[NDArray[np.float32]], floor: Plane) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Centroids (G, 3) and the centroids dropped onto the floor (G, 3), metres (numpy)."""
    C = np.array([p.mean(axis=0, dtype=np.float64) for p in pts]).reshape(len(pts), 3)
    cf = floor.coefficients
    return C, C - (C @ cf[:3] + cf[3])[:, None] * floor.normal


def _image_profiles(head: NDArray[np.float64], base: NDArray[np.float64], fv: FrameView) -> dict[str, float]:
    """:func:`image_profile` and :func:`leg_profile` of one candidate (-1s without an image)."""
    if not fv.has_image:
        return {k: -1.0 for k in IMAGE_PROFILE_KEYS + LEG_PROFILE_KEYS}
    lim = fv.limits
    sz = lim.sigma_z(float(head[2]))
    out = image_profile(fv.depth, fv.intrinsics, head, fv.floor.normal, tol_m=lim.body_tol_m, sigma_z=sz,
                        down_m=lim.profile_down_m, step_m=lim.profile_step_m)  # type: ignore[arg-type]
    out.update(leg_profile(fv.depth, fv.intrinsics, base, fv.floor.normal, half_m=lim.leg_half_m,
                           tol_m=lim.body_tol_m, sigma_z=sz, low_m=lim.leg_low_m, high_m=lim.leg_high_m,
                           step_m=lim.leg_step_m, shoulder_w=out["i_sh_w"]))  # type: ignore[arg-type]
    return out


def _context(heads: NDArray[np.float64], bases: NDArray[np.float64], fv: FrameView, backend: str) -> list[dict[str, float]]:
    sz = fv.limits.sigma_z(np.sqrt(np.einsum("ij,ij->i", heads, heads)))
    return context_features(fv.depth if fv.has_image else None, fv.intrinsics if fv.has_image else None,
                            fv.floor, list(heads), list(bases), sz, backend=backend)


def measure_numpy(cands: list[Cand], fv: FrameView) -> tuple[list[dict[str, float]], NDArray[np.float64],
                                                              NDArray[np.float64]]:
    """Every candidate's measures (dicts), centroids (G, 3) and floor positions (G, 3): the
    reference, one candidate at a time in numpy."""
    pts = [p for p, _ in cands]
    heads = np.array([h for _, h in cands], np.float64).reshape(len(cands), 3)
    C, Fp = _bases(pts, fv.floor)
    ctx = _context(heads, Fp, fv, "numpy")
    out = []
    for (p, h), fp, cx in zip(cands, Fp, ctx):
        f = shape_features(p, fv.floor, h, fv.voxel_m, fv.limits)
        f["support"] = support(p, f["low_m"], fv)
        f.update(_image_profiles(h, fp, fv))
        f.update(cx)
        _, checks = shape_score(f, fv.limits)
        f.update({"check_" + k: v for k, v in checks.items()})
        out.append(f)
    return out, C, Fp


def measure_numba(cands: list[Cand], fv: FrameView) -> tuple[tuple[str, ...], NDArray[np.float64],
                                                              NDArray[np.float64], NDArray[np.float64]] | None:
    """Every candidate's measures by the numba kernels: (keys, (G, K) measures, centroids (G, 3),
    floor positions (G, 3)); None when a candidate is outside the kernels' case (no depth
    image, a head below 1.2 m, a profile off the image): :func:`measure_numpy` then."""
    if not fv.has_image or fv.depth.dtype != np.float32:  # type: ignore[union-attr]
        return None
    pts = [p for p, _ in cands]
    heads = np.array([h for _, h in cands], np.float64).reshape(len(cands), 3)
    floor, lim, z = fv.floor, fv.limits, fv.depth
    shp = shape_feature_matrix(pts, list(heads), floor, fv.voxel_m, lim)
    if shp is None:
        return None
    skeys, SM = shp
    P, starts, cnt = _pack(pts)
    C = _K.centroids32(P, starts, cnt)
    cf = floor.coefficients
    Fp = C - (C @ cf[:3] + cf[3])[:, None] * floor.normal
    fx, fy, cx, cy = (float(v) for v in fv.intrinsics)  # type: ignore[union-attr]
    sz = lim.sigma_z(heads[:, 2])
    up = floor.normal
    ks = np.arange(0.0, lim.profile_down_m + 1e-9, lim.profile_step_m)
    kl = np.arange(lim.leg_low_m, lim.leg_high_m + 1e-9, lim.leg_step_m)
    IM, done = _K.image_profile_groups(z, fx, fy, cx, cy, heads, up, sz, ks, lim.body_tol_m)
    if not done.all():
        return None
    LG, done = _K.leg_profile_groups(z, fx, fy, cx, cy, Fp, up, sz, np.ascontiguousarray(IM[:, _IM_SH_W]), kl,
                                     lim.leg_half_m, lim.body_tol_m)
    if not done.all():
        return None
    ctx = _context(heads, Fp, fv, "numba")
    ckeys = tuple(ctx[0])
    CX = np.array([list(d.values()) for d in ctx], np.float64).reshape(len(cands), len(ckeys))
    low = SM[:, skeys.index("low_m")]
    need = np.flatnonzero(low > lim.support_height_m)
    sup = np.ones(len(cands))
    if need.size:
        got = _K.support_checks(P, starts, cnt, need.astype(np.int64), z, fx, fy, cx, cy, float(lim.occluder_gap_m),
                                float(lim.support_strip_m))
        if (got < 0.0).any():
            return None
        sup[need] = got
    keys = skeys + ("support",) + _K.IMAGE_GROUP_COLUMNS + _K.LEG_GROUP_COLUMNS + ckeys
    M = np.concatenate([SM, sup[:, None], IM, LG, CX], axis=1)
    checks, _ = shape_score_matrix(M, dict(zip(keys, range(len(keys)))), lim)
    return keys + _CHECK_KEYS, np.concatenate([M, checks], axis=1), C, Fp


def probabilities(model: Any, X: NDArray[np.float64], backend: str) -> NDArray[np.float64]:
    """The boosted trees' acceptance probabilities of the rows of ``X``, mapped so that the
    model's ``threshold_p`` becomes 0.5 (piecewise linear, 0 and 1 fixed)."""
    X = np.where(np.isfinite(X), X, -1.0)
    pz = 1.0 / (1.0 + np.exp(-np.clip(model.decision(X, backend=backend), -50.0, 50.0)))
    at = model.threshold_p
    if at == 0.5:
        return pz
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(pz < at, 0.5 * pz / at, 0.5 + 0.5 * (pz - at) / (1.0 - at))
