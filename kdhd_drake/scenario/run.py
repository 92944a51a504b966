"""Run a scenario and return its logged signals (:class:`Signals`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator

from ..core.errors import KdhdError, SimulationHealthError
from .diagram import DiagramHandles, build_diagram, split_diagnostics
from .resolve import ResolvedScenario, resolve
from .schema import Scenario

# Signals set by updates at t_k (the controller's; its "diagnostics" port stacks the five below,
# and the wrench); q and the state come from the plant at t_k.
# Logged from a discrete state updated at each sample: a logger at t_k sees sample k - 1's, so the
# row of sample k is the next one.
CONTROLLER_SIGNALS = ("tau", "diagnostics", "wrench", "tau_ext_hat", "F_hat", "F_sensor", "F_sensor_W", "force", "energy")
FORCE_SIGNALS = ("tau_ext_hat", "F_hat", "F_sensor", "F_sensor_W", "force", "energy")


@dataclass(eq=False)
class Signals:
    """Logged signals of one run, sampled at t_k = k Ts, W frame, SI units.

    ``sig[name]`` is an array (samples x components); ``spec`` gives names and units. Row k holds
    the plant at t_k and what the controller computed from the measurement at t_k (x_d, x, e,
    e^(1), e^(alpha), and tau, the effort held on [t_k, t_{k+1})). The robot's validation signals
    (for the 3-PUU: xp, closure, rotation) are computed from ``plant_state`` when first read.
    """

    t: np.ndarray
    data: dict
    scenario: Scenario
    plant_state: np.ndarray  # the plant's full state at each sample (positions then velocities)
    _resolved: Optional[ResolvedScenario] = None
    # The robot's inertia in the external coordinates at the start pose, from the run's own plant
    # (Robot.inertia_at; None where the robot gives none): the linear analysis of the run's loop.
    start_inertia: Optional[np.ndarray] = None

    @property
    def resolved(self) -> ResolvedScenario:
        """The run's resolved scenario (resolved again, without the workspace check, after unpickling)."""
        if self._resolved is None:
            self._resolved = resolve(self.scenario, check_reference=False)
        return self._resolved

    def __getstate__(self):
        # The resolved scenario holds Drake objects (a serial robot's plant): a pickled run, e.g.
        # from a worker process, carries the scenario and resolves it again where it is read.
        state = self.__dict__.copy()
        state["_resolved"] = None
        return state

    def __getitem__(self, name) -> np.ndarray:
        if name not in self.data:
            extra = self.resolved.robot.validation_signals(self.plant_state)
            if name not in extra:
                raise KeyError(f"no signal {name!r}; this run has {sorted(self.spec)}")
            self.data.update(extra)
        return self.data[name]

    @property
    def spec(self) -> dict:
        """{signal: [(component, unit), ...]} of this run's robot; with a sensor or actuator model
        also ``q_used`` (the joint positions the law used) and ``tau_cmd`` (the commanded effort;
        ``tau`` is the applied one)."""
        spec = self.resolved.robot.signal_spec()
        if self.resolved.hardware:
            spec["q_used"], spec["tau_cmd"] = spec["q"], spec["tau"]
        if self.resolved.contact is not None:
            spec.update(Fc=[(c, "N") for c in "xyz"], nc=[(c, "") for c in "xyz"], penetration=[("", "m")],
                        in_contact=[("", "")])
        s = self.scenario
        if s.observer is not None:
            spec["tau_ext_hat"] = spec["tau"]
            spec["F_hat"] = spec["F"]
        if s.force_sensor is not None:
            spec["F_sensor"] = [(c, "N m") for c in ("wx", "wy", "wz")] + [(c, "N") for c in ("vx", "vy", "vz")]
            spec["F_sensor_W"] = [(c, "N") for c in "xyz"]
        if s.force is not None:
            spec["force"] = [("measured", "N"), ("setpoint", "N"), ("offset", "m")]
        if s.passivity is not None:
            spec["energy"] = [("into_controller", "J"), ("passivity_damping", "N s/m or N m s/rad")]
        spec.update(schedule_spec(self.resolved))
        return spec

    @property
    def joint_units(self):
        """(position unit, effort unit) per joint for a serial robot, else None."""
        return getattr(self.resolved.robot, "joint_units", None)

    def columns(self) -> tuple[list[str], np.ndarray]:
        """(header, table) with one row per sample: t_s then f"{name}_{component}_{unit}"."""
        names = ["t_s"]
        cols = [self.t[:, None]]
        for name, comps in self.spec.items():
            names += [column_name(name, c, unit, self.scenario.controller.alpha) for c, unit in comps]
            cols.append(self[name].reshape(len(self.t), -1))
        return names, np.hstack(cols)


def schedule_spec(r, live: bool = False) -> dict:
    """{signal: [(component, unit), ...]} of a resolved scenario's gain schedule (or its ``live``
    gains): ``gains_applied`` (the diagonals of K, D, HD in force at each sample), and ``tank``
    with an energy tank."""
    s = r.scenario
    if not s.schedule and not live:
        return {}
    comps = r.robot.kinematics.task.error_components
    spec = {"gains_applied": [(f"{m}_{c}", "") for m in ("K", "D", "HD") for c in comps]}
    if s.passivity is not None and s.passivity.tank is not None:
        spec["tank"] = [("energy", "J"), ("blend", ""), ("change", "")]
    return spec


