"""The controller and the simulated robot as two programs on an LCM bus (UDP multicast, ttl = 0:
it stays on this machine): lock-step equality with `kdhd-drake run`, the watchdog, bad messages,
real time."""

import atexit
import contextlib
import json
import os
import random
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import SCENARIOS

from kdhd_drake.scenario.cases import arm_at_5_ms_text
from kdhd_drake.scenario.files import load_scenario
from kdhd_drake.scenario.run import simulate

pytestmark = pytest.mark.slow
EXE = [sys.executable, "-m", "kdhd_drake.app.cli"]


def panda_5ms(name: str):
    """The bus tests' Panda: the shipped arm scenario ``name`` at the 5 ms cycle these tests' clocks,
    counts and rates are written in (scenario.cases.arm_at_5_ms: as it was before the arm scenarios
    took a Franka's 1 kHz, issue #45). These tests are of the bus's mechanics, not of the arm's
    tuning; the shipped scenario itself runs on the bus in
    test_the_panda_with_gravity_compensated_by_the_robot_tracks_as_the_in_process_run."""
    path = _PANDA_DIR / f"{name}.yaml"
    if not path.exists():
        path.write_text(arm_at_5_ms_text(name))
    return path


_PANDA_DIR = Path(tempfile.mkdtemp(prefix="kdhd_bus_panda_"))
atexit.register(shutil.rmtree, _PANDA_DIR, True)


def _url():
    return f"udpm://239.241.129.92:{random.randint(21000, 29000)}?ttl=0"


STARTED = []


def _start(args, log):
    p = subprocess.Popen(EXE + args, stdout=open(log, "w"), stderr=subprocess.STDOUT, env=dict(os.environ))
    STARTED.append(p)
    return p


@contextlib.contextmanager
def _peer(url, **handlers):
    """A program of the test's own on the bus, written from the message definitions (DrakeLcm, the
    lcmt_* types), in a thread: ``handlers`` by channel, each ``handler(lcm, data)``; stopped on leaving."""
    from pydrake.lcm import DrakeLcm

    stop = threading.Event()
    lcm = DrakeLcm(url)
    for channel, handler in handlers.items():
        lcm.Subscribe(channel, lambda data, handler=handler: handler(lcm, data))

    def run():
        while not stop.is_set():
            lcm.HandleSubscriptions(2)

    t = threading.Thread(target=run, daemon=True)
    t.start()
    try:
        yield lcm
    finally:
        stop.set()
        t.join(timeout=5)


@pytest.fixture(autouse=True)
def _stop_what_was_started():
    """A robot left waiting by a failed test is stopped with it (it would load the machine)."""
    yield
    while STARTED:
        p = STARTED.pop()
        if p.poll() is None:
            p.kill()
            p.wait(timeout=10)


def _csv(path):
    import csv

    rows = list(csv.reader(open(path)))
    return rows[0], np.array(rows[1:], dtype=float)


def _lockstep(tmp_path, scenario_file, url=None, extra_controller=(), extra_both=(), extra_robot=()):
    url = url or _url()
    robot = _start(["robot", str(scenario_file), "--lockstep", "--lcm", url, "--out", str(tmp_path / "robot"), *extra_both,
                    *extra_robot], tmp_path / "r.log")
    time.sleep(0.3)
    ctrl = subprocess.run(EXE + ["controller", str(scenario_file), "--lockstep", "--lcm", url, "--out", str(tmp_path / "ctrl"),
                                 *extra_controller, *extra_both], capture_output=True, text=True, timeout=300)
    assert ctrl.returncode == 0, ctrl.stdout + ctrl.stderr
    assert robot.wait(timeout=120) == 0, (tmp_path / "r.log").read_text()
    return url


def _only_repeats_refused(robot_log):
    """A clean lock-step run refuses nothing of its own controller. On a loaded machine the robot
    repeats a status while it waits, and the controller answers it again: the same bytes as the
    command applied, counted as a repeat, not a rejection (at most one a sample and a repeat)."""
    assert not robot_log["rejected"], robot_log["rejected"]
    assert 0 <= robot_log["repeats"] <= robot_log["samples"]


def _compare(tmp_path, scenario_file):
    """Largest |difference| between the bus run and `simulate` over the whole run: (motion signals
    [m, m/s, m/s^1/2], efforts relative to the largest effort), and the in-process signals."""
    sig = simulate(load_scenario(scenario_file))
    header, data = _csv(tmp_path / "ctrl" / "signals.csv")
    hdr, tab = sig.columns()
    assert len(data) == len(tab)
    diff = np.abs(data - tab[:, [hdr.index(h) for h in header]])
    efforts = np.array([h.startswith("tau") for h in header])
    scale = float(np.max(np.abs(sig["tau"])))
    return diff[:, ~efforts].max(), diff[:, efforts].max() / scale, sig


@pytest.mark.parametrize("name", ["case_b", "contact_press", "delta_case_a"])  # (the Delta: a !ClosedChain on lcmt_iiwa_*)
def test_lockstep_over_lcm_equals_the_in_process_run(tmp_path, name):
    scenario_file = SCENARIOS / f"{name}.yaml"
    _lockstep(tmp_path, scenario_file)
    pos, eff, sig = _compare(tmp_path, scenario_file)
    # The same efforts at the same instants on the same plant: equal to round-off over the whole run.
    assert pos < 1e-12 and eff < 1e-12
    robot = json.loads((tmp_path / "robot" / "robot_log.json").read_text())
    _only_repeats_refused(robot)
    assert robot["missed_deadlines"] == 0 and robot["samples"] == len(sig.t)
    if name == "contact_press":  # the contact signals come from the robot's side: its log has them
        _, rdata = _csv(tmp_path / "robot" / "robot_signals.csv")
        rh = _csv(tmp_path / "robot" / "robot_signals.csv")[0]
        fz = rdata[: len(sig.t), rh.index("contact_2")]
        assert np.max(np.abs(fz - sig["Fc"][:, 2])) < 1e-3 * np.max(np.abs(sig["Fc"][:, 2]))


@pytest.mark.parametrize("implementation", ["compiled", "python"])
def test_both_controller_paths_answer_as_the_in_process_run(tmp_path, implementation):
    """The compiled path (one compiled call per status) and the diagram path (the controller system
    in a Drake diagram, the Python law): each equal to `kdhd-drake run` with the same law."""
    scenario_file = tmp_path / "b.yaml"
    text = (SCENARIOS / "case_b.yaml").read_text()
    scenario_file.write_text(text.replace("\ncontroller:\n", f"\ncontroller:\n  implementation: {implementation}\n", 1))
    _lockstep(tmp_path, scenario_file)
    pos, eff, sig = _compare(tmp_path, scenario_file)
    assert pos < 1e-12 and eff < 1e-12
    ctrl = json.loads((tmp_path / "ctrl" / "metrics.json").read_text())["bus"]
    assert ctrl["path"] == {"compiled": "compiled", "python": "diagram"}[implementation]
    assert ctrl["samples"] == len(sig.t)


def test_a_gain_schedule_over_the_bus_equals_the_in_process_run_and_a_force_loop_is_refused(tmp_path):
    """Case B with its stiffness blended 2e4 -> 5000 N/m along x from 0.5 s over 0.3 s: the bus
    controller (the diagram path, the schedule in its controller side) gives `run`'s signals over the
    whole run, the gains applied included. A force loop cannot go on the bus (no measured wrench in
    the status): refused by its key before anything starts."""
    scenario_file = tmp_path / "b.yaml"
    scenario_file.write_text((SCENARIOS / "case_b.yaml").read_text()
                             + "schedule:\n- {t: 0.5, transition_s: 0.3, k_P: [5000.0, 20000.0, 1000.0]}\n")
    _lockstep(tmp_path, scenario_file)
    pos, eff, sig = _compare(tmp_path, scenario_file)
    assert pos < 1e-12 and eff < 1e-12
    header, data = _csv(tmp_path / "ctrl" / "signals.csv")
    K_x = data[:, header.index("gains_applied_K_x")]  # (what the bus controller applied, logged)
    assert K_x[0] == 2e4 and K_x[-1] == 5000.0
    assert json.loads((tmp_path / "ctrl" / "metrics.json").read_text())["bus"]["path"] == "diagram"
    bad = subprocess.run(EXE + ["controller", str(SCENARIOS / "force_press.yaml"), "--lockstep", "--lcm", _url()],
                         capture_output=True, text=True, timeout=120)
    assert bad.returncode != 0 and "force" in bad.stderr and "no force loop on the bus" in bad.stderr, bad.stderr


