"""Scenarios as data: dataclasses loadable from YAML with ``pydrake.common.yaml.yaml_load_typed`` (the files: :mod:`.files`).

Every field is SI; vectors are in the world frame W (``_W``) or the principal frame P (``_P``).
Drake's own configs are fields as in Drake's ``hardware_sim`` example: ``plant_config``
(MultibodyPlantConfig: the plant's step and solver), ``simulator_config`` (SimulatorConfig) and
``visualization`` (VisualizationConfig, used when a Meshcat is given).
"""


import copyreg
from dataclasses import dataclass
from typing import Optional

from pydrake.geometry import Rgba
from pydrake.multibody.plant import MultibodyPlantConfig
from pydrake.systems.analysis import SimulatorConfig
from pydrake.visualization import VisualizationConfig

from ..core.fields import documented
from ..robots.contact_geometry import EnvironmentObject, ToolConfig
from ..robots.puu3 import Puu3, default_plant_config
from ..robots.variants import RobotVariant
from .drivers import DriverVariant

TRAJECTORY_KINDS = ("trapezoid", "constant", "piecewise_linear")


def _drake_config(cls, values: dict):
    return cls(**values)


def _reduce_drake_config(config):
    """Pickle Drake's config structs by their fields (pydrake's are not picklable), so that a
    Scenario can go to a worker process."""
    return _drake_config, (type(config), {f.name: getattr(config, f.name) for f in type(config).__fields__})


def _rgba(values):
    return Rgba(*values)


for _cls in (MultibodyPlantConfig, SimulatorConfig, VisualizationConfig):
    copyreg.pickle(_cls, _reduce_drake_config)
copyreg.pickle(Rgba, lambda c: (_rgba, (tuple(c.rgba),)))


@dataclass
class DiscretizationConfig:
    """How s^alpha is discretised (:mod:`kdhd_drake.core.discretizations`)."""

    kind: str = documented("gl", doc=(
        "How s^alpha is discretised: `gl` (truncated Grünwald–Letnikov with controller.n + 1 terms, the paper's), `gl_long` (the same sum "
        "in a ring buffer, n up to 10^4), `oustaloup` (Oustaloup over band_rad_s, order N: 2N + 1 zero-pole pairs, Tustin), `cfe_tustin` or"
        " `cfe_al_alaoui` (continued-fraction expansion of that operator)."))
    band_rad_s: list[float] = documented(factory=lambda: [0.1, 300.0], unit="rad/s", doc="Oustaloup's band [w_b, w_h].")
    order: int = documented(3, doc="The order N of Oustaloup's approximation, or of the continued-fraction expansion.")


