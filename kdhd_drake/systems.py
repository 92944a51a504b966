"""Thin Drake systems around the pure cores: the impedance controller and the wrench source."""

from __future__ import annotations

from typing import Callable

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce
from pydrake.systems.framework import EventStatus, LeafSystem

from .control import ImpedanceControlLaw
from .errors import ConfigError, SimulationHealthError, WorkspaceError


class ImpedanceController(LeafSystem):
    """Discrete impedance controller (KD, KDHD or KDHDc) with a zero-order-hold output.

    Input ports: ``q_measured`` (num_q), ``x_desired`` (num_x, W frame); with the
    ``measured_velocity`` derivative also ``q_dot_measured`` and ``x_desired_dot``.
    Output ports: ``actuation`` (num_q, the effort on the plant), and for logging ``x_measured``,
    ``error``, ``error_dot``, ``error_frac`` (num_x each, W frame, the values of the last sample).

    Discrete state (one group each): the error history ((n + 1) x num_x, newest first; it also
    serves the backward difference), the effort pipeline (m + 1 efforts, newest first, for an
    actuation delay of m samples), the last sample's diagnostics (4 x num_x: x, e, e^(1),
    e^(alpha)) and the index k of the last sample (-1 before the first).

    Timing (the same for every law): the controller samples its inputs at t_k = k Ts and the effort
    tau_k computed from them acts on the plant on [t_k + m Ts, t_{k+1} + m Ts), m =
    ``actuation_delay_samples`` (default 0): an ideal sampler and zero-order hold. Drake updates all
    discrete states at t_k from the values before t_k, so a discrete plant stepping from t_k would
    see the previous effort if the output came from the state alone; instead, at a sample instant
    not yet processed, ``actuation`` computes tau_k from the inputs (the measured q at t_k, which
    the plant's state output gives without feedthrough from its actuation input). That sample is
    a cached output (``sample``), so the periodic update at t_k stores the very same result.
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
        self._Ts = law.gains.Ts
        rows, _ = law.history_shape
        self._history = self.DeclareDiscreteState(rows * nx)
        self._effort = self.DeclareDiscreteState((actuation_delay_samples + 1) * nq)
        self._diag = self.DeclareDiscreteState(4 * nx)
        self._last_k = self.DeclareDiscreteState(np.array([-1.0]))
        self._q_port = self.DeclareVectorInputPort("q_measured", nq)
        self._xd_port = self.DeclareVectorInputPort("x_desired", nx)
        self._use_velocity = law.derivative == "measured_velocity"
        if self._use_velocity:
            self._qdot_port = self.DeclareVectorInputPort("q_dot_measured", nq)
            self._xddot_port = self.DeclareVectorInputPort("x_desired_dot", nx)
        self.DeclarePeriodicDiscreteUpdateEvent(self._Ts, 0.0, self._update)
        self._sample_port = self.DeclareAbstractOutputPort(
            "sample", lambda: AbstractValue.Make((np.zeros(0), None)), self._calc_sample)
        self.DeclareVectorOutputPort("actuation", nq, self._calc_actuation)
        for k, name in enumerate(("x_measured", "error", "error_dot", "error_frac")):
            self.DeclareVectorOutputPort(
                name, nx,
                lambda c, o, k=k: o.SetFromVector(c.get_discrete_state(self._diag).value()[k * nx:(k + 1) * nx]),
                prerequisites_of_calc={self.discrete_state_ticket(self._diag)})

    @property
    def law(self) -> ImpedanceControlLaw:
        return self._law

    def _pending_sample(self, context) -> bool:
        """True at a sample instant t_k whose update has not run yet."""
        r = context.get_time() / self._Ts
        k = round(r)
        return abs(r - k) < 1e-6 and k > context.get_discrete_state(self._last_k).value()[0]

    def _calc_sample(self, context, output):
        """(new history, ControllerOutput) of a sample taken now."""
        law = self._law
        rows, nx = law.history_shape
        history = context.get_discrete_state(self._history).value().reshape(rows, nx)
        started = context.get_discrete_state(self._last_k).value()[0] >= 0
        q_dot = x_d_dot = None
        if self._use_velocity:
            q_dot = self._qdot_port.Eval(context)
            x_d_dot = self._xddot_port.Eval(context)
        q = self._q_port.Eval(context)
        try:
            output.set_value(law.step(history, started, q, self._xd_port.Eval(context), q_dot, x_d_dot))
        except WorkspaceError as err:
            raise SimulationHealthError(f"at t = {context.get_time():.4f} s the measured joint positions "
                                        f"{np.round(q, 6).tolist()} give no valid pose: {err}") from None

    def _calc_actuation(self, context, output):
        pipeline = context.get_discrete_state(self._effort).value()
        m, nq = self._delay, self._nq
        if self._pending_sample(context):
            # The pipeline after this sample's update, without waiting for it.
            if m == 0:
                output.SetFromVector(self._sample_port.Eval(context)[1].tau)
            else:
                output.SetFromVector(pipeline[(m - 1) * nq:m * nq])
        else:
            output.SetFromVector(pipeline[m * nq:(m + 1) * nq])

    def _update(self, context, discrete_state):
        history, out = self._sample_port.Eval(context)
        discrete_state.get_mutable_vector(self._history).SetFromVector(history.ravel())
        pipeline = context.get_discrete_state(self._effort).value()
        new = np.concatenate([out.tau, pipeline[:-self._nq]]) if self._delay else out.tau
        discrete_state.get_mutable_vector(self._effort).SetFromVector(new)
        discrete_state.get_mutable_vector(self._diag).SetFromVector(
            np.concatenate([out.x, out.e, out.e_dot, out.e_frac]))
        discrete_state.get_mutable_vector(self._last_k).SetFromVector([round(context.get_time() / self._Ts)])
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
