"""Tests of chapter 5 (pointloc.depth): epipolar matching, depth, triangulation, SGBM, CLI."""
from __future__ import annotations

import json

import cv2
import numpy as np
import pytest

from pointloc import datasets
from pointloc import depth as dp
from pointloc import fmatrix as fm
from pointloc.camera import PinholeCamera, StereoRig
from pointloc.cli import main
from pointloc.errors import InputError
from pointloc.transforms import Transform, rotation_from_rotvec

W, H = 320, 240


def texture(seed: int = 0, size: int = 1024) -> np.ndarray:
    rng = np.random.default_rng(seed)
    t = cv2.GaussianBlur(rng.uniform(0, 255, (size, size)).astype(np.float32), (0, 0), 2.0)
    t = (t - t.mean()) / t.std() * 45 + 128
    return np.clip(t, 0, 255).astype(np.float32)


def plane_pair(rig: StereoRig, normal=(0.0, 0.15, 1.0), dist_m: float = 2.0, seed: int = 0):
    """Both images of a textured plane n . X = dist (left frame), ray-cast through each pixel
    (lens distortion included); returns (left, right, hit(uv_left) -> 3D points)."""
    n = np.asarray(normal, float)
    n /= np.linalg.norm(n)
    tex = texture(seed)
    scale = 0.004  # metres per texture pixel

    def image(cam: PinholeCamera, origin: np.ndarray, R_cam2left: np.ndarray) -> np.ndarray:
        uv = cam.pixel_grid().reshape(-1, 2)
        d = cam.pixel_rays(uv) @ R_cam2left.T
        t = (dist_m - origin @ n) / (d @ n)
        X = origin + t[:, None] * d
        mx = (X[:, 0] / scale + 512).reshape(cam.height, cam.width).astype(np.float32)
        my = (X[:, 1] / scale + 512).reshape(cam.height, cam.width).astype(np.float32)
        g = cv2.remap(tex, mx, my, cv2.INTER_LINEAR)
        return np.clip(np.round(g), 0, 255).astype(np.uint8)

    left = image(rig.left, np.zeros(3), np.eye(3))
    right = image(rig.right, rig.right_center_in_left, rig.R.T)

    def hit(uv: np.ndarray) -> np.ndarray:
        d = rig.left.pixel_rays(uv)
        return d * (dist_m / (d @ n))[:, None]

    return left, right, hit


def small_rig(dist=None, rot=(0.0, 0.0, 0.0), baseline=0.12) -> StereoRig:
    K = [[300.0, 0, 159.5], [0, 300.0, 119.5], [0, 0, 1]]
    left = PinholeCamera(np.array(K), W, H, np.zeros(5) if dist is None else dist)
    K2 = np.array(K)
    K2[0, 2] += 3.0
    right = PinholeCamera(K2, W, H, np.zeros(5) if dist is None else dist)
    return StereoRig(left, right, Transform(rotation_from_rotvec(rot), [-baseline, 0.002, 0.001]))


def grid_points(step: int = 40, margin: int = 30) -> np.ndarray:
    u, v = np.meshgrid(np.arange(margin + 60, W - margin, step), np.arange(margin, H - margin, step))
    return np.column_stack([u.ravel(), v.ravel()]).astype(float) + 0.3


# --- formulas ----------------------------------------------------------------------------------
def test_ipod_example() -> None:
    assert dp.depth_from_disparity(274.0, 700.0, 0.27) == pytest.approx(0.68978, abs=1e-5)
    assert dp.depth_from_disparity(274.0, 650.0, 0.27) == pytest.approx(0.64051, abs=1e-5)


def test_disparity_depth_roundtrip_and_doffs() -> None:
    d = np.array([10.0, 50.0, np.nan, -40.0, 0.0])
    z = dp.depth_from_disparity(d, 994.978, 0.193001, doffs=31.086)
    assert z[0] == pytest.approx(994.978 * 0.193001 / 41.086)
    assert np.isnan(z[2]) and np.isnan(z[3]) and np.isfinite(z[4])
    back = dp.disparity_from_depth(z[:2], 994.978, 0.193001, doffs=31.086)
    assert np.allclose(back, d[:2])
    with pytest.raises(InputError):
        dp.depth_from_disparity(d, 0.0, 0.2)


def test_depth_sigma_matches_monte_carlo() -> None:
    f, T, z, sd = 700.0, 0.27, 2.5, 0.25
    rng = np.random.default_rng(0)
    dz = dp.depth_from_disparity(f * T / z + rng.normal(0, sd, 200000), f, T)
    assert dp.depth_sigma(z, f, T, sd) == pytest.approx(np.std(dz), rel=0.02)
    assert dp.depth_sigma(2 * z, f, T, sd) == pytest.approx(4 * dp.depth_sigma(z, f, T, sd))


def test_points_from_disparity() -> None:
    cam = PinholeCamera.from_intrinsics(500, 500, 320, 240, 640, 480)
    P = np.array([[0.3, -0.2, 2.0], [-0.5, 0.1, 4.0]])
    uv = cam.project(P)
    d = 500 * 0.1 / P[:, 2]
    assert np.allclose(dp.points_from_disparity(uv, d, cam, 0.1), P)


@pytest.mark.parametrize("method", ["dlt", "midpoint"])
def test_triangulate_unrectified(method: str) -> None:
    rig = small_rig(dist=[-0.05, 0.01, 0, 0, 0], rot=(0.01, -0.05, 0.02))
    rng = np.random.default_rng(1)
    P = np.column_stack([rng.uniform(-0.5, 0.5, 20), rng.uniform(-0.4, 0.4, 20), rng.uniform(0.5, 4, 20)])
    a, b = rig.project(P)
    b[3] = np.nan
    X = dp.triangulate(rig, a, b, method=method)
    assert np.isnan(X[3]).all()
    assert np.allclose(np.delete(X, 3, 0), np.delete(P, 3, 0), atol=1e-6)


