"""Numba kernels of the candidates' shape measures and the trees of chapter 6 (see
:mod:`pointloc.humans.kernels`; each kernel's numpy reference is named in
:data:`pointloc.humans.reference.REFERENCES`)."""
from __future__ import annotations

import numba
import numpy as np
from numpy.typing import NDArray

__all__ = ["SHAPE_GROUP_COLUMNS", "shape_groups", "PROFILE_GROUP_COLUMNS", "profile_groups", "tree_decision", "torso_depth", "centroids32", "shape_axes", "group_order", "shape_matrix", "score_minima"]

_NJIT = dict(cache=True, nogil=True, boundscheck=False, error_model="numpy")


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
#: The bands the shape kernels read from ``B`` (``ShapeConfig.bands()``), in order.
BAND_FIELDS = ("torso_lo_frac", "torso_hi_frac", "head_band_m", "shoulder_far_m", "shoulder_near_m", "coverage_low_m",
               "coverage_low_frac", "top_band_m", "cap_far_m", "cap_near_m", "leg_lo_m", "leg_hi_m", "slice_m",
               "width_pct_lo", "width_pct_hi", "fill_pct_lo", "fill_pct_hi", "torso_min_points")

SHAPE_GROUP_COLUMNS = ("width", "head_w", "sh_w", "coverage", "fill", "top_w", "cap_w", "leg_w", "torso_w",
                       "hcnt", "head_offset", "med_a", "low_m")


@numba.njit(inline="always", **_NJIT)
def _shape_band_pass(h: NDArray[np.float64], across: NDArray[np.float64], s: int, e: int, tq: float,
                     B: NDArray[np.float64], occ: NDArray[np.bool_], nsq: int) -> tuple:  # pragma: no cover - compiled
    """One pass over a candidate's points ``s:e`` for :func:`shape_groups`: band counts and
    extremes (head, shoulders, torso, top, cap, legs), the lowest point and the occupied 10 cm
    coverage slices (``occ[:nsq]``, cleared first); counts, extremes and flags: the same values
    in any order.

    Returns
    -------
    tuple
        ``ntorso, tmax, tmin, hmax, hmin, scnt, smax, smin, pcnt, pmax, pmin, ccnt, cmax, cmin,
        lcnt, lmax, lmin, low``.
    """
    t_lo = B[0] * tq
    t_hi = B[1] * tq
    hb = tq - B[2]
    s_lo = tq - B[3]
    s_hi = tq - B[4]
    lo_s = min(B[5], B[6] * tq)
    for k in range(nsq):
        occ[k] = False
    ntorso = 0
    hmax, hmin, smax, smin = -np.inf, np.inf, -np.inf, np.inf
    tmax, tmin, pmax, pmin, cmax, cmin, lmax, lmin = -np.inf, np.inf, -np.inf, np.inf, -np.inf, np.inf, -np.inf, np.inf
    scnt = 0
    pcnt = 0
    ccnt = 0
    lcnt = 0
    low = np.inf
    p_lo = tq - B[7]
    c_lo = tq - B[8]
    c_hi = tq - B[9]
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
        if hi_ >= B[10] and hi_ <= B[11]:
            lcnt += 1
            if a > lmax:
                lmax = a
            if a < lmin:
                lmin = a
        if hi_ >= lo_s:
            k = int(np.floor((hi_ - lo_s) / B[12]))
            if k >= 0 and k < nsq:
                occ[k] = True
    return (ntorso, tmax, tmin, hmax, hmin, scnt, smax, smin, pcnt, pmax, pmin, ccnt, cmax, cmin,
            lcnt, lmax, lmin, low)


