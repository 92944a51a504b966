"""The paper's case studies as Scenario data (Section 5). ``scenarios/*.yaml`` hold the same data
for ``kdhd-drake run`` (tests/test_scenarios.py checks that they agree)."""

from __future__ import annotations

import dataclasses

from .plant import PlantConfig
from .scenario import ControllerConfig, Scenario, TrajectoryConfig, WrenchConfig

START_W = [0.0, 0.0, -0.35]  # (0, 0, z_d,in) [m]; z_d,in does not influence the results (Section 5.2)
CASE_C_FORCES = {"discussion": [100.0, 0.0, 100.0], "text": [0.0, 100.0, 100.0]}


def case_a(comparison="I", law="KDHD", t_ramp=0.5, k=1e3, *, t_stop=3.0, leg_inertia="thin_rod", n=10,
           actuation_delay_samples=0, time_step=0.001) -> Scenario:
    """Case study A: four-phase trapezoidal reference, isotropic stiffness k [N/m], no force."""
    return Scenario(
        name=f"case_a_k{k:g}_{comparison}_{law}_ramp{t_ramp:g}",
        plant=PlantConfig(time_step=time_step, leg_inertia=leg_inertia),
        controller=ControllerConfig(law=law, k_P=[k, k, k], comparison=comparison, n=n,
                                    actuation_delay_samples=actuation_delay_samples),
        trajectory=TrajectoryConfig(kind="trapezoid", start_W=list(START_W), displacement_W=[0.1, 0.1, 0.1],
                                    t_ramp=t_ramp, t_stop=t_stop))


def case_b(law="KDHDc", comparison="II", gravity=False) -> Scenario:
    """Case study B: constant reference, k = (2e4, 2e4, 1e3) N/m in W, F = (100, 100, 100) N."""
    return Scenario(
        name=f"case_b_{law}",
        plant=PlantConfig(gravity=gravity),
        controller=ControllerConfig(law=law, k_P=[2e4, 2e4, 1e3], comparison=comparison),
        trajectory=TrajectoryConfig(kind="constant", start_W=list(START_W)),
        wrench=WrenchConfig(force_W=[100.0, 100.0, 100.0]), duration=3.0)


def case_c(law="KDHDc", force="discussion", comparison="II") -> Scenario:
    """Case study C: P rotated 45° about z (eq. 25), k_P = (1e3, 2e4, 2e4) N/m, step force.

    ``force``: "discussion" for F = (100, 0, 100) N (fits the paper's discussion), "text" for the
    F = (0, 100, 100) N printed in the text.
    """
    return Scenario(
        name=f"case_c_{force}_{law}",
        controller=ControllerConfig(law=law, k_P=[1e3, 2e4, 2e4], principal_rotation_z_deg=45.0,
                                    comparison=comparison),
        trajectory=TrajectoryConfig(kind="constant", start_W=list(START_W)),
        wrench=WrenchConfig(force_W=list(CASE_C_FORCES[force])), duration=3.0)


def with_changes(scenario: Scenario, **changes) -> Scenario:
    """Copy of ``scenario`` with dotted-path fields changed, e.g. ``controller__law="KD"``."""
    groups: dict = {}
    top = {}
    for key, value in changes.items():
        if "__" in key:
            g, f = key.split("__", 1)
            groups.setdefault(g, {})[f] = value
        else:
            top[key] = value
    for g, fields in groups.items():
        top[g] = dataclasses.replace(getattr(scenario, g), **fields)
    return dataclasses.replace(scenario, **top)
