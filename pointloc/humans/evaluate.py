"""Scoring people detections against studio and real ground truth (chapter 6).

Studio truth (``truth.json`` with a ``floor``) is scored on floor positions; real truth (the
``uc3m-people`` layout: per person ``box_px`` [u0, v0, u1, v1], ``find``, and a frame's
``ignore_box_px``) is scored in the image (:func:`score_real_frame`): a detection matches a
person when its position projected into the image falls in that person's box grown by 10 px;
every other detection outside ``ignore_box_px`` is a false person. People with ``find`` false
(bent, squatting) may be detected or missed freely. :func:`evaluate_inputs` runs the detector
over sample folders of either kind and :func:`report_lines` prints what ``pointloc people
--truth`` shows; :func:`scene_of` and :func:`leave_one_scene_out` split real frames by scene
(frame-name prefix), so a classifier is never scored on the scene it was trained on.

The studio rule, applied alike to every method compared: a truth person counts ("is expected") when their head is visible, at least ``min_visible``
of their silhouette is visible and their horizontal distance from the camera is at most
``max_range_m``; people who are not expected may be detected or missed freely. Detections and
truth people are matched one to one (Hungarian algorithm) on their floor positions within
``match_m``; an unmatched detection is a false positive, and it is a "distractor hit" when it
lies within ``match_m`` of a distractor (a coat rack, pillar, cabinet...).

Notebook: ``notebooks/06-human-detection.ipynb``.
"""
from __future__ import annotations

import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import linear_sum_assignment

from .detector import Detection, Person

__all__ = [
    "FrameScore",
    "score_frame",
    "summarize",
    "expected_people",
    "explain_misses",
    "label_candidates",
    "is_real_truth",
    "check_real_truth",
    "score_real_frame",
    "label_real_candidates",
    "describe_candidate",
    "scene_of",
    "leave_one_scene_out",
    "evaluate_inputs",
    "report_lines",
]


@dataclass
class FrameScore:
    """Outcome of one frame.

    Attributes
    ----------
    tp, fp, fn : int
        Matched expected people, unmatched detections (not explained by an unexpected truth
        person), expected people missed.
    expected : int
        Expected people in the frame.
    detected : int
        People reported.
    count_ok : bool
        The frame's count is exact (tp == expected, fp == 0, fn == 0).
    distractor_hits : int
        False positives standing on a distractor.
    tp_ranges, fn_ranges : list of float
        Horizontal distances (m) of the matched and the missed expected people.
    position_errors : list of float
        Floor-position errors (m) of the matches.
    name : str
        The frame (sample folder name) when known.
    status : str
        The detector's status on the frame (``"ok"``, ``"no-floor"``...).
    misses : list of dict
        One per missed expected person: ``person`` (index in the truth), ``cause`` and, when a
        rejected candidate lies on the person, its :func:`describe_candidate` as ``candidate``.
    false_people : list of dict
        :func:`describe_candidate` of each false person.
    """

    tp: int = 0
    fp: int = 0
    fn: int = 0
    expected: int = 0
    detected: int = 0
    count_ok: bool = True
    distractor_hits: int = 0
    tp_ranges: list[float] = field(default_factory=list)
    fn_ranges: list[float] = field(default_factory=list)
    fp_ranges: list[float] = field(default_factory=list)
    position_errors: list[float] = field(default_factory=list)
    name: str = ""
    status: str = "ok"
    misses: list[dict[str, Any]] = field(default_factory=list)
    false_people: list[dict[str, Any]] = field(default_factory=list)


def _ground_range(p: ArrayLike, floor: ArrayLike) -> float:
    """Horizontal distance from the camera of a camera-frame point."""
    p = np.asarray(p, float)
    c = np.asarray(floor, float)
    n = c[:3] / np.linalg.norm(c[:3])
    return float(np.linalg.norm(p - (p @ n) * n))


