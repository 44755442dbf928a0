"""Tests of the studio's pointing scene (pointloc.studio.scenes.pointing).

Ground truth is checked against the scene itself: ray casting (the eye -> fingertip ray meets
the target first), the renderer's object-id and depth images (the truth pixels are where the
eye and the fingertip are rendered) and OpenCV's Haar face detector on the rendered left image.
"""
from __future__ import annotations

import cv2
import numpy as np
import pytest

from pointloc.datasets import StereoSample
from pointloc.errors import InputError
from pointloc.studio import FAMILIES, generate
from pointloc.studio.scenes import pointing as P
from pointloc.transforms import Transform

SEEDS = [0, 1, 2, 3, 4, 5]


def _footprint_radius(o: dict) -> float:
    sx, _, sz = o["size_m"]
    return float(np.hypot(sx, sz) / 2) if o["shape"] == "box" else float(sx / 2)


def _half_width_x(o: dict) -> float:
    sx, _, sz = o["size_m"]
    if o["shape"] != "box":
        return sx / 2
    c, s = abs(np.cos(o["yaw_rad"])), abs(np.sin(o["yaw_rad"]))
    return (c * sx + s * sz) / 2


@pytest.fixture(scope="module")
def scenes() -> dict[int, P.PointingScene]:
    return {s: P.build_scene(s) for s in SEEDS}


@pytest.fixture(scope="module")
def rendered() -> tuple[P.PointingScene, np.ndarray, np.ndarray, object, object]:
    """One full-size (640x480) capture, used by the pixel-level and face-detector checks."""
    ps = P.build_scene(7)
    left, right, rl, rr = P.render_scene(ps, 7)
    return ps, left, right, rl, rr


def test_registered_family() -> None:
    assert set(FAMILIES) >= {"cube", "chessboard", "pointing", "people"}
    with pytest.raises(InputError):
        generate("no-such-family", 0)


@pytest.mark.parametrize("seed", SEEDS)
def test_ray_from_eye_through_fingertip_hits_target_first(scenes, seed) -> None:
    ps = scenes[seed]
    tr = ps.truth
    left2world = ps.world2left.inverse()
    eye = left2world.apply(tr["eye_m"])
    tip = left2world.apply(tr["fingertip_m"])
    d = (tip - eye) / np.linalg.norm(tip - eye)
    # beyond the fingertip (past the finger itself) the first object met is the target
    t, ids, _, _ = ps.scene.intersect(tip + 0.01 * d, d, exclude=[tr["ids"]["finger"]])
    assert int(ids[0]) == tr["target_id"]
    # and the target centre is on that ray (the arm was solved exactly)
    target = left2world.apply(tr["target_position_m"])
    off = np.linalg.norm(np.cross(target - eye, d))
    assert off < 1e-9
    # the fingertip is at arm's length from the shoulder
    assert 0.5 < tr["person"]["reach_m"] < 0.75
    # the eye is the person's right eye (the report's choice) and lies on the head's surface
    assert tr["eye"] == "right"
    head = ps.scene.get(tr["ids"]["head"])
    q = head.pose.inverse().apply(eye) / np.asarray(head.radii)
    assert abs(np.linalg.norm(q) - 1) < 1e-9


