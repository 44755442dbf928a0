"""Chapter 2 - feature detection: face, eye, skin, pointing hand and fingertip.

Notebook: ``notebooks/02-feature-detection.ipynb``; chapter text:
``docs/chapters/02-feature-detection.md``.

The report found the face and the eyes with OpenCV's Haar cascades, segmented skin with fixed
YCbCr/HSV thresholds, dropped skin-coloured background blobs with a boundary check, and took the
fingertip as the extreme boundary point of the hand in the pointing direction (straight, left or
right). This module implements those steps as the report describes them and the improvements
that make them work on every trial:

- the face cascade runs on a downscaled grey image (speed), the eye cascade only inside the
  upper part of the face, and the eye centre is refined to the dark iris blob in the eye box
  (:func:`refine_eye_center`), with a face-geometry fallback when the eye cascade finds nothing;
- an adaptive skin model (:class:`SkinModel`), a Gaussian in normalised (r, g) chromaticity
  learnt from the detected face, so lighting and skin tone matter less than with fixed
  thresholds;
- the pointing hand is chosen among skin blobs below the face and within a radius of it, for
  either arm (:func:`find_hand`);
- the fingertip is the extreme point of the hand blob along the arm's pointing axis (principal
  axis of the blob, oriented away from the body and by the eye-to-hand direction), refined on the
  contour (:func:`fingertip_axis`, the default); the report's method is :func:`fingertip_boundary`.

All pixel coordinates are (u, v) = (column, row) floats with (0, 0) the centre of the top-left
pixel; boxes are ``[x, y, w, h]`` integers (top-left corner and size, pixels). Images are
(H, W, 3) uint8 RGB.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any, Literal

import cv2
import numpy as np
from numpy.typing import ArrayLike, NDArray

from .errors import InputError

__all__ = [
    "REPORT_CR_RANGES",
    "REPORT_HUE_RANGE",
    "FaceEyes",
    "SkinModel",
    "Hand",
    "Features",
    "as_rgb",
    "mask_pixels",
    "face_candidates",
    "detect_faces",
    "detect_eyes",
    "refine_eye_center",
    "choose_eye",
    "detect_face_and_eye",
    "skin_mask_report",
    "fit_skin_model",
    "skin_mask_adaptive",
    "boundary_check",
    "complete_hand_mask",
    "find_hand",
    "fingertip_boundary",
    "fingertip_axis",
    "find_fingertip",
    "detect_features",
    "detect_hand_and_fingertip",
    "fingertip_in_rectified_right",
    "fingertip_ends",
    "end_taper",
    "hand_blob_in_rectified_right",
    "person_mask",
    "skin_in_roi",
    "box_iou",
    "clothes_color",
]

#: The report's two Cr (YCbCr, 0..255 scale) ranges for skin.
REPORT_CR_RANGES: dict[str, tuple[float, float]] = {"narrow": (140.0, 165.0), "wide": (140.0, 195.0)}
#: The report's HSV hue range for skin (hue scaled to 0..1).
REPORT_HUE_RANGE: tuple[float, float] = (0.01, 0.1)

_CASCADES: dict[str, Any] = {}


#: Side of a Haar frontal-face box over the width of MTCNN's box of the same face (median of
#: the studio's pointing-30 trials).
HAAR_FACE_SCALE = 1.15


def _cascade(name: str) -> Any:
    """Load (once) one of the Haar cascades that ship with OpenCV (``cv2.data.haarcascades``)."""
    if name not in _CASCADES:
        clf = cv2.CascadeClassifier(cv2.data.haarcascades + name)
        if clf.empty():  # pragma: no cover - broken OpenCV install
            raise InputError(f"OpenCV Haar cascade {name} could not be loaded")
        _CASCADES[name] = clf
    return _CASCADES[name]


def as_rgb(image: ArrayLike, name: str = "image") -> NDArray[np.uint8]:
    """Check and return an (H, W, 3) uint8 RGB image (grey (H, W) images are replicated).

    A colour :class:`pointloc.los.RectifiedImage` is returned as it is: it is warped where it
    is indexed (the callers that only read regions of it warp only those)."""
    from .los.stereo import RectifiedImage

    if isinstance(image, RectifiedImage) and image.ndim == 3:
        return image  # type: ignore[return-value]
    im = np.asarray(image)
    if im.ndim == 2:
        im = np.repeat(im[:, :, None], 3, axis=2)
    if im.ndim != 3 or im.shape[2] not in (3, 4) or im.shape[0] < 8 or im.shape[1] < 8:
        raise InputError(f"{name} must be an (H, W, 3) RGB image, got shape {im.shape}")
    if im.shape[2] == 4:
        im = im[:, :, :3]
    if im.dtype != np.uint8:
        if np.issubdtype(im.dtype, np.floating) and np.nanmax(im) <= 1.0:
            im = np.clip(im * 255.0 + 0.5, 0, 255)
        im = np.clip(im, 0, 255).astype(np.uint8)
    return np.ascontiguousarray(im)


def _gray(image: NDArray[np.uint8]) -> NDArray[np.uint8]:
    return image if image.ndim == 2 else cv2.cvtColor(image, cv2.COLOR_RGB2GRAY)



def mask_pixels(mask: ArrayLike) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """Row and column indices ``(vs, us)`` of a boolean mask's true pixels, row-major order
    (``np.nonzero``'s result, through ``cv2.findNonZero``: about 40x faster on a 640x480 mask
    with a small blob)."""
    m = np.ascontiguousarray(np.asarray(mask, bool))
    if m.ndim != 2:
        raise InputError(f"mask must be (H, W), got shape {m.shape}")
    pts = cv2.findNonZero(m.view(np.uint8))
    if pts is None:
        return np.zeros(0, np.intp), np.zeros(0, np.intp)
    pts = pts.reshape(-1, 2).astype(np.intp)
    return pts[:, 1], pts[:, 0]



def _roi_components(mask: NDArray[np.bool_], roi: tuple[int, int, int, int]) -> tuple[int, NDArray[np.int32], NDArray[np.int32], NDArray[np.float64]]:
    """``cv2.connectedComponentsWithStats`` (8-connected) of a full-size mask that is empty
    outside ``roi`` = (x0, y0, x1, y1): labels of the ROI only, stats and centroids in full-image
    pixels (the same components as the full mask's, at the ROI's cost)."""
    x0, y0, x1, y1 = roi
    n, lab, stats, cents = cv2.connectedComponentsWithStats(
        np.ascontiguousarray(mask[y0:y1, x0:x1]).view(np.uint8), connectivity=8)
    stats = stats.copy()
    stats[:, 0] += x0
    stats[:, 1] += y0
    return n, lab, stats, cents + np.array([x0, y0], float)


def _roi_label_mask(shape: tuple[int, int], lab: NDArray[np.int32], roi: tuple[int, int, int, int], i: int) -> NDArray[np.bool_]:
    """Full-size (H, W) mask of ROI label ``i`` (see :func:`_roi_components`)."""
    x0, y0, x1, y1 = roi
    out = np.zeros(shape, bool)
    out[y0:y1, x0:x1] = lab == i
    return out


def box_iou(a: ArrayLike, b: ArrayLike) -> float:
    """Intersection over union of two ``[x, y, w, h]`` boxes (0 when either is empty)."""
    ax, ay, aw, ah = [float(v) for v in np.asarray(a, float).reshape(4)]
    bx, by, bw, bh = [float(v) for v in np.asarray(b, float).reshape(4)]
    iw = max(0.0, min(ax + aw, bx + bw) - max(ax, bx))
    ih = max(0.0, min(ay + ah, by + bh) - max(ay, by))
    inter = iw * ih
    union = aw * ah + bw * bh - inter
    return inter / union if union > 0 else 0.0


# --------------------------------------------------------------------------------------------
# Face and eyes
# --------------------------------------------------------------------------------------------
def face_candidates(image: ArrayLike, max_candidates: int = 3, factor: int = 4,
                    max_face_px: int = 140) -> NDArray[np.int64]:
    """Regions that may hold a face: skin-coloured blobs of a quarter-resolution image.

    A broad skin rule (Chai and Ngan's YCbCr box, Cr in [133, 173] and Cb in [77, 127], which
    also accepts the dim, weakly saturated skin the report's Cr >= 140 misses) runs on the
    image shrunk ``factor`` times; blobs of plausible face size are enlarged to search windows for the Haar
    cascade, topmost first (faces are above hands). This makes face detection an order of
    magnitude faster than a full-image cascade.

    Parameters
    ----------
    image : (H, W, 3) uint8 RGB
    max_candidates : int
    factor : int
        Downscaling factor of the skin pass.
    max_face_px : int
        Largest face searched, pixels.

    Returns
    -------
    (K, 5) int64 search windows ``[x, y, w, h, r]`` in full-resolution pixels, ``r`` the radius
    of the skin peak (pixels; faces of 1.2 r to 3.2 r are searched in the window).
    """
    rgb = as_rgb(image)
    H, W = rgb.shape[:2]
    small = cv2.resize(rgb, (max(1, W // factor), max(1, H // factor)), interpolation=cv2.INTER_AREA)
    ycc = cv2.cvtColor(small, cv2.COLOR_RGB2YCrCb)
    m = cv2.inRange(ycc, (30, 133, 77), (255, 173, 127))
    m = (m > 0).astype(np.uint8)
    m = cv2.morphologyEx(m, cv2.MORPH_CLOSE, np.ones((3, 3), np.uint8))
    # faces are thick skin regions: peaks of the distance transform (a face joined to a neck or
    # to skin-coloured clothes still has its own peak)
    dt = cv2.distanceTransform(m, cv2.DIST_L2, 3)
    peaks = (dt >= 2.0) & (dt >= cv2.dilate(dt, np.ones((7, 7), np.uint8)) - 1e-3)
    ys, xs = np.nonzero(peaks)
    cands: list[tuple[float, list[int]]] = []
    for y, x in sorted(zip(ys.tolist(), xs.tolist())):
        if len(cands) >= max_candidates:
            break  # the topmost windows are kept, in order
        r = float(dt[y, x]) * factor
        if r > 0.45 * max_face_px:
            continue
        cx, cy = (x + 0.5) * factor, (y + 0.5) * factor
        if any(abs(cx - (c[1][0] + c[1][2] / 2)) < c[1][2] / 3 and abs(cy - (c[1][1] + c[1][3] / 2)) < c[1][3] / 3
               for c in cands):
            continue  # already covered by a window
        half = 2.2 * r + 12
        x0, y0 = int(max(0, cx - half)), int(max(0, cy - half))
        x1, y1 = int(min(W, cx + half)), int(min(H, cy + half))
        cands.append((y, [x0, y0, x1 - x0, y1 - y0, int(r)]))
    # the topmost peaks (the head is above the hands), in order
    out = np.array([c[1] for c in cands[:max_candidates]], np.int64).reshape(-1, 5)
    return out


def _skin_fraction(rgb: NDArray[np.uint8], box: ArrayLike) -> float:
    """Fraction of broad-rule skin pixels (Chai-Ngan YCbCr box) in the central half of a box."""
    x, y, w, h = [int(round(float(v))) for v in np.asarray(box).reshape(4)]
    H, W = rgb.shape[:2]
    x0, x1 = max(0, x + w // 4), min(W, x + w - w // 4)
    y0, y1 = max(0, y + h // 4), min(H, y + h - h // 4)
    if x1 <= x0 or y1 <= y0:
        return 0.0
    ycc = cv2.cvtColor(np.ascontiguousarray(rgb[y0:y1, x0:x1]), cv2.COLOR_RGB2YCrCb)
    return float((cv2.inRange(ycc, (30, 133, 77), (255, 173, 127)) > 0).mean())


def detect_faces(
    image: ArrayLike,
    scale: float = 1.0,
    min_face_px: int = 34,
    max_face_px: int | None = 140,
    scale_factor: float = 1.05,
    min_neighbors: int = 3,
    cascade: str = "haarcascade_frontalface_alt2.xml",
    guided: bool = True,
    full_scale_factor: float = 1.05,
    min_skin_fraction: float = 0.25,
    early_stop: bool = True,
    guided_only: bool = False,
    gray: NDArray[np.uint8] | None = None,
) -> NDArray[np.int64]:
    """Frontal faces with OpenCV's Haar cascade, largest first.

    With ``guided`` the cascade runs only in the search windows of :func:`face_candidates`
    (skin blobs), and on the whole image only when none of them holds a face.

    Parameters
    ----------
    image : (H, W, 3) uint8 RGB or (H, W) grey (grey images are searched whole)
    scale : float
        The cascade runs on the image (or window) resized by this factor.
    min_face_px, max_face_px : int
        Face sizes searched, in full-resolution pixels.
    scale_factor, min_neighbors : float, int
        OpenCV's ``detectMultiScale`` parameters (in the skin windows).
    cascade : str
        File name in ``cv2.data.haarcascades``.
    guided : bool
        Search skin-blob windows first (colour images only).
    full_scale_factor : float
        Scale step of the whole-image search (used when the windows hold no face).
    min_skin_fraction : float
        Whole-image detections (colour images) must have this fraction of skin pixels (broad
        YCbCr rule) in the central half of their box.
    early_stop : bool
        Stop at the first (topmost) window holding a face; False searches every window and
        keeps the topmost detection.
    guided_only : bool
        Search the skin-guided windows only (no whole-image fallback).
    gray : (H, W) uint8, optional
        The colour image's grey version when the caller has it already (not computed again).

    Returns
    -------
    (N, 4) int64
        Boxes ``[x, y, w, h]`` in full-resolution pixels, topmost first (in guided mode only the
        topmost detection of the windows: the head is above the hands).
    """
    im = np.asarray(image)
    if not 0.05 <= scale <= 1.0:
        raise InputError(f"scale must be in [0.05, 1], got {scale}")
    if im.ndim == 3:
        rgb = as_rgb(im)
        gray = _gray(rgb) if gray is None or gray.shape != rgb.shape[:2] else gray
    else:
        rgb, gray = None, im.astype(np.uint8)
    clf = _cascade(cascade)
    mn = max(20, int(round(min_face_px * scale)))
    kw: dict[str, Any] = {"minSize": (mn, mn)}
    if max_face_px is not None:
        mx = max(mn + 1, int(round(max_face_px * scale)))
        kw["maxSize"] = (mx, mx)

    def run(g: NDArray[np.uint8], x0: int, y0: int, r: float | None = None,
            sf: float = scale_factor, equalize: bool = True) -> list[NDArray[np.float64]]:
        small = g if scale == 1.0 else cv2.resize(g, None, fx=scale, fy=scale, interpolation=cv2.INTER_AREA)
        k = dict(kw)
        if r is not None:
            lo = max(mn, int(1.2 * r * scale))
            hi = max(lo + 2, int(3.2 * r * scale))
            if max_face_px is not None:
                hi = min(hi, k["maxSize"][0])
            if hi <= lo:
                return []
            k = {"minSize": (lo, lo), "maxSize": (hi, hi)}
        if min(small.shape) < k["minSize"][0]:
            return []
        # windows are searched as they are (equalising a small window's histogram changes the
        # face's contrast with what else is in it); the whole image is equalised
        found = clf.detectMultiScale(cv2.equalizeHist(small) if r is None and equalize else small, scaleFactor=sf,
                                     minNeighbors=min_neighbors, **k)
        return [np.asarray(f, float) / scale + np.array([x0, y0, 0, 0]) for f in found]

    boxes: list[NDArray[np.float64]] = []
    if guided and rgb is not None:
        for x, y, w, h, r in face_candidates(rgb, max_face_px=max_face_px or 10 ** 6):
            boxes += run(gray[y:y + h, x:x + w], int(x), int(y), float(r))
            if boxes and early_stop:
                break  # windows come topmost first: the head is above the hands and clothes
        if boxes:
            # the head is the topmost skin blob: a false detection on the hands or the clothes
            # lies lower
            boxes = [min(boxes, key=lambda b: b[1] + b[3] / 2.0)]
    for equalize in (False, True):
        if boxes or guided_only:
            break
        # the whole image, with a coarser scale step (it costs ~10x a window): as it is, then
        # equalised (equalising a dim scene can wash a pale face out and bring out patterned
        # clothes)
        boxes = run(gray, 0, 0, None, max(scale_factor, full_scale_factor), equalize)
        if rgb is not None and boxes:
            # a face is mostly skin: drop whole-image detections on clothes or walls
            boxes = [b for b in boxes if _skin_fraction(rgb, b) >= min_skin_fraction]
    if not boxes:
        return np.zeros((0, 4), np.int64)
    b = np.round(np.array(boxes)).astype(np.int64)
    # merge duplicates; the topmost first (the head is above the hands and the clothes, where
    # the cascade's false detections are)
    order = np.argsort(b[:, 1] + b[:, 3] / 2.0, kind="stable")
    kept: list[NDArray[np.int64]] = []
    for i in order:
        if all(box_iou(b[i], k) < 0.3 for k in kept):
            kept.append(b[i])
    return np.array(kept, np.int64).reshape(-1, 4)


def detect_eyes(
    image: ArrayLike,
    face_box: ArrayLike,
    scale_factor: float = 1.08,
    min_neighbors: int = 3,
    cascade: str = "haarcascade_eye.xml",
) -> NDArray[np.int64]:
    """Eyes with OpenCV's Haar eye cascade, searched only in the upper part of the face box.

    Parameters
    ----------
    image : (H, W, 3) uint8 RGB or (H, W) grey
    face_box : (4,) ``[x, y, w, h]`` pixels
    scale_factor, min_neighbors : float, int
        ``detectMultiScale`` parameters.
    cascade : str
        File name in ``cv2.data.haarcascades``.

    Returns
    -------
    (M, 4) int64
        Eye boxes ``[x, y, w, h]`` in image pixels (at most two, the two most face-like: in the
        upper 60 % of the face, of plausible size, sorted by ``u``).
    """
    im = np.asarray(image)
    gray = _gray(as_rgb(im)) if im.ndim == 3 else im.astype(np.uint8)
    x, y, w, h = [int(v) for v in np.asarray(face_box).reshape(4)]
    H, W = gray.shape
    x0, y0 = max(0, x), max(0, y + int(0.12 * h))
    x1, y1 = min(W, x + w), min(H, y + int(0.62 * h))
    if x1 - x0 < 12 or y1 - y0 < 8:
        return np.zeros((0, 4), np.int64)
    roi = gray[y0:y1, x0:x1]
    # the eye cascade works best on eyes of about 15-40 px: bring the face to ~100 px wide
    s = float(np.clip(100.0 / max(w, 1), 0.25, 3.0))
    roi_s = cv2.resize(roi, None, fx=s, fy=s, interpolation=cv2.INTER_LINEAR if s > 1 else cv2.INTER_AREA)
    roi_s = cv2.equalizeHist(roi_s)
    mn = max(10, int(0.12 * w * s))
    mx = max(mn + 2, int(0.45 * w * s))
    found = _cascade(cascade).detectMultiScale(roi_s, scaleFactor=scale_factor,
                                               minNeighbors=min_neighbors,
                                               minSize=(mn, mn), maxSize=(mx, mx))
    if len(found) == 0:
        return np.zeros((0, 4), np.int64)
    b = np.asarray(found, float) / s
    b[:, 0] += x0
    b[:, 1] += y0
    boxes = np.round(b).astype(np.int64)
    # keep the two best: centres in the upper face, not overlapping each other
    cy = boxes[:, 1] + boxes[:, 3] / 2.0
    score = -np.abs(cy - (y + 0.38 * h)) / h
    order = np.argsort(-score, kind="stable")
    kept: list[NDArray[np.int64]] = []
    for i in order:
        if all(box_iou(boxes[i], k) < 0.2 for k in kept):
            kept.append(boxes[i])
        if len(kept) == 2:
            break
    out = np.array(kept, np.int64).reshape(-1, 4)
    return out[np.argsort(out[:, 0], kind="stable")]


def refine_eye_center(image: ArrayLike, eye_box: ArrayLike) -> NDArray[np.float64]:
    """The iris centre inside an eye box: the darkest blob, weighted centroid, sub-pixel.

    The Haar eye box is centred on the eye only roughly (it includes the eyebrow and is biased
    in size); the iris is the darkest compact region near the box centre. The grey patch is
    smoothed, pixels darker than a low percentile near the centre are kept and their
    darkness-weighted centroid is returned.

    Parameters
    ----------
    image : (H, W, 3) uint8 RGB or (H, W) grey
    eye_box : (4,) ``[x, y, w, h]`` pixels

    Returns
    -------
    (2,) float64
        ``(u, v)`` pixels.
    """
    im = np.asarray(image)
    x, y, w, h = [int(v) for v in np.asarray(eye_box).reshape(4)]
    H, W = im.shape[:2]
    # search the central part of the box (the eyebrow sits in the top quarter)
    x0, x1 = max(0, x + w // 6), min(W, x + w - w // 6)
    y0, y1 = max(0, y + h // 4), min(H, y + h - h // 6)
    if x1 - x0 < 3 or y1 - y0 < 3:
        return np.array([x + (w - 1) / 2.0, y + (h - 1) / 2.0])
    # the grey of the patch only
    part = np.ascontiguousarray(as_rgb(im)[y0:y1, x0:x1]) if im.ndim == 3 else im[y0:y1, x0:x1]
    patch = _gray(part).astype(np.float32)
    k = max(3, (min(w, h) // 6) | 1)
    patch = cv2.GaussianBlur(patch, (k, k), 0)
    yy, xx = np.mgrid[0:patch.shape[0], 0:patch.shape[1]].astype(np.float32)
    # a mild centre prior so a dark corner does not win over the iris
    cxp, cyp = (patch.shape[1] - 1) / 2.0, (patch.shape[0] - 1) / 2.0
    prior = ((xx - cxp) / patch.shape[1]) ** 2 + ((yy - cyp) / patch.shape[0]) ** 2
    rng = float(patch.max() - patch.min()) + 1e-3
    cost = (patch - patch.min()) / rng + 0.8 * prior
    thr = np.percentile(cost, 12)
    wgt = np.clip(thr - cost, 0, None)
    s = float(wgt.sum())
    if s <= 0:
        j = int(np.argmin(cost))
        return np.array([x0 + j % patch.shape[1], y0 + j // patch.shape[1]], float)
    return np.array([x0 + float((wgt * xx).sum()) / s, y0 + float((wgt * yy).sum()) / s])


def choose_eye(
    eyes_uv: ArrayLike,
    face_box: ArrayLike,
    which: Literal["right", "left"] = "right",
) -> NDArray[np.float64] | None:
    """Pick the subject's right or left eye among detected eye centres.

    The subject faces the camera, so the subject's right eye appears on the image's left
    (smaller ``u``). With one detection it is kept if it lies on the expected half of the face.

    Parameters
    ----------
    eyes_uv : (M, 2) eye centres, pixels
    face_box : (4,) ``[x, y, w, h]``
    which : {"right", "left"}
        The subject's eye the line of sight starts from (the report used the right eye).

    Returns
    -------
    (2,) float64 or None
    """
    if which not in ("right", "left"):
        raise InputError(f"which must be 'right' or 'left', got {which!r}")
    e = np.asarray(eyes_uv, float).reshape(-1, 2)
    if len(e) == 0:
        return None
    x, _, w, _ = [float(v) for v in np.asarray(face_box).reshape(4)]
    mid = x + w / 2.0
    if len(e) >= 2:
        e = e[np.argsort(e[:, 0], kind="stable")]
        pick = e[0] if which == "right" else e[-1]
        # two detections on the same side: keep the one on the expected side if any
        if (pick[0] < mid) != (which == "right"):
            return None
        return pick.copy()
    on_left = e[0, 0] < mid
    return e[0].copy() if on_left == (which == "right") else None


def _eye_from_geometry(face_box: ArrayLike, which: str) -> NDArray[np.float64]:
    """Where the eye sits in a frontal face box (Haar frontal-face proportions)."""
    x, y, w, h = [float(v) for v in np.asarray(face_box).reshape(4)]
    du = -0.19 if which == "right" else 0.19
    return np.array([x + w * (0.5 + du) - 0.5, y + 0.40 * h - 0.5])


@dataclass
class FaceEyes:
    """Face box, the eye boxes found in it and the chosen eye.

    Attributes
    ----------
    face : (4,) int ``[x, y, w, h]`` or None
    eye_boxes : (M, 4) int
    eye : (2,) float ``(u, v)`` pixels, or None
    eye_source : str
        ``"landmark"`` (MTCNN's eye landmark refined to the iris), ``"cascade"`` (refined Haar
        eye), ``"mirrored"`` (other eye found, this one mirrored about the face axis) or
        ``"geometry"`` (face proportions only), or ``"none"``.
    score : float
        The face detector's probability (MTCNN's O-Net; 1.0 for the Haar cascade).
    landmarks : (5, 2) float or None
        MTCNN's landmarks (image-left eye, image-right eye, nose, mouth corners), pixels.
    """

    face: NDArray[np.int64] | None
    eye_boxes: NDArray[np.int64] = field(default_factory=lambda: np.zeros((0, 4), np.int64))
    eye: NDArray[np.float64] | None = None
    eye_source: str = "none"
    score: float = 1.0
    landmarks: NDArray[np.float64] | None = None


def _face_and_eye_rotated(
    rgb: NDArray[np.uint8], gray: NDArray[np.uint8], angle_deg: float, which: str,
    min_face_px: int, max_face_px: int | None, refine: bool,
) -> FaceEyes | None:
    """Face and eye search in skin-blob windows rotated by ``angle_deg`` (tilted heads)."""
    H, W = gray.shape
    for x, y, w, h, r in face_candidates(rgb, max_face_px=max_face_px or 10 ** 6):
        cx, cy = x + w / 2.0, y + h / 2.0
        M = cv2.getRotationMatrix2D((cx, cy), angle_deg, 1.0)
        # the rotated window, in its own coordinates (translation to the window's corner)
        M[:, 2] -= (x, y)
        win = cv2.warpAffine(gray, M, (int(w), int(h)), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
        faces = detect_faces(win, min_face_px=max(min_face_px, int(1.2 * r)), max_face_px=max_face_px,
                             guided=False, min_neighbors=4, full_scale_factor=1.05)
        if len(faces) == 0:
            continue
        f = faces[0]
        Minv = cv2.invertAffineTransform(M)

        def back(p: NDArray[np.float64]) -> NDArray[np.float64]:
            return Minv[:, :2] @ p + Minv[:, 2]

        eyes = detect_eyes(win, f)
        cents = np.array([refine_eye_center(win, b) if refine else b[:2] + (b[2:] - 1) / 2.0 for b in eyes],
                         float).reshape(-1, 2)
        eye_w = choose_eye(cents, f, which)  # in the upright window
        fc = back(np.array([f[0] + (f[2] - 1) / 2.0, f[1] + (f[3] - 1) / 2.0]))
        face = np.array([round(fc[0] - (f[2] - 1) / 2.0), round(fc[1] - (f[3] - 1) / 2.0), f[2], f[3]], np.int64)
        boxes = np.array([np.r_[np.round(back(c) - (b[2:] - 1) / 2.0), b[2:]] for c, b in zip(cents, eyes)],
                         np.int64).reshape(-1, 4)
        if eye_w is None:
            guess = _eye_from_geometry(f, which)
            eye = back(guess)
            return FaceEyes(face, boxes, eye, "geometry")
        return FaceEyes(face, boxes, back(eye_w), "cascade-rotated")
    return None


def _face_and_eye_haar(
    image: ArrayLike,
    which: Literal["right", "left"] = "right",
    scale: float = 1.0,
    min_face_px: int = 34,
    max_face_px: int | None = 140,
    refine: bool = True,
    fallback: bool = True,
    rotations_deg: tuple[float, ...] = (20.0, -20.0),
    small_face_px: int | None = 24,
    scale_factor: float = 1.1,
) -> FaceEyes:
    """The report's baseline: Haar face, Haar eyes in it (see :func:`detect_face_and_eye`)."""
    rgb = as_rgb(image)
    gray = _gray(rgb)
    faces = detect_faces(rgb, scale=scale, min_face_px=min_face_px, max_face_px=max_face_px,
                         scale_factor=scale_factor, gray=gray)
    if len(faces) == 0 and small_face_px is not None and small_face_px < min_face_px:
        # a far person: the skin-guided windows again, down to small_face_px (a whole-image
        # search at that size would cost several times more)
        faces = detect_faces(rgb, scale=scale, min_face_px=small_face_px, max_face_px=min_face_px + 8,
                             guided_only=True, gray=gray)
    if len(faces) == 0:
        for ang in rotations_deg:
            got = _face_and_eye_rotated(rgb, gray, ang, which, min_face_px, max_face_px, refine)
            if got is not None:
                return got
        return FaceEyes(None)
    face = faces[0]
    eyes = detect_eyes(gray, face)
    centres = np.array([refine_eye_center(gray, b) if refine else
                        np.array([b[0] + (b[2] - 1) / 2.0, b[1] + (b[3] - 1) / 2.0]) for b in eyes],
                       float).reshape(-1, 2)
    eye = choose_eye(centres, face, which)
    source = "cascade" if eye is not None else "none"
    if eye is None and fallback:
        fx = face[0] + (face[2] - 1) / 2.0
        other = choose_eye(centres, face, "left" if which == "right" else "right")
        if other is not None:
            guess = np.array([2.0 * fx - other[0], other[1]])
            source = "mirrored"
        else:
            guess = _eye_from_geometry(face, which)
            source = "geometry"
        if refine:
            s = 0.22 * face[2]
            box = np.array([guess[0] - s, guess[1] - 0.8 * s, 2 * s, 1.6 * s]).round().astype(int)
            eye = refine_eye_center(gray, box)
        else:
            eye = guess
    return FaceEyes(face, eyes, eye, source)


