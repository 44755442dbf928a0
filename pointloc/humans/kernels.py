"""Numba kernels of the per-frame people chain (chapter 6).

Each kernel is one stage of :meth:`pointloc.humans.floorgrid.FloorGrid.candidates` (or the
whole-frame conversion of :func:`pointloc.humans.stages.depth_to_points`) written as plain
loops over the pixels or points, so that a stage costs one pass over its data instead of a
dozen numpy passes and temporaries. Each kernel has one plain numpy reference (the registry
:data:`pointloc.humans.reference.REFERENCES` names it); the tests compare what users see (the
same detections, positions within 1 mm, confidences within 1e-6), never the last bits of a
float: a kernel sums and multiplies in its own order.

The kernels use numpy's error model (``error_model="numpy"``): a float division by zero gives
inf or NaN instead of raising, which lets LLVM drop the per-division zero tests from the loops
(no kernel divides by zero on valid input, and the quotients themselves are unchanged).

The kernels are compiled on first use and cached on disk (``cache=True``, in
``__pycache__``); a fresh checkout pays the compile once (a few seconds for all of them), and
:func:`warm_up` runs them on a tiny input so that a benchmark's timed frames never include it.

Notebook: ``notebooks/06-human-detection.ipynb``.
"""
from __future__ import annotations

import numba
import numpy as np
from numpy.typing import NDArray

__all__ = [
    "organized_points",
    "mask_depth_edges",
    "band_floor_points",
    "wall_filter",
    "voxelize",
    "voxel_components",
    "cell_components",
    "size_rank",
    "join_fragments",
    "shape_groups",
    "cluster_members",
    "support_check",
    "floor_fit_fraction",
    "tree_decision",
    "share_order",
    "profile_groups",
    "image_profile_groups",
    "leg_profile_groups",
    "head_split_groups",
    "occlusion_counts",
    "torso_depth",
    "centroids32",
    "support_checks",
    "neighbours",
    "warm_up",
    "shape_axes",
    "group_order",
    "shape_matrix",
    "score_minima",
    "gather_members",
    "share_segments",
]

_NJIT = dict(cache=True, nogil=True, boundscheck=False, error_model="numpy")


@numba.njit(**_NJIT)
def organized_points(z: NDArray[np.float32], ku: NDArray[np.float32], kv: NDArray[np.float32],
                     out: NDArray[np.float32]) -> None:  # pragma: no cover - compiled
    """Organised cloud of a depth frame: ``out[v, u] = (z ku[u], z kv[v], z)``.

    Parameters
    ----------
    z : (H, W) float32, C-contiguous
        Depth, metres; 0, negative, +-inf and NaN are unknown (NaN rows out).
    ku : (W,) float32
        ``(u - cx) / fx`` per column.
    kv : (H,) float32
        ``(v - cy) / fy`` per row.
    out : (H, W, 3) float32, C-contiguous
        Written in place, metres.
    """
    h, w = z.shape
    nan = np.float32(np.nan)
    inf = np.float32(np.inf)
    o = out.reshape(-1)
    zf = z.reshape(-1)
    for v in range(h):
        b = kv[v]
        base = v * w
        for u in range(w):  # a select, not a branch: the loop vectorises
            d = zf[base + u]
            d = d if (d > 0) & (d != inf) else nan
            k = 3 * (base + u)
            o[k] = d * ku[u]
            o[k + 1] = d * b
            o[k + 2] = d


@numba.njit(**_NJIT)
def band_floor_points(z: NDArray[np.float32], G: NDArray[np.float32], R: NDArray[np.float32],
                      F: NDArray[np.float32], d: np.float32, lo_h: np.float32, hi_h: np.float32,
                      zc: np.float32, x0: np.float32, y0: np.float32, h0: np.float32, inv: np.float32,
                      ny: int, nh: int, xk: NDArray[np.float32], yk: NDArray[np.float32],
                      hk: NDArray[np.float32], cell: NDArray[np.int32],
                      key: NDArray[np.int32]) -> int:  # pragma: no cover - compiled
    """:func:`pointloc.humans.fastgrid.band_pixels` then :func:`~pointloc.humans.fastgrid.floor_points`
    (int32 keys) in one pass, into preallocated buffers (the same values).

    Parameters
    ----------
    z, G, R, F : (N,) float32
        Depth (metres, NaN unknown) and the floor frame's height, right and forward per metre
        of depth of every pixel.
    d, lo_h, hi_h, zc : float32
        Camera height, height band and cut-off, metres.
    x0, y0, h0, inv : float32
        Grid origin (metres) and inverse voxel edge (1/m).
    ny, nh : int
        Cells along y, voxels per cell column.
    xk, yk, hk : (N,) float32
        Out: floor-frame coordinates of the kept pixels, in pixel order (first ``m``), metres.
    cell, key : (N,) int32
        Out: their floor cell and voxel key (first ``m``).

    Returns
    -------
    int
        ``m``, the pixels kept: ``lo_h <= z G + d <= hi_h`` (float32) and ``0 < z <= zc``.
    """
    n = z.size
    B = 16
    hb = np.empty(B, np.float32)
    kb = np.empty(B, np.bool_)
    nb = n // B
    m = 0
    nyi = np.int32(ny)
    nhi = np.int32(nh)
    for blk in range(nb + 1):
        s = blk * B
        e = min(s + B, n)
        cnt = 0
        for j in range(e - s):
            zi = z[s + j]
            h = zi * G[s + j]
            h = h + d
            k = (h >= lo_h) & (h <= hi_h) & (zi <= zc) & (zi > 0)
            hb[j] = h
            kb[j] = k
            cnt += k
        if cnt == 0:
            continue
        for j in range(e - s):  # branch-free when the block is partly kept, always written
            i = s + j
            zi = z[i]
            x = zi * R[i]
            y = zi * F[i]
            c = np.int32((x - x0) * inv) * nyi + np.int32((y - y0) * inv)
            xk[m] = x
            yk[m] = y
            hk[m] = hb[j]
            cell[m] = c
            key[m] = np.int32((hb[j] - h0) * inv) + np.int32(1) + c * nhi
            m += kb[j]
    return m


@numba.njit(**_NJIT)
def wall_filter(cell: NDArray[np.int32], key: NDArray[np.int32], xk: NDArray[np.float32],
                yk: NDArray[np.float32], hk: NDArray[np.float32], m: int, wall_h: np.float32,
                use_mid: bool, mid_h: np.float32, use_drop: bool, drop_h: np.float32,
                wall: NDArray[np.bool_], rises: NDArray[np.bool_]) -> int:  # pragma: no cover - compiled
    """:func:`pointloc.humans.fastgrid.wall_points` applied in place to the first ``m`` points.

    Parameters
    ----------
    cell, key : (>= m,) int32
        Floor cell and voxel key of each point.
    xk, yk, hk : (>= m,) float32
        Floor-frame coordinates, metres.
    m : int
        Points.
    wall_h, mid_h, drop_h : float32
        ``wall_height_m``, ``mid_height_m`` (used when ``use_mid``) and ``drop_above_m`` (used
        when ``use_drop``), metres.
    wall, rises : (ncell,) bool
        Scratch; ``wall`` holds the wall cells on return.

    Returns
    -------
    int
        Points kept; ``key``, ``xk``, ``yk``, ``hk`` are compacted to them (order kept).
    """
    wall[:] = False
    if use_mid:
        rises[:] = False
    for j in range(m):
        h = hk[j]
        if h >= wall_h:
            wall[cell[j]] = True
        elif use_mid and h >= mid_h:
            rises[cell[j]] = True
    if use_mid:
        for c in range(wall.size):
            wall[c] = wall[c] and rises[c]
    k = 0
    for j in range(m):  # branch-free compaction
        h = hk[j]
        key[k] = key[j]
        xk[k] = xk[j]
        yk[k] = yk[j]
        hk[k] = h
        k += not (wall[cell[j]] or (use_drop and h > drop_h))
    return k


@numba.njit(**_NJIT)
def _voxel_sums(key: NDArray[np.int32], xk: NDArray[np.float32], yk: NDArray[np.float32],
                hk: NDArray[np.float32], m: int, table: NDArray[np.int32], first: NDArray[np.int32],
                sums: NDArray[np.float64], cn: NDArray[np.int64]) -> int:  # pragma: no cover - compiled
    """Per-voxel float64 sums in point order, voxels numbered as first seen; returns their count."""
    v = 0
    for j in range(m):
        k = key[j]
        t = table[k]
        if t < 0:
            t = v
            table[k] = v
            first[v] = k
            sums[v, 0] = 0.0
            sums[v, 1] = 0.0
            sums[v, 2] = 0.0
            cn[v] = 0
            v += 1
        sums[t, 0] += np.float64(xk[j])
        sums[t, 1] += np.float64(yk[j])
        sums[t, 2] += np.float64(hk[j])
        cn[t] += 1
    return v


@numba.njit(**_NJIT)
def _voxel_means(uniq: NDArray[np.int32], table: NDArray[np.int32], sums: NDArray[np.float64],
                 cn: NDArray[np.int64]) -> tuple[NDArray[np.int64], NDArray[np.float32], NDArray[np.int64]]:  # pragma: no cover - compiled
    """Centroids and counts of the sorted voxel keys ``uniq``; restores the table's -1s."""
    v = uniq.size
    keys = np.empty(v, np.int64)
    cent = np.empty((v, 3), np.float32)
    counts = np.empty(v, np.int64)
    for i in range(v):
        k = uniq[i]
        t = table[k]
        table[k] = -1
        keys[i] = k
        c = np.float64(cn[t])
        cent[i, 0] = np.float32(sums[t, 0] / c)
        cent[i, 1] = np.float32(sums[t, 1] / c)
        cent[i, 2] = np.float32(sums[t, 2] / c)
        counts[i] = cn[t]
    return keys, cent, counts


def voxelize(key: NDArray[np.int32], xk: NDArray[np.float32], yk: NDArray[np.float32], hk: NDArray[np.float32],
             m: int, table: NDArray[np.int32], scratch: dict[str, NDArray[np.generic]] | None = None,
             ) -> tuple[NDArray[np.int64], NDArray[np.float32], NDArray[np.int64]]:
    """:func:`pointloc.humans.fastgrid.voxelize` of the first ``m`` points.

    Parameters
    ----------
    key : (>= m,) int32
        Voxel keys, ``0 <= key < table.size``.
    xk, yk, hk : (>= m,) float32
        Floor-frame coordinates, metres.
    m : int
        Points.
    table : (K,) int32
        Scratch, all -1 on entry and on return.
    scratch : dict, optional
        Reusable buffers (``first`` (>= m,) int32, ``sums`` (>= m, 3) float64, ``cn`` (>= m,)
        int64), allocated when missing.

    Returns
    -------
    keys : (V,) int64
        Occupied voxel keys, increasing.
    centroids : (V, 3) float32
        Mean (x, y, h) per voxel: float64 sums in point order (as ``np.bincount``), divided
        by the count, rounded to float32.
    counts : (V,) int64
        Points per voxel.
    """
    sc = scratch if scratch is not None else {}
    if sc.get("first") is None or sc["first"].size < m:
        sc["first"] = np.empty(m, np.int32)
        sc["sums"] = np.empty((m, 3), np.float64)
        sc["cn"] = np.empty(m, np.int64)
    v = _voxel_sums(key, xk, yk, hk, m, table, sc["first"], sc["sums"], sc["cn"])
    try:
        uniq = np.sort(sc["first"][:v])
    except BaseException:  # keep the table's all -1 invariant, whatever interrupts us here
        table[sc["first"][:v]] = -1
        raise
    return _voxel_means(uniq, table, sc["sums"], sc["cn"])


