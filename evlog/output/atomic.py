"""Atomic outputs: write under a temporary name beside the target, then rename.

A run that fails or is interrupted leaves no partial output behind: the temporary
folder goes, and an existing target is untouched unless the new one is complete.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from evlog.errors import OutputError

__all__ = ["atomic_output"]


@contextmanager
def atomic_output(target: Path, *, force: bool) -> Iterator[Path]:
    """A temporary path to write ``target`` at; it becomes ``target`` on success.

    The temporary path has ``target``'s name, inside a hidden folder beside it (so a
    bag folder's files are named after ``target``). An existing ``target`` is an
    error unless ``force``, and is then replaced only once the new one is complete.
    On any failure (an exception, Ctrl-C) the temporary folder goes and ``target`` is
    left as it was.
    """
    target = Path(target)
    if (target.exists() or target.is_symlink()) and not force:
        raise OutputError(f"{target} exists already (use --force to replace it)")
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        scratch = Path(
            tempfile.mkdtemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
        )
    except OSError as err:
        raise OutputError(f"{target}: cannot write here: {err.strerror}") from err
    try:
        yield scratch / target.name
        if target.is_dir() and not target.is_symlink():
            # A folder cannot be replaced by a rename: move the old one aside first.
            os.replace(target, scratch / f"{target.name}.old")
        os.replace(scratch / target.name, target)
    except OSError as err:
        raise OutputError(f"{target}: cannot write: {err.strerror}") from err
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
