"""Impedance laws and gains (eqs. 6, 8–11, 13, 14, 17, 21, 22, 24) against hand-derived values."""

import math

import numpy as np
import pytest

from kdhd_drake.core.errors import ConfigError
from kdhd_drake.core.fractional import GLDifferentiator, gl_weight_sum
from kdhd_drake.core.impedance import (
    TABLE2,
    check_rotation,
    check_spd,
    damping_from_zeta,
    half_damping_from_psi,
    impedance_wrench,
    make_gains,
    parallel_joint_effort,
    principal_to_world,
    serial_joint_effort,
)

C45 = math.sqrt(2) / 2
R45 = [[C45, C45, 0], [-C45, C45, 0], [0, 0, 1]]  # eq. 25


def test_principal_stiffness_rotated_45_degrees_by_hand():
    # R^T diag(k1, k2, k3) R with c = s = 1/sqrt(2): [[(k1+k2)/2, (k1-k2)/2, 0], [., (k1+k2)/2, 0], [0, 0, k3]]
    K = principal_to_world([1e3, 2e4, 2e4], R45)
    np.testing.assert_allclose(K, [[10500, -9500, 0], [-9500, 10500, 0], [0, 0, 2e4]], atol=1e-9)


def test_gains_from_zeta_and_psi_by_hand():
    # k = 1e3 N/m, m = 5 kg: d = 2 zeta sqrt(5000); hd = psi 1000^(3/4) 5^(1/4)
    assert damping_from_zeta(1e3, 5.0, 0.8) == pytest.approx(113.13708498984761, rel=1e-14)
    assert half_damping_from_psi(1e3, 5.0, 0.799) == pytest.approx(212.4659210829523, rel=1e-14)


def test_half_damping_is_dimensionally_consistent():
    # psi is nondimensional: hd [N s^(1/2)/m] must scale as k^(3/4) m^(1/4). Scaling time by a
    # factor lam (k -> k/lam^2 at fixed m) must scale hd by lam^(-3/2) ... i.e. hd/sqrt(s) ~ k.
    k, m, psi = 1e3, 5.0, 1.4266
    hd = half_damping_from_psi(k, m, psi)
    lam = 3.0
    assert half_damping_from_psi(k / lam**2, m, psi) == pytest.approx(hd * lam**-1.5, rel=1e-12)
    assert half_damping_from_psi(k, 2 * m, psi) == pytest.approx(hd * 2**0.25, rel=1e-12)


def test_table2_names():
    assert TABLE2["I"].zeta_kd == 0.8 and TABLE2["II"].psi_kdhd == 1.4266 and TABLE2["III"].zeta_kdhd == 0.48
    g = make_gains("KDHD", [1e3] * 3, comparison="II")
    np.testing.assert_allclose(np.diag(g.D), 2 * 0.45 * math.sqrt(5e3))
    np.testing.assert_allclose(np.diag(g.HD), 1.4266 * 1e3**0.75 * 5**0.25)
    assert np.all(make_gains("KD", [1e3] * 3, comparison="II").HD == 0)


@pytest.mark.parametrize("R, why", [
    ([[1, 0.1, 0], [0, 1, 0], [0, 0, 1]], "not orthonormal"),
    ([[1, 0, 0], [0, 1, 0], [0, 0, -1]], "a reflection"),
])
def test_rotation_is_checked(R, why):
    with pytest.raises(ConfigError, match="R_WP"):
        check_rotation(R)


def test_stiffness_must_be_symmetric_positive_definite():
    with pytest.raises(ConfigError, match="K .*symmetric"):
        check_spd([[1, 2, 0], [0, 1, 0], [0, 0, 1]], "K")
    with pytest.raises(ConfigError, match="K .*positive definite"):
        check_spd(np.diag([1.0, -1.0, 1.0]), "K")
    with pytest.raises(ConfigError, match=r"k_P\[1\]"):
        make_gains("KD", [1e3, 0.0, 1e3], comparison="I")
    with pytest.raises(ConfigError, match="zeta"):
        make_gains("KD", [1e3] * 3, comparison="", zeta=-0.1)
    with pytest.raises(ConfigError, match="psi"):
        make_gains("KDHD", [1e3] * 3, comparison="", zeta=0.5, psi=-1.0)
    with pytest.raises(ConfigError, match="mass"):
        make_gains("KD", [1e3] * 3, comparison="I", mass=0.0)


def _steady(law, R=R45):
    g = make_gains(law, [1e3, 2e4, 2e4], R, comparison="II")
    e = np.array([0.01, -0.02, 0.03])
    d = GLDifferentiator(0.5, g.n, g.Ts, dim=3)
    for _ in range(20):
        e_frac = d.push(e)
    return g, e, impedance_wrench(g, e, np.zeros(3), e_frac)


def test_compensated_law_gives_pure_stiffness_at_steady_state():
    g, e, f = _steady("KDHDc")
    np.testing.assert_allclose(f, g.K @ e, rtol=1e-12)


def test_uncompensated_law_adds_W_over_sqrt_Ts_HD():
    g, e, f = _steady("KDHD")
    np.testing.assert_allclose(f, (g.K + gl_weight_sum(0.5, 10) / math.sqrt(0.005) * g.HD) @ e, rtol=1e-12)
    g, e, f = _steady("KD")
    np.testing.assert_allclose(f, g.K @ e, rtol=1e-12)


def test_joint_effort_maps_preserve_power():
    rng = np.random.default_rng(1)
    J = rng.normal(size=(3, 3)) + 3 * np.eye(3)
    f = rng.normal(size=3)
    x_dot = rng.normal(size=3)
    # Parallel: q_dot = J_p x_dot; tau . q_dot = f . x_dot.
    tau = parallel_joint_effort(J, f)
    assert tau @ (J @ x_dot) == pytest.approx(f @ x_dot, rel=1e-12)
    # Serial: x_dot = J_s q_dot; tau . q_dot = f . x_dot.
    q_dot = rng.normal(size=3)
    tau = serial_joint_effort(J, f, tau_g=np.ones(3))
    assert (tau - 1) @ q_dot == pytest.approx(f @ (J @ q_dot), rel=1e-12)
