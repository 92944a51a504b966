"""What a newcomer meets at the command line: a run that says its headline numbers, a
write-model that does not overwrite the shipped models, phases that compare, grid values as
written, efforts in their own units, runs at two plant steps told apart."""

import math

import numpy as np
import pytest
from conftest import SCENARIOS

from kdhd_drake.app.cli import main


def test_run_prints_the_headline_metrics_beside_the_analytic_steady_state(tmp_path, capsys):
    short = tmp_path / "b.yaml"
    short.write_text((SCENARIOS / "case_b.yaml").read_text() + "\nduration: 2.0\n")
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

    from kdhd_drake.scenario.run import simulate
    from kdhd_drake.scenario.schema import load_scenario, with_changes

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
