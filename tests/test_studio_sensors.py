"""Tests of the studio sensors (webcams, D435, Kinect v1) and of the cube and chessboard scenes."""
from __future__ import annotations

import cv2
import numpy as np
import pytest

from pointloc.camera import PinholeCamera
from pointloc.errors import InputError
from pointloc.studio.render import Box, Light, Material, Plane, Scene
from pointloc.studio.scenes import chessboard, rubiks_cube
from pointloc.studio.sensors import (
    D435,
    DEFAULT_WEBCAM_DIST,
    Kinect1,
    KinectV1,
    capture_depth,
    capture_stereo,
    place_rig,
    webcam_rig,
)
from pointloc.transforms import Transform, rotation_y


def epipolar_distances(F: np.ndarray, xl: np.ndarray, xr: np.ndarray) -> np.ndarray:
    """Symmetric point-to-epipolar-line distances (N,) in pixels for ``xr^T F xl = 0``."""
    hl = np.column_stack([xl, np.ones(len(xl))])
    hr = np.column_stack([xr, np.ones(len(xr))])
    lr = hl @ F.T   # lines in the right image
    ll = hr @ F     # lines in the left image
    e = np.einsum("ij,ij->i", hr, lr)
    return 0.5 * (np.abs(e) / np.hypot(lr[:, 0], lr[:, 1]) + np.abs(e) / np.hypot(ll[:, 0], ll[:, 1]))


def undistort_px(cam: PinholeCamera, uv: np.ndarray) -> np.ndarray:
    """Ideal (distortion-free) pixels of distorted ones, same K."""
    xy = cam.normalize(uv)
    return xy @ cam.K[:2, :2].T + cam.K[:2, 2]


# --- webcams ---------------------------------------------------------------------------------
def test_webcam_rig_geometry():
    rig = webcam_rig()
    np.testing.assert_allclose(rig.T, [-0.27, 0, 0], atol=1e-12)
    np.testing.assert_allclose(rig.R, np.eye(3), atol=1e-12)
    assert rig.left.fx == 700.0 and rig.left.size == (640, 480)
    np.testing.assert_array_equal(rig.left.dist, DEFAULT_WEBCAM_DIST)
    conv = webcam_rig(converge_deg=10.0, dist=np.zeros(5))
    assert abs(conv.baseline - 0.27) < 1e-12 and not conv.left.has_distortion
    # the two optical axes cross in front of the rig (toe-in)
    zl = np.array([0, 0, 1.0])
    zr_in_left = conv.R.T @ np.array([0, 0, 1.0])
    angle = np.degrees(np.arccos(zl @ zr_in_left))
    assert abs(angle - 10.0) < 1e-9 and zr_in_left[0] < 0
    real = webcam_rig(seed=3)
    assert abs(real.baseline - 0.27) <= 0.002 + 1e-9
    assert real.left.fx != real.right.fx and abs(real.left.fx / 700 - 1) <= 0.01
    assert webcam_rig(seed=3).left2right == real.left2right
    with pytest.raises(InputError):
        webcam_rig(baseline_m=0)
    with pytest.raises(InputError):
        webcam_rig(dist=[0.1, 0.2])


def test_place_rig_height_and_tilt():
    w2l = place_rig(height_m=1.2, tilt_deg=15.0, position=(0.3, 0.0, -0.5))
    l2w = w2l.inverse()
    np.testing.assert_allclose(l2w.t, [0.3, -1.2, -0.5], atol=1e-12)
    axis = l2w.apply_direction([0, 0, 1.0])
    assert abs(np.degrees(np.arcsin(axis[1])) - 15.0) < 1e-9  # pitched down (world +y)
    # image "down" points roughly to the floor and x stays horizontal
    assert l2w.apply_direction([0, 1.0, 0])[1] > 0.9
    assert abs(l2w.apply_direction([1.0, 0, 0])[1]) < 1e-12


