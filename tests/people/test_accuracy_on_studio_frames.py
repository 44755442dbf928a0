"""Chapter 6 on the bundled ``people-d435`` studio frames (exact truth): floor, positions,
heights, the shape checks against the report's chain (the issue's accuracy bars), fresh seeds,
the floor re-fit and tracking; and the pieces of the accuracy work (boosted trees, depth-image
profiles, walls under a low ceiling)."""
from __future__ import annotations

import numpy as np
import pytest

from pointloc import datasets
from pointloc.humans import PeopleConfig, PeopleDetector, Tracker
from pointloc.humans.boost import BoostedTrees, fit_boosted_trees
from pointloc.humans.evaluate import score_frame, summarize
from pointloc.humans.shape import image_profile, leg_profile


@pytest.fixture(scope="module")
def frames():
    return datasets.load("people-d435")


@pytest.fixture(scope="module")
def runs(frames):
    """Each classifier over every frame, one detector per sequence (floor cached)."""
    out = {}
    for name, cfg in (("none", PeopleConfig().replace(classifier={"kind": "none"})), ("model", PeopleConfig()),
                      ("report", PeopleConfig(method="report"))):
        res = []
        det, seq = None, object()
        for s in frames:
            if s.truth["sequence"] != seq:
                det, seq = PeopleDetector(s.intrinsics, cfg), s.truth["sequence"]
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
    # measured 3.0 cm median (the surface offset: 7.1 cm without it), 90th percentile 8 cm
    assert np.median(pos) < 0.05 and np.percentile(pos, 90) < 0.25
    assert np.median(hgt) < 0.05


def test_shape_checks_beat_the_reports_chain(frames, runs):
    none = summarize([score_frame(r, s.truth) for s, r in zip(frames, runs["none"])])
    model = summarize([score_frame(r, s.truth) for s, r in zip(frames, runs["model"])])
    first = summarize([score_frame(r, s.truth) for s, r in zip(frames, runs["report"])])
    # without checks (the report's behaviour) the grid chain finds every expected person but
    # takes distractors for people
    assert none["recall"] >= 0.97 and none["distractor_frames"] > 0.5 and none["precision"] < 0.5
    # the boosted-trees model (depth-image profiles, occlusion and neighbour measures, trained
    # on seeds 5000-6399, the depth-step mask and the column bridge in the chain): every one of
    # the accuracy bars (measured: precision 0.978, recall 0.978 = 91 of 93, exact
    # count 0.933, distractors in 1.7 % of the frames; before the column bridge the recall was
    # 0.946 and the exact count 0.900)
    assert model["precision"] >= 0.95
    assert model["recall"] >= 0.95
    assert model["count_exact"] >= 0.90
    assert model["distractor_frames"] < 0.05
    # ... and it beats the first version (3D chain with the linear model) on both counts
    assert model["precision"] > first["precision"] and model["recall"] > first["recall"]


def test_fresh_seeds_meet_the_accuracy_bars():
    """Single frames of fresh studio seeds, the first 20 of the hold-out 10000-10199 (never used
    for training or for a choice): the issue's precision, recall, exact-count and distractor
    bars (measured on these 20: precision 1.0, recall 0.971 = 34 of 35, exact count 0.95, no
    distractor; on all 200: 0.985, 0.977, 0.935, 2.0 %)."""
    from pointloc.studio.scenes import people

    scores = []
    for seed in range(10000, 10020):
        s = people.generate(seed, sensor="d435", with_color=False)
        scores.append(score_frame(PeopleDetector(s.intrinsics).detect(s.depth), s.truth))
    r = summarize(scores)
    assert r["tp"] + r["fn"] >= 30  # enough people for the rates to mean something
    assert r["precision"] >= 0.95 and r["recall"] >= 0.95
    assert r["count_exact"] >= 0.90 and r["distractor_frames"] < 0.05


def test_boosted_trees_learn_and_round_trip():
    """The trees separate a non-linear (ring) class boundary, deterministically, and survive
    to_dict / from_dict."""
    rng = np.random.default_rng(1)
    X = rng.uniform(-1, 1, (600, 3))
    y = (np.hypot(X[:, 0], X[:, 1]) < 0.6).astype(int)
    names = ("a", "b", "noise")
    m1 = fit_boosted_trees(X[:400], y[:400], names, n_trees=150, depth=3, learning_rate=0.1)
    m2 = fit_boosted_trees(X[:400], y[:400], names, n_trees=150, depth=3, learning_rate=0.1)
    np.testing.assert_array_equal(m1.decision(X), m2.decision(X))
    acc = np.mean((m1.decision(X[400:]) > 0) == y[400:])
    assert acc >= 0.93
    m3 = BoostedTrees.from_dict(m1.to_dict())
    np.testing.assert_array_equal(m1.decision(X), m3.decision(X))
    f = {"a": float(X[0, 0]), "b": float(X[0, 1]), "noise": float(X[0, 2])}
    assert m1.probability(f) == pytest.approx(1 / (1 + np.exp(-m1.decision(X[:1])[0])))


