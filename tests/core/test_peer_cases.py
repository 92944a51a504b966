"""The fractional operators against the cases two peers publish with their own tests, run on our
five discretisations (each as the controller runs it: a streaming filter, sample by sample):

* differint's (tests/test.py): the Grünwald–Letnikov and Riemann–Liouville half-derivative of
  sqrt(x) on [0, 1] at x = 1 is sqrt(pi)/2 (GL over 512 points to 1e-4; GLpoint over 1024 points to
  1e-3), and of x^2 - 1 at x = 1 is 0.94031597258 (GLpoint, 1e-3);
* pycaputo's (tests/test_diff_grunwald_letnikov.py): the experimental order of convergence of
  Grünwald–Letnikov on cos(3.5 x) over [0, 1], 16 to 1024 points, relative l2 error against the
  exact derivative (pycaputo.special.cos_derivative): order 1 within +-0.5 for alpha 0.1 to 0.9.

Where each applies: the long-memory GL (``gl_long``, the memory as long as the run) is the peers'
GL, and must meet their published tolerances and order, and agree with the peers' own numbers to
round-off. The truncated GL (n = 10 terms, the paper's), Oustaloup's band-limited approximation and
the two CFEs approximate s^alpha over a band or a short memory, not the operator on [0, x]: the
cases give their error (docs/orders.md's table), asserted only to be what the design says (finite
memory: far from the operator at the end of a long interval). pycaputo's shifted GL (order 2) is
not one of ours, and the case does not apply.

The error of the controller's form: the filters act on the error with its history started at the
first sample (a signal constant before t = 0), which is GL's form of the Caputo derivative, f -
f(0) differentiated; pycaputo's reference is the Riemann–Liouville derivative, whose part from f(0)
(f(0) x^-alpha / Gamma(1 - alpha), singular at 0) is taken off for the Caputo form.
"""

import math

import numpy as np
import pytest
from helpers import require_module

from kdhd_drake.core.discretizations import KINDS, make_filter

SQRT_PI_2 = 0.88622692545275794  # differint's sqrtpi2: D^1/2 sqrt(x) = Gamma(3/2) at x = 1
POLY_AT_1 = 0.94031597258  # differint's truevaluepoly: D^1/2 (x^2 - 1) at x = 1
PYCAPUTO_RESOLUTIONS = [16, 32, 64, 128, 256, 512, 768, 1024]


def streamed(kind, alpha, samples, Ts):
    """Our filter ``kind`` run sample by sample over ``samples`` (zero before the first: the
    history started at zeros), its estimate at every sample; GL's memory as long as the run."""
    f = make_filter(kind, alpha, Ts, n=len(samples) if kind == "gl_long" else 10, history_start="zeros",
                    band_rad_s=(0.1, min(300.0, 0.5 * math.pi / Ts)))  # (Oustaloup's: the default band, below half Nyquist)
    state, out = f.initial_state(np.zeros(1)), []
    for v in samples:
        state, estimate = f.step(state, np.array([v]))
        out.append(float(np.ravel(estimate)[0]))
    return np.array(out)


def differint_cases(kind):
    """|error| of each differint case on ``kind``, with the peer's own value beside ours."""
    differint = require_module("differint.differint")
    out = {}
    for name, f, exact, N, peer in (
            ("GL sqrt(x), 512 points", np.sqrt, SQRT_PI_2, 512, lambda: differint.GL(0.5, np.sqrt, 0.0, 1.0, 512)[-1]),
            ("RL sqrt(x), 512 points", np.sqrt, SQRT_PI_2, 512, lambda: differint.RL(0.5, np.sqrt, 0.0, 1.0, 512)[-1]),
            ("GLpoint x^2 - 1, 1024 points", lambda x: x**2 - 1, POLY_AT_1, 1024,
             lambda: differint.GLpoint(0.5, lambda x: x**2 - 1, 0.0, 1.0, 1024))):
        x = np.linspace(0.0, 1.0, N)
        ours = streamed(kind, 0.5, f(x), x[1] - x[0])[-1]
        out[name] = (abs(ours - exact), abs(ours - peer()))
    return out


def caputo_reference(alpha, x):
    """D^alpha cos(3.5 x) on [0, x] in Caputo's form: pycaputo's exact Riemann–Liouville derivative
    less f(0) x^-alpha / Gamma(1 - alpha)."""
    special = require_module("pycaputo.special")
    derivatives = require_module("pycaputo.derivatives")
    d = derivatives.GrunwaldLetnikovDerivative(alpha=alpha, side=derivatives.Side.Left)
    with np.errstate(divide="ignore", invalid="ignore"):
        ref = special.cos_derivative(d, x, t0=x[0], omega=3.5)
    return ref[1:] - x[1:] ** (-alpha) / math.gamma(1.0 - alpha)


