"""Putting outputs in place so that a SIGKILL at any instant loses nothing.

The scratch folders beside the targets, their owners, the journal of a commit and
its recovery by the next run: docs/robustness.md ("Outputs: the commit").
"""

from __future__ import annotations

import contextlib
import ctypes
import errno
import fcntl
import json
import os
import shutil
import socket
import sys
import tempfile
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Final

from evlog.errors import OutputError

__all__ = [
    "Leftover",
    "Move",
    "Scratch",
    "abandon",
    "commit",
    "committed",
    "exists_already",
    "folder_locks",
    "leftovers",
    "recover",
    "remove",
    "rollback",
]

OWNER: Final = "owner.json"
"""In each scratch folder: who writes there (pid, host), locked while it lives."""
JOURNAL: Final = "journal.json"
"""In each scratch folder while its commit runs: every move of the commit."""
OLD: Final = ".old"
"""In a scratch folder: where the old versions of its targets wait during the commit."""
_NO_HARD_LINKS: Final = {errno.EPERM, errno.EOPNOTSUPP, errno.ENOTSUP, errno.EMLINK, errno.ENOSYS}
"""What link(2) says on a file system without hard links (vfat, some FUSE ones)."""
_RENAME_NOREPLACE: Final = 1


def exists_already(target: Path) -> OutputError:
    return OutputError(f"{target} exists already (use --force to replace it)")


Fingerprint = tuple[int, int, int, int]
"""``(st_dev, st_ino, st_size, st_mtime_ns)`` of a file or folder, links not followed."""


def fingerprint(path: Path) -> Fingerprint | None:
    """What identifies the file or folder at ``path`` (not following a link), or None."""
    try:
        status = os.lstat(path)
    except OSError:
        return None
    if os.path.isdir(path) and not os.path.islink(path):  # its size and time change with it
        return status.st_dev, status.st_ino, 0, 0
    return status.st_dev, status.st_ino, status.st_size, status.st_mtime_ns


class Scratch:
    """A hidden folder beside the targets, where their new versions are written.

    It is made under a name no other run looks at, given its owner file (this
    process's pid and host, locked for as long as the process lives: a run that
    finds the lock free knows its owner is dead), then renamed to
    ``.NAME.XXXX.tmp``.
    """

    def __init__(self, folder: Path, name: str) -> None:
        fresh = Path(tempfile.mkdtemp(prefix=f".{name}.", suffix=".new", dir=folder))
        try:
            self._owner = os.open(fresh / OWNER, os.O_RDWR | os.O_CREAT | os.O_EXCL, 0o644)
            with contextlib.suppress(OSError):
                fcntl.flock(self._owner, fcntl.LOCK_EX | fcntl.LOCK_NB)
            mine = {"pid": os.getpid(), "host": socket.gethostname(), "argv": sys.argv[:8]}
            os.write(self._owner, json.dumps(mine).encode())
            self.path = fresh.with_suffix(".tmp")
            os.rename(fresh, self.path)
        except BaseException:
            shutil.rmtree(fresh, ignore_errors=True)
            raise

    def close(self) -> None:
        """Remove the folder and give up its lock: the owner file goes last."""
        _remove_owned(self.path)
        with contextlib.suppress(OSError):
            os.close(self._owner)


def _remove_owned(folder: Path) -> None:
    """Remove a scratch folder, its owner file last: an owned folder is never unowned."""
    with contextlib.suppress(OSError):
        for entry in os.scandir(folder):
            if entry.name != OWNER:
                with contextlib.suppress(OSError):
                    remove(Path(entry.path))
    with contextlib.suppress(OSError):
        os.unlink(folder / OWNER)
    with contextlib.suppress(OSError):
        os.rmdir(folder)


@dataclass(frozen=True, slots=True)
class Move:
    """One target of a commit: its new version, and where its old one waits."""

    target: Path
    new: Path | None
    """The complete new version, in its scratch folder; None: the target goes (a table
    of an earlier run that this run does not write)."""
    old: Path
    """Where the old version waits (a hard link to it, or itself moved aside)."""
    new_print: Fingerprint | None
    """The new version's fingerprint, to know it wherever it is."""

    def as_json(self) -> dict[str, object]:
        return {
            "target": str(self.target),
            "new": None if self.new is None else str(self.new),
            "old": str(self.old),
            "new_print": self.new_print,
        }

    @classmethod
    def of_json(cls, data: dict[str, object]) -> Move:
        new, found = data["new"], data["new_print"]
        return cls(
            Path(str(data["target"])),
            None if new is None else Path(str(new)),
            Path(str(data["old"])),
            None if not isinstance(found, list) else (found[0], found[1], found[2], found[3]),
        )


