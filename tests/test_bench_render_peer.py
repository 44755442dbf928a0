"""The render bench's peer draws the same scene from the same cameras: VTK's depth buffer (via
pyvista, off screen) against the studio renderer's true depth of the bench scene, both views."""
from __future__ import annotations

import numpy as np
import pytest

from pointloc.bench_studio import pointing_like_scene, vtk_plotter, vtk_view
from pointloc.studio.render import render


@pytest.mark.parametrize("view", ["left", "right"])
def test_vtk_peer_sees_the_studio_depth(view: str) -> None:
    scene, rig, w2l = pointing_like_scene()
    cam, w2c = (rig.left, w2l) if view == "left" else (rig.right, rig.left2right @ w2l)
    truth = np.asarray(render(scene, cam, w2c, supersample=1).depth)
    pl = vtk_plotter(scene, (cam.width, cam.height))
    try:
        vtk_view(pl, cam, w2c)
        pl.render()
        pl.screenshot(return_img=True)
        z = -np.asarray(pl.get_image_depth(fill_value=np.nan))  # VTK: camera z negative
    finally:
        pl.close()
    # the central half of the image (the studio renders lens distortion, VTK does not)
    h, w = truth.shape
    sl = (slice(h // 4, 3 * h // 4), slice(w // 4, 3 * w // 4))
    a, b = z[sl], truth[sl]
    ok = np.isfinite(a) & np.isfinite(b)
    assert ok.mean() > 0.99
    rel = np.abs(a[ok] - b[ok]) / b[ok]
    assert np.median(rel) < 1e-3          # same surfaces at the same depths
    assert (rel < 0.02).mean() > 0.99     # all but silhouette pixels