def pycaputo_eoc(kind, alpha):
    """(estimated order, error at 1024 points, our estimate against pycaputo's GrunwaldLetnikov on
    f - f(0) at 1024 points): the order fitted by least squares to log e against log h, as
    pycaputo's EOCRecorder does."""
    require_module("pycaputo")
    from pycaputo.differentiation import diff
    from pycaputo.differentiation import grunwald_letnikov as gl
    from pycaputo.grid import make_uniform_points

    hs, errors = [], []
    for n in PYCAPUTO_RESOLUTIONS:
        p = make_uniform_points(n, a=0.0, b=1.0)
        ref = caputo_reference(alpha, p.x)
        ours = streamed(kind, alpha, np.cos(3.5 * p.x) - 1.0, p.dx[0])[1:]
        hs.append(float(p.dx[0]))
        errors.append(float(np.linalg.norm(ours - ref) / np.linalg.norm(ref)))
    peer = diff(gl.GrunwaldLetnikov(alpha=alpha), lambda x: np.cos(3.5 * x) - 1.0, p)[1:]
    order = float(np.polyfit(np.log(hs), np.log(errors), 1)[0])
    return order, errors[-1], float(np.linalg.norm(ours - peer) / np.linalg.norm(peer))


def test_differints_published_cases_on_the_long_memory_gl_within_its_tolerances_and_its_own_numbers():
    cases = differint_cases("gl_long")
    tolerance = {"GL sqrt(x), 512 points": 1e-4, "RL sqrt(x), 512 points": 1e-4, "GLpoint x^2 - 1, 1024 points": 1e-3}
    for name, (error, against_peer) in cases.items():
        assert error <= tolerance[name], (name, error)
    # differint's GL is the same sum: ours equals it to round-off; its RL (another quadrature) and
    # GLpoint (another grid of the same interval) are as close as their published tolerances allow.
    assert cases["GL sqrt(x), 512 points"][1] < 1e-12
    assert cases["RL sqrt(x), 512 points"][1] < 1e-4 and cases["GLpoint x^2 - 1, 1024 points"][1] < 1e-3


@pytest.mark.parametrize("alpha", [0.1, 0.25, 0.5, 0.75, 0.9])
def test_pycaputos_order_of_convergence_of_gl_is_one_on_the_long_memory_gl(alpha):
    order, error, against_peer = pycaputo_eoc("gl_long", alpha)
    assert 0.5 < order < 1.5, order  # pycaputo's own bound for its GrunwaldLetnikov (order 1)
    assert order == pytest.approx(1.0, abs=0.05)  # (what it is here)
    assert error < 2e-3 and against_peer < 1e-12  # (the same sum as the peer's: round-off apart)


@pytest.mark.parametrize("kind", [k for k in KINDS if k != "gl_long"])
def test_the_short_memory_and_band_limited_filters_are_not_the_operator_over_a_long_interval(kind):
    """Where the cases do not apply: n = 10 terms, or a band of 0.1 to 300 rad/s, against the
    half-derivative over [0, 1] sampled 511 times: off by more than the peers' tolerance (the table
    gives by how much), and a finer sampling makes it no better (no convergence)."""
    error = differint_cases(kind)["GL sqrt(x), 512 points"][0]
    assert error > 1e-3, error
    _, coarse, _ = pycaputo_eoc(kind, 0.5)
    order, fine, _ = pycaputo_eoc(kind, 0.5)
    assert order < 0.5, order


def conformance_rows():
    """docs/orders.md's table: per discretisation, the convergence order at alpha = 0.5 (pycaputo's
    case), the error at 1024 points, and the error of each differint case (its GL and RL cases are
    one value of ours: the same function and exact value). ``PYTHONPATH=tests python
    tests/core/test_peer_cases.py`` prints it."""
    rows = []
    for kind in KINDS:
        order, error, _ = pycaputo_eoc(kind, 0.5)
        d = differint_cases(kind)
        rows.append((kind, order, error, *(d[name][0] for name in d)))
    return rows


if __name__ == "__main__":  # prints the table of docs/orders.md
    print("| discretisation | order (pycaputo's case, alpha = 0.5) | l2 error at 1024 points "
          "| differint: D^1/2 sqrt(x) at 1 | D^1/2 (x^2 - 1) at 1 |")
    print("|---|---|---|---|---|")
    for kind, order, error, gl_sqrt, _, point_poly in conformance_rows():
        print(f"| `{kind}` | {order:.2f} | {error:.2e} | {gl_sqrt:.2e} | {point_poly:.2e} |")
