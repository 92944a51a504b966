"""Run one scenario and write its results: scenario.yaml, signals.csv, metrics.json, and a plot."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

from ..core.contact_metrics import contact_metrics
from ..core.extrapolation import extrapolate_metrics
from ..core.metrics import integral_absolute_error, max_abs, settling_time, table3_metrics, total_effort
from ..scenario.files import dump_scenario, load_scenario
from ..scenario.resolve import refined
from ..scenario.run import simulate
from .frequency import linear_loop, scenario_delay_margin
from .outputs import atomic_write_text, check_writable_dir, ensure_writable_dir, write_csv, write_json


def steady_state_displacement(sig) -> tuple[np.ndarray, np.ndarray]:
    """(x - x_d at the last sample, the analytic static displacement), external coordinates [m, rad].

    Analytic: K^-1 F for KD and KDHDc, (K + W_alpha(n)/Ts^alpha HD)^-1 F for KDHD.
    """
    return -sig["e"][-1], sig.resolved.static_displacement()  # e = x_d - x (the yaw wrapped)


def _split_by_unit(sig, values, scale: float = 1e3) -> tuple[list, list]:
    """(translational entries, rotational entries) of a per-coordinate array, times ``scale``: the
    coordinates in m and those in rad (by the robot's signal units) kept apart, so that a metric
    named ``_mm`` holds millimetres only and its ``_mrad`` twin milliradians."""
    rotational = _rotational(sig)
    values = np.asarray(values, dtype=float)
    return (values[~rotational] * scale).tolist(), (values[rotational] * scale).tolist()


def _rotational(sig) -> np.ndarray:
    return np.array([u == "rad" for _, u in sig.spec["e"]])


def error_metrics(t, e, rotational) -> tuple[dict, dict]:
    """({mm}, {mrad}) metrics of the error signal ``e`` (rows: samples): the largest |e| and the IAE of
    each coordinate and the IAE's total, the translations' in mm (``e_max_mm``, ``iae_mm_s``,
    ``iae_total_mm_s``), the rotational coordinates' in mrad (the same names with ``mrad``; {} when
    there are none): never a list that mixes the two."""
    rotational = np.asarray(rotational, dtype=bool)
    peak, iae = max_abs(e), integral_absolute_error(t, e)

    def part(mask):
        return (peak[mask] * 1e3).tolist(), (iae[mask] * 1e3).tolist(), float(np.sum(iae[mask])) * 1e3

    mm = dict(zip(("e_max_mm", "iae_mm_s", "iae_total_mm_s"), part(~rotational)))
    if not np.any(rotational):
        return mm, {}
    return mm, dict(zip(("e_max_mrad", "iae_mrad_s", "iae_total_mrad_s"), part(rotational)))


def coordinate_names(rotational, names) -> dict:
    """The task coordinates behind the ``_mm`` lists (``coordinates_mm``) and the ``_mrad`` ones."""
    out = {"coordinates_mm": [n for n, r in zip(names, rotational) if not r]}
    if np.any(rotational):
        out["coordinates_mrad"] = [n for n, r in zip(names, rotational) if r]
    return out


def effort_peaks(tau, units) -> dict:
    """The largest |effort| of each actuated joint in ``tau`` (rows: samples; ``tau_max``) with its
    unit (``tau_unit``: "N" for a prismatic joint, "N m" for a revolute one), and the largest over
    the joints of each unit (``tau_max_overall_N``, ``tau_max_overall_N_m``): a peak never mixes
    forces and torques."""
    peaks, units = max_abs(tau), list(units)
    out = {"tau_max": peaks.tolist(), "tau_unit": units}
    for unit in dict.fromkeys(units):
        out["tau_max_overall_" + unit.replace(" ", "_")] = float(max(p for p, u in zip(peaks, units) if u == unit))
    return out


def headline(metrics: dict, wall_s: float | None = None) -> str:
    """The run's headline metrics as a short plain-text table, as the report gives them: per
    coordinate the IAE and the steady-state error against the analytic one, per joint the peak
    effort, then the total effort and (with ``wall_s``) the run's speed against the wall clock."""
    def row(name, values, unit, fmt="{:.4g}"):
        return f"  {name:34s} " + " ".join(f"{fmt.format(v):>10s}" for v in values) + f"  [{unit}]"

    lines = [f"{metrics['scenario']} ({metrics['law']}), {metrics['duration_s']:g} s simulated"]
    unstable = metrics.get("closed_loop_max_abs_z", 0.0) >= 1.0
    force = metrics.get("force_tracking")
    for kind, unit in (("mm", "mm"), ("mrad", "mrad")):
        if f"iae_{kind}_s" not in metrics:
            continue
        names = metrics.get(f"coordinates_{kind}", [])
        if names:
            lines.append(f"  {'(coordinate, W frame)':34s} " + " ".join(f"{n:>10s}" for n in names))
        lines.append(row("IAE", metrics[f"iae_{kind}_s"], f"{unit} s"))
        lines.append(row("largest error", metrics[f"e_max_{kind}"], unit))
        final = metrics["final_displacement_mm" if kind == "mm" else "final_rotation_mrad"]
        expected = metrics["static_displacement_expected_mm" if kind == "mm" else "static_rotation_expected_mrad"]
        if unstable:  # (no steady state to compare: the loop is unstable at the start pose)
            lines.append(f"  {'steady-state error vs analytic':34s} none: the linearised loop is unstable "
                         f"(|z| = {metrics['closed_loop_max_abs_z']:.4g})")
            continue
        error = [f"{v:+.3g}" for v in np.subtract(final, expected)]
        if force is not None and kind == "mm":  # (along the force direction the force loop sets the position, not K)
            error = ["force" if n in force["directions"] else v for n, v in zip(names, error)]
        lines.append(row("steady-state error vs analytic", error, unit, "{}"))
    if force is not None:
        settle = force["settling_time_s"]
        lines.append(f"  {'force along ' + str(force['direction_W']):34s} {force['final_N']:.4g} N against the setpoint "
                     f"{force['setpoint_N']:.4g} N (error {force['final_N'] - force['setpoint_N']:+.3g} N; within 2% "
                     + (f"from t = {settle:.3g} s)" if np.isfinite(settle) else "not reached)"))
    for unit in dict.fromkeys(metrics["tau_unit"]):
        peaks = [p for p, u in zip(metrics["tau_max"], metrics["tau_unit"]) if u == unit]
        lines.append(row("peak effort per joint", peaks, unit, "{:.4g}"))
    lines.append(f"  {'total effort E_tot':34s} {metrics['E_tot_N2s']:.4g}  [N^2 s]")
    if wall_s:
        lines.append(f"  {'speed':34s} {metrics['duration_s'] / wall_s:.3g} x real time ({wall_s:.2f} s wall)")
    return "\n".join(lines)


