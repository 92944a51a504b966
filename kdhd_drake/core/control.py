"""One sample of the impedance controller, as a pure function of its explicit state (no Drake).

The kinematics come from an interface (:class:`RobotKinematics`), so the same law serves a
parallel robot (q_dot = J_p t, tau = J_p^-T f, eqs. 6, 10, 24) and a serial one (t = J q_dot,
tau = J^T f, eqs. 13, 14), in the robot's task space (:mod:`kdhd_drake.core.task_space`: the
translation, Schoenflies motion, or the whole pose).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from .checks import check_choice
from .errors import ConfigError, WorkspaceError
from .fractional import check_history_start
from .impedance import ImpedanceGains, impedance_wrench, parallel_joint_effort, serial_joint_effort
from .linalg import solve
from .task_space import TaskSpace

DERIVATIVES = ("backward_difference", "measured_velocity")


def check_derivative(derivative) -> str:
    """``derivative`` if it is one of :data:`DERIVATIVES`."""
    return check_choice(derivative, "derivative", DERIVATIVES)


def check_delays(actuation_delay_samples, computation_delay, Ts: float, plant_step: float = 0.0) -> tuple[int, float]:
    """(m, d): whole samples m >= 0 of actuation delay, and a computation delay d in [0, Ts), a
    multiple of the plant step when the plant is discrete (``plant_step`` > 0)."""
    m = actuation_delay_samples
    if isinstance(m, bool) or not isinstance(m, int) or m < 0:
        raise ConfigError("actuation_delay_samples", m, "an integer >= 0")
    d = computation_delay
    if isinstance(d, bool) or not (isinstance(d, (int, float)) and math.isfinite(d) and 0 <= d < Ts):
        raise ConfigError("computation_delay", d, f"a delay in [0, Ts = {Ts:g}) s")
    if plant_step > 0 and abs(d / plant_step - round(d / plant_step)) > 1e-9:
        raise ConfigError("computation_delay", d, f"a multiple of the plant step plant_config.time_step = {plant_step:g} s")
    return m, float(d)


class RobotKinematics(ABC):
    """What the controller needs to know of a robot (the robot-kinematics interface).

    Attributes: ``task`` (a :class:`~kdhd_drake.core.task_space.TaskSpace`: the pose x and which
    of the end effector's motions are controlled; error, twist and wrench have ``num_e``
    coordinates, the pose ``num_x``); ``kind`` is ``"parallel"`` (``jacobian`` returns J_p,
    q_dot = J_p t, eq. 7) or ``"serial"`` (``jacobian`` returns J, t = J q_dot, eq. 12; for a full
    pose the 6 x n geometric Jacobian [J_w; J_v] of the tool point, W frame), t the twist in the
    task coordinates; ``num_q`` the number of actuated joints. ``needs_joint_velocity``: the
    effort uses the measured q_dot (a null-space term).

    Subclasses implement :meth:`forward` and :meth:`jacobian`; :meth:`gravity_effort` has a default
    (no gravity).
    """

    kind = "parallel"
    num_q = 3
    task = TaskSpace("translation")
    needs_joint_velocity = False

    @property
    def num_x(self) -> int:
        """Size of the pose x (and of the reference x_d)."""
        return self.task.pose_size

    @property
    def num_e(self) -> int:
        """Size of the error, twist and wrench."""
        return self.task.num_e

    @abstractmethod
    def forward(self, q) -> np.ndarray:
        """x(q): the pose of the end effector (W frame) at joint positions q."""

    @abstractmethod
    def jacobian(self, q, x) -> np.ndarray:
        """J_p (parallel) or J (serial) at the consistent pair (q, x = forward(q))."""

    def gravity_effort(self, q, x) -> np.ndarray:
        """tau_g(q): the joint efforts that hold the robot still against gravity."""
        return np.zeros(self.num_q)

    def error(self, x_d, x) -> np.ndarray:
        """e = x_d (-) x in the task coordinates (:meth:`TaskSpace.error`)."""
        return self.task.error(x_d, x)

    def twist(self, q, x, q_dot, J=None) -> np.ndarray:
        """The end effector's twist t (task coordinates, W frame) from q_dot: J_p^-1 q_dot (parallel) or J q_dot (serial)."""
        J = self.jacobian(q, x) if J is None else J
        return solve(J, q_dot) if self.kind == "parallel" else J @ q_dot

    def joint_effort(self, q, x, wrench, J=None, q_dot=None) -> np.ndarray:
        """tau = J_p^-T f + tau_g (eqs. 6, 10, 24) or J^T f + tau_g (eqs. 13, 14)."""
        J = self.jacobian(q, x) if J is None else J
        tau_g = self.gravity_effort(q, x)
        if self.kind == "parallel":
            return parallel_joint_effort(J, wrench, tau_g)
        return serial_joint_effort(J, wrench, tau_g)