@dataclass
class ControllerConfig:
    """The impedance controller: law, gains (eqs. 8, 9, 11, 17, 21, 22) and fractional filter.

    With four external coordinates (x, y, z, yaw) ``k_P`` has four values and ``R_WP`` acts on the
    translational block. A full pose (``robot: !Serial {coordinates: pose}``) has 6 x 6 gains, block-diagonal in
    Drake's [w; v] order: the rotational block from ``k_R`` in R_WR, the translational from ``k_P`` in R_WP.
    """

    law: str = documented("KDHD", doc=(
        "The impedance law: `KD` (stiffness and damping, eq. 6), `KDHD` (with the half-order derivative damping, eq. 10) or `KDHDc` (KDHD "
        "with the stiffness compensated so that the static stiffness is K, eq. 24)."))
    orientation_error: str = documented("rotation_vector", doc=(
        "For a full pose: `rotation_vector` (log(R_d R^T), the default) or `quaternion` (the vector part of its quaternion, sin(theta/2) k;"
        " half the stiffness at small angles)."))
    Ts: float = documented(0.005, unit="s", doc="The controller's sample time.")
    computation_delay: float = documented(0.0, unit="s", doc=(
        "A delay in [0, Ts), a multiple of the plant step, between a sample and the moment its effort reaches the plant."))
    n: int = documented(10, unit="samples", doc="The fractional filter's memory: eq. 2 with n + 1 terms (samples for gl_long).")
    alpha: float = documented(0.5, doc="The order of the fractional derivative, in (0, 2); the paper's half-order is 0.5.")
    discretization: DiscretizationConfig = documented(factory=DiscretizationConfig, doc=(
        "How s^alpha is discretised (a section; truncated GL by default)."))
    implementation: str = documented("compiled", doc=(
        "How the law runs: `compiled` (one C++ call per sample, the default; `make install` builds it) or `python` (the Python law, "
        "its readable specification; the same numbers to round-off)."))
    derivative: str = documented("backward_difference", doc=(
        "The velocity of the damping term: `backward_difference` (from the error history) or `measured_velocity`."))
    history_start: str = documented("first_sample", doc=(
        "The fractional filter's history before the first sample: `first_sample` (filled with it) or `zeros`."))
    actuation_delay_samples: int = documented(0, unit="samples", doc="Whole samples of extra delay between a sample and its effort.")
    k_P: list[float] = documented(factory=lambda: [1e3, 1e3, 1e3], unit="N/m", doc=(
        "Principal stiffnesses in the frame P, one per translation (and a fourth for the yaw of Schoenflies motion, in N m/rad)."))
    R_WP: list[list[float]] = documented(factory=list, doc=(
        "The principal frame P as a 3 x 3 rotation (rows: the P axes in W, eq. 8); empty: a rotation of principal_rotation_z_deg about z."))
    principal_rotation_z_deg: float = documented(0.0, unit="deg", doc=(
        "The principal frame's rotation about z_W when R_WP is empty (the paper's eq. 25 form)."))
    mass: float = documented(5.0, unit="kg", doc="The m of the tuning rule (eqs. 17, 21, 22), one for every axis.")
    mass_P: list[float] = documented(factory=list, unit="kg", doc=(
        "The m of the tuning rule per principal axis (kg m^2 for the yaw of Schoenflies motion); empty: mass on each."))
    auto_mass: bool = documented(False, doc=(
        "Take the m of the tuning rule per principal axis from the robot's task-space inertia at the start pose, "
        "the diagonal of R Lambda R^T (Lambda = (J M^-1 J^T)^-1 for an arm, V^T M V for a parallel robot): the run writes "
        "the values it used into mass_P (and inertia_R for a full pose) of its dumped scenario, and how far Lambda is "
        "from diagonal in the principal frames into its metrics."))
    damping_design: str = documented("principal", doc=(
        "How d and hd follow from zeta and psi: `principal`, axis by axis from each principal axis's m (eqs. 17, 21, 22); "
        "`modal`, mode by mode of the mass-spring Lambda x'' + K x = 0 (D = Phi^-T diag(2 zeta sqrt(lam_i)) Phi^-1, HD alike), "
        "Lambda the robot's whole task-space inertia with auto_mass (else the masses' diagonal, which gives the principal "
        "design): every mode damped as the rule says where Lambda couples the principal axes."))
    comparison: str = documented("I", doc=(
        "A Table 2 comparison (`I`, `II`, `III`) that sets the damping ratios zeta and psi; empty: zeta and psi, or explicit d_P and hd_P."))
    zeta: Optional[float] = documented(None, doc=(
        "The integer-order damping ratio of the tuning rule, d = 2 zeta sqrt(k m) (eq. 17), when comparison is empty."))
    psi: Optional[float] = documented(None, doc=(
        "The fractional damping ratio of the tuning rule, hd = psi k^(1 - alpha/2) m^(alpha/2) (eqs. 21, 22), when comparison is empty."))
    d_P: list[float] = documented(factory=list, unit="N s/m", doc="Explicit principal dampings, one per principal axis (instead of the tuning rule).")
    hd_P: list[float] = documented(factory=list, unit="N s^alpha/m", doc=(
        "Explicit principal half-derivative dampings, one per principal axis (instead of the tuning rule)."))
    k_R: list[float] = documented(factory=list, unit="N m/rad", doc="For a full pose: the three rotational principal stiffnesses in the frame R.")
    R_WR: list[list[float]] = documented(factory=list, doc=(
        "For a full pose: the rotational principal frame R as a 3 x 3 rotation (rows: its axes in W); empty: W."))
    inertia_R: list[float] = documented(factory=list, unit="kg m^2", doc="For a full pose: the m of the tuning rule per rotational principal axis.")
    d_R: list[float] = documented(factory=list, unit="N m s/rad", doc="For a full pose: explicit rotational dampings, one per R axis.")
    hd_R: list[float] = documented(factory=list, unit="N m s^alpha/rad", doc=(
        "For a full pose: explicit rotational half-derivative dampings, one per R axis."))


