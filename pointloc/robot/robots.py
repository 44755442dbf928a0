"""Robots behind one interface: a seeded simulator and a LEGO NXT through nxt-python
(chapter 7).

Both run a course the way the NXT does it: open loop, each motion (turn in place or straight
drive) a pair of tacho-limited motor moves that stop when the motor encoders have counted the
commanded degrees. Neither knows the true pose; each keeps a dead-reckoned (odometry) pose from
the encoder counts. The simulator also knows the truth: its wheels slip and its motors stop a
little off their targets, so its true pose drifts from the odometry the way a real car does.

- :class:`SimRobot` -- kinematics integrated in time steps; per motion and per wheel, a speed
  error (speed regulation is not perfect), a stop error of the tacho limit (motor noise, in
  degrees) and a slip (the fraction of the wheel's arc lost on the floor); all seeded.
- :class:`NxtRobot` -- direct commands to a brick (``nxt.brick.Brick``, from
  :meth:`NxtRobot.connect` over USB or Bluetooth, or built on any object with ``send``,
  ``recv`` and ``close``). Per motion it reads both motors' rotation counters
  (GET_OUTPUT_STATE, 0x06), starts both with a tacho limit (SET_OUTPUT_STATE, 0x04: mode
  ON|BRAKE|REGULATED, speed regulation, run state RUNNING), polls until both are idle, and
  reads the counters again. On any error or interrupt it brakes both motors (power 0, mode
  ON|BRAKE|REGULATED) before the error goes on.

Notebook: ``notebooks/07-robot-motion.ipynb``.
"""
from __future__ import annotations

import math
import time
from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import DeviceError, InputError
from .car import NxtCar, Pose2D, integrate_wheels
from .planner import Plan, Step, drive_degrees, steps_from_waypoints

__all__ = ["Motion", "Execution", "Robot", "SimRobot", "NxtRobot"]


@dataclass(frozen=True)
class Motion:
    """One executed motor move pair.

    Attributes
    ----------
    kind : str
        ``"turn"`` or ``"drive"``.
    commanded_deg : tuple of int
        Motor degrees (left, right) asked for.
    measured_deg : tuple of int
        Motor degrees (left, right) the encoders counted.
    """

    kind: str
    commanded_deg: tuple[int, int]
    measured_deg: tuple[int, int]


