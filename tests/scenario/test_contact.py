"""Impedance control in contact, through Drake's contact model, against values derived here."""

import math

import numpy as np
import pytest
from conftest import SCENARIOS

from kdhd_drake.app.cli import main
from kdhd_drake.core.contact_metrics import contact_metrics, normal_force
from kdhd_drake.core.errors import ConfigError
from kdhd_drake.core.fractional import gl_weight_sum
from kdhd_drake.core.impedance import half_damping_from_psi
from kdhd_drake.scenario.files import load_scenario, with_changes
from kdhd_drake.scenario.resolve import resolve
from kdhd_drake.scenario.run import simulate

TOOL_STIFFNESS = 1e9  # the tool's default point stiffness


def _wall_press(law, k_e, tilt_deg=0.0, k_P=(1e3, 2e3, 1.5e3), delta=0.02, gap=0.01, T=3.0):
    """The tool (a 20 mm sphere 30 mm below the platform) pressed ``delta`` past a frictionless wall
    whose normal n is z_W turned by ``tilt_deg`` about x_W; K's third principal axis is n."""
    th = math.radians(tilt_deg)
    n = np.array([0.0, -math.sin(th), math.cos(th)])
    R_WP = [[1.0, 0.0, 0.0], [0.0, math.cos(th), math.sin(th)], n.tolist()]  # rows: the P axes in W
    centre0 = np.array([0.0, 0.0, -0.38])  # the sphere's centre at the start
    wall_point = centre0 - (0.02 + gap) * n  # the surface, ``gap`` below the sphere
    x0 = centre0 - np.array([0.0, 0.0, -0.03])  # the platform origin (the tool is 30 mm below it)
    x1 = x0 - (gap + delta) * n
    s = load_scenario(SCENARIOS / "contact_press.yaml")
    return with_changes(s, {
        "controller.law": law, "controller.k_P": list(k_P), "controller.R_WP": R_WP, "duration": T,
        "trajectory.start_W": x0.tolist(), "trajectory.positions_W": [x0.tolist(), x1.tolist(), x1.tolist()],
        "trajectory.times": [0.0, 1.0, T], "environment[0].stiffness": k_e,
        "environment[0].position_W": wall_point.tolist(), "environment[0].rpy_deg": [tilt_deg, 0.0, 0.0]}), n


def _k_static(law, k3, Ts=0.005, n=10, m=5.0, psi=0.7990):
    """n^T K_static n for n along P's third axis: k3, plus W/Ts^(1/2) hd3 for KDHD (Section 2)."""
    return k3 + (gl_weight_sum(0.5, n) / math.sqrt(Ts) * half_damping_from_psi(k3, m, psi) if law == "KDHD" else 0.0)


@pytest.mark.parametrize("law, k_e, tilt", [("KD", 1e4, 0.0), ("KD", 1e5, 0.0), ("KDHD", 1e5, 0.0),
                                            ("KDHDc", 1e6, 0.0), ("KDHDc", 1e5, 25.0), ("KDHD", 3e4, -15.0)])
def test_steady_contact_force_is_the_series_stiffness_times_the_overshoot_of_the_reference(law, k_e, tilt):
    # At rest, the controller's static stiffness k_s along n and the contact's k_e share the
    # reference's overshoot delta: F = k_s k_e / (k_s + k_e) delta. Drake combines the tool's and
    # the wall's point stiffnesses in series, so k_e is that combination.
    s, n = _wall_press(law, k_e, tilt)
    sig = simulate(s)
    k_s = _k_static(law, 1.5e3)
    k_e = k_e * TOOL_STIFFNESS / (k_e + TOOL_STIFFNESS)
    expected = k_s * k_e / (k_s + k_e) * 0.02
    np.testing.assert_allclose(normal_force(sig["Fc"], sig["nc"])[-1], expected, rtol=1e-3)
    np.testing.assert_allclose(sig["nc"][-1], n, atol=1e-9)
    np.testing.assert_allclose(sig["penetration"][-1], expected / k_e, rtol=1e-3)


def test_out_of_reach_the_environment_changes_no_signal():
    s, _ = _wall_press("KDHDc", 1e5)
    far = with_changes(s, {"environment[0].position_W": [0.0, 0.0, -0.9]})  # 0.5 m below the press
    bare = with_changes(s, {"tool.shape": "", "environment": []})
    a, b = simulate(far), simulate(bare)
    for name in ("xd", "x", "q", "tau", "e", "edot", "efrac", "F"):
        np.testing.assert_array_equal(a[name], b[name], err_msg=name)
    assert not np.any(a["in_contact"]) and np.all(a["Fc"] == 0)


