"""``kdhd-drake controller``: the scenario's controller on the bus, answering each status with a command."""

from __future__ import annotations

import struct
import sys
import time

import numpy as np

from ...core.errors import ConfigError
from ...core.schedule import applied_diagonals
from ...systems.gravity import with_gravity
from .messages import bus_setup
from .transport import DEFAULT_LCM_URL, BusLog, command_channel, gains_channel, lcm_bus, recover_channel, sample_of, status_channel, utime_of


def _controller_diagram(r, lcm, internal_lcm, prefix, msgs, gravity_by="controller", live_gains=False):
    """The controller side with Drake's LCM systems for ``msgs``: LcmSubscriberSystem -> status
    receiver -> ImpedanceController (with its reference) -> command sender -> LcmPublisherSystem
    (the command, published when told, on ``internal_lcm``: the program stamps and forwards it).
    With ``gravity_by="robot"`` the command leaves tau_g(q) out (the arm adds it, as FCI does)."""
    from pydrake.systems.framework import DiagramBuilder, TriggerType
    from pydrake.systems.lcm import LcmPublisherSystem, LcmSubscriberSystem

    from ...scenario.diagram import add_controller_side

    builder = DiagramBuilder()
    nq = r.law.kinematics.num_q
    subscriber = builder.AddNamedSystem("status_subscriber", LcmSubscriberSystem.Make(
        channel=status_channel(prefix), lcm_type=msgs.status_type, lcm=lcm, use_cpp_serializer=True))
    receiver, q_port, q_dot_port = msgs.add_controller_io(builder, nq, subscriber)
    side = add_controller_side(builder, r, q_port, q_dot_port, live_gains=live_gains,
                               robot_gravity=gravity_by == "robot" and r.scenario.gravity)
    torque = side.controller.GetOutputPort("actuation")
    if gravity_by == "robot":
        torque = with_gravity(builder, r.law.kinematics, q_port, torque, -1.0)
    publisher = builder.AddNamedSystem("command_publisher", LcmPublisherSystem.Make(
        channel=command_channel(prefix), lcm_type=msgs.command_type, lcm=internal_lcm, publish_triggers={TriggerType.kForced},
        use_cpp_serializer=True))
    msgs.add_command_sender(builder, nq, receiver, torque, publisher)
    side.diagram = builder.Build()
    return side, receiver, publisher, (q_port, q_dot_port)