def _robot_signals(tmp_path):
    """(t, the effort the plant was given, the plant's state) of the robot's log."""
    header, data = _csv(tmp_path / "robot" / "robot_signals.csv")
    cols = lambda prefix: [i for i, h in enumerate(header) if h.startswith(prefix)]  # noqa: E731
    return data[:, 0], data[:, cols("effort_")], data[:, cols("state_")]


def test_watchdog_makes_the_robot_safe_and_a_restarted_controller_resumes(tmp_path):
    # Case A (no wrench): the first controller stops answering at t = 0.5 s, at the end of the ramp
    # out, with the platform moving. However long the second one takes to start (the safe robot goes
    # on at 0.05 s of wall time a sample), nothing pushes the platform: the test does not depend on
    # the machine's load, and the safe window lasts at least 3 samples of timeout plus a start-up.
    s = tmp_path / "a.yaml"
    s.write_text((SCENARIOS / "case_a.yaml").read_text() + "\nduration: 7.0\n")
    url = _url()
    robot = _start(["robot", str(s), "--lockstep", "--lcm", url, "--out", str(tmp_path / "robot"), "--command-expiry", "0.012",
                    "--lockstep-wait", "0.05"], tmp_path / "r.log")
    time.sleep(0.3)
    first = subprocess.run(EXE + ["controller", str(s), "--lockstep", "--lcm", url, "--until", "0.45"], capture_output=True,
                           text=True, timeout=300)
    assert first.returncode == 0, first.stderr
    second = subprocess.run(EXE + ["controller", str(s), "--lockstep", "--lcm", url, "--out", str(tmp_path / "ctrl")],
                            capture_output=True, text=True, timeout=600)
    assert second.returncode == 0, second.stderr
    assert robot.wait(timeout=300) == 0, (tmp_path / "r.log").read_text()
    log = json.loads((tmp_path / "robot" / "robot_log.json").read_text())
    events = [e for e in log["events"] if "watchdog" in e["what"] or "resumed" in e["what"]]
    assert "watchdog" in events[0]["what"] and "resumed" in events[1]["what"]
    t_safe, t_back = events[0]["t_s"], events[1]["t_s"]
    # The last command answered t = 0.45 s; held 12 ms on the robot's clock, it expires at the
    # third sample after (its age 15 ms > 12 ms; + one plant step at most) and the robot is safe.
    assert 0.45 + 3 * 0.005 - 1e-9 <= t_safe <= 0.45 + 3 * 0.005 + 0.001 + 1e-9
    assert t_back < 3.0, "the second controller came back after the ramp back began"
    # The safe state as it says: zero effort, and the joint damping of 50 N s/m stopping the sliders.
    t, effort, state = _robot_signals(tmp_path)
    window = (t > t_safe + 1e-9) & (t < t_back - 1e-9)
    assert window.sum() >= 3 and np.all(effort[window] == 0.0)
    # No effort, no gravity, no wrench: only the damping changes the kinetic energy (Drake's, from the
    # logged states). Coasting undamped, it would keep it.
    from pydrake.systems.framework import DiagramBuilder

    from kdhd_drake.scenario.resolve import resolve

    r = resolve(load_scenario(s))
    plant = r.robot.add_plant(DiagramBuilder(), r.scenario.plant_config).plant
    ctx = plant.CreateDefaultContext()

    def kinetic_energy(x):
        plant.SetPositionsAndVelocities(ctx, x)
        return plant.CalcKineticEnergy(ctx)

    i0, i1 = np.flatnonzero(window)[[0, -1]]
    assert kinetic_energy(state[i0]) > 0.1  # (J: moving when the watchdog tripped)
    assert kinetic_energy(state[i1]) < 0.8 * kinetic_energy(state[i0])
    assert all(kinetic_energy(b) <= kinetic_energy(a) + 1e-9 for a, b in zip(state[i0:i1], state[i0 + 1:i1 + 1]))
    # Control resumed, with the robot's normal damping back. The second controller's time is the
    # robot's clock since its first status (as on a real robot, whose clock is its own): its run
    # starts the scenario again from where the platform is, and once the start-up has decayed its
    # motion is the in-process run's at the same time of its own (within 2% of the error's peak).
    header, data = _csv(tmp_path / "ctrl" / "signals.csv")
    ctrl = json.loads((tmp_path / "ctrl" / "metrics.json").read_text())["bus"]
    assert data[0, 0] == 0.0 and any("started at the robot's clock" in e["what"] for e in ctrl["events"])
    sig = simulate(load_scenario(s))
    e = data[:, [header.index(f"e_{a}_m") for a in "xyz"]]
    late = (sig.t >= 3.5) & (sig.t <= data[-1, 0] + 1e-9)
    np.testing.assert_allclose(e[late[:len(e)]], sig["e"][late], rtol=0, atol=0.02 * np.max(np.abs(sig["e"][sig.t >= 3.5])))


def test_bad_messages_are_counted_and_never_applied(tmp_path):
    from drake import lcmt_iiwa_command, lcmt_iiwa_status
    from pydrake.lcm import DrakeLcm

    url = _url()
    stop = threading.Event()
    sent = {"n": 0}

    def vandal():
        lcm = DrakeLcm(url)
        newest = {"utime": 0}
        lcm.Subscribe("KDHD_STATUS", lambda d: newest.update(utime=lcmt_iiwa_status.decode(d).utime))
        kinds = ["size", "nan", "position", "stale", "unknown"]
        while not stop.is_set():
            lcm.HandleSubscriptions(2)
            kind = kinds[sent["n"] % len(kinds)]
            m = lcmt_iiwa_command()
            m.utime, m.num_joints, m.joint_position, m.num_torques, m.joint_torque = newest["utime"], 0, [], 3, [0.0, 0.0, 0.0]
            if kind == "size":
                m.num_torques, m.joint_torque = 2, [1.0, 1.0]
            elif kind == "nan":
                m.joint_torque = [float("nan"), 0.0, 0.0]
            elif kind == "position":
                m.num_joints, m.joint_position = 3, [0.0, 0.0, 0.0]
            elif kind == "stale":
                m.utime = newest["utime"] - 5000
            lcm.Publish("KDHD_OTHER" if kind == "unknown" else "KDHD_COMMAND", m.encode())
            sent["n"] += 1
            time.sleep(0.002)  # 500 bad messages a second, interleaved with the good ones

    t = threading.Thread(target=vandal, daemon=True)
    t.start()
    try:
        _lockstep(tmp_path, SCENARIOS / "case_b.yaml", url)
    finally:
        stop.set()
        t.join(timeout=5)
    pos, eff, _ = _compare(tmp_path, SCENARIOS / "case_b.yaml")
    robot = json.loads((tmp_path / "robot" / "robot_log.json").read_text())
    assert robot["missed_deadlines"] == 0, robot  # every command answered in time despite the flood
    assert pos < 1e-12 and eff < 1e-12  # as a clean run: nothing bad applied
    rejected = robot["rejected"]
    for reason in ("wrong size", "not finite", "position mode", "stale utime", "unknown channel KDHD_OTHER"):
        assert any(reason in k for k in rejected), (reason, rejected)


