"""Build the diagram of a scenario: robot, sensors, controller, reference, wrench, observer, loggers.

reference (C++ TrajectorySource) -> ImpedanceController <- sensors <- plant;
controller -> plant actuation; WrenchSource -> plant applied spatial forces; the robot's health
observer. Every logged signal is sampled at the controller period Ts by a VectorLogSink from
LogVectorOutput; the plant's state is logged too, for validation signals after the run. Between
two controller samples no system calls Python.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Adder, Gain, LogVectorOutput, MatrixGain, Multiplexer, Saturation, TrajectorySource

from ..robots.base import RobotHandles
from ..systems.contact_sensor import ContactSensor
from ..systems.impedance_controller import DIAGNOSTICS, JOINT_DIAGNOSTICS, ImpedanceController, diagnostics_layout
from ..systems.wrench_source import WrenchSource, step_wrench
from .drivers import driver_or_default, gravity_by
from .resolve import ResolvedScenario, resolve


@dataclass(eq=False)
class DiagramHandles:
    """Named parts of a built diagram (``diagram`` is None until the builder is built)."""

    diagram: object
    resolved: ResolvedScenario
    robot: RobotHandles
    controller: ImpedanceController
    observer: object
    wrench: WrenchSource
    reference: object
    loggers: dict = field(default_factory=dict)


# The controller reads the plant's state on one port and samples its reference beforehand where
# it can (:func:`_add_controller`); False: its q, q_dot, x_d and twist ports, as a user's own
# diagram wires them (the same numbers; the benchmarks measure what the ports cost).
ONE_PORT_READ = True


class _PartLog:
    """Rows ``rows`` of a VectorLog, read as a VectorLog of their own (data, sample_times)."""

    def __init__(self, log, rows):
        self._log, self._rows = log, rows

    def data(self):
        return np.array(self._log.data()[self._rows])  # (a copy: see controller_signals)

    def sample_times(self):
        return np.array(self._log.sample_times())

    def num_samples(self):
        return self._log.num_samples()


@dataclass(frozen=True)
class LoggedPart:
    """One signal of a logger that logs several at once (:func:`log_together`), or rows of another
    signal's logger (a joint's position in the plant's state): ``FindLog(context)`` gives its rows
    as a LogVectorOutput's logger gives its log."""

    logger: object
    rows: object  # a slice or an index array into the logger's vector

    def FindLog(self, context):
        return _PartLog(self.logger.FindLog(context), self.rows)


def log_together(builder, ports: dict, period: float, name: str) -> dict:
    """``ports`` (name -> vector output port) logged every ``period`` by one logger of a Multiplexer
    of them (one publish a sample, not one each: each costs Drake's dispatch of an event): name ->
    :class:`LoggedPart`, read as each port's own logger would be."""
    sizes = [port.size() for port in ports.values()]
    mux = builder.AddNamedSystem(name, Multiplexer(sizes))
    for i, port in enumerate(ports.values()):
        builder.Connect(port, mux.get_input_port(i))
    logger = LogVectorOutput(mux.get_output_port(), builder, period)
    ends = np.cumsum(sizes)
    return {key: LoggedPart(logger, slice(int(end) - size, int(end))) for key, size, end in zip(ports, sizes, ends)}


def reference_source(trajectory) -> TrajectorySource:
    """A TrajectorySource that holds the end value after the trajectory ends."""
    return TrajectorySource(trajectory, output_derivative_order=0, zero_derivatives_beyond_limits=True)


def periodic_wrench(w, end_time: float):
    """(F_W, torque_W) at t: the step of ``w`` plus its sinusoid, or a linear chirp from
    ``sine_frequency_hz`` to ``chirp_to_hz`` over [0, end_time]."""
    F0, T0 = np.asarray(w.force_W, dtype=float), np.asarray(w.torque_W, dtype=float)
    A = np.asarray(w.sine_amplitude_W, dtype=float)
    f0, f1 = w.sine_frequency_hz, (w.chirp_to_hz or w.sine_frequency_hz)
    rate = (f1 - f0) / end_time if end_time > 0 else 0.0

    def fn(t):
        step = (F0, T0) if t >= w.t_start else (np.zeros(3), np.zeros(3))
        phase = 2 * np.pi * (f0 * t + 0.5 * rate * t * t)
        return step[0] + A * np.sin(phase), step[1]

    return fn