def commit(
    planned: Sequence[tuple[Path, Path | None]], scratch_of: dict[Path, Path], *, force: bool
) -> list[Move]:
    """Put each target in place, the new version from its scratch path (None: remove it).

    A SIGKILL at any instant leaves each file target's old or new version at its
    path: the old one is kept as a hard link in the scratch folder, then the new one
    replaces it in one rename. (A folder, or a file system without hard links, is
    moved aside first: for that instant the target is missing, and the next run puts
    it back.) The journal, written to every scratch folder first, lets the next run
    undo a commit that did not end (:func:`recover`); the commit is done when the
    first scratch folder's journal is removed. Without ``force`` "exists already" is
    decided here, as the new version is linked into place (link(2) fails on an
    existing name), so that of two runs only one can write a target.

    ``scratch_of``: each target's scratch folder, the first one given first.
    Returns the moves, for :func:`rollback` on a later failure; raises
    :class:`~evlog.errors.OutputError` when a target exists (without ``force``),
    the moves made undone.
    """
    moves = [
        Move(target, new, scratch_of[target] / OLD / target.name, _print_of(new))
        for target, new in planned
    ]
    folders = list(dict.fromkeys(scratch_of.values()))
    journal = {"primary": str(folders[0]), "moves": [m.as_json() for m in moves]}
    done: list[Move] = []
    try:
        for folder in reversed(folders):  # the first folder's journal last: see recover()
            (folder / OLD).mkdir(exist_ok=True)
            _write_json(folder / JOURNAL, journal)
        for move in moves:
            done.append(move)
            _move(move, force=force)
    except BaseException as err:
        abandon(done, folders)
        if isinstance(err, OSError):
            where = (done[-1] if done else moves[0]).target
            raise OutputError(f"{where}: cannot write: {err.strerror or err}") from err
        raise
    return moves


def _print_of(new: Path | None) -> Fingerprint | None:
    if new is None:
        return None
    _sync(new)  # a power cut after the rename must not leave an empty file
    return fingerprint(new)


def committed(folders: Sequence[Path]) -> None:
    """The commit point: the first scratch folder's journal goes, then the others'."""
    for folder in folders:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(folder / JOURNAL)


def abandon(moves: Sequence[Move], folders: Sequence[Path]) -> None:
    """Undo a commit that must not stand (a signal came): the old versions back."""
    rollback(moves)
    committed(folders)  # nothing left to undo


def _move(move: Move, *, force: bool) -> None:
    target = move.target
    if os.path.lexists(target):
        if not force:
            raise exists_already(target)
        replace = move.new is not None and not _is_folder(move.new) and not _is_folder(target)
        if replace and _hard_link(target, move.old):
            os.replace(move.new, target)  # type: ignore[arg-type]  # replace: new is not None
            return
        os.rename(target, move.old)  # a folder, or no hard links: missing for an instant
        if move.new is None:
            return
    elif move.new is None:
        return
    elif force and not _is_folder(move.new):
        os.replace(move.new, target)  # whatever came meanwhile: --force replaces it
        return
    _put_new(move.new, target)


def _put_new(new: Path, target: Path) -> None:
    """``new`` at ``target`` where nothing is: refused with "exists already" if something is."""
    if not _is_folder(new):
        try:
            os.link(new, target, follow_symlinks=False)
        except FileExistsError as err:
            raise exists_already(target) from err
        except OSError as err:
            if err.errno not in _NO_HARD_LINKS:
                raise
        else:
            return
    if _rename_noreplace(new, target):
        return
    if os.path.lexists(target):  # no atomic way on this system: evlog's own runs hold
        raise exists_already(target)  # the folder's lock (folder_locks), others may race
    os.rename(new, target)


def _hard_link(existing: Path, link: Path) -> bool:
    """Whether ``link`` could be made a hard link to ``existing`` (not followed)."""
    try:
        os.link(existing, link, follow_symlinks=False)
    except OSError as err:
        if err.errno in _NO_HARD_LINKS:
            return False
        raise
    return True


