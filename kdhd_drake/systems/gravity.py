"""tau_out = tau + sign tau_g(q): gravity compensation moved across a message bus.

A robot whose own controller compensates gravity (Franka's FCI, KUKA's FRI) wants efforts without
it: the controller side removes tau_g (sign -1) before the command is sent, the simulated robot
adds it back (sign +1) as the arm's firmware does. tau_g is the kinematics' own
``gravity_effort`` (eqs. 10, 14, 24), in one place.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem


class GravityEffortAdder(LeafSystem):
    """Inputs ``tau`` and ``q`` (num_q each); output ``tau_out`` = tau + sign tau_g(q) (direct feedthrough)."""

    def __init__(self, kinematics, sign: float):
        super().__init__()
        if sign not in (1.0, -1.0):
            raise ValueError(f"sign: {sign!r}, expected +1 or -1")
        self._kin, self._sign = kinematics, float(sign)
        n = kinematics.num_q
        self._tau = self.DeclareVectorInputPort("tau", n)
        self._q = self.DeclareVectorInputPort("q", n)
        self.DeclareVectorOutputPort("tau_out", BasicVector(n), self._calc)

    def _calc(self, context, output):
        q = np.asarray(self._q.Eval(context), dtype=float)
        x = self._kin.forward(q) if self._kin.kind == "parallel" else None
        tau_g = self._kin.gravity_effort(q, x)
        output.SetFromVector(np.asarray(self._tau.Eval(context)) + self._sign * tau_g)


def with_gravity(builder, kinematics, q_port, torque_port, sign: float):
    """torque + sign tau_g(q), tau_g from ``kinematics`` (the model the controller uses): a
    :class:`GravityEffortAdder` in ``builder``, wired to the two ports; its output port."""
    add = builder.AddSystem(GravityEffortAdder(kinematics, sign))
    builder.Connect(torque_port, add.GetInputPort("tau"))
    builder.Connect(q_port, add.GetInputPort("q"))
    return add.GetOutputPort("tau_out")