def add_coulomb_friction(builder, q_dot_port, actuation_port, coulomb, velocity: float, prefix: str = ""):
    """actuation - F_c sat(q_dot / v_s): Coulomb friction of the actuated joints, regularised over
    |q_dot| < v_s, from Drake primitives (Gain, Saturation, Gain, Adder; no Python). Returns the
    output port to connect to the plant's actuation input."""
    n = len(coulomb)
    slope = builder.AddNamedSystem(prefix + "friction_slope", Gain(-1.0 / velocity, n))
    unit = builder.AddNamedSystem(prefix + "friction_sign", Saturation(-np.ones(n), np.ones(n)))
    force = builder.AddNamedSystem(prefix + "friction_force", MatrixGain(np.diag(coulomb)))
    total = builder.AddNamedSystem(prefix + "actuation_with_friction", Adder(2, n))
    builder.Connect(q_dot_port, slope.get_input_port())
    builder.Connect(slope.get_output_port(), unit.get_input_port())
    builder.Connect(unit.get_output_port(), force.get_input_port())
    builder.Connect(actuation_port, total.get_input_port(0))
    builder.Connect(force.get_output_port(), total.get_input_port(1))
    return total.get_output_port()


# Contact-force arrows in Meshcat: this many newtons per metre of arrow (Drake's default, 10 N/m,
# draws this project's 20 N press as a 2 m line through the whole scene).
CONTACT_NEWTONS_PER_METER = 500.0


def build_diagram(scenario, meshcat=None, contact_newtons_per_meter: float = CONTACT_NEWTONS_PER_METER,
                  live_gains: bool = False, live_wrench=None) -> DiagramHandles:
    """The diagram of ``scenario`` (a Scenario or a ResolvedScenario) with its loggers (see
    :func:`add_scenario` for the live inputs)."""
    builder = DiagramBuilder()
    handles = add_scenario(builder, scenario, meshcat=meshcat, contact_newtons_per_meter=contact_newtons_per_meter,
                           live_gains=live_gains, live_wrench=live_wrench)
    handles.diagram = builder.Build()
    return handles


