"""Tests of chapter 6 inputs and outputs: RealSense recordings, readers, the people CLI, Dask."""
from __future__ import annotations

import json

import numpy as np
import pytest

from pointloc.cli import main
from pointloc.errors import DataFileError, InputError
from pointloc.io import DepthIntrinsics, save_intrinsics, write_depth_png
from pointloc.recordings import (
    count_frames,
    iter_frames,
    read_cloud_frame,
    read_depth_frame,
    read_realsense,
    write_realsense_recording,
)

from test_chain_stages import D435, _raycast_boxes

SMALL = DepthIntrinsics(96.0, 96.0, 79.5, 59.5, 160, 120, 0.001)


def _small_frames(n=3):
    rng = np.random.default_rng(0)
    out = []
    for i in range(n):
        d = rng.integers(300, 6000, (120, 160)).astype(np.uint16)
        d[rng.random((120, 160)) < 0.1] = 0
        out.append(d)
    return out


def test_realsense_recording_round_trip_both_readers(tmp_path):
    frames = _small_frames()
    path = write_realsense_recording(tmp_path / "rec.db3", frames, SMALL)
    assert count_frames([path]) == 3
    for backend in ("pyrealsense2", "rosbags"):
        got = list(read_realsense(path, backend=backend))
        assert len(got) == 3
        assert got[0].intrinsics == SMALL
        for f, raw in zip(got, frames):
            assert np.array_equal(np.isnan(f.depth), raw == 0)
            np.testing.assert_allclose(f.depth[raw > 0], raw[raw > 0] * 0.001, rtol=1e-6)
    assert [f.index for f in read_realsense(path, max_frames=2)] == [0, 1]


