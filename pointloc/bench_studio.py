"""Benchmark of the studio renderer (bench layer): time a 640x480 stereo pair on one core.

Used by ``pointloc bench`` (section ``render``, :mod:`pointloc.bench`); the target of the
issue is a stereo pair in under 1 s. Chapter 0 (``docs/chapters/00-studio.md``).

The peer, in the same run: VTK through pyvista, off screen (EGL, Mesa's software rasteriser
held to one thread by ``LP_NUM_THREADS=1``), rendering the same scene (every primitive
tessellated, the same cameras' intrinsics and poses, the same directional light) as a stereo
pair of images read back to memory, with and without VTK's shadow maps. It draws flat colours
(no procedural textures, no lens distortion, no anti-aliasing): a rasteriser's cost for the
same geometry, not the same pictures.
"""
from __future__ import annotations

import statistics
import time
from typing import Any

import numpy as np

__all__ = ["pointing_like_scene", "bench_render", "vtk_plotter", "vtk_view", "vtk_peer", "bench_section"]


def pointing_like_scene(seed: int = 0) -> Any:
    """A room with a table, five objects and a person (capsule limbs, textured ellipsoid head).

    Returns
    -------
    scene : pointloc.studio.render.Scene
    rig : pointloc.camera.StereoRig
        ``webcam_rig()`` (640x480, f = 700 px, 27 cm baseline, default distortion).
    world2left : pointloc.transforms.Transform
    """
    from .studio.render import (Box, Capsule, Cylinder, Ellipsoid, Light, Material, Scene, Sphere,
                                add_room)
    from .studio.sensors import place_rig, webcam_rig
    from .transforms import Transform, rotation_x, rotation_y, rotation_z

    rng = np.random.default_rng(seed)
    scene = Scene(light=Light(direction=(0.3, 1.0, 0.6), intensity=0.7, ambient=0.3))
    add_room(scene, seed=seed, wall_z=5.0, side_walls_x=2.5)
    wood = Material((0.45, 0.28, 0.14), texture="noise", texture_scale=0.03, seed=seed)
    scene.add(Box((1.2, 0.04, 0.8), label="table", material=wood,
                  pose=Transform(np.eye(3), [0.4, -0.72, 2.6])))
    for sx in (-0.15, 0.95):
        for sz in (2.25, 2.95):
            scene.add(Box((0.05, 0.7, 0.05), label="table", material=wood,
                          pose=Transform(np.eye(3), [sx, -0.35, sz])))
    cols = [(0.7, 0.1, 0.1), (0.1, 0.5, 0.1), (0.1, 0.2, 0.7), (0.8, 0.7, 0.1), (0.6, 0.3, 0.6)]
    for k, c in enumerate(cols):
        x = 0.0 + 0.22 * k
        mat = Material(c, texture="noise", texture_scale=0.02, seed=k, color2=tuple(0.5 * np.asarray(c)))
        if k % 3 == 0:
            scene.add(Box((0.1, 0.12, 0.1), label="box", material=mat,
                          pose=Transform(rotation_y(rng.uniform(0, 1)), [x, -0.8, 2.5 + 0.1 * (k % 2)])))
        elif k % 3 == 1:
            scene.add(Cylinder(0.04, 0.15, label="cylinder", material=mat,
                               pose=Transform(np.eye(3), [x, -0.815, 2.5 + 0.1 * (k % 2)])))
        else:
            scene.add(Sphere(0.05, label="ball", material=mat, pose=Transform(np.eye(3), [x, -0.79, 2.6])))
    # a person at the left: legs, torso, arms (one pointing), head with a face image
    skin = Material((0.75, 0.55, 0.45))
    cloth = Material((0.2, 0.25, 0.4), texture="noise", texture_scale=0.02)
    px, pz = -0.9, 3.4
    for dx in (-0.1, 0.1):
        scene.add(Capsule(0.07, 0.75, label="person", material=cloth,
                          pose=Transform(np.eye(3), [px + dx, -0.45, pz])))
    scene.add(Capsule(0.17, 0.45, label="person", material=cloth, pose=Transform(np.eye(3), [px, -1.2, pz])))
    scene.add(Capsule(0.05, 0.55, label="person", material=cloth,
                      pose=Transform(rotation_z(0.15), [px - 0.25, -1.15, pz])))
    scene.add(Capsule(0.05, 0.6, label="person", material=skin,
                      pose=Transform(rotation_z(-1.2) @ rotation_x(0.3), [px + 0.45, -1.45, pz - 0.05])))
    from .datasets import astronaut

    head = Material((0.75, 0.55, 0.45), texture=astronaut())
    scene.add(Ellipsoid((0.085, 0.115, 0.1), label="head", material=head,
                        pose=Transform(rotation_y(0.4), [px, -1.72, pz])))
    rig = webcam_rig()
    world2left = place_rig(1.3, 8.0, position=(-rig.baseline / 2, 0.0, 0.0))
    return scene, rig, world2left