def _rename_noreplace(source: Path, target: Path) -> bool:
    """renameat2(RENAME_NOREPLACE): False where the system or file system lacks it."""
    renameat2 = _renameat2()
    if renameat2 is None:
        return False
    at_cwd = -100
    if renameat2(at_cwd, os.fsencode(source), at_cwd, os.fsencode(target), _RENAME_NOREPLACE) == 0:
        return True
    code = ctypes.get_errno()
    if code == errno.EEXIST:
        raise exists_already(target)
    if code in (errno.EINVAL, errno.ENOSYS, errno.EOPNOTSUPP):
        return False
    raise OSError(code, os.strerror(code), str(target))


_LIBC: list[Callable[..., int] | None] = []


def _renameat2() -> Callable[..., int] | None:
    """The C library's renameat2 (Linux 3.15, glibc 2.28), or None."""
    if not _LIBC:
        try:
            _LIBC.append(ctypes.CDLL(None, use_errno=True).renameat2)
        except (AttributeError, OSError):
            _LIBC.append(None)
    return _LIBC[0]


def rollback(moves: Sequence[Move]) -> None:
    """Undo ``moves`` (or what of them was done), last first: the old versions back.

    It looks at what is where, so that it undoes a commit stopped at any instant: a
    target holding its new version gets its old one back (or goes, if it had none);
    a missing target whose old version waits gets it back.
    """
    for move in reversed(moves):
        target, old = move.target, move.old
        with contextlib.suppress(OSError):
            has_old = os.path.lexists(old)
            here = fingerprint(target)
            if here is not None and here == move.new_print:
                if has_old and not _is_folder(old) and not _is_folder(target):
                    os.replace(old, target)  # at once: the target is never missing
                    continue
                remove(target)
            if has_old and not os.path.lexists(target):
                os.rename(old, target)


def _is_folder(path: Path) -> bool:
    return os.path.isdir(path) and not os.path.islink(path)


def remove(path: Path) -> None:
    """Remove the file or folder at ``path``."""
    if _is_folder(path):
        shutil.rmtree(path)
    else:
        os.unlink(path)


@contextlib.contextmanager
def folder_locks(folders: Sequence[Path]) -> Iterator[None]:
    """Hold an exclusive lock on each folder (flock, in path order): one commit at a time.

    Best effort: a file system that cannot lock a folder is left unlocked.
    """
    held: list[int] = []
    try:
        for folder in sorted({os.path.abspath(f) for f in folders}):
            try:
                descriptor = os.open(folder, os.O_RDONLY)
            except OSError:
                continue
            held.append(descriptor)
            with contextlib.suppress(OSError):
                fcntl.flock(descriptor, fcntl.LOCK_EX)
        yield
    finally:
        for descriptor in held:
            os.close(descriptor)


def _write_json(path: Path, data: object) -> None:
    part = path.with_name(path.name + ".part")
    part.write_text(json.dumps(data), encoding="utf-8")
    os.replace(part, path)


def _sync(path: Path) -> None:
    """Write ``path``'s data to the disk (a file; a folder's files)."""
    files = [path] if not _is_folder(path) else [p for p in path.rglob("*") if p.is_file()]
    for name in files:
        with contextlib.suppress(OSError):
            descriptor = os.open(name, os.O_RDONLY)
            try:
                os.fsync(descriptor)
            finally:
                os.close(descriptor)


# what earlier runs left behind


@dataclass(frozen=True, slots=True)
class Leftover:
    """A scratch folder of another run, found beside a target."""

    path: Path
    owner: dict[str, object] | None
    """Its owner file's content; None: none (evlog before owners were recorded)."""


def leftovers(target: Path) -> Iterator[Leftover]:
    """The scratch folders beside ``target`` that an earlier run may have left for it.

    Those named after it (``.NAME.XXXX.tmp``, of runs whose first output it was) and
    those holding a new version of it.
    """
    folder = target.parent
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return
    for entry in entries:
        name = entry.name
        if not (name.startswith(".") and name.endswith((".tmp", ".new"))):
            continue
        path = Path(entry.path)
        if not entry.is_dir(follow_symlinks=False):
            continue
        if not name.startswith(f".{target.name}.") and not os.path.lexists(path / target.name):
            continue
        yield Leftover(path, _read_owner(path))


def _read_owner(folder: Path) -> dict[str, object] | None:
    try:
        data = json.loads((folder / OWNER).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) else None


