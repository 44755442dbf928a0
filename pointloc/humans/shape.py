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

from dataclasses import dataclass
from operator import itemgetter
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .stages import Plane, floor_basis, height_above

__all__ = [
    "ShapeLimits", "shape_features", "shape_score", "shape_score_batch", "shape_score_columns", "shape_score_matrix", "SCORE_CHECKS", "SCORE_STEPS", "hog_box", "hog_score", "MODEL_INPUTS",
    "model_inputs", "quadratic_terms", "HOG_INPUT", "PROFILE_KEYS", "IMAGE_PROFILE_KEYS", "LEG_PROFILE_KEYS",
    "PEOPLE_INPUTS", "image_profile", "leg_profile", "shape_features_batch", "shape_feature_matrix", "image_profile_batch", "leg_profile_batch", "ShapeModel", "train_shape_model", "DEFAULT_MODEL", "REPORT_MODEL", "HOG_MODEL",
]


@dataclass(frozen=True)
class ShapeLimits:
    """Ranges of the shape checks (ours; metres).

    ``disparity_sigma_px`` and ``fb_px_m`` (focal length times baseline) model the depth noise
    ``sigma_z = r^2 sigma_d / (f b)`` that stretches people along the view (D435: 0.08 px and
    383 px x 0.05 m).
    """

    width_m: tuple[float, float] = (0.22, 0.85)
    depth_m: float = 0.55
    head_ratio: float = 0.78
    head_width_m: tuple[float, float] = (0.10, 0.40)
    coverage: float = 0.55
    spread_m: float = 0.40
    fill: float = 0.6
    head_points: int = 6
    head_offset_m: float = 0.2
    min_points: int = 40
    gate_head_ratio: float = 1.25
    gate_width_m: float = 0.12
    gate_head_width_m: float = 0.42
    gate_top_ratio: float = 0.98
    support_height_m: float = 0.5
    occluder_gap_m: float = 0.25
    softness: float = 0.04
    disparity_sigma_px: float = 0.08
    fb_px_m: float = 383.0 * 0.05

    def sigma_z(self, r: Any) -> Any:
        """Depth noise (m) at range ``r`` (m): a float, or element-wise for an array of ranges."""
        return r * r * self.disparity_sigma_px / self.fb_px_m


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
    points: ArrayLike, floor: ArrayLike | Plane, head: ArrayLike | None = None, voxel_m: float = 0.05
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
    torso = (h >= 0.45 * top) & (h <= 0.8 * top)
    if torso.sum() < 5:
        torso = np.ones(n, bool)
    width = _extent(across[torso]) + voxel_m
    depth = _extent(along[torso])
    head_band = h >= top - 0.18
    sh_band = (h >= top - 0.45) & (h <= top - 0.28)
    head_w = _extent(across[head_band], 0, 100) + voxel_m
    sh_w = _extent(across[sh_band], 0, 100) + voxel_m if sh_band.any() else head_w
    lo = min(0.5, 0.3 * top)
    slices = np.arange(lo, top, 0.10)
    occ = np.zeros(slices.size, bool)
    if slices.size:
        k = np.floor((h[h >= lo] - lo) / 0.10).astype(np.int64)
        k = k[(k >= 0) & (k < slices.size)]
        occ[k] = True
    # fill: occupied (across, height) cells of the torso's bounding rectangle
    if torso.sum() >= 5:
        a0, a1 = percentiles(across[torso], (10.0, 90.0))
        tb = torso & (across >= a0) & (across <= a1)
        ca = np.floor((across[tb] - a0) / voxel_m).astype(np.int64)
        ch = np.floor((h[tb] - 0.45 * top) / voxel_m).astype(np.int64)
        na = max(1, int(np.floor((a1 - a0) / voxel_m)) + 1)
        nh = max(1, int(np.floor(0.35 * top / voxel_m)) + 1)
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

    top_w = band_width(top - 0.06, top)
    cap_w = band_width(top - 0.22, top - 0.10)
    leg_w = band_width(0.25, 0.55)
    torso_w = band_width(0.45 * top, 0.8 * top)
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


def shape_score(features: dict[str, float], limits: ShapeLimits = ShapeLimits()) -> tuple[float, dict[str, float]]:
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


def _first_min(cols: list[NDArray[np.float64]]) -> NDArray[np.float64]:
    """Element-wise ``min(c0, c1, ...)`` with Python's rule (a later value only when smaller)."""
    m = cols[0]
    for c in cols[1:]:
        m = np.where(c < m, c, m)
    return m


def shape_score_batch(features: list[dict[str, float]],
                      limits: ShapeLimits = ShapeLimits()) -> list[tuple[float, dict[str, float]]]:
    """:func:`shape_score` of many candidates at once (the same values).

    Each check's logistic steps are taken on arrays of the candidates' measures (the same
    float64 operations in the same order, ``np.exp`` element-wise); the minima follow
    Python's ``min`` (the first of the smallest, a NaN only where it comes first).

    Parameters
    ----------
    features : list of dict
        Each candidate's measures (the keys :func:`shape_score` reads; ``support`` in all of
        them or in none).
    limits : ShapeLimits

    Returns
    -------
    list of (float, dict)
        :func:`shape_score`'s confidence and check scores per candidate.
    """
    n = len(features)
    if n == 0:
        return []
    if len({"support" in f for f in features}) > 1:
        return [shape_score(f, limits) for f in features]

    names_in = ["range_m", "width_m", "head_width_m", "depth_m", "head_ratio", "coverage", "spread_m", "fill",
                "head_points", "head_offset_m", "points"] + (["support"] if "support" in features[0] else [])
    get = itemgetter(*names_in)
    cols = np.array([get(f) for f in features], np.float64).reshape(n, len(names_in)).T
    conf, names, checks = shape_score_columns(lambda key: cols[names_in.index(key)], "support" in features[0], limits)
    rows = np.stack(checks, axis=1).tolist()
    return [(c, dict(zip(names, row))) for c, row in zip(conf.tolist(), rows)]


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
                       limits: ShapeLimits = ShapeLimits()) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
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
    limits : ShapeLimits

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


def shape_score_columns(col: Any, support: bool, limits: ShapeLimits = ShapeLimits()) -> tuple[
        NDArray[np.float64], tuple[str, ...], list[NDArray[np.float64]]]:
    """:func:`shape_score` of many candidates from their measures as columns (the arithmetic of
    :func:`shape_score_batch`, which calls this).

    Parameters
    ----------
    col : callable
        ``col(key)`` -> (G,) float64 array of a measure (the keys :func:`shape_score` reads).
    support : bool
        The measures include ``support`` (then it is the last check).
    limits : ShapeLimits

    Returns
    -------
    confidence : (G,) float64
    names : tuple of str
        The checks, :data:`SCORE_CHECKS` order.
    checks : list of (G,) float64
        Each check's scores.
    """
    def above(x: NDArray[np.float64], lo: float, soft: float) -> NDArray[np.float64]:
        return 1.0 / (1.0 + np.exp(-(x - lo) / soft))

    def below(x: NDArray[np.float64], hi: float, soft: float) -> NDArray[np.float64]:
        return 1.0 / (1.0 + np.exp(-(hi - x) / soft))

    s = limits.softness
    r = col("range_m")
    depth_lim = limits.depth_m + 3.0 * limits.sigma_z(r)
    w, hw = col("width_m"), col("head_width_m")
    with np.errstate(over="ignore"):
        checks = {
            "width": _first_min([above(w, limits.width_m[0], s), below(w, limits.width_m[1], s)]),
            "depth": 1.0 / (1.0 + np.exp(-(depth_lim - col("depth_m")) / (2 * s))),
            "head": _first_min([below(col("head_ratio"), limits.head_ratio, 0.04),
                                above(hw, limits.head_width_m[0], s / 2), below(hw, limits.head_width_m[1], s / 2)]),
            "coverage": above(col("coverage"), limits.coverage, 0.05),
            "spread": below(col("spread_m"), limits.spread_m, s),
            "fill": above(col("fill"), limits.fill, 0.04),
            "head_solid": _first_min([above(col("head_points"), limits.head_points, 1.0),
                                      below(col("head_offset_m"), limits.head_offset_m, s)]),
            "points": above(col("points"), limits.min_points, 5.0),
        }
    if support:
        checks["support"] = col("support")
    vals = list(checks.values())
    return _first_min(vals), tuple(checks), vals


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
# learned combination of the shape measures
# --------------------------------------------------------------------------------------------
#: Names of the model's inputs (derived from :func:`shape_features`), in order.
MODEL_INPUTS: tuple[str, ...] = (
    "head_ratio", "head_width_m", "shoulder_width_m", "width_m", "excess_depth_m", "coverage",
    "spread_m", "fill", "head_offset_m", "low_m", "support", "height_m", "log_points",
    "head_share", "range_m", "top_ratio", "leg_ratio", "leg_width_m",
)


