"""Out of the simulator: the controller and the simulated robot as two programs on an LCM bus, in
Drake's own message types, lock-step or in real time, with a watchdog on the robot's side.

Messages (Drake's, through Drake's systems of ``pydrake.manipulation``):

* ``lcmt_panda_status`` / ``lcmt_panda_command`` in torque mode for the Panda, as its Franka
  driver speaks them (:class:`PandaMessages`); ``lcmt_iiwa_status`` / ``lcmt_iiwa_command`` in
  torque-only mode for any other robot (Drake's iiwa systems take a joint count, every value a
  double: :class:`IiwaMessages`).
* Channels ``<prefix>_STATUS`` (robot -> controller) and ``<prefix>_COMMAND`` (controller ->
  robot), ``prefix`` ``PANDA`` (the driver's) or ``KDHD``.
* Fields, units, signs and clocks: each message set's docstring, and docs/bridge.md. Efforts are
  positive along each joint's axis (the plant's actuation), in the robot's actuator order.
* Gravity: ``gravity_by="robot"`` leaves tau_g(q) out of the command and has the robot add it, as
  Franka's FCI does (:mod:`kdhd_drake.systems.gravity`).

Clocks:

* ``lockstep``: the robot publishes the status of t_k and advances one control period only once
  the command answering it (its ``utime``) has arrived, so a run is deterministic and equals
  ``kdhd-drake run``'s, signal for signal. If none arrives within ``lockstep_wait_s`` of wall time
  the sample counts as missed.
* real time (default): both sides paced by the wall clock; the robot publishes at every control
  period and applies the newest valid command, held (zero-order hold).

Watchdog (robot side): with no valid command for ``command_timeout_samples`` periods, the robot
applies the safe behaviour, zero effort plus joint damping (-``safe_damping`` q_dot), and logs
when and why; a valid command afterwards resumes control. Bad messages (wrong sizes, NaN, a
position-mode command, a stale ``utime``) are counted, never applied, and reported. A controller
restarted mid-run starts from the robot's current state, its history filled as at a first sample.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..core.errors import ConfigError

DEFAULT_LCM_URL = "udpm://239.241.129.92:20185?ttl=0"  # UDP multicast that stays on this machine (ttl = 0)
CHANNEL_PREFIX = "KDHD"


def lcm_bus(url: str):
    """A DrakeLcm on ``url``; multicast must keep ttl = 0 unless the user says otherwise."""
    from pydrake.lcm import DrakeLcm

    if not isinstance(url, str) or not url or "://" not in url:
        raise ConfigError("--lcm", url, "an LCM URL, e.g. udpm://239.241.129.92:20185?ttl=0 or memq://")
    return DrakeLcm(url)


@dataclass
class BridgeLog:
    """What a side of the bus saw: events (time, what), rejected messages by reason, latencies."""

    events: list = field(default_factory=list)
    rejected: dict = field(default_factory=dict)
    latency_s: list = field(default_factory=list)
    missed_deadlines: int = 0
    overruns: int = 0  # real time: periods the robot's own loop took longer than Ts
    samples: int = 0
    wall_s: float = 0.0
    sim_s: float = 0.0

    def reject(self, reason: str, t: float):
        self.rejected[reason] = self.rejected.get(reason, 0) + 1
        if self.rejected[reason] <= 5:
            self.events.append((t, f"rejected a command: {reason}"))

    def summary(self) -> dict:
        lat = np.asarray(self.latency_s, dtype=float)
        out = {"samples": self.samples, "missed_deadlines": self.missed_deadlines, "overruns": self.overruns,
               "rejected": self.rejected,
               "events": [{"t_s": t, "what": w} for t, w in self.events], "wall_s": self.wall_s, "sim_s": self.sim_s,
               "real_time_factor": self.sim_s / self.wall_s if self.wall_s > 0 else None}
        if lat.size:
            out["latency_s"] = {"median": float(np.median(lat)), "p99": float(np.percentile(lat, 99)), "max": float(lat.max()),
                                "count": int(lat.size)}
        return out


def _status_channel(prefix):
    return f"{prefix}_STATUS"


def _command_channel(prefix):
    return f"{prefix}_COMMAND"


def utime_of(t: float) -> int:
    return int(round(t * 1e6))


def _utime_check(utime, expected_utime, newest_utime):
    if expected_utime is not None and utime != expected_utime:
        return "stale utime" if utime < expected_utime else "a utime from the future"
    if newest_utime is not None and utime <= newest_utime:
        return "stale utime"
    return None


def wall_utime() -> int:
    """The wall clock [us since the epoch], as the Panda driver stamps its status and checks commands."""
    return time.time_ns() // 1000


class IiwaMessages:
    """``lcmt_iiwa_status`` / ``lcmt_iiwa_command`` in torque-only mode, through Drake's iiwa systems
    (any joint count). Status ``utime``: the sample time t_k (lock-step and real time); command
    ``utime``: the status time it answers."""

    name = "iiwa"
    default_prefix = CHANNEL_PREFIX
    wall_clock_commands = False  # real time: a command's utime is the status's it answers

    def __init__(self):
        from drake import lcmt_iiwa_command, lcmt_iiwa_status

        self.status_type, self.command_type = lcmt_iiwa_status, lcmt_iiwa_command
        self._time_in = None  # the robot diagram's fixed "time" input, once set

    def validate(self, msg, nq, expected_utime=None, newest_utime=None, now_utime=None):
        """The reason a command must not be applied, or None: a wrong size, a non-finite torque, a
        position-mode command, a utime that answers no status (or an older one than the newest applied)."""
        if msg.num_joints != 0:
            return "position mode (num_joints != 0): torque only"
        if msg.num_torques != nq or len(msg.joint_torque) != nq:
            return f"wrong size ({msg.num_torques} torques for {nq} joints)"
        if not all(math.isfinite(v) for v in msg.joint_torque):
            return "a torque that is not finite"
        return _utime_check(msg.utime, expected_utime, newest_utime)

    def zero_command(self, nq, utime):
        m = self.command_type()
        m.utime, m.num_joints, m.joint_position, m.num_torques, m.joint_torque = utime, 0, [], nq, [0.0] * nq
        return m

    def add_robot_io(self, builder, side, nq, status_pub, subscriber):
        """Status sender and command receiver between the plant side and the LCM systems; returns the
        receiver's torque port."""
        from pydrake.manipulation import IiwaCommandReceiver, IiwaControlMode, IiwaStatusSender
        from pydrake.systems.primitives import ConstantVectorSource

        sender = builder.AddNamedSystem("status_sender", IiwaStatusSender(nq))
        builder.Connect(sender.get_output_port(), status_pub.get_input_port())
        zeros = builder.AddSystem(ConstantVectorSource(np.zeros(nq)))
        for name in ("position_commanded", "torque_measured", "torque_external"):
            builder.Connect(zeros.get_output_port(), sender.GetInputPort(name))
        builder.Connect(side.q_port, sender.GetInputPort("position_measured"))
        builder.Connect(side.q_dot_port, sender.GetInputPort("velocity_estimated"))
        receiver = builder.AddNamedSystem("command_receiver", IiwaCommandReceiver(nq, IiwaControlMode.kTorqueOnly))
        builder.Connect(subscriber.get_output_port(), receiver.GetInputPort("lcmt_iiwa_command"))
        builder.Connect(side.q_port, receiver.GetInputPort("position_measured"))
        builder.ExportInput(sender.GetInputPort("time_measured"), "time")
        return receiver.GetOutputPort("torque"), sender.GetInputPort("torque_commanded")

    def set_status_time(self, diagram, ctx, t):
        # IiwaStatusSender truncates time x 1e6: half a microsecond more makes it exact. (The
        # port is fixed once; later samples change its value.)
        value = [utime_of(t) * 1e-6 + 0.5e-6]
        if self._time_in is None:
            self._time_in = diagram.GetInputPort("time").FixValue(ctx, value)
        else:
            self._time_in.GetMutableData().set_value(value)

    def stamp_status(self, data, utime_k, lockstep):
        return data  # (its utime is t_k already)

    def sample_utime(self, status):
        return status.utime

    def measured(self, status):
        return np.array(status.joint_position_measured), np.array(status.joint_velocity_estimated)

    def add_controller_io(self, builder, nq, subscriber):
        """The status receiver after the subscriber; returns it and its q, q_dot ports."""
        from pydrake.manipulation import IiwaStatusReceiver

        receiver = builder.AddNamedSystem("status_receiver", IiwaStatusReceiver(nq))
        builder.Connect(subscriber.get_output_port(), receiver.get_input_port())
        return receiver, receiver.GetOutputPort("position_measured"), receiver.GetOutputPort("velocity_estimated")

    def receiver_utime(self, receiver, rctx):
        """The utime of the status the receiver holds (the command's stamp comes from it)."""
        return utime_of(receiver.GetOutputPort("time_measured").Eval(rctx)[0])

    def add_command_sender(self, builder, nq, receiver, torque_port, publisher):
        from pydrake.manipulation import IiwaCommandSender, IiwaControlMode
        from pydrake.systems.primitives import Adder, ConstantVectorSource

        sender = builder.AddNamedSystem("command_sender", IiwaCommandSender(nq, IiwaControlMode.kTorqueOnly))
        builder.Connect(torque_port, sender.GetInputPort("torque"))
        # The command's utime is the status's it answers. IiwaCommandSender truncates time x 1e6 to
        # whole microseconds, and k Ts x 1e6 can fall a hair below the integer: half a microsecond more
        # makes the truncation exact.
        half_us = builder.AddSystem(ConstantVectorSource([0.5e-6]))
        stamp = builder.AddNamedSystem("command_time", Adder(2, 1))
        builder.Connect(receiver.GetOutputPort("time_measured"), stamp.get_input_port(0))
        builder.Connect(half_us.get_output_port(), stamp.get_input_port(1))
        builder.Connect(stamp.get_output_port(), sender.GetInputPort("time"))
        builder.Connect(sender.get_output_port(), publisher.get_input_port())

    def stamp_command(self, data, lockstep):
        return data


