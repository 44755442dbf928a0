"""Pinhole cameras and stereo rigs (geometry core, shared by every chapter).

Conventions: camera frame x right, y down, z forward; metres; pixels as (u, v) with (0, 0) the
centre of the top-left pixel; lens distortion in OpenCV's model ``(k1, k2, p1, p2, k3)``.
A :class:`StereoRig` holds the ``left2right`` transform: ``p_right = R @ p_left + T``.

JSON files written by :func:`save_camera` / :func:`save_rig` carry a ``units`` entry and load
back with :func:`load_camera` / :func:`load_rig`.

Notebook: ``notebooks/00-overview.ipynb`` (camera conventions).
"""
from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._fs import atomic_write_bytes, atomic_write_text
from .errors import DataFileError, InputError
from .transforms import Transform, as_points

__all__ = [
    "PinholeCamera",
    "StereoRig",
    "Rectification",
    "skew",
    "save_camera",
    "load_camera",
    "save_rig",
    "load_rig",
    "atomic_write_text",
    "atomic_write_bytes",
    "read_json_object",
]

FORMAT_VERSION = 1


def skew(v: ArrayLike) -> NDArray[np.float64]:
    """Cross-product matrix [v]x (3, 3) of a vector (3,)."""
    x, y, z = np.asarray(v, dtype=np.float64).reshape(3)
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


