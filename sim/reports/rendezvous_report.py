"""The rendezvous report: arrivals and exposure of a rendezvous flown, against its plan and the baseline.

:func:`rosefly.sim.runs.rendezvous.fly_rendezvous` flies a rendezvous scenario
(:mod:`rosefly.sim.missions.rendezvous`) as declared (the composite optimum ``T*``), and, for
comparison, the literature's baseline (every vehicle at its own optimum, the early ones stretched to
the latest arrival) and, optionally, the composite with the time-of-arrival control off; it gives a
:class:`RendezvousReport`. :func:`report_markdown` writes, for each flight, every vehicle's scheduled
and realised arrival time and its error, the spread of the arrivals (latest less earliest), planned and
realised exposure per vehicle and in total, and says which vehicles' speed ranges could not absorb
their arrival errors (the arrival control asked for an airspeed outside ``[min_speed, max_speed]``:
``speed_limited_time`` of :mod:`rosefly.sim.missions.arrival_meter`). This module reads what was
flown; it flies nothing.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from rosefly.guidance.missions.rendezvous import RendezvousPlan

from ..logs.files import atomic_output

__all__ = ["ArrivalRow", "FlownRendezvous", "RendezvousReport", "report_markdown", "write_report"]


@dataclass(frozen=True)
class ArrivalRow:
    """One vehicle of a rendezvous flown.

    Attributes
    ----------
    name, status : str
    scheduled, arrival_time, arrival_error : float
        Scheduled arrival, realised arrival (the closest approach to the goal) and their difference, s.
    planned_cost, realised_cost : float
        Planned exposure and the planar exposure received in flight.
    speed_limited_time : float
        s during which the arrival control asked for an airspeed outside the vehicle's range.
    """

    name: str
    status: str
    scheduled: float
    arrival_time: float
    arrival_error: float
    planned_cost: float
    realised_cost: float
    speed_limited_time: float

    @property
    def ratio(self) -> float:
        """Realised over planned exposure."""
        return self.realised_cost / self.planned_cost


@dataclass(frozen=True)
class FlownRendezvous:
    """One flight of a rendezvous scenario.

    Attributes
    ----------
    scheme : str
        ``"composite"`` or ``"baseline"``.
    time_control : bool
    rows : tuple of ArrivalRow
        The participating vehicles, in the rendezvous's order.
    log_path : pathlib.Path
    """

    scheme: str
    time_control: bool
    rows: tuple[ArrivalRow, ...]
    log_path: Path

    @property
    def spread(self) -> float:
        """Latest less earliest arrival, s."""
        times = [r.arrival_time for r in self.rows]
        return max(times) - min(times)

    @property
    def worst_error(self) -> float:
        """Largest |arrival error|, s."""
        return max(abs(r.arrival_error) for r in self.rows)

    @property
    def planned_total(self) -> float:
        """Sum of the planned exposures."""
        return sum(r.planned_cost for r in self.rows)

    @property
    def realised_total(self) -> float:
        """Sum of the realised exposures."""
        return sum(r.realised_cost for r in self.rows)

    def unabsorbed(self, tolerance: float) -> tuple[ArrivalRow, ...]:
        """Vehicles off schedule by more than ``tolerance`` s whose speed range limited the control."""
        return tuple(r for r in self.rows if abs(r.arrival_error) > tolerance and r.speed_limited_time > 0.0)


@dataclass(frozen=True)
class RendezvousReport:
    """A rendezvous flown: the composite optimum, and the flights it is compared with.

    Attributes
    ----------
    scenario : str
    plan : RendezvousPlan
    composite : FlownRendezvous
        ``T*`` flown as the file declares (time control as declared).
    baseline : FlownRendezvous or None
        The literature's baseline flown with the same time control; None when it was not flown or
        does not exist (``baseline_reason``).
    uncontrolled : FlownRendezvous or None
        ``T*`` flown with the time control off (when asked for).
    baseline_reason : str
    """

    scenario: str
    plan: RendezvousPlan
    composite: FlownRendezvous
    baseline: FlownRendezvous | None
    uncontrolled: FlownRendezvous | None
    baseline_reason: str = ""


def _table(flown: FlownRendezvous, tolerance: float) -> list[str]:
    lines = ["| vehicle | status | scheduled (s) | arrived (s) | error (s) | planned exposure | realised exposure "
             "| realised/planned | speed-limited (s) |", "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in flown.rows:
        lines.append(f"| {r.name} | {r.status} | {r.scheduled:.2f} | {r.arrival_time:.2f} | {r.arrival_error:+.2f} | "
                     f"{r.planned_cost:.5g} | {r.realised_cost:.5g} | {r.ratio:.4f} | {r.speed_limited_time:.1f} |")
    lines.append(f"| **total** | | | spread {flown.spread:.2f} | worst {flown.worst_error:.2f} | "
                 f"{flown.planned_total:.5g} | {flown.realised_total:.5g} | "
                 f"{flown.realised_total / flown.planned_total:.4f} | |")
    if not flown.time_control:  # the speed-limited column is then what the control would have asked for
        lines += ["", "No time-of-arrival control: each vehicle held its planned airspeed (speed-limited: the time "
                  "the control would have asked for an airspeed outside the vehicle's range)."]
    for r in flown.unabsorbed(tolerance) if flown.time_control else ():
        lines.append("")
        lines.append(f"**{r.name}**: its speed range could not absorb the arrival error: the arrival control asked "
                     f"for an airspeed outside it for {r.speed_limited_time:.1f} s and it arrived "
                     f"{abs(r.arrival_error):.2f} s {'late' if r.arrival_error > 0 else 'early'}.")
    return lines


def report_markdown(report: RendezvousReport, tolerance: float = 1.0) -> str:
    """The report as Markdown; ``tolerance`` (s) is the arrival error beyond which a vehicle is off schedule."""
    p = report.plan
    lines = [f"# Rendezvous: {report.scenario}", "",
             f"Objective `{p.objective}`: common arrival time T* = {p.arrival_time:.2f} s (feasible "
             f"{p.interval[0]:.2f} to {p.interval[1]:.2f} s); planned total exposure {p.total_cost:.5g}.", ""]
    if p.baseline is not None:
        lines += [f"Baseline (own optima, the early vehicles stretched to the latest arrival, "
                  f"{p.baseline.arrival_time:.2f} s): planned total {p.baseline.total_cost:.5g}; the composite "
                  f"optimum saves {p.savings:.4g} ({p.savings / p.baseline.total_cost:.3%}).", ""]
    else:
        lines += [f"No baseline: {p.baseline_reason}.", ""]
    title = "with" if report.composite.time_control else "without"
    lines += [f"## Composite optimum, flown {title} time-of-arrival control", ""] + _table(report.composite, tolerance)
    if report.baseline is not None:
        b = report.baseline
        lines += ["", f"## Baseline, flown {'with' if b.time_control else 'without'} time-of-arrival control", ""]
        lines += _table(b, tolerance)
        lines += ["", f"Realised total: composite {report.composite.realised_total:.5g}, baseline "
                  f"{b.realised_total:.5g} (the composite saves "
                  f"{(b.realised_total - report.composite.realised_total) / b.realised_total:.3%} as flown)."]
    if report.uncontrolled is not None:
        lines += ["", "## Composite optimum, flown without time-of-arrival control", ""]
        lines += _table(report.uncontrolled, tolerance)
        lines += ["", f"Arrival spread: {report.composite.spread:.2f} s with control, "
                  f"{report.uncontrolled.spread:.2f} s without."]
    return "\n".join(lines) + "\n"


def write_report(report: RendezvousReport, path: Path | str, tolerance: float = 1.0) -> Path:
    """Write :func:`report_markdown` to ``path`` (atomically); returns the path."""
    path = Path(path)
    with atomic_output(path) as out:
        out.write(report_markdown(report, tolerance).encode("utf-8"))
    return path
