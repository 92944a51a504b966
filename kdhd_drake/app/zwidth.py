"""``kdhd-drake zwidth``: the passive region of each law (its Z-width) in the (K, D) and (K, HD)
planes, for a scenario's order, discretisation and sample time and for given cycles of delay and a
physical damping b of the robot (:mod:`kdhd_drake.core.zwidth`); and the chart of the docs, orders
0.3 to 1.5 at 1 kHz and 200 Hz with 0, 1 and 2 cycles of delay, the paper's Table 2 gains on it."""

from __future__ import annotations

import math

import numpy as np

from ..core.discretizations import make_filter
from ..core.errors import ConfigError
from ..core.impedance import LAWS, ImpedanceGains, law_terms, make_gains
from ..core.zwidth import SampledAxis, frequency_grid, z_width
from ..scenario.files import with_changes
from ..scenario.resolve import resolve
from .outputs import atomic_write_text, ensure_writable_dir, save_figure, write_csv
from .plotting import law_colour


def scenario_axis(r, law: str, axis: int, omega) -> tuple[SampledAxis, float, float, float]:
    """(the law's sampled axis, K, D, HD) of the resolved scenario ``r`` along its task coordinate
    ``axis`` (the diagonal of its W-frame gains there)."""
    g = r.gains
    return (SampledAxis.of_filter(law, r.law.filter, omega), float(g.K[axis, axis]), float(g.D[axis, axis]),
            float(g.HD[axis, axis]) if law_terms(law).half_derivative else 0.0)


def zwidth(out, scenario, b: float, delays=(0, 1, 2), axis: int = 0, K_max: float | None = None, points: int = 120) -> dict:
    """zwidth.png (per delay, the (K, D) region of each law at the scenario's HD, and its (K, HD)
    region at its D, the scenario's gains as a point) and zwidth.csv (law, delay, plane, K, lo, hi);
    returns {(law, delay, plane): rows}."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if not (isinstance(b, (int, float)) and math.isfinite(b) and b > 0):
        raise ConfigError("--b", b, "the robot's physical damping along the axis [N s/m or N m s/rad], > 0")
    r0 = resolve(scenario)
    task = r0.robot.kinematics.task
    if not (isinstance(axis, int) and 0 <= axis < task.num_e):
        raise ConfigError("--axis", axis, f"a task coordinate 0 .. {task.num_e - 1} ({', '.join(task.error_components)})")
    out = ensure_writable_dir(out)
    omega = frequency_grid(r0.Ts)
    K_top = K_max or 2.0 * b / r0.Ts * 1.05  # (beyond it no law is passive: K T/2 < b)
    Ks = np.linspace(0.0, K_top, points)
    fig, axes = plt.subplots(2, len(delays), figsize=(4.2 * len(delays), 7.5), squeeze=False)
    results, rows = {}, []
    per_law = {law: scenario_axis(resolve(with_changes(scenario, {"controller.law": law})), law, axis, omega) for law in LAWS}
    for law, (ax_law, K, D, HD) in per_law.items():
        for j, d in enumerate(delays):
            for i, (free, fixed) in enumerate((("D", dict(HD=HD)), ("HD", dict(D=D)))):
                if free == "HD" and not law_terms(law).half_derivative:
                    continue
                region = z_width(ax_law, Ks, b, d, free=free, **fixed)
                results[(law, d, free)] = region
                rows += [[law, d, free, *row] for row in region.tolist()]
                ok = np.isfinite(region[:, 1])
                a = axes[i, j]
                a.fill_between(region[ok, 0], region[ok, 1], region[ok, 2], color=law_colour(law), alpha=0.25, lw=0)
                a.plot(region[ok, 0], region[ok, 2], color=law_colour(law), lw=1.2, label=f"{law}: passive")
                a.plot(region[ok, 0], region[ok, 1], color=law_colour(law), lw=0.8, ls=":")
                a.plot([K], [D if free == "D" else HD], "o", color=law_colour(law), mfc="none", ms=7)
    name = task.error_components[axis]
    for j, d in enumerate(delays):
        axes[0, j].set_title(f"{d} cycle{'s' if d != 1 else ''} of delay ({d * r0.Ts * 1e3:g} ms)", fontsize=10)
        axes[0, j].set_ylabel(f"D along {name} [N s/m] (HD at the rule's)")
        axes[1, j].set_ylabel(f"HD along {name} [N s^α/m] (D at the rule's)")
        for i in range(2):
            axes[i, j].set_xlabel("K [N/m]")
            axes[i, j].axhline(0.0, color="k", lw=0.5)
            axes[i, j].grid(alpha=0.3)
        axes[0, j].legend(fontsize=7)
    c = r0.scenario.controller
    fig.suptitle(f"{r0.scenario.name}: the passive region of each law (b = {b:g}, α = {c.alpha:g}, "
                 f"{c.discretization.kind}, Ts = {r0.Ts * 1e3:g} ms; circles: the scenario's gains)", fontsize=10)
    fig.tight_layout()
    save_figure(fig, out / "zwidth.png", dpi=100)
    plt.close(fig)
    write_csv(out / "zwidth.csv", ["law", "delay_cycles", "free_gain", "K", "lo", "hi"], rows)
    lines = ["| law | delay [cycles] | the scenario's gains passive? | largest K passive at its D and HD [N/m] |", "|---|---|---|---|"]
    for law, (ax_law, K, D, HD) in per_law.items():
        for d in delays:
            (_, lo, hi), = z_width(ax_law, [K], b, d, HD=HD)
            passive = bool(np.isfinite(lo) and lo <= D <= hi)
            fine = z_width(ax_law, np.linspace(0.0, K_top, 400), b, d, HD=HD)
            ok = [k for k, lo_k, hi_k in fine if np.isfinite(lo_k) and lo_k <= D <= hi_k]
            lines.append(f"| {law} | {d} | {'yes' if passive else 'no'} | {f'{max(ok):.4g}' if ok else 'none'} |")
    atomic_write_text(out / "zwidth.md", "\n".join(lines) + "\n")
    return results


def table2_point(law: str, alpha: float, Ts: float, k: float = 1000.0, m: float = 5.0) -> tuple[float, float, float]:
    """(K, D, HD) of the paper's Table 2 (comparison I, k = 1000 N/m, m = 5 kg) at the order alpha."""
    g = make_gains(law, [k], np.eye(1), mass=m, comparison="I", alpha=alpha, n=10, Ts=Ts)
    return float(g.K[0, 0]), float(g.D[0, 0]), float(g.HD[0, 0])


