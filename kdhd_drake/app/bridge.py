"""The bus's public names in one place (kept for code written against ``kdhd_drake.app.bridge``):
each lives in its own module of :mod:`kdhd_drake.app.bus`."""

from .bus.controller import run_controller
from .bus.messages import MESSAGES, IiwaMessages, PandaMessages, bus_setup, scenario_driver
from .bus.robot import run_robot
from .bus.transport import DEFAULT_LCM_URL, BridgeLog, command_channel, lcm_bus, status_channel, utime_of, wall_utime

__all__ = ["DEFAULT_LCM_URL", "MESSAGES", "BridgeLog", "IiwaMessages", "PandaMessages", "bus_setup", "command_channel", "lcm_bus",
           "run_controller", "run_robot", "scenario_driver", "status_channel", "utime_of", "wall_utime"]
