"""Mutation score of the core modules from mutmut's results in mutants/, and the surviving mutants.

Run by `make mutate` after `mutmut run`, in the folder mutmut ran in (build/mutate)::

    python tests/mutation/report.py [--survivors DIR] [--equivalent FILE] [--fail-under PCT]

The score of a module is ``detected / (checked - equivalent)``: detected are the mutants a test
failed on (mutmut's "killed"), made the tests run out of time ("timeout": a loop that no longer
ends) or crashed the test process ("segfault"); checked are those mutmut ran (not "not checked",
which a run restricted with MUTANTS=... leaves behind); equivalent are the surviving mutants listed
in equivalent.toml with the reason they cannot change behaviour. A mutant no test calls ("no
tests") counts as surviving. The survivors are listed with their change; with ``--survivors DIR``
each module's survivors and their diffs go to ``DIR/survivors-<module>.txt``.
"""

from __future__ import annotations

import argparse
import ast
import json
import math
import subprocess
import sys
import tomllib
from collections import Counter
from dataclasses import dataclass
from datetime import date
from pathlib import Path

HERE = Path(__file__).resolve().parent
DETECTED = ("killed", "timeout", "segfault")  # a test run that did not pass
SURVIVING = ("survived", "no tests", "suspicious")  # kept apart: "suspicious" is an odd exit code
UNCHECKED = ("not checked", "skipped")


@dataclass(frozen=True)
class Mutant:
    """One mutant: its mutmut name, the source file, its status, and its diff against the source."""

    name: str
    path: str
    status: str
    diff: str

    @property
    def module(self) -> str:
        return self.path.removesuffix(".py").replace("/", ".")

    @property
    def removed(self) -> list[str]:
        return [line[1:] for line in self.diff.splitlines()[2:] if line.startswith("-")]

    @property
    def added(self) -> list[str]:
        return [line[1:] for line in self.diff.splitlines()[2:] if line.startswith("+")]


@dataclass(frozen=True)
class Equivalent:
    """An entry of equivalent.toml: the mutant, its mutated line as it reads, and why it is harmless."""

    mutant: str
    change: str
    reason: str


def core_modules(pyproject: Path) -> list[str]:
    """The mutated source files, as configured in pyproject's [tool.mutmut] only_mutate."""
    return list(tomllib.loads(pyproject.read_text())["tool"]["mutmut"]["only_mutate"])


def load_mutants(path: str, mutants_dir: Path) -> list[Mutant]:
    """The mutants of one source file with their status (empty before mutmut generated them)."""
    from mutmut.mutation.diff_apply import get_diff_for_mutant  # mutmut: the `mutate` extra only
    from mutmut.stats import status_by_exit_code

    meta = mutants_dir / (path + ".meta")
    if not meta.exists():
        return []
    codes = json.loads(meta.read_text())["exit_code_by_key"]
    return [Mutant(name, path, status_by_exit_code[code], diff=get_diff_for_mutant(name, path=path))
            for name, code in sorted(codes.items(), key=lambda kv: _natural(kv[0]))]


def _natural(name: str) -> tuple[str, int]:
    """Sort key: function name, then mutant number as a number (so _10 comes after _9)."""
    stem, _, number = name.rpartition("__mutmut_")
    return stem, int(number) if number.isdigit() else 0


def load_equivalents(path: Path) -> dict[str, Equivalent]:
    """equivalent.toml's entries by mutant name (none if the file is missing)."""
    if not path.exists():
        return {}
    entries = tomllib.loads(path.read_text()).get("equivalent", [])
    return {e["mutant"]: Equivalent(e["mutant"], e["change"].strip(), e["reason"].strip()) for e in entries}


