"""Stereo calibration (chapter 1 of the pointing report).

Two ways to find the intrinsics ``K`` (and lens distortion) of each camera of a stereo pair and
the rigid transform ``left2right`` between them:

1. **DLT on a 3D target** (what the report did, with a Rubik's cube whose sticker corners have
   known coordinates): from at least six 3D-2D correspondences on non-coplanar points, the
   direct linear transform with Hartley normalisation gives the 3x4 projection matrix ``P``;
   an RQ decomposition splits it into ``K``, ``R`` and ``t``; a Levenberg-Marquardt refinement
   then minimises the reprojection error (zero skew, optionally radial distortion ``k1, k2``).
   Calibrating both cameras against the same target gives ``world2left`` and ``world2right``,
   hence ``left2right = world2right o world2left^-1`` and the baseline.
   :func:`detect_cube_corners` finds the sticker corners of the cube automatically in the
   studio's ``cube-stereo`` images (colour segmentation, quads, sub-pixel line fits, ordering
   by the cube's grid); :func:`read_points_file` reads hand-picked points for real photos.
2. **Zhang's chessboard method through OpenCV**, for comparison (:func:`calibrate_chessboard`,
   :func:`calibrate_chessboard_stereo`): several views of a planar board, ``cv2.calibrateCamera``
   per camera, then ``cv2.stereoCalibrate`` with ``CALIB_FIX_INTRINSIC``.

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
from collections.abc import Sequence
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
    "chessboard_object_points",
    "find_chessboard_corners",
    "calibrate_chessboard",
    "calibrate_chessboard_stereo",
    "save_calibration",
    "MIN_DLT_POINTS",
    "CUBE_FACES",
    "DEFAULT_CUBE_COLORS",
    "CubeTarget",
    "CubeDetection",
    "find_sticker_quads",
    "detect_cube_corners",
    "calibrate_cube",
    "calibrate_cube_images",
]

#: The DLT has 11 degrees of freedom and each point gives two equations.
MIN_DLT_POINTS = 6

#: Gaussian smoothing (px) of the linearised brightness before sticker edges are located.
EDGE_SIGMA = 0.5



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
    from scipy.optimize import least_squares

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
    l2r_views = [r.target2cam @ l.target2cam.inverse() for l, r in zip(lin_l, lin_r)]
    if not refine:
        lc = CameraCalibration(lin_l[0].camera, tuple(c.target2cam for c in lin_l),
                               _rms(np.vstack([c.residuals_px for c in lin_l])),
                               np.vstack([c.residuals_px for c in lin_l]), "dlt",
                               P=lin_l[0].P, K_dlt=lin_l[0].K_dlt, views=tuple(range(len(Xl))))
        rc = CameraCalibration(lin_r[0].camera, tuple(c.target2cam for c in lin_r),
                               _rms(np.vstack([c.residuals_px for c in lin_r])),
                               np.vstack([c.residuals_px for c in lin_r]), "dlt",
                               P=lin_r[0].P, K_dlt=lin_r[0].K_dlt, views=tuple(range(len(Xl))))
        rig = StereoRig(lc.camera, rc.camera, l2r_views[0])
        res = np.vstack([lc.residuals_px, rc.residuals_px])
        return StereoCalibration(rig, _rms(res), lc, rc, "dlt", len(Xl),
                                 extra={"target2left": lc.target2cam.to_dict()})

    pp_l = ((size_l[0] - 1) / 2, (size_l[1] - 1) / 2)
    pp_r = ((size_r[0] - 1) / 2, (size_r[1] - 1) / 2)

    def intr0(cals: list[CameraCalibration]) -> list[float]:
        K = np.median(np.stack([c.K_dlt for c in cals]), axis=0)
        f = [0.5 * (K[0, 0] + K[1, 1])] if fix_aspect_ratio else [K[0, 0], K[1, 1]]
        return f + ([] if fix_principal_point else [K[0, 2], K[1, 2]]) + [0.0] * n_dist

    def intr(q: NDArray[np.float64], pp: tuple[float, float]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        i = 1 if fix_aspect_ratio else 2
        fx, fy = (q[0], q[0]) if fix_aspect_ratio else (q[0], q[1])
        cx, cy = pp if fix_principal_point else (q[i], q[i + 1])
        i += 0 if fix_principal_point else 2
        dist = np.zeros(5)
        dist[:n_dist] = q[i:i + n_dist]
        return np.array([[fx, 0.0, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]]), dist

    ni = (1 if fix_aspect_ratio else 2) + (0 if fix_principal_point else 2) + n_dist
    p0 = intr0(lin_l) + intr0(lin_r) + list(rotvec_from_rotation(l2r_views[0].R)) + list(l2r_views[0].t)
    for c in lin_l:
        p0 += list(rotvec_from_rotation(c.target2cam.R)) + list(c.target2cam.t)
    p0 = np.asarray(p0, dtype=np.float64)
    nv = len(Xl)

    def unpack(p: NDArray[np.float64]) -> tuple[Any, ...]:
        Kl, dl = intr(p[:ni], pp_l)
        Kr, dr = intr(p[ni:2 * ni], pp_r)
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


# =============================================================================================
# Zhang's chessboard calibration (OpenCV)
# =============================================================================================
def _parse_pattern(pattern: Sequence[int] | str) -> tuple[int, int]:
    if isinstance(pattern, str):
        try:
            cols, rows = (int(v) for v in pattern.lower().split("x"))
        except ValueError:
            raise InputError(f"pattern must look like 9x6 (inner corners), got {pattern!r}") from None
    else:
        try:
            cols, rows = (int(v) for v in pattern)
        except (TypeError, ValueError):
            raise InputError(f"pattern must be (columns, rows) of inner corners, got {pattern!r}") from None
    if cols < 2 or rows < 2:
        raise InputError(f"pattern needs at least 2x2 inner corners, got {cols}x{rows}")
    return cols, rows


def chessboard_object_points(pattern: Sequence[int] | str, square_m: float) -> NDArray[np.float64]:
    """Inner-corner coordinates of a chessboard (N, 3) in its own frame (z = 0), metres.

    Order matches ``cv2.findChessboardCorners``: row by row, ``x = col * square``,
    ``y = row * square``.
    """
    cols, rows = _parse_pattern(pattern)
    if not square_m > 0:
        raise InputError(f"square size must be positive, got {square_m}")
    g = np.mgrid[0:cols, 0:rows].T.reshape(-1, 2).astype(np.float64)
    return np.column_stack([g * float(square_m), np.zeros(len(g))])


def _as_gray(image: Any, name: str = "image") -> NDArray[np.uint8]:
    import cv2

    if isinstance(image, (str, os.PathLike)):
        from .io import read_image

        return read_image(image, mode="gray")
    img = np.asarray(image)
    if img.ndim == 3 and img.shape[2] == 3:
        img = cv2.cvtColor(np.ascontiguousarray(img), cv2.COLOR_RGB2GRAY)
    elif img.ndim == 3 and img.shape[2] == 4:
        img = cv2.cvtColor(np.ascontiguousarray(img), cv2.COLOR_RGBA2GRAY)
    if img.ndim != 2 or img.size == 0:
        raise InputError(f"{name} must be an (H, W) or (H, W, 3) image, got shape {np.shape(image)}")
    if img.dtype != np.uint8:
        img = np.clip(img, 0, 255).astype(np.uint8)
    return img


def find_chessboard_corners(
    image: Any, pattern: Sequence[int] | str = (9, 6), refine: bool = True
) -> NDArray[np.float64] | None:
    """Inner corners of a chessboard in an image, or None when the board is not found.

    Parameters
    ----------
    image : ndarray (H, W) or (H, W, 3) RGB uint8, or a path
    pattern : (int, int) or "9x6"
        Inner corners per row and per column.
    refine : bool
        Sub-pixel refinement with ``cv2.cornerSubPix`` (half window half the smallest corner
        spacing, at most 11 px, so that it never reaches a neighbouring corner).

    Returns
    -------
    ndarray, shape (cols * rows, 2) or None
        Corners (u, v) in ``findChessboardCorners`` order, pixels.
    """
    import cv2

    cols, rows = _parse_pattern(pattern)
    gray = _as_gray(image)
    flags = cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE
    ok, corners = cv2.findChessboardCorners(gray, (cols, rows), flags=flags)
    if not ok or corners is None:
        return None
    if refine:
        # the search window must not reach the neighbouring corners of a small board: half
        # size half the smallest corner spacing, at most 11 px (OpenCV's sample value)
        g = corners.reshape(rows, cols, 2).astype(np.float64)
        spacing = min(float(np.min(np.linalg.norm(np.diff(g, axis=1), axis=2))),
                      float(np.min(np.linalg.norm(np.diff(g, axis=0), axis=2))))
        half = int(np.clip(np.floor(0.5 * spacing), 2, 11))
        crit = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 30, 0.01)
        corners = cv2.cornerSubPix(gray, corners, (half, half), (-1, -1), crit)
    return corners.reshape(-1, 2).astype(np.float64)


def _detect_all(images: Sequence[Any], pattern: tuple[int, int], side: str) -> tuple[list[NDArray[np.float64] | None], tuple[int, int]]:
    if len(images) == 0:
        raise InputError(f"no {side} images given")
    found: list[NDArray[np.float64] | None] = []
    size: tuple[int, int] | None = None
    for i, im in enumerate(images):
        gray = _as_gray(im, f"{side} image {i}")
        s = (gray.shape[1], gray.shape[0])
        if size is None:
            size = s
        elif s != size:
            name = im if isinstance(im, (str, os.PathLike)) else f"{side} image {i}"
            raise InputError(f"mismatched image sizes: {name} is {s[0]}x{s[1]}, "
                             f"the first {side} image is {size[0]}x{size[1]}")
        found.append(find_chessboard_corners(gray, pattern))
    assert size is not None
    return found, size


def _zhang_mono(
    obj: NDArray[np.float64], corners: list[NDArray[np.float64]], views: list[int],
    size: tuple[int, int], fix_aspect_ratio: bool,
) -> CameraCalibration:
    import cv2

    op = [obj.astype(np.float32)] * len(corners)
    ip = [c.astype(np.float32).reshape(-1, 1, 2) for c in corners]
    flags = cv2.CALIB_FIX_ASPECT_RATIO if fix_aspect_ratio else 0
    K0 = np.eye(3) if fix_aspect_ratio else None
    rms, K, dist, rvecs, tvecs = cv2.calibrateCamera(op, ip, size, K0, None, flags=flags)
    cam = PinholeCamera(K, size[0], size[1], dist.ravel()[:5])
    poses = tuple(Transform(rotation_from_rotvec(np.ravel(r)), np.ravel(t)) for r, t in zip(rvecs, tvecs))
    res = np.vstack([reprojection_errors(cam, p, obj, c) for p, c in zip(poses, corners)])
    return CameraCalibration(cam, poses, float(rms), res, "zhang", views=tuple(views))


def calibrate_chessboard(
    images: Sequence[Any],
    pattern: Sequence[int] | str = (9, 6),
    square_m: float = 0.025,
    fix_aspect_ratio: bool = False,
    min_views: int = 3,
) -> CameraCalibration:
    """Zhang calibration of one camera from chessboard views (``cv2.calibrateCamera``).

    Parameters
    ----------
    images : sequence of ndarray or paths
        Views of the board (same size); views where the board is not found are skipped.
    pattern : (int, int) or "9x6"
        Inner corners (columns, rows).
    square_m : float
        Square side, metres.
    fix_aspect_ratio : bool
        ``CALIB_FIX_ASPECT_RATIO`` with fx = fy (the setting of OpenCV's published
        ``left_intrinsics.yml``).
    min_views : int
        Fewest views with a detected board.

    Returns
    -------
    CameraCalibration
        ``method = "zhang"``, five distortion terms, one pose per used view (``views`` gives
        their indices in ``images``).

    Raises
    ------
    InputError
        No images, mismatched image sizes, bad pattern.
    DegenerateError
        The board was found in fewer than ``min_views`` images (e.g. a wrong pattern size).
    """
    pat = _parse_pattern(pattern)
    obj = chessboard_object_points(pat, square_m)
    found, size = _detect_all(images, pat, "")
    views = [i for i, c in enumerate(found) if c is not None]
    if len(views) < min_views:
        raise DegenerateError(f"chessboard {pat[0]}x{pat[1]} found in {len(views)} of {len(images)} "
                              f"images; need at least {min_views} (check --pattern)")
    return _zhang_mono(obj, [found[i] for i in views], views, size, fix_aspect_ratio)


def calibrate_chessboard_stereo(
    left_images: Sequence[Any],
    right_images: Sequence[Any],
    pattern: Sequence[int] | str = (9, 6),
    square_m: float = 0.025,
    fix_aspect_ratio: bool = False,
    min_views: int = 3,
) -> StereoCalibration:
    """Zhang stereo calibration: each camera alone, then ``cv2.stereoCalibrate`` with
    ``CALIB_FIX_INTRINSIC`` on the pairs where both images show the board.

    Parameters
    ----------
    left_images, right_images : sequences of ndarray or paths
        Paired views (same length, same order; all images the same size).
    pattern, square_m, fix_aspect_ratio, min_views
        As in :func:`calibrate_chessboard`.

    Returns
    -------
    StereoCalibration
        ``rms_px`` is ``stereoCalibrate``'s RMS over both images of the used pairs; each
        camera's intrinsics come from all of its own views with a detected board.
    """
    import cv2

    if len(left_images) != len(right_images):
        raise InputError(f"left and right image lists differ in length: {len(left_images)} vs "
                         f"{len(right_images)}")
    pat = _parse_pattern(pattern)
    obj = chessboard_object_points(pat, square_m)
    fl, size_l = _detect_all(left_images, pat, "left")
    fr, size_r = _detect_all(right_images, pat, "right")
    if size_l != size_r:
        raise InputError(f"mismatched image sizes: left images are {size_l[0]}x{size_l[1]}, "
                         f"right images {size_r[0]}x{size_r[1]}")
    cals = []
    for side, found in (("left", fl), ("right", fr)):
        views = [i for i, c in enumerate(found) if c is not None]
        if len(views) < min_views:
            raise DegenerateError(f"chessboard {pat[0]}x{pat[1]} found in {len(views)} of "
                                  f"{len(found)} {side} images; need at least {min_views} "
                                  f"(check --pattern)")
        cals.append(_zhang_mono(obj, [found[i] for i in views], views, size_l, fix_aspect_ratio))
    lc, rc = cals
    pairs = [i for i in range(len(fl)) if fl[i] is not None and fr[i] is not None]
    if len(pairs) < 1:
        raise DegenerateError("no image pair shows the chessboard in both images")
    op = [obj.astype(np.float32)] * len(pairs)
    ipl = [fl[i].astype(np.float32).reshape(-1, 1, 2) for i in pairs]
    ipr = [fr[i].astype(np.float32).reshape(-1, 1, 2) for i in pairs]
    crit = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 100, 1e-6)
    out = cv2.stereoCalibrate(op, ipl, ipr, lc.camera.K, lc.camera.dist, rc.camera.K, rc.camera.dist,
                              size_l, flags=cv2.CALIB_FIX_INTRINSIC, criteria=crit)
    rms, R, T = out[0], out[5], out[6]
    rig = StereoRig(lc.camera, rc.camera, Transform(R, np.ravel(T)))
    return StereoCalibration(rig, float(rms), lc, rc, "zhang", len(pairs),
                             extra={"pairs": pairs})


# =============================================================================================
# The Rubik's cube target
# =============================================================================================
#: Face letters of a cube (Singmaster notation) in the order :meth:`CubeTarget.points` lists
#: them: ``U`` top (-y, the cube frame is y down like the studio), ``D`` bottom (+y), ``F``
#: front (-z), ``B`` back (+z), ``R`` right (+x), ``L`` left (-x).
CUBE_FACES: tuple[str, ...] = ("U", "D", "F", "B", "R", "L")

_FACE_NORMALS: dict[str, tuple[float, float, float]] = {
    "U": (0.0, -1.0, 0.0), "D": (0.0, 1.0, 0.0), "F": (0.0, 0.0, -1.0),
    "B": (0.0, 0.0, 1.0), "R": (1.0, 0.0, 0.0), "L": (-1.0, 0.0, 0.0),
}

#: Centre-sticker colours (sRGB 0..1, as a camera with gamma 2.2 records them) of the standard
#: colour scheme, by face: U white, D yellow, F green, B blue, R red, L orange. These are the
#: studio cube's sticker albedos gamma-encoded; a real cube's colours are close.
DEFAULT_CUBE_COLORS: dict[str, tuple[float, float, float]] = {
    "U": (0.91, 0.91, 0.90),  # white
    "D": (0.93, 0.85, 0.20),  # yellow
    "F": (0.17, 0.67, 0.32),  # green
    "B": (0.12, 0.33, 0.73),  # blue
    "R": (0.76, 0.17, 0.20),  # red
    "L": (0.95, 0.53, 0.17),  # orange
}

_OPPOSITE = {"U": "D", "D": "U", "F": "B", "B": "F", "R": "L", "L": "R"}


def _face_axes(face: str) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Outward normal, "right" and "down" unit vectors (3,) of a face seen from outside."""
    if face not in _FACE_NORMALS:
        raise InputError(f"cube face must be one of {', '.join(CUBE_FACES)}, got {face!r}")
    n = np.asarray(_FACE_NORMALS[face], dtype=np.float64)
    if face == "U":
        down = np.array([0.0, 0.0, -1.0])  # toward F
    elif face == "D":
        down = np.array([0.0, 0.0, 1.0])  # toward B
    else:
        down = np.array([0.0, 1.0, 0.0])
    right = np.cross(down, -n)  # as a camera looking at the face: x = y cross z, z = -n
    return n, right, down