# --- matching ----------------------------------------------------------------------------------
def test_rectified_matching_recovers_disparity() -> None:
    rig = StereoRig(small_rig().left, small_rig().left, Transform(np.eye(3), [-0.1, 0, 0]))
    left, right, hit = plane_pair(rig, normal=(0.0, 0.1, 1.0), dist_m=1.5)
    pts = grid_points()
    X = hit(pts)
    d_true = 300 * 0.1 / X[:, 2]
    for score in ("ncc", "ssd"):
        m, c = dp.match_along_epipolar(left, right, pts, rectified=True, window=11, score=score, max_disparity=60)
        assert m.shape == pts.shape and c.shape == (len(pts),)
        assert np.allclose(m[:, 1], pts[:, 1])
        err = np.abs(pts[:, 0] - m[:, 0] - d_true)
        assert np.median(err) < 0.1 and np.max(err) < 0.5, score
        assert np.all((c > 0) & (c <= 1))


def test_f_line_matching_unrectified() -> None:
    rig = small_rig(rot=(0.01, -0.04, 0.01))
    left, right, hit = plane_pair(rig)
    pts = grid_points()
    truth = rig.right.project(hit(pts), rig.left2right)
    F = fm.fundamental_from_rig(rig)
    m, c = dp.match_along_epipolar(left, right, pts, F=F, window=11)
    err = np.linalg.norm(m - truth, axis=1)
    assert np.median(err) < 0.1 and np.max(err) < 0.5
    assert np.max(fm.epipolar_distances(F, pts, m)[1]) < 1e-6  # on the line by construction


def test_rig_curve_matching_with_distortion_and_depth() -> None:
    rig = small_rig(dist=[-0.25, 0.08, 0.0, 0.0, 0.0], rot=(0.0, -0.03, 0.01))
    left, right, hit = plane_pair(rig, normal=(0.1, 0.1, 1.0), dist_m=1.2, seed=3)
    pts = grid_points()
    X = hit(pts)
    truth = rig.right.project(X, rig.left2right)
    ok = rig.right.in_image(truth, margin=8)
    m, c = dp.match_along_epipolar(left, right, pts[ok], rig=rig, window=11, depth_range=(0.3, 10.0))
    assert np.median(np.linalg.norm(m - truth[ok], axis=1)) < 0.1
    Z = dp.triangulate(rig, pts[ok], m)[:, 2]
    assert np.median(np.abs(Z - X[ok, 2]) / X[ok, 2]) < 0.002
    m_lr, _ = dp.match_along_epipolar(left, right, pts[ok], rig=rig, window=(41, 11), lr_check=True)
    assert np.isfinite(m_lr).all() and np.median(np.linalg.norm(m_lr - truth[ok], axis=1)) < 0.1
    # a straight F line misses the distorted curve away from the image centre
    m_f, _ = dp.match_along_epipolar(left, right, pts[ok], F=fm.fundamental_from_rig(rig), window=11)
    assert np.median(np.linalg.norm(m_f - truth[ok], axis=1)) > np.median(np.linalg.norm(m - truth[ok], axis=1))


def test_left_right_check_rejects_invisible_matches() -> None:
    rig = StereoRig(small_rig().left, small_rig().left, Transform(np.eye(3), [-0.1, 0, 0]))
    left, right, hit = plane_pair(rig, normal=(0.0, 0.0, 1.0), dist_m=0.5)  # d = 60 px
    pts = np.array([[200.3, 100.0], [150.0, 60.0], [40.0, 120.0], [20.0, 200.0]])
    m, c = dp.match_along_epipolar(left, right, pts, rectified=True, window=11, lr_check=True)
    # the first two are visible in the right image, the last two (u < 60) are not
    assert np.allclose(pts[:2, 0] - m[:2, 0], 60.0, atol=0.2)
    assert np.isnan(m[2:]).all() and np.all(c[2:] == 0)


def test_auto_window_and_shift_run() -> None:
    rig = StereoRig(small_rig().left, small_rig().left, Transform(np.eye(3), [-0.1, 0, 0]))
    left, right, hit = plane_pair(rig, normal=(0.0, 0.1, 1.0), dist_m=1.5)
    pts = grid_points()
    d_true = 30.0 / hit(pts)[:, 2]
    for kw in ({"window": "auto"}, {"window": 9, "shift": 4}):
        m, _ = dp.match_along_epipolar(left, right, pts, rectified=True, max_disparity=60, **kw)
        assert np.median(np.abs(pts[:, 0] - m[:, 0] - d_true)) < 0.15


def test_matching_bad_input() -> None:
    img = np.zeros((H, W), np.uint8)
    pts = np.array([[100.0, 100.0]])
    with pytest.raises(InputError, match="differ in size"):
        dp.match_along_epipolar(img, np.zeros((H, W + 1), np.uint8), pts, rectified=True)
    with pytest.raises(InputError, match="exactly one geometry"):
        dp.match_along_epipolar(img, img, pts)
    with pytest.raises(InputError, match="shape"):
        dp.match_along_epipolar(img, img, np.zeros((3, 3)), rectified=True)
    with pytest.raises(InputError, match="odd"):
        dp.match_along_epipolar(img, img, pts, rectified=True, window=10)
    with pytest.raises(InputError, match="score"):
        dp.match_along_epipolar(img, img, pts, rectified=True, score="sad")
    with pytest.raises(InputError, match="rig cameras"):
        dp.match_along_epipolar(img, img, pts, rig=StereoRig(
            PinholeCamera.from_intrinsics(100, 100, 50, 50, 100, 100),
            PinholeCamera.from_intrinsics(100, 100, 50, 50, 100, 100), Transform(np.eye(3), [-0.1, 0, 0])))
    # a flat image has nothing to match: NaN, confidence 0, no exception
    m, c = dp.match_along_epipolar(img, img, pts, rectified=True)
    assert np.isnan(m).all() and c[0] == 0


