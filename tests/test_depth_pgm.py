"""16-bit PGM depth frames (NYU, UC3M, Kinect tools) and PNG depth in any scale (issue 15)."""
from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

from pointloc.cli import main
from pointloc.errors import DataFileError, InputError
from pointloc.io import read_depth_units, read_pgm, write_pgm
from pointloc.recordings import iter_frames, read_depth_frame

REPO_SAMPLE = "data/people-d435/0010"  # people at 2.8 and 6.2 m


def _hand_pgm(w: int, h: int, maxval: int, values: np.ndarray, header_extra: bytes = b"") -> bytes:
    """A P5 file written byte by byte (big-endian samples when maxval > 255), independent of write_pgm."""
    head = b"P5\n" + header_extra + f"{w} {h}\n{maxval}\n".encode()
    if maxval > 255:
        body = b"".join(int(v).to_bytes(2, "big") for v in values.ravel())
    else:
        body = bytes(int(v) for v in values.ravel())
    return head + body


def test_pgm_16bit_big_endian_and_comments(tmp_path):
    vals = np.array([[0, 1, 256], [4095, 65535, 513]], np.uint16)
    f = tmp_path / "d.pgm"
    f.write_bytes(_hand_pgm(3, 2, 65535, vals, b"# a Kinect frame\n# second comment\n"))
    got = read_pgm(f)
    assert got.dtype == np.uint16 and got.shape == (2, 3)
    np.testing.assert_array_equal(got, vals)  # 256 is bytes 01 00: big-endian, not 1
    # a smaller maxval (12-bit Kinect raw) still takes two bytes a sample
    v12 = np.array([[4095, 7]], np.uint16)
    f.write_bytes(_hand_pgm(2, 1, 4095, v12))
    np.testing.assert_array_equal(read_depth_units(f), v12)
    # 8-bit PGM is an image, not depth
    f.write_bytes(_hand_pgm(2, 1, 255, np.array([[3, 200]])))
    assert read_pgm(f).dtype == np.uint8
    with pytest.raises(DataFileError, match="8-bit PGM"):
        read_depth_units(f)
    # write_pgm round trip
    write_pgm(tmp_path / "w.pgm", vals)
    assert (tmp_path / "w.pgm").read_bytes() == _hand_pgm(3, 2, 65535, vals)


@pytest.mark.parametrize(
    "data, match",
    [
        (b"P2\n2 1\n65535\n1 2\n", "binary PGM"),
        (b"GIF89a........", "binary PGM"),
        (b"P5\n2 1\n", "maxval"),
        (b"P5\n2 x\n65535\n", "height"),
        (b"P5\n2 1\n70000\n\x00\x00\x00\x00", "maxval 70000"),
        (b"P5\n0 1\n65535\n", "size 0x1"),
        (b"P5\n4 4\n65535\n\x00\x01\x02", "truncated"),
    ],
)
def test_bad_pgm_is_a_data_file_error(tmp_path, data, match):
    f = tmp_path / "bad.pgm"
    f.write_bytes(data)
    with pytest.raises(DataFileError, match=match) as e:
        read_pgm(f)
    assert "bad.pgm" in str(e.value)


def test_write_pgm_refuses_bad_arrays(tmp_path):
    with pytest.raises(InputError):
        write_pgm(tmp_path / "x.pgm", np.zeros((2, 2, 3), np.uint16))
    with pytest.raises(InputError):
        write_pgm(tmp_path / "x.pgm", np.full((2, 2), 9, np.uint16), maxval=8)


def test_pgm_frame_equals_png_frame_through_the_cli(tmp_path, repo_root, capsys):
    """The bundled studio frame as a 16-bit PGM in 1/5000 m units (TUM/NYU style) gives the same
    depth and the same detections as the PNG in millimetres."""
    src = repo_root / REPO_SAMPLE
    png = read_depth_frame(src / "depth.png")
    units = np.where(np.isfinite(png.depth), np.round(png.depth * 5000), 0).astype(np.uint16)
    write_pgm(tmp_path / "frame.pgm", units)
    i = png.intrinsics
    intr = f"{i.fx},{i.fy},{i.cx},{i.cy}"
    fr = read_depth_frame(tmp_path / "frame.pgm", (i.fx, i.fy, i.cx, i.cy), 0.0002)
    assert np.array_equal(np.isnan(fr.depth), np.isnan(png.depth))
    assert np.nanmax(np.abs(fr.depth - png.depth)) < 1e-4 + 1e-6
    assert len(list(iter_frames([tmp_path], (i.fx, i.fy, i.cx, i.cy), 0.0002))) == 1  # a folder of PGM frames
    shutil.copy(src / "depth.png", tmp_path / "mm.png")
    outs = []
    for args in (["frame.pgm", "--depth-scale", "0.0002"], ["mm.png", "--depth-scale", "0.001"]):
        assert main(["people", str(tmp_path / args[0]), *args[1:], "--intrinsics", intr, "--json", "--no-progress"]) == 0
        outs.append(json.loads(capsys.readouterr().out.splitlines()[0]))
    truth = json.loads((src / "truth.json").read_text())
    # the near person (2.8 m) is found in both; the other stands 6.2 m away, beyond the cut-off
    assert outs[0]["count"] == outs[1]["count"] == 1
    near = np.asarray(truth["people"][0]["floor_position_m"])
    assert np.linalg.norm(np.asarray(outs[0]["people"][0]["floor_position_m"]) - near) < 0.4
    for a, b in zip(outs[0]["people"], outs[1]["people"]):
        np.testing.assert_allclose(a["floor_position_m"], b["floor_position_m"], atol=0.02)


def test_cli_bad_pgm_exits_2(tmp_path, capsys):
    f = tmp_path / "broken.pgm"
    f.write_bytes(b"P5\n640 480\n65535\n" + b"\x00" * 100)
    assert main(["people", str(f), "--intrinsics", "525,525,319.5,239.5", "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "broken.pgm" in err and "truncated" in err and "Traceback" not in err


def test_png_in_another_depth_scale_real_tum_frame(shared_data, capsys):
    """The TUM RGB-D frame stores depth in 1/5000 m: with --depth-scale 0.0002 its office lies
    1.5 to 8.5 m away (millimetres would put it within 1.7 m), and the chain reports nobody."""
    f = shared_data / "depth-no-people" / "TUM_depth.png"
    fr = read_depth_frame(f, (525.0, 525.0, 319.5, 239.5), 0.0002)
    z = fr.depth[np.isfinite(fr.depth)]
    assert 1.0 < np.percentile(z, 1) and np.percentile(z, 99) < 9.0 and 1.5 < np.median(z) < 5.0
    assert main(["people", str(f), "--intrinsics", "525,525,319.5,239.5", "--depth-scale", "0.0002", "--json",
                 "--no-progress"]) == 0
    d = json.loads(capsys.readouterr().out.splitlines()[0])
    assert d["status"] == "ok" and d["count"] == 0