def test_a_bad_message_just_before_and_after_each_good_one_loses_nothing(tmp_path):
    """A relay written from the message definitions alone (DrakeLcm, lcmt_iiwa_*): the controller
    speaks on GOOD_*, the relay hands each status on and sends each of its commands to the robot
    back to back between two bad ones (a wrong size before, a NaN after). In lock-step every good
    command is applied (the run equals the in-process one, no deadline missed) and every bad one is
    counted, one for one."""
    from drake import lcmt_iiwa_command

    url = _url()
    sent = {"before": 0, "after": 0}

    def relay_command(lcm, d):
        before, after = lcmt_iiwa_command.decode(d), lcmt_iiwa_command.decode(d)
        before.num_torques, before.joint_torque = 2, before.joint_torque[:2]
        after.joint_torque = [float("nan")] + list(after.joint_torque[1:])
        lcm.Publish("KDHD_COMMAND", before.encode())
        lcm.Publish("KDHD_COMMAND", d)
        lcm.Publish("KDHD_COMMAND", after.encode())
        sent["before"] += 1
        sent["after"] += 1

    with _peer(url, KDHD_STATUS=lambda lcm, d: lcm.Publish("GOOD_STATUS", d), GOOD_COMMAND=relay_command):
        robot = _start(["robot", str(SCENARIOS / "case_b.yaml"), "--lockstep", "--lcm", url, "--out", str(tmp_path / "robot")],
                       tmp_path / "r.log")
        time.sleep(0.3)
        ctrl = subprocess.run(EXE + ["controller", str(SCENARIOS / "case_b.yaml"), "--lockstep", "--lcm", url, "--channel-prefix",
                                     "GOOD", "--out", str(tmp_path / "ctrl")], capture_output=True, text=True, timeout=300)
        assert ctrl.returncode == 0, ctrl.stderr
        assert robot.wait(timeout=120) == 0, (tmp_path / "r.log").read_text()
    pos, eff, sig = _compare(tmp_path, SCENARIOS / "case_b.yaml")
    assert pos < 1e-12 and eff < 1e-12
    log = json.loads((tmp_path / "robot" / "robot_log.json").read_text())
    assert log["missed_deadlines"] == 0 and log["samples"] == len(sig.t)
    rejected = log["rejected"]
    assert rejected.pop("wrong size (2 torques for 3 joints)") == sent["before"] >= len(sig.t)
    # (the bad one after the last good command may come when the robot has read its last: it stops there)
    assert sent["after"] - 1 <= rejected.pop("a torque that is not finite") <= sent["after"]
    # (the relay's own traffic is on the bus too; a repeated status's second answer, on a loaded machine)
    assert set(rejected) <= {"stale utime", "unknown channel GOOD_STATUS", "unknown channel GOOD_COMMAND"}, rejected


GARBAGE = 77.0  # a vandal's torque: applied, it would throw the robot off its track


def _stale_vandal(url, kind, stop, sent):
    """Bad commands during a real-time run, each 2 ms after a status (after the controller's
    answer, before the next status), as the drivers see them. iiwa: garbage torques with a NaN (the
    driver takes any utime, newest arrival last: only what is not a torque command is refused), on
    every status. Panda, every 0.1 s of the robot's clock (at a status): garbage stamped 0.2 s ago (the driver's expiry is
    0.1 s: refused, and the held command dropped with it until the controller's next), and a copy of
    the controller's own newest command stamped 50 ms in the future (the driver takes it: within
    0.1 s of its clock; the controller's next commands must still be taken)."""
    from drake import lcmt_iiwa_command, lcmt_iiwa_status, lcmt_panda_command, lcmt_panda_status
    from pydrake.lcm import DrakeLcm

    from kdhd_drake.app.bus.messages import PandaMessages
    from kdhd_drake.app.bus.transport import wall_utime

    lcm, seen = DrakeLcm(url), {}
    status_type, prefix = (lcmt_iiwa_status, "KDHD") if kind == "iiwa" else (lcmt_panda_status, "PANDA")
    lcm.Subscribe(f"{prefix}_STATUS", lambda d: seen.update(status=status_type.decode(d).utime))

    def on_command(d):
        c = (lcmt_iiwa_command if kind == "iiwa" else lcmt_panda_command).decode(d)
        if c.joint_torque and c.joint_torque[0] != GARBAGE and c.utime not in sent.setdefault("future_utimes", set()):
            seen.update(theirs=c)

    lcm.Subscribe(f"{prefix}_COMMAND", on_command)
    last, statuses, acted = None, 0, -(10 ** 12)

    def send(m, what):
        lcm.Publish(f"{prefix}_COMMAND", m.encode())
        sent[what] = sent.get(what, 0) + 1

    while not stop.is_set():
        lcm.HandleSubscriptions(5)
        if seen.get("status") in (None, last):
            continue
        last, statuses = seen["status"], statuses + 1
        time.sleep(0.002)
        if kind == "iiwa":
            m = lcmt_iiwa_command()
            m.utime, m.num_joints, m.joint_position, m.num_torques = last, 0, [], 3
            m.joint_torque = [GARBAGE, float("nan"), GARBAGE]
            send(m, "not finite")
            continue
        if last < acted + 100_000:  # (every 0.1 s of the robot's clock, whatever its rate and whatever this thread misses)
            continue
        acted = last
        m = PandaMessages().zero_command(7, wall_utime() - 200_000)
        m.joint_torque = [GARBAGE] * 7
        send(m, "expired")
        if "theirs" in seen:
            time.sleep(0.001)  # (1 ms apart; the robot queues every message, back to back or not)
            m = seen.pop("theirs")
            m.utime = wall_utime() + 50_000
            sent["future_utimes"].add(m.utime)
            send(m, "future")


# The Panda's step with softer gains: the shipped ones (1500 N/m, 60, 60, 20 N m/rad at Ts = 5 ms)
# leave a loop that a 1 ms delay changes by more than its own errors (simulate with
# controller.computation_delay 0.001 against 0: 112%; 2 ms: 206% with the rotations halved); with
# 500 N/m and (30, 30, 10) N m/rad, 5% at 1 ms and 11% at 2 ms. A real-time run takes each command
# at the first plant step after it arrives: a millisecond late now and then, more under load.
REAL_TIME = {"iiwa": ("case_a", {}), "panda": ("arm_pose_step", {"k_R: [60.0, 60.0, 20.0]": "k_R: [30.0, 30.0, 10.0]",
                                                                 "k_P: [1500.0, 1500.0, 1500.0]": "k_P: [500.0, 500.0, 500.0]",
                                                                 "duration: 3.0": "duration: 2.0"})}


