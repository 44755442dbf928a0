"""Argument helpers shared by the subcommands."""
from __future__ import annotations

import math
import os
from typing import Any

import numpy as np

from ..errors import DataFileError, InputError


def parse_numbers(text: str, name: str, counts: tuple[int, ...]) -> list[float]:
    """Comma-separated finite numbers (``"383,383,319.5,239.5"``) of one of ``counts`` lengths.

    Raises
    ------
    InputError
        Naming the option ``name`` when a value is not a number, not finite, or the count is wrong.
    """
    try:
        vals = [float(v) for v in text.replace(" ", "").split(",")]
    except ValueError:
        raise InputError(f"{name} must be numbers separated by commas, got {text!r}") from None
    if len(vals) not in counts or not all(math.isfinite(v) for v in vals):
        want = " or ".join(str(c) for c in counts)
        raise InputError(f"{name} needs {want} finite numbers, got {text!r}")
    return vals


def read_colour_image(path: str | os.PathLike[str], option: str) -> Any:
    """An RGB uint8 image (H, W, 3) from ``path``; the pointing chain needs colour.

    Raises
    ------
    DataFileError
        Naming the file and ``option`` when it is a grey (one-channel, or three equal channels)
        or 16-bit single-channel image: the face and hand are found by skin colour.
    """
    from ..io import read_image

    raw = read_image(path, "unchanged")
    grey = raw.ndim == 2 or (raw.ndim == 3 and raw.shape[2] == 1)
    if not grey and raw.ndim == 3 and raw.shape[2] >= 3:
        c = raw[..., :3]
        grey = bool(np.array_equal(c[..., 0], c[..., 1]) and np.array_equal(c[..., 1], c[..., 2]))
    if grey:
        bits = "16-bit " if raw.dtype == np.uint16 else ""
        raise DataFileError(path, f"{option} is a {bits}grey image; the pointing chain needs colour (RGB) "
                                  "images: the face and the hand are found by skin colour")
    return read_image(path, "rgb")
