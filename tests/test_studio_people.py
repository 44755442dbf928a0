"""Tests of the ``people`` studio family (pointloc/studio/scenes/people.py, chapter 0).

Frames are rendered with a reduced D435 (same field of view, fewer pixels) to keep the tests
fast; the truth does not depend on the resolution except through pixel sampling.
"""
from __future__ import annotations

import json

import numpy as np
import pytest

from pointloc.errors import InputError
from pointloc.studio import sensors
from pointloc.studio.scenes import people


def small_d435(scale: float) -> sensors.D435:
    """A D435 with the 640x480 field of view at ``scale`` times the pixel count per axis."""
    w, h = int(640 * scale), int(480 * scale)
    f = 383.0 * scale
    return sensors.D435(width=w, height=h, fx=f, fy=f, cx=(w - 1) / 2, cy=(h - 1) / 2)


SMALL = small_d435(0.25)    # 160 x 120
MEDIUM = small_d435(0.5)    # 320 x 240


@pytest.fixture(scope="module")
def crowded():
    """Frames with many people and every distractor (sample, render) pairs."""
    out = []
    for seed, room in ((11, "room"), (4, "room"), (5, "corridor")):
        out.append(people.render_frame(seed, n_people=6, distractors=list(people.DISTRACTOR_LABELS),
                                       room=room, sensor=MEDIUM, with_color=False))
    return out


def person_points(render, ids):
    """Camera-frame points (N, 3) of the pixels showing objects ``ids``."""
    mask = np.isin(render.object_id, ids)
    return render.points_camera()[mask]


def test_heights_match_rendered_points(crowded):
    checked = 0
    for sample, ren in crowded:
        a, b, c, d = sample.truth["floor"]
        n = np.array([a, b, c])
        for p in sample.truth["people"]:
            if not p["head_visible"] or p["distance_m"] > 5.0:
                continue
            P = person_points(ren, p["object_ids"])
            top = float((P @ n + d).max())
            # the highest rendered point of the person is the top of the head
            assert abs(top - p["height_m"]) < 0.03, (p["id"], top, p["height_m"])
            assert top <= p["height_m"] + 1e-3
            assert 1.45 <= p["height_m"] <= 1.95
            assert p["height_m"] <= p["stature_m"] + 1e-6
            checked += 1
    assert checked >= 4


def test_positions_are_centroids_of_visible_points(crowded):
    for sample, ren in crowded:
        a, b, c, d = sample.truth["floor"]
        n = np.array([a, b, c])
        cam = sample.intrinsics.to_camera()
        for p in sample.truth["people"]:
            if p["visible_pixels"] == 0:
                continue
            # recompute the centroid independently from the true depth and the intrinsics
            rows, cols = np.nonzero(np.isin(ren.object_id, p["object_ids"]))
            z = ren.depth[rows, cols].astype(float)
            P = cam.backproject(np.column_stack([cols, rows]).astype(float), z)
            assert np.allclose(P.mean(axis=0), p["position_m"], atol=2e-4)
            assert p["visible_pixels"] == len(rows)
            assert p["distance_m"] == pytest.approx(np.linalg.norm(p["position_m"]), abs=1e-3)
            # the foot point lies on the floor, below the body
            f = np.array(p["floor_position_m"])
            assert abs(f @ n + d) < 1e-4
            horiz = np.array(p["position_m"]) - f
            horiz -= (horiz @ n) * n
            assert np.linalg.norm(horiz) < 0.45
            x, y, w, h = p["box_px"]
            assert cols.min() == x and rows.min() == y and cols.max() == x + w - 1 and rows.max() == y + h - 1


def test_floor_plane_fits_rendered_floor(crowded):
    for sample, ren in crowded:
        a, b, c, d = sample.truth["floor"]
        n = np.array([a, b, c])
        assert np.linalg.norm(n) == pytest.approx(1.0, abs=1e-6)
        assert d == pytest.approx(sample.truth["camera_height_m"], abs=1e-4)
        assert b < -0.9          # up is roughly the camera's -y
        mask = np.isin(ren.object_id, sample.truth["floor_object_ids"])
        assert mask.sum() > 500
        P = ren.points_camera()[mask]
        assert np.median(np.abs(P @ n + d)) < 0.01
        assert np.max(np.abs(P @ n + d)) < 1e-3
        # the noisy sensor depth of the floor agrees with the plane on average, too
        Z = sample.depth[mask]
        ok = np.isfinite(Z)
        cam = sample.intrinsics.to_camera()
        rows, cols = np.nonzero(mask)
        Q = cam.backproject(np.column_stack([cols[ok], rows[ok]]).astype(float), Z[ok])
        assert abs(np.median(Q @ n + d)) < 0.02


