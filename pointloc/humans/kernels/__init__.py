"""Numba kernels of the per-frame people chain (chapter 6).

Each kernel is one stage of :meth:`pointloc.humans.floorgrid.FloorGrid.candidates` (or the
whole-frame conversion of :func:`pointloc.humans.stages.depth_to_points`, or one measure of
the candidates) written as plain
loops over the pixels or points, so that a stage costs one pass over its data instead of a
dozen numpy passes and temporaries. Each kernel has one plain numpy reference (the registry
:data:`pointloc.humans.reference.REFERENCES` names it); the tests compare what users see (the
same detections, positions within 1 mm, confidences within 1e-6), never the last bits of a
float: a kernel sums and multiplies in its own order.

The kernels use numpy's error model (``error_model="numpy"``): a float division by zero gives
inf or NaN instead of raising, which lets LLVM drop the per-division zero tests from the loops
(no kernel divides by zero on valid input, and the quotients themselves are unchanged).

The kernels are compiled on first use and cached on disk (``cache=True``, in
``__pycache__``); a fresh checkout pays the compile once (a few seconds for all of them), and
:func:`warm_up` runs them on a tiny input so that a benchmark's timed frames never include it.

Modules: :mod:`~pointloc.humans.kernels.frame` (the frame's stages),
:mod:`~pointloc.humans.kernels.floorfit` (the first frame: the whole frame's voxel grid, the floor
RANSAC, the floor grid's ray tables), :mod:`~pointloc.humans.kernels.heads` (head sub-clusters),
:mod:`~pointloc.humans.kernels.measures` (shape measures, trees) and
:mod:`~pointloc.humans.kernels.image` (depth-image measures); everything is importable from
here.

Notebook: ``notebooks/06-human-detection.ipynb``.
"""
from __future__ import annotations

import numpy as np

from . import frame as _frame
from . import heads as _heads
from . import image as _image
from . import measures as _measures
from . import floorfit as _floorfit
from .frame import *  # noqa: F401,F403
from .heads import *  # noqa: F401,F403
from .image import *  # noqa: F401,F403
from .measures import *  # noqa: F401,F403
from .floorfit import *  # noqa: F401,F403
from .measures import _rank_value  # noqa: F401

__all__ = [*_frame.__all__, *_heads.__all__, *_floorfit.__all__, *_measures.__all__, *_image.__all__, "warm_up"]


