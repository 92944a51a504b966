"""Regression of the steady-state displacements of case studies B and C (Sections 5.3, 5.4).

Expected values are computed here from the gains on their own: KD and KDHDc give K^-1 F, KDHD
gives (K + W_{1/2}(n)/Ts^{1/2} HD)^-1 F (Section 2: the truncated filter's value for a constant).
"""

import dataclasses
import math

import numpy as np
import pytest
from conftest import SCENARIOS
from helpers import static_displacement_by_hand as _expected

from kdhd_drake.core.fractional import gl_weight_sum
from kdhd_drake.core.impedance import half_damping_from_psi
from kdhd_drake.scenario.files import load_scenario
from kdhd_drake.scenario.run import simulate


def _with(scenario, law, force=None, gravity=False):
    c = dataclasses.replace(scenario.controller, law=law)
    w = dataclasses.replace(scenario.wrench, force_W=force or scenario.wrench.force_W)
    return dataclasses.replace(scenario, controller=c, wrench=w, gravity=gravity)


@pytest.mark.parametrize("law", ["KD", "KDHD", "KDHDc"])
def test_case_b_steady_state(law):
    s = _with(load_scenario(SCENARIOS / "case_b.yaml"), law)
    sig = simulate(s)
    disp = sig["x"][-1] - sig["xd"][-1]
    expected = _expected(law, [2e4, 2e4, 1e3], np.eye(3), [100, 100, 100])
    np.testing.assert_allclose(disp, expected, rtol=1e-3)


C45 = math.sqrt(2) / 2


@pytest.mark.parametrize("force", [[100.0, 0.0, 100.0], [0.0, 100.0, 100.0]])
@pytest.mark.parametrize("law", ["KD", "KDHD", "KDHDc"])
def test_case_c_steady_state(law, force):
    s = _with(load_scenario(SCENARIOS / "case_c.yaml"), law, force)
    sig = simulate(s)
    disp = sig["x"][-1] - sig["xd"][-1]
    R = np.array([[C45, C45, 0], [-C45, C45, 0], [0, 0, 1]])
    expected = _expected(law, [1e3, 2e4, 2e4], R, force)
    np.testing.assert_allclose(disp, expected, rtol=1e-3)


@pytest.mark.parametrize("law", ["KD", "KDHD", "KDHDc"])
def test_gravity_on_and_compensated_gives_the_same_displacements(law):
    s = _with(load_scenario(SCENARIOS / "case_b.yaml"), law, gravity=True)
    sig = simulate(s)
    disp = sig["x"][-1] - sig["xd"][-1]
    expected = _expected(law, [2e4, 2e4, 1e3], np.eye(3), [100, 100, 100])
    np.testing.assert_allclose(disp, expected, rtol=1e-3)


def test_case_c_reading_that_fits_the_papers_discussion():
    # Paper: x_W displacement slightly larger than y_W, z_W much lower. Simulated with both printed
    # readings of the force: only F = [100, 0, 100] fits, and each run settles where K^-1 F says.
    R = np.array([[C45, C45, 0], [-C45, C45, 0], [0, 0, 1]])
    moved = {}
    for force in ([100.0, 0.0, 100.0], [0.0, 100.0, 100.0]):
        sig = simulate(_with(load_scenario(SCENARIOS / "case_c.yaml"), "KD", force))
        moved[force[0]] = sig["x"][-1] - sig["xd"][-1]
        np.testing.assert_allclose(moved[force[0]], _expected("KD", [1e3, 2e4, 2e4], R, force), rtol=1e-3)
    a, b = moved[100.0], moved[0.0]
    assert a[0] > a[1] > 0 and a[2] < 0.2 * a[1]
    assert not b[0] > b[1]


# Each discretisation with settings whose transients end well within the 3 s of cases B and C.
DISCRETIZATIONS = {
    "gl_long": {"controller.discretization.kind": "gl_long", "controller.n": 100},
    "oustaloup": {"controller.discretization.kind": "oustaloup", "controller.discretization.band_rad_s": [5.0, 300.0],
                  "controller.discretization.order": 3},
    "cfe_tustin": {"controller.discretization.kind": "cfe_tustin", "controller.discretization.order": 1},
    "cfe_al_alaoui": {"controller.discretization.kind": "cfe_al_alaoui", "controller.discretization.order": 3},
}


def _dc_closed_form(kind, alpha=0.5, Ts=0.005):
    """H(1) of each discretisation in closed form: W(100)/Ts^a; w_b^a (Tustin keeps s = 0 at z = 1);
    (2/Ts)^a (1 - a)/(1 + a) for the first-order Tustin CFE (Vinagre's (1 - a z^-1)/(1 + a z^-1))."""
    return {"gl_long": gl_weight_sum(alpha, 100) / Ts**alpha, "oustaloup": 5.0**alpha,
            "cfe_tustin": (2 / Ts) ** alpha * (1 - alpha) / (1 + alpha)}[kind]


@pytest.mark.parametrize("kind", list(DISCRETIZATIONS))
@pytest.mark.parametrize("case", ["B", "C"])
def test_kdhdc_restores_k_inverse_f_for_every_discretization(kind, case):
    from kdhd_drake.scenario.files import with_changes

    name, k_P, R, F = (("case_b.yaml", [2e4, 2e4, 1e3], np.eye(3), [100, 100, 100]) if case == "B" else
                       ("case_c.yaml", [1e3, 2e4, 2e4], np.array([[C45, C45, 0], [-C45, C45, 0], [0, 0, 1]]), [100, 0, 100]))
    s = with_changes(_with(load_scenario(SCENARIOS / name), "KDHDc"), DISCRETIZATIONS[kind])
    sig = simulate(s)
    np.testing.assert_allclose(sig["x"][-1] - sig["xd"][-1], _expected("KD", k_P, R, F), rtol=1e-3)


@pytest.mark.parametrize("kind", ["gl_long", "oustaloup", "cfe_tustin"])
def test_kdhd_is_stiffer_by_the_filters_own_dc_gain(kind):
    from kdhd_drake.scenario.files import with_changes

    s = with_changes(_with(load_scenario(SCENARIOS / "case_b.yaml"), "KDHD"), DISCRETIZATIONS[kind])
    sig = simulate(s)
    k_P = np.array([2e4, 2e4, 1e3])
    K = np.diag(k_P) + _dc_closed_form(kind) * np.diag(half_damping_from_psi(k_P, 5.0, 1.4266))
    np.testing.assert_allclose(sig["x"][-1] - sig["xd"][-1], np.linalg.solve(K, [100, 100, 100]), rtol=1e-3)
