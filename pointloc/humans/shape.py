"""Telling people from human-sized things: shape checks on a cluster, and an RGB check (ch. 6).

The report's weak point was that any human-sized object (a coat stand, a cabinet, a pillar)
became a person. :func:`shape_features` measures a candidate sub-cluster in the floor frame
and :func:`shape_score` turns the measures into a confidence in [0, 1] by soft range checks:

- ``height_m``: top of the head, 1.3 to 2.3 m (already required by the head finder);
- ``width_m``: torso width across the viewing direction, 0.25 to 0.85 m;
- ``depth_m``: extent along the viewing direction of the visible surface; a person is a thin
  shell seen from one side, so this is small, but the D435's depth noise stretches it (the
  report's Figure 10), so the limit grows with the sensor's ``sigma_z(r)``;
- ``head_ratio``: width of the top 18 cm (the head) over the width at shoulder level (28 to
  45 cm below the top); people are about 0.3 to 0.7, boxes, cabinets and pillars about 1;
- ``coverage``: fraction of 10 cm height slices from the knees to the head that hold points (a
  person is continuous from legs to head unless occluded);
- ``spread_m``: RMS horizontal distance of the points from their vertical axis;
- ``fill``: occupied fraction of the torso's (across, height) grid cells (a person's front is a
  solid surface; glass, railings and sparse clutter are not);
- ``head_points``, ``head_offset_m``: the head is a solid blob of points above the torso's
  middle, not a thin spike at its edge;
- ``support`` (set by the detector, which has the depth image): the candidate reaches down to
  ``support_height_m`` above the floor, or the pixels below it show something nearer that
  hides its legs; floating things (windows, pictures, coats on hooks) fail.

:func:`hog_score` is the optional colour check: OpenCV's HOG people detector (Dalal and
Triggs' linear SVM) scored on the cluster's projected box in the colour image.

Notebook: ``notebooks/06-human-detection.ipynb``.
"""
from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .config import ShapeConfig
from .stages import REPORT_PARAMS, Plane, floor_basis, height_above

#: The default shape settings.
DEFAULT_SHAPE = ShapeConfig()

__all__ = [
    "ShapeConfig", "shape_features", "shape_score", "shape_score_matrix", "SCORE_CHECKS", "SCORE_STEPS", "hog_box",
    "hog_score", "PROFILE_KEYS", "IMAGE_PROFILE_KEYS", "LEG_PROFILE_KEYS", "PEOPLE_INPUTS", "image_profile",
    "leg_profile", "shape_feature_matrix",
]


#: Keys added by the silhouette profile (:func:`_profile`).
PROFILE_KEYS: tuple[str, ...] = tuple(f"pw{k}" for k in range(10)) + (
    "p_head_w", "p_sh_w", "p_ratio", "p_neck", "p_head_dx", "p_torso_cv", "p_rows", "p_leg_runs",
    "p_low_w", "p_low_min", "p_low_empty", "p_low_ratio")


def _median(x: NDArray[np.float64]) -> float:
    """``np.median`` of a non-empty 1D array (the same value, without its overhead)."""
    n = x.size
    k = n // 2
    if n % 2:
        return float(np.partition(x, k)[k])
    part = np.partition(x, (k - 1, k))
    return float(np.mean(part[k - 1: k + 1]))


def percentiles(x: NDArray[np.floating], qs: tuple[float, ...]) -> list[float]:
    """``np.percentile(x, qs)`` (linear interpolation) of a non-empty 1D array: the same values,
    computed with one sort and numpy's interpolation formula, without its per-call overhead."""
    xs = np.sort(np.asarray(x, dtype=np.float64))
    n = xs.size
    out = []
    for q in qs:
        pos = q / 100.0 * (n - 1)
        i = int(np.floor(pos))
        i = min(max(i, 0), n - 1)
        j = min(i + 1, n - 1)
        t = pos - i
        a, b = xs[i], xs[j]
        d = b - a
        out.append(float(b - d * (1.0 - t)) if t >= 0.5 else float(a + d * t))
    return out


def _extent(x: NDArray[np.float64], lo: float = 3.0, hi: float = 97.0) -> float:
    """Spread between the ``lo`` and ``hi`` percentiles (nearest rank), metres."""
    if x.size < 2:
        return 0.0
    n = x.size - 1
    i, j = int(round(n * lo / 100.0)), int(round(n * hi / 100.0))
    if i == 0 and j == n:
        return float(x.max() - x.min())
    part = np.partition(x, (i, j)) if i != j else np.partition(x, i)
    return float(part[j] - part[i])


