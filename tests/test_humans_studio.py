"""Chapter 6 on the bundled ``people-d435`` studio frames (exact truth): floor, positions,
heights, the shape checks against the report's chain, the floor re-fit and tracking."""
from __future__ import annotations

import numpy as np
import pytest

from pointloc import datasets
from pointloc.humans import PeopleDetector, Tracker
from pointloc.humans.evaluate import score_frame, summarize


@pytest.fixture(scope="module")
def frames():
    return datasets.load("people-d435")


@pytest.fixture(scope="module")
def runs(frames):
    """Each classifier over every frame, one detector per sequence (floor cached)."""
    out = {}
    for name, kw in (("none", {"classifier": "none"}), ("model", {}),
                     ("report", {"method": "report"})):
        res = []
        det, seq = None, object()
        for s in frames:
            if s.truth["sequence"] != seq:
                det, seq = PeopleDetector(s.intrinsics, **kw), s.truth["sequence"]
            res.append(det.detect(s.depth))
        out[name] = res
    return out


def test_floor_matches_truth_on_every_frame(frames, runs):
    for s, r in zip(frames, runs["model"]):
        assert r.status == "ok"
        t = np.asarray(s.truth["floor"])
        angle = np.degrees(np.arccos(min(1.0, float(r.floor.normal @ t[:3]))))
        assert angle < 1.0 and abs(r.floor.d - t[3]) < 0.03, s.name


def test_positions_and_heights_of_matched_people(frames, runs):
    pos, hgt = [], []
    for s, r in zip(frames, runs["model"]):
        T = [t for t in s.truth["people"]]
        for p in r.people:
            d = [np.linalg.norm(p.floor_position_m - np.asarray(t["floor_position_m"])) for t in T]
            if d and min(d) < 0.5:
                t = T[int(np.argmin(d))]
                pos.append(min(d))
                hgt.append(abs(p.height_m - t["height_m"]))
    assert len(pos) > 50
    assert np.median(pos) < 0.08 and np.percentile(pos, 90) < 0.25
    assert np.median(hgt) < 0.05


def test_shape_checks_beat_the_reports_chain(frames, runs):
    none = summarize([score_frame(r, s.truth) for s, r in zip(frames, runs["none"])])
    model = summarize([score_frame(r, s.truth) for s, r in zip(frames, runs["model"])])
    first = summarize([score_frame(r, s.truth) for s, r in zip(frames, runs["report"])])
    # without checks (the report's behaviour) the grid chain finds every expected person but
    # takes distractors for people
    assert none["recall"] >= 0.97 and none["distractor_frames"] > 0.5 and none["precision"] < 0.5
    # the shape model (quadratic, trained on other seeds) keeps most people and drops nearly
    # every distractor (measured: precision 0.84, recall 0.86, exact count 0.63, no distractor)
    assert model["distractor_frames"] <= 0.05
    assert model["precision"] >= 0.83 and model["recall"] >= 0.85 and model["count_exact"] >= 0.6
    # ... and beats the first version (3D chain with the linear model) on both counts
    assert model["precision"] > first["precision"] and model["recall"] > first["recall"]


def test_floor_refit_after_camera_bump(frames):
    seqs = {}
    for s in frames:
        seqs.setdefault(s.truth["sequence"], []).append(s)
    bumped = [v for v in seqs.values() if len({round(s.truth["camera_height_m"], 3) for s in v}) > 1]
    assert bumped, "people-d435 has a sequence with a camera bump"
    seq = bumped[0]
    det = PeopleDetector(seq[0].intrinsics)
    refits = []
    for s in seq:
        r = det.detect(s.depth)
        refits.append(r.floor_refit)
        t = np.asarray(s.truth["floor"])
        assert abs(r.floor.d - t[3]) < 0.03
    moved = [i for i in range(1, len(seq)) if seq[i].truth["camera_height_m"] != seq[i - 1].truth["camera_height_m"]]
    assert refits[0] and all(refits[i] for i in moved)
    assert sum(refits) <= 1 + len(moved) + 1


def test_tracker_ids_follow_true_people(frames):
    seqs = {}
    for s in frames:
        seqs.setdefault(s.truth["sequence"], []).append(s)
    agree, total = 0, 0
    for seq in seqs.values():
        det, tr = PeopleDetector(seq[0].intrinsics), Tracker(dt=3 / 30)
        pairs: dict[int, list[int]] = {}
        for s in seq:
            r = det.detect(s.depth)
            tr.update(r)
            for p in r.people:
                d = [np.linalg.norm(p.floor_position_m - np.asarray(t["floor_position_m"])) for t in s.truth["people"]]
                if d and min(d) < 0.4:
                    pairs.setdefault(s.truth["people"][int(np.argmin(d))]["id"], []).append(p.id)
        for ids in pairs.values():
            if len(ids) >= 3:
                agree += max(ids.count(i) for i in set(ids))
                total += len(ids)
    assert total > 30 and agree / total >= 0.85
