"""Writing output files safely: a temporary name, a lock, one-line I/O errors, and the stale-file sweep.

Every output of a run (flight log, picture, Rerun recording, curves, figures) is written to
``<final>.partial`` in the same folder, held under an exclusive ``flock`` while it is written, and
renamed (:func:`os.replace`) to its final name only once it is complete and on disk: a final name
never holds a truncated file. Any failure to write (a full disk, an I/O error, an unwritable
folder) becomes an :class:`OutputError`, one line naming the file and the cause, which the command
line turns into exit status 3.

A ``.partial`` file (or a hidden JSBSim work folder ``.<scenario>-jsbsim-*``) whose lock nobody
holds was left by a process that died (the kernel drops a dead process's locks):
:func:`sweep_stale` removes those and reports them, and never touches one a live run holds.
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import os
import shutil
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path
from typing import BinaryIO

__all__ = ["OutputError", "PARTIAL_SUFFIX", "STORAGE_ERRNOS", "output_error", "partial_of", "open_partial",
           "finish_partial", "discard_partial", "atomic_output",
           "lock_folder", "sweep_stale", "is_storage_error"]

PARTIAL_SUFFIX = ".partial"
"""What a file is called while it is written: ``<final name>.partial``."""

STORAGE_ERRNOS = frozenset({errno.ENOSPC, errno.EDQUOT, errno.EIO, errno.EROFS, errno.EFBIG})
"""errno values that mean "the output could not be written" (not "the input is bad")."""

# The hidden folder sim.flight gives JSBSim for its own output: ".<scenario>-jsbsim-<random>".
_WORK_FOLDER_MARK = "-jsbsim-"
# Entries younger than this (s) are left alone: a writer takes its lock a moment after creating the
# file or folder, and a sweep in that moment must not take it for a dead run's.
_GRACE = 2.0


class OutputError(OSError):
    """An output file could not be written: one line naming the file and the cause (exit status 3)."""

    def __str__(self) -> str:  # the message alone, without OSError's "[Errno 28]"
        return str(self.strerror)


def _cause(exc: BaseException) -> str:
    """The short cause of an I/O error (``No space left on device``), without repeating the file name."""
    if isinstance(exc, OSError) and exc.strerror:
        return exc.strerror
    return f"{type(exc).__name__}: {exc}"


def output_error(path: Path, exc: BaseException, what: str = "cannot be written") -> OutputError:
    """The :class:`OutputError` saying that ``path`` ``what`` because of ``exc``."""
    if isinstance(exc, OutputError):
        return exc
    code = exc.errno if isinstance(exc, OSError) and exc.errno is not None else errno.EIO
    error = OutputError(code, f"{path} {what}: {_cause(exc)}")
    error.filename = str(path)
    return error


def is_storage_error(exc: BaseException) -> bool:
    """Whether ``exc`` means an output could not be stored (an :class:`OutputError`, or an
    ``OSError`` whose errno is one of :data:`STORAGE_ERRNOS`)."""
    return isinstance(exc, OutputError) or (isinstance(exc, OSError) and exc.errno in STORAGE_ERRNOS)


def partial_of(path: Path) -> Path:
    """``<path>.partial``: where ``path`` is written until it is complete."""
    path = Path(path)
    return path.with_name(path.name + PARTIAL_SUFFIX)


def open_partial(path: Path, buffering: int = 1 << 16) -> BinaryIO:
    """Create (or take over a stale) ``<path>.partial``, locked by this process, and open it for writing.

    Parameters
    ----------
    path : pathlib.Path
        The final name; its folder is created if missing.
    buffering : int
        As :func:`open`'s, bytes (0: every write goes to the file at once).

    Returns
    -------
    BinaryIO
        Buffered, positioned at 0 and empty; the lock is held until it is closed.

    Raises
    ------
    OutputError
        The folder or file cannot be created, or another live process is writing the same file.
    """
    path = Path(path)
    partial = partial_of(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd = os.open(partial, os.O_WRONLY | os.O_CREAT | os.O_CLOEXEC, 0o644)
    except OSError as exc:
        raise output_error(partial, exc) from None
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(fd)
        raise OutputError(errno.EBUSY, f"{partial} cannot be written: another running process is writing it")
    except OSError:  # a file system without flock: write unlocked rather than not at all
        pass
    try:
        os.ftruncate(fd, 0)  # a stale partial taken over starts empty
        return os.fdopen(fd, "wb", buffering=buffering)
    except OSError as exc:
        os.close(fd)
        raise output_error(partial, exc) from None


def finish_partial(stream: BinaryIO, path: Path) -> None:
    """Flush and sync ``stream`` (from :func:`open_partial` for ``path``), rename it to ``path``, close it.

    Raises
    ------
    OutputError
        The data could not be written out; the ``.partial`` file is removed (it is truncated).
    """
    partial = partial_of(path)
    try:
        stream.flush()
        os.fsync(stream.fileno())  # a full disk may only say so here (delayed allocation)
        os.replace(partial, path)  # still under the lock: no sweep can take it meanwhile
    except OSError as exc:
        discard_partial(stream, path)
        raise output_error(path, exc) from None
    stream.close()


def discard_partial(stream: BinaryIO, path: Path) -> None:
    """Remove ``<path>.partial`` and close ``stream`` without raising (a failed write's cleanup)."""
    with contextlib.suppress(OSError):
        partial_of(path).unlink()
    with contextlib.suppress(OSError, ValueError):
        stream.close()  # its buffer may not fit on the disk either


@contextlib.contextmanager
def atomic_output(path: Path) -> Iterator[BinaryIO]:
    """A binary file to write ``path`` through: ``<path>.partial``, renamed to ``path`` when the block ends.

    Parameters
    ----------
    path : pathlib.Path
        The final name (its folder is created if missing; an existing file is replaced).

    Yields
    ------
    BinaryIO

    Raises
    ------
    OutputError
        Any ``OSError`` while writing: no file is left under either name. Other exceptions of
        the block propagate, and the partial file is removed.
    """
    path = Path(path)
    stream = open_partial(path)
    try:
        yield stream
    except OSError as exc:
        discard_partial(stream, path)
        raise output_error(path, exc) from None
    except BaseException:
        discard_partial(stream, path)
        raise
    finish_partial(stream, path)


class FolderLock:
    """A shared ``flock`` on a folder held while a process uses it (see :func:`lock_folder`)."""

    def __init__(self, folder: Path) -> None:
        self.folder = Path(folder)
        self._fd: int | None = None
        try:
            self._fd = os.open(self.folder, os.O_RDONLY | os.O_DIRECTORY | os.O_CLOEXEC)
            fcntl.flock(self._fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except OSError:  # no flock here: the sweep cannot lock it either, so it never takes the folder
            self.close()

    def close(self) -> None:
        """Release the lock (idempotent)."""
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None


def lock_folder(folder: Path) -> FolderLock:
    """Hold a lock on ``folder`` (e.g. a flight's JSBSim work folder) so that :func:`sweep_stale` of
    another process leaves it alone while this one lives; ``close()`` it when done."""
    return FolderLock(folder)


def _owner_dead(path: Path) -> bool:
    """Whether nobody holds a lock on ``path`` and it is older than the grace time: its writer died."""
    try:
        if time.time() - path.lstat().st_mtime < _GRACE:
            return False
    except OSError:
        return False
    flags = os.O_RDONLY | os.O_CLOEXEC | (os.O_DIRECTORY if path.is_dir() else 0)
    try:
        fd = os.open(path, flags | os.O_NOFOLLOW)
    except OSError:
        return False  # gone already, or not ours to judge
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        return True
    except OSError:
        return False
    finally:
        os.close(fd)  # releases the probe's lock


# Folders rosefly processes make in the system's temporary folder and hold a lock on while they live:
# the aircraft folders with the holds (rosefly.aircraft.holds.ROOT_PREFIX; named here so that
# sweeping does not load JSBSim) and a campaign task's work folder (sim.runs.campaign).
TEMPORARY_PREFIXES = ("rosefly-jsbsim-aircraft-", ".rosefly-campaign-")


def sweep_stale_temporary(folder: Path | None = None) -> list[Path]:
    """Remove the temporary folders that killed rosefly processes left (:data:`TEMPORARY_PREFIXES`).

    A process killed outright (SIGKILL, the OOM killer) runs no clean-up; the next batch or
    campaign sweeps what it left. Folders a live process holds, or younger than the grace time,
    are left alone, as in :func:`sweep_stale`.

    Parameters
    ----------
    folder : pathlib.Path, optional
        Where to look; default the system's temporary folder (``tempfile.gettempdir()``).

    Returns
    -------
    list of pathlib.Path
        What was removed, sorted.
    """
    folder = Path(tempfile.gettempdir() if folder is None else folder)
    try:
        entries = sorted(e for e in folder.iterdir() if e.name.startswith(TEMPORARY_PREFIXES))
    except OSError:
        return []
    return [entry for entry in entries if _remove_dead_folder(entry)]


def _remove_dead_folder(entry: Path) -> bool:
    """Remove a folder (not a link) whose owner died; whether it is gone."""
    if entry.is_symlink() or not entry.is_dir() or not _owner_dead(entry):
        return False
    shutil.rmtree(entry, ignore_errors=True)
    return not entry.exists()


def sweep_stale(logs_dir: Path) -> list[Path]:
    """Remove what killed runs left in ``logs_dir``: ``*.partial`` files and ``.*-jsbsim-*`` work folders.

    Only entries whose lock no live process holds are removed (every writer of this package
    holds one: :func:`open_partial`, :func:`lock_folder`), so a run going on in the same folder
    is never hurt. The folder itself is not searched recursively.

    Parameters
    ----------
    logs_dir : pathlib.Path
        A logs folder (missing: nothing to do).

    Returns
    -------
    list of pathlib.Path
        What was removed, sorted (for the caller to report).
    """
    logs_dir = Path(logs_dir)
    try:
        entries = sorted(logs_dir.iterdir())
    except OSError:
        return []
    removed = []
    for entry in entries:
        name = entry.name
        if entry.is_symlink():
            continue
        if name.endswith(PARTIAL_SUFFIX) and entry.is_file():
            if _owner_dead(entry):
                with contextlib.suppress(FileNotFoundError):
                    entry.unlink()
                    removed.append(entry)
        elif name.startswith(".") and _WORK_FOLDER_MARK in name and _remove_dead_folder(entry):
            removed.append(entry)
    return removed
