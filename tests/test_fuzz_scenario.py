"""Fuzzing the scenario loader, and the hostile files that used to end in a traceback.

Every generated file either loads or raises :class:`ScenarioError` naming the file: random TOML
structures, and the shipped scenarios mutated (keys deleted, added or renamed, values replaced by
other types, extreme numbers, NaN and infinities, unicode, bytes flipped). ``make test`` runs the
``ci`` profile (700 files per strategy, 2100 in all, about 10 s); ``ROSEFLY_FUZZ_EXAMPLES=5000
pytest tests/test_fuzz_scenario.py`` runs more (15000 files passed, 390 s on a busy machine).
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
import tomllib
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rosefly.sim.reports.baseline import RegressError, load_baseline
from rosefly.sim.scenario import ScenarioError, load_scenario

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"
SHIPPED = sorted(SCENARIOS.glob("*.toml"))
SHIPPED_DATA = [tomllib.loads(p.read_text()) for p in SHIPPED]

# derandomized (the same files every run, no example database written into the checkout)
settings.register_profile("ci", max_examples=int(os.environ.get("ROSEFLY_FUZZ_EXAMPLES", "700")), deadline=None,
                          derandomize=True, database=None, suppress_health_check=[HealthCheck.too_slow])
settings.load_profile("ci")

# --- TOML writing (tomllib only reads) ------------------------------------------------------------


def _key(k: str) -> str:
    return k if k and all(c.isalnum() or c in "_-" for c in k) and k.isascii() else _string(k)


def _string(s: str) -> str:
    out = []
    for c in s:
        if c in '"\\':
            out.append("\\" + c)
        elif ord(c) < 0x20 or ord(c) == 0x7F or 0xD800 <= ord(c) <= 0xDFFF:
            out.append(f"\\u{ord(c):04x}" if ord(c) <= 0xFFFF else f"\\U{ord(c):08x}")
        else:
            out.append(c)
    return '"' + "".join(out) + '"'


def _value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return _string(v)
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_key(k)} = {_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(type(v))


def dumps(data: dict[str, Any]) -> str:
    """TOML of a document: top-level scalars first, then every table inline (any structure round-trips)."""
    return "".join(f"{_key(k)} = {_value(v)}\n" for k, v in data.items())


# --- strategies -----------------------------------------------------------------------------------

_NUMBERS = st.one_of(st.integers(min_value=-(2**63), max_value=2**63 - 1),
                     st.floats(allow_nan=True, allow_infinity=True),
                     st.sampled_from([0.0, -0.0, 1e-300, 1e300, 5e-324, 1e7, 1e6 + 1, 59.999, 60.0, 89.99, 100.0,
                                      20000.0, 0.25, 1 / 120]))
_SCALARS = st.one_of(st.booleans(), _NUMBERS, st.text(max_size=12),
                     st.sampled_from(["", "plan", "radar", "passive", "c172x", "787-8", "open-loop", "direct",
                                      "\u00e9\u4e2d\U0001f600", "a\nb"]))
_VALUES = st.recursive(_SCALARS, lambda inner: st.one_of(st.lists(inner, max_size=4),
                                                       st.dictionaries(st.text(max_size=8), inner, max_size=4)),
                       max_leaves=12)
_KEYS = st.sampled_from(["name", "description", "world", "origin", "lat", "lon", "threats", "kind", "east",
                         "north", "up", "power", "vehicles", "aircraft", "start", "goal", "altitude", "speed",
                         "max_bank", "heading", "plan", "method", "max_length", "length", "max_range",
                         "environment", "wind", "from", "run", "timeout", "capture_radius", "guidance_law", "dt",
                         "guidance_rate", "check_feasibility", "extra"])


def _paths(node: Any, prefix: tuple = ()) -> list[tuple]:
    """Every path to a value in a parsed document (dict keys and list indices)."""
    out = [prefix] if prefix else []
    if isinstance(node, dict):
        for k, v in node.items():
            out += _paths(v, prefix + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out += _paths(v, prefix + (i,))
    return out


def _parent(doc: Any, path: tuple) -> Any:
    for step in path[:-1]:
        doc = doc[step]
    return doc


@st.composite
def mutated(draw: st.DrawFn) -> dict[str, Any]:
    """A shipped scenario with a few random edits."""
    import copy

    doc = copy.deepcopy(draw(st.sampled_from(SHIPPED_DATA)))
    for _ in range(draw(st.integers(min_value=1, max_value=4))):
        paths = _paths(doc)
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        parent = _parent(doc, path)
        action = draw(st.sampled_from(["delete", "replace", "number", "add", "duplicate"]))
        if action == "delete":
            del parent[path[-1]]
        elif action == "replace":
            parent[path[-1]] = draw(_VALUES)
        elif action == "number":
            parent[path[-1]] = draw(_NUMBERS)
        elif action == "add" and isinstance(parent, dict):
            parent[draw(_KEYS)] = draw(_VALUES)
        elif action == "duplicate" and isinstance(parent, list):
            parent.append(copy.deepcopy(parent[path[-1]]))
    return doc


def _assert_loads_or_scenario_error(path: Path) -> None:
    try:
        load_scenario(path)
    except ScenarioError as exc:
        assert str(exc).startswith(str(path)), str(exc)
        assert "\n" not in str(exc), str(exc)  # the command line prints it as one line


# --- the fuzz tests -------------------------------------------------------------------------------

@given(doc=mutated())
def test_mutated_shipped_scenarios_load_or_raise_scenario_error(tmp_path_factory, doc):
    path = tmp_path_factory.mktemp("fuzz") / "mutated.toml"
    path.write_text(dumps(doc), encoding="utf-8")
    _assert_loads_or_scenario_error(path)


@given(doc=st.dictionaries(_KEYS, _VALUES, max_size=8))
def test_random_toml_structures_load_or_raise_scenario_error(tmp_path_factory, doc):
    path = tmp_path_factory.mktemp("fuzz") / "random.toml"
    path.write_text(dumps(doc), encoding="utf-8")
    _assert_loads_or_scenario_error(path)


@given(index=st.integers(min_value=0, max_value=len(SHIPPED) - 1), data=st.data())
def test_damaged_bytes_of_shipped_scenarios_load_or_raise_scenario_error(tmp_path_factory, index, data):
    raw = bytearray(SHIPPED[index].read_bytes())
    for _ in range(data.draw(st.integers(min_value=1, max_value=6))):
        at = data.draw(st.integers(min_value=0, max_value=len(raw) - 1))
        raw[at] = data.draw(st.integers(min_value=0, max_value=255))
    cut = data.draw(st.integers(min_value=1, max_value=len(raw)))
    path = tmp_path_factory.mktemp("fuzz") / "damaged.toml"
    path.write_bytes(bytes(raw[:cut]))
    _assert_loads_or_scenario_error(path)


@given(index=st.integers(min_value=0, max_value=len(SHIPPED) - 1), depth=st.integers(min_value=1, max_value=5000),
       table=st.booleans(), key=_KEYS)
def test_deeply_nested_values_in_shipped_scenarios_load_or_raise_scenario_error(tmp_path_factory, index, depth,
                                                                                  table, key):
    # written as text: nesting deeper than Python's recursion limit (tomllib recurses per level)
    value = "{ a = " * depth + "1" + " }" * depth if table else "[" * depth + "1" + "]" * depth
    text = f"{key} = {value}\n" + SHIPPED[index].read_text()
    path = tmp_path_factory.mktemp("fuzz") / "nested.toml"
    path.write_text(text, encoding="utf-8")
    _assert_loads_or_scenario_error(path)


def test_the_toml_writer_round_trips_the_shipped_scenarios():
    # the mutations are only as good as the writer: every shipped file survives it unchanged
    for data in SHIPPED_DATA:
        assert tomllib.loads(dumps(data)) == data


# --- hostile files, each once, through the command line -------------------------------------------

def _rosefly(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "rosefly.sim.cli", *args], cwd=cwd, capture_output=True, text=True,
                          timeout=120)


def _one_line_error(done: subprocess.CompletedProcess[str], status: int, *fragments: str) -> None:
    assert done.returncode == status, done.stderr
    assert "Traceback" not in done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("rosefly: error: "), done.stderr
    for fragment in fragments:
        assert fragment in lines[0]


@pytest.mark.parametrize("content", [bytes(range(256)) * 4, b'name = "x"\x00\n', b"\xff\xfe" + "name".encode("utf-16-le"),
                                     b"a = " + b"[" * 100_000 + b"]" * 100_000, b"a = " + b"{b=" * 50_000])
def test_a_binary_or_deeply_nested_scenario_file_is_one_line_and_exit_2(tmp_path, content):
    path = tmp_path / "hostile.toml"
    path.write_bytes(content)
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert str(info.value).startswith(str(path))
    _one_line_error(_rosefly("plan", str(path), cwd=tmp_path), 2, str(path))


def test_a_deeply_nested_baseline_is_one_line_and_exit_2(tmp_path):
    path = tmp_path / "baseline.json"
    path.write_text("[" * 100_000 + "]" * 100_000)
    with pytest.raises(RegressError, match="nested too deeply"):
        load_baseline(path)
    _one_line_error(_rosefly("regress", str(path), str(SCENARIOS / "radar_symmetric.toml"), cwd=tmp_path), 2,
                    str(path), "nested too deeply")
