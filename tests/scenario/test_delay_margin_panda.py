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
