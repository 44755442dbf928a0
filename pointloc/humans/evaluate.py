"""Scoring people detections against studio ground truth (chapter 6).

The rule, applied alike to every method compared: a truth person counts ("is expected") when their head is visible, at least ``min_visible``
of their silhouette is visible and their horizontal distance from the camera is at most
``max_range_m``; people who are not expected may be detected or missed freely. Detections and
truth people are matched one to one (Hungarian algorithm) on their floor positions within
``match_m``; an unmatched detection is a false positive, and it is a "distractor hit" when it
lies within ``match_m`` of a distractor (a coat rack, pillar, cabinet...).

Notebook: ``notebooks/06-human-detection.ipynb``.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import linear_sum_assignment

from .detector import Detection, Person

__all__ = ["FrameScore", "score_frame", "summarize", "expected_people", "explain_misses", "label_candidates"]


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
        reported as a person), ``median_position_error_m``, and ``by_range``: one row per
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
