"""The paper's case study A in six coordinates, on the Gough–Stewart platform (6-UPS).

    python examples/stewart_case_a.py --out examples_out/stewart [--jobs 2] [--no-recording]

scenarios/stewart_case_a.yaml: the four-phase trapezoid applied to a pose displacement (30 mm along
x, y, z and 5 degrees in roll, pitch and yaw), t_ramp 0.5 and 1 s, KD against KDHD and KDHDc with the
three Table 2 comparisons (18 runs). Writes stewart_table.md / .csv (the paper's metrics per
coordinate: the largest force of each leg, the total effort, the largest error, the IAE and the
settling time within 2% of the displacement), stewart_claims.md (the paper's claims counted here),
stewart_coordinates.png and stewart_forces.png (comparison I, t_ramp 0.5 s) and stewart_case_a.html
(a Meshcat recording, KDHD).
"""

from pathlib import Path

import numpy as np

from kdhd_drake.app.cli import script_parser
from kdhd_drake.app.outputs import atomic_write_text, ensure_writable_dir, write_csv
from kdhd_drake.app.plotting import plot_actuation_forces, plot_external_coordinates
from kdhd_drake.app.reproduce import run_all
from kdhd_drake.core.metrics import integral_absolute_error, max_abs, settling_time, total_effort
from kdhd_drake.scenario.cases import shipped_scenario
from kdhd_drake.scenario.files import with_changes

LAWS = ("KD", "KDHD", "KDHDc")
COMPARISONS = ("I", "II", "III")
RAMPS = (0.5, 1.0)
COMPONENTS = ("rx", "ry", "rz", "x", "y", "z")
BAND = 0.02  # settling band: 2% of the displacement (0.6 mm of 30 mm, 0.1 deg of 5 deg), as in Table 3


def runs():
    return {(c, law, tr): with_changes(shipped_scenario("stewart_case_a"), {
        "controller.law": law, "controller.comparison": c, "trajectory.t_ramp": tr, "name": f"stewart_case_a_{c}_{law}_ramp{tr:g}"})
        for c in COMPARISONS for law in LAWS for tr in RAMPS}


def metrics(sig) -> dict:
    """The paper's metrics (Section 5.2) per coordinate: tau_max per leg [N], E_tot [N^2 s], and per
    task coordinate e_max and IAE (mm, mm s; mrad, mrad s for rotations) and the settling time after
    the first ramp [s]."""
    tr = sig.scenario.trajectory
    e = sig["e"]
    band = np.array([BAND * np.radians(5.0)] * 3 + [BAND * 0.03] * 3)
    ts = np.array([settling_time(sig.t, e[:, [j]], band[j], tr.t_ramp, tr.t_ramp + tr.t_stop)[0] for j in range(6)])
    return {"tau_max": max_abs(sig["tau"]), "E_tot": total_effort(sig.t, sig["tau"]), "e_max": max_abs(e) * 1e3,
            "iae": integral_absolute_error(sig.t, e) * 1e3, "ts": ts}


def claims(m) -> list[str]:
    """The paper's claims (KDHD against KD, each comparison and ramp) counted in these runs."""
    pairs = [(m[(c, "KD", tr)], m[(c, "KDHD", tr)]) for c in COMPARISONS for tr in RAMPS]
    iae = sum(int(np.sum(hd["iae"] < kd["iae"])) for kd, hd in pairs)
    force = sum(int(np.sum(hd["tau_max"] < kd["tau_max"])) for kd, hd in pairs)
    effort = sum(int(hd["E_tot"] > kd["E_tot"]) for kd, hd in pairs)
    emax = sum(int(np.sum(hd["e_max"] < kd["e_max"])) for kd, hd in pairs)
    ts = sum(int(np.sum(hd["ts"] < kd["ts"])) for kd, hd in pairs)
    mean = lambda key: 100 * np.mean([np.mean(hd[key] / kd[key] - 1) for kd, hd in pairs])  # noqa: E731
    n = len(pairs)
    return [f"- lower IAE with KDHD: {iae}/{6 * n} coordinates (mean {mean('iae'):+.1f}%)",
            f"- lower largest leg force with KDHD: {force}/{6 * n} legs (mean {mean('tau_max'):+.1f}%)",
            f"- higher total effort with KDHD: {effort}/{n} runs (mean {mean('E_tot'):+.1f}%)",
            f"- lower largest error with KDHD: {emax}/{6 * n} coordinates (mean {mean('e_max'):+.1f}%)",
            f"- shorter settling time with KDHD: {ts}/{6 * n} coordinates (mean {mean('ts'):+.1f}%)"]


