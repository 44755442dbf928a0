"""The Rubik's cube calibration target (chapter 1): geometry, sticker detection, calibration.

The report calibrated its webcams by a DLT on a Rubik's cube whose sticker corners have known
coordinates. :class:`CubeTarget` holds the geometry and centre colours;
:func:`find_sticker_quads` segments the stickers by colour and fits sub-pixel quads;
:func:`detect_cube_corners` groups them into face grids and matches them to the cube's
coordinates (ordering by the cube's grid, validated by a linear DLT);
:func:`calibrate_cube` and :func:`calibrate_cube_images` then run
:func:`pointloc.calibration.calibrate_stereo_dlt` on the matched corners (or on hand-picked
points, :func:`pointloc.calibration.read_points_file`).

Notebook: ``notebooks/01-calibration.ipynb``. Docs: ``docs/chapters/01-calibration.md``.
"""
from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .calibration import (MIN_DLT_POINTS, StereoCalibration, _rms, calibrate_stereo_dlt,
                          decompose_projection_matrix, dlt_projection_matrix, read_points_file)
from .camera import PinholeCamera
from .errors import DegenerateError, InputError

__all__ = [
    "CUBE_FACES",
    "DEFAULT_CUBE_COLORS",
    "CubeTarget",
    "CubeDetection",
    "find_sticker_quads",
    "detect_cube_corners",
    "calibrate_cube",
    "calibrate_cube_images",
]

#: Gaussian smoothing (px) of the linearised brightness before sticker edges are located.
EDGE_SIGMA = 0.5


# =============================================================================================
# The Rubik's cube target
# =============================================================================================
#: Face letters of a cube (Singmaster notation) in the order :meth:`CubeTarget.points` lists
#: them: ``U`` top (-y, the cube frame is y down like the studio), ``D`` bottom (+y), ``F``
#: front (-z), ``B`` back (+z), ``R`` right (+x), ``L`` left (-x).
CUBE_FACES: tuple[str, ...] = ("U", "D", "F", "B", "R", "L")

_FACE_NORMALS: dict[str, tuple[float, float, float]] = {
    "U": (0.0, -1.0, 0.0), "D": (0.0, 1.0, 0.0), "F": (0.0, 0.0, -1.0),
    "B": (0.0, 0.0, 1.0), "R": (1.0, 0.0, 0.0), "L": (-1.0, 0.0, 0.0),
}

#: Centre-sticker colours (sRGB 0..1, as a camera with gamma 2.2 records them) of the standard
#: colour scheme, by face: U white, D yellow, F green, B blue, R red, L orange. These are the
#: studio cube's sticker albedos gamma-encoded; a real cube's colours are close.
DEFAULT_CUBE_COLORS: dict[str, tuple[float, float, float]] = {
    "U": (0.91, 0.91, 0.90),  # white
    "D": (0.93, 0.85, 0.20),  # yellow
    "F": (0.17, 0.67, 0.32),  # green
    "B": (0.12, 0.33, 0.73),  # blue
    "R": (0.76, 0.17, 0.20),  # red
    "L": (0.95, 0.53, 0.17),  # orange
}

_OPPOSITE = {"U": "D", "D": "U", "F": "B", "B": "F", "R": "L", "L": "R"}


