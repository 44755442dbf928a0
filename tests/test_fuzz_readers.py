"""Issue 18: a fuzz of the readers. Valid files (depth PNG, PCD ascii/binary/binary_compressed,
PLY ascii/binary, rig and intrinsics JSON, matches files) are truncated, have bytes flipped or
numbers replaced; every outcome must be a clean result or the package's own error -- never
another exception, a hang (each call has a time limit) or a silent wrong count of points.

Hypothesis runs derandomised (a fixed seed), a few dozen examples per reader: the whole file
takes well under a minute.
"""
from __future__ import annotations

import json
import re
import signal
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Callable

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pointloc.errors import PointlocError

REPO = Path(__file__).resolve().parent.parent
FUZZ = settings(max_examples=50, deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
CALL_SECONDS = 10


@contextmanager
def time_limit(seconds: float):
    """Fail (TimeoutError) when the block runs longer than ``seconds`` (a hang)."""
    def boom(*_: Any) -> None:
        raise TimeoutError(f"reader still running after {seconds} s")

    old = signal.signal(signal.SIGALRM, boom)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


# --------------------------------------------------------------------------------------------
# valid files, written once
# --------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def valid(tmp_path_factory) -> dict[str, bytes]:
    import open3d as o3d

    from pointloc.io import DepthIntrinsics, save_intrinsics, write_depth_png

    d = tmp_path_factory.mktemp("valid")
    rng = np.random.default_rng(18)
    files: dict[str, bytes] = {}
    depth = rng.uniform(0.5, 4.0, (24, 32)).astype(np.float32)
    depth[rng.random(depth.shape) < 0.1] = np.nan
    write_depth_png(d / "depth.png", depth)
    pts = rng.uniform(-2, 2, (40, 3))
    pc = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts))
    o3d.io.write_point_cloud(str(d / "a.pcd"), pc, write_ascii=True)
    o3d.io.write_point_cloud(str(d / "b.pcd"), pc, write_ascii=False)
    o3d.io.write_point_cloud(str(d / "c.pcd"), pc, write_ascii=False, compressed=True)
    o3d.io.write_point_cloud(str(d / "a.ply"), pc, write_ascii=True)
    o3d.io.write_point_cloud(str(d / "b.ply"), pc, write_ascii=False)
    save_intrinsics(d / "intrinsics.json", DepthIntrinsics(383.0, 383.0, 16.0, 12.0, 32, 24, 0.001))
    for name in ("depth.png", "a.pcd", "b.pcd", "c.pcd", "a.ply", "b.ply", "intrinsics.json"):
        files[name] = (d / name).read_bytes()
    assert b"binary_compressed" in files["c.pcd"][:400]
    files["rig.json"] = (REPO / "data" / "pointing-30" / "0000" / "rig.json").read_bytes()
    files["matches.txt"] = "".join(f"{a:.3f} {b:.3f} {c:.3f} {e:.3f}\n"
                                   for a, b, c, e in rng.uniform(0, 640, (12, 4))).encode()
    return files


# --------------------------------------------------------------------------------------------
# mutations
# --------------------------------------------------------------------------------------------
_NUMBER = re.compile(rb"-?\d+(\.\d+)?(e-?\d+)?")
_REPLACEMENTS = [b"a", b"", b"nan", b"inf", b"-1", b"0", b"1e308", b"99999999999", b"\xff\xfe", b"[]", b"null",
                 b"1.5.2", b"\"x\""]


@st.composite
def mutation(draw: Any, data: bytes) -> tuple[str, bytes]:
    kind = draw(st.sampled_from(["truncate", "flip", "value"]))
    if kind == "truncate":
        n = draw(st.integers(0, len(data) - 1))
        return kind, data[:n]
    if kind == "flip":
        out = bytearray(data)
        for _ in range(draw(st.integers(1, 8))):
            i = draw(st.integers(0, len(out) - 1))
            out[i] ^= draw(st.integers(1, 255))
        return kind, bytes(out)
    spans = [m.span() for m in _NUMBER.finditer(data)]
    if not spans:
        return kind, data
    a, b = spans[draw(st.integers(0, len(spans) - 1))]
    return kind, data[:a] + draw(st.sampled_from(_REPLACEMENTS)) + data[b:]


def check(read: Callable[[Path], Any], path: Path, blob: bytes) -> Any:
    """Write ``blob`` to ``path`` and read it: a result, or None after a PointlocError."""
    path.write_bytes(blob)
    try:
        with time_limit(CALL_SECONDS):
            return read(path)
    except PointlocError as e:
        assert str(e) and "\n" not in str(e)  # one line
        return None


