"""Numba kernels of the candidates' depth-image measures of chapter 6: head-and-shoulder and
leg profiles, support, occlusion and neighbours (see :mod:`pointloc.humans.kernels`; each
kernel's numpy reference is named in :data:`pointloc.humans.reference.REFERENCES`)."""
from __future__ import annotations

import numba
import numpy as np
from numpy.typing import NDArray

from .measures import _range_sum

__all__ = ["IMAGE_GROUP_COLUMNS", "image_profile_groups", "LEG_GROUP_COLUMNS", "leg_profile_groups", "support_check", "support_checks", "occlusion_counts", "neighbours"]

_NJIT = dict(cache=True, nogil=True, boundscheck=False, error_model="numpy")


#: Columns of :func:`image_profile_groups`' output (``shape.IMAGE_PROFILE_KEYS`` order).
IMAGE_GROUP_COLUMNS = ("i_head_w", "i_neck_w", "i_sh_w", "i_neck_ratio", "i_head_ratio", "i_top_w",
                       "i_top_ratio", "i_head_h", "i_dx", "i_w40", "i_w55", "i_fill")


@numba.njit(inline="always", **_NJIT)
def _project_profile(heads: NDArray[np.float64], q: int, ks: NDArray[np.float64], up: NDArray[np.float64],
                     fx: float, fy: float, cx: float, cy: float, H: int, zz: NDArray[np.float64],
                     us: NDArray[np.float64], vs: NDArray[np.int64]) -> tuple[float, float, bool]:  # pragma: no cover - compiled
    """The profile points of candidate ``q`` of :func:`image_profile_groups` (``ks`` below its
    head top along ``up``) projected: depth ``zz`` (>= 0.1 m), column ``us`` and row ``vs``;
    returns the columns' extremes and whether any row is on the image."""
    umin = np.inf
    umax = -np.inf
    anyok = False
    for k in range(ks.size):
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
    return umin, umax, anyok


@numba.njit(inline="always", **_NJIT)
def _profile_row_widths(depth: NDArray[np.float32], zz: NDArray[np.float64], us: NDArray[np.float64],
                        vs: NDArray[np.int64], u0: int, nc: int, tol: float, reach: int, fx: float,
                        has: NDArray[np.bool_], w: NDArray[np.float64],
                        cen: NDArray[np.float64]) -> None:  # pragma: no cover - compiled
    """Each profile row of :func:`image_profile_groups`: the run of body pixels (within ``tol``
    of the row's depth) through the nearest body pixel to the centre column (within ``reach``,
    the leftmost of equals) in the window ``u0:u0+nc``; fills ``has``, the width ``w`` (metres)
    and the centre ``cen`` (pixels)."""
    H = depth.shape[0]
    for k in range(zz.size):
        v = vs[k]
        has[k] = False
        w[k] = 0.0
        cen[k] = 0.0
        if v < 0 or v >= H:
            continue
        z = zz[k]
        col = min(max(np.int64(np.rint(us[k])) - u0, 0), nc - 1)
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


@numba.njit(inline="always", **_NJIT)
def _image_profile_values(vals: NDArray[np.float64], q: int, ks: NDArray[np.float64], w: NDArray[np.float64],
                          cen: NDArray[np.float64], has: NDArray[np.bool_], top_rows: NDArray[np.bool_],
                          sh_sel: NDArray[np.bool_], any_sh: bool, k4: int, k40: int, k55: int, zt: float,
                          fx: float) -> None:  # pragma: no cover - compiled
    """:data:`IMAGE_GROUP_COLUMNS` of candidate ``q`` into ``vals[q]`` from its profile rows
    (``has``, widths ``w``, centres ``cen``): head, neck and shoulder widths, their ratios, the
    head-shoulder offset and the fill (see :func:`image_profile_groups`)."""
    K = ks.size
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
        umin, umax, anyok = _project_profile(heads, q, ks, up, fx, fy, cx, cy, H, zz, us, vs)
        half = np.int64(np.ceil(0.45 * fx / zt))
        u0 = max(0, np.int64(np.floor(umin)) - half)
        u1 = min(W, np.int64(np.ceil(umax)) + half + 1)
        nc = u1 - u0
        if nc < 3 or not anyok:
            continue
        tol = tol_m + 3.0 * sigma_z[q]
        reach = max(2, np.int64(np.rint(0.04 * fx / zt)))
        _profile_row_widths(depth, zz, us, vs, u0, nc, tol, reach, fx, has, w, cen)
        head_ok = has[0] or has[1] or has[2] or has[3]
        if not head_ok:
            continue
        _image_profile_values(vals, q, ks, w, cen, has, top_rows, sh_sel, any_sh, k4, k40, k55, zt, fx)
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