def run_controller(scenario, lcm_url: str = DEFAULT_LCM_URL, lockstep: bool = False, out=None, prefix: str | None = None,
                   status_timeout_s: float = 60.0, progress: bool = True, until_s: float | None = None,
                   messages: str | None = None, gravity_by: str | None = None, record=None, live_gains: bool = False,
                   transition_s: float = 0.2, recover: bool = False):
    """``kdhd-drake controller``: the controller diagram on the bus, answering every status with a
    command; returns its logged signals (a dict of arrays by signal name) and its log summary.
    ``until_s``: stop (as a crash would) after answering the status of that time; the driver, and
    ``messages``, ``prefix`` and ``gravity_by`` over it: as :func:`~.robot.run_robot`'s (the two
    sides must agree). ``live_gains``: the control values of :mod:`~kdhd_drake.app.live_gains`
    taken from the bus (:func:`~.transport.gains_channel`), each blended in over ``transition_s``
    from the next sample (the diagram path). A reflex the robot reports is said and counted
    (:class:`RobotModeWatch`); ``recover``: answered with an error recovery."""
    from pydrake.lcm import DrakeLcm
    from pydrake.systems.analysis import Simulator

    r, msgs, driver = bus_setup(scenario, messages, channel_prefix=prefix, gravity_by=gravity_by)
    prefix, gravity_by = driver.channel_prefix, driver.gravity_by
    check_bus_controller(r.scenario)
    live = None
    if live_gains:
        from ..live_gains import LiveGains

        if r.schedule is not None:
            raise ConfigError("--live-gains", True, "a scenario without a schedule (the gains come from one or the other)")
        live = LiveGains(r, transition_s, getattr(r.law.filter, "n", None))
    elif compiled_path(r):
        return _run_compiled(r, msgs, lcm_url, lockstep, out, prefix, gravity_by, status_timeout_s, progress, until_s, record,
                             recover)
    bus = lcm_bus(lcm_url, record)
    internal = DrakeLcm("memq://")
    statuses = DrakeLcm("memq://")  # (Drake's subscriber system reads a DrakeLcm: each status is handed on to it)
    side, receiver, publisher, (q_port, q_dot_port) = _controller_diagram(r, statuses, internal, prefix, msgs, gravity_by,
                                                                          live is not None)
    Ts, n = r.Ts, r.n_samples
    sim = Simulator(side.diagram)
    ctx = sim.get_mutable_context()
    times, newest, last_command = [], {}, []
    log = BusLog()
    watch = RobotModeWatch(msgs, r.law.kinematics.num_q, log, bus, prefix, recover)
    initialized, k_done, utime0 = False, -1, None
    if live is not None:
        gains_in = _live_gains_input(side, ctx, live)
        applied = np.zeros((n, 3 * r.law.kinematics.num_e))
        bus.Subscribe(gains_channel(prefix), lambda data: _take_gains(data, live, (k_done + 1) * Ts, log))

    def on_status(data):
        msg = msgs.status_type.decode(data)
        q, q_dot = msgs.measured(msg)
        times.append(msg.utime)
        newest.update(utime=msgs.sample_utime(msg), q=q, q_dot=q_dot, data=data)
        statuses.Publish(status_channel(prefix), data)
        statuses.HandleSubscriptions(0)

    def on_command(data):
        last_command[:] = [data]

    bus.Subscribe(status_channel(prefix), on_status)
    internal.Subscribe(command_channel(prefix), on_command)

    def publish(again=False):
        """The command for the newest sample (computed once; sent again on a repeated status)."""
        if not again:
            publisher.ForcedPublish(publisher.GetMyContextFromRoot(ctx))
            internal.HandleSubscriptions(0)
        if last_command:
            bus.Publish(command_channel(prefix), msgs.stamp_command(last_command[0], lockstep, newest["utime"]))

    eps = 1e-6 * Ts
    t_wall0 = last = time.perf_counter()
    while k_done < n - 1 and not (until_s is not None and k_done * Ts >= until_s - 1e-9):
        bus.HandleSubscriptions(10)
        if not times:
            quiet = status_timeout_s if k_done < 0 else QUIET_S
            if time.perf_counter() - last > quiet:
                log.events.append((max(k_done, 0) * Ts, f"no status for {quiet:g} s: stopped"))
                break
            continue
        last = time.perf_counter()
        if utime0 is None:
            utime0 = newest["utime"]
        # The controller's time: the robot's clock since its first status (the subscriber holds the newest too).
        k = sample_of(newest["utime"], utime0, Ts)
        times.clear()
        if k == k_done:  # a repeated status: its command was lost, send it again
            publish(again=True)
            continue
        if initialized and (k < k_done or k - k_done > max_gap_samples(Ts)):
            log.events.append((k_done * Ts, clock_fault(k < k_done, utime0 + utime_of(k_done * Ts), newest["utime"])))
            break
        if not initialized:  # the first status: the controller's time 0, the history as at a first sample
            ctx.SetTime(-2 * eps)
            sim.Initialize()
            initialized = True
            log.events.append(started_event(utime0))
        # The subscriber takes the newest status in (an update at the next step), then the
        # controller samples at t_k.
        for attempt in range(1, 50):
            sim.AdvanceTo(k * Ts - eps / attempt)
            rctx = receiver.GetMyContextFromRoot(ctx)
            if (np.array_equal(q_port.Eval(rctx), newest["q"]) and np.array_equal(q_dot_port.Eval(rctx), newest["q_dot"])
                    and msgs.receiver_utime(receiver, rctx) in (None, newest["utime"])):
                break
            bus.HandleSubscriptions(1)
        if live is not None:  # the live gains of this sample (a blend's, or those in force)
            g = live.at(k * Ts)
            if g is not gains_in.GetMutableData().get_value():
                gains_in.GetMutableData().set_value(g)
            applied[k] = applied_diagonals(g)
        sim.AdvanceTo(k * Ts + eps)
        publish()
        watch.see(newest["data"], k * Ts)
        k_done = k
        log.samples += 1
        if progress and k % 200 == 0:
            print(f"controller: t = {k * Ts:.3f} s", flush=True)
    def repeat_of_the_last():
        if times and sample_of(newest["utime"], utime0, Ts) == k_done:
            publish(again=True)
            return True
        return False

    if k_done >= 0 and until_s is None:
        answer_repeats_until_quiet(bus, times.clear, repeat_of_the_last)
    bus.close()
    sim.AdvanceTo(max(k_done, 0) * Ts + Ts + eps)  # so that the last sample is logged (a logger sees sample k at t_(k+1))
    log.wall_s, log.sim_s = time.perf_counter() - t_wall0, (k_done + 1) * Ts
    signals = side.signals(ctx)
    if live is not None:
        signals["gains_applied"] = applied[np.round(np.asarray(signals["t"]) / Ts).astype(int)]
    channels = [status_channel(prefix), command_channel(prefix)] + ([gains_channel(prefix)] if live is not None else [])
    summary = dict(log.summary(), messages=msgs.name, channels=channels, gravity_by=gravity_by, path="diagram", **watch.summary())
    if out is not None:
        _write_controller_outputs(out, r, signals, summary)
    return signals, summary