def edge_pair(d_bg: int = 10, d_fg: int = 24):
    """Fronto-parallel colour pair with a depth edge: an orange textured background at
    disparity ``d_bg`` and a blue textured square (left columns 140..219, rows 70..169) at
    ``d_fg`` in front of it. Returns (left, right, true left disparity (H, W))."""
    bg = texture(5, 512)[:H, : W + 64]
    fg = texture(6, 512)[:H, : W + 64]
    col_bg, col_fg = np.array([1.0, 0.55, 0.35]), np.array([0.35, 0.6, 1.0])
    u = np.arange(W)

    def render(d_b: int, d_f: int) -> tuple[np.ndarray, np.ndarray]:
        img = bg[:, u + 32 + d_b][..., None] * col_bg  # column u shows left column u + d
        cols = u + d_f
        square = np.zeros((H, W), bool)
        square[70:170, :] = ((cols >= 140) & (cols < 220))[None, :]
        img[square] = (fg[:, cols][..., None] * col_fg)[square]
        return np.clip(np.round(img), 0, 255).astype(np.uint8), square

    left, square = render(0, 0)
    right, _ = render(d_bg, d_fg)
    return left, right, np.where(square, float(d_fg), float(d_bg))


def test_adaptive_support_holds_at_a_depth_edge() -> None:
    left, right, D = edge_pair()
    # background pixels 1-5 px from the square, all visible in both images (right of it and
    # above/below it; the strip left of it is hidden in the right image)
    pts = np.array([[u, v] for v in range(80, 160, 8) for u in (221, 222, 223, 224, 225)]
                   + [[u, v] for u in range(150, 211, 12) for v in (65, 66, 67, 172, 173, 174)], float)
    dt = D[pts[:, 1].astype(int), pts[:, 0].astype(int)]
    err = {}
    for support in ("box", "adaptive"):
        m, _ = dp.match_along_epipolar(left, right, pts, rectified=True, window=15, max_disparity=40, support=support)
        err[support] = np.abs(pts[:, 0] - m[:, 0] - dt)
    # the 15 px box window is pulled to the square (fattening), the adaptive weights are not
    assert np.mean(err["adaptive"] <= 1.0) == 1.0, err["adaptive"]
    assert np.mean(err["box"] <= 1.0) < np.mean(err["adaptive"] <= 1.0) - 0.1, err["box"]
    assert np.median(err["adaptive"]) < 0.05
    # grey images work too (lightness weights); a grey and a colour image are both used as grey
    gl, gr = (cv2.cvtColor(x, cv2.COLOR_RGB2GRAY) for x in (left, right))
    for a, b in ((gl, gr), (left, gr)):
        m, _ = dp.match_along_epipolar(a, b, pts[:5], rectified=True, window=15, max_disparity=40, support="adaptive")
        assert np.all(np.abs(pts[:5, 0] - m[:, 0] - dt[:5]) <= 1.0)
    with pytest.raises(InputError, match="support"):
        dp.match_along_epipolar(left, right, pts, rectified=True, support="bilateral")


def test_adaptive_support_on_every_geometry() -> None:
    rig = StereoRig(small_rig().left, small_rig().left, Transform(np.eye(3), [-0.1, 0, 0]))
    left, right, hit = plane_pair(rig, normal=(0.0, 0.1, 1.0), dist_m=1.5)
    pts = grid_points()
    d_true = 30.0 / hit(pts)[:, 2]
    for kw in ({}, {"score": "ssd"}, {"lr_check": True, "window": (41, 11)}):
        m, c = dp.match_along_epipolar(left, right, pts, rectified=True, max_disparity=60, support="adaptive", **kw)
        err = np.abs(pts[:, 0] - m[:, 0] - d_true)
        assert np.median(err) < 0.1 and np.max(err) < 0.5, kw
        assert np.all((c > 0) & (c <= 1))
    rig = small_rig(dist=[-0.25, 0.08, 0.0, 0.0, 0.0], rot=(0.0, -0.03, 0.01))
    left, right, hit = plane_pair(rig, normal=(0.1, 0.1, 1.0), dist_m=1.2, seed=3)
    truth = rig.right.project(hit(pts), rig.left2right)
    ok = rig.right.in_image(truth, margin=8)
    m, _ = dp.match_along_epipolar(left, right, pts[ok], rig=rig, window=11, depth_range=(0.3, 10.0),
                                   support="adaptive", lr_check=True)
    assert np.isfinite(m).all() and np.median(np.linalg.norm(m - truth[ok], axis=1)) < 0.1


def test_sgm_at_a_depth_edge_and_its_left_right_check() -> None:
    left, right, D = edge_pair()
    visible = np.ones(D.shape, bool)
    visible[:, :10] = False  # no match inside the right image
    visible[70:170, 126:140] = False  # background strip hidden behind the square in the right image
    hidden = ~visible
    hidden[:, :10] = False
    for paths in (8, 4):
        err = np.abs(dp.sgm_disparity(left, right, 40, paths=paths) - D)
        assert np.mean(err[visible] <= 1.0) >= 0.99 and np.median(err[visible]) < 0.05, paths
    checked = dp.sgm_disparity(left, right, 40, lr_check=True)
    assert np.isnan(checked[hidden]).mean() >= 0.9  # the occlusion is found
    kept = visible & np.isfinite(checked)
    assert kept.sum() >= 0.97 * visible.sum() and np.mean(np.abs(checked - D)[kept] <= 1.0) >= 0.99
    disp, conf = dp.sgm_disparity(left, right, 40, min_disparity=5, return_confidence=True)
    assert np.isnan(disp[:, :5]).all() and np.all(conf[:, :5] == 0) and np.all((conf >= 0) & (conf <= 1))