def _face_axes(face: str) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Outward normal, "right" and "down" unit vectors (3,) of a face seen from outside."""
    if face not in _FACE_NORMALS:
        raise InputError(f"cube face must be one of {', '.join(CUBE_FACES)}, got {face!r}")
    n = np.asarray(_FACE_NORMALS[face], dtype=np.float64)
    if face == "U":
        down = np.array([0.0, 0.0, -1.0])  # toward F
    elif face == "D":
        down = np.array([0.0, 0.0, 1.0])  # toward B
    else:
        down = np.array([0.0, 1.0, 0.0])
    right = np.cross(down, -n)  # as a camera looking at the face: x = y cross z, z = -n
    return n, right, down


@dataclass(frozen=True)
class CubeTarget:
    """Geometry and colours of a Rubik's cube used as a 3D calibration target.

    Cube frame: origin at the cube's centre, axes along its edges, y down (the studio's
    convention), so the top face ``U`` is at y = -edge/2. Each face carries ``n x n`` square
    stickers of side ``sticker_m`` on a grid of pitch ``edge_m / n``, numbered row-major as seen
    from outside the face (rows downward, columns to the right; for ``U`` "down" points toward
    ``F``, for ``D`` toward ``B``); each sticker's corners run top-left, top-right,
    bottom-right, bottom-left as seen from outside (clockwise on screen in any image). This
    is the order of the studio's ``cube`` truth (``world_points_m``).

    Parameters
    ----------
    edge_m : float
        Cube edge, metres (57 mm for a standard 3x3 cube).
    n : int
        Stickers per row.
    sticker_m : float
        Side of a sticker, metres (16.5 mm on a standard cube with 19 mm pitch).
    lift_m : float
        Height of the sticker surface above the cube's faces, metres.
    colors : dict, optional
        Face letter -> sRGB colour (0..1) of its centre sticker; default
        :data:`DEFAULT_CUBE_COLORS`. Only the centres are used, so scrambled cubes work.
    """

    edge_m: float = 0.057
    n: int = 3
    sticker_m: float = 0.0165
    lift_m: float = 0.0003
    colors: dict[str, tuple[float, float, float]] | None = None

    def __post_init__(self) -> None:
        if not self.edge_m > 0 or int(self.n) < 2:
            raise InputError(f"cube needs edge_m > 0 and n >= 2, got {self.edge_m}, {self.n}")
        if not 0 < float(self.sticker_m) < self.pitch_m:
            raise InputError(f"sticker_m must be in (0, pitch = {self.pitch_m:.4f}) m, got {self.sticker_m}")
        cols = dict(DEFAULT_CUBE_COLORS if self.colors is None else self.colors)
        if set(cols) != set(CUBE_FACES):
            raise InputError(f"cube colors must name the six faces {', '.join(CUBE_FACES)}")
        object.__setattr__(self, "colors", cols)

    @classmethod
    def from_edge(cls, edge_m: float, n: int = 3) -> "CubeTarget":
        """A cube of edge ``edge_m`` with the proportions of a standard cube (sticker 87 % of
        the pitch)."""
        return cls(edge_m=edge_m, n=n, sticker_m=0.0165 / 0.019 * edge_m / n,
                   lift_m=0.0003 * edge_m / 0.057)

    @property
    def pitch_m(self) -> float:
        """Distance between neighbouring sticker centres, metres."""
        return float(self.edge_m) / int(self.n)

    def sticker_corners(self, face: str, row: int, col: int) -> NDArray[np.float64]:
        """Corners (4, 3) of sticker (``row``, ``col``) of ``face``, cube frame, metres."""
        nrm, right, down = _face_axes(face)
        k = (int(self.n) - 1) / 2
        c = nrm * (self.edge_m / 2 + self.lift_m) + ((col - k) * right + (row - k) * down) * self.pitch_m
        h = float(self.sticker_m) / 2
        return np.stack([c - h * right - h * down, c + h * right - h * down,
                         c + h * right + h * down, c - h * right + h * down])

    def points(self, faces: Sequence[str] = CUBE_FACES) -> NDArray[np.float64]:
        """Sticker corners (len(faces) n^2 4, 3): face, row, column, corner order, metres."""
        return np.concatenate([self.sticker_corners(f, r, c) for f in faces
                               for r in range(self.n) for c in range(self.n)])

    def point_index(self, face: str, row: int, col: int, corner: int) -> int:
        """Index into :meth:`points` (all six faces) of a sticker corner."""
        n = int(self.n)
        return ((CUBE_FACES.index(face) * n + row) * n + col) * 4 + corner


@dataclass(frozen=True)
class CubeDetection:
    """Sticker corners of a cube found in one image.

    Attributes
    ----------
    pixels : ndarray, shape (M, 2)
        Corner positions (u, v), pixels.
    world : ndarray, shape (M, 3)
        The matching corners in the cube frame, metres.
    labels : list of (str, int, int, int)
        ``(face, row, column, corner)`` of each point (see :class:`CubeTarget`).
    indices : ndarray of int, shape (M,)
        Indices into :meth:`CubeTarget.points`.
    quads : ndarray, shape (Q, 4, 2)
        Every sticker quad found (matched or not), pixels.
    faces : dict
        Face name -> number of stickers matched on it.
    rms_px : float
        RMS reprojection error of the linear DLT that validated the matching, pixels.
    """

    pixels: NDArray[np.float64]
    world: NDArray[np.float64]
    labels: list[tuple[str, int, int, int]]
    indices: NDArray[np.int64]
    quads: NDArray[np.float64]
    faces: dict[str, int]
    rms_px: float


def _signed_area(q: NDArray[np.float64]) -> float:
    x, y = q[:, 0], q[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def _fit_quad_subpixel(linear: NDArray[np.float64], corners0: NDArray[np.float64], dark: float,
                       reach_px: float = 3.0) -> NDArray[np.float64] | None:
    """Refine a coarse sticker quad (4, 2): sub-pixel edge points per side, lines, intersections.

    ``linear`` is the brightness in linear units. Across each side, profiles are sampled
    (``+-reach_px``) at points spread over its middle 70 %; the edge is where the profile,
    going outward, crosses half-way between the sticker's own level (median of the inner part
    of the profiles) and ``dark``, the level of the black plastic. For a symmetric blur the
    half-level crossing of a step is the step itself, and it stays there for the narrow dark
    gaps between stickers (unlike the steepest-gradient point, which blur pulls inward). A line
    is fitted to each side's edge points (least squares, one pass of outlier rejection); the
    corners are the intersections of adjacent lines. Returns None when a side has too few edge
    points.
    """
    from scipy.ndimage import map_coordinates

    c0 = np.asarray(corners0, dtype=np.float64)
    centre = c0.mean(axis=0)
    steps = np.arange(-reach_px, reach_px + 1e-9, 0.125)
    inner = steps <= -1.5
    lines = []
    for k in range(4):
        a, b = c0[k], c0[(k + 1) % 4]
        ab = b - a
        L = float(np.linalg.norm(ab))
        if L < 4:
            return None
        d = ab / L
        nrm = np.array([-d[1], d[0]])
        if (0.5 * (a + b) - centre) @ nrm < 0:
            nrm = -nrm
        ts = np.linspace(0.15, 0.85, max(6, int(L * 0.7)))
        base = a[None, :] + ts[:, None] * ab[None, :]
        pts = base[:, None, :] + steps[None, :, None] * nrm[None, None, :]  # (T, S, 2)
        prof = map_coordinates(linear, [pts[..., 1].ravel(), pts[..., 0].ravel()], order=1,
                               mode="nearest").reshape(pts.shape[:2])
        bright = float(np.median(prof[:, inner]))
        if bright - dark < 0.05 * max(bright, 1e-9) or bright <= dark:
            return None
        level = 0.5 * (bright + dark)
        edge_pts = []
        for i in range(len(ts)):
            below = np.flatnonzero((prof[i] < level) & ~inner)
            if len(below) == 0:
                continue
            j = int(below[0])
            if j == 0 or prof[i, j - 1] < level:
                continue
            f = (prof[i, j - 1] - level) / (prof[i, j - 1] - prof[i, j])
            edge_pts.append(base[i] + (steps[j - 1] + f * (steps[j] - steps[j - 1])) * nrm)
        if len(edge_pts) < 4:
            # a gap so narrow that blur keeps it above half the sticker's level: fall back to
            # the steepest descent of each profile (parabolic peak of the derivative)
            der = np.diff(prof, axis=1)
            edge_pts = []
            for i in range(len(ts)):
                j = int(np.argmin(der[i]))
                if der[i, j] >= 0 or j == 0 or j == der.shape[1] - 1:
                    continue
                y0, y1, y2 = der[i, j - 1], der[i, j], der[i, j + 1]
                den = y0 - 2 * y1 + y2
                off = float(np.clip(0.5 * (y0 - y2) / den, -0.5, 0.5)) if abs(den) > 1e-12 else 0.0
                step = steps[1] - steps[0]
                edge_pts.append(base[i] + (steps[j] + 0.5 * step + off * step) * nrm)
        if len(edge_pts) < 4:
            return None
        P = np.asarray(edge_pts)
        for _ in range(2):
            c = P.mean(axis=0)
            _, _, Vt = np.linalg.svd(P - c)
            n_line = np.array([-Vt[0, 1], Vt[0, 0]])
            r = (P - c) @ n_line
            keep = np.abs(r) < max(0.5, 2.5 * float(np.median(np.abs(r))) * 1.4826)
            if keep.sum() < 4 or keep.all():
                break
            P = P[keep]
        c = P.mean(axis=0)
        _, _, Vt = np.linalg.svd(P - c)
        n_line = np.array([-Vt[0, 1], Vt[0, 0]])
        lines.append(np.array([n_line[0], n_line[1], -n_line @ c]))
    out = np.empty((4, 2))
    for k in range(4):
        p = np.cross(lines[(k - 1) % 4], lines[k])
        if abs(p[2]) < 1e-12:
            return None
        out[k] = p[:2] / p[2]
    side = float(np.mean(np.linalg.norm(c0 - np.roll(c0, 1, 0), axis=1)))
    if np.max(np.linalg.norm(out - c0, axis=1)) > 0.2 * side + 2.0:
        return None
    return out


def _quads_in_mask(bright: NDArray[np.uint8], min_area_px: float, max_area: float
                   ) -> list[tuple[NDArray[np.float64], NDArray[np.bool_], tuple[int, int, int, int]]]:
    """Connected components of a mask that look like convex quadrilaterals."""
    import cv2

    H, W = bright.shape
    n_lab, labels, stats, _ = cv2.connectedComponentsWithStats(bright, connectivity=4)
    found = []
    for i in range(1, n_lab):
        x, y, w, h, area = stats[i]
        if area < min_area_px or area > max_area:
            continue
        if x == 0 or y == 0 or x + w >= W or y + h >= H:
            continue
        x0, y0, x1, y1 = max(x - 4, 0), max(y - 4, 0), min(x + w + 4, W), min(y + h + 4, H)
        comp = labels[y0:y1, x0:x1] == i
        cts, _ = cv2.findContours(comp.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
        if not cts:
            continue
        ct = max(cts, key=cv2.contourArea)
        hull = cv2.convexHull(ct)
        harea = cv2.contourArea(hull)
        if harea <= 0 or area / harea < 0.85:
            continue
        peri = cv2.arcLength(hull, True)
        quad = None
        for eps in (0.03, 0.05, 0.07, 0.09):
            ap = cv2.approxPolyDP(hull, eps * peri, True)
            if len(ap) == 4:
                quad = ap.reshape(4, 2).astype(np.float64)
                break
        if quad is None or cv2.contourArea(quad.astype(np.float32)) < 0.8 * harea:
            continue
        mask = np.zeros((H, W), bool)
        mask[y0:y1, x0:x1] = comp
        found.append((quad + [x0, y0], mask, (x0, y0, x1, y1)))
    return found


def _lab_hue_chroma(rgb: NDArray[Any]) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """CIE Lab lightness (0..100), chroma and hue angle (radians) of sRGB uint8 pixels."""
    import cv2

    lab = cv2.cvtColor(np.ascontiguousarray(rgb, dtype=np.uint8).reshape(-1, 1, 3), cv2.COLOR_RGB2Lab)
    lab = lab.reshape(np.shape(rgb)).astype(np.float64)
    L = lab[..., 0] * (100.0 / 255.0)
    a, b = lab[..., 1] - 128.0, lab[..., 2] - 128.0
    return L, np.hypot(a, b), np.arctan2(b, a)


def find_sticker_quads(image: NDArray[Any], colors: Sequence[Sequence[float]] | None = None,
                       min_area_px: float = 30.0, max_area_frac: float = 0.05,
                       gamma: float = 2.2) -> NDArray[np.float64]:
    """Sticker quads of a cube: colour segmentation, dark-gap removal, convex quadrilaterals.

    1. Colour segmentation in CIE Lab: a pixel belongs to a chromatic sticker colour when its
       chroma is high and its hue is within 30 degrees of that colour's hue, to a white (grey)
       sticker colour when its chroma is low and it is among the brightest pixels.
    2. The plastic between stickers (thin dark lines, often blurred far from black) is removed
       with a black top-hat of the brightness ``max(R, G, B)``.
    3. Components of each colour mask that are convex quadrilaterals (polygon fit with four
       vertices, solidity > 0.85) are kept; several thresholds are tried per colour and the one
       with the most quads wins.
    4. Sub-pixel corners (:func:`_fit_quad_subpixel`): brightness profiles across each side in
       linear intensity, the edge where a profile falls to half the sticker's level, a
       straight line fitted to the middle 70 % of each side, corners at the intersections of
       adjacent lines.

    Parameters
    ----------
    image : ndarray, shape (H, W, 3), uint8 RGB
    colors : sequence of (r, g, b) sRGB 0..1, optional
        Sticker colours (default: those of :data:`DEFAULT_CUBE_COLORS`).
    min_area_px : float
        Smallest sticker area, pixels.
    max_area_frac : float
        Largest sticker area as a fraction of the image.
    gamma : float
        Encoding gamma of the camera; edges are located in linear intensity ``(I/255)^gamma``
        (1 for linear images).

    Returns
    -------
    ndarray, shape (Q, 4, 2)
        Quads (u, v) with corners running clockwise on screen (positive shoelace area in
        u-right, v-down pixels), like :class:`CubeTarget`'s corner order.
    """
    import itertools

    import cv2

    img = np.asarray(image)
    if img.ndim != 3 or img.shape[2] != 3 or img.dtype != np.uint8:
        raise InputError(f"image must be an (H, W, 3) uint8 RGB image for cube detection, got {img.shape} {img.dtype}")
    palette = np.asarray(list(DEFAULT_CUBE_COLORS.values()) if colors is None else colors, float)
    H, W = img.shape[:2]
    value = img.max(axis=2).astype(np.float64)
    value_s = cv2.GaussianBlur(value, (3, 3), 0.7)
    blackhat = cv2.morphologyEx(value_s.astype(np.float32), cv2.MORPH_BLACKHAT,
                                cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (9, 9))).astype(np.float64)
    smooth = cv2.GaussianBlur(img, (3, 3), 0.7)
    L, C, hue = _lab_hue_chroma(smooth)
    pL, pC, phue = _lab_hue_chroma(np.round(palette * 255).astype(np.uint8).reshape(-1, 1, 3))
    pL, pC, phue = pL.ravel(), pC.ravel(), phue.ravel()
    chromatic = pC > 20
    # hue class of every pixel among the chromatic palette colours
    hue_d = np.full((len(palette), H, W), np.inf)
    for k in np.flatnonzero(chromatic):
        d = np.abs(np.angle(np.exp(1j * (hue - phue[k]))))
        hue_d[k] = d
    nearest = np.argmin(hue_d, axis=0)
    nearest_d = np.min(hue_d, axis=0)
    bright_ref = float(np.percentile(L, 99.5))
    max_area = max_area_frac * H * W
    quads = []
    for k in range(len(palette)):
        best: list[Any] = []
        if chromatic[k]:
            opts = [((nearest == k) & (nearest_d < np.radians(30)) & (C > cmin) & (L > 15), con)
                    for cmin, con in itertools.product((15.0, 25.0, 40.0), (0.12, 0.2, 0.3))]
        else:
            opts = [((C < cmax) & (L > f * bright_ref), con)
                    for cmax, f, con in itertools.product((12.0, 20.0), (0.6, 0.75, 0.88), (0.12, 0.2, 0.3))]
        for cls_mask, con in opts:
            mask = (cls_mask & (blackhat < con * value_s)).astype(np.uint8)
            found = _quads_in_mask(mask, min_area_px, max_area)
            if len(found) > len(best):
                best = found
        quads += best
    # edges are located in linear intensity (blur acts on light, before gamma encoding), at
    # half the sticker's brightness: the black plastic reflects next to nothing
    linear = 255.0 * np.power(cv2.GaussianBlur(value, (0, 0), EDGE_SIGMA) / 255.0, gamma)
    dark = 0.0
    out = []
    for quad, mask, box in quads:
        q = _fit_quad_subpixel(linear, quad, dark)
        if q is None:
            continue
        if _signed_area(q) < 0:
            q = q[::-1].copy()
        out.append(q)
    # the same sticker can come out of two colour classes (e.g. white and yellow): keep one
    keep: list[NDArray[np.float64]] = []
    for q in sorted(out, key=lambda q: -abs(_signed_area(q))):
        if all(np.linalg.norm(q.mean(0) - k.mean(0)) > 0.3 * np.sqrt(abs(_signed_area(k))) for k in keep):
            keep.append(q)
    return np.asarray(keep, dtype=np.float64).reshape(-1, 4, 2)


def _square_homography(q: NDArray[np.float64]) -> NDArray[np.float64]:
    import cv2

    src = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], np.float64)
    return cv2.getPerspectiveTransform(src.astype(np.float32), q.astype(np.float32)).astype(np.float64)


def _apply_h(H: NDArray[np.float64], pts: NDArray[np.float64]) -> NDArray[np.float64]:
    h = np.column_stack([pts, np.ones(len(pts))]) @ H.T
    return h[:, :2] / h[:, 2:3]


def _group_faces(quads: NDArray[np.float64], ratio: float, n: int) -> list[dict[tuple[int, int], NDArray[np.float64]]]:
    """Group quads into planar grids: BFS over neighbours predicted by each quad's homography.

    ``ratio`` = pitch / sticker side. Returns one dict per group: grid cell (i, j) -> quad (4, 2)
    with corners re-ordered so that corner 0 is the cell's (-i, -j) corner in the group frame.
    """
    Q = len(quads)
    centres = quads.mean(axis=1)
    sizes = np.array([np.mean(np.linalg.norm(q - np.roll(q, 1, 0), axis=1)) for q in quads])
    unit = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], np.float64)
    used = np.zeros(Q, bool)
    groups = []
    for seed in np.argsort(-sizes):
        if used[seed]:
            continue
        cells: dict[tuple[int, int], NDArray[np.float64]] = {(0, 0): quads[seed]}
        members = {seed}
        used[seed] = True
        frontier = [((0, 0), quads[seed])]
        while frontier:
            (i, j), q = frontier.pop()
            H = _square_homography(q)
            side = float(np.mean(np.linalg.norm(q - np.roll(q, 1, 0), axis=1)))
            for di, dj in ((1, 0), (-1, 0), (0, 1), (0, -1)):
                cell = (i + di, j + dj)
                if cell in cells:
                    continue
                pred = _apply_h(H, unit + ratio * np.array([di, dj]))
                pc = pred.mean(axis=0)
                cand = np.flatnonzero(~used & (np.linalg.norm(centres - pc, axis=1) < 0.5 * side))
                best, best_err = None, 0.2 * side
                for b in cand:
                    for shift in range(4):
                        qb = np.roll(quads[b], -shift, axis=0)
                        err = float(np.max(np.linalg.norm(qb - pred, axis=1)))
                        if err < best_err:
                            best, best_err = (b, qb), err
                if best is not None:
                    b, qb = best
                    used[b] = True
                    members.add(b)
                    cells[cell] = qb
                    frontier.append((cell, qb))
        ii = [c[0] for c in cells]
        jj = [c[1] for c in cells]
        if max(ii) - min(ii) >= n or max(jj) - min(jj) >= n:
            continue  # not one face of this cube (e.g. a tiled background)
        groups.append({(i - min(ii), j - min(jj)): q for (i, j), q in cells.items()})
    return groups


def _sticker_color(image: NDArray[Any], q: NDArray[np.float64]) -> NDArray[np.float64]:
    """Mean sRGB colour (3,) 0..1 of the inner half of a quad."""
    import cv2

    c = q.mean(axis=0)
    inner = c + 0.5 * (q - c)
    mask = np.zeros(image.shape[:2], np.uint8)
    cv2.fillConvexPoly(mask, np.round(inner).astype(np.int32), 1)
    pix = image[mask.astype(bool)]
    if len(pix) == 0:
        pix = image[int(round(c[1])), int(round(c[0]))][None]
    return pix.reshape(-1, 3).mean(axis=0) / 255.0


def _color_distance(a: NDArray[np.float64], b: NDArray[np.float64]) -> float:
    """Distance between two sRGB colours in chromaticity and saturation (exposure-invariant)."""
    import colorsys

    ha, sa, va = colorsys.rgb_to_hsv(*np.clip(a, 0, 1))
    hb, sb, vb = colorsys.rgb_to_hsv(*np.clip(b, 0, 1))
    dh = min(abs(ha - hb), 1 - abs(ha - hb)) * 2  # 0..1
    w = min(sa, sb)  # hue matters only for saturated colours
    return float(np.hypot(w * dh * 3, (sa - sb) * 1.5))


def _rotations_of(cells: dict[tuple[int, int], Any], n: int) -> list[dict[tuple[int, int], Any]]:
    """The four in-plane rotations of a grid of (quad, colour) cells, with every placement of
    a partial grid inside the n x n face. Corner 0 of each quad stays the cell's top-left."""
    out = []
    for rot in range(4):
        cur = {}
        for (i, j), (q, col) in cells.items():
            for _ in range(rot):
                i, j = -j, i  # quarter turn of the grid: right -> down
                q = np.roll(q, 1, axis=0)
            cur[(i, j)] = (q, col)
        ii = [c[0] for c in cur]
        jj = [c[1] for c in cur]
        for oi in range(n - (max(ii) - min(ii))):
            for oj in range(n - (max(jj) - min(jj))):
                out.append({(i - min(ii) + oi, j - min(jj) + oj): v for (i, j), v in cur.items()})
    return out


