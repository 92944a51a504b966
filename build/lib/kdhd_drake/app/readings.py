"""Readings of how the paper's Table 3 was computed: what the paper does not say, as data.

Each :class:`Reading` turns a Table 3 row (comparison, law, t_ramp) into a case A scenario; the
sensitivity table of ``report.md`` runs all of them.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..scenario import cases


@dataclass(frozen=True)
class Reading:
    """One reading of how the paper's Table 3 was computed."""

    key: str
    label: str
    leg_inertia: str = "thin_rod"
    n_kdhd: int = 10  # eq. 2 memory n: n + 1 terms
    delay_kd_fast: int = 0  # extra actuation delay [samples] in the KD rows with t_ramp = 0.5 s
    delay_other: int = 0  # extra actuation delay [samples] in every other row
    tau1_kdhd: str = "max_abs"  # tau_1 column of the KDHD rows: "max_abs" or "max_positive"

    def scenario(self, comparison, law, t_ramp, k=1e3):
        fast_kd = law == "KD" and t_ramp == 0.5
        return cases.case_a(comparison, law, t_ramp, k, leg_inertia=self.leg_inertia,
                            n=self.n_kdhd if law != "KD" else 10,  # n does not enter KD
                            actuation_delay_samples=self.delay_kd_fast if fast_kd else self.delay_other)


AS_WRITTEN = Reading("as_written", "paper as written: thin-rod legs, n = 10 (11 terms), largest abs(tau_i), no extra delay")
BEST = Reading("best", "best-supported: point-mass legs, n = 9 (10 terms), KDHD tau_1 = largest positive, "
                       "one extra sample of delay in the KD t_ramp = 0.5 s rows", "point_mass", 9, 1, 0, "max_positive")
SENSITIVITY = [
    AS_WRITTEN,
    Reading("point_mass", "as written + legs as point masses at mid-length", leg_inertia="point_mass"),
    Reading("n9", "as written + n = 9 (10 terms) in KDHD", n_kdhd=9),
    Reading("tau1_pos", "as written + KDHD tau_1 column = largest positive tau_1", tau1_kdhd="max_positive"),
    Reading("delay_all", "as written + one extra sample of actuation delay in every row", delay_kd_fast=1, delay_other=1),
    Reading("delay_kd_fast", "as written + one extra sample of delay in the KD t_ramp = 0.5 s rows only", delay_kd_fast=1),
    BEST,
]
