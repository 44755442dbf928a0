"""Numba kernels of chapter 6's first frame: the camera-aligned voxel grid of the whole frame,
the floor RANSAC's hypotheses, inlier counts, refits and splits, and the floor grid's ray tables
(see :mod:`pointloc.humans.kernels`; each kernel's numpy reference is named in
:data:`pointloc.humans.reference.REFERENCES`)."""
from __future__ import annotations

import numba
import numpy as np
from numpy.typing import NDArray

__all__ = ["image_voxels", "floor_ray_tables", "plane_inlier_counts", "band_scatter", "triplet_planes",
           "plane_split", "lowest_per_column"]

_NJIT = dict(cache=True, nogil=True, boundscheck=False, error_model="numpy")


@numba.njit(**_NJIT)
def _image_voxel_span(z: NDArray[np.float32], ku: NDArray[np.float32], kv: NDArray[np.float32], zc: np.float32,
                      inv: np.float32) -> tuple[int, int, int, int, int, int, int]:  # pragma: no cover - compiled
    """Kept pixels (``0 < z <= zc``) and the bounds of their voxel indices."""
    h, w = z.shape
    big = 2**30
    lx, ly, lz, hx, hy, hz = big, big, big, -big, -big, -big
    n = 0
    for v in range(h):
        b = kv[v]
        for u in range(w):
            d = z[v, u]
            if d > 0 and d <= zc:
                qx = np.int32(np.floor(d * ku[u] * inv))
                qy = np.int32(np.floor(d * b * inv))
                qz = np.int32(np.floor(d * inv))
                lx, hx = min(lx, qx), max(hx, qx)
                ly, hy = min(ly, qy), max(hy, qy)
                lz, hz = min(lz, qz), max(hz, qz)
                n += 1
    return n, lx, ly, lz, hx, hy, hz