def test_projected_truth_points_satisfy_true_epipolar_constraint():
    rng = np.random.default_rng(0)
    for rig in (webcam_rig(), webcam_rig(seed=5, converge_deg=6.0, dist=[-0.2, 0.05, 0.001, -0.001, 0.0])):
        pts = np.column_stack([rng.uniform(-1, 1, 500), rng.uniform(-0.7, 0.7, 500), rng.uniform(1, 6, 500)])
        uvl, uvr = rig.project(pts)
        ok = rig.left.in_image(uvl) & rig.right.in_image(uvr)
        d = epipolar_distances(rig.fundamental_matrix(), undistort_px(rig.left, uvl[ok]), undistort_px(rig.right, uvr[ok]))
        assert ok.sum() > 200 and d.max() < 1e-6


def _wall_scene(z: float, tex: str | None = "noise") -> Scene:
    return Scene([Plane((60.0, 60.0), material=Material((0.6, 0.6, 0.6), texture=tex, texture_scale=0.05),
                        pose=Transform(np.eye(3), [0.0, 0.0, z]))],
                 light=Light(direction=(0, 0, 1.0), intensity=0.5, ambient=0.4))


def test_capture_stereo_sensor_effects():
    rig = webcam_rig(width=160, height=120, f_px=175.0)
    scene = _wall_scene(2.0, tex=None)
    w2l = Transform.identity()
    l0, r0, rl, rr = capture_stereo(scene, rig, w2l, noise_sigma=0.0, supersample=1)
    assert l0.dtype == np.uint8 and l0.shape == (120, 160, 3)
    # noise-free centre pixel: gamma-encoded 0.6 * 0.9 albedo-light product
    expected = 255 * (0.6 * 0.9) ** (1 / 2.2)
    assert abs(int(l0[60, 80, 0]) - expected) <= 1.5
    # vignetting darkens the corners
    assert l0[2, 2, 1] < l0[60, 80, 1] - 5
    # per-camera colour response: the right camera is bluer-less (gain 0.94 * 0.97)
    assert r0[60, 80, 2] < l0[60, 80, 2]
    l1, _, _, _ = capture_stereo(scene, rig, w2l, noise_sigma=3.0, seed=1, supersample=1)
    l1b, _, _, _ = capture_stereo(scene, rig, w2l, noise_sigma=3.0, seed=1, supersample=1)
    np.testing.assert_array_equal(l1, l1b)
    diff = l1.astype(float) - l0.astype(float)
    assert 2.5 < diff[30:90, 40:120].std() < 5.0  # read noise 3 plus photon noise
    bright, _, _, _ = capture_stereo(scene, rig, w2l, noise_sigma=0.0, exposure=1.5, supersample=1)
    assert bright[60, 80, 0] > l0[60, 80, 0] + 20
    np.testing.assert_array_equal(rl.object_id, 0)
    assert np.allclose(rr.depth, 2.0)


# --- depth cameras -------------------------------------------------------------------------
def small_d435(**kw) -> D435:
    """A central 320x240 crop of the D435 (same focal length and noise)."""
    return D435(width=320, height=240, cx=159.5, cy=119.5, **kw)


@pytest.mark.parametrize("z", [1.0, 3.0, 5.0])
def test_d435_depth_noise_matches_depth_sigma(z):
    sensor = small_d435()
    depth, color, r = capture_depth(_wall_scene(z), sensor, Transform.identity(), seed=int(z), with_color=False)
    assert depth.dtype == np.uint16 and color is None
    valid = depth > 0
    assert valid.mean() > 0.9
    m = depth[valid].astype(np.float64) * sensor.depth_scale
    sigma = sensor.depth_sigma(z)
    assert abs(m.std() / sigma - 1) < 0.10
    assert abs(m.mean() - z) < 0.25 * sigma
    # the error grows as Z^2: sigma(3 m) / sigma(1 m) is about 9
    assert abs(sensor.depth_sigma(3.0) / sensor.depth_sigma(1.0) - 9) < 0.1


