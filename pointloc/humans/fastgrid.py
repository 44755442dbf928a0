"""Fast numpy/OpenCV stages of the floor-grid chain, from depth pixels to voxels (chapter 6).

:class:`pointloc.humans.floorgrid.FloorGrid` runs these on every frame once the floor is
cached. Each function is one stage of the report's chain, timed on its own by the caller, and
returns what the straightforward numpy version returns (the point selection, the wall cells
and the voxel keys are identical; centroids differ only by float rounding, their sums being
taken in float64 instead of float32):

1. :func:`band_pixels` (cut-off and height band): the pixels with ``0 < z <= cutoff`` and
   height ``z G + d`` in ``[min_h, max_h]``, by one float32 pass over the frame (an OpenCV
   ``inRange`` test on precomputed per-pixel depth limits was tried: faster on a warm cache,
   slower inside the whole chain, 1.03 against 0.93 ms, so it was dropped).
2. :func:`floor_points` (conversion): floor-frame coordinates ``(z R, z F)`` of the kept
   pixels from per-pixel ray tables, their 5 cm floor cell and their voxel key.
3. :func:`wall_points` (walls and tall furniture): the points of floor cells holding a point
   higher than ``wall_height_m`` (and, with ``mid_height_m``, also one just below it: a low
   ceiling seen at range is no wall) are dropped before voxelising (a third or more of the
   points of an indoor frame are walls), and so are points above ``drop_above_m``.
4. :func:`voxelize` (voxel grid): the occupied voxels are the sorted unique int32 keys (one
   ``np.sort`` of the keys alone, no argsort); each point finds its voxel through a dense
   key-to-voxel table and ``np.bincount`` sums the coordinates and counts the points per
   voxel, with no permutation of the points at all.

Clustering is :func:`pointloc.humans.stages.grid_clusters` and the head sub-clusters
:func:`pointloc.humans.stages.head_split`.

The detector runs the numba twins of these stages (:mod:`pointloc.humans.kernels`, the same
results, one pass each); these numpy versions are the reference they are tested against and
the path taken when ``FloorGrid(..., backend="numpy")`` or the grid is too large for a dense table.

Notebook: ``notebooks/06-human-detection.ipynb``.
"""
from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["band_pixels", "floor_points", "stable_order", "voxelize", "wall_points"]

def band_pixels(
    z: NDArray[np.float32],
    G: NDArray[np.float32],
    d: float,
    min_h: float,
    max_h: float,
    cutoff: float,
) -> tuple[NDArray[np.int64], NDArray[np.float32], NDArray[np.float32]]:
    """Pixels within the cut-off and the height band, with their depth and height.

    Exactly the pixels where, in float32, ``h = z G + d`` satisfies ``min_h <= h <= max_h``
    and ``0 < z <= cutoff`` (NaN depths never do; 0 is a RealSense pixel with no depth).

    Parameters
    ----------
    z : (N,) float32
        Depth of every pixel (the frame raveled), metres, NaN unknown.
    G : (N,) float32
        Height per metre of depth of every pixel.
    d : float
        Camera height above the floor, metres.
    min_h, max_h, cutoff : float
        Height band and cut-off, metres.

    Returns
    -------
    idx : (M,) int64
        Flat pixel indices, increasing.
    zk, hk : (M,) float32
        Depth and height above the floor of those pixels, metres.
    """
    lo_h, hi_h, zc, d32 = np.float32(min_h), np.float32(max_h), np.float32(cutoff), np.float32(d)
    h = z * G
    h += d32
    with np.errstate(invalid="ignore"):
        keep = (h >= lo_h) & (h <= hi_h) & (z <= zc) & (z > 0)
    idx = np.flatnonzero(keep)
    return idx, z.take(idx), h.take(idx)


def floor_points(
    idx: NDArray[np.int64],
    zk: NDArray[np.float32],
    hk: NDArray[np.float32],
    R: NDArray[np.float32],
    F: NDArray[np.float32],
    x0: float,
    y0: float,
    h0: float,
    inv: float,
    ny: int,
    nh: int,
    dtype: type = np.int32,
) -> tuple[NDArray[np.float32], NDArray[np.float32], NDArray[np.integer], NDArray[np.integer]]:
    """Floor-frame coordinates, floor cells and voxel keys of the kept pixels.

    Parameters
    ----------
    idx : (M,) int64
        Flat pixel indices.
    zk, hk : (M,) float32
        Depth and height above the floor, metres.
    R, F : (N,) float32
        Right and forward floor-frame components per metre of depth, per pixel.
    x0, y0 : float
        Floor-grid origin, metres (one cell of margin below every point).
    h0 : float
        Height of the grid's first bin (bin 0 is a margin), metres.
    inv : float
        1 / voxel edge, 1/m.
    ny, nh : int
        Grid cells along forward, and height bins per column.
    dtype : {np.int32, np.int64}
        Integer type of cells and keys (int64 when the grid has 2**31 voxels or more).

    Returns
    -------
    xk, yk : (M,) float32
        Right and forward floor-frame coordinates, metres.
    cell : (M,) int
        Floor cell ``ix ny + iy``.
    key : (M,) int
        Voxel key ``cell nh + ih``.
    """
    inv32 = np.float32(inv)
    xk = zk * R.take(idx)
    yk = zk * F.take(idx)
    t = xk - np.float32(x0)
    t *= inv32
    cell = t.astype(dtype)
    t = yk - np.float32(y0)
    t *= inv32
    cell *= dtype(ny)
    cell += t.astype(dtype)
    t = hk - np.float32(h0)
    t *= inv32
    key = t.astype(dtype)
    key += 1
    key += cell * dtype(nh)
    return xk, yk, cell, key


