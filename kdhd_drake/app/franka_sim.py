"""franka-sim (PyPI ``franka-sim``: a MuJoCo server of libfranka's protocol v10) as the test robot
of ``kdhd-drake franka``: its physics model made from the scenario's (our URDF and its reflected
inertia), the server started on localhost with the FCI's rules enforced, and stopped.

franka-sim pins numpy 1.26 and mujoco < 3.3, so it lives in its own environment (``make
franka-sim`` builds ``.venv-franka-sim`` from ``franka-sim-requirements.txt``); what runs there is
:mod:`~kdhd_drake.app.franka_sim_side`. ``kdhd-drake franka-sim SCENARIO`` serves until Ctrl-C."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from ..core.errors import ConfigError

SIDE = Path(__file__).with_name("franka_sim_side.py")
DEFAULT_VENV = ".venv-franka-sim"
COMMAND_PORT = 1337  # libfranka's (the FCI's): fixed, the client has no other


def sim_python(venv=None) -> Path:
    """franka-sim's environment's Python (``venv``, ``$KDHD_FRANKA_SIM_VENV`` or ./.venv-franka-sim), checked."""
    venv = Path(venv or os.environ.get("KDHD_FRANKA_SIM_VENV") or DEFAULT_VENV)
    python = venv / "bin" / "python"
    if not python.exists():
        raise ConfigError("--venv", str(venv), "franka-sim's environment (make franka-sim builds .venv-franka-sim)")
    return python


def write_franka_sim_model(scenario, out_xml, venv=None) -> Path:
    """The MJCF franka-sim runs for ``scenario``'s arm (its model file, the reflected inertia of
    each joint as MuJoCo's armature), written by MuJoCo's URDF importer in franka-sim's environment."""
    from ..core.hardware import per_joint
    from ..robots.model_files import model_file

    robot = scenario.robot
    if type(robot).__name__ != "Serial":
        raise ConfigError("robot", type(robot).__name__, "!Serial (a Franka's URDF)")
    urdf = model_file(robot.model, "robot.model")
    armature = per_joint(robot.reflected_inertia, 7, "robot.reflected_inertia", "kg m^2") if robot.reflected_inertia else np.zeros(0)
    done = subprocess.run([str(sim_python(venv)), str(SIDE), "model", str(urdf), str(out_xml), "--armature",
                           ",".join(f"{v:.17g}" for v in armature)], capture_output=True, text=True)
    if done.returncode != 0:
        raise ConfigError("robot.model", str(urdf), f"a URDF MuJoCo imports for franka-sim: {done.stderr.strip()}")
    return Path(out_xml)


class FrankaSim:
    """franka-sim serving ``scenario``'s arm on ``host`` (127.0.0.1) until :meth:`stop`; its log in ``log``."""

    def __init__(self, scenario, venv=None, host: str = "127.0.0.1", log=None, start_timeout_s: float = 120.0):
        self.dir = tempfile.TemporaryDirectory(prefix="kdhd-franka-sim-")
        mjcf = write_franka_sim_model(scenario, Path(self.dir.name) / "arm.xml", venv)
        if _port_open(host):
            raise ConfigError("franka-sim", f"{host}:{COMMAND_PORT}", "a free port: another robot server is listening there")
        self.log = Path(log) if log else Path(self.dir.name) / "franka-sim.log"
        self._out = open(self.log, "w")
        # (at normal priority: under SCHED_FIFO its threads, which share one GIL, lost more cycles, measured)
        self.proc = subprocess.Popen([str(sim_python(venv)), str(SIDE), "serve", str(mjcf), "--host", host],
                                     stdout=self._out, stderr=subprocess.STDOUT)
        self.host = host
        deadline = time.monotonic() + start_timeout_s
        while not _port_open(host):
            if self.proc.poll() is not None or time.monotonic() > deadline:
                self.stop()
                raise RuntimeError(f"franka-sim did not start: {self.log.read_text()[-2000:]}")
            time.sleep(0.1)

    def stop(self):
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self._out.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.stop()
        return False


def _port_open(host: str) -> bool:
    with socket.socket() as s:
        s.settimeout(0.2)
        return s.connect_ex((host, COMMAND_PORT)) == 0


def serve_scenario(scenario, venv=None) -> int:
    """``kdhd-drake franka-sim``: serve until Ctrl-C."""
    with FrankaSim(scenario, venv) as sim:
        print(f"franka-sim: serving {scenario.robot.model} at {sim.host} (FCI rules on; log {sim.log}); Ctrl-C to stop",
              flush=True)
        try:
            while sim.proc.poll() is None:
                time.sleep(0.5)
        except KeyboardInterrupt:
            print("franka-sim: stopping", file=sys.stderr)
    return 0