@dataclass
class TrajectoryConfig:
    """The reference x_d(t) of the platform origin (or the tool point), W frame; for a full pose also
    the tool frame's orientation, turned by slerp (Drake's PiecewiseQuaternionSlerp) at a constant rate."""

    kind: str = documented("trapezoid", doc=(
        "The reference x_d(t): `trapezoid` (case study A's four phases: out by displacement_W in t_ramp, hold t_stop, back in t_ramp, hold "
        "t_stop), `constant` (stays at start_W) or `piecewise_linear` (through positions_W at times)."))
    start_W: list[float] = documented(factory=lambda: [0.0, 0.0, -0.35], unit="m", doc=(
        "The start position of the platform origin (or the tool point), W frame (a fourth value, the yaw in rad, for Schoenflies motion)."))
    displacement_W: list[float] = documented(factory=lambda: [0.1, 0.1, 0.1], unit="m", doc="The trapezoid's displacement from start_W, W frame.")
    t_ramp: float = documented(0.5, unit="s", doc="The trapezoid's ramp time, out and back.")
    t_stop: float = documented(3.0, unit="s", doc="The trapezoid's hold time, after each ramp.")
    times: list[float] = documented(factory=list, unit="s", doc="piecewise_linear: the times of positions_W (the first 0).")
    positions_W: list[list[float]] = documented(factory=list, unit="m", doc="piecewise_linear: one position per time, W frame.")
    start_rpy_deg: list[float] = documented(factory=lambda: [0.0, 0.0, 0.0], unit="deg", doc=(
        "For a full pose: the start orientation of the tool frame in W, as roll, pitch, yaw (Drake's RollPitchYaw)."))
    displacement_rpy_deg: list[float] = documented(factory=lambda: [0.0, 0.0, 0.0], unit="deg", doc=(
        "For a full pose, trapezoid: the far orientation is RPY(start_rpy_deg + this); between key orientations the reference turns by "
        "slerp."))
    rpy_deg: list[list[float]] = documented(factory=list, unit="deg", doc=(
        "For a full pose, piecewise_linear: one roll-pitch-yaw per time; empty: the start's throughout."))


@dataclass
class WrenchConfig:
    """The external wrench on the platform origin (the end effector, or another ``body``): a step,
    plus a sine or a chirp sampled every controller period Ts and held."""

    body: str = documented("", doc=(
        "The body to push, by its name in the model (e.g. an arm's elbow link); empty: the end effector (the platform origin)."))
    point_B: list[float] = documented(factory=lambda: [0.0, 0.0, 0.0], unit="m", doc="The point of body that is pushed, in that body's frame.")
    force_W: list[float] = documented(factory=lambda: [0.0, 0.0, 0.0], unit="N", doc="The step force from t_start, W frame.")
    torque_W: list[float] = documented(factory=lambda: [0.0, 0.0, 0.0], unit="N m", doc="The step torque from t_start, W frame.")
    t_start: float = documented(0.0, unit="s", doc="When the step wrench starts.")
    sine_amplitude_W: list[float] = documented(factory=lambda: [0.0, 0.0, 0.0], unit="N", doc=(
        "With sine_frequency_hz > 0: the amplitude of a sinusoidal force (sampled every Ts and held), W frame."))
    sine_frequency_hz: float = documented(0.0, unit="Hz", doc="The sinusoidal force's frequency (0: none), below the controller's Nyquist frequency.")
    chirp_to_hz: float = documented(0.0, unit="Hz", doc="A chirp from sine_frequency_hz to this frequency over the run (0: a plain sine).")


@dataclass
class SensorsConfig:
    """What the controller sees of the joint positions (all off by default: the true q)."""

    resolution: list[float] = documented(factory=list, unit="m or rad", doc=(
        "Encoder resolution per actuated joint, one value for all or one per joint (rad per count for a revolute joint); empty: ideal."))
    noise_sigma: list[float] = documented(factory=list, unit="m or rad", doc=(
        "Standard deviation of white noise on each measured joint position (rad for a revolute joint); empty: none."))
    seed: int = documented(0, doc="The seed of the noise's random numbers.")
    filter_time_constant_s: float = documented(0.0, unit="s", doc=(
        "A first-order low-pass filter on the measured q (0: none); noise is added, then counts taken, then the filter applied."))


