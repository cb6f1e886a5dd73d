"""Plans that do not depend on the machine: every shipped scenario planned under each OpenBLAS kernel and thread count.

Usage: ``python -m benchmarks.portability [--kernels K,K,...] [--threads 1,2] [FILE ...]`` (``make portability``).

Each scenario of ``scenarios/`` and ``campaigns/`` (or the files named) is planned by ``rosefly plan --json`` in
a subprocess, once under the kernel OpenBLAS picks by itself with one BLAS thread (the reference), then under
every other variant: each kernel of :data:`KERNELS` this CPU can run (``OPENBLAS_CORETYPE``, which only this
script sets, and only in its subprocesses' environment: the test suite never sets it) and each thread count
(``OPENBLAS_NUM_THREADS``). Every variant must give the same methods, statuses, candidate counts and
convergence flags, and costs, lengths and courses equal to :data:`RELATIVE` (courses to :data:`RELATIVE` rad).
It prints the largest difference of every scenario and exits 1 if any variant disagrees, 0 otherwise.

Not part of ``make test`` or CI: it sets ``OPENBLAS_CORETYPE``, which the suite must not touch (some machines
set it because older OpenBLAS builds fail on their CPU), and it takes minutes.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

KERNELS = ("Prescott", "Nehalem", "Sandybridge", "Haswell", "SkylakeX")
"""The OpenBLAS x86-64 kernels tried; those the CPU cannot run (no AVX-512 for SkylakeX, ...) are skipped.
``Zen`` is not among them: OpenBLAS runs its Haswell kernels for it."""

RUNS_AS = {"Prescott": "Katmai"}
"""The kernel OpenBLAS reports running for a requested one where the two names differ (NumPy's wheels
build no Prescott kernel and run the SSE-only Katmai one for it, the most different of all)."""

RELATIVE = 1e-9
"""Largest relative difference of a cost or length between two variants (issue 21: 1e-9)."""

# Fields compared exactly (discrete outcomes) and to RELATIVE (numbers); other fields are not compared.
_DISCRETE = ("vehicle", "method", "status", "converged", "candidates", "segments", "families", "polar_threat",
             "first_threat", "steps", "switches", "side")
_NUMERIC = ("cost", "length", "departure_course", "arrival_course")


def _cpu_flags() -> set[str]:
    """The CPU's feature flags (Linux), or an empty set where /proc/cpuinfo cannot be read."""
    try:
        text = Path("/proc/cpuinfo").read_text()
    except OSError:
        return set()
    for line in text.splitlines():
        if line.startswith("flags"):
            return set(line.split(":", 1)[1].split())
    return set()


def runnable_kernels(flags: set[str]) -> list[str]:
    """The kernels of :data:`KERNELS` whose instructions the CPU has (``flags`` from /proc/cpuinfo)."""
    needs = {"Prescott": {"pni"}, "Nehalem": {"sse4_2"}, "Sandybridge": {"avx"},
             "Haswell": {"avx2", "fma"}, "SkylakeX": {"avx512f", "avx512vl"}}
    return [k for k in KERNELS if needs[k] <= flags]


def shipped_files() -> list[Path]:
    """Every shipped scenario and campaign file, in name order."""
    return sorted((ROOT / "scenarios").glob("*.toml")) + sorted((ROOT / "campaigns").glob("*.toml"))


def plan_json(path: Path, kernel: str | None, threads: int) -> list[dict] | str:
    """``rosefly plan --json`` of ``path`` under ``kernel`` (None: OpenBLAS's own choice) and ``threads``.

    Returns the plan rows, or the command's error text when it did not exit 0.
    """
    env = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_CORETYPE", "OPENBLAS_NUM_THREADS")}
    env["OPENBLAS_NUM_THREADS"] = str(threads)
    if kernel is not None:
        env["OPENBLAS_CORETYPE"] = kernel
        env["OPENBLAS_VERBOSE"] = "2"  # OpenBLAS names the kernel it runs on stderr: checked below
    run = subprocess.run([sys.executable, "-m", "rosefly.sim.cli", "plan", str(path), "--json"], env=env,
                         capture_output=True, text=True, check=False)
    if kernel is not None and f"Core: {RUNS_AS.get(kernel, kernel)}" not in run.stderr:
        return f"OpenBLAS did not run kernel {kernel} ({run.stderr.strip().splitlines()[:1]})"
    if run.returncode != 0:
        return f"exit {run.returncode}: {run.stderr.strip()}"
    return json.loads(run.stdout)


