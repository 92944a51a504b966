"""Force tracking on top of the impedance: where each law and integral order is stable, and how fast it tracks.

    python examples/force_study.py --out examples_out/force [--jobs 2]

The 3-PUU pressing a wall at 20 N (scenarios/force_press.yaml: the reference stops 5 mm short
of the wall, the force loop moves it on from t = 1 s; the contact force is its sensor) with KD,
KDHD and KDHDc as the inner impedance, on walls of 1e3 to 1e6 N/m, for three integral gains ki
of an ordinary integral (order 1) and for a half-order integral (order 0.5); and the Panda
pressing a table at 10 N from its force-torque sensor while it slides 0.1 m along it (friction
0.3, scenarios/arm_force_slide.yaml), with each law. Writes force_map.png (the force's swing over
the last 2 s and its error at the end against the wall's stiffness, beside the linearised loop's
largest |z|), force_press.png (the force over time on a 1e5 N/m wall), force_slide.png (the
Panda's normal force while it slides), force_table.md / force_table.csv (per law, wall and
gain: the final error, the overshoot, the 2% settling time after contact and the predicted |z|),
and force_slide.html (unless --no-recording), a Meshcat recording of the Panda's slide with
KDHDc: the wanted force a green arrow at the tool, the measured one a red arrow, 1 cm per newton.
"""

import dataclasses
from pathlib import Path

import numpy as np

from kdhd_drake.app.cli import script_parser
from kdhd_drake.app.outputs import atomic_write_text, ensure_writable_dir, save_figure, write_csv
from kdhd_drake.app.reproduce import run_all
from kdhd_drake.core.linear_analysis import controller_state_space, force_loop_on_wall
from kdhd_drake.scenario.cases import shipped_scenario
from kdhd_drake.scenario.files import with_changes
from kdhd_drake.scenario.resolve import resolve

LAWS = ("KD", "KDHD", "KDHDc")
COLORS = {"KD": "tab:blue", "KDHD": "tab:purple", "KDHDc": "goldenrod"}
WALLS = (1e3, 1e4, 1e5, 1e6)
GAINS = (0.001, 0.002, 0.004)  # ki [m/(N s)], order 1
HALF = 0.002  # ki [m/(N s^0.5)] of the half-order integral
DURATION = 10.0


def press(law, k_e, ki, order=1.0):
    return with_changes(shipped_scenario("force_press"), {
        "controller.law": law, "environment[0].stiffness": k_e, "force.ki": ki, "force.order": order, "duration": DURATION,
        "trajectory.times": [0.0, 1.0, DURATION], "name": f"force_press_{law}_{k_e:.0e}_{ki:g}_{order:g}"})


def slide(law, tau_s=None):
    """The Panda's slide with ``law``, its sensor filtered as shipped (10 ms) or with ``tau_s``."""
    changes = {"controller.law": law, "name": f"arm_force_slide_{law}_{tau_s}"}
    if tau_s is not None:
        changes["force_sensor.filter_time_constant_s"] = tau_s
    return with_changes(shipped_scenario("arm_force_slide"), changes)


def record_slide(path, law="KDHDc"):
    """The Panda's slide in a Meshcat recording: the force loop's wanted (green) and measured (red)
    force as arrows at the tool, 1 cm per newton."""
    from kdhd_drake.app.animation import record_scenario

    record_scenario(path, slide(law), camera_W=[1.0, -0.9, 0.6], target_W=[0.5, 0.0, 0.1])


def predicted_abs_z(s) -> float:
    """The largest |z| of the force loop linearised on the wall (order 1 only; nan otherwise)."""
    r = resolve(s)
    if r.scenario.force.order != 1.0:
        return float("nan")
    g = r.gains
    one = dataclasses.replace(g, K=g.K[2:3, 2:3], D=g.D[2:3, 2:3], HD=g.HD[2:3, 2:3])
    M_zz = r.robot.inertia_at(r.reference.value(0.0).ravel())[2, 2]
    A = force_loop_on_wall(M_zz, r.scenario.environment[0].stiffness, controller_state_space(one, r.law.filter, 1), r.Ts,
                           r.scenario.force.ki, r.plant_step)
    return float(np.max(np.abs(np.linalg.eigvals(A))))


