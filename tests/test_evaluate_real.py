"""Scoring against real truth (uc3m-people layout) and studio truth; ``pointloc people --truth`` (issue 15)."""
from __future__ import annotations

import json

import numpy as np
import pytest

from pointloc.cli import main
from pointloc.humans import Detection, Person
from pointloc.humans.evaluate import (
    evaluate_inputs,
    is_real_truth,
    label_real_candidates,
    leave_one_scene_out,
    report_lines,
    scene_of,
    score_frame,
    score_real_frame,
    summarize,
)
from pointloc.io import DepthIntrinsics

K = DepthIntrinsics(525.0, 525.0, 319.5, 239.5)


def _at_pixel(u: float, v: float, z: float = 3.0, conf: float = 0.9) -> Person:
    """A detection whose centroid projects to pixel (u, v) at depth z."""
    p = np.array([(u - K.cx) * z / K.fx, (v - K.cy) * z / K.fy, z])
    return Person(p, p + [0, 0.8, 0], p - [0, 0.8, 0], 1.6, 400, conf, features={"width_m": 0.5})


def test_real_rule_boxes_grown_by_10_px_find_and_ignore():
    truth = {
        "people": [
            {"box_px": [100, 50, 200, 400], "find": True},
            {"box_px": [300, 50, 380, 300], "find": False},  # squatting: neither required nor false
            {"box_px": [450, 60, 520, 420], "find": True},
        ],
        "ignore_box_px": [560, 0, 640, 480],
    }
    assert is_real_truth(truth) and not is_real_truth({"floor": [0, -1, 0, 1.3], "people": []})
    dets = [
        _at_pixel(209.0, 200.0),  # 9 px right of box 0: in the grown box, but the next one is nearer its centre
        _at_pixel(150.0, 200.0),  # matches person 0; the one above is a second detection on them: false
        _at_pixel(340.0, 150.0),  # on the person not to find: neutral
        _at_pixel(600.0, 240.0),  # in the ignore box: neutral
        _at_pixel(531.0, 200.0),  # 11 px right of box 2: false, and person 2 is missed
    ]
    rej = [_at_pixel(480.0, 200.0, conf=0.2)]
    sc = score_real_frame(Detection(dets, rejected=rej), truth, K, name="f")
    assert (sc.tp, sc.fp, sc.fn, sc.expected, sc.detected) == (1, 2, 1, 2, 5)
    assert not sc.count_ok
    assert sc.misses == [{"person": 2, "cause": "rejected", "candidate": sc.misses[0]["candidate"]}]
    c = sc.misses[0]["candidate"]
    assert c["p"] == pytest.approx(0.2) and c["uv"] == pytest.approx([480.0, 200.0], abs=0.05)
    assert sorted(round(f["uv"][0]) for f in sc.false_people) == [209, 531]
    # alone, the detection 9 px outside the box matches (the 10 px margin)
    assert score_real_frame([dets[0]], truth, K).tp == 1
    # one detection in the shared part of two grown boxes goes to the person to find
    both = {"people": [{"box_px": [100, 50, 200, 400], "find": False}, {"box_px": [195, 50, 300, 400], "find": True}],
            "ignore_box_px": None}
    sc2 = score_real_frame([_at_pixel(198.0, 200.0)], both, K)
    assert (sc2.tp, sc2.fp, sc2.fn) == (1, 0, 0)
    # no floor: the miss says so
    sc3 = score_real_frame(Detection([], status="no-floor"), truth, K)
    assert [m["cause"] for m in sc3.misses] == ["no-floor", "no-floor"] and sc3.fp == 0
    s = summarize([sc, sc2, sc3])
    assert (s["tp"], s["fp"], s["fn"]) == (2, 2, 3) and s["false_per_frame"] == pytest.approx(2 / 3)
    lines = report_lines([sc, sc2, sc3])
    assert lines[0].startswith("3 frames: found 2 of 5 people to find")
    assert sum(x.startswith("false person: f:") for x in lines) == 2
    assert "miss: f: person 2: rejected (p 0.20" in "\n".join(lines)