def run_metrics(sig) -> dict:
    """Metrics of any run: effort, errors, and the steady-state displacement against the analytic
    one. Per-coordinate errors of the translations are in mm (``e_max_mm``, ``iae_mm_s``,
    ``final_displacement_mm``, ...), those of rotational coordinates (a yaw) in mrad, under the
    same names with ``mrad`` (``e_max_mrad``, ``iae_mrad_s``, ``final_rotation_mrad``, ...)."""
    s = sig.scenario
    e = sig["e"]
    final_disp, expected = steady_state_displacement(sig)
    out = {
        "scenario": s.name,
        "law": s.controller.law,
        "duration_s": float(sig.t[-1]),
        "E_tot_N2s": total_effort(sig.t, sig["tau"]),
    }
    out.update(effort_peaks(sig["tau"], [u for _, u in sig.spec["tau"]]))
    rotational = _rotational(sig)
    mm, mrad = error_metrics(sig.t, e, rotational)
    final, expected = _split_by_unit(sig, final_disp), _split_by_unit(sig, expected)
    out.update(mm, final_displacement_mm=final[0], static_displacement_expected_mm=expected[0])
    if mrad:
        out.update(mrad, final_rotation_mrad=final[1], static_rotation_expected_mrad=expected[1])
    out.update(coordinate_names(rotational, sig.resolved.robot.kinematics.task.error_components))
    if s.force is not None:  # force tracking: the force against its setpoint along its direction
        out["force_tracking"] = force_tracking_metrics(sig, out["coordinates_mm"])
    out.update(sig.resolved.robot.run_metrics(sig))
    loop = linear_loop(sig.resolved, sig.start_inertia) if sig.start_inertia is not None else None
    if loop is not None:  # the sampled loop linearised at the start pose: < 1 is stable there
        out["closed_loop_max_abs_z"] = float(np.max(np.abs(loop[0].eigenvalues())))
        slowest = loop[0].slowest_mode()
        if slowest is not None:  # (its frequency [Hz] and damping ratio)
            out["closed_loop_slowest_mode_hz"], out["closed_loop_slowest_mode_damping_ratio"] = slowest[0] / (2 * math.pi), slowest[1]
        margin = scenario_delay_margin(sig.resolved, loop[1])  # (the largest delay it stays stable under; null: none found)
        out["closed_loop_delay_margin_ms"] = None if math.isinf(margin) else margin * 1e3
    ti = sig.resolved.tuning_inertia
    if ti is not None:  # controller.auto_mass: the masses used, and what their diagonal left out
        out["tuning_inertia"] = {"masses": ti.masses.tolist(), "off_diagonal": ti.off_diagonal}
    if sig.resolved.contact is not None:
        out["contact"] = contact_metrics(sig.t, sig["Fc"], sig["nc"], sig["penetration"], sig["in_contact"])
    if s.trajectory.kind == "trapezoid" and e.shape[1] == 3:
        out["table3"] = table3_metrics(sig.t, sig["xd"], sig["x"], sig["tau"], s.trajectory.t_ramp,
                                       s.trajectory.t_stop, float(np.max(np.abs(s.trajectory.displacement_W))))
    return out


