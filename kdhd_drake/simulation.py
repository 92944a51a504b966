"""Build the diagram of a scenario, run it, and return its logged signals.

Diagram: reference (TrajectorySource) -> ImpedanceController <- MeasuredSliders <- plant;
controller -> plant actuation; WrenchSource -> plant applied spatial forces; PlatformObserver
(the 3-PUU's health check). A serial robot (``robot: serial``) swaps in its plant, joint sensors and
PlantKinematics. Every logged signal is sampled at the controller period Ts by a VectorLogSink
from LogVectorOutput; the simulator's state is logged too, for validation signals after the run.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from .control import ImpedanceControlLaw, Puu3Kinematics
from .errors import ConfigError, SimulationHealthError, WorkspaceError
from .impedance import ImpedanceGains, check_law, make_gains
from .kinematics import check_pose
from .control import DERIVATIVES
from .fractional import HISTORY_STARTS
from .model import LEG_INERTIA_MODELS
from .plant import MeasuredSliders, PlatformObserver, Puu3Handles, add_3puu, set_platform_position
from .scenario import TRAJECTORY_KINDS, Scenario, check_finite
from .systems import ImpedanceController, WrenchSource, step_wrench
from .trajectories import reference_trajectory, trajectory_source

# Logged signals: name -> (components, unit). Column names are f"{name}_{component}_{unit}".
SIGNALS = {
    "xd": (("x", "y", "z"), "m"),  # reference x_d, W frame
    "x": (("x", "y", "z"), "m"),  # measured: FK of the measured q, W frame
    "xp": (("x", "y", "z"), "m"),  # platform origin from the simulator, W frame
    "q": (("1", "2", "3"), "m"),
    "tau": (("1", "2", "3"), "N"),  # actuator effort held on the plant
    "e": (("x", "y", "z"), "m"),
    "edot": (("x", "y", "z"), "m/s"),
    "efrac": (("x", "y", "z"), "m/s^alpha"),  # alpha-order derivative of e
    "F": (("x", "y", "z"), "N"),  # applied force, W frame
    "closure": (("",), "m"),  # largest loop-closure error
    "rotation": (("",), "rad"),  # platform rotation angle
}


def gains_of(controller, num_x: int = 3) -> ImpedanceGains:
    """World-frame gains of a ControllerConfig (eqs. 8, 9, 11, 17, 21, 22).

    A bad value raises ConfigError naming it as a scenario key (``controller.k_P[1]``, ...).
    """
    c = controller
    try:
        if c.R_WP:
            R_WP = np.asarray(c.R_WP, dtype=float)
            if R_WP.shape != (3, 3):
                raise ConfigError("R_WP", c.R_WP, "a 3 x 3 rotation matrix (rows: the P axes in W)")
        else:
            th = math.radians(c.principal_rotation_z_deg)
            R_WP = np.array([[math.cos(th), math.sin(th), 0.0], [-math.sin(th), math.cos(th), 0.0], [0, 0, 1.0]])
        if len(c.k_P) != num_x:
            raise ConfigError("k_P", c.k_P, f"{num_x} principal stiffnesses, one per external coordinate")
        for name in ("d_P", "hd_P", "mass_P"):
            if getattr(c, name) and len(getattr(c, name)) != num_x:
                raise ConfigError(name, getattr(c, name), f"{num_x} principal values, or nothing")
        return make_gains(
            check_law(c.law), c.k_P, R_WP, mass=c.mass_P or c.mass, comparison=c.comparison or None, zeta=c.zeta,
            psi=c.psi, d_P=c.d_P or None, hd_P=c.hd_P or None, alpha=c.alpha, n=c.n, Ts=c.Ts)
    except ConfigError as err:
        if err.parameter.startswith("controller."):
            raise
        raise ConfigError(f"controller.{err.parameter}", err.value, err.expected) from None


def _check_vector(value, name, unit):
    if len(value) != 3:
        raise ConfigError(name, value, f"three coordinates [{unit}], W frame")


def validate(scenario: Scenario) -> None:
    """Check everything that can be checked before simulating; raise ConfigError/WorkspaceError.

    The reference is checked at every controller sample and at its breakpoints: a point outside
    the workspace or too close to a singularity is an error that says at which time.
    """
    check_finite(scenario)
    c, p = scenario.controller, scenario.plant
    gains_of(c, data_width(scenario))
    if not p.time_step > 0:
        raise ConfigError("plant.time_step", p.time_step, "a plant step in seconds > 0")
    if p.time_step > c.Ts * (1 + 1e-12):
        raise ConfigError("plant.time_step", p.time_step, f"a step no larger than controller.Ts = {c.Ts} s")
    ratio = c.Ts / p.time_step
    if abs(ratio - round(ratio)) > 1e-9 * ratio:
        raise ConfigError("plant.time_step", p.time_step, f"a step that divides controller.Ts = {c.Ts} s")
    if p.leg_inertia not in LEG_INERTIA_MODELS:
        raise ConfigError("plant.leg_inertia", p.leg_inertia, f"one of {LEG_INERTIA_MODELS}")
    if scenario.duration < 0:
        raise ConfigError("duration", scenario.duration, "a duration in seconds > 0 (or 0 for the trajectory's)")
    w, h = scenario.wrench, scenario.health
    _check_vector(w.force_W, "wrench.force_W", "N")
    _check_vector(w.torque_W, "wrench.torque_W", "N m")
    for name in ("max_closure_m", "max_rotation_rad", "check_period"):
        if not getattr(h, name) > 0:
            raise ConfigError(f"health.{name}", getattr(h, name), "a number > 0")
    if c.derivative not in DERIVATIVES:
        raise ConfigError("controller.derivative", c.derivative, f"one of {DERIVATIVES}")
    if c.history_start not in HISTORY_STARTS:
        raise ConfigError("controller.history_start", c.history_start, f"one of {HISTORY_STARTS}")
    if isinstance(c.actuation_delay_samples, bool) or c.actuation_delay_samples < 0:
        raise ConfigError("controller.actuation_delay_samples", c.actuation_delay_samples, "an integer >= 0")
    if scenario.trajectory.kind not in TRAJECTORY_KINDS:
        raise ConfigError("trajectory.kind", scenario.trajectory.kind, f"one of {TRAJECTORY_KINDS}")
    if scenario.robot == "serial":
        return  # the rest needs the robot's model: serial.validate_serial
    if scenario.robot != "puu3":
        raise ConfigError("robot", scenario.robot, "'puu3' or 'serial'")
    _check_vector(scenario.trajectory.start_W, "trajectory.start_W", "m")
    traj = reference_trajectory(scenario.trajectory)
    T = scenario.end_time
    times = np.union1d(np.arange(0.0, T + c.Ts / 2, c.Ts), [b for b in traj.get_segment_times() if b <= T])
    for t in times:
        try:
            check_pose(traj.value(min(t, traj.end_time())).ravel())
        except WorkspaceError as err:
            raise WorkspaceError(f"reference trajectory at t = {t:.4g} s: {err}") from None


@dataclass
class DiagramHandles:
    """Named parts of a built diagram."""

    diagram: object
    robot: Puu3Handles
    controller: ImpedanceController
    observer: PlatformObserver
    wrench: WrenchSource
    reference: object
    loggers: dict = field(default_factory=dict)


def build_diagram(scenario: Scenario, meshcat=None) -> DiagramHandles:
    """The diagram of ``scenario`` with loggers of every signal in SIGNALS (sampled at Ts)."""
    builder = DiagramBuilder()
    handles = add_scenario(builder, scenario, meshcat=meshcat)
    handles.diagram = builder.Build()
    return handles


def add_scenario(builder: DiagramBuilder, scenario: Scenario, prefix: str = "", meshcat=None) -> DiagramHandles:
    """Add everything of ``scenario`` to ``builder`` (system names start with ``prefix``).

    Returns the handles with ``diagram = None``; several scenarios can share one builder (each
    gets its own plant and SceneGraph), e.g. to show two controllers side by side in Meshcat.
    The robot is the 3-PUU (``scenario.robot == "puu3"``) or a serial robot from an SDF model
    (``"serial"``); the controller and everything around it are the same.
    """
    validate(scenario)
    c = scenario.controller
    if scenario.robot == "serial":
        from .serial import add_joint_sensors, add_serial_robot, validate_serial

        robot = add_serial_robot(builder, scenario.serial, scenario.plant, prefix=prefix)
        kin = robot.kinematics
        validate_serial(scenario, kin)
        q_port, q_dot_port = add_joint_sensors(builder, robot, prefix)
        wrench_body = robot.frame.body()
        p_BoBq_B = robot.frame.GetFixedPoseInBodyFrame().translation()
    else:
        robot = add_3puu(builder, scenario.plant, prefix=prefix)
        kin = Puu3Kinematics(robot.geometry, robot.gravity_W)
        sensors = builder.AddNamedSystem(prefix + "sensors", MeasuredSliders(robot))
        builder.Connect(robot.plant.get_state_output_port(robot.model_instance), sensors.get_input_port(0))
        q_port, q_dot_port = sensors.GetOutputPort("q_measured"), sensors.GetOutputPort("q_dot_measured")
        wrench_body, p_BoBq_B = robot.platform, np.zeros(3)
    plant = robot.plant
    gains = gains_of(c, kin.num_x)
    law = ImpedanceControlLaw(gains, kin, c.derivative, c.history_start)
    ctrl = builder.AddNamedSystem(prefix + "controller", ImpedanceController(law, c.actuation_delay_samples))
    builder.Connect(q_port, ctrl.GetInputPort("q_measured"))
    traj = reference_trajectory(scenario.trajectory, kin.num_x)
    ref = builder.AddNamedSystem(prefix + "reference", trajectory_source(traj))
    builder.Connect(ref.get_output_port(), ctrl.GetInputPort("x_desired"))
    if law.derivative == "measured_velocity":
        ref_dot = builder.AddNamedSystem(prefix + "reference_dot", trajectory_source(traj.derivative(1)))
        builder.Connect(ref_dot.get_output_port(), ctrl.GetInputPort("x_desired_dot"))
        builder.Connect(q_dot_port, ctrl.GetInputPort("q_dot_measured"))
    builder.Connect(ctrl.GetOutputPort("actuation"), robot.actuation_input_port)
    w = scenario.wrench
    wrench = builder.AddNamedSystem(prefix + "wrench", WrenchSource(
        plant, wrench_body, step_wrench(w.force_W, w.torque_W, w.t_start), p_BoBq_B))
    if np.any(w.force_W) or np.any(w.torque_W):  # a zero wrench need not cost a call every step
        builder.Connect(wrench.GetOutputPort("spatial_forces"), plant.get_applied_spatial_force_input_port())
    observer = None
    if scenario.robot != "serial":
        h = scenario.health
        observer = builder.AddNamedSystem(prefix + "observer", PlatformObserver(
            robot, h.check_period, h.max_closure_m, h.max_rotation_rad))
        builder.Connect(plant.get_state_output_port(), observer.get_input_port(0))
    if meshcat is not None:
        from pydrake.geometry import MeshcatVisualizer
        from pydrake.geometry import MeshcatVisualizerParams

        params = MeshcatVisualizerParams(prefix=prefix.rstrip('_/') or 'visualizer')
        MeshcatVisualizer.AddToBuilder(builder, robot.scene_graph, meshcat, params)
    Ts = c.Ts
    loggers = {
        "xd": LogVectorOutput(ref.get_output_port(), builder, Ts),
        "q": LogVectorOutput(q_port, builder, Ts),
        "tau": LogVectorOutput(ctrl.GetOutputPort("actuation"), builder, Ts),
        "x_ctrl": LogVectorOutput(ctrl.GetOutputPort("x_measured"), builder, Ts),
        "e": LogVectorOutput(ctrl.GetOutputPort("error"), builder, Ts),
        "edot": LogVectorOutput(ctrl.GetOutputPort("error_dot"), builder, Ts),
        "efrac": LogVectorOutput(ctrl.GetOutputPort("error_frac"), builder, Ts),
        "wrench": LogVectorOutput(wrench.GetOutputPort("force_W"), builder, Ts),
        # The simulator's full state, for the validation signals (computed after the run, which
        # costs less than an observer evaluated inside the loop at every sample).
        "state": LogVectorOutput(plant.get_state_output_port(), builder, Ts),
    }
    return DiagramHandles(None, robot, ctrl, observer, wrench, ref, loggers)


@dataclass
class Signals:
    """Logged signals of one run, sampled at t_k = k Ts, W frame, SI units.

    ``sig[name]`` is an array (samples x components); ``spec`` gives names and units (SIGNALS for
    the 3-PUU). Row k holds the plant at t_k and what the controller computed from the measurement
    at t_k (x, e, e^(1), e^(alpha), and tau, the effort held on [t_k, t_{k+1})). The 3-PUU's
    validation signals (xp, closure, rotation) are computed from ``plant_state`` when first read.
    """

    t: np.ndarray
    data: dict
    scenario: Scenario
    # The simulator's full state at each sample (plant positions then velocities).
    plant_state: np.ndarray | None = None
    # Serial robots: (position unit, effort unit) of each joint.
    joint_units: list | None = None

    def __getitem__(self, name) -> np.ndarray:
        if name in ("xp", "closure", "rotation") and name not in self.data:
            # Validation signals are computed when first asked for (Table 3 does not need them).
            platform = platform_signals(_validation_robot(), self.plant_state)
            self.data.update(xp=platform[:, :3], closure=platform[:, 3], rotation=platform[:, 4])
        return self.data[name]

    @property
    def spec(self) -> dict:
        """{signal: [(component, unit), ...]} of this run's robot."""
        if self.scenario.robot == "serial":
            from .serial import serial_signal_spec

            return serial_signal_spec(self.scenario, self.joint_units)
        return {name: [(c, unit) for c in comps] for name, (comps, unit) in SIGNALS.items()}

    def columns(self) -> tuple[list[str], np.ndarray]:
        """(header, table) with one row per sample: t_s then f"{name}_{component}_{unit}"."""
        names = ["t_s"]
        cols = [self.t[:, None]]
        alpha = f"{self.scenario.controller.alpha:g}"
        for name, comps in self.spec.items():
            for c, unit in comps:
                u = unit.replace("^alpha", alpha).replace("/", "_per_").replace(" ", "_")
                names.append(f"{name}_{c}_{u}" if c else f"{name}_{u}")
            cols.append(self[name].reshape(len(self.t), -1))
        return names, np.hstack(cols)


