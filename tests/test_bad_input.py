"""Issue 18: every bad input and fault gets one clear line (exit 2, or 130 for Ctrl-C), no
traceback, no hang, nothing half-written. Each test reproduces one case of the issue through
the command line (a subprocess, as a user runs it) or the Python API."""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pointloc.camera import StereoRig, load_rig
from pointloc.errors import DataFileError, InputError

REPO = Path(__file__).resolve().parent.parent
SAMPLE = REPO / "data" / "pointing-30" / "0000"


def cli(*args: str, cwd: Path | None = None, timeout: float = 300, read_only: bool = False,
        env: dict[str, str] | None = None) -> subprocess.CompletedProcess:
    """Run ``pointloc ARGS`` in a fresh interpreter, as a user would.

    ``read_only``: run without the root capability of writing into read-only folders (so a
    ``chmod 555`` folder is read-only for the command even when the tests run as root).
    """
    cmd = [sys.executable, "-m", "pointloc", *args]
    if read_only and os.geteuid() == 0:
        if shutil.which("setpriv") is None:
            pytest.skip("running as root without setpriv: a read-only folder cannot be made")
        cmd = ["setpriv", "--bounding-set=-dac_override,-dac_read_search,-fowner", *cmd]
    full_env = {**os.environ, "PYTHONPATH": str(REPO), "PYTHONWARNINGS": "ignore", **(env or {})}
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, cwd=cwd or REPO, env=full_env)


def one_line_error(r: subprocess.CompletedProcess, *names: str, code: int = 2) -> str:
    """Assert exit ``code``, no traceback, one ``pointloc ...: error:`` line naming ``names``."""
    assert r.returncode == code, (r.returncode, r.stdout[-2000:], r.stderr[-2000:])
    assert "Traceback" not in r.stderr and "Traceback" not in r.stdout, r.stderr[-3000:]
    lines = [ln for ln in r.stderr.splitlines() if "error:" in ln]
    assert len(lines) == 1, r.stderr[-3000:]
    for n in names:
        assert n in lines[0], (n, lines[0])
    return lines[0]


def _rig_dict() -> dict:
    return json.loads((SAMPLE / "rig.json").read_text())


# --------------------------------------------------------------------------------------------
# rigs with a bad T
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("T", ["abc", [0, 0, 0]])
@pytest.mark.parametrize("command", ["locate", "run"])
def test_rig_with_bad_T_is_one_line(tmp_path, command, T):
    d = _rig_dict()
    d["T"] = T
    rig = tmp_path / "rig.json"
    rig.write_text(json.dumps(d))
    r = cli(command, "--left", str(SAMPLE / "left.jpg"), "--right", str(SAMPLE / "right.jpg"), "--rig", str(rig))
    line = one_line_error(r, str(rig))
    assert "T" in line


def test_rig_from_dict_with_zero_T_refused_before_rectify():
    d = _rig_dict()
    d["T"] = [0, 0, 0]
    with pytest.raises(InputError, match="baseline"):
        StereoRig.from_dict(d).rectify()
    rig = load_rig(SAMPLE / "rig.json")
    zero = StereoRig(rig.left, rig.right)  # identity left2right: both cameras at one place
    with pytest.raises(InputError, match="baseline"):
        zero.rectify()


def test_rig_triangulate_nan_pixels_is_input_error():
    rig = load_rig(SAMPLE / "rig.json")
    with pytest.raises(InputError, match="finite"):
        rig.triangulate([[np.nan, 10.0]], [[5.0, 10.0]])


def test_depth_triangulate_needs_a_rig():
    from pointloc import depth

    with pytest.raises(InputError, match="StereoRig"):
        depth.triangulate(None, [[1.0, 2.0]], [[0.0, 2.0]])


# --------------------------------------------------------------------------------------------
# API: arrays of the wrong kind
# --------------------------------------------------------------------------------------------
def test_eight_point_on_strings_and_complex():
    from pointloc.fmatrix import eight_point

    rng = np.random.default_rng(0)
    x = rng.uniform(0, 640, (10, 2))
    with pytest.raises(InputError, match="numbers"):
        eight_point(x.astype(str).tolist() + [["a", "b"]], np.vstack([x, [[1, 2]]]))
    with pytest.raises(InputError, match="complex"):
        eight_point(x + 1j, x)


