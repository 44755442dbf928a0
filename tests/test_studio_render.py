"""Tests of the studio ray caster (pointloc.studio.render) against analytic geometry."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from pointloc.camera import PinholeCamera
from pointloc.errors import InputError
from pointloc.studio.render import (
    Box,
    Capsule,
    Cylinder,
    Ellipsoid,
    Light,
    Material,
    Plane,
    Scene,
    Sphere,
    camera_rays,
    render,
    srgb_to_linear,
)
from pointloc.transforms import Transform, rotation_from_rotvec, rotation_x

W, H, F = 64, 48, 70.0


def small_camera(k1: float = 0.0, k2: float = 0.0, p1: float = 0.0, p2: float = 0.0) -> PinholeCamera:
    return PinholeCamera.from_intrinsics(F, F * 1.01, 31.2, 23.9, W, H, [k1, k2, p1, p2, 0.0])


# --- analytic surface samples, outward normals and implicit residuals (local frame) -----------
def sample_surface(obj, rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Points (n, 3) on the surface and outward normals (n, 3), local frame."""
    if isinstance(obj, Plane):
        w, h = obj.size
        p = np.column_stack([rng.uniform(-w / 2, w / 2, n), rng.uniform(-h / 2, h / 2, n), np.zeros(n)])
        return p, np.tile([0.0, 0.0, 1.0], (n, 1))
    if isinstance(obj, Box):
        half = np.asarray(obj.size) / 2
        p = rng.uniform(-1, 1, (n, 3)) * half
        ax = rng.integers(0, 3, n)
        sgn = rng.choice([-1.0, 1.0], n)
        p[np.arange(n), ax] = sgn * half[ax]
        nrm = np.zeros((n, 3))
        nrm[np.arange(n), ax] = sgn
        return p, nrm
    if isinstance(obj, (Ellipsoid, Sphere)):
        r = np.asarray(obj.radii if isinstance(obj, Ellipsoid) else (obj.radius,) * 3, float)
        q = rng.normal(size=(n, 3))
        q /= np.linalg.norm(q, axis=1, keepdims=True)
        p = q * r
        nrm = p / r ** 2
        return p, nrm / np.linalg.norm(nrm, axis=1, keepdims=True)
    if isinstance(obj, Cylinder):
        r, hh = obj.radius, obj.height / 2
        phi = rng.uniform(0, 2 * np.pi, n)
        y = rng.uniform(-hh, hh, n)
        p = np.column_stack([r * np.sin(phi), y, r * np.cos(phi)])
        nrm = np.column_stack([np.sin(phi), np.zeros(n), np.cos(phi)])
        cap = rng.random(n) < 0.3
        rr = r * np.sqrt(rng.random(cap.sum()))
        p[cap] = np.column_stack([rr * np.sin(phi[cap]), np.where(rng.random(cap.sum()) < 0.5, -hh, hh),
                                  rr * np.cos(phi[cap])])
        nrm[cap] = np.column_stack([np.zeros(cap.sum()), np.sign(p[cap, 1]), np.zeros(cap.sum())])
        return p, nrm
    if isinstance(obj, Capsule):
        r, hl = obj.radius, obj.length / 2
        q = rng.normal(size=(n, 3))
        q /= np.linalg.norm(q, axis=1, keepdims=True)
        yc = np.where(q[:, 1] < 0, -hl, hl)
        p = q * r + np.column_stack([np.zeros(n), yc, np.zeros(n)])
        side = rng.random(n) < 0.5
        phi = rng.uniform(0, 2 * np.pi, side.sum())
        p[side] = np.column_stack([r * np.sin(phi), rng.uniform(-hl, hl, side.sum()), r * np.cos(phi)])
        q[side] = np.column_stack([np.sin(phi), np.zeros(side.sum()), np.cos(phi)])
        return p, q
    raise AssertionError(type(obj))


def implicit_residual(obj, p: np.ndarray) -> np.ndarray:
    """Distance-like residual (m) of local points from the analytic surface."""
    if isinstance(obj, Plane):
        return np.abs(p[:, 2])
    if isinstance(obj, Box):
        half = np.asarray(obj.size) / 2
        return np.abs(np.max(np.abs(p) / half, axis=1) - 1) * half.min()
    if isinstance(obj, (Ellipsoid, Sphere)):
        r = np.asarray(obj.radii if isinstance(obj, Ellipsoid) else (obj.radius,) * 3, float)
        return np.abs(np.linalg.norm(p / r, axis=1) - 1) * r.min()
    if isinstance(obj, Cylinder):
        rad = np.hypot(p[:, 0], p[:, 2])
        return np.abs(np.maximum(rad / obj.radius, np.abs(p[:, 1]) / (obj.height / 2)) - 1) * min(obj.radius, obj.height / 2)
    if isinstance(obj, Capsule):
        yc = np.clip(p[:, 1], -obj.length / 2, obj.length / 2)
        return np.abs(np.linalg.norm(p - np.column_stack([0 * yc, yc, 0 * yc]), axis=1) - obj.radius)
    raise AssertionError(type(obj))


