"""``kdhd-drake interactive SCENARIO``: the scenario's robot in real time in the browser (Meshcat on
localhost), its gains on sliders, the target on sliders, buttons to push, reset, record and stop.

One mechanism changes the gains (documented in docs/interactive.md): the controller's ``gains`` input port
(:class:`~kdhd_drake.systems.impedance_controller.ImpedanceController`, ``live_gains``), a vector
[principal stiffnesses..., zeta, psi, law index] that the session sets before each sample; a
change takes effect at the next controller sample, where the controller rebuilds its gains
(:func:`~kdhd_drake.scenario.resolve.controller_gains`, Table 2's rule with the new zeta and psi)
and the session logs it (time, key, value). The order alpha and the memory n shape the filter's
history, so a change of either restarts the controller (:meth:`Session.restart`): a new diagram
from the next sample, the plant's state carried over, the history filled as at a first sample;
**reset** does the same from the start pose. The target (the reference's position, and its
orientation for a robot that turns) and the push (a wrench pulse on the end effector) are set
sample by sample too; a session's log of changes replays as the same run (:func:`replay`).
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..core.impedance import LAWS

PUSH_DURATION_S = 0.2
PUSH_VISIBLE_M = 0.01  # the default push's static deflection: one that shows on the page


def visible_push_N(r, direction_W) -> float:
    """The force along ``direction_W`` [N], to two significant digits, that deflects the robot of the
    resolved scenario ``r`` by PUSH_VISIBLE_M at rest (its static stiffness K_static^-1 F along it)."""
    d = np.asarray(direction_W, dtype=float) / np.linalg.norm(direction_W)
    x = np.linalg.solve(r.static_stiffness(), r.robot.generalized_force(d, np.zeros(3)))
    along = abs(sum(x[j] * d[i - 3] for j, i in enumerate(r.robot.kinematics.task.selection) if i >= 3))
    return float(f"{PUSH_VISIBLE_M / along:.2g}")
RESTART_KEYS = ("controller.alpha", "controller.n")  # structural: a new controller, its history from that sample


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
    changes: list = field(default_factory=list)

    def __post_init__(self):
        self._past = []  # the signals of the runs before a restart (alpha or n changed)
        self.k = 0  # the next sample
        self.wrench_W = np.zeros(6)
        self._push_until = -1.0
        self._build(self.scenario, None)
        self.initial_scenario = self.r.scenario  # (what the log replays from: a restart changes self.r)
        self.start_x = self.r.reference.value(0.0).ravel()
        if self.push_N is None:
            self.push_N = visible_push_N(self.r, self.push_direction_W)
        self.target = self.start_x.copy()
        self._xd_in.GetMutableData().set_value(self.target)

    def _build(self, scenario, plant_state):
        """The diagram and simulator of ``scenario`` at the current sample, the robot at its start
        pose at rest (``plant_state`` None) or at the plant state given; the controller's history
        filled as at a first sample."""
        from pydrake.systems.analysis import Simulator

        from ..core.impedance import TABLE2, table2_ratios
        from ..scenario.diagram import build_diagram
        from ..scenario.resolve import controller_gains, resolve
        from ..scenario.schema import with_changes

        self.r = r = resolve(scenario)
        c = r.scenario.controller
        self.task = r.law.kinematics.task
        self.gain_keys = ([f"controller.k_R[{i}]" for i in range(3)] if self.task.name == "pose" else []) + \
            [f"controller.k_P[{i}]" for i in range(len(c.k_P))] + ["controller.zeta", "controller.psi", "controller.law"]
        if plant_state is None:
            zeta_t2, psi_t2 = table2_ratios(c.law, c.comparison) if c.comparison in TABLE2 else (0.7, 0.8)
            zeta = c.zeta if c.zeta is not None else zeta_t2
            psi = c.psi if c.psi is not None else psi_t2
            self.gains_vector = np.array((list(c.k_R) if self.task.name == "pose" else []) + list(c.k_P) +
                                         [zeta, psi, LAWS.index(c.law)], float)

        def gains_from(v):
            changes = {k: float(x) for k, x in zip(self.gain_keys[:-1], v[:-1])}
            changes.update({"controller.law": LAWS[int(round(v[-1]))], "controller.comparison": ""})
            return controller_gains(with_changes(r.scenario, changes).controller, self.task, r.gains.dc_gain)

        self.handles = build_diagram(r, meshcat=self.meshcat, live_gains=(len(self.gains_vector), gains_from),
                                     live_wrench=lambda t: (self.wrench_W[:3].copy(), self.wrench_W[3:].copy()))
        self.sim = Simulator(self.handles.diagram)
        self.ctx = self.sim.get_mutable_context()
        ctrl_ctx = self.handles.controller.GetMyMutableContextFromRoot(self.ctx)
        self._gains_in = self.handles.controller.GetInputPort("gains").FixValue(ctrl_ctx, self.gains_vector)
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
    def set_gain(self, key: str, value) -> None:
        i = self.gain_keys.index(key)
        v = LAWS.index(value) if key == "controller.law" and isinstance(value, str) else float(value)
        if self.gains_vector[i] != v:
            self.gains_vector = self.gains_vector.copy()
            self.gains_vector[i] = v
            self._gains_in.GetMutableData().set_value(self.gains_vector)
            self.changes.append(Change(self.t, key, LAWS[int(v)] if key == "controller.law" else v))

    def set_target(self, x) -> None:
        x = np.asarray(x, dtype=float)
        if not np.array_equal(x, self.target):
            self.target = x.copy()
            self._xd_in.GetMutableData().set_value(self.target)
            self.changes.append(Change(self.t, "target", self.target.tolist()))

    def restart(self, key: str, value) -> None:
        """A new controller with ``key`` (``controller.alpha`` or ``controller.n``) = ``value``, from
        the next sample: the filter's history starts there (as at a first sample); the plant goes on
        from where it is. Logged like a gain."""
        from ..scenario.schema import with_changes

        if key not in RESTART_KEYS:
            raise KeyError(f"{key!r}: a restart changes one of {RESTART_KEYS}")
        value = int(round(value)) if key == "controller.n" else float(value)
        field_name = key.split(".")[1]
        if getattr(self.r.scenario.controller, field_name) == value:
            return
        self._past.append(self._segment(include_current_sample=True))
        state = self.handles.robot.plant.GetPositionsAndVelocities(self.plant_ctx).copy()
        self._build(with_changes(self.r.scenario, {key: value}), state)
        self.changes.append(Change(self.t, key, value))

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
        """The logged signals so far (row k: sample k), as `simulate` aligns them, across restarts."""
        out = self._segment()
        if self._past:
            out = {k: np.concatenate([p[k] for p in self._past] + [v]) for k, v in out.items()}
        return out

    def _segment(self, include_current_sample: bool = False) -> dict:
        """The signals of the current diagram (since the start or the last restart).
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
        out["plant_state"] = logs["state"].data().T[:len(out["t"])]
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
        from ..scenario.schema import dump_scenario

        return {"scenario": dump_scenario(self.initial_scenario), "duration_s": self.t,
                "changes": [{"t": c.t, "key": c.key, "value": c.value} for c in self.changes]}


