"""One batch per logs folder: an exclusive ``fcntl.flock`` on ``<logs>/.rosefly.lock``.

A second batch (or regression run) into a folder that a running batch holds is refused with
:class:`LogsFolderBusy` (the command line prints it on one line and exits 2) instead of
overwriting and interleaving the first one's logs and summaries. The lock is the kernel's: it
is released when the holder's process ends however it ends (``kill -9`` included), so a stale
lock file never blocks a later batch. The file holds the holder's process id, for the message.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
from collections.abc import Iterator
from pathlib import Path

__all__ = ["LOCK_NAME", "LogsFolderBusy", "logs_lock"]

LOCK_NAME = ".rosefly.lock"


class LogsFolderBusy(RuntimeError):
    """The logs folder is used by a running batch."""


@contextlib.contextmanager
def logs_lock(folder: Path) -> Iterator[Path]:
    """Hold the lock of ``folder`` (which must exist) for the block.

    Raises
    ------
    LogsFolderBusy
        Another process holds it; the message names the folder and that process.
    """
    path = Path(folder) / LOCK_NAME
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(fd, 32, 0).decode(errors="replace").strip() or "unknown"
            raise LogsFolderBusy(f"{folder}: the logs folder is in use by another batch (process {holder}); "
                                 "wait for it to end or choose another --logs folder") from None
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        yield path
    finally:
        os.close(fd)  # releases the lock
