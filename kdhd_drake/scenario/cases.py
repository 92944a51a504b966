"""The paper's case studies (Section 5), from the shipped YAML files: ``scenarios/case_a.yaml``,
``case_b.yaml``, ``case_c.yaml`` are the one definition; these functions load them and change
only what a variant changes (a parameter left ``None`` keeps the file's value)."""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path
from typing import Optional

from .files import load_scenario, with_changes
from .schema import Scenario

# Case C's force: the discussion fits (100, 0, 100) N, the text prints (0, 100, 100) N (docs/paper.md).
CASE_C_FORCES = {"discussion": [100.0, 0.0, 100.0], "text": [0.0, 100.0, 100.0]}


def shipped_scenario_path(name: str) -> Path:
    """The installed file of a shipped scenario (``"case_a"`` or ``"case_a.yaml"``)."""
    return Path(str(files("kdhd_drake.scenarios"))) / (name if name.endswith(".yaml") else f"{name}.yaml")


def shipped_scenario(name: str) -> Scenario:
    return load_scenario(shipped_scenario_path(name))


# The arm scenarios as they were before they took a Franka's 1 kHz (issue #45), for the studies and
# tests made in that setting: each line of the shipped file that the retune changed, as it was, and
# whether every arm scenario has it (k_R was halved in arm_force_slide alone).
_ARM_AT_5_MS = ((r"(?m)^  Ts: 0\.001.*$", "  Ts: 0.005", True), (r"(?m)^  n: 50 .*$", "  n: 10", True),
                (r"(?m)^  auto_mass: true.*$", "  mass: 4.0\n  inertia_R: [0.15, 0.15, 0.01]", True),
                (r"(?m)^  reflected_inertia: .*\n", "", True), (r"(?m)^actuators: \{slew_rate_limit: .*\n", "", True),
                (r"(?m)^  k_R: \[30\.0, 30\.0, 10\.0\].*$", "  k_R: [60.0, 60.0, 20.0]", False))


def arm_at_5_ms_text(name: str) -> str:
    """The YAML of the shipped arm scenario ``name`` (``arm_pose_step``, ...) as it was before the
    arm scenarios took a Franka's 1 kHz: Ts = 5 ms, n = 10, the guessed tuning masses (4 kg;
    0.15, 0.15, 0.01 kg m^2), the links' inertia alone, no rate limit, k_R = (60, 60, 20) N m/rad."""
    import re

    text = shipped_scenario_path(name).read_text()
    for pattern, line, everywhere in _ARM_AT_5_MS:
        text, count = re.subn(pattern, line, text)
        if count > 1 or (everywhere and count == 0):
            raise ValueError(f"{name}: {pattern} matches {count} lines (expected {'one' if everywhere else 'one or none'})")
    return text


def arm_at_5_ms(name: str, changes: Optional[dict] = None) -> Scenario:
    """:func:`arm_at_5_ms_text` as a scenario, with ``changes``."""
    from .files import load_scenario_text

    return with_changes(load_scenario_text(arm_at_5_ms_text(name), f"{name} at 5 ms"), changes or {})


def _changes(**by_path) -> dict:
    return {path.replace("__", "."): v for path, v in by_path.items() if v is not None}


def case_a(comparison: Optional[str] = None, law: Optional[str] = None, t_ramp: Optional[float] = None,
           k: Optional[float] = None, *, t_stop=None, leg_inertia=None, n=None, actuation_delay_samples=None,
           time_step=None) -> Scenario:
    """Case study A: four-phase trapezoidal reference, isotropic stiffness k [N/m], no force."""
    s = with_changes(shipped_scenario("case_a"), _changes(
        controller__comparison=comparison, controller__law=law, trajectory__t_ramp=t_ramp,
        controller__k_P=None if k is None else [k, k, k], trajectory__t_stop=t_stop, robot__leg_inertia=leg_inertia,
        controller__n=n, controller__actuation_delay_samples=actuation_delay_samples,
        plant_config__time_step=time_step))
    c = s.controller
    s.name = f"case_a_k{c.k_P[0]:g}_{c.comparison}_{c.law}_ramp{s.trajectory.t_ramp:g}"
    return s


def case_b(law: Optional[str] = None, comparison: Optional[str] = None, gravity: Optional[bool] = None) -> Scenario:
    """Case study B: constant reference, k = (2e4, 2e4, 1e3) N/m in W, F = (100, 100, 100) N."""
    s = with_changes(shipped_scenario("case_b"), _changes(controller__law=law, controller__comparison=comparison,
                                                           gravity=gravity))
    s.name = f"case_b_{s.controller.law}"
    return s


def case_c(law: Optional[str] = None, force: str = "discussion", comparison: Optional[str] = None) -> Scenario:
    """Case study C: P rotated 45° about z (eq. 25), k_P = (1e3, 2e4, 2e4) N/m, step force.

    ``force``: "discussion" for F = (100, 0, 100) N (fits the paper's discussion; the file's), "text"
    for the F = (0, 100, 100) N printed in the text.
    """
    s = with_changes(shipped_scenario("case_c"), _changes(controller__law=law, controller__comparison=comparison,
                                                           wrench__force_W=list(CASE_C_FORCES[force])))
    s.name = f"case_c_{force}_{s.controller.law}"
    return s
