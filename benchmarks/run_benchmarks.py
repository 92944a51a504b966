"""Benchmarks (run by hand or `make bench`; not part of the test suite).

Prints Markdown tables of:
1. the Python callbacks Drake makes in one 7 s case A run, and how many fall on plant steps that
   are not controller samples (the target is 0);
2. one case A run (7 s, comparison I, KDHD, t_ramp 0.5 s) at plant steps 2.5, 1 and 0.5 ms: wall
   time of ``simulate`` (resolve, build and run) and of the run alone, real-time factor, largest
   closure error, and the case B steady-state error (KDHDc) at that step;
3. the controller's cost per update (the pure law) and a 2 s run for n = 10, 100, 1000;
4. the whole `reproduce` wall time (skip with --no-reproduce);
5. each robot (case A on the 3-PUU, scara_approach on the SCARA, case A in six coordinates on the
   Stewart platform, a 5 s arm_reorient on the Panda; 1 ms plant steps): the run against the same
   plant driven by a C++ TrajectorySource replaying the run's own efforts (no controller, no
   Python), as a ratio in one run, and the law's cost per sample, with the compiled law (its one
   call into buffers) and the Python law beside it, and the goals of the compiled laws
   (``--robots-only``: these tables and the bus's goal run alone); then, per robot, where the
   compiled run's time goes: the controller's four ports against its one port read, the health
   check, the loggers, the sample's own work and Drake's call of a nearly empty Python update, per
   sample, against the goals of issue #44; then case A at
   three plant steps against two ceilings: the same run with its law replaced by a table look-up of
   its own outputs (what any faster law in the same Python sample could reach), then also without
   the health check and without the loggers: the time per sample of the law, the check, the loggers
   and the rest, and the time per sample the goal would leave the law.
Each time is the best of several runs (the machine is shared; the spread is reported).
"""

import os
import platform
import sys
import tempfile
import time
import timeit
from collections import Counter
from pathlib import Path

import numpy as np

from kdhd_drake.app.cli import script_parser
from kdhd_drake.core.control import ControllerOutput


def _best_of(fn, repeat=3):
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), max(times), out


def python_callbacks():
    """(callbacks by function, plant steps, callbacks at instants that are neither a sample nor a check)."""
    from pydrake.systems.analysis import Simulator

    from kdhd_drake.scenario import cases
    from kdhd_drake.scenario.diagram import build_diagram

    s = cases.case_a("I", "KDHD", 0.5)
    h = build_diagram(s)
    sim = Simulator(h.diagram)
    ctx = sim.get_mutable_context()
    h.resolved.robot.set_start(h.robot, h.robot.plant.GetMyMutableContextFromRoot(ctx), s.trajectory.start_W)
    sim.Initialize()
    here = sys._getframe()
    counts, off_sample = Counter(), []
    Ts, check = s.controller.Ts, s.health.check_period

    def profile(frame, event, arg):
        if event == "call" and frame.f_back is here:  # a call from C++ (AdvanceTo) into Python
            counts[frame.f_code.co_name] += 1
            t = ctx.get_time()
            if min(abs(t / Ts - round(t / Ts)), abs(t / check - round(t / check))) > 1e-6:
                off_sample.append((t, frame.f_code.co_name))

    end = s.end_time
    sys.setprofile(profile)
    try:
        sim.AdvanceTo(end)
    finally:
        sys.setprofile(None)
    steps = int(round(s.end_time / s.plant_config.time_step))
    return counts, steps, off_sample


def plant_steps():
    from kdhd_drake.scenario import cases
    from kdhd_drake.scenario.resolve import resolve
    from kdhd_drake.scenario.run import simulate

    rows = []
    for h in (0.0025, 0.001, 0.0005):
        s = cases.case_a("I", "KDHD", 0.5, time_step=h)
        simulate(s)  # warm-up
        wall, worst, sig = _best_of(lambda: simulate(s), repeat=5)
        r = resolve(s)
        advance = min(_advance_time(r) for _ in range(3))
        b = cases.case_b("KDHDc")
        b.plant_config.time_step = h
        sb = simulate(b)
        expected = sb.resolved.static_displacement()
        ss_err = np.max(np.abs((sb["x"][-1] - sb["xd"][-1]) / expected - 1))
        rows.append((h, wall, worst, advance, s.end_time / wall, float(np.max(sig["closure"])),
                     float(np.max(sig["rotation"])), ss_err))
    return rows


