"""The 7-DOF Panda under pose impedance: its model against a second dynamics library (Pinocchio),
static rotations and poses against K_static^-1 W, the null space against its linear statics, and
health and bad input."""

import math

import numpy as np
import pytest
from conftest import SCENARIOS
from helpers import require_module
from scipy.spatial.transform import Rotation

from kdhd_drake.core.errors import ConfigError, SimulationHealthError, WorkspaceError
from kdhd_drake.robots.panda_model import URDF_NAME, urdf_path, urdf_text
from kdhd_drake.scenario.cases import arm_at_5_ms
from kdhd_drake.scenario.files import with_changes
from kdhd_drake.scenario.resolve import resolve
from kdhd_drake.scenario.run import simulate

TS, N_GL = 0.005, 10
W_GL = math.gamma(N_GL + 0.5) / (math.gamma(0.5) * math.gamma(N_GL + 1))  # W_1/2(10), closed form
PSI_I = 0.7990  # Table 2, comparison I (KDHD)


def _base(**changes):
    return arm_at_5_ms("arm_pose_step", changes)


def _k_static(law, k, m):
    """KD and KDHDc: k; KDHD: k + W_1/2(n)/Ts^1/2 hd, hd = psi k^3/4 m^1/4 (eq. 22)."""
    return k + W_GL / math.sqrt(TS) * PSI_I * k ** 0.75 * m ** 0.25 if law == "KDHD" else k


def _rotation_from_reference(sig):
    """The measured orientation relative to the reference at the last sample, as a rotation vector
    (SciPy; quaternions w, x, y, z in the logged poses)."""
    q, q_d = sig["x"][-1, :4], sig["xd"][-1, :4]
    R = Rotation.from_quat([q[1], q[2], q[3], q[0]])
    R_d = Rotation.from_quat([q_d[1], q_d[2], q_d[3], q_d[0]])
    return (R * R_d.inv()).as_rotvec()


def test_model_file_is_what_the_generator_writes():
    assert urdf_path().read_text() == urdf_text(), "run `kdhd-drake write-model`"
    assert urdf_path().name == URDF_NAME


def test_drake_and_pinocchio_agree_on_the_jacobian_mass_matrix_and_gravity():
    pin = require_module("pinocchio")
    kin = resolve(_base()).robot.kinematics
    model = pin.buildModelFromUrdf(str(urdf_path()))
    data = model.createData()
    tool = model.getFrameId("panda_tool")
    rng = np.random.default_rng(5)
    for _ in range(5):
        q = rng.uniform(-1.5, 1.5, 7)
        J_pin = pin.computeFrameJacobian(model, data, q, tool, pin.LOCAL_WORLD_ALIGNED)
        J_pin = np.vstack([J_pin[3:], J_pin[:3]])  # Pinocchio's [v; w] to Drake's [w; v]
        M_pin = pin.crba(model, data, q)
        M_pin = np.triu(M_pin) + np.triu(M_pin, 1).T
        g_pin = pin.computeGeneralizedGravity(model, data, q)
        J = kin.spatial_jacobian(q)
        M = kin.plant.CalcMassMatrix(kin._at(q))
        np.testing.assert_allclose(J, J_pin, rtol=0, atol=1e-9 * np.max(np.abs(J_pin)))
        np.testing.assert_allclose(M, M_pin, rtol=0, atol=1e-9 * np.max(np.abs(M_pin)))
        np.testing.assert_allclose(kin.gravity_effort(q, None), g_pin, rtol=0, atol=1e-9 * np.max(np.abs(g_pin)))


@pytest.mark.parametrize("law, angle, form", [("KD", 0.1, "rotation_vector"), ("KDHD", 0.1, "rotation_vector"),
                                              ("KDHDc", 0.1, "rotation_vector"), ("KDHDc", 0.5, "rotation_vector"),
                                              ("KDHDc", 0.5, "quaternion"), ("KDHD", 0.5, "quaternion")])
def test_pure_torque_about_a_principal_axis_turns_the_tool_by_the_static_stiffness(law, angle, form):
    # A torque M about z_W (a principal axis: R_WR = I; k_R,z = 20 N m/rad, I_z = 0.01 kg m^2) at rest:
    # k_static theta = M with the rotation vector (exact: the error of a turn about a fixed axis is
    # its angle), k_static sin(theta/2) = M with the quaternion form, so theta = 2 asin(M / k_static).
    k = _k_static(law, 20.0, 0.01)
    M = angle * k if form == "rotation_vector" else k * math.sin(angle / 2)
    sig = simulate(_base(**{"controller.law": law, "controller.orientation_error": form, "wrench.force_W": [0.0, 0.0, 0.0],
                            "wrench.torque_W": [0.0, 0.0, M], "wrench.t_start": 0.2, "duration": 3.0}))
    turned = _rotation_from_reference(sig)
    assert turned[2] == pytest.approx(angle, rel=1e-4)
    assert np.max(np.abs(turned[:2])) < 1e-4 * angle
    assert np.max(np.abs(sig["x"][-1, 4:] - sig["xd"][-1, 4:])) < 2e-5  # the tool point stays put (to microns)


