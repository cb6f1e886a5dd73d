"""MkDocs hook: the pages generated from the code, so that they cannot drift from it.

- ``scenarios.md``: the prose of ``scenarios/FORMAT.md`` with every field table rebuilt from the
  declaration (:func:`rosefly.sim.file_schema.field_docs` of ``ScenarioFile``): the set of fields, their
  types, ranges, choices, defaults and descriptions come from the code; FORMAT.md adds only notes (its
  "Allowed" cells). A field declared but absent from FORMAT.md still gets its row; a FORMAT.md row for a
  field the code does not declare fails the build.
- ``reference/<module>.md``: one mkdocstrings page per module of ``guidance/``, ``aircraft/`` and ``sim/``,
  found by walking the folders, and the reference's navigation: a new module appears without a hand edit.

``make docs`` runs ``mkdocs build --strict``, which loads this file (``hooks:`` in mkdocs.yml).
``tests/test_docs.py`` imports it by path and checks both generators.
"""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("guidance", "aircraft", "sim")
"""The folders installed as ``rosefly.<folder>`` (pyproject.toml's package-dir)."""
API_SOURCE = ROOT / "build" / "docs-src"
"""Where ``rosefly/<folder>`` links to each folder, so that mkdocstrings finds ``rosefly.*`` statically."""
REFERENCE = "reference"

_SECTION = re.compile(r"^## (?:Top level|`\[\[?([a-z_.]+)\]\]?`)\s*$")
_LINK = re.compile(r"\[([^\]]+)\]\((?!https?:|#)([^)]+)\)")


# --- the API reference ---------------------------------------------------------------------------

