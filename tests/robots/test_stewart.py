"""The Gough–Stewart platform: kinematics against an independent evaluation and finite differences,
the Drake model's closures, statics against K_static^-1 W, gravity compensation, bad input."""

import math

import numpy as np
import pytest
from conftest import SCENARIOS
from scipy.spatial.transform import Rotation

from kdhd_drake.core.errors import SimulationHealthError, WorkspaceError
from kdhd_drake.core.rotation import matrix_to_quat
from kdhd_drake.core.stewart_kinematics import (
    DEFAULT_GEOMETRY,
    displace,
    forward_kinematics,
    inverse_kinematics,
    jacobian,
)
from kdhd_drake.robots.stewart import SDF_NAME, sdf_path, sdf_text
from kdhd_drake.scenario.files import load_scenario, with_changes
from kdhd_drake.scenario.resolve import resolve
from kdhd_drake.scenario.run import simulate

TS = 0.005
W_GL = math.gamma(10.5) / (math.gamma(0.5) * math.gamma(11))  # W_1/2(10)
RNG = np.random.default_rng(19)


def _pose(rpy_deg, p):
    R = Rotation.from_euler("xyz", np.radians(rpy_deg)).as_matrix()
    return np.concatenate([matrix_to_quat(R), p])


def _random_pose():
    return _pose(RNG.uniform(-5, 5, 3), np.array([0.0, 0.0, 0.30]) + RNG.uniform(-0.03, 0.03, 3))


def test_model_file_is_what_the_generator_writes():
    from kdhd_drake.core.stewart_kinematics import StewartGeometry

    assert sdf_path().read_text() == sdf_text(StewartGeometry()) and sdf_path().name == SDF_NAME


def test_inverse_kinematics_against_the_design_written_out():
    # The reference design by hand: base joints at radius 0.20 m, at -10, 10, 110, 130, 230, 250 deg;
    # platform joints at 0.10 m, each leg to the nearest joint of the next pair: 310, 50, 70, 170, 190, 290 deg.
    base = [0.20 * np.array([math.cos(math.radians(a)), math.sin(math.radians(a)), 0.0]) for a in (-10, 10, 110, 130, 230, 250)]
    plat = [0.10 * np.array([math.cos(math.radians(a)), math.sin(math.radians(a)), 0.0]) for a in (310, 50, 70, 170, 190, 290)]
    for _ in range(10):
        rpy, p = RNG.uniform(-5, 5, 3), np.array([0.0, 0.0, 0.30]) + RNG.uniform(-0.03, 0.03, 3)
        R = Rotation.from_euler("xyz", np.radians(rpy)).as_matrix()
        by_hand = [np.linalg.norm(p + R @ b - a) for a, b in zip(base, plat)]
        np.testing.assert_allclose(inverse_kinematics(_pose(rpy, p)), by_hand, rtol=0, atol=1e-14)
    # At home every leg has the same length: sqrt(|B - A|_xy^2 + 0.3^2) with B - A 40 deg apart... by symmetry.
    assert np.ptp(inverse_kinematics(DEFAULT_GEOMETRY.home)) < 1e-15


def test_forward_kinematics_inverts_the_inverse_over_random_poses():
    for _ in range(20):
        x = _random_pose()
        y = forward_kinematics(inverse_kinematics(x), DEFAULT_GEOMETRY.home)
        R_x, R_y = Rotation.from_quat(np.roll(x[:4], -1)), Rotation.from_quat(np.roll(y[:4], -1))
        assert np.max(np.abs(y[4:] - x[4:])) < 1e-12
        assert np.linalg.norm((R_y * R_x.inv()).as_rotvec()) < 1e-12


def test_jacobian_against_finite_differences_of_the_inverse_kinematics():
    eps = 1e-6
    for _ in range(5):
        x = _random_pose()
        J_fd = np.column_stack([(inverse_kinematics(displace(x, eps * d)) - inverse_kinematics(displace(x, -eps * d))) / (2 * eps)
                                for d in np.eye(6)])
        np.testing.assert_allclose(jacobian(x), J_fd, rtol=0, atol=1e-6 * np.max(np.abs(J_fd)))


def _base(**changes):
    return with_changes(load_scenario(SCENARIOS / "stewart_case_a.yaml"),
                        dict({"trajectory.kind": "constant", "duration": 3.0}, **changes))


