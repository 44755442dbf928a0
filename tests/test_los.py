"""Tests of chapter 3 (pointloc.los): 2D and 3D lines of sight, object search and recognition."""
from __future__ import annotations

import cv2
import numpy as np
import pytest

from pointloc import los
from pointloc.errors import DegenerateError, InputError


def test_fit_line_2d_recovers_direction_from_noisy_points():
    rng = np.random.default_rng(0)
    d = np.array([np.cos(0.4), np.sin(0.4)])
    t = np.linspace(0, 200, 30)
    n = np.array([-d[1], d[0]])
    pts = np.array([10.0, 20.0]) + t[:, None] * d + rng.normal(0, 0.5, 30)[:, None] * n
    c, e = los.fit_line_2d(pts)
    assert np.degrees(np.arccos(abs(e @ d))) < 0.3
    assert e @ d > 0  # oriented from the first point to the last
    assert abs((c - np.array([10.0, 20.0])) @ n) < 0.5


def test_fit_line_2d_degenerate():
    with pytest.raises(DegenerateError):
        los.fit_line_2d([[1.0, 1.0], [1.0, 1.0]])
    with pytest.raises(InputError):
        los.fit_line_2d([[1.0, 1.0]])


def test_line_of_sight_2d_two_points_and_least_squares():
    r = los.line_of_sight_2d([100.0, 100.0], [130.0, 140.0])
    assert np.allclose(r.direction, [0.6, 0.8])
    assert r.t_start == pytest.approx(50.0)
    assert np.allclose(r.point(50.0)[0], [130.0, 140.0])
    # extra points on the same line give the same line; the origin is the eye's foot
    r2 = los.line_of_sight_2d([100.0, 100.0], [130.0, 140.0], extra_points=[[115.0, 120.0], [121.0, 128.0]])
    assert np.allclose(r2.direction, [0.6, 0.8])
    assert np.allclose(r2.origin, [100.0, 100.0])
    with pytest.raises(DegenerateError):
        los.line_of_sight_2d([5.0, 5.0], [5.0, 5.0])


def test_ray_exit_and_sample():
    r = los.line_of_sight_2d([10.0, 10.0], [20.0, 10.0])
    assert r.t_exit(100, 50) == pytest.approx(89.0)
    t, p = r.sample(100, 50, step=1.0)
    assert t[0] == pytest.approx(10.0) and p[-1, 0] <= 99.0
    assert np.all(p[:, 1] == 10.0)


def _scene_image():
    """Grey floor with a red disc, a blue rectangle and a green standing cylinder silhouette."""
    img = np.full((240, 320, 3), 120, np.uint8)
    cv2.circle(img, (150, 100), 18, (220, 30, 30), -1)                    # red ball
    cv2.rectangle(img, (200, 80), (240, 120), (30, 40, 210), -1)          # blue box face
    # green cylinder: rectangle with elliptical top and bottom
    cv2.rectangle(img, (262, 70), (292, 130), (40, 190, 40), -1)
    cv2.ellipse(img, (277, 70), (15, 6), 0, 0, 360, (40, 190, 40), -1)
    cv2.ellipse(img, (277, 130), (15, 6), 0, 0, 360, (40, 190, 40), -1)
    return img


def test_segment_objects_colour_and_shape():
    labels, blobs = los.segment_objects(_scene_image())
    assert len(blobs) == 3
    got = sorted((round(b.centroid[0] / 10), b.color_name, b.shape) for b in blobs)
    assert got == [(15, "red", "ball"), (22, "blue", "box"), (28, "green", "cylinder")]
    for b in blobs:
        assert labels[int(round(b.centroid[1])), int(round(b.centroid[0]))] == b.index


def test_first_object_on_ray_takes_the_first_hit():
    img = _scene_image()
    labels, blobs = los.segment_objects(img)
    ray = los.line_of_sight_2d([20.0, 100.0], [60.0, 100.0])  # horizontal, through all three
    b, t = los.first_object_on_ray(labels, blobs, ray)
    assert b is not None and b.color_name == "red"
    assert t == pytest.approx(150 - 18 - 20, abs=4.5)
    near = los.blobs_near_ray(labels, blobs, ray)
    assert [x.color_name for x in near] == ["red", "blue", "green"]
    # a ray that misses everything
    miss = los.line_of_sight_2d([20.0, 200.0], [60.0, 200.0])
    assert los.first_object_on_ray(labels, blobs, miss)[0] is None


def test_ssd_search_finds_a_uniform_object_on_a_uniform_floor():
    img = _scene_image()
    rng = np.random.default_rng(1)
    noisy = np.clip(img.astype(float) + rng.normal(0, 2, img.shape), 0, 255).astype(np.uint8)
    ray = los.line_of_sight_2d([20.0, 100.0], [60.0, 100.0])
    res = los.ssd_search(noisy, ray)
    assert res.pixel is not None
    assert 132 <= res.pixel[0] <= 168 and abs(res.pixel[1] - 100) < 1