def controller_cost():
    """(label, pure law per update [us], 2 s closed-loop run [s]) per discretisation and memory."""
    from kdhd_drake.core.puu3_kinematics import inverse_kinematics
    from kdhd_drake.scenario import cases
    from kdhd_drake.scenario.resolve import resolve
    from kdhd_drake.scenario.run import simulate

    variants = [("gl, n = 10", {"controller.n": 10}), ("gl, n = 100", {"controller.n": 100}),
                ("gl, n = 1000", {"controller.n": 1000}),
                ("gl_long, n = 1000", {"controller.n": 1000, "controller.discretization.kind": "gl_long"}),
                ("gl_long, n = 10000", {"controller.n": 10000, "controller.discretization.kind": "gl_long"}),
                ("oustaloup, N = 3", {"controller.discretization.kind": "oustaloup", "controller.discretization.order": 3}),
                ("cfe_tustin, order 3", {"controller.discretization.kind": "cfe_tustin", "controller.discretization.order": 3})]
    rows = []
    for label, changes in variants:
        s = cases.with_changes(cases.case_a("I", "KDHD", 0.5), dict(changes, duration=2.0))
        law = resolve(s).law
        q = inverse_kinematics([0.01, 0.02, -0.34])
        xd = np.array([0.0, 0.0, -0.35])
        _, first = law.step(np.zeros(law.state_size), False, q, xd)
        state = law.step(np.zeros(law.state_size), False, q, xd)[0]
        number = 1000
        per = min(timeit.repeat(lambda: law.step(state, True, q, xd), number=number, repeat=3)) / number
        wall, _, _ = _best_of(lambda: simulate(s), repeat=2)
        rows.append((label, per * 1e6, wall))
    return rows


# The Panda at the 5 ms cycle its speed goals were set and measured at (issue #44): the shipped arm
# scenarios now run at a Franka's 1 kHz, one controller sample a plant step (issue #45).
AT_5_MS = ("arm_reorient",)


def bench_scenario(name: str, changes: dict):
    """The shipped scenario ``name`` as the benchmarks run it (the Panda's at 5 ms: AT_5_MS), with ``changes``."""
    from kdhd_drake.scenario.cases import arm_at_5_ms, shipped_scenario
    from kdhd_drake.scenario.files import with_changes

    return arm_at_5_ms(name, changes) if name in AT_5_MS else with_changes(shipped_scenario(name), changes)


ROBOT_RUNS = (("3-PUU, case A (KDHD, I, 0.5 s)", "case_a", 7.0), ("SCARA, scara_approach", "scara_approach", 5.0),
              ("Stewart, case A in six coordinates", "stewart_case_a", 7.0),
              ("Panda, arm_reorient (pose, null space)", "arm_reorient", 5.0),
              ("Delta (!ClosedChain), case A", "delta_case_a", 7.0))


def python_profile(name: str, duration: float, top: int = 8):
    """[(function, microseconds of its own per controller sample)] of the Python called during one
    run's AdvanceTo (cProfile; a profile inflates small calls, so read the proportions)."""
    import cProfile
    import pstats

    from kdhd_drake.scenario.diagram import build_diagram
    from kdhd_drake.scenario.resolve import resolve
    from kdhd_drake.scenario.run import make_simulator

    r = resolve(bench_scenario(name, {"duration": duration}))
    sim = make_simulator(build_diagram(r))
    sim.Initialize()
    prof = cProfile.Profile()
    prof.enable()
    sim.AdvanceTo(r.end_time)
    prof.disable()
    stats = pstats.Stats(prof).stats
    samples = r.n_samples
    rows = sorted(((f"{fn[2]} ({Path(fn[0]).name}:{fn[1]})", tt) for fn, (cc, nc, tt, ct, callers) in stats.items()),
                  key=lambda x: -x[1])
    total = sum(tt for _, tt in rows)
    return [(label, tt / samples * 1e6) for label, tt in rows[:top]], total / samples * 1e6


