"""Measurements shared by several test modules (on sys.path through conftest.py)."""

import hashlib

import numpy as np

from kdhd_drake.robots.puu3 import set_platform_position
from kdhd_drake.scenario import cases
from kdhd_drake.scenario.diagram import build_diagram
from kdhd_drake.scenario.run import make_simulator


def signals_digest(sig) -> str:
    """A hash of every logged signal of a run, bit for bit."""
    return hashlib.sha256(np.ascontiguousarray(sig.columns()[1]).tobytes()).hexdigest()


def first_motion_time(changes: dict):
    """When the first effort acts on the plant [s]: case A (KD) with ``changes``, started 1 cm below
    its reference (a step error at t = 0), advanced one plant step (for a continuous plant, a 0.1 ms
    probe) at a time until the robot moves beyond round-off. None if not within 200 steps."""
    s = cases.with_changes(cases.case_a("I", "KD", 0.5), dict(changes, duration=0.05))
    h = build_diagram(s)
    sim = make_simulator(h)  # the scenario's SimulatorConfig (CENIC for the continuous plant)
    plant_ctx = h.robot.plant.GetMyMutableContextFromRoot(sim.get_mutable_context())
    set_platform_position(h.robot, plant_ctx, np.array(s.trajectory.start_W) + [0.0, 0.0, -0.01])
    sim.Initialize()
    dt = s.plant_config.time_step or 1e-4
    for step in range(1, 200):
        sim.AdvanceTo(step * dt)
        if np.max(np.abs(h.robot.plant.GetVelocities(plant_ctx))) > 1e-6:
            return (step - 1) * dt  # the effort acted during the step (or probe interval) that ended here
    return None
