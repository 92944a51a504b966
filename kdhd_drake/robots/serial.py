"""Serial robots from an SDFormat or URDF model: kinematics from a Drake MultibodyPlant, and the robot interface.

The same :class:`~kdhd_drake.systems.impedance_controller.ImpedanceController` as for the 3-PUU, with
:class:`PlantKinematics` behind it: t = J q_dot and tau = J^T f + tau_g (eqs. 12–14), J the rows of
the tool point's geometric Jacobian [J_w; J_v] (W frame) that the task space selects
(:mod:`kdhd_drake.core.task_space`): the translation, Schoenflies motion (x, y, z and the yaw about
z_W; Section 3: 4 x 4 block-diagonal stiffness and damping), or the whole pose.

A redundant arm (more joints than task coordinates) gets a null-space term (:class:`NullSpaceConfig`):
tau_n = N (-K_n (q - q_n) - D_n q_dot), with N = I - J^T Jbar^T and the dynamically consistent
inverse Jbar = M^-1 J^T (J M^-1 J^T)^-1 (Khatib; M the plant's mass matrix), or, with
``nullspace.kind: classic``, N = I - J^T (J^+)^T with the pseudo-inverse J^+ = J^T (J J^T)^-1
(franka_ros's choice). Both inverses are damped near a singularity (Nakamura and Hanafusa):
(A + lambda^2 I)^-1 with lambda^2 = lambda_max^2 (1 - (s_min/eps)^2) when the smallest singular
value s_min of J is below eps, and 0 otherwise (:data:`DAMPING_EPS`, :data:`DAMPING_MAX`).
"""


from dataclasses import dataclass
from typing import Optional

import numpy as np
from pydrake.multibody.plant import MultibodyPlantConfig
from pydrake.multibody.tree import JacobianWrtVariable, JointActuatorIndex
from pydrake.systems.framework import DiagramBuilder

from ..core.checks import check_choice, check_positive
from ..core.control import RobotKinematics
from ..core.errors import ConfigError, WorkspaceError
from ..core.fields import documented
from ..core.task_space import TASK_SPACES, TaskSpace
from ..systems.joint_sensors import add_joint_sensors
from .base import Robot, RobotHandles, add_model_plant, reference_error, robot_key, set_joint_damping
from .contact_geometry import register_contact_geometry
from .model_files import model_file

NULLSPACE_KINDS = ("dynamic", "classic", "none")
# The damped inverse near singularities: active below this smallest singular value of J (its
# units are those of J's rows: m/rad for a translation, 1 for a rotation), up to this damping.
DAMPING_EPS = 0.05
DAMPING_MAX = 0.05


def damped_inverse(A, s_min: float) -> np.ndarray:
    """(A + lambda^2 I)^-1, lambda^2 = DAMPING_MAX^2 (1 - (s_min / DAMPING_EPS)^2) below DAMPING_EPS, else A^-1."""
    lam2 = DAMPING_MAX ** 2 * (1.0 - (s_min / DAMPING_EPS) ** 2) if s_min < DAMPING_EPS else 0.0
    return np.linalg.inv(A + lam2 * np.eye(A.shape[0]))


@dataclass
class NullSpaceConfig:
    """The null-space term of a redundant arm, toward a joint posture."""

    kind: str = documented("dynamic", doc=(
        "The null-space term of a redundant arm: `dynamic` (dynamically consistent, the default), `classic` (the pseudo-inverse) or `none`."))
    stiffness: list[float] = documented(factory=lambda: [10.0], unit="N m/rad", doc=(
        "The joint stiffness K_n toward the posture, one value or one per joint."))
    damping: list[float] = documented(factory=lambda: [1.0], unit="N m s/rad", doc="The joint damping D_n, one value or one per joint.")
    posture: list[float] = documented(factory=list, unit="rad", doc=(
        "The null-space posture q_n, one position per joint; empty: the start configuration."))


def _per_joint(values, n, name):
    v = np.asarray(values, dtype=float).ravel()
    v = np.full(n, v[0]) if v.size == 1 else v
    if v.size != n:
        raise ConfigError(name, list(values), f"one value or {n}, one per joint")
    return np.array([check_positive(x, f"{name}[{i}]", allow_zero=True) for i, x in enumerate(v)])