class RobotModeWatch:
    """The robot's mode as its status reports it (the Panda's ``robot_mode``, libfranka's
    franka::RobotMode; the iiwa status has none): a reflex (kReflex) said at once on stderr and in
    the log, counted, and with ``recover`` answered with an error recovery on PREFIX_RECOVER (as
    libfranka's automaticErrorRecovery); the robot leaving it logged. Read off the status's bytes at
    the field's offset (no decoding): after the command is sent, off the answer's path."""

    REFLEX = 4

    def __init__(self, msgs, nq, log, bus=None, prefix=None, recover: bool = False):
        from .messages import field_offsets

        self.offset = None
        if "robot_mode" in msgs.status_type.__slots__:
            self.offset = field_offsets(msgs.status_type, {c: nq for c in msgs.status_counts})[0]["robot_mode"]
        self.log, self.bus, self.prefix, self.recover = log, bus, prefix, recover
        self.in_reflex, self.reflexes, self.statuses_in_reflex, self.recoveries = False, 0, 0, 0

    def see(self, data: bytes, t: float):
        if self.offset is None or len(data) <= self.offset:
            return
        reflex = int.from_bytes(data[self.offset:self.offset + 1], "big", signed=True) == self.REFLEX
        if reflex and not self.in_reflex:
            self.reflexes += 1
            what = ("the robot reports a reflex (robot_mode kReflex): it refuses every command until an error recovery "
                    + ("(sent: --automatic-error-recovery)" if self.recover else "(kdhd-drake recover SCENARIO, or "
                                                                                "--automatic-error-recovery)"))
            self.log.events.append((t, what))
            print(f"controller: t = {t:.3f} s: {what}", file=sys.stderr, flush=True)
        elif not reflex and self.in_reflex:
            self.log.events.append((t, "the robot left its reflex: commands taken again"))
        if reflex and self.recover and self.bus is not None and (not self.in_reflex or self.statuses_in_reflex % 100 == 0):
            self.bus.Publish(recover_channel(self.prefix), b"")  # (again every 100 statuses while it lasts)
            self.recoveries += 1
        self.statuses_in_reflex += reflex
        self.in_reflex = reflex

    def summary(self) -> dict:
        return {"robot_reflexes": self.reflexes, "statuses_in_reflex": self.statuses_in_reflex,
                "recoveries_sent": self.recoveries} if self.offset is not None else {}


