"""Chapter 5: semi-global matching (notebook ``notebooks/05-depth.ipynb``), re-exported by
:mod:`pointloc.depth`.

:func:`sgm_disparity` is our own semi-global matcher (Hirschmuller 2008) of a census + NCC
cost volume (:func:`sgm_cost_volume`, :func:`sgm_aggregate`), in plain numpy.
:func:`sgm_refined_disparity`, the default matcher of rectified pairs, runs the sharper
census + NCC + colour cost of :data:`SGM_REFINED`, 4-path aggregation in 16-bit integer cost
units, a left-right check and the colour-guided weighted median (:func:`sgm_refine`) as numba
kernels (:mod:`pointloc.depth_kernels`) on the disparity range needed only, optionally on a
region of interest; ``kernels=False`` runs the same steps in numpy (the reference the kernels
are tested against). :func:`disparity_range` chooses the range from a rig and a depth range or
from a coarse pass.
"""
from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .depth import _check_integer_range, _gray_pair, left_right_check, to_gray, to_lab
from .errors import InputError


# --------------------------------------------------------------------------------------------
# semi-global matching with our census + NCC cost (Hirschmuller 2008)
# --------------------------------------------------------------------------------------------
#: Largest cost volume (H x W x number of disparities, float32 elements) that
#: :func:`sgm_disparity` builds: 100 million elements, 400 MB.
SGM_MAX_VOLUME = 100_000_000
#: Cost of a disparity whose right window lies outside the image (the costs are in 0..0.75).
_SGM_INVALID = 1.0
#: Default SGM penalties (cost units) and the grey-level difference that halves P2, chosen on
#: Motorcycle samples with seeds 1 to 3 (see :func:`sgm_aggregate`).
SGM_P1, SGM_P2, SGM_P2_GRADIENT = 0.3, 3.0, 10.0
#: Colour-guided weighted median of :func:`sgm_refine`: window half size (px), colour gamma
#: (CIELab units), distance gamma (px) and passes. Chosen on Motorcycle's textured pixels
#: outside the reported samples (seeds 0 to 4); :func:`sgm_refined_disparity` runs one pass
#: (:data:`SGM_REFINED`).
WMF_RADIUS, WMF_GAMMA_C, WMF_GAMMA_P, WMF_PASSES = 5, 5.0, 5.0, 2
#: Semi-global matcher of :func:`sgm_refined_disparity` (``support="sgm-refined"``): a 3 px
#: census (weight 0.5) plus ``0.1 (1 - NCC)`` over 3 px plus the robust RGB difference
#: ``0.2 (1 - exp(-AD / 10))`` of AD-census, and P2 halved by a CIELab colour difference of 2
#: between neighbours. It smears less across depth edges than the plain matcher's 7 px
#: census, at the price of noise that the weighted median of :func:`sgm_refine` removes.
#: Chosen, like :data:`WMF_RADIUS`, on Motorcycle's textured pixels outside the reported
#: samples (seeds 0 to 4). For speed it aggregates 4 paths (not 8), reads the right image's
#: disparities from the left volume (``S(x + d, d)``, not a second aggregation) and takes one
#: median (not 2 passes) over a 9 px window (``median_radius`` 4, not 5), only at the pixels
#: within ``median_reach`` (2) px of one failing the left-right check (a third of Motorcycle's);
#: the others keep their disparity. Over all of Motorcycle's textured pixels, within 1 px:
#: 95.95 % with 8 paths, two aggregations and two passes over every pixel (float costs);
#: 95.42 % with the right map read from the left volume; 95.71 % with that and 4 paths;
#: 95.65 % with one pass; 95.79 % in 16-bit units; 95.41 % with the window and the pixels of
#: the median cut as above (4.5 times faster than over every pixel with 11 px).
SGM_REFINED: dict[str, Any] = {"census_window": 3, "ncc_window": 3, "census_weight": 0.5, "ncc_weight": 0.1,
                               "colour_weight": 0.2, "colour_lambda": 10.0,
                               "p1": 0.3, "p2": 3.0, "p2_gradient": 2.0, "p2_colour": True, "paths": 4,
                               "median_radius": 4, "median_reach": 2}
#: Integer cost units per unit of cost in the 16-bit volumes of :func:`sgm_refined_disparity`:
#: the invalid cost 1 is 1024 units; each path's cost stays below cost + P2 (4 units), so the
#: sum of 4 paths fits in 16 bits (and would for 8).
COST_SCALE = 1024
#: Context (px) computed around a region of interest (the aggregation's paths and the
#: median's window read it); the right image's map also needs the disparity range to the left.
ROI_MARGIN = 32
#: Largest pair of volumes (the 16-bit cost and the 16-bit sums of the forward paths, bytes) that
#: :func:`sgm_refined_disparity` holds at once; larger pairs run in strips of rows (each with
#: :data:`ROI_MARGIN` rows of context), so that a 1500x1000 px pair stays below 1 GB.
SGM_MAX_BYTES = 300_000_000


def _shift_cols(a: NDArray[Any], d: int) -> NDArray[Any]:
    """``out[:, u] = a[:, u - d]`` for d >= 0, the first ``d`` columns copied from column 0."""
    if d == 0:
        return a
    out = np.empty_like(a)
    out[:, d:] = a[:, : a.shape[1] - d]
    out[:, :d] = a[:, :1]
    return out


def _colour_planes(image: ArrayLike, gray: NDArray[np.float32]) -> NDArray[np.float32]:
    """(H, W, 3) float32 RGB of a colour image on the 0..255 scale of :func:`to_gray` (uint16
    divided by 257, float 0..1 times 255), or the grey image as (H, W, 1)."""
    img = np.asarray(image)
    if img.ndim != 3 or img.shape[2] not in (3, 4):
        return gray[..., None]
    rgb = img[..., :3].astype(np.float32)
    if img.dtype == np.uint16:
        rgb = rgb / np.float32(257.0)
    elif np.issubdtype(img.dtype, np.floating) and rgb.size and np.nanmax(rgb) <= 1.0:
        rgb = rgb * np.float32(255.0)
    return np.ascontiguousarray(rgb)


def _census_codes(g: NDArray[np.float32], window: int) -> NDArray[np.uint64]:
    """Census transform (H, W) uint64: bit k set where the k-th neighbour of the window
    (``window`` <= 7 px, centre excluded) is brighter than the centre pixel."""
    h, w = g.shape
    r = window // 2
    p = np.pad(g, r, mode="edge")
    code = np.zeros((h, w), dtype=np.uint64)
    bit = 0
    for dv in range(-r, r + 1):
        for du in range(-r, r + 1):
            if dv == 0 and du == 0:
                continue
            code |= (p[r + dv : r + dv + h, r + du : r + du + w] > g).astype(np.uint64) << np.uint64(bit)
            bit += 1
    return code


