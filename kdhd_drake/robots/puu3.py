"""The 3-PUU robot in a Drake diagram: plant, loop-closure constraints, start state, closure error.

See :mod:`kdhd_drake.robots.puu3_model` for the topology and why each closure is a ball plus a
distance constraint.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from functools import cached_property
from typing import Optional

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlantConfig
from pydrake.systems.framework import DiagramBuilder

from ..core.compiled import native_available, native_module
from ..core.errors import ConfigError
from ..core.fields import documented, with_resolved_types
from ..core.puu3_kinematics import DEFAULT_GEOMETRY, Puu3Geometry, Puu3Kinematics, check_pose, first_bad_pose, inverse_kinematics, lower_u_angles
from ..core.rotation import rotation_angle
from ..systems.closure_observer import ClosureObserver
from ..systems.joint_sensors import JointSensors, add_joint_sensors
from .base import GRAVITY_W, Robot, RobotHandles, add_model_plant, reference_error, set_joint_damping
from .contact_geometry import register_contact_geometry
from .puu3_model import PERPENDICULARITY_ARM, sdf_path


def default_plant_config() -> MultibodyPlantConfig:
    """The plant of the paper's runs: a 1 ms discrete step with SAP (which the constraints need)."""
    return MultibodyPlantConfig(time_step=0.001, discrete_contact_approximation="sap", use_sampled_output_ports=False)


@dataclass(eq=False)
class Puu3Handles(RobotHandles):
    """The 3-PUU in a diagram: what a user needs to wire it."""

    platform: object = None
    sliders: list = None
    legs: list = None
    slider_joints: list = None
    lower_u_joints: list = None
    upper_u_joint: object = None
    constraint_ids: list = None
    geometry: Puu3Geometry = DEFAULT_GEOMETRY

    @cached_property
    def closure_points(self) -> tuple[np.ndarray, np.ndarray]:
        """Points the closure is checked at: A_i and A_i + L b_i in the leg frame (3 x 2); A_i and
        A_i + L t_i of the three legs in the platform frame (3 x 6)."""
        geom, L = self.geometry, PERPENDICULARITY_ARM
        p_leg = np.array([[0.0, 0.0, geom.l], [0.0, L, geom.l]]).T
        p_plat = np.column_stack([c for i in range(3)
                                  for c in (geom.r * geom.u[i], geom.r * geom.u[i] + L * geom.t[i])])
        return p_leg, p_plat


@with_resolved_types
@dataclass
class Puu3:
    """The paper's 3-PUU parallel robot (``robot: !Puu3 {...}``, the default robot)."""

    leg_inertia: str = documented("thin_rod", doc=(
        "The legs: `thin_rod` (the paper as written) or `point_mass` (each leg's mass at mid-length)."))


def add_3puu(builder: DiagramBuilder, plant_config: Optional[MultibodyPlantConfig] = None,
             config: Optional[Puu3] = None, gravity: bool = False, geom: Puu3Geometry = DEFAULT_GEOMETRY,
             prefix: str = "", friction=None, contact=None) -> Puu3Handles:
    """Add the 3-PUU plant (finalized, with its closure constraints) and a SceneGraph to ``builder``.

    ``plant_config``: Drake's MultibodyPlantConfig (default :func:`default_plant_config`).
    ``config``: the robot's variant (its legs' inertia); ``gravity``: g along -z_W in the plant.
    ``prefix`` starts the names of the plant and SceneGraph systems (for several robots in one builder).
    ``friction`` (a FrictionConfig): viscous damping of the sliders and of the universal joints.
    ``contact`` = (ToolConfig, [EnvironmentObject]): a tool on the platform and objects in the world.
    """
    config = config or Puu3()
    plant_config = plant_config or default_plant_config()
    plant, scene_graph, instance = add_model_plant(builder, plant_config, sdf_path(config.leg_inertia), gravity, prefix)
    platform = plant.GetBodyByName("platform", instance)
    legs = [plant.GetBodyByName(f"leg_{k}", instance) for k in (1, 2, 3)]
    sliders = [plant.GetBodyByName(f"slider_{k}", instance) for k in (1, 2, 3)]
    ids = []
    L = PERPENDICULARITY_ARM
    for i in (1, 2):  # legs 2 and 3 close on the platform
        ids.append(plant.AddBallConstraint(legs[i], [0.0, 0.0, geom.l], platform, geom.r * geom.u[i]))
        # leg-fixed axis b_i is the leg frame's y; platform-fixed first axis is t_i.
        ids.append(plant.AddDistanceConstraint(legs[i], [0.0, L, geom.l], platform,
                                               geom.r * geom.u[i] + L * geom.t[i], math.sqrt(2.0) * L))
    set_joint_damping(plant, [plant.GetJointByName(f"slider_{k}_joint", instance) for k in (1, 2, 3)], friction)
    geometry = register_contact_geometry(plant, platform, RigidTransform(), *contact) if contact else None
    plant.Finalize()
    return Puu3Handles(
        plant=plant, scene_graph=scene_graph, model_instance=instance, platform=platform,
        sliders=sliders, legs=legs,
        slider_joints=[plant.GetJointByName(f"slider_{k}_joint", instance) for k in (1, 2, 3)],
        lower_u_joints=[plant.GetJointByName(f"lower_u_{k}", instance) for k in (1, 2, 3)],
        upper_u_joint=plant.GetJointByName("upper_u_1", instance),
        constraint_ids=ids, geometry=geom, contact_geometry=geometry)


