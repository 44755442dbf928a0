"""Tests of chapter 4 (pointloc.fmatrix): eight-point, RANSAC, epipolar geometry, CLI."""
from __future__ import annotations

import json

import cv2
import numpy as np
import pytest

from pointloc import fmatrix as fm
from pointloc.camera import PinholeCamera, StereoRig
from pointloc.cli import main
from pointloc.errors import DataFileError, DegenerateError, InputError
from pointloc.transforms import Transform, rotation_from_rotvec

# published medians (px) of the normalised / plain eight-point on the labelled matches
VGG_NORMALISED = {"booksh": 0.34, "castle": 0.22, "kampa": 0.52, "corr": 0.026}
VGG_PLAIN = {"booksh": 3.47, "castle": 0.38, "kampa": 1.49, "corr": 0.031}


def make_rig() -> StereoRig:
    left = PinholeCamera.from_intrinsics(700.0, 700.0, 319.5, 239.5, 640, 480)
    right = PinholeCamera.from_intrinsics(690.0, 690.0, 325.0, 236.0, 640, 480)
    R = rotation_from_rotvec([0.01, -0.08, 0.005])
    return StereoRig(left, right, Transform(R, [-0.27, 0.01, 0.02]))


def scene_points(n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.column_stack([rng.uniform(-1.0, 1.0, n), rng.uniform(-0.7, 0.7, n), rng.uniform(2.0, 6.0, n)])


def matches(n: int, seed: int, noise_px: float = 0.0) -> tuple[np.ndarray, np.ndarray, StereoRig]:
    rig = make_rig()
    x1, x2 = rig.project(scene_points(n, seed))
    rng = np.random.default_rng(seed + 1000)
    return x1 + rng.normal(0, noise_px, x1.shape), x2 + rng.normal(0, noise_px, x2.shape), rig


@pytest.mark.parametrize("normalize", [True, False])
def test_exact_matches_recover_true_f(normalize: bool) -> None:
    x1, x2, rig = matches(30, 0)
    F = fm.eight_point(x1, x2, normalize=normalize)
    F_true = fm.fundamental_from_rig(rig)
    assert fm.f_difference(F, F_true) < 1e-7
    assert np.max(fm.symmetric_epipolar_distance(F, x1, x2)) < 1e-6
    assert np.linalg.matrix_rank(F, tol=1e-10) == 2
    assert abs(np.linalg.norm(F) - 1) < 1e-12


def test_from_rig_matches_camera_module() -> None:
    rig = make_rig()
    assert fm.f_difference(fm.fundamental_from_rig(rig), rig.fundamental_matrix()) < 1e-12
    e1, e2 = fm.epipoles(fm.fundamental_from_rig(rig))
    c_right_in_left = rig.right_center_in_left
    proj = rig.left.K @ c_right_in_left
    assert np.allclose(e1[:2] / e1[2], proj[:2] / proj[2], atol=1e-6)
    proj_r = rig.right.K @ rig.T  # left centre in the right camera frame is T
    assert np.allclose(e2[:2] / e2[2], proj_r[:2] / proj_r[2], atol=1e-6)


def test_exactly_eight_points() -> None:
    x1, x2, rig = matches(8, 3)
    assert fm.f_difference(fm.eight_point(x1, x2), fm.fundamental_from_rig(rig)) < 1e-6


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_normalised_equals_opencv_8point(seed: int) -> None:
    x1, x2, _ = matches(40, seed, noise_px=0.5)
    # OpenCV computes in float32 points: give both the same (float32-representable) points
    x1 = x1.astype(np.float32).astype(np.float64)
    x2 = x2.astype(np.float32).astype(np.float64)
    F_cv, _ = cv2.findFundamentalMat(x1, x2, cv2.FM_8POINT)
    F = fm.eight_point(x1, x2)
    assert fm.f_difference(F, F_cv) < 1e-6


def test_unnormalised_is_worse_under_noise() -> None:
    x1, x2, _ = matches(50, 7, noise_px=1.0)
    d_n = np.median(fm.symmetric_epipolar_distance(fm.eight_point(x1, x2), x1, x2))
    d_p = np.median(fm.symmetric_epipolar_distance(fm.eight_point(x1, x2, normalize=False), x1, x2))
    assert d_n < d_p


def test_bad_input_raises() -> None:
    x1, x2, _ = matches(20, 0)
    with pytest.raises(InputError, match="at least 8"):
        fm.eight_point(x1[:7], x2[:7])
    with pytest.raises(InputError, match="differ in length"):
        fm.eight_point(x1, x2[:12])
    with pytest.raises(InputError, match="shape"):
        fm.eight_point(x1[:, :1], x2)
    bad = x1.copy()
    bad[3, 0] = np.nan
    with pytest.raises(InputError, match="NaN"):
        fm.eight_point(bad, x2)
    rep = np.repeat(x1[:4], 3, axis=0)
    with pytest.raises(DegenerateError, match="distinct"):
        fm.eight_point(rep, np.repeat(x2[:4], 3, axis=0))
    t = np.linspace(0, 1, 20)
    line = np.column_stack([100 + 300 * t, 50 + 200 * t])
    with pytest.raises(DegenerateError, match="one line"):
        fm.eight_point(line, x2)


def test_planar_scene_is_degenerate() -> None:
    rig = make_rig()
    rng = np.random.default_rng(5)
    P = np.column_stack([rng.uniform(-1, 1, 30), rng.uniform(-1, 1, 30), np.full(30, 3.0)])
    x1, x2 = rig.project(P)
    with pytest.raises(DegenerateError):
        fm.eight_point(x1, x2)


def test_seven_point_candidates() -> None:
    x1, x2, rig = matches(7, 11)
    cands = fm.seven_point(x1, x2)
    assert 1 <= len(cands) <= 3
    for F in cands:
        assert abs(np.linalg.det(F)) < 1e-9
        assert np.max(fm.symmetric_epipolar_distance(F, x1, x2)) < 1e-6
    assert min(fm.f_difference(F, fm.fundamental_from_rig(rig)) for F in cands) < 1e-6


def test_ransac_with_outliers() -> None:
    x1, x2, rig = matches(120, 4, noise_px=0.3)
    rng = np.random.default_rng(9)
    out = rng.choice(120, 45, replace=False)
    x2[out] = rng.uniform([0, 0], [640, 480], (45, 2))
    truth = np.ones(120, bool)
    truth[out] = False
    d_true = np.maximum(*fm.epipolar_distances(fm.fundamental_from_rig(rig), x1, x2))
    truth &= d_true <= 1.5  # a random outlier may land on its line by chance
    F, inl = fm.ransac(x1, x2, threshold_px=1.5, seed=0)
    assert np.sum(inl & ~truth) <= 2 and np.sum(truth & ~inl) <= 3
    clean = ~np.isin(np.arange(120), out)
    d = fm.symmetric_epipolar_distance(F, x1[clean], x2[clean])
    assert np.median(d) < 0.5
    F2, inl2 = fm.ransac(x1, x2, threshold_px=1.5, seed=0)
    assert np.array_equal(F, F2) and np.array_equal(inl, inl2)
    with pytest.raises(InputError):
        fm.ransac(x1, x2, threshold_px=0)


def test_epipolar_lines_pass_through_matches() -> None:
    x1, x2, rig = matches(10, 2)
    F = fm.fundamental_from_rig(rig)
    l2 = fm.epipolar_lines(F, x1, "right")
    assert np.allclose(np.hypot(l2[:, 0], l2[:, 1]), 1)
    assert np.allclose(np.sum(l2 * np.column_stack([x2, np.ones(10)]), 1), 0, atol=1e-6)
    l1 = fm.epipolar_lines(F, x2, "left")
    assert np.allclose(np.sum(l1 * np.column_stack([x1, np.ones(10)]), 1), 0, atol=1e-6)
    # symmetric distance of a point moved 2 px off its line, perpendicularly, in the right image
    x2b = x2 + 2.0 * l2[:, :2]
    d1, d2 = fm.epipolar_distances(F, x1, x2b)
    assert np.allclose(d2, 2.0, atol=1e-9)


# --- real pairs (VGG) ------------------------------------------------------------------------
@pytest.mark.parametrize("name", sorted(VGG_NORMALISED))
def test_vgg_labelled_matches_reproduce_published_medians(shared_data, name: str) -> None:
    s = fm.load_vgg_pairs(shared_data / "vgg-fundamental", name)
    lab = s["labels"]
    x1, x2 = s["x1"][lab], s["x2"][lab]
    med_n = np.median(fm.symmetric_epipolar_distance(fm.eight_point(x1, x2), x1, x2))
    med_p = np.median(fm.symmetric_epipolar_distance(fm.eight_point(x1, x2, normalize=False), x1, x2))
    # published figures are given to 2 significant digits
    assert med_n == pytest.approx(VGG_NORMALISED[name], rel=0.05, abs=0.006)
    assert med_p == pytest.approx(VGG_PLAIN[name], rel=0.05, abs=0.006)
    F_cv, _ = cv2.findFundamentalMat(x1, x2, cv2.FM_8POINT)
    F32 = fm.eight_point(x1.astype(np.float32), x2.astype(np.float32))
    assert fm.f_difference(F32, F_cv) < 1e-6


def test_vgg_ransac_against_opencv(shared_data) -> None:
    ours, theirs = {}, {}
    for name in VGG_NORMALISED:
        s = fm.load_vgg_pairs(shared_data / "vgg-fundamental", name)
        lab = s["labels"]
        F, inl = fm.ransac(s["x1"], s["x2"], 1.0, seed=0)
        cv2.setRNGSeed(0)
        F_cv, _ = cv2.findFundamentalMat(s["x1"], s["x2"], cv2.FM_RANSAC, 1.0, 0.999)
        ours[name] = np.median(fm.symmetric_epipolar_distance(F, s["x1"][lab], s["x2"][lab]))
        theirs[name] = np.median(fm.symmetric_epipolar_distance(F_cv, s["x1"][lab], s["x2"][lab]))
    # castle, kampa, corr: ours within 10 % of OpenCV's (in fact clearly better). booksh, a
    # nearly planar scene, is left out here: both results depend on the random draw there
    # (see docs/chapters/04-fundamental-matrix.md for the measured spread)
    for name in ("castle", "kampa", "corr"):
        assert ours[name] <= 1.1 * theirs[name], (name, ours[name], theirs[name])
    assert np.mean(list(ours.values())) <= 1.1 * np.mean(list(theirs.values()))


def test_vgg_reference_model_is_transposed(shared_data) -> None:
    s = fm.load_vgg_pairs(shared_data / "vgg-fundamental", "castle")
    lab = s["labels"]
    d_ours = np.median(fm.symmetric_epipolar_distance(s["F_ref"], s["x1"][lab], s["x2"][lab]))
    d_wrong = np.median(fm.symmetric_epipolar_distance(s["F_ref"].T, s["x1"][lab], s["x2"][lab]))
    assert d_ours < 1.0 < d_wrong
    assert fm.load_vgg_pairs(shared_data / "vgg-fundamental", "corr")["F_ref"] is None


# --- files and CLI ---------------------------------------------------------------------------
def write_matches(path, x1, x2) -> None:
    lines = ["# x1 y1 x2 y2", ""] + [f"{a:.6f} {b:.6f} {c:.6f} {d:.6f}  # match" for (a, b), (c, d) in zip(x1, x2)]
    path.write_text("\n".join(lines) + "\n")


def test_load_matches_errors(tmp_path) -> None:
    with pytest.raises(DataFileError, match="no such file"):
        fm.load_matches(tmp_path / "none.txt")
    p = tmp_path / "bad.txt"
    p.write_text("1 2 3\n")
    with pytest.raises(DataFileError, match="line 1"):
        fm.load_matches(p)
    p.write_text("1 2 a 4\n")
    with pytest.raises(DataFileError, match="line 1: not a number"):
        fm.load_matches(p)
    p.write_text("# only a comment\n")
    with pytest.raises(DataFileError, match="no matches"):
        fm.load_matches(p)


@pytest.mark.parametrize("method", ["eight-point", "normalized", "ransac"])
def test_cli_json(tmp_path, capsys, method: str) -> None:
    x1, x2, rig = matches(40, 1, noise_px=0.2)
    p = tmp_path / "m.txt"
    write_matches(p, x1, x2)
    assert main(["fmatrix", "--matches", str(p), "--method", method, "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out) >= {"F", "inliers", "median_epipolar_px"}
    F = np.array(out["F"])
    assert F.shape == (3, 3) and len(out["inliers"]) == 40
    assert out["median_epipolar_px"] < 0.5
    assert fm.f_difference(F, fm.fundamental_from_rig(rig)) < 0.05


def test_cli_errors_exit_2(tmp_path, capsys) -> None:
    p = tmp_path / "few.txt"
    write_matches(p, np.zeros((3, 2)), np.ones((3, 2)))
    assert main(["fmatrix", "--matches", str(p)]) == 2
    assert "at least 8" in capsys.readouterr().err
    assert main(["fmatrix", "--matches", str(tmp_path / "missing.txt")]) == 2
    t = np.arange(12.0) * 10
    write_matches(p, np.column_stack([t, 2 * t + 5]), np.column_stack([t, t * t / 50]))
    assert main(["fmatrix", "--matches", str(p)]) == 2
    assert "line" in capsys.readouterr().err