@dataclass
class ActuatorsConfig:
    """The motors' limits (none by default; a limit must be > 0)."""

    force_limit: list[float] = documented(factory=list, unit="N or N m", doc=(
        "|tau_i| <= limit, one value for all or one per joint (N m for a revolute joint); empty: no limit. The logged tau is the applied "
        "effort, tau_cmd the commanded one."))
    slew_rate_limit: list[float] = documented(factory=list, unit="N/s or N m/s", doc=(
        "The largest change of tau_i per second, one value for all or one per joint (N m/s for a revolute joint); empty: no limit."))


@dataclass
class FrictionConfig:
    """Friction in the joints (none by default). Drake's joints have viscous damping only, so Coulomb
    friction is a regularised force from Drake primitives (C++, no Python)."""

    actuated_viscous: list[float] = documented(factory=list, unit="N s/m", doc=(
        "Viscous damping of each actuated joint, through Drake's joint damping (implicit in SAP); N m s/rad for a revolute joint."))
    passive_viscous: float = documented(0.0, unit="N m s/rad", doc="Viscous damping of every unactuated joint (the 3-PUU's universal joints).")
    actuated_coulomb: list[float] = documented(factory=list, unit="N", doc=(
        "Coulomb friction of each actuated joint, a regularised force -F_c sat(q_dot / coulomb_velocity) added to the actuation (N m for a "
        "revolute joint)."))
    coulomb_velocity: float = documented(1e-3, unit="m/s", doc=(
        "The Coulomb friction's regularisation velocity v_s; explicit in the plant step, which needs F_c/v_s below about m/h."))


@dataclass
class HealthConfig:
    """Thresholds that stop an unhealthy simulation, checked every ``check_period`` seconds."""

    max_closure_m: float = documented(1e-4, unit="m", doc=(
        "3-PUU and Stewart platform: the largest loop-closure error before the run is stopped (100x what a healthy run shows)."))
    max_rotation_rad: float = documented(1e-3, unit="rad", doc=(
        "3-PUU: the largest platform rotation before the run is stopped (300x what a healthy run shows)."))
    check_period: float = documented(0.025, unit="s", doc="How often the health checks run (a non-finite state always stops the run).")
    joint_limit_margin_rad: float = documented(0.0, unit="rad", doc="Serial robots: stop when a joint comes within this of a position limit.")
    min_singular_value: float = documented(0.01, doc=(
        "Serial robots: stop when the Jacobian's smallest singular value falls below this (rows in m/rad and 1)."))
    max_orientation_error_rad: float = documented(2.8, unit="rad", doc=(
        "Full pose: stop when the orientation error exceeds this (the error flips at pi, where the restoring torque reverses)."))


@dataclass
class GainChange:
    """A change of the controller's gains while it runs, blended in over ``transition_s`` from the
    gains in force (:mod:`kdhd_drake.core.schedule`); a key left empty keeps its value."""

    t: float = documented(1.0, unit="s", doc="When the change starts.")
    transition_s: float = documented(0.5, unit="s", doc=(
        "How long the blend takes (a quintic from the gains in force to the new ones, matrix by matrix: K stays positive definite)."))
    k_P: list[float] = documented(factory=list, unit="N/m", doc="New principal stiffnesses (the controller's k_P); empty: unchanged.")
    k_R: list[float] = documented(factory=list, unit="N m/rad", doc="New rotational principal stiffnesses (a full pose); empty: unchanged.")
    zeta: Optional[float] = documented(None, doc="A new damping ratio of the tuning rule (eq. 17); null: unchanged.")
    psi: Optional[float] = documented(None, doc="A new fractional damping ratio of the tuning rule (eqs. 21, 22); null: unchanged.")
    alpha: Optional[float] = documented(None, doc=(
        "A new order of the fractional damper, the history kept (GL: blended over the transition; IIR: from its start, the "
        "filter at its steady state for the newest error); null: unchanged."))
    n: Optional[int] = documented(None, doc=(
        "A new GL memory, the history kept (the controller keeps the largest n of the schedule); null: unchanged."))


