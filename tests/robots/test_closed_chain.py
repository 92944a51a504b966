"""robot: !ClosedChain (a tree model and its loop closures, numeric kinematics on the constraint
manifold) against independent values: the Delta's forward kinematics against the three-sphere
intersection and its inverse against each arm's closed form, the five-bar's against two circles;
the Delta's task-space inertia against the kinetic energy of a motion made by the inverse
kinematics alone, its gravity efforts against the potential energy's finite differences (virtual
work, by another route than the manifold's velocities), and the closures held in runs."""

import json
import math
import subprocess
import sys

import numpy as np
import pytest
from conftest import ROOT
from helpers import puu3_as_closed_chain, stewart_as_closed_chain

from kdhd_drake.robots.closed_chain import ClosedChainRobot
from kdhd_drake.scenario.files import load_scenario, with_changes

# The Delta of models/delta.sdf (its comment): base radius, platform radius, upper arm, forearm
R, r, LA, LB = 0.20, 0.05, 0.30, 0.70
# The five-bar of models/five_bar.sdf: base joints at (-d/2, 0) and (d/2, 0), proximal l1, distal l2
D5, L1, L2 = 0.20, 0.20, 0.30
PHI = np.radians([0.0, 120.0, 240.0])
U = np.stack([np.cos(PHI), np.sin(PHI), np.zeros(3)], axis=1)
T = np.stack([-np.sin(PHI), np.cos(PHI), np.zeros(3)], axis=1)
E_Z = np.array([0.0, 0.0, 1.0])


@pytest.fixture(scope="module")
def delta():
    return ClosedChainRobot(load_scenario(ROOT / "scenarios" / "delta_case_a.yaml").robot)


@pytest.fixture(scope="module")
def five_bar():
    return ClosedChainRobot(load_scenario(ROOT / "scenarios" / "five_bar_case_a.yaml").robot)


def delta_forward(theta):
    """The platform's centre: the lower intersection of the three spheres of radius LB about the
    elbows moved inward by r (trilateration)."""
    c = np.array([R * U[i] + LA * (math.cos(theta[i]) * U[i] - math.sin(theta[i]) * E_Z) - r * U[i] for i in range(3)])
    ex = (c[1] - c[0]) / np.linalg.norm(c[1] - c[0])
    i_ = ex @ (c[2] - c[0])
    ey = c[2] - c[0] - i_ * ex
    ey /= np.linalg.norm(ey)
    ez = np.cross(ex, ey)
    d, j = np.linalg.norm(c[1] - c[0]), ey @ (c[2] - c[0])
    x = d / 2  # (equal radii)
    y = (i_ ** 2 + j ** 2) / (2 * j) - i_ * x / j
    z = math.sqrt(LB ** 2 - x ** 2 - y ** 2)
    p1, p2 = c[0] + x * ex + y * ey + z * ez, c[0] + x * ex + y * ey - z * ez
    return p1 if p1[2] < p2[2] else p2


def delta_inverse(p):
    """Each shoulder's angle (0 horizontal, positive down) from the platform's centre: in arm i's
    plane, a cos(theta) - c sin(theta) = K, the elbow out."""
    out = []
    for i in range(3):
        d = p + r * U[i] - R * U[i]
        a, b, c = d @ U[i], d @ T[i], d @ E_Z
        K = (a * a + b * b + c * c + LA * LA - LB * LB) / (2 * LA)
        phi = math.atan2(c, a)
        out.append(-phi - math.acos(K / math.hypot(a, c)))  # (the other root folds the arm in)
    return np.array(out)


def five_bar_forward(theta):
    """The tip: the upper intersection of the circles of radius l2 about the two elbows."""
    e1 = np.array([-D5 / 2 + L1 * math.cos(theta[0]), L1 * math.sin(theta[0])])
    e2 = np.array([D5 / 2 + L1 * math.cos(theta[1]), L1 * math.sin(theta[1])])
    mid, half = (e1 + e2) / 2, np.linalg.norm(e2 - e1) / 2
    n = np.array([-(e2 - e1)[1], (e2 - e1)[0]]) / (2 * half)
    p = mid + math.sqrt(L2 ** 2 - half ** 2) * n
    return p if p[1] > mid[1] else mid - math.sqrt(L2 ** 2 - half ** 2) * n


