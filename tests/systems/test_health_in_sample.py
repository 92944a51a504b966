"""The health check in the controller's sample (core.health; inside the compiled call, the Python
law's specification after its step): the same faults as the plant's observer made before, at the
same time and in the same words; the compiled check against the Python one at chosen states; its
values against independent ones (Pinocchio's Jacobian, the platform's legs by hand)."""

from unittest import mock

import numpy as np
import pytest
from conftest import SCENARIOS
from helpers import require_module

from kdhd_drake.core import health
from kdhd_drake.core.compiled import CompiledLaw, native_available
from kdhd_drake.core.errors import SimulationHealthError
from kdhd_drake.robots.panda_model import urdf_path
from kdhd_drake.robots.serial import SerialRobot
from kdhd_drake.robots.stewart import StewartRobot
from kdhd_drake.scenario import diagram
from kdhd_drake.scenario.cases import arm_at_5_ms
from kdhd_drake.scenario.files import load_scenario, with_changes
from kdhd_drake.scenario.resolve import resolve
from kdhd_drake.scenario.run import simulate

needs_native = pytest.mark.skipif(not native_available(), reason="the compiled laws are not built")

# Runs that end in a fault: joint 7 of the Panda turned into its limit (44 N m about the tool's axis
# against 20 N m/rad); the Stewart platform lifted 0.15 m by 150 N against 1e3 N/m, past its stroke.
FAULTY = {
    "panda_joint_limit": ("arm_pose_step.yaml", {"controller.law": "KD", "wrench.force_W": [0.0, 0.0, 0.0],
                                                 "wrench.torque_W": [0.0, 0.0, 44.0], "health.max_orientation_error_rad": 3.1,
                                                 "duration": 3.0}, "joint 7 is at its limit"),
    "stewart_stroke": ("stewart_case_a.yaml", {"trajectory.kind": "constant", "controller.law": "KD",
                                               "wrench.force_W": [0.0, 0.0, 150.0], "wrench.t_start": 0.1, "duration": 3.0},
                       "outside its stroke"),
}


def _fault_of(scenario) -> str:
    with pytest.raises(SimulationHealthError) as info:
        simulate(resolve(scenario))
    return str(info.value)


@pytest.mark.parametrize("implementation", ["compiled", "python"])
@pytest.mark.parametrize("case", sorted(FAULTY))
def test_the_sample_finds_the_fault_the_plants_observer_found_at_the_same_time_in_the_same_words(case, implementation):
    """The other method: the same run with the plant's observer making every check (as before, and
    as the bus's robot program still does), on the plant's own state at the same instants."""
    name, changes, words = FAULTY[case]
    loaded = arm_at_5_ms(name[:-5]) if name.startswith("arm_") else load_scenario(SCENARIOS / name)  # (the fault's numbers at 5 ms)
    s = with_changes(loaded, dict(changes, **{"controller.implementation": implementation}))
    in_sample = _fault_of(s)
    plain = diagram.add_plant_side

    def observer_checks_all(*args, **kwargs):
        return plain(*args, **dict(kwargs, controller_checks=False))

    with mock.patch.object(diagram, "add_plant_side", observer_checks_all), \
         mock.patch.object(SerialRobot, "controller_health", lambda *a: None), \
         mock.patch.object(StewartRobot, "controller_health", lambda *a: None):
        by_observer = _fault_of(s)
    assert words in in_sample
    at = in_sample.split(" s ")[0].split("at t = ")[1]
    assert at == by_observer.split(" s ")[0].split("at t = ")[1]  # (the same instant)
    # The same words; the Stewart platform's from the controller's pose, the observer's from the
    # plant's (equal to the closure error, about 1e-7 m: the length printed to 0.1 mm agrees).
    assert in_sample.split(" s ", 1)[1] in by_observer


def _arm():
    r = resolve(load_scenario(SCENARIOS / "arm_pose_step.yaml"))
    return r, r.robot.controller_health(r.scenario.health, r.Ts)


def _compiled_verdict(r, check, q):
    """The compiled call's (code, index, value) at q with the check due (its first sample)."""
    law = CompiledLaw(r.law)
    law.native.set_health(1, np.ascontiguousarray(check.limits))
    n = law.state_size
    x_d = np.ascontiguousarray(r.reference.value(0.0).ravel())
    q_dot = np.zeros(len(q)) if r.law.kinematics.needs_joint_velocity else None
    angle = law.step_into(np.zeros(n), False, np.ascontiguousarray(q, dtype=float), x_d, q_dot, None, np.zeros(n),
                          np.zeros(law.diagnostics_size), np.zeros(len(q)))
    return law.native.fault if angle < 0 else (health.HEALTHY, -1, 0.0)