def add_scenario(builder: DiagramBuilder, scenario, prefix: str = "", meshcat=None,
                 contact_newtons_per_meter: float = CONTACT_NEWTONS_PER_METER, live_gains: bool = False,
                 live_wrench=None) -> DiagramHandles:
    """Add everything of ``scenario`` to ``builder`` (system names start with ``prefix``).

    Returns the handles with ``diagram = None``; several scenarios can share one builder (each
    gets its own plant and SceneGraph), e.g. to show two controllers side by side in Meshcat.
    With ``meshcat``, the scenario's VisualizationConfig is applied (Drake's ApplyVisualizationConfig:
    illustration, proximity), its LCM side kept in memory, and the contact forces are drawn by
    Drake's ContactVisualizer at ``contact_newtons_per_meter`` (N per metre of arrow) when the
    config publishes contacts. Under CENIC a diagram may hold one continuous plant only (Drake
    refuses two), so two continuous scenarios cannot share a builder.

    Live (the interactive mode, :mod:`kdhd_drake.app.interactive`): ``live_gains`` gives the
    controller a "gains" input port (ImpedanceGains, abstract-valued) that the caller sets; with ``live_wrench`` (t -> (F_W, torque_W), sampled
    every Ts) the wrench comes from it and the controller's x_desired input is left to the caller.
    """
    r = resolve(scenario)
    s = r.scenario
    # The plant half and the controller half, the same as the bus's two programs, wired once here.
    # (the robot's checks of what the controller computes in its sample; the plant's observer the rest)
    plant_side = add_plant_side(builder, r, prefix, live_wrench, log_effort=False, controller_checks=True)
    # (gravity: where the scenario's driver says the robot adds it, a delay or a limit acts on the command alone)
    robot_gravity = s.gravity and gravity_by(driver_or_default(s.driver, r.robot.default_driver)) == "robot"
    ctrl_side = add_controller_side(builder, r, plant_side.q_port, plant_side.q_dot_port, prefix, live_gains, checks_health=True,
                                    reference=live_wrench is None, log_q=False, robot_gravity=robot_gravity)
    if s.passivity is not None:  # the passivity observer (and controller) on the controller's port
        from ..systems.passivity_monitor import PassivityMonitor

        monitor = builder.AddNamedSystem(prefix + "passivity", PassivityMonitor(r.law.kinematics, r.Ts, s.passivity.controller))
        builder.Connect(ctrl_side.controller.GetOutputPort("actuation"), monitor.GetInputPort("tau"))
        builder.Connect(plant_side.q_port, monitor.GetInputPort("q"))
        builder.Connect(plant_side.q_dot_port, monitor.GetInputPort("q_dot"))
        builder.Connect(monitor.GetOutputPort("tau_out"), plant_side.actuation.get_input_port())
        ctrl_side.loggers["energy"] = LogVectorOutput(monitor.GetOutputPort("energy"), builder, r.Ts)
    else:
        builder.Connect(ctrl_side.controller.GetOutputPort("actuation"), plant_side.actuation.get_input_port())
    if ctrl_side.force_tracker is not None:
        builder.Connect(plant_side.force_W, ctrl_side.force_tracker.GetInputPort("force_W"))
    handles, plant = plant_side.robot, plant_side.robot.plant
    if meshcat is not None:
        import copy

        from pydrake.lcm import DrakeLcm
        from pydrake.multibody.meshcat import ContactVisualizer, ContactVisualizerParams

        # Meshcat only: the LCM publishers the config also adds go to an in-memory bus, so that
        # nothing leaves this machine (Drake's default LCM is UDP multicast).
        from pydrake.systems.primitives import SharedPointerSystem
        from pydrake.visualization import ApplyVisualizationConfig

        lcm = DrakeLcm("memq://")
        SharedPointerSystem.AddToBuilder(builder=builder, value_to_hold=lcm)  # lives as long as the diagram
        config = copy.copy(s.visualization)
        config.publish_contacts = False  # drawn below, at a scale that fits the scene
        # The plant's applied-spatial-force input carries the scenario's wrench, so Drake's mouse
        # dragging (which needs that port) cannot be had: off, rather than a warning at start.
        config.mouse_interaction_stiffness = None
        ApplyVisualizationConfig(config, builder, plant=plant, scene_graph=handles.scene_graph, meshcat=meshcat, lcm=lcm)
        if s.visualization.publish_contacts:
            ContactVisualizer.AddToBuilder(builder, plant, meshcat, ContactVisualizerParams(
                publish_period=s.visualization.publish_period, newtons_per_meter=contact_newtons_per_meter,
                newton_meters_per_meter=contact_newtons_per_meter / 10, radius=0.004,
                prefix=f"{prefix}contact_forces"))
        if ctrl_side.force_tracker is not None:  # the wanted and the measured force, drawn at the tool
            from ..systems.force_arrows import ForceArrows

            task = r.robot.kinematics.task
            arrows = builder.AddNamedSystem(prefix + "force_arrows", ForceArrows(
                meshcat, s.force.direction_W, slice(4, 7) if task.full_pose else slice(0, 3), r.law.kinematics.num_x,
                s.visualization.publish_period, prefix=f"{prefix}force_loop"))
            builder.Connect(ctrl_side.force_tracker.GetOutputPort("force"), arrows.GetInputPort("force"))
            builder.Connect(ctrl_side.controller.GetOutputPort("x_measured"), arrows.GetInputPort("x"))
    loggers = {**plant_side.loggers, **ctrl_side.loggers}
    return DiagramHandles(None, r, handles, ctrl_side.controller, plant_side.observer, plant_side.wrench, ctrl_side.reference,
                          loggers)


def _add_robot(builder, r, prefix):
    """The robot's plant and its sensors: (handles, q port, q_dot port)."""
    s = r.scenario
    handles = r.robot.add_plant(builder, s.plant_config, prefix, s.friction, r.contact)
    q_port, q_dot_port = r.robot.add_sensors(builder, handles, prefix)
    return handles, q_port, q_dot_port


