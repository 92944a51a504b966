"""Check a YAML document against a typed schema before Drake's ``yaml_load_typed`` reads it, so that
every mistake is reported with the file, the line and column, the dotted key, the value and what
was expected (and, for an unknown key, the nearest known one).

``yaml_load_typed`` stays the loader; this walk only finds what it would reject and says where.
It knows the schema's dataclasses, Drake's config structs (their ``__fields__``), lists,
``Optional`` and the scalar types; a field of another type is left to ``yaml_load_typed``.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import re
import types
import typing

import yaml

from ..core.errors import ConfigError
from ..core.fields import variants_of


class YamlSchemaError(ConfigError):
    """A YAML document that does not fit its schema: ``source`` (file), ``line``/``column``
    (1-based; 0 when unknown), ``key`` (dotted path) and the reason."""

    def __init__(self, source: str, key: str, value, expected: str, line: int = 0, column: int = 0,
                 what: str | None = None):
        super().__init__(key or "(document)", value, expected)
        self.source, self.key, self.line, self.column = source, key, line, column
        where = f"{source}, line {line}, column {column}" if line else source
        if what is None:
            what = f"{key} = {value!r}: expected {expected}" if key else f"{value!r}: expected {expected}"
        self.args = (f"{where}: {what}",)

    def __str__(self):
        return self.args[0]


def _fields_of(cls):
    """{name: type} of a dataclass or a Drake config struct, else None."""
    if dataclasses.is_dataclass(cls):
        hints = typing.get_type_hints(cls)
        return {f.name: hints.get(f.name, typing.Any) for f in dataclasses.fields(cls)}
    fields = getattr(cls, "__fields__", None)
    if isinstance(fields, (list, tuple)) and all(hasattr(f, "name") for f in fields):
        return {f.name: getattr(f, "type", typing.Any) for f in fields}
    return None


def type_name(tp, words: bool = True) -> str:
    """A field's type as users are shown it: in a message's words (``a list of numbers``, ``number or
    ... (or null)``), or with ``words`` false in the reference's notation (``list[float]``,
    ``float | null``: docs/reference.md)."""
    origin = typing.get_origin(tp)
    if origin is list:
        (arg,) = typing.get_args(tp) or (typing.Any,)
        return f"a list of {type_name(arg)}s" if words else f"list[{type_name(arg, False)}]"
    if origin in (typing.Union, types.UnionType):
        names = [type_name(a, words) for a in typing.get_args(tp) if a is not type(None)]
        return " or ".join(names) + " (or null)" if words else " | ".join(names) + " | null"
    if not words:
        return getattr(tp, "__name__", str(tp))
    return {float: "number", int: "whole number", bool: "boolean (true or false)", str: "string"}.get(
        tp, f"mapping of {getattr(tp, '__name__', tp)}" if _fields_of(tp) is not None else str(tp))


def _variant_tag(node):
    """The node's local YAML tag (``!Serial``: a variant's), or None (YAML's own ``!!`` tags too)."""
    return node.tag if isinstance(node.tag, str) and node.tag.startswith("!") and not node.tag.startswith("!!") else None


def _scalar(node):
    if not isinstance(node, yaml.ScalarNode):
        return None
    if _variant_tag(node):
        return node.value  # a variant's tag on a scalar (reported by check_variant)
    return yaml.safe_load(yaml.serialize(node))


class _Checker:
    def __init__(self, source: str):
        self.source = source

    def fail(self, node, key, value, expected, what=None):
        mark = node.start_mark if node is not None else None
        raise YamlSchemaError(self.source, key, value, expected, (mark.line + 1) if mark else 0,
                              (mark.column + 1) if mark else 0, what)

    def check(self, node, tp, key: str):
        if tp is typing.Any or tp is None:
            return
        origin = typing.get_origin(tp)
        if origin in (typing.Union, types.UnionType):
            args = [a for a in typing.get_args(tp) if a is not type(None)]
            if isinstance(node, yaml.ScalarNode) and _scalar(node) is None and len(args) < len(typing.get_args(tp)):
                return  # null for an Optional
            if len(args) == 1:
                return self.check(node, args[0], key)
            if variants_of(tp):
                return self.check_variant(node, args, key)
            return  # a union of scalars: yaml_load_typed decides
        fields = _fields_of(tp)
        if fields is not None:
            return self.check_mapping(node, tp, fields, key)
        if origin is list:
            (arg,) = typing.get_args(tp) or (typing.Any,)
            if not isinstance(node, yaml.SequenceNode):
                return self.fail(node, key, self.value(node), type_name(tp))
            for i, item in enumerate(node.value):
                self.check(item, arg, f"{key}[{i}]")
            return
        if tp in (float, int, bool, str):
            return self.check_scalar(node, tp, key)
        # Any other type (e.g. Drake's Rgba): yaml_load_typed checks it.

    def value(self, node):
        """The value as the file writes it (a list or a mapping as YAML's flow form, e.g. [3.0])."""
        if isinstance(node, yaml.ScalarNode):
            return _scalar(node)
        text = yaml.safe_dump(yaml.safe_load(yaml.serialize(node)), default_flow_style=True).strip()
        return text if len(text) <= 80 else text[:77] + "..."

    def check_scalar(self, node, tp, key):
        if not isinstance(node, yaml.ScalarNode):
            return self.fail(node, key, self.value(node), f"a {type_name(tp)}")
        v = _scalar(node)
        if tp is str:
            if v is None or isinstance(v, (list, dict)):
                self.fail(node, key, v, "a string")
            return
        if tp is bool:
            if not isinstance(v, bool):
                self.fail(node, key, v, "true or false")
            return
        if isinstance(v, bool) or v is None:
            return self.fail(node, key, v, f"a {type_name(tp)}")
        if tp is int:
            if isinstance(v, int) or (isinstance(v, float) and v.is_integer()) or self._int_text(v):
                return
            return self.fail(node, key, v, "a whole number")
        try:  # float: YAML 1.1 reads 1e3 as a string; Drake reads it as a number, and so do we
            x = float(v)
        except (TypeError, ValueError):
            return self.fail(node, key, v, "a number in SI units, without a unit (e.g. 0.005 for 5 ms)")
        if isinstance(v, str) and math.isnan(x) and v.strip().lower() not in (".nan", "nan"):
            self.fail(node, key, v, "a number")

    @staticmethod
    def _int_text(v):
        try:
            return isinstance(v, str) and float(v).is_integer() and str(int(float(v))) == v.strip()
        except ValueError:
            return False

    def check_variant(self, node, variants, key):
        """A variant (a union of dataclasses, as Drake's): chosen by the node's YAML tag (``!Serial``),
        the first without one; its keys checked as that variant's."""
        tags = {f"!{v.__name__}": v for v in variants}
        names = ", ".join(tags)
        tag = _variant_tag(node)
        if tag is None and not isinstance(node, yaml.MappingNode):
            return self.fail(node, key, self.value(node), f"one of the variants {names}, written with its tag (e.g. {key}: "
                                                          f"{next(iter(tags))} {{...}})")
        if tag is not None and tag not in tags:
            near = difflib.get_close_matches(tag, list(tags), n=1, cutoff=0.5)
            return self.fail(node, key, tag, f"one of the variants {names}" + (f" (did you mean {near[0]}?)" if near else ""),
                             f"{key}: unknown variant {tag}; expected one of {names}" + (f" (did you mean {near[0]}?)" if near else ""))
        variant = tags[tag] if tag else variants[0]
        if isinstance(node, yaml.ScalarNode) and node.value == "":
            return self.fail(node, key, tag, f"{tag} {{}} for the variant's defaults, or {tag} {{key: value, ...}}",
                             f"{key}: {tag} without a mapping; write {tag} {{}} for its defaults")
        return self.check_mapping(node, variant, _fields_of(variant), key, f"!{variant.__name__}")

    def check_mapping(self, node, tp, fields, key, variant=None):
        if not isinstance(node, yaml.MappingNode):
            return self.fail(node, key, self.value(node), f"a mapping of {tp.__name__}'s keys")
        seen = {}
        for k_node, v_node in node.value:
            name = _scalar(k_node)
            path = f"{key}.{name}" if key else str(name)
            if name in seen:  # (YAML would keep the last silently)
                self.fail(k_node, path, name, "each key once", f"{path} is written twice (line {seen[name]} and here): "
                                                                "YAML would keep the last one; remove one")
            seen[name] = k_node.start_mark.line + 1
            if name not in fields:
                near = difflib.get_close_matches(str(name), list(fields), n=1, cutoff=0.6)
                hint = f"did you mean {(key + '.') if key else ''}{near[0]}? " if near else ""
                section = (f"{key} ({variant})" if variant else f"{key} ({tp.__name__})") if key else f"the top level ({tp.__name__})"
                expected = f"one of the keys of {section}: {', '.join(fields)}"
                self.fail(k_node, path, name, expected, f"unknown key {path!r}; {hint}{expected}")
            self.check(v_node, fields[name], path)


def check_yaml(text: str, schema, source: str = "<string>", prefix: str = "") -> None:
    """Raise YamlSchemaError for the first place in ``text`` that does not fit ``schema`` (a
    dataclass), or for broken YAML (with the line and column the parser gives)."""
    try:
        node = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None) or getattr(err, "context_mark", None)
        problem = getattr(err, "problem", None) or str(err).splitlines()[0]
        context = getattr(err, "context", None)
        detail = f"{problem}{', ' + context if context else ''}"
        raise YamlSchemaError(source, prefix, "broken YAML", "valid YAML", (mark.line + 1) if mark else 0,
                              (mark.column + 1) if mark else 0, f"not valid YAML: {detail}") from err
    if node is None:
        if prefix:
            return
        raise YamlSchemaError(source, "the file", "empty" if not text.strip() else "comments only", "a mapping of scenario keys "
                              "(e.g. name: ..., robot: !Puu3 {}, controller: {...}; every key may be left at its default, but "
                              "the file must say at least one, or be {})", 1, 1,
                              "the scenario file has no keys (empty or comments only): write {} for every default")
    _Checker(source).check(node, schema, prefix)


