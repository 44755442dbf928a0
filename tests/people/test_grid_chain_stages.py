"""Tests of chapter 6's fast stages against straightforward reference implementations.

Each fast path (voxel segments and union-find clustering, the vectorised head split, the
OpenCV band test, the sort-free voxel grid, the cached-ray depth conversion) must give what a
plain, obviously correct implementation gives on small random inputs.
"""
from __future__ import annotations

from collections import defaultdict, deque
from dataclasses import replace

import numpy as np
import pytest
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from pointloc.humans import PeopleConfig
from pointloc.humans import fastgrid as FG
from pointloc.humans import stages as S
from pointloc.errors import InputError
from pointloc.io import DepthIntrinsics


# ------------------------------------------------------------------------------ references
def _flood_fill_labels(ijk: np.ndarray, min_points: int, max_points: int, bridge: int = 0) -> np.ndarray:
    """26-connected components of integer voxels by k-d tree neighbours and BFS, numbered by
    first voxel, then relabelled by decreasing size (ties: first voxel first), -1 outside
    [min_points, max_points]. With ``bridge``, two voxels of one (x, y) column at most
    ``bridge + 1`` apart in z (at most ``bridge`` empty voxels between them) are neighbours too."""
    n = len(ijk)
    tree = cKDTree(ijk.astype(float))
    nbrs = tree.query_ball_point(ijk.astype(float), r=np.sqrt(3.0) + 1e-9)
    if bridge:
        column = defaultdict(list)
        for i, (x, y, _) in enumerate(ijk.tolist()):
            column[(x, y)].append(i)
        for i, (x, y, z) in enumerate(ijk.tolist()):
            nbrs[i] = list(nbrs[i]) + [j for j in column[(x, y)] if abs(int(ijk[j, 2]) - z) <= bridge + 1]
    comp = np.full(n, -1)
    ncomp = 0
    for s in range(n):
        if comp[s] >= 0:
            continue
        comp[s] = ncomp
        q = deque([s])
        while q:
            i = q.popleft()
            for j in nbrs[i]:
                if comp[j] < 0:
                    comp[j] = ncomp
                    q.append(j)
        ncomp += 1
    sizes = np.bincount(comp, minlength=ncomp)
    order = sorted(range(ncomp), key=lambda c: -sizes[c])  # stable: first voxel first on ties
    out = np.full(n, -1)
    k = 0
    for c in order:
        if min_points <= sizes[c] <= max_points:
            out[comp == c] = k
            k += 1
    return out


def _random_voxels(rng: np.random.Generator, n: int, extent: int) -> np.ndarray:
    """Unique integer voxels in sorted key order: a few blobs and scattered points."""
    centres = rng.integers(0, extent, (rng.integers(1, 6), 3))
    pts = centres[rng.integers(0, len(centres), n)] + rng.normal(0, extent / 8, (n, 3)).round().astype(int)
    pts = np.clip(pts, 0, extent - 1)
    return np.unique(pts, axis=0)  # lexicographic (x, y, z) = key order


# ------------------------------------------------------------------------------ clustering
@pytest.mark.parametrize("seed", range(6))
def test_grid_clusters_equal_kdtree_flood_fill(seed):
    rng = np.random.default_rng(seed)
    ijk = _random_voxels(rng, int(rng.integers(50, 1500)), 24)
    nh, ny = 30, 30  # a margin of several cells on every side: +-1 steps never wrap
    keys = ((ijk[:, 0] + 2) * ny + (ijk[:, 1] + 2)) * nh + (ijk[:, 2] + 2)
    for lo, hi in ((1, 10**9), (5, 200)):
        got = S.grid_clusters(keys.astype(np.int64), lo, hi, (ny * nh, nh, 1))
        np.testing.assert_array_equal(got, _flood_fill_labels(ijk, lo, hi))