@numba.njit(**_NJIT)
def _find(parent: NDArray[np.int64], i: int) -> int:  # pragma: no cover - compiled
    r = i
    while parent[r] != r:
        r = parent[r]
    while parent[i] != r:  # path compression
        n = parent[i]
        parent[i] = r
        i = n
    return r


@numba.njit(**_NJIT)
def _union(parent: NDArray[np.int64], i: int, j: int) -> None:  # pragma: no cover - compiled
    """Join the sets of ``i`` and ``j``, the smaller root becoming the root (so every set's
    root is its smallest element)."""
    a = _find(parent, i)
    b = _find(parent, j)
    if a < b:
        parent[b] = a
    elif b < a:
        parent[a] = b


@numba.njit(**_NJIT)
def voxel_components(keys: NDArray[np.int64], sx: int, sy: int, sz: int, bridge: int = 0) -> NDArray[np.int64]:  # pragma: no cover - compiled
    """26-connected components of occupied voxels, numbered by their first voxel.

    The same labels as :func:`pointloc.humans.stages.grid_clusters` before its size
    relabelling (and scipy's ``connected_components``). The voxels are first joined into
    vertical segments (runs of keys ``sz`` apart); two segments in neighbouring columns touch
    under 26-connectivity when their height intervals, one widened by a voxel, overlap. The
    segments are in key order, so for each of the 4 forward neighbouring columns
    (``dx sx + dy sy``) one pointer walks the segments alongside and every touching pair is
    joined by union-find, each component's root its smallest segment (= its first voxel).
    With ``bridge`` > 0, two consecutive segments of one column whose vertical gap is at most
    ``bridge`` empty voxels are joined too (:func:`pointloc.humans.stages.grid_clusters`'
    ``bridge``).

    Parameters
    ----------
    keys : (M,) int64
        Sorted unique voxel keys; the grid leaves room for +-1 steps along every axis (keys
        never wrap into another column).
    sx, sy, sz : int
        Key steps of one voxel along x, y, z (``sz`` smaller than any column step).
    bridge : int
        Largest vertical gap (empty voxels) bridged within a column; 0: none. Needs ``sz == 1``
        and keys ``column sy + height`` (height bins below ``sy``).

    Returns
    -------
    (M,) int64
        Component per voxel, 0 .. C-1 in order of each component's first voxel.
    """
    m = keys.size
    labels = np.empty(m, np.int64)
    if m == 0:
        return labels
    bot = np.empty(m, np.int64)
    top = np.empty(m, np.int64)
    seg = np.empty(m, np.int64)
    n = 0
    bot[0] = keys[0]
    for i in range(m):
        if i > 0 and keys[i] != keys[i - 1] + sz:
            top[n] = keys[i - 1]
            n += 1
            bot[n] = keys[i]
        seg[i] = n
    top[n] = keys[m - 1]
    n += 1
    parent = np.arange(n)
    for c in range(4):
        if c == 0:
            off = sy
        else:
            off = sx + (c - 2) * sy
        j = 0
        for s in range(n):
            lo = bot[s] + off - sz
            hi = top[s] + off + sz
            while j < n and top[j] < lo:
                j += 1
            if j >= n:
                break
            q = j
            while q < n and bot[q] <= hi:
                _union(parent, s, q)
                q += 1
    if bridge > 0:
        for s in range(n - 1):
            if bot[s + 1] - top[s] <= bridge + 1 and bot[s + 1] // sy == top[s] // sy:
                _union(parent, s, s + 1)
    lab = np.empty(n, np.int64)
    k = 0
    for s in range(n):
        r = _find(parent, s)
        if r == s:
            lab[s] = k
            k += 1
        else:
            lab[s] = lab[r]
    for i in range(m):
        labels[i] = lab[seg[i]]
    return labels


@numba.njit(**_NJIT)
def cell_components(keys: NDArray[np.int64], sel: NDArray[np.int64], nh: int, ny: int,
                    table: NDArray[np.int32]) -> NDArray[np.int64]:  # pragma: no cover - compiled
    """8-connected components of the floor cells of some voxels, as ``scipy.ndimage.label``.

    Parameters
    ----------
    keys : (M,) int64
        Voxel keys ``(ix ny + iy) nh + ih``.
    sel : (S,) int64
        The voxels whose cells count.
    nh, ny : int
        Height bins per column, cells along y (the grid has a one-cell margin: +-1 steps never
        wrap).
    table : (>= ncell,) int32
        Scratch, all -1 on entry and on return.

    Returns
    -------
    (S,) int64
        Component of each selected voxel's cell, 1 .. C numbered in raster order of each
        component's first cell (``ndimage.label`` on the cells' bounding image).
    """
    ns = sel.size
    vc = np.empty(ns, np.int64)
    uc = np.empty(ns, np.int64)
    u = 0
    for i in range(ns):
        c = keys[sel[i]] // nh
        vc[i] = c
        if table[c] < 0:
            table[c] = 0
            uc[u] = c
            u += 1
    cells = np.sort(uc[:u])
    for r in range(u):
        table[cells[r]] = r
    parent = np.arange(u)
    for r in range(u):
        c = cells[r]
        for o in (1, ny - 1, ny, ny + 1):  # the forward half of the 8 neighbours
            q = table[c + o] if c + o < table.size else -1
            if q >= 0:
                _union(parent, r, q)
    comp = np.empty(u, np.int64)
    k = 0
    for r in range(u):
        root = _find(parent, r)
        if root == r:
            k += 1
            comp[r] = k
        else:
            comp[r] = comp[root]
    out = np.empty(ns, np.int64)
    for i in range(ns):
        out[i] = comp[table[vc[i]]]
    for r in range(u):
        table[cells[r]] = -1
    return out


@numba.njit(**_NJIT)
def size_rank(labels: NDArray[np.int64], n: int, lo: int, hi: int) -> NDArray[np.int64]:  # pragma: no cover - compiled
    """:func:`pointloc.humans.stages._filter_sizes`: groups relabelled by decreasing size.

    Parameters
    ----------
    labels : (M,) int64
        Group per element, ``0 .. n-1`` (-1: none, stays -1).
    n : int
        Groups.
    lo, hi : int
        Size limits; groups outside them become -1.

    Returns
    -------
    (M,) int64
        0 = largest kept group (ties: the lower group first), -1 = not kept.
    """
    sizes = np.zeros(n, np.int64)
    for l in labels:
        if l >= 0:
            sizes[l] += 1
    order = np.argsort(-sizes, kind="mergesort")  # stable
    remap = np.full(n, -1, np.int64)
    k = 0
    for o in order:
        if sizes[o] >= lo and sizes[o] <= hi:
            remap[o] = k
            k += 1
    out = np.empty(labels.size, np.int64)
    for i in range(labels.size):
        out[i] = remap[labels[i]] if labels[i] >= 0 else -1
    return out


@numba.njit(**_NJIT)
def join_fragments(keys: NDArray[np.int64], comp: NDArray[np.int64], nh: int, ny: int, mn: int, mx: int,
                   table: NDArray[np.int32]) -> NDArray[np.int64]:  # pragma: no cover - compiled
    """:meth:`pointloc.humans.floorgrid.FloorGrid._join_fragments` of the raw components.

    Parameters
    ----------
    keys : (M,) int64
        Sorted voxel keys ``cell nh + height bin``.
    comp : (M,) int64
        Components numbered by first voxel (:func:`voxel_components`).
    nh, ny : int
        Height bins per column, cells along y.
    mn, mx : int
        ``min_cluster_points`` and ``max_cluster_points``.
    table : (>= ncell,) int32
        Scratch for :func:`cell_components`, all -1 on entry and on return.

    Returns
    -------
    (M,) int64
        Cluster per voxel, 0 = largest, -1 = none: the components of at least ``mn`` voxels
        and the joins of smaller ones whose floor cells touch that reach ``mn``.
    """
    m = comp.size
    if m == 0:
        return np.zeros(0, np.int64)
    C = 0
    for c in comp:
        if c + 1 > C:
            C = c + 1
    lab = size_rank(comp, C, 1, mx)
    nl = 0
    for l in lab:
        if l + 1 > nl:
            nl = l + 1
    sizes = np.zeros(max(nl, 1), np.int64)
    for l in lab:
        if l >= 0:
            sizes[l] += 1
    out = np.full(m, -1, np.int64)
    nf = 0
    for i in range(m):
        l = lab[i]
        if l >= 0:
            if sizes[l] < mn:
                nf += 1
            else:
                out[i] = l
    if nf >= mn:
        fi = np.empty(nf, np.int64)
        k = 0
        for i in range(m):
            l = lab[i]
            if l >= 0 and sizes[l] < mn:
                fi[k] = i
                k += 1
        cl = cell_components(keys, fi, nh, ny, table)
        off = nl  # labels.max() + 1
        for k in range(nf):
            out[fi[k]] = cl[k] + off
    # np.unique(out[keep], return_inverse=True): a dense rank of the values present
    top = -1
    for v in out:
        if v > top:
            top = v
    if top < 0:
        return out
    rank = np.full(top + 1, -1, np.int64)
    for v in out:
        if v >= 0:
            rank[v] = 0
    r = 0
    for v in range(top + 1):
        if rank[v] == 0:
            rank[v] = r
            r += 1
    inv = np.empty(m, np.int64)
    for i in range(m):
        inv[i] = rank[out[i]] if out[i] >= 0 else -1
    return size_rank(inv, r, mn, mx)


@numba.njit(**_NJIT)
def _nearest_rank_extent(vals: NDArray[np.float64], s: int, n: int, lo: float, hi: float) -> float:  # pragma: no cover - compiled
    """``shape._group_extent`` of one sorted group ``vals[s:s+n]`` (0 below 2 values)."""
    if n < 2:
        return 0.0
    m = np.float64(n - 1)
    i = int(np.rint(m * lo / 100.0))
    j = int(np.rint(m * hi / 100.0))
    return vals[s + j] - vals[s + i]


@numba.njit(**_NJIT)
def _interp_percentile(vals: NDArray[np.float64], s: int, n: int, q: float) -> float:  # pragma: no cover - compiled
    """``shape._group_percentile`` (numpy's linear interpolation) of one sorted group (0 if empty)."""
    if n <= 0:
        return 0.0
    pos = q / 100.0 * np.float64(n - 1)
    i = min(max(int(np.floor(pos)), 0), max(n - 1, 0))
    j = min(i + 1, max(n - 1, 0))
    t = pos - i
    a = vals[s + i]
    b = vals[s + j]
    d = b - a
    if t >= 0.5:
        return b - d * (1.0 - t)
    return a + d * t


@numba.njit(**_NJIT)
def _median_sorted(vals: NDArray[np.float64], s: int, n: int) -> float:  # pragma: no cover - compiled
    """``shape._group_median`` of one sorted group (0 if empty)."""
    if n <= 0:
        return 0.0
    k = n // 2
    if n % 2 == 1:
        return vals[s + k]
    return (vals[s + k - 1] + vals[s + k]) / 2.0


#: Columns of :func:`shape_groups`' output.
SHAPE_GROUP_COLUMNS = ("width", "head_w", "sh_w", "coverage", "fill", "top_w", "cap_w", "leg_w", "torso_w",
                       "hcnt", "head_offset", "med_a", "low_m")