def sgm_cost_volume(
    left: ArrayLike, right: ArrayLike, max_disparity: int, min_disparity: int = 0,
    census_window: int = 7, ncc_window: int = 3, census_weight: float = 0.5, ncc_weight: float = 0.25,
    colour_weight: float = 0.0, colour_lambda: float = 10.0,
) -> NDArray[np.float32]:
    """Matching cost volume of a rectified pair: census Hamming distance plus ``1 - NCC``
    (plus, optionally, a robust colour difference).

    ``C[v, u, j] = census_weight * hamming(u, u - d) / (census_window^2 - 1)
    + ncc_weight * (1 - ncc(u, u - d)) + colour_weight * (1 - exp(-AD(u, u - d) /
    colour_lambda))`` for ``d = min_disparity + j``, with the zero-mean NCC of ``ncc_window`` x
    ``ncc_window`` grey-level windows computed with box filters and AD the mean absolute
    difference of the two pixels' RGB values (0..255; grey levels for grey images), the
    robust colour term of AD-census (Mei et al., "On building an accurate stereo matching
    system on graphics hardware", ICCV workshops 2011). Disparities whose right pixel
    ``u - d`` lies outside the image get the cost 1, which must stay above any valid cost
    (``census_weight + 2 ncc_weight + colour_weight <= 1``).

    Parameters
    ----------
    left, right : array_like, shape (H, W) or (H, W, 3)
        Rectified images (uint8 RGB or grey), the same size.
    max_disparity, min_disparity : int
        Disparity range, pixels (``u_left - u_right``), inclusive.
    census_window, ncc_window : int
        Odd window sizes, pixels (census at most 7 px: 48 bits).
    census_weight, ncc_weight : float
        Weights of the two costs.
    colour_weight, colour_lambda : float
        Weight of the colour term (0, the default, leaves it out) and its scale (0..255 units).

    Returns
    -------
    ndarray, shape (H, W, max_disparity - min_disparity + 1), float32
        Costs, lower is better, 0..``census_weight + 2 ncc_weight + colour_weight`` where valid.
    """
    import cv2

    L, R = _gray_pair(left, right)
    _check_integer_range(min_disparity, max_disparity)
    dmin, dmax = int(min_disparity), int(max_disparity)
    h, w = L.shape
    if dmin < 0 or dmax < dmin or dmax >= w:
        raise InputError(f"disparity range must satisfy 0 <= min_disparity <= max_disparity < image width ({w} px), "
                         f"got {dmin}..{dmax}")
    for name, win, top in (("census_window", census_window, 7), ("ncc_window", ncc_window, 99)):
        if isinstance(win, bool) or int(win) != win or win < 3 or win % 2 == 0 or win > top:
            raise InputError(f"{name} must be an odd integer in 3..{top}, got {win!r}")
    if min(census_weight, ncc_weight, colour_weight) < 0 or census_weight + 2 * ncc_weight + colour_weight > _SGM_INVALID:
        raise InputError(f"cost weights must be >= 0 with census + 2 ncc + colour <= {_SGM_INVALID}, got "
                         f"{census_weight}, {ncc_weight}, {colour_weight}")
    if not colour_lambda > 0:
        raise InputError(f"colour_lambda must be positive, got {colour_lambda}")
    n_d = dmax - dmin + 1
    if h * w * n_d > SGM_MAX_VOLUME:
        raise InputError(f"cost volume of {w}x{h} px x {n_d} disparities exceeds {SGM_MAX_VOLUME} elements; "
                         "narrow the disparity range or downsample")
    k = (int(ncc_window), int(ncc_window))

    def box(x: NDArray[np.float32]) -> NDArray[np.float32]:
        return cv2.boxFilter(x, cv2.CV_32F, k, normalize=True, borderType=cv2.BORDER_REFLECT)

    mL, mR = box(L), box(R)
    vL = np.maximum(box(L * L) - mL * mL, 0.0)
    vR = np.maximum(box(R * R) - mR * mR, 0.0)
    cl, cr = _census_codes(L, int(census_window)), _census_codes(R, int(census_window))
    cw = np.float32(census_weight / (census_window * census_window - 1))
    nw = np.float32(ncc_weight)
    if colour_weight > 0:
        Lc, Rc = _colour_planes(left, L), _colour_planes(right, R)
        if Lc.shape[2] != Rc.shape[2]:  # one colour, one grey image: grey both
            Lc, Rc = L[..., None], R[..., None]
    C = np.empty((h, w, n_d), dtype=np.float32)
    for j, d in enumerate(range(dmin, dmax + 1)):
        Rs = _shift_cols(R, d)
        cov = box(L * Rs) - mL * _shift_cols(mR, d)
        ncc = cov / np.sqrt(vL * _shift_cols(vR, d) + np.float32(1e-2))
        c = cw * np.bitwise_count(cl ^ _shift_cols(cr, d)).astype(np.float32) + nw * (1.0 - ncc)
        if colour_weight > 0:
            ad = np.abs(Lc - _shift_cols(Rc, d)).mean(axis=2)
            c += np.float32(colour_weight) * (1.0 - np.exp(-ad / np.float32(colour_lambda)))
        c[:, :d] = _SGM_INVALID
        C[:, :, j] = c
    return C


def _sgm_step(prev: NDArray[np.float32], cost: NDArray[np.float32], p1: float,
              p2: NDArray[np.float32]) -> NDArray[np.float32]:
    """One SGM recursion step over a whole line of pixels: ``prev`` and ``cost`` (N, D), ``p2``
    (N, 1); returns ``cost + min(prev_d, prev_d-1 + P1, prev_d+1 + P1, min prev + P2) - min prev``."""
    m = prev.min(axis=1, keepdims=True)
    t = np.minimum(prev, m + p2)
    np.minimum(t[:, 1:], prev[:, :-1] + np.float32(p1), out=t[:, 1:])
    np.minimum(t[:, :-1], prev[:, 1:] + np.float32(p1), out=t[:, :-1])
    t -= m
    t += cost
    return t


def sgm_aggregate(
    cost: NDArray[np.float32], guide: ArrayLike, p1: float = SGM_P1, p2: float = SGM_P2,
    p2_gradient: float = SGM_P2_GRADIENT, paths: int = 8, p2_colour: bool = False, integer_units: bool = False,
) -> NDArray[np.float32]:
    """Semi-global aggregation of a cost volume along 8 (or 4) scanline directions.

    For each direction r, ``L_r(p, d) = C(p, d) + min(L_r(p - r, d), L_r(p - r, d +- 1) + P1,
    min_k L_r(p - r, k) + P2(p)) - min_k L_r(p - r, k)`` (Hirschmuller 2008), with
    ``P2(p) = max(P1, p2 / (1 + |I(p) - I(p - r)| / p2_gradient))``, so that disparity jumps
    cost less across intensity edges; the result is ``sum_r L_r``. Each recursion step runs
    vectorised over a whole column (horizontal paths) or row (vertical and diagonal paths).

    Parameters
    ----------
    cost : ndarray, shape (H, W, D), float32
        Matching costs (lower is better), e.g. :func:`sgm_cost_volume`.
    guide : array_like, shape (H, W) or (H, W, 3)
        The reference image of the volume (grey levels set ``P2``).
    p1, p2 : float
        Penalties of a 1 px disparity change and of a larger jump, in cost units.
    p2_gradient : float
        Grey-level difference (0..255) that halves ``P2``; 0 keeps ``P2`` constant.
    paths : {8, 4}
        Horizontal and vertical paths, plus the four diagonals for 8.
    p2_colour : bool
        Take ``|I(p) - I(p - r)|`` as the CIELab colour difference of the guide (:func:`to_lab`;
        ``p2_gradient`` then in CIELab units) instead of the grey-level one, so that jumps are
        also cheap between surfaces of equal brightness but different colour.
    integer_units : bool
        Costs and penalties are whole units (the 16-bit volumes of :func:`sgm_refined_disparity`):
        round each ``P2(p)`` to a whole unit as its kernel does (the sums stay exact in float32).

    Returns
    -------
    ndarray, shape (H, W, D), float32
        Aggregated costs.

    References
    ----------
    H. Hirschmuller, "Stereo processing by semiglobal matching and mutual information",
    IEEE TPAMI 30(2), 328-341, 2008.
    """
    C = np.asarray(cost, dtype=np.float32)
    if C.ndim != 3:
        raise InputError(f"cost must be an (H, W, D) volume, got shape {C.shape}")
    if paths not in (4, 8):
        raise InputError(f"paths must be 4 or 8, got {paths!r}")
    if not 0 <= p1 <= p2:
        raise InputError(f"penalties must satisfy 0 <= p1 <= p2, got {p1} and {p2}")
    h, w, _ = C.shape
    I: NDArray[np.float32] = to_lab(guide, "guide") if p2_colour else to_gray(guide, "guide")
    if I.shape[:2] != (h, w):
        raise InputError(f"guide is {I.shape[1]}x{I.shape[0]} px but the volume is {w}x{h} px")
    return _aggregate_numpy(C, I, np.float32(p1), p2, p2_gradient, paths, integer_units)