def _time(fn: Any, repeats: int) -> tuple[list[float], list[float]]:
    """Wall-clock and process CPU seconds of ``repeats`` calls."""
    wall, cpu = [], []
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        fn()
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    return wall, cpu


def bench_render(repeats: int = 5) -> list[dict[str, Any]]:
    """Time the rendering of a 640x480 stereo pair of :func:`pointing_like_scene`.

    Rows: both views with hard shadows (``supersample`` 1 and 2), with soft shadows, and the full
    :func:`pointloc.studio.sensors.capture_stereo` (render with 2x2 adaptive anti-aliasing,
    then distortion, noise, blur, vignetting). Call it under a one-thread limit (as ``pointloc
    bench`` does) for one-core numbers. The first (cold) call, which builds the cached ray
    grids, is timed separately.

    Returns
    -------
    list of dict
        ``case``, ``median_s``, ``min_s`` (wall clock), ``cpu_median_s`` (process CPU time, a
        steadier figure on a shared machine), ``repeats``, ``target_s`` (1.0 for the plain
        pair).
    """
    from .studio.render import render
    from .studio.sensors import capture_stereo

    scene, rig, w2l = pointing_like_scene()
    w2r = rig.left2right @ w2l

    def pair(ss: int) -> None:
        render(scene, rig.left, w2l, supersample=ss)
        render(scene, rig.right, w2r, supersample=ss)

    from .studio import render as render_mod

    render_mod._RAY_CACHE.clear()
    w, c = _time(lambda: pair(1), 1)
    rows: list[dict[str, Any]] = [{"case": "stereo pair, shadows, cold (builds ray cache)", "median_s": w[0],
                                   "min_s": w[0], "cpu_median_s": c[0], "repeats": 1, "target_s": None}]
    from dataclasses import replace

    hard_light = scene.light
    soft_light = replace(hard_light, angular_radius_deg=2.0)

    def soft_pair() -> None:
        scene.light = soft_light
        try:
            pair(1)
        finally:
            scene.light = hard_light

    cases = [
        ("stereo pair, shadows, supersample 1", lambda: pair(1), 1.0),
        ("stereo pair, soft shadows (2 deg light, 16 rays in penumbrae)", soft_pair, None),
        ("stereo pair, shadows, supersample 2 (adaptive)", lambda: pair(2), None),
        ("capture_stereo (render ss 2 + sensor model)", lambda: capture_stereo(scene, rig, w2l), None),
    ]
    for name, fn, target in cases:
        ts, cs = _time(fn, repeats)
        rows.append({"case": name, "median_s": statistics.median(ts), "min_s": min(ts),
                     "cpu_median_s": statistics.median(cs), "repeats": repeats, "target_s": target})
    return rows


def _vtk_mesh(pv: Any, obj: Any) -> Any:
    """A pyvista mesh of one studio primitive in world coordinates (None for unknown kinds)."""
    from .studio import render as rd

    if isinstance(obj, rd.Plane):
        w, h = obj.size if obj.size is not None else (30.0, 30.0)
        m = pv.Plane(center=(0, 0, 0), direction=(0, 0, 1), i_size=w, j_size=h, i_resolution=1, j_resolution=1)
    elif isinstance(obj, rd.Box):
        sx, sy, sz = (float(v) / 2 for v in obj.size)
        m = pv.Box(bounds=(-sx, sx, -sy, sy, -sz, sz))
    elif isinstance(obj, rd.Cylinder):
        m = pv.Cylinder(center=(0, 0, 0), direction=(0, 1, 0), radius=obj.radius, height=obj.height, resolution=48)
    elif isinstance(obj, rd.Capsule):
        half = obj.length / 2
        m = pv.Cylinder(center=(0, 0, 0), direction=(0, 1, 0), radius=obj.radius, height=obj.length,
                        resolution=32, capping=False)
        for y in (-half, half):
            m = m.merge(pv.Sphere(radius=obj.radius, center=(0, y, 0), theta_resolution=32, phi_resolution=16))
    elif isinstance(obj, rd.Sphere):
        m = pv.Sphere(radius=obj.radius, theta_resolution=48, phi_resolution=24)
    elif isinstance(obj, rd.Ellipsoid):
        m = pv.ParametricEllipsoid(*obj.radii, u_res=48, v_res=24)
    else:
        return None
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = obj.pose.R, obj.pose.t
    return m.transform(T, inplace=False)


