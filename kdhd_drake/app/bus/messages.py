"""The two message sets behind one protocol (what a robot and a controller program call to add,
stamp, read and check messages): Drake's ``lcmt_iiwa_*`` (:class:`IiwaMessages`) and ``lcmt_panda_*``
(:class:`PandaMessages`); and the driver a scenario names (:func:`bus_setup`)."""

from __future__ import annotations

import math

import numpy as np

from ...core.errors import ConfigError
from ...scenario.drivers import BUS_DRIVERS, DRIVERS, IiwaDriver, PandaDriver, driver_or_default, tags
from .transport import utime_check, utime_of, wall_utime

_LCM_SIZES = {"int8_t": 1, "int16_t": 2, "int32_t": 4, "int64_t": 8, "float": 4, "double": 8, "boolean": 1, "byte": 1}


def field_offsets(lcm_type, counts: dict) -> tuple[dict, int]:
    """({field: byte offset}, encoded size) of an LCM message of ``lcm_type`` whose arrays have the
    lengths ``counts`` gives (by the field that sizes them): its fields in order after the 8-byte
    fingerprint, big-endian, as LCM's encoding lays them (scalars and arrays of fixed-size types)."""
    offsets, at = {}, 8
    for name, kind, dims in zip(lcm_type.__slots__, lcm_type.__typenames__, lcm_type.__dimensions__):
        if kind not in _LCM_SIZES:
            raise ValueError(f"{lcm_type.__name__}.{name}: a {kind} has no fixed size")
        length = 1
        for d in dims or ():
            length *= counts[d] if isinstance(d, str) else int(d)
        offsets[name] = at
        at += _LCM_SIZES[kind] * length
    return offsets, at


def fingerprint(lcm_type) -> int:
    return int.from_bytes(lcm_type._get_packed_fingerprint(), "big")


class IiwaMessages:
    """``lcmt_iiwa_status`` / ``lcmt_iiwa_command`` in torque-only mode, through Drake's iiwa systems
    (any joint count). Status ``utime``: the sample time t_k (lock-step and real time); command
    ``utime``: the status time it answers."""

    name = "iiwa"
    wall_clock_commands = False  # real time: a command's utime is the status's it answers
    drops_held_on_expired = False  # (the iiwa driver's expiry counts from a command's arrival, not its utime)
    # The fields the compiled answer reads and writes (kdhd_drake.app.bus.controller): the sample's
    # utime, q and q_dot of a status; a command's utime and torques.
    status_fields = ("utime", "joint_position_measured", "joint_velocity_estimated")
    status_counts = ("num_joints",)
    command_fields = ("utime", "joint_torque")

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
        return utime_check(msg.utime, expected_utime, newest_utime)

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
        builder.Connect(zeros.get_output_port(), sender.GetInputPort("position_commanded"))
        builder.Connect(side.q_port, sender.GetInputPort("position_measured"))
        builder.Connect(side.q_dot_port, sender.GetInputPort("velocity_estimated"))
        receiver = builder.AddNamedSystem("command_receiver", IiwaCommandReceiver(nq, IiwaControlMode.kTorqueOnly))
        builder.Connect(subscriber.get_output_port(), receiver.GetInputPort("lcmt_iiwa_command"))
        builder.Connect(side.q_port, receiver.GetInputPort("position_measured"))
        builder.ExportInput(sender.GetInputPort("time_measured"), "time")
        return (receiver.GetOutputPort("torque"), sender.GetInputPort("torque_commanded"), sender.GetInputPort("torque_measured"),
                sender.GetInputPort("torque_external"))

    def set_status_time(self, diagram, ctx, t):
        # IiwaStatusSender truncates time x 1e6: half a microsecond more makes it exact. (The
        # port is fixed once; later samples change its value.)
        value = [utime_of(t) * 1e-6 + 0.5e-6]
        if self._time_in is None:
            self._time_in = diagram.GetInputPort("time").FixValue(ctx, value)
        else:
            self._time_in.GetMutableData().set_value(value)

    def stamp_status(self, data, utime_k, lockstep, robot_mode=None, success_rate=None):
        return data  # (its utime is t_k already; the iiwa's status has no mode or rate)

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

    def stamp_command(self, data, lockstep, sample_utime):
        return data  # (its utime is the status's it answers already)


