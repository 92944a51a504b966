"""Scenario files: a Scenario from YAML (:func:`load_scenario`, every mistake named with its line
and key; the old form refused with its new form shown), back to YAML (:func:`dump_scenario`), its
hash, a copy with changed keys (:func:`with_changes`), and an old-form file migrated
(:func:`migrate_file`; the text rules in :mod:`.migrate`). The schema itself is :mod:`.schema`."""

from __future__ import annotations

import dataclasses
import math
import re
from pathlib import Path
from typing import Optional

from ..core.errors import ConfigError
from .migrate import is_old_form, load_plain, migrate_text
from .schema import Scenario


class ScenarioFileError(ConfigError):
    """A scenario file whose YAML does not fit the Scenario schema (unknown key, wrong type)."""

    def __init__(self, source: str, reason: str):
        super().__init__("scenario", source, "YAML keys and types of the Scenario schema")
        self.reason = reason
        self.args = (f"scenario {source}: {reason}",)

    def __str__(self):
        return self.args[0]


def _fields(obj):
    """(name, value) of a dataclass's fields or of a Drake config's (``__fields__``)."""
    if dataclasses.is_dataclass(obj):
        return [(f.name, getattr(obj, f.name)) for f in dataclasses.fields(obj)]
    if hasattr(type(obj), "__fields__"):
        return [(f.name, getattr(obj, f.name)) for f in type(obj).__fields__]
    return None


def _walk_numbers(obj, prefix=""):
    """Yield (dotted name, value) for every number in a nested config/list structure."""
    fields = _fields(obj)
    if fields is not None:
        for name, value in fields:
            yield from _walk_numbers(value, f"{prefix}.{name}" if prefix else name)
    elif isinstance(obj, (list, tuple)):
        for i, v in enumerate(obj):
            yield from _walk_numbers(v, f"{prefix}[{i}]")
    elif isinstance(obj, (int, float)) and not isinstance(obj, bool):
        yield prefix, obj


def check_finite(scenario: Scenario) -> None:
    """Raise ConfigError naming the first NaN or infinity anywhere in the scenario."""
    for name, value in _walk_numbers(scenario):
        if isinstance(value, float) and not math.isfinite(value):
            raise ConfigError(name, value, "a finite number")


_PART = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)((?:\[\d+\])*)$")


def with_changes(scenario: Scenario, changes: Optional[dict] = None, **keyword_changes) -> Scenario:
    """A copy of ``scenario`` with fields changed by dotted path: ``{"controller.law": "KD",
    "controller.k_P[2]": 2e3}``; as keywords, ``__`` stands for the dot (``controller__law="KD"``).
    An unknown path is a ConfigError naming it. ``scenario`` itself is not changed."""
    import copy

    out = copy.deepcopy(scenario)
    items = dict(changes or {})
    items.update({k.replace("__", "."): v for k, v in keyword_changes.items()})
    for path, value in items.items():
        _set_path(out, path, value)
    if source_of(out) is not None:  # a key changed here is no longer what the file says
        source, text, changed = source_of(out)
        out.__dict__["_source"] = (source, text, changed | set(items))
    return out


def _set_path(obj, path: str, value) -> None:
    parts = path.split(".")
    for depth, part in enumerate(parts):
        m = _PART.match(part)
        if m is None or not hasattr(obj, m.group(1)) or callable(getattr(obj, m.group(1))):
            raise ConfigError(path, value, "a dotted path of Scenario fields (e.g. controller.k_P[2])")
        name, indices = m.group(1), [int(i) for i in re.findall(r"\[(\d+)\]", m.group(2))]
        last = depth == len(parts) - 1
        if last and not indices:
            setattr(obj, name, value)
            return
        target = getattr(obj, name)
        for j, i in enumerate(indices):
            if not isinstance(target, list) or i >= len(target):
                raise ConfigError(path, value, f"an index into {name} (it has {len(target) if isinstance(target, list) else 0} entries)")
            if last and j == len(indices) - 1:
                target[i] = value
                return
            target = target[i]
        obj = target