@needs_native
def test_the_compiled_arm_check_is_the_python_one_and_its_singular_value_pinocchios():
    pin = require_module("pinocchio")
    r, check = _arm()
    r = resolve(with_changes(r.scenario, {"health.min_singular_value": 0.05}))
    check = r.robot.controller_health(r.scenario.health, r.Ts)
    lo, hi = r.robot.position_limits
    stretched = np.array([0.0, 0.0, 0.0, -0.0699, 0.0, 1.0, 0.0])  # (the elbow at its limit: s_min 0.028)
    at_limit = np.array(r.robot.serial.q_guess, dtype=float)
    at_limit[6] = hi[6] - 0.5 * r.scenario.health.joint_limit_margin_rad
    cases = {"ready": (np.array(r.robot.serial.q_guess, dtype=float), health.HEALTHY, -1),
             "stretched": (stretched, health.SINGULAR, -1), "limit": (at_limit, health.JOINT_LIMIT, 6)}
    model = pin.buildModelFromUrdf(str(urdf_path()))
    data = model.createData()
    for name, (q, code, index) in cases.items():
        python = check.check(q, r.law.kinematics.forward(q))
        got = _compiled_verdict(r, check, q)
        assert got[:2] == (code, index), name
        assert (python is None) == (code == health.HEALTHY), name
        if python is not None:
            assert (python.code, python.index) == got[:2], name
            assert got[2] == pytest.approx(python.value, rel=1e-12), name
    J = pin.computeFrameJacobian(model, data, stretched, model.getFrameId("panda_tool"), pin.LOCAL_WORLD_ALIGNED)
    s_min = np.linalg.svd(J, compute_uv=False)[-1]  # (the rows' order does not change the singular values)
    assert _compiled_verdict(r, check, stretched)[2] == pytest.approx(s_min, rel=1e-9)
    assert "joint 7 is at its limit" in check.words(health.Fault(*_compiled_verdict(r, check, at_limit)))


@needs_native
def test_the_compiled_platform_check_is_the_python_one_and_the_legs_lengths_by_hand():
    # (a cone of 30 deg: the legs lean 25 deg at home, and 0.12 m sideways some past 30 deg)
    r = resolve(with_changes(load_scenario(SCENARIOS / "stewart_case_a.yaml"), {"trajectory.kind": "constant",
                                                                               "robot.cone_limit_deg": 30.0}))
    check = r.robot.controller_health(r.scenario.health, r.Ts)
    g = r.robot.geometry
    kin = r.law.kinematics
    home = g.home.copy()

    def q_at(pose):  # leg lengths by hand: |p + R b_i - A_i|
        w, x, y, z = pose[:4]
        R = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                      [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                      [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])
        return np.linalg.norm(pose[4:] + g.b @ R.T - g.A, axis=1)

    lifted, leaning = home.copy(), home.copy()
    lifted[6] += 0.16
    leaning[4] += 0.12
    for name, pose in {"home": home, "lifted": lifted, "leaning": leaning}.items():
        q = q_at(pose)
        kin.reset(pose)
        x = kin.forward(q)
        python = check.check(q, x)
        kin.reset(pose)
        got = _compiled_verdict(r, check, q)
        if name == "home":
            assert python is None and got[0] == health.HEALTHY
            continue
        assert (python.code, python.index) == got[:2], name
        assert got[2] == pytest.approx(python.value, rel=1e-9), name
        if got[0] == health.LEG_STROKE:
            assert got[2] == pytest.approx(q[got[1]], rel=1e-9)  # (the leg's length, by hand)
    kin.reset(lifted)
    assert _compiled_verdict(r, check, q_at(lifted))[0] == health.LEG_STROKE
    kin.reset(leaning)
    assert _compiled_verdict(r, check, q_at(leaning))[0] == health.LEG_CONE


@needs_native
def test_the_fault_codes_are_the_compiled_calls():
    import kdhd_drake_native

    assert [(f.name, f.value) for f in kdhd_drake_native.Fault] == [(name, i) for i, name in enumerate(health.FAULT_CODES)]
    assert (health.JOINT_LIMIT, health.SINGULAR, health.NEAR_SINGULAR) == (1, 2, 5)


@pytest.mark.parametrize("implementation", ["compiled", "python"])
def test_a_joint_position_that_is_not_finite_is_a_workspace_error_not_an_abort(implementation):
    """(Drake's SetPositions aborts the process on a NaN: the law says it first.)"""
    from kdhd_drake.core.compiled import law_of
    from kdhd_drake.core.errors import WorkspaceError

    if implementation == "compiled" and not native_available():
        pytest.skip("the compiled laws are not built")
    r, _ = _arm()
    law = law_of(r.law, implementation)
    q = np.array(r.robot.serial.q_guess, dtype=float)
    q[2] = np.nan
    with pytest.raises(WorkspaceError, match="not finite"):
        law.step(np.zeros(r.law.state_size), False, q, r.reference.value(0.0).ravel(), np.zeros(7))
