"""Studio family ``cube``: a 3x3 Rubik's cube on a table before the stereo rig (report Figure 3).

Chapters 1 and 2 (calibration from a known 3D object, sticker-corner features;
``notebooks/01-calibration.ipynb``, ``notebooks/02-feature-detection.ipynb``) use these pairs;
the studio itself is chapter 0 (``notebooks/00-studio.ipynb``).

The cube (57 mm, 19 mm pitch, 16.5 mm stickers on a black body, six sticker colours) rests on a
table, turned about 45 degrees about the vertical so that each webcam sees two vertical faces
and the top. Every sticker corner of the faces both cameras see is ground truth, in the CUBE
frame and with its exact projection into both images.

Cube frame: origin at the cube's centre, axes along its edges, y DOWN (vertical, like the studio
world), so the top face is ``-y``. Face letters: ``U`` (-y, top), ``D`` (+y), ``F`` (-z), ``B``
(+z), ``R`` (+x), ``L`` (-x). With the default yaw the cameras see ``F``, ``R`` and ``U``.
Each face has 3 x 3 stickers numbered row-major as seen from outside the face (rows downward,
columns to the right; for ``U`` "down" is toward ``F``, for ``D`` toward ``B``), and each sticker
four corners in the order top-left, top-right, bottom-right, bottom-left as seen from outside.
Points are listed face by face (in the order of ``truth["faces"]``), sticker by sticker, corner
by corner: index = ``(face_index * 9 + sticker) * 4 + corner``.
"""
from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from ...camera import StereoRig
from ...errors import InputError
from ...transforms import Transform, rotation_y
from ..render import Box, Light, Material, Plane, Scene, add_room
from ..sensors import capture_stereo, place_rig, webcam_rig

__all__ = ["generate", "FACE_NORMALS", "STICKER_COLORS", "sticker_corners", "face_axes"]

#: Outward unit normals of the faces in the cube frame (y down).
FACE_NORMALS: dict[str, tuple[float, float, float]] = {
    "U": (0.0, -1.0, 0.0), "D": (0.0, 1.0, 0.0), "F": (0.0, 0.0, -1.0),
    "B": (0.0, 0.0, 1.0), "R": (1.0, 0.0, 0.0), "L": (-1.0, 0.0, 0.0),
}

#: Linear albedos of the six sticker colours; the solved cube has U white, D yellow, F green,
#: B blue, R red, L orange.
STICKER_COLORS: dict[str, tuple[float, float, float]] = {
    "white": (0.82, 0.82, 0.80), "yellow": (0.85, 0.70, 0.03), "red": (0.55, 0.02, 0.03),
    "orange": (0.90, 0.25, 0.02), "blue": (0.01, 0.09, 0.50), "green": (0.02, 0.42, 0.08),
}
_SOLVED = {"U": "white", "D": "yellow", "F": "green", "B": "blue", "R": "red", "L": "orange"}
_FACE_ORDER = ("U", "D", "F", "B", "R", "L")


def face_axes(face: str) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Outward normal, "right" and "down" unit vectors (3,) of a face as seen from outside."""
    n = np.asarray(FACE_NORMALS[face], float)
    if face == "U":
        down = np.array([0.0, 0.0, -1.0])   # toward F
    elif face == "D":
        down = np.array([0.0, 0.0, 1.0])    # toward B
    else:
        down = np.array([0.0, 1.0, 0.0])
    right = np.cross(down, -n)  # camera convention: x = y cross z with z = viewing direction
    return n, right, down


def sticker_corners(face: str, size_m: float = 0.057, sticker_m: float = 0.0165,
                    lift_m: float = 0.0003) -> NDArray[np.float64]:
    """Corners (9, 4, 3) of a face's stickers in the cube frame, metres (order: module doc)."""
    n, r, d = face_axes(face)
    pitch = size_m / 3
    out = np.empty((9, 4, 3))
    h = sticker_m / 2
    for i in range(3):
        for j in range(3):
            c = n * (size_m / 2 + lift_m) + r * (j - 1) * pitch + d * (i - 1) * pitch
            out[i * 3 + j] = [c - r * h - d * h, c + r * h - d * h, c + r * h + d * h, c - r * h + d * h]
    return out


def _sticker_pose(face: str, centre: NDArray[np.float64]) -> Transform:
    n, r, d = face_axes(face)
    return Transform(np.column_stack([r, d, -n]), centre)


