"""Tests of the locate pipeline (pointloc.pipeline.locate, `pointloc locate`, bench_locate)."""
from __future__ import annotations

import json

import numpy as np
import pytest

from pointloc import features as F
from pointloc import fingertip as FT
from pointloc import skin as SK
from pointloc.bench_locate import STAGES, bench_locate
from pointloc.cli import main
from pointloc.datasets import write_stereo_sample
from pointloc.errors import InputError
from pointloc.io import write_image
from pointloc.pipeline import STATUSES, evaluate_locate, locate
from pointloc import datasets
from pointloc.studio.sensors import webcam_rig

# two of the bundled `pointing-30` trials (JPEG pairs, one calibrated rig)
TRIALS = (1, 10)


@pytest.fixture(scope="module")
def scenes():
    try:
        samples = datasets.load("pointing-30")
    except Exception as e:  # pragma: no cover - the bundled data is part of the repository
        pytest.fail(f"bundled dataset pointing-30 unavailable: {e}")
    return [samples[i] for i in TRIALS]


@pytest.fixture(scope="module")
def results(scenes):
    return [locate(s.left, s.right, s.rig) for s in scenes]


def test_locate_finds_the_pointed_object_in_3d(scenes, results):
    for s, r in zip(scenes, results):
        t = s.truth
        assert r.status == "ok"
        assert F.box_iou(r.face, t["face_box"]) >= 0.5
        assert np.hypot(*(r.eye - t["eye_px"])) <= 5.0
        assert np.hypot(*(r.fingertip - t["fingertip_px"])) <= 5.0
        e = evaluate_locate(r, t)
        assert e["correct"], (s.name, e)
        assert e["error_m"] <= 0.03, (s.name, e)
        # the eye and the fingertip are triangulated within a few centimetres (at about 2 m,
        # one pixel of disparity is 2 cm of depth)
        assert np.linalg.norm(r.eye_m - t["eye_m"]) < 0.05
        assert np.linalg.norm(r.fingertip_m - t["fingertip_m"]) < 0.05


def test_result_json_has_the_documented_keys(results):
    d = json.loads(json.dumps(results[0].to_dict()))
    for k in ("status", "face", "eye", "fingertip", "target", "timing_ms"):
        assert k in d
    for k in ("pixel", "pixel_right", "disparity_px", "position_m", "distance_m", "label", "position_source",
              "position_ray_m", "position_stereo_m", "color_rgb"):
        assert k in d["target"]
    assert len(d["target"]["position_m"]) == 3 and d["target"]["distance_m"] > 0
    assert set(STAGES) <= set(d["timing_ms"])
    assert d["target"]["distance_m"] == pytest.approx(np.linalg.norm(d["target"]["position_m"]))


def test_no_face_is_a_status_not_an_error():
    rig = webcam_rig()
    blank = np.full((480, 640, 3), 128, np.uint8)
    r = locate(blank, blank, rig)
    assert r.status == "no-face" and r.status in STATUSES and r.target is None
    assert r.to_dict()["timing_ms"]["total"] >= 0


def test_rig_that_does_not_fit_the_images_is_an_error(scenes):
    s = scenes[0]
    with pytest.raises(InputError):
        locate(s.left[:240, :320], s.right[:240, :320], s.rig)
    with pytest.raises(InputError):
        locate(s.left, s.right[:, :600], s.rig)