def test_euclidean_clusters_with_nan_points():
    from pointloc.humans.stages import euclidean_clusters

    pts = np.zeros((200, 3))
    pts[5] = np.nan
    with pytest.raises(InputError, match="NaN"):
        euclidean_clusters(pts)


@pytest.mark.parametrize("F", [np.zeros((3, 3)), np.full((3, 3), np.nan)])
def test_epipolar_functions_refuse_zero_or_nan_F(F):
    from pointloc import depth, fmatrix

    x = np.array([[10.0, 20.0], [30.0, 40.0]])
    with pytest.raises(InputError, match="F"):
        fmatrix.epipolar_distances(F, x, x)
    with pytest.raises(InputError, match="F"):
        fmatrix.epipoles(F)
    with pytest.raises(InputError, match="F"):
        fmatrix.sampson_distance(F, x, x)
    img = np.zeros((60, 80), np.uint8)
    with pytest.raises(InputError, match="F"):
        depth.match_along_epipolar(img, img, x, F=F)


# --------------------------------------------------------------------------------------------
# writers
# --------------------------------------------------------------------------------------------
def test_write_image_unknown_extension(tmp_path):
    from pointloc.io import write_image

    with pytest.raises(InputError, match="extension"):
        write_image(tmp_path / "x.xyz", np.zeros((4, 4, 3), np.uint8))
    assert not list(tmp_path.iterdir())


def test_write_image_float_image_refused(tmp_path):
    from pointloc.io import write_image

    with pytest.raises(InputError, match="uint8"):
        write_image(tmp_path / "half.png", np.full((4, 4), 0.5))
    assert not list(tmp_path.iterdir())


def test_write_depth_png_scale_zero_and_clipping(tmp_path):
    from pointloc.io import read_depth_png, write_depth_png

    d = np.full((4, 4), 2.0, np.float32)
    with pytest.raises(InputError, match="depth_scale"):
        write_depth_png(tmp_path / "d.png", d, depth_scale=0)
    d[0, 0] = 100.0
    with pytest.raises(InputError, match="65.535"):
        write_depth_png(tmp_path / "d.png", d, depth_scale=0.001)
    assert not list(tmp_path.iterdir())
    write_depth_png(tmp_path / "d.png", d, depth_scale=0.002)  # 100 m fits at 2 mm units
    back = read_depth_png(tmp_path / "d.png", 0.002)
    assert abs(back[0, 0] - 100.0) < 1e-3 and abs(back[1, 1] - 2.0) < 1e-3


# --------------------------------------------------------------------------------------------
# point cloud readers
# --------------------------------------------------------------------------------------------
_PCD_HEAD = "VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH {n}\nHEIGHT 1\nPOINTS {n}\nDATA ascii\n"


def test_ascii_pcd_with_non_numeric_value(tmp_path):
    from pointloc.io import read_point_cloud

    p = tmp_path / "alpha.pcd"
    p.write_text(_PCD_HEAD.format(n=2) + "0 a 2\n1 2 3\n")
    with pytest.raises(DataFileError, match="row 1: not a number"):
        read_point_cloud(p)


def test_ply_with_fewer_vertices_than_its_header(tmp_path):
    from pointloc.io import read_point_cloud

    head = "ply\nformat ascii 1.0\nelement vertex {n}\nproperty float x\nproperty float y\nproperty float z\nend_header\n"
    p = tmp_path / "short.ply"
    p.write_text(head.format(n=100) + "1 2 3\n")
    with pytest.raises(DataFileError, match="header says 100"):
        read_point_cloud(p)
    b = tmp_path / "short_bin.ply"
    b.write_bytes(head.replace("ascii", "binary_little_endian").format(n=100).encode()
                  + np.ones((1, 3), "<f4").tobytes())
    with pytest.raises(DataFileError, match="truncated PLY"):
        read_point_cloud(b)
    ok = tmp_path / "ok.ply"
    ok.write_text(head.format(n=2) + "1 2 3\n4 5 6\n")
    assert read_point_cloud(ok).points.tolist() == [[1, 2, 3], [4, 5, 6]]


