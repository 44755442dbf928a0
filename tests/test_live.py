"""Live stereo (pointloc.live, ``locate/run --live``, ``calibrate chessboard --live``) on video
files made from the studio: two bundled pointing trials (pointing-30, one rig), each held for a
few frames with fresh sensor noise per frame (the webcams' read noise), written as Motion-JPEG
AVI pairs; the bundled studio chessboard views for the live calibration."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import cv2
import numpy as np
import pytest

from pointloc import datasets
from pointloc.cli import main
from pointloc.errors import DataFileError, DegenerateError, InputError
from pointloc.camera import load_rig
from pointloc.live import OverlayWriter, StereoCapture, TargetConfirmer, collect_chessboard_views, run_live

REPO = Path(__file__).resolve().parent.parent
#: Two bundled pointing-30 trials (the same rig; a purple ball, then a yellow ball pointed at)
#: whose target locate finds in every noisy Motion-JPEG frame (through this path some trials
#: flip between two objects, e.g. 1 and 2, and are never confirmed: a matter for locate, not
#: for the live loop tested here), and the frames each is held: a run of 5 confirming pairs
#: and a few after.
TRIALS = (3, 10)
HOLD = 8
FPS = 20.0


def write_video(path: Path, frames: list[np.ndarray], fps: float = FPS) -> None:
    """RGB frames to a Motion-JPEG AVI (quality 95)."""
    h, w = frames[0].shape[:2]
    wr = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), fps, (w, h))
    wr.set(cv2.VIDEOWRITER_PROP_QUALITY, 95)
    for f in frames:
        wr.write(cv2.cvtColor(f, cv2.COLOR_RGB2BGR))
    wr.release()


def held(image: np.ndarray, n: int, rng: np.random.Generator, sigma: float = 2.0) -> list[np.ndarray]:
    """``n`` exposures of a still scene: the image with new Gaussian read noise (``sigma`` grey
    levels) each frame."""
    return [np.clip(image + rng.normal(0.0, sigma, image.shape), 0, 255).astype(np.uint8) for _ in range(n)]


@pytest.fixture(scope="module")
def pointing_videos(tmp_path_factory: pytest.TempPathFactory) -> dict:
    """left.avi / right.avi: trial 1 for HOLD frames, then trial 2 for HOLD; the rig file (with
    the floor under the rig, for `pointloc run`); the frames."""
    d = tmp_path_factory.mktemp("live")
    samples = datasets.load("pointing-30")
    rng = np.random.default_rng(17)
    L, R, truths = [], [], []
    for i in TRIALS:
        L += held(samples[i].left, HOLD, rng)
        R += held(samples[i].right, HOLD, rng)
        truths.append(samples[i].truth)
    write_video(d / "left.avi", L)
    write_video(d / "right.avi", R)
    rig = REPO / "data" / "pointing-30" / f"{TRIALS[0]:04d}" / "rig.json"
    return {"dir": d, "rig": rig, "truths": truths, "left": L, "right": R}


def _lines(text: str) -> list[dict]:
    return [json.loads(s) for s in text.splitlines() if s.strip()]


def _check_confirmed(lines: list[dict], truths: list[dict]) -> None:
    """Every confirmed target is the scene's true target (label, within 5 cm); each scene's
    target is confirmed; none before the 5th pair of a scene."""
    first = {}
    for d in lines:
        c = d["confirmed"]
        if c is None:
            continue
        k = d["pair"] // HOLD
        t = truths[k]
        tgt = next(o for o in t["objects"] if o["id"] == t["target_id"])
        assert c["color"] == tgt["color_name"] and c["label"].startswith(c["color"]), (d["pair"], c)
        assert np.linalg.norm(np.subtract(c["position_m"], t["target_position_m"])) < 0.05, (d["pair"], c)
        first.setdefault(k, d["pair"] - k * HOLD)
    assert sorted(first) == [0, 1]
    assert min(first.values()) >= 4  # five pairs of the same target before confirming


def test_locate_live_video_pair(pointing_videos: dict, capsys: pytest.CaptureFixture[str]) -> None:
    d = pointing_videos["dir"]
    out = d / "overlay" / "locate.avi"
    rc = main(["locate", "--live", "--left", str(d / "left.avi"), "--right", str(d / "right.avi"),
               "--rig", str(pointing_videos["rig"]), "--out", str(out)])
    cap = capsys.readouterr()
    assert rc == 0
    lines = _lines(cap.out)
    assert [x["pair"] for x in lines] == list(range(2 * HOLD))
    for x in lines:  # each frame's presentation time in the files
        assert x["t_left_ms"] == pytest.approx(1e3 * x["pair"] / FPS, abs=1e-6)
        assert x["t_right_ms"] == pytest.approx(1e3 * x["pair"] / FPS, abs=1e-6)
    assert "pairs/s" in cap.err
    _check_confirmed(lines, pointing_videos["truths"])
    v = cv2.VideoCapture(str(out))
    n = 0
    while True:
        ok, im = v.read()
        if not ok:
            break
        assert im.shape == (480, 640, 3)
        n += 1
    assert n == 2 * HOLD
    assert not list(out.parent.glob(".*part*"))  # the temporary file was moved into place


def test_run_live_one_mission_per_new_target(pointing_videos: dict, capsys: pytest.CaptureFixture[str]) -> None:
    d = pointing_videos["dir"]
    rc = main(["run", "--live", "--left", str(d / "left.avi"), "--right", str(d / "right.avi"),
               "--rig", str(pointing_videos["rig"])])
    assert rc == 0
    lines = _lines(capsys.readouterr().out)
    missions = [x for x in lines if "mission" in x]
    assert len(missions) == 2  # one per scene, when its target is first confirmed
    for m in missions:
        assert m["confirmed"] is not None
        assert m["mission"]["status"] == "ok"
        # the course ends short of the confirmed target (the default stand-off is 25 cm)
        assert m["mission"]["arrival_error_m"] < 0.1


def test_locate_live_ctrl_c_saves_everything(pointing_videos: dict, tmp_path: Path) -> None:
    """SIGINT once the first pair is out, in a long run (an image sequence): exit 0, whole JSON
    lines, a playable video of as many frames as lines."""
    n = 200  # the 16 frames over and over (links), far more than are located before the signal
    for side in ("left", "right"):
        for i, f in enumerate(pointing_videos[side]):
            cv2.imwrite(str(tmp_path / f"{side}-{i}.jpg"), cv2.cvtColor(f, cv2.COLOR_RGB2BGR))
        for i in range(n):
            os.symlink(tmp_path / f"{side}-{i % (2 * HOLD)}.jpg", tmp_path / f"{side}_{i:04d}.jpg")
    out, jl = tmp_path / "ov.avi", tmp_path / "pairs.jsonl"
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    with open(jl, "w") as fh:
        p = subprocess.Popen([sys.executable, "-m", "pointloc", "locate", "--live",
                              "--left", str(tmp_path / "left_%04d.jpg"), "--right", str(tmp_path / "right_%04d.jpg"),
                              "--rig", str(pointing_videos["rig"]), "--out", str(out)],
                             stdout=fh, stderr=subprocess.PIPE, env=env, text=True)
        t0 = time.monotonic()
        while jl.stat().st_size == 0 and p.poll() is None and time.monotonic() - t0 < 120:
            time.sleep(0.02)
        p.send_signal(signal.SIGINT)
        _, err = p.communicate(timeout=120)
    assert p.returncode == 0, err
    assert "interrupted" in err
    lines = _lines(jl.read_text())
    assert 0 < len(lines) < n
    assert [x["pair"] for x in lines] == list(range(len(lines)))
    v = cv2.VideoCapture(str(out))
    frames = 0
    while v.read()[0]:
        frames += 1
    assert frames == len(lines)


def test_overlay_video_in_order_and_breakdown(pointing_videos: dict, tmp_path: Path) -> None:
    """The overlay thread writes every located pair's frame in order: without a drawing, frame i
    of the video is the left frame i (two JPEG generations: within 3 grey levels on average,
    far closer than to the other scene); the summary splits a pair's CPU time by stage."""
    d = pointing_videos["dir"]
    rig = load_rig(pointing_videos["rig"])
    out = tmp_path / "plain.avi"
    with StereoCapture(str(d / "left.avi"), str(d / "right.avi")) as cap:
        s = run_live(cap, rig, video=OverlayWriter(out, cap.fps, (rig.left.width, rig.left.height)),
                     progress=False)
    assert s.pairs == 2 * HOLD
    assert set(s.stage_ms) == {"capture", "locate", "json", "overlay", "video"}
    # CPU times are the machine's, not asserted beyond being times (speed is pointloc bench's)
    assert all(np.isfinite(v) and v >= 0 for v in s.stage_ms.values()) and np.isfinite(s.other_ms)
    v = cv2.VideoCapture(str(out))
    left = pointing_videos["left"]
    for i in range(2 * HOLD):
        ok, bgr = v.read()
        assert ok, i
        rgb = cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB).astype(np.int16)
        own = np.abs(rgb - left[i]).mean()
        other = np.abs(rgb - left[(i + HOLD) % (2 * HOLD)]).mean()
        assert own < 3.0 and own < 0.5 * other, (i, own, other)
    assert not v.read()[0]


