"""What a newcomer meets at the command line: a run that says its headline numbers, a
write-model that does not overwrite the shipped models, phases that compare, grid values as
written, efforts in their own units, runs at two plant steps told apart."""

import math

import numpy as np
import pytest
from conftest import SCENARIOS
from helpers import set_top_level

from kdhd_drake.app.cli import main
from kdhd_drake.scenario.cases import arm_at_5_ms_text


def test_run_prints_the_headline_metrics_beside_the_analytic_steady_state(tmp_path, capsys):
    short = tmp_path / "b.yaml"
    short.write_text(set_top_level((SCENARIOS / "case_b.yaml").read_text(), "duration", 2.0))
    assert main(["run", str(short), "--out", str(tmp_path / "o")]) == 0
    out = capsys.readouterr().out
    for words in ("IAE", "peak effort per joint", "total effort E_tot", "steady-state error vs analytic", "x real time"):
        assert words in out, words
    import json

    m = json.loads((tmp_path / "o" / "metrics.json").read_text())
    line = next(ln for ln in out.splitlines() if "IAE" in ln)
    assert f"{m['iae_mm_s'][0]:.4g}" in line  # the table's numbers are metrics.json's


def test_efforts_are_reported_per_joint_with_their_units():
    from kdhd_drake.app.runner import effort_peaks

    # Two prismatic and one revolute joint, by hand.
    peaks = effort_peaks(np.array([[1.0, -5.0, 2.0], [-3.0, 4.0, -7.0]]), ["N", "N", "N m"])
    assert peaks["tau_max"] == [3.0, 5.0, 7.0] and peaks["tau_unit"] == ["N", "N", "N m"]
    assert peaks["tau_max_overall_N"] == 5.0 and peaks["tau_max_overall_N_m"] == 7.0


def test_write_model_refuses_the_shipped_folder_and_writes_a_given_one(tmp_path, capsys):
    from kdhd_drake.robots.model_files import models_dir

    before = {p.name: p.read_bytes() for p in models_dir().iterdir() if p.suffix in (".sdf", ".urdf")}
    assert main(["write-model", "--out", str(models_dir())]) == 2
    assert "--overwrite-shipped" in capsys.readouterr().err
    assert {p.name: p.read_bytes() for p in models_dir().iterdir() if p.suffix in (".sdf", ".urdf")} == before
    assert main(["write-model", "--out", str(tmp_path / "m")]) == 0
    for name in ("3puu.sdf", "panda.urdf", "stewart.sdf"):  # the generators give the shipped files
        assert (tmp_path / "m" / name).read_bytes() == before[name]


@pytest.mark.parametrize("measured,predicted,difference", [(-179.0, 178.0, 3.0), (170.0, -170.0, -20.0), (10.0, 12.0, -2.0)])
def test_measured_phases_are_written_within_180_degrees_of_the_prediction(measured, predicted, difference):
    from kdhd_drake.app.frequency import phases_deg

    zm, zp = np.exp(1j * math.radians(measured)), 2.0 * np.exp(1j * math.radians(predicted))
    m, p, d = phases_deg(zm, zp)
    assert p == pytest.approx(predicted) and d == pytest.approx(difference) and m == pytest.approx(predicted + difference)


def test_grid_values_are_the_values_a_person_writes():
    from kdhd_drake.app.sweep import axis_values

    assert axis_values({"linspace": [0.3, 0.6, 7]}, "a") == [0.3, 0.35, 0.4, 0.45, 0.5, 0.55, 0.6]
    assert axis_values({"logspace": [3, 5, 3]}, "a") == [1e3, 1e4, 1e5]


def test_reproduce_names_each_run_with_its_plant_step():
    from kdhd_drake.app.reproduce import run_label
    from kdhd_drake.scenario.cases import case_b
    from kdhd_drake.scenario.resolve import refined

    s = case_b("KD")
    assert run_label(s) != run_label(refined(s)) and "h = 0.5 ms" in run_label(refined(s))