class PandaMessages:
    """``lcmt_panda_status`` / ``lcmt_panda_command`` in torque mode, through Drake's Panda systems,
    as RobotLocomotion's Franka driver speaks them (channels ``PANDA_STATUS`` / ``PANDA_COMMAND``).
    Status ``utime``: the wall clock in real time (as the driver), t_k in lock-step;
    ``robot_utime``: the robot's own clock, t_k. Command ``utime``: t_k of the status it answers in
    lock-step, the wall clock in real time (the driver refuses a command more than
    ``COMMAND_EXPIRY_US`` from its clock); ``control_mode_expected`` = torque, no positions or
    velocities."""

    name = "panda"
    default_prefix = "PANDA"
    wall_clock_commands = True  # real time: a command's utime is the wall clock when it was sent
    COMMAND_EXPIRY_US = 100_000  # the driver's --expire_sec default, 0.1 s

    def __init__(self):
        from drake import lcmt_panda_command, lcmt_panda_status

        self.status_type, self.command_type = lcmt_panda_status, lcmt_panda_command
        self.torque_mode = lcmt_panda_status.CONTROL_MODE_TORQUE

    def validate(self, msg, nq, expected_utime=None, newest_utime=None, now_utime=None):
        """As :meth:`IiwaMessages.validate`, with the driver's checks: torque mode expected, no
        positions or velocities, and in real time a utime within 0.1 s of the wall clock."""
        if msg.control_mode_expected != self.torque_mode or msg.num_joint_position != 0 or msg.num_joint_velocity != 0:
            return "position mode (not a torque-only command)"
        if msg.num_joint_torque != nq or len(msg.joint_torque) != nq:
            return f"wrong size ({msg.num_joint_torque} torques for {nq} joints)"
        if not all(math.isfinite(v) for v in msg.joint_torque):
            return "a torque that is not finite"
        if now_utime is not None and abs(now_utime - msg.utime) > self.COMMAND_EXPIRY_US:
            return "stale utime (more than 0.1 s from the wall clock)"
        return _utime_check(msg.utime, expected_utime, newest_utime)

    def zero_command(self, nq, utime):
        m = self.command_type()
        m.utime, m.num_joint_position, m.joint_position, m.num_joint_velocity, m.joint_velocity = utime, 0, [], 0, []
        m.num_joint_torque, m.joint_torque, m.control_mode_expected = nq, [0.0] * nq, self.torque_mode
        return m

    def add_robot_io(self, builder, side, nq, status_pub, subscriber):
        from pydrake.manipulation import PandaCommandReceiver, PandaControlMode, PandaStatusSender

        sender = builder.AddNamedSystem("status_sender", PandaStatusSender(nq))
        builder.Connect(sender.get_output_port(), status_pub.get_input_port())
        builder.Connect(side.q_port, sender.GetInputPort("position_measured"))
        builder.Connect(side.q_dot_port, sender.GetInputPort("velocity_measured"))
        receiver = builder.AddNamedSystem("command_receiver", PandaCommandReceiver(nq, PandaControlMode.kTorque))
        builder.Connect(subscriber.get_output_port(), receiver.GetInputPort("lcmt_panda_command"))
        builder.Connect(side.q_port, receiver.GetInputPort("position_measured"))
        return receiver.GetOutputPort("torque"), sender.GetInputPort("torque_commanded")

    def set_status_time(self, diagram, ctx, t):
        pass  # (stamped in stamp_status)

    def stamp_status(self, data, utime_k, lockstep):
        m = self.status_type.decode(data)
        m.utime = utime_k if lockstep else wall_utime()
        m.robot_utime = utime_k
        m.control_mode = self.torque_mode
        return m.encode()

    def sample_utime(self, status):
        return status.robot_utime

    def measured(self, status):
        return np.array(status.joint_position), np.array(status.joint_velocity)

    def add_controller_io(self, builder, nq, subscriber):
        from pydrake.manipulation import PandaStatusReceiver

        receiver = builder.AddNamedSystem("status_receiver", PandaStatusReceiver(nq))
        builder.Connect(subscriber.get_output_port(), receiver.get_input_port())
        return receiver, receiver.GetOutputPort("position_measured"), receiver.GetOutputPort("velocity_measured")

    def receiver_utime(self, receiver, rctx):
        return None  # (no time output; the command is stamped with the controller's own t_k)

    def add_command_sender(self, builder, nq, receiver, torque_port, publisher):
        from pydrake.manipulation import PandaCommandSender, PandaControlMode

        # PandaCommandSender stamps the controller's own time (t_k plus a hair, truncated to t_k).
        sender = builder.AddNamedSystem("command_sender", PandaCommandSender(nq, PandaControlMode.kTorque))
        builder.Connect(torque_port, sender.GetInputPort("torque"))
        builder.Connect(sender.get_output_port(), publisher.get_input_port())

    def stamp_command(self, data, lockstep):
        if lockstep:
            return data
        m = self.command_type.decode(data)
        m.utime = wall_utime()
        return m.encode()