@dataclass(frozen=True)
class CubeTarget:
    """Geometry and colours of a Rubik's cube used as a 3D calibration target.

    Cube frame: origin at the cube's centre, axes along its edges, y down (the studio's
    convention), so the top face ``U`` is at y = -edge/2. Each face carries ``n x n`` square
    stickers of side ``sticker_m`` on a grid of pitch ``edge_m / n``, numbered row-major as seen
    from outside the face (rows downward, columns to the right; for ``U`` "down" points toward
    ``F``, for ``D`` toward ``B``); each sticker's corners run top-left, top-right,
    bottom-right, bottom-left as seen from outside (clockwise on screen in any image). This
    is the order of the studio's ``cube`` truth (``world_points_m``).

    Parameters
    ----------
    edge_m : float
        Cube edge, metres (57 mm for a standard 3x3 cube).
    n : int
        Stickers per row.
    sticker_m : float
        Side of a sticker, metres (16.5 mm on a standard cube with 19 mm pitch).
    lift_m : float
        Height of the sticker surface above the cube's faces, metres.
    colors : dict, optional
        Face letter -> sRGB colour (0..1) of its centre sticker; default
        :data:`DEFAULT_CUBE_COLORS`. Only the centres are used, so scrambled cubes work.
    """

    edge_m: float = 0.057
    n: int = 3
    sticker_m: float = 0.0165
    lift_m: float = 0.0003
    colors: dict[str, tuple[float, float, float]] | None = None

    def __post_init__(self) -> None:
        if not self.edge_m > 0 or int(self.n) < 2:
            raise InputError(f"cube needs edge_m > 0 and n >= 2, got {self.edge_m}, {self.n}")
        if not 0 < float(self.sticker_m) < self.pitch_m:
            raise InputError(f"sticker_m must be in (0, pitch = {self.pitch_m:.4f}) m, got {self.sticker_m}")
        cols = dict(DEFAULT_CUBE_COLORS if self.colors is None else self.colors)
        if set(cols) != set(CUBE_FACES):
            raise InputError(f"cube colors must name the six faces {', '.join(CUBE_FACES)}")
        object.__setattr__(self, "colors", cols)

    @classmethod
    def from_edge(cls, edge_m: float, n: int = 3) -> "CubeTarget":
        """A cube of edge ``edge_m`` with the proportions of a standard cube (sticker 87 % of
        the pitch)."""
        return cls(edge_m=edge_m, n=n, sticker_m=0.0165 / 0.019 * edge_m / n,
                   lift_m=0.0003 * edge_m / 0.057)

    @property
    def pitch_m(self) -> float:
        """Distance between neighbouring sticker centres, metres."""
        return float(self.edge_m) / int(self.n)

    def sticker_corners(self, face: str, row: int, col: int) -> NDArray[np.float64]:
        """Corners (4, 3) of sticker (``row``, ``col``) of ``face``, cube frame, metres."""
        nrm, right, down = _face_axes(face)
        k = (int(self.n) - 1) / 2
        c = nrm * (self.edge_m / 2 + self.lift_m) + ((col - k) * right + (row - k) * down) * self.pitch_m
        h = float(self.sticker_m) / 2
        return np.stack([c - h * right - h * down, c + h * right - h * down,
                         c + h * right + h * down, c - h * right + h * down])

    def points(self, faces: Sequence[str] = CUBE_FACES) -> NDArray[np.float64]:
        """Sticker corners (len(faces) n^2 4, 3): face, row, column, corner order, metres."""
        return np.concatenate([self.sticker_corners(f, r, c) for f in faces
                               for r in range(self.n) for c in range(self.n)])

    def point_index(self, face: str, row: int, col: int, corner: int) -> int:
        """Index into :meth:`points` (all six faces) of a sticker corner."""
        n = int(self.n)
        return ((CUBE_FACES.index(face) * n + row) * n + col) * 4 + corner


