"""The figures of docs/franka.md (needs `make franka-sim`):

    .venv/bin/python examples/franka_figures.py [--out docs]

1. franka_sim_vs_drake.png: scenarios/franka_pose.yaml for 6 s through libfranka on franka-sim
   (`kdhd-drake franka`) against the same scenario in our Drake plant (the FCI's arithmetic:
   gravity cancelled, limitRate): the orientation and position errors;
2. franka_delay.png: the largest orientation error of arm_pose_step as it was (Ts = 5 ms, the
   links' inertia alone: scenario.cases.arm_at_5_ms), as shipped (Ts = 1 ms, the motors' inertia,
   auto_mass, the FCI's rate) and of franka_pose (Ts = 1 ms) against the delay between a sample and
   its effort, simulated (gravity left to the robot), with the delay margin of the linear analysis
   marked.
"""

import argparse
import sys
import tempfile
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def comparison(out: Path, seconds: float = 6.0):
    import matplotlib.pyplot as plt

    from kdhd_drake.app.franka import run_franka
    from kdhd_drake.app.franka_sim import FrankaSim
    from kdhd_drake.scenario.files import load_scenario, with_changes
    from kdhd_drake.scenario.run import simulate

    s = with_changes(load_scenario(ROOT / "scenarios" / "franka_pose.yaml"), {"duration": seconds})
    with FrankaSim(s, ROOT / ".venv-franka-sim"), tempfile.TemporaryDirectory() as tmp:
        log = run_franka(s, tmp, progress=False)
        fci = np.genfromtxt(Path(tmp) / "signals.csv", delimiter=",", names=True)
    ours = simulate(with_changes(s, {"gravity": False, "actuators.slew_rate_limit": [999.999]}))
    header, table = ours.columns()
    t = fci["t_s"]
    fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    names = [c for c in fci.dtype.names if c.startswith("e_")]
    for ax, part, unit in ((axes[0], names[:3], "mrad"), (axes[1], names[3:], "mm")):
        for i, c in enumerate(part):
            color = f"C{i}"
            ax.plot(t, fci[c] * 1e3, color=color, lw=1.6, label=f"{c} franka-sim (libfranka)")
            ax.plot(t, table[:len(t), header.index(c)] * 1e3, "--", color="k", lw=0.8)
        ax.set_ylabel(f"error [{unit}]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, ncol=3)
    axes[1].set_xlabel("t [s] (dashed: kdhd-drake's Drake plant, the same scenario)")
    rate = log["control_command_success_rate"]
    fig.suptitle(f"franka_pose through libfranka on franka-sim: {log['cycles']} cycles, success rate {rate['mean']:.4f} "
                 f"(least {rate['min']:.2f}), {len(log['reflexes'])} reflexes", fontsize=9)
    fig.tight_layout()
    fig.savefig(out / "franka_sim_vs_drake.png", dpi=110)
    plt.close(fig)
    return log


def delays(out: Path):
    import matplotlib.pyplot as plt

    from kdhd_drake.app.frequency import linear_loop, scenario_delay_margin
    from kdhd_drake.core.errors import SimulationHealthError
    from kdhd_drake.scenario.cases import arm_at_5_ms
    from kdhd_drake.scenario.files import load_scenario, with_changes
    from kdhd_drake.scenario.resolve import resolve
    from kdhd_drake.scenario.run import simulate

    fig, ax = plt.subplots(figsize=(8, 4))
    rows = []
    runs = (("arm_pose_step as it was", arm_at_5_ms("arm_pose_step")),
            ("arm_pose_step", load_scenario(ROOT / "scenarios" / "arm_pose_step.yaml")),
            ("franka_pose", load_scenario(ROOT / "scenarios" / "franka_pose.yaml")))
    for i, (name, loaded) in enumerate(runs):
        s = with_changes(loaded, {"duration": 3.0})
        Ts = s.controller.Ts
        r = resolve(s)
        margin = scenario_delay_margin(r, linear_loop(s)[1])
        ms, peaks = [], []
        # the delays: whole samples (and for Ts = 5 ms each plant step of 1 ms between), up to 20 ms
        taus = ([m * Ts for m in (0, 1, 2, 3, 4, 5, 8, 10, 12, 14, 15, 16, 18, 20)] if Ts <= 1e-3 else
                [m * Ts + d for m in range(3) for d in (0.0, 0.001, 0.002, 0.003, 0.004)])
        for tau in taus:
            m = int(tau / Ts + 1e-9)  # whole samples (actuation_delay_samples), the rest a computation delay
            d = round(tau - m * Ts, 9)
            try:
                e = np.asarray(simulate(with_changes(s, {"controller.actuation_delay_samples": m,
                                                         "controller.computation_delay": d}))["e"])
                peak = np.max(np.abs(e[:, :3])) * 1e3
            except SimulationHealthError:  # (the orientation error past the health check's 2.8 rad: diverged)
                peak = 2800.0
            ms.append(tau * 1e3)
            peaks.append(peak)
        order = np.argsort(ms)
        ax.semilogy(np.array(ms)[order], np.array(peaks)[order], "o-", color=f"C{i}", label=f"{name} (Ts = {Ts * 1e3:g} ms)")
        ax.axvline(margin * 1e3, color=f"C{i}", ls=":", lw=1.2)
        rows.append((name, Ts, margin))
    ax.set_xlabel("delay between a sample and its effort [ms] (dotted: the delay margin of the linear analysis)")
    ax.axhline(2800.0, color="0.5", lw=0.8)
    ax.text(0.2, 2000.0, "diverged (stopped by the health check at 2.8 rad)", fontsize=7, color="0.4")
    ax.set_ylabel("largest orientation error [mrad]")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "franka_delay.png", dpi=110)
    plt.close(fig)
    return rows


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", default=str(ROOT / "docs"))
    parser.add_argument("--delays-only", action="store_true", help="franka_delay.png alone (no franka-sim)")
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore")
    import matplotlib

    matplotlib.use("Agg")
    out = Path(args.out)
    for name, Ts, margin in delays(out):
        print(f"{name}: Ts {Ts * 1e3:g} ms, delay margin {margin * 1e3:.3g} ms")
    if args.delays_only:
        return 0
    log = comparison(out)
    print(f"franka-sim: {log['cycles']} cycles, success {log['control_command_success_rate']}, reflexes {log['reflexes']}")
    print(f"wrote {out / 'franka_sim_vs_drake.png'} and {out / 'franka_delay.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
