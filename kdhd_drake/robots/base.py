"""The robot interface the scenario layer builds diagrams with, and what every robot shares."""


from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Optional

import numpy as np

from ..core.control import RobotKinematics
from ..core.errors import WorkspaceError

GRAVITY_W = np.array([0.0, 0.0, -9.81])  # m/s^2, W frame


ROBOT_KEY = "robot"  # the scenario's section of the robot's variant


def robot_key(name: str) -> str:
    """A robot variant's field as the scenario key a user wrote (``robot.model``): the one prefix
    of every error about a robot's own configuration."""
    return f"{ROBOT_KEY}.{name}"


@dataclass(eq=False)
class RobotHandles:
    """A robot added to a builder: its plant, SceneGraph and model instance, and robot-specific parts."""

    plant: object
    scene_graph: object
    model_instance: object
    contact_geometry: object = None  # a ContactGeometry when a tool is registered

    @property
    def actuation_input_port(self):
        return self.plant.get_actuation_input_port(self.model_instance)


def add_model_plant(builder, plant_config, model_path, gravity: bool, prefix: str = "", model_text: str | None = None):
    """A MultibodyPlant (Drake's ``plant_config`` applied by AddMultibodyPlant) and its SceneGraph
    in ``builder``, named with ``prefix``, with the model file ``model_path`` parsed (or, with
    ``model_path`` None, the SDFormat text ``model_text``) and g = 9.81 m/s^2 along -z_W if
    ``gravity`` (else none); not finalized. Returns (plant, scene_graph, instance)."""
    from pydrake.multibody.parsing import Parser
    from pydrake.multibody.plant import AddMultibodyPlant

    plant, scene_graph = AddMultibodyPlant(plant_config, builder)
    if prefix:
        plant.set_name(prefix + "plant")
        scene_graph.set_name(prefix + "scene_graph")
    (instance,) = (Parser(plant).AddModels(str(model_path)) if model_path is not None
                   else Parser(plant).AddModelsFromString(model_text, "sdf"))
    plant.mutable_gravity_field().set_gravity_vector(GRAVITY_W if gravity else np.zeros(3))
    return plant, scene_graph, instance


def reference_error(t: float, err) -> WorkspaceError:
    """What a robot's ``check_reference`` raises: where the reference leaves the workspace, and why."""
    return WorkspaceError(f"reference trajectory at t = {t:.4g} s: {err}")


def set_joint_damping(plant, actuated_joints, friction) -> None:
    """Drake's joint damping from a FrictionConfig, before Finalize: ``actuated_viscous`` (one
    value or one per actuated joint) on ``actuated_joints``, ``passive_viscous`` on every other
    joint with degrees of freedom."""
    if friction is None:
        return
    viscous = np.asarray(friction.actuated_viscous or [0.0], dtype=float)
    viscous = np.broadcast_to(viscous, (len(actuated_joints),)) if viscous.size == 1 else viscous
    actuated = {int(j.index()) for j in actuated_joints}
    for j, c in zip(actuated_joints, viscous):
        if c > 0:
            j.set_default_damping(float(c))
    if friction.passive_viscous > 0:
        from pydrake.multibody.tree import JointIndex

        for i in range(plant.num_joints()):
            j = plant.get_joint(JointIndex(i))
            if int(j.index()) not in actuated and j.num_velocities() > 0:
                if j.num_velocities() == 1:
                    j.set_default_damping(float(friction.passive_viscous))
                else:
                    j.set_default_damping([float(friction.passive_viscous)] * j.num_velocities())


