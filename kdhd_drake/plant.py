"""Load the 3-PUU robot into a Drake diagram: plant, closure constraints, initial state, observer.

See :mod:`kdhd_drake.model` for the topology and why the closure is a ball plus a distance
constraint per leg.
"""


import math
from typing import Optional
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlant, MultibodyPlantConfig
from pydrake.systems.framework import Diagram, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import Demultiplexer, MatrixGain

from .errors import ConfigError
from .kinematics import DEFAULT_GEOMETRY, Puu3Geometry, check_pose, inverse_kinematics, lower_u_angles
from .model import LEG_INERTIA_MODELS, PERPENDICULARITY_ARM, SDF_PATHS


@dataclass
class PlantConfig:
    """How the robot is simulated.

    time_step: the plant's discrete step [s] (SAP needs a discrete plant).
    gravity: True for g = 9.81 m/s^2 along -z; the paper's case studies run without it.
    leg_inertia: "thin_rod" (paper as written) or "point_mass" (leg mass at mid-length).
    """

    time_step: float = 0.001
    gravity: bool = False
    leg_inertia: str = "thin_rod"


GRAVITY_W = np.array([0.0, 0.0, -9.81])


@dataclass
class Puu3Handles:
    """What a user needs to wire the robot into a diagram."""

    plant: "MultibodyPlant"
    scene_graph: object
    model_instance: object
    platform: object
    sliders: list
    legs: list
    slider_joints: list
    lower_u_joints: list
    upper_u_joint: object
    constraint_ids: list
    geometry: Puu3Geometry
    config: PlantConfig

    @property
    def actuation_input_port(self):
        return self.plant.get_actuation_input_port(self.model_instance)

    @cached_property
    def closure_points(self) -> tuple[np.ndarray, np.ndarray]:
        """Points the closure is checked at: A_i and A_i + L b_i in the leg frame (3 x 2); A_i and
        A_i + L t_i of the three legs in the platform frame (3 x 6)."""
        geom, L = self.geometry, PERPENDICULARITY_ARM
        p_leg = np.array([[0.0, 0.0, geom.l], [0.0, L, geom.l]]).T
        p_plat = np.column_stack([c for i in range(3)
                                  for c in (geom.r * geom.u[i], geom.r * geom.u[i] + L * geom.t[i])])
        return p_leg, p_plat

    @property
    def gravity_W(self) -> np.ndarray:
        return GRAVITY_W if self.config.gravity else np.zeros(3)


def add_3puu(builder: DiagramBuilder, config: Optional[PlantConfig] = None,
             geom: Puu3Geometry = DEFAULT_GEOMETRY, prefix: str = "") -> Puu3Handles:
    """Add the 3-PUU plant (finalized, with its closure constraints) and a SceneGraph to ``builder``.

    ``prefix`` starts the names of the plant and SceneGraph systems (for several robots in one builder).
    """
    config = config or PlantConfig()
    if config.leg_inertia not in LEG_INERTIA_MODELS:
        raise ConfigError("leg_inertia", config.leg_inertia, f"one of {LEG_INERTIA_MODELS}")
    if not (isinstance(config.time_step, (int, float)) and math.isfinite(config.time_step)
            and config.time_step > 0):
        raise ConfigError("time_step", config.time_step, "a plant step in seconds > 0")
    plant, scene_graph = AddMultibodyPlant(
        MultibodyPlantConfig(time_step=config.time_step, discrete_contact_approximation="sap",
                             use_sampled_output_ports=False),
        builder)
    if prefix:
        plant.set_name(prefix + "plant")
        scene_graph.set_name(prefix + "scene_graph")
    (instance,) = Parser(plant).AddModels(str(SDF_PATHS[config.leg_inertia]))
    plant.mutable_gravity_field().set_gravity_vector(GRAVITY_W if config.gravity else np.zeros(3))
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
    plant.Finalize()
    return Puu3Handles(
        plant=plant, scene_graph=scene_graph, model_instance=instance, platform=platform,
        sliders=sliders, legs=legs,
        slider_joints=[plant.GetJointByName(f"slider_{k}_joint", instance) for k in (1, 2, 3)],
        lower_u_joints=[plant.GetJointByName(f"lower_u_{k}", instance) for k in (1, 2, 3)],
        upper_u_joint=plant.GetJointByName("upper_u_1", instance),
        constraint_ids=ids, geometry=geom, config=config)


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
    # R_FM = Rx(-theta_2) Ry(-theta_1) in the upper joint's frames (see model.upper_joint_rotation).
    handles.upper_u_joint.set_angles(ctx, [-ang[0, 1], -ang[0, 0]])
    return plant.GetPositions(ctx, handles.model_instance)


