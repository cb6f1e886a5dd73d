"""The ``rosefly`` command line: a thin layer over sim's functions, holding all printing and exit codes.

Every subcommand prints a table (or JSON with ``--json``). Errors that come from the user's input
(a bad scenario file, an impossible plan, an unknown aircraft, a broken log, summary or baseline)
print one line naming the file and field and exit with status 2; a flight in which a vehicle
does not arrive, or a regression, exits with status 1. A batch (or regression run) stopped by
SIGINT or SIGTERM writes its summary and exits with status 130 (128 + SIGINT), as does any
command stopped by Ctrl-C; an output that cannot be written (a full disk, an I/O error:
a log, picture, recording or figure) stops the command with one line naming the file and the cause
and exit status 3; a ``-j`` that is not a whole number >= 1 exits 2. Warnings raised while a command runs are
printed after it as one line each (``rosefly: warning: ...``), without replacing the caller's
warning display.

Each command imports what it needs when it runs: ``rosefly --help`` and ``rosefly plan`` load
neither JSBSim, Rerun nor matplotlib.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import warnings
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING

from .logs.files import is_storage_error
from .logs.status import Status
from .logs.summary import strict_json
from .runs.interrupts import INTERRUPTED_STATUS
from .reports.tables import Column, format_table

if TYPE_CHECKING:  # annotations only: the command line imports what a command needs when it runs
    from .missions.task import VehicleTask
    from .scenario.model import Scenario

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


def _plan_rows(scenario: Scenario, tasks: Sequence[VehicleTask]) -> list[dict[str, object]]:
    """One row per vehicle: its task's summary (the plan's, with a schedule's fields)."""
    return [{"vehicle": spec.name, **t.summary()} for spec, t in zip(scenario.vehicles, tasks)]


def _with_degrees(row: dict[str, object]) -> dict[str, object]:
    """A plan row with its courses also in degrees true, in [0, 360) (for the table)."""
    return {**row, "departure_deg": math.degrees(float(row["departure_course"])) % 360.0,
            "arrival_deg": math.degrees(float(row["arrival_course"])) % 360.0}


def _print_json(value: object) -> None:
    """Strict JSON on stdout: non-finite numbers as null, as in summary.json (``NaN`` is not JSON)."""
    print(json.dumps(strict_json(value), indent=2, allow_nan=False))


def _cmd_plan(args: argparse.Namespace) -> int:
    from .scenario import ScenarioError, load_scenario

    scenario = load_scenario(args.scenario)
    if args.curve and len(scenario.threats) != 1:  # before planning: the direct method can take seconds
        raise ScenarioError(scenario.source, "threats", "--curve draws the cost-length curve J*(L) around exactly "
                            f"one threat; the scenario has {len(scenario.threats)}")
    from .missions.plan import plan_scenario

    from .scenario.terrain_table import check_paths

    tasks = plan_scenario(scenario)  # what fly flies: a rendezvous's plans, not each vehicle's own
    check_paths(scenario, tasks)  # over [terrain]: a path below it is refused, as fly refuses it
    rows = _plan_rows(scenario, tasks)
    if args.candidates:
        from .reports.pictures import candidates_png

        for spec, t in zip(scenario.vehicles, tasks):
            print(f"picture: {candidates_png(t.plan, Path(args.out) / f'{scenario.name}-{spec.name}-candidates.png')}")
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
    from .logs.files import sweep_stale, sweep_stale_temporary
    from .reports.pictures import flight_png
    from .scenario import load_scenario

    scenario = load_scenario(args.scenario)
    sweep_stale_temporary()  # our own temporary folders of killed runs, removed without a word
    for stale in sweep_stale(Path(args.logs)):  # what runs killed in this folder left behind
        print(f"rosefly: removed {stale}, left by a run that died", file=sys.stderr)
    from .runs.interrupts import catch_stop_signals, clear_stop, stop_requested, stop_signal

    clear_stop()
    with catch_stop_signals():  # Ctrl-C or kill: the flight stops at its next tick and closes its log
        result = fly(scenario, logs_dir=args.logs, should_stop=stop_requested)  # a storage error: exit 3
    if stop_requested():
        print(format_table([v.to_dict() for v in result.vehicles], REPORT_COLUMNS))
        print(f"rosefly: interrupted by {stop_signal()}; the log {result.log_path} is closed with status "
              "interrupted", file=sys.stderr)
        return INTERRUPTED_STATUS
    png = rrd = None
    failed_output: OSError | None = None
    try:  # the log is complete: a picture or recording that fails keeps the flight's results
        png = flight_png(result.log_path, result.log_path.with_suffix(".png"))
        if args.replay:
            from .reports.replay import replay

            rrd = replay(result.log_path)
    except OSError as exc:
        failed_output = exc
    rows = [v.to_dict() for v in result.vehicles]
    if args.json:
        _print_json({"scenario": result.scenario, "log": str(result.log_path), "png": str(png) if png else None,
                     "rrd": str(rrd) if rrd else None, "vehicles": rows})
    else:
        print(format_table(rows, REPORT_COLUMNS))
        print(f"log: {result.log_path}" + (f"\npicture: {png}" if png else "")
              + (f"\nrecording: {rrd}" if rrd else ""))
    if failed_output is not None:  # after the results: exit status 3
        raise failed_output
    return 0 if result.ok else 1


