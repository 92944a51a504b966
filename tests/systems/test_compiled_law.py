"""The compiled law (kdhd_drake_native) against its specification, the Python law, sample by sample
for every robot, law, discretisation, derivative and history start; its Pinocchio model of a
serial arm against Pinocchio's own model of the URDF (a second reading of the same file); and
what a user meets when it is missing or asked for wrongly."""

import sys

import numpy as np
import pytest
from conftest import SCENARIOS
from helpers import require_module

from kdhd_drake.core.compiled import CompiledLaw
from kdhd_drake.core.errors import ConfigError, WorkspaceError
from kdhd_drake.scenario.cases import arm_at_5_ms
from kdhd_drake.scenario.files import load_scenario, with_changes
from kdhd_drake.scenario.resolve import resolve

pytest.importorskip("kdhd_drake_native", reason="the compiled laws are not built (make install builds them)")

ROBOTS = {  # scenario, changes: one of each robot and task space
    "3puu": ("case_a.yaml", {}),
    "3puu_gravity": ("case_a.yaml", {"gravity": True}),
    "stewart": ("stewart_case_a.yaml", {"gravity": True}),
    "scara_schoenflies": ("scara_step.yaml", {}),
    "scara_translation": ("scara_step.yaml", {"robot.coordinates": "translation", "controller.k_P": [1e3, 1e3, 1e3],
                                              "controller.mass_P": [8.0, 8.0, 2.5], "trajectory.start_W": [0.45, 0.25, 0.05]}),
    "panda_pose_dynamic": ("arm_nullspace.yaml", {}),
    "panda_pose_classic": ("arm_nullspace.yaml", {"robot.nullspace.kind": "classic"}),
    "panda_pose_none": ("arm_nullspace.yaml", {"robot.nullspace.kind": "none"}),
    "panda_quaternion": ("arm_pose_step.yaml", {"controller.orientation_error": "quaternion"}),
    # the closed chains (robot: !ClosedChain: Pinocchio's tree, the Newton and the projections in Eigen)
    "delta": ("delta_case_a.yaml", {}),
    "delta_gravity": ("delta_case_a.yaml", {"gravity": True}),
    "five_bar": ("five_bar_case_a.yaml", {}),
    "3puu_closed_chain": ("case_a.yaml", {"gravity": True, "robot": "puu3"}),  # (universal joints)
    "stewart_closed_chain": ("stewart_case_a.yaml", {"gravity": True, "robot": "stewart"}),  # (a pose; a free body)
}
# The agreement asked of each: round-off, except the Stewart platform's gravity, a central difference
# of the potential (step 1e-6) whose rounding is ~1e-16 V / 1e-6: 1e-9 N on forces of ~10 N.
TOLERANCE = {"stewart": 1e-8}
FILTERS = [("gl", 0.5), ("gl_long", 0.5), ("oustaloup", 0.5), ("cfe_tustin", 0.5), ("cfe_al_alaoui", 1.3), ("gl", 1.3)]


def _scenario(robot, **more):
    """ROBOTS' scenario of ``robot``, with ``more`` changes; "robot": the 3-PUU or the Stewart
    platform written as a !ClosedChain (helpers)."""
    from helpers import puu3_as_closed_chain, stewart_as_closed_chain

    from kdhd_drake.scenario.files import load_scenario_text

    name, changes = ROBOTS[robot]
    changes = {**changes, **more}
    chain = changes.pop("robot", None)
    if chain is not None:
        changes["robot"] = load_scenario_text({"puu3": puu3_as_closed_chain, "stewart": stewart_as_closed_chain}[chain]()).robot
    return resolve(with_changes(load_scenario(SCENARIOS / name), changes))


def _start(r, x0):
    robot, kin = r.robot, r.law.kinematics
    if hasattr(robot, "start_positions"):  # a closed chain
        return robot.start_positions(x0)[kin.q_a_index]
    if hasattr(robot, "start_joint_positions"):
        return robot.start_joint_positions(x0)
    if hasattr(kin, "reset"):  # the Stewart platform
        from kdhd_drake.core.stewart_kinematics import inverse_kinematics

        kin.reset(x0)
        return inverse_kinematics(x0, kin.geom)
    from kdhd_drake.core.puu3_kinematics import inverse_kinematics

    return inverse_kinematics(x0, kin.geom)


