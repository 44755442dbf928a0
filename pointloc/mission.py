"""The whole mission (pipeline layer): locate the pointed-at object, chart a course, drive.

:func:`run_mission` chains chapter 2-5 (:func:`pointloc.pipeline.locate`: face, eye, fingertip,
line of sight, the match on the epipolar line, triangulation) and chapter 7 (the floor under
the rig, an obstacle map, :func:`pointloc.robot.plan_from_scene`, a simulated or NXT robot).

The floor plane under the rig is part of the set-up's calibration (the cameras' height and
tilt, measured once, like the report's calibration): it is given as an argument, or read from
a ``floor`` entry ``[a, b, c, d]`` of the rig file (:func:`pointloc.robot.load_floor`). Estimating it
from the webcam pair itself is not done: on the studio's pointing scenes SGBM finds too little
of the floor and the lowest plane found is the table top, which would send the robot to the
wrong place.

The obstacle map comes from the two images and the rig only
(:func:`pointloc.robot.map_scene`): dense stereo points projected to the floor, the table top
found and taken off (the car passes under it; its legs are circles at its corners), every
other thing seen taken to reach the floor, clustered, and each cluster a footprint circle from
its width and depth; coloured blobs matched in both images add stand-sized circles; the
pointing person is also a circle under the triangulated eye. The target is taken off the map.
Pass ``obstacles=`` to add a known map. :func:`true_floor_map` is the evaluation's map of the
true obstacles of a studio pointing trial (never used to plan).

Used by ``pointloc run`` and ``pointloc demo``. Notebook: ``notebooks/07-robot-motion.ipynb``.
"""
from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .camera import StereoRig
from .errors import InputError
from .pipeline import LocateResult, locate
from .robot import (
    Execution,
    FloorFrame,
    FloorMap,
    NxtCar,
    Plan,
    Robot,
    SceneMap,
    SimRobot,
    floor_map_from_truth,
    map_scene,
    object_obstacles,
    plan_from_scene,
)

__all__ = ["MissionResult", "run_mission", "true_floor_map", "evaluate_scene_map", "PERSON_RADIUS_M"]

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
    scene_map : SceneMap or None
        The obstacle map built from the images (footprints, table top), before the person
        circle and any known obstacles were added.
    timing_ms : dict
        Milliseconds per stage (``locate``, ``floor``, ``map``, ``plan``, ``drive``, ``total``).
    """

    status: str
    located: LocateResult
    floor: NDArray[np.float64] | None = None
    floor_source: str = ""
    plan: Plan | None = None
    floor_map: FloorMap | None = None
    execution: Execution | None = None
    scene_map: SceneMap | None = None
    timing_ms: dict[str, float] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict: ``status``, ``locate``, ``floor``, ``plan`` (with ``steps``),
        ``goal_m``, ``final_pose``, ``arrival_error_m``, ``scene_map`` (footprints and table
        tops of the image map), ``timing_ms``."""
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
        if self.scene_map is not None:
            out["scene_map"] = self.scene_map.to_dict()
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
    map_obstacles: bool = True,
    allow_nearer: bool = True,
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
    map_obstacles : bool
        Build the obstacle map from the images (:func:`pointloc.robot.map_scene`); False keeps
        only the person circle and ``obstacles``.
    allow_nearer : bool
        When the stand-off circle cannot be reached, stop at the reachable point nearest the
        target (:func:`pointloc.robot.plan_course`) instead of raising DegenerateError.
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
    fmap = FloorMap()
    if map_obstacles:
        out.scene_map = map_scene(left, right, rig, frame, target_m=target)
        fmap = out.scene_map.floor_map
    timing["map"] = (time.perf_counter() - t0) * 1e3
    t0 = time.perf_counter()
    others = [np.asarray(c["position_m"], dtype=np.float64) for c in res.candidates
              if c.get("position_m") is not None
              and np.linalg.norm(np.asarray(c["position_m"], dtype=np.float64) - target) > 0.05]
    if others:
        fmap = fmap + object_obstacles(np.array(others), frame)
    if res.eye_m is not None:
        fmap = fmap + object_obstacles(np.asarray(res.eye_m, dtype=np.float64)[None], frame, PERSON_RADIUS_M)
    if obstacles is not None:
        fmap = fmap + obstacles
    plan, fmap = plan_from_scene(target, frame, obstacles=fmap, car=car, standoff_m=standoff_m,
                                 straight=straight, **({} if straight else {"allow_nearer": allow_nearer}))
    out.plan, out.floor_map = plan, fmap
    timing["plan"] = (time.perf_counter() - t0) * 1e3

    t0 = time.perf_counter()
    robot = robot or SimRobot(car, seed=seed)
    out.execution = robot.execute(plan)
    timing["drive"] = (time.perf_counter() - t0) * 1e3
    timing["total"] = (time.perf_counter() - t_all) * 1e3
    return out