def test_d435_holes_occlusion_and_range():
    sensor = small_d435()
    scene = _wall_scene(3.0)
    scene.add(Box((0.4, 0.4, 0.1), material=Material((0.8, 0.3, 0.2), texture="noise"),
                  pose=Transform(np.eye(3), [0.0, 0.0, 1.05])))
    depth, color, r = capture_depth(scene, sensor, Transform.identity(), seed=0)
    assert color.shape == (240, 320, 3) and color.dtype == np.uint8
    row = slice(100, 140)
    fg = np.flatnonzero(r.object_id[120] == 1)
    left_edge, right_edge = fg.min(), fg.max()
    # half-occluded band on the left of the box: f b (1/z_fg - 1/z_bg) pixels wide
    width = sensor.fb * (1 / 1.0 - 1 / 3.0)
    band_l = depth[row, int(left_edge - width + 2):left_edge - 3]
    band_r = depth[row, right_edge + 4:int(right_edge + width)]
    assert (band_l == 0).mean() > 0.95
    assert (band_r == 0).mean() < 0.1
    # the box face itself is measured, with its true depth
    face = depth[row, left_edge + 5:right_edge - 5].astype(float) * 1e-3
    assert (face > 0).mean() > 0.95 and abs(np.median(face) - 1.0) < 0.01
    # the left image edge is outside the second view: a band f b / Z wide is invalid
    wall_d, _, _ = capture_depth(_wall_scene(1.0), sensor, Transform.identity(), with_color=False)
    band = sensor.fb / 1.0
    assert np.all(wall_d[:, :int(band) - 1] == 0) and (wall_d[:, int(band) + 1:] > 0).mean() > 0.99
    # out of range: too near and too far are holes
    near, _, _ = capture_depth(_wall_scene(0.2), sensor, Transform.identity(), with_color=False)
    far, _, _ = capture_depth(_wall_scene(12.0), sensor, Transform.identity(), with_color=False)
    assert near.max() == 0 and far.max() == 0
    # the colour image is aligned: the box occupies the same pixels as in the id map
    red = (color[..., 0].astype(int) - color[..., 2].astype(int)) > 40
    assert (red == (r.object_id == 1)).mean() > 0.98


def test_kinect1_disparity_is_quantised_to_eighth_pixel():
    sensor = Kinect1(width=320, height=240, cx=159.5, cy=119.5)
    assert sensor.intrinsics().fx == 525.0 and sensor.baseline_m == 0.075
    depth, _, _ = capture_depth(_wall_scene(3.0), sensor, Transform.identity(), with_color=False)
    z = depth[depth > 0].astype(float) * sensor.depth_scale
    disp8 = sensor.fb / z * 8
    assert np.abs(disp8 - np.round(disp8)).max() < 0.05
    levels = np.unique(depth[depth > 0])
    assert 3 <= len(levels) <= 12  # a handful of 3 cm steps at 3 m
    assert abs(z.std() / sensor.depth_sigma(3.0) - 1) < 0.2


@pytest.mark.parametrize("z", [1.0, 2.5, 4.0])
def test_kinect_v1_depth_steps_grow_with_z_squared(z):
    """A wall at z: every reported depth is a disparity level f b / (k s), and neighbouring
    levels are depth_step(z) apart: f b / (d - s) - f b / d, d = f b / z, i.e. about
    z^2 s / (f b) (2.4 cm at 2.5 m with s = 1/6 px, f = 525 px, b = 75 mm)."""
    sensor = KinectV1(width=160, height=120, cx=79.5, cy=59.5, disparity_sigma_px=0.3)
    s, fb = sensor.subpixel_step_px, sensor.fx * sensor.baseline_m
    assert s == pytest.approx(1 / 6) and fb == pytest.approx(39.375)
    depth, _, _ = capture_depth(_wall_scene(z), sensor, Transform.identity(), seed=3, with_color=False)
    zs = np.unique(depth[depth > 0]).astype(float) * sensor.depth_scale
    assert len(zs) >= 4  # the noise (0.3 px) spreads the wall over several levels
    k = fb / zs / s
    # off a level by no more than the 1 mm rounding of the stored depth allows (0.5 mm in depth)
    assert np.all(np.abs(k - np.round(k)) <= (0.5e-3 + 1e-6) * fb / (zs ** 2 * s))
    gaps = np.diff(zs)
    mid = 0.5 * (zs[1:] + zs[:-1])
    # each gap between neighbouring levels is the formula's step at that depth (1 mm units)
    d = fb / zs[:-1]
    np.testing.assert_allclose(gaps, fb / (d - s) - fb / d, atol=1.01e-3)
    near = np.argmin(np.abs(mid - z))
    assert gaps[near] == pytest.approx(float(sensor.depth_step(z)), rel=0.15, abs=1.5e-3)
    assert float(sensor.depth_step(z)) == pytest.approx(z ** 2 * s / fb, rel=0.11)
    if z == 2.5:
        assert 0.022 < float(sensor.depth_step(2.5)) < 0.027  # "about 2.5 cm at 2.5 m"


