"""Scenarios as data: dataclasses loadable from YAML with ``pydrake.common.yaml.yaml_load_typed``.

Every field is SI; vectors are in the world frame W (``_W``) or the principal frame P (``_P``).
"""


import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional


from .errors import ConfigError


class ScenarioFileError(ConfigError):
    """A scenario file whose YAML does not fit the Scenario schema (unknown key, wrong type)."""

    def __init__(self, source: str, reason: str):
        super().__init__("scenario", source, "YAML keys and types of the Scenario schema")
        self.reason = reason
        self.args = (f"scenario {source}: {reason} (see the Scenario dataclasses in kdhd_drake/scenario.py)",)

    def __str__(self):
        return self.args[0]
from .plant import PlantConfig

TRAJECTORY_KINDS = ("trapezoid", "constant", "piecewise_linear")


@dataclass
class ControllerConfig:
    """The impedance controller: law, gains and fractional filter.

    Gains: principal stiffnesses ``k_P`` [N/m] in the frame P given by ``R_WP`` (rows: the P axes in
    W; eq. 8) or, if ``R_WP`` is empty, by a rotation of ``principal_rotation_z_deg`` about z (the
    paper's eq. 25 form). Dampings from a Table 2 ``comparison`` ("I", "II", "III"), else from
    ``zeta``/``psi``, else explicit ``d_P`` [N s/m] / ``hd_P`` [N s^(1/2)/m]; ``mass`` [kg] is the m of
    eqs. 17, 21, 22, or ``mass_P`` one per principal axis (kg m^2 for the yaw of Schoenflies motion).
    With four external coordinates (x, y, z, yaw) ``k_P`` has four values (the last in N m/rad) and
    a 3 x 3 ``R_WP`` (or the z rotation) acts on the translational block.
    """

    law: str = "KDHD"
    Ts: float = 0.005
    n: int = 10
    alpha: float = 0.5
    derivative: str = "backward_difference"
    history_start: str = "first_sample"
    actuation_delay_samples: int = 0
    k_P: list[float] = field(default_factory=lambda: [1e3, 1e3, 1e3])
    R_WP: list[list[float]] = field(default_factory=list)
    principal_rotation_z_deg: float = 0.0
    mass: float = 5.0
    mass_P: list[float] = field(default_factory=list)
    comparison: str = "I"
    zeta: Optional[float] = None
    psi: Optional[float] = None
    d_P: list[float] = field(default_factory=list)
    hd_P: list[float] = field(default_factory=list)


@dataclass
class TrajectoryConfig:
    """The reference x_d(t) of the platform origin (or end-effector), W frame [m] (and yaw [rad]).

    ``trapezoid``: the four phases of case study A from ``start_W`` by ``displacement_W`` in
    ``t_ramp`` [s], hold ``t_stop`` [s], back in ``t_ramp``, hold ``t_stop``. ``constant``: stays at
    ``start_W``. ``piecewise_linear``: through ``positions_W`` at ``times`` (first time 0).
    """

    kind: str = "trapezoid"
    start_W: list[float] = field(default_factory=lambda: [0.0, 0.0, -0.35])
    displacement_W: list[float] = field(default_factory=lambda: [0.1, 0.1, 0.1])
    t_ramp: float = 0.5
    t_stop: float = 3.0
    times: list[float] = field(default_factory=list)
    positions_W: list[list[float]] = field(default_factory=list)


@dataclass
class WrenchConfig:
    """External wrench on the platform origin, W frame: a step at ``t_start`` [s]."""

    force_W: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    torque_W: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    t_start: float = 0.0


@dataclass
class HealthConfig:
    """Thresholds that stop an unhealthy simulation, checked every ``check_period`` seconds:
    a non-finite state, a loop-closure error above ``max_closure_m`` [m], or a platform rotation
    above ``max_rotation_rad`` [rad]. The defaults are 100x and 300x what a healthy run shows."""

    max_closure_m: float = 1e-4
    max_rotation_rad: float = 1e-3
    check_period: float = 0.025


@dataclass
class SerialRobotConfig:
    """A serial robot from an SDFormat model (used when ``Scenario.robot`` is ``"serial"``).

    model: the SDF file, relative to the package's models/ folder or absolute.
    end_effector_frame: the frame whose origin is x (and whose z rotation is the yaw).
    coordinates: "translation" (x, y, z) or "schoenflies" (x, y, z, yaw about z_W).
    q_guess: joint positions to start the inverse kinematics of the start pose from.
    """

    model: str = "scara.sdf"
    end_effector_frame: str = "tool_frame"
    coordinates: str = "schoenflies"
    q_guess: list[float] = field(default_factory=list)


@dataclass
class Scenario:
    """One simulation. ``duration`` [s]: 0 means the trajectory's own length (3 s for constant)."""

    name: str = "scenario"
    robot: str = "puu3"  # "puu3" (the paper's parallel robot) or "serial" (see ``serial``)
    serial: SerialRobotConfig = field(default_factory=SerialRobotConfig)
    plant: PlantConfig = field(default_factory=PlantConfig)
    controller: ControllerConfig = field(default_factory=ControllerConfig)
    trajectory: TrajectoryConfig = field(default_factory=TrajectoryConfig)
    wrench: WrenchConfig = field(default_factory=WrenchConfig)
    health: HealthConfig = field(default_factory=HealthConfig)
    duration: float = 0.0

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


def _walk_numbers(obj, prefix=""):
    """Yield (dotted name, value) for every number in a nested dataclass/list structure."""
    if dataclasses.is_dataclass(obj):
        for f in dataclasses.fields(obj):
            yield from _walk_numbers(getattr(obj, f.name), f"{prefix}{f.name}" if not prefix else f"{prefix}.{f.name}")
    elif isinstance(obj, (list, tuple)):
        for i, v in enumerate(obj):
            yield from _walk_numbers(v, f"{prefix}[{i}]")
    elif isinstance(obj, (int, float)) and not isinstance(obj, bool):
        yield prefix, obj


def check_finite(scenario: Scenario) -> None:
    """Raise ConfigError naming the first NaN or infinity anywhere in the scenario."""
    for name, value in _walk_numbers(scenario):
        if isinstance(value, float) and not math.isfinite(value):
            raise ConfigError(name, value, "a finite number")


def load_scenario(path) -> Scenario:
    """Load a Scenario from a YAML file; unknown keys and wrong types raise ConfigError."""

    path = Path(path)
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise ConfigError("scenario file", str(path), "an existing, readable YAML file") from None
    except (OSError, UnicodeDecodeError) as err:
        raise ConfigError("scenario file", str(path), f"a readable YAML file ({err})") from None
    return load_scenario_text(text, source=str(path))


def load_scenario_text(text: str, source: str = "<string>") -> Scenario:
    from pydrake.common.yaml import yaml_load_typed

    try:
        scenario = yaml_load_typed(schema=Scenario, data=text)
    except Exception as err:  # yaml_load_typed raises RuntimeError / TypeError / ValueError naming the key
        msg = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
        raise ScenarioFileError(source, msg) from None
    check_finite(scenario)
    return scenario