def force_tracking_metrics(sig, translation_names) -> dict:
    """Under force control: the force measured along the direction at the end against its
    setpoint, when it entered a 2% band of the setpoint for good (:func:`~kdhd_drake.core.metrics.settling_time`;
    nan if it did not), and the translation coordinates the direction moves (where the position
    error is the force loop's, not the impedance's)."""
    f = sig.scenario.force
    measured, setpoint = sig["force"][:, 0], sig["force"][:, 1]
    settle = float(settling_time(sig.t, measured - setpoint, 0.02 * abs(f.setpoint), float(sig.t[0]))[0])
    d = np.asarray(f.direction_W, dtype=float)
    d = d / np.linalg.norm(d)
    axes = [n for n, c in zip(("x", "y", "z"), d) if abs(c) > 1e-9 and n in translation_names]
    return {"setpoint_N": float(f.setpoint), "final_N": float(measured[-1]), "settling_time_s": settle,
            "direction_W": [float(v) for v in d], "directions": axes}


def scalar_metrics(metrics: dict) -> dict:
    """The numbers of :func:`run_metrics`, one name each: ``tau_max_N[0]``, ``table3.iae_x_mm_s``, ..."""
    out = {}
    for key, value in metrics.items():
        if isinstance(value, dict):
            out.update({f"{key}.{k}": v for k, v in scalar_metrics(value).items()})
        elif isinstance(value, list):  # numbers only (tau_unit is a list of unit names)
            out.update({f"{key}[{i}]": float(v) for i, v in enumerate(value) if isinstance(v, (int, float))})
        elif isinstance(value, (int, float)) and not isinstance(value, bool):
            out[key] = float(value)
    return out


def is_threshold_metric(name: str) -> bool:
    """Settling times, first contacts and bounce counts: threshold events, reported with their
    spread rather than extrapolated."""
    return name.rsplit(".", 1)[-1].startswith(("ts_", "ts3_", "settling_time", "first_contact", "bounces"))


def extrapolated_metrics(coarse: dict, fine: dict) -> dict:
    """Every scalar metric of the :func:`run_metrics` of a run at h and at h/2 (or at two CENIC
    accuracies), extrapolated to the limit with its error estimate
    (:func:`~kdhd_drake.core.extrapolation.extrapolate_metrics`)."""
    a, b = scalar_metrics(coarse), scalar_metrics(fine)
    # Not metrics of the motion: the analytic value, and the closure diagnostics (second order in h).
    skip = ("duration_s", "static_displacement_expected_mm", "max_closure_error_m", "max_platform_rotation_rad")
    a = {k: v for k, v in a.items() if not k.startswith(skip)}
    return extrapolate_metrics(a, b, threshold_metrics={k for k in a if is_threshold_metric(k)})