@dataclass(frozen=True)
class PinholeCamera:
    """A pinhole camera with optional lens distortion.

    Parameters
    ----------
    K : array_like, shape (3, 3)
        Intrinsic matrix ``[[fx, s, cx], [0, fy, cy], [0, 0, 1]]`` in pixels.
    width, height : int
        Image size in pixels.
    dist : array_like, shape (5,), optional
        OpenCV distortion ``(k1, k2, p1, p2, k3)``; zeros for an ideal lens.
    """

    K: NDArray[np.float64]
    width: int
    height: int
    dist: NDArray[np.float64] = field(default_factory=lambda: np.zeros(5))

    def __post_init__(self) -> None:
        K = np.asarray(self.K, dtype=np.float64)
        if K.shape != (3, 3) or not np.all(np.isfinite(K)):
            raise InputError(f"camera K must be a finite (3, 3) matrix, got shape {K.shape}")
        if K[0, 0] <= 0 or K[1, 1] <= 0 or not np.allclose(K[2], [0, 0, 1]) or K[1, 0] != 0:
            raise InputError("camera K must have fx > 0, fy > 0 and last row [0, 0, 1]")
        dist = np.zeros(5) if self.dist is None else np.asarray(self.dist, dtype=np.float64).reshape(-1)
        if dist.size < 5:
            dist = np.concatenate([dist, np.zeros(5 - dist.size)])
        if dist.size != 5:
            raise InputError(f"camera dist must have 5 coefficients (k1 k2 p1 p2 k3), got {dist.size}")
        if not (0 < int(self.width) <= 65536 and 0 < int(self.height) <= 65536):
            raise InputError(f"camera image size must be 1..65536 px a side, got {self.width}x{self.height}")
        w, h = int(self.width), int(self.height)
        if not (abs(K[0, 2] - w / 2) <= 10 * w and abs(K[1, 2] - h / 2) <= 10 * h
                and K[0, 0] <= 1e6 and K[1, 1] <= 1e6 and abs(K[0, 1]) <= 1e6):
            raise InputError(f"camera K is not a camera of a {w}x{h} image: the principal point "
                             f"({K[0, 2]:.4g}, {K[1, 2]:.4g}) px must lie within ten image sizes of it and "
                             f"fx, fy ({K[0, 0]:.4g}, {K[1, 1]:.4g}) px below 1e6")
        if not np.all(np.isfinite(dist)) or np.max(np.abs(dist)) > 1e4:
            raise InputError(f"camera dist must be finite coefficients of moderate size, got {dist.tolist()}")
        object.__setattr__(self, "K", K)
        object.__setattr__(self, "dist", dist)
        object.__setattr__(self, "width", int(self.width))
        object.__setattr__(self, "height", int(self.height))

    # --- constructors -------------------------------------------------------------------
    @classmethod
    def from_intrinsics(
        cls,
        fx: float,
        fy: float,
        cx: float,
        cy: float,
        width: int,
        height: int,
        dist: ArrayLike | None = None,
    ) -> "PinholeCamera":
        """Camera from focal lengths and principal point in pixels."""
        K = np.array([[fx, 0.0, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]])
        return cls(K, width, height, np.zeros(5) if dist is None else np.asarray(dist, dtype=float))

    @classmethod
    def from_fov(cls, hfov_deg: float, width: int, height: int) -> "PinholeCamera":
        """Ideal camera with horizontal field of view ``hfov_deg`` and centred principal point."""
        f = (width / 2) / np.tan(np.radians(hfov_deg) / 2)
        return cls.from_intrinsics(f, f, (width - 1) / 2, (height - 1) / 2, width, height)

    # --- properties ----------------------------------------------------------------------
    @property
    def fx(self) -> float:
        """Focal length along u, pixels."""
        return float(self.K[0, 0])

    @property
    def fy(self) -> float:
        """Focal length along v, pixels."""
        return float(self.K[1, 1])

    @property
    def cx(self) -> float:
        """Principal point u, pixels."""
        return float(self.K[0, 2])

    @property
    def cy(self) -> float:
        """Principal point v, pixels."""
        return float(self.K[1, 2])

    @property
    def size(self) -> tuple[int, int]:
        """Image size as (width, height)."""
        return (self.width, self.height)

    @property
    def has_distortion(self) -> bool:
        """True when any distortion coefficient is non-zero."""
        return bool(np.any(self.dist != 0))

    # --- projection ----------------------------------------------------------------------
    def distort_normalized(self, xy: ArrayLike) -> NDArray[np.float64]:
        """Apply lens distortion to normalised image coordinates (N, 2) -> (N, 2)."""
        xy = as_points(xy, 2, "xy")
        k1, k2, p1, p2, k3 = self.dist
        x, y = xy[:, 0], xy[:, 1]
        r2 = x * x + y * y
        radial = 1 + k1 * r2 + k2 * r2 * r2 + k3 * r2 ** 3
        xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
        yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y
        return np.column_stack([xd, yd])

    def undistort_normalized(self, xy_d: ArrayLike, iterations: int = 20) -> NDArray[np.float64]:
        """Invert :meth:`distort_normalized` by fixed-point iteration (N, 2) -> (N, 2)."""
        xy_d = as_points(xy_d, 2, "xy")
        if not self.has_distortion:
            return xy_d.copy()
        k1, k2, p1, p2, k3 = self.dist
        xy = xy_d.copy()
        for _ in range(iterations):
            x, y = xy[:, 0], xy[:, 1]
            r2 = x * x + y * y
            radial = 1 + k1 * r2 + k2 * r2 * r2 + k3 * r2 ** 3
            dx = 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
            dy = p1 * (r2 + 2 * y * y) + 2 * p2 * x * y
            xy = np.column_stack([(xy_d[:, 0] - dx) / radial, (xy_d[:, 1] - dy) / radial])
        return xy

    def project(self, points: ArrayLike, world2cam: Transform | None = None) -> NDArray[np.float64]:
        """Project 3D points to pixels.

        Parameters
        ----------
        points : array_like, shape (N, 3) or (3,)
            Points in the camera frame (or in the world frame when ``world2cam`` is given), m.
        world2cam : Transform, optional
            Pose of the world in the camera frame.

        Returns
        -------
        ndarray, shape (N, 2) or (2,)
            Pixel coordinates (u, v); points at or behind the camera (z <= 0) give NaN.
        """
        arr = np.asarray(points, dtype=np.float64)
        single = arr.ndim == 1
        pts = as_points(arr)
        if world2cam is not None:
            pts = world2cam.apply(pts)
        z = pts[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            xy = pts[:, :2] / z[:, None]
        xy[z <= 0] = np.nan
        if self.has_distortion:
            xy = self.distort_normalized(xy)
        uv = xy @ self.K[:2, :2].T + self.K[:2, 2]
        return uv[0] if single else uv

    def normalize(self, uv: ArrayLike, undistort: bool = True) -> NDArray[np.float64]:
        """Pixels (N, 2) to normalised image coordinates (N, 2) (K^-1, then undistortion)."""
        uv = as_points(uv, 2, "uv")
        Kinv = np.linalg.inv(self.K)
        xy = uv @ Kinv[:2, :2].T + Kinv[:2, 2]
        if undistort and self.has_distortion:
            xy = self.undistort_normalized(xy)
        return xy

    def pixel_rays(self, uv: ArrayLike) -> NDArray[np.float64]:
        """Unit viewing directions (N, 3) in the camera frame through pixels (N, 2)."""
        arr = np.asarray(uv, dtype=np.float64)
        single = arr.ndim == 1
        xy = self.normalize(arr)
        d = np.column_stack([xy, np.ones(len(xy))])
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        return d[0] if single else d

    def backproject(self, uv: ArrayLike, depth: ArrayLike) -> NDArray[np.float64]:
        """3D points (N, 3) in the camera frame from pixels (N, 2) and depths Z (N,) in metres.

        ``depth`` is the z coordinate (as depth cameras report it), not the range along the ray.
        """
        arr = np.asarray(uv, dtype=np.float64)
        single = arr.ndim == 1
        xy = self.normalize(arr)
        z = np.broadcast_to(np.asarray(depth, dtype=np.float64).reshape(-1), (len(xy),))
        out = np.column_stack([xy * z[:, None], z])
        return out[0] if single else out

    def pixel_grid(self) -> NDArray[np.float64]:
        """Pixel centres (H, W, 2) as (u, v)."""
        u, v = np.meshgrid(np.arange(self.width, dtype=float), np.arange(self.height, dtype=float))
        return np.stack([u, v], axis=-1)

    def in_image(self, uv: ArrayLike, margin: float = 0.0) -> NDArray[np.bool_]:
        """True for pixels (N, 2) inside the image by at least ``margin`` pixels."""
        uv = as_points(uv, 2, "uv")
        return (
            (uv[:, 0] >= -0.5 + margin)
            & (uv[:, 0] <= self.width - 0.5 - margin)
            & (uv[:, 1] >= -0.5 + margin)
            & (uv[:, 1] <= self.height - 0.5 - margin)
        )

    def scaled(self, factor: float) -> "PinholeCamera":
        """The same camera for an image resized by ``factor`` (pixel-centre convention kept)."""
        K = self.K.copy()
        K[:2, :2] *= factor
        K[:2, 2] = (K[:2, 2] + 0.5) * factor - 0.5
        return PinholeCamera(K, round(self.width * factor), round(self.height * factor), self.dist)

    # --- serialisation --------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict with ``K``, ``dist``, ``width``, ``height`` and ``units``."""
        return {
            "K": self.K.tolist(),
            "dist": self.dist.tolist(),
            "width": self.width,
            "height": self.height,
            "units": {"K": "px", "dist": "OpenCV (k1, k2, p1, p2, k3)", "size": "px"},
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> "PinholeCamera":
        """Inverse of :meth:`to_dict`."""
        try:
            return cls(np.asarray(d["K"], float), int(d["width"]), int(d["height"]),
                       np.asarray(d.get("dist", np.zeros(5)), float))
        except KeyError as e:
            raise InputError(f"camera dict lacks key {e}") from None
        except (TypeError, ValueError, OverflowError) as e:
            if isinstance(e, InputError):
                raise
            raise InputError(f"camera K, dist, width and height must be numbers ({e})") from None


@dataclass(frozen=True)
class Rectification:
    """Result of :meth:`StereoRig.rectify` (OpenCV ``stereoRectify`` conventions).

    Attributes
    ----------
    R1, R2 : ndarray, shape (3, 3)
        Rotations from the original left/right camera frames to the rectified ones.
    P1, P2 : ndarray, shape (3, 4)
        Projection matrices of the rectified cameras (P2[0, 3] = -f * baseline).
    Q : ndarray, shape (4, 4)
        Disparity-to-depth matrix.
    left, right : PinholeCamera
        The rectified (distortion-free) cameras.
    maps_left, maps_right : tuple of ndarray
        ``cv2.remap`` maps (float32, shape (H, W)) for each image.
    """

    R1: NDArray[np.float64]
    R2: NDArray[np.float64]
    P1: NDArray[np.float64]
    P2: NDArray[np.float64]
    Q: NDArray[np.float64]
    left: PinholeCamera
    right: PinholeCamera
    maps_left: tuple[NDArray[np.float32], NDArray[np.float32]]
    maps_right: tuple[NDArray[np.float32], NDArray[np.float32]]

    @property
    def focal_px(self) -> float:
        """Focal length of the rectified pair, pixels."""
        return float(self.P1[0, 0])

    @property
    def baseline_m(self) -> float:
        """Baseline of the rectified pair, metres."""
        return float(-self.P2[0, 3] / self.P2[0, 0])

    def remap(self, left: NDArray[Any], right: NDArray[Any]) -> tuple[NDArray[Any], NDArray[Any]]:
        """Warp an unrectified image pair (H, W[, C]) into the rectified geometry."""
        import cv2

        return (
            cv2.remap(left, *self.maps_left, interpolation=cv2.INTER_LINEAR),
            cv2.remap(right, *self.maps_right, interpolation=cv2.INTER_LINEAR),
        )


@dataclass(frozen=True)
class StereoRig:
    """Two cameras and the rigid transform between them.

    Parameters
    ----------
    left, right : PinholeCamera
        The two cameras.
    left2right : Transform
        ``p_right = R @ p_left + T`` (metres). For a rig whose right camera sits 27 cm to the
        right of the left one, ``T`` is about ``(-0.27, 0, 0)``.
    """

    left: PinholeCamera
    right: PinholeCamera
    left2right: Transform = field(default_factory=Transform.identity)

    @property
    def R(self) -> NDArray[np.float64]:
        """Rotation of ``left2right`` (3, 3)."""
        return self.left2right.R

    @property
    def T(self) -> NDArray[np.float64]:
        """Translation of ``left2right`` (3,), metres."""
        return self.left2right.t

    @property
    def baseline(self) -> float:
        """Distance between the optical centres, metres."""
        return float(np.linalg.norm(self.left2right.inverse().t))

    @property
    def right_center_in_left(self) -> NDArray[np.float64]:
        """Optical centre of the right camera in the left camera frame (3,), metres."""
        return self.left2right.inverse().t

    def essential_matrix(self) -> NDArray[np.float64]:
        """E (3, 3) with ``x_r^T E x_l = 0`` for normalised coordinates."""
        return skew(self.T) @ self.R

    def fundamental_matrix(self) -> NDArray[np.float64]:
        """F (3, 3) with ``x_r^T F x_l = 0`` for pixels (OpenCV's convention), ``||F|| = 1``.

        Ignores lens distortion (apply it to undistorted pixels).
        """
        F = np.linalg.inv(self.right.K).T @ self.essential_matrix() @ np.linalg.inv(self.left.K)
        F = F / np.linalg.norm(F)
        return F * np.sign(F[2, 2]) if abs(F[2, 2]) > 1e-12 else F

    def projection_matrices(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """P_left = K_l [I | 0] and P_right = K_r [R | T], each (3, 4), left camera frame."""
        Pl = self.left.K @ np.hstack([np.eye(3), np.zeros((3, 1))])
        Pr = self.right.K @ np.hstack([self.R, self.T[:, None]])
        return Pl, Pr

    def project(self, points: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Project left-camera-frame points (N, 3) into both images: two (N, 2) arrays."""
        pts = as_points(points)
        return self.left.project(pts), self.right.project(pts, self.left2right)

    def triangulate(self, uv_left: ArrayLike, uv_right: ArrayLike) -> NDArray[np.float64]:
        """Linear (DLT) triangulation of matched pixels (N, 2) into left-frame points (N, 3).

        Lens distortion is removed first; the midpoint-free linear method is exact for exact
        correspondences and a good start for noisy ones.
        """
        xl = self.left.normalize(uv_left)
        xr = self.right.normalize(uv_right)
        if not (np.all(np.isfinite(xl)) and np.all(np.isfinite(xr))):
            raise InputError("uv_left and uv_right must be finite pixel coordinates (NaN or inf given)")
        if len(xl) != len(xr):
            raise InputError(f"uv_left and uv_right differ in length: {len(xl)} vs {len(xr)}")
        P1 = np.hstack([np.eye(3), np.zeros((3, 1))])
        P2 = np.hstack([self.R, self.T[:, None]])
        out = np.empty((len(xl), 3))
        for i, ((a, b), (c, d)) in enumerate(zip(xl, xr)):
            A = np.stack([a * P1[2] - P1[0], b * P1[2] - P1[1], c * P2[2] - P2[0], d * P2[2] - P2[1]])
            X = np.linalg.svd(A)[2][-1]
            out[i] = X[:3] / X[3]
        return out

    def rectify(self, alpha: float = 0.0) -> Rectification:
        """Rectify the pair with OpenCV's ``stereoRectify`` (zero-disparity principal points).

        Parameters
        ----------
        alpha : float
            0 keeps only valid pixels, 1 keeps every source pixel (OpenCV's free scaling).
        """
        import cv2

        self.check_baseline()
        size = self.left.size
        R1, R2, P1, P2, Q, _, _ = cv2.stereoRectify(
            self.left.K, self.left.dist, self.right.K, self.right.dist, size,
            self.R, self.T.reshape(3, 1), flags=cv2.CALIB_ZERO_DISPARITY, alpha=alpha,
        )
        ml = cv2.initUndistortRectifyMap(self.left.K, self.left.dist, R1, P1, size, cv2.CV_32FC1)
        mr = cv2.initUndistortRectifyMap(self.right.K, self.right.dist, R2, P2, size, cv2.CV_32FC1)
        lcam = PinholeCamera(P1[:, :3].copy(), size[0], size[1])
        rcam = PinholeCamera(P2[:, :3].copy(), size[0], size[1])
        return Rectification(R1, R2, P1, P2, Q, lcam, rcam, (ml[0], ml[1]), (mr[0], mr[1]))

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict: ``left``, ``right`` (cameras), ``R``, ``T``, ``baseline_m``."""
        return {
            "format": "pointloc-stereo-rig",
            "version": FORMAT_VERSION,
            "left": self.left.to_dict(),
            "right": self.right.to_dict(),
            "R": self.R.tolist(),
            "T": self.T.tolist(),
            "baseline_m": self.baseline,
            "units": {"T": "m", "baseline_m": "m", "frame": "left2right: p_right = R p_left + T"},
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> "StereoRig":
        """Inverse of :meth:`to_dict` (also reads calibration JSON with ``K``/``dist`` keys)."""
        try:
            rig = cls(
                PinholeCamera.from_dict(d["left"]),
                PinholeCamera.from_dict(d["right"]),
                Transform(np.asarray(d["R"], float), np.asarray(d["T"], float).reshape(3)),
            )
        except KeyError as e:
            raise InputError(f"stereo rig dict lacks key {e}") from None
        except (TypeError, ValueError, OverflowError) as e:
            if isinstance(e, InputError):
                raise
            raise InputError(f"stereo rig R must be 3x3 numbers and T three numbers ({e})") from None
        rig.check_baseline()
        return rig

    #: Smallest baseline a stereo rig may have, metres (a tenth of a millimetre).
    MIN_BASELINE_M = 1e-4

    def check_baseline(self) -> None:
        """Raise :class:`~pointloc.errors.InputError` when the two optical centres coincide
        (baseline below :attr:`MIN_BASELINE_M`): no depth can be measured with such a rig; or
        when ``T`` is over a kilometre long (a unit mistake)."""
        if not np.max(np.abs(self.T)) <= 1e3:
            raise InputError(f"stereo rig T = {self.T.tolist()} m: the cameras are over a kilometre apart "
                             "(T is in metres)")
        if not self.baseline >= self.MIN_BASELINE_M:
            raise InputError(f"stereo rig T = {self.T.tolist()} m: the baseline is "
                             f"{self.baseline:.3g} m, the two cameras must be apart (>= 0.1 mm)")


def read_json_object(path: str | os.PathLike[str]) -> dict[str, Any]:
    """Read a JSON file whose top level is an object.

    Raises
    ------
    DataFileError
        Missing file, invalid JSON, or a top level that is not an object.
    """
    p = Path(path)
    if not p.is_file():
        raise DataFileError(p, "no such file")
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as e:
        raise DataFileError(p, f"not valid JSON ({e})") from None
    if not isinstance(data, dict):
        raise DataFileError(p, "JSON top level must be an object")
    return data


def save_camera(path: str | os.PathLike[str], camera: PinholeCamera) -> None:
    """Write a camera to a JSON file (atomically)."""
    atomic_write_text(path, json.dumps(camera.to_dict(), indent=2))


def load_camera(path: str | os.PathLike[str]) -> PinholeCamera:
    """Read a camera written by :func:`save_camera`."""
    d = read_json_object(path)
    try:
        return PinholeCamera.from_dict(d)
    except InputError as e:
        raise DataFileError(path, str(e)) from None


def save_rig(path: str | os.PathLike[str], rig: StereoRig, **extra: Any) -> None:
    """Write a stereo rig to a JSON file (atomically); ``extra`` keys (e.g. ``rms``) are added."""
    d = rig.to_dict()
    d.update({k: v for k, v in extra.items()})
    atomic_write_text(path, json.dumps(d, indent=2))


def load_rig(path: str | os.PathLike[str]) -> StereoRig:
    """Read a stereo rig written by :func:`save_rig` (or ``pointloc calibrate``)."""
    d = read_json_object(path)
    try:
        return StereoRig.from_dict(d)
    except InputError as e:
        raise DataFileError(path, str(e)) from None
