"""The task-space inertia Lambda of every robot against independent values (Pinocchio, a closed form
derived by hand, the 3-PUU's independently checked M_x), the tuning masses taken from it
(``controller.auto_mass``), and the linear analysis of an arm's sampled loop against its simulated
step response."""

import math

import numpy as np
import pytest
from conftest import SCENARIOS
from helpers import require_module

from kdhd_drake.app.frequency import measure_slowest_mode, rule_mode
from kdhd_drake.core.task_inertia import principal_inertia, task_space_inertia
from kdhd_drake.scenario.cases import arm_at_5_ms
from kdhd_drake.scenario.files import load_scenario, with_changes
from kdhd_drake.scenario.resolve import resolve


def test_the_pandas_lambda_is_pinocchios_at_five_configurations():
    pin = require_module("pinocchio")
    from kdhd_drake.robots.panda_model import urdf_path

    model = pin.buildModelFromUrdf(str(urdf_path()))
    data = model.createData()
    tool = model.getFrameId("panda_tool")
    s = arm_at_5_ms("arm_pose_step")
    robot = resolve(s).robot
    rng = np.random.default_rng(7)
    for _ in range(5):
        q0 = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]) + rng.uniform(-0.4, 0.4, 7)
        x = robot.kinematics.forward(q0)
        L = robot.inertia_at(x)
        q = robot.start_joint_positions(x)  # (the joint positions inertia_at used)
        J = pin.computeFrameJacobian(model, data, q, tool, pin.LOCAL_WORLD_ALIGNED)
        J = np.vstack([J[3:], J[:3]])  # Pinocchio's [v; w] to [w; v]
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        L_pin = np.linalg.inv(J @ np.linalg.solve(M, J.T))
        np.testing.assert_allclose(L, L_pin, rtol=0, atol=1e-9 * np.max(np.abs(L_pin)))


def test_the_scaras_lambda_is_the_hand_derived_one_at_a_pose():
    # The SCARA of models/scara.sdf at shoulder 0, elbow pi/2 (x = a1 + ..., y = a2), by hand: each
    # body's COM velocity and z angular velocity per joint rate (a planar chain, the quill and tool
    # on the tool point's vertical), M = sum m Jv^T Jv + I_zz Jw^T Jw, and the task Jacobian of
    # (x, y, z, yaw); Lambda = J^-T M J^-1.
    s = load_scenario(SCENARIOS / "scara_step.yaml")
    robot = resolve(s).robot
    a1, a2 = 0.35, 0.30
    t1, t2 = 0.0, math.pi / 2
    c1, s1, c12, s12 = math.cos(t1), math.sin(t1), math.cos(t1 + t2), math.sin(t1 + t2)

    def planar(r1, r2):  # velocity of a point at r1 along link 1 (r2 = None) or at a1 + r2 along link 2
        if r2 is None:
            return np.array([[-r1 * s1, 0, 0, 0], [r1 * c1, 0, 0, 0], [0, 0, 0, 0]])
        return np.array([[-a1 * s1 - r2 * s12, -r2 * s12, 0, 0], [a1 * c1 + r2 * c12, r2 * c12, 0, 0], [0, 0, 0, 0]])

    z = np.array([[0, 0, 1.0, 0]])
    bodies = [  # (mass, COM velocity Jacobian, I_zz, angular velocity Jacobian about z)
        (6.0, planar(0.175, None), 0.06125, np.array([1.0, 0, 0, 0])),
        (4.0, planar(None, 0.15), 0.03, np.array([1.0, 1.0, 0, 0])),
        (1.5, planar(None, a2) + z * 0 + np.vstack([np.zeros((2, 4)), z]), 0.0002, np.array([1.0, 1.0, 0, 0])),
        (1.0, planar(None, a2) + np.vstack([np.zeros((2, 4)), z]), 0.01, np.array([1.0, 1.0, 0, 1.0])),
    ]
    M = sum(m * Jv.T @ Jv + I * np.outer(Jw, Jw) for m, Jv, I, Jw in bodies)
    J = np.vstack([planar(None, a2)[:2], z, [[1.0, 1.0, 0, 1.0]]])
    expected = np.linalg.inv(J).T @ M @ np.linalg.inv(J)
    x = robot.kinematics.forward(np.array([t1, t2, 0.0, 0.0]))
    L = robot.inertia_at(x)
    np.testing.assert_allclose(np.angle(np.exp(1j * robot.start_joint_positions(x)[:2])), [t1, t2], atol=1e-9)
    np.testing.assert_allclose(L, expected, rtol=0, atol=1e-9 * np.max(np.abs(expected)))


