"""Numba kernels of the frame stages of chapter 6: conversion, depth-step mask, the floor
grid's band, walls, voxels, components, clusters and head split (see
:mod:`pointloc.humans.kernels`; each kernel's numpy reference is named in
:data:`pointloc.humans.reference.REFERENCES`)."""
from __future__ import annotations

import numba
import numpy as np
from numpy.typing import NDArray

__all__ = ["organized_points", "band_floor_points", "wall_filter", "voxelize", "voxel_components", "cell_components", "size_rank", "join_fragments", "floor_fit_fraction", "mask_depth_edges"]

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
    (int32 keys) into preallocated buffers (the same values): one vectorised pass for the
    heights and the keep mask, one over the kept pixels (a quarter of a D435 frame).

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
    hb = np.empty(n, np.float32)
    kb = np.empty(n, np.uint8)
    for i in range(n):  # heights and the keep mask of every pixel (branch-free: vectorised)
        zi = z[i]
        h = zi * G[i]
        h = h + d
        hb[i] = h
        kb[i] = (h >= lo_h) & (h <= hi_h) & (zi <= zc) & (zi > 0)
    nyi = np.int32(ny)
    nhi = np.int32(nh)
    m = 0
    for i in range(n):  # the kept pixels (they come in runs: a well-predicted branch)
        if kb[i]:
            zi = z[i]
            x = zi * R[i]
            y = zi * F[i]
            c = np.int32((x - x0) * inv) * nyi + np.int32((y - y0) * inv)
            xk[m] = x
            yk[m] = y
            hk[m] = hb[i]
            cell[m] = c
            key[m] = np.int32((hb[i] - h0) * inv) + np.int32(1) + c * nhi
            m += 1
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
