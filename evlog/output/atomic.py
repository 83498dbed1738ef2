"""Atomic outputs: write under temporary names beside the targets, then rename.

A command that fails or is interrupted leaves no partial output behind: the
temporary folders go, and an existing target is untouched unless the new one is
complete. :func:`atomic_outputs` puts several outputs in place together (an export's
pictures, a run and its CSV tables): all of them once all are complete, or none, the
files that were there before kept. :func:`atomic_output` is the one-file case.

No output replaces one of the command's inputs, whatever ``force`` says: given the
inputs, every target is checked by :func:`refuse_replacing_inputs`, which compares
files by identity (device and inode, after following symbolic links), so a link to
an input, a hard link or a folder holding an input count too.

Write failures (a full disk, a quota, a file size limit, a read-only file system)
become an :class:`~evlog.errors.OutputError` that names the output: exactly, for
streams opened with :func:`open_output` (whichever thread writes), else as the
target last handed out by the :func:`atomic_outputs` around the failing writer.
"""

from __future__ import annotations

import io
import os
import shutil
import signal
import tempfile
import threading
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from types import FrameType
from typing import IO, Final, Literal, overload

from evlog.errors import ConfigError, OutputError

__all__ = [
    "OutputFile",
    "OutputSet",
    "ReplacesInputError",
    "atomic_output",
    "atomic_outputs",
    "open_output",
    "refuse_replacing_inputs",
]

_EVEN_WITH_FORCE: Final = "no output replaces an input, even with --force"
_DEFERRED: Final = (signal.SIGINT, signal.SIGTERM)
"""The signals that wait while outputs are put in place."""


class ReplacesInputError(ConfigError, OutputError):
    """An output that would replace (or be written inside) one of the command's inputs.

    A usage error (exit 2): the same command line would fail again.
    """


def _identity(path: Path) -> tuple[int, int] | None:
    """``(st_dev, st_ino)`` of what ``path`` names (links followed), or None."""
    try:
        status = path.stat()
    except (OSError, ValueError):
        return None
    return status.st_dev, status.st_ino


def _folders_holding(path: Path) -> set[tuple[int, int]]:
    """The identities of the folders ``path``'s entry lies in (links followed), up to ``/``."""
    try:
        folder = Path(os.path.realpath(path.parent))
    except (OSError, ValueError):
        return set()
    found = (_identity(f) for f in (folder, *folder.parents))
    return {identity for identity in found if identity is not None}


def refuse_replacing_inputs(target: Path, inputs: Iterable[Path]) -> None:
    """Raise :class:`ReplacesInputError` when writing ``target`` would harm an input.

    ``target`` is refused when it is one of ``inputs`` (the same path, a symbolic
    link to it, or a hard link: the same device and inode), lies inside an input (a
    bag folder), or is a folder holding an input (replacing it deletes the input).
    """
    target = Path(target)
    own = _identity(target)
    around = _folders_holding(target)
    for source in map(Path, inputs):
        identity = _identity(source)
        if identity is None:
            continue
        if own == identity:
            raise ReplacesInputError(f"{target} is {_how_same(target, source)}: {_EVEN_WITH_FORCE}")
        if identity in around:
            raise ReplacesInputError(
                f"{target} lies inside the input {source}: no output is written into an "
                "input, even with --force"
            )
        holders = _folders_holding(source) | _folders_holding(Path(os.path.realpath(source)))
        if own is not None and own in holders:
            raise ReplacesInputError(f"{target} holds the input {source}: {_EVEN_WITH_FORCE}")


def _how_same(target: Path, source: Path) -> str:
    """How ``target`` is the file ``source``: literally, through a link, or a hard link."""
    if os.path.abspath(target) == os.path.abspath(source):
        return "an input of this command"
    if os.path.realpath(target) == os.path.realpath(source):
        return f"the input {source} (through a symbolic link)"
    return f"the input {source} (a hard link to the same file)"


def _cannot_write(name: Path, err: OSError) -> OutputError:
    return OutputError(f"{name}: cannot write: {err.strerror or err}")


@dataclass(slots=True)
class _Folder:
    """Where the outputs of one folder are written before they are put in place."""

    scratch: Path
    """A hidden temporary folder beside the targets."""
    made: list[Path] = field(default_factory=list)
    """The folders made for the outputs, deepest first: they go if nothing is put in place."""
    aside: Path | None = None
    """Inside ``scratch``: where the old versions of the targets wait during the commit."""