def _compare(r, samples=40, seed=0):
    """The largest difference of the two laws' outputs and states over ``samples`` samples, each
    relative to the largest magnitude of that output over the run (a random walk of q about the
    start and a reference that moves)."""
    law = r.law
    compiled = CompiledLaw(law)
    rng = np.random.default_rng(seed)
    x0 = r.reference.value(0.0).ravel()
    q0 = _start(r, x0)
    s_py = s_c = np.zeros(law.state_size)
    runs = {"python": [], "compiled": []}
    q = q0.copy()
    for k in range(samples):
        q = q + 2e-4 * rng.standard_normal(q.size)
        q_dot = 0.05 * rng.standard_normal(q.size)
        x_d = r.reference.value(k * r.gains.Ts).ravel()
        x_d_dot = 0.01 * rng.standard_normal(law.kinematics.num_e)
        s_py, out_py = law.step(s_py, k > 0, q, x_d, q_dot, x_d_dot)
        s_c, out_c = compiled.step(s_c, k > 0, q, x_d, q_dot, x_d_dot)
        for name, (s, out) in (("python", (s_py, out_py)), ("compiled", (s_c, out_c))):
            runs[name].append({"tau": out.tau, "x": out.x, "e": out.e, "e_dot": out.e_dot, "e_frac": out.e_frac, "state": s})
    worst = {}
    for key in runs["python"][0]:
        a = np.array([row[key] for row in runs["python"]])
        b = np.array([row[key] for row in runs["compiled"]])
        worst[key] = float(np.max(np.abs(a - b))) / max(float(np.max(np.abs(a))), 1e-300)
    return worst


@pytest.mark.parametrize("robot", list(ROBOTS))
@pytest.mark.parametrize("law", ["KD", "KDHD", "KDHDc"])
def test_compiled_law_is_the_python_law_for_every_robot_and_law(robot, law):
    r = _scenario(robot, **{"controller.law": law})
    worst = _compare(r)
    assert max(worst.values()) < TOLERANCE.get(robot, 1e-10), worst


@pytest.mark.parametrize("kind,alpha", FILTERS)
@pytest.mark.parametrize("robot", ["3puu", "panda_pose_dynamic"])
def test_compiled_law_is_the_python_law_for_every_discretisation(robot, kind, alpha):
    name, changes = ROBOTS[robot]
    r = resolve(with_changes(load_scenario(SCENARIOS / name), {
        **changes, "controller.law": "KDHDc", "controller.alpha": alpha, "controller.discretization.kind": kind,
        "controller.n": 50 if kind == "gl_long" else 10}))
    worst = _compare(r)
    assert max(worst.values()) < 1e-10, worst


@pytest.mark.parametrize("derivative", ["backward_difference", "measured_velocity"])
@pytest.mark.parametrize("history_start", ["first_sample", "zeros"])
@pytest.mark.parametrize("robot", ["3puu", "stewart", "scara_schoenflies", "delta"])
def test_compiled_law_is_the_python_law_for_both_derivatives_and_history_starts(robot, derivative, history_start):
    r = _scenario(robot, **{"controller.derivative": derivative, "controller.history_start": history_start})
    worst = _compare(r)
    assert max(worst.values()) < TOLERANCE.get(robot, 1e-10), worst


def test_compiled_arm_model_is_pinocchios_reading_of_the_urdf():
    """The Pinocchio model the compiled law builds from the Drake plant against the one Pinocchio's
    own URDF parser builds from the file: mass matrix, and the effort at zero error (gravity)."""
    pin = require_module("pinocchio")
    from kdhd_drake.robots.panda_model import urdf_path

    r = resolve(with_changes(arm_at_5_ms("arm_pose_step"),
                             {"gravity": True, "controller.law": "KD", "robot.nullspace.kind": "none"}))
    compiled = CompiledLaw(r.law)
    model = pin.buildModelFromUrdf(str(urdf_path()))
    data = model.createData()
    rng = np.random.default_rng(3)
    for _ in range(5):
        q = rng.uniform(-1.5, 1.5, 7)
        M_pin = pin.crba(model, data, q)
        M_pin = np.triu(M_pin) + np.triu(M_pin, 1).T
        M_c = np.array(compiled.native.mass_matrix(q)).reshape(7, 7)
        np.testing.assert_allclose(M_c, M_pin, rtol=0, atol=1e-12 * np.max(np.abs(M_pin)))
        # At zero error and at rest (a first sample at x_d = x(q)), the effort is tau_g(q) alone.
        x = compiled.step(None, False, q, r.law.kinematics.forward(q), np.zeros(7), np.zeros(6))[1].x
        tau = compiled.step(None, False, q, x, np.zeros(7), np.zeros(6))[1].tau
        np.testing.assert_allclose(tau, pin.computeGeneralizedGravity(model, data, q), rtol=0, atol=1e-9)


def test_compiled_law_reports_a_pose_it_cannot_reach_as_the_python_law_does():
    r = resolve(load_scenario(SCENARIOS / "case_a.yaml"))
    compiled = CompiledLaw(r.law)
    far = np.array([5.0, -5.0, 0.0])  # sliders no legs of 0.5 m can join
    with pytest.raises(WorkspaceError) as py_err:
        r.law.step(None, False, far, r.reference.value(0.0).ravel())
    with pytest.raises(WorkspaceError) as c_err:
        compiled.step(None, False, far, r.reference.value(0.0).ravel())
    assert str(c_err.value) == str(py_err.value)


