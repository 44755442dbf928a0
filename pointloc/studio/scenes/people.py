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
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np
from numpy.typing import NDArray

from ...datasets import DepthSample
from ...errors import InputError
from ...io import depth_from_units
from ...transforms import Transform, rotation_x, rotation_y
from .. import render as rd
from .people_bodies import _PersonSpec, _person_parts
from .people_layout import _Layout, _layout
from .people_rooms import DISTRACTOR_LABELS, _Ids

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

#: Labels of the primitives of a person (object ``label`` is ``"person<k>/<part>"``).
PERSON_PART_LABELS: tuple[str, ...] = (
    "head", "hair", "neck", "shoulders", "chest", "pelvis", "upper_arm_l", "upper_arm_r",
    "forearm_l", "forearm_r", "hand_l", "hand_r", "thigh_l", "thigh_r", "shin_l", "shin_r",
    "foot_l", "foot_r",
)

_SENSORS = ("d435", "kinect1", "kinect1-real")
_ROOMS = ("room", "corridor")
_CAMERA_MOTIONS = (None, "bump", "sweep")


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


def _check_frame_params(seed: Any, sequence: Any, frame: Any, n_people: Any, room: str, camera_motion: Any,
                        camera_height_m: Any, camera_tilt_deg: Any, walk_prob: Any,
                        room_size_m: Any) -> tuple[float, float] | None:
    """Check :func:`render_frame`'s parameters; returns ``room_size_m`` as (width, depth) in m or None.

    Raises
    ------
    InputError
        The first bad parameter, named.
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
    return room_size


def _check_clutter(clutter: Any) -> None:
    if not isinstance(clutter, (bool, np.bool_)):
        raise InputError(f"clutter must be True or False, got {clutter!r}")


_BodyParts = tuple[_PersonSpec, list[rd.Primitive], list[rd.Primitive], dict[str, Any]]


def _assemble_scene(L: _Layout, light: rd.Light, t: float, first_id: int) -> tuple[rd.Scene, list[_BodyParts]]:
    """The scene of a layout at time ``t`` (s): room, objects, then each person's body and what
    they carry, with object ids from ``first_id`` on. Returns the scene and, per person, (spec,
    body primitives, carried primitives, :func:`_person_parts` info)."""
    scene = rd.Scene(objects=list(L.room.prims), light=light, background=(0.0, 0.0, 0.0))
    for obj in L.objects:
        for p in obj.prims:
            scene.add(p)
    people_parts: list[_BodyParts] = []
    next_id = first_id
    for spec in L.people:
        body, carried, info = _person_parts(spec, t, next_id)
        next_id += len(body) + len(carried)
        for p in body + carried:
            scene.add(p)
        people_parts.append((spec, body, carried, info))
    return scene, people_parts


@dataclass
class _Shot:
    """What the truth of a frame is measured from: the scene, the depth camera (``camera``,
    ``world2cam``), the noise-free render's camera-frame points ``pts`` (H, W, 3) m and
    ``object_id`` (H, W), the floor [a, b, c, d] in the camera frame and the sensor's range (m)."""

    scene: rd.Scene
    camera: Any
    world2cam: Transform
    pts: NDArray[np.float64]
    oid: NDArray[np.int32]
    floor: list[float]
    max_range: float

    def visible_stats(self, prims: list[rd.Primitive]) -> dict[str, Any]:
        """``visible_pixels`` of the primitives and, when any: camera-frame ``centroid`` (3,) m,
        ``box_px`` [u, v, width, height] and ``top_visible_m`` (highest visible point above the floor)."""
        idset = [p.id for p in prims]
        mask = np.isin(self.oid, idset)
        npx = int(mask.sum())
        out: dict[str, Any] = {"visible_pixels": npx}
        if npx:
            P = self.pts[mask]
            c = P.mean(axis=0)
            rows, cols = np.nonzero(mask)
            out["centroid"] = c
            out["box_px"] = [int(cols.min()), int(rows.min()), int(cols.max() - cols.min() + 1),
                             int(rows.max() - rows.min() + 1)]
            out["top_visible_m"] = float((P @ np.asarray(self.floor[:3]) + self.floor[3]).max())
        return out


def _head_seen(shot: _Shot, body: list[rd.Primitive], info: dict[str, Any],
               head_vis_fraction: float) -> tuple[NDArray[np.float64], bool, bool]:
    """The camera-frame top of the head (3,) m, whether it projects into the image, and whether
    it is seen: a ray to the top of the hair hits the person's head or hair, and at least 60 %
    of the head is visible."""
    head_top_c = shot.world2cam.apply(info["head_top_world"])
    uv = shot.camera.project(head_top_c)
    head_in_image = bool(np.all(np.isfinite(uv)) and shot.camera.in_image(uv[None, :])[0])
    head_ids = {p.id for p in body if p.label.endswith(("/head", "/hair"))}
    head_visible = False
    if head_in_image:
        # a ray to the top of the hair is seen on the person's head or hair
        cw = shot.world2cam.inverse()
        d = info["head_top_world"] - cw.t
        tt, hid, _, _ = shot.scene.intersect(cw.t, d + d / np.linalg.norm(d) * 0.02)
        head_visible = bool(hid[0] in head_ids and abs(tt[0] - np.linalg.norm(d)) < 0.05
                            and head_vis_fraction >= 0.6)
    return head_top_c, head_in_image, head_visible