@pytest.mark.parametrize("seed", range(4))
def test_bridged_grid_clusters_equal_flood_fill_with_column_neighbours(seed):
    """Vertical gaps of up to ``bridge`` empty voxels within a column are bridged, by the numpy
    stage and the kernel alike; larger gaps, and gaps between different columns, are not."""
    rng = np.random.default_rng(40 + seed)
    ijk = _random_voxels(rng, int(rng.integers(50, 1500)), 24)
    # sparse columns: drop random z bands so that many columns have gaps of 1 to 12 voxels
    ijk = ijk[(ijk[:, 2] % 13) < rng.integers(1, 12)]
    nh, ny = 30, 30
    keys = (((ijk[:, 0] + 2) * ny + (ijk[:, 1] + 2)) * nh + (ijk[:, 2] + 2)).astype(np.int64)
    strides = (ny * nh, nh, 1)
    for bridge in (1, 3, 8):
        for lo, hi in ((1, 10**9), (5, 200)):
            ref = _flood_fill_labels(ijk, lo, hi, bridge)
            np.testing.assert_array_equal(S.grid_clusters(keys, lo, hi, strides, bridge=bridge), ref)
            np.testing.assert_array_equal(S._filter_sizes(K.voxel_components(keys, ny * nh, nh, 1, bridge), lo, hi),
                                          ref)
    # the bridge joins what plain 26-connectivity leaves apart on these inputs
    assert S.grid_clusters(keys, 1, 10**9, strides, bridge=8).max() < S.grid_clusters(keys, 1, 10**9, strides).max()


def test_grid_clusters_bridge_joins_one_column_only():
    """A head and legs 6 voxels apart in the same column are one cluster with a bridge of 6 or
    8, two with 5 or none (numpy stage and kernel alike). A head in the neighbouring cell, next
    in key order (a few keys away, so a gap test on keys alone would join it), is never
    bridged."""
    nh, ny = 12, 20
    legs = [(5, 5, z) for z in range(1, 4)]
    head = [(5, 5, z) for z in range(10, 12)]  # 6 empty voxels above the legs
    # the top of one cell and the bottom of the next: 2 keys apart, 5 voxels apart in height
    top = [(5, 5, z) for z in range(8, 12)]
    beside = [(5, 6, z) for z in range(1, 4)]
    st = (ny * nh, nh, 1)

    def keys(v):
        a = np.array(sorted(v))
        return ((a[:, 0] * ny + a[:, 1]) * nh + a[:, 2]).astype(np.int64)

    def n_clusters(v, bridge):
        k = keys(v)
        a = S.grid_clusters(k, 1, 10**9, st, bridge=bridge)
        b = S._filter_sizes(K.voxel_components(k, ny * nh, nh, 1, bridge), 1, 10**9)
        np.testing.assert_array_equal(a, b)
        return int(a.max()) + 1

    assert keys(beside).min() - keys(top).max() == 2
    assert [n_clusters(legs + head, b) for b in (0, 5, 6, 8)] == [2, 2, 1, 1]
    assert [n_clusters(top + beside, b) for b in (0, 1, 3, 8)] == [2, 2, 2, 2]
    with pytest.raises(InputError, match="bridge"):
        S.grid_clusters(keys(legs), 1, 10**9, (ny * nh * 2, nh * 2, 2), bridge=2)
    with pytest.raises(InputError, match="bridge"):
        S.grid_clusters(keys(legs), 1, 10**9, st, bridge=-1)


def test_config_rejects_a_negative_bridge_and_floor_grid_a_zero_pixel_step():
    from pointloc.humans.floorgrid import FloorGrid

    with pytest.raises(InputError, match="bridge_voxels"):
        PeopleConfig().replace(grid={"bridge_voxels": -1})
    floor = S.Plane.from_coefficients([0.0, -1.0, 0.0, 1.3])
    with pytest.raises(InputError, match="pixel_step"):
        FloorGrid((48, 64), (60.0, 60.0, 32.0, 24.0), floor, PeopleConfig().replace(voxel={"pixel_step": 0}))