def expected_people(truth: dict[str, Any], max_range_m: float = 6.0, min_visible: float = 0.3) -> list[bool]:
    """Which truth people a detector should find (head visible, visible enough, in range)."""
    floor = truth["floor"]
    out = []
    for t in truth.get("people", []):
        r = _ground_range(t["floor_position_m"], floor)
        ok = bool(t.get("head_visible", True)) and float(t.get("visible_fraction", 1.0)) >= min_visible
        out.append(ok and r <= max_range_m)
    return out


def score_frame(
    people: Sequence[Person] | Detection,
    truth: dict[str, Any],
    max_range_m: float = 6.0,
    min_visible: float = 0.3,
    match_m: float = 0.4,
) -> FrameScore:
    """Score one frame's detections against its truth (see the module docstring).

    Parameters
    ----------
    people : Detection or list of Person
    truth : dict
        A people sample's truth (``people``, ``distractors``, ``floor``).
    max_range_m : float
        Farthest expected person (horizontal distance, m).
    min_visible : float
        Smallest visible silhouette fraction of an expected person.
    match_m : float
        Largest floor-position distance of a match, metres.
    """
    dets = people.people if isinstance(people, Detection) else list(people)
    floor = truth["floor"]
    tp_all = truth.get("people", [])
    exp = expected_people(truth, max_range_m, min_visible)
    sc = FrameScore(expected=int(sum(exp)), detected=len(dets))
    D = np.array([p.floor_position_m for p in dets], float).reshape(-1, 3)
    T = np.array([t["floor_position_m"] for t in tp_all], float).reshape(-1, 3)
    matched_d: set[int] = set()
    matched_t: set[int] = set()
    if len(D) and len(T):
        cost = np.linalg.norm(D[:, None, :] - T[None, :, :], axis=2)
        # expected people first: they must win against unexpected ones at equal distance
        big = np.where(cost <= match_m, cost - np.array(exp, float)[None, :] * 0.01, 1e6)
        rows, cols = linear_sum_assignment(big)
        for i, j in zip(rows, cols):
            if cost[i, j] <= match_m:
                matched_d.add(int(i))
                matched_t.add(int(j))
                if exp[j]:
                    sc.tp += 1
                    sc.tp_ranges.append(_ground_range(T[j], floor))
                    sc.position_errors.append(float(cost[i, j]))
    for j, e in enumerate(exp):
        if e and j not in matched_t:
            sc.fn += 1
            sc.fn_ranges.append(_ground_range(T[j], floor))
    dis = np.array([d["floor_position_m"] for d in truth.get("distractors", [])], float).reshape(-1, 3)
    for i in range(len(D)):
        if i in matched_d:
            continue
        if _ground_range(D[i], floor) > max_range_m + match_m:
            continue  # beyond the range of interest: neither right nor wrong
        sc.fp += 1
        sc.fp_ranges.append(_ground_range(D[i], floor))
        sc.false_people.append(describe_candidate(dets[i]))
        if len(dis) and np.min(np.linalg.norm(dis - D[i], axis=1)) <= match_m:
            sc.distractor_hits += 1
    sc.count_ok = sc.fp == 0 and sc.fn == 0
    return sc


