"""Serial robots: kinematics from a Drake MultibodyPlant, and the diagram of a serial scenario.

The same :class:`~kdhd_drake.systems.ImpedanceController` as for the 3-PUU, with
:class:`PlantKinematics` behind it: x_dot = J_s q_dot and tau = J_s^T f + tau_g (eqs. 12–14).
External coordinates: the end-effector frame's origin (x, y, z) in W, and for Schoenflies motion
also its yaw, the rotation about z_W (Section 3: 4 x 4 block-diagonal stiffness and damping).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.multibody.tree import JacobianWrtVariable, JointActuatorIndex
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Demultiplexer

from .control import RobotKinematics
from .errors import ConfigError, WorkspaceError
from .model import MODEL_DIR

COORDINATES = {"translation": ("x", "y", "z"), "schoenflies": ("x", "y", "z", "yaw")}
GRAVITY_W = np.array([0.0, 0.0, -9.81])


def wrap_angle(a):
    """Angle(s) wrapped to [-pi, pi)."""
    return (np.asarray(a) + math.pi) % (2 * math.pi) - math.pi


class PlantKinematics(RobotKinematics):
    """Kinematics of a serial robot from a MultibodyPlant, evaluated in a plant context it owns.

    ``frame``: the end-effector frame. ``coordinates``: "translation" or "schoenflies". The
    robot must have as many joint coordinates as external ones (non-redundant) and no quaternion
    joints. ``gravity``: include tau_g = -(the plant's gravity generalized forces).
    """

    kind = "serial"

    def __init__(self, plant, frame, coordinates: str = "schoenflies", gravity: bool = True):
        if coordinates not in COORDINATES:
            raise ConfigError("serial.coordinates", coordinates, f"one of {tuple(COORDINATES)}")
        self.plant, self.frame = plant, frame
        self.coordinates = coordinates
        self.num_x = len(COORDINATES[coordinates])
        self.num_q = plant.num_positions()
        if plant.num_velocities() != self.num_q or self.num_q != self.num_x:
            raise ConfigError("serial.model", plant.num_positions(),
                              f"a non-redundant robot with {self.num_x} joints (no floating or ball joints)")
        self._context = plant.CreateDefaultContext()
        self._gravity = gravity
        self._q = None

    def _at(self, q):
        q = np.asarray(q, dtype=float)
        if self._q is None or not np.array_equal(q, self._q):
            self.plant.SetPositions(self._context, q)
            self._q = q.copy()
        return self._context

    def forward(self, q):
        X = self.frame.CalcPoseInWorld(self._at(q))
        p = X.translation()
        if self.num_x == 3:
            return p.copy()
        R = X.rotation().matrix()
        return np.array([p[0], p[1], p[2], math.atan2(R[1, 0], R[0, 0])])

    def jacobian(self, q, x):
        ctx = self._at(q)
        W = self.plant.world_frame()
        Jv = self.plant.CalcJacobianTranslationalVelocity(ctx, JacobianWrtVariable.kV, self.frame,
                                                          np.zeros(3), W, W)
        if self.num_x == 3:
            return Jv
        Jw = self.plant.CalcJacobianAngularVelocity(ctx, JacobianWrtVariable.kV, self.frame, W, W)
        return np.vstack([Jv, Jw[2:3]])  # yaw rate = omega_z for a rotation about z

    def gravity_effort(self, q, x):
        if not self._gravity:
            return np.zeros(self.num_q)
        return -self.plant.CalcGravityGeneralizedForces(self._at(q))

    def error(self, x_d, x):
        e = x_d - x
        if self.num_x == 4:
            e[3] = wrap_angle(e[3])
        return e

    def inverse(self, x_target, q_guess, tol=1e-12, max_iter=100) -> np.ndarray:
        """Joint positions that put the end effector at ``x_target`` (Newton from ``q_guess``)."""
        q = np.asarray(q_guess, dtype=float).copy()
        x_target = np.asarray(x_target, dtype=float)
        for _ in range(max_iter):
            x = self.forward(q)
            e = self.error(x_target, x)
            if np.max(np.abs(e)) < tol:
                return q
            J = self.jacobian(q, x)
            if np.linalg.cond(J) > 1e8:
                break
            q = q + np.linalg.solve(J, e)
        raise WorkspaceError(f"x = {np.round(x_target, 6).tolist()} is not reachable from q_guess = "
                             f"{np.round(np.asarray(q_guess, dtype=float), 4).tolist()} (inverse kinematics did not converge)")


def model_path(name: str) -> Path:
    p = Path(name)
    if not p.is_absolute() and not p.exists():
        p = MODEL_DIR / name
    if not p.exists():
        raise ConfigError("serial.model", name, "an SDF file, absolute or in the package's models/ folder")
    return p


@dataclass
class SerialHandles:
    plant: object
    scene_graph: object
    model_instance: object
    frame: object
    kinematics: PlantKinematics
    coordinates: str
    gravity_W: np.ndarray = field(default_factory=lambda: np.zeros(3))

    @property
    def actuation_input_port(self):
        return self.plant.get_actuation_input_port(self.model_instance)


def add_serial_robot(builder: DiagramBuilder, serial_config, plant_config, prefix: str = "") -> SerialHandles:
    """Add a serial robot (plant + SceneGraph) from ``serial_config.model``; finalized."""
    plant, scene_graph = AddMultibodyPlant(MultibodyPlantConfig(time_step=plant_config.time_step), builder)
    if prefix:
        plant.set_name(prefix + "plant")
        scene_graph.set_name(prefix + "scene_graph")
    (instance,) = Parser(plant).AddModels(str(model_path(serial_config.model)))
    g = GRAVITY_W if plant_config.gravity else np.zeros(3)
    plant.mutable_gravity_field().set_gravity_vector(g)
    plant.Finalize()
    try:
        frame = plant.GetFrameByName(serial_config.end_effector_frame, instance)
    except RuntimeError:
        raise ConfigError("serial.end_effector_frame", serial_config.end_effector_frame,
                          "a frame of the model") from None
    if plant.num_actuators() != plant.num_velocities():
        raise ConfigError("serial.model", serial_config.model, "every joint actuated")
    kin = PlantKinematics(plant, frame, serial_config.coordinates, gravity=plant_config.gravity)
    return SerialHandles(plant, scene_graph, instance, frame, kin, serial_config.coordinates, g)


def add_joint_sensors(builder, robot: SerialHandles, prefix=""):
    """Output ports (q, q_dot) of a serial plant: its state split by Drake's Demultiplexer."""
    n = robot.plant.num_positions()
    demux = builder.AddNamedSystem(prefix + "joint_sensors", Demultiplexer([n, n]))
    builder.Connect(robot.plant.get_state_output_port(robot.model_instance), demux.get_input_port())
    return demux.get_output_port(0), demux.get_output_port(1)


def joint_units(plant) -> list[tuple[str, str]]:
    """(position unit, effort unit) of each actuated joint, in actuator order."""
    out = []
    for i in range(plant.num_actuators()):
        joint = plant.get_joint_actuator(JointActuatorIndex(i)).joint()
        out.append(("m", "N") if "Prismatic" in joint.type_name() or "prismatic" in joint.type_name() else ("rad", "N m"))
    return out


def serial_signal_spec(scenario, units: list) -> dict:
    """Names and units of a serial run's logged signals (see simulation.SIGNALS)."""
    comps = COORDINATES[scenario.serial.coordinates]
    unit = lambda c, lin, rot: rot if c == "yaw" else lin
    ext = lambda lin, rot: [(c, unit(c, lin, rot)) for c in comps]
    joints = [(str(i + 1), u[0]) for i, u in enumerate(units)]
    efforts = [(str(i + 1), u[1]) for i, u in enumerate(units)]
    return {"xd": ext("m", "rad"), "x": ext("m", "rad"), "q": joints, "tau": efforts,
            "e": ext("m", "rad"), "edot": ext("m/s", "rad/s"), "efrac": ext("m/s^alpha", "rad/s^alpha"),
            "F": ext("N", "N m")}


def validate_serial(scenario, kin: PlantKinematics) -> None:
    """The reference has the robot's number of coordinates and is reachable: inverse kinematics
    converges at every 10th controller sample, continued from the start's solution."""
    from .trajectories import reference_trajectory

    traj = reference_trajectory(scenario.trajectory, kin.num_x)
    try:
        q = start_joint_positions(scenario, kin)
    except WorkspaceError as err:
        raise WorkspaceError(f"reference trajectory at t = 0 s (the start): {err}") from None
    Ts = scenario.controller.Ts
    for t in np.arange(0.0, scenario.end_time + Ts / 2, 10 * Ts):
        try:
            q = kin.inverse(traj.value(min(t, traj.end_time())).ravel(), q)
        except WorkspaceError as err:
            raise WorkspaceError(f"reference trajectory at t = {t:.4g} s: {err}") from None


def start_joint_positions(scenario, kin: PlantKinematics) -> np.ndarray:
    guess = scenario.serial.q_guess or [0.3] * kin.num_q
    if len(guess) != kin.num_q:
        raise ConfigError("serial.q_guess", scenario.serial.q_guess, f"{kin.num_q} joint positions")
    return kin.inverse(np.asarray(scenario.trajectory.start_W, dtype=float), guess)


def set_serial_start(robot: SerialHandles, plant_context, scenario) -> None:
    """At rest, with the end effector at the trajectory's start (inverse kinematics)."""
    robot.plant.SetPositions(plant_context, start_joint_positions(scenario, robot.kinematics))
    robot.plant.SetVelocities(plant_context, np.zeros(robot.plant.num_velocities()))
