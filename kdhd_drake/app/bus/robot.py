"""``kdhd-drake robot``: the scenario's plant as hardware on the bus (its status published, the
commands checked, counted and applied; the watchdog; lock-step or the wall clock)."""

from __future__ import annotations

import time

import numpy as np

from ...core.fci import joint_velocity_violation, torque_command_violation
from ...systems.gravity import with_gravity
from .driver_state import DriverState
from .messages import bus_setup
from .transport import DEFAULT_LCM_URL, BusLog, command_channel, lcm_bus, recover_channel, status_channel, utime_of, wall_utime


def _robot_diagram(r, internal_lcm, prefix, msgs, gravity_by="controller"):
    """The plant side of a scenario with Drake's LCM systems for ``msgs``: sensors -> status sender ->
    LcmPublisherSystem (the status, published when told), and LcmSubscriberSystem (on an internal
    bus fed with the commands that passed the checks) -> command receiver (torque) -> the plant's
    actuation; with ``gravity_by="robot"`` the robot adds tau_g(q), as Franka's FCI does."""
    from pydrake.systems.framework import DiagramBuilder, TriggerType
    from pydrake.systems.lcm import LcmPublisherSystem, LcmSubscriberSystem

    from ...scenario.diagram import add_plant_side

    builder = DiagramBuilder()
    side = add_plant_side(builder, r)
    nq = r.law.kinematics.num_q
    status_pub = builder.AddNamedSystem("status_publisher", LcmPublisherSystem.Make(
        channel=status_channel(prefix), lcm_type=msgs.status_type, lcm=internal_lcm, publish_triggers={TriggerType.kForced},
        use_cpp_serializer=True))
    subscriber = builder.AddNamedSystem("command_subscriber", LcmSubscriberSystem.Make(
        channel=command_channel(prefix), lcm_type=msgs.command_type, lcm=internal_lcm, use_cpp_serializer=True))
    torque, torque_commanded, torque_measured, torque_external = msgs.add_robot_io(builder, side, nq, status_pub, subscriber)
    # The estimated external torque (as FCI's tau_ext_hat_filtered): the scenario's momentum
    # observer's, or zero without one.
    if r.scenario.observer is not None:
        builder.Connect(builder.GetSubsystemByName("momentum_observer").GetOutputPort("tau_ext"), torque_external)
    else:
        from pydrake.systems.primitives import ConstantVectorSource

        builder.Connect(builder.AddSystem(ConstantVectorSource(np.zeros(nq))).get_output_port(), torque_external)
    # A command beyond the model's effort limits is saturated there (and counted by the program), and
    # the status reports the torque applied, not the one asked for.
    from pydrake.systems.primitives import Saturation

    limits = side.robot.plant.GetEffortUpperLimits()
    saturate = builder.AddNamedSystem("effort_limits", Saturation(-limits, limits))
    builder.Connect(torque, saturate.get_input_port())
    torque = saturate.get_output_port()
    builder.Connect(torque, torque_commanded)
    # The joints' torque as the drivers measure it (libfranka's tau_J, FRI's measured torque): what
    # the motors apply, with the gravity compensation the robot adds.
    applied = with_gravity(builder, r.law.kinematics, side.q_port, torque, +1.0) if gravity_by == "robot" else torque
    builder.Connect(applied, side.actuation.get_input_port())
    builder.Connect(applied, torque_measured)
    side.diagram = builder.Build()
    return side, status_pub



