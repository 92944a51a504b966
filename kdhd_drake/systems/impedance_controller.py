"""The impedance controller (KD, KDHD or KDHDc) as a discrete Drake system around the pure law."""

from __future__ import annotations

import math
import warnings

import numpy as np
from pydrake.systems.framework import EventStatus, LeafSystem

from ..core.compiled import CompiledLaw, check_implementation, compilable
from ..core.control import ImpedanceControlLaw, check_delays
from ..core.errors import SimulationHealthError, StartPoseWarning, WorkspaceError
from ..core.hardware import ActuatorLimits, EncoderModel
from ..core.health import Fault

# The "diagnostics" output, in order: the poses (num_x each), the error and its derivatives
# (num_e each), then num_q each.
POSES = ("x_desired_sampled", "x_measured")
DIAGNOSTICS = POSES + ("error", "error_dot", "error_frac")
JOINT_DIAGNOSTICS = ("q_used", "effort_commanded")




def diagnostics_layout(num_x: int, num_e: int, num_q: int) -> dict:
    """Where each of :data:`DIAGNOSTICS` and :data:`JOINT_DIAGNOSTICS` lies in the "diagnostics"
    vector: name -> slice (the poses num_x long, the errors num_e, the joint vectors num_q)."""
    sizes = [num_x if name in POSES else num_e for name in DIAGNOSTICS] + [num_q] * len(JOINT_DIAGNOSTICS)
    ends = np.cumsum(sizes).tolist()
    return {name: slice(end - size, end) for name, size, end in zip(DIAGNOSTICS + JOINT_DIAGNOSTICS, sizes, ends)}


_ONE = np.ones(1)
_NO_ARRAY = np.zeros(0)  # (an input the law does not read)
_SUCCEEDED = EventStatus.Succeeded()  # (made once: every sample returns it)


