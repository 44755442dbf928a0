"""Pinhole cameras and stereo rigs against OpenCV and exact geometry (property tests)."""
import json

import cv2
import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from pointloc.camera import PinholeCamera, StereoRig, load_camera, load_rig, save_camera, save_rig
from pointloc.errors import DataFileError, InputError
from pointloc.transforms import Transform, rotation_y

CAM = PinholeCamera.from_intrinsics(700.0, 702.0, 321.5, 238.2, 640, 480, [-0.21, 0.06, 0.0012, -0.0008, 0.01])
RIG = StereoRig(CAM, PinholeCamera.from_intrinsics(695, 697, 318, 242, 640, 480, [-0.18, 0.04, 0, 0, 0]),
                Transform(rotation_y(np.radians(-4)), [-0.27, 0.002, 0.004]))

pixel = st.tuples(st.floats(0, 639), st.floats(0, 479))
depth = st.floats(0.2, 20.0)


@settings(max_examples=100, deadline=None)
@given(pixel, depth)
def test_backproject_then_project_returns_the_pixel(uv, z):
    X = CAM.backproject(np.array(uv), z)
    assert X[2] == pytest.approx(z)
    np.testing.assert_allclose(CAM.project(X), uv, atol=1e-6)


@settings(max_examples=100, deadline=None)
@given(pixel)
def test_pixel_rays_are_unit_and_project_back(uv):
    d = CAM.pixel_rays(np.array(uv))
    assert np.linalg.norm(d) == pytest.approx(1.0)
    np.testing.assert_allclose(CAM.project(3.0 * d), uv, atol=1e-6)


def test_projection_matches_opencv_with_distortion():
    rng = np.random.default_rng(1)
    P = rng.uniform([-1, -0.8, 1], [1, 0.8, 5], (200, 3))
    ref, _ = cv2.projectPoints(P, np.zeros(3), np.zeros(3), CAM.K, CAM.dist)
    np.testing.assert_allclose(CAM.project(P), ref[:, 0], atol=1e-9)
    ref_n = cv2.undistortPoints(ref, CAM.K, CAM.dist, criteria=(cv2.TERM_CRITERIA_COUNT, 40, 0))[:, 0]
    np.testing.assert_allclose(CAM.normalize(ref[:, 0]), ref_n, atol=1e-7)


def test_points_behind_the_camera_project_to_nan():
    assert np.all(np.isnan(CAM.project([0.1, 0.2, -1.0])))


@settings(max_examples=40, deadline=None)
@given(st.tuples(st.floats(-1.5, 1.5), st.floats(-1, 1), st.floats(0.5, 8)))
def test_stereo_projection_satisfies_epipolar_constraint_and_triangulates(p):
    X = np.array(p)[None]
    ul, ur = RIG.project(X)
    assume(CAM.in_image(ul)[0] and RIG.right.in_image(ur)[0])
    # F relates undistorted pixels
    ul_u = CAM.normalize(ul) @ CAM.K[:2, :2].T + CAM.K[:2, 2]
    ur_u = RIG.right.normalize(ur) @ RIG.right.K[:2, :2].T + RIG.right.K[:2, 2]
    F = RIG.fundamental_matrix()
    line = F @ np.append(ul_u[0], 1)
    dist = abs(np.append(ur_u[0], 1) @ line) / np.hypot(*line[:2])
    assert dist < 1e-6
    np.testing.assert_allclose(RIG.triangulate(ul, ur), X, atol=1e-6)


def test_rig_geometry_baseline_and_rectification():
    assert RIG.baseline == pytest.approx(np.linalg.norm([-0.27, 0.002, 0.004]))
    rect = RIG.rectify()
    assert rect.baseline_m == pytest.approx(RIG.baseline, rel=1e-6)
    # a point maps to the same row in both rectified images
    X = np.array([[0.2, -0.1, 2.5]])
    xl = (rect.R1 @ X.T).T
    xr = (rect.R2 @ RIG.left2right.apply(X).T).T
    vl = rect.left.project(xl)[0, 1]
    vr = rect.right.project(xr)[0, 1]
    assert vl == pytest.approx(vr, abs=1e-6)
    # disparity gives back depth in the rectified frame: Z = f B / d
    d = rect.left.project(xl)[0, 0] - rect.right.project(xr)[0, 0]
    assert rect.focal_px * rect.baseline_m / d == pytest.approx(xl[0, 2], rel=1e-6)


def test_json_round_trip_with_units(tmp_path):
    save_rig(tmp_path / "rig.json", RIG, rms=0.31)
    d = json.loads((tmp_path / "rig.json").read_text())
    assert d["units"]["T"] == "m" and d["rms"] == 0.31 and d["baseline_m"] == pytest.approx(RIG.baseline)
    back = load_rig(tmp_path / "rig.json")
    np.testing.assert_allclose(back.left.K, RIG.left.K)
    np.testing.assert_allclose(back.right.dist, RIG.right.dist)
    assert back.left2right.allclose(RIG.left2right, atol=1e-15)
    save_camera(tmp_path / "cam.json", CAM)
    np.testing.assert_allclose(load_camera(tmp_path / "cam.json").K, CAM.K)


def test_bad_camera_files_and_values(tmp_path):
    with pytest.raises(DataFileError, match="no such file"):
        load_rig(tmp_path / "missing.json")
    (tmp_path / "bad.json").write_text("{not json")
    with pytest.raises(DataFileError, match="bad.json: not valid JSON"):
        load_rig(tmp_path / "bad.json")
    (tmp_path / "partial.json").write_text(json.dumps({"left": CAM.to_dict()}))
    with pytest.raises(DataFileError, match="lacks key"):
        load_rig(tmp_path / "partial.json")
    with pytest.raises(InputError, match="fx > 0"):
        PinholeCamera.from_intrinsics(-1, 1, 0, 0, 10, 10)
    with pytest.raises(InputError, match=r"shape \(N, 2\)"):
        CAM.normalize(np.zeros((3, 3)))