def _add_table(scene: Scene, distance_m: float, table_height_m: float, seed: int) -> None:
    """A wooden table (1.0 x 0.7 m top on four legs) under the cube, ``distance_m`` ahead."""
    top_t = 0.03
    tz = distance_m + 0.1
    wood = Material((0.45, 0.28, 0.14), texture="noise", texture_scale=0.03, seed=seed + 5,
                    color2=(0.30, 0.17, 0.08))
    scene.add(Box((1.0, top_t, 0.7), label="table", material=wood,
                  pose=Transform(np.eye(3), [0.0, -table_height_m + top_t / 2, tz])))
    for sx in (-0.45, 0.45):
        for sz in (-0.3, 0.3):
            hleg = table_height_m - top_t
            scene.add(Box((0.04, hleg, 0.04), label="table", material=wood,
                          pose=Transform(np.eye(3), [sx, -hleg / 2, tz + sz])))


def _sticker_colors(rng: np.random.Generator, scrambled: bool) -> dict[str, list[str]]:
    """Face -> the colour names of its 9 stickers: the centres keep the solved colours, the
    others are a shuffle of 8 of each colour (scrambled) or solved."""
    if scrambled:
        pool = [c for c in STICKER_COLORS for _ in range(8)]
        rng.shuffle(pool)
    colors: dict[str, list[str]] = {}
    k = 0
    for f in _FACE_ORDER:
        row = []
        for s in range(9):
            if s == 4 or not scrambled:
                row.append(_SOLVED[f])
            else:
                row.append(pool[k])
                k += 1
        colors[f] = row
    return colors


def _add_stickers(scene: Scene, cube2world: Transform, colors: dict[str, list[str]], size_m: float,
                  sticker_m: float) -> tuple[dict[str, list[int]], dict[str, NDArray[np.float64]]]:
    """Add the 54 stickers; returns face -> their 9 object ids, and face -> their corners (9, 4, 3)
    in the cube frame (m)."""
    sticker_ids: dict[str, list[int]] = {}
    corners: dict[str, NDArray[np.float64]] = {}
    for f in _FACE_ORDER:
        cs = sticker_corners(f, size_m, sticker_m)
        corners[f] = cs
        ids = []
        for s in range(9):
            c = cs[s].mean(axis=0)
            mat = Material(STICKER_COLORS[colors[f][s]], specular=0.15)
            ids.append(scene.add(Plane((sticker_m, sticker_m), label=f"sticker-{f}{s}", material=mat,
                                       pose=cube2world @ _sticker_pose(f, c))))
        sticker_ids[f] = ids
    return sticker_ids, corners


def _faces_seen(cube2cams: tuple[Transform, ...], size_m: float) -> list[str]:
    """The faces every camera (``cube2cam`` each) sees from the outside."""
    faces = []
    for f in _FACE_ORDER:
        n = np.asarray(FACE_NORMALS[f])
        fc = n * size_m / 2
        ok = True
        for c2c in cube2cams:
            cam_in_cube = c2c.inverse().t
            ok &= bool(np.dot(n, cam_in_cube - fc) > 0)
        if ok:
            faces.append(f)
    return faces