def send_recovery(scenario, lcm_url: str = DEFAULT_LCM_URL, prefix: str | None = None, messages: str | None = None) -> str:
    """``kdhd-drake recover``: one error recovery (a message on PREFIX_RECOVER) to the scenario's
    robot; returns the channel."""
    _, _, driver = bus_setup(scenario, messages, channel_prefix=prefix)
    bus = lcm_bus(lcm_url)
    channel = recover_channel(driver.channel_prefix)
    bus.Publish(channel, b"")
    bus.close()
    return channel


MAX_CLOCK_GAP_S = 1.0  # a robot clock that jumps further ahead between two statuses is a fault
QUIET_S = 2.0  # once started, a robot that sends no status for this long has stopped
LAST_REPEATS_S = 0.3  # after the last sample: how long the robot's silence must last before the program ends


def answer_repeats_until_quiet(bus, clear, answered_a_repeat) -> None:
    """The last command may be lost like any other: after the last sample, take statuses in
    (``clear`` first, then the bus's handlers) and answer the robot's repeats of the last status
    (``answered_a_repeat()``: True when it answered one) until none has come for LAST_REPEATS_S.
    Both controller paths end so."""
    quiet_until = time.perf_counter() + LAST_REPEATS_S
    while time.perf_counter() < quiet_until:
        clear()
        bus.HandleSubscriptions(10)
        if answered_a_repeat():
            quiet_until = time.perf_counter() + LAST_REPEATS_S


def max_gap_samples(Ts: float) -> int:
    """The most samples a robot clock may jump ahead between two statuses (MAX_CLOCK_GAP_S)."""
    return max(1, int(round(MAX_CLOCK_GAP_S / Ts)))


def started_event(utime0: int) -> tuple:
    """The controller's first event: where on the robot's clock its time 0 lies."""
    return 0.0, f"started at the robot's clock {utime0 * 1e-6:.6f} s: the controller's time 0"


def clock_fault(back: bool, utime_before: int, utime: int) -> str:
    """The event of a robot clock that went back or jumped ahead (a named fault: the controller stops)."""
    what = "went back" if back else f"jumped ahead by more than {MAX_CLOCK_GAP_S:g} s"
    return (f"fault: the robot's clock {what} (from {utime_before * 1e-6:.6f} s to {utime * 1e-6:.6f} s): stopped, "
            "the controller's time is the robot's since its first status")


def _live_gains_input(side, ctx, live):
    """The controller's gains input, fixed to the live gains in force (set anew at each sample)."""
    from pydrake.common.value import AbstractValue

    ctrl_ctx = side.controller.GetMyMutableContextFromRoot(ctx)
    return side.controller.GetInputPort("gains").FixValue(ctrl_ctx, AbstractValue.Make(live.applied))


def _take_gains(data, live, t_next, log) -> None:
    """A live-gains message: each key = value from the next sample, blended in; one that cannot be
    read, or has a key or value the rule refuses, is refused whole (counted, said in the log)."""
    import json

    from drake import lcmt_viewer_command

    try:
        msg = lcmt_viewer_command.decode(data)
        if msg.command_type != lcmt_viewer_command.STATUS:
            raise ValueError(f"command_type {msg.command_type}, not STATUS ({lcmt_viewer_command.STATUS})")
        changes = json.loads(msg.command_data)
        if not isinstance(changes, dict) or not changes:
            raise ValueError("command_data is not a JSON object of control values by key")
        taken = live.set_many(changes, t_next)
    except (ValueError, struct.error, ConfigError) as err:
        log.rejected["gains message"] = log.rejected.get("gains message", 0) + 1
        log.events.append((t_next, f"refused a gains message: {err}"))
        return
    log.events.append((t_next, f"gains from t = {t_next:.4f} s: {json.dumps(taken)}"))