class PlantKinematics(RobotKinematics):
    """Kinematics of a serial robot from a MultibodyPlant, evaluated in a plant context it owns.

    ``frame``: the end-effector frame (its origin is the tool point). ``task``: a TaskSpace (or
    its name). A robot with as many joints as task coordinates is square; one with more is
    redundant and gets the ``nullspace`` term. No floating or ball joints. ``gravity``: include
    tau_g = -(the plant's gravity generalized forces).
    """

    kind = "serial"

    def __init__(self, plant, frame, task="schoenflies", gravity: bool = True, nullspace: Optional[NullSpaceConfig] = None):
        self.task = task if isinstance(task, TaskSpace) else TaskSpace(check_choice(task, robot_key("coordinates"), TASK_SPACES))
        self.plant, self.frame = plant, frame
        self.num_q = plant.num_positions()
        if plant.num_velocities() != self.num_q or self.num_q < self.num_e:
            raise ConfigError(robot_key("model"), plant.num_positions(),
                              f"a robot with at least {self.num_e} joints for {self.task.name} (no floating or ball joints)")
        self.redundant = self.num_q > self.num_e
        ns = nullspace or NullSpaceConfig()
        with _prefixed(robot_key("nullspace")):
            self.nullspace_kind = check_choice(ns.kind, "kind", NULLSPACE_KINDS) if self.redundant else "none"
            self.K_n = _per_joint(ns.stiffness, self.num_q, "stiffness")
            self.D_n = _per_joint(ns.damping, self.num_q, "damping")
            if ns.posture and len(ns.posture) != self.num_q:
                raise ConfigError("posture", ns.posture, f"{self.num_q} joint positions, or nothing (the start)")
        self.q_nullspace = np.asarray(ns.posture, dtype=float) if ns.posture else None
        self.needs_joint_velocity = self.nullspace_kind != "none"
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
        if self.task.name == "translation":
            return p.copy()
        if self.task.name == "schoenflies":
            R = X.rotation().matrix()
            return np.array([p[0], p[1], p[2], np.arctan2(R[1, 0], R[0, 0])])
        return np.concatenate([X.rotation().ToQuaternion().wxyz(), p])

    def spatial_jacobian(self, q) -> np.ndarray:
        """The 6 x n geometric Jacobian [J_w; J_v] of the tool point, W frame."""
        W = self.plant.world_frame()
        return self.plant.CalcJacobianSpatialVelocity(self._at(q), JacobianWrtVariable.kV, self.frame, np.zeros(3), W, W)

    def jacobian(self, q, x):
        return self.task.select(self.spatial_jacobian(q))

    def gravity_effort(self, q, x):
        if not self._gravity:
            return np.zeros(self.num_q)
        return -self.plant.CalcGravityGeneralizedForces(self._at(q))

    def nullspace_projector(self, q, J) -> np.ndarray:
        """N = I - J^T Jbar^T (dynamic) or I - J^T (J^+)^T (classic), both inverses damped near a singularity."""
        s_min = float(np.linalg.svd(J, compute_uv=False)[-1])
        if self.nullspace_kind == "dynamic":
            M_inv = np.linalg.inv(self.plant.CalcMassMatrix(self._at(q)))
            J_bar = M_inv @ J.T @ damped_inverse(J @ M_inv @ J.T, s_min)
        else:
            J_bar = J.T @ damped_inverse(J @ J.T, s_min)
        return np.eye(self.num_q) - J.T @ J_bar.T

    def joint_effort(self, q, x, wrench, J=None, q_dot=None):
        """tau = J^T f + tau_g (eqs. 13, 14), plus the null-space term of a redundant arm."""
        tau = super().joint_effort(q, x, wrench, J)
        if self.nullspace_kind == "none" or q_dot is None:
            return tau
        J = self.jacobian(q, x) if J is None else J
        q = np.asarray(q, dtype=float)
        posture = np.zeros(self.num_q) if self.q_nullspace is None else self.K_n * (q - self.q_nullspace)
        return tau + self.nullspace_projector(q, J) @ (-posture - self.D_n * np.asarray(q_dot, dtype=float))

    def compile_into(self, native) -> None:
        """This arm in a compiled law (:mod:`kdhd_drake.core.compiled`): a Pinocchio model of the
        same plant (:func:`describe_to_pinocchio`), the gravity, the null-space term and its damping."""
        from ..core.compiled import native_module

        nullspace = native_module().Nullspace[self.nullspace_kind]  # (the compiled code, by name)
        native.set_serial(self._gravity, nullspace, np.ascontiguousarray(self.K_n), np.ascontiguousarray(self.D_n), DAMPING_EPS, DAMPING_MAX)
        describe_to_pinocchio(self.plant, self.frame, native)

    def compiled_start(self, native) -> None:
        """The null-space posture, as it is at the first sample (the start configuration by default)."""
        native.set_posture(np.zeros(0) if self.q_nullspace is None else np.ascontiguousarray(self.q_nullspace, dtype=float))

    def inverse(self, x_target, q_guess, tol=1e-12, max_iter=100) -> np.ndarray:
        """Joint positions that put the end effector at ``x_target``: Newton's method on the task
        error from ``q_guess`` with the (pseudo-)inverse of J (a redundant arm: the solution nearest
        q_guess in the least-squares sense)."""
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
            q = q + np.linalg.lstsq(J, e, rcond=None)[0]
        raise WorkspaceError(f"x = {np.round(x_target, 6).tolist()} is not reachable from q_guess = "
                             f"{np.round(np.asarray(q_guess, dtype=float), 4).tolist()} (inverse kinematics did not converge)")