def _add_controller(builder, r, prefix, q_port, q_dot_port, live_gains=False, reference=True, checks_health=False,
                    robot_gravity=False):
    """The ImpedanceController and its reference(s), wired to the sensors' ports: (controller,
    reference source, None where the controller samples the reference itself); with ``reference``
    False its x_desired input is left for the caller to set; with ``robot_gravity`` the robot adds
    tau_g itself, so that a delay or a limit acts on the command alone (ImpedanceController's)."""
    s = r.scenario
    if live_gains and r.schedule is not None:
        from ..core.errors import ConfigError

        raise ConfigError("schedule", "a list of changes", "no schedule where the gains are set live (the interactive mode)")
    # One port read a sample where it can be: the plant's state itself where the sensors read it
    # (in the scenario's own diagram; not on the bus), the reference sampled beforehand where
    # nothing moves it while the run goes (no force loop, no live target).
    sensors = q_port.get_system()
    state_port = getattr(sensors, "state_port", None) if ONE_PORT_READ else None
    selection = None if state_port is None else (sensors.q_index, sensors.v_index, sensors.state_size)
    sampled = ONE_PORT_READ and reference and s.force is None and not live_gains
    ctrl = builder.AddNamedSystem(prefix + "controller", ImpedanceController(
        r.law, s.controller.actuation_delay_samples, s.controller.computation_delay, r.encoder, r.actuators,
        max_orientation_error_rad=s.health.max_orientation_error_rad, live_gains=live_gains or r.schedule is not None,
        implementation=s.controller.implementation, plant_state_selection=selection,
        reference_samples=r.reference_samples(r.n_samples + 3) if sampled else None,
        health_check=r.robot.controller_health(s.health, r.Ts) if checks_health else None,
        robot_gravity=r.law.kinematics if robot_gravity else None))
    if r.schedule is not None:  # the schedule's gains, taken at each sample (through the tank: paid for)
        from ..systems.gain_schedule import GainSchedule, TankedGainSchedule

        tank = s.passivity.tank if s.passivity is not None else None
        schedule = builder.AddNamedSystem(prefix + "gain_schedule", GainSchedule(r.schedule) if tank is None else
                                          TankedGainSchedule(r.schedule, r.Ts, tank.initial_J, tank.min_J, tank.max_J))
        builder.Connect(schedule.GetOutputPort("gains"), ctrl.GetInputPort("gains"))
        if tank is not None:
            builder.Connect(ctrl.GetOutputPort("error"), schedule.GetInputPort("error"))
            builder.Connect(ctrl.GetOutputPort("error_dot"), schedule.GetInputPort("error_dot"))
    if state_port is None:
        builder.Connect(q_port, ctrl.GetInputPort("q_measured"))
    else:
        builder.Connect(state_port, ctrl.GetInputPort("plant_state"))
    ref = None
    if reference and not sampled:
        ref = builder.AddNamedSystem(prefix + "reference", reference_source(r.reference))
        if s.force is not None:  # the force loop moves the reference along its direction
            tracker = builder.AddNamedSystem(prefix + "force_tracker", force_tracker(r))
            builder.Connect(ref.get_output_port(), tracker.GetInputPort("x_desired_in"))
            builder.Connect(tracker.GetOutputPort("x_desired"), ctrl.GetInputPort("x_desired"))
        else:
            builder.Connect(ref.get_output_port(), ctrl.GetInputPort("x_desired"))
    if r.law.derivative == "measured_velocity" and not sampled:
        ref_dot = builder.AddNamedSystem(prefix + "reference_dot", reference_source(r.reference_dot))
        builder.Connect(ref_dot.get_output_port(), ctrl.GetInputPort("x_desired_dot"))
    if (r.law.derivative == "measured_velocity" or r.law.kinematics.needs_joint_velocity) and state_port is None:
        builder.Connect(q_dot_port, ctrl.GetInputPort("q_dot_measured"))
    return ctrl, ref


def force_tracker(r):
    """The scenario's ForceTracker (its ForceLoop from the force section)."""
    from ..core.force_control import ForceLoop
    from ..systems.force_tracking import ForceTracker

    f, task, Ts = r.scenario.force, r.robot.kinematics.task, r.Ts
    loop = ForceLoop(f.setpoint, f.kp, f.ki, f.order, Ts, f.max_speed, f.max_offset, f.memory or r.n_samples + 2)
    position = slice(4, 7) if task.full_pose else slice(0, 3)
    return ForceTracker(loop, f.direction_W, position, r.law.kinematics.num_x, Ts, f.t_start)


def _connect_actuation(builder, r, handles, q_dot_port, actuation_port, prefix):
    """``actuation_port`` (the effort) to the plant, through the regularised Coulomb friction if any."""
    s = r.scenario
    coulomb = np.broadcast_to(np.asarray(s.friction.actuated_coulomb or [0.0], dtype=float), (r.law.kinematics.num_q,))
    if np.any(coulomb > 0):
        builder.Connect(add_coulomb_friction(builder, q_dot_port, actuation_port, coulomb, s.friction.coulomb_velocity, prefix),
                        handles.actuation_input_port)
    else:
        builder.Connect(actuation_port, handles.actuation_input_port)


