"""A health check of any robot: every period it evaluates a robot's own check on the plant's state
and stops the run with a named error (SimulationHealthError) when the check finds a fault."""

from __future__ import annotations

from typing import Callable, Optional

import numpy as np
from pydrake.systems.framework import EventStatus, LeafSystem

from ..core.errors import SimulationHealthError


class HealthObserver(LeafSystem):
    """Input ``plant_state``; every ``check_period`` seconds ``check(plant_context)`` (a plant
    context this system owns, set to the state) returns None (healthy) or what is wrong, which
    stops the run as a SimulationHealthError saying when. A non-finite state always stops it."""

    def __init__(self, plant, check: Callable[[object], Optional[str]], check_period: float):
        super().__init__()
        self._plant, self._check_fn = plant, check
        self._plant_context = plant.CreateDefaultContext()
        self.DeclareVectorInputPort("plant_state", plant.num_positions() + plant.num_velocities())
        self.DeclarePeriodicPublishEvent(check_period, 0.0, self._check)
        self.muted = False  # (the bus robot's reflex: a fault found is not found again until its recovery)
        self.faults = None  # a list: faults are noted there instead of stopping the run

    def _check(self, context):
        if self.muted:
            return EventStatus.Succeeded()
        t = context.get_time()
        state = self.get_input_port(0).Eval(context)
        if not np.isfinite(state).all():
            return self._fault(not_finite_words(t))
        self._plant.SetPositionsAndVelocities(self._plant_context, state)
        fault = self._check_fn(self._plant_context)
        if fault:
            return self._fault(f"at t = {t:.4f} s {fault}")
        return EventStatus.Succeeded()

    def _fault(self, what: str):
        return fault(self, what)


def not_finite_words(t: float) -> str:
    """What an observer says of a plant state that is not finite (every observer's first check)."""
    return f"the plant state is not finite at t = {t:.4f} s"


def fault(observer, what: str):
    """A health observer's fault: stop the run (SimulationHealthError), or, with ``observer.faults``
    a list (the bus robot's reflex), note it there and mute the observer until its recovery."""
    if observer.faults is None:
        raise SimulationHealthError(what)
    observer.faults.append(what)
    observer.muted = True
    return EventStatus.Succeeded()
