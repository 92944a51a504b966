"""A value the resolve step refuses names the element the user wrote, with the file, line and
column where it is written (as type and unknown-key errors do); a missing model says what is
accepted and what ships."""

import pytest
from conftest import SCENARIOS

from kdhd_drake.core.errors import ConfigError
from kdhd_drake.scenario.files import load_scenario_text
from kdhd_drake.scenario.resolve import resolve


def _line_of(text, needle):
    """1-based line of the first line of ``text`` containing ``needle`` (written by hand below)."""
    return next(i for i, line in enumerate(text.splitlines(), 1) if needle in line)


def _resolve_error(text, source="mine.yaml"):
    with pytest.raises(ConfigError) as err:
        resolve(load_scenario_text(text, source=source))
    return err.value, str(err.value)


def test_a_negative_translational_stiffness_of_a_pose_is_named_as_written_with_its_line():
    text = (SCENARIOS / "arm_pose_step.yaml").read_text().replace("k_P: [1500.0, 1500.0, 1500.0]", "k_P: [1500.0, -1500.0, 1500.0]")
    err, msg = _resolve_error(text)
    assert err.parameter == "controller.k_P[1]"  # not the 6-vector's k_P[4]
    line = _line_of(text, "k_P: [1500.0, -1500.0")
    assert msg.startswith(f"mine.yaml, line {line}, column ") and "-1500.0" in msg
    # The column is that of the second element: where "-1500.0" starts, 1-based.
    column = text.splitlines()[line - 1].index("-1500.0") + 1
    assert f"line {line}, column {column}:" in msg


@pytest.mark.parametrize("line,key", [("  d_P: [10.0, 10.0, -10.0]", "controller.d_P[2]"),
                                      ("  hd_R: [-0.1, 0.1, 0.1]", "controller.hd_R[0]")])
def test_explicit_pose_dampings_are_named_as_written(line, key):
    given = {"d_P": "  d_P: [10.0, 10.0, 10.0]", "hd_P": "  hd_P: [1.0, 1.0, 1.0]", "d_R": "  d_R: [1.0, 1.0, 1.0]",
             "hd_R": "  hd_R: [0.1, 0.1, 0.1]"}
    given[key.split(".")[1].split("[")[0]] = line
    text = (SCENARIOS / "arm_pose_step.yaml").read_text().replace("  comparison: I\n", "\n".join(given.values()) + "\n")
    err, msg = _resolve_error(text)
    assert err.parameter == key, msg
    assert f"line {_line_of(text, line.strip())}," in msg


def test_a_two_element_force_and_a_negative_gain_of_the_3puu_give_file_line_and_column():
    text = (SCENARIOS / "case_b.yaml").read_text()
    bad = text.replace("force_W: [100.0, 100.0, 100.0]", "force_W: [100.0, 100.0]")
    assert bad != text
    err, msg = _resolve_error(bad, "b.yaml")
    assert err.parameter == "wrench.force_W" and msg.startswith(f"b.yaml, line {_line_of(bad, 'force_W:')}, column ")
    bad = text.replace("k_P: [2.0e4, 2.0e4, 1.0e3]", "k_P: [2.0e4, 2.0e4, -1.0e3]")
    assert bad != text
    err, msg = _resolve_error(bad, "b.yaml")
    assert err.parameter == "controller.k_P[2]" and f"b.yaml, line {_line_of(bad, 'k_P:')}," in msg


def test_a_bad_default_the_file_does_not_set_says_so():
    text = "robot: !Puu3 {}\ncontroller:\n  law: KD\n  Ts: 0.005\nplant_config:\n  time_step: 0.003\n"
    err, msg = _resolve_error(text)
    assert err.parameter == "plant_config.time_step" and "line 6" in msg
    # A scenario whose mistake is in a key the file leaves at its default is said to be so.
    text = "robot: !Serial\n  model: scara.sdf\ncontroller:\n  k_P: [1.0e3, 1.0e3, 1.0e3]\n"
    err, msg = _resolve_error(text)
    assert err.parameter == "controller.k_P" and "line 4" in msg


def test_a_missing_model_says_not_found_what_is_accepted_and_what_ships():
    text = (SCENARIOS / "arm_pose_step.yaml").read_text().replace("model: panda.urdf", "model: panda_arm_v2.urdf")
    err, msg = _resolve_error(text)
    assert err.parameter == "robot.model" and "not found" in msg
    assert "URDF" in msg and "SDF" in msg and "panda.urdf" in msg and "scara.sdf" in msg
    assert f"line {_line_of(text, 'model: panda_arm_v2')}," in msg


def test_a_value_set_by_a_change_is_not_pointed_at_in_the_file():
    # A sweep's or a script's with_changes: the file's line holds another value, so the error does
    # not point there; the keys the file still holds do.
    from kdhd_drake.scenario.files import with_changes

    s = load_scenario_text((SCENARIOS / "case_b.yaml").read_text(), source="b.yaml")
    with pytest.raises(ConfigError) as err:
        resolve(with_changes(s, {"controller.k_P[2]": -1.0}))
    assert err.value.parameter == "controller.k_P[2]" and "b.yaml" not in str(err.value)
    with pytest.raises(ConfigError) as err:
        resolve(with_changes(with_changes(s, {"duration": 1.0}), {"wrench.force_W": [1.0]}))
    assert "b.yaml" not in str(err.value)