def detect_cube_corners(image: Any, cube: CubeTarget | None = None, max_rms_px: float = 3.0) -> CubeDetection:
    """Find the sticker corners of a Rubik's cube and match them to the cube's coordinates.

    1. :func:`find_sticker_quads`: sticker quads with sub-pixel corners.
    2. Grouping: stickers whose neighbours are where each sticker's own homography predicts
       (one pitch away in the sticker's plane) form one face grid; a visible cube gives two or
       three grids.
    3. Hypotheses on the two largest grids: every rotation of each grid (and every placement
       of a partial grid in the face), times the faces whose centre colour (``cube.colors``)
       matches the grid's centre sticker -- the centres of a scrambled cube keep their
       colours; opposite faces are never seen together. The hypothesis whose linear DLT
       reprojects best, with square pixels, no skew and every point in front of the camera,
       wins (a mirrored or rotated assignment cannot be fitted by a real camera).
    4. Every sticker quad is then matched to the nearest projected sticker of the faces turned
       toward that camera, and the fit is repeated, dropping stickers whose corners it fits
       much worse than the rest (a quad bent by a highlight).

    Parameters
    ----------
    image : ndarray (H, W, 3) uint8 RGB, or a path
    cube : CubeTarget, optional
        The target's geometry and colours (default: :class:`CubeTarget()`).
    max_rms_px : float
        Largest acceptable RMS of the validating DLT, pixels.

    Returns
    -------
    CubeDetection

    Raises
    ------
    DegenerateError
        Fewer than two faces (or fewer than 6 stickers) were found, or no assignment fits.
    """
    cube = CubeTarget() if cube is None else cube
    img = image
    if isinstance(image, (str, os.PathLike)):
        from .io import read_image

        img = read_image(image, mode="rgb")
    img = np.asarray(img)
    quads = find_sticker_quads(img, list(cube.colors.values()))
    n = int(cube.n)
    groups = [g for g in _group_faces(quads, cube.pitch_m / cube.sticker_m, n) if len(g) >= 2]
    groups.sort(key=len, reverse=True)
    groups = groups[:3]
    if len(groups) < 2 or sum(len(g) for g in groups) < 6:
        raise DegenerateError(f"cube detection found {len(quads)} sticker(s) in {len(groups)} face "
                              "group(s); need stickers on at least two faces")
    best = _best_hypothesis(img, groups, cube)
    if best is None or best[0] > max_rms_px:
        raise DegenerateError("cube detection could not match the stickers to the cube's faces "
                              f"(best DLT RMS {'none' if best is None else f'{best[0]:.2f} px'})")
    _, P, R, t = best
    px_a, idx, labels = _match_quads(quads, cube, P, R, t)
    model = cube.points()
    px_a, idx, labels = _drop_bad_stickers(model, px_a, idx, labels)
    P = dlt_projection_matrix(model[idx], px_a)
    h = np.column_stack([model[idx], np.ones(len(idx))]) @ P.T
    rms = _rms(h[:, :2] / h[:, 2:3] - px_a)
    if rms > max_rms_px:
        raise DegenerateError(f"cube detection: the matched corners do not fit one camera "
                              f"(DLT RMS {rms:.2f} px)")
    faces_count: dict[str, int] = {}
    for lab in labels[::4]:
        faces_count[lab[0]] = faces_count.get(lab[0], 0) + 1
    return CubeDetection(px_a, model[idx], labels, idx, quads, faces_count, float(rms))