@numba.njit(inline="always", **_NJIT)
def _torso_fill(h: NDArray[np.float64], across: NDArray[np.float64], s: int, e: int, tv: NDArray[np.float64],
                tc: int, few: bool, tq: float, cell: float, B: NDArray[np.float64]) -> float:  # pragma: no cover - compiled
    """Fill of the torso rectangle of :func:`shape_groups` (10 to 90 % across, 0.45 to 0.8 of
    the height): the occupied fraction of its ``cell`` grid, 0 below ``B[17]`` torso values
    (``tv[:tc]``, sorted)."""
    if tc < B[17]:
        return 0.0
    t_lo = B[0] * tq
    t_hi = B[1] * tq
    a0 = _interp_percentile(tv, 0, tc, B[15])
    a1 = _interp_percentile(tv, 0, tc, B[16])
    na = max(1, int(np.floor((a1 - a0) / cell)) + 1)
    nhh = max(1, int(np.floor((B[1] - B[0]) * tq / cell)) + 1)
    cells = np.zeros(na * nhh, np.bool_)
    for i in range(s, e):
        hi_ = h[i]
        a = across[i]
        if (few or (hi_ >= t_lo and hi_ <= t_hi)) and a >= a0 and a <= a1:
            ca = int(np.floor((a - a0) / cell))
            ch = int(np.floor((hi_ - t_lo) / cell))
            ca = min(max(ca, 0), na - 1)
            ch = min(max(ch, 0), nhh - 1)
            cells[ca * nhh + ch] = True
    nc = 0
    for k in range(na * nhh):
        nc += cells[k]
    return nc / (na * nhh)


@numba.njit(**_NJIT)
def shape_groups(h: NDArray[np.float64], across: NDArray[np.float64], order: NDArray[np.int64],
                 starts: NDArray[np.int64], counts: NDArray[np.int64], top: NDArray[np.float64],
                 ns: NDArray[np.int64], cell: float, B: NDArray[np.float64]) -> NDArray[np.float64]:  # pragma: no cover - compiled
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
    B : (18,) float64
        The bands, :data:`BAND_FIELDS` (``ShapeConfig.bands()``).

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
        t_lo = B[0] * tq
        t_hi = B[1] * tq
        hb = tq - B[2]
        nsq = ns[q]
        (ntorso, tmax, tmin, hmax, hmin, scnt, smax, smin, pcnt, pmax, pmin, ccnt, cmax, cmin,
         lcnt, lmax, lmin, low) = _shape_band_pass(h, across, s, e, tq, B, occ, nsq)
        few = ntorso < B[17]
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
        width = _nearest_rank_extent(tv, 0, tc, B[13], B[14]) + cell
        head_w = (hmax - hmin if hc >= 2 else 0.0) + cell
        sh_w = (smax - smin if scnt >= 2 else 0.0) + cell
        if scnt == 0:
            sh_w = head_w
        # coverage: occupied 10 cm slices from min(0.5, 0.3 top) to the top
        nocc = 0
        for k in range(nsq):
            nocc += occ[k]
        coverage = nocc / max(nsq, 1) if nsq > 0 else 0.0
        out[q, 0] = width
        out[q, 1] = head_w
        out[q, 2] = sh_w
        out[q, 3] = coverage
        out[q, 4] = _torso_fill(h, across, s, e, tv, tc, few, tq, cell, B)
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


@numba.njit(inline="always", **_NJIT)
def _profile_columns(across: NDArray[np.float64], starts: NDArray[np.int64], counts: NDArray[np.int64],
                     cell: float) -> tuple[int, NDArray[np.int64]]:  # pragma: no cover - compiled
    """Each point's profile column (from its candidate's leftmost point) and the common column
    count of all candidates (numpy's padded grid) for :func:`profile_groups`."""
    C = 1
    cols = np.empty(across.size, np.int64)
    for q in range(starts.size):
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
    return C, cols


@numba.njit(inline="always", **_NJIT)
def _profile_head_dx(occ: NDArray[np.bool_], wsum: NDArray[np.int64], cen: NDArray[np.float64],
                     row: NDArray[np.float64], D: int, C: int, cell: float) -> float:  # pragma: no cover - compiled
    """``p_head_dx`` of :func:`profile_groups`: the head rows' (0 to 3) mean centre against the
    shoulder rows' (5 to 9), 0.3 without both; each row's centre is its occupied columns'
    positions summed as numpy sums them (``cen`` and ``row`` are scratch)."""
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
    return abs(hc - sc) if (nh_ > 0 and ns_ > 0) else 0.3