@numba.njit(**_NJIT)
def _image_voxel_fill(z: NDArray[np.float32], ku: NDArray[np.float32], kv: NDArray[np.float32], zc: np.float32,
                      inv: np.float32, lx: int, ly: int, lz: int, ny: int, nz: int, table: NDArray[np.int32],
                      n: int) -> tuple[NDArray[np.int64], NDArray[np.float32], NDArray[np.int64]]:  # pragma: no cover - compiled
    """Voxel sums in pixel order through the dense ``table`` (all -1 on entry and on return),
    then the centroids in key order."""
    h, w = z.shape
    first = np.empty(n, np.int64)
    sums = np.empty((n, 3), np.float64)
    cn = np.empty(n, np.int64)
    nv = 0
    for v in range(h):
        b = kv[v]
        for u in range(w):
            d = z[v, u]
            if d > 0 and d <= zc:
                x = d * ku[u]
                y = d * b
                k = ((np.int64(np.floor(x * inv)) - lx) * ny + (np.int64(np.floor(y * inv)) - ly)) * nz \
                    + (np.int64(np.floor(d * inv)) - lz)
                t = table[k]
                if t < 0:
                    t = nv
                    table[k] = nv
                    first[nv] = k
                    sums[nv, 0] = 0.0
                    sums[nv, 1] = 0.0
                    sums[nv, 2] = 0.0
                    cn[nv] = 0
                    nv += 1
                sums[t, 0] += x
                sums[t, 1] += y
                sums[t, 2] += d
                cn[t] += 1
    span = table.size if ny * nz == 0 else min(table.size, ny * nz * (first[:nv].max() // (ny * nz) + 1))
    if span <= 32 * nv:  # the occupied keys in increasing order: a scan of the dense table
        keys = np.empty(nv, np.int64)
        i = 0
        for k in range(span):
            if table[k] >= 0:
                keys[i] = k
                i += 1
    else:
        keys = np.sort(first[:nv])
    cent = np.empty((nv, 3), np.float32)
    counts = np.empty(nv, np.int64)
    for i in range(nv):
        k = keys[i]
        t = table[k]
        table[k] = -1
        c = np.float64(cn[t])
        cent[i, 0] = np.float32(sums[t, 0] / c)
        cent[i, 1] = np.float32(sums[t, 1] / c)
        cent[i, 2] = np.float32(sums[t, 2] / c)
        counts[i] = cn[t]
    return keys, cent, counts


def image_voxels(z: NDArray[np.float32], ku: NDArray[np.float32], kv: NDArray[np.float32], cutoff_m: float,
                 voxel_m: float, table: NDArray[np.int32]) -> tuple[
        NDArray[np.float32], NDArray[np.int64], NDArray[np.int64], tuple[int, int, int]] | None:
    """The pixels with ``0 < z <= cutoff_m`` to points ``(z ku, z kv, z)`` and their voxel
    centroids, as :func:`pointloc.humans.stages.voxel_grid_image` (its reference) on those pixels.

    Parameters
    ----------
    z : (H, W) float32, C-contiguous
        Depth, metres (NaN unknown).
    ku : (W,) float32
        ``(u - cx) / fx`` per column.
    kv : (H,) float32
        ``(v - cy) / fy`` per row.
    cutoff_m, voxel_m : float
        Cut-off and voxel edge, metres.
    table : (K,) int32
        Scratch key table, all -1 on entry and on return.

    Returns
    -------
    (centroids (M, 3) float32, keys (M,) int64 increasing, counts (M,) int64, strides) or None
        None when the frame's voxel span does not fit ``table`` (the caller takes the reference).
    """
    zc, inv = np.float32(cutoff_m), np.float32(1.0 / voxel_m)
    n, lx, ly, lz, hx, hy, hz = _image_voxel_span(z, ku, kv, zc, inv)
    if n == 0:
        return np.zeros((0, 3), np.float32), np.zeros(0, np.int64), np.zeros(0, np.int64), (1, 1, 1)
    lx, ly, lz = lx - 1, ly - 1, lz - 1
    nx, ny, nz = hx - lx + 2, hy - ly + 2, hz - lz + 2
    if nx * ny * nz > table.size:
        return None
    try:
        keys, cent, counts = _image_voxel_fill(z, ku, kv, zc, inv, lx, ly, lz, ny, nz, table, n)
    except BaseException:  # keep the table's all -1 invariant, whatever interrupts us here
        table[:] = -1
        raise
    return cent, keys, counts, (ny * nz, nz, 1)


@numba.njit(**_NJIT)
def floor_ray_tables(ku: NDArray[np.float64], kv: NDArray[np.float64], B: NDArray[np.float64],
                     R: NDArray[np.float32], F: NDArray[np.float32], G: NDArray[np.float32]) -> None:  # pragma: no cover - compiled
    """The floor grid's ray tables: per pixel ``(ku, kv, 1) @ B.T`` (right, forward, up per metre
    of depth), rounded to float32, raveled; reference: the numpy product in
    :class:`pointloc.humans.floorgrid.FloorGrid` (``backend="numpy"``).

    Parameters
    ----------
    ku : (W,) float64
        ``(u - cx) / fx`` per used column.
    kv : (H,) float64
        ``(v - cy) / fy`` per used row.
    B : (3, 3) float64
        :func:`pointloc.humans.stages.floor_basis`.
    R, F, G : (H*W,) float32
        Out.
    """
    h, w = kv.size, ku.size
    for v in range(h):
        b = kv[v]
        r0 = B[0, 1] * b + B[0, 2]
        f0 = B[1, 1] * b + B[1, 2]
        g0 = B[2, 1] * b + B[2, 2]
        base = v * w
        for u in range(w):
            a = ku[u]
            R[base + u] = np.float32(B[0, 0] * a + r0)
            F[base + u] = np.float32(B[1, 0] * a + f0)
            G[base + u] = np.float32(B[2, 0] * a + g0)


@numba.njit(**_NJIT)
def plane_inlier_counts(points: NDArray[np.float64], n: NDArray[np.float64], d: NDArray[np.float64],
                        threshold: float) -> NDArray[np.int64]:  # pragma: no cover - compiled
    """Inliers of each RANSAC hypothesis: ``counts[k] = #{i : |points[i] . n[k] + d[k]| < threshold}``.

    Parameters
    ----------
    points : (M, 3) float64
        Metres (the points scoring the hypotheses).
    n : (K, 3) float64
        Unit normals.
    d : (K,) float64
        Offsets, metres.
    threshold : float
        Inlier distance, metres.

    Returns
    -------
    (K,) int64
    """
    m = points.shape[0]
    k = n.shape[0]
    x = np.ascontiguousarray(points[:, 0])
    y = np.ascontiguousarray(points[:, 1])
    z = np.ascontiguousarray(points[:, 2])
    out = np.zeros(k, np.int64)
    for j in range(k):
        a, b, c, e = n[j, 0], n[j, 1], n[j, 2], d[j]
        s = 0
        for i in range(m):  # a select, not a branch: the loop vectorises
            s += 1 if abs(x[i] * a + y[i] * b + z[i] * c + e) < threshold else 0
        out[j] = s
    return out


@numba.njit(**_NJIT)
def band_scatter(points: NDArray[np.float64], coeffs: NDArray[np.float64],
                 band: float) -> tuple[int, NDArray[np.float64], NDArray[np.float64]]:  # pragma: no cover - compiled
    """Centroid and scatter matrix of the points within ``band`` of a plane, in one pass (sums
    of the points shifted by the first one within the band, so that no large sums cancel).

    Parameters
    ----------
    points : (M, 3) float64, C-contiguous
        Metres.
    coeffs : (4,) float64
        Plane ``a x + b y + c z + d = 0``, unit normal.
    band : float
        Largest distance ``|a x + b y + c z + d|`` of a point used (strictly below), metres.

    Returns
    -------
    n : int
        Points within the band.
    centroid : (3,) float64
        Their mean (zeros when ``n`` is 0).
    scatter : (3, 3) float64
        ``sum (p - centroid)(p - centroid)^T`` over them.
    """
    m = points.shape[0]
    a, b, c, e = coeffs[0], coeffs[1], coeffs[2], coeffs[3]
    ox = oy = oz = 0.0
    sx = sy = sz = 0.0
    xx = xy = xz = yy = yz = zz = 0.0
    n = 0
    for i in range(m):
        x, y, z = points[i, 0], points[i, 1], points[i, 2]
        if abs(x * a + y * b + z * c + e) < band:
            if n == 0:
                ox, oy, oz = x, y, z
            x -= ox
            y -= oy
            z -= oz
            sx += x
            sy += y
            sz += z
            xx += x * x
            xy += x * y
            xz += x * z
            yy += y * y
            yz += y * z
            zz += z * z
            n += 1
    cen = np.zeros(3)
    sc = np.zeros((3, 3))
    if n == 0:
        return 0, cen, sc
    mx, my, mz = sx / n, sy / n, sz / n
    cen[0], cen[1], cen[2] = ox + mx, oy + my, oz + mz
    sc[0, 0], sc[0, 1], sc[0, 2] = xx - sx * mx, xy - sx * my, xz - sx * mz
    sc[1, 1], sc[1, 2], sc[2, 2] = yy - sy * my, yz - sy * mz, zz - sz * mz
    sc[1, 0], sc[2, 0], sc[2, 1] = sc[0, 1], sc[0, 2], sc[1, 2]
    return n, cen, sc


@numba.njit(**_NJIT)
def triplet_planes(points: NDArray[np.float64], tri: NDArray[np.int64]) -> tuple[
        NDArray[np.float64], NDArray[np.float64]]:  # pragma: no cover - compiled
    """Planes through point triplets: unit normals turned up (-y), zero for a degenerate triplet,
    and offsets; reference :func:`pointloc.humans.stages._plane_from_triplets`.

    Parameters
    ----------
    points : (M, 3) float64
        Metres.
    tri : (K, 3) int64
        Indices of each triplet's points.

    Returns
    -------
    n : (K, 3) float64
    d : (K,) float64
    """
    k = tri.shape[0]
    n = np.zeros((k, 3))
    d = np.empty(k)
    for j in range(k):
        a, b, c = tri[j, 0], tri[j, 1], tri[j, 2]
        x0, y0, z0 = points[a, 0], points[a, 1], points[a, 2]
        ux, uy, uz = points[b, 0] - x0, points[b, 1] - y0, points[b, 2] - z0
        vx, vy, vz = points[c, 0] - x0, points[c, 1] - y0, points[c, 2] - z0
        nx = uy * vz - uz * vy
        ny = uz * vx - ux * vz
        nz = ux * vy - uy * vx
        norm = np.sqrt(nx * nx + ny * ny + nz * nz)
        if norm > 1e-9:
            nx, ny, nz = nx / norm, ny / norm, nz / norm
            if ny > 0:
                nx, ny, nz = -nx, -ny, -nz
            n[j, 0], n[j, 1], n[j, 2] = nx, ny, nz
        d[j] = -(n[j, 0] * x0 + n[j, 1] * y0 + n[j, 2] * z0)
    return n, d


@numba.njit(**_NJIT)
def plane_split(points: NDArray[np.float64], coeffs: NDArray[np.float64], threshold: float, below: float,
                keep_outliers: bool) -> tuple[int, float, int, NDArray[np.float64]]:  # pragma: no cover - compiled
    """One pass over the points' distances to a plane: inliers, their squared distances, the
    points below, and the outliers; reference: the numpy lines of
    :func:`pointloc.humans.stages.floor_planes` and :func:`~pointloc.humans.stages.refine_floor`.

    Parameters
    ----------
    points : (M, 3) float64, C-contiguous
        Metres.
    coeffs : (4,) float64
        Plane, unit normal.
    threshold : float
        Inlier distance (``|dist| < threshold``), metres.
    below : float
        Points with ``dist < below`` are counted as below, metres.
    keep_outliers : bool
        Also return the points that are not inliers (in order); else an empty array.

    Returns
    -------
    inliers : int
    sum_sq : float
        Sum of the inliers' squared distances, m^2.
    n_below : int
    outliers : (M - inliers, 3) float64 or (0, 3)
    """
    m = points.shape[0]
    a, b, c, e = coeffs[0], coeffs[1], coeffs[2], coeffs[3]
    out = np.empty((m if keep_outliers else 0, 3))
    ninl = 0
    nbelow = 0
    ss = 0.0
    k = 0
    for i in range(m):
        x, y, z = points[i, 0], points[i, 1], points[i, 2]
        dist = x * a + y * b + z * c + e
        if abs(dist) < threshold:
            ninl += 1
            ss += dist * dist
        elif keep_outliers:
            out[k, 0], out[k, 1], out[k, 2] = x, y, z
            k += 1
        if dist < below:
            nbelow += 1
    return ninl, ss, nbelow, out[:k]


@numba.njit(**_NJIT)
def lowest_per_column(points: NDArray[np.float64], column_m: float) -> NDArray[np.float64]:  # pragma: no cover - compiled
    """The lowest point (largest y, camera y down) of each ``column_m`` x ``column_m`` column of
    (x, z), in point order (every point at its column's lowest y); reference
    :func:`pointloc.humans.stages._lowest_per_column`."""
    m = points.shape[0]
    cx = np.empty(m, np.int64)
    cz = np.empty(m, np.int64)
    for i in range(m):
        cx[i] = np.int64(np.floor(points[i, 0] / column_m))
        cz[i] = np.int64(np.floor(points[i, 2] / column_m))
    x0, z0 = cx.min(), cz.min()
    nzc = cz.max() - z0 + 1
    col = (cx - x0) * nzc + (cz - z0)
    low = np.full(col.max() + 1, -np.inf)
    for i in range(m):
        if points[i, 1] > low[col[i]]:
            low[col[i]] = points[i, 1]
    k = 0
    for i in range(m):
        k += points[i, 1] == low[col[i]]
    out = np.empty((k, 3))
    k = 0
    for i in range(m):
        if points[i, 1] == low[col[i]]:
            out[k, 0], out[k, 1], out[k, 2] = points[i, 0], points[i, 1], points[i, 2]
            k += 1
    return out