def vtk_plotter(scene: Any, size: tuple[int, int], shadows: bool = False) -> Any:
    """A pyvista off-screen plotter holding a studio scene: every primitive tessellated
    (:func:`_vtk_mesh`) in its flat colour, the scene's directional light plus its ambient as a
    headlight, optionally VTK's shadow maps. ``size`` is (width, height) in pixels."""
    import os

    os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")
    import pyvista as pv

    pl = pv.Plotter(off_screen=True, window_size=list(size), lighting="none")
    for obj in scene.objects:
        m = _vtk_mesh(pv, obj)
        if m is not None:
            c = np.clip(np.asarray(obj.material.color, float), 0, 1) ** (1 / 2.2)  # linear to sRGB
            pl.add_mesh(m, color=c, smooth_shading=True)
    L = scene.light
    d = np.asarray(L.direction if L.direction is not None else (0.3, 1.0, 0.5), float)  # from the light
    light = pv.Light(light_type="scene light", intensity=float(L.intensity))
    light.positional = False
    light.position, light.focal_point = tuple(-10.0 * d / np.linalg.norm(d)), (0.0, 0.0, 0.0)
    pl.add_light(light)
    pl.add_light(pv.Light(light_type="headlight", intensity=float(L.ambient)))
    if shadows:
        pl.enable_shadows()
    pl.set_background(tuple(float(v) ** (1 / 2.2) for v in scene.background))
    return pl


def vtk_view(pl: Any, camera: Any, world2cam: Any) -> None:
    """Point the plotter's camera like a :class:`pointloc.camera.PinholeCamera` at ``world2cam``:
    its centre, axes (y down), vertical field of view from ``fy`` and its principal point (as
    VTK's window centre, in normalised device coordinates)."""
    c2w = world2cam.inverse()
    centre = c2w.t
    cam = pl.camera
    cam.position = tuple(centre)
    cam.focal_point = tuple(centre + c2w.R[:, 2])
    cam.up = tuple(-c2w.R[:, 1])  # camera y is down
    cam.view_angle = float(np.degrees(2 * np.arctan(camera.height / (2 * camera.fy))))
    w, h = camera.width, camera.height
    cam.SetWindowCenter(1.0 - 2.0 * (camera.cx + 0.5) / w, 2.0 * (camera.cy + 0.5) / h - 1.0)


def vtk_peer(repeats: int = 5) -> list[dict[str, Any]]:
    """The peer rows: :func:`pointing_like_scene` rendered by VTK (pyvista, EGL) as a stereo
    pair read back to memory, plain and with shadow maps (see the module docstring).

    Returns
    -------
    list of dict
        Rows like :func:`bench_render`'s, ``case`` starting with ``peer:``.
    """
    import os

    # Mesa's llvmpipe on one thread (read when the first GL context is made): set here, for the
    # bench, not in vtk_plotter, which tests and notebooks use too
    os.environ["LP_NUM_THREADS"] = "1"
    scene, rig, w2l = pointing_like_scene()
    views = [(rig.left, w2l), (rig.right, rig.left2right @ w2l)]
    rows: list[dict[str, Any]] = []
    for shadows in (False, True):
        pl = vtk_plotter(scene, (rig.left.width, rig.left.height), shadows)

        def pair(pl: Any = pl) -> None:
            for cam, w2c in views:
                vtk_view(pl, cam, w2c)
                pl.render()
                pl.screenshot(return_img=True)

        pair()  # first frame: context, shaders, buffers
        ts, cs = _time(pair, repeats)
        pl.close()
        rows.append({"case": "peer: VTK/pyvista (EGL, llvmpipe 1 thread), stereo pair" +
                     (", shadow maps" if shadows else ", no shadows"),
                     "median_s": statistics.median(ts), "min_s": min(ts), "cpu_median_s": statistics.median(cs),
                     "repeats": repeats, "target_s": None})
    return rows


def bench_section(quick: bool = False) -> list[dict[str, Any]]:
    """Entry point of ``pointloc bench`` (section ``render``): ours, then the VTK peer."""
    repeats = 2 if quick else 5
    return bench_render(repeats=repeats) + vtk_peer(repeats=repeats)
