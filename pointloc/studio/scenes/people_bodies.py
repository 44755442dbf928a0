"""People of the ``people`` studio family (:mod:`pointloc.studio.scenes.people`): random
anthropometric specs (:class:`_PersonSpec`), the closed "stadium" paths walkers follow
(:class:`_Stadium`, :class:`_Track`), and the articulated body built from ellipsoids,
capsules and boxes at a time of its walk (:func:`_person_parts`).

Local frame of a person: origin on the floor between the feet, y down, z the facing
direction, x the person's right; world frame: origin on the floor, x right, y down, z forward; metres.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np
from numpy.typing import NDArray

from ...transforms import Transform, rotation_from_rotvec, rotation_x, rotation_y
from .. import render as rd

_SKIN = [(0.93, 0.76, 0.64), (0.86, 0.64, 0.50), (0.74, 0.52, 0.38), (0.55, 0.37, 0.25),
         (0.38, 0.25, 0.17), (0.96, 0.82, 0.72)]
_HAIR = [(0.06, 0.05, 0.04), (0.25, 0.16, 0.09), (0.55, 0.42, 0.25), (0.75, 0.62, 0.38),
         (0.55, 0.55, 0.55), (0.45, 0.18, 0.08)]
_TROUSERS = [(0.15, 0.22, 0.40), (0.08, 0.08, 0.09), (0.55, 0.48, 0.35), (0.35, 0.35, 0.37),
             (0.25, 0.30, 0.20), (0.30, 0.20, 0.15)]
_SHOES = [(0.05, 0.05, 0.05), (0.30, 0.18, 0.10), (0.85, 0.85, 0.85), (0.15, 0.15, 0.2)]


# ------------------------------------------------------------------------------------------
# small geometry helpers
# ------------------------------------------------------------------------------------------
def _rot_y_to(d: NDArray[np.float64]) -> NDArray[np.float64]:
    """Rotation (3, 3) taking the local +y axis to the unit direction ``d`` (3,)."""
    d = np.asarray(d, float)
    d = d / np.linalg.norm(d)
    ey = np.array([0.0, 1.0, 0.0])
    axis = np.cross(ey, d)
    s = np.linalg.norm(axis)
    c = float(np.dot(ey, d))
    if s < 1e-12:
        return np.eye(3) if c > 0 else rotation_x(np.pi)
    return rotation_from_rotvec(axis / s * math.atan2(s, c))


def _yaw_pose(x: float, y: float, z: float, yaw: float = 0.0) -> Transform:
    """object2world: rotation ``yaw`` radians about the (down) y axis, centre (x, y, z)."""
    return Transform(rotation_y(yaw), np.array([x, y, z], float))


def _u(v: Sequence[float]) -> NDArray[np.float64]:
    """Person-local "up" coordinates (x right, up, forward) -> local frame (x, y down, z)."""
    return np.array([v[0], -v[1], v[2]], float)


def _jitter(rng: np.random.Generator, c: Sequence[float], amount: float = 0.06) -> tuple[float, float, float]:
    """Colour ``c`` with a small random change, clipped to 0..1."""
    a = np.clip(np.asarray(c, float) + rng.uniform(-amount, amount, 3), 0.02, 0.98)
    return (float(a[0]), float(a[1]), float(a[2]))


def _random_color(rng: np.random.Generator, sat: tuple[float, float] = (0.2, 0.8),
                  val: tuple[float, float] = (0.2, 0.9)) -> tuple[float, float, float]:
    """A random colour from hue/saturation/value ranges (linear 0..1)."""
    h = rng.uniform(0, 1)
    s = rng.uniform(*sat)
    v = rng.uniform(*val)
    i = int(h * 6) % 6
    f = h * 6 - int(h * 6)
    p, q, t = v * (1 - s), v * (1 - f * s), v * (1 - (1 - f) * s)
    rgb = [(v, t, p), (q, v, p), (p, v, t), (p, q, v), (t, p, v), (v, p, q)][i]
    return (float(rgb[0]), float(rgb[1]), float(rgb[2]))


# ------------------------------------------------------------------------------------------
# trajectories
# ------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class _Stadium:
    """Closed path: two straight legs of ``length`` joined by half circles of ``radius``.

    Centred on ``centre`` (x, z) of the floor, straight legs along the direction ``angle``
    (radians from +z toward +x). Traversed counter-clockwise in its (u, w) frame when
    ``direction`` = +1.
    """

    centre: tuple[float, float]
    angle: float
    length: float
    radius: float
    direction: int = 1

    @property
    def perimeter(self) -> float:
        return 2 * self.length + 2 * math.pi * self.radius

    def local(self, s: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Points (N, 2) and unit tangents (N, 2) in (u, w) at arc lengths ``s`` (N,)."""
        L, r = self.length, self.radius
        P = self.perimeter
        s = np.mod(np.asarray(s, float) * self.direction, P)
        pts = np.zeros((len(s), 2))
        tan = np.zeros((len(s), 2))
        a = s < L                                   # bottom straight, +u
        pts[a] = np.column_stack([-L / 2 + s[a], np.full(a.sum(), -r)])
        tan[a] = [1.0, 0.0]
        b = (s >= L) & (s < L + math.pi * r)        # right half circle
        th = (s[b] - L) / r - math.pi / 2
        pts[b] = np.column_stack([L / 2 + r * np.cos(th), r * np.sin(th)])
        tan[b] = np.column_stack([-np.sin(th), np.cos(th)])
        c = (s >= L + math.pi * r) & (s < 2 * L + math.pi * r)   # top straight, -u
        pts[c] = np.column_stack([L / 2 - (s[c] - L - math.pi * r), np.full(c.sum(), r)])
        tan[c] = [-1.0, 0.0]
        d = s >= 2 * L + math.pi * r                # left half circle
        th = (s[d] - 2 * L - math.pi * r) / r + math.pi / 2
        pts[d] = np.column_stack([-L / 2 + r * np.cos(th), r * np.sin(th)])
        tan[d] = np.column_stack([-np.sin(th), np.cos(th)])
        return pts, tan * self.direction

    def at(self, s: NDArray[np.float64], offset: float = 0.0) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Floor points (N, 2) as (x, z) and unit walking directions (N, 2) at arc lengths ``s``.

        ``offset`` (m) shifts the point along the outward normal (side-by-side walkers).
        """
        p, t = self.local(s)
        # outward normal of the counter-clockwise loop: tangent turned by -90 degrees
        n = np.column_stack([t[:, 1], -t[:, 0]]) * self.direction
        p = p + offset * n
        ca, sa = math.cos(self.angle), math.sin(self.angle)
        # u axis = (sin a, cos a) in (x, z); w axis = (cos a, -sin a)
        def to_xz(q: NDArray[np.float64]) -> NDArray[np.float64]:
            return np.column_stack([q[:, 0] * sa + q[:, 1] * ca, q[:, 0] * ca - q[:, 1] * sa])
        return to_xz(p) + np.asarray(self.centre), to_xz(t)


@dataclass
class _Track:
    """Where a person's floor point is at time ``t`` (s) and which way the body faces."""

    static_xz: tuple[float, float] | None = None
    static_heading: float = 0.0
    path: _Stadium | None = None
    s0: float = 0.0
    speed: float = 1.2
    offset: float = 0.0

    @property
    def walking(self) -> bool:
        return self.path is not None

    def state(self, t: float) -> tuple[NDArray[np.float64], float, float]:
        """Floor point (x, z) (2,), heading (radians, 0 = +z, toward +x positive), distance walked."""
        if self.path is None:
            assert self.static_xz is not None
            return np.asarray(self.static_xz, float), self.static_heading, 0.0
        s = self.s0 + self.speed * t
        p, d = self.path.at(np.array([s]), self.offset)
        return p[0], math.atan2(d[0, 0], d[0, 1]), self.speed * t

    def samples(self, n: int = 72) -> NDArray[np.float64]:
        """Floor points (n, 2) covering every place the person ever occupies."""
        if self.path is None:
            assert self.static_xz is not None
            return np.asarray(self.static_xz, float)[None, :]
        s = np.linspace(0, self.path.perimeter, n, endpoint=False)
        return self.path.at(s, self.offset)[0]


