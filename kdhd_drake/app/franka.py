"""``kdhd-drake franka``: the scenario's controller in libfranka's own torque loop (libfranka
0.21.3, in the pylibfranka wheel: ``pip install 'kdhd-drake[franka]'``).

Each cycle of the robot's 1 kHz loop (``ActiveControl.readOnce`` / ``writeOnce``): the compiled
law at the sample of the robot's own clock (``RobotState.time``), from its measured ``q`` and
``dq``, gravity left to the robot (the law without tau_g: the FCI adds it), the command's rate
limited as libfranka's ``limitRate`` does (from the robot's last command ``tau_J_d``; counted when
it bites), then sent. A reflex (libfranka's ControlException) is logged with its error names; with
``automatic_error_recovery`` the program recovers and starts a new motion from where the arm is,
else it stops. Ctrl-C ends the motion (``motion_finished``) and writes what was logged.

Two loops run that cycle (``driver.loop``): ``cpp`` (the default), a C++ thread of
``kdhd_drake_native._franka`` linking the wheel's libfranka, with nothing of the interpreter
between the robot's read and our command (libpyfranka's reason: a GC or GIL pause over 1 ms
trips a reflex on a real arm); and ``python``, pylibfranka's bindings in this interpreter (the
collector off while it runs), the cpp loop's specification. benchmarks/franka_loop.py measures
both side by side.

A real arm starts where it is: the reference and the null-space posture start at the measured
pose (the scenario's trajectory is moved there, its shape kept), and a reference faster than the
driver's ``max_reference_speed`` (a step) is refused before the robot moves.
"""

from __future__ import annotations

import gc
import json
import time

import numpy as np

from ..core.compiled import CompiledLaw
from ..core.errors import ConfigError, WorkspaceError
from ..core.fci import DELTA_T, limit_rate
from ..scenario.drivers import LibfrankaDriver
from ..scenario.files import with_changes

REALTIME = ("enforce", "ignore")
LOOPS = ("cpp", "python")  # driver.loop: the C++ loop thread, or pylibfranka's readOnce/writeOnce in Python


def franka_module():
    """``pylibfranka``, or a ConfigError that says how to get it."""
    try:
        import pylibfranka
    except ImportError as err:
        raise ConfigError("driver", "!Libfranka", "pylibfranka, which is not installed here (" + str(err) + "): "
                          "pip install 'kdhd-drake[franka]' (libfranka 0.21.3 in the wheel)") from err
    return pylibfranka


def libfranka_driver(scenario, **overrides) -> LibfrankaDriver:
    """The scenario's !Libfranka driver (its defaults if it names none), each override not None applied, checked."""
    import dataclasses

    driver = scenario.driver if isinstance(scenario.driver, LibfrankaDriver) else LibfrankaDriver()
    driver = dataclasses.replace(driver, **{k: v for k, v in overrides.items() if v is not None})
    if driver.realtime not in REALTIME:
        raise ConfigError("driver.realtime", driver.realtime, f"one of {', '.join(REALTIME)}")
    if not driver.robot_ip:
        raise ConfigError("driver.robot_ip", driver.robot_ip, "the robot's address (or --robot-ip)")
    if driver.loop not in LOOPS:
        raise ConfigError("driver.loop", driver.loop, f"one of {', '.join(LOOPS)}")
    if not driver.max_reference_speed > 0:
        raise ConfigError("driver.max_reference_speed", driver.max_reference_speed, "a speed > 0 [m/s, rad/s]")
    return driver


