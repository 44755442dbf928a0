"""Readers and writers: images, depth PNGs, intrinsics and point clouds (real PCDs too)."""
import numpy as np
import pytest

from pointloc.errors import DataFileError, InputError
from pointloc.io import (
    DepthIntrinsics, load_intrinsics, read_depth_png, read_image, read_point_cloud,
    save_intrinsics, write_depth_png, write_image,
)


def test_image_round_trip_keeps_rgb_order(tmp_path):
    img = np.zeros((4, 5, 3), np.uint8)
    img[..., 0] = 200  # red
    write_image(tmp_path / "a.png", img)
    back = read_image(tmp_path / "a.png")
    assert back.shape == (4, 5, 3) and back[0, 0, 0] == 200 and back[0, 0, 2] == 0
    assert read_image(tmp_path / "a.png", "gray").shape == (4, 5)


def test_unreadable_images_name_the_file(tmp_path):
    (tmp_path / "x.png").write_bytes(b"\x89PNG not really")
    with pytest.raises(DataFileError, match="x.png: not a readable image"):
        read_image(tmp_path / "x.png")
    with pytest.raises(DataFileError, match="nope.png: no such file"):
        read_image(tmp_path / "nope.png")


def test_depth_png_round_trip_in_millimetres(tmp_path):
    d = np.array([[0.5, 1.2345, np.nan], [6.0, 0.0, 65.0]], np.float32)
    write_depth_png(tmp_path / "d.png", d, 0.001)
    raw = read_image(tmp_path / "d.png", "unchanged")
    assert raw.dtype == np.uint16 and raw[0, 1] in (1234, 1235)
    back = read_depth_png(tmp_path / "d.png", 0.001)
    np.testing.assert_allclose(back[0, :2], [0.5, 1.2345], atol=0.0006)
    assert np.isnan(back[0, 2]) and np.isnan(back[1, 1])
    assert back[1, 2] == pytest.approx(65.0)
    write_image(tmp_path / "rgb.png", np.zeros((2, 2, 3), np.uint8))
    with pytest.raises(DataFileError, match="16-bit"):
        read_depth_png(tmp_path / "rgb.png")


def test_intrinsics_json(tmp_path):
    intr = DepthIntrinsics(383.1, 383.1, 319.2, 241.7, 640, 480, 0.001)
    save_intrinsics(tmp_path / "intrinsics.json", intr)
    assert load_intrinsics(tmp_path / "intrinsics.json") == intr
    assert intr.to_camera().project([0, 0, 1.0]) == pytest.approx([319.2, 241.7])
    with pytest.raises(InputError, match="fx"):
        DepthIntrinsics(0, 383, 320, 240)
    (tmp_path / "bad.json").write_text('{"fx": 1}')
    with pytest.raises(DataFileError, match="bad.json: intrinsics lack key"):
        load_intrinsics(tmp_path / "bad.json")


def test_real_organised_pcd_keeps_640x480(shared_data):
    pc = read_point_cloud(shared_data / "depth-no-people" / "office1.pcd")
    assert pc.organized and pc.points.shape == (480, 640, 3)
    assert pc.colors is not None and pc.colors.shape == (480, 640, 3)
    valid = pc.valid_points()
    assert 200_000 < len(valid) < 307_200  # a Kinect frame has holes
    assert np.nanmedian(pc.points[..., 2]) > 0.5  # metres in front of the sensor
    pc2 = read_point_cloud(shared_data / "depth-no-people" / "laptop_on_carpet.pcd")
    assert pc2.points.shape == (480, 640, 3)


@pytest.mark.parametrize("keep", [0.5, 0.05, 0.001])
def test_truncated_pcd_is_a_clear_error(shared_data, tmp_path, keep):
    data = (shared_data / "depth-no-people" / "office1.pcd").read_bytes()
    cut = tmp_path / "office1-cut.pcd"
    cut.write_bytes(data[: int(len(data) * keep)])
    with pytest.raises(DataFileError, match="office1-cut.pcd: .*(truncated|header)"):
        read_point_cloud(cut)


def test_ascii_pcd_and_ply_unorganised(tmp_path):
    import open3d as o3d

    pts = np.random.default_rng(0).uniform(-1, 1, (50, 3))
    pc = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts))
    o3d.io.write_point_cloud(str(tmp_path / "c.ply"), pc)
    o3d.io.write_point_cloud(str(tmp_path / "c.pcd"), pc, write_ascii=True)
    for name in ("c.ply", "c.pcd"):
        got = read_point_cloud(tmp_path / name)
        assert not got.organized and got.points.shape == (50, 3)
        np.testing.assert_allclose(got.points, pts, atol=1e-6)
    (tmp_path / "x.xyz").write_text("1 2 3\n")
    with pytest.raises(DataFileError, match="unsupported point cloud extension"):
        read_point_cloud(tmp_path / "x.xyz")
