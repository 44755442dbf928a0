"""Rigid transforms and rotations (geometry core, used by every chapter).

A :class:`Transform` named ``a2b`` maps a point given in frame *a* to frame *b*:
``p_b = R @ p_a + t``. Frames follow the camera convention of the package: x right, y down,
z forward, metres. Examples of names: ``left2right`` (left camera to right camera, the stereo
extrinsics), ``cam2world``, ``world2cam``.

Notebook: ``notebooks/00-overview.ipynb`` (camera conventions).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .errors import InputError

__all__ = [
    "Transform",
    "rotation_from_rotvec",
    "rotvec_from_rotation",
    "rotation_x",
    "rotation_y",
    "rotation_z",
    "look_at",
    "is_rotation",
    "as_points",
]


def as_points(points: ArrayLike, dim: int = 3, name: str = "points") -> NDArray[np.float64]:
    """Return ``points`` as a float64 array of shape (N, dim); a single point becomes (1, dim).

    Raises
    ------
    InputError
        If the last axis is not ``dim`` long or values are not real numbers (strings, complex,
        None). NaN is allowed (it marks missing points).
    """
    if np.iscomplexobj(points):
        raise InputError(f"{name} must be real numbers, got complex values")
    try:
        arr = np.asarray(points, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be an array of numbers, got {type(points).__name__} "
                         f"{str(points)[:40]!r}") from None
    if arr.ndim == 1:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != dim:
        raise InputError(f"{name} must have shape (N, {dim}), got {np.shape(points)}")
    return arr


def is_rotation(R: ArrayLike, atol: float = 1e-6) -> bool:
    """True when ``R`` (3, 3) is orthonormal with determinant +1 within ``atol``."""
    R = np.asarray(R, dtype=np.float64)
    if R.shape != (3, 3) or not np.all(np.isfinite(R)) or np.max(np.abs(R)) > 1 + atol:
        return False
    return bool(np.allclose(R @ R.T, np.eye(3), atol=atol) and abs(np.linalg.det(R) - 1) < atol)


def rotation_from_rotvec(rotvec: ArrayLike) -> NDArray[np.float64]:
    """Rotation matrix (3, 3) from an axis-angle vector (3,) in radians (Rodrigues)."""
    r = np.asarray(rotvec, dtype=np.float64).reshape(3)
    theta = float(np.linalg.norm(r))
    if theta < 1e-12:
        k = np.array([[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]])
        return np.eye(3) + k
    k = r / theta
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(theta) * K + (1 - np.cos(theta)) * (K @ K)


def rotvec_from_rotation(R: ArrayLike) -> NDArray[np.float64]:
    """Axis-angle vector (3,) in radians from a rotation matrix (3, 3)."""
    from scipy.spatial.transform import Rotation

    return Rotation.from_matrix(np.asarray(R, dtype=np.float64)).as_rotvec()


def rotation_x(angle: float) -> NDArray[np.float64]:
    """Rotation (3, 3) by ``angle`` radians about the x axis (right-handed)."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[1.0, 0, 0], [0, c, -s], [0, s, c]])


def rotation_y(angle: float) -> NDArray[np.float64]:
    """Rotation (3, 3) by ``angle`` radians about the y axis (right-handed)."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, 0, s], [0, 1.0, 0], [-s, 0, c]])


def rotation_z(angle: float) -> NDArray[np.float64]:
    """Rotation (3, 3) by ``angle`` radians about the z axis (right-handed)."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