@dataclass(frozen=True)
class CubeDetection:
    """Sticker corners of a cube found in one image.

    Attributes
    ----------
    pixels : ndarray, shape (M, 2)
        Corner positions (u, v), pixels.
    world : ndarray, shape (M, 3)
        The matching corners in the cube frame, metres.
    labels : list of (str, int, int, int)
        ``(face, row, column, corner)`` of each point (see :class:`CubeTarget`).
    indices : ndarray of int, shape (M,)
        Indices into :meth:`CubeTarget.points`.
    quads : ndarray, shape (Q, 4, 2)
        Every sticker quad found (matched or not), pixels.
    faces : dict
        Face name -> number of stickers matched on it.
    rms_px : float
        RMS reprojection error of the linear DLT that validated the matching, pixels.
    """

    pixels: NDArray[np.float64]
    world: NDArray[np.float64]
    labels: list[tuple[str, int, int, int]]
    indices: NDArray[np.int64]
    quads: NDArray[np.float64]
    faces: dict[str, int]
    rms_px: float


def _signed_area(q: NDArray[np.float64]) -> float:
    x, y = q[:, 0], q[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def _fit_quad_subpixel(linear: NDArray[np.float64], corners0: NDArray[np.float64], dark: float,
                       reach_px: float = 3.0) -> NDArray[np.float64] | None:
    """Refine a coarse sticker quad (4, 2): sub-pixel edge points per side, lines, intersections.

    ``linear`` is the brightness in linear units. Across each side, profiles are sampled
    (``+-reach_px``) at points spread over its middle 70 %; the edge is where the profile,
    going outward, crosses half-way between the sticker's own level (median of the inner part
    of the profiles) and ``dark``, the level of the black plastic. For a symmetric blur the
    half-level crossing of a step is the step itself, and it stays there for the narrow dark
    gaps between stickers (unlike the steepest-gradient point, which blur pulls inward). A line
    is fitted to each side's edge points (least squares, one pass of outlier rejection); the
    corners are the intersections of adjacent lines. Returns None when a side has too few edge
    points.
    """
    from scipy.ndimage import map_coordinates

    c0 = np.asarray(corners0, dtype=np.float64)
    centre = c0.mean(axis=0)
    steps = np.arange(-reach_px, reach_px + 1e-9, 0.125)
    inner = steps <= -1.5
    lines = []
    for k in range(4):
        a, b = c0[k], c0[(k + 1) % 4]
        ab = b - a
        L = float(np.linalg.norm(ab))
        if L < 4:
            return None
        d = ab / L
        nrm = np.array([-d[1], d[0]])
        if (0.5 * (a + b) - centre) @ nrm < 0:
            nrm = -nrm
        ts = np.linspace(0.15, 0.85, max(6, int(L * 0.7)))
        base = a[None, :] + ts[:, None] * ab[None, :]
        pts = base[:, None, :] + steps[None, :, None] * nrm[None, None, :]  # (T, S, 2)
        prof = map_coordinates(linear, [pts[..., 1].ravel(), pts[..., 0].ravel()], order=1,
                               mode="nearest").reshape(pts.shape[:2])
        bright = float(np.median(prof[:, inner]))
        if bright - dark < 0.05 * max(bright, 1e-9) or bright <= dark:
            return None
        level = 0.5 * (bright + dark)
        edge_pts = []
        for i in range(len(ts)):
            below = np.flatnonzero((prof[i] < level) & ~inner)
            if len(below) == 0:
                continue
            j = int(below[0])
            if j == 0 or prof[i, j - 1] < level:
                continue
            f = (prof[i, j - 1] - level) / (prof[i, j - 1] - prof[i, j])
            edge_pts.append(base[i] + (steps[j - 1] + f * (steps[j] - steps[j - 1])) * nrm)
        if len(edge_pts) < 4:
            # a gap so narrow that blur keeps it above half the sticker's level: fall back to
            # the steepest descent of each profile (parabolic peak of the derivative)
            der = np.diff(prof, axis=1)
            edge_pts = []
            for i in range(len(ts)):
                j = int(np.argmin(der[i]))
                if der[i, j] >= 0 or j == 0 or j == der.shape[1] - 1:
                    continue
                y0, y1, y2 = der[i, j - 1], der[i, j], der[i, j + 1]
                den = y0 - 2 * y1 + y2
                off = float(np.clip(0.5 * (y0 - y2) / den, -0.5, 0.5)) if abs(den) > 1e-12 else 0.0
                step = steps[1] - steps[0]
                edge_pts.append(base[i] + (steps[j] + 0.5 * step + off * step) * nrm)
        if len(edge_pts) < 4:
            return None
        P = np.asarray(edge_pts)
        for _ in range(2):
            c = P.mean(axis=0)
            _, _, Vt = np.linalg.svd(P - c)
            n_line = np.array([-Vt[0, 1], Vt[0, 0]])
            r = (P - c) @ n_line
            keep = np.abs(r) < max(0.5, 2.5 * float(np.median(np.abs(r))) * 1.4826)
            if keep.sum() < 4 or keep.all():
                break
            P = P[keep]
        c = P.mean(axis=0)
        _, _, Vt = np.linalg.svd(P - c)
        n_line = np.array([-Vt[0, 1], Vt[0, 0]])
        lines.append(np.array([n_line[0], n_line[1], -n_line @ c]))
    out = np.empty((4, 2))
    for k in range(4):
        p = np.cross(lines[(k - 1) % 4], lines[k])
        if abs(p[2]) < 1e-12:
            return None
        out[k] = p[:2] / p[2]
    side = float(np.mean(np.linalg.norm(c0 - np.roll(c0, 1, 0), axis=1)))
    if np.max(np.linalg.norm(out - c0, axis=1)) > 0.2 * side + 2.0:
        return None
    return out


def _quads_in_mask(bright: NDArray[np.uint8], min_area_px: float, max_area: float
                   ) -> list[tuple[NDArray[np.float64], NDArray[np.bool_], tuple[int, int, int, int]]]:
    """Connected components of a mask that look like convex quadrilaterals."""
    import cv2

    H, W = bright.shape
    n_lab, labels, stats, _ = cv2.connectedComponentsWithStats(bright, connectivity=4)
    found = []
    for i in range(1, n_lab):
        x, y, w, h, area = stats[i]
        if area < min_area_px or area > max_area:
            continue
        if x == 0 or y == 0 or x + w >= W or y + h >= H:
            continue
        x0, y0, x1, y1 = max(x - 4, 0), max(y - 4, 0), min(x + w + 4, W), min(y + h + 4, H)
        comp = labels[y0:y1, x0:x1] == i
        cts, _ = cv2.findContours(comp.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
        if not cts:
            continue
        ct = max(cts, key=cv2.contourArea)
        hull = cv2.convexHull(ct)
        harea = cv2.contourArea(hull)
        if harea <= 0 or area / harea < 0.85:
            continue
        peri = cv2.arcLength(hull, True)
        quad = None
        for eps in (0.03, 0.05, 0.07, 0.09):
            ap = cv2.approxPolyDP(hull, eps * peri, True)
            if len(ap) == 4:
                quad = ap.reshape(4, 2).astype(np.float64)
                break
        if quad is None or cv2.contourArea(quad.astype(np.float32)) < 0.8 * harea:
            continue
        mask = np.zeros((H, W), bool)
        mask[y0:y1, x0:x1] = comp
        found.append((quad + [x0, y0], mask, (x0, y0, x1, y1)))
    return found


def _lab_hue_chroma(rgb: NDArray[Any]) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """CIE Lab lightness (0..100), chroma and hue angle (radians) of sRGB uint8 pixels."""
    import cv2

    lab = cv2.cvtColor(np.ascontiguousarray(rgb, dtype=np.uint8).reshape(-1, 1, 3), cv2.COLOR_RGB2Lab)
    lab = lab.reshape(np.shape(rgb)).astype(np.float64)
    L = lab[..., 0] * (100.0 / 255.0)
    a, b = lab[..., 1] - 128.0, lab[..., 2] - 128.0
    return L, np.hypot(a, b), np.arctan2(b, a)


def find_sticker_quads(image: NDArray[Any], colors: Sequence[Sequence[float]] | None = None,
                       min_area_px: float = 30.0, max_area_frac: float = 0.05,
                       gamma: float = 2.2) -> NDArray[np.float64]:
    """Sticker quads of a cube: colour segmentation, dark-gap removal, convex quadrilaterals.

    1. Colour segmentation in CIE Lab: a pixel belongs to a chromatic sticker colour when its
       chroma is high and its hue is within 30 degrees of that colour's hue, to a white (grey)
       sticker colour when its chroma is low and it is among the brightest pixels.
    2. The plastic between stickers (thin dark lines, often blurred far from black) is removed
       with a black top-hat of the brightness ``max(R, G, B)``.
    3. Components of each colour mask that are convex quadrilaterals (polygon fit with four
       vertices, solidity > 0.85) are kept; several thresholds are tried per colour and the one
       with the most quads wins.
    4. Sub-pixel corners (:func:`_fit_quad_subpixel`): brightness profiles across each side in
       linear intensity, the edge where a profile falls to half the sticker's level, a
       straight line fitted to the middle 70 % of each side, corners at the intersections of
       adjacent lines.

    Parameters
    ----------
    image : ndarray, shape (H, W, 3), uint8 RGB
    colors : sequence of (r, g, b) sRGB 0..1, optional
        Sticker colours (default: those of :data:`DEFAULT_CUBE_COLORS`).
    min_area_px : float
        Smallest sticker area, pixels.
    max_area_frac : float
        Largest sticker area as a fraction of the image.
    gamma : float
        Encoding gamma of the camera; edges are located in linear intensity ``(I/255)^gamma``
        (1 for linear images).

    Returns
    -------
    ndarray, shape (Q, 4, 2)
        Quads (u, v) with corners running clockwise on screen (positive shoelace area in
        u-right, v-down pixels), like :class:`CubeTarget`'s corner order.
    """
    import itertools

    import cv2

    img = np.asarray(image)
    if img.ndim != 3 or img.shape[2] != 3 or img.dtype != np.uint8:
        raise InputError(f"cube detection needs an (H, W, 3) uint8 RGB image, got {img.shape} {img.dtype}")
    palette = np.asarray(list(DEFAULT_CUBE_COLORS.values()) if colors is None else colors, float)
    H, W = img.shape[:2]
    value = img.max(axis=2).astype(np.float64)
    value_s = cv2.GaussianBlur(value, (3, 3), 0.7)
    blackhat = cv2.morphologyEx(value_s.astype(np.float32), cv2.MORPH_BLACKHAT,
                                cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (9, 9))).astype(np.float64)
    smooth = cv2.GaussianBlur(img, (3, 3), 0.7)
    L, C, hue = _lab_hue_chroma(smooth)
    pL, pC, phue = _lab_hue_chroma(np.round(palette * 255).astype(np.uint8).reshape(-1, 1, 3))
    pL, pC, phue = pL.ravel(), pC.ravel(), phue.ravel()
    chromatic = pC > 20
    # hue class of every pixel among the chromatic palette colours
    hue_d = np.full((len(palette), H, W), np.inf)
    for k in np.flatnonzero(chromatic):
        d = np.abs(np.angle(np.exp(1j * (hue - phue[k]))))
        hue_d[k] = d
    nearest = np.argmin(hue_d, axis=0)
    nearest_d = np.min(hue_d, axis=0)
    bright_ref = float(np.percentile(L, 99.5))
    max_area = max_area_frac * H * W
    quads = []
    for k in range(len(palette)):
        best: list[Any] = []
        if chromatic[k]:
            opts = [((nearest == k) & (nearest_d < np.radians(30)) & (C > cmin) & (L > 15), con)
                    for cmin, con in itertools.product((15.0, 25.0, 40.0), (0.12, 0.2, 0.3))]
        else:
            opts = [((C < cmax) & (L > f * bright_ref), con)
                    for cmax, f, con in itertools.product((12.0, 20.0), (0.6, 0.75, 0.88), (0.12, 0.2, 0.3))]
        for cls_mask, con in opts:
            mask = (cls_mask & (blackhat < con * value_s)).astype(np.uint8)
            found = _quads_in_mask(mask, min_area_px, max_area)
            if len(found) > len(best):
                best = found
        quads += best
    # edges are located in linear intensity (blur acts on light, before gamma encoding), at
    # half the sticker's brightness: the black plastic reflects next to nothing
    linear = 255.0 * np.power(cv2.GaussianBlur(value, (0, 0), EDGE_SIGMA) / 255.0, gamma)
    dark = 0.0
    out = []
    for quad, mask, box in quads:
        q = _fit_quad_subpixel(linear, quad, dark)
        if q is None:
            continue
        if _signed_area(q) < 0:
            q = q[::-1].copy()
        out.append(q)
    # the same sticker can come out of two colour classes (e.g. white and yellow): keep one
    keep: list[NDArray[np.float64]] = []
    for q in sorted(out, key=lambda q: -abs(_signed_area(q))):
        if all(np.linalg.norm(q.mean(0) - k.mean(0)) > 0.3 * np.sqrt(abs(_signed_area(k))) for k in keep):
            keep.append(q)
    return np.asarray(keep, dtype=np.float64).reshape(-1, 4, 2)


def _square_homography(q: NDArray[np.float64]) -> NDArray[np.float64]:
    import cv2

    src = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], np.float64)
    return cv2.getPerspectiveTransform(src.astype(np.float32), q.astype(np.float32)).astype(np.float64)


