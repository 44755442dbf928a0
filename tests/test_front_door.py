"""The package's front door: ``import pointloc`` is light, its entry points load on first use."""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
HEAVY = ("cv2", "open3d", "numba", "matplotlib", "pyvista", "scipy")


def _run(code: str) -> dict:
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True)
    return json.loads(out.stdout)


def test_import_is_light_until_used() -> None:
    got = _run(
        "import json, sys, pointloc\n"
        f"heavy = {HEAVY!r}\n"
        "before = [m for m in heavy if m in sys.modules]\n"
        "names = sorted(set(pointloc.__all__) - {'__version__'})\n"
        "rig = pointloc.StereoRig\n"
        "after_rig = [m for m in ('open3d', 'numba') if m in sys.modules]\n"
        "f = pointloc.locate\n"
        "print(json.dumps({'before': before, 'names': names, 'after_rig': after_rig,\n"
        "                  'locate': f.__module__ + '.' + f.__name__,\n"
        "                  'cv2': 'cv2' in sys.modules, 'dir': sorted(set(names) - set(dir(pointloc)))}))\n"
    )
    assert got["before"] == []
    assert got["names"] == ["PeopleDetector", "StereoRig", "datasets", "locate", "run_mission"]
    assert got["after_rig"] == []
    assert got["locate"] == "pointloc.pipeline.locate" and got["cv2"]
    assert got["dir"] == []


def test_entry_points_are_the_modules_objects() -> None:
    import pointloc
    from pointloc import camera, datasets, humans, mission, pipeline

    assert pointloc.PeopleDetector is humans.PeopleDetector
    assert pointloc.locate is pipeline.locate
    assert pointloc.run_mission is mission.run_mission
    assert pointloc.StereoRig is camera.StereoRig
    assert pointloc.datasets is datasets
    try:
        pointloc.no_such_thing  # noqa: B018
    except AttributeError as e:
        assert "no_such_thing" in str(e)
    else:
        raise AssertionError("an unknown attribute must raise AttributeError")
