"""Tests of chapter 6: the people-detection stages, detector, tracker and scoring."""
from __future__ import annotations

import numpy as np
import pytest

from pointloc.errors import DegenerateError, InputError
from pointloc.humans import (
    PeopleConfig,
    PeopleDetector,
    Plane,
    Tracker,
    cutoff,
    depth_to_points,
    euclidean_clusters,
    fit_floor,
    grid_clusters,
    head_subclusters,
    head_subclusters_bins,
    height_filter,
    voxel_grid,
)
from pointloc.humans import stages as S
from pointloc.humans.evaluate import score_frame, summarize
from pointloc.io import DepthIntrinsics, read_depth_png, read_point_cloud

D435 = DepthIntrinsics(383.0, 383.0, 319.5, 239.5, 640, 480, 0.001)

NONE = PeopleConfig().replace(classifier={"kind": "none"})  # every head sub-cluster a person


def _floor_depth(intr: DepthIntrinsics, cam_h: float = 1.3, tilt_deg: float = 10.0, far: float = 30.0):
    """Depth (H, W) of an infinite floor seen by a camera ``cam_h`` above it, tilted down."""
    h, w = intr.height, intr.width
    v, u = np.mgrid[0:h, 0:w].astype(float)
    rays = np.stack([(u - intr.cx) / intr.fx, (v - intr.cy) / intr.fy, np.ones_like(u)], -1)
    t = np.radians(tilt_deg)
    n = np.array([0.0, -np.cos(t), -np.sin(t)])  # up, in the camera frame
    denom = rays @ n
    with np.errstate(divide="ignore", invalid="ignore"):
        z = np.where(denom < -1e-6, -cam_h / denom, np.nan)
    z[z > far] = np.nan
    return z.astype(np.float32), np.r_[n, cam_h]


def _raycast_boxes(intr, plane, boxes):
    """Depth of the floor plus axis-aligned boxes in the floor frame (right, forward, up)."""
    z, coeffs = _floor_depth(intr, plane[0], plane[1])
    B = S.floor_basis(coeffs)
    h, w = intr.height, intr.width
    v, u = np.mgrid[0:h, 0:w].astype(float)
    rays = np.stack([(u - intr.cx) / intr.fx, (v - intr.cy) / intr.fy, np.ones_like(u)], -1).reshape(-1, 3)
    # camera centre in the floor frame: height d above the floor origin below it
    o = np.array([0.0, 0.0, coeffs[3]])
    dirs = rays @ B.T
    best = z.reshape(-1).astype(float).copy()
    best[~np.isfinite(best)] = np.inf
    for lo, hi in boxes:
        lo, hi = np.asarray(lo, float), np.asarray(hi, float)
        with np.errstate(divide="ignore", invalid="ignore"):
            t1 = (lo - o) / dirs
            t2 = (hi - o) / dirs
        tmin = np.nanmax(np.minimum(t1, t2), axis=1)
        tmax = np.nanmin(np.maximum(t1, t2), axis=1)
        hit = (tmax >= tmin) & (tmin > 0)
        best = np.where(hit & (tmin < best), tmin, best)  # ray parameter == camera z (ray z = 1)
    best[~np.isfinite(best)] = np.nan
    return best.reshape(h, w).astype(np.float32), coeffs


# ------------------------------------------------------------------------------------ stages
def test_depth_to_points_matches_pinhole_backprojection():
    rng = np.random.default_rng(0)
    intr = DepthIntrinsics(500.0, 480.0, 300.0, 200.0, 64, 48, 0.001)
    raw = rng.integers(0, 5000, (48, 64)).astype(np.uint16)
    pts = depth_to_points(raw, intr)
    v, u = np.nonzero(raw)
    z = raw[v, u] * 0.001
    expect = np.stack([(u - 300.0) * z / 500.0, (v - 200.0) * z / 480.0, z], 1)
    np.testing.assert_allclose(pts, expect, rtol=1e-6, atol=1e-6)
    cam = intr.to_camera()
    np.testing.assert_allclose(pts, cam.backproject(np.stack([u, v], 1).astype(float), z), atol=1e-5)
    org = depth_to_points(raw, intr, organized=True)
    assert org.shape == (48, 64, 3)
    centre = depth_to_points(raw, intr, principal_point="center")
    np.testing.assert_allclose(centre[:, 0], (u - 32.0) * z / 500.0, atol=1e-6)


