"""Scene layout of the ``people`` studio family (:mod:`pointloc.studio.scenes.people`): where
the camera, the furniture, the distractors and the people stand (:func:`_layout`) and the
paths of the walkers (:func:`_propose_tracks`), none crossing another, a standing person or
the furniture.

World frame: origin on the floor, x right, y down, z forward; metres.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np
from numpy.typing import NDArray

from ...errors import InputError
from .people_bodies import _PersonSpec, _Stadium, _Track, _random_person
from .people_rooms import DISTRACTOR_LABELS, _Ids, _Placed, _Room, _build_room, _make_door, _make_object, _room_dims

# footprint radii (m) used to keep bodies and objects apart
_R_PERSON = 0.30
_R_ARMS_OUT = 0.55
_WALL_MARGIN = 0.35


# ------------------------------------------------------------------------------------------
# layout
# ------------------------------------------------------------------------------------------
@dataclass
class _Layout:
    room: _Room
    objects: list[_Placed]
    people: list[_PersonSpec]
    cam_x: float
    cam_z: float
    cam_yaw: float
    cam_height: float
    cam_tilt: float


def _min_dist(a: NDArray[np.float64], b: NDArray[np.float64]) -> float:
    d = a[:, None, :] - b[None, :, :]
    return float(np.sqrt((d ** 2).sum(-1)).min())


class _Occupancy:
    """Footprints (point sets with radii) of everything on the floor."""

    def __init__(self) -> None:
        self.items: list[tuple[NDArray[np.float64], float, int | None]] = []

    def free(self, pts: NDArray[np.float64], radius: float, group: int | None = None, margin: float = 0.05) -> bool:
        for q, r, g in self.items:
            if group is not None and g == group:
                continue
            if _min_dist(pts, q) < radius + r + margin:
                return False
        return True

    def add(self, pts: NDArray[np.float64], radius: float, group: int | None = None) -> None:
        self.items.append((np.atleast_2d(pts), radius, group))


def _inside(room: _Room, pts: NDArray[np.float64], margin: float, cam: tuple[float, float],
            max_dist: float = np.inf) -> bool:
    """All floor points (N, 2) inside the room by ``margin``, at least 0.8 m in front of the
    camera and at most ``max_dist`` from it."""
    x, z = pts[:, 0], pts[:, 1]
    ok = (x > room.x0 + margin) & (x < room.x1 - margin) & (z > room.z0 + margin) & (z < room.z1 - margin)
    ok &= (z - cam[1]) > 0.6
    r = np.hypot(x - cam[0], z - cam[1])
    ok &= (r > 0.8) & (r < max_dist)
    return bool(np.all(ok))


def _sample_view_point(rng: np.random.Generator, L: _Layout, hfov: float, rmin: float, rmax: float,
                       spill: float = 1.08) -> tuple[float, float]:
    """A floor point at ground distance rmin..rmax from the camera, bearing within the view."""
    r = float(rng.uniform(rmin, rmax))
    b = L.cam_yaw + float(rng.uniform(-hfov / 2, hfov / 2)) * spill
    return L.cam_x + r * math.sin(b), L.cam_z + r * math.cos(b)


def _layout(rng: np.random.Generator, room_kind: str, n_people: int | None,
            distractors: Sequence[str] | None, hfov: float, cam_height: float | None,
            cam_tilt: float | None, ids: _Ids, room_size: tuple[float, float] | None = None,
            walk_prob: float = 0.5) -> _Layout:
    """Place camera, room, furniture, distractors and people (all frame-independent choices).

    ``hfov`` is the sensor's horizontal field of view (radians), ``cam_height`` (m) and
    ``cam_tilt`` (degrees) default to random ones, ``room_size`` (width, depth) m to the kind's.
    """
    h = float(rng.uniform(1.0, 1.5)) if cam_height is None else float(cam_height)
    tilt = float(rng.uniform(4.0, 14.0)) if cam_tilt is None else float(cam_tilt)
    yaw = float(math.radians(rng.uniform(-8, 8)))
    cam_x, cam_z = 0.0, 0.0

    if distractors is None:
        k = int(rng.integers(2, 6))
        chosen = [DISTRACTOR_LABELS[i] for i in sorted(rng.choice(len(DISTRACTOR_LABELS), k, replace=False))]
    else:
        chosen = list(distractors)
        for c in chosen:
            if c not in DISTRACTOR_LABELS:
                raise InputError(f"unknown distractor {c!r}; known: {', '.join(DISTRACTOR_LABELS)}")
    if n_people is None:
        n_people = int(rng.integers(0, 9))

    room_rng = np.random.default_rng(rng.integers(1 << 62))
    dims = _room_dims(room_rng, room_kind, cam_x, room_size)
    door_specs = _door_specs(rng, chosen.count("door_frame"), dims, cam_x, hfov)
    room = _build_room(room_rng, ids, room_kind, dims, door_specs)
    L = _Layout(room, [], [], cam_x, cam_z, yaw, h, tilt)
    occ = _Occupancy()
    occ.add(np.array([[cam_x, cam_z]]), 0.5)

    for (side, a, b, top) in door_specs:
        p = _make_door(rng, ids, side, room, (a + b) / 2, b - a, top)
        L.objects.append(p)
        # keep the swing of the leaf and the doorway free
        x_in = room.x0 + 0.5 if side == "l" else room.x1 - 0.5
        occ.add(np.array([[x_in, (a + b) / 2], [x_in, b - 0.2]]), 0.55)
    _place_furniture(rng, L, occ, ids, room_kind)
    _place_distractors(rng, L, occ, ids, chosen, hfov)
    _place_people(rng, L, occ, n_people, hfov, walk_prob)
    return L


def _door_specs(rng: np.random.Generator, n_doors: int, dims: Any, cam_x: float,
                hfov: float) -> list[tuple[str, float, float, float]]:
    """Doorways (they cut the walls, so they come first): on a side wall, 1.5 .. 6.5 m ahead;
    each (side "l" | "r", z0, z1, top) in m, no two on one wall within 1.6 m."""
    door_specs: list[tuple[str, float, float, float]] = []
    for i in range(n_doors):
        side = ["l", "r"][int(rng.integers(2))]
        lateral = abs((dims[0] if side == "l" else dims[1]) - cam_x)
        z_seen = lateral / math.tan(hfov / 2) + 0.6       # nearest doorway still in view
        zc = float(rng.uniform(min(max(2.0, z_seen), 6.0), 6.5))
        w = float(rng.uniform(0.8, 0.95))
        top = float(rng.uniform(2.0, 2.1))
        if all(abs(zc - d[1] - (d[2] - d[1]) / 2) > 1.6 or d[0] != side for d in door_specs):
            door_specs.append((side, zc - w / 2, zc + w / 2, top))
    return door_specs


def _place_furniture(rng: np.random.Generator, L: _Layout, occ: _Occupancy, ids: _Ids, room_kind: str) -> None:
    """Furniture along the walls (table, shelf, sofa in rooms; a bench in corridors), in place."""
    room = L.room
    furniture = (["table"] if rng.uniform() < 0.6 else []) + (["shelf"] if rng.uniform() < 0.6 else [])
    furniture += ["sofa"] if (room_kind == "room" and rng.uniform() < 0.35) else []
    if room_kind == "corridor":
        furniture = ["bench"] if rng.uniform() < 0.5 else []
    for lbl in furniture:
        for _ in range(40):
            side = ["l", "r", "back"][int(rng.integers(3 if room_kind == "room" else 2))]
            if side == "back":
                if room.z1 > 9.5:
                    continue
                x, z, yw = float(rng.uniform(room.x0 + 1, room.x1 - 1)), room.z1 - 0.5, math.pi
            elif side == "l":
                x, z, yw = room.x0 + 0.45, float(rng.uniform(1.5, min(room.z1 - 1, 9))), math.pi / 2
            else:
                x, z, yw = room.x1 - 0.45, float(rng.uniform(1.5, min(room.z1 - 1, 9))), -math.pi / 2
            if lbl == "table":
                x += (0.3 if side == "l" else -0.3 if side == "r" else 0.0)
                z -= 0.3 if side == "back" else 0.0
            pts = np.array([[x, z]])
            if occ.free(pts, 0.7):
                sub = np.random.default_rng(rng.integers(1 << 62))
                p = _make_object(sub, ids, lbl, x, z, yw, room)
                if occ.free(pts, p.radius):
                    occ.add(pts, p.radius)
                    L.objects.append(p)
                    break
                ids.next -= len(p.prims)


def _place_distractors(rng: np.random.Generator, L: _Layout, occ: _Occupancy, ids: _Ids,
                       chosen: Sequence[str], hfov: float) -> None:
    """Free-standing distractors, mostly in view (cabinets often against a side wall), in place."""
    room = L.room
    camxz = (L.cam_x, L.cam_z)
    for lbl in chosen:
        if lbl == "door_frame":
            continue
        for _ in range(80):
            against_wall = lbl == "cabinet" and rng.uniform() < 0.6
            if against_wall:      # against a side wall
                side = ["l", "r"][int(rng.integers(2))]
                z = float(rng.uniform(1.5, 6.5))
                x = room.x0 + 0.32 if side == "l" else room.x1 - 0.32
                yw = math.pi / 2 if side == "l" else -math.pi / 2
            elif room.kind == "corridor":       # along the walls, leaving the middle free
                z = float(L.cam_z + rng.uniform(1.8, 6.8))
                side = float(rng.choice([-1.0, 1.0]))
                x = (room.x0 + room.x1) / 2 + side * ((room.x1 - room.x0) / 2 - float(rng.uniform(0.35, 0.5)))
                yw = float(rng.uniform(-math.pi, math.pi))
            else:
                x, z = _sample_view_point(rng, L, hfov, 1.8, 6.8, 1.0)
                yw = float(rng.uniform(-math.pi, math.pi))
            pts = np.array([[x, z]])
            sub = np.random.default_rng(rng.integers(1 << 62))
            first = ids.next
            p = _make_object(sub, ids, lbl, x, z, yw, room)
            if against_wall:
                ok_in = room.z0 < z < room.z1
            elif room.kind == "corridor":
                ok_in = _inside(room, pts, 0.25, camxz)
            else:
                ok_in = _inside(room, pts, p.radius * 0.7 + _WALL_MARGIN, camxz)
            if ok_in and occ.free(pts, p.radius):
                occ.add(pts, p.radius)
                L.objects.append(p)
                break
            ids.next = first


def _tracks_fit(L: _Layout, occ: _Occupancy, specs: list[_PersonSpec], tracks: list[_Track],
                walking: bool) -> bool:
    """Whether proposed tracks keep every person inside the room, clear of what is placed, and
    (a standing group) the members clear of one another."""
    camxz = (L.cam_x, L.cam_z)
    for spec, tr in zip(specs, tracks):
        pts = tr.samples()
        rad = _R_ARMS_OUT if spec.arms == "out" else _R_PERSON
        if not _inside(L.room, pts, _WALL_MARGIN if spec.arms != "out" else 0.55, camxz, 6.9) \
                or not occ.free(pts, rad, None):
            return False
    size = len(specs)
    all_ok = True
    if size > 1 and not walking:
        # standing group members must not interpenetrate each other
        for i in range(size):
            for j in range(i + 1, size):
                pi = tracks[i].samples()
                pj = tracks[j].samples()
                need = 0.5 * (specs[i].shoulder_width + specs[j].shoulder_width) * 0.5
                if _min_dist(pi, pj) < need:
                    all_ok = False
    return all_ok


def _place_people(rng: np.random.Generator, L: _Layout, occ: _Occupancy, n_people: int, hfov: float,
                  walk_prob: float) -> None:
    """People, singles and groups, standing or walking (a walker with probability ``walk_prob``),
    in place; a single standing person who finds no room is dropped."""
    group_id = 0
    placed = 0
    index = 0
    tries_total = 0
    while placed < n_people and tries_total < 3000:
        left = n_people - placed
        group = left >= 2 and rng.uniform() < 0.36
        walk = rng.uniform() < walk_prob
        if group:
            unit = ("walk_group", 2) if walk else ("stand_group", int(min(left, rng.integers(2, 4))))
        else:
            unit = ("walk", 1) if walk else ("stand", 1)
        kind, size = unit
        walking = kind.startswith("walk")
        specs = [_random_person(rng, index + j, walking) for j in range(size)]
        if size > 1:   # members of a group keep their arms to themselves
            for sp in specs:
                if sp.arms == "out":
                    sp.arms, sp.arm_out = "hanging", {}
        ok = False
        for _ in range(250 if kind == "stand" else 60):
            tries_total += 1
            tracks = _propose_tracks(rng, L, kind, specs, hfov)
            if tracks is None:
                continue
            gid = group_id if size > 1 else None
            if _tracks_fit(L, occ, specs, tracks, walking):
                for spec, tr in zip(specs, tracks):
                    spec.track = tr
                    spec.group = gid
                    spec.group_kind = kind if size > 1 else None
                    rad = _R_ARMS_OUT if spec.arms == "out" else _R_PERSON
                    occ.add(tr.samples(), rad, gid)
                    L.people.append(spec)
                ok = True
                break
        if ok:
            placed += size
            index += size
            if size > 1:
                group_id += 1
        elif kind != "stand":
            continue          # try another kind of unit
        else:
            # a single standing person found no room: give up on this one
            n_people -= 1


def _propose_tracks(rng: np.random.Generator, L: _Layout, kind: str, specs: list[_PersonSpec],
                    hfov: float) -> list[_Track] | None:
    """Candidate tracks for a unit of people (single or group)."""
    corridor = L.room.kind == "corridor"
    if kind in ("stand", "stand_group"):
        x, z = _sample_view_point(rng, L, hfov, 1.0, 6.5, 1.1)
        to_cam = math.atan2(L.cam_x - x, L.cam_z - z)
        if rng.uniform() < 0.55:
            heading = to_cam + float(rng.normal(0, 0.6))
        else:
            heading = float(rng.uniform(-math.pi, math.pi))
        if kind == "stand":
            return [_Track(static_xz=(x, z), static_heading=heading)]
        # group: shoulder to shoulder along the body's x axis, or one slightly behind
        right = np.array([math.cos(heading), -math.sin(heading)])     # person's +x in (x, z)
        fwd = np.array([math.sin(heading), math.cos(heading)])
        tracks = [_Track(static_xz=(x, z), static_heading=heading)]
        pos = np.array([x, z])
        for j in range(1, len(specs)):
            a, b = specs[j - 1], specs[j]
            if rng.uniform() < 0.6:
                gap = float(rng.uniform(0.0, 0.03))
                step = right * (0.5 * (a.shoulder_width + b.shoulder_width) + gap) \
                    + fwd * float(rng.uniform(-0.08, 0.08))
            else:
                step = right * float(rng.uniform(0.15, 0.3)) * rng.choice([-1, 1]) \
                    - fwd * (0.5 * (a.torso_depth + b.torso_depth) + float(rng.uniform(0.1, 0.3)))
            pos = pos + step
            hd = heading + float(rng.normal(0, 0.15))
            tracks.append(_Track(static_xz=(float(pos[0]), float(pos[1])), static_heading=hd))
        return tracks
    # walkers: a stadium path somewhere in view
    cx, cz = _sample_view_point(rng, L, hfov, 2.0, 5.8, 0.9)
    if corridor:   # walking up and down the corridor
        angle = float(rng.normal(0, 0.05))
        length = float(rng.uniform(1.0, 3.0))
        radius = float(rng.uniform(0.3, 0.45)) if kind == "walk" else float(rng.uniform(0.45, 0.6))
        lo = L.room.x0 + _WALL_MARGIN + radius + 0.05
        hi = L.room.x1 - _WALL_MARGIN - radius - 0.05
        if hi < lo:
            return None
        cx = float(rng.uniform(lo, hi))
        cz = L.cam_z + float(rng.uniform(1.2 + length / 2 + radius, 6.7 - length / 2 - radius)) \
            if 6.7 - length / 2 - radius > 1.2 + length / 2 + radius else L.cam_z + 3.5
    else:
        angle = float(rng.uniform(-math.pi, math.pi))
        length = float(rng.uniform(0.5, 4.0))
        radius = float(rng.uniform(0.35, 1.2)) if kind == "walk" else float(rng.uniform(0.6, 1.2))
    direction = int(rng.choice([-1, 1]))
    path = _Stadium((cx, cz), angle, length, radius, direction)
    s0 = float(rng.uniform(0, path.perimeter))
    speed = float(np.clip(rng.normal(1.2, 0.12), 0.9, 1.5))
    if kind == "walk":
        return [_Track(path=path, s0=s0, speed=speed)]
    a, b = specs
    if rng.uniform() < 0.6:   # side by side, shoulders touching
        half = 0.5 * (0.5 * (a.shoulder_width + b.shoulder_width) + float(rng.uniform(0.0, 0.03)))
        if half > radius - 0.1:
            return None
        return [_Track(path=path, s0=s0, speed=speed, offset=-half),
                _Track(path=path, s0=s0, speed=speed, offset=+half)]
    lag = 0.5 * (a.torso_depth + b.torso_depth) + float(rng.uniform(0.25, 0.45))
    lat = float(rng.uniform(0.1, 0.25))
    return [_Track(path=path, s0=s0, speed=speed, offset=0.0),
            _Track(path=path, s0=s0 - lag, speed=speed, offset=lat)]
