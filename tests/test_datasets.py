"""The dataset registry, manifests, sample layouts and the package loaders."""
import re

import numpy as np
import pytest
import skimage.data

from pointloc import datasets
from pointloc.camera import PinholeCamera, StereoRig
from pointloc.errors import DatasetError
from pointloc.io import DepthIntrinsics
from pointloc.transforms import Transform


def _published(key: str) -> float:
    """A calibration number as scikit-image's own docstring publishes it."""
    m = re.search(rf"{key}:\s*([\d.]+)\s*(px|mm)", skimage.data.stereo_motorcycle.__doc__)
    assert m, key
    return float(m.group(1))


def test_motorcycle_depth_follows_published_calibration():
    m = datasets.motorcycle()
    f, doffs, base_mm = _published("Focal length"), _published("Principal point dx"), _published("Baseline")
    assert (f, doffs, base_mm) == (994.978, 31.086, 193.001)
    _, _, disp = skimage.data.stereo_motorcycle()
    known = np.isfinite(disp)
    assert 0.85 < known.mean() < 0.99  # unknown pixels are inf
    z = m.depth_m
    np.testing.assert_allclose(z[known], f * base_mm / 1000 / (disp[known] + doffs), rtol=1e-6)
    assert np.all(np.isinf(z[~known]))
    # the scene: a motorcycle 2 to 5 m from the rig
    assert 1.5 < np.median(z[known]) < 4.0
    # 3D points back-project consistently with the left camera
    P = m.points_m()
    v, u = 250, 370
    if np.isfinite(P[v, u, 2]):
        np.testing.assert_allclose(m.camera.project(P[v, u].astype(float)), [u, v], atol=1e-3)


def test_astronaut_is_the_public_domain_portrait():
    img = datasets.astronaut()
    assert img.shape == (512, 512, 3) and img.dtype == np.uint8


def test_registry_lists_every_kind_with_licence():
    kinds = {d.kind for d in datasets.list_datasets()}
    assert kinds == {"studio", "package", "download"}
    for d in datasets.list_datasets():
        assert d.licence and d.description and d.location()
    with pytest.raises(DatasetError, match="unknown dataset 'nope'; known: cube-stereo"):
        datasets.info("nope")
    with pytest.raises(DatasetError, match="package data"):
        datasets.load("motorcycle")


def _rig() -> StereoRig:
    cam = PinholeCamera.from_intrinsics(700, 700, 319.5, 239.5, 64, 48)
    return StereoRig(cam, cam, Transform(np.eye(3), [-0.27, 0, 0]))


def test_stereo_and_depth_samples_round_trip_and_manifest(tmp_path):
    rng = np.random.default_rng(0)
    left = rng.integers(0, 255, (48, 64, 3), dtype=np.uint8)
    right = rng.integers(0, 255, (48, 64, 3), dtype=np.uint8)
    root = tmp_path / "data"
    datasets.write_stereo_sample(root / "pointing-30" / "0000", left, right, _rig(),
                                 {"target_position_m": np.array([0.1, 0.2, 1.5]), "target_id": np.int64(3)})
    depth = rng.uniform(0.5, 5, (48, 64)).astype(np.float32)
    depth[0, 0] = np.nan
    intr = DepthIntrinsics(38.3, 38.3, 31.5, 23.5, 64, 48, 0.001)
    datasets.write_depth_sample(root / "people-d435" / "0000", depth, left, intr, {"people": []})
    datasets.write_manifest(root)
    assert datasets.verify(root=root) == []
    s = datasets.load("pointing-30", root=root)[0]
    np.testing.assert_array_equal(s.left, left)
    assert s.truth == {"target_position_m": [0.1, 0.2, 1.5], "target_id": 3}
    assert s.rig.baseline == pytest.approx(0.27)
    d = datasets.load("people-d435", root=root)[0]
    np.testing.assert_allclose(d.depth[1:], depth[1:], atol=0.0005)
    assert np.isnan(d.depth[0, 0]) and d.intrinsics == intr
    # a changed file is caught by the manifest
    (root / "pointing-30" / "0000" / "truth.json").write_text('{"target_id": 4}')
    assert datasets.verify("pointing-30", root=root) == ["pointing-30/0000/truth.json: SHA-256 does not match the manifest"]
    with pytest.raises(DatasetError, match="does not match its manifest"):
        datasets.load("pointing-30", root=root)
    with pytest.raises(DatasetError, match="not built"):
        datasets.load("cube-stereo", root=root)


def test_bundled_data_matches_manifest():
    if not datasets.read_manifest():
        pytest.skip("data/ has no manifest yet (pointloc data build)")
    assert datasets.verify() == []


def test_cache_dir_follows_environment(monkeypatch, tmp_path):
    monkeypatch.setenv("POINTLOC_DATA_DIR", str(tmp_path))
    assert datasets.cache_dir() == tmp_path
    assert not datasets.info("opencv-stereo-chessboard").available()


def test_download_registry_hashes_match_the_real_copies(shared_data):
    import hashlib

    folder = shared_data / "opencv-stereo-chessboard"
    for name, sha in datasets.OPENCV_STEREO_SHA256.items():
        assert hashlib.sha256((folder / name).read_bytes()).hexdigest() == sha
