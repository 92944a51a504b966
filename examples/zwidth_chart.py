"""The passive region (Z-width) of each law for the orders 0.3 to 1.5, at 1 kHz and 200 Hz, with 0,
1 and 2 cycles of delay, the paper's Table 2 gains on it.

    python examples/zwidth_chart.py --out examples_out/zwidth [--b 120]

For KD, KDHD and KDHDc (GL, n = 10; HD by the tuning rule at each K: psi of comparison I, m = 5 kg)
on one axis of physical damping b: the (K, D) region the sampled law renders passively with the
robot (core/zwidth.py: Colgate and Schenkel's condition with z^-d), and the gains of Table 2
(comparison I, k = 1000 N/m) as circles. Writes zwidth_1khz.png, zwidth_200hz.png, zwidth_chart.csv
and zwidth_chart.md (per order, rate, delay and law: whether the Table 2 gains are passive, the
damping they need, and the largest passive D at their K).
"""

from pathlib import Path

import numpy as np

from kdhd_drake.app.cli import script_parser
from kdhd_drake.app.outputs import atomic_write_text, ensure_writable_dir, write_csv
from kdhd_drake.app.zwidth import LAWS, rule_half_damping, table2_point, zwidth_chart
from kdhd_drake.core.discretizations import make_filter
from kdhd_drake.core.zwidth import SampledAxis, delayed_damping_needed, frequency_grid, z_width

ORDERS = (0.3, 0.5, 0.7, 1.0, 1.5)
RATES = {"1khz": 0.001, "200hz": 0.005}
DELAYS = (0, 1, 2)


def main(argv=None):
    ap = script_parser(__doc__)
    ap.add_argument("--out", default="examples_out/zwidth", help="output folder")
    ap.add_argument("--b", type=float, default=120.0, help="the robot's physical damping [N s/m]")
    args = ap.parse_args(argv)
    out = ensure_writable_dir(Path(args.out))
    rows = []
    for name, Ts in RATES.items():
        rows += zwidth_chart(out / f"zwidth_{name}.png", args.b, Ts, ORDERS, DELAYS)
    write_csv(out / "zwidth_chart.csv", ["Ts", "alpha", "law", "delay_cycles", "K", "D_lo", "D_hi"], rows)
    lines = [f"| rate | α | delay | law | Table 2 (K, D) passive with b = {args.b:g}? | the damping it needs [N s/m] | "
             "largest D passive at K = 1000 N/m [N s/m] |", "|---|---|---|---|---|---|---|"]
    for name, Ts in RATES.items():
        w = frequency_grid(Ts)
        for alpha in ORDERS:
            f = make_filter("gl", alpha, Ts, 1, n=10)
            for d in DELAYS:
                for law in LAWS:
                    axis = SampledAxis.of_filter(law, f, w)
                    K0, D0, _ = table2_point(law, alpha, Ts)
                    (_, lo, hi), = z_width(axis, [K0], args.b, d, HD=rule_half_damping(law, K0, alpha))
                    passive = bool(np.isfinite(lo) and lo <= D0 <= hi)
                    base, per_unit = axis.parts(K0, D0, rule_half_damping(law, K0, alpha), "D")
                    need = float(np.max(delayed_damping_needed(base + D0 * per_unit, w, Ts, d)))
                    lines.append(f"| {name} | {alpha:g} | {d} | {law} | {'yes' if passive else 'no'} (D = {D0:.3g}) | {need:.1f} | "
                                 + (f"{hi:.3g}" if np.isfinite(hi) else "none") + " |")
    atomic_write_text(out / "zwidth_chart.md", "\n".join(lines) + "\n")
    print("\n".join(lines))
    print(f"wrote {out}/")


if __name__ == "__main__":
    main()