def shape_features(
    points: ArrayLike, floor: ArrayLike | Plane, head: ArrayLike | None = None, voxel_m: float = REPORT_PARAMS.voxel_m,
    config: ShapeConfig = DEFAULT_SHAPE,
) -> dict[str, float]:
    """Shape measures of one candidate person (a head sub-cluster).

    Parameters
    ----------
    points : (N, 3) float array
        The sub-cluster's points (voxel centroids), camera frame, metres.
    floor : Plane or (4,)
        The floor (unit normal up).
    head : (3,), optional
        Head-top point; the highest point when omitted.
    voxel_m : float
        Grid step of the points (sets the width resolution).
    config : ShapeConfig
        The bands (torso, head, shoulders, top, cap, legs, coverage slices, percentiles).

    Returns
    -------
    dict
        ``height_m``, ``width_m``, ``depth_m``, ``head_width_m``, ``shoulder_width_m``,
        ``head_ratio``, ``coverage``, ``spread_m``, ``fill``, ``low_m``, ``top_ratio``,
        ``leg_ratio``, ``leg_width_m``, ``head_points``, ``head_offset_m``, ``range_m``
        (horizontal distance from the camera), ``points``, and the silhouette profile
        :data:`PROFILE_KEYS` (:func:`_profile`).
    """
    p = np.asarray(points, dtype=np.float64)
    B = floor_basis(floor)
    f = p @ B.T
    h = height_above(p, floor)
    n = len(p)
    if n == 0:
        return {k: 0.0 for k in ("height_m", "width_m", "depth_m", "head_width_m", "shoulder_width_m",
                                 "head_ratio", "coverage", "spread_m", "fill", "low_m",
                                 "top_ratio", "leg_ratio", "leg_width_m", "head_points",
                                 "head_offset_m", "range_m", "points", *PROFILE_KEYS)}
    top = float(h.max()) if head is None else float(height_above(np.asarray(head, float)[None], floor)[0])
    c2 = f[:, :2].mean(axis=0)
    r = float(np.hypot(*c2))
    v = c2 / r if r > 1e-6 else np.array([0.0, 1.0])
    w = np.array([-v[1], v[0]])
    across = f[:, :2] @ w
    along = f[:, :2] @ v
    cf = config
    t_lo, t_hi = cf.torso_band[0] * top, cf.torso_band[1] * top
    torso = (h >= t_lo) & (h <= t_hi)
    if torso.sum() < cf.torso_min_points:
        torso = np.ones(n, bool)
    width = _extent(across[torso], *cf.width_percentiles) + voxel_m
    depth = _extent(along[torso], *cf.width_percentiles)
    head_band = h >= top - cf.head_band_m
    sh_band = (h >= top - cf.shoulder_band_m[1]) & (h <= top - cf.shoulder_band_m[0])
    head_w = _extent(across[head_band], 0, 100) + voxel_m
    sh_w = _extent(across[sh_band], 0, 100) + voxel_m if sh_band.any() else head_w
    lo = min(cf.coverage_low_m, cf.coverage_low_frac * top)
    slices = np.arange(lo, top, cf.slice_m)
    occ = np.zeros(slices.size, bool)
    if slices.size:
        k = np.floor((h[h >= lo] - lo) / cf.slice_m).astype(np.int64)
        k = k[(k >= 0) & (k < slices.size)]
        occ[k] = True
    # fill: occupied (across, height) cells of the torso's bounding rectangle
    if torso.sum() >= cf.torso_min_points:
        a0, a1 = percentiles(across[torso], cf.fill_percentiles)
        tb = torso & (across >= a0) & (across <= a1)
        ca = np.floor((across[tb] - a0) / voxel_m).astype(np.int64)
        ch = np.floor((h[tb] - t_lo) / voxel_m).astype(np.int64)
        na = max(1, int(np.floor((a1 - a0) / voxel_m)) + 1)
        nh = max(1, int(np.floor((cf.torso_band[1] - cf.torso_band[0]) * top / voxel_m)) + 1)
        occ2 = np.zeros((na, nh), bool)
        occ2[np.clip(ca, 0, na - 1), np.clip(ch, 0, nh - 1)] = True
        fill = float(occ2.mean())
    else:
        fill = 0.0
    def band_width(lo: float, hi: float) -> float:
        sel = (h >= lo) & (h <= hi)
        if sel.sum() < 2:
            return float("nan")
        return float(across[sel].max() - across[sel].min()) + voxel_m

    top_w = band_width(top - cf.top_band_m, top)
    cap_w = band_width(top - cf.cap_band_m[1], top - cf.cap_band_m[0])
    leg_w = band_width(*cf.leg_band_m)
    torso_w = band_width(t_lo, t_hi)
    prof = _profile(across, h, top, voxel_m)
    head_pts = int(head_band.sum())
    head_offset = abs(_median(across[head_band]) - _median(across[torso])) if head_pts else 1.0
    axis = np.array([_median(across), _median(along)])
    spread = float(np.sqrt(np.mean((across - axis[0]) ** 2)))
    return {
        "height_m": top,
        "width_m": float(width),
        "depth_m": float(depth),
        "head_width_m": float(head_w),
        "shoulder_width_m": float(sh_w),
        "head_ratio": float(head_w / max(sh_w, 1e-6)),
        "coverage": float(occ.mean()) if occ.size else 0.0,
        "spread_m": spread,
        "fill": fill,
        "low_m": float(h.min()),
        "top_ratio": float(top_w / cap_w) if np.isfinite(top_w) and np.isfinite(cap_w) else 1.0,
        "leg_ratio": float(leg_w / torso_w) if np.isfinite(leg_w) and np.isfinite(torso_w) else 0.6,
        "leg_width_m": float(leg_w) if np.isfinite(leg_w) else 0.2,
        "head_points": float(head_pts),
        "head_offset_m": head_offset,
        "range_m": r,
        "points": float(n),
        **prof,
    }


