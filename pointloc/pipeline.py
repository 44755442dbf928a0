"""Pipelines (chapters chained): :func:`locate`, the object a person points at, in 3D.

``pointloc locate`` (``pointloc/cli/locate.py``) calls :func:`locate_files`; notebooks 02 and 03
and ``pointloc bench`` (:mod:`pointloc.bench_locate`) call :func:`locate`.

Stages (:data:`STAGES`, each timed in ``timing_ms`` and kept in ``LocateResult.stages``), each a
plain function of its chapter's module, called in order once each:

1. ``face_eye``: the face and the line-of-sight eye in the left image (chapter 2,
   :func:`pointloc.features.detect_face_and_eye`: MTCNN and its eye landmark, refined to the
   iris);
2. ``hand``: skin model from the face, the pointing hand and its 2D fingertip (chapter 2,
   :func:`pointloc.fingertip.detect_hand_and_fingertip`);
3. ``rectify``: the pair's rectification (chapter 3, :func:`pointloc.los.stereo_view`, maps
   cached per rig; the images are warped tile by tile where the later stages read them,
   :class:`pointloc.los.RectifiedImage`, so their cost is in those stages);
4. ``eye_3d``: the eye matched along its row (chapter 5's
   :func:`pointloc.depth.match_along_epipolar`, :func:`pointloc.hands.eye_3d`);
5. ``fingertip_3d``: the fingertip in the right image and in 3D (:func:`pointloc.hands.fingertip_3d`:
   the end at arm's length from the eye; a finger pointing at the cameras found in depth or from
   the object pointed through the hand); a fingertip behind the body or out of reach belongs to
   a skin-coloured wall, floor or piece of furniture, and the next skin blob is tried;
6. ``ray``: the 3D line of sight (chapter 3, :func:`pointloc.los.line_of_sight_3d`);
7. ``first_object``: the first object the ray meets in the stereo depth, or the first object on
   the 2D line (:func:`pointloc.los_target.first_object`);
8. ``triangulate``: the target's centre on the ray, or from the blob's own stereo
   (:func:`pointloc.los_target.target_centre`), its pixels, disparity and distance.

The settings are one :class:`LocateConfig`.

A scene without a face, an eye, a hand or a target is a normal result with that ``status``;
images that are not (H, W, 3) uint8 or a rig whose image size differs from the images raise
:class:`pointloc.errors.InputError`.
"""
from __future__ import annotations

import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field, fields, replace
from typing import Any, Literal

import cv2
import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import features as feat
from . import fingertip as fing
from . import hands, los, los_target, skin
from .camera import StereoRig
from .errors import DegenerateError, InputError

__all__ = ["LocateConfig", "LocateResult", "locate", "locate_files", "evaluate_locate", "evaluate_pixel",
           "feature_table", "STATUSES", "STAGES", "RIGHT_TARGET_MAX_ERROR_M"]

#: Every status :func:`locate` can return.
STATUSES = ("ok", "no-face", "no-eye", "no-hand", "no-target")


