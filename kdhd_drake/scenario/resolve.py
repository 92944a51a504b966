"""One resolve step: validate a Scenario before anything is built or run, and produce what a run
needs (robot, gains, law, reference, timing). Each check is written once, where its value is used
(the core's functions and classes check their own arguments); resolve calls them, so that every
error arrives before the run and names the scenario key (:func:`scenario_section`)."""

from __future__ import annotations

import math
from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np

from ..core.compiled import check_implementation, native_module
from ..core.control import ImpedanceControlLaw, check_delays, check_derivative
from ..core.errors import ConfigError
from ..core.fractional import check_history_start
from ..core.hardware import ActuatorLimits, EncoderModel, actuator_limits, encoder_model
from ..core.impedance import ImpedanceGains, check_law, law_terms, make_gains
from ..robots.base import Robot
from ..robots.contact_geometry import check_contact
from .reference import reference_trajectory
from .schema import TRAJECTORY_KINDS, Scenario, check_finite, source_of


@contextmanager
def scenario_section(section: str):
    """Re-raise a ConfigError from the code below as the scenario key it comes from: ``alpha`` in
    the controller's code is ``controller.alpha`` in the scenario (a name already prefixed stays)."""
    try:
        yield
    except ConfigError as err:
        if err.parameter.startswith(section + "."):
            raise
        raise ConfigError(f"{section}.{err.parameter}", err.value, err.expected) from err


def principal_frame_P(c) -> np.ndarray:
    """R_WP of a ControllerConfig (rows: the P axes in W, eq. 8): its R_WP, or a rotation of
    principal_rotation_z_deg about z_W (eq. 25's form)."""
    if c.R_WP:
        R_WP = np.asarray(c.R_WP, dtype=float)
        if R_WP.shape != (3, 3):
            raise ConfigError("R_WP", c.R_WP, "a 3 x 3 rotation matrix (rows: the P axes in W)")
        return R_WP
    th = math.radians(c.principal_rotation_z_deg)
    return np.array([[math.cos(th), math.sin(th), 0.0], [-math.sin(th), math.cos(th), 0.0], [0, 0, 1.0]])


DAMPING_DESIGNS = ("principal", "modal")


def controller_gains(controller, task=3, dc_gain=None, tuning_Lambda_W=None) -> ImpedanceGains:
    """World-frame gains of a ControllerConfig (eqs. 8, 9, 11, 17, 21, 22) for a task space (a
    :class:`~kdhd_drake.core.task_space.TaskSpace`, or the number of its coordinates: 3 for a
    translation, 4 for Schoenflies motion). A full pose's are block-diagonal in [w; v]: the
    rotational block from ``k_R`` in R_WR, the translational one from ``k_P`` in R_WP. With
    ``damping_design: modal`` D and HD damp each mode of ``tuning_Lambda_W`` (the robot's
    task-space inertia, W frame; None: the masses' diagonal in the principal frames) and K.

    A bad value raises ConfigError naming it as a scenario key (``controller.k_P[1]``, ...).
    """
    g = _principal_gains(controller, task, dc_gain)
    c = controller
    if c.damping_design not in DAMPING_DESIGNS:
        raise ConfigError("controller.damping_design", c.damping_design, f"one of {DAMPING_DESIGNS}")
    if c.damping_design == "principal":
        return g
    return _modal_gains(g, c, task, tuning_Lambda_W)


def _modal_gains(g, c, task, Lambda_W) -> ImpedanceGains:
    """``g`` with D and HD from :func:`~kdhd_drake.core.impedance.modal_damping` (zeta and psi of the
    controller section or its comparison)."""
    import dataclasses

    from ..core.impedance import modal_damping, table2_ratios

    explicit = [name for name in ("d_P", "hd_P", "d_R", "hd_R") if getattr(c, name)]
    if explicit:
        raise ConfigError("controller.damping_design", "modal", f"zeta and psi (or a comparison), not explicit {', '.join(explicit)}")
    zeta, psi = table2_ratios(c.law, c.comparison) if c.comparison else (c.zeta, c.psi)
    if zeta is None or (psi is None and law_terms(c.law).half_derivative):
        raise ConfigError("controller.zeta", zeta, "zeta and psi (or a comparison) for the modal design")
    if Lambda_W is None:
        num_e = task if isinstance(task, int) else task.num_e
        R = _principal_rotation(c, task if not isinstance(task, int) else _TaskSize(num_e))
        Lambda_W = R.T @ np.diag(_tuning_masses(c, task)) @ R
    D, HD = modal_damping(g.K, Lambda_W, zeta, psi or 0.0, c.alpha)
    return dataclasses.replace(g, D=D, HD=HD if c.law != "KD" else np.zeros_like(HD))