def test_cli_locate_json_and_errors(scenes, tmp_path, capsys):
    s = scenes[1]
    folder = write_stereo_sample(tmp_path / "trial", s.left, s.right, s.rig, s.truth)  # PNG
    args = ["locate", "--left", str(folder / "left.png"), "--right", str(folder / "right.png"),
            "--rig", str(folder / "rig.json")]
    assert main(args + ["--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["status"] == "ok"
    assert evaluate_locate_dict(d, s.truth)
    assert main(args) == 0
    assert "target" in capsys.readouterr().out
    # unreadable image: exit 2, one line on stderr
    bad = tmp_path / "bad.png"
    bad.write_bytes(b"not a png")
    assert main(["locate", "--left", str(bad), "--right", str(folder / "right.png"),
                 "--rig", str(folder / "rig.json")]) == 2
    assert "error" in capsys.readouterr().err
    # images that do not fit the rig: exit 2
    small = tmp_path / "small.png"
    write_image(small, s.left[:240, :320])
    assert main(["locate", "--left", str(small), "--right", str(small), "--rig", str(folder / "rig.json")]) == 2
    # a missing rig file: exit 2
    assert main(["locate", "--left", str(folder / "left.png"), "--right", str(folder / "right.png"),
                 "--rig", str(tmp_path / "none.json")]) == 2


def evaluate_locate_dict(d, truth):
    """The JSON target is the true target within 5 cm."""
    X = np.asarray(d["target"]["position_m"])
    return np.linalg.norm(X - truth["target_position_m"]) < 0.05


def test_evaluate_locate_scores_against_truth(scenes, results):
    e = evaluate_locate(results[0], scenes[0].truth)
    assert e["chosen_id"] == scenes[0].truth["target_id"]
    from pointloc.pipeline import LocateResult

    assert not evaluate_locate(LocateResult("no-face"), scenes[0].truth)["correct"]


def test_bench_locate_rows(scenes):
    rows = bench_locate(scenes[:1], repeats=1, warmup=0)
    stages = [r["stage"] for r in rows]
    assert stages[: len(STAGES)] == list(STAGES)
    assert all(r["runs"] == 1 for r in rows[: len(STAGES)])
    assert rows[len(STAGES)]["stage"] == "depth_3d"
    assert rows[len(STAGES) + 1]["stage"] == "cpu_total" and rows[len(STAGES) + 1]["runs"] == 1
    # the OpenCV peer's same steps beside ours; its total is its steps' sum
    peer = {r["stage"]: r["peer_median_ms"] for r in rows[:-1] if r["peer_median_ms"] is not None}
    assert set(peer) == {"face_eye", "rectify", "depth_3d", "total", "cpu_total"}
    assert peer["total"] >= peer["face_eye"] + peer["rectify"] + peer["depth_3d"] - 1e-6
    assert rows[-1]["width"] == 640 and rows[-1]["height"] == 480
    with pytest.raises(InputError):
        bench_locate([], repeats=1)


# trials of `pointing-30` whose finger points toward the cameras: the tip lies inside the hand's
# silhouette (the 2D methods miss it by > 10 px) and is found as the hand's farthest point from
# the eye in depth
FORESHORTENED = (8, 14)


@pytest.fixture(scope="module")
def foreshortened():
    samples = datasets.load("pointing-30")
    return [samples[i] for i in FORESHORTENED]


def test_fingertip_pointing_at_the_cameras_is_found_in_depth(foreshortened):
    for s in foreshortened:
        t = s.truth
        flat = FT.detect_features(s.left)
        assert np.hypot(*(flat.fingertip - t["fingertip_px"])) > 10.0  # inside the silhouette
        r = locate(s.left, s.right, s.rig)
        assert r.status == "ok"
        assert np.hypot(*(r.fingertip - t["fingertip_px"])) <= 5.0, s.name
        assert np.linalg.norm(r.fingertip_m - t["fingertip_m"]) < 0.08, s.name
        e = evaluate_locate(r, t)
        assert e["correct"] and e["error_m"] <= 0.03, (s.name, e)
        # the line of sight runs nearly along the viewing direction: the centre is the blob's own
        # stereo centre, and the ray's point is kept beside it
        assert r.target["position_source"] == "stereo"
        assert r.target["position_m"] == r.target["position_stereo_m"]
        assert len(r.target["position_ray_m"]) == 3
        # without the depth fingertip the same trial's tip is the 2D one, off by > 10 px
        r2 = locate(s.left, s.right, s.rig, stereo_tip_m=0.0)
        assert np.hypot(*(r2.fingertip - t["fingertip_px"])) > 10.0


def test_fingertip_by_depth_scores_the_2d_tip(foreshortened):
    from pointloc import los
    from pointloc.hands import fingertip_by_depth

    s = foreshortened[1]
    t = s.truth
    view = los.stereo_view(s.rig, s.left, s.right)
    fe = F.detect_face_and_eye(s.left)
    hand, tip, _, _ = FT.detect_hand_and_fingertip(s.left, fe.face, fe.eye)
    # the eye at its true position, in the rectified left frame (X_rect = R1 X_left)
    E_rect = view.R1 @ np.asarray(t["eye_m"], float)
    d_eye = view.f * view.baseline / E_rect[2]
    out = fingertip_by_depth(view, hand.mask, E_rect, d_eye)
    assert out is not None
    uv, T, reach, reach_at, disparity_at = out
    assert np.hypot(*(uv - t["fingertip_px"])) <= 5.0
    # the reach is the eye-to-fingertip distance within a few centimetres
    assert abs(reach - np.linalg.norm(np.subtract(t["fingertip_m"], t["eye_m"]))) < 0.06
    # the 2D tip (the wrist end) is much nearer the eye
    assert reach - reach_at(tip) > 0.1
    assert disparity_at(t["fingertip_px"]) > d_eye


def test_bench_section_quick_runs_the_bundled_trials():
    from pointloc.bench_locate import bench_section

    rows = bench_section(quick=True)
    assert rows[-1]["samples"] == 6 and rows[-1]["repeats"] == 1
    total = next(r for r in rows if r["stage"] == "total")
    assert total["runs"] == 6 and total["median_ms"] > 0


def test_thin_finger_lost_by_the_mask_is_grown_back():
    # pointing-30 trial 5: the 3-4 px wide finger, seen at an angle, does not survive the skin
    # mask's opening; the blob is completed by hysteresis growth into the looser skin threshold
    s = datasets.load("pointing-30")[5]
    t = s.truth
    fe = F.detect_face_and_eye(s.left)
    hand0, tip0, _, _ = FT.detect_hand_and_fingertip(s.left, fe.face, fe.eye, complete_px=0)
    hand1, tip1, model, _ = FT.detect_hand_and_fingertip(s.left, fe.face, fe.eye)
    assert np.hypot(*(tip0 - t["fingertip_px"])) > 10.0
    assert np.hypot(*(tip1 - t["fingertip_px"])) <= 5.0
    assert hand1.mask[hand0.mask].all() and hand0.area_px < hand1.area_px <= 1.5 * hand0.area_px
    assert FT.end_taper(hand1.mask) >= 0.5 and FT.end_taper(hand1.mask) > FT.end_taper(hand0.mask)
    # growth is only into skin connected to the blob: a blob alone in a skinless ROI stays
    blank = np.zeros_like(s.left)
    m = np.zeros(s.left.shape[:2], bool)
    m[100:110, 100:110] = True
    assert SK.complete_hand_mask(blank, m, model, (80, 80, 130, 130)).sum() == 100


def test_correct_2d_tip_is_not_overridden_by_depth():
    # pointing-30 trial 12: the 2D tip is right, but SGBM on the silhouette's tip (background
    # behind the finger) puts the hand's farthest point elsewhere; the right image's hand,
    # segmented again, puts the 2D tip on the same finger and at least as far from the eye
    s = datasets.load("pointing-30")[12]
    t = s.truth
    r = locate(s.left, s.right, s.rig)
    assert np.hypot(*(r.fingertip - t["fingertip_px"])) <= 5.0
    assert evaluate_locate(r, t)["correct"]
    # no guard (and no object pointed through the hand): the depth tip wins
    r0 = locate(s.left, s.right, s.rig, same_finger_m=0.0, hull_offset_px=0.0)
    assert np.hypot(*(r0.fingertip - t["fingertip_px"])) > 8.0


def test_hand_in_front_of_a_skin_coloured_wall():
    # studio seed 9322: a beige wall within the skin model's threshold breaks into blobs; the
    # tighter core of the model (0.7 x the threshold) separates the hand from it
    from pointloc.studio import generate

    s = generate("pointing", seed=9322)
    t = s.truth
    fe = F.detect_face_and_eye(s.left)
    assert FT.detect_hand_and_fingertip(s.left, fe.face, fe.eye, tight_skin=1.0) is None
    _, tip, model, _ = FT.detect_hand_and_fingertip(s.left, fe.face, fe.eye)
    assert np.hypot(*(tip - t["fingertip_px"])) <= 5.0
    assert model.threshold == pytest.approx(0.7 * SK.fit_skin_model(s.left, fe.face).threshold)
    r = locate(s.left, s.right, s.rig)
    assert r.status == "ok" and evaluate_locate(r, t)["correct"]


# trials of `pointing-30` whose finger points at the cameras with no texture to match on the
# skin: the depth tip is 10-15 px off; the object whose line of sight from the eye runs through
# the hand in both views fixes the ray, and the tip is where that ray leaves the hand
THROUGH_HAND = (7, 13)


def test_fingertip_from_the_object_pointed_through_the_hand():
    samples = datasets.load("pointing-30")
    for i in THROUGH_HAND:
        s = samples[i]
        t = s.truth
        r = locate(s.left, s.right, s.rig)
        assert r.status == "ok" and r.target["method"] == "hull", s.name
        assert np.hypot(*(r.fingertip - t["fingertip_px"])) <= 5.0, s.name
        e = evaluate_locate(r, t)
        assert e["correct"] and e["color_ok"], (s.name, e)
        assert e["error_m"] <= 0.05, (s.name, e)
        r0 = locate(s.left, s.right, s.rig, hull_offset_px=0.0)
        assert np.hypot(*(r0.fingertip - t["fingertip_px"])) > 8.0, s.name


def test_pointed_through_hand_keeps_only_rays_inside_both_silhouettes():
    from pointloc import los
    from pointloc.hands import rect_mask as _rect_mask

    s = datasets.load("pointing-30")[7]
    t = s.truth
    view = los.stereo_view(s.rig, s.left, s.right)
    E = view.R1 @ np.asarray(t["eye_m"], float)
    T = view.R1 @ np.asarray(t["fingertip_m"], float)
    C = view.R1 @ np.asarray(t["target_position_m"], float)
    # the hand as two discs around the true fingertip's projections (left and right)
    H, W = view.gray_left.shape
    uv = view.project_rect(T[None])[0]
    d = view.f * view.baseline / T[2]
    yy, xx = np.mgrid[0:H, 0:W]
    hl = np.hypot(xx - uv[0], yy - uv[1]) <= 6
    hr = np.hypot(xx - (uv[0] - d), yy - uv[1]) <= 6
    blob = los.Blob(1, view.project_rect(C[None])[0], 100, np.array([0, 0, 10, 10]), np.zeros(3), "red",
                    "box", np.zeros((0, 2), np.int64))
    aside = C + np.array([0.15, 0.0, 0.0])
    objs = [los.Object3D(blob, np.zeros(2), C), los.Object3D(blob, np.zeros(2), aside)]
    hits = los.pointed_through_hand(view, E, objs, hl, hr)
    assert [h[0] for h in hits] == [0]
    reach = float(np.linalg.norm(T - E))
    assert hits[0][2] <= reach <= hits[0][3] + 0.01
    assert _rect_mask(view, np.zeros((H, W), bool)).sum() == 0


def test_mugs_are_named_cylinders():
    # pointing-30 trials 17 and 22: purple and yellow mugs (noise and stripe textures) whose
    # silhouettes the box rule took before the upright-cylinder profile
    samples = datasets.load("pointing-30")
    for i in (17, 22):
        s = samples[i]
        t = s.truth
        r = locate(s.left, s.right, s.rig)
        e = evaluate_locate(r, t)
        tgt = next(o for o in t["objects"] if o["id"] == t["target_id"])
        assert tgt["shape"] == "cylinder"
        assert e["correct"] and e["color_ok"] and e["shape_ok"], (s.name, r.target["label"])


def test_blob_not_of_an_objects_size_gives_way_to_the_object():
    # pointing-30 trial 15: a 1 x 2 cm sliver of the white table at the edge of a plain black
    # phone (no texture, so the ray's depth never meets it: it is grown by its darkness); trial
    # 9: the line of sight grazes the black table top just behind the white mug (a 6 x 2 cm
    # strip grows there). The object grown at the ray's next hit, or the dark one, is the
    # target, its centre on the ray.
    # The rule is a rule of the object stage: it is tested on the rays that meet such a blob
    # first. Trial 15's is the default (MTCNN) eye's; on trial 9 only the Haar eye's ray grazes
    # the strip (MTCNN's eye, 0.07 px away, passes beside it), so that ray is made with the Haar
    # face, and the default's result is checked on its own below. (Trial 28's thin strip beside
    # the green box is no longer met: its tip lies on the line of sight of the box pointed
    # through the hand, which is now the target, see hands._hull_tip.)
    samples = datasets.load("pointing-30")
    for i, detector, before_cm in ((15, "mtcnn", 3.5), (9, "haar", 10.0)):
        s = samples[i]
        t = s.truth
        e = evaluate_locate(locate(s.left, s.right, s.rig, face_detector=detector), t)
        assert e["correct"] and e["color_ok"], (i, e)
        assert e["error_m"] <= 0.03, (i, e["error_m"])
        # the first blob alone (no size test) stays on the strip
        e0 = evaluate_locate(locate(s.left, s.right, s.rig, face_detector=detector, object_size_m=None), t)
        assert e0["error_m"] > before_cm / 100, (i, e0["error_m"])
    # with the default face, trial 28's ray meets the box itself; trial 9's meets the black
    # table beside the mug first (a blob of an object's size: it stands), within 6 cm of the mug
    for i in (9, 28):
        s = samples[i]
        e = evaluate_locate(locate(s.left, s.right, s.rig), s.truth)
        assert e["correct"] and e["error_m"] <= 0.06, (i, e)


def test_cast_ray_lists_every_hit(monkeypatch):
    # pointing-30 trial 9: the ray meets the table top behind the mug, then the mug; every hit
    # starts a run of two samples within the ray's reach of the surface seen there
    from pointloc import los

    seen = []
    real = los.cast_ray

    def spy(*a, **k):
        c = real(*a, **k)
        seen.append(c)
        return c

    monkeypatch.setattr(los, "cast_ray", spy)
    s = datasets.load("pointing-30")[9]
    # the Haar eye's ray, which grazes the strip first (see the test above; the default eye's
    # ray meets the table beside the mug first, and its target is that blob)
    r = locate(s.left, s.right, s.rig, face_detector="haar")
    c = seen[-1]
    assert len(c.hits) >= 2 and c.hits[0] == c.hit and np.all(np.diff(c.hits) > 0)
    s_ray = c.ray_points - c.origin
    s_ray = s_ray @ c.direction
    front = 0.015 + 0.02 * np.maximum(s_ray, 0)
    back = 0.08 + 0.02 * np.maximum(s_ray, 0)
    on = (c.depth_gap >= -front) & (c.depth_gap <= back)
    for h in c.hits:
        assert on[h] and on[h + 1]
    # the target is the mug the ray passes through, not the strip at the first hit
    box = r.target["box"]
    hit_uv = c.uv[c.hit]
    assert not (box[0] <= hit_uv[0] <= box[0] + box[2] and box[1] <= hit_uv[1] <= box[1] + box[3])


def test_first_hit_on_the_hands_own_edge_is_passed_over():
    # pointing-30 trial 21: a finger pointing toward the cameras; the line of sight's first hit,
    # 10 cm beyond the fingertip, is the hand's edge outside its dilated mask (a blob larger
    # than any object); the next hit is the white mug
    s = datasets.load("pointing-30")[21]
    t = s.truth
    e = evaluate_locate(locate(s.left, s.right, s.rig), t)
    assert e["correct"] and e["color_ok"] and e["error_m"] <= 0.05, e
    e0 = evaluate_locate(locate(s.left, s.right, s.rig, hand_hit_m=0.0), t)
    assert not e0["correct"]


def _spacing_trial(tmp_path, seed: int, gap_m: float):
    # a spacing-sweep trial as `pointloc data build` writes it (JPEG quality 92, read back)
    from pointloc.studio import generate
    from pointloc.studio.build import RIG_SEED

    s = generate("pointing", seed, rig_seed=RIG_SEED, row_gap_m=gap_m, sweep="spacing")
    folder = write_stereo_sample(tmp_path / str(seed), s.left, s.right, s.rig, s.truth,
                                 image_format="jpg", jpeg_quality=92)
    return datasets.read_stereo_sample(folder)


def test_spacing_trial_wall_at_the_image_edge_is_not_the_hand(tmp_path):
    # seed 21809 (8 cm gaps): a skin-coloured wall at the image's right edge, cut from the
    # border by the opening and carried back onto it by the grow-back, was the hand (tip 270 px
    # off, no target); now the hand is found (its tip 17 px off: the finger points at the
    # cameras; the ray from that tip misses the target by more than the 10 cm cap, which this
    # test does not claim either way)
    s = _spacing_trial(tmp_path, 21809, 0.08)
    r = locate(s.left, s.right, s.rig)
    e = evaluate_locate(r, s.truth)
    assert r.status == "ok" and e["fingertip_err_px"] <= 20.0, e
    assert r.stages["hand"][0].box[0] < 560  # not the wall at the right edge


@pytest.mark.parametrize("detector", [
    "haar",
    pytest.param("mtcnn", marks=pytest.mark.xfail(strict=True, reason=(
        "known defect: the skin model learnt from MTCNN's face box (2 px left of Haar's) accepts "
        "9 px of the skin-coloured wall beyond the fingertip; the left tip lands 14 px off"))),
])
def test_spacing_trial_wall_skin_coloured_in_the_right_view(tmp_path, detector):
    # seed 21808 (8 cm gaps): the wall is skin-coloured in the right view, merged with the hand
    # and dropped with it by the boundary check (the right tip a window match 10 px off, the
    # ray 30 cm too deep: the wrong object); now the right tip is found and the target is right
    s = _spacing_trial(tmp_path, 21808, 0.08)
    e = evaluate_locate(locate(s.left, s.right, s.rig, face_detector=detector), s.truth)
    assert e["correct"] and e["fingertip_err_px"] <= 5.0 and e["error_m"] <= 0.07, e


def test_a_skin_coloured_wall_behind_the_body_is_not_the_hand(tmp_path):
    # seed 21809: with MTCNN's face the hand search's first blob is a sliver of the skin-
    # coloured wall at the image's right edge (4.2 m away, the eye 2.3 m): its stereo depth puts
    # it behind the body, so it and its neighbour are rejected and the hand is found
    from pointloc import hands, los

    s = _spacing_trial(tmp_path, 21809, 0.08)
    fe = F.detect_face_and_eye(s.left)
    first = FT.detect_hand_and_fingertip(s.left, fe.face, fe.eye)
    assert first is not None and first[0].box[0] > 560  # the wall at the right edge
    view = los.stereo_view(s.rig, s.left, s.right)
    fB = view.f * view.baseline
    assert fB / hands.blob_disparity(view, first[0].mask, (40.0, 180.0)) > 3.5  # metres
    r = locate(s.left, s.right, s.rig)
    assert r.status == "ok" and np.hypot(*(r.fingertip - s.truth["fingertip_px"])) <= 20.0
    assert fB / hands.blob_disparity(view, r.stages["hand"][0].mask, (40.0, 180.0)) < 2.3


def test_no_disparity_to_refine_is_no_match(tmp_path):
    # seed 21429 (4 cm gaps): a right-image fingertip candidate on the wrong side of the left
    # tip left an empty disparity range to refine in (match_along_epipolar raised)
    s = _spacing_trial(tmp_path, 21429, 0.04)
    r = locate(s.left, s.right, s.rig)
    assert r.status == "ok" and evaluate_locate(r, s.truth)["correct"]


def test_spacing_sweep_rows():
    from pointloc.bench_locate import spacing_seed, spacing_sweep

    assert spacing_seed(8, 9) == 21809
    (row,) = spacing_sweep(gaps_cm=(8,), trials=(0,))
    assert (row["gap_cm"], row["trials"], row["right"], row["wrong"]) == (8, 1, 1, [])
    assert row["rate"] == 1.0 and row["median_error_m"] <= 0.03
    with pytest.raises(InputError):
        spacing_sweep(gaps_cm=())


def test_reach_disparities_bound_the_fingertip_at_arms_length():
    from pointloc import los
    from pointloc.hands import reach_disparities

    s = datasets.load("pointing-30")[0]
    view = los.stereo_view(s.rig, s.left, s.right)
    E = np.array([0.1, -0.3, 2.0])
    tl = view.project_rect(E[None] + np.array([[0.05, 0.2, -0.5]]))[0]
    lo, hi = reach_disparities(view, tl, E, (0.35, 1.1), (10.0, 600.0), step_px=0.25)
    reach = lambda d: float(np.linalg.norm(view.point(tl, d)[0] - E))  # noqa: E731
    assert 0.35 <= reach(lo) <= 1.1 and 0.35 <= reach(hi) <= 1.1
    # just outside the interval the ray is out of reach (farther, then nearer the cameras)
    assert reach(lo - 0.5) > 1.1 and (reach(hi + 0.5) > 1.1 or reach(hi + 0.5) < 0.35)
    # the point 0.54 m from the eye, 1.5 m deep, is inside
    d_true = view.f * view.baseline / 1.5
    assert lo <= d_true <= hi
    assert reach_disparities(view, tl, E + np.array([0, 0, 20.0]), (0.35, 1.1), (10.0, 600.0)) is None


def test_fingertip_out_of_reach_is_searched_again_within_reach(tmp_path):
    # seed 9822 (a fresh trial, `pointloc data build pointing --seed 9822`, JPEG): the right
    # image's hand merges with the shoulder and is not found; the window match took the wall
    # beside it, putting the fingertip 2 m from the eye (4 m deep) and finding no target. The
    # search restricted to arm's length finds the right object.
    from pointloc.studio import generate

    s = generate("pointing", 9822)
    s = datasets.read_stereo_sample(write_stereo_sample(tmp_path / "t", s.left, s.right, s.rig, s.truth,
                                                        image_format="jpg", jpeg_quality=92))
    r = locate(s.left, s.right, s.rig)
    reach = float(np.linalg.norm(np.asarray(r.fingertip_m) - np.asarray(r.eye_m)))
    assert 0.35 <= reach <= 1.1, reach
    assert r.status == "ok" and evaluate_locate(r, s.truth)["chosen_id"] == s.truth["target_id"]
    uv = np.asarray(r.target["pixel"]) - np.asarray(s.truth["target_px"])
    assert float(np.hypot(*uv)) <= 10.0, uv


def test_locate_config_and_stages(scenes, results):
    from pointloc.pipeline import STAGES, LocateConfig

    s, r = scenes[0], results[0]
    # every stage ran once, kept its result, and was timed
    assert list(r.stages) == list(STAGES[:-1]) and set(STAGES) <= set(r.timing_ms)
    assert np.allclose(r.stages["eye_3d"][3], r.stages["rectify"].R1 @ r.eye_m, atol=1e-9)
    # a config object and keyword settings are the same call
    cfg = LocateConfig(los_method="2d")
    a, b = locate(s.left, s.right, s.rig, config=cfg), locate(s.left, s.right, s.rig, los_method="2d")
    assert a.target["method"] == b.target["method"] == "2d"
    assert np.allclose(a.target["position_m"], b.target["position_m"], atol=1e-6)
    with pytest.raises(InputError, match="unknown locate setting"):
        locate(s.left, s.right, s.rig, no_such_setting=1)
    with pytest.raises(InputError, match="LocateConfig"):
        locate(s.left, s.right, s.rig, config={"los_method": "2d"})
    with pytest.raises(Exception):  # frozen
        cfg.los_method = "3d"  # type: ignore[misc]
    # bad settings: one line naming the setting
    for bad, name in (({"window": -3}, "window"), ({"reach_m": (1.0, 0.2)}, "reach_m"),
                      ({"face_detector": "x"}, "face_detector"), ({"hand_hit_m": -0.1}, "hand_hit_m"),
                      ({"min_depth_m": 7.0}, "min_depth_m"), ({"hand_attempts": 0}, "hand_attempts"),
                      ({"object_size_m": (0.2,)}, "object_size_m")):
        with pytest.raises(InputError, match=name) as err:
            LocateConfig(**bad)
        assert "\n" not in str(err.value)
    with pytest.raises(InputError, match="prior_face"):
        locate(s.left, s.right, s.rig, prior_face=[1, 2])


def test_the_previous_frames_face_is_searched_first(scenes, results):
    # the face of the previous frame (here: the same pair) is searched first; the same face
    s, r = scenes[0], results[0]
    fe = F.detect_face_and_eye(s.left, prior=r.face)
    assert F.box_iou(fe.face, r.face) > 0.8 and np.hypot(*(fe.eye - r.eye)) < 1.0
    r2 = locate(s.left, s.right, s.rig, prior_face=r.face)
    assert evaluate_locate(r2, s.truth)["correct"]
    # a prior far from the face: the search goes on to the skin windows and the whole image
    fe = F.detect_face_and_eye(s.left, prior=[5, 400, 30, 30])
    assert F.box_iou(fe.face, s.truth["face_box"]) >= 0.5


def test_a_target_beyond_10_cm_is_not_right(scenes, results):
    from pointloc.pipeline import RIGHT_TARGET_MAX_ERROR_M

    s, r = scenes[0], results[0]
    e = evaluate_locate(r, s.truth)
    assert RIGHT_TARGET_MAX_ERROR_M == 0.10 and e["correct"] and e["nearest_ok"]
    # the located position moved 12 cm along x: still nearest the true object, but not right
    import copy

    moved = copy.deepcopy(r)
    moved.target["position_m"] = list(np.asarray(s.truth["target_position_m"]) + [0.12, 0.0, 0.0])
    e2 = evaluate_locate(moved, s.truth)
    assert e2["error_m"] == pytest.approx(0.12, abs=1e-9)
    # the other objects stay farther than 12 cm from it: the true object is still the nearest
    near = min(np.linalg.norm(np.subtract(o["position_m"], moved.target["position_m"])) for o in s.truth["objects"]
               if o["id"] != s.truth["target_id"])
    assert near > 0.12
    assert e2["nearest_ok"] and not e2["correct"]


def test_a_fingertip_match_behind_the_hand_is_passed_over(tmp_path):
    # fresh seed 47003: the 2D tip is right (0.2 px) but its first right-image candidate at arm's
    # length from the eye puts it 0.5 m behind the hand (2.41 m; the hand blob's median depth
    # 1.91 m, the true tip 1.77 m); a match behind the hand is a mismatch
    from pointloc.studio import generate
    from pointloc.studio.build import RIG_SEED

    g = generate("pointing", 47003, rig_seed=RIG_SEED)
    s = datasets.read_stereo_sample(write_stereo_sample(tmp_path / "47003", g.left, g.right, g.rig, g.truth,
                                                        image_format="jpg", jpeg_quality=92))
    true_tip = np.asarray(s.truth["fingertip_m"])
    r = locate(s.left, s.right, s.rig)
    assert np.linalg.norm(r.fingertip_m - true_tip) < 0.05
    assert evaluate_locate(r, s.truth)["correct"]
    r0 = locate(s.left, s.right, s.rig, tip_behind_hand_m=10.0)  # no depth bound from the hand
    assert np.linalg.norm(r0.fingertip_m - true_tip) > 0.3


@pytest.mark.parametrize("seed", [48010, 48022])
def test_the_object_pointed_through_the_hand_does_not_flip_with_the_eye(tmp_path, monkeypatch, seed):
    # fresh seeds 48010 and 48022 (as `pointloc data build pointing --seed 48000` writes them,
    # PNG, each its own rig): a hand without a clear finger end whose 2D tip lies about 2 px
    # (`hull_offset_px`) off the line of sight of the object pointed through the hand. The
    # object chosen flipped with a 0.1 px shift of the eye (the tip's own ray then met another
    # object 0.3 m off); now that object is the target on both sides of the threshold
    from pointloc import pipeline
    from pointloc.studio import generate

    g = generate("pointing", seed)
    s = datasets.read_stereo_sample(write_stereo_sample(tmp_path / str(seed), g.left, g.right, g.rig, g.truth))
    real = F.detect_face_and_eye
    for du in (0.0, -0.1, 0.1):
        def shifted(*a, _du=du, **k):
            fe = real(*a, **k)
            fe.eye = np.asarray(fe.eye, float) + [_du, 0.0]
            return fe

        monkeypatch.setattr(pipeline.feat, "detect_face_and_eye", shifted)
        r = locate(s.left, s.right, s.rig)
        e = evaluate_locate(r, s.truth)
        assert e["correct"] and e["error_m"] <= 0.05 and r.target["method"] == "hull", (seed, du, e)
