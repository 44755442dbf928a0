"""Real-time people detection from depth frames (chapter 6).

The report's chain on a RealSense D435 (640x480, 30 fps), redone on numpy arrays:

- :mod:`~pointloc.humans.stages`: each stage as a function (depth to points, cut-off, voxel
  grid, RANSAC floor, height filter, Euclidean clustering, head sub-clustering) with the
  report's Appendix 1 values as defaults (:data:`REPORT_PARAMS`);
- :mod:`~pointloc.humans.config`: :class:`PeopleConfig`, every setting of the chain in one
  frozen object (units, one sentence each, the report's values), saved and loaded as JSON;
- :mod:`~pointloc.humans.floorgrid`: our chain once the floor is cached (height band per pixel,
  floor-aligned voxels under one integer key, walls dropped as floor cells above any head);
- :mod:`~pointloc.humans.detector`: :class:`PeopleDetector`, the whole chain with a cached
  floor, per-stage timings, and :class:`Person` / :class:`Detection` results;
- :mod:`~pointloc.humans.shape`: shape checks (width, depth, head-and-shoulders profile,
  coverage, spread) and the optional HOG colour check that tell people from human-sized things;
- :mod:`~pointloc.humans.groups`: context measures of a frame's candidates (how much of each
  one's strip something nearer hides on the depth image, the nearest other candidate);
- :mod:`~pointloc.humans.tracker`: :class:`Tracker`, stable ids over frames;
- :mod:`~pointloc.humans.evaluate`: precision/recall against studio truth;
- :mod:`~pointloc.humans.batch`: many frames in parallel with Dask.

Readers for depth PNGs, point clouds and RealSense recordings are in :mod:`pointloc.recordings`.

Notebook: ``notebooks/06-human-detection.ipynb``.
"""
from __future__ import annotations

from .detector import STAGES, Detection, PeopleDetector, Person
from .floorgrid import FloorGrid
from .config import PeopleConfig, describe, load_config, save_config
from .shape import hog_box, hog_score, shape_features, shape_score
from .stages import (
    REPORT_PARAMS,
    Params,
    Plane,
    cutoff,
    depth_to_points,
    euclidean_clusters,
    fit_floor,
    floor_basis,
    floor_planes,
    grid_clusters,
    head_split,
    head_subclusters,
    head_subclusters_bins,
    height_above,
    height_filter,
    voxel_grid,
)
from .tracker import Track, Tracker

__all__ = [
    "STAGES",
    "Detection",
    "PeopleDetector",
    "Person",
    "FloorGrid",
    "PeopleConfig",
    "describe",
    "load_config",
    "save_config",
    "hog_box",
    "hog_score",
    "shape_features",
    "shape_score",
    "REPORT_PARAMS",
    "Params",
    "Plane",
    "cutoff",
    "depth_to_points",
    "euclidean_clusters",
    "fit_floor",
    "floor_basis",
    "floor_planes",
    "grid_clusters",
    "head_split",
    "head_subclusters",
    "head_subclusters_bins",
    "height_above",
    "height_filter",
    "voxel_grid",
    "Track",
    "Tracker",
]