#: Rows of the silhouette profile (:func:`_profile`): 5 cm rows from the head top down.
PROFILE_ROWS = 10


def _profile(across: NDArray[np.float64], h: NDArray[np.float64], top: float, cell: float) -> dict[str, float]:
    """Silhouette measures on the (across, height) occupancy grid of a candidate.

    The points are binned in ``cell`` (5 cm) columns across the view and rows down from the
    head top; a row's width is its number of occupied columns times ``cell`` (stray points
    add one cell, not their distance, unlike an extent). Returns ``pw0`` .. ``pw9`` (widths
    of the ten 5 cm rows below the top, metres), ``p_head_w`` (widest of the top 20 cm),
    ``p_sh_w`` (widest of 25 to 50 cm below the top), ``p_ratio`` (their ratio), ``p_neck``
    (narrowest row between the head's widest row and the shoulders, over the head width),
    ``p_head_dx`` (across offset of the head rows' centre from the shoulder rows' centre, m),
    ``p_torso_cv`` (variation of the widths of 0.5 to 1.2 m below the top: boxes and pillars
    are straight), ``p_leg_runs`` (most separate runs of columns in a row 0.2 to 0.6 m above
    the floor: two legs, or a single pole), ``p_rows`` (occupied fraction of the rows
    from the top down to 1.2 m below it, or to the floor), and of the lower body (5 cm rows
    0.3 to 0.9 m above the floor) ``p_low_w`` (median width of the occupied rows, m),
    ``p_low_min`` (narrowest occupied row, m: a coat rack's pole is one cell),
    ``p_low_empty`` (fraction of empty rows: hidden or floating) and ``p_low_ratio``
    (``p_low_w`` over ``p_sh_w``).
    """
    out = {f"pw{k}": 0.0 for k in range(PROFILE_ROWS)}
    a0 = float(across.min())
    ca = ((across - a0) / cell).astype(np.int64)
    nc = int(ca.max()) + 1
    depth_rows = int(min(top, 1.2) / cell) + 1
    rr = ((top - h) / cell).astype(np.int64)
    sel = (rr >= 0) & (rr < depth_rows)
    occ = np.zeros((depth_rows, nc), bool)
    occ[rr[sel], ca[sel]] = True
    width = occ.sum(axis=1) * cell
    for k in range(min(PROFILE_ROWS, depth_rows)):
        out[f"pw{k}"] = float(width[k])
    hw = float(width[:4].max())
    sh = float(width[5:10].max()) if depth_rows > 5 else hw
    out["p_head_w"] = hw
    out["p_sh_w"] = sh
    out["p_ratio"] = hw / max(sh, cell)
    kh = int(np.argmax(width[:4]))
    seg = width[kh:10]
    out["p_neck"] = float(seg.min()) / max(hw, cell) if seg.size else 1.0
    cols = np.arange(nc) * cell
    wsum = occ.sum(axis=1)
    cen = np.where(wsum > 0, (occ * cols).sum(axis=1) / np.maximum(wsum, 1), np.nan)
    hc, sc = cen[:4], cen[5:10]
    hc, sc = hc[np.isfinite(hc)], sc[np.isfinite(sc)]
    out["p_head_dx"] = float(abs(hc.mean() - sc.mean())) if hc.size and sc.size else 0.3
    tw = width[10:24]
    tw = tw[tw > 0]
    out["p_torso_cv"] = float(tw.std() / tw.mean()) if tw.size >= 3 else 0.0
    out["p_rows"] = float((wsum > 0).mean())
    legs = (h >= 0.2) & (h <= 0.6)
    runs = 0
    if legs.any():
        lr = ((h[legs] - 0.2) / cell).astype(np.int64)
        lo = np.zeros((int(lr.max()) + 1, nc), bool)
        lo[lr, ca[legs]] = True
        starts = lo[:, 0].astype(np.int64) + (lo[:, 1:] & ~lo[:, :-1]).sum(axis=1)
        runs = int(starts.max())
    out["p_leg_runs"] = float(runs)
    # the lower body, 0.3 to 0.9 m above the floor: legs (or a coat rack's pole, a plant's pot)
    low = (h >= 0.3) & (h < 0.9)
    lw = np.zeros(12)
    if low.any():
        lo2 = np.zeros((12, nc), bool)
        lo2[np.minimum(((h[low] - 0.3) / cell).astype(np.int64), 11), ca[low]] = True
        lw = lo2.sum(axis=1) * cell
    nz = lw[lw > 0]
    out["p_low_w"] = float(np.median(nz)) if nz.size else 0.0
    out["p_low_min"] = float(nz.min()) if nz.size else 0.0
    out["p_low_empty"] = float(np.mean(lw == 0))
    out["p_low_ratio"] = out["p_low_w"] / max(sh, cell)
    return out