def test_bad_recordings_are_clear_errors(tmp_path):
    path = write_realsense_recording(tmp_path / "rec.db3", _small_frames(2), SMALL)
    data = path.read_bytes()
    cut = tmp_path / "cut.db3"
    cut.write_bytes(data[: len(data) // 2])
    with pytest.raises(DataFileError, match="cut.db3"):
        list(read_realsense(cut))
    empty = tmp_path / "empty.db3"
    empty.write_bytes(b"")
    with pytest.raises(DataFileError, match="empty"):
        list(read_realsense(empty))
    fake = tmp_path / "fake.bag"
    fake.write_bytes(b"not a bag at all" * 10)
    with pytest.raises(DataFileError, match="ROS 1"):
        list(read_realsense(fake))
    with pytest.raises(InputError, match=".db3"):
        write_realsense_recording(tmp_path / "x.bag", _small_frames(1), SMALL)


def test_depth_png_and_cloud_readers(tmp_path, shared_data):
    depth, _ = _raycast_boxes(D435, (1.3, 10.0), [])
    write_depth_png(tmp_path / "f.png", depth, 0.001)
    with pytest.raises(InputError, match="intrinsics"):
        read_depth_frame(tmp_path / "f.png")
    fr = read_depth_frame(tmp_path / "f.png", (383, 383, 319.5, 239.5), 0.001)
    assert fr.intrinsics.width == 640 and np.nanmax(np.abs(fr.depth - depth)) < 6e-4
    save_intrinsics(tmp_path / "intrinsics.json", D435)
    assert read_depth_frame(tmp_path / "f.png").intrinsics == D435
    cl = read_cloud_frame(shared_data / "depth-no-people" / "office1.pcd")
    assert cl.points.shape == (480, 640, 3) and cl.color.shape == (480, 640, 3)
    (tmp_path / "bad").mkdir()
    trunc = tmp_path / "bad" / "t.pcd"
    trunc.write_bytes((shared_data / "depth-no-people" / "office1.pcd").read_bytes()[:5000])
    with pytest.raises(DataFileError):
        read_cloud_frame(trunc)
    assert len(list(iter_frames([tmp_path]))) == 1  # a folder of frames


def test_recording_through_detector_and_cli(tmp_path, capsys):
    """A recording of a floor with a person-sized box: the CLI reports the floor and no person
    (a box), with a JSON object per frame and per-stage timings."""
    depth, coeffs = _raycast_boxes(D435, (1.3, 10.0), [([-0.8, 2.8, 0.0], [-0.35, 3.1, 1.75])])
    rec = write_realsense_recording(tmp_path / "box.db3", [depth] * 3, D435)
    assert main(["people", str(rec), "--json", "--repeat", "2", "--no-progress", "--out", str(tmp_path / "o")]) == 0
    lines = [json.loads(x) for x in capsys.readouterr().out.splitlines()]
    assert [d["frame"] for d in lines] == [0, 1, 2]
    for d in lines:
        assert d["status"] == "ok" and d["count"] == 0 and d["repeat"] == 2
        np.testing.assert_allclose(d["floor"], coeffs, atol=5e-3)
        assert set(d["timing_ms"]) >= {"convert", "voxel", "cluster", "total"}
    summ = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert summ["frames"] == 3 and summ["people"] == 0
    assert len((tmp_path / "o" / "detections.jsonl").read_text().splitlines()) == 3
    # the report's behaviour (no shape checks) takes the box for people 1.75 m tall
    assert main(["people", str(rec), "--json", "--no-progress", "--classifier", "none"]) == 0
    d = json.loads(capsys.readouterr().out.splitlines()[0])
    assert d["count"] >= 1 and all(p["height_m"] == pytest.approx(1.75, abs=0.03) for p in d["people"])
    assert d["people"][0]["id"] == 1 and len(d["people"][0]["position_m"]) == 3


def test_cli_bad_input_exit_2(tmp_path, capsys, shared_data):
    assert main(["people", str(tmp_path / "missing.png")]) == 2
    assert "missing.png" in capsys.readouterr().err
    depth, _ = _raycast_boxes(D435, (1.3, 10.0), [])
    write_depth_png(tmp_path / "f.png", depth)
    assert main(["people", str(tmp_path / "f.png"), "--intrinsics", "383,383,319.5"]) == 2
    assert "--intrinsics" in capsys.readouterr().err
    assert main(["people", str(tmp_path / "f.png"), "--intrinsics", "383,383,900,239.5", "--no-progress"]) == 2
    assert "principal point" in capsys.readouterr().err
    wall = np.full((480, 640), 3.0, np.float32)
    write_depth_png(tmp_path / "wall.png", wall)
    assert main(["people", str(tmp_path / "wall.png"), "--intrinsics", "383,383,319.5,239.5", "--json",
                 "--no-progress"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["status"] == "no-floor" and d["count"] == 0
    # a known floor skips RANSAC: the wall frame has nothing in the height band but is "ok"
    assert main(["people", str(tmp_path / "wall.png"), "--intrinsics", "383,383,319.5,239.5", "--json",
                 "--floor", "0,-1,0,1.3", "--no-progress"]) == 0
    assert json.loads(capsys.readouterr().out)["status"] == "ok"
    assert main(["people", str(shared_data / "depth-no-people" / "office1.pcd"), "--json", "--no-progress"]) == 0
    assert json.loads(capsys.readouterr().out)["count"] == 0


def test_cli_runs_files_on_a_dask_cluster(tmp_path, capsys):
    """Many files go to Dask: here an existing local cluster given by --scheduler."""
    from dask.distributed import LocalCluster

    depth, coeffs = _raycast_boxes(D435, (1.3, 10.0), [([-0.8, 2.8, 0.0], [-0.35, 3.1, 1.75])])
    paths = []
    for i in range(3):
        write_depth_png(tmp_path / f"f{i}.png", depth)
        paths.append(str(tmp_path / f"f{i}.png"))
    save_intrinsics(tmp_path / "intrinsics.json", D435)
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None) as cluster:
        assert main(["people", *paths, "--json", "--no-progress", "--classifier", "none",
                     "--scheduler", cluster.scheduler_address]) == 0
    lines = [json.loads(x) for x in capsys.readouterr().out.splitlines()]
    assert [d["source"] for d in lines] == paths  # input order is kept
    assert all(d["count"] >= 1 for d in lines) and len({d["count"] for d in lines}) == 1
    with pytest.raises(InputError, match="scheduler"):
        from pointloc.humans.batch import dask_client

        dask_client("tcp://127.0.0.1:1")


def test_live_camera_absent_is_a_device_error(capsys):
    from pointloc.errors import DeviceError
    from pointloc.recordings import live_frames

    with pytest.raises(DeviceError, match="RealSense"):
        next(live_frames())
    assert main(["people", "realsense", "--no-progress"]) == 2
    assert "no RealSense camera" in capsys.readouterr().err


def test_track_across_files_gives_stable_ids(tmp_path, capsys):
    """A person-sized box moving 5 cm a frame across three PNG files keeps its id with --track."""
    save_intrinsics(tmp_path / "intrinsics.json", D435)
    paths = []
    for i in range(3):
        x = -0.8 + 0.05 * i
        depth, _ = _raycast_boxes(D435, (1.3, 10.0), [([x, 2.8, 0.0], [x + 0.2, 3.0, 1.75])])
        write_depth_png(tmp_path / f"f{i}.png", depth)
        paths.append(str(tmp_path / f"f{i}.png"))
    assert main(["people", *paths, "--json", "--no-progress", "--classifier", "none", "--track"]) == 0
    lines = [json.loads(x) for x in capsys.readouterr().out.splitlines()]
    assert [d["count"] for d in lines] == [1, 1, 1]
    assert len({d["people"][0]["id"] for d in lines}) == 1
    xs = [d["people"][0]["position_m"][0] for d in lines]
    np.testing.assert_allclose(np.diff(xs), 0.05, atol=0.02)


def _png16(img, filters):
    """A 16-bit grey PNG of ``img`` with the given row filter per row (written by hand)."""
    import struct
    import zlib

    h, w = img.shape
    rows = img.astype(">u2").view(np.uint8).reshape(h, 2 * w).astype(np.int32)
    out = bytearray()
    prev = np.zeros(2 * w, np.int32)
    for r in range(h):
        x, ft = rows[r], int(filters[r])
        a = np.r_[0, 0, x[:-2]]
        c = np.r_[0, 0, prev[:-2]]
        b = prev
        if ft == 0:
            pred = np.zeros_like(x)
        elif ft == 1:
            pred = a
        elif ft == 2:
            pred = b
        elif ft == 3:
            pred = (a + b) // 2
        else:
            pa, pb, pc = np.abs(b - c), np.abs(a - c), np.abs(a + b - 2 * c)
            pred = np.where((pa <= pb) & (pa <= pc), a, np.where(pb <= pc, b, c))
        out.append(ft)
        out += bytes(((x - pred) & 255).astype(np.uint8))
        prev = x

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    ihdr = struct.pack(">IIBBBBB", w, h, 16, 0, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(bytes(out))) + chunk(b"IEND", b"")


def test_depth_png_reader_decodes_every_row_filter_as_opencv(tmp_path):
    """The depth PNG reader's own decoder (16-bit grey) gives OpenCV's pixels for each of the five
    row filters, and a corrupt chunk is a DataFileError naming the file."""
    import cv2

    from pointloc.errors import DataFileError
    from pointloc.io import read_depth_units

    rng = np.random.default_rng(3)
    img = rng.integers(0, 65536, (37, 29)).astype(np.uint16)
    img[10:20] = 1234  # flat rows too
    f = tmp_path / "depth.png"
    f.write_bytes(_png16(img, np.arange(37) % 5))
    got = read_depth_units(f)
    assert got.dtype == np.uint16 and np.array_equal(got, img)
    assert np.array_equal(got, cv2.imdecode(np.fromfile(f, np.uint8), cv2.IMREAD_UNCHANGED))
    data = bytearray(f.read_bytes())
    data[45] ^= 0xFF  # inside the IDAT chunk: its CRC no longer matches
    f.write_bytes(bytes(data))
    with pytest.raises(DataFileError, match="depth.png"):
        read_depth_units(f)