def at_measured_pose(scenario, q0):
    """The scenario moved to start where the arm is: its trajectory's start (position and, for a
    full pose, roll-pitch-yaw) at the tool pose of ``q0``, a piecewise-linear path shifted with it,
    the start configuration and the null-space posture ``q0``; without the simulated wrench (a real
    arm has none) and without tau_g in the law (the robot adds it)."""
    from pydrake.common.eigen_geometry import Quaternion
    from pydrake.math import RollPitchYaw

    from ..scenario.resolve import resolve

    s = scenario
    if type(s.robot).__name__ != "Serial":
        raise ConfigError("robot", type(s.robot).__name__, "!Serial (the Franka's model: models/panda.urdf or an FR3's URDF)")
    r0 = resolve(with_changes(s, {"gravity": False}))
    kin = r0.law.kinematics
    if kin.num_q != 7:
        raise ConfigError("robot.model", s.robot.model, "a 7-joint arm (a Franka)")
    x0 = kin.forward(np.asarray(q0, dtype=float))
    task = kin.task
    tr = s.trajectory
    start = list(map(float, tr.start_W))
    changes = {"gravity": False, "robot.q_guess": [float(v) for v in q0], "robot.nullspace.posture": [float(v) for v in q0],
               "wrench.force_W": [0.0, 0.0, 0.0], "wrench.torque_W": [0.0, 0.0, 0.0]}
    if task.full_pose:
        p0 = x0[4:7]
        rpy = RollPitchYaw(Quaternion(x0[:4] / np.linalg.norm(x0[:4]))).vector()
        changes["trajectory.start_rpy_deg"] = np.degrees(rpy).tolist()
        if tr.rpy_deg:
            raise ConfigError("trajectory.rpy_deg", tr.rpy_deg, "empty on a real arm (the orientation starts where the arm is)")
    else:
        p0 = x0[:3]
    changes["trajectory.start_W"] = [float(v) for v in p0] + start[3:]
    if tr.positions_W:
        shift = np.asarray(p0) - np.asarray(start[:3])
        changes["trajectory.positions_W"] = [(np.asarray(p[:3]) + shift).tolist() + list(p[3:]) for p in tr.positions_W]
    return with_changes(s, changes)


def check_reference(r, x_d, max_speed: float) -> None:
    """A reference (its samples ``x_d``, rows) that moves faster than ``max_speed`` between two
    samples (a step) is refused."""
    Ts = r.Ts
    task = r.law.kinematics.task
    pos = x_d[:, 4:7] if task.full_pose else x_d[:, :3]
    steps = np.linalg.norm(np.diff(pos, axis=0), axis=1)
    speed = np.max(steps) / Ts if len(steps) else 0.0
    if speed > max_speed:
        k = int(np.argmax(steps))
        raise ConfigError("trajectory", r.scenario.trajectory.kind, (
            f"a reference no faster than driver.max_reference_speed = {max_speed:g} m/s on a real arm: it moves "
            f"{speed:.3g} m/s at t = {k * Ts:.4f} s (a step: give it a ramp, trajectory.t_ramp)"))


def lost_cycles(success_rate, motion) -> int:
    """The cycles the robot lost (no command in time), from the success rate it reported each
    cycle: over the last w = min(cycles so far, 100) cycles of a motion, the lost count (1 - rate) w
    goes up by one at each loss (and down as one leaves the window): the sum of its rises."""
    success_rate, motion = np.asarray(success_rate, dtype=float), np.asarray(motion)
    total = 0
    for m in np.unique(motion):
        rate = success_rate[motion == m]
        w = np.minimum(np.arange(1, len(rate) + 1) - 1, 100)  # (the first state's rate is the motion's before any answer)
        count = np.round((1.0 - rate) * w)
        total += int(np.sum(np.maximum(np.diff(count), 0)))
    return total


REAL_TIME_PRIORITY = 80  # SCHED_FIFO, as a 1 kHz control process runs (libfranka's kEnforce asks for a real-time kernel)


def real_time_priority(priority: int = REAL_TIME_PRIORITY) -> str:
    """This process under SCHED_FIFO at ``priority`` where the system allows it (root, or
    CAP_SYS_NICE / an rtprio limit); what was done, for the log. Its loop blocks in the robot's
    reads, so it takes no CPU from anything while it waits."""
    import os

    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
    except (AttributeError, PermissionError, OSError) as err:
        return f"not granted ({err}); the loop runs at normal priority"
    return f"SCHED_FIFO {priority}"


def _error_names(errors) -> list[str]:
    """The set flags of a franka::Errors, by name."""
    return sorted(n for n in dir(errors) if not n.startswith("_") and isinstance(getattr(errors, n, None), bool)
                  and getattr(errors, n))


