"""The value of re-planning in one campaign run: the same world flown three ways (issue 26).

A campaign of a re-planning scenario (threats with ``appears_at``, ``appears_within`` or
``known_position``, :mod:`rosefly.sim.missions.replanning`) flies each run (b) with re-planning, as
any campaign does. :func:`replanning_value` flies the same realised world twice more:

(a) **ignoring**: the take-off plan (the campaign's nominal task, the threats known at take-off where the
    planner is told they are) flown to the end, learning nothing in flight;
(c) **clairvoyant**: the plan that knew every threat at its true (this run's drawn) position at take-off.

The run's record then holds ``realised_ignoring`` (a) and ``realised_clairvoyant`` (c), the realised planar
exposures, and ``replanning_fraction`` = (a - b) / (a - c): the fraction of the saving the clairvoyant plan
makes over the ignoring one that re-planning achieves (1: all of it; 0: none; above 1: re-planning did
better than the clairvoyant take-off plan, which it may, flying a path planned later from the true pose).
It is undefined (None) when a vehicle of any of the three flights did not arrive, or when the ignoring
plan loses nothing against the clairvoyant one (``a - c`` at most :data:`NO_SAVING` of ``a``: a pop-up
that the take-off plan passes far from, so the ratio would divide noise by noise). The campaign reports
its percentiles like any metric (:mod:`rosefly.sim.reports.campaign_report`).

With logs kept (``fly_runs(..., logs_dir=)``), (a) and (c) are logged beside the run's own log, as
``<name>-run<index>-ignoring.mcap`` and ``-clairvoyant.mcap``: the fraction can be recomputed from the three
logs' exposures (tests/test_replanning_campaign.py does).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

from ..logs.status import Status
from ..logs.summary import VehicleRecord
from ..missions.task import VehicleTask
from ..scenario.model import Scenario

__all__ = ["NO_SAVING", "VARIANTS", "is_replanning", "replanning_value", "saving_fraction", "variant_log_name"]

NO_SAVING = 1e-6
"""``a - c`` at most this fraction of ``a``: no saving to take a fraction of (the fraction is undefined)."""

VARIANTS = ("ignoring", "clairvoyant")
"""The two flights beyond the run's own, in the order flown; their logs' name suffixes."""


def is_replanning(scenario: Scenario) -> bool:
    """Whether ``scenario`` flies the re-planning mission (its runs get the value of re-planning)."""
    return getattr(scenario.mission, "name", None) == "replanning"


def saving_fraction(ignoring: float | None, replanned: float | None, clairvoyant: float | None) -> float | None:
    """``(a - b) / (a - c)`` of the realised exposures a, b, c; None when undefined (see the module notes)."""
    if ignoring is None or replanned is None or clairvoyant is None:
        return None
    a, b, c = float(ignoring), float(replanned), float(clairvoyant)
    if not all(math.isfinite(x) for x in (a, b, c)) or a - c <= NO_SAVING * abs(a):
        return None
    return (a - b) / (a - c)


def replanning_value(scenario: Scenario, tasks: Sequence[VehicleTask], replanned: Sequence[VehicleRecord],
                     fly_variant: Callable[[str, tuple[VehicleTask, ...]], Sequence[VehicleRecord]],
                     true_threats: Sequence) -> list[dict[str, float | None]]:
    """Per vehicle, the run's re-planning numbers.

    ``realised_ignoring`` (a), ``realised_clairvoyant`` (c) and ``replanning_fraction`` (:func:`saving_fraction`).

    Parameters
    ----------
    scenario : Scenario
        The nominal scenario.
    tasks : sequence of VehicleTask
        The run's tasks (the re-planning mission's: each holds the take-off plan).
    replanned : sequence of VehicleRecord
        The run's own flight's reports (b), in scenario order.
    fly_variant : callable
        ``fly_variant(name, tasks) -> reports``: flies the run's world with other tasks (its log named by
        ``name``, one of :data:`VARIANTS`).
    true_threats : sequence of Threat
        The run's true threats (the clairvoyant plan's).
    """
    from ..missions.replanning import clairvoyant_plan

    ignoring = fly_variant("ignoring", tuple(VehicleTask(t.plan) for t in tasks))
    clairvoyant = fly_variant("clairvoyant", tuple(VehicleTask(clairvoyant_plan(scenario, i, true_threats))
                                                   for i in range(len(scenario.vehicles))))
    out = []
    for a, b, c in zip(ignoring, replanned, clairvoyant):
        arrived = all(Status.of(v.status) is Status.ARRIVED for v in (a, b, c))
        out.append({"realised_ignoring": a.realised_planar, "realised_clairvoyant": c.realised_planar,
                    "replanning_fraction": saving_fraction(a.realised_planar, b.realised_planar, c.realised_planar)
                    if arrived else None})
    return out


def variant_log_name(scenario: Scenario, index: int, variant: str) -> str:
    """The log name of run ``index``'s ``variant`` flight (beside the run's own ``<name>-run<index>.mcap``)."""
    return f"{scenario.name}-run{index:07d}-{variant}.mcap"