def inertias_about_com(plant, bodies):
    """(body index, mass, centre of mass, rotational inertia about it) of each of ``bodies`` that has
    a mass, from the plant (so whatever was added to it in code is there too), in the body's frame:
    what a Pinocchio model's bodies take (describe_to_pinocchio, closed_chain.describe_closed_chain)."""
    out = []
    for b in bodies:
        M_BBo_B = plant.get_body(b).default_spatial_inertia()
        if not M_BBo_B.get_mass() > 0:
            continue
        com = M_BBo_B.get_com()
        out.append((b, M_BBo_B.get_mass(), np.ascontiguousarray(com),
                    np.ascontiguousarray(M_BBo_B.Shift(com).CalcRotationalInertia().CopyToFullMatrix3())))
    return out


def describe_to_pinocchio(plant, frame, native) -> None:
    """Describe a finalized plant's tree to the compiled law's Pinocchio model, joint by joint in
    the order of q: each revolute or prismatic joint with its axis and its frame F in its parent
    joint's frame (welds folded into the body they hang from), each body's spatial inertia (from
    the plant, so whatever was added to it in code is there too) on its joint, the actuators'
    reflected inertia as Pinocchio's armature, and ``frame`` as the end effector."""
    from pydrake.math import RigidTransform
    from pydrake.multibody.tree import BodyIndex, JointIndex, PrismaticJoint, RevoluteJoint, WeldJoint

    world = plant.world_body().index()
    joint_of, X_JB = {world: 0}, {world: RigidTransform()}  # the Pinocchio joint a body moves with, and the body in its frame
    joints = [plant.get_joint(JointIndex(i)) for i in range(plant.num_joints())]
    armature = {plant.get_joint_actuator(i).joint().index(): plant.get_joint_actuator(i).default_reflected_inertia()
                for i in plant.GetJointActuatorIndices()}
    welds = [j for j in joints if isinstance(j, WeldJoint)]
    moving = sorted((j for j in joints if j.num_velocities() > 0), key=lambda j: j.position_start())
    for k, j in enumerate(moving):
        if not isinstance(j, (RevoluteJoint, PrismaticJoint)) or j.position_start() != k:
            raise ConfigError(robot_key("model"), j.name(), "revolute and prismatic joints only, in the order of q, for the compiled law")

    def X_PF(j):
        return j.frame_on_parent().GetFixedPoseInBodyFrame()

    while welds or moving:
        # A weld whose parent is placed first (its child moves with that joint), else the next joint of q.
        j = next((w for w in welds if w.parent_body().index() in joint_of), None) or (moving[0] if moving else welds[0])
        P, C = j.parent_body().index(), j.child_body().index()
        if P not in joint_of:
            raise ConfigError(robot_key("model"), j.name(), "a tree of bodies rooted at the world, its joints in the order of q")
        X_CM = j.frame_on_child().GetFixedPoseInBodyFrame()
        if isinstance(j, WeldJoint):
            welds.remove(j)
            joint_of[C] = joint_of[P]
            X_JB[C] = X_JB[P] @ X_PF(j) @ j.X_FM() @ X_CM.inverse()
            continue
        moving.pop(0)
        kind, axis = (0, j.revolute_axis()) if isinstance(j, RevoluteJoint) else (1, j.translation_axis())
        joint_of[C] = native.add_joint(joint_of[P], kind, np.ascontiguousarray(axis, dtype=float),
                                       np.ascontiguousarray((X_JB[P] @ X_PF(j)).GetAsMatrix4()), j.name(),
                                       float(armature.get(j.index(), 0.0)))
        X_JB[C] = X_CM.inverse()
    for b, mass, com, I_com in inertias_about_com(plant, [BodyIndex(i) for i in range(1, plant.num_bodies())]):  # (0: the world)
        native.add_body(joint_of[b], mass, com, I_com, np.ascontiguousarray(X_JB[b].GetAsMatrix4()))
    B = frame.body().index()
    native.add_frame(joint_of[B], np.ascontiguousarray((X_JB[B] @ frame.GetFixedPoseInBodyFrame()).GetAsMatrix4()), frame.name())


