"""Meshcat recordings saved as self-contained HTML pages: case A's KD and KDHD side by side
(:func:`record_runs`), any robot's logged states (:func:`record_states`, the interactive mode's
record), and a scenario simulated with Drake's visualizers (:func:`record_scenario`).

A replay uses the logged plant states of runs already simulated (no new simulation): each robot
gets its own plant and SceneGraph, and each frame sets the plant positions and publishes the
visualizers while they record.
"""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
from pydrake.math import RigidTransform
from pydrake.systems.framework import DiagramBuilder

from .outputs import atomic_write_text

SPACING_M = 1.0  # the robots' bases are this far apart along x (left to right in the default view)
FRAME_RATE_HZ = 50.0
BASE_HEIGHT_M = 0.9  # the base plane is drawn this high, so the hanging robot clears the grid


def offline_meshcat():
    """A Meshcat on localhost only, for a recording whose HTML is what is kept: its "listening for
    connections" message is not logged (nobody is meant to connect)."""
    from pydrake.geometry import Meshcat, MeshcatParams

    log = logging.getLogger("drake")
    level = log.level
    log.setLevel(logging.WARNING)
    try:
        return Meshcat(MeshcatParams(host="localhost"))
    finally:
        log.setLevel(level)


def record_runs(path, runs: dict, frame_rate=FRAME_RATE_HZ) -> str:
    """Write an offline-playable HTML recording of ``runs`` ({label: Signals}) to ``path``, side by
    side, the bases lifted above Meshcat's ground grid."""
    record_states(path, {label: (sig.resolved, sig.t, sig.plant_state) for label, sig in runs.items()}, frame_rate,
                  spacing_m=SPACING_M, base_height_m=BASE_HEIGHT_M)
    return Path(path).name


def record_scenario(path, scenario, camera_W, target_W, lift_m: float = 0.0, contact_newtons_per_meter=None) -> None:
    """Simulate ``scenario`` with Drake's visualizers (ApplyVisualizationConfig; proximity and
    inertia off, contact forces at ``contact_newtons_per_meter``) into an offline Meshcat page at
    ``path``: the scene lifted by ``lift_m`` (above Meshcat's ground grid), the camera at
    ``camera_W`` looking at ``target_W`` (W frame, before the lift)."""
    from ..scenario.diagram import CONTACT_NEWTONS_PER_METER, build_diagram
    from ..scenario.files import with_changes
    from ..scenario.run import simulate

    s = with_changes(scenario, {"visualization.publish_proximity": False, "visualization.publish_inertia": False})
    meshcat = offline_meshcat()
    handles = build_diagram(s, meshcat=meshcat, contact_newtons_per_meter=contact_newtons_per_meter or CONTACT_NEWTONS_PER_METER)
    meshcat.StartRecording(frames_per_second=50.0)
    simulate(s, handles)
    meshcat.StopRecording()
    meshcat.PublishRecording()
    meshcat.SetTransform("/drake", RigidTransform([0.0, 0.0, lift_m]))
    lift = np.array([0.0, 0.0, lift_m])
    meshcat.SetCameraPose(np.asarray(camera_W, dtype=float) + lift, np.asarray(target_W, dtype=float) + lift)
    atomic_write_text(path, meshcat.StaticHtml())


def record_states(path, runs: dict, frame_rate=FRAME_RATE_HZ, spacing_m: float = 0.0, base_height_m: float = 0.0) -> None:
    """An offline-playable HTML recording, at ``path``, of robots replayed from their logged plant
    states (no simulation): ``runs`` = {label: (ResolvedScenario, times, plant states as rows)}, each
    robot its own plant (its ``Robot.add_plant``) and Meshcat visualizer, ``spacing_m`` apart along x
    and ``base_height_m`` up. The recording's time starts at 0 at the first row."""
    from pydrake.geometry import MeshcatVisualizer, MeshcatVisualizerParams

    meshcat = offline_meshcat()
    builder = DiagramBuilder()
    robots, visualizers = {}, []
    for label, (resolved, _, _) in runs.items():
        robots[label] = resolved.robot.add_plant(builder, resolved.scenario.plant_config, prefix=f"{label}_")
        visualizers.append(MeshcatVisualizer.AddToBuilder(
            builder, robots[label].scene_graph, meshcat, MeshcatVisualizerParams(prefix=label)))
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    for v in visualizers:
        v.StartRecording(False)  # record frames only, do not also send them live
    times = np.asarray(next(iter(runs.values()))[1], dtype=float)
    stride = max(1, int(round(1.0 / (frame_rate * (times[1] - times[0]))))) if len(times) > 1 else 1
    for k in range(0, len(times), stride):
        context.SetTime(times[k] - times[0])
        for label, (_, _, states) in runs.items():
            plant = robots[label].plant
            plant.SetPositions(plant.GetMyMutableContextFromRoot(context), states[k][:plant.num_positions()])
        for v in visualizers:
            v.ForcedPublish(v.GetMyContextFromRoot(context))
    for v in visualizers:
        v.StopRecording()
        v.PublishRecording()
    # (set after the visualizers' initialization, which clears their paths)
    for k, label in enumerate(runs):
        meshcat.SetTransform(f"/drake/{label}", RigidTransform([(k - (len(runs) - 1) / 2) * spacing_m, 0.0, base_height_m]))
    atomic_write_text(path, meshcat.StaticHtml())