def summarize(scores: Sequence[FrameScore], range_bins: Sequence[float] = (0, 2, 3, 4, 5, 6)) -> dict[str, Any]:
    """Precision, recall, exact-count rate, distractor rate, and recall by distance.

    Returns
    -------
    dict
        ``frames``, ``tp``, ``fp``, ``fn``, ``precision``, ``recall``, ``count_exact``
        (fraction of frames), ``distractor_frames`` (fraction of frames with a distractor
        reported as a person), ``median_position_error_m``, ``false_per_frame`` (false people
        per frame), and ``by_range``: one row per
        distance bin with ``range_m`` [lo, hi], ``tp``, ``fn``, ``fp``, ``recall``,
        ``precision``.
    """
    tp = sum(s.tp for s in scores)
    fp = sum(s.fp for s in scores)
    fn = sum(s.fn for s in scores)
    errs = [e for s in scores for e in s.position_errors]
    rows = []
    for lo, hi in zip(range_bins[:-1], range_bins[1:]):
        t = sum(1 for s in scores for r in s.tp_ranges if lo < r <= hi)
        f = sum(1 for s in scores for r in s.fn_ranges if lo < r <= hi)
        p = sum(1 for s in scores for r in s.fp_ranges if lo < r <= hi)
        rows.append({
            "range_m": [lo, hi], "tp": t, "fn": f, "fp": p,
            "recall": t / (t + f) if t + f else float("nan"),
            "precision": t / (t + p) if t + p else float("nan"),
        })
    n = len(scores)
    return {
        "frames": n,
        "tp": tp,
        "fp": fp,
        "fn": fn,
        "precision": tp / (tp + fp) if tp + fp else 1.0,
        "recall": tp / (tp + fn) if tp + fn else 1.0,
        "count_exact": sum(s.count_ok for s in scores) / n if n else float("nan"),
        "distractor_frames": sum(s.distractor_hits > 0 for s in scores) / n if n else float("nan"),
        "median_position_error_m": float(np.median(errs)) if errs else float("nan"),
        "false_per_frame": fp / n if n else float("nan"),
        "by_range": rows,
    }


def explain_misses(det: Detection, truth: dict[str, Any], max_range_m: float = 6.0, min_visible: float = 0.3,
                   match_m: float = 0.4) -> list[dict[str, Any]]:
    """Why each expected person of a frame was missed.

    Parameters
    ----------
    det : Detection
        The frame's result (its ``rejected`` candidates are used).
    truth : dict
        The frame's truth.

    Returns
    -------
    list of dict
        One per missed expected person: ``id``, ``range_m``, ``visible_fraction``, ``group``
        (touching group id or None) and ``cause``: ``"rejected"`` (a candidate within
        ``match_m`` failed the checks), ``"merged"`` (a detection within 0.8 m was matched to
        another person: two people, one head) or ``"no candidate"``.
    """
    sc_people = det.people
    exp = expected_people(truth, max_range_m, min_visible)
    T = truth.get("people", [])
    D = np.array([p.floor_position_m for p in sc_people], float).reshape(-1, 3)
    R = np.array([p.floor_position_m for p in det.rejected], float).reshape(-1, 3)
    Tp = np.array([t["floor_position_m"] for t in T], float).reshape(-1, 3)
    matched: set[int] = set()
    if len(D) and len(Tp):
        cost = np.linalg.norm(D[:, None, :] - Tp[None, :, :], axis=2)
        rows, cols = linear_sum_assignment(np.where(cost <= match_m, cost, 1e6))
        matched = {int(j) for i, j in zip(rows, cols) if cost[i, j] <= match_m}
    out = []
    for j, (t, e) in enumerate(zip(T, exp)):
        if not e or j in matched:
            continue
        p = Tp[j]
        if len(R) and np.min(np.linalg.norm(R - p, axis=1)) <= match_m:
            cause = "rejected"
        elif len(D) and np.min(np.linalg.norm(D - p, axis=1)) <= 0.8:
            cause = "merged"
        else:
            cause = "no candidate"
        out.append({"id": t.get("id"), "range_m": _ground_range(p, truth["floor"]),
                    "visible_fraction": float(t.get("visible_fraction", 1.0)), "group": t.get("group"),
                    "cause": cause})
    return out


