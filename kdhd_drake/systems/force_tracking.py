"""Force tracking on top of the impedance: the reference moved along a direction from the force
error (:class:`~kdhd_drake.core.force_control.ForceLoop`), the other directions left to the impedance."""

from __future__ import annotations

import copy

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem

from ..core.force_control import ForceLoop


class ForceTracker(LeafSystem):
    """Inputs ``x_desired_in`` (the scenario's reference) and ``force_W`` (the force the robot
    applies on its environment, W frame: from a sensor, the observer or the contact); outputs
    ``x_desired`` (the reference with its position moved by Delta along ``direction_W``) and
    ``force`` ([the force along the direction, the setpoint, Delta]), from its state. Before
    ``t_start`` Delta stays 0. ``position``: the slice of x that is the position."""

    def __init__(self, loop: ForceLoop, direction_W, position: slice, nx: int, Ts: float, t_start: float = 0.0):
        super().__init__()
        n = np.asarray(direction_W, dtype=float)
        self._n, self._pos, self._Ts, self._t0 = n / np.linalg.norm(n), position, Ts, t_start
        self._x_in = self.DeclareVectorInputPort("x_desired_in", nx)
        self._f_in = self.DeclareVectorInputPort("force_W", 3)
        self._loop = self.DeclareAbstractState(AbstractValue.Make(loop))
        self._s = self.DeclareDiscreteState(3)  # [force along n, setpoint, Delta]
        self._setpoint = loop.setpoint
        self.DeclarePeriodicUnrestrictedUpdateEvent(Ts, 0.0, self._update)
        self.DeclareVectorOutputPort("x_desired", nx, self._calc_x,
                                     prerequisites_of_calc={self.discrete_state_ticket(self._s), self._x_in.ticket()})
        self.DeclareVectorOutputPort("force", 3, lambda c, o: o.SetFromVector(c.get_discrete_state(self._s).value()),
                                     prerequisites_of_calc={self.discrete_state_ticket(self._s)})

    def _calc_x(self, context, output):
        x = self._x_in.Eval(context).copy()
        x[self._pos] += context.get_discrete_state(self._s).value()[2] * self._n
        output.SetFromVector(x)

    def _update(self, context, state):
        f = float(self._n @ self._f_in.Eval(context))
        # A shallow copy: step() builds a new history array and never changes the old one in place,
        # so the context's loop stays as it was (Drake copies the state as well: the history an
        # array, each copy is one memcpy; core.force_control).
        loop = copy.copy(context.get_abstract_state(self._loop).get_value())
        delta = loop.step(f) if context.get_time() >= self._t0 - 1e-12 else 0.0
        state.get_mutable_abstract_state(self._loop).set_value(loop)
        state.get_mutable_discrete_state().get_mutable_vector(self._s).SetFromVector([f, self._setpoint, delta])