@pytest.mark.parametrize("kind", sorted(REAL_TIME))
def test_a_real_time_run_tracks_as_run_does_under_the_drivers_rules_for_bad_commands(tmp_path, kind):
    """Real time (the plant on the wall clock) while stale commands with garbage torques come in:
    none applied, each refused and counted; the same closed loop as `kdhd-drake run` within what a
    command taken late now and then can change; the latency statistics written."""
    name, edits = REAL_TIME[kind]
    text = (SCENARIOS / f"{name}.yaml").read_text()
    for a, b in edits.items():
        assert a in text
        text = text.replace(a, b)
    s = tmp_path / "a.yaml"
    s.write_text(text + ("\nduration: 2.0\n" if kind == "iiwa" else ""))
    url = _url()
    robot = _start(["robot", str(s), "--lcm", url, "--out", str(tmp_path / "robot"), "--record", str(tmp_path / "robot.lcmlog")],
                   tmp_path / "r.log")
    stop, sent = threading.Event(), {}
    vandal = threading.Thread(target=_stale_vandal, args=(url, kind, stop, sent), daemon=True)
    vandal.start()
    try:
        time.sleep(0.3)
        ctrl = subprocess.run(EXE + ["controller", str(s), "--lcm", url, "--out", str(tmp_path / "ctrl")], capture_output=True,
                              text=True, timeout=300)
        assert robot.wait(timeout=120) == 0, (tmp_path / "r.log").read_text()
    finally:
        stop.set()
        vandal.join(timeout=5)
    # The controller exits 0, or 4 where the robot went into a reflex (the Panda's 20 cycles in a row
    # without a command: a loaded machine can hold the controller back that long), which it reported.
    robot_reflex = any(e["what"].startswith("reflex") for e in json.loads((tmp_path / "robot" / "robot_log.json").read_text())["events"])
    assert ctrl.returncode == (4 if robot_reflex else 0), ctrl.stderr
    assert robot_reflex == ("the robot reports a reflex" in ctrl.stderr), ctrl.stderr
    # Nothing stale applied, whatever the load: the plant never got a vandal's torques.
    _, effort, _ = _robot_signals(tmp_path)
    assert not np.any(np.all(effort == GARBAGE, axis=1)), "a stale command was applied"
    log = json.loads((tmp_path / "robot" / "robot_log.json").read_text())
    # The closed loop: as the in-process run's while the robot kept its deadlines. (On a loaded machine
    # the watchdog of this robot may trip with a healthy controller, and the safe state is then another
    # motion: the driver issue's; the run is then not compared.)
    header, data = _csv(tmp_path / "ctrl" / "signals.csv")
    sig = simulate(load_scenario(s))
    cols = [h for h in header if h.startswith("e_")]
    hdr, tab = sig.columns()
    assert len(sig.t) - 1 <= len(data) <= len(sig.t)  # (in real time the last sample may go unlogged)
    ours, ref = data[:, [header.index(h) for h in cols]], tab[:len(data), [hdr.index(h) for h in cols]]
    # What the load decides is not asserted: whether the controller kept its deadlines. Where it
    # did (no watchdog, no reflex, at most 1% of the deadlines missed), a command a plant step late
    # now and then: within 25% of the error's peak (a stale garbage torque applied once throws it
    # off by 20 times that). Under load the comparison is left out, and the rest still holds.
    faults = [e for e in log["events"] if e["what"].startswith(("watchdog", "reflex"))]
    if not faults and log["missed_deadlines"] <= 0.01 * log["samples"]:
        assert np.max(np.abs(ours - ref)) < 0.25 * np.max(np.abs(ref)), "real time does not track as the in-process run"
    rejected = dict(log["rejected"])
    if any(e["what"].startswith("reflex") for e in faults):  # (20 lost in a row under load: refused while in it)
        rejected.pop("in a reflex (an error recovery is needed)", None)
        for reflex in log["reflexes"]:  # (and the command that tripped it: under load, a jump after commands held back)
            rejected.pop(reflex["name"], None)
    # Counted, each that reached the robot: the garbage in the robot's own recording of the bus (UDP
    # may lose a datagram under load; what came is in the recording), less those that came after its
    # last check (the run had ended: neither applied nor counted, and said so). Nothing of the
    # controller's own is refused: in real time the drivers take the newest arrival.
    import lcm
    from drake import lcmt_iiwa_command, lcmt_panda_command

    command = lcmt_iiwa_command if kind == "iiwa" else lcmt_panda_command
    commands = [command.decode(ev.data) for ev in lcm.EventLog(str(tmp_path / "robot.lcmlog"), "r") if ev.channel.endswith("_COMMAND")]
    reached = sum(1 for c in commands if c.joint_torque and c.joint_torque[0] == GARBAGE)
    if kind == "iiwa":
        assert sent["not finite"] > 50
        counted, what = rejected.pop("a torque that is not finite"), sent["not finite"]
    else:
        assert sent["expired"] > 5 and sent["future"] > 5
        counted, what = rejected.pop("stale utime (more than 0.1 s from the wall clock)"), sent["expired"]
    # (Under load a controller's own command can be older than 0.1 s when the robot reads it: refused
    # for the same reason, so the count is at most every command that reached it.)
    assert reached - log["unchecked_at_end"] <= counted <= len(commands) and reached <= what, (
        counted, reached, log["unchecked_at_end"], what)
    # (How many reach it is the load's: on an idle machine all but the last few, at a load of 3 a
    # core as few as 1 in 300 was seen. Lock-step counts each exactly: test_bad_messages_....)
    if kind == "panda":
        # Each dropped the held command (the robot holding itself until the controller's next),
        # and the future-stamped copies, taken, did not stop the controller's next from being taken.
        # (An expired command that comes while the robot already holds itself drops nothing, and
        # under load few may reach it: each drop resumed but the last.)
        drops = [e for e in log["events"] if e["what"].startswith("an expired command")]
        resumed = [e for e in log["events"] if "control resumed" in e["what"]]
        assert len(resumed) >= len(drops) - 1
        assert len(drops) <= counted  # (each drop is an expired command that was counted)
    assert not rejected, rejected
    # The plant on the wall clock: never ahead of it (to the start-up and the last step); behind it
    # only as far as the machine's load holds the robot's own loop back (its overruns counted).
    assert 0 < log["real_time_factor"] <= 1.2 and 0 <= log["missed_deadlines"] <= log["samples"]
    if log["overruns"] <= 0.01 * log["samples"]:
        assert log["real_time_factor"] == pytest.approx(1.0, rel=0.2)
    if "latency_s" not in log:  # (no command answered a status in time: a reflex from the start, under load)
        assert robot_reflex
        return
    lat = log["latency_s"]
    assert 0 < lat["count"] <= log["samples"] and 0 < lat["median"] <= lat["p99"] <= lat["max"]
    hist = json.loads((tmp_path / "robot" / "latency.json").read_text())["histogram"]
    assert sum(hist["counts"]) == lat["count"] and hist["edges_ms"][-1] >= lat["max"] * 1e3 - 1e-9
    assert (tmp_path / "robot" / "latency.png").stat().st_size > 0


def test_the_panda_over_its_own_messages_in_lockstep_equals_the_in_process_run(tmp_path):
    """lcmt_panda_status / lcmt_panda_command in torque mode (Drake's Panda systems, the driver's
    PANDA_* channels): the same signals as `kdhd-drake run`; the statuses, read by a listener from
    the message definitions, say what the driver's say: torque mode, libfranka's kMove (2) while
    commanded, and the measured command success rate (1 over the last 100 cycles of a clean run)."""
    from drake import lcmt_panda_status

    scenario_file = panda_5ms("arm_reorient")
    url, seen = _url(), []  # (gravity by the controller: the in-process run's arithmetic)
    with _peer(url, PANDA_STATUS=lambda lcm, d: seen.append(lcmt_panda_status.decode(d))):
        _lockstep(tmp_path, scenario_file, url, extra_both=("--gravity-by", "controller"))
    late = [m for m in seen if m.robot_utime >= 1_000_000]
    assert late and all(m.robot_mode == 2 and m.control_mode == lcmt_panda_status.CONTROL_MODE_TORQUE for m in late)
    assert all(m.control_command_success_rate == 1.0 for m in late)
    assert seen[0].robot_mode == 1  # (idle: no command yet)
    pos, eff, sig = _compare(tmp_path, scenario_file)
    assert pos < 1e-12 and eff < 1e-12
    robot = json.loads((tmp_path / "robot" / "robot_log.json").read_text())
    assert robot["messages"] == "panda" and robot["channels"] == ["PANDA_STATUS", "PANDA_COMMAND"]
    _only_repeats_refused(robot)
    assert robot["missed_deadlines"] == 0


def test_the_panda_with_gravity_compensated_by_the_robot_tracks_as_the_in_process_run(tmp_path):
    """--gravity-by robot: the command leaves tau_g(q_k) out and the robot adds tau_g(q) at each of
    its steps, as Franka's FCI does at 1 kHz: not the same arithmetic, so not equal to the last bit,
    but the same closed loop: errors within 5% of their peak, efforts within 1% of theirs. The
    shipped arm_reorient, with the FCI's rules on: no reflex."""
    scenario_file = SCENARIOS / "arm_reorient.yaml"
    _lockstep(tmp_path, scenario_file, extra_both=("--gravity-by", "robot"))
    header, data = _csv(tmp_path / "ctrl" / "signals.csv")
    sig = simulate(load_scenario(scenario_file))
    hdr, tab = sig.columns()
    for prefix, tol in (("e_", 0.05), ("tau_", 0.01)):
        cols = [h for h in header if h.startswith(prefix)]
        ours, ref = data[:, [header.index(h) for h in cols]], tab[:, [hdr.index(h) for h in cols]]
        assert np.max(np.abs(ours - ref)) < tol * np.max(np.abs(ref)), prefix
    robot = json.loads((tmp_path / "robot" / "robot_log.json").read_text())
    assert robot["gravity_by"] == "robot" and robot["missed_deadlines"] == 0
    # The shipped scenario at the FCI's 1 kHz, its command rate-limited as libfranka's limitRate does
    # (actuators.slew_rate_limit): no reflex from the robot's FCI rules, nothing refused.
    assert robot["reflexes"] == [] and not robot["rejected"]


def test_the_gravity_moved_to_the_robot_is_pinocchios_generalized_gravity():
    """The controller side sends tau - g(q) and the robot adds g(q) back: g(q) against Pinocchio's."""
    from helpers import require_module
    from pydrake.systems.framework import DiagramBuilder

    from kdhd_drake.robots.panda_model import urdf_path
    from kdhd_drake.scenario.resolve import resolve
    from kdhd_drake.systems.gravity import GravityEffortAdder

    pin = require_module("pinocchio")
    kin = resolve(load_scenario(SCENARIOS / "arm_reorient.yaml")).law.kinematics
    model = pin.buildModelFromUrdf(str(urdf_path()))
    data = model.createData()
    for sign in (-1.0, 1.0):
        b = DiagramBuilder()
        add = b.AddSystem(GravityEffortAdder(kin, sign))
        b.ExportInput(add.GetInputPort("tau"), "tau")
        b.ExportInput(add.GetInputPort("q"), "q")
        b.ExportOutput(add.GetOutputPort("tau_out"), "tau_out")
        d = b.Build()
        ctx = d.CreateDefaultContext()
        q, tau = np.random.default_rng(3).uniform(-1.5, 1.5, (2, 7))
        d.GetInputPort("tau").FixValue(ctx, tau)
        d.GetInputPort("q").FixValue(ctx, q)
        g = pin.computeGeneralizedGravity(model, data, q)
        np.testing.assert_allclose(d.GetOutputPort("tau_out").Eval(ctx), tau + sign * g, rtol=0, atol=1e-9 * np.max(np.abs(g)))