def wall_points(
    cell: NDArray[np.integer],
    hk: NDArray[np.float32],
    wall_height_m: float,
    ncell: int,
    mid_height_m: float | None = None,
    drop_above_m: float | None = None,
) -> tuple[NDArray[np.int64] | None, NDArray[np.bool_]]:
    """Points outside wall cells (floor cells holding a point higher than ``wall_height_m``).

    Parameters
    ----------
    cell : (M,) int
        Floor cell of each point.
    hk : (M,) float32
        Height of each point above the floor, metres.
    wall_height_m : float
        Metres above the floor.
    ncell : int
        Floor cells.
    mid_height_m : float, optional
        When given, a cell is a wall only if it also holds a point between ``mid_height_m`` and
        ``wall_height_m`` (a wall rises through the heights below; a low ceiling seen at range
        does not).
    drop_above_m : float, optional
        Points higher than this are dropped too, wherever they are (above the highest head).

    Returns
    -------
    keep : (J,) int64 or None
        Indices of the points kept, increasing; None when nothing is dropped (all kept).
    wall_cells : (ncell,) bool
        The wall cells.
    """
    tall = hk >= np.float32(wall_height_m)
    wall = np.zeros(ncell, bool)
    wall[cell[tall]] = True
    if mid_height_m is not None:
        rises = np.zeros(ncell, bool)
        rises[cell[(hk >= np.float32(mid_height_m)) & ~tall]] = True
        wall &= rises
    drop = wall.take(cell)
    if drop_above_m is not None:
        drop |= hk > np.float32(drop_above_m)
    if not drop.any():
        return None, wall
    return np.flatnonzero(~drop), wall


def voxelize(
    key: NDArray[np.integer],
    xk: NDArray[np.float32],
    yk: NDArray[np.float32],
    hk: NDArray[np.float32],
    table: NDArray[np.integer] | None = None,
) -> tuple[NDArray[np.int64], NDArray[np.float32], NDArray[np.int64]]:
    """The voxel grid: occupied voxels in key order, their centroids and point counts.

    Parameters
    ----------
    key : (M,) int
        Voxel key of each point, ``0 <= key < table.size``.
    xk, yk, hk : (M,) float32
        Floor-frame coordinates, metres.
    table : (K,) int32 or int64, optional
        Scratch key-to-voxel table of at least ``max(key) + 1`` entries (overwritten; no
        entry needs resetting between calls, only the keys present are read back). Without
        it each point finds its voxel by binary search in the sorted keys.

    Returns
    -------
    keys : (V,) int64
        Occupied voxel keys, increasing.
    centroids : (V, 3) float32
        Mean (x, y, h) of each voxel's points, metres.
    counts : (V,) int64
        Points per voxel.
    """
    n = key.size
    if n == 0:
        e = np.zeros(0, np.int64)
        return e, np.zeros((0, 3), np.float32), e
    ks = np.sort(key)
    first = np.empty(n, bool)
    first[0] = True
    np.not_equal(ks[1:], ks[:-1], out=first[1:])
    starts = np.flatnonzero(first)
    uniq = ks.take(starts)
    v = uniq.size
    counts = np.empty(v, np.int64)
    np.subtract(starts[1:], starts[:-1], out=counts[:-1])
    counts[-1] = n - starts[-1]
    if table is not None:
        table[uniq] = np.arange(v)
        vid = table.take(key).astype(np.intp, copy=False)  # bincount wants intp
    else:
        vid = np.searchsorted(uniq, key)
    cent = np.empty((v, 3), np.float32)
    for i, c in enumerate((xk, yk, hk)):
        np.divide(np.bincount(vid, weights=c, minlength=v), counts, out=cent[:, i], casting="unsafe")
    return uniq.astype(np.int64), cent, counts


def stable_order(labels: NDArray[np.integer]) -> NDArray[np.intp]:
    """``np.argsort(labels, kind="stable")`` for non-negative integer labels, by numpy's radix
    sort when they fit 8 or 16 bits (several times faster than its int64 merge sort)."""
    if labels.size == 0:
        return np.zeros(0, np.intp)
    top = int(labels.max())
    if int(labels.min()) >= 0 and top < 2**16:
        return np.argsort(labels.astype(np.uint8 if top < 2**8 else np.uint16), kind="stable")
    return np.argsort(labels, kind="stable")
