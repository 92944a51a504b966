"""``kdhd-drake franka``: the scenario's controller in libfranka's own torque loop, through
``pylibfranka`` (libfranka 0.21.3 with Python bindings: ``pip install 'kdhd-drake[franka]'``).

Each cycle of the robot's 1 kHz loop (``ActiveControl.readOnce`` / ``writeOnce``): the compiled
law at the sample of the robot's own clock (``RobotState.time``), from its measured ``q`` and
``dq``, gravity left to the robot (the law without tau_g: the FCI adds it), the command's rate
limited as libfranka's ``limitRate`` does (from the robot's last command ``tau_J_d``; counted when
it bites), then sent. A reflex (libfranka's ControlException) is logged with its error names; with
``automatic_error_recovery`` the program recovers and starts a new motion from where the arm is,
else it stops. Ctrl-C ends the motion (``motion_finished``) and writes what was logged.

A real arm starts where it is: the reference and the null-space posture start at the measured
pose (the scenario's trajectory is moved there, its shape kept), and a reference faster than the
driver's ``max_reference_speed`` (a step) is refused before the robot moves.

The Python loop costs a few tens of µs a cycle (measured by benchmarks/franka_loop.py): the
compiled call, the rate limit and the bindings; a GC pause is the risk libpyfranka's C++ loop
thread avoids (this program disables the collector while it runs).
"""

from __future__ import annotations

import gc
import time

import numpy as np

from ..core.compiled import CompiledLaw
from ..core.errors import ConfigError
from ..core.fci import DELTA_T, limit_rate
from ..scenario.drivers import LibfrankaDriver
from ..scenario.files import with_changes

REALTIME = ("enforce", "ignore")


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


