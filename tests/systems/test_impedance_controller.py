"""The controller system: timing, alignment of logs, and equivalence with the pure law."""


import numpy as np
import pytest
from helpers import first_motion_time

from kdhd_drake.core.control import ImpedanceControlLaw
from kdhd_drake.core.errors import ConfigError
from kdhd_drake.core.puu3_kinematics import Puu3Kinematics
from kdhd_drake.scenario import cases
from kdhd_drake.scenario.diagram import build_diagram
from kdhd_drake.scenario.gains import controller_gains as gains_of
from kdhd_drake.scenario.run import simulate
from kdhd_drake.systems.impedance_controller import ImpedanceController

# The two plant kinds: SAP's discrete 1 ms step, and a continuous plant integrated by CENIC.
CENIC = {"plant_config.time_step": 0.0, "simulator_config.integration_scheme": "cenic",
         "simulator_config.accuracy": 1e-6, "simulator_config.max_step_size": 0.005}
PLANTS = {"discrete": {}, "cenic": CENIC}


# Table 2, comparison II, as printed in the paper: (zeta of KD), (zeta, psi of KDHD).
ZETA_KD, ZETA_KDHD, PSI = 1.0, 0.45, 1.4266


def _jacobian_by_finite_differences(x):
    """J_p = dq/dx from central differences of the closed-form inverse kinematics (eq. 7)."""
    from kdhd_drake.core.puu3_kinematics import inverse_kinematics

    eps = 1e-7
    return np.column_stack([(inverse_kinematics(x + eps * d) - inverse_kinematics(x - eps * d)) / (2 * eps)
                            for d in np.eye(3)])


@pytest.mark.parametrize("plant", list(PLANTS))
@pytest.mark.parametrize("law", ["KD", "KDHD", "KDHDc"])
def test_logged_effort_is_the_law_computed_by_hand_on_logged_measurements(law, plant):
    # Independent of the code's law: tau_k = J_p^-T (K' e_k + D (e_k - e_{k-1})/Ts + HD sum_j w_j e_{k-j}/Ts^(1/2))
    # with the gains from Table 2 and eqs. 17, 21, 22 (k = 1e3 N/m, m = 5 kg, isotropic), the GL
    # weights from their recurrence w_j = w_{j-1} (1 - 3/2 / j), the history before t = 0 filled with
    # e_0 (history_start "first_sample"), K' = K - W/Ts^(1/2) HD for KDHDc (eq. 24), and J_p from
    # finite differences of the inverse kinematics at the logged x (itself checked against q).
    from kdhd_drake.core.puu3_kinematics import inverse_kinematics

    s = cases.with_changes(cases.case_a("II", law, 0.5), PLANTS[plant], duration=1.0)
    sig = simulate(s)
    k, m, Ts, n = 1e3, 5.0, 0.005, 10
    zeta, psi = (ZETA_KD, 0.0) if law == "KD" else (ZETA_KDHD, PSI)
    d, hd = 2 * zeta * np.sqrt(k * m), psi * k ** 0.75 * m ** 0.25
    w = [1.0]
    for j in range(1, n + 1):
        w.append(w[-1] * (1 - 1.5 / j))
    k_law = k - sum(w) / np.sqrt(Ts) * hd if law == "KDHDc" else k
    e = sig["xd"] - sig["x"]
    for i in range(len(sig.t)):
        np.testing.assert_allclose(inverse_kinematics(sig["x"][i]), sig["q"][i], atol=1e-12)
        past = [e[max(i - j, 0)] for j in range(n + 1)]
        e_frac = sum(wj * ej for wj, ej in zip(w, past)) / np.sqrt(Ts)
        f = k_law * e[i] + d * (e[i] - e[max(i - 1, 0)]) / Ts + hd * e_frac
        tau = np.linalg.solve(_jacobian_by_finite_differences(sig["x"][i]).T, f)
        np.testing.assert_allclose(sig["tau"][i], tau, rtol=1e-6, atol=1e-6)
        np.testing.assert_allclose(sig["efrac"][i], e_frac, rtol=1e-9, atol=1e-12)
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
    law = ImpedanceControlLaw(gains_of(cases.case_a().controller), Puu3Kinematics())
    for name in ("q_measured", "x_desired"):  # (a user's diagram; a scenario's reads the plant state: test_one_port_read)
        assert ImpedanceController(law).HasInputPort(name)
    c = build_diagram(cases.case_a()).controller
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
