"""Config fields that carry their own documentation: a short description and a unit beside each
field, where it is declared, from which the scenario keys page and the error messages are made
(as Drake documents each field of its config structs where it is declared)."""

from __future__ import annotations

import dataclasses


def documented(default=dataclasses.MISSING, *, doc: str, unit: str = "", factory=dataclasses.MISSING):
    """A dataclass field with ``doc`` (what it is, one or two sentences) and ``unit`` (SI, "" for a
    number without one or a name) in its metadata; ``factory`` for a mutable default."""
    return dataclasses.field(default=default, default_factory=factory, metadata={"doc": doc, "unit": unit})


def field_doc(cls, name: str) -> tuple[str, str]:
    """(doc, unit) of field ``name`` of the dataclass ``cls``; ("", "") where it has none."""
    f = {f.name: f for f in dataclasses.fields(cls)}[name]
    return f.metadata.get("doc", ""), f.metadata.get("unit", "")


def with_resolved_types(cls):
    """A dataclass decorator: each field's type as a type, not the string that ``from __future__
    import annotations`` leaves (Drake's YAML reads a variant's fields by their types)."""
    import typing

    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        f.type = hints[f.name]
    cls.__annotations__ = {name: hints[name] for name in cls.__dict__.get("__annotations__", {})}
    return cls


def variants_of(tp) -> list:
    """The dataclasses of a union of several dataclasses (``Optional`` or not): a variant chosen in
    YAML by its tag, as Drake's (``robot: !Serial {...}``); [] for any other type."""
    import types
    import typing

    if typing.get_origin(tp) not in (typing.Union, types.UnionType):
        return []
    args = [a for a in typing.get_args(tp) if a is not type(None)]
    return args if len(args) > 1 and all(dataclasses.is_dataclass(a) for a in args) else []