def _add_wrench_and_observer(builder, r, handles, prefix, live_wrench=None, controller_checks=False):
    """The external wrench (connected when it is not zero) and the robot's health observer."""
    s, Ts, plant = r.scenario, r.Ts, handles.plant
    w = s.wrench
    body, p_BoBq_B = r.robot.wrench_point(handles, w.body, w.point_B)
    if live_wrench is not None:
        wrench = builder.AddNamedSystem(prefix + "wrench", WrenchSource.sampled(plant, body, live_wrench, Ts, p_BoBq_B))
        builder.Connect(wrench.GetOutputPort("spatial_forces"), plant.get_applied_spatial_force_input_port())
    elif w.sine_frequency_hz > 0:  # a sinusoid or chirp on the step, sampled every Ts
        wrench = builder.AddNamedSystem(prefix + "wrench", WrenchSource.sampled(
            plant, body, periodic_wrench(w, r.end_time), Ts, p_BoBq_B))
    else:
        times, wrenches = step_wrench(w.force_W, w.torque_W, w.t_start)
        wrench = builder.AddNamedSystem(prefix + "wrench", WrenchSource(plant, body, times, wrenches, p_BoBq_B))
    if live_wrench is None and not r.wrench_is_zero:  # an unconnected port applies no force, at no cost
        builder.Connect(wrench.GetOutputPort("spatial_forces"), plant.get_applied_spatial_force_input_port())
    observer = r.robot.add_health_observer(builder, handles, s.health, prefix, controller_checks)
    return wrench, observer


def _add_contact_sensor(builder, r, handles, prefix):
    if r.contact is None:
        return None
    g = handles.contact_geometry
    contact = builder.AddNamedSystem(prefix + "contact_sensor", ContactSensor(g.tool, g.objects))
    builder.Connect(handles.plant.get_contact_results_output_port(), contact.GetInputPort("contact_results"))
    builder.Connect(handles.scene_graph.get_query_output_port(), contact.GetInputPort("geometry_query"))
    return contact


@dataclass(eq=False)
class PlantSide:
    """The robot as hardware (the plant half of a scenario's diagram; the bus's robot program): the
    plant, sensors, wrench, health observer and contact sensor of a scenario, its effort coming in
    through ``actuation`` (a PassThrough), and the plant-side loggers (q, wrench, state, the effort
    the plant is given, contact)."""

    diagram: object
    resolved: ResolvedScenario
    robot: RobotHandles
    actuation: object
    q_port: object
    q_dot_port: object
    loggers: dict
    wrench: object = None
    observer: object = None
    force_W: object = None  # the force the tool applies on the environment (W), for the force loop


def add_plant_side(builder, scenario, prefix: str = "", live_wrench=None, log_effort: bool = True,
                   controller_checks: bool = False) -> PlantSide:
    """Add the plant half of ``scenario`` to ``builder`` (``diagram`` None until built); with
    ``live_wrench`` (t -> (F_W, torque_W), sampled every Ts) the wrench comes from it; with
    ``log_effort`` the effort the plant is given is logged (the robot program's; in one diagram the
    controller's own logger has it); with ``controller_checks`` its health observer leaves out what
    the controller checks in its sample."""
    from pydrake.systems.primitives import PassThrough

    r = resolve(scenario)
    handles, q_port, q_dot_port = _add_robot(builder, r, prefix)
    actuation = builder.AddNamedSystem(prefix + "actuation", PassThrough(r.law.kinematics.num_q))
    _connect_actuation(builder, r, handles, q_dot_port, actuation.get_output_port(), prefix)
    wrench, observer = _add_wrench_and_observer(builder, r, handles, prefix, live_wrench, controller_checks)
    contact = _add_contact_sensor(builder, r, handles, prefix)
    Ts = r.Ts
    # (one logger: the state, the wrench and the effort through a Multiplexer; q, where the sensors
    # pick it from the state, as the state's rows, else a part of its own)
    logged = {"wrench": wrench.GetOutputPort("wrench_W"), "state": handles.plant.get_state_output_port()}
    if log_effort:
        logged["effort"] = actuation.get_output_port()
    sensors = q_port.get_system()
    picked = getattr(sensors, "state_size", None) == handles.plant.num_multibody_states()  # (its indices are the plant state's)
    if not picked:
        logged["q"] = q_port
    loggers = log_together(builder, logged, Ts, prefix + "plant_logs")
    if picked:
        state = loggers["state"]
        loggers["q"] = LoggedPart(state.logger, state.rows.start + sensors.q_index)
    if contact is not None:
        loggers["contact"] = LogVectorOutput(contact.GetOutputPort("contact"), builder, Ts)
    force_W = _add_force_sensing(builder, r, handles, actuation.get_output_port(), contact, loggers, prefix)
    return PlantSide(None, r, handles, actuation, q_port, q_dot_port, loggers, wrench, observer, force_W)