def test_cutoff_and_height_filter():
    p = np.array([[0, 0, 1.0], [0, 0, 6.0], [0, 0, 6.01], [np.nan, 0, 1]], np.float32)
    assert len(cutoff(p)) == 2
    floor = Plane.from_coefficients([0, -1, 0, 1.0])  # camera 1 m above a level floor
    pts = np.array([[0, 1.0, 2], [0, 0.9, 2], [0, -0.5, 2], [0, -1.6, 2]], np.float32)
    kept = height_filter(pts, floor, 0.15, 2.5)
    np.testing.assert_allclose(kept[:, 1], [-0.5])
    assert floor.height(pts)[3] == pytest.approx(2.6)


def test_voxel_grid_is_centroid_per_voxel():
    rng = np.random.default_rng(1)
    p = (rng.random((5000, 3)) * [1.0, 0.5, 2.0] - [0.5, 0.2, 0.0]).astype(np.float32)
    cent, keys, counts = voxel_grid(p, 0.1, return_keys=True)
    idx = np.floor(p / 0.1).astype(int)
    groups: dict[tuple[int, ...], list[int]] = {}
    for i, k in enumerate(map(tuple, idx)):
        groups.setdefault(k, []).append(i)
    assert len(cent) == len(groups) == counts.size and counts.sum() == len(p)
    brute = np.array([p[groups[k]].mean(0) for k in sorted(groups)])
    np.testing.assert_allclose(cent, brute, atol=1e-5)
    # the raster shortcut and the image path give the same centroids
    np.testing.assert_allclose(voxel_grid(p, 0.1, raster_ordered=True), cent, atol=1e-5)


def test_voxel_grid_image_equals_points_path():
    rng = np.random.default_rng(2)
    intr = D435
    depth = (rng.random((480, 640)) * 5 + 0.5).astype(np.float32)
    depth[rng.random((480, 640)) < 0.2] = np.nan
    pts = depth_to_points(depth, intr)
    ku = np.broadcast_to(((np.arange(640) - 319.5) / 383.0).astype(np.float32)[None], (480, 640)).ravel().copy()
    kv = np.broadcast_to(((np.arange(480) - 239.5) / 383.0).astype(np.float32)[:, None], (480, 640)).ravel().copy()
    pix = np.flatnonzero(np.isfinite(depth.ravel()))
    c1, k1, n1, strides = S.voxel_grid_image(depth.ravel(), pix, ku, kv, 0.05)
    c2, k2, n2 = voxel_grid(pts, 0.05, return_keys=True)
    np.testing.assert_allclose(c1, c2, atol=2e-5)
    np.testing.assert_array_equal(n1, n2)
    # the two key packings order voxels the same way and give the same clusters
    np.testing.assert_array_equal(grid_clusters(k1, 1, 10**9, strides), grid_clusters(k2, 1, 10**9))


def test_floor_is_lowest_supported_plane_not_largest():
    rng = np.random.default_rng(3)
    floor = np.c_[rng.uniform(-1, 1, 800), np.full(800, 1.2), rng.uniform(1, 3, 800)]  # y down: 1.2 m below
    desk = np.c_[rng.uniform(-1.5, 1.5, 3000), np.full(3000, 0.45), rng.uniform(1, 4, 3000)]
    wall = np.c_[rng.uniform(-2, 2, 2000), rng.uniform(-1, 1.2, 2000), np.full(2000, 4.5)]
    pts = np.vstack([floor, desk, wall]) + rng.normal(0, 0.005, (5800, 3))
    pl = fit_floor(pts)
    assert pl.angle_deg < 2.0 and pl.d == pytest.approx(1.2, abs=0.02)
    assert fit_floor(pts, rule="largest").d == pytest.approx(0.45, abs=0.02)  # the report's choice
    with pytest.raises(DegenerateError, match="no floor"):
        fit_floor(wall)


def test_floor_angle_limit():
    rng = np.random.default_rng(4)
    steep = np.c_[rng.uniform(-1, 1, 2000), rng.uniform(0, 1, 2000), rng.uniform(1, 3, 2000)]
    steep[:, 1] = 0.5 + 0.8 * steep[:, 2]  # a slope of 38.7 deg from horizontal
    with pytest.raises(DegenerateError):
        fit_floor(steep)
    assert fit_floor(steep, max_angle_deg=45).angle_deg == pytest.approx(np.degrees(np.arctan(0.8)), abs=1.0)


