"""The constrained 3-PUU MultibodyPlant: model file, closure fidelity, statics, inertia."""


import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from kdhd_drake.core.puu3_kinematics import DEFAULT_GEOMETRY as G
from kdhd_drake.core.puu3_kinematics import gravity_effort, inverse_kinematics
from kdhd_drake.robots.puu3 import Puu3, add_3puu, add_closure_observer, set_platform_position
from kdhd_drake.robots.puu3_model import SDF_NAMES, sdf_path, sdf_text

POSES = [np.array(p) for p in ([0.0, 0.0, -0.35], [0.1, 0.1, -0.25], [-0.12, 0.05, -0.5], [0.05, -0.15, -0.3])]


@pytest.mark.parametrize("leg", list(SDF_NAMES))
def test_model_file_is_what_the_generator_writes(leg):
    assert sdf_path(leg).read_text() == sdf_text(leg_inertia=leg), "run `kdhd-drake write-model`"


def _robot(config=Puu3(), gravity=False, source=None):
    builder = DiagramBuilder()
    robot = add_3puu(builder, None, config, gravity)
    src = builder.AddSystem(source if source is not None else ConstantVectorSource(np.zeros(3)))
    builder.Connect(src.get_output_port(), robot.actuation_input_port)
    obs = add_closure_observer(builder, robot)
    diagram = builder.Build()
    return robot, obs, diagram


def test_model_has_three_actuated_sliders_and_eleven_coordinates():
    robot, _, _ = _robot()
    assert robot.plant.num_actuators() == 3
    assert robot.plant.num_positions() == 11  # 3 sliders + 3 x 2 lower U + 2 upper U of leg 1
    # Table 1 masses: the whole moving robot.
    moving = [robot.platform, *robot.legs, *robot.sliders]
    ctx = robot.plant.CreateDefaultContext()
    assert sum(b.get_mass(ctx) for b in moving) == pytest.approx(G.total_moving_mass)
    assert len(robot.constraint_ids) == 4


@pytest.mark.parametrize("x0", POSES)
def test_initial_state_closes_the_loops(x0):
    robot, obs, diagram = _robot()
    ctx = diagram.CreateDefaultContext()
    set_platform_position(robot, robot.plant.GetMyMutableContextFromRoot(ctx), x0)
    out = obs.get_output_port(0).Eval(obs.GetMyContextFromRoot(ctx))
    np.testing.assert_allclose(out[:3], x0, atol=1e-9)
    assert out[3] < 1e-9 and out[4] < 1e-9
    # The sliders satisfy the loop equation |A_i - C_i| = l of Section 4 written out here (Table 1),
    # A_i = x0 + r u_i on the platform and C_i = (R - d) u_i + q_i e on slider i; and, from the
    # plant's own kinematics, the platform origin is at x0 (above) and each leg's top at A_i.
    q = np.array([j.get_translation(robot.plant.GetMyContextFromRoot(ctx)) for j in robot.slider_joints])
    for i, angle in enumerate(np.radians([240.0, 120.0, 0.0])):
        u = np.array([np.cos(angle), np.sin(angle), 0.0])
        A, C = np.asarray(x0) + 0.0693 * u, (0.3864 - 0.04) * u + [0.0, 0.0, q[i]]
        assert np.linalg.norm(A - C) == pytest.approx(0.5, abs=1e-12)
        assert C[2] > A[2]  # the platform hangs below the sliders


def _square_wave(amplitude, half_period, T):
    # cos-phased square wave: velocity averages to zero, so the robot oscillates about its start.
    times = [0.0] + list(np.arange(half_period / 2, T, half_period)) + [T]
    values = [amplitude * (-1) ** k for k in range(len(times))]
    return PiecewisePolynomial.ZeroOrderHold(times, np.column_stack(values))


def test_closure_fidelity_under_open_loop_excitation():
    T = 2.0
    src = TrajectorySource(_square_wave(np.array([20.0, -20.0, 15.0]), 0.25, T))
    robot, obs, diagram = _robot(source=src)
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    pctx = robot.plant.GetMyMutableContextFromRoot(ctx)
    set_platform_position(robot, pctx, POSES[0])
    worst = dict(closure=0.0, rotation=0.0, ik=0.0, travel=0.0)
    for t in np.arange(0.01, T + 1e-9, 0.01):
        sim.AdvanceTo(t)
        out = obs.get_output_port(0).Eval(obs.GetMyContextFromRoot(ctx))
        q = np.array([j.get_translation(pctx) for j in robot.slider_joints])
        worst["closure"] = max(worst["closure"], out[3])
        worst["rotation"] = max(worst["rotation"], out[4])
        worst["ik"] = max(worst["ik"], np.max(np.abs(q - inverse_kinematics(out[:3]))))
        worst["travel"] = max(worst["travel"], np.linalg.norm(out[:3] - POSES[0]))
    assert worst["travel"] > 0.01  # the excitation really moved the robot
    assert worst["closure"] <= 1e-6
    assert worst["rotation"] <= 1e-6
    assert worst["ik"] <= 1e-6


