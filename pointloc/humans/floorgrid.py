"""Our chain once the floor is cached: straight from the depth image to people candidates (ch. 6).

With the floor cached, every pixel's ray has fixed floor-frame components per metre of depth
(precomputed tables ``R``, ``F``, ``G``: right, forward and up per unit ``z``), so a pixel's
floor-frame point is ``(z R, z F, z G + d)``, one multiply per coordinate. The chain on one
frame (:meth:`FloorGrid.candidates`):

1. *cut-off and height band in image space*: keep pixels with ``z <= cutoff`` and height
   ``z G + d`` in ``[min_h, max_h]`` (``pixel_step`` > 1 would take every ``pixel_step``-th
   row and column first; the notebook measures what that costs); the stages' fast paths
   are in :mod:`pointloc.humans.fastgrid`;
2. *floor cells*: the 5 cm floor-plane cell of each kept point;
3. *walls and tall furniture removed early*: every cell holding a point higher than
   ``wall_height_m`` (2.4 m, above any head: the head band ends at 2.3 m) is dropped with its
   points, before voxelising and clustering: walls, pillars, door frames, shelves; a cell is
   a wall only when it also holds points between ``wall_mid_m`` (2.05 m) and 2.4 m (a low
   ceiling, seen at range, is not a wall), and points above the highest head are dropped;
4. *voxels with one integer key*: ``(cell x ny + cell y) nh + height bin`` over a fixed
   floor-aligned grid (one cell of margin on every side, so that +-1 neighbour steps never
   wrap): the sorted unique int32 keys, and centroids summed by ``np.bincount``
   (:func:`~pointloc.humans.fastgrid.voxelize`);
5. *clusters*: 26-connected components of the occupied voxels
   (:func:`~pointloc.humans.stages.grid_clusters` with the grid's strides), vertical gaps of
   up to ``bridge_voxels`` within a floor cell bridged, the report's 100-voxel minimum;
6. *heads*: :func:`~pointloc.humans.stages.head_split` (all clusters in one pass,
   :func:`~pointloc.humans.stages.head_split_groups`) on the clusters' floor-frame voxel
   centroids (highest points within a 30 cm window, 1.3 to 2.3 m, 30 cm apart; each voxel to
   the nearest head within 45 cm); shares smaller than ``min_person_voxels`` are dropped.

The candidates come back as voxel centroids per head, in the camera frame, ready for the same
shape checks as the report's 3D chain.

Steps 1 to 5 and the bookkeeping of step 6 run as numba kernels
(:mod:`pointloc.humans.kernels`: one pass over the pixels, one over the kept points, a dense
key table, segment union-find, counting sorts) with preallocated buffers per grid; they give
exactly what the numpy stages of :mod:`pointloc.humans.fastgrid` give (``FloorGrid(...,
backend="numpy")`` runs those, and ``tests/people/test_grid_chain_stages.py`` compares the two).

Notebook: ``notebooks/06-human-detection.ipynb``.
"""
from __future__ import annotations

import threading
from typing import Any

import numpy as np
from numpy.typing import NDArray

from . import kernels as _K
from .fastgrid import band_pixels, floor_points, stable_order, voxelize, wall_points
from .config import PeopleConfig
from .stages import Plane, floor_basis, grid_clusters, head_split_groups

__all__ = ["FloorGrid"]

#: Largest grid (voxels) given a dense key-to-voxel table (int32, 16 MB); larger grids (long
#: cut-offs) find voxels by binary search instead.
_TABLE_MAX = 1 << 22


_SCRATCH = threading.local()


def _scratch(n: int, ncell: int, nkeys: int) -> tuple[NDArray[np.int32], dict[str, NDArray[Any]]]:
    """The kernels' key table (all -1 between calls) and buffers for ``n`` pixels and ``ncell``
    floor cells: allocated once per thread and size, shared by the floor grids of that thread
    (a folder of unrelated frames makes a grid per frame; the kernels restore the table)."""
    got = getattr(_SCRATCH, "v", None)
    if got is None or got[0] != (n, ncell):
        buf = {"cell": np.empty(n, np.int32), "key": np.empty(n, np.int32), "hk": np.empty(n, np.float32),
               "xk": np.empty(n, np.float32), "yk": np.empty(n, np.float32), "wall": np.zeros(ncell, np.bool_),
               "rises": np.zeros(ncell, np.bool_), "ctab": np.full(ncell, -1, np.int32)}
        table = got[1] if got is not None else np.full(_TABLE_MAX, -1, np.int32)
        got = _SCRATCH.v = ((n, ncell), table, buf)
    return got[1][:nkeys], got[2]


