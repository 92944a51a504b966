"""``kdhd-drake replay LOG SCENARIO``: a session recorded on the bus (``--record``, an LCM log as
``lcm-logger`` writes it) fed to the scenario's controller offline: each recorded status, in the
order it came, through the compiled path's answer, and its command set beside the recorded one.
How a session on a real robot is debugged at a desk."""

from __future__ import annotations

from pathlib import Path

from ...core.errors import ConfigError
from .messages import bus_setup
from .transport import command_channel, status_channel


def replay(log_path, scenario, out=None, lockstep: bool = True, messages: str | None = None, prefix: str | None = None,
           gravity_by: str | None = None) -> dict:
    """Replay the statuses of the LCM log ``log_path`` through ``scenario``'s controller (the
    compiled path: its law, its reference, the same answer as on the bus); returns a summary (how
    many statuses, samples answered, recorded commands and how many of them the replay gives bit
    for bit, the first that differs) and, with ``out``, writes signals.csv, metrics.json and
    replay.json there. ``lockstep``: the session's mode (a real-time Panda session's commands carry
    the wall clock, which no replay repeats: their torques are compared instead)."""
    import lcm

    from .controller import compiled_answerer, compiled_path, compiled_signals

    path = Path(log_path)
    if not path.is_file():
        raise ConfigError("LOG", str(log_path), "an LCM log file (kdhd-drake robot/controller --record FILE)")
    r, msgs, driver = bus_setup(scenario, messages, channel_prefix=prefix, gravity_by=gravity_by)
    if not compiled_path(r):
        raise ConfigError("controller.implementation", r.scenario.controller.implementation,
                          "the compiled law without hardware effects or a gain schedule (the replay is the compiled path's)")
    answerer, logs = compiled_answerer(r, msgs, lockstep, driver.gravity_by)
    st, cmd = status_channel(driver.channel_prefix), command_channel(driver.channel_prefix)
    try:
        events = [(e.channel, bytes(e.data)) for e in lcm.EventLog(str(path), "r")]
    except (OSError, ValueError) as err:
        raise ConfigError("LOG", str(log_path), f"an LCM log file ({err})") from err
    from ...core.compiled import native_module

    native = native_module()

    recorded, produced, statuses, repeated, k_first = [], {}, 0, 0, None
    wall_stamped = msgs.wall_clock_commands and not lockstep
    for channel, data in events:
        if channel == cmd:
            recorded.append(data)
        elif channel == st:
            statuses += 1
            k = answerer.answer(data)
            repeated += k == native.REPEAT  # (the robot sends a status again while it waits for its command)
            if k >= 0:
                k_first = k if k_first is None else k_first
                produced.setdefault(msgs.command_type.decode(answerer.command()).utime if not wall_stamped else k,
                                    answerer.command())
    # A recorded command answers the status whose clock it carries (lock-step, and the iiwa's): the
    # replay's for that status is compared byte for byte (the torques alone for wall-clock stamps).
    same, compared, first_difference = 0, 0, None
    if not wall_stamped:
        for data in recorded:
            utime = msgs.command_type.decode(data).utime
            if utime in produced:
                compared += 1
                if produced[utime] == data:
                    same += 1
                elif first_difference is None:
                    first_difference = utime
    summary = {"log": str(path), "statuses": statuses, "statuses_repeated": repeated,
               "samples": answerer.k_done + 1 - (k_first or 0),
               "recorded_commands": len(recorded), "compared": compared, "equal_bit_for_bit": same,
               "first_difference_utime": first_difference, "channels": [st, cmd]}
    if out is not None:
        from ..outputs import ensure_writable_dir, write_json
        from .controller import _write_controller_outputs

        out = ensure_writable_dir(out)
        _write_controller_outputs(out, r, compiled_signals(r, logs, k_first, answerer.k_done), dict(summary, path="replay"))
        write_json(out / "replay.json", summary)
    return summary