def franka_loop_module():
    """``kdhd_drake_native._franka`` (the C++ loop), or a ConfigError that says why it is missing."""
    import ctypes
    import importlib.util
    from pathlib import Path

    try:
        import kdhd_drake_native  # noqa: F401  (the laws' types first: the loop takes their Law)

        # The wheel's libfranka loaded from wherever pylibfranka is installed (the module finds it
        # beside itself in site-packages, $ORIGIN/../pylibfranka; not where they are installed apart).
        spec = importlib.util.find_spec("pylibfranka")
        for where in (spec.submodule_search_locations or []) if spec else []:
            if (Path(where) / "libfranka.so.0.21").exists():
                ctypes.CDLL(str(Path(where) / "libfranka.so.0.21"), mode=ctypes.RTLD_GLOBAL)
                break
        from kdhd_drake_native import _franka
    except (ImportError, OSError) as err:
        raise ConfigError("driver.loop", "cpp", (
            "the C++ loop, which is not built here (kdhd_drake_native._franka: " + str(err) + "): it is built with the compiled "
            "laws where pylibfranka's wheel exists (Linux x86-64, Python 3.12); or set driver.loop: python (--loop python)")) from err
    return _franka


class _Session:
    """What a session holds: the buffers both loops fill, each cycle's row (made before the motion:
    the loop allocates nothing but the bindings' lists)."""

    def __init__(self, n: int, nq: int, law: CompiledLaw):
        self.q, self.dq, self.command, self.tau_J_d = (np.zeros((n, nq)) for _ in range(4))
        self.diag = np.zeros((n, law.diagnostics_size))
        self.t, self.success, self.cost, self.motion = np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n)
        for buffer in (self.q, self.dq, self.command, self.tau_J_d, self.diag, self.t, self.success, self.cost, self.motion):
            buffer.fill(1)  # (every page touched now: a first touch inside the loop is a page fault, a large one a stall)
            buffer.fill(0)
        self.k, self.motions, self.reflexes, self.events = 0, 0, [], []


def _reflex(t_s: float, names: list[str], what: str) -> dict:
    return {"t_s": t_s, "names": names or [what.split("[")[-1].strip('"] ')], "what": what}


class _PythonLoop:
    """pylibfranka's ``readOnce`` / ``writeOnce`` in Python: the program's specification."""

    name = "python: pylibfranka's readOnce/writeOnce in this interpreter (the garbage collector off)"

    def __init__(self, driver):
        self.fr = fr = franka_module()
        config = fr.RealtimeConfig.kIgnore if driver.realtime == "ignore" else fr.RealtimeConfig.kEnforce
        self.robot = fr.Robot(driver.robot_ip, config)

    def state(self):
        """(in a reflex, the last motion's error names, q) of the robot now."""
        s = self.robot.read_once()
        return s.robot_mode == self.fr.RobotMode.Reflex, _error_names(s.last_motion_errors), np.array(s.q, dtype=float)

    def recover(self):
        self.robot.automatic_error_recovery()

    def run(self, law, reference, reference_dot, joint_velocity, driver, S: _Session, Ts: float, progress: bool) -> None:
        fr, robot, n = self.fr, self.robot, len(reference)
        velocity = reference_dot is not None
        history, history_new, tau = np.zeros(law.state_size), np.zeros(law.state_size), np.zeros(S.q.shape[1])
        S.events.append((0.0, f"real-time priority: {real_time_priority()}"))
        started, k = False, 0
        gc_was = gc.isenabled()
        gc.disable()  # (a collection inside the loop is a pause of milliseconds: the FCI's 1 ms would be lost)
        try:
            while k < n:
                control = robot.start_torque_control()
                S.motions += 1
                t0, first = None, True
                try:
                    while k < n:
                        state, _ = control.readOnce()
                        c0 = time.perf_counter()
                        t_robot = state.time.to_sec()
                        if t0 is None:
                            t0 = t_robot - k * Ts  # (the motion's clock continues the session's samples)
                        q, dq = S.q[k], S.dq[k]
                        q[:] = state.q
                        dq[:] = state.dq
                        law.step_into(history, started, q, reference[k], dq if joint_velocity else None,
                                      reference_dot[k] if velocity else None, history_new, S.diag[k], tau)
                        history, history_new = history_new, history
                        started = True
                        command, last = S.command[k], S.tau_J_d[k]
                        last[:] = state.tau_J_d if first is False else 0.0  # (the robot's last command; 0 at a motion's start)
                        if driver.limit_rate:  # libfranka's limitRate, from it
                            limit_rate(tau, last, out=command)
                        else:
                            command[:] = tau
                        first = False
                        torques = fr.Torques(command.tolist())
                        finished = k == n - 1
                        if finished:
                            torques.motion_finished = True
                        S.cost[k] = time.perf_counter() - c0
                        control.writeOnce(torques)
                        S.t[k], S.motion[k] = t_robot - t0, S.motions
                        S.success[k] = state.control_command_success_rate
                        k += 1
                        S.k = k
                        if progress and k % 1000 == 0:
                            print(f"franka: t = {k * Ts:.3f} s, success rate {state.control_command_success_rate:.3f}", flush=True)
                        if finished:
                            break
                except fr.ControlException as err:
                    control = None  # (the aborted motion's handle released: libfranka allows one control at a time)
                    _, names, _ = self.state()
                    S.reflexes.append(_reflex(k * Ts, names, str(err)))
                    S.events.append((k * Ts, f"reflex: {', '.join(S.reflexes[-1]['names'])}"))
                    print(f"franka: t = {k * Ts:.3f} s: the robot stopped the motion: {err}", flush=True)
                    if not driver.automatic_error_recovery:
                        break
                    self.recover()
                    S.events.append((k * Ts, "automatic error recovery: a new motion from where the arm is"))
                    started = False  # (the law starts afresh at the measured pose: its history would be stale)
        except KeyboardInterrupt:
            S.events.append((k * Ts, "stopped by Ctrl-C: the motion ended"))
            try:
                robot.stop()
            except Exception:  # noqa: BLE001 - the robot may have ended it already
                pass
        finally:
            if gc_was:
                gc.enable()