def test_panda_commands_are_checked_as_the_franka_driver_checks_them():
    from kdhd_drake.app.bus.messages import PandaMessages
    from kdhd_drake.app.bus.transport import wall_utime

    m = PandaMessages()
    good = m.zero_command(7, 5000)
    assert m.validate(good, 7, expected_utime=5000) is None
    cases = {"position mode": dict(control_mode_expected=m.command_type().control_mode_expected),
             "wrong size": dict(num_joint_torque=6, joint_torque=[0.0] * 6),
             "not finite": dict(joint_torque=[float("nan")] + [0.0] * 6)}
    for reason, fields in cases.items():
        bad = m.command_type.decode(good.encode())
        for k, v in fields.items():
            setattr(bad, k, v)
        assert reason in m.validate(bad, 7, expected_utime=5000)
    assert "stale" in m.validate(good, 7, expected_utime=10000)
    now = wall_utime()
    live = m.zero_command(7, now - 50_000)  # real time: the wall clock, 0.1 s either side (the driver's expiry)
    assert m.validate(live, 7, now_utime=now) is None
    live.utime = now - 150_000
    assert "0.1 s" in m.validate(live, 7, now_utime=now)


def _panda_status(q, utime, robot_mode=2) -> bytes:
    """An lcmt_panda_status from its definition alone: the arm at rest at ``q``, its clocks at
    ``utime``, in ``robot_mode`` (libfranka's: 2 kMove, 4 kReflex)."""
    from drake import lcmt_panda_status

    m = lcmt_panda_status()
    m.utime, m.num_joints, m.robot_utime, m.robot_mode = utime, 7, utime, robot_mode
    for name in ("joint_velocity", "joint_position_desired", "joint_velocity_desired", "joint_acceleration_desired",
                 "joint_torque", "joint_torque_desired", "joint_torque_external"):
        setattr(m, name, [0.0] * 7)
    m.joint_position = list(q)
    return m.encode()


def _panda_command(utime, joint_torque) -> bytes:
    """A torque-mode lcmt_panda_command from its definition alone (no positions or velocities)."""
    from drake import lcmt_panda_command, lcmt_panda_status

    c = lcmt_panda_command()
    c.utime, c.control_mode_expected = utime, lcmt_panda_status.CONTROL_MODE_TORQUE
    c.num_joint_position, c.joint_position, c.num_joint_velocity, c.joint_velocity = 0, [], 0, []
    c.num_joint_torque, c.joint_torque = 7, list(joint_torque)
    return c.encode()


@pytest.mark.parametrize("implementation", ["compiled", "python"])
def test_a_robot_clock_an_hour_in_is_the_controllers_time_zero_and_a_clock_going_back_is_a_fault(tmp_path, implementation):
    """A robot written from the message definitions alone (DrakeLcm, lcmt_panda_*), whose clock
    reads an hour since power-on, as a Franka's does: the controller answers every status, each
    command the Python law's at that sample of its own time (the arm held at its start, the
    reference moving); then the robot's clock goes back, and the controller stops on a named fault."""
    from drake import lcmt_panda_command
    from pydrake.lcm import DrakeLcm

    from kdhd_drake.scenario.resolve import resolve

    url = _url()
    scenario_file = tmp_path / "arm.yaml"
    scenario_file.write_text(panda_5ms("arm_reorient").read_text().replace(
        "\ncontroller:\n", f"\ncontroller:\n  implementation: {implementation}\n", 1))
    r = resolve(load_scenario(scenario_file))
    q = r.robot.start_joint_positions(r.reference.value(0.0).ravel())
    hour, n = 3600 * 10**6, 40
    lcm, commands = DrakeLcm(url), {}
    lcm.Subscribe("PANDA_COMMAND", lambda d: commands.setdefault(lcmt_panda_command.decode(d).utime,
                                                                   lcmt_panda_command.decode(d).joint_torque))

    def status(robot_utime):
        return _panda_status(q, robot_utime)

    ctrl = _start(["controller", str(scenario_file), "--lockstep", "--lcm", url, "--gravity-by", "controller", "--out",
                   str(tmp_path / "ctrl")], tmp_path / "c.log")
    try:
        for k in range(n):
            utime = hour + k * 5000
            deadline = time.monotonic() + 60
            while utime not in commands:
                assert time.monotonic() < deadline, (tmp_path / "c.log").read_text()
                lcm.Publish("PANDA_STATUS", status(utime))
                lcm.HandleSubscriptions(20)
        lcm.Publish("PANDA_STATUS", status(hour + (n - 5) * 5000))  # the clock goes back
        assert ctrl.wait(timeout=60) == 0, (tmp_path / "c.log").read_text()
    finally:
        if ctrl.poll() is None:
            ctrl.kill()
    state = None
    for k in range(n):
        state, out = r.law.step(state, k > 0, q, r.reference.value(k * r.Ts).ravel(), np.zeros(7))
        np.testing.assert_allclose(commands[hour + k * 5000], out.tau, rtol=1e-9, atol=1e-9)
    events = [e["what"] for e in json.loads((tmp_path / "ctrl" / "metrics.json").read_text())["bus"]["events"]]
    assert any("fault: the robot's clock went back" in e for e in events), events


@pytest.mark.parametrize("side", ["controller", "robot"])
def test_a_recorded_lockstep_session_replays_to_the_bit(tmp_path, side):
    """`--record FILE` on either program writes every message of the session to an LCM log (read
    back here with LCM's own EventLog); `kdhd-drake replay FILE SCENARIO` gives every recorded
    command again, byte for byte, and the controller's signals as in the session."""
    import lcm

    log = tmp_path / "session.lcmlog"
    scenario_file = panda_5ms("arm_reorient")
    _lockstep(tmp_path, scenario_file, extra_controller=("--record", str(log)) if side == "controller" else (),
              extra_robot=("--record", str(log)) if side == "robot" else ())
    channels = [e.channel for e in lcm.EventLog(str(log), "r")]
    assert channels.count("PANDA_COMMAND") >= 1201 and channels.count("PANDA_STATUS") >= 1201
    run = subprocess.run(EXE + ["replay", str(log), str(scenario_file), "--out", str(tmp_path / "replay")], capture_output=True,
                         text=True, timeout=300)
    assert run.returncode == 0, run.stdout + run.stderr
    summary = json.loads((tmp_path / "replay" / "replay.json").read_text())
    assert summary["compared"] >= 1201 and summary["equal_bit_for_bit"] == summary["compared"]
    # Every status is a sample or the robot's own repeat of one (sent again while it waited): the
    # count of the log's statuses, by hand.
    assert summary["statuses"] == channels.count("PANDA_STATUS") == summary["samples"] + summary["statuses_repeated"]
    header, replayed = _csv(tmp_path / "replay" / "signals.csv")
    header2, session = _csv(tmp_path / "ctrl" / "signals.csv")
    assert header == header2 and np.array_equal(replayed, session)