@dataclass(eq=False)
class ControllerOutput:
    """What one sample produces (all W frame, SI): effort tau, and the signals behind it."""

    tau: np.ndarray
    x: np.ndarray
    e: np.ndarray
    e_dot: np.ndarray
    e_frac: np.ndarray


class ImpedanceControlLaw:
    """KD / KDHD / KDHDc at one sample, with its state explicit: the fractional filter's state (for
    the paper's truncated GL, the n + 1 past errors, newest first), then the previous error.

    ``frac_filter``: a :class:`~kdhd_drake.core.discretizations.FractionalFilter`; by default the
    truncated GL of the gains' alpha, n, Ts (eq. 2). The first derivative is the backward
    difference (e_k - e_{k-1})/Ts, or with ``derivative="measured_velocity"`` x_d_dot - x_dot,
    x_dot from the measured joint velocities through the Jacobian.
    """

    def __init__(self, gains: ImpedanceGains, kinematics: RobotKinematics,
                 derivative: str = "backward_difference", history_start: str = "first_sample", frac_filter=None):
        from .discretizations import make_filter

        self.gains = gains
        self.kinematics = kinematics
        self.derivative = check_derivative(derivative)
        check_history_start(history_start)
        if frac_filter is None:
            frac_filter = make_filter("gl", gains.alpha, gains.Ts, kinematics.num_e, gains.n, history_start)
        elif not (frac_filter.alpha == gains.alpha and frac_filter.Ts == gains.Ts and frac_filter.dim == kinematics.num_e
                  and math.isclose(frac_filter.dc_gain(), gains.filter_dc_gain, rel_tol=1e-12)):
            raise ConfigError("frac_filter", type(frac_filter).__name__,
                              f"a filter of the gains' order alpha = {gains.alpha:g}, sample time Ts = {gains.Ts:g} s and "
                              f"DC gain {gains.filter_dc_gain:.6g} (n = {gains.n} for GL), of dimension {kinematics.num_e}")
        self.filter = frac_filter

    def set_gains(self, gains: ImpedanceGains, state=None):
        """New gains from the next sample on; returns ``state`` carried over. A new order or memory
        (``gains.alpha``, ``gains.n``) gives the same discretisation at that order
        (:meth:`~kdhd_drake.core.discretizations.FractionalFilter.with_order`) and keeps the history:
        the GL filters read the same past errors with the new weights; an IIR filter starts again at
        its steady state for the newest error (:mod:`kdhd_drake.core.discretizations`)."""
        f = self.filter
        if gains.alpha != f.alpha or (hasattr(f, "n") and gains.n != f.n):
            new = f.with_order(gains.alpha, gains.n)
            if not math.isclose(new.dc_gain(), gains.filter_dc_gain, rel_tol=1e-12):
                raise ConfigError("gains.dc_gain", gains.dc_gain, f"the DC gain of the filter of order {gains.alpha:g}: {new.dc_gain():.6g}")
            if state is not None:
                state = np.asarray(state, dtype=float)
                ne = self.kinematics.num_e
                state = np.concatenate([f.carry(state[:-ne], state[-ne:], new), state[-ne:]])
            self.filter = new
        self.gains = gains
        return state

    @property
    def state_size(self) -> int:
        """Length of the flat state the caller keeps."""
        return self.filter.state_size + self.kinematics.num_e

    def step(self, state, started: bool, q, x_d, q_dot=None, x_d_dot=None):
        """Return (new state, ControllerOutput) for the sample q [joint units], x_d [the pose, W
        frame]; ``q_dot`` the measured joint velocities and ``x_d_dot`` the reference's twist (task
        coordinates) where the derivative or the effort uses them. Before the first sample
        (``started`` False) the state is made from it, whatever ``state`` holds."""
        kin = self.kinematics
        q = np.asarray(q, dtype=float)
        if not np.all(np.isfinite(q)):
            raise WorkspaceError(f"the joint positions {q.tolist()} are not finite")
        x = kin.forward(q)
        e = kin.error(np.asarray(x_d, dtype=float), x)
        ne = kin.num_e
        if started:
            state = np.asarray(state, dtype=float)
            f_state, e_previous = state[:-ne], state[-ne:]
        else:
            f_state, e_previous = self.filter.initial_state(e), e
        f_state, e_frac = self.filter.step(f_state, e)
        J = kin.jacobian(q, x)
        q_dot = None if q_dot is None else np.asarray(q_dot, dtype=float)
        if self.derivative == "backward_difference":
            e_dot = (e - e_previous) / self.gains.Ts
        else:
            e_dot = np.asarray(x_d_dot, dtype=float) - kin.twist(q, x, q_dot, J)
        wrench = impedance_wrench(self.gains, e, e_dot, e_frac)
        tau = kin.joint_effort(q, x, wrench, J, q_dot)
        return np.concatenate([f_state, e]), ControllerOutput(tau=tau, x=x, e=e, e_dot=e_dot, e_frac=e_frac)
