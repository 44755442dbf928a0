"""nbval hooks: notebook cells that read the real recordings in ../shared/data.

A cell whose source contains the line ``# needs: shared-data`` is skipped (with a reason) when
the folder is absent, as on a user's fresh clone; such cells must not define names later cells
use. Everywhere else (CI, developers' machines) they run and their output is compared.
"""
from __future__ import annotations

import os
from pathlib import Path

import pytest

MARK = "# needs: shared-data"


def _shared() -> Path:
    env = os.environ.get("POINTLOC_SHARED_DATA")
    return Path(env) if env else Path(__file__).resolve().parent.parent.parent / "shared" / "data"


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    if _shared().is_dir():
        return
    skip = pytest.mark.skip(reason=f"real data folder {_shared()} is absent")
    for item in items:
        cell = getattr(item, "cell", None)
        if cell is not None and MARK in "".join(cell.get("source", "")):
            item.add_marker(skip)