def api_modules(root: Path = ROOT) -> dict[str, list[str]]:
    """The public modules of each package folder, by package, sorted (``rosefly.guidance.exposure``...).

    A module or package whose name (or a parent's) starts with ``_`` is left out, as is ``__main__``.
    """
    out: dict[str, list[str]] = {}
    for folder in PACKAGES:
        names = []
        for path in sorted((root / folder).rglob("*.py")):
            parts = list(path.relative_to(root / folder).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            if any(p.startswith("_") for p in parts) or "__pycache__" in path.parts:
                continue
            names.append(".".join(["rosefly", folder, *parts]))
        out[f"rosefly.{folder}"] = sorted(names)
    return out


def reference_page(module: str) -> str:
    """The Markdown of one module's reference page."""
    return f"# `{module}`\n\n::: {module}\n"


def reference_nav(modules: dict[str, list[str]]) -> list:
    """The navigation of the reference: one section per package, one entry per module."""
    return [{package: [{name.removeprefix(package + ".") or package: f"{REFERENCE}/{name}.md"} for name in names]}
            for package, names in modules.items()]


# --- the scenario file page ----------------------------------------------------------------------

def _section_prefixes(text: str) -> list[str]:
    return [(m.group(1) or "") for line in text.splitlines() if (m := _SECTION.match(line))]


def _owner(path: str, prefixes: list[str]) -> str | None:
    """The longest section prefix the field belongs to ("" is the top level: paths without a dot)."""
    best = None
    for prefix in prefixes:
        if prefix and path.startswith(prefix + ".") and (best is None or len(prefix) > len(best)):
            best = prefix
    if best is None and "" in prefixes and "." not in path:
        best = ""
    return best


def _cell(text: str) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def _default(doc, hand: str | None) -> str:
    if doc.required:
        return "required"
    value = doc.default
    if isinstance(value, bool):
        return f"`{str(value).lower()}`"
    if isinstance(value, (int, float)):
        return f"`{value:g}`"
    if isinstance(value, str):
        return f'`"{value}"`'
    return hand or "not set"  # a table's defaults, or absent: FORMAT.md says what that means


def _table(rows: list[tuple[str, object, dict[str, str] | None]]) -> list[str]:
    lines = ["| Key | Type and range | Default | What it is | Notes |", "| --- | --- | --- | --- | --- |"]
    for key, doc, hand in rows:
        notes = (hand or {}).get("Allowed", "")
        lines.append(f"| `{key}` | {_cell(doc.allowed)} | {_cell(_default(doc, (hand or {}).get('Default')))} "
                     f"| {_cell(doc.description)} | {notes} |")
    return lines


def _hand_rows(text: str) -> dict[str, dict[str, str]]:
    """FORMAT.md's table rows by full path, cells by column (as tests/test_schema.py reads them)."""
    rows: dict[str, dict[str, str]] = {}
    prefix, header = None, None
    for line in text.splitlines():
        if line.startswith("## "):
            m = _SECTION.match(line)
            prefix, header = ((m.group(1) or "") if m else None), None
            continue
        if prefix is None or not line.startswith("|"):
            header = None
            continue
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if header is None:
            header = cells
        elif not set(line) <= set("|- ") and header[0] == "Key":
            key = cells[0].strip("`")
            rows[f"{prefix}.{key}" if prefix else key] = dict(zip(header, cells))
    return rows


def scenario_page(format_text: str, declared: dict) -> str:
    """The scenario file page: FORMAT.md's prose, each field table rebuilt from ``declared``.

    Parameters
    ----------
    format_text : str
        The text of ``scenarios/FORMAT.md``.
    declared : dict of FieldDoc
        :func:`rosefly.sim.file_schema.field_docs` of the scenario file, by dotted path.

    Returns
    -------
    str
        Markdown. Relative links to repository files become code spans (the site holds no such files).

    Raises
    ------
    ValueError
        When FORMAT.md documents a field that is not declared.
    """
    hand = _hand_rows(format_text)
    undeclared = [p for p in hand if p not in declared]
    if undeclared:
        raise ValueError(f"scenarios/FORMAT.md documents fields the code does not declare: {undeclared}")
    prefixes = _section_prefixes(format_text)
    by_section: dict[str, list[tuple[str, object, dict[str, str] | None]]] = {p: [] for p in prefixes}
    orphans = []
    for path, doc in declared.items():
        owner = _owner(path, prefixes)
        if owner is None:
            orphans.append((path, doc, None))
        else:
            by_section[owner].append((path.removeprefix(owner + ".") if owner else path, doc, hand.get(path)))
    out: list[str] = []
    prefix = None
    in_table = False
    for line in format_text.splitlines():
        if line.startswith("## "):
            m = _SECTION.match(line)
            prefix = (m.group(1) or "") if m else None
        if prefix is not None and line.startswith("|"):
            if not in_table and line.startswith("| Key"):
                out.extend(_table(by_section[prefix]))
                in_table = True
            elif not in_table:
                out.append(line)  # another kind of table in a field section: kept as written
            continue
        in_table = False
        out.append(_LINK.sub(lambda m: m.group(1) if m.group(1).startswith("`") else f"`{m.group(1)}`", line))
    if orphans:
        out += ["", "## Fields not yet described in FORMAT.md", "", *_table(orphans)]
    page = "\n".join(out) + "\n"
    page = page.replace("# Scenario file format", "# Scenario files", 1)
    return ("<!-- Generated by docs/hooks/generate.py from scenarios/FORMAT.md and the declaration in "
            "sim/scenario/file_format.py: edit those, not this page. -->\n" + page)


# --- the hooks -----------------------------------------------------------------------------------

def link_sources() -> None:
    """Link ``build/docs-src/rosefly/<folder>`` to each folder (mkdocstrings' ``paths``)."""
    (API_SOURCE / "rosefly").mkdir(parents=True, exist_ok=True)
    for folder in PACKAGES:
        link = API_SOURCE / "rosefly" / folder
        if not link.is_symlink():
            link.symlink_to(ROOT / folder, target_is_directory=True)


def on_config(config, **_):
    """Append the generated reference to the navigation."""
    nav = config["nav"]
    for entry in nav:
        if isinstance(entry, dict) and "API reference" in entry:
            entry["API reference"] = reference_nav(api_modules())
    return config


def on_files(files, config, **_):
    """Add the generated pages to the site's files."""
    from mkdocs.structure.files import File

    from rosefly.sim.file_schema import field_docs
    from rosefly.sim.scenario import ScenarioFile

    text = (ROOT / "scenarios" / "FORMAT.md").read_text(encoding="utf-8")
    files.append(File.generated(config, "scenarios.md", content=scenario_page(text, field_docs(ScenarioFile))))
    for names in api_modules().values():
        for name in names:
            files.append(File.generated(config, f"{REFERENCE}/{name}.md", content=reference_page(name)))
    return files


# When MkDocs loads this hook, before any plugin's on_config: mkdocstrings reads its paths there.
if __name__ != "__main__" and "mkdocs" in __import__("sys").modules:
    link_sources()