def test_classify_color_names():
    assert los.classify_color((230, 20, 20)) == "red"
    assert los.classify_color((20, 200, 20)) == "green"
    assert los.classify_color((20, 40, 220)) == "blue"
    assert los.classify_color((230, 220, 30)) == "yellow"
    assert los.classify_color((240, 240, 240)) == "white"
    assert los.classify_color((10, 10, 10)) == "black"


def test_first_object_3d_picks_the_nearest_object_on_the_ray():
    o = np.array([0.0, 0.0, 1.0])
    d = np.array([0.0, 0.0, 1.0])
    centers = np.array([[0.5, 0.0, 2.0], [0.01, 0.0, 3.0], [0.0, 0.02, 2.5], [0.0, 0.0, 0.5]])
    radii = np.full(4, 0.04)
    assert los.first_object_3d(o, d, centers, radii) == 2  # index 3 is behind the fingertip
    dist, t = los.ray_point_distance(o, d, centers)
    assert np.allclose(dist[:3], [0.5, 0.01, 0.02]) and np.allclose(t, [1.0, 2.0, 1.5, -0.5])
    assert los.first_object_3d(o, d, np.array([[1.0, 0.0, 2.0]]), [0.04]) is None


def test_line_of_sight_3d():
    o, d = los.line_of_sight_3d([0.0, 0.0, 2.0], [0.3, 0.0, 1.6])
    assert np.allclose(o, [0.3, 0.0, 1.6]) and np.allclose(d, [0.6, 0.0, -0.8])
    with pytest.raises(DegenerateError):
        los.line_of_sight_3d([1.0, 1.0, 1.0], [1.0, 1.0, 1.0])


def test_classify_color_in_the_studio_vocabulary():
    from pointloc.studio.scenes.pointing import OBJECT_COLORS

    assert set(los.OBJECT_COLOR_NAMES) == set(OBJECT_COLORS)
    for name, rgb in OBJECT_COLORS.items():
        for shade in (1.0, 0.75):  # lit, and a face turned from the light
            c = np.asarray(rgb, float) * shade
            assert los.classify_color(c, names=los.OBJECT_COLOR_NAMES) == name, (name, shade)
    # a white object in shade is a mid grey: grey with the full vocabulary, white in the studio's
    shaded_white = np.asarray(OBJECT_COLORS["white"], float) * 0.5
    assert los.classify_color(shaded_white) == "grey"
    assert los.classify_color(shaded_white, names=los.OBJECT_COLOR_NAMES) == "white"
    assert los.classify_color((30, 30, 32), names=los.OBJECT_COLOR_NAMES) == "black"