@numba.njit(**_NJIT)
def shape_groups(h: NDArray[np.float64], across: NDArray[np.float64], order: NDArray[np.int64],
                 starts: NDArray[np.int64], counts: NDArray[np.int64], top: NDArray[np.float64],
                 ns: NDArray[np.int64], cell: float) -> NDArray[np.float64]:  # pragma: no cover - compiled
    """The grouped measures of :func:`pointloc.humans.shape.shape_features`, candidate by
    candidate in one pass each (the same values: order statistics, counts, extremes and
    the same float operations).

    Parameters
    ----------
    h, across : (N,) float64
        Height above the floor and across-view coordinate of every candidate's points,
        candidates concatenated, metres.
    order : (N,) int64
        Each candidate's points sorted by ``across`` (global indices, candidate by candidate).
    starts, counts : (G,) int64
        Each candidate's first point and number of points.
    top : (G,) float64
        Head-top heights, metres.
    ns : (G,) int64
        10 cm coverage slices per candidate (``len(np.arange(lo, top, 0.1))``).
    cell : float
        Voxel edge, metres.

    Returns
    -------
    (G, 13) float64
        :data:`SHAPE_GROUP_COLUMNS` per candidate.
    """
    G = starts.size
    out = np.empty((G, 13), np.float64)
    nmax = 0
    for q in range(G):
        nmax = max(nmax, counts[q])
    tv = np.empty(nmax, np.float64)  # torso values, sorted
    hv = np.empty(nmax, np.float64)  # head-band values, sorted
    sa = np.empty(nmax, np.float64)  # all values, sorted
    nsmax = 1
    for q in range(G):
        nsmax = max(nsmax, ns[q])
    occ = np.zeros(nsmax, np.bool_)
    for q in range(G):
        s = starts[q]
        n = counts[q]
        e = s + n
        tq = top[q]
        t_lo = 0.45 * tq
        t_hi = 0.8 * tq
        hb = tq - 0.18
        s_lo = tq - 0.45
        s_hi = tq - 0.28
        lo_s = min(0.5, 0.3 * tq)
        nsq = ns[q]
        for k in range(nsq):
            occ[k] = False
        # one pass: band counts and extremes (head, shoulders, torso, top, cap, legs), the
        # lowest point and the occupied 10 cm coverage slices (counts, extremes and flags: the
        # same values in any order)
        ntorso = 0
        hmax, hmin, smax, smin = -np.inf, np.inf, -np.inf, np.inf
        tmax, tmin, pmax, pmin, cmax, cmin, lmax, lmin = -np.inf, np.inf, -np.inf, np.inf, -np.inf, np.inf, -np.inf, np.inf
        scnt = 0
        pcnt = 0
        ccnt = 0
        lcnt = 0
        low = np.inf
        p_lo = tq - 0.06
        c_lo = tq - 0.22
        c_hi = tq - 0.10
        for i in range(s, e):
            hi_ = h[i]
            a = across[i]
            if hi_ < low:
                low = hi_
            if hi_ >= t_lo and hi_ <= t_hi:
                ntorso += 1
                if a > tmax:
                    tmax = a
                if a < tmin:
                    tmin = a
            if hi_ >= hb:
                if a > hmax:
                    hmax = a
                if a < hmin:
                    hmin = a
            if hi_ >= s_lo and hi_ <= s_hi:
                scnt += 1
                if a > smax:
                    smax = a
                if a < smin:
                    smin = a
            if hi_ >= p_lo and hi_ <= tq:
                pcnt += 1
                if a > pmax:
                    pmax = a
                if a < pmin:
                    pmin = a
            if hi_ >= c_lo and hi_ <= c_hi:
                ccnt += 1
                if a > cmax:
                    cmax = a
                if a < cmin:
                    cmin = a
            if hi_ >= 0.25 and hi_ <= 0.55:
                lcnt += 1
                if a > lmax:
                    lmax = a
                if a < lmin:
                    lmin = a
            if hi_ >= lo_s:
                k = int(np.floor((hi_ - lo_s) / 0.10))
                if k >= 0 and k < nsq:
                    occ[k] = True
        few = ntorso < 5
        tc = 0
        hc = 0
        for p in range(n):
            i = order[s + p]
            a = across[i]
            sa[p] = a
            hi_ = h[i]
            # branch-free compaction (in across order the heights are unpredictable)
            tv[tc] = a
            tc += few | ((hi_ >= t_lo) & (hi_ <= t_hi))
            hv[hc] = a
            hc += hi_ >= hb
        width = _nearest_rank_extent(tv, 0, tc, 3.0, 97.0) + cell
        head_w = (hmax - hmin if hc >= 2 else 0.0) + cell
        sh_w = (smax - smin if scnt >= 2 else 0.0) + cell
        if scnt == 0:
            sh_w = head_w
        # coverage: occupied 10 cm slices from min(0.5, 0.3 top) to the top
        nocc = 0
        for k in range(nsq):
            nocc += occ[k]
        coverage = nocc / max(nsq, 1) if nsq > 0 else 0.0
        # fill of the torso rectangle (10 to 90 % across, 0.45 to 0.8 of the height)
        fill = 0.0
        if tc >= 5:
            a0 = _interp_percentile(tv, 0, tc, 10.0)
            a1 = _interp_percentile(tv, 0, tc, 90.0)
            na = max(1, int(np.floor((a1 - a0) / cell)) + 1)
            nhh = max(1, int(np.floor(0.35 * tq / cell)) + 1)
            cells = np.zeros(na * nhh, np.bool_)
            for i in range(s, e):
                hi_ = h[i]
                a = across[i]
                if (few or (hi_ >= t_lo and hi_ <= t_hi)) and a >= a0 and a <= a1:
                    ca = int(np.floor((a - a0) / cell))
                    ch = int(np.floor((hi_ - 0.45 * tq) / cell))
                    ca = min(max(ca, 0), na - 1)
                    ch = min(max(ch, 0), nhh - 1)
                    cells[ca * nhh + ch] = True
            nc = 0
            for k in range(na * nhh):
                nc += cells[k]
            fill = nc / (na * nhh)
        out[q, 0] = width
        out[q, 1] = head_w
        out[q, 2] = sh_w
        out[q, 3] = coverage
        out[q, 4] = fill
        # the band widths of shape.shape_features' band_width (NaN below two points)
        out[q, 5] = pmax - pmin + cell if pcnt >= 2 else np.nan
        out[q, 6] = cmax - cmin + cell if ccnt >= 2 else np.nan
        out[q, 7] = lmax - lmin + cell if lcnt >= 2 else np.nan
        out[q, 8] = tmax - tmin + cell if ntorso >= 2 else np.nan
        out[q, 9] = hc
        out[q, 10] = abs(_median_sorted(hv, 0, hc) - _median_sorted(tv, 0, tc)) if hc > 0 else 1.0
        out[q, 11] = _median_sorted(sa, 0, n)
        out[q, 12] = low
    return out


@numba.njit(**_NJIT)
def _range_sum(a: NDArray[np.float64], s: int, n: int) -> float:  # pragma: no cover - compiled
    """Sum of ``a[s:s+n]`` in index order."""
    res = 0.0
    for i in range(s, s + n):
        res += a[i]
    return res


#: Columns of :func:`profile_groups`' output (the silhouette profile keys, ``pw0`` .. ``pw9`` first).
PROFILE_GROUP_COLUMNS = tuple(f"pw{k}" for k in range(10)) + (
    "p_head_w", "p_sh_w", "p_ratio", "p_neck", "p_head_dx", "p_torso_cv", "p_rows", "p_leg_runs",
    "p_low_w", "p_low_min", "p_low_empty", "p_low_ratio")


@numba.njit(**_NJIT)
def profile_groups(across: NDArray[np.float64], h: NDArray[np.float64], starts: NDArray[np.int64],
                   counts: NDArray[np.int64], top: NDArray[np.float64], cell: float,
                   D: int) -> NDArray[np.float64]:  # pragma: no cover - compiled
    """``shape._profile_batch`` candidate by candidate (the same values, its sums in numpy's order).

    Parameters
    ----------
    across, h : (N,) float64
        Across-view coordinate and height of every candidate's points, concatenated, metres.
    starts, counts : (G,) int64
        Each candidate's first point and number of points.
    top : (G,) float64
        Head-top heights, metres.
    cell : float
        Profile cell, metres.
    D : int
        Profile rows (>= 10).

    Returns
    -------
    (G, 22) float64
        :data:`PROFILE_GROUP_COLUMNS` per candidate.
    """
    G = starts.size
    # the common column count of all candidates (numpy's padded grid), and the leg rows; each
    # point's column (kept for the passes below)
    C = 1
    cols = np.empty(across.size, np.int64)
    for q in range(G):
        s = starts[q]
        a0 = np.inf
        for i in range(s, s + counts[q]):
            a0 = min(a0, across[i])
        mx = 0
        for i in range(s, s + counts[q]):
            ca = int((across[i] - a0) / cell)
            cols[i] = ca
            mx = max(mx, ca)
        C = max(C, mx + 1) if q > 0 else mx + 1
    out = np.empty((G, 22), np.float64)
    occ = np.zeros((D, C), np.bool_)
    leg = np.zeros((64, C), np.bool_)
    low = np.zeros((12, C), np.bool_)
    row = np.empty(C, np.float64)
    width = np.empty(D, np.float64)
    wsum = np.empty(D, np.int64)
    cen = np.empty(D, np.float64)
    ntw = max(0, min(24, D) - 10)
    tw = np.empty(max(ntw, 1), np.float64)
    lw = np.empty(12, np.float64)
    for q in range(G):
        s = starts[q]
        e = s + counts[q]
        tq = top[q]
        occ[:, :] = False
        low[:, :] = False
        L = 0
        for i in range(s, e):
            ca = cols[i]
            rr = int((tq - h[i]) / cell)
            if rr >= 0 and rr < D:
                occ[rr, ca] = True
            hi_ = h[i]
            if hi_ >= 0.2 and hi_ <= 0.6:
                L = max(L, int((hi_ - 0.2) / cell) + 1)
            if hi_ >= 0.3 and hi_ < 0.9:
                low[min(int((hi_ - 0.3) / cell), 11), ca] = True
        for r in range(D):
            c = 0
            for k in range(C):
                c += occ[r, k]
            wsum[r] = c
            width[r] = c * cell
        for k in range(10):
            out[q, k] = width[k]
        hw = max(max(width[0], width[1]), max(width[2], width[3]))
        sh = width[5]
        for k in range(6, 10):
            sh = max(sh, width[k])
        out[q, 10] = hw
        out[q, 11] = sh
        out[q, 12] = hw / max(sh, cell)
        kh = 0
        for k in range(1, 4):
            if width[k] > width[kh]:
                kh = k
        nk = np.inf
        for r in range(kh, min(10, D)):
            nk = min(nk, width[r])
        out[q, 13] = nk / max(hw, cell)
        # centre of each row: the occupied columns' positions summed as numpy sums them (rows
        # 0 to 9, the ones used)
        for r in range(min(10, D)):
            for k in range(C):
                row[k] = (k * cell) if occ[r, k] else 0.0
            cs = _range_sum(row, 0, C)
            cen[r] = cs / max(wsum[r], 1) if wsum[r] > 0 else 0.0
        nh_ = 0
        hc = -0.0
        for r in range(4):
            if wsum[r] > 0:
                nh_ += 1
            hc += cen[r]
        hc = 0.0 + hc
        ns_ = 0
        sc = -0.0
        for r in range(5, 10):
            if wsum[r] > 0:
                ns_ += 1
            sc += cen[r]
        sc = 0.0 + sc
        hc = hc / max(nh_, 1)
        sc = sc / max(ns_, 1)
        out[q, 14] = abs(hc - sc) if (nh_ > 0 and ns_ > 0) else 0.3
        # torso widths' coefficient of variation (rows 10 to 23)
        tn = 0
        for k in range(ntw):
            v = width[10 + k]
            if v > 0:
                tn += 1
                tw[k] = v
            else:
                tw[k] = 0.0
        tmean = _range_sum(tw, 0, ntw) / max(tn, 1)
        for k in range(ntw):
            v = width[10 + k]
            tw[k] = abs(v - tmean) ** 2 if v > 0 else 0.0
        tstd = np.sqrt(_range_sum(tw, 0, ntw) / max(tn, 1))
        out[q, 15] = tstd / tmean if tn >= 3 else 0.0
        nrows = 0
        for r in range(D):
            nrows += wsum[r] > 0
        out[q, 16] = nrows / D
        # leg runs: the most separate runs of occupied columns in one 5 cm row, 0.2 to 0.6 m
        runs = 0
        if L > 0:
            if L > leg.shape[0]:
                leg = np.zeros((L, C), np.bool_)
            leg[:L, :] = False
            for i in range(s, e):
                hi_ = h[i]
                if hi_ >= 0.2 and hi_ <= 0.6:
                    leg[int((hi_ - 0.2) / cell), cols[i]] = True
            for r in range(L):
                n = 1 if leg[r, 0] else 0
                for k in range(1, C):
                    if leg[r, k] and not leg[r, k - 1]:
                        n += 1
                runs = max(runs, n)
        out[q, 17] = runs
        # widths 0.3 to 0.9 m: median and minimum of the non-empty rows
        for r in range(12):
            c = 0
            for k in range(C):
                c += low[r, k]
            lw[r] = c * cell
        lw.sort()
        m = 0
        for r in range(12):
            m += lw[r] > 0
        kk = 12 - m + m // 2
        hi2 = lw[min(kk, 11)]
        lo2 = lw[min(max(kk - 1, 0), 11)]
        med = hi2 if m % 2 == 1 else (lo2 + hi2) / 2.0
        out[q, 18] = med if m > 0 else 0.0
        out[q, 19] = lw[min(max(12 - m, 0), 11)] if m > 0 else 0.0
        out[q, 20] = (12 - m) / 12.0
        out[q, 21] = out[q, 18] / max(sh, cell)
    return out