def _advance_time(r) -> float:
    """Wall time [s] of the run's AdvanceTo alone (the diagram built and initialised before)."""
    from kdhd_drake.scenario.diagram import build_diagram
    from kdhd_drake.scenario.run import make_simulator

    sim = make_simulator(build_diagram(r))
    sim.Initialize()
    t0 = time.perf_counter()
    sim.AdvanceTo(r.end_time)
    return time.perf_counter() - t0


def _replay_time(r, sig) -> float:
    """Wall time [s] of AdvanceTo of the run's plant alone, driven by a C++ TrajectorySource
    replaying the run's own efforts ``sig["tau"]`` (no controller, no Python)."""
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import TrajectorySource
    from pydrake.trajectories import PiecewisePolynomial

    builder = DiagramBuilder()
    handles = r.robot.add_plant(builder, r.scenario.plant_config)
    src = builder.AddSystem(TrajectorySource(PiecewisePolynomial.ZeroOrderHold(sig.t, sig["tau"].T)))
    builder.Connect(src.get_output_port(), handles.actuation_input_port)
    sim = Simulator(builder.Build())
    r.robot.set_start(handles, handles.plant.GetMyMutableContextFromRoot(sim.get_mutable_context()),
                      r.reference.value(0.0).ravel())
    sim.Initialize()
    t0 = time.perf_counter()
    sim.AdvanceTo(r.end_time)
    return time.perf_counter() - t0


def robot_benchmark(name: str, duration: float, repeat=3, plant_step: float | None = None, implementation="compiled"):
    """(controller run [s], plant alone replaying its efforts [s], law per sample [us]) of a shipped
    scenario's run (at ``plant_step`` [s] if given) with the law's ``implementation``, best of
    ``repeat``. The compiled law's cost is its one call as the controller makes it (into buffers);
    the Python law's, its ``step``."""
    from kdhd_drake.core.compiled import CompiledLaw
    from kdhd_drake.scenario.resolve import resolve
    from kdhd_drake.scenario.run import simulate

    s = bench_scenario(name, {"duration": duration, "controller.implementation": implementation,
                              **({"plant_config.time_step": plant_step} if plant_step else {})})
    r = resolve(s)
    sig = simulate(r)

    run = min(_advance_time(r) for _ in range(repeat))
    plant = min(_replay_time(r, sig) for _ in range(repeat))
    law = r.law
    q = np.ascontiguousarray(sig["q"][10])
    x_d = np.ascontiguousarray(sig["xd"][10])
    q_dot = np.zeros(len(q))
    x_d_dot = np.zeros(law.kinematics.num_e)
    state = law.step(np.zeros(law.state_size), False, q, x_d, q_dot)[0]
    if implementation == "compiled":
        c = CompiledLaw(law)
        c.start()
        out_state, diag, tau = np.empty(c.state_size), np.empty(c.diagnostics_size), np.empty(c.num_q)
        call = lambda: c.native.step(state, True, q, x_d, q_dot, x_d_dot, out_state, diag, tau)  # noqa: E731
    else:
        call = lambda: law.step(state, True, q, x_d, q_dot)  # noqa: E731
    number = 5000 if implementation == "compiled" else 500
    per = min(timeit.repeat(call, number=number, repeat=5)) / number
    return run, plant, per * 1e6


# The goals of the compiled laws (issue #32): the law per sample [us], and the speed against the
# plant alone at a 1 ms plant step, by ROBOT_RUNS' scenario.
LAW_GOAL_US = {"case_a": 5.0, "scara_approach": 5.0, "stewart_case_a": 15.0, "arm_reorient": 15.0, "delta_case_a": 30.0}
PARTS_GOAL = {"case_a": 0.85, "scara_approach": 0.70, "stewart_case_a": 0.85, "arm_reorient": 0.65, "delta_case_a": 0.70}  # (issue #44)
SPEED_GOAL = {"case_a": 0.80, "scara_approach": 0.70, "stewart_case_a": 0.70, "arm_reorient": 0.60, "delta_case_a": 0.60}  # (the Delta: #46)