def curvature_radius(obj) -> float:
    """Smallest radius of curvature of the primitive's curved parts (inf when flat), m."""
    if isinstance(obj, (Plane, Box)):
        return float("inf")
    if isinstance(obj, Ellipsoid):
        r = np.asarray(obj.radii, float)
        return float(r.min() ** 2 / r.max())
    return float(obj.radius)


def make_primitive(kind: int, size: float, aspect: tuple[float, float], pose: Transform):
    a, b = aspect
    mat = Material((0.6, 0.5, 0.4), texture="noise", texture_scale=0.03)
    if kind == 0:
        return Plane((size * 2, size * 2 * a), material=mat, pose=pose)
    if kind == 1:
        return Box((size, size * a, size * b), material=mat, pose=pose)
    if kind == 2:
        return Ellipsoid((size * 0.6, size * 0.6 * a, size * 0.6 * b), material=mat, pose=pose)
    if kind == 3:
        return Sphere(size * 0.6, material=mat, pose=pose)
    if kind == 4:
        return Cylinder(size * 0.4, size * a * 1.5, material=mat, pose=pose)
    return Capsule(size * 0.3, size * a, material=mat, pose=pose)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(
    kind=st.integers(0, 5),
    size=st.floats(0.25, 0.6),
    aspect=st.tuples(st.floats(0.5, 1.5), st.floats(0.5, 1.5)),
    rotvec=st.tuples(*[st.floats(-3.0, 3.0)] * 3),
    pos=st.tuples(st.floats(-0.2, 0.2), st.floats(-0.15, 0.15), st.floats(1.2, 2.5)),
    dist=st.tuples(st.floats(-0.25, 0.1), st.floats(-0.05, 0.1), st.floats(-0.01, 0.01), st.floats(-0.01, 0.01)),
    seed=st.integers(0, 2 ** 16),
)
def test_projected_surface_points_land_on_their_pixels(kind, size, aspect, rotvec, pos, dist, seed):
    cam = small_camera(*dist)
    world2cam = Transform(rotation_x(0.2), [0.05, -0.1, 0.2])
    obj2cam = Transform(rotation_from_rotvec(rotvec), pos)
    pose = world2cam.inverse() @ obj2cam
    obj = make_primitive(kind, size, aspect, pose)
    scene = Scene([obj], light=Light(direction=(0.2, 1.0, 0.3)))
    r = render(scene, cam, world2cam)
    rng = np.random.default_rng(seed)
    p_l, n_l = sample_surface(obj, rng, 400)
    p_c = obj2cam.apply(p_l)
    n_c = obj2cam.apply_direction(n_l)
    view = -p_c / np.linalg.norm(p_c, axis=1, keepdims=True)
    cosi = np.einsum("ij,ij->i", n_c, view)
    uv = cam.project(p_c)
    ok = (cosi > 0.3) & cam.in_image(uv, margin=1.5)
    assume(ok.sum() >= 5)
    rmin = curvature_radius(obj)
    rays = cam.pixel_rays(np.round(uv[ok]))  # the camera's own undistortion, not the renderer's
    checked = 0
    for (u, v), p, n, c, d in zip(uv[ok], p_c[ok], n_c[ok], cosi[ok], rays):
        iu, iv = int(round(u)), int(round(v))
        block = r.object_id[iv - 1:iv + 2, iu - 1:iu + 2]
        if not np.all(block == obj.id):
            continue  # silhouette pixel: the pixel centre may see the background
        if np.dot(r.normal[iv, iu], n) < 0.9:
            continue  # the pixel centre is across an edge of the object (box or cap rim)
        checked += 1
        # the pixel nearest the projection sees the surface where its ray meets the tangent
        # plane at the point, up to the surface curvature over at most 0.71 px
        z_tan = np.dot(n, p) / np.dot(n, d) * d[2]
        lateral = 0.71 * p[2] / F * 1.3 / c
        tol = 1e-6 * p[2] + (lateral ** 2 / rmin / c if np.isfinite(rmin) else 0.0)
        assert abs(r.depth[iv, iu] - z_tan) <= tol
    assume(checked >= 3)
    # every rendered pixel back-projects (with the camera's own undistortion) onto the surface
    vv, uu = np.nonzero(r.object_id == obj.id)
    pix = np.column_stack([uu, vv]).astype(float)
    P = cam.backproject(pix, r.depth[vv, uu].astype(np.float64))
    res = implicit_residual(obj, obj2cam.inverse().apply(P))
    assert np.max(res) < 2e-5 * np.max(P[:, 2]) + 1e-6
    # and projects back onto its pixel centre (distortion model agrees with camera.project)
    back = cam.project(P)
    assert np.max(np.abs(back - pix)) < 2e-3