def _flat(row: dict, prefix: str = "") -> dict[str, object]:
    """A plan row's fields, nested dictionaries flattened (``diagnostics.converged``)."""
    out: dict[str, object] = {}
    for key, value in row.items():
        if isinstance(value, dict):
            out.update(_flat(value, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = value
    return out


def difference(reference: list[dict], other: list[dict]) -> tuple[float, str, list[str]]:
    """The largest relative numeric difference of two plans' rows, the field it is in, and every
    discrete disagreement."""
    if len(reference) != len(other):
        return math.inf, "", [f"{len(reference)} plans against {len(other)}"]
    worst, where, disagreements = 0.0, "", []
    for a, b in zip(reference, other):
        fa, fb = _flat(a), _flat(b)
        for key in sorted(set(fa) | set(fb)):
            name = key.rsplit(".", 1)[-1]
            va, vb = fa.get(key), fb.get(key)
            if name in _DISCRETE and va != vb:
                disagreements.append(f"{a.get('vehicle')}: {key} {va!r} against {vb!r}")
            elif name in _NUMERIC and va is not None and vb is not None:
                va, vb = float(va), float(vb)
                scale = 1.0 if "course" in name else max(abs(va), abs(vb), 1e-300)
                change = abs(va - vb) if "course" not in name else abs(math.remainder(va - vb, 2 * math.pi))
                if change / scale > worst:
                    worst, where = change / scale, f"{a.get('vehicle')}.{key}"
    return worst, where, disagreements


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.portability", description=__doc__.split("\n")[0])
    parser.add_argument("files", nargs="*", type=Path, help="scenario or campaign files (default: all shipped)")
    parser.add_argument("--kernels", help=f"comma-separated OpenBLAS kernels (default: those of {KERNELS} "
                        "this CPU can run)")
    parser.add_argument("--threads", default="1,2", help="comma-separated BLAS thread counts (default 1,2)")
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 1,
                        help="plans run at once (default: the number of cores)")
    args = parser.parse_args(argv)
    kernels = args.kernels.split(",") if args.kernels else runnable_kernels(_cpu_flags())
    threads = [int(t) for t in args.threads.split(",")]
    variants = [(None, t) for t in threads if t != 1] + [(k, t) for k in kernels for t in threads]
    print(f"kernels {', '.join(kernels)}; threads {', '.join(map(str, threads))}; "
          f"reference: OpenBLAS's own kernel, 1 thread; tolerance {RELATIVE:g} relative", flush=True)
    failed = 0
    overall = 0.0
    pool = ThreadPoolExecutor(max(args.jobs, 1))  # threads waiting on subprocesses
    for path in args.files or shipped_files():
        runs = [pool.submit(plan_json, path, k, t) for k, t in [(None, 1), *variants]]
        reference, *others = (r.result() for r in runs)
        label = path.relative_to(ROOT) if path.is_relative_to(ROOT) else path
        if isinstance(reference, str):
            # A file the planner refuses must be refused the same way everywhere: compare the messages.
            outcomes = {other == reference for other in others}
            ok = outcomes == {True}
            print(f"{'ok  ' if ok else 'FAIL'} {label}: refused ({reference.splitlines()[-1][:100]})", flush=True)
            failed += not ok
            continue
        worst, problems = 0.0, []
        for (kernel, t), other in zip(variants, others):
            name = f"{kernel or 'own'}/{t}"
            if isinstance(other, str):
                problems.append(f"{name}: {other}")
                continue
            change, where, disagreements = difference(reference, other)
            worst = max(worst, change)
            problems += [f"{name}: {d}" for d in disagreements]
            if change > RELATIVE:
                problems.append(f"{name}: relative difference {change:.3g} > {RELATIVE:g} ({where})")
        overall = max(overall, worst)
        print(f"{'ok  ' if not problems else 'FAIL'} {label}: largest difference {worst:.3g}", flush=True)
        for p in problems:
            print(f"       {p}")
        failed += bool(problems)
    print(f"largest difference over all files {overall:.3g}; {failed} file(s) disagree")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
