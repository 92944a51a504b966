"""Table 3 analysis, pure NumPy: our rows against the paper's, group summaries and its claims.

A *row* is a dict with ``comparison``, ``law``, ``t_ramp_s`` and the 13 values of
:data:`~kdhd_drake.core.metrics.TABLE3_COLUMNS` (Table 3 units).
"""

from __future__ import annotations

import numpy as np

from .metrics import TABLE3_COLUMNS
from .paper import METRIC_GROUPS, TABLE3

COMPARISONS = ("I", "II", "III")
RAMPS = (0.5, 1.0)


def differences(rows) -> np.ndarray:
    """Percent difference of every cell from Table 3: (ours - paper)/paper * 100 (rows x 13)."""
    out = []
    for r in rows:
        paper = TABLE3[(r["comparison"], r["law"], r["t_ramp_s"])]
        out.append([(r[c] - p) / p * 100.0 for c, p in zip(TABLE3_COLUMNS, paper)])
    return np.array(out)


def group_summary(diff) -> dict:
    """Mean absolute difference [%] per metric group of :data:`METRIC_GROUPS`."""
    idx = {c: i for i, c in enumerate(TABLE3_COLUMNS)}
    return {g: float(np.mean(np.abs(diff[:, [idx[c] for c in cols]]))) for g, cols in METRIC_GROUPS.items()}


def _row_values(rows_or_table, comp, law, t_ramp):
    """The 13 values of one row, from a list of row dicts or a {(comp, law, t_ramp): values} table."""
    if isinstance(rows_or_table, dict):
        return rows_or_table[(comp, law, t_ramp)]
    row = next(r for r in rows_or_table if (r["comparison"], r["law"], r["t_ramp_s"]) == (comp, law, t_ramp))
    return [row[c] for c in TABLE3_COLUMNS]


def kdhd_vs_kd(rows_or_table) -> dict:
    """The paper's averaged claims: mean over the six cases (and axes/motors) of (KDHD - KD)/KD [%]."""
    idx = {c: i for i, c in enumerate(TABLE3_COLUMNS)}
    out = {}
    for g, cols in METRIC_GROUPS.items():
        vals = []
        for comp in COMPARISONS:
            for tr in RAMPS:
                kd = np.array(_row_values(rows_or_table, comp, "KD", tr))
                hd = np.array(_row_values(rows_or_table, comp, "KDHD", tr))
                vals += [(hd[idx[c]] - kd[idx[c]]) / kd[idx[c]] * 100.0 for c in cols]
        out[g] = float(np.mean(vals))
    return out


def claim_checks(rows) -> dict:
    """The paper's qualitative claims about KDHD vs KD, checked case by case:
    {claim: (cells where it holds, cells, [the cells where it does not])}."""
    def pairs():
        for comp in COMPARISONS:
            for tr in RAMPS:
                kd = next(r for r in rows if (r["comparison"], r["law"], r["t_ramp_s"]) == (comp, "KD", tr))
                hd = next(r for r in rows if (r["comparison"], r["law"], r["t_ramp_s"]) == (comp, "KDHD", tr))
                yield comp, tr, kd, hd

    def count(cols, better):
        n = ok = 0
        fails = []
        for comp, tr, kd, hd in pairs():
            for c in cols:
                n += 1
                if better(hd[c], kd[c]):
                    ok += 1
                else:
                    fails.append(f"{comp}/{tr:g} s {c}")
        return ok, n, fails

    return {
        "KDHD has lower IAE on every axis in all six cases": count(METRIC_GROUPS["IAE"], lambda a, b: a < b),
        "KDHD has lower maximum force on every motor in all six cases": count(METRIC_GROUPS["max motor force"], lambda a, b: a < b),
        "KDHD has higher total effort in all six cases": count(METRIC_GROUPS["total effort"], lambda a, b: a > b),
        "KDHD has lower maximum error (in most, not all, cells)": count(METRIC_GROUPS["maximum error"], lambda a, b: a < b),
        "KDHD has lower settling time (in general)": count(METRIC_GROUPS["settling time"], lambda a, b: a < b),
    }
