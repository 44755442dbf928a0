"""Chapter 5 numba kernels (notebook ``notebooks/05-depth.ipynb``), imported lazily by
:mod:`pointloc.depth_sgm`.

The refined semi-global matcher (``pointloc.depth.sgm_refined_disparity``, the default of
rectified pairs): :func:`_cost_volume` (census + NCC + colour cost in 16-bit whole units),
:func:`_p2_maps` (the large-jump penalties between neighbours),
:func:`_aggregate` (the SGM recursion along 4 or 8 paths), :func:`_winners_row` (both views'
winner-take-all disparities from one volume) and :func:`_weighted_median_hist` (the
colour-guided weighted median by a weight histogram); each has a numpy reference in
:mod:`pointloc.depth_sgm` (``kernels=False``) that ``tests/test_depth.py`` compares it with.
:func:`weighted_median` is the plain sorting median of ``pointloc.depth.sgm_refine``. Compiled
with ``numba.njit(cache=True)``: the first call of a fresh installation compiles for about 15 s,
later processes load the cached machine code. Inner loops over disparities use unsigned
indices and float32, which LLVM vectorises (numba widens 16-bit integer arithmetic to 64 bits,
and signed indices carry a wrap-around test).
"""
from __future__ import annotations

import math

import numba
import numpy as np
from numpy.typing import NDArray

__all__ = ["weighted_median"]


@numba.njit(cache=True)
def _weighted_median(disp: NDArray[np.float64], valid: NDArray[np.bool_], lab: NDArray[np.float64],
                     pixels: NDArray[np.int64], radius: int, gamma_c: float, gamma_p: float,
                     out: NDArray[np.float64], support: NDArray[np.float64]) -> None:
    h, w = disp.shape
    n = (2 * radius + 1) ** 2
    ds = np.empty(n)
    ws = np.empty(n)
    for i in range(pixels.shape[0]):
        pu = pixels[i, 0]
        pv = pixels[i, 1]
        l0 = lab[pv, pu, 0]
        a0 = lab[pv, pu, 1]
        b0 = lab[pv, pu, 2]
        k = 0
        for dv in range(-radius, radius + 1):
            vv = pv + dv
            if vv < 0 or vv >= h:
                continue
            for du in range(-radius, radius + 1):
                uu = pu + du
                if uu < 0 or uu >= w or not valid[vv, uu]:
                    continue
                e0 = lab[vv, uu, 0] - l0
                e1 = lab[vv, uu, 1] - a0
                e2 = lab[vv, uu, 2] - b0
                ds[k] = disp[vv, uu]
                ws[k] = math.exp(-math.sqrt(e0 * e0 + e1 * e1 + e2 * e2) / gamma_c
                                 - math.sqrt(du * du + dv * dv) / gamma_p)
                k += 1
        if k == 0:
            out[i] = disp[pv, pu]
            support[i] = 0.0
            continue
        order = np.argsort(ds[:k])
        total = 0.0
        for j in range(k):
            total += ws[j]
        acc = 0.0
        med = ds[order[k - 1]]
        for j in order:
            acc += ws[j]
            if acc >= 0.5 * total:
                med = ds[j]
                break
        near = 0.0
        for j in range(k):
            if abs(ds[j] - med) <= 1.0:
                near += ws[j]
        out[i] = med
        support[i] = near / total