def test_depth_is_camera_z_and_matches_scene_intersect():
    cam = small_camera(-0.15, 0.02)
    scene = Scene()
    scene.add(Plane(None, material=Material((0.5, 0.5, 0.5)), pose=Transform(rotation_x(np.pi / 2), [0, 0, 0])))
    scene.add(Box((0.4, 0.4, 0.4), material=Material((0.8, 0.1, 0.1)), pose=Transform(np.eye(3), [0.1, -0.2, 2.0])))
    world2cam = Transform(rotation_x(-0.3), [0, -1.0, 0.3]).inverse()  # 1 m up, pitched down
    r = render(scene, cam, world2cam)
    rays = camera_rays(cam).reshape(-1, 3)
    cam2world = world2cam.inverse()
    t, ids, normal, pts = scene.intersect(np.broadcast_to(cam2world.t, rays.shape), rays @ cam2world.R.T)
    np.testing.assert_array_equal(ids.reshape(H, W), r.object_id)
    hit = ids >= 0
    assert hit.mean() > 0.3
    z = (t * rays[:, 2]).reshape(H, W)
    np.testing.assert_allclose(r.depth[hit.reshape(H, W)], z[hit.reshape(H, W)], rtol=1e-6)
    # normals of the floor (world -y) seen in the camera frame
    n_c = r.normal[r.object_id == 0]
    np.testing.assert_allclose(n_c, np.tile(world2cam.apply_direction([0, -1.0, 0]), (len(n_c), 1)), atol=1e-6)
    # points returned by intersect lie on the floor plane y = 0 where the floor is hit
    np.testing.assert_allclose(pts[ids == 0, 1], 0.0, atol=1e-9)
    # rays with distinct origins (moved 0.5 m along themselves) see the same surfaces
    dw = rays @ cam2world.R.T
    t2, ids2, _, pts2 = scene.intersect(cam2world.t + 0.5 * dw, dw)
    np.testing.assert_array_equal(ids2, ids)
    np.testing.assert_allclose(t2[hit], t[hit] - 0.5, atol=1e-9)
    np.testing.assert_allclose(pts2[hit], pts[hit], atol=1e-9)


def test_cast_shadow_and_lambert():
    cam = PinholeCamera.from_intrinsics(80, 80, 39.5, 29.5, 80, 60)
    floor = Plane(None, material=Material((0.5, 0.5, 0.5)), pose=Transform(rotation_x(np.pi / 2), [0, 0, 0]))
    box = Box((0.3, 0.3, 0.3), material=Material((0.5, 0.5, 0.5)), pose=Transform(np.eye(3), [0, -1.0, 2.0]))
    light = Light(direction=(0.0, 1.0, 0.0), intensity=0.7, ambient=0.3)  # straight down
    scene = Scene([floor, box], light=light)
    world2cam = Transform(rotation_x(-np.radians(60)), [0, -2.5, 1.0]).inverse()
    r = render(scene, cam, world2cam)
    floor_pts = r.points_camera()
    pw = world2cam.inverse().apply(floor_pts.reshape(-1, 3)).reshape(H := cam.height, cam.width, 3)
    on_floor = r.object_id == floor.id
    under = on_floor & (np.abs(pw[..., 0]) < 0.12) & (np.abs(pw[..., 2] - 2.0) < 0.12)
    away = on_floor & (np.hypot(pw[..., 0], pw[..., 2] - 2.0) > 0.4)
    assert under.sum() > 3 and away.sum() > 100
    np.testing.assert_allclose(r.rgb[under], 0.5 * 0.3, atol=1e-5)  # ambient only
    np.testing.assert_allclose(r.rgb[away], 0.5 * 1.0, atol=1e-5)   # ambient + full diffuse
    no_shadow = render(scene, cam, world2cam, shadows=False)
    np.testing.assert_allclose(no_shadow.rgb[under], 0.5, atol=1e-5)
    # a primitive that does not cast shadows (room walls) leaves the floor lit
    ghost = Box((0.3, 0.3, 0.3), material=Material((0.5, 0.5, 0.5)), pose=box.pose, casts_shadow=False)
    rg = render(Scene([floor, ghost], light=light), cam, world2cam)
    np.testing.assert_allclose(rg.rgb[under], 0.5, atol=1e-5)
    # a point light straight above the box casts the shadow at the same place
    lamp = Scene([floor, box], light=Light(position=(0.0, -3.0, 2.0), intensity=0.7, ambient=0.3))
    rp = render(lamp, cam, world2cam)
    np.testing.assert_allclose(rp.rgb[under], 0.5 * 0.3, atol=1e-5)
    assert np.all(rp.rgb[away] > 0.5 * 0.3 + 0.1)