#: Optional extra input: the HOG people detector's SVM score (clipped to [-3, 3]; -3 when the
#: candidate has no image box), used by models trained with it.
HOG_INPUT = "hog_score"


def model_inputs(features: dict[str, float], limits: ShapeLimits = ShapeLimits(),
                 inputs: tuple[str, ...] = MODEL_INPUTS) -> NDArray[np.float64]:
    """The shape measures as a model's input vector, in the order of ``inputs``
    (:data:`MODEL_INPUTS`, optionally followed by :data:`HOG_INPUT`)."""
    f = features
    r = f["range_m"]
    hog = float(f.get("hog_score", -3.0))
    vals = {
        "head_ratio": min(f["head_ratio"], 3.0),
        "head_width_m": f["head_width_m"],
        "shoulder_width_m": f["shoulder_width_m"],
        "width_m": f["width_m"],
        "excess_depth_m": f["depth_m"] - 3.0 * limits.sigma_z(r),
        "coverage": f["coverage"],
        "spread_m": f["spread_m"],
        "fill": f["fill"],
        "head_offset_m": f["head_offset_m"],
        "low_m": f["low_m"],
        "support": f.get("support", 1.0),
        "height_m": f["height_m"],
        "log_points": float(np.log(max(f["points"], 1.0))),
        "head_share": f["head_points"] / max(f["points"], 1.0),
        "range_m": r,
        "top_ratio": min(f["top_ratio"], 2.0),
        "leg_ratio": min(f["leg_ratio"], 3.0),
        "leg_width_m": f["leg_width_m"],
        HOG_INPUT: float(np.clip(hog, -3.0, 3.0)) if np.isfinite(hog) else -3.0,
    }
    return np.array([vals[k] for k in inputs])


@dataclass(frozen=True)
class ShapeModel:
    """Logistic model on standardised shape measures: ``p = 1 / (1 + exp(-(w . (x - mu) / s + b)))``.

    Attributes
    ----------
    weights : tuple of float
        One per :data:`MODEL_INPUTS` entry.
    bias : float
    mean, scale : tuple of float
        Standardisation of the inputs.
    inputs : tuple of str
        Input names (:func:`model_inputs`).
    quadratic : bool
        The standardised inputs are followed by all their pairwise products and squares
        (:func:`quadratic_terms`) before the weights apply.
    """

    weights: tuple[float, ...]
    bias: float
    mean: tuple[float, ...]
    scale: tuple[float, ...]
    inputs: tuple[str, ...] = MODEL_INPUTS
    quadratic: bool = False

    @property
    def uses_hog(self) -> bool:
        """The model takes the HOG score as an input."""
        return HOG_INPUT in self.inputs

    def probability(self, features: dict[str, float], limits: ShapeLimits = ShapeLimits()) -> float:
        """Probability (0..1) that the candidate is a person."""
        x = (model_inputs(features, limits, self.inputs) - np.asarray(self.mean)) / np.asarray(self.scale)
        if self.quadratic:
            x = quadratic_terms(x[None])[0]
        z = float(x @ np.asarray(self.weights) + self.bias)
        return float(1.0 / (1.0 + np.exp(-np.clip(z, -50, 50))))


_TRIU: dict[int, tuple[NDArray[np.int64], NDArray[np.int64]]] = {}


def quadratic_terms(Z: NDArray[np.float64]) -> NDArray[np.float64]:
    """``Z`` (N, K) followed by its K (K + 1) / 2 products ``Z_i Z_j`` (i <= j), (N, K + K(K+1)/2)."""
    k = Z.shape[1]
    iu = _TRIU.get(k)
    if iu is None:
        iu = _TRIU[k] = np.triu_indices(k)
    return np.concatenate([Z, (Z[:, :, None] * Z[:, None, :])[:, iu[0], iu[1]]], axis=1)


def train_shape_model(
    features: list[dict[str, float]], labels: ArrayLike, l2: float = 1.0, limits: ShapeLimits = ShapeLimits(),
    inputs: tuple[str, ...] = MODEL_INPUTS, quadratic: bool = False,
) -> ShapeModel:
    """Fit a :class:`ShapeModel` by L2-regularised logistic regression (scipy's L-BFGS).

    Parameters
    ----------
    features : list of dict
        :func:`shape_features` of candidates (with ``support`` from the detector).
    labels : (N,) array of 0/1
        1 = the candidate is a person.
    l2 : float
        Ridge penalty on the standardised weights.
    inputs : tuple of str
        Input names (add :data:`HOG_INPUT` for a model that uses the colour check).
    quadratic : bool
        Also use the pairwise products of the standardised inputs (:func:`quadratic_terms`).
    """
    from scipy.optimize import minimize

    X = np.array([model_inputs(f, limits, inputs) for f in features], float)
    y = np.asarray(labels, float).ravel()
    if X.shape[0] != y.size or y.size < 4 or len(set(y.tolist())) < 2:
        from ..errors import InputError

        raise InputError("training needs at least 4 candidates of both classes")
    mu = X.mean(axis=0)
    sd = X.std(axis=0)
    sd[sd < 1e-9] = 1.0
    Z = (X - mu) / sd
    if quadratic:
        Z = quadratic_terms(Z)

    def loss(theta: NDArray[np.float64]) -> tuple[float, NDArray[np.float64]]:
        w, b = theta[:-1], theta[-1]
        z = Z @ w + b
        p = 1.0 / (1.0 + np.exp(-z))
        eps = 1e-12
        val = -np.mean(y * np.log(p + eps) + (1 - y) * np.log(1 - p + eps)) + l2 * (w @ w) / (2 * y.size)
        g = p - y
        grad = np.r_[Z.T @ g / y.size + l2 * w / y.size, g.mean()]
        return float(val), grad

    res = minimize(loss, np.zeros(Z.shape[1] + 1), jac=True, method="L-BFGS-B")
    w = res.x
    return ShapeModel(tuple(float(v) for v in w[:-1]), float(w[-1]), tuple(float(v) for v in mu),
                      tuple(float(v) for v in sd), tuple(inputs), bool(quadratic))


#: The first engineer's model for the report's 3D chain (``method="report"``), trained by :func:`train_shape_model` (``l2=1``) on the candidates of
#: studio ``people`` frames of seeds 100 to 199 (labels from the scenes' truth: a candidate is a
#: person when it is the nearest candidate to a true person, within 0.4 m). The bundled
#: ``people-d435`` dataset and the tests use other seeds.
REPORT_MODEL = ShapeModel(
    weights=(
        0.49021, -3.0077, 0.68877, 0.36486, 0.60665, 0.56403, 0.37113, -0.20215, 0.40373,
        0.73186, 0.91318, -0.56851, 0.68787, 0.085895, -0.12148, -0.20901, -0.12537, 0.54214
    ),
    bias=-0.10255,
    mean=(
        0.89777, 0.32364, 0.40713, 0.40376, 0.20365, 0.94036, 0.10982, 0.76308, 0.052168,
        0.28683, 0.92857, 1.73, 6.1988, 0.14342, 3.8226, 0.86927, 0.77769, 0.34092
    ),
    scale=(
        0.5455, 0.15943, 0.17352, 0.15952, 0.22072, 0.15986, 0.041436, 0.25682, 0.054968,
        0.29884, 0.25754, 0.18484, 0.82404, 0.15132, 1.662, 0.32022, 0.30401, 0.17534
    ),
)