def check_bus_controller(scenario) -> None:
    """What a controller on the bus cannot do, refused by its key: a force loop (the status carries
    no measured wrench for it) and the passivity controller (it sits on the robot's side of the
    port, between the effort and the plant)."""
    if scenario.force is not None:
        raise ConfigError("force", "a force loop", "no force loop on the bus: the status carries no measured wrench for it "
                          "(run it in-process: kdhd-drake run)")
    if scenario.passivity is not None and scenario.passivity.controller:
        raise ConfigError("passivity.controller", True, "false on the bus: the passivity controller sits between the effort "
                          "and the plant, on the robot's side (run it in-process: kdhd-drake run)")


def compiled_path(r) -> bool:
    """The scenario's controller answers on the compiled path (:func:`_run_compiled`): the compiled
    law, with nothing of the controller system around it (no encoder, actuator limits or delays, no
    gain schedule: the diagram path models them)."""
    c = r.scenario.controller
    ideal = lambda part: part is None or part.ideal  # noqa: E731
    return (c.implementation == "compiled" and ideal(r.encoder) and ideal(r.actuators) and not c.actuation_delay_samples
            and not c.computation_delay and r.schedule is None)


def compiled_answerer(r, msgs, lockstep: bool, gravity_by: str):
    """(answerer, logs (diagnostics, tau, q, answered)) of the compiled path for the
    resolved scenario ``r`` and its message set: the program's and the replay's."""
    from ...core.compiled import CompiledLaw, native_module
    from .messages import compiled_layout

    native = native_module()

    kin = r.law.kinematics
    nq, Ts, n = kin.num_q, r.Ts, r.n_samples
    law = CompiledLaw(r.law)
    law.start()
    reference, reference_dot = r.reference_samples()
    if reference_dot is None:
        reference_dot = np.zeros((0, kin.num_e))
    logs = (np.zeros((n, law.diagnostics_size)), np.zeros((n, nq)), np.zeros((n, nq)), np.zeros(n))
    lay = compiled_layout(msgs, nq)
    answerer = native.BusAnswerer(
        law.native, lay["status_size"], lay["status_fingerprint"], lay["off_time"], lay["off_q"], lay["off_v"], lay["command"],
        lay["off_command_utime"], lay["off_torque"], msgs.wall_clock_commands and not lockstep, gravity_by == "robot", Ts,
        reference, reference_dot, *logs)
    answerer.max_gap = max_gap_samples(Ts)
    return answerer, logs


def compiled_signals(r, logs, k_first, k_done) -> dict:
    """The signals of the compiled path's logs, rows k_first..k_done (a sample no status reached
    holds the one before, as a logger of the held state would)."""
    from ...scenario.diagram import split_diagnostics

    diag_log, tau_log, q_log, answered = logs
    rows = np.arange(k_first or 0, k_done + 1)
    for k in rows[1:]:
        if not answered[k]:
            diag_log[k], tau_log[k], q_log[k] = diag_log[k - 1], tau_log[k - 1], q_log[k - 1]
    return {"t": rows * r.Ts, "q": q_log[rows], "tau": tau_log[rows], **split_diagnostics(diag_log[rows], r.law.kinematics)}