# ------------------------------------------------------------------------------------------
# the person model
# ------------------------------------------------------------------------------------------
@dataclass
class _PersonSpec:
    """Body shape, clothes and behaviour of one person."""

    index: int
    stature: float
    shoulder_width: float
    torso_depth: float
    girth: float
    skin: tuple[float, float, float]
    hair: tuple[float, float, float]
    shirt: tuple[float, float, float]
    trousers: tuple[float, float, float]
    shoes: tuple[float, float, float]
    long_sleeves: bool
    shirt_texture: str | None
    arms: str                   # "hanging" | "out" | "carrying" (walkers with "hanging" swing)
    arm_out: dict[str, tuple[float, float, float]] = field(default_factory=dict)  # side -> (flex, abd, elbow) rad
    hang_abduction: float = 0.12
    stride: float = 1.35
    gait_phase0: float = 0.0
    track: _Track = field(default_factory=_Track)
    group: int | None = None
    group_kind: str | None = None
    texture_seed: int = 0


def _random_person(rng: np.random.Generator, index: int, walking: bool) -> _PersonSpec:
    """Draw body measurements, clothes and an arm pose."""
    stature = float(np.clip(rng.normal(1.72, 0.1), 1.5, 1.95))
    sw = float(np.clip(0.259 * stature * rng.uniform(0.92, 1.1), 0.40, 0.50))
    depth = float(rng.uniform(0.20, 0.30))
    girth = float(rng.uniform(0.92, 1.12))
    skin = _jitter(rng, _SKIN[rng.integers(len(_SKIN))], 0.03)
    hair = _jitter(rng, _HAIR[rng.integers(len(_HAIR))], 0.03)
    shirt = _random_color(rng)
    trousers = _jitter(rng, _TROUSERS[rng.integers(len(_TROUSERS))], 0.04)
    shoes = _SHOES[rng.integers(len(_SHOES))]
    tex = [None, "noise", "stripes", "checker"][int(rng.choice(4, p=[0.35, 0.35, 0.2, 0.1]))]
    r = rng.uniform()
    if walking:
        arms = "carrying" if r < 0.15 else ("out" if r < 0.25 else "hanging")
    else:
        arms = "carrying" if r < 0.2 else ("out" if r < 0.5 else "hanging")
    arm_out: dict[str, tuple[float, float, float]] = {}
    if arms == "out":
        which = ["right", "left", "both"][int(rng.choice(3, p=[0.45, 0.3, 0.25]))]
        sides = ["r", "l"] if which == "both" else [which[0]]
        sideways = which == "both" and rng.uniform() < 0.5
        for sd in sides:
            if sideways:
                arm_out[sd] = (math.radians(rng.uniform(0, 20)), math.radians(rng.uniform(70, 95)),
                               math.radians(rng.uniform(0, 15)))
            else:
                arm_out[sd] = (math.radians(rng.uniform(45, 100)), math.radians(rng.uniform(0, 60)),
                               math.radians(rng.uniform(0, 20)))
    return _PersonSpec(
        index=index, stature=stature, shoulder_width=sw, torso_depth=depth, girth=girth,
        skin=skin, hair=hair, shirt=shirt, trousers=trousers, shoes=shoes,
        long_sleeves=bool(rng.uniform() < 0.5), shirt_texture=tex, arms=arms, arm_out=arm_out,
        hang_abduction=float(math.radians(rng.uniform(5, 11))),
        stride=float(1.35 * stature / 1.75),
        gait_phase0=float(rng.uniform(0, 2 * math.pi)), texture_seed=int(rng.integers(1 << 30)),
    )