#: Columns of :func:`image_profile_groups`' output (``shape.IMAGE_PROFILE_KEYS`` order).
IMAGE_GROUP_COLUMNS = ("i_head_w", "i_neck_w", "i_sh_w", "i_neck_ratio", "i_head_ratio", "i_top_w",
                       "i_top_ratio", "i_head_h", "i_dx", "i_w40", "i_w55", "i_fill")


@numba.njit(**_NJIT)
def image_profile_groups(depth: NDArray[np.float32], fx: float, fy: float, cx: float, cy: float,
                         heads: NDArray[np.float64], up: NDArray[np.float64], sigma_z: NDArray[np.float64],
                         ks: NDArray[np.float64], tol_m: float) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:  # pragma: no cover - compiled
    """:func:`pointloc.humans.shape.image_profile` of many candidates, one at a time.

    Parameters
    ----------
    depth : (H, W) float32
        Metres, NaN unknown.
    fx, fy, cx, cy : float
        Intrinsics, pixels.
    heads : (G, 3) float64
        Head-top points, camera frame, metres.
    up : (3,) float64
        The floor's unit normal.
    sigma_z : (G,) float64
        Depth noise at each head, metres.
    ks : (K,) float64
        Profile depths below the head top (``np.arange(0, down_m + 1e-9, step_m)``), metres.
    tol_m : float
        Depth tolerance, metres.

    Returns
    -------
    values : (G, 12) float64
        :data:`IMAGE_GROUP_COLUMNS` per candidate.
    done : (G,) bool
        False where the batch path hands the candidate to ``shape.image_profile`` (head
        behind the camera, window off the image, no body pixel in the top rows).
    """
    H, W = depth.shape
    G = heads.shape[0]
    K = ks.size
    vals = np.zeros((G, 12), np.float64)
    done = np.zeros(G, np.bool_)
    zz = np.empty(K, np.float64)
    us = np.empty(K, np.float64)
    vs = np.empty(K, np.int64)
    w = np.empty(K, np.float64)
    cen = np.empty(K, np.float64)
    has = np.empty(K, np.bool_)
    top_rows = ks <= 0.22
    sh_sel = (ks >= 0.25) & (ks <= 0.55)
    k4 = np.argmin(np.abs(ks - 0.04))
    k40 = np.argmin(np.abs(ks - 0.40))
    k55 = np.argmin(np.abs(ks - 0.55))
    any_sh = sh_sel.any()
    for q in range(G):
        zt = heads[q, 2]
        if not zt > 0.1:
            continue
        umin = np.inf
        umax = -np.inf
        anyok = False
        for k in range(K):
            px = heads[q, 0] - ks[k] * up[0]
            py = heads[q, 1] - ks[k] * up[1]
            pz = heads[q, 2] - ks[k] * up[2]
            z = max(pz, 0.1)
            zz[k] = z
            u = fx * px / z + cx
            us[k] = u
            vs[k] = np.int64(np.rint(fy * py / z + cy))
            anyok = anyok or (vs[k] >= 0 and vs[k] < H)
            umin = min(umin, u)
            umax = max(umax, u)
        half = np.int64(np.ceil(0.45 * fx / zt))
        u0 = max(0, np.int64(np.floor(umin)) - half)
        u1 = min(W, np.int64(np.ceil(umax)) + half + 1)
        nc = u1 - u0
        if nc < 3 or not anyok:
            continue
        tol = tol_m + 3.0 * sigma_z[q]
        reach = max(2, np.int64(np.rint(0.04 * fx / zt)))
        for k in range(K):
            v = vs[k]
            has[k] = False
            w[k] = 0.0
            cen[k] = 0.0
            if v < 0 or v >= H:
                continue
            z = zz[k]
            col = min(max(np.int64(np.rint(us[k])) - u0, 0), nc - 1)
            # nearest body pixel to the centre column within the reach, the leftmost of equals
            c0 = -1
            for d in range(0, reach + 1):
                c = col - d
                if c >= 0 and abs(np.float64(depth[v, u0 + c]) - z) < tol:
                    c0 = c
                    break
                c = col + d
                if d > 0 and c < nc and abs(np.float64(depth[v, u0 + c]) - z) < tol:
                    c0 = c
                    break
            if c0 < 0:
                continue
            lft = c0
            while lft > 0 and abs(np.float64(depth[v, u0 + lft - 1]) - z) < tol:
                lft -= 1
            rgt = c0
            while rgt < nc - 1 and abs(np.float64(depth[v, u0 + rgt + 1]) - z) < tol:
                rgt += 1
            has[k] = True
            w[k] = (rgt - lft + 1) * z / fx
            cen[k] = 0.5 * (lft + rgt) + u0
        head_ok = has[0] or has[1] or has[2] or has[3]
        if not head_ok:
            continue
        kh = -1
        best = -np.inf
        for k in range(K):
            x = w[k] if top_rows[k] else -1.0
            if x > best:
                best = x
                kh = k
        hw = w[kh]
        nw = np.inf
        anyneck = False
        for k in range(K):
            if ks[k] >= ks[kh] and ks[k] <= 0.35:
                anyneck = True
                nw = min(nw, w[k])
        if not anyneck:
            nw = hw
        sw = hw
        if any_sh:
            sw = -np.inf
            for k in range(K):
                if sh_sel[k]:
                    sw = max(sw, w[k])
        nh_ = 0
        ns_ = 0
        ch = 0.0
        cs = 0.0
        nfill = 0
        for k in range(K):
            if has[k]:
                nfill += 1
                if top_rows[k]:
                    nh_ += 1
                    ch += cen[k]  # integers and halves: exact in any order
                if sh_sel[k]:
                    ns_ += 1
                    cs += cen[k]
        ch = ch / max(nh_, 1)
        cs = cs / max(ns_, 1)
        dx = abs(cs - ch) * zt / fx if (nh_ > 0 and ns_ > 0) else 0.3
        vals[q, 0] = hw
        vals[q, 1] = nw
        vals[q, 2] = sw
        vals[q, 3] = nw / max(hw, 1e-3)
        vals[q, 4] = min(hw / max(sw, 1e-3), 5.0)
        vals[q, 5] = w[k4]
        vals[q, 6] = w[k4] / max(hw, 1e-3)
        vals[q, 7] = ks[kh]
        vals[q, 8] = dx
        vals[q, 9] = w[k40]
        vals[q, 10] = w[k55]
        vals[q, 11] = nfill / K
        done[q] = True
    return vals, done


#: Columns of :func:`leg_profile_groups`' output.
LEG_GROUP_COLUMNS = ("i_leg_w", "i_leg_min", "i_leg_runs", "i_leg_fill", "i_leg_ratio")


