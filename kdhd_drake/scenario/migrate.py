"""Scenario files of the old form (``robot: serial`` beside ``serial:``, ``stewart:`` and ``plant:``
sections that are always there) in the new one (the robot a tagged variant, ``robot: !Serial
{...}``; ``gravity`` at the top level): what ``kdhd-drake migrate FILE`` writes, and what the error for
an old file shows."""

from __future__ import annotations

import textwrap

import yaml


class _Dumper(yaml.SafeDumper):
    """Block mappings, and lists of numbers on one line (as the shipped scenarios write them)."""


_Dumper.add_representer(list, lambda d, v: d.represent_sequence("tag:yaml.org,2002:seq", v,
                                                                flow_style=all(not isinstance(x, (list, dict)) for x in v)))


def _dump(data) -> str:
    return yaml.dump(data, Dumper=_Dumper, sort_keys=False, default_flow_style=False, allow_unicode=True)


class _Loader(yaml.SafeLoader):
    """YAML with the new form's variant tags (``!Serial``) read as plain mappings."""


_Loader.add_multi_constructor("!", lambda loader, suffix, node: loader.construct_mapping(node, deep=True)
                              if isinstance(node, yaml.MappingNode) else loader.construct_scalar(node))


def load_plain(text: str):
    """The YAML document as plain data, any variant tag dropped."""
    return yaml.load(text, Loader=_Loader)


OLD_ROBOTS = {"puu3": "Puu3", "serial": "Serial", "stewart": "Stewart"}
OLD_KEYS = ("serial", "stewart", "plant")
# Keys named after one unit that also held another (rad, N m): named for what they are.
RENAMED = {"sensors": {"resolution_m": "resolution", "noise_sigma_m": "noise_sigma"},
           "actuators": {"force_limit_N": "force_limit", "slew_rate_limit_N_per_s": "slew_rate_limit"}}


def is_old_form(data) -> bool:
    """True for a scenario mapping of the old form."""
    return isinstance(data, dict) and (isinstance(data.get("robot"), str) or any(k in data for k in OLD_KEYS))


def migrate_data(data: dict) -> tuple[str, dict, dict, list[str]]:
    """(the robot's tag, the robot's fields, the rest of the scenario) of an old-form mapping, and
    notes on what was dropped (a section of a robot the scenario does not use)."""
    data = dict(data)
    name = data.pop("robot", "puu3")
    if name not in OLD_ROBOTS:
        raise ValueError(f"robot = {name!r}: expected one of {sorted(OLD_ROBOTS)} in an old-form scenario")
    plant = dict(data.pop("plant", None) or {})
    sections = {"serial": data.pop("serial", None), "stewart": data.pop("stewart", None)}
    robot = dict(sections.get(name) or {}) if name != "puu3" else {}
    notes = [f"the {k} section, for a robot this scenario does not use, was dropped" for k, v in sections.items() if v and k != name]
    if "leg_inertia" in plant:
        leg = plant.pop("leg_inertia")
        if name == "puu3":
            robot["leg_inertia"] = leg
        else:
            notes.append("plant.leg_inertia (a 3-PUU option) was dropped")
    if "gravity" in plant:
        data["gravity"] = plant.pop("gravity")
    if plant:
        notes.append(f"unknown plant keys dropped: {sorted(plant)}")
    for section, names in RENAMED.items():
        if isinstance(data.get(section), dict):
            data[section] = {names.get(k, k): v for k, v in data[section].items()}
    return OLD_ROBOTS[name], robot, data, notes


def migrate_text(text: str) -> tuple[str, list[str]]:
    """The YAML of an old-form scenario in the new form (comments are not kept), and the notes."""
    data = load_plain(text)
    if not is_old_form(data):
        return text, ["already in the new form: unchanged"]
    tag, robot, rest, notes = migrate_data(data)
    head = {k: rest.pop(k) for k in ("name",) if k in rest}
    out = _dump(head) if head else ""
    out += f"robot: !{tag}" + ("\n" + textwrap.indent(_dump(robot), "  ") if robot else " {}\n")
    if rest:
        out += _dump(rest)
    return out, notes