def test_sgm_through_match_along_epipolar_on_a_slanted_plane() -> None:
    rig = StereoRig(small_rig().left, small_rig().left, Transform(np.eye(3), [-0.1, 0, 0]))
    left, right, hit = plane_pair(rig, normal=(0.0, 0.1, 1.0), dist_m=1.5)
    pts = grid_points()
    d_true = 30.0 / hit(pts)[:, 2]
    m, c = dp.match_along_epipolar(left, right, pts, rectified=True, max_disparity=60, support="sgm")
    err = np.abs(pts[:, 0] - m[:, 0] - d_true)
    assert np.median(err) < 0.25 and np.max(err) < 0.5  # SGM's parabola is coarser than the windows'
    assert np.array_equal(m[:, 1], pts[:, 1]) and np.all((c > 0) & (c <= 1))
    # the same numbers as the dense map read at the nearest pixels
    D = dp.sgm_disparity(left, right, 60)
    iu, iv = np.round(pts[:, 0]).astype(int), np.round(pts[:, 1]).astype(int)
    assert np.allclose(pts[:, 0] - m[:, 0], D[iv, iu], atol=1e-4)
    m2, _ = dp.match_along_epipolar(left, right, pts, rectified=True, max_disparity=60, support="sgm", lr_check=True)
    assert np.allclose(m2, m)
    # a point left of the smallest disparity has no candidate
    m3, c3 = dp.match_along_epipolar(left, right, [[3.0, 50.0]], rectified=True, min_disparity=10,
                                     max_disparity=60, support="sgm")
    assert np.isnan(m3).all() and c3[0] == 0
    for kw, msg in (({"rectified": False, "F": np.eye(3)}, "rectified"), ({"max_disparity": 320}, "width"),
                    ({"min_disparity": -1}, "min_disparity"), ({"score": "ssd"}, "score"), ({"shift": 2}, "shift")):
        args = {"rectified": True, "max_disparity": 60, "support": "sgm", **kw}
        with pytest.raises(InputError, match=msg):
            dp.match_along_epipolar(left, right, pts, **args)
    with pytest.raises(InputError, match="cost volume"):
        dp.sgm_disparity(np.zeros((2000, 3000), np.uint8), np.zeros((2000, 3000), np.uint8), 2000)
    with pytest.raises(InputError, match="paths"):
        dp.sgm_aggregate(np.zeros((5, 5, 3), np.float32), np.zeros((5, 5), np.uint8), paths=6)


def _forward_right_map(D: np.ndarray) -> np.ndarray:
    """Right disparity map of a left map by forward warping (the nearer surface wins)."""
    h, w = D.shape
    v, u = np.mgrid[0:h, 0:w]
    x = u - np.round(D).astype(int)
    ok = (x >= 0) & (x < w)
    DR = np.full((h, w), -np.inf)
    np.maximum.at(DR, (v[ok], x[ok]), D[ok])
    return np.where(np.isfinite(DR), DR, np.nan)


@pytest.mark.parametrize("band", [1, 2, 3])
def test_sgm_refine_repairs_foreground_fattening(band: int) -> None:
    left, _, D = edge_pair()
    visible = np.ones(D.shape, bool)
    visible[:, :10] = False
    visible[70:170, 126:140] = False  # background strip hidden behind the square in the right image
    fat = D.copy()
    fat[70 - band : 170 + band, 140 - band : 220 + band] = 24.0  # the square smeared into the background
    smeared = (fat != D) & visible
    # the smeared pixels fail the left-right check against the true right map: the colour-guided
    # median of the consistent ones gives them back the background's disparity, the rest is kept
    R, support = dp.sgm_refine(fat, _forward_right_map(D), left)
    assert np.mean(R[smeared] == D[smeared]) >= 0.98, band
    assert np.mean(R[~smeared & visible] == D[~smeared & visible]) >= 0.999
    assert np.all((support >= 0) & (support <= 1)) and np.median(support[smeared]) > 0.9
    if band == 1:  # even when both maps agree on the smear, the background's colour outvotes it
        R, _ = dp.sgm_refine(fat, _forward_right_map(fat), left)
        assert np.mean(R[smeared] == D[smeared]) >= 0.9
    # only the given pixels: the dense result there; a grey guide (lightness only) works too
    px = np.array([[220, 100], [150, 100], [100, 50]])
    R, _ = dp.sgm_refine(fat, _forward_right_map(D), left)
    r, _ = dp.sgm_refine(fat, _forward_right_map(D), left, pixels=px)
    assert r.shape == (3,) and np.array_equal(r, R[px[:, 1], px[:, 0]])
    r, _ = dp.sgm_refine(fat, _forward_right_map(D), cv2.cvtColor(left, cv2.COLOR_RGB2GRAY), pixels=px)
    assert r.shape == (3,) and np.all(np.isin(r, [10.0, 24.0]))


