"""Force where impedance alone cannot: the fractional integral's weights against closed forms, the
force loop at rest on walls against its setpoint and impedance alone against the series stiffness,
the loop's linearised eigenvalues against the measured response and the simulated stability map,
the momentum observer against the applied wrench and its first-order rise, the force-torque sensor
against the contact force and the applied wrench, and a lost contact approached at a bounded speed."""

import dataclasses
import math

import numpy as np
import pytest
from conftest import SCENARIOS
from scipy.spatial.transform import Rotation

from kdhd_drake.core.errors import ConfigError
from kdhd_drake.core.force_control import ForceLoop, fractional_integral_of_step, fractional_integral_weights
from kdhd_drake.core.linear_analysis import controller_state_space, force_loop_on_wall
from kdhd_drake.scenario.cases import arm_at_5_ms
from kdhd_drake.scenario.files import load_scenario, with_changes
from kdhd_drake.scenario.resolve import resolve
from kdhd_drake.scenario.run import simulate
from kdhd_drake.scenario.schema import ForceSensorConfig, ObserverConfig


@pytest.mark.parametrize("lam", [0.3, 0.5, 1.0])
def test_the_fractional_integrals_weights_are_the_closed_form_and_its_step_response_t_to_the_lambda(lam):
    w = fractional_integral_weights(lam, 2000)
    j = np.arange(2001)
    closed = np.exp([math.lgamma(k + lam) - math.lgamma(lam) - math.lgamma(k + 1) for k in j])
    np.testing.assert_allclose(w, closed, rtol=1e-10)
    # Its sum over k + 1 samples is Gamma(k + 1 + lambda)/(Gamma(1 + lambda) Gamma(k + 1)) exactly,
    # and Ts^lambda times it approaches t^lambda / Gamma(1 + lambda) for the unit step (DC: unbounded).
    Ts, k = 0.005, 2000
    exact = math.exp(math.lgamma(k + 1 + lam) - math.lgamma(1 + lam) - math.lgamma(k + 1))
    assert np.sum(w) == pytest.approx(exact, rel=1e-10)
    assert Ts**lam * np.sum(w) == pytest.approx(fractional_integral_of_step(lam, k * Ts), rel=1e-3)


def test_the_loop_limits_its_speed_and_offset_and_stops_integrating_there():
    loop = ForceLoop(setpoint=10.0, kp=0.0, ki=1.0, lam=1.0, Ts=0.01, max_speed=0.02, max_offset=0.001, memory=1000)
    offsets = [loop.step(0.0) for _ in range(20)]  # no force at all: contact lost
    assert np.allclose(np.diff([0.0] + offsets)[:5], 0.02 * 0.01)  # the speed limit, from the first sample
    assert max(offsets) == pytest.approx(0.001) and offsets[-1] == pytest.approx(0.001)
    # Held at the limit, the integral did not wind up: a force above the setpoint moves it back at once.
    assert loop.step(20.0) < 0.001
    for bad, key in [({"lam": 1.5}, "force.order"), ({"max_speed": 0.0}, "force.max_speed"), ({"ki": -1.0}, "force.ki")]:
        with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
            ForceLoop(**{**dict(setpoint=1.0, kp=0.0, ki=1.0, lam=1.0, Ts=0.01, max_speed=0.02, max_offset=0.01,
                                memory=10), **bad})


@pytest.mark.parametrize("lam", [0.62, 1.0])
def test_held_back_by_its_limiter_the_fractional_integral_holds_its_value(lam):
    """Conditional integration of the GL integral: on every sample the limiter holds back in the
    error's direction, the integral's own sum over its new history, Ts^lambda sum_j w_j h_j (the
    weights in closed form), is the one before; at lambda = 1 the sample entering is 0 (the usual
    rule), at lambda < 1 it is not (a 0 would let the sum decay)."""
    loop = ForceLoop(setpoint=18.0, kp=0.0, ki=0.004, lam=lam, Ts=0.005, max_speed=0.02, max_offset=0.05, memory=5000)
    j = np.arange(5000)
    w = np.exp([math.lgamma(k + lam) - math.lgamma(lam) - math.lgamma(k + 1) for k in j])

    def integral(h):
        return 0.005**lam * float(w[:len(h)] @ np.asarray(h))

    held = 0
    for k in range(400):
        force = 0.0 if k < 300 else 30.0  # (no contact: held back at the speed limit; then a force above the setpoint)
        before_offset, before = loop.offset, integral(loop.history)
        offset = loop.step(force)
        e = 18.0 - force
        if abs(offset - before_offset) >= 0.02 * 0.005 * (1 - 1e-12) and e > 0:
            held += 1
            assert integral(loop.history) == pytest.approx(before, rel=1e-9, abs=1e-15), k
            if lam == 1.0:
                assert loop.history[0] == 0.0
    assert held > 100