def _node_at(node, key: str):
    """The deepest node of a composed YAML document along the dotted ``key`` (``a.b[2].c``), and
    whether it is the key's own node (False: an ancestor, the key itself is not in the file)."""
    parts = [p for p in re.split(r"\.|(\[\d+\])", key) if p]
    for part in parts:
        child = None
        if part.startswith("[") and isinstance(node, yaml.SequenceNode):
            i = int(part[1:-1])
            child = node.value[i] if i < len(node.value) else None
        elif isinstance(node, yaml.MappingNode):
            child = next((v for k, v in reversed(node.value) if _scalar(k) == part), None)  # a repeated key: the last wins
        if child is None:
            return node, False
        node = child
    return node, True


def locate(err: ConfigError, text: str, source: str) -> YamlSchemaError:
    """``err`` (a ConfigError naming a dotted scenario key) with the file, line and column where
    the key is written in ``text``; for a key the file does not set (a default), the line of the
    nearest section it does set, said as such."""
    if isinstance(err, YamlSchemaError):
        return err
    try:
        root = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.YAMLError:
        root = None
    node, own = _node_at(root, err.parameter) if root is not None else (None, False)
    what = None
    if node is not None and not own:
        what = f"{err.parameter} = {err.value!r} (not set in the file: its default or a derived value): expected {err.expected}"
    mark = node.start_mark if node is not None and (own or node is not root) else None
    return YamlSchemaError(source, err.parameter, err.value, err.expected, (mark.line + 1) if mark else 0,
                           (mark.column + 1) if mark else 0, what)