def _face_candidates(cells: dict[tuple[int, int], Any], cube: CubeTarget) -> list[str]:
    """Faces whose centre colour matches the grid's centre cell (all faces without one)."""
    n = int(cube.n)
    mid = (n - 1) // 2
    if n % 2 == 0 or (mid, mid) not in cells:
        return list(CUBE_FACES)
    col = cells[(mid, mid)][1]
    dist = {f: _color_distance(col, np.asarray(cube.colors[f])) for f in CUBE_FACES}
    order = sorted(CUBE_FACES, key=dist.__getitem__)
    # a second or third colour only when the first is not clearly better (red / orange...)
    return [f for f in order[:3] if dist[f] <= 1.5 * dist[order[0]] + 0.08]


def _best_hypothesis(img: NDArray[Any], groups: list[dict[tuple[int, int], NDArray[np.float64]]],
                     cube: CubeTarget) -> tuple[float, NDArray[np.float64], NDArray[np.float64],
                                                NDArray[np.float64]] | None:
    """Step 3 of :func:`detect_cube_corners`: the best (rms, P, R, t) over the hypotheses on
    the two largest grids -- rotations (and placements of partial grids) x face identities from
    the centre stickers' colours; the linear DLT must fit a camera with square pixels, no skew
    and every point in front of it. None when no hypothesis fits."""
    import itertools

    n = int(cube.n)
    model = cube.points()
    seed_groups = [{c: (q, _sticker_color(img, q)) for c, q in g.items()} for g in groups[:2]]
    rot_opts = [_rotations_of(g, n) for g in seed_groups]
    best = None
    for combo in itertools.product(*rot_opts):
        for faces in itertools.product(*(_face_candidates(c, cube) for c in combo)):
            if faces[0] == faces[1] or _OPPOSITE[faces[0]] == faces[1]:
                continue
            px, idx = [], []
            for face, cells in zip(faces, combo):
                for (i, j), (q, _) in cells.items():
                    px.extend(q)
                    idx.extend(cube.point_index(face, j, i, k) for k in range(4))
            px_a = np.asarray(px)
            X = model[idx]
            try:
                P = dlt_projection_matrix(X, px_a)
                K, R, t = decompose_projection_matrix(P)
            except (DegenerateError, InputError):
                continue
            if np.any((X @ R.T + t)[:, 2] <= 0):
                continue
            if abs(K[0, 1]) > 0.05 * K[0, 0] or abs(K[0, 0] / K[1, 1] - 1) > 0.1:
                continue
            h = np.column_stack([X, np.ones(len(X))]) @ P.T
            rms = _rms(h[:, :2] / h[:, 2:3] - px_a)
            if best is None or rms < best[0]:
                best = (rms, P, R, t)
    return best


