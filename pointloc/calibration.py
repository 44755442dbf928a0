"""Stereo calibration (chapter 1 of the pointing report): results and the DLT.

Two ways to find the intrinsics ``K`` (and lens distortion) of each camera of a stereo pair and
the rigid transform ``left2right`` between them:

1. **DLT on a 3D target** (what the report did, with a Rubik's cube whose sticker corners have
   known coordinates; this module): from at least six 3D-2D correspondences on non-coplanar
   points, the direct linear transform with Hartley normalisation gives the 3x4 projection
   matrix ``P``; an RQ decomposition splits it into ``K``, ``R`` and ``t``; a
   Levenberg-Marquardt refinement then minimises the reprojection error (zero skew, optionally
   radial distortion ``k1, k2``). Calibrating both cameras against the same target gives
   ``world2left`` and ``world2right``, hence ``left2right = world2right o world2left^-1`` and
   the baseline. :func:`pointloc.calibration_cube.detect_cube_corners` finds the sticker
   corners of the cube automatically in the studio's ``cube-stereo`` images;
   :func:`read_points_file` reads hand-picked points for real photos.
2. **Zhang's chessboard method through OpenCV**, for comparison
   (:mod:`pointloc.calibration_chessboard`): several views of a planar board,
   ``cv2.calibrateCamera`` per camera, then ``cv2.stereoCalibrate`` with ``CALIB_FIX_INTRINSIC``.

Both give the :class:`CameraCalibration` / :class:`StereoCalibration` results defined here and
saved with :func:`save_calibration`.

Hand-picked points file (``pointloc calibrate cube --points FILE``), plain text, one
correspondence per line, whitespace separated, ``#`` starts a comment::

    # X Y Z (m, target frame)   u_left v_left (px)   u_right v_right (px)
    0.000 0.000 0.000   312.4 208.1   251.9 207.6

Pixels follow the package convention: (u, v) = (column, row), (0, 0) the centre of the top-left
pixel (OpenCV's convention too).

Notebook: ``notebooks/01-calibration.ipynb``. Docs: ``docs/chapters/01-calibration.md``.
"""
from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .camera import PinholeCamera, StereoRig, save_rig
from .errors import DegenerateError, InputError
from .transforms import Transform, as_points, rotation_from_rotvec, rotvec_from_rotation

__all__ = [
    "CameraCalibration",
    "StereoCalibration",
    "hartley_normalization",
    "dlt_projection_matrix",
    "decompose_projection_matrix",
    "refine_camera",
    "calibrate_camera_dlt",
    "calibrate_stereo_dlt",
    "reprojection_errors",
    "read_points_file",
    "write_points_file",
    "save_calibration",
    "MIN_DLT_POINTS",
]

#: The DLT has 11 degrees of freedom and each point gives two equations.
MIN_DLT_POINTS = 6



# =============================================================================================
# Results
# =============================================================================================
@dataclass(frozen=True)
class CameraCalibration:
    """Calibration of one camera.

    Attributes
    ----------
    camera : PinholeCamera
        Intrinsics ``K`` (px), distortion ``(k1, k2, p1, p2, k3)`` and image size.
    extrinsics : tuple of Transform
        ``target2cam`` for every view used (one for a DLT on a 3D target, one per board view for
        Zhang's method), metres.
    rms_px : float
        Root-mean-square reprojection error over all points of all views, pixels
        (``sqrt(mean(du^2 + dv^2))``, OpenCV's definition).
    residuals_px : ndarray, shape (N, 2)
        Reprojection residuals (projected minus measured) of every point, pixels.
    method : str
        ``"dlt"`` (linear only), ``"dlt+lm"`` (refined) or ``"zhang"``.
    P : ndarray, shape (3, 4) or None
        The linear DLT projection matrix scaled so that ``P = K_dlt [R | t]`` (DLT only).
    K_dlt : ndarray, shape (3, 3) or None
        Intrinsics straight from the RQ decomposition of ``P`` (with skew), before refinement.
    views : tuple of int
        Indices (into the input image list) of the views used (Zhang) or ``(0,)``.
    """

    camera: PinholeCamera
    extrinsics: tuple[Transform, ...]
    rms_px: float
    residuals_px: NDArray[np.float64]
    method: str
    P: NDArray[np.float64] | None = None
    K_dlt: NDArray[np.float64] | None = None
    views: tuple[int, ...] = (0,)

    @property
    def target2cam(self) -> Transform:
        """Pose of the target in the camera frame for the first view (``p_cam = R p + t``)."""
        return self.extrinsics[0]

    @property
    def center_m(self) -> NDArray[np.float64]:
        """Optical centre of the camera in the target frame (first view), metres (3,)."""
        return self.extrinsics[0].inverse().t

    @property
    def n_points(self) -> int:
        """Number of 2D points used."""
        return int(len(self.residuals_px))

    def summary(self) -> dict[str, Any]:
        """JSON-ready dict: ``K``, ``dist``, ``width``, ``height``, ``rms_px``, ``method``."""
        return {
            "K": self.camera.K.tolist(),
            "dist": self.camera.dist.tolist(),
            "width": self.camera.width,
            "height": self.camera.height,
            "rms_px": float(self.rms_px),
            "method": self.method,
            "n_points": self.n_points,
            "n_views": len(self.extrinsics),
        }