def _person_truth(shot: _Shot, L: _Layout, parts: _BodyParts, vis: tuple[float, float],
                  head_vis: tuple[float, float]) -> dict[str, Any]:
    """The truth entry of one person (see :func:`generate`), from their visibility ``vis``
    (visible fraction, in-image fraction) and that of their head ``head_vis``."""
    spec, body, carried, info = parts
    world2cam = shot.world2cam
    st = shot.visible_stats(body)
    st["visible_fraction"], st["in_image_fraction"] = vis
    foot_w = np.array([info["foot_xz"][0], 0.0, info["foot_xz"][1]])
    foot_c = world2cam.apply(foot_w)
    if "centroid" in st:
        centroid = st["centroid"]
    else:   # nothing visible: the body's centre (half the height above the foot point)
        centroid = world2cam.apply(foot_w + np.array([0.0, -info["top"] / 2, 0.0]))
    vel_c = world2cam.apply_direction(np.array([info["velocity_xz"][0], 0.0, info["velocity_xz"][1]]))
    head_top_c, head_in_image, head_visible = _head_seen(shot, body, info, head_vis[0])
    yaw_c = math.degrees(info["heading"] - L.cam_yaw)
    return {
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
        "head_visible_fraction": _r(head_vis[0], 4),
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
        "in_range": bool(centroid[2] <= shot.max_range),
    }


def _object_truth(shot: _Shot, obj: Any, visible_fraction: float) -> dict[str, Any]:
    """The truth entry of one distractor or piece of furniture (see :func:`generate`)."""
    st = shot.visible_stats(obj.prims)
    st["visible_fraction"] = visible_fraction
    foot_w = np.array([obj.xz[0], 0.0, obj.xz[1]])
    centroid = st["centroid"] if "centroid" in st else shot.world2cam.apply(foot_w + np.array([0, -obj.height / 2, 0]))
    return {
        "label": obj.label,
        "object_ids": [int(p.id) for p in obj.prims],
        "position_m": _r(centroid),
        "floor_position_m": _r(shot.world2cam.apply(foot_w)),
        "height_m": _r(obj.height, 4),
        "visible_pixels": st["visible_pixels"],
        "visible_fraction": _r(st["visible_fraction"], 4),
        "box_px": st.get("box_px"),
        "distance_m": _r(float(np.linalg.norm(centroid)), 4),
    }


def _scene_truth(shot: _Shot, L: _Layout, people_parts: list[_BodyParts], extra: dict[int, Any] | None
                 ) -> tuple[list[dict[str, Any]], list[dict[str, Any]], list[dict[str, Any]]]:
    """Truth entries of the people, the distractors and the furniture of a frame; ``extra``
    (clutter placements, or None for plain frames) adds each person's ``placement``."""
    heads = [[p for p in body if p.label.endswith(("/head", "/hair"))] for _, body, _, _ in people_parts]
    vis_all = _visibility(shot.scene, [body for _, body, _, _ in people_parts] + [o.prims for o in L.objects] + heads,
                          shot.camera, shot.world2cam)
    vis_heads = vis_all[len(people_parts) + len(L.objects):]
    people_truth = []
    for k, parts in enumerate(people_parts):
        people_truth.append(_person_truth(shot, L, parts, vis_all[k], vis_heads[k]))
        if extra is not None:
            spec = parts[0]
            people_truth[-1]["placement"] = extra.get(spec.index, {}).get("placement", "free")
            if spec.index in extra:
                people_truth[-1]["arms"] = extra[spec.index]["arms"]
    dis_truth = []
    furn_truth = []
    for k, obj in enumerate(L.objects):
        entry = _object_truth(shot, obj, vis_all[len(people_parts) + k][0])
        (dis_truth if obj.kind == "distractor" else furn_truth).append(entry)
    return people_truth, dis_truth, furn_truth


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
    room_size = _check_frame_params(seed, sequence, frame, n_people, room, camera_motion, camera_height_m,
                                    camera_tilt_deg, walk_prob, room_size_m)
    sens = _sensor(sensor)
    _check_clutter(clutter)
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
    scene, people_parts = _assemble_scene(L, light, t, ids.next)
    noise_seed = int(np.random.SeedSequence(key + [101, int(frame)]).generate_state(1)[0])
    from .. import sensors

    depth_u16, color, ren = sensors.capture_depth(scene, sens, world2cam, seed=noise_seed, with_color=with_color)
    depth = depth_from_units(depth_u16, intr.depth_scale)
    max_range = float(getattr(sens, "max_range_m", getattr(sens, "max_range", 10.0)))
    floor = _plane_in_camera(world2cam)
    shot = _Shot(scene, camera, world2cam, ren.points_camera(), ren.object_id, floor, max_range)
    people_truth, dis_truth, furn_truth = _scene_truth(shot, L, people_parts, extra if clutter else None)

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