@numba.njit(**_NJIT)
def leg_profile_groups(depth: NDArray[np.float32], fx: float, fy: float, cx: float, cy: float,
                       bases: NDArray[np.float64], up: NDArray[np.float64], sigma_z: NDArray[np.float64],
                       shoulder_w: NDArray[np.float64], ks: NDArray[np.float64], half_m: float,
                       tol_m: float) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:  # pragma: no cover - compiled
    """:func:`pointloc.humans.shape.leg_profile` of many candidates, one at a time.

    Parameters
    ----------
    depth : (H, W) float32
        Metres, NaN unknown.
    fx, fy, cx, cy : float
        Intrinsics, pixels.
    bases : (G, 3) float64
        Candidates' centroids dropped onto the floor, camera frame, metres.
    up : (3,) float64
        The floor's unit normal.
    sigma_z, shoulder_w : (G,) float64
        Depth noise (m) and shoulder width (m, -1 unknown) of each candidate.
    ks : (K,) float64
        Heights of the rows (``np.arange(low_m, high_m + 1e-9, step_m)``), metres.
    half_m, tol_m : float
        Half window and depth tolerance, metres.

    Returns
    -------
    values : (G, 5) float64
        :data:`LEG_GROUP_COLUMNS` per candidate.
    done : (G,) bool
        False where the batch path hands the candidate to ``shape.leg_profile``.
    """
    H, W = depth.shape
    G = bases.shape[0]
    K = ks.size
    vals = np.zeros((G, 5), np.float64)
    done = np.zeros(G, np.bool_)
    zz = np.empty(K, np.float64)
    zs = np.empty(K, np.float64)
    us = np.empty(K, np.float64)
    vs = np.empty(K, np.int64)
    wsum = np.empty(K, np.float64)
    runs = np.empty(K, np.float64)
    xs = np.empty(K, np.float64)
    for q in range(G):
        zmin = np.inf
        for k in range(K):
            zz[k] = bases[q, 2] + ks[k] * up[2]
            zmin = min(zmin, zz[k])
        good = zmin > 0.1
        umin = np.inf
        umax = -np.inf
        nok = 0
        for k in range(K):
            z = zz[k] if good else 1.0
            zs[k] = z
            u = fx * (bases[q, 0] + ks[k] * up[0]) / z + cx
            us[k] = u
            vs[k] = np.int64(np.rint(fy * (bases[q, 1] + ks[k] * up[1]) / z + cy))
            if vs[k] >= 0 and vs[k] < H:
                nok += 1
            umin = min(umin, u)
            umax = max(umax, u)
        if not good or nok == 0:
            continue
        zm = _range_sum(zs, 0, K) / K
        half = np.int64(np.ceil(half_m * fx / zm))
        u0 = max(0, np.int64(np.floor(umin)) - half)
        u1 = min(W, np.int64(np.ceil(umax)) + half + 1)
        if u1 - u0 < 3:
            continue
        tol = tol_m + 3.0 * sigma_z[q]
        for k in range(K):
            wsum[k] = 0.0
            runs[k] = 0.0
            v = vs[k]
            if v < 0 or v >= H:
                continue
            z = zz[k]
            px_m = z / fx
            minpx = max(1.0, np.rint(0.03 / px_m))
            n = 0
            nr = 0
            run = 0
            for c in range(u1 - u0):
                u = u0 + c
                inb = abs(np.float64(depth[v, min(u, W - 1)]) - z) < tol and abs(u - us[k]) <= half
                if inb:
                    n += 1
                    run += 1
                else:
                    if run > 0 and run >= minpx:
                        nr += 1
                    run = 0
            if run > 0 and run >= minpx:
                nr += 1
            wsum[k] = n * px_m
            runs[k] = nr
        # medians over the rows on the image (numpy: the others sorted last as +inf)
        for j in range(2):
            src = wsum if j == 0 else runs
            for k in range(K):
                xs[k] = src[k] if (vs[k] >= 0 and vs[k] < H) else np.inf
            xs.sort()
            kk = nok // 2
            hi = xs[kk]
            lo = xs[max(kk - 1, 0)]
            vals[q, 0 if j == 0 else 2] = hi if nok % 2 == 1 else (lo + hi) / 2.0
        nfill = 0
        lmin = np.inf
        for k in range(K):
            if wsum[k] > 0 and vs[k] >= 0 and vs[k] < H:
                nfill += 1
                lmin = min(lmin, wsum[k])
        vals[q, 1] = lmin if nfill > 0 else 0.0
        vals[q, 3] = nfill / nok
        lw = vals[q, 0]
        vals[q, 4] = lw / shoulder_w[q] if shoulder_w[q] > 0 else -1.0
        done[q] = True
    return vals, done


@numba.njit(**_NJIT)
def cluster_members(labels: NDArray[np.int64], ncl: int, hz: NDArray[np.float32],
                    head_min: np.float32) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.int64]]:  # pragma: no cover - compiled
    """The voxels of the clusters reaching the head band, cluster by cluster (a stable counting
    sort: the same as ``argsort(labels, kind="stable")`` filtered by each cluster's top).

    Parameters
    ----------
    labels : (M,) int64
        Cluster per voxel, ``0 .. ncl-1``, -1 none.
    ncl : int
        Clusters.
    hz : (M,) float32
        Height of each voxel centroid, metres.
    head_min : float32
        A cluster is kept when its highest centroid is at least this high, metres.

    Returns
    -------
    members : (J,) int64
        Voxel indices, kept clusters in label order, increasing within each.
    starts, sizes : (C,) int64
        Each kept cluster's first position in ``members`` and its voxel count.
    """
    counts = np.zeros(ncl, np.int64)
    top = np.full(ncl, -np.inf, np.float32)
    for i in range(labels.size):
        c = labels[i]
        if c >= 0:
            counts[c] += 1
            if hz[i] > top[c]:
                top[c] = hz[i]
    pos = np.full(ncl, -1, np.int64)
    nk = 0
    total = 0
    for c in range(ncl):
        if counts[c] > 0 and top[c] >= head_min:
            pos[c] = total
            total += counts[c]
            nk += 1
    starts = np.empty(nk, np.int64)
    sizes = np.empty(nk, np.int64)
    k = 0
    for c in range(ncl):
        if pos[c] >= 0:
            starts[k] = pos[c]
            sizes[k] = counts[c]
            k += 1
    members = np.empty(total, np.int64)
    for i in range(labels.size):
        c = labels[i]
        if c >= 0 and pos[c] >= 0:
            members[pos[c]] = i
            pos[c] += 1
    return members, starts, sizes


@numba.njit(**_NJIT)
def share_order(sub: NDArray[np.int64], sizes: NDArray[np.int64],
                nk: int) -> tuple[NDArray[np.int64], NDArray[np.int64]]:  # pragma: no cover - compiled
    """Voxels ordered by (group, head label) share, stably, and the shares' cumulative ends.

    Parameters
    ----------
    sub : (J,) int64
        Head label of each voxel within its group (-1: none), groups consecutive.
    sizes : (C,) int64
        Voxels per group.
    nk : int
        ``sub.max() + 2``.

    Returns
    -------
    order : (J,) int64
        ``argsort(group nk + sub + 1, kind="stable")``.
    end_at : (C nk,) int64
        Cumulative counts of the share keys (``cumsum(bincount(share))``).
    """
    C = sizes.size
    cnt = np.zeros(C * nk, np.int64)
    share = np.empty(sub.size, np.int64)
    i = 0
    for g in range(C):
        for _ in range(sizes[g]):
            k = g * nk + sub[i] + 1
            share[i] = k
            cnt[k] += 1
            i += 1
    end_at = np.empty(C * nk, np.int64)
    run = 0
    for k in range(C * nk):
        run += cnt[k]
        end_at[k] = run
    pos = np.empty(C * nk, np.int64)
    for k in range(C * nk):
        pos[k] = end_at[k] - cnt[k]
    order = np.empty(sub.size, np.int64)
    for i in range(sub.size):
        k = share[i]
        order[pos[k]] = i
        pos[k] += 1
    return order, end_at


@numba.njit(**_NJIT)
def support_check(pts: NDArray[np.float32], z: NDArray[np.float32], fx: float, fy: float, cx: float, cy: float,
                  gap: float, strip_m: float) -> float:  # pragma: no cover - compiled
    """The image part of :func:`pointloc.humans.classify.support`.

    Projects the candidate's points (those with ``z > 1e-3``) to pixels, takes the 25-75 %
    columns and the rows from just below its lowest pixel down ``strip_m`` (at the median
    depth), and reports whether most of that strip's depths are nearer than the median by more
    than ``gap``.

    Parameters
    ----------
    pts : (N, 3) float32
        The candidate's voxel centroids, camera frame, metres.
    z : (H, W) float32
        The depth frame, metres, NaN unknown.
    fx, fy, cx, cy : float
        Intrinsics, pixels.
    gap, strip_m : float
        ``ShapeConfig.occluder_gap_m`` and ``ShapeConfig.support_strip_m``, metres.

    Returns
    -------
    float
        1.0 (hidden, or no evidence), 0.0 (floating), -1.0 (no point in front of the camera:
        the caller's numpy path decides).
    """
    H, W = z.shape
    n = 0
    eps = np.float32(1e-3)
    for i in range(pts.shape[0]):
        if pts[i, 2] > eps:
            n += 1
    if n == 0:
        return -1.0
    fx32, fy32, cx32, cy32 = np.float32(fx), np.float32(fy), np.float32(cx), np.float32(cy)
    u = np.empty(n, np.float64)
    zs = np.empty(n, np.float32)
    vmax = np.float32(-np.inf)
    k = 0
    for i in range(pts.shape[0]):
        pz = pts[i, 2]
        if pz > eps:
            uu = fx32 * pts[i, 0] / pz + cx32
            vv = fy32 * pts[i, 1] / pz + cy32
            u[k] = np.float64(uu)
            zs[k] = pz
            if vv > vmax:
                vmax = vv
            k += 1
    # the order statistics by selection (the values a sort gives, without sorting)
    h = n // 2
    zs = np.partition(zs, h)
    if n % 2 == 1:
        zc = np.float64(zs[h])
    else:
        zc = np.float64((zs[:h].max() + zs[h]) / np.float32(2.0))
    lims = np.empty(2, np.int64)
    for t in range(2):
        q = 25.0 if t == 0 else 75.0
        pos = q / 100.0 * (n - 1)
        i0 = min(max(int(np.floor(pos)), 0), n - 1)
        j0 = min(i0 + 1, n - 1)
        f = pos - i0
        u = np.partition(u, i0)
        a = u[i0]
        b = u[i0 + 1:].min() if j0 > i0 else a
        d = b - a
        val = b - d * (1.0 - f) if f >= 0.5 else a + d * f
        lims[t] = np.int64(np.rint(val))
    v0 = np.int64(np.ceil(vmax)) + 1
    v1 = v0 + np.int64(np.ceil(strip_m * fy / max(zc, 0.1)))
    u0 = max(0, lims[0])
    u1 = min(W, lims[1] + 1)
    v0 = max(0, v0)
    v1 = min(H, v1)
    if u1 <= u0 or v1 <= v0:
        return 1.0
    thr = np.float32(zc - gap)
    fin = 0
    near = 0
    for r in range(v0, v1):
        for c in range(u0, u1):
            x = z[r, c]
            if np.isfinite(x):
                fin += 1
                if x < thr:
                    near += 1
    if fin < 5:
        return 1.0
    return 1.0 if near / fin >= 0.5 else 0.0


@numba.njit(**_NJIT)
def floor_fit_fraction(depth: NDArray[np.float32], G: NDArray[np.float32], d: np.float32, zmax: np.float32,
                       thr: np.float32, below: np.float32) -> tuple[float, float]:  # pragma: no cover - compiled
    """``PeopleDetector._floor_fit_fraction`` on the sparse grid ``[4::8, 4::8]`` (the same values).

    Parameters
    ----------
    depth, G : (H, W) float32
        Depth (metres, NaN unknown) and height per metre of depth of every pixel.
    d : float32
        Camera height above the cached floor, metres.
    zmax : float32
        Farthest depth used, metres.
    thr, below : float32
        Inlier band ``|h| < thr`` and the "below the floor" limit ``h < below``, metres.

    Returns
    -------
    (inlier fraction, below fraction) : (float, float)
        Over the grid pixels with finite depth up to ``zmax``; (0, 0) when there are none.
    """
    H, W = depth.shape
    n = 0
    inl = 0
    low = 0
    for v in range(4, H, 8):
        for u in range(4, W, 8):
            z = depth[v, u]
            if np.isfinite(z) and z <= zmax:
                n += 1
                h = z * G[v, u] + d
                if abs(h) < thr:
                    inl += 1
                if h < below:
                    low += 1
    if n == 0:
        return 0.0, 0.0
    return inl / n, low / n


@numba.njit(**_NJIT)
def tree_decision(X: NDArray[np.float64], feature: NDArray[np.int64], threshold: NDArray[np.float64],
                  leaf: NDArray[np.float64], depth: int, base: float) -> NDArray[np.float64]:  # pragma: no cover - compiled
    """``BoostedTrees.decision``: log-odds of each row of ``X`` (the same values: every tree walked
    node by node, the leaves summed, then ``base`` added).

    Parameters
    ----------
    X : (N, K) float64
        Inputs.
    feature, threshold : (T, 2**depth - 1)
        Input index and threshold of each internal node (right when greater).
    leaf : (T, 2**depth) float64
        Leaf values.
    depth : int
        Tree depth.
    base : float
        Initial log-odds.

    Returns
    -------
    (N,) float64
    """
    N = X.shape[0]
    T = feature.shape[0]
    nint = 2 ** depth - 1
    out = np.empty(N, np.float64)
    vals = np.empty((N, T), np.float64)
    # tree by tree, the rows side by side (independent walks the CPU overlaps)
    for t in range(T):
        for i in range(N):
            node = 0
            for _ in range(depth):
                node = 2 * node + 1 + np.int64(X[i, feature[t, node]] > threshold[t, node])
            vals[i, t] = leaf[t, node - nint]
    for i in range(N):
        out[i] = base + _range_sum(vals[i], 0, T)
    return out



