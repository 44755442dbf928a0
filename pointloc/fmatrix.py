"""Chapter 4: the fundamental matrix (notebook ``notebooks/04-fundamental-matrix.ipynb``).

The report estimates F from point matches by writing each match as one row of ``A f = 0`` and
taking the right singular vector of the smallest singular value (the eight-point algorithm),
then forcing rank 2. We keep that ("plain", ``normalize=False``) and add Hartley's isotropic
normalisation (the default), RANSAC for matches with outliers, epipolar lines and distances,
and F computed from a calibrated rig to check estimates against the truth.

Convention (OpenCV's): for a pixel ``x1`` in the left (first) image and its match ``x2`` in the
right (second) image, ``x2^T F x1 = 0`` in homogeneous pixels. Every F returned here has unit
Frobenius norm and, where ``|F[2, 2]|`` is not negligible, ``F[2, 2] > 0``.
"""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .camera import StereoRig, skew
from .errors import DataFileError, DegenerateError, InputError

__all__ = [
    "eight_point",
    "seven_point",
    "ransac",
    "refine_sampson",
    "RansacResult",
    "hartley_normalization",
    "epipolar_lines",
    "epipolar_distances",
    "symmetric_epipolar_distance",
    "sampson_distance",
    "epipoles",
    "fundamental_from_rig",
    "fundamental_from_calibration",
    "canonical",
    "f_difference",
    "load_matches",
    "load_vgg_pairs",
]

#: Singular-value ratio below which the linear system is taken as having more than one solution.
_RANK_TOL = 1e-9


# --------------------------------------------------------------------------------------------
# input checks and normalisation
# --------------------------------------------------------------------------------------------
def _as_pixels(x: ArrayLike, name: str) -> NDArray[np.float64]:
    if np.iscomplexobj(x):
        raise InputError(f"{name} must be real pixel coordinates, got complex values")
    try:
        arr = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be an (N, 2) array of numbers (pixels u, v)") from None
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise InputError(f"{name} must have shape (N, 2) (pixels u, v), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{name} holds NaN or infinite coordinates")
    return arr


