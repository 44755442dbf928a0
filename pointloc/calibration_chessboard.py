"""Zhang's chessboard calibration through OpenCV (chapter 1, the comparison method).

Several views of a planar board: :func:`find_chessboard_corners` (``cv2.findChessboardCorners``
and ``cv2.cornerSubPix``), ``cv2.calibrateCamera`` per camera (:func:`calibrate_chessboard`),
then ``cv2.stereoCalibrate`` with ``CALIB_FIX_INTRINSIC`` on the pairs where both images show
the board (:func:`calibrate_chessboard_stereo`). Results are the
:class:`~pointloc.calibration.CameraCalibration` / :class:`~pointloc.calibration.StereoCalibration`
of :mod:`pointloc.calibration`.

Notebook: ``notebooks/01-calibration.ipynb``. Docs: ``docs/chapters/01-calibration.md``.
"""
from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .calibration import CameraCalibration, StereoCalibration, reprojection_errors
from .camera import PinholeCamera, StereoRig
from .errors import DegenerateError, InputError
from .transforms import Transform, rotation_from_rotvec

__all__ = [
    "parse_pattern",
    "chessboard_object_points",
    "find_chessboard_corners",
    "calibrate_chessboard",
    "calibrate_chessboard_stereo",
]


# =============================================================================================
# Zhang's chessboard calibration (OpenCV)
# =============================================================================================
def parse_pattern(pattern: Sequence[int] | str) -> tuple[int, int]:
    """Inner corners ``(columns, rows)`` of a chessboard from ``(9, 6)`` or ``"9x6"``.

    Raises
    ------
    InputError
        Not two integers, or fewer than 2x2 inner corners.
    """
    if isinstance(pattern, str):
        try:
            cols, rows = (int(v) for v in pattern.lower().split("x"))
        except ValueError:
            raise InputError(f"pattern must look like 9x6 (inner corners), got {pattern!r}") from None
    else:
        try:
            cols, rows = (int(v) for v in pattern)
        except (TypeError, ValueError):
            raise InputError(f"pattern must be (columns, rows) of inner corners, got {pattern!r}") from None
    if cols < 2 or rows < 2:
        raise InputError(f"pattern needs at least 2x2 inner corners, got {cols}x{rows}")
    return cols, rows


def chessboard_object_points(pattern: Sequence[int] | str, square_m: float) -> NDArray[np.float64]:
    """Inner-corner coordinates of a chessboard (N, 3) in its own frame (z = 0), metres.

    Order matches ``cv2.findChessboardCorners``: row by row, ``x = col * square``,
    ``y = row * square``.
    """
    cols, rows = parse_pattern(pattern)
    if not square_m > 0:
        raise InputError(f"square_m (the chessboard square side, metres) must be positive, got {square_m}")
    g = np.mgrid[0:cols, 0:rows].T.reshape(-1, 2).astype(np.float64)
    return np.column_stack([g * float(square_m), np.zeros(len(g))])


def _as_gray(image: Any, name: str = "image") -> NDArray[np.uint8]:
    import cv2

    if isinstance(image, (str, os.PathLike)):
        from .io import read_image

        return read_image(image, mode="gray")
    img = np.asarray(image)
    if img.ndim == 3 and img.shape[2] == 3:
        img = cv2.cvtColor(np.ascontiguousarray(img), cv2.COLOR_RGB2GRAY)
    elif img.ndim == 3 and img.shape[2] == 4:
        img = cv2.cvtColor(np.ascontiguousarray(img), cv2.COLOR_RGBA2GRAY)
    if img.ndim != 2 or img.size == 0:
        raise InputError(f"{name} must be an (H, W) or (H, W, 3) image, got shape {np.shape(image)}")
    if img.dtype != np.uint8:
        img = np.clip(img, 0, 255).astype(np.uint8)
    return img