class _prefixed:
    """Re-raise a ConfigError with its key under ``prefix`` (``stiffness`` -> ``robot.nullspace.stiffness``)."""

    def __init__(self, prefix):
        self.prefix = prefix

    def __enter__(self):
        return self

    def __exit__(self, kind, err, tb):
        if isinstance(err, ConfigError) and not err.parameter.startswith(self.prefix):
            raise ConfigError(f"{self.prefix}.{err.parameter}", err.value, err.expected) from err
        return False


@dataclass
class Serial:
    """A serial robot from an SDFormat or URDF model (``robot: !Serial {model: ..., ...}``)."""

    model: str = documented("scara.sdf", doc=(
        "The model file (SDFormat or URDF), as a path or a file name in the package's models/ folder (shipped: scara.sdf, panda.urdf)."))
    end_effector_frame: str = documented("tool_frame", doc="The frame whose origin is the tool point and whose orientation is the tool's.")
    coordinates: str = documented("schoenflies", doc=(
        "The task space: `translation` (x, y, z), `schoenflies` (x, y, z and the yaw about z_W) or `pose` (orientation and position)."))
    q_guess: list[float] = documented(factory=list, doc=(
        "Joint positions to start the inverse kinematics of the start pose from (rad or m per joint); empty: 0.3 each, or, "
        "where that ends beyond a joint's limit, the middle of each joint's range."))
    nullspace: NullSpaceConfig = documented(factory=NullSpaceConfig, doc="The null-space term of a redundant arm (a section).")
    reflected_inertia: list[float] = documented(factory=list, unit="kg m^2 (kg for a prismatic joint)", doc=(
        "The motors' rotor inertia reflected through their gears onto each actuated joint (Drake's JointActuator rotor "
        "inertia, gear ratio 1; MuJoCo's armature), one value or one per joint; empty: the model's own. The compiled "
        "law's model carries it too (Pinocchio's armature)."))


@dataclass(eq=False)
class SerialHandles(RobotHandles):
    frame: object = None
    kinematics: PlantKinematics = None


def add_serial_plant(builder: DiagramBuilder, serial_config: Serial, plant_config,
                     gravity: bool, prefix: str = "", friction=None, contact=None, task=None) -> SerialHandles:
    """Add a serial robot (plant + SceneGraph, Drake's ``plant_config`` applied) from
    ``serial_config.model``; finalized. Its kinematics evaluate this plant in a context of their own."""
    plant, scene_graph, instance = add_model_plant(builder, plant_config, model_file(serial_config.model, robot_key("model")), gravity,
                                                   prefix)
    actuators = [plant.get_joint_actuator(i) for i in plant.GetJointActuatorIndices()]
    if friction is not None:
        set_joint_damping(plant, [a.joint() for a in actuators], friction)
    if serial_config.reflected_inertia:
        from ..core.hardware import per_joint

        for a, value in zip(actuators, per_joint(serial_config.reflected_inertia, len(actuators), robot_key("reflected_inertia"),
                                                 "kg m^2 per joint")):
            a.set_default_rotor_inertia(float(value))
            a.set_default_gear_ratio(1.0)
    if not plant.HasFrameNamed(serial_config.end_effector_frame, instance):
        from pydrake.multibody.tree import FrameIndex

        names = sorted({plant.get_frame(FrameIndex(i)).name() for i in range(plant.num_frames())
                        if plant.get_frame(FrameIndex(i)).model_instance() == instance})
        raise ConfigError(robot_key("end_effector_frame"), serial_config.end_effector_frame,
                          f"a frame of {serial_config.model}: one of {names}")
    frame = plant.GetFrameByName(serial_config.end_effector_frame, instance)
    geometry = (register_contact_geometry(plant, frame.body(), frame.GetFixedPoseInBodyFrame(), *contact)
                if contact else None)
    plant.Finalize()
    if plant.num_actuators() != plant.num_velocities():
        raise ConfigError(robot_key("model"), serial_config.model, "every joint actuated")
    kin = PlantKinematics(plant, frame, task or serial_config.coordinates, gravity=gravity, nullspace=serial_config.nullspace)
    return SerialHandles(plant, scene_graph, instance, geometry, frame, kin)


