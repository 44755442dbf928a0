"""Exception types of pointloc (geometry core).

Every error the package raises on bad input is a :class:`PointlocError`, so a script (and the
``pointloc`` command, which prints the one-line message and exits with status 2) can tell bad
input from a bug. Messages name the file or argument at fault and what is wrong with it.
"""
from __future__ import annotations

__all__ = [
    "PointlocError",
    "InputError",
    "DataFileError",
    "DegenerateError",
    "DeviceError",
    "DatasetError",
]


class PointlocError(Exception):
    """Base class of every error pointloc raises on purpose."""


class InputError(PointlocError, ValueError):
    """An argument (array shape, value, option) is not acceptable."""


class DataFileError(PointlocError, OSError):
    """A file is missing, unreadable, truncated or holds the wrong kind of data.

    Parameters
    ----------
    path : str or os.PathLike
        The file at fault.
    problem : str
        What is wrong with it, in a few words.
    """

    def __init__(self, path: object, problem: str) -> None:
        self.path = str(path)
        self.problem = problem
        super().__init__(f"{self.path}: {problem}")

    def __str__(self) -> str:  # OSError's own __str__ would add errno noise
        return f"{self.path}: {self.problem}"


class DegenerateError(PointlocError, ValueError):
    """The input is of the right shape but geometrically degenerate (collinear, repeated...)."""


class DeviceError(PointlocError):
    """A hardware device (RealSense camera, NXT brick) was asked for and is not there."""


class DatasetError(PointlocError, KeyError):
    """A dataset name is unknown, or a dataset's files do not match its manifest."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0]) if self.args else ""