def test_image_texture_uv_helper_puts_pixels_where_they_render():
    tex = np.zeros((64, 64, 3), np.uint8)
    tex[...] = (200, 180, 160)
    tex[20:28, 16:24] = (255, 0, 0)   # a red "eye" centred on column 19.5, row 23.5
    tex[20:28, 40:48] = (0, 0, 255)   # a blue one at column 43.5
    cam = PinholeCamera.from_intrinsics(400, 400, 79.5, 59.5, 160, 120)
    head = Ellipsoid((0.09, 0.12, 0.1), material=Material((0.8, 0.7, 0.6), texture=tex),
                     pose=Transform(rotation_from_rotvec([0.0, 0.3, 0.0]), [0.0, 0.0, 1.0]), uv_span_deg=(140, 140))
    scene = Scene([head], light=Light(direction=(0, 0, 1.0), intensity=0.0, ambient=1.0))
    r = render(scene, cam, Transform.identity())
    for (x, y), colour in (((19.5, 23.5), (1.0, 0.0, 0.0)), ((43.5, 23.5), (0.0, 0.0, 1.0))):
        p = head.surface_point_from_pixel([x, y])
        u, v = cam.project(p)
        np.testing.assert_allclose(r.rgb[int(round(v)), int(round(u))], colour, atol=1e-5)
        assert abs(r.depth[int(round(v)), int(round(u))] - p[2]) < 0.004
    # the red eye (image left) appears on the viewer's left, unmirrored
    red = np.argwhere((r.rgb[..., 0] > 0.9) & (r.rgb[..., 2] < 0.1))
    blue = np.argwhere((r.rgb[..., 2] > 0.9) & (r.rgb[..., 0] < 0.1))
    assert red[:, 1].mean() < blue[:, 1].mean()
    # skin colour away from the features is the linearised texture colour
    centre = head.surface_point_from_uv([0.5, 0.8])
    u, v = cam.project(centre)
    np.testing.assert_allclose(r.rgb[int(round(v)), int(round(u))], srgb_to_linear(np.array([200, 180, 160]) / 255), atol=1e-5)


def test_supersampling_antialiases_edges_only():
    cam = PinholeCamera.from_intrinsics(60, 60, 31.5, 23.5, W, H)
    scene = Scene([Box((0.5, 0.5, 0.1), material=Material((1.0, 1.0, 1.0)), pose=Transform(np.eye(3), [0.013, 0.0, 2.0]))],
                  light=Light(direction=(0, 0, 1.0), intensity=0.0, ambient=1.0), background=(0.0, 0.0, 0.0))
    r1 = render(scene, cam, Transform.identity())
    r3 = render(scene, cam, Transform.identity(), supersample=3)
    np.testing.assert_array_equal(r1.object_id, r3.object_id)
    np.testing.assert_array_equal(r1.depth, r3.depth)
    assert set(np.unique(r1.rgb)) <= {0.0, 1.0}
    grey = (r3.rgb[..., 0] > 0.01) & (r3.rgb[..., 0] < 0.99)
    # partial pixels only along the box outline, with the covered fraction as value
    assert grey.sum() > 10
    edge = np.zeros_like(grey)
    ids = r1.object_id
    edge[1:-1, 1:-1] = (ids[1:-1, 1:-1] != ids[:-2, 1:-1]) | (ids[1:-1, 1:-1] != ids[2:, 1:-1]) | \
        (ids[1:-1, 1:-1] != ids[1:-1, :-2]) | (ids[1:-1, 1:-1] != ids[1:-1, 2:])
    assert np.all(edge[grey] | np.roll(edge, 1, 0)[grey] | np.roll(edge, -1, 0)[grey]
                  | np.roll(edge, 1, 1)[grey] | np.roll(edge, -1, 1)[grey])
    # total brightness equals the box's projected area (a box face at z = 1.95 m)
    area_px = (0.5 * 60 / 1.95) ** 2
    assert abs(r3.rgb[..., 0].sum() - area_px) < 0.03 * area_px