def test_grid_clustering_brackets_euclidean_clustering():
    """26-connected 5 cm cells join every pair closer than 5 cm (so the grid partition is never
    finer than exact clustering at 5 cm) and only pairs closer than 2 sqrt(3) x 5 cm (so it is
    never coarser than exact clustering at that tolerance)."""
    rng = np.random.default_rng(5)
    blobs = [rng.normal(c, 0.03, (150, 3)) for c in ([0, 0, 2], [0.25, 0, 2], [1, 0, 3], [1.2, 0.1, 3.1])]
    p = np.vstack(blobs + [rng.uniform(-1, 2, (200, 3)) + [0, 0, 2]])
    g = euclidean_clusters(p, 0.05, 1, 10**9, method="grid")
    e_lo = euclidean_clusters(p, 0.05, 1, 10**9, method="exact")
    e_hi = euclidean_clusters(p, 2 * np.sqrt(3) * 0.05, 1, 10**9, method="exact")

    def refines(a, b):  # every cluster of a lies inside one cluster of b
        return all(len(set(b[a == k])) == 1 for k in np.unique(a))

    assert refines(e_lo, g) and refines(g, e_hi)


def _person(x, forward, height, n=1500, seed=0):
    """A crude standing person in the floor frame (right, forward, up): body + head."""
    rng = np.random.default_rng(seed)
    body = np.c_[rng.uniform(-0.2, 0.2, n), rng.uniform(-0.05, 0.05, n), rng.uniform(0.2, height - 0.25, n)]
    a = rng.uniform(0, 2 * np.pi, n // 4)
    head = np.c_[0.09 * np.cos(a), 0.09 * np.sin(a) * 0.5, rng.uniform(height - 0.25, height, n // 4)]
    head[:, 0] *= np.sqrt(np.clip(1 - ((head[:, 2] - (height - 0.12)) / 0.12) ** 2, 0.05, 1))
    return np.vstack([body, head]) + [x, forward, 0]


def test_head_subclusters_split_touching_people():
    floor = Plane.from_coefficients([0, -1, 0, 1.3])
    B = S.floor_basis(floor)
    local = np.vstack([_person(-0.25, 3.0, 1.80, seed=1), _person(0.25, 3.0, 1.65, seed=2)])
    cam = (local - [0, 0, 1.3]) @ B  # floor frame -> camera frame
    labels, heads = head_subclusters(cam, floor)
    assert len(heads) == 2
    hh = np.sort(floor.height(heads))
    np.testing.assert_allclose(hh, [1.65, 1.80], atol=0.02)
    right = (cam @ B.T)[:, 0]
    for k in range(2):
        side = np.sign(np.median(right[labels == k]))
        assert np.mean(np.sign(right[labels == k]) == side) > 0.95
    lb, hb = head_subclusters_bins(cam, floor)
    assert len(hb) == 2



def test_head_window_finds_the_nearer_head_of_a_touching_pair():
    """A taller person 40 cm behind a nearer one: depth noise smears the far head toward the
    camera, up to 15 cm from the near head. With the report's 15 cm head window the near head
    is not a local maximum (one head for two people); the grid chain's 10 cm window
    (``Params.head_peak_m``) finds both, still 30 cm apart."""
    rng = np.random.default_rng(3)

    def disc(cx, top, n=60):
        a, r = rng.uniform(0, 2 * np.pi, n), 0.09 * np.sqrt(rng.uniform(0, 1, n))
        uv = np.c_[cx + r * np.cos(a), r * np.sin(a)]
        return uv, top - 0.4 * r**2 / 0.09  # a rounded top

    near_uv, near_h = disc(0.0, 1.72)
    far_uv, far_h = disc(0.40, 1.92)
    smear_uv = np.c_[np.linspace(0.15, 0.30, 8), np.zeros(8)]  # the far head's noisy voxels
    smear_h = np.linspace(1.80, 1.88, 8)
    body_uv = np.c_[rng.uniform(-0.2, 0.6, 300), rng.uniform(-0.1, 0.1, 300)]
    body_h = rng.uniform(0.2, 1.45, 300)
    uv = np.vstack([near_uv, far_uv, smear_uv, body_uv])
    h = np.r_[near_h, far_h, smear_h, body_h]
    _, heads_report = S.head_split(uv, h)
    assert len(heads_report) == 1 and h[heads_report[0]] == pytest.approx(1.92, abs=0.01)
    labels, heads = S.head_split(uv, h, peak_m=S.REPORT_PARAMS.head_peak_m)
    assert len(heads) == 2
    np.testing.assert_allclose(np.sort(h[heads]), [1.72, 1.92], atol=0.01)
    assert np.hypot(*(uv[heads[0]] - uv[heads[1]])) >= 0.3
    # the near head's points go to the near head
    assert np.all(labels[: len(near_h)] == int(np.argmin(h[heads])))
    # the grid chain's batched split gives the same heads
    lab_g, heads_g, grp = S.head_split_groups(uv, h, np.array([0]), peak_m=S.REPORT_PARAMS.head_peak_m)
    np.testing.assert_array_equal(heads_g, heads)
    np.testing.assert_array_equal(lab_g, labels)


def test_occlusion_fractions_see_a_box_in_front_of_the_legs():
    """Context measures on a synthetic frame: a wall 3 m away behind a candidate standing at
    3 m (every sample on the candidate's depth), then a box 2 m away hiding everything below
    0.7 m; and the nearest neighbour on the floor."""
    from pointloc.humans.groups import CONTEXT_KEYS, context_features, neighbour_measures

    cam_h, z0 = 1.3, 3.0
    floor = Plane.from_coefficients([0.0, -1.0, 0.0, cam_h])
    intr = (D435.fx, D435.fy, D435.cx, D435.cy)
    head = np.array([0.0, cam_h - 1.7, z0])
    base = np.array([0.0, cam_h, z0])
    v = np.arange(D435.height, dtype=float)[:, None]
    height = cam_h - (v - D435.cy) * z0 / D435.fy  # height of a pixel's point at 3 m
    open_ = np.full((D435.height, D435.width), z0, np.float32)
    boxed = np.where(height < 0.7, np.float32(2.0), open_).astype(np.float32)
    sz = [0.03]
    a = context_features(open_, intr, floor, [head], [base], sz)[0]
    b = context_features(boxed, intr, floor, [head], [base], sz)[0]
    assert set(a) == set(CONTEXT_KEYS)
    assert a["o_front"] == 0.0 and a["o_on"] == 1.0
    assert b["o_front_low"] == 1.0 and b["o_on_low"] == 0.0
    assert b["o_front_mid"] == 0.0 and b["o_on_mid"] == 1.0 and b["o_on_up"] == 1.0
    assert 0.3 < b["o_front"] < 0.5  # 0.65 m of 1.65 m sampled
    # no depth at all: nothing in front, nothing on
    c = context_features(np.full_like(open_, np.nan), intr, floor, [head], [base], sz)[0]
    assert c["o_front"] == 0.0 and c["o_on"] == 0.0
    # neighbours: the nearest other head 0.45 m to the side, 10 cm shorter, 0.8 m farther
    heads = np.array([head, head + [0.45, 0.1, 0.0], head + [3.0, 0.0, 0.8]])
    nb = neighbour_measures(floor, heads)
    assert nb[0, 0] == pytest.approx(0.45) and nb[0, 1] == pytest.approx(-0.1)
    assert nb[0, 3] == 1 and nb[2, 3] == 0
    assert neighbour_measures(floor, heads[:1])[0, 0] == 3.0  # alone

# ------------------------------------------------------------------------------------ detector
def test_detector_on_box_scene_fast_path_equals_full_chain():
    """Boxes of person size and a low box: the cached-floor path gives exactly the full chain's
    voxels, clusters and candidates."""
    boxes = [([-0.8, 2.8, 0.0], [-0.35, 3.1, 1.75]), ([0.5, 4.0, 0.0], [0.9, 4.3, 0.6])]
    depth, coeffs = _raycast_boxes(D435, (1.3, 10.0), boxes)
    det = PeopleDetector(D435, NONE.replace(method="report"), debug=True)
    r1 = det.detect(depth)
    assert r1.status == "ok" and r1.floor_refit
    np.testing.assert_allclose(r1.floor.coefficients, coeffs, atol=3e-3)
    r2 = det.detect(depth)
    assert not r2.floor_refit
    v1 = r1.stage_data["voxels"][r1.stage_data["kept"]]
    v2 = r2.stage_data["voxels"][r2.stage_data["kept"]]
    np.testing.assert_allclose(v1, v2, atol=1e-6)
    assert r1.clusters == r2.clusters == 2  # the low box is a cluster too, but has no head
    assert [p.points for p in r1.people] == [p.points for p in r2.people]
    # the tall box's flat top gives "heads" at its height; the report's chain calls them people
    assert r2.count >= 1 and all(p.height_m == pytest.approx(1.75, abs=0.03) for p in r2.people)
    assert set(r2.timing_ms) >= {"cutoff", "convert", "voxel", "floor", "height", "cluster", "subcluster",
                                 "classify", "total"}


def test_grid_chain_matches_report_chain_and_drops_walls():
    """Our floor-grid chain finds the report's 3D chain's candidates on a box scene (its voxels
    are aligned with the floor, not the camera, so counts differ a little), and drops a wall reaching above any head before clustering (the report's chain keeps it as
    a cluster, and its top edge gives "heads")."""
    boxes = [([-0.8, 2.8, 0.0], [-0.35, 3.1, 1.75]), ([0.5, 4.0, 0.0], [0.9, 4.3, 0.6])]
    depth, coeffs = _raycast_boxes(D435, (1.3, 10.0), boxes)
    rep = PeopleDetector(D435, NONE.replace(method="report"))
    # the same candidates as the report's chain when both see the same pixels and report the
    # centroid's foot: the grid chain's depth-step mask, surface offset and column bridge off
    # here (the report has none of them)
    plain = NONE.replace(cutoff={"edge_ratio": 0.0}, grid={"surface_offset_m": 0.0, "bridge_voxels": 0})
    grid = PeopleDetector(D435, plain, debug=True)
    rep.detect(depth)
    grid.detect(depth)
    a, b = rep.detect(depth), grid.detect(depth)
    # the surface offset moves each floor position 6.4 cm farther along the floor, nothing else
    moved = PeopleDetector(D435, NONE.replace(cutoff={"edge_ratio": 0.0}, grid={"bridge_voxels": 0}))
    moved.detect(depth)
    c = moved.detect(depth)
    assert [p.points for p in c.people] == [p.points for p in b.people]
    for p, q in zip(b.people, c.people):
        foot = -grid.floor.d * grid.floor.normal  # the camera's foot on the floor
        r0, r1 = p.floor_position_m - foot, q.floor_position_m - foot
        assert np.linalg.norm(r1) - np.linalg.norm(r0) == pytest.approx(0.064, abs=1e-9)
        np.testing.assert_allclose(np.cross(r0, r1), 0.0, atol=1e-9)  # along the same line
        assert abs(float(q.floor_position_m @ grid.floor.normal) + grid.floor.d) < 1e-9  # still on the floor
    assert a.clusters == b.clusters == 2
    assert a.count == b.count >= 1
    for p, q in zip(sorted(a.people, key=lambda p: p.points), sorted(b.people, key=lambda p: p.points)):
        assert abs(p.points - q.points) <= 0.15 * p.points
        np.testing.assert_allclose(p.floor_position_m, q.floor_position_m, atol=0.03)
        assert p.height_m == pytest.approx(q.height_m, abs=0.03)
    # a 2.6 m wall 1.5 m to the right (from 2 to 5 m ahead), 20 cm from a person-sized box
    wall = [([-0.8, 2.8, 0.0], [-0.35, 3.1, 1.75]), ([1.5, 2.0, 0.0], [1.6, 5.0, 2.6]),
            ([1.1, 3.0, 0.0], [1.3, 3.3, 1.7])]
    depth, _ = _raycast_boxes(D435, (1.3, 10.0), wall)
    rep = PeopleDetector(D435, NONE.replace(method="report"))
    grid = PeopleDetector(D435, plain, debug=True)
    ra = [rep.detect(depth) for _ in range(2)][-1]
    rb = [grid.detect(depth) for _ in range(2)][-1]
    wc = rb.stage_data["wall_cells"]
    i, j = np.nonzero(wc)
    x = rb.stage_data["x0"] + (i + 0.5) * 0.05
    y = rb.stage_data["y0"] + (j + 0.5) * 0.05
    assert wc.sum() >= 40  # the wall's visible face, 2 m long or more
    assert np.all((x > 1.4) & (x < 1.7)) and np.all((y > 1.9) & (y < 5.1))
    # the box beside the wall and the other box are still found, as by the report's chain
    assert ra.count == rb.count == 3
    for p, q in zip(sorted(ra.people, key=lambda p: p.position_m[0]), sorted(rb.people, key=lambda p: p.position_m[0])):
        np.testing.assert_allclose(p.floor_position_m, q.floor_position_m, atol=0.04)


def test_box_is_not_a_person_with_shape_checks():
    boxes = [([-0.8, 2.8, 0.0], [-0.35, 3.1, 1.75])]
    depth, _ = _raycast_boxes(D435, (1.3, 10.0), boxes)
    for clf in ("model", "rules"):
        r = PeopleDetector(D435, NONE.replace(classifier={"kind": clf})).detect(depth)
        assert r.count == 0 and len(r.rejected) >= 1


def test_floor_refit_when_camera_moves():
    d1, c1 = _floor_depth(D435, 1.3, 10.0)
    d2, c2 = _floor_depth(D435, 1.1, 16.0)
    det = PeopleDetector(D435)
    assert det.detect(d1).floor_refit
    assert not det.detect(d1).floor_refit
    r = det.detect(d2)
    assert r.floor_refit
    np.testing.assert_allclose(r.floor.coefficients, c2, atol=5e-3)
    fixed = PeopleDetector(D435, floor=c1)
    assert not fixed.detect(d2).floor_refit  # a given floor is never re-fitted


def test_bad_input_gives_clear_messages_or_status():
    det = PeopleDetector(D435)
    with pytest.raises(InputError, match="non-empty"):
        det.detect(np.zeros((0, 0), np.float32))
    with pytest.raises(InputError, match="dtype"):
        det.detect(np.zeros((480, 640), np.int32))
    with pytest.raises(InputError, match="depth_scale"):
        PeopleDetector((383, 383, 319.5, 239.5)).detect(np.zeros((480, 640), np.uint16))
    with pytest.raises(InputError, match="intrinsics are for"):
        det.detect(np.ones((240, 320), np.float32))
    with pytest.raises(InputError, match="principal point"):
        PeopleDetector((383, 383, 900.0, 239.5)).detect(np.ones((480, 640), np.float32))
    with pytest.raises(InputError, match="intrinsics"):
        PeopleDetector((383, -1, 319.5, 239.5))
    zero = det.detect(np.zeros((480, 640), np.uint16))
    assert zero.status == "no-data" and "cut-off" in zero.message and zero.count == 0
    nan = det.detect(np.full((480, 640), np.nan, np.float32))
    assert nan.status == "no-data"
    wall = np.full((480, 640), 3.0, np.float32)  # a wall filling the view: no floor
    r = det.detect(wall)
    assert r.status == "no-floor" and "no floor" in r.message
    assert r.to_dict("x", 0)["status"] == "no-floor"
    partial = _floor_depth(D435)[0]
    partial[::3] = np.nan
    assert det.detect(partial).status == "ok"


# ------------------------------------------------------------------------------------ real data
def test_office1_no_people_and_floor_not_largest_plane(shared_data):
    pc = read_point_cloud(shared_data / "depth-no-people" / "office1.pcd")
    pts = cutoff(pc.points)
    vox = voxel_grid(pts)
    planes = S.floor_planes(vox)
    floor = fit_floor(vox)
    assert floor.below_fraction < 0.01 and floor.angle_deg < 10
    assert floor.d == pytest.approx(1.37, abs=0.05)  # Kinect about 1.37 m above the floor
    assert any(p.below_fraction > 0.3 for p in planes)  # slanted planes through walls and desk exist
    r = PeopleDetector().detect_points(pc.points)
    assert r.status == "ok" and r.count == 0


def test_laptop_on_carpet_and_tum_no_people(shared_data):
    pc = read_point_cloud(shared_data / "depth-no-people" / "laptop_on_carpet.pcd")
    r = PeopleDetector().detect_points(pc.points)
    assert r.count == 0 and r.status == "no-floor"  # the carpet is tilted 46 deg from horizontal
    r = PeopleDetector(config=PeopleConfig().replace(floor={"max_angle_deg": 50})).detect_points(pc.points)
    assert r.status == "ok" and r.count == 0 and r.floor.angle_deg == pytest.approx(46, abs=3)
    z = read_depth_png(shared_data / "depth-no-people" / "TUM_depth.png", 1 / 5000)
    for intr in ((525.0, 525.0, 319.5, 239.5), (517.3, 516.5, 318.6, 255.3)):
        r = PeopleDetector(intr).detect(z)
        assert r.status == "ok" and r.count == 0


# ------------------------------------------------------------------------------------ tracker
def test_tracker_keeps_ids_of_walking_people():
    from pointloc.humans import Person

    floor = Plane.from_coefficients([0, -1, 0, 1.3])
    tr = Tracker()
    ids = []
    for f in range(40):
        t = f / 30.0
        pos = [(-1.0 + 1.2 * t, 3.0), (1.0 - 1.2 * t, 3.6), (0.0, 5.0 - 0.8 * t)]
        if f >= 20:
            pos.append((2.0, 2.0))  # a newcomer
        people = [Person(np.r_[x, 1.3, z], np.r_[x, 1.3, z], np.r_[x, -0.4, z], 1.7, 500) for x, z in pos]
        people = people[::-1] if f % 2 else people  # detection order must not matter
        tr.update(people, floor)
        ids.append({(round(p.floor_position_m[0], 3), round(p.floor_position_m[2], 3)): p.id for p in people})
    first = ids[0]
    assert sorted(first.values()) == [1, 2, 3]
    by_track = {}
    for f, m in enumerate(ids):
        for (x, z), i in m.items():
            by_track.setdefault(i, []).append((f, x, z))
    assert sorted(by_track) == [1, 2, 3, 4] and len(by_track[4]) == 20
    for i in (1, 2, 3):
        assert len(by_track[i]) == 40  # never lost, never swapped (positions move smoothly)
        xs = np.array([x for _, x, _ in by_track[i]])
        assert np.all(np.abs(np.diff(xs)) < 0.05)


def test_score_frame_counts():
    from pointloc.humans import Person

    truth = {
        "floor": [0, -1, 0, 1.3],
        "people": [
            {"floor_position_m": [0, 1.3, 2], "head_visible": True, "visible_fraction": 0.9},
            {"floor_position_m": [1, 1.3, 4], "head_visible": True, "visible_fraction": 0.9},
            {"floor_position_m": [0, 1.3, 9], "head_visible": True, "visible_fraction": 0.9},  # beyond 6 m
        ],
        "distractors": [{"label": "pillar", "floor_position_m": [-1, 1.3, 3]}],
    }
    P = lambda x, z: Person(np.r_[x, 0, z], np.r_[x, 1.3, z], np.r_[x, -0.4, z], 1.7, 100)
    s = score_frame([P(0.1, 2.0), P(-1.0, 3.1), P(0, 9.1)], truth)
    assert (s.tp, s.fp, s.fn, s.expected, s.distractor_hits, s.count_ok) == (1, 1, 1, 2, 1, False)
    s2 = score_frame([P(0.0, 2.0), P(1.0, 4.0)], truth)
    assert s2.count_ok and s2.tp == 2
    summ = summarize([s, s2])
    assert summ["precision"] == pytest.approx(3 / 4) and summ["recall"] == pytest.approx(3 / 4)
    assert summ["count_exact"] == 0.5 and summ["distractor_frames"] == 0.5


def test_depth_edges_mask_the_mixed_pixels_of_a_step_and_nothing_on_flat_surfaces():
    # a board at 2 m in front of a wall at 3.5 m; the sensor smears the step over 3 columns
    # of in-between depths (the "flying pixels" that join a person to what stands behind)
    rng = np.random.default_rng(2)
    z = np.full((60, 80), 3.5, np.float32)
    z[:, :40] = 2.0
    z[:, 40:43] = [2.4, 2.8, 3.2]
    z *= (1 + rng.normal(0, 0.005, z.shape)).astype(np.float32)  # 0.5 % noise: flat stays flat
    z[5, 5] = np.nan  # unknown pixels stay unknown and do not count
    edge = S.depth_edges(z, 0.06)
    cols = np.flatnonzero(edge.any(axis=0))
    assert set(cols) == {39, 40, 41, 42, 43}  # the last board column, the smear, the first wall one
    assert edge[:, 39:44].all()
    m = S.mask_depth_edges(z, 0.06)
    assert np.isnan(m[:, 39:44]).all() and np.isnan(m[5, 5])
    keep = np.ones_like(edge)
    keep[:, 39:44] = False
    keep[5, 5] = False
    np.testing.assert_array_equal(m[keep], z[keep])
    # off (ratio large): nothing masked
    assert not S.depth_edges(z, 10.0).any()
    with pytest.raises(InputError):
        S.depth_edges(np.zeros(5, np.float32), 0.06)
