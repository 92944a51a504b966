"""Changing the impedance while it runs: a stiffness schedule blended or stepped, and the energy the
controller takes in, passive, made active on purpose, and with the passivity controller.

    python examples/safe_changes.py --out examples_out/safe_changes

The 3-PUU at rest under a standing force W = (3, -2, 5) N. Its stiffness goes from 500 to 5000 N/m
at t = 2 s, blended over 0.5 s (a `schedule` entry) or stepped; and the passivity observer on a
passive run (KDHD, comparison I), on one made active on purpose (KD with no damping and one sample
of actuation delay), and on that one with the passivity controller; the same stiffening through
an energy tank of 0.008 J to give, at rest (it stops where the energy runs out) and under a sine
force on top (the motion's dissipation pays for the rest, later). Writes schedule.png (the effort
on the first slider and the displacement), energy.png (the energy that has flowed into the
controller), tank.png (the stiffness applied and the tank's energy) and safe_changes.md (the
largest effort change a sample, the final displacement against K_new^-1 W, the energy's lowest
value, the stiffness the tank reached against its closed form, and per law under a 5 N sine force
at 1, 4 and 10 Hz the energy into the controller per cycle, observed, beside its prediction from
the sampled law's C(e^(jwT)) and the motion's amplitude).
"""

import dataclasses
from pathlib import Path

import numpy as np

from kdhd_drake.app.cli import script_parser
from kdhd_drake.app.outputs import atomic_write_text, ensure_writable_dir, save_figure
from kdhd_drake.scenario.cases import shipped_scenario
from kdhd_drake.scenario.files import with_changes
from kdhd_drake.scenario.resolve import resolve
from kdhd_drake.scenario.run import simulate
from kdhd_drake.scenario.schema import EnergyTankConfig, GainChange, PassivityConfig

W = [3.0, -2.0, 5.0]


def at_rest(**changes):
    return with_changes(shipped_scenario("case_a"), {"trajectory.kind": "constant", "wrench.force_W": W, "wrench.t_start": 0.0,
                                                     "duration": 4.0, **changes})


def _finish(fig, axes, title, path):
    """Both panels from 1.5 s to 4 s, a grid and a legend; the title; written to ``path``."""
    import matplotlib.pyplot as plt

    for ax in axes:
        ax.set_xlabel("t [s]")
        ax.set_xlim(1.5, 4.0)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    plt.close(fig)


def energy_per_cycle_run(law, f):
    """(observed, predicted) energy into the controller per cycle [J] of the 3-PUU at rest under a 5 N
    sine force along x at f Hz, over its last 2 s (whole cycles of whole samples): the passivity
    observer's, and energy_per_cycle of the sampled law at the amplitude fitted to the samples."""
    from kdhd_drake.core.passivity import energy_per_cycle, sampled_law

    s = at_rest(**{"controller.law": law, "wrench.force_W": [0.0] * 3, "wrench.sine_amplitude_W": [5.0, 0.0, 0.0],
                   "wrench.sine_frequency_hz": f, "duration": 6.0})
    sig = simulate(dataclasses.replace(s, passivity=PassivityConfig()))
    r, w = sig.resolved, 2 * np.pi * f
    N, cycles = round(1 / (f * r.Ts)), int(2 * f)
    k1 = len(sig.t) - 1
    k0 = k1 - cycles * N
    k = np.arange(k0, k1)
    X = 2.0 / len(k) * (np.exp(-1j * w * k * r.Ts) @ -sig["e"][k0:k1])
    g = r.gains
    C = sampled_law(g.K_effective, g.D, g.HD, r.law.filter.frequency_response([w])[0], w, r.Ts)
    return (sig["energy"][k1, 0] - sig["energy"][k0, 0]) / cycles, energy_per_cycle(C, X, w, r.Ts)