def replay(session_log: dict) -> Session:
    """Run a session's log again: the same scenario, each change at its sample. Returns the session."""
    from ..scenario.schema import load_scenario_text

    s = Session(load_scenario_text(session_log["scenario"], source="session"))
    changes = sorted(session_log["changes"], key=lambda c: c["t"])

    def apply_due():  # before each sample, the changes taken at it
        while changes and changes[0]["t"] <= s.t + 1e-12:
            c = changes.pop(0)
            if c["key"] == "target":
                s.set_target(c["value"])
            elif c["key"] == "wrench_W":
                s._set_wrench(np.asarray(c["value"], dtype=float))
            elif c["key"] in RESTART_KEYS:
                s.restart(c["key"], c["value"])
            elif c["key"] == "reset":
                s.reset()
            else:
                s.set_gain(c["key"], c["value"])

    s.advance(session_log["duration_s"], poll=apply_due)
    return s


LAW_SLIDER = "law 0/1/2"
PUSH_SLIDER = "push force [N]"
PUSH_AXIS_SLIDER = "push axis 0/1/2"
ALPHA_SLIDER, N_SLIDER = "controller.alpha", "controller.n"
E_P_SHOWN, TAU_SHOWN, E_R_SHOWN = "now: |e_p| [mm]", "now: max |tau|", "now: |e_R| mrad"
# What the short slider labels mean (Meshcat's labels are about 15 characters wide): read-only lines.
LEGEND = ("law: 0 KD, 1 KDHD, 2 KDHDc", "push axis: 0 x, 1 y, 2 z (W)", "alpha, n: a change restarts")
SHOW_EVERY_S = 0.1  # how often the page's numbers and the wrench arrow are redrawn (wall clock)
RECORD_SECONDS = 10.0  # record: the signals and the Meshcat recording of the last this many seconds


