"""The direct method's last step: Newton on the active set's optimality conditions (direct.polish._kkt_polish).

SLSQP stops where the cost changes by less than 1e-12, which leaves the knots uncertain to ~1e-6 and
made lengths and courses depend on the BLAS kernel; the polish takes any nearby point of the same
active set to one point. Here from SLSQP's own stop, and from points pushed 1e-6 outwards (beyond
the fuel limit), every family of a three-radar field returns to it to 1e-11 of the knots.
"""

from __future__ import annotations

import numpy as np
import pytest

from rosefly import guidance as g
from rosefly.guidance.planners.direct import polish, screening, slsqp, transcription

THREATS = (g.Radar(1800.0, 2400.0), g.Radar(5600.0, -300.0), g.Radar(-3800.0, -1800.0))
PROBLEM = g.PlanningProblem((-10000.0, 0.0), (10000.0, 0.0), THREATS, max_length=26000.0)


@pytest.mark.parametrize("index", range(4))  # the lateral family and the polar family about each radar
def test_points_near_the_optimum_polish_to_one_point(index):
    candidate = screening._candidate_problems(transcription._normalised(PROBLEM))[index]
    family = transcription._make_family(candidate, 16, True, 512)
    solution, x = slsqp._best_start(candidate, family, screening._initial_guesses(candidate, family))
    polished, knots = polish._polished(candidate, family, x, solution)
    assert knots is not x and 0.0 < np.max(np.abs(knots - x)) < 1e-6 * np.max(np.abs(knots))  # observed 4e-9-3e-8
    assert polished.cost <= solution.cost * (1 + 1e-12) and polished.length <= 26000.0 * (1 + 1e-12)
    for push in (1e-6, 3e-6):
        _, again = polish._polished(candidate, family, knots * (1 + push), solution)
        # observed within 5e-14 of the knots' size (Newton from 1e-6 away, on a Hessian by differences)
        assert np.max(np.abs(again - knots)) < 1e-11 * np.max(np.abs(knots)), push


def test_an_slsqp_stop_on_a_problem_without_constraints_is_no_error(monkeypatch):
    """A length weight alone has no constraint to restore: SLSQP stopped by its iteration limit
    (forced to 2 here) leaves the plan as it is, not a ValueError from an empty restore."""
    monkeypatch.setattr(slsqp, "_MAX_ITERATIONS", 2)
    with pytest.warns(g.PlanningWarning):
        p = g.plan((-10000.0, 0.0), (10000.0, 0.0), THREATS, length_weight=1e-16, method="direct")
    assert p.method == "direct" and np.isfinite(p.cost)
