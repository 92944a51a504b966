"""The delay margin the linear analysis predicts for a Panda scenario (scenarios/franka_pose.yaml:
the whole pose at 1 kHz, its plant stepped at 1 ms) against the full Drake simulation: below the
margin the runs settle as the delay-free one does, above it they grow."""

import warnings

import numpy as np
import pytest
from conftest import SCENARIOS

from kdhd_drake.app.frequency import linear_loop, scenario_delay_margin
from kdhd_drake.scenario.files import load_scenario, with_changes
from kdhd_drake.scenario.resolve import resolve
from kdhd_drake.scenario.run import simulate

pytestmark = pytest.mark.slow


def _largest_orientation_error(s, delay_samples):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        e = np.asarray(simulate(with_changes(s, {"controller.actuation_delay_samples": delay_samples}))["e"])
    return float(np.max(np.abs(e[:, :3])))


def test_the_predicted_delay_margin_is_where_the_simulated_runs_start_to_grow():
    s = with_changes(load_scenario(SCENARIOS / "franka_pose.yaml"), {"duration": 3.0})
    r = resolve(s)
    margin = scenario_delay_margin(r, linear_loop(s)[1])
    samples = int(round(margin / r.Ts))
    assert 8 <= samples <= 30  # (a margin of some ms: the test reads both sides of it)
    base = _largest_orientation_error(s, 0)
    below = _largest_orientation_error(s, int(0.8 * samples))
    above = _largest_orientation_error(s, samples + 3)
    assert below < 2.0 * base, (below, base)
    assert above > 10.0 * base, (above, base)


@pytest.mark.parametrize("name", ["arm_pose_step", "arm_reorient", "arm_nullspace", "arm_contact", "arm_force_slide", "franka_pose"])
def test_two_ms_of_delay_change_no_error_of_a_shipped_arm_scenario_by_a_tenth_of_its_peak(name):
    """The delay a real Franka adds, about a cycle, twice over (issue #45): each error component's
    largest change over the run below 10% of its own peak, and the linear analysis' margin above
    the 2 ms (the FCI's torque loop at 1 kHz; gravity left to the robot, as the FCI does)."""
    s = load_scenario(SCENARIOS / f"{name}.yaml")
    r = resolve(s)
    assert r.Ts == 0.001
    assert scenario_delay_margin(r, linear_loop(s)[1]) > 0.002 * 3
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        e0 = np.asarray(simulate(s)["e"])
        e2 = np.asarray(simulate(with_changes(s, {"controller.actuation_delay_samples": 2}))["e"])
    change = np.max(np.abs(e2 - e0), axis=0) / np.max(np.abs(e0), axis=0)
    assert np.all(change < 0.10), dict(zip(r.robot.kinematics.task.error_components, np.round(change, 3)))
