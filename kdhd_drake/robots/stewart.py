"""The Gough–Stewart platform (6-UPS) in a Drake diagram: its model written from code, the loop
closures, the start state, the health checks.

Model (SDFormat written by :func:`sdf_text` from a :class:`Stewart` design; ``models/stewart.sdf``
is the reference design, checked against the generator): a base welded to the world; six legs,
each a cylinder on a universal joint at A_i on the base and a rod in an actuated prismatic joint
along the cylinder's axis, whose coordinate is the leg's length q_i (the rod's frame sits at its
far end, B_i); the platform a free body. Each rod's end is closed on the platform at b_i by a SAP
``BallConstraint`` (the spherical joint), as the 3-PUU's legs 2 and 3 are.
"""


import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import MultibodyPlantConfig
from pydrake.systems.framework import DiagramBuilder

from ..core.checks import check_positive
from ..core.errors import ConfigError, WorkspaceError
from ..core.stewart_kinematics import (
    StewartDesign,
    StewartGeometry,
    StewartKinematics,
    check_pose,
    geometry_of,
    leg_vectors,
    pose_fault,
    pose_fault_words,
)
from ..systems.health_observer import HealthObserver
from ..systems.joint_sensors import add_joint_sensors
from .base import Robot, RobotHandles, add_model_plant, reference_error, robot_key, set_joint_damping
from .contact_geometry import register_contact_geometry
from .model_files import models_dir, sdf_visual

SDF_NAME = "stewart.sdf"


@dataclass
class Stewart(StewartDesign):
    """The Gough–Stewart platform (``robot: !Stewart {...}``): its design, each field declared
    once in :class:`~kdhd_drake.core.stewart_kinematics.StewartDesign`."""

    def geometry(self) -> StewartGeometry:
        """The frozen geometry of this design, every length and mass checked > 0."""
        for f in dataclasses.fields(self):
            if f.name != "pair_half_angle_deg":
                check_positive(getattr(self, f.name), robot_key(f.name))
        if not self.stroke_min < self.stroke_max:
            raise ConfigError(robot_key("stroke_max"), self.stroke_max, f"a leg length above stroke_min = {self.stroke_min:g} m")
        return geometry_of(self)


def _inertial(m, com, ixx, iyy, izz):
    return (f"<inertial><pose>{com[0]} {com[1]} {com[2]} 0 0 0</pose><mass>{m}</mass><inertia><ixx>{ixx}</ixx>"
            f"<iyy>{iyy}</iyy><izz>{izz}</izz><ixy>0</ixy><ixz>0</ixz><iyz>0</iyz></inertia></inertial>")


