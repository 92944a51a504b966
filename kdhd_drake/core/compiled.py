"""The compiled law: :class:`ImpedanceControlLaw` in one C++ call per sample (no Drake).

``kdhd_drake_native`` (``native/``: C++17, Eigen, Pinocchio's headers, nanobind; built by ``make
install``) transcribes the Python law, which stays its specification: :class:`CompiledLaw` is
made from an :class:`~kdhd_drake.core.control.ImpedanceControlLaw` and gives the same sample to
round-off (the tests hold every law, filter and robot to that). What it takes from the Python
law: the gains (W frame; ``K_effective`` for KDHDc), the filter's own coefficients (the GL
weights and Ts^alpha, an IIR filter's A, B, C, D), the task space, and the robot's model through
its kinematics' ``compile_into`` (the 3-PUU's and the Stewart platform's geometry; a serial arm's
joints and inertias from its Drake plant, into a Pinocchio model).

:meth:`CompiledLaw.step_into` is the per-sample call: it reads the state, q and x_d and writes the
new state, the diagnostics [x_d, x, e, e_dot, e_frac, q, tau] and tau into the caller's buffers.
"""

from __future__ import annotations

import numpy as np

from .control import ControllerOutput, ImpedanceControlLaw
from .discretizations import IIRFilter, LongMemoryGL, TruncatedGL
from .errors import ConfigError, WorkspaceError

IMPLEMENTATIONS = ("compiled", "python")
_NO_ARRAY = np.zeros(0)


def native_module():
    """``kdhd_drake_native``, or a ConfigError that says how to get it."""
    try:
        import kdhd_drake_native
    except ImportError as err:
        raise ConfigError("controller.implementation", "compiled", (
            "the compiled laws, which are not installed here (kdhd_drake_native: " + str(err) + "). `make install` or "
            "`pip install .` builds them into the package (it needs a C++17 compiler: g++ >= 9 or clang >= 10); or set "
            "controller.implementation: python")) from err
    return kdhd_drake_native


def native_available() -> bool:
    """The compiled laws are installed."""
    try:
        import kdhd_drake_native  # noqa: F401
    except ImportError:
        return False
    return True


def compilable(law: ImpedanceControlLaw) -> bool:
    """The compiled laws are installed and ``law``'s kinematics and filter have a compiled model."""
    return native_available() and hasattr(law.kinematics, "compile_into") and isinstance(law.filter, (TruncatedGL, IIRFilter))


def check_implementation(implementation) -> str:
    if implementation not in IMPLEMENTATIONS:
        raise ConfigError("controller.implementation", implementation, f"one of {IMPLEMENTATIONS}")
    return implementation


def _set_filter(native, f) -> None:
    if isinstance(f, TruncatedGL):  # (LongMemoryGL too: its ring buffer)
        native.set_gl(np.ascontiguousarray(f.weights, dtype=float), float(f.Ts ** f.alpha), f.gl.history_start == "zeros",
                      isinstance(f, LongMemoryGL))
    elif isinstance(f, IIRFilter):
        x_unit = np.linalg.solve(np.eye(f.order) - f.A, f.B)  # (as IIRFilter.initial_state)
        native.set_iir(np.ascontiguousarray(f.A, dtype=float), np.ascontiguousarray(f.B, dtype=float),
                       np.ascontiguousarray(f.C, dtype=float), float(f.D), np.ascontiguousarray(x_unit))
    else:
        raise ConfigError("controller.implementation", "compiled", f"a filter it knows (not {type(f).__name__}); or python")


def compiled_kinematics(kinematics):
    """A compiled law (``kdhd_drake_native.Law``) holding ``kinematics``' model and task space, its
    filter and gains not set yet: the start of a :class:`CompiledLaw`, and enough for the model's
    own calls (a serial arm's ``smallest_singular_value``)."""
    native = native_module()
    task = kinematics.task
    if getattr(kinematics, "compile_into", None) is None:
        raise ConfigError("controller.implementation", "compiled",
                          f"a robot with a compiled model ({type(kinematics).__name__} has none); or python")
    law = native.Law(native.Task[task.name], task.size, native.Orientation[task.orientation_error])  # (the codes by name)
    kinematics.compile_into(law)
    return law