class FloorGrid:
    """Precomputed ray tables for one image size, intrinsics and floor (see the module doc).

    Parameters
    ----------
    shape : (H, W)
        Depth image size.
    intrinsics : (fx, fy, cx, cy)
        Pixels.
    floor : Plane
        Cached floor.
    config : PeopleConfig, optional
        The chain's settings (cut-off, voxel edge and pixel step, the ``grid`` section: height
        band, clusters, walls, heads); default ``PeopleConfig()``.
    backend : {"numba", "numpy"}
        Run the per-frame stages as numba kernels (:mod:`pointloc.humans.kernels`) or as their
        numpy references (:mod:`pointloc.humans.fastgrid`).
    """

    def __init__(self, shape: tuple[int, int], intrinsics: tuple[float, float, float, float], floor: Plane,
                 config: PeopleConfig | None = None, backend: str = "numba") -> None:
        cfg = config if config is not None else PeopleConfig()
        h, w = shape
        fx, fy, cx, cy = intrinsics
        s = int(cfg.voxel.pixel_step)
        if s < 1:
            from ..errors import InputError

            raise InputError(f"pixel_step must be >= 1, got {cfg.voxel.pixel_step}")
        self.shape, self.step, self.config, self.floor = shape, s, cfg, floor
        #: The ``grid`` section (height band, clusters, walls, heads) and the voxel edge and
        #: cut-off (metres), read once.
        self.grid, self.voxel_m, self.cutoff_m = cfg.grid, float(cfg.voxel.edge_m), float(cfg.cutoff.max_z_m)
        ku = (np.arange(0, w, s, dtype=np.float64) - cx) / fx
        kv = (np.arange(0, h, s, dtype=np.float64) - cy) / fy
        B = floor_basis(floor)
        self.B = B
        n = ku.size * kv.size
        self.kernels = backend == "numba"
        if self.kernels:
            # right, forward, up per unit depth: (ku, kv, 1) @ B.T per pixel, in one pass
            self.R, self.F, self.G = (np.empty(n, np.float32) for _ in range(3))
            _K.floor_ray_tables(ku, kv, B, self.R, self.F, self.G)
        else:  # the kernel's reference: the same products, in the same order
            self.R, self.F, self.G = (((B[i, 0] * ku[None, :]) + (B[i, 1] * kv[:, None] + B[i, 2]))
                                      .astype(np.float32).ravel() for i in range(3))
        self.d = np.float32(floor.d)
        vox = self.voxel_m
        self.inv = np.float32(1.0 / vox)
        zc = self.cutoff_m
        # grid bounds: every point within the cut-off (z <= zc) lies inside
        self.x0 = float(np.floor(min(0.0, zc * self.R.min()) / vox) - 1) * vox
        self.y0 = float(np.floor(min(0.0, zc * self.F.min()) / vox) - 1) * vox
        self.nx = int(np.ceil((max(0.0, zc * self.R.max()) - self.x0) / vox)) + 2
        self.ny = int(np.ceil((max(0.0, zc * self.F.max()) - self.y0) / vox)) + 2
        self.h0 = float(cfg.grid.min_height_m)
        self.nh = int(np.ceil((float(cfg.grid.max_height_m) - self.h0) / vox)) + 3  # +1 margin each side
        self.ncell = self.nx * self.ny
        self._table: NDArray[np.int32] | None = None  # key -> voxel scratch table (voxelize)
        self.key_dtype = np.int32 if self.ncell * self.nh < 2**31 else np.int64
        #: The stages run as the numba kernels (``backend="numba"`` and a grid small enough
        #: for a dense key table), else as the numpy stages of :mod:`pointloc.humans.fastgrid`.
        self.kernels = self.kernels and self.ncell * self.nh <= _TABLE_MAX
        self._ktable: NDArray[np.int32] | None = None
        self._buf: dict[str, NDArray[Any]] = {}
        if self.kernels:
            self._ktable, self._buf = _scratch(n, self.ncell, self.ncell * self.nh)

    def _join_fragments(self, keys: NDArray[np.int64], labels: NDArray[np.int64]) -> NDArray[np.int64]:
        """Clusters of at least ``min_cluster_points`` voxels, plus the small ones joined on the floor.

        Far away, depth noise scatters a person's voxels along the rays and 26-connectivity
        breaks the person into fragments smaller than the minimum. Fragments (clusters below
        the minimum) whose floor cells touch (8-neighbours) are joined; a join reaching the
        minimum becomes a cluster too.

        Parameters
        ----------
        keys : (M,) int64
            Sorted voxel keys ``cell nh + height bin``.
        labels : (M,) int64
            Components (size limit ``max_cluster_points`` applied, -1 above it).

        Returns
        -------
        (M,) int64
            Cluster per voxel, 0 = largest, -1 = none.
        """
        from scipy import ndimage

        from .stages import _filter_sizes

        p = self.grid
        mn = int(p.min_cluster_points)
        ok = labels >= 0
        sizes = np.bincount(labels[ok]) if ok.any() else np.zeros(0, np.int64)
        small = ok & (sizes[np.maximum(labels, 0)] < mn) if sizes.size else np.zeros(labels.size, bool)
        big = ok & ~small
        out = np.where(big, labels, -1)
        fi = np.flatnonzero(small)
        if fi.size >= mn:
            if self.kernels:
                cl = _K.cell_components(keys, fi, self.nh, self.ny, self._buf["ctab"])
            else:
                cells = keys[fi] // self.nh
                cx, cy = cells // self.ny, cells % self.ny
                x0, y0 = int(cx.min()), int(cy.min())
                img = np.zeros((int(cx.max()) - x0 + 1, int(cy.max()) - y0 + 1), bool)
                img[cx - x0, cy - y0] = True
                comp, _ = ndimage.label(img, structure=np.ones((3, 3), bool))
                cl = comp[cx - x0, cy - y0]
            off = int(labels.max()) + 1
            out[fi] = cl + off
        keep = out >= 0
        res = np.full(labels.size, -1, np.int64)
        if keep.any():
            _, inv = np.unique(out[keep], return_inverse=True)
            res[keep] = _filter_sizes(inv.ravel().astype(np.int64), mn, int(p.max_cluster_points))
        return res

    def _front_kernels(self, z: NDArray[np.float32], laps: dict[str, float], clock: Any, t: float) -> tuple[
            NDArray[np.int64] | None, NDArray[np.float32], NDArray[np.bool_], float]:
        """Cut-off and height band, floor points, wall cells and voxels by the numba kernels.

        Returns the voxel keys (None when no point is left, the laps then complete), their
        centroids, the wall-cell map and the clock reading after the voxel stage.
        """
        p, b, f32 = self.grid, self._buf, np.float32
        # cut-off, height band and floor-frame coordinates in one pass (fastgrid.band_pixels
        # then fastgrid.floor_points, the same values); its time is the "cutoff" lap, "convert" is 0
        m = _K.band_floor_points(z, self.G, self.R, self.F, self.d, f32(p.min_height_m), f32(p.max_height_m),
                                 f32(self.cutoff_m), f32(self.x0), f32(self.y0), f32(self.h0), self.inv, self.ny,
                                 self.nh, b["xk"], b["yk"], b["hk"], b["cell"], b["key"])
        t1 = clock(); laps["cutoff"] = t1 - t; t = t1
        laps["convert"] = 0.0
        if m == 0:
            laps.update(voxel=0.0, height=0.0, cluster=0.0, subcluster=0.0)
            return None, np.zeros((0, 3), np.float32), b["wall"], t
        mid = self.grid.wall_mid_m
        drop = p.head_max_m + self.voxel_m if self.grid.drop_above_head else 0.0
        m = _K.wall_filter(b["cell"], b["key"], b["xk"], b["yk"], b["hk"], m, f32(self.grid.wall_height_m),
                           mid is not None, f32(mid if mid is not None else 0.0), bool(self.grid.drop_above_head),
                           f32(drop), b["wall"], b["rises"])
        t1 = clock(); laps["height"] = t1 - t; t = t1
        if m == 0:
            laps.update(voxel=0.0, cluster=0.0, subcluster=0.0)
            return None, np.zeros((0, 3), np.float32), b["wall"], t
        uniq, f, _ = _K.voxelize(b["key"], b["xk"], b["yk"], b["hk"], m, self._ktable, b)
        t1 = clock(); laps["voxel"] = t1 - t
        return uniq, f, b["wall"], t1

    def _split_heads(self, f: NDArray[np.float32], labels: NDArray[np.int64],
                     ncl: int) -> list[tuple[NDArray[np.float32], NDArray[np.float64]]]:
        """Step 6: the head sub-clusters of the clusters ``labels`` of the floor-frame voxels
        ``f`` (N, 3): (camera-frame points (M, 3) float32, head (3,)) per head share."""
        p = self.grid
        cands: list[tuple[NDArray[np.float32], NDArray[np.float64]]] = []
        # the voxels of each cluster, cluster by cluster; only clusters reaching the head
        # band (their highest voxel centroid) can hold a head
        if self.kernels:
            mem, gstart, sizes = _K.cluster_members(labels, ncl, np.ascontiguousarray(f[:, 2]),
                                                    np.float32(p.head_min_m))
            okc = sizes
        else:
            member = np.flatnonzero(labels >= 0)
            member = member[stable_order(labels[member])]
            bounds = np.searchsorted(labels[member], np.arange(ncl + 1))
            if ncl:
                top = np.maximum.reduceat(f[:, 2].take(member), bounds[:-1])
                ok_cluster = top >= np.float32(p.head_min_m)
                okc = np.flatnonzero(ok_cluster)
            else:
                okc = np.zeros(0, np.int64)
            if okc.size:
                sizes = bounds[okc + 1] - bounds[okc]
                gstart = np.zeros(okc.size, np.int64)
                np.cumsum(sizes[:-1], out=gstart[1:])
                mem = member[np.repeat(ok_cluster, np.diff(bounds))]
        if okc.size:
            if self.kernels:
                # f.take(mem).astype(float64) and its columns in one gather, then
                # stages.head_split_groups(backend="numba") on them
                fc64, u64, v64, h64 = _K.gather_members(f, mem)
                r = int(np.ceil((p.subcluster_width_m / 2 if p.head_peak_m is None else p.head_peak_m)
                                / self.voxel_m))
                sub, heads, hgroup = _K.head_split_groups(u64, v64, h64, np.ascontiguousarray(gstart, np.int64),
                                                          float(p.head_min_m), float(p.head_max_m),
                                                          float(p.subcluster_width_m), float(p.person_radius_m),
                                                          float(self.voxel_m), r)
            else:
                fc64 = f.take(mem, axis=0).astype(np.float64)
                sub, heads, hgroup = head_split_groups(fc64[:, :2], fc64[:, 2], gstart, p.head_min_m,
                                                       p.head_max_m, p.subcluster_width_m, p.person_radius_m,
                                                       self.voxel_m, peak_m=p.head_peak_m)
            if heads.size:
                fc64[:, 2] -= float(self.d)
                cp = fc64 @ self.B  # floor frame -> camera frame
                # each head's share: the voxels of its group with its label, in voxel order
                nk = int(sub.max()) + 2
                if self.kernels:
                    order, end_at = _K.share_order(sub.astype(np.int64, copy=False), sizes, nk)
                    keep_h, nvox, idx = _K.share_segments(order, end_at, hgroup, nk,
                                                          int(self.grid.min_person_voxels))
                    if keep_h.size:
                        allp = cp.take(idx, axis=0).astype(np.float32)
                        o = 0
                        for j, nv in zip(keep_h.tolist(), nvox.tolist()):
                            cands.append((allp[o:o + nv], cp[heads[j]]))
                            o += nv
                else:
                    share = np.repeat(np.arange(okc.size), sizes) * nk + (sub + 1)
                    order = stable_order(share)
                    end_at = np.cumsum(np.bincount(share, minlength=okc.size * nk))
                    first = np.concatenate((np.zeros(1, np.int64), np.flatnonzero(np.diff(hgroup)) + 1))
                    rank = np.arange(heads.size) - np.repeat(first, np.diff(np.append(first, heads.size)))
                    segs = []
                    for j, (hg, rk) in enumerate(zip(hgroup.tolist(), rank.tolist())):
                        sk = hg * nk + rk + 1
                        a, b = int(end_at[sk - 1]), int(end_at[sk])
                        if b - a >= self.grid.min_person_voxels:
                            segs.append((j, a, b))
                    if segs:
                        # all shares in one take (each share is a contiguous slice of it)
                        allp = cp.take(np.concatenate([order[a:b] for _, a, b in segs]), axis=0).astype(np.float32)
                        o = 0
                        for j, a, b in segs:
                            cands.append((allp[o:o + b - a], cp[heads[j]]))
                            o += b - a
        return cands

    def candidates(self, depth: NDArray[np.float32], keep_debug: bool = False, now: Any = None) -> tuple[
            list[tuple[NDArray[np.float32], NDArray[np.float64]]], int, dict[str, Any], dict[str, float]]:
        """People candidates of one frame.

        Parameters
        ----------
        depth : (H, W) float32
            Metres, NaN unknown.
        keep_debug : bool
            Also return the intermediate arrays.
        now : callable, optional
            Clock for the stage times (default ``time.perf_counter``).

        Returns
        -------
        candidates : list of (points (N, 3) float32, head (3,) float64)
            Voxel centroids and head-top point of each head's sub-cluster, camera frame, metres.
        clusters : int
            Clusters kept (size limits).
        debug : dict
            When asked: ``voxels`` (M, 3) float32 centroids (camera frame) of the in-band
            voxels outside wall cells, ``labels`` (M,) int64 cluster per voxel (-1 none),
            ``wall_cells`` (nx, ny) bool map of the dropped cells, ``x0``, ``y0`` (m) its
            origin and ``cell_m``.
        laps : dict
            Seconds spent in ``cutoff``, ``convert``, ``height`` (wall cells), ``voxel``,
            ``cluster``, ``subcluster``.
        """
        import time

        clock = now or time.perf_counter
        laps: dict[str, float] = {}
        t = clock()
        p = self.grid
        s = self.step
        z = depth[::s, ::s].ravel() if s > 1 else depth.ravel()
        if self.kernels and z.dtype == np.float32:
            uniq, f, wall_cells, t = self._front_kernels(np.ascontiguousarray(z), laps, clock, t)
            if uniq is None:
                return [], 0, {}, laps
        else:
            idx, zk, hk = band_pixels(z, self.G, self.d, p.min_height_m, p.max_height_m, self.cutoff_m)
            t1 = clock(); laps["cutoff"] = t1 - t; t = t1
            if idx.size == 0:
                laps.update(convert=0.0, voxel=0.0, height=0.0, cluster=0.0, subcluster=0.0)
                return [], 0, {}, laps
            # floor-frame points, floor cells and voxel keys (a one-cell margin on every side, so
            # +-1 neighbour steps never wrap)
            xk, yk, cell, key = floor_points(idx, zk, hk, self.R, self.F, self.x0, self.y0, self.h0, self.inv,
                                             self.ny, self.nh, self.key_dtype)
            t1 = clock(); laps["convert"] = t1 - t; t = t1
            # walls and tall furniture, removed before voxelising: cells holding a point above
            # any head
            keep, wall_cells = wall_points(
                cell, hk, self.grid.wall_height_m, self.ncell, mid_height_m=self.grid.wall_mid_m,
                drop_above_m=p.head_max_m + self.voxel_m if self.grid.drop_above_head else None)
            if keep is not None:
                key, xk, yk, hk = key.take(keep), xk.take(keep), yk.take(keep), hk.take(keep)
            t1 = clock(); laps["height"] = t1 - t; t = t1
            if key.size == 0:
                laps.update(voxel=0.0, cluster=0.0, subcluster=0.0)
                return [], 0, {}, laps
            if self._table is None and self.ncell * self.nh <= _TABLE_MAX:
                self._table = np.empty(self.ncell * self.nh, np.int32)
            uniq, f, _ = voxelize(key, xk, yk, hk, self._table)
            t1 = clock(); laps["voxel"] = t1 - t; t = t1
        mn = 1 if self.grid.join_fragments else p.min_cluster_points
        if self.kernels:
            comp = _K.voxel_components(uniq, self.ny * self.nh, self.nh, 1, int(self.grid.bridge_voxels))
            if self.grid.join_fragments:
                labels = _K.join_fragments(uniq, comp, self.nh, self.ny, int(p.min_cluster_points),
                                           int(p.max_cluster_points), self._buf["ctab"])
            else:
                labels = _K.size_rank(comp, int(comp.max()) + 1, mn, int(p.max_cluster_points))
        else:
            labels = grid_clusters(uniq, mn, p.max_cluster_points, (self.ny * self.nh, self.nh, 1),
                                   bridge=int(self.grid.bridge_voxels))
            if self.grid.join_fragments:
                labels = self._join_fragments(uniq, labels)
        ncl = int(labels.max() + 1) if labels.size else 0
        t1 = clock(); laps["cluster"] = t1 - t; t = t1
        cands: list[tuple[NDArray[np.float32], NDArray[np.float64]]] = []
        debug: dict[str, Any] = {}
        if ncl or keep_debug:
            cands = self._split_heads(f, labels, ncl)
            if keep_debug:
                fd = f.astype(np.float64)
                fd[:, 2] -= float(self.d)
                debug = {"voxels": (fd @ self.B).astype(np.float32), "labels": labels,
                         "wall_cells": wall_cells.reshape(self.nx, self.ny).copy(), "x0": self.x0, "y0": self.y0,
                         "cell_m": float(self.voxel_m)}
        laps["subcluster"] = clock() - t
        return cands, ncl, debug, laps
