"""The shipped scenario files load, agree with the case-study definitions, and run from the CLI."""

import json
import subprocess
import sys

import numpy as np
import pytest

from kdhd_drake import cases
from kdhd_drake.cli import main
from kdhd_drake.scenario import load_scenario

from conftest import SCENARIOS


@pytest.mark.parametrize("name, expected", [
    ("case_a.yaml", cases.case_a("I", "KDHD", 0.5)),
    ("case_b.yaml", cases.case_b("KDHDc")),
    ("case_c.yaml", cases.case_c("KDHDc", "discussion")),
])
def test_yaml_matches_the_case_definition(name, expected):
    s = load_scenario(SCENARIOS / name)
    for part in ("plant", "controller", "trajectory", "wrench"):
        assert getattr(s, part) == getattr(expected, part), part
    assert s.end_time == expected.end_time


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
    np.testing.assert_allclose(m["final_displacement_mm"], m["static_displacement_expected_mm"], rtol=1e-3)
    assert (tmp_path / "plot.png").stat().st_size > 0
    # Measured x (FK of q) and the simulator's platform position agree to the closure fidelity.
    i, j = header.index("x_x_m"), header.index("xp_x_m")
    assert np.max(np.abs(table[:, i:i + 3] - table[:, j:j + 3])) < 1e-5


def test_console_script_help_and_bad_arguments():
    exe = [sys.executable, "-m", "kdhd_drake.cli"]
    out = subprocess.run(exe + ["--help"], capture_output=True, text=True)
    assert out.returncode == 0 and "reproduce" in out.stdout and "run" in out.stdout
    bad = subprocess.run(exe + ["reproduce", "--jobs", "zero"], capture_output=True, text=True)
    assert bad.returncode == 2
    assert len(bad.stderr.strip().splitlines()) == 1 and "--jobs" in bad.stderr and "Traceback" not in bad.stderr
