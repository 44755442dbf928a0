"""Primitives of the studio's ray caster (:mod:`pointloc.studio.render`): planes, boxes,
spheres, ellipsoids, cylinders and capsules, each with a pose (``object2world``), a
:class:`~pointloc.studio.materials.Material` and an integer ``id``; ray intersection, normals,
bounds and the UV mapping of spheres and ellipsoids (described in :mod:`pointloc.studio.render`).

World frame: origin on the floor, x right, y down, z forward; local frames centred on the
object; metres.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError
from ..transforms import Transform, as_points
from .materials import Material

_EPS_T = 1e-9        # smallest accepted ray parameter (m) for primary rays


def _mul3(a: NDArray[np.float64], M: NDArray[np.float64]) -> NDArray[np.float64]:
    """``a @ M`` for points (N, 3) and a (3, 3) matrix, without BLAS.

    Three fused column sums are faster and steadier than a multithreaded BLAS call on a busy
    machine (and independent of the BLAS build, hence bit-reproducible).
    """
    a = np.asarray(a)
    out = np.empty((a.shape[0], 3), dtype=np.result_type(a.dtype, np.float64))
    a0, a1, a2 = a[:, 0], a[:, 1], a[:, 2]
    for j in range(3):
        out[:, j] = a0 * M[0, j] + a1 * M[1, j] + a2 * M[2, j]
    return out


def _dot3(a: NDArray[np.float64], v: NDArray[np.float64]) -> NDArray[np.float64]:
    """``a @ v`` for points (N, 3) and a vector (3,), without BLAS."""
    return a[:, 0] * v[0] + a[:, 1] * v[1] + a[:, 2] * v[2]


# ------------------------------------------------------------------------------------------
# primitives
# ------------------------------------------------------------------------------------------
def _default_material() -> Material:
    return Material()


@dataclass(eq=False, kw_only=True)
class Primitive:
    """Base of the primitives: ``id``, ``label``, ``material``, ``pose`` (object2world) and
    ``casts_shadow`` (False for room boundaries: a directional light stands for daylight or
    ceiling lights and must not be blocked by the walls of the room it lights).

    Subclasses implement the geometry in their local frame (centred on the object):
    ``_t_local`` (ray parameter of the first hit), ``_surface_local`` (normal, UV and metric
    surface coordinates at hit points) and ``_local_half_extents``.
    """

    id: int = -1
    label: str = ""
    material: Material = field(default_factory=_default_material)
    pose: Transform = field(default_factory=Transform.identity)
    casts_shadow: bool = True

    # -- geometry in the local frame (overridden) --
    def _t_local(self, o: NDArray[np.float64], d: NDArray[np.float64]) -> NDArray[np.float64]:
        raise NotImplementedError

    def _surface_local(self, p: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        raise NotImplementedError

    def _local_half_extents(self) -> NDArray[np.float64]:
        raise NotImplementedError

    def _uv_extent_m(self) -> tuple[float, float]:
        """Approximate surface size (m) spanned by the unit UV range, for mip-level choice."""
        h = self._local_half_extents()
        return float(2 * h.max()), float(2 * h.max())

    @property
    def is_infinite(self) -> bool:
        """True for an unbounded primitive (infinite plane)."""
        return False

    # -- public API --
    def local_corners(self) -> NDArray[np.float64]:
        """The 8 corners (8, 3) of the local bounding box, local frame, metres."""
        h = self._local_half_extents()
        s = np.array([[i, j, k] for i in (-1, 1) for j in (-1, 1) for k in (-1, 1)], float)
        return s * h

    def bounds(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """World-frame axis-aligned bounds ``(min (3,), max (3,))`` in metres (inf if unbounded)."""
        if self.is_infinite:
            lo = np.full(3, -np.inf)
            hi = np.full(3, np.inf)
            n = self.pose.R[:, 2]
            for a in range(3):  # an axis-aligned infinite plane is bounded along its normal
                if abs(abs(n[a]) - 1.0) < 1e-12:
                    lo[a] = hi[a] = self.pose.t[a]
            return lo, hi
        c = self.pose.apply(self.local_corners())
        return c.min(axis=0), c.max(axis=0)

    def bounding_sphere(self) -> tuple[NDArray[np.float64], float]:
        """Centre (3,) in the world frame and radius (m) of a sphere enclosing the object."""
        return self.pose.t.copy(), float(np.linalg.norm(self._local_half_extents()))

    def _to_local(self, origins: NDArray[np.float64], dirs: NDArray[np.float64]
                  ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        R, t = self.pose.R, self.pose.t
        return _mul3(origins - t, R), _mul3(dirs, R)

    def intersect(self, origins: ArrayLike, dirs: ArrayLike
                  ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Intersect world rays with the primitive.

        Parameters
        ----------
        origins, dirs : array_like, shape (N, 3)
            Ray origins (m) and directions (unit or not; ``t`` is in units of ``|dir|``) in the
            world frame.

        Returns
        -------
        t : ndarray (N,)
            Ray parameter of the first hit in front of the origin, ``inf`` where missed.
        normal : ndarray (N, 3)
            Outward unit surface normal at the hit, world frame (zeros where missed).
        uv : ndarray (N, 2)
            Texture coordinates of the hit (NaN where missed).
        """
        o = as_points(origins, name="origins")
        d = as_points(dirs, name="dirs")
        o, d = np.broadcast_arrays(o, d)
        ol, dl = self._to_local(o, d)
        t = self._t_local(ol, dl)
        hit = np.isfinite(t)
        normal = np.zeros((len(t), 3))
        uv = np.full((len(t), 2), np.nan)
        if np.any(hit):
            p = ol[hit] + t[hit, None] * dl[hit]
            n_l, uv_h, _ = self._surface_local(p)
            normal[hit] = _mul3(n_l, self.pose.R.T)
            uv[hit] = uv_h
        return t, normal, uv