def _below(x: float, hi: float, soft: float) -> float:
    return float(1.0 / (1.0 + np.exp(-(hi - x) / soft)))


def _above(x: float, lo: float, soft: float) -> float:
    return float(1.0 / (1.0 + np.exp(-(x - lo) / soft)))


def shape_score(features: dict[str, float], limits: ShapeConfig = ShapeConfig()) -> tuple[float, dict[str, float]]:
    """Confidence (0..1) that a sub-cluster is a person, and the score of each check.

    Each check is a logistic step at its limit (``limits.softness`` wide); the confidence is
    the smallest check score, so one clearly failed check rejects the candidate. A candidate is
    a person when the confidence is at least 0.5.

    Returns
    -------
    confidence : float
    checks : dict
        ``width``, ``depth``, ``head``, ``coverage``, ``spread``, ``points`` scores.
    """
    s = limits.softness
    r = features["range_m"]
    depth_lim = limits.depth_m + 3.0 * limits.sigma_z(r)
    checks = {
        "width": min(_above(features["width_m"], limits.width_m[0], s), _below(features["width_m"], limits.width_m[1], s)),
        "depth": _below(features["depth_m"], depth_lim, 2 * s),
        "head": min(
            _below(features["head_ratio"], limits.head_ratio, 0.04),
            _above(features["head_width_m"], limits.head_width_m[0], s / 2),
            _below(features["head_width_m"], limits.head_width_m[1], s / 2),
        ),
        "coverage": _above(features["coverage"], limits.coverage, 0.05),
        "spread": _below(features["spread_m"], limits.spread_m, s),
        "fill": _above(features["fill"], limits.fill, 0.04),
        "head_solid": min(
            _above(features["head_points"], limits.head_points, 1.0),
            _below(features["head_offset_m"], limits.head_offset_m, s),
        ),
        "points": _above(features["points"], limits.min_points, 5.0),
    }
    if "support" in features:
        checks["support"] = float(features["support"])
    return float(min(checks.values())), checks


#: Names of :func:`shape_score`'s checks, in order (``support`` last, when present).
SCORE_CHECKS: tuple[str, ...] = ("width", "depth", "head", "coverage", "spread", "fill", "head_solid", "points",
                                 "support")


#: The logistic steps of :func:`shape_score`: (measure, True for a lower limit), in the order
#: :func:`pointloc.humans.kernels.score_minima` reads them.
SCORE_STEPS: tuple[tuple[str, bool], ...] = (
    ("width_m", True), ("width_m", False), ("depth_m", False), ("head_ratio", False), ("head_width_m", True),
    ("head_width_m", False), ("coverage", True), ("spread_m", False), ("fill", True), ("head_points", True),
    ("head_offset_m", False), ("points", True))


def shape_score_matrix(M: NDArray[np.float64], where: dict[str, int],
                       limits: ShapeConfig = ShapeConfig()) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """:func:`shape_score` of many candidates with their measures as the columns of one array,
    ``support`` included (the same values as :func:`shape_score_columns`: every logistic step
    ``1 / (1 + exp(-(x - lo) / soft))`` or ``1 / (1 + exp(-(hi - x) / soft))`` element-wise,
    taken for all steps at once, and Python's minima).

    Parameters
    ----------
    M : (G, K) float64
        The candidates' measures.
    where : dict
        Column of each measure in ``M``.
    limits : ShapeConfig

    Returns
    -------
    checks : (G, 9) float64
        The check scores, :data:`SCORE_CHECKS` order.
    confidence : (G,) float64
    """
    from .kernels import score_minima

    s = limits.softness
    lims = [limits.width_m[0], limits.width_m[1], 0.0, limits.head_ratio, limits.head_width_m[0],
            limits.head_width_m[1], limits.coverage, limits.spread_m, limits.fill, limits.head_points,
            limits.head_offset_m, limits.min_points]
    soft = np.array([s, s, 2 * s, 0.04, s / 2, s / 2, 0.05, s, 0.04, 1.0, s, 5.0])
    lower = np.array([lo for _, lo in SCORE_STEPS])
    X = M.take([where[k] for k, _ in SCORE_STEPS], axis=1)
    r = M[:, where["range_m"]]
    L = np.empty_like(X)
    L[:] = np.array(lims, np.float64)
    L[:, 2] = limits.depth_m + 3.0 * limits.sigma_z(r)
    A = np.where(lower, X, L)
    B = np.where(lower, L, X)
    with np.errstate(over="ignore"):
        E = 1.0 / (1.0 + np.exp(-(A - B) / soft))
    checks, conf = score_minima(E, np.ascontiguousarray(M[:, where["support"]]))
    return checks, conf