def _log(logger, context):
    log = logger.FindLog(context)
    return log.sample_times(), log.data().T


@functools.lru_cache(maxsize=1)
def _validation_robot() -> Puu3Handles:
    """A plant to evaluate the kinematics of logged states (the inertias do not matter)."""
    return add_3puu(DiagramBuilder())


def platform_signals(robot: Puu3Handles, states: np.ndarray) -> np.ndarray:
    """[x_W (3), closure error, rotation] of the platform for each row of plant states."""
    from .plant import closure_errors

    ctx = robot.plant.CreateDefaultContext()
    out = np.empty((len(states), 5))
    for k, state in enumerate(states):
        robot.plant.SetPositionsAndVelocities(ctx, state)
        x, closure, angle = closure_errors(robot, ctx)
        out[k, :3], out[k, 3], out[k, 4] = x, closure, angle
    return out


def data_width(scenario: Scenario) -> int:
    """Number of external coordinates of a run: 3, or 4 for a serial robot in Schoenflies motion."""
    if scenario.robot == "serial":
        from .serial import COORDINATES

        return len(COORDINATES[scenario.serial.coordinates])
    return 3


def generalized_force(scenario: Scenario) -> np.ndarray:
    """The external wrench in the external coordinates: F_W, and the torque about z for yaw."""
    w = scenario.wrench
    F = np.asarray(w.force_W, dtype=float)
    return np.append(F, w.torque_W[2]) if data_width(scenario) == 4 else F