class _CppLoop:
    """The same cycle on a C++ thread (``kdhd_drake_native._franka.TorqueLoop``: the compiled law's
    sample and libfranka's own ``limitRate``, no interpreter between the read and the command);
    this thread waits, prints the progress and turns Ctrl-C into the motion's end."""

    name = "cpp: the compiled law and libfranka's limitRate on a C++ thread (kdhd_drake_native._franka)"

    def __init__(self, driver):
        franka_module()  # (the wheel's libfranka, which the loop links, is pylibfranka's)
        self.loop = franka_loop_module().TorqueLoop(driver.robot_ip, driver.realtime == "enforce")

    def state(self):
        s = self.loop.read_once()
        return bool(s["reflex"]), json.loads(s["last_motion_errors"]), np.array(s["q"], dtype=float)

    def recover(self):
        self.loop.automatic_error_recovery()

    def run(self, law, reference, reference_dot, joint_velocity, driver, S: _Session, Ts: float, progress: bool) -> None:
        law.start()  # (the posture the compiled law holds outside its state, as step_into sets it at a first sample)
        self.loop.start(law.native, np.ascontiguousarray(reference), None if reference_dot is None else np.ascontiguousarray(reference_dot),
                        S.q, S.dq, S.command, S.tau_J_d, S.diag, S.t, S.success, S.cost, S.motion, joint_velocity,
                        driver.limit_rate, driver.automatic_error_recovery, REAL_TIME_PRIORITY)
        shown = 0
        try:
            while not self.loop.wait(0.1):
                k = self.loop.cycles
                if progress and k // 1000 > shown:
                    shown = k // 1000
                    print(f"franka: t = {shown * 1000 * Ts:.3f} s, success rate {self.loop.last_success_rate:.3f}", flush=True)
        except KeyboardInterrupt:
            self.loop.request_stop()  # (its next cycle sends motion_finished)
            self.loop.wait(60.0)
        got = self.loop.result()
        S.k, S.motions = int(got["cycles"]), int(got["motions"])
        for k, names, what in got["reflexes"]:
            S.reflexes.append(_reflex(k * Ts, json.loads(names), what))
            print(f"franka: t = {k * Ts:.3f} s: the robot stopped the motion: {what}", flush=True)
        S.events.extend((k * Ts, what) for k, what in got["events"])
        if got["error"]:
            raise RuntimeError(f"libfranka ended the session at t = {S.k * Ts:.3f} s: {got['error']}")
        if got["fault"]:
            raise WorkspaceError(f"the compiled law at t = {S.k * Ts:.3f} s: {got['fault']}")