def test_kinect_v1_holes_on_dark_and_shiny_surfaces_only():
    """Three panels side by side at 2 m (grey matte, black matte facing the camera, grey glossy),
    the side ones turned about 50 degrees: the matte grey one keeps its depth, the black and the
    glossy ones lose patches; Kinect1 loses neither."""
    def scene():
        mats = [Material((0.6, 0.6, 0.6)), Material((0.03, 0.03, 0.03)), Material((0.6, 0.6, 0.6), specular=0.8)]
        objs = [Plane((0.6, 1.2), material=m, pose=Transform(rotation_y(0.9 * (i - 1)), [0.75 * (i - 1), 0.0, 2.0]),
                      id=i) for i, m in enumerate(mats)]
        return Scene(objs, light=Light(direction=(0, 0, 1.0), intensity=0.5, ambient=0.4))

    kw = dict(width=160, height=120, cx=79.5, cy=59.5, fx=80.0, fy=80.0)
    for sensor, expect in ((KinectV1(**kw), True), (Kinect1(**kw), False)):
        depth, _, r = capture_depth(scene(), sensor, Transform.identity(), seed=5, with_color=False)
        lost = {}
        for i in range(3):
            m = (r.object_id == i)
            m &= cv2.erode(m.astype(np.uint8), np.ones((9, 9), np.uint8)).astype(bool)  # away from the edges
            lost[i] = float(np.mean(depth[m] == 0))
        assert lost[0] < 0.02, (sensor.name, lost)
        if expect:
            assert lost[1] > 0.3 and lost[2] > 0.2, lost
        else:
            assert lost[1] < 0.02 and lost[2] < 0.02, lost
    # the D435 and Kinect1 models have the material holes off
    assert D435().dark_hole_prob == 0 and Kinect1().shiny_hole_prob == 0


# --- scenes ----------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def chessboard_views():
    return [chessboard.generate(seed) for seed in (0, 1, 2)]


def test_chessboard_found_in_truth_order_within_half_pixel(chessboard_views):
    crit = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 50, 1e-4)
    for s in chessboard_views:
        assert s.truth["pattern"] == [9, 6] and s.truth["square_m"] == 0.025
        found = {}
        for img, key in ((s.left, "left_px"), (s.right, "right_px")):
            g = cv2.cvtColor(img, cv2.COLOR_RGB2GRAY)
            ok, c = cv2.findChessboardCorners(g, (9, 6))
            assert ok, f"{s.name} {key}: board not found"
            c = cv2.cornerSubPix(g, c, (5, 5), (-1, -1), crit).reshape(-1, 2)
            err = np.linalg.norm(c - np.asarray(s.truth[key]), axis=1)
            assert np.median(err) < 0.25 and err.max() < 0.5, (s.name, key, err.max())
            found[key] = c
        # rendered features obey the true epipolar geometry
        d = epipolar_distances(s.rig.fundamental_matrix(), undistort_px(s.rig.left, found["left_px"]),
                               undistort_px(s.rig.right, found["right_px"]))
        assert np.median(d) < 0.1, (s.name, np.median(d))
        # truth object points and pose reproduce the truth projections
        b2l = Transform.from_dict(s.truth["board2left"])
        lp, rp = s.rig.project(b2l.apply(np.asarray(s.truth["object_points_m"])))
        np.testing.assert_allclose(lp, s.truth["left_px"], atol=1e-9)