@pytest.mark.slow
def test_a_rate_limited_half_order_integral_on_a_stiff_wall_settles_without_a_limit_cycle():
    """The issue's case: ki = 0.004 m/(N s^lambda), lambda = 0.62, on a 3e4 N/m wall (force_press,
    20 N): with a 0 entering the integral at the limit (the rule of order 1) the limiter engaged on
    a third of the samples and the force cycled by a newton; with the integral held, the limiter
    lets go after the approach, the force's swing over a second shrinks below 1% of the setpoint,
    and it is within 2% of the setpoint at the end (40 s: the half-order integral converges as a
    power of t, slowly)."""
    s = with_changes(load_scenario(SCENARIOS / "force_press.yaml"), {"environment[0].stiffness": 3e4, "force.ki": 0.004,
                                                                    "force.order": 0.62, "duration": 40.0})
    sig = simulate(s)
    F, t, offset = sig["Fc"][:, 2], sig.t, sig["force"][:, 2]
    speed = np.abs(np.diff(offset)) / 0.005
    assert np.count_nonzero(np.isclose(speed[t[1:] > 5.0], 0.02)) == 0  # (no sample at the limit after the approach)
    last = t > 39.0
    assert np.ptp(F[last]) < 0.01 * 20.0 and abs(F[-1] - 20.0) < 0.02 * 20.0, (np.ptp(F[last]), F[-1])


@pytest.mark.parametrize("k_e", [1e4, 1e6])
def test_at_rest_on_a_wall_the_force_is_the_setpoint_and_impedance_alone_the_series_stiffness_force(k_e):
    # The 3-PUU (k = 1000 N/m along z, KDHDc: its static stiffness is k): the reference 20 mm past
    # the surface gives k k_e/(k + k_e) 0.02 m with impedance alone; the force loop (the contact
    # force as its sensor) brings it to the setpoint, 20 N, whatever the wall.
    press = with_changes(load_scenario(SCENARIOS / "contact_press.yaml"), {"environment[0].stiffness": k_e, "duration": 3.0})
    alone = simulate(press)
    assert alone["Fc"][-1, 2] == pytest.approx(1000.0 * k_e / (1000.0 + k_e) * 0.02, rel=1e-3)
    sig = simulate(with_changes(load_scenario(SCENARIOS / "force_press.yaml"), {"environment[0].stiffness": k_e, "duration": 8.0}))
    assert sig["Fc"][-1, 2] == pytest.approx(20.0, rel=1e-3)
    assert sig["force"][-1, 0] == pytest.approx(sig["Fc"][-1, 2], rel=1e-9)  # (what the loop measured)


def test_the_3puus_tool_on_a_weld_gives_a_sensor_that_reads_the_contact_force_and_tracks_the_setpoint():
    # tool.weld puts the tool on a massless body welded to the platform: the weld's reaction is the
    # wrench the platform puts on the tool, at rest minus the contact force (the tool's frame has W's
    # axes), and the force loop from that sensor reaches the 20 N setpoint on a 1e5 N/m wall.
    s = with_changes(load_scenario(SCENARIOS / "force_press.yaml"), {"tool.weld": "tool_weld", "force.source": "sensor",
                                                                       "duration": 8.0})
    sig = simulate(dataclasses.replace(s, force_sensor=ForceSensorConfig(joint="tool_weld")))
    Fc = sig["Fc"][-1]
    np.testing.assert_allclose(sig["F_sensor"][-1, 3:], -Fc, atol=1e-6 * np.linalg.norm(Fc))
    np.testing.assert_allclose(sig["F_sensor"][-1, :3], 0.0, atol=1e-6 * np.linalg.norm(Fc))
    assert Fc[2] == pytest.approx(20.0, rel=1e-3)
    # The massless tool changes nothing of the dynamics: with the contact force as the loop's
    # measurement, the welded tool's run is the shipped one's (the tool on the platform).
    plain = simulate(with_changes(load_scenario(SCENARIOS / "force_press.yaml"), {"duration": 8.0}))
    welded = simulate(with_changes(s, {"force.source": "contact"}))
    np.testing.assert_allclose(welded["q"], plain["q"], atol=1e-9)