def label_candidates(
    candidates: Sequence[Person], truth: dict[str, Any], match_m: float = 0.4, max_range_m: float = 6.0,
    min_visible: float = 0.3,
) -> tuple[NDArray[np.int64], NDArray[np.bool_]]:
    """Training labels of a frame's candidates (accepted and rejected) from its truth.

    Each truth person marks the candidate nearest to it (floor positions) when within
    ``match_m``: that candidate is a person (label 1); every other candidate is not (0).

    Returns
    -------
    labels : (N,) int64
        1 = the candidate is a person.
    expected : (N,) bool
        The candidate's person is expected (:func:`expected_people`); False for label 0.
    """
    n = len(candidates)
    lab = np.zeros(n, np.int64)
    exp_c = np.zeros(n, bool)
    if n == 0:
        return lab, exp_c
    best = np.full(n, np.inf)
    C = np.array([c.floor_position_m for c in candidates], float).reshape(-1, 3)
    for t, e in zip(truth.get("people", []), expected_people(truth, max_range_m, min_visible)):
        d = np.linalg.norm(C - np.asarray(t["floor_position_m"], float), axis=1)
        i = int(np.argmin(d))
        if d[i] <= match_m and d[i] < best[i]:
            best[i] = d[i]
            lab[i] = 1
            exp_c[i] = bool(e)
    return lab, exp_c


# --------------------------------------------------------------------------------------------
# real truth (uc3m-people layout): boxes in the image
# --------------------------------------------------------------------------------------------
def is_real_truth(truth: dict[str, Any]) -> bool:
    """True for the real layout (image boxes, ``find``), False for studio truth (it has a ``floor``)."""
    return "floor" not in truth


def check_real_truth(truth: dict[str, Any], where: Any = "truth") -> None:
    """Check the real layout (:func:`is_real_truth`) before scoring.

    Raises
    ------
    DataFileError
        ``people`` is not a list of dicts, a person has no ``box_px`` of four numbers
        [u0, v0, u1, v1] (pixels), or ``ignore_box_px`` is neither None nor four numbers;
        the message names ``where`` (the truth file).
    """
    from ..errors import DataFileError

    def is_box(b: Any) -> bool:
        return isinstance(b, (list, tuple)) and len(b) == 4 and all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and np.isfinite(v) for v in b)

    people = truth.get("people", [])
    if not isinstance(people, list) or not all(isinstance(t, dict) for t in people):
        raise DataFileError(where, "'people' must be a list of objects")
    for j, t in enumerate(people):
        if not is_box(t.get("box_px")):
            raise DataFileError(where, f"person {j}: 'box_px' must be four numbers [u0, v0, u1, v1]")
    ign = truth.get("ignore_box_px")
    if ign is not None and not is_box(ign):
        raise DataFileError(where, "'ignore_box_px' must be null or four numbers [u0, v0, u1, v1]")


def _project(p: ArrayLike, intrinsics: Any) -> tuple[float, float]:
    """Pixel (u, v) of a camera-frame point (x right, y down, z forward)."""
    x, y, z = (float(v) for v in np.asarray(p, float)[:3])
    if not z > 0:
        return float("nan"), float("nan")
    return intrinsics.fx * x / z + intrinsics.cx, intrinsics.fy * y / z + intrinsics.cy


def _in_box(uv: tuple[float, float], box: Sequence[float] | None, grow_px: float) -> bool:
    if box is None:
        return False
    u0, v0, u1, v1 = (float(b) for b in box)
    return u0 - grow_px <= uv[0] <= u1 + grow_px and v0 - grow_px <= uv[1] <= v1 + grow_px


def _box_range(box: Sequence[float], depth: NDArray[np.floating], intrinsics: Any) -> float:
    """Horizontal distance (m) of the median valid depth in the middle third (columns) of an
    image box [u0, v0, u1, v1] (pixels) of a depth image (H, W, metres, NaN unknown); NaN when
    none is valid."""
    h, w = depth.shape
    u0, v0, u1, v1 = (float(b) for b in box)
    third = (u1 - u0) / 3.0
    a, b = max(0, int(round(u0 + third))), min(w, int(round(u1 - third)) + 1)
    top, bot = max(0, int(round(v0))), min(h, int(round(v1)) + 1)
    z = depth[top:bot, a:b]
    z = z[np.isfinite(z) & (z > 0)]
    if z.size == 0:
        return float("nan")
    zm = float(np.median(z))
    x = ((u0 + u1) / 2.0 - intrinsics.cx) * zm / intrinsics.fx
    return float(np.hypot(x, zm))


