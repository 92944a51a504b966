"""The paper's case study A on a robot other than the 3-PUU, as one study: KD against KDHD and
KDHDc with the three Table 2 comparisons and two ramps (18 runs) of a shipped scenario; the paper's
metrics per coordinate, its claims counted, the figures. What examples/stewart_case_a.py and
examples/delta_case_a.py share (each gives its robot's :class:`Study`)."""

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from kdhd_drake.app.outputs import atomic_write_text, ensure_writable_dir, write_csv
from kdhd_drake.app.plotting import plot_actuation_forces, plot_external_coordinates
from kdhd_drake.app.reproduce import run_all
from kdhd_drake.core.metrics import integral_absolute_error, max_abs, settling_time, total_effort
from kdhd_drake.scenario.cases import shipped_scenario
from kdhd_drake.scenario.files import with_changes

LAWS = ("KD", "KDHD", "KDHDc")
COMPARISONS = ("I", "II", "III")
RAMPS = (0.5, 1.0)
BAND = 0.02  # settling band: 2% of the displacement, as in Table 3


@dataclass(frozen=True)
class Study:
    """One robot's case A: its shipped scenario, its coordinates and their displacements (what the
    settling band is 2% of), how its tables and figures are named and what they say."""

    scenario: str  # the shipped scenario's name
    prefix: str  # the files' prefix (stewart_table.md, ...)
    components: tuple  # the task coordinates, in the error's order
    displacements: tuple  # each coordinate's displacement [m, rad]
    effort: str  # what an actuator is: "leg", "joint"
    effort_unit: str  # its effort's unit in the table: "N", "N m"
    what: str  # what the study is: "Case A in six coordinates"
    sizes: str  # its displacements, for the table: "(30 mm, 5 deg)"
    units: str  # the coordinates' units in the table: "rx, ry, rz [mrad], x, y, z [mm]"
    coordinates_title: str
    forces_title: str

    @property
    def rotations(self) -> np.ndarray:
        return np.array([c.startswith("r") for c in self.components])


def runs(study: Study) -> dict:
    return {(c, law, tr): with_changes(shipped_scenario(study.scenario), {
        "controller.law": law, "controller.comparison": c, "trajectory.t_ramp": tr, "name": f"{study.scenario}_{c}_{law}_ramp{tr:g}"})
        for c in COMPARISONS for law in LAWS for tr in RAMPS}


def metrics(study: Study, sig) -> dict:
    """The paper's metrics (Section 5.2) per coordinate: tau_max per actuator, E_tot [effort^2 s],
    and per task coordinate e_max and IAE (mm, mm s; mrad, mrad s for rotations) and the settling
    time after the first ramp [s]."""
    tr = sig.scenario.trajectory
    e = sig["e"]
    band = BAND * np.asarray(study.displacements)
    ts = np.array([settling_time(sig.t, e[:, [j]], band[j], tr.t_ramp, tr.t_ramp + tr.t_stop)[0] for j in range(len(band))])
    return {"tau_max": max_abs(sig["tau"]), "E_tot": total_effort(sig.t, sig["tau"]), "e_max": max_abs(e) * 1e3,
            "iae": integral_absolute_error(sig.t, e) * 1e3, "ts": ts}


