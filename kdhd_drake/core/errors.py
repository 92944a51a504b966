"""Exceptions raised by kdhd-drake for bad input and unhealthy simulations."""


class KdhdError(Exception):
    """Base class of every error kdhd-drake raises on purpose."""


class ConfigError(KdhdError, ValueError):
    """A parameter has a value the toolkit cannot use.

    The message names the parameter, the value given and what was expected.
    """

    def __init__(self, parameter: str, value, expected: str):
        if getattr(value, "ndim", None) == 0:  # a NumPy scalar reads as a plain number
            value = value.item()
        self.parameter = parameter
        self.value = value
        self.expected = expected
        super().__init__(f"{parameter} = {value!r}: expected {expected}")


class WorkspaceError(KdhdError, ValueError):
    """A platform position is outside the workspace or too close to a singularity."""


class UnstableGainsError(KdhdError, ValueError):
    """The linear analysis before a run found gains the robot cannot hold stably (``--strict``)."""


class SimulationHealthError(KdhdError, RuntimeError):
    """A running simulation crossed a health threshold (closure, rotation, NaN)."""


class ScenarioWarning(UserWarning):
    """A scenario that sets two keys of which one is not used: which one wins, said."""


class StartPoseWarning(UserWarning):
    """The controller's first sample found the robot far from the reference (a start pose not set)."""