def describe_candidate(p: Person, intrinsics: Any = None) -> dict[str, Any]:
    """The measurements of a detection or rejected candidate that tell people from things.

    Returns
    -------
    dict
        ``position_m`` (centroid, camera frame), ``uv`` (its pixel, when ``intrinsics`` are
        given), ``height_m``, ``points`` (voxels), ``p`` (the classifier's probability, i.e. the
        confidence), and from ``features`` when present: ``width_m``, ``depth_m``,
        ``head_width_m``, ``shoulder_width_m``, ``head_ratio``, ``range_m`` (horizontal distance).
    """
    f = p.features or {}
    d: dict[str, Any] = {
        "position_m": [round(float(v), 3) for v in p.position_m],
        "height_m": round(float(p.height_m), 3),
        "points": int(p.points),
        "p": round(float(p.confidence), 4),
    }
    if intrinsics is not None:
        d["uv"] = [round(v, 1) for v in _project(p.position_m, intrinsics)]
    for k in ("width_m", "depth_m", "head_width_m", "shoulder_width_m", "head_ratio", "range_m"):
        if k in f:
            d[k] = round(float(f[k]), 3)
    return d


def score_real_frame(
    det: Sequence[Person] | Detection,
    truth: dict[str, Any],
    intrinsics: Any,
    grow_px: float = 10.0,
    name: str = "",
    depth: NDArray[np.floating] | None = None,
) -> FrameScore:
    """Score one frame against real truth (image boxes; the module docstring's rule).

    Detections and people are matched one to one (Hungarian algorithm; people to find win
    over people not to find, then the nearest box centre); each person to find left unmatched
    is a miss, with its cause: the detector's status when it is not ``"ok"``, ``"rejected"``
    when a rejected candidate lies in the box (its measurements are kept), else ``"no
    candidate"``.

    Parameters
    ----------
    det : Detection or list of Person
        A :class:`Detection` also gives the status and the rejected candidates.
    truth : dict
        ``people`` (``box_px`` [u0, v0, u1, v1], ``find``), ``ignore_box_px`` ([u0, v0, u1, v1] or
        None).
    intrinsics : DepthIntrinsics
        The frame's camera (projects positions into the image).
    grow_px : float
        Margin added to every person box, pixels.
    name : str
        The frame's name, kept in the score.
    depth : (H, W) float array, optional
        The frame's depth (m, NaN unknown): gives each miss its range (``fn_ranges``, for the
        ``by_range`` rows of :func:`summarize`), the horizontal distance of the median depth in
        the middle third of the person's box. Without it misses have no range.
    """
    dets = det.people if isinstance(det, Detection) else list(det)
    status = det.status if isinstance(det, Detection) else "ok"
    rejected = det.rejected if isinstance(det, Detection) else []
    people = truth.get("people", [])
    find = [bool(t.get("find", True)) for t in people]
    sc = FrameScore(expected=int(sum(find)), detected=len(dets), name=name, status=status)
    uv = [_project(p.position_m, intrinsics) for p in dets]
    matched_d: set[int] = set()
    matched_t: set[int] = set()
    if dets and people:
        cost = np.full((len(dets), len(people)), 1e6)
        for i, q in enumerate(uv):
            for j, t in enumerate(people):
                if _in_box(q, t["box_px"], grow_px):
                    u0, v0, u1, v1 = t["box_px"]
                    c = np.hypot(q[0] - (u0 + u1) / 2, q[1] - (v0 + v1) / 2) / 1e4
                    cost[i, j] = c - (1.0 if find[j] else 0.0)
        rows, cols = linear_sum_assignment(cost)
        for i, j in zip(rows, cols):
            if cost[i, j] < 1e5:
                matched_d.add(int(i))
                matched_t.add(int(j))
                if find[j]:
                    sc.tp += 1
                    sc.tp_ranges.append(float(np.hypot(dets[i].position_m[0], dets[i].position_m[2])))
    for j, t in enumerate(people):
        if not find[j] or j in matched_t:
            continue
        sc.fn += 1
        if depth is not None:
            r = _box_range(t["box_px"], depth, intrinsics)
            if np.isfinite(r):
                sc.fn_ranges.append(r)
        miss: dict[str, Any] = {"person": j, "cause": "no candidate"}
        if status != "ok":
            miss["cause"] = status
        else:
            on = [r for r in rejected if _in_box(_project(r.position_m, intrinsics), t["box_px"], grow_px)]
            if on:
                best = max(on, key=lambda r: r.confidence)
                miss["cause"] = "rejected"
                miss["candidate"] = describe_candidate(best, intrinsics)
        sc.misses.append(miss)
    ignore = truth.get("ignore_box_px")
    for i, p in enumerate(dets):
        if i in matched_d or _in_box(uv[i], ignore, 0.0):
            continue
        sc.fp += 1
        sc.fp_ranges.append(float(np.hypot(p.position_m[0], p.position_m[2])))
        sc.false_people.append(describe_candidate(p, intrinsics))
    sc.count_ok = sc.fp == 0 and sc.fn == 0
    return sc