def test_truth_is_consistent_and_json_ready(crowded):
    for sample, ren in crowded:
        json.dumps(sample.truth)
        t = sample.truth
        groups = [set(p["object_ids"]) | set(p["carried_object_ids"]) for p in t["people"]]
        groups += [set(o["object_ids"]) for o in t["distractors"] + t["furniture"]]
        groups += [set(t["floor_object_ids"])]
        allids = [i for g in groups for i in g]
        assert len(allids) == len(set(allids)), "an object belongs to two things"
        for p in t["people"]:
            assert len(p["object_ids"]) == len(people.PERSON_PART_LABELS)
            assert 0.0 <= p["visible_fraction"] <= p["in_image_fraction"] + 1e-9 <= 1.0 + 1e-9
            if p["visible_pixels"] == 0:
                assert p["visible_fraction"] < 0.02
        ids = [p["id"] for p in t["people"]]
        assert len(ids) == len(set(ids))
        assert t["n_people"] == len(t["people"])
        assert {o["label"] for o in t["distractors"]} <= set(people.DISTRACTOR_LABELS)
        assert sample.depth.shape == (MEDIUM.height, MEDIUM.width)
        assert sample.depth.dtype == np.float32


def test_distractors_are_not_people():
    sample, ren = people.render_frame(8, n_people=0, distractors=list(people.DISTRACTOR_LABELS),
                                      sensor=SMALL, with_color=False)
    t = sample.truth
    assert t["people"] == [] and t["n_people"] == 0
    labels = sorted(o["label"] for o in t["distractors"])
    assert labels == sorted(people.DISTRACTOR_LABELS)
    for o in t["distractors"]:
        assert o["height_m"] > 0.8
    # some human-sized look-alikes are in view
    seen = [o for o in t["distractors"] if o["visible_pixels"] > 0 and o["height_m"] > 1.4]
    assert len(seen) >= 3
    # the look-alikes are rendered (and none of them is listed as a person)
    dis_ids = set().union(*[set(o["object_ids"]) for o in t["distractors"]])
    assert dis_ids & set(np.unique(ren.object_id).tolist())


def test_sequence_people_move_continuously():
    frames = [people.render_frame(21, n_people=5, distractors=["coat_rack", "plant"], sequence=2,
                                  frame=f, sensor=SMALL, with_color=False)[0] for f in range(0, 5)]
    t0 = frames[0].truth
    walkers = [p["id"] for p in t0["people"] if p["pose"] == "walking"]
    assert walkers, "the sequence should contain walking people"
    for s in frames[1:]:
        t = s.truth
        assert [p["id"] for p in t["people"]] == [p["id"] for p in t0["people"]]
        assert t["world2cam"] == t0["world2cam"] and t["floor"] == t0["floor"]
        assert [o["floor_position_m"] for o in t["distractors"]] == [o["floor_position_m"] for o in t0["distractors"]]
    dt = 1.0 / people.FPS
    for k, p0 in enumerate(t0["people"]):
        track = np.array([s.truth["people"][k]["floor_position_m"] for s in frames])
        steps = np.linalg.norm(np.diff(track, axis=0), axis=1)
        if p0["pose"] == "walking":
            speed = steps / dt
            assert np.all(speed > 0.6) and np.all(speed < 2.0), speed
            # the reported velocity matches the motion between frames
            v = np.array([s.truth["people"][k]["velocity_m_s"] for s in frames[1:-1]])
            fd = (track[2:] - track[:-2]) / (2 * dt)
            assert np.allclose(v, fd, atol=0.05)
            assert np.all(np.abs(np.diff(speed)) < 0.1)    # smooth
        else:
            assert np.all(steps < 1e-9)
    # a later frame continues the same path (not a new layout)
    later = people.render_frame(21, n_people=5, distractors=["coat_rack", "plant"], sequence=2, frame=30,
                                sensor=SMALL, with_color=False)[0]
    for k, p0 in enumerate(t0["people"]):
        moved = np.linalg.norm(np.subtract(later.truth["people"][k]["floor_position_m"], p0["floor_position_m"]))
        assert moved < 1.6   # at most ~1.5 m/s for one second
        assert later.truth["people"][k]["stature_m"] == p0["stature_m"]


