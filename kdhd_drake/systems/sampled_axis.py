"""One axis of a sampled impedance law as a Drake system, for the Z-width's check by simulation:
the law (its 1 x 1 gains, with the fractional filter of :mod:`kdhd_drake.core.discretizations`)
on the error e = -x (the reference at 0), its force applied ``delay`` samples late, held between
samples."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import LeafSystem

from ..core.impedance import impedance_wrench


class SampledAxisLaw(LeafSystem):
    """Input ``x`` (the axis' position); output ``f`` (the force on it), from the state. Every Ts:
    e_k = -x_k, e_dot by the backward difference, e^(alpha) by ``frac_filter``, f_k the law's
    (:func:`~kdhd_drake.core.impedance.impedance_wrench` of the 1 x 1 ``gains``), applied at
    t_(k+d) (a shift register of ``delay`` samples). State: [e_(k-1), started, the filter's state,
    the d forces waiting, f out]."""

    def __init__(self, gains, frac_filter, delay: int = 0):
        super().__init__()
        Ts = gains.Ts
        self._gains, self._f, self._Ts, self._d = gains, frac_filter, float(Ts), int(delay)
        self._nf = frac_filter.state_size
        self._x_in = self.DeclareVectorInputPort("x", 1)
        self._state = self.DeclareDiscreteState(2 + self._nf + self._d + 1)
        self.DeclarePeriodicDiscreteUpdateEvent(Ts, 0.0, self._update)
        self.DeclareVectorOutputPort("f", 1, lambda c, o: o.SetAtIndex(0, c.get_discrete_state(self._state).value()[-1]),
                                     prerequisites_of_calc={self.discrete_state_ticket(self._state)})

    def _update(self, context, discrete_state):
        s = context.get_discrete_state(self._state).value().copy()
        e = -float(self._x_in.Eval(context)[0])
        if s[1] == 0.0:  # the first sample: no start-up kick (the history as if e had been constant)
            s[0], s[1] = e, 1.0
            s[2:2 + self._nf] = self._f.initial_state(np.array([e]))
        e_dot = (e - s[0]) / self._Ts
        fstate, e_frac = self._f.step(s[2:2 + self._nf], np.array([e]))
        f = float(impedance_wrench(self._gains, np.array([e]), np.array([e_dot]), np.ravel(e_frac))[0])
        line = list(s[2 + self._nf:2 + self._nf + self._d]) + [f]  # (oldest first; the newest last)
        s[0] = e
        s[2:2 + self._nf] = fstate
        s[2 + self._nf:2 + self._nf + self._d] = line[1:] if self._d else []
        s[-1] = line[0]
        discrete_state.get_mutable_vector(self._state).SetFromVector(s)
