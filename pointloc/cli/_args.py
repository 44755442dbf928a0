"""Argument helpers shared by the subcommands."""
from __future__ import annotations

import math

from ..errors import InputError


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