def test_people_json_stdout_is_only_json_for_a_bad_cloud(tmp_path):
    p = tmp_path / "empty.pcd"
    p.write_text(_PCD_HEAD.format(n=0))
    r = cli("people", str(p), "--json", "--no-progress")
    assert r.returncode == 2
    for line in r.stdout.splitlines():
        json.loads(line)  # nothing but JSON on stdout (no "[Open3D WARNING]")
    assert "Open3D" not in r.stdout
    assert str(p) in r.stderr and "Traceback" not in r.stderr


def run_main(capsys, *args: str) -> tuple[int, str, str]:
    """``pointloc ARGS`` in this process (numba kernels stay compiled): code, stdout, stderr."""
    from pointloc.cli import main

    code = main(list(args))
    out, err = capsys.readouterr()
    assert "Traceback" not in err
    return code, out, err


PEOPLE = REPO / "data" / "people-d435"


# --------------------------------------------------------------------------------------------
# drive
# --------------------------------------------------------------------------------------------
def test_drive_obstacles_random_bytes(tmp_path):
    f = tmp_path / "obstacles.txt"
    f.write_bytes(np.random.default_rng(3).integers(0, 256, 300, dtype=np.uint8).tobytes())
    one_line_error(cli("drive", "--target", "0,2", "--obstacles", str(f)), str(f))


@pytest.mark.parametrize("target", ["1e9,1e9", "0,1e9", "0,1000", "10.5,0"])
def test_drive_target_beyond_the_workspace(capsys, target):
    code, out, err = run_main(capsys, "drive", "--target", target)
    assert code == 2 and out == ""
    assert "workspace reaches 10 m" in err and len(err.strip().splitlines()) == 1
    code, _, err = run_main(capsys, "drive", "--target", target, "--straight")
    assert code == 2 and "workspace" in err


def test_drive_within_the_workspace_still_arrives(capsys):
    code, out, _ = run_main(capsys, "drive", "--target", "0,9.5", "--json")
    assert code == 0
    assert json.loads(out)["arrival_error_m"] < 0.5


def test_sim_robot_refuses_a_runaway_motion():
    from pointloc.robot import SimRobot

    with pytest.raises(InputError, match="motor degrees"):
        SimRobot(seed=0).move_wheels(10**12, 10**12, 75)


# --------------------------------------------------------------------------------------------
# people
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("args, name", [
    (["--workers", "-2"], "--workers"),
    (["--workers", "0"], "--workers"),
    (["--scheduler", "notanaddress"], "notanaddress"),
    (["--floor", "0,1,0,5"], "--floor"),
    (["--floor", "1,0,0,1.4"], "--floor"),
    (["--intrinsics", ""], "--intrinsics"),
])
def test_people_bad_options(capsys, args, name):
    code, out, err = run_main(capsys, "people", str(PEOPLE / "0000"), str(PEOPLE / "0001"), "--no-progress", *args)
    assert code == 2 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and name in lines[0], err


def test_people_track_goes_on_after_a_bad_frame(tmp_path, capsys):
    shutil.copy(PEOPLE / "0000" / "intrinsics.json", tmp_path)
    shutil.copy(PEOPLE / "0000" / "depth.png", tmp_path / "a.png")
    (tmp_path / "b.png").write_text("not a png")
    shutil.copy(PEOPLE / "0001" / "depth.png", tmp_path / "c.png")
    code, out, err = run_main(capsys, "people", *(str(tmp_path / n) for n in ("a.png", "b.png", "c.png")),
                              "--track", "--json", "--no-progress", "--classifier", "none")
    recs = [json.loads(ln) for ln in out.splitlines()]
    assert code == 2
    assert [Path(r["source"]).name for r in recs] == ["a.png", "b.png", "c.png"]
    assert [r["status"] for r in recs] == ["ok", "error", "ok"]
    assert "b.png" in recs[1]["message"] and "b.png" in err


def test_people_out_that_is_a_file(tmp_path, capsys):
    f = tmp_path / "taken"
    f.write_text("x")
    code, out, err = run_main(capsys, "people", str(PEOPLE / "0000"), "--out", str(f), "--no-progress")
    assert code == 2 and out == "" and "--out must be a folder" in err and str(f) in err
    assert f.read_text() == "x"