def _cmd_batch(args: argparse.Namespace) -> int:
    from .runs.batch import run_batch

    result = run_batch(args.paths or ["scenarios"], jobs=args.jobs, logs_dir=args.logs, replay=args.replay,
                       progress=sys.stderr, resume=args.resume)
    for line in result.swept:  # stale files of an earlier run that was killed
        print(f"rosefly: {line}", file=sys.stderr)
    summary = result.summary()
    if args.report:
        from .reports.batch_report import batch_report

        report = batch_report(summary, result.logs_dir)
    if args.json:
        _print_json(summary.to_dict())
    else:
        rows = [{"scenario": o.scenario or o.file, **v.to_dict()} for o in result.outcomes for v in o.vehicles]
        print(format_table(rows, BATCH_COLUMNS))
        for o in result.outcomes:
            if o.error:
                print(f"FAILED {o.file}: {o.error}")
        print(f"{len(result.outcomes)} scenarios, {sum(not o.ok for o in result.outcomes)} not ok (an error, or a "
              f"vehicle that did not arrive), {result.wall_time:.1f} s on {result.jobs} "
              f"process{'es' if result.jobs != 1 else ''}")
        print(f"logs and summaries: {result.logs_dir}" + (f"\nreport: {report}" if args.report else ""))
        if result.resumed:
            print(f"resumed: {result.resumed} scenario{'s' if result.resumed != 1 else ''} already complete in "
                  f"{result.logs_dir}, not flown again")
    if result.interrupted:
        print(f"rosefly: interrupted by {result.interrupted}; the summary lists what finished", file=sys.stderr)
        return INTERRUPTED_STATUS  # 128 + SIGINT, the shell's convention, for SIGTERM too
    return 0 if result.ok else 1


def _cmd_campaign(args: argparse.Namespace) -> int:
    """0 when every run was flown (failed runs are records too, counted in the last line); 1 when a run
    failed (raised, crashed, stalled); 130 when interrupted (``--resume`` goes on from there)."""
    from .runs.campaign import run_campaign

    kwargs = dict(runs=args.runs, seed=args.seed, jobs=args.jobs, logs_dir=args.logs, resume=args.resume,
                  progress=sys.stderr, replay=args.replay)
    if args.scheduler:
        from .runs.executors import dask_executor

        with dask_executor(args.scheduler, args.jobs) as executor:
            result = run_campaign(args.scenario, executor=executor, **kwargs)
    else:
        result = run_campaign(args.scenario, **kwargs)
    print(f"{result.scenario}: {result.flown} runs flown, {result.resumed} resumed, {result.failed} failed, "
          f"{result.wall_time:.1f} s on {result.jobs} worker{'s' if result.jobs != 1 else ''} "
          f"({result.chunk} runs per task)")
    if result.interrupted:
        print(f"rosefly: interrupted by {result.interrupted}; the finished runs are in {result.folder}; "
              "--resume goes on", file=sys.stderr)
        return INTERRUPTED_STATUS
    print(f"records: {result.table}" + (f"\nreport: {result.report}" if result.report else ""))
    status = 1 if result.failed else 0
    if args.baseline:
        from .reports.campaign_regress import compare_campaign, format_campaign_changes, update_campaign_baseline
        from .reports.regress import load_baseline

        statistics = json.loads((result.folder / "statistics.json").read_text(encoding="utf-8"))
        if args.update_baseline:
            written = update_campaign_baseline(args.baseline, str(args.scenario), statistics, result.scenario,
                                               result.runs, result.seed)
            print(f"wrote the campaign's percentiles to {written}")
        else:
            changes = compare_campaign(load_baseline(args.baseline), str(args.scenario), statistics, result.runs,
                                       result.seed, str(args.baseline))
            print(format_campaign_changes(changes))
            status = max(status, 0 if all(c.within for c in changes) else 1)
    return status