@dataclass(frozen=True)
class _TaskSize:
    """A task space known by its size only (3: a translation, 4: Schoenflies motion)."""

    num_e: int
    full_pose: bool = False


def _tuning_masses(c, task) -> list:
    """The tuning rule's m per principal axis, in the order of the task coordinates ([w; v] for a pose)."""
    if not isinstance(task, int) and task.full_pose:
        return list(c.inertia_R or [1.0] * 3) + list(c.mass_P or [c.mass] * 3)
    num_e = task if isinstance(task, int) else task.num_e
    return list(c.mass_P or [c.mass] * num_e)


def _principal_gains(controller, task, dc_gain) -> ImpedanceGains:
    c = controller
    num_e = task if isinstance(task, int) else task.num_e
    full_pose = not isinstance(task, int) and task.full_pose
    with scenario_section("controller"):
        R_WP = principal_frame_P(c)
        num_p = 3 if full_pose else num_e
        if len(c.k_P) != num_p:
            names = getattr(task, "error_components", None)
            space = (f" of the task space {getattr(task, 'name', '')} ({', '.join(names)}), which robot.coordinates chooses "
                     "(translation, schoenflies or pose)") if names else ""
            raise ConfigError("k_P", c.k_P, f"{num_p} principal stiffnesses, one per {'translation' if full_pose else 'external coordinate'}"
                              + space)
        for name in ("d_P", "hd_P", "mass_P"):
            if getattr(c, name) and len(getattr(c, name)) != num_p:
                raise ConfigError(name, getattr(c, name), f"{num_p} principal values, or nothing")
        if not full_pose:
            for name in ("k_R", "R_WR", "inertia_R", "d_R", "hd_R"):
                if getattr(c, name):
                    raise ConfigError(name, getattr(c, name), "nothing: rotational gains are for a full pose (robot: !Serial {coordinates: pose})")
            return make_gains(
                check_law(c.law), c.k_P, R_WP, mass=c.mass_P or c.mass, comparison=c.comparison or None, zeta=c.zeta,
                psi=c.psi, d_P=c.d_P or None, hd_P=c.hd_P or None, alpha=c.alpha, n=c.n, Ts=c.Ts, dc_gain=dc_gain)
        return _pose_gains(c, R_WP, dc_gain)


def _pose_gains(c, R_WP, dc_gain) -> ImpedanceGains:
    """The 6 x 6 gains of a full pose, [w; v] order: blockdiag(R_WR^T diag(k_R) R_WR, R_WP^T diag(k_P) R_WP)."""
    from ..core.checks import check_positive
    from ..core.rotation import check_rotation_matrix

    if len(c.k_R) != 3:
        raise ConfigError("k_R", c.k_R, "3 principal rotational stiffnesses [N m/rad] for a full pose")
    for name in ("inertia_R", "d_R", "hd_R"):
        if getattr(c, name) and len(getattr(c, name)) != 3:
            raise ConfigError(name, getattr(c, name), "3 principal values, or nothing")
    if not c.inertia_R and not (c.d_R and (c.hd_R or check_law(c.law) == "KD")):
        raise ConfigError("inertia_R", c.inertia_R, "3 inertias [kg m^2] of the rotational axes (the m of eqs. 17, 21, 22), "
                                                    "or explicit d_R and hd_R")
    k_R = [check_positive(k, f"k_R[{i}]") for i, k in enumerate(c.k_R)]
    # Each element checked under the key the user wrote, before k_R and k_P (d_R and d_P, ...) are
    # joined into one 6-vector whose index would name the wrong key.
    [check_positive(k, f"k_P[{i}]") for i, k in enumerate(c.k_P)]
    for name in ("d_R", "d_P", "hd_R", "hd_P"):
        [check_positive(v, f"{name}[{i}]", allow_zero=True) for i, v in enumerate(getattr(c, name))]
    inertia = [check_positive(m, f"inertia_R[{i}]") for i, m in enumerate(c.inertia_R or [1.0] * 3)]
    mass = c.mass_P or [c.mass] * 3
    [check_positive(m, f"mass_P[{i}]" if c.mass_P else "mass") for i, m in enumerate(mass)]
    R_WR = check_rotation_matrix(c.R_WR, "R_WR") if c.R_WR else np.eye(3)
    R = np.zeros((6, 6))
    R[:3, :3], R[3:, 3:] = R_WR, R_WP
    explicit = lambda rot, lin: (list(rot) + list(lin)) if (rot and lin) else None  # noqa: E731
    return make_gains(check_law(c.law), k_R + list(c.k_P), R, mass=inertia + list(mass), comparison=c.comparison or None,
                      zeta=c.zeta, psi=c.psi, d_P=explicit(c.d_R, c.d_P), hd_P=explicit(c.hd_R, c.hd_P),
                      alpha=c.alpha, n=c.n, Ts=c.Ts, dc_gain=dc_gain)