def run_franka(scenario, out=None, robot_ip: str | None = None, realtime: str | None = None, limit_rate_on: bool | None = None,
               automatic_error_recovery: bool | None = None, duration: float | None = None, progress: bool = True,
               loop: str | None = None) -> dict:
    """``kdhd-drake franka``: run ``scenario``'s controller on the Franka at ``robot_ip`` (the
    driver's, or this); returns the session's summary (and writes signals.csv and franka_log.json
    into ``out``). See the module's docstring."""
    from ..scenario.diagram import split_diagnostics
    from ..scenario.resolve import resolve
    from .outputs import ensure_writable_dir, write_csv, write_json, write_signals_csv

    driver = libfranka_driver(scenario, robot_ip=robot_ip, realtime=realtime, limit_rate=limit_rate_on,
                              automatic_error_recovery=automatic_error_recovery, loop=loop)
    if duration is not None:
        scenario = with_changes(scenario, {"duration": float(duration)})
    if abs(scenario.controller.Ts - DELTA_T) > 1e-12:
        raise ConfigError("controller.Ts", scenario.controller.Ts, f"{DELTA_T:g} s: the FCI's cycle (one command a cycle)")
    if out is not None:
        out = ensure_writable_dir(out)
    robot = _CppLoop(driver) if driver.loop == "cpp" else _PythonLoop(driver)
    in_reflex, names, q0 = robot.state()
    if in_reflex:  # (a reflex latched before this session)
        if not driver.automatic_error_recovery:
            raise ConfigError("--automatic-error-recovery", False, (
                f"true, or a recovery first: the robot is in a reflex ({', '.join(names) or 'its last motion aborted'}) and "
                "refuses a motion until an error recovery"))
        robot.recover()
        q0 = robot.state()[2]  # (where the recovery left it)
    s = at_measured_pose(scenario, q0)
    r = resolve(s)
    reference, reference_dot = r.reference_samples()
    check_reference(r, reference, driver.max_reference_speed)
    law = CompiledLaw(r.law)
    nq, Ts, n = 7, r.Ts, r.n_samples
    joint_velocity = reference_dot is not None or r.law.kinematics.needs_joint_velocity
    S = _Session(n, nq, law)
    # A first sample before the motion, into scratch buffers (not kept): what a first call costs
    # (the model's caches, the allocations) is paid before the robot's 1 ms cycles start.
    law.step_into(np.zeros(law.state_size), False, q0, reference[0], np.zeros(nq) if joint_velocity else None,
                  reference_dot[0] if reference_dot is not None else None, np.zeros(law.state_size), np.zeros(law.diagnostics_size),
                  np.zeros(nq))
    S.events.append((0.0, f"loop: {robot.name}"))
    robot.run(law, reference, reference_dot, joint_velocity, driver, S, Ts, progress)
    k = S.k
    done = S.cost[:k]
    window = S.success[100:k]  # (the rate is over the last 100 cycles: from the 100th on)
    lost = lost_cycles(S.success[:k], S.motion[:k])
    commanded = split_diagnostics(S.diag[:k], r.law.kinematics)["tau_cmd"]  # the law's, before the limit
    limited_at = np.flatnonzero(np.any(np.abs(S.command[:k] - commanded) > 1e-9, axis=1))  # (last + (tau - last): tau to round-off)
    # each command's change from the one before in the same motion (a motion's first: from 0, tau_J_d at its start)
    before = np.vstack([np.zeros(nq), S.command[:k - 1]]) if k else np.zeros((0, nq))
    if k:
        before[np.r_[True, S.motion[1:k] != S.motion[:k - 1]]] = 0.0
    rates = np.max(np.abs(S.command[:k] - before), axis=1) / DELTA_T if k else np.zeros(0)
    summary = {"scenario": r.scenario.name, "robot_ip": driver.robot_ip, "loop": driver.loop, "cycles": k, "motions": S.motions,
               "reflexes": S.reflexes, "rate_limited_cycles": int(limited_at.size), "limit_rate": driver.limit_rate,
               "largest_command_rate_Nm_per_s": float(rates.max()) if k else 0.0,
               # (the robot's rate over its last 100 cycles, each cycle: its least, its mean over the run, its last)
               "control_command_success_rate": {"min": float(window.min()), "mean": float(window.mean()),
                                                "last": float(window[-1])} if window.size else None,
               "lost_cycles": lost,
               "rate_limited_first_last_cycle": [int(limited_at[0]), int(limited_at[-1])] if limited_at.size else None,
               "controller_cost_s": {"median": float(np.median(done)), "p99": float(np.percentile(done, 99)),
                                     "max": float(done.max())} if k else None,
               "start_q": q0.tolist(), "start": "the reference and the null-space posture at the measured pose",
               "events": [{"t_s": t, "what": w} for t, w in S.events]}
    if out is not None and k:
        rows = slice(0, k)
        signals = {"t": np.arange(k) * Ts, "q": S.q[rows], "tau": S.command[rows], **split_diagnostics(S.diag[rows], r.law.kinematics)}
        write_signals_csv(out / "signals.csv", r, signals)
        # each cycle's timing: the robot's clock (a step of 2 ms: the robot stepped twice on one command),
        # the success rate the robot reported, the controller's cost, the motion it belongs to
        write_csv(out / "franka_cycles.csv", ["k", "t_robot_s", "control_command_success_rate", "controller_cost_us", "motion"],
                  np.column_stack([np.arange(k), S.t[rows], S.success[rows], S.cost[rows] * 1e6, S.motion[rows]]).tolist())
        write_json(out / "franka_log.json", summary)
        # the session, for replay_franka: the scenario as it ran (moved to the measured pose) and what
        # each cycle read and sent
        from ..scenario.files import dump_scenario
        from .outputs import atomic_write_text

        atomic_write_text(out / "scenario_run.yaml", dump_scenario(s))
        np.savez_compressed(out / "franka_session.npz", q=S.q[rows], dq=S.dq[rows], tau_J_d=S.tau_J_d[rows],
                            command=S.command[rows], motion=S.motion[rows].astype(int), limit_rate=driver.limit_rate)
    return summary