def _apply_h(H: NDArray[np.float64], pts: NDArray[np.float64]) -> NDArray[np.float64]:
    h = np.column_stack([pts, np.ones(len(pts))]) @ H.T
    return h[:, :2] / h[:, 2:3]


def _group_faces(quads: NDArray[np.float64], ratio: float, n: int) -> list[dict[tuple[int, int], NDArray[np.float64]]]:
    """Group quads into planar grids: BFS over neighbours predicted by each quad's homography.

    ``ratio`` = pitch / sticker side. Returns one dict per group: grid cell (i, j) -> quad (4, 2)
    with corners re-ordered so that corner 0 is the cell's (-i, -j) corner in the group frame.
    """
    Q = len(quads)
    centres = quads.mean(axis=1)
    sizes = np.array([np.mean(np.linalg.norm(q - np.roll(q, 1, 0), axis=1)) for q in quads])
    unit = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], np.float64)
    used = np.zeros(Q, bool)
    groups = []
    for seed in np.argsort(-sizes):
        if used[seed]:
            continue
        cells: dict[tuple[int, int], NDArray[np.float64]] = {(0, 0): quads[seed]}
        members = {seed}
        used[seed] = True
        frontier = [((0, 0), quads[seed])]
        while frontier:
            (i, j), q = frontier.pop()
            H = _square_homography(q)
            side = float(np.mean(np.linalg.norm(q - np.roll(q, 1, 0), axis=1)))
            for di, dj in ((1, 0), (-1, 0), (0, 1), (0, -1)):
                cell = (i + di, j + dj)
                if cell in cells:
                    continue
                pred = _apply_h(H, unit + ratio * np.array([di, dj]))
                pc = pred.mean(axis=0)
                cand = np.flatnonzero(~used & (np.linalg.norm(centres - pc, axis=1) < 0.5 * side))
                best, best_err = None, 0.2 * side
                for b in cand:
                    for shift in range(4):
                        qb = np.roll(quads[b], -shift, axis=0)
                        err = float(np.max(np.linalg.norm(qb - pred, axis=1)))
                        if err < best_err:
                            best, best_err = (b, qb), err
                if best is not None:
                    b, qb = best
                    used[b] = True
                    members.add(b)
                    cells[cell] = qb
                    frontier.append((cell, qb))
        ii = [c[0] for c in cells]
        jj = [c[1] for c in cells]
        if max(ii) - min(ii) >= n or max(jj) - min(jj) >= n:
            continue  # not one face of this cube (e.g. a tiled background)
        groups.append({(i - min(ii), j - min(jj)): q for (i, j), q in cells.items()})
    return groups