@pytest.mark.parametrize("law", ["KD", "KDHD", "KDHDc"])
def test_a_general_small_wrench_displaces_the_pose_by_k_static_inverse_w(law):
    # The shipped step: F = (5, -5, 8) N, torque (0.5, -0.5, 0.3) N m; K_static diagonal in W, [w; v]
    # order: k_R = (60, 60, 20) N m/rad with inertias (0.15, 0.15, 0.01), k_P = 1500 N/m with 4 kg.
    sig = simulate(_base(**{"controller.law": law, "duration": 5.0}))
    k = [_k_static(law, 60.0, 0.15), _k_static(law, 60.0, 0.15), _k_static(law, 20.0, 0.01)] + [_k_static(law, 1500.0, 4.0)] * 3
    expected = np.array([0.5, -0.5, 0.3, 5.0, -5.0, 8.0]) / np.array(k)
    moved = np.concatenate([_rotation_from_reference(sig), sig["x"][-1, 4:] - sig["xd"][-1, 4:]])
    np.testing.assert_allclose(moved, expected, rtol=1e-3)


@pytest.mark.parametrize("kind", ["dynamic", "classic"])
def test_the_elbow_yields_by_the_null_space_stiffness_while_the_tool_holds(kind):
    # Linear statics about the start posture q_n (e = 0 there; gravity cancels): a push F on the
    # elbow gives tau_ext = J_e^T F, and the equilibrium J^T K e + N (-K_n dq) + tau_ext = 0 with
    # e = -J dq gives (J^T K J + N K_n) dq = J_e^T F, N = I - J^T Jbar^T, Jbar = M^-1 J^T (J M^-1 J^T)^-1,
    # all from the plant at q_n (KDHDc: K the static stiffness).
    from pydrake.multibody.tree import JacobianWrtVariable

    # Classic: the same with N = I - J^T (J^+)^T, J^+ = J^T (J J^T)^-1 (the pseudo-inverse).
    s = arm_at_5_ms("arm_nullspace", {"robot.nullspace.kind": kind})
    r = resolve(s)
    kin = r.robot.kinematics
    q_n = r.robot.start_joint_positions(r.reference.value(0.0).ravel())
    plant, ctx = kin.plant, kin._at(q_n)
    J = kin.spatial_jacobian(q_n)
    W = plant.world_frame()
    elbow = plant.GetBodyByName("panda_link4").body_frame()
    J_e = plant.CalcJacobianTranslationalVelocity(ctx, JacobianWrtVariable.kV, elbow, np.zeros(3), W, W)
    M_inv = np.linalg.inv(plant.CalcMassMatrix(ctx))
    J_bar = M_inv @ J.T @ np.linalg.inv(J @ M_inv @ J.T) if kind == "dynamic" else J.T @ np.linalg.inv(J @ J.T)
    N = np.eye(7) - J.T @ J_bar.T
    K = np.diag([100.0, 100.0, 20.0, 2500.0, 2500.0, 2500.0])
    dq = np.linalg.solve(J.T @ K @ J + N @ (20.0 * np.eye(7)), J_e.T @ np.array(s.wrench.force_W))
    predicted = J_e @ dq
    sig = simulate(s)
    q_end = sig["q"][-1]
    plant.SetPositions(ctx, q_end)
    moved = elbow.CalcPoseInWorld(ctx).translation()
    kin._q = None  # the kinematics' context was moved by hand
    plant.SetPositions(ctx, q_n)
    start = elbow.CalcPoseInWorld(ctx).translation()
    np.testing.assert_allclose(moved - start, predicted, rtol=0, atol=0.03 * np.linalg.norm(predicted))
    assert np.linalg.norm(predicted) > 1e-3  # the elbow really moved (millimetres)
    # The tool: x (-) x_d = J dq of the same statics. The dynamically consistent N leaves it all but
    # still; the classic one lets the elbow's push into the task (J N = 0, but Jbar^T N != 0).
    tool = np.concatenate([_rotation_from_reference(sig), sig["x"][-1, 4:] - sig["xd"][-1, 4:]])
    tool_predicted = J @ dq
    np.testing.assert_allclose(tool, tool_predicted, rtol=0, atol=0.05 * np.max(np.abs(tool_predicted)) + 2e-5)
    if kind == "dynamic":
        assert np.max(np.abs(tool[3:])) < 1e-4 and np.max(np.abs(tool[:3])) < 1e-3
    else:
        assert np.max(np.abs(tool[:3])) > 2e-3  # (the classic projector really differs)


