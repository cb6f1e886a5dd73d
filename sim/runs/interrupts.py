"""Stopping a batch on SIGINT or SIGTERM, in the batch's process and in its worker processes.

One flag per process, :func:`stop_requested`, asked by :func:`rosefly.sim.flight.fly` before every guidance
tick. In the batch's own process :func:`catch_stop_signals` sets it on SIGINT and SIGTERM (no
``KeyboardInterrupt``: the batch goes on to collect the flights that were running and write its
summary). In a worker (:func:`worker_init`, the process pool's initializer):

* SIGINT is ignored: a Ctrl-C at the terminal reaches the whole process group, and the batch's
  own process decides what the workers do;
* SIGUSR1 (:data:`STOP_SIGNAL`, sent by the batch) sets the flag: the flight flying stops at its
  next guidance tick and closes its log as ``interrupted``, a call that starts later returns at once;
* SIGTERM sets the flag and ends the worker as soon as it is not flying (after the running
  flight closed its log); on Linux it is also the signal a worker receives when the batch's
  process dies (``PR_SET_PDEATHSIG``), so that workers never outlive their batch.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import signal
import sys
import threading
from collections.abc import Callable, Iterator
from types import FrameType

__all__ = ["STOP_SIGNAL", "stop_requested", "request_stop", "clear_stop", "catch_stop_signals", "worker_init",
           "flying", "INTERRUPTED_STATUS"]

STOP_SIGNAL = signal.SIGUSR1
"""What the batch sends its workers to stop their flights (a signal, so no lock is taken per tick)."""

INTERRUPTED_STATUS = 130
"""The exit status of an interrupted batch: 128 + SIGINT, the shell's convention (for SIGTERM too)."""

_PR_SET_PDEATHSIG = 1  # <linux/prctl.h>

_stop = threading.Event()
_state = {"signal": None, "flying": False, "terminate": False}


def stop_requested() -> bool:
    """True once this process was asked to stop (a signal, or :func:`request_stop`)."""
    return _stop.is_set()


def request_stop(signame: str = "request") -> None:
    """Ask this process's flights to stop; ``signame`` is what :func:`stop_signal` then reports."""
    if _state["signal"] is None:
        _state["signal"] = signame
    _stop.set()


def stop_signal() -> str | None:
    """The name of the signal that stopped this process (``"SIGINT"``), or None."""
    return _state["signal"] if _stop.is_set() else None


def clear_stop() -> None:
    """Forget an earlier stop request (a new batch in the same process)."""
    _stop.clear()
    _state["signal"] = None


@contextlib.contextmanager
def catch_stop_signals(on_signal: Callable[[int], None] | None = None) -> Iterator[None]:
    """Within the block, SIGINT and SIGTERM request a stop (and call ``on_signal(signum)``) instead
    of raising ``KeyboardInterrupt`` or ending the process; the previous handlers are restored after.

    Outside the main thread (where Python cannot install handlers) the block runs unchanged.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum: int, frame: FrameType | None) -> None:
        request_stop(signal.Signals(signum).name)
        if on_signal is not None:
            on_signal(signum)

    previous = {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, h in previous.items():
            signal.signal(s, h)


@contextlib.contextmanager
def flying() -> Iterator[None]:
    """Mark a flight as running in this worker: a SIGTERM then waits for it to close its log."""
    _state["flying"] = True
    try:
        yield
    finally:
        _state["flying"] = False
        if _state["terminate"]:
            os._exit(128 + signal.SIGTERM)  # the log is closed; the result is not wanted


def _on_stop(signum: int, frame: FrameType | None) -> None:
    request_stop("SIGINT")  # the batch stops its workers on SIGINT or SIGTERM; the record says interrupted


def _on_term(signum: int, frame: FrameType | None) -> None:
    request_stop("SIGTERM")
    _state["terminate"] = True
    if not _state["flying"]:
        os._exit(128 + signum)


def _set_parent_death_signal(parent: int) -> None:
    """Have Linux send SIGTERM to this process when its parent dies (nothing elsewhere)."""
    if not sys.platform.startswith("linux"):
        return
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGTERM), 0, 0, 0)
    except (OSError, AttributeError):  # pragma: no cover - no libc prctl: the batch's shutdown still ends workers
        return
    if os.getppid() != parent:  # the parent died before prctl took effect
        os._exit(128 + signal.SIGTERM)


def worker_init(parent: int) -> None:
    """Initializer of a batch's worker processes (see the module docstring); ``parent`` is the
    batch's process id."""
    clear_stop()
    _state["flying"] = _state["terminate"] = False
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(STOP_SIGNAL, _on_stop)
    signal.signal(signal.SIGTERM, _on_term)
    _set_parent_death_signal(parent)