def _cmd_replay(args: argparse.Namespace) -> int:
    from .reports.replay import replay

    print(replay(Path(args.log), Path(args.output) if args.output else None, spawn=args.spawn))
    return 0


def _cmd_figures(args: argparse.Namespace) -> int:
    from .reports.figures import write_figures

    for path in write_figures(Path(args.out)):
        print(path)
    return 0


def _cmd_regress(args: argparse.Namespace) -> int:
    """0 when the run matches the baseline within tolerance (or the baseline was written); 1 on a
    regression, or with ``--update`` when a scenario could not be flown and nothing was written."""
    from .reports.regress import compare, format_comparison, format_update, load_baseline, update_baseline
    from .runs.collect import collect_records

    baseline = Path(args.baseline)
    # Read the baseline before flying: a malformed one stops the run and is never overwritten.
    previous = load_baseline(baseline) if (baseline.exists() or not args.update) else None
    records = collect_records([Path(p) for p in args.paths], jobs=args.jobs, logs_dir=Path(args.logs),
                              progress=sys.stderr)
    if not args.update:
        comparison = compare(previous, records)
        print(format_comparison(comparison, baseline))
        return 0 if comparison.ok else 1
    update = update_baseline(baseline, previous, records)
    print(format_update(update))
    return 0 if update.written else 1


def _cmd_export(args: argparse.Namespace) -> int:
    from .exports.export import export

    result = export(args.scenario, args.format, args.output, args.max_waypoints, args.vehicle)
    for name, d in result.decimations.items():
        print(f"{name}: {d.count} waypoints of {d.plan_vertices} plan vertices, exposure {d.factor:.6f} x the "
              f"plan's (bound {d.bound:g}), corners flyable to {d.summary()['flyable_radius_m']:.0f} m "
              f"(turn radius {d.turn_radius:.0f} m)")
        if not d.within_bound:
            print(f"rosefly: {name}: {d.shortfall()}", file=sys.stderr)
    print(f"wrote {result.path}")
    return 0 if result.within_bound else 1


def _cmd_rendezvous(args: argparse.Namespace) -> int:
    from .missions.rendezvous import RendezvousSpec
    from .reports.rendezvous_report import report_markdown, write_report
    from .runs.rendezvous import fly_rendezvous
    from .scenario import ScenarioError, load_scenario

    scenario = load_scenario(args.scenario)
    if not isinstance(scenario.mission, RendezvousSpec):
        raise ScenarioError(scenario.source, "rendezvous", "no [rendezvous] table: nothing to coordinate (rosefly "
                            "fly flies it)")
    report = fly_rendezvous(scenario, args.logs, baseline=args.baseline, uncontrolled=args.uncontrolled)
    path = write_report(report, Path(args.logs) / f"{scenario.name}_rendezvous.md")
    print(report_markdown(report), end="")
    print(f"rosefly: wrote {path}", file=sys.stderr)
    flown = [f for f in (report.composite, report.baseline) if f is not None]
    return 0 if all(r.status == Status.ARRIVED for f in flown for r in f.rows) else 1


def _whole_number(minimum: int) -> Callable[[str], int]:
    """An argparse ``type``: a whole number >= ``minimum`` (argparse reports anything else and exits 2)."""
    def parse(text: str) -> int:
        try:
            number: int | None = int(text)
        except ValueError:
            number = None
        if number is None or number < minimum:
            raise argparse.ArgumentTypeError(f"must be a whole number >= {minimum}, got {text!r}")
        return number
    return parse