@pytest.mark.parametrize("x0", POSES)
def test_gravity_compensation_holds_the_robot_still(x0):
    src = ConstantVectorSource(gravity_effort(x0))
    robot, obs, diagram = _robot(gravity=True, source=src)
    sim = Simulator(diagram)
    set_platform_position(robot, robot.plant.GetMyMutableContextFromRoot(sim.get_mutable_context()), x0)
    sim.AdvanceTo(1.0)
    out = obs.get_output_port(0).Eval(obs.GetMyContextFromRoot(sim.get_context()))
    assert np.linalg.norm(out[:3] - x0) <= 1e-6
    # Without compensation it falls: the check above is not vacuous.
    robot, obs, diagram = _robot(gravity=True)
    sim = Simulator(diagram)
    set_platform_position(robot, robot.plant.GetMyMutableContextFromRoot(sim.get_mutable_context()), x0)
    sim.AdvanceTo(0.1)
    out = obs.get_output_port(0).Eval(obs.GetMyContextFromRoot(sim.get_context()))
    assert out[2] < x0[2] - 0.01


def _closed_form_kinetic_energy(x, v, leg):
    # Platform translates with v; slider i moves with q_dot_i e; leg i from C_i (velocity q_dot_i e)
    # to A_i (velocity v). Thin rod: T = m/6 (v_C^2 + v_C.v_A + v_A^2); point mass: m/2 |(v_C+v_A)/2|^2.
    eps = 1e-7
    q_dot = (inverse_kinematics(x + eps * v) - inverse_kinematics(x - eps * v)) / (2 * eps)
    T = 0.5 * G.m_platform * v @ v + 0.5 * G.m_slider * q_dot @ q_dot
    for i in range(3):
        vC = np.array([0, 0, q_dot[i]])
        if leg == "thin_rod":
            T += G.m_leg / 6 * (vC @ vC + vC @ v + v @ v)
        else:
            vm = 0.5 * (vC + v)
            T += 0.5 * G.m_leg * vm @ vm
    return T


@pytest.mark.parametrize("leg", ["thin_rod", "point_mass"])
def test_kinetic_energy_matches_closed_form(leg):
    robot, _, diagram = _robot(Puu3(leg_inertia=leg))
    ctx = robot.plant.CreateDefaultContext()
    rng = np.random.default_rng(7)
    for x in POSES:
        v = rng.normal(size=3) * 0.3
        set_platform_position(robot, ctx, x, v)
        assert robot.plant.CalcKineticEnergy(ctx) == pytest.approx(_closed_form_kinetic_energy(x, v, leg), rel=1e-6)


def test_the_compiled_closure_check_is_the_numpy_one(monkeypatch):
    """The health check's closure measure, compiled (kdhd_drake_native.puu3_closure), against its
    NumPy specification, at consistent states and at states whose loops are opened by hand."""
    pytest.importorskip("kdhd_drake_native")
    from pydrake.systems.framework import DiagramBuilder

    from kdhd_drake.robots import puu3

    h = puu3.add_3puu(DiagramBuilder())
    ctx = h.plant.CreateDefaultContext()
    rng = np.random.default_rng(2)
    for x in ([0.0, 0.0, -0.35], [0.03, -0.02, -0.4], [-0.05, 0.04, -0.3]):
        puu3.set_platform_position(h, ctx, x)
        q = h.plant.GetPositions(ctx)
        for opened in (0.0, 1e-3):
            h.plant.SetPositions(ctx, q + opened * rng.standard_normal(q.size))
            compiled = puu3.closure_errors(h, ctx)
            monkeypatch.setattr(puu3, "_compiled_closure", None)
            spec = puu3.closure_errors(h, ctx)
            monkeypatch.undo()
            np.testing.assert_array_equal(compiled[0], spec[0])
            assert compiled[1] == pytest.approx(spec[1], rel=1e-12, abs=1e-16)
            assert compiled[2] == pytest.approx(spec[2], rel=1e-12, abs=1e-16)
            assert (spec[1] > 1e-5) == (opened > 0)
