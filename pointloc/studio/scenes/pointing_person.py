"""The person of the ``pointing`` studio family (:mod:`pointloc.studio.scenes.pointing`): skin
tones and clothes, the face texture on the head (from scikit-image's astronaut photograph),
and the articulated body pointing with a straight arm (:func:`_build_person`).

World frame: origin on the floor, x right, y down, z forward; metres. Colours are sRGB 0-255
(converted to linear RGB by :func:`_lin`).
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ...errors import DegenerateError, InputError
from ...transforms import Transform, rotation_x, rotation_y, rotation_z
from ..render import Box, Capsule, Cylinder, Ellipsoid, Material, Primitive, srgb_to_linear

# --------------------------------------------------------------------------------------------
# palettes (sRGB 0..255; converted to linear albedo for the renderer)
# --------------------------------------------------------------------------------------------
#: Skin tones (sRGB) from light to dark, as photographed under white light.
SKIN_TONES: dict[str, tuple[int, int, int]] = {
    "light": (236, 200, 176),
    "fair": (226, 184, 152),
    "medium": (208, 160, 124),
    "olive": (190, 142, 104),
    "tan": (168, 120, 86),
    "brown": (140, 96, 66),
}

_CLOTHES = [(40, 60, 110), (120, 30, 40), (60, 90, 60), (90, 90, 95), (30, 30, 35), (150, 150, 155),
            (200, 170, 60), (70, 40, 90), (20, 90, 120), (160, 60, 30)]
_TROUSERS = [(30, 35, 60), (40, 40, 42), (70, 60, 50), (90, 95, 110), (20, 20, 25)]

#: Region of the astronaut portrait (x0, y0, x1, y1) pixels kept as the head texture.
FACE_TEXTURE_BOX: tuple[int, int, int, int] = (150, 12, 304, 188)
# astronaut-image pixels (x, y): the person's right eye is on the image's left
_EYE_RIGHT_ASTRO = (202.0, 100.0)
_EYE_LEFT_ASTRO = (247.0, 103.0)
# face region of the astronaut image (OpenCV's Haar cascade box on the original portrait)
_FACE_BOX_ASTRO = (177.0, 66.0, 95.0, 95.0)
_HEAD_UV_SPAN_DEG = (190.0, 150.0)


def _lin(rgb255: ArrayLike) -> tuple[float, float, float]:
    """Linear albedo (3 floats) of an sRGB colour given as 0..255 integers."""
    c = srgb_to_linear(np.asarray(rgb255, float) / 255.0)
    return (float(c[0]), float(c[1]), float(c[2]))


# --------------------------------------------------------------------------------------------
# face texture
# --------------------------------------------------------------------------------------------
@lru_cache(maxsize=1)
def _astronaut_head() -> NDArray[np.uint8]:
    """The astronaut portrait cropped to the head, with the studio backdrop replaced by hair
    (above the ears) and skin (below), so that no grey backdrop shows on the head's sides."""
    from ...datasets import astronaut

    img = astronaut().astype(np.float64)
    x0, y0, x1, y1 = FACE_TEXTURE_BOX
    crop = img[y0:y1, x0:x1].copy()
    h, w = crop.shape[:2]
    yy, xx = np.mgrid[0:h, 0:w]
    X, Y = xx + x0, yy + y0
    sat = crop.max(axis=2) - crop.min(axis=2)
    val = crop.max(axis=2)
    # inner face ellipse (eyes, teeth and their whites are kept whatever their colour)
    inner = ((X - 225.0) / 52.0) ** 2 + ((Y - 122.0) / 66.0) ** 2 <= 1.0
    backdrop = (sat < 38) & (val > 120) & ~inner
    hair = np.median(img[30:60, 200:260].reshape(-1, 3), axis=0)
    skin = np.median(img[120:135, 180:195].reshape(-1, 3), axis=0)
    # grow the backdrop mask a little so its anti-aliased fringe goes too
    import cv2

    backdrop = cv2.dilate(backdrop.astype(np.uint8), np.ones((5, 5), np.uint8)).astype(bool) & ~inner
    fill = np.where((Y < 128)[:, :, None], hair, skin)
    crop[backdrop] = fill[backdrop]
    out = cv2.GaussianBlur(crop, (0, 0), 0.6)
    out[~backdrop] = crop[~backdrop]
    return np.clip(np.rint(out), 0, 255).astype(np.uint8)