@dataclass(frozen=True)
class StereoCalibration:
    """Calibration of a stereo pair.

    Attributes
    ----------
    rig : StereoRig
        The two cameras and ``left2right`` (``p_right = R p_left + T``, metres).
    rms_px : float
        RMS reprojection error over both images, pixels (for Zhang: the RMS that
        ``cv2.stereoCalibrate`` reports).
    left, right : CameraCalibration
        Per-camera results.
    method : str
        ``"dlt"``, ``"dlt+lm"`` or ``"zhang"``.
    n_views : int
        Number of stereo views (image pairs) used.
    """

    rig: StereoRig
    rms_px: float
    left: CameraCalibration
    right: CameraCalibration
    method: str
    n_views: int = 1
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def baseline_m(self) -> float:
        """Distance between the two optical centres, metres."""
        return self.rig.baseline

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict with ``rms``, ``left``/``right`` (``K``, ``dist``, ...), ``R``, ``T``,
        ``baseline_m``, ``method``, ``n_views`` (the ``pointloc calibrate --json`` output)."""
        d = self.rig.to_dict()
        d["left"].update({"rms_px": float(self.left.rms_px), "n_points": self.left.n_points})
        d["right"].update({"rms_px": float(self.right.rms_px), "n_points": self.right.n_points})
        d.update({"rms": float(self.rms_px), "method": self.method, "n_views": int(self.n_views)})
        d.update(self.extra)
        return d


def save_calibration(path: str | os.PathLike[str], calib: StereoCalibration) -> None:
    """Write a stereo calibration as a rig JSON file (atomically).

    The file is :func:`pointloc.camera.save_rig`'s format plus ``rms``, ``method``, ``n_views``
    and per-camera ``rms_px``; it loads back with :func:`pointloc.camera.load_rig`.
    """
    d = calib.to_dict()
    base = calib.rig.to_dict()
    extra = {k: v for k, v in d.items() if k not in base or k in ("left", "right")}
    save_rig(path, calib.rig, **extra)


# =============================================================================================
# DLT
# =============================================================================================
def hartley_normalization(points: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Similarity that moves points to their centroid and scales them to mean norm sqrt(dim).

    Parameters
    ----------
    points : array_like, shape (N, d)
        2D pixels (d = 2) or 3D points (d = 3).

    Returns
    -------
    T : ndarray, shape (d + 1, d + 1)
        Homogeneous normalising transform (``x_n = T x``).
    normalized : ndarray, shape (N, d)
        The transformed points.
    """
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] not in (2, 3):
        raise InputError(f"points must have shape (N, 2) or (N, 3), got {pts.shape}")
    d = pts.shape[1]
    c = pts.mean(axis=0)
    mean_dist = float(np.mean(np.linalg.norm(pts - c, axis=1)))
    if mean_dist < 1e-12:
        raise DegenerateError("all points coincide; cannot normalise them")
    s = np.sqrt(d) / mean_dist
    T = np.eye(d + 1)
    T[:d, :d] *= s
    T[:d, d] = -s * c
    return T, (pts - c) * s