def test_sgm_refined_matcher_and_bad_input() -> None:
    left, right, D = edge_pair()
    visible = np.ones(D.shape, bool)
    visible[:, :10] = False
    visible[70:170, 126:140] = False
    plain = np.abs(dp.sgm_disparity(left, right, 40) - D)[visible]
    disp, conf = dp.sgm_refined_disparity(left, right, 40, return_confidence=True)
    refined = np.abs(disp - D)[visible]
    assert np.mean(refined <= 1.0) >= 0.999 and np.mean(refined <= 1.0) >= np.mean(plain <= 1.0)
    assert np.all((conf >= 0) & (conf <= 1))
    checked = dp.sgm_refined_disparity(left, right, 40, lr_check=True)
    assert np.isnan(checked[70:170, 126:140]).mean() >= 0.9 and np.isfinite(checked[visible]).mean() >= 0.97
    # through match_along_epipolar: the dense map read at the nearest pixels
    rig = StereoRig(small_rig().left, small_rig().left, Transform(np.eye(3), [-0.1, 0, 0]))
    left2, right2, hit = plane_pair(rig, normal=(0.0, 0.1, 1.0), dist_m=1.5)
    pts = grid_points()
    m, c = dp.match_along_epipolar(left2, right2, pts, rectified=True, max_disparity=60, support="sgm-refined")
    err = np.abs(pts[:, 0] - m[:, 0] - 30.0 / hit(pts)[:, 2])
    assert np.median(err) < 0.25 and np.max(err) < 0.5
    assert np.array_equal(m[:, 1], pts[:, 1]) and np.all((c > 0) & (c <= 1))
    dense = dp.sgm_refined_disparity(left2, right2, 60)
    iu, iv = np.round(pts[:, 0]).astype(int), np.round(pts[:, 1]).astype(int)
    assert np.allclose(pts[:, 0] - m[:, 0], dense[iv, iu], atol=1e-4)
    m2, _ = dp.match_along_epipolar(left2, right2, pts, rectified=True, max_disparity=60, support="sgm-refined",
                                    lr_check=True)
    assert np.allclose(m2, m)
    with pytest.raises(InputError, match="rectified"):
        dp.match_along_epipolar(left, right, pts, F=np.eye(3), support="sgm-refined")
    with pytest.raises(InputError, match="score"):
        dp.match_along_epipolar(left, right, pts, rectified=True, max_disparity=40, support="sgm-refined",
                                score="ssd")
    for kw, msg in (({"radius": 0}, "radius"), ({"passes": 0}, "passes"), ({"gamma_c": 0.0}, "gamma"),
                    ({"pixels": [[W, 0]]}, "pixels")):
        with pytest.raises(InputError, match=msg):
            dp.sgm_refine(D, D, left, **kw)
    with pytest.raises(InputError, match="weights"):
        dp.sgm_cost_volume(left, right, 40, colour_weight=0.3)  # 0.5 + 2 x 0.25 + 0.3 > the invalid cost 1
    with pytest.raises(InputError, match="colour_lambda"):
        dp.sgm_cost_volume(left, right, 40, ncc_weight=0.1, colour_weight=0.2, colour_lambda=0.0)
    with pytest.raises(InputError, match="maps"):
        dp.sgm_refine(D, D[:, :-1], left)
    with pytest.raises(InputError, match="guide"):
        dp.sgm_refine(D, D, left[:, :-1])


# --- Motorcycle (scikit-image's Middlebury 2014 pair, real) -------------------------------------
#: The reported matcher on Motorcycle: NCC, 9 px window shiftable by 4 px, averaged with the
#: 11 and 35 px adaptive-support-weight windows.
OURS = {"window": 9, "shift": 4, "support": "adaptive"}


def motorcycle_points(n: int, window: int, seed: int = 0):
    mc = datasets.motorcycle()
    disp = np.where(np.isfinite(mc.disparity), mc.disparity, np.nan).astype(np.float64)
    sets = dp.disparity_eval_masks(mc.left, disp, window)
    return mc, disp, {k: dp.sample_pixels(v, n, seed=seed, margin=20) for k, v in sets.items()}


@pytest.fixture(scope="module")
def motorcycle_within_1px() -> dict:
    """Share within 1 px of the truth at 300 textured / continuous pixels (seed 0) of the
    adaptive NCC, our semi-global matcher (census + NCC cost), the same refined at depth edges
    (``support="sgm-refined"``), the box NCC (9 px, shift 4), the report's SSD (11 px) and
    OpenCV's SGBM. Each method matches both sets in one call (one dense map for the SGM ones)."""
    mc, disp, sets = motorcycle_points(300, 11)
    sgbm = dp.dense_disparity(mc.left, mc.right, max_disparity=80)
    methods = {"ours": OURS, "sgm": {"support": "sgm"}, "refined": {"support": "sgm-refined"},
               "box": {"window": 9, "shift": 4}, "ssd": {"window": 11, "score": "ssd"}}
    names = list(sets)
    pts = np.vstack([sets[k] for k in names])
    part = np.repeat(np.arange(len(names)), [len(sets[k]) for k in names])
    iu, iv = pts[:, 0].astype(int), pts[:, 1].astype(int)
    dt = disp[iv, iu]
    res: dict = {}
    for label, kw in methods.items():
        m, _ = dp.match_along_epipolar(mc.left, mc.right, pts, rectified=True, max_disparity=80, **kw)
        ok = np.abs(pts[:, 0] - m[:, 0] - dt) <= 1.0  # every point counts, NaN as a miss
        for j, name in enumerate(names):
            res[name, label] = float(np.mean(ok[part == j]))
    ok = np.abs(sgbm[iv, iu] - dt) <= 1.0
    for j, name in enumerate(names):
        res[name, "sgbm"] = float(np.mean(ok[part == j]))
    return res


def test_motorcycle_ncc_within_1px_and_vs_sgbm(motorcycle_within_1px) -> None:
    res = motorcycle_within_1px
    assert res["continuous", "ours"] >= 0.95, res
    for name in ("textured", "continuous"):
        assert res[name, "ours"] >= res[name, "sgbm"], (name, res)  # no worse than SGBM there
        assert res[name, "ours"] >= res[name, "ssd"], (name, res)
    # the adaptive support weights gain over the box window where windows cross depth edges
    assert res["textured", "ours"] >= res["textured", "box"] + 0.03, res
    # our semi-global matcher: above the box window and SGBM, one surface nearly always right
    assert res["continuous", "sgm"] >= 0.95, res
    for name in ("textured", "continuous"):
        assert res[name, "sgm"] >= res[name, "sgbm"] + 0.03 and res[name, "sgm"] >= res[name, "box"], (name, res)
    # refined at depth edges: above the plain semi-global matcher on all textured pixels, and far
    # above SGBM on both sets
    assert res["textured", "refined"] >= res["textured", "sgm"] + 0.02, res
    assert res["continuous", "refined"] >= 0.98, res
    for name in ("textured", "continuous"):
        assert res[name, "refined"] >= res[name, "sgbm"] + 0.03, (name, res)