def replay_franka(session) -> dict:
    """A session of :func:`run_franka` (its folder: scenario_run.yaml and franka_session.npz) fed to
    the scenario's compiled law offline: each cycle's recorded q and dq through the law (its
    history afresh at each motion's start, as the program did), the recorded tau_J_d through the
    rate limit; returns the largest difference from the commands the session sent (0: the same to
    the bit) and the cycles replayed."""
    from pathlib import Path

    from ..scenario.files import load_scenario
    from ..scenario.resolve import resolve

    session = Path(session)
    for name in ("scenario_run.yaml", "franka_session.npz"):
        if not (session / name).exists():
            raise ConfigError("session", str(session), f"a folder kdhd-drake franka --out wrote (no {name} there)")
    import warnings

    from ..core.errors import ScenarioWarning

    with warnings.catch_warnings():  # (the session's file is a dump, every key written: no user's choice to warn of)
        warnings.simplefilter("ignore", ScenarioWarning)
        r = resolve(load_scenario(session / "scenario_run.yaml"))
    with np.load(session / "franka_session.npz") as npz:
        rec = {name: npz[name] for name in npz.files}  # (read once: an NpzFile reads an array again at each access)
    law = CompiledLaw(r.law)
    n, nq = len(rec["q"]), r.law.kinematics.num_q
    reference, reference_dot = r.reference_samples(n)
    joint_velocity = reference_dot is not None or r.law.kinematics.needs_joint_velocity
    history, history_new = np.zeros(law.state_size), np.zeros(law.state_size)
    diag, tau, command = np.zeros(law.diagnostics_size), np.zeros(nq), np.zeros(nq)
    largest = 0.0
    for k in range(n):
        started = bool(k > 0 and rec["motion"][k] == rec["motion"][k - 1])
        law.step_into(history, started, np.ascontiguousarray(rec["q"][k]), reference[k],
                      np.ascontiguousarray(rec["dq"][k]) if joint_velocity else None,
                      None if reference_dot is None else reference_dot[k], history_new, diag, tau)
        history, history_new = history_new, history
        if bool(rec["limit_rate"]):
            limit_rate(tau, rec["tau_J_d"][k], out=command)
        else:
            command[:] = tau
        largest = max(largest, float(np.max(np.abs(command - rec["command"][k]))))
    return {"cycles": n, "largest_command_difference_Nm": largest}
