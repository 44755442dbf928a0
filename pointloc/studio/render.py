"""Deterministic numpy ray caster of the synthetic studio (studio layer, chapter 0).

The studio renders the scenes every chapter is tested on: planes, boxes, spheres, ellipsoids,
cylinders and capsules, each with a pose (``object2world``), a :class:`Material` (flat colour,
procedural texture or UV-mapped image) and an integer ``id``. :func:`render` casts one ray per
pixel centre of a :class:`pointloc.camera.PinholeCamera` -- after *undistorting* the pixel with
the camera's lens model, so a world point projected by ``camera.project`` lands exactly on the
pixel that sees it -- and returns linear RGB, depth (camera z, metres), object id and normal.
Shading is Lambertian with ambient light, one directional or point light, optional Blinn-Phong
highlights and cast shadows (soft when the light has an extent).

Speed comes from culling, not from a GPU: each primitive's bounding box is projected into the
camera's (undistorted) normalised image plane and only rays of the 16x16-pixel tiles it overlaps
are intersected; shadow rays are cast only from visible, lit pixels and only against primitives
whose bounding sphere the ray passes.

Conventions
-----------
World frame of every studio scene: origin on the floor, x right, y DOWN (the floor is y = 0, up
is -y), z forward. Local frames of the primitives are centred on the object.

UV mapping of spheres and ellipsoids (for image textures such as a face on a head): a local
surface point ``p`` gives the unit direction ``q = p / radii`` and

* longitude ``lon = atan2(q_x, -q_z)`` (0 at the FRONT, which is local -z, positive toward +x),
* latitude ``lat = asin(q_y)`` (positive toward +y, i.e. downward in the studio convention),
* ``u = 0.5 + lon / span_u``, ``v = 0.5 + lat / span_v`` with ``(span_u, span_v) =
  radians(uv_span_deg)``.

The image covers ``0 <= u, v <= 1``: column ``x_img = u * W - 0.5``, row ``y_img = v * H - 0.5``
(pixel centres). Elsewhere the surface has the material's flat colour. With an identity pose
the front faces a camera at the origin looking along +z and the image appears unmirrored (its
columns run along +x, its rows along +y). :meth:`Ellipsoid.surface_point_from_uv` and
:meth:`Ellipsoid.surface_point_from_pixel` invert the mapping (e.g. where the eyes of a face
texture are in 3D).

Notebook: ``notebooks/00-studio.ipynb``; docs: ``docs/chapters/00-studio.md``.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..camera import PinholeCamera
from ..errors import InputError
from ..transforms import Transform, as_points
from .materials import Material, linear_to_srgb, srgb_to_linear, value_noise
from .primitives import (Box, Capsule, Cylinder, Ellipsoid, Plane, Primitive, Sphere, _dot3, _EllipsoidSurface,
                         _EPS_T, _mul3)

__all__ = [
    "Material",
    "Primitive",
    "Plane",
    "Box",
    "Sphere",
    "Ellipsoid",
    "Cylinder",
    "Capsule",
    "Light",
    "Scene",
    "Render",
    "render",
    "camera_rays",
    "srgb_to_linear",
    "linear_to_srgb",
    "add_room",
    "value_noise",
]
_SHADOW_OFFSET = 2e-4  # shadow-ray origin offset along the normal (m)
_TILE = 16           # culling tile size (pixels)
_TIE_REL = 1e-9      # a later object's hit must be nearer by this fraction of t to win a ray
_SHININESS = 32.0    # Blinn-Phong exponent of specular materials


# ------------------------------------------------------------------------------------------
# light and scene
# ------------------------------------------------------------------------------------------
@dataclass
class Light:
    """One light plus ambient.

    Parameters
    ----------
    direction : (3,) or None
        Direction of a directional light in the world frame, pointing FROM the light toward
        the scene (normalised internally). Default (0.3, 1, 0.5): from above, behind, left.
    position : (3,) or None
        Position of a point light (world, m); when given it overrides ``direction``.
    intensity : float
        Diffuse intensity (a white surface facing the light gets ``ambient + intensity``).
    ambient : float
        Ambient light, same units.
    radius_m : float
        Radius of a point light's disc (m); > 0 gives soft shadows (penumbrae).
    angular_radius_deg : float
        Angular radius of a directional light (degrees; the sun is 0.27); > 0 gives soft
        shadows.
    shadow_samples : int
        Shadow rays per pixel inside penumbrae (stratified over the light's disc).
    """

    direction: tuple[float, float, float] | None = (0.3, 1.0, 0.5)
    position: tuple[float, float, float] | None = None
    intensity: float = 0.75
    ambient: float = 0.3
    radius_m: float = 0.0
    angular_radius_deg: float = 0.0
    shadow_samples: int = 16

    def __post_init__(self) -> None:
        if self.position is None:
            if self.direction is None:
                raise InputError("Light needs a direction or a position")
            d = np.asarray(self.direction, float).reshape(3)
            n = np.linalg.norm(d)
            if n < 1e-12:
                raise InputError("Light direction must be non-zero")
            self._dir = d / n
        else:
            self._pos = np.asarray(self.position, float).reshape(3)
        if self.radius_m < 0 or self.angular_radius_deg < 0 or int(self.shadow_samples) < 1:
            raise InputError("Light radius_m and angular_radius_deg must be >= 0, shadow_samples >= 1")

    @property
    def is_soft(self) -> bool:
        """True when the light has an extent (soft shadows)."""
        return (self.radius_m > 0) if self.position is not None else (self.angular_radius_deg > 0)

    def to_light(self, points: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Unit directions (N, 3) from world points toward the light and distances (N,) (inf)."""
        if self.position is None:
            return np.broadcast_to(-self._dir, points.shape), np.full(len(points), np.inf)
        v = self._pos - points
        dist = np.linalg.norm(v, axis=1)
        return v / np.maximum(dist, 1e-12)[:, None], dist

    def sample_to_light(self, points: NDArray[np.float64], i: int, n: int
                        ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Directions (N, 3) and distances (N,) toward sample ``i`` of ``n`` on the light's disc.

        Samples follow a Vogel (golden-angle) spiral over the disc, the same for every call.
        """
        rho = np.sqrt((i + 0.5) / n)
        phi = i * 2.399963229728653
        a, b = rho * np.cos(phi), rho * np.sin(phi)
        if self.position is None:
            d = -self._dir
            e1 = np.cross(d, [1.0, 0.0, 0.0] if abs(d[0]) < 0.9 else [0.0, 1.0, 0.0])
            e1 /= np.linalg.norm(e1)
            e2 = np.cross(d, e1)
            tr = np.tan(np.radians(self.angular_radius_deg))
            ds = d + tr * (a * e1 + b * e2)
            ds /= np.linalg.norm(ds)
            return np.broadcast_to(ds, points.shape), np.full(len(points), np.inf)
        v = self._pos - points
        dist = np.linalg.norm(v, axis=1, keepdims=True)
        d = v / np.maximum(dist, 1e-12)
        ref = np.where(np.abs(d[:, :1]) < 0.9, np.array([[1.0, 0.0, 0.0]]), np.array([[0.0, 1.0, 0.0]]))
        e1 = np.cross(d, ref)
        e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
        e2 = np.cross(d, e1)
        target = self._pos + self.radius_m * (a * e1 + b * e2)
        v = target - points
        dist = np.linalg.norm(v, axis=1)
        return v / np.maximum(dist, 1e-12)[:, None], dist


@dataclass
class Scene:
    """Objects, one light and a background colour.

    Parameters
    ----------
    objects : list of Primitive
        Objects with ids >= 0; an id of -1 is replaced by the next free id.
    light : Light
    background : (r, g, b)
        Linear colour of rays that hit nothing.
    """

    objects: list[Primitive] = field(default_factory=list)
    light: Light = field(default_factory=Light)
    background: tuple[float, float, float] = (0.55, 0.6, 0.65)

    def __post_init__(self) -> None:
        objs = list(self.objects)
        self.objects = []
        for o in objs:
            self.add(o)

    def add(self, prim: Primitive) -> int:
        """Add a primitive, assigning ``max(id) + 1`` when its id is -1; returns its id."""
        if not isinstance(prim, Primitive):
            raise InputError(f"Scene.add expects a Primitive, got {type(prim).__name__}")
        if prim.id == -1:
            prim.id = max([o.id for o in self.objects], default=-1) + 1
        elif prim.id < 0:
            raise InputError(f"object id must be >= 0 or -1 (auto), got {prim.id}")
        if any(o.id == prim.id for o in self.objects):
            raise InputError(f"object id {prim.id} is already used in the scene")
        self.objects.append(prim)
        return prim.id

    def get(self, id: int) -> Primitive:
        """The object with ``id``."""
        for o in self.objects:
            if o.id == id:
                return o
        raise InputError(f"no object with id {id} in the scene")

    def by_label(self, label: str) -> list[Primitive]:
        """Objects whose label equals ``label``."""
        return [o for o in self.objects if o.label == label]

    def intersect(self, origins: ArrayLike, dirs: ArrayLike, exclude: Sequence[int] = ()
                  ) -> tuple[NDArray[np.float64], NDArray[np.int32], NDArray[np.float64], NDArray[np.float64]]:
        """Cast arbitrary world rays into the scene.

        Parameters
        ----------
        origins, dirs : array_like, shape (N, 3) (or (3,) broadcast)
            World-frame ray origins (m) and directions (normalised internally).
        exclude : sequence of int
            Object ids to ignore (e.g. the arm being aimed).

        Returns
        -------
        t : ndarray (N,)
            Distance (m) to the first hit, ``inf`` where nothing is hit.
        ids : ndarray (N,) int32
            Object id hit, -1 for nothing.
        normal : ndarray (N, 3)
            World unit normal at the hit, facing the ray origin (zeros where missed).
        points : ndarray (N, 3)
            World hit points (NaN where missed).
        """
        o = np.asarray(origins, dtype=np.float64)
        d = np.asarray(dirs, dtype=np.float64)
        o = o.reshape(1, 3) if o.ndim == 1 else as_points(o, name="origins")
        d = d.reshape(1, 3) if d.ndim == 1 else as_points(d, name="dirs")
        o, d = np.broadcast_arrays(o, d)
        n = np.linalg.norm(d, axis=1, keepdims=True)
        if np.any(~(n > 0)):
            raise InputError("Scene.intersect: ray directions must be non-zero")
        d = d / n
        best_t, best_k = _cast(self.objects, o, d, exclude=set(exclude))
        N = len(best_t)
        ids = np.full(N, -1, np.int32)
        normal = np.zeros((N, 3))
        points = np.full((N, 3), np.nan)
        for k, obj in enumerate(self.objects):
            sel = np.flatnonzero(best_k == k)
            if sel.size == 0:
                continue
            ids[sel] = obj.id
            ol, dl = obj._to_local(o[sel], d[sel])
            p = ol + best_t[sel, None] * dl
            nl, _, _ = obj._surface_local(p)
            nw = _mul3(nl, obj.pose.R.T)
            flip = np.einsum("ij,ij->i", nw, d[sel]) > 0
            nw[flip] *= -1
            normal[sel] = nw
            points[sel] = o[sel] + best_t[sel, None] * d[sel]
        return best_t, ids, normal, points


def _ray_sphere_candidates(o: NDArray[np.float64], d: NDArray[np.float64], c: NDArray[np.float64],
                           r: float, tmax: NDArray[np.float64] | None = None) -> NDArray[np.intp]:
    """Indices of rays (unit ``d``) that may hit the sphere (c, r) before ``tmax``."""
    oc = c - o
    if oc.shape[0] == 1:
        oc = np.broadcast_to(oc, d.shape)
    along = oc[:, 0] * d[:, 0] + oc[:, 1] * d[:, 1] + oc[:, 2] * d[:, 2]
    perp2 = oc[:, 0] ** 2 + oc[:, 1] ** 2 + oc[:, 2] ** 2 - along ** 2
    ok = (perp2 <= r * r * 1.0001 + 1e-12) & (along > -r)
    if tmax is not None:
        ok &= along - r < tmax
    return np.flatnonzero(ok)


def _cone_candidates(o: NDArray[np.float64], d: NDArray[np.float64], c: NDArray[np.float64],
                     r: float) -> NDArray[np.intp]:
    """Like :func:`_ray_sphere_candidates` for rays sharing the single origin ``o`` (3,)."""
    v = c - o
    dist = float(np.linalg.norm(v))
    if dist <= r * 1.0001:
        return np.arange(len(d))
    cos_max = np.sqrt(max(0.0, 1.0 - (r * 1.0001 / dist) ** 2))
    return np.flatnonzero(_dot3(d, v / dist) >= cos_max - 1e-12)


def _cast(objects: Sequence[Primitive], o: NDArray[np.float64], d: NDArray[np.float64],
          exclude: set[int] = frozenset()) -> tuple[NDArray[np.float64], NDArray[np.intp]]:
    """Nearest hit (t, object index) of unit world rays, bounding-sphere culled."""
    N = len(d)
    best_t = np.full(N, np.inf)
    best_k = np.full(N, -1, np.intp)
    single = N > 0 and bool(np.all(o == o[0]))
    o0 = o[0] if single else None
    for k, obj in enumerate(objects):
        if obj.id in exclude:
            continue
        c, r = obj.bounding_sphere()
        if not np.isfinite(r):
            cand = np.arange(N)
        elif single:
            cand = _cone_candidates(o0, d, c, r)
        else:
            cand = _ray_sphere_candidates(o, d, c, r)
        if cand.size == 0:
            continue
        if single:
            ol, dl = obj._to_local(o0[None, :], d[cand])
        else:
            ol, dl = obj._to_local(o[cand], d[cand])
        t = obj._t_local(ol, dl)
        better = t < best_t[cand] * (1.0 - _TIE_REL)  # coinciding surfaces: the first object
        best_t[cand[better]] = t[better]
        best_k[cand[better]] = k
    return best_t, best_k


# ------------------------------------------------------------------------------------------
# camera rays with tile culling
# ------------------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class _RaySet:
    """Camera-frame unit rays of a pixel grid in tile-major order."""

    dirs: NDArray[np.float64]      # (N, 3) unit, camera frame
    xn: NDArray[np.float64]        # (N,) undistorted normalised x = dx / dz
    yn: NDArray[np.float64]        # (N,)
    pixel: NDArray[np.intp]        # (N,) flat pixel index (row * W + col)
    tile_start: NDArray[np.intp]   # (T + 1,)
    tile_box: NDArray[np.float64]  # (T, 4) xmin, xmax, ymin, ymax of each tile
    xy_map: NDArray[np.float64] | None = None  # (H, W, 2) normalised coords of pixel centres


_RAY_CACHE: dict[tuple[Any, ...], _RaySet] = {}
_RAY_CACHE_SIZE = 8


def camera_rays(camera: PinholeCamera, offset: tuple[float, float] = (0.0, 0.0)
                ) -> NDArray[np.float64]:
    """Unit camera-frame ray directions (H, W, 3) through every pixel (shifted by ``offset``
    pixels), lens distortion removed -- the rays :func:`render` casts."""
    rs = _rays(camera, offset)
    out = np.empty((camera.height * camera.width, 3))
    out[rs.pixel] = rs.dirs
    return out.reshape(camera.height, camera.width, 3)


def _undistort_newton(camera: PinholeCamera, xy_d: NDArray[np.float64]) -> NDArray[np.float64]:
    """Undistort normalised coordinates: fixed-point start then Gauss-Newton refinement."""
    xy = camera.undistort_normalized(xy_d, iterations=10)
    h = 1e-7
    for _ in range(4):
        f0 = camera.distort_normalized(xy) - xy_d
        fx = (camera.distort_normalized(xy + [h, 0]) - xy_d - f0) / h
        fy = (camera.distort_normalized(xy + [0, h]) - xy_d - f0) / h
        a, b, c, d_ = fx[:, 0], fy[:, 0], fx[:, 1], fy[:, 1]
        det = a * d_ - b * c
        det = np.where(np.abs(det) < 1e-12, 1e-12, det)
        dx = (d_ * f0[:, 0] - b * f0[:, 1]) / det
        dy = (-c * f0[:, 0] + a * f0[:, 1]) / det
        xy = xy - np.column_stack([dx, dy])
    return xy


def _make_rayset(camera: PinholeCamera, pix: NDArray[np.intp], offsets: NDArray[np.float64],
                 xy_map: NDArray[np.float64] | None = None) -> _RaySet:
    """Rays through pixels ``pix`` (flat indices, (M,)) shifted by ``offsets`` (M, 2) pixels,
    grouped by culling tile.

    With ``xy_map`` (H, W, 2), the undistorted normalised coordinates of the pixel centres, the
    shifted rays are interpolated bilinearly from it instead of being undistorted again (for
    the colour-only anti-aliasing rays: the map is smooth, the error is about 3e-5 px for the
    studio webcams and 1e-3 px for a strongly distorted lens).
    """
    W, H = camera.width, camera.height
    ntx, nty = -(-W // _TILE), -(-H // _TILE)
    col = pix % W
    row = pix // W
    tile_of = (row // _TILE) * ntx + (col // _TILE)
    order = np.argsort(tile_of, kind="stable")
    counts = np.bincount(tile_of, minlength=ntx * nty)
    start = np.concatenate([[0], np.cumsum(counts)])
    uu = col[order].astype(np.float64) + offsets[order, 0]
    vv = row[order].astype(np.float64) + offsets[order, 1]
    if xy_map is not None and camera.has_distortion and W > 1 and H > 1:
        x0 = np.clip(np.floor(uu).astype(np.intp), 0, W - 2)
        y0 = np.clip(np.floor(vv).astype(np.intp), 0, H - 2)
        fx = (uu - x0)[:, None]
        fy = (vv - y0)[:, None]
        top = xy_map[y0, x0] * (1 - fx) + xy_map[y0, x0 + 1] * fx
        bot = xy_map[y0 + 1, x0] * (1 - fx) + xy_map[y0 + 1, x0 + 1] * fx
        xy = top * (1 - fy) + bot * fy
    else:
        Kinv = np.linalg.inv(camera.K)
        xd = Kinv[0, 0] * uu + Kinv[0, 1] * vv + Kinv[0, 2]
        yd = Kinv[1, 1] * vv + Kinv[1, 2]
        xy = np.column_stack([xd, yd])
        if camera.has_distortion:
            xy = _undistort_newton(camera, xy)
    dirs = np.column_stack([xy, np.ones(len(xy))])
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    T = ntx * nty
    box = np.empty((T, 4))
    nz = np.flatnonzero(counts > 0)
    for j, arr in ((0, xy[:, 0]), (2, xy[:, 1])):
        mn = np.full(T, np.inf)
        mx = np.full(T, -np.inf)
        if nz.size:
            mn[nz] = np.minimum.reduceat(arr, start[nz])
            mx[nz] = np.maximum.reduceat(arr, start[nz])
        box[:, j], box[:, j + 1] = mn, mx
    return _RaySet(dirs, xy[:, 0].copy(), xy[:, 1].copy(), pix[order].astype(np.intp),
                   start.astype(np.intp), box)


def _rays(camera: PinholeCamera, offset: tuple[float, float]) -> _RaySet:
    """All pixel rays of ``camera`` shifted by ``offset`` (cached per camera and offset)."""
    key = (camera.K.tobytes(), camera.dist.tobytes(), camera.width, camera.height,
           float(offset[0]), float(offset[1]))
    rs = _RAY_CACHE.get(key)
    if rs is not None:
        return rs
    n = camera.width * camera.height
    rs = _make_rayset(camera, np.arange(n, dtype=np.intp), np.tile(np.asarray(offset, float), (n, 1)))
    xy = np.empty((n, 2))
    xy[rs.pixel, 0] = rs.xn
    xy[rs.pixel, 1] = rs.yn
    object.__setattr__(rs, "xy_map", xy.reshape(camera.height, camera.width, 2))
    while len(_RAY_CACHE) >= _RAY_CACHE_SIZE:  # about 20 MB per 640x480 camera
        _RAY_CACHE.pop(next(iter(_RAY_CACHE)))
    _RAY_CACHE[key] = rs
    return rs


def _screen_candidates(rs: _RaySet, obj: Primitive, obj2cam: Transform) -> NDArray[np.intp] | None:
    """Ray indices whose normalised coordinates fall in the object's projected bounding box.

    ``None`` means "all rays" (object straddles the camera plane or is unbounded); an empty
    array means the object is entirely behind the camera or outside the view.
    """
    if obj.is_infinite:
        return None
    c = obj2cam.apply(obj.local_corners())
    z = c[:, 2]
    if np.all(z <= 1e-6):
        return np.empty(0, np.intp)
    if np.any(z <= 1e-6):
        return None
    xn = c[:, 0] / z
    yn = c[:, 1] / z
    x0, x1, y0, y1 = xn.min(), xn.max(), yn.min(), yn.max()
    tb = rs.tile_box
    tiles = np.flatnonzero((tb[:, 1] >= x0) & (tb[:, 0] <= x1) & (tb[:, 3] >= y0) & (tb[:, 2] <= y1))
    if tiles.size == 0:
        return np.empty(0, np.intp)
    starts = rs.tile_start[tiles]
    lens = rs.tile_start[tiles + 1] - starts
    # concatenated ranges
    idx = np.repeat(starts - np.concatenate([[0], np.cumsum(lens)[:-1]]), lens) + np.arange(lens.sum())
    x = rs.xn[idx]
    y = rs.yn[idx]
    keep = (x >= x0) & (x <= x1) & (y >= y0) & (y <= y1)
    return idx[keep]


# ------------------------------------------------------------------------------------------
# rendering
# ------------------------------------------------------------------------------------------
@dataclass
class Render:
    """Output of :func:`render` for one camera.

    Attributes
    ----------
    rgb : ndarray (H, W, 3) float32
        Linear colour 0..1 (before the sensor's gamma, noise, ...).
    depth : ndarray (H, W) float32
        Camera-frame z of the surface seen at each pixel centre, metres; inf where nothing.
    object_id : ndarray (H, W) int32
        Id of the object seen at each pixel centre, -1 for background.
    normal : ndarray (H, W, 3) float32
        Unit surface normal in the camera frame, facing the camera (zeros on background).
    camera : PinholeCamera
        The camera rendered.
    world2cam : Transform
        Its pose.
    """

    rgb: NDArray[np.float32]
    depth: NDArray[np.float32]
    object_id: NDArray[np.int32]
    normal: NDArray[np.float32]
    camera: PinholeCamera | None = None
    world2cam: Transform | None = None

    def points_camera(self) -> NDArray[np.float64]:
        """Camera-frame 3D points (H, W, 3) of every pixel (NaN on background), metres."""
        assert self.camera is not None
        rays = camera_rays(self.camera)
        z = self.depth.astype(np.float64)
        with np.errstate(invalid="ignore"):
            p = rays / rays[:, :, 2:3] * z[:, :, None]
        p[~np.isfinite(z)] = np.nan
        return p


def _nearest_hits(objs: Sequence[Primitive], world2cam: Transform, rs: _RaySet
                  ) -> tuple[NDArray[np.float64], NDArray[np.intp], list[Transform]]:
    """The nearest hit of every ray of ``rs`` (camera frame): its t (N,) (inf: nothing), the
    index (N,) of the object hit (-1: nothing), and each object's ``obj2cam``. Each object is
    intersected only with the rays of the tiles its projected bounds overlap."""
    N = len(rs.dirs)
    best_t = np.full(N, np.inf)
    best_k = np.full(N, -1, np.intp)
    obj2cams: list[Transform] = []
    for k, obj in enumerate(objs):
        o2c = world2cam @ obj.pose
        obj2cams.append(o2c)
        cand = _screen_candidates(rs, obj, o2c)
        if cand is not None and cand.size == 0:
            continue
        d = rs.dirs if cand is None else rs.dirs[cand]
        if isinstance(obj, Plane) and obj.size is None:
            # infinite plane: one dot product per ray in the camera frame
            n_c = o2c.R[:, 2]
            with np.errstate(divide="ignore", invalid="ignore"):
                t = float(n_c @ o2c.t) / _dot3(d, n_c)
            t = np.where(t > _EPS_T, t, np.inf)
        else:
            c2o = o2c.inverse()
            t = obj._t_local(c2o.t[None, :], _mul3(d, c2o.R.T))
        # a later object must be nearer by more than _TIE_REL of t: surfaces that coincide
        # (a door frame flush with its wall) go to the first object on every CPU, not to the
        # last bits of two transforms' products
        if cand is None:
            better = t < best_t * (1.0 - _TIE_REL)
            best_t[better] = t[better]
            best_k[better] = k
        else:
            better = t < best_t[cand] * (1.0 - _TIE_REL)
            sel = cand[better]
            best_t[sel] = t[better]
            best_k[sel] = k
    return best_t, best_k, obj2cams


def _surfaces(objs: Sequence[Primitive], obj2cams: list[Transform], dirs_h: NDArray[np.float64],
              t_h: NDArray[np.float64], k_h: NDArray[np.intp], camera: PinholeCamera
              ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """At the hits (M) of rays ``dirs_h`` (M, 3) (camera frame) at ``t_h`` (M,) on objects
    ``k_h`` (M,): the world normal facing the camera (M, 3), the albedo (M, 3) (textures
    filtered for the pixel footprint) and the specular weight (M,)."""
    n_w = np.zeros((len(k_h), 3))
    alb = np.zeros((len(k_h), 3))
    spec = np.zeros(len(k_h))
    for k in np.unique(k_h):
        obj = objs[k]
        m = np.flatnonzero(k_h == k)
        c2o = obj2cams[k].inverse()
        dl = _mul3(dirs_h[m], c2o.R.T)
        pl = c2o.t + t_h[m, None] * dl
        nl, uv, st = obj._surface_local(pl)
        flip = np.einsum("ij,ij->i", nl, dl) > 0
        nl[flip] *= -1
        n_w[m] = _mul3(nl, obj.pose.R.T)
        mat = obj.material
        minif = 0.0
        if mat.is_image:
            if obj.is_infinite:
                uv = mat.tiled_uv(uv)
            ext = obj._uv_extent_m()
            zmed = float(np.median(t_h[m] * dirs_h[m, 2]))
            tex_px = mat._mips[0].shape[1] / ext[0] if mat._mips else 0.0
            minif = tex_px * zmed / camera.fx
        alb[m] = mat.albedo(pl, uv, st, minif, solid_noise=isinstance(obj, _EllipsoidSurface))
        spec[m] = mat.specular
    return n_w, alb, spec


def _render_pass(scene: Scene, camera: PinholeCamera, world2cam: Transform, rs: _RaySet,
                 shadows: bool, soft: bool = False) -> tuple[NDArray[Any], ...]:
    """Shade the rays of ``rs``.

    Returns per-ray colour (N, 3), t (N,), object index (N,), camera normal (N, 3), light
    visibility (N,) (1 lit, 0 shadowed, fractions with ``soft``, -1 facing away / background)
    and the estimated penumbra half-width in pixels at shadowed rays (N,).
    ``soft`` samples the light's disc with ``light.shadow_samples`` shadow rays per ray.
    """
    N = len(rs.dirs)
    vis_all = np.full(N, -1.0)
    pen_all = np.zeros(N)
    objs = scene.objects
    cam2world = world2cam.inverse()
    best_t, best_k, obj2cams = _nearest_hits(objs, world2cam, rs)

    rgb = np.empty((N, 3))
    rgb[:] = np.asarray(scene.background, float)
    normal_c = np.zeros((N, 3))
    hit_idx = np.flatnonzero(best_k >= 0)
    if hit_idx.size:
        light = scene.light
        dirs_h = rs.dirs[hit_idx]
        t_h = best_t[hit_idx]
        k_h = best_k[hit_idx]
        origin_w = cam2world.t
        p_w = origin_w + _mul3(t_h[:, None] * dirs_h, cam2world.R.T)
        n_w, alb, spec = _surfaces(objs, obj2cams, dirs_h, t_h, k_h, camera)
        to_l, dist_l = light.to_light(p_w)
        lam = np.einsum("ij,ij->i", n_w, to_l)
        lit = lam > 0
        shade = np.where(lit, lam, 0.0)
        vis = np.where(lit, 1.0, -1.0)
        pen = np.zeros(len(hit_idx))
        if shadows and np.any(lit):
            li = np.flatnonzero(lit)
            so = p_w[li] + _SHADOW_OFFSET * n_w[li]
            owner = k_h[li]
            if soft and light.is_soft:
                ns = int(light.shadow_samples)
                frac = np.zeros(len(li))
                for i in range(ns):
                    sd, sdist = light.sample_to_light(so, i, ns)
                    blocked, _ = _shadow_blocked(objs, so, np.ascontiguousarray(sd), sdist, owner,
                                                 light.position is None)
                    frac += ~blocked
                frac /= ns
                shade[li] *= frac
                vis[li] = frac
            else:
                blocked, tb = _shadow_blocked(objs, so, np.ascontiguousarray(to_l[li]), dist_l[li], owner,
                                              light.position is None)
                shade[li[blocked]] = 0.0
                vis[li[blocked]] = 0.0
                if light.is_soft and np.any(blocked):
                    # penumbra half-width (px) around the edge of this shadow, from the occluder
                    # distance along the shadow ray
                    tbb = tb[blocked]
                    if light.position is None:
                        w_m = tbb * np.tan(np.radians(light.angular_radius_deg))
                    else:
                        w_m = tbb * light.radius_m / np.maximum(dist_l[li[blocked]] - tbb, 1e-6)
                    zc = t_h[li[blocked]] * dirs_h[li[blocked], 2]
                    # stretched on the receiver by 1 / cos(incidence)
                    w_m = w_m / np.maximum(lam[li[blocked]], 0.2)
                    pen[li[blocked]] = w_m * camera.fx / np.maximum(zc, 1e-6)
        col = alb * (light.ambient + light.intensity * shade)[:, None]
        if np.any(spec > 0):
            view = -_mul3(dirs_h, cam2world.R.T)
            hv = to_l + view
            hv /= np.maximum(np.linalg.norm(hv, axis=1, keepdims=True), 1e-12)
            nh = np.clip(np.einsum("ij,ij->i", n_w, hv), 0, 1)
            col += (spec * light.intensity * np.clip(vis, 0, 1) * nh ** _SHININESS)[:, None]
        rgb[hit_idx] = col
        normal_c[hit_idx] = _mul3(n_w, world2cam.R.T)
        vis_all[hit_idx] = vis
        pen_all[hit_idx] = pen
    return rgb, best_t, best_k, normal_c, vis_all, pen_all


def _shadow_blocked(objs: Sequence[Primitive], so: NDArray[np.float64], sd: NDArray[np.float64],
                    sdist: NDArray[np.float64], owner: NDArray[np.intp], directional: bool
                    ) -> tuple[NDArray[np.bool_], NDArray[np.float64]]:
    """Which shadow rays (origins ``so``, unit dirs ``sd``) hit an object before ``sdist``.

    Returns the blocked mask (N,) and the distance to the blocker (N,) (inf where free).
    ``owner`` (N,) is the object index each ray starts on (convex: never tested against
    itself). With ``directional`` all rays share ``sd[0]`` and are culled once in the plane
    perpendicular to it.
    """
    blocked = np.zeros(len(so), bool)
    tb = np.full(len(so), np.inf)
    if len(so) == 0:
        return blocked, tb
    if directional:
        dl0 = sd[0]
        e1 = np.cross(dl0, [1.0, 0.0, 0.0] if abs(dl0[0]) < 0.9 else [0.0, 1.0, 0.0])
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(dl0, e1)
        q1 = _dot3(so, e1)
        q2 = _dot3(so, e2)
        qa = _dot3(so, dl0)
    for k, obj in enumerate(objs):
        if not obj.casts_shadow:
            continue
        c, r = obj.bounding_sphere()
        if not np.isfinite(r):
            n_pl = obj.pose.R[:, 2]
            side = _dot3(so - obj.pose.t, n_pl)
            cand = np.flatnonzero(side * _dot3(sd, n_pl) < 0)  # rays that cross the plane
        elif directional:
            cand = np.flatnonzero(((q1 - c @ e1) ** 2 + (q2 - c @ e2) ** 2 <= r * r * 1.0001 + 1e-12)
                                  & (c @ dl0 - qa > -r))
        else:
            cand = _ray_sphere_candidates(so, sd, c, r, sdist)
        cand = cand[(owner[cand] != k) & ~blocked[cand]]
        if cand.size == 0:
            continue
        ol, dl = obj._to_local(so[cand], sd[cand])
        t = obj._t_local(ol, dl)
        hit = t < sdist[cand]
        blocked[cand[hit]] = True
        tb[cand[hit]] = t[hit]
    return blocked, tb


def render(scene: Scene, camera: PinholeCamera, world2cam: Transform, shadows: bool = True,
           supersample: int = 1, aa_threshold: float = 0.06) -> Render:
    """Ray-cast ``scene`` through ``camera`` placed at ``world2cam``.

    Parameters
    ----------
    scene : Scene
    camera : PinholeCamera
        Intrinsics, size and lens distortion; each pixel centre is undistorted before its ray
        is cast, so the rendered image is already distorted like a real lens.
    world2cam : Transform
        Maps world points into the camera frame.
    shadows : bool
        Cast shadow rays toward the light: hard shadows, or soft ones (penumbrae sampled with
        ``light.shadow_samples`` rays near every shadow edge) when the light has an extent.
    supersample : int
        ``s > 1`` averages the colour of ``s x s`` sub-pixel rays (rotated-grid pattern;
        anti-aliased edges and textures) at every pixel where the object id changes or the colour steps by more than
        ``aa_threshold`` to a 4-neighbour (adaptive: flat regions keep their single sample);
        depth, object id and normal always come from the pixel-centre ray.
    aa_threshold : float
        Linear colour step that triggers supersampling (0 supersamples every pixel).

    Returns
    -------
    Render
    """
    if not isinstance(scene, Scene):
        raise InputError(f"render expects a Scene, got {type(scene).__name__}")
    s = int(supersample)
    if s < 1 or s != supersample:
        raise InputError(f"supersample must be a positive integer, got {supersample}")
    H, W = camera.height, camera.width
    N = H * W
    rs = _rays(camera, (0.0, 0.0))
    col, best_t, best_k, nrm, vis, pen = _render_pass(scene, camera, world2cam, rs, shadows)
    hit = best_k >= 0
    rgb = np.empty((N, 3), np.float32)
    rgb[rs.pixel] = col
    depth = np.full(N, np.inf, np.float32)
    depth[rs.pixel[hit]] = (best_t[hit] * rs.dirs[hit, 2]).astype(np.float32)
    ids_arr = np.array([o.id for o in scene.objects], np.int32)
    ids = np.full(N, -1, np.int32)
    ids[rs.pixel[hit]] = ids_arr[best_k[hit]]
    normal = np.zeros((N, 3), np.float32)
    normal[rs.pixel] = nrm
    rgb = rgb.reshape(H, W, 3)
    ids = ids.reshape(H, W)
    flat = rgb.reshape(N, 3)
    penumbra = np.zeros(N, bool)
    if shadows and scene.light.is_soft:
        vis_img = np.full(N, -1.0)
        vis_img[rs.pixel] = vis
        pen_img = np.zeros(N)
        pen_img[rs.pixel] = pen
        penumbra = _penumbra_pixels(vis_img.reshape(H, W), pen_img.reshape(H, W))
        sel = np.flatnonzero(penumbra)
        if sel.size:
            sub = _make_rayset(camera, sel.astype(np.intp), np.zeros((sel.size, 2)), rs.xy_map)
            c_sub = _render_pass(scene, camera, world2cam, sub, shadows, soft=True)[0]
            flat[sub.pixel] = c_sub.astype(np.float32)
    if s > 1:
        sel = _aa_pixels(rgb, ids, aa_threshold)
        if sel.size:
            oxy = _subpixel_offsets(s)
            acc = np.zeros((N, 3))
            for group in (sel[~penumbra[sel]], sel[penumbra[sel]]):
                if group.size == 0:
                    continue
                pix = np.repeat(group, len(oxy))
                offsets = np.tile(oxy, (len(group), 1))
                sub = _make_rayset(camera, pix, offsets, rs.xy_map)
                c_sub = _render_pass(scene, camera, world2cam, sub, shadows, soft=bool(penumbra[group[0]]))[0]
                np.add.at(acc, sub.pixel, c_sub)
            flat[sel] = (acc[sel] / len(oxy)).astype(np.float32)
    return Render(rgb, depth.reshape(H, W), ids, normal.reshape(H, W, 3), camera, world2cam)


def _penumbra_pixels(vis: NDArray[np.float64], pen_px: NDArray[np.float64], max_px: int = 40) -> NDArray[np.bool_]:
    """Flat mask (H*W,) of lit pixels within the penumbra half-width of a hard shadow edge.

    ``vis`` (H, W): 1 lit, 0 shadowed, -1 facing away or background; ``pen_px`` (H, W): the
    penumbra half-width estimated at shadowed pixels.
    """
    import cv2

    H, W = vis.shape
    lit = vis >= 0
    edge = np.zeros((H, W), bool)
    for axis in (0, 1):
        a = [slice(None)] * 2
        b = [slice(None)] * 2
        a[axis] = slice(1, None)
        b[axis] = slice(None, -1)
        diff = lit[tuple(a)] & lit[tuple(b)] & (vis[tuple(a)] != vis[tuple(b)])
        edge[tuple(a)] |= diff
        edge[tuple(b)] |= diff
    if not edge.any():
        return np.zeros(H * W, bool)
    r = int(np.clip(np.ceil(np.max(pen_px[edge]) if np.any(pen_px[edge] > 0) else 1.0), 1, max_px)) + 1
    kern = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * r + 1, 2 * r + 1))
    mask = cv2.dilate(edge.astype(np.uint8), kern).astype(bool) & lit
    return mask.ravel()


def _subpixel_offsets(s: int) -> NDArray[np.float64]:
    """``s * s`` sub-pixel offsets (pixels, within +-0.5) on an n-rooks (rotated-grid) pattern.

    Every sample has its own column and row of an ``n x n`` grid (``n = s * s``), so edges
    close to horizontal or vertical get ``n + 1`` coverage levels instead of ``s + 1``
    (for ``s = 2`` this is the classic rotated-grid RGSS pattern).
    """
    n = s * s
    perm = np.array([2, 0, 3, 1]) if n == 4 else (np.arange(n) * (s + 1)) % n
    x = (np.arange(n) + 0.5) / n - 0.5
    y = (perm + 0.5) / n - 0.5
    return np.column_stack([x, y])


def _aa_pixels(rgb: NDArray[np.float32], ids: NDArray[np.int32], threshold: float) -> NDArray[np.intp]:
    """Flat indices of pixels next to an object edge or a colour step above ``threshold``."""
    H, W = ids.shape
    need = np.zeros((H, W), bool)
    for axis in (0, 1):
        a = [slice(None)] * 2
        b = [slice(None)] * 2
        a[axis] = slice(1, None)
        b[axis] = slice(None, -1)
        diff = (ids[tuple(a)] != ids[tuple(b)]) | (np.max(np.abs(rgb[tuple(a)] - rgb[tuple(b)]), axis=-1) > threshold)
        need[tuple(a)] |= diff
        need[tuple(b)] |= diff
    return np.flatnonzero(need.ravel())


def add_room(scene: Scene, seed: int = 0, wall_z: float | None = 4.0, side_walls_x: float | None = None,
             floor_color: tuple[float, float, float] = (0.55, 0.45, 0.35),
             wall_color: tuple[float, float, float] = (0.78, 0.76, 0.7)) -> list[int]:
    """Add a textured floor (plane y = 0), a back wall and optional side walls to ``scene``.

    Parameters
    ----------
    scene : Scene
    seed : int
        Seed of the noise textures.
    wall_z : float or None
        Back wall plane z = ``wall_z`` (m), facing -z; None for no wall.
    side_walls_x : float or None
        Side walls at x = -+``side_walls_x`` (m), facing the room; None for none.
    floor_color, wall_color : (r, g, b)
        Linear albedos.

    Returns
    -------
    list of int
        Ids of the added planes (floor first), labelled ``"floor"``, ``"wall"``. They do not
        cast shadows (``casts_shadow=False``), so a directional light reaches into the room.
    """
    from ..transforms import rotation_x, rotation_y

    ids = [scene.add(Plane(None, label="floor", casts_shadow=False, pose=Transform(rotation_x(np.pi / 2), np.zeros(3)),
                           material=Material(floor_color, texture="noise", texture_scale=0.04, seed=seed,
                                             color2=tuple(0.55 * np.asarray(floor_color)))))]
    if wall_z is not None:
        ids.append(scene.add(Plane(None, label="wall", casts_shadow=False, pose=Transform(rotation_y(np.pi), [0.0, 0.0, wall_z]),
                                   material=Material(wall_color, texture="noise", texture_scale=0.08,
                                                     seed=seed + 1, color2=tuple(0.8 * np.asarray(wall_color))))))
    if side_walls_x is not None:
        for sgn in (-1.0, 1.0):
            ids.append(scene.add(Plane(None, label="wall", casts_shadow=False,
                                       pose=Transform(rotation_y(-sgn * np.pi / 2), [sgn * side_walls_x, 0.0, 0.0]),
                                       material=Material(wall_color, texture="noise", texture_scale=0.08,
                                                         seed=seed + 2, color2=tuple(0.8 * np.asarray(wall_color))))))
    return ids