def test_a_run_plot_has_no_empty_panel(tmp_path):
    from kdhd_drake.app import plotting

    seen = {}
    real_save = plotting.save_figure

    def keep(fig, path, **kw):
        seen["visible"] = [ax.get_visible() and bool(ax.lines) for ax in fig.axes]
        seen["hidden"] = [not ax.get_visible() for ax in fig.axes]
        return real_save(fig, path, **kw)

    from kdhd_drake.scenario.files import load_scenario, with_changes
    from kdhd_drake.scenario.run import simulate

    sig = simulate(with_changes(load_scenario(SCENARIOS / "arm_pose_step.yaml"), {"duration": 0.05}))
    plotting.save_figure = keep
    try:
        plotting.plot_run(sig, tmp_path / "plot.png")
    finally:
        plotting.save_figure = real_save
    # Six task coordinates beside seven joints: 6 + 7 panels drawn, the seventh row's left one hidden.
    assert sum(seen["visible"]) == 13 and sum(seen["hidden"]) == 1


def test_without_a_cpp17_compiler_make_says_what_to_install():
    import shutil
    import subprocess

    from conftest import ROOT

    if shutil.which("make") is None:
        pytest.skip("no make")
    run = subprocess.run(["make", "-s", "native", "CXX=/nonexistent/c++", "BIN=/nonexistent"], cwd=ROOT, capture_output=True,
                         text=True, timeout=60)
    assert run.returncode != 0
    assert "C++17 compiler" in run.stderr and "apt install g++" in run.stderr, run.stderr


def _arm(tmp_path, name, text_edits=(), extra=""):
    text = arm_at_5_ms_text("arm_pose_step")  # (the Panda at Ts = 5 ms, where k_P = 5000 N/m is unstable)
    for a, b in text_edits:
        assert a in text
        text = text.replace(a, b)
    p = tmp_path / name
    p.write_text(text + extra)
    return p


def test_unstable_gains_are_said_before_the_run_and_refused_with_strict(tmp_path, capsys):
    """The Panda's step with k_P = 5000 N/m at Ts = 5 ms: the linear analysis at the start pose finds a
    mode outside the unit circle; the run says so before it starts (which set, which mode), writes
    it into metrics.json, prints no steady-state error as if it meant something, and the simulation
    does not settle (its torques still swing by tens of N m at the end, where the shipped gains'
    are still). With --strict nothing runs and nothing is written. The shipped gains: no warning."""
    import json

    stiff = _arm(tmp_path, "stiff.yaml", [("k_P: [1500.0, 1500.0, 1500.0]", "k_P: [5000.0, 5000.0, 5000.0]")])
    assert main(["run", str(stiff), "--out", str(tmp_path / "strict"), "--strict"]) == 2
    err = capsys.readouterr().err
    assert "the start gains: unstable at the start pose" in err and "--strict" in err
    assert not (tmp_path / "strict").exists()
    assert main(["run", str(stiff), "--out", str(tmp_path / "o")]) == 0
    captured = capsys.readouterr()
    assert "kdhd-drake: warning: the start gains: unstable" in captured.err and "|z| = " in captured.err
    assert "none: the linearised loop is unstable" in captured.out
    m = json.loads((tmp_path / "o" / "metrics.json").read_text())
    assert m["closed_loop_max_abs_z"] > 1.0 and m["warnings"] and "unstable" in m["warnings"][0]
    import csv

    rows = list(csv.reader(open(tmp_path / "o" / "signals.csv")))
    tau = np.array(rows[1:], dtype=float)[:, [i for i, h in enumerate(rows[0]) if h.startswith("tau_")]]
    assert np.max(np.ptp(tau[-40:], axis=0)) > 10.0  # (the last 0.2 s: still swinging by > 10 N m)
    assert main(["run", str(_arm(tmp_path, "ok.yaml")), "--out", str(tmp_path / "ok")]) == 0
    assert "unstable" not in capsys.readouterr().err


