"""Atomic outputs: written under temporary names beside the targets, put in place together.

What a failure, a signal or SIGKILL leaves: docs/robustness.md#outputs-the-commit.
"""

from __future__ import annotations

import io
import logging
import os
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Final, Literal, NamedTuple, overload

from evlog.errors import ConfigError, OutputError
from evlog.interrupts import deferred
from evlog.output import _commit
from evlog.output._commit import Scratch, exists_already

__all__ = [
    "Input",
    "OutputFile",
    "OutputSet",
    "ReplacesInputError",
    "atomic_output",
    "atomic_outputs",
    "open_output",
    "refuse_replacing_inputs",
]

_EVEN_WITH_FORCE: Final = "no output replaces an input, even with --force"
_log = logging.getLogger(__name__)


class Input(NamedTuple):
    """A file the command reads or was made from, and what it is to the command.

    ``role`` names it in the error of an output that would replace it: ``the config
    file``, ``the recording out/run.mcap was made from``.
    """

    path: Path
    role: str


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


def refuse_replacing_inputs(target: Path, inputs: Iterable[Path | Input]) -> None:
    """Raise :class:`ReplacesInputError` when writing ``target`` would harm an input.

    ``target`` is refused when it is one of ``inputs`` (the same path, a symbolic
    link to it, or a hard link: the same device and inode), lies inside an input (a
    bag folder), or is a folder holding an input (replacing it deletes the input).
    An :class:`Input` is named by its role.
    """
    target = Path(target)
    own = _identity(target)
    around = _folders_holding(target)
    for given in inputs:
        source, role = (given.path, given.role) if isinstance(given, Input) else (given, None)
        source = Path(source)
        identity = _identity(source)
        if identity is None:
            continue
        what = f"the input {source}" if role is None else f"{role} ({source})"
        if own == identity:
            raise ReplacesInputError(
                f"{target} is {_how_same(target, source, role)}: {_EVEN_WITH_FORCE}"
            )
        if identity in around:
            raise ReplacesInputError(
                f"{target} lies inside {what}: no output is written into an input, even "
                "with --force"
            )
        holders = _folders_holding(source) | _folders_holding(Path(os.path.realpath(source)))
        if own is not None and own in holders:
            raise ReplacesInputError(f"{target} holds {what}: {_EVEN_WITH_FORCE}")


def _how_same(target: Path, source: Path, role: str | None) -> str:
    """How ``target`` is the file ``source``: literally, through a link, or a hard link."""
    if os.path.abspath(target) == os.path.abspath(source):
        return "an input of this command" if role is None else role
    what = f"the input {source}" if role is None else f"{role} ({source})"
    if os.path.realpath(target) == os.path.realpath(source):
        return f"{what} (through a symbolic link)"
    return f"{what} (a hard link to the same file)"


def _cannot_write(name: Path, err: OSError) -> OutputError:
    return OutputError(f"{name}: cannot write: {err.strerror or err}")