def test_cube_sticker_corners_land_on_sticker_borders():
    sample, rl, rr = rubiks_cube.generate(3, return_renders=True, supersample=1, noise_sigma=0.0)
    t = sample.truth
    assert t["faces"] == ["U", "F", "R"]
    pts = np.asarray(t["world_points_m"])
    assert pts.shape == (108, 3)
    # every corner is a sticker corner on the cube surface (cube frame centred, 57 mm)
    np.testing.assert_allclose(np.abs(pts).max(axis=1), 0.057 / 2 + 0.0003, atol=1e-12)
    cube_id = t["cube_id"]
    for rend, key in ((rl, "left_px"), (rr, "right_px")):
        uv = np.asarray(t[key])
        inside_checked = outside_checked = 0
        for k0 in range(0, len(uv), 4):
            f, s = t["face"][k0], t["sticker"][k0]
            sid = t["sticker_ids"][f][s]
            quad = uv[k0:k0 + 4].astype(np.float32).reshape(-1, 1, 2)
            u0, v0 = np.floor(uv[k0:k0 + 4].min(axis=0)).astype(int) - 3
            u1, v1 = np.ceil(uv[k0:k0 + 4].max(axis=0)).astype(int) + 3
            for v in range(v0, v1 + 1):
                for u in range(u0, u1 + 1):
                    # signed distance (px) of the pixel centre to the projected sticker outline
                    dist = cv2.pointPolygonTest(quad, (float(u), float(v)), True)
                    if dist > 0.3:
                        assert rend.object_id[v, u] == sid, (key, f, s, u, v, dist)
                        inside_checked += 1
                    elif dist < -0.3:
                        assert rend.object_id[v, u] != sid, (key, f, s, u, v, dist)
                        outside_checked += 1
            # each corner pixel neighbourhood (5 x 5) holds the sticker and the black body:
            # the corners are on sticker borders
            for u, v in uv[k0:k0 + 4]:
                iu, iv = int(round(u)), int(round(v))
                block = rend.object_id[iv - 2:iv + 3, iu - 2:iu + 3]
                assert sid in block and cube_id in block
        assert inside_checked > 108 * 20 / 4 and outside_checked > inside_checked / 2
    # the two images are a valid stereo pair of the cube
    d = epipolar_distances(sample.rig.fundamental_matrix(), undistort_px(sample.rig.left, np.asarray(t["left_px"])),
                           undistort_px(sample.rig.right, np.asarray(t["right_px"])))
    assert d.max() < 1e-6
    colours = [c for f in "UDFBRL" for c in t["sticker_colors"][f]]
    assert all(colours.count(c) == 9 for c in rubiks_cube.STICKER_COLORS)


def test_scene_generators_are_deterministic():
    rig = webcam_rig(width=160, height=120, f_px=175.0)
    a = chessboard.generate(4, rig=rig, distance_m=(1.2, 2.0))
    b = chessboard.generate(4, rig=rig, distance_m=(1.2, 2.0))
    np.testing.assert_array_equal(a.left, b.left)
    np.testing.assert_array_equal(a.right, b.right)
    assert a.truth == b.truth
    c = rubiks_cube.generate(1, rig=rig, supersample=1)
    d = rubiks_cube.generate(1, rig=rig, supersample=1)
    np.testing.assert_array_equal(c.left, d.left)
    assert c.truth == d.truth and c.truth != a.truth
    with pytest.raises(InputError):
        chessboard.generate(0, pattern=(8, 6))


@pytest.mark.parametrize("bad", [{"dark_hole_prob": 1.5}, {"shiny_hole_prob": -0.1}, {"dark_albedo": 2.0},
                                 {"hole_blob_px": 0.0}, {"shiny_specular": -1.0}])
def test_material_hole_settings_are_checked(bad):
    from pointloc.errors import InputError

    with pytest.raises(InputError, match="KinectV1"):
        KinectV1(**bad)