@dataclass(frozen=True)
class Execution:
    """The outcome of running a plan on a robot.

    Attributes
    ----------
    plan : Plan
    final_pose : Pose2D
        The simulator's true final pose, or the NXT's reported (odometry) pose.
    odometry_pose : Pose2D
        Dead-reckoned pose from the encoder counts.
    source : str
        ``"simulated"`` (``final_pose`` is the truth) or ``"odometry"``.
    trajectory : ndarray, shape (T, 3)
        ``(x, z, heading)`` along the way (metres, radians): true for the simulator,
        odometry after each motion for the NXT.
    motions : list of Motion
    """

    plan: Plan
    final_pose: Pose2D
    odometry_pose: Pose2D
    source: str
    trajectory: NDArray[np.float64]
    motions: list[Motion] = field(default_factory=list)

    @property
    def arrival_error_m(self) -> float:
        """Distance from the final position to the plan's goal point, metres."""
        return float(np.hypot(*(self.final_pose.xz - self.plan.goal_xz)))

    def arrival_error_to(self, true_target_xz: Any, along: str = "last-leg") -> float:
        """Distance from the final position to the goal point of the **true** target, metres.

        When the plan was made from a located (estimated) target, its goal point inherits the
        location error. The true goal is ``plan.standoff_m`` short of ``true_target_xz`` (2,)
        on a line through the true target:

        - ``"last-leg"``: the line from the course's last corner before the goal (the start
          for a one-leg course), i.e. where the car should have stopped had it known the true
          position and come the same way;
        - ``"heading"``: the line of the car's final heading, i.e. where it should stand to
          face the true target from the stand-off. This one also counts a final heading that
          is off the true target (a car that stops the stand-off from the true target but
          faces something else is not there);
        - ``"start"``: the line from the start pose (the goal point of a direct course).

        Raises
        ------
        InputError
            For an unknown ``along``.
        """
        t = np.asarray(true_target_xz, dtype=np.float64).reshape(2)
        if along == "heading":
            goal = t - self.plan.standoff_m * self.final_pose.direction
            return float(np.hypot(*(self.final_pose.xz - goal)))
        if along not in ("last-leg", "start"):
            raise InputError(f"along must be 'last-leg', 'heading' or 'start', got {along!r}")
        w = self.plan.waypoints
        prev = w[-2] if len(w) >= 2 else w[0]
        if along == "start":
            prev = self.plan.start_pose.xz
        d = t - prev
        n = float(np.hypot(*d))
        goal = prev.copy() if n <= self.plan.standoff_m else t - self.plan.standoff_m * d / n
        return float(np.hypot(*(self.final_pose.xz - goal)))

    @property
    def target_distance_m(self) -> float:
        """Distance from the final position to the target, metres."""
        return float(np.hypot(*(self.final_pose.xz - self.plan.target_xz)))

    @property
    def heading_error_deg(self) -> float:
        """Angle between the final heading and the direction to the target, degrees."""
        d = self.plan.target_xz - self.final_pose.xz
        if np.hypot(*d) < 1e-9:
            return 0.0
        err = math.atan2(d[1], d[0]) - self.final_pose.heading
        return math.degrees((err + math.pi) % (2 * math.pi) - math.pi)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict: ``final_pose``, ``odometry_pose``, ``arrival_error_m``..."""
        return {
            "source": self.source,
            "final_pose": self.final_pose.to_dict(),
            "odometry_pose": self.odometry_pose.to_dict(),
            "arrival_error_m": round(self.arrival_error_m, 5),
            "target_distance_m": round(self.target_distance_m, 5),
            "heading_error_deg": round(self.heading_error_deg, 3),
            "motions": [
                {"kind": m.kind, "commanded_deg": list(m.commanded_deg), "measured_deg": list(m.measured_deg)}
                for m in self.motions
            ],
        }


class Robot(ABC):
    """A differential-drive car that runs motor moves and keeps an odometry pose.

    Subclasses implement :meth:`move_wheels` and :meth:`stop`. Use as a context manager to
    :meth:`close` the robot at the end.
    """

    source = "odometry"

    def __init__(self, car: NxtCar | None = None, pose: Pose2D | None = None) -> None:
        self.car = car or NxtCar()
        self.odometry = pose or Pose2D()
        self.motions: list[Motion] = []
        self._odo_track: list[tuple[float, float, float]] = [(self.odometry.x, self.odometry.z, self.odometry.heading)]

    # -- to implement -------------------------------------------------------------------
    @abstractmethod
    def move_wheels(self, left_deg: int, right_deg: int, power: int) -> tuple[int, int]:
        """Turn the left and right motors by the given degrees at ``power``; return the
        degrees the encoders counted (left, right)."""

    @abstractmethod
    def stop(self) -> None:
        """Brake both motors now."""

    def close(self) -> None:
        """Release the robot (default: nothing)."""

    # -- shared -------------------------------------------------------------------------
    def reset(self, pose: Pose2D) -> None:
        """Set the odometry (and for a simulator, the true pose) to ``pose``."""
        self.odometry = pose
        self.motions = []
        self._odo_track = [(pose.x, pose.z, pose.heading)]

    @property
    def pose(self) -> Pose2D:
        """The robot's best pose: the truth for a simulator, odometry otherwise."""
        return self.odometry

    def trajectory(self) -> NDArray[np.float64]:
        """Poses (T, 3) ``(x, z, heading)`` visited so far (odometry after each motion)."""
        return np.asarray(self._odo_track)

    def _run(self, kind: str, left: int, right: int, power: int) -> None:
        if left == 0 and right == 0:
            return
        ml, mr = self.move_wheels(int(left), int(right), int(power))
        mpd = self.car.metres_per_motor_deg
        self.odometry = integrate_wheels(self.odometry, ml * mpd, mr * mpd, self.car.track_width_m)
        self.motions.append(Motion(kind, (int(left), int(right)), (int(ml), int(mr))))
        self._odo_track.append((self.odometry.x, self.odometry.z, self.odometry.heading))

    def turn(self, angle_rad: float) -> None:
        """Turn in place by ``angle_rad`` (positive = left)."""
        tl, tr = self.car.turn_motor_deg(angle_rad)
        self._guarded(lambda: self._run("turn", round(tl), round(tr), self.car.turn_power))

    def drive(self, distance_m: float) -> None:
        """Drive straight by ``distance_m`` metres (negative = backwards)."""
        dl, dr = self.car.drive_motor_deg(distance_m)
        self._guarded(lambda: self._run("drive", round(dl), round(dr), self.car.power))

    def _guarded(self, fn: Callable[[], None]) -> None:
        try:
            fn()
        except BaseException:
            self._safe_stop()
            raise

    def _safe_stop(self) -> None:
        try:
            self.stop()
        except Exception:  # the link may be what failed; the first error is the one to report
            pass

    def execute(self, plan: Plan, correct: bool = True) -> Execution:
        """Run ``plan`` from its start pose and report where the car ended.

        Parameters
        ----------
        plan : Plan
        correct : bool
            True (default): before each step, recompute its turn and drive from the odometry
            pose toward the step's waypoint, so the motor stop errors that the encoders
            counted are taken back (slip, which the encoders do not see, is not). False:
            send ``plan.steps`` exactly as planned. The report's straight drive (method
            ``"straight"``) is always sent as planned.

        Returns
        -------
        Execution

        Notes
        -----
        On an error or a KeyboardInterrupt the motors are braked and the exception goes on.
        """
        self.reset(plan.start_pose)

        def run_step(s: Step) -> None:
            self._run("turn", *s.turn_motor_deg, self.car.turn_power)
            self._run("drive", *s.drive_motor_deg, self.car.power)

        def run_all() -> None:
            if not correct or plan.method == "straight":
                for s in plan.steps:
                    run_step(s)
                return
            for b in plan.waypoints[1:]:
                for s in steps_from_waypoints(np.vstack([self.odometry.xz, b]), self.odometry, self.car):
                    self._run("turn", *s.turn_motor_deg, self.car.turn_power)
                    # the encoders counted where the turn stopped: aim the drive from there
                    self._run("drive", *drive_degrees(self.odometry, b, self.car), self.car.power)
            if plan.face_target:
                for s in steps_from_waypoints(self.odometry.xz[None], self.odometry, self.car,
                                              face_xz=plan.target_xz):
                    run_step(s)

        self._guarded(run_all)
        return Execution(plan, self.pose, self.odometry, self.source, self.trajectory(), list(self.motions))

    def __enter__(self) -> "Robot":
        return self

    def __exit__(self, exc_type: Any, exc: Any, tb: Any) -> None:
        if exc_type is not None:
            self._safe_stop()
        self.close()


