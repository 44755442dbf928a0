"""Chapter 3 in stereo - the object on the line of sight and its centre (``locate``'s last stages).

Notebook: ``notebooks/03-line-of-sight.ipynb``; chapter text: ``docs/chapters/03-line-of-sight.md``.
The 3D line of sight cast into the scene's depth (:func:`pointloc.los.cast_ray`) meets a surface;
the object there is grown (:func:`first_object_3d`, with the checks that a blob is of an
object's size), or found on the 2D line (:func:`pointloc.los.first_object_on_ray`); its centre
is the ray's point at its centroid or its own stereo centre (:func:`target_centre`).
:func:`first_object` and :func:`target_centre` are the stages :func:`pointloc.pipeline.locate`
calls.

Points are in the rectified left camera frame (metres); pixels are rectified (u, v).
"""
from __future__ import annotations


import cv2
import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import features as feat
from . import los, skin

__all__ = ["match_row", "first_object_3d", "first_object", "target_centre", "ray_point_at_pixel", "blob_center_stereo"]


def match_row(view: los.StereoView, uv: NDArray[np.float64], window: int, d_min: float,
               d_max: float) -> NDArray[np.float64]:
    """:func:`pointloc.depth.match_along_epipolar` (rectified, NCC) of one rectified left pixel,
    on the band of rows its window needs (the whole image need not be converted per call).

    Parameters
    ----------
    view : StereoView
    uv : (2,) rectified left pixel (u, v)
    window : int
        Odd window side, pixels.
    d_min, d_max : float
        Disparities searched, pixels.

    Returns
    -------
    (2,) the matched rectified right pixel, or NaN when nothing can be searched or matched.
    """
    from .depth import match_along_epipolar

    H, W = view.gray_left.shape
    r = window // 2 + 2
    v0 = int(max(0, np.floor(uv[1]) - r))
    v1 = int(min(H, np.ceil(uv[1]) + r + 1))
    if v1 - v0 < window or d_max < d_min:
        # no disparity to search (a right-image candidate on the wrong side of the left pixel)
        return np.array([np.nan, np.nan])
    # the columns the windows of the searched disparities need (the rest is not rectified)
    c0 = int(max(0, np.floor(uv[0] - d_max) - r))
    c1 = int(min(W, np.ceil(uv[0]) + r + 1))
    p = np.array([[uv[0] - c0, uv[1] - v0]])
    m, _ = match_along_epipolar(view.gray_left[v0:v1, c0:c1], view.gray_right[v0:v1, c0:c1], p, rectified=True,
                                window=window, min_disparity=d_min, max_disparity=d_max)
    return m[0] + np.array([c0, v0])


def ray_point_at_pixel(view: los.StereoView, origin: NDArray[np.float64], direction: NDArray[np.float64],
                        uv_rect: ArrayLike) -> NDArray[np.float64]:
    """The point of a 3D ray (rectified left frame) nearest the viewing ray of a rectified pixel.

    Parameters
    ----------
    view : StereoView
    origin : (3,) metres, rectified left frame
    direction : (3,) unit vector
    uv_rect : (2,) rectified left pixel (u, v)

    Returns
    -------
    (3,) metres (``origin`` when the two rays are parallel).
    """
    p = np.asarray(uv_rect, float).reshape(2)
    ray = np.array([(p[0] - view.cx) / view.f, (p[1] - view.cy) / view.f, 1.0])
    ray /= np.linalg.norm(ray)
    b = float(ray @ direction)
    den = 1.0 - b * b
    if den < 1e-9:
        return origin.copy()
    s = (b * float(ray @ origin) - float(origin @ direction)) / den
    return origin + s * direction


def blob_center_stereo(view: los.StereoView, blob: los.Blob, d_guess: float) -> NDArray[np.float64] | None:
    """An object's centre from its own blob (rectified left frame): the centroid matched along
    its row (window about half the blob, disparity within 30 % of ``d_guess``), pushed back
    along the viewing ray by half the blob's smaller side. None when it cannot be matched.

    Parameters
    ----------
    view : StereoView
    blob : Blob (rectified left image)
    d_guess : float
        Expected disparity, pixels.

    Returns
    -------
    (3,) metres, rectified left frame, or None.
    """
    w, h = int(blob.box[2]), int(blob.box[3])
    if min(w, h) < 6 or not np.isfinite(d_guess) or d_guess <= 0:
        return None
    win = int(np.clip(0.5 * min(w, h), 7, 31)) | 1
    m = match_row(view, blob.centroid, win, max(1.0, 0.7 * d_guess), 1.3 * d_guess)
    if not np.all(np.isfinite(m)):
        return None
    d = float(blob.centroid[0] - m[0])
    if d <= 0:
        return None
    S = view.point(blob.centroid, d)[0]
    r = 0.5 * min(w, h) * S[2] / view.f
    return S + r * S / np.linalg.norm(S)