@dataclass(eq=False)
class ResolvedScenario:
    """A validated scenario and everything derived from it, computed once.

    ``robot``: the Robot; ``gains``: world-frame gains; ``law``: the pure control law;
    ``reference``: x_d(t) as a PiecewisePolynomial (W frame); ``plant_step``: the plant's step h
    [s] (0 for a continuous plant); ``end_time`` [s]; ``n_samples``: samples logged, at t_k = k Ts for k = 0 .. end_time/Ts.
    """

    scenario: Scenario
    robot: Robot
    gains: ImpedanceGains
    law: ImpedanceControlLaw
    reference: object
    plant_step: float
    end_time: float
    n_samples: int
    encoder: EncoderModel = None
    actuators: ActuatorLimits = None
    tuning_inertia: object = None  # controller.auto_mass: the PrincipalInertia it used
    tuning_Lambda_W: object = None  # controller.auto_mass: the task-space inertia it came from (W frame)
    schedule: object = None  # the ScheduledGains of the scenario's schedule, or None

    @property
    def reference_dot(self):
        """The reference's twist in the task coordinates (:func:`~.reference.reference_twist`)."""
        from .reference import reference_twist

        return reference_twist(self.scenario.trajectory, self.robot.kinematics.task, self.reference,
                               self.end_time + 2 * self.Ts, self.Ts)

    def reference_samples(self, n: int | None = None):
        """(x_d, x_d_dot): the reference at each sample t_k = k Ts, k = 0 .. n - 1 (n: ``n_samples``),
        held at its end value beyond its end, as a TrajectorySource that holds it gives them; rows
        of contiguous arrays (n x num_x; the twist n x num_e under the ``measured_velocity``
        derivative, else None). Computed once, before a run, by whoever samples the reference
        itself (the controller system, the bus's compiled path, libfranka's loop)."""
        n = self.n_samples if n is None else n
        end = self.reference.end_time()
        times = [min(k * self.Ts, end) for k in range(n)]
        x_d = np.ascontiguousarray([self.reference.value(t).ravel() for t in times])
        if self.law.derivative != "measured_velocity":
            return x_d, None
        twist = self.reference_dot
        return x_d, np.ascontiguousarray([twist.value(t).ravel() for t in times])

    @property
    def contact(self):
        """(ToolConfig, [EnvironmentObject]) when a tool is mounted, else None."""
        return (self.scenario.tool, self.scenario.environment) if self.scenario.tool.shape else None

    @property
    def hardware(self) -> bool:
        """True when a sensor or actuator model is on (the run then logs q_used and tau_cmd)."""
        return not (self.encoder.ideal and self.actuators.ideal)

    @property
    def Ts(self) -> float:
        return self.gains.Ts

    @property
    def wrench_is_zero(self) -> bool:
        w = self.scenario.wrench
        return not (np.any(w.force_W) or np.any(w.torque_W) or (w.sine_frequency_hz > 0 and np.any(w.sine_amplitude_W)))

    def force_sensor_joint(self, plant):
        """The weld joint of ``plant`` the force-torque sensor reads (``force_sensor.joint``)."""
        name = self.scenario.force_sensor.joint
        welds = [plant.get_joint(i).name() for i in plant.GetJointIndices() if plant.get_joint(i).type_name() == "weld"]
        if name not in welds:
            raise ConfigError("force_sensor.joint", name, f"a weld joint of the model: one of {welds}")
        return plant.GetJointByName(name)

    def static_stiffness(self) -> np.ndarray:
        """K for KD and KDHDc, K + W_alpha(n)/Ts^alpha HD for KDHD (the steady-state stiffness)."""
        return self.gains.static_stiffness

    def static_displacement(self) -> np.ndarray:
        """x (-) x_d at steady state under the step wrench on the end effector: K_static^-1 F (task
        coordinates); NaN when the wrench pushes another body (``wrench.body``)."""
        w = self.scenario.wrench
        if w.body:
            return np.full(self.robot.num_e, np.nan)
        return np.linalg.solve(self.static_stiffness(), self.robot.generalized_force(w.force_W, w.torque_W))


