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


def test_refine_sampson_lowers_error_and_keeps_rank_2() -> None:
    x1, x2, _ = matches(60, 21, noise_px=0.5)
    F0 = fm.eight_point(x1, x2)
    F = fm.refine_sampson(F0, x1, x2)
    assert np.linalg.matrix_rank(F, tol=1e-10) == 2 and abs(np.linalg.norm(F) - 1) < 1e-12
    assert np.sum(fm.sampson_distance(F, x1, x2) ** 2) < np.sum(fm.sampson_distance(F0, x1, x2) ** 2)
    # closer to the true F on noise-free held-out matches, on average over 20 noisy sets
    h1, h2, _ = matches(200, 999)

    def err(G: np.ndarray) -> float:
        return float(np.median(fm.symmetric_epipolar_distance(G, h1, h2)))

    e_lin, e_ref = [], []
    for k in range(20):
        a, b, _ = matches(60, 100 + k, noise_px=0.5)
        G = fm.eight_point(a, b)
        e_lin.append(err(G))
        e_ref.append(err(fm.refine_sampson(G, a, b)))
    assert np.mean(e_ref) < np.mean(e_lin)
    # the robust (Cauchy) form ignores gross outliers that wreck least squares
    y2 = x2.copy()
    y2[:12] += np.random.default_rng(3).uniform(20, 60, (12, 2))
    F_rob = fm.refine_sampson(F0, x1, y2, scale_px=0.5)
    assert err(F_rob) < 0.3 and err(fm.refine_sampson(fm.eight_point(x1, y2), x1, y2)) > 1.0
    with pytest.raises(InputError):
        fm.refine_sampson(F0, x1, x2, scale_px=0.0)


def test_ransac_dominant_plane_degensac() -> None:
    # 70 of 100 true matches on one wall: many all-inlier samples have 5+ points on its
    # homography; DEGENSAC flags them and the result still recovers F
    rig = make_rig()
    rng = np.random.default_rng(12)
    u, v = rng.uniform(-1, 1, 70), rng.uniform(-0.7, 0.7, 70)
    wall = np.column_stack([u, v, 3.0 + 0.4 * u])
    P = np.vstack([wall, scene_points(30, 13)])
    x1, x2 = rig.project(P)
    x1 = x1 + rng.normal(0, 0.3, x1.shape)
    x2 = x2 + rng.normal(0, 0.3, x2.shape)
    o1, o2 = rng.uniform([0, 0], [640, 480], (40, 2)), rng.uniform([0, 0], [640, 480], (40, 2))
    r = fm.ransac(np.vstack([x1, o1]), np.vstack([x2, o2]), 1.0, seed=0)
    assert r.degenerate_samples > 0
    h1, h2, _ = matches(200, 14)
    assert np.median(fm.symmetric_epipolar_distance(r.F, h1, h2)) < 0.5
    assert r.inliers[:100].sum() >= 90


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


def vgg_ransac_medians(s: dict, seed: int) -> tuple[float, float, np.ndarray]:
    """Median symmetric distance on the labelled matches of ours and of OpenCV's FM_RANSAC,
    both run over all putative matches (1 px, confidence 0.999); and our inlier mask."""
    lab = s["labels"]
    F, inl = fm.ransac(s["x1"], s["x2"], 1.0, seed=seed)
    cv2.setRNGSeed(seed)
    F_cv, _ = cv2.findFundamentalMat(s["x1"], s["x2"], cv2.FM_RANSAC, 1.0, 0.999)
    ours = float(np.median(fm.symmetric_epipolar_distance(F, s["x1"][lab], s["x2"][lab])))
    theirs = float(np.median(fm.symmetric_epipolar_distance(F_cv, s["x1"][lab], s["x2"][lab])))
    return ours, theirs, inl


@pytest.mark.parametrize("name", sorted(VGG_NORMALISED))
def test_vgg_ransac_against_opencv(shared_data, name: str) -> None:
    # the bar: RANSAC over the putative matches within 10 % of OpenCV's FM_RANSAC, every pair
    s = fm.load_vgg_pairs(shared_data / "vgg-fundamental", name)
    ours, theirs, inl = vgg_ransac_medians(s, 0)
    assert ours <= 1.10 * theirs, (name, ours, theirs)
    # and at least as many of the labelled (hand-checked) matches are kept as inliers
    _, m_cv = cv2.findFundamentalMat(s["x1"], s["x2"], cv2.FM_RANSAC, 1.0, 0.999)
    assert np.sum(inl & s["labels"]) >= np.sum(m_cv.ravel().astype(bool) & s["labels"])


def test_ransac_identical_matches_counted_once_and_deterministic(shared_data) -> None:
    s = fm.load_vgg_pairs(shared_data / "vgg-fundamental", "booksh")
    x1, x2 = s["x1"], s["x2"]
    assert len(np.unique(np.hstack([x1, x2]), axis=0)) < len(x1)  # booksh lists some twice
    r1 = fm.ransac(x1, x2, 1.0, seed=3)
    r2 = fm.ransac(x1, x2, 1.0, seed=3)
    assert np.array_equal(r1.F, r2.F) and np.array_equal(r1.inliers, r2.inliers)
    # a repeated match gets the same inlier flag as its first copy
    key = [tuple(r) for r in np.hstack([x1, x2])]
    first = {k: i for i, k in reversed(list(enumerate(key)))}
    assert all(r1.inliers[i] == r1.inliers[first[k]] for i, k in enumerate(key))
    assert np.linalg.matrix_rank(r1.F, tol=1e-10) == 2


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