def test_people_read_only_out_checked_before_the_work(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        r = cli("people", str(PEOPLE / "0000"), "--out", str(ro / "res"), "--no-progress", read_only=True)
    finally:
        ro.chmod(0o755)
    one_line_error(r, str(ro))
    assert r.stdout == ""  # refused before any frame was processed
    assert not (ro / "res").exists()


def test_people_ctrl_c_saves_the_frames_done(tmp_path):
    import signal

    inputs = [str(d) for d in sorted(PEOPLE.iterdir()) if d.is_dir()] * 4
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    p = subprocess.Popen([sys.executable, "-m", "pointloc", "people", *inputs, "--out", str(tmp_path / "res"),
                          "--no-progress", "--classifier", "none"], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True, start_new_session=True, env=env)
    try:
        for _ in range(3):  # a few frames are done
            assert p.stdout.readline()
        os.killpg(p.pid, signal.SIGINT)
        out, err = p.communicate(timeout=300)  # closing the cluster is bounded (10 s) but the machine may be busy
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == 130
    assert "Traceback" not in err
    assert err.strip().splitlines()[-1] == "pointloc people: interrupted"
    assert len([ln for ln in err.splitlines() if ln.strip()]) == 1, err[-3000:]
    saved = (tmp_path / "res" / "detections.jsonl").read_text().splitlines()
    assert 3 <= len(saved) < len(inputs)
    summary = json.loads((tmp_path / "res" / "summary.json").read_text())
    assert summary["interrupted"] is True and summary["frames"] == len(saved)


# --------------------------------------------------------------------------------------------
# floors above the camera
# --------------------------------------------------------------------------------------------
def test_run_floor_above_the_camera(capsys):
    code, out, err = run_main(capsys, "run", "--left", str(SAMPLE / "left.jpg"), "--right", str(SAMPLE / "right.jpg"),
                              "--rig", str(SAMPLE / "rig.json"), "--floor", "0,1,0,1.45")
    assert code == 2 and out == "" and "--floor" in err and "above the camera" in err


# --------------------------------------------------------------------------------------------
# outputs: read-only folders, a file where a folder is wanted and the reverse (checked first)
# --------------------------------------------------------------------------------------------
CHESS = REPO / "data" / "chessboard-stereo"
CUBE = REPO / "data" / "cube-stereo" / "0000"


def _commands(out: str) -> dict[str, list[str]]:
    return {
        "disparity": ["disparity", str(SAMPLE / "left.jpg"), str(SAMPLE / "right.jpg"), "--max-disparity", "64",
                      "--out", out + ".npy" if not out.endswith("/") else out],
        "calibrate chessboard": ["calibrate", "chessboard", "--left", str(CHESS / "*" / "left.jpg"),
                                 "--right", str(CHESS / "*" / "right.jpg"), "--out", out],
        "calibrate cube": ["calibrate", "cube", "--left", str(CUBE / "left.jpg"), "--right", str(CUBE / "right.jpg"),
                           "--out", out],
        "demo": ["demo", "--out", out],
        "data build": ["data", "build", "cube", "--out", out],
    }


@pytest.mark.parametrize("command", ["disparity", "calibrate chessboard", "calibrate cube", "demo", "data build"])
def test_read_only_output_folder_fails_first(tmp_path, command):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        r = cli(*_commands(str(ro / "result"))[command], read_only=True, timeout=120)
    finally:
        ro.chmod(0o755)
    one_line_error(r, str(ro))
    assert list(ro.iterdir()) == []


@pytest.mark.parametrize("command", ["calibrate chessboard", "calibrate cube", "disparity"])
def test_file_output_given_a_folder(tmp_path, command):
    folder = tmp_path / "res.npy"  # a folder, even with a file's extension
    folder.mkdir()
    r = cli(*_commands(str(folder))[command][:-1], str(folder), timeout=120)
    one_line_error(r, str(folder), "folder")
    r = cli(*_commands(str(tmp_path))[command][:-1], str(tmp_path / "new") + "/", timeout=120)
    one_line_error(r, str(tmp_path / "new"))
    assert [p.name for p in tmp_path.iterdir()] == ["res.npy"] and not list(folder.iterdir())


@pytest.mark.parametrize("command", ["demo", "data build"])
def test_folder_output_given_a_file(tmp_path, command):
    f = tmp_path / "taken.txt"
    f.write_text("mine")
    r = cli(*_commands(str(f))[command], timeout=120)
    one_line_error(r, str(f), "must be a folder")
    assert f.read_text() == "mine" and sorted(p.name for p in tmp_path.iterdir()) == ["taken.txt"]


def test_demo_bad_trial_writes_nothing(tmp_path, capsys):
    out = tmp_path / "demo"
    code, stdout, err = run_main(capsys, "demo", "--out", str(out), "--trial", "999")
    assert code == 2 and "--trial" in err and "0..29" in err
    assert not out.exists()
    code, _, err = run_main(capsys, "demo", "--out", str(out), "--people-frame", "-1")
    assert code == 2 and "--people-frame" in err and not out.exists()


# --------------------------------------------------------------------------------------------
# images: too big, grey or 16-bit where colour is needed
# --------------------------------------------------------------------------------------------
def test_huge_image_refused_with_the_limit(tmp_path, capsys):
    import cv2

    from pointloc.io import MAX_IMAGE_PIXELS, read_image

    big = tmp_path / "big.png"
    cv2.imwrite(str(big), np.zeros((6000, 8000), np.uint8))
    with pytest.raises(DataFileError, match=r"8000x6000 \(48.0 Mpx\).*16.8 Mpx"):
        read_image(big)
    assert MAX_IMAGE_PIXELS == 4096 * 4096
    ok = tmp_path / "ok.png"
    cv2.imwrite(str(ok), np.zeros((3000, 4000), np.uint8))  # a 12 Mpx photo passes
    assert read_image(ok, "gray").shape == (3000, 4000)
    code, out, err = run_main(capsys, "calibrate", "cube", "--left", str(big), "--right", str(big),
                              "--out", str(tmp_path / "rig.json"))
    assert code == 2 and str(big) in err and "downscale" in err
    depth = tmp_path / "depth.png"
    cv2.imwrite(str(depth), np.full((6000, 8000), 1500, np.uint16))
    code, out, err = run_main(capsys, "people", str(depth), "--intrinsics", "383,383,3999.5,2999.5", "--json",
                              "--no-progress")
    assert code == 2 and "downscale" in err and str(depth) in err
    assert json.loads(out)["status"] == "error"


@pytest.mark.parametrize("kind", ["grey", "grey16", "grey-as-rgb"])
@pytest.mark.parametrize("command", ["locate", "run"])
def test_locate_needs_colour_images(tmp_path, capsys, kind, command):
    import cv2

    rgb = cv2.imread(str(SAMPLE / "left.jpg"))
    g = cv2.cvtColor(rgb, cv2.COLOR_BGR2GRAY)
    img = {"grey": g, "grey16": g.astype(np.uint16) * 257, "grey-as-rgb": cv2.merge([g, g, g])}[kind]
    left = tmp_path / "left.png"
    cv2.imwrite(str(left), img)
    code, out, err = run_main(capsys, command, "--left", str(left), "--right", str(SAMPLE / "right.jpg"),
                              "--rig", str(SAMPLE / "rig.json"))
    assert code == 2 and out == ""
    assert str(left) in err and "--left" in err and "colour" in err
    if kind == "grey16":
        assert "16-bit" in err


def test_locate_depth_range_must_be_ordered():
    from pointloc.datasets import read_stereo_sample
    from pointloc.pipeline import locate

    s = read_stereo_sample(SAMPLE)
    with pytest.raises(InputError, match="min_depth_m < max_depth_m"):
        locate(s.left, s.right, s.rig, min_depth_m=5, max_depth_m=1)


# --------------------------------------------------------------------------------------------
# data: fetch offline, build (progress, foreign folders, Ctrl-C, two at once), verify DIR
# --------------------------------------------------------------------------------------------
def test_data_fetch_offline_is_one_line(tmp_path):
    # a proxy on a closed local port: the download fails at once, nothing is ever fetched
    env = {"POINTLOC_DATA_DIR": str(tmp_path), "HTTPS_PROXY": "http://127.0.0.1:9", "HTTP_PROXY": "http://127.0.0.1:9",
           "https_proxy": "http://127.0.0.1:9", "http_proxy": "http://127.0.0.1:9", "NO_PROXY": "", "no_proxy": ""}
    r = cli("data", "fetch", "opencv-stereo-chessboard", env=env, timeout=120)
    one_line_error(r, "opencv-stereo-chessboard", "internet")
    assert len(r.stderr.strip().splitlines()) == 1


def test_data_build_family_progress_and_foreign_folder(tmp_path):
    foreign = tmp_path / "mine"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("keep me")
    r = cli("data", "build", "cube", "--out", str(foreign))
    one_line_error(r, str(foreign), "--force")
    assert sorted(p.name for p in foreign.iterdir()) == ["notes.txt"]
    r = cli("data", "build", "cube", "--out", str(foreign), "--force")
    assert r.returncode == 0, r.stderr
    assert "cube: 100%" in r.stderr and "1/1" in r.stderr  # tqdm on stderr
    assert (foreign / "notes.txt").read_text() == "keep me"
    manifest = (foreign / "MANIFEST.sha256").read_text()
    assert "0000/truth.json" in manifest and "notes.txt" not in manifest
    # a pointloc build folder may be built into again without --force
    r = cli("data", "build", "cube", "--out", str(foreign), "--no-progress")
    assert r.returncode == 0 and "%" not in r.stderr


def _start_build(out: Path, count: int) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    return subprocess.Popen([sys.executable, "-m", "pointloc", "data", "build", "cube", "--count", str(count),
                             "--out", str(out), "--no-progress"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True, env=env)


def _wait_for(cond, p: subprocess.Popen, seconds: float = 240) -> None:
    import time

    t0 = time.monotonic()
    while not cond():
        assert p.poll() is None, p.communicate()
        assert time.monotonic() - t0 < seconds
        time.sleep(0.05)


def test_data_build_ctrl_c_leaves_only_complete_samples(tmp_path):
    import signal

    out = tmp_path / "build"
    p = _start_build(out, 5)
    try:
        _wait_for(lambda: (out / "0000").is_dir(), p)
        os.killpg(p.pid, signal.SIGINT)
        _, err = p.communicate(timeout=120)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == 130 and "Traceback" not in err
    assert err.strip().splitlines() == ["pointloc data: interrupted"]
    names = sorted(q.name for q in out.iterdir() if q.name not in (".pointloc.lock", "MANIFEST.sha256"))
    assert names and all(n.isdigit() for n in names) and len(names) < 5  # no temporary half sample
    for n in names:
        assert sorted(f.name for f in (out / n).iterdir()) == ["left.png", "rig.json", "right.png", "truth.json"]
    # the next build cleans up and completes; verify checks every sample and hash
    r = cli("data", "build", "cube", "--count", "2", "--out", str(out), "--no-progress")
    assert r.returncode == 0, r.stderr
    r = cli("data", "verify", str(out))
    assert r.returncode == 0 and "complete" in r.stdout, r.stderr


def test_two_data_builds_on_one_folder(tmp_path):
    out = tmp_path / "build"
    p = _start_build(out, 4)
    try:
        _wait_for(lambda: (out / ".pointloc.lock").exists(), p)
        r = cli("data", "build", "cube", "--seed", "7", "--out", str(out), "--no-progress")
        assert p.poll() is None  # the second build came while the first held the folder (4 renders)
        p.communicate(timeout=240)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == 0
    one_line_error(r, str(out), "another pointloc process")
    truths = [json.loads((out / f"{i:04d}" / "truth.json").read_text()) for i in range(4)]
    assert [t["studio"]["seed"] for t in truths] == [0, 1, 2, 3]  # nothing of seed 7 mixed in
    assert cli("data", "verify", str(out)).returncode == 0


def test_data_verify_dir_finds_missing_changed_and_unfinished(tmp_path):
    from pointloc.studio.build import build_family

    out = tmp_path / "b"
    build_family("pointing", 3, 2, out, image_format="jpg", image_size=(160, 120))
    r = cli("data", "verify", str(out))
    assert r.returncode == 0 and "2 sample folder(s) complete" in r.stdout
    (out / "0001" / "right.jpg").unlink()
    t = out / "0000" / "truth.json"
    t.write_text(t.read_text().replace("\n", " \n", 1))
    (out / ".0002.tmp123").mkdir()
    r = cli("data", "verify", str(out))
    assert r.returncode == 1
    assert str(out / "0001" / "right") in r.stderr and "missing" in r.stderr
    assert "0000/truth.json: SHA-256 does not match" in r.stderr
    assert ".0002.tmp123: unfinished" in r.stderr


def test_compare_file_tolerances(tmp_path):
    import cv2

    from pointloc.datasets import compare_file

    rng = np.random.default_rng(1)
    img = rng.integers(0, 256, (120, 160, 3), dtype=np.uint8)
    a, b, c = tmp_path / "a.png", tmp_path / "b.png", tmp_path / "c.png"
    cv2.imwrite(str(a), img)
    near = img.astype(int) + rng.integers(-2, 3, img.shape)  # every pixel within 2 levels
    near[0, :10] += 50  # and 10 of 19200 pixels (0.05 %) further off
    cv2.imwrite(str(b), np.clip(near, 0, 255).astype(np.uint8))
    far = img.astype(int)
    far[:2] += 10  # 320 pixels (1.7 %) off by 10
    cv2.imwrite(str(c), np.clip(far, 0, 255).astype(np.uint8))
    assert compare_file(b, a) is None
    assert "differ by more than 2 levels" in compare_file(c, a)
    truth = {"target_m": [0.123456789, 1.5], "people": [{"visible_pixels": 10445, "name": "p1"}]}

    def js(d: dict, name: str) -> Path:
        p = tmp_path / name
        p.write_text(json.dumps(d))
        return p

    ref = js(truth, "ref.json")
    assert compare_file(js({**truth, "target_m": [0.123456789 * (1 + 1e-9), 1.5]}, "n1.json"), ref) is None
    assert "1e-06 relative" in compare_file(js({**truth, "target_m": [0.1235, 1.5]}, "n2.json"), ref)
    assert compare_file(js({**truth, "people": [{"visible_pixels": 10500, "name": "p1"}]}, "c1.json"), ref) is None
    bad = compare_file(js({**truth, "people": [{"visible_pixels": 11616, "name": "p1"}]}, "c2.json"), ref)
    assert "visible_pixels: 11616 vs committed 10445" in bad


def test_bundled_build_never_rewrites_the_committed_manifest(tmp_path, monkeypatch):
    from pointloc import datasets
    from pointloc.studio import build

    monkeypatch.setenv("POINTLOC_BUNDLED_DIR", str(tmp_path))
    tiny = build.BundledSpec("pointing", lambda: [{"seed": 1, "image_size": (160, 120)}], "jpg", 92)
    monkeypatch.setitem(build.BUNDLED, "pointing-30", tiny)
    first = build.build_bundled(names=["pointing-30"], progress=False, workers=1)
    assert first.problems and not first.replaced  # a new dataset needs --rewrite-manifest
    assert not (tmp_path / "pointing-30").exists()
    first = build.build_bundled(names=["pointing-30"], progress=False, workers=1, rewrite_manifest=True)
    assert first.replaced == ["pointing-30"] and first.manifest_rewritten
    same = build.build_bundled(names=["pointing-30"], progress=False, workers=1)
    assert same.replaced == ["pointing-30"] and not same.problems and not same.manifest_rewritten
    # the committed truth as another CPU might have written it: a number 1e-9 off, in tolerance
    t = tmp_path / "pointing-30" / "0000" / "truth.json"
    d = json.loads(t.read_text())
    d["target_distance_m"] *= 1 + 1e-9
    t.write_text(json.dumps(d, indent=1, sort_keys=True) + "\n")
    datasets.write_manifest(tmp_path)
    manifest = (tmp_path / datasets.MANIFEST_NAME).read_bytes()
    kept = build.build_bundled(names=["pointing-30"], progress=False, workers=1)
    assert kept.kept == ["pointing-30"] and not kept.problems
    assert json.loads(t.read_text()) == d and (tmp_path / datasets.MANIFEST_NAME).read_bytes() == manifest
    # beyond tolerance: reported, committed files and manifest untouched
    d["target_distance_m"] += 0.01
    t.write_text(json.dumps(d, indent=1, sort_keys=True) + "\n")
    datasets.write_manifest(tmp_path)
    manifest = (tmp_path / datasets.MANIFEST_NAME).read_bytes()
    differ = build.build_bundled(names=["pointing-30"], progress=False, workers=1)
    assert len(differ.problems) == 1 and "target_distance_m" in differ.problems[0]
    assert json.loads(t.read_text()) == d and (tmp_path / datasets.MANIFEST_NAME).read_bytes() == manifest
    assert datasets.verify("pointing-30") == []
