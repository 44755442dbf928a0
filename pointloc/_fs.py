"""Output files and folders (geometry core): check before the work, write atomically.

Every command that writes something checks first, with :func:`check_output_file` or
:func:`check_output_dir`, that the path can be written -- it is not a folder where a file is
wanted (or the reverse), its folder exists or can be made, and a probe file can be created
there -- so a read-only folder fails in one line *before* minutes of work, not after. Files are
then written with :func:`atomic_write_bytes` (a temporary file in the same folder, renamed into
place), so an interrupted write never leaves half a file. :func:`folder_lock` keeps two
processes from writing into the same output folder at once.
"""
from __future__ import annotations

import errno
import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from .errors import DataFileError

__all__ = [
    "atomic_write_bytes",
    "atomic_write_text",
    "check_output_file",
    "check_output_dir",
    "folder_lock",
]

PathLike = str | os.PathLike[str]


def _why(e: OSError) -> str:
    return e.strerror or e.__class__.__name__


def _probe(folder: Path, what: str) -> None:
    """Create and delete a file in ``folder`` (an existing folder); DataFileError if refused."""
    try:
        fd, name = tempfile.mkstemp(prefix=".pointloc-probe-", dir=folder)
    except OSError as e:
        raise DataFileError(folder, f"cannot write {what} here ({_why(e)})") from None
    os.close(fd)
    os.unlink(name)


def _nearest_existing(p: Path) -> Path:
    q = p
    while not q.exists() and q != q.parent:
        q = q.parent
    return q


def check_output_dir(path: PathLike, what: str = "output") -> Path:
    """Check that the folder ``path`` can receive files, before any work is done.

    The folder need not exist (nothing is created): its nearest existing ancestor must be a
    folder one can write into.

    Raises
    ------
    DataFileError
        Naming ``path``: it is a file, a parent is a file, or the folder is not writable.
    """
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise DataFileError(p, f"{what} must be a folder, but this is a file")
    base = _nearest_existing(p)
    if not base.is_dir():
        raise DataFileError(p, f"cannot make the {what} folder: {base} is a file")
    _probe(base, what)
    return p


def check_output_file(path: PathLike, what: str = "output") -> Path:
    """Check that the file ``path`` can be written (created or replaced), before any work.

    Raises
    ------
    DataFileError
        Naming ``path``: it names a folder (or ends with a separator), a parent is a file, or
        the folder is not writable.
    """
    text = os.fspath(path)
    p = Path(text)
    if text.endswith(("/", os.sep)) or p.is_dir():
        raise DataFileError(p, f"{what} must be a file name, but this is a folder")
    if p.exists() and not os.access(p, os.W_OK):
        raise DataFileError(p, f"cannot replace {what}: the file is read-only")
    check_output_dir(p.parent, what)
    return p


def atomic_write_bytes(path: PathLike, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (temporary file in the same folder, then rename).

    Raises
    ------
    DataFileError
        Naming ``path`` when the folder cannot be made or the file cannot be written.
    """
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with open(tmp, "wb") as f:
            f.write(data)
        os.replace(tmp, path)
    except OSError as e:
        raise DataFileError(path, f"cannot write ({_why(e)})") from None
    finally:
        if tmp.exists():
            tmp.unlink()


def atomic_write_text(path: PathLike, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically (see :func:`atomic_write_bytes`)."""
    atomic_write_bytes(path, text.encode("utf-8"))


@contextmanager
def folder_lock(folder: PathLike, wait: bool = False) -> Iterator[Path]:
    """Hold an exclusive lock on ``folder`` (created) for the ``with`` block.

    The lock is ``fcntl.flock`` on ``folder/.pointloc.lock``; the system releases it when the
    process ends, however it ends, so a crashed run never leaves a stale lock.

    Parameters
    ----------
    folder : path-like
        The output folder.
    wait : bool
        Wait for the other process to finish instead of refusing.

    Raises
    ------
    DataFileError
        When another process holds the lock (and ``wait`` is False).
    """
    import fcntl

    p = Path(folder)
    try:
        p.mkdir(parents=True, exist_ok=True)
        fd = os.open(p / ".pointloc.lock", os.O_RDWR | os.O_CREAT, 0o644)
    except OSError as e:
        raise DataFileError(p, f"cannot lock the folder ({_why(e)})") from None
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | (0 if wait else fcntl.LOCK_NB))
        except OSError as e:
            if e.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                raise DataFileError(p, "another pointloc process is writing into this folder; "
                                       "wait for it to finish") from None
            raise DataFileError(p, f"cannot lock the folder ({_why(e)})") from None
        yield p
    finally:
        os.close(fd)
