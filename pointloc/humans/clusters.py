"""Clustering and head sub-clustering of the people chain (chapter 6): 26-connected voxel
components (with the column bridge), Euclidean clusters, the voxel grid of a depth image, and
the head split (our floor-plane window and the report's height-profile bins). Re-exported by
:mod:`pointloc.humans.stages`.

Notebook: ``notebooks/06-human-detection.ipynb``.
"""
from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError
from .stages import (
    _KEY_BITS, REPORT_PARAMS, Plane, floor_basis, height_above, voxel_keys,
)

__all__ = ["euclidean_clusters", "grid_clusters", "segment_graph", "union_find", "voxel_grid_image",
           "head_subclusters", "head_split", "head_split_groups", "head_subclusters_bins"]


# --------------------------------------------------------------------------------------------
# 6. Euclidean clustering
# --------------------------------------------------------------------------------------------
_FORWARD_OFFSETS = np.array(
    [
        (dx, dy, dz)
        for dx in (-1, 0, 1)
        for dy in (-1, 0, 1)
        for dz in (-1, 0, 1)
        if (dx, dy, dz) > (0, 0, 0)
    ],
    dtype=np.int64,
)


def _components(n: int, a: NDArray[np.int64], b: NDArray[np.int64]) -> NDArray[np.int64]:
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    g = coo_matrix((np.ones(a.size, np.int8), (a, b)), shape=(n, n)).tocsr()
    _, labels = connected_components(g, directed=False)
    return labels.astype(np.int64)


def _filter_sizes(labels: NDArray[np.int64], min_points: int, max_points: int) -> NDArray[np.int64]:
    """Relabel components by decreasing size; -1 for those outside [min, max]."""
    if labels.size == 0:
        return labels
    sizes = np.bincount(labels)
    keep = (sizes >= min_points) & (sizes <= max_points)
    order = np.argsort(-sizes, kind="stable")
    order = order[keep[order]]
    remap = np.full(sizes.size, -1, np.int64)
    remap[order] = np.arange(order.size)
    return remap[labels]