def _sticker_color(image: NDArray[Any], q: NDArray[np.float64]) -> NDArray[np.float64]:
    """Mean sRGB colour (3,) 0..1 of the inner half of a quad."""
    import cv2

    c = q.mean(axis=0)
    inner = c + 0.5 * (q - c)
    mask = np.zeros(image.shape[:2], np.uint8)
    cv2.fillConvexPoly(mask, np.round(inner).astype(np.int32), 1)
    pix = image[mask.astype(bool)]
    if len(pix) == 0:
        pix = image[int(round(c[1])), int(round(c[0]))][None]
    return pix.reshape(-1, 3).mean(axis=0) / 255.0


def _color_distance(a: NDArray[np.float64], b: NDArray[np.float64]) -> float:
    """Distance between two sRGB colours in chromaticity and saturation (exposure-invariant)."""
    import colorsys

    ha, sa, va = colorsys.rgb_to_hsv(*np.clip(a, 0, 1))
    hb, sb, vb = colorsys.rgb_to_hsv(*np.clip(b, 0, 1))
    dh = min(abs(ha - hb), 1 - abs(ha - hb)) * 2  # 0..1
    w = min(sa, sb)  # hue matters only for saturated colours
    return float(np.hypot(w * dh * 3, (sa - sb) * 1.5))