def _aggregate_numpy(C: NDArray[np.float32], I: NDArray[np.float32], f1: np.float32, p2: float, p2_gradient: float,
                     paths: int, integer_units: bool) -> NDArray[np.float32]:
    """The recursion of :func:`sgm_aggregate` with the guide ``I`` (grey (H, W) or colour (H, W, c))."""
    h, w, _ = C.shape

    def pen(a: NDArray[np.float32], b: NDArray[np.float32]) -> NDArray[np.float32]:
        if p2_gradient <= 0:
            return np.full((len(a), 1), p2, dtype=np.float32)
        diff = np.sqrt(np.square(a - b).sum(axis=-1)) if a.ndim == 2 else np.abs(a - b)
        x = np.float32(p2) / (1.0 + diff / np.float32(p2_gradient))
        if integer_units:  # the kernel's rounding of P2 to whole cost units
            x = np.floor(x + np.float32(0.5))
        return np.maximum(x, f1)[:, None]

    S = np.zeros_like(C)
    for sgn in (1, -1):  # along rows, all rows at once
        cols = range(w) if sgn > 0 else range(w - 1, -1, -1)
        prev = None
        for u in cols:
            prev = C[:, u, :].copy() if prev is None else _sgm_step(prev, C[:, u, :], f1, pen(I[:, u], I[:, u - sgn]))
            S[:, u, :] += prev
    col_steps = (0, 1, -1) if paths == 8 else (0,)
    for sv in (1, -1):  # along columns and diagonals, all columns at once
        rows = range(h) if sv > 0 else range(h - 1, -1, -1)
        for du in col_steps:
            prev = None
            for v in rows:
                if prev is None:
                    prev = C[v].copy()
                else:
                    # predecessor of (v, u) is (v - sv, u - du); a path entering the image starts at 0
                    q, Iq = prev, I[v - sv]
                    if du != 0:
                        q = np.zeros_like(prev)
                        Iq = I[v].copy()
                        if du > 0:
                            q[1:], Iq[1:] = prev[:-1], I[v - sv, :-1]
                        else:
                            q[:-1], Iq[:-1] = prev[1:], I[v - sv, 1:]
                    prev = _sgm_step(q, C[v], f1, pen(I[v], Iq))
                S[v] += prev
    return S


def _wta(S: NDArray[np.float32], subpixel: bool, confidence: bool = True) -> tuple[NDArray[np.float64], NDArray[np.float64] | None]:
    """Winner-take-all index (...) of aggregated costs (..., D) with a parabolic sub-pixel
    offset, and (``confidence``) ``1 - best / second best`` with the second best more than 2
    disparities from the best, 0..1."""
    D = S.shape[-1]
    k = S.argmin(axis=-1)
    conf = None
    if confidence:
        best = np.take_along_axis(S, k[..., None], -1)[..., 0].astype(np.float64)
        far = np.abs(np.arange(D) - k[..., None]) > 2
        second = np.where(far, S, np.inf).min(axis=-1).astype(np.float64)
        with np.errstate(divide="ignore", invalid="ignore"):
            conf = np.clip(np.where(np.isfinite(second) & (second > 0), 1.0 - best / second, 1.0), 0.0, 1.0)
    d = k.astype(np.float64)
    if subpixel and D >= 3:
        kk = np.clip(k, 1, D - 2)
        a = np.take_along_axis(S, (kk - 1)[..., None], -1)[..., 0].astype(np.float64)
        b = np.take_along_axis(S, kk[..., None], -1)[..., 0].astype(np.float64)
        c = np.take_along_axis(S, (kk + 1)[..., None], -1)[..., 0].astype(np.float64)
        den = a - 2.0 * b + c
        ok = (k == kk) & (den > 0)
        d = d + np.where(ok, 0.5 * (a - c) / np.where(ok, den, 1.0), 0.0)
    return d, conf


def _right_view(C: NDArray[np.float32], dmin: int) -> NDArray[np.float32]:
    """The cost volume referenced to the right image: ``CR[v, x, j] = C[v, x + d, j]``."""
    _, w, D = C.shape
    CR = np.full_like(C, _SGM_INVALID)
    for j in range(D):
        d = j + dmin
        CR[:, : w - d, j] = C[:, d:, j]
    return CR


