"""``kdhd-drake robot``: the scenario's plant as hardware on the bus (its status published, the
commands checked, counted and applied; the watchdog; lock-step or the wall clock)."""

from __future__ import annotations

import bisect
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
    r, msgs, driver = bus_setup(scenario, messages, channel_prefix=prefix, gravity_by=gravity_by,
                                command_expiry_s=command_expiry_s, lockstep_wait_s=lockstep_wait_s)
    robot = BusRobot(r, msgs, driver, lcm_url, lockstep, safe_damping, start_timeout_s, record)
    summary = robot.run(progress)
    if out is not None:
        _write_robot_log(out, robot.side, robot.ctx, summary, robot.log.latency_s, r.Ts)
    return summary


class BusRobot:
    """The simulated robot on the bus: the plant as hardware (its diagram, stepped sample by sample),
    the driver's state and rules (:class:`~.driver_state.DriverState`, the FCI's checks where the
    driver has them), and the bus. :meth:`run` is the robot's loop; each other method is one of
    its acts (the checks of the waiting commands, the safe state, a reflex, the watchdog)."""

    def __init__(self, r, msgs, driver, lcm_url, lockstep: bool, safe_damping: float, start_timeout_s: float, record=None):
        from pydrake.lcm import DrakeLcm
        from pydrake.systems.analysis import Simulator

        self.r, self.msgs, self.driver, self.lockstep = r, msgs, driver, lockstep
        self.safe_damping, self.start_timeout_s = safe_damping, start_timeout_s
        self.prefix = driver.channel_prefix
        self.expiry_us = driver.command_expiry_s * 1e6
        self.internal = DrakeLcm("memq://")  # the diagram's own bus: only checked commands reach it
        self.side, self.status_pub = _robot_diagram(r, self.internal, self.prefix, msgs, driver.gravity_by)
        plant = self.plant = self.side.robot.plant
        self.nq, self.Ts = r.law.kinematics.num_q, r.Ts
        self.sim = Simulator(self.side.diagram)
        self.ctx = self.sim.get_mutable_context()
        self.plant_ctx = plant.GetMyMutableContextFromRoot(self.ctx)
        r.robot.set_start(self.side.robot, self.plant_ctx, r.reference.value(0.0).ravel())
        self.actuated = [plant.get_joint_actuator(i).joint() for i in plant.GetJointActuatorIndices()]
        self.effort_limits = plant.GetEffortUpperLimits()
        self.normal_damping = [j.GetDamping(self.plant_ctx) for j in self.actuated]
        self.actuated_v = [j.velocity_start() for j in self.actuated]  # (where each actuated joint's velocity is in v)
        self.velocity_limits = plant.GetVelocityUpperLimits()[self.actuated_v]
        self.fci_rules = getattr(driver, "fci_rules", False)
        self.bus = lcm_bus(lcm_url, record)
        self.inbox, self.outbox = [], []
        self.log = BusLog()
        self.t = 0.0  # the sample's time t_k
        self.answered = {}  # utime -> when its first valid command arrived
        self.applied = {}  # lock-step: utime -> the bytes applied for it (a repeated status's second answer is the same)
        self.sent_at, self.sent_wall = {}, []  # t_k's utime -> when its status was first sent; (wall utime, t_k's utime)
        self.known = {command_channel(self.prefix), status_channel(self.prefix), recover_channel(self.prefix)}
        # Every message is queued until handled (LcmBus), each command with its arrival time.
        self.bus.Subscribe(command_channel(self.prefix), lambda data: self.inbox.append((time.perf_counter(), data)))
        # A health fault (a joint at its limit, a loop opened) puts the robot in a reflex: safe, its
        # status still published, commands refused until an error recovery (any message on
        # PREFIX_RECOVER, as the driver's automatic error recovery), as a real robot does.
        self.state = DriverState(self.expiry_us, driver.min_command_success_rate,
                                 ages_from_utime=msgs.wall_clock_commands and not lockstep,
                                 max_consecutive_lost=driver.max_consecutive_lost_cycles)
        self.bus.Subscribe(recover_channel(self.prefix), lambda data: self.state.ask_recovery())
        self.bus.SubscribeAllChannels(self.on_other)
        self.internal.Subscribe(status_channel(self.prefix), lambda data: self.outbox.append(data))
        self.faults = []
        if self.side.observer is not None:
            self.side.observer.faults = self.faults

    def on_other(self, channel, data):
        if channel not in self.known and channel != "LCM_SELF_TEST":  # (DrakeLcm's own probe at start)
            self.log.reject(f"unknown channel {channel}", self.t)

    def answers(self, cmd):
        """The status (its t_k utime) a command answers: its utime, or for a command stamped with the
        wall clock (``wall_clock_commands``, real time) the newest status sent before it."""
        if self.lockstep or not self.msgs.wall_clock_commands:
            return cmd.utime
        i = bisect.bisect_right(self.sent_wall, (cmd.utime, float("inf"))) - 1
        return self.sent_wall[i][1] if i >= 0 else None

    def driver_now_us(self):
        """The driver's clock: lock-step the robot's; in real time the wall's."""
        return utime_of(self.t) if self.lockstep else wall_utime()

    def checked_commands(self, expected_utime):
        """The commands waiting in the inbox that pass the checks, (arrival, message, bytes) each;
        the others counted by reason. ``expected_utime``: lock-step's (the status answered); in
        real time any valid command is taken, the newest arrival last (the drivers' rule)."""
        msgs, log, state, t = self.msgs, self.log, self.state, self.t
        while self.inbox:
            arrived, data = self.inbox.pop(0)
            try:
                cmd = msgs.command_type.decode(data)
            except Exception:  # noqa: BLE001 - bytes that do not decode are a bad message
                log.reject("undecodable", t)
                continue
            reason = msgs.validate(cmd, self.nq, expected_utime, None, None if self.lockstep else wall_utime())
            if reason and self.lockstep and self.applied.get(cmd.utime) == data:
                log.repeats += 1  # (the answer to a status repeated while the robot waited: applied already)
                continue
            if reason is None and state.in_reflex:
                reason = "in a reflex (an error recovery is needed)"
            if reason:
                log.reject(reason, t)
                if msgs.drops_held_on_expired and reason.startswith("stale utime (more than") and state.started and not state.safe:
                    # The Franka driver takes it, finds it expired and drops it with the one it held.
                    state.drop_held()
                    self.make_safe(t, "an expired command: the held one dropped with it (as the Franka driver), "
                                      f"gravity and joint damping {self.safe_damping:g} until a new one")
                continue
            if self.fci_rules:  # the FCI's: beyond a joint's torque range, or faster than 1000 N m/s, a reflex
                torque = np.asarray(cmd.joint_torque, dtype=float)
                last = state.last_taken
                violation = torque_command_violation(torque, None if last is None else last[1], self.effort_limits,
                                                     cycles=1, dt=self.Ts if last is None else max(t - last[0], self.Ts))
                if violation:
                    log.reject(violation.split(":")[0], t)
                    self.reflex_now(t, violation)
                    continue
                state.last_taken = (t, torque)
            over = np.flatnonzero(np.abs(np.asarray(cmd.joint_torque)) > self.effort_limits)
            if over.size:  # applied, saturated at the model's limits (the status says what was applied)
                log.saturated += 1
                if log.saturated <= 5:
                    log.events.append((t, f"a command beyond the effort limits on joint(s) {(over + 1).tolist()} "
                                          f"({np.round(np.asarray(cmd.joint_torque)[over], 3).tolist()} against "
                                          f"{self.effort_limits[over].tolist()}): saturated"))
            u = self.answers(cmd)
            if state.started and u is not None and u not in self.answered:  # (the first answer waits for the controller to start)
                log.latency_s.append(arrived - self.sent_at.get(u, arrived))  # status sent -> its first command here
            if u is not None:
                self.answered.setdefault(u, arrived)
            if self.lockstep:
                self.applied[cmd.utime] = data
            yield arrived, cmd, data

    def make_safe(self, t, why):
        """The safe state (the watchdog's, a reflex's): zero effort and joint damping, logged."""
        self.forward(self.msgs.zero_command(self.nq, utime_of(self.t)).encode())
        for j in self.actuated:
            j.SetDamping(self.plant_ctx, self.safe_damping)
        self.log.events.append((t, why))
        self.state.safe = True

    def resume(self, t):
        """A valid command in the safe state: the normal damping back, control resumed (not safe)."""
        for j, c in zip(self.actuated, self.normal_damping):
            j.SetDamping(self.plant_ctx, c)
        self.log.events.append((t, "a valid command: control resumed"))
        self.state.safe = False

    def forward(self, cmd_bytes):
        self.internal.Publish(command_channel(self.prefix), cmd_bytes)
        self.internal.HandleSubscriptions(0)

    def take(self, cmd, data, k):
        """A valid command: held (forwarded to the plant's receiver until the next), control
        resumed if the robot was holding itself."""
        self.state.hold(cmd.utime, self.driver_now_us(), k)
        self.forward(data)
        if self.state.safe:
            self.resume(self.t)

    def watchdog(self, t):
        """The held command expired: the robot holds itself (the drivers' gravity compensation and
        damping) until a new one comes."""
        now = self.driver_now_us()
        if self.state.expired(now):
            self.make_safe(t, f"watchdog: the held command expired ({self.state.held_age_us(now) * 1e-3:.1f} ms old, "
                              f"command_expiry = {self.expiry_us * 1e-3:g} ms): zero effort and joint damping {self.safe_damping:g}")

    def reflex_now(self, t, why):
        self.state.enter_reflex()
        self.log.reflexes.append((t, why.split(":")[0].split(" (")[0]))
        self.make_safe(t, f"reflex: {why}; zero effort and joint damping {self.safe_damping:g}, "
                          "commands refused until an error recovery")

    def advance(self, target):
        """The plant to ``target``; a health fault found on the way is a reflex (the safe state,
        logged), and the plant goes on."""
        self.sim.AdvanceTo(target)
        while self.faults:
            self.reflex_now(self.ctx.get_time(), self.faults.pop(0))

    def publish_status(self, k) -> bytes:
        """Sample k's status, stamped by the driver and published (returned for its repeats)."""
        t, msgs = self.t, self.msgs
        msgs.set_status_time(self.side.diagram, self.ctx, t)
        self.status_pub.ForcedPublish(self.status_pub.GetMyContextFromRoot(self.ctx))
        self.internal.HandleSubscriptions(0)
        utime = utime_of(t)
        # libfranka's robot mode: kMove while controlled (holding itself after an expired command is
        # still the driver's control), kReflex after a fault until its recovery, kIdle before the start.
        status = msgs.stamp_status(self.outbox[-1], utime, self.lockstep, self.state.mode, self.state.success_rate())
        self.outbox.clear()
        self.sent_at[utime] = time.perf_counter()
        if msgs.wall_clock_commands and not self.lockstep:
            self.sent_wall.append((msgs.status_type.decode(status).utime, utime))
        self.bus.Publish(status_channel(self.prefix), status)
        return status

    def wait_for_command(self, status):
        """The status repeated while its command has not come: a controller may come (back) any time,
        and UDP may lose a status or a command (the controller answers a repeat again). Waiting: for
        the first command long; in lock-step for each command; in the safe state briefly (a
        restarted controller answers the repeated status); in real time not at all (the clock
        follows the wall's, safe or not: commands are taken as they come). The last valid
        (arrival, message, bytes), or None."""
        state = self.state
        wait = (self.start_timeout_s if not state.started else
                (self.driver.lockstep_wait_s if self.lockstep and not state.safe else (0.05 if state.safe and self.lockstep else 0.0)))
        deadline = time.perf_counter() + wait
        repeat_at = time.perf_counter() + 0.02
        got = None
        while True:
            if time.perf_counter() > repeat_at:
                self.bus.Publish(status_channel(self.prefix), status)
                repeat_at += 0.02
            for got in self.checked_commands(utime_of(self.t) if self.lockstep else None):
                pass  # (in real time the newest arrival wins: the last one is taken)
            if got or time.perf_counter() >= deadline:
                return got
            self.bus.HandleSubscriptions(1)  # (wakes as a message comes: the queue is emptied at once)

    def step_in_real_time(self, k, t_wall0, before):
        """Real time: the plant steps on the wall clock through sample k, taking each new command at its next step."""
        t = self.t
        h = self.r.plant_step or self.Ts
        steps = max(1, int(round(self.Ts / h)))
        for j in range(1, steps + 1):
            step_deadline = t_wall0 + t + j * h
            if time.perf_counter() > step_deadline:
                self.log.overruns += 1
            while (now := time.perf_counter()) < step_deadline:
                if self.bus.wait(step_deadline - now):  # (woken as a message comes: its arrival is its time)
                    self.bus.HandleSubscriptions(0)
                for _, cmd, data in self.checked_commands(None):
                    self.take(cmd, data, k)
            self.watchdog(t + (j - 1) * h)
            if j < steps:
                self.advance(t + j * h - before)

    def run(self, progress: bool = True) -> dict:
        """The robot's loop over the scenario's samples; the log's summary."""
        r, state, log, Ts = self.r, self.state, self.log, self.Ts
        t_wall0 = time.perf_counter()
        # A discrete plant's state is constant between its steps: just before t_k it is already x(t_k).
        # The robot stops there, publishes the status of t_k, and forwards the command that answers it
        # to its subscriber, whose update (at the start of the next advance) precedes the plant's step
        # at t_k: the effort of sample k acts on [t_k, t_(k+1)), as in one diagram.
        before = min(1e-6 * Ts, 0.5 * (r.plant_step or Ts))
        for k in range(r.n_samples):
            t = self.t = k * Ts
            if self.fci_rules and state.started and not state.in_reflex:  # the FCI's safety controller on the measured velocity
                fast = joint_velocity_violation(self.plant.GetVelocities(self.plant_ctx)[self.actuated_v], self.velocity_limits)
                if fast:
                    self.reflex_now(t, fast)
            if state.recover():  # the error recovery: the check on again, commands accepted, the window afresh
                if self.side.observer is not None:
                    self.side.observer.muted = False
                log.events.append((t, "error recovery: commands accepted again"))
            if k:
                self.advance(t - before)
            got = self.wait_for_command(self.publish_status(k))
            if got is not None:
                state.started = True
                self.take(got[1], got[2], k)
            elif state.started and self.lockstep:
                log.missed_deadlines += 1
                if log.missed_deadlines <= 5:
                    log.events.append((t, "no valid command for this sample: the last one held"))
            self.watchdog(t)
            if k == 0:  # after the first command is forwarded: the subscriber's initialisation takes it in,
                self.sim.Initialize()  # so that the plant's first step already applies it (as in one diagram)
                t_wall0 = time.perf_counter()  # real time starts with control (not while waiting for a controller)
            log.samples += 1
            if not self.lockstep:
                self.step_in_real_time(k, t_wall0, before)
            lost = state.end_cycle(k)  # (the FCI's: a run of cycles without a valid command; ours: a low success rate)
            if lost:
                self.reflex_now(t, f"communication_constraints_violation ({lost})")
            if progress and k % 200 == 0:
                print(f"robot: t = {t:.3f} s{' (safe)' if state.safe else ''}", flush=True)
        log.unchecked = len(self.inbox)
        self.bus.close()
        self.advance(r.end_time + 1.5 * Ts)  # the last sample's step, and its logs (as simulate does)
        log.wall_s, log.sim_s = time.perf_counter() - t_wall0, r.n_samples * Ts
        if not self.lockstep:  # a deadline missed: the command for a status came later than one period after it, or never
            first = min(self.answered, default=None)
            log.missed_deadlines = sum(1 for u, sent in self.sent_at.items() if first is not None and u >= first
                                       and self.answered.get(u, float("inf")) - sent > Ts)
        return dict(log.summary(), messages=self.msgs.name, channels=[status_channel(self.prefix), command_channel(self.prefix)],
                    gravity_by=self.driver.gravity_by)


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