def _rotations_of(cells: dict[tuple[int, int], Any], n: int) -> list[dict[tuple[int, int], Any]]:
    """The four in-plane rotations of a grid of (quad, colour) cells, with every placement of
    a partial grid inside the n x n face. Corner 0 of each quad stays the cell's top-left."""
    out = []
    for rot in range(4):
        cur = {}
        for (i, j), (q, col) in cells.items():
            for _ in range(rot):
                i, j = -j, i  # quarter turn of the grid: right -> down
                q = np.roll(q, 1, axis=0)
            cur[(i, j)] = (q, col)
        ii = [c[0] for c in cur]
        jj = [c[1] for c in cur]
        for oi in range(n - (max(ii) - min(ii))):
            for oj in range(n - (max(jj) - min(jj))):
                out.append({(i - min(ii) + oi, j - min(jj) + oj): v for (i, j), v in cur.items()})
    return out


def detect_cube_corners(image: Any, cube: CubeTarget | None = None, max_rms_px: float = 3.0) -> CubeDetection:
    """Find the sticker corners of a Rubik's cube and match them to the cube's coordinates.

    1. :func:`find_sticker_quads`: sticker quads with sub-pixel corners.
    2. Grouping: stickers whose neighbours are where each sticker's own homography predicts
       (one pitch away in the sticker's plane) form one face grid; a visible cube gives two or
       three grids.
    3. Hypotheses on the two largest grids: every rotation of each grid (and every placement
       of a partial grid in the face), times the faces whose centre colour (``cube.colors``)
       matches the grid's centre sticker -- the centres of a scrambled cube keep their
       colours; opposite faces are never seen together. The hypothesis whose linear DLT
       reprojects best, with square pixels, no skew and every point in front of the camera,
       wins (a mirrored or rotated assignment cannot be fitted by a real camera).
    4. Every sticker quad is then matched to the nearest projected sticker of the faces turned
       toward that camera, and the fit is repeated, dropping stickers whose corners it fits
       much worse than the rest (a quad bent by a highlight).

    Parameters
    ----------
    image : ndarray (H, W, 3) uint8 RGB, or a path
    cube : CubeTarget, optional
        The target's geometry and colours (default: :class:`CubeTarget()`).
    max_rms_px : float
        Largest acceptable RMS of the validating DLT, pixels.

    Returns
    -------
    CubeDetection

    Raises
    ------
    DegenerateError
        Fewer than two faces (or fewer than 6 stickers) were found, or no assignment fits.
    """
    import itertools

    cube = CubeTarget() if cube is None else cube
    img = image
    if isinstance(image, (str, os.PathLike)):
        from .io import read_image

        img = read_image(image, mode="rgb")
    img = np.asarray(img)
    quads = find_sticker_quads(img, list(cube.colors.values()))
    n = int(cube.n)
    groups = [g for g in _group_faces(quads, cube.pitch_m / cube.sticker_m, n) if len(g) >= 2]
    groups.sort(key=len, reverse=True)
    groups = groups[:3]
    if len(groups) < 2 or sum(len(g) for g in groups) < 6:
        raise DegenerateError(f"cube detection found {len(quads)} sticker(s) in {len(groups)} face "
                              "group(s); need stickers on at least two faces")
    model = cube.points()
    palette = {f: np.asarray(cube.colors[f]) for f in CUBE_FACES}
    mid = (n - 1) // 2

    def face_candidates(cells: dict[tuple[int, int], Any]) -> list[str]:
        """Faces whose centre colour matches the grid's centre cell (all faces without one)."""
        if n % 2 == 0 or (mid, mid) not in cells:
            return list(CUBE_FACES)
        col = cells[(mid, mid)][1]
        dist = {f: _color_distance(col, palette[f]) for f in CUBE_FACES}
        order = sorted(CUBE_FACES, key=dist.__getitem__)
        # a second or third colour only when the first is not clearly better (red / orange...)
        return [f for f in order[:3] if dist[f] <= 1.5 * dist[order[0]] + 0.08]

    # 1. hypotheses on the two largest grids: rotations (and placements of partial grids) x
    #    face identities from the centre stickers' colours; the linear DLT must fit a camera
    #    with square pixels, no skew and every point in front of it
    seed_groups = [{c: (q, _sticker_color(img, q)) for c, q in g.items()} for g in groups[:2]]
    rot_opts = [_rotations_of(g, n) for g in seed_groups]
    best = None
    for combo in itertools.product(*rot_opts):
        for faces in itertools.product(*(face_candidates(c) for c in combo)):
            if faces[0] == faces[1] or _OPPOSITE[faces[0]] == faces[1]:
                continue
            px, idx = [], []
            for face, cells in zip(faces, combo):
                for (i, j), (q, _) in cells.items():
                    px.extend(q)
                    idx.extend(cube.point_index(face, j, i, k) for k in range(4))
            px_a = np.asarray(px)
            X = model[idx]
            try:
                P = dlt_projection_matrix(X, px_a)
                K, R, t = decompose_projection_matrix(P)
            except (DegenerateError, InputError):
                continue
            if np.any((X @ R.T + t)[:, 2] <= 0):
                continue
            if abs(K[0, 1]) > 0.05 * K[0, 0] or abs(K[0, 0] / K[1, 1] - 1) > 0.1:
                continue
            h = np.column_stack([X, np.ones(len(X))]) @ P.T
            rms = _rms(h[:, :2] / h[:, 2:3] - px_a)
            if best is None or rms < best[0]:
                best = (rms, P, R, t)
    if best is None or best[0] > max_rms_px:
        raise DegenerateError("cube detection could not match the stickers to the cube's faces "
                              f"(best DLT RMS {'none' if best is None else f'{best[0]:.2f} px'})")
    # 2. every quad against every sticker of the faces turned toward the camera, by projection
    _, P, R, t = best
    centre_cam = -R.T @ t
    stickers = []
    for face in CUBE_FACES:
        nrm = _face_axes(face)[0]
        if nrm @ (centre_cam - nrm * cube.edge_m / 2) <= 0:
            continue
        for r in range(n):
            for c in range(n):
                i0 = cube.point_index(face, r, c, 0)
                Xs = model[i0:i0 + 4]
                h = np.column_stack([Xs, np.ones(4)]) @ P.T
                stickers.append((i0, face, r, c, h[:, :2] / h[:, 2:3]))
    proj_centres = np.array([s[4].mean(axis=0) for s in stickers])
    px_list, idx_list, labels, taken = [], [], [], set()
    for q in quads:
        side = float(np.mean(np.linalg.norm(q - np.roll(q, 1, 0), axis=1)))
        j = int(np.argmin(np.linalg.norm(proj_centres - q.mean(axis=0), axis=1)))
        i0, face, r, c, pq = stickers[j]
        if i0 in taken:
            continue
        errs = [float(np.max(np.linalg.norm(np.roll(q, -sh, axis=0) - pq, axis=1))) for sh in range(4)]
        sh = int(np.argmin(errs))
        if errs[sh] > 0.25 * side:
            continue
        taken.add(i0)
        px_list.extend(np.roll(q, -sh, axis=0))
        idx_list.extend(range(i0, i0 + 4))
        labels.extend((face, r, c, k) for k in range(4))
    px_a = np.asarray(px_list)
    idx = np.asarray(idx_list, dtype=np.int64)
    # 3. robust final fit: drop stickers whose corners the linear camera fits badly (a quad
    #    bent by a highlight or a neighbour), refit
    for _ in range(3):
        P = dlt_projection_matrix(model[idx], px_a)
        h = np.column_stack([model[idx], np.ones(len(idx))]) @ P.T
        err = np.linalg.norm(h[:, :2] / h[:, 2:3] - px_a, axis=1).reshape(-1, 4).max(axis=1)
        limit = max(0.8, 3.0 * 1.4826 * float(np.median(err)))
        bad = err > limit
        if not bad.any() or (~bad).sum() < 6:
            break
        keep = np.repeat(~bad, 4)
        px_a, idx = px_a[keep], idx[keep]
        labels = [lab for lab, k in zip(labels, keep) if k]
    P = dlt_projection_matrix(model[idx], px_a)
    h = np.column_stack([model[idx], np.ones(len(idx))]) @ P.T
    rms = _rms(h[:, :2] / h[:, 2:3] - px_a)
    if rms > max_rms_px:
        raise DegenerateError(f"cube detection: the matched corners do not fit one camera "
                              f"(DLT RMS {rms:.2f} px)")
    faces_count: dict[str, int] = {}
    for lab in labels[::4]:
        faces_count[lab[0]] = faces_count.get(lab[0], 0) + 1
    return CubeDetection(px_a, model[idx], labels, idx, quads, faces_count, float(rms))


