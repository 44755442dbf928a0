"""The LEGO NXT differential-drive car and its kinematics (chapter 7).

A two-wheel car: two NXT servo motors drive the wheels, a castor or skid holds the back. The
car moves in the **floor frame** (see :mod:`pointloc.robot.floor`), whose top view has X to the
right and Z forward; a :class:`Pose2D` is a position ``(x, z)`` in metres and a heading in
radians measured counter-clockwise (seen from above) from the +X axis, so a car facing +Z has
heading pi/2 and a positive turn is a turn to the left.

The car follows a course as a list of *steps*, each a turn in place followed by a straight
drive. A turn of ``phi`` radians rolls the right wheel forward by ``phi * track / 2`` and the
left wheel backward by the same arc; a drive of ``d`` metres rolls both wheels by ``d``. One
motor degree rolls a wheel by ``pi * diameter / 360 / gear_ratio`` metres.

Notebook: ``notebooks/07-robot-motion.ipynb``.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError
from ..transforms import Transform, rotation_y

__all__ = ["NxtCar", "Pose2D", "wrap_angle", "integrate_wheels"]

_PORTS = ("A", "B", "C")


def wrap_angle(angle: float) -> float:
    """``angle`` (radians) wrapped into [-pi, pi)."""
    return float((angle + math.pi) % (2 * math.pi) - math.pi)


@dataclass(frozen=True)
class Pose2D:
    """A pose on the floor.

    Parameters
    ----------
    x, z : float
        Position in the floor frame, metres (X right, Z forward in the top view).
    heading : float
        Direction the car faces, radians counter-clockwise from +X seen from above
        (pi/2 = facing +Z, the camera's forward direction).
    """

    x: float = 0.0
    z: float = 0.0
    heading: float = math.pi / 2

    @property
    def xz(self) -> NDArray[np.float64]:
        """Position (2,) in metres."""
        return np.array([self.x, self.z])

    @property
    def heading_deg(self) -> float:
        """Heading in degrees."""
        return math.degrees(self.heading)

    @property
    def direction(self) -> NDArray[np.float64]:
        """Unit forward vector (2,) in the floor's (X, Z)."""
        return np.array([math.cos(self.heading), math.sin(self.heading)])

    @classmethod
    def from_deg(cls, x: float, z: float, heading_deg: float = 90.0) -> "Pose2D":
        """From a position in metres and a heading in degrees."""
        return cls(float(x), float(z), math.radians(heading_deg))

    def robot2floor(self) -> Transform:
        """3D transform from the car's frame to the floor frame.

        The car's frame follows the camera convention: x to the car's right, y down, z the
        car's forward direction, origin on the floor at the car's centre.
        """
        # floor frame: x right, y down, z forward; heading pi/2 means the car's z is the floor z.
        # The car's yaw about the floor's y (down) axis: rotation_y(a) turns z toward x.
        yaw = math.pi / 2 - self.heading
        return Transform(rotation_y(yaw), np.array([self.x, 0.0, self.z]))

    def to_dict(self) -> dict[str, float]:
        """JSON-ready dict: ``x_m``, ``z_m``, ``heading_deg``."""
        return {"x_m": float(self.x), "z_m": float(self.z), "heading_deg": float(self.heading_deg)}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> "Pose2D":
        """Inverse of :meth:`to_dict`."""
        try:
            return cls.from_deg(float(d["x_m"]), float(d["z_m"]), float(d.get("heading_deg", 90.0)))
        except (KeyError, TypeError, ValueError) as e:
            raise InputError(f"pose dict needs x_m, z_m and heading_deg: {e}") from None


@dataclass(frozen=True)
class NxtCar:
    """Geometry and motor settings of a LEGO NXT two-wheel car.

    The defaults describe the usual NXT driving base: 56 mm x 26 mm tyres directly on the
    motor hubs, wheels 12 cm apart, left motor on port B, right motor on port C.

    Parameters
    ----------
    wheel_diameter_m : float
        Tyre diameter, metres (NXT 1.0 kit tyre: 0.056).
    track_width_m : float
        Distance between the two wheels' contact points, metres.
    left_port, right_port : str
        NXT output ports ("A", "B" or "C") of the left and right wheel motors.
    power : int
        Motor power (speed set-point of the firmware's speed regulation), 1..100.
    turn_power : int
        Power for turns in place, 1..100 (slower turns slip less).
    max_speed_deg_s : float
        Motor speed at power 100, degrees per second (the NXT motor does about 160 rpm
        unloaded at 9 V; 900 deg/s is a loaded, slightly tired battery figure).
    gear_ratio : float
        Motor degrees per wheel degree (1 when the wheel sits on the motor hub).
    reverse : bool
        True when the motors are mounted so that positive power drives the car backwards.
    radius_m : float
        Radius of the circle that contains the car seen from above, metres; the planner
        keeps the course at least this far (plus a margin) from every obstacle.
    """

    wheel_diameter_m: float = 0.056
    track_width_m: float = 0.12
    left_port: str = "B"
    right_port: str = "C"
    power: int = 75
    turn_power: int = 50
    max_speed_deg_s: float = 900.0
    gear_ratio: float = 1.0
    reverse: bool = False
    radius_m: float = 0.10

    def __post_init__(self) -> None:
        for name in ("wheel_diameter_m", "track_width_m", "max_speed_deg_s", "gear_ratio", "radius_m"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise InputError(f"NxtCar.{name} must be a positive number, got {v!r}")
        for name in ("left_port", "right_port"):
            if getattr(self, name) not in _PORTS:
                raise InputError(f"NxtCar.{name} must be one of A, B, C, got {getattr(self, name)!r}")
        if self.left_port == self.right_port:
            raise InputError("NxtCar.left_port and right_port must differ")
        for name in ("power", "turn_power"):
            v = getattr(self, name)
            if not (isinstance(v, int) and 1 <= v <= 100):
                raise InputError(f"NxtCar.{name} must be an integer in 1..100, got {v!r}")

    @property
    def metres_per_motor_deg(self) -> float:
        """Wheel arc per motor degree, metres."""
        return math.pi * self.wheel_diameter_m / 360.0 / self.gear_ratio

    def drive_motor_deg(self, distance_m: float) -> tuple[float, float]:
        """Motor degrees (left, right) that drive ``distance_m`` straight (negative = back)."""
        deg = distance_m / self.metres_per_motor_deg
        return deg, deg

    def turn_motor_deg(self, angle_rad: float) -> tuple[float, float]:
        """Motor degrees (left, right) that turn in place by ``angle_rad`` (positive = left)."""
        arc = angle_rad * self.track_width_m / 2.0
        deg = arc / self.metres_per_motor_deg
        return -deg, deg

    def motion_from_motor_deg(self, left_deg: float, right_deg: float) -> tuple[float, float]:
        """Forward distance (m) and heading change (rad) of wheel rotations in motor degrees."""
        al = left_deg * self.metres_per_motor_deg
        ar = right_deg * self.metres_per_motor_deg
        return (al + ar) / 2.0, (ar - al) / self.track_width_m

    def speed_m_s(self, power: int | None = None) -> float:
        """Nominal wheel speed at ``power`` (default :attr:`power`), metres per second."""
        p = self.power if power is None else power
        return self.max_speed_deg_s * abs(p) / 100.0 * self.metres_per_motor_deg

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict of the parameters."""
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> "NxtCar":
        """Inverse of :meth:`to_dict` (unknown keys are an error)."""
        known = set(cls.__dataclass_fields__)
        unknown = set(d) - known
        if unknown:
            raise InputError(f"unknown NxtCar parameter(s): {', '.join(sorted(unknown))}")
        return cls(**d)


def integrate_wheels(pose: Pose2D, arc_left_m: float, arc_right_m: float, track_width_m: float) -> Pose2D:
    """Pose after both wheels roll the given arcs at constant speed ratio (exact arc motion).

    Parameters
    ----------
    pose : Pose2D
        Pose before the motion.
    arc_left_m, arc_right_m : float
        Distances rolled by the left and right wheels, metres (negative = backwards).
    track_width_m : float
        Wheel separation, metres.
    """
    ds = (arc_left_m + arc_right_m) / 2.0
    dth = (arc_right_m - arc_left_m) / track_width_m
    th = pose.heading
    if abs(dth) < 1e-9:
        x = pose.x + ds * math.cos(th)
        z = pose.z + ds * math.sin(th)
    else:
        r = ds / dth
        x = pose.x + r * (math.sin(th + dth) - math.sin(th))
        z = pose.z - r * (math.cos(th + dth) - math.cos(th))
    return Pose2D(x, z, wrap_angle(th + dth))
