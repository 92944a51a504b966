"""Any closed-chain (parallel) robot from a tree model and its loop closures (``robot: !ClosedChain``).

URDF cannot write a loop; Drake can: the model file is a tree (SDFormat or URDF), and the scenario
declares where it closes, as SAP constraints of the simulated plant (``!Ball``: two points made one,
a spherical joint; ``!Distance``: two points at a fixed distance, a massless rod with ball joints
at both ends). The actuated joints are the model's actuated joints (a joint with a non-zero effort
limit); the others are passive.

The kinematics are numeric and general, on the constraint manifold. With q the tree's positions
(actuated q_a, passive q_p), v its velocities, the closures c(q) = 0 and their velocity Jacobian
C = [C_a C_p] (C v = 0):

* the forward kinematics solve c(q_a, q_p) = 0 for q_p by Newton's method from the last solution
  (a least-squares step, dv_p = -C_p^+ c, so that a closure redundant in a plane is no trouble;
  each step kept within the joints' limits, which choose the branch);
* the manifold's velocities per actuated velocity: v = S q_dot_a, S = [I; -C_p^+ C_a];
* the task Jacobian t = J_E S q_dot_a (J_E the end-effector point's, W frame), and J_p = (J_E S)^-1,
  q_dot_a = J_p t (eq. 7's J_p of a parallel robot);
* gravity through the chain by virtual work: tau_g = -S^T g(q) (g(q) the tree's generalized
  gravity forces), the actuator efforts that hold it still;
* the task-space inertia Lambda = J_p^T (S^T M(q) S) J_p;
* the inverse kinematics solve [c(q); p_E(q) - x] = 0 for every position from the model's zero
  configuration (assembled: as the model file writes it, or closed by Newton's method on every
  position from it where the file writes it open) or the last solution.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Optional, Union

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JacobianWrtVariable

from ..core.control import RobotKinematics
from ..core.errors import ConfigError, WorkspaceError
from ..core.fields import documented, with_resolved_types
from ..core.rotation import rotation_angle
from ..core.task_space import TaskSpace
from ..systems.closure_observer import ClosureObserver
from ..systems.joint_sensors import add_joint_sensors
from .base import GRAVITY_W, Robot, RobotHandles, add_model_plant, reference_error, robot_key, set_joint_damping
from .contact_geometry import register_contact_geometry
from .model_files import model_file
from .serial import inertias_about_com

COORDINATES = {"translation": 3, "planar": 2, "pose": 6}  # robot.coordinates: the point's x, y, z; its x, y (a planar robot); the frame's whole pose


@with_resolved_types
@dataclass
class ClosurePoints:
    """The two points a closure joins: ``p_A`` on ``body_A`` and ``p_B`` on ``body_B``."""

    body_A: str = documented("", doc="The first body's name in the model.")
    p_A: list[float] = documented(factory=lambda: [0.0, 0.0, 0.0], unit="m", doc="The point on body_A, in body_A's frame.")
    body_B: str = documented("", doc="The second body's name in the model.")
    p_B: list[float] = documented(factory=lambda: [0.0, 0.0, 0.0], unit="m", doc="The point on body_B, in body_B's frame.")


@with_resolved_types
@dataclass
class Ball(ClosurePoints):
    """A closure making two points one (a spherical joint)."""


@with_resolved_types
@dataclass
class Distance(ClosurePoints):
    """A closure holding two points at ``length`` (a massless rod with ball joints at both ends)."""

    length: float = documented(0.0, unit="m", doc="The rod's length, > 0.")


ClosureVariant = Union[Ball, Distance]


@with_resolved_types
@dataclass
class ClosedChain:
    """A parallel robot from a tree model and its loop closures (``robot: !ClosedChain {...}``)."""

    model: str = documented("delta.sdf", doc=(
        "The tree's model file (SDFormat or URDF), as a path or a file name in the package's models/ folder (shipped: delta.sdf, "
        "five_bar.sdf). The kinematics start from its zero configuration: written assembled (the closures hold), or near enough "
        "for Newton's method to close them from it."))
    closures: list[ClosureVariant] = documented(factory=list, doc=(
        "Where the tree closes: a list of `!Ball {body_A, p_A, body_B, p_B}` and `!Distance {body_A, p_A, body_B, p_B, length}`."))
    end_effector_frame: str = documented("tool", doc="The frame whose origin is the controlled point.")
    coordinates: str = documented("translation", doc=(
        "The task space: `translation` (the point's x, y, z in W), `planar` (its x, y: a robot moving in the x-y plane) or "
        "`pose` (the frame's orientation and position: six actuated joints)."))
    keeps_orientation: bool = documented(True, doc=(
        "The end effector's body keeps its orientation (a Delta's platform): its rotation from the start is checked "
        "(health.max_rotation_rad) and logged; false (a five-bar's tip): not checked."))


def _closure_points(plant, instance, closures):
    """Each closure as (kind, body_A, p_A, body_B, p_B, length), its bodies found, checked."""
    out = []
    for i, c in enumerate(closures):
        key = robot_key(f"closures[{i}]")
        bodies = []
        for name in (c.body_A, c.body_B):
            if not plant.HasBodyNamed(name, instance):
                raise ConfigError(key, name, "a body of the model: one of " + ", ".join(
                    plant.get_body(b).name() for b in plant.GetBodyIndices(instance)))
            bodies.append(plant.GetBodyByName(name, instance))
        for name, p in (("p_A", c.p_A), ("p_B", c.p_B)):
            if len(p) != 3:
                raise ConfigError(f"{key}.{name}", p, "a point [x, y, z] in the body's frame [m]")
        length = float(c.length) if isinstance(c, Distance) else 0.0
        if isinstance(c, Distance) and not length > 0:
            raise ConfigError(f"{key}.length", c.length, "a rod's length > 0 [m]")
        out.append(("distance" if isinstance(c, Distance) else "ball", bodies[0], np.asarray(c.p_A, dtype=float),
                    bodies[1], np.asarray(c.p_B, dtype=float), length))
    return out


class ClosedChainKinematics(RobotKinematics):
    """The controller's kinematics of a closed chain (see the module's docstring), on a tree plant
    of its own (``plant``: finalized, no constraints): J_p, tau_g and Lambda on the manifold."""

    kind = "parallel"

    def __init__(self, plant, instance, closures, actuated, frame, task: TaskSpace, tol: float = 1e-12, max_iter: int = 50):
        self.plant, self.instance, self.closures, self.frame, self.task = plant, instance, closures, frame, task
        self.actuated = actuated
        self.num_q = len(actuated)
        self.ctx = plant.CreateDefaultContext()
        self.q_a_index = np.array([j.position_start() for j in actuated])
        self.v_a_index = np.array([j.velocity_start() for j in actuated])
        nv = plant.num_velocities()
        self.v_p_index = np.array([i for i in range(nv) if i not in set(self.v_a_index)], dtype=int)
        self.quaternions = [j.position_start() for j in (plant.get_joint(i) for i in plant.GetJointIndices())
                            if j.type_name() == "quaternion_floating"]
        self.lower, self.upper = plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
        self.zero = plant.GetPositions(self.ctx).copy()  # (the model's zero configuration: assembled, or closed by the robot)
        self.tol, self.max_iter = tol, max_iter
        self._q_last = self.zero.copy()
        self._at = self._S = None  # the actuated q of the last solution (_q_last), and S there (computed once)

    # -- the closure and its Jacobian at the context's positions
    def closure(self) -> tuple[np.ndarray, np.ndarray]:
        """(c, C): the closures' residuals [m] and their velocity Jacobian (rows x nv)."""
        plant, ctx, W = self.plant, self.ctx, self.plant.world_frame()
        c, C = [], []
        for kind, A, p_A, B, p_B, length in self.closures:
            P = plant.CalcPointsPositions(ctx, A.body_frame(), p_A, W).ravel()
            Q = plant.CalcPointsPositions(ctx, B.body_frame(), p_B, W).ravel()
            J = (plant.CalcJacobianTranslationalVelocity(ctx, JacobianWrtVariable.kV, A.body_frame(), p_A, W, W)
                 - plant.CalcJacobianTranslationalVelocity(ctx, JacobianWrtVariable.kV, B.body_frame(), p_B, W, W))
            d = P - Q
            if kind == "ball":
                c.extend(d)
                C.extend(J)
            else:
                r = float(np.linalg.norm(d))
                c.append(r - length)
                C.append(d @ J / r)
        return np.asarray(c), np.asarray(C)

    def closure_error(self) -> float:
        """The largest closure residual at the context's positions [m]."""
        return float(np.max(np.abs(self.closure()[0]))) if self.closures else 0.0

    def _within_limits(self, q, held=None) -> np.ndarray:
        """q clipped to the joints' limits, but for the ``held`` positions (the measured ones: kept as measured)."""
        out = np.clip(q, self.lower, self.upper)
        if held is not None:
            out[held] = q[held]
        return out

    def _step_positions(self, q, dv, held=None) -> np.ndarray:
        """q moved by the velocity step dv (MapVelocityToQDot: a free body's quaternion too, then
        normalized), within the joints' limits."""
        self.plant.SetPositions(self.ctx, q)
        q = self._within_limits(q + self.plant.MapVelocityToQDot(self.ctx, dv), held)
        for s in self.quaternions:
            q[s:s + 4] /= np.linalg.norm(q[s:s + 4])
        return q

    def _solve(self, q, residual, held=None) -> np.ndarray:
        """Newton's method on residual(ctx) -> (r, R) (R: d r / d v) from q, a least-squares step;
        the context left at the solution, every position within its joint's limits but the ``held``
        ones (a projected Newton: the limits choose the branch, a Stewart leg's positive length), and
        one more step once the residual is below ``tol`` (the solution then to round-off, the same
        whichever path led there: the compiled law's twin agrees to it). A WorkspaceError where it
        does not converge."""
        q = self._within_limits(q, held)
        polished = False
        for _ in range(self.max_iter):
            self.plant.SetPositions(self.ctx, q)
            r, R = residual()
            if polished:
                return q
            polished = np.max(np.abs(r)) < self.tol  # (then one more step: to round-off, whatever the path that came here)
            dv = -np.linalg.lstsq(R, r, rcond=1e-10)[0]
            q = self._step_positions(q, dv, held)
        self.plant.SetPositions(self.ctx, q)
        r, _ = residual()
        if np.max(np.abs(r)) < 1e3 * self.tol:
            return q
        raise WorkspaceError(f"the closure does not close (residual {np.max(np.abs(r)):.3g} m after {self.max_iter} Newton steps)")

    def positions(self, q_a) -> np.ndarray:
        """The tree's positions on the manifold at the actuated positions q_a (Newton from the last solution)."""
        q_a = np.asarray(q_a, dtype=float)
        if self._at is not None and np.array_equal(q_a, self._at):
            return self._q_last
        q = self._q_last.copy()
        q[self.q_a_index] = q_a
        va = self.v_a_index

        def residual():
            c, C = self.closure()
            C = C.copy()
            C[:, va] = 0.0  # (the actuated positions held)
            return c, C

        self._S = None
        self._q_last = self._solve(q, residual, held=self.q_a_index)
        self._at = q_a.copy()
        return self._q_last

    def _ensure(self, q_a) -> np.ndarray:
        """The context at the solution for q_a; S there (:meth:`manifold_velocities`, once a solution)."""
        self.plant.SetPositions(self.ctx, self.positions(q_a))
        if self._S is None:
            self._S = self.manifold_velocities()
        return self._S

    def point(self) -> np.ndarray:
        """The end-effector point at the context's positions, W frame (3)."""
        return self.plant.CalcPointsPositions(self.ctx, self.frame, np.zeros(3), self.plant.world_frame()).ravel()

    def pose(self) -> np.ndarray:
        """x at the context's positions: the point's task coordinates, or for a pose [quaternion (w, x, y, z); p_W]."""
        if not self.task.full_pose:
            return self.point()[:self.num_x]
        X = self.frame.CalcPoseInWorld(self.ctx)
        return np.concatenate([X.rotation().ToQuaternion().wxyz(), X.translation()])

    def pose_error(self, x) -> np.ndarray:
        """x(q) - x as a displacement: the point's, or for a pose [the rotation vector of R R_x^T; p - p_x]."""
        if not self.task.full_pose:
            return self.point()[:self.num_x] - x
        from pydrake.common.eigen_geometry import AngleAxis, Quaternion
        from pydrake.math import RotationMatrix

        X = self.frame.CalcPoseInWorld(self.ctx)
        R = X.rotation() @ RotationMatrix(Quaternion(x[:4] / np.linalg.norm(x[:4]))).inverse()
        aa = AngleAxis(R.matrix())
        return np.concatenate([aa.angle() * aa.axis(), X.translation() - x[4:]])

    def forward(self, q):
        self._ensure(q)
        return self.pose()

    def manifold_velocities(self) -> np.ndarray:
        """S (nv x n_a): the tree's velocities per actuated velocity, at the context's positions."""
        _, C = self.closure()
        S = np.zeros((self.plant.num_velocities(), self.num_q))
        S[self.v_a_index, np.arange(self.num_q)] = 1.0
        if len(C):
            S[self.v_p_index] = -np.linalg.lstsq(C[:, self.v_p_index], C[:, self.v_a_index], rcond=1e-10)[0]
        return S

    def point_jacobian(self) -> np.ndarray:
        """J_E (num_e x nv), W frame: the end-effector point's translational velocity Jacobian, the
        task's rows; for a pose, the frame's spatial velocity Jacobian [w; v]."""
        W = self.plant.world_frame()
        if self.task.full_pose:
            return self.plant.CalcJacobianSpatialVelocity(self.ctx, JacobianWrtVariable.kV, self.frame, np.zeros(3), W, W)
        J = self.plant.CalcJacobianTranslationalVelocity(self.ctx, JacobianWrtVariable.kV, self.frame, np.zeros(3), W, W)
        return J[:self.num_e]

    def task_jacobian(self, q) -> np.ndarray:
        """J_E S (num_e x n_a): t = (J_E S) q_dot_a."""
        S = self._ensure(q)
        return self.point_jacobian() @ S

    def condition(self, q=None) -> float:
        """The condition number of J_E S (that of J_p), the singularity check's: at the solution for
        the actuated ``q`` (S as the law used it), or at the context's positions."""
        S = self._ensure(q) if q is not None else self.manifold_velocities()
        return float(np.linalg.cond(self.point_jacobian() @ S))

    def jacobian(self, q, x):
        return np.linalg.inv(self.task_jacobian(q))  # J_p (eq. 7), q_dot_a = J_p t

    def gravity_effort(self, q, x):
        S = self._ensure(q)
        return -S.T @ self.plant.CalcGravityGeneralizedForces(self.ctx)  # virtual work through the chain

    def task_inertia(self, q) -> np.ndarray:
        """Lambda = J_p^T (S^T M S) J_p [kg]: the robot's inertia at the end-effector point, in the task coordinates."""
        S = self._ensure(q)
        J_p = np.linalg.inv(self.point_jacobian() @ S)
        return J_p.T @ (S.T @ self.plant.CalcMassMatrix(self.ctx) @ S) @ J_p

    def compile_into(self, native) -> None:
        """This chain in a compiled law (:mod:`kdhd_drake.core.compiled`): its tree described to a
        Pinocchio model (:func:`describe_closed_chain`), its closures, its end effector, its
        actuated joints, the assembled zero configuration, the Newton's tolerances."""
        native.set_closed_chain(bool(np.any(self.plant.gravity_field().gravity_vector())), self.tol, self.max_iter)
        describe_closed_chain(self, native)

    def inverse(self, x, q_guess=None) -> np.ndarray:
        """The tree's positions with the end-effector point at ``x`` (the task's coordinates, W
        frame), from ``q_guess`` (all positions; default the model's zero configuration)."""
        x = np.asarray(x, dtype=float)
        q = self.zero.copy() if q_guess is None else np.asarray(q_guess, dtype=float).copy()

        def residual():
            c, C = self.closure()
            return np.concatenate([c, self.pose_error(x)]), np.vstack([C.reshape(-1, self.plant.num_velocities()), self.point_jacobian()])

        return self._solve(q, residual).copy()


