"""examples/gym_policy_search.py runs (briefly): episodes of the environment, a regret plot written."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

pytest.importorskip("gymnasium", reason="the example needs the gym extra (pip install 'rosefly[gym]')")

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "gym_policy_search.py"


def test_the_policy_search_example_runs(tmp_path, capsys):
    spec = importlib.util.spec_from_file_location("gym_policy_search", EXAMPLE)
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    path = example.main(["--episodes", "2", "--out", str(tmp_path), "--no-references"])
    assert path == tmp_path / "regret.png" and path.stat().st_size > 1000
    out = capsys.readouterr().out
    assert "rosefly/radar_symmetric-v0: 2 episodes" in out