def _check_vector(value, name, unit):
    if len(value) != 3:
        raise ConfigError(name, value, f"three coordinates [{unit}], W frame")


# Accuracies of CENIC that mean something here: at 1e-2 .. 1e-4 the error control is inactive at
# Ts = 5 ms (the results do not change); from 1e-6 on they converge (docs/paper.md, benchmarks/convergence.py).
MAX_MEANINGFUL_ACCURACY = 1e-5


def _check_continuous(sim, Ts: float) -> None:
    """A continuous plant (time_step = 0) with loop closures needs Drake's error-controlled CENIC."""
    if sim.integration_scheme != "cenic":
        raise ConfigError("simulator_config.integration_scheme", sim.integration_scheme,
                          "'cenic' for a continuous plant (plant_config.time_step = 0): the loop-closure "
                          "constraints of a continuous plant need it")
    if not sim.use_error_control:
        raise ConfigError("simulator_config.use_error_control", sim.use_error_control, "true with cenic")
    if not 0 < sim.accuracy <= MAX_MEANINGFUL_ACCURACY:
        raise ConfigError("simulator_config.accuracy", sim.accuracy,
                          f"an accuracy in (0, {MAX_MEANINGFUL_ACCURACY:g}]: larger ones leave the error control "
                          "inactive at this Ts (1e-6 to 1e-8 converge)")
    if not 0 < sim.max_step_size <= Ts * (1 + 1e-12):
        raise ConfigError("simulator_config.max_step_size", sim.max_step_size,
                          f"a maximum step in (0, controller.Ts = {Ts:g}] s")


def refined(scenario: Scenario) -> Scenario:
    """The same scenario with half the plant step (discrete plant), or a ten times tighter
    accuracy (continuous plant under CENIC): the second run of an extrapolation."""
    from .schema import with_changes

    if scenario.plant_config.time_step > 0:
        return with_changes(scenario, {"plant_config.time_step": scenario.plant_config.time_step / 2})
    return with_changes(scenario, {"simulator_config.accuracy": scenario.simulator_config.accuracy / 10})


def fractional_filter(c, num_e: int, capacity: int | None = None):
    """The controller's discretisation of s^alpha: None for the paper's truncated GL (the law's own
    path, bit for bit as before) unless its history must keep more than n samples (``capacity``:
    a schedule's largest n), else a FractionalFilter. The order must lie in (0, 2)."""
    from ..core.discretizations import KINDS, make_filter

    d = c.discretization
    check_damper_order(c.alpha, "controller.alpha")
    if d.kind not in KINDS:
        raise ConfigError("controller.discretization.kind", d.kind, f"one of {KINDS}")
    if d.kind == "gl" and (capacity is None or capacity == c.n):
        return None
    if d.kind == "gl_long" and not (isinstance(c.n, int) and 1 <= c.n <= 10_000):
        raise ConfigError("controller.n", c.n, "a memory of 1 to 10^4 samples for gl_long")
    with scenario_section("controller"):
        return make_filter(d.kind, c.alpha, c.Ts, num_e, c.n, c.history_start, d.band_rad_s, d.order,
                           capacity if d.kind.startswith("gl") else None)


def check_damper_order(alpha, key: str) -> float:
    """``alpha`` as a float, or a ConfigError naming ``key``: the fractional damper's order, a
    number in (0, 2)."""
    if isinstance(alpha, bool) or not isinstance(alpha, (int, float)) or not 0 < alpha < 2:
        raise ConfigError(key, alpha, "a differentiation order in (0, 2)")
    return float(alpha)


def iir_dc_gain(frac_filter):
    """The DC gain the gains carry for ``frac_filter``: H(1) of an IIR discretisation; None for the
    GL ones (None included), whose W_alpha(n)/Ts^alpha the gains compute from their alpha and n."""
    return None if frac_filter is None or frac_filter.spec["kind"].startswith("gl") else frac_filter.dc_gain()


