"""The docs' planner comparison (docs/guides/voronoi.md): its table and figure come from benchmarks/bench_voronoi.py.

One small field (3 radars, seed 0) is measured here: its markdown row carries the same costs as the table in
the docs (the costs are deterministic; the CPU times are not compared), and the figure is written and read back.
"""

import re
from pathlib import Path

import matplotlib.image
import numpy as np

from benchmarks.bench_voronoi import markdown, measure, plot

DOCS = Path(__file__).resolve().parent.parent / "docs"


def _costs(row: str) -> list[str]:
    return re.findall(r"\d\.\d{4}e-\d\d", row)


def test_the_docs_table_and_figure_are_the_benchmark_s(tmp_path):
    results = measure(counts=(3,), seeds=(0,), echo=False)
    (row,) = [line for line in markdown(results).splitlines() if line.startswith("| 3 | 0 |")]
    (documented,) = [line for line in (DOCS / "guides" / "voronoi.md").read_text().splitlines()
                     if line.startswith("| 3 | 0 |")]
    assert _costs(row) == _costs(documented) and len(_costs(row)) == 4
    figure = plot(results, tmp_path / "comparison.png")
    pixels = matplotlib.image.imread(figure)
    assert pixels.shape[0] > 300 and pixels.shape[1] > 800 and float(np.std(pixels)) > 0.05
    assert (DOCS / "images" / "planner_comparison.png").is_file()