def recover(leftover: Leftover) -> str | None:
    """Deal with a scratch folder an earlier run left; a line for the report, or None.

    Its owner dead (its lock is free, on this host): an unfinished commit is undone
    (its journal says what was moved), then its scratch folders are removed. Its
    owner alive: None, it is another run writing now. Unknown (another host, or
    no owner recorded): the line says it is there, and it is left alone.
    """
    owner = leftover.owner
    if owner is None and leftover.path.suffix == ".new" and _unmade(leftover.path):
        shutil.rmtree(leftover.path, ignore_errors=True)  # its maker died making it
        return None
    if owner is None and leftover.path.suffix == ".tmp" and _empty(leftover.path):
        with contextlib.suppress(OSError):  # its owner file went last: nothing is in it
            os.rmdir(leftover.path)
        return None
    if owner is None:
        return _is_there(leftover, "no owner recorded")
    if owner.get("host") != socket.gethostname():
        return _is_there(leftover, f"written from the host {owner.get('host')}")
    claim = _claim(leftover.path, owner)
    if not isinstance(claim, int):
        return None if claim is None else _is_there(leftover, claim)
    try:
        undone = _undo_journal(leftover.path)
        _remove_owned(leftover.path)
    finally:
        os.close(claim)
    what = f"removed {leftover.path}, left by an evlog run that was killed (pid {owner.get('pid')})"
    if undone:
        what += f"; its unfinished commit was undone ({', '.join(map(str, undone))} as before)"
    return what


def _claim(folder: Path, owner: dict[str, object]) -> int | str | None:
    """The owner file's lock taken, if its owner is dead; else why not known, or None.

    None: the owner lives (another run writing now), or the folder is gone.
    """
    try:
        descriptor = os.open(folder / OWNER, os.O_RDONLY)
    except OSError:
        return None  # gone meanwhile: another run dealt with it
    try:
        fcntl.flock(descriptor, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError as err:
        os.close(descriptor)
        if err.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
            return None
        return "its owner cannot be known to be dead"
    if _alive(owner.get("pid")):
        os.close(descriptor)
        return "its pid is running"
    return descriptor


def _undo_journal(folder: Path) -> list[Path]:
    """Undo the commit the journal in ``folder`` records, unless it was done; the targets.

    The commit was done when the first scratch folder has no journal any more (the
    commit point of :func:`commit`); the journal there is written last, so a commit
    stopped before it moved anything looks done too, and is.
    """
    try:
        journal = json.loads((folder / JOURNAL).read_text(encoding="utf-8"))
        primary = Path(journal["primary"])
        moves = [Move.of_json(m) for m in journal["moves"]]
    except (OSError, ValueError, KeyError, TypeError, IndexError):
        return []
    if not (primary / JOURNAL).exists():
        return []
    others = {m.old.parent.parent for m in moves} - {folder}
    with folder_locks([m.target.parent for m in moves]):
        rollback(moves)
    for other in others:  # the same run's other scratch folders
        _remove_owned(other)
    return [m.target for m in moves]


def _is_there(leftover: Leftover, why: str) -> str:
    owner = leftover.owner
    who = "" if owner is None else f" (pid {owner.get('pid')})"
    return (
        f"{leftover.path}: a temporary folder of another evlog run{who} is there ({why}); "
        "remove it once no evlog run writes here"
    )


def _alive(pid: object) -> bool:
    """Whether a process of that pid runs (not this one: its lock would be held)."""
    if not isinstance(pid, int) or pid <= 0 or pid == os.getpid():
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:
        return True
    try:  # a zombie (killed, not yet reaped) is dead
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return True
    return state not in ("Z", "X")


def _unmade(fresh: Path) -> bool:
    """Whether a scratch folder in the making (``.NAME.XXXX.new``) was left by a dead run.

    :class:`Scratch` makes it, creates and locks its owner file, writes the owner and
    renames the folder ``.tmp``; a run killed before the owner was written leaves
    nothing else in it. With an owner file, its free lock says the maker is dead; with
    none, the maker died between making the folder and its owner file (or is there
    now, for the microseconds that step lasts).
    """
    try:
        names = os.listdir(fresh)
    except OSError:
        return False
    if names != [OWNER]:
        return not names
    claim = _claim(fresh, {})
    if not isinstance(claim, int):
        return False
    os.close(claim)
    return True


def _empty(folder: Path) -> bool:
    try:
        return not any(os.scandir(folder))
    except OSError:
        return False
