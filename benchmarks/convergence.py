"""Convergence of the metrics in the plant step and in CENIC's accuracy (run by hand; numbers in docs/paper.md and docs/sweeps.md).

    python benchmarks/convergence.py [--out convergence.md]

For case A (KDHD, comparison I, t_ramp 0.5 s, 7 s) and case B (KDHDc, 3 s): E_tot, the summed IAE,
the largest motor force and (case B) the steady-state displacement error, against the SAP plant's
step h = 2.5, 1, 0.5, 0.25 ms and against a continuous plant under CENIC at accuracies 1e-6, 1e-7,
1e-8, with the wall time of each run; the observed order from h = 1, 0.5, 0.25 ms; each value's
distance from the Richardson limit of (0.5, 0.25) ms.
"""

import time

import numpy as np

from kdhd_drake.app.cli import script_parser
from kdhd_drake.core.extrapolation import observed_order, richardson_first_order
from kdhd_drake.core.metrics import integral_absolute_error, max_abs, total_effort
from kdhd_drake.scenario import cases
from kdhd_drake.scenario.files import with_changes
from kdhd_drake.scenario.run import simulate

STEPS = (2.5e-3, 1e-3, 5e-4, 2.5e-4)
ACCURACIES = (1e-6, 1e-7, 1e-8)
NAMES = ("E_tot [N^2 s]", "IAE x+y+z [mm s]", "max |tau| [N]", "steady-state error (rel.)")


def metrics(sig):
    m = [total_effort(sig.t, sig["tau"]), float(np.sum(integral_absolute_error(sig.t, sig["e"]))) * 1e3,
         float(np.max(max_abs(sig["tau"])))]
    if sig.scenario.trajectory.kind == "constant":
        expected = sig.resolved.static_displacement()
        m.append(float(np.max(np.abs((sig["x"][-1] - sig["xd"][-1]) / expected - 1))))
    return np.array(m)


def run(s):
    t0 = time.perf_counter()
    sig = simulate(s)
    return metrics(sig), time.perf_counter() - t0


def table(label, base):
    rows = {}
    for h in STEPS:
        rows[f"SAP h = {h * 1e3:g} ms"] = run(with_changes(base, {"plant_config.time_step": h}))
    for a in ACCURACIES:
        rows[f"CENIC accuracy {a:g}"] = run(with_changes(base, {
            "plant_config.time_step": 0.0, "simulator_config.integration_scheme": "cenic",
            "simulator_config.accuracy": a, "simulator_config.max_step_size": base.controller.Ts}))
    m = {k: v[0] for k, v in rows.items()}
    limit, _ = richardson_first_order(m["SAP h = 0.5 ms"], m["SAP h = 0.25 ms"])
    order = observed_order(m["SAP h = 1 ms"], m["SAP h = 0.5 ms"], m["SAP h = 0.25 ms"])
    n = len(limit)
    lines = [f"### {label}", "", "| run | wall | " + " | ".join(NAMES[:n]) + " | distance from the SAP limit (E_tot, IAE, max tau) |",
             "|" + "---|" * (n + 3)]
    for k, (v, wall) in rows.items():
        dist = ", ".join(f"{(v[j] - limit[j]) / abs(limit[j]) * 100:+.3f}%" for j in range(3))
        lines.append(f"| {k} | {wall:.2f} s | " + " | ".join(f"{x:.6g}" for x in v) + f" | {dist} |")
    lines.append("| Richardson limit of (0.5, 0.25) ms | | " + " | ".join(f"{x:.6g}" for x in limit) + " | |")
    lines.append("| observed order in h (1, 0.5, 0.25 ms) | | " + " | ".join(f"{p:.2f}" for p in order) + " | |")
    return "\n".join(lines) + "\n", rows, limit


def plot(path, results):
    """Distance of each metric from its limit against the plant step (SAP) and the accuracy (CENIC)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for (label, rows, limit), marker in zip(results, ("o", "s")):
        for j, (name, color) in enumerate(zip(NAMES[:3], ("tab:blue", "tab:orange", "tab:green"))):
            sap = [(float(k.split("= ")[1].split()[0]) * 1e-3, abs(v[0][j] - limit[j]) / abs(limit[j]))
                   for k, v in rows.items() if k.startswith("SAP")]
            cen = [(float(k.split()[-1]), abs(v[0][j] - limit[j]) / abs(limit[j])) for k, v in rows.items()
                   if k.startswith("CENIC")]
            kw = dict(color=color, marker=marker, ls="-" if marker == "o" else "--", ms=5)
            axes[0].loglog(*zip(*sap), label=f"{label.split(' (')[0]}: {name}", **kw)
            axes[1].loglog(*zip(*cen), **kw)
    h = np.array([2.5e-3, 2.5e-4])
    axes[0].loglog(h, 0.012 * h / 1e-3, "k:", lw=1, label="slope 1")
    from matplotlib.ticker import NullLocator

    axes[0].set_xticks(list(STEPS), [f"{h * 1e3:g} ms" for h in STEPS])
    axes[0].xaxis.set_minor_locator(NullLocator())
    axes[0].set_xlabel("SAP plant step h")
    axes[1].set_xlabel("CENIC accuracy")
    for ax in axes:
        ax.set_ylabel("|m - m*| / m*  (m*: Richardson limit of SAP)")
        ax.grid(alpha=0.3, which="both")
    axes[0].set_title("discrete SAP plant: first order in h", fontsize=10)
    axes[1].set_title("continuous plant, error-controlled (CENIC)", fontsize=10)
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main(argv=None):
    ap = script_parser(__doc__)
    ap.add_argument("--out", default=None, help="also write the tables to this Markdown file")
    ap.add_argument("--plot", default=None, help="also plot the convergence to this PNG")
    args = ap.parse_args(argv)
    simulate(cases.case_b("KDHDc"))  # warm-up
    results = []
    for label, s in (("Case A (KDHD, comparison I, t_ramp 0.5 s, 7 s)", cases.case_a("I", "KDHD", 0.5)),
                     ("Case B (KDHDc, comparison II, 3 s)", cases.case_b("KDHDc"))):
        text, rows, limit = table(label, s)
        print(text)
        results.append((label, rows, limit, text))
    if args.out:
        open(args.out, "w").write("\n".join(r[3] for r in results))
    if args.plot:
        plot(args.plot, [r[:3] for r in results])


if __name__ == "__main__":
    main()