def test_the_shipped_arm_scenarios_run_and_press_the_table_with_the_series_stiffness(tmp_path):
    import json

    from kdhd_drake.app.cli import main

    for name in ("arm_pose_step", "arm_reorient", "arm_contact", "arm_nullspace"):
        assert main(["run", str(SCENARIOS / f"{name}.yaml"), "--out", str(tmp_path / name)]) == 0, name
    c = json.loads((tmp_path / "arm_contact" / "metrics.json").read_text())["contact"]
    k_e = 1.0 / (1.0 / 1e5 + 1.0 / 1e9)  # the table's 1e5 N/m in series with the tool's 1e9 N/m
    assert c["steady_normal_force_N"] == pytest.approx(1500.0 * k_e / (1500.0 + k_e) * 0.02, rel=1e-3)
    header = (tmp_path / "arm_reorient" / "signals.csv").read_text().splitlines()[0].split(",")
    for col in ("xd_qw", "x_qz", "x_x_m", "e_rx_rad", "e_z_m", "tau_7_N_m", "F_rz_N_m"):
        assert col in header, col
    m = json.loads((tmp_path / "arm_reorient" / "metrics.json").read_text())
    assert max(m["e_max_mrad"]) < math.radians(3.0) * 1e3 and max(m["e_max_mm"]) < 10.0  # a 90 degree turn tracked within 3 degrees
    # Back at the start and held 1.5 s, with gravity compensated and no wrench: at rest on the reference.
    assert max(np.abs(m["final_rotation_mrad"])) < 1.0 and max(np.abs(m["final_displacement_mm"])) < 0.1
    # The step: K_static^-1 W by hand (KDHD, eq. 22; K_static diagonal in W), after 2.5 s of it: at the
    # shipped Ts = 1 ms and n = 50, with the tuning masses the run took from the arm (auto_mass).
    step = json.loads((tmp_path / "arm_pose_step" / "metrics.json").read_text())
    I_rx, I_ry, I_rz, m_x, m_y, m_z = step["tuning_inertia"]["masses"]
    w50 = math.gamma(50.5) / (math.gamma(0.5) * math.gamma(51))  # W_1/2(50)

    def k_static(k, m):
        return k + w50 / math.sqrt(0.001) * PSI_I * k ** 0.75 * m ** 0.25

    k = [k_static(60.0, I_rx), k_static(60.0, I_ry), k_static(20.0, I_rz)]
    np.testing.assert_allclose(step["final_rotation_mrad"], np.array([0.5, -0.5, 0.3]) / k * 1e3, rtol=1e-2)
    k = [k_static(1500.0, m_x), k_static(1500.0, m_y), k_static(1500.0, m_z)]
    np.testing.assert_allclose(step["final_displacement_mm"], np.array([5.0, -5.0, 8.0]) / k * 1e3, rtol=1e-2)
    # The elbow pushed: the tool holds its pose (the dynamically consistent null space).
    # (With the motors' inertia in M the dynamically consistent projector passes more of the push to
    # the tool than on the links alone, 2.2 mrad against 0.3: at rest J_bar^T tau_push depends on M.)
    held = json.loads((tmp_path / "arm_nullspace" / "metrics.json").read_text())
    assert max(np.abs(held["final_rotation_mrad"])) < 3.0 and max(np.abs(held["final_displacement_mm"])) < 0.1


@pytest.mark.parametrize("changes, error, text", [
    ({"controller.k_R": [60.0, 60.0]}, ConfigError, "controller.k_R"),
    ({"controller.k_R": [60.0, -1.0, 20.0]}, ConfigError, "controller.k_R[1] = -1.0"),
    ({"controller.inertia_R": [0.1, 0.0, 0.1]}, ConfigError, "controller.inertia_R[1] = 0.0"),
    ({"controller.R_WR": [[1, 0, 0], [0, 1, 0], [0, 0, -1]]}, ConfigError, "controller.R_WR"),
    ({"controller.orientation_error": "euler"}, ConfigError, "controller.orientation_error = 'euler'"),
    ({"controller.k_P": [1500.0, 1500.0]}, ConfigError, "controller.k_P"),
    ({"robot.nullspace.kind": "magic"}, ConfigError, "robot.nullspace.kind = 'magic'"),
    ({"robot.q_guess": [0.0, 0.0]}, ConfigError, "robot.q_guess"),
    ({"trajectory.start_rpy_deg": [0.0, 0.0]}, ConfigError, "trajectory.start_rpy_deg"),
    ({"trajectory.start_W": [1.5, 0.0, 0.5]}, WorkspaceError, "not reachable"),
])
def test_bad_arm_input_names_the_key(changes, error, text):
    with pytest.raises(error, match=None) as info:
        resolve(_base(**changes))
    assert text in str(info.value)


