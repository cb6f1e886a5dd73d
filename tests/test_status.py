"""The vehicle statuses: an enum in the code, the same text in logs, summaries and records."""

import pytest

from rosefly.sim.logs.status import Status


@pytest.mark.parametrize("text, status", [
    ("arrived", Status.ARRIVED), ("missed", Status.MISSED), ("timeout", Status.TIMEOUT),
    ("interrupted", Status.INTERRUPTED), ("failed: non-finite position", Status.FAILED),
    ("failed: AircraftError: trim failed: at 4000 m", Status.FAILED), ("failed", Status.FAILED),
    ("ground_strike: the aircraft touched the terrain at 1.0 s", Status.GROUND_STRIKE),
    ("unknown", Status.UNKNOWN), (None, Status.UNKNOWN), ("landed", Status.UNKNOWN), ("", Status.UNKNOWN),
])
def test_stored_texts_read_back_as_their_status(text, status):
    assert Status.of(text) is status


def test_the_members_are_the_stored_words():
    assert [s.value for s in Status] == ["arrived", "missed", "timeout", "interrupted", "unreachable",
                                           "ground_strike", "failed", "unknown"]
    assert Status.ARRIVED == "arrived" and f"{Status.TIMEOUT}" == "timeout" and str(Status.MISSED) == "missed"
    assert Status.failure("non-finite position") == "failed: non-finite position"
    assert type(Status.failure("x")) is str  # stored as plain text
    assert Status.struck("at 3.0 s") == "ground_strike: at 3.0 s" and Status.of(Status.struck("x")) is Status.GROUND_STRIKE
    assert [s for s in Status if s.ended] == [Status.ARRIVED, Status.MISSED, Status.TIMEOUT]