@numba.njit(inline="always", **_NJIT)
def _profile_torso_cv(width: NDArray[np.float64], tw: NDArray[np.float64], ntw: int) -> float:  # pragma: no cover - compiled
    """``p_torso_cv`` of :func:`profile_groups`: the coefficient of variation of the non-empty
    torso widths (rows 10 to 23), 0 below three (``tw`` is scratch)."""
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
    return tstd / tmean if tn >= 3 else 0.0


@numba.njit(inline="always", **_NJIT)
def _profile_leg_runs(h: NDArray[np.float64], cols: NDArray[np.int64], s: int, e: int, L: int, C: int,
                      cell: float, leg: NDArray[np.bool_]) -> tuple[int, NDArray[np.bool_]]:  # pragma: no cover - compiled
    """``p_leg_runs`` of :func:`profile_groups`: the most separate runs of occupied columns in
    one ``cell`` row from 0.2 to 0.6 m (``L`` rows); returns it and the (maybe grown) scratch
    grid ``leg``."""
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
    return runs, leg


@numba.njit(inline="always", **_NJIT)
def _profile_low_widths(low: NDArray[np.bool_], lw: NDArray[np.float64], C: int, cell: float,
                        sh: float, out: NDArray[np.float64], q: int) -> None:  # pragma: no cover - compiled
    """``p_low_w``, ``p_low_min``, ``p_low_empty``, ``p_low_ratio`` of :func:`profile_groups`
    into ``out[q, 18:22]``: the median and minimum of the non-empty widths 0.3 to 0.9 m (the 12
    rows of ``low``; ``lw`` is scratch), the empty fraction and the median over ``sh``."""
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
    # the common column count of all candidates (numpy's padded grid); each point's column
    # (kept for the passes below)
    C, cols = _profile_columns(across, starts, counts, cell)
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
        out[q, 14] = _profile_head_dx(occ, wsum, cen, row, D, C, cell)
        out[q, 15] = _profile_torso_cv(width, tw, ntw)
        nrows = 0
        for r in range(D):
            nrows += wsum[r] > 0
        out[q, 16] = nrows / D
        runs, leg = _profile_leg_runs(h, cols, s, e, L, C, cell, leg)
        out[q, 17] = runs
        _profile_low_widths(low, lw, C, cell, sh, out, q)
    return out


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
def torso_depth(h: NDArray[np.float64], along: NDArray[np.float64], starts: NDArray[np.int64],
                counts: NDArray[np.int64], top: NDArray[np.float64],
                B: NDArray[np.float64]) -> NDArray[np.float64]:  # pragma: no cover - compiled
    """Per candidate: the torso's depth extent (``B``: the bands, :data:`BAND_FIELDS`).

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
        t_lo = B[0] * top[q]
        t_hi = B[1] * top[q]
        nt = 0
        for i in range(s, e):
            if h[i] >= t_lo and h[i] <= t_hi:
                vals[nt] = along[i]
                nt += 1
        if nt < B[17]:
            nt = e - s
            for i in range(s, e):
                vals[i - s] = along[i]
        if nt < 2:
            depth[q] = 0.0
            continue
        m = np.float64(nt - 1)
        i = int(np.rint(m * B[13] / 100.0))
        j = int(np.rint(m * B[14] / 100.0))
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
                 rows_full: int, B: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:  # pragma: no cover - compiled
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
    depth = torso_depth(h, along, starts, counts, top, B)
    ns = np.empty(G, np.int64)
    for q in range(G):
        lo_s = min(B[5], B[6] * top[q])
        ns[q] = np.int64(max(np.ceil((top[q] - lo_s) / B[12]), 0.0))
    SG = shape_groups(h, across, oa, starts, counts, top, ns, cell, B)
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
