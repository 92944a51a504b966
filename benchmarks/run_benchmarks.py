"""Benchmarks (run by hand or `make bench`; not part of the test suite).

Prints a Markdown table of:
1. one case A run (7 s, comparison I, KDHD, t_ramp 0.5 s) at plant steps 2.5, 1 and 0.5 ms: wall time,
   real-time factor, largest closure error, and the case B steady-state error (KDHDc) at that step;
2. the controller's cost per update (the pure law, and the Drake system inside a run) for n = 10, 100, 1000;
3. the whole `reproduce` wall time (skip with --no-reproduce).
"""

import argparse
import os
import platform
import tempfile
import time
import timeit
from pathlib import Path

import numpy as np


def _best_of(fn, repeat=3):
    best = float("inf")
    out = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def plant_steps():
    from kdhd_drake import cases
    from kdhd_drake.simulation import gains_of, simulate

    rows = []
    for h in (0.0025, 0.001, 0.0005):
        s = cases.case_a("I", "KDHD", 0.5, time_step=h)
        wall, sig = _best_of(lambda: simulate(s))
        b = cases.with_changes(cases.case_b("KDHDc"), plant__time_step=h)
        sb = simulate(b)
        expected = np.linalg.solve(gains_of(b.controller).static_stiffness, b.wrench.force_W)
        ss_err = np.max(np.abs((sb["x"][-1] - sb["xd"][-1]) / expected - 1))
        rows.append((h, wall, s.end_time / wall, float(np.max(sig["closure"])), float(np.max(sig["rotation"])), ss_err))
    return rows


def controller_cost():
    from kdhd_drake import cases
    from kdhd_drake.control import ImpedanceControlLaw, Puu3Kinematics
    from kdhd_drake.kinematics import inverse_kinematics
    from kdhd_drake.simulation import gains_of, simulate

    rows = []
    for n in (10, 100, 1000):
        s = cases.with_changes(cases.case_a("I", "KDHD", 0.5), controller__n=n, duration=2.0)
        law = ImpedanceControlLaw(gains_of(s.controller), Puu3Kinematics())
        hist = np.zeros(law.history_shape)
        q = inverse_kinematics([0.01, 0.02, -0.34])
        xd = np.array([0.0, 0.0, -0.35])
        number = 2000
        per = min(timeit.repeat(lambda: law.step(hist, True, q, xd), number=number, repeat=3)) / number
        wall, _ = _best_of(lambda: simulate(s), repeat=2)
        rows.append((n, per * 1e6, wall))
    return rows


def reproduce_time():
    from kdhd_drake.reproduce import reproduce

    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        reproduce(Path(d) / "results", progress=False)
        return time.perf_counter() - t0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--no-reproduce", action="store_true")
    args = ap.parse_args(argv)
    cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), platform.processor())
    print(f"Machine: {cpu}, {os.cpu_count()} cores, Python {platform.python_version()}, drake "
          f"{__import__('importlib.metadata').metadata.version('drake')}\n")
    print("| plant step | wall time, 7 s case A | real-time factor | max closure error | max platform rotation | case B steady-state error (KDHDc) |")
    print("|---|---|---|---|---|---|")
    for h, wall, rtf, closure, rot, ss in plant_steps():
        print(f"| {h * 1e3:g} ms | {wall:.2f} s | {rtf:.1f}x | {closure:.2e} m | {rot:.2e} rad | {ss:.1e} (relative) |")
    print("\n| filter memory n | pure law per update | 2 s closed-loop run (wall) |")
    print("|---|---|---|")
    for n, per_us, wall in controller_cost():
        print(f"| {n} | {per_us:.0f} µs | {wall:.2f} s |")
    if not args.no_reproduce:
        print(f"\nWhole `kdhd-drake reproduce` (62 runs, figures, report, animation): {reproduce_time():.1f} s wall")


if __name__ == "__main__":
    main()