def _silhouette_contour(mask):
    cnts, _ = cv2.findContours(mask.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    return max(cnts, key=len).reshape(-1, 2)


def test_upright_mug_phone_and_box_silhouettes():
    # a mug seen from a little above: straight sides, the base's near half bulging down by 2.5
    # px and the rim's far half up by 2 px (40 px wide, 52 tall)
    m = np.zeros((100, 100), np.uint8)
    cv2.rectangle(m, (30, 24), (69, 73), 1, -1)
    cv2.ellipse(m, (50, 73), (20, 3), 0, 0, 180, 1, -1)
    cv2.ellipse(m, (50, 24), (20, 2), 0, 180, 360, 1, -1)
    assert los.classify_shape(_silhouette_contour(m)) == "cylinder"
    # an upright phone: a plain rectangle, taller than wide
    p = np.zeros((100, 100), np.uint8)
    cv2.rectangle(p, (40, 20), (65, 62), 1, -1)
    assert los.classify_shape(_silhouette_contour(p)) == "box"
    # a box seen from above at 45 degrees: a hexagon with corners at the top and bottom centre
    b = np.zeros((100, 100), np.uint8)
    hexagon = np.array([[20, 30], [50, 20], [80, 30], [80, 70], [50, 80], [20, 70]], np.int32)
    cv2.fillPoly(b, [hexagon], 1)
    assert los.classify_shape(_silhouette_contour(b)) == "box"


def test_object_seed_on_the_coloured_samples_only():
    # a ray hitting a purple-and-white striped object on its white stripes: the plain seed is
    # the samples' median (pale), the saturated seed the stripes' purple
    from types import SimpleNamespace

    img = np.full((20, 40, 3), 200, np.uint8)
    img[:, 0:40:4] = (150, 40, 170)  # purple stripes every 4th column
    n = 12
    uv = np.column_stack([np.arange(n) * 1.0 + 4, np.full(n, 10.0)])
    pts = np.column_stack([np.zeros(n), np.zeros(n), np.full(n, 1.5)])
    cast = los.RayCast(np.zeros(3), np.array([0, 0, 1.0]), np.arange(n) * 1.0, uv, np.full(n, 100.0),
                       np.ones(n), pts, np.zeros(n), np.zeros(n), hit=0, hits=[0])
    view = SimpleNamespace(left=img)
    plain = los.object_seed(view, cast)
    sat = los.object_seed(view, cast, saturated=True)
    assert plain is not None and sat is not None
    assert np.hypot(*(plain[1] - 1 / 3)) < 0.02
    assert np.allclose(sat[1], np.array([150, 40]) / 360.0, atol=1e-6)
    assert tuple(img[int(sat[0][1]), int(sat[0][0])]) == (150, 40, 170)
    # too few coloured samples: no saturated seed
    img2 = np.full((20, 40, 3), 200, np.uint8)
    img2[10, 4] = (150, 40, 170)
    assert los.object_seed(SimpleNamespace(left=img2), cast, saturated=True) is None
    # a later hit
    cast.hits = [0, 6]
    s6 = los.object_seed(view, cast, hit=6)
    assert s6 is not None and s6[0][0] >= uv[6, 0]



def test_ncc_at_disparities_is_the_windowed_zero_mean_ncc():
    # against the definition, window by window: a right image that is the left shifted by 7 px
    # (plus noise) peaks at disparity 7; windows leaving either image score -1
    rng = np.random.default_rng(3)
    H, W, w = 60, 90, 7
    gl = (rng.random((H, W)) * 255).astype(np.float32)
    gr = (np.roll(gl, -7, axis=1) + rng.normal(0, 3, (H, W))).astype(np.float32)
    uv = np.column_stack([rng.integers(-2, W + 2, 60), rng.integers(-2, H + 2, 60)]).astype(float)
    d0 = rng.integers(-4, 12, 60)
    K = 9
    ncc, std = los.ncc_at_disparities(gl, gr, uv, d0, K, w)
    r = w // 2
    for n, (u, v) in enumerate(uv.astype(int)):
        for k in range(K):
            d = d0[n] + k
            if not (r <= u < W - r and r <= v < H - r and u - d - r >= 0 and u - d + r <= W - 1):
                assert ncc[n, k] == -1.0
                continue
            a = gl[v - r:v + r + 1, u - r:u + r + 1].astype(float)
            b = gr[v - r:v + r + 1, u - d - r:u - d + r + 1].astype(float)
            a, b = a - a.mean(), b - b.mean()
            assert ncc[n, k] == pytest.approx((a * b).sum() / np.sqrt((a * a).sum() * (b * b).sum()), abs=1e-6)
        if r <= u < W - r and r <= v < H - r:
            assert std[n] == pytest.approx(gl[v - r:v + r + 1, u - r:u + r + 1].std(), abs=1e-4)
            if d0[n] <= 7 < d0[n] + K and r + 7 <= u:
                assert int(np.argmax(ncc[n])) == 7 - d0[n]


def test_rectified_image_reads_the_whole_warp_tile_by_tile():
    # the pair warped where it is read: the same pixels as cv2.remap of the whole image (the
    # same fixed-point maps), read by slices, by (row, column) arrays and as a whole; only the
    # tiles read are warped
    from pointloc import datasets

    s = datasets.load("pointing-30")[0]
    view = los.stereo_view(s.rig, s.left, s.right)
    ml = cv2.convertMaps(*s.rig.rectify(alpha=0.0).maps_left, cv2.CV_16SC2)
    L = cv2.remap(s.left, ml[0], ml[1], cv2.INTER_LINEAR)
    gray = cv2.cvtColor(L, cv2.COLOR_RGB2GRAY).astype(np.float32)
    assert view.left.shape == L.shape and view.gray_left.shape == gray.shape
    assert np.array_equal(view.gray_left[100:140, 300:420], gray[100:140, 300:420])
    assert 0 < view.left.warped_fraction() < 0.1
    rows, cols = np.array([5, 470, 240]), np.array([600, 3, 320])
    assert np.array_equal(view.left[rows, cols], L[rows, cols])
    assert view.left.warped_fraction() < 0.2
    assert np.array_equal(np.asarray(view.left), L) and view.left.warped_fraction() == 1.0
    assert np.array_equal(np.asarray(view.gray_left), gray)
    # read-only (the skin caches keep a rectified image's results by identity); copies are free
    for part in (view.left[10:20, 10:20], np.asarray(view.left), view.gray_left[0:4, 0:4]):
        with pytest.raises(ValueError):
            part[...] = 0
    copy = np.array(view.left)
    copy[...] = 0
    assert np.array_equal(np.asarray(view.left), L)
