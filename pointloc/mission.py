"""The whole mission (pipeline layer): locate the pointed-at object, chart a course, drive.

:func:`run_mission` chains chapter 2-5 (:func:`pointloc.pipeline.locate`: face, eye, fingertip,
line of sight, the match on the epipolar line, triangulation) and chapter 7 (the floor under
the rig, an obstacle map, :func:`pointloc.robot.plan_from_scene`, a simulated or NXT robot).

The floor plane under the rig is part of the set-up's calibration (the cameras' height and
tilt, measured once, like the report's calibration): it is given as an argument, or read from
a ``floor`` entry ``[a, b, c, d]`` of the rig file (:func:`pointloc.robot.load_floor`). Estimating it
from the webcam pair itself is not done: on the studio's pointing scenes SGBM finds too little
of the floor and the lowest plane found is the table top, which would send the robot to the
wrong place. Obstacles are the other objects the locate step found near the line of sight and
the pointing person (a circle under the triangulated eye). Objects that the locate step did not
segment are NOT in the map: a map built from dense stereo points
(:func:`pointloc.robot.obstacles_from_points`) was tried on ``pointing-30`` and is not yet
reliable (it misses table legs and sometimes blocks every course), so it is not the default.
Pass ``obstacles=`` to add a known map.

Used by ``pointloc run`` and ``pointloc demo``. Notebook: ``notebooks/07-robot-motion.ipynb``.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .camera import StereoRig
from .errors import InputError
from .pipeline import LocateResult, locate
from .robot import Execution, FloorFrame, FloorMap, NxtCar, Plan, Robot, SimRobot, object_obstacles, plan_from_scene

__all__ = ["MissionResult", "run_mission", "PERSON_RADIUS_M"]

#: Radius of the floor circle the pointing person occupies, metres.
PERSON_RADIUS_M = 0.3


@dataclass
class MissionResult:
    """Outcome of :func:`run_mission`.

    Attributes
    ----------
    status : str
        ``"ok"`` when the robot drove, else the locate status (``no-face``, ``no-eye``,
        ``no-hand``, ``no-target``).
    located : LocateResult
    floor : ndarray, shape (4,) or None
        Floor plane ``a x + b y + c z + d = 0`` in the left camera frame (normal up), metres.
    floor_source : str
        Where the floor came from (``"given"``).
    plan : Plan or None
    floor_map : FloorMap or None
    execution : Execution or None
    timing_ms : dict
        Milliseconds per stage (``locate``, ``floor``, ``plan``, ``drive``, ``total``).
    """

    status: str
    located: LocateResult
    floor: NDArray[np.float64] | None = None
    floor_source: str = ""
    plan: Plan | None = None
    floor_map: FloorMap | None = None
    execution: Execution | None = None
    timing_ms: dict[str, float] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict: ``status``, ``locate``, ``floor``, ``plan`` (with ``steps``),
        ``goal_m``, ``final_pose``, ``arrival_error_m``, ``timing_ms``."""
        out: dict[str, Any] = {
            "status": self.status,
            "locate": self.located.to_dict(),
            "floor": None if self.floor is None else [float(v) for v in self.floor],
            "floor_source": self.floor_source,
            "timing_ms": {k: round(float(v), 3) for k, v in self.timing_ms.items()},
        }
        if self.plan is not None:
            pd = self.plan.to_dict()
            out["plan"] = pd
            out["steps"] = pd["steps"]
            out["goal_m"] = pd["goal_m"]
        if self.execution is not None:
            ed = self.execution.to_dict()
            out["final_pose"] = ed["final_pose"]
            out["arrival_error_m"] = ed["arrival_error_m"]
            out["drive"] = ed
        return out


def run_mission(
    left: ArrayLike,
    right: ArrayLike,
    rig: StereoRig,
    floor: ArrayLike,
    robot: Robot | None = None,
    car: NxtCar | None = None,
    standoff_m: float = 0.25,
    straight: bool = False,
    seed: int = 0,
    obstacles: FloorMap | None = None,
    **locate_kwargs: Any,
) -> MissionResult:
    """Locate the object pointed at, plan a course to it and drive there.

    Parameters
    ----------
    left, right : ndarray, uint8, shape (H, W, 3)
        The stereo pair (RGB).
    rig : StereoRig
        Its calibration.
    floor : array_like, shape (4,)
        Floor plane ``[a, b, c, d]`` in the left camera frame (unit normal up, toward the
        camera's -y; ``d`` = camera height), metres.
    robot : Robot, optional
        Where to drive (default: a :class:`~pointloc.robot.SimRobot` seeded with ``seed``).
    car : NxtCar, optional
        The car's parameters (default NXT values).
    standoff_m : float
        Stop this far short of the target, metres.
    straight : bool
        The report's baseline (drive straight ahead by the depth) instead of a planned course.
    seed : int
        Seed of the simulator.
    obstacles : FloorMap, optional
        Known obstacles (floor frame of :class:`~pointloc.robot.FloorFrame`), added to the map.
    **locate_kwargs
        Passed to :func:`pointloc.pipeline.locate`.

    Returns
    -------
    MissionResult
    """
    t_all = time.perf_counter()
    timing: dict[str, float] = {}
    car = car or NxtCar()
    t0 = time.perf_counter()
    res = locate(left, right, rig, **locate_kwargs)
    timing["locate"] = (time.perf_counter() - t0) * 1e3
    out = MissionResult(res.status, res, timing_ms=timing)
    if res.status != "ok" or res.target is None:
        timing["total"] = (time.perf_counter() - t_all) * 1e3
        return out
    t0 = time.perf_counter()
    plane = np.asarray(floor, dtype=np.float64).reshape(-1)
    if plane.shape != (4,) or not np.all(np.isfinite(plane)):
        raise InputError(f"floor must be 4 finite numbers a, b, c, d, got {np.shape(floor)}")
    out.floor_source = "given"
    out.floor = plane
    frame = FloorFrame.from_plane(plane)
    timing["floor"] = (time.perf_counter() - t0) * 1e3

    t0 = time.perf_counter()
    target = np.asarray(res.target["position_m"], dtype=np.float64)
    others = [np.asarray(c["position_m"], dtype=np.float64) for c in res.candidates
              if c.get("position_m") is not None
              and np.linalg.norm(np.asarray(c["position_m"], dtype=np.float64) - target) > 0.05]
    fmap = object_obstacles(np.array(others), frame) if others else FloorMap()
    if res.eye_m is not None:
        fmap = fmap + object_obstacles(np.asarray(res.eye_m, dtype=np.float64)[None], frame, PERSON_RADIUS_M)
    if obstacles is not None:
        fmap = fmap + obstacles
    plan, fmap = plan_from_scene(target, frame, obstacles=fmap, car=car, standoff_m=standoff_m,
                                 straight=straight)
    out.plan, out.floor_map = plan, fmap
    timing["plan"] = (time.perf_counter() - t0) * 1e3

    t0 = time.perf_counter()
    robot = robot or SimRobot(car, seed=seed)
    out.execution = robot.execute(plan)
    timing["drive"] = (time.perf_counter() - t0) * 1e3
    timing["total"] = (time.perf_counter() - t_all) * 1e3
    return out

