"""A live run of one scenario (:class:`Session`): its diagram and simulator, the values the
controls set (gains, order and memory through the controller's gains port, the target, a push, a reset),
each change logged at the sample it takes effect, and :func:`replay` of a session's log. The page
that drives a session is :mod:`kdhd_drake.app.interactive`."""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from .live_gains import ORDER_KEYS, LiveGains

PUSH_DURATION_S = 0.2
TRANSITION_S = 0.2  # a live change of the gains is blended in over this (core.schedule's quintic, as a schedule's)
PUSH_VISIBLE_M = 0.01  # the default push's static deflection: one that shows on the page


def visible_push_N(r, direction_W) -> float:
    """The force along ``direction_W`` [N], to two significant digits, that deflects the robot of the
    resolved scenario ``r`` by PUSH_VISIBLE_M at rest (its static stiffness K_static^-1 F along it)."""
    d = np.asarray(direction_W, dtype=float) / np.linalg.norm(direction_W)
    x = np.linalg.solve(r.static_stiffness(), r.robot.generalized_force(d, np.zeros(3)))
    along_W = r.robot.kinematics.task.translation_error(x)  # the deflection's translation, W frame
    along = abs(float(np.dot(along_W, d[:len(along_W)])))
    return float(f"{PUSH_VISIBLE_M / along:.2g}")
N_MAX = 200  # the largest memory n a session takes (its GL history keeps N_MAX + 1 samples)


@dataclass
class Change:
    t: float
    key: str
    value: object


