"""Each numba kernel of chapter 6 against its numpy reference
(:data:`pointloc.humans.reference.REFERENCES`), with tolerances: the kernels sum and multiply in
their own order, so only integer outputs (labels, indices, masks) are compared exactly.
"""
from __future__ import annotations

import numpy as np
import pytest

from pointloc import studio
from pointloc.humans import PeopleDetector
from pointloc.humans import kernels as K
from pointloc.humans import stages as S
from pointloc.humans.boost import feature_matrix, feature_vector
from pointloc.humans.groups import occlusion_fractions
from pointloc.humans.classify import FrameView, support
from pointloc.humans.shape import SCORE_CHECKS, SCORE_STEPS, ShapeConfig, _extent, shape_score, shape_score_matrix
from test_grid_chain_stages import random_head_groups


@pytest.mark.parametrize("peak_m", [None, 0.10, 0.25])
def test_head_split_kernel_equals_numpy_and_per_group_split(peak_m):
    rng = np.random.default_rng(5)
    for _ in range(40):
        uv, h, starts, sizes = random_head_groups(rng)
        args = (1.3, 2.3, 0.3, 0.35, 0.05)
        a = S.head_split_groups(uv, h, starts, *args, peak_m=peak_m, backend="numba")
        b = S.head_split_groups(uv, h, starts, *args, peak_m=peak_m, backend="numpy")
        for x, y in zip(a, b):
            np.testing.assert_array_equal(x, y)
        labels, heads, group = a
        for g, s in enumerate(starts):
            lab_ref, heads_ref = S.head_split(uv[s:s + sizes[g]], h[s:s + sizes[g]], *args, peak_m=peak_m)
            np.testing.assert_array_equal(labels[s:s + sizes[g]], lab_ref)
            np.testing.assert_array_equal(heads[group == g] - s, heads_ref)


def test_occlusion_kernel_equals_numpy():
    rng = np.random.default_rng(9)
    floor = S.Plane(np.array([0.0, -0.99, -0.141067, 1.25]) / np.linalg.norm([0.0, -0.99, -0.141067]))
    up = floor.normal
    for _ in range(20):
        depth = rng.uniform(0.8, 6.0, (120, 160)).astype(np.float32)
        depth[rng.random((120, 160)) < 0.2] = np.nan
        depth[30:100, 50:90] = np.float32(rng.uniform(1.0, 3.0))
        k = int(rng.integers(1, 12))
        bases = np.c_[rng.uniform(-3, 3, k), np.zeros(k), rng.uniform(-0.5, 6.0, k)]
        bases = bases - (bases @ up + floor.d)[:, None] * up  # on the floor
        heads = bases + rng.uniform(0.0, 2.2, k)[:, None] * up
        sz = rng.uniform(0.0, 0.05, k)
        intr = (110.0, 110.0, 79.5, 59.5)
        a = occlusion_fractions(depth, intr, floor, heads, bases, sz, backend="numba")
        b = occlusion_fractions(depth, intr, floor, heads, bases, sz, backend="numpy")
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-9)


