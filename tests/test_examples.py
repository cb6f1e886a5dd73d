"""The examples of examples/ and the README's Python example, each run in a subprocess in a temporary
folder (nothing lands in the repository), within a time bound, and checked by what it prints and writes."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
TIMEOUT = 120.0  # s; each takes 4-15 s on a quiet 2-core machine

EXPECTED = {
    # script: (lines its output must match, files it must write)
    "plan_from_python.py": ([r"^closed-form\s+cost 6\.1592e-13", r"^constrained\s+cost .* length\s+17198\.0 m"],
                            ["plan_from_python.png"]),
    "fly_and_read.py": ([r"^c172: arrived, .* ratio 1\.00\d\d", r"^log radar_symmetric\.mcap: \d+ states"],
                        ["logs/radar_symmetric.mcap", "logs/radar_symmetric.png"]),
    "small_campaign.py": ([r"^radar_symmetric_turbulence: 6 runs flown, 0 failed", r"^ratio\s+n=6 P5 1\.00"],
                          ["campaign/campaign.parquet"]),
    "extend.py": ([r"^ov10: planned by straight, flown by aim: arrived"], ["logs/extensions.mcap"]),
    "custom_mission.py": ([r"^planned: via-waypoint", r"^c172: arrived, passed \d+\.\d m from the waypoint"],
                          ["logs/via_waypoint.mcap"]),
}


def _run(args: list[str], cwd: Path) -> str:
    done = subprocess.run([sys.executable, *args], cwd=cwd, capture_output=True, text=True, timeout=TIMEOUT)
    assert done.returncode == 0, f"{args} exited {done.returncode}:\n{done.stdout}\n{done.stderr}"
    return done.stdout


# Examples run by a test file of their own (with its own arguments and time bound).
RUN_ELSEWHERE = {"gym_policy_search.py": "tests/test_gym_example.py"}


def test_every_example_is_checked():
    assert sorted(p.name for p in EXAMPLES.glob("*.py")) == sorted([*EXPECTED, *RUN_ELSEWHERE])
    assert all((ROOT / test).is_file() for test in RUN_ELSEWHERE.values())


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_example_runs_and_writes_its_outputs(name, tmp_path):
    out = _run([str(EXAMPLES / name)], tmp_path)
    patterns, files = EXPECTED[name]
    for pattern in patterns:
        assert re.search(pattern, out, re.MULTILINE), f"{name}: no line matches {pattern!r} in:\n{out}"
    for file in files:
        assert (tmp_path / file).is_file() and (tmp_path / file).stat().st_size > 0, f"{name} did not write {file}"


def readme_example() -> str:
    """The README's Python example: the first ```python block."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    found = re.search(r"^```python\n(.*?)^```", text, re.MULTILINE | re.DOTALL)
    assert found, "README.md has no ```python block"
    return found.group(1)


def test_readme_example_runs(tmp_path):
    code = readme_example()
    assert len(code.splitlines()) <= 15  # about ten lines
    (tmp_path / "scenarios").symlink_to(ROOT / "scenarios")  # it names scenarios/ relative to the checkout
    script = tmp_path / "readme_example.py"
    script.write_text(code, encoding="utf-8")
    out = _run([str(script)], tmp_path)
    assert re.search(r"closed-form 6\.159\d*e-13", out), out
    assert re.search(r"arrived 1\.00\d+", out), out
