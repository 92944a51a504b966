"""The examples run as a user would run them."""

import runpy
from pathlib import Path

import numpy as np
import pytest
from helpers import meshcat_commands

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def _load(name):
    return runpy.run_path(str(EXAMPLES / name), run_name="example")


def test_custom_diagram_tracks_the_circle_with_the_lag_the_linear_loop_predicts(tmp_path):
    # The sampled loop linearised at a pose (M_x from the plant's mass matrix) predicts the error
    # of circling: e = x_d - x obeys M_x e'' + f(e) = M_x x_d'', so e(w) = G(w) M_x a(w), G the
    # loop's compliance X/F at w = v / r = 2 pi / 2 s and a the circle's acceleration phasor
    # r w^2 (1, -j, 0). Predicted at three poses of the circle; the simulation (no push) stays in
    # that band, within 5%, after its first lap.
    from kdhd_drake.core.impedance import make_gains
    from kdhd_drake.core.linear_analysis import closed_loop, controller_state_space
    from kdhd_drake.robots.puu3 import Puu3Robot

    result = _load("custom_diagram.py")["main"](["--out", str(tmp_path), "--duration", "4.0", "--push", "0"])
    assert (tmp_path / "custom_diagram.png").stat().st_size > 0
    gains = make_gains("KDHDc", [2e3, 2e3, 5e2], comparison="II", Ts=0.005)
    w, r = 2 * np.pi / 2.0, 0.05
    phases = np.linspace(0.0, 2 * np.pi, 400)
    predicted = []
    for x in ([-0.05, 0.0, -0.35], [0.0, 0.0, -0.35], [-0.1, 0.0, -0.35], [-0.05, 0.05, -0.35]):
        M_x = Puu3Robot().inertia_at(np.array(x), None)
        e = closed_loop(M_x, controller_state_space(gains), 0.005).response(w)[0] @ M_x @ (r * w * w * np.array([1, -1j, 0]))
        predicted.append(np.hypot(np.real(e[0] * np.exp(1j * phases)), np.real(e[1] * np.exp(1j * phases))))
    steady = result["steady_error_m"]
    assert 0.95 * np.min(predicted) < np.min(steady) and np.max(steady) < 1.05 * np.max(predicted)
    assert np.mean(steady) == pytest.approx(np.mean(predicted[0]), rel=0.05)


@pytest.mark.parametrize("name, args, case, force", [("case_b.py", [], "B", [100.0, 100.0, 100.0]),
                                                     ("case_c.py", ["--force", "text"], "C", [0.0, 100.0, 100.0])])
def test_case_examples_print_the_displacement_the_gains_give_by_hand(tmp_path, name, args, case, force, capsys):
    import re

    from helpers import CASE_GAINS, static_displacement_by_hand

    _load(name)["main"](["--out", str(tmp_path), *args])
    assert list(tmp_path.glob("*.png"))
    lines = {m[0]: m[1] for m in re.findall(r"^(KDHDc|KDHD|KD)\s+displacement \[([^\]]*)\] mm", capsys.readouterr().out, re.M)}
    assert set(lines) == {"KD", "KDHD", "KDHDc"}
    for law, text in lines.items():
        expected = static_displacement_by_hand(law, *CASE_GAINS[case], force) * 1e3
        np.testing.assert_allclose(np.array(text.split(), dtype=float), expected, rtol=1e-4, atol=5e-4)


def _readme_block(marker):
    import re

    text = (EXAMPLES.parent / "docs" / "robots.md").read_text()  # the documentation's page of it
    return next(b for b in re.findall(r"```python\n(.*?)```", text, re.S) if marker in b)


def test_readme_serial_robot_snippet_runs_as_written_and_settles_at_k_inverse_f():
    # The documentation's block exactly as printed (docs/robots.md). KDHDc's static stiffness is K = diag(3e3, 1e3, 2e3 N/m,
    # 20 N m/rad) (principal frame = W), so the push (20, -10, 0 N; 0.5 N m about z) displaces the
    # tool by (20/3e3, -10/1e3, 0) m and turns it by 0.5/20 rad.
    ns = {}
    exec(_readme_block("SerialRobot("), ns)
    assert ns["displacement"] == pytest.approx([20 / 3e3, -10 / 1e3, 0.0, 0.5 / 20], rel=1e-4, abs=1e-7)