_COUNT = _whole_number(1)  # -j, --runs
_SEED = _whole_number(0)  # --seed


def _export_budget(text: str) -> int:
    """--max-waypoints: a whole number within [2, 500] (the hard cap of rosefly.sim.exports.decimation)."""
    number = _whole_number(2)(text)
    if number > 500:
        raise argparse.ArgumentTypeError(f"must be at most 500 (the hard cap), got {text!r}")
    return number


_EXPORT_BUDGET = _export_budget


def _version() -> str:
    """The installed distribution's version (pyproject.toml's), as importlib.metadata reports it."""
    from importlib.metadata import PackageNotFoundError, version
    try:
        return version("rosefly")
    except PackageNotFoundError:  # pragma: no cover - run from a checkout that was never installed
        return "unknown (not installed)"


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``rosefly``."""
    parser = argparse.ArgumentParser(prog="rosefly", description="Threat-aware path planning, flown on JSBSim.")
    parser.add_argument("--version", action="version", version=f"rosefly {_version()}")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("plan", help="plan every vehicle of a scenario without flying")
    p.add_argument("scenario", type=Path)
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    p.add_argument("--curve", action="store_true", help="also print and draw the cost-length curve J*(L)")
    p.add_argument("--candidates", action="store_true",
                   help="also draw each plan among its alternatives (exposure field, every homotopy class found)")
    p.add_argument("--out", default="logs/curves",
                   help="folder for --curve and --candidates pictures (default logs/curves)")
    p.set_defaults(run=_cmd_plan)

    p = sub.add_parser("fly", help="fly one scenario and report planned against realised exposure")
    p.add_argument("scenario", type=Path)
    p.add_argument("--json", action="store_true")
    p.add_argument("--logs", default="logs", help="folder for the MCAP log and picture (default logs)")
    p.add_argument("--replay", action="store_true", help="also write the Rerun recording (.rrd)")
    p.set_defaults(run=_cmd_fly)

    p = sub.add_parser("batch", help="fly every scenario under the paths in a process pool")
    p.add_argument("paths", nargs="*", help="scenario files or folders (default scenarios/)")
    p.add_argument("-j", "--jobs", type=_COUNT, default=None, help="worker processes (default: one per core)")
    p.add_argument("--json", action="store_true")
    p.add_argument("--logs", default="logs/batch", help="folder for logs and summaries (default logs/batch)")
    p.add_argument("--replay", action="store_true", help="also write each flight's Rerun recording")
    p.add_argument("--no-report", dest="report", action="store_false", help="skip report.md")
    p.add_argument("--resume", action="store_true",
                   help="skip scenarios whose complete log and results are already in --logs")
    p.set_defaults(run=_cmd_batch)

    p = sub.add_parser("campaign", help="fly a Monte Carlo campaign of a scenario with [dispersions]")
    p.add_argument("scenario", type=Path)
    p.add_argument("--runs", type=_COUNT, default=None, help="number of runs (default: the file's)")
    p.add_argument("--seed", type=_SEED, default=None, help="master seed (default: the file's)")
    p.add_argument("-j", "--jobs", type=_COUNT, default=None, help="worker processes (default: one per core)")
    p.add_argument("--scheduler", default=None,
                   help="run on Dask: 'local' (a LocalCluster of -j workers) or a scheduler's tcp://HOST:PORT")
    p.add_argument("--logs", default=None, help="the campaign's folder (default logs/campaigns/<name>)")
    p.add_argument("--resume", action="store_true", help="keep the finished runs of a killed campaign in --logs")
    p.add_argument("--no-replay", dest="replay", action="store_false",
                   help="no Rerun recordings of the best, median and worst runs")
    p.add_argument("--baseline", type=Path, default=None,
                   help="compare the percentiles with this baseline's campaign entry (exit 1 if one moved)")
    p.add_argument("--update-baseline", action="store_true", help="with --baseline: write the entry instead")
    p.set_defaults(run=_cmd_campaign)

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
    p.add_argument("-j", "--jobs", type=_COUNT, default=None, help="worker processes (default: one per core)")
    p.add_argument("--logs", default="logs/regress", help="folder for the flights' logs (default logs/regress)")
    p.set_defaults(run=_cmd_regress)

    p = sub.add_parser("export", help="write a plan (or, for acmi, a flight log) for autopilots, maps or Tacview",
                       description="Export a scenario's plans as waypoints decimated within 1.005 x the plan's "
                       "exposure and flyable at each vehicle's turn radius (qgc, wpl: one vehicle; geojson, kml: all, "
                       "with threats and rings of equal exposure rate), or a flight log's track (acmi). Exit status "
                       "0, 1 when a decimation misses its bound (the file is written and the shortfall printed), "
                       "2 for bad input.")
    p.add_argument("scenario", type=Path, help="a scenario .toml (acmi: a flight log .mcap)")
    p.add_argument("--format", required=True, choices=("qgc", "wpl", "geojson", "kml", "acmi"))
    p.add_argument("--max-waypoints", type=_EXPORT_BUDGET, default=100,
                   help="waypoints per vehicle at most, start and goal included (default 100, at most 500)")
    p.add_argument("--vehicle", default=None, help="the vehicle to export (qgc and wpl, several vehicles)")
    p.add_argument("-o", "--output", type=Path, default=None, help="the file (default: next to the input)")
    p.set_defaults(run=_cmd_export)

    p = sub.add_parser("rendezvous", help="fly a rendezvous scenario, its baseline, and report the arrivals")
    p.add_argument("scenario", type=Path)
    p.add_argument("--logs", default="logs/rendezvous", help="folder for logs and the report (default logs/rendezvous)")
    p.add_argument("--no-baseline", dest="baseline", action="store_false", help="do not fly the baseline")
    p.add_argument("--uncontrolled", action="store_true", help="also fly T* without time-of-arrival control")
    p.set_defaults(run=_cmd_rendezvous)
    return parser


# The error types that mean bad input (exit status 2), by the module that defines them. Looked up
# only in modules already imported: an error of a module that was never imported was not raised,
# and importing every module to catch its errors would load JSBSim, Rerun and matplotlib for all.
_INPUT_ERRORS = (("rosefly.sim.scenario.model", "ScenarioError"), ("rosefly.guidance.errors", "PlanningError"),
                 ("rosefly.aircraft.errors", "AircraftError"), ("rosefly.sim.logs.schema", "FlightLogError"),
                 ("rosefly.sim.logs.summary", "SummaryError"), ("rosefly.sim.reports.replay", "ReplayError"),
                 ("rosefly.sim.reports.regress", "RegressError"), ("rosefly.sim.reports.baseline", "RegressError"),
                 ("rosefly.sim.runs.lock", "LogsFolderBusy"), ("rosefly.sim.runs.campaign", "CampaignError"),
                 ("rosefly.sim.runs.executors", "SchedulerError"))


def _input_errors() -> tuple[type[BaseException], ...]:
    """:data:`_INPUT_ERRORS` of the modules imported so far, and OSError."""
    found = (getattr(sys.modules.get(module), name, None) for module, name in _INPUT_ERRORS)
    return (OSError, *(cls for cls in found if isinstance(cls, type)))


@contextmanager
def _warnings_as_lines() -> Iterator[None]:
    """Warnings raised in the block (e.g. a planner that stopped early), printed as one line each on
    stderr when it ends: recorded by a ``catch_warnings`` of the block's own, which leaves the
    caller's ``warnings.showwarning`` and filters as they were."""
    with warnings.catch_warnings(record=True) as caught:
        try:
            yield
        finally:
            for w in caught:
                print(f"rosefly: warning: {w.message}", file=sys.stderr)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``rosefly`` console script; returns the exit status."""
    args = build_parser().parse_args(argv)
    with _warnings_as_lines():
        try:
            return args.run(args)
        except KeyboardInterrupt as exc:  # Ctrl-C in a command that does not stop by itself (a batch does)
            print(f"rosefly: interrupted{f' by {exc}' if str(exc) else ''}", file=sys.stderr)
            return INTERRUPTED_STATUS
        except Exception as exc:
            if is_storage_error(exc):  # an output could not be written: full disk, I/O error
                error, status = exc, 3
            elif isinstance(exc, _input_errors()):
                error, status = exc, 2
            else:
                raise
    print(f"rosefly: error: {error}", file=sys.stderr)  # after the warnings that led to it
    return status


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