class OutputSet:
    """The outputs of one :func:`atomic_outputs`: a temporary path per target.

    Ask :meth:`path` for each output before writing it; all of them are put in place
    together when the ``with`` block ends without an error.
    """

    def __init__(self, *, force: bool, inputs: Iterable[Path]) -> None:
        self._force = force
        self._inputs = tuple(Path(p) for p in inputs)
        self._folders: dict[str, _Folder] = {}
        self._targets: dict[Path, Path] = {}
        """Target -> its temporary path, in the order given."""
        self._committed = False
        self._discarded = False
        self.current: Path | None = None
        """The target handed out last: the one an ``OSError`` in the block is blamed on."""

    @property
    def targets(self) -> list[Path]:
        """The targets handed out so far, in order."""
        return list(self._targets)

    def path(self, target: Path) -> Path:
        """A temporary path to write ``target`` at; it becomes ``target`` on success.

        The temporary path has ``target``'s name, inside a hidden folder beside it (so
        a bag folder's files are named after ``target``).

        Raises:
            ReplacesInputError: ``target`` is, holds or lies inside one of the inputs.
            OutputError: ``target`` exists (without ``force``), or its folder cannot be
                made or written.

        """
        target = Path(target)
        refuse_replacing_inputs(target, self._inputs)
        if (target.exists() or target.is_symlink()) and not self._force:
            raise OutputError(f"{target} exists already (use --force to replace it)")
        assert target not in self._targets, f"{target} handed out twice"
        scratch = self._folder(target).scratch / target.name
        self._targets[target] = scratch
        self.current = target
        return scratch

    def _folder(self, target: Path) -> _Folder:
        key = os.path.abspath(target.parent)
        found = self._folders.get(key)
        if found is not None:
            return found
        made = _missing_folders(target.parent)
        try:
            target.parent.mkdir(parents=True, exist_ok=True)
            scratch = Path(
                tempfile.mkdtemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
            )
        except OSError as err:
            _remove_folders(made)
            blocker = next((p for p in target.parents if p.exists() and not p.is_dir()), None)
            why = f"{blocker} is a file, not a folder" if blocker is not None else err.strerror
            raise OutputError(f"{target}: cannot write here: {why}") from err
        self._folders[key] = found = _Folder(scratch, made)
        return found

    def _commit(self, interrupted: Callable[[], bool]) -> None:
        """Put every target in place, or none: the old files come back on a failure.

        ``interrupted``: whether SIGINT or SIGTERM came meanwhile (they are deferred
        by :func:`_signals_deferred`); then the old files are put back, so that an
        interrupt never leaves some of the outputs in place. Each move is noted
        before it is made, and undoing looks at what is where, so that an exception
        between any two steps is undone too.
        """
        if interrupted():
            return
        moves: list[_Move] = []
        try:
            for target, scratch in self._targets.items():
                self.current = target
                move = _Move(target, scratch, None)
                if os.path.lexists(target):
                    move = _Move(target, scratch, self._aside(target) / target.name)
                moves.append(move)
                if move.old is not None:
                    os.replace(target, move.old)
                os.replace(scratch, target)
        except BaseException:
            _put_back(moves)
            raise
        if interrupted():
            _put_back(moves)
            return
        self._committed = True

    def _aside(self, target: Path) -> Path:
        """The folder the old version of ``target`` waits in (inside its scratch folder)."""
        folder = self._folders[os.path.abspath(target.parent)]
        if folder.aside is None:
            folder.aside = Path(tempfile.mkdtemp(prefix=".old.", dir=folder.scratch))
        return folder.aside

    def _discard(self) -> None:
        """Remove the scratch folders; without a commit, the folders made for them too."""
        if self._discarded:
            return
        self._discarded = True
        for folder in self._folders.values():
            shutil.rmtree(folder.scratch, ignore_errors=True)
        if not self._committed:  # the folders made last first: they may lie in earlier ones
            for folder in reversed(self._folders.values()):
                _remove_folders(folder.made)


@dataclass(frozen=True, slots=True)
class _Move:
    """One target put in place: its new version's temporary path, where the old one goes."""

    target: Path
    scratch: Path
    old: Path | None


def _put_back(moves: list[_Move]) -> None:
    """Undo a partial commit: remove the new outputs, return the old ones."""
    for move in reversed(moves):
        try:
            # the new one is in place once it left its temporary path
            if not os.path.lexists(move.scratch) and os.path.lexists(move.target):
                _remove(move.target)
            if move.old is not None and os.path.lexists(move.old):
                os.replace(move.old, move.target)
        except OSError:
            continue


