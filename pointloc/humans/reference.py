"""Which numpy reference each numba kernel of chapter 6 must match (the one place that says so).

The kernels in :mod:`pointloc.humans.kernels` are the implementation; every kernel has one
plain numpy reference, named here. ``PeopleDetector(backend="numpy")`` runs the references in
place of the kernels. The tests compare each kernel with its reference
(``tests/people/test_kernels_match_references.py``, ``tests/people/test_grid_chain_stages.py``)
and the whole chain on both backends (``tests/people/test_backends_agree.py``: the same people,
positions within 1 mm, confidences within 1e-6), never bit for bit.

Notebook: ``notebooks/06-human-detection.ipynb``.
"""
from __future__ import annotations

__all__ = ["REFERENCES"]

_FG = "pointloc.humans.floorgrid.FloorGrid.candidates (backend='numpy')"

#: Kernel name (in :mod:`pointloc.humans.kernels`) -> its numpy reference.
REFERENCES: dict[str, str] = {
    # conversion and the front of the grid chain
    "organized_points": "pointloc.humans.stages.depth_to_points (organized=True, OpenCV products)",
    "mask_depth_edges": "pointloc.humans.stages.mask_depth_edges",
    "plane_inlier_counts": "pointloc.humans.stages.floor_planes (backend='numpy': the hypotheses' inlier counts)",
    "triplet_planes": "pointloc.humans.stages._plane_from_triplets",
    "plane_split": "pointloc.humans.stages.floor_planes / refine_floor (backend='numpy': inliers, rms, below, the rest)",
    "lowest_per_column": "pointloc.humans.stages._lowest_per_column",
    "band_scatter": "pointloc.humans.stages._band_refit (backend='numpy': mean and scatter of the band's points)",
    "floor_fit_fraction": "pointloc.humans.detector.PeopleDetector._floor_fit_fraction (backend='numpy')",
    "image_voxels": "pointloc.humans.stages.voxel_grid_image (the pixels 0 < z <= cut-off)",
    "floor_ray_tables": "pointloc.humans.floorgrid.FloorGrid ray tables (backend='numpy')",
    "band_floor_points": "pointloc.humans.fastgrid.band_pixels + pointloc.humans.fastgrid.floor_points",
    "wall_filter": "pointloc.humans.fastgrid.wall_points",
    "voxelize": "pointloc.humans.fastgrid.voxelize",
    # clustering
    "voxel_components": "pointloc.humans.stages.grid_clusters",
    "size_rank": "pointloc.humans.stages._filter_sizes",
    "cell_components": "pointloc.humans.floorgrid.FloorGrid._join_fragments (scipy.ndimage.label)",
    "join_fragments": "pointloc.humans.floorgrid.FloorGrid._join_fragments",
    "cluster_members": _FG,
    # head sub-clusters
    "gather_members": _FG,
    "head_split_groups": "pointloc.humans.stages.head_split (group by group)",
    "share_order": _FG,
    "share_segments": _FG,
    # the candidates' measures
    "centroids32": "pointloc.humans.classify._bases",
    "shape_axes": "pointloc.humans.shape.shape_features",
    "shape_matrix": "pointloc.humans.shape.shape_features",
    "group_order": "pointloc.humans.shape.shape_features",
    "torso_depth": "pointloc.humans.shape.shape_features (depth_m)",
    "shape_groups": "pointloc.humans.shape.shape_features",
    "profile_groups": "pointloc.humans.shape._profile",
    "image_profile_groups": "pointloc.humans.shape.image_profile",
    "leg_profile_groups": "pointloc.humans.shape.leg_profile",
    "support_check": "pointloc.humans.classify.support",
    "support_checks": "pointloc.humans.classify.support",
    "occlusion_counts": "pointloc.humans.groups.occlusion_fractions (backend='numpy')",
    "neighbours": "pointloc.humans.groups.neighbour_measures (backend='numpy')",
    "score_minima": "pointloc.humans.shape.shape_score",
    # the classifier
    "tree_decision": "pointloc.humans.boost.BoostedTrees.decision (backend='numpy')",
}