def extrapolation_table(extrapolated: dict) -> str:
    """A plain-text table of :func:`extrapolated_metrics`, one metric a line."""
    lines = [f"{'metric':40s} {'h':>14s} {'h/2':>14s} {'limit':>14s} {'error':>10s}"]
    for name, v in extrapolated.items():
        mark = "" if v["extrapolated"] else "  (spread, not extrapolated)"
        lines.append(f"{name:40s} {v['coarse']:14.6g} {v['fine']:14.6g} {v['limit']:14.6g} {v['error']:10.3g}{mark}")
    return "\n".join(lines)


def steady_state_summary(sig) -> str:
    """One line: the run's final displacement beside the analytic static one [mm]."""
    disp, expected = steady_state_displacement(sig)
    return (f"{sig.scenario.controller.law:6s} displacement {np.round(disp * 1e3, 4)} mm, "
            f"analytic {np.round(expected * 1e3, 4)} mm")


def run_and_extrapolated_metrics(sig, fine_sig=None) -> dict:
    """:func:`run_metrics`; with ``fine_sig`` (the same scenario at h/2, or at a tenth of CENIC's
    accuracy) also "extrapolated": every metric at the limit with its error estimate."""
    metrics = run_metrics(sig)
    if fine_sig is not None:
        metrics["extrapolated"] = {
            "method": "Richardson, first order in the plant step: 2 m(h/2) - m(h), error |m(h/2) - m(h)|"
                      if sig.scenario.plant_config.time_step > 0 else
                      "two CENIC accuracies a and a/10: the tighter run's value, error |m(a/10) - m(a)|",
            "coarse": _run_label(sig.scenario), "fine": _run_label(fine_sig.scenario),
            "metrics": extrapolated_metrics(metrics, run_metrics(fine_sig))}
        if sig.scenario.plant_config.time_step == 0:  # no order in the accuracy to extrapolate with
            for v in metrics["extrapolated"]["metrics"].values():
                v["limit"], v["extrapolated"] = v["fine"], False
    return metrics


def write_run(sig, out_dir, metrics=None) -> Path:
    """Write a run's scenario (as it ran, every key: ``kdhd-drake run`` runs it again), signals,
    ``metrics`` (default :func:`run_metrics`) and plot into ``out_dir``."""
    from .plotting import plot_run

    out = ensure_writable_dir(out_dir)
    header, table = sig.columns()
    metrics = run_metrics(sig) if metrics is None else metrics
    atomic_write_text(out / "scenario.yaml", dump_scenario(sig.scenario))
    write_csv(out / "signals.csv", header, table.tolist())
    write_json(out / "metrics.json", metrics)
    plot_run(sig, out / "plot.png")
    return out


def _run_label(s) -> str:
    h = s.plant_config.time_step
    return f"plant step {h:g} s" if h > 0 else f"cenic accuracy {s.simulator_config.accuracy:g}"


def stability_warnings(scenario, strict: bool = False) -> list[str]:
    """The linear analysis before a run (:func:`~kdhd_drake.app.frequency.unstable_modes`, for the
    start gains and every scheduled set), each finding printed as a warning; with ``strict`` the
    first refuses the run (UnstableGainsError) before anything is simulated or written."""
    from ..core.errors import UnstableGainsError
    from ..scenario.resolve import resolve
    from .frequency import unstable_modes

    found = unstable_modes(resolve(scenario))
    if found and strict:
        raise UnstableGainsError(found[0] + " (refused: --strict)")
    for line in found:
        print(f"kdhd-drake: warning: {line}", file=sys.stderr)
    return found


def run_scenario_file(path, out_dir, extrapolate: bool = False, strict: bool = False) -> Path:
    """``kdhd-drake run``: load, check the gains' stability (:func:`stability_warnings`), simulate
    (twice with ``extrapolate``: at h and h/2), write."""
    check_writable_dir(out_dir)  # fail before simulating if the folder is unusable (and create nothing yet)
    import time

    scenario = load_scenario(path)
    warnings = stability_warnings(scenario, strict)
    start = time.perf_counter()
    sig = simulate(scenario)
    wall = time.perf_counter() - start
    fine = simulate(refined(scenario)) if extrapolate else None
    metrics = run_and_extrapolated_metrics(sig, fine)
    if warnings:
        metrics["warnings"] = warnings
    out = write_run(sig, out_dir, metrics)
    print(headline(metrics, wall))
    if fine is not None:
        print(extrapolation_table(metrics["extrapolated"]["metrics"]))
    return out