def test_procedural_textures_are_deterministic_and_textured():
    cam = PinholeCamera.from_intrinsics(60, 60, 31.5, 23.5, W, H)
    for tex in ("noise", "checker", "stripes"):
        mats = [Material((0.9, 0.8, 0.7), texture=tex, texture_scale=0.05, seed=s) for s in (1, 1, 2)]
        rgbs = []
        for m in mats:
            scene = Scene([Plane((2, 2), material=m, pose=Transform(np.eye(3), [0, 0, 1.5]))])
            rgbs.append(render(scene, cam, Transform.identity()).rgb)
        np.testing.assert_array_equal(rgbs[0], rgbs[1])
        assert rgbs[0][..., 0].std() > 0.1
        if tex == "noise":
            assert not np.array_equal(rgbs[0], rgbs[2])


def test_scene_ids_and_errors():
    scene = Scene()
    a = scene.add(Sphere(0.1))
    b = scene.add(Box((0.1, 0.1, 0.1), id=7))
    c = scene.add(Sphere(0.1))
    assert (a, b, c) == (0, 7, 8)
    with pytest.raises(InputError):
        scene.add(Box((0.1, 0.1, 0.1), id=7))
    with pytest.raises(InputError):
        Box((0.1, -0.1, 0.1))
    with pytest.raises(InputError):
        Material((2.0, 0, 0))
    with pytest.raises(InputError):
        Material(texture="marble")
    with pytest.raises(InputError):
        render(scene, small_camera(), Transform.identity(), supersample=0)
    t, ids, n, p = scene.intersect([0, 0, -1.0], [0, 0, 1.0])
    assert ids[0] in (0, 8) and abs(t[0] - 0.9) < 1e-9
    np.testing.assert_allclose(n[0], [0, 0, -1.0], atol=1e-12)
    t, ids, n, p = scene.intersect([0, 0, -1.0], [0, 1.0, 0])
    assert ids[0] == -1 and np.isinf(t[0]) and np.all(np.isnan(p[0]))


def test_primitive_intersect_world_frame():
    cyl = Cylinder(0.1, 0.4, pose=Transform(rotation_x(np.pi / 2), [0, 0, 2.0]))  # axis along world z
    t, n, uv = cyl.intersect([[0, 0, 0], [0.05, 0, 0], [0.5, 0, 0]], [[0, 0, 1.0], [0, 0, 1.0], [0, 0, 1.0]])
    np.testing.assert_allclose(t[:2], [1.8, 1.8])
    assert np.isinf(t[2])
    np.testing.assert_allclose(n[0], [0, 0, -1.0], atol=1e-12)
    cap = Capsule(0.1, 0.4, pose=Transform(np.eye(3), [0, 0, 2.0]))
    t, n, uv = cap.intersect([[0, -1.0, 2.0]], [[0, 1.0, 0]])
    np.testing.assert_allclose(t, [1.0 - 0.3])
    np.testing.assert_allclose(n[0], [0, -1.0, 0], atol=1e-12)
    lo, hi = cap.bounds()
    np.testing.assert_allclose(lo, [-0.1, -0.3, 1.9])
    np.testing.assert_allclose(hi, [0.1, 0.3, 2.1])


def test_bench_scene_renders_every_part():
    from pointloc.bench_studio import pointing_like_scene

    scene, rig, w2l = pointing_like_scene()
    cam = rig.left.scaled(0.25)
    r = render(scene, cam, w2l)
    seen = set(np.unique(r.object_id)) - {-1}
    for label in ("floor", "wall", "table", "box", "cylinder", "ball", "person", "head"):
        assert any(o.id in seen for o in scene.by_label(label)), label
    assert np.all(np.isfinite(r.depth[r.object_id >= 0]))


