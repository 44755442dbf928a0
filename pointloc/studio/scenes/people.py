"""The ``people`` studio family: depth frames of rooms and corridors with people and look-alikes.

Chapter 0 (``docs/chapters/00-studio.md``, section "People scene"), used by chapter 6 (human
detection, ``notebooks/06-human-detection.ipynb``) and shown in ``notebooks/00-studio.ipynb``.

A scene is a room or a corridor (floor, walls, ceiling, furniture) seen by a depth sensor
(``"d435"``, ``"kinect1"`` or ``"kinect1-real"`` of :mod:`pointloc.studio.sensors`) mounted 1.0 to 1.5 m above the
floor and tilted down a little. It holds 0 to 8 articulated people (head, hair, neck, shoulder
girdle, chest, pelvis, upper/lower arms, hands, thighs, shins and feet built from ellipsoids,
capsules and boxes, 1.5 to 1.95 m tall with anthropometric proportions), standing or walking,
alone or in groups close enough to touch, at 1 to 6.5 m (some beyond a 6 m depth cut-off), and
human-sized things that are NOT people (coat rack with a coat, pillar, door frame, cabinet,
chair, plant, tall cardboard box). ``clutter=True`` gives the cluttered variant of
:mod:`pointloc.studio.scenes.clutter` (bookshelves, coats on hooks, office chairs, lamps, a
robot, people against walls and beside furniture).

Sequences: ``generate(seed, sequence=q, frame=f)`` for ``f = 0, 1, 2 ...`` is a 30 fps video of
one scene. Everything but the people is static (the camera too, unless ``camera_motion`` asks
otherwise); each walking person follows a closed "stadium" path (two straight legs joined by
half circles) at about 1.2 m/s, so positions are a smooth function of the frame index and never
leave the room. Walkers' paths are chosen not to cross one another, the standing people or the
furniture, so bodies never interpenetrate (except members of one group, who are placed to touch).

World frame (the studio convention): origin on the floor, x right, y DOWN, z forward; the floor
is ``y = 0`` and height above it is ``-y``. The person model's local frame has its origin on the
floor between the feet, y down, z the facing direction and x the person's right.

Truth (camera frame of the depth sensor, metres), see :func:`generate`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np
from numpy.typing import NDArray

from ...datasets import DepthSample
from ...errors import InputError
from ...transforms import Transform, rotation_from_rotvec, rotation_x, rotation_y
from .. import render as rd

__all__ = [
    "FPS",
    "DISTRACTOR_LABELS",
    "PERSON_PART_LABELS",
    "generate",
    "render_frame",
    "sequence_params",
]

#: Frame rate of sequences (frames per second).
FPS = 30.0

#: Labels of the human-sized non-person objects (``distractors`` parameter / truth ``label``).
DISTRACTOR_LABELS: tuple[str, ...] = (
    "coat_rack", "pillar", "door_frame", "cabinet", "chair", "plant", "cardboard_box",
)

#: Labels of the primitives of a person (object ``label`` is ``"person<k>/<part>"``).
PERSON_PART_LABELS: tuple[str, ...] = (
    "head", "hair", "neck", "shoulders", "chest", "pelvis", "upper_arm_l", "upper_arm_r",
    "forearm_l", "forearm_r", "hand_l", "hand_r", "thigh_l", "thigh_r", "shin_l", "shin_r",
    "foot_l", "foot_r",
)

_SENSORS = ("d435", "kinect1", "kinect1-real")
_ROOMS = ("room", "corridor")
_CAMERA_MOTIONS = (None, "bump", "sweep")

_SKIN = [(0.93, 0.76, 0.64), (0.86, 0.64, 0.50), (0.74, 0.52, 0.38), (0.55, 0.37, 0.25),
         (0.38, 0.25, 0.17), (0.96, 0.82, 0.72)]
_HAIR = [(0.06, 0.05, 0.04), (0.25, 0.16, 0.09), (0.55, 0.42, 0.25), (0.75, 0.62, 0.38),
         (0.55, 0.55, 0.55), (0.45, 0.18, 0.08)]
_TROUSERS = [(0.15, 0.22, 0.40), (0.08, 0.08, 0.09), (0.55, 0.48, 0.35), (0.35, 0.35, 0.37),
             (0.25, 0.30, 0.20), (0.30, 0.20, 0.15)]
_SHOES = [(0.05, 0.05, 0.05), (0.30, 0.18, 0.10), (0.85, 0.85, 0.85), (0.15, 0.15, 0.2)]

# footprint radii (m) used to keep bodies and objects apart
_R_PERSON = 0.30
_R_ARMS_OUT = 0.55
_WALL_MARGIN = 0.35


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
    g = spec.girth
    k = H / 1.75
    xz, heading, walked = spec.track.state(t)
    dt = 1e-3
    xz2 = spec.track.state(t + dt)[0]
    xz1 = spec.track.state(t - dt)[0]
    vel = (xz2 - xz1) / (2 * dt)
    walking = spec.track.walking

    # --- joint angles ----------------------------------------------------------------------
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
        phi = 0.0
        leg = {"r": (0.0, 0.0, 0.0), "l": (0.0, 0.0, 0.0)}

    hip_x = 0.095 * k * g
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

    def up(p: NDArray[np.float64]) -> NDArray[np.float64]:
        q = np.array(p, float)
        q[1] -= drop
        return q

    person2world = Transform(rotation_y(heading), np.array([xz[0], 0.0, xz[1]]))
    Rp = person2world.R

    # --- materials --------------------------------------------------------------------------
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

    body: list[rd.Primitive] = []
    name = f"person{spec.index}"
    next_id = [first_id]

    def new_id() -> int:
        i = next_id[0]
        next_id[0] += 1
        return i

    def local2world(p_up: NDArray[np.float64]) -> NDArray[np.float64]:
        return person2world.apply(_u(up(p_up)))

    def add_ellipsoid(part: str, centre_up: Sequence[float], radii: Sequence[float],
                      mat: rd.Material, R_local: NDArray[np.float64] | None = None) -> None:
        R = Rp if R_local is None else Rp @ R_local
        body.append(rd.Ellipsoid(id=new_id(), label=f"{name}/{part}", material=mat,
                                 pose=Transform(R, local2world(np.asarray(centre_up, float))),
                                 radii=tuple(float(r) for r in radii)))

    def add_capsule(part: str, a_up: NDArray[np.float64], b_up: NDArray[np.float64], radius: float,
                    mat: rd.Material) -> None:
        a, b = local2world(a_up), local2world(b_up)
        d = b - a
        L = float(np.linalg.norm(d))
        body.append(rd.Capsule(id=new_id(), label=f"{name}/{part}", material=mat,
                               pose=Transform(_rot_y_to(d), (a + b) / 2), radius=float(radius), length=L))

    # --- head and neck ----------------------------------------------------------------------
    ry_head = 0.066 * H
    rx_head, rz_head = 0.078 * k, 0.098 * k
    hair_ry = 0.75 * ry_head
    hair_centre = np.array([0.0, H - hair_ry, -0.018 * k])     # hair top exactly at the stature
    head_centre = np.array([0.0, H - 0.008 - ry_head, 0.0])
    add_ellipsoid("head", head_centre, (rx_head, ry_head, rz_head), skin)
    add_ellipsoid("hair", hair_centre, (rx_head + 0.010, hair_ry, rz_head + 0.008), hair)
    add_capsule("neck", np.array([0.0, 0.80 * H, -0.01]), np.array([0.0, 0.885 * H, -0.005]),
                0.052 * k * g, skin)

    # --- trunk --------------------------------------------------------------------------------
    sh_up = 0.805 * H
    sh_r = 0.058 * k * g
    sw = spec.shoulder_width
    add_capsule("shoulders", np.array([-(sw / 2 - sh_r), sh_up, -0.01]),
                np.array([sw / 2 - sh_r, sh_up, -0.01]), sh_r, shirt)
    chest_r = (0.40 * sw * g, 0.145 * H, spec.torso_depth / 2)
    add_ellipsoid("chest", (0.0, 0.685 * H, 0.0), chest_r, shirt)
    pelvis_r = (0.098 * H * g, 0.075 * H, 0.95 * spec.torso_depth / 2)
    add_ellipsoid("pelvis", (0.0, 0.525 * H, -0.01), pelvis_r, trousers)

    # --- arms ---------------------------------------------------------------------------------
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
        add_capsule(f"upper_arm_{sd}", shoulder, elbow_p, 0.047 * k * g, shirt)
        add_capsule(f"forearm_{sd}", elbow_p, wrist, 0.037 * k * g, sleeve)
        hand_c = wrist + 0.075 * k * d_fore
        hands[sd] = hand_c
        # hand: flat ellipsoid along the forearm, palm facing the body
        add_ellipsoid(f"hand_{sd}", hand_c, (0.022 * k, 0.08 * k, 0.045 * k), skin,
                      R_local=_rot_y_to(_u(d_fore)))

    # --- legs and feet ----------------------------------------------------------------------
    for sd in ("r", "l"):
        side = 1.0 if sd == "r" else -1.0
        hip = np.array([side * hip_x, hip_up, 0.0])
        add_capsule(f"thigh_{sd}", hip, knees[sd], 0.075 * k * g, trousers)
        add_capsule(f"shin_{sd}", knees[sd], ankles[sd], 0.05 * k * g, trousers)
        fb = foot_bottom[sd]
        fh = 0.07 * k
        foot_c = np.array([side * hip_x, fb + fh / 2, ankles[sd][2] + 0.055 * k])
        body.append(rd.Box(id=new_id(), label=f"{name}/foot_{sd}", material=shoes,
                           pose=Transform(Rp, local2world(foot_c)),
                           size=(0.10 * k, fh, 0.26 * k)))

    carried: list[rd.Primitive] = []
    if spec.arms == "carrying":
        mid = (hands["r"] + hands["l"]) / 2
        width = max(0.2, abs(hands["r"][0] - hands["l"][0]) - 0.05)
        c = mid + np.array([0.0, 0.02, 0.10 * k])
        carried.append(rd.Box(id=new_id(), label=f"{name}/carried_box",
                              material=rd.Material(color=(0.62, 0.45, 0.28), texture="noise",
                                                   texture_scale=0.05, seed=seed + 5),
                              pose=Transform(Rp, local2world(c)), size=(width, 0.24, 0.28)))

    top = H - drop
    info = {
        "foot_xz": xz, "heading": heading, "top": top, "drop": drop,
        "head_top_world": local2world(np.array([0.0, H, -0.018 * k])),
        "head_centre_world": local2world(head_centre),
        "velocity_xz": vel, "walking": walking,
    }
    return body, carried, info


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


def _make_object(rng: np.random.Generator, ids: _Ids, label: str, x: float, z: float, yaw: float,
                 room: _Room) -> _Placed:
    """Primitives of one distractor or furniture item standing at floor point (x, z)."""
    P: list[rd.Primitive] = []

    def box(lbl: str, c: Sequence[float], size: Sequence[float], m: rd.Material, yw: float = yaw) -> None:
        # c is in the object's frame (x right, up, forward) relative to (x, 0, z)
        R = rotation_y(yw)
        p = np.array([x, 0.0, z]) + R @ _u(c)
        P.append(rd.Box(id=ids(), label=lbl, material=m, pose=Transform(R, p), size=tuple(size)))

    def cyl(lbl: str, c: Sequence[float], radius: float, height: float, m: rd.Material) -> None:
        p = np.array([x, 0.0, z]) + rotation_y(yaw) @ _u(c)
        P.append(rd.Cylinder(id=ids(), label=lbl, material=m, pose=Transform(rotation_y(yaw), p),
                             radius=radius, height=height))

    def ell(lbl: str, c: Sequence[float], radii: Sequence[float], m: rd.Material) -> None:
        p = np.array([x, 0.0, z]) + rotation_y(yaw) @ _u(c)
        P.append(rd.Ellipsoid(id=ids(), label=lbl, material=m, pose=Transform(rotation_y(yaw), p),
                              radii=tuple(radii)))

    def cap(lbl: str, a: Sequence[float], b: Sequence[float], radius: float, m: rd.Material) -> None:
        R = rotation_y(yaw)
        pa = np.array([x, 0.0, z]) + R @ _u(a)
        pb = np.array([x, 0.0, z]) + R @ _u(b)
        P.append(rd.Capsule(id=ids(), label=lbl, material=m, pose=Transform(_rot_y_to(pb - pa), (pa + pb) / 2),
                            radius=radius, length=float(np.linalg.norm(pb - pa))))

    kind = "distractor" if label in DISTRACTOR_LABELS else "furniture"
    if label == "coat_rack":
        h = float(rng.uniform(1.70, 1.85))
        metal = _mat(rng, [(0.15, 0.12, 0.1), (0.6, 0.6, 0.62), (0.45, 0.3, 0.18)][rng.integers(3)],
                     None, specular=0.3)
        cyl(label, (0, 0.015, 0), 0.22, 0.03, metal)
        cyl(label, (0, h / 2, 0), 0.018, h - 0.02, metal)
        P.append(rd.Sphere(id=ids(), label=label, material=metal,
                           pose=Transform(np.eye(3), np.array([x, -h, z])), radius=0.03))
        for a in np.arange(4) * math.pi / 2 + rng.uniform(0, math.pi / 2):
            d = np.array([math.cos(a), 0.0, math.sin(a)])
            cap(label, (0, h - 0.12, 0), (0.14 * d[0], h - 0.05, 0.14 * d[2]), 0.01, metal)
        coat = _mat(rng, _random_color(rng, (0.2, 0.6), (0.1, 0.6)), "noise", 0.04)
        # a coat hanging from one hook: shoulders, body, sleeves
        cz = 0.13
        ell(label, (0, h - 0.20, cz), (0.21, 0.07, 0.09), coat)
        box(label, (0, h - 0.62, cz), (0.42, 0.80, 0.14), coat)
        cap(label, (0.19, h - 0.24, cz), (0.21, h - 0.80, cz + 0.02), 0.045, coat)
        cap(label, (-0.19, h - 0.24, cz), (-0.21, h - 0.80, cz + 0.02), 0.045, coat)
        if rng.uniform() < 0.5:  # a hat on the top
            ell(label, (0, h + 0.05, 0), (0.14, 0.06, 0.14), _mat(rng, _random_color(rng), "noise", 0.03))
            h += 0.11
        return _Placed(label, P, (x, z), 0.35, h, kind)
    if label == "pillar":
        m = _mat(rng, (0.75, 0.74, 0.70), "noise", 0.3)
        h = room.ceiling
        if rng.uniform() < 0.5:
            s = float(rng.uniform(0.3, 0.5))
            box(label, (0, h / 2, 0), (s, h, s), m)
            r = s * 0.71
        else:
            r = float(rng.uniform(0.15, 0.3))
            cyl(label, (0, h / 2, 0), r, h, m)
        return _Placed(label, P, (x, z), r + 0.05, h, kind)
    if label == "door_frame":
        # (x, z) is the middle of the doorway on a side wall; built in _place_door
        raise AssertionError("door frames are built by _make_door")
    if label == "cabinet":
        w, h, d = float(rng.uniform(0.5, 1.0)), float(rng.uniform(1.5, 2.0)), float(rng.uniform(0.4, 0.6))
        m = _mat(rng, [(0.55, 0.40, 0.25), (0.85, 0.85, 0.82), (0.4, 0.42, 0.45), (0.2, 0.2, 0.22)][rng.integers(4)],
                 "noise", 0.15)
        box(label, (0, h / 2, 0), (w, h, d), m)
        handle = _mat(rng, (0.7, 0.7, 0.7), None, specular=0.5)
        for sx in (-0.04, 0.04):
            box(label, (sx, h * 0.52, d / 2 + 0.015), (0.02, 0.2, 0.03), handle)
        return _Placed(label, P, (x, z), 0.5 * math.hypot(w, d) + 0.05, h, kind)
    if label == "chair":
        m = _mat(rng, _random_color(rng, (0.1, 0.6), (0.15, 0.7)), "noise", 0.05)
        legs = _mat(rng, (0.2, 0.2, 0.2), None, specular=0.3)
        seat_h = float(rng.uniform(0.43, 0.48))
        back_top = float(rng.uniform(0.85, 1.05))
        box(label, (0, seat_h, 0), (0.46, 0.05, 0.45), m)
        for sx in (-0.2, 0.2):
            for sz in (-0.19, 0.19):
                cyl(label, (sx, seat_h / 2, sz), 0.015, seat_h - 0.02, legs)
        box(label, (0, (seat_h + back_top) / 2 + 0.03, -0.21), (0.44, back_top - seat_h - 0.03, 0.04), m)
        h = back_top
        if rng.uniform() < 0.5:  # a jacket over the backrest
            coat = _mat(rng, _random_color(rng, (0.2, 0.6), (0.1, 0.6)), "noise", 0.04)
            box(label, (0, back_top - 0.22, -0.21), (0.48, 0.46, 0.1), coat)
            ell(label, (0, back_top - 0.02, -0.21), (0.24, 0.04, 0.07), coat)
            h = back_top + 0.02
        return _Placed(label, P, (x, z), 0.38, h, kind)
    if label == "plant":
        pot_r = float(rng.uniform(0.13, 0.22))
        pot_h = float(rng.uniform(0.3, 0.45))
        h = float(rng.uniform(1.2, 1.9))
        pot_col = [(0.6, 0.3, 0.18), (0.85, 0.85, 0.82), (0.2, 0.2, 0.2)][rng.integers(3)]
        cyl(label, (0, pot_h / 2, 0), pot_r, pot_h, _mat(rng, pot_col, "noise", 0.1))
        cyl(label, (0, (pot_h + h * 0.6) / 2, 0), 0.02, h * 0.6 - pot_h, _mat(rng, (0.35, 0.25, 0.12), None))
        leaf = _mat(rng, (0.18, 0.42, 0.15), "noise", 0.03, jitter=0.06)
        span = h - pot_h
        blobs = int(rng.integers(3, 7))
        top = pot_h
        for b in range(blobs):
            fy = pot_h + span * rng.uniform(0.35, 0.85)
            rr = (float(rng.uniform(0.16, 0.32)), float(rng.uniform(0.14, 0.26)), float(rng.uniform(0.16, 0.32)))
            fy = min(fy, h - rr[1])
            off = rng.uniform(-0.12, 0.12, 2)
            ell(label, (off[0], fy, off[1]), rr, leaf)
            top = max(top, fy + rr[1])
        return _Placed(label, P, (x, z), 0.38, top, kind)
    if label == "cardboard_box":
        w, h, d = float(rng.uniform(0.45, 0.65)), float(rng.uniform(1.5, 1.9)), float(rng.uniform(0.3, 0.5))
        m = _mat(rng, (0.62, 0.46, 0.30), "noise", 0.08, jitter=0.04)
        box(label, (0, h / 2, 0), (w, h, d), m)
        tape = _mat(rng, (0.75, 0.62, 0.45), None, jitter=0.03)
        box(label, (0, h - 0.004, 0), (0.06, 0.012, d + 0.004), tape)
        return _Placed(label, P, (x, z), 0.5 * math.hypot(w, d) + 0.05, h, kind)
    # furniture
    if label == "table":
        w, d, h = float(rng.uniform(1.0, 1.6)), float(rng.uniform(0.6, 0.9)), float(rng.uniform(0.72, 0.76))
        m = _mat(rng, [(0.55, 0.40, 0.25), (0.85, 0.85, 0.82), (0.3, 0.3, 0.3)][rng.integers(3)], "noise", 0.2)
        box(label, (0, h - 0.015, 0), (w, 0.03, d), m)
        for sx in (-w / 2 + 0.05, w / 2 - 0.05):
            for sz in (-d / 2 + 0.05, d / 2 - 0.05):
                box(label, (sx, (h - 0.03) / 2, sz), (0.05, h - 0.03, 0.05), m)
        return _Placed(label, P, (x, z), 0.5 * math.hypot(w, d) + 0.05, h, kind)
    if label == "shelf":
        w, h, d = float(rng.uniform(0.8, 1.6)), float(rng.uniform(0.8, 1.3)), 0.35
        m = _mat(rng, [(0.55, 0.40, 0.25), (0.85, 0.85, 0.82)][rng.integers(2)], "noise", 0.2)
        box(label, (0, h / 2, 0), (w, h, d), m)
        books = _mat(rng, _random_color(rng), "stripes", 0.03)
        box(label, (0, h / 2 + 0.1, d / 2 + 0.005), (w - 0.1, 0.25, 0.01), books)
        return _Placed(label, P, (x, z), 0.5 * math.hypot(w, d) + 0.05, h, kind)
    if label == "sofa":
        w, d = float(rng.uniform(1.6, 2.2)), 0.85
        m = _mat(rng, _random_color(rng, (0.1, 0.5), (0.2, 0.6)), "noise", 0.05)
        box(label, (0, 0.22, 0.05), (w, 0.44, d - 0.1), m)
        box(label, (0, 0.45, -d / 2 + 0.1), (w, 0.9, 0.2), m)
        for sx in (-w / 2 + 0.1, w / 2 - 0.1):
            box(label, (sx, 0.32, 0.0), (0.2, 0.64, d), m)
        return _Placed(label, P, (x, z), 0.5 * math.hypot(w, d) + 0.05, 0.9, kind)
    if label == "bench":
        w = float(rng.uniform(1.2, 2.0))
        m = _mat(rng, (0.5, 0.36, 0.22), "stripes", 0.05)
        box(label, (0, 0.44, 0), (w, 0.04, 0.38), m)
        for sx in (-w / 2 + 0.1, w / 2 - 0.1):
            box(label, (sx, 0.21, 0), (0.05, 0.42, 0.34), _mat(rng, (0.2, 0.2, 0.2), None))
        return _Placed(label, P, (x, z), 0.5 * math.hypot(w, 0.38) + 0.05, 0.46, kind)
    raise InputError(f"unknown object label {label!r}")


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
    """Place camera, room, furniture, distractors and people (all frame-independent choices)."""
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

    # doors first (they cut the walls): a doorway on a side wall, 1.5 .. 6.5 m ahead
    n_doors = chosen.count("door_frame")
    door_specs: list[tuple[str, float, float, float]] = []
    room_rng = np.random.default_rng(rng.integers(1 << 62))
    dims = _room_dims(room_rng, room_kind, cam_x, room_size)
    for i in range(n_doors):
        side = ["l", "r"][int(rng.integers(2))]
        lateral = abs((dims[0] if side == "l" else dims[1]) - cam_x)
        z_seen = lateral / math.tan(hfov / 2) + 0.6       # nearest doorway still in view
        zc = float(rng.uniform(min(max(2.0, z_seen), 6.0), 6.5))
        w = float(rng.uniform(0.8, 0.95))
        top = float(rng.uniform(2.0, 2.1))
        if all(abs(zc - d[1] - (d[2] - d[1]) / 2) > 1.6 or d[0] != side for d in door_specs):
            door_specs.append((side, zc - w / 2, zc + w / 2, top))
    room = _build_room(room_rng, ids, room_kind, dims, door_specs)
    L = _Layout(room, [], [], cam_x, cam_z, yaw, h, tilt)
    occ = _Occupancy()
    camxz = (cam_x, cam_z)
    occ.add(np.array([[cam_x, cam_z]]), 0.5)

    for (side, a, b, top) in door_specs:
        p = _make_door(rng, ids, side, room, (a + b) / 2, b - a, top)
        L.objects.append(p)
        # keep the swing of the leaf and the doorway free
        x_in = room.x0 + 0.5 if side == "l" else room.x1 - 0.5
        occ.add(np.array([[x_in, (a + b) / 2], [x_in, b - 0.2]]), 0.55)

    # furniture along the walls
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

    # free-standing distractors, mostly in view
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

    # people: singles and groups, standing or walking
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
            all_ok = True
            for spec, tr in zip(specs, tracks):
                pts = tr.samples()
                rad = _R_ARMS_OUT if spec.arms == "out" else _R_PERSON
                if not _inside(room, pts, _WALL_MARGIN if spec.arms != "out" else 0.55, camxz, 6.9) \
                        or not occ.free(pts, rad, None):
                    all_ok = False
                    break
            if all_ok and size > 1 and not walking:
                # standing group members must not interpenetrate each other
                for i in range(size):
                    for j in range(i + 1, size):
                        pi = tracks[i].samples()
                        pj = tracks[j].samples()
                        need = 0.5 * (specs[i].shoulder_width + specs[j].shoulder_width) * 0.5
                        if _min_dist(pi, pj) < need:
                            all_ok = False
            if all_ok:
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
    return L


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


# ------------------------------------------------------------------------------------------
# camera
# ------------------------------------------------------------------------------------------
def _camera_pose(L: _Layout, frame: int, motion: str | None, bump_frame: int,
                 rng_motion: np.random.Generator) -> tuple[Transform, float, float]:
    """world2cam, camera height (m) and tilt (deg) at ``frame``."""
    h, tilt = L.cam_height, L.cam_tilt
    if motion == "bump":
        dh = float(rng_motion.uniform(0.08, 0.15)) * float(rng_motion.choice([-1, 1]))
        dtilt = float(rng_motion.uniform(3.0, 6.0)) * float(rng_motion.choice([-1, 1]))
        if frame >= bump_frame:
            h = float(np.clip(h + dh, 0.9, 1.6))
            tilt = float(np.clip(tilt + dtilt, 1.0, 20.0))
    elif motion == "sweep":
        tilt = tilt + 4.0 * math.sin(2 * math.pi * frame / (4 * FPS))
        h = h + 0.05 * math.sin(2 * math.pi * frame / (6 * FPS))
    cam2world = Transform(rotation_y(L.cam_yaw) @ rotation_x(-math.radians(tilt)),
                          np.array([L.cam_x, -h, L.cam_z]))
    return cam2world.inverse(), h, tilt


# ------------------------------------------------------------------------------------------
# truth helpers
# ------------------------------------------------------------------------------------------
def _visibility(scene: rd.Scene, groups: list[list[rd.Primitive]], camera: Any, world2cam: Transform,
                max_rays: int = 3000) -> list[tuple[float, float]]:
    """(visible fraction, in-image fraction) of each group of primitives (a person, an object).

    Probe rays from the camera centre cover a group's angular extent on a grid about two pixels
    apart (coarser for big objects, at most ``max_rays``); the rays that hit the group when it
    is alone form its silhouette, in an unbounded image, so parts outside the frame count too.
    Visible fraction = silhouette rays inside the frame whose first hit in the full scene is
    the group; in-image fraction = silhouette rays inside the frame.
    """
    cam2world = world2cam.inverse()
    per_group: list[tuple[NDArray[np.float64], NDArray[np.float64], set[int]] | None] = []
    for parts in groups:
        lo = np.min([p.bounds()[0] for p in parts], axis=0)
        hi = np.max([p.bounds()[1] for p in parts], axis=0)
        corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
        cc = world2cam.apply(corners)
        centre = world2cam.apply((lo + hi) / 2)
        zax = centre / np.linalg.norm(centre)
        xax = np.cross([0.0, 1.0, 0.0], zax)
        xax /= np.linalg.norm(xax)
        yax = np.cross(zax, xax)
        V = np.stack([xax, yax, zax])               # camera -> virtual view
        q = cc @ V.T
        if np.any(q[:, 2] <= 0.05):
            per_group.append(None)
            continue
        xy = q[:, :2] / q[:, 2:3]
        (x0, y0), (x1, y1) = xy.min(0), xy.max(0)
        step = 2.0 / camera.fx
        n = (x1 - x0) * (y1 - y0) / step ** 2
        if n > max_rays:
            step *= math.sqrt(n / max_rays)
        X, Y = np.meshgrid(np.arange(x0 + step / 2, x1, step), np.arange(y0 + step / 2, y1, step))
        dc = np.column_stack([X.ravel(), Y.ravel(), np.ones(X.size)]) @ V   # virtual -> camera
        dc /= np.linalg.norm(dc, axis=1, keepdims=True)
        dw = cam2world.apply_direction(dc)
        t_alone, _, _, _ = rd.Scene(objects=list(parts)).intersect(cam2world.t, dw)
        sil = np.isfinite(t_alone)
        per_group.append((dc[sil], dw[sil], {p.id for p in parts}))
    dirs = [g[1] for g in per_group if g is not None and len(g[1])]
    hits = np.zeros(0, np.int32)
    if dirs:
        allw = np.concatenate(dirs)
        _, hits, _, _ = scene.intersect(np.broadcast_to(cam2world.t, allw.shape), allw)
    out: list[tuple[float, float]] = []
    k = 0
    for g in per_group:
        if g is None or len(g[0]) == 0:
            out.append((0.0, 0.0))
            continue
        dc, _, ids = g
        m = len(dc)
        inimg = camera.in_image(camera.project(dc))
        vis = inimg & np.isin(hits[k:k + m], list(ids))
        k += m
        out.append((float(vis.sum() / m), float(inimg.sum() / m)))
    return out


def _plane_in_camera(world2cam: Transform) -> list[float]:
    """Floor plane [a, b, c, d] in the camera frame, unit normal pointing up (world -y)."""
    n = world2cam.R @ np.array([0.0, -1.0, 0.0])
    d = -float(n @ world2cam.t)
    return [float(n[0]), float(n[1]), float(n[2]), d]


def _r(v: Any, nd: int = 5) -> Any:
    """Round floats (and arrays) for JSON."""
    if isinstance(v, (list, tuple, np.ndarray)):
        return [_r(x, nd) for x in np.asarray(v, float).tolist()]
    return round(float(v), nd)


# ------------------------------------------------------------------------------------------
# public API
# ------------------------------------------------------------------------------------------
def _sensor(sensor: Any) -> Any:
    from .. import sensors

    if isinstance(sensor, sensors.DepthSensor):
        return sensor
    if sensor == "d435":
        return sensors.D435()
    if sensor == "kinect1":
        return sensors.Kinect1()
    if sensor == "kinect1-real":
        return sensors.KinectV1()
    raise InputError(f"sensor must be one of {', '.join(_SENSORS)}, got {sensor!r}")


def render_frame(
    seed: int,
    n_people: int | None = None,
    distractors: Sequence[str] | None = None,
    room: str = "room",
    sensor: Any = "d435",
    sequence: int | None = None,
    frame: int = 0,
    camera_height_m: float | None = None,
    camera_tilt_deg: float | None = None,
    camera_motion: str | None = None,
    camera_bump_frame: int = 30,
    room_size_m: tuple[float, float] | None = None,
    walk_prob: float = 0.5,
    with_color: bool = True,
    clutter: bool = False,
) -> tuple[DepthSample, rd.Render]:
    """Generate one frame like :func:`generate` and also return the noise-free render.

    Parameters are those of :func:`generate`.

    Returns
    -------
    sample : DepthSample
        As :func:`generate` returns it.
    render : pointloc.studio.render.Render
        The depth camera's noise-free render: ``depth`` (H, W) true camera-frame z in metres
        (inf on nothing), ``object_id`` (H, W) int32 (person masks are
        ``numpy.isin(render.object_id, person["object_ids"])``), ``normal``, ``rgb``.

    Raises
    ------
    InputError
        Bad parameters.
    """
    if not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InputError(f"seed must be a non-negative integer, got {seed!r}")
    if sequence is not None and (not isinstance(sequence, (int, np.integer)) or sequence < 0):
        raise InputError(f"sequence must be None or a non-negative integer, got {sequence!r}")
    if not isinstance(frame, (int, np.integer)) or frame < 0:
        raise InputError(f"frame must be a non-negative integer, got {frame!r}")
    if n_people is not None and not (0 <= int(n_people) <= 8):
        raise InputError(f"n_people must be None or 0..8, got {n_people!r}")
    if room not in _ROOMS:
        raise InputError(f"room must be one of {', '.join(_ROOMS)}, got {room!r}")
    if camera_motion not in _CAMERA_MOTIONS:
        raise InputError(f"camera_motion must be None, 'bump' or 'sweep', got {camera_motion!r}")
    if camera_height_m is not None and not (0.3 <= float(camera_height_m) <= 2.5):
        raise InputError(f"camera_height_m must be 0.3..2.5 m, got {camera_height_m}")
    if camera_tilt_deg is not None and not (-30.0 <= float(camera_tilt_deg) <= 45.0):
        raise InputError(f"camera_tilt_deg must be -30..45 degrees, got {camera_tilt_deg}")
    if not (0.0 <= float(walk_prob) <= 1.0):
        raise InputError(f"walk_prob must be in 0..1, got {walk_prob!r}")
    room_size: tuple[float, float] | None = None
    if room_size_m is not None:
        try:
            room_size = (float(room_size_m[0]), float(room_size_m[1]))
        except (TypeError, ValueError, IndexError):
            raise InputError(f"room_size_m must be (width, depth) in metres, got {room_size_m!r}") from None
        if not (1.8 <= room_size[0] <= 20.0 and 7.0 <= room_size[1] <= 40.0):
            raise InputError(f"room_size_m needs width 1.8..20 m and depth 7..40 m, got {room_size_m!r}")
    sens = _sensor(sensor)
    if not isinstance(clutter, (bool, np.bool_)):
        raise InputError(f"clutter must be True or False, got {clutter!r}")
    intr = sens.intrinsics()
    camera = intr.to_camera()
    hfov = 2 * math.atan2(intr.width / 2, intr.fx)

    key = [int(seed)] if sequence is None else [int(seed), 7919, int(sequence)]
    rng = np.random.default_rng(key)
    ids = _Ids()
    clutter_rng = None
    if clutter:  # the cluttered variant: its own stream, a smaller room, a camera 0.5-1.5 m high
        from .clutter import add_clutter, clutter_room

        clutter_rng = np.random.default_rng(key + [41])
        size_c, h_c, tilt_c, n_c = clutter_room(clutter_rng)
        room_size = room_size if room_size is not None else size_c
        camera_height_m = camera_height_m if camera_height_m is not None else h_c
        camera_tilt_deg = camera_tilt_deg if camera_tilt_deg is not None else tilt_c
        n_people = n_c if n_people is None else n_people
        distractors = [] if distractors is None else distractors
    L = _layout(rng, room, None if n_people is None else int(n_people), distractors, hfov,
                camera_height_m, camera_tilt_deg, ids, room_size, float(walk_prob))
    extra = add_clutter(clutter_rng, L, ids, hfov) if clutter_rng is not None else {}
    light_rng = np.random.default_rng(key + [17])
    light = rd.Light(direction=(float(light_rng.uniform(-0.4, 0.4)), 1.0, float(light_rng.uniform(-0.3, 0.6))),
                     intensity=float(light_rng.uniform(0.55, 0.75)), ambient=float(light_rng.uniform(0.25, 0.4)))
    world2cam, cam_h, cam_tilt = _camera_pose(L, int(frame), camera_motion, int(camera_bump_frame),
                                              np.random.default_rng(key + [23]))

    t = int(frame) / FPS
    scene = rd.Scene(objects=list(L.room.prims), light=light, background=(0.0, 0.0, 0.0))
    for obj in L.objects:
        for p in obj.prims:
            scene.add(p)
    people_parts: list[tuple[_PersonSpec, list[rd.Primitive], list[rd.Primitive], dict[str, Any]]] = []
    next_id = ids.next
    for spec in L.people:
        body, carried, info = _person_parts(spec, t, next_id)
        next_id += len(body) + len(carried)
        for p in body + carried:
            scene.add(p)
        people_parts.append((spec, body, carried, info))

    noise_seed = int(np.random.SeedSequence(key + [101, int(frame)]).generate_state(1)[0])
    from .. import sensors

    depth_u16, color, ren = sensors.capture_depth(scene, sens, world2cam, seed=noise_seed, with_color=with_color)
    depth = depth_u16.astype(np.float32) * np.float32(intr.depth_scale)
    depth[depth_u16 == 0] = np.nan

    pts = ren.points_camera()
    oid = ren.object_id
    max_range = float(getattr(sens, "max_range_m", getattr(sens, "max_range", 10.0)))
    floor = _plane_in_camera(world2cam)
    nrm = np.asarray(floor[:3])

    def visible_stats(prims: list[rd.Primitive]) -> dict[str, Any]:
        idset = [p.id for p in prims]
        mask = np.isin(oid, idset)
        npx = int(mask.sum())
        out: dict[str, Any] = {"visible_pixels": npx}
        if npx:
            P = pts[mask]
            c = P.mean(axis=0)
            rows, cols = np.nonzero(mask)
            out["centroid"] = c
            out["box_px"] = [int(cols.min()), int(rows.min()), int(cols.max() - cols.min() + 1),
                             int(rows.max() - rows.min() + 1)]
            out["top_visible_m"] = float((P @ nrm + floor[3]).max())
        return out

    heads = [[p for p in body if p.label.endswith(("/head", "/hair"))] for _, body, _, _ in people_parts]
    vis_all = _visibility(scene, [body for _, body, _, _ in people_parts] + [o.prims for o in L.objects] + heads,
                          camera, world2cam)
    vis_heads = vis_all[len(people_parts) + len(L.objects):]

    people_truth = []
    for k, (spec, body, carried, info) in enumerate(people_parts):
        st = visible_stats(body)
        st["visible_fraction"], st["in_image_fraction"] = vis_all[k]
        foot_w = np.array([info["foot_xz"][0], 0.0, info["foot_xz"][1]])
        foot_c = world2cam.apply(foot_w)
        if "centroid" in st:
            centroid = st["centroid"]
        else:   # nothing visible: the body's centre (half the height above the foot point)
            centroid = world2cam.apply(foot_w + np.array([0.0, -info["top"] / 2, 0.0]))
        vel_c = world2cam.apply_direction(np.array([info["velocity_xz"][0], 0.0, info["velocity_xz"][1]]))
        head_top_c = world2cam.apply(info["head_top_world"])
        uv = camera.project(head_top_c)
        head_in_image = bool(np.all(np.isfinite(uv)) and camera.in_image(uv[None, :])[0])
        head_ids = {p.id for p in body if p.label.endswith(("/head", "/hair"))}
        head_visible = False
        if head_in_image:
            # a ray to the top of the hair is seen on the person's head or hair
            cw = world2cam.inverse()
            d = info["head_top_world"] - cw.t
            tt, hid, _, _ = scene.intersect(cw.t, d + d / np.linalg.norm(d) * 0.02)
            head_visible = bool(hid[0] in head_ids and abs(tt[0] - np.linalg.norm(d)) < 0.05
                                and vis_heads[k][0] >= 0.6)
        yaw_c = math.degrees(info["heading"] - L.cam_yaw)
        people_truth.append({
            "id": int(spec.index),
            "object_ids": [int(p.id) for p in body],
            "carried_object_ids": [int(p.id) for p in carried],
            "position_m": _r(centroid),
            "floor_position_m": _r(foot_c),
            "floor_position_world_m": _r(foot_w),
            "height_m": _r(info["top"], 4),
            "stature_m": _r(spec.stature, 4),
            "shoulder_width_m": _r(spec.shoulder_width, 4),
            "torso_depth_m": _r(spec.torso_depth, 4),
            "head_top_m": _r(head_top_c),
            "head_in_image": head_in_image,
            "head_visible": head_visible,
            "head_visible_fraction": _r(vis_heads[k][0], 4),
            "velocity_m_s": _r(vel_c, 4),
            "heading_deg": _r((yaw_c + 180.0) % 360.0 - 180.0, 2),
            "pose": "walking" if spec.track.walking else "standing",
            "arms": ("swinging" if spec.track.walking else "hanging") if spec.arms == "hanging" else spec.arms,
            "group": spec.group,
            "group_kind": spec.group_kind,
            "visible_pixels": st["visible_pixels"],
            "top_visible_m": _r(st["top_visible_m"], 4) if "top_visible_m" in st else None,
            "visible_fraction": _r(st["visible_fraction"], 4),
            "in_image_fraction": _r(st["in_image_fraction"], 4),
            "box_px": st.get("box_px"),
            "distance_m": _r(float(np.linalg.norm(centroid)), 4),
            "ground_distance_m": _r(math.hypot(info["foot_xz"][0] - L.cam_x, info["foot_xz"][1] - L.cam_z), 4),
            "in_range": bool(centroid[2] <= max_range),
        })
        if clutter:
            people_truth[-1]["placement"] = extra.get(spec.index, {}).get("placement", "free")
            if spec.index in extra:
                people_truth[-1]["arms"] = extra[spec.index]["arms"]

    dis_truth = []
    furn_truth = []
    for k, obj in enumerate(L.objects):
        st = visible_stats(obj.prims)
        st["visible_fraction"] = vis_all[len(people_parts) + k][0]
        foot_w = np.array([obj.xz[0], 0.0, obj.xz[1]])
        centroid = st["centroid"] if "centroid" in st else world2cam.apply(foot_w + np.array([0, -obj.height / 2, 0]))
        entry = {
            "label": obj.label,
            "object_ids": [int(p.id) for p in obj.prims],
            "position_m": _r(centroid),
            "floor_position_m": _r(world2cam.apply(foot_w)),
            "height_m": _r(obj.height, 4),
            "visible_pixels": st["visible_pixels"],
            "visible_fraction": _r(st["visible_fraction"], 4),
            "box_px": st.get("box_px"),
            "distance_m": _r(float(np.linalg.norm(centroid)), 4),
        }
        (dis_truth if obj.kind == "distractor" else furn_truth).append(entry)

    floor_ids = [p.id for p in L.room.prims if p.label == "floor"]
    truth = {
        "family": "people",
        "seed": int(seed),
        "sequence": None if sequence is None else int(sequence),
        "frame": int(frame),
        "time_s": _r(t, 6),
        "fps": FPS,
        "sensor": sensor if isinstance(sensor, str) else str(sens.name),
        "room": {"kind": L.room.kind, "width_m": _r(L.room.x1 - L.room.x0, 3),
                 "depth_m": _r(L.room.z1, 3), "ceiling_m": _r(L.room.ceiling, 3)},
        "n_people": len(people_truth),
        "people": people_truth,
        "distractors": dis_truth,
        "furniture": furn_truth,
        "floor": _r(floor, 7),
        "floor_object_ids": [int(i) for i in floor_ids],
        "camera_height_m": _r(cam_h, 5),
        "camera_tilt_deg": _r(cam_tilt, 4),
        "camera_motion": camera_motion,
        "world2cam": world2cam.to_dict(),
        "max_range_m": max_range,
        "units": {"position_m": "m, depth camera frame (x right, y down, z forward)",
                  "velocity_m_s": "m/s, camera frame", "heading_deg": "deg, 0 = facing away from the camera",
                  "floor": "a x + b y + c z + d = 0, camera frame, unit normal up, d = camera height"},
    }
    if clutter:
        truth["clutter"] = True
        truth["room"]["walls_world_m"] = {"x0": _r(L.room.x0, 4), "x1": _r(L.room.x1, 4), "z1": _r(L.room.z1, 4)}
    name = f"people-{'clutter-' if clutter else ''}{seed}" + ("" if sequence is None else f"-s{sequence}-f{frame:04d}")
    return DepthSample(name, None, depth, color, intr, truth), ren


def generate(
    seed: int,
    n_people: int | None = None,
    distractors: Sequence[str] | None = None,
    room: str = "room",
    sensor: Any = "d435",
    sequence: int | None = None,
    frame: int = 0,
    camera_height_m: float | None = None,
    camera_tilt_deg: float | None = None,
    camera_motion: str | None = None,
    camera_bump_frame: int = 30,
    room_size_m: tuple[float, float] | None = None,
    walk_prob: float = 0.5,
    with_color: bool = True,
    clutter: bool = False,
) -> DepthSample:
    """Generate one depth frame of a room or corridor with people and person-sized distractors.

    Parameters
    ----------
    seed : int
        Seed of every random choice (layout, bodies, clothes, paths, sensor noise).
    n_people : int or None
        0..8 people; None draws 0..8. When a person finds no free floor the scene holds fewer
        (truth ``n_people`` is the number placed).
    distractors : sequence of str or None
        Labels from :data:`DISTRACTOR_LABELS` (repeats allowed); None draws 2 to 5 distinct ones;
        ``[]`` for none.
    room : {"room", "corridor"}
        A 5-8 m wide, 7.5-10 m deep room, or a 1.9-3 m wide, 14-25 m long corridor.
    sensor : {"d435", "kinect1", "kinect1-real"} or pointloc.studio.sensors.DepthSensor
        Depth sensor model of :mod:`pointloc.studio.sensors` (D435 640x480, Kinect v1 640x480,
        ``"kinect1-real"`` the Kinect v1 of real records, :class:`~pointloc.studio.sensors.KinectV1`:
        coarse depth steps, holes on dark and shiny surfaces), or a customised sensor instance
        (e.g. a smaller frame for quick tests).
    sequence : int or None
        Sequence id: with the same ``seed`` and ``sequence``, frames share the layout and the
        people walk on (a 30 fps video). None: a single frame seeded by ``seed`` alone.
    frame : int
        Frame index; time is ``frame / 30`` s.
    camera_height_m : float or None
        Height of the sensor above the floor (m); None draws 1.0..1.5.
    camera_tilt_deg : float or None
        Downward tilt (degrees); None draws 4..14.
    camera_motion : {None, "bump", "sweep"}
        None: a static camera. ``"bump"``: from ``camera_bump_frame`` on, the camera sits
        8-15 cm higher or lower and 3-6 degrees more or less tilted (a knocked robot; floor
        re-fit). ``"sweep"``: tilt oscillates +-4 degrees over 4 s and height +-5 cm over 6 s.
    camera_bump_frame : int
        Frame at which the ``"bump"`` happens.
    room_size_m : (width, depth) or None
        Room or corridor size (m; depth measured from the camera to the far wall); None draws
        5-8 x 7.5-10 m (room) or 1.9-3 x 14-25 m (corridor).
    walk_prob : float
        Probability that a person (or a group of two) walks rather than stands.
    with_color : bool
        Also return the aligned colour image.
    clutter : bool
        The cluttered variant (:mod:`pointloc.studio.scenes.clutter`): a 3.2-6 x 3.5-6.5 m room
        (unless ``room_size_m``), a camera 0.5-1.5 m high (unless ``camera_height_m``; below
        0.9 m it looks up to 12 degrees up, unless ``camera_tilt_deg``), 0 to 2
        people placed as usual (unless ``n_people``), no other distractors (unless given), 4 to 8
        clutter objects (bookshelves full of books, plants, coats on hooks and racks, office
        chairs, cabinets, standing lamps, a cone-shaped robot: truth ``distractors``) and 1 to 3
        more people standing against a wall or beside the clutter at 0.5-5 m (truth
        ``placement`` ``"wall"`` / ``"furniture"``, the others ``"free"``; ``arms`` may be
        ``"raised"`` or ``"pointing"``); truth ``clutter`` is True, ``room`` also has
        ``walls_world_m`` (side walls ``x0``, ``x1`` and back wall ``z1``, world frame) and the
        name is ``people-clutter-<seed>``. False (default) gives the frames the family always gave.

    Returns
    -------
    DepthSample
        ``depth`` float32 (480, 640) metres (NaN = no data), ``color`` uint8 (480, 640, 3),
        ``intrinsics`` of the sensor and a JSON-ready ``truth``:

        - ``people``: list, one per person, with ``id`` (stable across a sequence),
          ``object_ids`` (render object ids of the body: a per-pixel person mask is
          ``isin(render.object_id, object_ids)``), ``carried_object_ids``, ``position_m``
          [x, y, z] centroid of the person's visible points (camera frame; the body centre when
          nothing is visible), ``floor_position_m`` (point on the floor between the feet;
          ``floor_position_world_m`` the same in the world frame, unaffected by camera motion),
          ``height_m`` (top of the head above the floor now; walking lowers it by up to 4 cm),
          ``stature_m``, ``head_top_m``, ``head_in_image``, ``head_visible`` (the top of the head
          is seen and at least 60 % of the head), ``head_visible_fraction``, ``velocity_m_s``,
          ``heading_deg``, ``pose`` ("standing" | "walking"), ``arms`` ("hanging" | "swinging"
          | "out" | "carrying"), ``group`` (id of a group touching each other, or None),
          ``visible_pixels``, ``visible_fraction`` (of the silhouette, counting parts outside
          the frame and behind other objects as hidden), ``in_image_fraction``, ``box_px``
          [x, y, w, h], ``distance_m`` (camera centre to ``position_m``),
          ``ground_distance_m`` and ``in_range`` (within the sensor's maximum range).
        - ``distractors``: ``label``, ``object_ids``, ``position_m``, ``floor_position_m``,
          ``height_m``, ``visible_pixels``, ``visible_fraction``, ``box_px``, ``distance_m``.
        - ``furniture``: the same for tables, shelves, sofas, benches.
        - ``floor`` [a, b, c, d]: ``a x + b y + c z + d = 0`` in the camera frame, unit normal
          pointing up, ``d`` = camera height; ``floor_object_ids``.
        - ``sequence``, ``frame``, ``time_s``, ``camera_height_m``, ``camera_tilt_deg``,
          ``world2cam`` {R, t}, ``room``, ``sensor``, ``max_range_m``.

    Raises
    ------
    InputError
        Bad parameters.
    """
    sample, _ = render_frame(seed, n_people=n_people, distractors=distractors, room=room, sensor=sensor,
                             sequence=sequence, frame=frame, camera_height_m=camera_height_m,
                             camera_tilt_deg=camera_tilt_deg, camera_motion=camera_motion,
                             camera_bump_frame=camera_bump_frame, room_size_m=room_size_m,
                             walk_prob=walk_prob, with_color=with_color, clutter=clutter)
    return sample


def sequence_params(n_sequences: int = 6, frames_per_sequence: int = 10, seed: int = 0,
                    frame_step: int = 3, sensor: str = "d435", max_people: int = 6) -> list[dict[str, Any]]:
    """Keyword arguments of :func:`generate` for a bundled dataset of people sequences.

    Sequence ``q`` has ``[0, 2, 4, 6, 3, 5, 1][q % 7]`` people (capped at ``max_people``),
    alternates rooms and corridors (every third is a corridor), cycles through the distractor
    labels so that each appears, and sequence 3 (when present) has a camera ``"bump"`` half way
    through. Frames are ``0, frame_step, 2 frame_step ...`` (``frame_step = 3``: 10 fps).

    Parameters
    ----------
    n_sequences : int
        Number of sequences.
    frames_per_sequence : int
        Frames in each.
    seed : int
        Seed shared by every frame (sequences differ by their ``sequence`` id).
    frame_step : int
        Frame-index step between stored frames.
    sensor : {"d435", "kinect1"}
    max_people : int
        Upper bound of people per sequence.

    Returns
    -------
    list of dict
        One dict per frame, in order: ``seed``, ``sequence``, ``frame``, ``n_people``, ``room``,
        ``sensor``, ``distractors``, ``walk_prob`` (0.7: most people walk, for trackers),
        ``camera_motion``, ``camera_bump_frame``; call ``generate(**d)``.
    """
    if n_sequences < 1 or frames_per_sequence < 1 or frame_step < 1:
        raise InputError("n_sequences, frames_per_sequence and frame_step must be >= 1")
    counts = [0, 2, 4, 6, 3, 5, 1]
    out = []
    labels = list(DISTRACTOR_LABELS)
    for q in range(n_sequences):
        n = min(counts[q % len(counts)], max_people)
        room = "corridor" if q % 3 == 2 else "room"
        dis = [labels[(3 * q + j) % len(labels)] for j in range(4)]
        if room == "corridor" and "door_frame" not in dis:
            dis.append("door_frame")
        motion = "bump" if q == 3 else None
        bump = (frames_per_sequence // 2) * frame_step
        for f in range(frames_per_sequence):
            out.append({"seed": int(seed), "sequence": q, "frame": f * frame_step, "n_people": n,
                        "room": room, "sensor": sensor, "distractors": dis, "walk_prob": 0.7,
                        "camera_motion": motion, "camera_bump_frame": bump})
    return out