def simulate(scenario: Scenario, handles: DiagramHandles | None = None) -> Signals:
    """Run ``scenario`` from its start pose at rest; return its signals from 0 to its end time.

    Raises SimulationHealthError if the closure error, the platform rotation or the finiteness
    of the state crosses the scenario's health thresholds.
    """
    handles = handles or build_diagram(scenario)
    diagram, robot = handles.diagram, handles.robot
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    plant_context = robot.plant.GetMyMutableContextFromRoot(context)
    if scenario.robot == "serial":
        from .serial import set_serial_start

        set_serial_start(robot, plant_context, scenario)
    else:
        set_platform_position(robot, plant_context, scenario.trajectory.start_W)
    Ts = scenario.controller.Ts
    T = scenario.end_time
    n_samples = int(round(T / Ts)) + 1
    simulator.Initialize()
    try:
        # One sample more, so the controller's log (which lags by one sample) covers [0, T]; the
        # half sample keeps the publish at T + Ts inside the run whatever the round-off.
        simulator.AdvanceTo(T + 1.5 * Ts)
    except RuntimeError as err:
        raise SimulationHealthError(f"scenario {scenario.name!r}: {err}") from None
    logs = {k: _log(lg, context) for k, lg in handles.loggers.items()}
    t = logs["q"][0][:n_samples]
    # A periodic publish at t_k runs before the discrete updates at t_k, so the controller's
    # diagnostics (from its state) logged at t_{k+1} are the values it computed at t_k; its
    # actuation output at t_k is already tau_k (see ImpedanceController's timing).
    ctrl = lambda k: logs[k][1][1:n_samples + 1]
    plant_side = lambda k: logs[k][1][:n_samples]
    q = plant_side("q")
    data = {
        "xd": plant_side("xd"),
        "x": ctrl("x_ctrl"),  # FK of q at t_k, as the controller computed it
        "q": q,
        "tau": plant_side("tau"),
        "e": ctrl("e"),
        "edot": ctrl("edot"),
        "efrac": ctrl("efrac"),
        # Applied force (and, for Schoenflies coordinates, the torque about z), W frame.
        "F": plant_side("wrench")[:, [0, 1, 2, 5][:data_width(scenario)]],
    }
    assert all(len(v) == n_samples for v in data.values()), {k: len(v) for k, v in data.items()}
    units = None
    if scenario.robot == "serial":
        from .serial import joint_units

        units = joint_units(robot.plant)
    return Signals(t=t, data=data, scenario=scenario, plant_state=plant_side("state"), joint_units=units)