def find_chessboard_corners(
    image: Any, pattern: Sequence[int] | str = (9, 6), refine: bool = True
) -> NDArray[np.float64] | None:
    """Inner corners of a chessboard in an image, or None when the board is not found.

    Parameters
    ----------
    image : ndarray (H, W) or (H, W, 3) RGB uint8, or a path
    pattern : (int, int) or "9x6"
        Inner corners per row and per column.
    refine : bool
        Sub-pixel refinement with ``cv2.cornerSubPix`` (half window half the smallest corner
        spacing, at most 11 px, so that it never reaches a neighbouring corner).

    Returns
    -------
    ndarray, shape (cols * rows, 2) or None
        Corners (u, v) in ``findChessboardCorners`` order, pixels.
    """
    import cv2

    cols, rows = parse_pattern(pattern)
    gray = _as_gray(image)
    flags = cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE
    ok, corners = cv2.findChessboardCorners(gray, (cols, rows), flags=flags)
    if not ok or corners is None:
        return None
    if refine:
        # the search window must not reach the neighbouring corners of a small board: half
        # size half the smallest corner spacing, at most 11 px (OpenCV's sample value)
        g = corners.reshape(rows, cols, 2).astype(np.float64)
        spacing = min(float(np.min(np.linalg.norm(np.diff(g, axis=1), axis=2))),
                      float(np.min(np.linalg.norm(np.diff(g, axis=0), axis=2))))
        half = int(np.clip(np.floor(0.5 * spacing), 2, 11))
        crit = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 30, 0.01)
        corners = cv2.cornerSubPix(gray, corners, (half, half), (-1, -1), crit)
    return corners.reshape(-1, 2).astype(np.float64)


def _detect_all(images: Sequence[Any], pattern: tuple[int, int], side: str) -> tuple[list[NDArray[np.float64] | None], tuple[int, int]]:
    if len(images) == 0:
        raise InputError(f"no {side} images given")
    found: list[NDArray[np.float64] | None] = []
    size: tuple[int, int] | None = None
    for i, im in enumerate(images):
        gray = _as_gray(im, f"{side} image {i}")
        s = (gray.shape[1], gray.shape[0])
        if size is None:
            size = s
        elif s != size:
            name = im if isinstance(im, (str, os.PathLike)) else f"{side} image {i}"
            raise InputError(f"mismatched image sizes: {name} is {s[0]}x{s[1]}, "
                             f"the first {side} image is {size[0]}x{size[1]}")
        found.append(find_chessboard_corners(gray, pattern))
    assert size is not None
    return found, size


def _zhang_mono(
    obj: NDArray[np.float64], corners: list[NDArray[np.float64]], views: list[int],
    size: tuple[int, int], fix_aspect_ratio: bool,
) -> CameraCalibration:
    import cv2

    op = [obj.astype(np.float32)] * len(corners)
    ip = [c.astype(np.float32).reshape(-1, 1, 2) for c in corners]
    flags = cv2.CALIB_FIX_ASPECT_RATIO if fix_aspect_ratio else 0
    K0 = np.eye(3) if fix_aspect_ratio else None
    rms, K, dist, rvecs, tvecs = cv2.calibrateCamera(op, ip, size, K0, None, flags=flags)
    cam = PinholeCamera(K, size[0], size[1], dist.ravel()[:5])
    poses = tuple(Transform(rotation_from_rotvec(np.ravel(r)), np.ravel(t)) for r, t in zip(rvecs, tvecs))
    res = np.vstack([reprojection_errors(cam, p, obj, c) for p, c in zip(poses, corners)])
    return CameraCalibration(cam, poses, float(rms), res, "zhang", views=tuple(views))


