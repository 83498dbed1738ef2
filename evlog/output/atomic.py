"""Atomic outputs: write under a temporary name beside the target, then rename.

A run that fails or is interrupted leaves no partial output behind: the temporary
folder goes, and an existing target is untouched unless the new one is complete.

Write failures (a full disk, a quota, a file size limit, a read-only file system)
become an :class:`~evlog.errors.OutputError` that names the output: exactly, for
streams opened with :func:`open_output` (whichever thread writes), else as the
target of the innermost :func:`atomic_output` around the failing writer.
"""

from __future__ import annotations

import io
import os
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Literal, overload

from evlog.errors import OutputError

__all__ = ["atomic_output", "open_output"]


def _cannot_write(name: Path, err: OSError) -> OutputError:
    return OutputError(f"{name}: cannot write: {err.strerror or err}")


@contextmanager
def atomic_output(target: Path, *, force: bool) -> Iterator[Path]:
    """A temporary path to write ``target`` at; it becomes ``target`` on success.

    The temporary path has ``target``'s name, inside a hidden folder beside it (so a
    bag folder's files are named after ``target``). An existing ``target`` is an
    error unless ``force``, and is then replaced only once the new one is complete.
    On any failure (an exception, Ctrl-C, SIGTERM) the temporary folder goes and
    ``target`` is left as it was. An ``OSError`` inside (a full disk) is an
    :class:`OutputError` naming ``target``.
    """
    target = Path(target)
    if (target.exists() or target.is_symlink()) and not force:
        raise OutputError(f"{target} exists already (use --force to replace it)")
    made = _missing_folders(target.parent)
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        scratch = Path(
            tempfile.mkdtemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
        )
    except OSError as err:
        blocker = next((p for p in target.parents if p.exists() and not p.is_dir()), None)
        why = f"{blocker} is a file, not a folder" if blocker is not None else err.strerror
        raise OutputError(f"{target}: cannot write here: {why}") from err
    done = False
    try:
        yield scratch / target.name
        if target.is_dir() and not target.is_symlink():
            # A folder cannot be replaced by a rename: move the old one aside first.
            os.replace(target, scratch / f"{target.name}.old")
        os.replace(scratch / target.name, target)
        done = True
    except OSError as err:
        raise _cannot_write(target, err) from err
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
        if not done:
            for folder in made:  # the folders made for the output go with it, if empty
                try:
                    folder.rmdir()
                except OSError:
                    break


def _missing_folders(folder: Path) -> list[Path]:
    """``folder`` and its ancestors that do not exist yet, deepest first."""
    missing = []
    while not folder.exists() and folder != folder.parent:
        missing.append(folder)
        folder = folder.parent
    return missing


class _OutputFile(io.FileIO):
    """A file opened for writing whose write failures name the output."""

    def __init__(self, path: Path, name: Path) -> None:
        try:
            super().__init__(path, "w")
        except OSError as err:
            raise _cannot_write(name, err) from err
        self.output_name = name

    def write(self, data: object, /) -> int:
        try:
            return super().write(data)  # type: ignore[arg-type]
        except OSError as err:
            raise _cannot_write(self.output_name, err) from err

    def close(self) -> None:
        try:
            super().close()
        except OSError as err:
            raise _cannot_write(self.output_name, err) from err


@overload
def open_output(path: Path, name: Path, *, text: Literal[False] = ...) -> IO[bytes]: ...
@overload
def open_output(path: Path, name: Path, *, text: Literal[True]) -> IO[str]: ...
def open_output(path: Path, name: Path, *, text: bool = False) -> IO[bytes] | IO[str]:
    """Open ``path`` (a temporary one) for writing the output called ``name``.

    Binary and buffered; ``text``: UTF-8 text with ``\\n`` kept as is (for CSV). Any
    ``OSError`` while opening, writing or closing becomes an :class:`OutputError`
    naming ``name``, whichever thread writes.
    """
    buffered = io.BufferedWriter(_OutputFile(path, name))
    if text:
        return io.TextIOWrapper(buffered, encoding="utf-8", newline="")
    return buffered