# --------------------------------------------------------------------------------------------
# the readers
# --------------------------------------------------------------------------------------------
def test_unmutated_files_read(valid, tmp_path):
    from pointloc.camera import load_rig
    from pointloc.fmatrix import load_matches
    from pointloc.io import load_intrinsics, read_depth_png, read_point_cloud

    for name in ("a.pcd", "b.pcd", "c.pcd", "a.ply", "b.ply"):
        assert check(read_point_cloud, tmp_path / name, valid[name]).points.shape == (40, 3)
    assert check(read_depth_png, tmp_path / "depth.png", valid["depth.png"]).shape == (24, 32)
    assert check(load_intrinsics, tmp_path / "i.json", valid["intrinsics.json"]).fx == 383.0
    assert check(load_rig, tmp_path / "rig.json", valid["rig.json"]).baseline > 0.1
    assert check(load_matches, tmp_path / "m.txt", valid["matches.txt"])[0].shape == (12, 2)


@pytest.mark.parametrize("name", ["a.pcd", "b.pcd", "c.pcd", "a.ply", "b.ply"])
def test_fuzz_point_clouds(valid, tmp_path, name):
    from pointloc.io import read_pcd_header, read_ply_header, read_point_cloud

    @FUZZ
    @given(m=mutation(valid[name]))
    def run(m: tuple[str, bytes]) -> None:
        kind, blob = m
        path = tmp_path / name
        pc = check(read_point_cloud, path, blob)
        if pc is None:
            return
        declared = (read_pcd_header(path)["points"] if name.endswith(".pcd")
                    else read_ply_header(path)["vertices"])
        assert pc.points.reshape(-1, 3).shape[0] == declared  # never a silent wrong count
        assert pc.points.dtype == np.float32
        if kind == "truncate" and not name.startswith("a."):
            pytest.fail(f"a truncated binary {name} ({len(blob)} of {len(valid[name])} bytes) was read")

    run()


def test_fuzz_depth_png(valid, tmp_path):
    from pointloc.io import read_depth_png

    @FUZZ
    @given(m=mutation(valid["depth.png"]))
    def run(m: tuple[str, bytes]) -> None:
        d = check(read_depth_png, tmp_path / "depth.png", m[1])
        if d is not None:
            assert d.dtype == np.float32 and d.ndim == 2
            assert np.all(np.isnan(d) | (d > 0))

    run()


def test_fuzz_rig_json(valid, tmp_path):
    from pointloc.camera import load_rig

    @FUZZ
    @given(m=mutation(valid["rig.json"]))
    def run(m: tuple[str, bytes]) -> None:
        rig = check(load_rig, tmp_path / "rig.json", m[1])
        if rig is not None:
            assert np.all(np.isfinite(rig.left.K)) and np.all(np.isfinite(rig.T)) and rig.baseline >= 1e-4
            try:  # a rig that loads can be used: rectified, or refused with the package's error
                with time_limit(CALL_SECONDS):
                    r = rig.rectify()
                assert np.isfinite(r.focal_px) and r.focal_px > 0
            except PointlocError:
                pass

    run()


def test_fuzz_intrinsics_json(valid, tmp_path):
    from pointloc.io import load_intrinsics

    @FUZZ
    @given(m=mutation(valid["intrinsics.json"]))
    def run(m: tuple[str, bytes]) -> None:
        intr = check(load_intrinsics, tmp_path / "intrinsics.json", m[1])
        if intr is not None:
            assert intr.fx > 0 and intr.fy > 0 and intr.depth_scale > 0 and intr.width > 0 and intr.height > 0
            json.dumps(intr.to_dict())

    run()


def test_fuzz_matches_file(valid, tmp_path):
    from pointloc.fmatrix import load_matches

    @FUZZ
    @given(m=mutation(valid["matches.txt"]))
    def run(m: tuple[str, bytes]) -> None:
        kind, blob = m
        res = check(load_matches, tmp_path / "m.txt", blob)
        if res is not None:
            x1, x2 = res
            assert x1.shape == x2.shape and x1.shape[1] == 2 and np.all(np.isfinite(x1)) and np.all(np.isfinite(x2))
            rows = [ln for ln in blob.decode("utf-8").splitlines() if ln.split("#", 1)[0].strip()]
            assert len(x1) == len(rows)  # one match per non-empty line, none dropped or added

    run()