def _quadratic_first(a: NDArray[np.float64], b: NDArray[np.float64], c: NDArray[np.float64]
                     ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Roots of ``a t^2 + 2 b t + c = 0`` (near, far); NaN where no real root."""
    disc = b * b - a * c
    with np.errstate(invalid="ignore", divide="ignore"):
        sq = np.sqrt(disc)
        # numerically stable form
        q = -(b + np.copysign(sq, b))
        r1 = q / a
        r2 = c / q
    t0 = np.fmin(r1, r2)
    t1 = np.fmax(r1, r2)
    bad = ~(disc >= 0)
    t0[bad] = np.nan
    t1[bad] = np.nan
    return t0, t1




def _tube_hits(o: NDArray[np.float64], d: NDArray[np.float64], r: float,
               half: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Ray parameters (near, far) where rays (N, 3) meet the open tube x^2 + z^2 = r^2,
    |y| <= half (local frame); NaN where they miss it."""
    ox, oy, oz = o[:, 0], o[:, 1], o[:, 2]
    dx, dy, dz = d[:, 0], d[:, 1], d[:, 2]
    a = dx * dx + dz * dz
    b = ox * dx + oz * dz
    c = ox * ox + oz * oz - r * r
    t0, t1 = _quadratic_first(a, b, np.broadcast_to(c, a.shape))
    with np.errstate(invalid="ignore"):
        t0 = np.where(np.abs(oy + t0 * dy) <= half, t0, np.nan)
        t1 = np.where(np.abs(oy + t1 * dy) <= half, t1, np.nan)
    return t0, t1

def _pick(*cands: NDArray[np.float64], eps: float = _EPS_T) -> NDArray[np.float64]:
    """Smallest candidate > eps per ray (inf when none)."""
    best = np.full(cands[0].shape, np.inf)
    for c in cands:
        ok = c > eps
        best = np.where(ok & (c < best), c, best)
    return best


@dataclass(eq=False)
class Plane(Primitive):
    """Plane ``z = 0`` of the local frame, normal +z; a ``size`` (w, h) rectangle along local
    x and y, or infinite when ``size`` is None.

    UV: finite planes ``u = x / w + 0.5``, ``v = y / h + 0.5`` (an image covers the rectangle,
    columns along +x, rows along +y); infinite planes use ``(x, y)`` in metres, images tile
    with period ``material.texture_scale``.
    """

    size: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        if self.size is not None:
            w, h = (float(v) for v in self.size)
            if not (w > 0 and h > 0):
                raise InputError(f"Plane size must be positive, got {self.size}")

    @property
    def is_infinite(self) -> bool:
        return self.size is None

    def _local_half_extents(self) -> NDArray[np.float64]:
        if self.size is None:
            return np.array([np.inf, np.inf, 0.0])
        return np.array([self.size[0] / 2, self.size[1] / 2, 0.0])

    def _uv_extent_m(self) -> tuple[float, float]:
        if self.size is None:
            return self.material.texture_scale, self.material.texture_scale
        return float(self.size[0]), float(self.size[1])

    def bounding_sphere(self) -> tuple[NDArray[np.float64], float]:
        if self.size is None:
            return self.pose.t.copy(), float("inf")
        return super().bounding_sphere()

    def _t_local(self, o: NDArray[np.float64], d: NDArray[np.float64]) -> NDArray[np.float64]:
        with np.errstate(divide="ignore", invalid="ignore"):
            t = -o[:, 2] / d[:, 2]
        t = np.where(t > _EPS_T, t, np.inf)
        if self.size is not None:
            with np.errstate(invalid="ignore"):
                x = o[:, 0] + t * d[:, 0]
                y = o[:, 1] + t * d[:, 1]
                inside = (np.abs(x) <= self.size[0] / 2) & (np.abs(y) <= self.size[1] / 2)
            t = np.where(inside, t, np.inf)
        return t

    def _surface_local(self, p: NDArray[np.float64]):
        n = np.zeros_like(p)
        n[:, 2] = 1.0
        st = p[:, :2].copy()
        if self.size is None:
            uv = st.copy()
        else:
            uv = np.column_stack([p[:, 0] / self.size[0] + 0.5, p[:, 1] / self.size[1] + 0.5])
        return n, uv, st


@dataclass(eq=False)
class Box(Primitive):
    """Box of edge lengths ``size`` (sx, sy, sz) metres centred on the local origin.

    UV per face: the two in-face local coordinates (in axis order) mapped to 0..1 across the
    face; an image texture repeats on every face.
    """

    size: tuple[float, float, float] = (0.1, 0.1, 0.1)

    def __post_init__(self) -> None:
        s = np.asarray(self.size, float).reshape(-1)
        if s.shape != (3,) or np.any(s <= 0):
            raise InputError(f"Box size must be 3 positive lengths, got {self.size}")
        self._half = s / 2

    def _local_half_extents(self) -> NDArray[np.float64]:
        return self._half.copy()

    def _t_local(self, o: NDArray[np.float64], d: NDArray[np.float64]) -> NDArray[np.float64]:
        h = self._half
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = 1.0 / d
            t1 = (-h - o) * inv
            t2 = (h - o) * inv
        lo = np.fmin(t1, t2)
        hi = np.fmax(t1, t2)
        tmin = np.max(lo, axis=1)
        tmax = np.min(hi, axis=1)
        with np.errstate(invalid="ignore"):
            hit = (tmax >= tmin) & (tmax > _EPS_T)
        t = np.where(tmin > _EPS_T, tmin, tmax)
        return np.where(hit, t, np.inf)

    def _surface_local(self, p: NDArray[np.float64]):
        h = self._half
        r = np.abs(p) / h
        ax = np.argmax(r, axis=1)
        n = np.zeros_like(p)
        idx = np.arange(len(p))
        n[idx, ax] = np.where(p[idx, ax] < 0, -1.0, 1.0)
        other = np.array([[1, 2], [0, 2], [0, 1]])[ax]
        st = np.column_stack([p[idx, other[:, 0]], p[idx, other[:, 1]]])
        hs = np.column_stack([h[other[:, 0]], h[other[:, 1]]])
        uv = st / (2 * hs) + 0.5
        return n, uv, st


def _sphere_uv(q: NDArray[np.float64], span: NDArray[np.float64]) -> NDArray[np.float64]:
    lon = np.arctan2(q[:, 0], -q[:, 2])
    lat = np.arcsin(np.clip(q[:, 1], -1.0, 1.0))
    return np.column_stack([0.5 + lon / span[0], 0.5 + lat / span[1]])


class _EllipsoidSurface:
    """Geometry shared by :class:`Ellipsoid` and :class:`Sphere` (needs ``_r`` and ``_span``)."""

    _r: NDArray[np.float64]
    _span: NDArray[np.float64]
    pose: Transform
    material: Material

    def _init_shape(self, radii: ArrayLike, span_deg: ArrayLike, name: str) -> None:
        r = np.asarray(radii, float).reshape(-1)
        if r.shape != (3,) or np.any(~(r > 0)):
            raise InputError(f"{name} radii must be positive lengths, got {radii}")
        span = np.radians(np.asarray(span_deg, float).reshape(-1))
        if span.shape != (2,) or np.any(~(span > 0)) or span[0] > 2 * np.pi or span[1] > np.pi:
            raise InputError(f"uv_span_deg must be (0..360, 0..180] degrees, got {span_deg}")
        self._r = r
        self._span = span

    def _local_half_extents(self) -> NDArray[np.float64]:
        return self._r.copy()

    def _uv_extent_m(self) -> tuple[float, float]:
        rm = float(np.mean(self._r))
        return float(self._span[0] * rm), float(self._span[1] * rm)

    def _t_local(self, o: NDArray[np.float64], d: NDArray[np.float64]) -> NDArray[np.float64]:
        os_ = o / self._r
        ds = d / self._r
        a = np.einsum("ij,ij->i", ds, ds)
        b = np.einsum("ij,ij->i", np.broadcast_to(os_, ds.shape), ds)
        c = np.einsum("ij,ij->i", os_, os_) - 1.0
        t0, t1 = _quadratic_first(a, b, np.broadcast_to(c, a.shape))
        return _pick(t0, t1)

    def _surface_local(self, p: NDArray[np.float64]):
        n = p / (self._r ** 2)
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        q = p / self._r
        q /= np.linalg.norm(q, axis=1, keepdims=True)
        uv = _sphere_uv(q, self._span)
        rm = float(np.mean(self._r))
        st = np.column_stack([(uv[:, 0] - 0.5) * self._span[0] * rm, (uv[:, 1] - 0.5) * self._span[1] * rm])
        return n, uv, st

    # -- UV inversion --
    def local_point_from_uv(self, uv: ArrayLike) -> NDArray[np.float64]:
        """Local-frame surface points (N, 3) (or (3,)) of texture coordinates (N, 2) (or (2,))."""
        arr = np.asarray(uv, dtype=np.float64)
        single = arr.ndim == 1
        uvs = as_points(arr, 2, "uv")
        lon = (uvs[:, 0] - 0.5) * self._span[0]
        lat = (uvs[:, 1] - 0.5) * self._span[1]
        q = np.column_stack([np.sin(lon) * np.cos(lat), np.sin(lat), -np.cos(lon) * np.cos(lat)])
        p = q * self._r
        return p[0] if single else p

    def surface_point_from_uv(self, uv: ArrayLike) -> NDArray[np.float64]:
        """World points (N, 3) (or (3,)) where texture coordinates (N, 2) (or (2,)) land, m."""
        arr = np.asarray(uv, dtype=np.float64)
        p = self.local_point_from_uv(arr)
        return self.pose.apply(p)

    def surface_point_from_pixel(self, xy: ArrayLike, image_size: tuple[int, int] | None = None
                                 ) -> NDArray[np.float64]:
        """World points (N, 3) (or (3,)) of texture-image pixels (x=column, y=row) (N, 2).

        ``image_size`` is (width, height) of the image; default: the material's texture.
        """
        arr = np.asarray(xy, dtype=np.float64)
        if image_size is None:
            if not isinstance(self.material.texture, np.ndarray):
                raise InputError("surface_point_from_pixel needs image_size or an image texture")
            image_size = (self.material.texture.shape[1], self.material.texture.shape[0])
        W, H = image_size
        uv = (arr + 0.5) / np.array([W, H], float)
        return self.surface_point_from_uv(uv)



@dataclass(eq=False)
class Ellipsoid(_EllipsoidSurface, Primitive):
    """Ellipsoid with semi-axes ``radii`` (rx, ry, rz) metres along the local axes.

    UV: longitude/latitude about the FRONT (local -z), see the module docstring;
    ``uv_span_deg`` (longitude span, latitude span) in degrees is the angular region the unit
    UV square (an image texture) covers.
    """

    radii: tuple[float, float, float] = (0.1, 0.1, 0.1)
    uv_span_deg: tuple[float, float] = (120.0, 120.0)

    def __post_init__(self) -> None:
        self._init_shape(self.radii, self.uv_span_deg, "Ellipsoid")


@dataclass(eq=False)
class Sphere(_EllipsoidSurface, Primitive):
    """Sphere of ``radius`` metres; same UV mapping (and helpers) as :class:`Ellipsoid`."""

    radius: float = 0.1
    uv_span_deg: tuple[float, float] = (120.0, 120.0)

    def __post_init__(self) -> None:
        self._init_shape((self.radius,) * 3, self.uv_span_deg, "Sphere")


@dataclass(eq=False)
class Cylinder(Primitive):
    """Closed cylinder of ``radius`` and ``height`` metres, axis along local y, centred.

    UV: side ``u = 0.5 + atan2(x, -z) / (2 pi)`` (0.5 at the front, local -z), ``v = y / height
    + 0.5``; caps ``u = x / (2 r) + 0.5``, ``v = z / (2 r) + 0.5``.
    """

    radius: float = 0.05
    height: float = 0.1

    def __post_init__(self) -> None:
        if not (self.radius > 0 and self.height > 0):
            raise InputError(f"Cylinder radius and height must be > 0, got {self.radius}, {self.height}")

    def _local_half_extents(self) -> NDArray[np.float64]:
        return np.array([self.radius, self.height / 2, self.radius])

    def _uv_extent_m(self) -> tuple[float, float]:
        return float(2 * np.pi * self.radius), float(self.height)

    def _t_local(self, o: NDArray[np.float64], d: NDArray[np.float64]) -> NDArray[np.float64]:
        r, hh = self.radius, self.height / 2
        ox, oy, oz = o[:, 0], o[:, 1], o[:, 2]
        dx, dy, dz = d[:, 0], d[:, 1], d[:, 2]
        t0, t1 = _tube_hits(o, d, r, hh)
        with np.errstate(invalid="ignore", divide="ignore"):
            tc = []
            for ycap in (-hh, hh):
                tt = (ycap - oy) / dy
                x = ox + tt * dx
                z = oz + tt * dz
                tc.append(np.where(x * x + z * z <= r * r, tt, np.nan))
        return _pick(t0, t1, *tc)

    def _surface_local(self, p: NDArray[np.float64]):
        r, hh = self.radius, self.height / 2
        rad = np.hypot(p[:, 0], p[:, 2])
        cap = np.abs(np.abs(p[:, 1]) - hh) < np.abs(rad - r)
        n = np.zeros_like(p)
        side = ~cap
        n[side, 0] = p[side, 0] / np.maximum(rad[side], 1e-12)
        n[side, 2] = p[side, 2] / np.maximum(rad[side], 1e-12)
        n[cap, 1] = np.sign(p[cap, 1])
        ang = np.arctan2(p[:, 0], -p[:, 2])
        uv = np.column_stack([0.5 + ang / (2 * np.pi), p[:, 1] / self.height + 0.5])
        st = np.column_stack([ang * r, p[:, 1]])
        uv[cap] = np.column_stack([p[cap, 0] / (2 * r) + 0.5, p[cap, 2] / (2 * r) + 0.5])
        st[cap] = p[cap][:, [0, 2]]
        return n, uv, st


@dataclass(eq=False)
class Capsule(Primitive):
    """Capsule: cylinder of ``radius`` around local y with hemispherical ends whose centres are
    ``length`` metres apart (total length ``length + 2 radius``), centred.

    UV: ``u = 0.5 + atan2(x, -z) / (2 pi)``, ``v = (y + length / 2 + radius) / (length + 2
    radius)``.
    """

    radius: float = 0.04
    length: float = 0.3

    def __post_init__(self) -> None:
        if not (self.radius > 0 and self.length >= 0):
            raise InputError(f"Capsule radius must be > 0 and length >= 0, got {self.radius}, {self.length}")

    def _local_half_extents(self) -> NDArray[np.float64]:
        return np.array([self.radius, self.length / 2 + self.radius, self.radius])

    def _uv_extent_m(self) -> tuple[float, float]:
        return float(2 * np.pi * self.radius), float(self.length + 2 * self.radius)

    def _t_local(self, o: NDArray[np.float64], d: NDArray[np.float64]) -> NDArray[np.float64]:
        r, hl = self.radius, self.length / 2
        oy, dy = o[:, 1], d[:, 1]
        cands = list(_tube_hits(o, d, r, hl))
        aa = np.einsum("ij,ij->i", d, d)
        for yc in (-hl, hl):
            oc = o - np.array([0.0, yc, 0.0])
            bb = np.einsum("ij,ij->i", np.broadcast_to(oc, d.shape), d)
            cc = np.broadcast_to(np.einsum("ij,ij->i", oc, oc) - r * r, aa.shape)
            s0, s1 = _quadratic_first(aa, bb, cc)
            with np.errstate(invalid="ignore"):
                ys = oy + s0 * dy
                s0 = np.where(ys * np.sign(yc if yc != 0 else 1) >= abs(yc) - 1e-15, s0, np.nan) if yc != 0 else s0
                ys = oy + s1 * dy
                s1 = np.where(ys * np.sign(yc if yc != 0 else 1) >= abs(yc) - 1e-15, s1, np.nan) if yc != 0 else s1
            cands += [s0, s1]
        return _pick(*cands)

    def _surface_local(self, p: NDArray[np.float64]):
        r, hl = self.radius, self.length / 2
        yc = np.clip(p[:, 1], -hl, hl)
        n = p - np.column_stack([np.zeros(len(p)), yc, np.zeros(len(p))])
        n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)
        ang = np.arctan2(p[:, 0], -p[:, 2])
        uv = np.column_stack([0.5 + ang / (2 * np.pi), (p[:, 1] + hl + r) / (self.length + 2 * r)])
        st = np.column_stack([ang * r, p[:, 1]])
        return n, uv, st
