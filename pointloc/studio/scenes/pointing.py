"""The ``pointing`` scene family: a person points at one of several objects (studio, chapter 0).

The scene of the pointing report (chapters 2, 3 and 5 use it): two webcams 27 cm apart on a
tripod (1.45 m high, tilted 4 degrees down, 700 px focal length at 640x480) watch a standing
person who faces them from 2.0 to 2.5 m away, a little to one side, behind a counter-height
table (0.86-0.92 m), and points with one arm at one of 3 to 6 objects (a phone-sized box like
the report's iPod, mugs, balls, boxes; distinct colours, finely textured for stereo matching)
standing on the table or on narrow stands nearer the cameras, 0.4 to 3 m away. The room has a
floor (wood or carpet), a back wall and a side wall.

Why this geometry: a 640x480 webcam with f = 700 px sees +-19 degrees vertically, so a standing
person's whole face and a table top in front of them are both in view only with the cameras
near eye height and tilted little; and the person must stand *behind* the objects -- facing
the cameras, as the frontal face detector needs -- to point at them with the eye-fingertip
ray (a target beside or behind the face cannot be sighted past one's own head).

The person: legs, a box torso in textured clothes, a neck, an ellipsoid head wearing the
astronaut portrait of scikit-image (NASA, public domain) as its face texture -- cropped to the
head and mapped onto the front of the ellipsoid with the renderer's UV mapping, so OpenCV's
frontal-face Haar cascade finds it -- and capsule arms with skin-coloured hands (tones vary with
the seed; the face texture is tinted to match). The pointing arm is solved so that its index
fingertip lies *exactly* on the ray from the chosen eye (the report used the right eye) to the
target's centre, at arm's length (0.55-0.7 m from the shoulder); the scene is then checked by
ray casting (:meth:`pointloc.studio.render.Scene.intersect`): the first object the ray meets
beyond the fingertip is the target, the eye-to-fingertip segment is clear, and the eye, the
fingertip and the target are all seen by both cameras.

Options for the report's failure cases: ``occlusion=True`` (the other hand covers the lower part
of the face), ``head_tilt_deg`` (the head rolls sideways), ``skin_distractors=True``
(skin-coloured things in the background, as in the report's Figure 5: a beige door and a
cardboard box).

Ground truth (``truth`` dict, left camera frame, metres; pixels of the left image unless the
key ends in ``_right``): ``target_id``, ``target_position_m``, ``target_distance_m``, ``eye_m``,
``eye_px``, ``eye_px_right``, ``fingertip_m``, ``fingertip_px``, ``fingertip_px_right``,
``face_box`` [x, y, w, h], ``objects`` (``id``, ``label``, ``shape``, ``color_name``,
``position_m``, ``size_m``), ``floor`` [a, b, c, d], ``world2left``, ``ids`` (object ids of the
person's parts), plus the person, rig and options used.

Notebook: ``notebooks/00-studio.ipynb``; docs: ``docs/chapters/00-studio.md``.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from ...camera import StereoRig
from ...datasets import StereoSample
from ...errors import DegenerateError, InputError
from ...transforms import Transform, rotation_y
from ..render import Box, Cylinder, Light, Material, Plane, Primitive, Render, Scene, Sphere
from ..sensors import capture_stereo, place_rig, webcam_rig
from .pointing_person import FACE_TEXTURE_BOX, SKIN_TONES, _Person, _build_person, _lin, _unit, face_texture

__all__ = [
    "generate",
    "build_scene",
    "render_scene",
    "PointingScene",
    "SKIN_TONES",
    "OBJECT_COLORS",
    "FACE_TEXTURE_BOX",
    "face_texture",
    "haar_face_check",
]

#: Distinct object colours (sRGB).
OBJECT_COLORS: dict[str, tuple[int, int, int]] = {
    "red": (200, 30, 35),
    "green": (40, 150, 60),
    "blue": (35, 70, 190),
    "yellow": (230, 195, 30),
    "orange": (235, 115, 25),
    "purple": (120, 45, 150),
    "white": (230, 230, 225),
    "black": (35, 35, 38),
    "cyan": (30, 170, 190),
}
_WALLS = [(220, 215, 200), (200, 210, 215), (215, 205, 185), (190, 200, 190), (230, 228, 225)]
_FURNITURE = [(235, 235, 230), (80, 80, 85), (150, 150, 150), (60, 75, 90), (40, 40, 40)]
_DOOR = (222, 184, 140)     # beige/wooden door (a skin-coloured distractor)
_CARDBOARD = (196, 150, 106)  # cardboard box (a skin-coloured distractor)

_TABLE_NEAR_Z = 1.45  # world z (m) of the near edge of the table
_TABLE_TOP_M = (0.86, 0.92)  # range of the table-top height (a counter-height table), m


def _floor_pose(height: float = 0.0) -> Transform:
    """Pose of a horizontal plane at ``height`` m above the floor, normal up (world -y)."""
    R = np.column_stack([[1.0, 0, 0], [0, 0, 1.0], [0, -1.0, 0]])
    return Transform(R, [0.0, -height, 0.0])


def _wall_pose_back(z: float) -> Transform:
    """Pose of the back wall plane ``z = const``, normal toward the cameras (-z)."""
    R = np.column_stack([[-1.0, 0, 0], [0, 1.0, 0], [0, 0, -1.0]])
    return Transform(R, [0.0, 0.0, z])


def _wall_pose_side(x: float) -> Transform:
    """Pose of a side wall ``x = const`` whose normal points to the room centre."""
    n = np.array([-np.sign(x), 0.0, 0.0])
    y = np.array([0.0, 1.0, 0.0])
    xax = np.cross(y, n)
    return Transform(np.column_stack([xax, y, n]), [x, 0.0, 0.0])


# --------------------------------------------------------------------------------------------
# objects
# --------------------------------------------------------------------------------------------
@dataclass(eq=False)
class _Obj:
    """One target candidate before placement."""

    label: str
    shape: Literal["box", "cylinder", "ball"]
    size: NDArray[np.float64]  # (sx, sy, sz) metres
    color_name: str
    material: Material
    yaw: float = 0.0
    position: NDArray[np.float64] = field(default_factory=lambda: np.zeros(3))  # world centre
    support: str = "table"
    prim: Primitive | None = None

    @property
    def footprint_radius(self) -> float:
        """Radius (m) of a vertical cylinder enclosing the object."""
        if self.shape == "box":
            return float(np.hypot(self.size[0], self.size[2]) / 2)
        return float(self.size[0] / 2)

    def half_width_x(self) -> float:
        """Half extent (m) along world x (for surface gaps measured along a row)."""
        if self.shape == "box":
            c, s = abs(np.cos(self.yaw)), abs(np.sin(self.yaw))
            return float((c * self.size[0] + s * self.size[2]) / 2)
        return float(self.size[0] / 2)


def _make_object(kind: str, color_name: str, rng: np.random.Generator) -> _Obj:
    col = _lin(OBJECT_COLORS[color_name])
    dark = tuple(0.45 * c for c in col)
    light = tuple(min(1.0, 0.35 + 0.65 * c) for c in col)
    seed = int(rng.integers(0, 2**31 - 1))
    if kind == "phone":
        size = np.array([0.062, 0.104, 0.011])  # standing upright, like the report's iPod
        mat = Material(col, "noise", 0.008, 0.15, seed, dark)
        return _Obj("phone", "box", size, color_name, mat, yaw=float(rng.uniform(-0.5, 0.5)))
    if kind == "mug":
        r = float(rng.uniform(0.037, 0.045))
        size = np.array([2 * r, rng.uniform(0.085, 0.105), 2 * r])
        mat = Material(col, "noise" if rng.random() < 0.6 else "stripes", 0.012, 0.2, seed, light)
        return _Obj("mug", "cylinder", size, color_name, mat)
    if kind == "ball":
        r = float(rng.uniform(0.035, 0.06))
        mat = Material(col, "noise" if rng.random() < 0.5 else "checker", 0.015, 0.25, seed, light)
        return _Obj("ball", "ball", np.array([2 * r] * 3), color_name, mat)
    if kind == "box":
        size = np.array([rng.uniform(0.08, 0.15), rng.uniform(0.06, 0.13), rng.uniform(0.08, 0.15)])
        mat = Material(col, "noise" if rng.random() < 0.6 else "checker", 0.015, 0.05, seed, dark)
        return _Obj("box", "box", size, color_name, mat, yaw=float(rng.uniform(-0.6, 0.6)))
    raise InputError(f"unknown object kind {kind!r}")


def _object_prim(o: _Obj) -> Primitive:
    R = rotation_y(o.yaw)
    pose = Transform(R, o.position)
    if o.shape == "ball":
        return Sphere(label=o.label, material=o.material, pose=pose, radius=float(o.size[0] / 2))
    if o.shape == "cylinder":
        return Cylinder(label=o.label, material=o.material, pose=pose, radius=float(o.size[0] / 2),
                        height=float(o.size[1]))
    return Box(label=o.label, material=o.material, pose=pose, size=tuple(float(s) for s in o.size))


# --------------------------------------------------------------------------------------------
# the scene
# --------------------------------------------------------------------------------------------
@dataclass
class PointingScene:
    """A built (not yet rendered) pointing scene.

    Attributes
    ----------
    scene : Scene
        The primitives, light and background.
    rig : StereoRig
        True calibration of the webcam pair.
    world2left : Transform
        Pose of the left camera.
    truth : dict
        JSON-ready ground truth (see the module docstring).
    exposure : float
        Exposure gain used when capturing.
    """

    scene: Scene
    rig: StereoRig
    world2left: Transform
    truth: dict[str, Any]
    exposure: float = 1.0


def _camera_centres(rig: StereoRig, world2left: Transform) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    left2world = world2left.inverse()
    return left2world.t.copy(), left2world.apply(rig.right_center_in_left)


def _in_both(rig: StereoRig, world2left: Transform, p: NDArray[np.float64], margin: float) -> bool:
    """True when the world points ``p`` project inside both images by ``margin`` pixels of a
    640-pixel-wide image (scaled with the actual width)."""
    margin = margin * rig.left.width / 640.0
    pl = world2left.apply(np.atleast_2d(p))
    ul = rig.left.project(pl)
    ur = rig.right.project(rig.left2right.apply(pl))
    ok = rig.left.in_image(ul, margin) & rig.right.in_image(ur, margin)
    return bool(np.all(ok) and np.all(np.isfinite(ul)) and np.all(np.isfinite(ur)))


def _sees(scene: Scene, origin: NDArray[np.float64], point: NDArray[np.float64], ids: set[int],
          tol: float = 0.004) -> bool:
    """True when the first thing the ray origin -> point meets is one of ``ids``, near ``point``."""
    d = point - origin
    dist = float(np.linalg.norm(d))
    t, hit, _, _ = scene.intersect(origin, d)
    return bool(int(hit[0]) in ids and t[0] > dist - 0.05 and t[0] < dist + tol)


def _sample_table_spot(rng: np.random.Generator, table: dict[str, float], o: _Obj, zmax: float
                       ) -> NDArray[np.float64]:
    r = o.footprint_radius
    x = rng.uniform(table["x0"] + r + 0.03, table["x1"] - r - 0.03)
    z = rng.uniform(table["z0"] + r + 0.03, max(table["z0"] + r + 0.04, min(zmax, table["z1"] - r - 0.03)))
    return np.array([x, -(table["top"] + o.size[1] / 2), z])


def _gap(a: _Obj, b: _Obj) -> float:
    """Horizontal gap (m) between the enclosing cylinders of two objects."""
    dxz = np.hypot(a.position[0] - b.position[0], a.position[2] - b.position[2])
    return float(dxz - a.footprint_radius - b.footprint_radius)


def build_scene(
    seed: int,
    n_objects: int | None = None,
    target_distance_m: float | None = None,
    spacing_m: float = 0.05,
    row_gap_m: float | None = None,
    arm: Literal["right", "left"] | None = None,
    eye: Literal["right", "left"] = "right",
    occlusion: bool = False,
    head_tilt_deg: float = 0.0,
    skin_distractors: bool = False,
    person_distance_m: tuple[float, float] = (2.0, 2.5),
    rig_seed: int | None = None,
    rig_height_m: float = 1.45,
    rig_tilt_deg: float = 4.0,
    skin_tone: str | None = None,
    sweep: str | None = None,
    image_size: tuple[int, int] = (640, 480),
    max_attempts: int = 200,
) -> PointingScene:
    """Build a pointing scene (geometry, materials, light) and its ground truth, without rendering.

    Parameters
    ----------
    seed : int
        Seed of every random choice (person, objects, room, light).
    n_objects : int, optional
        Number of objects, 3 to 6 (random when None).
    target_distance_m : float, optional
        Distance (m) from the left camera's centre to the target's centre, 0.4 to 3.2; random
        placement when None.
    spacing_m : float
        Minimum gap (m) between the objects' surfaces (enclosing cylinders), >= 0.
    row_gap_m : float, optional
        When given, the target stands on the table in a row between two neighbours with exactly
        this gap (m, surface to surface along x) on each side (the spacing sweep).
    arm : {"right", "left"}, optional
        Pointing arm (random when None).
    eye : {"right", "left"}
        The eye whose ray through the fingertip hits the target (the report: right).
    occlusion : bool
        The other hand covers the lower part of the face.
    head_tilt_deg : float
        Sideways roll of the head, degrees (positive: toward the person's left).
    skin_distractors : bool
        Add skin-coloured things to the background (a beige door, a cardboard box).
    person_distance_m : (float, float)
        Range of the person's distance in front of the rig (world z), metres.
    rig_seed : int, optional
        Seed of the rig's manufacturing differences (:func:`pointloc.studio.sensors.webcam_rig`);
        default ``seed``. A dataset calibrated once passes the same ``rig_seed`` to every sample.
    rig_height_m, rig_tilt_deg : float
        Height of the left camera above the floor (m) and its downward tilt (degrees).
    skin_tone : str, optional
        One of :data:`SKIN_TONES` (random when None).
    sweep : str, optional
        Label stored in the truth (``"distance"`` or ``"spacing"``) with the swept value.
    image_size : (int, int)
        Image width and height, pixels; the focal length scales with the width (700 px at 640),
        so the field of view -- and the scene -- do not depend on it (small sizes for tests).
    max_attempts : int
        Layouts tried before giving up.

    Returns
    -------
    PointingScene

    Raises
    ------
    InputError
        Parameters out of range.
    DegenerateError
        No valid layout was found in ``max_attempts`` tries.
    """
    if n_objects is not None and not 3 <= int(n_objects) <= 6:
        raise InputError(f"n_objects must be 3 to 6, got {n_objects}")
    if target_distance_m is not None and not 0.4 <= float(target_distance_m) <= 3.2:
        raise InputError(f"target_distance_m must be 0.4 to 3.2 m, got {target_distance_m}")
    if not spacing_m >= 0:
        raise InputError(f"spacing_m must be >= 0, got {spacing_m}")
    if row_gap_m is not None and not 0 <= float(row_gap_m) <= 0.5:
        raise InputError(f"row_gap_m must be 0 to 0.5 m, got {row_gap_m}")
    if arm not in (None, "right", "left"):
        raise InputError(f"arm must be 'right', 'left' or None, got {arm!r}")
    if eye not in ("right", "left"):
        raise InputError(f"eye must be 'right' or 'left', got {eye!r}")
    if skin_tone is not None and skin_tone not in SKIN_TONES:
        raise InputError(f"skin_tone must be one of {', '.join(SKIN_TONES)}, got {skin_tone!r}")
    if not abs(head_tilt_deg) <= 60:
        raise InputError(f"head_tilt_deg must be within +-60 degrees, got {head_tilt_deg}")
    if sweep not in (None, "distance", "spacing"):
        raise InputError(f"sweep must be None, 'distance' or 'spacing', got {sweep!r}")
    zlo, zhi = (float(v) for v in person_distance_m)
    if not 0.8 <= zlo <= zhi <= 4.0:
        raise InputError(f"person_distance_m must be an increasing range within 0.8-4 m, got {person_distance_m}")

    w, h = (int(v) for v in image_size)
    if not (16 <= w <= 4096 and 16 <= h <= 4096):
        raise InputError(f"image_size must be two sizes of 16 to 4096 pixels, got {image_size}")
    rig = webcam_rig(f_px=700.0 * w / 640.0, width=w, height=h,
                     seed=seed if rig_seed is None else int(rig_seed))
    world2left = place_rig(rig_height_m, rig_tilt_deg)
    rng = np.random.default_rng(seed)
    last_error = "no attempt"
    for _attempt in range(max_attempts):
        try:
            return _attempt_layout(rng, rig, world2left, n_objects, target_distance_m, spacing_m, row_gap_m,
                                   arm, eye, occlusion, float(head_tilt_deg), skin_distractors,
                                   (zlo, zhi), skin_tone, sweep, rig_height_m, rig_tilt_deg)
        except DegenerateError as e:
            last_error = str(e)
    raise DegenerateError(f"no valid pointing layout in {max_attempts} attempts for seed {seed} "
                          f"(last problem: {last_error})")


def _target_position(rng: np.random.Generator, rig: StereoRig, world2left: Transform, tgt: _Obj, D: float,
                     CL: NDArray[np.float64], mid_x: float, side: float, rig_height_m: float
                     ) -> tuple[NDArray[np.float64], float | None]:
    """Where the target goes for a requested distance ``D`` (m) from the left camera: on a
    stand (nearer than 1.7 m) or on the table, seen by both cameras. Returns the position (3,)
    (world, m) and, on the table, the person's new z (m; None on a stand).

    Raises
    ------
    DegenerateError
        No such position in 50 tries.
    """
    target_pos: NDArray[np.float64] | None = None
    zp: float | None = None
    if D < 1.7:
        tgt.support = "stand"
        u = rng.uniform(0.35, 0.65) * rig.left.width if D > 0.9 else None
        for _ in range(50):
            if u is None:  # very near: between the two cameras, so both see it
                dirx = (mid_x - CL[0]) / D + rng.uniform(-0.02, 0.02)
                vrow = rng.uniform(0.7, 0.85) * rig.left.height
                ray = world2left.inverse().apply_direction(rig.left.pixel_rays([rig.left.cx, vrow]))
                ray = _unit(ray + np.array([dirx, 0.0, 0.0]))
            else:
                vrow = rng.uniform(0.6, 0.8) * rig.left.height
                ray = world2left.inverse().apply_direction(rig.left.pixel_rays([u, vrow]))
            p = CL + D * _unit(ray)
            if -p[1] - tgt.size[1] / 2 > 0.3 and _in_both(rig, world2left, p, 25):
                target_pos = p
                break
        if target_pos is None:
            raise DegenerateError("no visible stand position at the requested distance")
    else:
        tgt.support = "table"
        top = float(np.mean(_TABLE_TOP_M))
        cy_ = top + tgt.size[1] / 2
        dy = rig_height_m - cy_
        for _ in range(50):
            dx = rng.uniform(0.05, 0.6) * side + (mid_x - CL[0]) * 0.5
            rest = D * D - dy * dy - dx * dx
            if rest <= 0:
                continue
            p = np.array([CL[0] + dx, -cy_, CL[2] + np.sqrt(rest)])
            if _in_both(rig, world2left, p, 30) and p[2] >= _TABLE_NEAR_Z + 0.1:
                target_pos = p
                break
        if target_pos is None:
            raise DegenerateError("no visible table position at the requested distance")
        zp = float(target_pos[2]) + rng.uniform(0.35, 0.6)
    return target_pos, zp


def _table(rng: np.random.Generator, xp: float, zp: float, side: float, tgt: _Obj,
           target_pos: NDArray[np.float64] | None, target_distance_m: float | None) -> dict[str, float]:
    """The counter-height table in front of the person standing at (xp, zp) (m), reaching toward
    the pointing side ``side`` (+-1), grown to hold a table target: ``x0``, ``x1``, ``z0``,
    ``z1``, ``top`` (m, world)."""
    table_top = (float(rng.uniform(*_TABLE_TOP_M)) if target_distance_m is None or tgt.support != "table"
                 else float(np.mean(_TABLE_TOP_M)))
    t_inner = xp - side * float(rng.uniform(0.1, 0.3))
    t_outer = xp + side * float(rng.uniform(0.9, 1.3))
    table = {"x0": min(t_inner, t_outer), "x1": max(t_inner, t_outer), "z0": _TABLE_NEAR_Z,
             "z1": max(zp - 0.22, _TABLE_NEAR_Z + 0.4), "top": table_top}
    if target_pos is not None and tgt.support == "table":
        table["x0"] = min(table["x0"], target_pos[0] - 0.2)
        table["x1"] = max(table["x1"], target_pos[0] + 0.2)
        table["z1"] = max(table["z1"], target_pos[2] + 0.25)
    return table


def _place_row(rng: np.random.Generator, rig: StereoRig, world2left: Transform, objs: list[_Obj], tgt: _Obj,
               placed: list[_Obj], table: dict[str, float], row_gap_m: float, zp: float) -> list[_Obj]:
    """The target between two neighbours on the table, surfaces ``row_gap_m`` (m) apart along
    x; appends them to ``placed`` and returns the row (left to right).

    Raises
    ------
    InputError
        Combined with a target distance. DegenerateError: a row object outside the views.
    """
    if tgt in placed:
        raise InputError("row_gap_m and target_distance_m cannot be combined")
    neigh = [o for o in objs if o is not tgt][:2]
    row = [neigh[0], tgt, neigh[1]]
    total = sum(2 * o.half_width_x() for o in row) + 2 * row_gap_m
    x_start = rng.uniform(table["x0"] + 0.05, max(table["x0"] + 0.05, table["x1"] - total - 0.05))
    zrow = rng.uniform(table["z0"] + 0.12, max(table["z0"] + 0.13, min(table["z1"] - 0.12, zp + 0.1)))
    x = x_start
    for o in row:
        hw = o.half_width_x()
        o.position = np.array([x + hw, -(table["top"] + o.size[1] / 2), zrow])
        o.support = "table"
        x += 2 * hw + row_gap_m
        placed.append(o)
    for o in row:
        if not _in_both(rig, world2left, o.position, 20):
            raise DegenerateError("row object outside the views")
    return row


def _place_others(rng: np.random.Generator, rig: StereoRig, world2left: Transform, objs: list[_Obj],
                  placed: list[_Obj], table: dict[str, float], CL: NDArray[np.float64], xp: float, zp: float,
                  spacing_m: float) -> None:
    """Every object not yet in ``placed``: on the table, or now and then on a narrow stand nearer
    the cameras; in both views, clear of the person (out of arm's reach) and at least
    ``spacing_m`` (m) from the others. Appends to ``placed``.

    Raises
    ------
    DegenerateError
        An object found no place in 60 tries.
    """
    for o in objs:
        if o in placed:
            continue
        for _ in range(60):
            near = rng.random() < 0.12
            if near:  # on a narrow stand nearer the cameras than the table
                z = rng.uniform(0.9, _TABLE_NEAR_Z - 0.2)
                u = rng.uniform(0.1, 0.9) * rig.left.width
                vrow = rng.uniform(0.62, 0.82) * rig.left.height
                ray = _unit(world2left.inverse().apply_direction(rig.left.pixel_rays([u, vrow])))
                p = CL + ray * (z - CL[2]) / ray[2]
                o.support = "stand"
                if -p[1] - o.size[1] / 2 < 0.3:
                    continue
            else:
                p = _sample_table_spot(rng, table, o, table["z1"])
                o.support = "table"
            o.position = p
            if not _in_both(rig, world2left, p, 20):
                continue
            if abs(p[0] - xp) < 0.3 + o.footprint_radius and abs(p[2] - zp) < 0.3 + o.footprint_radius:
                continue
            if o.support == "table" and np.hypot(p[0] - xp, p[2] - zp) < 0.6:
                continue  # within arm's reach: people touch such things rather than point
            if all(_gap(o, q) >= spacing_m for q in placed):
                placed.append(o)
                break
        else:
            raise DegenerateError("could not place every object with the requested spacing")


def _room(rng: np.random.Generator, table: dict[str, float], placed: list[_Obj], side: float, mid_x: float,
          skin_distractors: bool) -> list[Primitive]:
    """The static primitives: floor, back and side walls, the table on its legs, the stands of
    stand objects and, with ``skin_distractors``, a wooden door and a cardboard box."""
    floor_wood = rng.random() < 0.5
    floor_mat = (Material(_lin((150, 100, 60)), "stripes", float(rng.uniform(0.09, 0.14)), 0.05,
                          int(rng.integers(1 << 30)), _lin((120, 78, 45)))
                 if floor_wood else
                 Material(_lin([(90, 90, 100), (70, 80, 95), (110, 100, 90)][int(rng.integers(3))]), "noise",
                          0.02, 0.0, int(rng.integers(1 << 30))))
    wall_c = _lin(_WALLS[int(rng.integers(len(_WALLS)))])
    wall_mat = Material(wall_c, "noise", 0.3, 0.0, int(rng.integers(1 << 30)), tuple(0.85 * c for c in wall_c))
    back_z = float(max(rng.uniform(4.0, 5.0), table["z1"] + 0.8))
    side_x = float(-side * rng.uniform(1.8, 2.4) + mid_x)
    statics: list[Primitive] = [
        Plane(label="floor", material=floor_mat, pose=_floor_pose()),
        Plane(label="wall", material=wall_mat, pose=_wall_pose_back(back_z)),
        Plane(label="wall", material=wall_mat, pose=_wall_pose_side(side_x)),
    ]
    furn = Material(_lin(_FURNITURE[int(rng.integers(len(_FURNITURE)))]), "noise", 0.05, 0.1,
                    int(rng.integers(1 << 30)))
    tw, td = table["x1"] - table["x0"], table["z1"] - table["z0"]
    tcx, tcz = (table["x0"] + table["x1"]) / 2, (table["z0"] + table["z1"]) / 2
    statics.append(Box(label="table", material=furn, size=(tw, 0.035, td),
                       pose=Transform(np.eye(3), [tcx, -(table["top"] - 0.0175), tcz])))
    leg_mat = Material(_lin((60, 60, 62)), None, 0.05, 0.2)
    for lx in (table["x0"] + 0.05, table["x1"] - 0.05):
        for lz in (table["z0"] + 0.05, table["z1"] - 0.05):
            lh = table["top"] - 0.035
            statics.append(Box(label="table", material=leg_mat, size=(0.04, lh, 0.04),
                               pose=Transform(np.eye(3), [lx, -lh / 2, lz])))
    stand_mat = Material(_lin((205, 205, 210)), "noise", 0.04, 0.0, int(rng.integers(1 << 30)),
                         _lin((170, 170, 178)))
    for o in placed:
        if o.support == "stand":
            h = float(-o.position[1] - o.size[1] / 2)
            statics.append(Box(label="stand", material=stand_mat, size=(0.14, h, 0.14),
                               pose=Transform(np.eye(3), [o.position[0], -h / 2, o.position[2]])))
    if skin_distractors:
        dx_ = float(rng.uniform(-1.2, 1.2) + mid_x)
        statics.append(Box(label="door", material=Material(_lin(_DOOR), "noise", 0.08, 0.05,
                                                                int(rng.integers(1 << 30)), _lin((200, 160, 118))),
                           size=(0.9, 2.0, 0.04), pose=Transform(np.eye(3), [dx_, -1.0, back_z - 0.02])))
        statics.append(Sphere(label="door_knob", material=Material(_lin((180, 160, 90)), None, 0.05, 0.6),
                              radius=0.03, pose=Transform(np.eye(3), [dx_ + 0.35, -1.0, back_z - 0.07])))
        cb = (float(rng.uniform(0.3, 0.45)), float(rng.uniform(0.25, 0.4)), float(rng.uniform(0.3, 0.45)))
        cbx = float(rng.uniform(-1.0, 1.0) + mid_x)
        statics.append(Box(label="cardboard_box", material=Material(_lin(_CARDBOARD), "noise", 0.03, 0.0,
                                                                       int(rng.integers(1 << 30)),
                                                                       _lin((170, 125, 85))),
                           size=cb, pose=Transform(rotation_y(float(rng.uniform(-0.4, 0.4))),
                                                   [cbx, -cb[1] / 2, back_z - 0.5])))
    return statics


def _attempt_layout(rng: np.random.Generator, rig: StereoRig, world2left: Transform,
                    n_objects: int | None, target_distance_m: float | None, spacing_m: float,
                    row_gap_m: float | None, arm: str | None, eye: str, occlusion: bool,
                    head_tilt_deg: float, skin_distractors: bool, zrange: tuple[float, float],
                    skin_tone: str | None, sweep: str | None, rig_height_m: float,
                    rig_tilt_deg: float) -> PointingScene:
    CL, CR = _camera_centres(rig, world2left)
    mid_x = float((CL[0] + CR[0]) / 2)
    arm_ = arm or ("right" if rng.random() < 0.5 else "left")
    # the person's right side is the cameras' -x when facing them
    side = -1.0 if arm_ == "right" else 1.0
    n = int(n_objects) if n_objects is not None else int(rng.integers(3, 7))
    H = float(rng.uniform(1.60, 1.82))
    tone = skin_tone or list(SKIN_TONES)[int(rng.integers(len(SKIN_TONES)))]

    # ---- objects ----
    kinds = ["phone"] + [["mug", "ball", "box"][int(k)] for k in rng.integers(0, 3, n - 1)]
    rng.shuffle(kinds)
    colors = list(rng.permutation(list(OBJECT_COLORS)))[:n]
    objs = [_make_object(k, str(c), rng) for k, c in zip(kinds, colors)]
    target_idx = int(rng.integers(n))
    tgt = objs[target_idx]

    # ---- the person's place ----
    zp = float(rng.uniform(*zrange))
    target_pos: NDArray[np.float64] | None = None
    if target_distance_m is not None:
        target_pos, zp_table = _target_position(rng, rig, world2left, tgt, float(target_distance_m), CL, mid_x,
                                                side, rig_height_m)
        if zp_table is not None:
            zp = zp_table
        tgt.position = target_pos

    # the person stands a little to the side opposite to where the arm points, behind a
    # counter-height table that reaches from in front of them toward the pointing side
    xp = mid_x - side * rng.uniform(0.25, 0.55)
    if target_pos is not None and tgt.support == "table":
        xp = float(target_pos[0]) - side * rng.uniform(0.45, 0.8)
    person_pos = np.array([xp, 0.0, zp])
    table = _table(rng, xp, zp, side, tgt, target_pos, target_distance_m)

    # ---- place the objects ----
    placed: list[_Obj] = [tgt] if target_pos is not None else []
    row: list[_Obj] = []
    if row_gap_m is not None:
        row = _place_row(rng, rig, world2left, objs, tgt, placed, table, row_gap_m, zp)
    _place_others(rng, rig, world2left, objs, placed, table, CL, xp, zp, spacing_m)
    if row_gap_m is None and target_distance_m is None:
        # prefer a target the arm can reach naturally (in front of or beside the person)
        # (objects on the table first: the report's trials pointed at things on a table)
        perm = [int(i) for i in rng.permutation(n)]
        order = [i for i in perm if objs[i].support == "table"] + [i for i in perm if objs[i].support != "table"]
    else:
        order = [target_idx]

    # ---- room ----
    statics = _room(rng, table, placed, side, mid_x, skin_distractors)

    # ---- the person, aimed at the target ----
    to_cam = CL - person_pos
    yaw = float(np.arctan2(-to_cam[0], -to_cam[2])) + float(np.radians(rng.uniform(-6, 6)))
    head_yaw = float(np.radians(rng.uniform(-5, 5)))
    eye_h = H - 0.11
    head_pitch = float(np.arctan2(eye_h - rig_height_m, np.hypot(to_cam[0], to_cam[2])))
    bend_k = float(rng.uniform(0.93, 0.99))
    person = None
    problem = "no target reachable"
    person_rng_state = rng.bit_generator.state
    for ti in order:
        cand = objs[ti]
        if cand not in placed:
            continue
        rng.bit_generator.state = person_rng_state
        try:
            person = _build_person(rng, person_pos, yaw, H, tone, arm_, eye, cand.position, head_yaw,
                                   float(np.radians(head_tilt_deg)), head_pitch, occlusion, bend_k)
        except DegenerateError as e:
            problem = str(e)
            continue
        scene = Scene(list(statics), Light(), _lin((200, 205, 210)))
        # light from above, in front of the person (behind the cameras), varied by the seed
        scene.light = Light(direction=(float(rng.uniform(-0.5, 0.5)), 1.0, float(rng.uniform(0.3, 0.9))),
                            intensity=float(rng.uniform(0.6, 0.8)), ambient=float(rng.uniform(0.28, 0.4)))
        for o in placed:
            o.prim = _object_prim(o)
            scene.add(o.prim)
        ids = {k: scene.add(p) for k, p in person.prims.items()}
        ok, problem = _check(scene, rig, world2left, person, cand, ids, eye, occlusion)
        if ok:
            tgt = cand
            break
        person = None
    if person is None:
        raise DegenerateError(problem)

    truth = _truth(scene, rig, world2left, person, tgt, placed, ids, eye, arm_, H, tone, person_pos,
                   occlusion, head_tilt_deg, skin_distractors, spacing_m, row_gap_m, sweep,
                   target_distance_m, rig_height_m, rig_tilt_deg)
    # the spacing row (left to right in the image), empty when no row was asked for
    truth["row_ids"] = [int(o.prim.id) for o in row if o.prim is not None]
    exposure = float(rng.uniform(0.85, 1.15))
    truth["exposure"] = exposure
    return PointingScene(scene, rig, world2left, truth, exposure)


def _check(scene: Scene, rig: StereoRig, world2left: Transform, person: _Person, tgt: _Obj,
           ids: dict[str, int], eye: str, occlusion: bool) -> tuple[bool, str]:
    """Ray-cast checks of a candidate layout; returns (ok, problem)."""
    assert tgt.prim is not None
    E, F = person.eyes[eye], person.fingertip
    d = _unit(F - E)
    # 1. beyond the fingertip, the ray meets the target first
    t, hit, _, _ = scene.intersect(F + 0.01 * d, d, exclude=[ids["finger"]])
    if int(hit[0]) != tgt.prim.id:
        return False, f"the pointing ray meets object {int(hit[0])} before the target"
    # 2. the eye sees the fingertip: the segment eye -> fingertip is clear
    t, hit, _, _ = scene.intersect(E + 0.003 * d, d)
    # (grazing the pointing hand's own knuckles, within 9 cm of the tip, is allowed)
    if not (int(hit[0]) in (ids["finger"], ids["hand"]) and t[0] > np.linalg.norm(F - E) - 0.09) and \
            not t[0] > np.linalg.norm(F - E):
        return False, "the line of sight from the eye to the fingertip is blocked"
    # 3. both cameras see the eyes, the fingertip and the target
    CL, CR = _camera_centres(rig, world2left)
    pts = [person.eyes["right"], person.eyes["left"], F, tgt.position]
    for p in pts:
        if not _in_both(rig, world2left, p, 12):
            return False, "eye, fingertip or target outside a view"
    if not _in_both(rig, world2left, person.face_outline, 4):
        return False, "face not wholly inside both views"
    for C in (CL, CR):
        for name in ("right", "left"):
            if not _sees(scene, C, person.eyes[name], {ids["head"]}):
                return False, "an eye is hidden from a camera"
        dist = float(np.linalg.norm(F - C))
        t, hit, _, _ = scene.intersect(C, F - C)
        if not (int(hit[0]) in (ids["finger"], ids["hand"]) and dist - 0.1 < t[0] < dist + 0.02):
            return False, "the fingertip is hidden from a camera"
        t, hit, _, _ = scene.intersect(C, tgt.position - C)
        if int(hit[0]) != tgt.prim.id:
            return False, "the target is hidden from a camera"
    if not occlusion:
        # the face region (its border, slightly inside) is not covered by the arm
        # (a pointing hand may overlap the face's edge, as happens when people point at
        # something next to the cameras, but not more than a quarter of it)
        core = person.head.pose.t + 0.8 * (person.face_outline - person.head.pose.t)
        seen = [_sees(scene, CL, p, {ids["head"]}, tol=0.03) for p in core[::2]]
        if np.mean(seen) < 0.75 or not _sees(scene, CL, person.head.pose.t + 0.95 * (
                person.eyes["right"] + person.eyes["left"] - 2 * person.head.pose.t) / 2, {ids["head"]}, tol=0.03):
            return False, "the face is partly hidden from the left camera"
    return True, ""


def _truth(scene: Scene, rig: StereoRig, world2left: Transform, person: _Person, tgt: _Obj,
           placed: list[_Obj], ids: dict[str, int], eye: str, arm: str, H: float, tone: str,
           person_pos: NDArray[np.float64], occlusion: bool, head_tilt_deg: float,
           skin_distractors: bool, spacing_m: float, row_gap_m: float | None, sweep: str | None,
           target_distance_m: float | None, rig_height_m: float, rig_tilt_deg: float) -> dict[str, Any]:
    assert tgt.prim is not None
    L = world2left

    def px(p_world: NDArray[np.float64]) -> tuple[list[float], list[float], list[float]]:
        pl = L.apply(p_world)
        return pl.tolist(), rig.left.project(pl).tolist(), rig.right.project(rig.left2right.apply(pl)).tolist()

    eye_m, eye_px, eye_px_r = px(person.eyes[eye])
    ft_m, ft_px, ft_px_r = px(person.fingertip)
    other = "left" if eye == "right" else "right"
    oe_m, oe_px, oe_px_r = px(person.eyes[other])
    outline = rig.left.project(L.apply(person.face_outline))
    x0, y0 = outline.min(axis=0)
    x1, y1 = outline.max(axis=0)
    outline_r = rig.right.project(rig.left2right.apply(L.apply(person.face_outline)))
    xr0, yr0 = outline_r.min(axis=0)
    xr1, yr1 = outline_r.max(axis=0)
    n_w = np.array([0.0, -1.0, 0.0])
    n_l = L.R @ n_w
    floor = [*n_l.tolist(), float(-np.dot(n_l, L.t))]
    objects = []
    for o in sorted(placed, key=lambda q: q.prim.id if q.prim is not None else 0):
        assert o.prim is not None
        objects.append({
            "id": o.prim.id, "label": o.label, "shape": o.shape, "color_name": o.color_name,
            "position_m": L.apply(o.position).tolist(), "size_m": [float(v) for v in o.size],
            "yaw_rad": float(o.yaw), "support": o.support,
            "distance_m": float(np.linalg.norm(L.apply(o.position))),
        })
    tpos = L.apply(tgt.position)
    truth: dict[str, Any] = {
        "family": "pointing",
        "target_id": tgt.prim.id,
        "target_label": tgt.label,
        "target_position_m": tpos.tolist(),
        "target_distance_m": float(np.linalg.norm(tpos)),
        "target_px": rig.left.project(tpos).tolist(),
        "target_px_right": rig.right.project(rig.left2right.apply(tpos)).tolist(),
        "eye": eye,
        "eye_m": eye_m, "eye_px": eye_px, "eye_px_right": eye_px_r,
        "other_eye_m": oe_m, "other_eye_px": oe_px, "other_eye_px_right": oe_px_r,
        "fingertip_m": ft_m, "fingertip_px": ft_px, "fingertip_px_right": ft_px_r,
        "pointing_direction": L.apply_direction(_unit(person.fingertip - person.eyes[eye])).tolist(),
        "face_box": [float(x0), float(y0), float(x1 - x0), float(y1 - y0)],
        "face_box_right": [float(xr0), float(yr0), float(xr1 - xr0), float(yr1 - yr0)],
        "objects": objects,
        "floor": floor,
        "world2left": L.to_dict(),
        "ids": {k: int(v) for k, v in ids.items()},
        "person": {"arm": arm, "height_m": H, "skin_tone": tone,
                   "floor_position_m": L.apply(person_pos).tolist(),
                   "shoulder_m": L.apply(person.shoulder).tolist(),
                   "reach_m": float(np.linalg.norm(person.fingertip - person.shoulder))},
        "options": {"occlusion": bool(occlusion), "head_tilt_deg": float(head_tilt_deg),
                    "skin_distractors": bool(skin_distractors), "spacing_m": float(spacing_m),
                    "row_gap_m": None if row_gap_m is None else float(row_gap_m),
                    "target_distance_m": None if target_distance_m is None else float(target_distance_m)},
        "rig": {"height_m": float(rig_height_m), "tilt_deg": float(rig_tilt_deg),
                "baseline_m": float(rig.baseline)},
        "sweep": sweep,
        "sweep_value": (float(target_distance_m) if sweep == "distance" and target_distance_m is not None
                        else float(row_gap_m) if sweep == "spacing" and row_gap_m is not None else None),
    }
    return truth


def render_scene(ps: PointingScene, seed: int, noise_sigma: float = 2.0, supersample: int = 2
                 ) -> tuple[NDArray[np.uint8], NDArray[np.uint8], Render, Render]:
    """Capture a built scene with the webcam pair (:func:`pointloc.studio.sensors.capture_stereo`).

    Returns the left and right uint8 RGB images and the two noise-free renders (depth, ids).
    """
    return capture_stereo(ps.scene, ps.rig, ps.world2left, noise_sigma=noise_sigma, exposure=ps.exposure,
                          seed=int(seed) + 7919, supersample=supersample)


def generate(seed: int, noise_sigma: float = 2.0, supersample: int = 2, return_renders: bool = False,
             **params: Any) -> Any:
    """One pointing sample: the scene of :func:`build_scene`, captured by the webcam pair.

    Parameters
    ----------
    seed : int
        Seed of the scene and of the sensor noise.
    noise_sigma : float
        Read noise of the webcams, grey levels.
    supersample : int
        Anti-aliasing factor of the renderer (1 = one ray per pixel; 2 = adaptive 2x2 at
        edges, about 20 % dearer).
    return_renders : bool
        Also return the two noise-free :class:`pointloc.studio.render.Render` (depth, object ids).
    **params
        Any parameter of :func:`build_scene` (``target_distance_m``, ``spacing_m``,
        ``row_gap_m``, ``arm``, ``occlusion``, ``head_tilt_deg``, ``skin_distractors``,
        ``rig_seed``, ``image_size``...).

    Returns
    -------
    StereoSample, or (StereoSample, Render, Render) with ``return_renders``
        ``path=None``; ``truth`` as described in the module docstring.
    """
    import inspect

    known = set(inspect.signature(build_scene).parameters) - {"seed"}
    unknown = sorted(set(params) - known)
    if unknown:
        raise InputError(f"unknown pointing parameter(s) {', '.join(unknown)}; known: "
                         f"noise_sigma, supersample, return_renders, {', '.join(sorted(known))}")
    ps = build_scene(seed, **params)
    left, right, rl, rr = render_scene(ps, seed, noise_sigma, supersample)
    sample = StereoSample(f"pointing-{seed}", None, left, right, ps.rig, ps.truth)
    return (sample, rl, rr) if return_renders else sample


def haar_face_check(samples: list[StereoSample], min_iou: float = 0.3, scale_factor: float = 1.1,
                    min_neighbors: int = 3) -> list[bool]:
    """Whether OpenCV's frontal-face Haar cascade finds each sample's face in the left image.

    A face counts as found when a detection overlaps the truth ``face_box`` with an
    intersection-over-union of at least ``min_iou``. This is the studio's realism check of the
    face texture (the report detected faces with this cascade).

    Parameters
    ----------
    samples : list of StereoSample
        Pointing samples (with ``truth["face_box"]``).
    min_iou : float
        Smallest overlap accepted.
    scale_factor, min_neighbors
        ``cv2.CascadeClassifier.detectMultiScale`` parameters (OpenCV's defaults).

    Returns
    -------
    list of bool
        One flag per sample.
    """
    import cv2

    cascade = cv2.CascadeClassifier(cv2.data.haarcascades + "haarcascade_frontalface_default.xml")
    out = []
    for s in samples:
        grey = cv2.cvtColor(s.left, cv2.COLOR_RGB2GRAY)
        faces = cascade.detectMultiScale(grey, scaleFactor=scale_factor, minNeighbors=min_neighbors)
        bx, by, bw, bh = s.truth["face_box"]
        best = 0.0
        for x, y, w, h in faces:
            ix = max(0.0, min(x + w, bx + bw) - max(x, bx))
            iy = max(0.0, min(y + h, by + bh) - max(y, by))
            inter = ix * iy
            best = max(best, inter / (w * h + bw * bh - inter))
        out.append(bool(best >= min_iou))
    return out
