"""KD, KDHD and KDHDc on a 7-DOF arm, on the whole pose: the Franka Emika Panda of models/panda.urdf.

    python examples/arm_kdhd.py --out examples_out/arm [--jobs 2] [--no-recording]

Runs the four shipped arm scenarios (arm_reorient: a 90 degree turn of the tool while it moves
0.1 m along x, y and down; arm_pose_step: a step wrench on the tool at rest; arm_contact: the
tool pressed on a table while it holds its orientation; arm_nullspace: a push on the elbow while
the tool holds) with each law and the Table 2 comparison I tuning per axis. Writes
arm_coordinates.png (the reorientation's six task coordinates, the three laws), arm_cases.png
(the step, the contact force, the elbow push), arm_table.md / arm_table.csv (the paper's metrics
per coordinate: largest joint torque, total effort, largest error, IAE and settling time of the
reorientation), and arm_reorient.html (a Meshcat recording of the reorientation with KDHD).
"""

from pathlib import Path

import numpy as np

from kdhd_drake.app.cli import script_parser
from kdhd_drake.app.outputs import atomic_write_text, ensure_writable_dir, save_figure, write_csv
from kdhd_drake.app.plotting import law_colour, plot_external_coordinates
from kdhd_drake.app.reproduce import run_all
from kdhd_drake.core.contact_metrics import normal_force
from kdhd_drake.core.metrics import integral_absolute_error, max_abs, settling_time, total_effort
from kdhd_drake.scenario.cases import shipped_scenario
from kdhd_drake.scenario.files import with_changes

LAWS = ("KD", "KDHD", "KDHDc")
SCENARIOS = ("arm_reorient", "arm_pose_step", "arm_contact", "arm_nullspace")
# Settling band: 0.2% of the commanded motion (0.2 mm of 0.1 m; 3.1 mrad of 90 degrees). Table 3's 2%
# is wider than every error of these runs.
BAND = 0.002


def runs():
    return {(name, law): with_changes(shipped_scenario(name), {"controller.law": law, "name": f"{name}_{law}"})
            for name in SCENARIOS for law in LAWS}


def reorient_metrics(sig) -> dict:
    """The paper's metrics (Section 5.2) of the reorientation, per task coordinate: the largest
    |tau_i| per joint [N m], E_tot [N^2 m^2 s], and per coordinate the largest error, the IAE and
    the settling time after the first ramp (mm, mm s for positions; mrad, mrad s for rotations)."""
    tr = sig.scenario.trajectory
    e = sig["e"]
    rotational = sig.resolved.law.kinematics.task.rotational
    band = np.where(rotational, BAND * np.radians(90.0), BAND * 0.1)
    ts = np.array([settling_time(sig.t, e[:, [j]], band[j], tr.t_ramp, tr.t_ramp + tr.t_stop)[0] for j in range(e.shape[1])])
    return {"tau_max": max_abs(sig["tau"]), "E_tot": total_effort(sig.t, sig["tau"]),
            "e_max": max_abs(e) * 1e3, "iae": integral_absolute_error(sig.t, e) * 1e3, "ts": ts}


def main(argv=None):
    ap = script_parser(__doc__)
    ap.add_argument("--out", default="examples_out/arm", help="output folder")
    ap.add_argument("--jobs", type=int, default=None, help="parallel runs (default: all cores)")
    ap.add_argument("--no-recording", action="store_true", help="skip arm_reorient.html")
    args = ap.parse_args(argv)
    out = ensure_writable_dir(Path(args.out))
    scenarios = runs()
    results = run_all(list(scenarios.values()), args.jobs, progress=True)
    sig = {key: results[repr(s)] for key, s in scenarios.items()}
    plot_external_coordinates([sig[("arm_reorient", law)] for law in LAWS], out / "arm_coordinates.png",
                              "Panda: a 90 degree turn of the tool while it moves (task coordinates)")
    _cases_figure(out, sig)
    rows, lines = _table(sig)
    write_csv(out / "arm_table.csv", rows[0], rows[1:])
    atomic_write_text(out / "arm_table.md", "\n".join(lines) + "\n")
    print("\n".join(lines))
    if not args.no_recording:
        record(out / "arm_reorient.html")
    print(f"wrote {out}/")
    return {law: reorient_metrics(sig[("arm_reorient", law)]) for law in LAWS}, sig