def history_capacity(c, changes, at_least: int | None = None) -> int | None:
    """The GL history the controller keeps: the largest n of the controller, its schedule and
    ``at_least`` (None: n, no change of it)."""
    ns = [ch.n for ch in changes if ch.n is not None] + ([at_least] if at_least else [])
    for i, ch in enumerate(changes):
        if ch.n is not None and not c.discretization.kind.startswith("gl"):
            raise ConfigError(f"schedule[{i}].n", ch.n, f"nothing: a memory n is the GL discretisations' (controller."
                              f"discretization.kind is {c.discretization.kind})")
        if ch.n is not None and not (isinstance(ch.n, int) and not isinstance(ch.n, bool) and 1 <= ch.n <= 10_000):
            raise ConfigError(f"schedule[{i}].n", ch.n, "an integer memory of 1 to 10^4 samples")
    return max([c.n, *ns]) if ns else None


def _check_friction(f, num_q: int) -> None:
    from ..core.hardware import per_joint

    per_joint(f.actuated_viscous, num_q, "friction.actuated_viscous", "N s/m or N m s/rad")
    coulomb = per_joint(f.actuated_coulomb, num_q, "friction.actuated_coulomb", "N or N m")
    if not (isinstance(f.passive_viscous, (int, float)) and f.passive_viscous >= 0):
        raise ConfigError("friction.passive_viscous", f.passive_viscous, "a damping >= 0 [N m s/rad]")
    if np.any(coulomb > 0) and not f.coulomb_velocity > 0:
        raise ConfigError("friction.coulomb_velocity", f.coulomb_velocity, "a regularisation velocity > 0 [m/s]")


def make_robot(scenario: Scenario) -> Robot:
    """The Robot of the scenario's ``robot`` variant, its model loaded and checked (dispatched by the
    variant's type, :func:`~kdhd_drake.robots.variants.robot_class`)."""
    from ..robots.variants import robot_class

    config = scenario.robot
    return robot_class(config).from_config(config, scenario.gravity, scenario.plant_config, scenario.controller.orientation_error)


def resolve(scenario: Scenario, check_reference: bool = True, min_history: int | None = None) -> ResolvedScenario:
    """Check everything that can be checked before simulating (:func:`_resolve`); a scenario read
    from a file names the file, line and column of a bad value, as its type errors do.
    ``min_history``: a GL history of at least that many samples, so that n can grow live (the
    interactive session's; :func:`history_capacity`)."""
    try:
        return _resolve(scenario, check_reference, min_history)
    except ConfigError as err:
        origin = source_of(scenario)
        if origin is None or any(err.parameter == k or err.parameter.startswith((k + ".", k + "[")) for k in origin[2]):
            raise  # (not from the file, or a value a change set: the file's line would mislead)
        from .yaml_check import locate

        raise locate(err, origin[1], origin[0]) from err


