"""The driver's state on the robot's side of the bus, as the real drivers keep one
(RobotLocomotion's drake-franka-driver and drake-iiwa-driver, Franka's FCI): the held command and
its expiry, the success window over the last cycles and its reflex, the error recovery, and the
robot mode they give. No bus and no plant: :func:`~.robot.run_robot` asks it what to do, and the
tests drive it by hand."""

from __future__ import annotations

import collections

SUCCESS_WINDOW = 100  # cycles: libfranka's control_command_success_rate is over the last 100


class DriverState:
    """The rules of one driver. Clocks in microseconds: ``now_us`` is the driver's clock (lock-step:
    the robot's; real time: the wall's), a command's ``utime`` as it was stamped.

    * the held command's age: counted from its ``utime`` where commands carry the wall clock
      (``ages_from_utime``: the Franka driver) and from its arrival otherwise (the iiwa driver;
      lock-step: the robot's clock for both);
    * :meth:`expired`: the held command older than ``expiry_us`` while the robot is controlled;
    * :meth:`end_cycle`: the cycle's success (a new valid command in it) into the window; a run of
      ``max_consecutive_lost`` cycles without one (the FCI's rule: 20), or a rate below
      ``min_success_rate`` over a full window (a rule of ours, 0: none), is a reflex
      (communication_constraints_violation). As the FCI's accounting, it starts with the first
      valid command (the wait for a controller is not charged to it);
    * :meth:`enter_reflex` / :meth:`recover`: commands refused until an error recovery, which
      starts the window afresh (the cycles of the reflex do not count against the next);
    * :attr:`mode`: libfranka's robot mode: ``idle`` before the first command, ``reflex`` in a
      reflex, ``move`` otherwise (holding itself after an expiry is still the driver's control)."""

    def __init__(self, expiry_us: float, min_success_rate: float = 0.0, ages_from_utime: bool = False,
                 window: int = SUCCESS_WINDOW, max_consecutive_lost: int = 0):
        self.expiry_us, self.min_success_rate, self.ages_from_utime = float(expiry_us), float(min_success_rate), ages_from_utime
        self.max_consecutive_lost = int(max_consecutive_lost)
        self.recent = collections.deque(maxlen=window)
        self.consecutive_lost = 0
        self.held_since_us: float | None = None  # the held command's age is counted from this
        self.started = False  # a first valid command has come
        self.safe = False  # holding itself (the watchdog's or a reflex's safe state)
        self.in_reflex = False
        self.recovery_asked = False
        self.last_valid_cycle = -1
        self.last_taken = None  # (t, torque) of the last command taken: the FCI's rate is from it (None: a motion's first)

    @property
    def mode(self) -> str:
        return "idle" if not self.started else ("reflex" if self.in_reflex else "move")

    def hold(self, utime: int, arrival_us: float, cycle: int):
        """A valid command taken in ``cycle`` (stamped ``utime``, arrived at ``arrival_us`` on the driver's clock)."""
        self.held_since_us = utime if self.ages_from_utime else arrival_us
        self.last_valid_cycle = cycle

    def drop_held(self):
        """The held command dropped (the Franka driver with an expired arrival): nothing held."""
        self.held_since_us = None

    def held_age_us(self, now_us: float) -> float:
        return 0.0 if self.held_since_us is None else now_us - self.held_since_us

    def expired(self, now_us: float) -> bool:
        """The watchdog's rule: controlled, not yet holding itself, and the held command too old."""
        return self.started and not self.safe and self.held_age_us(now_us) > self.expiry_us

    def success_rate(self) -> float:
        return sum(self.recent) / len(self.recent) if self.recent else 0.0

    def end_cycle(self, cycle: int) -> str | None:
        """The cycle's success into the window; the reflex's reason when a rule trips (the caller
        enters the reflex), else None."""
        if not self.started or self.in_reflex:
            return None
        ok = self.last_valid_cycle == cycle
        self.recent.append(ok)
        self.consecutive_lost = 0 if ok else self.consecutive_lost + 1
        if self.max_consecutive_lost > 0 and self.consecutive_lost >= self.max_consecutive_lost:
            return f"{self.consecutive_lost} consecutive cycles without a valid command (the FCI's limit: {self.max_consecutive_lost})"
        if self.min_success_rate > 0 and len(self.recent) == self.recent.maxlen and self.success_rate() < self.min_success_rate:
            return (f"control_command_success_rate {self.success_rate():.2f} < {self.min_success_rate:g} over the last "
                    f"{self.recent.maxlen} cycles")
        return None

    def enter_reflex(self):
        self.in_reflex, self.safe = True, True

    def ask_recovery(self):
        """An error recovery asked for (a message on PREFIX_RECOVER): done at the next cycle's start;
        outside a reflex it does nothing (as libfranka's automaticErrorRecovery)."""
        self.recovery_asked = self.in_reflex

    def recover(self) -> bool:
        """At a cycle's start: an asked recovery ends the reflex and starts the window afresh; True if it did."""
        if not (self.in_reflex and self.recovery_asked):
            return False
        self.in_reflex = self.recovery_asked = False
        self.recent.clear()
        self.consecutive_lost = 0
        self.last_taken = None  # (a new motion: its first command has no rate)
        return True
