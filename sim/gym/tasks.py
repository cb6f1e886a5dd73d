"""Randomised tasks for training: a scenario's ``[dispersions]`` drawn into new problems, each with its optimum.

A campaign (:mod:`rosefly.sim.runs.campaign`) plans against the nominal threats and meters the true
ones: planning under uncertainty. A drawn *task* is the other use of the same draws: the drawn world
is the problem. Run ``index`` of the file's master seed (:func:`rosefly.sim.dispersions.realise`,
the campaign's run ``index`` draw for draw) gives the true threats, wind and start position; the
task's scenario has them, and its optimum is planned for them (:func:`rosefly.sim.missions.plan_scenario`),
so that the regret of a drawn episode is measured against the best that world allows. The initial
heading and airspeed errors and the turbulence of the draw are flown as a campaign flies them.
Tasks are cached by index (the closed form plans in microseconds, a global plan in seconds).
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import replace
from typing import NamedTuple

from ..dispersions import Realisation, RunWorldError, realise
from ..missions.plan import plan_scenario
from ..missions.task import VehicleTask
from ..scenario.model import Scenario

__all__ = ["DrawnTask", "TaskDraws"]


class DrawnTask(NamedTuple):
    """One drawn problem.

    Attributes
    ----------
    index : int
        The run of the file's master seed it was drawn as.
    scenario : Scenario
        The drawn world: true threats, wind and start position (no ``[dispersions]``).
    tasks : tuple of VehicleTask
        Its plan, the optimum of the drawn problem.
    realisation : Realisation
        What the flight adds to the drawn world: the heading and airspeed errors and the turbulence
        (the start position error is in ``scenario`` already).
    """

    index: int
    scenario: Scenario
    tasks: tuple[VehicleTask, ...]
    realisation: Realisation


class TaskDraws:
    """The drawn tasks of a scenario with a ``[dispersions]`` section.

    Parameters
    ----------
    scenario : Scenario
    cache_size : int
        Tasks kept (least recently used dropped first).

    Raises
    ------
    ValueError
        A scenario without ``[dispersions]``.
    """

    def __init__(self, scenario: Scenario, cache_size: int = 256) -> None:
        if scenario.dispersions is None:
            raise ValueError(f"{scenario.name!r} has no [dispersions] section: no tasks to draw "
                             "(a campaign file has one, see scenarios/FORMAT.md#dispersions)")
        self.scenario = scenario
        self.cache_size = int(cache_size)
        self._cache: OrderedDict[int, DrawnTask] = OrderedDict()

    def task(self, index: int) -> DrawnTask:
        """Run ``index``'s task (planned once, then cached).

        Raises
        ------
        RunWorldError
            The draw puts a threat on the start or the goal.
        """
        if index in self._cache:
            self._cache.move_to_end(index)
            return self._cache[index]
        nominal = self.scenario
        drawn = realise(nominal, nominal.dispersions, index)
        world = drawn.world(nominal)  # the true threats and wind; RunWorldError for a threat on a start or goal
        vehicles = tuple(replace(v, start=(v.start[0] + de, v.start[1] + dn))
                         for v, (de, dn, _, _) in zip(world.vehicles, drawn.start_errors))
        scenario = replace(world, vehicles=vehicles, dispersions=None)
        rest = replace(drawn, start_errors=tuple((0.0, 0.0, dh, dv) for _, _, dh, dv in drawn.start_errors))
        task = DrawnTask(index, scenario, tuple(plan_scenario(scenario)), rest)
        self._cache[index] = task
        if len(self._cache) > self.cache_size:
            self._cache.popitem(last=False)
        return task

    def draw(self, rng, attempts: int = 100) -> DrawnTask:
        """A task of a run index drawn from ``rng`` (a ``numpy.random.Generator``: reproducible from its
        seed); a draw that puts a threat on the start or goal is drawn again (up to ``attempts`` times)."""
        for _ in range(attempts):
            index = int(rng.integers(0, 2**31))
            try:
                return self.task(index)
            except RunWorldError:
                continue
        raise RunWorldError(f"{attempts} draws of {self.scenario.name!r} in a row put a threat on a start or goal; "
                            "narrow the threats' or the starts' dispersion")
