"""Cluttered rooms for the ``people`` studio family: the human-sized things real rooms hold.

Chapter 0 (``docs/chapters/00-studio.md``, section "People scene"), used by chapter 6
(``notebooks/06-human-detection.ipynb``). ``people.generate(seed, clutter=True)`` adds, with a
random stream of its own (the scene without clutter is unchanged), what the real Kinect frames
of ``uc3m-people`` and the PCL office show and the plain studio rooms lacked:

- bookshelves full of books (runs of books of uneven height and depth on five or six shelves),
  against a wall;
- potted plants (a leafy crown on a thin stem, 1.2 to 1.9 m), coat racks with a coat;
- coats hanging on wall hooks (their hem well above the floor);
- office chairs (five-star base, tall backrest, sometimes a headrest and a jacket);
- cabinets, half of them black lacquer (dark and shiny: the Kinect loses depth on them);
- standing lamps (a shade the size of a head on a thin pole);
- a 1.3 m cone-shaped robot with a round head;
- people standing against a wall (their back 2 to 12 cm from it) or beside a piece of clutter,
  0.5 to 5 m from the camera, arms hanging, raised above the head, pointing or held out, and
  as tall as real people are (1.40 to 2.0 m: women about 1.63 m, men 1.77 m).

Every object is a truth ``distractor`` with its ``label`` (:data:`CLUTTER_LABELS`), and every
added person a truth person with ``placement`` ``"wall"`` or ``"furniture"``.
"""
from __future__ import annotations

import math
from typing import Any, Sequence

import numpy as np

from .. import render as rd
from .people_bodies import _random_color, _random_person, _Track
from .people_layout import _R_PERSON
from .people_rooms import _make_object, _mat, _Parts, _Placed

__all__ = ["CLUTTER_LABELS", "make_clutter_object", "add_clutter", "clutter_room"]

#: Labels of the clutter objects (truth ``distractors[].label``).
CLUTTER_LABELS: tuple[str, ...] = (
    "bookshelf", "plant", "coat_rack", "wall_coat", "office_chair", "cabinet", "standing_lamp", "robot",
)

_DARK = [(0.03, 0.03, 0.035), (0.06, 0.05, 0.05), (0.1, 0.1, 0.12)]


def _coat(P: _Parts, rng: np.random.Generator, top: float, cz: float, color: Sequence[float]) -> float:
    """A coat hanging from a hook at height ``top``: shoulders, body, sleeves; returns its top (m)."""
    m = _mat(rng, color, "noise", 0.04)
    length = float(rng.uniform(0.75, 1.05))
    w = float(rng.uniform(0.40, 0.50))
    P.ell((0.0, top - 0.08, cz), (w / 2, 0.07, 0.09), m)
    P.box((0.0, top - 0.08 - length / 2, cz), (w, length, 0.13), m)
    for sx in (-1.0, 1.0):
        P.cap((sx * (w / 2 - 0.02), top - 0.12, cz), (sx * (w / 2 + 0.01), top - 0.12 - 0.6 * length, cz + 0.02),
              0.045, m)
    if rng.uniform() < 0.4:  # a hood or a hat above the hook: a head-sized blob
        P.ell((0.0, top + 0.04, cz - 0.02), (0.11, 0.08, 0.10), m)
        return top + 0.12
    return top - 0.01


