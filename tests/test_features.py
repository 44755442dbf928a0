"""Tests of chapter 2 (pointloc.features): face, eye, skin, hand and fingertip."""
from __future__ import annotations

import cv2
import numpy as np
import pytest

from pointloc import features as F
from pointloc import fingertip as FT
from pointloc import skin as SK
from pointloc.datasets import astronaut
from pointloc.errors import InputError

# Hand-labelled iris centres (u, v) of scikit-image's astronaut portrait (512 x 512): the
# subject's right eye (image left) and left eye, read off a 4x enlargement.
ASTRONAUT_RIGHT_EYE = (203.0, 100.0)
ASTRONAUT_LEFT_EYE = (247.0, 102.0)


@pytest.fixture(scope="module")
def portrait():
    return astronaut()


@pytest.mark.parametrize("detector, source", [("haar", "cascade"), ("mtcnn", "landmark")])
def test_face_and_refined_eyes_on_the_astronaut(portrait, detector, source):
    fe = F.detect_face_and_eye(portrait, which="right", detector=detector)
    assert fe.face is not None
    x, y, w, h = fe.face
    for u, v in (ASTRONAUT_RIGHT_EYE, ASTRONAUT_LEFT_EYE):
        assert x < u < x + w and y < v < y + h
    assert fe.eye_source == source
    assert np.hypot(*(fe.eye - ASTRONAUT_RIGHT_EYE)) < 3.0
    left = F.detect_face_and_eye(portrait, which="left", detector=detector)
    assert np.hypot(*(left.eye - ASTRONAUT_LEFT_EYE)) < 3.0


def test_mtcnn_landmarks_and_region_search(portrait):
    from pointloc.faces import mtcnn

    faces = mtcnn().detect(portrait)
    assert len(faces) == 1 and faces[0].score > 0.99
    lm = faces[0].landmarks
    # the raw landmarks (before the iris refinement) within 4 px of the hand-labelled irises
    assert np.hypot(*(lm[0] - ASTRONAUT_RIGHT_EYE)) < 4.0 and np.hypot(*(lm[1] - ASTRONAUT_LEFT_EYE)) < 4.0
    # searched in a region around the face only (other pyramid levels), the same face
    x, y, w, h = faces[0].box
    inside = mtcnn().detect(portrait, 0.7 * w, 1.4 * w, roi=[x - w / 2, y - h / 2, 2 * w, 2 * h])
    assert len(inside) == 1 and F.box_iou(inside[0].box, faces[0].box) > 0.9
    # a region without the face finds nothing
    assert mtcnn().detect(portrait, 25, 250, roi=[0, 300, 200, 200]) == []


def test_mtcnn_missing_weights(tmp_path):
    from pointloc.errors import DataFileError
    from pointloc.faces import MTCNN

    with pytest.raises(DataFileError, match="pnet.onnx"):
        MTCNN(model_dir=tmp_path)
    with pytest.raises(InputError, match="face sizes"):
        MTCNN().detect(np.zeros((100, 100, 3), np.uint8), 30, 20)
    with pytest.raises(InputError, match="uint8 RGB"):
        MTCNN().detect(np.zeros((100, 100), np.uint8))
    with pytest.raises(InputError, match="roi"):
        MTCNN().detect(np.zeros((100, 100, 3), np.uint8), roi=[0, 0, -5, 30])
    with pytest.raises(InputError, match="prior"):
        F.detect_face_and_eye(np.zeros((100, 100, 3), np.uint8), prior=[1, 2])