def _match_quads(quads: NDArray[np.float64], cube: CubeTarget, P: NDArray[np.float64],
                 R: NDArray[np.float64], t: NDArray[np.float64]
                 ) -> tuple[NDArray[np.float64], NDArray[np.int64], list[tuple[str, int, int, int]]]:
    """Step 4 of :func:`detect_cube_corners`: every quad against every sticker of the faces
    turned toward the camera, by projection with ``P``; returns the matched corner pixels
    (M, 2), their indices into :meth:`CubeTarget.points` (M,) and labels."""
    n = int(cube.n)
    model = cube.points()
    centre_cam = -R.T @ t
    stickers = []
    for face in CUBE_FACES:
        nrm = _face_axes(face)[0]
        if nrm @ (centre_cam - nrm * cube.edge_m / 2) <= 0:
            continue
        for r in range(n):
            for c in range(n):
                i0 = cube.point_index(face, r, c, 0)
                Xs = model[i0:i0 + 4]
                h = np.column_stack([Xs, np.ones(4)]) @ P.T
                stickers.append((i0, face, r, c, h[:, :2] / h[:, 2:3]))
    proj_centres = np.array([s[4].mean(axis=0) for s in stickers])
    px_list, idx_list, labels, taken = [], [], [], set()
    for q in quads:
        side = float(np.mean(np.linalg.norm(q - np.roll(q, 1, 0), axis=1)))
        j = int(np.argmin(np.linalg.norm(proj_centres - q.mean(axis=0), axis=1)))
        i0, face, r, c, pq = stickers[j]
        if i0 in taken:
            continue
        errs = [float(np.max(np.linalg.norm(np.roll(q, -sh, axis=0) - pq, axis=1))) for sh in range(4)]
        sh = int(np.argmin(errs))
        if errs[sh] > 0.25 * side:
            continue
        taken.add(i0)
        px_list.extend(np.roll(q, -sh, axis=0))
        idx_list.extend(range(i0, i0 + 4))
        labels.extend((face, r, c, k) for k in range(4))
    return np.asarray(px_list), np.asarray(idx_list, dtype=np.int64), labels