def test_grid_clusters_default_packing_and_generic_strides():
    rng = np.random.default_rng(7)
    pts = rng.normal(0, 0.3, (3000, 3)) + rng.integers(-2, 3, (3000, 1)) * np.array([0.9, 0.0, 0.4])
    keys = np.unique(S.voxel_keys(pts, 0.05))
    ijk = S._keys_to_index(keys)
    ref = _flood_fill_labels(ijk, 3, 10**9)
    np.testing.assert_array_equal(S.grid_clusters(keys, 3, 10**9), ref)
    # strides whose z step is not 1 take the direct neighbour-lookup path
    k2 = ((ijk[:, 0] + 100) * 1000 + (ijk[:, 1] + 100)) * 1000 * 2 + (ijk[:, 2] + 100) * 2
    order = np.argsort(k2)
    got = S.grid_clusters(k2[order], 3, 10**9, (2000 * 1000, 2000, 2))
    np.testing.assert_array_equal(got, _flood_fill_labels(ijk[order], 3, 10**9))


def test_union_find_equals_scipy_components():
    rng = np.random.default_rng(3)
    for _ in range(20):
        n = int(rng.integers(1, 400))
        e = int(rng.integers(0, 2 * n))
        a, b = rng.integers(0, n, e), rng.integers(0, n, e)
        root = S.union_find(n, a, b)
        g = coo_matrix((np.ones(e), (a, b)), shape=(n, n))
        _, ref = connected_components(g, directed=False)
        # same partition, and each root is the smallest node of its component
        assert len(set(zip(root.tolist(), ref.tolist()))) == ref.max() + 1 == len(set(root.tolist()))
        for r in set(root.tolist()):
            assert r == np.flatnonzero(root == r).min()


# ------------------------------------------------------------------------------ heads
def random_head_groups(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[int]]:
    """1-6 clusters of 1-299 floor-plane points around 1-3 heads each, some with equal heights or
    points on cell edges: (uv, h, starts, sizes), the clusters contiguous."""
    uvs, hs = [], []
    for _g in range(int(rng.integers(1, 7))):
        n = int(rng.integers(1, 300))
        heads = rng.uniform(-3, 3, 2) + rng.normal(0, 0.4, (int(rng.integers(1, 4)), 2))
        lab = rng.integers(0, len(heads), n)
        uv = heads[lab] + rng.normal(0, 0.15, (n, 2))
        h = rng.uniform(0.2, 2.0, n) * (1 - 0.4 * np.hypot(*(uv - heads[lab]).T))
        if rng.random() < 0.3:
            h = np.round(h, 2)  # equal heights
        if rng.random() < 0.3:
            uv = np.round(uv / 0.05) * 0.05  # points on cell edges
        uvs.append(uv)
        hs.append(h)
    sizes = [len(h) for h in hs]
    starts = np.r_[0, np.cumsum(sizes)[:-1]].astype(np.int64)
    return np.concatenate(uvs), np.concatenate(hs), starts, sizes


def test_head_split_groups_equals_one_head_split_per_group():
    rng = np.random.default_rng(11)
    for _ in range(40):
        uv, h, starts, sizes = random_head_groups(rng)
        labels, heads, group = S.head_split_groups(uv, h, starts)
        for g, s in enumerate(starts):
            lab_ref, heads_ref = S.head_split(uv[s:s + sizes[g]], h[s:s + sizes[g]])
            np.testing.assert_array_equal(labels[s:s + sizes[g]], lab_ref)
            np.testing.assert_array_equal(heads[group == g] - s, heads_ref)