def hog_box(
    points: ArrayLike, intrinsics: Any, shape: tuple[int, int], margin: float = 0.15
) -> tuple[int, int, int, int] | None:
    """Image box (x, y, w, h) of a cluster's projection, grown by ``margin`` on each side.

    Parameters
    ----------
    points : (N, 3) float array
        Camera frame, metres.
    intrinsics : DepthIntrinsics or (fx, fy, cx, cy)
        Of the (registered) colour image.
    shape : (H, W)
        Image size.

    Returns
    -------
    tuple or None
        None when the box is empty or outside the image.
    """
    from .stages import as_intrinsics

    fx, fy, cx, cy = as_intrinsics(intrinsics)
    p = np.asarray(points, dtype=np.float64)
    p = p[p[:, 2] > 1e-3]
    if len(p) == 0:
        return None
    u = fx * p[:, 0] / p[:, 2] + cx
    v = fy * p[:, 1] / p[:, 2] + cy
    x0, x1, y0, y1 = u.min(), u.max(), v.min(), v.max()
    mw, mh = margin * (x1 - x0 + 1), margin * (y1 - y0 + 1)
    h, w = shape
    x0, x1 = max(0, int(np.floor(x0 - mw))), min(w, int(np.ceil(x1 + mw)) + 1)
    y0, y1 = max(0, int(np.floor(y0 - mh))), min(h, int(np.ceil(y1 + mh)) + 1)
    if x1 - x0 < 4 or y1 - y0 < 8:
        return None
    return x0, y0, x1 - x0, y1 - y0


_HOG: dict[str, Any] = {}


def _hog() -> Any:
    import cv2

    if "hog" not in _HOG:
        hog = cv2.HOGDescriptor()
        hog.setSVMDetector(cv2.HOGDescriptor_getDefaultPeopleDetector())
        _HOG["hog"] = hog
        _HOG["svm"] = np.asarray(cv2.HOGDescriptor_getDefaultPeopleDetector(), np.float64).ravel()
    return _HOG["hog"]


def hog_score(color: NDArray[np.uint8], box: tuple[int, int, int, int]) -> float:
    """Best HOG people-detector SVM score over a few windows fitted to ``box``.

    The crop is resized so that the box's height fills the 128-pixel detection window's
    96-pixel person height (Dalal and Triggs' layout), padded to at least 64x128, and the
    linear SVM's decision value is evaluated at window positions across it; positive values
    mean "person" for OpenCV's default detector.

    Parameters
    ----------
    color : (H, W, 3) uint8
        RGB image registered to the depth frame.
    box : (x, y, w, h)
        Pixels.

    Returns
    -------
    float
        The largest SVM score (-inf when the box is empty).
    """
    import cv2

    hog = _hog()
    svm = _HOG["svm"]
    x, y, w, h = box
    crop = np.ascontiguousarray(color[y : y + h, x : x + w])
    if crop.size == 0:
        return float("-inf")
    gray = cv2.cvtColor(crop, cv2.COLOR_RGB2GRAY)
    scale = 112.0 / max(h, 1)
    nw = max(64, int(round(w * scale)))
    gray = cv2.resize(gray, (nw, 112), interpolation=cv2.INTER_AREA if scale < 1 else cv2.INTER_LINEAR)
    pad_x = max(0, 64 + 16 - nw) // 2 + 8
    gray = cv2.copyMakeBorder(gray, 8, 8, pad_x, pad_x, cv2.BORDER_REPLICATE)
    hh, ww = gray.shape
    best = float("-inf")
    for x0 in range(0, max(1, ww - 64 + 1), 8):
        for y0 in range(0, max(1, hh - 128 + 1), 8):
            win = gray[y0 : y0 + 128, x0 : x0 + 64]
            if win.shape != (128, 64):
                continue
            desc = hog.compute(win).ravel().astype(np.float64)
            best = max(best, float(desc @ svm[:-1] + svm[-1]))
    return best