def test_a_joint_limit_reached_stops_the_run_with_a_named_error():
    # 44 N m about the tool's axis against 20 N m/rad would turn it by 2.2 rad; joint 7 (at pi/4) meets
    # its limit 2.8973 rad after 2.11 rad.
    with pytest.raises(SimulationHealthError, match="joint 7 is at its limit"):
        simulate(_base(**{"controller.law": "KD", "wrench.force_W": [0.0, 0.0, 0.0], "wrench.torque_W": [0.0, 0.0, 44.0],
                          "health.max_orientation_error_rad": 3.1, "duration": 3.0}))


def test_an_orientation_error_near_the_branch_cut_stops_the_run():
    with pytest.raises(SimulationHealthError, match="orientation error is 0.5.* above health.max_orientation_error_rad = 0.5"):
        simulate(_base(**{"controller.law": "KD", "wrench.force_W": [0.0, 0.0, 0.0], "wrench.torque_W": [0.0, 0.0, 15.0],
                          "health.max_orientation_error_rad": 0.5, "duration": 3.0}))


def test_a_singular_configuration_is_reported():
    # The arm stretched up with its elbow at its limit (q4 = -0.0699 rad; the Panda's limits stop it
    # short of the exact elbow singularity): the smallest singular value of J falls to 0.028 (0.22
    # at the ready pose), under a threshold of 0.05.
    r = resolve(_base())
    from pydrake.systems.framework import DiagramBuilder

    robot = r.robot
    handles = robot.add_plant(DiagramBuilder(), r.scenario.plant_config)
    robot._health_plant = handles.plant
    ctx = handles.plant.CreateDefaultContext()
    handles.plant.SetPositions(ctx, [0.0, 0.0, 0.0, -0.0699, 0.0, 1.0, 0.0])
    health = with_changes(r.scenario, {"health.min_singular_value": 0.05}).health
    fault = robot.health_fault(ctx, health)
    assert fault is not None and "singular" in fault and "0.0277" in fault
    handles.plant.SetPositions(ctx, robot.serial.q_guess)
    assert robot.health_fault(ctx, health) is None


def _rot(axis, deg):
    return Rotation.from_rotvec(np.radians(deg) * np.asarray(axis, float) / np.linalg.norm(axis)).as_matrix()


# Turned principal frames with anisotropic gains (rows of R_WR / R_WP: the principal axes in W).
R_WR, R_WP = _rot([1, 1, 1], 40.0), _rot([0, 0, 1], 30.0) @ _rot([1, 0, 0], 20.0)
K_R, K_P = [80.0, 40.0, 20.0], [2500.0, 1500.0, 900.0]


def _turned(**changes):
    return _base(**{"controller.R_WR": R_WR.tolist(), "controller.R_WP": R_WP.tolist(), "controller.k_R": K_R,
                    "controller.k_P": K_P, "controller.inertia_R": [0.15, 0.15, 0.01], **changes})


def test_the_6x6_gains_in_turned_principal_frames_are_rt_diag_k_r():
    # Eq. 8 for each block: K = R^T diag(k) R (the rows of R the principal axes in W), written out.
    K = resolve(_turned(**{"controller.law": "KD"})).gains.K
    by_hand = np.zeros((6, 6))
    by_hand[:3, :3] = sum(k * np.outer(R_WR[i], R_WR[i]) for i, k in enumerate(K_R))
    by_hand[3:, 3:] = sum(k * np.outer(R_WP[i], R_WP[i]) for i, k in enumerate(K_P))
    np.testing.assert_allclose(K, by_hand, rtol=1e-12, atol=1e-12)
    # Each principal axis is an eigenvector with its own stiffness.
    for i in range(3):
        np.testing.assert_allclose(K[:3, :3] @ R_WR[i], K_R[i] * R_WR[i], atol=1e-9)
        np.testing.assert_allclose(K[3:, 3:] @ R_WP[i], K_P[i] * R_WP[i], atol=1e-9)