# libfranka's franka::RobotMode, in its order (the driver sends it as a number).
ROBOT_MODES = {"other": 0, "idle": 1, "move": 2, "guiding": 3, "reflex": 4, "user_stopped": 5, "automatic_error_recovery": 6}


class PandaMessages:
    """``lcmt_panda_status`` / ``lcmt_panda_command`` in torque mode, through Drake's Panda systems,
    as RobotLocomotion's Franka driver speaks them (channels ``PANDA_STATUS`` / ``PANDA_COMMAND``).
    Status ``utime``: the wall clock in real time (as the driver), t_k in lock-step;
    ``robot_utime``: the robot's own clock, t_k. Command ``utime``: t_k of the status it answers in
    lock-step, the wall clock in real time (the driver refuses a command more than
    ``COMMAND_EXPIRY_US`` from its clock); ``control_mode_expected`` = torque, no positions or
    velocities."""

    name = "panda"
    wall_clock_commands = True  # real time: a command's utime is the wall clock when it was sent
    drops_held_on_expired = True  # the Franka driver takes an expired command and drops it with the one it held
    status_fields = ("robot_utime", "joint_position", "joint_velocity")
    status_counts = ("num_joints",)
    command_fields = ("utime", "joint_torque")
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
        return utime_check(msg.utime, expected_utime, newest_utime)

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
        return (receiver.GetOutputPort("torque"), sender.GetInputPort("torque_commanded"), sender.GetInputPort("torque_measured"),
                sender.GetInputPort("torque_external"))

    def set_status_time(self, diagram, ctx, t):
        pass  # (stamped in stamp_status)

    def stamp_status(self, data, utime_k, lockstep, robot_mode=None, success_rate=None):
        """The driver's stamps: ``utime`` (t_k in lock-step, the wall clock in real time),
        ``robot_utime`` the robot's clock, the control mode it runs, and where given its
        ``robot_mode`` (libfranka's franka::RobotMode as a number: :data:`ROBOT_MODES`) and the
        measured ``control_command_success_rate`` (valid commands over the last 100 cycles)."""
        m = self.status_type.decode(data)
        m.utime = utime_k if lockstep else wall_utime()
        m.robot_utime = utime_k
        m.control_mode = self.torque_mode
        if robot_mode is not None:
            m.robot_mode = ROBOT_MODES[robot_mode]
        if success_rate is not None:
            m.control_command_success_rate = float(success_rate)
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

    def stamp_command(self, data, lockstep, sample_utime):
        """In lock-step the robot's clock of the status it answers (``sample_utime``: the
        controller's own time starts at its first status), in real time the wall clock."""
        m = self.command_type.decode(data)
        m.utime = sample_utime if lockstep else wall_utime()
        return m.encode()


def compiled_layout(msgs, nq: int) -> dict:
    """What the compiled answer needs to read a status and write a command of ``msgs`` for ``nq``
    joints: the status's size and fingerprint and the offsets of its fields, a command template
    (a zero command) and the offsets of its utime and torques."""
    st, st_size = field_offsets(msgs.status_type, {c: nq for c in msgs.status_counts})
    template = msgs.zero_command(nq, 0)
    counts = {name: getattr(template, name) for name, kind in zip(template.__slots__, template.__typenames__)
              if kind in ("int32_t", "int16_t", "int8_t") and isinstance(getattr(template, name), int)}
    cmd, cmd_size = field_offsets(msgs.command_type, counts)
    data = template.encode()
    assert len(data) == cmd_size, (len(data), cmd_size)
    t, q, v = msgs.status_fields
    return {"status_size": st_size, "status_fingerprint": fingerprint(msgs.status_type), "off_time": st[t], "off_q": st[q],
            "off_v": st[v], "command": data, "off_command_utime": cmd[msgs.command_fields[0]], "off_torque": cmd[msgs.command_fields[1]]}