def test_overlay_error_ends_the_run(pointing_videos: dict, tmp_path: Path) -> None:
    """An error while drawing (in the overlay thread) reaches the caller; the frames before it
    are in a finished video."""
    d = pointing_videos["dir"]
    rig = load_rig(pointing_videos["rig"])
    calls = []

    def overlay(left: np.ndarray, res: object, conf: object, fps: float) -> np.ndarray:
        calls.append(1)
        if len(calls) == 3:
            raise InputError("overlay broke")
        return cv2.cvtColor(left, cv2.COLOR_RGB2BGR)

    out = tmp_path / "broken.avi"
    with StereoCapture(str(d / "left.avi"), str(d / "right.avi")) as cap, pytest.raises(InputError, match="overlay broke"):
        run_live(cap, rig, video=OverlayWriter(out, cap.fps, (rig.left.width, rig.left.height)),
                 overlay=overlay, progress=False)
    v = cv2.VideoCapture(str(out))
    n = 0
    while v.read()[0]:
        n += 1
    assert n == 2


def test_pairing_by_timestamp(tmp_path: Path) -> None:
    """A 20 fps left stream against a 40 fps right one: every other right frame is dropped and
    each pair holds the frames of the same instant (grey level = time in 50 ms steps)."""
    def frames(n: int, step: int) -> list[np.ndarray]:
        return [np.full((48, 64, 3), (10 * (i // step)) % 250, np.uint8) for i in range(n)]

    write_video(tmp_path / "l.avi", frames(10, 1), fps=20)
    write_video(tmp_path / "r.avi", frames(20, 2), fps=40)
    with StereoCapture(str(tmp_path / "l.avi"), str(tmp_path / "r.avi")) as cap:
        assert cap.max_skew_ms == pytest.approx(12.5)
        pairs = list(cap)
        assert cap.dropped == [0, 9]  # the right stream's last frame is never reached
    assert len(pairs) == 10
    for k, p in enumerate(pairs):
        assert p.t_left_ms == pytest.approx(50.0 * k) and p.t_right_ms == pytest.approx(50.0 * k)
        assert abs(int(p.left[24, 32, 0]) - 10 * k) <= 2 and abs(int(p.right[24, 32, 0]) - 10 * k) <= 2


def test_confirmer_rules() -> None:
    c = TargetConfirmer(n_frames=3, tolerance_m=0.05)
    box = {"label": "red box", "position_m": [0.0, 0.0, 1.0]}
    assert c.update(box) is None and c.update(box) is None
    got = c.update({"label": "red box", "position_m": [0.01, 0.0, 1.0]})
    assert got is not None and got["label"] == "red box" and np.allclose(got["position_m"], [0, 0, 1])
    assert c.update(None) is None  # a pair without a target breaks the run
    assert c.update(box) is None and c.update(box) is None
    assert c.update({"label": "blue ball", "position_m": [0.0, 0.0, 1.0]}) is None  # new label
    # one still object whose shape word flickers: the colour and position decide, the label is
    # the run's most frequent
    c1 = TargetConfirmer(n_frames=3, tolerance_m=0.05)
    got = [c1.update({"label": f"yellow {shape}", "color": "yellow", "position_m": [0.0, 0.0, 1.0]})
           for shape in ("ball", "cylinder", "ball", "box")]
    assert got[:2] == [None, None]
    assert got[2]["label"] == "yellow ball" and got[2]["color"] == "yellow"
    assert got[3]["label"] == "yellow box"  # ball, cylinder, box: one each, the latest wins
    assert c1.update({"label": "red ball", "color": "red", "position_m": [0.0, 0.0, 1.0]}) is None
    c2 = TargetConfirmer(n_frames=3, tolerance_m=0.05)
    for z in (1.0, 1.0, 1.2):  # same label, one position 20 cm off
        res = c2.update({"label": "red box", "position_m": [0.0, 0.0, z]})
    assert res is None
    with pytest.raises(InputError):
        TargetConfirmer(n_frames=0)


@pytest.fixture(scope="module")
def chessboard_videos(tmp_path_factory: pytest.TempPathFactory) -> dict:
    """The 15 bundled studio chessboard views, each held for 3 frames."""
    d = tmp_path_factory.mktemp("board")
    samples = datasets.load("chessboard-stereo")
    write_video(d / "left.avi", [s.left for s in samples for _ in range(3)])
    write_video(d / "right.avi", [s.right for s in samples for _ in range(3)])
    return {"dir": d, "rig": samples[0].rig}


def test_calibrate_chessboard_live(chessboard_videos: dict, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    d, rig = chessboard_videos["dir"], chessboard_videos["rig"]
    out = tmp_path / "rig.json"
    rc = main(["calibrate", "chessboard", "--live", "--left", str(d / "left.avi"), "--right",
               str(d / "right.avi"), "--pattern", "9x6", "--square", "0.025", "--poses", "10",
               "--out", str(out), "--json"])
    cap = capsys.readouterr()
    assert rc == 0, cap.err
    assert "10 distinct pose(s)" in cap.err
    got = json.loads(out.read_text())
    assert got["n_views"] == 10
    assert abs(got["baseline_m"] - rig.baseline) < 0.002
    fx = np.asarray(got["left"]["K"])[0, 0]
    assert abs(fx / rig.left.fx - 1) < 0.01


def test_calibrate_live_unwritable_out(chessboard_videos: dict, capsys: pytest.CaptureFixture[str]) -> None:
    """A rig file that cannot be written (a folder no one may write in, even as root) is said
    before any view is collected: one line, exit 2."""
    d = chessboard_videos["dir"]
    rc = main(["calibrate", "chessboard", "--live", "--left", str(d / "left.avi"), "--right",
               str(d / "right.avi"), "--poses", "3", "--out", "/proc/rig.json"])
    err = capsys.readouterr().err
    assert rc == 2 and "--out" in err and "/proc" in err and err.count("\n") == 1


def test_chessboard_views_skip_repeated_poses(chessboard_videos: dict) -> None:
    d = chessboard_videos["dir"]
    with StereoCapture(str(d / "left.avi"), str(d / "right.avi")) as cap:
        lefts, rights, seen = collect_chessboard_views(cap, "9x6", n_poses=40, progress=False)
    # each view is held 3 frames: the repeats never count; at most the 15 poses are kept
    assert seen == 45 and 10 <= len(lefts) <= 15 and len(lefts) == len(rights)
    # the kept views are distinct bundled views (each kept frame is nearest to a different one)
    views = [x.left.astype(np.int16) for x in datasets.load("chessboard-stereo")]
    nearest = [int(np.argmin([np.abs(k.astype(np.int16) - v).mean() for v in views])) for k in lefts]
    assert len(set(nearest)) == len(lefts)


def test_too_few_poses(tmp_path: Path) -> None:
    s = datasets.load("chessboard-stereo")[:2]
    write_video(tmp_path / "l.avi", [x.left for x in s for _ in range(4)])
    write_video(tmp_path / "r.avi", [x.right for x in s for _ in range(4)])
    with StereoCapture(str(tmp_path / "l.avi"), str(tmp_path / "r.avi")) as cap:
        with pytest.raises(DegenerateError, match="2 distinct pose"):
            collect_chessboard_views(cap, "9x6", progress=False)


def test_live_bad_sources(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rig = REPO / "data" / "pointing-30" / "0000" / "rig.json"
    with pytest.raises(DataFileError, match="nope.avi"):
        StereoCapture(str(tmp_path / "nope.avi"), str(tmp_path / "nope.avi"))
    with pytest.raises(DataFileError, match="camera 99"):
        StereoCapture("99", "98")  # no such camera
    rc = main(["locate", "--live", "--left", str(tmp_path / "nope.avi"), "--right", "x.avi", "--rig", str(rig)])
    assert rc == 2 and "nope.avi" in capsys.readouterr().err
    rc = main(["locate", "--live", "--left", str(REPO / "data/pointing-30/%04d/left.jpg"), "--right",
               str(REPO / "data/pointing-30/%04d/right.jpg"), "--rig", str(rig), "--out", str(tmp_path / "o.mkv")])
    assert rc == 2 and ".avi or .mp4" in capsys.readouterr().err
    rc = main(["locate", "--left", "a.jpg", "--right", "b.jpg", "--rig", str(rig), "--out", str(tmp_path / "o.avi")])
    assert rc == 2 and "needs --live" in capsys.readouterr().err
    with pytest.raises(InputError, match="max-skew-ms"):
        StereoCapture("0", "1", max_skew_ms=-1.0)  # before any camera is opened
    with pytest.raises(DataFileError, match="no file matches"):
        StereoCapture(str(tmp_path / "l_%04d.png"), str(tmp_path / "r_%04d.png"))


@pytest.mark.parametrize("out", ["/proc/overlay.avi", "a-file/overlay.avi"])
def test_live_unwritable_out_fails_before_any_pair(out: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    """An overlay video that cannot be written (a folder OpenCV cannot write in, even as root;
    a folder that is a file) is a one-line error, exit 2, before the first pair is located."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "a-file").write_text("")
    rig = REPO / "data" / "pointing-30" / "0000" / "rig.json"
    seq = str(REPO / "data/pointing-30/%04d/{}.jpg")
    rc = main(["locate", "--live", "--left", seq.format("left"), "--right", seq.format("right"),
               "--rig", str(rig), "--out", out])
    cap = capsys.readouterr()
    assert rc == 2 and cap.out == ""
    assert cap.err.count("\n") == 1 and "overlay" in cap.err