@dataclass
class LocateResult:
    """Result of :func:`locate` (JSON via :meth:`to_dict`).

    Attributes
    ----------
    status : str
        One of :data:`STATUSES`.
    face : (4,) int ``[x, y, w, h]`` or None, left image
    eye, fingertip : (2,) float (u, v) or None, left image
    eye_right, fingertip_right : (2,) or None, right image
    eye_m, fingertip_m : (3,) metres or None, left camera frame
    target : dict or None
        ``pixel`` [u, v] (object centroid, left), ``pixel_right``, ``disparity_px``,
        ``position_m`` [X, Y, Z] (object centre, left camera frame), ``distance_m`` (from the
        left camera), ``label`` ("<colour> <shape>"), ``color``, ``shape``, ``method``
        ("3d" or "2d": which line of sight chose it; "hull": the object pointed through the hand,
        :func:`pointloc.hands.fingertip_by_hull`), ``box`` [x, y, w, h], ``color_rgb`` (the
        blob's median colour), ``position_source`` ("ray": the line of sight's point at the
        blob centroid, "stereo": the blob's own stereo centre, or "hit": the ray's point at its
        hit pushed on, with ``object_behind_m``), ``position_ray_m`` and
        ``position_stereo_m`` (both estimates; the latter None when the blob is not matched).
    timing_ms : dict
        Milliseconds per stage and ``total``.
    candidates : list of dict
        The objects located (``pixel``, ``label``, ``position_m``, ``method``): the chosen
        target (empty without one).
    stages : dict
        Each stage's result by its name in :data:`STAGES` (for figures and debugging; not in
        :meth:`to_dict`): ``face_eye`` FaceEyes, ``hand`` (Hand, 2D tip, skin model, skin
        mask), ``rectify`` StereoView, ``eye_3d`` (see :func:`pointloc.hands.eye_3d`),
        ``fingertip_3d`` Fingertip3D, ``ray`` (origin, direction), ``first_object`` (blob,
        method, hit centre), ``triangulate`` (centre, source, ray point, stereo centre).
    """

    status: str
    face: NDArray[np.int64] | None = None
    eye: NDArray[np.float64] | None = None
    fingertip: NDArray[np.float64] | None = None
    eye_right: NDArray[np.float64] | None = None
    fingertip_right: NDArray[np.float64] | None = None
    eye_m: NDArray[np.float64] | None = None
    fingertip_m: NDArray[np.float64] | None = None
    target: dict[str, Any] | None = None
    timing_ms: dict[str, float] = field(default_factory=dict)
    candidates: list[dict[str, Any]] = field(default_factory=list)
    stages: dict[str, Any] = field(default_factory=dict, repr=False)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (arrays as lists, None kept as null)."""

        def lst(a: Any) -> Any:
            return None if a is None else [float(x) for x in np.asarray(a).reshape(-1)]

        return {
            "status": self.status,
            "face": None if self.face is None else [int(x) for x in self.face],
            "eye": lst(self.eye),
            "fingertip": lst(self.fingertip),
            "eye_right": lst(self.eye_right),
            "fingertip_right": lst(self.fingertip_right),
            "eye_m": lst(self.eye_m),
            "fingertip_m": lst(self.fingertip_m),
            "target": self.target,
            "candidates": self.candidates,
            "timing_ms": {k: round(float(v), 3) for k, v in self.timing_ms.items()},
        }


def _check_inputs(left: ArrayLike, right: ArrayLike, rig: StereoRig) -> tuple[NDArray[np.uint8], NDArray[np.uint8]]:
    lf = feat.as_rgb(left, "left")
    rt = feat.as_rgb(right, "right")
    if not isinstance(rig, StereoRig):
        raise InputError(f"rig must be a StereoRig, got {type(rig).__name__}")
    if lf.shape != rt.shape:
        raise InputError(f"left and right images differ in size: {lf.shape[1]}x{lf.shape[0]} vs "
                         f"{rt.shape[1]}x{rt.shape[0]}")
    for name, cam, im in (("left", rig.left, lf), ("right", rig.right, rt)):
        if (cam.width, cam.height) != (im.shape[1], im.shape[0]):
            raise InputError(f"rig {name} camera is {cam.width}x{cam.height} but the {name} image is "
                             f"{im.shape[1]}x{im.shape[0]}")
    return lf, rt



@dataclass(frozen=True)
class LocateConfig:
    """Settings of :func:`locate`, one object (``LocateConfig(los_method="2d")``; any field can
    also be given to :func:`locate` as a keyword).

    Attributes
    ----------
    eye_side : {"right", "left"}
        The subject's eye the line of sight starts from.
    face_detector : {"mtcnn", "haar"}
        The learnt face detector with its eye landmark, or the report's Haar cascades.
    skin : {"adaptive", "report"}
        Skin model learnt from the face, or the report's fixed thresholds.
    fingertip_method : {"axis", "boundary"}
        The principal-axis fingertip, or the report's extreme boundary point.
    los_method : {"3d", "2d"}
        Cast the 3D line of sight into the scene's depth (falls back to 2D when it meets
        nothing), or take the first segmented object on the 2D line.
    min_depth_m, max_depth_m : float
        Depths searched along the epipolar lines, metres.
    window : int
        Odd window side for matching the eye along its row, pixels (larger windows take in the
        nose and cheeks and bias the disparity).
    reach_m : (float, float)
        Plausible eye-to-fingertip distances, metres; a hand blob whose centre stereo puts
        farther from the eye than the upper bound is not the hand (out of arm's reach).
    hand_behind_eye_m : float
        A hand blob whose median stereo depth is this much farther from the cameras than the
        eye is a skin-coloured background (a wall, the floor, furniture): the next skin blob is
        tried, metres.
    hand_trim : bool
        Cut from the hand blob what stereo puts at the body or behind it (skin-coloured
        clothes, the neck, a wall merged with the hand: :func:`pointloc.hands.hand_in_front`).
    hand_attempts : int
        Skin blobs tried as the hand (none in front of the body: no hand).
    tip_behind_hand_m : float
        A right-image fingertip match putting the tip more than this farther from the cameras
        than the hand blob's median depth is a mismatch and is passed over, metres.
    tip_before_hand_m : float
        The same for a match putting the tip more than this nearer the cameras than the hand
        blob's median depth (a forearm and hand reach no farther forward), metres.
    stereo_tip_m : float
        A blob without a clear finger end whose farthest point from the eye (in depth) is this
        much farther than the 2D tip has its tip taken from depth, metres (0: never).
    same_finger_m : float
        The 2D tip stands against the depth tip when, triangulated from the right image's hand,
        it is within this distance of it and not nearer the eye, metres.
    hull_offset_px : float
        A blob without a clear finger end whose tip lies more than this off the line of sight
        of the object pointed through the hand takes that object's tip; within it, the tip
        stays and that object is the target, pixels (0: never).
    hull_keep_unsaturated_m : float
        The tip found so far stands against a hull tip farther from the eye by more than this
        when its own line of sight meets a white, grey or black object, metres.
    exclude_hand : bool
        The 3D line of sight skips the hand's pixels (a finger pointing at the cameras crosses
        its own hand in the image).
    object_size_m : (float, float) or None
        Smallest and largest box side of an object, metres (a blob of another size at the ray's
        first hit gives way to the objects near it); None: the first blob stands.
    hand_hit_m : float
        A first hit within this distance of the fingertip, not of an object's size, is the
        hand's own edge and is passed over, metres.
    object_behind_m : float
        A first blob that stands although not of an object's size has its centre this far
        beyond the hit along the ray, metres (0: the ray's point at its centroid).
    stereo_center_cos : float
        Above this cosine between the line of sight and the centroid's viewing ray, the blob's
        own stereo centre replaces the ray's point.
    stereo_center_max_m : float
        ... when the two agree within this distance, metres.
    color_names : tuple of str or None
        Vocabulary of the target's colour name (None: any name of
        :func:`pointloc.los.classify_color`).
    """

    eye_side: Literal["right", "left"] = "right"
    face_detector: Literal["mtcnn", "haar"] = "mtcnn"
    skin: Literal["adaptive", "report"] = "adaptive"
    fingertip_method: Literal["axis", "boundary"] = "axis"
    los_method: Literal["3d", "2d"] = "3d"
    min_depth_m: float = 0.3
    max_depth_m: float = 6.0
    window: int = 9
    reach_m: tuple[float, float] = (0.35, 1.1)
    hand_behind_eye_m: float = 0.15
    hand_attempts: int = 3
    hand_trim: bool = True
    tip_behind_hand_m: float = 0.1
    tip_before_hand_m: float = 0.35
    stereo_tip_m: float = 0.06
    same_finger_m: float = 0.1
    hull_offset_px: float = 2.0
    hull_keep_unsaturated_m: float = 0.15
    exclude_hand: bool = True
    object_size_m: tuple[float, float] | None = (0.03, 0.25)
    hand_hit_m: float = 0.12
    object_behind_m: float = 0.0
    stereo_center_cos: float = 0.6
    stereo_center_max_m: float = 0.2
    color_names: tuple[str, ...] | None = los.OBJECT_COLOR_NAMES

    def __post_init__(self) -> None:
        """Raises :class:`pointloc.errors.InputError` naming the first bad setting."""
        choices = {"eye_side": ("right", "left"), "face_detector": ("mtcnn", "haar"), "skin": ("adaptive", "report"),
                   "fingertip_method": ("axis", "boundary"), "los_method": ("3d", "2d")}
        for name, ok in choices.items():
            if getattr(self, name) not in ok:
                raise InputError(f"LocateConfig.{name} must be one of {ok}, got {getattr(self, name)!r}")
        nonneg = ("hand_behind_eye_m", "tip_behind_hand_m", "tip_before_hand_m", "stereo_tip_m", "same_finger_m", "hull_offset_px",
                  "hull_keep_unsaturated_m", "hand_hit_m", "object_behind_m", "stereo_center_max_m")
        for name in nonneg:
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and np.isfinite(v) and v >= 0):
                raise InputError(f"LocateConfig.{name} must be a finite number >= 0, got {v!r}")
        if not 0 < self.min_depth_m < self.max_depth_m:
            raise InputError(f"LocateConfig depths must satisfy 0 < min_depth_m < max_depth_m, got "
                             f"{self.min_depth_m}, {self.max_depth_m}")
        if not (isinstance(self.window, int) and self.window >= 3 and self.window % 2 == 1):
            raise InputError(f"LocateConfig.window must be an odd int >= 3, got {self.window!r}")
        if not (isinstance(self.hand_attempts, int) and self.hand_attempts >= 1):
            raise InputError(f"LocateConfig.hand_attempts must be an int >= 1, got {self.hand_attempts!r}")
        if not -1.0 <= self.stereo_center_cos <= 1.0:
            raise InputError(f"LocateConfig.stereo_center_cos must be in [-1, 1], got {self.stereo_center_cos}")
        for name in ("reach_m", "object_size_m"):
            v = getattr(self, name)
            if v is None and name == "object_size_m":
                continue
            if not (len(v) == 2 and 0 <= v[0] < v[1] and np.all(np.isfinite(v))):
                raise InputError(f"LocateConfig.{name} must be (smallest, largest) with 0 <= smallest < largest, "
                                 f"got {v!r}")


#: The stages of :func:`locate`, in order (each timed in ``timing_ms``; ``total`` last).
STAGES = ("face_eye", "hand", "rectify", "eye_3d", "fingertip_3d", "ray", "first_object", "triangulate", "total")


class _Clock:
    """Times the stages of one :func:`locate` run into ``timing`` (milliseconds)."""

    def __init__(self) -> None:
        self.timing: dict[str, float] = {}
        self.t_all = self.t0 = time.perf_counter()

    def tick(self, name: str) -> None:
        t1 = time.perf_counter()
        self.timing[name] = self.timing.get(name, 0.0) + (t1 - self.t0) * 1e3
        self.t0 = t1

    def done(self, res: LocateResult) -> LocateResult:
        self.timing["total"] = (time.perf_counter() - self.t_all) * 1e3
        res.timing_ms = self.timing
        return res


def _config(config: LocateConfig | None, overrides: dict[str, Any]) -> LocateConfig:
    cfg = config if config is not None else LocateConfig()
    if not isinstance(cfg, LocateConfig):
        raise InputError(f"config must be a LocateConfig, got {type(cfg).__name__}")
    bad = sorted(set(overrides) - {f.name for f in fields(LocateConfig)})
    if bad:
        raise InputError(f"unknown locate setting(s): {', '.join(bad)}")
    cfg = replace(cfg, **overrides) if overrides else cfg
    if not 0 < cfg.min_depth_m < cfg.max_depth_m:
        raise InputError(f"depths must be 0 < min_depth_m < max_depth_m, got {cfg.min_depth_m} and {cfg.max_depth_m} m")
    return cfg


def _tip_3d(view: los.StereoView, ft2: tuple[Any, ...], eye3: tuple[NDArray[np.float64], ...], z_hand: float,
            fe: feat.FaceEyes, cfg: LocateConfig, d_range: tuple[float, float], clock: _Clock,
            res: LocateResult) -> tuple[Any, ...] | None:
    """The fingertip in 3D of the hand taken (``ft2``, :func:`pointloc.hands.fingertip_3d`)."""
    hand, tip, model, _ = ft2
    res.stages["hand"], res.stages["eye_3d"], res.fingertip = ft2, eye3, tip
    f3 = hands.fingertip_3d(view, hand, tip, model, fe.face, eye3, d_range, cfg.fingertip_method, cfg.reach_m,
                            cfg.stereo_tip_m, cfg.same_finger_m, cfg.hull_offset_px, cfg.hull_keep_unsaturated_m,
                            cfg.los_method == "3d", cfg.exclude_hand,
                            z_hand + cfg.tip_behind_hand_m if np.isfinite(z_hand) else None,
                            z_hand - cfg.tip_before_hand_m if np.isfinite(z_hand) else None)
    clock.tick("fingertip_3d")
    if f3 is None:
        res.status = "no-hand"
        return None
    return view, hand, eye3, f3


def _hand_stages(lf: NDArray[np.uint8], view_of: Callable[[], los.StereoView], fe: feat.FaceEyes, cfg: LocateConfig,
                 clock: _Clock, res: LocateResult) -> tuple[Any, ...] | None:
    """The hand in the left image, the eye in 3D, then the fingertip in 3D. A skin blob that
    stereo puts behind the body or beyond arm's reach of the eye is not the hand
    (:func:`pointloc.hands.hand_in_stereo`): the next one is tried; one that stereo cannot place
    is taken only when no blob is placed in front of the body. Returns ``(view, hand, eye3,
    fingertip3d)`` or None (``res.status`` set)."""
    exclude = None
    unplaced = None
    for attempt in range(max(1, cfg.hand_attempts)):
        ft2 = fing.detect_hand_and_fingertip(lf, fe.face, fe.eye, skin=cfg.skin,
                                             fingertip_method=cfg.fingertip_method, exclude=exclude)
        clock.tick("hand")
        if ft2 is None:
            break
        hand, tip, model, mask = ft2
        res.stages["hand"] = ft2
        res.fingertip = tip
        view = view_of()
        clock.tick("rectify")
        fB = view.f * view.baseline
        d_range = (fB / cfg.max_depth_m, fB / cfg.min_depth_m)
        eye3 = hands.eye_3d(view, fe.eye, tip, cfg.window, d_range)
        if eye3 is None:
            clock.tick("eye_3d")
            res.status = "no-eye"
            return None
        res.stages["eye_3d"] = eye3
        # a skin-coloured wall, floor or piece of furniture: behind the body, or out of reach
        z_hand, verdict = hands.hand_in_stereo(view, hand, eye3, cfg.hand_behind_eye_m, cfg.reach_m[1])
        clock.tick("eye_3d")
        if verdict != "ok":
            if verdict == "unplaced" and unplaced is None:
                unplaced = (ft2, eye3, z_hand, d_range)
            # the blob (and its surroundings) excluded: the next one
            k = max(9, int(fe.face[2]) // 2) | 1
            grown = cv2.dilate(hand.mask.astype(np.uint8), np.ones((k, k), np.uint8)).astype(bool)
            exclude = grown if exclude is None else exclude | grown
            continue
        trimmed = hands.hand_in_front(view, hand, eye3, int(fe.face[2]), cfg.hand_behind_eye_m) if cfg.hand_trim else None
        if trimmed is not None:
            # the clothes, neck or wall merged with the hand cut off in depth: its tip again
            tip = fing.find_fingertip(trimmed[0], fe.eye, cfg.fingertip_method, fe.face, lf)
            ft2, z_hand = (trimmed[0], tip, model, mask), trimmed[1]
            eye3 = hands.eye_3d(view, fe.eye, tip, cfg.window, d_range)
            if eye3 is None:
                res.status = "no-eye"
                return None
        clock.tick("hand")
        return _tip_3d(view, ft2, eye3, z_hand, fe, cfg, d_range, clock, res)
    if unplaced is not None:
        return _tip_3d(view_of(), unplaced[0], unplaced[1], unplaced[2], fe, cfg, unplaced[3], clock, res)
    res.status = "no-hand"
    return None


def locate(left: ArrayLike, right: ArrayLike, rig: StereoRig, config: LocateConfig | None = None,
           prior_face: ArrayLike | None = None, **settings: Any) -> LocateResult:
    """Find the pointing person's eye and fingertip, the object pointed at and its 3D position.

    The stages (:data:`STAGES`), each a function of its chapter's module, called once each
    (the hand stages once more when the first skin blob is not in front of the body):

    1. ``face_eye``: face and eye in the left image (:func:`pointloc.features.detect_face_and_eye`);
    2. ``hand``: skin model from the face, the pointing hand and its 2D fingertip in the left
       image (:func:`pointloc.fingertip.detect_hand_and_fingertip`);
    3. ``rectify``: the pair rectified (:func:`pointloc.los.stereo_view`, maps cached per rig,
       images warped where read);
    4. ``eye_3d``: the eye matched along its row, in 3D (:func:`pointloc.hands.eye_3d`);
    5. ``fingertip_3d``: the fingertip in the right image and in 3D
       (:func:`pointloc.hands.fingertip_3d`); a fingertip behind the body or out of reach is a
       skin-coloured background blob, and the next blob is tried;
    6. ``ray``: the 3D line of sight (:func:`pointloc.los.line_of_sight_3d`);
    7. ``first_object``: the first object on it (:func:`pointloc.los_target.first_object`);
    8. ``triangulate``: the target's centre (:func:`pointloc.los_target.target_centre`).

    Each stage's result is kept in ``LocateResult.stages``. A scene without a face, an eye, a
    hand or a target is a normal result with that ``status``.

    Parameters
    ----------
    left, right : (H, W, 3) uint8 RGB
        The stereo pair as captured (lens distortion is handled through the rig).
    rig : StereoRig
        Calibration of the pair; its image size must be the images'.
    config : LocateConfig, optional
        The settings (default ``LocateConfig()``).
    prior_face : (4,) ``[x, y, w, h]``, optional
        The face found in the previous frame of a sequence (searched first: faster).
    **settings
        Fields of :class:`LocateConfig` replacing the config's.

    Returns
    -------
    LocateResult

    Raises
    ------
    pointloc.errors.InputError
        Images that are not (H, W, 3) uint8, a rig whose image size differs, or an unknown
        setting.
    """
    clock = _Clock()
    cfg = _config(config, settings)
    lf, rt = _check_inputs(left, right, rig)
    if prior_face is not None:
        from .faces import as_box

        prior_face = as_box(prior_face, "prior_face")
    res = LocateResult("ok")
    fe = feat.detect_face_and_eye(lf, which=cfg.eye_side, detector=cfg.face_detector, prior=prior_face)
    clock.tick("face_eye")
    res.stages["face_eye"] = fe
    res.face, res.eye = fe.face, fe.eye
    if fe.face is None or fe.eye is None:
        res.status = "no-face" if fe.face is None else "no-eye"
        return clock.done(res)
    views: list[los.StereoView] = []

    def view_of() -> los.StereoView:
        if not views:
            views.append(los.stereo_view(rig, lf, rt))
            res.stages["rectify"] = views[0]
        return views[0]

    got = _hand_stages(lf, view_of, fe, cfg, clock, res)
    if got is None:
        return clock.done(res)
    view, hand, eye3, f3 = got
    res.stages["fingertip_3d"] = f3
    el, E = eye3[0], eye3[3]
    res.fingertip = f3.tip
    res.eye_right = view.from_rect(eye3[2], "right")[0]
    res.fingertip_right = view.from_rect(f3.tip_right, "right")[0]
    res.eye_m, res.fingertip_m = view.to_left_frame(E)[0], view.to_left_frame(f3.point)[0]
    try:
        ray = los.line_of_sight_3d(E, f3.point)
        los.line_of_sight_2d(el, f3.tip_left)
    except DegenerateError:
        res.status = "no-hand"
        return clock.done(res)
    clock.tick("ray")
    res.stages["ray"] = ray
    blob, method, hit_centre = los_target.first_object(
        view, fe.face, el, f3.tip_left, E, f3.point, hand.mask if cfg.exclude_hand else None, f3.hull_object,
        cfg.los_method, cfg.object_size_m, cfg.hand_hit_m, cfg.object_behind_m)
    clock.tick("first_object")
    res.stages["first_object"] = (blob, method, hit_centre)
    if blob is None:
        res.status = "no-target"
        return clock.done(res)
    if cfg.color_names is not None and blob.area_px > 0:
        blob.color_name = los.classify_color(blob.color_rgb, names=cfg.color_names)
    centre = los_target.target_centre(view, blob, ray[0], ray[1], method, f3.hull_object, hit_centre,
                                      cfg.stereo_center_cos, cfg.stereo_center_max_m)
    clock.tick("triangulate")
    res.stages["triangulate"] = centre
    if centre is None:
        res.status = "no-target"
        return clock.done(res)
    res.target = _target_dict(view, blob, method, *centre)
    res.candidates = [{k: res.target[k] for k in ("pixel", "label", "position_m", "method")}]
    return clock.done(res)


def _target_dict(view: los.StereoView, blob: los.Blob, method: str, C: NDArray[np.float64], source: str,
                 C_ray: NDArray[np.float64], C_blob: NDArray[np.float64] | None) -> dict[str, Any]:
    """``LocateResult.target`` (JSON-ready) of the target's blob and centre."""
    d_c = view.f * view.baseline / C[2]
    uv_c = view.project_rect(C[None])[0]
    return {
        "pixel": [float(x) for x in view.from_rect(uv_c, "left")[0]],
        "pixel_right": [float(x) for x in view.from_rect(np.array([uv_c[0] - d_c, uv_c[1]]), "right")[0]],
        "disparity_px": float(d_c),
        "position_m": [float(x) for x in view.to_left_frame(C)[0]],
        "distance_m": float(np.linalg.norm(C)),
        "label": blob.label,
        "color": blob.color_name,
        "color_rgb": [float(x) for x in blob.color_rgb],
        "shape": blob.shape,
        "box": [int(x) for x in blob.box],
        "method": method,
        "position_source": source,
        "position_ray_m": [float(x) for x in view.to_left_frame(C_ray)[0]],
        "position_stereo_m": None if C_blob is None else [float(x) for x in view.to_left_frame(C_blob)[0]],
    }


