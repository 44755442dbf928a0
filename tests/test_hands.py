"""Tests of the hand in stereo (pointloc.hands): hands that are hands, not skin-coloured clothes,
necks or walls, on fresh studio trials (seeds 52000-52039, looked at while this was built; the
fresh-seed score of docs/chapters/02 uses other seeds)."""
from __future__ import annotations

import numpy as np
import pytest

from pointloc import datasets, features as F, fingertip as FT, hands, los
from pointloc.datasets import write_stereo_sample
from pointloc.pipeline import LocateConfig, evaluate_locate, locate


@pytest.fixture(scope="module")
def trials(tmp_path_factory):
    # pointing trials as `pointloc data build pointing` writes them (bundled rig, JPEG 92)
    from pointloc.studio import generate
    from pointloc.studio.build import RIG_SEED

    root = tmp_path_factory.mktemp("pointing")
    cache: dict[int, datasets.StereoSample] = {}

    def get(seed: int) -> datasets.StereoSample:
        if seed not in cache:
            s = generate("pointing", seed, rig_seed=RIG_SEED)
            folder = write_stereo_sample(root / str(seed), s.left, s.right, s.rig, s.truth,
                                         image_format="jpg", jpeg_quality=92)
            cache[seed] = datasets.read_stereo_sample(folder)
        return cache[seed]

    return get


def _tip_err(uv, truth) -> float:
    return float(np.hypot(*(np.asarray(uv, float) - truth["fingertip_px"])))


def test_clothes_merged_with_the_hand_are_cut_off_in_depth(trials):
    # seed 52020: the hand in front of a shirt with skin-coloured stripes merges with a stripe
    # and the neck in colour (the tip 21 px off, the target 19 cm off); in stereo they are at
    # the body, the hand in front of it
    s = trials(52020)
    t = s.truth
    r = locate(s.left, s.right, s.rig)
    e = evaluate_locate(r, t)
    assert e["correct"] and e["fingertip_err_px"] <= 10.0 and e["error_m"] <= 0.07, e
    r0 = locate(s.left, s.right, s.rig, hand_trim=False)
    e0 = evaluate_locate(r0, t)
    assert not e0["correct"] and e0["fingertip_err_px"] > 15.0, e0
    hand, hand0 = r.stages["hand"][0], r0.stages["hand"][0]
    assert hand.area_px < 0.8 * hand0.area_px and not (hand.mask & ~hand0.mask).any()
    # what was cut is at the body: its stereo depth is the eye's, within 10 cm
    view = los.stereo_view(s.rig, s.left, s.right)
    el, _, er, E, _ = r.stages["eye_3d"]
    d_eye = float(el[0] - er[0])
    z_cut = view.f * view.baseline / hands.blob_disparity(view, hand0.mask & ~hand.mask, (0.5 * d_eye, 2.2 * d_eye))
    assert abs(z_cut - float(E[2])) < 0.1


def test_a_skin_blob_stereo_cannot_place_is_tried_last(trials):
    # seed 52020: the first skin blob is a patch of the wall 6 face widths to the side (no
    # disparity in front of twice the eye's depth); the hand is the next blob
    s = trials(52020)
    t = s.truth
    fe = F.detect_face_and_eye(s.left)
    first = FT.detect_hand_and_fingertip(s.left, fe.face, fe.eye)
    assert first is not None and _tip_err(first[1], t) > 100.0
    view = los.stereo_view(s.rig, s.left, s.right)
    fB = view.f * view.baseline
    cfg = LocateConfig()
    eye3 = hands.eye_3d(view, fe.eye, first[1], cfg.window, (fB / cfg.max_depth_m, fB / cfg.min_depth_m))
    assert hands.hand_in_stereo(view, first[0], eye3)[1] == "unplaced"
    r = locate(s.left, s.right, s.rig)
    assert _tip_err(r.fingertip, t) <= 10.0


def test_the_tip_in_depth_stands_against_a_shorter_tip_through_the_object(trials):
    # seed 52005: a finger pointing at the cameras, its tip inside the silhouette; the tip in
    # depth is right (2 px), the tip through the object (the other end of the blob, 37 px off)
    # is nearer the eye than it, so it does not replace it
    s = trials(52005)
    t = s.truth
    r = locate(s.left, s.right, s.rig)
    e = evaluate_locate(r, t)
    assert e["correct"] and e["fingertip_err_px"] <= 5.0, e
    assert r.stages["fingertip_3d"].hull_object is None


def test_blob_disparities_of_a_mask_rewritten_in_place_are_its_own(trials):
    # the last blob's match is kept for the same view and mask: a mask written in place is
    # another blob (the kept result was the old pixels')
    s = trials(52020)
    r = locate(s.left, s.right, s.rig)
    view = los.stereo_view(s.rig, s.left, s.right)
    el, _, er, _, _ = r.stages["eye_3d"]
    d_eye = float(el[0] - er[0])
    d_range = (0.5 * d_eye, 2.2 * d_eye)
    mask = r.stages["hand"][0].mask.copy()
    first = hands._blob_disparities(view, mask, d_range)
    assert hands._blob_disparities(view, mask, d_range) is first
    ys, _ = np.nonzero(mask)
    mask[: int(np.median(ys))] = False  # the lower half of the blob only, the same array
    got = hands._blob_disparities(view, mask, d_range)
    ref = hands._match_blob(view, mask, d_range, 5)
    assert first is not None and got is not None and ref is not None
    assert len(got[0]) == len(ref[0]) == int(mask.sum()) < len(first[0])
    assert np.array_equal(got[0], ref[0])