def _tall(u: float, v: float, h: float) -> Person:
    p = _at_pixel(u, v)
    p.height_m = h
    return p


def test_real_candidate_labels():
    """The person's own candidate (height nearest the measured one) is 1, the wall behind them
    in the same box 0, a duplicate of their height -1, bent people and the ignore box -1."""
    truth = {"people": [{"box_px": [100, 50, 200, 400], "find": True, "height_m": 1.52},
                        {"box_px": [300, 50, 380, 300], "find": False, "height_m": 1.52}],
             "ignore_box_px": [560, 0, 640, 480]}
    c = [_tall(150, 200, 1.55), _tall(160, 150, 2.12), _tall(140, 250, 1.45), _tall(340, 150, 1.3),
         _tall(600, 100, 1.6), _tall(450, 200, 1.6)]
    assert label_real_candidates(c, truth, K).tolist() == [1, 0, -1, -1, -1, 0]
    # nobody of the measured height in the box: no positive
    assert label_real_candidates([_tall(150, 200, 1.9)], truth, K).tolist() == [0]


def test_scenes_and_leave_one_scene_out():
    names = ["height-height01", "breast-2013-10-05_15-46-03-286", "height-height02", "depth-mini_bg",
             "depth-empty_lab2", "/x/uc3m-people/breast-2013-10-05_15-46-05-027"]
    assert [scene_of(n) for n in names] == ["height", "breast", "height", "depth-mini_bg", "depth-empty_lab2", "breast"]
    splits = leave_one_scene_out(names)
    assert [s for s, _, _ in splits] == ["breast", "depth-empty_lab2", "depth-mini_bg", "height"]
    for s, train, test in splits:
        assert sorted(train + test) == list(range(len(names)))
        assert all(scene_of(names[i]) == s for i in test) and all(scene_of(names[i]) != s for i in train)


