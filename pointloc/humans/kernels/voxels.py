"""Numba kernels of chapter 6's whole-frame setup: the camera-aligned voxel grid of a frame
(the floor fit's input) and the floor grid's ray tables (see :mod:`pointloc.humans.kernels`;
each kernel's numpy reference is named in :data:`pointloc.humans.reference.REFERENCES`)."""
from __future__ import annotations

import numba
import numpy as np
from numpy.typing import NDArray

__all__ = ["image_voxels", "floor_ray_tables"]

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
