"""The robot as a tagged variant (Drake's hardware_sim style): only the chosen robot's keys, in
errors too; old-form files refused with the new form written out, and migrated."""

import pytest
from conftest import SCENARIOS

from kdhd_drake.core.errors import ConfigError
from kdhd_drake.scenario.cases import arm_at_5_ms
from kdhd_drake.scenario.files import dump_scenario, load_scenario, load_scenario_text
from kdhd_drake.scenario.resolve import resolve

# arm_pose_step.yaml as it was written before the variants (robot: serial beside its sections).
OLD_ARM = """name: arm_pose_step_KDHD
robot: serial
serial:
  model: panda.urdf
  end_effector_frame: panda_tool
  coordinates: pose
  q_guess: [0.0, -0.7853981633974483, 0.0, -2.356194490192345, 0.0, 1.5707963267948966, 0.7853981633974483]
  nullspace: {kind: dynamic, stiffness: [10.0], damping: [1.0]}
stewart: {base_radius: 0.3}
plant:
  gravity: true
plant_config:
  time_step: 0.001
controller:
  law: KDHD
  k_P: [1500.0, 1500.0, 1500.0]
  mass: 4.0
  k_R: [60.0, 60.0, 20.0]
  inertia_R: [0.15, 0.15, 0.01]
  comparison: I
trajectory:
  kind: constant
  start_W: [0.3068905673, 0.0, 0.4868820518]
  start_rpy_deg: [180.0, 0.0, -45.0]
wrench:
  force_W: [5.0, -5.0, 8.0]
  torque_W: [0.5, -0.5, 0.3]
  t_start: 0.5
duration: 3.0
"""


def test_an_old_file_is_refused_with_the_same_scenario_in_the_new_form():
    with pytest.raises(ConfigError) as err:
        load_scenario_text(OLD_ARM, source="old.yaml")
    message = str(err.value)
    assert message.startswith("scenario old.yaml:") and "kdhd-drake migrate" in message and "stewart section" in message
    new_form = message.split(":\n\n", 1)[1]
    assert "robot: !Serial" in new_form and "serial:" not in new_form and "plant:" not in new_form
    # The scenario written out is the shipped one, key for key (Drake's configs compare by identity).
    assert dump_scenario(load_scenario_text(new_form)) == dump_scenario(arm_at_5_ms("arm_pose_step"))


def test_migrate_rewrites_an_old_file_and_leaves_a_new_one(tmp_path, capsys):
    from kdhd_drake.app.cli import main

    old = tmp_path / "old.yaml"
    old.write_text(OLD_ARM)
    assert main(["migrate", str(old)]) == 0
    assert dump_scenario(load_scenario(old)) == dump_scenario(arm_at_5_ms("arm_pose_step"))
    text = old.read_text()
    assert main(["migrate", str(old)]) == 0 and old.read_text() == text  # already new: unchanged
    assert "unchanged" in capsys.readouterr().out
    legs = tmp_path / "legs.yaml"
    legs.write_text("plant: {leg_inertia: point_mass, gravity: true}\ncontroller: {law: KD}\n")
    assert main(["migrate", str(legs)]) == 0
    s = load_scenario(legs)
    assert s.robot.leg_inertia == "point_mass" and s.gravity is True and s.controller.law == "KD"


def test_migrate_print_says_the_file_was_left_as_it_is(tmp_path, capsys):
    from kdhd_drake.app.cli import main

    old = tmp_path / "old.yaml"
    old.write_text(OLD_ARM)
    assert main(["migrate", "--print", str(old)]) == 0
    captured = capsys.readouterr()
    assert old.read_text() == OLD_ARM  # (nothing written)
    assert "printed in the new form, the file left as it is" in captured.err and "migrated" not in captured.err
    assert "robot: !Serial" in captured.out


def test_the_dumped_scenario_holds_only_the_chosen_robot():
    puu3, arm, stewart = (dump_scenario(load_scenario(SCENARIOS / f"{n}.yaml")) for n in ("case_a", "arm_pose_step", "stewart_case_a"))
    assert "leg_inertia" in puu3 and "\n  model:" not in puu3 and "base_radius" not in puu3
    assert "robot: !Serial" in arm and "leg_inertia" not in arm and "base_radius" not in arm
    assert "robot: !Stewart" in stewart and "\n  model:" not in stewart and "leg_inertia" not in stewart
    for text in (puu3, arm, stewart):  # and it reads back as itself
        assert dump_scenario(load_scenario_text(text)) == text


@pytest.mark.parametrize("text, key", [
    ("robot: !Serial {model: scara.sdf, coordinates: polar}\n", "robot.coordinates"),
    ("robot: !Serial {model: scara.sdf, end_effector_frame: hand}\n", "robot.end_effector_frame"),
    ("robot: !Stewart {base_radius: -1.0}\n", "robot.base_radius"),
    ("robot: !Stewart {stroke_min: 0.5}\n", "robot.stroke_max"),
    ("robot: !Puu3 {leg_inertia: hollow}\n", "robot.leg_inertia"),
])
def test_a_robot_field_error_names_the_robot_key_and_its_line(text, key):
    with pytest.raises(ConfigError) as err:
        resolve(load_scenario_text(text, source="r.yaml"))
    assert err.value.parameter == key and str(err.value).startswith("r.yaml, line 1,")


def test_migrate_renames_the_keys_named_after_one_unit():
    from kdhd_drake.scenario.migrate import migrate_text

    new, _ = migrate_text("robot: puu3\nsensors: {resolution_m: [1.0e-6], noise_sigma_m: [1.0e-7]}\n"
                          "actuators: {force_limit_N: [30.0], slew_rate_limit_N_per_s: [1.0e4]}\n")
    s = load_scenario_text(new)
    assert (s.sensors.resolution, s.sensors.noise_sigma) == ([1e-6], [1e-7])
    assert (s.actuators.force_limit, s.actuators.slew_rate_limit) == ([30.0], [1e4])
    with pytest.raises(ConfigError, match="did you mean sensors.resolution"):  # in a new-form file: the new name suggested
        load_scenario_text("sensors: {resolution_m: [1.0e-6]}\n")
