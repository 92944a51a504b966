"""The controller program's compiled path, one status at a time without a bus: statuses written
from the message definitions (Drake's lcmt_panda_* and lcmt_iiwa_* Python classes, not the
project's message code) in, commands out, against the Python law at the same state."""

import numpy as np
import pytest
from conftest import SCENARIOS

from kdhd_drake.core.compiled import CompiledLaw
from kdhd_drake.scenario.files import load_scenario
from kdhd_drake.scenario.resolve import resolve

native = pytest.importorskip("kdhd_drake_native", reason="the compiled laws are not built (make install builds them)")


def _answerer(r, msgs, gravity_by="controller", wall_clock=False):
    from kdhd_drake.app.bus.messages import compiled_layout

    kin = r.law.kinematics
    n = r.n_samples
    law = CompiledLaw(r.law)
    law.start()
    reference = np.ascontiguousarray([r.reference.value(k * r.Ts).ravel() for k in range(n)])
    logs = (np.zeros((n, law.diagnostics_size)), np.zeros((n, kin.num_q)), np.zeros((n, kin.num_q)), np.zeros(n))
    lay = compiled_layout(msgs, kin.num_q)
    a = native.BusAnswerer(law.native, lay["status_size"], lay["status_fingerprint"], lay["off_time"], lay["off_q"], lay["off_v"],
                           lay["command"], lay["off_command_utime"], lay["off_torque"], wall_clock, gravity_by == "robot", r.Ts,
                           reference, np.zeros((0, kin.num_e)), *logs)
    return a, logs


def _panda_status(q, v, robot_utime, utime=0, n=7):
    from drake import lcmt_panda_status

    m = lcmt_panda_status()
    m.utime, m.num_joints, m.robot_utime = utime, n, robot_utime
    for name in ("joint_position_desired", "joint_velocity_desired", "joint_acceleration_desired", "joint_torque",
                 "joint_torque_desired", "joint_torque_external"):
        setattr(m, name, [0.0] * n)
    m.joint_position, m.joint_velocity = list(q), list(v)
    return m.encode()


def test_the_compiled_answer_is_the_python_law_at_the_statuses_state():
    from drake import lcmt_panda_command

    from kdhd_drake.app.bus.messages import PandaMessages

    r = resolve(load_scenario(SCENARIOS / "arm_reorient.yaml"))
    a, (diag, tau_log, q_log, answered) = _answerer(r, PandaMessages())
    law = r.law
    q0 = r.robot.start_joint_positions(r.reference.value(0.0).ravel())
    rng = np.random.default_rng(1)
    state = np.zeros(law.state_size)
    us = round(r.Ts * 1e6)  # (a sample's microseconds)
    for k in range(5):
        q, v = q0 + 1e-3 * rng.standard_normal(7), 0.01 * rng.standard_normal(7)
        assert a.answer(_panda_status(q, v, robot_utime=k * us)) == k
        state, out = law.step(state, k > 0, q, r.reference.value(k * r.Ts).ravel(), v)
        cmd = lcmt_panda_command.decode(a.command())
        np.testing.assert_allclose(cmd.joint_torque, out.tau, rtol=1e-10, atol=1e-12 * np.max(np.abs(out.tau)))
        assert cmd.utime == k * us and cmd.num_joint_torque == 7 and cmd.control_mode_expected == PandaMessages().torque_mode
        np.testing.assert_array_equal(q_log[k], q)
        assert answered[k] == 1
    # A repeated status, one of another joint count, one past the run's end, a clock that goes back
    # and one that jumps ahead by more than the largest gap: none answered.
    assert a.answer(_panda_status(q, v, robot_utime=4 * us)) == native.REPEAT
    assert a.answer(_panda_status(q[:6], v[:6], robot_utime=5 * us, n=6)) == native.UNREADABLE
    assert a.answer(_panda_status(q, v, robot_utime=r.n_samples * us)) == native.BEYOND
    assert a.answer(_panda_status(q, v, robot_utime=2 * us)) == native.CLOCK_BACK
    a.max_gap = 10
    assert a.answer(_panda_status(q, v, robot_utime=(4 + 11) * us)) == native.CLOCK_JUMP
    assert a.answer(_panda_status(q, v, robot_utime=(4 + 10) * us)) == 14
    assert a.k_done == 14