def test_motorcycle_textured_95_percent_bar(motorcycle_within_1px) -> None:
    """Issue 4: at least 95 % of the NCC-based matches within 1 px at the sampled textured pixels
    (every point counted), beside the report's SSD and SGBM read at the same points."""
    res = motorcycle_within_1px
    assert res["textured", "refined"] >= 0.95, res
    assert res["textured", "refined"] >= res["textured", "sgbm"] and res["textured", "refined"] >= res["textured", "ssd"]


def test_bench_matching_rows() -> None:
    from pointloc.bench_depth import bench_matching

    rows = bench_matching(20, repeats=1, window_methods={"box NCC 11 px": {"window": 11}})
    names = [r["method"] for r in rows]
    assert names[0] == "OpenCV SGBM (peer)" and names[-1] == "box NCC 11 px" and len(rows) == 7
    for r in rows:
        assert 0 <= r["within_1px"] <= r["within_2px"] <= r["known"] <= 1 and r["ms_per_pair"] > 0
        assert abs(r["within_2px"] + r["bad_2"] - r["known"]) < 1e-9
    by = {r["method"]: r for r in rows}
    assert by["ours: refined SGM, default (auto range)"]["within_1px"] >= 0.95  # the bar, all textured
    assert by["ours: refined SGM, default (auto range)"]["within_1px"] >= by["OpenCV SGBM (peer)"]["within_1px"] + 0.05
    assert rows[0]["x_sgbm"] == 1.0
    with pytest.raises(InputError):
        bench_matching(0)


# --- dense disparity and the CLI ---------------------------------------------------------------
def fronto_pair(d: int = 20):
    tex = texture(1, 512)[:H, : W + d]
    left = np.clip(tex[:, :W], 0, 255).astype(np.uint8)  # left u shows texture column u
    right = np.clip(tex[:, d : d + W], 0, 255).astype(np.uint8)  # right u shows u + d
    return left, right


@pytest.mark.parametrize("wls", [False, True])
def test_dense_disparity_fronto_parallel(wls: bool) -> None:
    left, right = fronto_pair(20)
    D = dp.dense_disparity(left, right, max_disparity=48, wls=wls)
    assert D.dtype == np.float32 and D.shape == (H, W)
    assert np.isnan(D[:, :20]).mean() > 0.5 or wls
    inner = D[20:-20, 60:-20]
    assert np.nanmedian(np.abs(inner - 20)) < 0.2 and np.isfinite(inner).mean() > 0.95
    with pytest.raises(InputError, match="exceed"):
        dp.dense_disparity(left, right, max_disparity=0)


