"""The bus drivers a scenario's robot and controller programs speak (``kdhd-drake robot`` /
``controller``), as Drake's hardware_sim names its model drivers: a variant chosen by its YAML tag,
``driver: !PandaDriver {...}`` or ``!IiwaDriver {...}``; the command line's flags override a field."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Union

from ..core.fields import documented, with_resolved_types

GRAVITY_BY = ("controller", "robot")


@with_resolved_types
@dataclass
class BusDriver:
    """What every driver has: its channels, who compensates gravity, the watchdog (the command's expiry, a
    success-rate reflex) and lock-step's wait."""

    channel_prefix: str = documented("KDHD", doc="The channels PREFIX_STATUS (robot to controller) and PREFIX_COMMAND (back).")
    gravity_by: str = documented("robot", doc=(
        "Who adds tau_g(q) to the effort: `robot` (the default: the command leaves it out and the robot adds it, always, as "
        "Franka's FCI and KUKA FRI's torque mode do, so that a zero command holds the arm), or `controller` (in the command: "
        "the in-process run's arithmetic, for comparing with it); both programs must agree."))
    command_expiry_s: float = documented(0.05, unit="s", doc=(
        "The watchdog: the robot keeps the last valid command until it is this old, then holds itself (gravity and joint "
        "damping) until a new one comes; its age is the driver's (Panda: from the command's utime to the wall clock; "
        "iiwa: since it arrived; lock-step: on the robot's clock). The iiwa driver's --command_expire default, 0.05 s."))
    min_command_success_rate: float = documented(0.0, doc=(
        "A reflex (communication_constraints_violation, commands refused until an error recovery) when the rate of "
        "cycles with a new valid command over the last 100 falls below this; 0: none (neither the FCI nor the iiwa's FRI "
        "publishes such a rule: a rule of ours, for tests of a controller's quality)."))
    max_consecutive_lost_cycles: int = documented(0, doc=(
        "A reflex (communication_constraints_violation) after this many cycles in a row without a new valid command, "
        "counted from the first one; 0: none (the iiwa's FRI has no such rule)."))
    lockstep_wait_s: float = documented(5.0, unit="s", doc=(
        "Lock-step: how long the robot waits for a sample's command (repeating the status) before counting it missed."))


@with_resolved_types
@dataclass
class IiwaDriver(BusDriver):
    """``lcmt_iiwa_status`` / ``lcmt_iiwa_command`` in torque-only mode, through Drake's iiwa systems
    (any joint count): the default for every robot but the Panda."""

    messages: ClassVar[str] = "iiwa"  # (its name on the command line's --messages; its message set: app.bus.messages)


@with_resolved_types
@dataclass
class PandaDriver(BusDriver):
    """``lcmt_panda_status`` / ``lcmt_panda_command`` in torque mode, through Drake's Panda systems,
    as RobotLocomotion's Franka driver speaks them: the default for the Panda model."""

    messages: ClassVar[str] = "panda"

    channel_prefix: str = documented("PANDA", doc="The channels PREFIX_STATUS and PREFIX_COMMAND (the Franka driver's: PANDA).")
    command_expiry_s: float = documented(0.1, unit="s", doc=(
        "The watchdog: a command is kept until its utime is this far from the wall clock (the Franka driver's --expire_sec "
        "default, 0.1 s), then the robot holds itself (gravity and joint damping) until a new one comes; lock-step: on the "
        "robot's clock."))
    max_consecutive_lost_cycles: int = documented(20, doc=(
        "A reflex (communication_constraints_violation, commands refused until an error recovery) after this many cycles "
        "in a row without a new valid command, counted from the first: the FCI's rule (\"After 20 consecutively dropped "
        "packets, the robot will stop\", libfranka's docs/network_requirements.rst). control_command_success_rate, the "
        "rate over the last 100 cycles, is reported, as the FCI does, not a rule (min_command_success_rate: 0)."))
    fci_rules: bool = documented(True, doc=(
        "The FCI's reflexes (kdhd_drake.core.fci, read from libfranka's and franka-sim's sources): a command beyond a "
        "joint's torque limit is tau_J_range_violation, one that changes faster than 1000 N m/s from the one before "
        "(over the robot's cycle, the controller's Ts here) controller_torque_discontinuity, a measured joint velocity "
        "0.1 rad/s beyond its limit joint_velocity_violation: each a reflex, the command not applied. false: a command "
        "beyond the limits is saturated there, as the iiwa driver does. A controller keeps its rate inside with "
        "actuators.slew_rate_limit (libfranka's limitRate on the real arm: `kdhd-drake franka`)."))