def _run_compiled(r, msgs, lcm_url, lockstep, out, prefix, gravity_by, status_timeout_s, progress, until_s, record=None,
                  recover=False):
    """The real-time path: each status's bytes go to one compiled call (the answerer: it reads the
    status, steps the compiled law at that sample with the reference's value there, logs the sample
    and writes the command's bytes), and the command is published; nothing else happens between a
    status and its command (no simulator, no decoding in Python). Every status that arrives is
    queued and answered in order. Equal to the diagram path's controller, and so to the in-process
    run, sample for sample."""
    from ...core.compiled import native_module

    native = native_module()

    Ts, n = r.Ts, r.n_samples
    answerer, logs = compiled_answerer(r, msgs, lockstep, gravity_by)
    bus = lcm_bus(lcm_url, record)
    pending = []
    bus.Subscribe(status_channel(prefix), pending.append)
    channel = command_channel(prefix)
    log = BusLog()
    watch = RobotModeWatch(msgs, r.law.kinematics.num_q, log, bus, prefix, recover)
    k_first = None
    t_wall0 = last = time.perf_counter()

    def answer(data):
        """Answer one status; its sample k (or a negative code)."""
        nonlocal k_first
        k = answerer.answer(data)
        if k >= 0 or k == native.REPEAT:  # a new sample, or a repeated status (its command was lost): the command
            if k == native.REPEAT:
                answerer.restamp()
            bus.Publish(channel, answerer.command())
        if k >= 0:
            log.samples += 1
            if k_first is None:
                k_first = k
                log.events.append(started_event(answerer.utime0))
            if progress and k % 200 == 0:
                print(f"controller: t = {k * Ts:.3f} s", flush=True)
        elif k == native.UNREADABLE:
            log.events.append((max(answerer.k_done, 0) * Ts, "a status it cannot read (another size or type): ignored"))
        elif k in (native.CLOCK_BACK, native.CLOCK_JUMP):
            utime = msgs.sample_utime(msgs.status_type.decode(data))
            log.events.append((answerer.k_done * Ts, clock_fault(k == native.CLOCK_BACK, answerer.sample_utime, utime)))
            raise _Stop
        elif k == native.NO_POSE:
            q = msgs.measured(msgs.status_type.decode(data))[0]
            log.events.append((max(answerer.k_done, 0) * Ts, f"the joint positions {np.round(q, 6).tolist()} give no pose: stopped"))
            raise _Stop
        return k

    try:
        while answerer.k_done < n - 1 and not (until_s is not None and answerer.k_done * Ts >= until_s - 1e-9):
            bus.HandleSubscriptions(10)
            if not pending:
                quiet = status_timeout_s if answerer.k_done < 0 else QUIET_S
                if time.perf_counter() - last > quiet:
                    log.events.append((max(answerer.k_done, 0) * Ts, f"no status for {quiet:g} s: stopped"))
                    break
                continue
            last = time.perf_counter()
            batch, pending[:] = list(pending), []
            for data in batch:
                t0 = time.perf_counter()
                k = answer(data)
                log.latency_s.append(time.perf_counter() - t0)  # the controller's own share: the call and the publish
                if k >= 0:
                    watch.see(data, k * Ts)
                if until_s is not None and answerer.k_done * Ts >= until_s - 1e-9:
                    break
        if answerer.k_done >= 0 and until_s is None:
            answer_repeats_until_quiet(bus, pending.clear, lambda: native.REPEAT in [answer(data) for data in list(pending)])
    except _Stop:
        pass
    bus.close()
    k_done = answerer.k_done
    log.wall_s, log.sim_s = time.perf_counter() - t_wall0, (k_done + 1) * Ts
    signals = compiled_signals(r, logs, k_first, k_done)
    summary = dict(log.summary(), messages=msgs.name, channels=[status_channel(prefix), command_channel(prefix)],
                   gravity_by=gravity_by, path="compiled", **watch.summary())
    if out is not None:
        _write_controller_outputs(out, r, signals, summary)
    return signals, summary


class _Stop(Exception):
    """The compiled path stops (a robot clock fault, or a status whose q gives no pose)."""


def _write_controller_outputs(out, r, signals, summary):
    from ..outputs import ensure_writable_dir, write_json, write_signals_csv

    out = ensure_writable_dir(out)
    write_signals_csv(out / "signals.csv", r, signals)
    from ...core.metrics import total_effort
    from ..runner import coordinate_names, effort_peaks, error_metrics

    spec = r.robot.signal_spec()
    rotational = [u == "rad" for _, u in spec["e"]]  # (the metrics of run's metrics.json, by unit)
    mm, mrad = error_metrics(signals["t"], signals["e"], rotational)
    metrics = {"scenario": r.scenario.name, "law": r.scenario.controller.law, **effort_peaks(signals["tau"], [u for _, u in spec["tau"]]),
               "E_tot_N2s": total_effort(signals["t"], signals["tau"]), **mm, **mrad,
               **coordinate_names(rotational, r.robot.kinematics.task.error_components), "bus": summary}
    write_json(out / "metrics.json", metrics)

