"""Studio family ``chessboard``: a planar calibration board in seeded poses before the stereo rig.

Chapter 1 (calibration, ``notebooks/01-calibration.ipynb``) calibrates the studio webcams with
Zhang's method from these views; the studio itself is chapter 0 (``notebooks/00-studio.ipynb``).

The board has ``pattern = (9, 6)`` inner corners (10 x 7 squares of ``square_m``, 25 mm by
default) on a white board with a ``border_m`` margin, 4 mm thick. It is held at 0.5 to 1.3 m
in front of the rig (:func:`pointloc.studio.sensors.webcam_rig`, raised by
:func:`pointloc.studio.sensors.place_rig`) with random tilts of up to 35 degrees, always fully
inside both images.

Board frame (OpenCV's object points): corner ``k`` (``i = k % 9``, ``j = k // 9``) is at
``(i * square_m, j * square_m, 0)``; +z points into the board, away from the camera. The
truth lists the corners in this order, which is the order ``cv2.findChessboardCorners``
returns them in: with one odd and one even count the pattern is not symmetric under a half
turn (the corner squares at the two ends of the first row differ in colour), and the board is
built so that OpenCV's first corner is the board-frame origin for every pose generated here
(checked by the tests).
"""
from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from ...camera import StereoRig
from ...errors import InputError
from ...transforms import Transform, rotation_x, rotation_y, rotation_z
from ..render import Box, Light, Material, Plane, Scene, add_room
from ..sensors import capture_stereo, place_rig, webcam_rig

__all__ = ["generate", "board_points", "build_scene", "sample_pose"]

_BLACK = (0.03, 0.03, 0.03)
_WHITE = (0.85, 0.85, 0.83)


def board_points(pattern: tuple[int, int] = (9, 6), square_m: float = 0.025) -> NDArray[np.float64]:
    """Inner-corner object points (N, 3) in the board frame, findChessboardCorners order, m."""
    nx, ny = pattern
    j, i = np.mgrid[0:ny, 0:nx]
    return np.column_stack([i.ravel() * square_m, j.ravel() * square_m, np.zeros(nx * ny)])


def _board_outline(pattern: tuple[int, int], square_m: float, border_m: float) -> NDArray[np.float64]:
    nx, ny = pattern
    x0, x1 = -square_m - border_m, nx * square_m + border_m
    y0, y1 = -square_m - border_m, ny * square_m + border_m
    return np.array([[x0, y0, 0], [x1, y0, 0], [x1, y1, 0], [x0, y1, 0]], float)


def build_scene(board2world: Transform, pattern: tuple[int, int] = (9, 6), square_m: float = 0.025,
                border_m: float = 0.025, seed: int = 0, light: Light | None = None) -> Scene:
    """A room with the chessboard at ``board2world`` (board frame as in the module docstring).

    The squares are one plane (exact procedural checker) lying in the board plane z = 0; the
    white board is a 4 mm box behind it. The square at the board-frame origin's (-x, -y) side is
    black.
    """
    nx, ny = pattern
    s = float(square_m)
    scene = Scene(light=light or Light(direction=(-0.25, 0.7, 1.0), intensity=0.7, ambient=0.35))
    add_room(scene, seed=seed, wall_z=5.0)
    centre = np.array([(nx - 1) * s / 2, (ny - 1) * s / 2, 0.0])
    thick = 0.004
    wb, hb = (nx + 1) * s + 2 * border_m, (ny + 1) * s + 2 * border_m
    back = board2world @ Transform(np.eye(3), centre + [0, 0, 1e-4 + thick / 2])
    scene.add(Box((wb, hb, thick), label="board", pose=back, material=Material(_WHITE)))
    squares = board2world @ Transform(np.eye(3), centre)
    # square (col, row) index = floor((x_board + s) / s): shift the plane-centred coordinates
    offset = (centre[0] + s, centre[1] + s)
    scene.add(Plane(((nx + 1) * s, (ny + 1) * s), label="squares", pose=squares,
                    material=Material(_BLACK, texture="checker", texture_scale=s, color2=_WHITE,
                                      texture_offset=offset)))
    return scene