def sgm_disparity(
    left: ArrayLike, right: ArrayLike, max_disparity: int, min_disparity: int = 0, *,
    census_window: int = 7, ncc_window: int = 3, p1: float = SGM_P1, p2: float = SGM_P2,
    p2_gradient: float = SGM_P2_GRADIENT, paths: int = 8, subpixel: bool = True, lr_check: bool = False,
    lr_tolerance_px: float = 1.0, return_confidence: bool = False,
    census_weight: float = 0.5, ncc_weight: float = 0.25, p2_colour: bool = False,
    colour_weight: float = 0.0, colour_lambda: float = 10.0,
) -> NDArray[np.float32] | tuple[NDArray[np.float32], NDArray[np.float32]]:
    """Dense disparity of a rectified pair by semi-global matching of our census + NCC cost.

    :func:`sgm_cost_volume` (census over ``census_window`` px plus ``1 - NCC`` over
    ``ncc_window`` px) is aggregated by :func:`sgm_aggregate` (Hirschmuller 2008, ``paths``
    directions, intensity-adapted ``P2``), each pixel takes the disparity of least aggregated
    cost (winner-take-all) refined with a parabola. ``lr_check`` aggregates the volume seen
    from the right image too and sets NaN where the two disparity maps disagree by more than
    ``lr_tolerance_px``. On the 741x500 Motorcycle pair with 81 disparities: a 120 MB volume,
    a few seconds on one core (twice that with ``lr_check``).

    Parameters
    ----------
    left, right : array_like, shape (H, W) or (H, W, 3)
        Rectified images (uint8 RGB or grey), the same size.
    max_disparity, min_disparity : int
        Disparity range searched, pixels (``u_left - u_right``), inclusive.
    census_window, ncc_window, p1, p2, p2_gradient, paths
        See :func:`sgm_cost_volume` and :func:`sgm_aggregate`. The defaults were chosen on
        Motorcycle samples with seeds 1 to 3 (costs in 0..1, penalties in the same units).
    census_weight, ncc_weight, colour_weight, colour_lambda, p2_colour
        See :func:`sgm_cost_volume` and :func:`sgm_aggregate`.
    subpixel : bool
        Parabolic sub-pixel refinement.
    lr_check : bool
        Left-right consistency check (NaN where it fails).
    lr_tolerance_px : float
        Its tolerance, pixels.
    return_confidence : bool
        Also return the confidence ``1 - best / second best`` aggregated cost (second best
        more than 2 disparities away), 0..1.

    Returns
    -------
    disparity : ndarray, shape (H, W), float32
        Pixels; NaN where no disparity of the range fits in the right image or the check
        failed.
    confidence : ndarray, shape (H, W), float32
        Only with ``return_confidence``.

    References
    ----------
    H. Hirschmuller, "Stereo processing by semiglobal matching and mutual information",
    IEEE TPAMI 30(2), 328-341, 2008.
    """
    C = sgm_cost_volume(left, right, max_disparity, min_disparity, census_window, ncc_window, census_weight,
                        ncc_weight, colour_weight, colour_lambda)
    dmin = int(min_disparity)
    S = sgm_aggregate(C, left, p1, p2, p2_gradient, paths, p2_colour)
    k, conf = _wta(S, subpixel, return_confidence)
    del S
    disp = (k + dmin).astype(np.float32)
    disp[:, : min(dmin, disp.shape[1])] = np.nan  # no candidate inside the right image
    if lr_check:
        disp_r = _sgm_right_disparity(C, right, dmin, subpixel, p1, p2, p2_gradient, paths, p2_colour)
        del C
        with np.errstate(invalid="ignore"):
            disp[~(np.abs(disp - _back_disparity(disp, disp_r)) <= lr_tolerance_px)] = np.nan
    if return_confidence:
        assert conf is not None
        conf = conf.astype(np.float32)
        conf[np.isnan(disp)] = 0.0
        return disp, conf
    return disp


def _sgm_right_disparity(C: NDArray[np.float32], right: ArrayLike, dmin: int, subpixel: bool, p1: float,
                         p2: float, p2_gradient: float, paths: int, p2_colour: bool = False) -> NDArray[np.float64]:
    """Disparity map (H, W) of the right image from the same cost volume, for the left-right
    check (``u_left = x_right + d``)."""
    SR = sgm_aggregate(_right_view(C, dmin), right, p1, p2, p2_gradient, paths, p2_colour)
    kr, _ = _wta(SR, subpixel, False)
    disp_r = kr + dmin
    w = disp_r.shape[1]
    disp_r[np.arange(w)[None, :].repeat(disp_r.shape[0], 0) + dmin > w - 1] = np.nan
    return disp_r


def _back_disparity(disp: NDArray[Any], disp_r: NDArray[np.float64]) -> NDArray[np.float64]:
    """Right-map disparity (H, W) at each left pixel's match ``u - disp`` (nearest pixel), NaN
    where the match is unknown or outside the image."""
    h, w = disp.shape
    x = np.arange(w, dtype=np.float64)[None, :] - disp.astype(np.float64)
    return _read_rows(disp_r, x, np.arange(h)[:, None].repeat(w, 1))