def run_robot(scenario, lcm_url: str = DEFAULT_LCM_URL, lockstep: bool = False, out=None, prefix: str | None = None,
              command_expiry_s: float | None = None, safe_damping: float = 50.0, lockstep_wait_s: float | None = None,
              start_timeout_s: float = 60.0, progress: bool = True, messages: str | None = None,
              gravity_by: str | None = None, record=None) -> dict:
    """``kdhd-drake robot``: the scenario's plant as hardware on the bus; returns the robot's log summary.
    The driver is the scenario's (:func:`~.messages.bus_setup`); ``messages`` (``iiwa`` or ``panda``),
    ``prefix``, ``command_expiry_s``, ``lockstep_wait_s`` and ``gravity_by`` (``robot``: add
    tau_g(q) to every command here, as Franka's FCI does) override it where given.

    The drivers' rules (RobotLocomotion's drake-franka-driver and drake-iiwa-driver): the last valid
    command is kept until it expires (Panda: its utime more than ``command_expiry_s`` from the wall
    clock, and one that arrives so is dropped with the held one; iiwa: that long since it arrived),
    then the robot holds itself until a new one comes; in real time the newest arrival wins,
    whatever its utime. ``max_consecutive_lost_cycles`` cycles in a row without a valid command (the
    FCI's 20), or a success rate below ``min_command_success_rate`` over the last 100: a reflex."""
    import bisect

    from pydrake.lcm import DrakeLcm
    from pydrake.systems.analysis import Simulator

    r, msgs, driver = bus_setup(scenario, messages, channel_prefix=prefix, gravity_by=gravity_by,
                                command_expiry_s=command_expiry_s, lockstep_wait_s=lockstep_wait_s)
    prefix, gravity_by = driver.channel_prefix, driver.gravity_by
    expiry_us, lockstep_wait_s = driver.command_expiry_s * 1e6, driver.lockstep_wait_s
    internal = DrakeLcm("memq://")  # the diagram's own bus: only checked commands reach it
    side, status_pub = _robot_diagram(r, internal, prefix, msgs, gravity_by)
    plant = side.robot.plant
    nq, Ts, n = r.law.kinematics.num_q, r.Ts, r.n_samples
    sim = Simulator(side.diagram)
    ctx = sim.get_mutable_context()
    plant_ctx = plant.GetMyMutableContextFromRoot(ctx)
    r.robot.set_start(side.robot, plant_ctx, r.reference.value(0.0).ravel())
    actuated = [plant.get_joint_actuator(i).joint() for i in plant.GetJointActuatorIndices()]
    effort_limits = plant.GetEffortUpperLimits()
    normal_damping = [j.GetDamping(plant_ctx) for j in actuated]
    bus = lcm_bus(lcm_url, record)
    inbox, outbox = [], []
    log = BusLog()
    answered = {}  # utime -> when its first valid command arrived
    known = {command_channel(prefix), status_channel(prefix), recover_channel(prefix)}

    def on_other(channel, data):
        if channel not in known and channel != "LCM_SELF_TEST":  # (DrakeLcm's own probe at start)
            log.reject(f"unknown channel {channel}", t_now[0])

    t_now = [0.0]
    # Every message is queued until handled (LcmBus), each command with its arrival time.
    bus.Subscribe(command_channel(prefix), lambda data: inbox.append((time.perf_counter(), data)))
    # A health fault (a joint at its limit, a loop opened) puts the robot in a reflex: safe, its
    # status still published, commands refused until an error recovery (any message on
    # PREFIX_RECOVER, as the driver's automatic error recovery), as a real robot does.
    state = DriverState(expiry_us, driver.min_command_success_rate, ages_from_utime=msgs.wall_clock_commands and not lockstep,
                        max_consecutive_lost=driver.max_consecutive_lost_cycles)
    bus.Subscribe(recover_channel(prefix), lambda data: state.ask_recovery())
    bus.SubscribeAllChannels(on_other)
    internal.Subscribe(status_channel(prefix), lambda data: outbox.append(data))
    sent_at, sent_wall = {}, []  # t_k's utime -> when its status was first sent; (wall utime, t_k's utime)

    def answers(cmd):
        """The status (its t_k utime) a command answers: its utime, or for a command stamped with the
        wall clock (``wall_clock_commands``, real time) the newest status sent before it."""
        if lockstep or not msgs.wall_clock_commands:
            return cmd.utime
        i = bisect.bisect_right(sent_wall, (cmd.utime, float("inf"))) - 1
        return sent_wall[i][1] if i >= 0 else None
    applied = {}  # lock-step: utime -> the bytes applied for it (a repeated status's second answer is the same)
    fci_rules = getattr(driver, "fci_rules", False)
    fci_last = [None]  # (t, torque) of the last command taken: the FCI's rate is from it (None: a motion's first)
    actuated_v = [j.velocity_start() for j in actuated]  # (where each actuated joint's velocity is in v)
    velocity_limits = plant.GetVelocityUpperLimits()[actuated_v]

    def driver_now_us():
        """The driver's clock: lock-step the robot's; in real time the wall's."""
        return utime_of(t_now[0]) if lockstep else wall_utime()

    def checked_commands(expected_utime):
        """The commands waiting in the inbox that pass the checks, (arrival, message, bytes) each;
        the others counted by reason. ``expected_utime``: lock-step's (the status answered); in
        real time any valid command is taken, the newest arrival last (the drivers' rule)."""
        while inbox:
            arrived, data = inbox.pop(0)
            try:
                cmd = msgs.command_type.decode(data)
            except Exception:  # noqa: BLE001 - bytes that do not decode are a bad message
                log.reject("undecodable", t)
                continue
            reason = msgs.validate(cmd, nq, expected_utime, None, None if lockstep else wall_utime())
            if reason and lockstep and applied.get(cmd.utime) == data:
                log.repeats += 1  # (the answer to a status repeated while the robot waited: applied already)
                continue
            if reason is None and state.in_reflex:
                reason = "in a reflex (an error recovery is needed)"
            if reason:
                log.reject(reason, t)
                if msgs.drops_held_on_expired and reason.startswith("stale utime (more than") and state.started and not state.safe:
                    # The Franka driver takes it, finds it expired and drops it with the one it held.
                    state.drop_held()
                    make_safe(t, "an expired command: the held one dropped with it (as the Franka driver), "
                                        f"gravity and joint damping {safe_damping:g} until a new one")
                continue
            if fci_rules:  # the FCI's: beyond a joint's torque range, or faster than 1000 N m/s, a reflex
                torque = np.asarray(cmd.joint_torque, dtype=float)
                last = fci_last[0]
                violation = torque_command_violation(torque, None if last is None else last[1], effort_limits,
                                                     cycles=1, dt=Ts if last is None else max(t - last[0], Ts))
                if violation:
                    log.reject(violation.split(":")[0], t)
                    reflex_now(t, violation)
                    continue
                fci_last[0] = (t, torque)
            over = np.flatnonzero(np.abs(np.asarray(cmd.joint_torque)) > effort_limits)
            if over.size:  # applied, saturated at the model's limits (the status says what was applied)
                log.saturated += 1
                if log.saturated <= 5:
                    log.events.append((t, f"a command beyond the effort limits on joint(s) {(over + 1).tolist()} "
                                          f"({np.round(np.asarray(cmd.joint_torque)[over], 3).tolist()} against "
                                          f"{effort_limits[over].tolist()}): saturated"))
            u = answers(cmd)
            if state.started and u is not None and u not in answered:  # (the first answer waits for the controller to start)
                log.latency_s.append(arrived - sent_at.get(u, arrived))  # status sent -> its first command here
            if u is not None:
                answered.setdefault(u, arrived)
            if lockstep:
                applied[cmd.utime] = data
            yield arrived, cmd, data

    def make_safe(t, why):
        """The safe state (the watchdog's, a reflex's): zero effort and joint damping, logged."""
        forward(msgs.zero_command(nq, utime_of(t_now[0])).encode())
        for j in actuated:
            j.SetDamping(plant_ctx, safe_damping)
        log.events.append((t, why))
        state.safe = True

    def resume(t):
        """A valid command in the safe state: the normal damping back, control resumed (not safe)."""
        for j, c in zip(actuated, normal_damping):
            j.SetDamping(plant_ctx, c)
        log.events.append((t, "a valid command: control resumed"))
        state.safe = False

    def forward(cmd_bytes):
        internal.Publish(command_channel(prefix), cmd_bytes)
        internal.HandleSubscriptions(0)

    def take(cmd, data, k):
        """A valid command: held (forwarded to the plant's receiver until the next), control
        resumed if the robot was holding itself."""
        state.hold(cmd.utime, driver_now_us(), k)
        forward(data)
        if state.safe:
            resume(t_now[0])

    def watchdog(t):
        """The held command expired: the robot holds itself (the drivers' gravity compensation and
        damping) until a new one comes."""
        now = driver_now_us()
        if state.expired(now):
            make_safe(t, f"watchdog: the held command expired ({state.held_age_us(now) * 1e-3:.1f} ms old, command_expiry = "
                         f"{expiry_us * 1e-3:g} ms): zero effort and joint damping {safe_damping:g}")

    faults = []
    if side.observer is not None:
        side.observer.faults = faults

    def reflex_now(t, why):
        state.enter_reflex()
        log.reflexes.append((t, why.split(":")[0].split(" (")[0]))
        make_safe(t, f"reflex: {why}; zero effort and joint damping {safe_damping:g}, "
                            "commands refused until an error recovery")

    def advance(target):
        """The plant to ``target``; a health fault found on the way is a reflex (the safe state,
        logged), and the plant goes on."""
        sim.AdvanceTo(target)
        while faults:
            reflex_now(ctx.get_time(), faults.pop(0))

    t_wall0 = time.perf_counter()
    # A discrete plant's state is constant between its steps: just before t_k it is already x(t_k).
    # The robot stops there, publishes the status of t_k, and forwards the command that answers it
    # to its subscriber, whose update (at the start of the next advance) precedes the plant's step
    # at t_k: the effort of sample k acts on [t_k, t_(k+1)), as in one diagram.
    before = min(1e-6 * Ts, 0.5 * (r.plant_step or Ts))
    for k in range(n):
        t = t_now[0] = k * Ts
        if fci_rules and state.started and not state.in_reflex:  # the FCI's safety controller on the measured velocity
            fast = joint_velocity_violation(plant.GetVelocities(plant_ctx)[actuated_v], velocity_limits)
            if fast:
                reflex_now(k * Ts, fast)
        if state.recover():  # the error recovery: the check on again, commands accepted, the window afresh
            fci_last[0] = None  # (a new motion: its first command has no rate)
            if side.observer is not None:
                side.observer.muted = False
            log.events.append((t, "error recovery: commands accepted again"))
        if k:
            advance(t - before)
        msgs.set_status_time(side.diagram, ctx, t)
        status_pub.ForcedPublish(status_pub.GetMyContextFromRoot(ctx))
        internal.HandleSubscriptions(0)
        utime = utime_of(t)
        # libfranka's robot mode: kMove while controlled (holding itself after an expired command is
        # still the driver's control), kReflex after a fault until its recovery, kIdle before the start.
        status = msgs.stamp_status(outbox[-1], utime, lockstep, state.mode, state.success_rate())
        outbox.clear()
        sent_at[utime] = time.perf_counter()
        if msgs.wall_clock_commands and not lockstep:
            sent_wall.append((msgs.status_type.decode(status).utime, utime))
        bus.Publish(status_channel(prefix), status)
        # The status is repeated while its command has not come: a controller may come (back) any
        # time, and UDP may lose a status or a command (the controller answers a repeat again).
        # Waiting: for the first command long; in lock-step for each command; in the safe state
        # briefly (a restarted controller answers the repeated status).
        # In real time the clock follows the wall's, safe or not: no wait (commands are taken as they come).
        wait = (start_timeout_s if not state.started else
                (lockstep_wait_s if lockstep and not state.safe else (0.05 if state.safe and lockstep else 0.0)))
        deadline = time.perf_counter() + wait
        repeat_at = time.perf_counter() + 0.02
        got = None
        while True:
            if time.perf_counter() > repeat_at:
                bus.Publish(status_channel(prefix), status)
                repeat_at += 0.02
            for got in checked_commands(utime if lockstep else None):
                pass  # (in real time the newest arrival wins: the last one is taken)
            if got or time.perf_counter() >= deadline:
                break
            bus.HandleSubscriptions(1)  # (wakes as a message comes: the queue is emptied at once)
        if got is not None:
            state.started = True
            take(got[1], got[2], k)
        elif state.started and lockstep:
            log.missed_deadlines += 1
            if log.missed_deadlines <= 5:
                log.events.append((t, "no valid command for this sample: the last one held"))
        watchdog(t)
        if k == 0:  # after the first command is forwarded: the subscriber's initialisation takes it in,
            sim.Initialize()  # so that the plant's first step already applies it (as in one diagram)
            t_wall0 = time.perf_counter()  # real time starts with control (not while waiting for a controller)
        log.samples += 1
        if not lockstep:  # real time: the plant steps on the wall clock, taking each new command at its next step
            h = r.plant_step or Ts
            steps = max(1, int(round(Ts / h)))
            for j in range(1, steps + 1):
                step_deadline = t_wall0 + t + j * h
                if time.perf_counter() > step_deadline:
                    log.overruns += 1
                while (now := time.perf_counter()) < step_deadline:
                    if bus.wait(step_deadline - now):  # (woken as a message comes: its arrival is its time)
                        bus.HandleSubscriptions(0)
                    for _, cmd, data in checked_commands(None):
                        take(cmd, data, k)
                watchdog(t + (j - 1) * h)
                if j < steps:
                    advance(t + j * h - before)
        lost = state.end_cycle(k)  # (the FCI's: a run of cycles without a valid command; ours: a low success rate)
        if lost:
            reflex_now(t, f"communication_constraints_violation ({lost})")
        if progress and k % 200 == 0:
            print(f"robot: t = {t:.3f} s{' (safe)' if state.safe else ''}", flush=True)
    log.unchecked = len(inbox)
    bus.close()
    advance(r.end_time + 1.5 * Ts)  # the last sample's step, and its logs (as simulate does)
    log.wall_s, log.sim_s = time.perf_counter() - t_wall0, n * Ts
    if not lockstep:  # a deadline missed: the command for a status came later than one period after it, or never
        first = min(answered, default=None)
        log.missed_deadlines = sum(1 for u, sent in sent_at.items() if first is not None and u >= first
                                   and answered.get(u, float("inf")) - sent > Ts)
    summary = dict(log.summary(), messages=msgs.name, channels=[status_channel(prefix), command_channel(prefix)],
                   gravity_by=gravity_by)
    if out is not None:
        _write_robot_log(out, side, ctx, summary, log.latency_s, Ts)
    return summary