#: The default model (``method="grid"``): :func:`train_shape_model` with ``quadratic=True``
#: and ``l2=10`` (chosen by two-fold cross-validation on the training frames, split by seed
#: parity) on the 2,608 candidates (856 people) of the grid chain in 328 single studio
#: ``people`` D435 frames, seeds 300-369 and 1000-1257 (labels from the scenes' truth: a
#: candidate is a person when it is the nearest candidate to a true person, within 0.4 m). The
#: bundled ``people-d435`` dataset (seed 0 sequences) and the fresh-seed test sets of the
#: notebook and the chapter (seeds 400-439) are disjoint from these.
DEFAULT_MODEL = ShapeModel(
    weights=(
        -0.914266, -1.19024, 0.16796, 0.425696, 0.533302, 0.0408261, -0.0282153, -0.250205,
        0.646864, 0.114912, 0.0414921, -1.3537, 0.267849, -0.356445, -0.284188, 0.0789819,
        -0.353003, 0.555419, 0.0872795, 0.162397, -0.125097, 0.103782, -0.0185802, 0.142648,
        -0.0839989, -0.167786, -0.266206, -0.011703, 0.00186665, -0.165226, -0.0208275, 0.00225921,
        0.0208452, 0.0417095, 0.145101, -0.206487, -0.18155, -0.0739592, 0.253498, -0.12204,
        0.177644, -0.0441811, 0.125097, 0.63674, 0.187986, 0.231594, 0.0668111, -0.651698,
        -0.495333, 0.152305, -0.556844, 0.0509429, 0.0762207, -0.0782785, 0.100283, -0.500451,
        0.133974, 0.0407735, -0.0366102, -0.231823, 0.0261721, -0.0310614, 0.366047, -0.221428,
        -0.434931, 0.0793773, 0.0790954, 0.0122825, 0.189514, 0.0725458, -0.0239723, -0.0267884,
        0.00635929, -0.0962643, -0.379256, 0.12958, -0.284246, 0.167592, 0.228244, 0.119598,
        -0.0686888, 0.106951, 0.0405934, 0.0252675, -0.155631, -0.00801737, 0.340571, 0.302046,
        0.0214522, 0.150425, 0.00690259, 0.0900217, 0.317838, -0.103755, -0.075542, 0.0516451,
        -0.100342, 0.137051, 0.0274043, 0.0945219, -0.0318519, -0.0318903, -0.145978, -0.11309,
        0.0348276, 0.223449, -0.0293971, -0.183685, -0.0942851, -0.110897, 0.13102, -0.0806957,
        0.136084, -0.451636, 0.125461, 0.0373078, 0.072182, 0.0718296, 0.0744604, 0.121646,
        -0.00153577, 0.0879148, 0.0465416, 0.240414, -0.148899, 0.229179, 0.0506917, -0.250996,
        -0.353107, -0.203046, 0.489558, 0.0796948, -0.112944, 0.098585, -0.134285, -0.0638492,
        0.0993425, 0.0117318, -0.0506249, 0.309578, -0.112934, 0.236132, -0.0636736, 0.268373,
        -0.266301, 0.309213, -0.204967, -0.186444, 0.187869, -0.364716, -0.0982568, 0.0227206,
        -0.257121, -0.083234, 0.0533938, 0.311075, -0.212744, -0.109246, -0.0358086, -0.226829,
        -0.0432415, -0.762239, -0.496186, 0.0373803, 0.327924, 0.0491935, 0.0683681, 0.326418,
        -0.703825, -0.264691, 0.219053, -0.0814145, 0.138077, -0.0971782, -0.335459, 0.31283,
        -0.111603, -0.0677824, -0.271286, 0.0657326, 0.312199, -0.116218, -0.110864, -0.15076,
        0.0565994, -0.0688271, 0.10508, -0.107286, -0.174432,
    ),
    bias=-0.184242,
    mean=(
        1.00896, 0.275012, 0.320215, 0.334811, 0.118026, 0.883765, 0.0939872, 0.667003,
        0.0491992, 0.41801, 0.851227, 1.79692, 5.66789, 0.173415, 4.17399, 0.904194,
        0.793523, 0.285822,
    ),
    scale=(
        0.592503, 0.140284, 0.167748, 0.154604, 0.217484, 0.212692, 0.0416354, 0.290634,
        0.0536861, 0.439064, 0.355865, 0.24156, 0.87716, 0.172177, 1.70321, 0.371159,
        0.352439, 0.146341,
    ),
    inputs=MODEL_INPUTS,
    quadratic=True,
)

#: The same training with the HOG score as one more input (``use_hog=True``).
HOG_MODEL = ShapeModel(
    weights=(
        -0.939222, -1.18774, 0.190345, 0.322879, 0.479533, 0.0187729, -0.0588253, -0.23292,
        0.615777, 0.0747721, 0.0448908, -1.25136, 0.249282, -0.267214, -0.333906, 0.0454074,
        -0.331726, 0.433429, 0.498401, 0.0872496, 0.168967, -0.129828, 0.116125, 0.029932,
        0.14814, -0.0729905, -0.159469, -0.268163, -0.027346, -0.034207, -0.106648, -0.0525927,
        0.00965703, 0.0207816, 0.0242178, 0.154635, -0.190003, 0.0763055, -0.166933, -0.12745,
        0.24341, -0.158203, 0.141907, -0.00785693, 0.148384, 0.608179, 0.185858, 0.229585,
        0.104929, -0.627491, -0.397587, 0.12549, -0.575742, 0.0649005, -0.000856592, 0.0675046,
        -0.10465, 0.177375, -0.486804, 0.129504, 0.0867386, -0.0219804, -0.229847, -0.0144849,
        -0.0131534, 0.363693, -0.161971, -0.403669, 0.073324, 0.0437826, 0.00695349, 0.134663,
        -0.093191, 0.0151207, -0.0134657, -0.0483075, 0.0115851, -0.0641285, -0.353256, 0.161019,
        -0.329987, 0.208295, 0.206378, 0.13235, -0.122874, 0.0707441, 0.0869142, -0.00478385,
        0.160924, -0.141782, 0.0018676, 0.358701, 0.284354, 0.0309479, 0.14858, -0.00683909,
        0.0970014, 0.29616, -0.0935241, -0.0958458, 0.0210767, -0.11468, 0.115631, -0.0396883,
        0.0165745, 0.108585, -0.0273205, -0.0113073, -0.0861754, -0.0793566, 0.0415341, 0.202935,
        -0.0135693, -0.168563, -0.147161, -0.0287787, 0.0838803, -0.0271643, -0.0775122, 0.237227,
        -0.523147, 0.145224, 0.00132723, 0.108193, 0.0369445, 0.045779, 0.030648, 0.0178497,
        0.0995028, 0.00574108, -0.193188, 0.275918, -0.17766, 0.236105, 0.0281762, -0.301411,
        -0.358722, -0.193266, 0.470001, 0.106343, -0.120401, 0.102884, -0.197666, -0.120713,
        -0.0539141, 0.112707, -0.0445432, -0.0547598, 0.30873, -0.119781, 0.17986, -0.0649858,
        0.315682, 0.150312, -0.272934, 0.26409, -0.160962, -0.185929, 0.169995, -0.38371,
        -0.134219, 0.0109923, -0.194185, -0.121639, -0.0915469, 0.0496527, 0.310782, -0.165085,
        -0.139842, -0.0521729, -0.185666, -0.0485938, 0.250335, -0.774068, -0.454542, -0.0152281,
        0.351078, 0.101758, 0.093755, 0.352624, -0.153173, -0.632023, -0.230833, 0.178429,
        -0.183538, 0.12868, -0.117764, -0.243953, -0.283636, 0.298678, -0.13947, -0.0765882,
        -0.226459, -0.137131, 0.082473, 0.287253, -0.133405, -0.165277, 0.297717, -0.157641,
        0.0486078, -0.0451225, 0.160192, 0.093091, -0.143177, -0.124828, -0.206313, 0.561433,
        -0.0119654,
    ),
    bias=-0.175311,
    mean=(
        1.00896, 0.275012, 0.320215, 0.334811, 0.118026, 0.883765, 0.0939872, 0.667003,
        0.0491992, 0.41801, 0.851227, 1.79692, 5.66789, 0.173415, 4.17399, 0.904194,
        0.793523, 0.285822, -1.47066,
    ),
    scale=(
        0.592503, 0.140284, 0.167748, 0.154604, 0.217484, 0.212692, 0.0416354, 0.290634,
        0.0536861, 0.439064, 0.355865, 0.24156, 0.87716, 0.172177, 1.70321, 0.371159,
        0.352439, 0.146341, 0.940568,
    ),
    inputs=MODEL_INPUTS + (HOG_INPUT,),
    quadratic=True,
)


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


