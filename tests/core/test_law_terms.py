"""Each law's one declaration (core.impedance.LAW_TERMS) gives the paper's arithmetic: the wrench of
eqs. 6, 10 and 24 and the static stiffness written out by hand here, the W_1/2(n) of the truncated
GL sum from its closed form."""

import math

import numpy as np
import pytest

from kdhd_drake.core.errors import ConfigError
from kdhd_drake.core.impedance import LAW_TERMS, LAWS, ImpedanceGains, impedance_wrench, law_terms

N, TS = 10, 0.005
H1 = math.gamma(N + 0.5) / (math.gamma(0.5) * math.gamma(N + 1)) / math.sqrt(TS)  # W_1/2(n) / Ts^1/2


@pytest.mark.parametrize("law", LAWS)
def test_each_declared_law_is_the_papers_equation(law):
    rng = np.random.default_rng(LAWS.index(law))
    A = rng.normal(size=(3, 3))
    K, D, HD = A @ A.T + 3 * np.eye(3), np.diag([40.0, 30.0, 20.0]), np.diag([2.0, 3.0, 4.0])
    e, e_dot, e_frac = rng.normal(size=3), rng.normal(size=3), rng.normal(size=3)
    g = ImpedanceGains(law, K, D, HD, 0.5, N, TS)
    by_hand = {"KD": K @ e + D @ e_dot,  # eq. 6
               "KDHD": K @ e + D @ e_dot + HD @ e_frac,  # eq. 10
               "KDHDc": (K - H1 * HD) @ e + D @ e_dot + HD @ e_frac}[law]  # eq. 24
    np.testing.assert_allclose(impedance_wrench(g, e, e_dot, e_frac), by_hand, rtol=1e-12)
    static = {"KD": K, "KDHD": K + H1 * HD, "KDHDc": K}[law]
    np.testing.assert_allclose(g.static_stiffness, static, rtol=1e-12)


def test_the_laws_and_their_colours_are_read_from_the_declarations():
    from kdhd_drake.app.plotting import law_colour

    assert LAWS == ["KD", "KDHD", "KDHDc"] == [t.name for t in LAW_TERMS]
    colours = [law_colour(law) for law in LAWS]
    assert colours == [t.colour for t in LAW_TERMS] and len(set(colours)) == len(LAWS) and law_colour("measured") is None
    with pytest.raises(ConfigError, match="law"):
        law_terms("KDD")
