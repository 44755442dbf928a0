"""Context measures of a frame's people candidates: neighbours and occlusion (chapter 6).

The shape measures of :mod:`pointloc.humans.shape` look at one candidate alone. Two things they
cannot see decide many of the remaining misses: a person partly hidden behind another (or behind
a box, a desk) looks like a torso without legs, and the members of a touching group share a
cluster, so each one's share is cut where the neighbour begins. :func:`context_features`
measures, for all candidates of a frame at once and with a few array operations:

- *occlusion*, on the depth image: samples on a (height, across) grid over the candidate's
  vertical strip (``OCC_ROWS`` heights from 5 cm above the floor to its head, ``OCC_COLS``
  offsets across the view within +-``OCC_HALF_WIDTH_M``), each projected into the image and
  compared with the depth there: *in front* when the pixel is clearly nearer than the strip
  (by more than ``gap_m`` plus three depth-noise sigmas), *on* when it lies within that distance,
  otherwise empty (farther, or no depth). Fractions for the lower (up to 0.7 m), middle
  (0.7-1.2 m) and upper part and overall (keys :data:`OCC_KEYS`);
- *neighbours*, on the floor plane: the nearest other candidate's horizontal head distance, its
  head height minus this one's, how much nearer to the camera it stands, and the number of
  other candidates' heads within 0.8 m (keys :data:`NEIGHBOUR_KEYS`).

Notebook: ``notebooks/06-human-detection.ipynb``.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np
from numpy.typing import NDArray

from .stages import Plane, floor_basis

__all__ = ["OCC_KEYS", "NEIGHBOUR_KEYS", "CONTEXT_KEYS", "MODEL_INPUTS", "context_features", "occlusion_fractions",
           "neighbour_measures"]

#: Occlusion fractions (:func:`occlusion_fractions`): ``front`` = something nearer hides the
#: strip, ``on`` = depth at the strip; ``low`` below 0.7 m, ``mid`` 0.7-1.2 m, ``up`` above.
OCC_KEYS: tuple[str, ...] = ("o_front_low", "o_on_low", "o_front_mid", "o_on_mid", "o_front_up", "o_on_up",
                             "o_front", "o_on")
#: Neighbour measures (:func:`neighbour_measures`).
NEIGHBOUR_KEYS: tuple[str, ...] = ("n_dist_m", "n_dh_m", "n_front_m", "n_count")
#: All context keys, in the order :func:`context_features` returns them.
CONTEXT_KEYS: tuple[str, ...] = OCC_KEYS + NEIGHBOUR_KEYS

#: Sample grid of the occlusion strip: heights (rows) and offsets across the view (columns).
OCC_ROWS = 16
OCC_COLS = 5
OCC_HALF_WIDTH_M = 0.16
#: Height bands of the fractions: lower body up to 0.7 m, middle up to 1.2 m, above that the
#: upper body (metres above the floor).
_BANDS = (0.7, 1.2)
#: Neighbours counted within this horizontal head distance (m); "no neighbour" distance.
_NEAR_M = 0.8
_FAR_M = 3.0


def occlusion_fractions(
    depth: NDArray[np.float32],
    intrinsics: tuple[float, float, float, float],
    floor: Plane,
    heads: NDArray[np.float64],
    bases: NDArray[np.float64],
    sigma_z: NDArray[np.float64],
    gap_m: float = 0.3,
    backend: str = "numpy",
) -> NDArray[np.float64]:
    """Occlusion fractions of candidates' vertical strips on the depth image.

    Parameters
    ----------
    depth : (H, W) float32
        Depth frame, metres, NaN unknown.
    intrinsics : (fx, fy, cx, cy)
        Pixels.
    floor : Plane
        The floor (camera frame, unit normal up).
    heads : (K, 3) float64
        Head-top points, camera frame, metres.
    bases : (K, 3) float64
        The candidates' centroids dropped onto the floor, camera frame, metres.
    sigma_z : (K,) float64
        Depth noise at each candidate's range, metres.
    gap_m : float
        Depth tolerance of "on the strip" besides three noise sigmas, metres (a body is about
        0.3 m deep, and arms and carried things reach farther).
    backend : {"numpy", "numba"}
        ``"numba"``: count the samples in one pass of
        :func:`pointloc.humans.kernels.occlusion_counts`; ``"numpy"``: the (K, R, C) numpy
        arrays below (its reference).

    Returns
    -------
    (K, len(OCC_KEYS)) float64
        Fractions in 0..1, in the order of :data:`OCC_KEYS`; a band without samples inside
        the image gets -1.
    """
    k = len(heads)
    out = np.full((k, len(OCC_KEYS)), -1.0)
    if k == 0:
        return out
    fx, fy, cx, cy = intrinsics
    H, W = depth.shape
    up = floor.normal
    right = floor_basis(floor)[0]
    top = heads @ up + floor.d  # head heights (m)
    t = (np.arange(OCC_ROWS) + 0.5) / OCC_ROWS  # 0..1 along the height
    lev = 0.05 + t[None, :] * np.maximum(top[:, None] - 0.05, 0.0)  # (K, R) heights
    across = np.linspace(-OCC_HALF_WIDTH_M, OCC_HALF_WIDTH_M, OCC_COLS)
    if backend == "numba" and depth.dtype == np.float32:
        from .kernels import occlusion_counts

        band = (lev >= _BANDS[0]).astype(np.int64) + (lev >= _BANDS[1])
        tol = gap_m + 3.0 * np.asarray(sigma_z, np.float64)
        return occlusion_counts(depth, float(fx), float(fy), float(cx), float(cy), np.ascontiguousarray(bases, np.float64),
                                lev, band, np.ascontiguousarray(up, np.float64), np.ascontiguousarray(right, np.float64),
                                across, np.ascontiguousarray(tol, np.float64))
    # sample points base + up * height + right * offset, coordinate by coordinate: (K, R, C)
    x, y, z = ((bases[:, i, None, None] + up[i] * lev[:, :, None]) + right[i] * across[None, None, :]
               for i in range(3))
    good = z > 0.1
    zs = np.where(good, z, 1.0)
    u = np.rint(fx * x / zs + cx)
    v = np.rint(fy * y / zs + cy)
    inside = good & (u >= 0) & (u < W) & (v >= 0) & (v < H)
    flat = np.where(inside, v * W + u, 0).astype(np.intp)
    zi = depth.ravel().take(flat).astype(np.float64)
    tol = gap_m + 3.0 * np.asarray(sigma_z, np.float64)[:, None, None]
    with np.errstate(invalid="ignore"):
        front = inside & (zi < z - tol)  # NaN compares False: no depth is neither
        on = inside & ~front & (zi <= z + tol)
    # band of each sample (0 lower, 1 middle, 2 upper) -> per-candidate counts in one bincount each
    band = (lev >= _BANDS[0]).astype(np.intp) + (lev >= _BANDS[1])
    code = (np.arange(k)[:, None] * 3 + band)[:, :, None] + np.zeros(OCC_COLS, np.intp)
    code = code.ravel()
    n = np.bincount(code, inside.ravel(), 3 * k).reshape(k, 3)
    nf = np.bincount(code, front.ravel(), 3 * k).reshape(k, 3)
    no = np.bincount(code, on.ravel(), 3 * k).reshape(k, 3)
    n = np.concatenate([n, n.sum(1, keepdims=True)], 1)
    nf = np.concatenate([nf, nf.sum(1, keepdims=True)], 1)
    no = np.concatenate([no, no.sum(1, keepdims=True)], 1)
    ok = n > 0
    den = np.maximum(n, 1.0)
    out[:, 0::2] = np.where(ok, nf / den, -1.0)
    out[:, 1::2] = np.where(ok, no / den, -1.0)
    return out


def neighbour_measures(floor: Plane, heads: NDArray[np.float64], backend: str = "numpy") -> NDArray[np.float64]:
    """Each candidate's nearest other candidate, on the floor plane.

    Parameters
    ----------
    floor : Plane
    heads : (K, 3) float64
        Head-top points, camera frame, metres.

    Returns
    -------
    (K, len(NEIGHBOUR_KEYS)) float64
        ``n_dist_m`` horizontal head distance to the nearest other head (``3`` m when there is
        none), ``n_dh_m`` its head height minus this one's (0 when none), ``n_front_m`` how much
        nearer to the camera it stands, horizontally (0 when none), ``n_count`` other heads
        within 0.8 m.

    ``backend="numba"``: the distances and choices in one pass of
    :func:`pointloc.humans.kernels.neighbours` (the numpy code below is its reference).
    """
    k = len(heads)
    out = np.zeros((k, len(NEIGHBOUR_KEYS)))
    out[:, 0] = _FAR_M
    if k < 2:
        return out
    f = heads @ floor_basis(floor).T  # right, forward, up - d
    if backend == "numba":
        from .kernels import neighbours

        return neighbours(np.ascontiguousarray(f), _NEAR_M, _FAR_M)
    d = np.hypot(f[:, None, 0] - f[None, :, 0], f[:, None, 1] - f[None, :, 1])
    np.fill_diagonal(d, np.inf)
    j = np.argmin(d, axis=1)
    dn = d[np.arange(k), j]
    rng = np.hypot(f[:, 0], f[:, 1])
    out[:, 0] = np.minimum(dn, _FAR_M)
    out[:, 1] = f[j, 2] - f[:, 2]
    out[:, 2] = rng - rng[j]
    out[:, 3] = (d <= _NEAR_M).sum(axis=1)
    far = dn > _FAR_M
    out[far, 1:3] = 0.0
    return out


def context_features(
    depth: NDArray[np.float32] | None,
    intrinsics: tuple[float, float, float, float] | None,
    floor: Plane,
    heads: Sequence[NDArray[np.float64]],
    bases: Sequence[NDArray[np.float64]],
    sigma_z: Sequence[float],
    backend: str = "numpy",
) -> list[dict[str, float]]:
    """The context measures (:data:`CONTEXT_KEYS`) of all candidates of a frame.

    Parameters
    ----------
    depth : (H, W) float32 or None
        The depth frame (metres); None (a point cloud without pixels): occlusion keys -1.
    intrinsics : (fx, fy, cx, cy) or None
        Pixels (the principal point the detector uses).
    floor : Plane
    heads, bases : sequences of (3,) float64
        Head tops and floor positions of the candidates, camera frame, metres.
    sigma_z : sequence of float
        Depth noise at each candidate's range, metres.
    backend : {"numpy", "numba"}
        As for :func:`occlusion_fractions` and :func:`neighbour_measures`.

    Returns
    -------
    list of dict
        One dict per candidate, keys :data:`CONTEXT_KEYS`.
    """
    k = len(heads)
    if k == 0:
        return []
    H = np.asarray(heads, np.float64).reshape(k, 3)
    Bs = np.asarray(bases, np.float64).reshape(k, 3)
    if depth is None or intrinsics is None:
        occ = np.full((k, len(OCC_KEYS)), -1.0)
    else:
        occ = occlusion_fractions(depth, intrinsics, floor, H, Bs, np.asarray(sigma_z, np.float64), backend=backend)
    nb = neighbour_measures(floor, H, backend=backend)
    vals = np.concatenate([occ, nb], axis=1).tolist()
    return [dict(zip(CONTEXT_KEYS, row)) for row in vals]


def _model_inputs() -> tuple[str, ...]:
    from .shape import PEOPLE_INPUTS

    return tuple(PEOPLE_INPUTS) + CONTEXT_KEYS


#: Inputs of the boosted-trees model (``pointloc/humans/models/people.json``): the
#: shape measures and depth-image profiles (:data:`pointloc.humans.shape.PEOPLE_INPUTS`) plus
#: the context measures (:data:`CONTEXT_KEYS`).
MODEL_INPUTS: tuple[str, ...] = _model_inputs()