def run_franka(scenario, out=None, robot_ip: str | None = None, realtime: str | None = None, limit_rate_on: bool | None = None,
               automatic_error_recovery: bool | None = None, duration: float | None = None, progress: bool = True) -> dict:
    """``kdhd-drake franka``: run ``scenario``'s controller on the Franka at ``robot_ip`` (the
    driver's, or this); returns the session's summary (and writes signals.csv and franka_log.json
    into ``out``). See the module's docstring."""
    from ..scenario.diagram import split_diagnostics
    from ..scenario.resolve import resolve
    from .outputs import ensure_writable_dir, write_csv, write_json, write_signals_csv

    fr = franka_module()
    driver = libfranka_driver(scenario, robot_ip=robot_ip, realtime=realtime, limit_rate=limit_rate_on,
                              automatic_error_recovery=automatic_error_recovery)
    if duration is not None:
        scenario = with_changes(scenario, {"duration": float(duration)})
    if abs(scenario.controller.Ts - DELTA_T) > 1e-12:
        raise ConfigError("controller.Ts", scenario.controller.Ts, f"{DELTA_T:g} s: the FCI's cycle (one command a cycle)")
    if out is not None:
        out = ensure_writable_dir(out)
    config = fr.RealtimeConfig.kIgnore if driver.realtime == "ignore" else fr.RealtimeConfig.kEnforce
    robot = fr.Robot(driver.robot_ip, config)
    first_state = robot.read_once()
    if first_state.robot_mode == fr.RobotMode.Reflex:  # (a reflex latched before this session)
        names = _error_names(first_state.last_motion_errors)
        if not driver.automatic_error_recovery:
            raise ConfigError("--automatic-error-recovery", False, (
                f"true, or a recovery first: the robot is in a reflex ({', '.join(names) or 'its last motion aborted'}) and "
                "refuses a motion until an error recovery"))
        robot.automatic_error_recovery()
    q0 = np.array(robot.read_once().q, dtype=float)
    s = at_measured_pose(scenario, q0)
    r = resolve(s)
    reference, reference_dot = r.reference_samples()
    check_reference(r, reference, driver.max_reference_speed)
    law = CompiledLaw(r.law)
    nq, Ts, n = 7, r.Ts, r.n_samples
    velocity = reference_dot is not None
    history, history_new = np.zeros(law.state_size), np.zeros(law.state_size)
    diag = np.zeros((n, law.diagnostics_size))
    # (every buffer made before the motion: the loop allocates only the bindings' lists)
    tau_log, q_log, dq_log, t_log, motion_log = np.zeros((n, nq)), np.zeros((n, nq)), np.zeros((n, nq)), np.zeros(n), np.zeros(n, int)
    tau, last_log = np.zeros(nq), np.zeros((n, nq))
    cost, success_log = np.zeros(n), np.zeros(n)
    joint_velocity = velocity or r.law.kinematics.needs_joint_velocity
    for buffer in (diag, tau_log, q_log, dq_log, last_log, t_log, motion_log, cost, success_log):
        buffer.fill(1)  # (every page touched now: a first touch inside the loop is a page fault, a large one a stall)
        buffer.fill(0)
    # A first sample before the motion, into scratch buffers (not kept): what a first call costs
    # (the model's caches, the allocations) is paid before the robot's 1 ms cycles start.
    law.step_into(np.zeros(law.state_size), False, q0, reference[0], np.zeros(nq) if joint_velocity else None,
                  reference_dot[0] if velocity else None, np.zeros(law.state_size), np.zeros(law.diagnostics_size), np.zeros(nq))
    reflexes, events = [], []
    k, started, motions = 0, False, 0
    priority = real_time_priority()
    events.append((0.0, f"real-time priority: {priority}"))
    gc_was = gc.isenabled()
    gc.disable()  # (a collection inside the loop is a pause of milliseconds: the FCI's 1 ms would be lost)
    try:
        while k < n:
            control = robot.start_torque_control()
            motions += 1
            t0, first = None, True
            try:
                while k < n:
                    state, _ = control.readOnce()
                    c0 = time.perf_counter()
                    t_robot = state.time.to_sec()
                    if t0 is None:
                        t0 = t_robot - k * Ts  # (the motion's clock continues the session's samples)
                    q, dq = q_log[k], dq_log[k]
                    q[:] = state.q
                    dq[:] = state.dq
                    law.step_into(history, started, q, reference[k], dq if joint_velocity else None,
                                  reference_dot[k] if velocity else None, history_new, diag[k], tau)
                    history, history_new = history_new, history
                    started = True
                    command = tau_log[k]
                    last = last_log[k]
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
                    cost[k] = time.perf_counter() - c0
                    control.writeOnce(torques)
                    t_log[k], motion_log[k] = t_robot - t0, motions
                    success_log[k] = state.control_command_success_rate
                    k += 1
                    if progress and k % 1000 == 0:
                        print(f"franka: t = {k * Ts:.3f} s, success rate {state.control_command_success_rate:.3f}", flush=True)
                    if finished:
                        break
            except fr.ControlException as err:
                control = None  # (the aborted motion's handle released: libfranka allows one control at a time)
                state = robot.read_once()
                names = _error_names(state.last_motion_errors) or [str(err).split("[")[-1].strip('"] ')]
                reflexes.append({"t_s": k * Ts, "names": names, "what": str(err)})
                events.append((k * Ts, f"reflex: {', '.join(names)}"))
                print(f"franka: t = {k * Ts:.3f} s: the robot stopped the motion: {err}", flush=True)
                if not driver.automatic_error_recovery:
                    break
                robot.automatic_error_recovery()
                events.append((k * Ts, "automatic error recovery: a new motion from where the arm is"))
                started = False  # (the law starts afresh at the measured pose: its history would be stale)
    except KeyboardInterrupt:
        events.append((k * Ts, "stopped by Ctrl-C: the motion ended"))
        try:
            robot.stop()
        except Exception:  # noqa: BLE001 - the robot may have ended it already
            pass
    finally:
        if gc_was:
            gc.enable()
    done = cost[:k]
    window = success_log[100:k]  # (the rate is over the last 100 cycles: from the 100th on)
    lost = lost_cycles(success_log[:k], motion_log[:k])
    commanded = split_diagnostics(diag[:k], r.law.kinematics)["tau_cmd"]  # the law's, before the limit
    limited_at = np.flatnonzero(np.any(np.abs(tau_log[:k] - commanded) > 1e-9, axis=1))  # (last + (tau - last): tau to round-off)
    # each command's change from the one before in the same motion (a motion's first: from 0, tau_J_d at its start)
    before = np.vstack([np.zeros(nq), tau_log[:k - 1]]) if k else np.zeros((0, nq))
    if k:
        before[np.r_[True, motion_log[1:k] != motion_log[:k - 1]]] = 0.0
    rates = np.max(np.abs(tau_log[:k] - before), axis=1) / DELTA_T if k else np.zeros(0)
    summary = {"scenario": r.scenario.name, "robot_ip": driver.robot_ip, "cycles": k, "motions": motions,
               "reflexes": reflexes, "rate_limited_cycles": int(limited_at.size), "limit_rate": driver.limit_rate,
               "largest_command_rate_Nm_per_s": float(rates.max()) if k else 0.0,
               # (the robot's rate over its last 100 cycles, each cycle: its least, its mean over the run, its last)
               "control_command_success_rate": {"min": float(window.min()), "mean": float(window.mean()),
                                                "last": float(window[-1])} if window.size else None,
               "lost_cycles": lost,
               "rate_limited_first_last_cycle": [int(limited_at[0]), int(limited_at[-1])] if limited_at.size else None,
               "controller_cost_s": {"median": float(np.median(done)), "p99": float(np.percentile(done, 99)),
                                     "max": float(done.max())} if k else None,
               "start_q": q0.tolist(), "start": "the reference and the null-space posture at the measured pose",
               "events": [{"t_s": t, "what": w} for t, w in events]}
    if out is not None and k:
        rows = slice(0, k)
        signals = {"t": np.arange(k) * Ts, "q": q_log[rows], "tau": tau_log[rows], **split_diagnostics(diag[rows], r.law.kinematics)}
        write_signals_csv(out / "signals.csv", r, signals)
        # each cycle's timing: the robot's clock (a step of 2 ms: the robot stepped twice on one command),
        # the success rate the robot reported, the controller's cost, the motion it belongs to
        write_csv(out / "franka_cycles.csv", ["k", "t_robot_s", "control_command_success_rate", "controller_cost_us", "motion"],
                  np.column_stack([np.arange(k), t_log[rows], success_log[rows], cost[rows] * 1e6, motion_log[rows]]).tolist())
        write_json(out / "franka_log.json", summary)
        # the session, for replay_franka: the scenario as it ran (moved to the measured pose) and what
        # each cycle read and sent
        from ..scenario.files import dump_scenario
        from .outputs import atomic_write_text

        atomic_write_text(out / "scenario_run.yaml", dump_scenario(s))
        np.savez_compressed(out / "franka_session.npz", q=q_log[rows], dq=dq_log[rows], tau_J_d=last_log[rows],
                            command=tau_log[rows], motion=motion_log[rows], limit_rate=driver.limit_rate)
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