def make_clutter_object(rng: np.random.Generator, ids: Any, label: str, x: float, z: float, yaw: float,
                        room: Any) -> Any:
    """Primitives of one clutter object (:data:`CLUTTER_LABELS`) standing at floor point (x, z).

    ``yaw`` turns the object's front (local +z) about the vertical; wall objects (bookshelf,
    wall coat) have their back at the floor point's far side.

    Returns
    -------
    people_rooms._Placed
        Primitives, label, footprint (x, z), radius and height (m).
    """
    if label in ("plant", "coat_rack"):
        return _make_object(rng, ids, label, x, z, yaw, room)
    P = _Parts(ids, label, x, z, yaw)
    if label == "bookshelf":
        w, h, d = float(rng.uniform(0.8, 1.3)), float(rng.uniform(1.6, 2.1)), float(rng.uniform(0.28, 0.36))
        wood = _mat(rng, [(0.55, 0.40, 0.25), (0.85, 0.85, 0.82), (0.25, 0.18, 0.12)][rng.integers(3)], "noise", 0.2)
        t = 0.02
        for sx in (-1.0, 1.0):
            P.box((sx * (w / 2 - t / 2), h / 2, 0.0), (t, h, d), wood)
        P.box((0.0, h / 2, -d / 2 + 0.005), (w, h, 0.01), wood)  # back panel
        n = int(rng.integers(5, 7))
        gap = (h - t) / n
        for i in range(n + 1):
            P.box((0.0, i * gap + t / 2, 0.0), (w - 2 * t, t, d), wood)
        for i in range(n):  # runs of books: uneven heights, depths and protrusions
            u = -w / 2 + t
            while u < w / 2 - t - 0.06:
                run = min(float(rng.uniform(0.08, 0.30)), w / 2 - t - u)
                if rng.uniform() < 0.12:
                    u += run  # a gap on the shelf
                    continue
                bh = float(rng.uniform(0.55, 0.92)) * (gap - t)
                bd = float(rng.uniform(0.15, d - 0.03))
                front = float(rng.uniform(-0.03, 0.0))
                col = _random_color(rng, (0.2, 0.8), (0.1, 0.7))
                P.box((u + run / 2, i * gap + t + bh / 2, d / 2 - bd / 2 + front), (run - 0.004, bh, bd),
                      _mat(rng, col, "stripes", float(rng.uniform(0.02, 0.04))))
                u += run
        return _Placed(label, P.prims, (x, z), 0.5 * math.hypot(w, d) + 0.05, h, "distractor")
    if label == "wall_coat":
        # one to three coats on hooks of a wall rail; (x, z) is the point on the wall below the rail
        top = float(rng.uniform(1.6, 1.85))
        n = int(rng.integers(1, 4))
        rail = _mat(rng, (0.6, 0.6, 0.62), None, specular=0.4)
        span = 0.45 * n
        P.box((0.0, top + 0.02, 0.01), (span + 0.1, 0.05, 0.02), rail)
        height = top + 0.045  # the rail
        for i in range(n):
            col = _DARK[rng.integers(len(_DARK))] if rng.uniform() < 0.5 else _random_color(rng, (0.2, 0.6), (0.1, 0.5))
            height = max(height, _coat_at(P, rng, top, (i - (n - 1) / 2) * 0.45, col))
        return _Placed(label, P.prims, (x, z), 0.3 + 0.2 * n, height, "distractor")
    if label == "office_chair":
        m = _mat(rng, _DARK[rng.integers(len(_DARK))] if rng.uniform() < 0.6 else _random_color(rng, (0.2, 0.6), (0.1, 0.4)),
                 "noise", 0.03)
        metal = _mat(rng, (0.15, 0.15, 0.16), None, specular=0.5)
        for k in range(5):  # five-star base with casters
            a = 2 * math.pi * k / 5
            P.box((0.3 * 0.5 * math.sin(a), 0.08, 0.3 * 0.5 * math.cos(a)), (0.04, 0.03, 0.32), metal, yaw=a)
            P.ell((0.3 * math.sin(a), 0.03, 0.3 * math.cos(a)), (0.03, 0.03, 0.03), metal)
        seat = float(rng.uniform(0.44, 0.54))
        P.cyl((0.0, (seat + 0.1) / 2, 0.0), 0.03, seat - 0.1, metal)
        P.box((0.0, seat, 0.02), (0.5, 0.08, 0.48), m)
        back_top = seat + float(rng.uniform(0.5, 0.75))
        P.box((0.0, (seat + 0.15 + back_top) / 2, -0.23), (0.46, back_top - seat - 0.15, 0.08), m)
        P.box((0.0, seat + 0.1, -0.24), (0.06, 0.2, 0.04), metal)
        h = back_top
        if rng.uniform() < 0.4:  # a headrest
            P.ell((0.0, back_top + 0.09, -0.22), (0.14, 0.08, 0.05), m)
            h = back_top + 0.17
        if rng.uniform() < 0.4:  # a jacket over the backrest
            jm = _mat(rng, _random_color(rng, (0.2, 0.6), (0.1, 0.6)), "noise", 0.04)
            P.box((0.0, back_top - 0.22, -0.24), (0.52, 0.46, 0.12), jm)
            P.ell((0.0, back_top - 0.01, -0.24), (0.25, 0.05, 0.08), jm)
        return _Placed(label, P.prims, (x, z), 0.4, h, "distractor")
    if label == "cabinet":
        w, h, d = float(rng.uniform(0.5, 1.1)), float(rng.uniform(1.0, 1.9)), float(rng.uniform(0.35, 0.55))
        lacquer = rng.uniform() < 0.5
        if lacquer:  # black lacquer: dark and shiny
            m = _mat(rng, _DARK[rng.integers(len(_DARK))], None, jitter=0.01, specular=0.7)
        else:
            m = _mat(rng, [(0.55, 0.40, 0.25), (0.85, 0.85, 0.82), (0.4, 0.42, 0.45)][rng.integers(3)], "noise", 0.15)
        P.box((0.0, h / 2, 0.0), (w, h, d), m)
        if rng.uniform() < 0.5:  # things on top (a vase, a box)
            P.cyl((float(rng.uniform(-w / 3, w / 3)), h + 0.12, 0.0), 0.06, 0.24, _mat(rng, _random_color(rng), "noise", 0.05))
            h += 0.24
        return _Placed(label, P.prims, (x, z), 0.5 * math.hypot(w, d) + 0.05, h, "distractor")
    if label == "standing_lamp":
        h = float(rng.uniform(1.45, 1.85))
        metal = _mat(rng, [(0.1, 0.1, 0.1), (0.7, 0.7, 0.72), (0.6, 0.5, 0.3)][rng.integers(3)], None, specular=0.4)
        P.cyl((0.0, 0.015, 0.0), 0.16, 0.03, metal)
        P.cyl((0.0, h / 2, 0.0), 0.013, h - 0.03, metal)
        shade = _mat(rng, [(0.9, 0.88, 0.8), (0.8, 0.7, 0.55), (0.2, 0.2, 0.22)][rng.integers(3)], "noise", 0.05)
        rb, rt = float(rng.uniform(0.16, 0.25)), float(rng.uniform(0.09, 0.14))
        sh = float(rng.uniform(0.22, 0.32))
        P.cone(h - sh, h, rb, rt, shade, steps=4)
        return _Placed(label, P.prims, (x, z), 0.3, h, "distractor")
    if label == "robot":
        # a 1.3 m cone-shaped service robot: a wide base, a tapering body, a round head
        body = _mat(rng, [(0.9, 0.9, 0.9), (0.2, 0.2, 0.22), (0.75, 0.1, 0.1)][rng.integers(3)], None, specular=0.3)
        dark = _mat(rng, (0.05, 0.05, 0.06), None, specular=0.5)
        h = float(rng.uniform(1.25, 1.35))
        P.cyl((0.0, 0.09, 0.0), 0.27, 0.18, dark)
        P.cone(0.18, h - 0.26, 0.25, 0.11, body, steps=7)
        P.ell((0.0, h - 0.14, 0.0), (0.13, 0.14, 0.13), body)
        P.box((0.0, h - 0.5, 0.15), (0.16, 0.11, 0.02), dark)  # a screen on the chest
        return _Placed(label, P.prims, (x, z), 0.35, h, "distractor")
    raise ValueError(f"unknown clutter label {label!r}")


