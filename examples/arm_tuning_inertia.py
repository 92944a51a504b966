"""The Panda's tuning masses guessed or taken from its task-space inertia (controller.auto_mass),
with the damping designed axis by axis or mode by mode (controller.damping_design): the linear
analysis's slowest mode beside the simulated step response.

    python examples/arm_tuning_inertia.py --out examples_out/arm_inertia

The shipped arm_pose_step (the Panda at rest in its ready pose, a step wrench from t = 0.5 s) as
it was when this study was made (scenario.cases.arm_at_5_ms: Ts = 5 ms, n = 10, the links' inertia alone, no rate
limit: the shipped arm scenarios now run at a Franka's 1 kHz with its motors' inertia and
auto_mass) with softer rotational stiffnesses, k_R = (35, 35, 20) N m/rad, KD / KDHD / KDHDc with
comparison I: with guessed inertias (0.15, 0.15, 0.01 kg m^2 and 4 kg), with ``auto_mass: true``
(the diagonal of Lambda = (J M^-1 J^T)^-1 at the start pose), and with ``auto_mass`` and
``damping_design: modal`` (D and HD from the whole Lambda, each mode damped by the rule). Writes
arm_tuning_inertia.png (the rotation about y_W after the step, each tuning, with the predicted
slowest mode in each label) and arm_tuning_inertia.md (the masses, and per law and tuning the
predicted slowest mode, the damping ratio fitted to a step along it in simulation, the rule's for
that mode, and the largest |z|).
"""


import numpy as np

from kdhd_drake.app.cli import script_parser
from kdhd_drake.app.frequency import linear_loop, measure_slowest_mode, rule_mode
from kdhd_drake.app.outputs import atomic_write_text, ensure_writable_dir, save_figure
from kdhd_drake.scenario.cases import arm_at_5_ms
from kdhd_drake.scenario.resolve import resolve
from kdhd_drake.scenario.run import simulate

LAWS = ("KD", "KDHD", "KDHDc")
SOFT = {"controller.k_R": [35.0, 35.0, 20.0], "duration": 6.0}



def rule_zeta(r, L):
    """The damping ratio the rule gives the slowest mode of L x'' + K x = 0 (of stiffness lam, the
    smallest of K phi = lam L phi), under the same sampled law."""
    import scipy.linalg

    return rule_mode(r, float(np.min(scipy.linalg.eigh(r.gains.K, L, eigvals_only=True))))[1]


def main(argv=None):
    p = script_parser(__doc__)
    p.add_argument("--out", required=True, help="output folder")
    args = p.parse_args(argv)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = ensure_writable_dir(args.out)
    fig, axes = plt.subplots(1, len(LAWS), figsize=(13, 3.8), sharey=False)
    md = ["| law | tuning | inertia_R [kg m²] | mass_P [kg] | slowest mode (linear) | ζ fitted to a step along it | "
          "the rule's ζ for it | largest abs(z) |", "|---|---|---|---|---|---|---|---|"]
    tunings = {"guessed": ({"controller.auto_mass": False}, "--"), "auto": ({"controller.auto_mass": True}, ":"),
               "auto, modal": ({"controller.auto_mass": True, "controller.damping_design": "modal"}, "-")}
    for ax, law in zip(axes, LAWS):
        lims = []
        for name, (tuning, style) in tunings.items():
            s = arm_at_5_ms("arm_pose_step", {**SOFT, "controller.law": law, **tuning})
            r = resolve(s)
            loop, L = linear_loop(r)
            wn, zeta, _ = loop.slowest_mode(oscillating=True, min_hz=0.0)
            mode = f"{wn / (2 * np.pi):.2f} Hz, ζ {zeta:.2f}"
            fit = measure_slowest_mode(s)["zeta_fit"] if max(abs(loop.eigenvalues())) < 1 else None
            c = r.scenario.controller
            sig = simulate(r.scenario)
            keep = sig.t >= 0.4
            y = -sig["e"][keep, 1] * 1e3
            ax.plot(sig.t[keep], y, style, label=f"{name}: {mode} (predicted)"
                    + (", unstable: off the scale" if fit is None else ""))
            if fit is not None:
                lims.append((y.min(), y.max()))
            md.append(f"| {law} | {name} | {np.round(c.inertia_R, 4).tolist()} | "
                      f"{np.round(c.mass_P or [c.mass] * 3, 3).tolist()} | {mode} | "
                      f"{'unstable' if fit is None else f'{fit:.2f}'} | {rule_zeta(r, L):.2f} | {max(abs(loop.eigenvalues())):.4f} |")
            print(md[-1], flush=True)
        lo, hi = min(v[0] for v in lims), max(v[1] for v in lims)
        ax.set_ylim(lo - 0.15 * (hi - lo), hi + 0.15 * (hi - lo))
        ax.set_title(law, fontsize=10)
        ax.set_xlabel("t [s]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    axes[0].set_ylabel("rotation about y_W from the reference [mrad]")
    fig.suptitle("Panda, step wrench at 0.5 s, k_R = (35, 35, 20) N m/rad: guessed inertias (dashed), auto_mass (dotted), "
                 "auto_mass with the modal design (solid)",
                 fontsize=10)
    fig.tight_layout()
    save_figure(fig, out / "arm_tuning_inertia.png", dpi=110)
    plt.close(fig)
    atomic_write_text(out / "arm_tuning_inertia.md", "\n".join(md) + "\n")
    print(f"wrote {out}/arm_tuning_inertia.png, arm_tuning_inertia.md")


if __name__ == "__main__":
    main()
