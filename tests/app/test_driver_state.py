"""The drivers' rules on the robot's side of the bus, without a bus or a plant, driven cycle by
cycle (so that nothing here depends on the machine's load): the expiry of the held command, a
command stamped too far from the wall clock either way, the success window and its reflex, the
error recovery and the robot mode. The expected values are the drivers' (RobotLocomotion's
drake-franka-driver: --expire_sec 0.1 s from the command's utime to the wall clock;
drake-iiwa-driver: --command_expire 0.05 s since arrival; libfranka: 20 consecutive lost cycles
stop the robot, the success rate over the last 100 cycles, kIdle / kMove / kReflex)."""

import pytest

from kdhd_drake.app.bus.driver_state import DriverState
from kdhd_drake.app.bus.messages import PandaMessages
from kdhd_drake.scenario.drivers import IiwaDriver, PandaDriver

MS = 1000  # us


def _panda(lockstep=False, min_success_rate=None):
    d = PandaDriver()
    return DriverState(d.command_expiry_s * 1e6, d.min_command_success_rate if min_success_rate is None else min_success_rate,
                       ages_from_utime=not lockstep, max_consecutive_lost=d.max_consecutive_lost_cycles)


def test_the_pandas_held_command_expires_0_1_s_after_its_utime_on_the_wall_clock():
    """drake-franka-driver's --expire_sec default: a command is held until its utime is 0.1 s old
    on the wall clock, however late it arrived."""
    s = _panda()
    s.started = True
    utime = 1_000_000_000
    s.hold(utime, arrival_us=utime + 40 * MS, cycle=0)  # (arrived 40 ms after it was stamped)
    assert not s.expired(utime + 99 * MS) and s.expired(utime + 101 * MS)
    # one sample of 1 ms either side of 0.1 s
    assert s.held_age_us(utime + 100 * MS) == pytest.approx(100 * MS)


def test_the_iiwas_held_command_expires_0_05_s_after_it_arrived():
    d = IiwaDriver()
    s = DriverState(d.command_expiry_s * 1e6, d.min_command_success_rate, ages_from_utime=False)
    s.started = True
    s.hold(utime=5, arrival_us=2_000_000, cycle=0)  # (the utime is t_k's, not a clock: ignored)
    assert not s.expired(2_000_000 + 49 * MS) and s.expired(2_000_000 + 51 * MS)


def test_in_lockstep_the_age_is_on_the_robots_clock_and_nothing_expires_before_the_start_or_while_safe():
    s = _panda(lockstep=True)
    s.hold(utime=10 * MS, arrival_us=10 * MS, cycle=2)
    assert not s.expired(10 * MS + 200 * MS)  # (not started: nothing to expire)
    s.started = True
    assert s.expired(10 * MS + 101 * MS) and not s.expired(10 * MS + 100 * MS)
    s.safe = True
    assert not s.expired(10 * MS + 500 * MS)  # (already holding itself: one watchdog event)


def test_a_panda_command_more_than_0_1_s_from_the_wall_clock_is_refused_in_the_past_and_in_the_future():
    msgs = PandaMessages()
    now = 1_700_000_000_000_000
    for offset_us, refused in ((-150 * MS, True), (150 * MS, True), (-90 * MS, False), (90 * MS, False)):
        cmd = msgs.zero_command(7, now + offset_us)
        reason = msgs.validate(cmd, 7, None, None, now)
        assert (reason is not None) == refused, (offset_us, reason)
        if refused:
            assert reason.startswith("stale utime (more than 0.1 s")


def test_the_robot_mode_is_idle_before_the_start_move_while_held_or_holding_itself_and_reflex_in_a_reflex():
    s = _panda()
    assert s.mode == "idle"
    s.started = True
    s.hold(0, 0, 0)
    assert s.mode == "move"
    assert s.expired(200 * MS)
    s.safe = True  # (the watchdog's safe state: still the driver's control)
    assert s.mode == "move"
    s.enter_reflex()
    assert s.mode == "reflex"


def _cycles(s, first, count, every=1):
    """``count`` cycles from ``first``, a valid command in one of ``every``; the first cycle whose
    window trips the reflex, or None."""
    for k in range(first, first + count):
        if k % every == 0 and not s.in_reflex:
            s.hold(k * MS, k * MS, k)
        if s.end_cycle(k):
            s.enter_reflex()
            return k
    return None


def test_the_fcis_rule_is_20_cycles_in_a_row_without_a_command_not_a_low_rate():
    """libfranka's docs: "After 20 consecutively dropped packets, the robot will stop with the
    communication_constraints_violation error": one command in three never trips it (its rate,
    1/3, is only reported), 19 lost in a row do not, the 20th does; and the accounting starts
    with the first command (no charge for the wait before it)."""
    s = _panda()
    assert s.end_cycle(0) is None and not s.recent  # (not started: nothing counted)
    s.started = True
    assert _cycles(s, 0, 600, every=3) is None and s.success_rate() == pytest.approx(1 / 3, abs=0.01)
    s.hold(600 * MS, 600 * MS, 600)
    assert s.end_cycle(600) is None
    for k in range(601, 620):  # 19 lost
        assert s.end_cycle(k) is None, k
    reason = s.end_cycle(620)
    assert reason.startswith("20 consecutive cycles without a valid command")


def test_our_success_rate_rule_below_its_minimum_over_the_last_100_cycles_is_one_reflex():
    s = _panda(min_success_rate=0.5)
    s.started = True
    assert _cycles(s, 0, 99, every=3) is None  # (the window not yet full)
    k = _cycles(s, 99, 10, every=3)
    assert k == 99 and s.success_rate() == pytest.approx(34 / 100)
    assert _cycles(s, 100, 200, every=1) is None and s.in_reflex  # (commands refused: the window stands still)


def test_an_error_recovery_starts_the_window_afresh_and_a_second_fault_is_a_second_reflex():
    """A reflex, a recovery, then full-rate commands: no second reflex (the cycles of the reflex do
    not count against the new window); then commands one in three again: a second reflex once the
    new window is full of them."""
    s = _panda(min_success_rate=0.5)
    s.started = True
    k1 = _cycles(s, 0, 200, every=3)
    assert k1 == 99
    _cycles(s, 100, 50, every=1)  # (in the reflex: refused)
    s.last_taken = (0.5, [1.0] * 7)  # (the FCI's rate is from the last command taken ...)
    s.ask_recovery()
    assert s.recover() and not s.in_reflex and s.success_rate() == 0.0 and len(s.recent) == 0
    assert s.last_taken is None  # (... and a new motion's first command has none)
    assert _cycles(s, 150, 300, every=1) is None and s.success_rate() == 1.0
    k2 = _cycles(s, 450, 300, every=3)
    assert k2 is not None and s.in_reflex
    # the window holds cycles 450 .. k2 only once the full-rate ones have left it: at least 50 of them
    assert k2 - 450 >= 50


def test_a_recovery_asked_outside_a_reflex_does_nothing_to_the_next_one():
    s = _panda(min_success_rate=0.5)
    s.started = True
    s.ask_recovery()
    assert not s.recover()
    assert _cycles(s, 0, 200, every=3) == 99
    assert not s.recover() and s.in_reflex  # (the earlier request does not end this reflex)
