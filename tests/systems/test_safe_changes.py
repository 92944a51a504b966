"""Changing the impedance while it runs: a stiffness schedule blended without a bump against its
effort bound and K_new^-1 W; the passivity observer against the work of the external wrench; the
passivity controller on a loop made active on purpose."""

import dataclasses

import numpy as np
import pytest
from conftest import SCENARIOS

from kdhd_drake.core.errors import ConfigError
from kdhd_drake.core.schedule import blend_gains, smooth_step
from kdhd_drake.scenario.files import load_scenario, with_changes
from kdhd_drake.scenario.resolve import resolve
from kdhd_drake.scenario.run import simulate
from kdhd_drake.scenario.schema import GainChange, PassivityConfig

W = np.array([3.0, -2.0, 5.0])  # N, on the platform


def _at_rest(**changes):
    """The 3-PUU holding its start under a standing force W from t = 0."""
    return with_changes(load_scenario(SCENARIOS / "case_a.yaml"), {
        "trajectory.kind": "constant", "wrench.force_W": W.tolist(), "wrench.t_start": 0.0, **changes})


def test_the_blend_is_a_quintic_and_keeps_k_positive_definite_between_two_principal_frames():
    assert [smooth_step(u) for u in (0.0, 0.5, 1.0)] == [0.0, 0.5, 1.0]
    h = 1e-6
    assert (smooth_step(h) - smooth_step(0.0)) / h < 1e-9 and (smooth_step(1.0) - smooth_step(1.0 - h)) / h < 1e-9
    from kdhd_drake.core.impedance import make_gains

    g0 = make_gains("KD", [500.0, 50.0, 5000.0], np.eye(3), mass=5.0, comparison="I")
    c, s = np.cos(0.7), np.sin(0.7)
    g1 = make_gains("KD", [5000.0, 100.0, 50.0], np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]]), mass=5.0, comparison="I")
    for u in np.linspace(0.0, 1.0, 21):
        K = blend_gains(g0, g1, smooth_step(u)).K
        assert np.allclose(K, K.T) and np.min(np.linalg.eigvalsh(K)) >= min(np.linalg.eigvalsh(g0.K).min(), np.linalg.eigvalsh(g1.K).min()) - 1e-9


@pytest.mark.parametrize("law", ["KD", "KDHD"])
def test_a_stiffness_step_blended_in_keeps_the_effort_within_its_bound_and_ends_at_k_new_inverse_w(law):
    # 500 -> 5000 N/m at t = 2 s, blended over T = 0.5 s: had the platform stood still, the stiffness
    # term would change by at most max s' (1.875) dK Ts/T |e_old| a sample, and it moves so as to
    # shrink e: that, through J_p^-T, bounds the effort's change a sample. Stepped instead, the
    # effort jumps by dK e_old at once.
    base = _at_rest(**{"controller.law": law, "controller.k_P": [500.0] * 3, "duration": 4.5})
    changes = lambda T: dataclasses.replace(base, schedule=[GainChange(t=2.0, transition_s=T, k_P=[5000.0] * 3)])  # noqa: E731
    r = resolve(changes(0.5))
    x0 = r.reference.value(0.0).ravel()
    kin = r.law.kinematics
    from kdhd_drake.core.puu3_kinematics import inverse_kinematics

    q0 = inverse_kinematics(x0)
    J_inv_T = np.linalg.norm(np.linalg.inv(kin.jacobian(q0, x0)).T, 2)
    e_old = np.linalg.norm(np.linalg.solve(r.gains.static_stiffness, W))
    bound = J_inv_T * 1.875 * 4500.0 * r.Ts / 0.5 * e_old
    k = int(round(2.0 / r.Ts))
    blended, stepped = simulate(changes(0.5)), simulate(changes(0.0))
    jump = lambda sig: np.max(np.abs(np.diff(sig["tau"][k - 2:], axis=0)))  # noqa: E731
    assert jump(blended) <= bound
    assert jump(stepped) > 10 * bound
    K_new = r.schedule.changes[-1][2].static_stiffness
    np.testing.assert_allclose(-blended["e"][-1], np.linalg.solve(K_new, W), rtol=1e-3)
    # What was applied, logged: K at the blend's middle is the two's mean.
    mid = int(round(2.25 / r.Ts))
    assert blended["gains_applied"][mid, 0] == pytest.approx(2750.0) and blended["gains_applied"][k - 1, 0] == 500.0


