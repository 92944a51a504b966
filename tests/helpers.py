"""Measurements shared by several test modules (on sys.path through conftest.py)."""

import hashlib
import math
import os
import shutil
from pathlib import Path

import numpy as np
import pytest

from kdhd_drake.robots.puu3 import set_platform_position
from kdhd_drake.scenario import cases
from kdhd_drake.scenario.diagram import build_diagram
from kdhd_drake.scenario.run import make_simulator

EXPECTED = Path(__file__).parent / "expected"  # reproduce's tables as published (the tested set of constraints.txt)


def signals_digest(sig) -> str:
    """A hash of every logged signal of a run, bit for bit."""
    return hashlib.sha256(np.ascontiguousarray(sig.columns()[1]).tobytes()).hexdigest()


def first_motion_time(changes: dict):
    """When the first effort acts on the plant [s]: case A (KD) with ``changes``, started 1 cm below
    its reference (a step error at t = 0), advanced one plant step (for a continuous plant, a 0.1 ms
    probe) at a time until the robot moves beyond round-off. None if not within 200 steps."""
    s = cases.with_changes(cases.case_a("I", "KD", 0.5), dict(changes, duration=0.05))
    h = build_diagram(s)
    sim = make_simulator(h)  # the scenario's SimulatorConfig (CENIC for the continuous plant)
    plant_ctx = h.robot.plant.GetMyMutableContextFromRoot(sim.get_mutable_context())
    set_platform_position(h.robot, plant_ctx, np.array(s.trajectory.start_W) + [0.0, 0.0, -0.01])
    sim.Initialize()
    dt = s.plant_config.time_step or 1e-4
    for step in range(1, 200):
        sim.AdvanceTo(step * dt)
        if np.max(np.abs(h.robot.plant.GetVelocities(plant_ctx))) > 1e-6:
            return (step - 1) * dt  # the effort acted during the step (or probe interval) that ended here
    return None


def skip_or_fail(reason: str):
    """Skip, saying why; under CI (``CI`` set, as .ci/run runs) fail instead, so that a missing
    browser or package cannot turn a check green by not running it."""
    if os.environ.get("CI"):
        pytest.fail(f"{reason}, and CI must run this test")
    pytest.skip(reason)


def require_module(name: str):
    """The module ``name``, or :func:`skip_or_fail` if it cannot be imported."""
    import importlib

    try:
        return importlib.import_module(name)
    except ImportError as err:
        skip_or_fail(f"{name} is not installed ({err}); it is in the test extra")


def chromium() -> str:
    """The path of a headless Chromium, or :func:`skip_or_fail` (Debian's ``chromium``; .ci/run installs it)."""
    exe = shutil.which("chromium") or shutil.which("chromium-browser") or shutil.which("google-chrome")
    if exe is None:
        skip_or_fail("no Chromium on this machine (Debian package `chromium`; .ci/run installs it)")
    return exe


def meshcat_commands(html: str) -> list[dict]:
    """The Meshcat commands a static recording replays (msgpack, base64 in the page)."""
    import base64
    import re

    import msgpack

    return [msgpack.unpackb(base64.b64decode(b), raw=False, strict_map_key=False)
            for b in re.findall(r'data:application/octet-binary;base64,([A-Za-z0-9+/=]+)"', html)]


C45 = 2 ** -0.5
# The case studies' principal stiffnesses and frames (Sections 5.3, 5.4; comparison II, m = 5 kg).
CASE_GAINS = {"B": ([2e4, 2e4, 1e3], np.eye(3)), "C": ([1e3, 2e4, 2e4], np.array([[C45, C45, 0], [-C45, C45, 0], [0, 0, 1]]))}