class MeshcatControls:
    """The Meshcat page's controls for a session, the numbers first (so that they are in view at
    900 px): the status line and the current error and effort, the buttons push / reset / record /
    stop, the push's size and axis, the gains and a law switch, alpha and n (a change restarts the
    controller, said on the page), the target's position (and orientation for a robot that turns);
    the external wrench as an arrow (contact forces: Drake's ContactVisualizer); the achieved
    real-time factor shown by Meshcat. The camera looks at the robot (:func:`frame_the_robot`)."""

    def __init__(self, session: Session, meshcat, out: Path, record_s: float = RECORD_SECONDS):
        self.s, self.m, self.out, self.record_s = session, meshcat, Path(out), float(record_s)
        s = session
        self.status = None
        self.say("running")
        # Numbers on the page: sliders the program sets (Meshcat has no text element).
        self.shown = [E_P_SHOWN, TAU_SHOWN] + ([E_R_SHOWN] if s.task.name == "pose" else [])
        for name in self.shown:
            self.m.AddSlider(name, 0.0, 1e4, 1e-3, 0.0)
        for name in ("push", "reset", "record", "stop"):
            self.m.AddButton(name)
        self.clicks = {name: 0 for name in ("push", "reset", "record", "stop")}
        self.m.AddSlider(PUSH_SLIDER, -5.0 * abs(s.push_N), 5.0 * abs(s.push_N), 0.5, float(s.push_N))
        axis0 = int(np.argmax(np.abs(s.push_direction_W)))
        self.m.AddSlider(PUSH_AXIS_SLIDER, 0, 2, 1, axis0)
        for key, v in zip(s.gain_keys[:-3], s.gains_vector[:-3]):
            self.m.AddSlider(key, 0.1 * v, 5.0 * v, max(v * 1e-3, 1e-3), v)
        self.m.AddSlider("controller.zeta", 0.0, 2.0, 0.01, s.gains_vector[-3])
        self.m.AddSlider("controller.psi", 0.0, 4.0, 0.01, s.gains_vector[-2])
        self.m.AddSlider(LAW_SLIDER, 0, 2, 1, s.gains_vector[-1])
        c = s.r.scenario.controller
        self.m.AddSlider(ALPHA_SLIDER, 0.05, 1.95, 0.05, c.alpha)
        self.m.AddSlider(N_SLIDER, 1, 200, 1, c.n)
        self.restart_sliders = {"controller.alpha": ALPHA_SLIDER, "controller.n": N_SLIDER}
        # The target: position [m], and orientation (roll, pitch, yaw [deg] of R_WT) or yaw [deg].
        self.targets = [f"target {a} [m]" for a in "xyz"]
        for name, v in zip(self.targets, self._position(s.start_x)):
            self.m.AddSlider(name, v - 0.05, v + 0.05, 0.0005, v)
        self.turns = []
        if s.task.name == "pose":
            self.turns = [f"{a} [deg]" for a in ("roll", "pitch", "yaw")]
        elif s.task.name == "schoenflies":
            self.turns = ["yaw [deg]"]
        for name, v in zip(self.turns, self._angles_deg(s.start_x)):
            self.m.AddSlider(name, v - 45.0, v + 45.0, 0.5, v)
        for line in LEGEND:
            self.m.AddButton(line)
        frame_the_robot(s)
        self.read = self._slider_values()
        self.stopped = False
        self._shown_at = -math.inf

    # the target's coordinates on the sliders ---------------------------------------------------
    def _position(self, x):
        return x[4:7] if self.s.task.name == "pose" else x[:3]

    def _angles_deg(self, x):
        if self.s.task.name == "pose":
            from pydrake.common.eigen_geometry import Quaternion
            from pydrake.math import RollPitchYaw

            return np.degrees(RollPitchYaw(Quaternion(x[:4] / np.linalg.norm(x[:4]))).vector())
        if self.s.task.name == "schoenflies":
            return [math.degrees(x[3])]
        return []

    def _target_from(self, p, angles_deg):
        x = self.s.target.copy()
        if self.s.task.name == "pose":
            from pydrake.math import RollPitchYaw

            quat = RollPitchYaw(np.radians(angles_deg)).ToQuaternion().wxyz()
            x[:4] = quat if np.dot(quat, x[:4]) >= 0 else -quat  # the hemisphere of the current target
            x[4:7] = p
        else:
            x[:3] = p
            if self.s.task.name == "schoenflies":
                x[3] = math.radians(angles_deg[0])
        return x

    def _slider_values(self):
        return {n: self.m.GetSliderValue(n) for n in self.m.GetSliderNames() if not n.startswith("now:")}

    def say(self, text: str) -> None:
        """A line of text on the page (a button's label: Meshcat has no text element)."""
        if self.status is not None:
            self.m.DeleteButton(self.status)
        self.status = f"status: {text}"
        self.m.AddButton(self.status)

    # each sample --------------------------------------------------------------------------------
    def poll(self) -> None:
        """Apply what changed on the page since the last poll (each change logged by the session)."""
        s, m = self.s, self.m
        now = self._slider_values()
        changed = {n for n, v in now.items() if self.read.get(n) != v}
        self.read = now
        for key in s.gain_keys[:-1]:
            if key in changed:
                s.set_gain(key, now[key])
        if LAW_SLIDER in changed:
            s.set_gain("controller.law", LAWS[int(round(now[LAW_SLIDER]))])
        for key, name in self.restart_sliders.items():
            if name in changed:
                s.restart(key, round(now[name], 6))  # (the page's slider steps leave round-off: 0.7000000000000001)
                c = s.r.scenario.controller
                self.say(f"controller restarted at t = {s.t:.2f} s: alpha = {c.alpha:g}, n = {c.n} (history from here)")
        if changed & set(self.targets + self.turns):
            s.set_target(self._target_from([now[n] for n in self.targets], [now[n] for n in self.turns]))
        if changed & {PUSH_SLIDER, PUSH_AXIS_SLIDER}:  # the next push: its size [N] (its sign: along or against) and axis
            s.push_N = now[PUSH_SLIDER]
            s.push_direction_W = tuple(np.eye(3)[int(round(now[PUSH_AXIS_SLIDER]))])
        for name in self.clicks:
            n = m.GetButtonClicks(name)
            if n > self.clicks[name]:
                self.clicks[name] = n
                getattr(self, f"on_{name}")()
        if time.perf_counter() - self._shown_at >= SHOW_EVERY_S:
            self.show()

    def show(self) -> None:
        """The current error and effort as numbers, and the external wrench as an arrow at its point."""
        self._shown_at = time.perf_counter()
        now = self.s.now()
        e = now["e"]
        e_p = e[3:] if self.s.task.name == "pose" else e[:3]
        self.m.SetSliderValue(E_P_SHOWN, float(np.linalg.norm(e_p) * 1e3))
        self.m.SetSliderValue(TAU_SHOWN, float(np.max(np.abs(now["tau"]))))
        if self.s.task.name == "pose":
            self.m.SetSliderValue(E_R_SHOWN, float(np.linalg.norm(e[:3]) * 1e3))
        draw_arrow(self.m, "/kdhd/external_wrench", now["p_W"], now["wrench_W"][:3], 0.3 / max(abs(self.s.push_N), 1e-9))

    def on_push(self):
        self.s.push()

    def on_reset(self):
        self.s.reset()
        for name, v in zip(self.targets, self._position(self.s.start_x)):
            self.m.SetSliderValue(name, v)
        for name, v in zip(self.turns, self._angles_deg(self.s.start_x)):
            self.m.SetSliderValue(name, v)
        self.read = self._slider_values()  # (the target is the start already)
        self.say(f"reset at t = {self.s.t:.2f} s: start pose, history cleared")

    def on_record(self):
        """session.json (the whole session, to replay), and of the last ``record_s`` seconds
        signals.csv and recording.html (a Meshcat recording that plays offline)."""
        from .animation import record_states
        from .outputs import atomic_write_text, ensure_writable_dir, write_signals_csv

        out = ensure_writable_dir(self.out)
        atomic_write_text(out / "session.json", json.dumps(self.s.log(), indent=1))
        sig = self.s.signals()
        if len(sig["t"]):
            last = {k: v[sig["t"] >= sig["t"][-1] - self.record_s - 1e-9] for k, v in sig.items()}
            write_signals_csv(out / "signals.csv", self.s.r, last)
            record_states(out / "recording.html", {"robot": (self.s.r, last["t"], last["plant_state"])})
        self.say(f"recorded {out} (the last {self.record_s:g} s) at t = {self.s.t:.2f} s")

    def on_stop(self):
        self.stopped = True
        self.say("stopped")


