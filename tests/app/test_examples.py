"""The examples run as a user would run them."""

import runpy
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def _load(name):
    return runpy.run_path(str(EXAMPLES / name), run_name="example")


def test_custom_diagram_tracks_the_circle(tmp_path):
    err = _load("custom_diagram.py")["main"](["--out", str(tmp_path), "--duration", "2.0"])
    assert (tmp_path / "custom_diagram.png").stat().st_size > 0
    # KDHDc with k = 2e3 N/m on a 5 cm circle at 0.16 m/s: a few mm of lag, not a lost track.
    assert 1e-4 < err < 0.02


@pytest.mark.parametrize("name, args", [("case_b.py", []), ("case_c.py", ["--force", "text"])])
def test_case_examples_run(tmp_path, name, args, capsys):
    _load(name)["main"](["--out", str(tmp_path), *args])
    assert list(tmp_path.glob("*.png"))
    assert "analytic" in capsys.readouterr().out


def test_readme_serial_robot_snippet_runs():
    # The README's code, with the shipped SCARA for "/path/my_arm.sdf": it must build a diagram.
    import re

    from pydrake.systems.primitives import ConstantVectorSource

    text = (EXAMPLES.parent / "README.md").read_text()
    code = next(b for b in re.findall(r"```python\n(.*?)```", text, re.S) if "SerialRobot(" in b)
    code = code.replace('"/path/my_arm.sdf"', '"scara.sdf"').replace('end_effector_frame="tool"',
                                                                     'end_effector_frame="tool_frame"')
    ns = {}
    exec(code, ns)
    src = ns["builder"].AddSystem(ConstantVectorSource([0.45, 0.25, 0.05, 0.3]))
    ns["builder"].Connect(src.get_output_port(), ns["ctrl"].GetInputPort("x_desired"))
    diagram = ns["builder"].Build()
    assert diagram.GetSystems()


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
    metrics = _load("contact_study.py")["main"](["--out", str(tmp_path), "--stiffnesses", "2", "--no-recording"])
    for name in ("contact_forces.png", "contact_map.png", "contact_map.csv", "contact_metrics.csv", "contact_metrics.md"):
        assert (tmp_path / name).stat().st_size > 0, name
    stiff = sorted({k[3] for k in metrics if k[0] == "map"})
    assert stiff == pytest.approx([1e3, 1e7])
    # The softest wall is met without a bounce by every law and tuning.
    assert all(metrics[k]["bounces"] == 0 for k in metrics if k[0] == "map" and k[3] == stiff[0])