def _wall_loop(scenario, k_e, ki):
    r = resolve(with_changes(scenario, {"environment[0].stiffness": k_e, "force.ki": ki}))
    g = r.gains
    one = dataclasses.replace(g, K=g.K[2:3, 2:3], D=g.D[2:3, 2:3], HD=g.HD[2:3, 2:3])
    M_zz = r.robot.inertia_at(r.reference.value(0.0).ravel())[2, 2]
    return force_loop_on_wall(M_zz, k_e, controller_state_space(one, r.law.filter, 1), r.Ts, ki, r.plant_step)


@pytest.mark.slow
def test_the_linearised_force_loop_predicts_its_decay_and_where_it_is_stable():
    s = load_scenario(SCENARIOS / "force_press.yaml")
    # The decay of the force error on a 1e4 N/m wall: the slowest eigenvalue against the rate fitted
    # to the simulated error once the contact's transient is over (ki small: the loop far slower).
    ki = 0.001
    z = max(np.linalg.eigvals(_wall_loop(s, 1e4, ki)), key=abs)
    assert abs(z.imag) < 1e-9
    rate = -math.log(abs(z)) / 0.005
    assert rate == pytest.approx(ki * 1000 * 1e4 / (1000 + 1e4), rel=0.1)  # (near the quasi-static ki k_eff)
    sig = simulate(with_changes(s, {"environment[0].stiffness": 1e4, "force.ki": ki, "duration": 6.0}))
    t, err = sig.t, 20.0 - sig["force"][:, 0]
    keep = (t > 3.0) & (t < 6.0)
    slope = np.polyfit(t[keep], np.log(np.abs(err[keep])), 1)[0]
    assert -slope == pytest.approx(rate, rel=0.05)
    # Stable or not, as the simulation finds it (the force's swing over its last 2 s of 10).
    for k_e, ki, stable in [(1e5, 0.002, True), (1e5, 0.004, False), (1e6, 0.004, False), (1e4, 0.004, True)]:
        predicted = max(abs(np.linalg.eigvals(_wall_loop(s, k_e, ki)))) < 1.0
        sig = simulate(with_changes(s, {"environment[0].stiffness": k_e, "force.ki": ki, "duration": 10.0}))
        F = sig["force"][sig.t > 8.0, 0]
        assert predicted == stable and ((F.max() - F.min()) < 0.05 if stable else (F.max() - F.min()) > 2.0), (k_e, ki)


def _pose_step(**configs):
    return dataclasses.replace(arm_at_5_ms("arm_pose_step"), **configs)


def test_the_momentum_observer_estimates_a_step_wrench_with_a_first_order_rise():
    # A step wrench on the tool of the Panda at rest (it yields under the impedance meanwhile):
    # the estimate's steady value is the wrench, and it rises as r_dot = K_O (tau_ext - r) does:
    # sampled, 1 - (1 - K_O Ts)^k, which is 1 - exp(-K_O t) as K_O Ts is small.
    K_O, Ts = 10.0, 0.005
    s = _pose_step(observer=ObserverConfig(gain=K_O))
    sig = simulate(with_changes(s, {"duration": 3.0}))
    W = np.array(s.wrench.torque_W + s.wrench.force_W)
    F = sig["F_hat"]
    assert np.max(np.abs(F[-1] - W)) < 1e-3 * np.max(np.abs(W))
    k0 = int(round(s.wrench.t_start / Ts))
    for k in (1, 5, 10, 20, 40):
        rise = F[k0 + k] / W
        np.testing.assert_allclose(rise, 1 - (1 - K_O * Ts) ** k, atol=0.01)
        np.testing.assert_allclose(rise, 1 - math.exp(-K_O * k * Ts), atol=0.03)
    assert np.max(np.abs(F[:k0])) < 1e-3  # no wrench, at rest: nothing estimated


def test_the_momentum_observer_estimates_nothing_when_the_arm_moves_fast_without_a_wrench():
    # The reorientation (90 degrees while moving 0.1 m, up to 24 N m of effort): no external
    # torque. The sampled observer integrates beta = g - C^T q_dot as held over each sample, so its
    # error is bounded by the change of beta over one sample (from the model, along the run).
    s = dataclasses.replace(arm_at_5_ms("arm_reorient"), observer=ObserverConfig(gain=50.0))
    sig = simulate(s)
    r = sig.resolved
    plant = r.robot.kinematics.plant
    ctx = plant.CreateDefaultContext()
    nq = 7
    beta = []
    for x in sig.plant_state:
        plant.SetPositions(ctx, x[:nq])
        plant.SetVelocities(ctx, x[nq:])
        beta.append(-plant.CalcGravityGeneralizedForces(ctx) - plant.CalcBiasTerm(ctx))  # (g - C v: its size)
    bound = np.max(np.abs(np.diff(np.array(beta), axis=0)), axis=0)
    tau_ext = np.abs(sig["tau_ext_hat"]).max(axis=0)
    assert np.all(tau_ext <= bound + 1e-6), (tau_ext, bound)
    assert np.max(tau_ext) < 0.01 * np.max(np.abs(sig["tau"]))


