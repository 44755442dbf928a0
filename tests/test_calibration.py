"""Tests of chapter 1 (pointloc.calibration and ``pointloc calibrate``).

Ground truth: exact synthetic projections (DLT must recover K, R, t exactly), the studio's
``cube`` scenes (bars: focal length within 1 %, camera centre within 1 cm with 0.3 px corner
noise) and OpenCV's real stereo chessboard samples (published left fx = 535.9157 px with
CALIB_FIX_ASPECT_RATIO, baseline about 83.6 mm).
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from pointloc import calibration as cal
from pointloc import calibration_chessboard as chess
from pointloc import calibration_cube as cubes
from pointloc.camera import PinholeCamera, StereoRig, load_rig
from pointloc.cli import main
from pointloc.errors import DataFileError, DegenerateError, InputError
from pointloc.transforms import Transform, look_at, rotation_y

PUBLISHED_FX = 535.9157
PUBLISHED_BASELINE_M = 0.0836


# ---------------------------------------------------------------------------------------------
# synthetic 3D target: three faces of a 3x3 cube, four corners per sticker
# ---------------------------------------------------------------------------------------------
def _cube_points(edge: float = 0.057, n: int = 3, gap: float = 0.001) -> np.ndarray:
    s = edge / n
    pts = []
    for face in range(3):
        for i in range(n):
            for j in range(n):
                for a, c in ((gap, gap), (s - gap, gap), (s - gap, s - gap), (gap, s - gap)):
                    u, v = i * s + a, j * s + c
                    pts.append([(u, v, 0.0), (0.0, u, v), (u, 0.0, v)][face])
    return np.array(pts)


def _synthetic_rig() -> tuple[StereoRig, Transform, np.ndarray]:
    """Two cameras 27 cm apart, each 0.21 m from the cube, converged on it (~270 px wide)."""
    left = PinholeCamera.from_intrinsics(700.0, 702.0, 321.0, 238.0, 640, 480)
    right = PinholeCamera.from_intrinsics(695.0, 695.0, 318.0, 242.0, 640, 480)
    X = _cube_points()
    c = X.mean(axis=0)
    offset = np.array([-0.135, -0.1, -0.12])
    world2left = look_at(c + offset, c).inverse()
    world2right = look_at(c + offset * [-1, 1, 1] + [0, 0.004, 0], c).inverse()
    return StereoRig(left, right, world2right @ world2left.inverse()), world2left, X


def test_hartley_normalization_centres_and_scales():
    pts = np.random.default_rng(1).normal(size=(30, 2)) * 100 + 300
    T, n = cal.hartley_normalization(pts)
    assert np.allclose(n.mean(axis=0), 0, atol=1e-12)
    assert np.isclose(np.mean(np.linalg.norm(n, axis=1)), np.sqrt(2))
    h = np.column_stack([pts, np.ones(30)]) @ T.T
    assert np.allclose(h[:, :2], n)


def test_dlt_exact_recovery_without_noise():
    rig, w2l, X = _synthetic_rig()
    uv = rig.left.project(X, w2l)
    P = cal.dlt_projection_matrix(X, uv)
    K, R, t = cal.decompose_projection_matrix(P)
    assert np.allclose(K, rig.left.K, atol=1e-6)
    assert np.allclose(R, w2l.R, atol=1e-9)
    assert np.allclose(t, w2l.t, atol=1e-9)
    # P has arbitrary scale and sign: the decomposition does not care
    K2, R2, t2 = cal.decompose_projection_matrix(-3.7 * P)
    assert np.allclose(K2, K) and np.allclose(R2, R) and np.allclose(t2, t)


def test_dlt_minimum_six_points_exact():
    rig, w2l, X = _synthetic_rig()
    idx = [0, 7, 40, 45, 80, 107]  # on three planes
    res = cal.calibrate_camera_dlt(X[idx], rig.left.project(X[idx], w2l), (640, 480), refine=False)
    assert np.allclose(res.camera.K, rig.left.K, atol=1e-5)
    assert res.rms_px < 1e-6


def test_stereo_dlt_exact_recovery():
    rig, w2l, X = _synthetic_rig()
    ul, ur = rig.left.project(X, w2l), rig.right.project(X, rig.left2right @ w2l)
    sc = cal.calibrate_stereo_dlt(X, ul, ur, (640, 480))
    assert np.allclose(sc.rig.left.K, rig.left.K, atol=1e-6)
    assert np.allclose(sc.rig.right.K, rig.right.K, atol=1e-6)
    assert sc.rig.left2right.allclose(rig.left2right, atol=1e-9)
    assert np.isclose(sc.baseline_m, rig.baseline, atol=1e-9)
    assert np.allclose(sc.left.center_m, w2l.inverse().t, atol=1e-9)
    assert sc.rms_px < 1e-8


def test_stereo_dlt_with_noise_single_view():
    """0.3 px noise on 108 corners of one cube view ~270 px wide, 10 noise draws.

    The camera centre is always within 1 cm; the focal length of a single view scatters by
    about 0.5 % (RMS over draws), so the 1 % bar holds on average (see the multi-view test
    for the bar on every draw).
    """
    rig, w2l, X = _synthetic_rig()
    fx_err, centre_err = [], []
    for seed in range(10):
        rng = np.random.default_rng(seed)
        ul = rig.left.project(X, w2l) + rng.normal(0, 0.3, (len(X), 2))
        ur = rig.right.project(X, rig.left2right @ w2l) + rng.normal(0, 0.3, (len(X), 2))
        sc = cal.calibrate_stereo_dlt(X, ul, ur, (640, 480))
        fx_err += [sc.rig.left.fx / rig.left.fx - 1, sc.rig.right.fx / rig.right.fx - 1]
        centre_err += [np.linalg.norm(sc.left.center_m - w2l.inverse().t),
                       np.linalg.norm(sc.right.center_m - (rig.left2right @ w2l).inverse().t)]
        # RMS of the 2D residual vector: sigma * sqrt(2) * sqrt(1 - 10 / 216) ~ 0.415 px
        assert 0.36 < sc.rms_px < 0.47
    assert np.sqrt(np.mean(np.square(fx_err))) < 0.01
    assert max(centre_err) < 0.01


def test_refinement_estimates_radial_distortion():
    rig, w2l, X = _synthetic_rig()
    cam = PinholeCamera(rig.left.K, 640, 480, [-0.2, 0.05, 0, 0, 0])
    uv = cam.project(X, w2l)
    lin = cal.calibrate_camera_dlt(X, uv, (640, 480), refine=False)
    assert lin.rms_px > 0.05  # the linear model cannot absorb the distortion
    res = cal.calibrate_camera_dlt(X, uv, (640, 480), distortion="k1k2")
    assert res.rms_px < 1e-6
    assert np.allclose(res.camera.dist[:2], [-0.2, 0.05], atol=1e-4)
    assert np.allclose(res.camera.K, cam.K, atol=1e-3)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_multiview_stereo_dlt_meets_bar(seed):
    """Three views of the cube (turned by -15, 0, +15 degrees), 0.3 px noise: every draw
    gives both focal lengths within 1 %, the camera centres within 1 cm, the baseline 2 mm."""
    rig, w2l, X = _synthetic_rig()
    rng = np.random.default_rng(seed)
    worlds, uls, urs, truths = [], [], [], []
    for k in (-1, 0, 1):
        pose = w2l @ Transform(rotation_y(np.radians(15 * k)), [0.0, 0.0, 0.0])
        uls.append(rig.left.project(X, pose) + rng.normal(0, 0.3, (len(X), 2)))
        urs.append(rig.right.project(X, rig.left2right @ pose) + rng.normal(0, 0.3, (len(X), 2)))
        worlds.append(X)
        truths.append(pose)
    sc = cal.calibrate_stereo_dlt(worlds, uls, urs, (640, 480))
    assert sc.n_views == 3 and len(sc.left.extrinsics) == 3
    assert abs(sc.rig.left.fx / rig.left.fx - 1) < 0.01
    assert abs(sc.rig.right.fx / rig.right.fx - 1) < 0.01
    assert abs(sc.baseline_m - rig.baseline) < 0.002
    for est, true in zip(sc.left.extrinsics, truths):
        assert np.linalg.norm(est.inverse().t - true.inverse().t) < 0.01


def test_dlt_bad_input():
    rig, w2l, X = _synthetic_rig()
    uv = rig.left.project(X, w2l)
    with pytest.raises(InputError, match="at least 6"):
        cal.calibrate_camera_dlt(X[:5], uv[:5], (640, 480))
    with pytest.raises(InputError, match="differ"):
        cal.dlt_projection_matrix(X[:10], uv[:9])
    planar = X[:36]  # one face only: z = 0
    with pytest.raises(DegenerateError, match="coplanar"):
        cal.dlt_projection_matrix(planar, uv[:36])
    with pytest.raises(InputError):
        cal.calibrate_camera_dlt(X, uv, (640, 480), distortion="k9")


def test_points_file_round_trip_and_errors(tmp_path):
    rig, w2l, X = _synthetic_rig()
    ul, ur = rig.left.project(X, w2l), rig.right.project(X, rig.left2right @ w2l)
    f = tmp_path / "points.txt"
    cal.write_points_file(f, X, ul, ur, comment="synthetic cube")
    text = f.read_text()
    assert text.startswith("# synthetic cube")
    W, L, R = cal.read_points_file(f)
    assert W.shape == (108, 3) and np.allclose(W, X, atol=1e-6) and np.allclose(L, ul, atol=1e-3)
    bad = tmp_path / "bad.txt"
    bad.write_text("# header\n0 0 0 1 2 3\n")
    with pytest.raises(DataFileError, match="line 2: expected 7 numbers"):
        cal.read_points_file(bad)
    bad.write_text("# nothing\n\n")
    with pytest.raises(DataFileError, match="no points"):
        cal.read_points_file(bad)
    with pytest.raises(DataFileError, match="no such file"):
        cal.read_points_file(tmp_path / "missing.txt")


# ---------------------------------------------------------------------------------------------
# Zhang on OpenCV's real stereo samples
# ---------------------------------------------------------------------------------------------
def _opencv_pairs(shared_data: Path) -> tuple[list[str], list[str]]:
    folder = shared_data / "opencv-stereo-chessboard"
    if not folder.is_dir():
        pytest.skip(f"{folder} is absent")
    return sorted(map(str, folder.glob("left*.jpg"))), sorted(map(str, folder.glob("right*.jpg")))


@pytest.fixture(scope="module")
def opencv_stereo(shared_data):
    left, right = _opencv_pairs(shared_data)
    return chess.calibrate_chessboard_stereo(left, right, (9, 6), 0.025, fix_aspect_ratio=True)


def test_zhang_left_intrinsics_match_published(opencv_stereo):
    K = opencv_stereo.rig.left.K
    assert abs(K[0, 0] / PUBLISHED_FX - 1) < 0.005
    assert K[0, 0] == K[1, 1]  # CALIB_FIX_ASPECT_RATIO
    assert abs(K[0, 2] - 342.2832) < 2 and abs(K[1, 2] - 235.5708) < 2
    assert len(opencv_stereo.left.views) == 13
    assert opencv_stereo.left.rms_px < 0.5


def test_zhang_stereo_baseline_matches_published(opencv_stereo):
    assert abs(opencv_stereo.baseline_m - PUBLISHED_BASELINE_M) < 0.001
    assert np.allclose(opencv_stereo.rig.T, [-0.0836, 0.0010, 0.0013], atol=0.001)
    assert opencv_stereo.n_views == 13
    assert opencv_stereo.rms_px < 0.5


def test_zhang_mono_and_wrong_pattern(shared_data):
    left, _ = _opencv_pairs(shared_data)
    c = chess.calibrate_chessboard(left[:6], "9x6", 0.025)
    assert abs(c.camera.fx / PUBLISHED_FX - 1) < 0.02
    assert c.camera.has_distortion
    with pytest.raises(DegenerateError, match="found in 0 of 3"):
        chess.calibrate_chessboard(left[:3], "8x5", 0.025)
    with pytest.raises(InputError, match="pattern"):
        chess.calibrate_chessboard(left[:3], "nine-by-six", 0.025)


def test_zhang_on_studio_chessboards_recovers_the_rig():
    """The studio's chessboard-stereo views (same rig as cube-stereo): corners to 0.3 px of the
    truth, focal lengths within 1 %, baseline within 1 mm."""
    from pointloc import datasets

    samples = datasets.load("chessboard-stereo")
    for s in samples[:5]:
        for img, key in ((s.left, "left_px"), (s.right, "right_px")):
            corners = chess.find_chessboard_corners(img, tuple(s.truth["pattern"]))
            assert corners is not None
            assert np.max(np.linalg.norm(corners - np.array(s.truth[key]), axis=1)) < 0.35
    sc = chess.calibrate_chessboard_stereo([s.left for s in samples], [s.right for s in samples],
                                         (9, 6), samples[0].truth["square_m"])
    rig = samples[0].rig
    assert sc.n_views == len(samples)
    assert abs(sc.rig.left.fx / rig.left.fx - 1) < 0.01
    assert abs(sc.rig.right.fx / rig.right.fx - 1) < 0.01
    assert abs(sc.baseline_m - rig.baseline) < 0.001
    assert sc.rms_px < 0.2


def test_chessboard_object_points_order():
    obj = chess.chessboard_object_points((9, 6), 0.025)
    assert obj.shape == (54, 3)
    assert np.allclose(obj[1], [0.025, 0, 0]) and np.allclose(obj[9], [0, 0.025, 0])


# ---------------------------------------------------------------------------------------------
# CLI
# ---------------------------------------------------------------------------------------------
def test_cli_chessboard_writes_loadable_rig(shared_data, tmp_path, capsys):
    _opencv_pairs(shared_data)
    folder = shared_data / "opencv-stereo-chessboard"
    out = tmp_path / "rig.json"
    code = main(["calibrate", "chessboard", "--left", str(folder / "left*.jpg"),
                 "--right", str(folder / "right*.jpg"), "--pattern", "9x6", "--square", "0.025",
                 "--fix-aspect-ratio", "--out", str(out), "--json"])
    assert code == 0
    d = json.loads(capsys.readouterr().out)
    for key in ("rms", "left", "right", "R", "T", "baseline_m"):
        assert key in d
    assert "K" in d["left"] and "dist" in d["right"]
    assert abs(d["baseline_m"] - PUBLISHED_BASELINE_M) < 0.001
    rig = load_rig(out)
    assert abs(rig.left.fx / PUBLISHED_FX - 1) < 0.005
    assert np.isclose(rig.baseline, d["baseline_m"])
    assert json.loads(out.read_text())["rms"] == d["rms"]


def test_cli_bad_input_exits_2(shared_data, tmp_path, capsys):
    _opencv_pairs(shared_data)
    folder = shared_data / "opencv-stereo-chessboard"
    out = tmp_path / "rig.json"
    # wrong pattern size
    code = main(["calibrate", "chessboard", "--left", str(folder / "left0[1-3].jpg"),
                 "--right", str(folder / "right0[1-3].jpg"), "--pattern", "7x7", "--out", str(out)])
    assert code == 2 and "found in 0 of 3" in capsys.readouterr().err
    # unreadable image
    broken = tmp_path / "broken.jpg"
    broken.write_bytes(b"not a jpeg")
    code = main(["calibrate", "chessboard", "--left", str(broken), "--right", str(broken),
                 "--out", str(out)])
    assert code == 2 and "not a readable image" in capsys.readouterr().err
    # nothing matches
    code = main(["calibrate", "chessboard", "--left", str(tmp_path / "nope*.jpg"),
                 "--right", str(tmp_path / "nope*.jpg"), "--out", str(out)])
    assert code == 2 and "no left image matches" in capsys.readouterr().err
    # mismatched sizes
    import cv2

    small = tmp_path / "small.png"
    cv2.imwrite(str(small), np.zeros((100, 120), np.uint8))
    code = main(["calibrate", "chessboard", "--left", str(folder / "left01.jpg"), str(small),
                 "--right", str(folder / "right01.jpg"), str(folder / "right02.jpg"), "--out", str(out)])
    assert code == 2 and "mismatched image sizes" in capsys.readouterr().err
    assert not out.exists()


def test_cli_cube_with_points_file(tmp_path, capsys):
    import cv2

    rig, w2l, X = _synthetic_rig()
    ul, ur = rig.left.project(X, w2l), rig.right.project(X, rig.left2right @ w2l)
    pts = tmp_path / "points.txt"
    cal.write_points_file(pts, X[::5], ul[::5], ur[::5])  # 22 hand-picked points
    img = tmp_path / "img.png"
    cv2.imwrite(str(img), np.zeros((480, 640, 3), np.uint8))
    out = tmp_path / "rig.json"
    code = main(["calibrate", "cube", "--left", str(img), "--right", str(img), "--points", str(pts),
                 "--out", str(out), "--json"])
    assert code == 0
    d = json.loads(capsys.readouterr().out)
    assert abs(d["baseline_m"] - rig.baseline) < 1e-4
    assert d["rms"] < 0.01  # points written with 1e-3 px precision
    loaded = load_rig(out)
    assert np.allclose(loaded.left.K, rig.left.K, atol=0.05)
    # too few points
    cal.write_points_file(pts, X[:5], ul[:5], ur[:5])
    code = main(["calibrate", "cube", "--left", str(img), "--right", str(img), "--points", str(pts),
                 "--out", str(out)])
    assert code == 2 and "at least 6" in capsys.readouterr().err
    # mismatched image sizes
    small = tmp_path / "small.png"
    cv2.imwrite(str(small), np.zeros((240, 320, 3), np.uint8))
    code = main(["calibrate", "cube", "--left", str(img), "--right", str(small), "--points", str(pts),
                 "--out", str(out)])
    assert code == 2 and "mismatched image sizes" in capsys.readouterr().err
    # unreadable image
    code = main(["calibrate", "cube", "--left", str(tmp_path / "missing.png"), "--right", str(img),
                 "--points", str(pts), "--out", str(out)])
    assert code == 2 and "no such file" in capsys.readouterr().err


# ---------------------------------------------------------------------------------------------
# The studio's cube-stereo scenes
# ---------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def cube_samples():
    """The bundled ``cube-stereo`` samples (or the same samples generated when not built)."""
    from pointloc import datasets
    from pointloc.errors import DatasetError

    try:
        return datasets.load("cube-stereo")
    except DatasetError:
        from pointloc.studio import generate
        from pointloc.studio.build import BUNDLED

        return [generate("cube", **kw) for kw in BUNDLED["cube-stereo"].samples()]


@pytest.fixture(scope="module")
def cube_detections(cube_samples):
    """Detections of the views where the cube is found in both images (at least 9 of 10)."""
    from pointloc.errors import DegenerateError

    out = []
    for s in cube_samples:
        try:
            out.append((s, cubes.detect_cube_corners(s.left), cubes.detect_cube_corners(s.right)))
        except DegenerateError:
            continue
    assert len(out) >= len(cube_samples) - 1, f"cube found in only {len(out)} of {len(cube_samples)} views"
    return out


def _truth_points(sample):
    t = sample.truth
    return np.array(t["world_points_m"]), np.array(t["left_px"]), np.array(t["right_px"])


def test_cube_target_matches_studio_truth(cube_samples):
    cube = cubes.CubeTarget()
    for s in cube_samples:
        W, _, _ = _truth_points(s)
        assert np.allclose(cube.points(s.truth["faces"]), W, atol=1e-12)


def test_cube_detection_matches_truth(cube_samples, cube_detections):
    """Every matched corner has the right cube coordinates: its pixel is close to the true
    projection of the world point it was matched to."""
    for s, *dets in cube_detections:
        c2l = Transform.from_dict(s.truth["cube2left"])
        for det, cam, pose in ((dets[0], s.rig.left, c2l), (dets[1], s.rig.right, s.rig.left2right @ c2l)):
            assert len(det.pixels) >= 60  # at least 15 stickers on 2 or 3 faces
            assert len(det.faces) >= 2 and set(det.faces) <= set(s.truth["faces"])
            err = np.linalg.norm(cam.project(det.world, pose) - det.pixels, axis=1)
            assert np.median(err) < 0.35
            assert np.percentile(err, 90) < 1.0
            assert err.max() < 4.0  # no mismatched sticker (a sticker is ~20 px wide)
            # the labels and coordinates agree with the cube model
            cube = cubes.CubeTarget()
            for (face, r, c, k), X in zip(det.labels[::7], det.world[::7]):
                assert np.allclose(cube.sticker_corners(face, r, c)[k], X)


def test_cube_dlt_exact_on_true_projections(cube_samples):
    """The true projections (with the webcams' lens distortion) give back the truth exactly
    when the refinement models k1, k2; the centre of each camera to 0.1 mm."""
    s = cube_samples[0]
    W, L, R = _truth_points(s)
    sc = cal.calibrate_stereo_dlt(W, L, R, (s.left.shape[1], s.left.shape[0]), distortion="k1k2")
    assert np.allclose(sc.rig.left.K, s.rig.left.K, rtol=1e-6, atol=1e-3)
    assert np.allclose(sc.rig.right.K, s.rig.right.K, rtol=1e-6, atol=1e-3)
    c2l = Transform.from_dict(s.truth["cube2left"])
    assert np.linalg.norm(sc.left.center_m - c2l.inverse().t) < 1e-4
    assert abs(sc.baseline_m - s.rig.baseline) < 1e-4


def test_cube_dlt_with_corner_noise(cube_samples):
    """The issue's bar: 0.3 px noise on the true sticker corners of the ten cube-stereo views,
    one joint stereo DLT per noise draw (10 draws): focal lengths within 1 % and camera centres
    within 1 cm of the truth (RMS over the draws; the notebook prints every draw)."""
    Ws, Ls, Rs = zip(*(_truth_points(s) for s in cube_samples))
    rig = cube_samples[0].rig
    fx_err, centre_err = [], []
    for seed in range(10):
        rng = np.random.default_rng(seed)
        Ln = [u + rng.normal(0, 0.3, u.shape) for u in Ls]
        Rn = [u + rng.normal(0, 0.3, u.shape) for u in Rs]
        sc = cal.calibrate_stereo_dlt(list(Ws), Ln, Rn, (640, 480))
        fx_err += [sc.rig.left.fx / rig.left.fx - 1, sc.rig.right.fx / rig.right.fx - 1]
        for k, s in enumerate(cube_samples):
            c2l = Transform.from_dict(s.truth["cube2left"])
            centre_err.append(np.linalg.norm(sc.left.extrinsics[k].inverse().t - c2l.inverse().t))
            c2r = rig.left2right @ c2l
            centre_err.append(np.linalg.norm(sc.right.extrinsics[k].inverse().t - c2r.inverse().t))
    assert np.sqrt(np.mean(np.square(fx_err))) < 0.01
    assert abs(np.mean(fx_err)) < 0.005  # unbiased
    assert np.sqrt(np.mean(np.square(centre_err))) < 0.01
    assert np.max(centre_err) < 0.015


def test_calibrate_cube_from_detections(cube_samples, cube_detections):
    """Automatic detection -> one stereo DLT over the views: focal lengths within 1 % (the
    issue's bar, now on detected corners) and the baseline within 5 mm."""
    dets = [(dl, dr) for _, dl, dr in cube_detections]
    sc = cal.calibrate_stereo_dlt([d[0].world for d in dets], [d[0].pixels for d in dets],
                                  [d[1].pixels for d in dets], (640, 480),
                                  world_right=[d[1].world for d in dets])
    rig = cube_samples[0].rig
    assert sc.rms_px < 0.6
    assert abs(sc.rig.left.fx / rig.left.fx - 1) < 0.01
    assert abs(sc.rig.right.fx / rig.right.fx - 1) < 0.01
    assert abs(sc.baseline_m - rig.baseline) < 0.005
    # the right camera is where the truth says, seen from the left one
    assert np.linalg.norm(sc.rig.right_center_in_left - rig.right_center_in_left) < 0.015


def test_cli_cube_automatic(cube_samples, tmp_path, capsys):
    from pointloc.io import write_image

    s = cube_samples[0]
    left, right = tmp_path / "left.png", tmp_path / "right.png"
    write_image(left, s.left)
    write_image(right, s.right)
    out = tmp_path / "rig.json"
    code = main(["calibrate", "cube", "--left", str(left), "--right", str(right), "--out", str(out),
                 "--json"])
    assert code == 0
    d = json.loads(capsys.readouterr().out)
    assert d["method"] == "dlt+lm" and d["rms"] < 0.8
    assert abs(d["baseline_m"] - s.rig.baseline) < 0.03
    rig = load_rig(out)
    assert abs(rig.left.fx / s.rig.left.fx - 1) < 0.06
    # a picture without a cube
    blank = tmp_path / "blank.png"
    write_image(blank, np.full((480, 640, 3), 128, np.uint8))
    code = main(["calibrate", "cube", "--left", str(blank), "--right", str(right), "--out", str(out)])
    assert code == 2 and "cube detection" in capsys.readouterr().err