# --------------------------------------------------------------------------------------------
# the head-and-shoulders profile at pixel resolution
# --------------------------------------------------------------------------------------------
#: Keys of :func:`image_profile` (all metres or ratios); -1 when the depth image is not known.
IMAGE_PROFILE_KEYS: tuple[str, ...] = (
    "i_head_w", "i_neck_w", "i_sh_w", "i_neck_ratio", "i_head_ratio", "i_top_w", "i_top_ratio",
    "i_head_h", "i_dx", "i_w40", "i_w55", "i_fill",
)


def image_profile(
    depth: NDArray[np.float32], intrinsics: tuple[float, float, float, float], head: ArrayLike,
    up: ArrayLike, tol_m: float = 0.3, sigma_z: float = 0.0, down_m: float = 0.6, step_m: float = 0.02,
) -> dict[str, float]:
    """Head, neck and shoulder widths of a candidate measured on the depth image itself.

    The 5 cm voxels blur a head (15 to 20 cm) into three or four cells; the depth image still
    resolves it (a pixel is 1.3 cm at 5 m on a D435). From the head-top point's pixel, rows
    are taken downwards over ``down_m`` (converted to pixels at the head's depth); in each row
    the run of pixels within ``tol_m + 3 sigma_z`` of the head's depth that contains the head's
    column (or its nearest pixel within a few) is the body's width there, in metres. The
    profile is sampled every ``step_m`` and summarised.

    Parameters
    ----------
    depth : (H, W) float32
        Metres, NaN unknown.
    intrinsics : (fx, fy, cx, cy)
        Pixels.
    head : (3,)
        Head-top point, camera frame, metres.
    up : (3,)
        The floor's unit normal (camera frame), to walk "down" the body.
    tol_m, sigma_z : float
        Depth tolerance of the body's pixels and the sensor's depth noise at the head, metres.
    down_m, step_m : float
        Length and step of the profile below the head top, metres.

    Returns
    -------
    dict
        ``i_head_w`` (widest row in the top 22 cm), ``i_neck_w`` (narrowest row between that
        and 35 cm), ``i_sh_w`` (widest row 25 to 55 cm below the top), ``i_neck_ratio``
        (neck / head), ``i_head_ratio`` (head / shoulders), ``i_top_w`` (width 4 cm below the
        top), ``i_top_ratio`` (top / head: a round head is well below 1, a box about 1),
        ``i_head_h`` (depth below the top of the widest head row), ``i_dx`` (sideways offset
        of the shoulders' centre from the head's, m), ``i_w40`` and ``i_w55`` (widths 40 and
        55 cm down), ``i_fill`` (fraction of rows with a run); -1 everywhere when the head's
        pixel has no depth near it.
    """
    fx, fy, cx, cy = intrinsics
    H, W = depth.shape
    hd = np.asarray(head, np.float64)
    n = np.asarray(up, np.float64)
    zt = float(hd[2])
    bad = {k: -1.0 for k in IMAGE_PROFILE_KEYS}
    if zt <= 0.1:
        return bad
    ks = np.arange(0.0, down_m + 1e-9, step_m)
    pts = hd[None, :] - ks[:, None] * n[None, :]
    zz = np.maximum(pts[:, 2], 0.1)
    us = fx * pts[:, 0] / zz + cx
    vs = np.round(fy * pts[:, 1] / zz + cy).astype(np.int64)
    ok = (vs >= 0) & (vs < H)
    half = int(np.ceil(0.45 * fx / zt))
    u0 = int(np.floor(us.min())) - half
    u1 = int(np.ceil(us.max())) + half + 1
    u0c, u1c = max(0, u0), min(W, u1)
    if u1c - u0c < 3 or not ok.any():
        return bad
    rows = depth[np.clip(vs, 0, H - 1), u0c:u1c]
    tol = tol_m + 3.0 * sigma_z
    with np.errstate(invalid="ignore"):
        m = np.abs(rows - zz[:, None]) < tol
    m[~ok] = False
    ncol = u1c - u0c
    col = np.clip(np.round(us).astype(np.int64) - u0c, 0, ncol - 1)
    # start at the nearest body pixel within a few pixels of the centre line
    reach = max(2, int(round(0.04 * fx / zt)))
    idx = np.arange(ncol)
    dist = np.where(m, np.abs(idx[None, :] - col[:, None]), ncol + 1)
    c0 = np.argmin(dist, axis=1)
    has = dist[np.arange(len(ks)), c0] <= reach
    # run containing c0: last False before it and first False after it
    fpos = np.where(~m, idx[None, :], -1)
    left = np.maximum.accumulate(fpos, axis=1)
    fpos2 = np.where(~m, idx[None, :], ncol)
    right = np.minimum.accumulate(fpos2[:, ::-1], axis=1)[:, ::-1]
    r = np.arange(len(ks))
    lft = left[r, c0] + 1
    rgt = right[r, c0] - 1
    wpx = np.where(has, rgt - lft + 1, 0)
    w = wpx * zz / fx
    cen = np.where(has, 0.5 * (lft + rgt) + u0c, np.nan)
    if not has[:4].any():
        return bad
    out: dict[str, float] = {}
    top_rows = ks <= 0.22
    kh = int(np.argmax(np.where(top_rows, w, -1.0)))
    hw = float(w[kh])
    neck_sel = (ks >= ks[kh]) & (ks <= 0.35)
    nw = float(w[neck_sel].min()) if neck_sel.any() else hw
    sh_sel = (ks >= 0.25) & (ks <= 0.55)
    sw = float(w[sh_sel].max()) if sh_sel.any() else hw
    out["i_head_w"] = hw
    out["i_neck_w"] = nw
    out["i_sh_w"] = sw
    out["i_neck_ratio"] = nw / max(hw, 1e-3)
    out["i_head_ratio"] = min(hw / max(sw, 1e-3), 5.0)
    k4 = int(np.argmin(np.abs(ks - 0.04)))
    out["i_top_w"] = float(w[k4])
    out["i_top_ratio"] = float(w[k4]) / max(hw, 1e-3)
    out["i_head_h"] = float(ks[kh])
    ch = cen[top_rows & has]
    cs = cen[sh_sel & has]
    out["i_dx"] = float(abs(np.mean(cs) - np.mean(ch)) * zt / fx) if ch.size and cs.size else 0.3
    out["i_w40"] = float(w[int(np.argmin(np.abs(ks - 0.40)))])
    out["i_w55"] = float(w[int(np.argmin(np.abs(ks - 0.55)))])
    out["i_fill"] = float(has.mean())
    return out