def test_controller_warns_when_the_start_pose_is_not_set():
    from kdhd_drake.core.errors import StartPoseWarning

    code = _readme_block("SerialRobot(").replace("robot.set_start(handles", "None and robot.set_start(handles")
    code = code.replace("simulator.AdvanceTo(3.0)", "simulator.AdvanceTo(0.01)")
    with pytest.warns(StartPoseWarning, match="set_start"):
        exec(code, {})


def test_hardware_study_runs_and_keeps_the_force_limit(tmp_path):
    rows = _load("hardware_study.py")["main"](["--out", str(tmp_path), "--duration", "1.0", "--jobs", "2"])
    for name in ("hardware_study.csv", "hardware_study.md", "hardware_delay.png", "hardware_noise.png",
                 "hardware_force_limit.png"):
        assert (tmp_path / name).stat().st_size > 0, name
    limited = [r for r in rows if r[0].startswith("force limit")]
    assert len(limited) == 2 and all(max(r[2:5]) <= 30.0 + 1e-9 for r in limited)
    ideal_kd = next(r for r in rows if r[0] == "ideal" and r[1] == "KD")
    assert max(ideal_kd[2:5]) > 30.0  # the limit is below KD's peak, so it bites


def test_contact_study_runs_and_maps_the_stiffness(tmp_path):
    metrics = _load("contact_study.py")["main"](["--out", str(tmp_path), "--n-stiffnesses", "2", "--no-recording"])
    for name in ("contact_forces.png", "contact_map.png", "contact_map.csv", "contact_metrics.csv", "contact_metrics.md"):
        assert (tmp_path / name).stat().st_size > 0, name
    stiff = sorted({k[3] for k in metrics if k[0] == "map"})
    assert stiff == pytest.approx([1e3, 1e7])
    # The softest wall is met without a bounce by every law and tuning.
    assert all(metrics[k]["bounces"] == 0 for k in metrics if k[0] == "map" and k[3] == stiff[0])


def test_contact_recording_draws_force_arrows_that_fit_the_scene(tmp_path):
    from kdhd_drake.core.puu3_kinematics import DEFAULT_GEOMETRY

    study = _load("contact_study.py")
    study["record_impact"](tmp_path / "impact.html")
    commands = meshcat_commands((tmp_path / "impact.html").read_text())
    shafts = [c for c in commands if c["type"] == "set_object" and c["path"].startswith("/drake/contact_forces")
              and c["path"].endswith("/cylinder")]
    assert shafts, "no contact-force arrow in the recording"
    height = shafts[0]["object"]["geometries"][0]["height"]
    (animation,) = [c for c in commands if c["type"] == "set_animation"]
    lengths = [height * key["value"][2] for clip in animation["animations"] if clip["path"] == shafts[0]["path"]
               for track in clip["clip"]["tracks"] if track["name"] == ".scale" for key in track["keys"]]
    # The longest arrow (the impact's peak force) stays inside the robot's own size, the radius of its
    # base (0.386 m, Table 1), and is long enough to see. Drake's default scale drew it 27 m long.
    assert 0.5 * study["ARROW_M"] < max(lengths) <= DEFAULT_GEOMETRY.R, max(lengths)
    # The robot is lifted above Meshcat's ground grid, and the camera looks at the wall.
    lift = next(c for c in commands if c["type"] == "set_transform" and c["path"] == "/drake")
    assert lift["matrix"][14] == pytest.approx(study["LIFT_M"])
    assert any(c["type"] == "set_target" for c in commands)


def test_arm_example_compares_the_laws_and_kdhd_presses_with_its_static_stiffness(tmp_path):
    # On the table (arm_contact), each law's steady force is its static stiffness k_s in series with the
    # table's k_e, times the 20 mm the reference reaches past it: k_s = 1500 N/m for KD and KDHDc, and
    # 1500 + W_1/2(50)/Ts^1/2 psi k^3/4 m^1/4 for KDHD (Ts = 1 ms, n = 50, comparison I: psi = 0.799,
    # m the tuning mass along z_W the run took from the arm's inertia: auto_mass).
    import math

    from kdhd_drake.core.contact_metrics import normal_force

    metrics, sig = _load("arm_kdhd.py")["main"](["--out", str(tmp_path), "--no-recording"])
    for name in ("arm_coordinates.png", "arm_cases.png", "arm_table.md", "arm_table.csv"):
        assert (tmp_path / name).stat().st_size > 0, name
    W = math.gamma(50.5) / (math.gamma(0.5) * math.gamma(51))
    k_e = 1.0 / (1.0 / 1e5 + 1.0 / 1e9)
    for law in ("KD", "KDHD", "KDHDc"):
        c = sig[("arm_contact", law)]
        m_z = c.resolved.tuning_inertia.masses[5]  # (rx, ry, rz, x, y, z)
        k_s = 1500.0 + (W / math.sqrt(0.001) * 0.799 * 1500.0 ** 0.75 * m_z ** 0.25 if law == "KDHD" else 0.0)
        assert normal_force(c["Fc"], c["nc"])[-1] == pytest.approx(k_s * k_e / (k_s + k_e) * 0.02, rel=1e-3), law
        assert len(metrics[law]["tau_max"]) == 7 and len(metrics[law]["iae"]) == 6