class SimRobot(Robot):
    """Simulated NXT car: differential-drive kinematics with slip and motor noise, seeded.

    Each motion (a pair of tacho-limited moves) is integrated in time steps of ``dt``. Both
    motors follow the firmware's speed regulation: a common speed (the set-point times a
    random factor) plus, per motor, a tracking error in degrees that wanders about zero (an
    Ornstein-Uhlenbeck process with standard deviation ``track_noise_deg`` and correlation
    time ``track_tau_s``), which bends the path a little while the wheels turn. Each motor
    stops ``N(0, motor_noise_deg)`` degrees off its tacho limit (the encoder counts that, so
    the odometry knows it). On the floor each wheel loses a fraction ``N(slip, slip_sd)`` of
    its arc (the odometry does not know that).

    Parameters
    ----------
    car : NxtCar, optional
    pose : Pose2D, optional
        Start pose (true and odometry).
    slip : float
        Mean fraction of a wheel's arc lost to slip on the floor (0.002 = 0.2 %, what is left
        after calibrating the wheel diameter on the same kind of floor).
    slip_sd : float
        Standard deviation of the slip fraction, per wheel and motion.
    motor_noise_deg : float
        Standard deviation of where a tacho-limited move stops, motor degrees.
    speed_sd : float
        Relative error of the common speed, per motion (changes only the duration).
    track_noise_deg : float
        Standard deviation of each motor's speed-regulation tracking error, motor degrees.
    track_tau_s : float
        Correlation time of the tracking error, seconds.
    seed : int or numpy.random.Generator
        Randomness of the slip and noise.
    dt : float
        Integration time step, seconds.
    """

    source = "simulated"

    #: Longest single motion simulated, seconds (a 10 m drive at the default power takes ~30 s).
    MAX_MOTION_S = 600.0

    def __init__(
        self,
        car: NxtCar | None = None,
        pose: Pose2D | None = None,
        slip: float = 0.002,
        slip_sd: float = 0.0005,
        motor_noise_deg: float = 1.0,
        speed_sd: float = 0.02,
        track_noise_deg: float = 1.5,
        track_tau_s: float = 0.3,
        seed: int | np.random.Generator = 0,
        dt: float = 0.01,
    ) -> None:
        super().__init__(car, pose)
        for name, v in (("slip", slip), ("slip_sd", slip_sd), ("motor_noise_deg", motor_noise_deg),
                        ("speed_sd", speed_sd), ("track_noise_deg", track_noise_deg)):
            if not (math.isfinite(v) and v >= 0):
                raise InputError(f"SimRobot {name} must be >= 0, got {v!r}")
        if not (0 <= slip < 0.5 and dt > 0 and track_tau_s > 0):
            raise InputError("SimRobot needs slip in [0, 0.5), dt > 0 and track_tau_s > 0")
        self.slip, self.slip_sd = float(slip), float(slip_sd)
        self.motor_noise_deg, self.speed_sd, self.dt = float(motor_noise_deg), float(speed_sd), float(dt)
        self.track_noise_deg, self.track_tau_s = float(track_noise_deg), float(track_tau_s)
        self.rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
        self.true_pose = self.odometry
        self.time_s = 0.0
        self._track: list[tuple[float, float, float]] = [(self.true_pose.x, self.true_pose.z, self.true_pose.heading)]

    def reset(self, pose: Pose2D) -> None:
        super().reset(pose)
        self.true_pose = pose
        self._track = [(pose.x, pose.z, pose.heading)]

    @property
    def pose(self) -> Pose2D:
        """The true pose."""
        return self.true_pose

    def trajectory(self) -> NDArray[np.float64]:
        """True poses (T, 3) ``(x, z, heading)`` at every integration step."""
        return np.asarray(self._track)

    def move_wheels(self, left_deg: int, right_deg: int, power: int) -> tuple[int, int]:
        cmd = np.array([left_deg, right_deg], dtype=np.float64)
        sign = np.sign(cmd)
        extent = np.abs(cmd) + self.rng.normal(0.0, self.motor_noise_deg, 2)
        extent = np.where(sign == 0, 0.0, np.maximum(extent, 0.0))  # a stop error never reverses
        speed = self.car.max_speed_deg_s * abs(power) / 100.0 * max(0.2, 1.0 + self.rng.normal(0.0, self.speed_sd))
        grip = 1.0 - np.clip(self.rng.normal(self.slip, self.slip_sd, 2), 0.0, 0.5)
        mpd, track = self.car.metres_per_motor_deg, self.car.track_width_m
        duration = float(extent.max()) / speed
        if not duration <= self.MAX_MOTION_S:
            raise InputError(f"a motion of {max(abs(left_deg), abs(right_deg))} motor degrees would take "
                             f"{duration:.3g} s; the simulator runs motions up to {self.MAX_MOTION_S:g} s")
        n = max(1, int(math.ceil(duration / self.dt)))
        a = math.exp(-self.dt / self.track_tau_s)
        kick = self.track_noise_deg * math.sqrt(1.0 - a * a)
        err = self.rng.normal(0.0, self.track_noise_deg, 2) * (extent > 0)
        prev = np.zeros(2)
        for k in range(1, n + 1):
            if k < n:
                err = a * err + kick * self.rng.normal(0.0, 1.0, 2)
                # regulated position: nominal ramp plus tracking error, never past the stop
                pos = np.clip(extent * (k / n) + err * np.minimum(1.0, extent), 0.0, extent)
            else:
                pos = extent
            arcs = sign * (pos - prev) * mpd * grip
            prev = pos
            self.true_pose = integrate_wheels(self.true_pose, arcs[0], arcs[1], track)
            self._track.append((self.true_pose.x, self.true_pose.z, self.true_pose.heading))
        self.time_s += n * self.dt
        enc = np.round(sign * extent).astype(int)
        return int(enc[0]), int(enc[1])

    def stop(self) -> None:
        """Nothing is moving between motions in the simulator."""


