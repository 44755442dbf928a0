"""Course planning on the floor: the report's straight drive and an obstacle-avoiding course
(chapter 7).

The pointing report's robot "simply proceeds forward" by the estimated depth:
:func:`plan_straight` reproduces that baseline. :func:`plan_course` turns toward the target,
drives, and stops ``standoff_m`` short of it, going around the obstacles of a
:class:`~pointloc.robot.obstacles.FloorMap`:

1. if the straight segment from the start to the goal point (the target less the stand-off,
   on the line from the start) keeps the clearance, that segment is the course;
2. otherwise A* on an 8-connected grid of ``cell_m`` cells searches from the start to the
   stand-off circle around the target. A cell is free when its centre is at least
   ``clearance + 0.71 cell_m`` from every obstacle, so every grid segment between two free
   centres keeps the clearance exactly (the distance to the obstacles is 1-Lipschitz);
3. the grid path is smoothed by shortcutting: from each kept vertex the farthest later vertex
   whose straight segment keeps the clearance (checked exactly against the circles and points,
   not on the grid) is the next one; the last segment is redirected toward the target, ending
   the stand-off short of it, when that keeps the clearance (from the smoothed course's last
   corner, else from the latest vertex of the grid path from which it does), so the car
   arrives facing the target; otherwise a final turn in place makes it face the target.

The clearance is the car's radius plus ``margin_m`` (3 cm by default). The course becomes a
list of :class:`Step` (turn in place, then straight drive) with the motor degrees of each.

Notebook: ``notebooks/07-robot-motion.ipynb``.
"""
from __future__ import annotations

import heapq
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import DegenerateError, InputError
from .car import NxtCar, Pose2D, integrate_wheels, wrap_angle
from .floor import FloorFrame
from .obstacles import FloorMap, obstacles_from_points

__all__ = ["MAX_REACH_M", "Step", "Plan", "plan_course", "plan_straight", "plan_from_scene", "steps_from_waypoints", "drive_degrees",
           "grid_astar"]


@dataclass(frozen=True)
class Step:
    """One step of a course: turn in place, then drive straight.

    Parameters
    ----------
    turn_deg : float
        Turn in place, degrees (positive = counter-clockwise seen from above = left).
    drive_m : float
        Straight drive after the turn, metres (negative = backwards).
    turn_motor_deg : tuple of int
        Motor degrees (left, right) of the turn, rounded to whole encoder degrees.
    drive_motor_deg : tuple of int
        Motor degrees (left, right) of the drive.
    """

    turn_deg: float
    drive_m: float
    turn_motor_deg: tuple[int, int]
    drive_motor_deg: tuple[int, int]

    @classmethod
    def make(cls, turn_rad: float, drive_m: float, car: NxtCar) -> "Step":
        """Step of a turn (radians) and a drive (metres) with the motor degrees of ``car``."""
        tl, tr = car.turn_motor_deg(turn_rad)
        dl, dr = car.drive_motor_deg(drive_m)
        return cls(math.degrees(turn_rad), float(drive_m), (int(round(tl)), int(round(tr))),
                   (int(round(dl)), int(round(dr))))

    def to_dict(self, car: NxtCar) -> dict[str, Any]:
        """JSON-ready dict with the motor degrees keyed by ``car``'s port letters."""
        return {
            "turn_deg": round(self.turn_deg, 4),
            "drive_m": round(self.drive_m, 5),
            "turn_motor_deg": {car.left_port: self.turn_motor_deg[0], car.right_port: self.turn_motor_deg[1]},
            "drive_motor_deg": {car.left_port: self.drive_motor_deg[0], car.right_port: self.drive_motor_deg[1]},
        }


