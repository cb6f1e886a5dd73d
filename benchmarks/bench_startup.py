"""Benchmark: start-up time of each ``rosefly`` command, each run in a fresh process.

What a user waits for before a command does anything: the interpreter's start, the imports and
argument parsing (``rosefly plan`` also plans a one-radar scenario in closed form, microseconds).
Each command runs several times; the median wall and CPU time (user + system, of the child
process) are reported, and their ratio over a bare interpreter's ``python -c pass`` measured in the
same run, which takes the machine's speed and load out of the comparison.
"""

from __future__ import annotations

import os
import resource
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

__all__ = ["COMMANDS", "RUNS", "main", "measure", "time_command"]

ROOT = Path(__file__).resolve().parent.parent
RUNS = 7
"""Timed runs of each command (after one untimed run that warms the file cache)."""
COMMANDS: dict[str, tuple[str, ...]] = {
    "rosefly --help": ("--help",),
    "rosefly plan <scenario>": ("plan", "scenarios/radar_symmetric.toml"),
    "rosefly fly --help": ("fly", "--help"),
    "rosefly batch --help": ("batch", "--help"),
    "rosefly replay --help": ("replay", "--help"),
}
"""The commands timed: label -> arguments of ``rosefly`` (run from the repository's top)."""
_REFERENCE = "python -c pass"


def _rosefly() -> list[str]:
    """The installed ``rosefly`` console script of this interpreter's environment."""
    beside = Path(sys.executable).with_name("rosefly")
    script = str(beside) if beside.exists() else shutil.which("rosefly")
    if script is None:
        raise RuntimeError("no rosefly command: install the package first (make test does)")
    return [script]


def time_command(command: list[str], runs: int = RUNS) -> tuple[float, float]:
    """Median wall and CPU time of ``runs`` runs of ``command``, each a fresh process, s.

    The CPU time is the child's user + system time (``RUSAGE_CHILDREN`` before and after each
    run). The command must exit 0; its output is discarded.
    """
    def once() -> tuple[float, float]:
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        start = time.perf_counter()
        done = subprocess.run(command, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        wall = time.perf_counter() - start
        if done.returncode != 0:
            raise RuntimeError(f"{' '.join(command)} exited {done.returncode}:\n{done.stderr}")
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)

    once()  # warm-up: the first run after an edit also writes the .pyc files
    walls, cpus = zip(*(once() for _ in range(runs)))
    return statistics.median(walls), statistics.median(cpus)


def measure(runs: int = RUNS) -> dict[str, tuple[float, float]]:
    """Median (wall, CPU) start-up time of the reference and of each command of ``COMMANDS``, s."""
    times = {_REFERENCE: time_command([sys.executable, "-c", "pass"], runs)}
    rosefly = _rosefly()
    for label, arguments in COMMANDS.items():
        times[label] = time_command([*rosefly, *arguments], runs)
    return times


def main() -> None:
    """Print the measurements and their ratios over the bare interpreter."""
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # as make runs them
    times = measure()
    wall0, cpu0 = times[_REFERENCE]
    print(f"command start-up (fresh process each, median of {RUNS}; ratio over `{_REFERENCE}`):")
    print(f"  {'command':26s} {'wall':>8s} {'CPU':>8s} {'wall ratio':>11s} {'CPU ratio':>10s}")
    for label, (wall, cpu) in times.items():
        print(f"  {label:26s} {wall * 1e3:6.0f} ms {cpu * 1e3:5.0f} ms {wall / wall0:10.1f}x "
              f"{cpu / max(cpu0, 1e-3):9.1f}x")


if __name__ == "__main__":
    main()
