"""Which logged states get a location fix and a frame transform, counted by hand (for the log tests)."""

from __future__ import annotations

from collections.abc import Sequence


def displayed_rows(times: Sequence[float]) -> list[int]:
    """Indices of the states with display messages: the first state of every second of flight (by
    its time in ns) and the last state (the writer's rule, ``sim.logs.writer.DISPLAY_PERIOD`` = 1 s)."""
    ns = [round(float(t) * 1e9) for t in times]
    shown = [i for i in range(len(ns)) if i == 0 or ns[i] // 10**9 != ns[i - 1] // 10**9]
    return shown if not shown or shown[-1] == len(ns) - 1 else shown + [len(ns) - 1]