@dataclass(frozen=True)
class Plan:
    """A course from the start pose to the goal point.

    Attributes
    ----------
    method : str
        ``"straight"`` (the report's baseline), ``"direct"`` (turn and drive, no obstacle in
        the way) or ``"astar"`` (around obstacles).
    car : NxtCar
    start_pose : Pose2D
    target_xz : ndarray, shape (2,)
        The object to reach, floor frame, metres.
    goal_xz : ndarray, shape (2,)
        Where the car should stop: ``standoff_m`` short of the target, metres.
    standoff_m : float
    waypoints : ndarray, shape (P, 2)
        The course's corners from the start to where the steps end, metres.
    steps : list of Step
    clearance_m : float
        Smallest distance from the course to any obstacle surface, metres (+inf without
        obstacles). The car's body clears an obstacle when this exceeds ``car.radius_m``.
    required_clearance_m : float
        The clearance the planner kept (car radius plus margin), metres; 0 for the baseline.
    face_target : bool
        Whether the course ends by turning to face the target (False for the baseline).
    """

    method: str
    car: NxtCar
    start_pose: Pose2D
    target_xz: NDArray[np.float64]
    goal_xz: NDArray[np.float64]
    standoff_m: float
    waypoints: NDArray[np.float64]
    steps: list[Step] = field(default_factory=list)
    clearance_m: float = math.inf
    required_clearance_m: float = 0.0
    face_target: bool = True

    @property
    def path_length_m(self) -> float:
        """Length of the course, metres."""
        return float(np.sum(np.hypot(*np.diff(self.waypoints, axis=0).T))) if len(self.waypoints) > 1 else 0.0

    @property
    def total_turn_deg(self) -> float:
        """Sum of the absolute turns, degrees."""
        return float(sum(abs(s.turn_deg) for s in self.steps))

    @property
    def collides(self) -> bool:
        """True when the car's body (radius ``car.radius_m``) touches an obstacle on the course."""
        return bool(self.clearance_m < self.car.radius_m)

    def end_pose(self) -> Pose2D:
        """Pose the steps reach with ideal wheels (from their rounded motor degrees)."""
        pose = self.start_pose
        mpd = self.car.metres_per_motor_deg
        for s in self.steps:
            for left, right in (s.turn_motor_deg, s.drive_motor_deg):
                pose = integrate_wheels(pose, left * mpd, right * mpd, self.car.track_width_m)
        return pose

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict: ``method``, ``steps``, ``goal_m``, ``target_m``, ``waypoints_m``..."""
        return {
            "method": self.method,
            "start_pose": self.start_pose.to_dict(),
            "target_m": [float(v) for v in self.target_xz],
            "goal_m": [float(v) for v in self.goal_xz],
            "standoff_m": float(self.standoff_m),
            "waypoints_m": np.round(self.waypoints, 5).tolist(),
            "path_length_m": round(self.path_length_m, 5),
            "clearance_m": None if math.isinf(self.clearance_m) else round(float(self.clearance_m), 5),
            "required_clearance_m": round(float(self.required_clearance_m), 5),
            "steps": [s.to_dict(self.car) for s in self.steps],
            "car": self.car.to_dict(),
        }


def _xz(v: ArrayLike, name: str) -> NDArray[np.float64]:
    arr = np.asarray(v, dtype=np.float64).reshape(-1)
    if arr.shape != (2,) or not np.all(np.isfinite(arr)):
        raise InputError(f"{name} must be two finite numbers (x, z) in metres, got {np.shape(v)}")
    return arr


#: Farthest target from the start a course may be planned to, metres: the NXT car works in a
#: room (the stereo rig locates objects up to 3 m away); beyond this a target is a typo or a
#: unit mistake, and planning or simulating a drive to it would run for hours.
MAX_REACH_M = 10.0


def _check_reach(start: Pose2D, target: NDArray[np.float64]) -> None:
    dist = float(np.hypot(*(target - start.xz)))
    if not dist <= MAX_REACH_M:
        raise InputError(f"target ({target[0]:g}, {target[1]:g}) m is {dist:.4g} m from the start; the car's "
                         f"workspace reaches {MAX_REACH_M:g} m (check the units: metres)")


def steps_from_waypoints(
    waypoints: ArrayLike, start_pose: Pose2D, car: NxtCar, face_xz: ArrayLike | None = None,
    min_turn_deg: float = 0.5,
) -> list[Step]:
    """Steps (turn, drive) that follow a polyline from ``start_pose``.

    Parameters
    ----------
    waypoints : array_like, shape (P, 2)
        Polyline starting at the start position, metres.
    start_pose : Pose2D
    car : NxtCar
    face_xz : array_like, shape (2,), optional
        When given, a last turn in place makes the car face this point (if it is more than
        ``min_turn_deg`` off).
    min_turn_deg : float
        Final turns smaller than this are left out, degrees.
    """
    w = np.asarray(waypoints, dtype=np.float64).reshape(-1, 2)
    mpd, track = car.metres_per_motor_deg, car.track_width_m
    pose = start_pose  # where the rounded motor degrees put the car so far
    steps: list[Step] = []

    def advance(p: Pose2D, step: Step) -> Pose2D:
        for left, right in (step.turn_motor_deg, step.drive_motor_deg):
            p = integrate_wheels(p, left * mpd, right * mpd, track)
        return p

    for b in w[1:]:
        d = b - pose.xz
        length = float(np.hypot(*d))
        if length < 1e-6:
            continue
        turn = wrap_angle(math.atan2(d[1], d[0]) - pose.heading)
        nominal = Step.make(turn, length, car)
        # whole encoder degrees: try the neighbours of the rounded turn (each wheel +-1) and
        # keep the turn + drive pair that ends nearest the waypoint
        best, best_err = nominal, math.inf
        tl0, tr0 = nominal.turn_motor_deg
        for tl in (tl0 - 1, tl0, tl0 + 1):
            for tr in (tr0 - 1, tr0, tr0 + 1):
                turned = integrate_wheels(pose, tl * mpd, tr * mpd, track)
                drive = drive_degrees(turned, b, car)
                end = integrate_wheels(turned, drive[0] * mpd, drive[1] * mpd, track)
                err = float(np.hypot(*(end.xz - b)))
                if err < best_err - 1e-12:
                    best = Step(nominal.turn_deg, length, (tl, tr), drive)
                    best_err = err
        steps.append(best)
        pose = advance(pose, best)
    if face_xz is not None:
        d = np.asarray(face_xz, dtype=np.float64) - pose.xz
        if np.hypot(*d) > 1e-6:
            turn = wrap_angle(math.atan2(d[1], d[0]) - pose.heading)
            if abs(math.degrees(turn)) > min_turn_deg:
                steps.append(Step.make(turn, 0.0, car))
    return steps


def drive_degrees(pose: Pose2D, b: NDArray[np.float64], car: NxtCar) -> tuple[int, int]:
    """Whole motor degrees (left, right) whose drive from ``pose`` ends nearest to ``b`` (2,).

    The rounded turn before a drive leaves the car up to a quarter of a degree off the
    bearing; a drive with the wheels a few degrees apart (a wide arc) takes that back.
    """
    mpd, track = car.metres_per_motor_deg, car.track_width_m
    d = b - pose.xz
    base = int(round(float(d @ pose.direction) / mpd))
    best, best_err = (base, base), math.inf
    for k in range(-16, 17):
        for dd in (-1, 0, 1):
            left = base + dd - k // 2
            right = left + k
            end = integrate_wheels(pose, left * mpd, right * mpd, track)
            err = float(np.hypot(*(end.xz - b)))
            if err < best_err - 1e-12:
                best, best_err = (left, right), err
    return best


def plan_straight(
    target_xz: ArrayLike,
    car: NxtCar | None = None,
    start_pose: Pose2D | None = None,
    standoff_m: float = 0.25,
    obstacles: FloorMap | None = None,
) -> Plan:
    """The report's baseline: drive straight ahead by the target's depth less the stand-off.

    The car does not turn; it drives along its heading by the target's forward distance
    (its depth along the heading) minus ``standoff_m``. The goal point is the same as
    :func:`plan_course`'s direct goal (``standoff_m`` short of the target on the line from the
    start), so arrival errors compare. ``clearance_m`` tells whether the baseline hits an
    obstacle of ``obstacles``.
    """
    car = car or NxtCar()
    start = start_pose or Pose2D()
    target = _xz(target_xz, "target_xz")
    _check_reach(start, target)
    rel = target - start.xz
    depth = float(rel @ start.direction)
    drive = depth - standoff_m
    end = start.xz + drive * start.direction
    dist = float(np.hypot(*rel))
    goal = target - standoff_m * rel / dist if dist > standoff_m else start.xz.copy()
    waypoints = np.vstack([start.xz, end])
    fmap = obstacles or FloorMap()
    return Plan("straight", car, start, target, goal, float(standoff_m), waypoints,
                [Step.make(0.0, drive, car)], fmap.path_distance(waypoints), 0.0, face_target=False)


def grid_astar(
    free: NDArray[np.bool_], start: tuple[int, int], goal_mask: NDArray[np.bool_],
    heuristic: NDArray[np.float64],
) -> list[tuple[int, int]] | None:
    """A* on an 8-connected grid; cell cost 1 (straight) or sqrt(2) (diagonal).

    Parameters
    ----------
    free : ndarray of bool, shape (H, W)
        Traversable cells.
    start : (row, col)
        Start cell (must be free).
    goal_mask : ndarray of bool, shape (H, W)
        Cells that end the search.
    heuristic : ndarray of float, shape (H, W)
        Admissible cost-to-go estimate, in cells.

    Returns
    -------
    list of (row, col) or None
        Cells from the start to the first goal cell reached, or None when unreachable.
    """
    H, W = free.shape
    g = np.full(H * W, np.inf)
    parent = np.full(H * W, -1, dtype=np.int64)
    closed = np.zeros(H * W, dtype=bool)
    s = start[0] * W + start[1]
    g[s] = 0.0
    heap = [(float(heuristic.flat[s]), 0.0, s)]
    freef, goalf, hf = free.reshape(-1), goal_mask.reshape(-1), heuristic.reshape(-1)
    moves = [(-1, -1, math.sqrt(2)), (-1, 0, 1.0), (-1, 1, math.sqrt(2)), (0, -1, 1.0), (0, 1, 1.0),
             (1, -1, math.sqrt(2)), (1, 0, 1.0), (1, 1, math.sqrt(2))]
    while heap:
        _, gc, c = heapq.heappop(heap)
        if closed[c]:
            continue
        closed[c] = True
        if goalf[c]:
            path = [c]
            while parent[path[-1]] >= 0:
                path.append(int(parent[path[-1]]))
            return [(p // W, p % W) for p in reversed(path)]
        r, q = divmod(c, W)
        for dr, dq, cost in moves:
            rr, qq = r + dr, q + dq
            if not (0 <= rr < H and 0 <= qq < W):
                continue
            n = rr * W + qq
            if closed[n] or not freef[n]:
                continue
            if dr and dq and not (freef[r * W + qq] and freef[rr * W + q]):
                continue  # no corner cutting
            ng = gc + cost
            if ng < g[n]:
                g[n] = ng
                parent[n] = c
                heapq.heappush(heap, (ng + hf[n], ng, n))
    return None


def _shortcut(points: NDArray[np.float64], fmap: FloorMap, required: float) -> NDArray[np.float64]:
    out = [points[0]]
    i, n = 0, len(points)
    while i < n - 1:
        j = n - 1
        while j > i + 1 and fmap.segment_distance(points[i], points[j]) < required:
            j -= 1
        out.append(points[j])
        i = j
    return np.asarray(out)


def _aimed_leg(prev: NDArray[np.float64], target: NDArray[np.float64], standoff: float, fmap: FloorMap,
               required: float) -> NDArray[np.float64] | None:
    """The point ``standoff`` short of ``target`` on the line from ``prev`` when the leg from
    ``prev`` to it keeps ``required`` clearance, else None."""
    d = float(np.hypot(*(target - prev)))
    if d <= standoff + 1e-9:
        return None
    g = target - standoff * (target - prev) / d
    return g if fmap.segment_distance(prev, g) >= required else None


def plan_course(
    target_xz: ArrayLike,
    obstacles: FloorMap | None = None,
    car: NxtCar | None = None,
    start_pose: Pose2D | None = None,
    standoff_m: float = 0.25,
    margin_m: float = 0.03,
    cell_m: float = 0.02,
    allow_nearer: bool = False,
) -> Plan:
    """Course from ``start_pose`` to ``standoff_m`` short of ``target_xz``, around obstacles.

    Parameters
    ----------
    target_xz : array_like, shape (2,)
        Target position on the floor, metres. The target object itself must not be on
        ``obstacles`` (see :meth:`FloorMap.without`).
    obstacles : FloorMap, optional
        What to keep away from.
    car : NxtCar, optional
        The car (its ``radius_m`` sets the clearance); default :class:`NxtCar()`.
    start_pose : Pose2D, optional
        Default: the floor origin facing +Z.
    standoff_m : float
        How far short of the target to stop, metres (>= 0).
    margin_m : float
        Clearance kept beyond the car's radius, metres.
    cell_m : float
        A* grid cell, metres.
    allow_nearer : bool
        When no course reaches the stand-off circle (the target stands among obstacles, or
        on a table whose top the map counts as solid), stop instead at the reachable point
        nearest the target (method ``"astar-nearest"``, whose ``goal_xz`` is that point).

    Returns
    -------
    Plan

    Raises
    ------
    DegenerateError
        When the start is closer than the clearance to an obstacle or no course exists (and
        ``allow_nearer`` is False).
    """
    car = car or NxtCar()
    start = start_pose or Pose2D()
    target = _xz(target_xz, "target_xz")
    _check_reach(start, target)
    if not (math.isfinite(standoff_m) and standoff_m >= 0):
        raise InputError(f"standoff_m must be >= 0, got {standoff_m!r}")
    if not (cell_m > 0 and margin_m >= 0):
        raise InputError("cell_m must be > 0 and margin_m >= 0")
    fmap = obstacles or FloorMap()
    required = car.radius_m + margin_m
    s = start.xz
    start_clear = float(fmap.distance(s[None])[0])
    if start_clear < required:
        raise DegenerateError(
            f"the start pose is {start_clear:.3f} m from an obstacle, closer than the clearance {required:.3f} m")
    rel = target - s
    dist = float(np.hypot(*rel))
    if dist <= standoff_m:  # already there: only face the target
        wp = s[None].copy()
        return Plan("direct", car, start, target, s.copy(), float(standoff_m), wp,
                    steps_from_waypoints(wp, start, car, face_xz=target), start_clear, required)
    goal = target - standoff_m * rel / dist
    if fmap.segment_distance(s, goal) >= required:
        wp = np.vstack([s, goal])
        return Plan("direct", car, start, target, goal, float(standoff_m), wp,
                    steps_from_waypoints(wp, start, car, face_xz=target), fmap.path_distance(wp), required)

    pad = max(1.0, 0.5 * dist) + required
    path, reached = None, True
    for attempt in range(2):
        path, status = _astar_course(s, target, fmap, required, standoff_m, cell_m, pad,
                                     nearest=allow_nearer and attempt == 1)
        if path is not None:
            reached = status == "reached"
            break
        if status == "enclosed" and not allow_nearer:
            break
        pad *= 2.5
    if path is None:
        raise DegenerateError(
            f"no collision-free course to {standoff_m:.2f} m of the target keeps {required:.3f} m of clearance")
    wp = _shortcut(path, fmap, required)
    # Redirect the last segment towards the target so the car arrives facing it, stopping the
    # stand-off short of it on that line: from the smoothed course's last corner, else from the
    # latest vertex of the grid path whose aimed leg keeps the clearance.
    if len(wp) >= 2 and reached:
        aimed = _aimed_leg(wp[-2], target, standoff_m, fmap, required)
        if aimed is not None:
            wp = np.vstack([wp[:-1], aimed])
        else:
            for k in range(len(path) - 2, 0, -1):
                aimed = _aimed_leg(path[k], target, standoff_m, fmap, required)
                if aimed is not None:
                    wp = np.vstack([_shortcut(path[:k + 1], fmap, required), aimed])
                    break
    goal = wp[-1].copy()
    clearance = fmap.path_distance(wp)
    if clearance < required:  # cannot happen by construction; never hand out an unsafe course
        raise DegenerateError(f"planned course keeps only {clearance:.3f} m of clearance < {required:.3f} m")
    return Plan("astar" if reached else "astar-nearest", car, start, target, goal, float(standoff_m), wp,
                steps_from_waypoints(wp, start, car, face_xz=target), clearance, required)


def _astar_course(
    s: NDArray[np.float64], target: NDArray[np.float64], fmap: FloorMap, required: float,
    standoff: float, cell: float, pad: float, nearest: bool = False,
) -> tuple[NDArray[np.float64] | None, str]:
    """Grid search; returns (polyline or None, status): ``"reached"``, ``"nearest"``,
    ``"enclosed"`` (the goal is not connected to the start) or ``"border"`` (the start's free
    region reaches the grid's edge, a larger grid may help)."""
    from scipy import ndimage

    lo = np.minimum(s, target) - pad
    hi = np.maximum(s, target) + pad
    W = int(math.ceil((hi[0] - lo[0]) / cell))
    H = int(math.ceil((hi[1] - lo[1]) / cell))
    xs = lo[0] + (np.arange(W) + 0.5) * cell
    zs = lo[1] + (np.arange(H) + 0.5) * cell
    X, Z = np.meshgrid(xs, zs)  # (H, W): row = z index, column = x index
    centres = np.column_stack([X.ravel(), Z.ravel()])
    dist_obs = fmap.distance(centres).reshape(H, W)
    free = dist_obs >= required + 0.71 * cell
    d_target = np.hypot(X - target[0], Z - target[1])
    start_cell = (int((s[1] - lo[1]) // cell), int((s[0] - lo[0]) // cell))
    if not free[start_cell]:
        # the start is clear but its cell centre is not (closer than 0.71 cell): pick the
        # free neighbour nearest to the start, whose segment from the start keeps clearance.
        r0, q0 = start_cell
        best = None
        for r in range(max(r0 - 2, 0), min(r0 + 3, H)):
            for q in range(max(q0 - 2, 0), min(q0 + 3, W)):
                if free[r, q]:
                    c = np.array([xs[q], zs[r]])
                    if fmap.segment_distance(s, c) >= required:
                        dd = float(np.hypot(*(c - s)))
                        if best is None or dd < best[0]:
                            best = (dd, (r, q))
        if best is None:
            return None, "enclosed"
        start_cell = best[1]
    # the start's free region, 8-connected like the search (a region joined only through a
    # diagonal squeeze, which the search does not cut through, makes the search fail below)
    labels, _ = ndimage.label(free, structure=np.ones((3, 3), dtype=int))
    region = labels == labels[start_cell]
    goal_mask = region & (d_target <= standoff + 0.5 * cell)
    status = "reached"
    if not goal_mask.any():
        touches = region[0].any() or region[-1].any() or region[:, 0].any() or region[:, -1].any()
        if not nearest:
            return None, "border" if touches else "enclosed"
        # stop at the reachable cell nearest the target
        flat = np.where(region, d_target, np.inf).argmin()
        goal_mask = np.zeros_like(region)
        goal_mask.flat[flat] = True
        status = "nearest"
    heuristic = np.maximum(0.0, d_target - (standoff if status == "reached" else float(d_target.flat[flat]))) / cell
    cells = grid_astar(free, start_cell, goal_mask, heuristic)
    if cells is None:  # a free region joined only by corner cuts
        return None, "enclosed"
    pts = np.array([[xs[q], zs[r]] for r, q in cells])
    end = pts[-1]
    goal = end
    if status == "reached":
        de = float(np.hypot(*(end - target)))
        goal = target + standoff * (end - target) / de if de > 1e-9 else end
        if fmap.segment_distance(end, goal) < required:
            goal = end  # stop at the last free cell centre instead (within 1.5 cells of the circle)
    return np.vstack([s, pts, goal]), status


def plan_from_scene(
    target_m: ArrayLike,
    floor: FloorFrame,
    points_m: ArrayLike | None = None,
    obstacles: FloorMap | None = None,
    car: NxtCar | None = None,
    start_pose: Pose2D | None = None,
    standoff_m: float = 0.25,
    target_radius_m: float = 0.15,
    straight: bool = False,
    **kwargs: Any,
) -> tuple[Plan, FloorMap]:
    """Plan from a located target and the scene's 3D points, all in the left camera frame.

    Parameters
    ----------
    target_m : array_like, shape (3,)
        The located target, left camera frame, metres.
    floor : FloorFrame
        The floor under the rig (:meth:`FloorFrame.from_plane`).
    points_m : array_like, shape (N, 3) or (H, W, 3), optional
        The scene's 3D points (e.g. from stereo depth), left camera frame, metres; NaN = none.
        They become point obstacles (:func:`~pointloc.robot.obstacles.obstacles_from_points`)
        less those within ``target_radius_m`` of the target's floor position (the target and
        its stand).
    obstacles : FloorMap, optional
        More obstacles (floor frame), added as they are.
    car, start_pose, standoff_m
        As for :func:`plan_course` (start default: below the left camera, facing forward).
    target_radius_m : float
        Radius around the target's floor position cleared of points, metres.
    straight : bool
        Plan the report's straight drive instead (:func:`plan_straight`).
    **kwargs
        ``margin_m``, ``cell_m`` and ``allow_nearer`` for :func:`plan_course`.

    Returns
    -------
    plan : Plan
    floor_map : FloorMap
        The map the course was planned on (floor frame).
    """
    t = np.asarray(target_m, dtype=np.float64).reshape(-1)
    if t.shape != (3,) or not np.all(np.isfinite(t)):
        raise InputError(f"target_m must be a finite 3D point, got {np.shape(target_m)}")
    target_xz = floor.floor_xz(t)[0]
    fmap = FloorMap()
    if points_m is not None:
        fmap = obstacles_from_points(points_m, floor).without(target_xz, target_radius_m)
    if obstacles is not None:
        fmap = fmap + obstacles
    if straight:
        return plan_straight(target_xz, car, start_pose, standoff_m, fmap), fmap
    return plan_course(target_xz, fmap, car, start_pose, standoff_m, **kwargs), fmap
