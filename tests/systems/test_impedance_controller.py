"""The controller system: timing, alignment of logs, and equivalence with the pure law."""


import numpy as np
import pytest
from helpers import first_motion_time

from kdhd_drake.core.control import ImpedanceControlLaw, Puu3Kinematics
from kdhd_drake.core.errors import ConfigError
from kdhd_drake.scenario import cases
from kdhd_drake.scenario.diagram import build_diagram
from kdhd_drake.scenario.resolve import controller_gains as gains_of
from kdhd_drake.scenario.run import simulate
from kdhd_drake.systems.impedance_controller import ImpedanceController

# The two plant kinds: SAP's discrete 1 ms step, and a continuous plant integrated by CENIC.
CENIC = {"plant_config.time_step": 0.0, "simulator_config.integration_scheme": "cenic",
         "simulator_config.accuracy": 1e-6, "simulator_config.max_step_size": 0.005}
PLANTS = {"discrete": {}, "cenic": CENIC}


@pytest.mark.parametrize("plant", list(PLANTS))
@pytest.mark.parametrize("law", ["KD", "KDHD", "KDHDc"])
def test_logged_effort_is_the_pure_law_replayed_on_logged_measurements(law, plant):
    # Independent path: feed the logged q(t_k), x_d(t_k) to a fresh pure-NumPy law sample by sample.
    s = cases.with_changes(cases.case_a("II", law, 0.5), PLANTS[plant], duration=1.0)
    sig = simulate(s)
    replay = ImpedanceControlLaw(gains_of(s.controller), Puu3Kinematics())
    history = np.zeros(replay.state_size)
    for k in range(len(sig.t)):
        history, out = replay.step(history, k > 0, sig["q"][k], sig["xd"][k])
        np.testing.assert_allclose(sig["tau"][k], out.tau, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(sig["efrac"][k], out.e_frac, rtol=1e-12, atol=1e-15)
    assert np.max(np.abs(sig["tau"])) > 5.0  # the run really moved




@pytest.mark.parametrize("plant", list(PLANTS))
def test_effort_of_sample_k_acts_from_t_k_and_delay_shifts_it_by_whole_samples(plant):
    for m, t in ((0, 0.0), (1, 0.005), (2, 0.010)):
        assert first_motion_time(dict(PLANTS[plant], **{"controller.actuation_delay_samples": m})) == pytest.approx(t)


def test_bad_delay_is_rejected():
    law = ImpedanceControlLaw(gains_of(cases.case_a().controller), Puu3Kinematics())
    with pytest.raises(ConfigError, match="actuation_delay_samples"):
        ImpedanceController(law, actuation_delay_samples=-1)


def test_controller_ports_are_named():
    h = build_diagram(cases.case_a())
    c = h.controller
    for name in ("q_measured", "x_desired"):
        assert c.HasInputPort(name)
    for name in ("actuation", "x_measured", "error", "error_dot", "error_frac"):
        assert c.HasOutputPort(name)


def test_measured_velocity_derivative_gives_the_same_steady_state_and_a_similar_transient():
    # x_dot = J_p^-1 q_dot instead of the backward difference: the same static stiffness, and at
    # Ts = 5 ms a transient that differs by about half a sample of phase.
    base = cases.case_a("I", "KD", 0.5)
    bd = simulate(cases.with_changes(base, duration=2.0))
    mv = simulate(cases.with_changes(base, duration=2.0, controller__derivative="measured_velocity"))
    assert np.max(np.abs(mv["x"] - bd["x"])) < 2e-3  # m, on a 0.1 m move
    assert np.max(np.abs(mv["x"] - bd["x"])) > 1e-6  # really another derivative
    b = cases.with_changes(cases.case_b("KDHDc"), controller__derivative="measured_velocity")
    sig = simulate(b)
    np.testing.assert_allclose(sig["x"][-1] - sig["xd"][-1], [0.005, 0.005, 0.1], rtol=1e-3)