def _coat_at(P: _Parts, rng: np.random.Generator, top: float, dx: float, color: Sequence[float]) -> float:
    """A coat on the hook ``dx`` metres along the rail (see :func:`_coat`); returns its top (m)."""
    P.x, P.z = P.x + P.R[0, 0] * dx, P.z + P.R[2, 0] * dx
    try:
        return _coat(P, rng, top, 0.09, color)
    finally:
        P.x, P.z = P.x - P.R[0, 0] * dx, P.z - P.R[2, 0] * dx


# ------------------------------------------------------------------------------------------
# placing clutter and people beside it
# ------------------------------------------------------------------------------------------
_WALL_LABELS = ("bookshelf", "wall_coat")


def clutter_room(rng: np.random.Generator) -> tuple[tuple[float, float], float, float, int]:
    """A cluttered room's size (width 3.2-6 m, depth 3.5-6.5 m: walls 2 to 5 m away, as in
    real offices and living rooms), camera height (0.5-1.5 m: robots carry low cameras), its
    downward tilt (degrees; a camera below 0.9 m looks up by up to 12) and the number of people
    placed freely in it (0 to 2; :func:`add_clutter` adds the others)."""
    size = (float(rng.uniform(3.2, 6.0)), float(rng.uniform(3.5, 6.5)))
    h = float(rng.uniform(0.5, 1.5))
    # a low camera looks up a little to see whole people (the uc3m robot: 0.53 m, 8 degrees up)
    tilt = float(rng.uniform(-12.0, 0.0)) if h < 0.9 else float(rng.uniform(-3.0, 10.0))
    return size, h, tilt, int(rng.integers(0, 3))