def calibrate_cube(
    left_image: Any,
    right_image: Any,
    cube: CubeTarget | None = None,
    distortion: str = "none",
) -> StereoCalibration:
    """Stereo calibration from one view of a Rubik's cube: detect, match, DLT, refine.

    Parameters
    ----------
    left_image, right_image : ndarray (H, W, 3) uint8 RGB, or paths
        The two views (same size).
    cube : CubeTarget, optional
        The target (default :class:`CubeTarget()`).
    distortion : {"none", "k1", "k1k2"}
        Radial terms the refinement estimates.

    Returns
    -------
    StereoCalibration
        ``extra`` holds the detections (``left_detection``, ``right_detection``: number of
        corners per face).
    """
    from .io import read_image

    imgs = [read_image(im, mode="rgb") if isinstance(im, (str, os.PathLike)) else np.asarray(im)
            for im in (left_image, right_image)]
    if imgs[0].shape[:2] != imgs[1].shape[:2]:
        raise InputError(f"mismatched image sizes: left {imgs[0].shape[1]}x{imgs[0].shape[0]}, "
                         f"right {imgs[1].shape[1]}x{imgs[1].shape[0]}")
    dl = detect_cube_corners(imgs[0], cube)
    dr = detect_cube_corners(imgs[1], cube)
    size = (imgs[0].shape[1], imgs[0].shape[0])
    calib = calibrate_stereo_dlt(dl.world, dl.pixels, dr.pixels, size, world_right=dr.world,
                                 distortion=distortion)
    calib.extra.update({"left_detection": dl.faces, "right_detection": dr.faces})
    return calib