class Robot(ABC):
    """One robot the scenario layer can simulate: everything its diagram needs to know.

    ``kinematics`` is what the controller uses (:class:`~kdhd_drake.core.control.RobotKinematics`).
    """

    kinematics: RobotKinematics
    config_type: type  # the scenario's robot variant (a dataclass, tagged in YAML by its name) this robot is made from

    @classmethod
    @abstractmethod
    def from_config(cls, config, gravity: bool, plant_config, orientation_error: str) -> "Robot":
        """The robot of a scenario's ``robot`` variant (an instance of ``config_type``), with gravity
        (compensated by the controller) or not, the plant's MultibodyPlantConfig and the task's
        orientation error; a bad field is a ConfigError named by :func:`robot_key`."""

    @property
    def num_x(self) -> int:
        """Size of the pose (the reference x_d)."""
        return self.kinematics.num_x

    @property
    def num_e(self) -> int:
        """Size of the error, twist, wrench and gains."""
        return self.kinematics.num_e

    @abstractmethod
    def add_plant(self, builder, plant_config, prefix: str = "", friction=None, contact=None) -> RobotHandles:
        """Add the finalized plant (Drake's ``MultibodyPlantConfig`` applied) and a SceneGraph;
        ``friction`` (a FrictionConfig) sets the joints' viscous damping; ``contact`` = (ToolConfig,
        [EnvironmentObject]) registers the tool on the end effector and the objects on the world."""

    @abstractmethod
    def add_sensors(self, builder, handles: RobotHandles, prefix: str = ""):
        """Add what the controller sees; return the (q_measured, q_dot_measured) output ports."""

    @abstractmethod
    def set_start(self, handles: RobotHandles, plant_context, x_start) -> None:
        """Set a consistent state at rest with the external coordinates at ``x_start`` (W frame)."""

    @abstractmethod
    def wrench_point(self, handles: RobotHandles, body: str = "", point_B=(0.0, 0.0, 0.0)):
        """(body, p_BoBq_B): where an external wrench acts: on the end effector, or (``body``, a
        body's name where the robot allows it) at ``point_B`` in that body's frame."""

    def add_health_observer(self, builder, handles: RobotHandles, health, prefix: str = "", controller_checks: bool = False):
        """Add a system that stops an unhealthy run (``health``: a HealthConfig); None if none. With
        ``controller_checks`` the controller's sample makes the checks of :meth:`controller_health`
        (a scenario's own diagram), and the observer only those it cannot (the plant's own state)."""
        return None

    def controller_health(self, health, Ts: float):
        """The checks a controller can make in its sample on what it computes (q, the pose, J), as a
        :class:`~kdhd_drake.core.health.HealthCheck` (every ``health.check_period`` in samples of
        ``Ts``), or None: none."""
        return None

    @abstractmethod
    def check_reference(self, trajectory, times) -> None:
        """Raise WorkspaceError (saying at which time) if the reference leaves the workspace."""

    @abstractmethod
    def signal_spec(self) -> dict:
        """{signal: [(component, unit), ...]} of the logged signals."""

    def validation_signals(self, plant_states: np.ndarray) -> dict:
        """Ground-truth signals computed from the logged plant states after a run (none by default)."""
        return {}

    # The linear analysis models a discrete plant's steps as Drake takes them on a tree (semi-implicit
    # Euler, :func:`~kdhd_drake.core.linear_analysis.held_force_gains`) where that fits the measured
    # loop, and as a continuous plant under a zero-order hold otherwise. Measured on the 3-PUU (its
    # loops closed by SAP constraints): the continuous model fits its rendered impedance better (1.8
    # against 3.3 degrees at 8 Hz); on the Panda (a tree) the stepped model predicts the shipped KD
    # stable, as its simulation is, where the continuous one predicts a 52 Hz mode with |z| = 1.09.
    stepped_plant_in_analysis = False
    # The bus driver a scenario of this robot speaks unless it says (scenario.drivers.DRIVERS' name).
    default_driver = "iiwa"

    def inertia_at(self, x_start, handles: Optional[RobotHandles] = None, plant_config=None) -> Optional[np.ndarray]:
        """The robot's inertia in the external coordinates at rest at ``x_start``, for the linear
        analysis of the sampled loop, from the plant of ``handles`` (a run's own), or from a plant
        built for it with ``plant_config``; None where the robot does not give it."""
        return None

    def run_metrics(self, signals) -> dict:
        """Robot-specific entries of a run's metrics (none by default)."""
        return {}

    def generalized_force(self, force_W, torque_W) -> np.ndarray:
        """The external wrench in the task coordinates (:meth:`TaskSpace.generalized_force`)."""
        return self.kinematics.task.generalized_force(force_W, torque_W)
