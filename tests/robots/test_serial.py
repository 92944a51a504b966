"""Serial robots (eqs. 12–14) and Schoenflies motion, on the SCARA of models/scara.sdf."""

import dataclasses
import math
import runpy

import numpy as np
import pytest
from conftest import ROOT, SCENARIOS

from kdhd_drake.core.errors import ConfigError, WorkspaceError
from kdhd_drake.core.fractional import gl_weight_sum
from kdhd_drake.core.task_space import wrap_angle
from kdhd_drake.robots.serial import Serial, SerialRobot
from kdhd_drake.scenario.files import load_scenario
from kdhd_drake.scenario.run import simulate


def _law(s, law, **changes):
    return dataclasses.replace(s, controller=dataclasses.replace(s.controller, law=law), **changes)


def _expected(law, k_P, theta, F, masses, psi=1.4266, n=10, Ts=0.005):
    # K = blockdiag(R3^T diag(k_xyz) R3, k_yaw), R3 the rotation of eq. 25's form by theta.
    c, s = math.cos(theta), math.sin(theta)
    R = np.eye(4)
    R[:2, :2] = [[c, s], [-s, c]]
    K = R.T @ np.diag(k_P) @ R
    if law == "KDHD":
        HD = R.T @ np.diag([psi * k ** 0.75 * m ** 0.25 for k, m in zip(k_P, masses)]) @ R
        K = K + gl_weight_sum(0.5, n) / math.sqrt(Ts) * HD
    return np.linalg.solve(K, F)


@pytest.mark.parametrize("law", ["KD", "KDHD", "KDHDc"])
def test_scara_steady_state_displacement_and_yaw(law):
    s = _law(load_scenario(SCENARIOS / "scara_step.yaml"), law)  # gravity on, compensated
    sig = simulate(s)
    disp = -sig["e"][-1]  # x - x_d, yaw wrapped
    expected = _expected(law, [3e3, 1e3, 2e3, 20.0], math.radians(30), [20.0, -10.0, 15.0, 0.5],
                         [8.0, 8.0, 2.5, 0.01])
    np.testing.assert_allclose(disp, expected, rtol=1e-3)
    # The rotated stiffness couples x and y: the displacement is not along the force.
    assert abs(expected[0] / expected[1] - 20.0 / -10.0) > 0.1


def test_scara_gravity_compensation_holds_still():
    s = load_scenario(SCENARIOS / "scara_step.yaml")
    s = dataclasses.replace(s, wrench=dataclasses.replace(s.wrench, force_W=[0.0, 0.0, 0.0], torque_W=[0.0, 0.0, 0.0]),
                            duration=1.0)
    sig = simulate(s)
    assert np.max(np.abs(sig["e"])) < 1e-9
    # The same run with the controller's gravity compensation off (the plant's gravity on): the
    # quill sags by m g / k_z, m the mass the z slider carries, read from the model file by hand.
    from kdhd_drake.scenario.resolve import resolve

    r = resolve(s)
    r.robot.kinematics._gravity = False
    sag = simulate(r)["e"][-1]
    carried = 1.5 + 1.0  # kg: the quill and the tool of models/scara.sdf, which the z slider carries
    assert sag[2] == pytest.approx(carried * 9.81 / 2e3, rel=2e-3)  # e = x_d - x > 0: the tool is low
    assert np.max(np.abs(sag[[0, 1, 3]])) < 1e-6  # the revolute axes are vertical: no other error


def _robot():
    return SerialRobot(Serial(), gravity=True)


def test_plant_jacobian_matches_finite_differences_of_forward_kinematics():
    kin = _robot().kinematics
    rng = np.random.default_rng(3)
    eps = 1e-7
    for _ in range(5):
        q = rng.uniform(-1.5, 1.5, 4)
        J = kin.jacobian(q, kin.forward(q))
        J_fd = np.column_stack([kin.error(kin.forward(q + eps * e), kin.forward(q - eps * e)) / (2 * eps)
                                for e in np.eye(4)])
        np.testing.assert_allclose(J, J_fd, atol=1e-7)


