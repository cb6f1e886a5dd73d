"""Issue 10's acceptance sweep: the global planner is never trapped (``make accept``; not in ``make test``).

Over 50 seeded random fields of 3-10 radars with length budgets of 1.1-2 times the distance
(:func:`multi_start.random_field`), the global planner's cost (its defaults: 2048 samples) is never
above the best of 20 seeded multi-starts of the direct method (:func:`multi_start.screened_multi_start`,
the same 2048 samples) by more than 1e-4 relative; the sweep prints how often it is strictly better
(by more than 1e-6, the refinement's tolerance). The fields run in parallel processes
(``ROSEFLY_ACCEPT_JOBS``, default the number of cores); about 50 s of CPU per field.
"""

from __future__ import annotations

import os
import time
from concurrent.futures import ProcessPoolExecutor

import pytest

from rosefly.guidance.planners.global_planner import plan_global

from multi_start import random_field, screened_multi_start

pytestmark = pytest.mark.accept

FIELDS = 50
STARTS = 20
MATCH = 1e-4       # the bound on global's excess over the best multi-start, relative
STRICTLY = 1e-6    # the refinement's tolerance: a smaller difference is a tie


def _field(seed: int) -> tuple[int, int, float, float, float, float, float, int]:
    """Field ``seed``: (seed, radars, budget, global cost, best multi-start cost, CPU s of each, full refinements)."""
    problem = random_field(seed)
    start = time.process_time()
    p = plan_global(problem)
    t_global = time.process_time() - start
    start = time.process_time()
    m, full = screened_multi_start(problem, STARTS, seed)
    t_multi = time.process_time() - start
    assert p.length <= problem.max_length * (1.0 + 1e-8)
    print(f"  (field {seed} done: {p.cost / m.cost - 1.0:+.2e}, {t_global:.2f} s / {t_multi:.1f} s)", flush=True)
    return seed, len(problem.threats), problem.max_length, p.cost, m.cost, t_global, t_multi, full


def test_global_is_never_above_the_best_of_twenty_multi_starts_over_fifty_fields():
    jobs = int(os.environ.get("ROSEFLY_ACCEPT_JOBS", os.cpu_count() or 1))
    started = time.perf_counter()
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        rows = list(pool.map(_field, range(FIELDS)))
    wall = time.perf_counter() - started
    gaps = []
    for seed, n, budget, cost, best, t_global, t_multi, full in rows:
        gap = cost / best - 1.0
        gaps.append(gap)
        print(f"field {seed:2d}: {n:2d} radars, budget {budget:.3f}: global {cost:.10g} ({t_global:.2f} s), best of "
              f"{STARTS} {best:.10g} ({t_multi:.1f} s, {full} refined in full): {gap:+.2e}")
    better = sum(gap < -STRICTLY for gap in gaps)
    above = [(seed, gap) for (seed, *_), gap in zip(rows, gaps) if gap > MATCH]
    print(f"{FIELDS} fields: global strictly better (by > {STRICTLY:g}) in {better}, tied in "
          f"{sum(abs(g) <= STRICTLY for g in gaps)}, above by > {MATCH:g} in {len(above)}; largest excess "
          f"{max(gaps):+.2e}; global {sum(r[5] for r in rows):.0f} s, multi-starts {sum(r[6] for r in rows):.0f} s "
          f"of CPU; {wall:.0f} s wall on {jobs} processes")
    assert not above, f"global above the best multi-start by more than {MATCH:g}: {above}"