def sdf_text(geom: StewartGeometry) -> str:
    """The SDFormat of the platform (every link at its pose for zero joint coordinates; the
    platform at home). Thin-rod inertias for the cylinders and rods, a disc for the platform."""
    out = ["<?xml version='1.0'?>",
           "<!-- Written by kdhd_drake/robots/stewart.py from a StewartConfig (the reference design: "
           "`kdhd-drake write-model`). Do not edit by hand. -->",
           "<sdf version='1.9'>", "<model name='stewart'>",
           "<link name='base'>" + _inertial(5.0, (0, 0, 0), 0.05, 0.05, 0.1)
           + sdf_visual("base_plate", "0 0 -0.01 0 0 0", f"<cylinder><radius>{geom.base_radius + 0.03}</radius>"
                     "<length>0.02</length></cylinder>", "0.3 0.3 0.35 1") + "</link>",
           "<joint name='weld_base' type='fixed'><parent>world</parent><child>base</child></joint>"]
    lc, lr, mc, mr = geom.cylinder_length, geom.rod_length, geom.m_cylinder, geom.m_rod
    for i in range(6):
        k, (x, y, z) = i + 1, geom.A[i]
        out.append(f"<link name='cylinder_{k}'><pose>{x} {y} {z} 0 0 0</pose>"
                   + _inertial(mc, (0, 0, lc / 2), mc * lc * lc / 12, mc * lc * lc / 12, 1e-5)
                   + sdf_visual("tube", f"0 0 {lc / 2} 0 0 0", f"<cylinder><radius>0.015</radius><length>{lc}</length></cylinder>",
                             "0.2 0.4 0.8 1") + "</link>")
        out.append(f"<joint name='base_u_{k}' type='universal'><parent>base</parent><child>cylinder_{k}</child>"
                   "<axis><xyz>1 0 0</xyz><limit><effort>0</effort></limit></axis>"
                   "<axis2><xyz>0 1 0</xyz><limit><effort>0</effort></limit></axis2></joint>")
        out.append(f"<link name='rod_{k}'><pose>{x} {y} {z} 0 0 0</pose>"
                   + _inertial(mr, (0, 0, -lr / 2), mr * lr * lr / 12, mr * lr * lr / 12, 1e-5)
                   + sdf_visual("rod", f"0 0 {-lr / 2} 0 0 0", f"<cylinder><radius>0.008</radius><length>{lr}</length></cylinder>",
                             "0.85 0.55 0.15 1") + "</link>")
        out.append(f"<joint name='leg_{k}' type='prismatic'><parent>cylinder_{k}</parent><child>rod_{k}</child>"
                   f"<axis><xyz>0 0 1</xyz><limit><lower>{geom.stroke_min}</lower><upper>{geom.stroke_max}</upper>"
                   "<effort>1e6</effort></limit></axis></joint>")
    I = geom.platform_inertia
    out.append(f"<link name='platform'><pose>0 0 {geom.home_height} 0 0 0</pose>"
               + _inertial(geom.m_platform, (0, 0, 0), *I)
               + sdf_visual("plate", "0 0 0 0 0 0", f"<cylinder><radius>{geom.platform_disc_radius}</radius>"
                         f"<length>{geom.platform_thickness}</length></cylinder>", "0.8 0.15 0.15 1") + "</link>")
    out += ["</model>", "</sdf>", ""]
    return "\n".join(out)


def sdf_path() -> Path:
    return models_dir() / SDF_NAME


def write_sdf(path) -> Path:
    path = Path(path)
    tmp = path.with_suffix(".sdf.tmp")
    tmp.write_text(sdf_text(StewartGeometry()))
    tmp.replace(path)
    return path


@dataclass(eq=False)
class StewartHandles(RobotHandles):
    platform: object = None
    rods: list = None
    cylinders: list = None
    leg_joints: list = None
    base_joints: list = None
    geometry: StewartGeometry = None


def add_stewart(builder: DiagramBuilder, plant_config, geom: StewartGeometry, gravity: bool = False, prefix: str = "",
                friction=None, contact=None) -> StewartHandles:
    """Add the platform (finalized, with its six ball constraints) and a SceneGraph to ``builder``."""
    plant, scene_graph, instance = add_model_plant(builder, plant_config, None, gravity, prefix, model_text=sdf_text(geom))
    platform = plant.GetBodyByName("platform", instance)
    rods = [plant.GetBodyByName(f"rod_{k}", instance) for k in range(1, 7)]
    for i, rod in enumerate(rods):
        plant.AddBallConstraint(rod, [0.0, 0.0, 0.0], platform, geom.b[i])
    legs = [plant.GetJointByName(f"leg_{k}", instance) for k in range(1, 7)]
    set_joint_damping(plant, legs, friction)
    contact_ids = register_contact_geometry(plant, platform, RigidTransform(), *contact) if contact else None
    plant.Finalize()
    return StewartHandles(plant, scene_graph, instance, contact_ids, platform=platform, rods=rods,
                          cylinders=[plant.GetBodyByName(f"cylinder_{k}", instance) for k in range(1, 7)],
                          leg_joints=legs, base_joints=[plant.GetJointByName(f"base_u_{k}", instance) for k in range(1, 7)],
                          geometry=geom)