# ------------------------------------------------------------------------------ floor grid
def _tilted_floor_G(h: int, w: int, tilt_deg: float, roll_deg: float) -> np.ndarray:
    intr = (300.0, 300.0, w / 2 - 0.5, h / 2 - 0.5)
    t, r = np.radians(tilt_deg), np.radians(roll_deg)
    n = np.array([np.sin(r), -np.cos(t) * np.cos(r), -np.sin(t) * np.cos(r)])
    v, u = np.mgrid[0:h, 0:w].astype(float)
    rays = np.stack([(u - intr[2]) / intr[0], (v - intr[3]) / intr[1], np.ones_like(u)], -1)
    return (rays @ n).astype(np.float32).ravel()


@pytest.mark.parametrize("tilt,roll,cam_h", [(14.0, 0.0, 1.46), (5.0, 8.0, 1.2), (-10.0, 0.0, 2.6), (0.0, 0.0, 1.0)])
def test_band_pixels_equals_a_plain_per_pixel_test(tilt, roll, cam_h):
    rng = np.random.default_rng(abs(int(tilt * 10 + roll)))
    h, w = 120, 160
    G = _tilted_floor_G(h, w, tilt, roll)
    z = rng.uniform(0.05, 8.0, h * w).astype(np.float32)
    z[rng.random(h * w) < 0.1] = np.nan
    z[rng.random(h * w) < 0.05] = 0.0  # RealSense: no depth
    # depths right on the band's edges, where float32 rounding decides
    edge = rng.random(h * w) < 0.2
    target = np.where(rng.random(h * w) < 0.5, 0.15, 2.5)
    with np.errstate(divide="ignore", invalid="ignore"):
        ze = ((target - cam_h) / G.astype(np.float64)).astype(np.float32)
    ok = edge & np.isfinite(ze) & (ze > 0)
    z[ok] = ze[ok]
    idx, zk, hk = FG.band_pixels(z, G, cam_h, 0.15, 2.5, 6.0)
    ref = [i for i in range(h * w) if 0 < z[i] <= np.float32(6.0)
           and np.float32(0.15) <= z[i] * G[i] + np.float32(cam_h) <= np.float32(2.5)]
    assert len(ref) > 0
    np.testing.assert_array_equal(idx, ref)
    np.testing.assert_array_equal(zk, z[ref])
    np.testing.assert_allclose(hk, z[ref] * G[ref] + np.float32(cam_h), rtol=0, atol=1e-5)


@pytest.mark.parametrize("tilt,roll,cam_h,n", [(14.0, 0.0, 1.46, 120 * 160), (5.0, 8.0, 1.2, 120 * 160 - 7)])
def test_fused_band_floor_points_kernel_equals_the_numpy_stages(tilt, roll, cam_h, n):
    from pointloc.humans import kernels as K

    rng = np.random.default_rng(7)
    h, w = 120, 160
    G = _tilted_floor_G(h, w, tilt, roll)[:n]
    R = rng.uniform(-1.2, 1.2, G.size).astype(np.float32)
    F = rng.uniform(0.5, 1.5, G.size).astype(np.float32)
    z = rng.uniform(0.05, 8.0, G.size).astype(np.float32)
    z[rng.random(G.size) < 0.1] = np.nan
    z[rng.random(G.size) < 0.05] = 0.0
    z[2000:2600] = 2.0  # a kept run (whole blocks) and a dropped one
    z[4000:4600] = 9.0
    x0, y0, h0, inv, ny, nh = -8.0, -1.0, 0.15, 20.0, 200, 50
    idx, zk, hk = FG.band_pixels(z, G, cam_h, 0.15, 2.5, 6.0)
    xr, yr, cr, kr = FG.floor_points(idx, zk, hk, R, F, x0, y0, h0, np.float32(inv), ny, nh, np.int32)
    f32 = np.float32
    out = [np.empty(G.size, f32) for _ in range(3)] + [np.empty(G.size, np.int32) for _ in range(2)]
    m = K.band_floor_points(z, G, R, F, f32(cam_h), f32(0.15), f32(2.5), f32(6.0), f32(x0), f32(y0), f32(h0),
                            f32(inv), ny, nh, *out)
    assert m == idx.size > 0
    for got, ref in zip(out[:3], (xr, yr, hk)):
        np.testing.assert_allclose(got[:m], ref, rtol=0, atol=1e-5)
    for got, ref in zip(out[3:], (cr, kr)):  # cells and keys: equal but for a point within 1e-5 m of a cell edge
        assert np.mean(got[:m] == ref) > 0.999


