"""The bus drivers a scenario's robot and controller programs speak (``kdhd-drake robot`` /
``controller``), as Drake's hardware_sim names its model drivers: a variant chosen by its YAML tag,
``driver: !PandaDriver {...}`` or ``!IiwaDriver {...}``; the command line's flags override a field."""

from __future__ import annotations

from dataclasses import dataclass

from ..core.fields import documented, with_resolved_types

GRAVITY_BY = ("controller", "robot")


@with_resolved_types
@dataclass
class BusDriver:
    """What every driver has: its channels, who compensates gravity, the watchdog and lock-step waits."""

    channel_prefix: str = documented("KDHD", doc="The channels PREFIX_STATUS (robot to controller) and PREFIX_COMMAND (back).")
    gravity_by: str = documented("robot", doc=(
        "Who adds tau_g(q) to the effort: `robot` (the default: the command leaves it out and the robot adds it, always, as "
        "Franka's FCI and KUKA FRI's torque mode do, so that a zero command holds the arm), or `controller` (in the command: "
        "the in-process run's arithmetic, for comparing with it); both programs must agree."))
    command_timeout_samples: int = documented(3, unit="samples", doc=(
        "Samples without a valid command before the robot's watchdog applies its safe behaviour."))
    lockstep_wait_s: float = documented(5.0, unit="s", doc=(
        "Lock-step: how long the robot waits for a sample's command (repeating the status) before counting it missed."))


@with_resolved_types
@dataclass
class IiwaDriver(BusDriver):
    """``lcmt_iiwa_status`` / ``lcmt_iiwa_command`` in torque-only mode, through Drake's iiwa systems
    (any joint count): the default for every robot but the Panda."""


@with_resolved_types
@dataclass
class PandaDriver(BusDriver):
    """``lcmt_panda_status`` / ``lcmt_panda_command`` in torque mode, through Drake's Panda systems,
    as RobotLocomotion's Franka driver speaks them: the default for the Panda model."""

    channel_prefix: str = documented("PANDA", doc="The channels PREFIX_STATUS and PREFIX_COMMAND (the Franka driver's: PANDA).")


DRIVERS = {"iiwa": IiwaDriver, "panda": PandaDriver}  # by the command line's --messages