def _add_force_sensing(builder, r, handles, effort_port, contact, loggers, prefix):
    """The momentum observer and the force-torque sensor of the scenario, if any, logged
    (``tau_ext_hat``, ``F_hat``; ``F_sensor``, ``F_sensor_W``); returns the port of the force the tool
    applies on its environment (W) from the force loop's source, or None without a force loop."""
    from pydrake.systems.primitives import MatrixGain

    s, Ts, plant = r.scenario, r.Ts, handles.plant
    ports = {}
    if s.observer is not None:
        from ..systems.momentum_observer import MomentumObserver

        obs = builder.AddNamedSystem(prefix + "momentum_observer", MomentumObserver(
            r.robot.kinematics, s.observer.gain, Ts, s.observer.damping))
        builder.Connect(plant.get_state_output_port(), obs.GetInputPort("state"))
        builder.Connect(effort_port, obs.GetInputPort("tau"))
        loggers["tau_ext_hat"] = LogVectorOutput(obs.GetOutputPort("tau_ext"), builder, Ts)
        loggers["F_hat"] = LogVectorOutput(obs.GetOutputPort("wrench_ext"), builder, Ts)
        task = r.robot.kinematics.task
        select = np.zeros((3, task.num_e))
        for i, spatial in enumerate(task.selection):
            if spatial >= 3:
                select[spatial - 3, i] = -1.0  # (the push is minus the external force on the tool)
        push = builder.AddNamedSystem(prefix + "observer_push_W", MatrixGain(select))
        builder.Connect(obs.GetOutputPort("wrench_ext"), push.get_input_port())
        ports["observer"] = push.get_output_port()
    if s.force_sensor is not None:
        from ..systems.force_torque_sensor import ForceTorqueSensor

        c = s.force_sensor
        sensor = builder.AddNamedSystem(prefix + "force_torque_sensor", ForceTorqueSensor(
            plant, r.force_sensor_joint(plant), Ts, c.bias, c.noise_sigma, c.filter_time_constant_s, c.seed, r.n_samples))
        builder.Connect(plant.get_reaction_forces_output_port(), sensor.GetInputPort("reaction_forces"))
        builder.Connect(plant.get_body_poses_output_port(), sensor.GetInputPort("body_poses"))
        loggers["F_sensor"] = LogVectorOutput(sensor.GetOutputPort("wrench_S"), builder, Ts)
        loggers["F_sensor_W"] = LogVectorOutput(sensor.GetOutputPort("force_W"), builder, Ts)
        ports["sensor"] = sensor.GetOutputPort("force_W")
    if contact is not None:
        push = builder.AddNamedSystem(prefix + "contact_push_W", MatrixGain(np.hstack([-np.eye(3), np.zeros((3, 5))])))
        builder.Connect(contact.GetOutputPort("contact"), push.get_input_port())
        ports["contact"] = push.get_output_port()
    return ports.get(s.force.source) if s.force is not None else None


# The controller's "diagnostics" (DIAGNOSTICS, then JOINT_DIAGNOSTICS) by the names of a run's signals.
DIAGNOSTIC_SIGNALS = ("xd", "x", "e", "edot", "efrac")
JOINT_DIAGNOSTIC_SIGNALS = ("q_used", "tau_cmd")


def split_diagnostics(rows, kinematics) -> dict:
    """Rows of the controller's "diagnostics" as a run's signals by name: xd, x, e, edot, efrac
    (:data:`DIAGNOSTIC_SIGNALS`), q_used, tau_cmd."""
    layout = diagnostics_layout(kinematics.num_x, kinematics.num_e, kinematics.num_q)
    return {short: rows[:, layout[name]] for short, name in
            zip(DIAGNOSTIC_SIGNALS + JOINT_DIAGNOSTIC_SIGNALS, DIAGNOSTICS + JOINT_DIAGNOSTICS)}