def _as_fundamental(F: ArrayLike) -> NDArray[np.float64]:
    """``F`` as a float (3, 3) array; InputError unless it is finite, real and not all zero."""
    if np.iscomplexobj(F):
        raise InputError("F must be a real (3, 3) matrix, got complex values")
    try:
        Fm = np.asarray(F, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError("F must be a (3, 3) matrix of numbers") from None
    if Fm.shape != (3, 3):
        raise InputError(f"F must have shape (3, 3), got {Fm.shape}")
    if not np.all(np.isfinite(Fm)):
        raise InputError("F holds NaN or infinite values")
    if not np.any(Fm):
        raise InputError("F is all zero: no epipolar geometry")
    return Fm


def _as_matches(x1: ArrayLike, x2: ArrayLike, minimum: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    a = _as_pixels(x1, "x1")
    b = _as_pixels(x2, "x2")
    if len(a) != len(b):
        raise InputError(f"x1 and x2 differ in length: {len(a)} vs {len(b)} points")
    if len(a) < minimum:
        raise InputError(f"the fundamental matrix needs at least {minimum} matches, got {len(a)}")
    return a, b


def _check_spread(x: NDArray[np.float64], name: str, minimum: int) -> None:
    """Raise DegenerateError for too few distinct points or points all on one line."""
    distinct = np.unique(np.round(x, 9), axis=0)
    if len(distinct) < minimum:
        raise DegenerateError(
            f"{name} has only {len(distinct)} distinct points; the fundamental matrix needs "
            f"{minimum} (repeated points carry no information)"
        )
    c = distinct - distinct.mean(axis=0)
    s = np.linalg.svd(c, compute_uv=False)
    if s[0] == 0 or s[1] / s[0] < 1e-7:
        raise DegenerateError(f"all points of {name} lie on one line: F is not determined")


def hartley_normalization(x: ArrayLike) -> NDArray[np.float64]:
    """Similarity T (3, 3) moving points (N, 2) to centroid 0 and mean distance sqrt(2).

    Parameters
    ----------
    x : array_like, shape (N, 2)
        Pixel coordinates.

    Returns
    -------
    ndarray, shape (3, 3)
        ``T`` such that ``T @ [u, v, 1]`` are the normalised homogeneous points.
    """
    pts = _as_pixels(x, "x")
    c = pts.mean(axis=0)
    mean_dist = np.mean(np.linalg.norm(pts - c, axis=1))
    if mean_dist <= 0:
        raise DegenerateError("all points coincide: cannot normalise them")
    s = np.sqrt(2.0) / mean_dist
    return np.array([[s, 0.0, -s * c[0]], [0.0, s, -s * c[1]], [0.0, 0.0, 1.0]])


def _homog(x: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.column_stack([x, np.ones(len(x))])


def _design_matrix(h1: NDArray[np.float64], h2: NDArray[np.float64]) -> NDArray[np.float64]:
    """Rows ``kron(x2, x1)`` so that ``A @ F.ravel() = x2^T F x1`` (the report's A f = 0)."""
    return (h2[:, :, None] * h1[:, None, :]).reshape(len(h1), 9)


def canonical(F: ArrayLike) -> NDArray[np.float64]:
    """F (3, 3) scaled to unit Frobenius norm with ``F[2, 2] >= 0`` (sign of the largest entry
    when ``F[2, 2]`` is negligible), so two estimates of the same F compare entry by entry."""
    F = np.asarray(F, dtype=np.float64)
    if F.shape != (3, 3) or not np.all(np.isfinite(F)):
        raise InputError(f"F must be a finite (3, 3) matrix, got shape {F.shape}")
    n = np.linalg.norm(F)
    if n == 0:
        raise InputError("F is all zeros")
    F = F / n
    pivot = F[2, 2] if abs(F[2, 2]) > 1e-12 else F.flat[np.argmax(np.abs(F))]
    return F * np.sign(pivot)


def f_difference(F_a: ArrayLike, F_b: ArrayLike) -> float:
    """Frobenius distance between two fundamental matrices up to scale and sign.

    Both are scaled to unit norm; the result is ``min(||A - B||, ||A + B||)`` (0 = identical,
    at most sqrt(2)), i.e. the relative difference of the two matrices.
    """
    A = canonical(F_a)
    B = canonical(F_b)
    return float(min(np.linalg.norm(A - B), np.linalg.norm(A + B)))


def _enforce_rank2(F: NDArray[np.float64]) -> NDArray[np.float64]:
    U, s, Vt = np.linalg.svd(F)
    return U @ np.diag([s[0], s[1], 0.0]) @ Vt


# --------------------------------------------------------------------------------------------
# linear estimators
# --------------------------------------------------------------------------------------------
def eight_point(x1: ArrayLike, x2: ArrayLike, normalize: bool = True) -> NDArray[np.float64]:
    """Fundamental matrix from 8 or more matches by the (normalised) eight-point algorithm.

    Each match gives one row of ``A f = 0`` (``f`` = F row by row); ``f`` is the right singular
    vector of ``A`` for the smallest singular value, and rank 2 is then enforced by zeroing the
    smallest singular value of F. With ``normalize=True`` both point sets are first moved to
    centroid 0 and mean distance sqrt(2) (Hartley), which makes the result far less sensitive to
    noise; ``normalize=False`` is the report's plain version in raw pixels.

    Parameters
    ----------
    x1 : array_like, shape (N, 2)
        Pixels (u, v) in the left (first) image, N >= 8.
    x2 : array_like, shape (N, 2)
        The matching pixels in the right (second) image.
    normalize : bool
        Hartley normalisation (default) or the plain version.

    Returns
    -------
    ndarray, shape (3, 3)
        F with ``x2^T F x1 = 0``, rank 2, unit Frobenius norm, ``F[2, 2] >= 0``.

    Raises
    ------
    InputError
        Wrong shapes, NaN, or fewer than 8 matches.
    DegenerateError
        Fewer than 8 distinct points, all points of an image on one line, or any other
        configuration for which ``A f = 0`` has more than one solution (e.g. all scene points
        on one plane with exact data).
    """
    a, b = _as_matches(x1, x2, 8)
    _check_spread(a, "x1", 8)
    _check_spread(b, "x2", 8)
    h1, h2 = _homog(a), _homog(b)
    if normalize:
        T1, T2 = hartley_normalization(a), hartley_normalization(b)
        h1 = h1 @ T1.T
        h2 = h2 @ T2.T
    A = _design_matrix(h1, h2)
    # all 9 right singular vectors (for N = 8 the full decomposition; beyond, the thin one,
    # which has them too without building an N x N left factor)
    _, s, Vt = np.linalg.svd(A, full_matrices=len(A) < 9)
    s_full = np.zeros(9)
    s_full[: len(s)] = s
    if s_full[7] <= _RANK_TOL * s_full[0]:
        raise DegenerateError(
            "the matches do not determine F (A f = 0 has more than one solution: too few "
            "independent matches, or all scene points on one plane)"
        )
    F = Vt[-1].reshape(3, 3)
    F = _enforce_rank2(F)
    if normalize:
        F = T2.T @ F @ T1
    return canonical(F)


def seven_point(x1: ArrayLike, x2: ArrayLike) -> list[NDArray[np.float64]]:
    """The one or three fundamental matrices through exactly 7 matches (minimal solver).

    ``A f = 0`` has a two-dimensional null space ``F = a F1 + (1 - a) F2``; ``det F = 0`` is a
    cubic in ``a`` whose real roots give the candidates (used inside :func:`ransac`).

    Parameters
    ----------
    x1, x2 : array_like, shape (7, 2)
        Matching pixels in the left and right images.

    Returns
    -------
    list of ndarray, shape (3, 3)
        One to three rank-2 candidates, each in :func:`canonical` form.
    """
    a, b = _as_matches(x1, x2, 7)
    if len(a) != 7:
        raise InputError(f"seven_point takes exactly 7 matches, got {len(a)}")
    T1, T2 = hartley_normalization(a), hartley_normalization(b)
    A = _design_matrix(_homog(a) @ T1.T, _homog(b) @ T2.T)
    _, s, Vt = np.linalg.svd(A, full_matrices=True)
    if s[6] <= _RANK_TOL * s[0]:
        raise DegenerateError("the 7 matches are degenerate (A has rank below 7)")
    F1 = Vt[-1].reshape(3, 3)
    F2 = Vt[-2].reshape(3, 3)
    # det(a F1 + (1 - a) F2) = c3 a^3 + c2 a^2 + c1 a + c0, fitted exactly from 4 samples
    ts = np.array([0.0, 1.0, -1.0, 2.0])
    dets = [np.linalg.det(t * F1 + (1 - t) * F2) for t in ts]
    coeffs = np.linalg.solve(np.vander(ts, 4), dets)
    roots = np.roots(coeffs) if abs(coeffs[0]) > 1e-12 * np.max(np.abs(coeffs)) else np.roots(coeffs[1:])
    out = []
    for r in roots:
        if abs(r.imag) > 1e-8 * max(1.0, abs(r.real)):
            continue
        F = r.real * F1 + (1 - r.real) * F2
        F = T2.T @ F @ T1
        if np.linalg.norm(F) > 0:
            out.append(canonical(F))
    return out


# --------------------------------------------------------------------------------------------
# epipolar geometry
# --------------------------------------------------------------------------------------------
def epipolar_lines(F: ArrayLike, points: ArrayLike, image: str = "right") -> NDArray[np.float64]:
    """Epipolar lines (N, 3) ``a u + b v + c = 0`` with ``a^2 + b^2 = 1``.

    Parameters
    ----------
    F : array_like, shape (3, 3)
        Fundamental matrix, ``x2^T F x1 = 0``.
    points : array_like, shape (N, 2)
        Pixels in the *other* image: left pixels when ``image="right"`` (lines ``F x1``), right
        pixels when ``image="left"`` (lines ``F^T x2``).
    image : {"right", "left"}
        The image the lines are drawn in.

    Returns
    -------
    ndarray, shape (N, 3)
        Line coefficients; ``|a u + b v + c|`` is then the distance of (u, v) in pixels.
    """
    F = _as_fundamental(F)
    h = _homog(_as_pixels(points, "points"))
    if image == "right":
        lines = h @ F.T
    elif image == "left":
        lines = h @ F
    else:
        raise InputError(f"image must be 'left' or 'right', got {image!r}")
    n = np.hypot(lines[:, 0], lines[:, 1])
    with np.errstate(divide="ignore", invalid="ignore"):
        return lines / n[:, None]


def epipolar_distances(
    F: ArrayLike, x1: ArrayLike, x2: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Point-to-epipolar-line distances in both images, pixels.

    Returns
    -------
    d_left : ndarray, shape (N,)
        Distance of each ``x1`` to its line ``F^T x2`` in the left image.
    d_right : ndarray, shape (N,)
        Distance of each ``x2`` to its line ``F x1`` in the right image.
    """
    a, b = _as_matches(x1, x2, 1)
    l2 = epipolar_lines(F, a, "right")
    l1 = epipolar_lines(F, b, "left")
    d_right = np.abs(np.sum(l2 * _homog(b), axis=1))
    d_left = np.abs(np.sum(l1 * _homog(a), axis=1))
    return d_left, d_right


def symmetric_epipolar_distance(F: ArrayLike, x1: ArrayLike, x2: ArrayLike) -> NDArray[np.float64]:
    """Mean of the two point-to-line distances of each match (N,), pixels.

    This is the measure behind the published VGG figures (their median over the labelled
    matches): ``(d(x1, F^T x2) + d(x2, F x1)) / 2``.
    """
    d1, d2 = epipolar_distances(F, x1, x2)
    return 0.5 * (d1 + d2)


def sampson_distance(F: ArrayLike, x1: ArrayLike, x2: ArrayLike) -> NDArray[np.float64]:
    """First-order geometric (Sampson) error of each match (N,), pixels (square root taken)."""
    a, b = _as_matches(x1, x2, 1)
    F = _as_fundamental(F)
    h1, h2 = _homog(a), _homog(b)
    Fx1 = h1 @ F.T
    Ftx2 = h2 @ F
    r = np.sum(h2 * Fx1, axis=1)
    den = Fx1[:, 0] ** 2 + Fx1[:, 1] ** 2 + Ftx2[:, 0] ** 2 + Ftx2[:, 1] ** 2
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.abs(r) / np.sqrt(den)


def epipoles(F: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Epipoles as homogeneous 3-vectors (left ``e1`` with ``F e1 = 0``, right ``e2`` with
    ``F^T e2 = 0``), each scaled to unit norm (divide by the last entry for pixels when it is
    not ~0; ~0 means the epipole is at infinity, as for a rectified pair)."""
    F = _as_fundamental(F)
    U, _, Vt = np.linalg.svd(F)
    return Vt[-1], U[:, -1]


def fundamental_from_calibration(
    K1: ArrayLike, K2: ArrayLike, R: ArrayLike, T: ArrayLike
) -> NDArray[np.float64]:
    """F (3, 3) of a calibrated pair: ``K2^-T [T]x R K1^-1`` in :func:`canonical` form.

    Parameters
    ----------
    K1, K2 : array_like, shape (3, 3)
        Intrinsics of the left and right cameras, pixels.
    R : array_like, shape (3, 3)
        Rotation left-to-right (``p_right = R p_left + T``).
    T : array_like, shape (3,)
        Translation left-to-right, metres (scale does not matter).
    """
    K1 = np.asarray(K1, dtype=np.float64)
    K2 = np.asarray(K2, dtype=np.float64)
    R = np.asarray(R, dtype=np.float64)
    T = np.asarray(T, dtype=np.float64).reshape(-1)
    if K1.shape != (3, 3) or K2.shape != (3, 3) or R.shape != (3, 3) or T.shape != (3,):
        raise InputError("fundamental_from_calibration needs K1, K2, R of shape (3, 3) and T (3,)")
    if np.linalg.norm(T) == 0:
        raise DegenerateError("zero baseline: a pure rotation has no fundamental matrix")
    return canonical(np.linalg.inv(K2).T @ skew(T) @ R @ np.linalg.inv(K1))


def fundamental_from_rig(rig: StereoRig) -> NDArray[np.float64]:
    """F (3, 3) of a :class:`pointloc.camera.StereoRig` (for undistorted pixels)."""
    return fundamental_from_calibration(rig.left.K, rig.right.K, rig.R, rig.T)


# --------------------------------------------------------------------------------------------
# RANSAC
# --------------------------------------------------------------------------------------------
def _max_distance(F: NDArray[np.float64], h1: NDArray[np.float64], h2: NDArray[np.float64]) -> NDArray[np.float64]:
    """max(d_left, d_right) (N,) in pixels for homogeneous points (N, 3); the RANSAC error."""
    l2 = h1 @ F.T
    l1 = h2 @ F
    r = np.abs(np.sum(h2 * l2, axis=1))
    with np.errstate(divide="ignore", invalid="ignore"):
        d2 = r / np.hypot(l2[:, 0], l2[:, 1])
        d1 = r / np.hypot(l1[:, 0], l1[:, 1])
    d = np.maximum(d1, d2)
    return np.where(np.isfinite(d), d, np.inf)


def _sampson_signed(F: NDArray[np.float64], h1: NDArray[np.float64], h2: NDArray[np.float64]) -> NDArray[np.float64]:
    """Signed Sampson error (N,) in pixels for homogeneous points (N, 3)."""
    Fx1 = h1 @ F.T
    Ftx2 = h2 @ F
    r = np.sum(h2 * Fx1, axis=1)
    den = Fx1[:, 0] ** 2 + Fx1[:, 1] ** 2 + Ftx2[:, 0] ** 2 + Ftx2[:, 1] ** 2
    with np.errstate(divide="ignore", invalid="ignore"):
        e = r / np.sqrt(den)
    return np.where(np.isfinite(e), e, 0.0)


def _tukey(z: NDArray[np.float64], c2: float) -> NDArray[np.float64]:
    """Tukey's biweight of squared errors z (N,) for scale^2 c2, in scipy's ``least_squares``
    loss convention: rows rho(z), rho'(z), rho''(z), with rho(z) ~ z near 0 (so 2 * rho)."""
    inside = z < c2
    u = np.where(inside, 1.0 - z / c2, 0.0)
    rho = np.where(inside, c2 / 3.0 * (1.0 - u**3), c2 / 3.0)
    d1 = u**2
    d2 = np.where(inside, -2.0 * u / c2, 0.0)
    return np.vstack([rho, d1, d2])


def refine_sampson(
    F: ArrayLike,
    x1: ArrayLike,
    x2: ArrayLike,
    scale_px: float | None = None,
    loss: str = "cauchy",
    max_evaluations: int = 200,
) -> NDArray[np.float64]:
    """Non-linear least-squares refinement of F minimising the Sampson error, rank 2 kept.

    F is written as ``U diag(1, s, 0) V^T`` (in Hartley-normalised coordinates) with U and V
    rotations, so every iterate has rank 2 exactly; the 7 parameters (two rotation vectors
    updating U and V, and ``s``) are fitted by Levenberg-Marquardt
    (``scipy.optimize.least_squares``) to the signed Sampson errors of all the given matches,
    the first-order approximation of the gold-standard (reprojection) error.

    Parameters
    ----------
    F : array_like, shape (3, 3)
        Starting fundamental matrix, ``x2^T F x1 = 0`` (e.g. from :func:`eight_point`).
    x1, x2 : array_like, shape (N, 2)
        Matching pixels, N >= 8: inliers only for the plain least-squares cost.
    scale_px : float or None
        None: least squares (Levenberg-Marquardt). A positive number c (Sampson pixels): a
        robust cost, so the matches may include outliers (see ``loss``).
    loss : {"cauchy", "tukey"}
        With ``scale_px``: Cauchy ``sum(c^2 log(1 + (e / c)^2))``, whose influence falls
        slowly towards zero, or Tukey's biweight ``sum(c^2 / 6 (1 - (1 - (e / c)^2)^3))``
        (constant beyond c), which ignores every match with ``|e| > c``.
    max_evaluations : int
        Bound on the cost evaluations of the optimiser.

    Returns
    -------
    ndarray, shape (3, 3)
        Refined rank-2 F in :func:`canonical` form (the start when the optimiser cannot lower
        the cost).
    """
    from scipy.optimize import least_squares

    from .transforms import rotation_from_rotvec

    a, b = _as_matches(x1, x2, 8)
    F0 = canonical(F)
    h1, h2 = _homog(a), _homog(b)
    T1, T2 = hartley_normalization(a), hartley_normalization(b)
    Fn = np.linalg.inv(T2).T @ F0 @ np.linalg.inv(T1)
    U, S, Vt = np.linalg.svd(Fn)
    if S[0] <= 0:
        raise DegenerateError("F is zero in normalised coordinates")
    if np.linalg.det(U) < 0:
        U = -U
    if np.linalg.det(Vt) < 0:
        Vt = -Vt

    def build(p: NDArray[np.float64]) -> NDArray[np.float64]:
        Un = U @ rotation_from_rotvec(p[:3])
        Vn = rotation_from_rotvec(p[3:6]).T @ Vt
        return T2.T @ (Un @ np.diag([1.0, p[6], 0.0]) @ Vn) @ T1

    if scale_px is None:
        def cost(e: NDArray[np.float64]) -> float:
            return float(np.sum(e**2))
        options = {"method": "lm"}
    else:
        if not scale_px > 0:
            raise InputError(f"scale_px must be positive, got {scale_px}")
        c2 = float(scale_px) ** 2
        if loss == "cauchy":
            def cost(e: NDArray[np.float64]) -> float:
                return float(np.sum(c2 * np.log1p(e**2 / c2)))
            options = {"method": "trf", "loss": "cauchy", "f_scale": float(scale_px)}
        elif loss == "tukey":
            def cost(e: NDArray[np.float64]) -> float:
                return float(np.sum(_tukey(e**2, c2)[0]))
            options = {"method": "trf", "loss": lambda z: _tukey(z, c2)}
        else:
            raise InputError(f"loss must be 'cauchy' or 'tukey', got {loss!r}")
    p0 = np.r_[np.zeros(6), S[1] / S[0]]
    start = cost(_sampson_signed(build(p0), h1, h2))
    sol = least_squares(lambda p: _sampson_signed(build(p), h1, h2), p0, max_nfev=max_evaluations, **options)
    F_new = build(sol.x)
    if not np.all(np.isfinite(F_new)) or cost(_sampson_signed(F_new, h1, h2)) > start:
        return F0
    return canonical(F_new)


class RansacResult(tuple):
    """``(F, inliers)`` returned by :func:`ransac`, with ``iterations`` (samples drawn) and
    ``degenerate_samples`` (samples found with 5 or more points on one homography) as
    attributes."""

    iterations: int
    degenerate_samples: int

    def __new__(
        cls, F: NDArray[np.float64], inliers: NDArray[np.bool_], iterations: int, degenerate_samples: int = 0
    ) -> RansacResult:
        obj = super().__new__(cls, (F, inliers))
        obj.iterations = iterations
        obj.degenerate_samples = degenerate_samples
        return obj

    @property
    def F(self) -> NDArray[np.float64]:
        """The fundamental matrix (3, 3)."""
        return self[0]

    @property
    def inliers(self) -> NDArray[np.bool_]:
        """Inlier mask (N,)."""
        return self[1]


#: Cauchy scale / sigma giving 95 % efficiency for Gaussian errors (Holland & Welsch 1977).
_CAUCHY_95 = 2.3849
#: Tukey biweight scale / sigma giving 95 % efficiency for Gaussian errors.
_TUKEY_95 = 4.6851

#: Triples of a 7-point sample, one of which lies within any 5 of the 7 (DEGENSAC, Chum 2005).
_TRIPLES = ((0, 1, 2), (3, 4, 5), (0, 1, 6), (3, 4, 6), (2, 5, 6))


def _homography_from_f(
    F: NDArray[np.float64], e2: NDArray[np.float64], s1: NDArray[np.float64], s2: NDArray[np.float64]
) -> NDArray[np.float64] | None:
    """Homography (3, 3) compatible with F through 3 matches (homogeneous, (3, 3)): Hartley &
    Zisserman, Result 13.6, ``H = [e2]x F - e2 (M^-1 b)^T``; None when the three are collinear."""
    A = skew(e2) @ F
    c = np.cross(s2, s1 @ A.T)
    d = np.cross(s2, e2[None, :])
    nd = np.sum(d * d, axis=1)
    if np.any(nd <= 1e-30):
        return None
    bvec = np.sum(c * d, axis=1) / nd
    try:
        if abs(np.linalg.det(s1)) < 1e-12 * np.prod(np.linalg.norm(s1, axis=1)):
            return None
        m = np.linalg.solve(s1, bvec)
    except np.linalg.LinAlgError:
        return None
    return A - np.outer(e2, m)


def _transfer_error(H: NDArray[np.float64], h1: NDArray[np.float64], h2: NDArray[np.float64]) -> NDArray[np.float64]:
    """Distance (N,) in pixels between each right point and its left point mapped by H."""
    p = h1 @ H.T
    with np.errstate(divide="ignore", invalid="ignore"):
        e = np.hypot(p[:, 0] / p[:, 2] - h2[:, 0], p[:, 1] / p[:, 2] - h2[:, 1])
    return np.where(np.isfinite(e), e, np.inf)


def _iterations_needed(inliers: int, n: int, confidence: float, sample: int) -> int:
    """Samples needed to draw one all-inlier sample of ``sample`` matches with ``confidence``."""
    p_good = (inliers / n) ** sample
    if p_good >= 1.0:
        return 0
    if p_good <= 0.0:
        return np.iinfo(np.int64).max
    return int(np.ceil(np.log(1.0 - confidence) / np.log1p(-p_good)))


class _Msac:
    """MSAC cost of a model over fixed matches: ``sum(min(d, t)^2)`` with d the larger of the two
    point-to-line distances (pixels); lower is better."""

    def __init__(self, a: NDArray[np.float64], b: NDArray[np.float64], threshold: float) -> None:
        self.a, self.b = a, b
        self.h1, self.h2 = _homog(a), _homog(b)
        self.t = threshold

    def __call__(self, F: NDArray[np.float64]) -> tuple[float, NDArray[np.bool_]]:
        d = _max_distance(F, self.h1, self.h2)
        return float(np.sum(np.minimum(d, self.t) ** 2)), d <= self.t

    def fit(self, mask: NDArray[np.bool_]) -> NDArray[np.float64] | None:
        """Normalised eight-point on the masked matches (None if too few or degenerate)."""
        if mask.sum() < 8:
            return None
        try:
            return eight_point(self.a[mask], self.b[mask])
        except DegenerateError:
            return None


def _local_optimization(
    F: NDArray[np.float64], cost: float, msac: _Msac, rng: np.random.Generator, repeats: int = 10
) -> tuple[NDArray[np.float64], float]:
    """LO-RANSAC (Chum et al. 2003; Lebeda et al. 2012): from a new best model, an inner RANSAC
    of non-minimal samples drawn from its inliers, each followed by least-squares re-fits on the
    inliers at a threshold shrinking from 3 t to t. Returns the best (F, cost) seen."""
    best_F, best_cost = F, cost
    _, mask = msac(F)
    pool = np.flatnonzero(mask)
    if len(pool) < 8:
        return best_F, best_cost
    size = min(len(pool), max(8, len(pool) // 2), 14)
    starts: list[NDArray[np.float64] | None] = [msac.fit(mask)]
    for _ in range(repeats):
        sub = np.zeros(len(mask), dtype=bool)
        sub[rng.choice(pool, size, replace=False)] = True
        starts.append(msac.fit(sub))
    for G in starts:
        for mult in (3.0, 2.0, 1.5, 1.0):
            if G is None:
                break
            d = _max_distance(G, msac.h1, msac.h2)
            G = msac.fit(d <= mult * msac.t)
            if G is None:
                break
            c, _ = msac(G)
            if c < best_cost:
                best_F, best_cost = G, c
    return best_F, best_cost


def _plane_and_parallax(
    H: NDArray[np.float64], msac: _Msac, confidence: float, rng: np.random.Generator, limit: int = 500
) -> tuple[NDArray[np.float64] | None, float]:
    """DEGENSAC's repair of an H-degenerate sample: F = [e2]x H with the epipole e2 found by a
    2-point RANSAC over the matches off the plane (e2 is where their lines ``(H x1) x x2``
    meet). Returns the best (F, cost), (None, inf) when too few matches are off the plane."""
    off = np.flatnonzero(_transfer_error(H, msac.h1, msac.h2) > msac.t)
    if len(off) < 2:
        return None, np.inf
    lines = np.cross(msac.h1[off] @ H.T, msac.h2[off])
    best_F, best_cost, best_count = None, np.inf, 0
    needed, it = limit, 0
    while it < min(needed, limit):
        it += 1
        j, k = rng.choice(len(off), 2, replace=False)
        e2 = np.cross(lines[j], lines[k])
        if not np.linalg.norm(e2) > 0:
            continue
        F = skew(e2 / np.linalg.norm(e2)) @ H
        if not np.linalg.norm(F) > 0:
            continue
        F = canonical(F)
        c, mask = msac(F)
        if c < best_cost:
            best_F, best_cost = F, c
            best_count = int(mask[off].sum())
            needed = _iterations_needed(best_count, len(off), confidence, 2)
    return best_F, best_cost


def _robust_polish(F: NDArray[np.float64], mask: NDArray[np.bool_], msac: _Msac) -> NDArray[np.float64]:
    """Robust Sampson refinement of F over all (distinct) matches, by graduated non-convexity.

    1. The Cauchy cost at 2.385 sigma0 (95 % Gaussian efficiency; sigma0 = 1.4826 MAD of the
       Sampson errors of F's inliers): its slowly falling influence gives a wide basin, so the
       result hardly depends on which RANSAC model it starts from.
    2. sigma is measured again (MAD) on the inliers of that model, and Tukey's biweight at
       4.685 sigma (95 % efficiency, every match beyond it ignored) is minimised from both F
       and the Cauchy model; the lower Tukey cost wins.

    F is kept when neither lowers its Tukey cost or when fewer than 8 inliers would remain.
    """
    def mad_sigma(G: NDArray[np.float64], m: NDArray[np.bool_]) -> float:
        return 1.4826 * float(np.median(np.abs(_sampson_signed(G, msac.h1[m], msac.h2[m]))))

    sigma0 = mad_sigma(F, mask)
    if not sigma0 > 0:
        return F
    F_wide = refine_sampson(F, msac.a, msac.b, scale_px=_CAUCHY_95 * sigma0, loss="cauchy")
    mask_wide = msac(F_wide)[1]
    sigma = mad_sigma(F_wide, mask_wide) if mask_wide.sum() >= 8 else sigma0
    if not sigma > 0:
        return F
    c = _TUKEY_95 * sigma

    def tukey_cost(G: NDArray[np.float64]) -> float:
        return float(np.sum(_tukey(_sampson_signed(G, msac.h1, msac.h2) ** 2, c * c)[0]))

    best, best_cost = F, tukey_cost(F)
    for start in (F, F_wide):
        G = refine_sampson(start, msac.a, msac.b, scale_px=c, loss="tukey")
        g_cost = tukey_cost(G)
        if g_cost < best_cost and msac(G)[1].sum() >= 8:
            best, best_cost = G, g_cost
    return best


def _unique_matches(a: NDArray[np.float64], b: NDArray[np.float64]) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """Indices (M,) of the first occurrence of each distinct match (in input order) and, for
    every input match (N,), the position of its distinct match in that list."""
    _, first, inverse = np.unique(np.hstack([a, b]), axis=0, return_index=True, return_inverse=True)
    order = np.argsort(first)
    position = np.empty(len(first), dtype=np.intp)
    position[order] = np.arange(len(first))
    return first[order], position[inverse.reshape(-1)]


def _degenerate_sample(F: NDArray[np.float64], cost: float, idx: NDArray[np.int64], msac: _Msac,
                       confidence: float, rng: np.random.Generator) -> tuple[NDArray[np.float64], float, int]:
    """DEGENSAC's test of a 7-point sample (Chum et al. 2005): when 5 of its matches fit a
    homography compatible with F, the sample is degenerate (a dominant plane) and F is
    re-estimated by plane and parallax. Returns ``(F, cost, 1 if degenerate else 0)``."""
    e2 = np.linalg.svd(F)[0][:, -1]
    s1, s2 = msac.h1[idx], msac.h2[idx]
    for tri in _TRIPLES:
        H = _homography_from_f(F, e2, s1[list(tri)], s2[list(tri)])
        if H is not None and np.sum(_transfer_error(H, s1, s2) <= msac.t) >= 5:
            F_pp, cost_pp = _plane_and_parallax(H, msac, confidence, rng)
            if F_pp is not None and cost_pp < cost:
                return F_pp, cost_pp, 1
            return F, cost, 1
    return F, cost, 0


def ransac(
    x1: ArrayLike,
    x2: ArrayLike,
    threshold_px: float = 1.0,
    confidence: float = 0.999,
    max_iterations: int = 5000,
    seed: int | np.random.Generator | None = 0,
    *,
    local_optimization: bool = True,
    degeneracy_check: bool = True,
    refine: bool = True,
    robust_refine: bool = True,
) -> RansacResult:
    """Robust F from matches containing outliers: MSAC with the 7-point solver, LO-RANSAC,
    the DEGENSAC plane test, a Sampson-error refinement and a robust polish.

    1. Identical matches (the same pixel pair listed twice) are counted once.
    2. Random samples of 7 matches give 1 to 3 candidates each (:func:`seven_point`), scored by
       the MSAC cost ``sum(min(d, t)^2)``, d being the larger of a match's two point-to-line
       distances and t = ``threshold_px`` (inliers: d <= t).
    3. For each sample whose cost beats the best raw (unpolished) sample so far: if 5 or more of its 7 matches lie on one
       homography compatible with the candidate (a dominant plane, DEGENSAC), the model is
       also re-estimated by plane-and-parallax, F = [e2]x H with the epipole from two matches
       off the plane; then local optimisation (inner RANSAC of non-minimal samples from the
       inliers plus least-squares re-fits with the threshold shrinking from 3 t to t) keeps
       whichever model has the lowest cost.
    4. The number of samples is the usual ``log(1 - confidence) / log(1 - w^7)`` for the best
       inlier ratio w found so far (at most ``max_iterations``).
    5. The best model is refined on its inliers by :func:`refine_sampson` (rank 2 kept) and the
       inliers re-selected, until the inlier set stops changing (at most 10 rounds).
    6. A robust polish over all distinct matches by graduated non-convexity: the Cauchy
       Sampson cost at 2.385 sigma, sigma measured again on the new inliers, then Tukey's
       biweight at 4.685 sigma from both models, the lower Tukey cost winning (sigma = 1.4826
       x the median absolute Sampson error of the inliers; both constants give 95 %
       efficiency under Gaussian noise). The heavy tails of real match errors make a hard
       inlier set and least squares a poor last step; the wide Cauchy stage makes the result
       nearly independent of the RANSAC draw.

    Parameters
    ----------
    x1, x2 : array_like, shape (N, 2)
        Putative matches (pixels) in the left and right images, N >= 8.
    threshold_px : float
        Inlier distance threshold, pixels.
    confidence : float
        Probability (0..1) of having drawn at least one all-inlier sample when stopping.
    max_iterations : int
        Upper bound on the number of samples.
    seed : int, Generator or None
        Randomness of the samples (same seed, same result).
    local_optimization, degeneracy_check, refine, robust_refine : bool
        Steps 3 (LO), 3 (DEGENSAC), 5 (Sampson refinement) and 6 (robust polish, only with
        ``refine``), all on by default; all off gives plain MSAC with an eight-point re-fit
        on the inliers.

    Returns
    -------
    RansacResult
        ``(F, inliers)``: F (3, 3) in :func:`canonical` form and the inlier mask (N,) bool.

    Raises
    ------
    InputError
        Bad shapes, fewer than 8 matches, non-positive threshold.
    DegenerateError
        Fewer than 8 distinct matches, or no sample gave a model with at least 8 inliers.
    """
    a, b = _as_matches(x1, x2, 8)
    if not threshold_px > 0:
        raise InputError(f"threshold_px must be positive, got {threshold_px}")
    if not 0 < confidence < 1:
        raise InputError(f"confidence must be in (0, 1), got {confidence}")
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    keep, position = _unique_matches(a, b)
    n = len(keep)
    if n < 8:
        raise DegenerateError(f"only {n} distinct matches among {len(a)}: F needs 8")
    msac = _Msac(a[keep], b[keep], float(threshold_px))
    best_F, best_cost, best_count, best_raw = None, np.inf, 0, np.inf
    needed, it, degenerate = max_iterations, 0, 0
    while it < min(needed, max_iterations):
        it += 1
        idx = rng.choice(n, 7, replace=False)
        try:
            cands = seven_point(msac.a[idx], msac.b[idx])
        except DegenerateError:
            continue
        for F in cands:
            cost, _ = msac(F)
            # a polished model costs less than almost any raw minimal-sample model, so a
            # sample is examined further when it beats the best raw sample so far
            if cost >= best_raw:
                continue
            best_raw = cost
            if degeneracy_check:
                F, cost, plane = _degenerate_sample(F, cost, idx, msac, confidence, rng)
                degenerate += plane
            if local_optimization:
                F, cost = _local_optimization(F, cost, msac, rng)
            if cost >= best_cost:
                continue
            best_F, best_cost = F, cost
            best_count = int(msac(F)[1].sum())
            needed = _iterations_needed(best_count, n, confidence, 7)
    if best_F is None or best_count < 8:
        raise DegenerateError(
            f"RANSAC found no fundamental matrix with 8 or more inliers among {n} distinct "
            f"matches (threshold {threshold_px} px)"
        )
    F, mask = _refit_on_inliers(best_F, msac, refine, robust_refine)
    return RansacResult(F, mask[position], it, degenerate)


def _refit_on_inliers(F: NDArray[np.float64], msac: _Msac, refine: bool,
                      robust_refine: bool) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """RANSAC's best model refitted on its inliers until the inlier set is stable (at most 10
    rounds), Sampson-refined and robustly polished when asked: ``(F (3, 3), inliers (N,))``."""
    _, mask = msac(F)
    for _ in range(10):
        F_new = msac.fit(mask)
        if F_new is None:
            break
        if refine:
            F_new = refine_sampson(F_new, msac.a[mask], msac.b[mask])
        _, mask_new = msac(F_new)
        if mask_new.sum() < 8:
            break
        F = F_new
        if np.array_equal(mask_new, mask):
            break
        mask = mask_new
    if refine and robust_refine:
        F = _robust_polish(F, mask, msac)
    _, mask = msac(F)
    return F, mask


# --------------------------------------------------------------------------------------------
# files
# --------------------------------------------------------------------------------------------
def load_matches(path: str | os.PathLike[str]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Read a match file: one match per line ``x1 y1 x2 y2`` (pixels), ``#`` starts a comment.

    Returns
    -------
    x1, x2 : ndarray, shape (N, 2)
        Left and right pixels.

    Raises
    ------
    DataFileError
        Missing or unreadable file, or a line that is not four numbers.
    """
    from .io import read_number_rows

    arr = read_number_rows(path, 4, "x1 y1 x2 y2", "matches")
    return arr[:, :2].copy(), arr[:, 2:].copy()


def load_vgg_pairs(folder: str | os.PathLike[str], name: str) -> dict[str, object]:
    """Read one VGG/MAGSAC pair (``<name>A.png``, ``<name>B.png``, ``<name>_pts.txt``,
    ``<name>_model.txt``) from ``folder``.

    Returns
    -------
    dict
        ``x1``, ``x2`` (N, 2) all putative matches, ``labels`` (N,) bool (True = hand-checked
        true match), ``F_ref`` (3, 3) the reference F converted to our ``x2^T F x1 = 0``
        convention (the file stores its transpose) or None when the file is all zeros,
        ``left``, ``right`` paths of the two images.
    """
    folder = Path(folder)
    pts_path = folder / f"{name}_pts.txt"
    if not pts_path.is_file():
        raise DataFileError(pts_path, "no such file")
    try:
        d = np.loadtxt(pts_path, ndmin=2)
    except ValueError as e:
        raise DataFileError(pts_path, f"not a table of numbers ({e})") from None
    if d.shape[1] != 7:
        raise DataFileError(pts_path, f"expected 7 columns 'x1 y1 1 x2 y2 1 label', got {d.shape[1]}")
    model_path = folder / f"{name}_model.txt"
    F_ref = None
    if model_path.is_file():
        M = np.loadtxt(model_path)
        if M.shape != (3, 3):
            raise DataFileError(model_path, f"expected a 3x3 matrix, got shape {M.shape}")
        if np.any(M != 0):
            F_ref = canonical(M.T)
    return {
        "x1": d[:, 0:2].copy(),
        "x2": d[:, 3:5].copy(),
        "labels": d[:, 6] == 1,
        "F_ref": F_ref,
        "left": folder / f"{name}A.png",
        "right": folder / f"{name}B.png",
    }
