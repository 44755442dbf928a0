"""Floor maps of obstacles for the course planner (chapter 7).

A :class:`FloorMap` holds what the car must keep away from, in the floor frame's (X, Z),
metres: circles ``(x, z, radius)`` (objects of known size, obstacles read from a file) and
points (the floor foot points of the scene's 3D points that stand above the floor).

Obstacles file (``pointloc drive --obstacles FILE``), either

- text: one obstacle per line, ``x z radius`` in metres separated by spaces or commas; ``#``
  starts a comment; blank lines are ignored; or
- JSON (a ``.json`` file, or text starting with ``[`` or ``{``): a list of ``[x, z, radius]``
  triples or of objects ``{"x": .., "z": .., "radius": ..}`` (``x_m``, ``z_m``, ``radius_m``
  also accepted), or an object with such a list under ``"obstacles"``.

Notebook: ``notebooks/07-robot-motion.ipynb``.
"""
from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import DataFileError, InputError
from ..transforms import as_points
from .floor import FloorFrame, plane_from_dict

__all__ = [
    "FloorMap",
    "load_obstacles",
    "save_obstacles",
    "obstacles_from_points",
    "segment_point_distance",
    "example_layout",
    "floor_map_from_truth",
    "object_obstacles",
]


def _circles(c: ArrayLike) -> NDArray[np.float64]:
    arr = np.asarray(c, dtype=np.float64)
    if arr.size == 0:
        return np.zeros((0, 3))
    arr = as_points(arr, dim=3, name="circles")
    if not np.all(np.isfinite(arr)) or np.any(arr[:, 2] < 0):
        raise InputError("obstacle circles must be finite with radius >= 0")
    return arr


def _points2(p: ArrayLike) -> NDArray[np.float64]:
    arr = np.asarray(p, dtype=np.float64)
    if arr.size == 0:
        return np.zeros((0, 2))
    arr = as_points(arr, dim=2, name="obstacle points")
    return arr[np.all(np.isfinite(arr), axis=1)]


