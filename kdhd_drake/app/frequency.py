"""``kdhd-drake bode`` and ``kdhd-drake impedance``: the discretisations of s^alpha in frequency, and
what the controlled robot renders, predicted by the linearised sampled loop and measured in the
full Drake simulation with sinusoidal forces."""

from __future__ import annotations

import math

import numpy as np

from ..core.discretizations import make_filter
from ..core.errors import ConfigError
from ..core.impedance import LAWS
from ..core.linear_analysis import closed_loop, controller_state_space, delay_margin, fit_sinusoid, ideal_impedance, mode_table
from ..scenario.files import with_changes
from ..scenario.resolve import resolve
from .outputs import atomic_write_text, ensure_writable_dir, save_figure, write_csv

BODE_KINDS = {"gl, n = 10": dict(kind="gl", n=10), "gl, n = 1000 (gl_long)": dict(kind="gl_long", n=1000),
              "oustaloup, [0.1, 300] rad/s, N = 4": dict(kind="oustaloup", band_rad_s=(0.1, 300.0), order=4),
              "cfe_tustin, order 3": dict(kind="cfe_tustin", order=3),
              "cfe_al_alaoui, order 3": dict(kind="cfe_al_alaoui", order=3)}


def bode(out, alpha: float = 0.5, Ts: float = 0.005, points: int = 200) -> dict:
    """bode.png and bode.csv: each discretisation against (j w)^alpha from 0.01 rad/s to Nyquist,
    magnitude and phase, and their errors. Returns {label: (omega, H)}."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = ensure_writable_dir(out)
    w = np.logspace(-2, math.log10(math.pi / Ts), points)
    ideal = (1j * w) ** alpha
    res = {}
    fig, axes = plt.subplots(2, 2, figsize=(12, 7), sharex=True)
    axes[0, 0].loglog(w, np.abs(ideal), "k--", lw=1.5, label=f"(jω)^{alpha:g}")
    axes[1, 0].semilogx(w, np.degrees(np.angle(ideal)), "k--", lw=1.5)
    rows = []
    for label, kw in BODE_KINDS.items():
        kw = dict(kw)
        f = make_filter(kw.pop("kind"), alpha, Ts, 1, **kw)
        H = f.frequency_response(w)
        res[label] = (w, H)
        axes[0, 0].loglog(w, np.abs(H), lw=1, label=label)
        axes[1, 0].semilogx(w, np.degrees(np.angle(H)), lw=1)
        axes[0, 1].semilogx(w, 20 * np.log10(np.abs(H) / np.abs(ideal)), lw=1)
        axes[1, 1].semilogx(w, np.degrees(np.angle(H) - np.angle(ideal)), lw=1)
        rows += [[label, wi, abs(h), math.degrees(np.angle(h)), 20 * math.log10(abs(h) / abs(i)),
                  math.degrees(np.angle(h) - np.angle(i))] for wi, h, i in zip(w, H, ideal)]
    axes[0, 0].set_ylabel("|H|")
    axes[1, 0].set_ylabel("phase [deg]")
    axes[0, 1].set_ylabel("magnitude error [dB]")
    axes[1, 1].set_ylabel("phase error [deg]")
    for ax in axes[1]:
        ax.set_xlabel("ω [rad/s] (to Nyquist, π/Ts)")
    for ax in axes.flat:
        ax.grid(alpha=0.3, which="both")
    axes[0, 0].legend(fontsize=7)
    axes[0, 1].set_ylim(-6, 12)
    axes[1, 1].set_ylim(-50, 20)
    fig.suptitle(f"Discretisations of s^{alpha:g} at Ts = {Ts * 1e3:g} ms", fontsize=10)
    fig.tight_layout()
    save_figure(fig, out / "bode.png", dpi=110)
    plt.close(fig)
    write_csv(out / "bode.csv", ["discretization", "omega_rad_s", "magnitude", "phase_deg", "magnitude_error_dB",
                                 "phase_error_deg"], rows)
    return res


def linear_loop(scenario, M_x=None):
    """(ClosedLoop, M_x) of a scenario linearised at its start pose, or None for a robot that gives
    no inertia (:meth:`~kdhd_drake.robots.base.Robot.inertia_at`). ``M_x``: the inertia there, if
    already known (a run's :attr:`~kdhd_drake.scenario.run.Signals.start_inertia`)."""
    r = resolve(scenario)
    if M_x is None:
        M_x = r.robot.inertia_at(r.reference.value(0.0).ravel(), plant_config=r.scenario.plant_config)
    if M_x is None:
        return None
    return sampled_loop(r, M_x, r.gains), M_x


def scenario_delay(r) -> float:
    """The resolved scenario ``r``'s delay [s] between a sample and its effort: the controller's
    ``actuation_delay_samples`` Ts + ``computation_delay``."""
    c = r.scenario.controller
    return c.actuation_delay_samples * r.Ts + c.computation_delay


def analysis_plant_step(r) -> float:
    """The plant step of ``r``'s linear analysis: its own where the robot's analysis steps it, else 0 (continuous)."""
    return r.plant_step if r.robot.stepped_plant_in_analysis else 0.0


def sampled_loop(r, M_x, gains, delay: float | None = None):
    """The resolved scenario ``r``'s sampled loop of inertia ``M_x`` under ``gains`` (its own, or a
    scheduled set), its plant stepped as the robot's analysis says, with the scenario's own delay
    (:func:`scenario_delay`) or ``delay`` [s]."""
    controller = controller_state_space(gains, r.law.filter, r.robot.kinematics.task.num_e)
    return closed_loop(M_x, controller, r.Ts, analysis_plant_step(r), scenario_delay(r) if delay is None else delay)


def format_margin_ms(margin_s: float) -> str:
    """A delay margin for a table: ms, or "> 50 Ts" for one found at no delay searched."""
    return "none found up to 50 Ts" if math.isinf(margin_s) else f"{margin_s * 1e3:.3g}"


def scenario_delay_margin(r, M_x, gains=None) -> float:
    """The largest delay [s] the resolved scenario ``r``'s sampled loop at inertia ``M_x`` stays
    stable under (:func:`~kdhd_drake.core.linear_analysis.delay_margin`; ``inf``: up to 50 Ts)."""
    controller = controller_state_space(r.gains if gains is None else gains, r.law.filter, r.robot.kinematics.task.num_e)
    return delay_margin(M_x, controller, r.Ts, analysis_plant_step(r))


def unstable_modes(r, M_x=None) -> list[str]:
    """The sampled loop of the resolved scenario ``r`` linearised at its start pose, for the start
    gains and for every gain set its schedule reaches: one line for each set with a mode outside the
    unit circle (|z| >= 1), naming the set, the mode (|z|, frequency, growth rate) and the coordinate
    it moves most; [] when every set is stable there, or for a robot that gives no inertia."""
    if M_x is None:
        M_x = r.robot.inertia_at(r.reference.value(0.0).ravel(), plant_config=r.scenario.plant_config)
    if M_x is None:
        return []
    task = r.robot.kinematics.task
    sets = [("the start gains", r.gains)]
    if r.schedule is not None:
        sets += [(f"schedule[{i}] (from t = {t:g} s)", g) for i, (t, _, g) in enumerate(r.schedule.changes)]
    out = []
    for name, gains in sets:
        loop = sampled_loop(r, M_x, gains)
        z, V = np.linalg.eig(loop.A)
        worst = int(np.argmax(np.abs(z)))
        if abs(z[worst]) < 1.0:
            continue
        s = np.log(z[worst]) / r.Ts
        axis = task.error_components[int(np.argmax(np.abs(V[:loop.dim, worst])))]
        out.append(f"{name}: unstable at the start pose (the sampled loop linearised: a mode of |z| = {abs(z[worst]):.4g} "
                   f"> 1, {abs(s.imag) / (2 * math.pi):.3g} Hz, growing {s.real:.3g} 1/s, mostly along {axis}); "
                   "the run will not settle: lower the stiffness or raise the sample rate (kdhd-drake impedance lists every mode)")
    return out


def rule_mode(r, lam: float):
    """(natural frequency [rad/s], damping ratio) the tuning rule gives one axis of unit mass and
    stiffness ``lam`` under the resolved scenario ``r``'s sampled law and filter (Table 2's zeta and
    psi of its comparison, d = 2 zeta sqrt(lam), hd = psi lam^(1 - alpha/2)): the design's for a
    mode of that stiffness."""
    import dataclasses

    from ..core.impedance import damping_from_zeta, half_damping_from_psi, table2_ratios

    c = r.scenario.controller
    zeta, psi = table2_ratios(c.law, c.comparison)
    one = dataclasses.replace(r.gains, K=np.array([[lam]]), D=np.array([[damping_from_zeta(lam, 1.0, zeta)]]),
                              HD=np.array([[half_damping_from_psi(lam, 1.0, psi, c.alpha)]]))
    loop = closed_loop(np.array([[1.0]]), controller_state_space(one, r.law.filter, 1), r.Ts, r.plant_step)
    return loop.slowest_mode(oscillating=True, min_hz=0.0)[:2]


def measure_slowest_mode(scenario, displacement: float = 0.02, t_step: float = 0.5) -> dict:
    """The loop's slowest mode predicted, and measured in the full Drake simulation: a step wrench
    at ``t_step`` along the mode's shape (F = M_x u, u its position part, scaled to ``displacement``
    at most: linear), a damped cosine c + e^(-sigma t)(a cos wd t + b sin wd t) fitted to the
    displacement along u. Returns {wn, zeta} predicted and {wn_fit, zeta_fit} measured [rad/s]."""
    from scipy.optimize import curve_fit

    from ..scenario.run import simulate

    r = resolve(scenario)
    loop, M_x = linear_loop(r.scenario)
    wn, zeta, v = loop.slowest_mode(oscillating=True, min_hz=0.0)
    u = np.real(v) / np.linalg.norm(np.real(v))
    F = M_x @ u
    F *= displacement / np.max(np.abs(np.linalg.solve(r.gains.K_effective, F)))
    task = r.robot.kinematics.task
    force, torque = (F[3:], F[:3]) if task.full_pose else (F[:3], np.zeros(3))
    sig = simulate(with_changes(r.scenario, {"wrench.torque_W": list(map(float, torque)), "wrench.force_W": list(map(float, force)),
                                             "wrench.t_start": t_step}))
    keep = sig.t >= t_step + 2 * r.Ts
    t, y = sig.t[keep] - sig.t[keep][0], -sig["e"][keep] @ u

    def damped(t, c, a, b, sigma, wd):
        return c + np.exp(-sigma * t) * (a * np.cos(wd * t) + b * np.sin(wd * t))

    p0 = [y[-1], y[0] - y[-1], 0.0, zeta * wn, wn * math.sqrt(1 - zeta**2)]
    (_, _, _, sigma, wd), _ = curve_fit(damped, t, y, p0=p0, maxfev=20000)
    return {"wn": wn, "zeta": zeta, "wn_fit": math.hypot(sigma, wd), "zeta_fit": sigma / math.hypot(sigma, wd)}


def phases_deg(measured: complex, predicted: complex) -> tuple[float, float, float]:
    """(measured phase, predicted phase, their difference) [deg], the measured one taken within
    180 degrees of the predicted (the same angle, unwrapped: -179 beside 178 reads as 181), so that
    the two columns compare directly."""
    p = math.degrees(np.angle(predicted))
    d = (math.degrees(np.angle(measured)) - p + 180.0) % 360.0 - 180.0
    return p + d, p, d


def measure_impedance(scenario, frequency_hz: float, amplitude_N: float = 2.0, axis: int = 0, periods: int = 8,
                      settle_s: float = 2.0) -> complex:
    """Z = F/x along the task coordinate ``axis`` (a translation) at ``frequency_hz``, measured in
    the full Drake simulation: a force amplitude sin(2 pi f t) along it, the amplitudes and phases
    of F and of the logged displacement x - x_d = -e fitted over the last ``periods`` periods."""
    from ..scenario.run import simulate

    r = resolve(scenario)
    spatial = r.robot.kinematics.task.selection[axis]
    if spatial < 3:
        raise ConfigError("--axis", axis, "a translational coordinate (sinusoidal torques are not offered yet)")
    A = [0.0, 0.0, 0.0]
    A[spatial - 3] = amplitude_N
    T = settle_s + periods / frequency_hz
    s = with_changes(scenario, {"trajectory.kind": "constant", "wrench.force_W": [0.0, 0.0, 0.0],
                                "wrench.torque_W": [0.0, 0.0, 0.0], "wrench.sine_amplitude_W": A,
                                "wrench.sine_frequency_hz": frequency_hz, "wrench.chirp_to_hz": 0.0, "duration": T})
    sig = simulate(s)
    keep = sig.t >= settle_s
    w = 2 * math.pi * frequency_hz
    return fit_sinusoid(sig.t[keep], sig["F"][keep, axis], w) / fit_sinusoid(sig.t[keep], -sig["e"][keep, axis], w)


def first_translation(task) -> int:
    """The index of the first translational task coordinate (x_W): 3 for a full pose, else 0."""
    return next(i for i, s in enumerate(task.selection) if s >= 3)


def impedance(out, scenario, frequencies_hz=(0.5, 1.0, 2.0, 5.0, 10.0), measure: bool = True, amplitude_N: float = 2.0,
              laws=None, axis: int | None = None) -> dict:
    """modes.csv/.md (eigenvalues, stability, damping of each mode), impedance.png and
    impedance.csv (the rendered impedance along the task coordinate ``axis``, by default x_W, with
    and without the inertia M s^2, against the ideal K + D s + HD s^alpha), impedance_measured.csv
    (the measured points). Any robot that gives its task-space inertia (every shipped one)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .backends import Progress
    from .plotting import law_colour  # (each law's colour, as in every figure)

    laws = tuple(LAWS) if laws is None else tuple(laws)  # (every declared law)
    out = ensure_writable_dir(out)
    r0 = resolve(scenario)
    Ts, task = r0.Ts, r0.robot.kinematics.task
    a = first_translation(task) if axis is None else axis
    if not (isinstance(a, int) and 0 <= a < task.num_e):
        raise ConfigError("--axis", axis, f"a task coordinate 0 .. {task.num_e - 1} ({', '.join(task.error_components)})")
    name = task.error_components[a]
    bar = Progress(len(laws) * len(frequencies_hz) if measure else 0)
    # To 0.8 Nyquist: at Nyquist the held double integrator has a transmission zero (Z infinite).
    w = np.logspace(-1, math.log10(0.8 * math.pi / Ts), 300)
    fig, axes = plt.subplots(2, 1, figsize=(8, 7), sharex=True)
    results, mode_rows, z_rows, curve_rows, margins = {}, [], [], [], {}
    md = ["| law | stable | largest abs(z) | delay margin [ms] | mode: frequency [Hz], damping ratio |", "|---|---|---|---|---|"]
    for law in laws:
        r = resolve(with_changes(scenario, {"controller.law": law}))
        linear = linear_loop(r)
        if linear is None:
            raise ConfigError("robot", r.scenario.robot, "a robot that gives its task-space inertia (inertia_at)")
        loop, M_x = linear
        g = r.gains
        Z = loop.rendered_impedance(w)[:, a]
        # The controller's part: Z - M_aa (j w)^2, against K + D s + HD s^alpha.
        ctrl = Z + M_x[a, a] * w**2
        ideal = ideal_impedance(g.K[a, a], g.D[a, a], g.HD[a, a] if g.terms.half_derivative else 0.0, g.alpha, w)
        axes[0].loglog(w, np.abs(ctrl), color=law_colour(law), label=f"{law}: rendered (linear), Z - M s²")
        axes[0].loglog(w, np.abs(ideal), "--", color=law_colour(law), lw=1, label=f"{law}: ideal K + D s + HD s^α")
        axes[1].semilogx(w, np.degrees(np.angle(ctrl)), color=law_colour(law))
        axes[1].semilogx(w, np.degrees(np.angle(ideal)), "--", color=law_colour(law), lw=1)
        curve_rows += [[law, wi, abs(zi), math.degrees(np.angle(zi)), abs(ci), math.degrees(np.angle(ci)), abs(ii),
                        math.degrees(np.angle(ii))] for wi, zi, ci, ii in zip(w, Z, ctrl, ideal)]
        modes = mode_table(loop)
        for abs_z, f_hz, zeta in modes:
            mode_rows.append([law, loop.stable, abs_z, f_hz, zeta])
        shown = [f"{f:.2f} Hz, ζ {z:.2f}" for _, f, z in modes if f > 0.01]
        cut = len(shown) > 8  # (whole entries only: the slowest eight, and where the rest are)
        margin = scenario_delay_margin(r, M_x)
        margins[law] = margin
        md.append(f"| {law} | {'yes' if loop.stable else 'no'} | {max(abs(loop.eigenvalues())):.4f} | {format_margin_ms(margin)} | "
                  + "; ".join(shown[:8]) + (f"; and {len(shown) - 8} more in modes.csv" if cut else "") + " |")
        measured = {}
        if measure:
            for f in frequencies_hz:
                zm = measure_impedance(r.scenario, f, amplitude_N, a)
                zp = loop.rendered_impedance([2 * math.pi * f])[0, a]
                measured[f] = (zm, zp)
                z_rows.append([law, f, abs(zm), *phases_deg(zm, zp), abs(zp)])
                bar.tick(f"{law} at {f:g} Hz: measured |Z| {abs(zm):.4g} N/m, linear {abs(zp):.4g} N/m")
                cm = zm + M_x[a, a] * (2 * math.pi * f) ** 2
                axes[0].loglog([2 * math.pi * f], [abs(cm)], "o", color=law_colour(law), ms=6, mfc="none")
                axes[1].semilogx([2 * math.pi * f], [math.degrees(np.angle(cm))], "o", color=law_colour(law), ms=6,
                                 mfc="none")
        results[law] = {"loop": loop, "M_x": M_x, "measured": measured, "delay_margin_s": margin}
    axes[0].set_ylabel(f"|Z - M s²| [N/m] ({name})")
    axes[0].set_ylim(3e2, 3e6)
    axes[1].set_ylabel("phase [deg]")
    axes[1].set_xlabel("ω [rad/s] (circles: measured in the full simulation)")
    for ax in axes:
        ax.grid(alpha=0.3, which="both")
    axes[0].legend(fontsize=7)
    fig.suptitle(f"Impedance rendered along {name} at the start pose: linear prediction, ideal, measured", fontsize=10)
    fig.tight_layout()
    save_figure(fig, out / "impedance.png", dpi=110)
    plt.close(fig)
    write_csv(out / "modes.csv", ["law", "stable", "abs_z", "frequency_hz", "damping_ratio"], mode_rows)
    write_csv(out / "impedance.csv", ["law", "omega_rad_s", "Z_abs_N_per_m", "Z_phase_deg", "Z_minus_Ms2_abs",
                                      "Z_minus_Ms2_phase_deg", "ideal_abs", "ideal_phase_deg"], curve_rows)
    md += ["", f"Delay margin: the largest delay between a sample and its effort (computation and communication, in all; "
               f"the scenario's own is {scenario_delay(r0) * 1e3:g} ms) under which the sampled loop stays stable, "
               f"searched on a grid of {'the plant step' if analysis_plant_step(r0) > 0 else 'Ts/10, then bisected'}."]
    write_csv(out / "delay_margin.csv", ["law", "delay_margin_ms"], [[law, m * 1e3] for law, m in margins.items()])
    atomic_write_text(out / "modes.md", "\n".join(md) + "\n")
    if z_rows:
        write_csv(out / "impedance_measured.csv", ["law", "frequency_hz", "measured_abs_N_per_m", "measured_phase_deg",
                                                   "linear_phase_deg", "phase_difference_deg", "linear_abs_N_per_m"], z_rows)
    return results
