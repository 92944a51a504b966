"""KD, KDHD and KDHDc on a serial robot: a SCARA in Schoenflies motion (x, y, z, yaw).

    python examples/scara_kdhd.py [--out examples_out/scara]

A rectangular approach/depart reference (down, across with a 45° turn of the tool, up) and a push
on the tool (a force and a torque about z) from t = 1 s, with the stiffness in a principal frame
rotated 30° about z. The same figures as case study A, and its metrics per law.
"""

from pathlib import Path

import numpy as np

from kdhd_drake.app.cli import script_parser
from kdhd_drake.app.plotting import plot_actuation_forces, plot_external_coordinates
from kdhd_drake.core.metrics import integral_absolute_error, max_abs, total_effort
from kdhd_drake.scenario.cases import shipped_scenario
from kdhd_drake.scenario.files import with_changes
from kdhd_drake.scenario.run import simulate


def scenario(law="KDHD", duration=5.0):
    """The shipped scenarios/scara_approach.yaml with another law or duration."""
    return with_changes(shipped_scenario("scara_approach"), {"controller.law": law, "duration": duration,
                                                             "name": f"scara_{law}"})


def main(argv=None):
    ap = script_parser(__doc__)
    ap.add_argument("--out", default="examples_out/scara", help="output folder")
    ap.add_argument("--duration", type=float, default=5.0, help="simulated time of each run [s]")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    runs = [simulate(scenario(law, args.duration)) for law in ("KD", "KDHD", "KDHDc")]
    plot_external_coordinates(runs, out / "scara_coordinates.png", "SCARA: external coordinates")
    plot_actuation_forces(runs, out / "scara_efforts.png", "SCARA: joint efforts")
    print("law    | max |tau| (N m, N m, N, N m)   | E_tot  | e_max x, y, z [mm], yaw [mrad] | IAE [mm s | mrad s] "
          "| x - x_d pushed at t = 2.95 s [mm, mrad]")
    rows = {}
    for sig in runs:
        e = sig["e"]
        # Under the push, at the end of the hold at the far corner (t = 2.95 s): x - x_d [mm, mrad].
        k_hold = int(round(2.95 / sig.resolved.Ts))
        held = (-e[k_hold] * 1e3) if len(sig.t) > k_hold else np.full(4, np.nan)
        rows[sig.scenario.controller.law] = dict(
            tau_max=max_abs(sig["tau"]), E_tot=total_effort(sig.t, sig["tau"]),
            e_max=max_abs(e) * 1e3, iae=integral_absolute_error(sig.t, e) * 1e3, held=held)
        r = rows[sig.scenario.controller.law]
        print(f"{sig.scenario.controller.law:6s} | {np.round(r['tau_max'], 2)} | {r['E_tot']:.1f} | "
              f"{np.round(r['e_max'], 2)} | {np.round(r['iae'], 2)} | {np.round(r['held'], 3)}")
    print(f"figures in {out}/")
    return rows


if __name__ == "__main__":
    main()