def press_metrics(sig) -> dict:
    """Final error [N], overshoot [N] above the setpoint after the first contact, the swing over the
    last 2 s [N], and the 2% settling time after the first contact [s] (nan if never settled)."""
    F, t = sig["force"][:, 0], sig.t
    Fd = sig.scenario.force.setpoint
    touched = np.flatnonzero(sig["in_contact"] > 0)
    t0 = t[touched[0]] if touched.size else np.nan
    after = t >= t0 if touched.size else np.zeros_like(t, dtype=bool)
    outside = np.flatnonzero(after & (np.abs(F - Fd) > 0.02 * Fd))
    settled = t[outside[-1] + 1] - t0 if outside.size and outside[-1] + 1 < len(t) else (0.0 if touched.size else np.nan)
    last = t > t[-1] - 2.0
    return {"error": float(F[-1] - Fd), "overshoot": float(max(0.0, np.max(F[after]) - Fd)) if touched.size else np.nan,
            "swing": float(np.ptp(F[last])), "settling": float(settled) if np.max(np.abs(F[last] - Fd)) < 0.02 * Fd else np.nan}


def main(argv=None):
    ap = script_parser(__doc__)
    ap.add_argument("--out", default="examples_out/force", help="output folder")
    ap.add_argument("--jobs", type=int, default=None, help="parallel runs (default: all cores)")
    ap.add_argument("--no-recording", action="store_true", help="skip the Meshcat recording force_slide.html")
    args = ap.parse_args(argv)
    out = ensure_writable_dir(Path(args.out))
    runs = {(law, k_e, ki, 1.0): press(law, k_e, ki) for law in LAWS for k_e in WALLS for ki in GAINS}
    runs.update({(law, k_e, HALF, 0.5): press(law, k_e, HALF, 0.5) for law in LAWS for k_e in WALLS})
    runs.update({("slide", law): slide(law) for law in LAWS})
    runs.update({("slide_unfiltered", law): slide(law, 0.0) for law in LAWS})
    results = run_all(list(runs.values()), args.jobs, progress=True)
    sig = {key: results[repr(s)] for key, s in runs.items()}
    rows = [["law", "wall_N_per_m", "ki", "order", "final_error_N", "overshoot_N", "swing_N", "settling_s", "predicted_abs_z"]]
    lines = ["| law | wall [N/m] | ki | order | final error [N] | overshoot [N] | swing, last 2 s [N] | settling [s] | "
             "predicted abs(z) |", "|---|---|---|---|---|---|---|---|---|"]
    table = {}
    for key, s in runs.items():
        if key[0] in ("slide", "slide_unfiltered"):
            continue
        m = press_metrics(sig[key])
        z = predicted_abs_z(s)
        table[key] = (m, z)
        law, k_e, ki, order = key
        rows.append([law, k_e, ki, order, m["error"], m["overshoot"], m["swing"], m["settling"], z])
        lines.append(f"| {law} | {k_e:.0e} | {ki:g} | {order:g} | {m['error']:.4f} | {m['overshoot']:.2f} | {m['swing']:.3f} | "
                     f"{m['settling']:.2f} | {z:.4f} |")
    write_csv(out / "force_table.csv", rows[0], rows[1:])
    atomic_write_text(out / "force_table.md", "\n".join(lines) + "\n")
    print("\n".join(lines))
    _figures(out, sig, table)
    if not args.no_recording:
        record_slide(out / "force_slide.html")
    print(f"wrote {out}/")
    return table, sig


