"""How a vehicle's flight ended: one :class:`Status` per vehicle, written in logs and records as text.

A status is one of the words below; a failed flight's is ``failed: <why>`` and a flight into the
terrain's ``ground_strike: <where>`` (the cause kept with the word, as logs, summaries, baselines and campaign records have always stored it). Compare with
:class:`Status` members (a ``StrEnum``: ``Status.ARRIVED == "arrived"``) and read a stored text
back with :meth:`Status.of`.
"""

from __future__ import annotations

from enum import StrEnum

__all__ = ["Status"]


class Status(StrEnum):
    """The end of one vehicle's flight."""

    ARRIVED = "arrived"
    """Its closest approach to the goal lay within the capture radius."""
    MISSED = "missed"
    """It went by its goal farther out and is leaving it."""
    TIMEOUT = "timeout"
    """The scenario's timeout came first."""
    INTERRUPTED = "interrupted"
    """A stop request (SIGINT, SIGTERM) ended the flight; a batch or campaign flies it again on resume."""
    UNREACHABLE = "unreachable"
    """An event in flight (a threat appeared) left the goal unreachable within the fuel limit."""
    GROUND_STRIKE = "ground_strike"
    """The aircraft touched the terrain (its height at or below the scenario's ``[terrain]`` under it);
    stored as ``ground_strike: <where>``."""
    FAILED = "failed"
    """The aircraft or the loop failed (crash, stall, NaN, an exception); stored as ``failed: <why>``."""
    UNKNOWN = "unknown"
    """No status was set (a log closed without one)."""

    @classmethod
    def failure(cls, why: str) -> str:
        """The stored text of a failed flight: ``failed: <why>``."""
        return f"{cls.FAILED.value}: {why}"

    @classmethod
    def struck(cls, where: str) -> str:
        """The stored text of a flight that struck the terrain: ``ground_strike: <where>``."""
        return f"{cls.GROUND_STRIKE.value}: {where}"

    @classmethod
    def of(cls, text: str | None) -> Status:
        """The status of a stored text (``failed: ...`` is :attr:`FAILED`, ``ground_strike: ...``
        :attr:`GROUND_STRIKE`; None or an unknown word :attr:`UNKNOWN`)."""
        if text is None:
            return cls.UNKNOWN
        word = text.split(":", 1)[0].strip()
        try:
            return cls(word)
        except ValueError:
            return cls.UNKNOWN

    @property
    def ended(self) -> bool:
        """Whether the flight ran to an end of its own (arrived, missed or timed out)."""
        return self in (Status.ARRIVED, Status.MISSED, Status.TIMEOUT)