def _resolve(scenario: Scenario, check_reference: bool = True, capacity: int | None = None) -> ResolvedScenario:
    """Check everything that can be checked before simulating; raise ConfigError/WorkspaceError.

    The reference is checked at every controller sample (and, for the 3-PUU, at its breakpoints):
    a point outside the workspace or too close to a singularity is an error that says at which time
    (``check_reference=False`` skips that walk, for a scenario known to have passed it).
    """
    if isinstance(scenario, ResolvedScenario):
        return scenario
    check_finite(scenario)
    c, pc = scenario.controller, scenario.plant_config
    if scenario.duration < 0:
        raise ConfigError("duration", scenario.duration, "a duration in seconds > 0 (or 0 for the trajectory's)")
    w, health = scenario.wrench, scenario.health
    _check_vector(w.force_W, "wrench.force_W", "N")
    _check_vector(w.torque_W, "wrench.torque_W", "N m")
    if not w.t_start >= 0:
        raise ConfigError("wrench.t_start", w.t_start, "a time in seconds >= 0")
    _check_vector(w.sine_amplitude_W, "wrench.sine_amplitude_W", "N")
    if not (w.sine_frequency_hz >= 0 and w.chirp_to_hz >= 0):
        raise ConfigError("wrench.sine_frequency_hz", w.sine_frequency_hz, "a frequency in Hz >= 0 (and chirp_to_hz >= 0)")
    if max(w.sine_frequency_hz, w.chirp_to_hz) * c.Ts >= 0.5:
        raise ConfigError("wrench.sine_frequency_hz", max(w.sine_frequency_hz, w.chirp_to_hz),
                          f"a frequency below the controller's Nyquist frequency 1/(2 Ts) = {0.5 / c.Ts:g} Hz")
    for name in ("max_closure_m", "max_rotation_rad", "check_period"):
        if not getattr(health, name) > 0:
            raise ConfigError(f"health.{name}", getattr(health, name), "a number > 0")
    with scenario_section("controller"):
        check_derivative(c.derivative)
        check_history_start(c.history_start)
    if scenario.trajectory.kind not in TRAJECTORY_KINDS:
        raise ConfigError("trajectory.kind", scenario.trajectory.kind, f"one of {TRAJECTORY_KINDS}")
    robot = make_robot(scenario)
    task = robot.kinematics.task
    tuning_inertia = Lambda_W = None
    _say_which_wins(scenario)
    if c.auto_mass:
        scenario, tuning_inertia = _with_auto_masses(scenario, robot, task)
        c = scenario.controller
        R = _principal_rotation(c, task)
        Lambda_W = R.T @ tuning_inertia.Lambda_P @ R
    capacity = history_capacity(c, scenario.schedule, capacity if c.discretization.kind.startswith("gl") else None)
    frac_filter = fractional_filter(c, task.num_e, capacity)
    gains = controller_gains(c, task, iir_dc_gain(frac_filter), Lambda_W)
    h = pc.time_step
    if not h >= 0:
        raise ConfigError("plant_config.time_step", h, "a plant step in seconds > 0, or 0 for a continuous plant")
    if h == 0:
        _check_continuous(scenario.simulator_config, gains.Ts)
    if h > 0 and h > gains.Ts * (1 + 1e-12):
        raise ConfigError("plant_config.time_step", h, f"a step no larger than controller.Ts = {gains.Ts} s")
    ratio = gains.Ts / h if h > 0 else 1.0
    if abs(ratio - round(ratio)) > 1e-9 * ratio:
        raise ConfigError("plant_config.time_step", h, f"a step that divides controller.Ts = {gains.Ts} s")
    _check_friction(scenario.friction, robot.kinematics.num_q)
    check_contact(scenario.tool, scenario.environment)
    with scenario_section("controller"):
        check_delays(c.actuation_delay_samples, c.computation_delay, gains.Ts, h)
    reference = reference_trajectory(scenario.trajectory, task, scenario.end_time + 2 * gains.Ts, gains.Ts)
    T = scenario.end_time
    if check_reference:
        robot.check_reference(reference, np.arange(0.0, T + gains.Ts / 2, gains.Ts))
    law = ImpedanceControlLaw(gains, robot.kinematics, c.derivative, c.history_start, frac_filter)
    if check_implementation(c.implementation) == "compiled":
        native_module()  # (installed, or an error that says how)
    _check_force(scenario, robot, gains.Ts)
    _check_tank(scenario)
    schedule = _scheduled_gains(c, task, gains, frac_filter, scenario.schedule, Lambda_W)
    n_samples = int(round(T / gains.Ts)) + 1
    sn, ac, nq = scenario.sensors, scenario.actuators, robot.kinematics.num_q
    encoder = encoder_model(sn.resolution, sn.noise_sigma, sn.filter_time_constant_s, gains.Ts, sn.seed, nq,
                            n_samples + 3)
    actuators = actuator_limits(ac.force_limit, ac.slew_rate_limit, gains.Ts, nq)
    return ResolvedScenario(scenario=scenario, robot=robot, gains=gains, law=law, reference=reference,
                            plant_step=h, end_time=T, n_samples=n_samples, encoder=encoder, actuators=actuators,
                            tuning_inertia=tuning_inertia, tuning_Lambda_W=Lambda_W, schedule=schedule)


def _written_controller_keys(scenario) -> set:
    """The controller keys the scenario's file writes (empty for a scenario built in code)."""
    source = scenario.__dict__.get("_source")
    if not source:
        return set()
    from .migrate import load_plain

    try:
        data = load_plain(source[1]) or {}
    except Exception:  # noqa: BLE001 - (the file was read once already: nothing to say here)
        return set()
    section = data.get("controller") if isinstance(data, dict) else None
    return set(section) if isinstance(section, dict) else set()