def joint_units(plant) -> list[tuple[str, str]]:
    """(position unit, effort unit) of each actuated joint, in actuator order."""
    out = []
    for i in range(plant.num_actuators()):
        joint = plant.get_joint_actuator(JointActuatorIndex(i)).joint()
        out.append(("m", "N") if "prismatic" in joint.type_name().lower() else ("rad", "N m"))
    return out


class SerialRobot(Robot):
    """A serial robot from an SDF or URDF model, in the task space ``robot.coordinates``: x = the
    end-effector frame's pose in W (its origin, and its yaw or its whole orientation);
    tau = J^T f + tau_g (eqs. 13, 14), and a null-space term for a redundant arm.

    The kinematics come from a plant of the model built here on its own (``plant_config`` gives
    its step; kinematics do not depend on it), so the reference can be checked before any diagram.
    ``orientation_error``: how a full pose's orientation error is formed (:mod:`kdhd_drake.core.rotation`).
    """

    config_type = Serial
    stepped_plant_in_analysis = True  # (a tree: stepped as Drake steps it; see Robot)

    @property
    def default_driver(self) -> str:
        """The Panda model speaks the Franka driver's messages; every other arm the iiwa's."""
        from .panda_model import URDF_NAME

        return "panda" if self.serial.model == URDF_NAME else "iiwa"

    def __init__(self, serial: Optional[Serial] = None, gravity: bool = False, plant_config=None,
                 orientation_error: str = "rotation_vector"):
        self.serial = serial or Serial()
        self.gravity = bool(gravity)
        coordinates = check_choice(self.serial.coordinates, robot_key("coordinates"), TASK_SPACES)
        with _prefixed("controller"):
            task = TaskSpace(coordinates, orientation_error)
        self._task = task
        own = add_serial_plant(DiagramBuilder(), self.serial, plant_config or MultibodyPlantConfig(time_step=0.001),
                               self.gravity, task=task)
        self.kinematics = own.kinematics
        self.joint_units = joint_units(own.plant)
        self._joints = [own.plant.get_joint_actuator(JointActuatorIndex(i)).joint()
                        for i in range(own.plant.num_actuators())]
        self.position_limits = (own.plant.GetPositionLowerLimits(), own.plant.GetPositionUpperLimits())
        self._compiled_kinematics = None  # (made at the first health check)

    @classmethod
    def from_config(cls, config, gravity, plant_config, orientation_error):
        return cls(config, gravity, plant_config, orientation_error)

    def add_plant(self, builder, plant_config, prefix="", friction=None, contact=None):
        return add_serial_plant(builder, self.serial, plant_config, self.gravity, prefix, friction, contact,
                                task=self._task)

    def add_sensors(self, builder, handles, prefix=""):
        joints = [handles.plant.get_joint(j.index()) for j in self._joints]
        sensors = add_joint_sensors(builder, prefix + "joint_sensors", handles.plant, joints, handles.plant.get_state_output_port())
        return sensors.GetOutputPort("q_measured"), sensors.GetOutputPort("q_dot_measured")

    def start_joint_positions(self, x_start) -> np.ndarray:
        """The joint positions at ``x_start`` (inverse kinematics from ``q_guess``); a redundant arm
        without a null-space posture of its own takes them as its posture."""
        kin = self.kinematics
        guess = self.serial.q_guess or [0.3] * kin.num_q
        if len(guess) != kin.num_q:
            raise ConfigError(robot_key("q_guess"), self.serial.q_guess, f"{kin.num_q} joint positions")
        x_start = np.asarray(x_start, dtype=float)
        unreachable = None
        try:
            q = kin.inverse(x_start, guess)
        except WorkspaceError as err:
            q, unreachable = None, err
        if not self.serial.q_guess and (q is None or not self._within_limits(q)):
            # No guess given, and the default one lands beyond a joint's limit (or nowhere): from the
            # middle of every joint's range instead (a pose a 6- or 7-joint arm can move from).
            lo, hi = self.position_limits
            middle = np.where(np.isfinite(lo) & np.isfinite(hi), 0.5 * (lo + hi), 0.3)
            try:
                q = kin.inverse(x_start, middle)
            except WorkspaceError as err:
                q, unreachable = None, unreachable or err
        if q is None:
            raise unreachable  # (not reachable from either guess: the workspace's error, as before)
        if not self._within_limits(q):
            raise ConfigError(robot_key("q_guess"), self.serial.q_guess or "empty",
                              f"joint positions near the start pose {np.round(x_start, 4).tolist()} (the inverse kinematics "
                              f"from it ends beyond a joint's limit, q = {np.round(q, 4).tolist()}; robot.coordinates = "
                              f"{self.serial.coordinates!r} is the task space it solves in)")
        if kin.redundant and not self.serial.nullspace.posture:
            kin.q_nullspace = q.copy()
        return q

    def _within_limits(self, q) -> bool:
        lo, hi = self.position_limits
        with np.errstate(invalid="ignore"):
            return bool(np.all((q > lo) & (q < hi)))

    def inertia_at(self, x_start, handles=None, plant_config=None):
        """Lambda = (J M^-1 J^T)^-1 at ``x_start`` (:func:`~kdhd_drake.core.task_inertia.task_space_inertia`),
        in the task coordinates ([w; v] for a pose), from the plant of ``handles`` (a run's own) or
        the kinematics' (the same model)."""
        from ..core.task_inertia import task_space_inertia

        q = self.start_joint_positions(x_start)
        plant = handles.plant if handles is not None else self.kinematics.plant
        ctx = plant.CreateDefaultContext()
        plant.SetPositions(ctx, q)
        return task_space_inertia(self.kinematics.jacobian(q, None), plant.CalcMassMatrix(ctx))

    def set_start(self, handles, plant_context, x_start):
        """At rest, with the end effector at ``x_start`` (inverse kinematics from ``q_guess``)."""
        handles.plant.SetPositions(plant_context, self.start_joint_positions(x_start))
        handles.plant.SetVelocities(plant_context, np.zeros(handles.plant.num_velocities()))

    def wrench_point(self, handles, body="", point_B=(0.0, 0.0, 0.0)):
        if not body:
            return handles.frame.body(), handles.frame.GetFixedPoseInBodyFrame().translation()
        if not handles.plant.HasBodyNamed(body, handles.model_instance):
            from pydrake.multibody.tree import BodyIndex

            names = [handles.plant.get_body(BodyIndex(i)).name() for i in range(handles.plant.num_bodies())
                     if handles.plant.get_body(BodyIndex(i)).model_instance() == handles.model_instance]
            raise ConfigError("wrench.body", body, f"a body of {self.serial.model}: one of {names}")
        return handles.plant.GetBodyByName(body, handles.model_instance), np.asarray(point_B, dtype=float)

    def health_fault(self, plant_context, health) -> Optional[str]:
        """What is wrong at this state, or None (:meth:`health_check` on the plant's positions, J's
        smallest singular value from the compiled model where the compiled laws are built)."""
        fault = self.health_check(self._health_plant.GetPositions(plant_context), health, self._smallest_singular_value)
        return None if fault is None else self.fault_words(fault, health)

    def health_check(self, q, health, smallest_singular_value=None):
        """A :class:`~kdhd_drake.core.health.Fault` at ``q``, or None: a joint at its position limit
        (within ``health.joint_limit_margin_rad``; the first such joint), or J's smallest singular
        value below ``health.min_singular_value`` (a singular configuration; by NumPy's SVD of the
        kinematics' J, or ``smallest_singular_value(q)``). The compiled call's twin:
        ``SerialArm::health`` (native/src/serial.cpp)."""
        from ..core.health import JOINT_LIMIT, SINGULAR, Fault

        lo, hi = self.position_limits
        margin = health.joint_limit_margin_rad
        with np.errstate(invalid="ignore"):
            at_limit = (q <= lo + margin) | (q >= hi - margin)  # (False where a limit is infinite)
        if at_limit.any():
            i = int(np.flatnonzero(at_limit)[0])
            return Fault(JOINT_LIMIT, i, float(q[i]))
        if smallest_singular_value is None:
            kin = self.kinematics
            s_min = float(np.linalg.svd(kin.jacobian(q, kin.forward(q)), compute_uv=False)[-1])
        else:
            s_min = smallest_singular_value(q)
        if s_min < health.min_singular_value:
            return Fault(SINGULAR, -1, s_min)
        return None

    def fault_words(self, fault, health) -> str:
        """What :meth:`health_check`'s ``fault`` says."""
        from ..core.health import JOINT_LIMIT

        if fault.code == JOINT_LIMIT:
            lo, hi = self.position_limits
            i = fault.index
            return (f"joint {i + 1} is at its limit: q = {fault.value:.4f} in [{lo[i]:.4f}, {hi[i]:.4f}] "
                    f"(health.joint_limit_margin_rad = {health.joint_limit_margin_rad:g})")
        return (f"the arm is singular: the smallest singular value of J is {fault.value:.3g} < "
                f"health.min_singular_value = {health.min_singular_value:g}")

    def controller_health(self, health, Ts):
        """The whole check in the controller's sample (:meth:`health_check` on the q it reads; the
        compiled call's limits: the lower limits + margin, the upper - margin, the smallest singular value)."""
        from ..core.health import HealthCheck, samples_between_checks

        lo, hi = self.position_limits
        margin = health.joint_limit_margin_rad
        limits = np.concatenate([lo + margin, hi - margin, [health.min_singular_value]])
        return HealthCheck(samples_between_checks(health.check_period, Ts), limits,
                           lambda q, x: self.health_check(q, health), lambda fault: self.fault_words(fault, health))

    def _smallest_singular_value(self, q) -> float:
        kin = self.kinematics
        if self._compiled_kinematics is None:
            from ..core.compiled import compiled_kinematics, native_available

            self._compiled_kinematics = compiled_kinematics(kin) if native_available() else False
        if self._compiled_kinematics:
            return self._compiled_kinematics.smallest_singular_value(np.ascontiguousarray(q, dtype=float))
        return float(np.linalg.svd(kin.jacobian(q, kin.forward(q)), compute_uv=False)[-1])

    def add_health_observer(self, builder, handles, health, prefix="", controller_checks=False):
        if controller_checks:  # (everything it checks is a function of q: the controller's sample checks it)
            return None
        import functools

        from ..systems.health_observer import HealthObserver

        self._health_plant = handles.plant
        obs = builder.AddNamedSystem(prefix + "observer", HealthObserver(
            handles.plant, functools.partial(self.health_fault, health=health), health.check_period))
        builder.Connect(handles.plant.get_state_output_port(), obs.get_input_port(0))
        return obs

    def check_reference(self, trajectory, times):
        """Inverse kinematics converges at the start and at every 10th sample, continued from the
        previous solution."""
        try:
            q = self.start_joint_positions(trajectory.value(0.0).ravel())
        except WorkspaceError as err:
            raise WorkspaceError(f"reference trajectory at t = 0 s (the start): {err}") from err
        end = trajectory.end_time()
        for t in times[::10]:
            try:
                q = self.kinematics.inverse(trajectory.value(min(t, end)).ravel(), q)
            except WorkspaceError as err:
                raise reference_error(t, err) from err

    def signal_spec(self):
        task = self.kinematics.task
        joints = [(str(i + 1), u[0]) for i, u in enumerate(self.joint_units)]
        efforts = [(str(i + 1), u[1]) for i, u in enumerate(self.joint_units)]
        return {"xd": list(task.pose_components), "x": list(task.pose_components), "q": joints, "tau": efforts,
                "e": task.units("m", "rad"), "edot": task.units("m/s", "rad/s"),
                "efrac": task.units("m/s^alpha", "rad/s^alpha"), "F": task.units("N", "N m")}