class ImpedanceController(LeafSystem):
    """Discrete impedance controller with a zero-order-hold output, every output from its state.

    Input ports: ``q_measured`` (num_q), ``x_desired`` (the pose, num_x, W frame: see
    :mod:`kdhd_drake.core.task_space`); with the ``measured_velocity`` derivative also
    ``q_dot_measured`` and ``x_desired_dot`` (the reference's twist, num_e), and
    ``q_dot_measured`` when the kinematics' effort needs it (a null-space term). Or, one port
    read a sample (a scenario's own diagram, :func:`kdhd_drake.scenario.diagram.add_scenario`):
    with ``plant_state_selection`` = (q_index, v_index, size) the input ``plant_state`` (the
    plant's state, q and q_dot picked from it by index, as :class:`~.joint_sensors.JointSensors`
    does) in place of ``q_measured`` and ``q_dot_measured``; with ``reference_samples`` = (x_d
    rows, twist rows or None), the reference at t_k = k Ts computed beforehand, row k at sample k
    (beyond the last row the last), in place of ``x_desired`` and ``x_desired_dot``. The same
    numbers either way.
    Output ports from state (evaluated by Drake without calling Python): ``actuation`` (num_q, the
    effort on the plant) and ``diagnostics`` (the last sample's x_d, x (num_x each), e, e^(1),
    e^(alpha) (num_e each), W frame, in the order of :data:`DIAGNOSTICS`; then the joint positions the law used
    and the effort it commanded, num_q each). The first five, one port each
    (``x_desired_sampled``, ``x_measured``, ``error``, ``error_dot``, ``error_frac``), are sliced
    from that state in Python when evaluated (for a user's own diagram; a logger of
    ``diagnostics`` costs no Python).

    Implementation: ``implementation="compiled"`` steps the law's compiled twin
    (:class:`~kdhd_drake.core.compiled.CompiledLaw`: one C++ call that writes this system's state
    in place), ``"python"`` the law itself (its specification; the same numbers to round-off);
    None (the default): compiled where the law's kinematics has a compiled model, else Python.

    Timing (the same for every law and both plant kinds): sample k reads q(t_k) and x_d(t_k),
    t_k = k Ts, and its effort tau_k acts on the plant on [t_k + m Ts + d, t_{k+1} + m Ts + d), m =
    ``actuation_delay_samples``, d = ``computation_delay`` in [0, Ts): an ideal sampler and
    zero-order hold. The sample is a periodic *unrestricted* update at t_k: Drake's Simulator
    handles the unrestricted updates due at a time before the discrete ones, so a discrete plant's
    step from t_k (a discrete update at t_k) reads tau_k from this system's state, and a continuous
    plant integrates from t_k with it; both read q(t_k) before it changes. With d > 0 a second
    update at t_k + d moves tau_k to the output. A logger's periodic publish at t_k runs before the
    updates at t_k, so it sees the sample of t_{k-1}.

    Orientation (a full pose): with ``max_orientation_error_rad`` the run stops (SimulationHealthError)
    when the orientation error's angle exceeds it, before the branch cut at pi.

    Start: the first sample's error should be near zero (the robot set at rest at x_d(0), e.g. with
    ``Robot.set_start``); above ``start_error_tolerance`` (m or rad, largest component; None: no
    check) the controller warns (:class:`~kdhd_drake.core.errors.StartPoseWarning`) that it is
    about to pull the robot there from afar.

    Hardware (off by default, then bit for bit the ideal controller): ``encoder`` turns the true
    q(t_k) into what an encoder reports (counts, noise, filter); ``actuators`` limits the effort
    (force, slew rate) before it is applied.

    Gravity by the robot (``robot_gravity``: the kinematics whose tau_g the robot adds, as a
    torque-controlled arm's firmware does: Franka's FCI, KUKA's FRI): the delays and the actuators'
    limits then act on the command alone, tau_k - tau_g(q_k), and the robot adds tau_g(q_j) of the
    newest sample j to whatever command it applies, undelayed (the command of sample k acts with
    tau_g of sample k + m; from the start, the robot holds itself). Without a delay or a limit
    this is the same effort, and the controller does not split it.

    Discrete state: the error history ((n + 1) x num_x, newest first; it also serves the backward
    difference), the efforts not yet applied (m x num_q, newest first), the applied effort, the
    diagnostics, and, when used, the encoder filter's state, the last limited effort and the
    effort waiting for its computation delay.
    """

    def __init__(self, law: ImpedanceControlLaw, actuation_delay_samples: int = 0, computation_delay: float = 0.0,
                 encoder: EncoderModel | None = None, actuators: ActuatorLimits | None = None,
                 start_error_tolerance: float | None = 0.05, max_orientation_error_rad: float | None = None,
                 live_gains: bool = False, implementation: str | None = None, plant_state_selection=None,
                 reference_samples=None, health_check=None, robot_gravity=None):
        super().__init__()
        # Live gains (the interactive mode): an abstract input port "gains" carrying ImpedanceGains,
        # read at each sample; a new value takes effect at that sample. The controller then steps a
        # law of its own (a copy), so the given law, and whoever shares it, keeps its gains.
        self._live = bool(live_gains)
        if self._live:
            import copy

            law = copy.copy(law)
        self.gain_changes = []  # (t, previous ImpedanceGains, new ImpedanceGains) of every change taken
        self._start_tolerance = start_error_tolerance
        task = law.kinematics.task
        self._orientation = (np.flatnonzero(task.rotational) if task.full_pose and max_orientation_error_rad
                             else None)
        self._max_orientation = max_orientation_error_rad
        Ts = law.gains.Ts
        actuation_delay_samples, computation_delay = check_delays(actuation_delay_samples, computation_delay, Ts)
        self._law = law
        # implementation "compiled": the law's compiled twin steps (kdhd_drake.core.compiled), writing
        # straight into this system's state; "python": the law itself (its specification); None:
        # compiled where it can be (the laws built, the kinematics with a compiled model), else python.
        if implementation is None:
            implementation = "compiled" if compilable(law) else "python"
        self.implementation = check_implementation(implementation)
        self._compiled = CompiledLaw(law) if implementation == "compiled" else None
        self._native_step = None if self._compiled is None else self._compiled.native.step
        # The robot's health check in the sample (core.health.HealthCheck): inside the compiled call,
        # or the Python specification after the Python law's step; a fault stops the run.
        self._health, self._health_k = health_check, 0
        if health_check is not None and self._compiled is not None:
            self._compiled.native.set_health(int(health_check.every), np.ascontiguousarray(health_check.limits, dtype=float))
        nq, nx, ne = law.kinematics.num_q, law.kinematics.num_x, law.kinematics.num_e
        self._nq = nq
        self._delay = actuation_delay_samples
        self._Ts = Ts
        self._encoder = None if encoder is None or encoder.ideal else encoder
        self._actuators = None if actuators is None or actuators.ideal else actuators
        self._history = self.DeclareDiscreteState(law.state_size)
        self._pending = self.DeclareDiscreteState(actuation_delay_samples * nq) if actuation_delay_samples else None
        self._actuation = self.DeclareDiscreteState(nq)
        layout = diagnostics_layout(nx, ne, nq)
        self._e_part, self._tau_part = layout["error"], layout["effort_commanded"]
        self._diag = self.DeclareDiscreteState(layout[JOINT_DIAGNOSTICS[-1]].stop)
        self._started = self.DeclareDiscreteState(1)  # 0 before the first sample, then 1
        self._filtered = self.DeclareDiscreteState(nq) if self._encoder is not None else None
        self._limited = self.DeclareDiscreteState(nq) if self._actuators is not None else None
        self._ready = self.DeclareDiscreteState(nq) if computation_delay > 0 else None
        self._direct = self._actuators is None and not self._delay and self._ready is None
        # (gravity by the robot: only where a delay or a limit stands between; see the class's doc)
        self._robot_gravity = None if self._direct else robot_gravity
        self._x_part = layout["x_measured"]
        self._gravity_now = self.DeclareDiscreteState(nq) if self._robot_gravity is not None and self._ready is not None else None
        self._scratch = np.zeros(nq)
        self._use_velocity = law.derivative == "measured_velocity"
        self._use_q_dot = self._use_velocity or law.kinematics.needs_joint_velocity
        # The measurement: q (and q_dot) on ports of their own, or picked from the plant's state on
        # one port (plant_state_selection); the reference: x_d (and its twist) on ports, or sampled
        # beforehand (reference_samples). Each port is one evaluation from Python a sample, so a
        # scenario's own diagram takes both of the second kind (docs/performance.md: what it saves).
        self._state_port = None
        if plant_state_selection is None:
            self._q_port = self.DeclareVectorInputPort("q_measured", nq)
            if self._use_q_dot:
                self._qdot_port = self.DeclareVectorInputPort("q_dot_measured", nq)
        else:
            q_index, v_index, state_size = plant_state_selection
            self._q_index, self._v_index = np.asarray(q_index, dtype=int), np.asarray(v_index, dtype=int)
            if self._q_index.shape != (nq,) or self._v_index.shape != (nq,):
                raise ValueError(f"plant_state_selection: {nq} position and {nq} velocity indices, not "
                                 f"{self._q_index.shape} and {self._v_index.shape}")
            self._state_port = self.DeclareVectorInputPort("plant_state", int(state_size))
        self._x_d_rows = self._x_d_dot_rows = None
        if reference_samples is None:
            self._xd_port = self.DeclareVectorInputPort("x_desired", nx)
            if self._use_velocity:
                self._xddot_port = self.DeclareVectorInputPort("x_desired_dot", ne)
        else:
            x_d_rows, x_d_dot_rows = reference_samples
            self._x_d_rows = np.ascontiguousarray(x_d_rows, dtype=float)
            if self._x_d_rows.ndim != 2 or self._x_d_rows.shape[1] != nx or not len(self._x_d_rows):
                raise ValueError(f"reference_samples: rows of x_d ({nx} each), not an array of shape {self._x_d_rows.shape}")
            if self._use_velocity:
                self._x_d_dot_rows = np.ascontiguousarray(x_d_dot_rows, dtype=float)
                if self._x_d_dot_rows.shape != (len(self._x_d_rows), ne):
                    raise ValueError(f"reference_samples: the twist's rows ({len(self._x_d_rows)} x {ne}), not "
                                     f"{self._x_d_dot_rows.shape}")
            self._last_row = len(self._x_d_rows) - 1
        if self._live:
            from pydrake.common.value import AbstractValue

            self._gains_port = self.DeclareAbstractInputPort("gains", AbstractValue.Make(law.gains))
            self._gains_used = None
        self.DeclarePeriodicUnrestrictedUpdateEvent(Ts, 0.0, self._sample)
        if self._ready is not None:
            self.DeclarePeriodicUnrestrictedUpdateEvent(Ts, computation_delay, self._apply_ready)
        self.DeclareStateOutputPort("actuation", self._actuation)
        self.DeclareStateOutputPort("diagnostics", self._diag)
        for name in DIAGNOSTICS:
            part = layout[name]
            self.DeclareVectorOutputPort(
                name, part.stop - part.start, lambda c, o, part=part: o.SetFromVector(c.get_discrete_state(self._diag).value()[part]),
                prerequisites_of_calc={self.discrete_state_ticket(self._diag)})

    @property
    def law(self) -> ImpedanceControlLaw:
        return self._law

    def _sample(self, context, state):
        law = self._law
        discrete_state = state.get_mutable_discrete_state()
        started = context.get_discrete_state(self._started).GetAtIndex(0) > 0
        history = context.get_discrete_state(self._history).value()
        q_dot = x_d_dot = None
        if self._state_port is None:
            if self._use_q_dot:
                q_dot = self._qdot_port.Eval(context)
            q = self._q_port.Eval(context)
        else:  # (one evaluation: the plant's state, q and q_dot picked from it)
            plant_state = self._state_port.Eval(context)
            q = plant_state[self._q_index]
            if self._use_q_dot:
                q_dot = plant_state[self._v_index]
        k = None
        if self._x_d_rows is None:
            x_d = self._xd_port.Eval(context)
            if self._use_velocity:
                x_d_dot = self._xddot_port.Eval(context)
        else:  # (sample k's row; beyond the last, the last: the reference's end value, held)
            k = round(context.get_time() / self._Ts)
            row = min(k, self._last_row)
            x_d = self._x_d_rows[row]
            if self._use_velocity:
                x_d_dot = self._x_d_dot_rows[row]
        if self._encoder is not None:
            if k is None:
                k = round(context.get_time() / self._Ts)
            q = self._encoder.filter(self._encoder.measure(q, k), context.get_discrete_state(self._filtered).value(),
                                     started)
            discrete_state.get_mutable_vector(self._filtered).SetFromVector(q)
        if self._live:  # a new ImpedanceGains on the port takes effect at this sample
            gains = self._gains_port.Eval(context)
            if gains is not self._gains_used:
                if self._gains_used is not None:
                    self.gain_changes.append((context.get_time(), self._gains_used, gains))
                # (another alpha or n: the filter's history carried over, kdhd_drake.core.discretizations)
                history = (law if self._compiled is None else self._compiled).set_gains(gains, history)
                self._gains_used = gains
        diag = None
        try:
            if self._compiled is not None:  # one compiled call, into this system's state
                diag = discrete_state.get_mutable_vector(self._diag).get_mutable_value()
                tau_out = (discrete_state.get_mutable_vector(self._actuation).get_mutable_value() if self._direct
                           else self._scratch)  # (the applied effort itself when nothing stands between)
                history_out = discrete_state.get_mutable_vector(self._history).get_mutable_value()
                if started:  # (the native call itself; CompiledLaw.step_into adds a first sample's start)
                    angle = self._native_step(history, True, q, x_d, _NO_ARRAY if q_dot is None else q_dot,
                                              _NO_ARRAY if x_d_dot is None else x_d_dot, history_out, diag, tau_out)
                    if angle != angle:  # (no pose: the specification's WorkspaceError, saying why)
                        self._compiled.step_into(history, True, q, x_d, q_dot, x_d_dot, history_out, diag, tau_out)
                else:
                    angle = self._compiled.step_into(history, False, q, x_d, q_dot, x_d_dot, history_out, diag, tau_out)
                    e = diag[self._e_part]
            else:
                history, out = law.step(history, started, q, x_d, q_dot, x_d_dot)
                tau, e = out.tau, out.e
        except WorkspaceError as err:
            raise SimulationHealthError(f"at t = {context.get_time():.4f} s the measured joint positions "
                                        f"{np.round(q, 6).tolist()} give no valid pose: {err}") from err
        if diag is None:
            discrete_state.get_mutable_vector(self._history).SetFromVector(history.ravel())
        if self._health is not None and (diag is None or angle < 0.0):  # (compiled: Python only on a fault)
            fault = Fault(*self._compiled.native.fault) if diag is not None else self._due_fault(started, q, out.x)
            if fault is not None:
                raise SimulationHealthError(f"at t = {context.get_time():.4f} s {self._health.words(fault)}")
        if self._orientation is not None:
            if diag is None:
                angle = float(np.linalg.norm(e[self._orientation]))
                if law.kinematics.task.orientation_error == "quaternion":
                    angle = 2.0 * math.asin(min(angle, 1.0))
            if angle > self._max_orientation:
                raise SimulationHealthError(
                    f"at t = {context.get_time():.4f} s the orientation error is {angle:.3f} rad, above "
                    f"health.max_orientation_error_rad = {self._max_orientation:g} (near pi the error flips and the "
                    "restoring torque reverses)")
        if not started and self._start_tolerance is not None and np.max(np.abs(e)) > self._start_tolerance:
            warnings.warn(StartPoseWarning(
                f"the first sample (t = {context.get_time():.4g} s) has an error of {np.round(e, 4).tolist()} "
                f"(x_d - x, m or rad), above start_error_tolerance = {self._start_tolerance:g}: the robot does not "
                "start at its reference. Set its start pose (e.g. robot.set_start(handles, plant_context, x_d(0))) "
                "or expect a large effort at the first samples"), stacklevel=2)
        if diag is not None and self._direct:  # the compiled law wrote the applied effort too
            if not started:
                discrete_state.get_mutable_vector(self._started).SetFromVector(_ONE)
            return _SUCCEEDED
        applied = tau if diag is None else np.array(diag[self._tau_part])
        tau_g = None
        if self._robot_gravity is not None:  # the command alone, the robot's tau_g(q_k) added below
            tau_g = self._robot_gravity.gravity_effort(q, out.x if diag is None else np.array(diag[self._x_part]))
            applied = applied - tau_g
        if self._actuators is not None:
            previous = context.get_discrete_state(self._limited).value() if started else np.zeros(self._nq)
            applied = self._actuators.apply(applied, previous)
            discrete_state.get_mutable_vector(self._limited).SetFromVector(applied)
        if self._delay:
            pending = context.get_discrete_state(self._pending).value()
            discrete_state.get_mutable_vector(self._pending).SetFromVector(np.concatenate([applied, pending[:-self._nq]]))
            applied = pending[(self._delay - 1) * self._nq:]  # tau_{k-m}
        if self._ready is not None:
            if tau_g is not None:  # until t_k + d the command applied so far, with the robot's newest tau_g
                discrete_state.get_mutable_vector(self._actuation).SetFromVector(context.get_discrete_state(self._ready).value() + tau_g)
                discrete_state.get_mutable_vector(self._gravity_now).SetFromVector(tau_g)
            discrete_state.get_mutable_vector(self._ready).SetFromVector(applied)
        else:
            discrete_state.get_mutable_vector(self._actuation).SetFromVector(applied if tau_g is None else applied + tau_g)
        if diag is None:
            discrete_state.get_mutable_vector(self._diag).SetFromVector(
                np.concatenate([x_d, out.x, out.e, out.e_dot, out.e_frac, q, out.tau]))
        if not started:  # (the state on entry is a copy of the context's: later samples keep the 1)
            discrete_state.get_mutable_vector(self._started).SetFromVector(_ONE)
        return _SUCCEEDED

    def _due_fault(self, started, q, x):
        """After the Python law's step: the robot's check of this sample where it is due (every
        ``every`` samples from the first, as the compiled call counts them), else None."""
        if not started:
            self._health_k = 0
        due = self._health_k % self._health.every == 0
        self._health_k += 1
        return self._health.check(np.asarray(q, dtype=float), x) if due else None

    def _apply_ready(self, context, state):
        """t_k + d: the effort of sample k reaches the plant (with the robot's tau_g of sample k)."""
        ready = context.get_discrete_state(self._ready).value()
        if self._gravity_now is not None:
            ready = ready + context.get_discrete_state(self._gravity_now).value()
        state.get_mutable_discrete_state().get_mutable_vector(self._actuation).SetFromVector(ready)
        return EventStatus.Succeeded()