def closure_errors(handles: Puu3Handles, plant_context) -> tuple[np.ndarray, float, float]:
    """(platform origin x_W [m], largest loop-closure error [m], platform rotation angle [rad]).

    Computed by the plant's own kinematics from the state in ``plant_context``. The closure error
    of leg i is |A_i on the leg - A_i on the platform|, and the perpendicularity error of its
    upper U joint as a length (|distance - sqrt(2) L|); leg 1's upper joint is a real joint, so it
    is checked too (it must be exact).
    """
    plant = handles.plant
    W = plant.world_frame()
    L = PERPENDICULARITY_ARM
    p_leg, p_plat = handles.closure_points
    X_P = plant.EvalBodyPoseInWorld(plant_context, handles.platform)
    R_P, o_P = X_P.rotation().matrix(), X_P.translation()
    on_platform = o_P[:, None] + R_P @ p_plat
    on_legs = np.hstack([plant.CalcPointsPositions(plant_context, leg.body_frame(), p_leg, W) for leg in handles.legs])
    dist = np.sqrt(np.sum((on_legs - on_platform) ** 2, axis=0))  # columns: A_i, then A_i + L(b_i | t_i)
    worst = max(float(np.max(dist[0::2])), float(np.max(np.abs(dist[1::2] - math.sqrt(2) * L))))
    skew = 0.5 * np.array([R_P[2, 1] - R_P[1, 2], R_P[0, 2] - R_P[2, 0], R_P[1, 0] - R_P[0, 1]])
    angle = math.atan2(math.sqrt(skew @ skew), (R_P[0, 0] + R_P[1, 1] + R_P[2, 2] - 1.0) / 2.0)  # accurate near 0
    return o_P, worst, angle


class PlatformObserver(LeafSystem):
    """Validation signals from the simulator (not what a controller may use), and a health check.

    Input ``plant_state`` (the plant's state). Output ``platform_state``: platform origin x_W [m]
    (3), largest closure error [m], platform rotation angle [rad]. It evaluates the plant's
    kinematics in a plant context of its own.

    With ``check_period`` > 0 it checks, every ``check_period`` seconds, that the state is finite,
    the closure error is at most ``max_closure_m`` and the rotation at most ``max_rotation_rad``;
    otherwise it raises SimulationHealthError, which stops the simulation with a message that says
    what, when and by how much.
    """

    def __init__(self, handles: Puu3Handles, check_period: float = 0.0, max_closure_m: float = 1e-4,
                 max_rotation_rad: float = 1e-3):
        super().__init__()
        self._handles = handles
        plant = handles.plant
        self._plant_context = plant.CreateDefaultContext()
        self.DeclareVectorInputPort("plant_state", plant.num_positions() + plant.num_velocities())
        self.DeclareVectorOutputPort("platform_state", 5, self._calc,
                                     prerequisites_of_calc={self.get_input_port(0).ticket()})
        self._max_closure, self._max_rotation = max_closure_m, max_rotation_rad
        if check_period > 0:
            self.DeclarePeriodicPublishEvent(check_period, 0.0, self._check)

    def _calc(self, context, output):
        state = self.get_input_port(0).Eval(context)
        if not np.all(np.isfinite(state)):
            output.SetFromVector(np.full(5, np.nan))
            return
        self._handles.plant.SetPositionsAndVelocities(self._plant_context, state)
        x, closure, angle = closure_errors(self._handles, self._plant_context)
        output.SetFromVector(np.concatenate([x, [closure, angle]]))

    def _check(self, context):
        # Raises rather than returning EventStatus.Failed: in pydrake 1.51 a Failed status returned
        # from a Python publish callback crashed the process (measured); an exception propagates
        # out of Simulator.AdvanceTo as itself.
        from pydrake.systems.framework import EventStatus

        from .errors import SimulationHealthError

        t = context.get_time()
        v = self.get_output_port(0).Eval(context)
        if not np.all(np.isfinite(v)):
            raise SimulationHealthError(f"the plant state is not finite at t = {t:.4f} s")
        if v[3] > self._max_closure:
            raise SimulationHealthError(f"loop-closure error {v[3]:.3g} m at t = {t:.4f} s exceeds "
                                        f"health.max_closure_m = {self._max_closure:g} m")
        if v[4] > self._max_rotation:
            raise SimulationHealthError(f"platform rotation {v[4]:.3g} rad at t = {t:.4f} s exceeds "
                                        f"health.max_rotation_rad = {self._max_rotation:g} rad")
        return EventStatus.Succeeded()


class MeasuredSliders(Diagram):
    """What a real controller sees: slider positions q [m] and velocities q_dot [m/s].

    Input ``plant_state`` (the plant's state for the robot); outputs ``q_measured`` (3) and
    ``q_dot_measured`` (3), the three actuated prismatic joints in order. Built from Drake's
    MatrixGain (a selection matrix) and Demultiplexer, so it costs no Python per evaluation.
    """

    def __init__(self, handles: Puu3Handles):
        super().__init__()
        plant = handles.plant
        nq, nv = plant.num_positions(), plant.num_velocities()
        select = np.zeros((6, nq + nv))
        for k, j in enumerate(handles.slider_joints):
            select[k, j.position_start()] = 1.0
            select[3 + k, nq + j.velocity_start()] = 1.0
        builder = DiagramBuilder()
        gain = builder.AddNamedSystem("select", MatrixGain(select))
        demux = builder.AddNamedSystem("split", Demultiplexer([3, 3]))
        builder.Connect(gain.get_output_port(), demux.get_input_port())
        builder.ExportInput(gain.get_input_port(), "plant_state")
        builder.ExportOutput(demux.get_output_port(0), "q_measured")
        builder.ExportOutput(demux.get_output_port(1), "q_dot_measured")
        builder.BuildInto(self)
