"""A Meshcat recording of case A, KD and KDHD side by side, saved as a self-contained HTML page."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from pydrake.math import RigidTransform
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from . import cases
from .outputs import atomic_write_text
from .plant import set_platform_position

SPACING_M = 1.0  # the two robots' bases are this far apart along y


def record_case_a(path, comparison="I", t_ramp=0.5, duration=None) -> str:
    """Simulate KD and KDHD together (two independent plants) and write the recording to ``path``."""
    from pydrake.geometry import Meshcat, MeshcatParams

    from .simulation import add_scenario

    meshcat = Meshcat(MeshcatParams(host="localhost", port=None))
    builder = DiagramBuilder()
    scen = {law: cases.case_a(comparison, law, t_ramp) for law in ("KD", "KDHD")}
    handles = {law: add_scenario(builder, s, prefix=f"{law}_", meshcat=meshcat) for law, s in scen.items()}
    diagram = builder.Build()
    for k, law in enumerate(scen):
        meshcat.SetTransform(f"/drake/{law}", RigidTransform([0.0, (k - 0.5) * SPACING_M, 0.0]))
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    for law, h in handles.items():
        set_platform_position(h.robot, h.robot.plant.GetMyMutableContextFromRoot(ctx), scen[law].trajectory.start_W)
    visualizers = [s for s in diagram.GetSystems() if type(s).__name__.startswith("MeshcatVisualizer")]
    for v in visualizers:
        v.StartRecording()
    sim.AdvanceTo(duration or scen["KD"].end_time)
    for v in visualizers:
        v.StopRecording()
        v.PublishRecording()
    html = meshcat.StaticHtml()
    atomic_write_text(path, html)
    return Path(path).name