def test_the_controllers_time_is_the_robots_clock_since_its_first_status():
    """A Franka sends its own time since power-on: an hour in, the first status is sample 0."""
    from kdhd_drake.app.bus.messages import PandaMessages

    r = resolve(load_scenario(SCENARIOS / "arm_reorient.yaml"))
    a, (_, _, _, answered) = _answerer(r, PandaMessages())
    q = r.robot.start_joint_positions(r.reference.value(0.0).ravel())
    hour, us = 3600 * 10**6, round(r.Ts * 1e6)
    for k in range(3):
        assert a.answer(_panda_status(q, np.zeros(7), robot_utime=hour + k * us)) == k
    assert a.utime0 == hour and list(np.flatnonzero(answered)) == [0, 1, 2]


def test_gravity_by_robot_leaves_the_models_gravity_out_of_the_command():
    """The command is tau - tau_g(q), tau_g the generalized gravity of Pinocchio's own model of the URDF."""
    pin = pytest.importorskip("pinocchio")
    from drake import lcmt_panda_command

    from kdhd_drake.app.bus.messages import PandaMessages
    from kdhd_drake.robots.panda_model import urdf_path
    from kdhd_drake.scenario.files import with_changes

    r = resolve(with_changes(load_scenario(SCENARIOS / "arm_reorient.yaml"), {"gravity": True}))
    both, _ = _answerer(r, PandaMessages())
    without, _ = _answerer(r, PandaMessages(), gravity_by="robot")
    q = r.robot.start_joint_positions(r.reference.value(0.0).ravel())
    data = _panda_status(q, np.zeros(7), robot_utime=0)
    assert both.answer(data) == 0 and without.answer(data) == 0
    model = pin.buildModelFromUrdf(str(urdf_path()))
    g = pin.computeGeneralizedGravity(model, model.createData(), q)
    difference = np.array(lcmt_panda_command.decode(both.command()).joint_torque) - lcmt_panda_command.decode(without.command()).joint_torque
    np.testing.assert_allclose(difference, g, rtol=0, atol=1e-9 * np.max(np.abs(g)))


def test_iiwa_statuses_are_read_by_their_utime_and_answered_with_it():
    from drake import lcmt_iiwa_command, lcmt_iiwa_status

    from kdhd_drake.app.bus.messages import IiwaMessages
    from kdhd_drake.core.puu3_kinematics import inverse_kinematics

    r = resolve(load_scenario(SCENARIOS / "case_b.yaml"))
    a, _ = _answerer(r, IiwaMessages())
    q = inverse_kinematics(r.reference.value(0.0).ravel())
    m = lcmt_iiwa_status()
    m.utime, m.num_joints = 0, 3
    for name in ("joint_position_commanded", "joint_position_ipo", "joint_torque_measured", "joint_torque_commanded",
                 "joint_torque_external"):
        setattr(m, name, [0.0] * 3)
    m.joint_position_measured, m.joint_velocity_estimated = list(q), [0.0] * 3
    assert a.answer(m.encode()) == 0
    out = r.law.step(None, False, q, r.reference.value(0.0).ravel())[1]
    cmd = lcmt_iiwa_command.decode(a.command())
    assert cmd.utime == 0 and cmd.num_torques == 3 and cmd.num_joints == 0
    np.testing.assert_allclose(cmd.joint_torque, out.tau, rtol=1e-12, atol=1e-12)


def test_the_sample_of_a_utime_is_one_rule_in_python_and_in_the_compiled_answerer():
    """app.bus.transport.sample_of (the diagram path's) and bus.hpp's (the answerer's): the nearest
    sample, halves away from zero, on both sides of utime0, at ties, next to them and at random."""
    from kdhd_drake.app.bus.transport import sample_of

    assert (sample_of(1_250_000, 0, 0.5), sample_of(-1_250_000, 0, 0.5)) == (3, -3)  # (2.5 and -2.5 samples: exact ties)
    assert (sample_of(1_249_999, 0, 0.5), sample_of(1_750_000, 0, 0.5)) == (2, 4)
    rng = np.random.default_rng(11)
    cases = [(u, u0, Ts) for Ts in (0.5, 0.005, 0.001, 0.0025)
             for u0 in (0, 1_700_000_000_123_456) for u in (u0 + d for d in (0, 1, 499, 500, 501, 2500, -2500, 1_250_000, -1_250_000))]
    cases += [(int(u0 + d), int(u0), Ts) for u0, d, Ts in zip(rng.integers(0, 2**52, 2000), rng.integers(-10**9, 10**9, 2000),
                                                             rng.choice([0.001, 0.005, 0.0025, 0.002], 2000))]
    for u, u0, Ts in cases:
        assert native.sample_of(u, u0, float(Ts)) == sample_of(u, u0, float(Ts)), (u, u0, Ts)