def test_voxelize_equals_dict_of_voxels():
    rng = np.random.default_rng(5)
    n = 5000
    key = rng.integers(0, 3000, n).astype(np.int32)
    xyz = rng.normal(0, 2, (n, 3)).astype(np.float32)
    keys, cent, counts = FG.voxelize(key, xyz[:, 0], xyz[:, 1], xyz[:, 2], np.empty(3000, np.int64))
    groups: dict[int, list[int]] = defaultdict(list)
    for i, k in enumerate(key.tolist()):
        groups[k].append(i)
    ref_keys = sorted(groups)
    np.testing.assert_array_equal(keys, ref_keys)
    np.testing.assert_array_equal(counts, [len(groups[k]) for k in ref_keys])
    ref = np.array([xyz[groups[k]].astype(np.float64).mean(axis=0) for k in ref_keys])
    np.testing.assert_allclose(cent, ref, rtol=0, atol=1e-6)


def test_wall_points_drop_whole_cells_with_a_tall_point():
    cell = np.array([0, 1, 1, 2, 3, 3, 3])
    hk = np.array([0.5, 2.45, 1.0, 2.0, 1.2, 1.3, 2.4], np.float32)
    keep, wall = FG.wall_points(cell, hk, 2.4, 5)
    np.testing.assert_array_equal(keep, [0, 3])
    np.testing.assert_array_equal(wall, [False, True, False, True, False])
    keep, wall = FG.wall_points(cell, np.minimum(hk, 2.0), 2.4, 5)
    assert keep is None and not wall.any()
    # a wall also rises through the heights just below 2.4 m: cell 3 does (2.4 over 1.2, 1.3
    # only with a mid height of 1.25), cell 1 (2.45 over 1.0) does not
    keep, wall = FG.wall_points(cell, hk, 2.4, 5, mid_height_m=1.25)
    np.testing.assert_array_equal(keep, [0, 1, 2, 3])
    np.testing.assert_array_equal(wall, [False, False, False, True, False])
    # points above the highest head go wherever they are
    keep, wall = FG.wall_points(cell, hk, 2.4, 5, mid_height_m=1.25, drop_above_m=2.35)
    np.testing.assert_array_equal(keep, [0, 2, 3])