def test_a_schedule_that_goes_back_in_time_or_changes_nothing_names_its_key():
    base = _at_rest()
    for schedule, key in [([GainChange(t=1.0, transition_s=0.5, k_P=[900.0] * 3), GainChange(t=1.2, k_P=[800.0] * 3)], r"schedule\[1\]\.t"),
                          ([GainChange(t=1.0)], r"schedule\[0\]"), ([GainChange(t=1.0, k_P=[-5.0] * 3)], r"schedule\[0\]\.k_P")]:
        with pytest.raises(ConfigError, match=key):
            resolve(dataclasses.replace(base, schedule=schedule))


@pytest.mark.parametrize("law", ["KD", "KDHD", "KDHDc"])
def test_the_passivity_observer_of_a_passive_run_holds_the_work_of_the_wrench(law):
    # From rest, under a constant W: at rest again, the work W did on the platform, W . dx, has
    # flowed into the controller (its spring holds half, its damping dissipated the rest), but for
    # what the plant's own step dissipates (SAP's implicit step and compliant loop closures: below
    # 1%, never a gain); on the way the energy in is never negative.
    s = dataclasses.replace(_at_rest(**{"controller.law": law, "duration": 4.0}), passivity=PassivityConfig())
    sig = simulate(s)
    E = sig["energy"][:, 0]
    assert np.min(E) >= -1e-9
    work = float(W @ (sig["x"][-1] - sig["x"][0]))
    assert 0.99 * work <= E[-1] <= work
    assert np.all(sig["energy"][:, 1] == 0.0)  # (no passivity controller)


def test_a_loop_made_active_gives_energy_and_the_passivity_controller_takes_it_back():
    # KD with no damping and one sample of actuation delay: the sampled spring gives energy (the
    # loop's largest |z| > 1). The observer finds E < 0; with the passivity controller its dip is
    # ten times smaller (it acts from the sample after the one it finds) and the motion dies down.
    active = _at_rest(**{"controller.law": "KD", "controller.comparison": "", "controller.d_P": [0.0] * 3,
                         "controller.hd_P": [0.0] * 3, "controller.actuation_delay_samples": 1, "duration": 4.0})
    off = simulate(dataclasses.replace(active, passivity=PassivityConfig(controller=False)))
    on = simulate(dataclasses.replace(active, passivity=PassivityConfig(controller=True)))
    assert np.min(off["energy"][:, 0]) < -0.05
    assert np.min(on["energy"][:, 0]) > 0.1 * np.min(off["energy"][:, 0])
    assert np.max(on["energy"][:, 1]) > 0
    swing = lambda sig: np.ptp(sig["e"][-200:], axis=0).max()  # noqa: E731
    assert swing(on) < 0.5 * swing(off)


def test_the_damping_a_sampled_kd_needs_is_colgate_and_schenkels_kt_over_2_plus_b():
    from kdhd_drake.core.passivity import damping_needed, sampled_law

    Ts, K, D = 0.005, 1000.0, 113.0
    w = np.linspace(1.0, np.pi / Ts, 4001)
    b = damping_needed(sampled_law(K, D, 0.0, 0.0, w, Ts), w, Ts)
    assert np.max(b) == pytest.approx(K * Ts / 2 + D, rel=1e-9)  # at Nyquist
    np.testing.assert_allclose(damping_needed(sampled_law(K, 0.0, 0.0, 0.0, w, Ts), w, Ts), K * Ts / 2, rtol=1e-12)  # a spring alone