def test_studio_truth_through_evaluate_and_cli(repo_root, capsys):
    """Studio samples (always present): evaluate_inputs equals score_frame frame by frame, and the
    CLI's --truth report shows the same totals."""
    from pointloc.humans import PeopleDetector
    from pointloc.recordings import read_sample_folder

    folders = [str(repo_root / "data" / "people-d435" / f"{i:04d}") for i in (10, 11, 12, 40)]
    scores = evaluate_inputs(folders)
    assert len(scores) == 4
    for f, sc in zip(folders, scores):
        fr = read_sample_folder(f)
        ref = score_frame(PeopleDetector(intrinsics=fr.intrinsics).detect(fr.depth, fr.color), fr.truth)
        assert (sc.tp, sc.fp, sc.fn, sc.expected) == (ref.tp, ref.fp, ref.fn, ref.expected)
        assert sc.fn == len(sc.misses) and sc.fp == len(sc.false_people)
    s = summarize(scores)
    assert s["tp"] + s["fn"] == sum(sc.expected for sc in scores) >= 4
    assert main(["people", *folders, "--truth", "--no-progress"]) == 0
    first = capsys.readouterr().out.splitlines()[0]
    assert first.startswith(f"4 frames: found {s['tp']} of {s['tp'] + s['fn']} people to find")
    assert main(["people", *folders, "--truth", "--json", "--no-progress"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["summary"]["tp"] == s["tp"] and len(d["frames"]) == 4


def test_truth_needs_truth_files(tmp_path, repo_root, capsys):
    import shutil

    shutil.copy(repo_root / "data" / "people-d435" / "0010" / "depth.png", tmp_path / "d.png")
    assert main(["people", str(tmp_path / "d.png"), "--truth", "--intrinsics", "383,383,319.5,239.5", "--no-progress"]) == 2
    assert "no truth.json" in capsys.readouterr().err
    sample = str(repo_root / "data" / "people-d435" / "0010")
    assert main(["people", sample, "--truth", "--out", str(tmp_path / "o"), "--no-progress"]) == 2
    assert "--out" in capsys.readouterr().err and not (tmp_path / "o").exists()


def test_uc3m_people_real_truth(shared_data, capsys):
    """The real frames: 39 frames, 25 upright people to find, every miss with a cause, and the
    CLI prints the same totals as the package."""
    folder = shared_data / "uc3m-people"
    if not folder.is_dir():
        pytest.skip(f"{folder} is absent")
    scores = evaluate_inputs([str(folder)])
    s = summarize(scores)
    assert s["frames"] == 39 and s["tp"] + s["fn"] == 25
    by_name = {sc.name: sc for sc in scores}
    assert by_name["height-height06"].expected == 0  # squatting: not to find
    assert by_name["depth-mini_bg"].expected == 0 and by_name["depth-mini_bg"].fp == len(by_name["depth-mini_bg"].false_people)
    for sc in scores:
        assert len(sc.misses) == sc.fn
        for m in sc.misses:
            assert m["cause"] in ("rejected", "no candidate", "merged") or m["cause"] == sc.status != "ok"
    assert main(["people", str(folder), "--truth", "--no-progress"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith(f"39 frames: found {s['tp']} of 25 people to find")
    assert sum(x.startswith("false person:") for x in out) == s["fp"]
    assert sum(x.startswith("miss:") for x in out) == s["fn"]


def test_real_misses_get_their_range_from_the_depth_in_their_box():
    """A person to find, missed, standing 3 m away (in front of a wall at 4 m): the median depth
    of the box's middle third puts the miss in the 3-4 m row of by_range."""
    truth = {"people": [{"box_px": [100, 50, 220, 400], "find": True}], "ignore_box_px": None}
    depth = np.full((480, 640), 4.0, np.float32)
    depth[50:401, 130:191] = 3.0  # the person, narrower than their box
    depth[60:70, 140:150] = np.nan
    sc = score_real_frame([], truth, K, depth=depth)
    x = (160.0 - K.cx) * 3.0 / K.fx
    assert sc.fn == 1 and sc.fn_ranges == [pytest.approx(np.hypot(x, 3.0), abs=1e-6)]
    row = [r for r in summarize([sc])["by_range"] if r["range_m"] == [3, 4]][0]
    assert row["fn"] == 1 and row["recall"] == 0.0
    assert score_real_frame([], truth, K).fn_ranges == []  # no depth: no range


@pytest.mark.parametrize("truth, match", [
    ({"people": [{"find": True}]}, "person 0: 'box_px'"),
    ({"people": [{"box_px": [1, 2, 3], "find": True}]}, "person 0: 'box_px'"),
    ({"people": {"a": 1}}, "'people' must be a list"),
    ({"people": [], "ignore_box_px": [0, 0, "x", 4]}, "'ignore_box_px'"),
])
def test_bad_real_truth_is_one_line_naming_the_file(tmp_path, repo_root, capsys, truth, match):
    import shutil

    src = repo_root / "data" / "people-d435" / "0010"
    dst = tmp_path / "frame"
    dst.mkdir()
    for f in ("depth.png", "intrinsics.json"):
        shutil.copy(src / f, dst / f)
    (dst / "truth.json").write_text(json.dumps(truth))
    assert main(["people", str(dst), "--truth", "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert match in err and "truth.json" in err and "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_truth_json_is_valid_json_when_a_ratio_is_undefined(tmp_path, repo_root, capsys):
    """Real truth has no floor positions: the median position error (and the ratios of empty
    range rows) are undefined, written as null (not NaN, which is not JSON)."""
    import shutil

    dst = tmp_path / "empty"
    dst.mkdir()
    src = repo_root / "data" / "people-d435" / "0010"
    for f in ("depth.png", "intrinsics.json"):
        shutil.copy(src / f, dst / f)
    (dst / "truth.json").write_text(json.dumps({"people": [], "ignore_box_px": [0, 0, 640, 480]}))
    assert main(["people", str(dst), "--truth", "--json", "--no-progress"]) == 0
    out = capsys.readouterr().out

    def refuse(c):
        raise ValueError(c)

    d = json.loads(out, parse_constant=refuse)
    assert d["summary"]["tp"] == d["summary"]["fp"] == 0 and d["summary"]["median_position_error_m"] is None
    assert None in [r["precision"] for r in d["summary"]["by_range"]]