def set_platform_pose(handles: StewartHandles, plant_context, pose) -> None:
    """A constraint-consistent state at rest with the platform at ``pose`` ([quaternion; p], W):
    each leg's length from the inverse kinematics, its universal joint's angles from its direction
    (R_x(t1) R_y(t2) z = n: t2 = asin(n_x), t1 = atan2(-n_y, n_z))."""
    from pydrake.common.eigen_geometry import Quaternion

    geom, plant = handles.geometry, handles.plant
    pose = np.asarray(pose, dtype=float)
    L = leg_vectors(pose, geom)
    for i in range(6):
        n = L[i] / np.linalg.norm(L[i])
        handles.base_joints[i].set_angles(plant_context, [math.atan2(-n[1], n[2]), math.asin(n[0])])
        handles.leg_joints[i].set_translation(plant_context, float(np.linalg.norm(L[i])))
    q = pose[:4] / np.linalg.norm(pose[:4])
    plant.SetFreeBodyPose(plant_context, handles.platform, RigidTransform(RotationMatrix(Quaternion(q)), pose[4:]))
    plant.SetVelocities(plant_context, handles.model_instance, np.zeros(plant.num_velocities()))


def closure_error(handles: StewartHandles, plant_context) -> float:
    """The largest distance between a rod's end and its platform joint [m] (the ball constraints' residual)."""
    plant = handles.plant
    X_P = plant.EvalBodyPoseInWorld(plant_context, handles.platform)
    worst = 0.0
    for i, rod in enumerate(handles.rods):
        tip = plant.EvalBodyPoseInWorld(plant_context, rod).translation()
        worst = max(worst, float(np.linalg.norm(tip - X_P @ handles.geometry.b[i])))
    return worst


def platform_pose(handles: StewartHandles, plant_context) -> np.ndarray:
    """The platform's pose [quaternion; p] from the simulator (ground truth)."""
    X = handles.plant.EvalBodyPoseInWorld(plant_context, handles.platform)
    return np.concatenate([X.rotation().ToQuaternion().wxyz(), X.translation()])