def _arm_dirs(flex: float, abd: float, elbow: float, side: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Upper-arm and forearm unit directions in (x, up, forward) coordinates.

    ``flex`` raises the arm forward, ``abd`` sideways (radians; both 0 = hanging straight down),
    ``elbow`` bends the forearm forward/up; ``side`` is +1 for the right arm, -1 for the left.
    """
    d_up = np.array([side * math.sin(abd), -math.cos(abd) * math.cos(flex), math.cos(abd) * math.sin(flex)])
    d_up /= np.linalg.norm(d_up)
    fwd = np.array([0.0, 0.0, 1.0]) if d_up[2] < 0.9 else np.array([0.0, 1.0, 0.0])
    perp = fwd - np.dot(fwd, d_up) * d_up
    perp /= np.linalg.norm(perp)
    d_fore = math.cos(elbow) * d_up + math.sin(elbow) * perp
    return d_up, d_fore / np.linalg.norm(d_fore)


def _legs(spec: _PersonSpec, walked: float, walking: bool) -> dict[str, Any]:
    """Leg joints in the person's "up" frame (x right, up, forward; m) before the feet are put
    on the floor: ``leg`` side -> (thigh angle, knee bend, gait phase) radians, ``hip_up``,
    ``hip_x``, ``knees`` and ``ankles`` side -> (3,), ``foot_bottom`` side -> height, and
    ``drop``, the lowest foot's height (subtracted from every point)."""
    H = spec.stature
    k = H / 1.75
    hip_up = 0.50 * H
    thigh, shin = 0.215 * H, 0.246 * H
    ankle_h = 0.039 * H
    if walking:
        phi = spec.gait_phase0 + 2 * math.pi * walked / spec.stride
        amp = math.radians(19.0)
        leg = {}
        for sd, ph in (("r", phi), ("l", phi + math.pi)):
            th = amp * math.sin(ph)
            knee = math.radians(38.0) * max(0.0, math.cos(ph)) ** 2
            leg[sd] = (th, knee, ph)
    else:
        leg = {"r": (0.0, 0.0, 0.0), "l": (0.0, 0.0, 0.0)}

    hip_x = 0.095 * k * spec.girth
    ankles = {}
    knees = {}
    for sd, (th, knee, _) in leg.items():
        side = 1.0 if sd == "r" else -1.0
        hip = np.array([side * hip_x, hip_up, 0.0])
        kn = hip + thigh * np.array([0.0, -math.cos(th), math.sin(th)])
        a = th - knee
        an = kn + shin * np.array([0.0, -math.cos(a), math.sin(a)])
        knees[sd], ankles[sd] = kn, an
    foot_bottom = {sd: ankles[sd][1] - ankle_h for sd in ankles}
    drop = min(foot_bottom.values())          # lowest foot rests on the floor
    return {"leg": leg, "hip_up": hip_up, "hip_x": hip_x, "knees": knees, "ankles": ankles,
            "foot_bottom": foot_bottom, "drop": drop}


def _clothes(spec: _PersonSpec) -> dict[str, rd.Material]:
    """Materials of a person: ``skin``, ``hair``, ``shirt``, ``trousers``, ``shoes``, ``sleeve``."""
    seed = spec.texture_seed
    skin = rd.Material(color=spec.skin, texture="noise", texture_scale=0.03, seed=seed,
                       color2=tuple(0.85 * c for c in spec.skin))
    hair = rd.Material(color=spec.hair, texture="noise", texture_scale=0.01, seed=seed + 1)
    if spec.shirt_texture is None:
        shirt = rd.Material(color=spec.shirt, seed=seed + 2)
    else:
        shirt = rd.Material(color=spec.shirt, texture=spec.shirt_texture, seed=seed + 2,
                            texture_scale={"noise": 0.05, "stripes": 0.04, "checker": 0.06}[spec.shirt_texture],
                            color2=tuple(0.45 * c for c in spec.shirt))
    trousers = rd.Material(color=spec.trousers, texture="noise", texture_scale=0.02, seed=seed + 3,
                           color2=tuple(0.7 * c for c in spec.trousers))
    shoes = rd.Material(color=spec.shoes, specular=0.2, seed=seed + 4)
    sleeve = shirt if spec.long_sleeves else skin
    return {"skin": skin, "hair": hair, "shirt": shirt, "trousers": trousers, "shoes": shoes, "sleeve": sleeve}


class _Body:
    """Primitives of one person, placed from the person's "up" frame (x right, up, forward; m,
    lowered by ``drop`` so the lowest foot touches the floor) into the world by ``person2world``;
    ids from ``first_id`` on, labels ``<name>/<part>``."""

    def __init__(self, name: str, person2world: Transform, drop: float, first_id: int) -> None:
        self.name, self.person2world, self.drop = name, person2world, drop
        self.Rp = person2world.R
        self.next_id = first_id
        self.prims: list[rd.Primitive] = []

    def new_id(self) -> int:
        i = self.next_id
        self.next_id += 1
        return i

    def local2world(self, p_up: NDArray[np.float64]) -> NDArray[np.float64]:
        q = np.array(p_up, float)
        q[1] -= self.drop
        return self.person2world.apply(_u(q))

    def ellipsoid(self, part: str, centre_up: Sequence[float], radii: Sequence[float],
                  mat: rd.Material, R_local: NDArray[np.float64] | None = None) -> None:
        R = self.Rp if R_local is None else self.Rp @ R_local
        self.prims.append(rd.Ellipsoid(id=self.new_id(), label=f"{self.name}/{part}", material=mat,
                                       pose=Transform(R, self.local2world(np.asarray(centre_up, float))),
                                       radii=tuple(float(r) for r in radii)))

    def capsule(self, part: str, a_up: NDArray[np.float64], b_up: NDArray[np.float64], radius: float,
                mat: rd.Material) -> None:
        a, b = self.local2world(a_up), self.local2world(b_up)
        d = b - a
        L = float(np.linalg.norm(d))
        self.prims.append(rd.Capsule(id=self.new_id(), label=f"{self.name}/{part}", material=mat,
                                     pose=Transform(_rot_y_to(d), (a + b) / 2), radius=float(radius), length=L))

    def box(self, part: str, centre_up: NDArray[np.float64], size: tuple[float, float, float],
            mat: rd.Material) -> rd.Box:
        """A box aligned with the person (not added to :attr:`prims`: carried boxes are apart)."""
        return rd.Box(id=self.new_id(), label=f"{self.name}/{part}", material=mat,
                      pose=Transform(self.Rp, self.local2world(centre_up)), size=size)


def _add_head_and_trunk(B: _Body, spec: _PersonSpec, m: dict[str, rd.Material]) -> NDArray[np.float64]:
    """Head, hair, neck, shoulder girdle, chest and pelvis; returns the head's centre (up frame)."""
    H, g, k = spec.stature, spec.girth, spec.stature / 1.75
    ry_head = 0.066 * H
    rx_head, rz_head = 0.078 * k, 0.098 * k
    hair_ry = 0.75 * ry_head
    hair_centre = np.array([0.0, H - hair_ry, -0.018 * k])     # hair top exactly at the stature
    head_centre = np.array([0.0, H - 0.008 - ry_head, 0.0])
    B.ellipsoid("head", head_centre, (rx_head, ry_head, rz_head), m["skin"])
    B.ellipsoid("hair", hair_centre, (rx_head + 0.010, hair_ry, rz_head + 0.008), m["hair"])
    B.capsule("neck", np.array([0.0, 0.80 * H, -0.01]), np.array([0.0, 0.885 * H, -0.005]),
              0.052 * k * g, m["skin"])

    sh_up = 0.805 * H
    sh_r = 0.058 * k * g
    sw = spec.shoulder_width
    B.capsule("shoulders", np.array([-(sw / 2 - sh_r), sh_up, -0.01]),
              np.array([sw / 2 - sh_r, sh_up, -0.01]), sh_r, m["shirt"])
    chest_r = (0.40 * sw * g, 0.145 * H, spec.torso_depth / 2)
    B.ellipsoid("chest", (0.0, 0.685 * H, 0.0), chest_r, m["shirt"])
    pelvis_r = (0.098 * H * g, 0.075 * H, 0.95 * spec.torso_depth / 2)
    B.ellipsoid("pelvis", (0.0, 0.525 * H, -0.01), pelvis_r, m["trousers"])
    return head_centre


def _add_arms(B: _Body, spec: _PersonSpec, m: dict[str, rd.Material], leg: dict[str, tuple[float, float, float]],
              walking: bool) -> dict[str, NDArray[np.float64]]:
    """Upper arms, forearms and hands (held out, carrying, swinging with the opposite leg, or
    hanging); returns side -> the hand's centre (up frame)."""
    H, g, k = spec.stature, spec.girth, spec.stature / 1.75
    sh_up = 0.805 * H
    sh_r = 0.058 * k * g
    sw = spec.shoulder_width
    upper, fore = 0.186 * H, 0.146 * H
    hands: dict[str, NDArray[np.float64]] = {}
    for sd in ("r", "l"):
        side = 1.0 if sd == "r" else -1.0
        if spec.arms == "out" and sd in spec.arm_out:
            flex, abd, elbow = spec.arm_out[sd]
        elif spec.arms == "carrying":
            flex, abd, elbow = math.radians(18.0), math.radians(6.0), math.radians(72.0)
        elif walking:
            th_leg = leg["l" if sd == "r" else "r"][0]        # arms swing with the opposite leg
            flex, abd, elbow = 0.9 * th_leg, spec.hang_abduction, math.radians(14.0)
        else:
            flex, abd, elbow = 0.0, spec.hang_abduction, math.radians(8.0)
        d_up, d_fore = _arm_dirs(flex, abd, elbow, side)
        shoulder = np.array([side * (sw / 2 - sh_r * 1.1), sh_up - 0.02, -0.01])
        elbow_p = shoulder + upper * d_up
        wrist = elbow_p + fore * d_fore
        B.capsule(f"upper_arm_{sd}", shoulder, elbow_p, 0.047 * k * g, m["shirt"])
        B.capsule(f"forearm_{sd}", elbow_p, wrist, 0.037 * k * g, m["sleeve"])
        hand_c = wrist + 0.075 * k * d_fore
        hands[sd] = hand_c
        # hand: flat ellipsoid along the forearm, palm facing the body
        B.ellipsoid(f"hand_{sd}", hand_c, (0.022 * k, 0.08 * k, 0.045 * k), m["skin"],
                    R_local=_rot_y_to(_u(d_fore)))
    return hands


def _add_legs(B: _Body, spec: _PersonSpec, m: dict[str, rd.Material], j: dict[str, Any]) -> None:
    """Thighs, shins and feet from the joints of :func:`_legs`."""
    g, k = spec.girth, spec.stature / 1.75
    hip_x, knees, ankles = j["hip_x"], j["knees"], j["ankles"]
    for sd in ("r", "l"):
        side = 1.0 if sd == "r" else -1.0
        hip = np.array([side * hip_x, j["hip_up"], 0.0])
        B.capsule(f"thigh_{sd}", hip, knees[sd], 0.075 * k * g, m["trousers"])
        B.capsule(f"shin_{sd}", knees[sd], ankles[sd], 0.05 * k * g, m["trousers"])
        fb = j["foot_bottom"][sd]
        fh = 0.07 * k
        foot_c = np.array([side * hip_x, fb + fh / 2, ankles[sd][2] + 0.055 * k])
        B.prims.append(B.box(f"foot_{sd}", foot_c, (0.10 * k, fh, 0.26 * k), m["shoes"]))


def _person_parts(spec: _PersonSpec, t: float, first_id: int
                  ) -> tuple[list[rd.Primitive], list[rd.Primitive], dict[str, Any]]:
    """Primitives of the person at time ``t`` (s), ids from ``first_id``.

    Returns
    -------
    body : list of Primitive
        Body parts (labels ``person<k>/<part>``).
    carried : list of Primitive
        Carried objects (a box), not part of the body.
    info : dict
        ``foot_xz`` (2,), ``heading`` (rad), ``top`` (m above floor), ``head_top_world`` (3,),
        ``head_centre_world`` (3,), ``velocity_xz`` (2,) m/s.
    """
    H = spec.stature
    k = H / 1.75
    xz, heading, walked = spec.track.state(t)
    dt = 1e-3
    xz2 = spec.track.state(t + dt)[0]
    xz1 = spec.track.state(t - dt)[0]
    vel = (xz2 - xz1) / (2 * dt)
    walking = spec.track.walking

    joints = _legs(spec, walked, walking)
    drop = joints["drop"]
    person2world = Transform(rotation_y(heading), np.array([xz[0], 0.0, xz[1]]))
    m = _clothes(spec)
    B = _Body(f"person{spec.index}", person2world, drop, first_id)
    head_centre = _add_head_and_trunk(B, spec, m)
    hands = _add_arms(B, spec, m, joints["leg"], walking)
    _add_legs(B, spec, m, joints)

    carried: list[rd.Primitive] = []
    if spec.arms == "carrying":
        mid = (hands["r"] + hands["l"]) / 2
        width = max(0.2, abs(hands["r"][0] - hands["l"][0]) - 0.05)
        c = mid + np.array([0.0, 0.02, 0.10 * k])
        carried.append(B.box("carried_box", c, (width, 0.24, 0.28),
                             rd.Material(color=(0.62, 0.45, 0.28), texture="noise", texture_scale=0.05,
                                         seed=spec.texture_seed + 5)))

    top = H - drop
    info = {
        "foot_xz": xz, "heading": heading, "top": top, "drop": drop,
        "head_top_world": B.local2world(np.array([0.0, H, -0.018 * k])),
        "head_centre_world": B.local2world(head_centre),
        "velocity_xz": vel, "walking": walking,
    }
    return B.prims, carried, info
