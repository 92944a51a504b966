"""The robots a scenario can name, as Drake's hardware_sim names its drivers: each robot module
declares its configuration (a dataclass, written in YAML with its name as the tag: ``robot: !Serial
{model: panda.urdf, ...}``) and its :class:`~.base.Robot` class; :func:`robot_class` dispatches by
the configuration's type. A new robot is a new module and one more entry here."""

from __future__ import annotations

from typing import Union

from ..core.errors import ConfigError
from .base import ROBOT_KEY, Robot
from .closed_chain import ClosedChain, ClosedChainRobot
from .puu3 import Puu3, Puu3Robot
from .serial import Serial, SerialRobot
from .stewart import Stewart, StewartRobot

ROBOT_CLASSES: tuple[type[Robot], ...] = (Puu3Robot, SerialRobot, StewartRobot, ClosedChainRobot)
RobotVariant = Union[Puu3, Serial, Stewart, ClosedChain]  # the scenario's robot: the first is the default (no tag needed)


def robot_class(config) -> type[Robot]:
    """The Robot class made from ``config`` (an instance of one of the variants)."""
    for cls in ROBOT_CLASSES:
        if type(config) is cls.config_type:
            return cls
    raise ConfigError(ROBOT_KEY, config, "one of the robot variants " + ", ".join(f"!{c.config_type.__name__}" for c in ROBOT_CLASSES))
