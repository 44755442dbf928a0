"""Tests of the bundled-dataset builder (pointloc.studio.build).

Small images (160x120) keep the renders fast; the checks are the ones that matter for the
bundled data: byte-for-byte determinism, the folder layout, the manifest, and the specification
of each bundled dataset (sample counts, one rig per dataset, the sweeps' values).
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from pointloc import datasets
from pointloc.camera import load_rig
from pointloc.errors import DataFileError, InputError
from pointloc.studio import build


def _files(root: Path) -> dict[str, bytes]:
    return {p.relative_to(root).as_posix(): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()}


def test_build_family_is_deterministic_byte_for_byte(tmp_path: Path) -> None:
    a = build.build_family("pointing", 5, 1, tmp_path / "a", image_format="jpg", image_size=(160, 120))
    b = build.build_family("pointing", 5, 1, tmp_path / "b", image_format="jpg", image_size=(160, 120))
    assert [p.name for p in a] == ["0000"] and [p.name for p in b] == ["0000"]
    fa, fb = _files(tmp_path / "a"), _files(tmp_path / "b")
    assert sorted(fa) == [".pointloc.lock", "0000/left.jpg", "0000/rig.json", "0000/right.jpg", "0000/truth.json",
                          "MANIFEST.sha256"]
    assert fa == fb
    # and the files read back as the sample that was generated
    s = datasets.read_stereo_sample(a[0])
    truth = json.loads((a[0] / "truth.json").read_text())
    assert truth["studio"] == {"family": "pointing", "seed": 5, "params": {"image_size": [160, 120]}}
    assert s.left.shape == (120, 160, 3)
    assert s.truth["target_id"] == truth["target_id"]
    np.testing.assert_allclose(s.rig.left.K, load_rig(a[0] / "rig.json").left.K)
    # the set-up's floor plane travels with the rig; derived from world2left it is the same plane
    rig_json = json.loads((a[0] / "rig.json").read_text())
    np.testing.assert_allclose(rig_json["floor"], truth["floor"])
    np.testing.assert_allclose(build._floor_of({"world2left": truth["world2left"]}), truth["floor"], atol=1e-12)
    assert build._floor_of({}) is None


def test_build_family_png_and_seeds(tmp_path: Path) -> None:
    out = build.build_family("pointing", 8, 2, tmp_path, image_format="png", image_size=(160, 120))
    assert [p.name for p in out] == ["0000", "0001"]
    t0 = json.loads((out[0] / "truth.json").read_text())
    t1 = json.loads((out[1] / "truth.json").read_text())
    assert (t0["studio"]["seed"], t1["studio"]["seed"]) == (8, 9)
    assert (out[0] / "left.png").is_file()
    with pytest.raises(InputError):
        build.build_family("nope", 0, 1, tmp_path)
    with pytest.raises(InputError):
        build.build_family("pointing", 0, 0, tmp_path)
    with pytest.raises(InputError):
        build.build_family("pointing", 0, 1, tmp_path, image_format="gif")


def test_build_bundled_layout_and_manifest(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    tiny = build.BundledSpec("pointing", lambda: [{"seed": 1, "image_size": (160, 120)},
                                                 {"seed": 2, "image_size": (160, 120), "occlusion": True}],
                             "jpg", 92)
    monkeypatch.setitem(build.BUNDLED, "pointing-30", tiny)
    # a stale sample from an earlier, larger build must disappear
    (tmp_path / "pointing-30" / "0007").mkdir(parents=True)
    (tmp_path / "pointing-30" / "0007" / "truth.json").write_text("{}")
    with pytest.raises(DataFileError, match="--force"):  # a non-empty folder that is no pointloc build
        build.build_bundled(tmp_path, names=["pointing-30"], progress=False, workers=1)
    res = build.build_bundled(tmp_path, names=["pointing-30"], progress=False, workers=1, force=True)
    written = res.samples
    assert res.replaced == ["pointing-30"] and res.manifest_rewritten
    assert [p.relative_to(tmp_path).as_posix() for p in written] == ["pointing-30/0000", "pointing-30/0001"]
    assert not (tmp_path / "pointing-30" / "0007").exists()
    manifest = datasets.read_manifest(tmp_path)
    assert sorted(manifest) == sorted(
        f"pointing-30/{i:04d}/{f}" for i in range(2) for f in ("left.jpg", "right.jpg", "rig.json", "truth.json"))
    assert datasets.verify("pointing-30", tmp_path) == []
    samples = datasets.load("pointing-30", root=tmp_path)
    assert len(samples) == 2 and samples[1].truth["options"]["occlusion"] is True
    with pytest.raises(InputError):
        build.build_bundled(tmp_path, names=["no-such-dataset"], progress=False)


def test_bundled_specification() -> None:
    assert list(build.BUNDLED) == ["cube-stereo", "chessboard-stereo", "pointing-30", "pointing-sweep", "people-d435"]
    for name, spec in build.BUNDLED.items():
        assert name in datasets.REGISTRY and datasets.REGISTRY[name].kind == "studio"
    cube = build.BUNDLED["cube-stereo"].samples()
    chess = build.BUNDLED["chessboard-stereo"].samples()
    p30 = build.BUNDLED["pointing-30"].samples()
    sweep = build.BUNDLED["pointing-sweep"].samples()
    assert len(cube) == 10 and len(chess) == 15 and len(p30) == 30
    # every stereo dataset is filmed by the one calibrated rig, with distinct scenes
    for kws in (cube, chess, p30, sweep):
        assert {k["rig_seed"] for k in kws} == {build.RIG_SEED}
        assert len({k["seed"] for k in kws}) == len(kws)
    dist = [k["target_distance_m"] for k in sweep if k["sweep"] == "distance"]
    gaps = [k["row_gap_m"] for k in sweep if k["sweep"] == "spacing"]
    assert dist == pytest.approx(np.arange(0.4, 3.01, 0.2))
    assert sorted(set(gaps)) == pytest.approx(np.arange(0.02, 0.161, 0.02))
    assert all(gaps.count(g) == build.SWEEP_TRIALS_PER_GAP for g in set(gaps))
    # JPEG colour keeps data/ small (noisy 640x480 PNGs take 0.5 MB each); depth stays 16-bit PNG
    for name in build.BUNDLED:
        assert build.BUNDLED[name].image_format == "jpg"
