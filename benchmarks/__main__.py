"""Run every benchmark module's main(), in name order, or only those named on the command line.

Usage: ``python -m benchmarks [guidance flight startup ...]``. Each prints its measurements and the ratio
to its target, all measured in this one run.
"""

from __future__ import annotations

import importlib
import os
import pkgutil
import sys
import time

os.environ.setdefault("CI", "1")  # rerun's CLI sends no analytics from benchmarks


def main(argv: list[str]) -> int:
    names = sorted(m.name for m in pkgutil.iter_modules([os.path.dirname(__file__)])
                   if m.name.startswith("bench_"))
    wanted = [f"bench_{a.removeprefix('bench_')}" for a in argv]
    unknown = sorted(set(wanted) - set(names))
    if unknown:
        print(f"unknown benchmark(s) {', '.join(unknown)}; available: {', '.join(n[6:] for n in names)}",
              file=sys.stderr)
        return 2
    for name in wanted or names:
        started = time.perf_counter()
        importlib.import_module(f"benchmarks.{name}").main()
        print(f"  ({name} took {time.perf_counter() - started:.1f} s)\n", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