MESSAGES = {"iiwa": IiwaMessages, "panda": PandaMessages}


def messages_for(scenario_resolved, name: str | None = None):
    """The message set ``name`` (``iiwa``/``panda``), or by default the Panda's for the Panda model and
    the iiwa's for every other robot."""
    if name is None:
        serial = getattr(scenario_resolved.scenario, "serial", None)
        from ..robots.panda_model import URDF_NAME

        name = "panda" if scenario_resolved.scenario.robot == "serial" and getattr(serial, "model", None) == URDF_NAME else "iiwa"
    if name not in MESSAGES:
        raise ConfigError("--messages", name, f"one of {sorted(MESSAGES)}")
    return MESSAGES[name]()


def _robot_diagram(r, internal_lcm, prefix, msgs, gravity_by="controller"):
    """The plant side of a scenario with Drake's LCM systems for ``msgs``: sensors -> status sender ->
    LcmPublisherSystem (the status, published when told), and LcmSubscriberSystem (on an internal
    bus fed with the commands that passed the checks) -> command receiver (torque) -> the plant's
    actuation; with ``gravity_by="robot"`` the robot adds tau_g(q), as Franka's FCI does."""
    from pydrake.systems.framework import DiagramBuilder, TriggerType
    from pydrake.systems.lcm import LcmPublisherSystem, LcmSubscriberSystem

    from ..scenario.diagram import add_plant_side

    builder = DiagramBuilder()
    side = add_plant_side(builder, r)
    nq = r.law.kinematics.num_q
    status_pub = builder.AddNamedSystem("status_publisher", LcmPublisherSystem.Make(
        channel=_status_channel(prefix), lcm_type=msgs.status_type, lcm=internal_lcm, publish_triggers={TriggerType.kForced},
        use_cpp_serializer=True))
    subscriber = builder.AddNamedSystem("command_subscriber", LcmSubscriberSystem.Make(
        channel=_command_channel(prefix), lcm_type=msgs.command_type, lcm=internal_lcm, use_cpp_serializer=True))
    torque, torque_commanded = msgs.add_robot_io(builder, side, nq, status_pub, subscriber)
    builder.Connect(torque, torque_commanded)
    builder.Connect(_with_gravity(builder, r, side.q_port, torque, +1.0) if gravity_by == "robot" else torque,
                    side.actuation.get_input_port())
    side.diagram = builder.Build()
    return side, status_pub


