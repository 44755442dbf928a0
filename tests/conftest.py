"""Shared fixtures: the real recordings in ../shared/data and headless settings."""
from __future__ import annotations

import os
from pathlib import Path

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")
os.environ.setdefault("PYVISTA_OFF_SCREEN", "true")
os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")

REPO = Path(__file__).resolve().parent.parent


def shared_data_dir() -> Path:
    """``$POINTLOC_SHARED_DATA`` or ``../shared/data`` next to the repository."""
    env = os.environ.get("POINTLOC_SHARED_DATA")
    return Path(env) if env else REPO.parent / "shared" / "data"


@pytest.fixture(scope="session")
def shared_data() -> Path:
    """Folder of real recordings made by others; the test is skipped when it is absent."""
    folder = shared_data_dir()
    if not folder.is_dir():
        pytest.skip(f"real data folder {folder} is absent (a fresh clone has no ../shared/data)")
    return folder


@pytest.fixture(scope="session")
def repo_root() -> Path:
    """The repository root."""
    return REPO
