"""The shipped scenario files hold the paper's values, variants change what they say, and runs go from the CLI."""

import json
import subprocess
import sys

import numpy as np
import pytest
from conftest import SCENARIOS

from kdhd_drake.app.cli import main
from kdhd_drake.core.errors import ConfigError
from kdhd_drake.scenario import cases
from kdhd_drake.scenario.files import load_scenario, with_changes

# The paper's values, entered by hand from Sections 5.2-5.4 (k [N/m], F [N], Table 2 comparison, Ts, n).
PAPER = {
    "case_a.yaml": dict(k_P=[1e3, 1e3, 1e3], comparison="I", Ts=0.005, n=10, kind="trapezoid",
                        displacement_W=[0.1, 0.1, 0.1], t_ramp=0.5, t_stop=3.0, force_W=[0.0, 0.0, 0.0], rotation=0.0),
    "case_b.yaml": dict(k_P=[2e4, 2e4, 1e3], comparison="II", Ts=0.005, n=10, kind="constant",
                        force_W=[100.0, 100.0, 100.0], rotation=0.0),
    # Case C: the force that fits the paper's discussion (docs/paper.md), P rotated 45 degrees about z (eq. 25).
    "case_c.yaml": dict(k_P=[1e3, 2e4, 2e4], comparison="II", Ts=0.005, n=10, kind="constant",
                        force_W=[100.0, 0.0, 100.0], rotation=45.0),
}


@pytest.mark.parametrize("name", list(PAPER))
def test_shipped_yaml_holds_the_papers_values(name):
    s = load_scenario(SCENARIOS / name)
    p = PAPER[name]
    c, tr = s.controller, s.trajectory
    assert (c.k_P, c.comparison, c.Ts, c.n, tr.kind, s.wrench.force_W, c.principal_rotation_z_deg) == \
        (p["k_P"], p["comparison"], p["Ts"], p["n"], p["kind"], p["force_W"], p["rotation"])
    if tr.kind == "trapezoid":
        assert (tr.displacement_W, tr.t_ramp, tr.t_stop) == (p["displacement_W"], p["t_ramp"], p["t_stop"])
        assert s.end_time == 2 * (0.5 + 3.0)
    assert s.gravity is False  # Section 5.1: gravity is compensated, so it is left out
    assert s.wrench.t_start == 0.0 and s.plant_config.time_step == 0.001


def test_case_variants_change_only_what_they_say():
    a = cases.case_a("III", "KD", 1.0, 1e4, leg_inertia="point_mass")
    assert (a.controller.comparison, a.controller.law, a.trajectory.t_ramp, a.controller.k_P, a.robot.leg_inertia) == \
        ("III", "KD", 1.0, [1e4] * 3, "point_mass")
    base = load_scenario(SCENARIOS / "case_a.yaml")
    assert a.trajectory.start_W == base.trajectory.start_W and a.controller.Ts == base.controller.Ts
    assert cases.case_c("KD", "text").wrench.force_W == [0.0, 100.0, 100.0]


def test_with_changes_by_dotted_path_and_bad_paths():
    s = load_scenario(SCENARIOS / "case_b.yaml")
    t = with_changes(s, {"controller.k_P[2]": 2e3, "wrench.force_W[0]": 5.0, "plant_config.time_step": 5e-4})
    assert t.controller.k_P == [2e4, 2e4, 2e3] and t.wrench.force_W == [5.0, 100.0, 100.0]
    assert t.plant_config.time_step == 5e-4 and s.controller.k_P == [2e4, 2e4, 1e3]  # the original is untouched
    with pytest.raises(ConfigError, match="controller.kp"):
        with_changes(s, {"controller.kp": 1.0})
    with pytest.raises(ConfigError, match=r"controller.k_P\[7\]"):
        with_changes(s, {"controller.k_P[7]": 1.0})


def test_a_run_writes_its_scenario_which_runs_again_the_same(tmp_path):
    assert main(["run", str(SCENARIOS / "case_c.yaml"), "--out", str(tmp_path / "first")]) == 0
    again = load_scenario(tmp_path / "first" / "scenario.yaml")
    assert repr(again) == repr(load_scenario(SCENARIOS / "case_c.yaml"))
    assert main(["run", str(tmp_path / "first" / "scenario.yaml"), "--out", str(tmp_path / "second")]) == 0
    assert (tmp_path / "first" / "signals.csv").read_bytes() == (tmp_path / "second" / "signals.csv").read_bytes()


def test_cli_run_writes_signals_metrics_and_plot(tmp_path):
    rc = main(["run", str(SCENARIOS / "case_b.yaml"), "--out", str(tmp_path)])
    assert rc == 0
    header = (tmp_path / "signals.csv").read_text().splitlines()[0].split(",")
    for col in ["t_s", "xd_x_m", "xd_y_m", "xd_z_m", "x_x_m", "x_y_m", "x_z_m", "xp_x_m", "xp_y_m", "xp_z_m",
                "q_1_m", "q_2_m", "q_3_m", "tau_1_N", "tau_2_N", "tau_3_N", "F_x_N", "F_y_N", "F_z_N", "closure_m"]:
        assert col in header, col
    table = np.loadtxt(tmp_path / "signals.csv", delimiter=",", skiprows=1)
    assert table.shape == (601, len(header))
    m = json.loads((tmp_path / "metrics.json").read_text())
    # KDHDc: K^-1 F with K = diag(2e4, 2e4, 1e3) N/m and F = (100, 100, 100) N, by hand.
    np.testing.assert_allclose(m["final_displacement_mm"], [5.0, 5.0, 100.0], rtol=1e-3)
    assert (tmp_path / "plot.png").stat().st_size > 0
    # Measured x (FK of q) and the simulator's platform position agree to the closure fidelity.
    i, j = header.index("x_x_m"), header.index("xp_x_m")
    assert np.max(np.abs(table[:, i:i + 3] - table[:, j:j + 3])) < 1e-5


def test_console_script_help_and_bad_arguments():
    exe = [sys.executable, "-m", "kdhd_drake.app.cli"]
    out = subprocess.run(exe + ["--help"], capture_output=True, text=True)
    assert out.returncode == 0 and "reproduce" in out.stdout and "run" in out.stdout
    bad = subprocess.run(exe + ["reproduce", "--jobs", "zero"], capture_output=True, text=True)
    assert bad.returncode == 2
    assert len(bad.stderr.strip().splitlines()) == 1 and "--jobs" in bad.stderr and "Traceback" not in bad.stderr