def _wall_spot(rng: np.random.Generator, L: Any, hfov: float, depth: float) -> tuple[float, float, float] | None:
    """A floor point ``depth`` in front of a wall in view (back wall, or a side wall where the
    camera sees it), and the yaw that faces into the room."""
    room = L.room
    opts = ["back"]
    half = math.tan(hfov / 2)
    for side, xw in (("l", room.x0), ("r", room.x1)):
        z_seen = abs(xw - L.cam_x) / half + 0.3
        if z_seen < min(5.0, room.z1 - 0.6):
            opts.append(side)
    side = opts[int(rng.integers(len(opts)))]
    if side == "back":
        zb = room.z1 - depth
        xm = L.cam_x + (zb - L.cam_z) * half * 0.85
        return float(rng.uniform(max(room.x0 + 0.5, L.cam_x - xm), min(room.x1 - 0.5, L.cam_x + xm))), zb, math.pi
    xw = room.x0 if side == "l" else room.x1
    z_seen = abs(xw - L.cam_x) / half + 0.3
    z = float(rng.uniform(z_seen, min(5.0, room.z1 - 0.6)))
    return (xw + depth, z, math.pi / 2) if side == "l" else (xw - depth, z, -math.pi / 2)


def _free(occ: list[tuple[np.ndarray, float]], xz: Sequence[float], radius: float) -> bool:
    p = np.asarray(xz, float)
    return all(float(np.min(np.linalg.norm(np.atleast_2d(q) - p, axis=1))) >= r + radius for q, r in occ)


def _arm_pose(rng: np.random.Generator) -> tuple[str, dict[str, tuple[float, float, float]]]:
    """An arm pose of a standing person: hanging, one arm raised above the head, pointing, or both out."""
    r = rng.uniform()
    sd = ["r", "l"][int(rng.integers(2))]
    if r < 0.35:
        return "hanging", {}
    if r < 0.6:
        return "raised", {sd: (math.radians(rng.uniform(120, 170)), math.radians(rng.uniform(10, 50)),
                               math.radians(rng.uniform(0, 20)))}
    if r < 0.8:
        return "pointing", {sd: (math.radians(rng.uniform(50, 95)), math.radians(rng.uniform(30, 90)),
                                 math.radians(rng.uniform(0, 10)))}
    return "out", {s: (math.radians(rng.uniform(0, 20)), math.radians(rng.uniform(70, 95)),
                       math.radians(rng.uniform(0, 15))) for s in ("r", "l")}


