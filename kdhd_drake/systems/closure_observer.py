"""Validation signals of a closed-chain robot from the simulator, and a health check that stops a
run whose loops open, whose platform turns, or whose state is not finite."""

from __future__ import annotations

import math
from typing import Callable

import numpy as np
from pydrake.systems.framework import EventStatus, LeafSystem

from .health_observer import fault, not_finite_words


class ClosureObserver(LeafSystem):
    """Not what a controller may use: ground truth from the plant, and a health check.

    ``measure(plant_context) -> (x_W [m], closure error [m], rotation [rad])`` evaluates the
    robot's own closure measure in a plant context this system owns. Input ``plant_state``; output
    ``platform_state`` (x_W (3), closure error, rotation angle).

    With ``check_period`` > 0 it checks, every ``check_period`` seconds, that the state is finite,
    the closure error is at most ``max_closure_m`` and the rotation at most ``max_rotation_rad``;
    otherwise it raises SimulationHealthError (what, when, by how much), which stops the run.
    (An exception rather than ``EventStatus.Failed``, so that the error says what, when and by how
    much, and reaches the caller as a SimulationHealthError.)
    """

    def __init__(self, plant, measure: Callable, check_period: float = 0.0, max_closure_m: float = 1e-4,
                 max_rotation_rad: float = 1e-3):
        super().__init__()
        self._plant, self._measure = plant, measure
        self._plant_context = plant.CreateDefaultContext()
        self.DeclareVectorInputPort("plant_state", plant.num_positions() + plant.num_velocities())
        self.DeclareVectorOutputPort("platform_state", 5, self._calc,
                                     prerequisites_of_calc={self.get_input_port(0).ticket()})
        self._max_closure, self._max_rotation = max_closure_m, max_rotation_rad
        if check_period > 0:
            self.DeclarePeriodicPublishEvent(check_period, 0.0, self._check)
        self.muted = False  # (the bus robot's reflex: a fault found is not found again until its recovery)
        self.faults = None  # a list: faults are noted there instead of stopping the run

    def _measured(self, context):
        """(x_W, closure error, rotation) at the input's state, or None where it is not finite."""
        state = self.get_input_port(0).Eval(context)
        if not np.isfinite(state).all():
            return None
        self._plant.SetPositionsAndVelocities(self._plant_context, state)
        return self._measure(self._plant_context)

    def _calc(self, context, output):
        measured = self._measured(context)
        if measured is None:
            output.SetFromVector(np.full(5, np.nan))
            return
        x, closure, angle = measured
        output.SetFromVector(np.concatenate([x, [closure, angle]]))

    def _check(self, context):  # (measured here, not through the output port: one call from Drake, not two)
        if self.muted:
            return EventStatus.Succeeded()
        t = context.get_time()
        measured = self._measured(context)
        if measured is None or not (math.isfinite(measured[1]) and math.isfinite(measured[2])):
            return self._fault(not_finite_words(t))
        _, closure, angle = measured
        if closure > self._max_closure:
            return self._fault(f"loop-closure error {closure:.3g} m at t = {t:.4f} s exceeds "
                               f"health.max_closure_m = {self._max_closure:g} m")
        if angle > self._max_rotation:
            return self._fault(f"platform rotation {angle:.3g} rad at t = {t:.4f} s exceeds "
                               f"health.max_rotation_rad = {self._max_rotation:g} rad")
        return EventStatus.Succeeded()

    def _fault(self, what: str):
        return fault(self, what)