def face_texture(skin_tone: str = "light") -> tuple[NDArray[np.uint8], tuple[float, float, float]]:
    """Head texture (H, W, 3) uint8 sRGB tinted toward ``skin_tone``, and the hair albedo (linear).

    The astronaut's own skin is close to ``"fair"``; other tones scale the texture channel-wise
    (in linear light) by the ratio of the tone to her skin colour, hair and eyes included, so
    that face and hands match.
    """
    if skin_tone not in SKIN_TONES:
        raise InputError(f"skin_tone must be one of {', '.join(SKIN_TONES)}, got {skin_tone!r}")
    head = _astronaut_head()
    ref = np.median(head[108 - 12:123 - 12, 180 - 150:195 - 150].reshape(-1, 3), axis=0)
    gain = srgb_to_linear(np.asarray(SKIN_TONES[skin_tone], float) / 255.0) / srgb_to_linear(ref / 255.0)
    lin = srgb_to_linear(head.astype(np.float32) / 255.0) * gain.astype(np.float32)
    tex = np.clip(np.rint(255.0 * np.power(np.clip(lin, 0, 1), 1 / 2.2)), 0, 255).astype(np.uint8)
    hair = np.median(tex[5:40, 60:100].reshape(-1, 3), axis=0)
    return tex, _lin(hair)


def _astro_to_texture(xy: ArrayLike) -> NDArray[np.float64]:
    """Astronaut-image pixel coordinates (N, 2) to head-texture pixel coordinates (N, 2)."""
    return np.asarray(xy, float).reshape(-1, 2) - np.array(FACE_TEXTURE_BOX[:2], float)


# --------------------------------------------------------------------------------------------
# small geometry helpers
# --------------------------------------------------------------------------------------------
def _unit(v: ArrayLike) -> NDArray[np.float64]:
    v = np.asarray(v, float)
    n = np.linalg.norm(v)
    if n < 1e-12:
        raise DegenerateError("zero-length direction")
    return v / n


