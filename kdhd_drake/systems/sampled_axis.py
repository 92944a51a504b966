"""One axis of a sampled impedance law as a Drake system, for the Z-width's check by simulation:
the law (K, D, HD with the fractional filter of :mod:`kdhd_drake.core.discretizations`) on the
error e = -x (the reference at 0), its force applied ``delay`` samples late, held between samples."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import LeafSystem


class SampledAxisLaw(LeafSystem):
    """Input ``x`` (the axis' position); output ``f`` (the force on it), from the state. Every Ts:
    e_k = -x_k, e_dot by the backward difference, e^(alpha) by ``frac_filter``, f_k = K_eff e_k + D
    e_dot + HD e^(alpha) (eqs. 6, 10, 24 on one axis), applied at t_(k+d) (a shift register of
    ``delay`` samples). State: [e_(k-1), started, the filter's state, the d forces waiting, f out]."""

    def __init__(self, K_eff: float, D: float, HD: float, frac_filter, Ts: float, delay: int = 0):
        super().__init__()
        self._K, self._D, self._HD, self._f, self._Ts, self._d = float(K_eff), float(D), float(HD), frac_filter, float(Ts), int(delay)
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
        f = self._K * e + self._D * e_dot + self._HD * float(np.ravel(e_frac)[0])
        line = list(s[2 + self._nf:2 + self._nf + self._d]) + [f]  # (oldest first; the newest last)
        s[0] = e
        s[2:2 + self._nf] = fstate
        s[2 + self._nf:2 + self._nf + self._d] = line[1:] if self._d else []
        s[-1] = line[0]
        discrete_state.get_mutable_vector(self._state).SetFromVector(s)
