"""The impedance controller (KD, KDHD or KDHDc) as a discrete Drake system around the pure law."""

from __future__ import annotations

import math

import numpy as np
from pydrake.systems.framework import EventStatus, LeafSystem

from ..core.control import ImpedanceControlLaw
from ..core.errors import ConfigError, SimulationHealthError, WorkspaceError

DIAGNOSTICS = ("x_desired_sampled", "x_measured", "error", "error_dot", "error_frac")


def sample_lead_for(plant_step: float) -> float:
    """How long before t_k the controller samples [s]: half a plant step for a discrete plant (its
    state already holds q(t_k) then), 0 for a continuous plant (time_step = 0)."""
    return 0.5 * plant_step if plant_step > 0 else 0.0


class ImpedanceController(LeafSystem):
    """Discrete impedance controller with a zero-order-hold output, every output from its state.

    Input ports: ``q_measured`` (num_q), ``x_desired`` (num_x, W frame); with the
    ``measured_velocity`` derivative also ``q_dot_measured`` and ``x_desired_dot``.
    Output ports (each a discrete-state group, evaluated by Drake without calling Python):
    ``actuation`` (num_q, the effort on the plant), and the last sample's ``x_desired_sampled``,
    ``x_measured``, ``error``, ``error_dot``, ``error_frac`` (num_x each, W frame).

    Timing (the same for every law): sample k reads q(t_k) and x_d(t_k), t_k = k Ts, and its effort
    tau_k acts on the plant on [t_k + m Ts, t_{k+1} + m Ts), m = ``actuation_delay_samples``: an
    ideal sampler and zero-order hold. The update of sample k runs at t_k - ``sample_lead``
    (sample 0 at initialization). With a discrete plant of step h, ``sample_lead = h/2``
    (:func:`sample_lead_for`): the plant's step that ends at t_k has already run, so its state holds
    q(t_k), and tau_k is in this system's state before the plant's step from t_k reads it. With a
    continuous plant, ``sample_lead = 0``. The ``x_desired`` input must then hold x_d(t_k) at
    t_k - sample_lead: :func:`~kdhd_drake.systems.reference_source.sampled_reference_source` makes
    such a source from any trajectory.

    Discrete state: the error history ((n + 1) x num_x, newest first; it also serves the backward
    difference), the efforts not yet applied (m x num_q, newest first), the applied effort, and
    the diagnostics.
    """

    def __init__(self, law: ImpedanceControlLaw, actuation_delay_samples: int = 0, sample_lead: float = 0.0):
        super().__init__()
        if isinstance(actuation_delay_samples, bool) or not isinstance(actuation_delay_samples, int) \
                or actuation_delay_samples < 0:
            raise ConfigError("actuation_delay_samples", actuation_delay_samples, "an integer >= 0")
        Ts = law.gains.Ts
        if not (isinstance(sample_lead, (int, float)) and math.isfinite(sample_lead) and 0 <= sample_lead < Ts):
            raise ConfigError("sample_lead", sample_lead, f"a time in [0, Ts = {Ts:g}) s")
        self._law = law
        nq, nx = law.kinematics.num_q, law.kinematics.num_x
        self._nq, self._nx = nq, nx
        self._delay = actuation_delay_samples
        self._Ts, self._lead = Ts, float(sample_lead)
        rows, _ = law.history_shape
        self._history = self.DeclareDiscreteState(rows * nx)
        self._pending = self.DeclareDiscreteState(actuation_delay_samples * nq) if actuation_delay_samples else None
        self._actuation = self.DeclareDiscreteState(nq)
        self._diag = [self.DeclareDiscreteState(nx) for _ in DIAGNOSTICS]
        self._q_port = self.DeclareVectorInputPort("q_measured", nq)
        self._xd_port = self.DeclareVectorInputPort("x_desired", nx)
        self._use_velocity = law.derivative == "measured_velocity"
        if self._use_velocity:
            self._qdot_port = self.DeclareVectorInputPort("q_dot_measured", nq)
            self._xddot_port = self.DeclareVectorInputPort("x_desired_dot", nx)
        self.DeclareInitializationDiscreteUpdateEvent(lambda c, s: self._sample(c, s, started=False))
        self.DeclarePeriodicDiscreteUpdateEvent(Ts, Ts - self._lead, lambda c, s: self._sample(c, s, started=True))
        self.DeclareStateOutputPort("actuation", self._actuation)
        for name, group in zip(DIAGNOSTICS, self._diag):
            self.DeclareStateOutputPort(name, group)

    @property
    def law(self) -> ImpedanceControlLaw:
        return self._law

    @property
    def sample_lead(self) -> float:
        """How long before each sample instant t_k the update runs [s]."""
        return self._lead

    def sample_time(self, context) -> float:
        """t_k of the sample whose update runs at the context's time."""
        return round((context.get_time() + self._lead) / self._Ts) * self._Ts

    def _sample(self, context, discrete_state, started: bool):
        law = self._law
        rows, nx = law.history_shape
        history = context.get_discrete_state(self._history).value().reshape(rows, nx)
        q_dot = x_d_dot = None
        if self._use_velocity:
            q_dot = self._qdot_port.Eval(context)
            x_d_dot = self._xddot_port.Eval(context)
        q = self._q_port.Eval(context)
        x_d = self._xd_port.Eval(context)
        try:
            history, out = law.step(history, started, q, x_d, q_dot, x_d_dot)
        except WorkspaceError as err:
            raise SimulationHealthError(f"at t = {self.sample_time(context):.4f} s the measured joint positions "
                                        f"{np.round(q, 6).tolist()} give no valid pose: {err}") from None
        discrete_state.get_mutable_vector(self._history).SetFromVector(history.ravel())
        applied = out.tau
        if self._delay:
            pending = context.get_discrete_state(self._pending).value()
            applied = pending[(self._delay - 1) * self._nq:]  # tau_{k-m}
            discrete_state.get_mutable_vector(self._pending).SetFromVector(
                np.concatenate([out.tau, pending[:-self._nq]]))
        discrete_state.get_mutable_vector(self._actuation).SetFromVector(applied)
        for group, value in zip(self._diag, (x_d, out.x, out.e, out.e_dot, out.e_frac)):
            discrete_state.get_mutable_vector(group).SetFromVector(value)
        return EventStatus.Succeeded()