def _search_windows(rgb: NDArray[np.uint8], min_face_px: float, max_face_px: float,
                    prior: ArrayLike | None, max_windows: int = 6) -> list[tuple[NDArray[np.float64], float, float]]:
    """Where MTCNN looks first, in order: around the previous frame's face (twice its size,
    faces 0.7-1.4 times it) and the ``max_windows`` topmost skin-coloured blobs of
    :func:`face_candidates` (faces 1.2 to 3.2 times the blob's radius). Each is
    ``(roi [x, y, w, h], smallest, largest face)``."""
    out: list[tuple[NDArray[np.float64], float, float]] = []
    if prior is not None:
        from .faces import as_box

        x, y, w, h = (float(v) for v in as_box(prior, "prior"))
        s = max(w, h)
        lo, hi = max(min_face_px, 0.7 * s), min(max_face_px, 1.4 * s)
        if lo <= hi:
            out.append((np.array([x + w / 2 - s, y + h / 2 - s, 2 * s, 2 * s]), lo, hi))
    for x, y, w, h, r in face_candidates(rgb, max_candidates=max_windows, max_face_px=int(max_face_px)):
        lo, hi = max(min_face_px, 1.2 * r), min(max_face_px, 3.2 * r)
        if lo <= hi:
            out.append((np.array([x, y, w, h], float), lo, hi))
    return out


