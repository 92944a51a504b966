"""The documentation site's generated references, so that they cannot drift from the code: every
scenario key from the schema's dataclasses (type, default, unit and docstring, nested; Drake's own
configs by link) and every CLI subcommand from the argument parsers."""

from __future__ import annotations

import dataclasses
import typing

DRAKE_CONFIG_DOCS = {
    "MultibodyPlantConfig": "https://drake.mit.edu/doxygen_cxx/structdrake_1_1multibody_1_1_multibody_plant_config.html",
    "SimulatorConfig": "https://drake.mit.edu/doxygen_cxx/structdrake_1_1systems_1_1_simulator_config.html",
    "VisualizationConfig": "https://drake.mit.edu/doxygen_cxx/structdrake_1_1visualization_1_1_visualization_config.html",
}


def _default(f) -> str:
    if f.default is not dataclasses.MISSING:
        return repr(f.default)
    if f.default_factory is not dataclasses.MISSING:
        try:
            v = f.default_factory()
        except Exception:  # noqa: BLE001
            return ""
        if dataclasses.is_dataclass(v) or type(v).__name__ in DRAKE_CONFIG_DOCS:
            return "(section)"
        return repr(v)
    return ""


def scenario_keys(cls=None, prefix: str = "") -> list[tuple]:
    """[(dotted key, type, default, unit, doc)] of every key of the Scenario schema, nested; doc
    and unit as each field declares them (:func:`~kdhd_drake.core.fields.documented`)."""
    from ..core.fields import field_doc, variants_of
    from ..scenario.schema import Scenario
    from ..scenario.yaml_check import type_name

    cls = cls or Scenario
    hints = typing.get_type_hints(cls)
    rows = []
    for f in dataclasses.fields(cls):
        tp = hints.get(f.name, typing.Any)
        key = f"{prefix}{f.name}"
        doc, unit = field_doc(cls, f.name)
        inner = typing.get_args(tp)[0] if typing.get_origin(tp) is list and typing.get_args(tp) else tp
        optional = [a for a in typing.get_args(tp) if a is not type(None)] if typing.get_origin(tp) is typing.Union else []
        if len(optional) == 1 and dataclasses.is_dataclass(optional[0]):  # an optional section (null: none)
            inner = optional[0]
        name = getattr(inner, "__name__", "")
        if name in DRAKE_CONFIG_DOCS:
            rows.append((key, name, "(Drake's config)", "", f"Drake's [`{name}`]({DRAKE_CONFIG_DOCS[name]}): {doc}".strip()))
            default = f.default_factory()
            for g in type(default).__fields__:
                rows.append((f"{key}.{g.name}", type_name(g.type, words=False), repr(getattr(default, g.name)), "",
                             f"see [`{name}`]({DRAKE_CONFIG_DOCS[name]})"))
            continue
        variants = variants_of(tp)
        if variants:  # a tagged variant (the robot): each variant's keys under it, said whose they are
            tags = ", ".join(f"`!{v.__name__}`" for v in variants)
            default = f"!{type(f.default_factory()).__name__} {{}}" if f.default is dataclasses.MISSING else repr(f.default)
            rows.append((key, "variant", default, unit, f"{doc} The variants: {tags}."))
            for v in variants:
                rows += [(k, t, d, u, f"`!{v.__name__}`: {w}") for k, t, d, u, w in scenario_keys(v, f"{key}.")]
            continue
        rows.append((key, type_name(tp, words=False), _default(f), unit, doc))
        if dataclasses.is_dataclass(inner):
            rows += scenario_keys(inner, f"{key}[i]." if typing.get_origin(tp) is list else f"{key}.")
    return rows


def scenario_reference_markdown() -> str:
    """The scenario keys page: one table per top-level section, each key with its type, default,
    unit and description as the field declares them."""
    esc = lambda t: str(t).replace("|", "\\|")  # noqa: E731
    lines = ["# Scenario reference", "",
             "Every key of a scenario YAML file (`kdhd_drake.scenario.schema.Scenario`), generated from the "
             "dataclasses' field declarations when the site is built. Nested keys are dotted (`controller.k_P`); "
             "`[i]` is an item of a list. Every value is SI; vectors are in the world frame W (`_W`) or the "
             "principal frame P (`_P`).", ""]
    rows = scenario_keys()
    sections = {k.split(".")[0].split("[")[0] for k, *_ in rows if "." in k}
    rows.sort(key=lambda r: r[0].split(".")[0].split("[")[0] in sections)  # the plain top-level keys first (stable)
    section = None
    for key, tp, default, unit, doc in rows:
        top = key.split(".")[0].split("[")[0]
        top = top if top in sections else "top level"
        if top != section:
            section = top
            title = "The top level" if top == "top level" else f"`{top}`"
            lines += ["", f"## {title}", "", "| key | type | default | unit | what |", "|---|---|---|---|---|"]
        lines.append(f"| <code class=\"key\">{key}</code> | {esc(tp)} | `{esc(default)}` | {esc(unit)} | {esc(doc)} |")
    return "\n".join(lines) + "\n"


def cli_commands() -> dict:
    """{subcommand: its argparse parser} of ``kdhd-drake``."""
    import argparse

    from .cli import build_parser

    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(sub.choices)


def cli_reference_markdown() -> str:
    from .cli import build_parser

    parser = build_parser()
    lines = ["# Command-line reference", "", "Generated from `kdhd-drake`'s argument parsers when the site is built.", "",
             "```text", parser.format_help().rstrip(), "```", ""]
    for name, p in cli_commands().items():
        lines += [f"## `kdhd-drake {name}`", "", "```text", p.format_help().rstrip(), "```", ""]
    return "\n".join(lines)