def sgm_refine(
    disparity: ArrayLike, disparity_right: ArrayLike, guide: ArrayLike, *, tolerance_px: float = 1.0,
    radius: int = WMF_RADIUS, gamma_c: float = WMF_GAMMA_C, gamma_p: float = WMF_GAMMA_P,
    passes: int = WMF_PASSES, pixels: ArrayLike | None = None, kernels: bool = True,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Repair a left disparity map at depth edges: left-right check, then a colour-guided
    weighted median of the consistent disparities.

    A left pixel (u, v) is consistent when the right map at its match ``round(u - d)`` differs
    from d by at most ``tolerance_px``. Then, ``passes`` times, every pixel's disparity becomes
    the weighted median of the consistent pixels q in the ``(2 radius + 1)^2`` window around
    it, weighted by ``exp(-dE(p, q) / gamma_c - |p - q| / gamma_p)`` with dE the CIELab
    distance in the guide (the weighted median filter used to post-process stereo maps, e.g.
    Ma et al., "Constant time weighted median filtering for stereo matching and beyond",
    ICCV 2013). Near a depth edge the pixels of the pixel's own colour, and thus most often of
    its own surface, outvote the disparities that semi-global matching smeared across the
    edge ("foreground fattening"); inconsistent pixels (mismatches) never vote. Later passes
    filter the previous pass's output with the same consistent set.

    Parameters
    ----------
    disparity : array_like, shape (H, W)
        Left disparity map, pixels (``u_left - u_right``), NaN where unknown.
    disparity_right : array_like, shape (H, W)
        Right disparity map of the same pair (``u_left = u_right + d``), NaN where unknown.
    guide : array_like, shape (H, W, 3) or (H, W)
        The left image (RGB; grey images use lightness only).
    tolerance_px : float
        Left-right check tolerance, pixels.
    radius : int
        Window half size, pixels.
    gamma_c, gamma_p : float
        Colour (CIELab units) and distance (pixels) scales of the weights.
    passes : int
        Filter passes (>= 1).
    pixels : array_like, shape (N, 2), optional
        (u, v) integer pixels: the last pass is computed only there and the result is (N,).
    kernels : bool
        The numba median (default) or its numpy reference.

    Returns
    -------
    disparity : ndarray, shape (H, W) or (N,)
        Refined disparity, pixels; NaN where the input is NaN.
    support : ndarray, same shape
        Share of the last median's weight within 1 px of it, 0..1 (0 where no consistent
        pixel voted or the input is NaN): a confidence.
    """
    D = np.asarray(disparity, dtype=np.float64)
    DR = np.asarray(disparity_right, dtype=np.float64)
    if D.ndim != 2 or D.shape != DR.shape:
        raise InputError(f"disparity maps must both be (H, W), got {D.shape} and {DR.shape}")
    if isinstance(radius, bool) or int(radius) != radius or radius < 1:
        raise InputError(f"radius must be a positive integer (pixels), got {radius!r}")
    if isinstance(passes, bool) or int(passes) != passes or passes < 1:
        raise InputError(f"passes must be a positive integer, got {passes!r}")
    if not (gamma_c > 0 and gamma_p > 0):
        raise InputError(f"gamma_c and gamma_p must be positive, got {gamma_c} and {gamma_p}")
    lab = to_lab(guide, "guide").astype(np.float64)
    if lab.shape[:2] != D.shape:
        raise InputError(f"guide is {lab.shape[1]}x{lab.shape[0]} px but the maps are {D.shape[1]}x{D.shape[0]} px")
    if lab.shape[2] == 1:
        lab = np.concatenate([lab, np.zeros(lab.shape[:2] + (2,))], axis=2)
    last: NDArray[np.int64] | None = None
    if pixels is not None:
        last = np.asarray(pixels, dtype=np.int64).reshape(-1, 2)
        h, w = D.shape
        if len(last) and (last.min() < 0 or (last[:, 0] >= w).any() or (last[:, 1] >= h).any()):
            raise InputError("pixels must lie inside the maps")
    return _refine(D, DR, lab, tolerance_px, int(radius), gamma_c, gamma_p, int(passes), last, kernels)


def _refine(D: NDArray[np.float64], DR: NDArray[np.float64], lab: NDArray[np.float64], tolerance_px: float,
            radius: int, gamma_c: float, gamma_p: float, passes: int, last: NDArray[np.int64] | None,
            kernels: bool) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """:func:`sgm_refine` of checked arguments (``lab`` (H, W, 3) float64, ``last`` the pixels or None)."""
    from .depth_kernels import weighted_median as kernel

    weighted_median = kernel if kernels else _weighted_median_numpy
    known = np.isfinite(D)
    with np.errstate(invalid="ignore"):
        valid = known & (np.abs(D - _back_disparity(D, DR)) <= tolerance_px)
    if last is None:  # every known pixel, every pass
        vs, us = np.nonzero(known)
        every = np.column_stack([us, vs]).astype(np.int64)
    cur = D.copy()
    for i in range(int(passes)):
        if i == passes - 1 and last is not None:
            med, sup = weighted_median(cur, valid, lab, last, int(radius), gamma_c, gamma_p)
            bad = ~known[last[:, 1], last[:, 0]]
            med[bad], sup[bad] = np.nan, 0.0
            return med, sup
        if last is None:
            todo = every
        else:  # only the pixels that the remaining passes read (same values)
            from scipy.ndimage import binary_dilation

            seed = np.zeros(D.shape, dtype=bool)
            seed[last[:, 1], last[:, 0]] = True
            reach = 2 * int(radius) * (int(passes) - 1 - i) + 1
            need = binary_dilation(seed, structure=np.ones((reach, reach), dtype=bool)) & known
            todo = np.column_stack(np.nonzero(need)[::-1]).astype(np.int64)
        med, sup = weighted_median(cur, valid, lab, todo, int(radius), gamma_c, gamma_p)
        nxt = np.full_like(cur, np.nan)
        nxt[todo[:, 1], todo[:, 0]] = med
        cur = nxt
    support = np.zeros_like(cur)
    support[vs, us] = sup
    return cur, support


def _read_rows(img: NDArray[np.float64], u: NDArray[np.float64], v: NDArray[np.int64]) -> NDArray[np.float64]:
    """``img[v, round(u)]`` (same shape as ``u``), NaN where ``u`` is NaN or outside the image."""
    w = img.shape[1]
    with np.errstate(invalid="ignore"):
        ui = np.round(np.nan_to_num(u, nan=-1.0)).astype(np.int64)
    ok = np.isfinite(u) & (ui >= 0) & (ui < w)
    out = np.full(u.shape, np.nan)
    out[ok] = img[v[ok], ui[ok]]
    return out


def _sgm_match_points(
    left: ArrayLike, right: ArrayLike, pts: NDArray[np.float64], min_disparity: float, max_disparity: float | None,
    subpixel: bool, lr_check: bool, lr_tolerance_px: float, refine: bool = False,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``match_along_epipolar(..., rectified=True, support="sgm")``: the aggregated volume of
    :func:`sgm_disparity` (default parameters) read at the points' nearest pixels;
    ``support="sgm-refined"`` (``refine``): :func:`sgm_refined_disparity` over the points'
    bounding box (``roi``) read there, its weighted median's support as the confidence."""
    h, w = to_gray(left, "left").shape
    if max_disparity is None:
        lo, max_disparity = disparity_range(left, right)
        min_disparity = max(float(min_disparity), float(lo))
    dmin, dmax = int(np.ceil(min_disparity)), int(np.floor(max_disparity))
    if dmin < 0:
        raise InputError(f"support='sgm' needs min_disparity >= 0, got {min_disparity}")
    if dmax >= w:
        raise InputError(f"max_disparity must be below the image width ({w} px), got {max_disparity}")
    if dmax < dmin:
        raise InputError(f"no integer disparity in [{min_disparity}, {max_disparity}] for support='sgm'")
    iu = np.round(pts[:, 0]).astype(np.int64)
    iv = np.round(pts[:, 1]).astype(np.int64)
    ok = (iu >= dmin) & (iu < w) & (iv >= 0) & (iv < h)
    matches = np.full((len(pts), 2), np.nan)
    conf = np.zeros(len(pts))
    if refine:
        if ok.any():
            lo, hi = np.array([iu[ok].min(), iv[ok].min()]), np.array([iu[ok].max(), iv[ok].max()])
            res = sgm_refined_disparity(left, right, dmax, dmin, roi=(int(lo[0]), int(lo[1]), int(hi[0] - lo[0] + 1),
                                                                     int(hi[1] - lo[1] + 1)),
                                        lr_check=lr_check, lr_tolerance_px=lr_tolerance_px, return_confidence=True)
            d, c = res[0][iv[ok], iu[ok]], res[1][iv[ok], iu[ok]]
            matches[ok, 0] = pts[ok, 0] - d
            matches[ok, 1] = pts[ok, 1]
            conf[ok] = c
        matches[~np.isfinite(matches[:, 0])] = np.nan
        conf[~np.isfinite(matches[:, 0])] = 0.0
        return matches, conf
    C = sgm_cost_volume(left, right, dmax, dmin)
    S = sgm_aggregate(C, left)
    if ok.any():
        k, c = _wta(S[iv[ok], iu[ok]], subpixel, True)
        assert c is not None
        matches[ok, 0] = pts[ok, 0] - (k + dmin)
        matches[ok, 1] = pts[ok, 1]
        conf[ok] = c
    del S
    if lr_check:
        disp_r = _sgm_right_disparity(C, right, dmin, subpixel, SGM_P1, SGM_P2, SGM_P2_GRADIENT, 8)
        back = matches.copy()
        back[:, 0] = matches[:, 0] + _read_rows(disp_r, matches[:, 0], np.clip(iv, 0, h - 1))
        good = left_right_check(pts, back, lr_tolerance_px)
        matches[~good] = np.nan
        conf[~good] = 0.0
    return matches, conf