def test_faces_on_real_photos(shared_data):
    """Real photos (HaGRID sample sheet, 14 people, one face each): the default detector finds
    every face with its eye inside it and no other face; the report's Haar method finds 10."""
    import json

    from pointloc.io import read_image

    folder = shared_data / "real-photos"
    truth = json.loads((folder / "truth.json").read_text())
    found = {"mtcnn": 0, "haar": 0}
    for name, t in truth.items():
        img = read_image(folder / name)
        box = t["faces"][0]
        for det in found:
            fe = F.detect_face_and_eye(img, detector=det)
            if fe.face is None:
                continue
            # a face returned is the true one (no false face)
            assert F.box_iou(fe.face, box) >= 0.5, (name, det)
            found[det] += 1
            x, y, w, h = box
            assert x <= fe.eye[0] <= x + w and y <= fe.eye[1] <= y + h, (name, det)
    assert found["mtcnn"] == 14
    assert found["haar"] == 10


def test_refinement_beats_the_haar_box_centre(portrait):
    face = F.detect_faces(portrait)[0]
    boxes = F.detect_eyes(portrait, face)
    assert len(boxes) == 2
    truth = np.array([ASTRONAUT_RIGHT_EYE, ASTRONAUT_LEFT_EYE])
    centres = boxes[:, :2] + (boxes[:, 2:] - 1) / 2.0
    refined = np.array([F.refine_eye_center(portrait, b) for b in boxes])
    err_box = np.linalg.norm(centres - truth, axis=1)
    err_ref = np.linalg.norm(refined - truth, axis=1)
    assert np.all(err_ref < err_box)


def test_no_face_in_a_blank_image():
    blank = np.full((240, 320, 3), 128, np.uint8)
    assert F.detect_faces(blank).shape == (0, 4)
    assert FT.detect_features(blank).status == "no-face"


def test_choose_eye_sides():
    face = [100, 100, 100, 100]
    eyes = np.array([[165.0, 140.0], [130.0, 141.0]])
    assert np.allclose(F.choose_eye(eyes, face, "right"), [130.0, 141.0])
    assert np.allclose(F.choose_eye(eyes, face, "left"), [165.0, 140.0])
    assert F.choose_eye(eyes[:1], face, "right") is None  # only the left eye was found
    with pytest.raises(InputError):
        F.choose_eye(eyes, face, "middle")


def _skin_scene(gain: float = 1.0):
    """Blue-grey background, a skin-coloured 'face' disc and a darker 'hand' under other light."""
    img = np.full((200, 260, 3), (90, 110, 140), np.uint8)
    face = np.zeros((200, 260), np.uint8)
    hand = np.zeros((200, 260), np.uint8)
    cv2.circle(face, (80, 60), 30, 1, -1)
    cv2.circle(hand, (190, 130), 14, 1, -1)
    skin = np.array([200, 150, 125], float)
    img[face > 0] = skin
    img[hand > 0] = np.clip(skin * gain, 0, 255)
    rng = np.random.default_rng(0)
    img = np.clip(img + rng.normal(0, 2.0, img.shape), 0, 255).astype(np.uint8)
    return img, face.astype(bool), hand.astype(bool), [50, 30, 60, 60]


@pytest.mark.parametrize("gain", [1.0, 0.6])
def test_adaptive_skin_model_learnt_from_the_face(gain):
    img, face, hand, box = _skin_scene(gain)
    model = SK.fit_skin_model(img, box)
    m = SK.skin_mask_adaptive(img, model)
    truth = face | hand
    iou = (m & truth).sum() / (m | truth).sum()
    assert iou > 0.95


def test_report_thresholds_on_skin_and_background():
    img, face, hand, _ = _skin_scene(1.0)
    m = SK.skin_mask_report(img, "wide")
    assert m[face].mean() > 0.95 and m[~(face | hand)].mean() < 0.01
    assert SK.REPORT_CR_RANGES["narrow"] == (140.0, 165.0)


def test_boundary_check_drops_border_and_tiny_blobs():
    m = np.zeros((100, 100), bool)
    m[40:60, 40:60] = True      # kept
    m[0:30, 70:100] = True      # touches the border: background
    m[10:12, 10:12] = True      # too small
    out = SK.boundary_check(m, min_area_px=20)
    assert out[50, 50] and not out[10, 90] and not out[11, 11]