#: A located target is right when it is the true object AND its centre is within this distance
#: of the true centre (metres).
RIGHT_TARGET_MAX_ERROR_M = 0.10


def evaluate_locate(result: LocateResult, truth: dict[str, Any],
                    max_error_m: float = RIGHT_TARGET_MAX_ERROR_M) -> dict[str, Any]:
    """Score a :func:`locate` result against a studio sample's truth.

    The chosen object is the truth object whose centre is nearest the located position. The
    target is right (``correct``) when that is ``truth["target_id"]`` AND the located position
    is within ``max_error_m`` (10 cm) of the true target's centre; ``nearest_ok`` is the first
    condition alone (the score without the cap).

    Returns
    -------
    dict
        ``status``, ``correct`` (bool), ``nearest_ok`` (bool), ``chosen_id``, ``error_m``
        (distance from the located position to the true target centre, NaN without a target),
        ``color_ok``, ``shape_ok`` (label parts against the truth object's ``color_name`` and
        ``shape``), ``eye_err_px``, ``fingertip_err_px``.
    """
    out: dict[str, Any] = {"status": result.status, "correct": False, "nearest_ok": False, "chosen_id": None,
                           "error_m": float("nan"), "color_ok": False, "shape_ok": False,
                           "eye_err_px": float("nan"), "fingertip_err_px": float("nan")}
    if result.eye is not None:
        out["eye_err_px"] = float(np.hypot(*(np.asarray(result.eye) - truth["eye_px"])))
    if result.fingertip is not None:
        out["fingertip_err_px"] = float(np.hypot(*(np.asarray(result.fingertip) - truth["fingertip_px"])))
    if result.target is None or result.target.get("position_m") is None:
        return out
    X = np.asarray(result.target["position_m"], float)
    objs = truth["objects"]
    P = np.array([o["position_m"] for o in objs], float)
    k = int(np.argmin(np.linalg.norm(P - X, axis=1)))
    tgt = next(o for o in objs if o["id"] == truth["target_id"])
    err = float(np.linalg.norm(X - np.asarray(truth["target_position_m"], float)))
    nearest = int(objs[k]["id"]) == int(truth["target_id"])
    out.update({
        "chosen_id": int(objs[k]["id"]),
        "correct": nearest and err < max_error_m,
        "nearest_ok": nearest,
        "error_m": err,
        "color_ok": result.target.get("color") == tgt["color_name"],
        "shape_ok": result.target.get("shape") == tgt["shape"],
    })
    return out