def _check_correspondences(world: ArrayLike, pixels: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    X = as_points(world, 3, "world points")
    uv = as_points(pixels, 2, "pixels")
    if len(X) != len(uv):
        raise InputError(f"world points and pixels differ in number: {len(X)} vs {len(uv)}")
    if not (np.all(np.isfinite(X)) and np.all(np.isfinite(uv))):
        raise InputError("world points and pixels must be finite numbers")
    if len(X) < MIN_DLT_POINTS:
        raise InputError(f"the DLT needs at least {MIN_DLT_POINTS} points, got {len(X)}")
    return X, uv


def dlt_projection_matrix(world: ArrayLike, pixels: ArrayLike) -> NDArray[np.float64]:
    """Projection matrix from 3D-2D correspondences by the normalised DLT.

    Solves ``uv ~ P [X; 1]`` linearly (two equations per point, SVD null vector) after Hartley
    normalisation of both point sets, then undoes the normalisation.

    Parameters
    ----------
    world : array_like, shape (N, 3)
        Target points, metres; N >= 6 and not all on one plane.
    pixels : array_like, shape (N, 2)
        Their images (u, v), pixels, free of lens distortion for an exact result.

    Returns
    -------
    ndarray, shape (3, 4)
        ``P`` with ``||P[2, :3]|| = 1`` and ``det(P[:, :3]) > 0`` (so ``P = K [R | t]`` with the
        RQ factors of :func:`decompose_projection_matrix`).

    Raises
    ------
    InputError
        Too few points, shapes differ, non-finite values.
    DegenerateError
        The points are (nearly) coplanar or collinear, or the linear system has no unique
        solution.
    """
    X, uv = _check_correspondences(world, pixels)
    T3, Xn = hartley_normalization(X)
    T2, un = hartley_normalization(uv)
    sv = np.linalg.svd(Xn, compute_uv=False)
    if sv[-1] < 1e-6 * sv[0]:
        raise DegenerateError(
            "the 3D points are coplanar (or collinear): a DLT needs points on at least two planes"
        )
    n = len(X)
    Xh = np.column_stack([Xn, np.ones(n)])
    A = np.zeros((2 * n, 12))
    A[0::2, 0:4] = Xh
    A[0::2, 8:12] = -un[:, :1] * Xh
    A[1::2, 4:8] = Xh
    A[1::2, 8:12] = -un[:, 1:2] * Xh
    _, s, Vt = np.linalg.svd(A, full_matrices=False)
    if s[-2] < 1e-9 * s[0]:
        raise DegenerateError("the DLT system has no unique solution (degenerate point layout)")
    Pn = Vt[-1].reshape(3, 4)
    P = np.linalg.inv(T2) @ Pn @ T3
    P = P / np.linalg.norm(P[2, :3])
    if np.linalg.det(P[:, :3]) < 0:
        P = -P
    return P


def decompose_projection_matrix(
    P: ArrayLike,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Split ``P = lambda K [R | t]`` by an RQ decomposition.

    Parameters
    ----------
    P : array_like, shape (3, 4)
        A finite projection matrix (any non-zero scale and sign).

    Returns
    -------
    K : ndarray, shape (3, 3)
        Upper-triangular intrinsics with positive diagonal and ``K[2, 2] = 1`` (px; ``K[0, 1]``
        is the skew).
    R : ndarray, shape (3, 3)
        Rotation world-to-camera (det +1).
    t : ndarray, shape (3,)
        Translation world-to-camera (``p_cam = R X + t``), in the units of the world points.
    """
    from scipy.linalg import rq

    P = np.asarray(P, dtype=np.float64)
    if P.shape != (3, 4) or not np.all(np.isfinite(P)):
        raise InputError(f"P must be a finite (3, 4) matrix, got shape {P.shape}")
    M = P[:, :3]
    det = np.linalg.det(M)
    if abs(det) < 1e-300:
        raise DegenerateError("P[:, :3] is singular: not a finite camera")
    if det < 0:
        P = -P
        M = P[:, :3]
    K, R = rq(M)
    D = np.diag(np.sign(np.diag(K)))
    K = K @ D
    R = D @ R
    scale = K[2, 2]
    t = np.linalg.solve(K, P[:, 3])
    K = K / scale
    # orthonormalise R against rounding (it is orthonormal up to machine precision already)
    U, _, Vt = np.linalg.svd(R)
    R = U @ Vt
    return K, R, t


# =============================================================================================
# Non-linear refinement
# =============================================================================================
def _project(params: NDArray[np.float64], X: NDArray[np.float64], n_dist: int, skew: bool) -> NDArray[np.float64]:
    fx, fy, cx, cy = params[:4]
    i = 4
    s = 0.0
    if skew:
        s = params[i]
        i += 1
    rv, t = params[i:i + 3], params[i + 3:i + 6]
    i += 6
    R = rotation_from_rotvec(rv)
    pc = X @ R.T + t
    x = pc[:, 0] / pc[:, 2]
    y = pc[:, 1] / pc[:, 2]
    if n_dist:
        r2 = x * x + y * y
        k = params[i:i + n_dist]
        radial = 1 + k[0] * r2 + (k[1] * r2 * r2 if n_dist > 1 else 0.0)
        x, y = x * radial, y * radial
    return np.column_stack([fx * x + s * y + cx, fy * y + cy])


def reprojection_errors(
    camera: PinholeCamera, target2cam: Transform, world: ArrayLike, pixels: ArrayLike
) -> NDArray[np.float64]:
    """Residuals (N, 2) in pixels: ``camera.project(world, target2cam) - pixels``."""
    X = as_points(world, 3, "world points")
    uv = as_points(pixels, 2, "pixels")
    return camera.project(X, target2cam) - uv


def _rms(residuals: NDArray[np.float64]) -> float:
    return float(np.sqrt(np.mean(np.sum(residuals ** 2, axis=1)))) if len(residuals) else float("nan")


def refine_camera(
    world: ArrayLike,
    pixels: ArrayLike,
    K: ArrayLike,
    target2cam: Transform,
    image_size: tuple[int, int],
    distortion: str = "none",
    zero_skew: bool = True,
) -> tuple[PinholeCamera, Transform, NDArray[np.float64]]:
    """Minimise the reprojection error over intrinsics and pose (Levenberg-Marquardt).

    Parameters
    ----------
    world : array_like, shape (N, 3)
        Target points, metres.
    pixels : array_like, shape (N, 2)
        Measured pixels.
    K : array_like, shape (3, 3)
        Starting intrinsics (from the DLT), px.
    target2cam : Transform
        Starting pose.
    image_size : (int, int)
        (width, height) of the image, px.
    distortion : {"none", "k1", "k1k2"}
        Radial distortion terms to estimate (start at zero).
    zero_skew : bool
        Fix the skew ``K[0, 1]`` to zero (default; real sensors have square-grid pixels).
        Otherwise it is refined too.

    Returns
    -------
    camera : PinholeCamera
    target2cam : Transform
    residuals : ndarray, shape (N, 2)
        Final residuals, pixels.
    """
    from scipy.optimize import least_squares

    X, uv = _check_correspondences(world, pixels)
    n_dist = {"none": 0, "k1": 1, "k1k2": 2}.get(distortion)
    if n_dist is None:
        raise InputError(f"distortion must be 'none', 'k1' or 'k1k2', got {distortion!r}")
    K = np.asarray(K, dtype=np.float64)
    p0 = [K[0, 0], K[1, 1], K[0, 2], K[1, 2]]
    if not zero_skew:
        p0.append(K[0, 1])
    p0 += list(rotvec_from_rotation(target2cam.R)) + list(target2cam.t) + [0.0] * n_dist
    p0 = np.asarray(p0, dtype=np.float64)
    skew = not zero_skew

    def fun(p: NDArray[np.float64]) -> NDArray[np.float64]:
        return (_project(p, X, n_dist, skew) - uv).ravel()

    n_params = len(p0)
    method = "lm" if 2 * len(X) >= n_params else "trf"
    sol = least_squares(fun, p0, method=method, x_scale="jac", xtol=1e-12, ftol=1e-12, gtol=1e-12,
                        max_nfev=200 * n_params)
    p = sol.x
    i = 4 + (1 if skew else 0)
    Kr = np.array([[p[0], p[4] if skew else 0.0, p[2]], [0.0, p[1], p[3]], [0.0, 0.0, 1.0]])
    if Kr[0, 0] <= 0 or Kr[1, 1] <= 0:
        raise DegenerateError("the refinement diverged to a non-positive focal length")
    dist = np.zeros(5)
    dist[:n_dist] = p[i + 6:i + 6 + n_dist]
    pose = Transform(rotation_from_rotvec(p[i:i + 3]), p[i + 3:i + 6])
    cam = PinholeCamera(Kr, int(image_size[0]), int(image_size[1]), dist)
    res = _project(p, X, n_dist, skew) - uv
    return cam, pose, res


def _image_size(image_size: ArrayLike) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in np.asarray(image_size).reshape(2))
    except (TypeError, ValueError):
        raise InputError(f"image_size must be (width, height), got {image_size!r}") from None
    if w <= 0 or h <= 0:
        raise InputError(f"image_size must be positive, got {w}x{h}")
    return w, h


def calibrate_camera_dlt(
    world: ArrayLike,
    pixels: ArrayLike,
    image_size: tuple[int, int],
    refine: bool = True,
    distortion: str = "none",
) -> CameraCalibration:
    """Calibrate one camera from one view of a 3D target: DLT, RQ, then LM refinement.

    Parameters
    ----------
    world : array_like, shape (N, 3)
        Target points (N >= 6, on at least two planes), metres, in the target frame.
    pixels : array_like, shape (N, 2)
        Their images, pixels.
    image_size : (int, int)
        (width, height), pixels.
    refine : bool
        Run the non-linear refinement (zero skew); otherwise return the linear DLT result with
        its skew.
    distortion : {"none", "k1", "k1k2"}
        Radial terms the refinement estimates.

    Returns
    -------
    CameraCalibration
        With ``P``, ``K_dlt``, the camera, the pose ``target2cam`` and the residuals.
    """
    X, uv = _check_correspondences(world, pixels)
    size = _image_size(image_size)
    P = dlt_projection_matrix(X, uv)
    K, R, t = decompose_projection_matrix(P)
    pose = Transform(R, t)
    if np.median((X @ R.T + t)[:, 2]) <= 0:
        raise DegenerateError("the DLT solution puts the target behind the camera")
    if refine:
        cam, pose, res = refine_camera(X, uv, K, pose, size, distortion=distortion)
        method = "dlt+lm"
    else:
        cam = PinholeCamera(K, size[0], size[1])
        res = reprojection_errors(cam, pose, X, uv)
        method = "dlt"
    return CameraCalibration(cam, (pose,), _rms(res), res, method, P=P, K_dlt=K)


def _as_views(a: Any, dim: int, name: str) -> list[NDArray[np.float64]]:
    """One (N, dim) array, or a sequence of them (one per view), as a list of arrays."""
    if isinstance(a, np.ndarray) or (len(a) > 0 and np.ndim(a[0]) == 1):
        return [as_points(a, dim, name)]
    return [as_points(v, dim, f"{name}[{i}]") for i, v in enumerate(a)]


def _project_cam(K: NDArray[np.float64], dist: NDArray[np.float64], R: NDArray[np.float64],
                 t: NDArray[np.float64], X: NDArray[np.float64]) -> NDArray[np.float64]:
    pc = X @ R.T + t
    x = pc[:, 0] / pc[:, 2]
    y = pc[:, 1] / pc[:, 2]
    r2 = x * x + y * y
    radial = 1 + dist[0] * r2 + dist[1] * r2 * r2
    x, y = x * radial, y * radial
    return np.column_stack([K[0, 0] * x + K[0, 2], K[1, 1] * y + K[1, 2]])


def calibrate_stereo_dlt(
    world: Any,
    left_px: Any,
    right_px: Any,
    left_size: tuple[int, int],
    right_size: tuple[int, int] | None = None,
    refine: bool = True,
    distortion: str = "none",
    world_right: Any = None,
    fix_aspect_ratio: bool = False,
    fix_principal_point: bool = False,
) -> StereoCalibration:
    """Calibrate a stereo pair from one or more views of a 3D target seen by both cameras.

    Every camera and view is first solved linearly (:func:`dlt_projection_matrix` and
    :func:`decompose_projection_matrix`); the extrinsics follow from the two target poses,
    ``left2right = target2right o target2left^-1``. With ``refine``, one Levenberg-Marquardt
    adjustment then minimises the reprojection error of all points in both images over both
    cameras' intrinsics (zero skew, optional radial terms), one ``left2right`` shared by all
    views and one ``target2left`` per view. With a single view this is the same optimum as
    refining each camera alone.

    Parameters
    ----------
    world : array_like, shape (N, 3), or a sequence of such arrays (one per view)
        Target points seen in the left image, metres, in the target frame.
    left_px, right_px : array_like, shape (N, 2), or sequences (one per view)
        Pixels in the left and right images.
    left_size, right_size : (int, int)
        Image sizes (width, height); ``right_size`` defaults to ``left_size``.
    refine : bool
        Run the joint refinement (otherwise the linear DLT results, with skew).
    distortion : {"none", "k1", "k1k2"}
        Radial terms estimated by the refinement.
    world_right : like ``world``, optional
        Target points of ``right_px`` when the right image sees other points than the left
        (default: ``world``).
    fix_aspect_ratio : bool
        Refine one focal length per camera (``fx = fy``, square pixels; OpenCV's
        ``CALIB_FIX_ASPECT_RATIO`` with ratio 1).
    fix_principal_point : bool
        Keep the principal points at the image centres ``((w - 1) / 2, (h - 1) / 2)``
        (OpenCV's ``CALIB_FIX_PRINCIPAL_POINT``). A small target far from the camera leaves
        the principal point, the focal length and the target's distance strongly coupled;
        fixing the centre (off by a few pixels on real webcams) trades a small bias for a much
        smaller spread.

    Returns
    -------
    StereoCalibration
        ``rig`` holds the cameras and ``left2right``; ``left.extrinsics`` / ``right.extrinsics``
        the per-view target poses; ``extra["target2left"]`` the first view's pose (``R``, ``t``).
    """
    Xl = _as_views(world, 3, "world")
    ul = _as_views(left_px, 2, "left_px")
    Xr = Xl if world_right is None else _as_views(world_right, 3, "world_right")
    ur = _as_views(right_px, 2, "right_px")
    if not len(Xl) == len(ul) == len(Xr) == len(ur):
        raise InputError(f"views differ in number: world {len(Xl)}, left_px {len(ul)}, "
                         f"world_right {len(Xr)}, right_px {len(ur)}")
    n_dist = {"none": 0, "k1": 1, "k1k2": 2}.get(distortion)
    if n_dist is None:
        raise InputError(f"distortion must be 'none', 'k1' or 'k1k2', got {distortion!r}")
    size_l = _image_size(left_size)
    size_r = size_l if right_size is None else _image_size(right_size)
    lin_l = [calibrate_camera_dlt(X, u, size_l, refine=False) for X, u in zip(Xl, ul)]
    lin_r = [calibrate_camera_dlt(X, u, size_r, refine=False) for X, u in zip(Xr, ur)]
    if not refine:
        return _stereo_linear(lin_l, lin_r)
    return _refine_stereo(Xl, ul, Xr, ur, lin_l, lin_r, size_l, size_r, n_dist,
                          fix_aspect_ratio, fix_principal_point)


def _stereo_linear(lin_l: list[CameraCalibration], lin_r: list[CameraCalibration]) -> StereoCalibration:
    """The linear (DLT, with skew) stereo result of per-view camera calibrations."""
    views = tuple(range(len(lin_l)))
    cals = []
    for lin in (lin_l, lin_r):
        res = np.vstack([c.residuals_px for c in lin])
        cals.append(CameraCalibration(lin[0].camera, tuple(c.target2cam for c in lin), _rms(res),
                                      res, "dlt", P=lin[0].P, K_dlt=lin[0].K_dlt, views=views))
    lc, rc = cals
    rig = StereoRig(lc.camera, rc.camera, lin_r[0].target2cam @ lin_l[0].target2cam.inverse())
    res = np.vstack([lc.residuals_px, rc.residuals_px])
    return StereoCalibration(rig, _rms(res), lc, rc, "dlt", len(lin_l),
                             extra={"target2left": lc.target2cam.to_dict()})


@dataclass(frozen=True)
class _Intrinsics:
    """Packing of one camera's refined intrinsics: focal length(s), principal point unless
    fixed at the image centre ``pp``, ``n_dist`` radial terms."""

    pp: tuple[float, float]
    n_dist: int
    fix_aspect_ratio: bool
    fix_principal_point: bool

    @property
    def size(self) -> int:
        return (1 if self.fix_aspect_ratio else 2) + (0 if self.fix_principal_point else 2) + self.n_dist

    def initial(self, cals: list[CameraCalibration]) -> list[float]:
        """Start values: the median of the views' linear intrinsics, no distortion."""
        K = np.median(np.stack([c.K_dlt for c in cals]), axis=0)
        f = [0.5 * (K[0, 0] + K[1, 1])] if self.fix_aspect_ratio else [K[0, 0], K[1, 1]]
        return f + ([] if self.fix_principal_point else [K[0, 2], K[1, 2]]) + [0.0] * self.n_dist

    def unpack(self, q: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``K`` (3, 3) and the five OpenCV distortion terms (5,) of a parameter slice."""
        i = 1 if self.fix_aspect_ratio else 2
        fx, fy = (q[0], q[0]) if self.fix_aspect_ratio else (q[0], q[1])
        cx, cy = self.pp if self.fix_principal_point else (q[i], q[i + 1])
        i += 0 if self.fix_principal_point else 2
        dist = np.zeros(5)
        dist[:self.n_dist] = q[i:i + self.n_dist]
        return np.array([[fx, 0.0, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]]), dist


def _refine_stereo(
    Xl: list[NDArray[np.float64]], ul: list[NDArray[np.float64]],
    Xr: list[NDArray[np.float64]], ur: list[NDArray[np.float64]],
    lin_l: list[CameraCalibration], lin_r: list[CameraCalibration],
    size_l: tuple[int, int], size_r: tuple[int, int], n_dist: int,
    fix_aspect_ratio: bool, fix_principal_point: bool,
) -> StereoCalibration:
    """Joint Levenberg-Marquardt refinement of both cameras, one ``left2right`` and one
    ``target2left`` per view, from the linear per-view results (see :func:`calibrate_stereo_dlt`)."""
    from scipy.optimize import least_squares

    il = _Intrinsics(((size_l[0] - 1) / 2, (size_l[1] - 1) / 2), n_dist, fix_aspect_ratio, fix_principal_point)
    ir = _Intrinsics(((size_r[0] - 1) / 2, (size_r[1] - 1) / 2), n_dist, fix_aspect_ratio, fix_principal_point)
    ni = il.size
    l2r0 = lin_r[0].target2cam @ lin_l[0].target2cam.inverse()
    p0 = il.initial(lin_l) + ir.initial(lin_r) + list(rotvec_from_rotation(l2r0.R)) + list(l2r0.t)
    for c in lin_l:
        p0 += list(rotvec_from_rotation(c.target2cam.R)) + list(c.target2cam.t)
    p0 = np.asarray(p0, dtype=np.float64)
    nv = len(Xl)

    def unpack(p: NDArray[np.float64]) -> tuple[Any, ...]:
        Kl, dl = il.unpack(p[:ni])
        Kr, dr = ir.unpack(p[ni:2 * ni])
        o = 2 * ni
        Rlr, tlr = rotation_from_rotvec(p[o:o + 3]), p[o + 3:o + 6]
        poses = [(rotation_from_rotvec(p[o + 6 + 6 * v:o + 9 + 6 * v]), p[o + 9 + 6 * v:o + 12 + 6 * v])
                 for v in range(nv)]
        return Kl, dl, Kr, dr, Rlr, tlr, poses

    def residuals(p: NDArray[np.float64]) -> tuple[list[NDArray[np.float64]], list[NDArray[np.float64]]]:
        Kl, dl, Kr, dr, Rlr, tlr, poses = unpack(p)
        rl, rr = [], []
        for v, (R, t) in enumerate(poses):
            rl.append(_project_cam(Kl, dl, R, t, Xl[v]) - ul[v])
            rr.append(_project_cam(Kr, dr, Rlr @ R, Rlr @ t + tlr, Xr[v]) - ur[v])
        return rl, rr

    def fun(p: NDArray[np.float64]) -> NDArray[np.float64]:
        rl, rr = residuals(p)
        return np.concatenate([a.ravel() for a in rl + rr])

    sol = least_squares(fun, p0, method="lm", x_scale="jac", xtol=1e-12, ftol=1e-12, gtol=1e-12,
                        max_nfev=200 * len(p0))
    Kl, dl, Kr, dr, Rlr, tlr, poses = unpack(sol.x)
    if min(Kl[0, 0], Kl[1, 1], Kr[0, 0], Kr[1, 1]) <= 0:
        raise DegenerateError("the stereo refinement diverged to a non-positive focal length")
    rl, rr = residuals(sol.x)
    l2r = Transform(Rlr, tlr)
    t2l = tuple(Transform(R, t) for R, t in poses)
    t2r = tuple(l2r @ p for p in t2l)
    cl = PinholeCamera(Kl, size_l[0], size_l[1], dl)
    cr = PinholeCamera(Kr, size_r[0], size_r[1], dr)
    views = tuple(range(nv))
    lc = CameraCalibration(cl, t2l, _rms(np.vstack(rl)), np.vstack(rl), "dlt+lm",
                           P=lin_l[0].P, K_dlt=lin_l[0].K_dlt, views=views)
    rc = CameraCalibration(cr, t2r, _rms(np.vstack(rr)), np.vstack(rr), "dlt+lm",
                           P=lin_r[0].P, K_dlt=lin_r[0].K_dlt, views=views)
    rig = StereoRig(cl, cr, l2r)
    return StereoCalibration(rig, _rms(np.vstack(rl + rr)), lc, rc, "dlt+lm", nv,
                             extra={"target2left": t2l[0].to_dict()})


# =============================================================================================
# Hand-picked points file
# =============================================================================================
def read_points_file(path: str | os.PathLike[str]) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Read hand-picked stereo correspondences.

    Format: one point per line, ``X Y Z u_left v_left u_right v_right`` (metres in the target
    frame, pixels), whitespace or comma separated; ``#`` starts a comment; blank lines are
    skipped.

    Returns
    -------
    world : ndarray, shape (N, 3)
    left_px, right_px : ndarray, shape (N, 2)

    Raises
    ------
    DataFileError
        Missing or unreadable file, a line without exactly 7 numbers, or no points at all.
    """
    from .io import read_number_rows

    a = read_number_rows(path, 7, "X Y Z u_left v_left u_right v_right", "points")
    return a[:, :3], a[:, 3:5], a[:, 5:7]


def write_points_file(
    path: str | os.PathLike[str],
    world: ArrayLike,
    left_px: ArrayLike,
    right_px: ArrayLike,
    comment: str | None = None,
) -> None:
    """Write correspondences in the format :func:`read_points_file` reads (atomically)."""
    from .camera import atomic_write_text

    X = as_points(world, 3, "world points")
    ul = as_points(left_px, 2, "left_px")
    ur = as_points(right_px, 2, "right_px")
    if not len(X) == len(ul) == len(ur):
        raise InputError(f"world, left_px and right_px differ in length: {len(X)}, {len(ul)}, {len(ur)}")
    lines = []
    if comment:
        lines += [f"# {c}" for c in comment.splitlines()]
    lines.append("# X Y Z (m)  u_left v_left (px)  u_right v_right (px)")
    for x, a, b in zip(X, ul, ur):
        lines.append(f"{x[0]:.6f} {x[1]:.6f} {x[2]:.6f}  {a[0]:.3f} {a[1]:.3f}  {b[0]:.3f} {b[1]:.3f}")
    atomic_write_text(path, "\n".join(lines) + "\n")

