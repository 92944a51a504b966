"""The plant's discretisation error: first order in the plant step, removed by extrapolation; and
the error-controlled continuous plant (CENIC) against the analytic steady states."""

import json
import math

import numpy as np
import pytest
from conftest import SCENARIOS
from test_steady_state import _expected

from kdhd_drake.app.cli import main
from kdhd_drake.core.errors import ConfigError
from kdhd_drake.core.extrapolation import observed_order, richardson_first_order
from kdhd_drake.core.metrics import integral_absolute_error, total_effort
from kdhd_drake.scenario import cases
from kdhd_drake.scenario.files import load_scenario, with_changes
from kdhd_drake.scenario.resolve import resolve
from kdhd_drake.scenario.run import simulate


def _first_second_of_case_a(h):
    s = with_changes(cases.case_a("I", "KDHD", 0.5), {"plant_config.time_step": h, "duration": 1.0})
    sig = simulate(s)
    return np.array([total_effort(sig.t, sig["tau"]), *integral_absolute_error(sig.t, sig["e"])])


@pytest.fixture(scope="module")
def metrics_by_step():
    return {h: _first_second_of_case_a(h) for h in (1e-3, 5e-4, 2.5e-4, 2e-4, 1e-4)}


def test_effort_and_iae_converge_at_first_order_in_the_plant_step(metrics_by_step):
    m = metrics_by_step
    p = observed_order(m[1e-3], m[5e-4], m[2.5e-4])  # E_tot, IAE_x, IAE_y, IAE_z
    np.testing.assert_allclose(p, 1.0, atol=0.2)
    # Of one sign: every halving of h moves each metric the same way.
    assert np.all(np.sign(m[5e-4] - m[1e-3]) == np.sign(m[2.5e-4] - m[5e-4]))


def test_extrapolations_from_coarse_and_fine_steps_agree(metrics_by_step):
    m = metrics_by_step
    coarse, err = richardson_first_order(m[1e-3], m[5e-4])
    fine, _ = richardson_first_order(m[2e-4], m[1e-4])
    np.testing.assert_allclose(coarse, fine, rtol=5e-4)
    # Without extrapolation the 1 ms values are off by far more (E_tot by about 1%). The error
    # estimate |m(h/2) - m(h)| is the distance of m(h/2) from the limit (first order: c h/2), half
    # that of m(h), and the extrapolated value is much closer than either.
    assert abs(m[1e-3][0] / fine[0] - 1) > 5e-3
    np.testing.assert_allclose(np.abs(m[5e-4] - fine), err, rtol=0.15)
    np.testing.assert_allclose(np.abs(m[1e-3] - fine), 2 * err, rtol=0.15)
    assert np.all(np.abs(coarse - fine) < 0.05 * err)


def _cenic(s, accuracy=1e-6):
    return with_changes(s, {"plant_config.time_step": 0.0, "simulator_config.integration_scheme": "cenic",
                            "simulator_config.accuracy": accuracy, "simulator_config.max_step_size": s.controller.Ts})


C45 = math.sqrt(2) / 2


@pytest.mark.parametrize("case", ["B", "C"])
@pytest.mark.parametrize("law", ["KD", "KDHD", "KDHDc"])
def test_cenic_settles_at_the_analytic_steady_states(case, law):
    if case == "B":
        s, k_P, R, F = cases.case_b(law), [2e4, 2e4, 1e3], np.eye(3), [100.0, 100.0, 100.0]
    else:
        s, k_P, R, F = cases.case_c(law), [1e3, 2e4, 2e4], np.array([[C45, C45, 0], [-C45, C45, 0], [0, 0, 1]]), \
            [100.0, 0.0, 100.0]
    sig = simulate(_cenic(s))
    np.testing.assert_allclose(sig["x"][-1] - sig["xd"][-1], _expected(law, k_P, R, F), rtol=1e-4)
    assert np.max(sig["closure"]) < 1e-6  # the same loop closures, on a continuous plant


@pytest.mark.parametrize("changes, key", [
    ({"plant_config.time_step": 0.0}, "simulator_config.integration_scheme"),
    ({"plant_config.time_step": 0.0, "simulator_config.integration_scheme": "cenic", "simulator_config.accuracy": 1e-3},
     "simulator_config.accuracy"),
    ({"plant_config.time_step": 0.0, "simulator_config.integration_scheme": "cenic", "simulator_config.accuracy": 1e-6,
      "simulator_config.max_step_size": 0.01}, "simulator_config.max_step_size"),
    ({"plant_config.time_step": -1e-3}, "plant_config.time_step"),
])
def test_continuous_plant_settings_are_checked(changes, key):
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        resolve(with_changes(load_scenario(SCENARIOS / "case_b.yaml"), changes))


def test_cli_extrapolate_reports_each_metric_at_the_limit(tmp_path, capsys):
    short = tmp_path / "a.yaml"
    short.write_text((SCENARIOS / "case_a.yaml").read_text() + "\nduration: 1.0\n")
    assert main(["run", str(short), "--out", str(tmp_path / "o"), "--extrapolate"]) == 0
    ex = json.loads((tmp_path / "o" / "metrics.json").read_text())["extrapolated"]["metrics"]
    m1, m2 = _first_second_of_case_a(1e-3), _first_second_of_case_a(5e-4)  # the same runs, made here
    assert ex["E_tot_N2s"]["limit"] == pytest.approx(2 * m2[0] - m1[0], rel=1e-12)
    assert ex["E_tot_N2s"]["error"] == pytest.approx(abs(m2[0] - m1[0]), rel=1e-12)
    assert ex["table3.ts_x_s"]["extrapolated"] is False  # a threshold crossing: its spread only
    assert "E_tot_N2s" in capsys.readouterr().out