def test_camera_bump_moves_the_floor():
    kw = dict(n_people=2, sequence=0, camera_motion="bump", camera_bump_frame=3, sensor=SMALL, with_color=False)
    before, _ = people.render_frame(2, frame=2, **kw)
    after, ren = people.render_frame(2, frame=3, **kw)
    assert before.truth["floor"] != after.truth["floor"]
    assert abs(before.truth["camera_height_m"] - after.truth["camera_height_m"]) > 0.07
    a, b, c, d = after.truth["floor"]
    P = ren.points_camera()[np.isin(ren.object_id, after.truth["floor_object_ids"])]
    assert np.median(np.abs(P @ np.array([a, b, c]) + d)) < 0.01
    # world foot points map to the camera-frame ones through world2cam, before and after
    from pointloc.transforms import Transform
    for s in (before, after):
        w2c = Transform.from_dict(s.truth["world2cam"])
        for p in s.truth["people"]:
            assert np.allclose(w2c.apply(p["floor_position_world_m"]), p["floor_position_m"], atol=1e-4)


def test_determinism():
    kw = dict(n_people=3, sensor=SMALL)
    a = people.generate(13, **kw)
    b = people.generate(13, **kw)
    c = people.generate(14, **kw)
    assert np.array_equal(a.depth, b.depth, equal_nan=True)
    assert np.array_equal(a.color, b.color)
    assert json.dumps(a.truth, sort_keys=True) == json.dumps(b.truth, sort_keys=True)
    assert not np.array_equal(a.depth, c.depth, equal_nan=True)
    assert a.color.shape == (SMALL.height, SMALL.width, 3) and a.color.dtype == np.uint8


def test_full_size_d435_frame():
    s = people.generate(3, n_people=2, distractors=["pillar"], with_color=False)
    assert s.depth.shape == (480, 640) and s.color is None
    assert s.intrinsics.fx == pytest.approx(383.0)
    assert s.truth["sensor"] == "d435"
    assert 1.0 <= s.truth["camera_height_m"] <= 1.5
    valid = np.isfinite(s.depth)
    assert 0.5 < valid.mean() < 1.0


def test_sequence_params_make_a_dataset_plan():
    plan = people.sequence_params()
    assert len(plan) >= 60
    assert {d["n_people"] for d in plan} <= set(range(7))
    assert min(d["n_people"] for d in plan) == 0 and max(d["n_people"] for d in plan) == 6
    assert set().union(*[set(d["distractors"]) for d in plan]) == set(people.DISTRACTOR_LABELS)
    assert all(d["sensor"] == "d435" for d in plan)
    for q in {d["sequence"] for d in plan}:
        fr = [d["frame"] for d in plan if d["sequence"] == q]
        assert fr == sorted(fr) and len(set(fr)) == len(fr)
    assert any(d["camera_motion"] == "bump" for d in plan)


@pytest.mark.parametrize("kw", [dict(room="garden"), dict(sensor="kinect2"), dict(n_people=9),
                                dict(distractors=["lamp"]), dict(frame=-1), dict(camera_motion="shake"),
                                dict(camera_height_m=5.0), dict(walk_prob=1.5), dict(room_size_m=(1.0, 1.0)),
                                dict(seed=-1), dict(sequence=-2)])
def test_bad_parameters(kw):
    kw = dict(kw)
    seed = kw.pop("seed", 0)
    with pytest.raises(InputError):
        people.generate(seed, **kw)


def test_kinect1_frame():
    s = people.generate(6, n_people=1, distractors=[], sensor="kinect1", with_color=False)
    assert s.intrinsics.fx == pytest.approx(525.0)
    assert s.truth["sensor"] == "kinect1"
    # nothing is measured beyond the Kinect's range
    assert np.nanmax(s.depth) <= s.truth["max_range_m"] + 0.01


# --- the cluttered variant (issue 15) -----------------------------------------------------------
def small_kinect(scale: float) -> sensors.KinectV1:
    """The real-records Kinect v1 with its 640x480 field of view at ``scale`` times the pixels per axis."""
    w, h = int(640 * scale), int(480 * scale)
    f = 525.0 * scale
    return sensors.KinectV1(width=w, height=h, fx=f, fy=f, cx=(w - 1) / 2, cy=(h - 1) / 2)


