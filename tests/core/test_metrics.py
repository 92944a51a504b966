"""Metrics of Section 5.2 against hand-computable signals."""

import math

import numpy as np
import pytest

from kdhd_drake.core.metrics import (
    integral_absolute_error,
    max_abs,
    max_positive,
    settling_time,
    table3_metrics,
    total_effort,
)
from kdhd_drake.core.paper import CLAIMS, TABLE3
from kdhd_drake.core.table3 import kdhd_vs_kd


def test_total_effort_of_held_constant_and_ramp():
    t = np.linspace(0.0, 2.0, 401)
    tau = np.column_stack([np.full_like(t, 3.0), np.full_like(t, -4.0), np.zeros_like(t)])
    # sum_i int tau_i^2 dt = (9 + 16) * 2
    assert total_effort(t, tau) == pytest.approx(50.0, rel=1e-12)
    # A ramp tau = t, trapezoidal: int_0^2 t^2 dt = 8/3 (to O(dt^2)).
    assert total_effort(t, t[:, None], held=False) == pytest.approx(8 / 3, rel=1e-4)


def test_iae_and_max_of_decaying_exponential():
    t = np.linspace(0.0, 5.0, 5001)
    e = 0.01 * np.exp(-t / 0.2)
    # int_0^inf 0.01 e^(-t/0.2) dt = 0.002 (the tail beyond 5 s is e^-25).
    assert integral_absolute_error(t, e[:, None])[0] == pytest.approx(0.002, rel=1e-5)
    assert max_abs(-e[:, None])[0] == pytest.approx(0.01)
    assert max_positive(np.column_stack([e, -e]))[1] == pytest.approx(0.0, abs=1e-12)


def test_settling_time_of_decaying_exponential():
    # |e| = 0.01 exp(-(t - 1)/0.2) after t = 1 s enters a 2 mm band at 1 + 0.2 ln 5.
    t = np.arange(0.0, 4.0 + 1e-12, 0.005)
    e = np.where(t >= 1.0, 0.01 * np.exp(-(t - 1.0) / 0.2), 0.05)
    ts = settling_time(t, e[:, None], band=0.002, t_from=1.0)[0]
    assert ts == pytest.approx(0.2 * math.log(5), abs=2e-4)  # linear interpolation between samples


def test_table3_metrics_of_an_ideal_tracker_are_zero_errors():
    t = np.arange(0.0, 7.0 + 1e-12, 0.005)
    xd = np.column_stack([np.interp(t, [0, 0.5, 3.5, 4.0, 7.0], [0, 0.1, 0.1, 0, 0])] * 3)
    m = table3_metrics(t, xd, xd, np.ones((len(t), 3)), 0.5, 3.0)
    assert m["iae_x_mm_s"] == 0 and m["emax_z_mm"] == 0 and m["ts_y_s"] == 0
    assert m["E_tot_N2s"] == pytest.approx(3 * 7.0)


def test_averaged_claims_recomputed_from_the_papers_table_match_its_text():
    ours = kdhd_vs_kd(TABLE3)
    for group, printed in CLAIMS.items():
        assert ours[group] == pytest.approx(printed, abs=0.05), group