def set_platform_position(handles: Puu3Handles, plant_context, x_W, v_W=None) -> None:
    """Set a constraint-consistent state with the platform origin at ``x_W`` [m] (W frame).

    Every joint coordinate comes from the inverse kinematics. With ``v_W`` [m/s] the generalized
    velocities are the exact time derivative of those coordinates along x_W + t v_W (central
    difference of the closed-form IK), otherwise zero.
    """
    x_W = np.asarray(x_W, dtype=float)
    check_pose(x_W, handles.geometry)
    plant = handles.plant
    plant.SetPositions(plant_context, handles.model_instance, joint_positions(handles, x_W))
    if v_W is None:
        plant.SetVelocities(plant_context, handles.model_instance, np.zeros(plant.num_velocities()))
    else:
        eps = 1e-6
        v_W = np.asarray(v_W, dtype=float)
        qp = joint_positions(handles, x_W + eps * v_W)
        qm = joint_positions(handles, x_W - eps * v_W)
        plant.SetVelocities(plant_context, handles.model_instance, (qp - qm) / (2 * eps))


def joint_positions(handles: Puu3Handles, x_W) -> np.ndarray:
    """The plant's generalized positions for platform position x_W, from the closed-form IK."""
    geom, plant = handles.geometry, handles.plant
    ctx = plant.CreateDefaultContext()
    q = inverse_kinematics(x_W, geom)
    ang = lower_u_angles(x_W, geom)
    for i in range(3):
        handles.slider_joints[i].set_translation(ctx, q[i])
        handles.lower_u_joints[i].set_angles(ctx, ang[i])
    # Upper joint of leg 1 undoes the leg's tilt so the platform keeps the world orientation:
    # R_FM = Rx(-theta_2) Ry(-theta_1) in the upper joint's frames (see puu3_model.upper_joint_rotation).
    handles.upper_u_joint.set_angles(ctx, [-ang[0, 1], -ang[0, 0]])
    return plant.GetPositions(ctx, handles.model_instance)


def platform_inertia(handles: Puu3Handles, x_W, eps: float = 1e-6) -> np.ndarray:
    """M_x = V^T M(q) V [kg]: the robot's inertia in the platform coordinates at x_W (W frame), from
    the plant's mass matrix M(q) and V = dq/dx, the generalized velocities per platform velocity
    (central differences of the closed-form IK of every joint)."""
    x_W = np.asarray(x_W, dtype=float)
    V = np.column_stack([(joint_positions(handles, x_W + eps * e) - joint_positions(handles, x_W - eps * e)) / (2 * eps)
                         for e in np.eye(3)])
    ctx = handles.plant.CreateDefaultContext()
    handles.plant.SetPositions(ctx, handles.model_instance, joint_positions(handles, x_W))
    return V.T @ handles.plant.CalcMassMatrix(ctx) @ V


# The closure's compiled twin, through the one door to the compiled module (core.compiled); None
# where the compiled laws are not built (the same in NumPy).
_compiled_closure = native_module().puu3_closure if native_available() else None


def closure_errors(handles: Puu3Handles, plant_context) -> tuple[np.ndarray, float, float]:
    """(platform origin x_W [m], largest loop-closure error [m], platform rotation angle [rad]).

    Computed by the plant's own kinematics from the state in ``plant_context``. The closure error
    of leg i is |A_i on the leg - A_i on the platform|, and the perpendicularity error of its
    upper U joint as a length (|distance - sqrt(2) L|); leg 1's upper joint is a real joint, so it
    is checked too (it must be exact).
    """
    plant = handles.plant
    L = PERPENDICULARITY_ARM
    p_leg, p_plat = handles.closure_points
    X_P, *X_legs = [plant.EvalBodyPoseInWorld(plant_context, body).GetAsMatrix34() for body in (handles.platform, *handles.legs)]
    o_P = X_P[:, 3].copy()
    if _compiled_closure is not None:  # (the same arithmetic, compiled: the health check runs every 25 ms)
        worst, angle = _compiled_closure(X_P, np.vstack(X_legs), p_leg, p_plat, L)
        return o_P, worst, angle
    R_P = X_P[:, :3]
    on_platform = o_P[:, None] + R_P @ p_plat
    on_legs = np.hstack([X[:, :3] @ p_leg + X[:, 3:] for X in X_legs])
    dist = np.sqrt(np.sum((on_legs - on_platform) ** 2, axis=0))  # columns: A_i, then A_i + L(b_i | t_i)
    worst = max(float(np.max(dist[0::2])), float(np.max(np.abs(dist[1::2] - math.sqrt(2) * L))))
    return o_P, worst, rotation_angle(R_P)