def source_line(mutant: Mutant) -> int | None:
    """Line number, in the source file, of the first line the mutant changes (None if not found)."""
    if not mutant.removed:
        return None
    tree = ast.parse(Path(mutant.path).read_text())
    function = mutant.name.rpartition(".")[2].partition("__mutmut_")[0]
    function = function.rpartition("ǁ")[2] if "ǁ" in function else function.removeprefix("x_")
    lines = Path(mutant.path).read_text().splitlines()
    target = mutant.removed[0].strip()
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and node.name == function:
            start = min([node.lineno] + [d.lineno for d in node.decorator_list])
            for number in range(start, (node.end_lineno or start) + 1):
                if lines[number - 1].strip() == target:
                    return number
    return None


def summary(mutant: Mutant) -> str:
    """One line saying where and what the mutation is."""
    line = source_line(mutant)
    where = f"{mutant.path}:{line}" if line else mutant.path
    before = " | ".join(s.strip() for s in mutant.removed)
    after = " | ".join(s.strip() for s in mutant.added)
    return f"{mutant.name} [{mutant.status}] {where}\n      - {before}\n      + {after}"


def percent(detected: int, denominator: int) -> str:
    return f"{100.0 * detected / denominator:6.1f}%" if denominator else "     -"


def git_revision() -> str:
    """Short commit, with '+dirty' when the work tree differs from it (empty outside a git checkout)."""
    try:
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                              check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], capture_output=True,
                               text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return ""
    return head + ("+dirty" if dirty else "")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mutants", type=Path, default=Path("mutants"), help="mutmut's work folder")
    parser.add_argument("--equivalent", type=Path, default=HERE / "equivalent.toml")
    parser.add_argument("--survivors", type=Path, help="write survivors-<module>.txt with diffs here")
    parser.add_argument("--fail-under", type=float, help="exit 1 if the overall score (%%) is below this")
    args = parser.parse_args(argv)

    paths = core_modules(Path("pyproject.toml"))
    missing = [path for path in paths if not Path(path).is_file()]
    if missing:  # a module moved or renamed: its mutants would silently drop out of the score
        print(f"FAIL: core modules not found: {', '.join(missing)}; update [tool.mutmut] only_mutate "
              "in pyproject.toml", file=sys.stderr)
        return 1
    equivalents = load_equivalents(args.equivalent)
    modules = {path: load_mutants(path, args.mutants) for path in paths}
    every = {m.name: m for ms in modules.values() for m in ms}

    # An entry excuses a mutant only if its mutated line still reads as recorded: mutmut numbers the
    # mutants of a function in order, so an edit of the function can move a number to another change.
    excused: dict[str, Equivalent] = {}
    problems: list[str] = []
    for name, entry in equivalents.items():
        mutant = every.get(name)
        if mutant is None:
            problems.append(f"equivalent.toml: {name} is not a mutant of this run (stale entry?)")
        elif entry.change not in (s.strip() for s in mutant.added):
            problems.append(f"equivalent.toml: {name} now changes {mutant.added!r}, not {entry.change!r} (stale)")
        elif mutant.status in DETECTED:
            problems.append(f"equivalent.toml: {name} is listed as equivalent but was {mutant.status}")
        elif mutant.status in SURVIVING:
            excused[name] = entry

    revision = git_revision()
    print(f"\nMutation score, {date.today().isoformat()}" + (f", commit {revision}" if revision else ""))
    header = f"{'module':<34}{'mutants':>8}{'killed':>8}{'timeout':>8}{'crash':>6}{'survived':>9}" \
             f"{'no test':>8}{'equiv':>6}{'unchecked':>10}{'score':>9}"
    print(header)
    print("-" * len(header))
    totals: Counter[str] = Counter()
    for path, mutants in modules.items():
        counts = Counter(m.status for m in mutants)
        counts["equivalent"] = sum(1 for m in mutants if m.name in excused)
        counts["total"] = len(mutants)
        totals.update(counts)
        print(_row(Path(path).with_suffix("").as_posix().replace("/", "."), counts))
    print("-" * len(header))
    print(_row("all core modules", totals))
    detected = sum(totals[s] for s in DETECTED)
    denominator = _denominator(totals)
    print(f"\n{detected} of {denominator} non-equivalent mutants detected"
          f" (killed + timeout + crash); {totals['equivalent']} equivalent, "
          f"{sum(totals[s] for s in UNCHECKED)} not checked.")
    if sum(totals[s] for s in UNCHECKED) and denominator:  # a sample (tests/mutation/sample.py)
        low, high = wilson_interval(detected, denominator)
        print(f"If the checked mutants are a random sample (tests/mutation/sample.py), the score of all of "
              f"them lies in [{100 * low:.1f}%, {100 * high:.1f}%] (95% Wilson interval).")

    survivors = [m for ms in modules.values() for m in ms if m.status in SURVIVING and m.name not in excused]
    print(f"\nSurviving mutants ({len(survivors)}):")
    for mutant in survivors:
        print("  " + summary(mutant))
    timeouts = [m for ms in modules.values() for m in ms if m.status == "timeout"]
    if timeouts:  # on a busy machine a slow but passing run can hit the wall-time limit too
        print(f"\nTimed out ({len(timeouts)}; counted as detected: re-run each alone on a quiet machine,"
              " `mutmut run NAME`, to confirm):")
        for mutant in timeouts:
            print("  " + summary(mutant))
    if excused:
        print(f"\nEquivalent mutants ({len(excused)}), from {args.equivalent}:")
        for name, entry in excused.items():
            print(f"  {name}: {entry.reason}")
    for problem in problems:
        print("WARNING: " + problem, file=sys.stderr)

    if args.survivors is not None:
        write_survivors(args.survivors, modules, excused)
        print(f"\nSurvivors with their diffs: {args.survivors}/survivors-<module>.txt")

    score = 100.0 * detected / denominator if denominator else 100.0
    if args.fail_under is not None and score < args.fail_under:
        print(f"FAIL: score {score:.1f}% is under {args.fail_under}%", file=sys.stderr)
        return 1
    return 0