def test_a_schedule_to_unstable_gains_is_said_by_its_index_and_time(tmp_path, capsys):
    from kdhd_drake.app.runner import stability_warnings
    from kdhd_drake.scenario.files import load_scenario

    s = _arm(tmp_path, "sched.yaml", extra="\nschedule:\n  - {t: 2.5, transition_s: 0.2, k_P: [5000.0, 5000.0, 5000.0]}\n")
    found = stability_warnings(load_scenario(s))
    assert len(found) == 1 and found[0].startswith("schedule[0] (from t = 2.5 s): unstable"), found
    assert "the start gains" not in capsys.readouterr().err


def test_a_force_run_says_the_force_against_its_setpoint_and_no_position_error_along_it(tmp_path, capsys):
    """force_press (20 N along -z_W on a wall): the summary gives the force at the end against the
    setpoint (the contact force at rest is the setpoint: 20 N to 1e-3, the test of the force loop)
    with its settling time, and the steady-state error only along x and y (z: "force"); the plot
    has the force panel (one more row)."""
    import json

    short = tmp_path / "fp.yaml"
    short.write_text(set_top_level((SCENARIOS / "force_press.yaml").read_text(), "duration", 6.0))
    assert main(["run", str(short), "--out", str(tmp_path / "o")]) == 0
    out = capsys.readouterr().out
    line = next(ln for ln in out.splitlines() if ln.strip().startswith("force along"))
    assert "against the setpoint 20 N" in line and "within 2% from t =" in line
    steady = next(ln for ln in out.splitlines() if "steady-state error vs analytic" in ln).split()
    assert steady[-2] == "force" and steady[-1] == "[mm]"
    m = json.loads((tmp_path / "o" / "metrics.json").read_text())
    f = m["force_tracking"]
    assert f["final_N"] == pytest.approx(20.0, rel=1e-3) and f["directions"] == ["z"] and 0 < f["settling_time_s"] < 6.0
    assert m["coordinates_mm"] == ["x", "y", "z"]
    from PIL import Image

    h_force = Image.open(tmp_path / "o" / "plot.png").size[1]
    plain = tmp_path / "cp.yaml"
    plain.write_text(set_top_level((SCENARIOS / "contact_press.yaml").read_text(), "duration", 0.5))
    assert main(["run", str(plain), "--out", str(tmp_path / "p")]) == 0
    assert h_force > Image.open(tmp_path / "p" / "plot.png").size[1]  # (the force panel's row)


def test_the_run_summary_labels_its_columns_with_the_coordinates(tmp_path, capsys):
    short = _arm(tmp_path, "a.yaml", [("duration: 3.0", "duration: 0.3")])
    assert main(["run", str(short), "--out", str(tmp_path / "o")]) == 0
    out = capsys.readouterr().out.splitlines()
    labels = [ln.split() for ln in out if ln.strip().startswith("(coordinate, W frame)")]
    assert [ln[-3:] for ln in labels] == [["x", "y", "z"], ["rx", "ry", "rz"]], out