def test_auto_mass_gives_the_3puus_known_platform_inertia_and_the_arms_lambda_diagonal():
    # The 3-PUU at its start: M_x = diag(7.219, 7.219, 12.5) kg (the closed form of the example
    # test, checked independently there); the Panda's masses are the diagonal of Lambda in W.
    r = resolve(with_changes(load_scenario(SCENARIOS / "case_a.yaml"), {"controller.auto_mass": True}))
    assert r.scenario.controller.mass_P == pytest.approx([7.219, 7.219, 12.5], abs=1e-3)
    assert r.tuning_inertia.off_diagonal < 1e-6
    s = arm_at_5_ms("arm_pose_step")
    r = resolve(with_changes(s, {"controller.auto_mass": True}))
    L = r.robot.inertia_at(r.reference.value(0.0).ravel())
    c = r.scenario.controller
    assert c.inertia_R + c.mass_P == pytest.approx(list(np.diag(L)), rel=1e-12)
    # The gains follow the rule with those masses: d = 2 zeta sqrt(k m) (eq. 17), zeta of comparison I.
    assert r.gains.D[3, 3] == pytest.approx(resolve(with_changes(s, {"controller.mass_P": c.mass_P})).gains.D[3, 3])
    # In turned principal frames, the masses are the diagonal of R Lambda R^T.
    th = math.radians(30)
    R = np.array([[math.cos(th), math.sin(th), 0], [-math.sin(th), math.cos(th), 0], [0, 0, 1]])
    turned = resolve(with_changes(s, {"controller.auto_mass": True, "controller.R_WP": R.tolist()}))
    assert turned.scenario.controller.mass_P == pytest.approx(list(np.diag(R @ L[3:, 3:] @ R.T)), rel=1e-12)
    # A turned rotational frame R_WR too (about x_W, another angle): the inertias are the diagonal of
    # R_WR Lambda_ww R_WR^T, the masses still those of R_WP.
    ph = math.radians(40)
    R_WR = np.array([[1, 0, 0], [0, math.cos(ph), math.sin(ph)], [0, -math.sin(ph), math.cos(ph)]])
    both = resolve(with_changes(s, {"controller.auto_mass": True, "controller.R_WP": R.tolist(), "controller.R_WR": R_WR.tolist()}))
    assert both.scenario.controller.inertia_R == pytest.approx(list(np.diag(R_WR @ L[:3, :3] @ R_WR.T)), rel=1e-12)
    assert both.scenario.controller.mass_P == pytest.approx(list(np.diag(R @ L[3:, 3:] @ R.T)), rel=1e-12)
    assert max(abs(a - b) for a, b in zip(both.scenario.controller.inertia_R, np.diag(L[:3, :3]))) > 1e-4  # (R_WR matters here)
    pi = principal_inertia(L, np.eye(6))
    assert pi.off_diagonal == pytest.approx(np.max(np.abs(L - np.diag(np.diag(L))) / np.sqrt(np.outer(np.diag(L), np.diag(L)))))


def test_task_space_inertia_of_a_square_robot_is_j_inverse_transpose_m_j_inverse():
    rng = np.random.default_rng(3)
    A = rng.normal(size=(4, 4))
    M = A @ A.T + 4 * np.eye(4)
    J = rng.normal(size=(4, 4))
    np.testing.assert_allclose(task_space_inertia(J, M), np.linalg.inv(J).T @ M @ np.linalg.inv(J), rtol=1e-10)


@pytest.mark.slow
@pytest.mark.parametrize("law", ["KD", "KDHD"])
def test_the_predicted_slowest_mode_of_the_panda_is_the_one_fitted_to_its_step_response(law):
    """The Panda at its ready pose: a step wrench along the slowest mode's shape (F = Lambda u, u
    its position part) excites mostly that mode; a damped cosine fitted to the displacement along u
    in the full Drake simulation gives its frequency and damping ratio, which the linearised
    sampled loop predicts to a few per cent."""
    m = measure_slowest_mode(with_changes(arm_at_5_ms("arm_pose_step"), {"controller.law": law, "duration": 4.0}))
    assert m["wn_fit"] == pytest.approx(m["wn"], rel=0.05)
    assert m["zeta_fit"] == pytest.approx(m["zeta"], rel=0.05)


