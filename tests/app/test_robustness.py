"""Bad input, unhealthy simulations, safe outputs and determinism."""

import subprocess
import sys

import pytest
from conftest import SCENARIOS
from helpers import signals_digest, with_blocks

from kdhd_drake.app.cli import main
from kdhd_drake.core.errors import ConfigError, SimulationHealthError, WorkspaceError
from kdhd_drake.scenario import cases
from kdhd_drake.scenario.files import load_scenario, load_scenario_text
from kdhd_drake.scenario.resolve import resolve as validate
from kdhd_drake.scenario.run import simulate

BASE = (SCENARIOS / "case_b.yaml").read_text()


def _yaml(extra):
    """case_b.yaml with one of its top-level blocks replaced, e.g. 'controller: {k_P: [...]}'."""
    return load_scenario_text(with_blocks(BASE, extra))


BAD = [
    # (YAML appended to case_b.yaml, error type, text the message must contain)
    ("controller: {law: KDHDc, k_P: [2.0e4, -1.0, 1.0e3], comparison: II}", ConfigError, "controller.k_P[1] = -1.0"),
    ("controller: {law: KDHDc, k_P: [2.0e4, 2.0e4, 1.0e3], comparison: II, mass: 0.0}", ConfigError, "controller.mass = 0.0"),
    ("controller: {law: KD, k_P: [2.0e4, 2.0e4, 1.0e3], comparison: '', zeta: -0.5}", ConfigError, "controller.zeta = -0.5"),
    ("controller: {law: KDHD, k_P: [2.0e4, 2.0e4, 1.0e3], comparison: '', zeta: 0.5, psi: -1.0}", ConfigError, "controller.psi = -1.0"),
    ("controller: {law: KD, comparison: I, R_WP: [[1, 0, 0], [0, 2, 0], [0, 0, 1]]}", ConfigError, "controller.R_WP"),
    ("controller: {law: KD, comparison: I, R_WP: [[1, 0, 0], [0, 1, 0], [0, 0, -1]]}", ConfigError, "det"),
    ("controller: {law: KDHD, comparison: I, alpha: 0.0}", ConfigError, "controller.alpha = 0.0"),
    ("controller: {law: KDHD, comparison: I, n: 0}", ConfigError, "controller.n = 0"),
    ("controller: {law: KDHD, comparison: I, alpha: 2.0}", ConfigError, "controller.alpha = 2.0: expected a differentiation order in (0, 2)"),
    ("controller: {law: KDHD, comparison: I, discretization: {kind: taylor}}", ConfigError, "controller.discretization.kind = 'taylor'"),
    ("controller: {law: KDHD, comparison: I, discretization: {kind: oustaloup, band_rad_s: [1.0, 1000.0]}}", ConfigError,
     "controller.discretization.band_rad_s"),
    ("controller: {law: KDHD, comparison: I, n: 20000, discretization: {kind: gl_long}}", ConfigError, "controller.n = 20000"),
    ("controller: {law: KDHD, comparison: I, Ts: -0.005}", ConfigError, "controller.Ts = -0.005"),
    ("controller: {law: KDHD, comparison: VII}", ConfigError, "controller.comparison = 'VII'"),
    ("controller: {law: PID, comparison: I}", ConfigError, "controller.law = 'PID'"),
    ("plant_config: {time_step: 0.003}", ConfigError, "plant_config.time_step = 0.003: expected a step that divides"),
    ("plant_config: {time_step: 0.01}", ConfigError, "plant_config.time_step = 0.01: expected a step no larger"),
    ("plant_config: {time_step: -0.001}", ConfigError, "plant_config.time_step = -0.001"),
    # time_step 0 is a continuous plant, which needs CENIC (tests/scenario/test_convergence.py).
    ("plant_config: {time_step: 0.0}", ConfigError, "simulator_config.integration_scheme = 'runge_kutta3'"),
    ("robot: !Puu3 {leg_inertia: hollow_tube}", ConfigError, "robot.leg_inertia = 'hollow_tube'"),
    ("trajectory: {kind: constant, start_W: [0.5, 0.0, -0.35]}", WorkspaceError, "t = 0 s"),
    ("trajectory: {kind: trapezoid, start_W: [0.0, 0.0, -0.35], displacement_W: [0.3, 0.0, 0.0], t_ramp: 1.0}",
     # By hand: leg 1 (u_1 at 240°) exceeds l cos 5° = 0.4981 m of reach for x > 0.2979 m, which the
     # 0.3 m/s ramp passes at t = 0.993 s: the first sample past it is t = 0.995 s.
     WorkspaceError, "reference trajectory at t = 0.995 s"),
    ("trajectory: {kind: wiggle}", ConfigError, "trajectory.kind = 'wiggle'"),
    ("wrench: {force_W: [1.0, 2.0]}", ConfigError, "wrench.force_W"),
    ("health: {max_closure_m: 0.0}", ConfigError, "health.max_closure_m = 0.0"),
]