@dataclass(frozen=True)
class FloorMap:
    """Obstacles on the floor.

    Parameters
    ----------
    circles : array_like, shape (K, 3)
        Circular obstacles ``(x, z, radius)`` in metres.
    points : array_like, shape (M, 2)
        Point obstacles ``(x, z)`` in metres (zero size).
    """

    circles: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 3)))
    points: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 2)))

    def __post_init__(self) -> None:
        object.__setattr__(self, "circles", _circles(self.circles))
        object.__setattr__(self, "points", _points2(self.points))

    @property
    def empty(self) -> bool:
        """True when the map holds no obstacle."""
        return len(self.circles) == 0 and len(self.points) == 0

    def __add__(self, other: "FloorMap") -> "FloorMap":
        return FloorMap(np.vstack([self.circles, other.circles]), np.vstack([self.points, other.points]))

    def without(self, xz: ArrayLike, radius_m: float) -> "FloorMap":
        """The map less every obstacle whose centre (circles) or position (points) lies within
        ``radius_m`` of ``xz`` (2,): used to take the target object itself off the map."""
        c = np.asarray(xz, dtype=np.float64).reshape(2)
        keep_c = np.hypot(*(self.circles[:, :2] - c).T) > radius_m if len(self.circles) else np.zeros(0, bool)
        keep_p = np.hypot(*(self.points - c).T) > radius_m if len(self.points) else np.zeros(0, bool)
        return FloorMap(self.circles[keep_c], self.points[keep_p])

    def distance(self, xz: ArrayLike) -> NDArray[np.float64]:
        """Distance (N,) from positions (N, 2) to the nearest obstacle surface, metres
        (negative inside a circle; +inf on an empty map)."""
        q = as_points(xz, dim=2, name="xz")
        best = np.full(len(q), np.inf)
        if len(self.circles):
            d = np.hypot(q[:, None, 0] - self.circles[None, :, 0], q[:, None, 1] - self.circles[None, :, 1])
            best = np.minimum(best, (d - self.circles[None, :, 2]).min(axis=1))
        if len(self.points):
            from scipy.spatial import cKDTree

            dp, _ = cKDTree(self.points).query(q)
            best = np.minimum(best, dp)
        return best

    def segment_distance(self, a: ArrayLike, b: ArrayLike) -> float:
        """Smallest distance from the segment ``a``-``b`` (each (2,)) to any obstacle, metres."""
        a = np.asarray(a, dtype=np.float64).reshape(2)
        b = np.asarray(b, dtype=np.float64).reshape(2)
        best = np.inf
        if len(self.circles):
            d = segment_point_distance(a, b, self.circles[:, :2]) - self.circles[:, 2]
            best = min(best, float(d.min()))
        if len(self.points):
            best = min(best, float(segment_point_distance(a, b, self.points).min()))
        return best

    def path_distance(self, waypoints: ArrayLike) -> float:
        """Smallest distance from a polyline (P, 2) to any obstacle, metres (+inf if empty)."""
        w = as_points(waypoints, dim=2, name="waypoints")
        if len(w) == 1:
            return float(self.distance(w)[0])
        return min(self.segment_distance(w[i], w[i + 1]) for i in range(len(w) - 1))

    def bounds(self) -> NDArray[np.float64] | None:
        """``(xmin, zmin, xmax, zmax)`` of all obstacles, metres, or None when empty."""
        if self.empty:
            return None
        lo, hi = [], []
        if len(self.circles):
            lo.append((self.circles[:, :2] - self.circles[:, 2:]).min(axis=0))
            hi.append((self.circles[:, :2] + self.circles[:, 2:]).max(axis=0))
        if len(self.points):
            lo.append(self.points.min(axis=0))
            hi.append(self.points.max(axis=0))
        return np.r_[np.min(lo, axis=0), np.max(hi, axis=0)]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict: ``circles`` [[x, z, r], ...] and ``points`` [[x, z], ...], metres."""
        return {"circles": self.circles.tolist(), "points": self.points.tolist(), "units": "m"}


def segment_point_distance(a: ArrayLike, b: ArrayLike, points: ArrayLike) -> NDArray[np.float64]:
    """Distance (N,) from each of ``points`` (N, 2) to the segment ``a``-``b`` (each (2,))."""
    a = np.asarray(a, dtype=np.float64).reshape(2)
    b = np.asarray(b, dtype=np.float64).reshape(2)
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    ab = b - a
    L2 = float(ab @ ab)
    if L2 < 1e-24:
        return np.hypot(*(p - a).T)
    t = np.clip(((p - a) @ ab) / L2, 0.0, 1.0)
    return np.hypot(*(p - (a + t[:, None] * ab)).T)


def _parse_entry(e: Any, where: str) -> list[float]:
    if isinstance(e, dict):
        try:
            x = e.get("x", e.get("x_m"))
            z = e.get("z", e.get("z_m"))
            r = e.get("radius", e.get("radius_m", e.get("r")))
            vals = [float(x), float(z), float(r)]
        except (TypeError, ValueError):
            raise InputError(f"{where}: obstacle needs x, z and radius") from None
    else:
        try:
            vals = [float(v) for v in e]
        except (TypeError, ValueError):
            raise InputError(f"{where}: obstacle must be [x, z, radius]") from None
        if len(vals) != 3:
            raise InputError(f"{where}: obstacle must be [x, z, radius], got {len(vals)} numbers")
    if not all(np.isfinite(vals)) or vals[2] < 0:
        raise InputError(f"{where}: obstacle values must be finite with radius >= 0")
    return vals


def load_obstacles(path: str | os.PathLike[str]) -> FloorMap:
    """Read an obstacles file (format in the module docstring) into a :class:`FloorMap`.

    Raises
    ------
    DataFileError
        If the file is missing or a line / entry cannot be read.
    """
    try:
        text = open(path, encoding="utf-8").read()
    except OSError as e:
        raise DataFileError(path, f"cannot read obstacles file ({e.strerror or e})") from None
    except UnicodeDecodeError:
        raise DataFileError(path, "not a text obstacles file (bytes that are not UTF-8 text)") from None
    stripped = text.lstrip()
    rows: list[list[float]] = []
    try:
        if str(path).lower().endswith(".json") or stripped[:1] in ("[", "{"):
            try:
                data = json.loads(text)
            except json.JSONDecodeError as e:
                raise DataFileError(path, f"not valid JSON ({e.msg}, line {e.lineno})") from None
            if isinstance(data, dict):
                data = data.get("obstacles")
            if not isinstance(data, list):
                raise DataFileError(path, "JSON must be a list of obstacles or {\"obstacles\": [...]}")
            rows = [_parse_entry(e, f"entry {i}") for i, e in enumerate(data)]
        else:
            for lineno, line in enumerate(text.splitlines(), 1):
                line = line.split("#", 1)[0].replace(",", " ").strip()
                if not line:
                    continue
                rows.append(_parse_entry(line.split(), f"line {lineno}"))
    except InputError as e:
        raise DataFileError(path, str(e)) from None
    return FloorMap(np.asarray(rows, dtype=np.float64).reshape(-1, 3))


def save_obstacles(path: str | os.PathLike[str], floor_map: FloorMap) -> None:
    """Write the circles of ``floor_map`` as a text obstacles file (atomically)."""
    from ..camera import atomic_write_text

    lines = ["# x_m z_m radius_m (floor frame: X right, Z forward)"]
    lines += [f"{x:.4f} {z:.4f} {r:.4f}" for x, z, r in floor_map.circles]
    atomic_write_text(path, "\n".join(lines) + "\n")


def obstacles_from_points(
    points_cam: ArrayLike,
    floor: FloorFrame,
    min_height_m: float = 0.03,
    max_height_m: float = 1.2,
    cell_m: float = 0.02,
    min_count: int = 2,
) -> FloorMap:
    """Point obstacles from the scene's 3D points (left camera frame) and the floor.

    Points between ``min_height_m`` and ``max_height_m`` above the floor (default 3 cm to
    1.2 m: a camera 1.45 m up sees the tops of stands and boxes but not what is under them, so
    anything in that band counts as reaching the floor, a table top too) are dropped onto the
    floor and binned into ``cell_m`` cells; every cell with at least ``min_count`` points
    becomes one point obstacle at the mean foot point of its points (so stray single points
    of stereo noise do not block the course).

    Parameters
    ----------
    points_cam : array_like, shape (N, 3) or (H, W, 3)
        3D points in the left camera frame, metres; NaN rows are ignored.
    floor : FloorFrame
        The floor.
    min_height_m, max_height_m : float
        Height band that counts as an obstacle, metres (the floor itself and anything above
        the car are left out).
    cell_m : float
        Bin size, metres.
    min_count : int
        Points a bin needs to count.

    Returns
    -------
    FloorMap
        With ``points`` (M, 2) in metres and no circles.
    """
    pts = np.asarray(points_cam, dtype=np.float64).reshape(-1, 3)
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    if cell_m <= 0 or min_count < 1:
        raise InputError("cell_m must be > 0 and min_count >= 1")
    if len(pts) == 0:
        return FloorMap()
    f = floor.to_floor(pts)
    h = -f[:, 1]
    f = f[(h >= min_height_m) & (h <= max_height_m)]
    if len(f) == 0:
        return FloorMap()
    xz = f[:, [0, 2]]
    keys = np.floor(xz / cell_m).astype(np.int64)
    _, inv, counts = np.unique(keys, axis=0, return_inverse=True, return_counts=True)
    inv = inv.reshape(-1)
    sums = np.zeros((len(counts), 2))
    np.add.at(sums, inv, xz)
    centres = sums / counts[:, None]
    return FloorMap(points=centres[counts >= min_count])


def example_layout(
    seed: int,
    n_objects: int = 5,
    depth_range_m: tuple[float, float] = (1.2, 3.0),
    half_width_m: float = 1.0,
    radius_range_m: tuple[float, float] = (0.04, 0.12),
    min_gap_m: float = 0.30,
) -> tuple[NDArray[np.float64], int]:
    """A seeded layout of round objects on the floor in front of the car.

    Objects are placed at random (X in ``[-half_width_m, half_width_m]``, Z in
    ``depth_range_m``), each at least ``min_gap_m`` (surface to surface) from the others and
    from the start at the origin; one of them, chosen at random, is the target.

    Returns
    -------
    objects : ndarray, shape (n_objects, 3)
        ``(x, z, radius)`` in metres.
    target_index : int
        Index of the target object.
    """
    rng = np.random.default_rng(seed)
    objs: list[list[float]] = []
    tries = 0
    while len(objs) < n_objects:
        tries += 1
        if tries > 10000:
            raise InputError("example_layout: cannot place that many objects with that gap")
        r = rng.uniform(*radius_range_m)
        x = rng.uniform(-half_width_m, half_width_m)
        z = rng.uniform(*depth_range_m)
        if np.hypot(x, z) < 0.6:
            continue
        if all(np.hypot(x - o[0], z - o[1]) - r - o[2] >= min_gap_m for o in objs):
            objs.append([x, z, r])
    return np.asarray(objs), int(rng.integers(n_objects))


#: Half the diagonal of the studio's 14 cm square stands, metres.
STAND_RADIUS_M = 0.14 / math.sqrt(2)


def floor_map_from_truth(
    truth: dict[str, Any],
    car_height_m: float = 0.2,
    person_radius_m: float = 0.25,
    objects: list[dict[str, Any]] | None = None,
) -> tuple[FloorFrame, NDArray[np.float64], FloorMap]:
    """Floor frame, target floor position and obstacle map of a pointing scene's ground truth.

    Parameters
    ----------
    truth : dict
        A pointing sample's truth (:mod:`pointloc.studio.scenes.pointing`): ``floor`` plane,
        ``target_id``, ``objects`` (``id``, ``position_m`` in the left camera frame, ``size_m``,
        ``support``) and ``person.floor_position_m``.
    car_height_m : float
        Things whose lowest point is higher than this above the floor (objects on the table)
        do not block the car; objects on stands do (the stand reaches the floor).
    person_radius_m : float
        Radius of the circle the person's feet and legs take on the floor, metres.
    objects : list of dict, optional
        Use these objects (same keys; e.g. located positions) instead of ``truth["objects"]``.

    Returns
    -------
    floor : FloorFrame
    target_xz : ndarray, shape (2,)
        Floor position below the target's centre, metres.
    floor_map : FloorMap
        Circles for the other objects that reach below ``car_height_m`` (radius: the larger of
        the object's footprint and the stand's) and for the person. The table's legs are not
        in the truth and so not on this map.

    Raises
    ------
    InputError
        When the truth lacks the floor, the target or the objects.
    """
    floor = FloorFrame.from_plane(plane_from_dict(truth))
    objs = truth.get("objects") if objects is None else objects
    if not objs or "target_id" not in truth:
        raise InputError("truth needs 'objects' and 'target_id'")
    target = None
    circles = []
    for o in objs:
        pos = np.asarray(o["position_m"], dtype=np.float64)
        size = np.asarray(o.get("size_m", [0.1, 0.1, 0.1]), dtype=np.float64)
        xz = floor.floor_xz(pos)[0]
        if o["id"] == truth["target_id"]:
            target = xz
            continue
        bottom = float(floor.height(pos)[0]) - size[1] / 2
        footprint = float(np.hypot(size[0], size[2]) / 2)
        if o.get("support", "stand") == "stand":  # unknown support: assume it reaches the floor
            circles.append([xz[0], xz[1], max(footprint, STAND_RADIUS_M)])
        elif bottom <= car_height_m:
            circles.append([xz[0], xz[1], footprint])
    if target is None:
        raise InputError(f"target_id {truth['target_id']} is not among the objects")
    person = truth.get("person", {}).get("floor_position_m")
    if person is not None:
        pxz = floor.floor_xz(np.asarray(person, dtype=np.float64))[0]
        circles.append([pxz[0], pxz[1], person_radius_m])
    return floor, target, FloorMap(np.asarray(circles).reshape(-1, 3))


def object_obstacles(
    positions_m: ArrayLike, floor: FloorFrame, radius_m: float | ArrayLike = STAND_RADIUS_M,
) -> FloorMap:
    """Circles below located objects (left camera frame) whose support is unknown.

    Parameters
    ----------
    positions_m : array_like, shape (N, 3)
        Object centres in the left camera frame, metres (e.g. the locate pipeline's other
        candidates).
    floor : FloorFrame
    radius_m : float or array_like, shape (N,)
        Radius of each circle, metres: by default the studio's stand (each object is taken to
        stand on something that reaches the floor, the safe assumption).
    """
    p = np.asarray(positions_m, dtype=np.float64)
    if p.size == 0:
        return FloorMap()
    xz = floor.floor_xz(as_points(p, name="positions_m"))
    r = np.broadcast_to(np.asarray(radius_m, dtype=np.float64), (len(xz),))
    return FloorMap(np.column_stack([xz, r]))
