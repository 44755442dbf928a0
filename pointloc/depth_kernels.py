"""Chapter 5 numba kernels (notebook ``notebooks/05-depth.ipynb``), imported lazily by
:mod:`pointloc.depth`.

:func:`weighted_median` is the colour-guided weighted median filter of a disparity map used by
``pointloc.depth.sgm_disparity(..., refine=True)`` (and ``match_along_epipolar(...,
support="sgm-refined")``). Compiled with ``numba.njit(cache=True)``: the first call of a
fresh installation compiles for about a second, later processes load the cached machine code.
"""
from __future__ import annotations

import math

import numba
import numpy as np
from numpy.typing import NDArray

__all__ = ["weighted_median"]


@numba.njit(cache=True)
def _weighted_median(disp: NDArray[np.float64], valid: NDArray[np.bool_], lab: NDArray[np.float64],
                     pixels: NDArray[np.int64], radius: int, gamma_c: float, gamma_p: float,
                     out: NDArray[np.float64], support: NDArray[np.float64]) -> None:
    h, w = disp.shape
    n = (2 * radius + 1) ** 2
    ds = np.empty(n)
    ws = np.empty(n)
    for i in range(pixels.shape[0]):
        pu = pixels[i, 0]
        pv = pixels[i, 1]
        l0 = lab[pv, pu, 0]
        a0 = lab[pv, pu, 1]
        b0 = lab[pv, pu, 2]
        k = 0
        for dv in range(-radius, radius + 1):
            vv = pv + dv
            if vv < 0 or vv >= h:
                continue
            for du in range(-radius, radius + 1):
                uu = pu + du
                if uu < 0 or uu >= w or not valid[vv, uu]:
                    continue
                e0 = lab[vv, uu, 0] - l0
                e1 = lab[vv, uu, 1] - a0
                e2 = lab[vv, uu, 2] - b0
                ds[k] = disp[vv, uu]
                ws[k] = math.exp(-math.sqrt(e0 * e0 + e1 * e1 + e2 * e2) / gamma_c
                                 - math.sqrt(du * du + dv * dv) / gamma_p)
                k += 1
        if k == 0:
            out[i] = disp[pv, pu]
            support[i] = 0.0
            continue
        order = np.argsort(ds[:k])
        total = 0.0
        for j in range(k):
            total += ws[j]
        acc = 0.0
        med = ds[order[k - 1]]
        for j in order:
            acc += ws[j]
            if acc >= 0.5 * total:
                med = ds[j]
                break
        near = 0.0
        for j in range(k):
            if abs(ds[j] - med) <= 1.0:
                near += ws[j]
        out[i] = med
        support[i] = near / total


def weighted_median(disp: NDArray[np.float64], valid: NDArray[np.bool_], lab: NDArray[np.float64],
                    pixels: NDArray[np.int64], radius: int, gamma_c: float,
                    gamma_p: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Colour-guided weighted median of a disparity map at given pixels.

    At each pixel p, the disparities of the ``valid`` pixels q of the (2 radius + 1)^2 window
    around p are weighted by ``exp(-dE(p, q) / gamma_c - |p - q| / gamma_p)`` (dE the CIELab
    distance of the guide's colours, |p - q| in pixels) and their weighted median is taken.

    Parameters
    ----------
    disp : ndarray, shape (H, W), float64
        Disparity map, pixels (only its ``valid`` entries are read, and p's own where none is).
    valid : ndarray, shape (H, W), bool
        Pixels whose disparity may vote (e.g. those passing the left-right check).
    lab : ndarray, shape (H, W, 3), float64
        CIELab guide image of the map's reference view.
    pixels : ndarray, shape (N, 2), int64
        (u, v) pixels to filter, inside the image.
    radius : int
        Window half size, pixels.
    gamma_c, gamma_p : float
        Colour (CIELab units) and distance (pixels) scales of the weights.

    Returns
    -------
    median : ndarray, shape (N,)
        Weighted median disparity, pixels; the pixel's own disparity where no valid pixel is
        in its window.
    support : ndarray, shape (N,)
        Share of the window's weight within 1 px of the median, 0..1 (0 where none voted).
    """
    out = np.empty(len(pixels))
    support = np.empty(len(pixels))
    _weighted_median(np.ascontiguousarray(disp, dtype=np.float64), np.ascontiguousarray(valid, dtype=np.bool_),
                     np.ascontiguousarray(lab, dtype=np.float64), np.ascontiguousarray(pixels, dtype=np.int64),
                     int(radius), float(gamma_c), float(gamma_p), out, support)
    return out, support