def test_sliding_friction_is_mu_times_the_normal_force():
    s = load_scenario(SCENARIOS / "contact_slide.yaml")
    sig = simulate(s)
    Fn = normal_force(sig["Fc"], sig["nc"])
    sliding = (sig.t > 2.3) & (sig.t < 2.9)  # the reference moves along x_W at 50 mm/s
    mu_d = s.environment[0].friction[1]  # tool and wall share the coefficients
    np.testing.assert_allclose(np.linalg.norm(sig["Fc"][sliding, :2], axis=1), mu_d * Fn[sliding], rtol=0.01)
    assert np.all(sig["Fc"][sliding, 0] < 0)  # it opposes the motion along +x


def test_contact_metrics_of_a_hand_made_signal():
    t = np.arange(0.0, 1.0001, 0.01)
    touching = (t >= 0.2) & ~((t > 0.3) & (t < 0.35))  # one bounce
    Fn = np.where(touching, np.where(t < 0.5, 30.0, 10.0), 0.0)
    n = np.tile([0.0, 0.0, 1.0], (len(t), 1))
    m = contact_metrics(t, Fn[:, None] * n, n, np.where(touching, 1e-4, 0.0), touching)
    assert m["first_contact_s"] == pytest.approx(0.2) and m["bounces"] == 1
    assert m["peak_normal_force_N"] == 30.0 and m["steady_normal_force_N"] == 10.0 and m["overshoot"] == 2.0
    assert m["settling_time_s"] == pytest.approx(0.3)  # within 2% of 10 N from t = 0.5 s on


@pytest.mark.parametrize("changes, key", [
    ({"environment[0].stiffness": 0.0}, "environment[0].stiffness"),
    ({"tool.radius": -0.01}, "tool.radius"),
    ({"environment[0].shape": "cone"}, "environment[0].shape"),
    ({"environment[0].friction": [0.2, 0.5]}, "environment[0].friction"),
    ({"tool.shape": ""}, "tool.shape"),
])
def test_bad_contact_settings_name_the_key(changes, key):
    with pytest.raises(ConfigError, match=key.replace("[", r"\[").replace("]", r"\]").replace(".", r"\.")):
        resolve(with_changes(load_scenario(SCENARIOS / "contact_press.yaml"), changes))


def test_an_object_overlapping_the_tool_at_the_start_is_refused(tmp_path):
    s = with_changes(load_scenario(SCENARIOS / "contact_press.yaml"), {"environment[0].position_W": [0.0, 0.0, -0.43]})
    with pytest.raises(ConfigError, match=r"environment\[0\] = 'wall'.*overlap"):
        simulate(s)
    bad = tmp_path / "bad.yaml"
    bad.write_text((SCENARIOS / "contact_press.yaml").read_text().replace("position_W: [0.0, 0.0, -0.45]",
                                                                             "position_W: [0.0, 0.0, -0.43]"))
    assert main(["run", str(bad), "--out", str(tmp_path / "o")]) == 2
    assert not (tmp_path / "o" / "signals.csv").exists()


@pytest.mark.parametrize("name", ["contact_press", "contact_impact", "contact_slide"])
def test_shipped_contact_scenarios_run_from_the_cli(tmp_path, name):
    import json

    assert main(["run", str(SCENARIOS / f"{name}.yaml"), "--out", str(tmp_path)]) == 0
    c = json.loads((tmp_path / "metrics.json").read_text())["contact"]
    # Each ends with the reference 20 mm past the wall's surface (tool bottom at x_z - 0.05 m, wall at
    # -0.45 m, reference -0.42 m): the controller's 1e3 N/m (KDHDc: the static K) in series with the
    # wall's 1e5 N/m (itself in series with the tool's 1e9 N/m) holds F = k_s k_e / (k_s + k_e) 0.02 m.
    k_e = 1.0 / (1.0 / 1e5 + 1.0 / 1e9)
    assert c["steady_normal_force_N"] == pytest.approx(1e3 * k_e / (1e3 + k_e) * 0.02, rel=1e-3)
    assert c["first_contact_s"] > 0
    header = (tmp_path / "signals.csv").read_text().splitlines()[0].split(",")
    assert {"Fc_z_N", "penetration_m", "in_contact"} <= set(header)


def test_a_hydroelastic_wall_balances_the_controller_at_rest():
    # Hydroelastic contact (the wall compliant, 1e6 Pa; the tool rigid): at rest the contact force
    # from Drake's contact surface equals the controller's static force k_s (delta - p), p the
    # penetration from SceneGraph: two independent measurements of one force.
    s = with_changes(load_scenario(SCENARIOS / "contact_press.yaml"), {
        "controller.law": "KD", "environment[0].contact_model": "hydroelastic", "environment[0].hydroelastic_modulus": 1e6})
    sig = simulate(s)
    Fn, p = normal_force(sig["Fc"], sig["nc"])[-1], sig["penetration"][-1]
    assert p > 1e-3  # softer than the point-contact wall: millimetres, not tenths
    assert Fn == pytest.approx(1e3 * (0.02 - p), rel=1e-3)
