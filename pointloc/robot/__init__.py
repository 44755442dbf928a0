"""Robot motion: plan a course to the located object and drive a LEGO NXT car there (chapter 7).

The pointing report's robot "simply proceeds forward" by the estimated depth; its future work
was to turn toward the object first and chart a course. This package does that:

- :mod:`~pointloc.robot.car` -- the NXT two-wheel car (:class:`NxtCar`), floor poses
  (:class:`Pose2D`) and differential-drive kinematics;
- :mod:`~pointloc.robot.floor` -- the transform from the stereo rig's (left camera's) frame to
  the floor and to the car's start pose (:class:`FloorFrame`);
- :mod:`~pointloc.robot.obstacles` -- floor maps of obstacles (:class:`FloorMap`) from a file or
  from the scene's 3D points;
- :mod:`~pointloc.robot.scene_map` -- the obstacle map of a stereo pair (:func:`map_scene`:
  dense stereo, the table top, footprints of everything else, coloured blobs);
- :mod:`~pointloc.robot.planner` -- the report's straight drive (:func:`plan_straight`) and a
  course around obstacles (:func:`plan_course`, A* with the car's radius as clearance,
  smoothed), as :class:`Step` lists of turns, drives and motor degrees;
- :mod:`~pointloc.robot.robots` -- :class:`SimRobot` (seeded slip and motor noise) and
  :class:`NxtRobot` (nxt-python direct commands) behind one :class:`Robot` interface.

Typical use::

    from pointloc.robot import FloorMap, NxtCar, SimRobot, plan_course
    plan = plan_course((0.4, 2.0), FloorMap(circles=[[0.2, 1.0, 0.1]]), NxtCar(), standoff_m=0.25)
    result = SimRobot(seed=1).execute(plan)
    result.arrival_error_m

Notebook: ``notebooks/07-robot-motion.ipynb``.
"""
from .car import NxtCar, Pose2D, integrate_wheels, wrap_angle
from .floor import FloorFrame, load_floor, plane_from_dict
from .obstacles import (
    FloorMap,
    example_layout,
    floor_map_from_truth,
    load_obstacles,
    object_obstacles,
    obstacles_from_points,
    save_obstacles,
    segment_point_distance,
)
from .planner import (
    Plan,
    Step,
    drive_degrees,
    grid_astar,
    plan_course,
    plan_from_scene,
    plan_straight,
    steps_from_waypoints,
)
from .robots import Execution, Motion, NxtRobot, Robot, SimRobot
from .scene_map import Footprint, SceneMap, TableTop, find_table, map_scene, scene_points

__all__ = [
    "NxtCar",
    "Pose2D",
    "integrate_wheels",
    "wrap_angle",
    "FloorFrame",
    "plane_from_dict",
    "load_floor",
    "FloorMap",
    "example_layout",
    "floor_map_from_truth",
    "load_obstacles",
    "object_obstacles",
    "obstacles_from_points",
    "save_obstacles",
    "segment_point_distance",
    "Plan",
    "Step",
    "drive_degrees",
    "grid_astar",
    "plan_course",
    "plan_from_scene",
    "plan_straight",
    "steps_from_waypoints",
    "Execution",
    "Motion",
    "NxtRobot",
    "Robot",
    "SimRobot",
    "Footprint",
    "SceneMap",
    "TableTop",
    "find_table",
    "map_scene",
    "scene_points",
]
