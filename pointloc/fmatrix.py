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
    arr = np.asarray(x, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise InputError(f"{name} must have shape (N, 2) (pixels u, v), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{name} holds NaN or infinite coordinates")
    return arr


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
    # A^T A has the same right singular vectors; its 9 eigenvalues always exist (also for N = 8)
    _, s, Vt = np.linalg.svd(A, full_matrices=True)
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
    F = np.asarray(F, dtype=np.float64)
    if F.shape != (3, 3):
        raise InputError(f"F must have shape (3, 3), got {F.shape}")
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
    F = np.asarray(F, dtype=np.float64)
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
    F = np.asarray(F, dtype=np.float64)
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
class RansacResult(tuple):
    """``(F, inliers)`` returned by :func:`ransac`, with ``iterations`` as an attribute."""

    iterations: int

    def __new__(cls, F: NDArray[np.float64], inliers: NDArray[np.bool_], iterations: int) -> "RansacResult":
        obj = super().__new__(cls, (F, inliers))
        obj.iterations = iterations
        return obj

    @property
    def F(self) -> NDArray[np.float64]:
        """The fundamental matrix (3, 3)."""
        return self[0]

    @property
    def inliers(self) -> NDArray[np.bool_]:
        """Inlier mask (N,)."""
        return self[1]


def _max_distance(F: NDArray[np.float64], h1: NDArray[np.float64], h2: NDArray[np.float64]) -> NDArray[np.float64]:
    """max(d_left, d_right) for homogeneous points; the RANSAC inlier test."""
    l2 = h1 @ F.T
    l1 = h2 @ F
    r = np.abs(np.sum(h2 * l2, axis=1))
    with np.errstate(divide="ignore", invalid="ignore"):
        d2 = r / np.hypot(l2[:, 0], l2[:, 1])
        d1 = r / np.hypot(l1[:, 0], l1[:, 1])
    d = np.maximum(d1, d2)
    return np.where(np.isfinite(d), d, np.inf)


def ransac(
    x1: ArrayLike,
    x2: ArrayLike,
    threshold_px: float = 1.0,
    confidence: float = 0.999,
    max_iterations: int = 5000,
    seed: int | np.random.Generator | None = 0,
) -> RansacResult:
    """Robust F from matches containing outliers (RANSAC with the 7-point solver).

    Random minimal samples of 7 matches give candidate F's; the one with most inliers
    (matches whose larger point-to-line distance is at most ``threshold_px``) wins, the
    iteration count adapts to the inlier ratio found so far, and the result is refitted with
    the normalised :func:`eight_point` on its inliers until the inlier set stops changing.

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

    Returns
    -------
    RansacResult
        ``(F, inliers)``: F (3, 3) in :func:`canonical` form and the inlier mask (N,) bool.

    Raises
    ------
    InputError
        Bad shapes, fewer than 8 matches, non-positive threshold.
    DegenerateError
        No sample gave a model with at least 8 inliers.
    """
    a, b = _as_matches(x1, x2, 8)
    if not threshold_px > 0:
        raise InputError(f"threshold_px must be positive, got {threshold_px}")
    if not 0 < confidence < 1:
        raise InputError(f"confidence must be in (0, 1), got {confidence}")
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    h1, h2 = _homog(a), _homog(b)
    n = len(a)
    best_count, best_F, best_mask = 0, None, None
    best_cost = np.inf
    needed = max_iterations
    it = 0
    while it < min(needed, max_iterations):
        it += 1
        idx = rng.choice(n, 7, replace=False)
        try:
            cands = seven_point(a[idx], b[idx])
        except DegenerateError:
            continue
        for F in cands:
            d = _max_distance(F, h1, h2)
            mask = d <= threshold_px
            count = int(mask.sum())
            cost = float(np.sum(np.minimum(d, threshold_px) ** 2))
            if cost < best_cost:
                best_cost, best_count, best_F, best_mask = cost, count, F, mask
                w = count / n
                p_good = w ** 7
                if p_good >= 1.0:
                    needed = it
                elif p_good > 0:
                    needed = int(np.ceil(np.log(1 - confidence) / np.log1p(-p_good)))
    if best_F is None or best_count < 8:
        raise DegenerateError(
            f"RANSAC found no fundamental matrix with 8 or more inliers among {n} matches "
            f"(threshold {threshold_px} px)"
        )
    F, mask = best_F, best_mask
    for _ in range(10):  # local optimisation: refit on the inliers until stable
        try:
            F_new = eight_point(a[mask], b[mask])
        except DegenerateError:
            break
        mask_new = _max_distance(F_new, h1, h2) <= threshold_px
        if mask_new.sum() < mask.sum():
            break
        F = F_new
        if np.array_equal(mask_new, mask):
            break
        mask = mask_new
    return RansacResult(F, mask, it)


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