def generate(seed: int, size_m: float = 0.057, sticker_m: float = 0.0165, scrambled: bool = True,
             yaw_deg: float | None = None, distance_m: float = 0.45, rig: StereoRig | None = None,
             rig_seed: int | None = None, table_height_m: float = 0.74, rig_above_m: float = 0.25,
             noise_sigma: float = 2.0, supersample: int = 2,
             return_renders: bool = False) -> Any:
    """One stereo view of the Rubik's cube on the table.

    Parameters
    ----------
    seed : int
        Seed of the cube's yaw and placement, sticker colours, light and noise.
    size_m, sticker_m : float
        Cube edge and sticker edge, metres (pitch ``size_m / 3``).
    scrambled : bool
        Random sticker colours (9 of each colour, centres keep the solved colours); False
        gives a solved cube.
    yaw_deg : float, optional
        Turn of the cube about the vertical, degrees; default ``45 +- 8`` (seeded).
    distance_m : float
        Horizontal distance from the rig to the cube, metres.
    rig : StereoRig, optional
        Default ``webcam_rig(seed=rig_seed)``.
    table_height_m, rig_above_m : float
        Table-top height above the floor and rig height above the table top, metres.
    noise_sigma, supersample : float, int
        Passed to :func:`pointloc.studio.sensors.capture_stereo`.
    return_renders : bool
        Also return the two noise-free :class:`pointloc.studio.render.Render` (object ids,
        depth) as ``(sample, render_left, render_right)``.

    Returns
    -------
    pointloc.datasets.StereoSample
        Truth keys: ``world_points_m`` (N, 3) sticker corners in the cube frame, ``left_px``,
        ``right_px`` (N, 2) their true projections, ``points_left_m`` (N, 3) in the left
        camera frame, ``faces``, ``face``/``sticker``/``corner`` (N,) labels, ``sticker_colors``
        (per face, 9 names), ``sticker_ids`` (per face, 9 object ids), ``cube_id``,
        ``cube2left``, ``cube2world``, ``world2left`` {R, t}, ``size_m``, ``sticker_m``.
    """
    from ...datasets import StereoSample

    if not (0 < sticker_m < size_m / 3):
        raise InputError(f"cube sticker_m must be in (0, size_m / 3), got {sticker_m}")
    rig = rig if rig is not None else webcam_rig(seed=rig_seed)
    rng = np.random.default_rng([seed, 4151])
    yaw = np.radians(45.0 + rng.uniform(-8, 8) if yaw_deg is None else yaw_deg)
    # rig centred on x = 0, looking down at the cube
    cam_h = table_height_m + rig_above_m
    tilt = np.degrees(np.arctan2(rig_above_m + size_m / 2, distance_m)) + rng.uniform(-2, 2)
    world2left = place_rig(cam_h, tilt, position=(-rig.baseline / 2, 0.0, 0.0))
    centre = np.array([rng.uniform(-0.02, 0.02), -table_height_m - size_m / 2,
                       distance_m + rng.uniform(-0.03, 0.03)])
    cube2world = Transform(rotation_y(yaw), centre)
    ld = np.array([rng.uniform(-0.6, 0.6), 1.0, rng.uniform(0.2, 0.9)])
    scene = Scene(light=Light(direction=tuple(ld), intensity=float(rng.uniform(0.55, 0.75)),
                              ambient=float(rng.uniform(0.28, 0.4))), background=(0.5, 0.5, 0.5))
    add_room(scene, seed=seed, wall_z=distance_m + 1.5)
    _add_table(scene, distance_m, table_height_m, seed)
    cube_id = scene.add(Box((size_m,) * 3, label="cube", pose=cube2world,
                            material=Material((0.015, 0.015, 0.015), specular=0.25)))
    colors = _sticker_colors(rng, scrambled)
    sticker_ids, corners = _add_stickers(scene, cube2world, colors, size_m, sticker_m)
    left, right, rend_l, rend_r = capture_stereo(scene, rig, world2left, noise_sigma=noise_sigma,
                                       exposure=float(rng.uniform(0.9, 1.1)), seed=seed,
                                       supersample=supersample)
    # faces that both cameras see from the outside
    cube2left = world2left @ cube2world
    cube2right = rig.left2right @ cube2left
    faces = _faces_seen((cube2left, cube2right), size_m)
    pts = np.concatenate([corners[f].reshape(-1, 3) for f in faces]) if faces else np.zeros((0, 3))
    p_left = cube2left.apply(pts) if len(pts) else pts
    lp, rp = rig.project(p_left) if len(pts) else (pts[:, :2], pts[:, :2])
    truth = {
        "family": "cube",
        "seed": int(seed),
        "size_m": float(size_m),
        "sticker_m": float(sticker_m),
        "faces": faces,
        "world_points_m": pts.tolist(),
        "points_left_m": p_left.tolist(),
        "left_px": lp.tolist(),
        "right_px": rp.tolist(),
        "face": [f for f in faces for _ in range(36)],
        "sticker": [s for _ in faces for s in range(9) for _ in range(4)],
        "corner": [c for _ in faces for _ in range(9) for c in range(4)],
        "sticker_colors": colors,
        "sticker_ids": sticker_ids,
        "cube_id": int(cube_id),
        "cube2left": cube2left.to_dict(),
        "cube2world": cube2world.to_dict(),
        "world2left": world2left.to_dict(),
        "units": {"px": "pixels (u, v), (0, 0) = centre of the top-left pixel", "m": "metres",
                  "frame": "world_points_m in the cube frame (centre, y down)"},
    }
    sample = StereoSample(f"cube-{seed:04d}", None, left, right, rig, truth)
    return (sample, rend_l, rend_r) if return_renders else sample
