"""The file formats declared once: exported JSON Schemas and FORMAT.md in step with the declarations.

The scenario format (sim.scenario.ScenarioFile) and the baseline (sim.reports.baseline.BaselineFile)
are msgspec structs. Their JSON Schemas in scenarios/ are what editors validate files with, and
scenarios/FORMAT.md is what users read: each test here fails when a declaration changed without them.
"""

from __future__ import annotations

import json
import re
import tomllib
from pathlib import Path

import msgspec
import pytest

from rosefly import guidance
from rosefly.guidance import laws
from rosefly.sim.export_schemas import SCHEMA_FILES, schema_texts, write_schemas
from rosefly.sim.file_schema import FieldDoc, field_docs
from rosefly.sim.scenario import ScenarioError, ScenarioFile, load_scenario, parse_scenario

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"
REGENERATE = "regenerate with: python -m rosefly.sim.export_schemas"


@pytest.mark.parametrize("name", SCHEMA_FILES)
def test_exported_schema_is_up_to_date(name):
    committed = (SCENARIOS / name).read_text(encoding="utf-8")
    assert committed == schema_texts()[name], f"scenarios/{name} is out of date; {REGENERATE}"


def test_write_schemas_writes_what_is_compared(tmp_path):
    written = write_schemas(tmp_path / "out")
    assert [p.name for p in written] == list(SCHEMA_FILES)
    for path in written:
        assert path.read_text(encoding="utf-8") == schema_texts()[path.name]
        json.loads(path.read_text(encoding="utf-8"))  # valid JSON


def _definition(schema: dict, ref_holder: dict) -> dict:
    """The definition a ``{"$ref": "#/$defs/X"}`` points to."""
    return schema["$defs"][ref_holder["$ref"].rsplit("/", 1)[-1]]


def test_scenario_schema_holds_the_rules_an_editor_checks():
    schema = json.loads((SCENARIOS / "scenario.schema.json").read_text(encoding="utf-8"))
    top = _definition(schema, schema)
    assert top["additionalProperties"] is False  # a misspelt key is flagged
    assert set(top["required"]) == {"name", "world", "threats", "vehicles"}
    vehicle = _definition(schema, top["properties"]["vehicles"]["items"])
    assert vehicle["additionalProperties"] is False
    speed = vehicle["properties"]["speed"]
    assert (speed["exclusiveMinimum"], speed["maximum"], speed["description"].endswith("(m/s true airspeed)")) == (
        0.0, 1000.0, True)
    plan = _definition(schema, vehicle["properties"]["plan"])
    assert plan["properties"]["method"]["enum"] == ["auto", "closed-form", "constrained", "global", "keep-in", "direct", "minimax", "voronoi"]
    run = _definition(schema, top["properties"]["run"])
    assert run["properties"]["guidance_law"]["enum"] == ["feedback", "open-loop", "path-follower", "waypoints"]
    assert run["properties"]["dt"]["default"] == 1.0 / 120.0
    wind = _definition(schema, _definition(schema, top["properties"]["environment"])["properties"]["wind"])
    assert set(wind["properties"]) == {"from", "speed"}  # the file's key, not the Python attribute


def _walk(schema: dict, node: object, definition: dict, where: str) -> None:
    """Check that ``node`` has only the keys ``definition`` declares, and all it requires, all the way down."""
    if "oneOf" in definition:  # a start or goal: exactly one alternative's keys (draft 7: required and not)
        def holds(rule: dict) -> bool:
            banned = [set(r["required"]) for r in rule.get("not", {}).get("anyOf", [])]
            return set(rule["required"]) <= set(node) and not any(b <= set(node) for b in banned)
        assert sum(holds(rule) for rule in definition["oneOf"]) == 1, where
    if "allOf" in definition:  # a $ref with rules beside it
        (definition,) = [d for d in definition["allOf"] if "$ref" in d]
    if "anyOf" in definition and isinstance(node, (list, dict)):  # an array of tables or a table (threats)
        (definition,) = [d for d in definition["anyOf"] if ("items" in d) == isinstance(node, list)]
    if "$ref" in definition:
        definition = _definition(schema, definition)
    if isinstance(node, list):
        for i, item in enumerate(node):
            _walk(schema, item, definition["items"], f"{where}[{i}]")
    elif isinstance(node, dict):
        properties = definition.get("properties", {})
        extra = definition.get("additionalProperties")
        assert set(definition.get("required", ())) <= set(node), where
        for key, value in node.items():
            assert key in properties or isinstance(extra, dict), f"{where}.{key}"
            _walk(schema, value, properties.get(key, extra), f"{where}.{key}")


def test_every_shipped_file_has_only_the_keys_its_schema_declares():
    """The schemas' property names, walked over each shipped file: what an editor accepts is what loads."""
    scenario_schema = json.loads((SCENARIOS / "scenario.schema.json").read_text(encoding="utf-8"))
    for path in sorted(SCENARIOS.glob("*.toml")):
        _walk(scenario_schema, tomllib.loads(path.read_text(encoding="utf-8")), scenario_schema, path.name)
    baseline_schema = json.loads((SCENARIOS / "baseline.schema.json").read_text(encoding="utf-8"))
    baseline = json.loads((SCENARIOS / "baseline.json").read_text(encoding="utf-8"))
    _walk(baseline_schema, baseline, baseline_schema, "baseline.json")
    assert len(baseline["scenarios"]) == len(list(SCENARIOS.glob("*.toml")))