def true_floor_map(truth: dict[str, Any], table_legs: bool = True) -> tuple[FloorFrame, NDArray[np.float64], FloorMap]:
    """The TRUE obstacles of a studio pointing trial, for evaluation only (never to plan).

    :func:`pointloc.robot.floor_map_from_truth` (the objects that reach the floor, with their
    stands, and the person) plus, with ``table_legs``, the table's legs, which the truth does
    not list: the scene is rebuilt, without rendering, from the seed and parameters in the
    truth's ``studio`` entry (:func:`pointloc.studio.scenes.pointing.build_scene`), and each leg
    is a circle of its half diagonal.

    Returns
    -------
    floor : FloorFrame
    target_xz : ndarray, shape (2,)
        Floor position of the true target, metres.
    floor_map : FloorMap
        The true obstacles, floor frame, metres.
    """
    floor, target_xz, fmap = floor_map_from_truth(truth)
    studio = truth.get("studio")
    if table_legs and studio and studio.get("family") == "pointing":
        legs = _table_legs(int(studio["seed"]), json.dumps(studio.get("params", {}), sort_keys=True))
        if len(legs):
            xz = floor.floor_xz(legs[:, :3])
            fmap = fmap + FloorMap(np.column_stack([xz, legs[:, 3]]))
    return floor, target_xz, fmap


@lru_cache(maxsize=64)
def _table_legs(seed: int, params_json: str) -> NDArray[np.float64]:
    """Table legs (K, 4) of a rebuilt pointing scene: centre in the left camera frame (m) and
    the leg's half diagonal (m)."""
    from .studio.scenes.pointing import build_scene

    ps = build_scene(seed, **json.loads(params_json))
    legs = []
    for p in ps.scene.objects:
        size = getattr(p, "size", None)
        if p.label == "table" and size is not None and size[1] > 0.1:  # a leg, not the top
            legs.append([*ps.world2left.apply(p.pose.t), float(np.hypot(size[0], size[2]) / 2)])
    return np.asarray(legs, dtype=np.float64).reshape(-1, 4)


def evaluate_scene_map(floor_map: FloorMap | SceneMap, truth: dict[str, Any], tolerance_m: float = 0.03,
                       target_xz: ArrayLike | None = None) -> list[dict[str, Any]]:
    """Check an image-built obstacle map against a pointing trial's truth (evaluation only).

    Every true obstacle of :func:`true_floor_map` except the target -- the objects that reach
    the floor (on stands), the table legs and the person -- is ``found`` when its true floor
    position lies within ``tolerance_m`` of a circle of the map (it is on the map), and its
    floor position error is the distance from its true floor position to the nearest circle
    centre.

    Parameters
    ----------
    floor_map : FloorMap or SceneMap
        The map the course was planned on (``MissionResult.floor_map``: the image map, the
        person circle and any known obstacles) or the image map alone
        (``MissionResult.scene_map``).
    truth : dict
        The trial's ground truth.
    tolerance_m : float
        Slack of the coverage test, metres.
    target_xz : array_like, shape (2,), optional
        The located target's floor position: a true obstacle within 0.11 m of it is the
        object the car was sent to (a location error), marked ``"located-target"`` and not
        counted.

    Returns
    -------
    list of dict
        One per true obstacle: ``kind`` (``"object"``, ``"leg"``, ``"person"``,
        ``"located-target"``), ``label``, ``xz_m``, ``found`` (bool), ``error_m`` (float; inf on
        an empty map).
    """
    floor = FloorFrame.from_plane(truth["floor"])
    rows: list[tuple[str, str, NDArray[np.float64]]] = []
    for o in truth["objects"]:
        if o["id"] != truth["target_id"] and o.get("support", "stand") == "stand":
            rows.append(("object", f"{o['color_name']} {o['label']}", floor.floor_xz(np.asarray(o["position_m"])[None])[0]))
    person = truth.get("person", {}).get("floor_position_m")
    if person is not None:
        rows.append(("person", "person", floor.floor_xz(np.asarray(person, dtype=np.float64)[None])[0]))
    _, _, full = true_floor_map(truth)
    _, _, no_legs = true_floor_map(truth, table_legs=False)
    for c in full.circles[len(no_legs.circles):]:
        rows.append(("leg", "table leg", c[:2].copy()))
    circles = floor_map.floor_map.circles if isinstance(floor_map, SceneMap) else floor_map.circles
    txz = None if target_xz is None else np.asarray(target_xz, dtype=np.float64).reshape(2)
    out = []
    for kind, label, xz in rows:
        if txz is not None and kind == "object" and float(np.hypot(*(xz - txz))) < 0.11:
            kind = "located-target"
        if len(circles):
            d = np.hypot(circles[:, 0] - xz[0], circles[:, 1] - xz[1])
            found, err = bool(np.any(d - circles[:, 2] <= tolerance_m)), float(d.min())
        else:
            found, err = False, math.inf
        out.append({"kind": kind, "label": label, "xz_m": [float(v) for v in xz], "found": found, "error_m": err})
    return out