class CompiledLaw:
    """The compiled twin of ``law`` (an :class:`ImpedanceControlLaw`): the same :meth:`step`, and
    :meth:`step_into` for the controller's buffers. ``set_gains`` takes new gains (the live gains),
    another alpha or n included."""

    def __init__(self, law: ImpedanceControlLaw):
        kin = law.kinematics
        self.law = law
        self.native = compiled_kinematics(kin)
        _set_filter(self.native, law.filter)
        self.set_gains(law.gains)
        self.num_q, self.num_x, self.num_e = kin.num_q, kin.num_x, kin.num_e
        self.diagnostics_size = 2 * self.num_x + 3 * self.num_e + 2 * self.num_q
        self.state_size = law.state_size
        if self.native.state_size != self.state_size:
            raise AssertionError(f"compiled state of {self.native.state_size} entries, the law's {self.state_size}")

    @property
    def gains(self):
        return self.law.gains

    def set_gains(self, gains, state=None):
        """New gains (W frame) from this sample on, as :meth:`ImpedanceControlLaw.set_gains` (whose
        carried ``state`` it returns): a new order or memory gives the filter new coefficients."""
        def c(M):
            return np.ascontiguousarray(M, dtype=float)

        f = self.law.filter
        state = self.law.set_gains(gains, state)
        if self.law.filter is not f:
            _set_filter(self.native, self.law.filter)
        self.native.set_gains(c(gains.K_effective), c(gains.D), c(gains.HD), gains.terms.half_derivative, float(gains.Ts),
                              self.law.derivative == "measured_velocity")
        return state

    def start(self) -> None:
        """Before a first sample: what the kinematics hold outside the law's state (a redundant arm's
        posture, the Stewart platform's first guess)."""
        start = getattr(self.law.kinematics, "compiled_start", None)
        if start is not None:
            start(self.native)

    def step_into(self, state, started, q, x_d, q_dot, x_d_dot, state_out, diagnostics, tau) -> float:
        """One sample into the caller's buffers (float64, contiguous); returns the orientation
        error's angle (0 without one), or -1 where the health check in the call (``native.set_health``)
        found a fault (``native.fault``: code, index, value). A q with no pose raises the Python
        law's WorkspaceError."""
        if not started:
            self.start()
        angle = self.native.step(state, started, q, x_d, _NO_ARRAY if q_dot is None else q_dot,
                                 _NO_ARRAY if x_d_dot is None else x_d_dot, state_out, diagnostics, tau)
        if angle != angle:  # NaN: no pose at this q; the specification says why
            self.law.step(np.array(state, dtype=float), started, q, x_d, q_dot, x_d_dot)
            raise WorkspaceError(f"the joint positions {np.round(np.asarray(q), 6).tolist()} give no valid pose")
        return angle

    def step(self, state, started: bool, q, x_d, q_dot=None, x_d_dot=None):
        """As :meth:`ImpedanceControlLaw.step`: (new state, ControllerOutput)."""
        def f(a):
            return None if a is None else np.ascontiguousarray(a, dtype=float)

        state = np.zeros(self.state_size) if not started else np.ascontiguousarray(state, dtype=float)
        new, diag, tau = np.empty(self.state_size), np.empty(self.diagnostics_size), np.empty(self.num_q)
        self.step_into(state, bool(started), f(q), f(x_d), f(q_dot), f(x_d_dot), new, diag, tau)
        nx, ne = self.num_x, self.num_e
        e = diag[2 * nx:2 * nx + ne]
        return new, ControllerOutput(tau=tau, x=diag[nx:2 * nx].copy(), e=e.copy(), e_dot=diag[2 * nx + ne:2 * nx + 2 * ne].copy(),
                                     e_frac=diag[2 * nx + 2 * ne:2 * nx + 3 * ne].copy())


def law_of(law: ImpedanceControlLaw, implementation: str = "compiled"):
    """The law a controller steps: ``law`` itself (``python``) or its :class:`CompiledLaw`."""
    return CompiledLaw(law) if check_implementation(implementation) == "compiled" else law