@numba.njit(**_NJIT)
def head_split_groups(u: NDArray[np.float64], v: NDArray[np.float64], h: NDArray[np.float64],
                      starts: NDArray[np.int64], head_min_m: float, head_max_m: float, width_m: float,
                      radius_m: float, cell_m: float, r: int) -> tuple[
        NDArray[np.int64], NDArray[np.int64], NDArray[np.int64]]:  # pragma: no cover - compiled
    """:func:`pointloc.humans.stages.head_split_groups` as loops, group by group (the same result).

    Each group's floor-plane grid (cells of ``cell_m`` from the group's lowest corner) holds the
    highest point per cell; a point is a head candidate when it is the highest of its cell, its
    cell is the highest of the ``(2 r + 1)``-cell square window around it (a separable maximum:
    the same maximum as ``cv2.dilate``) and its height is within ``[head_min_m, head_max_m]``.
    Candidates are taken highest first (ties in point order, as the stable sort), kept when at
    least ``width_m`` (``np.hypot``) from the heads kept before them, and every point of the
    group goes to its nearest head (first of equals; ``sqrt(du du + dv dv)``) within
    ``radius_m``.

    Parameters
    ----------
    u, v : (N,) float64
        Floor-plane coordinates (right, forward), metres, grouped.
    h : (N,) float64
        Heights above the floor, metres.
    starts : (G,) int64
        First point of each group (increasing, groups non-empty).
    head_min_m, head_max_m, width_m, radius_m, cell_m : float
        As for :func:`pointloc.humans.stages.head_split`, metres.
    r : int
        Half-width of the peak window, cells.

    Returns
    -------
    labels : (N,) int64
        Head per point within its group (0..K_g-1), -1 none.
    heads : (K,) int64
        Head-top point indices, group by group, highest first.
    head_group : (K,) int64
        Group of each head.
    """
    n = h.size
    ng = starts.size
    labels = np.full(n, -1, np.int64)
    heads = np.empty(n, np.int64)
    hgroup = np.empty(n, np.int64)
    nk = 0
    cflat = np.empty(n, np.int64)
    col = np.empty(n, np.int64)
    for g in range(ng):
        s = starts[g]
        e = starts[g + 1] if g + 1 < ng else n
        if e <= s:
            continue  # an empty group holds no head
        umin = u[s]
        vmin = v[s]
        for i in range(s + 1, e):
            if u[i] < umin:
                umin = u[i]
            if v[i] < vmin:
                vmin = v[i]
        # only points at head height or above can be (or block) a head: the grid holds those, in
        # the bounding box of their cells (the cells stay anchored at the group's lowest corner)
        amin = bmin = np.int64(1) << 62
        amax = bmax = -1
        nhigh = 0
        for i in range(s, e):
            if h[i] >= head_min_m:
                a = np.int64(np.floor((u[i] - umin) / cell_m))
                b = np.int64(np.floor((v[i] - vmin) / cell_m))
                cflat[i] = a
                col[i] = b
                amin = min(amin, a)
                amax = max(amax, a)
                bmin = min(bmin, b)
                bmax = max(bmax, b)
                nhigh += 1
        if nhigh == 0:
            continue
        nu = amax - amin + 1
        nv = bmax - bmin + 1
        hmap = np.full(nu * nv, -np.inf)
        for i in range(s, e):
            if h[i] >= head_min_m:
                c = (cflat[i] - amin) * nv + (col[i] - bmin)
                cflat[i] = c
                if h[i] > hmap[c]:
                    hmap[c] = h[i]
        # separable square maximum of half-width r (outside the box: no point at head height)
        rowmax = np.empty(nu * nv)
        for a in range(nu):
            for b in range(nv):
                m = -np.inf
                for bb in range(max(0, b - r), min(nv, b + r + 1)):
                    x = hmap[a * nv + bb]
                    if x > m:
                        m = x
                rowmax[a * nv + b] = m
        # candidates in point order
        nc = 0
        cand = np.empty(e - s, np.int64)
        for i in range(s, e):
            if not (h[i] >= head_min_m):
                continue
            c = cflat[i]
            hc = hmap[c]
            if h[i] != hc or not np.isfinite(hc):
                continue
            a = c // nv
            b = c - a * nv
            m = -np.inf
            for aa in range(max(0, a - r), min(nu, a + r + 1)):
                x = rowmax[aa * nv + b]
                if x > m:
                    m = x
            if hc == m and h[i] >= head_min_m and h[i] <= head_max_m:
                cand[nc] = i
                nc += 1
        if nc == 0:
            continue
        negh = np.empty(nc)
        for q in range(nc):
            negh[q] = -h[cand[q]]
        order = np.argsort(negh, kind="mergesort")
        k0 = nk
        for q in range(nc):
            i = cand[order[q]]
            ok = True
            for j in range(k0, nk):
                if not (np.hypot(u[i] - u[heads[j]], v[i] - v[heads[j]]) >= width_m):
                    ok = False
                    break
            if ok:
                heads[nk] = i
                hgroup[nk] = g
                nk += 1
        for i in range(s, e):
            best = 0
            bestd = np.inf
            for k in range(nk - k0):
                du = u[i] - u[heads[k0 + k]]
                dv = v[i] - v[heads[k0 + k]]
                dk = np.sqrt(du * du + dv * dv)
                if dk < bestd:
                    best = k
                    bestd = dk
            if bestd <= radius_m:
                labels[i] = best
    return labels, heads[:nk].copy(), hgroup[:nk].copy()


@numba.njit(**_NJIT)
def occlusion_counts(depth: NDArray[np.float32], fx: float, fy: float, cx: float, cy: float,
                     bases: NDArray[np.float64], lev: NDArray[np.float64], band: NDArray[np.int64],
                     up: NDArray[np.float64], right: NDArray[np.float64], across: NDArray[np.float64],
                     tol: NDArray[np.float64]) -> NDArray[np.float64]:  # pragma: no cover - compiled
    """The occlusion fractions of :func:`pointloc.humans.groups.occlusion_fractions` as loops.

    Sample ``(k, r, c)`` is ``(bases[k] + up lev[k, r]) + right across[c]`` (the same float64
    operations in the same order), projected with ``np.rint``; it counts when inside the image
    with ``z > 0.1``, as *front* when the depth there is below ``z - tol[k]`` and as *on* when
    otherwise at most ``z + tol[k]`` (NaN depth is neither).

    Parameters
    ----------
    depth : (H, W) float32
        Metres, NaN unknown.
    fx, fy, cx, cy : float
        Intrinsics, pixels.
    bases : (K, 3) float64
        Floor positions, camera frame, metres.
    lev : (K, R) float64
        Sample heights above the floor, metres.
    band : (K, R) int64
        Height band of each sample (0 lower, 1 middle, 2 upper).
    up, right : (3,) float64
        Floor normal and the floor's right axis (camera frame).
    across : (C,) float64
        Offsets across the view, metres.
    tol : (K,) float64
        Depth tolerance per candidate, metres.

    Returns
    -------
    (K, 8) float64
        ``front`` and ``on`` fractions of the lower, middle, upper band and overall (the order of
        :data:`pointloc.humans.groups.OCC_KEYS`), -1 for a band without samples in the image.
    """
    K, R = lev.shape
    C = across.size
    H, W = depth.shape
    out = np.empty((K, 8))
    for k in range(K):
        n = np.zeros(4)
        nf = np.zeros(4)
        no = np.zeros(4)
        for r in range(R):
            b = band[k, r]
            for c in range(C):
                x = (bases[k, 0] + up[0] * lev[k, r]) + right[0] * across[c]
                y = (bases[k, 1] + up[1] * lev[k, r]) + right[1] * across[c]
                z = (bases[k, 2] + up[2] * lev[k, r]) + right[2] * across[c]
                if not (z > 0.1):
                    continue
                u = np.rint(fx * x / z + cx)
                v = np.rint(fy * y / z + cy)
                if not (u >= 0 and u < W and v >= 0 and v < H):
                    continue
                zi = np.float64(depth[np.int64(v), np.int64(u)])
                n[b] += 1.0
                if zi < z - tol[k]:
                    nf[b] += 1.0
                elif zi <= z + tol[k]:
                    no[b] += 1.0
        n[3] = n[0] + n[1] + n[2]
        nf[3] = nf[0] + nf[1] + nf[2]
        no[3] = no[0] + no[1] + no[2]
        for j in range(4):
            if n[j] > 0:
                den = max(n[j], 1.0)
                out[k, 2 * j] = nf[j] / den
                out[k, 2 * j + 1] = no[j] / den
            else:
                out[k, 2 * j] = -1.0
                out[k, 2 * j + 1] = -1.0
    return out


@numba.njit(**_NJIT)
def torso_depth(h: NDArray[np.float64], along: NDArray[np.float64], starts: NDArray[np.int64],
                counts: NDArray[np.int64], top: NDArray[np.float64]) -> NDArray[np.float64]:  # pragma: no cover - compiled
    """Per candidate: the torso's depth extent.

    The torso is the points with ``0.45 top <= h <= 0.8 top`` (all points when fewer than 5);
    its depth is :func:`pointloc.humans.shape._extent` (nearest-rank 3rd to 97th percentile)
    of ``along`` over it, as :func:`pointloc.humans.shape.shape_features` measures it.

    Parameters
    ----------
    h, along : (N,) float64
        Heights above the floor and along-view coordinates, metres, candidates concatenated.
    starts, counts : (G,) int64
        Each candidate's first point and number of points.
    top : (G,) float64
        Head-top heights, metres.

    Returns
    -------
    (G,) float64
        Torso depth extents, metres.
    """
    G = starts.size
    depth = np.empty(G)
    nmax = 0
    for q in range(G):
        nmax = max(nmax, counts[q])
    vals = np.empty(nmax)
    for q in range(G):
        s = starts[q]
        e = s + counts[q]
        t_lo = 0.45 * top[q]
        t_hi = 0.8 * top[q]
        nt = 0
        for i in range(s, e):
            if h[i] >= t_lo and h[i] <= t_hi:
                vals[nt] = along[i]
                nt += 1
        if nt < 5:
            nt = e - s
            for i in range(s, e):
                vals[i - s] = along[i]
        if nt < 2:
            depth[q] = 0.0
            continue
        m = np.float64(nt - 1)
        i = int(np.rint(m * 3.0 / 100.0))
        j = int(np.rint(m * 97.0 / 100.0))
        depth[q] = _rank_value(vals, nt, j) - _rank_value(vals, nt, i)
    return depth