@with_resolved_types
@dataclass
class LibfrankaDriver:
    """A Franka (Panda or FR3) through libfranka's own torque loop (``kdhd-drake franka``, with
    pylibfranka): not a bus driver; the FCI's rules are the robot's own."""

    robot_ip: str = documented("172.16.0.2", doc="The robot's address (the FCI's; franka-sim on this machine: 127.0.0.1).")
    realtime: str = documented("enforce", doc=(
        "libfranka's RealtimeConfig: `enforce` (refuses to run without a real-time kernel, as on the bench) or `ignore`."))
    limit_rate: bool = documented(True, doc=(
        "Each command's change limited to (1000 - 1e-3) N m/s x 1 ms from the robot's last command (libfranka's limitRate, "
        "on by default in libfranka's own loop); counted in franka_log.json when it bites. false: the command as computed "
        "(a step then trips controller_torque_discontinuity)."))
    automatic_error_recovery: bool = documented(False, doc=(
        "After a reflex, libfranka's automaticErrorRecovery and a new motion from where the arm is; false: stop."))
    loop: str = documented("cpp", doc=(
        "Who runs the 1 kHz cycle: `cpp`, a C++ thread linking the wheel's libfranka (the compiled law and libfranka's own "
        "limitRate, no interpreter between the read and the command; built with the compiled laws where pylibfranka's wheel "
        "exists), or `python`, pylibfranka's readOnce/writeOnce in Python (the same cycle, the cpp loop's specification)."))
    max_reference_speed: float = documented(0.5, unit="m/s", doc=(
        "A reference faster than this between two samples (a step) is refused before the robot moves."))


# Every driver variant, declared once here: the scenario's union, the bus's message sets (keyed by
# these classes, app.bus.messages) and the command line's --messages choices come from these. Lists
# and a dict, so that a driver declared later (declare_driver) is seen by every module that imported them.
BUS_DRIVERS = [IiwaDriver, PandaDriver]  # kdhd-drake robot / controller
DRIVER_VARIANTS = BUS_DRIVERS + [LibfrankaDriver]
DriverVariant = Union[tuple(DRIVER_VARIANTS)]
DRIVERS = {d.messages: d for d in BUS_DRIVERS}  # by the command line's --messages
_SHIPPED = tuple(DRIVER_VARIANTS)  # (the drivers withdraw_driver keeps)


def driver_or_default(driver, default_driver: str):
    """The driver a scenario runs with: its own, or else its robot's (``Robot.default_driver``, a
    --messages name)."""
    return driver if driver is not None else DRIVERS[default_driver]()


def gravity_by(driver) -> str:
    """Who adds tau_g(q) with ``driver``: its ``gravity_by``; a Franka through libfranka, the robot."""
    return getattr(driver, "gravity_by", "robot")


def _retype_scenario_driver():
    """The scenario's ``driver`` field typed by the variants now declared (Drake's YAML reads it)."""
    global DriverVariant
    from typing import Optional

    from .schema import Scenario

    DriverVariant = Union[tuple(DRIVER_VARIANTS)]
    Scenario.__dataclass_fields__["driver"].type = Scenario.__annotations__["driver"] = Optional[DriverVariant]


def declare_driver(driver: type) -> type:
    """Add a bus driver from its class alone (a :class:`BusDriver` dataclass with its ``messages``
    name): the scenario's ``driver: !Name {...}``, --messages NAME and bus_setup then take it; its
    message set is app.bus.messages.declare_message_set's (docs/robots.md)."""
    from ..core.errors import ConfigError

    if not (isinstance(driver, type) and issubclass(driver, BusDriver) and isinstance(getattr(driver, "messages", None), str)):
        raise ConfigError("driver", driver, "a BusDriver dataclass with a `messages` name")
    if driver in DRIVER_VARIANTS or driver.messages in DRIVERS:
        raise ConfigError("driver", driver.__name__, f"a driver and a --messages name not declared already ({', '.join(DRIVERS)})")
    BUS_DRIVERS.append(driver)
    DRIVER_VARIANTS.append(driver)
    DRIVERS[driver.messages] = driver
    _retype_scenario_driver()
    return driver


def withdraw_driver(driver: type) -> None:
    """Take back a driver :func:`declare_driver` added (the shipped ones stay)."""
    from ..core.errors import ConfigError

    if driver in _SHIPPED or driver not in BUS_DRIVERS:
        raise ConfigError("driver", getattr(driver, "__name__", driver), "a driver added with declare_driver")
    BUS_DRIVERS.remove(driver)
    DRIVER_VARIANTS.remove(driver)
    del DRIVERS[driver.messages]
    _retype_scenario_driver()


def tags(drivers) -> str:
    """The YAML tags of ``drivers``, for a message: ``!IiwaDriver or !PandaDriver``."""
    names = [f"!{d.__name__}" for d in drivers]
    return ", ".join(names[:-1]) + " or " + names[-1] if len(names) > 1 else names[0]