def test_scara_forward_kinematics_by_hand():
    # x = a1 (cos q1, sin q1) + a2 (cos(q1+q2), sin(q1+q2)); z = 0.16 + q3; yaw = q1 + q2 + q4.
    kin = _robot().kinematics
    q = np.array([0.4, -0.9, 0.03, 0.25])
    x = kin.forward(q)
    np.testing.assert_allclose(x, [0.35 * math.cos(0.4) + 0.30 * math.cos(-0.5),
                                   0.35 * math.sin(0.4) + 0.30 * math.sin(-0.5), 0.19, -0.25], atol=1e-12)
    assert kin.gravity_effort(q, x) == pytest.approx([0.0, 0.0, 2.5 * 9.81, 0.0], abs=1e-9)


def test_inverse_kinematics_and_unreachable_targets():
    kin = _robot().kinematics
    x = np.array([0.4, 0.2, 0.1, 3.0])
    q = kin.inverse(x, [0.3, 1.2, 0.0, 0.0])
    np.testing.assert_allclose(kin.error(x, kin.forward(q)), 0.0, atol=1e-10)
    with pytest.raises(WorkspaceError, match="not reachable"):
        kin.inverse([0.8, 0.0, 0.1, 0.0], [0.3, 1.2, 0.0, 0.0])  # beyond a1 + a2 = 0.65 m
    s = load_scenario(SCENARIOS / "scara_step.yaml")
    far = dataclasses.replace(s, trajectory=dataclasses.replace(s.trajectory, start_W=[0.9, 0.0, 0.0, 0.0]))
    with pytest.raises(WorkspaceError, match="t = 0 s"):
        simulate(far)


def test_wrap_angle():
    np.testing.assert_allclose(wrap_angle([math.pi + 0.1, -math.pi - 0.1, 0.3]), [-math.pi + 0.1, math.pi - 0.1, 0.3])


def test_scara_scenario_errors_name_the_key():
    s = load_scenario(SCENARIOS / "scara_step.yaml")
    bad_k = dataclasses.replace(s, controller=dataclasses.replace(s.controller, k_P=[1e3, 1e3, 1e3]))
    with pytest.raises(ConfigError, match="controller.k_P"):
        simulate(bad_k)
    bad_frame = dataclasses.replace(s, robot=dataclasses.replace(s.robot, end_effector_frame="hand"))
    with pytest.raises(ConfigError, match=r"robot.end_effector_frame = 'hand'.*one of \[.*'tool_frame'"):
        simulate(bad_frame)


def test_scara_example_runs(tmp_path):
    mod = runpy.run_path(str(ROOT / "examples" / "scara_kdhd.py"), run_name="example")
    rows = mod["main"](["--out", str(tmp_path), "--duration", "3.0"])
    assert (tmp_path / "scara_coordinates.png").exists() and (tmp_path / "scara_efforts.png").exists()
    # Held at the far corner under the push (F_z = -10 N, 0.2 N m about z from t = 1 s), each law
    # yields by its static stiffness, by hand: k for KD and KDHDc, k + W_1/2(10)/Ts^1/2 psi k^3/4 m^1/4
    # for KDHD (comparison II: psi = 1.4266; z: k = 2e3 N/m, m = 2.5 kg; yaw: 20 N m/rad, 0.01 kg m^2;
    # the principal frame turns about z, so these two axes are principal).
    W = math.gamma(10.5) / (math.gamma(0.5) * math.gamma(11))
    for law, r in rows.items():
        k_z, k_yaw = 2e3, 20.0
        if law == "KDHD":
            k_z += W / math.sqrt(0.005) * 1.4266 * 2e3 ** 0.75 * 2.5 ** 0.25
            k_yaw += W / math.sqrt(0.005) * 1.4266 * 20.0 ** 0.75 * 0.01 ** 0.25
        assert r["held"][2] == pytest.approx(-10.0 / k_z * 1e3, rel=1e-2), law
        assert r["held"][3] == pytest.approx(0.2 / k_yaw * 1e3, rel=1e-2), law


def test_cli_runs_the_serial_scenario(tmp_path):
    from kdhd_drake.app.cli import main

    assert main(["run", str(SCENARIOS / "scara_step.yaml"), "--out", str(tmp_path)]) == 0
    header = (tmp_path / "signals.csv").read_text().splitlines()[0].split(",")
    for col in ["xd_yaw_rad", "x_yaw_rad", "q_3_m", "tau_1_N_m", "tau_3_N", "F_yaw_N_m"]:
        assert col in header
