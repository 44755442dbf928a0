"""Numba kernels of chapter 6's head sub-clusters: the clusters' members, the head split of
all clusters in one pass (:func:`head_split_groups`, in small compiled steps) and each head's
share of its cluster (see :mod:`pointloc.humans.kernels`; each kernel's numpy reference is named
in :data:`pointloc.humans.reference.REFERENCES`)."""
from __future__ import annotations

import numba
import numpy as np
from numpy.typing import NDArray

__all__ = ["cluster_members", "gather_members", "head_split_groups", "share_order", "share_segments"]

_NJIT = dict(cache=True, nogil=True, boundscheck=False, error_model="numpy")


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
        cand = _peak_candidates(u, v, h, s, e, head_min_m, head_max_m, cell_m, r, cflat, col)
        if cand.size == 0:
            continue
        k0 = nk
        nk = _keep_heads(u, v, h, cand, width_m, g, heads, hgroup, nk)
        _nearest_heads(u, v, s, e, heads[k0:nk], radius_m, labels)
    return labels, heads[:nk].copy(), hgroup[:nk].copy()


@numba.njit(**_NJIT)
def _height_map(u: NDArray[np.float64], v: NDArray[np.float64], h: NDArray[np.float64], s: int, e: int,
                head_min_m: float, cell_m: float, cflat: NDArray[np.int64],
                col: NDArray[np.int64]) -> tuple[NDArray[np.float64], int, int]:  # pragma: no cover - compiled
    """The highest point per floor cell of the group's points ``s:e`` at head height or above
    (cells of ``cell_m`` anchored at the group's lowest corner, in the bounding box of those
    points' cells): ``(hmap (nu nv,), nu, nv)``; ``cflat[i]`` is then point i's cell (nu = 0:
    no point at head height)."""
    umin = u[s]
    vmin = v[s]
    for i in range(s + 1, e):
        if u[i] < umin:
            umin = u[i]
        if v[i] < vmin:
            vmin = v[i]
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
        return np.empty(0), 0, 0
    nu = amax - amin + 1
    nv = bmax - bmin + 1
    hmap = np.full(nu * nv, -np.inf)
    for i in range(s, e):
        if h[i] >= head_min_m:
            c = (cflat[i] - amin) * nv + (col[i] - bmin)
            cflat[i] = c
            if h[i] > hmap[c]:
                hmap[c] = h[i]
    return hmap, nu, nv


@numba.njit(**_NJIT)
def _peak_candidates(u: NDArray[np.float64], v: NDArray[np.float64], h: NDArray[np.float64], s: int, e: int,
                     head_min_m: float, head_max_m: float, cell_m: float, r: int, cflat: NDArray[np.int64],
                     col: NDArray[np.int64]) -> NDArray[np.int64]:  # pragma: no cover - compiled
    """The group's head candidates in point order: the highest point of its cell, the cell the
    highest of the ``(2 r + 1)``-cell window around it (a separable maximum; outside the box no
    point is at head height), within ``[head_min_m, head_max_m]``."""
    hmap, nu, nv = _height_map(u, v, h, s, e, head_min_m, cell_m, cflat, col)
    if nu == 0:
        return np.empty(0, np.int64)
    rowmax = np.empty(nu * nv)
    for a in range(nu):
        for b in range(nv):
            m = -np.inf
            for bb in range(max(0, b - r), min(nv, b + r + 1)):
                x = hmap[a * nv + bb]
                if x > m:
                    m = x
            rowmax[a * nv + b] = m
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
    return cand[:nc]


@numba.njit(**_NJIT)
def _keep_heads(u: NDArray[np.float64], v: NDArray[np.float64], h: NDArray[np.float64], cand: NDArray[np.int64],
                width_m: float, g: int, heads: NDArray[np.int64], hgroup: NDArray[np.int64],
                nk: int) -> int:  # pragma: no cover - compiled
    """Candidates highest first (ties in point order, a stable sort), each kept when at least
    ``width_m`` (``np.hypot``) from the group's heads kept before it; appended to ``heads`` /
    ``hgroup`` from ``nk``; returns the new head count."""
    nc = cand.size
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
    return nk


@numba.njit(**_NJIT)
def _nearest_heads(u: NDArray[np.float64], v: NDArray[np.float64], s: int, e: int, heads: NDArray[np.int64],
                   radius_m: float, labels: NDArray[np.int64]) -> None:  # pragma: no cover - compiled
    """Each point ``s:e`` to its nearest head (first of equals, ``sqrt(du du + dv dv)``) within
    ``radius_m``: ``labels[i]`` its rank among ``heads``."""
    for i in range(s, e):
        best = 0
        bestd = np.inf
        for k in range(heads.size):
            du = u[i] - u[heads[k]]
            dv = v[i] - v[heads[k]]
            dk = np.sqrt(du * du + dv * dv)
            if dk < bestd:
                best = k
                bestd = dk
        if bestd <= radius_m:
            labels[i] = best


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
