"""Chapter 3 - the line of sight: from the eye through the fingertip to the pointed object.

Notebook: ``notebooks/03-line-of-sight.ipynb``; chapter text: ``docs/chapters/03-line-of-sight.md``.

The report drew the 2D line from the eye through the fingertip (least squares when several
points are available, its step 3) and searched along it with an SSD window for a colour-uniform
region, a search it called "not functioning optimally", with no recognition of the object.
This module keeps that search as the baseline (:func:`ssd_search`) and adds:

- :func:`segment_objects`: candidate objects as saturated, colour-uniform blobs, with colour
  name and shape class (:func:`classify_color`, :func:`classify_shape`);
- :func:`first_object_on_ray`: the first candidate the 2D ray meets after the fingertip (the
  "2D" method);
- the 3D line of sight on the rectified pair (:func:`stereo_view`, :func:`cast_ray`, the
  default of :func:`pointloc.pipeline.locate`): eye and fingertip triangulated from both views,
  the ray cast into the scene's stereo depth along the 2D line, the first surface it meets;
  :func:`object_seed` and :func:`segment_at` grow the object there;
- object-level 3D tools: :func:`line_of_sight_3d`, :func:`ray_point_distance`,
  :func:`first_object_3d` (first object centre within a tolerance of the ray),
  :func:`match_blobs` and :func:`object_center_3d` (an object's centre from its blob in both
  views).

The chapter's modules, by topic (everything is importable from :mod:`pointloc.los` itself):

- :mod:`pointloc.los.lines`: the 2D and 3D rays, the report's SSD search;
- :mod:`pointloc.los.objects`: object candidates, their colour and shape, their 3D centre;
- :mod:`pointloc.los.stereo`: the rectified pair and the ray cast into its depth;
- :mod:`pointloc.los.segment`: the object grown where the ray hits, objects in 3D.

Pixels are (u, v) floats; 3D points are metres in the left camera frame.
"""
from __future__ import annotations

from .lines import (Ray2D, SearchResult, first_object_3d, fit_line_2d, line_of_sight_2d, line_of_sight_3d,
                    ray_point_distance, ray_roi, ssd_search)
from .objects import (COLOR_NAMES, OBJECT_COLOR_NAMES, Blob, blobs_near_ray, classify_color, classify_shape,
                      first_object_on_ray, match_blobs, object_center_3d, segment_objects)
from .segment import Object3D, classify_blob, object_seed, objects_3d, pointed_through_hand, segment_at
from .stereo import RayCast, RectifiedImage, StereoView, cast_ray, ncc_at_disparities, stereo_view

__all__ = [
    "COLOR_NAMES",
    "Ray2D",
    "Blob",
    "SearchResult",
    "fit_line_2d",
    "line_of_sight_2d",
    "ssd_search",
    "segment_objects",
    "first_object_on_ray",
    "classify_color",
    "OBJECT_COLOR_NAMES",
    "classify_shape",
    "classify_blob",
    "line_of_sight_3d",
    "ray_point_distance",
    "first_object_3d",
    "object_center_3d",
    "match_blobs",
    "StereoView",
    "RectifiedImage",
    "stereo_view",
    "ncc_at_disparities",
    "RayCast",
    "cast_ray",
    "segment_at",
    "object_seed",
    "ray_roi",
    "blobs_near_ray",
    "Object3D",
    "objects_3d",
    "pointed_through_hand",
]