@pytest.fixture(scope="module")
def cluttered():
    from pointloc.studio.scenes import clutter

    frames = [people.render_frame(seed, clutter=True, sensor=small_kinect(0.5), with_color=False)
              for seed in (1, 4, 7, 8)]
    return frames, clutter.CLUTTER_LABELS


def test_clutter_objects_truth(cluttered):
    """Every clutter object is a truth distractor; its visible points never rise above its truth
    height and reach it when it is in full view; the robot is 1.25-1.35 m tall."""
    frames, labels = cluttered
    seen = set()
    for s, r in frames:
        assert s.truth["clutter"] is True and s.name.startswith("people-clutter-")
        assert not [d for d in s.truth["distractors"] if d["label"] not in labels]
        nrm, d0 = np.asarray(s.truth["floor"][:3]), s.truth["floor"][3]
        for d in s.truth["distractors"]:
            P = person_points(r, d["object_ids"])
            # plants and coat racks are the plain family's (its coat rack's truth height leaves
            # out the 3 cm finial ball; the bundled data keep that truth)
            if len(P) < 30 or d["label"] in ("plant", "coat_rack"):
                continue
            seen.add(d["label"])
            top = float((P @ nrm + d0).max())
            assert top <= d["height_m"] + 0.01, d
            if d["visible_fraction"] > 0.97 and d["box_px"][1] > 0:  # all of it in view
                assert top >= d["height_m"] - 0.04, d
            if d["label"] == "robot":
                assert 1.25 <= d["height_m"] <= 1.35
    assert len(seen) >= 5, seen  # the four frames show most of the six new kinds


def test_clutter_people_against_walls_and_in_range(cluttered):
    frames, _ = cluttered
    places = []
    for s, _ in frames:
        walls = s.truth["room"]["walls_world_m"]
        for p in s.truth["people"]:
            places.append(p["placement"])
            if p["placement"] == "free":
                continue
            assert 0.5 - 1e-6 <= p["ground_distance_m"] <= 5.0 + 1e-6
            if p["placement"] == "wall":
                x, _, z = p["floor_position_world_m"]
                gap = min(x - walls["x0"], walls["x1"] - x, walls["z1"] - z)
                # the back 2 to 12 cm from the wall (the foot point is half the torso in front)
                assert p["torso_depth_m"] / 2 + 0.02 - 1e-3 <= gap <= p["torso_depth_m"] / 2 + 0.12 + 1e-3, p
    assert places.count("wall") >= 3 and places.count("furniture") >= 2
    added = [p["stature_m"] for s, _ in frames for p in s.truth["people"] if p["placement"] != "free"]
    assert all(1.40 - 1e-6 <= h <= 2.0 + 1e-6 for h in added)


def test_clutter_is_seeded_and_leaves_plain_frames_alone():
    a = people.generate(7, clutter=True, sensor=small_kinect(0.25), with_color=False)
    b = people.generate(7, clutter=True, sensor=small_kinect(0.25), with_color=False)
    assert np.array_equal(np.isnan(a.depth), np.isnan(b.depth)) and np.nanmax(np.abs(a.depth - b.depth)) == 0
    assert json.dumps(a.truth) == json.dumps(b.truth)
    plain = people.generate(7, sensor=SMALL, with_color=False)
    again = people.generate(7, sensor=SMALL, with_color=False, clutter=False)
    assert json.dumps(plain.truth) == json.dumps(again.truth) and "clutter" not in plain.truth
    assert all("placement" not in p for p in plain.truth["people"])
    with pytest.raises(InputError):
        people.generate(7, clutter="yes")


def test_kinect1_real_sensor_name():
    s = people.generate(3, n_people=1, distractors=[], sensor="kinect1-real", with_color=False)
    assert s.truth["sensor"] == "kinect1-real" and s.intrinsics.fx == pytest.approx(525.0)
    z = s.depth[np.isfinite(s.depth)]
    # every depth is a 1/6 px disparity level (to the 1 mm of the stored frame)
    k = 525.0 * 0.075 / z * 6
    assert np.all(np.abs(k - np.round(k)) <= (0.5e-3 + 1e-5) * 525.0 * 0.075 * 6 / z ** 2)