@pytest.mark.parametrize("extra, error, text", BAD)
def test_bad_input_names_the_parameter_value_and_expectation(extra, error, text):
    with pytest.raises(error) as info:
        validate(_yaml(extra))
    assert text in str(info.value)
    if error is ConfigError:
        assert "expected" in str(info.value)


@pytest.mark.parametrize("extra, text", [
    ("duration: .nan", "duration = nan"),
    ("wrench: {force_W: [100.0, .inf, 0.0]}", "wrench.force_W[1] = inf"),
    ("controller: {lw: KD}", "unknown key 'controller.lw'; did you mean controller.law?"),
    ("controller: {n: 1.5}", "controller.n = 1.5: expected a whole number"),
    ("plant_config: {time_step: fast}", "plant_config.time_step = 'fast': expected a number"),
])
def test_bad_yaml_names_the_key(extra, text):
    with pytest.raises(ConfigError) as info:
        _yaml(extra)
    assert text in str(info.value)


# A first-time user's mistakes (each in a file of its own): the message names the file, the line and
# column, the dotted key (with its section), the value and what was expected.
FILE_MISTAKES = [
    ("controller:\n  law: KD\n  Ts: 5ms\n", "line 3, column 7: controller.Ts = '5ms': expected a number"),
    ("controller:\n  n: ten\n", "line 2, column 6: controller.n = 'ten': expected a whole number"),
    ("name: x\ncontroller:\n  comparisn: I\n",
     "line 3, column 3: unknown key 'controller.comparisn'; did you mean controller.comparison?"),
    ("controller:\n  k_P: [1.0e3, 1.0e3\n", "line 3, column 1: not valid YAML: expected ',' or ']'"),
    ("robt: puu3\n", "line 1, column 1: unknown key 'robt'; did you mean robot?"),
    ("environment:\n  - {name: wall, stifness: 1.0e5}\n",
     "line 2, column 18: unknown key 'environment[0].stifness'; did you mean environment[0].stiffness?"),
    ("trajectory:\n  start_W: 0.3\n", "line 2, column 12: trajectory.start_W = 0.3: expected a list of numbers"),
    ("plant_config:\n  time_stp: 0.001\n", "line 2, column 3: unknown key 'plant_config.time_stp'; did you mean plant_config.time_step?"),
    ("controller:\n  law: [KD]\n", "line 2, column 8: controller.law = '[KD]': expected a string"),
    ("gravity: maybe\n", "line 1, column 10: gravity = 'maybe': expected true or false"),
    ("robot: !Puu3\n  model: panda.urdf\n", "line 2, column 3: unknown key 'robot.model'; one of the keys of robot (!Puu3): leg_inertia"),
    ("robot: !Serial\n  leg_inertia: point_mass\n",
     "line 2, column 3: unknown key 'robot.leg_inertia'; did you mean robot.reflected_inertia? one of the keys of robot (!Serial)"),
    ("robot: !Scara {}\n", "line 1, column 8: robot: unknown variant !Scara; expected one of !Puu3, !Serial, !Stewart"),
]


@pytest.mark.parametrize("text, message", FILE_MISTAKES)
def test_a_mistake_in_a_scenario_file_names_the_file_line_key_value_and_expectation(tmp_path, capsys, text, message):
    path = tmp_path / "mine.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError) as info:
        load_scenario(path)
    assert f"{path}, {message}" in str(info.value)
    out = tmp_path / "never"
    assert main(["run", str(path), "--out", str(out)]) == 2
    assert message in capsys.readouterr().err
    assert not out.exists()  # a refused scenario leaves no empty output folder


