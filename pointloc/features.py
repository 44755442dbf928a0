"""Chapter 2 - feature detection: face and eye.

Notebook: ``notebooks/02-feature-detection.ipynb``; chapter text:
``docs/chapters/02-feature-detection.md``. Skin and the hand blob are :mod:`pointloc.skin`'s,
the fingertip and the whole chain in one image :mod:`pointloc.fingertip`'s.

The report found the face and the eyes with OpenCV's Haar cascades (here the baseline), then
skin, hand and fingertip. This module implements the face and eye steps as the report
describes them and the improvements that make them work on every trial: the face cascade runs
on a downscaled grey image (speed), the eye cascade only inside the upper part of the face,
and the eye centre is refined to the dark iris blob in the eye box (:func:`refine_eye_center`),
with a face-geometry fallback when the eye cascade finds nothing.

All pixel coordinates are (u, v) = (column, row) floats with (0, 0) the centre of the top-left
pixel; boxes are ``[x, y, w, h]`` integers (top-left corner and size, pixels). Images are
(H, W, 3) uint8 RGB.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

import cv2
import numpy as np
from numpy.typing import ArrayLike, NDArray

from .errors import InputError

__all__ = [
    "FaceEyes",
    "as_rgb",
    "mask_pixels",
    "face_candidates",
    "detect_faces",
    "detect_eyes",
    "refine_eye_center",
    "choose_eye",
    "detect_face_and_eye",
    "box_iou",
]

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
    window_candidates: int = 64,
    window_refined: int = 2,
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
        P-Net's most probable candidates R-Net sees in a window.
    window_refined : int
        R-Net's most probable candidates O-Net sees in a window (O-Net costs 0.5 ms a
        candidate; with only the best one the box can move by a pixel, and the hand's skin
        model, learnt from the box, with it).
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
        found = net.detect(rgb, lo, hi, roi=roi, max_refined=window_refined, max_candidates=window_candidates)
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