def _say_which_wins(scenario) -> None:
    """A warning (ScenarioWarning) for two controller keys of which the scenario's file writes both
    and one is not used: mass (or mass_P, inertia_R) beside auto_mass: true (the robot's inertia
    wins), and a comparison beside explicit dampings (they win; the comparison gives the rest)."""
    import warnings

    from ..core.errors import ScenarioWarning

    c, written = scenario.controller, _written_controller_keys(scenario)
    masses = sorted(k for k in written & {"mass", "mass_P", "inertia_R"} if k == "mass" or getattr(c, k))
    if c.auto_mass and masses:
        keys = ", ".join(f"controller.{k}" for k in masses)
        warnings.warn(ScenarioWarning(f"controller.auto_mass: true replaces {keys} (the robot's task-space inertia at the "
                                      "start pose wins; remove one)"), stacklevel=3)
    explicit = sorted(k for k in written & {"d_P", "hd_P", "d_R", "hd_R"} if getattr(c, k))  # (a dump writes [] for none)
    if "comparison" in written and c.comparison and explicit:
        used = "nothing" if set(explicit) >= ({"d_P", "hd_P", "d_R", "hd_R"} if c.k_R else {"d_P", "hd_P"}) else \
            "the dampings not given"
        warnings.warn(ScenarioWarning(f"controller.comparison = {c.comparison!r} beside explicit {', '.join(explicit)}: the explicit "
                                      f"dampings win, the comparison's zeta and psi give {used}"), stacklevel=3)


def _with_auto_masses(scenario, robot, task):
    """``controller.auto_mass``: the scenario with mass_P (and inertia_R) replaced by the diagonal of the
    robot's task-space inertia at the start pose in the gains' principal frames, and that
    :class:`~kdhd_drake.core.task_inertia.PrincipalInertia` (the off-diagonal share reported)."""
    import dataclasses

    from ..core.task_inertia import principal_inertia

    c = scenario.controller  # (mass, mass_P and inertia_R, if given, are replaced by what the robot has)
    x0 = reference_trajectory(scenario.trajectory, task, scenario.end_time + 2 * c.Ts, c.Ts).value(0.0).ravel()
    Lambda = robot.inertia_at(x0, plant_config=scenario.plant_config)
    if Lambda is None:
        raise ConfigError("controller.auto_mass", True, "a robot that gives its task-space inertia (inertia_at)")
    with scenario_section("controller"):
        pi = principal_inertia(Lambda, _principal_rotation(c, task))
    m = [float(v) for v in pi.masses]
    changes = {"mass_P": m[3:], "inertia_R": m[:3]} if task.full_pose else {"mass_P": m}
    return dataclasses.replace(scenario, controller=dataclasses.replace(c, **changes)), pi


def _principal_rotation(c, task) -> np.ndarray:
    """R (num_e x num_e, rows: the principal axes in W) of the gains of ``c``: R_WP, for a full pose
    blockdiag(R_WR, R_WP) in [w; v], for Schoenflies motion R_WP with the yaw."""
    from ..core.impedance import schoenflies_rotation
    from ..core.rotation import check_rotation_matrix

    R_WP = principal_frame_P(c)
    if task.full_pose:
        R = np.zeros((6, 6))
        R[:3, :3] = check_rotation_matrix(c.R_WR, "R_WR") if c.R_WR else np.eye(3)
        R[3:, 3:] = R_WP
        return R
    if task.num_e == 4:
        return schoenflies_rotation(R_WP)
    return R_WP[:task.num_e, :task.num_e]


FORCE_SOURCES = ("sensor", "observer", "contact")


