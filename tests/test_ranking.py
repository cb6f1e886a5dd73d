"""Ties between candidates are decided by a rule, not by the last bits of their costs."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from rosefly import guidance as g
from rosefly.guidance.numerics.ranking import TIE_TOLERANCE, cheapest, cheapest_first

_COST = st.floats(0.5, 2.0, allow_nan=False)


@given(st.lists(_COST, min_size=1, max_size=8), st.lists(st.integers(-3, 3), min_size=8, max_size=8))
def test_rounding_within_the_tolerance_does_not_change_the_order(costs, ulps):
    """Moving every cost by a few ulps (what another BLAS kernel does) leaves the order as it was,
    unless two costs sit on the edge of the tie margin itself (not drawn here: the costs are
    either equal or differ by more than 1e-6)."""
    costs = [round(c, 6) for c in costs]
    nudged = [c + u * math.ulp(c) for c, u in zip(costs, ulps)]
    first = cheapest_first(range(len(costs)), lambda i: costs[i])
    second = cheapest_first(range(len(costs)), lambda i: nudged[i])
    assert first == second
    # ties are won by the lower index; distinct costs come cheapest first
    for a, b in zip(first, first[1:]):
        assert costs[a] < costs[b] or (costs[a] == costs[b] and a < b)


def test_a_tiebreak_key_decides_among_ties_only():
    items = [("b", 1.0), ("a", 1.0 + 0.5 * TIE_TOLERANCE), ("c", 0.999), ("d", 1.0 + 2 * TIE_TOLERANCE)]
    ordered = cheapest_first(items, lambda item: item[1], tiebreak=lambda item: item[0])
    assert [name for name, _ in ordered] == ["c", "a", "b", "d"]
    assert cheapest(items, lambda item: -item[1])[0] == "d"  # the highest, no tie
    with pytest.raises(ValueError, match="no candidates"):
        cheapest([], lambda item: 0.0)


@pytest.mark.parametrize("order", [(0, 1), (1, 0)])
def test_mirror_image_classes_go_round_the_side_the_rule_names(order):
    """two_radars_around's north and south go-arounds cost the same to the last bits: the plan is
    the class with no threat on its left (north of both, heading east), whichever radar is listed
    first."""
    radars = [g.Radar(0.0, 4000.0), g.Radar(0.0, -4000.0)]
    threats = [radars[i] for i in order]
    p = g.plan((-10000.0, 0.0), (10000.0, 0.0), threats, max_length=30000.0)
    assert p.method == "global" and p.homotopy.left == ()
    mirror = [c for c in p.candidates if c.homotopy.left == (0, 1)]
    assert len(mirror) == 1 and mirror[0].cost == pytest.approx(p.cost, rel=TIE_TOLERANCE, abs=0.0)
    assert float(p.path[len(p.path) // 2, 1]) > 4000.0  # north of the northern radar


def test_infinite_costs_rank_last_or_first_and_nan_is_refused():
    assert cheapest_first([2.0, math.inf, 1.0, -math.inf], lambda c: c) == [-math.inf, 1.0, 2.0, math.inf]
    assert cheapest([math.inf, math.inf], lambda c: c, tiebreak=lambda c: 0) == math.inf
    with pytest.raises(ValueError, match="candidate 1 has a NaN cost"):
        cheapest_first([1.0, math.nan], lambda c: c)
