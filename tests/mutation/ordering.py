"""pytest plugin for `make mutate`: run a mutant's tests cheapest test file first.

mutmut runs each mutant against the tests that called the mutated function, stopping at the first
failure, but hands them to pytest in no particular order; a mutant that a 0.1 s quadrature check
kills may first wait for a 10 s flight. The traced run of the whole suite (MUTANT_UNDER_TEST=stats)
records every test's wall time, set-up and tear-down included (module fixtures fly their flights
in set-up, which mutmut's own estimate leaves out); the mutant runs then order the test files by the
summed time of their selected tests. Tests keep their order within a file, so module-scoped
fixtures are still set up once. Loaded with `-p tests.mutation.ordering` (pyproject's
[tool.mutmut] pytest_add_cli_args); the durations live in mutants/, the folder pytest runs in.
"""

from __future__ import annotations

import json
import os
from collections import defaultdict
from pathlib import Path

import pytest

DURATIONS = Path("mutmut-test-durations.json")  # relative to mutants/, the cwd of mutmut's pytest runs
_measured: defaultdict[str, float] = defaultdict(float)


def _mode() -> str:
    return os.environ.get("MUTANT_UNDER_TEST", "")


def pytest_runtest_logreport(report: pytest.TestReport) -> None:
    if _mode() == "stats":
        _measured[report.nodeid] += report.duration  # set-up + call + tear-down, s


def pytest_sessionfinish(session: pytest.Session) -> None:
    if _mode() == "stats" and _measured:
        known = json.loads(DURATIONS.read_text()) if DURATIONS.exists() else {}
        DURATIONS.write_text(json.dumps({**known, **_measured}, indent=0, sort_keys=True))


@pytest.hookimpl(trylast=True)
def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    if _mode() in ("", "stats", "fail", "list_all_tests") or not DURATIONS.exists():
        return
    durations: dict[str, float] = json.loads(DURATIONS.read_text())
    by_file: dict[str, list[pytest.Item]] = defaultdict(list)
    for item in items:
        by_file[item.nodeid.partition("::")[0]].append(item)
    # A test the traced run did not see (added since) counts as slow: run the known ones first.
    cost = {f: sum(durations.get(i.nodeid, 60.0) for i in group) for f, group in by_file.items()}
    items[:] = [i for f in sorted(by_file, key=cost.__getitem__) for i in by_file[f]]