def _drop_bad_stickers(model: NDArray[np.float64], px_a: NDArray[np.float64], idx: NDArray[np.int64],
                       labels: list[tuple[str, int, int, int]]
                       ) -> tuple[NDArray[np.float64], NDArray[np.int64], list[tuple[str, int, int, int]]]:
    """Robust final fit: drop stickers whose corners the linear camera fits badly (a quad bent
    by a highlight or a neighbour) and refit, up to three times."""
    for _ in range(3):
        P = dlt_projection_matrix(model[idx], px_a)
        h = np.column_stack([model[idx], np.ones(len(idx))]) @ P.T
        err = np.linalg.norm(h[:, :2] / h[:, 2:3] - px_a, axis=1).reshape(-1, 4).max(axis=1)
        limit = max(0.8, 3.0 * 1.4826 * float(np.median(err)))
        bad = err > limit
        if not bad.any() or (~bad).sum() < 6:
            break
        keep = np.repeat(~bad, 4)
        px_a, idx = px_a[keep], idx[keep]
        labels = [lab for lab, k in zip(labels, keep) if k]
    return px_a, idx, labels


def calibrate_cube(
    left_image: Any,
    right_image: Any,
    cube: CubeTarget | None = None,
    distortion: str = "none",
) -> StereoCalibration:
    """Stereo calibration from one view of a Rubik's cube: detect, match, DLT, refine.

    Parameters
    ----------
    left_image, right_image : ndarray (H, W, 3) uint8 RGB, or paths
        The two views (same size).
    cube : CubeTarget, optional
        The target (default :class:`CubeTarget()`).
    distortion : {"none", "k1", "k1k2"}
        Radial terms the refinement estimates.

    Returns
    -------
    StereoCalibration
        ``extra`` holds the detections (``left_detection``, ``right_detection``: number of
        corners per face).
    """
    from .io import read_image

    imgs = [read_image(im, mode="rgb") if isinstance(im, (str, os.PathLike)) else np.asarray(im)
            for im in (left_image, right_image)]
    if imgs[0].shape[:2] != imgs[1].shape[:2]:
        raise InputError(f"mismatched image sizes: left {imgs[0].shape[1]}x{imgs[0].shape[0]}, "
                         f"right {imgs[1].shape[1]}x{imgs[1].shape[0]}")
    dl = detect_cube_corners(imgs[0], cube)
    dr = detect_cube_corners(imgs[1], cube)
    size = (imgs[0].shape[1], imgs[0].shape[0])
    calib = calibrate_stereo_dlt(dl.world, dl.pixels, dr.pixels, size, world_right=dr.world,
                                 distortion=distortion)
    calib.extra.update({"left_detection": dl.faces, "right_detection": dr.faces})
    return calib


