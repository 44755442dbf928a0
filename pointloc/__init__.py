"""pointloc: pointing-based object localisation and people detection from depth.

The main entry points are attributes of the package, imported only when first used (so
``import pointloc`` loads neither OpenCV, open3d nor numba)::

    import pointloc
    rig = pointloc.datasets.load("pointing-30")[0].rig     # bundled studio data
    result = pointloc.locate(left, right, rig)              # pointloc.pipeline.locate
    mission = pointloc.run_mission(left, right, rig, floor) # pointloc.mission.run_mission
    people = pointloc.PeopleDetector(intrinsics).detect(depth_m)

``PeopleDetector`` (:mod:`pointloc.humans`), ``locate`` (:mod:`pointloc.pipeline`),
``run_mission`` (:mod:`pointloc.mission`), ``StereoRig`` (:mod:`pointloc.camera`) and the
:mod:`pointloc.datasets` module.
"""
from __future__ import annotations

import importlib
from typing import Any

__version__ = "0.1.0"

#: Lazy attributes: name -> (module, attribute or None for the module itself).
_LAZY: dict[str, tuple[str, str | None]] = {
    "PeopleDetector": ("pointloc.humans", "PeopleDetector"),
    "locate": ("pointloc.pipeline", "locate"),
    "run_mission": ("pointloc.mission", "run_mission"),
    "StereoRig": ("pointloc.camera", "StereoRig"),
    "datasets": ("pointloc.datasets", None),
}

__all__ = ["__version__", *_LAZY]


def __getattr__(name: str) -> Any:
    try:
        module, attr = _LAZY[name]
    except KeyError:
        raise AttributeError(f"module 'pointloc' has no attribute {name!r}") from None
    mod = importlib.import_module(module)
    value = mod if attr is None else getattr(mod, attr)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_LAZY})