def test_cli_disparity(tmp_path, capsys) -> None:
    from pointloc.camera import save_rig

    left, right = fronto_pair(20)
    cv2.imwrite(str(tmp_path / "l.png"), left)
    cv2.imwrite(str(tmp_path / "r.png"), right)
    out = tmp_path / "disp.npy"
    # the default: our refined matcher, its range from a coarse pass, confidence and PNG beside the map
    assert main(["disparity", str(tmp_path / "l.png"), str(tmp_path / "r.png"), "--out", str(out), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    D, C = np.load(out), np.load(tmp_path / "disp.confidence.npy")
    assert D.dtype == np.float32 and D.shape == (H, W)
    assert np.mean(np.abs(D[20:-20, 30:-20] - 20) <= 0.25) >= 0.99
    assert C.shape == (H, W) and np.all((C >= 0) & (C <= 1)) and np.all(C[np.isnan(D)] == 0)
    assert summary["matcher"] == "refined" and summary["valid_fraction"] > 0.9
    assert cv2.imread(str(tmp_path / "disp.png")) is not None
    # SGBM keeps the range asked for (it searches a multiple of 16 disparities); a rig gives metres
    rig = StereoRig(small_rig().left, small_rig().left, Transform(np.eye(3), [-0.1, 0, 0]))
    save_rig(tmp_path / "rig.json", rig)
    assert main(["disparity", str(tmp_path / "l.png"), str(tmp_path / "r.png"), "--matcher", "sgbm",
                 "--max-disparity", "18", "--out", str(out), "--rig", str(tmp_path / "rig.json"), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["max_px"] <= 18
    assert main(["disparity", str(tmp_path / "l.png"), str(tmp_path / "r.png"), "--rig", str(tmp_path / "rig.json"),
                 "--depth-range", "1.0", "2.5", "--out", str(out)]) == 0  # disparities 12..30
    assert abs(np.nanmedian(np.load(out)[20:-20, 60:-20]) - 20) < 0.2
    capsys.readouterr()
    # bad input, one line and exit 2 before any work: impossible ranges, unreadable image,
    # mismatched sizes, wrong or unwritable output
    for extra, msg in ((["--max-disparity", "100000"], "below the image width"), (["--max-disparity", "-3"], "max"),
                       (["--max-disparity", "40", "--min-disparity", "-1"], "min_disparity"),
                       (["--min-disparity", "4"], "needs --max-disparity"), (["--depth-range", "1", "2"], "--rig")):
        for matcher in ("refined", "sgbm"):
            assert main(["disparity", str(tmp_path / "l.png"), str(tmp_path / "r.png"), "--matcher", matcher,
                         "--out", str(out), *extra]) == 2, extra
            err = capsys.readouterr().err.strip()
            assert msg in err and len(err.splitlines()) == 1, err
    (tmp_path / "bad.png").write_bytes(b"not a png")
    assert main(["disparity", str(tmp_path / "bad.png"), str(tmp_path / "r.png"), "--out", str(out)]) == 2
    cv2.imwrite(str(tmp_path / "small.png"), right[:100])
    assert main(["disparity", str(tmp_path / "l.png"), str(tmp_path / "small.png"), "--out", str(out)]) == 2
    assert "differ in size" in capsys.readouterr().err
    assert main(["disparity", str(tmp_path / "l.png"), str(tmp_path / "r.png"), "--out", str(tmp_path / "d.txt")]) == 2
    (tmp_path / "afile").write_text("x")
    assert main(["disparity", str(tmp_path / "l.png"), str(tmp_path / "r.png"),
                 "--out", str(tmp_path / "afile" / "d.npy")]) == 2
    assert "is a file" in capsys.readouterr().err
    # an output folder that does not exist yet is made (as by every command)
    assert main(["disparity", str(tmp_path / "l.png"), str(tmp_path / "r.png"), "--max-disparity", "40",
                 "--out", str(tmp_path / "new" / "d.npy")]) == 0
    assert (tmp_path / "new" / "d.npy").is_file()


def test_refined_kernels_match_the_numpy_reference() -> None:
    """The numba kernels against the numpy reference of the same steps (kernels=False) on a
    crop of Motorcycle: the same maps within 0.01 px at >= 99.9 % of the pixels, the same
    unknown pixels at >= 99.9 % of them, and the same accuracy against the ground truth; a grey pair too."""
    mc = datasets.motorcycle()
    gt = np.where(np.isfinite(mc.disparity), mc.disparity, np.nan)[180:300, 260:460]
    L, R = mc.left[180:300, 260:460], mc.right[180:300, 260:460]
    for l, r in ((L, R), (cv2.cvtColor(L, cv2.COLOR_RGB2GRAY), cv2.cvtColor(R, cv2.COLOR_RGB2GRAY))):
        a, ca = dp.sgm_refined_disparity(l, r, 72, 4, return_confidence=True)
        b, cb = dp.sgm_refined_disparity(l, r, 72, 4, return_confidence=True, kernels=False)
        # known/unknown may flip only where the left-right check sits on a tie (last bits of a sum)
        assert np.mean(np.isfinite(a) == np.isfinite(b)) >= 0.999
        both = np.isfinite(a) & np.isfinite(b)
        assert np.mean(np.abs(a - b)[both] <= 0.01) >= 0.999
        assert np.mean(np.abs(ca - cb) <= 0.01) >= 0.999
        known = np.isfinite(gt)
        acc = [np.mean(np.abs(x - gt)[known] <= 1.0) for x in (a, b)]
        assert abs(acc[0] - acc[1]) <= 0.001 and acc[0] >= 0.6, acc  # known pixels, occluded ones included
    # the kernel's pieces: aggregation and winners against their references on random costs
    from pointloc import depth_kernels as dk, depth_sgm as ds

    rng = np.random.default_rng(3)
    C = rng.integers(0, 1025, (9, 13, 7)).astype(np.uint16)
    lab = rng.uniform(0, 60, (9, 13, 3)).astype(np.float32)
    for paths in (4, 8):
        disp, conf, disp_r = (np.empty(C.shape[:2], np.float32) for _ in range(3))
        dk._aggregate(C, ds._p2_maps(lab, np.float32(307), 3072.0, 2.0, paths), 307.0, paths, 5,
                      np.empty(C.shape, np.uint16), disp, conf, disp_r)
        ref = ds._aggregate_numpy(C.astype(np.float32), lab, np.float32(307), 3072.0, 2.0, paths, True)
        assert np.allclose(disp, ds._winners_numpy(ref, 5, False), atol=1e-5), paths
        assert np.allclose(disp_r, ds._winners_numpy(ref, 5, True), atol=1e-5, equal_nan=True), paths
        _, c = ds._wta(ref, False, True)
        assert np.allclose(conf, c, atol=1e-5), paths
    # census codes and the left-right check against their numpy references (integer and
    # boolean results)
    g = dp.to_gray(L)
    for window in (3, 5):
        codes = np.empty(g.shape, np.uint32)
        dk._census(g, window // 2, codes)
        assert np.array_equal(codes, ds._census_codes(g, window).astype(np.uint32)), window
    dl = rng.normal(6.3, 0.8, (20, 40)).astype(np.float32)  # matches in and (first columns) out of the image
    dr = rng.normal(6.3, 0.8, (20, 40)).astype(np.float32)
    dl[rng.random(dl.shape) < 0.1] = np.nan
    dr[rng.random(dr.shape) < 0.1] = np.nan
    ok = np.empty(dl.shape, bool)
    dk._lr_consistent(dl, dr, 1.0, ok)
    with np.errstate(invalid="ignore"):
        ref_ok = np.isfinite(dl) & (np.abs(dl - ds._back_disparity(dl, dr.astype(np.float64))) <= 1.0)
    assert np.array_equal(ok, ref_ok) and 0.2 < ok.mean() < 0.9


def test_refined_region_strips_and_ranges(monkeypatch) -> None:
    """A region of interest, strips of rows (a small memory cap) and the automatic range give
    the dense map's values; impossible ranges raise."""
    from pointloc import depth_sgm as ds

    mc = datasets.motorcycle()
    L, R = mc.left[150:330, 200:520], mc.right[150:330, 200:520]
    dense = dp.sgm_refined_disparity(L, R, 72)
    roi = dp.sgm_refined_disparity(L, R, 72, roi=(150, 60, 100, 60))
    inside = np.zeros(dense.shape, bool)
    inside[60:120, 150:250] = True
    assert np.isnan(roi[~inside]).all()
    both = inside & np.isfinite(dense) & np.isfinite(roi)
    assert both.sum() >= 0.9 * inside.sum() and np.mean(np.abs(roi - dense)[both] <= 0.01) >= 0.99
    monkeypatch.setattr(ds, "SGM_MAX_BYTES", (40 + 64) * 4 * L.shape[1] * 73)  # 40-row strips
    strips = dp.sgm_refined_disparity(L, R, 72)
    ok = np.isfinite(dense) & np.isfinite(strips)  # the paths see 32 rows beyond a strip, not all
    assert ok.mean() >= 0.95 and np.mean(np.abs(strips - dense)[ok] <= 0.5) >= 0.99
    monkeypatch.undo()
    # the range: a coarse pass covers Motorcycle's true disparities (7.2..59.9 px), a rig and
    # depths give f T / Z
    lo, hi = dp.disparity_range(mc.left, mc.right)
    known = mc.disparity[np.isfinite(mc.disparity)]
    assert lo <= np.percentile(known, 0.5) and hi >= np.percentile(known, 99.5) and hi - lo <= 90, (lo, hi)
    rig = StereoRig(small_rig().left, small_rig().left, Transform(np.eye(3), [-0.1, 0, 0]))
    assert dp.disparity_range(L, rig=rig, depth_range=(1.0, 3.0)) == (10, 30)
    for kw, msg in (({"max_disparity": 320}, "width"), ({"max_disparity": -1}, "min_disparity|below"),
                    ({"max_disparity": 10, "min_disparity": -2}, "min_disparity"),
                    ({"max_disparity": 10.5}, "whole"), ({"max_disparity": 30, "roi": (400, 0, 10, 10)}, "roi")):
        with pytest.raises(InputError, match=msg):
            dp.sgm_refined_disparity(L, R, **kw)
    with pytest.raises(InputError, match="width"):
        dp.dense_disparity(L, R, 100000)
    with pytest.raises(InputError, match="width"):
        dp.match_along_epipolar(L, R, [[100.0, 50.0]], rectified=True, max_disparity=320)


# --- the pointing target (visible surface, coarse-to-fine, the sweep) ----------------------------
def _truth(shape: str, size, Z: float, yaw: float = 0.0) -> dict:
    return {"target_id": 3, "target_position_m": [0.0, 0.0, Z],
            "objects": [{"id": 3, "shape": shape, "size_m": list(size), "position_m": [0.0, 0.0, Z], "yaw_rad": yaw}],
            "world2left": Transform.identity().to_dict()}


def test_visible_surface_depth_shapes() -> None:
    assert dp.visible_surface_depth(_truth("ball", [0.1] * 3, 1.0)) == pytest.approx(0.95)
    assert dp.visible_surface_depth(_truth("box", [0.2, 0.1, 0.06], 1.0)) == pytest.approx(0.97)
    # yawed 90 degrees about the vertical, the box shows its 0.2 m side along the view
    assert dp.visible_surface_depth(_truth("box", [0.2, 0.1, 0.06], 1.0, np.pi / 2)) == pytest.approx(0.9)
    assert dp.visible_surface_depth(_truth("cylinder", [0.08, 0.1, 0.08], 2.0)) == pytest.approx(1.96)
    assert np.isnan(dp.visible_surface_depth({"target_position_m": [0, 0, 1.0]}))


class _Sample:
    def __init__(self, left, right, rig, truth, name=""):
        self.left, self.right, self.rig, self.truth, self.name = left, right, rig, truth, name


def test_target_depth_errors_on_a_plane() -> None:
    rig = small_rig(dist=[-0.1, 0.02, 0, 0, 0], rot=(0.0, -0.02, 0.0))
    left, right, hit = plane_pair(rig, normal=(0.0, 0.05, 1.0), dist_m=0.9, seed=4)
    X = hit(np.array([[170.0, 110.0]]))[0]
    s = _Sample(left, right, rig, {"target_position_m": X.tolist()})
    for kw in ({}, {"window": 11, "score": "ssd", "use_rig_curve": False}, {"window": (41, 21, 11)}):
        r = dp.target_depth_errors([s], **kw)
        assert r["rel_error"][0] < 0.005, kw
        assert r["z_true"][0] == pytest.approx(X[2]) and np.isnan(r["z_surface"][0])
    with pytest.raises(InputError):
        dp.target_depth_errors([_Sample(left, right, rig, {})])
    with pytest.raises(InputError, match="odd"):
        dp.match_along_epipolar(left, right, [[100.0, 100.0]], rectified=True, window=(41, 10))


def _sweep_or_studio(distances=(0.8, 1.6, 2.2, 2.8)):
    """The bundled distance sweep, or (data not built) three of its scenes from the studio."""
    from pointloc.errors import DatasetError

    try:
        samples = datasets.load("pointing-sweep")
        return [s for s in samples if s.truth.get("options", {}).get("target_distance_m") is not None]
    except DatasetError:
        from pointloc import studio
        from pointloc.studio.build import RIG_SEED, SWEEP_DISTANCES_M

        from pointloc.errors import DegenerateError

        out = []
        for d in distances:
            i = SWEEP_DISTANCES_M.index(d)
            try:
                out.append(studio.generate("pointing", 4000 + i, rig_seed=RIG_SEED, target_distance_m=d,
                                           sweep="distance"))
            except DegenerateError:  # the studio found no layout for this seed
                continue
        assert len(out) >= 2
        return out


def test_pointing_sweep_target_depth_within_1_percent() -> None:
    samples = _sweep_or_studio()
    r = dp.target_depth_errors(samples)
    assert np.nanmedian(r["rel_error"]) <= 0.01, r["rel_error"]
    assert np.all(r["z_true"] >= r["z_surface"] - 1e-9)  # the seen surface is in front of the centre