def rule_half_damping(law: str, K: float, alpha: float, m: float = 5.0) -> float:
    """HD = psi K^(1 - alpha/2) m^(alpha/2) (eq. 22 at any order, psi of comparison I); 0 for KD."""
    from ..core.impedance import half_damping_from_psi, table2_ratios

    return float(half_damping_from_psi(K, m, table2_ratios(law, "I")[1], alpha)) if law_terms(law).half_derivative else 0.0


def zwidth_chart(path, b: float, Ts: float, orders=(0.3, 0.5, 0.7, 1.0, 1.5), delays=(0, 1, 2), kind: str = "gl",
                 n: int = 10, points: int = 120):
    """The docs' chart at one sample time: a row per delay, a column per order, each the (K, D)
    region of KD, KDHD and KDHDc (HD by the rule at each K: psi of comparison I, m = 5 kg) with the
    paper's Table 2 gains (k = 1000 N/m, comparison I) as points; returns the rows drawn."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    omega = frequency_grid(Ts)
    K_top = 2.0 * b / Ts * 1.05
    Ks = np.linspace(0.0, K_top, points)
    fig, axes = plt.subplots(len(delays), len(orders), figsize=(3.3 * len(orders), 2.9 * len(delays)), squeeze=False,
                             sharex=True)
    rows = []
    for j, alpha in enumerate(orders):
        f = make_filter(kind, alpha, Ts, 1, n=n)
        for law in LAWS:
            axis = SampledAxis.of_filter(law, f, omega)
            K0, D0, _ = table2_point(law, alpha, Ts)
            for i, d in enumerate(delays):  # (HD by the rule at each K, D free)
                region = np.array([z_width(axis, [K], b, d, HD=rule_half_damping(law, K, alpha))[0] for K in Ks])
                rows += [[Ts, alpha, law, d, *row] for row in region.tolist()]
                ok = np.isfinite(region[:, 1])
                a = axes[i, j]
                a.fill_between(region[ok, 0], np.maximum(region[ok, 1], 0.0), region[ok, 2], color=law_colour(law), alpha=0.2, lw=0)
                a.plot(region[ok, 0], region[ok, 2], color=law_colour(law), lw=1.1, label=law if (i, j) == (0, 0) else None)
                a.plot([K0], [D0], "o", color=law_colour(law), mfc="none", ms=6)
                a.set_ylim(0.0, 1.3 * b)
                a.grid(alpha=0.3)
                if i == 0:
                    a.set_title(f"α = {alpha:g}", fontsize=9)
                if j == 0:
                    a.set_ylabel(f"{d} cycle{'s' if d != 1 else ''} late: D [N s/m]", fontsize=8)
                if i == len(delays) - 1:
                    a.set_xlabel("K [N/m]", fontsize=8)
    axes[0, 0].legend(fontsize=7, loc="upper right")
    fig.suptitle(f"Passive (K, D) of each law at Ts = {Ts * 1e3:g} ms, b = {b:g} N s/m ({kind}, n = {n}; HD by the "
                 "rule at each K; circles: Table 2, comparison I, k = 1000 N/m)", fontsize=9)
    fig.tight_layout()
    save_figure(fig, path, dpi=90)
    plt.close(fig)
    return rows


def simulated_energy(law: str, K: float, D: float, HD: float, alpha: float, Ts: float, delay: int, b: float,
                     omega: float, m: float = 5.0, force_N: float = 1.0, cycles: int = 300, kind: str = "gl",
                     n: int = 10) -> float:
    """The energy [J] the environment's force has put into the law and the robot's damping by the
    end of a Drake simulation from rest: a mass ``m`` with physical damping ``b`` (a continuous
    plant), the sampled law on its position (:class:`~kdhd_drake.systems.sampled_axis.SampledAxisLaw`,
    ``delay`` samples late), pushed by a sine force at ``omega`` for ``cycles`` periods. It is the
    passivity observer's sum over the samples, -sum_k f_k (x_(k+1) - x_k) (the law's force held over
    each), plus b's dissipation, the integral of b v^2 (from the plant's state logged 50 times a
    sample): >= 0 for a passive pair, and negative, growing, for an active one excited where it is."""
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import Adder, LinearSystem, LogVectorOutput, MatrixGain, Sine

    from ..systems.sampled_axis import SampledAxisLaw

    f = make_filter(kind, alpha, Ts, 1, n=n)
    gains = ImpedanceGains(law, np.array([[K]]), np.array([[D]]), np.array([[HD]]), alpha, n, Ts, dc_gain=f.dc_gain())
    builder = DiagramBuilder()
    plant = builder.AddSystem(LinearSystem(np.array([[0.0, 1.0], [0.0, -b / m]]), np.array([[0.0], [1.0 / m]]), np.eye(2),
                                           np.zeros((2, 1))))
    ctrl = builder.AddSystem(SampledAxisLaw(gains, f, delay))
    push = builder.AddSystem(Sine(np.array([force_N]), np.array([omega]), np.array([math.pi / 2])))  # (a cosine: no drift from rest)
    add = builder.AddSystem(Adder(2, 1))
    pos = builder.AddSystem(MatrixGain(np.array([[1.0, 0.0]])))
    builder.Connect(plant.get_output_port(), pos.get_input_port())
    builder.Connect(pos.get_output_port(), ctrl.GetInputPort("x"))
    builder.Connect(ctrl.GetOutputPort("f"), add.get_input_port(0))
    builder.Connect(push.get_output_port(0), add.get_input_port(1))
    builder.Connect(add.get_output_port(), plant.get_input_port())
    fine = LogVectorOutput(plant.get_output_port(), builder, Ts / 50)
    forces = LogVectorOutput(ctrl.GetOutputPort("f"), builder, Ts / 50)
    diagram = builder.Build()
    sim = Simulator(diagram)
    sim.get_mutable_integrator().set_target_accuracy(1e-9)
    ctx = sim.get_mutable_context()
    n_samples = int(cycles * 2 * math.pi / omega / Ts)
    sim.AdvanceTo(n_samples * Ts + 1e-12)
    t, xv = fine.FindLog(ctx).sample_times(), fine.FindLog(ctx).data()
    f_fine = forces.FindLog(ctx).data()[0]
    x, v = xv[0], xv[1]
    k = np.arange(n_samples + 1) * 50  # (the fine log's rows at t_k: 50 a sample, from t = 0)
    assert np.allclose(t[k], np.arange(n_samples + 1) * Ts)
    f_k = f_fine[k[:-1] + 1]  # the force held over [t_k, t_(k+1)): its value just after t_k
    work_law = -float(np.sum(f_k * np.diff(x[k])))  # the passivity observer's sum on the law's port
    damper = float(np.trapezoid(b * v**2, t))
    return work_law + damper