@pytest.mark.parametrize("alpha", [0.5, 1.5])
def test_a_finely_sampled_fractional_damper_dissipates_as_the_continuous_one(alpha):
    # -b(w) of HD s^alpha (GL with a 10 s memory at Ts = 0.1 ms) against the closed form of the
    # continuous damper in force per velocity, w^(alpha - 1) sin(alpha pi/2): dissipative for both
    # orders (0 < alpha < 2), as a damper on the displacement.
    from kdhd_drake.core.discretizations import make_filter
    from kdhd_drake.core.passivity import continuous_damper_real_part, damping_needed, sampled_law

    Ts = 1e-4
    f = make_filter("gl_long", alpha, Ts, 1, n=100_000)
    w = np.logspace(0, 2, 9)
    H = np.asarray(f.frequency_response(w)).reshape(len(w), -1)[:, 0]
    np.testing.assert_allclose(-damping_needed(sampled_law(0.0, 0.0, 1.0, H, w, Ts), w, Ts), continuous_damper_real_part(alpha, w),
                               rtol=0.02)


@pytest.mark.parametrize("kind", ["gl", "oustaloup"])
def test_the_sampled_laws_response_is_what_the_law_computes_from_a_sampled_sine(kind):
    # The law's own pieces (the backward difference, the fractional filter's steps, impedance_wrench)
    # driven by e_k = sin(w k Ts): the fitted force per displacement is C(e^(jwTs)).
    from kdhd_drake.core.discretizations import make_filter
    from kdhd_drake.core.impedance import impedance_wrench, make_gains
    from kdhd_drake.core.linear_analysis import fit_sinusoid
    from kdhd_drake.core.passivity import sampled_law

    Ts = 0.005
    f = make_filter(kind, 0.5, Ts, 1, n=10)
    g = make_gains("KDHDc", [1000.0], np.eye(1), mass=5.0, comparison="I", Ts=Ts, dc_gain=f.dc_gain())
    for w in (3.0, 30.0, 300.0):
        t = np.arange(4000) * Ts
        e = np.sin(w * t)
        state, F = f.initial_state(np.zeros(1)), []
        prev = 0.0
        for ek in e:
            state, frac = f.step(state, np.array([ek]))
            F.append(impedance_wrench(g, np.array([ek]), np.array([(ek - prev) / Ts]), frac)[0])
            prev = ek
        keep = t > 5.0
        measured = fit_sinusoid(t[keep], np.array(F)[keep], w) / fit_sinusoid(t[keep], e[keep], w)
        H = np.asarray(f.frequency_response([w])).reshape(1, -1)[0, 0]
        # (Oustaloup's band reaches down to 0.1 rad/s: its start-up transient is still there at 1e-5.)
        assert measured == pytest.approx(sampled_law(g.K_effective[0, 0], g.D[0, 0], g.HD[0, 0], H, w, Ts),
                                         rel=1e-6 if kind == "gl" else 1e-4)


def _gl_by_hand(e, k, alpha, n, Ts):
    """Ts^-alpha sum_j (-1)^j binom(alpha, j) e_(k-j), the samples before the first equal to it
    (history_start: first_sample): eq. 2 with the weights' closed form."""
    from scipy.special import binom

    j = np.arange(n + 1)
    return ((-1.0) ** j * binom(alpha, j)) @ e[np.maximum(k - j, 0)] / Ts**alpha