MESSAGES = {IiwaDriver: IiwaMessages, PandaDriver: PandaMessages}  # the message set of each bus driver (scenario.drivers)


def declare_message_set(driver: type, messages: type) -> None:
    """The message set a driver declared with scenario.drivers.declare_driver speaks: a class with
    :class:`IiwaMessages`' methods (often a subclass of one of the two, with its own ``name``)."""
    if driver not in BUS_DRIVERS:
        raise ConfigError("driver", getattr(driver, "__name__", driver), f"a declared bus driver ({tags(BUS_DRIVERS)})")
    MESSAGES[driver] = messages


def scenario_driver(r):
    """The driver of the resolved scenario ``r``: its own, or by default its robot's
    (``Robot.default_driver``: the Panda's for the Panda model, the iiwa's for every other robot)."""
    if r.scenario.driver is not None:
        if type(r.scenario.driver) not in MESSAGES:
            raise ConfigError("driver", f"!{type(r.scenario.driver).__name__}", (
                f"a bus driver ({tags(BUS_DRIVERS)}) for kdhd-drake robot / controller; a !LibfrankaDriver runs "
                "with kdhd-drake franka"))
    return driver_or_default(r.scenario.driver, r.robot.default_driver)


def bus_setup(scenario, messages: str | None = None, **overrides):
    """What both programs start from: (the resolved scenario, its message set, its driver). The
    driver is the scenario's (:func:`scenario_driver`), another variant when ``messages`` names one
    (``iiwa`` or ``panda``, the command line's --messages; its defaults), and then each of
    ``overrides`` that is not None (``channel_prefix``, ``gravity_by``, ``command_expiry_s``,
    ``lockstep_wait_s``: the command line's flags) replaces the driver's field."""
    import dataclasses

    from ...scenario.drivers import GRAVITY_BY
    from ...scenario.resolve import resolve

    r = resolve(scenario)
    driver = scenario_driver(r)
    if messages is not None:
        if messages not in DRIVERS:
            raise ConfigError("--messages", messages, f"one of {sorted(DRIVERS)}")
        if type(driver) is not DRIVERS[messages]:
            driver = DRIVERS[messages]()
    driver = dataclasses.replace(driver, **{k: v for k, v in overrides.items() if v is not None})
    if driver.gravity_by not in GRAVITY_BY:
        raise ConfigError("driver.gravity_by", driver.gravity_by, f"one of {', '.join(GRAVITY_BY)} (who adds tau_g(q) to the effort)")
    if not (isinstance(driver.command_expiry_s, (int, float)) and driver.command_expiry_s > 0):
        raise ConfigError("driver.command_expiry_s", driver.command_expiry_s, "a time in seconds > 0")
    if not (isinstance(driver.min_command_success_rate, (int, float)) and 0 <= driver.min_command_success_rate <= 1):
        raise ConfigError("driver.min_command_success_rate", driver.min_command_success_rate, "a rate in [0, 1]")
    n_lost = driver.max_consecutive_lost_cycles
    if isinstance(n_lost, bool) or not isinstance(n_lost, int) or n_lost < 0:
        raise ConfigError("driver.max_consecutive_lost_cycles", n_lost, "a whole number of cycles >= 0 (0: none)")
    if not driver.lockstep_wait_s > 0:
        raise ConfigError("driver.lockstep_wait_s", driver.lockstep_wait_s, "a time in seconds > 0")
    if not driver.channel_prefix:
        raise ConfigError("driver.channel_prefix", driver.channel_prefix, "a channel prefix (e.g. KDHD or PANDA)")
    return r, MESSAGES[type(driver)](), driver