def add_clutter(rng: np.random.Generator, L: Any, ids: Any, hfov: float, n_objects: int | None = None,
                n_people: int | None = None) -> dict[int, dict[str, str]]:
    """Add clutter objects and people against walls or beside furniture to a layout, in place.

    Parameters
    ----------
    rng : Generator
        The clutter's own random stream.
    L : people_layout._Layout
        The scene's layout (its objects and people grow).
    ids : people_rooms._Ids
        Object ids.
    hfov : float
        Horizontal field of view of the sensor, radians.
    n_objects, n_people : int, optional
        Default: 4 to 8 objects, 1 to 3 people.

    Returns
    -------
    dict
        Person index -> ``{"placement": "wall" | "furniture", "arms": ...}`` of the people added.
    """
    n_obj = int(rng.integers(4, 9)) if n_objects is None else int(n_objects)
    n_ppl = int(rng.integers(1, 4)) if n_people is None else int(n_people)
    occ: list[tuple[np.ndarray, float]] = [(np.array([[L.cam_x, L.cam_z]]), 0.45)]
    occ += [(np.array([o.xz]), o.radius) for o in L.objects if o.radius > 0]
    occ += [(p.track.samples(), _R_PERSON) for p in L.people]
    room = L.room
    placed: list[Any] = []
    labels = [CLUTTER_LABELS[int(i)] for i in rng.integers(len(CLUTTER_LABELS), size=n_obj)]
    for lbl in labels:
        for _ in range(40):
            sub = np.random.default_rng(rng.integers(1 << 62))
            if lbl in _WALL_LABELS or rng.uniform() < 0.5:  # against a wall (most real clutter is)
                depth = {"bookshelf": 0.2, "wall_coat": 0.0, "cabinet": 0.3}.get(lbl, 0.35)
                spot = _wall_spot(rng, L, hfov, depth)
                if spot is None:
                    continue
                x, z, yaw = spot
                if lbl not in _WALL_LABELS and lbl != "cabinet":
                    yaw += float(rng.uniform(-1.0, 1.0))
            else:
                r = float(rng.uniform(1.5, 5.0))
                b = L.cam_yaw + float(rng.uniform(-0.45, 0.45)) * hfov
                x, z, yaw = L.cam_x + r * math.sin(b), L.cam_z + r * math.cos(b), float(rng.uniform(-math.pi, math.pi))
            if not (room.x0 + 0.05 <= x <= room.x1 - 0.05 and room.z0 + 0.3 < z <= room.z1 - 0.0):
                continue
            first = ids.next
            obj = make_clutter_object(sub, ids, lbl, x, z, yaw, room)
            rad = 0.25 if lbl == "wall_coat" else obj.radius
            if _free(occ, (x, z), rad):
                occ.append((np.array([[x, z]]), rad))
                L.objects.append(obj)
                placed.append(obj)
                break
            ids.next = first
    added: dict[int, dict[str, str]] = {}
    index = max([p.index for p in L.people], default=-1) + 1
    for k in range(n_ppl):
        sub = np.random.default_rng(rng.integers(1 << 62))
        spec = _random_person(sub, index, False)
        # real rooms hold short adults and tall ones (women about 1.63 m, men 1.77 m, 7 cm
        # apart), not the plain rooms' 1.5-1.95 m
        old_h = spec.stature
        spec.stature = float(np.clip(sub.normal(1.63 if sub.uniform() < 0.5 else 1.77, 0.07), 1.40, 2.0))
        spec.shoulder_width = float(np.clip(spec.shoulder_width * spec.stature / old_h, 0.36, 0.50))
        spec.stride = 1.35 * spec.stature / 1.75
        arms, arm_out = _arm_pose(rng)
        spec.arms, spec.arm_out = ("hanging", {}) if arms == "hanging" else ("out", arm_out)
        rad = _R_PERSON + (0.15 if arms != "hanging" else 0.0)
        for attempt in range(80):
            # the first person stands against a wall when there is room for them (beside furniture after 40 tries)
            first = k == 0 and attempt < 40
            where = "wall" if first or not placed or rng.uniform() < 0.5 else "furniture"
            if where == "wall":
                spot = _wall_spot(rng, L, hfov, spec.torso_depth / 2 + float(rng.uniform(0.02, 0.12)))
                if spot is None:
                    continue
                x, z, heading = spot
                heading += float(rng.uniform(-0.5, 0.5))
            else:
                o = placed[int(rng.integers(len(placed)))]
                # beside it as the camera sees it (left or right), or in front of it
                phi = math.atan2(o.xz[1] - L.cam_z, o.xz[0] - L.cam_x)
                turn = math.pi if rng.uniform() < 0.25 else float(rng.choice([-1.0, 1.0])) * math.pi / 2
                a = phi + turn + float(rng.uniform(-0.5, 0.5))
                gap = o.radius * 0.8 + _R_PERSON + float(rng.uniform(0.05, 0.3))
                x, z = o.xz[0] + gap * math.cos(a), o.xz[1] + gap * math.sin(a)
                heading = math.atan2(L.cam_x - x, L.cam_z - z) + float(rng.uniform(-0.7, 0.7))
            dist = math.hypot(x - L.cam_x, z - L.cam_z)
            inside = room.x0 + 0.1 < x < room.x1 - 0.1 and room.z0 + 0.3 < z < room.z1 - 0.1
            if not (0.5 <= dist <= 5.0 and inside and z - L.cam_z > 0.3):
                continue
            pts = np.array([[x, z]])
            # footprints are circles around boxes: a person may come closer to their sides, and
            # beside furniture closer still
            need = [(q, r * (0.75 if where == "wall" else 0.6)) for q, r in occ]
            if _free(need, (x, z), rad):
                spec.track = _Track(static_xz=(x, z), static_heading=heading)
                occ.append((pts, rad))
                L.people.append(spec)
                added[index] = {"placement": where, "arms": arms}
                index += 1
                break
    return added