def _figures(out, sig, table):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(15, 4.2))
    marks = {0.001: "o", 0.002: "s", 0.004: "^"}
    for law in LAWS:
        for ki in GAINS:
            keys = [(law, k_e, ki, 1.0) for k_e in WALLS]
            kw = dict(color=COLORS[law], marker=marks[ki], ms=5, lw=1)
            axes[0].loglog(WALLS, [max(table[k][0]["swing"], 1e-4) for k in keys], label=f"{law}, ki {ki:g}", **kw)
            axes[1].semilogx(WALLS, [table[k][1] for k in keys], **kw)
        keys = [(law, k_e, HALF, 0.5) for k_e in WALLS]
        axes[2].semilogx(WALLS, [abs(table[k][0]["error"]) for k in keys], color=COLORS[law], marker="D", label=f"{law}, order 0.5")
        axes[2].semilogx(WALLS, [abs(table[(law, k_e, HALF, 1.0)][0]["error"]) for k_e in WALLS], color=COLORS[law], ls="--",
                         marker="s", label=f"{law}, order 1")
    axes[0].axhline(0.05, color="0.5", lw=0.8, ls=":")
    axes[0].set_ylabel("force swing over the last 2 s [N] (simulated)")
    axes[1].axhline(1.0, color="0.5", lw=0.8, ls=":")
    axes[1].set_ylabel("largest abs(z) of the linearised loop (predicted)")
    axes[2].set_yscale("log")
    axes[2].set_ylabel(f"abs(final error) at {DURATION:g} s [N], ki {HALF:g}")
    for ax in axes:
        ax.set_xlabel("wall stiffness k_e [N/m]")
        ax.grid(alpha=0.3, which="both")
    axes[0].legend(fontsize=6, ncol=3)
    axes[2].legend(fontsize=6)
    fig.suptitle("3-PUU pressing a wall at 20 N: force loop stability and accuracy (order 1: where abs(z) > 1 it oscillates)",
                 fontsize=10)
    fig.tight_layout()
    save_figure(fig, out / "force_map.png", dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(8, 4))
    for law in LAWS:
        for ki, ls in ((0.002, "-"), (0.004, ":")):
            s = sig[(law, 1e5, ki, 1.0)]
            ax.plot(s.t, s["force"][:, 0], color=COLORS[law], ls=ls, lw=1.1, label=f"{law}, ki {ki:g}")
        s = sig[(law, 1e5, HALF, 0.5)]
        ax.plot(s.t, s["force"][:, 0], color=COLORS[law], ls="--", lw=1.1, label=f"{law}, order 0.5")
    ax.axhline(20.0, color="0.3", lw=0.8)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("normal force [N] (setpoint 20 N)")
    ax.set_ylim(0, 40)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=3)
    ax.set_title("3-PUU on a 1e5 N/m wall", fontsize=10)
    fig.tight_layout()
    save_figure(fig, out / "force_press.png", dpi=110)
    plt.close(fig)

    fig, axes = plt.subplots(1, 2, figsize=(13, 4), sharey=True)
    for ax, kind, title in ((axes[0], "slide", "the sensor filtered (10 ms, as shipped)"),
                            (axes[1], "slide_unfiltered", "the sensor unfiltered")):
        for law in LAWS:
            s = sig[(kind, law)]
            ax.plot(s.t, s["force"][:, 0], color=COLORS[law], lw=1.0, label=f"{law}: measured (sensor)")
        ax.axhline(10.0, color="0.3", lw=0.8, label="wanted")
        ax.axvspan(3.0, 7.0, color="0.9", label="sliding 0.1 m")
        ax.set_xlabel("t [s]")
        ax.grid(alpha=0.3)
        ax.set_title(title, fontsize=9)
    axes[0].set_ylabel("normal force [N]")
    axes[0].legend(fontsize=7)
    fig.suptitle("Panda pressing a table at 10 N while it slides 0.1 m (friction 0.3)", fontsize=10)
    fig.tight_layout()
    save_figure(fig, out / "force_slide.png", dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    main()
