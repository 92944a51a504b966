"""Between two controller samples the simulator calls no Python: the plant steps in C++ alone."""

import sys

import pytest
from pydrake.systems.analysis import Simulator

from kdhd_drake.scenario import cases
from kdhd_drake.scenario.diagram import build_diagram


def _python_calls_while_advancing(simulator, t_from, t_to):
    simulator.AdvanceTo(t_from)
    calls = []

    def profile(frame, event, arg):
        if event == "call":
            calls.append(f"{frame.f_code.co_filename}:{frame.f_code.co_name}")

    sys.setprofile(profile)
    try:
        simulator.AdvanceTo(t_to)
    finally:
        sys.setprofile(None)
    return calls


@pytest.mark.parametrize("scenario", [cases.case_a("I", "KDHD", 0.5), cases.case_b("KDHDc")], ids=["case_a", "case_b"])
def test_plant_steps_between_samples_call_no_python(scenario):
    h = build_diagram(scenario)
    simulator = Simulator(h.diagram)
    ctx = simulator.get_mutable_context()
    h.resolved.robot.set_start(h.robot, h.robot.plant.GetMyMutableContextFromRoot(ctx), scenario.trajectory.start_W)
    simulator.Initialize()
    Ts, step = scenario.controller.Ts, scenario.plant_config.time_step
    # Samples 2 and 3 run at 2 Ts and 3 Ts; between them 4 plant steps and a wrench held in state
    # (case B's force is on).
    t_from, t_to = 2 * Ts + 0.1 * step, 3 * Ts - 0.1 * step
    quiet = _python_calls_while_advancing(simulator, t_from, t_to)
    assert quiet == [], quiet[:5]
    assert ctx.get_time() == pytest.approx(t_to)
    # Across the next sample the controller's update does run in Python (the count is not vacuous).
    busy = _python_calls_while_advancing(simulator, t_to, t_to + 0.2 * step)
    assert any("impedance_controller" in c for c in busy)
