"""``kdhd-drake interactive SCENARIO``: the scenario's robot in real time in the browser (Meshcat on
localhost), its gains on sliders, the target on sliders, buttons to push, reset, record and stop.

One mechanism changes the gains (documented in docs/interactive.md): the controller's ``gains`` input port
(:class:`~kdhd_drake.systems.impedance_controller.ImpedanceController`, ``live_gains``), abstract-valued,
carrying an ImpedanceGains that the session computes from the control values [principal
stiffnesses..., zeta, psi, law] (:meth:`Session.gains_of`: Table 2's rule with the new zeta and psi)
and sets when one changes; the controller takes it at its next sample, and the session logs the
change (time, key, value). Nothing calls back from the controller into the session. The order alpha
and the memory n go the same way (:meth:`Session.set_order`): the controller keeps its history,
the GL filters reading the same past errors with the new weights (n up to the session's N_MAX);
**reset** starts a new controller from the start pose. The target (the reference's position, and its
orientation for a robot that turns) and the push (a wrench pulse on the end effector) are set
sample by sample too; a session's log of changes replays as the same run (:func:`replay`).
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

import numpy as np

from ..core.impedance import LAWS
from .session import N_MAX, PUSH_DURATION_S, Session, replay  # noqa: F401  (the page drives a Session)

LAW_SLIDER = "law " + "/".join(str(i) for i in range(len(LAWS)))  # ("law 0/1/2")
PUSH_SLIDER = "push force [N]"
PUSH_AXIS_SLIDER = "push axis 0/1/2"
ALPHA_SLIDER, N_SLIDER = "controller.alpha", "controller.n"
E_P_SHOWN, E_R_SHOWN = "now: |e_p| [mm]", "now: |e_R| mrad"


def tau_shown(units) -> str:
    """The page's largest-effort line (now, over the joints) with its unit(s): N (prismatic joints),
    N m (revolute), or both (the label short enough for Meshcat's ~15 characters)."""
    return f"max |tau| [{', '.join(dict.fromkeys(units))}]"
# What the short slider labels mean (Meshcat's labels are about 15 characters wide): read-only lines.
LEGEND = ("law: " + ", ".join(f"{i} {law}" for i, law in enumerate(LAWS)), "push axis: 0 x, 1 y, 2 z (W)", "alpha, n: the history kept")
SHOW_EVERY_S = 0.1  # how often the page's numbers and the wrench arrow are redrawn (wall clock)
RECORD_SECONDS = 10.0  # record: the signals and the Meshcat recording of the last this many seconds


class MeshcatControls:
    """The Meshcat page's controls for a session, the numbers first (so that they are in view at
    900 px): the status line and the current error and effort, the buttons push / reset / record /
    stop, the push's size and axis, the gains and a law switch, alpha and n (the history kept, said
    on the page), the target's position (and orientation for a robot that turns); the external
    wrench as an arrow (contact forces: Drake's ContactVisualizer); the achieved
    real-time factor shown by Meshcat. The camera looks at the robot (:func:`frame_the_robot`)."""

    def __init__(self, session: Session, meshcat, out: Path, record_s: float = RECORD_SECONDS):
        self.s, self.m, self.out, self.record_s = session, meshcat, Path(out), float(record_s)
        s = session
        self.status = None
        self.say("running")
        # Numbers on the page: sliders the program sets (Meshcat has no text element).
        self.tau_shown = tau_shown(u for _, u in s.r.robot.signal_spec()["tau"])
        self.shown = [E_P_SHOWN, self.tau_shown] + ([E_R_SHOWN] if s.task.full_pose else [])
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
        self.m.AddSlider(LAW_SLIDER, 0, len(LAWS) - 1, 1, s.gains_vector[-1])
        c = s.r.scenario.controller
        self.m.AddSlider(ALPHA_SLIDER, 0.05, 1.95, 0.05, c.alpha)
        self.m.AddSlider(N_SLIDER, 1, N_MAX, 1, c.n)
        self.order_sliders = {"controller.alpha": ALPHA_SLIDER, "controller.n": N_SLIDER}
        # The target: position [m], and orientation (roll, pitch, yaw [deg] of R_WT) or yaw [deg].
        self.targets = [f"target {a} [m]" for a in "xyz"]
        for name, v in zip(self.targets, self._position(s.start_x)):
            self.m.AddSlider(name, v - 0.05, v + 0.05, 0.0005, v)
        self.turns = []
        if s.task.full_pose:
            self.turns = [f"{a} [deg]" for a in ("roll", "pitch", "yaw")]
        elif s.task.yaw:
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
        return self.s.task.position(x)

    def _angles_deg(self, x):
        if self.s.task.full_pose:
            from pydrake.common.eigen_geometry import Quaternion
            from pydrake.math import RollPitchYaw

            return np.degrees(RollPitchYaw(Quaternion(x[:4] / np.linalg.norm(x[:4]))).vector())
        if self.s.task.yaw:
            return [math.degrees(x[3])]
        return []

    def _target_from(self, p, angles_deg):
        x = self.s.target.copy()
        if self.s.task.full_pose:
            from pydrake.math import RollPitchYaw

            quat = RollPitchYaw(np.radians(angles_deg)).ToQuaternion().wxyz()
            x[:4] = quat if np.dot(quat, x[:4]) >= 0 else -quat  # the hemisphere of the current target
            x[4:7] = p
        else:
            x[:3] = p
            if self.s.task.yaw:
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
        for key, name in self.order_sliders.items():
            if name in changed:
                s.set_order(key, round(now[name], 6))  # (the page's slider steps leave round-off: 0.7000000000000001)
                self.say(f"at t = {s.t:.2f} s: alpha = {s.order['controller.alpha']:g}, n = {s.order['controller.n']} "
                         "(the history kept)")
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
        e_p = self.s.task.translation_error(e)
        self.m.SetSliderValue(E_P_SHOWN, float(np.linalg.norm(e_p) * 1e3))
        self.m.SetSliderValue(self.tau_shown, float(np.max(np.abs(now["tau"]))))
        if self.s.task.full_pose:
            self.m.SetSliderValue(E_R_SHOWN, float(np.linalg.norm(self.s.task.rotation_error(e)) * 1e3))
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
                    record_s: float = RECORD_SECONDS, transition_s: float | None = None) -> Session:
    """Serve the session on Meshcat (localhost only) until **stop** (or ``duration``); what
    **record** writes is written at the end too. ``transition_s``: each change on a slider blended
    in over it (None: the session's TRANSITION_S)."""
    from pydrake.geometry import Meshcat, MeshcatParams

    from ..core.errors import ConfigError

    if not (isinstance(record_s, (int, float)) and math.isfinite(record_s) and record_s > 0):
        raise ConfigError("--record-seconds", record_s, "a number of seconds > 0")

    params = MeshcatParams(host="localhost")
    if port:
        params.port = int(port)
    try:
        meshcat = Meshcat(params)
    except RuntimeError as err:  # (Meshcat's words: "failed to open a websocket port")
        raise ConfigError("--port", port, f"a free port on localhost ({err}: the port is in use; another --port, or none "
                                          "for the first free from 7000)" if port else f"a free port from 7000 on ({err})") from err
    session = Session(scenario, meshcat=meshcat, **({} if transition_s is None else {"transition_s": transition_s}))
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
