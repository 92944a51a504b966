"""The FCI's rules (core.fci) against the numbers libfranka 0.21.3 and franka-sim 1.1.7 state: the
rate limiter's clamp (libfranka's limitRate: a change of at most (1000 - 1e-3) N m/s x 1 ms from
the last command, per joint), and the reflexes for a command and a measured velocity."""

import numpy as np
import pytest

from kdhd_drake.core.fci import joint_velocity_violation, limit_rate, torque_command_violation

LIMITS = [87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0]


def test_limit_rate_clamps_each_joints_change_to_one_newton_metre_less_epsilon_a_cycle():
    last = np.array([0.0, 1.0, -2.0, 0.0, 0.0, 0.0, 0.0])
    asked = np.array([10.0, 1.5, -5.0, -0.999999, 0.0, 3.0, -3.0])
    got = limit_rate(asked, last)
    np.testing.assert_allclose(got, [0.999999, 1.5, -2.999999, -0.999999, 0.0, 0.999999, -0.999999], rtol=0, atol=1e-12)
    # what it lets through never trips the robot's rule, a step just past it does
    assert torque_command_violation(got, last, LIMITS) is None
    assert torque_command_violation(last + [1.0001, 0, 0, 0, 0, 0, 0], last, LIMITS).startswith("controller_torque_discontinuity")


def test_a_ramp_under_the_limit_reaches_its_target_in_the_cycles_it_takes():
    tau, n = np.zeros(7), 0
    while not np.array_equal(tau, np.full(7, 5.0)) and n < 100:
        tau = limit_rate(np.full(7, 5.0), tau)
        n += 1
    assert n == 6  # 5 N m at 0.999999 N m a cycle: five cycles and a last short one


def test_the_reflexes_name_the_joint_and_its_numbers_as_franka_sim_logs_them():
    tau = np.zeros(7)
    tau[5] = -12.864
    assert torque_command_violation(tau, None, LIMITS) == "tau_J_range_violation: tau_J_d joint 6 = -12.864 Nm, limit 12 Nm"
    # range before rate (franka-sim's order): both broken, the range is named
    assert torque_command_violation(tau, np.zeros(7), LIMITS).startswith("tau_J_range_violation")
    step = np.zeros(7)
    step[1] = 2.0
    assert torque_command_violation(step, np.zeros(7), LIMITS) == (
        "controller_torque_discontinuity: tau_J_d joint 2 = 2000.000 Nm/s, limit 1000 Nm/s")
    # over two cycles the same step is 1000 N m/s: not above the limit
    assert torque_command_violation(step * 0.5 * 2, np.zeros(7), LIMITS, cycles=2) is None
    assert joint_velocity_violation([0, 0, 0, 0, 0, 0, 2.70], [2.61] * 7) is None
    assert joint_velocity_violation([0, 0, -2.72, 0, 0, 0, 0], [2.61] * 7) == (
        "joint_velocity_violation: dq joint 3 = -2.720 rad/s, limit 2.61 rad/s")


@pytest.mark.parametrize("cycles", [1, 3])
def test_the_rate_is_the_change_over_the_cycles_between_the_two_commands(cycles):
    last = np.zeros(7)
    tau = np.zeros(7)
    tau[0] = 1.0 * cycles + 1e-6
    assert torque_command_violation(tau, last, LIMITS, cycles=cycles).startswith("controller_torque_discontinuity")
    tau[0] = 1.0 * cycles - 1e-6
    assert torque_command_violation(tau, last, LIMITS, cycles=cycles) is None


def _libfranka():
    """libfranka's own limitRate, through the C++ loop's module (built against the wheel's libfranka),
    loaded as kdhd-drake franka loads it; skipped where it is not built, failed under CI."""
    from helpers import skip_or_fail

    from kdhd_drake.app.franka import franka_loop_module
    from kdhd_drake.core.errors import ConfigError

    try:
        return franka_loop_module()
    except ConfigError as err:
        skip_or_fail(f"the Franka's C++ loop is not built here ({err})")


def test_limit_rate_is_libfrankas_own_to_the_bit():
    """core.fci.limit_rate against libfranka's compiled franka::limitRate (kMaxTorqueRate): the
    same doubles for changes inside, at and beyond the limit, either sign, large and tiny."""
    franka = _libfranka()
    rng = np.random.default_rng(7)
    cases = [(np.full(7, 5.0), np.zeros(7)), (np.full(7, 0.999999), np.zeros(7)), (np.full(7, -0.9999995), np.zeros(7)),
             (np.array([1e-300, -1e-300, 87.0, -87.0, 12.0, 0.0, 3.3]), np.array([0.0, 0.0, 86.5, -86.0, 11.0001, 1e-12, 3.3]))]
    cases += [(rng.normal(0, s, 7), rng.normal(0, 20, 7)) for s in (1e-4, 1e-3, 1.0, 30.0) for _ in range(250)]
    for tau, last in cases:
        theirs = np.array(franka.limit_rate(np.ascontiguousarray(tau), np.ascontiguousarray(last)))
        assert np.array_equal(limit_rate(tau, last), theirs), (tau, last)
    with pytest.raises(ValueError, match="not finite"):
        limit_rate(np.array([np.nan] + [0.0] * 6), np.zeros(7))  # (libfranka throws std::invalid_argument)
