"""The documentation's executable parts: the doctest Examples of the main entry points, the generated
scenario file page (docs/hooks/generate.py) against the declaration, the generated API navigation, and
`rosefly --version`. (`make docs` builds the site itself; CI runs it.)"""

from __future__ import annotations

import dataclasses
import doctest
import importlib
import importlib.util
import subprocess
import sys
from importlib.metadata import version
from pathlib import Path

import pytest

from rosefly.sim.file_schema import field_docs
from rosefly.sim.scenario import ScenarioFile

ROOT = Path(__file__).resolve().parents[1]

DOCTESTED = [("rosefly.guidance.planners.registry", "plan"),
             ("rosefly.guidance.planners.closed_form_plan", "plan_closed_form"),
             ("rosefly.guidance.laws.heading_laws", "FeedbackHeadingLaw"),
             ("rosefly.sim.scenario.loading", "load_scenario"),
             ("rosefly.sim.flight", "fly")]


@pytest.mark.parametrize("module, name", DOCTESTED)
def test_examples_section_runs(module, name):
    mod = importlib.import_module(module)
    (test,) = doctest.DocTestFinder(recurse=False).find(getattr(mod, name), name, globs=vars(mod).copy())
    assert "Examples\n" in test.docstring and len(test.examples) >= 3, f"{module}.{name} lost its Examples"
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS)
    result = runner.run(test, out=lambda text: print(text, end=""))
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples of {module}.{name} failed"


def test_the_public_names_are_the_doctested_objects():
    import rosefly.guidance as g
    import rosefly.sim as sim
    from rosefly.sim.scenario import load_scenario
    assert g.plan is importlib.import_module("rosefly.guidance.planners.registry").plan
    assert sim.fly is importlib.import_module("rosefly.sim.flight").fly
    assert load_scenario is importlib.import_module("rosefly.sim.scenario.loading").load_scenario


@pytest.fixture(scope="module")
def generate():
    spec = importlib.util.spec_from_file_location("docs_generate", ROOT / "docs" / "hooks" / "generate.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def format_text() -> str:
    return (ROOT / "scenarios" / "FORMAT.md").read_text(encoding="utf-8")


def _rows(page: str) -> dict[str, list[str]]:
    """The generated page's field rows: full path -> cells (Key, Type and range, Default, What, Notes)."""
    rows, prefix = {}, None
    for line in page.splitlines():
        if line.startswith("## "):
            title = line[3:].strip()
            prefix = "" if title == "Top level" else title.strip("`[]") if title.startswith("`[") else None
        elif prefix is not None and line.startswith("| `"):
            cells = [c.strip() for c in line.strip().strip("|").split(" | ")]
            key = cells[0].strip("`")
            rows[f"{prefix}.{key}" if prefix else key] = cells
    return rows


def test_scenario_page_has_a_row_for_every_declared_field_with_its_declaration(generate, format_text):
    declared = field_docs(ScenarioFile)
    page = generate.scenario_page(format_text, declared)
    rows = _rows(page)
    assert set(rows) == set(declared)  # (in the order of FORMAT.md's sections)
    for path, doc in declared.items():
        cells = rows[path]
        assert cells[1] == doc.allowed.replace("|", "\\|"), path
        assert cells[3] == doc.description.replace("|", "\\|"), path
        assert (cells[2] == "required") == doc.required, path
        if isinstance(doc.default, float):
            assert cells[2] == f"`{doc.default:g}`", path
    assert "Fields not yet described" not in page  # FORMAT.md has a section for every table
    assert "](radar_symmetric.toml)" not in page  # repository links are code spans on the site


def test_a_field_declared_but_not_in_format_md_still_gets_its_row(generate, format_text):
    declared = dict(field_docs(ScenarioFile))
    new = dataclasses.replace(declared["run.timeout"], path="run.new_option", description="A new option")
    declared["run.new_option"] = new
    declared["brand_new_table.key"] = dataclasses.replace(new, path="brand_new_table.key")
    page = generate.scenario_page(format_text, declared)
    rows = _rows(page)
    assert rows["run.new_option"][3] == "A new option"
    assert "## Fields not yet described in FORMAT.md" in page and "| `brand_new_table.key` |" in page


def test_a_format_md_row_the_code_does_not_declare_fails_the_build(generate, format_text):
    declared = dict(field_docs(ScenarioFile))
    del declared["run.timeout"]
    with pytest.raises(ValueError, match=r"run\.timeout"):
        generate.scenario_page(format_text, declared)


def test_api_reference_lists_every_public_module(generate, tmp_path):
    modules = generate.api_modules()
    assert "rosefly.guidance.exposure" in modules["rosefly.guidance"]
    assert "rosefly.sim.scenario.loading" in modules["rosefly.sim"]
    assert all(not any(p.startswith("_") for p in m.split(".")) for names in modules.values() for m in names)
    # a module added later appears without an edit
    for folder in generate.PACKAGES:
        (tmp_path / folder).mkdir()
        (tmp_path / folder / "__init__.py").write_text("")
    (tmp_path / "sim" / "brand_new.py").write_text('"""New."""\n')
    (tmp_path / "sim" / "_private.py").write_text("")
    found = generate.api_modules(tmp_path)
    assert found["rosefly.sim"] == ["rosefly.sim", "rosefly.sim.brand_new"]
    nav = generate.reference_nav(found)
    assert {"brand_new": "reference/rosefly.sim.brand_new.md"} in nav[2]["rosefly.sim"]


def test_rosefly_version_prints_the_package_version():
    done = subprocess.run([sys.executable, "-m", "rosefly.sim.cli", "--version"], capture_output=True, text=True,
                          timeout=60)
    assert done.returncode == 0 and done.stdout.strip() == f"rosefly {version('rosefly')}"
    assert version("rosefly") in (ROOT / "pyproject.toml").read_text(encoding="utf-8")