def locate_files(
    left_path: str | os.PathLike[str],
    right_path: str | os.PathLike[str],
    rig_path: str | os.PathLike[str],
    **kwargs: Any,
) -> LocateResult:
    """:func:`locate` on image files and a rig JSON file (``pointloc locate``).

    Raises
    ------
    pointloc.errors.DataFileError
        A file is missing or unreadable.
    pointloc.errors.InputError
        The rig does not fit the images.
    """
    from .camera import load_rig
    from .io import read_image

    left = read_image(left_path)
    right = read_image(right_path)
    rig = load_rig(rig_path)
    return locate(left, right, rig, **kwargs)


def evaluate_pixel(pixel: ArrayLike | None, truth: dict[str, Any], rig: StereoRig) -> bool:
    """Whether a left-image pixel picks the true target: the truth object whose projected centre
    is nearest the pixel is ``truth["target_id"]`` (for the 2D searches, which give no 3D point)."""
    if pixel is None:
        return False
    objs = truth["objects"]
    uv = rig.left.project(np.array([o["position_m"] for o in objs], float))
    k = int(np.argmin(np.linalg.norm(uv - np.asarray(pixel, float).reshape(1, 2), axis=1)))
    return int(objs[k]["id"]) == int(truth["target_id"])


def feature_table(samples: Any, stereo: bool = False, **detect_kwargs: Any) -> dict[str, int]:
    """Chapter 2's table: in how many samples the face, the eye and the fingertip are found.

    Criteria (the issue's): the face box has IoU >= 0.5 with the true ``face_box``; the eye and
    the fingertip are within 5 px of ``eye_px`` / ``fingertip_px`` (and their face was found).

    Parameters
    ----------
    samples : sequence of StereoSample (pointing truth)
    stereo : bool
        Take the detections of :func:`locate` (the fingertip end chosen with both views)
        instead of the left image alone.
    **detect_kwargs
        Passed to :func:`pointloc.fingertip.detect_features` (e.g. the report's
        ``skin="report", fingertip_method="boundary"``), or to :func:`locate` with ``stereo``.

    Returns
    -------
    dict with ``face``, ``eye``, ``fingertip`` counts and ``trials``.
    """
    face = eye = tip = 0
    n = 0
    for s in samples:
        n += 1
        t = s.truth
        r = locate(s.left, s.right, s.rig, **detect_kwargs) if stereo else fing.detect_features(s.left, **detect_kwargs)
        fok = r.face is not None and feat.box_iou(r.face, t["face_box"]) >= 0.5
        face += int(fok)
        eye += int(fok and r.eye is not None and float(np.hypot(*(r.eye - t["eye_px"]))) <= 5.0)
        tip += int(fok and r.fingertip is not None and float(np.hypot(*(r.fingertip - t["fingertip_px"]))) <= 5.0)
    return {"face": face, "eye": eye, "fingertip": tip, "trials": n}