#: Inputs of the boosted-trees model (:data:`pointloc.humans.people_model.PEOPLE_MODEL`): the
#: :func:`shape_features` measures, the detector's ``support``, the voxel silhouette profile
#: (:data:`PROFILE_KEYS`) and the depth-image profiles (:func:`image_profile`, :func:`leg_profile`).
PEOPLE_INPUTS: tuple[str, ...] = (
    "height_m", "width_m", "depth_m", "head_width_m", "shoulder_width_m", "head_ratio", "coverage",
    "spread_m", "fill", "low_m", "top_ratio", "leg_ratio", "leg_width_m", "head_points",
    "head_offset_m", "range_m", "points", "support",
) + PROFILE_KEYS + IMAGE_PROFILE_KEYS + LEG_PROFILE_KEYS


# --------------------------------------------------------------------------------------------
# all candidates of a frame at once
# --------------------------------------------------------------------------------------------
def _masked_order_stats(
    order: NDArray[np.int64], sv: NDArray[np.float64], sg: NDArray[np.int64], mask: NDArray[np.bool_], G: int
) -> tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.int64]]:
    """The values of ``mask`` in (group, value) order, each group's count and start in them."""
    ms = mask[order]
    vals = sv[ms]
    cnt = np.bincount(sg[ms], minlength=G)
    start = np.zeros(G, np.int64)
    np.cumsum(cnt[:-1], out=start[1:])
    return vals, cnt, start


def _take(vals: NDArray[np.float64], idx: NDArray[np.int64], ok: NDArray[np.bool_]) -> NDArray[np.float64]:
    """``vals[idx]`` where ``ok``, 0 elsewhere (``idx`` may be out of range there)."""
    if vals.size == 0:
        return np.zeros(idx.shape)
    return np.where(ok, vals[np.clip(idx, 0, vals.size - 1)], 0.0)


def _group_median(vals: NDArray[np.float64], cnt: NDArray[np.int64], start: NDArray[np.int64]) -> NDArray[np.float64]:
    """Median of each group of sorted ``vals`` (``np.median``'s value; 0 for an empty group)."""
    ok = cnt > 0
    k = cnt // 2
    hi = _take(vals, start + k, ok)
    lo = _take(vals, start + k - 1, ok & (cnt % 2 == 0))
    return np.where(cnt % 2 == 1, hi, (lo + hi) / 2.0)


def _group_extent(vals: NDArray[np.float64], cnt: NDArray[np.int64], start: NDArray[np.int64],
                  lo: float, hi: float) -> NDArray[np.float64]:
    """:func:`_extent` of each group of sorted ``vals`` (nearest-rank ``lo`` .. ``hi`` percentiles)."""
    n = (cnt - 1).astype(np.float64)
    i = np.rint(n * lo / 100.0).astype(np.int64)
    j = np.rint(n * hi / 100.0).astype(np.int64)
    ok = cnt >= 2
    return np.where(ok, _take(vals, start + j, ok) - _take(vals, start + i, ok), 0.0)


def _group_percentile(vals: NDArray[np.float64], cnt: NDArray[np.int64], start: NDArray[np.int64],
                      q: float) -> NDArray[np.float64]:
    """:func:`percentiles` (linear interpolation) of each non-empty group of sorted ``vals``."""
    ok = cnt > 0
    n = cnt
    pos = q / 100.0 * (n - 1)
    i = np.minimum(np.maximum(np.floor(pos).astype(np.int64), 0), np.maximum(n - 1, 0))
    j = np.minimum(i + 1, np.maximum(n - 1, 0))
    t = pos - i
    a = _take(vals, start + i, ok)
    b = _take(vals, start + j, ok)
    d = b - a
    return np.where(t >= 0.5, b - d * (1.0 - t), a + d * t)