class _LookedUpLaw:
    """The run's own law with its work replaced by a table look-up of what it computed in the run:
    the same diagram, controller system, health check and loggers, a law that costs (almost) nothing."""

    def __init__(self, law, sig):
        self._law = law
        self._rows = [ControllerOutput(tau=sig["tau"][k], x=sig["x"][k], e=sig["e"][k], e_dot=sig["edot"][k],
                                       e_frac=sig["efrac"][k]) for k in range(len(sig.t))]
        self._k = 0

    def __getattr__(self, name):
        return getattr(self._law, name)

    def step(self, state, started, q, x_d, q_dot=None, x_d_dot=None):
        out = self._rows[min(self._k, len(self._rows) - 1)]
        self._k += 1
        return state, out


def ceilings(name: str, duration: float, plant_step: float | None = None, repeat=3):
    """Where a run's time goes beyond its plant's, best of ``repeat`` each, one process: (plant alone
    [s], project run [s], the run with its law looked up [s], the same without the health check
    (checked once, at the start) [s], and also without the five loggers [s]). The differences are the
    law's share, the check's, the loggers', and the rest (the controller system's Python sample
    around its law, the other systems): what any faster law in the same Python sample could remove."""
    import dataclasses
    from unittest import mock

    from kdhd_drake.scenario import diagram
    from kdhd_drake.scenario.resolve import resolve
    from kdhd_drake.scenario.run import simulate

    # (The Python law: the look-up replaces its step; the compiled path would compile the real law.)
    changes = {"duration": duration, "controller.implementation": "python",
               **({"plant_config.time_step": plant_step} if plant_step else {})}
    r = resolve(bench_scenario(name, changes))
    sig = simulate(r)
    unchecked = resolve(bench_scenario(name, dict(changes, **{"health.check_period": 1e3})))

    def looked_up(res):
        return _advance_time(dataclasses.replace(res, law=_LookedUpLaw(res.law, sig)))

    def no_loggers():  # the same diagram with LogVectorOutput adding nothing (the run alone needs no log)
        with mock.patch.object(diagram, "LogVectorOutput", lambda *args, **kwargs: None):
            return looked_up(unchecked)

    times = [min(_replay_time(r, sig) for _ in range(repeat)), min(_advance_time(r) for _ in range(repeat)),
             min(looked_up(r) for _ in range(repeat)), min(looked_up(unchecked) for _ in range(repeat)),
             min(no_loggers() for _ in range(repeat))]
    return tuple(times)


def compiled_parts(name: str, duration: float, repeat=5):
    """Where a compiled run's time goes, best of ``repeat`` each, one process, per sample [us]:
    (the plant alone, the ports (the controller on its q, q_dot, x_d ports as a user's diagram wires
    them, less the one port read of the scenario's), the health check (checked once instead of every
    check_period), the loggers (LogVectorOutput adding nothing), the sample's own work (the sample
    against one that only writes the run's recorded effort), and the floor: Drake's call of that
    nearly empty Python update and the rest of the diagram), and the run's ratio to the plant."""
    from unittest import mock

    from pydrake.systems.framework import EventStatus

    from kdhd_drake.scenario import diagram
    from kdhd_drake.scenario.files import with_changes
    from kdhd_drake.scenario.resolve import resolve
    from kdhd_drake.scenario.run import simulate
    from kdhd_drake.systems.impedance_controller import ImpedanceController

    r = resolve(bench_scenario(name, {"duration": duration}))
    sig = simulate(r)
    unchecked = resolve(with_changes(r.scenario, {"health.check_period": 1e3}))
    tau = [np.ascontiguousarray(row) for row in sig["tau"]]

    def writes_effort_only(self, context, state):  # (the effort the run applied at this sample, nothing else)
        k = min(round(context.get_time() / self._Ts), len(tau) - 1)
        state.get_mutable_discrete_state().get_mutable_vector(self._actuation).SetFromVector(tau[k])
        return succeeded

    def bare(floor=False):
        with mock.patch.object(diagram, "LogVectorOutput", lambda *args, **kwargs: None):
            if not floor:
                return _advance_time(unchecked)
            with mock.patch.object(ImpedanceController, "_sample", writes_effort_only):
                return _advance_time(unchecked)

    def ports():
        with mock.patch.object(diagram, "ONE_PORT_READ", False):
            return _advance_time(r)

    succeeded = EventStatus.Succeeded()
    times = {"plant": [], "ports": [], "run": [], "unchecked": [], "bare": [], "floor": []}
    for _ in range(repeat):  # (interleaved: a change of the host's load falls on every column)
        times["plant"].append(_replay_time(r, sig))
        times["ports"].append(ports())
        times["run"].append(_advance_time(r))
        times["unchecked"].append(_advance_time(unchecked))
        times["bare"].append(bare())
        times["floor"].append(bare(floor=True))
    b = {k: min(v) for k, v in times.items()}
    n = r.n_samples
    per = [(b["ports"] - b["run"]) / n, (b["run"] - b["unchecked"]) / n, (b["unchecked"] - b["bare"]) / n,
           (b["bare"] - b["floor"]) / n, (b["floor"] - b["plant"]) / n, b["plant"] / n]
    return [1e6 * v for v in per], b["plant"] / b["run"], b["plant"] / b["ports"], r.Ts


