"""The figures the README and the docs quote are those of the committed tables (tests/expected/,
what `make reproduce` writes with the tested set of constraints.txt), recomputed here from the
tables' rows and the paper's Table 3: a quoted number cannot drift from the tables."""

import csv
import re
from pathlib import Path

import numpy as np
from helpers import EXPECTED

from kdhd_drake.core.metrics import TABLE3_COLUMNS
from kdhd_drake.core.paper import METRIC_GROUPS, TABLE3

ROOT = Path(__file__).parents[2]


def _rows(name):
    with open(EXPECTED / name) as f:
        return list(csv.DictReader(f))


def _row_of_percentages(name) -> list[str]:
    """Mean absolute difference from the paper per metric group, then the worst cell, as printed."""
    d = np.array([[(float(r[c]) - p) / p * 100 for c, p in zip(TABLE3_COLUMNS, TABLE3[(r["comparison"], r["law"],
                                                                                        float(r["t_ramp_s"]))])]
                  for r in _rows(name)])
    means = [np.mean(np.abs(d[:, [TABLE3_COLUMNS.index(c) for c in cols]])) for cols in METRIC_GROUPS.values()]
    return [f"{m:.2f}%" for m in means] + [f"{np.max(np.abs(d)):.1f}%"]


def test_the_readme_and_the_paper_page_quote_table3_from_the_committed_tables():
    for page in ("README.md", "docs/paper.md"):
        text = (ROOT / page).read_text()
        for reading, name in (("paper as written", "table3.csv"), ("best-supported reading", "table3_best.csv")):
            line = next(ln for ln in text.splitlines() if ln.startswith(f"| {reading}"))
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            assert cells[-6:] == _row_of_percentages(name), (page, reading)


def test_the_quoted_steady_state_bound_is_the_committed_tables():
    rows = [r for r in _rows("steady_state.csv") if r["law"] == "KDHDc"]
    worst = max(abs(float(r["displacement_mm"]) / float(r["expected_mm"]) - 1) for r in rows)
    for page in ("README.md", "docs/paper.md"):
        quoted = re.search(r"to within ([0-9.]+e-\d+)", (ROOT / page).read_text())
        assert quoted, page
        assert float(quoted.group(1)) == float(f"{worst:.1e}"), (page, f"{worst:.1e}")