def five_bar_inverse(p):
    """Each base joint's angle from the tip, the elbows out (joint 1 left, joint 2 right)."""
    out = []
    for k, (ax, sign) in enumerate(((-D5 / 2, 1.0), (D5 / 2, -1.0))):
        d = p - np.array([ax, 0.0])
        rho = np.linalg.norm(d)
        beta = math.acos((L1 ** 2 + rho ** 2 - L2 ** 2) / (2 * L1 * rho))
        out.append(math.atan2(d[1], d[0]) + sign * beta)
    return np.array(out)


DELTA_POSES = [np.array(p) for p in ([0.0, 0.0, -0.65], [0.1, 0.1, -0.55], [-0.15, 0.05, -0.7], [0.05, -0.2, -0.6],
                                     [0.0, 0.0, -0.8], [0.2, 0.0, -0.62])]
FIVE_BAR_POSES = [np.array(p) for p in ([0.0, 0.36], [0.05, 0.41], [-0.1, 0.3], [0.12, 0.35], [0.0, 0.45])]


def test_the_deltas_inverse_and_forward_kinematics_are_its_closed_forms(delta):
    kin = delta.kinematics
    for p in DELTA_POSES:
        q = delta.start_positions(p)
        theta = q[kin.q_a_index]
        np.testing.assert_allclose(theta, delta_inverse(p), rtol=0, atol=1e-9)
        # the forward kinematics from a configuration away (Newton from the last solution)
        np.testing.assert_allclose(kin.forward(theta), p, rtol=0, atol=1e-9)
        np.testing.assert_allclose(kin.forward(theta + [0.01, -0.02, 0.015]), delta_forward(theta + [0.01, -0.02, 0.015]), atol=1e-9)


FIVE_BAR_ZERO = np.radians([120.0, 60.0])  # (the base joints' angles from x_W at their zero, the model's assembled pose)


def test_the_five_bars_inverse_and_forward_kinematics_are_two_circles(five_bar):
    kin = five_bar.kinematics
    for p in FIVE_BAR_POSES:
        theta = five_bar.start_positions(p)[kin.q_a_index]
        np.testing.assert_allclose(theta + FIVE_BAR_ZERO, five_bar_inverse(p), rtol=0, atol=1e-9)
        np.testing.assert_allclose(kin.forward(theta), p, rtol=0, atol=1e-9)
        step = np.array([0.02, -0.01])
        np.testing.assert_allclose(kin.forward(theta + step), five_bar_forward(theta + step + FIVE_BAR_ZERO), atol=1e-9)


def test_the_jacobian_is_the_forward_kinematics_derivative(delta, five_bar):
    """J_p^-1 = dx/dq_a (central differences of the closed-form forward kinematics)."""
    h = 1e-6
    for robot, forward, p in ((delta, delta_forward, DELTA_POSES[1]),
                              (five_bar, lambda th: five_bar_forward(th + FIVE_BAR_ZERO), FIVE_BAR_POSES[1])):
        kin = robot.kinematics
        theta = robot.start_positions(p)[kin.q_a_index]
        fd = np.column_stack([(forward(theta + h * e) - forward(theta - h * e)) / (2 * h) for e in np.eye(len(theta))])
        np.testing.assert_allclose(np.linalg.inv(kin.jacobian(theta, p)), fd, rtol=0, atol=1e-7)


def _manifold_velocity(robot, p, t, h=1e-6):
    """The tree's velocities moving the end effector at ``t`` through ``p``: central differences
    of the inverse kinematics' positions, mapped to velocities (the free body's quaternion too)."""
    kin = robot.kinematics
    q0, qp, qm = (robot.start_positions(p + s * h * t) for s in (0.0, 1.0, -1.0))
    kin.plant.SetPositions(kin.ctx, q0)
    return q0, kin.plant.MapQDotToVelocity(kin.ctx, (qp - qm) / (2 * h))