def test_a_scenario_that_fails_resolving_leaves_no_output_folder(tmp_path):
    path = tmp_path / "far.yaml"
    path.write_text("trajectory: {kind: constant, start_W: [0.5, 0.0, -0.35]}\n")
    assert main(["run", str(path), "--out", str(tmp_path / "out" / "deep")]) == 2
    assert not (tmp_path / "out").exists()


def test_good_numbers_in_every_spelling_load():
    # YAML 1.1 reads 1e3 as a string; Drake reads it as a number, and so does the check.
    s = load_scenario_text("controller: {k_P: [1e3, 2.0e3, 3000], Ts: 5e-3, n: 10, zeta: null}\n")
    assert s.controller.k_P == [1000.0, 2000.0, 3000.0] and s.controller.Ts == 0.005


def test_missing_file_and_unwritable_folder(tmp_path):
    with pytest.raises(ConfigError, match="nope.yaml"):
        load_scenario(tmp_path / "nope.yaml")
    blocker = tmp_path / "a_file"
    blocker.write_text("x")
    # The CLI checks the output folder before simulating: one line, exit code 2.
    assert main(["run", str(SCENARIOS / "case_b.yaml"), "--out", str(blocker / "sub")]) == 2


def test_cli_bad_input_is_one_line_and_exit_2(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text(BASE + "\nplant_config: {time_step: 0.003}\n")
    out = subprocess.run([sys.executable, "-m", "kdhd_drake.app.cli", "run", str(bad), "--out", str(tmp_path / "o")],
                         capture_output=True, text=True)
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and "plant_config.time_step = 0.003" in lines[0] and "Traceback" not in out.stderr
    assert not (tmp_path / "o" / "signals.csv").exists()


def test_unhealthy_simulation_stops_with_what_when_how_much():
    # A huge stiffness with a 5 ms plant step: the discrete loop goes unstable within a few samples.
    s = cases.with_changes(cases.case_a("I", "KD", 0.5, k=1e6), plant_config__time_step=0.005, duration=2.0)
    with pytest.raises(SimulationHealthError) as info:
        simulate(s)
    msg = str(info.value)
    assert "t = 0.0" in msg and ("loop-closure error" in msg or "no valid pose" in msg)


def test_cli_unhealthy_is_exit_3(tmp_path):
    bad = tmp_path / "stiff.yaml"
    bad.write_text(BASE.replace("k_P: [2.0e4, 2.0e4, 1.0e3]", "k_P: [1.0e6, 1.0e6, 1.0e6]")
                   + "\nplant_config: {time_step: 0.005}\n")
    out = subprocess.run([sys.executable, "-m", "kdhd_drake.app.cli", "run", str(bad), "--out", str(tmp_path / "o")],
                         capture_output=True, text=True)
    assert out.returncode == 3, out.stderr
    assert "simulation stopped" in out.stderr and "Traceback" not in out.stderr
    assert not list((tmp_path / "o").glob("*.csv"))


def test_interrupted_reproduce_leaves_the_old_results(tmp_path, monkeypatch):
    import kdhd_drake.app.reproduce as R

    out = tmp_path / "results"
    out.mkdir()
    (out / R.MARKER).write_text("old")
    (out / "table3.csv").write_text("old results")

    def boom(stage, *a, **k):
        (stage / "table3.csv").write_text("half")
        raise KeyboardInterrupt

    monkeypatch.setattr(R, "_reproduce_into", boom)
    with pytest.raises(KeyboardInterrupt):
        R.reproduce(out, progress=False)
    assert (out / "table3.csv").read_text() == "old results"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results"]


DIGEST_SCRIPT = """
import hashlib, numpy as np
from kdhd_drake.scenario import cases
from kdhd_drake.scenario.run import simulate
sig = simulate(cases.with_changes(cases.case_b("KDHD"), duration=0.5))
print(hashlib.sha256(np.ascontiguousarray(sig.columns()[1]).tobytes()).hexdigest())
"""


def test_same_scenario_gives_bit_identical_signals_in_one_and_two_processes():
    s = cases.with_changes(cases.case_b("KDHD"), duration=0.5)
    a, b = signals_digest(simulate(s)), signals_digest(simulate(s))
    assert a == b
    other = subprocess.run([sys.executable, "-c", DIGEST_SCRIPT], capture_output=True, text=True, check=True)
    assert other.stdout.strip() == a