@dataclass
class EnergyTankConfig:
    """The energy tank of the gain schedule (Ferraguti et al. 2013): it takes the energy the damping
    D dissipates and pays for each stiffness change, e^T dK e / 2; a change it cannot pay for waits
    (logged as ``tank``: the energy and the blend's progress). The fractional damper's power, not of
    one sign at each instant, is not counted in."""

    initial_J: float = documented(0.05, unit="J", doc="The energy in the tank at the start.")
    min_J: float = documented(0.005, unit="J", doc="The least the tank may hold (a stiffness change waits rather than go below).")
    max_J: float = documented(1.0, unit="J", doc="The most it holds (what the damping dissipates beyond is let go).")


@dataclass
class PassivityConfig:
    """The time-domain passivity observer on the controller's port (the energy that has flowed into
    the controller, logged as ``energy``), and its passivity controller (Hannaford and Ryu 2002)."""

    controller: bool = documented(False, doc=(
        "Add the passivity controller: a joint damping alpha that dissipates, over the next sample, the energy the observer "
        "finds the controller has given (E < 0)."))
    tank: Optional[EnergyTankConfig] = documented(None, doc=(
        "An energy tank through which the schedule's stiffness changes go (a section, or null: none; needs a schedule)."))


@dataclass
class ObserverConfig:
    """The generalised-momentum observer of the external joint torque (serial robots): its estimate
    and the wrench at the tool it gives are logged (``tau_ext_hat``, ``F_hat``) and can feed the force loop."""

    gain: float = documented(50.0, unit="1/s", doc=(
        "K_O: the estimate follows the external torque as 1 - exp(-K_O t); larger is faster and passes more of the model's errors."))
    damping: float = documented(1e-3, doc=(
        "The damping of the wrench's inverse (J M^-1 J^T + damping^2 I) near a singularity."))


@dataclass
class ForceSensorConfig:
    """A force-torque sensor at a weld between the last link and the tool (Drake's reaction forces):
    the wrench the arm applies on the tool, in the sensor frame (the weld's child frame), logged as ``F_sensor``."""

    joint: str = documented("panda_tool_joint", doc="The weld joint (by its name in the model) whose reaction wrench is the reading.")
    bias: list[float] = documented(factory=lambda: [0.0] * 6, unit="N m, N", doc="A constant offset added to the reading, [torque; force].")
    noise_sigma: list[float] = documented(factory=lambda: [0.0] * 6, unit="N m, N", doc=(
        "The standard deviation of white noise on each of the reading's six components."))
    filter_time_constant_s: float = documented(0.0, unit="s", doc="A first-order low-pass filter on the reading (0: none).")
    seed: int = documented(0, doc="The seed of the sensor's noise.")


@dataclass
class ForceConfig:
    """Force tracking along one direction on top of the impedance: an outer loop that moves the
    reference along ``direction_W`` from the force error (a PI whose integral has order ``order``),
    the other directions left to the impedance."""

    direction_W: list[float] = documented(factory=lambda: [0.0, 0.0, -1.0], doc=(
        "The direction along which the robot pushes (W frame, normalised); the force tracked is the force along it."))
    setpoint: float = documented(10.0, unit="N", doc="The force wanted along the direction.")
    source: str = documented("contact", doc=(
        "Where the measured force comes from: `sensor` (the force_sensor section's reading), `observer` (the observer "
        "section's estimate) or `contact` (the plant's contact force on the tool: an ideal sensor, any robot)."))
    kp: float = documented(0.0, unit="m/N", doc="The proportional gain: the reference's offset per newton of force error.")
    ki: float = documented(1e-3, unit="m/(N s^lambda)", doc="The integral gain, on the integral of order `order` of the force error.")
    order: float = documented(1.0, doc="The integral's order lambda in (0, 1] (1: an ordinary integral; GL weights of order -lambda).")
    max_speed: float = documented(0.02, unit="m/s", doc=(
        "The largest speed of the reference's offset: contact lost, the tool approaches no faster."))
    max_offset: float = documented(0.05, unit="m", doc="The largest offset of the reference along the direction.")
    memory: int = documented(0, unit="samples", doc="The fractional integral's memory; 0: the whole run.")
    t_start: float = documented(0.0, unit="s", doc="When the loop starts (before, the reference is the trajectory's).")