def _blob_size_m(view: los.StereoView, blob: los.Blob, depth_m: float) -> tuple[float, float]:
    """The blob's box sides (smaller, larger) in metres at ``depth_m``."""
    w, h = float(blob.box[2]), float(blob.box[3])
    k = max(depth_m, 0.05) / view.f
    return min(w, h) * k, max(w, h) * k


def _reaches_window_edge(view: los.StereoView, uv_seed: NDArray[np.float64], size_px: float,
                         blob: los.Blob) -> bool:
    """Whether a blob of :func:`pointloc.los.segment_at` (seed ``uv_seed``, rectified left px;
    ``size_px``) touches the edge of the window it searched, where that edge is not the
    image's (the blob is larger than the window: a stand, the table or the wall)."""
    H, W = view.gray_left.shape
    u0, v0 = (round(float(x)) for x in uv_seed)
    half = int(max(12, 1.6 * size_px))
    x0, x1 = max(0, u0 - half), min(W, u0 + half + 1)
    y0, y1 = max(0, v0 - half), min(H, v0 + half + 1)
    bx, by, bw, bh = (int(x) for x in blob.box)
    return bool((bx <= x0 and x0 > 0) or (bx + bw >= x1 and x1 < W)
                or (by <= y0 and y0 > 0) or (by + bh >= y1 and y1 < H))


def _grow_at(view: los.StereoView, cast: los.RayCast, hit: int,
             saturated: bool = False) -> tuple[los.Blob | None, bool]:
    """:func:`pointloc.los.segment_at` of the object seeded at the ray's hit ``hit``
    (:func:`pointloc.los.object_seed`): the blob (None when it has no seed or cannot be grown)
    and whether it reaches the edge of the window searched (it is larger than the window: a
    stand, the table or the wall)."""
    seed = los.object_seed(view, cast, hit=hit, saturated=saturated)
    if seed is None:
        return None, False
    uv_s, c0, i0, d0 = seed
    size_px = 0.1 * view.f / max(float(cast.points[hit, 2]), 0.1)
    blob = los.segment_at(view, uv_s, d0, size_px, seed_chroma=c0, seed_intensity=i0, classify=False)
    if blob is None:
        return None, False
    return blob, _reaches_window_edge(view, uv_s, size_px, blob)


