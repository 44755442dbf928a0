"""Numba kernels of the per-frame people chain (chapter 6).

Each kernel is one stage of :meth:`pointloc.humans.floorgrid.FloorGrid.candidates` (or the
whole-frame conversion of :func:`pointloc.humans.stages.depth_to_points`) written as plain
loops over the pixels or points, so that a stage costs one pass over its data instead of a
dozen numpy passes and temporaries. Every kernel returns *exactly* what the numpy version in
:mod:`pointloc.humans.fastgrid` / :mod:`pointloc.humans.stages` returns: the same float32
operations in the same order (no fast-math, so no fused multiply-adds or reassociation), the
same float64 sums in point order (as ``np.bincount`` takes them) and the same numbering of
voxels and components; ``tests/test_humans_speed.py`` checks each against its numpy twin.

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
    "band_pixels",
    "floor_points",
    "wall_filter",
    "voxelize",
    "voxel_components",
    "cell_components",
    "size_rank",
    "join_fragments",
    "shape_groups",
    "warm_up",
]

_NJIT = dict(cache=True, nogil=True, boundscheck=False)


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
def band_pixels(z: NDArray[np.float32], G: NDArray[np.float32], d: np.float32, lo_h: np.float32,
                hi_h: np.float32, zc: np.float32, idx: NDArray[np.int32], zk: NDArray[np.float32],
                hk: NDArray[np.float32]) -> int:  # pragma: no cover - compiled
    """:func:`pointloc.humans.fastgrid.band_pixels` into preallocated buffers.

    Parameters
    ----------
    z, G : (N,) float32
        Depth (metres, NaN unknown) and height per metre of depth of every pixel.
    d, lo_h, hi_h, zc : float32
        Camera height, height band and cut-off, metres.
    idx : (N,) int32
        Out: flat indices of the kept pixels, increasing (first ``m``).
    zk, hk : (N,) float32
        Out: their depth and height above the floor, metres (first ``m``).

    Returns
    -------
    int
        ``m``, the pixels kept: ``lo_h <= z G + d <= hi_h`` (float32) and ``0 < z <= zc``.
    """
    m = 0
    for i in range(z.size):  # branch-free compaction: always write, advance when kept
        zi = z[i]
        h = zi * G[i]
        h = h + d
        idx[m] = i
        zk[m] = zi
        hk[m] = h
        m += (h >= lo_h) & (h <= hi_h) & (zi <= zc) & (zi > 0)
    return m


@numba.njit(**_NJIT)
def floor_points(idx: NDArray[np.int32], zk: NDArray[np.float32], hk: NDArray[np.float32], m: int,
                 R: NDArray[np.float32], F: NDArray[np.float32], x0: np.float32, y0: np.float32,
                 h0: np.float32, inv: np.float32, ny: int, nh: int, xk: NDArray[np.float32],
                 yk: NDArray[np.float32], cell: NDArray[np.int32],
                 key: NDArray[np.int32]) -> None:  # pragma: no cover - compiled
    """:func:`pointloc.humans.fastgrid.floor_points` (int32 keys) of the first ``m`` kept pixels.

    ``xk = z R``, ``yk = z F``; cell ``int((xk - x0) inv) ny + int((yk - y0) inv)``; key
    ``cell nh + int((hk - h0) inv) + 1`` (float32 arithmetic, truncation toward zero, as
    numpy's ``astype``). Outputs are written into ``xk``, ``yk``, ``cell``, ``key``.
    """
    for j in range(m):
        i = idx[j]
        z = zk[j]
        x = z * R[i]
        y = z * F[i]
        xk[j] = x
        yk[j] = y
        c = np.int32((x - x0) * inv) * np.int32(ny) + np.int32((y - y0) * inv)
        cell[j] = c
        key[j] = np.int32((hk[j] - h0) * inv) + np.int32(1) + c * np.int32(nh)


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
    uniq = np.sort(sc["first"][:v])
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
def voxel_components(keys: NDArray[np.int64], sx: int, sy: int, sz: int) -> NDArray[np.int64]:  # pragma: no cover - compiled
    """26-connected components of occupied voxels, numbered by their first voxel.

    The same labels as :func:`pointloc.humans.stages.grid_clusters` before its size
    relabelling (and scipy's ``connected_components``). The voxels are first joined into
    vertical segments (runs of keys ``sz`` apart); two segments in neighbouring columns touch
    under 26-connectivity when their height intervals, one widened by a voxel, overlap. The
    segments are in key order, so for each of the 4 forward neighbouring columns
    (``dx sx + dy sy``) one pointer walks the segments alongside and every touching pair is
    joined by union-find, each component's root its smallest segment (= its first voxel).

    Parameters
    ----------
    keys : (M,) int64
        Sorted unique voxel keys; the grid leaves room for +-1 steps along every axis (keys
        never wrap into another column).
    sx, sy, sz : int
        Key steps of one voxel along x, y, z (``sz`` smaller than any column step).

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
                a = _find(parent, s)
                b = _find(parent, q)
                if a != b:
                    if a < b:
                        parent[b] = a
                    else:
                        parent[a] = b
                q += 1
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
                a = _find(parent, r)
                b = _find(parent, q)
                if a != b:
                    if a < b:
                        parent[b] = a
                    else:
                        parent[a] = b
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


@numba.njit(**_NJIT)
def _band_width(h: NDArray[np.float64], across: NDArray[np.float64], s: int, e: int, lo: float, hi: float,
                cell: float) -> float:  # pragma: no cover - compiled
    mx = -np.inf
    mn = np.inf
    c = 0
    for i in range(s, e):
        if h[i] >= lo and h[i] <= hi:
            c += 1
            a = across[i]
            if a > mx:
                mx = a
            if a < mn:
                mn = a
    if c >= 2:
        return mx - mn + cell
    return np.nan


#: Columns of :func:`shape_groups`' output.
SHAPE_GROUP_COLUMNS = ("width", "head_w", "sh_w", "coverage", "fill", "top_w", "cap_w", "leg_w", "torso_w",
                       "hcnt", "head_offset", "med_a", "low_m")


@numba.njit(**_NJIT)
def shape_groups(h: NDArray[np.float64], across: NDArray[np.float64], order: NDArray[np.int64],
                 starts: NDArray[np.int64], counts: NDArray[np.int64], top: NDArray[np.float64],
                 ns: NDArray[np.int64], cell: float) -> NDArray[np.float64]:  # pragma: no cover - compiled
    """The grouped measures of :func:`pointloc.humans.shape.shape_features_batch`, candidate by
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
    for q in range(G):
        s = starts[q]
        n = counts[q]
        e = s + n
        tq = top[q]
        t_lo = 0.45 * tq
        t_hi = 0.8 * tq
        ntorso = 0
        for i in range(s, e):
            if h[i] >= t_lo and h[i] <= t_hi:
                ntorso += 1
        few = ntorso < 5
        hb = tq - 0.18
        s_lo = tq - 0.45
        s_hi = tq - 0.28
        tc = 0
        hc = 0
        for p in range(n):
            i = order[s + p]
            a = across[i]
            sa[p] = a
            hi_ = h[i]
            if few or (hi_ >= t_lo and hi_ <= t_hi):
                tv[tc] = a
                tc += 1
            if hi_ >= hb:
                hv[hc] = a
                hc += 1
        width = _nearest_rank_extent(tv, 0, tc, 3.0, 97.0) + cell
        # head and shoulder bands: extremes and counts
        hmax, hmin, smax, smin = -np.inf, np.inf, -np.inf, np.inf
        scnt = 0
        low = np.inf
        for i in range(s, e):
            hi_ = h[i]
            a = across[i]
            if hi_ < low:
                low = hi_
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
        head_w = (hmax - hmin if hc >= 2 else 0.0) + cell
        sh_w = (smax - smin if scnt >= 2 else 0.0) + cell
        if scnt == 0:
            sh_w = head_w
        # coverage: occupied 10 cm slices from min(0.5, 0.3 top) to the top
        lo_s = min(0.5, 0.3 * tq)
        nsq = ns[q]
        occ = np.zeros(max(nsq, 1), np.bool_)
        for i in range(s, e):
            if h[i] >= lo_s:
                k = int(np.floor((h[i] - lo_s) / 0.10))
                if k >= 0 and k < nsq:
                    occ[k] = True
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
        out[q, 5] = _band_width(h, across, s, e, tq - 0.06, tq, cell)
        out[q, 6] = _band_width(h, across, s, e, tq - 0.22, tq - 0.10, cell)
        out[q, 7] = _band_width(h, across, s, e, 0.25, 0.55, cell)
        out[q, 8] = _band_width(h, across, s, e, t_lo, t_hi, cell)
        out[q, 9] = hc
        out[q, 10] = abs(_median_sorted(hv, 0, hc) - _median_sorted(tv, 0, tc)) if hc > 0 else 1.0
        out[q, 11] = _median_sorted(sa, 0, n)
        out[q, 12] = low
    return out


def warm_up() -> None:
    """Compile (or load from the cache) every kernel by running it on a tiny input."""
    z = np.ones((2, 2), np.float32)
    k = np.zeros(2, np.float32)
    organized_points(z, k, k, np.empty((2, 2, 3), np.float32))
    zf = z.ravel()
    idx = np.empty(4, np.int32)
    zk = np.empty(4, np.float32)
    hk = np.empty(4, np.float32)
    f32 = np.float32
    m = band_pixels(zf, zf, f32(0.0), f32(0.0), f32(2.0), f32(6.0), idx, zk, hk)
    xk, yk = np.empty(4, np.float32), np.empty(4, np.float32)
    cell, key = np.empty(4, np.int32), np.empty(4, np.int32)
    floor_points(idx, zk, hk, m, zf, zf, f32(-1.0), f32(-1.0), f32(0.0), f32(20.0), 3, 3, xk, yk, cell, key)
    cell[:m] = 0
    key[:m] = 0
    wall, rises = np.zeros(1, np.bool_), np.zeros(1, np.bool_)
    m = wall_filter(cell, key, xk, yk, hk, m, f32(2.4), True, f32(2.0), True, f32(2.4), wall, rises)
    table = np.full(8, -1, np.int32)
    uniq, _, _ = voxelize(key, xk, yk, hk, m, table)
    voxel_components(uniq, 4, 2, 1)
    cell_components(uniq, np.zeros(uniq.size, np.int64), 1, 1, table)
    join_fragments(uniq, voxel_components(uniq, 4, 2, 1), 1, 1, 1, 10, table)
    size_rank(np.zeros(2, np.int64), 1, 1, 10)
    hh = np.linspace(0.0, 1.8, 12)
    shape_groups(hh, hh.copy(), np.arange(12), np.zeros(1, np.int64), np.full(1, 12), np.full(1, 1.8),
                 np.full(1, 15), 0.05)