def claims(study: Study, m) -> list[str]:
    """The paper's claims (KDHD against KD, each comparison and ramp) counted in these runs."""
    pairs = [(m[(c, "KD", tr)], m[(c, "KDHD", tr)]) for c in COMPARISONS for tr in RAMPS]
    nc, na = len(study.components), len(pairs[0][0]["tau_max"])
    iae = sum(int(np.sum(hd["iae"] < kd["iae"])) for kd, hd in pairs)
    force = sum(int(np.sum(hd["tau_max"] < kd["tau_max"])) for kd, hd in pairs)
    effort = sum(int(hd["E_tot"] > kd["E_tot"]) for kd, hd in pairs)
    emax = sum(int(np.sum(hd["e_max"] < kd["e_max"])) for kd, hd in pairs)
    # (the settling times compared where KD's error leaves the band: a slow ramp's may never)
    ts = sum(int(np.sum((hd["ts"] < kd["ts"])[kd["ts"] > 0])) for kd, hd in pairs)
    n_ts = sum(int(np.sum(kd["ts"] > 0)) for kd, _ in pairs)
    mean = lambda key: 100 * np.mean([np.mean(hd[key] / kd[key] - 1) for kd, hd in pairs])  # noqa: E731
    mean_ts = 100 * np.mean(np.concatenate([(hd["ts"] / kd["ts"] - 1)[kd["ts"] > 0] for kd, hd in pairs]))
    n = len(pairs)
    return [f"- lower IAE with KDHD: {iae}/{nc * n} coordinates (mean {mean('iae'):+.1f}%)",
            f"- lower largest {study.effort} {'force' if study.effort == 'leg' else 'torque'} with KDHD: {force}/{na * n} "
            f"{study.effort}s (mean {mean('tau_max'):+.1f}%)",
            f"- higher total effort with KDHD: {effort}/{n} runs (mean {mean('E_tot'):+.1f}%)",
            f"- lower largest error with KDHD: {emax}/{nc * n} coordinates (mean {mean('e_max'):+.1f}%)",
            f"- shorter settling time with KDHD: {ts}/{n_ts} coordinates (mean {mean_ts:+.1f}%)"
            + ("" if n_ts == nc * n else f" (of {nc * n}: in the others KD's error stays within the band)")]


def main(study: Study, args, record=None) -> dict:
    """The study into ``args.out`` (its tables, claims and figures; a Meshcat recording by
    ``record(path)`` unless ``args.no_recording``)."""
    out = ensure_writable_dir(Path(args.out))
    scenarios = runs(study)
    results = run_all(list(scenarios.values()), args.jobs, progress=True)
    sig = {key: results[repr(s)] for key, s in scenarios.items()}
    m = {key: metrics(study, s) for key, s in sig.items()}
    na, comps = len(next(iter(m.values()))["tau_max"]), study.components
    unit = study.effort_unit.replace(" ", "")
    header = ["comparison", "law", "t_ramp_s", *[f"tau{i + 1}_max_{unit}" for i in range(na)], f"E_tot_{unit}2s",
              *[f"emax_{c}" for c in comps], *[f"iae_{c}" for c in comps], *[f"ts_{c}_s" for c in comps]]
    write_csv(out / f"{study.prefix}_table.csv", header, [[*k, *v["tau_max"], v["E_tot"], *v["e_max"], *v["iae"], *v["ts"]]
                                                          for k, v in m.items()])
    lines = [f"{study.what} {study.sizes}: largest {study.effort} {'force' if study.effort == 'leg' else 'torque'}, total effort, and per "
             f"coordinate ({study.units}) the largest error, IAE and settling time.", "",
             f"| comparison | law | t_ramp [s] | max abs(tau_i), {study.effort}s 1-{na} [{study.effort_unit}] | "
             f"E_tot [{study.effort_unit}^2 s] | e_max | IAE | t_s [s] |",
             "|---|---|---|---|---|---|---|---|"]
    for k, v in m.items():
        fmt = lambda a, d=2: ", ".join(f"{x:.{d}f}" for x in a)  # noqa: E731
        lines.append(f"| {k[0]} | {k[1]} | {k[2]:g} | {fmt(v['tau_max'])} | {v['E_tot']:.2f} | {fmt(v['e_max'])} | "
                     f"{fmt(v['iae'])} | {fmt(v['ts'], 3)} |")
    atomic_write_text(out / f"{study.prefix}_table.md", "\n".join(lines) + "\n")
    claim_lines = [f"KDHD against KD, {study.what[0].lower() + study.what[1:]} (3 comparisons x 2 ramps):", ""] + claims(study, m)
    atomic_write_text(out / f"{study.prefix}_claims.md", "\n".join(claim_lines) + "\n")
    print("\n".join(claim_lines))
    runs_i = [sig[("I", law, 0.5)] for law in LAWS]
    plot_external_coordinates(runs_i, out / f"{study.prefix}_coordinates.png", study.coordinates_title)
    plot_actuation_forces(runs_i, out / f"{study.prefix}_forces.png", study.forces_title)
    if record is not None and not args.no_recording:
        record(out / f"{study.prefix}_case_a.html")
    print(f"wrote {out}/")
    return m