@dataclass(frozen=True)
class Transform:
    """Rigid transform ``a2b``: ``p_b = R @ p_a + t``.

    Parameters
    ----------
    R : array_like, shape (3, 3)
        Rotation matrix (orthonormal, det +1).
    t : array_like, shape (3,)
        Translation in metres.
    """

    R: NDArray[np.float64] = field(default_factory=lambda: np.eye(3))
    t: NDArray[np.float64] = field(default_factory=lambda: np.zeros(3))

    def __post_init__(self) -> None:
        R = np.asarray(self.R, dtype=np.float64)
        t = np.asarray(self.t, dtype=np.float64).reshape(-1)
        if R.shape != (3, 3) or t.shape != (3,):
            raise InputError(f"Transform needs R (3, 3) and t (3,), got {R.shape} and {t.shape}")
        if not (np.all(np.isfinite(R)) and np.all(np.isfinite(t))):
            raise InputError("Transform R and t must be finite numbers")
        if not is_rotation(R, atol=1e-5):
            raise InputError("Transform R is not a rotation matrix (R R^T != I or det != 1)")
        object.__setattr__(self, "R", R)
        object.__setattr__(self, "t", t)

    @classmethod
    def identity(cls) -> "Transform":
        """The identity transform."""
        return cls(np.eye(3), np.zeros(3))

    @classmethod
    def from_matrix(cls, T: ArrayLike) -> "Transform":
        """From a homogeneous matrix (4, 4)."""
        T = np.asarray(T, dtype=np.float64)
        if T.shape != (4, 4) or not np.allclose(T[3], [0, 0, 0, 1]):
            raise InputError(f"homogeneous transform must be (4, 4) with last row 0 0 0 1, got {T.shape}")
        return cls(T[:3, :3], T[:3, 3])

    @classmethod
    def from_rotvec(cls, rotvec: ArrayLike, t: ArrayLike) -> "Transform":
        """From an axis-angle vector (3,) in radians and a translation (3,) in metres."""
        return cls(rotation_from_rotvec(rotvec), np.asarray(t, dtype=np.float64))

    def as_matrix(self) -> NDArray[np.float64]:
        """Homogeneous matrix (4, 4)."""
        T = np.eye(4)
        T[:3, :3] = self.R
        T[:3, 3] = self.t
        return T

    def inverse(self) -> "Transform":
        """The inverse transform ``b2a``."""
        return Transform(self.R.T, -self.R.T @ self.t)

    def __matmul__(self, other: "Transform") -> "Transform":
        """Composition: ``(b2c @ a2b)`` is ``a2c`` (apply ``other`` first)."""
        if not isinstance(other, Transform):
            return NotImplemented
        return Transform(self.R @ other.R, self.R @ other.t + self.t)

    def apply(self, points: ArrayLike) -> NDArray[np.float64]:
        """Map points (N, 3) or (3,) from frame *a* to frame *b*; returns the same shape."""
        arr = np.asarray(points, dtype=np.float64)
        single = arr.ndim == 1
        pts = as_points(arr)
        out = pts @ self.R.T + self.t
        return out[0] if single else out

    def apply_direction(self, vectors: ArrayLike) -> NDArray[np.float64]:
        """Rotate direction vectors (N, 3) or (3,) (no translation)."""
        arr = np.asarray(vectors, dtype=np.float64)
        single = arr.ndim == 1
        out = as_points(arr, name="vectors") @ self.R.T
        return out[0] if single else out

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict: ``R`` (3x3 list), ``t`` (list, metres)."""
        return {"R": self.R.tolist(), "t": self.t.tolist(), "units": {"t": "m"}}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> "Transform":
        """Inverse of :meth:`to_dict`."""
        try:
            return cls(np.asarray(d["R"], dtype=float), np.asarray(d["t"], dtype=float))
        except KeyError as e:
            raise InputError(f"transform dict lacks key {e}") from None

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Transform):
            return NotImplemented
        return bool(np.array_equal(self.R, other.R) and np.array_equal(self.t, other.t))

    def allclose(self, other: "Transform", atol: float = 1e-9) -> bool:
        """True when both R and t agree within ``atol``."""
        return bool(np.allclose(self.R, other.R, atol=atol) and np.allclose(self.t, other.t, atol=atol))


def look_at(eye: ArrayLike, target: ArrayLike, up: ArrayLike = (0.0, -1.0, 0.0)) -> Transform:
    """Camera pose ``cam2world`` for a camera at ``eye`` looking at ``target``.

    The camera's z axis points from ``eye`` to ``target``, its y axis (down in the image) is
    opposite the world ``up`` direction as far as possible.

    Parameters
    ----------
    eye, target : array_like, shape (3,)
        Positions in the world frame, metres.
    up : array_like, shape (3,)
        World up direction. The default (0, -1, 0) suits a world frame that itself follows the
        camera convention (y down).

    Returns
    -------
    Transform
        ``cam2world``: maps camera-frame points into the world frame.
    """
    eye = np.asarray(eye, dtype=float)
    z = np.asarray(target, dtype=float) - eye
    n = np.linalg.norm(z)
    if n < 1e-12:
        raise InputError("look_at: eye and target coincide")
    z /= n
    up = np.asarray(up, dtype=float)
    x = np.cross(-up, z)
    if np.linalg.norm(x) < 1e-9:
        raise InputError("look_at: viewing direction is parallel to up")
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    R = np.column_stack([x, y, z])
    return Transform(R, eye)
