"""The reference the global planner must match: seeded random fields and the best of direct multi-starts.

Issue 10's acceptance: over seeded random fields of 3-10 radars between (0, 0) and (1, 0), with
length budgets of 1.1-2 times the distance, the global planner's cost is never above the best of
20 seeded multi-starts of the direct method by more than 1e-4 relative. Each multi-start refines a
random smooth shape (the straight line plus sine modes of random amplitude within the budget's
ellipse) with :func:`~rosefly.guidance.planners.direct.plan_along`: a local optimum in whatever class the
shape falls in, found without the grid.
"""

from __future__ import annotations

import math

import numpy as np

from rosefly import guidance as g
from rosefly.guidance.planners.direct import plan_along


def random_field(seed: int) -> g.PlanningProblem:
    """Field ``seed``: 3-10 radars of power 0.5-2e-3 in [0.1, 0.9] x [-0.35, 0.35], budget 1.1-2 x the distance."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(3, 11))
    threats = [g.Radar(float(x), float(y), power=float(p)) for x, y, p in
               zip(rng.uniform(0.1, 0.9, n), rng.uniform(-0.35, 0.35, n), rng.uniform(0.5, 2.0, n) * 1e-3)]
    budget = float(rng.uniform(1.1, 2.0))
    return g.PlanningProblem((0.0, 0.0), (1.0, 0.0), threats, max_length=budget)


# The screening refinement of every start (512 spline samples, N <= 32) and the margin within which
# a start is then refined in full (plan_along's defaults: 2048 samples, N doubled to 1e-6). Full
# refinement lowered a screened cost by 0.05-0.11% on fields 0 and 1, so a start screened more
# than 1% above the best cannot become the best; screening saves ~2/3 of the time (165 s -> ~50 s
# of CPU on field 0).
SCREEN = {"samples": 512, "coarse_samples": None, "max_segments": 32}
POLISH_MARGIN = 1e-2


def _starting_shapes(problem: g.PlanningProblem, starts: int, seed: int) -> list[np.ndarray]:
    """Seeded smooth shapes from start to goal: the straight line plus random sine modes 1-3."""
    rng = np.random.default_rng(seed)
    tau = np.linspace(0.0, 1.0, 41)
    half_width = 0.5 * math.sqrt(problem.max_length**2 - problem.distance**2)
    shapes = []
    for _ in range(starts):
        offset = sum(rng.uniform(-1.0, 1.0) * half_width / k * np.sin(k * math.pi * tau) for k in (1, 2, 3))
        shapes.append(np.stack([tau * problem.goal[0], offset], axis=1))
    return shapes


def multi_start(problem: g.PlanningProblem, starts: int, seed: int, **options) -> g.Plan:
    """The cheapest of ``starts`` direct solves from seeded random shapes (``options`` go to ``plan_along``)."""
    best = None
    for guide in _starting_shapes(problem, starts, seed):
        try:
            p = plan_along(problem, guide, **options)
        except g.PlanningError:
            continue
        if best is None or p.cost < best.cost:
            best = p
    if best is None:
        raise AssertionError(f"none of the {starts} multi-starts found a feasible path")
    return best


def screened_multi_start(problem: g.PlanningProblem, starts: int, seed: int) -> tuple[g.Plan, int]:
    """The best of ``starts`` full direct solves, skipping those whose screened cost is 1% above the best.

    Every start is refined at :data:`SCREEN`; those within :data:`POLISH_MARGIN` of the cheapest are
    refined again from their own starting shape with ``plan_along``'s defaults. Returns the best
    full plan and the number of full refinements made.
    """
    screened = []
    for guide in _starting_shapes(problem, starts, seed):
        try:
            screened.append((plan_along(problem, guide, **SCREEN).cost, guide))
        except g.PlanningError:
            continue
    if not screened:
        raise AssertionError(f"none of the {starts} multi-starts found a feasible path")
    lowest = min(c for c, _ in screened)
    best, full = None, 0
    for cost, guide in screened:
        if cost > lowest * (1.0 + POLISH_MARGIN):
            continue
        full += 1
        try:
            p = plan_along(problem, guide)
        except g.PlanningError:
            continue
        if best is None or p.cost < best.cost:
            best = p
    if best is None:
        raise AssertionError("no screened multi-start could be refined in full")
    return best, full