def test_a_killed_controller_leaves_the_panda_held_and_its_status_published(tmp_path):
    """Real time, the controller stopped at 1 s as a crash would (no wrench on the arm): the robot
    adds gravity, as FCI does (the default), so its safe state (zero command, joint damping) holds
    the arm still: every joint drifts less than 1 mrad over the second after it settled, its clock
    follows the wall's, it keeps publishing its status (every sample of the run) and says kReflex
    (4) there."""
    from drake import lcmt_panda_status

    text = panda_5ms("arm_pose_step").read_text()
    for a, b in REAL_TIME["panda"][1].items():
        text = text.replace(a, b)
    s = tmp_path / "arm.yaml"
    text = text.replace("force_W: [5.0, -5.0, 8.0]", "force_W: [0.0, 0.0, 0.0]").replace("torque_W: [0.5, -0.5, 0.3]",
                                                                                         "torque_W: [0.0, 0.0, 0.0]")
    s.write_text(text.replace("duration: 2.0", "duration: 3.0"))
    url, modes = _url(), []

    def on_status(lcm, d):
        m = lcmt_panda_status.decode(d)
        modes.append((m.robot_utime, m.robot_mode))

    with _peer(url, PANDA_STATUS=on_status):
        robot = _start(["robot", str(s), "--lcm", url, "--out", str(tmp_path / "robot")], tmp_path / "r.log")
        time.sleep(0.3)
        ctrl = subprocess.run(EXE + ["controller", str(s), "--lcm", url, "--until", "1.0"], capture_output=True, text=True,
                              timeout=300)
        assert ctrl.returncode == 0, ctrl.stderr
        assert robot.wait(timeout=120) == 0, (tmp_path / "r.log").read_text()
    log = json.loads((tmp_path / "robot" / "robot_log.json").read_text())
    assert log["gravity_by"] == "robot" and log["samples"] == 601
    assert log["real_time_factor"] == pytest.approx(1.0, rel=0.2)
    t_safe = [e["t_s"] for e in log["events"] if e["what"].startswith("watchdog")][-1]  # (the last: after the kill)
    assert 1.0 < t_safe < 1.2
    header, data = _csv(tmp_path / "robot" / "robot_signals.csv")
    q = data[:, [i for i, h in enumerate(header) if h.startswith("state_")][:7]]
    held = (data[:, 0] >= t_safe + 0.3) & (data[:, 0] <= t_safe + 1.3)
    assert held.sum() >= 150
    drift = q[held].max(axis=0) - q[held].min(axis=0)
    assert np.all(drift < 1e-3), drift
    assert any(mode == 4 for utime, mode in modes if utime > (t_safe + 0.1) * 1e6)


def test_a_torque_beyond_the_effort_limit_is_saturated_counted_and_reported(tmp_path):
    """Without the FCI's rules (driver fci_rules: false), a controller written from the message
    definitions (DrakeLcm, lcmt_panda_*) asks 5000 N m of joint 1 (the model's limit: 87 N m) for
    three samples: the robot applies 87 N m, counts the three commands as saturated, and its status
    reports the 87 N m it applied, not 5000."""
    from drake import lcmt_panda_status

    s = tmp_path / "arm.yaml"
    s.write_text(panda_5ms("arm_reorient").read_text() + "duration: 0.1\ndriver: !PandaDriver {fci_rules: false}\n")
    url, statuses = _url(), []

    def on_status(lcm, d):
        m = lcmt_panda_status.decode(d)
        statuses.append(m)
        lcm.Publish("PANDA_COMMAND", _panda_command(m.robot_utime, [5000.0 if m.robot_utime < 15000 else 0.0] + [0.0] * 6))

    with _peer(url, PANDA_STATUS=on_status):
        robot = _start(["robot", str(s), "--lockstep", "--lcm", url, "--out", str(tmp_path / "robot")], tmp_path / "r.log")
        assert robot.wait(timeout=120) == 0, (tmp_path / "r.log").read_text()
    log = json.loads((tmp_path / "robot" / "robot_log.json").read_text())
    assert log["saturated"] == 3 and not log["rejected"] and log["samples"] == 21
    assert any("beyond the effort limits on joint(s) [1]" in e["what"] for e in log["events"])
    t_k, effort, _ = _robot_signals(tmp_path)
    from kdhd_drake.scenario.resolve import resolve

    r = resolve(load_scenario(s))
    q0 = r.robot.start_joint_positions(r.reference.value(0.0).ravel())
    g = r.law.kinematics.gravity_effort(q0, None)
    assert effort[0, 0] == pytest.approx(87.0 + g[0], abs=1e-9)  # the limit, plus the gravity the robot adds
    reported = [m.joint_torque_desired[0] for m in statuses if 5000 <= m.robot_utime <= 15000]
    assert reported and all(v == pytest.approx(87.0) for v in reported), reported
    # The other fields as the Franka driver fills them: joint_torque the joints' torque (libfranka's
    # tau_J: the 87 N m applied plus the gravity the robot adds), kMove (2) while commanded, every
    # cycle's command received (lock-step), torque mode.
    measured = [m.joint_torque[0] for m in statuses if 5000 <= m.robot_utime <= 15000]
    assert measured and all(v == pytest.approx(87.0 + g[0], abs=1e-6) for v in measured[:1]), measured
    # On every joint (joint 1's gravity torque is 0 on the Panda: the others tell), the measured
    # torque less the desired one is the gravity the robot adds, Pinocchio's g(q) at the status's q.
    from helpers import require_module

    from kdhd_drake.robots.panda_model import urdf_path

    pin = require_module("pinocchio")
    model = pin.buildModelFromUrdf(str(urdf_path()))
    data = model.createData()
    checked = 0
    for m in statuses:
        if m.robot_utime >= 5000:
            g_pin = pin.computeGeneralizedGravity(model, data, np.array(m.joint_position))
            np.testing.assert_allclose(np.array(m.joint_torque) - np.array(m.joint_torque_desired), g_pin, rtol=0, atol=1e-6)
            checked += 1
    assert checked >= 15 and np.max(np.abs(g_pin[1:])) > 10.0  # (gravity torques of tens of N m on joints 2-7)
    later = [m for m in statuses if m.robot_utime >= 20000]
    assert later and all(m.robot_mode == 2 and m.control_command_success_rate == 1.0 for m in later)
    assert all(m.control_mode == lcmt_panda_status.CONTROL_MODE_TORQUE for m in statuses)