def main(argv=None):
    ap = script_parser(__doc__)
    ap.add_argument("--out", default="examples_out/safe_changes", help="output folder")
    args = ap.parse_args(argv)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = ensure_writable_dir(Path(args.out))
    base = at_rest(**{"controller.k_P": [500.0] * 3})
    runs = {T: simulate(dataclasses.replace(base, schedule=[GainChange(t=2.0, transition_s=T, k_P=[5000.0] * 3)])) for T in (0.5, 0.0)}
    r = resolve(dataclasses.replace(base, schedule=[GainChange(t=2.0, transition_s=0.5, k_P=[5000.0] * 3)]))
    expected = np.linalg.solve(r.schedule.changes[-1][2].static_stiffness, W)
    lines = ["| schedule | largest effort change a sample after 2 s [N] | final displacement [mm] | K_new^-1 W [mm] |",
             "|---|---|---|---|"]
    fig, axes = plt.subplots(1, 2, figsize=(12, 4))
    k = int(round(2.0 / r.Ts))
    for T, sig in runs.items():
        label = f"blended over {T:g} s" if T else "stepped"
        jump = float(np.max(np.abs(np.diff(sig["tau"][k - 2:], axis=0))))
        lines.append(f"| {label} | {jump:.3f} | {np.round(-sig['e'][-1] * 1e3, 4).tolist()} | {np.round(expected * 1e3, 4).tolist()} |")
        axes[0].plot(sig.t, sig["tau"][:, 0], label=label)
        axes[1].plot(sig.t, -sig["e"][:, 2] * 1e3, label=label)
    axes[0].set_ylabel("effort on slider 1 [N]")
    axes[1].set_ylabel("displacement along z_W [mm]")
    _finish(fig, axes, "3-PUU under a standing force: stiffness 500 -> 5000 N/m at t = 2 s", out / "schedule.png")

    active = {"controller.law": "KD", "controller.comparison": "", "controller.d_P": [0.0] * 3, "controller.hd_P": [0.0] * 3,
              "controller.actuation_delay_samples": 1}
    cases = {"passive (KDHD, comparison I)": (at_rest(), False), "active (KD, no damping, 1 sample delay)": (at_rest(**active), False),
             "active, with the passivity controller": (at_rest(**active), True)}
    lines += ["", "| run | lowest energy in [J] | at the end [J] |", "|---|---|---|"]
    fig, ax = plt.subplots(figsize=(8, 4))
    for label, (s, pc) in cases.items():
        sig = simulate(dataclasses.replace(s, passivity=PassivityConfig(controller=pc)))
        E = sig["energy"][:, 0]
        lines.append(f"| {label} | {E.min():.4f} | {E[-1]:.4f} |")
        ax.plot(sig.t, E, label=label)
    ax.axhline(0.0, color="k", lw=0.8)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("energy into the controller [J]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title("The passivity observer on the controller's port (3-PUU, standing force)", fontsize=10)
    fig.tight_layout()
    save_figure(fig, out / "energy.png", dpi=110)
    plt.close(fig)
    tank = PassivityConfig(tank=EnergyTankConfig(initial_J=0.01, min_J=0.002, max_J=0.01))
    stiffen = [GainChange(t=2.0, transition_s=0.5, k_P=[5000.0] * 3)]
    sine = {"wrench.sine_amplitude_W": [2.0] * 3, "wrench.sine_frequency_hz": 3.0}
    kd = {"controller.law": "KD", "controller.k_P": [500.0] * 3}  # (the tank counts D's dissipation: KD's all)
    cases = {"no tank": (at_rest(**kd), None), "tank, at rest": (at_rest(**kd), tank),
             "tank, a 2 N sine on top": (at_rest(**kd, **sine), tank)}
    k_c = 1.0 / (1.0 / 500.0 - 2.0 * (0.01 - 0.002) / float(np.dot(W, W)))
    lines += ["", "| stiffening through the tank (KD) | k at the end [N/m] | tank's lowest [J] |", "|---|---|---|"]
    fig, axes = plt.subplots(1, 2, figsize=(12, 4))
    for label, (s, p) in cases.items():
        sig = simulate(dataclasses.replace(s, schedule=stiffen, passivity=p))
        K = sig["gains_applied"][:, 0]
        lowest = f"{sig['tank'][:, 0].min():.4f}" if p is not None else "-"
        lines.append(f"| {label} | {K[-1]:.1f} | {lowest} |")
        axes[0].plot(sig.t, K, label=label)
        if p is not None:
            axes[1].plot(sig.t, sig["tank"][:, 0] * 1e3, label=label)
    lines.append(f"| (at rest, the tank's budget: 1/k = 1/k_0 - 2 (T_0 - T_min)/abs(W)^2) | {k_c:.1f} | |")
    axes[0].axhline(k_c, color="k", lw=0.8, ls=":", label=f"the budget's k = {k_c:.0f} N/m")
    axes[0].set_ylabel("stiffness applied, x [N/m]")
    axes[1].axhline(2.0, color="k", lw=0.8, ls=":", label="min_J")
    axes[1].set_ylabel("energy in the tank [mJ]")
    _finish(fig, axes, "KD, 500 -> 5000 N/m at t = 2 s over 0.5 s, paid from an energy tank (3-PUU, standing force)", out / "tank.png")
    lines += ["", "| law | f [Hz] | energy into the controller a cycle, observed [mJ] | predicted [mJ] | difference |",
              "|---|---|---|---|---|"]
    for law in ("KD", "KDHD", "KDHDc"):
        for f in (1.0, 4.0, 10.0):
            observed, predicted = energy_per_cycle_run(law, f)
            lines.append(f"| {law} | {f:g} | {observed * 1e3:.4f} | {predicted * 1e3:.4f} | {observed / predicted - 1:+.4%} |")
    atomic_write_text(out / "safe_changes.md", "\n".join(lines) + "\n")
    print("\n".join(lines))
    print(f"wrote {out}/")


if __name__ == "__main__":
    main()
