"""Hardware in the loop of the simulation: encoders, noise, actuator limits, friction, computation
delay, against values derived here (closed forms, power balance)."""


import numpy as np
import pytest
from helpers import first_motion_time, signals_digest
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from kdhd_drake.core.errors import ConfigError
from kdhd_drake.core.fractional import gl_weights
from kdhd_drake.core.puu3_kinematics import jacobian
from kdhd_drake.robots.puu3 import add_3puu, add_slider_sensors, set_platform_position
from kdhd_drake.scenario import cases
from kdhd_drake.scenario.diagram import add_coulomb_friction
from kdhd_drake.scenario.files import with_changes
from kdhd_drake.scenario.resolve import resolve
from kdhd_drake.scenario.run import simulate
from kdhd_drake.scenario.schema import FrictionConfig
from kdhd_drake.systems.wrench_source import WrenchSource, step_wrench

ENCODER = {"sensors.resolution": [1e-6], "sensors.noise_sigma": [0.5e-6], "sensors.seed": 7}


def test_measured_q_is_whole_counts_of_the_resolution():
    s = with_changes(cases.case_a("I", "KDHD", 0.5), {"sensors.resolution": [1e-6, 2e-6, 5e-6], "duration": 1.0})
    sig = simulate(s)
    counts = sig["q_used"] / np.array([1e-6, 2e-6, 5e-6])
    np.testing.assert_allclose(counts, np.round(counts), atol=1e-6)
    assert np.max(np.abs(sig["q_used"] - sig["q"])) <= 2.5e-6 * (1 + 1e-9)  # at most half a count off
    assert np.any(sig["q_used"] != sig["q"])


def test_applied_effort_never_exceeds_the_force_and_slew_limits():
    limit, slew = 20.0, 2000.0  # N, N/s: below case A's KD peak of about 34 N
    s = with_changes(cases.case_a("I", "KD", 0.5), {"actuators.force_limit": [limit],
                                                     "actuators.slew_rate_limit": [slew], "duration": 2.0})
    sig = simulate(s)
    assert np.max(np.abs(sig["tau"])) <= limit * (1 + 1e-12)
    assert np.max(np.abs(np.diff(sig["tau"], axis=0))) <= slew * s.controller.Ts * (1 + 1e-9)
    assert np.max(np.abs(sig["tau_cmd"])) > limit  # the limits were really hit


def test_same_seed_same_run_another_seed_another_run():
    s = with_changes(cases.case_b("KDHD"), dict(ENCODER, duration=0.5))
    a, b = signals_digest(simulate(s)), signals_digest(simulate(s))
    c = signals_digest(simulate(with_changes(s, {"sensors.seed": 8})))
    assert a == b and a != c


def test_everything_off_explicitly_is_todays_run_bit_for_bit():
    base = with_changes(cases.case_a("I", "KDHD", 0.5), duration=1.0)
    off = with_changes(base, {"controller.computation_delay": 0.0, "sensors.resolution": [0.0],
                              "sensors.noise_sigma": [0.0], "sensors.filter_time_constant_s": 0.0,
                              "actuators.force_limit": [], "actuators.slew_rate_limit": [],
                              "friction.actuated_viscous": [0.0], "friction.passive_viscous": 0.0,
                              "friction.actuated_coulomb": [0.0]})
    assert signals_digest(simulate(base)) == signals_digest(simulate(off))


@pytest.mark.parametrize("law", ["KD", "KDHD"])
def test_effort_noise_at_rest_matches_the_closed_form_from_the_filter_weights(law):
    # At rest at x0, white noise n_k (sigma per slider) on q gives dx_k = J^-1 n_k, and the law
    # tau = -J^-T (K e + D e_dot + HD e_frac) sees e_k = -dx_k, e_dot = -(dx_k - dx_k-1)/Ts,
    # e_frac = -sum_j w_j dx_k-j / Ts^alpha. With isotropic K, D, HD: dtau_k = -(J J^T)^-1 sum_j c_j n_k-j,
    # c_0 = k + d/Ts + hd w_0/Ts^a, c_1 = -d/Ts + hd w_1/Ts^a, c_j = hd w_j/Ts^a (j >= 2); so
    # std(tau_i) = sigma sqrt(sum_j c_j^2) sqrt([(J J^T)^-2]_ii). The robot's own motion is ~1e-9 m.
    # Case A's isotropic gains (k = 1e3 N/m, comparison I) on a constant reference: soft enough that
    # the robot's reaction to the noisy effort (~0.01 N) is negligible against the noise itself.
    sigma = 0.5e-6
    s = with_changes(cases.case_b(law), {"wrench.force_W": [0.0, 0.0, 0.0], "controller.k_P": [1e3, 1e3, 1e3],
                                         "controller.comparison": "I", "sensors.noise_sigma": [sigma],
                                         "sensors.seed": 3, "duration": 10.0})
    r = resolve(s)
    sig = simulate(r)
    g = r.gains
    k, d, hd, Ts, w = g.K[0, 0], g.D[0, 0], g.HD[0, 0], g.Ts, gl_weights(0.5, g.n)
    c = hd * w / Ts**0.5 if law != "KD" else np.zeros(len(w))
    c[0] += k + d / Ts
    c[1] -= d / Ts
    J = jacobian(np.array(s.trajectory.start_W))
    M = np.linalg.inv(J @ J.T)
    expected = sigma * np.sqrt(np.sum(c**2)) * np.sqrt(np.diag(M @ M))
    np.testing.assert_allclose(np.std(sig["tau"][20:], axis=0), expected, rtol=0.05)