def _remove(path: Path) -> None:
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path)
    else:
        path.unlink()


def _remove_folders(made: list[Path]) -> None:
    for folder in made:  # deepest first; a folder something else was put in stays
        try:
            folder.rmdir()
        except OSError:
            break


@contextmanager
def _signals_deferred() -> Iterator[Callable[[], bool]]:
    """Within the block SIGINT and SIGTERM only are noted; the function says whether one came.

    Python runs signal handlers in the main thread, whichever thread the signal was
    delivered to, so swapping the handlers there defers them all. When the block
    ends the handlers come back and the one of the signal that came runs (raising
    ``KeyboardInterrupt`` or :class:`~evlog.interrupts.Terminated`). Outside the main
    thread nothing is deferred.
    """
    if threading.current_thread() is not threading.main_thread():
        yield lambda: False
        return
    came: list[signal.Signals] = []

    def note(signum: int, frame: FrameType | None) -> None:
        came.append(signal.Signals(signum))

    previous = {signum: signal.signal(signum, note) for signum in _DEFERRED}
    try:
        yield lambda: bool(came)
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler if handler is not None else signal.SIG_DFL)
    if came:
        handler = previous[came[0]]
        if callable(handler):
            handler(came[0], None)
        raise KeyboardInterrupt  # the handler did not raise: stop all the same


@contextmanager
def atomic_outputs(*, force: bool, inputs: Iterable[Path] = ()) -> Iterator[OutputSet]:
    """Several outputs written under temporary names, put in place together.

    Within the block, :meth:`OutputSet.path` gives the temporary path of each target.
    When the block ends, every target is put in place at once (an existing one is
    replaced only then, and only with ``force``). On any failure (an exception,
    Ctrl-C, SIGTERM) the temporary files go and the targets are left as they were. An
    ``OSError`` inside (a full disk) is an :class:`OutputError` naming the target
    handed out last. ``inputs``: the files the command reads, which no target may
    replace (:func:`refuse_replacing_inputs`).
    """
    outputs = OutputSet(force=force, inputs=inputs)
    try:
        try:
            yield outputs
        except OSError as err:
            if outputs.current is None:
                raise
            raise _cannot_write(outputs.current, err) from err
        with _signals_deferred() as interrupted:
            try:
                outputs._commit(interrupted)
            except OSError as err:
                raise _cannot_write(outputs.current or Path(), err) from err
            finally:
                outputs._discard()
    finally:
        outputs._discard()


@contextmanager
def atomic_output(target: Path, *, force: bool, inputs: Iterable[Path] = ()) -> Iterator[Path]:
    """A temporary path to write ``target`` at; it becomes ``target`` on success.

    :func:`atomic_outputs` with one output: an existing ``target`` is an error unless
    ``force``, and is then replaced only once the new one is complete; on any failure
    ``target`` is left as it was; ``target`` may not replace one of ``inputs``.
    """
    with atomic_outputs(force=force, inputs=inputs) as outputs:
        yield outputs.path(target)


def _missing_folders(folder: Path) -> list[Path]:
    """``folder`` and its ancestors that do not exist yet, deepest first."""
    missing = []
    while not folder.exists() and folder != folder.parent:
        missing.append(folder)
        folder = folder.parent
    return missing


class OutputFile(io.FileIO):
    """A file opened for writing whose write failures name the output.

    Every output is written through it (:func:`open_output`): an ``OSError`` of the
    file beneath (``super()``) becomes an :class:`~evlog.errors.OutputError` naming it.
    """

    def __init__(self, path: Path, name: Path) -> None:
        try:
            super().__init__(path, "w")
        except OSError as err:
            raise _cannot_write(name, err) from err
        self.output_name = name

    def write(self, data: object, /) -> int:
        """Write ``data``; a failure is an :class:`~evlog.errors.OutputError` naming the output."""
        try:
            return super().write(data)  # type: ignore[arg-type]
        except OSError as err:
            raise _cannot_write(self.output_name, err) from err

    def close(self) -> None:
        """Close the file; a failure is an :class:`~evlog.errors.OutputError` naming the output."""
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
    buffered = io.BufferedWriter(OutputFile(path, name))
    if text:
        return io.TextIOWrapper(buffered, encoding="utf-8", newline="")
    return buffered