def _group_max_min(x: NDArray[np.float64], mask: NDArray[np.bool_], starts: NDArray[np.int64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Max and min of ``x`` over ``mask`` in each group (-inf / inf for none)."""
    return (np.maximum.reduceat(np.where(mask, x, -np.inf), starts),
            np.minimum.reduceat(np.where(mask, x, np.inf), starts))


def shape_features_batch(
    points: list[ArrayLike], heads: list[ArrayLike], floor: ArrayLike | Plane, voxel_m: float = 0.05,
    kernels: bool = True,
) -> list[dict[str, float]]:
    """:func:`shape_features` of many candidates (one frame's) in one vectorised pass.

    The candidates' points are concatenated with group offsets; every per-candidate mean,
    extent, percentile, median, band width and occupancy grid of :func:`shape_features` and
    :func:`_profile` becomes a grouped operation (``reduceat``, ``bincount``, one sort by
    (candidate, value) for the order statistics, padded occupancy grids), so the cost is a few
    dozen numpy calls per frame instead of a few hundred per candidate. The values are those
    of :func:`shape_features` (to float rounding); a candidate outside the common case (no
    points, or a head top lower than 1.2 m, where the profile grid has fewer rows) is measured
    by :func:`shape_features` itself.

    Parameters
    ----------
    points : list of (N_i, 3) float arrays
        Each candidate's points (voxel centroids), camera frame, metres.
    heads : list of (3,) float arrays
        Each candidate's head-top point, camera frame, metres.
    floor : Plane or (4,)
        The floor (unit normal up).
    voxel_m : float
        Grid step of the points, metres.
    kernels : bool
        Take the grouped measures (extents, percentiles, medians, band widths, coverage, fill)
        from one numba pass per candidate (:func:`pointloc.humans.kernels.shape_groups`, the
        same values); False: the vectorised numpy operations below.

    Returns
    -------
    list of dict
        One :func:`shape_features` dict per candidate, in order.
    """
    c = floor.coefficients if isinstance(floor, Plane) else np.asarray(floor, dtype=np.float64)
    B = floor_basis(floor)
    cell = voxel_m
    n_all = len(points)
    out: list[dict[str, float] | None] = [None] * n_all
    rows_full = int(1.2 / cell) + 1
    hs, acs, orders, depths, tops, rs, idx = [], [], [], [], [], [], []
    off = 0
    if kernels and n_all:
        return _shape_features_kernels(points, heads, floor, c, B, voxel_m, rows_full, out)
    for i, (pt, hd) in enumerate(zip(points, heads)):
        p = np.asarray(pt, dtype=np.float64)
        top = float(height_above(np.asarray(hd, float)[None], floor)[0])
        if len(p) == 0 or int(min(top, 1.2) / cell) + 1 != rows_full:
            out[i] = shape_features(pt, floor, hd, voxel_m)
            continue
        f = p @ B.T
        c2 = np.add.reduce(f[:, :2], axis=0) / len(p)  # f[:, :2].mean(axis=0), without its overhead
        r = float(np.hypot(*c2))
        v = c2 / r if r > 1e-6 else np.array([0.0, 1.0])
        w = np.array([-v[1], v[0]])
        hh = p @ c[:3] + c[3]
        ac = f[:, :2] @ w
        al = f[:, :2] @ v
        torso = (hh >= 0.45 * top) & (hh <= 0.8 * top)
        if torso.sum() < 5:
            torso = np.ones(len(p), bool)
        depths.append(_extent(al[torso]))
        hs.append(hh)
        acs.append(ac)
        orders.append(np.argsort(ac) + off)
        off += len(p)
        tops.append(top)
        rs.append(r)
        idx.append(i)
    G = len(idx)
    if G == 0:
        return out  # type: ignore[return-value]
    cnt_all = np.array([len(a) for a in acs], np.int64)
    starts = np.zeros(G, np.int64)
    np.cumsum(cnt_all[:-1], out=starts[1:])
    h = np.concatenate(hs)
    across = np.concatenate(acs)
    return _shape_features_grouped(h, across, np.concatenate(orders), np.array(depths), np.array(tops), rs, idx,
                                   cnt_all, starts, voxel_m, rows_full, kernels, out)


def _shape_features_kernels(
    points: list[ArrayLike], heads: list[ArrayLike], floor: ArrayLike | Plane, c: NDArray[np.float64],
    B: NDArray[np.float64], voxel_m: float, rows_full: int, out: list[dict[str, float] | None],
) -> list[dict[str, float]]:
    """The per-candidate part of :func:`shape_features_batch` with its matrix products taken
    for all candidates at once (one ``P @ B.T`` and one ``P @ c[:3]`` on the concatenated points
    give each candidate's rows exactly as its own product does) and the torso depths from
    :func:`pointloc.humans.kernels.torso_depth`; the per-candidate across and along products
    stay numpy matrix-vector products (their rounding is BLAS's)."""
    from .kernels import group_means2, torso_depth

    cell = voxel_m
    lens = [len(pt) for pt in points]
    # one (1, 3) product per head, as shape_features takes it (a stacked product rounds differently)
    c3, c4 = c[:3], c[3]
    tops_all = [float((np.asarray(hd, float)[None] @ c3 + c4)[0]) for hd in heads]  # height_above's product
    idx = [i for i, (n, top) in enumerate(zip(lens, tops_all)) if n and int(min(top, 1.2) / cell) + 1 == rows_full]
    for i in sorted(set(range(len(lens))) - set(idx)):
        out[i] = shape_features(points[i], floor, heads[i], voxel_m)
    G = len(idx)
    if G == 0:
        return out  # type: ignore[return-value]
    cnt_all = np.array([lens[i] for i in idx], np.int64)
    starts = np.zeros(G, np.int64)
    np.cumsum(cnt_all[:-1], out=starts[1:])
    P = np.concatenate([np.asarray(points[i]) for i in idx]).astype(np.float64, copy=False)
    F = P @ B.T
    h = P @ c[:3] + c[3]
    # floor-plane centroids (each np.add.reduce(F[s:e, :2], axis=0) / n: sums in point order),
    # ranges, and the along (v) and across (w) directions of every candidate
    C2 = group_means2(F, starts, cnt_all)
    R = np.hypot(C2[:, 0], C2[:, 1])
    far = R > 1e-6
    V = np.where(far[:, None], C2 / np.where(far, R, 1.0)[:, None], np.array([0.0, 1.0]))
    W = np.stack([-V[:, 1], V[:, 0]], axis=1)
    rs = R.tolist()
    across = np.empty(len(P))
    along = np.empty(len(P))
    oa = np.empty(len(P), np.int64)
    for q, (s0, n) in enumerate(zip(starts.tolist(), cnt_all.tolist())):
        f2 = F[s0:s0 + n, :2]
        np.matmul(f2, W[q], out=across[s0:s0 + n])
        np.matmul(f2, V[q], out=along[s0:s0 + n])
        o = oa[s0:s0 + n]
        o[:] = np.argsort(across[s0:s0 + n])
        o += s0
    top = np.array([tops_all[i] for i in idx])
    depth = torso_depth(h, along, starts, cnt_all, top)
    return _shape_features_grouped(h, across, oa, depth, top, rs, idx, cnt_all, starts, voxel_m, rows_full, True, out)


def shape_feature_matrix(
    points: list[NDArray[np.float32]], heads: list[ArrayLike], floor: Plane, voxel_m: float = 0.05,
) -> tuple[tuple[str, ...], NDArray[np.float64]] | None:
    """:func:`shape_features_batch` (``kernels=True``) of a frame's candidates as one array: the
    same values, as (keys, (G, K) float64) with row ``i`` holding candidate ``i``'s measures in
    the order of its dict, without building the dicts.

    The floor-frame points, the per-candidate axes (centroid, range, across and along products)
    and the head-top heights come from :func:`pointloc.humans.kernels.floor_frame`,
    :func:`~pointloc.humans.kernels.shape_axes` and :func:`~pointloc.humans.kernels.plane_heights`
    (numpy's products bit for bit), the measures from :func:`~pointloc.humans.kernels.shape_matrix`. Returns None
    when that does not hold here (:func:`pointloc.humans.kernels.blas_products_match`), when
    there are no candidates, or when a candidate is outside the common case (no points, or a
    head top below 1.2 m): the caller then uses :func:`shape_features_batch`.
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
    M, sq = shape_matrix(h, across, along, np.argsort(across), starts, cnt, top, rs, float(cell), rows_full)
    M[:, 7] = np.sqrt(np.add.reduceat(sq, starts) / cnt.astype(np.float64))
    return _BATCH_KEYS + PROFILE_GROUP_COLUMNS, M


#: The first keys of a :func:`shape_features_batch` dict (the profile keys follow).
_BATCH_KEYS: tuple[str, ...] = ("height_m", "width_m", "depth_m", "head_width_m", "shoulder_width_m", "head_ratio",
                                "coverage", "spread_m", "fill", "low_m", "top_ratio", "leg_ratio", "leg_width_m",
                                "head_points", "head_offset_m", "range_m", "points")


def _shape_features_grouped(
    h: NDArray[np.float64], across: NDArray[np.float64], oa: NDArray[np.int64], depth: NDArray[np.float64],
    top: NDArray[np.float64], rs: list[float], idx: list[int], cnt_all: NDArray[np.int64], starts: NDArray[np.int64],
    voxel_m: float, rows_full: int, kernels: bool, out: list[dict[str, float] | None],
) -> list[dict[str, float]]:
    """The grouped measures of :func:`shape_features_batch` from the candidates' concatenated
    heights ``h`` (N,), across-view coordinates ``across`` (N,) and orders ``oa`` (N,), their
    torso depths, head-top heights and ranges (G,) (metres), written into ``out`` at ``idx``."""
    cell = voxel_m
    G = len(idx)
    g = np.repeat(np.arange(G), cnt_all)
    tg = top[g]
    nf = cnt_all.astype(np.float64)

    def gsum(m: NDArray[np.bool_]) -> NDArray[np.int64]:
        return np.bincount(g[m], minlength=G)

    lo_s = np.minimum(0.5, 0.3 * top)
    # len(np.arange(lo, top, 0.1)) of each candidate: numpy's length ceil((stop - start) / step)
    ns = np.maximum(np.ceil((top - lo_s) / 0.10), 0).astype(np.int64)
    if kernels:
        from .kernels import shape_groups

        M = shape_groups(h, across, oa, starts, cnt_all, top, ns, float(voxel_m))
        width, head_w, sh_w, coverage, fill, top_w, cap_w, leg_w, torso_w = (M[:, k] for k in range(9))
        hcnt = M[:, 9].astype(np.int64)
        head_offset, med_a, low_m = M[:, 10], M[:, 11], M[:, 12]
        spread = np.sqrt(np.add.reduceat((across - med_a[g]) ** 2, starts) / nf)
        top_ratio = np.where(np.isfinite(top_w) & np.isfinite(cap_w), top_w / cap_w, 1.0)
        leg_ratio = np.where(np.isfinite(leg_w) & np.isfinite(torso_w), leg_w / torso_w, 0.6)
        leg_width = np.where(np.isfinite(leg_w), leg_w, 0.2)
    else:
        torso = (h >= 0.45 * tg) & (h <= 0.8 * tg)
        few = gsum(torso) < 5
        if few.any():
            torso = torso | few[g]
        # across sorted within each candidate: the order statistics of any band
        sa, sga = across[oa], g
        tv, tc, ts = _masked_order_stats(oa, sa, sga, torso, G)
        width = _group_extent(tv, tc, ts, 3.0, 97.0) + voxel_m
        head_band = h >= tg - 0.18
        sh_band = (h >= tg - 0.45) & (h <= tg - 0.28)
        hmax, hmin = _group_max_min(across, head_band, starts)
        hcnt = gsum(head_band)
        head_w = np.where(hcnt >= 2, hmax - hmin, 0.0) + voxel_m
        smax, smin = _group_max_min(across, sh_band, starts)
        scnt = gsum(sh_band)
        sh_w = np.where(scnt >= 2, smax - smin, 0.0) + voxel_m
        sh_w = np.where(scnt > 0, sh_w, head_w)
        # coverage: occupied 10 cm slices from min(0.5, 0.3 top) to the top
        ks_max = max(int(ns.max()), 1)
        lg = lo_s[g]
        above = h >= lg
        k = np.floor((h[above] - lg[above]) / 0.10).astype(np.int64)
        ga = g[above]
        okk = (k >= 0) & (k < ns[ga])
        occ = np.zeros(G * ks_max, bool)
        occ[ga[okk] * ks_max + k[okk]] = True
        occ_n = occ.reshape(G, ks_max).sum(axis=1)
        coverage = np.where(ns > 0, occ_n / np.maximum(ns, 1), 0.0)
        # fill of the torso rectangle
        tcnt = tc
        a0 = _group_percentile(tv, tc, ts, 10.0)
        a1 = _group_percentile(tv, tc, ts, 90.0)
        do_fill = tcnt >= 5
        na = np.maximum(1, np.floor((a1 - a0) / voxel_m).astype(np.int64) + 1)
        nh = np.maximum(1, np.floor(0.35 * top / voxel_m).astype(np.int64) + 1)
        na = np.where(do_fill, na, 1)
        nh = np.where(do_fill, nh, 1)
        ncell = na * nh
        coff = np.zeros(G, np.int64)
        np.cumsum(ncell[:-1], out=coff[1:])
        tb = torso & do_fill[g] & (across >= a0[g]) & (across <= a1[g])
        gt = g[tb]
        ca_f = np.floor((across[tb] - a0[gt]) / voxel_m).astype(np.int64)
        ch_f = np.floor((h[tb] - 0.45 * top[gt]) / voxel_m).astype(np.int64)
        cells = np.zeros(int(ncell.sum()), bool)
        cells[coff[gt] + np.clip(ca_f, 0, na[gt] - 1) * nh[gt] + np.clip(ch_f, 0, nh[gt] - 1)] = True
        fill = np.where(do_fill, np.add.reduceat(cells, coff, dtype=np.int64) / ncell, 0.0)

        def band_width(lo: NDArray[np.float64], hi: NDArray[np.float64]) -> NDArray[np.float64]:
            sel = (h >= lo[g]) & (h <= hi[g])
            mx, mn = _group_max_min(across, sel, starts)
            return np.where(gsum(sel) >= 2, mx - mn + voxel_m, np.nan)

        ones = np.ones(G)
        top_w = band_width(top - 0.06, top)
        cap_w = band_width(top - 0.22, top - 0.10)
        leg_w = band_width(0.25 * ones, 0.55 * ones)
        torso_w = band_width(0.45 * top, 0.8 * top)
        hv, hcn, hst = _masked_order_stats(oa, sa, sga, head_band, G)
        head_offset = np.where(hcnt > 0, np.abs(_group_median(hv, hcn, hst) - _group_median(tv, tc, ts)), 1.0)
        med_a = _group_median(sa, cnt_all, starts)
        spread = np.sqrt(np.add.reduceat((across - med_a[g]) ** 2, starts) / nf)
        low_m = np.minimum.reduceat(h, starts)
        top_ratio = np.where(np.isfinite(top_w) & np.isfinite(cap_w), top_w / cap_w, 1.0)
        leg_ratio = np.where(np.isfinite(leg_w) & np.isfinite(torso_w), leg_w / torso_w, 0.6)
        leg_width = np.where(np.isfinite(leg_w), leg_w, 0.2)
    if kernels:
        from .kernels import PROFILE_GROUP_COLUMNS, profile_groups

        P = profile_groups(across, h, starts, cnt_all, top, float(cell), rows_full)
    if kernels and len(P):
        pkeys, pcols = PROFILE_GROUP_COLUMNS, P
    else:
        pb = _profile_batch(across, h, g, starts, top, cell, G, rows_full)
        pkeys, pcols = tuple(pb), np.stack(list(pb.values()), axis=1)
    base = np.stack([top, width, depth, head_w, sh_w, head_w / np.maximum(sh_w, 1e-6), coverage, spread, fill,
                     low_m, top_ratio, leg_ratio, leg_width, hcnt.astype(np.float64), head_offset,
                     np.asarray(rs, np.float64), cnt_all.astype(np.float64)], axis=1)
    keys = _BATCH_KEYS + tuple(pkeys)
    M = np.concatenate([base, np.asarray(pcols, np.float64).reshape(G, -1)], axis=1)
    for q, row in zip(idx, M.tolist()):
        out[q] = dict(zip(keys, row))
    return out  # type: ignore[return-value]


def _profile_batch(
    across: NDArray[np.float64], h: NDArray[np.float64], g: NDArray[np.int64], starts: NDArray[np.int64],
    top: NDArray[np.float64], cell: float, G: int, D: int,
) -> dict[str, NDArray[np.float64]]:
    """:func:`_profile` of ``G`` candidates at once (all with ``D`` profile rows, ``D >= 10``)."""
    a0 = np.minimum.reduceat(across, starts)
    ca = ((across - a0[g]) / cell).astype(np.int64)
    nc = np.maximum.reduceat(ca, starts) + 1
    C = int(nc.max())
    rr = ((top[g] - h) / cell).astype(np.int64)
    sel = (rr >= 0) & (rr < D)
    occ = np.zeros((G, D, C), bool)
    occ[g[sel], rr[sel], ca[sel]] = True
    wsum = occ.sum(axis=2)
    width = wsum * cell
    out: dict[str, NDArray[np.float64]] = {f"pw{k}": width[:, k] for k in range(PROFILE_ROWS)}
    hw = width[:, :4].max(axis=1)
    sh = width[:, 5:10].max(axis=1)
    out["p_head_w"] = hw
    out["p_sh_w"] = sh
    out["p_ratio"] = hw / np.maximum(sh, cell)
    kh = np.argmax(width[:, :4], axis=1)
    rows = np.arange(D)
    seg = np.where((rows[None, :] >= kh[:, None]) & (rows[None, :] < 10), width, np.inf)
    out["p_neck"] = seg.min(axis=1) / np.maximum(hw, cell)
    cols = np.arange(C) * cell
    csum = (occ * cols).sum(axis=2)
    has = wsum > 0
    cen = np.where(has, csum / np.maximum(wsum, 1), 0.0)
    nh_, ns_ = has[:, :4].sum(axis=1), has[:, 5:10].sum(axis=1)
    hc = cen[:, :4].sum(axis=1) / np.maximum(nh_, 1)
    sc = cen[:, 5:10].sum(axis=1) / np.maximum(ns_, 1)
    out["p_head_dx"] = np.where((nh_ > 0) & (ns_ > 0), np.abs(hc - sc), 0.3)
    tw = width[:, 10:24]
    tpos = tw > 0
    tn = tpos.sum(axis=1)
    tmean = np.where(tpos, tw, 0.0).sum(axis=1) / np.maximum(tn, 1)
    tstd = np.sqrt(np.where(tpos, np.abs(tw - tmean[:, None]) ** 2, 0.0).sum(axis=1) / np.maximum(tn, 1))
    out["p_torso_cv"] = np.where(tn >= 3, tstd / np.where(tn >= 3, tmean, 1.0), 0.0)
    out["p_rows"] = has.mean(axis=1)
    legs = (h >= 0.2) & (h <= 0.6)
    runs = np.zeros(G)
    if legs.any():
        lr = ((h[legs] - 0.2) / cell).astype(np.int64)
        L = int(lr.max()) + 1
        lo = np.zeros((G, L, C), bool)
        lo[g[legs], lr, ca[legs]] = True
        st = lo[:, :, 0].astype(np.int64) + (lo[:, :, 1:] & ~lo[:, :, :-1]).sum(axis=2)
        runs = st.max(axis=1).astype(np.float64)
    out["p_leg_runs"] = runs
    low = (h >= 0.3) & (h < 0.9)
    lo2 = np.zeros((G, 12, C), bool)
    lo2[g[low], np.minimum(((h[low] - 0.3) / cell).astype(np.int64), 11), ca[low]] = True
    lw = np.sort(lo2.sum(axis=2) * cell, axis=1)
    m = (lw > 0).sum(axis=1)
    r = np.arange(G)
    kk = 12 - m + m // 2
    hi = lw[r, np.minimum(kk, 11)]
    lo_ = lw[r, np.clip(kk - 1, 0, 11)]
    med = np.where(m % 2 == 1, hi, (lo_ + hi) / 2.0)
    out["p_low_w"] = np.where(m > 0, med, 0.0)
    out["p_low_min"] = np.where(m > 0, lw[r, np.clip(12 - m, 0, 11)], 0.0)
    out["p_low_empty"] = (12 - m) / 12.0
    out["p_low_ratio"] = out["p_low_w"] / np.maximum(sh, cell)
    return out


def image_profile_batch(
    depth: NDArray[np.float32], intrinsics: tuple[float, float, float, float], heads: ArrayLike,
    up: ArrayLike, sigma_z: ArrayLike, tol_m: float = 0.3, down_m: float = 0.6, step_m: float = 0.02,
    kernels: bool = True,
) -> list[dict[str, float]]:
    """:func:`image_profile` of many candidates at once (one gather of all their image rows).

    Parameters
    ----------
    depth : (H, W) float32
        Metres, NaN unknown.
    intrinsics : (fx, fy, cx, cy)
        Pixels.
    heads : (G, 3) float
        Head-top points, camera frame, metres.
    up : (3,)
        The floor's unit normal (camera frame).
    sigma_z : (G,) float
        Depth noise at each head, metres.
    tol_m, down_m, step_m : float
        As in :func:`image_profile`.
    kernels : bool
        Measure the candidates one by one in a numba kernel
        (:func:`pointloc.humans.kernels.image_profile_groups`, the same values) instead of the
        padded numpy arrays below.

    Returns
    -------
    list of dict
        One :func:`image_profile` dict per candidate (the same values); candidates whose head
        pixel has no depth near it, or lies off the image, go through :func:`image_profile`.
    """
    fx, fy, cx, cy = intrinsics
    H, W = depth.shape
    hd = np.asarray(heads, np.float64).reshape(-1, 3)
    n = np.asarray(up, np.float64)
    sz = np.asarray(sigma_z, np.float64).reshape(-1)
    G = len(hd)
    out: list[dict[str, float] | None] = [None] * G
    if G == 0:
        return []
    ks = np.arange(0.0, down_m + 1e-9, step_m)
    K = ks.size
    if kernels and K >= 4 and depth.dtype == np.float32 and depth.ndim == 2:
        from .kernels import IMAGE_GROUP_COLUMNS, image_profile_groups

        vals, done = image_profile_groups(depth, float(fx), float(fy), float(cx), float(cy), hd, n, sz, ks,
                                          float(tol_m))
        for i in range(G):
            if done[i]:
                out[i] = dict(zip(IMAGE_GROUP_COLUMNS, vals[i].tolist()))
            else:
                out[i] = image_profile(depth, intrinsics, hd[i], n, tol_m, float(sz[i]), down_m, step_m)
        return out  # type: ignore[return-value]
    zt = hd[:, 2]
    pts = hd[:, None, :] - ks[None, :, None] * n[None, None, :]
    zz = np.maximum(pts[:, :, 2], 0.1)
    us = fx * pts[:, :, 0] / zz + cx
    vs = np.round(fy * pts[:, :, 1] / zz + cy).astype(np.int64)
    ok = (vs >= 0) & (vs < H)
    good = zt > 0.1
    ztg = np.where(good, zt, 1.0)
    half = np.ceil(0.45 * fx / ztg).astype(np.int64)
    u0 = np.floor(us.min(axis=1)).astype(np.int64) - half
    u1 = np.ceil(us.max(axis=1)).astype(np.int64) + half + 1
    u0c, u1c = np.maximum(0, u0), np.minimum(W, u1)
    ncol = u1c - u0c
    good &= (ncol >= 3) & ok.any(axis=1)
    # the run through the centre line, per row; -1s (and the reference) where that fails
    sel = np.flatnonzero(good)
    if sel.size:
        zz_s, us_s, ok_s = zz[sel], us[sel], ok[sel]
        nc_s, u0_s = ncol[sel], u0c[sel]
        S_ = sel.size
        C = int(nc_s.max())
        vcl = np.clip(vs[sel], 0, H - 1)
        # each candidate's image rows, NaN beyond its columns and on rows off the image
        rows = np.full((S_, K, C), np.nan, np.float32)
        for q, i in enumerate(sel):
            rows[q, :, : nc_s[q]] = depth[vcl[q], u0_s[q]: u0_s[q] + nc_s[q]]
        rows[~ok_s] = np.nan
        tol = tol_m + 3.0 * sz[sel]
        with np.errstate(invalid="ignore"):
            m = np.abs(rows - zz_s[:, :, None]) < tol[:, None, None]
        col = np.clip(np.round(us_s).astype(np.int64) - u0_s[:, None], 0, nc_s[:, None] - 1)
        reach = np.maximum(2, np.round(0.04 * fx / zt[sel]).astype(np.int64))
        # nearest body pixel to the centre line (the leftmost of equals), within the reach
        rmax = int(reach.max())
        offs = np.arange(-rmax, rmax + 1)
        pos = col[:, :, None] + offs[None, None, :]
        inside = (pos >= 0) & (pos < nc_s[:, None, None])
        mw = np.take_along_axis(m, np.clip(pos, 0, C - 1), axis=2) & inside
        dw = np.where(mw, np.abs(offs)[None, None, :], rmax + 1)
        jw = np.argmin(dw, axis=2)
        has = np.take_along_axis(dw, jw[:, :, None], axis=2)[:, :, 0] <= reach[:, None]
        c0 = col + offs[jw]
        # the run of body pixels through c0: from the row-by-row run starts and ends
        R = S_ * K
        mp = np.zeros((R, C + 2), bool)
        mp[:, 1:-1] = m.reshape(R, C)
        flat = mp.ravel()
        tr = np.flatnonzero(flat[1:] != flat[:-1])
        run_s, run_e = tr[0::2] + 1, tr[1::2]
        rowbase = (np.arange(R) * (C + 2) + 1).reshape(S_, K)
        p = rowbase + np.where(has, c0, 0)
        kr = np.clip(np.searchsorted(run_s, p, side="right") - 1, 0, max(run_s.size - 1, 0))
        if run_s.size:
            lft = run_s[kr] - rowbase
            rgt = run_e[kr] - rowbase
        else:
            lft = rgt = np.zeros_like(p)
        wpx = np.where(has, rgt - lft + 1, 0)
        w = wpx * zz_s / fx
        cen = np.where(has, 0.5 * (lft + rgt) + u0_s[:, None], 0.0)
        top_rows = ks <= 0.22
        kh = np.argmax(np.where(top_rows[None, :], w, -1.0), axis=1)
        r = np.arange(sel.size)
        hw = w[r, kh]
        neck = (ks[None, :] >= ks[kh][:, None]) & (ks[None, :] <= 0.35)
        nw = np.where(neck.any(axis=1), np.where(neck, w, np.inf).min(axis=1), hw)
        sh_sel = (ks >= 0.25) & (ks <= 0.55)
        sw = w[:, sh_sel].max(axis=1) if sh_sel.any() else hw
        k4 = int(np.argmin(np.abs(ks - 0.04)))
        k40 = int(np.argmin(np.abs(ks - 0.40)))
        k55 = int(np.argmin(np.abs(ks - 0.55)))
        mh = top_rows[None, :] & has
        ms = sh_sel[None, :] & has
        nh_, ns_ = mh.sum(axis=1), ms.sum(axis=1)
        # the centres are integers and halves: their sums are exact in any order
        ch = np.where(mh, cen, 0.0).sum(axis=1) / np.maximum(nh_, 1)
        cs = np.where(ms, cen, 0.0).sum(axis=1) / np.maximum(ns_, 1)
        dx = np.where((nh_ > 0) & (ns_ > 0), np.abs(cs - ch) * zt[sel] / fx, 0.3)
        fill = has.mean(axis=1)
        head_ok = has[:, :4].any(axis=1)
        for q, i in enumerate(sel):
            if not head_ok[q]:
                continue
            out[i] = {
                "i_head_w": float(hw[q]), "i_neck_w": float(nw[q]), "i_sh_w": float(sw[q]),
                "i_neck_ratio": float(nw[q]) / max(float(hw[q]), 1e-3),
                "i_head_ratio": min(float(hw[q]) / max(float(sw[q]), 1e-3), 5.0),
                "i_top_w": float(w[q, k4]), "i_top_ratio": float(w[q, k4]) / max(float(hw[q]), 1e-3),
                "i_head_h": float(ks[kh[q]]), "i_dx": float(dx[q]),
                "i_w40": float(w[q, k40]), "i_w55": float(w[q, k55]), "i_fill": float(fill[q]),
            }
    for i in range(G):
        if out[i] is None:
            out[i] = image_profile(depth, intrinsics, hd[i], n, tol_m, float(sz[i]), down_m, step_m)
    return out  # type: ignore[return-value]


def leg_profile_batch(
    depth: NDArray[np.float32], intrinsics: tuple[float, float, float, float], bases: ArrayLike, up: ArrayLike,
    sigma_z: ArrayLike, shoulder_w: ArrayLike, half_m: float = 0.35, tol_m: float = 0.3, low_m: float = 0.3,
    high_m: float = 0.9, step_m: float = 0.05, kernels: bool = True,
) -> list[dict[str, float]]:
    """:func:`leg_profile` of many candidates at once (one gather of all their image rows).

    Parameters
    ----------
    depth : (H, W) float32
        Metres, NaN unknown.
    intrinsics : (fx, fy, cx, cy)
    bases : (G, 3) float
        The candidates' centroids dropped onto the floor, camera frame, metres.
    up : (3,)
        The floor's unit normal.
    sigma_z : (G,) float
        Depth noise at each candidate's head, metres.
    shoulder_w : (G,) float
        Shoulder widths (m) for ``i_leg_ratio`` (-1: unknown).
    half_m, tol_m, low_m, high_m, step_m : float
        As in :func:`leg_profile`.
    kernels : bool
        Measure the candidates one by one in a numba kernel
        (:func:`pointloc.humans.kernels.leg_profile_groups`, the same values) instead of the
        padded numpy arrays below.

    Returns
    -------
    list of dict
        One :func:`leg_profile` dict per candidate (the same values); candidates off the image
        or behind the camera go through :func:`leg_profile`.
    """
    fx, fy, cx, cy = intrinsics
    H, W = depth.shape
    b = np.asarray(bases, np.float64).reshape(-1, 3)
    n = np.asarray(up, np.float64)
    sz = np.asarray(sigma_z, np.float64).reshape(-1)
    shw = np.asarray(shoulder_w, np.float64).reshape(-1)
    G = len(b)
    out: list[dict[str, float] | None] = [None] * G
    if G == 0:
        return []
    ks = np.arange(low_m, high_m + 1e-9, step_m)
    K = ks.size
    if kernels and 1 <= K <= 128 and depth.dtype == np.float32 and depth.ndim == 2:
        from .kernels import LEG_GROUP_COLUMNS, leg_profile_groups

        vals, done = leg_profile_groups(depth, float(fx), float(fy), float(cx), float(cy), b, n, sz, shw, ks,
                                        float(half_m), float(tol_m))
        for i in range(G):
            if done[i]:
                out[i] = dict(zip(LEG_GROUP_COLUMNS, vals[i].tolist()))
            else:
                out[i] = leg_profile(depth, intrinsics, b[i], n, half_m, tol_m, float(sz[i]), low_m, high_m, step_m,
                                     float(shw[i]))
        return out  # type: ignore[return-value]
    pts = b[:, None, :] + ks[None, :, None] * n[None, None, :]
    zz = np.ascontiguousarray(pts[:, :, 2])
    good = zz.min(axis=1) > 0.1
    zs = np.where(good[:, None], zz, 1.0)
    us = fx * pts[:, :, 0] / zs + cx
    vs = np.round(fy * pts[:, :, 1] / zs + cy).astype(np.int64)
    ok = (vs >= 0) & (vs < H)
    good &= ok.any(axis=1)
    zm = zs.mean(axis=1)
    half = np.ceil(half_m * fx / zm).astype(np.int64)
    u0 = np.maximum(0, np.floor(us.min(axis=1)).astype(np.int64) - half)
    u1 = np.minimum(W, np.ceil(us.max(axis=1)).astype(np.int64) + half + 1)
    good &= (u1 - u0) >= 3
    sel = np.flatnonzero(good)
    if sel.size:
        ok_s, zz_s, us_s, vs_s = ok[sel], zz[sel], us[sel], vs[sel]
        u0_s, nc_s, half_s = u0[sel], (u1 - u0)[sel], half[sel]
        C = int(nc_s.max())
        idx = np.arange(C)
        ucol = u0_s[:, None] + idx[None, :]
        colv = idx[None, :] < nc_s[:, None]
        rows = depth[np.clip(vs_s, 0, H - 1)[:, :, None], np.minimum(ucol, W - 1)[:, None, :]]
        with np.errstate(invalid="ignore"):
            m = np.abs(rows - zz_s[:, :, None]) < (tol_m + 3.0 * sz[sel])[:, None, None]
        m &= np.abs(ucol[:, None, :] - us_s[:, :, None]) <= half_s[:, None, None]
        m &= colv[:, None, :] & ok_s[:, :, None]
        px_m = zz_s / fx
        wsum = m.sum(axis=2) * px_m
        starts = m.copy()
        starts[:, :, 1:] &= ~m[:, :, :-1]
        ends = m.copy()
        ends[:, :, :-1] &= ~m[:, :, 1:]
        sg, sr, sc = np.nonzero(starts)
        _, _, ec = np.nonzero(ends)
        minpx = np.maximum(1.0, np.round(0.03 / px_m))
        wide = (ec - sc + 1) >= minpx[sg, sr]
        runs = np.bincount(sg[wide] * K + sr[wide], minlength=sel.size * K).reshape(sel.size, K).astype(np.float64)
        nok = ok_s.sum(axis=1)
        r = np.arange(sel.size)

        def med(x: NDArray[np.float64]) -> NDArray[np.float64]:
            xs = np.sort(np.where(ok_s, x, np.inf), axis=1)
            k = nok // 2
            hi = xs[r, k]
            lo = xs[r, np.maximum(k - 1, 0)]
            return np.where(nok % 2 == 1, hi, (lo + hi) / 2.0)

        leg_w = med(wsum)
        leg_runs = med(runs)
        fill = (wsum > 0) & ok_s
        nfill = fill.sum(axis=1)
        leg_min = np.where(nfill > 0, np.where(fill, wsum, np.inf).min(axis=1), 0.0)
        for q, i in enumerate(sel):
            lw = float(leg_w[q])
            out[i] = {
                "i_leg_w": lw, "i_leg_min": float(leg_min[q]), "i_leg_runs": float(leg_runs[q]),
                "i_leg_fill": float(nfill[q] / nok[q]),
                "i_leg_ratio": lw / float(shw[i]) if shw[i] > 0 else -1.0,
            }
    for i in range(G):
        if out[i] is None:
            out[i] = leg_profile(depth, intrinsics, b[i], n, half_m, tol_m, float(sz[i]), low_m, high_m, step_m,
                                 float(shw[i]))
    return out  # type: ignore[return-value]