def reproduce_time(extrapolate=True):
    from kdhd_drake.app.reproduce import reproduce

    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        reproduce(Path(d) / "results", progress=False, extrapolate=extrapolate)
        return time.perf_counter() - t0


def main(argv=None):
    ap = script_parser(__doc__)
    ap.add_argument("--no-reproduce", action="store_true", help="skip timing the whole reproduce")
    ap.add_argument("--robots-only", action="store_true", help="only the per-robot table (item 5)")
    ap.add_argument("--no-bus", action="store_true", help="skip the bus's 60 s real-time goal run (Panda, 1 kHz, both laws)")
    ap.add_argument("--plant-steps", default="0.0005,0.0025", metavar="SECONDS,...",
                    help="case A's ratio to the plant alone also at these plant steps (item 5)")
    args = ap.parse_args(argv)
    cpu = next((line.split(":", 1)[1].strip() for line in open("/proc/cpuinfo") if line.startswith("model name")),
               platform.processor())
    from importlib.metadata import version

    print(f"Machine: {cpu}, {os.cpu_count()} cores, Python {platform.python_version()}, drake {version('drake')}\n")
    print("| robot, run (1 ms plant) | plant alone (its efforts replayed) | compiled law: run | speed: ratio to the plant "
          "alone (goal) | law per sample (goal) | Python law: run | speed | law per sample |\n|---|---|---|---|---|---|---|---|")
    for label, name, duration in ROBOT_RUNS:
        run, plant, per = robot_benchmark(name, duration)
        run_py, plant_py, per_py = robot_benchmark(name, duration, implementation="python")
        print(f"| {label}, {duration:g} s | {plant:.2f} s ({duration / plant:.1f}x real time) | {run:.2f} s | "
              f"**{plant / run:.2f}** (≥ {SPEED_GOAL[name]:.2f}) | **{per:.1f} µs** (≤ {LAW_GOAL_US[name]:g} µs) | {run_py:.2f} s | "
              f"{plant_py / run_py:.2f} | {per_py:.0f} µs |", flush=True)
    print("\n| robot, run (compiled law, 1 ms plant) | Ts | speed: ports / one port read (goal) | per sample: ports, "
          "health check, loggers, the sample's work, Drake's Python update and the rest, plant [µs] |\n|---|---|---|---|")
    for label, name, duration in ROBOT_RUNS:
        per, ratio, ratio_ports, Ts = compiled_parts(name, duration)
        print(f"| {label}, {duration:g} s | {Ts * 1e3:g} ms | {ratio_ports:.2f} / **{ratio:.2f}** (≥ {PARTS_GOAL[name]:.2f}) | "
              + ", ".join(f"{v:.1f}" for v in per) + " |", flush=True)
    print("\n| case A (7 s), plant step | speed: ratio to the plant alone |\n|---|---|")
    for h in (float(v) for v in args.plant_steps.split(",") if v.strip()):
        run, plant, _ = robot_benchmark("case_a", 7.0, plant_step=h)
        print(f"| {h * 1e3:g} ms | {plant / run:.2f} |")
    print("\n| case A (7 s, 1400 samples), plant step | plant alone | project run (ratio) | its law looked up "
          "(same diagram, check, loggers) | and no health check | and no loggers | per sample: law, check, loggers, "
          "rest | goal | time per sample the goal leaves the law |\n|---|---|---|---|---|---|---|---|---|")
    for h, goal in ((0.001, 0.85), (0.0005, 0.75), (0.0025, 0.75)):
        plant, run, looked, unchecked, bare = ceilings("case_a", 7.0, plant_step=h, repeat=5)
        per = [(a - b) / 1400 * 1e6 for a, b in ((run, looked), (looked, unchecked), (unchecked, bare), (bare, plant))]
        budget = (plant / goal - looked) / 1400 * 1e6
        print(f"| {h * 1e3:g} ms | {plant:.2f} s | {run:.2f} s ({plant / run:.2f}) | {looked:.2f} s ({plant / looked:.2f}) "
              f"| {unchecked:.2f} s ({plant / unchecked:.2f}) | {bare:.2f} s ({plant / bare:.2f}) "
              f"| {', '.join(f'{v:.0f}' for v in per)} µs | {goal:.2f} | {budget:.0f} µs |")
    print()
    for label, name, duration in ROBOT_RUNS[:2]:
        rows, total = python_profile(name, duration)
        print(f"| Python per sample, {label} (profiled, own time) | µs |\n|---|---|")
        for fn, us in rows:
            print(f"| `{fn}` | {us:.0f} |")
        print(f"| all Python | {total:.0f} |\n")
    if not args.no_bus:
        import bridge_latency

        print("\nThe bus in real time, the goal's run (`benchmarks/bridge_latency.py --goal`: status sent -> its command "
              "at the robot; goal: p99 <= 0.25 ms, at most 1 missed deadline in 10^4):\n")
        print("| run | law | Ts | median | 99th percentile | max | missed deadlines | real-time factor |\n|---|---|---|---|---|---|---|---|")
        with tempfile.TemporaryDirectory() as d:
            for implementation in ("compiled", "python"):
                print(bridge_latency.run("Panda, arm_reorient", "arm_reorient.yaml", 0.001, Path(d), implementation, 60.0), flush=True)
    if args.robots_only:
        return
    counts, steps, off = python_callbacks()
    print("| Python callbacks from Drake in a 7 s case A run | count |\n|---|---|")
    for name, c in counts.most_common():
        print(f"| `{name}` | {c} |")
    print(f"| plant steps | {steps} |\n| callbacks on plant steps that are not samples or checks | {len(off)} |\n")
    print("| plant step | `simulate` wall (best; worst) | run alone | real-time factor | max closure error | "
          "max platform rotation | case B steady-state error (KDHDc) |")
    print("|---|---|---|---|---|---|---|")
    for h, wall, worst, adv, rtf, closure, rot, ss in plant_steps():
        print(f"| {h * 1e3:g} ms | {wall:.2f} s ({worst:.2f} s) | {adv:.2f} s | {rtf:.1f}x | {closure:.2e} m | {rot:.2e} rad "
              f"| {ss:.1e} (relative) |")
    print("\n| discretisation | pure law per update | 2 s closed-loop run (wall) |")
    print("|---|---|---|")
    for label, per_us, wall in controller_cost():
        print(f"| {label} | {per_us:.0f} µs | {wall:.2f} s |")
    if not args.no_reproduce:
        print(f"\nWhole `kdhd-drake reproduce` (74 runs, figures, report, animation): {reproduce_time():.1f} s wall; "
              f"with `--no-extrapolate` (62 runs): {reproduce_time(False):.1f} s")


if __name__ == "__main__":
    main()