def test_components_equal_opencvs_default_labelling():
    """The block-based labelling the skin and object stages use gives OpenCV's default
    labels, statistics and centroids (8-connected) on noise, opened and dilated masks."""
    rng = np.random.default_rng(7)
    for t in range(300):
        H, W = (int(v) for v in rng.integers(1, 90, 2))
        m = (rng.random((H, W)) < rng.uniform(0.05, 0.7)).astype(np.uint8)
        if t % 3 == 1:
            m = cv2.morphologyEx(m, cv2.MORPH_OPEN, np.ones((3, 3), np.uint8))
        elif t % 3 == 2:
            m = cv2.dilate(m, np.ones((2, 2), np.uint8))
        ref = cv2.connectedComponentsWithStats(m, connectivity=8)
        got = SK.components(m)
        assert got[0] == ref[0]
        assert np.array_equal(got[1], ref[1]) and np.array_equal(got[2], ref[2])
        assert np.allclose(got[3], ref[3], atol=1e-9)


def _hand_mask(angle_deg: float, shape=(240, 320), palm=(160, 140)):
    """Palm disc with a finger (thick segment) along ``angle_deg``; returns mask and true tip."""
    m = np.zeros(shape, np.uint8)
    a = np.radians(angle_deg)
    d = np.array([np.cos(a), np.sin(a)])
    c = np.array(palm, float)
    cv2.circle(m, tuple(int(v) for v in c), 12, 1, -1)
    # the forearm behind the palm, the finger in front
    end = c + 34 * d
    back = c - 30 * d
    cv2.line(m, tuple(int(round(v)) for v in back), tuple(int(round(v)) for v in c), 1, 14)
    cv2.line(m, tuple(int(round(v)) for v in c), tuple(int(round(v)) for v in end), 1, 5)
    tip = end + 2.5 * d  # the line's round cap of radius ~2.5 px
    return m.astype(bool), tip, c - 80 * d  # the eye far behind along the arm


@pytest.mark.parametrize("angle", [0.0, 25.0, 160.0, 200.0, -35.0, 90.0])
def test_fingertip_axis_on_drawn_hands(angle):
    mask, tip, eye = _hand_mask(angle)
    got = FT.fingertip_axis(mask, origin=eye)
    assert np.hypot(*(got - tip)) < 2.5


def test_fingertip_boundary_report_method():
    mask, tip, _ = _hand_mask(0.0)
    assert np.hypot(*(FT.fingertip_boundary(mask, "right") - tip)) < 3.0
    mask, tip, _ = _hand_mask(180.0)
    assert np.hypot(*(FT.fingertip_boundary(mask, "left") - tip)) < 3.0
    # the report's method fails on a finger pointing steeply down and to the right
    mask, tip, eye = _hand_mask(75.0)
    assert np.hypot(*(FT.fingertip_boundary(mask, "right") - tip)) > 4.0
    assert np.hypot(*(FT.fingertip_axis(mask, origin=eye) - tip)) < 2.5
    with pytest.raises(InputError):
        FT.fingertip_boundary(mask, "up")


def test_find_hand_prefers_the_extended_hand():
    m = np.zeros((300, 300), bool)
    face = [130, 40, 40, 40]
    cv2.circle(m.view(np.uint8), (260, 95), 9, 1, -1)   # extended pointing hand, raised
    cv2.circle(m.view(np.uint8), (120, 230), 9, 1, -1)  # the other hand hanging low
    hand = SK.find_hand(m, face)
    assert hand is not None
    assert np.hypot(*(hand.centroid - [260, 95])) < 1.0
    assert hand.side == "right"
    assert SK.find_hand(np.zeros((300, 300), bool), face) is None


def test_box_iou():
    assert F.box_iou([0, 0, 10, 10], [0, 0, 10, 10]) == pytest.approx(1.0)
    assert F.box_iou([0, 0, 10, 10], [5, 0, 10, 10]) == pytest.approx(50 / 150)
    assert F.box_iou([0, 0, 10, 10], [20, 20, 5, 5]) == 0.0