def test_implementation_must_be_compiled_or_python():
    with pytest.raises(ConfigError, match=r"controller\.implementation.*one of \('compiled', 'python'\)"):
        resolve(with_changes(load_scenario(SCENARIOS / "case_a.yaml"), {"controller.implementation": "numba"}))


def test_missing_compiled_laws_say_how_to_get_them(monkeypatch):
    monkeypatch.setitem(sys.modules, "kdhd_drake_native", None)  # (an import of it fails)
    with pytest.raises(ConfigError, match=r"controller\.implementation.*make install.*C\+\+17.*implementation: python"):
        resolve(load_scenario(SCENARIOS / "case_a.yaml"))
    resolve(with_changes(load_scenario(SCENARIOS / "case_a.yaml"), {"controller.implementation": "python"}))


# Where a scenario's plant amplifies round-off of the effort (SAP's iterations end at its tolerance,
# so a last-bit change of the effort can change a step's iteration count): the Python law against
# itself under another OpenBLAS kernel (OPENBLAS_CORETYPE=Sandybridge) differs by as much, measured:
# case_b 7.2e-7, case_c 7.4e-6, contact_press 1.0e-7 (the compiled law: 7.2e-7, 5.7e-6, 1.0e-7).
PLANT_ROUND_OFF = {"case_b": 2e-6, "case_c": 2e-5, "contact_press": 1e-6}


def _aligned(x_py, x_c, task):
    """A full pose's quaternion is its orientation up to sign (at w = 0 either sign is right): the
    compiled quaternions turned to the Python ones' hemisphere."""
    if not task.full_pose:
        return x_c
    flip = np.sum(x_py[:, :4] * x_c[:, :4], axis=1) < 0
    out = x_c.copy()
    out[flip, :4] *= -1
    return out


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(p.stem for p in SCENARIOS.glob("*.yaml")))
def test_every_shipped_scenario_runs_the_same_on_both_laws(name):
    from kdhd_drake.scenario.run import simulate

    s = load_scenario(SCENARIOS / f"{name}.yaml")
    py = simulate(with_changes(s, {"controller.implementation": "python"}))
    c = simulate(with_changes(s, {"controller.implementation": "compiled"}))
    task = py.resolved.law.kinematics.task
    worst = {}
    rows = slice(None)
    if s.force is not None:
        # A force loop's first impact (the tool arriving at the loop's speed, bouncing) turns
        # round-off into different bounces: the runs are compared to round-off up to the first
        # contact, and by the force each ends at.
        rows = slice(0, int(np.flatnonzero(py.data["in_contact"] > 0)[0]))
        assert c.data["force"][-1, 0] == pytest.approx(py.data["force"][-1, 0], rel=1e-4)
    for key in py.data:
        a, b = np.asarray(py.data[key])[rows], np.asarray(c.data[key])[rows]
        if a.dtype.kind != "f" or not np.any(a):
            continue
        if key in ("x", "xd"):
            b = _aligned(a, b, task)
        worst[key] = float(np.max(np.abs(a - b)) / np.max(np.abs(a)))
    worst["plant_state"] = float(np.max(np.abs(py.plant_state[rows] - c.plant_state[rows])) / np.max(np.abs(py.plant_state)))
    assert max(worst.values()) < PLANT_ROUND_OFF.get(name, 1e-9), worst


@pytest.mark.parametrize("yaw, yaw_d", [(3.0, -3.0), (-3.0, 3.0), (3.1, -3.1 - 2 * np.pi)])
def test_the_compiled_schoenflies_yaw_error_wraps_across_minus_pi_as_the_python_law(yaw, yaw_d):
    """A SCARA at yaw +3 rad asked for -3 rad: the error is the short way round, 2 pi - 6 = 0.283 rad
    (and -0.283 the other way; a reference a turn away is the same), on both laws: the C++ fmod
    keeps the sign of its dividend, so the wrap needs its negative branch there."""
    r = resolve(load_scenario(SCENARIOS / "scara_step.yaml"))
    law = r.law
    x = r.reference.value(0.0).ravel().copy()
    x[3] = yaw
    q = r.robot.start_joint_positions(x)
    x_d = x.copy()
    x_d[3] = yaw_d
    expected = (yaw_d - yaw + np.pi) % (2 * np.pi) - np.pi
    assert abs(expected) < 0.3
    zero = np.zeros(law.kinematics.num_e)
    _, out_py = law.step(np.zeros(law.state_size), False, q, x_d, np.zeros(q.size), zero)
    _, out_c = CompiledLaw(law).step(np.zeros(law.state_size), False, q, x_d, np.zeros(q.size), zero)
    assert out_py.e[3] == pytest.approx(expected, abs=1e-9)
    np.testing.assert_allclose(out_c.e, out_py.e, rtol=0, atol=1e-12)
    np.testing.assert_allclose(out_c.tau, out_py.tau, rtol=1e-10, atol=1e-10 * np.max(np.abs(out_py.tau)))