@dataclass
class Scenario:
    """One simulation: the robot, its plant, the controller, the reference, the wrench, and the
    checks of a run. Each field is documented where it is declared (the site's scenario keys page
    is generated from these declarations)."""

    name: str = documented("scenario", doc="The scenario's name, in file names and plots.")
    robot: RobotVariant = documented(factory=Puu3, doc=(
        "The robot, a variant chosen by its YAML tag: `!Puu3` (the paper's parallel robot, the default), `!Serial` (an SDF or "
        "URDF model) or `!Stewart` (the Gough–Stewart platform); only the chosen robot's keys are written."))
    driver: Optional[DriverVariant] = documented(None, doc=(
        "The driver, a variant: `!IiwaDriver` (lcmt_iiwa_*, any robot) or `!PandaDriver` (lcmt_panda_*, as the Franka "
        "driver) for `kdhd-drake robot` / `controller` on the bus, `!LibfrankaDriver` for `kdhd-drake franka` (a Franka "
        "through libfranka); null: the Panda's bus driver for the Panda model, the iiwa's otherwise. "
        "The command line's --messages, --channel-prefix, --gravity-by, --command-expiry and --lockstep-wait override it."))
    gravity: bool = documented(False, doc=(
        "g = 9.81 m/s^2 along -z_W in the plant, compensated by the controller's tau_g (the paper's case studies run without it)."))
    plant_config: MultibodyPlantConfig = documented(factory=default_plant_config, doc=(
        "Drake's MultibodyPlantConfig: the plant's step (0 for a continuous plant under CENIC) and its discrete solver."))
    simulator_config: SimulatorConfig = documented(factory=SimulatorConfig, doc="Drake's SimulatorConfig: the integrator of a continuous plant.")
    visualization: VisualizationConfig = documented(factory=VisualizationConfig, doc="Drake's VisualizationConfig, used when a Meshcat is given.")
    controller: ControllerConfig = documented(factory=ControllerConfig, doc="The impedance controller: law, gains and fractional filter (a section).")
    trajectory: TrajectoryConfig = documented(factory=TrajectoryConfig, doc="The reference x_d(t) (a section).")
    wrench: WrenchConfig = documented(factory=WrenchConfig, doc="The external wrench (a section).")
    sensors: SensorsConfig = documented(factory=SensorsConfig, doc="What the controller sees of the joint positions (a section; ideal by default).")
    actuators: ActuatorsConfig = documented(factory=ActuatorsConfig, doc="The motors' limits (a section; none by default).")
    friction: FrictionConfig = documented(factory=FrictionConfig, doc="Friction in the joints (a section; none by default).")
    tool: ToolConfig = documented(factory=ToolConfig, doc="A geometry on the end effector, for contact (a section; none by default).")
    environment: list[EnvironmentObject] = documented(factory=list, doc="Objects welded to the world, in contact with the tool (a list of sections).")
    health: HealthConfig = documented(factory=HealthConfig, doc="The thresholds that stop an unhealthy simulation (a section).")
    schedule: list[GainChange] = documented(factory=list, doc=(
        "Changes of the gains while the controller runs, each blended in without a bump (a list of sections, in time order)."))
    passivity: Optional[PassivityConfig] = documented(None, doc=(
        "The passivity observer on the controller's port, and optionally its passivity controller (a section, or null: none)."))
    observer: Optional[ObserverConfig] = documented(None, doc=(
        "The momentum observer of the external joint torque (serial robots; a section, or null: none)."))
    force_sensor: Optional[ForceSensorConfig] = documented(None, doc="A force-torque sensor before the tool (a section, or null: none).")
    force: Optional[ForceConfig] = documented(None, doc="Force tracking along a direction on top of the impedance (a section, or null: none).")
    duration: float = documented(0.0, unit="s", doc="The simulated time; 0: the trajectory's own length (3 s for constant).")

    @property
    def end_time(self) -> float:
        if self.duration > 0:
            return float(self.duration)
        tr = self.trajectory
        if tr.kind == "trapezoid":
            return 2.0 * (tr.t_ramp + tr.t_stop)
        if tr.kind == "piecewise_linear" and tr.times:
            return float(tr.times[-1])
        return 3.0
