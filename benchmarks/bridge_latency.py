"""Latency of the LCM bridge in real time: `kdhd-drake robot` and `kdhd-drake controller` as two
programs on this machine (UDP multicast, ttl = 0), runs of the 3-PUU (case A, iiwa messages) and
of the Panda (arm_reorient, its own lcmt_panda_* messages) at Ts = 5 ms and 1 ms, each with the
compiled law (the controller's compiled path) and with the Python law beside it.

    .venv/bin/python benchmarks/bridge_latency.py [--out DIR] [--duration S] [--goal]

``--goal``: the issue's goal run alone, the Panda at 1 kHz for 60 s (both implementations).

Prints a Markdown table (median, 99th percentile, max of status sent -> its command at the robot;
missed deadlines: statuses answered later than one period, or not at all). No absolute number is
asserted anywhere: the machines are shared.
"""

import argparse
import json
import random
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
EXE = [sys.executable, "-m", "kdhd_drake.app.cli"]
RUNS = [("3-PUU, case A", "case_a.yaml"), ("Panda, arm_reorient", "arm_reorient.yaml")]


def run(label, scenario, Ts, out, implementation="compiled", duration=5.0):
    s = out / f"{Path(scenario).stem}_{Ts * 1e3:g}ms_{implementation}.yaml"
    text = (ROOT / "scenarios" / scenario).read_text()
    if "  Ts: 0.005" not in text:  # (the default period: say it under controller)
        text = text.replace("\ncontroller:\n", "\ncontroller:\n  Ts: 0.005\n", 1)
    text = text.replace("\ncontroller:\n", f"\ncontroller:\n  implementation: {implementation}\n", 1)
    s.write_text(text.replace("  Ts: 0.005", f"  Ts: {Ts}") + f"\nduration: {duration}\n")
    url = f"udpm://239.241.129.92:{random.randint(21000, 29000)}?ttl=0"
    d = out / s.stem
    robot = subprocess.Popen(EXE + ["robot", str(s), "--lcm", url, "--out", str(d / "robot")], stdout=subprocess.DEVNULL)
    try:
        time.sleep(0.3)
        subprocess.run(EXE + ["controller", str(s), "--lcm", url, "--out", str(d / "ctrl")], check=True,
                       stdout=subprocess.DEVNULL, timeout=300)
        robot.wait(timeout=120)
    finally:
        if robot.poll() is None:
            robot.kill()
    log = json.loads((d / "robot" / "robot_log.json").read_text())
    lat = log["latency_s"]
    return (f"| {label} ({log['messages']}) | {implementation} | {Ts * 1e3:g} ms | {lat['median'] * 1e3:.3f} ms | "
            f"{lat['p99'] * 1e3:.3f} ms | {lat['max'] * 1e3:.2f} ms | {log['missed_deadlines']} of {log['samples']} | "
            f"{log['real_time_factor']:.2f} |")


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default=None, help="folder for the runs' outputs (default: a temporary one)")
    p.add_argument("--duration", type=float, default=5.0, help="seconds of each run (default 5)")
    p.add_argument("--goal", action="store_true", help="the goal's run alone: the Panda at 1 kHz, 60 s, both implementations")
    args = p.parse_args()
    out = Path(args.out or tempfile.mkdtemp(prefix="bridge_latency_"))
    out.mkdir(parents=True, exist_ok=True)
    print("| run | law | Ts | median | 99th percentile | max | missed deadlines | real-time factor |")
    print("|---|---|---|---|---|---|---|---|")
    runs = [(RUNS[1], 0.001)] if args.goal else [(r, Ts) for r in RUNS for Ts in (0.005, 0.001)]
    for (label, scenario), Ts in runs:
        for implementation in ("compiled", "python"):
            print(run(label, scenario, Ts, out, implementation, 60.0 if args.goal else args.duration), flush=True)


if __name__ == "__main__":
    main()