def detect_face_and_eye(
    image: ArrayLike,
    which: Literal["right", "left"] = "right",
    detector: Literal["mtcnn", "haar"] = "mtcnn",
    min_face_px: int = 25,
    max_face_px: int = 250,
    prior: ArrayLike | None = None,
    windows: bool = True,
    accept_score: float = 0.85,
    max_windows: int = 6,
    window_candidates: int = 6,
    image_candidates: tuple[int, int] = (24, 4),
    coarse_face_px: float = 40.0,
    refine: bool = True,
    **haar_kwargs: Any,
) -> FaceEyes:
    """The pointing person's face and the centre of the eye the line of sight starts from.

    With ``detector="mtcnn"`` (the default) the face is MTCNN's (:mod:`pointloc.faces`) and the
    eye is its eye landmark, refined to the iris (:func:`refine_eye_center`, kept when it moves
    the landmark by less than a tenth of the face). For speed MTCNN looks first where a face is
    likely (:func:`_search_windows`: the previous frame's face, skin-coloured blobs); a face
    found there with a probability of ``accept_score`` or more is taken, otherwise the whole
    image is searched, so neither a skin rule nor the windows decide whether a face exists.
    The face box returned is square, of a Haar frontal-face box's proportions
    (:data:`HAAR_FACE_SCALE` times MTCNN's box width).

    ``detector="haar"`` is the report's method, the baseline notebook 02 compares with: the
    frontal-face Haar cascade in skin windows, the eye cascade in the face's upper part
    (parameters in ``haar_kwargs``: ``scale``, ``min_face_px`` (34), ``max_face_px`` (140),
    ``fallback``, ``rotations_deg``, ``small_face_px``, ``scale_factor``).

    Parameters
    ----------
    image : (H, W, 3) uint8 RGB
    which : {"right", "left"}
        The subject's eye the line of sight starts from (the subject's right eye is on the
        image's left).
    detector : {"mtcnn", "haar"}
    min_face_px, max_face_px : int
        Face sizes searched (MTCNN box side, pixels: 25 px is a person about 4 m from a 640x480
        webcam).
    prior : (4,) ``[x, y, w, h]``, optional
        The face in the previous frame of a sequence (searched first).
    windows : bool
        Search the prior and the skin windows before the whole image.
    accept_score : float
        MTCNN probability that ends the search at a window.
    max_windows : int
        Skin-coloured blobs searched before the whole image (a miss costs about 1 ms).
    window_candidates : int
        P-Net's most probable candidates R-Net sees in a window (O-Net sees R-Net's best one
        there).
    image_candidates : (int, int)
        P-Net's candidates R-Net sees and R-Net's O-Net sees in the whole image (the 14
        real photos: every face found with (16, 2) as with (64, 8)).
    coarse_face_px : float
        The whole image is searched for faces of this size or more first, then for smaller
        ones when none is found (pixels).
    refine : bool
        Refine the eye to the iris.

    Returns
    -------
    FaceEyes
    """
    if which not in ("right", "left"):
        raise InputError(f"which must be 'right' or 'left', got {which!r}")
    if detector == "haar":
        return _face_and_eye_haar(image, which=which, refine=refine, **haar_kwargs)
    if detector != "mtcnn":
        raise InputError(f"detector must be 'mtcnn' or 'haar', got {detector!r}")
    if haar_kwargs:
        raise InputError(f"unknown arguments for the MTCNN detector: {sorted(haar_kwargs)}")
    from .faces import mtcnn

    rgb = as_rgb(image)
    net = mtcnn()
    best = None
    for roi, lo, hi in (_search_windows(rgb, min_face_px, max_face_px, prior, max_windows) if windows else []):
        found = net.detect(rgb, lo, hi, roi=roi, max_refined=1, max_candidates=window_candidates)
        if found and (best is None or found[0].score > best.score):
            best = found[0]
        if best is not None and best.score >= accept_score:
            break
    # the whole image: near faces first (the coarse pyramid levels cost a third of the fine
    # ones), far faces only when no near face is found
    split = float(np.clip(coarse_face_px, min_face_px, max_face_px))
    for lo, hi in ((split, max_face_px), (min_face_px, split)):
        if best is not None and best.score >= accept_score:
            break
        found = (net.detect(rgb, lo, hi, max_candidates=image_candidates[0], max_refined=image_candidates[1])
                 if lo < hi or lo == min_face_px else [])
        if found and (best is None or found[0].score > best.score):
            best = found[0]
    if best is None:
        return FaceEyes(None)
    x, y, w, h = best.box
    # the Haar frontal-face box's proportions (the studio's 30 trials: 1.15 times MTCNN's box
    # width, centred 4 % of it lower than the square about MTCNN's box), which the hand search
    # and the skin model are measured in
    side = HAAR_FACE_SCALE * w
    cx, cy = x + 0.5 * w, y + 0.25 * (h - w) + 0.54 * w
    face = np.round([cx - 0.5 * side, cy - 0.5 * side, side, side]).astype(np.int64)
    lm = best.landmarks
    eye = lm[0 if which == "right" else 1].copy()
    s = 0.22 * w
    boxes = np.array([[e[0] - s, e[1] - 0.8 * s, 2 * s, 1.6 * s] for e in lm[:2]]).round().astype(np.int64)
    if refine:
        r = refine_eye_center(rgb, boxes[0 if which == "right" else 1])
        if float(np.hypot(*(r - eye))) < 0.1 * w:
            eye = r
    return FaceEyes(face, boxes, eye, "landmark", best.score, lm)