@dataclass(eq=False)
class Session:
    """A live run of one scenario: its diagram and simulator, the values the controls set, and
    the log of every change, taken at the sample of time ``t``."""

    scenario: object
    meshcat: object = None
    push_N: float = None  # None: the force that moves the robot PUSH_VISIBLE_M along the push at rest
    push_direction_W: tuple = (1.0, 0.0, 0.0)
    transition_s: float = TRANSITION_S  # each change of the gains, order or memory blended in over it (0: at once)
    changes: list = field(default_factory=list)

    def __post_init__(self):
        self._past = []  # the signals of the runs before a reset
        self.k = 0  # the next sample
        self.wrench_W = np.zeros(6)
        self._push_until = -1.0
        self._build(self.scenario, None)
        self.initial_scenario = self.r.scenario  # (what the log replays from)
        self.start_x = self.r.reference.value(0.0).ravel()
        if self.push_N is None:
            self.push_N = visible_push_N(self.r, self.push_direction_W)
        self.target = self.start_x.copy()
        self._xd_in.GetMutableData().set_value(self.target)

    def _build(self, scenario, plant_state):
        """The diagram and simulator of ``scenario`` at the current sample, the robot at its start
        pose at rest (``plant_state`` None) or at the plant state given; the controller's history
        filled as at a first sample."""
        from pydrake.common.value import AbstractValue
        from pydrake.systems.analysis import Simulator

        from ..scenario.diagram import build_diagram
        from ..scenario.resolve import resolve

        self.r = r = resolve(scenario, min_history=N_MAX)
        self.task = r.law.kinematics.task
        self.live = LiveGains(r, self.transition_s, N_MAX)  # (a reset: the scenario's gains again)
        self.handles = build_diagram(r, meshcat=self.meshcat, live_gains=True,
                                     live_wrench=lambda t: (self.wrench_W[:3].copy(), self.wrench_W[3:].copy()))
        self.sim = Simulator(self.handles.diagram)
        self.ctx = self.sim.get_mutable_context()
        ctrl_ctx = self.handles.controller.GetMyMutableContextFromRoot(self.ctx)
        self._port_gains = self.live.applied
        self._gains_in = self.handles.controller.GetInputPort("gains").FixValue(ctrl_ctx, AbstractValue.Make(self._port_gains))
        target = getattr(self, "target", r.reference.value(0.0).ravel())
        self._xd_in = self.handles.controller.GetInputPort("x_desired").FixValue(ctrl_ctx, target)
        plant = self.handles.robot.plant
        self.plant_ctx = plant.GetMyMutableContextFromRoot(self.ctx)
        if plant_state is None:
            r.robot.set_start(self.handles.robot, self.plant_ctx, r.reference.value(0.0).ravel())
        else:
            plant.SetPositionsAndVelocities(self.plant_ctx, plant_state)
        if self.k > 0:
            self.ctx.SetTime(self.t - 1e-6 * r.Ts)  # just before the sample: it is the new controller's first
        self.sim.Initialize()
        self.wrench_body, self.p_BoBq_B = r.robot.wrench_point(self.handles.robot, r.scenario.wrench.body,
                                                               r.scenario.wrench.point_B)

    @property
    def t(self) -> float:
        return self.k * self.r.Ts

    # What the controls do (each logged, taken at the next sample) ----------------------------
    @property
    def gain_keys(self) -> list:
        """The control values' keys: the principal stiffnesses, zeta, psi and law (then alpha and n: ORDER_KEYS)."""
        return self.live.gain_keys

    @property
    def gains_vector(self) -> np.ndarray:
        return self.live.values

    @property
    def order(self) -> dict:
        return self.live.order

    def gains_of(self, v):
        """The controller's gains for the control values ``v`` (stiffnesses, zeta, psi, law), by
        Table 2's rule as the scenario's, with the scenario's filter's DC gain (KDHDc)."""
        return self.live.gains_of(v)

    def set_gain(self, key: str, value) -> None:
        """A control value (``controller.k_P[i]``, ``zeta``, ``psi``, ``law``, ``alpha``, ``n``):
        blended in over ``transition_s`` from the next sample (:class:`~.live_gains.LiveGains`), the
        controller's history kept; logged."""
        if self.live.set(key, value, self.t):
            self.changes.append(Change(self.t, key, self.live.value(key)))

    def set_target(self, x) -> None:
        x = np.asarray(x, dtype=float)
        if not np.array_equal(x, self.target):
            self.target = x.copy()
            self._xd_in.GetMutableData().set_value(self.target)
            self.changes.append(Change(self.t, "target", self.target.tolist()))

    def set_order(self, key: str, value) -> None:
        """The order (``controller.alpha``) or the GL memory (``controller.n``, up to N_MAX), as a
        gain: the GL filters read the same past errors with the new weights; an IIR one starts at its
        steady state for the newest error."""
        if key not in ORDER_KEYS:
            raise KeyError(f"{key!r}: one of {ORDER_KEYS}")
        self.set_gain(key, value)

    def reset(self) -> None:
        """Back to the start: the robot at its start pose at rest, the target there, the controller's
        history cleared (a new controller from the next sample), no wrench. Logged."""
        self._past.append(self._segment(include_current_sample=True))
        self.target = self.start_x.copy()
        self.wrench_W, self._push_until = np.zeros(6), -1.0
        self._build(self.r.scenario, None)
        self.changes.append(Change(self.t, "reset", None))

    def push(self, force_N=None, direction_W=None, duration_s: float = PUSH_DURATION_S) -> None:
        """A wrench pulse on the end effector: ``force_N`` along ``direction_W`` for ``duration_s``
        (the page's push: PUSH_DURATION_S), from the next sample on."""
        d = np.asarray(direction_W if direction_W is not None else self.push_direction_W, dtype=float)
        F = (self.push_N if force_N is None else float(force_N)) * d / np.linalg.norm(d)
        self._set_wrench(np.concatenate([F, np.zeros(3)]))
        self._push_until = self.t + duration_s

    def _set_wrench(self, w) -> None:
        if not np.array_equal(w, self.wrench_W):
            self.wrench_W = np.asarray(w, dtype=float).copy()
            self.changes.append(Change(self.t, "wrench_W", self.wrench_W.tolist()))

    def advance(self, seconds: float, realtime: bool = False, poll=None) -> None:
        """Run ``seconds`` of simulated time, sample by sample (``poll()`` before each: the GUI)."""
        t_wall0, t0 = time.perf_counter(), self.t
        for _ in range(int(round(seconds / self.r.Ts))):
            if poll is not None:
                poll()
            g = self.live.at(self.t)  # (the blend's gains at this sample, or those in force)
            if g is not self._port_gains:
                self._port_gains = g
                self._gains_in.GetMutableData().set_value(g)
            if self._push_until >= 0 and self.t >= self._push_until - 1e-12:
                self._set_wrench(np.zeros(6))
                self._push_until = -1.0
            self.sim.AdvanceTo(self.t + 0.5 * self.r.Ts)  # the sample at t_k
            self.k += 1
            if realtime:
                lag = t_wall0 + (self.t - t0) - time.perf_counter()
                if lag > 0:
                    time.sleep(lag)

    def signals(self) -> dict:
        """The logged signals so far (row k: sample k), as `simulate` aligns them, across resets."""
        out = self._segment()
        if self._past:
            out = {k: np.concatenate([p[k] for p in self._past] + [v]) for k, v in out.items()}
        return out

    def _segment(self, include_current_sample: bool = False) -> dict:
        """The signals of the current diagram (since the start or the last reset).
        ``include_current_sample``: also the last sample taken, whose controller signals the
        loggers record only at the next sample (read from the controller's outputs, which come
        from its state)."""
        from ..scenario.diagram import controller_signals

        logs = {k: lg.FindLog(self.ctx) for k, lg in self.handles.loggers.items()}
        current = None
        if include_current_sample:
            ctrl = self.handles.controller
            cctx = ctrl.GetMyContextFromRoot(self.ctx)
            current = (ctrl.GetOutputPort("diagnostics").Eval(cctx), ctrl.GetOutputPort("actuation").Eval(cctx))
        out = controller_signals(logs, self.r.law.kinematics, current)
        out["plant_state"] = np.array(logs["state"].data()).T[:len(out["t"])]  # (a copy: diagram.controller_signals)
        return out

    def now(self) -> dict:
        """What the page shows: the current error, effort, and the external wrench and where it acts."""
        from ..scenario.diagram import split_diagnostics

        ctrl = self.handles.controller
        cctx = ctrl.GetMyContextFromRoot(self.ctx)
        e = split_diagnostics(ctrl.GetOutputPort("diagnostics").Eval(cctx)[None], self.r.law.kinematics)["e"][0]
        X_WB = self.handles.robot.plant.EvalBodyPoseInWorld(self.plant_ctx, self.wrench_body)
        return {"e": e, "tau": ctrl.GetOutputPort("actuation").Eval(cctx), "wrench_W": self.wrench_W.copy(),
                "p_W": X_WB.multiply(np.asarray(self.p_BoBq_B, dtype=float))}

    def log(self) -> dict:
        """The session as data: its scenario (as YAML) and every change (time, key, value)."""
        from ..scenario.files import dump_scenario

        return {"scenario": dump_scenario(self.initial_scenario), "duration_s": self.t, "transition_s": self.transition_s,
                "changes": [{"t": c.t, "key": c.key, "value": c.value} for c in self.changes]}


def replay(session_log: dict) -> Session:
    """Run a session's log again: the same scenario, each change at its sample. Returns the session."""
    from ..scenario.files import load_scenario_text

    s = Session(load_scenario_text(session_log["scenario"], source="session"), transition_s=session_log.get("transition_s", 0.0))
    changes = sorted(session_log["changes"], key=lambda c: c["t"])

    def apply_due():  # before each sample, the changes taken at it
        while changes and changes[0]["t"] <= s.t + 1e-12:
            c = changes.pop(0)
            if c["key"] == "target":
                s.set_target(c["value"])
            elif c["key"] == "wrench_W":
                s._set_wrench(np.asarray(c["value"], dtype=float))
            elif c["key"] in ORDER_KEYS:
                s.set_order(c["key"], c["value"])
            elif c["key"] == "reset":
                s.reset()
            else:
                s.set_gain(c["key"], c["value"])

    s.advance(session_log["duration_s"], poll=apply_due)
    return s