def calibrate_cube_images(
    left: str | os.PathLike[str],
    right: str | os.PathLike[str],
    points_file: str | os.PathLike[str] | None = None,
    cube_size_m: float | None = None,
    distortion: str = "none",
) -> StereoCalibration:
    """``pointloc calibrate cube``: calibrate from two image files of a cube.

    Parameters
    ----------
    left, right : path
        The two images (must be readable and of the same size).
    points_file : path, optional
        Hand-picked correspondences (:func:`read_points_file`); otherwise the sticker corners
        are detected automatically (:func:`calibrate_cube`).
    cube_size_m : float, optional
        Cube edge for automatic detection (default: :class:`CubeTarget`'s).
    distortion : {"none", "k1", "k1k2"}

    Raises
    ------
    DataFileError
        Unreadable image or points file.
    InputError
        Mismatched image sizes, too few points, points outside the images.
    """
    from .io import read_image

    L = read_image(left, mode="rgb")
    R = read_image(right, mode="rgb")
    if L.shape[:2] != R.shape[:2]:
        raise InputError(f"mismatched image sizes: {left} is {L.shape[1]}x{L.shape[0]}, "
                         f"{right} is {R.shape[1]}x{R.shape[0]}")
    size = (L.shape[1], L.shape[0])
    if points_file is None:
        cube = CubeTarget() if cube_size_m is None else CubeTarget.from_edge(float(cube_size_m))
        return calibrate_cube(L, R, cube, distortion=distortion)
    X, ul, ur = read_points_file(points_file)
    cam = PinholeCamera.from_intrinsics(1.0, 1.0, 0.0, 0.0, size[0], size[1])
    for name, uv in (("left", ul), ("right", ur)):
        bad = np.flatnonzero(~cam.in_image(uv))
        if len(bad):
            raise InputError(f"{points_file}: point {bad[0] + 1} lies outside the {name} image "
                             f"({size[0]}x{size[1]})")
    if len(X) < MIN_DLT_POINTS:
        raise InputError(f"{points_file}: the DLT needs at least {MIN_DLT_POINTS} points, got {len(X)}")
    return calibrate_stereo_dlt(X, ul, ur, size, distortion=distortion)