def test_the_generated_references_cover_every_scenario_key_and_cli_subcommand():
    import dataclasses
    import typing

    from kdhd_drake.app.reference_docs import cli_commands, cli_reference_markdown, scenario_reference_markdown
    from kdhd_drake.scenario.schema import Scenario

    ref = scenario_reference_markdown()

    def keys(cls, prefix=""):
        hints = typing.get_type_hints(cls)
        for f in dataclasses.fields(cls):
            tp = hints[f.name]
            inner = typing.get_args(tp)[0] if typing.get_origin(tp) is list and typing.get_args(tp) else tp
            yield prefix + f.name
            if typing.get_origin(tp) is typing.Union:  # the robot's variants: each one's keys under it
                for v in typing.get_args(tp):
                    if dataclasses.is_dataclass(v):
                        yield from keys(v, prefix + f.name + ".")
            if dataclasses.is_dataclass(inner):
                yield from keys(inner, prefix + f.name + ("[i]." if typing.get_origin(tp) is list else "."))

    missing = [k for k in keys(Scenario) if f'| <code class="key">{k}</code> |' not in ref]
    assert not missing and len(list(keys(Scenario))) > 100, missing
    # Every key of ours is documented where it is declared, with a description of its own: none
    # empty, none cut mid-sentence, no two keys sharing one text, no Sphinx markup left.
    rows = [line.split(" | ") for line in ref.splitlines() if line.startswith('| <code class="key">')]
    ours = {r[0]: r[-1].rstrip(" |") for r in rows if "see [`" not in r[-1]}
    assert all(len(d) > 15 and d.endswith((".", ")")) for d in ours.values()), [k for k, d in ours.items() if len(d) <= 15]
    assert not [d for d in ours.values() if ":class:" in d or ":mod:" in d or d.endswith("(eq.")]
    twins = [d for d in ours.values() if list(ours.values()).count(d) > 1]
    assert not twins, twins
    units = {r[0].split(">")[1].split("<")[0]: r[3] for r in rows}
    assert units["controller.law"] == "" and units["trajectory.start_W"] == "m" and units["sensors.seed"] == ""
    assert units["controller.k_P"] == "N/m" and units["controller.Ts"] == "s"
    assert "Grünwald" in ours['| <code class="key">controller.discretization.kind</code>']
    cli = cli_reference_markdown()
    assert all(f"## `kdhd-drake {name}`" in cli for name in cli_commands())
    assert {"run", "reproduce", "sweep", "tune", "robot", "controller", "interactive"} <= set(cli_commands())


def test_the_passivity_map_writes_each_law_and_its_kd_rows_are_colgates(tmp_path):
    # KD at comparison I (k = 1000 N/m, m = 5 kg, Ts = 5 ms): d = 2 zeta sqrt(k m); the damping the
    # robot needs is KT/2 + d whatever the discretisation (KD has no fractional term).
    import math

    from kdhd_drake.core.impedance import table2_ratios

    _load("passivity_map.py")["main"](["--out", str(tmp_path)])
    rows = [line.split(" | ") for line in (tmp_path / "passivity.md").read_text().splitlines()[2:]]
    assert len(rows) == 3 * 3 * 5 and (tmp_path / "passivity.png").stat().st_size > 0
    zeta = table2_ratios("KD", "I")[0]
    need = 1000.0 * 0.005 / 2 + 2 * zeta * math.sqrt(1000.0 * 5.0)
    assert all(float(r[-1].rstrip(" |")) == pytest.approx(need, rel=1e-2) for r in rows if r[0] == "| KD")


