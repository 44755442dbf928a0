"""Rooms and objects of the ``people`` studio family (:mod:`pointloc.studio.scenes.people`):
floor, walls (with gaps), ceiling and doors (:func:`_build_room`), and the furniture and
human-sized distractors of :data:`DISTRACTOR_LABELS` (:func:`_make_object`).

World frame: origin on the floor, x right, y down, z forward; metres.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from ...errors import InputError
from ...transforms import Transform, rotation_x, rotation_y
from .. import render as rd
from .people_bodies import _jitter, _random_color, _rot_y_to, _yaw_pose

#: Labels of the human-sized non-person objects (``distractors`` parameter / truth ``label``).
DISTRACTOR_LABELS: tuple[str, ...] = (
    "coat_rack", "pillar", "door_frame", "cabinet", "chair", "plant", "cardboard_box",
)


# ------------------------------------------------------------------------------------------
# rooms, furniture and distractors
# ------------------------------------------------------------------------------------------
@dataclass
class _Placed:
    """An object group on the floor: primitives, truth label, footprint for collision checks."""

    label: str
    prims: list[rd.Primitive]
    xz: tuple[float, float]
    radius: float
    height: float
    kind: str  # "distractor" | "furniture"


@dataclass
class _Room:
    kind: str
    x0: float
    x1: float
    z0: float
    z1: float
    ceiling: float
    prims: list[rd.Primitive]
    openings: list[tuple[str, float, float, float]]   # (wall "l"|"r", z_from, z_to, top)


class _Ids:
    """Sequential object ids."""

    def __init__(self) -> None:
        self.next = 0

    def __call__(self) -> int:
        i = self.next
        self.next += 1
        return i


def _wall_segments(ids: _Ids, side: str, x: float, z0: float, z1: float, height: float,
                   openings: list[tuple[float, float, float]], mat: rd.Material,
                   recess_mat: rd.Material) -> list[rd.Primitive]:
    """A side wall at ``x`` from ``z0`` to ``z1`` (normal into the room) with door openings.

    Each opening (z_from, z_to, top) gets a recess 1.6 m deep behind it (two side planes and a
    back plane), so a doorway shows depth like a real open door.
    """
    yaw = math.pi / 2 if side == "l" else -math.pi / 2   # local +z = into the room
    out = -1.0 if side == "l" else 1.0                   # direction away from the room
    prims: list[rd.Primitive] = []

    def plane(label: str, zc: float, yc: float, w: float, h: float, xx: float, yaw_: float,
              m: rd.Material) -> None:
        prims.append(rd.Plane(id=ids(), label=label, material=m,
                              pose=Transform(rotation_y(yaw_), np.array([xx, yc, zc])), size=(w, h)))

    cuts = sorted(openings)
    z = z0
    for (a, b, top) in cuts:
        if a > z:
            plane("wall", (z + a) / 2, -height / 2, a - z, height, x, yaw, mat)
        plane("wall", (a + b) / 2, -(top + height) / 2, b - a, height - top, x, yaw, mat)
        depth = 1.6
        xb = x + out * depth
        plane("doorway", (a + b) / 2, -height / 2, b - a, height, xb, yaw, recess_mat)
        for zz, yw in ((a, 0.0), (b, math.pi)):
            prims.append(rd.Plane(id=ids(), label="doorway", material=recess_mat,
                                  pose=Transform(rotation_y(yw), np.array([x + out * depth / 2, -height / 2, zz])),
                                  size=(depth, height)))
        z = b
    if z1 > z:
        plane("wall", (z + z1) / 2, -height / 2, z1 - z, height, x, yaw, mat)
    return prims


def _room_dims(rng: np.random.Generator, kind: str, cam_x: float,
               size: tuple[float, float] | None = None) -> tuple[float, float, float, float]:
    """Side walls x0, x1, depth (far wall z) and ceiling height of a room or corridor (m)."""
    if kind == "room":
        width = float(rng.uniform(5.0, 8.0))
        depth = float(rng.uniform(7.5, 10.0))
        ceiling = float(rng.uniform(2.5, 3.0))
    else:
        width = float(rng.uniform(1.9, 3.0))
        depth = float(rng.uniform(14.0, 25.0))
        ceiling = float(rng.uniform(2.4, 2.8))
    if size is not None:
        width, depth = float(size[0]), float(size[1])
    shift = float(rng.uniform(-0.25, 0.25)) * (width - 1.2)
    return cam_x - width / 2 + shift, cam_x + width / 2 + shift, depth, ceiling


def _build_room(rng: np.random.Generator, ids: _Ids, kind: str,
                dims: tuple[float, float, float, float],
                door_openings: list[tuple[str, float, float, float]]) -> _Room:
    """Floor, walls and ceiling of a room or corridor (openings for door frames)."""
    x0, x1, depth, ceiling = dims
    width = x1 - x0
    z0, z1 = -0.8, depth
    floor_col = [(0.45, 0.35, 0.25), (0.55, 0.55, 0.52), (0.30, 0.32, 0.36), (0.62, 0.50, 0.36)][rng.integers(4)]
    floor_tex = ["noise", "checker"][int(rng.uniform() < 0.35)]
    fc = _jitter(rng, floor_col, 0.04)
    floor_mat = rd.Material(color=fc, texture=floor_tex,
                            texture_scale=0.5 if floor_tex == "checker" else 0.3,
                            seed=int(rng.integers(1 << 30)),
                            color2=tuple((0.45 if floor_tex == "checker" else 0.7) * c for c in fc))
    wall_col = _jitter(rng, (0.82, 0.80, 0.74), 0.08)
    wall_mat = rd.Material(color=wall_col, texture="noise", texture_scale=0.4,
                           seed=int(rng.integers(1 << 30)), color2=tuple(0.85 * c for c in wall_col))
    ceil_mat = rd.Material(color=(0.9, 0.9, 0.88), texture="noise", texture_scale=0.6,
                           seed=int(rng.integers(1 << 30)), color2=(0.8, 0.8, 0.78))
    recess_col = _jitter(rng, (0.35, 0.33, 0.30), 0.05)
    recess_mat = rd.Material(color=recess_col, texture="noise", texture_scale=0.4,
                             seed=int(rng.integers(1 << 30)), color2=tuple(0.7 * c for c in recess_col))
    big = 2 * max(width, depth) + 8
    prims: list[rd.Primitive] = [
        rd.Plane(id=ids(), label="floor", material=floor_mat,
                 pose=Transform(rotation_x(math.pi / 2), np.array([(x0 + x1) / 2, 0.0, (z0 + z1) / 2])),
                 size=(big, big)),
        rd.Plane(id=ids(), label="ceiling", material=ceil_mat,
                 pose=Transform(rotation_x(-math.pi / 2), np.array([(x0 + x1) / 2, -ceiling, (z0 + z1) / 2])),
                 size=(big, big)),
        rd.Plane(id=ids(), label="wall", material=wall_mat,                       # back wall
                 pose=Transform(rotation_y(math.pi), np.array([(x0 + x1) / 2, -ceiling / 2, z1])),
                 size=(width, ceiling)),
        rd.Plane(id=ids(), label="wall", material=wall_mat,                       # wall behind camera
                 pose=Transform(np.eye(3), np.array([(x0 + x1) / 2, -ceiling / 2, z0])),
                 size=(width, ceiling)),
    ]
    for side, x in (("l", x0), ("r", x1)):
        ops = [(a, b, top) for (s, a, b, top) in door_openings if s == side]
        prims += _wall_segments(ids, side, x, z0, z1, ceiling, ops, wall_mat, recess_mat)
    # ceiling lamps (flat boxes)
    lamp = rd.Material(color=(0.95, 0.95, 0.9), seed=1)
    for zl in np.arange(1.5, min(z1, 16.0), 2.5 if kind == "corridor" else 3.0):
        prims.append(rd.Box(id=ids(), label="lamp", material=lamp,
                            pose=_yaw_pose((x0 + x1) / 2, -ceiling + 0.03, float(zl)),
                            size=(0.6 if kind == "room" else 0.3, 0.06, 1.2)))
    return _Room(kind, x0, x1, z0, z1, ceiling, prims, door_openings)


def _mat(rng: np.random.Generator, color: Sequence[float], texture: str | None = "noise",
         scale: float = 0.08, jitter: float = 0.05, specular: float = 0.0) -> rd.Material:
    return rd.Material(color=_jitter(rng, color, jitter), texture=texture, texture_scale=scale,
                       seed=int(rng.integers(1 << 30)), specular=specular)


class _Parts:
    """Primitives of one object standing at floor point (x, z), turned by ``yaw``; coordinates
    in the object's frame (x right, UP, z forward) relative to that point, metres; ``yaw`` in
    radians. ``ids`` gives each primitive its object id; every primitive is labelled ``label``."""

    def __init__(self, ids: Any, label: str, x: float, z: float, yaw: float) -> None:
        self.ids, self.label, self.x, self.z, self.yaw = ids, label, x, z, yaw
        self.R = rotation_y(yaw)
        self.prims: list[rd.Primitive] = []

    def _at(self, c: Sequence[float]) -> np.ndarray:
        return np.array([self.x, 0.0, self.z]) + self.R @ np.array([c[0], -c[1], c[2]], float)

    def box(self, c: Sequence[float], size: Sequence[float], m: rd.Material, yaw: float = 0.0) -> None:
        R = self.R @ rotation_y(yaw) if yaw else self.R
        self.prims.append(rd.Box(id=self.ids(), label=self.label, material=m, pose=Transform(R, self._at(c)),
                                 size=tuple(float(v) for v in size)))

    def cyl(self, c: Sequence[float], radius: float, height: float, m: rd.Material) -> None:
        self.prims.append(rd.Cylinder(id=self.ids(), label=self.label, material=m, pose=Transform(self.R, self._at(c)),
                                      radius=float(radius), height=float(height)))

    def ell(self, c: Sequence[float], radii: Sequence[float], m: rd.Material) -> None:
        self.prims.append(rd.Ellipsoid(id=self.ids(), label=self.label, material=m,
                                       pose=Transform(self.R, self._at(c)), radii=tuple(float(v) for v in radii)))

    def cap(self, a: Sequence[float], b: Sequence[float], radius: float, m: rd.Material) -> None:
        pa, pb = self._at(a), self._at(b)
        self.prims.append(rd.Capsule(id=self.ids(), label=self.label, material=m,
                                     pose=Transform(_rot_y_to(pb - pa), (pa + pb) / 2), radius=float(radius),
                                     length=float(np.linalg.norm(pb - pa))))

    def cone(self, y0: float, y1: float, r0: float, r1: float, m: rd.Material, steps: int = 6) -> None:
        """A cone (frustum) from radius r0 at height y0 to r1 at y1, as stacked cylinders."""
        hs = (y1 - y0) / steps
        for i in range(steps):
            r = r0 + (r1 - r0) * (i + 0.5) / steps
            self.cyl((0.0, y0 + (i + 0.5) * hs, 0.0), r, hs, m)


def _build_coat_rack(P: _Parts, rng: np.random.Generator, room: _Room) -> tuple[float, float]:
    """A coat rack with a coat on one hook (and a hat on top half the time). Returns the footprint radius and the height (m)."""
    h = float(rng.uniform(1.70, 1.85))
    metal = _mat(rng, [(0.15, 0.12, 0.1), (0.6, 0.6, 0.62), (0.45, 0.3, 0.18)][rng.integers(3)],
                 None, specular=0.3)
    P.cyl((0, 0.015, 0), 0.22, 0.03, metal)
    P.cyl((0, h / 2, 0), 0.018, h - 0.02, metal)
    P.prims.append(rd.Sphere(id=P.ids(), label=P.label, material=metal,
                       pose=Transform(np.eye(3), np.array([P.x, -h, P.z])), radius=0.03))
    for a in np.arange(4) * math.pi / 2 + rng.uniform(0, math.pi / 2):
        d = np.array([math.cos(a), 0.0, math.sin(a)])
        P.cap((0, h - 0.12, 0), (0.14 * d[0], h - 0.05, 0.14 * d[2]), 0.01, metal)
    coat = _mat(rng, _random_color(rng, (0.2, 0.6), (0.1, 0.6)), "noise", 0.04)
    # a coat hanging from one hook: shoulders, body, sleeves
    cz = 0.13
    P.ell((0, h - 0.20, cz), (0.21, 0.07, 0.09), coat)
    P.box((0, h - 0.62, cz), (0.42, 0.80, 0.14), coat)
    P.cap((0.19, h - 0.24, cz), (0.21, h - 0.80, cz + 0.02), 0.045, coat)
    P.cap((-0.19, h - 0.24, cz), (-0.21, h - 0.80, cz + 0.02), 0.045, coat)
    if rng.uniform() < 0.5:  # a hat on the top
        P.ell((0, h + 0.05, 0), (0.14, 0.06, 0.14), _mat(rng, _random_color(rng), "noise", 0.03))
        h += 0.11
    return 0.35, h


def _build_pillar(P: _Parts, rng: np.random.Generator, room: _Room) -> tuple[float, float]:
    """A square or round pillar from floor to ceiling. Returns the footprint radius and the height (m)."""
    m = _mat(rng, (0.75, 0.74, 0.70), "noise", 0.3)
    h = room.ceiling
    if rng.uniform() < 0.5:
        s = float(rng.uniform(0.3, 0.5))
        P.box((0, h / 2, 0), (s, h, s), m)
        r = s * 0.71
    else:
        r = float(rng.uniform(0.15, 0.3))
        P.cyl((0, h / 2, 0), r, h, m)
    return r + 0.05, h


def _build_cabinet(P: _Parts, rng: np.random.Generator, room: _Room) -> tuple[float, float]:
    """A tall cabinet with two handles. Returns the footprint radius and the height (m)."""
    w, h, d = float(rng.uniform(0.5, 1.0)), float(rng.uniform(1.5, 2.0)), float(rng.uniform(0.4, 0.6))
    m = _mat(rng, [(0.55, 0.40, 0.25), (0.85, 0.85, 0.82), (0.4, 0.42, 0.45), (0.2, 0.2, 0.22)][rng.integers(4)],
             "noise", 0.15)
    P.box((0, h / 2, 0), (w, h, d), m)
    handle = _mat(rng, (0.7, 0.7, 0.7), None, specular=0.5)
    for sx in (-0.04, 0.04):
        P.box((sx, h * 0.52, d / 2 + 0.015), (0.02, 0.2, 0.03), handle)
    return 0.5 * math.hypot(w, d) + 0.05, h


def _build_chair(P: _Parts, rng: np.random.Generator, room: _Room) -> tuple[float, float]:
    """A chair (a jacket over the backrest half the time). Returns the footprint radius and the height (m)."""
    m = _mat(rng, _random_color(rng, (0.1, 0.6), (0.15, 0.7)), "noise", 0.05)
    legs = _mat(rng, (0.2, 0.2, 0.2), None, specular=0.3)
    seat_h = float(rng.uniform(0.43, 0.48))
    back_top = float(rng.uniform(0.85, 1.05))
    P.box((0, seat_h, 0), (0.46, 0.05, 0.45), m)
    for sx in (-0.2, 0.2):
        for sz in (-0.19, 0.19):
            P.cyl((sx, seat_h / 2, sz), 0.015, seat_h - 0.02, legs)
    P.box((0, (seat_h + back_top) / 2 + 0.03, -0.21), (0.44, back_top - seat_h - 0.03, 0.04), m)
    h = back_top
    if rng.uniform() < 0.5:  # a jacket over the backrest
        coat = _mat(rng, _random_color(rng, (0.2, 0.6), (0.1, 0.6)), "noise", 0.04)
        P.box((0, back_top - 0.22, -0.21), (0.48, 0.46, 0.1), coat)
        P.ell((0, back_top - 0.02, -0.21), (0.24, 0.04, 0.07), coat)
        h = back_top + 0.02
    return 0.38, h


def _build_plant(P: _Parts, rng: np.random.Generator, room: _Room) -> tuple[float, float]:
    """A potted plant: pot, stem and 3-6 blobs of leaves. Returns the footprint radius and the height (m)."""
    pot_r = float(rng.uniform(0.13, 0.22))
    pot_h = float(rng.uniform(0.3, 0.45))
    h = float(rng.uniform(1.2, 1.9))
    pot_col = [(0.6, 0.3, 0.18), (0.85, 0.85, 0.82), (0.2, 0.2, 0.2)][rng.integers(3)]
    P.cyl((0, pot_h / 2, 0), pot_r, pot_h, _mat(rng, pot_col, "noise", 0.1))
    P.cyl((0, (pot_h + h * 0.6) / 2, 0), 0.02, h * 0.6 - pot_h, _mat(rng, (0.35, 0.25, 0.12), None))
    leaf = _mat(rng, (0.18, 0.42, 0.15), "noise", 0.03, jitter=0.06)
    span = h - pot_h
    blobs = int(rng.integers(3, 7))
    top = pot_h
    for b in range(blobs):
        fy = pot_h + span * rng.uniform(0.35, 0.85)
        rr = (float(rng.uniform(0.16, 0.32)), float(rng.uniform(0.14, 0.26)), float(rng.uniform(0.16, 0.32)))
        fy = min(fy, h - rr[1])
        off = rng.uniform(-0.12, 0.12, 2)
        P.ell((off[0], fy, off[1]), rr, leaf)
        top = max(top, fy + rr[1])
    return 0.38, top


def _build_cardboard_box(P: _Parts, rng: np.random.Generator, room: _Room) -> tuple[float, float]:
    """A tall cardboard box with tape on top. Returns the footprint radius and the height (m)."""
    w, h, d = float(rng.uniform(0.45, 0.65)), float(rng.uniform(1.5, 1.9)), float(rng.uniform(0.3, 0.5))
    m = _mat(rng, (0.62, 0.46, 0.30), "noise", 0.08, jitter=0.04)
    P.box((0, h / 2, 0), (w, h, d), m)
    tape = _mat(rng, (0.75, 0.62, 0.45), None, jitter=0.03)
    P.box((0, h - 0.004, 0), (0.06, 0.012, d + 0.004), tape)
    return 0.5 * math.hypot(w, d) + 0.05, h


def _build_table(P: _Parts, rng: np.random.Generator, room: _Room) -> tuple[float, float]:
    """A table on four legs. Returns the footprint radius and the height (m)."""
    w, d, h = float(rng.uniform(1.0, 1.6)), float(rng.uniform(0.6, 0.9)), float(rng.uniform(0.72, 0.76))
    m = _mat(rng, [(0.55, 0.40, 0.25), (0.85, 0.85, 0.82), (0.3, 0.3, 0.3)][rng.integers(3)], "noise", 0.2)
    P.box((0, h - 0.015, 0), (w, 0.03, d), m)
    for sx in (-w / 2 + 0.05, w / 2 - 0.05):
        for sz in (-d / 2 + 0.05, d / 2 - 0.05):
            P.box((sx, (h - 0.03) / 2, sz), (0.05, h - 0.03, 0.05), m)
    return 0.5 * math.hypot(w, d) + 0.05, h


def _build_shelf(P: _Parts, rng: np.random.Generator, room: _Room) -> tuple[float, float]:
    """A low shelf with a row of books. Returns the footprint radius and the height (m)."""
    w, h, d = float(rng.uniform(0.8, 1.6)), float(rng.uniform(0.8, 1.3)), 0.35
    m = _mat(rng, [(0.55, 0.40, 0.25), (0.85, 0.85, 0.82)][rng.integers(2)], "noise", 0.2)
    P.box((0, h / 2, 0), (w, h, d), m)
    books = _mat(rng, _random_color(rng), "stripes", 0.03)
    P.box((0, h / 2 + 0.1, d / 2 + 0.005), (w - 0.1, 0.25, 0.01), books)
    return 0.5 * math.hypot(w, d) + 0.05, h


def _build_sofa(P: _Parts, rng: np.random.Generator, room: _Room) -> tuple[float, float]:
    """A sofa: seat, backrest and arms. Returns the footprint radius and the height (m)."""
    w, d = float(rng.uniform(1.6, 2.2)), 0.85
    m = _mat(rng, _random_color(rng, (0.1, 0.5), (0.2, 0.6)), "noise", 0.05)
    P.box((0, 0.22, 0.05), (w, 0.44, d - 0.1), m)
    P.box((0, 0.45, -d / 2 + 0.1), (w, 0.9, 0.2), m)
    for sx in (-w / 2 + 0.1, w / 2 - 0.1):
        P.box((sx, 0.32, 0.0), (0.2, 0.64, d), m)
    return 0.5 * math.hypot(w, d) + 0.05, 0.9


def _build_bench(P: _Parts, rng: np.random.Generator, room: _Room) -> tuple[float, float]:
    """A bench on two legs. Returns the footprint radius and the height (m)."""
    w = float(rng.uniform(1.2, 2.0))
    m = _mat(rng, (0.5, 0.36, 0.22), "stripes", 0.05)
    P.box((0, 0.44, 0), (w, 0.04, 0.38), m)
    for sx in (-w / 2 + 0.1, w / 2 - 0.1):
        P.box((sx, 0.21, 0), (0.05, 0.42, 0.34), _mat(rng, (0.2, 0.2, 0.2), None))
    return 0.5 * math.hypot(w, 0.38) + 0.05, 0.46


#: Label -> builder of the distractors and furniture of :func:`_make_object`.
_OBJECT_BUILDERS = {
    "coat_rack": _build_coat_rack,
    "pillar": _build_pillar,
    "cabinet": _build_cabinet,
    "chair": _build_chair,
    "plant": _build_plant,
    "cardboard_box": _build_cardboard_box,
    "table": _build_table,
    "shelf": _build_shelf,
    "sofa": _build_sofa,
    "bench": _build_bench,
}


def _make_object(rng: np.random.Generator, ids: _Ids, label: str, x: float, z: float, yaw: float,
                 room: _Room) -> _Placed:
    """Primitives of one distractor or furniture item standing at floor point (x, z) (m, world
    frame), its front turned by ``yaw`` (radians) about the vertical.

    Raises
    ------
    InputError
        An unknown ``label``.
    """
    if label == "door_frame":
        # (x, z) is the middle of the doorway on a side wall; built in _place_door
        raise AssertionError("door frames are built by _make_door")
    build = _OBJECT_BUILDERS.get(label)
    if build is None:
        raise InputError(f"unknown object label {label!r}")
    P = _Parts(ids, label, x, z, yaw)
    radius, height = build(P, rng, room)
    kind = "distractor" if label in DISTRACTOR_LABELS else "furniture"
    return _Placed(label, P.prims, (x, z), radius, height, kind)


def _make_door(rng: np.random.Generator, ids: _Ids, side: str, room: _Room, zc: float, width: float,
               top: float) -> _Placed:
    """Door frame (jambs, lintel) and an open door leaf at a doorway of a side wall."""
    x = room.x0 if side == "l" else room.x1
    into = 1.0 if side == "l" else -1.0           # +x into the room for the left wall
    P: list[rd.Primitive] = []
    frame = _mat(rng, [(0.9, 0.9, 0.88), (0.5, 0.36, 0.22), (0.3, 0.3, 0.32)][rng.integers(3)], "noise", 0.2)
    leaf = _mat(rng, [(0.7, 0.55, 0.38), (0.85, 0.85, 0.82), (0.45, 0.5, 0.55)][rng.integers(3)], "noise", 0.15)
    jw, jd = 0.07, 0.14
    for zz in (zc - width / 2 - jw / 2, zc + width / 2 + jw / 2):
        P.append(rd.Box(id=ids(), label="door_frame", material=frame,
                        pose=_yaw_pose(x + into * 0.02, -(top + 0.05) / 2, zz), size=(jd, top + 0.05, jw)))
    P.append(rd.Box(id=ids(), label="door_frame", material=frame,
                    pose=_yaw_pose(x + into * 0.02, -(top + 0.025), zc), size=(jd, 0.05, width + 2 * jw)))
    # door leaf hinged at the far jamb, opened into the room by 'ang'
    ang = float(rng.uniform(math.radians(15), math.radians(85)))
    hinge_z = zc + width / 2
    lw = width - 0.01
    # leaf centre: from the hinge along the direction rotated by ang from -z toward into-room
    dirv = np.array([into * math.sin(ang), 0.0, -math.cos(ang)])
    centre = np.array([x + into * 0.04, -top / 2, hinge_z]) + dirv * lw / 2
    yaw = math.atan2(dirv[0], dirv[2])
    P.append(rd.Box(id=ids(), label="door_frame", material=leaf,
                    pose=Transform(rotation_y(yaw), centre), size=(0.04, top - 0.01, lw)))
    handle_c = centre + dirv * (lw / 2 - 0.08) + np.array([0.0, top / 2 - 1.0, 0.0])
    P.append(rd.Sphere(id=ids(), label="door_frame", material=_mat(rng, (0.7, 0.7, 0.7), None, specular=0.6),
                       pose=Transform(np.eye(3), handle_c + np.cross(dirv, [0, 1, 0]) * 0.04), radius=0.03))
    foot = (x, zc)
    return _Placed("door_frame", P, foot, 0.0, top + 0.05, "distractor")
