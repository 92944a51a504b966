"""What a real controller sees of a plant: chosen joints' positions and velocities."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Demultiplexer, MatrixGain


class JointSensors(Diagram):
    """Positions q and velocities q_dot of single-coordinate ``joints`` of ``plant``, in order.

    Input ``plant_state`` (the plant's whole state); outputs ``q_measured`` and ``q_dot_measured``
    (one entry per joint). Built from Drake's MatrixGain (a selection matrix) and Demultiplexer, so
    it costs no Python per evaluation.
    """

    def __init__(self, plant, joints):
        super().__init__()
        nq, nv, n = plant.num_positions(), plant.num_velocities(), len(joints)
        select = np.zeros((2 * n, nq + nv))
        for k, j in enumerate(joints):
            select[k, j.position_start()] = 1.0
            select[n + k, nq + j.velocity_start()] = 1.0
        builder = DiagramBuilder()
        gain = builder.AddNamedSystem("select", MatrixGain(select))
        demux = builder.AddNamedSystem("split", Demultiplexer([n, n]))
        builder.Connect(gain.get_output_port(), demux.get_input_port())
        builder.ExportInput(gain.get_input_port(), "plant_state")
        builder.ExportOutput(demux.get_output_port(0), "q_measured")
        builder.ExportOutput(demux.get_output_port(1), "q_dot_measured")
        builder.BuildInto(self)
