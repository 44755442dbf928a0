"""The synthetic studio: seeded scenes, a ray tracer and sensor models with exact ground truth.

Chapter 0 (``docs/chapters/00-studio.md``), notebook ``notebooks/00-studio.ipynb``.

Every scene *family* is a module of :mod:`pointloc.studio.scenes` exposing
``generate(seed: int, **params)``, which returns a :class:`pointloc.datasets.StereoSample`
(stereo families) or a :class:`pointloc.datasets.DepthSample` (depth families) with
``path=None`` and a JSON-ready ``truth`` dict. :data:`FAMILIES` maps family names to those
functions; the scene modules are imported lazily, on first call, so that one family's missing
or broken module never stops the others from working.

The bundled datasets under ``data/`` are built by :mod:`pointloc.studio.build`.
"""
from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import Any

from ..errors import InputError

__all__ = ["FAMILIES", "generate", "family_module"]

#: Family name -> module of :mod:`pointloc.studio.scenes` implementing it.
_MODULES: dict[str, str] = {
    "cube": "rubiks_cube",
    "chessboard": "chessboard",
    "pointing": "pointing",
    "people": "people",
}


def family_module(family: str) -> Any:
    """Import and return the scene module of ``family`` (e.g. ``"pointing"``).

    Raises
    ------
    InputError
        If ``family`` is not one of :data:`FAMILIES`.
    """
    if family not in _MODULES:
        raise InputError(f"unknown studio family {family!r}; known: {', '.join(_MODULES)}")
    return importlib.import_module(f"{__name__}.scenes.{_MODULES[family]}")


def _lazy_generate(family: str) -> Callable[..., Any]:
    def generate_family(seed: int, **params: Any) -> Any:
        return family_module(family).generate(seed, **params)

    generate_family.__name__ = f"generate_{family}"
    generate_family.__qualname__ = generate_family.__name__
    generate_family.__doc__ = (
        f"Generate one sample of the {family!r} family: "
        f"``pointloc.studio.scenes.{_MODULES[family]}.generate(seed, **params)`` (imported on first call)."
    )
    return generate_family


#: Family name -> ``generate(seed, **params)`` of its scene module (imported on first call).
FAMILIES: dict[str, Callable[..., Any]] = {name: _lazy_generate(name) for name in _MODULES}


def generate(family: str, seed: int, **params: Any) -> Any:
    """Generate one sample of a studio family.

    Parameters
    ----------
    family : str
        One of :data:`FAMILIES` (``"cube"``, ``"chessboard"``, ``"pointing"``, ``"people"``).
    seed : int
        Seed of every random choice of the scene; the same seed gives the same sample.
    **params
        Family-specific parameters (see each scene module's ``generate``).

    Returns
    -------
    pointloc.datasets.StereoSample or pointloc.datasets.DepthSample
        The sample, with ``path=None``.

    Raises
    ------
    InputError
        Unknown family or bad parameters.
    """
    if family not in FAMILIES:
        raise InputError(f"unknown studio family {family!r}; known: {', '.join(FAMILIES)}")
    return FAMILIES[family](int(seed), **params)
