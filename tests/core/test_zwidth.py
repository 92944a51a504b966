"""The Z-width (the passive region of each law) against independent values: Colgate and Brown's
b > KT/2 + |B| for a sampled spring and damper, the delayed spring's K T (d + 1/2) derived from the
Dirichlet kernel, the fractional term's limit at alpha -> 1 (the backward difference), a direct
time-domain sweep of the streamed law at alpha = 1/2, and Drake simulations on either side of the
boundary with the observer's energy."""

import math

import numpy as np
import pytest

from kdhd_drake.core.discretizations import make_filter
from kdhd_drake.core.zwidth import SampledAxis, delayed_damping_needed, frequency_grid, spring_damper_bound, z_width

TS, B = 0.005, 50.0


def _axis(law, alpha=0.5, Ts=TS, kind="gl", n=10):
    w = frequency_grid(Ts)
    f = make_filter(kind, alpha, Ts, 1, n=n)
    return SampledAxis.of_filter(law, f, w), f


def _k_limit(axis, b, d, D=0.0, HD=0.0):
    """The largest K at which D lies in the passive interval (bisection on z_width)."""
    lo, hi = 1.0, 10.0 * b / axis.Ts
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        (_, a, c), = z_width(axis, [mid], b, d, D=D, HD=HD)
        lo, hi = (mid, hi) if (np.isfinite(a) and a <= D <= c) else (lo, mid)
    return lo


@pytest.mark.parametrize("Ts", [0.001, 0.005])
def test_kd_without_delay_is_colgate_and_browns_b_over_kt_2_plus_abs_b(Ts):
    axis, _ = _axis("KD", Ts=Ts)
    Ks = np.linspace(0.0, 2 * B / Ts * 0.98, 40)
    region = z_width(axis, Ks, B, 0)
    half = B - Ks * Ts / 2  # |D| < b - KT/2
    np.testing.assert_allclose(region[:, 2], half, rtol=0.01, atol=1e-6 * B)
    np.testing.assert_allclose(region[:, 1], -half, rtol=0.01, atol=1e-6 * B)
    assert all(spring_damper_bound(K, hi, Ts) == pytest.approx(B, rel=0.01) for K, _, hi in region)
    (_, lo, hi), = z_width(axis, [2 * B / Ts * 1.02], B, 0)
    assert math.isnan(lo) and math.isnan(hi)  # (past 2b/T no D is passive)


@pytest.mark.parametrize("d", [1, 2, 3])
def test_a_delayed_spring_needs_b_over_k_t_times_d_plus_one_half(d):
    """By hand: b(w) = (KT/2) (cos d wT - cos (d+1) wT)/(1 - cos wT) = (KT/2) sin((2d+1) wT/2)/sin(wT/2),
    the Dirichlet kernel, largest (2d + 1) as w -> 0: b > K T (d + 1/2); the limit on K at D = 0."""
    axis, _ = _axis("KD")
    assert _k_limit(axis, B, d) == pytest.approx(B / (TS * (d + 0.5)), rel=1e-3)
    th = np.linspace(0.01, math.pi, 300)
    kernel = (np.cos(d * th) - np.cos((d + 1) * th)) / (1 - np.cos(th))
    np.testing.assert_allclose(delayed_damping_needed(np.ones_like(th), th / TS, TS, d) * 2 / TS, kernel, rtol=1e-9)


def test_the_fractional_term_at_alpha_1_is_the_backward_difference_so_kdhd_tends_to_kd_with_d_equal_hd():
    """GL of order 1 has the weights (1, -1, 0, ...): H = (1 - z^-1)/T exactly, and KDHD's (K, HD)
    region at D = 0 is KD's (K, D) region; at alpha = 0.999 within 1%."""
    kd, _ = _axis("KD")
    Ks = np.linspace(0.0, 2 * B / TS * 0.95, 25)
    for alpha, tol in ((1.0, 1e-9), (0.999, 0.01)):
        kdhd, _ = _axis("KDHD", alpha=alpha)
        for d in (0, 1):
            a = z_width(kdhd, Ks, B, d, D=0.0, free="HD")
            b = z_width(kd, Ks, B, d)
            ok = np.isfinite(b[:, 1])
            np.testing.assert_allclose(a[ok, 1:], b[ok, 1:], rtol=tol, atol=tol * B)