def add_closure_observer(builder, handles: Puu3Handles, check_period: float = 0.0, max_closure_m: float = 1e-4,
                         max_rotation_rad: float = 1e-3, name: str = "observer") -> ClosureObserver:
    """A ClosureObserver of the 3-PUU, connected to its plant's state."""
    obs = builder.AddNamedSystem(name, ClosureObserver(
        handles.plant, functools.partial(closure_errors, handles), check_period, max_closure_m, max_rotation_rad))
    builder.Connect(handles.plant.get_state_output_port(), obs.get_input_port(0))
    return obs


def add_slider_sensors(builder, handles: Puu3Handles, name: str = "sensors") -> JointSensors:
    """What a real controller sees: slider positions q [m] and velocities q_dot [m/s] (JointSensors)."""
    return add_joint_sensors(builder, name, handles.plant, handles.slider_joints,
                             handles.plant.get_state_output_port(handles.model_instance))


@functools.lru_cache(maxsize=1)
def _validation_robot() -> Puu3Handles:
    """A plant to evaluate the kinematics of logged states (the inertias do not matter)."""
    return add_3puu(DiagramBuilder())


def platform_signals(states: np.ndarray, handles: Optional[Puu3Handles] = None) -> np.ndarray:
    """[x_W (3), closure error, rotation] of the platform for each row of plant states."""
    robot = handles or _validation_robot()
    ctx = robot.plant.CreateDefaultContext()
    out = np.empty((len(states), 5))
    for k, state in enumerate(states):
        robot.plant.SetPositionsAndVelocities(ctx, state)
        x, closure, angle = closure_errors(robot, ctx)
        out[k, :3], out[k, 3], out[k, 4] = x, closure, angle
    return out


# Logged signals of the 3-PUU: name -> (components, unit). Column names are f"{name}_{component}_{unit}".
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


class Puu3Robot(Robot):
    """The paper's 3-PUU parallel robot (Section 4, Table 1), x = platform origin in W."""

    config_type = Puu3

    def __init__(self, config: Optional[Puu3] = None, gravity: bool = False, geometry: Puu3Geometry = DEFAULT_GEOMETRY):
        self.config = config or Puu3()
        self.gravity = bool(gravity)
        sdf_path(self.config.leg_inertia)  # refuses an unknown leg model now, not at the first plant
        self.geometry = geometry
        self.kinematics = Puu3Kinematics(geometry, GRAVITY_W if self.gravity else np.zeros(3))

    @classmethod
    def from_config(cls, config, gravity, plant_config, orientation_error):
        return cls(config, gravity)

    def add_plant(self, builder, plant_config, prefix="", friction=None, contact=None):
        return add_3puu(builder, plant_config, self.config, self.gravity, self.geometry, prefix, friction, contact)

    def add_sensors(self, builder, handles, prefix=""):
        sensors = add_slider_sensors(builder, handles, prefix + "sensors")
        return sensors.GetOutputPort("q_measured"), sensors.GetOutputPort("q_dot_measured")

    def set_start(self, handles, plant_context, x_start):
        set_platform_position(handles, plant_context, x_start)

    def wrench_point(self, handles, body="", point_B=(0.0, 0.0, 0.0)):
        if body and body != "platform":
            raise ConfigError("wrench.body", body, "'' or 'platform': the 3-PUU's wrench acts on its platform")
        return handles.platform, np.asarray(point_B, dtype=float) if body else np.zeros(3)

    def add_health_observer(self, builder, handles, health, prefix="", controller_checks=False):  # (its checks: the plant's)
        return add_closure_observer(builder, handles, health.check_period, health.max_closure_m,
                                    health.max_rotation_rad, prefix + "observer")

    def check_reference(self, trajectory, times):
        """The workspace check at every sample and at the reference's breakpoints."""
        end = trajectory.end_time()
        times = np.union1d(times, [b for b in trajectory.get_segment_times() if b <= times[-1] + 1e-12])
        xs = trajectory.vector_values(np.minimum(times, end)).T
        i, err = first_bad_pose(xs, self.geometry)
        if err is not None:
            raise reference_error(times[i], err)

    def signal_spec(self):
        return {name: [(c, unit) for c in comps] for name, (comps, unit) in SIGNALS.items()}

    def validation_signals(self, plant_states):
        platform = platform_signals(plant_states)
        return {"xp": platform[:, :3], "closure": platform[:, 3], "rotation": platform[:, 4]}

    def inertia_at(self, x_start, handles=None, plant_config=None):
        """M_x at ``x_start`` (:func:`platform_inertia`) from the plant of ``handles``, or from one of its own."""
        return platform_inertia(handles or add_3puu(DiagramBuilder(), plant_config, self.config, self.gravity, self.geometry),
                                x_start)

    def run_metrics(self, signals):
        return {"max_closure_error_m": float(np.max(signals["closure"])),
                "max_platform_rotation_rad": float(np.max(signals["rotation"]))}