#: Keys of :func:`leg_profile`; -1 when the depth image is not known.
LEG_PROFILE_KEYS: tuple[str, ...] = ("i_leg_w", "i_leg_min", "i_leg_runs", "i_leg_fill", "i_leg_ratio")


def leg_profile(
    depth: NDArray[np.float32], intrinsics: tuple[float, float, float, float], base: ArrayLike, up: ArrayLike,
    half_m: float = 0.35, tol_m: float = 0.3, sigma_z: float = 0.0, low_m: float = 0.3, high_m: float = 0.9,
    step_m: float = 0.05, shoulder_w: float = -1.0,
) -> dict[str, float]:
    """The lower body on the depth image: legs, a pole, a pot or a box side.

    Image rows through the points ``base + k up`` for heights ``k`` from ``low_m`` to
    ``high_m`` (every ``step_m``) are taken ``half_m`` to either side of the candidate's axis;
    pixels within ``tol_m + 3 sigma_z`` of the axis point's depth belong to the candidate.

    Parameters
    ----------
    depth : (H, W) float32
        Metres, NaN unknown.
    intrinsics : (fx, fy, cx, cy)
    base : (3,)
        The candidate's centroid dropped onto the floor, camera frame, metres.
    up : (3,)
        The floor's unit normal.
    shoulder_w : float
        The candidate's shoulder width (m) for ``i_leg_ratio`` (-1: unknown).

    Returns
    -------
    dict
        ``i_leg_w`` (median over the rows of the candidate's pixels' total width, m),
        ``i_leg_min`` (the narrowest non-empty row, m), ``i_leg_runs`` (median number of
        separate runs at least 3 cm wide: two legs, one pole), ``i_leg_fill`` (fraction of
        rows holding the candidate) and ``i_leg_ratio`` (``i_leg_w`` over ``shoulder_w``).
    """
    fx, fy, cx, cy = intrinsics
    H, W = depth.shape
    b = np.asarray(base, np.float64)
    n = np.asarray(up, np.float64)
    bad = {k: -1.0 for k in LEG_PROFILE_KEYS}
    ks = np.arange(low_m, high_m + 1e-9, step_m)
    pts = b[None, :] + ks[:, None] * n[None, :]
    zz = pts[:, 2]
    if zz.min() <= 0.1:
        return bad
    us = fx * pts[:, 0] / zz + cx
    vs = np.round(fy * pts[:, 1] / zz + cy).astype(np.int64)
    ok = (vs >= 0) & (vs < H)
    if not ok.any():
        return bad
    zm = float(zz.mean())
    half = int(np.ceil(half_m * fx / zm))
    u0 = max(0, int(np.floor(us.min())) - half)
    u1 = min(W, int(np.ceil(us.max())) + half + 1)
    if u1 - u0 < 3:
        return bad
    rows = depth[np.clip(vs[ok], 0, H - 1), u0:u1]
    zr = zz[ok]
    with np.errstate(invalid="ignore"):
        m = np.abs(rows - zr[:, None]) < tol_m + 3.0 * sigma_z
    idx = np.arange(u0, u1)
    m &= np.abs(idx[None, :] - us[ok][:, None]) <= half
    px_m = zr / fx
    wsum = m.sum(axis=1) * px_m
    # runs of body pixels per row (starts and ends pair up in raster order); count those at
    # least 3 cm wide
    starts = m.copy()
    starts[:, 1:] &= ~m[:, :-1]
    ends = m.copy()
    ends[:, :-1] &= ~m[:, 1:]
    sr, sc = np.nonzero(starts)
    _, ec = np.nonzero(ends)
    minpx = np.maximum(1.0, np.round(0.03 / px_m))
    wide = (ec - sc + 1) >= minpx[sr]
    runs = np.bincount(sr[wide], minlength=len(zr)).astype(np.float64)
    fill = wsum > 0
    return {
        "i_leg_w": float(np.median(wsum)),
        "i_leg_min": float(wsum[fill].min()) if fill.any() else 0.0,
        "i_leg_runs": float(np.median(runs)),
        "i_leg_fill": float(fill.mean()),
        "i_leg_ratio": float(np.median(wsum)) / shoulder_w if shoulder_w > 0 else -1.0,
    }