@numba.njit(**_NJIT)
def _rank_value(vals: NDArray[np.float64], n: int, k: int) -> float:  # pragma: no cover - compiled
    """The ``k``-th smallest (0-based) of ``vals[:n]``: ``np.sort(vals[:n])[k]``, found with a
    sorted buffer of the ``min(k, n - 1 - k) + 1`` extreme values (cheap for ranks near an end)."""
    low = k <= n - 1 - k
    m = (k if low else n - 1 - k) + 1
    buf = np.empty(m)
    c = 0
    for t in range(n):
        x = vals[t] if low else -vals[t]
        if c < m:
            p = c
            c += 1
        elif x < buf[m - 1]:
            p = m - 1
        else:
            continue
        while p > 0 and buf[p - 1] > x:
            buf[p] = buf[p - 1]
            p -= 1
        buf[p] = x
    return buf[m - 1] if low else -buf[m - 1]


@numba.njit(**_NJIT)
def centroids32(pts: NDArray[np.float32], starts: NDArray[np.int64],
                counts: NDArray[np.int64]) -> NDArray[np.float64]:  # pragma: no cover - compiled
    """Centroid of each group of float32 points (float64 sums).

    Parameters
    ----------
    pts : (N, 3) float32
        The groups' points, concatenated, metres.
    starts, counts : (G,) int64
        Each group's first point and number of points (non-empty).

    Returns
    -------
    (G, 3) float64
        Centroids, metres.
    """
    G = starts.size
    out = np.empty((G, 3))
    for q in range(G):
        s = starts[q]
        n = counts[q]
        a = 0.0
        b = 0.0
        c = 0.0
        for i in range(s, s + n):
            a += pts[i, 0]
            b += pts[i, 1]
            c += pts[i, 2]
        out[q, 0] = a / n
        out[q, 1] = b / n
        out[q, 2] = c / n
    return out


@numba.njit(**_NJIT)
def support_checks(pts: NDArray[np.float32], starts: NDArray[np.int64], counts: NDArray[np.int64],
                   which: NDArray[np.int64], z: NDArray[np.float32], fx: float, fy: float, cx: float, cy: float,
                   gap: float, strip_m: float) -> NDArray[np.float64]:  # pragma: no cover - compiled
    """:func:`support_check` of the groups ``which`` of concatenated candidates' points.

    Parameters
    ----------
    pts : (N, 3) float32
        The candidates' points, concatenated, camera frame, metres.
    starts, counts : (G,) int64
        Each candidate's first point and number of points.
    which : (M,) int64
        The candidates to check.
    z, fx, fy, cx, cy, gap, strip_m
        As for :func:`support_check`.

    Returns
    -------
    (M,) float64
        :func:`support_check` of each candidate in ``which``.
    """
    out = np.empty(which.size)
    for t in range(which.size):
        q = which[t]
        s = starts[q]
        out[t] = support_check(pts[s:s + counts[q]], z, fx, fy, cx, cy, gap, strip_m)
    return out


@numba.njit(**_NJIT)
def neighbours(f: NDArray[np.float64], near_m: float, far_m: float) -> NDArray[np.float64]:  # pragma: no cover - compiled
    """The neighbour measures of :func:`pointloc.humans.groups.neighbour_measures` from the heads'
    floor-frame coordinates (the same values: ``np.hypot`` distances, the first nearest).

    Parameters
    ----------
    f : (K, 3) float64
        Heads in the floor frame (right, forward, up - d), metres, ``K >= 2``.
    near_m, far_m : float
        Counting radius and "no neighbour" distance, metres.

    Returns
    -------
    (K, 4) float64
        ``n_dist_m``, ``n_dh_m``, ``n_front_m``, ``n_count``.
    """
    k = f.shape[0]
    out = np.zeros((k, 4))
    for i in range(k):
        best = np.inf
        j = 0
        cnt = 0
        for t in range(k):
            if t == i:
                continue
            d = np.hypot(f[i, 0] - f[t, 0], f[i, 1] - f[t, 1])
            if d < best:
                best = d
                j = t
            if d <= near_m:
                cnt += 1
        out[i, 0] = min(best, far_m)
        if best > far_m:
            out[i, 1] = 0.0
            out[i, 2] = 0.0
        else:
            out[i, 1] = f[j, 2] - f[i, 2]
            out[i, 2] = np.hypot(f[i, 0], f[i, 1]) - np.hypot(f[j, 0], f[j, 1])
        out[i, 3] = cnt
    return out

def warm_up() -> None:
    """Compile (or load from the cache) every kernel by running it on a tiny input."""
    z = np.ones((2, 2), np.float32)
    k = np.zeros(2, np.float32)
    organized_points(z, k, k, np.empty((2, 2, 3), np.float32))
    zf = z.ravel()
    f32 = np.float32
    xk, yk, hk = np.empty(4, np.float32), np.empty(4, np.float32), np.empty(4, np.float32)
    cell, key = np.empty(4, np.int32), np.empty(4, np.int32)
    m = band_floor_points(zf, zf, zf, zf, f32(0.0), f32(0.0), f32(2.0), f32(6.0), f32(-1.0), f32(-1.0), f32(0.0),
                          f32(20.0), 3, 3, xk, yk, hk, cell, key)
    cell[:m] = 0
    key[:m] = 0
    wall, rises = np.zeros(1, np.bool_), np.zeros(1, np.bool_)
    m = wall_filter(cell, key, xk, yk, hk, m, f32(2.4), True, f32(2.0), True, f32(2.4), wall, rises)
    table = np.full(8, -1, np.int32)
    uniq, _, _ = voxelize(key, xk, yk, hk, m, table)
    voxel_components(uniq, 4, 2, 1)
    voxel_components(uniq, 4, 2, 1, 3)
    cell_components(uniq, np.zeros(uniq.size, np.int64), 1, 1, table)
    join_fragments(uniq, voxel_components(uniq, 4, 2, 1), 1, 1, 1, 10, table)
    size_rank(np.zeros(2, np.int64), 1, 1, 10)
    cluster_members(np.zeros(2, np.int64), 1, np.ones(2, np.float32), np.float32(1.0))
    share_order(np.zeros(2, np.int64), np.full(1, 2), 2)
    tree_decision(np.zeros((1, 1)), np.zeros((1, 1), np.int64), np.zeros((1, 1)), np.zeros((1, 2)), 1, 0.0)
    floor_fit_fraction(np.ones((9, 9), np.float32), np.ones((9, 9), np.float32), np.float32(0.0), np.float32(4.0),
                       np.float32(0.06), np.float32(-0.18))
    support_check(np.ones((3, 3), np.float32), np.ones((8, 8), np.float32), 5.0, 5.0, 3.5, 3.5, 0.3, 0.3)
    hh = np.linspace(0.0, 1.8, 12)
    shape_groups(hh, hh.copy(), np.arange(12), np.zeros(1, np.int64), np.full(1, 12), np.full(1, 1.8),
                 np.full(1, 15), 0.05)
    profile_groups(hh, hh.copy(), np.zeros(1, np.int64), np.full(1, 12), np.full(1, 1.8), 0.05, 25)
    dep = np.full((8, 8), 2.0, np.float32)
    up = np.array([0.0, -1.0, 0.0])
    hd = np.array([[0.0, 0.0, 2.0]])
    one = np.full(1, 0.01)
    image_profile_groups(dep, 5.0, 5.0, 3.5, 3.5, hd, up, one, np.arange(0.0, 0.61, 0.02), 0.3)
    leg_profile_groups(dep, 5.0, 5.0, 3.5, 3.5, hd, up, one, one, np.arange(0.3, 0.91, 0.05), 0.35, 0.3)
    hs = np.array([1.7, 1.6, 0.9, 1.75])
    head_split_groups(hs, hs.copy(), hs.copy(), np.array([0, 2]), 1.3, 2.3, 0.3, 0.35, 0.05, 2)
    occlusion_counts(dep, 5.0, 5.0, 3.5, 3.5, hd, np.full((1, 2), 0.5), np.zeros((1, 2), np.int64), up,
                     np.array([1.0, 0.0, 0.0]), np.array([-0.1, 0.1]), one)
    torso_depth(hh, hh.copy(), np.zeros(1, np.int64), np.full(1, 12), np.full(1, 1.8))
    centroids32(np.ones((3, 3), np.float32), np.zeros(1, np.int64), np.full(1, 3))
    support_checks(np.ones((3, 3), np.float32), np.zeros(1, np.int64), np.full(1, 3), np.zeros(1, np.int64),
                   np.ones((8, 8), np.float32), 5.0, 5.0, 3.5, 3.5, 0.3, 0.3)
    neighbours(np.ones((2, 3)), 0.8, 3.0)
    mask_depth_edges(dep, 0.06, np.empty_like(dep))
    _warm_up_glue()


@numba.njit(**_NJIT)
def mask_depth_edges(z: NDArray[np.float32], ratio: float, out: NDArray[np.float32]) -> None:  # pragma: no cover - compiled
    """:func:`pointloc.humans.stages.mask_depth_edges` in one pass over the rows, into ``out``.

    The 3x3 max and min of the valid depths (``0 < z < inf``; others count as -inf / +inf)
    come from the rows' 3-wide max and min, kept for three rows at a time (branch-free
    selects, which LLVM vectorises); a valid pixel whose neighbourhood spans more than
    ``float32(ratio) * z`` becomes NaN, every other pixel is copied.

    Parameters
    ----------
    z : (H, W) float32
        Depth, metres (NaN, inf, 0 and negative: unknown).
    ratio : float
        Largest spread of the neighbourhood as a fraction of the depth.
    out : (H, W) float32
        Receives the masked depth (not ``z`` itself).
    """
    H, W = z.shape
    r = np.float32(ratio)
    ninf = np.float32(-np.inf)
    pinf = np.float32(np.inf)
    nan = np.float32(np.nan)
    hmax = np.empty((3, W), np.float32)
    hmin = np.empty((3, W), np.float32)
    a = np.empty(W + 2, np.float32)  # one row, valid depths or -inf, padded with -inf
    b = np.empty(W + 2, np.float32)  # the same with +inf
    a[0] = ninf
    a[W + 1] = ninf
    b[0] = pinf
    b[W + 1] = pinf
    for i in range(-1, H):
        n = i + 1
        if n < H:  # the 3-wide max / min of row n into slot n % 3
            zr = z[n]
            for j in range(W):
                v = zr[j]
                ok = (v > 0) & (v < pinf)
                a[j + 1] = v if ok else ninf
                b[j + 1] = v if ok else pinf
            hm = hmax[n % 3]
            hn = hmin[n % 3]
            for j in range(W):
                x = a[j]
                y = a[j + 1]
                w = a[j + 2]
                x = x if x > y else y
                hm[j] = x if x > w else w
                x = b[j]
                y = b[j + 1]
                w = b[j + 2]
                x = x if x < y else y
                hn[j] = x if x < w else w
        if i < 0:
            continue
        s1 = i % 3
        s0 = (i - 1) % 3 if i > 0 else s1
        s2 = (i + 1) % 3 if i + 1 < H else s1
        h0 = hmax[s0]
        h1 = hmax[s1]
        h2 = hmax[s2]
        l0 = hmin[s0]
        l1 = hmin[s1]
        l2 = hmin[s2]
        zr = z[i]
        orow = out[i]
        for j in range(W):
            x = h0[j]
            y = h1[j]
            w = h2[j]
            x = x if x > y else y
            mx = x if x > w else w
            x = l0[j]
            y = l1[j]
            w = l2[j]
            x = x if x < y else y
            mn = x if x < w else w
            v = zr[j]
            edge = (v > 0) & (v < pinf) & (mx - mn > r * v)
            orow[j] = nan if edge else v