def _plant_with(friction, force_W, x0=(0.03, -0.02, -0.35), T=0.3):
    """The 3-PUU with no actuator effort, a constant force on the platform, and ``friction``."""
    builder = DiagramBuilder()
    robot = add_3puu(builder, friction=friction)
    zero = builder.AddSystem(ConstantVectorSource(np.zeros(3)))
    sensors = add_slider_sensors(builder, robot)
    if friction.actuated_coulomb:
        builder.Connect(add_coulomb_friction(builder, sensors.GetOutputPort("q_dot_measured"), zero.get_output_port(),
                                             np.asarray(friction.actuated_coulomb * 3)[:3], friction.coulomb_velocity),
                        robot.actuation_input_port)
    else:
        builder.Connect(zero.get_output_port(), robot.actuation_input_port)
    times, wrenches = step_wrench(force_W)
    push = builder.AddSystem(WrenchSource(robot.plant, robot.platform, times, wrenches))
    builder.Connect(push.GetOutputPort("spatial_forces"), robot.plant.get_applied_spatial_force_input_port())
    from pydrake.systems.analysis import Simulator

    sim = Simulator(builder.Build())
    pctx = robot.plant.GetMyMutableContextFromRoot(sim.get_mutable_context())
    set_platform_position(robot, pctx, np.array(x0))
    sim.AdvanceTo(T)
    x = robot.plant.EvalBodyPoseInWorld(pctx, robot.platform).translation()
    v = robot.plant.EvalBodySpatialVelocityInWorld(pctx, robot.platform).translational()
    q_dot = np.array([j.get_translation_rate(pctx) for j in robot.slider_joints])
    return x, v, q_dot


def test_viscous_slider_friction_settles_the_velocity_by_power_balance():
    # No effort, F on the platform, damping c on each slider: F . v = c |q_dot|^2, q_dot = J_p v
    # for every v, so J_p^T c J_p v = F: v = (c J_p^T J_p)^-1 F at the pose reached.
    c, F = 2000.0, np.array([10.0, -5.0, 8.0])
    x, v, q_dot = _plant_with(FrictionConfig(actuated_viscous=[c]), F)
    J = jacobian(x)
    np.testing.assert_allclose(v, np.linalg.solve(c * J.T @ J, F), rtol=0.01)
    np.testing.assert_allclose(q_dot, J @ v, rtol=1e-3)


def test_coulomb_slider_friction_balances_the_force_while_sliding():
    # Sliding fast (|q_dot| >> v_s): each slider resists with c q_dot + F_c sign(q_dot), and the
    # platform force balances them through the Jacobian: J_p^T (c q_dot + F_c sign(q_dot)) = F.
    c, Fc, F = 2000.0, 5.0, np.array([40.0, -30.0, 60.0])
    x, v, q_dot = _plant_with(FrictionConfig(actuated_viscous=[c], actuated_coulomb=[Fc], coulomb_velocity=1e-4), F)
    assert np.min(np.abs(q_dot)) > 50 * 1e-4  # saturated: the regularisation does not act
    np.testing.assert_allclose(jacobian(x).T @ (c * q_dot + Fc * np.sign(q_dot)), F, rtol=0.01)


def test_computation_delay_shifts_the_first_action_by_exactly_the_delay():
    for d in (0.0, 0.002, 0.004):
        assert first_motion_time({"controller.computation_delay": d}) == pytest.approx(d)


@pytest.mark.parametrize("changes, key", [
    ({"controller.computation_delay": 0.005}, "controller.computation_delay"),
    ({"controller.computation_delay": 0.0015}, "controller.computation_delay"),
    ({"sensors.resolution": [1e-6, -1.0, 1e-6]}, "sensors.resolution"),
    ({"sensors.noise_sigma": [1e-6, 1e-6]}, "sensors.noise_sigma"),
    ({"actuators.force_limit": [-5.0]}, "actuators.force_limit"),
    ({"actuators.slew_rate_limit": [0]}, "actuators.slew_rate_limit"),  # 0 would read as no limit
    ({"friction.actuated_viscous": [1.0, 2.0]}, "friction.actuated_viscous"),
    ({"friction.actuated_coulomb": [1.0], "friction.coulomb_velocity": 0.0}, "friction.coulomb_velocity"),
])
def test_bad_hardware_settings_name_the_key(changes, key):
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        resolve(with_changes(cases.case_b("KD"), changes))