def test_the_deltas_task_inertia_is_its_kinetic_energy(delta):
    """1/2 t' Lambda t = 1/2 v' M(q) v for every t, v the tree's velocities of the motion the
    inverse kinematics make (not the manifold's S): Lambda at three poses, 3 x 3, to 1e-6."""
    kin = delta.kinematics
    for p in DELTA_POSES[:3]:
        q0 = delta.start_positions(p)
        Lam = kin.task_inertia(q0[kin.q_a_index])
        E = np.zeros((3, 3))
        for i, ti in enumerate(np.eye(3)):
            for j, tj in enumerate(np.eye(3)):
                _, v = _manifold_velocity(delta, p, ti + tj)
                kin.plant.SetPositions(kin.ctx, q0)
                E[i, j] = v @ kin.plant.CalcMassMatrix(kin.ctx) @ v  # (t_i + t_j)' Lambda (t_i + t_j)
        diag = np.diag(E) / 4  # (t_i + t_i = 2 t_i)
        Lam_fd = (E - diag[:, None] - diag[None, :]) / 2
        np.fill_diagonal(Lam_fd, diag)
        np.testing.assert_allclose(Lam, Lam_fd, rtol=0, atol=1e-6)
        assert np.all(np.linalg.eigvalsh(Lam) > 0.5)  # (the platform's 0.8 kg and more)


def test_the_deltas_gravity_efforts_are_its_potential_energys_gradient():
    """tau_g = dU/dtheta, the efforts that hold it still: U = g (m_platform z_platform + sum of
    m_arm z_arm), the platform's height from the closed-form forward kinematics and each arm's
    centre of mass from its angle (the masses of models/delta.sdf: an arm of 0.5 kg and half its
    two rods', 0.1 kg, at the elbow; the platform 0.5 kg and half of every rod), central differences."""
    robot = ClosedChainRobot(load_scenario(ROOT / "scenarios" / "delta_case_a.yaml").robot, gravity=True)
    kin = robot.kinematics

    # U = sum over bodies of m g z_com: the platform's centre from the closed form, the arms' from theta
    m_up, com_x = 0.6, (0.5 * LA / 2 + 0.1 * LA) / 0.6
    m_p = 0.8

    def potential(theta):
        return 9.81 * (m_p * delta_forward(theta)[2] + sum(m_up * (-com_x * math.sin(th)) for th in theta))

    h = 1e-6
    for p in DELTA_POSES[:4]:
        theta = robot.start_positions(p)[kin.q_a_index]
        grad = np.array([(potential(theta + h * e) - potential(theta - h * e)) / (2 * h) for e in np.eye(3)])
        np.testing.assert_allclose(kin.gravity_effort(theta, p), grad, rtol=0, atol=1e-6)
        assert np.max(np.abs(grad)) > 1.0  # (N m: gravity matters here)