def weighted_median(disp: NDArray[np.float64], valid: NDArray[np.bool_], lab: NDArray[np.float64],
                    pixels: NDArray[np.int64], radius: int, gamma_c: float,
                    gamma_p: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Colour-guided weighted median of a disparity map at given pixels.

    At each pixel p, the disparities of the ``valid`` pixels q of the (2 radius + 1)^2 window
    around p are weighted by ``exp(-dE(p, q) / gamma_c - |p - q| / gamma_p)`` (dE the CIELab
    distance of the guide's colours, |p - q| in pixels) and their weighted median is taken.

    Parameters
    ----------
    disp : ndarray, shape (H, W), float64
        Disparity map, pixels (only its ``valid`` entries are read, and p's own where none is).
    valid : ndarray, shape (H, W), bool
        Pixels whose disparity may vote (e.g. those passing the left-right check).
    lab : ndarray, shape (H, W, 3), float64
        CIELab guide image of the map's reference view.
    pixels : ndarray, shape (N, 2), int64
        (u, v) pixels to filter, inside the image.
    radius : int
        Window half size, pixels.
    gamma_c, gamma_p : float
        Colour (CIELab units) and distance (pixels) scales of the weights.

    Returns
    -------
    median : ndarray, shape (N,)
        Weighted median disparity, pixels; the pixel's own disparity where no valid pixel is
        in its window.
    support : ndarray, shape (N,)
        Share of the window's weight within 1 px of the median, 0..1 (0 where none voted).
    """
    out = np.empty(len(pixels))
    support = np.empty(len(pixels))
    _weighted_median(np.ascontiguousarray(disp, dtype=np.float64), np.ascontiguousarray(valid, dtype=np.bool_),
                     np.ascontiguousarray(lab, dtype=np.float64), np.ascontiguousarray(pixels, dtype=np.int64),
                     int(radius), float(gamma_c), float(gamma_p), out, support)
    return out, support


# --------------------------------------------------------------------------------------------
# the refined semi-global matcher (pointloc.depth_sgm): cost volume, aggregation, winners
# --------------------------------------------------------------------------------------------
@numba.njit(cache=True, inline="always")
def _popcount32(x: np.uint32) -> np.uint32:
    x = x - ((x >> np.uint32(1)) & np.uint32(0x55555555))
    x = (x & np.uint32(0x33333333)) + ((x >> np.uint32(2)) & np.uint32(0x33333333))
    x = (x + (x >> np.uint32(4))) & np.uint32(0x0F0F0F0F)
    x = x + (x >> np.uint32(8))
    x = x + (x >> np.uint32(16))
    return x & np.uint32(0x3F)


@numba.njit(cache=True)
def _census(g: NDArray[np.float32], r: int, out: NDArray[np.uint32]) -> None:
    """Census codes (H, W) of :func:`pointloc.depth_sgm._census_codes` for a window of ``2 r +
    1`` <= 5 px: bit k set where the k-th neighbour (row by row, centre excluded, edge pixels
    repeated beyond the border) is brighter than the centre."""
    h, w = g.shape
    for v in range(h):
        for u in range(w):
            c = g[v, u]
            code = np.uint32(0)
            bit = np.uint32(0)
            for dv in range(-r, r + 1):
                vv = min(max(v + dv, 0), h - 1)
                for du in range(-r, r + 1):
                    if dv == 0 and du == 0:
                        continue
                    uu = min(max(u + du, 0), w - 1)
                    code |= np.uint32(g[vv, uu] > c) << bit  # branch-free
                    bit += np.uint32(1)
            out[v, u] = code


@numba.njit(cache=True)
def _lr_consistent(dl: NDArray[np.float32], dr: NDArray[np.float32], tol: float, out: NDArray[np.bool_]) -> None:
    """Left-right check of :func:`pointloc.depth_sgm._back_disparity`: ``out[v, u]`` where
    ``dl[v, u]`` is known and the right map at its match ``round(u - dl)`` (half to even, as
    ``np.round``) lies within ``tol`` of it."""
    h, w = dl.shape
    for v in range(h):
        for u in range(w):
            d = dl[v, u]
            ok = False
            if np.isfinite(d):
                x = np.float64(u) - np.float64(d)
                xi = round(x)
                if 0 <= xi < w:
                    ok = abs(np.float64(d) - np.float64(dr[v, xi])) <= tol
            out[v, u] = ok


@numba.njit(cache=True, inline="always")
def _reflect(i: int, n: int) -> int:
    """OpenCV's BORDER_REFLECT (fedcba|abcdef|fedcba) index inside 0..n-1."""
    while i < 0 or i >= n:
        if i < 0:
            i = -i - 1
        else:
            i = 2 * n - i - 1
    return i


@numba.njit(cache=True, fastmath=True, error_model="numpy")
def _cost_volume(L: NDArray[np.float32], R: NDArray[np.float32], mL: NDArray[np.float32], vL: NDArray[np.float32],
                 mR: NDArray[np.float32], vR: NDArray[np.float32], cl: NDArray[np.uint32], cr: NDArray[np.uint32],
                 Lc: NDArray[np.float32], Rc: NDArray[np.float32], dmin: int, v0: int,
                 u0: int, ncc_r: int, cw: float, nw: float, colw: float, coll: float, scale: float,
                 invalid: int, out: NDArray[np.uint16]) -> None:
    """The cost volume of :func:`pointloc.depth.sgm_cost_volume` (census codes ``cl``, ``cr`` of
    at most 32 bits, NCC box means and variances ``mL`` ... ``vR``, colour planes ``Lc``, ``Rc``
    (c, H, W)) in whole units of ``1 / scale``, for the left pixels of rows ``v0..``
    and columns ``u0..`` of ``out`` (nv, nu, D) and disparities ``dmin..``. The right image's
    arrays come mirrored left-right (``R[:, ::-1]``), so that the loops over the disparities,
    innermost, read them forward, on unsigned indices (vectorised by LLVM)."""
    h, w = L.shape
    nv, nu, D = out.shape
    nc = Lc.shape[0]
    n = 2 * ncc_r + 1
    inv_n = np.float32(1.0 / (n * n))
    cw32, nw32, colw32, inv_l = np.float32(cw), np.float32(nw), np.float32(colw), np.float32(1.0 / coll)
    inv_c = np.float32(1.0 / nc)
    sc = np.float32(scale)
    top = np.float32(invalid)
    ulo = max(0, u0 - ncc_r)
    uhi = min(w, u0 + nu + ncc_r)
    T = np.empty((uhi - ulo) * D, dtype=np.float32)  # sum over the window's rows of L * R(u - d)
    acc = np.empty(D, dtype=np.float32)
    c = np.empty(D, dtype=np.float32)
    ham = np.empty(D, dtype=np.int32)
    neg_t = np.float32(-inv_c * inv_l * 1.4426950408889634)  # t = AD * neg_t
    LN2 = np.float32(0.6931471805599453)
    E2, E3, E4, E5, E6 = np.float32(1 / 2), np.float32(1 / 6), np.float32(1 / 24), np.float32(1 / 120), np.float32(1 / 720)
    ebits = np.empty(D, dtype=np.int32)
    ebits_f = ebits.view(np.float32)
    Lf, Rf = L.reshape(-1), R.reshape(-1)
    mRf, vRf, crf = mR.reshape(-1), vR.reshape(-1), cr.reshape(-1)
    Rcf = Rc.reshape(-1)
    plane = np.uint64(h * w)
    for v in range(v0, v0 + nv):
        T[:] = 0.0
        for dv in range(-ncc_r, ncc_r + 1):
            vv = _reflect(v + dv, h)
            for u in range(ulo, uhi):
                lv = L[vv, u]
                tb = np.uint64((u - ulo) * D)
                jv = min(D - 1, u - dmin)  # disparities whose right pixel is inside the row
                base = np.uint64(vv * w + w - 1 - (u - dmin)) if jv >= 0 else np.uint64(0)
                for k in range(jv + 1):
                    j = np.uint64(k)
                    T[tb + j] += lv * Rf[base + j]
                r0 = lv * R[vv, w - 1]
                for k in range(max(jv + 1, 0), D):
                    T[tb + np.uint64(k)] += r0
        for u in range(u0, u0 + nu):
            ob = out[v - v0, u - u0]
            jv = min(D - 1, u - dmin)
            for k in range(max(jv + 1, 0), D):
                ob[k] = invalid
            if jv < 0:
                continue
            acc[:] = 0.0
            for du in range(-ncc_r, ncc_r + 1):
                tb = np.uint64((_reflect(u + du, w) - ulo) * D)
                for k in range(D):
                    acc[k] += T[tb + np.uint64(k)]
            ml, vl, cu = mL[v, u], vL[v, u], cl[v, u]
            base = np.uint64(v * w + w - 1 - (u - dmin))
            for k in range(jv + 1):  # integer work apart: the float loop below then vectorises
                ham[k] = np.int32(_popcount32(cu ^ crf[base + np.uint64(k)]))
            for k in range(jv + 1):
                j = np.uint64(k)
                x = base + j
                cov = acc[k] * inv_n - ml * mRf[x]
                ncc = cov / np.sqrt(vl * vRf[x] + np.float32(1e-2))
                c[k] = cw32 * np.float32(ham[k]) + nw32 * (np.float32(1.0) - ncc)
            if colw > 0:
                ad = acc  # reused: the summed absolute colour differences
                if nc == 3:
                    l0, l1, l2 = Lc[0, v, u], Lc[1, v, u], Lc[2, v, u]
                    for k in range(jv + 1):
                        x = base + np.uint64(k)
                        ad[k] = abs(l0 - Rcf[x]) + abs(l1 - Rcf[plane + x]) + abs(l2 - Rcf[plane + plane + x])
                else:
                    for k in range(jv + 1):
                        x = base + np.uint64(k)
                        a = np.float32(0.0)
                        for q in range(nc):
                            a += abs(Lc[q, v, u] - Rcf[np.uint64(q) * plane + x])
                        ad[k] = a
                # exp(-AD / lambda) = 2^n 2^f with n = round(t), |f| <= 1/2, t = -AD log2(e) /
                # lambda: 2^f by its degree-6 Taylor polynomial (relative error below 2e-7), 2^n
                # as float32 bits; vectorised, where a table or exp() are gathers or calls
                for k in range(jv + 1):
                    t = ad[k] * neg_t
                    n = np.floor(t + np.float32(0.5))
                    f = (t - n) * LN2
                    ad[k] = np.float32(1.0) + f * (np.float32(1.0) + f * (E2 + f * (E3 + f * (E4 + f * (E5 + f * E6)))))
                    ebits[k] = (np.int32(n) + np.int32(127)) << np.int32(23)
                for k in range(jv + 1):
                    c[k] += colw32 * (np.float32(1.0) - ad[k] * ebits_f[k])
            for k in range(jv + 1):
                y = c[k] * sc + np.float32(0.5)
                y = min(max(y, np.float32(0.0)), top)
                ob[k] = np.uint16(y)


@numba.njit(cache=True, inline="always")
def _vmin(x: NDArray[np.float32], xi: NDArray[np.int32], o: np.uint64, n: int, box: NDArray[np.int32],
          boxf: NDArray[np.float32]) -> np.float32:
    """Minimum of ``x[o:o + n]`` (costs >= 0) through its int32 bit patterns ``xi`` (the same
    order for non-negative floats; numba vectorises an integer min-reduction, not a float
    one); ``box`` / ``boxf`` are a one-element int32 array and its float32 view."""
    m = xi[o]
    for k in range(1, n):
        c = xi[o + np.uint64(k)]
        m = c if c < m else m
    box[0] = m
    return boxf[0]


@numba.njit(cache=True, inline="always")
def _step(prev: NDArray[np.float32], po: np.uint64, mprev: np.float32, C: NDArray[np.uint16], co: np.uint64,
          p1: np.float32, p2: np.float32, new: NDArray[np.float32], newi: NDArray[np.int32], no: np.uint64,
          D: int, box: NDArray[np.int32], boxf: NDArray[np.float32]) -> np.float32:
    """One SGM recursion step (Hirschmuller 2008) in whole cost units on flat arrays at the
    offsets ``po`` (previous path costs), ``co`` (costs) and ``no`` (new path costs); exact in
    float32 (the sums stay far below 2^24). Returns the new minimum. The inner loops are
    branch-free float32 with unsigned indices, which LLVM vectorises."""
    big = mprev + p2
    one = np.uint64(1)
    last = np.uint64(D - 1)
    if D == 1:
        new[no] = min(prev[po], big) - mprev + np.float32(C[co])
    else:
        new[no] = min(min(prev[po], prev[po + one] + p1), big) - mprev + np.float32(C[co])
        for k in range(1, D - 1):
            d = np.uint64(k)
            new[no + d] = min(min(prev[po + d], min(prev[po + d - one], prev[po + d + one]) + p1), big) - mprev \
                + np.float32(C[co + d])
        new[no + last] = min(min(prev[po + last], prev[po + last - one] + p1), big) - mprev + np.float32(C[co + last])
    return _vmin(new, newi, no, D, box, boxf)


@numba.njit(cache=True, inline="always")
def _start(C: NDArray[np.uint16], co: np.uint64, new: NDArray[np.float32], newi: NDArray[np.int32], no: np.uint64,
           D: int, box: NDArray[np.int32], boxf: NDArray[np.float32]) -> np.float32:
    for k in range(D):
        d = np.uint64(k)
        new[no + d] = np.float32(C[co + d])
    return _vmin(new, newi, no, D, box, boxf)


@numba.njit(cache=True, inline="always")
def _winners_row(S: NDArray[np.float32], w: int, D: int, dmin: int, disp: NDArray[np.float32],
                 conf: NDArray[np.float32], disp_r: NDArray[np.float32], best_rm: NDArray[np.int32],
                 k_rm: NDArray[np.int32], tmp: NDArray[np.int32], tmp_f: NDArray[np.float32]) -> None:
    """Winner-take-all disparities of one row's aggregated costs S (w * D, flat) with parabolic
    sub-pixel offsets: of the left pixels (``disp``; ``conf`` ``1 - best / second best`` with
    the second best more than 2 disparities away, 0..1) and of the right pixels x, whose costs
    are ``S[x + d, d]`` (``disp_r``; NaN where no disparity fits). The costs are whole units
    >= 0, so their float32 bit patterns order as int32 (vectorised minima); ties go to the
    smaller disparity. ``best_rm``, ``k_rm`` (w,) are scratch, ``tmp`` / ``tmp_f`` a
    one-element int32 array and its float32 view."""
    Si = S.view(np.int32)
    big = np.int32(0x7F000000)
    best_rm[:] = big
    k_rm[:] = -1
    for u in range(w):
        o = np.uint64(u * D)
        best = big
        for k in range(D):
            c = Si[o + np.uint64(k)]
            best = c if c < best else best
        kb = 0
        while Si[o + np.uint64(kb)] != best:
            kb += 1
        second = big
        for k in range(0, kb - 2):
            c = Si[o + np.uint64(k)]
            second = c if c < second else second
        for k in range(kb + 3, D):
            c = Si[o + np.uint64(k)]
            second = c if c < second else second
        fb = S[o + np.uint64(kb)]
        tmp[0] = second
        fs = tmp_f[0]
        cf = np.float32(1.0) - fb / fs if (second != big and fs > 0) else np.float32(1.0)
        conf[u] = cf if cf > 0 else np.float32(0.0)
        d = float(kb)
        if 1 <= kb <= D - 2:
            a = float(S[o + np.uint64(kb - 1)])
            c2 = float(S[o + np.uint64(kb + 1)])
            den = a - 2.0 * float(fb) + c2
            if den > 0:
                d += 0.5 * (a - c2) / den
        disp[u] = d + dmin
        # right pixels x = u - dmin - k, mirrored index w - 1 - x = w - 1 - u + dmin + k
        n = min(D, u - dmin + 1)
        if n > 0:
            mb = np.uint64(w - 1 - u + dmin)
            for k in range(n):
                i = mb + np.uint64(k)
                c = Si[o + np.uint64(k)]
                better = c < best_rm[i]
                best_rm[i] = c if better else best_rm[i]
                k_rm[i] = np.int32(k) if better else k_rm[i]
    for x in range(w):
        kb = k_rm[w - 1 - x]
        if kb < 0:
            disp_r[x] = np.nan
            continue
        d = float(kb)
        u = x + dmin + kb
        if 1 <= kb <= D - 2 and u + 1 < w:
            a = float(S[np.uint64((u - 1) * D + kb - 1)])
            c2 = float(S[np.uint64((u + 1) * D + kb + 1)])
            den = a - 2.0 * float(S[np.uint64(u * D + kb)]) + c2
            if den > 0:
                d += 0.5 * (a - c2) / den
        disp_r[x] = d + dmin


@numba.njit(cache=True, fastmath=True, error_model="numpy")
def _aggregate(C3: NDArray[np.uint16], P2: NDArray[np.float32], p1: float, paths: int, dmin: int,
               F3: NDArray[np.uint16], disp: NDArray[np.float32], conf: NDArray[np.float32],
               disp_r: NDArray[np.float32]) -> None:
    """Semi-global aggregation of C (H, W, D) over ``paths`` (8 or 4) directions and the
    winners of its sum (:func:`_winners_row`: ``disp``, ``conf``, ``disp_r``, (H, W)): one pass
    from the top-left corner (left-to-right along rows, down the columns and diagonals) writes
    the sum of its paths at each pixel into ``F`` (H, W, D, uint16: whole units below 4 x
    4096; converted through int32, which vectorises), one back from the bottom-right corner
    adds its own to a row of totals, whose winners are taken when
    the row is done: the summed volume is never stored, nor read a second time. ``P2`` (k, H,
    W) holds the large-jump penalty between each pixel and its neighbour to the left (k = 0),
    above (1), above-left (2) and above-right (3), whole units."""
    h, w, D = C3.shape
    C = C3.reshape(-1)
    S = F3.reshape(-1)
    tot = np.empty(w * D, dtype=np.float32)  # the current row's summed costs (backward pass)
    best_rm = np.empty(w, dtype=np.int32)
    k_rm = np.empty(w, dtype=np.int32)
    nd = 3 if paths == 8 else 1
    offs = np.array([1, 0, -1]) if paths == 8 else np.array([0])
    pmap = np.array([2, 1, 3]) if paths == 8 else np.array([1])
    f1 = np.float32(p1)
    hbuf = np.empty(2 * D, dtype=np.float32)
    rbuf = np.empty(2 * nd * w * D, dtype=np.float32)  # previous and current row, per direction
    hbi, rbi = hbuf.view(np.int32), rbuf.view(np.int32)
    box = np.empty(1, dtype=np.int32)
    boxf = box.view(np.float32)
    mbuf = np.empty(2 * nd * w, dtype=np.float32)
    rowlen = nd * w * D
    for sgn in (1, -1):
        cur = 0
        for i in range(h):
            v = i if sgn > 0 else h - 1 - i
            prv = 1 - cur
            mh = np.float32(0.0)
            hc = 0
            for k in range(w):
                u = k if sgn > 0 else w - 1 - k
                co = np.uint64((v * w + u) * D)
                # along the row: predecessor (v, u - sgn)
                ho = np.uint64(hc * D)
                if k == 0:
                    mh = _start(C, co, hbuf, hbi, ho, D, box, boxf)
                else:
                    p2 = P2[0, v, u] if sgn > 0 else P2[0, v, u + 1]
                    mh = _step(hbuf, np.uint64((1 - hc) * D), mh, C, co, f1, p2, hbuf, hbi, ho, D, box, boxf)
                hc = 1 - hc
                # down (up) the columns and diagonals: predecessor (v - sgn, u - sgn * du)
                for t in range(nd):
                    uq = u - sgn * offs[t]
                    no = np.uint64(cur * rowlen + (t * w + u) * D)
                    if i == 0 or uq < 0 or uq >= w:
                        mbuf[cur * nd * w + t * w + u] = _start(C, co, rbuf, rbi, no, D, box, boxf)
                    else:
                        # the pair's penalty is stored at its lower pixel
                        p2 = P2[pmap[t], v, u] if sgn > 0 else P2[pmap[t], v + 1, uq]
                        po = np.uint64(prv * rowlen + (t * w + uq) * D)
                        mbuf[cur * nd * w + t * w + u] = _step(
                            rbuf, po, mbuf[prv * nd * w + t * w + uq], C, co, f1, p2, rbuf, rbi, no, D, box, boxf)
                # this pixel's paths of this pass, summed into S in one go
                n0 = np.uint64(cur * rowlen + u * D)
                to = np.uint64(u * D)
                if nd == 1:
                    if sgn > 0:
                        for q in range(D):
                            j = np.uint64(q)
                            S[co + j] = np.uint16(np.int32(hbuf[ho + j] + rbuf[n0 + j]))
                    else:
                        for q in range(D):
                            j = np.uint64(q)
                            tot[to + j] = np.float32(S[co + j]) + hbuf[ho + j] + rbuf[n0 + j]
                else:
                    n1 = n0 + np.uint64(w * D)
                    n2 = n1 + np.uint64(w * D)
                    if sgn > 0:
                        for q in range(D):
                            j = np.uint64(q)
                            S[co + j] = np.uint16(np.int32(hbuf[ho + j] + rbuf[n0 + j] + rbuf[n1 + j] + rbuf[n2 + j]))
                    else:
                        for q in range(D):
                            j = np.uint64(q)
                            tot[to + j] = np.float32(S[co + j]) + hbuf[ho + j] + rbuf[n0 + j] + rbuf[n1 + j] \
                                + rbuf[n2 + j]
            if sgn < 0:
                _winners_row(tot, w, D, dmin, disp[v], conf[v], disp_r[v], best_rm, k_rm, box, boxf)
            cur = prv


@numba.njit(cache=True, error_model="numpy")
def _p2_maps(lab: NDArray[np.float32], f1: np.float32, p2: np.float32, grad: np.float32,
             out: NDArray[np.float32]) -> None:
    """P2 maps of :func:`pointloc.depth_sgm._p2_maps` (k, H, W, zeroed; k = 0..1 or 0..3: the
    neighbour to the left, above, above-left, above-right) from the CIELab guide (H, W, c):
    ``max(floor(p2 / (1 + dE / grad) + 0.5), f1)``, in float32 as numpy computes it (vectorised)."""
    h, w, nc = lab.shape
    du = (1, 0, 1, -1)
    dv = (0, 1, 1, 1)
    half = np.float32(0.5)
    one = np.float32(1.0)
    for k in range(out.shape[0]):
        for v in range(dv[k], h):
            for u in range(max(0, du[k]), min(w, w + du[k])):
                q = np.float32(0.0)
                for c in range(nc):
                    e = lab[v, u, c] - lab[v - dv[k], u - du[k], c]
                    q += e * e
                x = np.floor(p2 / (one + np.sqrt(q) / grad) + half)
                out[k, v, u] = x if x > f1 else f1


@numba.njit(cache=True, fastmath=True, error_model="numpy")
def _weighted_median_hist(disp: NDArray[np.float32], vote: NDArray[np.float32], lab: NDArray[np.float32],
                          own: NDArray[np.float32], pixels: NDArray[np.int64], radius: int,
                          spatial: NDArray[np.float32],
                          table: NDArray[np.float32], step: float, dlo: int, nbins: int, out: NDArray[np.float32],
                          support: NDArray[np.float32]) -> None:
    """Colour-guided weighted median at ``pixels`` (N, 2) (u, v) of maps padded by ``radius``
    (``disp`` 0 and ``vote`` 0 in the padding and wherever a pixel may not vote, ``vote`` 1
    elsewhere; ``lab`` planar (3, H, W)), over the (2 radius + 1)^2 window (row by row) with
    distance weights ``spatial`` (K,) and colour weights ``exp(-dE / gamma_c)`` read from
    ``table`` (entries ``step`` CIELab units apart, linear interpolation, 0 past its end);
    ``own`` (H, W, unpadded) is the result where nothing votes. The weights of a window row
    are computed on contiguous memory (vectorised), then the median's unit bin ``floor(d) -
    dlo`` (of ``nbins``) is found from a weight histogram and only that bin's values are
    sorted: the median of sorting the whole window."""
    n = 2 * radius + 1
    K = n * n
    ds = np.empty(K, dtype=np.float32)
    ws = np.empty(K, dtype=np.float32)
    xs = np.empty(K, dtype=np.float32)
    bs = np.empty(K, dtype=np.int32)
    bd = np.empty(K, dtype=np.float32)
    bw = np.empty(K, dtype=np.float32)
    hist = np.zeros(nbins, dtype=np.float32)
    sub = np.zeros(64, dtype=np.float32)
    inv_step = np.float32(1.0 / step)
    top = np.float32(table.shape[0] - 2)
    hi_b = np.float32(nbins - 1)
    fdlo = np.float32(dlo)
    lab0, lab1, lab2 = lab[0], lab[1], lab[2]
    r = radius
    for i in range(pixels.shape[0]):
        pu = pixels[i, 0] + r
        pv = pixels[i, 1] + r
        l0, l1, l2 = lab0[pv, pu], lab1[pv, pu], lab2[pv, pu]
        for row in range(n):
            vv = pv - r + row
            a0, a1, a2 = lab0[vv], lab1[vv], lab2[vv]
            dr, vr = disp[vv], vote[vv]
            kb = row * n
            for q in range(n):
                uu = np.uint64(pu - r + q)
                k = np.uint64(kb + q)
                e0 = a0[uu] - l0
                e1 = a1[uu] - l1
                e2 = a2[uu] - l2
                x = np.sqrt(e0 * e0 + e1 * e1 + e2 * e2) * inv_step
                xs[k] = x if x < top else top
                ws[k] = spatial[k] * vr[uu]
                ds[k] = dr[uu]
        for k in range(K):  # the table's weights apart: the loop above stays gather-free
            x = xs[k]
            j = np.uint32(np.int32(x))  # float -> int32 vectorises, float -> uint64 does not
            f = x - np.float32(np.int32(x))
            ws[k] *= table[j] + f * (table[j + np.uint32(1)] - table[j])
            b = np.floor(ds[k]) - fdlo
            b = b if b > 0 else np.float32(0.0)
            b = b if b < hi_b else hi_b
            bs[k] = np.int32(b)
        total = np.float32(0.0)
        for k in range(K):
            total += ws[k]
        if not total > 0:
            out[i] = own[pv - r, pu - r]
            support[i] = 0.0
            continue
        for k in range(K):
            hist[bs[k]] += ws[k]
        half = np.float32(0.5) * total
        acc = np.float32(0.0)
        bm = nbins - 1
        for b in range(nbins):
            if acc + hist[b] >= half:
                bm = b
                break
            acc += hist[b]
        for k in range(K):
            hist[bs[k]] = 0.0
        # within the unit bin: 64 sub-bins, then the values of the median's sub-bin, sorted
        base = np.float32(bm + dlo)
        for k in range(K):  # branch-free: a bin's membership is a coin toss to the predictor
            inb = bs[k] == bm
            q = np.int32((ds[k] - base) * np.float32(64.0))
            q = q if q > 0 else np.int32(0)
            q = q if q < 64 else np.int32(63)
            sub[q] += ws[k] if inb else np.float32(0.0)
            bs[k] = nbins + q if inb else bs[k]  # marks the bin's values by their sub-bin
        sm = 63
        for q in range(64):
            if acc + sub[q] >= half:
                sm = q
                break
            acc += sub[q]
        sub[:] = 0.0
        m = 0
        for k in range(K):
            if bs[k] == nbins + sm and ws[k] > 0:
                dv, wv = ds[k], ws[k]
                q = m
                while q > 0 and bd[q - 1] > dv:  # insertion sort: a handful of values
                    bd[q] = bd[q - 1]
                    bw[q] = bw[q - 1]
                    q -= 1
                bd[q] = dv
                bw[q] = wv
                m += 1
        med = bd[m - 1] if m > 0 else own[pv - r, pu - r]
        for q in range(m):
            acc += bw[q]
            if acc >= half:
                med = bd[q]
                break
        near = np.float32(0.0)
        for k in range(K):
            near += ws[k] if abs(ds[k] - med) <= np.float32(1.0) else np.float32(0.0)
        out[i] = med
        s = near / total  # two sums in different orders: clipped to the share's range
        support[i] = s if s < np.float32(1.0) else np.float32(1.0)