def wilson_interval(successes: int, trials: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """95% Wilson score interval of a proportion (good at proportions near 1, unlike the normal one)."""
    p = successes / trials
    centre = (p + z * z / (2 * trials)) / (1 + z * z / trials)
    half = z * math.sqrt(p * (1 - p) / trials + z * z / (4 * trials * trials)) / (1 + z * z / trials)
    return max(0.0, centre - half), min(1.0, centre + half)


def _denominator(counts: Counter[str]) -> int:
    return counts["total"] - counts["equivalent"] - sum(counts[s] for s in UNCHECKED)


def _row(label: str, c: Counter[str]) -> str:
    detected = sum(c[s] for s in DETECTED)
    return f"{label:<34}{c['total']:>8}{c['killed']:>8}{c['timeout']:>8}{c['segfault']:>6}" \
           f"{c['survived'] + c['suspicious']:>9}{c['no tests']:>8}{c['equivalent']:>6}" \
           f"{sum(c[s] for s in UNCHECKED):>10}{percent(detected, _denominator(c)):>9}"


def write_survivors(folder: Path, modules: dict[str, list[Mutant]], excused: dict[str, Equivalent]) -> None:
    """One file per module: each surviving mutant's name, status, line and diff."""
    folder.mkdir(parents=True, exist_ok=True)
    for path, mutants in modules.items():
        module = path.removesuffix(".py").replace("/", ".")
        survivors = [m for m in mutants if m.status in SURVIVING and m.name not in excused]
        unchecked = sum(1 for m in mutants if m.status in UNCHECKED)
        text = [f"# {module}: {len(survivors)} surviving of {len(mutants)} mutants"
                + (f" ({unchecked} not checked)" if unchecked else "") + "\n"]
        for mutant in survivors:
            line = source_line(mutant)
            text.append(f"\n## {mutant.name} [{mutant.status}] {path}:{line or '?'}\n{mutant.diff}\n")
        (folder / f"survivors-{module}.txt").write_text("".join(text))


if __name__ == "__main__":
    sys.exit(main())
