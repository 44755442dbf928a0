"""Sensor models of the synthetic studio: stereo webcams and depth cameras (studio layer, ch. 0).

* :func:`webcam_rig` / :func:`place_rig` / :func:`capture_stereo`: two 640x480 webcams about
  27 cm apart (f about 700 px), raised and tilted down, optionally converging, with lens
  distortion (rendered directly: every ray goes through an undistorted pixel centre), exposure
  gain, vignetting, a slight optical blur, per-camera colour response, photon (shot) and read
  noise, gamma encoding and 8-bit quantisation. The returned :class:`pointloc.camera.StereoRig`
  is the TRUE calibration of the images.
* :class:`D435` and :class:`Kinect1`: active stereo / structured-light depth cameras modelled
  in disparity space: the disparity ``d = f b / Z`` is aggregated over a small matching window
  (edges smear into "flying pixels"), perturbed by spatially correlated noise of
  ``disparity_sigma_px`` and quantised to ``subpixel_step_px``; depth is ``f b / d`` quantised
  to ``depth_scale`` (1 mm) and stored as uint16. Holes (0) appear where the second view (the
  right IR imager / the projector, ``baseline_m`` to the +x side) cannot see the surface
  (occluded, or outside its field of view: the invalid band along the left image edge), at
  strong depth discontinuities, on grazing surfaces, outside ``[min_range_m, max_range_m]``
  and, increasingly, at long range. The depth error therefore grows as ``Z**2``:
  :meth:`DepthSensor.depth_sigma`, and so do the steps between the depths it can report
  (:meth:`DepthSensor.depth_step`). :class:`KinectV1` is the Kinect v1 of real records:
  coarser steps (2.4 cm at 2.5 m) and holes on dark and shiny surfaces too.

Notebook: ``notebooks/00-studio.ipynb``; docs: ``docs/chapters/00-studio.md``.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..camera import PinholeCamera, StereoRig
from ..errors import InputError
from ..transforms import Transform, rotation_from_rotvec, rotation_x, rotation_y
from .render import Render, Scene, _mul3, render

__all__ = [
    "DEFAULT_WEBCAM_DIST",
    "webcam_rig",
    "place_rig",
    "expose",
    "capture_stereo",
    "DepthSensor",
    "D435",
    "Kinect1",
    "KinectV1",
    "capture_depth",
]

#: Lens distortion (k1, k2, p1, p2, k3) of the studio webcams when ``webcam_rig(dist=None)``:
#: a mild barrel distortion typical of a 60-degree webcam lens (about 4 px at the corners).
DEFAULT_WEBCAM_DIST: tuple[float, float, float, float, float] = (-0.05, 0.06, 0.0, 0.0, 0.0)

#: Per-camera colour response (RGB gains) of the left and right webcams: the two cameras of a
#: real pair never have identical white balance.
_WEBCAM_GAINS = (np.array([1.00, 1.00, 1.00]), np.array([1.04, 0.98, 0.94]))


def webcam_rig(baseline_m: float = 0.27, f_px: float = 700.0, width: int = 640, height: int = 480,
               converge_deg: float = 0.0, dist: ArrayLike | None = None,
               seed: int | None = None) -> StereoRig:
    """The true calibration of the studio's stereo webcams.

    Parameters
    ----------
    baseline_m : float
        Distance between the optical centres, metres (the right camera is to the +x side).
    f_px : float
        Focal length, pixels (fx = fy).
    width, height : int
        Image size, pixels.
    converge_deg : float
        Total toe-in angle: each camera is turned ``converge_deg / 2`` toward the other about
        its y axis (0 = parallel optical axes).
    dist : array_like (5,) or (2, 5), optional
        OpenCV distortion of both cameras (or one row per camera). ``None`` gives
        :data:`DEFAULT_WEBCAM_DIST`; pass zeros for ideal lenses.
    seed : int, optional
        When given, the two cameras get realistic manufacturing differences: focal lengths
        +-1 %, principal points +-4 px, a relative rotation of a few tenths of a degree and
        a baseline error of +-2 mm. The returned rig is still the exact truth.

    Returns
    -------
    StereoRig
        ``left2right`` with ``T`` about ``(-baseline_m, 0, 0)``.
    """
    if not baseline_m > 0 or not f_px > 0:
        raise InputError(f"webcam_rig needs baseline_m > 0 and f_px > 0, got {baseline_m}, {f_px}")
    if dist is None:
        dists = np.array([DEFAULT_WEBCAM_DIST, DEFAULT_WEBCAM_DIST], float)
    else:
        d = np.asarray(dist, float)
        if d.shape == (5,):
            dists = np.stack([d, d])
        elif d.shape == (2, 5):
            dists = d
        else:
            raise InputError(f"webcam_rig dist must have shape (5,) or (2, 5), got {d.shape}")
    cx, cy = (width - 1) / 2, (height - 1) / 2
    fl = fr = float(f_px)
    cl = [cx, cy]
    cr = [cx, cy]
    extra_rot = np.eye(3)
    b = float(baseline_m)
    if seed is not None:
        rng = np.random.default_rng(seed)
        fl, fr = f_px * (1 + 0.01 * rng.uniform(-1, 1, 2))
        cl = [cx + 4 * rng.uniform(-1, 1), cy + 4 * rng.uniform(-1, 1)]
        cr = [cx + 4 * rng.uniform(-1, 1), cy + 4 * rng.uniform(-1, 1)]
        extra_rot = rotation_from_rotvec(np.radians(0.3) * rng.uniform(-1, 1, 3))
        b += 0.002 * rng.uniform(-1, 1)
    left = PinholeCamera.from_intrinsics(fl, fl, cl[0], cl[1], width, height, dists[0])
    right = PinholeCamera.from_intrinsics(fr, fr, cr[0], cr[1], width, height, dists[1])
    half = np.radians(converge_deg) / 2
    # rig frame: midpoint between the cameras; cam2rig rotations and centres
    left2rig = Transform(rotation_y(+half), [-b / 2, 0.0, 0.0])
    right2rig = Transform(rotation_y(-half) @ extra_rot, [b / 2, 0.0, 0.0])
    return StereoRig(left, right, right2rig.inverse() @ left2rig)


def place_rig(height_m: float = 1.2, tilt_deg: float = 15.0, position: ArrayLike = (0.0, 0.0, 0.0),
              yaw_deg: float = 0.0) -> Transform:
    """Pose ``world2left`` of the left camera of a rig raised above the floor and tilted down.

    Studio world frame: origin on the floor, x right, y DOWN (floor y = 0), z forward.

    Parameters
    ----------
    height_m : float
        Height of the left optical centre above the floor, metres.
    tilt_deg : float
        Downward pitch of the optical axis, degrees (0 = horizontal, looking along +z).
    position : array_like (3,)
        World point the camera is raised from (its floor point when y = 0), metres; the
        optical centre is at ``position + (0, -height_m, 0)``.
    yaw_deg : float
        Turn about the vertical, degrees (positive turns the view toward +x).

    Returns
    -------
    Transform
        ``world2left`` (``p_left = R p_world + t``).
    """
    pos = np.asarray(position, float).reshape(3)
    centre = pos + np.array([0.0, -float(height_m), 0.0])
    R = rotation_y(np.radians(yaw_deg)) @ rotation_x(-np.radians(tilt_deg))
    return Transform(R, centre).inverse()


def _vignetting(camera: PinholeCamera, strength: float) -> NDArray[np.float32]:
    u, v = np.meshgrid(np.arange(camera.width), np.arange(camera.height))
    r2 = ((u - camera.cx) / camera.fx) ** 2 + ((v - camera.cy) / camera.fy) ** 2
    cos4 = 1.0 / (1.0 + r2) ** 2
    return (1.0 - strength * (1.0 - cos4)).astype(np.float32)


def expose(rgb_linear: NDArray[np.floating[Any]], camera: PinholeCamera, rng: np.random.Generator,
           noise_sigma: float = 2.0, exposure: float = 1.0, gamma: float = 2.2,
           gains: ArrayLike = (1.0, 1.0, 1.0), vignetting: float = 0.6, blur_sigma_px: float = 0.5
           ) -> NDArray[np.uint8]:
    """Turn linear scene radiance into an 8-bit camera image.

    Steps: exposure and per-channel gains, vignetting (``1 - vignetting * (1 - cos^4 theta)``),
    Gaussian optical blur, photon noise (standard deviation ``1.5 * noise_sigma / 255 *
    sqrt(I)`` in linear units), clipping, gamma encoding ``I ** (1 / gamma)``, read noise of
    ``noise_sigma`` grey levels and rounding to uint8.

    Parameters
    ----------
    rgb_linear : ndarray (H, W, 3)
        Linear intensity (0..1 is the sensor's range before exposure).
    camera : PinholeCamera
        Used for the vignetting centre and falloff.
    rng : numpy.random.Generator
    noise_sigma : float
        Read noise, grey levels; 0 disables all noise.

    Returns
    -------
    ndarray (H, W, 3) uint8
        RGB image.
    """
    import cv2

    img = np.asarray(rgb_linear, np.float32) * np.float32(exposure)
    img = img * np.asarray(gains, np.float32)[None, None, :]
    if vignetting > 0:
        img = img * _vignetting(camera, vignetting)[:, :, None]
    if blur_sigma_px > 0:
        img = cv2.GaussianBlur(img, (0, 0), blur_sigma_px, borderType=cv2.BORDER_REFLECT)
    img = np.clip(img, 0.0, 1.0)
    if noise_sigma > 0:
        shot = (1.5 * noise_sigma / 255.0) * np.sqrt(img)
        img = np.clip(img + shot * rng.standard_normal(img.shape, dtype=np.float32), 0.0, 1.0)
    out = 255.0 * np.power(img, np.float32(1.0 / gamma))
    if noise_sigma > 0:
        out = out + np.float32(noise_sigma) * rng.standard_normal(out.shape, dtype=np.float32)
    return np.clip(np.rint(out), 0, 255).astype(np.uint8)


def capture_stereo(scene: Scene, rig: StereoRig, world2left: Transform, noise_sigma: float = 2.0,
                   exposure: float = 1.0, gamma: float = 2.2, seed: int = 0, supersample: int = 2
                   ) -> tuple[NDArray[np.uint8], NDArray[np.uint8], Render, Render]:
    """Render and expose a stereo pair.

    Parameters
    ----------
    scene : Scene
    rig : StereoRig
        The true calibration (e.g. :func:`webcam_rig`); lens distortion is rendered.
    world2left : Transform
        Pose of the left camera (e.g. :func:`place_rig`); the right one is
        ``rig.left2right @ world2left``.
    noise_sigma : float
        Read noise in grey levels (photon noise scales with it); 0 gives noise-free images.
    exposure : float
        Exposure gain (1 = nominal). The right camera's auto-exposure settles 3 % lower.
    gamma : float
        Encoding gamma.
    seed : int
        Seed of the noise.
    supersample : int
        Anti-aliasing factor of :func:`pointloc.studio.render.render`.

    Returns
    -------
    left, right : ndarray (H, W, 3) uint8
        RGB images.
    render_left, render_right : Render
        The noise-free renders with depth, object ids and normals (ground truth).
    """
    world2right = rig.left2right @ world2left
    rl = render(scene, rig.left, world2left, supersample=supersample)
    rr = render(scene, rig.right, world2right, supersample=supersample)
    rng = np.random.default_rng(seed)
    left = expose(rl.rgb, rig.left, rng, noise_sigma, exposure, gamma, _WEBCAM_GAINS[0])
    right = expose(rr.rgb, rig.right, rng, noise_sigma, exposure * 0.97, gamma, _WEBCAM_GAINS[1])
    return left, right, rl, rr


# ------------------------------------------------------------------------------------------
# depth cameras
# ------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class DepthSensor:
    """A disparity-based depth camera (base of :class:`D435` and :class:`Kinect1`).

    Parameters
    ----------
    name : str
    width, height : int
        Depth frame size, pixels.
    fx, fy, cx, cy : float
        Depth intrinsics, pixels (the depth image is distortion-free).
    baseline_m : float
        Baseline between the depth camera and its second view (IR imager or projector), which
        sits ``baseline_m`` to the camera's +x side.
    disparity_sigma_px : float
        Standard deviation of the disparity noise, pixels.
    subpixel_step_px : float
        Disparity quantisation step, pixels.
    noise_corr_px : float
        Spatial correlation (Gaussian sigma, pixels) of the disparity noise.
    depth_scale : float
        Metres per unit of the uint16 frame.
    min_range_m, max_range_m : float
        Depths outside this range are holes (0).
    smear_px : float
        Gaussian sigma (pixels) of the matching-window aggregation of disparity: edges smear
        into intermediate depths ("flying pixels"), most visible at long range.
    edge_jump_px : float
        A disparity range larger than this within the ``edge_window_px`` window marks a
        discontinuity, whose pixels become holes with probability ``edge_hole_prob``.
    edge_window_px : int
        Odd window size of the discontinuity test, pixels.
    edge_hole_prob : float
    grazing_cos : float
        Surfaces seen at ``|cos(incidence)|`` below this are holes.
    far_dropout : float
        Probability of a hole at ``max_range_m`` (rising linearly from ``0.6 * max_range_m``).
    color_noise_sigma : float
        Read noise of the aligned colour image, grey levels.
    dark_albedo : float
        Surfaces whose base albedo (mean of the material's colour) is below this lose depth
        (0: off): the projected pattern is too faint on them. The chance of a hole rises
        linearly from 0 at ``dark_albedo`` to ``dark_hole_prob`` at albedo 0.
    dark_hole_prob : float
        Chance (0-1) of a hole on a black surface (albedo 0).
    shiny_specular : float
        Materials with ``specular`` at least this (and > 0) reflect the pattern away: holes
        with a chance rising from 0 on a surface facing the camera to ``shiny_hole_prob`` at
        45 degrees of incidence and beyond (0: off).
    shiny_hole_prob : float
        Chance (0-1) of a hole on a shiny surface at 45 degrees of incidence and beyond.
    hole_blob_px : float
        Spatial correlation (Gaussian sigma, pixels) of those material holes: they come in
        patches, not single pixels.
    """

    name: str = "depth"
    width: int = 640
    height: int = 480
    fx: float = 383.0
    fy: float = 383.0
    cx: float = 319.5
    cy: float = 239.5
    baseline_m: float = 0.05
    disparity_sigma_px: float = 0.08
    subpixel_step_px: float = 1.0 / 32.0
    noise_corr_px: float = 0.8
    depth_scale: float = 0.001
    min_range_m: float = 0.28
    max_range_m: float = 10.0
    smear_px: float = 0.8
    edge_jump_px: float = 2.0
    edge_window_px: int = 5
    edge_hole_prob: float = 0.6
    grazing_cos: float = 0.12
    far_dropout: float = 0.5
    color_noise_sigma: float = 1.5
    dark_albedo: float = 0.0
    dark_hole_prob: float = 0.0
    shiny_specular: float = 0.0
    shiny_hole_prob: float = 0.0
    hole_blob_px: float = 2.0

    def __post_init__(self) -> None:
        if not (self.fx > 0 and self.fy > 0 and self.baseline_m > 0 and self.depth_scale > 0):
            raise InputError(f"{self.name}: fx, fy, baseline_m and depth_scale must be > 0")
        if not (0 <= self.min_range_m < self.max_range_m):
            raise InputError(f"{self.name}: need 0 <= min_range_m < max_range_m")
        if self.edge_window_px < 1 or self.edge_window_px % 2 == 0:
            raise InputError(f"{self.name}: edge_window_px must be odd and >= 1")
        if not (0 <= self.dark_hole_prob <= 1 and 0 <= self.shiny_hole_prob <= 1):
            raise InputError(f"{self.name}: dark_hole_prob and shiny_hole_prob must be in [0, 1]")
        if not (0 <= self.dark_albedo <= 1 and self.shiny_specular >= 0 and self.hole_blob_px > 0):
            raise InputError(f"{self.name}: need 0 <= dark_albedo <= 1, shiny_specular >= 0, hole_blob_px > 0")

    def camera(self) -> PinholeCamera:
        """The depth camera as a distortion-free :class:`PinholeCamera`."""
        return PinholeCamera.from_intrinsics(self.fx, self.fy, self.cx, self.cy, self.width, self.height)

    def intrinsics(self) -> Any:
        """:class:`pointloc.io.DepthIntrinsics` of the depth frames (with ``depth_scale``)."""
        from ..io import DepthIntrinsics

        return DepthIntrinsics(self.fx, self.fy, self.cx, self.cy, self.width, self.height, self.depth_scale)

    @property
    def fb(self) -> float:
        """Focal length times baseline, pixel metres (disparity = fb / Z)."""
        return self.fx * self.baseline_m

    def depth_sigma(self, z: ArrayLike) -> NDArray[np.float64]:
        """Standard deviation of the reported depth at true depth ``z`` (m), metres.

        ``z^2 * sigma_d / (f b)`` with ``sigma_d`` the disparity noise combined with the
        disparity quantisation (``step^2 / 12``); the 1-unit depth quantisation
        (``depth_scale^2 / 12``) is added in quadrature.
        """
        z = np.asarray(z, dtype=np.float64)
        sd = np.sqrt(self.disparity_sigma_px ** 2 + self.subpixel_step_px ** 2 / 12.0)
        return np.sqrt((z ** 2 * sd / self.fb) ** 2 + self.depth_scale ** 2 / 12.0)

    def depth_step(self, z: ArrayLike) -> NDArray[np.float64]:
        """Spacing (m, shape of ``z``) of the depths the sensor can report near true depth ``z``
        (m, any shape; valid below ``f b / s``, where the disparity is one step).

        Disparity comes in steps of ``s = subpixel_step_px``, so the reported depths are
        ``f b / (k s)``; at ``z`` the gap between neighbouring levels (the level at ``z`` and
        the next one farther) is ``f b / (d - s) - f b / d`` with ``d = f b / z``, i.e. about
        ``z^2 s / (f b)``: the steps grow with ``z^2``.
        """
        z = np.asarray(z, dtype=np.float64)
        s = self.subpixel_step_px
        d = self.fb / z
        return self.fb / (d - s) - self.fb / d

    def second_view_in_camera(self) -> NDArray[np.float64]:
        """Centre (3,) of the second view (IR imager / projector) in the depth camera frame."""
        return np.array([self.baseline_m, 0.0, 0.0])


@dataclass(frozen=True)
class D435(DepthSensor):
    """Intel RealSense D435 at 640x480: fx = fy = 383 px, 50 mm baseline, subpixel noise
    0.08 px (1/32 px steps), 1 mm units (depth_scale 0.001), range 0.28 to 10 m.

    Disparity noise is spatially correlated (``noise_corr_px = 2.5``). Any field of
    :class:`DepthSensor` can be overridden, e.g. ``D435(disparity_sigma_px=0.1)``.
    """

    name: str = "D435"
    # Real D435 disparity noise is blotchy: the stereo matcher aggregates over a window of
    # several pixels, so neighbouring pixels share their error (Gaussian sigma ~2.5 px here).
    noise_corr_px: float = 2.5


@dataclass(frozen=True)
class Kinect1(DepthSensor):
    """Microsoft Kinect v1 at 640x480: f = 525 px, 75 mm emitter-to-camera baseline, disparity
    quantised to 1/8 px with 0.05 px noise (about 1.6 mm at 1 m, 4 cm at 5 m), range 0.5 to
    4.5 m; frames written in 1 mm units like the D435's."""

    name: str = "Kinect1"
    fx: float = 525.0
    fy: float = 525.0
    baseline_m: float = 0.075
    disparity_sigma_px: float = 0.05
    subpixel_step_px: float = 0.125
    noise_corr_px: float = 1.0
    min_range_m: float = 0.5
    max_range_m: float = 4.5
    smear_px: float = 1.0
    edge_window_px: int = 7
    edge_hole_prob: float = 0.7
    grazing_cos: float = 0.15
    far_dropout: float = 0.3
    color_noise_sigma: float = 2.0


@dataclass(frozen=True)
class KinectV1(Kinect1):
    """The Kinect v1 as real records show it (the ``uc3m-people`` and PCL frames): the geometry
    of :class:`Kinect1` with coarser disparity steps, 1/6 px (depth steps of
    ``z^2 / 6 / (f b)``: 0.4 cm at 1 m, 2.4 cm at 2.5 m, 6.1 cm at 4 m; see
    :meth:`DepthSensor.depth_step`), depth up to 6.5 m (OpenNI reports that far; the real
    frames reach 6.4 m), more holes at depth edges, and holes on dark (albedo below 0.12) and
    shiny (specular 0.4 or more) surfaces, such as black lacquered furniture, dark coats and
    screens.

    :class:`Kinect1` (the ideal 1/8 px device, no material holes) renders as it always did.
    """

    name: str = "KinectV1"
    subpixel_step_px: float = 1.0 / 6.0
    max_range_m: float = 6.5
    far_dropout: float = 0.2
    edge_hole_prob: float = 0.85
    dark_albedo: float = 0.12
    dark_hole_prob: float = 0.7
    shiny_specular: float = 0.4
    shiny_hole_prob: float = 0.8
    hole_blob_px: float = 2.0


def _material_holes(scene: Scene, sensor: DepthSensor, r: Render, cosi: NDArray[np.float64],
                    valid: NDArray[np.bool_], seed: int) -> NDArray[np.bool_]:
    """Patchy holes on dark and shiny surfaces (:class:`DepthSensor` ``dark_*``, ``shiny_*``)."""
    from scipy.special import ndtr

    oid = r.object_id
    ids = np.unique(oid[valid])
    albedo = np.ones(int(ids.max()) + 1 if ids.size else 1)
    spec = np.zeros_like(albedo)
    for o in scene.objects:
        if 0 <= o.id < albedo.size:
            albedo[o.id] = float(np.mean(o.material.color))
            spec[o.id] = float(o.material.specular)
    k = np.where(valid, oid, 0)
    p = np.zeros(oid.shape, np.float64)
    if sensor.dark_albedo > 0 and sensor.dark_hole_prob > 0:
        a = albedo[k]
        p = np.maximum(p, sensor.dark_hole_prob * np.clip((sensor.dark_albedo - a) / sensor.dark_albedo, 0.0, 1.0))
    if sensor.shiny_specular > 0 and sensor.shiny_hole_prob > 0:
        shiny = spec[k] >= sensor.shiny_specular
        turned = np.clip((1.0 - cosi) / (1.0 - np.cos(np.radians(45.0))), 0.0, 1.0)
        p = np.maximum(p, np.where(shiny, sensor.shiny_hole_prob * turned, 0.0))
    # a correlated Gaussian field thresholded at the hole chance: patches, with that chance per pixel
    u = ndtr(_correlated_noise(oid.shape, sensor.hole_blob_px, np.random.default_rng([seed, 577])).astype(np.float64))
    return valid & (u < p)


def _correlated_noise(shape: tuple[int, int], sigma_px: float, rng: np.random.Generator) -> NDArray[np.float32]:
    """Zero-mean unit-variance Gaussian noise (H, W) with Gaussian spatial correlation."""
    import cv2

    if sigma_px <= 0:
        return rng.standard_normal(shape, dtype=np.float32)
    half = int(np.ceil(3 * sigma_px))
    k = cv2.getGaussianKernel(2 * half + 1, sigma_px).ravel()
    gain = float(np.sum(k ** 2))  # variance factor of the separable kernel along one axis
    # filter a padded field and crop it, so that border pixels have the same variance
    n = rng.standard_normal((shape[0] + 2 * half, shape[1] + 2 * half), dtype=np.float32)
    out = cv2.sepFilter2D(n, -1, k, k, borderType=cv2.BORDER_CONSTANT)[half:-half, half:-half]
    return (out / np.sqrt(gain * gain)).astype(np.float32)


def _occluded_in_second_view(scene: Scene, sensor: DepthSensor, world2cam: Transform,
                             points_cam: NDArray[np.float64]) -> NDArray[np.bool_]:
    """True for camera-frame points (N, 3) that the second view cannot see."""
    cam2world = world2cam.inverse()
    c2 = cam2world.apply(sensor.second_view_in_camera())
    pw = _mul3(points_cam, cam2world.R.T) + cam2world.t
    v = pw - c2
    dist = np.linalg.norm(v, axis=1)
    t, _, _, _ = scene.intersect(np.broadcast_to(c2, v.shape), v)
    return t < dist - (2e-3 + 2e-3 * dist)


def capture_depth(scene: Scene, sensor: DepthSensor, world2cam: Transform, seed: int = 0,
                  with_color: bool = True, supersample: int = 1
                  ) -> tuple[NDArray[np.uint16], NDArray[np.uint8] | None, Render]:
    """Simulate one depth frame (and the colour image aligned to it).

    Parameters
    ----------
    scene : Scene
    sensor : DepthSensor
        :func:`D435` or :func:`Kinect1` (or a customised :class:`DepthSensor`).
    world2cam : Transform
        Pose of the depth camera.
    seed : int
        Seed of noise and holes.
    with_color : bool
        Also expose the colour image (registered to the depth frame).
    supersample : int
        Anti-aliasing of the colour image.

    Returns
    -------
    depth_u16 : ndarray (H, W) uint16
        Depth in units of ``sensor.depth_scale``; 0 = no measurement.
    color : ndarray (H, W, 3) uint8 or None
        Aligned RGB image.
    render : Render
        The noise-free render (true depth, ids, normals).
    """
    import cv2

    cam = sensor.camera()
    r = render(scene, cam, world2cam, shadows=with_color, supersample=supersample if with_color else 1)
    rng = np.random.default_rng(seed)
    z = r.depth.astype(np.float64)
    valid = np.isfinite(z) & (z > 0)
    disp = np.zeros(z.shape, np.float64)
    disp[valid] = sensor.fb / z[valid]
    H, W = z.shape
    # matching-window aggregation (normalised convolution over valid pixels)
    if sensor.smear_px > 0:
        w = valid.astype(np.float32)
        num = cv2.GaussianBlur((disp * w).astype(np.float32), (0, 0), sensor.smear_px, borderType=cv2.BORDER_REFLECT)
        den = cv2.GaussianBlur(w, (0, 0), sensor.smear_px, borderType=cv2.BORDER_REFLECT)
        with np.errstate(invalid="ignore", divide="ignore"):
            smeared = np.where(den > 1e-3, num / den, 0.0).astype(np.float64)
        # a symmetric window leaves a disparity affine in (u, v) (any plane) unchanged; near
        # discontinuities it mixes foreground and background ("flying pixels")
        d_out = np.where(valid, smeared, 0.0)
    else:
        d_out = disp.copy()
    holes = ~valid
    # discontinuities
    kern = np.ones((sensor.edge_window_px, sensor.edge_window_px), np.uint8)
    dmax = cv2.dilate(np.where(valid, disp, 0).astype(np.float32), kern)
    dmin = cv2.erode(np.where(valid, disp, 1e6).astype(np.float32), kern)
    edge = valid & ((dmax - dmin) > sensor.edge_jump_px)
    holes |= edge & (rng.random(z.shape) < sensor.edge_hole_prob)
    # outside the second view's field of view: the band at the left image edge, d px wide
    cols = np.arange(W, dtype=np.float64)[None, :]
    holes |= valid & (cols - disp < -0.5)
    # grazing incidence
    rays = np.stack(np.meshgrid((np.arange(W) - sensor.cx) / sensor.fx, (np.arange(H) - sensor.cy) / sensor.fy), -1)
    rays = np.concatenate([rays, np.ones((H, W, 1))], axis=2)
    rays /= np.linalg.norm(rays, axis=2, keepdims=True)
    cosi = np.abs(np.einsum("hwc,hwc->hw", rays, r.normal.astype(np.float64)))
    holes |= valid & (cosi < sensor.grazing_cos)
    if sensor.dark_hole_prob > 0 or sensor.shiny_hole_prob > 0:
        holes |= _material_holes(scene, sensor, r, cosi, valid, seed)
    # occlusion from the second view
    idx = np.flatnonzero(valid & ~holes)
    if idx.size:
        pts = np.column_stack([rays.reshape(-1, 3)[idx] / rays.reshape(-1, 3)[idx, 2:3] * z.ravel()[idx, None]])
        occ = _occluded_in_second_view(scene, sensor, world2cam, pts)
        hf = holes.ravel()
        hf[idx[occ]] = True
        holes = hf.reshape(H, W)
    # noise and quantisation in disparity
    noise = _correlated_noise((H, W), sensor.noise_corr_px, rng).astype(np.float64)
    d_noisy = d_out + sensor.disparity_sigma_px * noise
    if sensor.subpixel_step_px > 0:
        d_noisy = np.round(d_noisy / sensor.subpixel_step_px) * sensor.subpixel_step_px
    with np.errstate(divide="ignore", invalid="ignore"):
        z_meas = np.where(d_noisy > 0, sensor.fb / d_noisy, 0.0)
    far = np.clip((z - 0.6 * sensor.max_range_m) / (0.4 * sensor.max_range_m), 0, 1) * sensor.far_dropout
    holes |= valid & (rng.random(z.shape) < far)
    holes |= (z_meas < sensor.min_range_m) | (z_meas > sensor.max_range_m) | ~(d_noisy > 0)
    units = np.rint(z_meas / sensor.depth_scale)
    units = np.where(holes, 0, np.clip(units, 0, 65535))
    depth_u16 = units.astype(np.uint16)
    color = None
    if with_color:
        color = expose(r.rgb, cam, rng, noise_sigma=sensor.color_noise_sigma, vignetting=0.3, blur_sigma_px=0.4)
    return depth_u16, color, r