def label_real_candidates(
    candidates: Sequence[Person], truth: dict[str, Any], intrinsics: Any, grow_px: float = 10.0,
    height_tol_m: float = 0.15,
) -> NDArray[np.int64]:
    """Training labels of a real frame's candidates (accepted and rejected) from image-box truth.

    A person to find marks, among the candidates whose position projects into their box (grown
    by ``grow_px``), the one whose height is nearest their measured ``height_m`` (when within
    ``height_tol_m``; without ``height_m``, the one nearest the box centre): label 1. The other
    candidates in that box are 0 when their height differs by more than ``height_tol_m`` (the
    wall or furniture behind the person), else -1 (a second piece of the same person). Candidates
    on people not to find (``find`` false) or in ``ignore_box_px`` are -1; all others 0.

    Returns
    -------
    (N,) int64
        1 person, 0 not a person, -1 neither (leave out of training and scoring).
    """
    n = len(candidates)
    lab = np.zeros(n, np.int64)
    uv = [_project(c.position_m, intrinsics) for c in candidates]
    ignore = truth.get("ignore_box_px")
    for i in range(n):
        if _in_box(uv[i], ignore, 0.0):
            lab[i] = -1
    for t in truth.get("people", []):
        inside = [i for i in range(n) if _in_box(uv[i], t["box_px"], grow_px)]
        if not inside:
            continue
        if not t.get("find", True):
            lab[inside] = -1
            continue
        h = t.get("height_m")
        if h is None:
            u0, v0, u1, v1 = t["box_px"]
            best = min(inside, key=lambda i: np.hypot(uv[i][0] - (u0 + u1) / 2, uv[i][1] - (v0 + v1) / 2))
            lab[best] = 1
            continue
        dh = {i: abs(float(candidates[i].height_m) - float(h)) for i in inside}
        best = min(inside, key=lambda i: dh[i])
        for i in inside:
            if lab[i] == 1:
                continue
            lab[i] = 1 if (i == best and dh[i] <= height_tol_m) else (0 if dh[i] > height_tol_m else -1)
    return lab


def scene_of(name: str) -> str:
    """The scene of a real frame from its name: the prefix before the first ``-`` (``height``,
    ``breast``), or the whole name for ``depth-*`` frames (each lab recording is a scene)."""
    base = str(name).rstrip("/").split("/")[-1]
    if base.startswith("depth-"):
        return base
    return base.split("-", 1)[0]


def leave_one_scene_out(names: Sequence[str]) -> list[tuple[str, list[int], list[int]]]:
    """Leave-one-scene-out splits of frames by :func:`scene_of`.

    Returns
    -------
    list of (scene, train, test)
        One split per scene (sorted by name): ``test`` the indices of that scene's frames,
        ``train`` all the others.
    """
    scenes = [scene_of(n) for n in names]
    out = []
    for s in sorted(set(scenes)):
        test = [i for i, x in enumerate(scenes) if x == s]
        train = [i for i, x in enumerate(scenes) if x != s]
        out.append((s, train, test))
    return out


