"""One resolve step: validate a Scenario before anything is built or run, and produce what a run
needs (robot, gains, law, reference, timing). Each check is written once, where its value is used
(the core's functions and classes check their own arguments); resolve calls them, so that every
error arrives before the run and names the scenario key (:func:`scenario_section`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.compiled import check_implementation, native_module
from ..core.control import ImpedanceControlLaw, check_delays, check_derivative
from ..core.errors import ConfigError
from ..core.fractional import check_history_start
from ..core.hardware import ActuatorLimits, EncoderModel, actuator_limits, encoder_model
from ..core.impedance import ImpedanceGains
from ..robots.base import Robot
from ..robots.contact_geometry import check_contact
from .files import check_finite, source_of
from .gains import check_damper_order, controller_gains, iir_dc_gain, principal_rotation, scenario_section, scheduled_gains, with_auto_masses
from .reference import reference_trajectory
from .schema import TRAJECTORY_KINDS, Scenario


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
    from .files import with_changes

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
        scenario, tuning_inertia = with_auto_masses(scenario, robot, task)
        c = scenario.controller
        R = principal_rotation(c, task)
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
    schedule = scheduled_gains(c, task, gains, frac_filter, scenario.schedule, Lambda_W)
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