def test_soft_shadows_have_penumbrae_of_the_right_width():
    cam = PinholeCamera.from_intrinsics(200, 200, 99.5, 99.5, 200, 200)
    floor = Plane(None, material=Material((0.5, 0.5, 0.5)), pose=Transform(rotation_x(np.pi / 2), [0, 0, 0]))
    # a thin 0.4 m square roof 0.5 m above the floor; light at 45 degrees casts its shadow on
    # x in [0.3, 0.7]; the camera looks straight down on the shadow
    roof = Box((0.4, 0.01, 0.4), material=Material((0.5, 0.5, 0.5)), pose=Transform(np.eye(3), [0, -0.5, 2.0]))
    world2cam = Transform(rotation_x(-np.pi / 2), [0.5, -3.0, 2.0]).inverse()
    kw = dict(direction=(1.0, 1.0, 0), intensity=0.7, ambient=0.3)
    hard = render(Scene([floor, roof], light=Light(**kw)), cam, world2cam)
    soft = render(Scene([floor, roof], light=Light(**kw, angular_radius_deg=5.0, shadow_samples=32)), cam, world2cam)
    np.testing.assert_array_equal(hard.object_id, soft.object_id)
    on_floor = hard.object_id == 0
    pw = world2cam.inverse().apply(hard.points_camera().reshape(-1, 3)).reshape(200, 200, 3)
    x, z = pw[..., 0] - 0.5, pw[..., 2] - 2.0
    lit_full = 0.5 * (0.3 + 0.7 * np.sqrt(0.5))
    # penumbra half-width: 0.71 m of shadow ray * tan(5 deg) = 6.2 cm (8.7 cm along x)
    inside = on_floor & (np.abs(x) < 0.2 - 0.1) & (np.abs(z) < 0.2 - 0.08)
    outside = on_floor & ((np.abs(x) > 0.2 + 0.1) | (np.abs(z) > 0.2 + 0.08)) & (x > -0.3)
    assert inside.sum() > 100 and outside.sum() > 1000
    np.testing.assert_allclose(soft.rgb[inside], 0.15, atol=1e-5)
    np.testing.assert_allclose(soft.rgb[outside], lit_full, atol=1e-5)
    band = on_floor & (np.abs(np.abs(x) - 0.2) < 0.04) & (np.abs(z) < 0.05)
    values = soft.rgb[band][:, 0]
    assert band.sum() > 20 and np.mean((values > 0.16) & (values < lit_full - 0.01)) > 0.9  # graded
    hv = hard.rgb[band][:, 0]
    assert np.all((np.abs(hv - 0.15) < 1e-5) | (np.abs(hv - lit_full) < 1e-5))  # hard: two levels
    # the penumbra is centred on the hard edge: as much light is lost outside as gained inside
    row = on_floor[100] & (x[100] > -0.3)
    assert abs(soft.rgb[100, row, 0].sum() - hard.rgb[100, row, 0].sum()) < 0.02 * hard.rgb[100, row, 0].sum()


@pytest.mark.parametrize("flip", [False, True])
def test_coinciding_surfaces_go_to_the_first_object_listed(flip):
    # a door frame flush with its wall: two surfaces in one plane whose hits differ in the last
    # bits only (here the frame is tilted by 1e-12 rad, so half of it would be nearer); the
    # first object listed must win every such ray, on every CPU (the bundled people-d435
    # frames' colours and a distractor's visible pixels depended on it)
    cam = small_camera(-0.15, 0.02)
    wall = Box((3.0, 3.0, 0.1), material=Material((0.8, 0.8, 0.8)), pose=Transform(np.eye(3), [0.0, 0.0, 3.05]))
    frame = Box((0.6, 0.6, 0.1), material=Material((0.2, 0.2, 0.2)),
                pose=Transform(rotation_x(1e-12), [0.1, -0.05, 3.05]))  # tilted by 1e-12 rad
    first, second = (frame, wall) if flip else (wall, frame)
    scene = Scene([first, second])
    here = Transform(np.eye(3), [0.0, 0.0, 0.0])
    r = render(scene, cam, here)
    both = render(Scene([frame]), cam, here).object_id >= 0  # where the frame lies on the wall
    assert (r.object_id >= 0).all() and 0.05 < both.mean() < 0.9
    assert (r.object_id[both] == first.id).all()
    assert (r.object_id[~both] == wall.id).all()
    rays = camera_rays(cam).reshape(-1, 3)
    _, ids, _, _ = scene.intersect(np.zeros_like(rays), rays)
    np.testing.assert_array_equal(ids.reshape(r.object_id.shape), r.object_id)