def _check_force(scenario, robot, Ts) -> None:
    """The observer, force-sensor and force sections: each value, and what each needs."""
    from ..core.force_control import ForceLoop

    o, fs, f = scenario.observer, scenario.force_sensor, scenario.force
    if o is not None:
        if getattr(robot.kinematics, "kind", "") != "serial":
            raise ConfigError("observer", "a section", "a serial robot (a parallel robot's estimate needs its constrained "
                                                       "dynamics: the loop closures' reaction forces, not given by the tree's M, C, g)")
        if not o.gain > 0:
            raise ConfigError("observer.gain", o.gain, "a gain K_O in 1/s > 0")
        if not o.damping >= 0:
            raise ConfigError("observer.damping", o.damping, "a damping >= 0")
    if fs is not None:
        for name in ("bias", "noise_sigma"):
            if len(getattr(fs, name)) != 6:
                raise ConfigError(f"force_sensor.{name}", getattr(fs, name), "6 values, [torque; force]")
        if any(v < 0 for v in fs.noise_sigma):
            raise ConfigError("force_sensor.noise_sigma", fs.noise_sigma, "standard deviations >= 0")
        if not fs.filter_time_constant_s >= 0:
            raise ConfigError("force_sensor.filter_time_constant_s", fs.filter_time_constant_s, "a time constant in s >= 0")
    if f is None:
        return
    n = np.asarray(f.direction_W, dtype=float)
    if n.shape != (3,) or not np.linalg.norm(n) > 0:
        raise ConfigError("force.direction_W", f.direction_W, "a direction: 3 numbers, not all zero")
    if f.source not in FORCE_SOURCES:
        raise ConfigError("force.source", f.source, f"one of {', '.join(FORCE_SOURCES)}")
    needs = {"sensor": (fs, "a force_sensor section"), "observer": (o, "an observer section"),
             "contact": (scenario.tool.shape or None, "a tool (the tool section) in contact")}[f.source]
    if needs[0] is None:
        raise ConfigError("force.source", f.source, f"{needs[1]} for it")
    task = robot.kinematics.task
    if not task.full_pose and task.num_e - (1 if task.yaw else 0) != 3:
        raise ConfigError("force", "a section", "a robot whose task has the three translations")
    if not (isinstance(f.memory, int) and f.memory >= 0):
        raise ConfigError("force.memory", f.memory, "a whole number of samples >= 0 (0: the whole run)")
    if not f.t_start >= 0:
        raise ConfigError("force.t_start", f.t_start, "a time in s >= 0")
    ForceLoop(f.setpoint, f.kp, f.ki, f.order, Ts, f.max_speed, f.max_offset, f.memory or 1)  # (its own checks)


def _check_tank(scenario) -> None:
    tank = scenario.passivity.tank if scenario.passivity is not None else None
    if tank is None:
        return
    if not scenario.schedule:
        raise ConfigError("passivity.tank", "a tank", "a schedule whose stiffness changes go through it (schedule: [...])")
    for name in ("initial_J", "min_J", "max_J"):
        if not (isinstance(getattr(tank, name), (int, float)) and getattr(tank, name) >= 0):
            raise ConfigError(f"passivity.tank.{name}", getattr(tank, name), "an energy in J >= 0")
    if not tank.min_J <= tank.initial_J <= tank.max_J:
        raise ConfigError("passivity.tank.initial_J", tank.initial_J, f"an energy between min_J = {tank.min_J:g} and max_J = {tank.max_J:g} J")


def _scheduled_gains(c, task, gains, frac_filter, changes, Lambda_W=None):
    """The ScheduledGains of ``changes`` (the scenario's schedule) from the controller ``c``'s
    ``gains`` (and its filter ``frac_filter``, None for the paper's GL): each change's gains from
    the controller section as it then stands, or None."""
    import dataclasses

    from ..core.impedance import table2_ratios
    from ..core.schedule import ScheduledGains

    if not changes:
        return None
    out, current, end = [], c, 0.0
    for i, ch in enumerate(changes):
        key = f"schedule[{i}]"
        if not ch.t >= end - 1e-12:
            raise ConfigError(f"{key}.t", ch.t, f"a time >= {end:g} s (after the previous change's transition)")
        if not ch.transition_s >= 0:
            raise ConfigError(f"{key}.transition_s", ch.transition_s, "a duration in s >= 0 (0: a step)")
        edit = {}
        if ch.k_P:
            edit["k_P"] = list(ch.k_P)
        if ch.k_R:
            edit["k_R"] = list(ch.k_R)
        if ch.zeta is not None or ch.psi is not None:
            zeta, psi = (table2_ratios(current.law, current.comparison) if current.comparison else (current.zeta, current.psi))
            edit.update(comparison="", zeta=ch.zeta if ch.zeta is not None else zeta, psi=ch.psi if ch.psi is not None else psi)
        if ch.alpha is not None:
            edit["alpha"] = check_damper_order(ch.alpha, f"{key}.alpha")
        if ch.n is not None:
            edit["n"] = ch.n
        if not edit:
            raise ConfigError(key, "a change", "k_P, k_R, zeta, psi, alpha or n: something that changes")
        current = dataclasses.replace(current, **edit)
        dc_gain = iir_dc_gain(frac_filter and frac_filter.with_order(current.alpha, current.n))
        try:
            g = controller_gains(current, task, dc_gain, Lambda_W)
        except ConfigError as err:
            raise ConfigError(err.parameter.replace("controller.", f"{key}.", 1), err.value, err.expected) from err
        out.append((float(ch.t), float(ch.transition_s), g))
        end = ch.t + ch.transition_s
    return ScheduledGains(gains, tuple(out))