@numba.njit(**_NJIT)
def shape_axes(F: NDArray[np.float64], starts: NDArray[np.int64],
               counts: NDArray[np.int64]) -> tuple[NDArray[np.float64], NDArray[np.float64],
                                                   NDArray[np.float64]]:  # pragma: no cover - compiled
    """The per-candidate axes of :func:`pointloc.humans.shape.shape_features` in one pass:
    each candidate's floor-plane centroid (sums in point order), its range ``np.hypot``, the
    along (``v``) and across (``w``) directions, every point's across and along coordinates as
    the numpy matrix-vector products ``F[s:e, :2] @ w`` take them.

    Parameters
    ----------
    F : (N, 3) float64
        The candidates' points in the floor frame, concatenated.
    starts, counts : (G,) int64
        Each candidate's first point and number of points (non-empty).

    Returns
    -------
    across, along : (N,) float64
    ranges : (G,) float64
        Horizontal distance of each candidate's centroid from the camera, metres.
    """
    G = starts.size
    N = F.shape[0]
    across = np.empty(N)
    along = np.empty(N)
    ranges = np.empty(G)
    for q in range(G):
        s = starts[q]
        n = counts[q]
        a = 0.0
        b = 0.0
        for i in range(s, s + n):
            a += F[i, 0]
            b += F[i, 1]
        c0 = a / n
        c1 = b / n
        r = np.hypot(c0, c1)
        ranges[q] = r
        if r > 1e-6:
            v0 = c0 / r
            v1 = c1 / r
        else:
            v0 = 0.0
            v1 = 1.0
        w0 = -v1
        w1 = v0
        for i in range(s, s + n):
            across[i] = F[i, 0] * w0 + F[i, 1] * w1
            along[i] = F[i, 0] * v0 + F[i, 1] * v1
    return across, along, ranges


@numba.njit(**_NJIT)
def group_order(flat_order: NDArray[np.int64], starts: NDArray[np.int64],
                counts: NDArray[np.int64]) -> NDArray[np.int64]:  # pragma: no cover - compiled
    """Each group's indices in the order of ``flat_order`` (a sort of all groups' values at
    once): a stable partition by group, so every group's points come out sorted by value.

    Parameters
    ----------
    flat_order : (N,) int64
        ``np.argsort`` of the concatenated values.
    starts, counts : (G,) int64
        Each group's first index and size.

    Returns
    -------
    (N,) int64
        Global indices, group by group, each group's in increasing value.
    """
    G = starts.size
    N = flat_order.size
    grp = np.empty(N, np.int64)
    for q in range(G):
        for i in range(starts[q], starts[q] + counts[q]):
            grp[i] = q
    fill = starts.copy()
    out = np.empty(N, np.int64)
    for k in range(N):
        i = flat_order[k]
        q = grp[i]
        out[fill[q]] = i
        fill[q] += 1
    return out


@numba.njit(**_NJIT)
def shape_matrix(h: NDArray[np.float64], across: NDArray[np.float64], along: NDArray[np.float64],
                 flat_order: NDArray[np.int64], starts: NDArray[np.int64], counts: NDArray[np.int64],
                 top: NDArray[np.float64], ranges: NDArray[np.float64], cell: float,
                 rows_full: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:  # pragma: no cover - compiled
    """The rows of :func:`pointloc.humans.shape.shape_feature_matrix` in one call: the torso
    depths (:func:`torso_depth`), the grouped measures (:func:`shape_groups`), the silhouette
    profiles (:func:`profile_groups`) and the ratios of ``shape._shape_features_grouped``, with
    the same float operations.

    Parameters
    ----------
    h, across, along : (N,) float64
        The candidates' heights above the floor, across- and along-view coordinates, metres.
    flat_order : (N,) int64
        ``np.argsort(across)`` (all candidates at once).
    starts, counts : (G,) int64
        Each candidate's first point and number of points.
    top, ranges : (G,) float64
        Head-top heights and horizontal ranges, metres.
    cell : float
        Voxel edge, metres.
    rows_full : int
        Profile rows (``int(1.2 / cell) + 1``).

    Returns
    -------
    M : (G, 17 + 22) float64
        ``shape._BATCH_KEYS`` then :data:`PROFILE_GROUP_COLUMNS`; the ``spread_m`` column
        (7) is left for the caller (``np.add.reduceat`` of ``sq``).
    sq : (N,) float64
        ``(across - median across of its candidate) ** 2``.
    """
    G = starts.size
    oa = group_order(flat_order, starts, counts)
    depth = torso_depth(h, along, starts, counts, top)
    ns = np.empty(G, np.int64)
    for q in range(G):
        lo_s = min(0.5, 0.3 * top[q])
        ns[q] = np.int64(max(np.ceil((top[q] - lo_s) / 0.10), 0.0))
    SG = shape_groups(h, across, oa, starts, counts, top, ns, cell)
    PG = profile_groups(across, h, starts, counts, top, cell, rows_full)
    M = np.empty((G, 17 + PG.shape[1]))
    sq = np.empty(across.size)
    for q in range(G):
        med = SG[q, 11]
        for i in range(starts[q], starts[q] + counts[q]):
            d = across[i] - med
            sq[i] = d * d
        width, head_w, sh_w, coverage, fill = SG[q, 0], SG[q, 1], SG[q, 2], SG[q, 3], SG[q, 4]
        top_w, cap_w, leg_w, torso_w = SG[q, 5], SG[q, 6], SG[q, 7], SG[q, 8]
        M[q, 0] = top[q]
        M[q, 1] = width
        M[q, 2] = depth[q]
        M[q, 3] = head_w
        M[q, 4] = sh_w
        M[q, 5] = head_w / max(sh_w, 1e-6)
        M[q, 6] = coverage
        M[q, 7] = 0.0
        M[q, 8] = fill
        M[q, 9] = SG[q, 12]
        M[q, 10] = top_w / cap_w if np.isfinite(top_w) and np.isfinite(cap_w) else 1.0
        M[q, 11] = leg_w / torso_w if np.isfinite(leg_w) and np.isfinite(torso_w) else 0.6
        M[q, 12] = leg_w if np.isfinite(leg_w) else 0.2
        M[q, 13] = np.float64(np.int64(SG[q, 9]))
        M[q, 14] = SG[q, 10]
        M[q, 15] = ranges[q]
        M[q, 16] = np.float64(counts[q])
        for k in range(PG.shape[1]):
            M[q, 17 + k] = PG[q, k]
    return M, sq


@numba.njit(**_NJIT)
def score_minima(E: NDArray[np.float64], support: NDArray[np.float64]) -> tuple[
        NDArray[np.float64], NDArray[np.float64]]:  # pragma: no cover - compiled
    """The checks and confidence of :func:`pointloc.humans.shape.shape_score` from its logistic
    steps: Python's ``min`` of each check's steps and of all checks (the first of the smallest,
    as ``shape._first_min``).

    Parameters
    ----------
    E : (G, 12) float64
        The steps in :data:`pointloc.humans.shape.SCORE_STEPS` order.
    support : (G,) float64

    Returns
    -------
    checks : (G, 9) float64
        :data:`pointloc.humans.shape.SCORE_CHECKS` order.
    conf : (G,) float64
    """
    G = E.shape[0]
    checks = np.empty((G, 9))
    conf = np.empty(G)
    for q in range(G):
        w = E[q, 0]
        if E[q, 1] < w:
            w = E[q, 1]
        hd = E[q, 3]
        if E[q, 4] < hd:
            hd = E[q, 4]
        if E[q, 5] < hd:
            hd = E[q, 5]
        hs = E[q, 9]
        if E[q, 10] < hs:
            hs = E[q, 10]
        checks[q, 0] = w
        checks[q, 1] = E[q, 2]
        checks[q, 2] = hd
        checks[q, 3] = E[q, 6]
        checks[q, 4] = E[q, 7]
        checks[q, 5] = E[q, 8]
        checks[q, 6] = hs
        checks[q, 7] = E[q, 11]
        checks[q, 8] = support[q]
        m = checks[q, 0]
        for k in range(1, 9):
            if checks[q, k] < m:
                m = checks[q, k]
        conf[q] = m
    return checks, conf


@numba.njit(**_NJIT)
def gather_members(f: NDArray[np.float32], members: NDArray[np.int64]) -> tuple[
        NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:  # pragma: no cover - compiled
    """``f.take(members, axis=0).astype(np.float64)`` and its three columns as contiguous arrays.

    Parameters
    ----------
    f : (M, 3) float32
        Voxel centroids in the floor frame (right, forward, height), metres.
    members : (J,) int64
        Voxels to take.

    Returns
    -------
    fc : (J, 3) float64
    u, v, h : (J,) float64
        Its columns.
    """
    J = members.size
    fc = np.empty((J, 3))
    u = np.empty(J)
    v = np.empty(J)
    h = np.empty(J)
    for k in range(J):
        i = members[k]
        a = np.float64(f[i, 0])
        b = np.float64(f[i, 1])
        c = np.float64(f[i, 2])
        fc[k, 0] = a
        fc[k, 1] = b
        fc[k, 2] = c
        u[k] = a
        v[k] = b
        h[k] = c
    return fc, u, v, h


@numba.njit(**_NJIT)
def share_segments(order: NDArray[np.int64], end_at: NDArray[np.int64], head_group: NDArray[np.int64], nk: int,
                   min_voxels: int) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.int64]]:  # pragma: no cover - compiled
    """The heads' shares of :meth:`pointloc.humans.floorgrid.FloorGrid.candidates` (from
    :func:`share_order`): each head's voxels are ``order[end_at[k - 1]:end_at[k]]`` with
    ``k = group * nk + rank + 1`` (``rank`` its place among its group's heads); the heads with at
    least ``min_voxels`` are kept.

    Returns
    -------
    heads : (S,) int64
        The kept heads (indices into ``head_group``), in order.
    sizes : (S,) int64
        Their voxel counts.
    idx : (sum sizes,) int64
        Their voxels, head after head.
    """
    K = head_group.size
    keep = np.empty(K, np.int64)
    sizes = np.empty(K, np.int64)
    lo = np.empty(K, np.int64)
    S = 0
    total = 0
    rk = 0
    for j in range(K):
        if j > 0 and head_group[j] == head_group[j - 1]:
            rk += 1
        else:
            rk = 0
        sk = head_group[j] * nk + rk + 1
        a = end_at[sk - 1]
        b = end_at[sk]
        if b - a >= min_voxels:
            keep[S] = j
            sizes[S] = b - a
            lo[S] = a
            S += 1
            total += b - a
    idx = np.empty(total, np.int64)
    o = 0
    for t in range(S):
        for k in range(sizes[t]):
            idx[o + k] = order[lo[t] + k]
        o += sizes[t]
    return keep[:S].copy(), sizes[:S].copy(), idx


def _warm_up_glue() -> None:
    shape_axes(np.ones((3, 3)), np.zeros(1, np.int64), np.full(1, 3))
    group_order(np.arange(3), np.zeros(1, np.int64), np.full(1, 3))
    hh = np.linspace(0.0, 1.8, 12)
    shape_matrix(hh, hh.copy(), hh.copy(), np.arange(12), np.zeros(1, np.int64), np.full(1, 12), np.full(1, 1.8),
                 np.ones(1), 0.05, 25)
    score_minima(np.ones((1, 12)), np.ones(1))
    gather_members(np.ones((3, 3), np.float32), np.arange(3))
    share_segments(np.arange(3), np.arange(3), np.zeros(1, np.int64), 2, 1)