# ------------------------------------------------------------------------------ conversion
def test_depth_to_points_organized_and_flat_agree_with_pinhole():
    rng = np.random.default_rng(2)
    intr = DepthIntrinsics(400.0, 390.0, 70.5, 50.0, 150, 100, 0.001)
    z = rng.uniform(0.3, 6.0, (100, 150)).astype(np.float32)
    z[rng.random(z.shape) < 0.2] = np.nan
    z[0, :5] = [0.0, -1.0, np.inf, np.nan, 2.0]
    org = S.depth_to_points(z, intr, organized=True)
    flat = S.depth_to_points(z, intr)
    v, u = np.nonzero(np.isfinite(z) & (z > 0))
    zz = z[v, u].astype(np.float64)
    expect = np.stack([(u - 70.5) * zz / 400.0, (v - 50.0) * zz / 390.0, zz], 1)
    np.testing.assert_allclose(flat, expect, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(org.reshape(-1, 3)[np.isfinite(org.reshape(-1, 3)[:, 2])], flat, rtol=0, atol=1e-6)
    assert np.isnan(org[0, :4]).all() and np.isfinite(org[0, 4]).all()
    raw = np.where(np.isfinite(z) & (z > 0), np.round(z * 1000), 0).astype(np.uint16)
    np.testing.assert_allclose(S.depth_to_points(raw, intr), S.depth_to_points(raw * np.float32(0.001), intr),
                               rtol=1e-6, atol=1e-6)


def test_voxelize_without_table_matches_table():
    rng = np.random.default_rng(8)
    key = rng.integers(0, 10**6, 4000).astype(np.int64)
    xyz = rng.normal(0, 1, (4000, 3)).astype(np.float32)
    a = FG.voxelize(key, *xyz.T, np.empty(10**6, np.int64))
    b = FG.voxelize(key, *xyz.T)
    for x, y in zip(a, b):
        np.testing.assert_allclose(x, y, rtol=0, atol=1e-9)


# ------------------------------------------------------------------------------ whole chain
def _reference_candidates(fg, depth):
    """The floor-grid chain written plainly: per-pixel band test, dict of voxels, breadth-first
    26-connected clusters (with the column bridge), one head_split per cluster."""
    p = g = fg.grid
    z = depth.ravel()
    h = z * fg.G + np.float32(fg.d)
    with np.errstate(invalid="ignore"):
        idx = np.flatnonzero((h >= np.float32(p.min_height_m)) & (h <= np.float32(p.max_height_m))
                             & (z <= np.float32(fg.cutoff_m)))
    x, y, hh = z[idx] * fg.R[idx], z[idx] * fg.F[idx], h[idx]
    ix = ((x - np.float32(fg.x0)) * fg.inv).astype(int)
    iy = ((y - np.float32(fg.y0)) * fg.inv).astype(int)
    ih = ((hh - np.float32(fg.h0)) * fg.inv).astype(int) + 1
    tall = hh >= np.float32(g.wall_height_m)
    wall = set((ix[tall] * fg.ny + iy[tall]).tolist())
    if g.wall_mid_m is not None:  # a wall also rises through the heights just below
        mid = (hh >= np.float32(g.wall_mid_m)) & ~tall
        wall &= set((ix[mid] * fg.ny + iy[mid]).tolist())
    vox: dict[tuple[int, int, int], list[int]] = defaultdict(list)
    for i, (a, b, c) in enumerate(zip(ix.tolist(), iy.tolist(), ih.tolist())):
        if g.drop_above_head and hh[i] > np.float32(p.head_max_m + fg.voxel_m):
            continue
        if a * fg.ny + b not in wall:
            vox[(a, b, c)].append(i)
    keys = sorted(vox)
    pos = {k: n for n, k in enumerate(keys)}
    cent = np.array([[x[vox[k]].astype(float).mean(), y[vox[k]].astype(float).mean(),
                      hh[vox[k]].astype(float).mean()] for k in keys])
    comp = [-1] * len(keys)
    steps = [(a, b, c) for a in (-1, 0, 1) for b in (-1, 0, 1) for c in (-1, 0, 1) if (a, b, c) != (0, 0, 0)]
    # the column bridge: voxels of one floor cell with at most bridge_voxels empty voxels between
    steps += [(0, 0, c) for c in range(-g.bridge_voxels - 1, g.bridge_voxels + 2) if abs(c) > 1]
    groups = []
    for s0 in range(len(keys)):
        if comp[s0] >= 0:
            continue
        comp[s0], members, q = len(groups), [s0], deque([s0])
        while q:
            k = keys[q.popleft()]
            for d in steps:
                j = pos.get((k[0] + d[0], k[1] + d[1], k[2] + d[2]))
                if j is not None and comp[j] < 0:
                    comp[j] = len(groups)
                    members.append(j)
                    q.append(j)
        groups.append(sorted(members))
    kept = sorted((gr for gr in groups if p.min_cluster_points <= len(gr) <= p.max_cluster_points),
                  key=lambda gr: -len(gr))  # stable: first voxel first on equal sizes
    out = []
    for gr in kept:
        fc = cent[gr]
        if fc[:, 2].max() < p.head_min_m:
            continue
        sub, heads = S.head_split(fc[:, :2], fc[:, 2], p.head_min_m, p.head_max_m, p.subcluster_width_m,
                                  p.person_radius_m, fg.voxel_m, peak_m=p.head_peak_m)
        cam = (fc - [0.0, 0.0, fg.d]) @ fg.B
        out += [(cam[sub == k], cam[hd]) for k, hd in enumerate(heads) if (sub == k).sum() >= g.min_person_voxels]
    return out, len(kept)


def test_floor_grid_chain_equals_plain_reference():
    from pointloc.datasets import load
    from pointloc.humans import PeopleDetector

    for s in list(load("people-d435", check=False, limit=3))[::2]:
        det = PeopleDetector(s.intrinsics)
        det.detect(s.depth)  # fits and caches the floor
        # the plain reference has no fragment join (far people's small pieces joined on the floor)
        det._fg.grid = replace(det._fg.grid, join_fragments=False)
        cands, ncl, _, _ = det._fg.candidates(s.depth)
        ref, ncl_ref = _reference_candidates(det._fg, s.depth)
        assert ncl == ncl_ref and len(cands) == len(ref) > 0
        for (pts, head), (pts_r, head_r) in zip(cands, ref):
            assert pts.shape == pts_r.shape
            np.testing.assert_allclose(pts, pts_r, atol=2e-6)
            np.testing.assert_allclose(head, head_r, atol=2e-6)


# ------------------------------------------------------------------------------ numba kernels
from pointloc.humans import kernels as K  # noqa: E402


@pytest.mark.parametrize("seed", range(4))
def test_voxel_components_kernel_equals_kdtree_flood_fill(seed):
    rng = np.random.default_rng(100 + seed)
    ijk = _random_voxels(rng, int(rng.integers(50, 1500)), 24)
    nh, ny = 30, 30
    keys = (((ijk[:, 0] + 2) * ny + (ijk[:, 1] + 2)) * nh + (ijk[:, 2] + 2)).astype(np.int64)
    for lo, hi in ((1, 10**9), (5, 200)):
        got = S._filter_sizes(K.voxel_components(keys, ny * nh, nh, 1), lo, hi)
        np.testing.assert_array_equal(got, _flood_fill_labels(ijk, lo, hi))
        np.testing.assert_array_equal(got, S.grid_clusters(keys, lo, hi, (ny * nh, nh, 1)))


def test_organized_kernel_equals_numpy_conversion():
    import cv2

    rng = np.random.default_rng(4)
    intr = DepthIntrinsics(383.0, 383.5, 321.2, 239.7, 640, 480, 0.001)
    z = rng.uniform(0.2, 9.0, (480, 640)).astype(np.float32)
    z[rng.random(z.shape) < 0.2] = np.nan
    z[rng.random(z.shape) < 0.1] = 0.0
    z[0, :4] = [-1.0, np.inf, -np.inf, 1e-30]
    got = S.depth_to_points(z, intr, organized=True)
    # the numpy/OpenCV conversion it replaces: unknown depths to NaN, then two products
    d = z.copy()
    d[(d <= 0) | (d == np.inf)] = np.nan
    rays = S._ray_tables(480, 640, intr.fx, intr.fy, intr.cx, intr.cy)
    ref = cv2.merge((cv2.multiply(d, rays["ku"]), cv2.multiply(d, rays["kv"]), d))
    assert got.shape == (480, 640, 3) and got.dtype == np.float32
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-6)  # NaNs in the same places
    # a non-contiguous frame and the report's image-centre variant
    np.testing.assert_array_equal(S.depth_to_points(z[:, ::-1], intr, organized=True)[:, :, 2], d[:, ::-1])
    c = S.depth_to_points(z, intr, principal_point="center", organized=True)
    u = np.arange(640, dtype=np.float64)
    np.testing.assert_allclose(c[5, :, 0], ((u - 320.0) / intr.fx).astype(np.float32) * d[5], rtol=1e-6)