def describe_closed_chain(kin: ClosedChainKinematics, native) -> None:
    """Describe the tree of ``kin``'s plant to the compiled law's Pinocchio model, joint by joint
    from the world outward: a revolute or prismatic joint with its axis and its frame F in its
    parent joint's frame; a universal joint as two revolute ones (R_FM = R_x(q0) R_y(q1)); a free
    body's joint as Pinocchio's free flyer (positions [p; x, y, z, w] for Drake's [w, x, y, z; p]);
    welds folded into the body they hang from. Then each body's spatial inertia on its joint, the
    closures' points, the end effector, the actuated joints and the zero configuration, in
    Pinocchio's positions."""
    from pydrake.math import RigidTransform
    from pydrake.multibody.tree import PrismaticJoint, QuaternionFloatingJoint, RevoluteJoint, UniversalJoint, WeldJoint

    plant = kin.plant
    world = plant.world_body().index()
    joint_of, X_JB = {world: 0}, {world: RigidTransform()}  # the Pinocchio joint a body moves with, and the body in its frame
    pin_q = {}  # Drake's position index -> Pinocchio's (a free body's: its seven)
    todo = [plant.get_joint(i) for i in plant.GetJointIndices()]

    def m4(X):
        return np.ascontiguousarray(X.GetAsMatrix4())

    while todo:
        j = next((j for j in todo if j.parent_body().index() in joint_of), None)
        if j is None:
            raise ConfigError(robot_key("model"), todo[0].name(), "a tree of bodies rooted at the world")
        todo.remove(j)
        P, C = j.parent_body().index(), j.child_body().index()
        X_PF, X_CM = j.frame_on_parent().GetFixedPoseInBodyFrame(), j.frame_on_child().GetFixedPoseInBodyFrame()
        X_F = X_JB[P] @ X_PF
        s0 = j.position_start()
        lo, hi = (float(v) for v in (j.position_lower_limits()[0], j.position_upper_limits()[0])) if j.num_positions() == 1 else (0, 0)
        if isinstance(j, WeldJoint):
            joint_of[C], X_JB[C] = joint_of[P], X_F @ j.X_FM() @ X_CM.inverse()
            continue
        if isinstance(j, (RevoluteJoint, PrismaticJoint)):
            kind, axis = (0, j.revolute_axis()) if isinstance(j, RevoluteJoint) else (1, j.translation_axis())
            joint_of[C], iq = native.chain_add_joint(joint_of[P], kind, np.ascontiguousarray(axis, dtype=float), m4(X_F), lo, hi)
            pin_q[s0] = iq
        elif isinstance(j, UniversalJoint):
            lo2, hi2 = j.position_lower_limits(), j.position_upper_limits()
            first, iq = native.chain_add_joint(joint_of[P], 0, np.array([1.0, 0.0, 0.0]), m4(X_F), float(lo2[0]), float(hi2[0]))
            joint_of[C], iq2 = native.chain_add_joint(first, 0, np.array([0.0, 1.0, 0.0]), np.eye(4), float(lo2[1]), float(hi2[1]))
            pin_q[s0], pin_q[s0 + 1] = iq, iq2
        elif isinstance(j, QuaternionFloatingJoint):
            joint_of[C], iq = native.chain_add_joint(joint_of[P], 2, np.zeros(3), m4(X_F), 0.0, 0.0)
            for d, p in zip(range(7), (6, 3, 4, 5, 0, 1, 2)):  # Drake [w, x, y, z, px, py, pz] -> Pinocchio [px, py, pz, x, y, z, w]
                pin_q[s0 + d] = iq + p
        else:
            raise ConfigError(robot_key("model"), j.name(), (
                "revolute, prismatic, universal and weld joints and free bodies, for the compiled law (it has a "
                f"{j.type_name()} joint); or controller.implementation: python"))
        X_JB[C] = X_CM.inverse()
    for b, mass, com, I_com in inertias_about_com(plant, plant.GetBodyIndices(kin.instance)):
        native.chain_add_body(joint_of[b], mass, com, I_com, m4(X_JB[b]))
    for kind, A, p_A, B, p_B, length in kin.closures:
        native.chain_add_closure(0 if kind == "ball" else 1, joint_of[A.index()], np.ascontiguousarray(X_JB[A.index()] @ p_A),
                                 joint_of[B.index()], np.ascontiguousarray(X_JB[B.index()] @ p_B), float(length))
    q_zero = np.zeros(len(pin_q))
    for d, p in pin_q.items():
        q_zero[p] = kin.zero[d]
    E = kin.frame.body().index()
    native.chain_finalize(joint_of[E], m4(X_JB[E] @ kin.frame.GetFixedPoseInBodyFrame()),
                          [int(pin_q[int(i)]) for i in kin.q_a_index], np.ascontiguousarray(q_zero))