def static_displacement_by_hand(law, k_P, R_WP, F, n=10, Ts=0.005, m=5.0, psi=1.4266):
    """x - x_d at rest under F, from the gains on their own: K^-1 F for KD and KDHDc, and
    (K + W_1/2(n)/Ts^1/2 HD)^-1 F for KDHD (Section 2: the truncated filter's value for a constant)."""
    import math

    from kdhd_drake.core.fractional import gl_weight_sum
    from kdhd_drake.core.impedance import half_damping_from_psi, principal_to_world

    K = principal_to_world(k_P, R_WP)
    if law == "KDHD":
        HD = principal_to_world(half_damping_from_psi(np.asarray(k_P), m, psi), R_WP)
        K = K + gl_weight_sum(0.5, n) / math.sqrt(Ts) * HD
    return np.linalg.solve(K, F)


def set_top_level(text: str, key: str, value) -> str:
    """A scenario's YAML text with the top-level ``key`` set to ``value``: its line replaced, or
    one added (a key written twice is refused by the loader)."""
    import re

    line = f"{key}: {value}"
    new, count = re.subn(rf"(?m)^{re.escape(key)}:.*$", line, text)
    return new if count else text.rstrip("\n") + f"\n{line}\n"


def with_blocks(text: str, extra: str) -> str:
    """A scenario's YAML text with the top-level blocks of ``extra`` (YAML text, e.g.
    ``controller: {...}``) in place of its own: each key's block (its line and the indented or
    blank lines under it) removed, then ``extra`` appended. (A key written twice is refused by the
    loader: YAML would keep the last silently.)"""
    import re

    keys = set(re.findall(r"(?m)^([A-Za-z_][\w]*):", extra))
    out, skipping = [], False
    for line in text.splitlines():
        m = re.match(r"^([A-Za-z_][\w]*):", line)
        if m:
            skipping = m.group(1) in keys
        elif line and not line[0].isspace() and not line.startswith("#"):
            skipping = False
        if not skipping:
            out.append(line)
    return "\n".join(out).rstrip("\n") + "\n" + extra.rstrip("\n") + "\n"


def puu3_as_closed_chain() -> str:
    """The 3-PUU written as a !ClosedChain from its own model (models/3puu.sdf, a tree written open:
    every joint at 0) and the closures robots/puu3.py adds (legs 2 and 3 on the platform: a ball at
    A_i and a distance that keeps the upper joint's axes perpendicular), from its geometry."""
    from kdhd_drake.core.puu3_kinematics import DEFAULT_GEOMETRY as g
    from kdhd_drake.robots.puu3_model import PERPENDICULARITY_ARM as L

    rows = []
    for i in (1, 2):
        a, b = (g.r * g.u[i]).tolist(), (g.r * g.u[i] + L * g.t[i]).tolist()
        rows.append(f"    - !Ball {{body_A: leg_{i + 1}, p_A: [0.0, 0.0, {g.l!r}], body_B: platform, p_B: [{a[0]!r}, {a[1]!r}, {a[2]!r}]}}")
        rows.append(f"    - !Distance {{body_A: leg_{i + 1}, p_A: [0.0, {L!r}, {g.l!r}], body_B: platform, "
                    f"p_B: [{b[0]!r}, {b[1]!r}, {b[2]!r}], length: {math.sqrt(2.0) * L!r}}}")
    return ("robot: !ClosedChain\n  model: 3puu.sdf\n  end_effector_frame: platform\n  coordinates: translation\n"
            "  keeps_orientation: true\n  closures:\n" + "\n".join(rows) + "\n")


def stewart_as_closed_chain() -> str:
    """The Gough–Stewart platform written as a !ClosedChain from its own model (models/stewart.sdf,
    the reference design) and the six ball constraints robots/stewart.py adds (each rod's end on
    the platform at b_i), in pose coordinates."""
    from kdhd_drake.core.stewart_kinematics import DEFAULT_GEOMETRY as g

    rows = [f"    - !Ball {{body_A: rod_{i + 1}, p_A: [0.0, 0.0, 0.0], body_B: platform, p_B: {[float(v) for v in g.b[i]]}}}"
            for i in range(6)]
    return ("robot: !ClosedChain\n  model: stewart.sdf\n  end_effector_frame: platform\n  coordinates: pose\n"
            "  keeps_orientation: false\n  closures:\n" + "\n".join(rows) + "\n")
