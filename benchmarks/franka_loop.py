"""The controller in libfranka's torque loop against franka-sim (a benchmark, not a test: run it on
an idle machine; `make franka-sim` first):

    .venv/bin/python benchmarks/franka_loop.py [--seconds 60]

Side by side, in one run against the same franka-sim (franka_pose's arm, FCI rules on):
1. ``kdhd-drake franka --loop cpp`` on scenarios/franka_pose.yaml: the compiled law and libfranka's
   own limitRate on a C++ thread (kdhd_drake_native._franka, linking the wheel's libfranka);
2. ``kdhd-drake franka --loop python``: the same cycle through pylibfranka in Python;
3. the least a Python loop through pylibfranka can do: a joint-space hold with the same rate limit
   (readOnce, a PD on q and dq in NumPy, writeOnce): the floor of the bindings and the Python;
the controller's cost per cycle (from after readOnce returns to before writeOnce: median, p99,
max), the least success rate over the run, the cycles lost, the reflexes. Prints a Markdown table.
"""

import argparse
import gc
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def hold_loop(seconds: float) -> dict:
    """A joint-space hold at the measured pose through pylibfranka: the floor of a Python loop."""
    import pylibfranka as fr

    from kdhd_drake.app.franka import lost_cycles, real_time_priority
    from kdhd_drake.core.fci import limit_rate

    robot = fr.Robot("127.0.0.1", fr.RealtimeConfig.kIgnore)
    q0 = np.array(robot.read_once().q)
    K, D = np.array([600.0] * 4 + [250.0, 150.0, 50.0]), np.array([50.0] * 4 + [30.0, 25.0, 15.0])
    n = int(seconds * 1000)
    cost, rate, tau, last = np.zeros(n), np.zeros(n), np.zeros(7), np.zeros(7)
    real_time_priority()
    gc.disable()
    control = robot.start_torque_control()
    try:
        for k in range(n):
            state, _ = control.readOnce()
            c0 = time.perf_counter()
            q, dq = np.asarray(state.q), np.asarray(state.dq)
            np.multiply(K, q0 - q, out=tau)
            tau -= D * dq
            last[:] = state.tau_J_d if k else 0.0
            command = fr.Torques(limit_rate(tau, last).tolist())
            command.motion_finished = k == n - 1
            cost[k] = time.perf_counter() - c0
            control.writeOnce(command)
            rate[k] = state.control_command_success_rate
        reflexes = []
    except fr.ControlException as err:
        reflexes = [str(err)]
    finally:
        gc.enable()
    done = k + 1 if not reflexes else k
    return {"cost": cost[:done], "success_min": float(rate[100:done].min()), "success_mean": float(rate[100:done].mean()),
            "lost": lost_cycles(rate[:done], np.ones(done)), "reflexes": reflexes}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seconds", type=float, default=60.0)
    args = parser.parse_args(argv)
    from kdhd_drake.app.franka import run_franka
    from kdhd_drake.app.franka_sim import FrankaSim
    from kdhd_drake.scenario.files import load_scenario, with_changes

    scenario = with_changes(load_scenario(ROOT / "scenarios" / "franka_pose.yaml"), {"duration": args.seconds})
    rows = []
    with FrankaSim(scenario, os.environ.get("KDHD_FRANKA_SIM_VENV") or ROOT / ".venv-franka-sim"):
        import tempfile

        for loop, what in (("cpp", "the compiled law and limitRate on a C++ thread"), ("python", "the same cycle in Python")):
            with tempfile.TemporaryDirectory() as out:
                s = run_franka(scenario, out, progress=False, loop=loop)
                cost = np.loadtxt(Path(out) / "franka_cycles.csv", delimiter=",", skiprows=1)[:, 3] * 1e-6
            rate = s["control_command_success_rate"]
            rows.append((f"kdhd-drake franka --loop {loop} (franka_pose: {what})", cost, (rate["min"], rate["mean"]),
                         s["lost_cycles"], [x["names"] for x in s["reflexes"]]))
        h = hold_loop(args.seconds)
        rows.append(("a joint-space hold in NumPy (the bindings' and Python's floor)", h["cost"], (h["success_min"], h["success_mean"]),
                     h["lost"], h["reflexes"]))
    print(f"{args.seconds:g} s at 1 kHz against franka-sim 1.1.7 (FCI rules on), {os.cpu_count()} cores, "
          f"load {os.getloadavg()[0]:.2f} at the end\n")
    print("| loop | controller median [µs] | p99 [µs] | max [µs] | success rate: least, mean | cycles lost | reflexes |")
    print("|---|---|---|---|---|---|---|")
    for name, cost, (least, mean), lost, reflexes in rows:
        print(f"| {name} | {np.median(cost) * 1e6:.0f} | {np.percentile(cost, 99) * 1e6:.0f} | {cost.max() * 1e6:.0f} | "
              f"{least:.3f}, {mean:.4f} | {lost} | {reflexes or 'none'} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
