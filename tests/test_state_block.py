"""The flight loop's lean state read and its block conversion against the one-instant state.

A real c172x in a turn far from the origin (where the projection's grid rotation and scale matter):
the states that :func:`rosefly.aircraft.state.state_block` makes from many tick records at once
with NumPy are those :meth:`Aircraft.state_of` makes from each record alone (and ``Aircraft.state``
is ``state_of`` of a fresh :meth:`Aircraft.fix`).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from rosefly.aircraft import Aircraft, AircraftState
from rosefly.aircraft.state import RECORD_FIELDS, StateBlock, state_block

FIELDS = [name for name in AircraftState._fields if name not in ("failed", "ecef")]


@pytest.fixture(scope="module")
def flown(tmp_path_factory):
    """Records and one-instant states of a turning flight 150 km north-east of the origin."""
    plane = Aircraft("c172x", 60.0, 20.0, tmp_path_factory.mktemp("state-block"), dt=1.0 / 120.0)
    plane.initialise(110_000.0, 100_000.0, 1500.0, 52.0, math.radians(30.0))
    records, states = [], []
    for tick in range(150):
        record, failed = plane.fix()
        assert failed is None
        records.append(list(record))
        states.append(plane.state_of(record, failed))
        assert plane.state == states[-1]  # the property is state_of of a fresh read
        plane.step(math.radians(3.0) if tick < 90 else -math.radians(2.0), 1500.0, 52.0, 24)
    yield plane, np.array(records), states
    plane.close()


def test_a_block_of_records_gives_the_states_of_each_record(flown):
    plane, records, states = flown
    assert records.shape == (150, len(RECORD_FIELDS))
    block = state_block(records, plane.start_time)
    assert isinstance(block, StateBlock) and len(block) == 150
    for name in FIELDS:
        got, want = getattr(block, name), np.array([getattr(s, name) for s in states])
        if name == "heading":  # NumPy's and libm's sin, cos and atan2 may differ in the last bits
            np.testing.assert_allclose(got, want, rtol=0.0, atol=4e-15, err_msg=name)
        else:  # the record's own values, or the same arithmetic
            np.testing.assert_array_equal(got, want, err_msg=name)
    np.testing.assert_array_equal(block.ecef, np.array([s.ecef for s in states]))
    # the heading turned through the grid rotation: it differs from JSBSim's true heading here
    true_heading = records[:, RECORD_FIELDS.index("true_heading")]
    assert np.max(np.abs(np.angle(np.exp(1j * (block.heading - true_heading))))) > 1e-3
    assert block.row(7) == states[7]._replace(heading=float(block.heading[7]))


def test_records_of_another_width_are_refused(flown):
    _, records, _ = flown
    with pytest.raises(ValueError, match=f"rows of {len(RECORD_FIELDS)} values"):
        state_block(records[:, :-1])