def test_at_rest_the_loops_close_and_the_plant_reports_the_ik_leg_lengths():
    sig = simulate(_base(duration=1.0))
    assert np.max(sig["closure"]) < 1e-6
    for k in (0, len(sig.t) // 2, -1):
        np.testing.assert_allclose(sig["q"][k], inverse_kinematics(sig["xp"][k]), rtol=0, atol=1e-9)


@pytest.mark.parametrize("law", ["KD", "KDHD", "KDHDc"])
def test_a_force_translates_and_a_torque_turns_by_the_static_stiffness(law):
    # k_P = 1e3 N/m with 3 kg, k_R = (4, 4, 8) N m/rad with the disc's (0.01083, 0.01083, 0.0216) kg m^2,
    # comparison I (psi = 0.799): k_static = k (KD, KDHDc) or k + W/Ts^1/2 psi k^3/4 m^1/4 (KDHD).
    k_static = lambda k, m: k + W_GL / math.sqrt(TS) * 0.799 * k ** 0.75 * m ** 0.25 if law == "KDHD" else k  # noqa: E731
    F = np.array([4.0, -3.0, 5.0])
    sig = simulate(_base(**{"controller.law": law, "wrench.force_W": F.tolist(), "wrench.t_start": 0.2}))
    moved = sig["xp"][-1, 4:] - sig["xd"][-1, 4:]
    np.testing.assert_allclose(moved, F / k_static(1e3, 3.0), rtol=1e-4)
    R = Rotation.from_quat(np.roll(sig["xp"][-1, :4], -1))
    assert np.linalg.norm(R.as_rotvec()) < 1e-4 * np.linalg.norm(moved) / 0.1  # a pure translation
    M = 0.05  # N m about z_W, a principal axis of the rotational block
    sig = simulate(_base(**{"controller.law": law, "wrench.torque_W": [0.0, 0.0, M], "wrench.t_start": 0.2}))
    turned = Rotation.from_quat(np.roll(sig["xp"][-1, :4], -1)).as_rotvec()
    assert turned[2] == pytest.approx(M / k_static(8.0, 0.0216), rel=1e-4)
    assert np.max(np.abs(turned[:2])) < 1e-4 * turned[2]


def test_gravity_on_and_compensated_the_platform_holds_its_pose():
    sig = simulate(_base(**{"gravity": True}))
    R = Rotation.from_quat(np.roll(sig["xp"][-1, :4], -1))
    assert np.max(np.abs(sig["xp"][:, 4:] - sig["xd"][:, 4:])) < 1e-5
    assert np.linalg.norm(R.as_rotvec()) < 1e-5


def test_a_reference_outside_the_workspace_is_refused_before_the_run_naming_where():
    with pytest.raises(WorkspaceError, match=r"reference trajectory at t = 0\.\d+ s: leg \d would be .* outside its stroke"):
        resolve(with_changes(load_scenario(SCENARIOS / "stewart_case_a.yaml"), {"trajectory.displacement_W": [0.0, 0.0, 0.2]}))
    # The legs lean 25 deg at home; 0.12 m sideways leans some past a 30 deg cone (within their stroke).
    with pytest.raises(WorkspaceError, match="beyond its joint's cone of 30 deg"):
        resolve(with_changes(load_scenario(SCENARIOS / "stewart_case_a.yaml"),
                             {"trajectory.displacement_W": [0.12, 0.0, 0.0], "robot.cone_limit_deg": 30.0}))


def test_a_leg_pushed_out_of_its_stroke_stops_the_run():
    # 150 N up against 1e3 N/m would lift the platform 0.15 m: the legs pass their 0.42 m stroke.
    with pytest.raises(SimulationHealthError, match="outside its stroke"):
        simulate(_base(**{"controller.law": "KD", "wrench.force_W": [0.0, 0.0, 150.0], "wrench.t_start": 0.1}))


def test_a_tool_on_the_platform_presses_a_ceiling_with_the_series_stiffness():
    # A sphere 30 mm above the platform's origin, a half space facing down at z = 0.365 m; the reference
    # rises 35 mm, 20 mm past the surface: F = k_s k_e / (k_s + k_e) 0.02 m with KDHDc's k_s = 1e3 N/m.
    s = with_changes(_base(), {
        "controller.law": "KDHDc", "trajectory.kind": "piecewise_linear", "trajectory.times": [0.0, 1.0, 3.0],
        "trajectory.positions_W": [[0.0, 0.0, 0.30], [0.0, 0.0, 0.335], [0.0, 0.0, 0.335]],
        "plant_config.discrete_contact_approximation": "similar"})
    from kdhd_drake.robots.contact_geometry import EnvironmentObject, ToolConfig

    s.tool = ToolConfig(shape="sphere", radius=0.02, offset=[0.0, 0.0, 0.03])
    s.environment = [EnvironmentObject(name="ceiling", shape="half_space", position_W=[0.0, 0.0, 0.365],
                                       rpy_deg=[180.0, 0.0, 0.0], stiffness=1e5, dissipation=1.0)]
    from kdhd_drake.core.contact_metrics import normal_force

    sig = simulate(s)
    k_e = 1.0 / (1.0 / 1e5 + 1.0 / 1e9)
    assert normal_force(sig["Fc"], sig["nc"])[-1] == pytest.approx(1e3 * k_e / (1e3 + k_e) * 0.02, rel=1e-3)


def test_a_sweep_runs_on_the_platform(tmp_path):
    from kdhd_drake.app.sweep import run_sweep, spec_from_dict

    spec = spec_from_dict({"base": str(SCENARIOS / "stewart_case_a.yaml"), "changes": {"duration": 1.0},
                           "axes": [{"path": "controller.law", "values": ["KD", "KDHD"]}],
                           "metrics": ["iae_total_mm_s", "iae_total_mrad_s", "E_tot_N2s"]}, SCENARIOS)
    rows = run_sweep(spec, tmp_path, jobs=1, progress=False)
    assert [r["status"] for r in rows] == ["ok", "ok"]
    by_law = {r["controller.law"]: r for r in rows}
    assert by_law["KDHD"]["iae_total_mm_s"] < by_law["KD"]["iae_total_mm_s"]  # as over the whole case (example)
