"""The sampled loop with a delay between a sample and its effort (core.linear_analysis.closed_loop's
``delay``) and its delay margin, against closed forms of a one-mass loop under a sampled PD:

* a whole number D of samples of delay multiplies the loop transfer by z^-D, so the loop is stable
  for D samples exactly while D Ts is below the phase margin over the crossover frequency,
  phi / w_c, both read off the loop transfer L(z) = C(z) G(z) written by hand (G the held double
  integrator's z-transform, not the state-space model under test);
* the characteristic polynomial of one sample of delay, written by hand, has the eigenvalues of
  the delayed state matrix;
* a delay inside a sample splits the held force as the modified z-transform says (the position
  and velocity a force held from s to Ts gives, integrated by hand);
* a discrete plant stepped at h (semi-implicit Euler) against the same steps taken by hand."""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from kdhd_drake.core.linear_analysis import closed_loop, delay_margin, split_held_force_gains

M, TS = 2.0, 0.001


def pd(k, d):
    """(Ac, Bc, Cc, Dc) of f_k = k e_k + d (e_k - e_(k-1))/Ts (one coordinate): a state e_(k-1)."""
    return (np.zeros((1, 1)), np.ones((1, 1)), np.array([[-d / TS]]), np.array([[k + d / TS]]))


def loop_transfer(k, d, w):
    """L(e^(j w Ts)) = C(z) G(z), G(z) = Ts^2 (z + 1) / (2 m (z - 1)^2) (the ZOH of 1/(m s^2))."""
    z = np.exp(1j * w * TS)
    return (k + d * (1 - 1 / z) / TS) * TS**2 * (z + 1) / (2 * M * (z - 1) ** 2)


def phase_margin_delay(k, d):
    """phi / w_c: the largest delay the loop's phase margin leaves (one gain crossover)."""
    wc = brentq(lambda w: abs(loop_transfer(k, d, w)) - 1.0, 1e-3, 0.99 * math.pi / TS)
    phi = math.pi + np.angle(loop_transfer(k, d, wc))
    return phi / wc


@pytest.mark.parametrize("k, d", [(2e4, 150.0), (5e4, 200.0), (1e5, 500.0)])
def test_whole_sample_delays_against_the_phase_margin(k, d):
    limit = phase_margin_delay(k, d)
    D = int(limit / TS)
    assert 0 < D < 40 and abs(limit / TS - D) > 0.05  # (not on the edge: the test reads both sides)
    assert closed_loop(np.array([[M]]), pd(k, d), TS, delay=D * TS).stable
    assert not closed_loop(np.array([[M]]), pd(k, d), TS, delay=(D + 1) * TS).stable
    margin = delay_margin(np.array([[M]]), pd(k, d), TS)
    assert D * TS <= margin < (D + 1) * TS


def test_one_sample_of_delay_against_its_characteristic_polynomial():
    """x_(k+1) = 2 x_k - x_(k-1) + a (f_(k-1) + f_(k-2)), a = Ts^2/(2m) (the ZOH double integrator
    as a difference equation), f_k = (k + d/Ts) (-x_k) + d/Ts x_(k-1): with f delayed a sample,
    z^2 (z - 1)^2 + a (z + 1)((k + d/Ts) z - d/Ts) = 0 (times z^0: the poles of z^-1 L)."""
    k, d = 3e4, 120.0
    a = TS**2 / (2 * M)
    poly = np.polymul(np.polymul([1, 0, 0], [1, -2, 1]), [1]) + np.concatenate(
        [[0, 0], a * np.polymul([1, 1], [k + d / TS, -d / TS])])
    expected = np.sort_complex(np.roots(poly))
    A = closed_loop(np.array([[M]]), pd(k, d), TS, delay=TS).A
    got = np.sort_complex(np.linalg.eigvals(A))
    # (the model's extra states are the controller's e_(k-1), which adds no pole of its own here)
    nonzero = got[np.abs(got) > 1e-9]
    assert len(nonzero) == 4
    assert np.allclose(np.sort_complex(nonzero), expected[np.abs(expected) > 1e-9], atol=1e-9)


def test_a_delay_inside_a_sample_splits_the_held_force_as_integrated_by_hand():
    s = 0.3 * TS
    (ao, bo), (an, bn) = split_held_force_gains(TS, 0.0, s)
    # a unit force from 0 to s: v = s, x = s^2/2 + s (Ts - s); from s to Ts: v = Ts - s, x = (Ts - s)^2/2
    assert (ao, bo) == pytest.approx((s * s / 2 + s * (TS - s), s), rel=1e-12)
    assert (an, bn) == pytest.approx(((TS - s) ** 2 / 2, TS - s), rel=1e-12)
    # a discrete plant, 5 steps of h: x += h v+, v+ = v + h f; steps 0, 1 start before s = 0.3 Ts (1.5 h)
    h = TS / 5
    x = v = 0.0
    for j in range(5):
        v += h * (1.0 if j < 2 else 0.0)
        x += h * v
    (ao, bo), _ = split_held_force_gains(TS, h, s)
    assert (ao, bo) == pytest.approx((x, v), rel=1e-12)


def test_the_margin_of_a_continuous_plant_is_bisected_inside_a_sample():
    """Bisected inside a sample; and a stiffer loop (higher crossover) tolerates less delay."""
    soft = delay_margin(np.array([[M]]), pd(2e4, 150.0), TS)
    stiff = delay_margin(np.array([[M]]), pd(1e5, 500.0), TS)
    assert stiff < soft
    assert closed_loop(np.array([[M]]), pd(2e4, 150.0), TS, delay=soft * 0.999).stable
    assert not closed_loop(np.array([[M]]), pd(2e4, 150.0), TS, delay=soft + 2e-6).stable
    # an unstable loop without delay has no margin
    assert delay_margin(np.array([[M]]), pd(2e4, 2.0 * M / TS * 1.2), TS) == 0.0