def _with_gravity(builder, r, q_port, torque_port, sign):
    """torque + sign tau_g(q) (tau_g from the scenario's kinematics, the one the controller uses)."""
    from ..systems.gravity import GravityEffortAdder

    add = builder.AddSystem(GravityEffortAdder(r.law.kinematics, sign))
    builder.Connect(torque_port, add.GetInputPort("tau"))
    builder.Connect(q_port, add.GetInputPort("q"))
    return add.GetOutputPort("tau_out")


GRAVITY_BY = ("controller", "robot")


def _resolve_for_bus(scenario, messages, prefix, gravity_by):
    """What both programs start from: (the resolved scenario, its message set, the channel prefix),
    ``gravity_by`` checked."""
    from ..scenario.resolve import resolve

    if gravity_by not in GRAVITY_BY:
        raise ConfigError("--gravity-by", gravity_by, f"one of {', '.join(GRAVITY_BY)} (who adds tau_g(q) to the effort)")
    r = resolve(scenario)
    msgs = messages_for(r, messages)
    return r, msgs, prefix or msgs.default_prefix


def run_robot(scenario, lcm_url: str = DEFAULT_LCM_URL, lockstep: bool = False, out=None, prefix: str | None = None,
              command_timeout_samples: int = 3, safe_damping: float = 50.0, lockstep_wait_s: float = 5.0,
              start_timeout_s: float = 60.0, progress: bool = True, messages: str | None = None,
              gravity_by: str = "controller") -> dict:
    """``kdhd-drake robot``: the scenario's plant as hardware on the bus; returns the robot's log summary.
    ``messages``: ``iiwa`` or ``panda`` (default: by robot, :func:`messages_for`); ``gravity_by``:
    ``robot`` to add tau_g(q) to every command here, as Franka's FCI does."""
    import bisect

    from pydrake.lcm import DrakeLcm
    from pydrake.systems.analysis import Simulator


    r, msgs, prefix = _resolve_for_bus(scenario, messages, prefix, gravity_by)
    internal = DrakeLcm("memq://")  # the diagram's own bus: only checked commands reach it
    side, status_pub = _robot_diagram(r, internal, prefix, msgs, gravity_by)
    plant = side.robot.plant
    nq, Ts, n = r.law.kinematics.num_q, r.Ts, r.n_samples
    sim = Simulator(side.diagram)
    ctx = sim.get_mutable_context()
    plant_ctx = plant.GetMyMutableContextFromRoot(ctx)
    r.robot.set_start(side.robot, plant_ctx, r.reference.value(0.0).ravel())
    actuated = [plant.get_joint_actuator(i).joint() for i in plant.GetJointActuatorIndices()]
    normal_damping = [j.GetDamping(plant_ctx) for j in actuated]
    bus = lcm_bus(lcm_url)
    inbox, outbox = [], []
    log = BridgeLog()
    answered = {}  # utime -> when its first valid command arrived
    known = {_command_channel(prefix), _status_channel(prefix)}

    def on_other(channel, data):
        if channel not in known and channel != "LCM_SELF_TEST":  # (DrakeLcm's own probe at start)
            log.reject(f"unknown channel {channel}", t_now[0])

    t_now = [0.0]
    # DrakeLcm queues one message per subscription between two HandleSubscriptions and drops what
    # comes while it is full: the commands get a subscription of their own, so that no other
    # traffic (the robot's own status, looped back; other channels) can push one out.
    bus.Subscribe(_command_channel(prefix), lambda data: inbox.append((time.perf_counter(), data)))
    bus.SubscribeAllChannels(on_other)
    internal.Subscribe(_status_channel(prefix), lambda data: outbox.append(data))
    sent_at, sent_wall = {}, []  # t_k's utime -> when its status was first sent; (wall utime, t_k's utime)

    def answers(cmd):
        """The status (its t_k utime) a command answers: its utime, or for a command stamped with the
        wall clock (``wall_clock_commands``, real time) the newest status sent before it."""
        if lockstep or not msgs.wall_clock_commands:
            return cmd.utime
        i = bisect.bisect_right(sent_wall, (cmd.utime, float("inf"))) - 1
        return sent_wall[i][1] if i >= 0 else None
    safe, last_valid_k, newest, started = False, -1, -1, False

    def checked_commands(expected_utime, newest_utime):
        """The commands waiting in the inbox that pass the checks, (arrival, message, bytes) each;
        the others counted by reason. ``expected_utime``: lock-step's; ``newest_utime``: real time's,
        which the caller advances between commands."""
        while inbox:
            arrived, data = inbox.pop(0)
            try:
                cmd = msgs.command_type.decode(data)
            except Exception:  # noqa: BLE001 - bytes that do not decode are a bad message
                log.reject("undecodable", t)
                continue
            reason = msgs.validate(cmd, nq, expected_utime, newest_utime, None if lockstep else wall_utime())
            if reason:
                log.reject(reason, t)
                continue
            u = answers(cmd)
            if started and u is not None:  # (the first answer waits for the controller to start: not a latency)
                log.latency_s.append(arrived - sent_at.get(u, arrived))  # status sent -> its command here
            if u is not None:
                answered.setdefault(u, arrived)
            newest_utime = max(cmd.utime, newest_utime if newest_utime is not None else cmd.utime)
            yield arrived, cmd, data

    def forward(cmd_bytes):
        internal.Publish(_command_channel(prefix), cmd_bytes)
        internal.HandleSubscriptions(0)

    t_wall0 = time.perf_counter()
    # A discrete plant's state is constant between its steps: just before t_k it is already x(t_k).
    # The robot stops there, publishes the status of t_k, and forwards the command that answers it
    # to its subscriber, whose update (at the start of the next advance) precedes the plant's step
    # at t_k: the effort of sample k acts on [t_k, t_(k+1)), as in one diagram.
    before = min(1e-6 * Ts, 0.5 * (r.plant_step or Ts))
    for k in range(n):
        t = t_now[0] = k * Ts
        if k:
            sim.AdvanceTo(t - before)
        msgs.set_status_time(side.diagram, ctx, t)
        status_pub.ForcedPublish(status_pub.GetMyContextFromRoot(ctx))
        internal.HandleSubscriptions(0)
        utime = utime_of(t)
        status = msgs.stamp_status(outbox[-1], utime, lockstep)
        outbox.clear()
        sent_at[utime] = time.perf_counter()
        if msgs.wall_clock_commands and not lockstep:
            sent_wall.append((msgs.status_type.decode(status).utime, utime))
        bus.Publish(_status_channel(prefix), status)
        # The status is repeated while its command has not come: a controller may come (back) any
        # time, and UDP may lose a status or a command (the controller answers a repeat again).
        # Waiting: for the first command long; in lock-step for each command; in the safe state
        # briefly (a restarted controller answers the repeated status).
        wait = start_timeout_s if not started else (lockstep_wait_s if lockstep and not safe else (0.05 if safe else 0.0))
        deadline = time.perf_counter() + wait
        repeat_at = time.perf_counter() + 0.02
        got = None
        while True:
            if time.perf_counter() > repeat_at:
                bus.Publish(_status_channel(prefix), status)
                repeat_at += 0.02
            for got in checked_commands(utime if lockstep else None, None if lockstep else newest):
                pass
            if got or time.perf_counter() >= deadline:
                break
            bus.HandleSubscriptions(1)  # (wakes as a message comes: the queue is emptied at once)
        if got is not None:
            arrived, cmd, data = got
            started = True
            newest, last_valid_k = cmd.utime, k
            forward(data)
            if safe:
                safe = False
                for j, c in zip(actuated, normal_damping):
                    j.SetDamping(plant_ctx, c)
                log.events.append((t, "a valid command: control resumed"))
        elif started and lockstep:
            log.missed_deadlines += 1
            if log.missed_deadlines <= 5:
                log.events.append((t, "no valid command for this sample: the last one held"))
        if started and not safe and k - last_valid_k >= command_timeout_samples:
            safe = True
            forward(msgs.zero_command(nq, utime).encode())
            for j in actuated:
                j.SetDamping(plant_ctx, safe_damping)
            log.events.append((t, f"watchdog: no valid command for {k - last_valid_k} samples (command_timeout = "
                                  f"{command_timeout_samples} x Ts): zero effort and joint damping {safe_damping:g}"))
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
                while time.perf_counter() < step_deadline:
                    bus.HandleSubscriptions(0)
                    for _, cmd, data in checked_commands(None, newest):
                        newest, last_valid_k = cmd.utime, k
                        if not safe:
                            forward(data)
                    time.sleep(0.0001)
                if j < steps:
                    sim.AdvanceTo(t + j * h - before)
        if progress and k % 200 == 0:
            print(f"robot: t = {t:.3f} s{' (safe)' if safe else ''}", flush=True)
    sim.AdvanceTo(r.end_time + 1.5 * Ts)  # the last sample's step, and its logs (as simulate does)
    log.wall_s, log.sim_s = time.perf_counter() - t_wall0, n * Ts
    if not lockstep:  # a deadline missed: the command for a status came later than one period after it, or never
        first = min(answered, default=None)
        log.missed_deadlines = sum(1 for u, sent in sent_at.items() if first is not None and u >= first
                                   and answered.get(u, float("inf")) - sent > Ts)
    summary = dict(log.summary(), messages=msgs.name, channels=[_status_channel(prefix), _command_channel(prefix)],
                   gravity_by=gravity_by)
    if out is not None:
        _write_robot_log(out, side, ctx, summary, log.latency_s, Ts)
    return summary


