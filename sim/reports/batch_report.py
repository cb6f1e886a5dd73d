"""The batch report: ``report.md``, a run summary's table and each scenario's picture, in Markdown;
from the flight logs, the comparison of methods flying the same problem and global plans' candidates
(:mod:`.comparison`).

Written from a :class:`rosefly.sim.logs.summary.RunSummary` (a batch's, or ``summary.json`` read back),
with links relative to the report so that it reads on a code-hosting page. Plain text: no
drawing library is imported (the pictures are the batch's PNGs).
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

from ..logs.reader import FlightLog
from ..logs.summary import RunSummary, ScenarioRecord, atomic_write_text
from .comparison import candidate_lines, comparison_groups, comparison_lines, read_logs

__all__ = ["REPORT_NAME", "batch_report"]

REPORT_NAME = "report.md"
"""File name of the batch report written by :func:`batch_report`."""

_KM = 1000.0
_COLUMNS: tuple[tuple[str, str, str], ...] = (
    # VehicleRecord field, header, format ("" for text)
    ("name", "vehicle", ""),
    ("aircraft", "aircraft", ""),
    ("status", "status", ""),
    ("method", "plan", ""),
    ("guidance_law", "law", ""),
    ("planned_cost", "planned exposure", ".4g"),
    ("realised_planar", "realised exposure", ".4g"),
    ("realised_slant", "realised, slant range", ".4g"),
    ("ratio", "realised/planned", ".4f"),
    ("planned_length", "planned length (km)", "km"),
    ("flown_length", "flown length (km)", "km"),
    ("flight_time", "flight time (s)", ".1f"),
    ("miss_distance", "miss (m)", ".1f"),
    ("max_saturation_time", "max saturation (s)", ".1f"),
    ("max_altitude_error", "max altitude error (m)", ".2f"),
    ("max_airspeed_error", "max airspeed error (m/s)", ".2f"),
)
_STATUS_COLUMN = 3  # of a table row: the scenario, then _COLUMNS


def _cell(value: Any, fmt: str) -> str:
    if value is None:
        return "–"
    if fmt and isinstance(value, (int, float)) and not isinstance(value, bool):
        if not math.isfinite(value):
            return str(value)
        return f"{value / _KM:.3f}" if fmt == "km" else format(value, fmt)
    return _escape(str(value))


def _escape(text: str) -> str:
    """Text safe inside a Markdown table cell or line: no pipes or line breaks."""
    return " ".join(text.replace("|", "\\|").split())


def _link(target: str | None, out_dir: Path, root: Path) -> str | None:
    """``target`` (absolute, or relative to ``root``) as a POSIX path relative to ``out_dir``."""
    if not target:
        return None
    path = Path(target)
    if not path.is_absolute():
        path = root / path
    return Path(os.path.relpath(path.resolve(), out_dir.resolve())).as_posix()


def _anchor(heading: str) -> str:
    """The anchor GitHub gives a heading: lower case, spaces to dashes, most punctuation dropped."""
    kept = "".join(c for c in heading.lower() if c.isalnum() or c in " -_")
    return kept.replace(" ", "-")


def _title(entry: ScenarioRecord) -> str:
    return _escape(entry.scenario or entry.file)


def _table(summary: RunSummary) -> list[str]:
    """The summary table: a row per vehicle (per scenario without vehicles), then the meters' extra fields."""
    extra = tuple(dict.fromkeys(k for s in summary.scenarios for v in s.vehicles for k in v.extra))
    columns = _COLUMNS + tuple((key, key.replace("_", " "), ".4g") for key in extra)
    header = ["scenario"] + [title for _, title, _ in columns]
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join(["---"] * len(header)) + "|"]
    for entry in summary.scenarios:
        name = _title(entry)
        anchor = f"[{name}](#{_anchor(name)})"
        if not entry.vehicles:
            cells = [anchor] + ["–"] * len(columns)
            if entry.error:
                cells[_STATUS_COLUMN] = "**failed**"
            lines.append("| " + " | ".join(cells) + " |")
        for vehicle in entry.vehicles:
            cells = [anchor] + [_cell(vehicle.value(key), fmt) for key, _, fmt in columns]
            lines.append("| " + " | ".join(cells) + " |")
    return lines


def _section(entry: ScenarioRecord, out_dir: Path, root: Path, log: FlightLog | None = None) -> list[str]:
    """A scenario's heading, links, error and picture, and the candidates its log holds."""
    name = _title(entry)
    lines = [f"## {name}", ""]
    links = []
    for target, title in ((entry.file, "scenario"), (entry.log, "flight log (MCAP)"), (entry.rrd, "Rerun recording")):
        relative = _link(target, out_dir, root)
        if relative:
            links.append(f"[{title}]({relative})")
    if links:
        lines += [" · ".join(links), ""]
    if entry.error:
        message = " ".join(entry.error.split()).replace("`", "'")  # one line, one code span
        lines += [f"**Failed:** `{message}`", ""]
    picture = _link(entry.png, out_dir, root)
    if picture:
        lines += [f"![{name}]({picture})", ""]
    elif not entry.error:
        lines += ["(no picture)", ""]
    if log is not None:
        lines += candidate_lines(log)
    return lines


def batch_report(summary: RunSummary, out_dir: Path, *, root: Path | None = None) -> Path:
    """Write ``report.md``: the batch's summary table and each scenario's picture.

    Parameters
    ----------
    summary : RunSummary
        A batch's summary (:meth:`rosefly.sim.runs.batch.BatchResult.summary`, or
        :func:`rosefly.sim.logs.summary.read_summary`). Values a record lacks show as a dash.
    out_dir : pathlib.Path
        Folder of the report (created if needed).
    root : pathlib.Path, optional
        Folder that relative ``file``/``log``/``png``/``rrd`` paths in the summary are relative to;
        by default the current directory. Links in the report are relative to ``out_dir``.

    Returns
    -------
    pathlib.Path
        ``out_dir / "report.md"``.
    """
    if not isinstance(summary, RunSummary):
        raise TypeError(f"a batch report is written from a RunSummary, got {type(summary).__name__}")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    root = Path.cwd() if root is None else Path(root)
    batch = summary.batch
    count = batch.scenarios if batch is not None else len(summary.scenarios)
    failed = batch.failed if batch is not None else sum(1 for e in summary.scenarios if e.error)
    facts = [f"{count} scenario{'s' if count != 1 else ''}", f"{failed} failed"]
    if batch is not None:
        facts.append(f"wall time {batch.wall_time:.1f} s")
        if batch.interrupted:
            facts.append(f"interrupted by {batch.interrupted}")
    lines = ["# Batch report", "", ", ".join(facts) + ".",
             "", "Exposures are power-weighted line integrals of the rate (m^-3 for radars of power 1); "
             "realised exposure uses planar range, like the plan.", ""]
    lines += _table(summary) + [""]
    logs = read_logs(summary, root)   # the flight logs: candidates and same-problem comparisons
    lines += comparison_lines(comparison_groups(summary, logs))
    for index, entry in enumerate(summary.scenarios):
        lines += _section(entry, out_dir, root, logs.get(index))
    path = out_dir / REPORT_NAME
    return atomic_write_text(path, "\n".join(lines))  # a temporary name, renamed when complete