# --------------------------------------------------------------------------------------------
# Skin
# --------------------------------------------------------------------------------------------
def skin_mask_report(
    image: ArrayLike,
    cr_range: tuple[float, float] | str = "narrow",
    hue_range: tuple[float, float] = REPORT_HUE_RANGE,
) -> NDArray[np.bool_]:
    """The report's fixed-threshold skin mask: YCbCr Cr in range and HSV hue in range.

    Parameters
    ----------
    image : (H, W, 3) uint8 RGB
    cr_range : (lo, hi) or {"narrow", "wide"}
        Cr bounds on the 0..255 scale; the report used [140, 165] ("narrow") or [140, 195]
        ("wide").
    hue_range : (lo, hi)
        HSV hue bounds on the 0..1 scale (report: [0.01, 0.1]).

    Returns
    -------
    (H, W) bool
    """
    rgb = as_rgb(image)
    lo, hi = REPORT_CR_RANGES[cr_range] if isinstance(cr_range, str) else cr_range
    ycc = cv2.cvtColor(rgb, cv2.COLOR_RGB2YCrCb)
    cr = ycc[:, :, 1]
    hsv = cv2.cvtColor(rgb, cv2.COLOR_RGB2HSV_FULL)  # hue 0..255 for 0..1 turn
    hue = hsv[:, :, 0].astype(np.float32) / 256.0
    return (cr >= lo) & (cr <= hi) & (hue >= hue_range[0]) & (hue <= hue_range[1])


def _chromaticity(rgb: NDArray[np.uint8]) -> tuple[NDArray[np.float32], NDArray[np.float32], NDArray[np.float32]]:
    """Normalised chromaticity planes r and g (H, W) in 0..1 and the intensity R + G + B (H, W).

    The planes are computed one by one (a reduction over the colour axis is four times slower
    on a whole frame); the sum of three integers is exact in float32, so the values equal those
    of an (H, W, 2) computation bit for bit.
    """
    f = rgb.astype(np.float32)
    s = f[:, :, 0] + f[:, :, 1]
    s += f[:, :, 2]
    den = np.maximum(s, 1.0)
    return f[:, :, 0] / den, f[:, :, 1] / den, s


@dataclass(frozen=True)
class SkinModel:
    """Gaussian skin-colour model in normalised (r, g) chromaticity, learnt from the face.

    Chromaticity ``r = R / (R + G + B)``, ``g = G / (R + G + B)`` does not change when the light
    gets brighter or dimmer (a gain on all three channels), unlike YCbCr's Cr and Cb, so a hand in
    the shade of the arm keeps the face's colour.

    Attributes
    ----------
    mean : (2,) float, (r, g) in 0..1
    cov : (2, 2) float
    threshold : float
        Largest Mahalanobis distance accepted as skin.
    min_intensity, max_intensity : float
        Range of R + G + B (0..765) accepted: chroma is noise in deep shadow, and a bright
        beige wall has the chromaticity of skin but not its brightness (the bounds are set
        from the face, loosely enough for a hand in light or shade).
    """

    mean: NDArray[np.float64]
    cov: NDArray[np.float64]
    threshold: float = 2.5
    min_intensity: float = 60.0
    max_intensity: float = 765.0

    def mahalanobis(self, image: ArrayLike) -> NDArray[np.float32]:
        """Mahalanobis distance (H, W) of every pixel's chromaticity to the model."""
        r, g, s = _chromaticity(as_rgb(image))
        mean = self.mean.astype(np.float32)
        d0, d1 = r - mean[0], g - mean[1]
        ci = np.linalg.inv(self.cov).astype(np.float32)
        m2 = ci[0, 0] * d0 ** 2 + 2 * ci[0, 1] * d0 * d1 + ci[1, 1] * d1 ** 2
        out = np.sqrt(np.maximum(m2, 0))
        out[(s < self.min_intensity) | (s > self.max_intensity)] = np.inf
        return out


