"""The planner registry: names, an extra planner added without editing guidance, and what each plan carries."""

import math

import numpy as np
import pytest

from rosefly import guidance as g
from rosefly.guidance.planners.constrained import plan_constrained
from rosefly.guidance.plan import polyline_plan

pytestmark = pytest.mark.filterwarnings("error::rosefly.guidance.PlanningWarning")

RADAR = g.Radar(0.0, 0.0)
START, GOAL_45 = (10000.0, 0.0), (7071.068, 7071.068)


def straight_line(problem: g.PlanningProblem) -> g.Plan:
    """A trivial planner: the straight segment from start to goal (exact exposure by guidance)."""
    return polyline_plan(np.array([problem.start, problem.goal]), problem.threats, "straight-line",
                         details={"segments": 1})


def no_keep_in(problem: g.PlanningProblem) -> str | None:
    return None if problem.max_range is None else "the straight line keeps no range"


@pytest.fixture
def extra_planner():
    entry = g.register_planner(g.PlannerEntry("straight-line", no_keep_in, straight_line))
    yield entry
    g.unregister_planner("straight-line")


def test_built_in_names():
    assert g.METHODS == ("auto", "closed-form", "constrained", "global", "keep-in", "direct", "minimax", "voronoi")
    assert g.planner_names() == tuple(g.METHODS) and "direct" in g.METHODS and list(g.METHODS)[1] == "closed-form"
    assert ", ".join(g.METHODS) == "auto, closed-form, constrained, global, keep-in, direct, minimax, voronoi"


def test_an_extra_planner_plans_without_editing_guidance(extra_planner):
    assert g.METHODS == ("auto", "closed-form", "constrained", "global", "keep-in", "direct", "minimax", "voronoi", "straight-line")
    # two threats are well posed with a length term (here a fuel limit the straight line meets)
    problem = g.PlanningProblem(START, GOAL_45, [RADAR, g.PassiveSensor(3e3, -4e3)], max_length=30e3)
    assert g.check_problem(problem, "straight-line") == "straight-line"
    p = g.plan(problem, method="straight-line")
    assert p.method == "straight-line" and p.path.shape == (2, 2) and p.solution is None and p.converged
    # its cost is the exact exposure of the segment, summed over both threats
    assert p.cost == pytest.approx(g.path_exposure(p.path, problem.threats), rel=1e-15, abs=0.0)
    assert p.length == pytest.approx(math.dist(START, GOAL_45), rel=1e-15, abs=0.0)
    assert p.summary()["segments"] == 1 and p.diagnostics == {"segments": 1.0}
    # the old call form reaches it too; "auto" still picks the built-in planners first
    assert g.plan(START, GOAL_45, [RADAR], method="straight-line").method == "straight-line"
    assert g.plan(START, GOAL_45, [RADAR]).method == "closed-form"
    # the problem checks come first, then the planner's own reason, naming the method
    with pytest.raises(g.PlanningError, match="the straight line keeps no range") as info:
        g.plan(START, GOAL_45, [RADAR], method="straight-line", max_range=20e3)
    assert info.value.field == "method"
    with pytest.raises(g.NoOptimalPathError):
        g.check_problem(g.PlanningProblem(START, (0.0, 10000.0), RADAR), "straight-line")


def test_registration_is_checked_and_undone(extra_planner):
    with pytest.raises(ValueError, match="already registered"):
        g.register_planner(g.PlannerEntry("straight-line", no_keep_in, straight_line))
    with pytest.raises(ValueError, match="already registered"):
        g.register_planner(g.PlannerEntry("auto", no_keep_in, straight_line))
    with pytest.raises(TypeError, match="PlannerEntry"):
        g.register_planner(("other", no_keep_in, straight_line))
    with pytest.raises(ValueError, match="built-in planners cannot be removed"):
        g.unregister_planner("direct")
    g.unregister_planner("straight-line")
    assert "straight-line" not in g.METHODS
    with pytest.raises(g.PlanningError, match="unknown planning method 'straight-line'"):
        g.plan(START, GOAL_45, [RADAR], method="straight-line")
    g.register_planner(extra_planner)  # for the fixture to remove


# --- what each plan carries -------------------------------------------------------------------

def test_each_planner_returns_its_own_solution():
    closed = g.plan(START, GOAL_45, [RADAR])
    assert isinstance(closed.solution, g.SingleThreatSolution)
    assert closed.solution.cost == closed.diagnostics["exact_cost"]  # power 1
    assert closed.solution.length == closed.length and closed.converged and closed.message == ""
    constrained = g.plan(START, GOAL_45, [RADAR], length=17198.0)
    assert isinstance(constrained.solution, g.ConstrainedSolution)
    assert constrained.solution.multiplier == constrained.diagnostics["lambda"]
    # an inactive fuel limit: the closed form under the constrained planner's name
    loose = plan_constrained(START, GOAL_45, RADAR, max_length=20e3)
    assert loose.method == "constrained" and isinstance(loose.solution, g.SingleThreatSolution)
    assert loose.details["lambda"] == 0.0 and loose.details["active"] == 0.0
    # a length equal to the distance: the straight segment, which has no extremal
    straight = plan_constrained(START, GOAL_45, RADAR, length=math.dist(START, GOAL_45))
    assert straight.solution is None and straight.diagnostics["lambda"] == math.inf
    direct = g.plan((1.0, 0.0), (math.cos(0.5), math.sin(0.5)), [RADAR], max_range=2.0, method="direct")
    assert isinstance(direct.solution, g.DirectSolution) and direct.converged and direct.message == ""
    assert direct.solution.segments == direct.details["segments"] and type(direct.details["segments"]) is int
    assert direct.details["polar"] is True and direct.details["converged"] is True
    for p in (closed, constrained, loose, straight, direct):
        assert all(type(v) is float for v in p.diagnostics.values())
        assert p.diagnostics == {k: float(v) for k, v in p.details.items()}
        assert p.summary()["converged"] is True
        with pytest.raises(TypeError):
            p.diagnostics["lambda"] = 1.0


def test_a_direct_plan_cut_short_records_it():
    with pytest.warns(g.PlanningWarning, match="stopped before converging") as record:
        p = g.plan_direct((1.0, 0.0), (math.cos(0.7), math.sin(0.7)), [RADAR], max_length=2.0, tolerance=1e-14,
                          max_segments=16)
    assert not p.converged and p.message == str(record[0].message)
    assert "with 16 segments" in p.message and p.solution.segments == 16
    summary = p.summary()
    assert summary["converged"] is False and summary["segments"] == 16 and p.diagnostics["converged"] == 0.0