def _table(sig):
    comps = sig[("arm_reorient", "KD")].resolved.law.kinematics.task.error_components
    header = ["law", *[f"tau{i + 1}_max_Nm" for i in range(7)], "E_tot_N2m2s",
              *[f"emax_{c}" for c in comps], *[f"iae_{c}" for c in comps], *[f"ts_{c}_s" for c in comps]]
    rows = [header]
    units = ["mrad" if c.startswith("r") else "mm" for c in comps]
    lines = ["Reorientation (arm_reorient), comparison I: largest joint torque, total effort, and per task coordinate "
             "the largest error, IAE and settling time (0.2% band) after the first ramp.", "",
             "| law | max abs(tau_i) [N m] | E_tot [N^2 m^2 s] | " + " | ".join(f"e_max {c} [{u}]" for c, u in zip(comps, units))
             + " | " + " | ".join(f"IAE {c} [{u} s]" for c, u in zip(comps, units)) + " | "
             + " | ".join(f"t_s {c} [s]" for c in comps) + " |",
             "|---" * (3 + 3 * len(comps)) + "|"]
    for law in LAWS:
        m = reorient_metrics(sig[("arm_reorient", law)])
        rows.append([law, *m["tau_max"], m["E_tot"], *m["e_max"], *m["iae"], *m["ts"]])
        lines.append(f"| {law} | {', '.join(f'{v:.2f}' for v in m['tau_max'])} | {m['E_tot']:.1f} | "
                     + " | ".join(f"{v:.2f}" for v in m["e_max"]) + " | " + " | ".join(f"{v:.2f}" for v in m["iae"])
                     + " | " + " | ".join(f"{v:.3f}" for v in m["ts"]) + " |")
    lines += ["", "| law | step: steady tool displacement [mm] and rotation [mrad] | contact: peak / steady normal force [N] "
              "| elbow push: tool moved [mm, mrad] |", "|---|---|---|---|"]
    for law in LAWS:
        step = -sig[("arm_pose_step", law)]["e"][-1] * 1e3
        c = sig[("arm_contact", law)]
        fn = normal_force(c["Fc"], c["nc"])
        e_ns = sig[("arm_nullspace", law)]["e"]
        ns = np.abs(e_ns[-1]) * 1e3
        still = np.max(np.ptp(e_ns[-100:], axis=0)) < 1e-5  # at rest over the last 0.5 s
        lines.append(f"| {law} | {np.round(step[3:], 3).tolist()}, {np.round(step[:3], 3).tolist()} | {np.max(fn):.1f} / "
                     f"{fn[-1]:.2f} | {np.max(ns[3:]):.4f}, {np.max(ns[:3]):.4f}"
                     f"{'' if still else ' (not at rest: a sustained oscillation)'} |")
    return rows, lines


def _cases_figure(out, sig):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(14, 4))
    for law in LAWS:
        s = sig[("arm_pose_step", law)]
        axes[0].plot(s.t, -s["e"][:, 5] * 1e3, color=law_colour(law), lw=1.2, label=f"{law}: z [mm]")
        axes[0].plot(s.t, -s["e"][:, 2] * 1e3, color=law_colour(law), lw=1.0, ls="--", label=f"{law}: rz [mrad]")
        c = sig[("arm_contact", law)]
        axes[1].plot(c.t, normal_force(c["Fc"], c["nc"]), color=law_colour(law), lw=1.2, label=law)
        n = sig[("arm_nullspace", law)]
        axes[2].plot(n.t, np.linalg.norm(n["e"][:, 3:], axis=1) * 1e3, color=law_colour(law), lw=1.2, label=f"{law}: tool |dp| [mm]")
    axes[0].set_title("step wrench on the tool: displacement from the reference", fontsize=10)
    axes[1].set_title("pressing on the table: normal contact force [N]", fontsize=10)
    axes[2].set_title("push on the elbow (2 N): the tool's displacement", fontsize=10)
    for ax in axes:
        ax.set_xlabel("t [s]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, out / "arm_cases.png", dpi=110)
    plt.close(fig)


def record(path, law="KDHD"):
    """A Meshcat recording of the reorientation (Drake's illustration), as a page that plays offline."""
    from kdhd_drake.app.animation import record_scenario

    record_scenario(path, with_changes(shipped_scenario("arm_reorient"), {"controller.law": law}),
                    camera_W=[0.95, -0.85, 0.75], target_W=[0.25, 0.0, 0.35])


if __name__ == "__main__":
    main()