def calibrate_chessboard(
    images: Sequence[Any],
    pattern: Sequence[int] | str = (9, 6),
    square_m: float = 0.025,
    fix_aspect_ratio: bool = False,
    min_views: int = 3,
) -> CameraCalibration:
    """Zhang calibration of one camera from chessboard views (``cv2.calibrateCamera``).

    Parameters
    ----------
    images : sequence of ndarray or paths
        Views of the board (same size); views where the board is not found are skipped.
    pattern : (int, int) or "9x6"
        Inner corners (columns, rows).
    square_m : float
        Square side, metres.
    fix_aspect_ratio : bool
        ``CALIB_FIX_ASPECT_RATIO`` with fx = fy (the setting of OpenCV's published
        ``left_intrinsics.yml``).
    min_views : int
        Fewest views with a detected board.

    Returns
    -------
    CameraCalibration
        ``method = "zhang"``, five distortion terms, one pose per used view (``views`` gives
        their indices in ``images``).

    Raises
    ------
    InputError
        No images, mismatched image sizes, bad pattern.
    DegenerateError
        The board was found in fewer than ``min_views`` images (e.g. a wrong pattern size).
    """
    pat = parse_pattern(pattern)
    obj = chessboard_object_points(pat, square_m)
    found, size = _detect_all(images, pat, "")
    views = [i for i, c in enumerate(found) if c is not None]
    if len(views) < min_views:
        raise DegenerateError(f"chessboard {pat[0]}x{pat[1]} found in {len(views)} of {len(images)} "
                              f"images; need at least {min_views} (check --pattern)")
    return _zhang_mono(obj, [found[i] for i in views], views, size, fix_aspect_ratio)


def calibrate_chessboard_stereo(
    left_images: Sequence[Any],
    right_images: Sequence[Any],
    pattern: Sequence[int] | str = (9, 6),
    square_m: float = 0.025,
    fix_aspect_ratio: bool = False,
    min_views: int = 3,
) -> StereoCalibration:
    """Zhang stereo calibration: each camera alone, then ``cv2.stereoCalibrate`` with
    ``CALIB_FIX_INTRINSIC`` on the pairs where both images show the board.

    Parameters
    ----------
    left_images, right_images : sequences of ndarray or paths
        Paired views (same length, same order; all images the same size).
    pattern, square_m, fix_aspect_ratio, min_views
        As in :func:`calibrate_chessboard`.

    Returns
    -------
    StereoCalibration
        ``rms_px`` is ``stereoCalibrate``'s RMS over both images of the used pairs; each
        camera's intrinsics come from all of its own views with a detected board.
    """
    import cv2

    if len(left_images) != len(right_images):
        raise InputError(f"left and right image lists differ in length: {len(left_images)} vs "
                         f"{len(right_images)}")
    pat = parse_pattern(pattern)
    obj = chessboard_object_points(pat, square_m)
    fl, size_l = _detect_all(left_images, pat, "left")
    fr, size_r = _detect_all(right_images, pat, "right")
    if size_l != size_r:
        raise InputError(f"mismatched image sizes: left images are {size_l[0]}x{size_l[1]}, "
                         f"right images {size_r[0]}x{size_r[1]}")
    cals = []
    for side, found in (("left", fl), ("right", fr)):
        views = [i for i, c in enumerate(found) if c is not None]
        if len(views) < min_views:
            raise DegenerateError(f"chessboard {pat[0]}x{pat[1]} found in {len(views)} of "
                                  f"{len(found)} {side} images; need at least {min_views} "
                                  f"(check --pattern)")
        cals.append(_zhang_mono(obj, [found[i] for i in views], views, size_l, fix_aspect_ratio))
    lc, rc = cals
    pairs = [i for i in range(len(fl)) if fl[i] is not None and fr[i] is not None]
    if len(pairs) < 1:
        raise DegenerateError("no image pair shows the chessboard in both images")
    op = [obj.astype(np.float32)] * len(pairs)
    ipl = [fl[i].astype(np.float32).reshape(-1, 1, 2) for i in pairs]
    ipr = [fr[i].astype(np.float32).reshape(-1, 1, 2) for i in pairs]
    crit = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 100, 1e-6)
    out = cv2.stereoCalibrate(op, ipl, ipr, lc.camera.K, lc.camera.dist, rc.camera.K, rc.camera.dist,
                              size_l, flags=cv2.CALIB_FIX_INTRINSIC, criteria=crit)
    rms, R, T = out[0], out[5], out[6]
    rig = StereoRig(lc.camera, rc.camera, Transform(R, np.ravel(T)))
    return StereoCalibration(rig, float(rms), lc, rc, "zhang", len(pairs),
                             extra={"pairs": pairs})