@pytest.mark.parametrize("implementation", ["python", "compiled"])
def test_a_new_alpha_and_a_longer_memory_read_the_kept_history_with_the_new_weights(implementation):
    # case A's trajectory (the error moves), KDHD: alpha 0.5 -> 0.8 at 0.5 s, then n 10 -> 30 at 1 s,
    # both stepped. Every sample's e^(alpha) is eq. 2 over the logged errors with the order and
    # memory then in force: after the change of n, 30 samples back reach before it (kept, not cleared).
    sc = with_changes(load_scenario(SCENARIOS / "case_a.yaml"), {"controller.law": "KDHD", "controller.implementation": implementation})
    sc = dataclasses.replace(sc, schedule=[GainChange(t=0.5, transition_s=0.0, alpha=0.8), GainChange(t=1.0, transition_s=0.0, n=30)])
    sig = simulate(sc)
    e, ef, t, Ts = sig["e"], sig["efrac"], sig.t, sig.resolved.Ts
    for k in range(len(t)):
        alpha, n = (0.5 if t[k] < 0.5 - 1e-9 else 0.8), (10 if t[k] < 1.0 - 1e-9 else 30)
        np.testing.assert_allclose(ef[k], _gl_by_hand(e, k, alpha, n, Ts), rtol=1e-9, atol=1e-12)
    # A cleared history (a restart at 1 s) would differ at the change: the 20 older samples count.
    k = int(round(1.0 / Ts))
    assert np.max(np.abs(_gl_by_hand(e, k, 0.8, 30, Ts) - _gl_by_hand(np.r_[e[k:k + 1].repeat(k, 0), e[k:]], k, 0.8, 30, Ts))) > 1e-3