def test_the_force_torque_sensor_reads_minus_the_applied_wrench_in_its_frame():
    # A wrench W on the tool point in free space (the tool is massless): the arm applies -W on the
    # tool through the sensor at every sample, read in the sensor frame S (the tool frame) from the
    # logged orientation.
    s = _pose_step(force_sensor=ForceSensorConfig())
    sig = simulate(with_changes(s, {"duration": 1.5}))
    W = np.array(s.wrench.torque_W + s.wrench.force_W)
    k0 = int(round(s.wrench.t_start / 0.005))
    for k in range(k0 + 1, len(sig.t), 20):
        q = sig["x"][k, :4]
        R_WS = Rotation.from_quat([q[1], q[2], q[3], q[0]]).as_matrix()
        expected = -np.concatenate([R_WS.T @ W[:3], R_WS.T @ W[3:]])
        np.testing.assert_allclose(sig["F_sensor"][k], expected, atol=1e-6 * np.max(np.abs(W)))


def test_the_force_torque_sensor_reads_the_contact_force_at_rest_and_bias_noise_and_filter_as_set():
    s = dataclasses.replace(arm_at_5_ms("arm_contact"), force_sensor=ForceSensorConfig())
    sig = simulate(s)
    Fc = sig["Fc"][-1]  # on the tool, from the table
    q = sig["x"][-1, :4]
    R_WS = Rotation.from_quat([q[1], q[2], q[3], q[0]]).as_matrix()
    np.testing.assert_allclose(sig["F_sensor"][-1, 3:], R_WS.T @ -Fc, atol=1e-6 * np.linalg.norm(Fc))  # the tool's push
    np.testing.assert_allclose(sig["F_sensor_W"][-1], -Fc, atol=1e-6 * np.linalg.norm(Fc))
    # Bias added as it is; the filter's step response y_k = 1 - (1 - a)^(k+1), a = Ts/(tau + Ts); noise of sigma.
    bias = [0.0, 0.0, 0.0, 0.0, 0.0, 2.0]
    b = simulate(dataclasses.replace(s, force_sensor=ForceSensorConfig(bias=bias)))
    np.testing.assert_allclose(b["F_sensor"][-1] - sig["F_sensor"][-1], bias, atol=1e-9)
    n = simulate(dataclasses.replace(s, force_sensor=ForceSensorConfig(noise_sigma=[0.0] * 5 + [0.5], seed=3)))
    d = (n["F_sensor"] - sig["F_sensor"])[:, 5]
    assert np.std(d) == pytest.approx(0.5, rel=0.1) and np.max(np.abs((n["F_sensor"] - sig["F_sensor"])[:, :5])) < 1e-9


def test_contact_lost_the_reference_approaches_no_faster_than_its_limit():
    # The wall 0.1 m further than the scenario's (the tool far from it): the loop wants force,
    # gets none, and moves the reference toward the wall at max_speed, never faster, up to max_offset.
    s = with_changes(load_scenario(SCENARIOS / "force_press.yaml"), {"environment[0].position_W": [0.0, 0.0, -0.6],
                                                                     "force.max_offset": 0.03, "duration": 3.5})
    sig = simulate(s)
    offset = sig["force"][:, 2]
    speed = np.diff(offset) / 0.005
    assert np.max(np.abs(speed)) <= 0.02 * (1 + 1e-9)
    assert np.max(offset) == pytest.approx(0.03) and np.count_nonzero(np.isclose(speed, 0.02)) > 200
    assert not np.any(sig["in_contact"])