@dataclass(eq=False)
class ClosedChainHandles(RobotHandles):
    end_effector: object = None
    constraint_ids: list = None


class ClosedChainRobot(Robot):
    """A parallel robot from its model and closures (see the module's docstring)."""

    config_type = ClosedChain
    max_condition = 1e3  # a reference pose whose J_E S is worse conditioned is refused (near a singularity)

    def __init__(self, config: Optional[ClosedChain] = None, gravity: bool = False, plant_config=None,
                 orientation_error: str = "rotation_vector"):
        self.config = config = config or ClosedChain()
        if config.coordinates not in COORDINATES:
            raise ConfigError(robot_key("coordinates"), config.coordinates, "one of " + ", ".join(COORDINATES))
        if not config.closures:
            raise ConfigError(robot_key("closures"), [], "at least one closure (!Ball or !Distance): a tree is a !Serial robot")
        self.gravity = bool(gravity)
        self.model_path = model_file(config.model, robot_key("model"))
        plant = MultibodyPlant(0.0)
        from pydrake.multibody.parsing import Parser

        (instance,) = Parser(plant).AddModels(str(self.model_path))
        plant.mutable_gravity_field().set_gravity_vector(GRAVITY_W if self.gravity else np.zeros(3))
        plant.Finalize()
        if not plant.HasFrameNamed(config.end_effector_frame, instance):
            raise ConfigError(robot_key("end_effector_frame"), config.end_effector_frame, f"a frame of {config.model}")
        actuated = [plant.get_joint_actuator(i).joint() for i in plant.GetJointActuatorIndices()]
        n = COORDINATES[config.coordinates]
        if len(actuated) != n:
            raise ConfigError(robot_key("model"), config.model, (
                f"as many actuated joints as task coordinates ({n} for {config.coordinates}): it has {len(actuated)} "
                f"({', '.join(j.name() for j in actuated)}); a joint is actuated where its effort limit is not 0"))
        self.closures = _closure_points(plant, instance, config.closures)
        self.kinematics = ClosedChainKinematics(plant, instance, self.closures, actuated, plant.GetFrameByName(config.end_effector_frame,
                                                                                                            instance),
                                                TaskSpace("pose", orientation_error) if n == 6 else TaskSpace("translation", size=n))
        kin = self.kinematics
        kin.plant.SetPositions(kin.ctx, kin.zero)
        if kin.closure_error() > 1e-9:  # (a model written open, as the 3-PUU's: assembled by Newton on every position from it)
            opened = kin.closure_error()
            try:
                kin.zero = kin._solve(kin.zero.copy(), kin.closure).copy()
            except WorkspaceError as err:
                raise ConfigError(robot_key("model"), config.model, (
                    f"a model whose zero configuration is assembled, or near one: its closures are {opened:.3g} m open there, "
                    f"and Newton's method from it does not close them ({err})")) from err
            kin._q_last = kin.zero.copy()
        self.joint_units = [("m", "N") if "prismatic" in j.type_name() else ("rad", "N m") for j in actuated]  # (position, effort)
        kin.plant.SetPositions(kin.ctx, kin.zero)
        self._R0 = kin.frame.CalcPoseInWorld(kin.ctx).rotation().matrix()  # (the end effector's orientation, assembled)

    @classmethod
    def from_config(cls, config, gravity, plant_config, orientation_error):
        return cls(config, gravity, plant_config, orientation_error)

    def add_plant(self, builder, plant_config, prefix="", friction=None, contact=None):
        plant, scene_graph, instance = add_model_plant(builder, plant_config, self.model_path, self.gravity, prefix)
        closures = _closure_points(plant, instance, self.config.closures)
        ids = []
        for kind, A, p_A, B, p_B, length in closures:
            ids.append(plant.AddBallConstraint(A, p_A, B, p_B) if kind == "ball" else plant.AddDistanceConstraint(A, p_A, B, p_B, length))
        set_joint_damping(plant, [plant.GetJointByName(j.name(), instance) for j in self.kinematics.actuated], friction)
        frame = plant.GetFrameByName(self.config.end_effector_frame, instance)
        geometry = register_contact_geometry(plant, frame.body(), frame.GetFixedPoseInBodyFrame(), *contact) if contact else None
        plant.Finalize()
        return ClosedChainHandles(plant=plant, scene_graph=scene_graph, model_instance=instance, contact_geometry=geometry,
                                  end_effector=plant.GetFrameByName(self.config.end_effector_frame, instance), constraint_ids=ids)

    def add_sensors(self, builder, handles, prefix=""):
        joints = [handles.plant.GetJointByName(j.name(), handles.model_instance) for j in self.kinematics.actuated]
        sensors = add_joint_sensors(builder, prefix + "sensors", handles.plant, joints, handles.plant.get_state_output_port(handles.model_instance))
        return sensors.GetOutputPort("q_measured"), sensors.GetOutputPort("q_dot_measured")

    def start_positions(self, x_start) -> np.ndarray:
        """The tree's positions with the end effector at ``x_start`` (inverse kinematics from the zero configuration)."""
        return self.kinematics.inverse(x_start)

    def set_start(self, handles, plant_context, x_start):
        handles.plant.SetPositions(plant_context, handles.model_instance, self.start_positions(x_start))
        handles.plant.SetVelocities(plant_context, handles.model_instance, np.zeros(handles.plant.num_velocities(handles.model_instance)))

    def wrench_point(self, handles, body="", point_B=(0.0, 0.0, 0.0)):
        if body:
            if not handles.plant.HasBodyNamed(body, handles.model_instance):
                raise ConfigError("wrench.body", body, f"a body of {self.config.model}")
            return handles.plant.GetBodyByName(body, handles.model_instance), np.asarray(point_B, dtype=float)
        return handles.end_effector.body(), handles.end_effector.GetFixedPoseInBodyFrame().translation()

    def measure(self, plant_context, plant=None):
        """(x_W of the end-effector point (3), the largest closure residual [m], the end effector's
        rotation from the model's zero configuration [rad], 0 where it need not keep its orientation)
        at the state of ``plant_context`` (a plant of this model; the kinematics' own by default)."""
        kin = self.kinematics
        plant = plant or kin.plant
        kin.plant.SetPositions(kin.ctx, plant.GetPositions(plant_context))  # (the last solution stays: _ensure sets it back)
        angle = rotation_angle(kin.frame.CalcPoseInWorld(kin.ctx).rotation().matrix() @ self._R0.T) if self.config.keeps_orientation else 0.0
        return kin.point(), kin.closure_error(), angle

    def add_health_observer(self, builder, handles, health, prefix="", controller_checks=False):
        obs = builder.AddNamedSystem(prefix + "observer", ClosureObserver(
            handles.plant, functools.partial(self.measure, plant=handles.plant), health.check_period, health.max_closure_m,
            health.max_rotation_rad if self.config.keeps_orientation else math.inf))
        builder.Connect(handles.plant.get_state_output_port(), obs.get_input_port(0))
        return obs

    def controller_health(self, health, Ts):
        """The singularity check in the controller's sample, on the J_p it computed: its condition
        number (that of J_E S) above :attr:`max_condition` is a fault (the compiled call's twin:
        ClosedChain::health, native/src/closed_chain.cpp); the closure stays with the plant's observer."""
        from ..core.health import SINGULAR, Fault, HealthCheck, samples_between_checks

        def check(q, x):
            cond = self.kinematics.condition(q)
            return None if cond < self.max_condition else Fault(SINGULAR, -1, cond)

        return HealthCheck(samples_between_checks(health.check_period, Ts), np.array([self.max_condition]), check, self.fault_words)

    def fault_words(self, fault) -> str:
        """What :meth:`controller_health`'s fault says."""
        return (f"the closed chain is near a singularity: the condition number of J_E S is {fault.value:.3g} > "
                f"{self.max_condition:g}")

    def check_reference(self, trajectory, times):
        """The inverse kinematics converge, and J_E S is well conditioned, at every 10th sample and
        at the reference's breakpoints (continued from the previous solution)."""
        kin = self.kinematics
        end = trajectory.end_time()
        times = np.union1d(times[::10], [b for b in trajectory.get_segment_times() if b <= times[-1] + 1e-12])
        q = None
        for t in times:
            x = trajectory.value(min(t, end)).ravel()
            try:
                q = kin.inverse(x, q)
            except WorkspaceError as err:
                raise reference_error(t, err) from err
            kin.plant.SetPositions(kin.ctx, q)
            cond = kin.condition()
            if not cond < self.max_condition:
                raise reference_error(t, WorkspaceError(f"x = {np.round(x, 4).tolist()} is near a singularity "
                                                        f"(the condition number of J_E S is {cond:.3g} > {self.max_condition:g})"))

    def signal_spec(self):
        task = self.kinematics.task
        joints = [(str(i + 1), u[0]) for i, u in enumerate(self.joint_units)]
        efforts = [(str(i + 1), u[1]) for i, u in enumerate(self.joint_units)]
        return {"xd": list(task.pose_components), "x": list(task.pose_components), "xp": [("x", "m"), ("y", "m"), ("z", "m")],
                "q": joints, "tau": efforts, "e": task.units("m", "rad"), "edot": task.units("m/s", "rad/s"),
                "efrac": task.units("m/s^alpha", "rad/s^alpha"), "F": task.units("N", "N m"),
                "closure": [("", "m")], "rotation": [("", "rad")]}

    def validation_signals(self, plant_states):
        kin = self.kinematics
        ctx = kin.plant.CreateDefaultContext()
        out = np.empty((len(plant_states), 5))
        for k, state in enumerate(plant_states):
            kin.plant.SetPositionsAndVelocities(ctx, state)
            x, closure, angle = self.measure(ctx)
            out[k, :3], out[k, 3], out[k, 4] = x, closure, angle
        return {"xp": out[:, :3], "closure": out[:, 3], "rotation": out[:, 4]}

    def inertia_at(self, x_start, handles=None, plant_config=None):
        """Lambda at ``x_start`` (:meth:`ClosedChainKinematics.task_inertia`)."""
        kin = self.kinematics
        q = self.start_positions(x_start)
        return kin.task_inertia(q[kin.q_a_index])

    def run_metrics(self, signals):
        return {"max_closure_error_m": float(np.max(signals["closure"])),
                "max_platform_rotation_rad": float(np.max(signals["rotation"]))}