def _run(scenario, tmp_path, **changes):
    path = tmp_path / "s.yaml"
    from kdhd_drake.scenario.files import dump_scenario

    path.write_text(dump_scenario(with_changes(load_scenario(ROOT / "scenarios" / scenario), changes)))
    out = tmp_path / "out"
    done = subprocess.run([sys.executable, "-m", "kdhd_drake.app.cli", "run", str(path), "--out", str(out)], capture_output=True,
                          text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    return json.loads((out / "metrics.json").read_text())


@pytest.mark.parametrize("scenario", ["delta_case_a.yaml", "five_bar_case_a.yaml"])
def test_case_a_runs_with_the_loops_closed_and_settles_where_the_reference_is(scenario, tmp_path):
    m = _run(scenario, tmp_path)
    assert m["max_closure_error_m"] < 1e-6
    if scenario.startswith("delta"):
        assert m["max_platform_rotation_rad"] < 1e-5  # (the parallelograms keep it)
    np.testing.assert_allclose(m["final_displacement_mm"], m["static_displacement_expected_mm"], rtol=0, atol=1e-6)


@pytest.mark.parametrize("gravity", [False, True])
def test_statics_on_the_delta_a_force_displaces_it_by_k_inverse_f(tmp_path, gravity):
    """A constant force on the platform: KDHDc's steady state is K^-1 F (case B's rule), from the
    robot's own plant with its closures; with gravity on too, the controller compensating it
    through the closed chain (tau_g = -S^T g, checked above against the potential energy)."""
    m = _run("delta_case_a.yaml", tmp_path, **{"controller.law": "KDHDc", "trajectory.kind": "constant", "duration": 3.0,
                                               "wrench.force_W": [10.0, -5.0, 20.0], "controller.k_P": [2e3, 2e3, 1e3],
                                               "gravity": gravity})
    np.testing.assert_allclose(m["final_displacement_mm"], [5.0, -2.5, 20.0], rtol=1e-3)


def test_the_3puu_as_a_closed_chain_has_the_hand_written_robots_kinematics():
    """FK, J_p, tau_g (gravity on) and IK of the numeric closed chain against the 3-PUU's closed
    forms (core.puu3_kinematics), to 1e-9, across the paper's workspace."""
    from kdhd_drake.core.puu3_kinematics import Puu3Kinematics, forward_kinematics, inverse_kinematics, jacobian
    from kdhd_drake.robots.base import GRAVITY_W
    from kdhd_drake.scenario.files import load_scenario_text

    robot = ClosedChainRobot(load_scenario_text(puu3_as_closed_chain()).robot, gravity=True)
    kin, theirs = robot.kinematics, Puu3Kinematics(g_W=GRAVITY_W)
    rng = np.random.default_rng(3)
    for x in [np.array([0.0, 0.0, -0.35])] + [np.array([0.0, 0.0, -0.35]) + rng.uniform(-0.1, 0.1, 3) for _ in range(6)]:
        q = inverse_kinematics(x)
        np.testing.assert_allclose(robot.start_positions(x)[kin.q_a_index], q, rtol=0, atol=1e-9)
        np.testing.assert_allclose(kin.forward(q), forward_kinematics(q), rtol=0, atol=1e-9)
        np.testing.assert_allclose(kin.jacobian(q, x), jacobian(x), rtol=0, atol=1e-9)
        np.testing.assert_allclose(kin.gravity_effort(q, x), theirs.gravity_effort(q, x), rtol=0, atol=1e-9)


def test_the_3puus_case_a_as_a_closed_chain_is_the_hand_written_robots():
    """Case A (KDHD, comparison I) on the 3-PUU as !ClosedChain (the Python law on the numeric
    kinematics) against the shipped robot (the compiled law on the closed forms): the same plant,
    the same closures; x, e and the efforts to 1e-6 (m, N) over the whole run."""
    from kdhd_drake.scenario.files import load_scenario_text
    from kdhd_drake.scenario.run import simulate

    shipped = load_scenario(ROOT / "scenarios" / "case_a.yaml")
    text = (ROOT / "scenarios" / "case_a.yaml").read_text()
    text = text[:text.index("robot: !Puu3")] + puu3_as_closed_chain() + text[text.index("gravity: false"):]
    text = text.replace("  n: 10 ", "  n: 10\n  implementation: python ")
    ours = simulate(load_scenario_text(text))
    ref = simulate(shipped)
    assert len(ours.t) == len(ref.t) and ours.scenario.controller.implementation == "python"
    assert type(ours.scenario.robot).__name__ == "ClosedChain" and type(ref.scenario.robot).__name__ != "ClosedChain"
    for name in ("x", "e", "tau", "q"):
        np.testing.assert_allclose(ours[name], ref[name], rtol=0, atol=1e-6, err_msg=name)
    assert np.max(np.abs(ref["e"])) > 1e-3 and np.max(ours["closure"]) < 1e-6


def test_the_stewart_platform_as_a_closed_chain_has_the_hand_written_robots_kinematics():
    """In pose coordinates: FK, J_p ([w; v], W frame) and IK of the numeric closed chain against
    core.stewart_kinematics' (its closed-form IK, its J_p rows [(R b_i x n_i)', n_i']) to 1e-9 at
    poses that turn and translate; tau_g (gravity on) to 1e-6 (the hand-written one is itself a
    central difference of step 1e-6)."""
    from kdhd_drake.core.rotation import quat_to_matrix
    from kdhd_drake.core.stewart_kinematics import DEFAULT_GEOMETRY as g
    from kdhd_drake.core.stewart_kinematics import displace, gravity_effort, inverse_kinematics, jacobian
    from kdhd_drake.scenario.files import load_scenario_text

    robot = ClosedChainRobot(load_scenario_text(stewart_as_closed_chain()).robot, gravity=True)
    kin = robot.kinematics
    rng = np.random.default_rng(5)
    for xi in [np.zeros(6)] + [np.concatenate([rng.uniform(-0.08, 0.08, 3), rng.uniform(-0.03, 0.03, 3)]) for _ in range(5)]:
        pose = displace(g.home, xi)
        q = inverse_kinematics(pose, g)
        np.testing.assert_allclose(robot.start_positions(pose)[kin.q_a_index], q, rtol=0, atol=1e-9)
        x = kin.forward(q)
        np.testing.assert_allclose(quat_to_matrix(x[:4]), quat_to_matrix(pose[:4]), rtol=0, atol=1e-9)
        np.testing.assert_allclose(x[4:], pose[4:], rtol=0, atol=1e-9)
        np.testing.assert_allclose(kin.jacobian(q, x), jacobian(pose, g), rtol=0, atol=1e-9)
        np.testing.assert_allclose(kin.gravity_effort(q, x), gravity_effort(pose, g), rtol=0, atol=1e-6)


def test_the_stewart_platforms_case_a_as_a_closed_chain_is_the_hand_written_robots():
    """Case A in six coordinates (KDHD, comparison I) on the Stewart platform as !ClosedChain (the
    Python law on the numeric kinematics) against the shipped robot (the compiled law on its own):
    x, e (m, rad) and the leg forces to 1e-6 over the whole run."""
    from kdhd_drake.scenario.files import load_scenario_text
    from kdhd_drake.scenario.run import simulate

    text = (ROOT / "scenarios" / "stewart_case_a.yaml").read_text()
    line = next(t for t in text.splitlines() if t.startswith("robot: !Stewart"))
    text = text.replace(line + "\n", stewart_as_closed_chain()).replace("  n: 10\n", "  n: 10\n  implementation: python\n")
    ours = simulate(load_scenario_text(text))
    ref = simulate(load_scenario(ROOT / "scenarios" / "stewart_case_a.yaml"))
    assert len(ours.t) == len(ref.t) and ours.scenario.controller.implementation == "python"
    assert type(ours.scenario.robot).__name__ == "ClosedChain" and type(ref.scenario.robot).__name__ != "ClosedChain"
    for name in ("x", "e", "tau", "q"):
        np.testing.assert_allclose(ours[name], ref[name], rtol=0, atol=1e-6, err_msg=name)
    assert np.max(np.abs(ref["e"][:, :3])) > 1e-3 and np.max(ours["closure"]) < 1e-6


def test_the_in_sample_singularity_check_is_the_condition_number_of_the_closed_forms_jacobian():
    """ClosedChainRobot.controller_health (the Python check) and the compiled call's twin: at the
    Delta's start pose the condition number they read is that of dx/dtheta by central differences
    of the closed-form forward kinematics (1e-5); healthy below the limit (10^3), and with a limit
    under that value both find the fault, at the same value (1e-9)."""
    from kdhd_drake.core.compiled import CompiledLaw
    from kdhd_drake.core.health import SINGULAR
    from kdhd_drake.scenario.resolve import resolve

    r = resolve(load_scenario(ROOT / "scenarios" / "delta_case_a.yaml"))
    robot, kin = r.robot, r.law.kinematics
    x = np.array([0.05, -0.1, -0.6])
    theta = robot.start_positions(x)[kin.q_a_index]
    h = 1e-6
    fd = np.column_stack([(delta_forward(theta + h * e) - delta_forward(theta - h * e)) / (2 * h) for e in np.eye(3)])
    cond = float(np.linalg.cond(fd))
    assert 1.0 < cond < robot.max_condition
    assert robot.controller_health(r.scenario.health, r.Ts).check(theta, x) is None
    robot.max_condition = cond / 2  # (the instance's limit, below this pose's)
    fault = robot.controller_health(r.scenario.health, r.Ts).check(theta, x)
    assert fault.code == SINGULAR and fault.value == pytest.approx(cond, rel=1e-5) and "near a singularity" in robot.fault_words(fault)
    compiled = CompiledLaw(r.law)
    compiled.native.set_health(1, np.array([cond / 2]))
    state, diag, tau = np.zeros(compiled.state_size), np.zeros(compiled.diagnostics_size), np.zeros(3)
    assert compiled.native.step(np.zeros(compiled.state_size), False, theta, x, np.zeros(0), np.zeros(0), state, diag, tau) == -1.0
    code, index, value = compiled.native.fault
    assert int(code) == SINGULAR and index == -1 and value == pytest.approx(fault.value, rel=1e-9)
