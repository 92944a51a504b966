"""Gravity left to the robot (a torque-controlled arm's firmware adds tau_g(q) itself: Franka's FCI,
KUKA's FRI): a delay or an actuator limit acts on the command alone, and the robot's tau_g acts
undelayed from the start. Checked from outside: an arm held at its reference stays still under a
delay (the command is zero, the robot's own gravity holds it), where a delayed tau_g lets it fall
for the delay; and with a slew-rate limit, the applied effort minus Pinocchio's tau_g(q) changes by
at most the limit a sample."""

import warnings

import numpy as np
import pytest
from conftest import SCENARIOS

from kdhd_drake.scenario.files import load_scenario, with_changes
from kdhd_drake.scenario.run import simulate

pytestmark = pytest.mark.slow


def _run(s):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return simulate(s)


@pytest.mark.parametrize("delay", [{"controller.actuation_delay_samples": 2}, {"controller.actuation_delay_samples": 5},
                                   {"controller.Ts": 0.005, "controller.computation_delay": 0.003}])
def test_an_arm_held_at_its_reference_stays_still_under_a_delay_when_the_robot_adds_gravity(delay):
    from kdhd_drake.scenario.drivers import PandaDriver

    held = with_changes(load_scenario(SCENARIOS / "arm_pose_step.yaml"), {"duration": 0.5, "wrench.t_start": 10.0, **delay})
    still = _run(held)  # (the Panda's driver: gravity by the robot)
    assert np.max(np.abs(still["e"])) < 1e-7
    assert np.max(np.abs(still["q"] - still["q"][0])) < 1e-7
    # The same delay on the whole effort, tau_g in it: the arm falls until the first command acts,
    # t_fall = the delay; a point falling that long moves g t^2 / 2 (the tool, supported by its
    # joints, moves less: at least a tenth of it here, and it never comes back to rest by itself).
    Ts = delay.get("controller.Ts", 0.001)
    t_fall = delay.get("controller.actuation_delay_samples", 0) * Ts + delay.get("controller.computation_delay", 0.0)
    fell = _run(with_changes(held, {"driver": PandaDriver(gravity_by="controller")}))
    assert np.max(np.abs(fell["e"][:, 3:])) > 0.1 * 9.81 * t_fall**2 / 2


def test_a_slew_rate_limit_acts_on_the_command_alone_against_pinocchios_gravity():
    from helpers import require_module

    from kdhd_drake.robots.panda_model import urdf_path

    pin = require_module("pinocchio")
    model = pin.buildModelFromUrdf(str(urdf_path()))
    data = model.createData()
    rate, Ts = 200.0, 0.001
    s = with_changes(load_scenario(SCENARIOS / "arm_pose_step.yaml"), {"duration": 1.0, "actuators.slew_rate_limit": [rate]})
    sig = _run(s)
    q, tau = np.asarray(sig["q"]), np.asarray(sig["tau"])
    g = np.array([pin.computeGeneralizedGravity(model, data, qk) for qk in q])  # (the robot's tau_g at each sample's q)
    command = tau - g
    steps = np.abs(np.diff(np.vstack([np.zeros(7), command]), axis=0))  # (from zero: the first command's too)
    assert np.max(steps) <= rate * Ts * (1 + 1e-9) + 1e-9 * np.max(np.abs(g))
    assert np.max(steps) > 0.99 * rate * Ts  # (the step wrench makes it bite)
    # The effort itself starts at tau_g, not at zero: the robot holds itself from the first sample.
    np.testing.assert_allclose(tau[0], g[0], rtol=0, atol=rate * Ts)
