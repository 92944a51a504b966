"""The controller's one port read a sample (the plant's state on one port, q and q_dot picked from
it; the reference sampled beforehand) gives the run it gives with its q, q_dot, x_d and twist on
ports of their own, as a user's diagram wires them: the same numbers, bit for bit, with every
hardware effect and both derivatives, both implementations. The second run is the other method:
Drake's JointSensors (a MatrixGain and a Demultiplexer) and TrajectorySource compute what the one
read picks and looks up."""

from unittest import mock

import numpy as np
import pytest

from kdhd_drake.scenario import diagram
from kdhd_drake.scenario.cases import shipped_scenario
from kdhd_drake.scenario.files import with_changes
from kdhd_drake.scenario.resolve import resolve
from kdhd_drake.scenario.run import simulate
from kdhd_drake.systems.impedance_controller import ImpedanceController

HARDWARE = {"sensors.resolution": [1e-6], "sensors.noise_sigma": [0.5e-6], "sensors.seed": 3,
            "sensors.filter_time_constant_s": 0.01, "actuators.slew_rate_limit": [3000.0],
            "controller.computation_delay": 0.002, "controller.actuation_delay_samples": 1}

RUNS = [
    ("case_a", {"duration": 1.0}),
    ("case_a", dict(HARDWARE, duration=1.0)),
    ("case_b", {"duration": 0.6, "controller.derivative": "measured_velocity"}),
    ("arm_nullspace", {"duration": 0.5}),  # (the null space reads q_dot)
    ("arm_reorient", {"duration": 0.5, "controller.derivative": "measured_velocity"}),
    ("stewart_case_a", {"duration": 0.5}),
    ("scara_approach", {"duration": 0.5}),
]


def _ports_of_the_controller(r):
    from kdhd_drake.scenario.diagram import build_diagram

    ctrl = build_diagram(r).controller
    return sorted(ctrl.get_input_port(i).get_name() for i in range(ctrl.num_input_ports()))


@pytest.mark.parametrize("implementation", ["compiled", "python"])
@pytest.mark.parametrize("name, changes", RUNS, ids=[f"{n}-{i}" for i, (n, _) in enumerate(RUNS)])
def test_one_port_read_gives_the_run_of_the_ports(name, changes, implementation):
    s = with_changes(shipped_scenario(name), dict(changes, **{"controller.implementation": implementation}))
    one = simulate(resolve(s))
    with mock.patch.object(diagram, "ONE_PORT_READ", False):
        ports = simulate(resolve(s))
    assert set(one.data) == set(ports.data)
    for key in one.data:
        np.testing.assert_array_equal(one[key], ports[key], err_msg=key)
    np.testing.assert_array_equal(one.plant_state, ports.plant_state)
    assert np.any(np.abs(one["e"]) > 0)  # (the run moved)


def test_the_scenario_diagram_reads_one_port_and_a_users_reads_its_own():
    r = resolve(with_changes(shipped_scenario("arm_reorient"), {"duration": 0.1, "controller.derivative": "measured_velocity"}))
    assert _ports_of_the_controller(r) == ["plant_state"]
    with mock.patch.object(diagram, "ONE_PORT_READ", False):
        assert _ports_of_the_controller(r) == ["q_dot_measured", "q_measured", "x_desired", "x_desired_dot"]
    forced = resolve(with_changes(shipped_scenario("force_press"), {"duration": 0.1}))
    assert _ports_of_the_controller(forced) == ["plant_state", "x_desired"]  # (the force loop moves x_d as it runs)


def test_bad_selections_and_samples_are_refused_with_their_shapes():
    r = resolve(with_changes(shipped_scenario("case_a"), {"duration": 0.1}))
    with pytest.raises(ValueError, match="3 position and 3 velocity indices"):
        ImpedanceController(r.law, plant_state_selection=([0, 1], [3, 4, 5], 6))
    with pytest.raises(ValueError, match=r"rows of x_d \(3 each\)"):
        ImpedanceController(r.law, reference_samples=(np.zeros((5, 4)), None))