def warm_up() -> None:
    """Compile (or load from the cache) every kernel by running it on a tiny input."""
    z = np.ones((2, 2), np.float32)
    k = np.zeros(2, np.float32)
    organized_points(z, k, k, np.empty((2, 2, 3), np.float32))
    zf = z.ravel()
    f32 = np.float32
    xk, yk, hk = np.empty(4, np.float32), np.empty(4, np.float32), np.empty(4, np.float32)
    cell, key = np.empty(4, np.int32), np.empty(4, np.int32)
    m = band_floor_points(zf, zf, zf, zf, f32(0.0), f32(0.0), f32(2.0), f32(6.0), f32(-1.0), f32(-1.0), f32(0.0),
                          f32(20.0), 3, 3, xk, yk, hk, cell, key)
    cell[:m] = 0
    key[:m] = 0
    wall, rises = np.zeros(1, np.bool_), np.zeros(1, np.bool_)
    m = wall_filter(cell, key, xk, yk, hk, m, f32(2.4), True, f32(2.0), True, f32(2.4), wall, rises)
    table = np.full(8, -1, np.int32)
    uniq, _, _ = voxelize(key, xk, yk, hk, m, table)
    voxel_components(uniq, 4, 2, 1)
    plane_inlier_counts(np.zeros((4, 3)), np.ones((2, 3)), np.zeros(2), 0.02)
    band_scatter(np.zeros((4, 3)), np.ones(4), 0.02)
    voxel_components(uniq, 4, 2, 1, 3)
    cell_components(uniq, np.zeros(uniq.size, np.int64), 1, 1, table)
    join_fragments(uniq, voxel_components(uniq, 4, 2, 1), 1, 1, 1, 10, table)
    size_rank(np.zeros(2, np.int64), 1, 1, 10)
    cluster_members(np.zeros(2, np.int64), 1, np.ones(2, np.float32), np.float32(1.0))
    share_order(np.zeros(2, np.int64), np.full(1, 2), 2)
    tree_decision(np.zeros((1, 1)), np.zeros((1, 1), np.int64), np.zeros((1, 1)), np.zeros((1, 2)), 1, 0.0)
    floor_fit_fraction(np.ones((9, 9), np.float32), np.ones((9, 9), np.float32), np.float32(0.0), np.float32(4.0),
                       np.float32(0.06), np.float32(-0.18))
    support_check(np.ones((3, 3), np.float32), np.ones((8, 8), np.float32), 5.0, 5.0, 3.5, 3.5, 0.3, 0.3)
    hh = np.linspace(0.0, 1.8, 12)
    bands = np.ones(18)
    shape_groups(hh, hh.copy(), np.arange(12), np.zeros(1, np.int64), np.full(1, 12), np.full(1, 1.8),
                 np.full(1, 15), 0.05, bands)
    profile_groups(hh, hh.copy(), np.zeros(1, np.int64), np.full(1, 12), np.full(1, 1.8), 0.05, 25)
    dep = np.full((8, 8), 2.0, np.float32)
    up = np.array([0.0, -1.0, 0.0])
    hd = np.array([[0.0, 0.0, 2.0]])
    one = np.full(1, 0.01)
    image_profile_groups(dep, 5.0, 5.0, 3.5, 3.5, hd, up, one, np.arange(0.0, 0.61, 0.02), 0.3)
    leg_profile_groups(dep, 5.0, 5.0, 3.5, 3.5, hd, up, one, one, np.arange(0.3, 0.91, 0.05), 0.35, 0.3)
    hs = np.array([1.7, 1.6, 0.9, 1.75])
    head_split_groups(hs, hs.copy(), hs.copy(), np.array([0, 2]), 1.3, 2.3, 0.3, 0.35, 0.05, 2)
    occlusion_counts(dep, 5.0, 5.0, 3.5, 3.5, hd, np.full((1, 2), 0.5), np.zeros((1, 2), np.int64), up,
                     np.array([1.0, 0.0, 0.0]), np.array([-0.1, 0.1]), one)
    torso_depth(hh, hh.copy(), np.zeros(1, np.int64), np.full(1, 12), np.full(1, 1.8), bands)
    centroids32(np.ones((3, 3), np.float32), np.zeros(1, np.int64), np.full(1, 3))
    support_checks(np.ones((3, 3), np.float32), np.zeros(1, np.int64), np.full(1, 3), np.zeros(1, np.int64),
                   np.ones((8, 8), np.float32), 5.0, 5.0, 3.5, 3.5, 0.3, 0.3)
    neighbours(np.ones((2, 3)), 0.8, 3.0)
    mask_depth_edges(dep, 0.06, np.empty_like(dep))
    image_voxels(dep, np.zeros(8, np.float32), np.zeros(8, np.float32), 6.0, 0.05, np.full(64, -1, np.int32))
    r = np.empty(4, np.float32)
    floor_ray_tables(np.zeros(2), np.zeros(2), np.eye(3), r, r.copy(), r.copy())
    pts = np.array([[0.0, 1.0, 1.0], [1.0, 1.0, 1.0], [0.0, 1.0, 2.0], [1.0, 1.2, 2.0]])
    triplet_planes(pts, np.array([[0, 1, 2]]))
    plane_split(pts, np.array([0.0, -1.0, 0.0, 1.0]), 0.03, -0.09, True)
    lowest_per_column(pts, 0.2)
    _warm_up_glue()


def _warm_up_glue() -> None:
    shape_axes(np.ones((3, 3)), np.zeros(1, np.int64), np.full(1, 3))
    group_order(np.arange(3), np.zeros(1, np.int64), np.full(1, 3))
    hh = np.linspace(0.0, 1.8, 12)
    shape_matrix(hh, hh.copy(), hh.copy(), np.arange(12), np.zeros(1, np.int64), np.full(1, 12), np.full(1, 1.8),
                 np.ones(1), 0.05, 25, np.ones(18))
    score_minima(np.ones((1, 12)), np.ones(1))
    gather_members(np.ones((3, 3), np.float32), np.arange(3))
    share_segments(np.arange(3), np.arange(3), np.zeros(1, np.int64), 2, 1)