#: Inputs of the boosted-trees model (``pointloc/humans/models/people.json``): the
#: :func:`shape_features` measures, the detector's ``support``, the voxel silhouette profile
#: (:data:`PROFILE_KEYS`) and the depth-image profiles (:func:`image_profile`, :func:`leg_profile`).
PEOPLE_INPUTS: tuple[str, ...] = (
    "height_m", "width_m", "depth_m", "head_width_m", "shoulder_width_m", "head_ratio", "coverage",
    "spread_m", "fill", "low_m", "top_ratio", "leg_ratio", "leg_width_m", "head_points",
    "head_offset_m", "range_m", "points", "support",
) + PROFILE_KEYS + IMAGE_PROFILE_KEYS + LEG_PROFILE_KEYS


# --------------------------------------------------------------------------------------------
# all candidates of a frame at once (the numba path)
# --------------------------------------------------------------------------------------------
def shape_feature_matrix(
    points: list[NDArray[np.float32]], heads: list[ArrayLike], floor: Plane, voxel_m: float = REPORT_PARAMS.voxel_m,
    config: ShapeConfig = DEFAULT_SHAPE,
) -> tuple[tuple[str, ...], NDArray[np.float64]] | None:
    """:func:`shape_features` of a frame's candidates by the numba kernels, as one array
    (keys, (G, K) float64) with row ``i`` holding candidate ``i``'s measures.

    The per-candidate axes (centroid, range, across and along coordinates) come from
    :func:`pointloc.humans.kernels.shape_axes`, the measures from
    :func:`~pointloc.humans.kernels.shape_matrix`. Returns None when there are no candidates or
    a candidate is outside the kernels' case (no points, or a head top below 1.2 m, where the
    profile grid has fewer rows): the caller then measures with :func:`shape_features`.
    """
    from .kernels import PROFILE_GROUP_COLUMNS, shape_axes, shape_matrix

    G = len(points)
    if G == 0:
        return None
    cell = voxel_m
    rows_full = int(1.2 / cell) + 1
    c = floor.coefficients
    top = np.asarray(heads, np.float64).reshape(G, 3) @ c[:3] + c[3]
    cnt = np.array([len(pt) for pt in points], np.int64)
    if cnt.min() == 0 or not bool(np.all(np.trunc(np.minimum(top, 1.2) / cell).astype(np.int64) + 1 == rows_full)):
        return None
    starts = np.zeros(G, np.int64)
    np.cumsum(cnt[:-1], out=starts[1:])
    P = (np.concatenate(points) if G > 1 else np.asarray(points[0])).astype(np.float64, copy=False)
    F = P @ floor_basis(floor).T
    h = P @ c[:3] + c[3]
    across, along, rs = shape_axes(F, starts, cnt)
    # one sort of all candidates' across values, split by candidate in shape_matrix (ties in
    # any order: the measures use the sorted values only)
    M, sq = shape_matrix(h, across, along, np.argsort(across), starts, cnt, top, rs, float(cell), rows_full,
                         config.bands())
    M[:, 7] = np.sqrt(np.add.reduceat(sq, starts) / cnt.astype(np.float64))
    return _BATCH_KEYS + PROFILE_GROUP_COLUMNS, M


#: The first keys of a :func:`shape_features` dict (the profile keys follow).
_BATCH_KEYS: tuple[str, ...] = ("height_m", "width_m", "depth_m", "head_width_m", "shoulder_width_m", "head_ratio",
                                "coverage", "spread_m", "fill", "low_m", "top_ratio", "leg_ratio", "leg_width_m",
                                "head_points", "head_offset_m", "range_m", "points")
