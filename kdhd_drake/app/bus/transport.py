"""The bus itself: an LCM URL that stays on this machine, what a program saw on it (its log), the
channel names, and the clocks a message is stamped with."""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ...core.errors import ConfigError

DEFAULT_LCM_URL = "udpm://239.241.129.92:20185?ttl=0"  # UDP multicast that stays on this machine (ttl = 0)


class LcmBus:
    """The programs' bus on LCM's own Python binding (``lcm``): every message a subscription
    receives is queued until it is handled (DrakeLcm keeps one per subscription between two
    ``HandleSubscriptions`` and drops the rest, so that of two commands back to back only the first
    was seen), handled in the order it came; and :meth:`wait` blocks on the socket for a message or
    a deadline, to the microsecond (DrakeLcm's timeouts are whole milliseconds). DrakeLcm's method
    names, so that a program reads the same."""

    def __init__(self, url: str, record=None):
        import lcm

        self._lcm = lcm.LCM(url)
        self._subscriptions = []
        self._log = None
        if record is not None:  # every message on the bus (the program's own too: multicast loops back), as lcm-logger writes them
            self._log = lcm.EventLog(str(record), "w", overwrite=True)
            self.SubscribeAllChannels(lambda channel, data: self._log.write_event(wall_utime(), channel, data))

    def close(self) -> None:
        """Close the recording, if any (what was handled is in it)."""
        if self._log is not None:
            self._log.close()
            self._log = None

    def Publish(self, channel: str, data: bytes) -> None:
        self._lcm.publish(channel, data)

    def _keep(self, subscription):
        subscription.set_queue_capacity(0)  # (no limit: a program handles its queue every period)
        self._subscriptions.append(subscription)

    def Subscribe(self, channel: str, handler) -> None:
        """``handler(data)`` for each message on ``channel`` (a regular expression, as LCM's)."""
        self._keep(self._lcm.subscribe(channel, lambda _channel, data: handler(data)))

    def SubscribeAllChannels(self, handler) -> None:
        """``handler(channel, data)`` for each message on any channel."""
        self._keep(self._lcm.subscribe(".*", handler))

    def HandleSubscriptions(self, timeout_millis: int) -> int:
        """Handle every message waiting (the first waited for up to ``timeout_millis``); how many."""
        n = 0
        if self._lcm.handle_timeout(int(timeout_millis)) > 0:
            n = 1
            while self._lcm.handle_timeout(0) > 0:
                n += 1
        return n

    def wait(self, timeout_s: float) -> bool:
        """Block until a message can be read or ``timeout_s`` has passed (select on the socket);
        True if one can."""
        import select

        return bool(select.select([self._lcm.fileno()], [], [], max(0.0, timeout_s))[0])


def lcm_bus(url: str, record=None) -> LcmBus:
    """The bus on ``url`` (:class:`LcmBus`), every message it handles written to the LCM log
    ``record`` if given; multicast must keep ttl = 0 unless the user says otherwise."""
    if not isinstance(url, str) or not url or "://" not in url:
        raise ConfigError("--lcm", url, "an LCM URL, e.g. udpm://239.241.129.92:20185?ttl=0 or memq://")
    return LcmBus(url, record)


@dataclass
class BusLog:
    """What a side of the bus saw: events (time, what), rejected messages by reason, latencies."""

    events: list = field(default_factory=list)
    rejected: dict = field(default_factory=dict)
    latency_s: list = field(default_factory=list)
    missed_deadlines: int = 0
    overruns: int = 0  # real time: periods the robot's own loop took longer than Ts
    saturated: int = 0  # commands applied saturated at the model's effort limits
    repeats: int = 0  # lock-step: the controller's second answer to a status repeated while waiting (the same bytes)
    unchecked: int = 0  # the robot: commands that arrived after its last check (the run had ended), neither applied nor counted
    samples: int = 0
    reflexes: list = field(default_factory=list)  # the robot: (t, name) of every reflex it entered
    wall_s: float = 0.0
    sim_s: float = 0.0

    def reject(self, reason: str, t: float):
        self.rejected[reason] = self.rejected.get(reason, 0) + 1
        if self.rejected[reason] <= 5:
            self.events.append((t, f"rejected a command: {reason}"))

    def summary(self) -> dict:
        lat = np.asarray(self.latency_s, dtype=float)
        out = {"samples": self.samples, "missed_deadlines": self.missed_deadlines, "overruns": self.overruns,
               "saturated": self.saturated, "repeats": self.repeats, "unchecked_at_end": self.unchecked,
               "rejected": self.rejected, "reflexes": [{"t_s": t, "name": n} for t, n in self.reflexes],
               "events": [{"t_s": t, "what": w} for t, w in self.events], "wall_s": self.wall_s, "sim_s": self.sim_s,
               "real_time_factor": self.sim_s / self.wall_s if self.wall_s > 0 else None}
        if lat.size:
            out["latency_s"] = {"median": float(np.median(lat)), "p99": float(np.percentile(lat, 99)), "max": float(lat.max()),
                                "count": int(lat.size)}
            if lat.size > 200:  # the start-up's share: the first 100 against the rest
                first = lat[:100]
                out["latency_first_100_s"] = {"median": float(np.median(first)), "max": float(first.max()),
                                              "over_one_ms": int(np.count_nonzero(first > 1e-3))}
        return out


def status_channel(prefix):
    return f"{prefix}_STATUS"


def recover_channel(prefix):
    """Any message here is the robot's error recovery after a reflex (a health fault)."""
    return f"{prefix}_RECOVER"


def command_channel(prefix):
    return f"{prefix}_COMMAND"


def gains_channel(prefix):
    """The live gains (``kdhd-drake controller --live-gains``): Drake's ``lcmt_viewer_command`` (the
    one Drake message that carries a string), command_type STATUS (0), command_data a JSON object
    of control values by key."""
    return f"{prefix}_GAINS"


def utime_of(t: float) -> int:
    return int(round(t * 1e6))


def sample_of(utime: int, utime0: int, Ts: float) -> int:
    """The controller's sample k of a status stamped ``utime`` [us], the first stamped ``utime0``:
    (utime - utime0) 1e-6 / Ts to the nearest integer, halves away from zero (C's lround: the
    compiled answerer's rule, ``bus.hpp``'s ``sample_of``, held equal to this by a test)."""
    x = (utime - utime0) * 1e-6 / Ts
    k = int(x)  # (toward zero; x - k is exact)
    if abs(x - k) >= 0.5:
        k += 1 if x > 0 else -1
    return k


def utime_check(utime, expected_utime, newest_utime):
    if expected_utime is not None and utime != expected_utime:
        return "stale utime" if utime < expected_utime else "a utime from the future"
    if newest_utime is not None and utime <= newest_utime:
        return "stale utime"
    return None


def wall_utime() -> int:
    """The wall clock [us since the epoch], as the Panda driver stamps its status and checks commands."""
    return time.time_ns() // 1000