def frame_the_robot(session, meshcat=None) -> None:
    """Point Meshcat's camera at the robot as it stands: at the centre of its bodies' origins, from
    the front right and a little above, at 1.1 times their extent (at least 0.3 m)."""
    from pydrake.multibody.tree import BodyIndex

    meshcat = meshcat or session.meshcat
    plant, ctx = session.handles.robot.plant, session.plant_ctx
    points = np.array([plant.EvalBodyPoseInWorld(ctx, plant.get_body(BodyIndex(i))).translation()
                       for i in range(1, plant.num_bodies())])
    centre = 0.5 * (points.min(axis=0) + points.max(axis=0))
    size = max(float(np.max(points.max(axis=0) - points.min(axis=0))), 0.3)
    view = np.array([0.5, -0.8, 0.3])
    meshcat.SetCameraPose(centre + 1.1 * size * view / np.linalg.norm(view), centre)


def draw_arrow(meshcat, path: str, p_W, F_W, meters_per_newton: float, rgba=(0.85, 0.1, 0.75, 1.0)) -> None:
    """An arrow from ``p_W`` along the force ``F_W`` [N], ``meters_per_newton`` long per newton
    (hidden when F is zero)."""
    from pydrake.geometry import Cylinder, Rgba
    from pydrake.math import RigidTransform, RotationMatrix

    F = np.asarray(F_W, dtype=float)
    length = float(np.linalg.norm(F)) * meters_per_newton
    if length < 1e-6:
        meshcat.SetProperty(path, "visible", False)
        return
    # (the object one level below the transformed path: Meshcat's cylinder carries its own rotation)
    meshcat.SetObject(f"{path}/shaft/cylinder", Cylinder(0.006, length), Rgba(*rgba))
    meshcat.SetTransform(f"{path}/shaft", RigidTransform([0.0, 0.0, length / 2]))
    meshcat.SetTransform(path, RigidTransform(RotationMatrix.MakeFromOneVector(F, 2), np.asarray(p_W, dtype=float)))
    meshcat.SetProperty(path, "visible", True)


def run_interactive(scenario, port=None, out="interactive_out", duration: float = math.inf, progress=True,
                    record_s: float = RECORD_SECONDS) -> Session:
    """Serve the session on Meshcat (localhost only) until **stop** (or ``duration``); what
    **record** writes is written at the end too."""
    from pydrake.geometry import Meshcat, MeshcatParams

    from ..core.errors import ConfigError

    if not (isinstance(record_s, (int, float)) and math.isfinite(record_s) and record_s > 0):
        raise ConfigError("--record-seconds", record_s, "a number of seconds > 0")

    params = MeshcatParams(host="localhost")
    if port:
        params.port = int(port)
    meshcat = Meshcat(params)
    session = Session(scenario, meshcat=meshcat)
    controls = MeshcatControls(session, meshcat, out, record_s)
    if progress:
        print(f"kdhd-drake interactive: open {meshcat.web_url()}, then 'Open Controls' at its top right "
              "(stop with the page's stop button or Ctrl-C)", flush=True)
    try:
        while not controls.stopped and session.t < duration:
            session.advance(0.1, realtime=True, poll=controls.poll)
    finally:
        controls.on_record()
    return session
