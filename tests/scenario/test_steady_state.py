"""Regression of the steady-state displacements of case studies B and C (Sections 5.3, 5.4).

Expected values are computed here from the gains on their own: KD and KDHDc give K^-1 F, KDHD
gives (K + W_{1/2}(n)/Ts^{1/2} HD)^-1 F (Section 2: the truncated filter's value for a constant).
"""

import dataclasses
import math

import numpy as np
import pytest
from conftest import SCENARIOS

from kdhd_drake.core.fractional import gl_weight_sum
from kdhd_drake.core.impedance import half_damping_from_psi, principal_to_world
from kdhd_drake.scenario.run import simulate
from kdhd_drake.scenario.schema import load_scenario


def _expected(law, k_P, R_WP, F, n=10, Ts=0.005, m=5.0, psi=1.4266):
    K = principal_to_world(k_P, R_WP)
    if law == "KDHD":
        HD = principal_to_world(half_damping_from_psi(np.asarray(k_P), m, psi), R_WP)
        K = K + gl_weight_sum(0.5, n) / math.sqrt(Ts) * HD
    return np.linalg.solve(K, F)


def _with(scenario, law, force=None, gravity=False):
    c = dataclasses.replace(scenario.controller, law=law)
    w = dataclasses.replace(scenario.wrench, force_W=force or scenario.wrench.force_W)
    p = dataclasses.replace(scenario.plant, gravity=gravity)
    return dataclasses.replace(scenario, controller=c, wrench=w, plant=p)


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
    # Paper: x_W displacement slightly larger than y_W, z_W much lower. Only F = [100, 0, 100] fits.
    R = np.array([[C45, C45, 0], [-C45, C45, 0], [0, 0, 1]])
    a = _expected("KD", [1e3, 2e4, 2e4], R, [100, 0, 100])
    b = _expected("KD", [1e3, 2e4, 2e4], R, [0, 100, 100])
    assert a[0] > a[1] > 0 and a[2] < 0.2 * a[1]
    assert not b[0] > b[1]
