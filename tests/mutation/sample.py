"""A seeded random sample of each core module's mutants, for a mutation run shorter than the full one.

Run in the folder mutmut ran in (build/mutate), after mutmut has generated the mutants (any `mutmut
run` does; the full run takes hours on 2 cores)::

    mutmut run $(python tests/mutation/sample.py --fraction 0.12 --seed 1)

prints the names of ``fraction`` of each module's mutants (at least one), drawn with ``seed``: every
module is sampled in proportion, so the sample's score estimates the full score without bias, and the
report then gives a 95% interval for it. The names are sorted, so the same seed gives the same sample.
"""

from __future__ import annotations

import argparse
import json
import math
import random
import sys
import tomllib
from pathlib import Path


def sample(mutants_dir: Path, paths: list[str], fraction: float, seed: int) -> list[str]:
    """``fraction`` of each file's mutant names (at least one per file that has mutants), seeded."""
    rng = random.Random(seed)
    names: list[str] = []
    for path in paths:
        meta = mutants_dir / (path + ".meta")
        if not meta.exists():
            raise SystemExit(f"{meta}: no mutants generated for {path}; run `mutmut run` once first")
        every = sorted(json.loads(meta.read_text())["exit_code_by_key"])
        names += rng.sample(every, max(1, math.ceil(fraction * len(every)))) if every else []
    return sorted(names)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fraction", type=float, required=True, help="share of each module's mutants, (0, 1]")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--mutants", type=Path, default=Path("mutants"), help="mutmut's work folder")
    args = parser.parse_args(argv)
    if not 0.0 < args.fraction <= 1.0:
        parser.error(f"--fraction must be in (0, 1], got {args.fraction}")
    paths = list(tomllib.loads(Path("pyproject.toml").read_text())["tool"]["mutmut"]["only_mutate"])
    print("\n".join(sample(args.mutants, paths, args.fraction, args.seed)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