def test_torso_depth_and_rank_value_equal_numpy_order_statistics():
    rng = np.random.default_rng(4)
    for _ in range(200):
        n = int(rng.integers(1, 500))
        vals = rng.normal(0, 0.2, n)
        if rng.random() < 0.3:
            vals = np.round(vals, 2)
        for k in {0, n - 1, n // 2, int(rng.integers(0, n))}:
            assert K._rank_value(vals, n, k) == np.sort(vals)[k]
    for _ in range(50):
        G = int(rng.integers(1, 8))
        cnt = rng.integers(1, 300, G)
        starts = np.r_[0, np.cumsum(cnt)[:-1]].astype(np.int64)
        top = rng.uniform(1.0, 2.0, G)
        h = np.concatenate([rng.uniform(0, t, c) for t, c in zip(top, cnt)])
        along = rng.normal(0, 0.2, h.size)
        got = K.torso_depth(h, along, starts, cnt.astype(np.int64), top, ShapeConfig().bands())
        for q in range(G):
            hh, al = h[starts[q]:starts[q] + cnt[q]], along[starts[q]:starts[q] + cnt[q]]
            torso = (hh >= 0.45 * top[q]) & (hh <= 0.8 * top[q])
            if torso.sum() < 5:
                torso = np.ones(len(hh), bool)
            assert got[q] == pytest.approx(_extent(al[torso]), abs=1e-12)


def test_centroid_kernels_equal_numpy_reductions():
    rng = np.random.default_rng(6)
    for _ in range(50):
        G = int(rng.integers(1, 10))
        cnt = rng.integers(1, 600, G).astype(np.int64)
        starts = np.r_[0, np.cumsum(cnt)[:-1]].astype(np.int64)
        P = (rng.normal(size=(int(cnt.sum()), 3)) * [0.3, 0.8, 2.0] + [0.0, 0.0, 4.0]).astype(np.float32)
        C = K.centroids32(P, starts, cnt)
        for q in range(G):
            p = P[starts[q]:starts[q] + cnt[q]]
            np.testing.assert_allclose(C[q], p.astype(np.float64).mean(axis=0), rtol=0, atol=1e-6)


@pytest.mark.filterwarnings("ignore:overflow encountered in exp:RuntimeWarning")
def test_shape_score_matrix_equals_shape_score():
    rng = np.random.default_rng(2)
    keys = ("width_m", "depth_m", "head_ratio", "head_width_m", "coverage", "spread_m", "fill", "head_points",
            "head_offset_m", "points", "range_m", "support")
    lim = ShapeConfig()
    feats = []
    for _ in range(300):
        f = {k: float(rng.uniform(0.0, 3.0)) for k in keys}
        f["points"] = float(rng.integers(0, 200))
        f["head_points"] = float(rng.integers(0, 20))
        f["support"] = float(rng.integers(0, 2))
        if rng.random() < 0.05:
            f["width_m"] = 1e4  # overflow in the exponentials
        feats.append(f)
    M = np.array([[f[k] for k in keys] for f in feats])
    checks, conf = shape_score_matrix(M, {k: i for i, k in enumerate(keys)}, lim)
    assert [k for k, _ in SCORE_STEPS if k not in keys] == []
    for f, row, c in zip(feats, checks, conf):
        c0, ch0 = shape_score(f, lim)
        np.testing.assert_allclose(row, [ch0[k] for k in SCORE_CHECKS], rtol=0, atol=1e-9)
        assert c == pytest.approx(c0, abs=1e-9)


def test_feature_matrix_equals_feature_vectors():
    rng = np.random.default_rng(3)
    inputs = [f"k{i}" for i in range(12)]
    feats = []
    for _ in range(40):
        f = {k: float(rng.normal()) for k in inputs}
        if rng.random() < 0.3:
            del f[str(rng.choice(inputs))]
        if rng.random() < 0.3:
            f[str(rng.choice(inputs))] = float(rng.choice([np.nan, np.inf, -np.inf]))
        feats.append(f)
    X = feature_matrix(feats, inputs)
    np.testing.assert_array_equal(X, np.array([feature_vector(f, inputs) for f in feats]))
    assert feature_matrix([], inputs).shape == (0, len(inputs))


def test_support_kernel_equals_reference():
    fr = studio.generate("people", 7105)
    det = PeopleDetector(fr.intrinsics)
    det.detect(fr.depth)
    grabbed: list = []
    orig = det._classify

    def grab(cands, color):
        grabbed.extend(p for p, _ in cands if len(p))
        return orig(cands, color)

    det._classify = grab
    det.detect(fr.depth)
    assert len(grabbed) >= 3
    fv = FrameView(fr.depth, det._pixel_intrinsics(), det.floor, 0.05, ShapeConfig())
    P = np.concatenate(grabbed).astype(np.float32)
    cnt = np.array([len(p) for p in grabbed], np.int64)
    starts = np.r_[0, np.cumsum(cnt)[:-1]].astype(np.int64)
    lim = fv.limits
    got = K.support_checks(P, starts, cnt, np.arange(len(grabbed), dtype=np.int64), fr.depth, *fv.intrinsics,
                           lim.occluder_gap_m, lim.support_strip_m)
    # every candidate checked as if it did not reach the floor
    ref = [support(p, 1.0, fv) for p in grabbed]
    assert got.tolist() == pytest.approx(ref, abs=1e-6)
    assert 0.0 in ref or 1.0 in ref


def test_neighbour_kernel_equals_numpy():
    from pointloc.humans.groups import neighbour_measures

    rng = np.random.default_rng(12)
    floor = S.Plane(np.array([0.0, -0.99, -0.141067, 1.25]) / np.linalg.norm([0.0, -0.99, -0.141067]))
    for k in (0, 1, 2, 3, 7, 15):
        for _ in range(10):
            heads = np.c_[rng.uniform(-4, 4, k), rng.uniform(-1.5, 1.0, k), rng.uniform(0.5, 9.0, k)]
            if k > 2 and rng.random() < 0.3:
                heads[1] = heads[0]  # two heads at one place: equal distances
            np.testing.assert_allclose(neighbour_measures(floor, heads, backend="numba"),
                                       neighbour_measures(floor, heads, backend="numpy"), rtol=0, atol=1e-9)


def test_depth_edge_kernel_equals_numpy_and_a_3x3_filter():
    from scipy import ndimage as ndi

    rng = np.random.default_rng(13)
    frames = [studio.generate("people", 31).depth.astype(np.float32)]
    for shape in ((1, 1), (1, 7), (6, 1), (2, 3), (37, 53)):
        z = rng.uniform(0.5, 6.0, shape).astype(np.float32)
        for bad, p in ((np.nan, 0.1), (0.0, 0.05), (np.inf, 0.03), (-1.0, 0.03)):
            z[rng.random(shape) < p] = bad
        frames.append(z)
    for z in frames:
        got = np.empty_like(z)
        K.mask_depth_edges(z, 0.06, got)
        ref = S.mask_depth_edges(z, 0.06)
        # the same pixels masked (a pixel exactly on the 6 % edge may go either way between two
        # code paths), every other value copied as it was
        same = np.isnan(got) == np.isnan(ref)
        assert same.mean() > 0.9999
        keep = same & ~np.isnan(ref)
        np.testing.assert_array_equal(got[keep], ref[keep])
        # the reference: a 3x3 max / min of the valid depths
        valid = (z > 0) & np.isfinite(z)
        hi = ndi.maximum_filter(np.where(valid, z, -np.inf), 3, mode="nearest")
        lo = ndi.minimum_filter(np.where(valid, z, np.inf), 3, mode="nearest")
        with np.errstate(invalid="ignore"):
            edge = valid & ((hi - lo).astype(np.float32) > np.float32(0.06) * z)
        np.testing.assert_array_equal(S.depth_edges(z, 0.06), edge)
        np.testing.assert_array_equal(np.isnan(ref) & ~np.isnan(z), edge)
        keep = ~edge
        np.testing.assert_array_equal(ref[keep], z[keep])  # everything else copied, NaN, 0, inf too


def test_detector_edge_stage_same_with_and_without_kernels():
    s = studio.generate("people", 32)
    runs = []
    for kern in (True, False):
        d = PeopleDetector(s.intrinsics, backend="numba" if kern else "numpy")
        d.detect(s.depth)
        r = d.detect(s.depth)
        assert "edges" in r.timing_ms
        runs.append(r)
    a, b = runs
    assert len(a.people) == len(b.people) and len(a.rejected) == len(b.rejected)
    for p, q in zip(a.people + a.rejected, b.people + b.rejected):
        np.testing.assert_allclose(p.floor_position_m, q.floor_position_m, rtol=0, atol=1e-3)
        assert p.points == q.points and p.confidence == pytest.approx(q.confidence, abs=1e-6)


@pytest.mark.parametrize("seed", [0, 1])
def test_plane_inlier_count_kernel_equals_numpy_and_floor_planes_agree(seed):
    """The RANSAC hypotheses' inlier counts by the kernel equal numpy's (points kept 1e-6 m away
    from the threshold, where the two summation orders could differ), and ``floor_planes`` finds
    the same planes on both backends, within 1e-6."""
    rng = np.random.default_rng(seed)
    floor = np.c_[rng.uniform(-3, 3, 4000), 1.3 + rng.normal(0, 0.01, 4000), rng.uniform(1, 6, 4000)]
    table = np.c_[rng.uniform(-1, 0, 1500), 0.6 + rng.normal(0, 0.005, 1500), rng.uniform(2, 3, 1500)]
    clutter = rng.uniform([-3, -1, 1], [3, 1.3, 6], (2000, 3))
    pts = np.vstack([floor, table, clutter])
    n = rng.normal(size=(300, 3))
    n[:, 1] = -np.abs(n[:, 1]) - 2.0
    n /= np.linalg.norm(n, axis=1)[:, None]
    d = rng.uniform(0.5, 1.5, 300)
    dist = np.abs(pts @ n.T + d)
    thr = 0.03
    near = np.abs(dist - thr) < 1e-6
    ref = ((dist < thr) & ~near).sum(axis=0)
    got = K.plane_inlier_counts(pts, n, d, thr)
    assert np.all(np.abs(got - ref) <= near.sum(axis=0))
    assert (got != ref).sum() <= near.any(axis=0).sum()
    a = S.floor_planes(pts, seed=seed, backend="numba")
    b = S.floor_planes(pts, seed=seed, backend="numpy")
    assert len(a) == len(b) >= 2
    for pa, pb in zip(a, b):
        assert pa.inliers == pb.inliers
        assert np.allclose(pa.coefficients, pb.coefficients, atol=1e-6)


def test_band_scatter_kernel_equals_numpy():
    """Centroid and scatter of the points within a band of a plane: kernel and numpy agree
    (relative 1e-9), and the refit plane is the same within 1e-9."""
    rng = np.random.default_rng(3)
    pts = np.c_[rng.uniform(-3, 3, 5000), 1.2 + rng.normal(0, 0.02, 5000), rng.uniform(1, 6, 5000)]
    coeffs = np.array([0.0, -1.0, 0.0, 1.2])
    n, c, sc = K.band_scatter(pts, coeffs, 0.03)
    sel = pts[np.abs(pts @ coeffs[:3] + coeffs[3]) < 0.03]
    assert n == len(sel) > 1000
    assert np.allclose(c, sel.mean(axis=0), rtol=1e-9, atol=1e-12)
    q = sel - sel.mean(axis=0)
    assert np.allclose(sc, q.T @ q, rtol=1e-9, atol=1e-9)
    a = S._band_refit(pts, coeffs, 0.03, "numba")
    b = S._band_refit(pts, coeffs, 0.03, "numpy")
    assert np.allclose(a, b, atol=1e-9)
    assert S._band_refit(pts, coeffs + [0, 0, 0, 10.0], 0.03, "numba") is None


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_image_voxel_kernel_equals_voxel_grid_image(seed):
    rng = np.random.default_rng(seed)
    h, w = 120, 160
    depth = rng.uniform(0.3, 7.5, (h, w)).astype(np.float32)
    depth[rng.random((h, w)) < 0.2] = np.nan
    depth[rng.random((h, w)) < 0.05] = 0.0
    depth[40:90, 60:100] = np.float32(rng.uniform(1.0, 3.0))  # many pixels in few voxels
    ku = ((np.arange(w) - 79.5) / 110.0).astype(np.float32)
    kv = ((np.arange(h) - 59.5) / 110.0).astype(np.float32)
    table = np.full(1 << 22, -1, np.int32)
    cent, keys, counts, strides = K.image_voxels(depth, ku, kv, 6.0, 0.05, table)
    assert (table == -1).all()
    pix = np.flatnonzero((depth > 0) & (depth <= 6.0))
    ku_f = np.broadcast_to(ku[None, :], (h, w)).ravel().copy()
    kv_f = np.broadcast_to(kv[:, None], (h, w)).ravel().copy()
    c2, k2, n2, s2 = S.voxel_grid_image(depth.ravel(), pix, ku_f, kv_f, 0.05)
    np.testing.assert_array_equal(keys, k2)
    np.testing.assert_array_equal(counts, n2)
    assert strides == s2
    np.testing.assert_allclose(cent, c2, rtol=0, atol=1e-6)
    # a span larger than the table: None (the caller takes the reference)
    assert K.image_voxels(depth, ku, kv, 6.0, 0.05, np.full(16, -1, np.int32)) is None


def test_floor_ray_table_kernel_equals_numpy_tables():
    floor = S.Plane.from_coefficients([0.05, -0.97, -0.24, 1.31])
    from pointloc.humans.floorgrid import FloorGrid

    intr = (383.0, 383.0, 319.5, 239.5)
    fk = FloorGrid((480, 640), intr, floor, backend="numba")
    fn = FloorGrid((480, 640), intr, floor, backend="numpy")
    B = S.floor_basis(floor)
    u, v = np.meshgrid(np.arange(640.0), np.arange(480.0))
    rays = np.stack([(u - 319.5) / 383.0, (v - 239.5) / 383.0, np.ones_like(u)], -1).reshape(-1, 3)
    for name, row in (("R", 0), ("F", 1), ("G", 2)):
        np.testing.assert_allclose(getattr(fk, name), getattr(fn, name), rtol=0, atol=1e-6)
        np.testing.assert_allclose(getattr(fk, name), rays @ B[row], rtol=0, atol=1e-6)