class NxtRobot(Robot):
    """A LEGO NXT car driven with direct commands through nxt-python.

    Parameters
    ----------
    brick : nxt.brick.Brick or object
        A connected brick, or any object with ``send(bytes)``, ``recv() -> bytes`` and
        ``close()`` (wrapped in ``nxt.brick.Brick``).
    car : NxtCar, optional
    pose : Pose2D, optional
        Start pose of the odometry.
    sleep : callable
        ``sleep(seconds)`` between polls (``time.sleep``; tests pass a fake).
    poll_s : float
        Polling period while the motors run, seconds.
    timeout_s : float, optional
        Longest wait for one motion; default three times its nominal duration plus 2 s.
    """

    def __init__(
        self,
        brick: Any,
        car: NxtCar | None = None,
        pose: Pose2D | None = None,
        sleep: Callable[[float], None] = time.sleep,
        poll_s: float = 0.05,
        timeout_s: float | None = None,
    ) -> None:
        super().__init__(car, pose)
        nxt = _import_nxt()
        if not hasattr(brick, "set_output_state"):
            brick = nxt["brick"].Brick(brick)
        self.brick = brick
        self._nxt = nxt
        self.sleep = sleep
        self.poll_s = float(poll_s)
        self.timeout_s = timeout_s
        self._ports = (nxt["motor"].Port[self.car.left_port], nxt["motor"].Port[self.car.right_port])

    @classmethod
    def connect(
        cls, car: NxtCar | None = None, backends: list[str] | None = None, name: str | None = None,
        host: str | None = None, **kwargs: Any,
    ) -> "NxtRobot":
        """Find a brick over USB or Bluetooth (``nxt.locator.find``) and wrap it.

        Parameters
        ----------
        backends : list of str, optional
            nxt-python backends to try (default: ``usb`` then ``bluetooth``).
        name, host : str, optional
            Brick name or Bluetooth address to match.
        **kwargs
            Passed to :class:`NxtRobot`.

        Raises
        ------
        DeviceError
            When nxt-python is missing or no brick answers.
        """
        nxt = _import_nxt()
        locator = nxt["locator"]
        try:
            brick = locator.find(backends=backends, name=name, host=host)
        except locator.BrickNotFoundError:
            raise DeviceError("no NXT brick found over USB or Bluetooth (is it on, connected and "
                              "paired, and may this user open the device?)") from None
        except Exception as e:  # USB/Bluetooth stack errors (permissions, missing libusb)
            raise DeviceError(f"no NXT brick found over USB or Bluetooth ({type(e).__name__}: {e})") from None
        return cls(brick, car, **kwargs)

    # -- direct commands ------------------------------------------------------------------
    def _rotation(self, port: Any) -> tuple[int, Any]:
        state = self.brick.get_output_state(port)
        return int(state[9]), state[5]  # rotation_count, run_state

    def _set(self, port: Any, power: int, limit: int) -> None:
        m = self._nxt["motor"]
        self.brick.set_output_state(port, int(power), m.Mode.ON | m.Mode.BRAKE | m.Mode.REGULATED,
                                    m.RegulationMode.SPEED, 0, m.RunState.RUNNING, int(limit))

    def move_wheels(self, left_deg: int, right_deg: int, power: int) -> tuple[int, int]:
        m = self._nxt["motor"]
        direction = -1 if self.car.reverse else 1
        cmds = list(zip(self._ports, (left_deg, right_deg)))
        try:
            start = [self._rotation(p)[0] for p, _ in cmds]
            for p, deg in cmds:
                if deg != 0:
                    self._set(p, direction * int(math.copysign(abs(power), deg)), abs(deg))
            longest = max(abs(left_deg), abs(right_deg))
            timeout = self.timeout_s
            if timeout is None:
                timeout = 3.0 * longest / (self.car.max_speed_deg_s * abs(power) / 100.0) + 2.0
            polls = max(1, int(math.ceil(timeout / self.poll_s)))
            now = start
            for _ in range(polls):
                self.sleep(self.poll_s)
                states = [self._rotation(p) for p, _ in cmds]
                now = [s[0] for s in states]
                finished = all(
                    deg == 0 or st[1] == m.RunState.IDLE or abs(n - s0) >= abs(deg)
                    for (p, deg), st, n, s0 in zip(cmds, states, now, start)
                )
                if finished:
                    break
            else:
                raise DeviceError(f"NXT motors did not finish a {longest} degree move in {timeout:.1f} s "
                                  "(blocked wheel or flat battery?)")
        except self._nxt["error"].ProtocolError as e:
            raise DeviceError(f"NXT brick: {e}") from e
        except OSError as e:
            raise DeviceError(f"NXT link failed: {e}") from e
        return direction * (now[0] - start[0]), direction * (now[1] - start[1])

    def stop(self) -> None:
        """Brake both motors: power 0, mode ON|BRAKE|REGULATED, speed regulation, no limit."""
        for p in self._ports:
            self._set(p, 0, 0)

    def close(self) -> None:
        """Let both motors coast (mode IDLE) and close the connection."""
        m = self._nxt["motor"]
        try:
            for p in self._ports:
                self.brick.set_output_state(p, 0, m.Mode.IDLE, m.RegulationMode.IDLE, 0, m.RunState.IDLE, 0)
        except Exception:
            pass
        finally:
            self.brick.close()


def _import_nxt() -> dict[str, Any]:
    try:
        import nxt.brick
        import nxt.error
        import nxt.locator
        import nxt.motor
    except ImportError as e:  # pragma: no cover - nxt-python is installed with the devices extra
        raise DeviceError(f"nxt-python is not installed ({e}); pip install 'pointloc[devices]'") from None
    return {"brick": nxt.brick, "error": nxt.error, "locator": nxt.locator, "motor": nxt.motor}