# --------------------------------------------------------------------------------------------
# the refined matcher: numba kernels on the range needed, by region
# --------------------------------------------------------------------------------------------
def _weighted_median_numpy(disp: NDArray[np.float64], valid: NDArray[np.bool_], lab: NDArray[np.float64],
                           pixels: NDArray[np.int64], radius: int, gamma_c: float,
                           gamma_p: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """numpy reference of :func:`pointloc.depth_kernels.weighted_median` (same arguments)."""
    h, w = disp.shape
    dv, du = np.mgrid[-radius : radius + 1, -radius : radius + 1]
    du, dv = du.ravel(), dv.ravel()
    spatial = np.sqrt(du * du + dv * dv) / gamma_p
    med = np.empty(len(pixels))
    sup = np.empty(len(pixels))
    for a in range(0, len(pixels), 20000):
        p = pixels[a : a + 20000]
        uu, vv = p[:, :1] + du[None, :], p[:, 1:] + dv[None, :]
        inside = (uu >= 0) & (uu < w) & (vv >= 0) & (vv < h)
        uc, vc = np.clip(uu, 0, w - 1), np.clip(vv, 0, h - 1)
        ok = inside & valid[vc, uc]
        e = lab[vc, uc] - lab[p[:, 1], p[:, 0]][:, None, :]
        wts = np.where(ok, np.exp(-np.sqrt(np.sum(e * e, axis=2)) / gamma_c - spatial[None, :]), 0.0)
        vals = np.where(ok, disp[vc, uc], np.inf)
        order = np.argsort(vals, axis=1, kind="stable")
        sv, sw = np.take_along_axis(vals, order, 1), np.take_along_axis(wts, order, 1)
        total = sw.sum(axis=1)
        k = np.argmax(np.cumsum(sw, axis=1) >= 0.5 * total[:, None], axis=1)
        m = sv[np.arange(len(p)), k]
        none = ~ok.any(axis=1)
        m[none] = disp[p[none, 1], p[none, 0]]
        with np.errstate(invalid="ignore", divide="ignore"):
            s = np.where(none, 0.0, np.sum(np.where(np.abs(vals - m[:, None]) <= 1.0, wts, 0.0), axis=1) / total)
        med[a : a + len(p)], sup[a : a + len(p)] = m, s
    return med, sup


class _Pair:
    """The per-image inputs of the refined matcher, computed once for the whole pair."""

    def __init__(self, left: ArrayLike, right: ArrayLike,
                 gray: tuple[NDArray[np.float32], NDArray[np.float32]] | None = None) -> None:
        """``gray``: the pair's grey images (:func:`_gray_pair`) when already computed."""
        import cv2

        cfg = SGM_REFINED
        if int(cfg["census_window"]) > 5:  # the kernel's census codes have 32 bits
            raise InputError(f"the refined matcher's census window must be 3 or 5 px, got {cfg['census_window']}")
        self.L, self.R = _gray_pair(left, right) if gray is None else gray
        k = (int(cfg["ncc_window"]),) * 2

        def box(x: NDArray[np.float32]) -> NDArray[np.float32]:
            return cv2.boxFilter(x, cv2.CV_32F, k, normalize=True, borderType=cv2.BORDER_REFLECT)

        self.mL, self.mR = box(self.L), box(self.R)
        self.vL = np.maximum(box(self.L * self.L) - self.mL * self.mL, 0.0)
        self.vR = np.maximum(box(self.R * self.R) - self.mR * self.mR, 0.0)
        from . import depth_kernels as dk

        self.cl, self.cr = (np.empty(self.L.shape, dtype=np.uint32) for _ in range(2))  # 3 px: 8 bits
        dk._census(self.L, int(cfg["census_window"]) // 2, self.cl)
        dk._census(self.R, int(cfg["census_window"]) // 2, self.cr)
        Lc, Rc = _colour_planes(left, self.L), _colour_planes(right, self.R)
        grey_both = Lc.shape[2] != Rc.shape[2]
        if grey_both:  # one colour, one grey image: grey both
            Lc, Rc = self.L[..., None], self.R[..., None]
        self.Lc, self.Rc = np.ascontiguousarray(Lc), np.ascontiguousarray(Rc)
        self.Lp = np.ascontiguousarray(np.moveaxis(self.Lc, 2, 0))  # planar (c, H, W) for the kernel
        self.Rp = np.ascontiguousarray(np.moveaxis(self.Rc, 2, 0))
        # the right image's arrays mirrored left-right for the cost kernel
        self.Rm, self.mRm, self.vRm, self.crm = (np.ascontiguousarray(x[:, ::-1])
                                                 for x in (self.R, self.mR, self.vR, self.cr))
        self.Rpm = np.ascontiguousarray(self.Rp[:, :, ::-1])
        self.lab = to_lab(left, "left")
        self.left, self.right = left, right
        self.shape = self.L.shape


def _p2_maps(lab: NDArray[np.float32], f1: np.float32, p2: float, grad: float, paths: int) -> NDArray[np.float32]:
    """P2 (k, H, W) between each pixel and its neighbour to the left, above, above-left and
    above-right (k = 0..3; 0..1 for 4 paths) in whole units, as :func:`_aggregate_numpy`
    rounds it (0 where there is no such neighbour)."""
    from . import depth_kernels as dk

    h, w = lab.shape[:2]
    out = np.zeros((4 if paths == 8 else 2, h, w), dtype=np.float32)
    if grad <= 0:
        out[0, :, 1:] = out[1, 1:] = np.float32(np.floor(p2 + 0.5))
        if paths == 8:
            out[2, 1:, 1:] = out[3, 1:, :-1] = np.float32(np.floor(p2 + 0.5))
        return out
    dk._p2_maps(np.ascontiguousarray(lab, dtype=np.float32), np.float32(f1), np.float32(p2), np.float32(grad), out)
    return out


def _median_repair(dl: NDArray[np.float32], cl: NDArray[np.float32], dr: NDArray[np.float32],
                   lab: NDArray[np.float32], block: tuple[slice, slice],
                   kernels: bool) -> tuple[NDArray[np.float32], NDArray[np.float32]]:
    """The refined matcher's repair of a region's maps, in ``block``: the left-right check, then
    at the pixels within ``median_reach`` px of an inconsistent one the colour-guided weighted
    median (:func:`sgm_refine`'s weights, window ``median_radius``) of the consistent ones,
    its support the confidence; the other pixels keep their disparity and confidence ``cl``
    (NaN where ``cl`` is 0: no distinct minimum)."""
    import cv2

    from . import depth_kernels as dk

    cfg = SGM_REFINED
    r, reach = int(cfg["median_radius"]), int(cfg["median_reach"])
    known = np.isfinite(dl)
    if kernels:
        valid = np.empty(dl.shape, dtype=bool)
        dk._lr_consistent(np.ascontiguousarray(dl), np.ascontiguousarray(dr), 1.0, valid)
    else:
        with np.errstate(invalid="ignore"):
            valid = known & (np.abs(dl - _back_disparity(dl, dr.astype(np.float64))) <= 1.0)
    near = cv2.dilate((~valid).astype(np.uint8), np.ones((2 * reach + 1,) * 2, np.uint8)) > 0
    need = (known & near)[block]
    disp, conf = dl[block].copy(), cl[block].copy()
    vs, us = np.nonzero(need)
    px = np.column_stack([us + block[1].start, vs + block[0].start]).astype(np.int64)
    lab3 = lab if lab.shape[2] == 3 else np.concatenate([lab, np.zeros(lab.shape[:2] + (2,), lab.dtype)], axis=2)
    if len(px) and kernels:
        dv, du = np.mgrid[-r : r + 1, -r : r + 1]
        offs = np.column_stack([du.ravel(), dv.ravel()]).astype(np.int64)
        spatial = np.exp(-np.sqrt((offs.astype(np.float64) ** 2).sum(axis=1)) / WMF_GAMMA_P).astype(np.float32)
        step = WMF_GAMMA_C / 64.0
        table = np.exp(-np.arange(0.0, 30.0 * WMF_GAMMA_C + 2 * step, step) / WMF_GAMMA_C).astype(np.float32)
        table[-1] = 0.0
        pad = ((r, r), (r, r))
        lo = int(np.floor(np.nanmin(dl))) if known.any() else 0
        hi = int(np.ceil(np.nanmax(dl))) if known.any() else 0
        med = np.empty(len(px), dtype=np.float32)
        sup = np.empty(len(px), dtype=np.float32)
        labp = np.ascontiguousarray(np.pad(np.moveaxis(lab3.astype(np.float32), 2, 0), ((0, 0),) + pad))
        dk._weighted_median_hist(np.pad(np.where(valid, dl, 0.0).astype(np.float32), pad),
                                 np.pad(valid.astype(np.float32), pad), labp,
                                 np.ascontiguousarray(dl), px, r, spatial, table, step, lo, hi - lo + 2, med, sup)
    elif len(px):
        med, sup = _weighted_median_numpy(dl.astype(np.float64), valid, lab3.astype(np.float64), px, r,
                                          WMF_GAMMA_C, WMF_GAMMA_P)
    disp[conf <= 0] = np.nan  # no distinct minimum (e.g. no texture at all): unknown
    if len(px):
        disp[vs, us], conf[vs, us] = med, sup
    conf[~np.isfinite(disp)] = 0.0
    return disp, conf


def _region(pair: _Pair, dmin: int, dmax: int, rows: tuple[int, int], cols: tuple[int, int],
            kernels: bool) -> tuple[NDArray[np.float32], NDArray[np.float32], NDArray[np.float32]]:
    """Left disparity map, its confidence ``1 - best / second best`` and the right map
    (float32, region-sized) of the region rows x cols, before the median."""
    from . import depth_kernels as dk

    cfg = SGM_REFINED
    (r0, r1), (c0, c1) = rows, cols
    nd = dmax - dmin + 1
    scale = float(COST_SCALE)
    invalid = int(round(_SGM_INVALID * scale))
    p1 = int(round(cfg["p1"] * scale))
    p2, grad = float(cfg["p2"] * scale), float(cfg["p2_gradient"])
    lab = np.ascontiguousarray(pair.lab[r0:r1, c0:c1])
    if kernels:
        C = np.empty((r1 - r0, c1 - c0, nd), dtype=np.uint16)
        dk._cost_volume(pair.L, pair.Rm, pair.mL, pair.vL, pair.mRm, pair.vRm, pair.cl, pair.crm, pair.Lp, pair.Rpm,
                        dmin, r0, c0, int(cfg["ncc_window"]) // 2,
                        cfg["census_weight"] / (cfg["census_window"] ** 2 - 1), cfg["ncc_weight"],
                        cfg["colour_weight"], cfg["colour_lambda"], scale, invalid, C)
        disp, conf, disp_r = (np.empty(C.shape[:2], dtype=np.float32) for _ in range(3))
        dk._aggregate(C, _p2_maps(lab, np.float32(p1), p2, grad, int(cfg["paths"])), float(p1), int(cfg["paths"]),
                      dmin, np.empty(C.shape, dtype=np.uint16), disp, conf, disp_r)
        del C
    else:  # the numpy reference: float costs rounded to the same whole units
        Cf = sgm_cost_volume(pair.left, pair.right, dmax, dmin, cfg["census_window"], cfg["ncc_window"],
                             cfg["census_weight"], cfg["ncc_weight"], cfg["colour_weight"], cfg["colour_lambda"])
        Cq = np.clip(np.floor(Cf[r0:r1, c0:c1] * np.float32(scale) + np.float32(0.5)), 0, invalid)
        S = _aggregate_numpy(Cq, pair.lab[r0:r1, c0:c1], np.float32(p1), p2, grad, int(cfg["paths"]), True)
        disp, disp_r = _winners_numpy(S, dmin, False), _winners_numpy(S, dmin, True)
        _, c = _wta(S, False, True)
        assert c is not None
        conf = c.astype(np.float32)
    disp[:, : max(0, min(dmin - c0, disp.shape[1]))] = np.nan  # no candidate inside the right image
    return disp, conf, disp_r


def _winners_numpy(S: NDArray[Any], dmin: int, right: bool) -> NDArray[np.float32]:
    """numpy reference of :func:`pointloc.depth_kernels._winners_row` (the whole volume at once)."""
    h, w, D = S.shape
    V = S.astype(np.float64)
    if right:
        SR = np.full_like(V, np.inf)
        for j in range(D):
            if j + dmin < w:
                SR[:, : w - j - dmin, j] = V[:, j + dmin :, j]
        V = SR
    k = np.argmin(V, axis=2)
    best = np.take_along_axis(V, k[..., None], 2)[..., 0]
    d = k.astype(np.float64)
    if D >= 3:
        kk = np.clip(k, 1, D - 2)
        a = np.take_along_axis(V, (kk - 1)[..., None], 2)[..., 0]
        c = np.take_along_axis(V, (kk + 1)[..., None], 2)[..., 0]
        with np.errstate(invalid="ignore"):
            den = a - 2.0 * best + c
            ok = (k == kk) & np.isfinite(c) & (den > 0)
            d += np.where(ok, 0.5 * (a - c) / np.where(ok, den, 1.0), 0.0)
    d += dmin
    d[~np.isfinite(best)] = np.nan
    return d.astype(np.float32)


def check_disparity_range(min_disparity: float, max_disparity: float, width: int) -> tuple[int, int]:
    """The integer range ``0 <= min_disparity <= max_disparity < width`` or an InputError naming it."""
    for name, x in (("min_disparity", min_disparity), ("max_disparity", max_disparity)):
        if isinstance(x, bool) or not np.isfinite(x) or int(x) != x:
            raise InputError(f"{name} must be a whole number of pixels, got {x!r}")
    dmin, dmax = int(min_disparity), int(max_disparity)
    if dmin < 0:
        raise InputError(f"min_disparity must be >= 0 px, got {dmin}")
    if dmax >= width:
        raise InputError(f"max_disparity must be below the image width ({width} px), got {dmax}")
    if dmax < dmin:
        raise InputError(f"max_disparity ({dmax}) is below min_disparity ({dmin})")
    return dmin, dmax


def disparity_range(left: ArrayLike, right: ArrayLike | None = None, *, rig: Any = None,
                    depth_range: tuple[float, float] | None = None, margin_px: int = 8) -> tuple[int, int]:
    """Disparity range (pixels, inclusive) to search in a rectified pair.

    With a rectified ``rig`` and ``depth_range`` (near, far metres): ``f T / far - doffs`` to
    ``f T / near - doffs`` (``doffs`` the right principal point's offset ``cx_r - cx_l``).
    Otherwise a coarse pass: the refined matcher on the pair shrunk 4 times, over all
    disparities up to its width, left-right checked; the 0.5th to 99.5th percentile of its
    disparities, times 4, widened by ``margin_px`` plus 10 %. Clipped to ``0..width - 1``.

    Parameters
    ----------
    left, right : array_like, shape (H, W) or (H, W, 3)
        Rectified images (``right`` may be omitted with a rig).
    rig : StereoRig, optional
        Rectified rig (pinhole cameras side by side, x baseline).
    depth_range : (float, float), optional
        Nearest and farthest depth, metres (with ``rig``).
    margin_px : int
        Extra disparities on both sides of the coarse range, pixels.

    Returns
    -------
    (int, int)
        ``(min_disparity, max_disparity)``.
    """
    import cv2

    w = to_gray(left, "left").shape[1]
    if rig is not None or depth_range is not None:
        if rig is None or depth_range is None:
            raise InputError("give both rig and depth_range (or neither, for a coarse pass)")
        near, far = (float(x) for x in depth_range)
        if not 0 < near < far:
            raise InputError(f"depth_range must be 0 < near < far metres, got {depth_range}")
        fT = float(rig.left.fx) * float(rig.baseline)
        doffs = float(rig.right.cx - rig.left.cx)
        lo, hi = int(np.floor(fT / far - doffs)), int(np.ceil(fT / near - doffs))
        return max(0, min(lo, w - 1)), max(0, min(hi, w - 1))
    if right is None:
        raise InputError("a coarse pass needs both images")
    small = [np.asarray(x) for x in (left, right)]
    for _ in range(2):
        small = [cv2.pyrDown(np.ascontiguousarray(x)) for x in small]
    ws = small[0].shape[1]
    if ws < 8 or small[0].shape[0] < 8:
        return 0, w - 1
    disp = sgm_refined_disparity(small[0], small[1], ws - 1, 0, lr_check=True)
    d = disp[np.isfinite(disp)]
    if len(d) < 50:
        return 0, w - 1
    lo, hi = 4.0 * np.percentile(d, 0.5), 4.0 * np.percentile(d, 99.5)
    pad = margin_px + 0.1 * (hi - lo)
    return max(0, int(np.floor(lo - pad))), min(w - 1, int(np.ceil(hi + pad)))


def sgm_refined_disparity(
    left: ArrayLike, right: ArrayLike, max_disparity: int | None = None, min_disparity: int | None = None, *,
    roi: tuple[int, int, int, int] | None = None, lr_check: bool = False, lr_tolerance_px: float = 1.0,
    return_confidence: bool = False, kernels: bool = True,
) -> NDArray[np.float32] | tuple[NDArray[np.float32], NDArray[np.float32]]:
    """Dense disparity of a rectified pair, repaired at depth edges: our default matcher.

    Semi-global matching (Hirschmuller 2008) of the census + NCC + colour cost of
    :data:`SGM_REFINED` (:func:`sgm_cost_volume`, in whole units of 1/:data:`COST_SCALE`,
    16 bits) aggregated along 4 paths with P2 lowered across colour edges
    (:func:`sgm_aggregate`), winner-take-all with a parabolic sub-pixel offset, the right
    image's disparities read from the same volume, then :func:`sgm_refine`: the left-right
    check and one pass of the colour-guided weighted median of the consistent disparities.
    Numba kernels (:mod:`pointloc.depth_kernels`) on the given range only; pairs whose volumes
    exceed :data:`SGM_MAX_BYTES` run in strips of rows. With ``roi`` only the region and
    :data:`ROI_MARGIN` px of context (plus the range, to its left) are matched.

    Parameters
    ----------
    left, right : array_like, shape (H, W) or (H, W, 3)
        Rectified images (uint8 RGB or grey), the same size.
    max_disparity, min_disparity : int, optional
        Disparity range searched, pixels (``u_left - u_right``), inclusive, ``0 <= min <= max <
        width``; by default :func:`disparity_range`'s coarse pass (min 0 when only max is given).
    roi : (u, v, width, height), optional
        Region of interest, pixels; the maps are NaN outside it.
    lr_check, lr_tolerance_px : bool, float
        Set NaN where the refined map and the right map disagree by more than the tolerance
        (pixels).
    return_confidence : bool
        Also return the weighted median's support (:func:`sgm_refine`), 0..1.
    kernels : bool
        The numba kernels (default) or the numpy reference of the same steps (slow).

    Returns
    -------
    disparity : ndarray, shape (H, W), float32
        Pixels; NaN where unknown.
    confidence : ndarray, shape (H, W), float32
        Only with ``return_confidence``.
    """
    gl, gr = _gray_pair(left, right)
    h, w = gl.shape
    if max_disparity is None:
        if min_disparity is not None:
            raise InputError("min_disparity given without max_disparity")
        dmin, dmax = disparity_range(left, right)
    else:
        dmin, dmax = check_disparity_range(0 if min_disparity is None else min_disparity, max_disparity, w)
    m = ROI_MARGIN
    R0, C0 = 0, 0
    if roi is None:
        u0, v0, u1, v1 = 0, 0, w, h
        pair = _Pair(left, right, (gl, gr))
    else:
        if len(roi) != 4 or any(isinstance(x, bool) or int(x) != x for x in roi):
            raise InputError(f"roi must be (u, v, width, height) in whole pixels, got {roi!r}")
        u0, v0 = max(0, int(roi[0])), max(0, int(roi[1]))
        u1, v1 = min(w, int(roi[0] + roi[2])), min(h, int(roi[1] + roi[3]))
        if u1 <= u0 or v1 <= v0:
            raise InputError(f"roi {tuple(roi)} does not overlap the {w}x{h} px image")
        # only the crop the region reads: its context rows, and to the left the range twice (the
        # right map's columns, and the right pixels those read), so every disparity stays valid
        R0, C0 = max(0, v0 - m), max(0, u0 - m - 2 * dmax)
        R1, C1 = min(h, v1 + m), min(w, u1 + m)
        pair = _Pair(np.asarray(left)[R0:R1, C0:C1], np.asarray(right)[R0:R1, C0:C1],
                     (np.ascontiguousarray(gl[R0:R1, C0:C1]), np.ascontiguousarray(gr[R0:R1, C0:C1])))
    hc, wc = pair.shape
    nd = dmax - dmin + 1
    c0, c1 = (0, wc) if roi is None else (max(0, u0 - C0 - m - dmax), min(wc, u1 - C0 + m))
    row_bytes = 4 * (c1 - c0) * nd  # the cost and the forward paths' sums (16 bits each)
    strip = max(8, SGM_MAX_BYTES // max(row_bytes, 1) - 2 * m)
    disp = np.full((h, w), np.nan, dtype=np.float32)
    conf = np.zeros((h, w), dtype=np.float32)
    for a in range(v0 - R0, v1 - R0, strip):  # crop coordinates
        b = min(v1 - R0, a + strip)
        r0, r1 = max(0, a - m), min(hc, b + m)
        dl, cl, dr = _region(pair, dmin, dmax, (r0, r1), (c0, c1), kernels)
        block = (slice(a - r0, b - r0), slice(u0 - C0 - c0, u1 - C0 - c0))
        d, s = _median_repair(dl, cl, dr, pair.lab[r0:r1, c0:c1], block, kernels)
        if lr_check:
            vv, uu = np.mgrid[block]
            back = _read_rows(dr.astype(np.float64), uu - d.astype(np.float64), vv)
            with np.errstate(invalid="ignore"):
                d[~(np.abs(d - back) <= lr_tolerance_px)] = np.nan
        disp[R0 + a : R0 + b, u0:u1] = d
        conf[R0 + a : R0 + b, u0:u1] = np.where(np.isfinite(d), s, 0.0)
    if return_confidence:
        return disp, conf
    return disp
