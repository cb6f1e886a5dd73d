"""The JSON Schemas of the scenario and baseline files, written to ``scenarios/`` for editors.

``python -m rosefly.sim.export_schemas [FOLDER]`` (default ``scenarios``) writes
``scenario.schema.json`` (from :class:`rosefly.sim.scenario.ScenarioFile`) and ``baseline.schema.json``
(from :class:`rosefly.sim.reports.baseline.BaselineFile`). A test compares the committed files with
:func:`schema_texts` and fails when a declaration changed without them; run this to regenerate.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from pathlib import Path

from .file_schema import schema_text
from .reports.baseline import BaselineFile
from .scenario import ScenarioFile

__all__ = ["SCHEMA_FILES", "schema_texts", "write_schemas", "main"]

SCHEMA_FILES = ("scenario.schema.json", "baseline.schema.json")
"""File names of the exported schemas, in the folder of the shipped scenarios."""


def schema_texts() -> dict[str, str]:
    """The content of each file of :data:`SCHEMA_FILES`, by file name."""
    return {"scenario.schema.json": schema_text(ScenarioFile, "rosefly scenario"),
            "baseline.schema.json": schema_text(BaselineFile, "rosefly regression baseline")}


def write_schemas(folder: str | Path = "scenarios") -> list[Path]:
    """Write the schemas into ``folder``.

    Parameters
    ----------
    folder : path
        Where to write them (created if needed).

    Returns
    -------
    list of Path
        The files written.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for name, content in schema_texts().items():
        path = folder / name
        path.write_text(content, encoding="utf-8")
        written.append(path)
    return written


def main(argv: Sequence[str] | None = None) -> int:
    """Command line: ``python -m rosefly.sim.export_schemas [FOLDER]``; prints the files written."""
    args = list(sys.argv[1:] if argv is None else argv)
    if len(args) > 1 or any(a.startswith("-") for a in args):
        print("usage: python -m rosefly.sim.export_schemas [FOLDER]   (default: scenarios)", file=sys.stderr)
        return 2
    for path in write_schemas(args[0] if args else "scenarios"):
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