# --- FORMAT.md --------------------------------------------------------------------------------------

_SECTION = re.compile(r"^## (?:Top level|`\[\[?([a-z_.]+)\]\]?`)\s*$")


def documented_fields(text: str) -> dict[str, dict[str, str]]:
    """The rows of FORMAT.md's field tables by full path (e.g. ``vehicles.plan.max_length``), cells by column."""
    fields: dict[str, dict[str, str]] = {}
    prefix: str | None = None
    header: list[str] | None = None
    for line in text.splitlines():
        if line.startswith("## "):
            found = _SECTION.match(line)
            prefix = (found.group(1) or "") if found else None
            header = None
            continue
        if prefix is None or not line.startswith("|"):
            header = None if not line.startswith("|") else header
            continue
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if header is None:
            header = cells
            continue
        if set(line) <= set("|- "):
            continue
        if header[0] == "Key":
            key = cells[0].strip("`")
            path = f"{prefix}.{key}" if prefix else key
            assert path not in fields, f"FORMAT.md documents {path} twice"
            fields[path] = dict(zip(header, cells))
    return fields


@pytest.fixture(scope="module")
def documented() -> dict[str, dict[str, str]]:
    return documented_fields((SCENARIOS / "FORMAT.md").read_text(encoding="utf-8"))


@pytest.fixture(scope="module")
def declared() -> dict[str, FieldDoc]:
    return field_docs(ScenarioFile)


def test_format_reference_lists_exactly_the_declared_fields(documented, declared):
    assert "vehicles.plan.max_length" in documented and "world.origin.lat" in documented  # the parser works
    missing = [p for p in declared if p not in documented]
    extra = [p for p in documented if p not in declared]
    assert not missing, f"fields declared in sim/scenario.py but not in scenarios/FORMAT.md: {missing}"
    assert not extra, f"fields in scenarios/FORMAT.md that sim/scenario.py does not declare: {extra}"


def test_format_reference_gives_each_field_its_declared_default_and_range(documented, declared):
    for path, doc in declared.items():
        row = documented[path]
        default, allowed = row["Default"], row["Allowed"]
        assert (default == "required") == doc.required, (path, default)
        if isinstance(doc.default, float):
            assert f"`{doc.default:g}`" in default or f"`{doc.default!r}`" in default, (path, default)
        elif isinstance(doc.default, str):
            assert f'`"{doc.default}"`' in default, (path, default)
        assert doc.interval in allowed, (path, doc.interval, allowed)  # empty for non-numbers
        for choice in doc.choices:
            assert f'`"{choice}"`' in allowed, (path, choice, allowed)


def test_field_paths_in_messages_are_those_of_the_reference(tmp_path, declared):
    # An unknown key's message lists the keys of its table: the same names as the reference.
    text = (SCENARIOS / "radar_symmetric.toml").read_text(encoding="utf-8")
    with pytest.raises(ScenarioError) as info:
        parse_scenario(text.replace("[run]", "[run]\ncolour = 3", 1), "f.toml")
    assert info.value.field == "run.colour"
    run_keys = [p.split(".", 1)[1] for p in declared if p.startswith("run.")]
    assert info.value.reason.endswith("allowed keys here: " + ", ".join(run_keys))


# --- choices read when a file is loaded ------------------------------------------------------------

def test_a_registered_guidance_law_may_be_named_by_a_scenario(tmp_path):
    text = (SCENARIOS / "radar_symmetric.toml").read_text(encoding="utf-8")
    named = re.sub(r'guidance_law = "feedback"', 'guidance_law = "test-law"', text, count=1)
    assert named != text
    with pytest.raises(ScenarioError, match="'test-law' is not allowed; expected the guidance law, one of "
                                            "'feedback', 'open-loop'"):
        parse_scenario(named, "f.toml")
    guidance.register_law("test-law", flies=lambda plan: False, build=lambda plan, turn_radius: None)
    try:
        path = tmp_path / "law.toml"
        path.write_text(named, encoding="utf-8")
        assert load_scenario(path).run.guidance_law == "test-law"
        # the exported schema offers the built-in laws only, whatever is registered when it is compared
        assert '"test-law"' not in schema_texts()["scenario.schema.json"]
    finally:
        laws.unregister_law("test-law")


def test_msgspec_messages_are_the_ones_file_schema_reads():
    """sim.file_schema names the field and what is allowed from msgspec's validation messages: an
    upgrade of msgspec that words them otherwise must fail here, not blur every error of a file."""
    from rosefly.sim import file_schema as fs

    def message(data):
        with pytest.raises(msgspec.ValidationError) as info:
            msgspec.convert(data, _Outer)
        return fs._split(str(info.value))

    text, path = message({"inner": [{"x": 1.0, "y": 2}]})
    assert fs._UNKNOWN.match(text).group(1) == "y" and path == ["inner", 0]
    text, path = message({"inner": [{}]})
    assert fs._MISSING.match(text).group(1) == "x" and path == ["inner", 0]
    text, path = message({"inner": [{"x": "far"}]})
    assert fs._WRONG_TYPE.match(text) and path == ["inner", 0, "x"]


class _Inner(msgspec.Struct, forbid_unknown_fields=True):
    x: float


class _Outer(msgspec.Struct, forbid_unknown_fields=True):
    inner: list[_Inner]
