"""Fast numpy/OpenCV stages of the floor-grid chain, from depth pixels to voxels (chapter 6).

:class:`pointloc.humans.floorgrid.FloorGrid` runs these on every frame once the floor is
cached. Each function is one stage of the report's chain, timed on its own by the caller, and
returns what the straightforward numpy version returns (the point selection, the wall cells
and the voxel keys are identical; centroids differ only by float rounding, their sums being
taken in float64 instead of float32):

1. :func:`band_pixels` (cut-off and height band): the pixels with ``z <= cutoff`` and height
   ``z G + d`` in ``[min_h, max_h]``, by one float32 pass over the frame. An OpenCV variant
   (``limits=``) keeps the pixels whose depth lies within precomputed per-pixel limits
   (:func:`band_limits`, the band solved for ``z`` and widened by float32 rounding) with one
   ``cv2.inRange`` and runs the exact test on those only; it is faster on a warm cache but
   reads two more frame-sized tables, and measured slower inside the whole chain
   (1.03 against 0.93 ms), so :class:`~pointloc.humans.floorgrid.FloorGrid` uses the plain
   pass.
2. :func:`floor_points` (conversion): floor-frame coordinates ``(z R, z F)`` of the kept
   pixels from per-pixel ray tables, their 5 cm floor cell and their voxel key.
3. :func:`wall_points` (walls and tall furniture): the points of floor cells holding a point
   higher than ``wall_height_m`` are dropped before voxelising (a third or more of the points
   of an indoor frame are walls).
4. :func:`voxelize` (voxel grid): the occupied voxels are the sorted unique int32 keys (one
   ``np.sort`` of the keys alone, no argsort); each point finds its voxel through a dense
   key-to-voxel table and ``np.bincount`` sums the coordinates and counts the points per
   voxel, with no permutation of the points at all.

Clustering is :func:`pointloc.humans.stages.grid_clusters` and the head sub-clusters
:func:`pointloc.humans.stages.head_split`.

Notebook: ``notebooks/06-human-detection.ipynb``.
"""
from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["band_limits", "band_pixels", "floor_points", "stable_order", "voxelize", "wall_points"]

#: Relative float32 rounding allowance of :func:`band_limits` (a few units in the last place).
_EPS = 8.0 * float(np.finfo(np.float32).eps)


def band_limits(
    G: NDArray[np.float32], d: float, min_h: float, max_h: float, cutoff: float
) -> tuple[NDArray[np.float32], NDArray[np.float32]]:
    """Per-pixel depth limits ``[zlo, zhi]`` holding every depth of the height band.

    A pixel whose ray rises ``G`` metres per metre of depth above the floor sees height
    ``z G + d`` at depth ``z``; the band ``min_h <= z G + d <= max_h`` with ``0 < z <= cutoff``
    is an interval of ``z`` (empty when ``zlo > zhi``). It is widened by the depth change
    that a few float32 roundings of ``z G + d`` amount to, so that the exact float32 test of
    :func:`band_pixels` never keeps a pixel outside it (and rarely rejects one inside).

    Parameters
    ----------
    G : (N,) float32
        Height gained per metre of depth, per pixel.
    d : float
        Camera height above the floor, metres.
    min_h, max_h : float
        Height band, metres.
    cutoff : float
        Largest depth, metres.

    Returns
    -------
    zlo, zhi : (N,) float32
        Metres; ``zlo > zhi`` where no depth is in the band.
    """
    g = np.asarray(G, dtype=np.float64)
    ag = np.abs(g)
    with np.errstate(divide="ignore", invalid="ignore"):
        za = (min_h - d) / g
        zb = (max_h - d) / g
        # height error of z G + d in float32, as a depth error along this ray
        slack = _EPS * (cutoff * ag + 2.0 * abs(d) + abs(min_h) + abs(max_h)) / ag
    lo = np.where(g > 0, za, np.where(g < 0, zb, 0.0))
    hi = np.where(g > 0, zb, np.where(g < 0, za, np.inf))
    if not (min_h <= d <= max_h):  # a level ray sees the constant height d
        hi = np.where(g == 0, -1.0, hi)
    slack = np.where(ag > 0, slack, 0.0)
    lo = np.maximum(lo * (1.0 - _EPS) - slack, 0.0)
    hi = np.minimum(hi * (1.0 + _EPS) + slack, cutoff * (1.0 + _EPS))
    empty = ~(lo <= hi)
    lo[empty], hi[empty] = 1.0, -1.0
    return lo.astype(np.float32), hi.astype(np.float32)


def band_pixels(
    z: NDArray[np.float32],
    G: NDArray[np.float32],
    d: float,
    min_h: float,
    max_h: float,
    cutoff: float,
    limits: tuple[NDArray[np.float32], NDArray[np.float32]] | None = None,
) -> tuple[NDArray[np.int64], NDArray[np.float32], NDArray[np.float32]]:
    """Pixels within the cut-off and the height band, with their depth and height.

    Exactly the pixels where, in float32, ``h = z G + d`` satisfies ``min_h <= h <= max_h``
    and ``z <= cutoff`` (NaN depths never do).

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
    limits : (zlo, zhi), optional
        :func:`band_limits` for these ``G``, ``d`` and band (the fast path); without them the
        whole frame is tested in numpy.

    Returns
    -------
    idx : (M,) int64
        Flat pixel indices, increasing.
    zk, hk : (M,) float32
        Depth and height above the floor of those pixels, metres.
    """
    lo_h, hi_h, zc, d32 = np.float32(min_h), np.float32(max_h), np.float32(cutoff), np.float32(d)
    if limits is None:
        h = z * G
        h += d32
        with np.errstate(invalid="ignore"):
            keep = (h >= lo_h) & (h <= hi_h) & (z <= zc) & (z > 0)  # 0 = no depth (RealSense)
        idx = np.flatnonzero(keep)
        return idx, z.take(idx), h.take(idx)
    import cv2

    mask = cv2.inRange(z, limits[0], limits[1])  # 255 inside [zlo, zhi], 0 elsewhere and NaN
    cv2.bitwise_and(mask, 1, dst=mask)
    idx = np.flatnonzero(mask.view(np.bool_))
    zk = z.take(idx)
    hk = zk * G.take(idx)
    hk += d32
    ok = (hk >= lo_h) & (hk <= hi_h) & (zk <= zc)
    if not ok.all():  # the few pixels inside the widened limits but outside the band
        bad = np.flatnonzero(~ok)
        idx, zk, hk = np.delete(idx, bad), np.delete(zk, bad), np.delete(hk, bad)
    return idx, zk, hk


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
    cell: NDArray[np.integer], hk: NDArray[np.float32], wall_height_m: float, ncell: int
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

    Returns
    -------
    keep : (J,) int64 or None
        Indices of the points kept, increasing; None when there is no wall cell (all kept).
    wall_cells : (ncell,) bool
        The wall cells.
    """
    tall = np.flatnonzero(hk >= np.float32(wall_height_m))
    wall = np.zeros(ncell, bool)
    if tall.size == 0:
        return None, wall
    wall[cell.take(tall)] = True
    return np.flatnonzero(~wall.take(cell)), wall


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