def _grow_dark_at(view: los.StereoView, cast: los.RayCast, hit: int, reach_m: float,
                  dark_max: float = 150.0, run: int = 3) -> tuple[los.Blob | None, bool]:
    """A plain dark object on the ray beyond the hit ``hit``, within ``reach_m`` metres along
    the ray: the first run of ``run`` samples whose R + G + B is below ``dark_max`` seeds a
    blob of that brightness, grown without a depth test (a plain black surface has no texture
    to match, so the ray's depth never meets it). Returns the blob (or None) and whether it
    reaches the edge of the window searched."""
    P = cast.ray_points
    if len(P) == 0:
        return None, False
    s_ray = (P - cast.origin) @ cast.direction
    idx = np.flatnonzero((np.arange(len(P)) >= hit) & (s_ray - s_ray[hit] <= reach_m))
    if len(idx) < run:
        return None, False
    H, W = view.gray_left.shape
    ij = np.clip(np.round(cast.uv[idx]).astype(int), 0, [W - 1, H - 1])
    ssum = view.left[ij[:, 1], ij[:, 0]].astype(np.float64).sum(axis=1)
    dark = ssum < dark_max
    k = next((j for j in range(len(idx) - run + 1) if dark[j:j + run].all()), None)
    if k is None:
        return None, False
    j = idx[k + run // 2]
    z = float(P[j, 2])
    if z <= 0.05:
        return None, False
    size_px = 0.1 * view.f / max(z, 0.1)
    uv_s = cast.uv[j]
    blob = los.segment_at(view, uv_s, view.f * view.baseline / z, size_px,
                          seed_chroma=np.array([1 / 3, 1 / 3]), seed_intensity=float(np.median(ssum[k:k + run])),
                          depth_check=False, classify=False)
    if blob is None:
        return None, False
    return blob, _reaches_window_edge(view, uv_s, size_px, blob)


def _hand_rect(view: los.StereoView, hand_mask: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """The raw left hand mask's pixels in the rectified left image, dilated by 3 px (H, W)."""
    H, W = view.gray_left.shape
    ys, xs = feat.mask_pixels(hand_mask)
    q = np.round(view.to_rect(np.column_stack([xs, ys]).astype(np.float64))).astype(int)
    q = q[(q[:, 0] >= 0) & (q[:, 0] < W) & (q[:, 1] >= 0) & (q[:, 1] < H)]
    hand_rect = np.zeros((H, W), bool)
    if len(q):
        x0, y0 = np.maximum(q.min(0) - 4, 0)
        x1, y1 = np.minimum(q.max(0) + 5, [W, H])
        crop = np.zeros((y1 - y0, x1 - x0), np.uint8)
        crop[q[:, 1] - y0, q[:, 0] - x0] = 1
        hand_rect[y0:y1, x0:x1] = cv2.dilate(crop, np.ones((7, 7), np.uint8)) > 0
    return hand_rect


def _touches(blob: los.Blob | None, mask: NDArray[np.bool_] | None) -> bool:
    """Whether a blob's outline enters a mask (rectified left image; False without either)."""
    if blob is None or mask is None or len(blob.contour) == 0:
        return False
    H, W = mask.shape
    c = np.asarray(blob.contour).reshape(-1, 2)
    c = c[(c[:, 0] >= 0) & (c[:, 0] < W) & (c[:, 1] >= 0) & (c[:, 1] < H)]
    return bool(len(c) and mask[c[:, 1], c[:, 0]].any())


def first_object_3d(view: los.StereoView, el: NDArray[np.float64], tl: NDArray[np.float64], E: NDArray[np.float64],
                     T: NDArray[np.float64], hand_mask: NDArray[np.bool_] | None,
                     object_size_m: tuple[float, float] | None = None,
                     next_hits_m: float = 0.2, max_next_hits: int = 3, hand_hit_m: float = 0.0,
                     centre_out: list[NDArray[np.float64]] | None = None,
                     behind_m: float = 0.0) -> los.Blob | None:
    """The object the 3D line of sight from ``E`` through ``T`` (rectified left frame) meets
    first: :func:`pointloc.los.cast_ray` (the hand's pixels, dilated by 3 px, skipped: the line of
    sight of a finger pointing at the cameras crosses its own hand in the image), then
    :func:`pointloc.los.object_seed` and :func:`pointloc.los.segment_at` (a 5x5 blob of the hit's
    median colour when the object cannot be grown). None without a hit.

    With ``object_size_m = (smallest, largest)``, a blob whose box sides (metres at the hit's
    depth) are not both within that range, or that reaches the edge of the window
    :func:`pointloc.los.segment_at` searched, is not an object on its own (a thin strip of the
    table top or of the background just behind the object's top, a sliver of a stand, or the
    stand or the table with the object merged into it). The candidates then are: the object
    grown from the coloured samples at the same hit (``object_seed(saturated=True)``: an
    object hit on its white stripes or at its edge), the objects at the ray's next hits within
    ``next_hits_m`` metres along it (at most ``max_next_hits``: the ray grazed the table top or
    the wall just behind the object), and a plain dark object on the ray within the same reach
    (:func:`_grow_dark_at`: no texture, so the ray's depth never meets it). Of those of an
    object's size, the one whose centroid lies nearest the 2D line of sight relative to its
    half-size, and within it, is the object (the line of sight passes through the target's
    centre); without one, the first blob stands.

    Parameters
    ----------
    view : StereoView
    el, tl : (2,) the eye and the fingertip, rectified left pixels
    E, T : (3,) the eye and the fingertip, metres, rectified left frame
    hand_mask : (H, W) bool raw left image, or None (the hand's pixels not skipped)
    object_size_m : (float, float) or None
        Smallest and largest box side of an object, metres.
    next_hits_m : float
        Reach along the ray of the next hits considered, metres.
    max_next_hits : int
    hand_hit_m : float
        A first hit within this distance of ``T``, not of an object's size, is passed over,
        metres.
    centre_out : list, optional
        Receives the hit's pushed-on centre (3,) when the first blob stands although not of
        an object's size.
    behind_m : float
        How far beyond the hit that centre lies along the ray, metres.

    Returns
    -------
    Blob (rectified left image) or None.
    """
    hand_rect = None if hand_mask is None else _hand_rect(view, hand_mask)
    cast = los.cast_ray(view, el, tl, E, T, exclude=hand_rect)
    if cast.hit < 0:
        return None
    blob, cut = _grow_at(view, cast, cast.hit)

    def plausible(b: los.Blob | None, b_cut: bool, hit: int) -> bool:
        if b is None or object_size_m is None:
            return b is not None
        lo, hi = _blob_size_m(view, b, float(cast.points[hit, 2]))
        return not b_cut and lo >= object_size_m[0] and hi <= object_size_m[1]

    if object_size_m is not None and hand_hit_m > 0:
        # the hand's own edge, just beyond the fingertip, or the arm the hand is on (a blob not
        # of an object's size touching the hand): the next hit is the first
        while len(cast.hits) > 1 and ((float(cast.s[cast.hit]) < hand_hit_m and not plausible(blob, cut, cast.hit))
                                      or _touches(blob, hand_rect)):
            cast.hits = cast.hits[1:]
            cast.hit = cast.hits[0]
            blob, cut = _grow_at(view, cast, cast.hit)

    if object_size_m is not None and not plausible(blob, cut, cast.hit):
        # not an object's size: the object by its own colour at the same hit, the object at
        # the next hits, or a plain dark object; of those of an object's size, the one whose
        # centroid lies nearest the 2D line of sight relative to its half-size, within it (the
        # line of sight passes through the object's centre)
        ray2 = los.line_of_sight_2d(el, tl)
        nrm = np.array([-ray2.direction[1], ray2.direction[0]])
        best: tuple[float, los.Blob | None] = (1.0, None)

        def consider(b: los.Blob | None, b_cut: bool, hit: int) -> None:
            nonlocal best
            if not plausible(b, b_cut, hit):
                return
            assert b is not None
            off = abs(float((b.centroid - ray2.origin) @ nrm)) / max(0.5 * float(min(b.box[2:])), 1.0)
            if off <= best[0]:
                best = (off, b)

        plain = los.object_seed(view, cast)
        sat = los.object_seed(view, cast, saturated=True)
        if sat is not None and plain is not None and not (
                np.allclose(sat[0], plain[0]) and np.allclose(sat[1], plain[1], atol=0.01)):
            consider(*_grow_at(view, cast, cast.hit, saturated=True), cast.hit)  # else: the same blob
        s0 = float(cast.s[cast.hit])
        for h in cast.hits[1:1 + max_next_hits]:
            if float(cast.s[h]) - s0 > next_hits_m:
                break
            consider(*_grow_at(view, cast, h), h)
        consider(*_grow_dark_at(view, cast, cast.hit, next_hits_m), cast.hit)
        if best[1] is not None:
            return best[1]
        if centre_out is not None and behind_m > 0:
            centre_out.append(cast.ray_points[cast.hit] + behind_m * cast.direction)
    if blob is None:  # keep the hit: a small blob around the seed, its median colour
        seed = los.object_seed(view, cast)
        assert seed is not None
        uv_s = seed[0]
        H, W = view.gray_left.shape
        u, v = int(round(uv_s[0])), int(round(uv_s[1]))
        patch = view.left[max(v - 2, 0):min(v + 3, H), max(u - 2, 0):min(u + 3, W)].reshape(-1, 3)
        col = np.median(patch, axis=0) if len(patch) else np.zeros(3)
        blob = los.Blob(1, uv_s.copy(), 1, np.array([u - 2, v - 2, 5, 5]), col.astype(np.float64),
                        "unknown", "box", np.zeros((0, 2), np.int64))
    return blob



def first_object(
    view: los.StereoView, face: ArrayLike, el: NDArray[np.float64], tl: NDArray[np.float64],
    E: NDArray[np.float64], T: NDArray[np.float64], hand_mask: NDArray[np.bool_] | None,
    hull_object: los.Object3D | None = None, method: str = "3d",
    object_size_m: tuple[float, float] | None = (0.03, 0.25), hand_hit_m: float = 0.12, behind_m: float = 0.0,
) -> tuple[los.Blob | None, str, NDArray[np.float64] | None]:
    """Stage: the first object on the line of sight from the eye ``E`` through the fingertip ``T``.

    The object pointed through the hand (``hull_object``) when there is one, grown at full
    resolution around its centroid; else, with ``method="3d"``, :func:`first_object_3d` (the
    hand's pixels in ``hand_mask`` skipped); else (or when it meets nothing) the first segmented
    object on the 2D line from the eye through the fingertip, the person excluded.

    Parameters
    ----------
    view : StereoView
    face : (4,) raw left face box
    el, tl : (2,) the eye and the fingertip, rectified left pixels
    E, T : (3,) the eye and the fingertip, metres
    hand_mask : (H, W) bool raw left, or None
    hull_object : Object3D or None
    method : {"3d", "2d"}
    object_size_m, hand_hit_m, behind_m : see :func:`first_object_3d`

    Returns
    -------
    (the blob, classified, or None; the method that found it: "hull", "3d" or "2d"; the hit's
    centre when :func:`first_object_3d` kept a blob not of an object's size and ``behind_m`` > 0,
    else None)
    """
    fB = view.f * view.baseline
    blob: los.Blob | None = None
    hit_centre: list[NDArray[np.float64]] = []
    used = method
    if hull_object is not None:
        # grown at full resolution around its centroid (its half-resolution silhouette when
        # that fails)
        used = "hull"
        c = hull_object.center
        blob = los.segment_at(view, hull_object.blob.centroid, fB / c[2], 0.1 * view.f / max(float(c[2]), 0.1))
        if blob is None or float(np.hypot(*(blob.centroid - hull_object.blob.centroid))) > 0.5 * max(hull_object.blob.box[2:]):
            blob = hull_object.describe()
    elif method == "3d":
        blob = first_object_3d(view, el, tl, E, T, hand_mask, object_size_m, hand_hit_m=hand_hit_m,
                               centre_out=hit_centre, behind_m=behind_m)
    if blob is None:
        used = "2d"
        H, W = view.gray_left.shape
        f = np.asarray(face).reshape(4)
        person = skin.person_mask((H, W), np.round(np.r_[view.to_rect(f[:2][None].astype(float))[0], f[2:]]).astype(int))
        ray2 = los.line_of_sight_2d(el, tl)
        labels, blobs = los.segment_objects(view.left, exclude=person, roi=los.ray_roi(ray2, W, H))
        blob, _ = los.first_object_on_ray(labels, blobs, ray2)
    if blob is not None:
        los.classify_blob(blob)  # the candidates were grown unclassified: only the target's shape
    return blob, used, (hit_centre[0] if hit_centre and used == "3d" else None)


def target_centre(
    view: los.StereoView, blob: los.Blob, origin: NDArray[np.float64], direction: NDArray[np.float64],
    method: str, hull_object: los.Object3D | None = None, hit_centre: NDArray[np.float64] | None = None,
    stereo_center_cos: float = 0.6, stereo_center_max_m: float = 0.2,
) -> tuple[NDArray[np.float64], str, NDArray[np.float64], NDArray[np.float64] | None] | None:
    """Stage: the target's centre (match and triangulation).

    The line of sight passes through the target: its centre is the ray's point at the blob
    centroid's pixel. Along a line of sight nearly parallel to the centroid's viewing ray
    (cosine above ``stereo_center_cos``) the ray fixes the depth badly, and the blob's own
    stereo centre (:func:`blob_center_stereo`) is taken when the two agree within
    ``stereo_center_max_m``. The object found on the 2D line (``method="2d"``: the 3D ray met
    nothing) takes its stereo centre whenever there is one. The hull's object keeps its
    triangulated centre; a hit centre (``hit_centre``) stands for itself.

    Returns
    -------
    (centre (3,) metres, source: "ray", "stereo" or "hit", the ray's point (3,), the blob's
    stereo centre (3,) or None) or None when the centre is not in front of the cameras.
    """
    fB = view.f * view.baseline
    C_ray = ray_point_at_pixel(view, origin, direction, blob.centroid)
    if hull_object is not None:
        C = hull_object.center.copy()
        return C, "stereo", C_ray, C.copy()
    C = hit_centre.copy() if hit_centre is not None else C_ray.copy()
    if not (np.all(np.isfinite(C)) and C[2] > 0.05):
        return None
    if hit_centre is not None:
        return C, "hit", C_ray, blob_center_stereo(view, blob, fB / C[2])
    C_blob = blob_center_stereo(view, blob, fB / C[2])
    cos_view = abs(float(direction @ C)) / float(np.linalg.norm(C))
    if C_blob is not None and (method == "2d" or (cos_view > stereo_center_cos
                                                  and float(np.linalg.norm(C_blob - C)) < stereo_center_max_m)):
        # the 2D line's object: the ray met nothing in depth, so its point is no better than
        # the fingertip's depth; the blob's own stereo centre is the object's
        return C_blob, "stereo", C_ray, C_blob
    return C, "ray", C_ray, C_blob