def _swept_damping_needed(law, K, D, HD, alpha, d, omegas, cycles=40):
    """b(w) from the law streamed in the time domain (the core filter stepped sample by sample on a
    sampled cosine, the force's phasor fitted over whole cycles in steady state): an independent
    computation of C(e^(jwT)), against which the frequency response is checked."""
    f = make_filter("gl", alpha, TS, 1, n=10)
    K_eff = K - (f.dc_gain() * HD if law == "KDHDc" else 0.0)
    out = []
    for w in omegas:
        n = int(round(cycles * 2 * math.pi / (w * TS)))
        k = np.arange(n)
        x = np.cos(w * k * TS)
        state, e_prev, forces = f.initial_state(np.array([0.0])), 0.0, []
        for xk in x:
            state, frac = f.step(state, np.array([xk]))
            forces.append(K_eff * xk + D * (xk - e_prev) / TS + HD * float(np.ravel(frac)[0]))
            e_prev = xk
        forces = np.array(forces)
        forces = np.concatenate([np.zeros(d), forces[:n - d]])  # (d samples late)
        tail = k >= n // 2
        A = np.column_stack([np.cos(w * k[tail] * TS), np.sin(w * k[tail] * TS)])
        c, s = np.linalg.lstsq(A, forces[tail], rcond=None)[0]
        C = c - 1j * s  # f_k = Re{C e^(j w k T)} for x_k = Re{e^(j w k T)} (the delay inside it)
        th = w * TS
        out.append(TS / (2 * (1 - math.cos(th))) * np.real((1 - np.exp(-1j * th)) * C))
    return np.array(out)


@pytest.mark.parametrize("law", ["KDHD", "KDHDc"])
@pytest.mark.parametrize("d", [0, 1])
def test_at_alpha_one_half_the_boundary_is_the_time_domain_sweeps(law, d):
    axis, _ = _axis(law)
    K, HD = 2000.0, 40.0
    (_, lo, hi), = z_width(axis, [K], B, d, HD=HD)
    omegas = np.concatenate([np.linspace(2.0, 0.95 * math.pi / TS, 60)])
    for D in (hi, lo):
        swept = _swept_damping_needed(law, K, D, HD, 0.5, d, omegas)
        f = make_filter("gl", 0.5, TS, 1, n=10)
        at = SampledAxis.of_filter(law, f, omegas)
        base, per_unit = at.parts(K, D, HD, "D")
        analytic = delayed_damping_needed(base + D * per_unit, omegas, TS, d)
        np.testing.assert_allclose(swept, analytic, rtol=1e-6, atol=1e-6 * B)
        assert np.max(swept) <= B * (1 + 1e-3)  # (on the boundary: b(w) reaches b, never more)


@pytest.mark.slow
@pytest.mark.parametrize("law", ["KD", "KDHD", "KDHDc"])
def test_simulated_points_either_side_of_the_boundary_have_the_observers_sign(law):
    """A 5 kg mass with b = 50 N s/m under the law one cycle late (D = 0, HD = 5: the boundary in K
    set at low frequency, where a sinusoidal motion is the worst case), pushed by a cosine at 30
    rad/s for 40 periods: the energy into law and damper (the observer's sum on the port plus b's dissipation) is
    positive at 0.85 of the predicted largest K and negative at 1.15 of it."""
    from kdhd_drake.app.zwidth import simulated_energy

    HD = 0.0 if law == "KD" else 5.0
    axis, _ = _axis(law)
    K_star = _k_limit(axis, B, 1, HD=HD)
    assert K_star == pytest.approx(B / (1.5 * TS), rel=0.05)  # (near the delayed spring's: HD small)
    inside = simulated_energy(law, 0.85 * K_star, 0.0, HD, 0.5, TS, 1, B, 30.0, cycles=40)
    outside = simulated_energy(law, 1.15 * K_star, 0.0, HD, 0.5, TS, 1, B, 30.0, cycles=40)
    assert inside > 0 and outside < 0, (inside, outside)


def test_the_command_draws_each_law_and_says_whether_the_scenarios_gains_are_passive(tmp_path, capsys):
    """`kdhd-drake zwidth` on case A (KDHD, Ts = 5 ms): the figure, the CSV and the table; its
    verdict on the scenario's gains is the condition by hand: KD's D (from comparison I) exceeds
    b - KT/2 for b = 100, so KD is not passive; and a bad --b is refused naming it."""
    import csv

    from conftest import SCENARIOS

    from kdhd_drake.app.cli import main
    from kdhd_drake.scenario.files import load_scenario, with_changes
    from kdhd_drake.scenario.resolve import resolve

    assert main(["zwidth", str(SCENARIOS / "case_a.yaml"), "--out", str(tmp_path / "z"), "--b", "100", "--delays", "0", "1"]) == 0
    out = capsys.readouterr().out
    assert (tmp_path / "z" / "zwidth.png").stat().st_size > 0
    rows = list(csv.DictReader(open(tmp_path / "z" / "zwidth.csv")))
    assert {r["law"] for r in rows} == {"KD", "KDHD", "KDHDc"} and {r["delay_cycles"] for r in rows} == {"0", "1"}
    g = resolve(with_changes(load_scenario(SCENARIOS / "case_a.yaml"), {"controller.law": "KD"})).gains
    kd_passive = g.D[0, 0] < 100 - g.K[0, 0] * 0.005 / 2
    assert f"| KD | 0 | {'yes' if kd_passive else 'no'} |" in out and not kd_passive
    with pytest.raises(SystemExit) as exit_:
        main(["zwidth", str(SCENARIOS / "case_a.yaml"), "--out", str(tmp_path / "y"), "--b", "-1"])
    assert exit_.value.code == 2 and "--b" in capsys.readouterr().err