def column_name(name: str, component: str, unit: str, alpha: float) -> str:
    """A signal's column in signals.csv: f"{name}_{component}_{unit}", the order alpha written into
    the unit, "/" as "_per_", no spaces."""
    u = unit.replace("^alpha", f"{alpha:g}").replace("/", "_per_").replace(" ", "_")
    return "_".join(part for part in (name, component, u) if part)


def _log(logger, context):
    log = logger.FindLog(context)
    return np.array(log.sample_times()), np.array(log.data()).T  # (copies: diagram.controller_signals)


def make_simulator(handles: DiagramHandles) -> Simulator:
    """A Simulator of a built scenario diagram, with the scenario's SimulatorConfig applied (Drake's
    ApplySimulatorConfig; CENIC for a continuous plant) and the robot at its start pose, at rest."""
    r = handles.resolved
    simulator = Simulator(handles.diagram)
    ApplySimulatorConfig(r.scenario.simulator_config, simulator)
    plant_context = handles.robot.plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    r.robot.set_start(handles.robot, plant_context, r.reference.value(0.0).ravel())
    if r.contact is not None:
        _check_clear_at_start(handles, plant_context)
    return simulator


def _check_clear_at_start(handles: DiagramHandles, plant_context) -> None:
    """A ConfigError if an object already overlaps the tool at the start."""
    from ..core.errors import ConfigError

    g, plant = handles.robot.contact_geometry, handles.robot.plant
    query = plant.get_geometry_query_input_port().Eval(plant_context)
    for pair in query.ComputePointPairPenetration():
        if g.tool in (pair.id_A, pair.id_B):
            other = pair.id_B if pair.id_A == g.tool else pair.id_A
            if other in g.objects:
                i = g.objects.index(other)
                raise ConfigError(f"environment[{i}]", handles.resolved.scenario.environment[i].name,
                                  f"an object clear of the tool at the start (they overlap by {pair.depth * 1e3:.3g} mm)")


def simulate(scenario, handles: DiagramHandles | None = None) -> Signals:
    """Run ``scenario`` (a Scenario or ResolvedScenario) from its start pose at rest; return its
    signals from 0 to its end time.

    Raises SimulationHealthError if the robot's health observer stops the run.
    """
    handles = handles or build_diagram(scenario)
    r = handles.resolved
    simulator = make_simulator(handles)
    context = simulator.get_mutable_context()
    Ts, n = r.Ts, r.n_samples
    simulator.Initialize()
    try:
        # One sample more, so that the controller's sample of the end time is logged (at the next
        # sample); the half sample keeps that publish inside the run whatever the round-off.
        simulator.AdvanceTo(r.end_time + 1.5 * Ts)
    except SimulationHealthError as err:  # a health check of ours: the run's name, the check's words
        raise SimulationHealthError(f"scenario {r.scenario.name!r}: {err}") from err
    except KdhdError:
        raise
    except RuntimeError as err:  # Drake's own refusal to go on (a solver that failed, a NaN): unhealthy
        raise SimulationHealthError(f"scenario {r.scenario.name!r}: Drake stopped the simulation at "
                                    f"t = {context.get_time():.4f} s: {err}") from err
    logs = {k: _log(lg, context) for k, lg in handles.loggers.items()}
    # A logger's publish at t_k runs before the updates at t_k: the plant's state logged at t_k is
    # q(t_k), and what the controller and the wrench source set at t_k is logged at t_{k+1}.
    rows = lambda k: logs[k][1][(1 if k in CONTROLLER_SIGNALS else 0):][:n]  # noqa: E731
    data = {"tau": rows("tau"), "q": rows("q")}
    kin = r.law.kinematics
    data.update(split_diagnostics(rows("diagnostics"), kin))  # xd, x, e, edot, efrac, q_used, tau_cmd
    if "contact" in logs:  # from the plant's state at t_k, like q
        c = rows("contact")
        data.update(Fc=c[:, :3], nc=c[:, 3:6], penetration=c[:, 6], in_contact=c[:, 7])
    data.update({k: rows(k) for k in FORCE_SIGNALS if k in logs})
    for k in ("gains_applied", "tank"):  # (from the time or the tank's state: row k, the gains of sample k)
        if k in logs:
            data[k] = rows(k)
    # The applied wrench in the task coordinates (force, and the torque of a rotational coordinate), W frame.
    w = rows("wrench")  # (F_W, torque_W) per row
    data["F"] = kin.task.select(np.hstack([w[:, 3:], w[:, :3]]).T).T  # [torque; force] = [w; v] order
    assert all(len(v) == n for v in data.values()), {k: len(v) for k, v in data.items()}
    return Signals(t=logs["q"][0][:n], data=data, scenario=r.scenario, plant_state=rows("state"), _resolved=r,
                   start_inertia=r.robot.inertia_at(r.reference.value(0.0).ravel(), handles.robot))