def _silhouette(width_at, z=3.0, top_y=-0.3, shape=(480, 640), f=383.0):
    """Depth image of a flat silhouette facing a level camera at depth ``z``: a pixel is on it
    when its point's |x| < width_at(d) / 2, d = depth below the top (m)."""
    h, w = shape
    v, u = np.mgrid[0:h, 0:w].astype(float)
    X = (u - (w - 1) / 2) * z / f
    Y = (v - (h - 1) / 2) * z / f
    d = Y - top_y
    inside = (d >= 0) & (np.abs(X) < width_at(np.clip(d, 0, None)) / 2)
    return np.where(inside, z, np.nan).astype(np.float32)


def test_image_profile_tells_head_and_shoulders_from_a_box():
    intr = (383.0, 383.0, 319.5, 239.5)
    up = np.array([0.0, -1.0, 0.0])

    def person(d):
        return np.where(d < 0.22, 0.18, np.where(d < 0.28, 0.12, 0.46))

    def box(d):
        return np.full_like(d, 0.46)

    head = np.array([0.0, -0.3, 3.0])
    p = image_profile(_silhouette(person), intr, head, up)
    b = image_profile(_silhouette(box), intr, head, up)
    assert p["i_head_w"] == pytest.approx(0.18, abs=0.02) and p["i_sh_w"] == pytest.approx(0.46, abs=0.02)
    assert p["i_neck_w"] == pytest.approx(0.12, abs=0.02)
    assert p["i_head_ratio"] < 0.45 and p["i_neck_ratio"] < 0.75
    assert b["i_head_ratio"] == pytest.approx(1.0, abs=0.05) and b["i_neck_ratio"] > 0.95
    # no depth near the head: every measure is -1 (unknown), not a silent zero
    empty = image_profile(np.full((480, 640), np.nan, np.float32), intr, head, up)
    assert set(empty.values()) == {-1.0}


def test_legs_are_two_runs_a_pole_is_one():
    intr = (383.0, 383.0, 319.5, 239.5)
    up = np.array([0.0, -1.0, 0.0])
    cam_h = 1.3
    z = 3.0
    h, w = 480, 640
    v, u = np.mgrid[0:h, 0:w].astype(float)
    X = (u - 319.5) * z / 383.0
    H = cam_h - (v - 239.5) * z / 383.0  # height above the floor of the pixel's point
    band = (H > 0.0) & (H < 1.0)
    legs = band & (np.abs(np.abs(X) - 0.1) < 0.06)  # two 12 cm legs, 8 cm apart
    pole = band & (np.abs(X) < 0.025)
    base = np.array([0.0, cam_h, z])
    a = leg_profile(np.where(legs, z, np.nan).astype(np.float32), intr, base, up)
    b = leg_profile(np.where(pole, z, np.nan).astype(np.float32), intr, base, up)
    assert a["i_leg_runs"] == 2 and a["i_leg_w"] == pytest.approx(0.24, abs=0.02)
    assert b["i_leg_runs"] == 1 and b["i_leg_w"] == pytest.approx(0.05, abs=0.015)
    assert a["i_leg_fill"] == b["i_leg_fill"] == 1.0


def test_low_ceiling_is_not_a_wall():
    """A ceiling 2.45 m high (inside the 2.5 m height band; studio rooms have ceilings from
    2.4 m) used to turn every floor cell under it into a "wall", dropping the person-sized
    box standing there; walls must also rise through 2.05-2.4 m."""
    from test_chain_stages import D435, _raycast_boxes

    boxes = [([-0.25, 4.0, 0.0], [0.2, 4.3, 1.75]), ([-4.0, 1.0, 2.45], [4.0, 9.0, 2.7])]
    depth, _ = _raycast_boxes(D435, (1.3, 10.0), boxes)
    none = PeopleConfig().replace(classifier={"kind": "none"})
    old = PeopleDetector(D435, none.replace(grid={"wall_mid_m": None, "drop_above_head": False}))
    new = PeopleDetector(D435, none, debug=True)
    a = [old.detect(depth) for _ in range(2)][-1]
    b = [new.detect(depth) for _ in range(2)][-1]
    assert a.count == 0
    assert b.count >= 1  # (a flat 45 cm top may give two heads without the shape checks)
    for p in b.people:
        assert abs(p.floor_position_m[0] + 0.025) < 0.3 and p.height_m == pytest.approx(1.75, abs=0.06)
    assert b.stage_data["wall_cells"].sum() == 0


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