def sample_pose(rng: np.random.Generator, rig: StereoRig, pattern: tuple[int, int], square_m: float,
                border_m: float, distance_m: tuple[float, float] = (0.5, 1.3), max_tilt_deg: float = 35.0,
                margin_px: float = 12.0) -> Transform:
    """A random ``board2left`` with the whole board inside both images by ``margin_px``."""
    nx, ny = pattern
    centre = np.array([(nx - 1) * square_m / 2, (ny - 1) * square_m / 2, 0.0])
    outline = _board_outline(pattern, square_m, border_m)
    for _ in range(500):
        z = rng.uniform(*distance_m)
        R = (rotation_z(np.radians(rng.uniform(-15, 15)))
             @ rotation_y(np.radians(rng.uniform(-max_tilt_deg, max_tilt_deg)))
             @ rotation_x(np.radians(rng.uniform(-max_tilt_deg, max_tilt_deg))))
        # aim the board centre somewhere in the overlap of the two views
        u = rng.uniform(0.3, 0.7) * rig.left.width
        v = rng.uniform(0.25, 0.75) * rig.left.height
        ray = rig.left.pixel_rays(np.array([u, v]))
        P = ray / ray[2] * z + np.array([rig.baseline / 2, 0.0, 0.0]) * rng.uniform(0.3, 1.0)
        b2l = Transform(R, P - R @ centre)
        if (b2l.R[:, 2] @ b2l.apply(centre)) <= 0.2 * z:
            continue  # seen too obliquely (or from the back)
        ol, orr = rig.project(b2l.apply(outline))
        if rig.left.in_image(ol, margin_px).all() and rig.right.in_image(orr, margin_px).all():
            return b2l
    raise InputError("chessboard: no pose keeps the board inside both images; widen distance_m")


def generate(seed: int, pattern: tuple[int, int] = (9, 6), square_m: float = 0.025,
             border_m: float = 0.025, rig: StereoRig | None = None, rig_seed: int | None = None,
             distance_m: tuple[float, float] = (0.5, 1.3), max_tilt_deg: float = 35.0,
             noise_sigma: float = 2.0, supersample: int = 2, rig_height_m: float = 1.2,
             rig_tilt_deg: float = 15.0, return_renders: bool = False) -> Any:
    """One stereo view of the chessboard in a seeded random pose.

    Parameters
    ----------
    seed : int
        Seed of the pose, lighting and noise.
    pattern : (int, int)
        Inner corners (columns, rows); one odd and one even count.
    square_m, border_m : float
        Square size and white margin, metres.
    rig : StereoRig, optional
        The stereo webcams; default ``webcam_rig(seed=rig_seed)`` (the same rig for every sample
        of a dataset, as calibration needs).
    distance_m : (float, float)
        Range of distances of the board centre, metres.
    max_tilt_deg : float
        Largest tilt about the board's x and y axes, degrees.
    noise_sigma, supersample : float, int
        Passed to :func:`pointloc.studio.sensors.capture_stereo`.
    return_renders : bool
        Also return the two noise-free :class:`pointloc.studio.render.Render` (object ids,
        depth) as ``(sample, render_left, render_right)``.
    rig_height_m, rig_tilt_deg : float
        Rig placement in the room (:func:`pointloc.studio.sensors.place_rig`).

    Returns
    -------
    pointloc.datasets.StereoSample
        Truth keys: ``pattern``, ``square_m``, ``border_m``, ``board2left`` {R, t},
        ``object_points_m`` (N, 3) board frame, ``left_px``, ``right_px`` (N, 2) true
        projections in findChessboardCorners order, ``world2left``.
    """
    from ...datasets import StereoSample

    pattern = (int(pattern[0]), int(pattern[1]))
    if min(pattern) < 2 or (pattern[0] % 2) == (pattern[1] % 2):
        raise InputError(f"chessboard pattern needs >= 2 corners and one odd, one even count, got {pattern}")
    if not (square_m > 0 and border_m >= 0):
        raise InputError(f"chessboard square_m must be > 0 and border_m >= 0, got {square_m}, {border_m}")
    rig = rig if rig is not None else webcam_rig(seed=rig_seed)
    rng = np.random.default_rng([seed, 7321])
    b2l = sample_pose(rng, rig, pattern, square_m, border_m, distance_m, max_tilt_deg)
    world2left = place_rig(rig_height_m, rig_tilt_deg, position=(-rig.baseline / 2, 0.0, 0.0))
    board2world = world2left.inverse() @ b2l
    ld = np.array([rng.uniform(-0.5, 0.5), rng.uniform(0.5, 1.0), rng.uniform(0.6, 1.2)])
    light = Light(direction=tuple(ld), intensity=float(rng.uniform(0.55, 0.8)), ambient=float(rng.uniform(0.25, 0.4)))
    scene = build_scene(board2world, pattern, square_m, border_m, seed=seed, light=light)
    left, right, rend_l, rend_r = capture_stereo(scene, rig, world2left, noise_sigma=noise_sigma,
                                       exposure=float(rng.uniform(0.85, 1.15)), seed=seed,
                                       supersample=supersample)
    obj = board_points(pattern, square_m)
    lp, rp = rig.project(b2l.apply(obj))
    truth = {
        "family": "chessboard",
        "seed": int(seed),
        "pattern": list(pattern),
        "square_m": float(square_m),
        "border_m": float(border_m),
        "board2left": b2l.to_dict(),
        "world2left": world2left.to_dict(),
        "object_points_m": obj.tolist(),
        "left_px": lp.tolist(),
        "right_px": rp.tolist(),
        "units": {"px": "pixels (u, v), (0, 0) = centre of the top-left pixel", "m": "metres"},
    }
    sample = StereoSample(f"chessboard-{seed:04d}", None, left, right, rig, truth)
    return (sample, rend_l, rend_r) if return_renders else sample
