"""Thin Drake systems around the pure cores: the impedance controller and the wrench source."""

from __future__ import annotations

from typing import Callable

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce
from pydrake.systems.framework import EventStatus, LeafSystem

from .control import ImpedanceControlLaw
from .errors import ConfigError


class ImpedanceController(LeafSystem):
    """Discrete impedance controller (KD, KDHD or KDHDc) with a zero-order-hold output.

    Input ports: ``q_measured`` (num_q), ``x_desired`` (num_x, W frame); with the
    ``measured_velocity`` derivative also ``q_dot_measured`` and ``x_desired_dot``.
    Output ports: ``actuation`` (num_q, the held effort), and for logging ``x_measured``,
    ``error``, ``error_dot``, ``error_frac`` (num_x each, W frame, the values of the last sample).

    Discrete state (one group each): the error history ((n + 1) x num_x, newest first; it also
    serves the backward difference), the effort pipeline ((delay + 1) x num_q), the last sample's
    diagnostics (4 x num_x: x, e, e^(1), e^(alpha)) and a started flag.

    Timing: a periodic update every ``Ts`` from t = 0 samples the inputs at t_k = k Ts and stores
    tau_k. Drake updates all discrete states at t_k simultaneously from the values before t_k, so a
    discrete plant stepping from t_k still sees tau_{k-1}: tau_k acts on the plant from t_k + h
    (h = plant step) to t_{k+1} + h. With ``actuation_delay_samples = m`` it acts one m Ts later.
    The timing is the same for every law.
    """

    def __init__(self, law: ImpedanceControlLaw, actuation_delay_samples: int = 0):
        super().__init__()
        if isinstance(actuation_delay_samples, bool) or not isinstance(actuation_delay_samples, int) \
                or actuation_delay_samples < 0:
            raise ConfigError("actuation_delay_samples", actuation_delay_samples, "an integer >= 0")
        self._law = law
        kin = law.kinematics
        nq, nx = kin.num_q, kin.num_x
        self._nq, self._nx = nq, nx
        self._delay = actuation_delay_samples
        rows, _ = law.history_shape
        self._history = self.DeclareDiscreteState(rows * nx)
        self._effort = self.DeclareDiscreteState((actuation_delay_samples + 1) * nq)
        self._diag = self.DeclareDiscreteState(4 * nx)
        self._started = self.DeclareDiscreteState(1)
        self._q_port = self.DeclareVectorInputPort("q_measured", nq)
        self._xd_port = self.DeclareVectorInputPort("x_desired", nx)
        self._use_velocity = law.derivative == "measured_velocity"
        if self._use_velocity:
            self._qdot_port = self.DeclareVectorInputPort("q_dot_measured", nq)
            self._xddot_port = self.DeclareVectorInputPort("x_desired_dot", nx)
        self.DeclarePeriodicDiscreteUpdateEvent(law.gains.Ts, 0.0, self._update)
        self.DeclareVectorOutputPort(
            "actuation", nq,
            lambda c, o: o.SetFromVector(c.get_discrete_state(self._effort).value()[-nq:]),
            prerequisites_of_calc={self.discrete_state_ticket(self._effort)})
        for k, name in enumerate(("x_measured", "error", "error_dot", "error_frac")):
            self.DeclareVectorOutputPort(
                name, nx,
                lambda c, o, k=k: o.SetFromVector(c.get_discrete_state(self._diag).value()[k * nx:(k + 1) * nx]),
                prerequisites_of_calc={self.discrete_state_ticket(self._diag)})

    @property
    def law(self) -> ImpedanceControlLaw:
        return self._law

    def _update(self, context, discrete_state):
        law = self._law
        rows, nx = law.history_shape
        history = context.get_discrete_state(self._history).value().reshape(rows, nx)
        started = context.get_discrete_state(self._started).value()[0] > 0.5
        q = self._q_port.Eval(context)
        x_d = self._xd_port.Eval(context)
        q_dot = x_d_dot = None
        if self._use_velocity:
            q_dot = self._qdot_port.Eval(context)
            x_d_dot = self._xddot_port.Eval(context)
        history, out = law.step(history, started, q, x_d, q_dot, x_d_dot)
        discrete_state.get_mutable_vector(self._history).SetFromVector(history.ravel())
        pipeline = context.get_discrete_state(self._effort).value()
        # Pipeline: newest first; the output reads the last slot.
        new = np.concatenate([out.tau, pipeline[:-self._nq]]) if self._delay else out.tau
        discrete_state.get_mutable_vector(self._effort).SetFromVector(new)
        discrete_state.get_mutable_vector(self._diag).SetFromVector(
            np.concatenate([out.x, out.e, out.e_dot, out.e_frac]))
        discrete_state.get_mutable_vector(self._started).SetFromVector([1.0])
        return EventStatus.Succeeded()


class WrenchSource(LeafSystem):
    """An external wrench on one body, W frame, as a function of time.

    ``wrench_fn(t) -> (F_W [N], torque_W [N m])`` applied at the body origin. Output ports:
    ``spatial_forces`` (for the plant's applied-spatial-force input) and ``force_W`` (6: force then
    torque, for logging).
    """

    def __init__(self, plant, body, wrench_fn: Callable[[float], tuple], p_BoBq_B=(0.0, 0.0, 0.0)):
        super().__init__()
        self._body_index = body.index()
        self._fn = wrench_fn
        self._p = np.asarray(p_BoBq_B, dtype=float)
        self._last_key, self._last_value = None, None
        self.DeclareAbstractOutputPort(
            "spatial_forces", lambda: plant.get_applied_spatial_force_input_port().Allocate(),
            self._calc_spatial)
        self.DeclareVectorOutputPort("force_W", 6, self._calc_vector)

    def wrench(self, t: float) -> np.ndarray:
        F, T = self._fn(t)
        return np.concatenate([np.asarray(F, dtype=float), np.asarray(T, dtype=float)])

    def _calc_spatial(self, context, output):
        w = self.wrench(context.get_time())
        key = w.tobytes()
        if key != self._last_key:  # most wrenches are piecewise constant: rebuild only on change
            f = ExternallyAppliedSpatialForce()
            f.body_index = self._body_index
            f.p_BoBq_B = self._p
            f.F_Bq_W = SpatialForce(tau=w[3:], f=w[:3])
            self._last_value, self._last_key = [f], key
        output.set_value(self._last_value)

    def _calc_vector(self, context, output):
        output.SetFromVector(self.wrench(context.get_time()))


def step_wrench(force_W, torque_W=(0.0, 0.0, 0.0), t_start: float = 0.0) -> Callable[[float], tuple]:
    """A wrench that switches on at ``t_start`` [s] and stays."""
    F = np.asarray(force_W, dtype=float)
    T = np.asarray(torque_W, dtype=float)
    zero = np.zeros(3)
    return lambda t: (F, T) if t >= t_start else (zero, zero)
