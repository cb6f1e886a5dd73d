"""The helpers of `make mutate` that run outside mutmut: the seeded sample and the score's interval."""

import json
import sys
from pathlib import Path

import pytest
from scipy.stats import binomtest

sys.path.insert(0, str(Path(__file__).resolve().parent / "mutation"))
import report  # noqa: E402
import sample  # noqa: E402


@pytest.mark.parametrize("successes, trials", [(95, 100), (10, 10), (0, 7), (331, 350), (1, 1)])
def test_the_interval_is_scipys_wilson_interval(successes, trials):
    ci = binomtest(successes, trials).proportion_ci(confidence_level=0.95, method="wilson")
    low, high = report.wilson_interval(successes, trials)
    assert low == pytest.approx(ci.low, rel=0.0, abs=1e-12) and high == pytest.approx(ci.high, rel=0.0, abs=1e-12)


def test_the_sample_takes_the_same_share_of_every_module_and_is_seeded(tmp_path):
    sizes = {"rosefly/a.py": 200, "rosefly/sub/b.py": 31, "rosefly/c.py": 3}
    for path, size in sizes.items():
        meta = tmp_path / (path + ".meta")
        meta.parent.mkdir(parents=True, exist_ok=True)
        meta.write_text(json.dumps({"exit_code_by_key": {f"{path}.x_f__mutmut_{i}": None for i in range(size)}}))
    names = sample.sample(tmp_path, list(sizes), 0.1, seed=3)
    counts = {path: sum(1 for n in names if n.startswith(path + ".")) for path in sizes}
    assert counts == {"rosefly/a.py": 20, "rosefly/sub/b.py": 4, "rosefly/c.py": 1}  # ceil, at least one
    assert len(set(names)) == len(names) and names == sorted(names)
    assert sample.sample(tmp_path, list(sizes), 0.1, seed=3) == names
    assert sample.sample(tmp_path, list(sizes), 0.1, seed=4) != names
    with pytest.raises(SystemExit, match="no mutants generated for rosefly/d.py"):
        sample.sample(tmp_path, ["rosefly/d.py"], 0.1, seed=3)