def controller_signals(logs: dict, kinematics, current=None) -> dict:
    """The signals of the loggers ``q``, ``tau`` and ``diagnostics`` (their logs by name) aligned
    as :func:`~kdhd_drake.scenario.run.simulate` aligns them (row k: sample k; a controller's rows
    are logged at the next sample): t, q, tau and those of :func:`split_diagnostics`.
    ``current``: (diagnostics, actuation) of the last sample taken, not logged yet, appended."""
    # Copies: a VectorLog's data() is a view of its storage, which the log reallocates as it grows, so
    # a view kept across a later advance (an interactive session's) would read freed memory.
    q = np.array(logs["q"].data()).T  # the plant's (or the status's) q of t_k, logged at t_k
    tau, diag = np.array(logs["tau"].data()).T[1:], np.array(logs["diagnostics"].data()).T[1:]
    if current is not None and len(q) > len(tau):
        diag, tau = np.vstack([diag, current[0]]), np.vstack([tau, current[1]])
    n = min(len(q), len(tau))
    out = {"t": np.array(logs["q"].sample_times())[:n], "q": q[:n], "tau": tau[:n], **split_diagnostics(diag[:n], kinematics)}
    for k in ("gains_applied", "tank"):  # (a schedule's: row k, the gains of sample k, as simulate's)
        if k in logs and len(logs[k].data().T) >= n:
            out[k] = np.array(logs[k].data()).T[:n]
    return out


@dataclass(eq=False)
class ControllerSide:
    """The controller as a program (for :mod:`kdhd_drake.app.bus.controller`): the ImpedanceController and
    its reference fed by the given measurement ports, and the controller-side loggers (q, tau,
    diagnostics)."""

    diagram: object
    resolved: ResolvedScenario
    controller: ImpedanceController
    loggers: dict
    reference: object = None
    force_tracker: object = None  # with a force loop: its force_W input is for the caller to connect

    def signals(self, root_context) -> dict:
        """The logged signals, aligned as :func:`~kdhd_drake.scenario.run.simulate` aligns them
        (row k: sample k), from the first sample the controller took."""
        return controller_signals({k: lg.FindLog(root_context) for k, lg in self.loggers.items()},
                                  self.resolved.law.kinematics)


def add_controller_side(builder, scenario, q_port, q_dot_port, prefix: str = "", live_gains: bool = False,
                        reference: bool = True, log_q: bool = True, checks_health: bool = False,
                        robot_gravity: bool = False) -> ControllerSide:
    """Add the controller half of ``scenario`` to ``builder``, its measurements from ``q_port`` and
    ``q_dot_port``; with ``log_q`` its loggers log the q it measures too (the program's: the plant
    half, which logs it, is in another); with ``checks_health`` the controller makes the robot's
    checks of what it computes (:meth:`~kdhd_drake.robots.base.Robot.controller_health`; the plant
    half then leaves them out: ``add_plant_side(controller_checks=True)``). ``live_gains``,
    ``reference``, ``robot_gravity``: as :func:`_add_controller`'s."""
    r = resolve(scenario)
    ctrl, ref = _add_controller(builder, r, prefix, q_port, q_dot_port, live_gains, reference, checks_health, robot_gravity)
    Ts = r.Ts
    logged = {"q": q_port} if log_q else {}
    logged.update(tau=ctrl.GetOutputPort("actuation"), diagnostics=ctrl.GetOutputPort("diagnostics"))
    loggers = log_together(builder, logged, Ts, prefix + "controller_logs")
    if r.schedule is not None:
        sched = builder.GetSubsystemByName(prefix + "gain_schedule")
        loggers["gains_applied"] = LogVectorOutput(sched.GetOutputPort("applied"), builder, Ts)
        if sched.HasOutputPort("tank"):
            loggers["tank"] = LogVectorOutput(sched.GetOutputPort("tank"), builder, Ts)
    tracker = None
    if r.scenario.force is not None and reference:
        tracker = builder.GetSubsystemByName(prefix + "force_tracker")
        loggers["force"] = LogVectorOutput(tracker.GetOutputPort("force"), builder, Ts)
    return ControllerSide(None, r, ctrl, loggers, ref, tracker)
