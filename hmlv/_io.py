"""The one atomic writer of hmlv: every output file goes through here.

A file is written to a temporary sibling in the target's own folder and renamed
over the target only once it is complete, so a failed or interrupted run leaves
either the old file or none, never a half-written one.  Failures (the target is a
folder, the folder is missing or read-only, the disk or ``ulimit -f`` is full)
become :class:`hmlv.errors.InputError` with exit status 2.
"""

from __future__ import annotations

import contextlib
import errno
import os
import tempfile
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import IO

from hmlv.errors import InputError

__all__ = ["atomic_output", "write_text", "write_bytes", "write_lines", "check_writable",
           "LineLog"]


def _describe(error: OSError) -> str:
    if error.errno == errno.EFBIG:
        return "file too large (a file-size limit stopped the write)"
    if error.errno == errno.ENOSPC:
        return "no space left on the device"
    return error.strerror or str(error)


def check_writable(path: str | os.PathLike, what: str = "output file") -> Path:
    """Fail early, before any work, when ``path`` cannot be an output file.

    Parameters
    ----------
    path : str or os.PathLike
        The output file's path.
    what : str
        How the error names the file (``"result file"``, ``"JSON file"``...).

    Returns
    -------
    pathlib.Path
        ``path`` as a Path.

    Raises
    ------
    InputError
        The path is a folder, or its folder does not exist or is not writable.
    """
    target = Path(path)
    if target.is_dir():
        raise InputError(f"cannot write {what} '{path}': it is a folder")
    directory = target.parent if str(target.parent) else Path(".")
    if not directory.is_dir():
        raise InputError(f"cannot write {what} '{path}': folder '{directory}' does not exist")
    if not os.access(directory, os.W_OK | os.X_OK):
        raise InputError(f"cannot write {what} '{path}': folder '{directory}' is not writable")
    return target


@contextlib.contextmanager
def atomic_output(path: str | os.PathLike, mode: str = "w", *, what: str = "output file",
                  encoding: str | None = "utf-8", newline: str | None = None
                  ) -> Iterator[IO]:
    """Open a temporary sibling of ``path`` for writing; rename it over ``path`` on success.

    Parameters
    ----------
    path : str or os.PathLike
        The file to create or replace.
    mode : {"w", "wb"}
        Text or binary.
    what : str
        How an error names the file.
    encoding, newline : str, optional
        As for :func:`open` (text mode only).

    Yields
    ------
    file object
        Write the whole content to it.  If the ``with`` body raises, the temporary
        file is removed and ``path`` is left as it was.

    Raises
    ------
    InputError
        The file cannot be created, written or renamed into place.
    """
    if mode not in ("w", "wb"):
        raise ValueError(f"atomic_output mode must be 'w' or 'wb', not {mode!r}")
    target = check_writable(path, what)
    directory = target.parent if str(target.parent) else Path(".")
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=directory)
    except OSError as error:
        raise InputError(f"cannot write {what} '{path}': {_describe(error)}") from None
    try:
        if mode == "wb":
            handle = os.fdopen(fd, "wb")
        else:
            handle = os.fdopen(fd, "w", encoding=encoding, newline=newline)
        with handle:
            yield handle
        os.chmod(tmp, 0o644)
        os.replace(tmp, target)
    except OSError as error:
        _remove(tmp)
        raise InputError(f"cannot write {what} '{path}': {_describe(error)}") from None
    except BaseException:
        _remove(tmp)
        raise


def _remove(tmp: str) -> None:
    with contextlib.suppress(OSError):
        os.unlink(tmp)


def write_text(path: str | os.PathLike, text: str, *, what: str = "output file") -> None:
    """Write ``text`` to ``path`` atomically (see :func:`atomic_output`)."""
    with atomic_output(path, "w", what=what) as handle:
        handle.write(text)


def write_bytes(path: str | os.PathLike, data: bytes, *, what: str = "output file") -> None:
    """Write ``data`` to ``path`` atomically (see :func:`atomic_output`)."""
    with atomic_output(path, "wb", what=what) as handle:
        handle.write(data)


def write_lines(path: str | os.PathLike, lines: Iterable[str], *,
                what: str = "output file") -> None:
    """Write ``lines``, one per line with a final newline, to ``path`` atomically."""
    with atomic_output(path, "w", what=what) as handle:
        for line in lines:
            handle.write(line)
            handle.write("\n")


class LineLog:
    """An append-only log of whole lines that survives a kill (``hmlv detect --jsonl``).

    Each :meth:`append` writes one complete line with a single ``write`` on a file
    opened for appending, then flushes it to the disk (``fsync``): a line is either
    all there or, if the run died during the write, a torn last line without its
    newline.  Opening with ``resume=True`` reads the complete lines (:attr:`lines`)
    and cuts such a torn tail off; ``resume=False`` starts the log empty (an existing
    file is replaced through :func:`write_text`).

    Parameters
    ----------
    path : str or os.PathLike
    resume : bool
    what : str
        How an error names the file.

    Raises
    ------
    InputError
        The file cannot be created, read or written.
    """

    def __init__(self, path: str | os.PathLike, resume: bool = False, *,
                 what: str = "log file") -> None:
        self.path = check_writable(path, what)
        self.what = what
        self.lines: list[str] = []
        try:
            if resume and self.path.is_file():
                data = self.path.read_bytes()
                whole = data[: data.rfind(b"\n") + 1]
                self.lines = whole.decode("utf-8", errors="replace").splitlines()
                if len(whole) != len(data):
                    os.truncate(self.path, len(whole))
            else:
                write_text(self.path, "", what=what)
            self._fd = os.open(self.path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
        except OSError as error:
            raise InputError(f"cannot write {what} '{path}': {_describe(error)}") from None

    def append(self, line: str) -> None:
        """Write ``line`` and a newline at the end of the log, durably."""
        data = (line.rstrip("\n") + "\n").encode("utf-8")
        try:
            written = os.write(self._fd, data)
            while written < len(data):
                written += os.write(self._fd, data[written:])
            os.fsync(self._fd)
        except OSError as error:
            raise InputError(f"cannot write {self.what} '{self.path}': "
                             f"{_describe(error)}") from None

    def close(self) -> None:
        """Close the log."""
        if self._fd >= 0:
            os.close(self._fd)
            self._fd = -1

    def __enter__(self) -> LineLog:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