def test_bad_force_sections_name_their_key():
    base = load_scenario(SCENARIOS / "force_press.yaml")
    for changes, key in [({"force.source": "imagination"}, "force.source"), ({"force.source": "sensor"}, "force.source"),
                         ({"force.direction_W": [0.0, 0.0, 0.0]}, "force.direction_W"), ({"force.order": 0.0}, "force.order")]:
        with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
            resolve(with_changes(base, changes))
    with pytest.raises(ConfigError, match="observer"):
        resolve(dataclasses.replace(base, observer=ObserverConfig()))  # (the 3-PUU: a parallel robot)
    arm = dataclasses.replace(arm_at_5_ms("arm_contact"), force_sensor=ForceSensorConfig(joint="panda_joint3"))
    with pytest.raises(ConfigError, match="force_sensor.joint"):
        simulate(arm)


def test_the_external_wrench_is_the_dynamically_consistent_one_with_a_null_space_torque():
    """F = Jbar^T tau_ext recovers the tool wrench F from tau_ext = J^T F + (I - J^T Jbar^T) tau_0,
    a null-space torque tau_0 on top, for a mass matrix M that is not the identity (Khatib's
    dynamically consistent inverse Jbar = M^-1 J^T (J M^-1 J^T)^-1: Jbar^T J^T = I, and Jbar^T
    annihilates the null-space torques). The plain pseudo-inverse (J J^T)^-1 J does not."""
    from kdhd_drake.core.force_control import external_wrench

    rng = np.random.default_rng(7)
    J = rng.normal(size=(6, 7))
    A = rng.normal(size=(7, 7))
    M = A @ A.T + 0.5 * np.eye(7)
    F, tau_0 = rng.normal(size=6), 10.0 * rng.normal(size=7)
    Mi = np.linalg.inv(M)
    Jbar_T = np.linalg.inv(J @ Mi @ J.T) @ J @ Mi
    tau_ext = J.T @ F + (np.eye(7) - J.T @ Jbar_T) @ tau_0
    np.testing.assert_allclose(external_wrench(J, M, tau_ext), F, rtol=1e-9, atol=1e-9)
    plain = np.linalg.solve(J @ J.T, J @ tau_ext)
    assert np.max(np.abs(plain - F)) > 1e-2  # (the case tells the two apart)


def test_the_force_torque_sensors_filter_is_the_discrete_first_order_lag_of_the_raw_reading():
    """The filtered reading against the recurrence y_k = y_(k-1) + Ts/(tau + Ts) (u_k - y_(k-1)),
    y_0 = u_0, run by hand over the unfiltered reading u of the same run (the sensor is not in the
    loop, so the motion is the same), tau = 0.02 s and Ts = 5 ms (a = 0.2; Ts/tau would be 0.25)."""
    tau, Ts = 0.02, 0.005
    s = _pose_step(force_sensor=ForceSensorConfig())
    raw = simulate(with_changes(s, {"duration": 0.6}))["F_sensor"]
    filtered = simulate(with_changes(s, {"duration": 0.6, "force_sensor.filter_time_constant_s": tau}))["F_sensor"]
    a = Ts / (tau + Ts)
    y = [raw[0]]
    for u in raw[1:]:
        y.append(y[-1] + a * (u - y[-1]))
    np.testing.assert_allclose(filtered, np.array(y), rtol=1e-9, atol=1e-9 * np.max(np.abs(raw)))
    assert np.max(np.abs(filtered - raw)) > 0.5  # (the wrench's step is filtered)


@pytest.mark.parametrize("lam", [0.4, 0.7])
def test_the_force_loops_fractional_integral_of_a_constant_error_is_ts_to_the_lambda_times_the_weights_sum(lam):
    """kp = 0, a constant error e (no limiter on the way): the offset after k + 1 samples is
    ki e Ts^lambda sum_(j <= k) w_j = ki e Ts^lambda Gamma(k + 1 + lambda)/(Gamma(1 + lambda) Gamma(k + 1))
    (the weights' sum in closed form), close to ki e t^lambda/Gamma(1 + lambda), Riemann-Liouville's
    integral of a step (t = (k + 1) Ts). At lambda < 1, Ts^lambda and Ts differ: 0.01^0.4 = 0.16."""
    Ts, ki, e, k = 0.01, 0.5, 2.0, 400
    loop = ForceLoop(setpoint=e, kp=0.0, ki=ki, lam=lam, Ts=Ts, max_speed=1e9, max_offset=1e9, memory=10_000)
    for _ in range(k + 1):
        offset = loop.step(0.0)
    exact = ki * e * Ts**lam * math.exp(math.lgamma(k + 1 + lam) - math.lgamma(1 + lam) - math.lgamma(k + 1))
    assert offset == pytest.approx(exact, rel=1e-10)
    assert offset == pytest.approx(ki * e * fractional_integral_of_step(lam, (k + 1) * Ts), rel=5e-3)