@pytest.mark.parametrize("rule", ["tau_J_range_violation", "controller_torque_discontinuity", "joint_velocity_violation"])
def test_the_fci_rules_are_reflexes_and_the_command_that_breaks_one_is_not_applied(tmp_path, rule):
    """The Panda driver's FCI rules (core.fci, as franka-sim 1.1.7 checks them), from a controller
    written from the message definitions, lock-step (the robot's cycle: Ts = 5 ms): 13 N m on joint
    5 (limit 12 N m) is tau_J_range_violation; a step of 6 N m on joint 1 in one 5 ms cycle (1200 N
    m/s) is controller_torque_discontinuity, while 4.9 N m a cycle (980 N m/s) ramped to 20 N m is
    not; 12 N m ramped in and held on joint 7 (its inertia about 0.01 kg m^2 with the tool, a velocity limit of
    2.61 rad/s) spins it past its limit + 0.1 rad/s: joint_velocity_violation. Each: one reflex of
    that name, the command refused, the robot safe (the status's mode kReflex) until the end."""
    from drake import lcmt_panda_status

    s = tmp_path / "arm.yaml"
    s.write_text(panda_5ms("arm_reorient").read_text() + "duration: 0.2\n")
    url, statuses = _url(), []

    def torque(k):
        tau = [0.0] * 7
        if rule == "tau_J_range_violation" and k >= 5:
            tau[4] = 13.0
        elif rule == "controller_torque_discontinuity" and k >= 2:
            tau[0] = min(4.9 * (k - 1), 20.0) if k < 10 else 26.0  # (ramped at 980 N m/s, then a step of 6 N m)
        elif rule == "joint_velocity_violation" and k >= 2:
            tau[6] = min(4.0 * (k - 1), 12.0)  # (ramped at 800 N m/s)
        return tau

    def on_status(lcm, d):
        m = lcmt_panda_status.decode(d)
        statuses.append(m)
        lcm.Publish("PANDA_COMMAND", _panda_command(m.robot_utime, torque(m.robot_utime // 5000)))

    with _peer(url, PANDA_STATUS=on_status):
        robot = _start(["robot", str(s), "--lockstep", "--lcm", url, "--out", str(tmp_path / "robot"), "--lockstep-wait", "0.5"],
                       tmp_path / "r.log")
        assert robot.wait(timeout=180) == 0, (tmp_path / "r.log").read_text()
    log = json.loads((tmp_path / "robot" / "robot_log.json").read_text())
    assert [x["name"] for x in log["reflexes"]] == [rule], log["events"]
    t_reflex = log["reflexes"][0]["t_s"]
    if rule == "tau_J_range_violation":
        assert t_reflex == pytest.approx(0.025)
        assert log["rejected"][rule] == 1 and not log["saturated"]
    elif rule == "controller_torque_discontinuity":
        assert t_reflex == pytest.approx(0.050)  # (the ramp's 980 N m/s passed; the step did not)
    else:  # (from rest, the torque starts at 10 ms: some cycles later, at a velocity past 2.61 + 0.1 rad/s)
        assert t_reflex >= 0.015
        said = next(e["what"] for e in log["events"] if e["what"].startswith("reflex: joint_velocity_violation"))
        assert float(said.split("dq joint 7 = ")[1].split(" ")[0]) > 2.71
    after = [m for m in statuses if m.robot_utime > t_reflex * 1e6 + 5000]
    assert after and all(m.robot_mode == 4 for m in after)
    assert all(m.joint_torque_desired[4] <= 12.0 for m in statuses)  # (13 N m never applied)


def test_the_panda_keeps_a_command_until_it_expires_and_20_lost_cycles_in_a_row_are_a_reflex(tmp_path):
    """Real time, a controller written from the message definitions answering only every third
    status (zero torque: the robot adds gravity) until 0.6 s, then none until 0.8 s, then every one:
    as the Franka driver, the robot keeps the last command until it expires (0.1 s: not while one
    in three comes), reports the measured control_command_success_rate (1/3 over the last 100
    cycles) without stopping for it (two lost in a row at most), and as the FCI stops after 20
    consecutive lost cycles (communication_constraints_violation, kReflex = 4), refusing the
    commands that follow. What the load decides is asserted only where the peer kept its pattern
    (a peer held back 20 cycles by the machine is a reflex too, by the same rule)."""
    from drake import lcmt_panda_status

    s = tmp_path / "arm.yaml"
    s.write_text(panda_5ms("arm_reorient").read_text() + "duration: 1.0\n")
    url, statuses, answered = _url(), [], []

    def on_status(lcm, d):
        m = lcmt_panda_status.decode(d)
        statuses.append(m)
        if (m.robot_utime < 600_000 and (m.robot_utime // 5000) % 3) or 600_000 <= m.robot_utime < 800_000:
            return
        lcm.Publish("PANDA_COMMAND", _panda_command(m.utime, [0.0] * 7))  # (the wall clock, as sent)
        answered.append(m.robot_utime)

    with _peer(url, PANDA_STATUS=on_status):
        robot = _start(["robot", str(s), "--lcm", url, "--out", str(tmp_path / "robot")], tmp_path / "r.log")
        assert robot.wait(timeout=120) == 0, (tmp_path / "r.log").read_text()
    log = json.loads((tmp_path / "robot" / "robot_log.json").read_text())
    events = [(e["t_s"], e["what"]) for e in log["events"]]
    reflex = [(t, w) for t, w in events if "communication_constraints_violation" in w]
    assert len(reflex) == 1 and "consecutive cycles without a valid command" in reflex[0][1], events
    # The reflex comes no sooner than 20 cycles after the last command the peer sent before it.
    last_before = max(u for u in answered if u <= reflex[0][0] * 1e6)
    assert reflex[0][0] >= last_before * 1e-6 + 19 * 0.005 - 1e-9, (reflex, last_before)
    seen = {m.robot_utime: m for m in statuses}
    early = sorted(u for u in answered if u < 600_000)
    kept_pattern = early and max(np.diff(early), default=0) <= 15_000 and early[0] <= 15_000
    if kept_pattern:  # (the peer answered every third status: two lost in a row at most)
        assert not any(w.startswith(("watchdog", "reflex")) for t, w in events if t < 0.6), events
        assert 0.6 < reflex[0][0] <= 0.75, events
        before = [m for u, m in seen.items() if 0.1e6 <= u < 0.6e6]
        assert before and all(m.robot_mode == 2 for m in before)
        # (The rate is of arrivals in each robot cycle: on a loaded machine a command now and then
        # lands in the next cycle, seen as 0.30 in a fresh clone beside a busy loop on each core.)
        full = [m.control_command_success_rate for u, m in seen.items() if 0.5e6 <= u < 0.6e6]
        spread = 0.02 if log["overruns"] <= 0.01 * log["samples"] else 0.06
        assert all(abs(r - 1 / 3) < spread for r in full), (full, log["overruns"])
    assert log["rejected"].get("in a reflex (an error recovery is needed)", 0) >= 25  # (the ~40 statuses after 0.8 s)
    assert all(m.robot_mode == 4 for u, m in seen.items() if u > reflex[0][0] * 1e6)


def test_a_health_fault_is_a_reflex_the_robot_stays_up_and_recovers_on_request(tmp_path):
    """A controller written from the message definitions drives joint 7 of the Panda into its limit
    (lock-step): the robot's health check finds it, and the robot goes into a reflex (zero effort,
    damping, logged) instead of exiting; it keeps publishing its status (kReflex), refuses and
    counts the commands, and an error recovery (a message on PANDA_RECOVER) is logged; the joint
    still at its limit after it, a second reflex. The program ends at the scenario's end with its
    log written."""
    from drake import lcmt_panda_status

    s = tmp_path / "arm.yaml"  # (without the FCI's rules: the step and the speed would be their reflexes first)
    s.write_text(panda_5ms("arm_reorient").read_text() + "duration: 0.6\ndriver: !PandaDriver {fci_rules: false}\n")
    url, statuses = _url(), []

    def on_status(lcm, d):
        m = lcmt_panda_status.decode(d)
        statuses.append((m.robot_utime, m.robot_mode))
        if m.robot_utime == 400_000:
            lcm.Publish("PANDA_RECOVER", b"")
        lcm.Publish("PANDA_COMMAND", _panda_command(m.robot_utime, [0.0] * 6 + [12.0]))  # (the robot adds gravity)

    with _peer(url, PANDA_STATUS=on_status):
        robot = _start(["robot", str(s), "--lockstep", "--lcm", url, "--out", str(tmp_path / "robot")], tmp_path / "r.log")
        assert robot.wait(timeout=120) == 0, (tmp_path / "r.log").read_text()
    log = json.loads((tmp_path / "robot" / "robot_log.json").read_text())
    events = [e["what"] for e in log["events"]]
    reflexes = [e for e in log["events"] if e["what"].startswith("reflex:")]
    assert reflexes and "joint 7 is at its limit" in reflexes[0]["what"], events
    assert any(e.startswith("error recovery") for e in events), events
    assert log["samples"] == 121 and log["rejected"].get("in a reflex (an error recovery is needed)", 0) > 0
    assert any(mode == 4 for utime, mode in statuses if utime > reflexes[0]["t_s"] * 1e6 + 5000)
    # The recovery turns the health check on again: joint 7, still pushed into its limit, is a
    # second fault, a second reflex (one only: the check is muted again until the next recovery).
    assert len(reflexes) == 2 and reflexes[1]["t_s"] > 0.4 and "joint 7 is at its limit" in reflexes[1]["what"], events


def test_the_status_carries_the_observers_external_torque(tmp_path):
    """The Panda with the scenario's momentum observer, in lock-step, held by a controller written
    from the message definitions (a joint PD about the start; the robot adds gravity) while the
    scenario's step wrench pushes the tool: once at rest, the status's joint_torque_external is
    J^T W at the measured joints (J from Pinocchio's model of the same URDF), to 1e-3."""
    from drake import lcmt_panda_status
    from helpers import require_module

    from kdhd_drake.robots.panda_model import urdf_path

    pin = require_module("pinocchio")
    s = tmp_path / "arm.yaml"
    s.write_text(panda_5ms("arm_pose_step").read_text() + "observer: {gain: 50.0}\n")
    url, statuses, q0 = _url(), [], []
    # Per joint, for the sampled loop at 5 ms: the wrist's inertia is a few grams' m^2.
    KP, KD = np.array([600.0, 600.0, 600.0, 600.0, 100.0, 100.0, 20.0]), np.array([40.0, 40.0, 40.0, 40.0, 5.0, 5.0, 1.0])

    def on_status(lcm, d):
        m = lcmt_panda_status.decode(d)
        statuses.append(m)
        q, v = np.array(m.joint_position), np.array(m.joint_velocity)
        if not q0:
            q0.append(q)
        lcm.Publish("PANDA_COMMAND", _panda_command(m.robot_utime, list(-KP * (q - q0[0]) - KD * v)))

    with _peer(url, PANDA_STATUS=on_status):
        robot = _start(["robot", str(s), "--lockstep", "--lcm", url, "--out", str(tmp_path / "robot")], tmp_path / "r.log")
        assert robot.wait(timeout=300) == 0, (tmp_path / "r.log").read_text()
    last = max(statuses, key=lambda m: m.robot_utime)
    model = pin.buildModelFromUrdf(str(urdf_path()))
    data = model.createData()
    q = np.array(last.joint_position)
    J = pin.computeFrameJacobian(model, data, q, model.getFrameId("panda_tool"), pin.LOCAL_WORLD_ALIGNED)  # [v; w]
    W = load_scenario(s).wrench
    expected = J.T @ np.concatenate([W.force_W, W.torque_W])
    np.testing.assert_allclose(last.joint_torque_external, expected, atol=1e-3 * np.max(np.abs(expected)))
    before = [m for m in statuses if m.robot_utime < 0.5e6]
    assert before and max(np.max(np.abs(m.joint_torque_external)) for m in before) < 1e-6


def test_live_gains_from_the_bus_are_blended_in_from_the_next_sample_and_a_bad_message_is_refused(tmp_path):
    """A robot written from the message definitions alone (DrakeLcm, lcmt_panda_*) holds the Panda
    off its reference (a constant q: e constant, e_dot 0, e^(alpha) constant), and between the
    statuses of samples 39 and 40 a peer sends, on PANDA_GAINS (Drake's lcmt_viewer_command), first
    a message with an unknown key, then one with a good key and a bad value, then k_P[0] = 5000 N/m.
    The first two are refused whole (the good key of the second rolled back) and counted;
    the second is taken from sample 40 and blended in over --transition 0.1 s: every gain is (1 - s)
    G_0 + s G_1, so the command (tau_0 + s (tau_1 - tau_0) at a fixed q) moves by the quintic
    s = 10u^3 - 15u^4 + 6u^5, u = (t - t_40)/T, sample by sample, by hand."""
    from drake import lcmt_panda_command, lcmt_viewer_command
    from pydrake.lcm import DrakeLcm

    from kdhd_drake.scenario.resolve import resolve

    url = _url()
    scenario_file = panda_5ms("arm_pose_step")
    r = resolve(load_scenario(scenario_file))
    q = r.robot.start_joint_positions(r.reference.value(0.0).ravel()) + np.array([0.02, -0.01, 0.0, 0.01, 0.0, 0.0, 0.0])
    n, k_change, T = 100, 40, 0.1
    lcm, commands = DrakeLcm(url), {}
    lcm.Subscribe("PANDA_COMMAND", lambda d: commands.setdefault(lcmt_panda_command.decode(d).utime,
                                                                   np.array(lcmt_panda_command.decode(d).joint_torque)))

    def status(utime):
        return _panda_status(q, utime)

    def gains(data):
        m = lcmt_viewer_command()
        m.command_type, m.command_data = lcmt_viewer_command.STATUS, data
        return m.encode()

    us = round(r.Ts * 1e6)
    ctrl = _start(["controller", str(scenario_file), "--lockstep", "--lcm", url, "--live-gains", "--transition", str(T),
                   "--until", str((n - 1) * r.Ts), "--out", str(tmp_path / "ctrl")], tmp_path / "c.log")
    try:
        for k in range(n):
            if k == k_change:
                lcm.Publish("PANDA_GAINS", gains('{"controller.k_P[0]": 5000.0, "controller.stiffness": 1.0}'))
                lcm.Publish("PANDA_GAINS", gains('{"controller.k_P[1]": 3000.0, "controller.zeta": -1.0}'))
                lcm.Publish("PANDA_GAINS", gains('{"controller.k_P[0]": 5000.0}'))
            deadline = time.monotonic() + 60
            while k * us not in commands:
                assert time.monotonic() < deadline, (tmp_path / "c.log").read_text()
                lcm.Publish("PANDA_STATUS", status(k * us))
                lcm.HandleSubscriptions(20)
        assert ctrl.wait(timeout=60) == 0, (tmp_path / "c.log").read_text()
    finally:
        if ctrl.poll() is None:
            ctrl.kill()
    tau = np.array([commands[k * us] for k in range(n)])
    before, after = tau[k_change - 1], tau[-1]
    assert np.max(np.abs(after - before)) > 0.1  # (the change moves the command: 0.38 N m on joint 6)
    np.testing.assert_allclose(tau[5:k_change + 1], np.tile(before, (k_change - 4, 1)), rtol=1e-9, atol=1e-9)
    for k in range(k_change, n):
        u = min((k - k_change) * r.Ts / T, 1.0)
        s = 10 * u**3 - 15 * u**4 + 6 * u**5
        np.testing.assert_allclose(tau[k], before + s * (after - before), rtol=1e-9, atol=1e-9 * np.max(np.abs(after)))
    bridge = json.loads((tmp_path / "ctrl" / "metrics.json").read_text())["bus"]
    assert bridge["rejected"] == {"gains message": 2} and bridge["path"] == "diagram"  # (each refused message counted)
    events = [e["what"] for e in bridge["events"]]
    assert any("refused a gains message" in e and "controller.stiffness" in e for e in events), events
    assert any(e.startswith(f"gains from t = {k_change * r.Ts:.4f} s") for e in events), events
    header, data = _csv(tmp_path / "ctrl" / "signals.csv")
    K_x = data[:, header.index("gains_applied_K_x")]  # (the applied stiffness logged, sample by sample)
    assert K_x[k_change] == 1500.0 and K_x[-1] == 5000.0
    # The second refused message's good key (k_P[1] = 3000) was rolled back with it: K_y stays the scenario's.
    K_y = data[:, header.index("gains_applied_K_y")]
    np.testing.assert_allclose(K_y, 1500.0, rtol=1e-12)  # (3000 if it leaked)


@pytest.mark.parametrize("implementation", ["compiled", "python"])
@pytest.mark.parametrize("recover", [False, True])
def test_the_controller_reports_a_reflex_the_robot_reports_and_sends_the_recovery_when_asked(tmp_path, implementation, recover):
    """A robot written from the message definitions alone (lock-step) reports kReflex (4) from
    sample 20 to 59: the controller says so once, at sample 20, on stderr and in its log, counts the
    40 statuses, logs the robot leaving it, and exits 4; with --automatic-error-recovery it sends an
    error recovery on PANDA_RECOVER at once (and every 100 statuses while it lasts: once here) and
    exits 0."""
    from drake import lcmt_panda_command
    from pydrake.lcm import DrakeLcm

    from kdhd_drake.scenario.resolve import resolve

    url = _url()
    s = tmp_path / "arm.yaml"
    s.write_text(panda_5ms("arm_pose_step").read_text().replace("controller:\n", f"controller:\n  implementation: {implementation}\n", 1))
    r = resolve(load_scenario(s))
    q = r.robot.start_joint_positions(r.reference.value(0.0).ravel())
    n = 80
    lcm, commands, recoveries = DrakeLcm(url), {}, []
    lcm.Subscribe("PANDA_COMMAND", lambda d: commands.setdefault(lcmt_panda_command.decode(d).utime, True))
    lcm.Subscribe("PANDA_RECOVER", lambda d: recoveries.append(len(commands)))
    us = round(r.Ts * 1e6)
    ctrl = subprocess.Popen(EXE + ["controller", str(s), "--lockstep", "--lcm", url, "--until", str((n - 1) * r.Ts), "--out",
                                   str(tmp_path / "ctrl")] + (["--automatic-error-recovery"] if recover else []),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    STARTED.append(ctrl)
    for k in range(n):
        deadline = time.monotonic() + 60
        while k * us not in commands:
            assert time.monotonic() < deadline and ctrl.poll() is None, ctrl.communicate(timeout=10)
            lcm.Publish("PANDA_STATUS", _panda_status(q, k * us, 4 if 20 <= k < 60 else 2))
            lcm.HandleSubscriptions(20)
    out, err = ctrl.communicate(timeout=60)
    assert ctrl.returncode == (0 if recover else 4), out + err
    assert err.count("the robot reports a reflex") == 1 and "t = 0.100 s" in err, err
    bridge = json.loads((tmp_path / "ctrl" / "metrics.json").read_text())["bus"]
    assert bridge["robot_reflexes"] == 1 and bridge["statuses_in_reflex"] == 40
    events = [(e["t_s"], e["what"]) for e in bridge["events"]]
    assert any(t == pytest.approx(20 * r.Ts) and "reports a reflex" in w for t, w in events), events
    assert any(t == pytest.approx(60 * r.Ts) and "left its reflex" in w for t, w in events), events
    for _ in range(20):
        lcm.HandleSubscriptions(10)
    assert bridge["recoveries_sent"] == (1 if recover else 0) and len(recoveries) == bridge["recoveries_sent"]
    assert not recoveries or recoveries[0] == 21  # (sent with the answer to sample 20's status)