@pytest.mark.parametrize("seed", SEEDS)
def test_truth_geometry_is_consistent(scenes, seed) -> None:
    ps = scenes[seed]
    tr = ps.truth
    rig = ps.rig
    # pixels are the projections of the 3D truth in both cameras
    np.testing.assert_allclose(rig.left.project(np.array(tr["eye_m"])), tr["eye_px"], atol=1e-9)
    np.testing.assert_allclose(rig.right.project(rig.left2right.apply(np.array(tr["fingertip_m"]))),
                               tr["fingertip_px_right"], atol=1e-9)
    assert Transform.from_dict(tr["world2left"]).allclose(ps.world2left)
    # the floor plane: unit normal pointing up, the camera 1.45 m above it
    a, b, c, d = tr["floor"]
    assert np.isclose(np.linalg.norm([a, b, c]), 1.0)
    assert np.isclose(d, 1.45)
    objs = {o["id"]: o for o in tr["objects"]}
    assert 3 <= len(objs) <= 6
    assert tr["target_id"] in objs
    np.testing.assert_allclose(objs[tr["target_id"]]["position_m"], tr["target_position_m"])
    assert len({o["color_name"] for o in objs.values()}) == len(objs)  # distinct colours
    assert {o["shape"] for o in objs.values()} <= {"box", "cylinder", "ball"}
    assert any(o["label"] == "phone" for o in objs.values())
    n = np.array([a, b, c])
    for o in objs.values():
        p = np.array(o["position_m"])
        height = float(n @ p + d)  # centre above the floor, m
        assert height > o["size_m"][1] / 2 - 1e-9
        assert 0.4 - 1e-9 <= np.linalg.norm(p) <= 3.3
        # the object rests on the table, a stand or the floor: something is right below it
        w = ps.world2left.inverse()
        bottom = w.apply(p) + np.array([0.0, o["size_m"][1] / 2 - 1e-4, 0.0])
        t, ids, _, _ = ps.scene.intersect(bottom, [0.0, 1.0, 0.0], exclude=[o["id"]])
        assert t[0] < 2e-3 and ps.scene.get(int(ids[0])).label in ("table", "stand", "floor")
    # the face box holds both eyes
    x, y, wb, hb = tr["face_box"]
    for k in ("eye_px", "other_eye_px"):
        u, v = tr[k]
        assert x < u < x + wb and y < v < y + hb
    assert wb > 30


@pytest.mark.parametrize("spacing", [0.0, 0.12])
def test_minimum_spacing_between_objects(spacing) -> None:
    for seed in (10, 11, 12):
        tr = P.build_scene(seed, spacing_m=spacing, n_objects=5).truth
        objs = tr["objects"]
        assert len(objs) == 5
        for i, a in enumerate(objs):
            for b in objs[i + 1:]:
                pa, pb = np.array(a["position_m"]), np.array(b["position_m"])
                # the horizontal gap: left-frame x is world x; the floor plane gives the vertical
                up = np.array(tr["floor"][:3])
                dv = (pa - pb) - np.dot(pa - pb, up) * up
                gap = np.linalg.norm(dv) - _footprint_radius(a) - _footprint_radius(b)
                assert gap >= spacing - 1e-9


@pytest.mark.parametrize("gap", [0.02, 0.08, 0.16])
def test_row_gap_is_exact(gap) -> None:
    ps = P.build_scene(20, row_gap_m=gap, sweep="spacing")
    tr = ps.truth
    assert tr["sweep"] == "spacing" and tr["sweep_value"] == gap
    objs = {o["id"]: o for o in tr["objects"]}
    row = [objs[i] for i in tr["row_ids"]]
    assert len(row) == 3 and row[1]["id"] == tr["target_id"]
    left2world = ps.world2left.inverse()
    pos = [left2world.apply(o["position_m"]) for o in row]
    # a row along world x on one table: same depth, resting on the same surface
    assert abs(pos[0][2] - pos[2][2]) < 1e-9
    assert abs((pos[0][1] + row[0]["size_m"][1] / 2) - (pos[1][1] + row[1]["size_m"][1] / 2)) < 1e-9
    for a, b, pa, pb in zip(row[:2], row[1:], pos[:2], pos[1:]):
        g = pb[0] - pa[0] - _half_width_x(a) - _half_width_x(b)
        assert g == pytest.approx(gap, abs=1e-9)


@pytest.mark.parametrize("dist", [0.4, 1.0, 2.2, 3.0])
def test_target_distance(dist) -> None:
    ps = P.build_scene(30, target_distance_m=dist, sweep="distance")
    tr = ps.truth
    assert tr["target_distance_m"] == pytest.approx(dist, abs=1e-9)
    assert tr["sweep"] == "distance" and tr["sweep_value"] == dist
    for key, cam in (("target_px", ps.rig.left), ("target_px_right", ps.rig.right)):
        assert cam.in_image(np.array(tr[key]))[0]