def grid_clusters(
    keys: NDArray[np.int64],
    min_points: int = REPORT_PARAMS.min_cluster_points,
    max_points: int = REPORT_PARAMS.max_cluster_points,
    strides: tuple[int, int, int] | None = None,
    bridge: int = 0,
) -> NDArray[np.int64]:
    """Connected components of occupied voxels under 26-connectivity.

    The voxels are first joined into vertical segments (runs of consecutive keys along the
    z axis, whose stride is 1); two segments in neighbouring columns touch under
    26-connectivity when their z intervals, one widened by a voxel, overlap, and every such
    pair is found by looking up, from each segment's lowest voxel, the 8 neighbouring columns
    at that voxel's level and one below it (:func:`segment_graph`). The components of the
    segment graph (:func:`union_find`) label the voxels; components are numbered by their
    first voxel, as scipy's ``connected_components`` numbers them, then relabelled by size.

    With ``bridge`` > 0, two voxels of one column (the same x and y) with at most ``bridge``
    empty voxels between them are connected too: a person seen above and below something
    nearer (an arm, a railing, another person's shoulder) stays one cluster.

    Parameters
    ----------
    keys : (M,) int64
        Sorted unique voxel keys (:func:`voxel_grid` with ``return_keys``, or
        :func:`voxel_grid_image`).
    min_points, max_points : int
        Cluster size limits, in voxels.
    strides : (3,) int, optional
        Key increments of one voxel step along x, y, z (default: :func:`voxel_keys`' packing
        ``(2**40, 2**20, 1)``); keys must leave room for +-1 steps without wrapping.
    bridge : int
        Largest vertical gap bridged within a column, in voxels (0: plain 26-connectivity).
        Needs ``strides[2] == 1`` (keys ``column strides[1] + height``).

    Returns
    -------
    (M,) int64
        Cluster label per voxel, 0 = largest kept cluster, -1 = not in a kept cluster.
    """
    m = keys.size
    if m == 0:
        return np.zeros(0, np.int64)
    sx, sy, sz = strides if strides is not None else (1 << (2 * _KEY_BITS), 1 << _KEY_BITS, 1)
    if bridge < 0:
        raise InputError(f"bridge must be >= 0 voxels, got {bridge}")
    if sz != 1:
        if bridge:
            raise InputError(f"bridge needs a height stride of 1, got strides {(sx, sy, sz)}")
        return _filter_sizes(_voxel_components(keys, (sx, sy, sz)), min_points, max_points)
    seg, a, b = segment_graph(keys, (sx, sy, sz))
    if bridge:
        # consecutive segments of one column, at most `bridge` empty voxels apart
        last = np.flatnonzero(np.diff(seg)) + 1  # first voxel of every segment but the first
        k = np.flatnonzero((keys[last] - keys[last - 1] <= bridge + 1) & (keys[last] // sy == keys[last - 1] // sy))
        a = np.concatenate([a, seg[last[k] - 1]])
        b = np.concatenate([b, seg[last[k]]])
    root = union_find(int(seg[-1]) + 1, a, b)
    # number the components by their first segment (= first voxel), as scipy does
    is_root = root == np.arange(root.size, dtype=root.dtype)
    rank = np.cumsum(is_root, dtype=np.int64) - 1
    labels = rank[root][seg]
    return _filter_sizes(labels, min_points, max_points)


def segment_graph(
    keys: NDArray[np.int64], strides: tuple[int, int, int]
) -> tuple[NDArray[np.int32], NDArray[np.int32], NDArray[np.int32]]:
    """Vertical segments of sorted voxel keys and the pairs of segments that touch.

    Parameters
    ----------
    keys : (M,) int64
        Sorted unique voxel keys, ``strides[2] == 1``.
    strides : (3,) int
        Key steps along x, y, z.

    Returns
    -------
    seg : (M,) int32
        Segment of each voxel (segments are numbered in key order).
    a, b : (E,) int32
        Segment pairs that are 26-adjacent (every touching pair at least once, in either
        order; a pair may repeat).
    """
    sx, sy, sz = (int(v) for v in strides)
    m = keys.size
    first = np.empty(m, bool)
    first[0] = True
    np.not_equal(keys[1:], keys[:-1] + sz, out=first[1:])
    starts = np.flatnonzero(first)
    seg = np.cumsum(first, dtype=np.int32)
    seg -= 1
    cols = np.array([dx * sx + dy * sy for dx in (-1, 0, 1) for dy in (-1, 0, 1) if dx or dy], np.int64)
    offs = np.concatenate([cols, cols - sz])  # the neighbour column at the same level, one below
    lo_off, hi_off = int(offs.min()), int(offs.max())
    bottoms = keys[starts]
    span = int(keys[-1] - keys[0]) + hi_off - lo_off + 1
    if span <= _DENSE_TABLE_MAX:
        table = _lookup_table(span)
        rel = keys - (int(keys[0]) + lo_off)
        table[rel] = seg
        q = table.take(rel.take(starts)[:, None] + offs[None, :])
        table[rel] = -1
    else:
        qk = bottoms[:, None] + offs[None, :]
        j = np.searchsorted(keys, qk)
        np.minimum(j, m - 1, out=j)
        q = np.where(keys[j] == qk, seg[j], -1).astype(np.int32)
    qf = q.ravel()
    hit = np.flatnonzero(qf >= 0)
    a = (hit // offs.size).astype(np.int32)
    return seg, a, qf.take(hit).astype(np.int32, copy=False)


def union_find(n: int, a: NDArray[np.integer], b: NDArray[np.integer]) -> NDArray[np.int32]:
    """Connected components of an undirected graph by vectorised union-find.

    Each round hooks, for every edge whose ends have different roots, the larger root under
    the smaller (``np.minimum.at``), then compresses every path to its root by pointer
    jumping, until no edge joins two roots.

    Parameters
    ----------
    n : int
        Nodes.
    a, b : (E,) int
        Edges.

    Returns
    -------
    (n,) int32
        Root of each node: the smallest node of its component.
    """
    parent = np.arange(n, dtype=np.int32)
    a = np.asarray(a, np.int32)
    b = np.asarray(b, np.int32)
    lo = np.minimum(a, b)
    hi = np.maximum(a, b)
    while hi.size:
        np.minimum.at(parent, hi, lo)
        while True:  # two jumps per check
            pp = parent.take(parent)
            pp = pp.take(pp)
            if np.array_equal(pp, parent):
                break
            parent = pp
        pa = parent.take(lo)
        pb = parent.take(hi)
        sel = np.flatnonzero(pa != pb)
        pa, pb = pa.take(sel), pb.take(sel)
        lo = np.minimum(pa, pb)
        hi = np.maximum(pa, pb)
    return parent


def _voxel_components(keys: NDArray[np.int64], strides: tuple[int, int, int]) -> NDArray[np.int64]:
    """26-connected components of voxels by direct neighbour lookup (any strides)."""
    m = keys.size
    sx, sy, sz = strides
    offs = _FORWARD_OFFSETS[:, 0] * sx + _FORWARD_OFFSETS[:, 1] * sy + _FORWARD_OFFSETS[:, 2] * sz
    a_parts, b_parts = [], []
    for o in offs:
        q = keys + o
        j = np.searchsorted(keys, q)
        np.minimum(j, m - 1, out=j)
        hit = np.flatnonzero(keys[j] == q)
        a_parts.append(hit)
        b_parts.append(j[hit])
    return _components(m, np.concatenate(a_parts), np.concatenate(b_parts))


#: Largest key span (cells) for which :func:`grid_clusters` uses a dense lookup table.
_DENSE_TABLE_MAX = 1 << 24
_TABLE: list[NDArray[np.int32]] = []


def _lookup_table(size: int) -> NDArray[np.int32]:
    """A reusable array of at least ``size`` entries, all -1 (callers restore the -1s)."""
    if not _TABLE or _TABLE[0].size < size:
        _TABLE[:] = [np.full(max(size, 1 << 20), -1, np.int32)]
    return _TABLE[0]


def voxel_grid_image(
    depth_flat: NDArray[np.float32],
    pixels: NDArray[np.int64],
    ku_flat: NDArray[np.float32],
    kv_flat: NDArray[np.float32],
    voxel_m: float = REPORT_PARAMS.voxel_m,
) -> tuple[NDArray[np.float32], NDArray[np.int64], NDArray[np.int64], tuple[int, int, int]]:
    """Depth to points and voxel grid in one pass over selected pixels (the detector's path).

    Computes ``X = z ku``, ``Y = z kv``, ``Z = z`` for the chosen pixels and their voxel
    centroids, exactly as :func:`depth_to_points` then :func:`voxel_grid`, but packs each
    point's voxel index (over the frame's bounding box) with its position in one 64-bit key
    and sorts those keys with numpy's vectorised sort, which is much faster than an argsort.

    Parameters
    ----------
    depth_flat : (H*W,) float32
        Depth, metres (the frame raveled).
    pixels : (N,) int64
        Flat indices of the pixels to use (finite depth), increasing.
    ku_flat, kv_flat : (H*W,) float32
        ``(u - cx) / fx`` and ``(v - cy) / fy`` per pixel.
    voxel_m : float
        Voxel edge, metres.

    Returns
    -------
    centroids : (M, 3) float32
        Sorted by voxel (x index, then y, then z).
    keys : (M,) int64
        Voxel keys, increasing.
    counts : (M,) int64
        Points per voxel.
    strides : (3,) int
        Key steps along x, y, z (for :func:`grid_clusters`).
    """
    n = pixels.size
    if n == 0:
        return np.zeros((0, 3), np.float32), np.zeros(0, np.int64), np.zeros(0, np.int64), (1, 1, 1)
    z = depth_flat[pixels]
    x = z * ku_flat[pixels]
    y = z * kv_flat[pixels]
    inv = np.float32(1.0 / voxel_m)
    qx = np.floor(x * inv).astype(np.int32)
    qy = np.floor(y * inv).astype(np.int32)
    qz = np.floor(z * inv).astype(np.int32)
    lo = (int(qx.min()) - 1, int(qy.min()) - 1, int(qz.min()) - 1)
    ny = int(qy.max()) - lo[1] + 2
    nz = int(qz.max()) - lo[2] + 2
    nx = int(qx.max()) - lo[0] + 2
    ib = max(1, int(n - 1).bit_length())
    if (nx * ny * nz).bit_length() + ib > 62:
        raise InputError("points span too large a volume for the voxel grid")
    wide = nx * ny * nz >= 2**31
    it = np.int64 if wide else np.int32
    key = ((qx.astype(it) - it(lo[0])) * it(ny) + (qy - it(lo[1]))) * it(nz) + (qz - it(lo[2]))
    packed = key.astype(np.int64)
    packed <<= ib
    packed |= np.arange(n, dtype=np.int64)
    packed.sort()
    order = packed & ((1 << ib) - 1)
    vk = packed >> ib
    starts = np.flatnonzero(np.r_[True, vk[1:] != vk[:-1]])
    counts = np.diff(np.r_[starts, n])
    cent = np.empty((starts.size, 3), np.float32)
    for i, c in enumerate((x, y, z)):
        cent[:, i] = np.add.reduceat(c[order].astype(np.float64), starts) / counts  # float64 sums
    return cent, vk[starts], counts, (ny * nz, nz, 1)


def euclidean_clusters(
    points: ArrayLike,
    tolerance_m: float = REPORT_PARAMS.cluster_tolerance_m,
    min_points: int = REPORT_PARAMS.min_cluster_points,
    max_points: int = REPORT_PARAMS.max_cluster_points,
    method: str = "exact",
) -> NDArray[np.int64]:
    """Euclidean clustering: points closer than ``tolerance_m`` are in one cluster.

    Parameters
    ----------
    points : (N, 3) float array
        Metres.
    tolerance_m : float
        Report: 5 cm.
    min_points, max_points : int
        Cluster size limits (report: at least 100).
    method : {"exact", "grid"}
        ``"exact"``: PCL's definition (neighbour pairs within the tolerance from a k-d tree,
        then connected components). ``"grid"``: 26-connected components of a voxel grid of
        edge ``tolerance_m`` (what the detector uses on its 5 cm voxel centroids): two points in
        face-, edge- or corner-adjacent cells are joined, so every pair closer than the
        tolerance is joined (as in the exact method) and pairs up to ``2 sqrt(3)`` tolerances
        apart may be; on voxel-grid centroids it behaves as a tolerance between one and
        ``sqrt(3)`` voxel edges.

    Returns
    -------
    (N,) int64
        Cluster label per point (0 = largest), -1 = noise or too-large/too-small cluster.
    """
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3:
        raise InputError(f"points must be (N, 3), got shape {p.shape}")
    if not np.all(np.isfinite(p)):
        raise InputError("points hold NaN or infinite coordinates; keep only the valid points")
    if not np.isfinite(tolerance_m) or tolerance_m <= 0:
        raise InputError(f"tolerance_m must be > 0, got {tolerance_m}")
    n = len(p)
    if n == 0:
        return np.zeros(0, np.int64)
    if method == "exact":
        from scipy.spatial import cKDTree

        pairs = cKDTree(p).query_pairs(tolerance_m, output_type="ndarray")
        labels = _components(n, pairs[:, 0].astype(np.int64), pairs[:, 1].astype(np.int64))
        return _filter_sizes(labels, min_points, max_points)
    if method == "grid":
        keys = voxel_keys(p, tolerance_m)
        ukeys, inv = np.unique(keys, return_inverse=True)
        vox_labels = grid_clusters(ukeys, 1, n)
        labels = vox_labels[inv.ravel()]
        return _filter_sizes(np.where(labels < 0, 0, labels), min_points, max_points)
    raise InputError(f"method must be 'exact' or 'grid', got {method!r}")


# --------------------------------------------------------------------------------------------
# 7. head-based sub-clustering
# --------------------------------------------------------------------------------------------
def _local_peaks_2d(
    uv: NDArray[np.float64], h: NDArray[np.float64], cell: float, radius: float
) -> NDArray[np.int64]:
    """Indices of points that are the highest of their grid cell and of the
    ``(2 ceil(radius / cell) + 1)``-cell square window around it."""
    g = np.floor((uv - uv.min(axis=0)) / cell).astype(np.int64)
    shape = tuple(int(v) for v in g.max(axis=0) + 1)
    flat = g[:, 0] * shape[1] + g[:, 1]
    hmap = np.full(shape[0] * shape[1], -np.inf)
    np.maximum.at(hmap, flat, h)  # highest point per cell
    top_in_cell = h == hmap.take(flat)
    hmap = hmap.reshape(shape)
    r = int(np.ceil(radius / cell))
    # separable (square) maximum filter of half-width r: the 2r+1 cell window holds the disc
    from scipy.ndimage import maximum_filter1d

    mx = maximum_filter1d(maximum_filter1d(hmap, 2 * r + 1, axis=0, mode="constant", cval=-np.inf),
                          2 * r + 1, axis=1, mode="constant", cval=-np.inf)
    is_peak_cell = (hmap == mx) & np.isfinite(hmap)
    cand = is_peak_cell.ravel()[flat] & top_in_cell
    return np.flatnonzero(cand)


def head_subclusters(
    points: ArrayLike,
    floor: ArrayLike | Plane,
    head_min_m: float = REPORT_PARAMS.head_min_m,
    head_max_m: float = REPORT_PARAMS.head_max_m,
    width_m: float = REPORT_PARAMS.subcluster_width_m,
    radius_m: float = REPORT_PARAMS.person_radius_m,
    cell_m: float = REPORT_PARAMS.voxel_m,
) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    """Split one cluster into people, one per head (our floor-plane variant).

    A head is a point that is the highest of the cluster within a square window of half-width
    ``width_m`` (on a floor-plane grid of ``cell_m``) and whose height is in ``[head_min_m, head_max_m]``; heads
    closer than ``width_m`` are merged (the higher kept). Every point then goes to the nearest
    head, if within ``radius_m`` horizontally. Unlike the report's 1D bins
    (:func:`head_subclusters_bins`), this also separates people standing one behind the other.

    Parameters
    ----------
    points : (N, 3) float array
        One cluster, camera frame, metres.
    floor : Plane or (4,)
        The floor.

    Returns
    -------
    labels : (N,) int64
        Sub-cluster per point (0..K-1), -1 = assigned to no head.
    heads : (K, 3) float64
        Head-top points, camera frame, metres, highest first.
    """
    p = np.asarray(points, dtype=np.float64)
    if len(p) == 0:
        return np.zeros(0, np.int64), np.zeros((0, 3))
    basis = floor_basis(floor)
    f = p @ basis.T
    h = height_above(p, floor)
    labels, heads = head_split(f[:, :2], h, head_min_m, head_max_m, width_m, radius_m, cell_m)
    return labels, p[heads]


def head_split(
    uv: NDArray[np.float64],
    h: NDArray[np.float64],
    head_min_m: float = REPORT_PARAMS.head_min_m,
    head_max_m: float = REPORT_PARAMS.head_max_m,
    width_m: float = REPORT_PARAMS.subcluster_width_m,
    radius_m: float = REPORT_PARAMS.person_radius_m,
    cell_m: float = REPORT_PARAMS.voxel_m,
    peak_m: float | None = None,
) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """The core of :func:`head_subclusters` on floor-frame coordinates.

    Parameters
    ----------
    uv : (N, 2) float64
        Floor-plane coordinates (right, forward), metres.
    h : (N,) float64
        Heights above the floor, metres.
    peak_m : float or None
        Half-width (m) of the square window in which a head must be the highest point
        (None: ``width_m / 2``, the report chain's choice; the grid chain uses
        ``Params.head_peak_m``).

    Returns
    -------
    labels : (N,) int64
        Head per point (0..K-1), -1 = none within ``radius_m``.
    heads : (K,) int64
        Indices of the head-top points, highest first.
    """
    n = len(h)
    if n == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    cand = _local_peaks_2d(uv, h, cell_m, width_m / 2 if peak_m is None else peak_m)
    cand = cand[(h[cand] >= head_min_m) & (h[cand] <= head_max_m)]
    cand = cand[np.argsort(-h[cand], kind="stable")]
    heads: list[int] = []
    for i in cand:
        if all(np.hypot(*(uv[i] - uv[j])) >= width_m for j in heads):
            heads.append(int(i))
    if not heads:
        return np.full(n, -1, np.int64), np.zeros(0, np.int64)
    hv = uv[heads]
    dist = np.sqrt(((uv[:, None, :] - hv[None, :, :]) ** 2).sum(-1))
    labels = np.argmin(dist, axis=1).astype(np.int64)
    labels[dist[np.arange(n), labels] > radius_m] = -1
    return labels, np.asarray(heads, np.int64)


def head_split_groups(
    uv: NDArray[np.float64],
    h: NDArray[np.float64],
    starts: NDArray[np.int64],
    head_min_m: float = REPORT_PARAMS.head_min_m,
    head_max_m: float = REPORT_PARAMS.head_max_m,
    width_m: float = REPORT_PARAMS.subcluster_width_m,
    radius_m: float = REPORT_PARAMS.person_radius_m,
    cell_m: float = REPORT_PARAMS.voxel_m,
    peak_m: float | None = None,
    backend: str = "numpy",
) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.int64]]:
    """:func:`head_split` on many clusters at once.

    Parameters
    ----------
    uv : (N, 2) float64
        Floor-plane coordinates (right, forward), metres, grouped by cluster.
    h : (N,) float64
        Heights above the floor, metres.
    starts : (G,) int64
        Index of each group's first point (increasing, ``starts[0] == 0``, groups non-empty).
    head_min_m, head_max_m, width_m, radius_m, cell_m : float
        As for :func:`head_split`.
    peak_m : float or None
        Half-width (m) of the square window in which a head must be the highest point (None:
        ``width_m / 2``, as :func:`head_split`).
    backend : {"numpy", "numba"}
        ``"numba"``: the kernel :func:`pointloc.humans.kernels.head_split_groups`; ``"numpy"``:
        :func:`head_split` group by group (its reference).

    Returns
    -------
    labels : (N,) int64
        Head per point within its group (0..K_g-1, highest first), -1 = none within
        ``radius_m``.
    heads : (K,) int64
        Indices of the head-top points, group by group, highest first within a group.
    head_group : (K,) int64
        Group of each head.
    """
    n = h.size
    ng = starts.size
    labels = np.full(n, -1, np.int64)
    empty = np.zeros(0, np.int64)
    if n == 0 or ng == 0:
        return labels, empty, empty
    if backend == "numba":
        from .kernels import head_split_groups as _kernel

        r = int(np.ceil((width_m / 2 if peak_m is None else peak_m) / cell_m))
        return _kernel(np.ascontiguousarray(uv[:, 0]), np.ascontiguousarray(uv[:, 1]),
                       np.ascontiguousarray(h, np.float64), np.ascontiguousarray(starts, np.int64),
                       float(head_min_m), float(head_max_m), float(width_m), float(radius_m), float(cell_m), r)
    ends = np.append(starts[1:], n)
    heads, groups = [], []
    for g, (s0, e0) in enumerate(zip(starts.tolist(), ends.tolist())):
        lab, hd = head_split(uv[s0:e0], h[s0:e0], head_min_m, head_max_m, width_m, radius_m, cell_m, peak_m=peak_m)
        labels[s0:e0] = lab
        heads.append(np.asarray(hd, np.int64) + s0)
        groups.append(np.full(len(hd), g, np.int64))
    return labels, np.concatenate(heads), np.concatenate(groups)


def head_subclusters_bins(
    points: ArrayLike,
    floor: ArrayLike | Plane,
    bin_points: int = REPORT_PARAMS.head_bin_points,
    head_min_m: float = REPORT_PARAMS.head_min_m,
    head_max_m: float = REPORT_PARAMS.head_max_m,
    width_m: float = REPORT_PARAMS.subcluster_width_m,
) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    """The report's head-based sub-clustering: a 1D height profile in bins of points.

    The cluster's points are sorted along the floor's right axis (the camera's x on the
    floor) and cut into bins of ``bin_points``; the highest point of each bin gives a profile;
    its local maxima with heights in ``[head_min_m, head_max_m]`` are heads, merged when closer
    than ``width_m``; each head's sub-cluster is the points within ``width_m / 2`` of it along
    that axis.

    Returns
    -------
    labels : (N,) int64
        Sub-cluster per point, -1 = in no sub-cluster.
    heads : (K, 3) float64
        Head-top points, camera frame, metres.
    """
    p = np.asarray(points, dtype=np.float64)
    n = len(p)
    if n == 0:
        return np.zeros(0, np.int64), np.zeros((0, 3))
    basis = floor_basis(floor)
    s = p @ basis[0]
    h = height_above(p, floor)
    order = np.argsort(s, kind="stable")
    nb = max(1, int(np.ceil(n / bin_points)))
    tops = []
    for b in range(nb):
        idx = order[b * bin_points : (b + 1) * bin_points]
        tops.append(idx[np.argmax(h[idx])])
    tops_arr = np.array(tops)
    prof = h[tops_arr]
    padded = np.r_[-np.inf, prof, -np.inf]
    is_max = (prof >= padded[:-2]) & (prof >= padded[2:])
    is_max &= (prof >= head_min_m) & (prof <= head_max_m)
    cand = tops_arr[is_max]
    cand = cand[np.argsort(-h[cand], kind="stable")]
    heads: list[int] = []
    for i in cand:
        if all(abs(s[i] - s[j]) >= width_m for j in heads):
            heads.append(int(i))
    labels = np.full(n, -1, np.int64)
    if not heads:
        return labels, np.zeros((0, 3))
    hs = s[heads]
    d = np.abs(s[:, None] - hs[None, :])
    best = np.argmin(d, axis=1)
    ok = d[np.arange(n), best] <= width_m / 2
    labels[ok] = best[ok]
    return labels, p[heads]