def main(argv=None):
    ap = script_parser(__doc__)
    ap.add_argument("--out", default="examples_out/stewart", help="output folder")
    ap.add_argument("--jobs", type=int, default=None, help="parallel runs (default: all cores)")
    ap.add_argument("--no-recording", action="store_true", help="skip stewart_case_a.html")
    args = ap.parse_args(argv)
    out = ensure_writable_dir(Path(args.out))
    scenarios = runs()
    results = run_all(list(scenarios.values()), args.jobs, progress=True)
    sig = {key: results[repr(s)] for key, s in scenarios.items()}
    m = {key: metrics(s) for key, s in sig.items()}
    header = ["comparison", "law", "t_ramp_s", *[f"tau{i + 1}_max_N" for i in range(6)], "E_tot_N2s",
              *[f"emax_{c}" for c in COMPONENTS], *[f"iae_{c}" for c in COMPONENTS], *[f"ts_{c}_s" for c in COMPONENTS]]
    write_csv(out / "stewart_table.csv", header, [[*k, *v["tau_max"], v["E_tot"], *v["e_max"], *v["iae"], *v["ts"]]
                                                  for k, v in m.items()])
    lines = ["Case A in six coordinates (30 mm, 5 deg): largest leg force, total effort, and per coordinate (rx, ry, rz "
             "[mrad], x, y, z [mm]) the largest error, IAE and settling time.", "",
             "| comparison | law | t_ramp [s] | max abs(tau_i), legs 1-6 [N] | E_tot [N^2 s] | e_max | IAE | t_s [s] |",
             "|---|---|---|---|---|---|---|---|"]
    for k, v in m.items():
        fmt = lambda a, d=2: ", ".join(f"{x:.{d}f}" for x in a)  # noqa: E731
        lines.append(f"| {k[0]} | {k[1]} | {k[2]:g} | {fmt(v['tau_max'])} | {v['E_tot']:.2f} | {fmt(v['e_max'])} | "
                     f"{fmt(v['iae'])} | {fmt(v['ts'], 3)} |")
    atomic_write_text(out / "stewart_table.md", "\n".join(lines) + "\n")
    claim_lines = ["KDHD against KD, case A in six coordinates (3 comparisons x 2 ramps):", ""] + claims(m)
    atomic_write_text(out / "stewart_claims.md", "\n".join(claim_lines) + "\n")
    print("\n".join(claim_lines))
    runs_i = [sig[("I", law, 0.5)] for law in LAWS]
    plot_external_coordinates(runs_i, out / "stewart_coordinates.png", "Stewart platform, case A in six coordinates (comparison I)")
    plot_actuation_forces(runs_i, out / "stewart_forces.png", "Stewart platform: leg forces (comparison I, t_ramp 0.5 s)")
    if not args.no_recording:
        record(out / "stewart_case_a.html")
    print(f"wrote {out}/")
    return m


def record(path, law="KDHD"):
    """A Meshcat recording of case A (comparison I, t_ramp 0.5 s), as a page that plays offline."""
    from kdhd_drake.app.animation import record_scenario

    record_scenario(path, with_changes(shipped_scenario("stewart_case_a"), {"controller.law": law}),
                    camera_W=[0.6, -0.7, 0.5], target_W=[0.0, 0.0, 0.15], lift_m=0.05)


if __name__ == "__main__":
    main()
