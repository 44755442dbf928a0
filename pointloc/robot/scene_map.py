"""The floor obstacle map of a scene, from its stereo pair and the rig (chapter 7).

The course planner needs every thing the car can run into, not only the object pointed at.
:func:`map_scene` builds that map from the two images and the calibration alone:

1. **Depth.** The pair is rectified (:func:`pointloc.los.stereo_view`) and matched densely at
   ``scale`` (half) resolution with :func:`pointloc.depth.dense_disparity` (OpenCV's SGBM,
   left-right checked). Both images are padded on the left by the disparity range first, so
   that the left image's left columns, which SGBM leaves empty, are matched too. Every pixel
   with a disparity becomes a 3D point in the left camera frame, then a floor-frame point
   (floor X, Z and height above the floor, :class:`~pointloc.robot.floor.FloorFrame`).
2. **Table tops.** A table top is a horizontal surface above the car: the heights of the
   points between ``table_height_m`` bounds are histogrammed in 1 cm bins, and of the peaks
   the one whose points cover the largest floor area (2 cm cells where those points are at
   least half of the cell's points, gaps closed, at least ``min_table_area_m2``;
   :func:`find_table`) is the top; the rectangle around its cells (square to the cameras'
   view, as the set-up places the table) gives the table's corners. The car passes under the
   top (it is far higher than the car), so points over the rectangle and above the top less
   ``table_edge_m`` -- the top itself and its front edge, the objects standing on it, an arm
   reaching over it -- are not obstacles. A table stands on legs the cameras do not see
   (they are below the image, under the top): each corner of the rectangle gets a leg circle
   of ``leg_radius_m``.
3. **Everything else reaches the floor.** A camera 1.45 m up sees the tops of things, not what
   is under them, so every other point between ``min_height_m`` and ``max_height_m`` is taken
   to stand on the floor (an object on a stand, the stand, the person). These points are
   binned into ``cell_m`` floor cells (a cell needs ``min_cell_points``), grouped into
   8-connected clusters of cells (after closing ``gap_m`` gaps), and clusters with fewer
   than ``min_cluster_points`` points (stereo outliers) are dropped.
4. **Footprints.** The cameras see a cluster's front; its back is hidden. A cluster at most
   ``max_footprint_m`` wide is cut across the viewing direction into equal pieces at most
   ``piece_m`` wide (two stands side by side, a person), and each piece becomes a circle: its
   width ``w`` across the viewing direction (the cluster's 2nd to 98th percentile, cut
   equally) and its depth ``d`` along it (2nd to 98th percentile) come from the image extent
   and depth; the hidden back is taken to reach at least as deep as the piece is wide
   (``d >= w``), so the circle is centred ``d / 2`` behind the piece's front and is the circle
   around the ``w`` x ``d`` rectangle, radius ``hypot(w, d) / 2`` (``w / sqrt(2)`` for a
   square; at least ``min_radius_m``). Wider clusters (walls) stay as their cells (point
   obstacles). The planner then keeps the car's radius plus its margin from every footprint.
5. **Coloured objects.** Independently of the dense depth, every saturated colour blob of the
   left image (:func:`pointloc.los.segment_objects`) is matched to the right image on its
   epipolar line (:func:`pointloc.los.match_blobs`) and triangulated from the two centroids
   (:func:`pointloc.los.object_center_3d`); a blob that does not rest on a table top stands
   on something reaching the floor and gets a stand-sized circle (the larger of its own
   footprint and :data:`~pointloc.robot.obstacles.STAND_RADIUS_M`). This catches an object
   whose depth SGBM missed.

The target (given by the caller) is taken off the map: the points within ``target_clear_m``
of its floor position (the target and what it stands on) before the clustering, and the
blobs whose centres lie that close.

Notebook: ``notebooks/07-robot-motion.ipynb``.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..camera import StereoRig
from ..errors import DegenerateError, InputError
from .floor import FloorFrame
from .obstacles import STAND_RADIUS_M, FloorMap

__all__ = ["SceneMap", "Footprint", "TableTop", "scene_points", "find_table", "map_scene"]


@dataclass(frozen=True)
class Footprint:
    """One obstacle of the scene map, floor frame.

    Attributes
    ----------
    xz : ndarray, shape (2,)
        Centre of the circle, metres.
    radius_m : float
        Radius of the circle, metres (before the planner's clearance).
    source : str
        ``"depth"`` (a cluster of dense-stereo points), ``"blob"`` (a coloured blob matched
        in both images) or ``"leg"`` (a table leg at a corner of a table top).
    n_points : int
        Points of the cluster (0 for blobs and legs).
    height_m : tuple of float
        Lowest and highest point seen above the floor, metres.
    label : str
        The blob's ``"<colour> <shape>"`` or the kind.
    """

    xz: NDArray[np.float64]
    radius_m: float
    source: str
    n_points: int = 0
    height_m: tuple[float, float] = (0.0, 0.0)
    label: str = ""

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return {"xz_m": [round(float(v), 4) for v in self.xz], "radius_m": round(float(self.radius_m), 4),
                "source": self.source, "n_points": int(self.n_points),
                "height_m": [round(float(v), 4) for v in self.height_m], "label": self.label}


@dataclass(frozen=True)
class TableTop:
    """A horizontal surface above the car (a table top), floor frame.

    Attributes
    ----------
    height_m : float
        Height of the top above the floor, metres.
    mask : ndarray of bool, shape (R, C)
        Floor cells the top covers (rows along Z, columns along X), holes filled.
    origin_xz : ndarray, shape (2,)
        Floor position of the corner of cell (0, 0), metres.
    cell_m : float
        Cell size, metres.
    corners_xz : ndarray, shape (4, 2)
        Corners of the rectangle around the cells (see :func:`find_table`), metres.
    area_m2 : float
        Area of the cells, square metres.
    """

    height_m: float
    mask: NDArray[np.bool_]
    origin_xz: NDArray[np.float64]
    cell_m: float
    corners_xz: NDArray[np.float64]
    area_m2: float

    def contains(self, xz: ArrayLike, margin_m: float = 0.0) -> NDArray[np.bool_]:
        """True (N,) for floor positions (N, 2) over the top: inside its rectangle
        (``corners_xz``, which also covers the parts hidden behind what stands on it) grown by
        ``margin_m``."""
        import cv2

        q = np.asarray(xz, dtype=np.float64).reshape(-1, 2)
        poly = self.corners_xz.astype(np.float32).reshape(-1, 1, 2)
        d = np.array([cv2.pointPolygonTest(poly, (float(x), float(z)), True) for x, z in q]) if len(q) else np.zeros(0)
        return d >= -margin_m

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict: ``height_m``, ``corners_xz_m``, ``area_m2``."""
        return {"height_m": float(self.height_m), "corners_xz_m": self.corners_xz.tolist(),
                "area_m2": float(self.area_m2)}


@dataclass
class SceneMap:
    """Result of :func:`map_scene`.

    Attributes
    ----------
    floor_map : FloorMap
        What the planner must avoid: the footprint circles and the cells of wide clusters.
    footprints : list of Footprint
        The circles, with where each came from.
    tables : list of TableTop
        The table tops found (at most one in a pointing scene).
    points_floor : ndarray, shape (N, 3)
        The scene's points in the floor frame ``(X, height, Z)``, metres (for figures).
    obstacle_mask : ndarray of bool, shape (N,)
        Which of ``points_floor`` counted as obstacles.
    timing_ms : dict
        Milliseconds per stage.
    """

    floor_map: FloorMap
    footprints: list[Footprint] = field(default_factory=list)
    tables: list[TableTop] = field(default_factory=list)
    points_floor: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 3)))
    obstacle_mask: NDArray[np.bool_] = field(default_factory=lambda: np.zeros(0, bool))
    timing_ms: dict[str, float] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict: ``footprints``, ``tables``, ``n_cell_points`` (the cells of wide
        clusters, walls, kept as point obstacles: only their number) and ``timing_ms``."""
        return {"footprints": [f.to_dict() for f in self.footprints], "tables": [t.to_dict() for t in self.tables],
                "n_cell_points": int(len(self.floor_map.points)),
                "timing_ms": {k: round(float(v), 3) for k, v in self.timing_ms.items()}}


def scene_points(
    left: ArrayLike, right: ArrayLike, rig: StereoRig, scale: float = 0.5, min_depth_m: float = 0.6,
    block_size: int = 5,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """3D points of a stereo pair from dense SGBM disparity.

    Parameters
    ----------
    left, right : ndarray, uint8, shape (H, W, 3)
        The raw stereo pair (RGB).
    rig : StereoRig
    scale : float
        Matching resolution relative to the images (0 < scale <= 1).
    min_depth_m : float
        Nearest depth searched, metres (sets the disparity range).
    block_size : int
        SGBM block, pixels at ``scale``.

    Returns
    -------
    points : ndarray, shape (N, 3)
        Left-camera-frame points, metres.
    uv : ndarray, shape (N, 2)
        Their pixels in the rectified left image at full resolution.
    """
    import cv2

    from .. import los
    from ..depth import dense_disparity

    if not (0 < scale <= 1) or not min_depth_m > 0:
        raise InputError(f"scale must be in (0, 1] and min_depth_m > 0, got {scale}, {min_depth_m}")
    view = los.stereo_view(rig, left, right)
    H, W = view.left.shape[:2]
    w, h = max(16, int(round(W * scale))), max(16, int(round(H * scale)))
    sx, sy = w / W, h / H
    Ls = cv2.resize(np.asarray(view.left), (w, h), interpolation=cv2.INTER_AREA)
    Rs = cv2.resize(np.asarray(view.right), (w, h), interpolation=cv2.INTER_AREA)
    dmax = int(math.ceil(view.f * sx * view.baseline / min_depth_m / 16.0) * 16)
    pad = ((0, 0), (dmax, 0), (0, 0))
    D = dense_disparity(np.pad(Ls, pad, mode="edge"), np.pad(Rs, pad, mode="edge"),
                        max_disparity=dmax, min_disparity=1, block_size=block_size)[:, dmax:]
    vv, uu = np.nonzero(np.isfinite(D) & (D > 0.5))
    d = D[vv, uu].astype(np.float64) / sx
    uv = np.column_stack([(uu + 0.5) / sx - 0.5, (vv + 0.5) / sy - 0.5])
    pts = view.to_left_frame(view.point(uv, d))
    return pts, uv


def _cells(xz: NDArray[np.float64], cell_m: float, origin: NDArray[np.float64], shape: tuple[int, int]
           ) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    ij = np.floor((xz - origin) / cell_m).astype(np.int64)
    i = np.clip(ij[:, 1], 0, shape[0] - 1)
    j = np.clip(ij[:, 0], 0, shape[1] - 1)
    return i, j


def find_table(
    points_floor: ArrayLike,
    table_height_m: tuple[float, float] = (0.45, 1.3),
    band_m: float = 0.02,
    min_table_area_m2: float = 0.05,
    min_part_area_m2: float = 0.03,
    min_band_fraction: float = 0.5,
    cell_m: float = 0.02,
    close_m: float = 0.16,
    square: bool = True,
) -> TableTop | None:
    """The largest horizontal surface above the car among floor-frame points.

    A floor cell belongs to a horizontal surface at height ``c`` when at least two of its points
    and ``min_band_fraction`` of them lie within ``band_m`` of ``c`` (a vertical surface, such
    as a person standing behind the table, spreads its points over many heights). Candidate
    heights are the peaks of the 1 cm height histogram; the one whose cells (closed, parts of
    at least ``min_part_area_m2``, holes filled) cover the largest area wins.

    Parameters
    ----------
    points_floor : array_like, shape (N, 3)
        Points ``(X, height, Z)`` in metres.
    table_height_m : (float, float)
        Heights a table top may have, metres.
    band_m : float
        Half thickness of the top's height band, metres.
    min_table_area_m2, min_part_area_m2 : float
        Floor area the top, and each separate part of it, must cover, square metres.
    min_band_fraction : float
        Share of a cell's points that must be in the band.
    cell_m : float
        Cell size, metres.
    close_m : float
        Gaps in the top's cells up to this wide are closed (where objects on the table hide
        the top, or the top is too plain to match), metres.
    square : bool
        The table stands square to the cameras' view, as the set-up places it: its rectangle
        is the bounding box of the cells along the floor frame's X and Z (a partly hidden top
        gives a minimum-area rectangle of arbitrary turn). False: the minimum-area rectangle.

    Returns
    -------
    TableTop or None
    """
    import cv2
    from scipy import ndimage

    p = np.asarray(points_floor, dtype=np.float64).reshape(-1, 3)
    h = p[:, 1]
    sel = (h >= table_height_m[0]) & (h <= table_height_m[1])
    if sel.sum() < 50:
        return None
    xz_all = p[:, [0, 2]]
    lo = xz_all.min(axis=0) - 2 * cell_m
    shape = (int(math.ceil((xz_all[:, 1].max() - lo[1]) / cell_m)) + 3,
             int(math.ceil((xz_all[:, 0].max() - lo[0]) / cell_m)) + 3)
    i_all, j_all = _cells(xz_all, cell_m, lo, shape)
    n_all = np.zeros(shape, np.int32)
    np.add.at(n_all, (i_all, j_all), 1)
    bins = np.arange(table_height_m[0], table_height_m[1] + 0.01, 0.01)
    hist, edges = np.histogram(h[sel], bins=bins)
    sm = np.convolve(hist, np.ones(3), mode="same")
    best: TableTop | None = None
    tried: list[float] = []
    padded = np.r_[-1.0, sm, -1.0]
    peaks = [k for k in range(len(sm)) if sm[k] >= 50 and padded[k + 1] >= padded[k] and padded[k + 1] > padded[k + 2]]
    for k in sorted(peaks, key=lambda q: -sm[q])[:8]:
        centre = float(0.5 * (edges[k] + edges[k + 1]))
        if any(abs(centre - t) < 2 * band_m for t in tried):
            continue
        tried.append(centre)
        band = sel & (np.abs(h - centre) <= band_m)
        if band.sum() < 50:
            continue
        centre = float(np.median(h[band]))
        band = sel & (np.abs(h - centre) <= band_m)
        n_band = np.zeros(shape, np.int32)
        np.add.at(n_band, (i_all[band], j_all[band]), 1)
        occ = (n_band >= 2) & (n_band >= min_band_fraction * n_all)
        k_close = max(1, int(round(close_m / cell_m / 2)))
        occ = ndimage.binary_closing(occ, structure=np.ones((3, 3)), iterations=k_close) | occ
        lab, n = ndimage.label(occ, structure=np.ones((3, 3)))
        if n == 0:
            continue
        sizes = np.asarray(ndimage.sum(occ, lab, index=np.arange(1, n + 1))) * cell_m * cell_m
        keep = np.flatnonzero(sizes >= min_part_area_m2) + 1
        area = float(sizes[keep - 1].sum()) if len(keep) else 0.0
        if area < min_table_area_m2 or (best is not None and area <= best.area_m2):
            continue
        mask = ndimage.binary_fill_holes(np.isin(lab, keep))
        ci, cj = np.nonzero(mask)
        cx = lo[0] + (cj + 0.5) * cell_m
        cz = lo[1] + (ci + 0.5) * cell_m
        pts = np.concatenate([np.column_stack([cx + dx, cz + dz]) for dx in (-cell_m / 2, cell_m / 2)
                              for dz in (-cell_m / 2, cell_m / 2)]).astype(np.float32)
        if square:
            (x0, z0), (x1, z1) = pts.min(axis=0), pts.max(axis=0)
            corners = np.array([[x0, z0], [x1, z0], [x1, z1], [x0, z1]], dtype=np.float64)
        else:
            corners = cv2.boxPoints(cv2.minAreaRect(pts)).astype(np.float64)
        best = TableTop(centre, mask, lo.copy(), float(cell_m), corners, float(mask.sum()) * cell_m * cell_m)
    return best


def _depth_footprints(xz: NDArray[np.float64], hz: NDArray[np.float64], cell_m: float, min_cell_points: int,
                      gap_m: float, min_cluster_points: int, max_footprint_m: float, piece_m: float,
                      min_radius_m: float) -> tuple[list[Footprint], NDArray[np.float64]]:
    """Footprints of the obstacle points' clusters on the floor (step 4 of :func:`map_scene`).

    Parameters
    ----------
    xz : ndarray, shape (N, 2)
        Obstacle points on the floor (x right, z forward), metres.
    hz : ndarray, shape (N,)
        Their heights above the floor, metres.
    cell_m, min_cell_points, gap_m, min_cluster_points, max_footprint_m, piece_m, min_radius_m
        As in :func:`map_scene`.

    Returns
    -------
    footprints : list of Footprint
        A circle per piece of every cluster up to ``max_footprint_m`` wide.
    cell_points : ndarray, shape (M, 2)
        The occupied cells of wider clusters (point obstacles), metres.
    """
    from scipy import ndimage

    footprints: list[Footprint] = []
    cell_points = np.zeros((0, 2))
    if len(xz) >= min_cluster_points:
        lo = xz.min(axis=0) - 3 * cell_m
        shape = (int(math.ceil((xz[:, 1].max() - lo[1]) / cell_m)) + 4, int(math.ceil((xz[:, 0].max() - lo[0]) / cell_m)) + 4)
        grid = np.zeros(shape, np.int32)
        i, j = _cells(xz, cell_m, lo, shape)
        np.add.at(grid, (i, j), 1)
        occ = grid >= min_cell_points
        k = max(1, int(round(gap_m / cell_m / 2)))
        joined = ndimage.binary_closing(occ, structure=np.ones((3, 3)), iterations=k) | occ
        lab, n = ndimage.label(joined, structure=np.ones((3, 3)))
        point_lab = lab[i, j] * occ[i, j]
        cells_out = []
        for c in range(1, n + 1):
            mine = point_lab == c
            if mine.sum() < min_cluster_points:
                continue
            q = xz[mine]
            # directions: across = perpendicular to the viewing direction of the cluster
            centre = np.median(q, axis=0)
            view_dir = centre / max(float(np.hypot(*centre)), 1e-9)
            across = np.array([view_dir[1], -view_dir[0]])
            a = q @ across
            r = q @ view_dir
            a0, a1 = np.percentile(a, [2, 98])
            width = float(a1 - a0)
            hh = hz[mine]
            if width <= max_footprint_m:
                # pieces at most piece_m wide, each with its own circle
                k_pieces = max(1, int(math.ceil(width / piece_m - 1e-9)))
                edges = np.linspace(a0, a1, k_pieces + 1)
                for kp in range(k_pieces):
                    lo_a = -np.inf if kp == 0 else edges[kp]
                    hi_a = np.inf if kp == k_pieces - 1 else edges[kp + 1]
                    sub = (a >= lo_a) & (a <= hi_a)
                    if not sub.any():
                        continue
                    w_k = float(edges[kp + 1] - edges[kp])
                    rr0, rr1 = (float(v) for v in np.percentile(r[sub], [2, 98]))
                    d_k = max(w_k, rr1 - rr0)
                    cxz = 0.5 * (edges[kp] + edges[kp + 1]) * across + (rr0 + 0.5 * d_k) * view_dir
                    footprints.append(Footprint(cxz, max(min_radius_m, 0.5 * math.hypot(w_k, d_k)), "depth",
                                                int(sub.sum()), (float(hh[sub].min()), float(hh[sub].max())), "object"))
            else:
                ci, cj = np.nonzero((lab == c) & occ)
                cells_out.append(np.column_stack([lo[0] + (cj + 0.5) * cell_m, lo[1] + (ci + 0.5) * cell_m]))
        if cells_out:
            cell_points = np.vstack(cells_out)
    return footprints, cell_points


def _obstacle_points(pf: NDArray[np.float64], floor: FloorFrame, table: TableTop | None,
                     target_m: ArrayLike | None, min_height_m: float, max_height_m: float,
                     table_margin_m: float, table_edge_m: float,
                     target_clear_m: float) -> tuple[NDArray[np.bool_], NDArray[np.float64] | None]:
    """Which floor-frame points are obstacles (step 3 of :func:`map_scene`).

    Parameters
    ----------
    pf : ndarray, shape (N, 3)
        Points in the floor frame (x right, y up, z forward), metres.
    floor, table, target_m, min_height_m, max_height_m, table_margin_m, table_edge_m, target_clear_m
        As in :func:`map_scene` (``table``: the table top found, or None).

    Returns
    -------
    obstacle : ndarray, bool, shape (N,)
        In the height band, not on the table top, not at the target.
    target_xz : ndarray, shape (2,) or None
        The target's floor position, metres.
    """
    h = pf[:, 1]
    obst = (h >= min_height_m) & (h <= max_height_m)
    if table is not None:
        on_top = obst & (h >= table.height_m - table_edge_m)
        idx = np.flatnonzero(on_top)
        if len(idx):
            inside = table.contains(pf[idx][:, [0, 2]], table_margin_m)
            obst[idx[inside]] = False
    target_xz = None
    if target_m is not None:
        t = np.asarray(target_m, dtype=np.float64).reshape(-1)
        if t.shape != (3,) or not np.all(np.isfinite(t)):
            raise InputError(f"target_m must be a finite 3D point, got {np.shape(target_m)}")
        target_xz = floor.floor_xz(t)[0]
        obst &= np.hypot(pf[:, 0] - target_xz[0], pf[:, 2] - target_xz[1]) > target_clear_m
    return obst, target_xz


def map_scene(
    left: ArrayLike,
    right: ArrayLike,
    rig: StereoRig,
    floor: FloorFrame,
    target_m: ArrayLike | None = None,
    scale: float = 0.5,
    min_depth_m: float = 0.6,
    max_range_m: float = 6.0,
    min_height_m: float = 0.08,
    max_height_m: float = 2.2,
    cell_m: float = 0.02,
    min_cell_points: int = 2,
    gap_m: float = 0.04,
    min_cluster_points: int = 40,
    max_footprint_m: float = 0.8,
    piece_m: float = 0.15,
    min_radius_m: float = 0.05,
    leg_radius_m: float = 0.1,
    table_margin_m: float = 0.03,
    table_edge_m: float = 0.05,
    target_clear_m: float = 0.11,
    blobs: bool = True,
) -> SceneMap:
    """Floor obstacle map of a stereo pair (the steps are in the module docstring).

    Parameters
    ----------
    left, right : ndarray, uint8, shape (H, W, 3)
        The raw stereo pair (RGB).
    rig : StereoRig
        Its calibration.
    floor : FloorFrame
        The floor under the rig.
    target_m : array_like, shape (3,), optional
        The object the car drives to (left camera frame, metres): taken off the map.
    scale, min_depth_m
        Dense matching resolution and nearest depth (:func:`scene_points`).
    max_range_m : float
        Points farther than this from the floor origin are ignored, metres.
    min_height_m, max_height_m : float
        Height band of obstacle points above the floor, metres (below: the floor itself).
    cell_m : float
        Floor cell, metres.
    min_cell_points, min_cluster_points : int
        Points a cell and a cluster need (against stereo outliers).
    gap_m : float
        Gaps up to this wide inside a cluster are closed, metres.
    max_footprint_m : float
        Clusters wider than this stay as cells (point obstacles), metres.
    piece_m : float
        Clusters wider than this are cut across the viewing direction into equal pieces at
        most this wide, each with its own circle, metres.
    min_radius_m : float
        Smallest footprint radius, metres.
    leg_radius_m : float
        Radius of the leg circle at each corner of a table top, metres.
    table_margin_m : float
        Points within this of a table top's rectangle and above its height less
        ``table_edge_m`` (the top's thickness: its front edge) are on the table, metres.
    table_edge_m : float
        See ``table_margin_m``, metres.
    target_clear_m : float
        Points and footprint centres this close to the target's floor position (the target
        and what it stands on) are dropped, metres.
    blobs : bool
        Add the coloured blobs matched in both images (step 5).

    Returns
    -------
    SceneMap
    """
    timing: dict[str, float] = {}
    t0 = time.perf_counter()
    pts_cam, _ = scene_points(left, right, rig, scale=scale, min_depth_m=min_depth_m)
    timing["depth"] = (time.perf_counter() - t0) * 1e3
    t0 = time.perf_counter()
    f = floor.to_floor(pts_cam) if len(pts_cam) else np.zeros((0, 3))
    pf = np.column_stack([f[:, 0], -f[:, 1], f[:, 2]]) if len(f) else np.zeros((0, 3))
    near = np.hypot(pf[:, 0], pf[:, 2]) <= max_range_m
    pf = pf[near]
    table = find_table(pf, cell_m=cell_m)
    tables = [table] if table is not None else []
    timing["table"] = (time.perf_counter() - t0) * 1e3

    t0 = time.perf_counter()
    obst, target_xz = _obstacle_points(pf, floor, table, target_m, min_height_m, max_height_m,
                                       table_margin_m, table_edge_m, target_clear_m)
    xz = pf[obst][:, [0, 2]]
    hz = pf[obst][:, 1]
    footprints, cell_points = _depth_footprints(xz, hz, cell_m, min_cell_points, gap_m, min_cluster_points,
                                                max_footprint_m, piece_m, min_radius_m)
    if table is not None:
        for cxz in table.corners_xz:
            footprints.append(Footprint(cxz.copy(), leg_radius_m, "leg", 0, (0.0, table.height_m), "table leg"))
    timing["clusters"] = (time.perf_counter() - t0) * 1e3

    if blobs:
        t0 = time.perf_counter()
        footprints += _blob_footprints(left, right, rig, floor, table, table_margin_m)
        timing["blobs"] = (time.perf_counter() - t0) * 1e3
    if target_xz is not None:
        # (the depth clusters lost the target's points above; a blob at the target is the target)
        footprints = [fp for fp in footprints
                      if fp.source != "blob" or float(np.hypot(*(fp.xz - target_xz))) > target_clear_m]
        if len(cell_points):
            cell_points = cell_points[np.hypot(*(cell_points - target_xz).T) > target_clear_m]
    circles = np.array([[*fp.xz, fp.radius_m] for fp in footprints]).reshape(-1, 3)
    return SceneMap(FloorMap(circles, cell_points), footprints, tables, pf, obst, timing)


def _blob_footprints(
    left: ArrayLike, right: ArrayLike, rig: StereoRig, floor: FloorFrame, table: TableTop | None,
    table_margin_m: float, max_object_m: float = 0.3,
) -> list[Footprint]:
    """Stand-sized circles under the saturated colour blobs that do not rest on a table top."""
    from .. import los
    from ..fmatrix import fundamental_from_rig

    _, blobs = los.segment_objects(left, min_area_px=60)
    if not blobs:
        return []
    F = fundamental_from_rig(rig)
    try:
        right_uv = los.match_blobs(right, blobs, F)
    except DegenerateError:  # steep epipolar lines: not a side-by-side rig
        return []
    out: list[Footprint] = []
    for b, ur in zip(blobs, right_uv):
        if ur is None:
            continue
        X, radius = los.object_center_3d(rig, b.centroid, ur, float(b.box[2]))
        if not np.all(np.isfinite(X)) or X[2] <= 0.2:
            continue
        half_h = 0.5 * float(b.box[3]) * float(X[2]) / rig.left.fx
        hc = float(floor.height(X)[0])
        xz = floor.floor_xz(X)[0]
        bottom = hc - half_h
        if 2 * radius > max_object_m or hc > 2.2 or hc < 0.05:
            continue  # not an object of the scene's size (clothes, a wall), or the floor
        if table is not None and bottom > table.height_m - 0.05 and bool(table.contains(xz[None], table_margin_m)[0]):
            continue  # resting on the table top: above the car
        out.append(Footprint(xz, max(STAND_RADIUS_M, radius * math.sqrt(2)), "blob", 0, (bottom, hc + half_h), b.label))
    return out