def _frame_y(axis: ArrayLike, hint: ArrayLike = (1.0, 0.0, 0.0)) -> NDArray[np.float64]:
    """Rotation (3, 3) whose local y axis is ``axis`` (and local x as close to ``hint`` as possible)."""
    y = _unit(axis)
    x = np.asarray(hint, float) - np.dot(hint, y) * y
    if np.linalg.norm(x) < 1e-6:
        alt = np.array([0.0, 0.0, 1.0]) if abs(y[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
        x = alt - np.dot(alt, y) * y
    x = _unit(x)
    z = np.cross(x, y)
    return np.column_stack([x, y, z])


def _capsule(a: NDArray[np.float64], b: NDArray[np.float64], radius: float, label: str,
             material: Material) -> Capsule:
    """Capsule whose end-sphere centres are the points ``a`` and ``b`` (world, m)."""
    axis = b - a
    return Capsule(label=label, material=material, pose=Transform(_frame_y(axis), (a + b) / 2),
                   radius=float(radius), length=float(np.linalg.norm(axis)))


def _two_link(shoulder: NDArray[np.float64], wrist: NDArray[np.float64], a: float, b: float,
              bend: NDArray[np.float64]) -> NDArray[np.float64]:
    """Elbow position (3,) of a two-link arm from ``shoulder`` to ``wrist`` with segment lengths
    ``a`` and ``b``, bent toward the direction ``bend``."""
    v = wrist - shoulder
    D = float(np.linalg.norm(v))
    if D > a + b + 1e-9 or D < abs(a - b) - 1e-9:
        raise DegenerateError(f"arm cannot reach: distance {D:.3f} m, segments {a:.3f} + {b:.3f} m")
    e = v / D
    cos_al = np.clip((a * a + D * D - b * b) / (2 * a * D), -1.0, 1.0)
    n = bend - np.dot(bend, e) * e
    n = _unit(n) if np.linalg.norm(n) > 1e-6 else _unit(np.cross(e, [0.0, 0.0, 1.0]))
    return shoulder + a * cos_al * e + a * np.sqrt(1 - cos_al ** 2) * n


# --------------------------------------------------------------------------------------------
# the person
# --------------------------------------------------------------------------------------------
@dataclass
class _Person:
    """Geometry of the person (world frame) and the primitives that draw it."""

    prims: dict[str, Primitive]
    head: Ellipsoid
    eyes: dict[str, NDArray[np.float64]]
    face_outline: NDArray[np.float64]  # (N, 3) world points of the face region's border
    fingertip: NDArray[np.float64]
    shoulder: NDArray[np.float64]
    finger_dir: NDArray[np.float64]


def _person_frame(position: NDArray[np.float64], yaw: float) -> Transform:
    """body2world: body x = the person's left, y down, z backward (faces -z when yaw = 0)."""
    return Transform(rotation_y(yaw), position)


def _head(body2world: Transform, H: float, s: float, skin_tone: str, head_yaw: float,
          head_tilt: float, head_pitch: float) -> tuple[Ellipsoid, dict[str, NDArray[np.float64]], NDArray[np.float64]]:
    tex, hair = face_texture(skin_tone)
    radii = (0.079 * s, 0.106 * s, 0.096 * s)
    centre_b = np.array([0.0, -(H - radii[1]), 0.0])
    R_b = rotation_y(head_yaw) @ rotation_z(head_tilt) @ rotation_x(head_pitch)
    pose = body2world @ Transform(R_b, centre_b)
    head = Ellipsoid(label="head", material=Material(hair, tex), pose=pose, radii=radii,
                     uv_span_deg=_HEAD_UV_SPAN_DEG)
    size = (tex.shape[1], tex.shape[0])
    eyes = {
        "right": head.surface_point_from_pixel(_astro_to_texture(_EYE_RIGHT_ASTRO)[0], size),
        "left": head.surface_point_from_pixel(_astro_to_texture(_EYE_LEFT_ASTRO)[0], size),
    }
    fx, fy, fw, fh = _FACE_BOX_ASTRO
    k = np.linspace(0.0, 1.0, 13)
    border = np.concatenate([
        np.column_stack([fx + k * fw, np.full_like(k, fy)]),
        np.column_stack([np.full_like(k, fx + fw), fy + k * fh]),
        np.column_stack([fx + k * fw, np.full_like(k, fy + fh)]),
        np.column_stack([np.full_like(k, fx), fy + k * fh]),
    ])
    outline = head.surface_point_from_pixel(_astro_to_texture(border), size)
    return head, eyes, outline


def _build_person(rng: np.random.Generator, position: NDArray[np.float64], yaw: float, H: float,
                  skin_tone: str, arm: str, eye: str, target: NDArray[np.float64],
                  head_yaw: float, head_tilt: float, head_pitch: float, occlusion: bool,
                  bend_k: float) -> _Person:
    """The person, with the pointing arm aimed from ``eye`` at ``target`` (world, m)."""
    s = H / 1.72
    b2w = _person_frame(position, yaw)
    skin = Material(_lin(SKIN_TONES[skin_tone]), "noise", 0.01, 0.05, int(rng.integers(1 << 30)),
                    tuple(0.85 * c for c in _lin(SKIN_TONES[skin_tone])))
    shirt_c = _lin(_CLOTHES[int(rng.integers(len(_CLOTHES)))])
    tex_kind = [None, "stripes", "checker", "noise"][int(rng.integers(4))]
    shirt = Material(shirt_c, tex_kind, float(rng.uniform(0.02, 0.05)), 0.0, int(rng.integers(1 << 30)),
                     tuple(min(1.0, 0.3 + 0.7 * c) if tex_kind == "stripes" else 0.55 * c for c in shirt_c))
    trousers = Material(_lin(_TROUSERS[int(rng.integers(len(_TROUSERS)))]), "noise", 0.03, 0.0,
                        int(rng.integers(1 << 30)))
    shoes = Material(_lin((30, 28, 26)), None, 0.05, 0.3)

    head, eyes, outline = _head(b2w, H, s, skin_tone, head_yaw, head_tilt, head_pitch)
    prims: dict[str, Primitive] = {"head": head}
    hip_y = -0.52 * H
    sh_y = -0.832 * H
    neck_top = -(H - head.radii[1]) + 0.6 * head.radii[1]  # body y of the neck's top
    neck_bot = sh_y + 0.02
    neck_h = max(0.04, neck_bot - neck_top)
    prims["neck"] = Cylinder(label="neck", material=skin, radius=0.045 * s, height=neck_h,
                             pose=b2w @ Transform(np.eye(3), [0.0, (neck_top + neck_bot) / 2, 0.0]))
    torso_h = hip_y - sh_y + 0.06
    prims["torso"] = Box(label="torso", material=shirt, size=(0.36 * s, torso_h, 0.21 * s),
                         pose=b2w @ Transform(np.eye(3), [0.0, sh_y + torso_h / 2 - 0.01, 0.0]))
    for side, sx in (("left", 1.0), ("right", -1.0)):
        hip = b2w.apply([sx * 0.09 * s, hip_y + 0.05, 0.0])
        ankle = b2w.apply([sx * 0.10 * s, -0.09, 0.0])
        prims[f"leg_{side}"] = _capsule(hip, ankle, 0.072 * s, "leg", trousers)
        prims[f"shoe_{side}"] = Box(label="shoe", material=shoes, size=(0.10 * s, 0.07, 0.26 * s),
                                    pose=b2w @ Transform(np.eye(3), [sx * 0.10 * s, -0.035, -0.05 * s]))

    a_len, b_len = 0.29 * s, 0.255 * s
    finger_len, finger_r = 0.075 * s, 0.0085 * s
    hand_r = (0.042 * s, 0.048 * s, 0.024 * s)
    down = np.array([0.0, 1.0, 0.0])
    forward = b2w.apply_direction([0.0, 0.0, -1.0])
    left_dir = b2w.apply_direction([1.0, 0.0, 0.0])

    def shoulder_of(side: str) -> NDArray[np.float64]:
        sx = 1.0 if side == "left" else -1.0
        return b2w.apply([sx * 0.185 * s, sh_y + 0.045 * s, 0.0])

    # -- pointing arm: the fingertip on the eye -> target ray, at arm's length --
    E = eyes[eye]
    d = _unit(target - E)
    S = shoulder_of(arm)
    arm_out = -left_dir if arm == "right" else left_dir
    if np.dot(d, forward) < -0.2 or np.dot(d, arm_out) < -0.35:
        raise DegenerateError("the target is behind the person or across the body")
    # the finger is aimed along the ray but tilted up a little from its base, and the wrist is
    # bent so that hand and forearm lie below the line of sight, which grazes the fingertip
    # over the knuckles as when people point
    perp = down - np.dot(down, d) * d
    perp = _unit(perp) if np.linalg.norm(perp) > 1e-6 else _unit(np.cross(d, left_dir))
    u_f = _unit(d - 0.18 * perp)
    u_h = _unit(d - 0.7 * perp)
    hand_len = 2 * hand_r[1] * 0.9
    c_vec = finger_len * u_f + hand_len * u_h  # wrist -> fingertip
    W0 = E - c_vec
    reach = bend_k * (a_len + b_len)
    m = W0 - S
    bq = float(np.dot(d, m))
    disc = bq * bq - (float(np.dot(m, m)) - reach * reach)
    if disc < 0:
        raise DegenerateError("the pointing ray passes out of the arm's reach")
    s_ray = -bq + np.sqrt(disc)
    if s_ray <= 0.05:
        raise DegenerateError("the fingertip would be behind the eye")
    if s_ray > float(np.linalg.norm(target - E)) - 0.25:
        raise DegenerateError("the target is within arm's reach (it would be touched, not pointed at)")
    F = E + s_ray * d
    W = W0 + s_ray * d
    side_out = -left_dir if arm == "right" else left_dir
    elbow = _two_link(S, W, a_len, b_len, _unit(down + 0.6 * side_out))
    prims["upper_arm"] = _capsule(S, elbow, 0.045 * s, "upper_arm", shirt)
    prims["forearm"] = _capsule(elbow, W, 0.035 * s, "forearm", shirt if rng.random() < 0.5 else skin)
    hand_c = W + 0.5 * hand_len * u_h
    prims["hand"] = Ellipsoid(label="hand", material=skin, radii=hand_r,
                              pose=Transform(_frame_y(u_h, side_out), hand_c))
    prims["finger"] = _capsule(F - (finger_len - finger_r) * u_f, F - finger_r * u_f, finger_r, "finger", skin)

    # -- the other arm: hanging, or (occlusion) its hand over the lower face --
    other = "left" if arm == "right" else "right"
    S2 = shoulder_of(other)
    out2 = left_dir if other == "left" else -left_dir
    if occlusion:
        face_fwd = head.pose.apply_direction([0.0, 0.0, -1.0])
        hand2 = head.pose.t + (head.radii[2] + 0.03) * face_fwd + 0.055 * s * down + 0.01 * out2
        W2 = hand2 + 0.06 * s * down + 0.02 * face_fwd
        D2 = float(np.linalg.norm(W2 - S2))
        if D2 > a_len + b_len - 1e-3:
            W2 = S2 + (a_len + b_len - 1e-3) * _unit(W2 - S2)
        elbow2 = _two_link(S2, W2, a_len, b_len, _unit(down + 0.8 * out2))
        prims["hand_other"] = Ellipsoid(label="hand", material=skin, radii=(0.05 * s, 0.058 * s, 0.024 * s),
                                        pose=Transform(_frame_y(hand2 - W2, out2), hand2))
    else:
        elbow2 = S2 + a_len * _unit(down + 0.12 * out2 + 0.05 * forward)
        W2 = elbow2 + b_len * _unit(down + 0.05 * out2 - 0.15 * forward)
        prims["hand_other"] = Ellipsoid(label="hand", material=skin, radii=hand_r,
                                        pose=Transform(_frame_y(W2 - elbow2, forward), W2 + hand_r[1] * _unit(W2 - elbow2)))
    prims["upper_arm_other"] = _capsule(S2, elbow2, 0.045 * s, "upper_arm", shirt)
    prims["forearm_other"] = _capsule(elbow2, W2, 0.035 * s, "forearm", shirt)
    return _Person(prims, head, eyes, outline, F, S, u_f)