def test_the_modal_design_damps_every_mode_of_a_coupled_mass_spring_at_zeta():
    # Lambda x'' + D x' + K x = 0 with D from modal_damping: every eigenvalue s of the quadratic
    # problem (the companion matrix, not the design's own modes) has -Re s / |s| = zeta, whatever
    # the coupling; with a diagonal Lambda, D and HD are eqs. 17, 21, 22 axis by axis.
    from kdhd_drake.core.impedance import modal_damping

    rng = np.random.default_rng(7)
    A = rng.normal(size=(6, 6))
    Lambda = A @ A.T + 0.5 * np.eye(6)
    B = rng.normal(size=(6, 6))
    K = B @ B.T + np.eye(6)
    D, HD = modal_damping(K, Lambda, 0.46, 0.8, alpha=0.5)
    C = np.block([[np.zeros((6, 6)), np.eye(6)], [-np.linalg.solve(Lambda, K), -np.linalg.solve(Lambda, D)]])
    s = np.linalg.eigvals(C)
    np.testing.assert_allclose(-s.real / np.abs(s), 0.46, rtol=1e-9)
    m, k = np.array([2.0, 5.0, 0.3]), np.array([500.0, 2e4, 40.0])
    D, HD = modal_damping(np.diag(k), np.diag(m), 0.46, 0.8, alpha=0.5)
    np.testing.assert_allclose(np.diag(D), 2 * 0.46 * np.sqrt(k * m), rtol=1e-12)
    np.testing.assert_allclose(np.diag(HD), 0.8 * k**0.75 * m**0.25, rtol=1e-12)
    assert np.max(np.abs(D - np.diag(np.diag(D)))) < 1e-9 * np.max(D)


@pytest.mark.parametrize("alpha", [0.3, 0.7, 1.4])
def test_the_modal_half_damping_of_any_order_is_eq_22_axis_by_axis_on_a_diagonal_lambda(alpha):
    """hd_i = psi k_i^(1 - alpha/2) m_i^(alpha/2) (eq. 22 of the tuning rule, at an order other
    than the paper's 1/2), from the core function and from a scenario with damping_design: modal."""
    from kdhd_drake.core.impedance import modal_damping, table2_ratios

    m, k = np.array([2.0, 5.0, 0.3]), np.array([500.0, 2e4, 40.0])
    _, HD = modal_damping(np.diag(k), np.diag(m), 0.46, 0.8, alpha=alpha)
    np.testing.assert_allclose(np.diag(HD), 0.8 * k ** (1 - alpha / 2) * m ** (alpha / 2), rtol=1e-12)
    s = with_changes(load_scenario(SCENARIOS / "case_a.yaml"), {"controller.law": "KDHD", "controller.alpha": alpha,
                                                                "controller.damping_design": "modal"})
    c = s.controller
    r = resolve(s)
    _, psi = table2_ratios("KDHD", c.comparison)
    k_P, m_P = np.array(c.k_P), np.array(c.mass_P or [c.mass] * 3)
    assert not c.R_WP and c.principal_rotation_z_deg == 0.0  # (case A's principal frame is W's)
    np.testing.assert_allclose(np.diag(r.gains.HD), psi * k_P ** (1 - alpha / 2) * m_P ** (alpha / 2), rtol=1e-9)


def test_the_modal_design_on_the_masses_diagonal_is_the_principal_one_and_refuses_explicit_dampings():
    s = with_changes(arm_at_5_ms("arm_pose_step"), {"controller.law": "KDHD"})
    principal, modal = resolve(s).gains, resolve(with_changes(s, {"controller.damping_design": "modal"})).gains
    for name in ("D", "HD", "K_effective"):
        np.testing.assert_allclose(getattr(modal, name), getattr(principal, name), rtol=1e-9, atol=1e-9 * np.max(getattr(principal, name)))
    from kdhd_drake.core.errors import ConfigError

    with pytest.raises(ConfigError, match="damping_design"):
        resolve(with_changes(s, {"controller.damping_design": "modal", "controller.comparison": "", "controller.d_P": [1.0] * 3,
                                 "controller.hd_P": [1.0] * 3, "controller.d_R": [1.0] * 3, "controller.hd_R": [1.0] * 3}))
    with pytest.raises(ConfigError, match="damping_design"):
        resolve(with_changes(s, {"controller.damping_design": "diagonal"}))


SOFT = {"controller.k_R": [35.0, 35.0, 20.0]}  # (the case: rotations softer than the shipped ones)


@pytest.mark.slow
@pytest.mark.parametrize("law", ["KD", "KDHD", "KDHDc"])
def test_with_auto_mass_and_the_modal_design_the_panda_settles_as_the_rule_says(law):
    """The issue's case (the Panda at its ready pose, k_R = (35, 35, 20) N m/rad, comparison I)
    with ``auto_mass`` and ``damping_design: modal``: the damping ratio fitted to the simulated step
    response along the slowest mode is within 20 % of the rule's for that mode (Table 2's design
    applied to one axis of the mode's stiffness)."""
    import scipy.linalg

    s = with_changes(arm_at_5_ms("arm_pose_step"), {
        **SOFT, "controller.law": law, "controller.auto_mass": True, "controller.damping_design": "modal", "duration": 6.0})
    r = resolve(s)
    lam = scipy.linalg.eigh(r.gains.K, r.tuning_Lambda_W, eigvals_only=True)
    wn_rule, zeta_rule = rule_mode(r, float(np.min(lam)))
    m = measure_slowest_mode(s)
    assert m["zeta_fit"] == pytest.approx(zeta_rule, rel=0.2)
    assert m["wn_fit"] == pytest.approx(wn_rule, rel=0.2)