def _write_robot_log(out, handles, ctx, summary, latencies_s=(), Ts=None):
    """robot_log.json (the summary), robot_signals.csv (what the robot's loggers saw), and, from a
    real-time run, latency.json (statistics and a histogram) and latency.png."""
    from .outputs import ensure_writable_dir, save_figure, write_csv, write_json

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
        from .figures import plt

        fig, ax = plt.subplots(figsize=(6, 3.2))
        ax.bar(edges[:-1], counts, width=np.diff(edges), align="edge", color="tab:blue")
        if Ts:
            ax.axvline(Ts * 1e3, color="tab:red", lw=1, label=f"Ts = {Ts * 1e3:g} ms (a deadline)")
            ax.legend()
        ax.set_xlabel("status sent -> its command at the robot [ms]")
        ax.set_ylabel("commands")
        ax.set_yscale("log")
        ax.set_title(f"latency: median {lat['median'] * 1e3:.2f} ms, 99th percentile {lat['p99'] * 1e3:.2f} ms, "
                     f"{summary['missed_deadlines']} missed", fontsize=9)
        fig.tight_layout()
        save_figure(fig, out / "latency.png", dpi=110)
        plt.close(fig)


def _controller_diagram(r, lcm, internal_lcm, prefix, msgs, gravity_by="controller"):
    """The controller side with Drake's LCM systems for ``msgs``: LcmSubscriberSystem -> status
    receiver -> ImpedanceController (with its reference) -> command sender -> LcmPublisherSystem
    (the command, published when told, on ``internal_lcm``: the program stamps and forwards it).
    With ``gravity_by="robot"`` the command leaves tau_g(q) out (the arm adds it, as FCI does)."""
    from pydrake.systems.framework import DiagramBuilder, TriggerType
    from pydrake.systems.lcm import LcmPublisherSystem, LcmSubscriberSystem

    from ..scenario.diagram import add_controller_side

    builder = DiagramBuilder()
    nq = r.law.kinematics.num_q
    subscriber = builder.AddNamedSystem("status_subscriber", LcmSubscriberSystem.Make(
        channel=_status_channel(prefix), lcm_type=msgs.status_type, lcm=lcm, use_cpp_serializer=True))
    receiver, q_port, q_dot_port = msgs.add_controller_io(builder, nq, subscriber)
    side = add_controller_side(builder, r, q_port, q_dot_port)
    torque = side.controller.GetOutputPort("actuation")
    if gravity_by == "robot":
        torque = _with_gravity(builder, r, q_port, torque, -1.0)
    publisher = builder.AddNamedSystem("command_publisher", LcmPublisherSystem.Make(
        channel=_command_channel(prefix), lcm_type=msgs.command_type, lcm=internal_lcm, publish_triggers={TriggerType.kForced},
        use_cpp_serializer=True))
    msgs.add_command_sender(builder, nq, receiver, torque, publisher)
    side.diagram = builder.Build()
    return side, receiver, publisher, (q_port, q_dot_port)