class OutputSet:
    """The outputs of one :func:`atomic_outputs`: a temporary path per target.

    Ask :meth:`path` for each output before writing it; all of them are put in place
    together when the ``with`` block ends without an error.
    """

    def __init__(self, *, force: bool, inputs: Iterable[Path | Input]) -> None:
        self._force = force
        self._inputs = tuple(inputs)
        self._scratch: dict[str, Scratch] = {}
        """A target's folder (absolute) -> its scratch folder, in the order made."""
        self._made: list[list[Path]] = []
        """The folders made for each scratch folder, deepest first."""
        self._targets: dict[Path, Path | None] = {}
        """Target -> its temporary path (None: it goes), in the order given."""
        self._committed = False
        self._discarded = False
        self.current: Path | None = None
        """The target handed out last: the one an ``OSError`` in the block is blamed on."""
        self.notes: list[str] = []
        """What was found beside the targets: temporary folders earlier runs left."""

    @property
    def targets(self) -> list[Path]:
        """The targets handed out so far, in order."""
        return [t for t, scratch in self._targets.items() if scratch is not None]

    def path(self, target: Path) -> Path:
        """A temporary path to write ``target`` at; it becomes ``target`` on success.

        The temporary path has ``target``'s name, inside a hidden folder beside it (so
        a bag folder's files are named after ``target``). What an earlier run killed
        there left is cleared first (:meth:`notes` say what).

        Raises:
            ReplacesInputError: ``target`` is, holds or lies inside one of the inputs.
            OutputError: ``target`` exists (without ``force``), or its folder cannot be
                made or written.

        """
        target = Path(target)
        self._check(target)
        assert target not in self._targets, f"{target} handed out twice"
        scratch = self._folder(target).path / target.name
        self._targets[target] = scratch
        self.current = target
        return scratch

    def remove(self, target: Path) -> None:
        """Remove ``target``, if it exists, when the outputs are put in place.

        For a file an earlier run left among this one's (a table this run does not
        write): it needs ``force`` as a replaced output does, and comes back if the
        outputs are not put in place.
        """
        target = Path(target)
        if not os.path.lexists(target) and not any(_commit.leftovers(target)):
            return
        self._check(target)
        if os.path.lexists(target):
            self._folder(target)
            self._targets.setdefault(target, None)

    def _check(self, target: Path) -> None:
        refuse_replacing_inputs(target, self._inputs)
        self._clear_leftovers(target)
        if os.path.lexists(target) and not self._force:
            raise exists_already(target)

    def _clear_leftovers(self, target: Path) -> None:
        """Deal with the scratch folders earlier runs left for ``target`` (:func:`recover`)."""
        ours = {os.path.abspath(s.path) for s in self._scratch.values()}
        for leftover in _commit.leftovers(target):
            if os.path.abspath(leftover.path) in ours:
                continue
            note = _commit.recover(leftover)
            if note is not None and note not in self.notes:
                _log.debug("%s", note)
                self.notes.append(note)

    def _folder(self, target: Path) -> Scratch:
        key = os.path.abspath(target.parent)
        found = self._scratch.get(key)
        if found is not None:
            return found
        made = _missing_folders(target.parent)
        # a signal waits until the folder is made and known here, so that whatever
        # stops the run removes it (else a SIGTERM just after its making left it)
        with deferred():
            try:
                target.parent.mkdir(parents=True, exist_ok=True)
                found = Scratch(target.parent, target.name)
            except OSError as err:
                _remove_folders(made)
                blocker = next((p for p in target.parents if p.exists() and not p.is_dir()), None)
                why = f"{blocker} is a file, not a folder" if blocker is not None else err.strerror
                raise OutputError(f"{target}: cannot write here: {why}") from err
            self._made.append(made)
            self._scratch[key] = found
        return found

    def _commit(self) -> None:
        """Put every target in place, or none (:func:`evlog.output._commit.commit`).

        SIGINT and SIGTERM wait meanwhile (:func:`~evlog.interrupts.deferred`); if one
        came, the commit is undone, so that an interrupt never leaves some of the
        outputs in place, then it is raised.
        """
        planned = list(self._targets.items())
        if not planned:
            self._committed = True
            return
        scratch_of = {t: self._scratch[os.path.abspath(t.parent)].path for t, _ in planned}
        folders = list(dict.fromkeys(scratch_of.values()))
        undone = False
        with _commit.folder_locks([t.parent for t, _ in planned]), deferred() as interrupted:
            if interrupted():
                undone = True
            else:
                moves = _commit.commit(planned, scratch_of, force=self._force)
                if interrupted():
                    _commit.abandon(moves, folders)
                    undone = True
                else:
                    _commit.committed(folders)
                    self._committed = True
        if undone:  # the signal's handler did not raise: stop all the same
            raise KeyboardInterrupt

    def _discard(self) -> None:
        """Remove the scratch folders; without a commit, the folders made for them too."""
        if self._discarded:
            return
        self._discarded = True
        for scratch in self._scratch.values():
            scratch.close()
        if not self._committed:  # the folders made last first: they may lie in earlier ones
            for made in reversed(self._made):
                _remove_folders(made)


def _remove_folders(made: list[Path]) -> None:
    for folder in made:  # deepest first; a folder something else was put in stays
        try:
            folder.rmdir()
        except OSError:
            break


@contextmanager
def atomic_outputs(*, force: bool, inputs: Iterable[Path | Input] = ()) -> Iterator[OutputSet]:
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
        outputs._commit()
    finally:
        outputs._discard()


@contextmanager
def atomic_output(
    target: Path, *, force: bool, inputs: Iterable[Path | Input] = ()
) -> Iterator[Path]:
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

    Write failures (a full disk, a quota, a file size limit, a read-only file system) become
    an :class:`~evlog.errors.OutputError` that names the output: exactly for streams opened
    here (whichever thread writes), else as the target last handed out by the
    :func:`atomic_outputs` around the failing writer.
    """
    buffered = io.BufferedWriter(OutputFile(path, name))
    if text:
        return io.TextIOWrapper(buffered, encoding="utf-8", newline="")
    return buffered
