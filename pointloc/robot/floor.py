"""From the stereo rig's frame to the floor and to the robot (chapter 7).

The **floor frame** is the left camera's frame levelled onto the floor: its origin is the floor
point straight below the left camera's optical centre, its y axis points down along the floor
normal, its z axis is the camera's optical axis projected onto the floor, and x = y cross z
points to the right. For a level camera at height h the floor frame is the camera frame shifted
down by h, so a floor point's floor (X, Z) are its camera x and z. Heights above the floor are
``-y_floor``.

A floor plane is given in the left camera frame as ``(a, b, c, d)`` with ``a x + b y + c z + d
= 0`` (any scale, either sign), or by the camera's height and tilt.

Notebook: ``notebooks/07-robot-motion.ipynb``.
"""
from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..camera import StereoRig
from ..errors import DataFileError, DegenerateError, InputError
from ..transforms import Transform, as_points, rotation_x, rotation_z
from .car import Pose2D

__all__ = ["FloorFrame", "plane_from_dict", "load_floor"]


@dataclass(frozen=True)
class FloorFrame:
    """The floor under a camera, as the transform ``cam2floor`` from the left camera frame.

    Parameters
    ----------
    cam2floor : Transform
        ``p_floor = R @ p_cam + t`` (metres), with the floor frame described in the module
        docstring. Build it with :meth:`from_plane` or :meth:`from_height_tilt`.
    """

    cam2floor: Transform

    @classmethod
    def from_plane(cls, plane: ArrayLike) -> "FloorFrame":
        """Floor frame from the floor plane ``(a, b, c, d)`` in the left camera frame.

        Raises
        ------
        InputError
            If ``plane`` is not 4 finite numbers.
        DegenerateError
            If the normal is zero, the camera lies on the plane, the plane lies above the
            camera (camera y points down), or the optical axis is perpendicular to the floor
            (no forward direction on the floor).
        """
        p = np.asarray(plane, dtype=np.float64).reshape(-1)
        if p.shape != (4,) or not np.all(np.isfinite(p)):
            raise InputError(f"floor plane must be 4 finite numbers (a, b, c, d), got {np.shape(plane)}")
        n = p[:3]
        norm = float(np.linalg.norm(n))
        if norm < 1e-12:
            raise DegenerateError("floor plane has a zero normal")
        n, d = n / norm, p[3] / norm
        if abs(d) < 1e-6:
            raise DegenerateError("the camera lies on the floor plane (d = 0)")
        down = -np.sign(d) * n  # unit vector from the camera towards the floor
        if not down[1] > 0:
            raise DegenerateError(f"the floor plane {np.round(p, 4).tolist()} lies above the camera (its foot is "
                                  "toward the camera's -y, which is up); give the floor under the camera")
        height = abs(d)
        foot = height * down
        z = np.array([0.0, 0.0, 1.0])
        z = z - down * float(down @ z)
        if np.linalg.norm(z) < 1e-6:
            raise DegenerateError("the camera looks straight down at the floor: no forward direction")
        z /= np.linalg.norm(z)
        x = np.cross(down, z)
        floor2cam = Transform(np.column_stack([x, down, z]), foot)
        return cls(floor2cam.inverse())

    @classmethod
    def from_height_tilt(cls, height_m: float, pitch_deg: float = 0.0, roll_deg: float = 0.0) -> "FloorFrame":
        """Floor frame of a camera ``height_m`` above the floor, pitched down by ``pitch_deg``.

        Parameters
        ----------
        height_m : float
            Height of the left camera's optical centre above the floor, metres (> 0).
        pitch_deg : float
            Downward tilt of the optical axis, degrees (positive looks down at the floor).
        roll_deg : float
            Roll of the camera about its optical axis, degrees (positive turns the image's x
            axis towards the floor).
        """
        if not (math.isfinite(height_m) and height_m > 0):
            raise InputError(f"height_m must be positive, got {height_m!r}")
        # camera-to-floor rotation: the level camera frame rotated by pitch about x, roll about z.
        R_cam_in_floor = rotation_x(-math.radians(pitch_deg)) @ rotation_z(math.radians(roll_deg))
        floor2cam_like = Transform(R_cam_in_floor, np.array([0.0, -height_m, 0.0]))  # cam2floor
        n_floor = np.array([0.0, -1.0, 0.0])  # floor plane in floor frame: -y = 0 -> n.p + 0
        # plane in the camera frame: n_c . p_c + d = 0 with n_c = R^T n_f, d = n_f . t
        R, t = floor2cam_like.R, floor2cam_like.t
        n_c = R.T @ n_floor
        d = float(n_floor @ t)
        return cls.from_plane(np.r_[n_c, d])

    @property
    def floor2cam(self) -> Transform:
        """The inverse transform, floor frame to left camera frame."""
        return self.cam2floor.inverse()

    @property
    def plane(self) -> NDArray[np.float64]:
        """Floor plane (4,) in the left camera frame, unit normal pointing down to the floor."""
        n = self.cam2floor.R.T @ np.array([0.0, 1.0, 0.0])
        return np.r_[n, -self.camera_height_m]

    @property
    def plane_up(self) -> NDArray[np.float64]:
        """The same plane with the unit normal pointing up (toward the camera's -y) and ``d`` the
        camera height: the convention of the studio's truth, ``rig.json`` and :mod:`pointloc.humans`."""
        return -self.plane

    @property
    def camera_height_m(self) -> float:
        """Height of the left camera's optical centre above the floor, metres."""
        return float(-self.cam2floor.t[1])

    @property
    def pitch_deg(self) -> float:
        """Downward tilt of the optical axis below the horizon, degrees."""
        z_in_floor = self.cam2floor.R @ np.array([0.0, 0.0, 1.0])
        return float(math.degrees(math.asin(np.clip(z_in_floor[1], -1.0, 1.0))))

    def to_floor(self, points_cam: ArrayLike) -> NDArray[np.float64]:
        """Points (N, 3) or (3,) from the left camera frame to the floor frame, metres."""
        return self.cam2floor.apply(points_cam)

    def floor_xz(self, points_cam: ArrayLike) -> NDArray[np.float64]:
        """Floor (X, Z) (N, 2) of left-camera points (N, 3): their foot points, metres."""
        return as_points(self.to_floor(points_cam))[:, [0, 2]]

    def height(self, points_cam: ArrayLike) -> NDArray[np.float64]:
        """Height (N,) above the floor of left-camera points (N, 3), metres."""
        return -as_points(self.to_floor(points_cam))[:, 1]

    def to_camera(self, xz: ArrayLike, height_m: ArrayLike = 0.0) -> NDArray[np.float64]:
        """Left-camera points (N, 3) of floor positions (N, 2) at ``height_m`` above the floor."""
        xz = as_points(xz, dim=2, name="xz")
        h = np.broadcast_to(np.asarray(height_m, dtype=np.float64), (len(xz),))
        return self.floor2cam.apply(np.column_stack([xz[:, 0], -h, xz[:, 1]]))

    def cam2robot(self, start_pose: Pose2D | None = None) -> Transform:
        """Transform from the left camera frame to the car's frame at ``start_pose``.

        The default start pose is the floor frame's origin facing +Z (the floor point below
        the left camera, facing the camera's forward direction).
        """
        pose = start_pose or Pose2D()
        return pose.robot2floor().inverse() @ self.cam2floor

    def rig2floor(self, rig: StereoRig) -> tuple[Transform, Transform]:
        """``(left2floor, right2floor)`` for a stereo rig whose left camera is this frame's."""
        return self.cam2floor, self.cam2floor @ rig.left2right.inverse()

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict: ``plane`` (a, b, c, d), ``camera_height_m``, ``pitch_deg``."""
        return {
            "plane": self.plane.tolist(),
            "camera_height_m": self.camera_height_m,
            "pitch_deg": self.pitch_deg,
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> "FloorFrame":
        """From a dict with a floor plane (see :func:`plane_from_dict`)."""
        return cls.from_plane(plane_from_dict(d))


def plane_from_dict(d: Any) -> NDArray[np.float64]:
    """Floor plane (4,) ``(a, b, c, d)`` from the usual JSON spellings.

    Accepts a list of 4 numbers; a dict with ``plane`` (4 numbers), ``floor_plane`` or
    ``floor`` (either of those forms, recursively); a dict with ``normal`` (3,) and ``d`` or
    ``offset``; or a dict with ``camera_height_m`` and optional ``pitch_deg``/``roll_deg``.

    Raises
    ------
    InputError
        If no plane can be read from ``d``.
    """
    if isinstance(d, (list, tuple, np.ndarray)):
        arr = np.asarray(d, dtype=np.float64).reshape(-1)
        if arr.shape == (4,):
            return arr
        raise InputError(f"a floor plane list must hold 4 numbers, got {arr.size}")
    if isinstance(d, dict):
        for key in ("plane", "floor_plane", "floor", "floor_plane_cam"):
            if key in d:
                return plane_from_dict(d[key])
        if "normal" in d:
            n = np.asarray(d["normal"], dtype=np.float64).reshape(-1)
            off = d.get("d", d.get("offset"))
            if n.shape == (3,) and off is not None:
                return np.r_[n, float(off)]
            if n.shape == (3,) and "point" in d:
                return np.r_[n, -float(n @ np.asarray(d["point"], dtype=np.float64))]
        if "camera_height_m" in d:
            ff = FloorFrame.from_height_tilt(
                float(d["camera_height_m"]), float(d.get("pitch_deg", 0.0)), float(d.get("roll_deg", 0.0))
            )
            return ff.plane
    raise InputError("no floor plane found (expected 'plane': [a, b, c, d], 'normal' and 'd', or 'camera_height_m')")


def load_floor(path: str | os.PathLike[str]) -> FloorFrame:
    """Floor frame from a JSON file holding a floor plane: a ``rig.json`` saved with a
    ``floor`` (or ``floor_plane``) key by :func:`pointloc.camera.save_rig`, a ``truth.json``, or
    a file with ``camera_height_m`` and ``pitch_deg`` (spellings: :func:`plane_from_dict`).

    Raises
    ------
    DataFileError
        When the file is missing, is not JSON, or holds no usable floor plane.
    """
    try:
        d = json.loads(open(path, encoding="utf-8").read())
    except OSError as e:
        raise DataFileError(path, f"cannot read ({e.strerror or e})") from None
    except (UnicodeDecodeError, json.JSONDecodeError) as e:
        raise DataFileError(path, f"not valid JSON ({e})") from None
    try:
        return FloorFrame.from_plane(plane_from_dict(d))
    except (InputError, DegenerateError) as e:
        raise DataFileError(path, str(e)) from None