def run_controller(scenario, lcm_url: str = DEFAULT_LCM_URL, lockstep: bool = False, out=None, prefix: str | None = None,
                   status_timeout_s: float = 60.0, progress: bool = True, until_s: float | None = None,
                   messages: str | None = None, gravity_by: str = "controller"):
    """``kdhd-drake controller``: the controller diagram on the bus, answering every status with a
    command; returns its logged signals (a dict of arrays by signal name) and its log summary.
    ``until_s``: stop (as a crash would) after answering the status of that time; ``messages``,
    ``gravity_by``: as :func:`run_robot`'s (the two sides must agree)."""
    from pydrake.lcm import DrakeLcm
    from pydrake.systems.analysis import Simulator


    r, msgs, prefix = _resolve_for_bus(scenario, messages, prefix, gravity_by)
    bus = lcm_bus(lcm_url)
    internal = DrakeLcm("memq://")
    side, receiver, publisher, (q_port, q_dot_port) = _controller_diagram(r, bus, internal, prefix, msgs, gravity_by)
    Ts, n = r.Ts, r.n_samples
    sim = Simulator(side.diagram)
    ctx = sim.get_mutable_context()
    times, newest, last_command = [], {}, []

    def on_status(data):
        msg = msgs.status_type.decode(data)
        q, q_dot = msgs.measured(msg)
        times.append(msg.utime)
        newest.update(utime=msgs.sample_utime(msg), q=q, q_dot=q_dot)

    def on_command(data):
        last_command[:] = [data]

    bus.Subscribe(_status_channel(prefix), on_status)
    internal.Subscribe(_command_channel(prefix), on_command)

    def publish(again=False):
        """The command for the newest sample (computed once; sent again on a repeated status)."""
        if not again:
            publisher.ForcedPublish(publisher.GetMyContextFromRoot(ctx))
            internal.HandleSubscriptions(0)
        if last_command:
            bus.Publish(_command_channel(prefix), msgs.stamp_command(last_command[0], lockstep))

    log = BridgeLog()
    initialized, k_done = False, -1
    eps = 1e-6 * Ts
    t_wall0 = last = time.perf_counter()
    while k_done < n - 1 and not (until_s is not None and k_done * Ts >= until_s - 1e-9):
        bus.HandleSubscriptions(10)
        if not times:
            if time.perf_counter() - last > status_timeout_s:
                log.events.append((max(k_done, 0) * Ts, f"no status for {status_timeout_s:g} s: stopped"))
                break
            continue
        last = time.perf_counter()
        k = int(round(newest["utime"] * 1e-6 / Ts))  # the newest status (the subscriber holds the newest too)
        times.clear()
        if k == k_done:  # a repeated status: its command was lost, send it again
            publish(again=True)
            continue
        if k < k_done:
            continue
        if not initialized:  # a first status, maybe mid-run: start there, the history as at a first sample
            ctx.SetTime(k * Ts - 2 * eps)
            sim.Initialize()
            initialized = True
            if k > 0:
                log.events.append((k * Ts, "started mid-run: the history starts from this sample"))
        # The subscriber takes the newest status in (an update at the next step), then the
        # controller samples at t_k.
        for attempt in range(1, 50):
            sim.AdvanceTo(k * Ts - eps / attempt)
            rctx = receiver.GetMyContextFromRoot(ctx)
            if (np.array_equal(q_port.Eval(rctx), newest["q"]) and np.array_equal(q_dot_port.Eval(rctx), newest["q_dot"])
                    and msgs.receiver_utime(receiver, rctx) in (None, newest["utime"])):
                break
            bus.HandleSubscriptions(1)
        sim.AdvanceTo(k * Ts + eps)
        publish()
        k_done = k
        log.samples += 1
        if progress and k % 200 == 0:
            print(f"controller: t = {k * Ts:.3f} s", flush=True)
    # The last command may be lost like any other: answer the robot's repeats of the last status
    # until it has gone quiet for a while.
    quiet_until = time.perf_counter() + 0.3
    while k_done >= 0 and time.perf_counter() < quiet_until and until_s is None:
        times.clear()
        bus.HandleSubscriptions(10)
        if times and int(round(newest["utime"] * 1e-6 / Ts)) == k_done:
            publish(again=True)
            quiet_until = time.perf_counter() + 0.3
    sim.AdvanceTo(max(k_done, 0) * Ts + Ts + eps)  # so that the last sample is logged (a logger sees sample k at t_(k+1))
    log.wall_s, log.sim_s = time.perf_counter() - t_wall0, (k_done + 1) * Ts
    signals = side.signals(ctx)
    summary = dict(log.summary(), messages=msgs.name, channels=[_status_channel(prefix), _command_channel(prefix)],
                   gravity_by=gravity_by)
    if out is not None:
        _write_controller_outputs(out, r, signals, summary)
    return signals, summary


def _write_controller_outputs(out, r, signals, summary):
    from .outputs import ensure_writable_dir, write_json, write_signals_csv

    out = ensure_writable_dir(out)
    write_signals_csv(out / "signals.csv", r, signals)
    from ..core.metrics import integral_absolute_error, max_abs, total_effort

    peaks, units = max_abs(signals["tau"]), [u for _, u in r.robot.signal_spec()["tau"]]
    metrics = {"scenario": r.scenario.name, "law": r.scenario.controller.law, "tau_max": peaks.tolist(), "tau_unit": units,
               "E_tot_N2s": total_effort(signals["t"], signals["tau"]),
               "iae": (integral_absolute_error(signals["t"], signals["e"]) * 1e3).tolist(), "bridge": summary}
    write_json(out / "metrics.json", metrics)