def evaluate_inputs(
    inputs: Sequence[str],
    detector_kwargs: dict[str, Any] | None = None,
    intrinsics: Any = None,
    depth_scale: float | None = None,
    progress: bool = False,
) -> list[FrameScore]:
    """Run :class:`PeopleDetector` on sample folders and score each against its ``truth.json``.

    Parameters
    ----------
    inputs : sequence of str
        Sample folders, or folders of them (studio or real layout, :func:`is_real_truth`).
    detector_kwargs : dict, optional
        :class:`PeopleDetector` arguments (``intrinsics`` is taken per frame).
    intrinsics, depth_scale :
        Override the samples' own (see :func:`pointloc.recordings.iter_frames`).
    progress : bool
        A tqdm bar on stderr.

    Returns
    -------
    list of FrameScore
        One per frame, in input order, with ``name`` (the folder), ``status``, ``misses`` and
        ``false_people``.

    Raises
    ------
    InputError
        An input frame has no truth.
    DataFileError
        A real ``truth.json`` is malformed (:func:`check_real_truth`).
    """
    from ..errors import InputError
    from ..recordings import count_frames, iter_frames
    from .detector import PeopleDetector

    kw = dict(detector_kwargs or {})
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=count_frames(inputs), unit="frame", file=sys.stderr, desc="people --truth", leave=False)
    out = []
    try:
        for fr in iter_frames(inputs, intrinsics, depth_scale):
            if not fr.truth:
                raise InputError(f"{fr.source}: no truth.json to score against (--truth wants sample folders)")
            real = is_real_truth(fr.truth)
            if real:
                check_real_truth(fr.truth, Path(fr.source) / "truth.json")
            det = PeopleDetector(**{**kw, "intrinsics": fr.intrinsics})
            res = det.detect(fr.depth, fr.color) if fr.depth is not None else det.detect_points(fr.points, fr.color)
            name = Path(fr.source).name
            if real:
                out.append(score_real_frame(res, fr.truth, fr.intrinsics, name=name, depth=fr.depth))
            else:
                sc = score_frame(res, fr.truth)
                sc.name, sc.status = name, res.status
                sc.misses = [{"person": m["id"], "cause": m["cause"]} for m in explain_misses(res, fr.truth)]
                out.append(sc)
            if bar is not None:
                bar.update(1)
    finally:
        if bar is not None:
            bar.close()
    return out


def report_lines(scores: Sequence[FrameScore]) -> list[str]:
    """What ``pointloc people --truth`` prints: the totals, false people per frame, the misses."""
    s = summarize(scores)
    found = s["tp"]
    expected = found + s["fn"]
    lines = [
        f"{s['frames']} frames: found {found} of {expected} people to find (recall {s['recall']:.3f}), "
        f"{s['fp']} false people (precision {s['precision']:.3f}, {s['false_per_frame']:.2f} false people a frame)",
    ]
    bad = [sc for sc in scores if sc.status != "ok"]
    if bad:
        lines.append(f"status not ok on {len(bad)} frames: " + ", ".join(f"{sc.name} ({sc.status})" for sc in bad))
    for sc in scores:
        for f in sc.false_people:
            extra = "".join(f", {k[:-2].replace('_', ' ')} {f[k]:.2f} m" for k in ("width_m", "head_width_m", "range_m")
                            if k in f)
            lines.append(f"false person: {sc.name}: {f['height_m']:.2f} m tall{extra}, {f['points']} voxels, p {f['p']:.2f}")
    for sc in scores:
        for m in sc.misses:
            why = m["cause"]
            c = m.get("candidate")
            if c is not None:
                why += f" (p {c['p']:.2f}, {c['height_m']:.2f} m tall, {c['points']} voxels)"
            lines.append(f"miss: {sc.name}: person {m['person']}: {why}")
    return lines