def test_mask_pixels_is_nonzero():
    m = np.random.default_rng(1).random((37, 53)) > 0.8
    vs, us = F.mask_pixels(m)
    ev, eu = np.nonzero(m)
    assert np.array_equal(vs, ev) and np.array_equal(us, eu)
    assert len(F.mask_pixels(np.zeros((4, 5), bool))[0]) == 0


def test_faces_the_first_round_missed():
    from pointloc import datasets

    # pointing-30/0021: a pale face that histogram equalisation washes out (the equalised
    # whole-image search found the checked shirt), on a skin-coloured wall (no skin window
    # holds the face: MTCNN finds it in the whole image); pointing-sweep/0013: a 26 px face
    # at 3 m
    for s in (datasets.load("pointing-30")[21], datasets.load("pointing-sweep")[13]):
        for det in ("mtcnn", "haar"):
            fe = F.detect_face_and_eye(s.left, detector=det)
            assert fe.face is not None and F.box_iou(fe.face, s.truth["face_box"]) >= 0.5, (s.name, det)
            assert np.hypot(*(fe.eye - s.truth["eye_px"])) <= 5.0, (s.name, det)
    # the Haar cascade needs its small-face pass for the far face
    far = datasets.load("pointing-sweep")[13]
    assert F.detect_face_and_eye(far.left, detector="haar", small_face_px=None, rotations_deg=()).face is None


def _cache_scene(seed: int) -> tuple[np.ndarray, SK.SkinModel]:
    rng = np.random.default_rng(seed)
    rgb = np.full((120, 160, 3), (60, 90, 140), np.uint8)
    rgb[30:90, 40:100] = (200, 140, 110)  # a skin-coloured block
    rgb = np.clip(rgb + rng.integers(-8, 9, rgb.shape), 0, 255).astype(np.uint8)
    r, g, s = (np.asarray(v, float) for v in SK._chromaticity(rgb[40:80, 50:90]))
    model = SK.SkinModel(np.array([r.mean(), g.mean()]), np.cov(np.stack([r.ravel(), g.ravel()])) + 1e-4 * np.eye(2),
                         2.5, 60.0, 765.0)
    return rgb, model


def test_skin_caches_never_return_a_rewritten_plain_image():
    """The skin distances and the right image's components of a plain array are not kept past
    a shared_distances() block: the same buffer rewritten gives the new image's results."""
    rgb, model = _cache_scene(0)
    roi = (0, 0, rgb.shape[1], rgb.shape[0])
    with SK.shared_distances():
        d1 = SK._roi_distance(rgb, roi, model)
        assert SK._roi_distance(rgb, roi, model) is d1  # shared within the block
    n1 = FT._right_skin_components(rgb, roi, model, 40)[0]
    rgb[:] = rgb[::-1, ::-1]  # another image in the same buffer
    rgb[:, :] = np.roll(rgb, 50, axis=1)
    assert np.array_equal(SK._roi_distance(rgb, roi, model), model.mahalanobis(rgb))
    lab = FT._right_skin_components(rgb, roi, model, 40)[1]
    assert np.array_equal(lab != 0, SK._roi_components(SK.skin_in_roi(rgb, roi, model, 40), roi)[1] != 0)
    assert n1 >= 2


def test_skin_cache_scope_is_per_thread():
    """Another thread's shared_distances() block does not make this thread keep plain images."""
    import threading

    rgb, model = _cache_scene(1)
    roi = (0, 0, rgb.shape[1], rgb.shape[0])
    inside, leave = threading.Event(), threading.Event()

    def other() -> None:
        with SK.shared_distances():
            inside.set()
            leave.wait(10)

    t = threading.Thread(target=other)
    t.start()
    try:
        assert inside.wait(10)
        SK._roi_distance(rgb, roi, model)
        rgb[:] = 255 - rgb
        assert np.array_equal(SK._roi_distance(rgb, roi, model), model.mahalanobis(rgb))
    finally:
        leave.set()
        t.join()