def calibrate_cube_images(
    left: str | os.PathLike[str],
    right: str | os.PathLike[str],
    points_file: str | os.PathLike[str] | None = None,
    cube_size_m: float | None = None,
    distortion: str = "none",
) -> StereoCalibration:
    """``pointloc calibrate cube``: calibrate from two image files of a cube.

    Parameters
    ----------
    left, right : path
        The two images (must be readable and of the same size).
    points_file : path, optional
        Hand-picked correspondences (:func:`read_points_file`); otherwise the sticker corners
        are detected automatically (:func:`calibrate_cube`).
    cube_size_m : float, optional
        Cube edge for automatic detection (default: :class:`CubeTarget`'s).
    distortion : {"none", "k1", "k1k2"}

    Raises
    ------
    DataFileError
        Unreadable image or points file.
    InputError
        Mismatched image sizes, too few points, points outside the images.
    """
    from .io import read_image

    L = read_image(left, mode="rgb")
    R = read_image(right, mode="rgb")
    if L.shape[:2] != R.shape[:2]:
        raise InputError(f"mismatched image sizes: {left} is {L.shape[1]}x{L.shape[0]}, "
                         f"{right} is {R.shape[1]}x{R.shape[0]}")
    size = (L.shape[1], L.shape[0])
    if points_file is None:
        cube = CubeTarget() if cube_size_m is None else CubeTarget.from_edge(float(cube_size_m))
        return calibrate_cube(L, R, cube, distortion=distortion)
    X, ul, ur = read_points_file(points_file)
    cam = PinholeCamera.from_intrinsics(1.0, 1.0, 0.0, 0.0, size[0], size[1])
    for name, uv in (("left", ul), ("right", ur)):
        bad = np.flatnonzero(~cam.in_image(uv))
        if len(bad):
            raise InputError(f"{points_file}: point {bad[0] + 1} lies outside the {name} image "
                             f"({size[0]}x{size[1]})")
    if len(X) < MIN_DLT_POINTS:
        raise InputError(f"{points_file}: the DLT needs at least {MIN_DLT_POINTS} points, got {len(X)}")
    return calibrate_stereo_dlt(X, ul, ur, size, distortion=distortion)