def test_failure_case_options() -> None:
    tr = P.build_scene(40, occlusion=True, head_tilt_deg=25.0, skin_distractors=True, arm="left").truth
    assert tr["options"]["occlusion"] and tr["options"]["skin_distractors"]
    assert tr["person"]["arm"] == "left"
    ps = P.build_scene(40, occlusion=True, head_tilt_deg=25.0, skin_distractors=True, arm="left")
    labels = {o.label for o in ps.scene.objects}
    assert {"door", "cardboard_box"} <= labels
    # the tilted head: the line between the eyes is rolled by about 25 degrees in the image
    du, dv = np.subtract(tr["other_eye_px"], tr["eye_px"])
    assert 12 < abs(np.degrees(np.arctan2(dv, du))) < 40
    with pytest.raises(InputError):
        P.build_scene(0, n_objects=9)
    with pytest.raises(InputError):
        P.build_scene(0, target_distance_m=5.0)
    with pytest.raises(InputError):
        generate("pointing", 0, no_such_option=1)


def test_same_seed_same_scene() -> None:
    a, b = P.build_scene(3).truth, P.build_scene(3).truth
    assert a == b
    assert P.build_scene(4).truth != a


def test_rendered_truth_pixels(rendered) -> None:
    ps, left, right, rl, rr = rendered
    tr = ps.truth
    ids = tr["ids"]
    # the eye pixel sees the head, at the eye's depth
    for key, r, mkey in (("eye_px", rl, "eye_m"), ("eye_px_right", rr, None)):
        u, v = np.rint(tr[key]).astype(int)
        assert r.object_id[v, u] == ids["head"]
    u, v = np.rint(tr["eye_px"]).astype(int)
    assert rl.depth[v, u] == pytest.approx(tr["eye_m"][2], abs=0.01)
    # the fingertip pixel is on the finger (within 2 px of its rendered end)
    for key, r in (("fingertip_px", rl), ("fingertip_px_right", rr)):
        u, v = tr[key]
        vv, uu = np.nonzero(r.object_id == ids["finger"])
        assert len(uu) > 3
        assert np.min(np.hypot(uu - u, vv - v)) < 2.0
    # the target is seen at its pixel in both images
    for key, r in (("target_px", rl), ("target_px_right", rr)):
        u, v = np.rint(tr[key]).astype(int)
        assert r.object_id[v, u] == tr["target_id"]
    # the truth face box is the head's face region as rendered
    x, y, w, h = tr["face_box"]
    box = rl.object_id[int(y):int(y + h), int(x):int(x + w)]
    assert np.mean(box == ids["head"]) > 0.85


def _iou(a, b) -> float:
    ax, ay, aw, ah = a
    bx, by, bw, bh = b
    ix = max(0.0, min(ax + aw, bx + bw) - max(ax, bx))
    iy = max(0.0, min(ay + ah, by + bh) - max(ay, by))
    inter = ix * iy
    return inter / (aw * ah + bw * bh - inter)


def test_haar_cascade_finds_the_face(rendered) -> None:
    ps, left, _, _, _ = rendered
    cascade = cv2.CascadeClassifier(cv2.data.haarcascades + "haarcascade_frontalface_default.xml")
    faces = cascade.detectMultiScale(cv2.cvtColor(left, cv2.COLOR_RGB2GRAY), 1.1, 4)
    assert len(faces) >= 1
    assert max(_iou(f, ps.truth["face_box"]) for f in faces) > 0.5
    sample = StereoSample("t", None, left, left, ps.rig, ps.truth)
    assert P.haar_face_check([sample]) == [True]
    # a face box moved off the face is not matched
    moved = dict(ps.truth, face_box=[0.0, 0.0, 40.0, 40.0])
    assert P.haar_face_check([StereoSample("m", None, left, left, ps.rig, moved)]) == [False]


def test_generate_small_image() -> None:
    s = generate("pointing", 5, image_size=(160, 120))
    assert s.left.shape == (120, 160, 3) and s.right.shape == (120, 160, 3)
    assert s.left.dtype == np.uint8 and s.path is None
    assert s.rig.left.width == 160
    assert s.truth["target_id"] in {o["id"] for o in s.truth["objects"]}