def test_a_general_wrench_in_turned_principal_frames_displaces_the_pose_by_k_inverse_w():
    # KD, so the static stiffness is K; at rest J^T (K e + W) + N tau_n = 0 and Jbar^T N = 0 give
    # K e = -W exactly (the rotation-vector error of the measured pose from the reference is -e).
    # Isotropic explicit dampings (the same in any frame) that settle the arm in 6 s.
    F, M = np.array([5.0, -5.0, 8.0]), np.array([0.5, -0.5, 0.3])
    sig = simulate(_turned(**{"controller.law": "KD", "controller.comparison": "", "controller.d_R": [2.0] * 3,
                              "controller.d_P": [100.0] * 3, "duration": 6.0}))
    K_Rw = sum(k * np.outer(R_WR[i], R_WR[i]) for i, k in enumerate(K_R))
    K_Pw = sum(k * np.outer(R_WP[i], R_WP[i]) for i, k in enumerate(K_P))
    expected = np.concatenate([np.linalg.solve(K_Rw, M), np.linalg.solve(K_Pw, F)])
    moved = np.concatenate([_rotation_from_reference(sig), sig["x"][-1, 4:] - sig["xd"][-1, 4:]])
    np.testing.assert_allclose(moved, expected, rtol=1e-3, atol=1e-6)


def test_with_quaternion_errors_the_health_check_compares_the_angle_itself():
    # k sin(theta/2) = M: 20 N m/rad and M = 20 sin(0.4) would settle at theta = 0.8 rad, beyond
    # 0.5 rad; sin(theta/2) never exceeds 0.39, so a check of sin(theta/2) against 0.5 would let it pass.
    with pytest.raises(SimulationHealthError, match="orientation error is 0.5.* above health.max_orientation_error_rad = 0.5"):
        simulate(_base(**{"controller.law": "KD", "controller.orientation_error": "quaternion", "wrench.force_W": [0.0, 0.0, 0.0],
                          "wrench.torque_W": [0.0, 0.0, 20.0 * math.sin(0.4)], "health.max_orientation_error_rad": 0.5,
                          "duration": 3.0}))


@pytest.mark.parametrize("kind", ["dynamic", "classic"])
def test_the_null_space_projectors_have_their_defining_properties(kind):
    # Away from singularities (no damping): N^2 = N; classic: J N = 0 (N = I - J^T (J^+)^T, with
    # J^+ = J^T (J J^T)^-1 by hand) and N symmetric; dynamic: J M^-1 N = 0 (no task acceleration).
    r = resolve(_base(**{"robot.nullspace.kind": kind}))
    kin = r.robot.kinematics
    rng = np.random.default_rng(3)
    for q in [np.array(r.scenario.robot.q_guess)] + [np.array(r.scenario.robot.q_guess) + rng.uniform(-0.3, 0.3, 7) for _ in range(3)]:
        J = kin.spatial_jacobian(q)
        N = kin.nullspace_projector(q, J)
        np.testing.assert_allclose(N @ N, N, atol=1e-9)
        if kind == "classic":
            np.testing.assert_allclose(N, np.eye(7) - J.T @ np.linalg.solve(J @ J.T, J), atol=1e-9)
            np.testing.assert_allclose(J @ N, 0.0, atol=1e-9)
        else:
            M_inv = np.linalg.inv(kin.plant.CalcMassMatrix(kin._at(q)))
            np.testing.assert_allclose(J @ M_inv @ N, 0.0, atol=1e-9 * np.max(np.abs(J @ M_inv)))
            assert np.max(np.abs(J @ N)) > 1e-3  # (not the classic one)


@pytest.mark.parametrize("s_min,lam2_share", [(0.0, 1.0), (0.025, 0.75), (0.05, 0.0), (0.2, 0.0)])
def test_the_damped_inverse_follows_its_formula(s_min, lam2_share):
    # lambda^2 = lambda_max^2 (1 - (s_min / eps)^2) below eps = 0.05, 0 from eps on (Nakamura and
    # Hanafusa): at s_min = 0 the whole lambda_max^2, at eps/2 three quarters, at eps none.
    from kdhd_drake.robots.serial import DAMPING_EPS, DAMPING_MAX, damped_inverse

    assert (DAMPING_EPS, DAMPING_MAX) == (0.05, 0.05)
    A = np.array([[2.0, 0.3], [0.3, 1e-4]])
    np.testing.assert_allclose(damped_inverse(A, s_min), np.linalg.inv(A + lam2_share * 0.05 ** 2 * np.eye(2)), rtol=1e-12)