def test_the_safe_changes_example_blends_without_a_bump_and_watches_the_energy(tmp_path):
    _load("safe_changes.py")["main"](["--out", str(tmp_path)])
    text = (tmp_path / "safe_changes.md").read_text()
    blended, stepped = (float(line.split(" | ")[1]) for line in text.splitlines() if line.startswith(("| blended", "| stepped")))
    assert stepped > 20 * blended
    assert all((tmp_path / f).stat().st_size > 0 for f in ("schedule.png", "energy.png", "tank.png"))
    # The tank at rest stops at its energy budget's stiffness (the last row, the closed form), within 0.2%.
    tank = {line.split(" | ")[0].strip("| "): line.split(" | ")[1] for line in text.splitlines() if line.startswith(("| tank", "| (at rest"))}
    assert float(tank["tank, at rest"]) == pytest.approx(float(next(v for k, v in tank.items() if k.startswith("(at rest"))), rel=2e-3)


def test_the_arm_tuning_inertia_example_writes_the_three_tunings_of_each_law(tmp_path):
    _load("arm_tuning_inertia.py")["main"](["--out", str(tmp_path)])
    rows = [line.split(" | ") for line in (tmp_path / "arm_tuning_inertia.md").read_text().splitlines()[2:] if line.startswith("|")]
    assert len(rows) == 9 and (tmp_path / "arm_tuning_inertia.png").stat().st_size > 0
    modal = [r for r in rows if r[1] == "auto, modal"]
    assert len(modal) == 3
    for r in modal:  # (the fitted damping ratio and the rule's for that mode, both written)
        assert float(r[5]) == pytest.approx(float(r[6]), rel=0.2)
    assert [r[0].strip("| ") for r in rows] == [law for law in ("KD", "KDHD", "KDHDc") for _ in range(3)]


def test_the_force_studys_prediction_and_metrics_on_one_run():
    # One run of the study's grid: KDHDc on a 1e5 N/m wall at ki 0.002, stable as predicted, and
    # settled at its setpoint.
    from kdhd_drake.scenario.run import simulate

    study = _load("force_study.py")
    s = study["press"]("KDHDc", 1e5, 0.002)
    assert study["predicted_abs_z"](s) < 1.0
    m = study["press_metrics"](simulate(s))
    assert abs(m["error"]) < 1e-3 and m["swing"] < 0.01 and 1.0 < m["settling"] < 5.0


def test_the_force_recording_draws_the_wanted_and_the_measured_force_at_their_sizes(tmp_path):
    # The Panda's slide: the green arrow's length is the setpoint (10 N) at 1 cm per newton once the
    # loop is on, and the red one's follows the sensor: at the end, within 1 N of the setpoint.
    study = _load("force_study.py")
    study["record_slide"](tmp_path / "slide.html")
    commands = meshcat_commands((tmp_path / "slide.html").read_text())
    (animation,) = [c for c in commands if c["type"] == "set_animation"]
    lengths = {name: [key["value"][2] for clip in animation["animations"] if clip["path"] == f"/force_loop/{name}"
                      for track in clip["clip"]["tracks"] if track["name"] == ".scale" for key in track["keys"]]
               for name in ("wanted", "measured")}
    assert lengths["wanted"] and lengths["measured"], "no force-loop arrow in the recording"
    assert max(lengths["wanted"]) == pytest.approx(10.0 * 0.01, rel=1e-9)
    assert lengths["measured"][-1] == pytest.approx(0.1, abs=0.01)


def test_the_zwidth_chart_places_table_2_and_its_table_says_what_the_condition_says(tmp_path):
    """examples/zwidth_chart.py: both figures and the table; KD's Table 2 damping (D = 2 zeta
    sqrt(k m), comparison I) needs b > KT/2 + D by Colgate and Brown, the table's number."""
    from kdhd_drake.app.zwidth import table2_point

    _load("zwidth_chart.py")["main"](["--out", str(tmp_path), "--b", "120"])
    assert (tmp_path / "zwidth_1khz.png").stat().st_size > 0 and (tmp_path / "zwidth_200hz.png").stat().st_size > 0
    table = (tmp_path / "zwidth_chart.md").read_text()
    K, D, _ = table2_point("KD", 0.5, 0.001)
    assert f"| 1khz | 0.5 | 0 | KD | yes (D = {D:.3g}) | {K * 0.001 / 2 + D:.1f} |" in table