def test_an_alpha_blended_over_its_transition_follows_the_quintic_sample_by_sample():
    sc = with_changes(load_scenario(SCENARIOS / "case_a.yaml"), {"controller.law": "KDHD"})
    sc = dataclasses.replace(sc, schedule=[GainChange(t=0.5, transition_s=0.2, alpha=0.9)])
    sig = simulate(sc)
    e, ef, t, Ts = sig["e"], sig["efrac"], sig.t, sig.resolved.Ts
    for k in range(len(t)):
        alpha = 0.5 + 0.4 * smooth_step((t[k] - 0.5) / 0.2)
        np.testing.assert_allclose(ef[k], _gl_by_hand(e, k, alpha, 10, Ts), rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("kind", ["gl", "cfe_tustin"])
def test_kdhdc_at_rest_takes_a_new_alpha_without_a_bump(kind):
    # KDHDc's static stiffness is K whatever the order (K - H(1) HD + H(1) HD): at rest under W a
    # stepped change of alpha moves nothing, for GL (the same history, new weights) and for an IIR
    # filter (started again at its steady state for the newest error, so e^(alpha) = H_new(1) e).
    sc = _at_rest(**{"controller.law": "KDHDc", "controller.discretization.kind": kind, "duration": 4.0})
    sig = simulate(dataclasses.replace(sc, schedule=[GainChange(t=3.0, transition_s=0.0, alpha=0.8)]))
    r = sig.resolved
    k = int(round(3.0 / r.Ts))
    e = sig["e"][k - 1]
    np.testing.assert_allclose(-e, np.linalg.solve(r.gains.K, W), rtol=1e-3)  # (at rest: K^-1 W)
    H1 = r.law.filter.with_order(0.8, r.gains.n).dc_gain()
    np.testing.assert_allclose(sig["efrac"][k + 1], H1 * sig["e"][k + 1], rtol=1e-5)  # (the rest is not quite rest)
    assert np.max(np.abs(np.diff(sig["tau"][k - 5:k + 20], axis=0))) < 1e-6 * np.max(np.abs(sig["tau"][k]))


def test_a_memory_beyond_the_schedules_and_an_n_for_an_iir_filter_name_their_key():
    base = _at_rest()
    with pytest.raises(ConfigError, match=r"schedule\[0\]\.n"):
        resolve(dataclasses.replace(with_changes(base, {"controller.discretization.kind": "oustaloup"}),
                                    schedule=[GainChange(t=1.0, n=20)]))
    with pytest.raises(ConfigError, match=r"schedule\[0\]\.alpha"):
        resolve(dataclasses.replace(base, schedule=[GainChange(t=1.0, alpha=2.5)]))
    assert resolve(base).law.filter.state_size == 11 * 3  # (no n in the schedule: the paper's history, n + 1 samples)


def _tanked(tank, **changes):
    from kdhd_drake.scenario.schema import EnergyTankConfig

    sc = _at_rest(**{"controller.law": "KD", "controller.k_P": [500.0] * 3, **changes})
    return dataclasses.replace(sc, schedule=[GainChange(t=2.0, transition_s=0.5, k_P=[5000.0] * 3)],
                               passivity=PassivityConfig(tank=EnergyTankConfig(**tank)))


def test_a_stiffening_at_rest_the_tank_cannot_pay_for_stops_where_its_energy_runs_out():
    # At rest under W, K = k I: stiffening from k_0 to k at e = W/k costs |W|^2 (1/k_0 - 1/k) / 2 (the
    # integral of e^T dK e / 2). A tank of T_0 - T_min (capped at T_0, so what the first deflection
    # dissipated does not count) pays up to 1/k_c = 1/k_0 - 2 (T_0 - T_min)/|W|^2, and the
    # damping's dissipation in the small motion that follows adds only a little.
    sig = simulate(_tanked(dict(initial_J=0.01, min_J=0.002, max_J=0.01), duration=5.0))
    tank, K = sig["tank"], sig["gains_applied"][:, 0]
    k_c = 1.0 / (1.0 / 500.0 - 2.0 * (0.01 - 0.002) / float(W @ W))
    assert K[-1] == pytest.approx(k_c, rel=2e-3) and K[-1] >= k_c
    assert np.min(tank[:, 0]) >= 0.002 - 1e-12
    assert tank[-1, 1] < 0.05  # (far from done: the passive controller cannot follow this schedule)
    np.testing.assert_allclose(-sig["e"][-1], W / K[-1], rtol=1e-3)  # at rest again at the gains reached


def test_a_stiffening_the_tank_slows_completes_once_motion_has_paid_for_it():
    # The same change with a sine force on top: the damping keeps dissipating, the tank refills and
    # the change goes on, later than scheduled (2.5 s), to the final gains.
    sig = simulate(_tanked(dict(initial_J=0.01, min_J=0.002, max_J=0.01), duration=6.0,
                           **{"wrench.sine_amplitude_W": [2.0, 2.0, 2.0], "wrench.sine_frequency_hz": 3.0}))
    tank, K, t = sig["tank"], sig["gains_applied"][:, 0], sig.t
    assert np.min(tank[:, 0]) >= 0.002 - 1e-12
    done = t[np.flatnonzero((tank[:, 2] == 0) & (tank[:, 1] >= 1.0))[0]]
    assert 2.6 < done < 5.5 and K[-1] == 5000.0
    untanked = resolve(_tanked(dict(initial_J=0.01, min_J=0.002, max_J=0.01))).schedule
    k = int(round(2.25 / sig.resolved.Ts))
    assert K[k] < untanked.at(t[k])[0].K[0, 0] - 1000.0  # (slowed: behind the quintic's mid-point)


def test_a_tank_without_a_schedule_or_with_its_energies_out_of_order_names_its_key():
    from kdhd_drake.scenario.schema import EnergyTankConfig

    with pytest.raises(ConfigError, match=r"passivity\.tank"):
        resolve(dataclasses.replace(_at_rest(), passivity=PassivityConfig(tank=EnergyTankConfig())))
    with pytest.raises(ConfigError, match=r"passivity\.tank\.initial_J"):
        resolve(_tanked(dict(initial_J=0.001, min_J=0.002, max_J=0.01)))


def test_the_tank_pays_what_it_can_and_is_paid_back_by_a_softening():
    from kdhd_drake.core.passivity import stiffness_change_energy, tank_step

    e = np.array([0.01, -0.02, 0.0])
    c = stiffness_change_energy(500.0 * np.eye(3), 5000.0 * np.eye(3), e)
    assert c == pytest.approx(0.5 * 4500.0 * 5e-4)
    energy, s = tank_step(0.01, 0.0, 1.0, c, 0.0, 0.002, 1.0)  # 1.125 J wanted, 0.008 J to give
    assert energy == pytest.approx(0.002) and s == pytest.approx(0.008 / c)
    energy, s = tank_step(0.01, 0.2, 0.3, c / 100, 0.001, 0.002, 1.0)  # affordable: paid in full, the dissipation in
    assert s == 0.3 and energy == pytest.approx(0.011 - 0.1 * c / 100)
    energy, s = tank_step(0.5, 1.0, 0.0, c, 0.0, 0.002, 0.6)  # back down: the spring's energy to the tank, capped
    assert s == 0.0 and energy == pytest.approx(0.6)


@pytest.mark.parametrize("law", ["KD", "KDHD", "KDHDc"])
def test_the_observed_energy_of_a_sinusoidal_run_is_the_predicted_energy_per_cycle(law):
    # The 3-PUU under a 5 N sine force along x at 1, 4 and 10 Hz (whole samples a cycle): in steady state the observer's
    # energy over the last whole cycles, per cycle, is the prediction from the sampled law's
    # C(e^(jwT)) (the gains, the filter's own frequency response) and the motion's amplitude X
    # fitted to the logged samples, to 0.1 %.
    from kdhd_drake.core.passivity import energy_per_cycle, sampled_law

    for f in (1.0, 4.0, 10.0):
        sc = _at_rest(**{"controller.law": law, "wrench.force_W": [0.0] * 3, "wrench.sine_amplitude_W": [5.0, 0.0, 0.0],
                         "wrench.sine_frequency_hz": f, "duration": 6.0})
        sig = simulate(dataclasses.replace(sc, passivity=PassivityConfig()))
        r, w = sig.resolved, 2 * np.pi * f
        N, cycles = round(1 / (f * r.Ts)), int(2 * f)
        assert N * f * r.Ts == pytest.approx(1.0)
        k1 = len(sig.t) - 1
        k0 = k1 - cycles * N
        measured = (sig["energy"][k1, 0] - sig["energy"][k0, 0]) / cycles
        k = np.arange(k0, k1)
        X = 2.0 / len(k) * (np.exp(-1j * w * k * r.Ts) @ -sig["e"][k0:k1])
        g = r.gains
        C = sampled_law(g.K_effective, g.D, g.HD, r.law.filter.frequency_response([w])[0], w, r.Ts)
        assert measured > 0 and measured == pytest.approx(energy_per_cycle(C, X, w, r.Ts), rel=1e-3), (f, measured)


def test_the_tank_pays_a_stiffening_and_a_softening_back_pays_it_in_full_at_a_standing_error():
    """The tank system alone, its error fixed at e (e_dot = 0: no dissipation): stiffening k 500 ->
    5000 N/m costs e^T dK e / 2 = 0.5 4500 |e|^2 = 1.125 J, and softening back 5000 -> 500 returns
    exactly that (the spring's energy back to the tank), so the tank ends where it started."""
    from pydrake.systems.analysis import Simulator

    from kdhd_drake.systems.gain_schedule import TankedGainSchedule

    sc = dataclasses.replace(_at_rest(**{"controller.law": "KD", "controller.k_P": [500.0] * 3}),
                             schedule=[GainChange(t=0.2, transition_s=0.1, k_P=[5000.0] * 3),
                                       GainChange(t=0.6, transition_s=0.1, k_P=[500.0] * 3)])
    r = resolve(sc)
    tank = TankedGainSchedule(r.schedule, r.Ts, initial_J=10.0, min_J=0.0, max_J=100.0)
    ctx = tank.CreateDefaultContext()
    e = np.array([0.01, -0.02, 0.0])
    tank.GetInputPort("error").FixValue(ctx, e)
    tank.GetInputPort("error_dot").FixValue(ctx, np.zeros(3))
    sim = Simulator(tank, ctx)
    sim.AdvanceTo(0.5)
    cost = 0.5 * 4500.0 * float(e @ e)
    assert tank.GetOutputPort("tank").Eval(ctx)[0] == pytest.approx(10.0 - cost, rel=1e-9)
    sim.AdvanceTo(1.0)
    energy, s, _ = tank.GetOutputPort("tank").Eval(ctx)
    assert s == 1.0 and energy == pytest.approx(10.0, rel=1e-9)