def test_floor_grid_kernels_equal_numpy_stages():
    """The numba chain (kernels.py) gives the numpy chain's candidates exactly, frame by frame."""
    from pointloc.datasets import load
    from pointloc.humans import FloorGrid, PeopleDetector

    for s in list(load("people-d435", check=False, limit=6))[::2]:
        det = PeopleDetector(s.intrinsics)
        det.detect(s.depth)
        fg = det._fg
        assert fg.kernels
        ref = FloorGrid(fg.shape, S.as_intrinsics(s.intrinsics), fg.floor, fg.config, backend="numpy")
        for depth in (s.depth, np.where(np.arange(s.depth.shape[1]) < 200, np.float32(np.nan), s.depth)):
            depth = depth.astype(np.float32)
            a, na, da, _ = fg.candidates(depth, keep_debug=True)
            b, nb, db, _ = ref.candidates(depth, keep_debug=True)
            assert na == nb and len(a) == len(b) > 0
            for (pa, ha), (pb, hb) in zip(a, b):
                np.testing.assert_allclose(pa, pb, rtol=0, atol=1e-6)
                np.testing.assert_allclose(ha, hb, rtol=0, atol=1e-6)
            np.testing.assert_allclose(da["voxels"], db["voxels"], rtol=0, atol=1e-6)
            for k in ("labels", "wall_cells"):
                np.testing.assert_array_equal(da[k], db[k])
        empty = np.full(s.depth.shape, np.nan, np.float32)
        assert fg.candidates(empty)[:2] == ([], 0) == ref.candidates(empty)[:2]


