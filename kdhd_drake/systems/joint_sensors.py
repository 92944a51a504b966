"""What a real controller sees of a plant: chosen joints' positions and velocities."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Demultiplexer, MatrixGain


class JointSensors(Diagram):
    """Positions q and velocities q_dot of single-coordinate ``joints`` of ``plant``, in order.

    Input ``plant_state`` (the plant's whole state); outputs ``q_measured`` and ``q_dot_measured``
    (one entry per joint). Built from Drake's MatrixGain (a selection matrix) and Demultiplexer, so
    it costs no Python per evaluation. ``q_index`` and ``v_index`` say where each joint's position
    and velocity are in the plant state it reads, for a system that reads that state itself (the
    impedance controller, one port read a sample); ``state_port``, set by :func:`add_joint_sensors`,
    is the output port it reads.
    """

    def __init__(self, plant, joints):
        super().__init__()
        nq, nv, n = plant.num_positions(), plant.num_velocities(), len(joints)
        select = np.zeros((2 * n, nq + nv))
        for k, j in enumerate(joints):
            select[k, j.position_start()] = 1.0
            select[n + k, nq + j.velocity_start()] = 1.0
        self.q_index = np.array([j.position_start() for j in joints], dtype=int)
        self.v_index = np.array([nq + j.velocity_start() for j in joints], dtype=int)
        self.state_size = nq + nv
        self.state_port = None
        builder = DiagramBuilder()
        gain = builder.AddNamedSystem("select", MatrixGain(select))
        demux = builder.AddNamedSystem("split", Demultiplexer([n, n]))
        builder.Connect(gain.get_output_port(), demux.get_input_port())
        builder.ExportInput(gain.get_input_port(), "plant_state")
        builder.ExportOutput(demux.get_output_port(0), "q_measured")
        builder.ExportOutput(demux.get_output_port(1), "q_dot_measured")
        builder.BuildInto(self)


def add_joint_sensors(builder, name: str, plant, joints, state_port) -> JointSensors:
    """A :class:`JointSensors` named ``name`` in ``builder``, reading ``state_port`` (the plant's
    state, or its model instance's where that is the whole state)."""
    sensors = builder.AddNamedSystem(name, JointSensors(plant, joints))
    builder.Connect(state_port, sensors.GetInputPort("plant_state"))
    sensors.state_port = state_port
    return sensors
