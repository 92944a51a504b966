"""``table3.md`` and ``report.md``: our numbers beside the paper's, the claims, the sensitivity."""

from __future__ import annotations

import numpy as np

from ..core.metrics import TABLE3_COLUMNS
from ..core.paper import CLAIMS, METRIC_GROUPS, TABLE3
from ..core.table3 import claim_checks, differences, group_summary, kdhd_vs_kd
from .outputs import atomic_write_text
from .readings import AS_WRITTEN, BEST

SHORT = {"tau1_max_N": "τ1max N", "tau2_max_N": "τ2max N", "tau3_max_N": "τ3max N", "E_tot_N2s": "Etot N²s",
         "emax_x_mm": "ex,max mm", "emax_y_mm": "ey,max mm", "emax_z_mm": "ez,max mm", "iae_x_mm_s": "IAEx mm·s",
         "iae_y_mm_s": "IAEy mm·s", "iae_z_mm_s": "IAEz mm·s", "ts_x_s": "ts,x s", "ts_y_s": "ts,y s", "ts_z_s": "ts,z s"}


def _fmt(v):
    return f"{v:.4f}" if abs(v) < 1 else (f"{v:.2f}" if abs(v) < 100 else f"{v:.1f}")


def _cell_table(rows):
    d = differences(rows)
    head = "| comp. | law | t_ramp | " + " | ".join(SHORT[c] for c in TABLE3_COLUMNS) + " |"
    lines = [head, "|" + "---|" * (3 + len(TABLE3_COLUMNS))]
    for r, dr in zip(rows, d):
        paper = TABLE3[(r["comparison"], r["law"], r["t_ramp_s"])]
        cells = [f"{_fmt(r[c])} / {_fmt(p)} ({dv:+.1f}%)" for c, p, dv in zip(TABLE3_COLUMNS, paper, dr)]
        lines.append(f"| {r['comparison']} | {r['law']} | {r['t_ramp_s']:g} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _summary_table(readings, tables):
    groups = list(METRIC_GROUPS)
    lines = ["| reading | " + " | ".join(groups) + " | worst cell | KD t_ramp 0.5 rows | other rows |",
             "|" + "---|" * (len(groups) + 4)]
    for r in readings:
        d = differences(tables[r.key])
        g = group_summary(d)
        fast = np.array([row["law"] == "KD" and row["t_ramp_s"] == 0.5 for row in tables[r.key]])
        lines.append(f"| {r.label} | " + " | ".join(f"{g[k]:.2f}%" for k in groups)
                     + f" | {np.max(np.abs(d)):.1f}% | {np.mean(np.abs(d[fast])):.2f}% | {np.mean(np.abs(d[~fast])):.2f}% |")
    return "\n".join(lines)


def _claims_table(tables, keys_labels):
    paper_check = kdhd_vs_kd(TABLE3)
    ours = {k: kdhd_vs_kd(tables[k]) for k, _ in keys_labels}
    lines = ["| KDHD vs KD, mean variation | paper (text) | paper's Table 3, recomputed | "
             + " | ".join(lab for _, lab in keys_labels) + " |",
             "|" + "---|" * (3 + len(keys_labels))]
    for g, v in CLAIMS.items():
        lines.append(f"| {g} | {v:+.1f}% | {paper_check[g]:+.1f}% | "
                     + " | ".join(f"{ours[k][g]:+.1f}%" for k, _ in keys_labels) + " |")
    return "\n".join(lines)


def write_table3_md(out, tables, readings):
    parts = ["# Table 3: ours / paper (difference)", "",
             "Each cell: our value / the paper's value (our difference from it, in percent). Units as in Table 3.",
             "Settling time: from the end of phase 1, to within 2% of the commanded 0.1 m (a 2 mm band about the",
             "reference), located by linear interpolation between samples; the phase-3 values (from the end of",
             "phase 3, searched in phase 4) are at the end of this page.", ""]
    for r in (AS_WRITTEN, BEST):
        parts += [f"## {r.label}", "", f"`{'table3.csv' if r is AS_WRITTEN else 'table3_best.csv'}`", "",
                  _cell_table(tables[r.key]), ""]
    parts += ["## Mean absolute difference per metric group", "", _summary_table([AS_WRITTEN, BEST], tables), "",
              "## The paper's averaged claims", "",
              _claims_table(tables, [("as_written", "ours, as written"), ("best", "ours, best-supported")]), "",
              "## Settling times after phase 3 (the paper reports phase 1 only)", "",
              "| comp. | law | t_ramp | " + " | ".join(f"{r.key}: ts3 x, y, z [s]" for r in (AS_WRITTEN, BEST)) + " |",
              "|---|---|---|---|---|"]
    for a, b in zip(tables[AS_WRITTEN.key], tables[BEST.key]):
        cells = [", ".join(f"{row[f'ts3_{ax}_s']:.4f}" for ax in "xyz") for row in (a, b)]
        parts.append(f"| {a['comparison']} | {a['law']} | {a['t_ramp_s']:g} | " + " | ".join(cells) + " |")
    parts.append("")
    atomic_write_text(out / "table3.md", "\n".join(parts))


def _extrapolation_section(today, limit) -> list:
    """How far Table 3 at the 1 ms plant step is from its limit h -> 0 (and the paper from both)."""
    idx = {c: i for i, c in enumerate(TABLE3_COLUMNS)}
    a = np.array([[r[c] for c in TABLE3_COLUMNS] for r in today])
    m = np.array([[r[c] for c in TABLE3_COLUMNS] for r in limit])
    err = np.array([[r[c + "_error"] for c in TABLE3_COLUMNS] for r in limit])
    rel = (a - m) / np.abs(m) * 100.0
    L = ["## Discretisation error of the plant: Table 3 at the limit of the plant step", "",
         "The SAP plant's error is first order in its step h and of one sign, so each Table 3 run (paper as",
         "written) is run again at h/2 = 0.5 ms and every metric extrapolated, m* = 2 m(h/2) - m(h), with the",
         "error estimate |m(h/2) - m(h)| (`table3_extrapolated.csv`, columns `*_error`). Settling times are",
         "threshold crossings: they keep m(h/2), and their spread |m(h/2) - m(h)| is reported instead.", "",
         "| metric group | today (1 ms) - limit, mean | worst cell | mean error estimate of the limit |"
         " paper - ours: today | paper - ours: limit |", "|---|---|---|---|---|---|"]
    g_today, g_limit = group_summary(differences(today)), group_summary(differences(limit))
    for g, cols in METRIC_GROUPS.items():
        j = [idx[c] for c in cols]
        kind = " (spread)" if cols[0].startswith("ts_") else ""
        L.append(f"| {g}{kind} | {np.mean(rel[:, j]):+.2f}% | {rel[:, j].flat[np.argmax(np.abs(rel[:, j]))]:+.2f}% | "
                 f"{np.mean(err[:, j] / np.abs(m[:, j])) * 100:.3f}% | {g_today[g]:.2f}% | {g_limit[g]:.2f}% |")
    claims_today, claims_limit = kdhd_vs_kd(today), kdhd_vs_kd(limit)
    L += ["", "The last two columns: mean absolute difference from the paper's Table 3 with today's numbers and",
          "with the limit. KDHD vs KD, mean variation, today / at the limit: "
          + "; ".join(f"{g} {claims_today[g]:+.1f}% / {claims_limit[g]:+.1f}%" for g in METRIC_GROUPS) + ".", ""]
    return L


def write_report(out, tables, steady_rows, figs, readings, extrapolated=None):
    write_table3_md(out, tables, readings)
    dw = differences(tables["as_written"])
    db = differences(tables["best"])
    gw, gb = group_summary(dw), group_summary(db)
    L = ["# kdhd-drake: reproduction of Bruzzone, Fanghella, Basso (Actuators 2022)", "",
         "Produced by `kdhd-drake reproduce`. The plant is a Drake MultibodyPlant of the 3-PUU with SAP",
         "loop-closure constraints (1 ms step); the controller a discrete Drake system at Ts = 5 ms.", "",
         "## Table 3 (case study A)", "",
         f"Paper as written: mean absolute difference per group {', '.join(f'{k} {v:.2f}%' for k, v in gw.items())};"
         f" worst cell {np.max(np.abs(dw)):.1f}% (targets: every group within 5%, every cell within 12%).", "",
         f"Best-supported reading: {', '.join(f'{k} {v:.2f}%' for k, v in gb.items())}; worst cell "
         f"{np.max(np.abs(db)):.1f}% (target: every group within 2%).", "",
         "Cell by cell: [table3.md](table3.md); numbers: `table3.csv`, `table3_best.csv`.", "",
         f"![differences]({figs['table3_diff']})", "",
         "## The paper's claims in our runs (paper as written)", "",
         "| claim | holds in | exceptions |", "|---|---|---|"]
    for claim, (ok, n, fails) in claim_checks(tables["as_written"]).items():
        L.append(f"| {claim} | {ok}/{n} | {', '.join(fails) if fails else 'none'} |")
    L += ["", "Averaged (Section 5.2):", "",
          _claims_table(tables, [("as_written", "ours, as written"), ("best", "ours, best-supported")]), ""]
    L += ["## Steady state, cases B and C (`steady_state.csv`)", "",
          "Displacement after 3 s against the analytic value (K^-1 F for KD and KDHDc, "
          "(K + W_{1/2}(n)/Ts^{1/2} HD)^-1 F for KDHD).", "",
          "| case | law | F [N] | axis | ours [mm] | analytic [mm] | rel. diff |", "|---|---|---|---|---|---|---|"]
    for case, law, fx, fy, fz, axis, d, e in steady_rows:
        L.append(f"| {case} | {law} | ({fx:g}, {fy:g}, {fz:g}) | {axis} | {d:.4f} | {e:.4f} | {(d - e) / e:+.1e} |")
    restored = all(abs(d - e) <= 1e-3 * abs(e) for case, law, *_, d, e in steady_rows if law == "KDHDc")
    L += ["", f"KDHDc restores the KD steady state: **{'yes' if restored else 'no'}** (every KDHDc displacement "
              "within 0.1% of K^-1 F). KDHD alone is stiffer by W_{1/2}(10)/Ts^{1/2} HD, as Section 2 predicts.", "",
          "Case C: the text prints F = (0, 100, 100) N, but the discussion (x_W displacement slightly larger than",
          "y_W, \"a force along x_W\") only fits F = (100, 0, 100) N: with x_P = (1, 1, 0)/sqrt(2) the compliant",
          "axis, F = (100, 0, 100) N gives x_W > y_W > 0, while (0, 100, 100) N gives y_W > x_W. Both are run.", ""]
    L += ["## What the paper does not say: sensitivity of Table 3 to four readings", "",
          "Each row changes one thing from the paper as written (the last row combines the supported ones).",
          "Mean absolute difference from Table 3 per metric group, the worst cell, and the mean over the three",
          "KD rows with t_ramp = 0.5 s against the mean over the other nine rows:", "",
          _summary_table(readings, tables), "",
          "What the evidence says: point-mass legs and a 10-term half-derivative sum (n = 9) each bring most",
          "rows closer; the KD rows with t_ramp = 0.5 s come within about 1% only with one extra sample of",
          "actuation delay, which makes every other row worse, so the paper's KD t_ramp = 0.5 s rows were",
          "probably produced with a different actuation timing; the KDHD tau_1 column matches the largest",
          "positive tau_1 rather than max |tau_1|.", ""]
    if extrapolated is not None:
        L += _extrapolation_section(tables["as_written"], extrapolated)
    L += ["## Figures", ""]
    captions = [("fig01", "Figure 1: W_{1/2}(n)"), ("fig04", "Figure 4: case A, k = 1e3 N/m, external coordinates"),
                ("fig05", "Figure 5: case A, k = 1e3 N/m, actuation forces"),
                ("fig06", "Figure 6: case A, k = 1e4 N/m, external coordinates"),
                ("fig07", "Figure 7: case A, k = 1e4 N/m, actuation forces"),
                ("fig08", "Figure 8: case B, external coordinates"), ("fig09", "Figure 9: case B, actuation forces"),
                ("fig10", "Figure 10: case C, F = (100, 0, 100) N"), ("fig10b", "Figure 10 with F = (0, 100, 100) N"),
                ("fig11", "Figure 11: case C, x-y plane")]
    for key, cap in captions:
        if key in figs:
            L += [f"### {cap}", "", f"![{cap}]({figs[key]})", ""]
    if "animation" in figs:
        L += ["### 3D animation", "", f"[{figs['animation']}]({figs['animation']}): a Meshcat recording of case A "
              "(comparison I, t_ramp = 0.5 s), KD (left) and KDHD (right); open it in a browser, no server needed.", ""]
    atomic_write_text(out / "report.md", "\n".join(L))