@pytest.mark.parametrize("text, words", [
    ("", "no keys (empty or comments only)"),
    ("# a comment, nothing else\n", "no keys (empty or comments only)"),
    ("controller:\n  law: KD\n  law: KDHD\n", "controller.law is written twice (line 2 and here)"),
    ("duration: [3.0]\n", "duration = '[3.0]': expected a number"),
])
def test_files_the_loader_refused_badly_now_say_what_is_wrong(tmp_path, capsys, text, words):
    p = tmp_path / "bad.yaml"
    p.write_text(text)
    assert main(["run", str(p), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert words in err and "bad.yaml" in err, err
    assert not (tmp_path / "o").exists()


def test_two_keys_of_which_one_wins_are_said(tmp_path, recwarn):
    from kdhd_drake.core.errors import ScenarioWarning
    from kdhd_drake.scenario.files import load_scenario
    from kdhd_drake.scenario.resolve import resolve

    s = _arm(tmp_path, "w.yaml", [("controller:\n", "controller:\n  auto_mass: true\n  d_P: [100.0, 100.0, 100.0]\n")])
    resolve(load_scenario(s))
    said = [str(w.message) for w in recwarn if issubclass(w.category, ScenarioWarning)]
    assert any("auto_mass: true replaces controller.inertia_R, controller.mass" in w for w in said), said
    assert any("comparison = 'I' beside explicit d_P: the explicit dampings win" in w for w in said), said
    recwarn.clear()
    resolve(load_scenario(SCENARIOS / "arm_pose_step.yaml"))
    assert not [w for w in recwarn if issubclass(w.category, ScenarioWarning)]


def test_a_minimal_panda_scenario_runs_or_names_the_keys_that_fit_the_robot(tmp_path):
    """!Serial {model: panda.urdf} with nothing else: its default coordinates (schoenflies) and a
    3-vector k_P are refused naming robot.coordinates; with coordinates: pose the start pose's
    inverse kinematics no longer ends at joint 4's limit (from the middle of each joint's range
    when 0.3 rad each does): the start joints are inside every limit."""
    from kdhd_drake.core.errors import ConfigError
    from kdhd_drake.scenario.files import load_scenario_text
    from kdhd_drake.scenario.resolve import resolve

    base = "robot: !Serial\n  model: panda.urdf\n  end_effector_frame: panda_tool\n{coords}controller:\n  k_P: [1500.0, 1500.0, 1500.0]\n"
    with pytest.raises(ConfigError, match=r"robot\.coordinates"):
        resolve(load_scenario_text(base.format(coords="")))
    text = base.format(coords="  coordinates: pose\n") + "  k_R: [60.0, 60.0, 20.0]\n  inertia_R: [0.05, 0.05, 0.05]\n" \
        "trajectory:\n  kind: constant\n  start_W: [0.4, 0.0, 0.5]\n"
    r = resolve(load_scenario_text(text + "  start_rpy_deg: [180.0, 0.0, -45.0]\n"))  # (the tool pointing down)
    q = r.robot.start_joint_positions(r.reference.value(0.0).ravel())
    lo, hi = r.robot.position_limits
    assert np.all(q > lo) and np.all(q < hi), q
    # The tool pointing up (start_rpy_deg's default) is no pose a Panda reaches inside its limits:
    # said at resolve, naming q_guess and the coordinates, not as a joint at its limit at t = 0.
    with pytest.raises(ConfigError, match=r"robot\.q_guess.*robot\.coordinates = 'pose'"):
        resolve(load_scenario_text(text)).robot.start_joint_positions(np.array([1.0, 0, 0, 0, 0.4, 0.0, 0.5]))


def test_modes_md_has_whole_entries_and_points_to_modes_csv_for_the_rest(tmp_path):
    import csv
    import re

    from kdhd_drake.app.frequency import impedance
    from kdhd_drake.scenario.files import load_scenario

    impedance(tmp_path, load_scenario(SCENARIOS / "arm_pose_step.yaml"), measure=False, laws=("KDHD",))
    row = next(ln for ln in (tmp_path / "modes.md").read_text().splitlines() if ln.startswith("| KDHD"))
    entries = row.split("|")[5].strip().split("; ")
    n_modes = sum(1 for r in csv.DictReader(open(tmp_path / "modes.csv")) if float(r["frequency_hz"]) > 0.01)
    shown = [e for e in entries if not e.startswith("and ")]
    assert all(re.fullmatch(r"\d+\.\d\d Hz, ζ -?\d+\.\d\d", e) for e in shown), entries  # (no entry cut)
    assert len(shown) == min(8, n_modes)
    if n_modes > 8:
        assert entries[-1] == f"and {n_modes - 8} more in modes.csv"