def load_scenario(path, defaults: Optional[Scenario] = None) -> Scenario:
    """Load a Scenario from a YAML file (keys not given keep ``defaults``' values, or the dataclass
    defaults); unknown keys and wrong types raise ConfigError."""
    path = Path(path)
    try:
        text = path.read_text()
    except FileNotFoundError as err:
        raise ConfigError("scenario file", str(path), "an existing, readable YAML file") from err
    except (OSError, UnicodeDecodeError) as err:
        raise ConfigError("scenario file", str(path), f"a readable YAML file ({err})") from err
    return load_scenario_text(text, source=str(path), defaults=defaults)


def load_scenario_text(text: str, source: str = "<string>", defaults: Optional[Scenario] = None) -> Scenario:
    """A Scenario from YAML text. Every mistake is an error naming ``source``, the line and column,
    the dotted key, the value and what was expected (:func:`~.yaml_check.check_yaml`; an unknown key
    also gets the nearest known one); then Drake's ``yaml_load_typed`` reads it."""
    import copy

    from pydrake.common.yaml import yaml_load_typed

    from .yaml_check import check_yaml

    _refuse_the_old_form(text, source)
    check_yaml(text, Scenario, source)
    try:
        if defaults is None:
            scenario = yaml_load_typed(schema=Scenario, data=text)
        else:
            scenario = yaml_load_typed(data=text, defaults=copy.deepcopy(defaults))
    except Exception as err:  # what the walk above leaves to Drake (e.g. an Rgba): Drake's own words
        msg = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
        raise ScenarioFileError(source, msg) from err
    try:
        check_finite(scenario)
    except ConfigError as err:
        from .yaml_check import locate

        raise locate(err, text, source) from err
    scenario.__dict__["_source"] = (source, text, frozenset())  # not a field: never dumped, hashed or compared
    return scenario


def _refuse_the_old_form(text: str, source: str) -> None:
    """An old-form scenario (``robot: serial`` and its sections) is one error that shows it in the new form."""
    import yaml

    try:
        data = load_plain(text)
    except yaml.YAMLError:
        return  # (check_yaml reports it with its line)
    if is_old_form(data):
        try:
            new, notes = migrate_text(text)
        except ValueError as err:
            raise ScenarioFileError(source, f"an old-form scenario that cannot be migrated: {err}") from err
        raise ScenarioFileError(source, "the robot is now a tagged variant and gravity a top-level key (robot: !Puu3, !Serial "
                                "or !Stewart with that robot's keys in it; no serial:, stewart: or plant: sections). "
                                "`kdhd-drake migrate FILE` rewrites the file; the same scenario in the new form"
                                + (f" ({'; '.join(notes)})" if notes else "") + ":\n\n" + new)


def source_of(scenario) -> Optional[tuple[str, str, frozenset]]:
    """(file name, YAML text, the dotted keys changed since) a scenario was read from
    (:func:`load_scenario_text`), else None; a copy (``with_changes``) keeps it and adds the keys it
    changed, so that an error still points into the file, but not for a value the file does not hold."""
    return getattr(scenario, "__dict__", {}).get("_source")


def scenario_hash(scenario: Scenario) -> str:
    """The identity of a run: a hash of the whole scenario as YAML (every key, defaults included)."""
    import hashlib

    return hashlib.sha256(dump_scenario(scenario).encode()).hexdigest()[:16]


def dump_scenario(scenario: Scenario) -> str:
    """The scenario as YAML (every key, defaults included): ``load_scenario_text`` gives it back."""
    from pydrake.common.yaml import yaml_dump_typed

    return yaml_dump_typed(scenario)


def migrate_file(path, write: bool = True) -> tuple[str, list[str]]:
    """The new form of the scenario file ``path`` and the notes; with ``write``, the file rewritten
    (whole, atomically) when it was of the old form. The result is checked to load."""
    import os
    import tempfile
    from pathlib import Path

    import yaml

    path = Path(path)
    try:
        text = path.read_text()
    except OSError as err:
        raise ConfigError("scenario file", str(path), f"a readable YAML file ({err.strerror})") from err
    try:
        new, notes = migrate_text(text)
    except (ValueError, yaml.YAMLError) as err:
        raise ConfigError("scenario file", str(path), f"an old-form scenario that can be migrated ({err})") from err
    load_scenario_text(new, source=f"{path} (migrated)")
    if write and new != text:
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
        with os.fdopen(fd, "w") as f:
            f.write(new)
        os.replace(tmp, path)
    return new, notes