def test_cell_components_kernel_equals_ndimage_label():
    from scipy import ndimage

    rng = np.random.default_rng(9)
    nh, ny, nx = 7, 40, 30
    for _ in range(10):
        # voxels in random cells (clumps and strays), one-cell margin on every side
        n = int(rng.integers(1, 400))
        cx = np.clip(rng.normal(rng.uniform(3, nx - 3), rng.uniform(1, 6), n).round(), 1, nx - 2).astype(np.int64)
        cy = np.clip(rng.normal(rng.uniform(3, ny - 3), rng.uniform(1, 8), n).round(), 1, ny - 2).astype(np.int64)
        keys = np.unique((cx * ny + cy) * nh + rng.integers(1, nh - 1, n))
        sel = np.flatnonzero(rng.random(keys.size) < 0.7)
        table = np.full(nx * ny, -1, np.int32)
        got = K.cell_components(keys, sel, nh, ny, table)
        assert (table == -1).all()
        cells = keys[sel] // nh
        img = np.zeros((nx, ny), bool)
        img[cells // ny, cells % ny] = True
        comp, _ = ndimage.label(img, structure=np.ones((3, 3), bool))
        np.testing.assert_array_equal(got, comp[cells // ny, cells % ny])


def test_floor_fit_fraction_kernel_equals_numpy():
    from pointloc.datasets import load
    from pointloc.humans import PeopleDetector

    s = next(iter(load("people-d435", check=False, limit=1)))
    det = PeopleDetector(s.intrinsics)
    det.detect(s.depth)
    rng = np.random.default_rng(6)
    for depth in (s.depth, s.depth * np.float32(1.07), np.roll(s.depth, 40, axis=0),
                  np.where(rng.random(s.depth.shape) < 0.5, np.float32(np.nan), s.depth).astype(np.float32),
                  np.full(s.depth.shape, np.nan, np.float32)):
        det.backend = "numba"
        a = det._floor_fit_fraction(depth)
        det.backend = "numpy"
        b = det._floor_fit_fraction(depth)
        assert a == pytest.approx(b, abs=1e-3)  # one pixel of the sparse grid either way
