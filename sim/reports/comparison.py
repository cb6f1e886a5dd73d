"""Read-back parts of the batch report: the candidates of global plans and the comparison of methods.

Both come from the flight logs (MCAP) the batch wrote, not from the summary:

* **Candidates.** A global plan logs its best path in every homotopy class it found; the report
  lists them under the scenario's picture (:func:`candidate_lines`).
* **Same problem, different methods.** Scenarios whose vehicles fly the same problem (the same
  threats, start and goal, as logged) with different planners are grouped, and their planned and
  realised exposure tabulated side by side (:func:`comparison_groups`, :func:`comparison_lines`).
  No scenario field declares the grouping: the problem itself is the key, so a user comparing
  planners only writes one scenario per method (e.g. ``radar_field_global.toml``,
  ``radar_field_minimax.toml``, ``radar_field_direct.toml``). The length budget is not part of the
  key (it is not logged): the planned length column shows it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from ..logs.reader import FlightLog, PlanRecord, read_flight_log
from ..logs.schema import FlightLogError
from ..logs.summary import RunSummary

__all__ = ["MethodRow", "ComparisonGroup", "read_logs", "problem_key", "comparison_groups", "comparison_lines",
           "candidate_lines", "COMPARISON_HEADING"]

COMPARISON_HEADING = "Same problem, different methods"
"""Heading of the comparison section of ``report.md``."""

# Positions agree to this many metres (logged floats of the same scenario numbers agree exactly).
_POSITION_DIGITS = 3
_KM = 1000.0


@dataclass(frozen=True)
class MethodRow:
    """One vehicle's plan and flight in a comparison group.

    Attributes
    ----------
    scenario, vehicle, method : str
    classes : int
        Homotopy classes the planner reported (0 for planners that report none).
    planned : float
        Planned exposure.
    realised : float
        Realised planar exposure (NaN without states).
    planned_length : float
        m.
    """

    scenario: str
    vehicle: str
    method: str
    classes: int
    planned: float
    realised: float
    planned_length: float

    @property
    def ratio(self) -> float:
        """Realised over planned exposure."""
        return self.realised / self.planned if self.planned > 0.0 else math.nan


@dataclass(frozen=True)
class ComparisonGroup:
    """Vehicles of different scenarios that flew the same problem, cheapest realised exposure first."""

    threats: int
    start: tuple[float, float]
    goal: tuple[float, float]
    rows: tuple[MethodRow, ...]


def read_logs(summary: RunSummary, root: Path) -> dict[int, FlightLog]:
    """The flight logs of a summary's scenarios, by index; a missing or unreadable log is left out
    (the scenario's own section reports its failure)."""
    out = {}
    for index, entry in enumerate(summary.scenarios):
        if not entry.log:
            continue
        path = Path(entry.log)
        path = path if path.is_absolute() else root / path
        try:
            out[index] = read_flight_log(path)
        except (FlightLogError, OSError):
            continue
    return out


def problem_key(log: FlightLog, plan: PlanRecord) -> tuple:
    """The problem a plan solves, as logged: its threats, start and goal (rounded to a millimetre)."""
    def point(p) -> tuple[float, float]:
        return (round(float(p[0]), _POSITION_DIGITS), round(float(p[1]), _POSITION_DIGITS))

    threats = tuple(sorted((t.kind, round(t.east, _POSITION_DIGITS), round(t.north, _POSITION_DIGITS),
                            round(t.up, _POSITION_DIGITS), t.power, t.exponent) for t in log.threats))
    return threats, point(plan.path[0]), point(plan.path[-1])


def comparison_groups(summary: RunSummary, logs: Mapping[int, FlightLog]) -> list[ComparisonGroup]:
    """Groups of vehicles from two or more scenarios flying the same problem, in summary order."""
    groups: dict[tuple, list[MethodRow]] = {}
    for index, log in sorted(logs.items()):
        entry = summary.scenarios[index]
        for name, track in log.vehicles.items():
            if track.plan is None:
                continue
            states = track.states
            realised = float(states["exposure_planar"][-1]) if len(states["time"]) else math.nan
            row = MethodRow(scenario=entry.scenario or entry.file, vehicle=name, method=track.plan.method,
                            classes=len(track.plan.candidates), planned=track.plan.cost, realised=realised,
                            planned_length=track.plan.length)
            groups.setdefault(problem_key(log, track.plan), []).append(row)
    out = []
    for (threats, start, goal), rows in groups.items():
        if len({r.scenario for r in rows}) < 2:
            continue
        rows.sort(key=lambda r: (math.isnan(r.realised), r.realised))
        out.append(ComparisonGroup(threats=len(threats), start=start, goal=goal, rows=tuple(rows)))
    return out


def _number(value: float, fmt: str) -> str:
    return "–" if not math.isfinite(value) else format(value, fmt)


def comparison_lines(groups: list[ComparisonGroup]) -> list[str]:
    """The Markdown section comparing methods on each shared problem (empty without groups)."""
    if not groups:
        return []
    lines = [f"## {COMPARISON_HEADING}", "",
             "Scenarios flying the same problem (threats, start and goal as logged) with different planners, "
             "cheapest realised exposure first; \"x best\" is the realised exposure over the group's best.", ""]
    for g in groups:
        lines += [f"**{g.threats} threats, start ({g.start[0]:g}, {g.start[1]:g}) m, goal "
                  f"({g.goal[0]:g}, {g.goal[1]:g}) m**", "",
                  "| scenario | vehicle | method | classes found | planned exposure | realised exposure | "
                  "realised/planned | x best | planned length (km) |",
                  "|---|---|---|---|---|---|---|---|---|"]
        best = g.rows[0].realised
        for r in g.rows:
            times = r.realised / best if best > 0.0 else math.nan
            lines.append(f"| {r.scenario} | {r.vehicle} | {r.method} | {r.classes or '–'} | {r.planned:.4g} | "
                         f"{_number(r.realised, '.4g')} | {_number(r.ratio, '.4f')} | {_number(times, '.4g')} | "
                         f"{r.planned_length / _KM:.3f} |")
        lines.append("")
    return lines


def candidate_lines(log: FlightLog) -> list[str]:
    """A Markdown table of each vehicle's logged candidates (a global plan's homotopy classes)."""
    lines = []
    for name, track in log.vehicles.items():
        plan = track.plan
        if plan is None or not plan.candidates:
            continue
        lines += [f"Candidates of {name}'s {plan.method} plan, one per homotopy class (threats by their index "
                  "in the scenario):", "",
                  "| class: threats on the left | on the right | planned exposure | length (km) | chosen |",
                  "|---|---|---|---|---|"]
        for k, c in enumerate(plan.candidates):
            left = ", ".join(str(i) for i in c.left) or "–"
            right = ", ".join(str(i) for i in c.right) or "–"
            lines.append(f"| {left} | {right} | {c.cost:.6g} | {c.length / _KM:.3f} | {'yes' if k == 0 else ''} |")
        lines.append("")
    return lines