def fit_skin_model(
    image: ArrayLike,
    face_box: ArrayLike,
    threshold: float = 2.5,
    min_sigma: float = 0.008,
    intensity_range: tuple[float, float] = (0.45, 1.85),
) -> SkinModel:
    """Learn a :class:`SkinModel` from the central part of the detected face.

    The central ellipse of the face box (cheeks, nose, forehead) is sampled; pixels that are
    very dark or very bright (eyes, hair, highlights) and pixels far from the robust chroma
    median (lips, eyebrows) are dropped before the mean and covariance are estimated.

    Parameters
    ----------
    image : (H, W, 3) uint8 RGB
    face_box : (4,) ``[x, y, w, h]``
    threshold : float
        Mahalanobis distance accepted as skin.
    min_sigma : float
        Standard-deviation floor on each chromaticity axis, so a very uniform face still
        accepts the hand's slightly different shading.
    intensity_range : (lo, hi)
        Accepted R + G + B as multiples of the face's median.

    Returns
    -------
    SkinModel
    """
    rgb = as_rgb(image)
    x, y, w, h = [int(v) for v in np.asarray(face_box).reshape(4)]
    H, W = rgb.shape[:2]
    x0, x1 = max(0, x + w // 5), min(W, x + w - w // 5)
    y0, y1 = max(0, y + h // 5), min(H, y + h - h // 8)
    if x1 - x0 < 3 or y1 - y0 < 3:
        raise InputError(f"face_box {[x, y, w, h]} is too small or outside the image")
    r, g, s = _chromaticity(rgb[y0:y1, x0:x1])
    rg = np.stack([r, g], axis=-1)
    yy, xx = np.mgrid[0:rg.shape[0], 0:rg.shape[1]]
    ell = (((xx - (rg.shape[1] - 1) / 2) / (rg.shape[1] / 2)) ** 2
           + ((yy - (rg.shape[0] - 1) / 2) / (rg.shape[0] / 2)) ** 2) <= 1.0
    sel = ell & (s > np.percentile(s[ell], 15)) & (s < np.percentile(s[ell], 97))
    c = rg[sel].astype(np.float64)
    if len(c) < 10:
        c = rg.reshape(-1, 2).astype(np.float64)
    med = np.median(c, axis=0)
    mad = np.median(np.abs(c - med), axis=0) * 1.4826 + 1e-3
    c = c[np.all(np.abs(c - med) <= 3.0 * mad, axis=1)]
    mean = c.mean(axis=0)
    cov = np.cov(c.T) if len(c) > 2 else np.zeros((2, 2))
    cov = cov + np.eye(2) * min_sigma ** 2
    med_s = float(np.median(s[sel])) if sel.any() else float(np.median(s))
    return SkinModel(mean, cov, float(threshold), float(max(45.0, intensity_range[0] * med_s)),
                     float(min(765.0, intensity_range[1] * med_s)))


def skin_mask_adaptive(image: ArrayLike, model: SkinModel) -> NDArray[np.bool_]:
    """Skin mask (H, W) bool from a :class:`SkinModel` (Mahalanobis distance <= threshold)."""
    return model.mahalanobis(image) <= model.threshold


def boundary_check(
    mask: ArrayLike,
    min_area_px: int = 30,
    border_px: int = 1,
    image: ArrayLike | None = None,
    max_ring_similarity: float = 0.75,
    offset: tuple[int, int] = (0, 0),
    image_shape: tuple[int, int] | None = None,
) -> NDArray[np.bool_]:
    """The report's boundary check: drop skin-coloured blobs that belong to the background.

    A blob is dropped when it touches the image border (the background continues beyond the
    frame), when it is smaller than ``min_area_px``, or - given the image - when the ring just
    outside it is skin-coloured too on more than ``max_ring_similarity`` of its length under
    the same fixed thresholds (a skin-tone wall or floor region with no boundary of its own, the
    report's Figure 5).

    Parameters
    ----------
    mask : (H, W) bool
    min_area_px : int
    border_px : int
        Width of the image border a blob must not touch.
    image : (H, W, 3) uint8 RGB, optional
    max_ring_similarity : float
    offset, image_shape : (x0, y0) and (H, W), optional
        When ``mask`` is a window of a larger image: the window's top-left corner and the
        image's size (only the image's own border counts).

    Returns
    -------
    (H, W) bool, the mask without the dropped blobs.
    """
    m = np.asarray(mask, bool)
    n, lab, stats, _ = cv2.connectedComponentsWithStats(m.astype(np.uint8), connectivity=8)
    H, W = m.shape
    ox, oy = offset
    IH, IW = (H, W) if image_shape is None else image_shape
    keep = np.zeros(n, bool)
    wide = skin_mask_report(image, "wide", (0.0, 0.14)) if image is not None else None
    for i in range(1, n):
        x, y, w, h, area = stats[i]
        if area < min_area_px:
            continue
        if (x + ox < border_px or y + oy < border_px or x + ox + w > IW - border_px
                or y + oy + h > IH - border_px):
            continue
        if wide is not None:
            x0, y0, x1, y1 = max(0, x - 3), max(0, y - 3), min(W, x + w + 3), min(H, y + h + 3)
            blob = (lab[y0:y1, x0:x1] == i).astype(np.uint8)
            ring = cv2.dilate(blob, np.ones((5, 5), np.uint8)).astype(bool) & ~blob.astype(bool)
            if ring.any() and float(wide[y0:y1, x0:x1][ring].mean()) > max_ring_similarity:
                continue
        keep[i] = True
    return keep[lab]


# --------------------------------------------------------------------------------------------
# Hand and fingertip
# --------------------------------------------------------------------------------------------
@dataclass
class Hand:
    """A skin blob taken as the pointing hand.

    Attributes
    ----------
    mask : (H, W) bool
        The blob.
    centroid : (2,) float (u, v)
    area_px : int
    side : str
        ``"left"`` or ``"right"`` of the face in the image, or ``"straight"`` when the hand is
        in front of the face column.
    box : (4,) int ``[x, y, w, h]``
    """

    mask: NDArray[np.bool_]
    centroid: NDArray[np.float64]
    area_px: int
    side: str
    box: NDArray[np.int64]


def find_hand(
    skin: ArrayLike,
    face_box: ArrayLike,
    radius_faces: float = 6.5,
    below_faces: float = -0.3,
    min_area_frac: float = 0.1,
    max_area_frac: float = 5.0,
    eye: ArrayLike | None = None,
) -> Hand | None:
    """The pointing hand: a skin blob below the face and within a radius of it, either side.

    Candidates are skin blobs outside the (slightly enlarged) face box whose centroid is lower
    than ``below_faces`` face heights under the face centre (negative lets a raised hand be a
    little above it) and within ``radius_faces`` face widths of the face centre, with an area of
    at least ``min_area_frac`` of the face area. The pointing hand is the candidate farthest from
    the body's vertical axis relative to its drop below the face: an extended arm holds the hand
    out to the side and up, a resting hand hangs below.

    Parameters
    ----------
    skin : (H, W) bool
        Skin mask (after :func:`boundary_check`).
    face_box : (4,) ``[x, y, w, h]``
    radius_faces, below_faces, min_area_frac, max_area_frac : float
        Search radius and height (face sizes), smallest and largest blob (face areas).
    eye : (2,), optional
        The line-of-sight eye; used to say whether the hand points straight (in the face column).

    Returns
    -------
    Hand or None
    """
    m = np.asarray(skin, bool).copy()
    x, y, w, h = [int(v) for v in np.asarray(face_box).reshape(4)]
    H, W = m.shape
    # blank out the face (slightly enlarged)
    m[max(0, y - h // 6):min(H, y + h + h // 10), max(0, x - w // 10):min(W, x + w + w // 10)] = False
    n, lab, stats, cents = cv2.connectedComponentsWithStats(m.astype(np.uint8), connectivity=8)
    fcx, fcy = x + w / 2.0, y + h / 2.0
    best, best_score = -1, -np.inf
    for i in range(1, n):
        area = stats[i, 4]
        if area < min_area_frac * w * h or area > max_area_frac * w * h:
            continue  # too small, or a skin-coloured piece of the background
        cu, cv = cents[i]
        du, dv = cu - fcx, cv - fcy
        if dv < below_faces * h or np.hypot(du, dv) > radius_faces * w:
            continue
        bx, by, bw, bh = stats[i, :4]
        # the neck: a narrow blob hanging from the chin in the face's column
        if abs(du) < 0.35 * w and bw < 0.75 * w and by <= y + 1.25 * h and by + bh <= y + 2.4 * h:
            continue
        # extended, raised hands win over hands hanging at the side
        score = abs(du) / w - 0.6 * max(dv, 0.0) / h + 0.5 * np.sqrt(area / (w * h))
        if score > best_score:
            best, best_score = i, score
    if best < 0:
        return None
    bx, by, bw, bh = [int(v) for v in stats[best, :4]]
    cu, cv = cents[best]
    ref = float(eye[0]) if eye is not None else fcx
    side = "straight" if abs(cu - ref) < 0.35 * w else ("left" if cu < ref else "right")
    return Hand(lab == best, np.array([cu, cv], float), int(stats[best, 4]), side,
                np.array([bx, by, bw, bh], np.int64))


def fingertip_boundary(hand_mask: ArrayLike, direction: Literal["left", "right", "straight"]) -> NDArray[np.float64]:
    """The report's fingertip: the extreme boundary point of the hand in the pointing direction.

    Left: the leftmost hand pixel; right: the rightmost; straight (pointing at the camera,
    hand in front of the body): the topmost. Ties are averaged.

    Parameters
    ----------
    hand_mask : (H, W) bool
    direction : {"left", "right", "straight"}

    Returns
    -------
    (2,) float64 ``(u, v)``
    """
    vs, us = mask_pixels(hand_mask)
    if len(us) == 0:
        raise InputError("hand_mask is empty")
    if direction == "left":
        sel = us == us.min()
    elif direction == "right":
        sel = us == us.max()
    elif direction == "straight":
        sel = vs == vs.min()
    else:
        raise InputError(f"direction must be 'left', 'right' or 'straight', got {direction!r}")
    return np.array([us[sel].mean(), vs[sel].mean()], float)


def fingertip_axis(
    hand_mask: ArrayLike,
    toward: ArrayLike | None = None,
    origin: ArrayLike | None = None,
    band_frac: float = 0.12,
    image: ArrayLike | None = None,
    sleeve_rgb: ArrayLike | None = None,
    cues: bool = True,
) -> NDArray[np.float64]:
    """Fingertip as the extreme point of the hand blob along its pointing axis, refined.

    The axis is the blob's principal axis (PCA of its pixels); for a compact, roundish blob it
    is the direction from ``origin`` (the eye, or the body) to the blob centroid. An elongated
    blob (forearm and hand) is oriented toward its tapering end (the finger; the elbow end is
    cut square by the sleeve) when the two ends differ clearly in width, otherwise to agree with
    ``toward`` (a direction away from the body) or away from ``origin``. The fingertip is the contour
    point farthest along that axis, refined as the mean of the contour points within 1.5 px of
    that extreme and within a lateral band of the axis (the finger, not a knuckle corner).

    Parameters
    ----------
    hand_mask : (H, W) bool
    toward : (2,) direction (du, dv), optional
        Pointing sense; default: away from ``origin``.
    origin : (2,) ``(u, v)``, optional
        The eye (or face centre); the ray origin the finger points away from.
    band_frac : float
        Half-width of the lateral band, as a fraction of the blob's length along the axis.
    image : (H, W, 3) uint8 RGB, optional
    sleeve_rgb : (3,), optional
        Colour of the clothes (0..255). With ``image``, an elongated blob's end that runs into
        a sleeve of this colour is the elbow; the other end is the finger's (the strongest cue:
        it decides before the taper and the orientation).
    cues : bool
        Use the taper and sleeve cues; False: orient by ``toward`` / ``origin`` only.

    Returns
    -------
    (2,) float64 ``(u, v)``
    """
    m = np.asarray(hand_mask, bool)
    vs, us = mask_pixels(m)
    if len(us) == 0:
        raise InputError("hand_mask is empty")
    pts = np.stack([us, vs], axis=1).astype(np.float64)
    c = pts.mean(axis=0)
    cov = np.cov((pts - c).T) if len(pts) > 2 else np.eye(2)
    evals, evecs = np.linalg.eigh(cov)
    axis = evecs[:, 1]
    elong = float(np.sqrt(max(evals[1], 1e-9) / max(evals[0], 1e-9)))
    ref = None
    if origin is not None:
        ref = c - np.asarray(origin, float).reshape(2)
        nr = np.linalg.norm(ref)
        ref = ref / nr if nr > 1e-9 else None
    if toward is not None:
        t = np.asarray(toward, float).reshape(2)
        ref = t / max(np.linalg.norm(t), 1e-12)
    if elong >= 1.6 and cues:
        # an elongated blob is a forearm and hand: the finger end tapers, the elbow end is cut
        # square by the sleeve, so the end with the narrower tip is the fingertip's
        s_all = (pts - c) @ axis
        lat_all = (pts - c) @ np.array([-axis[1], axis[0]])
        span = float(s_all.max() - s_all.min()) + 1.0
        k = 0.12 * span
        w_pos = np.ptp(lat_all[s_all >= s_all.max() - k]) + 1.0
        w_neg = np.ptp(lat_all[s_all <= s_all.min() + k]) + 1.0
        taper = float(np.log(w_neg / w_pos))  # > 0: the + end is narrower
    else:
        taper = 0.0
    sleeve = 0.0
    if elong >= 1.6 and cues and image is not None and sleeve_rgb is not None:
        img = np.asarray(image)
        Hh, Ww = img.shape[:2]
        s_all = (pts - c) @ axis
        span = float(s_all.max() - s_all.min()) + 1.0
        rad = max(3.0, 0.12 * span)
        dists = []
        for sign in (1.0, -1.0):
            end = c + sign * axis * (sign * s_all).max()
            q = end + sign * axis * (rad + 2.0)
            x0, x1 = int(max(0, q[0] - rad)), int(min(Ww, q[0] + rad + 1))
            y0, y1 = int(max(0, q[1] - rad)), int(min(Hh, q[1] + rad + 1))
            if x1 <= x0 or y1 <= y0:
                dists.append(np.inf)
                continue
            patch = img[y0:y1, x0:x1].reshape(-1, 3).astype(float)
            outside = ~m[y0:y1, x0:x1].reshape(-1)
            if outside.sum() < 3:
                dists.append(np.inf)
                continue
            dists.append(float(np.median(np.linalg.norm(patch[outside] - np.asarray(sleeve_rgb, float), axis=1))))
        if np.isfinite(dists).all() and min(dists) < 40.0 and max(dists) > 2.0 * min(dists):
            sleeve = 1.0 if dists[1] < dists[0] else -1.0  # +: the - end runs into the sleeve
    if sleeve != 0.0:
        axis = axis if sleeve > 0 else -axis
    elif ref is not None:
        if elong < 1.6:
            axis = ref  # roundish blob: PCA is unreliable, the eye-to-hand direction is not
        elif abs(taper) > 0.4:
            axis = axis if taper > 0 else -axis
        elif float(axis @ ref) < 0:
            axis = -axis
    elif abs(taper) > 0.4 and taper < 0:
        axis = -axis
    # contour points of the blob (the largest outer contour)
    x0, y0 = int(us.min()), int(vs.min())
    sub = m[y0:int(vs.max()) + 1, x0:int(us.max()) + 1].astype(np.uint8)
    contours, _ = cv2.findContours(np.pad(sub, 1), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    cnt = max(contours, key=len).reshape(-1, 2).astype(np.float64) + np.array([x0 - 1, y0 - 1])
    s = (cnt - c) @ axis
    lat = (cnt - c) @ np.array([-axis[1], axis[0]])
    length = float(s.max() - s.min()) + 1.0
    band = np.abs(lat - lat[np.argmax(s)]) <= max(2.0, band_frac * length)
    near = band & (s >= s.max() - 1.5)
    tip = cnt[near].mean(axis=0)
    # contour pixels are on the blob; the fingertip truth is on the silhouette edge
    return tip + 0.5 * axis


def end_taper(hand_mask: ArrayLike) -> float:
    """How clearly one end of a hand blob tapers (the finger): ``|log(w_a / w_b)|`` of the blob's
    widths over the last 12 % of its length at each end of the principal axis (0: no cue; the
    fingertip methods trust the taper above 0.4)."""
    m = np.asarray(hand_mask, bool)
    vs, us = mask_pixels(m)
    if len(us) < 3:
        return 0.0
    pts = np.stack([us, vs], axis=1).astype(np.float64)
    c = pts.mean(axis=0)
    axis = np.linalg.eigh(np.cov((pts - c).T))[1][:, 1]
    s_all = (pts - c) @ axis
    lat = (pts - c) @ np.array([-axis[1], axis[0]])
    k = 0.12 * (float(np.ptp(s_all)) + 1.0)
    w_pos = np.ptp(lat[s_all >= s_all.max() - k]) + 1.0
    w_neg = np.ptp(lat[s_all <= s_all.min() + k]) + 1.0
    return float(abs(np.log(w_neg / w_pos)))


def fingertip_ends(hand_mask: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Both ends of a hand blob along its principal axis, refined like :func:`fingertip_axis`.

    Returns
    -------
    end_plus, end_minus : (2,) ``(u, v)`` the refined extreme points along ``+axis`` and ``-axis``
    axis : (2,) the unit principal axis
    """
    m = np.asarray(hand_mask, bool)
    vs, us = mask_pixels(m)
    if len(us) < 3:
        raise InputError("hand_mask has fewer than 3 pixels")
    pts = np.stack([us, vs], axis=1).astype(np.float64)
    c = pts.mean(axis=0)
    axis = np.linalg.eigh(np.cov((pts - c).T))[1][:, 1]
    return (fingertip_axis(m, toward=axis, cues=False), fingertip_axis(m, toward=-axis, cues=False), axis)


_RIGHT_SKIN_CACHE: list[Any] = []


def _right_skin_components(
    rgb: NDArray[np.uint8], roi: tuple[int, int, int, int], model: SkinModel | None, face_w: int,
    threshold_scale: float = 1.0,
) -> tuple[int, NDArray[np.int32], NDArray[np.int32], NDArray[np.float64]]:
    """:func:`skin_in_roi` and :func:`_roi_components` of a region of the right image (with
    the model's threshold times ``threshold_scale``), the last two results kept: within one
    :func:`pointloc.pipeline.locate` the right hand is segmented for several fingertip
    candidates on the same row. The cache holds the image and the model themselves (compared
    by identity, so an entry can never be taken for another image)."""
    key = (roi, int(face_w), float(threshold_scale))
    for im, mdl, k, val in _RIGHT_SKIN_CACHE:
        if im is rgb and mdl is model and k == key:
            return val
    m_used = model if model is None or threshold_scale == 1.0 else replace(model, threshold=threshold_scale * model.threshold)
    mask = skin_in_roi(rgb, roi, m_used, face_w)
    val = _roi_components(mask, roi)
    _RIGHT_SKIN_CACHE[:] = [(rgb, model, key, val)] + _RIGHT_SKIN_CACHE[:1]
    return val


def _right_hand_blob(
    right_rect: ArrayLike,
    model: SkinModel | None,
    tip_left: ArrayLike,
    disparity_range: tuple[float, float],
    face_w: int,
    hand_area_px: int,
    guess_disparity: float | None,
    row_must_cross: bool,
    tight_skin: float = 0.7,
) -> tuple[NDArray[np.bool_], float] | None:
    """The right-image skin blob most like the left hand, and the left fingertip's row.

    The search region spans the rows around the left fingertip and the columns its disparity
    range allows; blobs of 0.25 to 4 times the left hand's area qualify, the one of most
    similar area (nearest ``guess_disparity`` when given) wins. ``row_must_cross`` demands
    that the fingertip's row crosses the blob (else a band of half a blob above to 1.5 blobs
    below will do). When no blob qualifies, the search is repeated once with the skin model's
    threshold times ``tight_skin`` (a wall skin-coloured in this view, merged with the hand).
    """
    rgb = as_rgb(right_rect, "right")
    H, W = rgb.shape[:2]
    u, v = [float(x) for x in np.asarray(tip_left, float).reshape(2)]
    r = int(1.5 * face_w)
    x0, x1 = int(max(0, u - disparity_range[1] - r)), int(min(W, u - disparity_range[0] + r))
    y0, y1 = int(max(0, v - r)), int(min(H, v + r))
    if x1 - x0 < 4 or y1 - y0 < 4:
        return None
    scales = [1.0] if model is None or tight_skin >= 1.0 else [1.0, float(tight_skin)]
    best = -1
    for scale in scales:
        # a wall that is skin-coloured in this view merges with the hand, and the boundary
        # check drops them together: then the model's tighter core (as in the left image,
        # :func:`detect_hand_and_fingertip`'s ``tight_skin``)
        n, lab, stats, cents = _right_skin_components(rgb, (x0, y0, x1, y1), model, face_w, scale)
        best, best_cost = -1, np.inf
        for i in range(1, n):
            a = stats[i, 4]
            if a < 0.25 * hand_area_px or a > 4.0 * hand_area_px:
                continue
            by, bh = stats[i, 1], stats[i, 3]
            inside = (by - 2 <= v <= by + bh + 2) if row_must_cross else (by - 0.5 * bh <= v <= by + 1.5 * bh)
            if not inside:
                continue
            cost = abs(np.log(a / hand_area_px))
            if guess_disparity is not None and np.isfinite(guess_disparity):
                cost += abs((u - guess_disparity) - cents[i][0]) / face_w
            if cost < best_cost:
                best, best_cost = i, cost
        if best >= 0:
            break
    if best < 0:
        return None
    return _roi_label_mask((H, W), lab, (x0, y0, x1, y1), best), v


def hand_blob_in_rectified_right(
    right_rect: ArrayLike,
    model: SkinModel | None,
    tip_left: ArrayLike,
    disparity_range: tuple[float, float],
    face_w: int,
    hand_area_px: int,
    guess_disparity: float | None = None,
) -> NDArray[np.bool_] | None:
    """The hand's skin blob in the right image of a rectified pair (see
    :func:`fingertip_in_rectified_right`; without its retry with the skin model's tight core,
    which made `pointing-sweep` trial 17's hull tip 53 px off), or None."""
    found = _right_hand_blob(right_rect, model, tip_left, disparity_range, face_w, hand_area_px,
                             guess_disparity, row_must_cross=False, tight_skin=1.0)
    return None if found is None else found[0]


def find_fingertip(
    hand: Hand,
    eye: ArrayLike | None = None,
    method: Literal["axis", "boundary"] = "axis",
    face_box: ArrayLike | None = None,
    image: ArrayLike | None = None,
) -> NDArray[np.float64]:
    """Fingertip of a :class:`Hand` with the chosen method.

    Parameters
    ----------
    hand : Hand
    eye : (2,), optional
        Line-of-sight eye (the axis method orients the finger away from it).
    method : {"axis", "boundary"}
        ``"axis"`` (default, :func:`fingertip_axis`) or the report's ``"boundary"``
        (:func:`fingertip_boundary` in the direction ``hand.side``).
    face_box : (4,), optional
        Used as the origin when no eye is given, and to sample the clothes' colour.
    image : (H, W, 3) uint8 RGB, optional
        With ``face_box``: the end of the forearm that runs into a sleeve of the clothes'
        colour is the elbow (:func:`clothes_color`).

    Returns
    -------
    (2,) float64 ``(u, v)``
    """
    if method == "boundary":
        return fingertip_boundary(hand.mask, hand.side)  # type: ignore[arg-type]
    if method != "axis":
        raise InputError(f"method must be 'axis' or 'boundary', got {method!r}")
    origin = eye
    sleeve = None
    if face_box is not None:
        x, y, w, h = [float(v) for v in np.asarray(face_box).reshape(4)]
        if origin is None:
            origin = (x + w / 2, y + h / 2)
        if image is not None:
            sleeve = clothes_color(image, face_box, hand.mask)
    return fingertip_axis(hand.mask, origin=origin, image=image, sleeve_rgb=sleeve)


def clothes_color(image: ArrayLike, face_box: ArrayLike, hand_mask: ArrayLike | None = None) -> NDArray[np.float64] | None:
    """Median colour (3,) 0..255 of the torso's clothes: a patch about 2 face heights below the
    face centre (hand pixels excluded); None when the patch is outside the image."""
    img = np.asarray(image)
    Hh, Ww = img.shape[:2]
    x, y, w, h = [float(v) for v in np.asarray(face_box).reshape(4)]
    cx, cy = x + w / 2, y + 2.1 * h
    x0, x1 = int(max(0, cx - 0.4 * w)), int(min(Ww, cx + 0.4 * w))
    y0, y1 = int(max(0, cy - 0.3 * h)), int(min(Hh, cy + 0.3 * h))
    if x1 <= x0 or y1 <= y0:
        return None
    patch = img[y0:y1, x0:x1].reshape(-1, 3).astype(float)
    if hand_mask is not None:
        keep = ~np.asarray(hand_mask, bool)[y0:y1, x0:x1].reshape(-1)
        if keep.sum() < 5:
            return None
        patch = patch[keep]
    return np.median(patch, axis=0)


# --------------------------------------------------------------------------------------------
# Everything at once
# --------------------------------------------------------------------------------------------
@dataclass
class Features:
    """Result of :func:`detect_features`.

    Attributes
    ----------
    status : str
        ``"ok"``, ``"no-face"``, ``"no-eye"`` or ``"no-hand"``.
    face : (4,) int or None
    eye : (2,) float or None
    eye_source : str
    eye_boxes : (M, 4) int
    hand : Hand or None
    fingertip : (2,) float or None
    skin : (H, W) bool or None
        The skin mask after the boundary check (inside the search region).
    skin_model : SkinModel or None
    """

    status: str
    face: NDArray[np.int64] | None = None
    eye: NDArray[np.float64] | None = None
    eye_source: str = "none"
    eye_boxes: NDArray[np.int64] = field(default_factory=lambda: np.zeros((0, 4), np.int64))
    hand: Hand | None = None
    fingertip: NDArray[np.float64] | None = None
    skin: NDArray[np.bool_] | None = None
    skin_model: SkinModel | None = None


def person_mask(shape: tuple[int, int], face_box: ArrayLike, hand: Hand | None = None) -> NDArray[np.bool_]:
    """Pixels that belong to the person, so object search ignores them: face, hair, hand.

    Parameters
    ----------
    shape : (H, W)
    face_box : (4,) ``[x, y, w, h]``
    hand : Hand, optional

    Returns
    -------
    (H, W) bool
    """
    H, W = shape
    m = np.zeros((H, W), bool)
    x, y, w, h = [int(v) for v in np.asarray(face_box).reshape(4)]
    m[max(0, y - h // 2):min(H, y + h + h // 3), max(0, x - w // 4):min(W, x + w + w // 4)] = True
    if hand is not None:
        m |= cv2.dilate(hand.mask.astype(np.uint8), np.ones((5, 5), np.uint8)).astype(bool)
    return m


def _skin_roi(rgb: NDArray[np.uint8], face_box: ArrayLike, radius_faces: float) -> tuple[int, int, int, int]:
    x, y, w, h = [int(v) for v in np.asarray(face_box).reshape(4)]
    H, W = rgb.shape[:2]
    r = int(radius_faces * w)
    return max(0, x + w // 2 - r), max(0, y - h // 2), min(W, x + w // 2 + r), min(H, y + h // 2 + r)


def skin_in_roi(
    rgb: NDArray[np.uint8],
    roi: tuple[int, int, int, int],
    model: SkinModel | None,
    face_w: int,
    edge_threshold: float | None = None,
) -> NDArray[np.bool_]:
    """Skin mask (H, W) of the whole image, computed inside ``roi = (x0, y0, x1, y1)`` only.

    Uses ``model`` (adaptive) or, when None, the report's narrow thresholds. With
    ``edge_threshold``, pixels on strong grey-level edges are removed before the blobs are
    formed (a hand in front of a skin-coloured wall is cut from it along its outline, at the
    price of thin fingers) and the kept blobs grow back by one pixel into them. The blobs are
    passed through :func:`boundary_check` (those touching the image border, and tiny ones, are
    dropped).

    Parameters
    ----------
    rgb : (H, W, 3) uint8
    roi : (x0, y0, x1, y1) pixels
    model : SkinModel or None
    face_w : int
        Face width, pixels (sets the smallest blob kept).
    edge_threshold : float or None
        Sobel gradient magnitude (|gx| + |gy| of the 0..255 grey image) that cuts; None: no cut.

    Returns
    -------
    (H, W) bool
    """
    x0, y0, x1, y1 = roi
    H, W = rgb.shape[:2]
    sub = rgb[y0:y1, x0:x1]
    raw = skin_mask_adaptive(sub, model) if model is not None else skin_mask_report(sub, "narrow")
    cut = raw
    if edge_threshold is not None:
        g = cv2.cvtColor(sub, cv2.COLOR_RGB2GRAY)
        grad = cv2.convertScaleAbs(cv2.Sobel(g, cv2.CV_16S, 1, 0, ksize=3), alpha=0.25)
        grad = cv2.add(grad, cv2.convertScaleAbs(cv2.Sobel(g, cv2.CV_16S, 0, 1, ksize=3), alpha=0.25))
        cut = raw & (grad < 0.25 * edge_threshold)  # grad holds (|gx| + |gy|) / 4
    cut = cv2.morphologyEx(cut.astype(np.uint8), cv2.MORPH_OPEN, np.ones((3, 3), np.uint8)).astype(bool)
    kept = boundary_check(cut, min_area_px=max(12, int(0.02 * face_w * face_w)), offset=(x0, y0),
                          image_shape=(H, W))
    grown = cv2.dilate(kept.astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool) & raw
    blobs = grown | kept
    # the boundary check once more on the grown blobs: a blob that the one-pixel growth
    # carries onto the image's border is background continuing beyond the frame (a
    # skin-coloured wall at the image's edge that the opening cut from the border)
    edges = []
    if x0 == 0:
        edges.append(blobs[:, 0])
    if x1 == W:
        edges.append(blobs[:, -1])
    if y0 == 0:
        edges.append(blobs[0, :])
    if y1 == H:
        edges.append(blobs[-1, :])
    if any(e.any() for e in edges):
        n, lab = cv2.connectedComponents(blobs.astype(np.uint8), connectivity=8)
        bad = np.zeros(n, bool)
        if x0 == 0:
            bad[lab[:, 0]] = True
        if x1 == W:
            bad[lab[:, -1]] = True
        if y0 == 0:
            bad[lab[0, :]] = True
        if y1 == H:
            bad[lab[-1, :]] = True
        bad[0] = False
        blobs &= ~bad[lab]
    out = np.zeros((H, W), bool)
    out[y0:y1, x0:x1] = blobs
    return out


def complete_hand_mask(
    rgb: NDArray[np.uint8],
    hand_mask: NDArray[np.bool_],
    model: SkinModel,
    roi: tuple[int, int, int, int],
    loose: float = 1.3,
    max_grow_px: int = 12,
) -> NDArray[np.bool_]:
    """Grow the hand blob back into the thin finger that the mask's opening removed.

    A finger a few pixels wide, seen at an angle, does not survive the 3x3 opening of
    :func:`skin_in_roi`, and the blob loses its tip. The blob is grown by geodesic dilation
    (3x3 steps, at most ``max_grow_px``) into the pixels of ``roi`` that the skin model accepts
    at ``loose`` times its threshold (hysteresis: only skin connected to the hand is added).

    Parameters
    ----------
    rgb : (H, W, 3) uint8
    hand_mask : (H, W) bool
        The hand blob.
    model : SkinModel
    roi : (x0, y0, x1, y1) pixels
        Where the blob may grow.
    loose : float
        Multiple of ``model.threshold`` accepted while growing.
    max_grow_px : int
        Largest growth from the blob, pixels.

    Returns
    -------
    (H, W) bool, the completed blob (a superset of ``hand_mask``).
    """
    x0, y0, x1, y1 = roi
    sub = np.ascontiguousarray(rgb[y0:y1, x0:x1])
    if sub.size == 0:
        return hand_mask
    allowed = (model.mahalanobis(sub) <= loose * model.threshold).astype(np.uint8)
    cur = np.ascontiguousarray(hand_mask[y0:y1, x0:x1]).astype(np.uint8)
    allowed |= cur
    k = np.ones((3, 3), np.uint8)
    for _ in range(int(max_grow_px)):
        nxt = cv2.dilate(cur, k) & allowed
        if np.array_equal(nxt, cur):
            break
        cur = nxt
    out = hand_mask.copy()
    out[y0:y1, x0:x1] |= cur.astype(bool)
    return out


def _complete_finger(rgb: NDArray[np.uint8], hm: NDArray[np.bool_], model: SkinModel,
                     roi: tuple[int, int, int, int], w: int, complete_px: int) -> NDArray[np.bool_]:
    """The hand blob ``hm`` completed by :func:`complete_hand_mask` (see
    :func:`detect_hand_and_fingertip`'s ``complete_px``), or as it was."""
    x0, y0, x1, y1 = roi
    # kept only when it reveals a finger: a clear finger end (end_taper >= 0.5), more
    # tapered than the blob's, from a small addition (a finger, not the arm or the
    # background)
    hc = complete_hand_mask(rgb, hm, model, roi, max_grow_px=complete_px)
    # the addition must be one piece (a finger), not speckle along the outline: its
    # largest connected part alone is added, when it holds most of the growth
    add = (hc & ~hm)[y0:y1, x0:x1].astype(np.uint8)
    na, alab, ast, _ = cv2.connectedComponentsWithStats(add, connectivity=8)
    hc = hm
    if na > 1:
        k = 1 + int(np.argmax(ast[1:, 4]))
        if ast[k, 4] >= max(0.6 * int(add.sum()), 0.02 * w * w):
            hc = hm.copy()
            hc[y0:y1, x0:x1] |= alab == k
    n0, n1 = int(hm.sum()), int(hc.sum())
    if n0 < n1 <= 1.5 * n0:
        t1 = end_taper(hc)
        if t1 >= 0.5 and t1 > end_taper(hm):
            hm = hc
    return hm


def detect_hand_and_fingertip(
    image: ArrayLike,
    face_box: ArrayLike,
    eye: ArrayLike,
    skin: Literal["adaptive", "report"] = "adaptive",
    fingertip_method: Literal["axis", "boundary"] = "axis",
    radius_faces: float = 6.5,
    coarse: bool = True,
    complete_px: int = 12,
    tight_skin: float = 0.7,
    wall_skin_frac: float = 0.08,
    exclude: ArrayLike | None = None,
) -> tuple[Hand, NDArray[np.float64], SkinModel | None, NDArray[np.bool_]] | None:
    """Skin, the pointing hand and its fingertip, given the face and the eye.

    Parameters
    ----------
    image : (H, W, 3) uint8 RGB
    face_box : (4,) ``[x, y, w, h]``
    eye : (2,) the line-of-sight eye, pixels
    skin : {"adaptive", "report"}
    fingertip_method : {"axis", "boundary"}
    radius_faces : float
        Hand search radius, face widths.
    coarse : bool
        Search the hand on a half-size image and segment only its neighbourhood at full size
        (4x less work; the fingertip is still found at full resolution).
    complete_px : int
        With the adaptive model and ``coarse``, the blob is completed by
        :func:`complete_hand_mask` growing at most this many pixels; the completion is kept when
        its largest connected part (alone added) holds at least 60 % of the growth and 2 % of
        the squared face width, adds at most half the blob's area and gives the blob a clear
        finger end (:func:`end_taper` >= 0.5), more tapered than before (0: never completed).
    tight_skin : float
        With the adaptive model and ``coarse``, when no hand is found or skin covers more than
        ``wall_skin_frac`` of the (half-size) search area, the search is repeated with the
        model's threshold times this (a skin-coloured wall, accepted near the threshold, merges
        with the hand or breaks into hand-sized blobs; the hand is nearer the face's colour);
        when it finds a hand, the tighter model is the one used and returned (1: no retry).
    wall_skin_frac : float
        Share of the search area above which the background is taken as skin-coloured (a hand
        and a neck cover 1-7 % of it on the studio trials).
    exclude : (H, W) bool, optional
        Pixels that are not the hand (a skin blob already rejected, e.g. behind the body in
        stereo): no hand is searched there.

    Returns
    -------
    (hand, fingertip (2,), skin model or None, skin mask (H, W)) or None when no hand is found.
    """
    rgb = as_rgb(image)
    if skin not in ("adaptive", "report"):
        raise InputError(f"skin must be 'adaptive' or 'report', got {skin!r}")
    model = fit_skin_model(rgb, face_box) if skin == "adaptive" else None
    w = int(np.asarray(face_box).reshape(4)[2])
    keep = None if exclude is None else ~np.asarray(exclude, bool)
    if keep is not None and keep.shape != rgb.shape[:2]:
        raise InputError(f"exclude must be {rgb.shape[0]}x{rgb.shape[1]}, got {keep.shape}")
    keep_s = None if keep is None else cv2.resize(keep.astype(np.uint8), (rgb.shape[1] // 2, rgb.shape[0] // 2),
                                                   interpolation=cv2.INTER_NEAREST).astype(bool)
    fb = np.asarray(face_box, float).reshape(4)
    if coarse and w >= 24:
        # find the hand on a half-size image (4x fewer pixels), then redo its blob at full size
        small = cv2.resize(rgb, (rgb.shape[1] // 2, rgb.shape[0] // 2), interpolation=cv2.INTER_AREA)
        fs = np.round(fb / 2).astype(int)
        roi_s = _skin_roi(small, fs, radius_faces)
        mask_s = skin_in_roi(small, roi_s, model, int(fs[2]))
        if keep_s is not None:
            mask_s &= keep_s
        hs = find_hand(mask_s, fs, radius_faces=radius_faces, eye=np.asarray(eye, float) / 2)
        wall = float(mask_s[roi_s[1]:roi_s[3], roi_s[0]:roi_s[2]].mean()) > wall_skin_frac
        if (hs is None or wall) and model is not None and tight_skin < 1.0:
            # a skin-coloured wall merges with the hand or breaks into blobs the size of one
            # (a hand and a neck cover a few % of the search area): the skin model's tighter
            # core, the hand being nearer the face's colour than the wall
            tight = replace(model, threshold=tight_skin * model.threshold)
            mask_t = skin_in_roi(small, roi_s, tight, int(fs[2]))
            if keep_s is not None:
                mask_t &= keep_s
            ht = find_hand(mask_t, fs, radius_faces=radius_faces, eye=np.asarray(eye, float) / 2)
            if ht is not None:
                hs, model = ht, tight
        if hs is None:
            return None
        H, W = rgb.shape[:2]
        bx, by, bw, bh = [int(v) * 2 for v in hs.box]
        pad = max(6, w // 2)  # the thin finger may be missing from the half-size blob
        roi = (max(0, bx - pad), max(0, by - pad), min(W, bx + bw + pad), min(H, by + bh + pad))
        mask = skin_in_roi(rgb, roi, model, w)
        if keep is not None:
            mask &= keep
        up = cv2.resize(hs.mask.astype(np.uint8), (small.shape[1] * 2, small.shape[0] * 2),
                        interpolation=cv2.INTER_NEAREST)
        coarse_m = np.zeros((H, W), np.uint8)
        coarse_m[:up.shape[0], :up.shape[1]] = up
        # the full-size blob overlapping the coarse hand most (components of the ROI only)
        x0, y0, x1, y1 = roi
        n, lab, _, _ = cv2.connectedComponentsWithStats(
            np.ascontiguousarray(mask[y0:y1, x0:x1]).view(np.uint8), connectivity=8)
        ov = np.bincount(lab[coarse_m[y0:y1, x0:x1] > 0], minlength=n)
        ov[0] = 0
        best = int(np.argmax(ov)) if n > 1 and ov.max() > 0 else -1
        if best < 0:
            return None
        hm = np.zeros((H, W), bool)
        hm[y0:y1, x0:x1] = lab == best
        if model is not None and complete_px > 0:
            hm = _complete_finger(rgb, hm, model, roi, w, complete_px)
        ys_, xs_ = np.nonzero(hm)
        hand = Hand(hm, np.array([xs_.mean(), ys_.mean()], float), len(xs_), hs.side,
                    np.array([xs_.min(), ys_.min(), xs_.max() - xs_.min() + 1, ys_.max() - ys_.min() + 1], np.int64))
    else:
        mask = skin_in_roi(rgb, _skin_roi(rgb, face_box, radius_faces), model, w)
        if keep is not None:
            mask &= keep
        found = find_hand(mask, face_box, radius_faces=radius_faces, eye=eye)
        if found is None:
            return None
        hand = found
    return hand, find_fingertip(hand, eye, fingertip_method, face_box, rgb), model, mask


def fingertip_in_rectified_right(
    right_rect: ArrayLike,
    model: SkinModel | None,
    tip_left: ArrayLike,
    eye_right: ArrayLike,
    disparity_range: tuple[float, float],
    face_w: int,
    hand_area_px: int,
    guess_disparity: float | None = None,
) -> NDArray[np.float64] | None:
    """The fingertip in the right image of a rectified pair, found as in the left image.

    Window matching at a fingertip is unreliable (the window straddles the finger and a
    background that shifts differently between the views), so the hand is segmented again in
    the right image, in the rows around the left fingertip and the columns its disparity range
    allows; the skin blob of most similar area (nearest ``guess_disparity`` when given) is the
    hand, and its fingertip is found with :func:`fingertip_axis` oriented away from the
    right-image eye. The result is put on the left fingertip's row (the epipolar line).

    Parameters
    ----------
    right_rect : (H, W, 3) uint8, rectified right image
    model : SkinModel or None (report thresholds)
    tip_left : (2,) fingertip in the rectified left image
    eye_right : (2,) the eye in the rectified right image
    disparity_range : (d_min, d_max) px
    face_w : int
        Face width, pixels.
    hand_area_px : int
        Area of the left hand blob.
    guess_disparity : float, optional
        A first estimate of the fingertip's disparity (e.g. a window match).

    Returns
    -------
    (2,) float (u, v) rectified right pixels, or None when no similar blob is found.
    """
    found = _right_hand_blob(right_rect, model, tip_left, disparity_range, face_w, hand_area_px,
                             guess_disparity, row_must_cross=True)
    if found is None:
        return None
    tip = fingertip_axis(found[0], origin=eye_right)
    return np.array([tip[0], found[1]])


def detect_features(
    image: ArrayLike,
    eye_side: Literal["right", "left"] = "right",
    skin: Literal["adaptive", "report"] = "adaptive",
    fingertip_method: Literal["axis", "boundary"] = "axis",
    detector: Literal["mtcnn", "haar"] = "mtcnn",
    radius_faces: float = 6.5,
    **face_kwargs: Any,
) -> Features:
    """Face, eye, skin, pointing hand and fingertip in one image (chapter 2 chained).

    The skin search is limited to a region of ``radius_faces`` face widths around the face
    (speed, and fewer background blobs).

    Parameters
    ----------
    image : (H, W, 3) uint8 RGB
    eye_side : {"right", "left"}
        The subject's eye the line of sight starts from.
    skin : {"adaptive", "report"}
        Skin model learnt from the face (default) or the report's fixed thresholds.
    fingertip_method : {"axis", "boundary"}
    detector : {"mtcnn", "haar"}
        The face and eye detector (:func:`detect_face_and_eye`; "haar" is the report's).
    radius_faces : float
        Search radius for the hand, in face widths.
    **face_kwargs
        Passed to :func:`detect_face_and_eye` (e.g. ``prior``, or the Haar cascade's settings).

    Returns
    -------
    Features
    """
    rgb = as_rgb(image)
    fe = detect_face_and_eye(rgb, which=eye_side, detector=detector, **face_kwargs)
    if fe.face is None:
        return Features("no-face")
    out = Features("ok", fe.face, fe.eye, fe.eye_source, fe.eye_boxes)
    if fe.eye is None:
        out.status = "no-eye"
        return out
    found = detect_hand_and_fingertip(rgb, fe.face, fe.eye, skin=skin,
                                      fingertip_method=fingertip_method, radius_faces=radius_faces)
    if found is None:
        out.status = "no-hand"
        if skin == "adaptive":
            out.skin_model = fit_skin_model(rgb, fe.face)
        return out
    out.hand, out.fingertip, out.skin_model, out.skin = found
    return out
