"""The ``rosefly`` command line: a thin layer over sim's functions.

Every subcommand prints a table (or JSON with ``--json``). Errors that come from the user's input
(a bad scenario file, an impossible plan, an unknown aircraft, a broken log) print one line
naming the file and field and exit with status 2; a flight in which a vehicle does not arrive
exits with status 1.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import warnings
from collections.abc import Sequence
from pathlib import Path

from rosefly import guidance
from rosefly.aircraft import AircraftError

from .runs.batch import strict_json
from .logs.flight_log import FlightLogError
from .reports.regress import RegressError
from .reports.replay import ReplayError
from .scenario import Scenario, ScenarioError, load_scenario
from .reports.tables import Column, format_table

__all__ = ["main", "build_parser"]

PLAN_COLUMNS = (Column("vehicle", "vehicle"), Column("method", "method"), Column("cost", "cost", ".6g"),
                Column("length_m", "length", ".1f"), Column("departure_deg", "departure_deg", ".2f"),
                Column("arrival_deg", "arrival_deg", ".2f"), Column("lambda", "lambda", ".4g"))

REPORT_COLUMNS = (Column("vehicle", "name"), Column("aircraft", "aircraft"), Column("status", "status"),
                  Column("law", "guidance_law"), Column("planned", "planned_cost", ".5g"),
                  Column("planar", "realised_planar", ".5g"), Column("slant", "realised_slant", ".5g"),
                  Column("ratio", "ratio", ".4f"), Column("length_m", "planned_length", ".0f"),
                  Column("flown_m", "flown_length", ".0f"), Column("time_s", "flight_time", ".1f"),
                  Column("miss_m", "miss_distance", ".1f"), Column("sat_s", "max_saturation_time", ".1f"))

BATCH_COLUMNS = (Column("scenario", "scenario"),) + REPORT_COLUMNS


def _plan_rows(scenario: Scenario) -> list[dict[str, object]]:
    from .flight import plan_scenario

    rows = []
    for spec, p in zip(scenario.vehicles, plan_scenario(scenario)):
        rows.append({"vehicle": spec.name, **p.summary()})
    return rows


def _with_degrees(row: dict[str, object]) -> dict[str, object]:
    """A plan row with its courses also in degrees true, in [0, 360) (for the table)."""
    return {**row, "departure_deg": math.degrees(float(row["departure_course"])) % 360.0,
            "arrival_deg": math.degrees(float(row["arrival_course"])) % 360.0}


def _print_json(value: object) -> None:
    """Strict JSON on stdout: non-finite numbers as null, as in summary.json (``NaN`` is not JSON)."""
    print(json.dumps(strict_json(value), indent=2, allow_nan=False))


def _cmd_plan(args: argparse.Namespace) -> int:
    scenario = load_scenario(args.scenario)
    if args.curve and len(scenario.threats) != 1:  # before planning: the direct method can take seconds
        raise ScenarioError(scenario.source, "threats", "--curve draws the cost-length curve J*(L) around exactly "
                            f"one threat; the scenario has {len(scenario.threats)}")
    rows = _plan_rows(scenario)
    if args.curve:
        from .reports.curves import write_cost_length_curves

        for line in write_cost_length_curves(scenario, Path(args.out)):
            print(line)
    if args.json:
        _print_json(rows)
    else:
        print(format_table([_with_degrees(r) for r in rows], PLAN_COLUMNS))
    return 0


def _cmd_fly(args: argparse.Namespace) -> int:
    from .flight import fly
    from .reports.pictures import flight_png

    scenario = load_scenario(args.scenario)
    result = fly(scenario, logs_dir=args.logs)
    png = flight_png(result.log_path, result.log_path.with_suffix(".png"))
    rrd = None
    if args.replay:
        from .reports.replay import replay

        rrd = replay(result.log_path)
    rows = [v.to_dict() for v in result.vehicles]
    if args.json:
        _print_json({"scenario": result.scenario, "log": str(result.log_path), "png": str(png),
                     "rrd": str(rrd) if rrd else None, "vehicles": rows})
    else:
        print(format_table(rows, REPORT_COLUMNS))
        print(f"log: {result.log_path}\npicture: {png}" + (f"\nrecording: {rrd}" if rrd else ""))
    return 0 if result.ok else 1


def _cmd_batch(args: argparse.Namespace) -> int:
    from .runs.batch import run_batch

    result = run_batch(args.paths or ["scenarios"], jobs=args.jobs, logs_dir=args.logs, replay=args.replay,
                       progress=sys.stderr)
    summary = result.summary()
    if args.report:
        from .reports.pictures import batch_report

        report = batch_report(summary, result.logs_dir)
    if args.json:
        _print_json(summary)
    else:
        rows = [{"scenario": o.scenario or o.file, **v} for o in result.outcomes for v in o.vehicles]
        print(format_table(rows, BATCH_COLUMNS))
        for o in result.outcomes:
            if o.error:
                print(f"FAILED {o.file}: {o.error}")
        print(f"{len(result.outcomes)} scenarios, {sum(not o.ok for o in result.outcomes)} not ok (an error, or a "
              f"vehicle that did not arrive), {result.wall_time:.1f} s on {result.jobs} "
              f"process{'es' if result.jobs != 1 else ''}")
        print(f"logs and summaries: {result.logs_dir}" + (f"\nreport: {report}" if args.report else ""))
    return 0 if result.ok else 1


def _cmd_replay(args: argparse.Namespace) -> int:
    from .reports.replay import replay

    out = replay(Path(args.log), Path(args.output) if args.output else None, spawn=args.spawn)
    print(out)
    return 0


def _cmd_figures(args: argparse.Namespace) -> int:
    from .reports.figures import write_figures

    for path in write_figures(Path(args.out)):
        print(path)
    return 0


def _cmd_regress(args: argparse.Namespace) -> int:
    from .reports.regress import regress_command

    return regress_command(Path(args.baseline), [Path(p) for p in args.paths], update=args.update,
                           jobs=args.jobs, logs_dir=Path(args.logs))


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``rosefly``."""
    parser = argparse.ArgumentParser(prog="rosefly", description="Threat-aware path planning, flown on JSBSim.")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("plan", help="plan every vehicle of a scenario without flying")
    p.add_argument("scenario", type=Path)
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    p.add_argument("--curve", action="store_true", help="also print and draw the cost-length curve J*(L)")
    p.add_argument("--out", default="logs/curves", help="folder for --curve pictures (default logs/curves)")
    p.set_defaults(run=_cmd_plan)

    p = sub.add_parser("fly", help="fly one scenario and report planned against realised exposure")
    p.add_argument("scenario", type=Path)
    p.add_argument("--json", action="store_true")
    p.add_argument("--logs", default="logs", help="folder for the MCAP log and picture (default logs)")
    p.add_argument("--replay", action="store_true", help="also write the Rerun recording (.rrd)")
    p.set_defaults(run=_cmd_fly)

    p = sub.add_parser("batch", help="fly every scenario under the paths in a process pool")
    p.add_argument("paths", nargs="*", help="scenario files or folders (default scenarios/)")
    p.add_argument("-j", "--jobs", type=int, default=None, help="worker processes (default: one per core)")
    p.add_argument("--json", action="store_true")
    p.add_argument("--logs", default="logs/batch", help="folder for logs and summaries (default logs/batch)")
    p.add_argument("--replay", action="store_true", help="also write each flight's Rerun recording")
    p.add_argument("--no-report", dest="report", action="store_false", help="skip report.md")
    p.set_defaults(run=_cmd_batch)

    p = sub.add_parser("replay", help="turn a flight log into a Rerun recording")
    p.add_argument("log", type=Path)
    p.add_argument("-o", "--output", help="the .rrd to write (default: next to the log)")
    p.add_argument("--spawn", action="store_true", help="open the Rerun viewer (needs a display)")
    p.set_defaults(run=_cmd_replay)

    p = sub.add_parser("figures", help="redraw the dissertation's characteristic figures from our planners")
    p.add_argument("--out", default="logs/figures", help="folder (default logs/figures)")
    p.set_defaults(run=_cmd_figures)

    p = sub.add_parser("regress", help="compare realised exposure with a baseline")
    p.add_argument("baseline", type=Path)
    p.add_argument("paths", nargs="*", help="scenario files/folders, or a batch's summary.json (default scenarios/)")
    p.add_argument("--update", action="store_true", help="write the baseline from this run")
    p.add_argument("-j", "--jobs", type=int, default=None)
    p.add_argument("--logs", default="logs/regress", help="folder for the flights' logs (default logs/regress)")
    p.set_defaults(run=_cmd_regress)
    return parser


def _show_warning(message: Warning | str, category: type[Warning], filename: str, lineno: int,
                  file: object = None, line: str | None = None) -> None:
    """Warnings (e.g. a planner that stopped early) as one line on stderr, without source lines."""
    print(f"rosefly: warning: {message}", file=sys.stderr)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``rosefly`` console script; returns the exit status."""
    args = build_parser().parse_args(argv)
    with warnings.catch_warnings():  # restores the caller's warning display when main() is called in-process
        warnings.showwarning = _show_warning
        try:
            return args.run(args)
        except (ScenarioError, guidance.PlanningError, AircraftError, FlightLogError, ReplayError, RegressError,
                OSError) as exc:
            print(f"rosefly: error: {exc}", file=sys.stderr)
            return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