def _write_robot_log(out, handles, ctx, summary, latencies_s=(), Ts=None):
    """robot_log.json (the summary), robot_signals.csv (what the robot's loggers saw), and, from a
    real-time run, latency.json (statistics and a histogram) and latency.png."""
    from ..outputs import ensure_writable_dir, write_csv, write_json

    out = ensure_writable_dir(out)
    write_json(out / "robot_log.json", summary)
    rows = []
    for name, logger in handles.loggers.items():
        log = logger.FindLog(ctx)
        rows.append((name, log.sample_times(), log.data().T))
    header, cols = ["t_s"], [rows[0][1][:, None]]
    for name, _, data in rows:
        header += [f"{name}_{j}" for j in range(data.shape[1])]
        cols.append(data)
    n = min(len(c) for c in cols)
    write_csv(out / "robot_signals.csv", header, np.hstack([c[:n] for c in cols]).tolist())
    lat = summary.get("latency_s")
    if lat:
        ms = np.asarray(latencies_s, dtype=float) * 1e3
        counts, edges = np.histogram(ms, bins=40, range=(0.0, max(float(ms.max()), Ts * 1e3 if Ts else 0.0)))
        write_json(out / "latency.json", {**lat, "histogram": {"edges_ms": edges.tolist(), "counts": counts.tolist()}})
        from ..figures import latency_figure

        latency_figure(out / "latency.png", edges, counts, lat, summary["missed_deadlines"], Ts)