class StewartRobot(Robot):
    """The Gough–Stewart platform (6-UPS), x = the platform's pose in W (task space ``pose``),
    tau = J_p^-T W + tau_g (:mod:`kdhd_drake.core.stewart_kinematics`)."""

    config_type = Stewart

    def __init__(self, stewart: Optional[Stewart] = None, gravity: bool = False, orientation_error: str = "rotation_vector"):
        self.stewart = stewart or Stewart()
        self.gravity = bool(gravity)
        self.geometry = self.stewart.geometry()
        self.kinematics = StewartKinematics(self.geometry, self.gravity, orientation_error)
        self._validation = None

    @classmethod
    def from_config(cls, config, gravity, plant_config, orientation_error):
        from ..core.checks import check_choice
        from ..core.rotation import ORIENTATION_ERRORS

        check_choice(orientation_error, "controller.orientation_error", ORIENTATION_ERRORS)
        return cls(config, gravity, orientation_error)

    def add_plant(self, builder, plant_config, prefix="", friction=None, contact=None):
        return add_stewart(builder, plant_config, self.geometry, self.gravity, prefix, friction, contact)

    def add_sensors(self, builder, handles, prefix=""):
        sensors = add_joint_sensors(builder, prefix + "sensors", handles.plant, handles.leg_joints,
                                    handles.plant.get_state_output_port(handles.model_instance))
        return sensors.GetOutputPort("q_measured"), sensors.GetOutputPort("q_dot_measured")

    def set_start(self, handles, plant_context, x_start):
        check_pose(x_start, self.geometry)
        set_platform_pose(handles, plant_context, x_start)
        self.kinematics.reset(x_start)

    def inertia_at(self, x_start, handles=None, plant_config=None):
        """The platform's inertia in its task coordinates [w; v] with its legs, V^T M V
        (:func:`~kdhd_drake.core.task_inertia.constrained_task_inertia`): V the tree's velocities per
        platform twist, from the constraint-consistent states of :func:`set_platform_pose` at poses
        displaced by +-eps along each twist (central differences, mapped from q_dot to v)."""
        from ..core.stewart_kinematics import displace
        from ..core.task_inertia import constrained_task_inertia

        check_pose(x_start, self.geometry)
        h = handles or add_stewart(DiagramBuilder(), plant_config or MultibodyPlantConfig(time_step=0.001), self.geometry,
                                   self.gravity)
        plant, eps = h.plant, 1e-6
        ctx = plant.CreateDefaultContext()

        def q_at(pose):
            set_platform_pose(h, ctx, pose)
            return plant.GetPositions(ctx).copy()

        x0 = np.asarray(x_start, dtype=float)
        columns = []
        for xi in np.eye(6):
            q_dot = (q_at(displace(x0, eps * xi)) - q_at(displace(x0, -eps * xi))) / (2 * eps)
            set_platform_pose(h, ctx, x0)
            columns.append(plant.MapQDotToVelocity(ctx, q_dot))
        set_platform_pose(h, ctx, x0)
        return constrained_task_inertia(np.column_stack(columns), plant.CalcMassMatrix(ctx))

    def wrench_point(self, handles, body="", point_B=(0.0, 0.0, 0.0)):
        if body and body != "platform":
            raise ConfigError("wrench.body", body, "'' or 'platform': the wrench acts on the platform")
        return handles.platform, np.asarray(point_B, dtype=float) if body else np.zeros(3)

    def health_fault(self, handles, plant_context, health, pose_too: bool = True) -> Optional[str]:
        """A closure error above ``health.max_closure_m``, or (``pose_too``) the platform's pose out
        of its workspace (a leg out of stroke or cone, near a singularity: :func:`pose_fault`)."""
        closure = closure_error(handles, plant_context)
        if closure > health.max_closure_m:
            return f"the loop-closure error {closure:.3g} m exceeds health.max_closure_m = {health.max_closure_m:g} m"
        if pose_too:
            fault, _ = pose_fault(platform_pose(handles, plant_context), self.geometry)
            if fault is not None:
                return self._fault_words(fault)
        return None

    def _fault_words(self, fault) -> str:
        return f"the platform left its workspace: {pose_fault_words(fault, self.geometry)}"

    def controller_health(self, health, Ts):
        """The workspace check in the controller's sample, on its own pose x (the plant's, to the
        closure error): :func:`pose_fault`; the closure stays with the plant's observer."""
        from ..core.health import HealthCheck, samples_between_checks

        g = self.geometry
        limits = np.array([g.stroke_min, g.stroke_max, g.cone_limit_deg, g.max_condition], dtype=float)
        return HealthCheck(samples_between_checks(health.check_period, Ts), limits,
                           lambda q, x: pose_fault(x, g)[0], self._fault_words)

    def add_health_observer(self, builder, handles, health, prefix="", controller_checks=False):
        def check(ctx):
            return self.health_fault(handles, ctx, health, pose_too=not controller_checks)

        obs = builder.AddNamedSystem(prefix + "observer", HealthObserver(handles.plant, check, health.check_period))
        builder.Connect(handles.plant.get_state_output_port(), obs.get_input_port(0))
        return obs

    def check_reference(self, trajectory, times):
        """Every sample of the reference is a reachable pose (stroke, cone, singularity), saying at which time."""
        end = trajectory.end_time()
        for t in times:
            try:
                check_pose(trajectory.value(min(t, end)).ravel(), self.geometry)
            except WorkspaceError as err:
                raise reference_error(t, err) from err

    def signal_spec(self):
        task = self.kinematics.task
        legs = [(str(i + 1), "m") for i in range(6)]
        return {"xd": list(task.pose_components), "x": list(task.pose_components), "q": legs,
                "tau": [(str(i + 1), "N") for i in range(6)], "e": task.units("m", "rad"),
                "edot": task.units("m/s", "rad/s"), "efrac": task.units("m/s^alpha", "rad/s^alpha"),
                "F": task.units("N", "N m"), "xp": list(task.pose_components), "closure": [("", "m")]}

    def validation_signals(self, plant_states):
        if self._validation is None:
            from pydrake.multibody.plant import MultibodyPlantConfig

            self._validation = add_stewart(DiagramBuilder(), MultibodyPlantConfig(time_step=0.001), self.geometry)
        h = self._validation
        ctx = h.plant.CreateDefaultContext()
        xp, closure = [], []
        for state in plant_states:
            h.plant.SetPositionsAndVelocities(ctx, state)
            xp.append(platform_pose(h, ctx))
            closure.append(closure_error(h, ctx))
        return {"xp": np.array(xp), "closure": np.array(closure)}

    def run_metrics(self, signals):
        return {"max_closure_error_m": float(np.max(signals["closure"]))}

