"""Build your own diagram from kdhd-drake's systems: a circular reference and a sinusoidal push.

    python examples/custom_diagram.py --out examples_out/custom [--duration 4]

What a user would copy: the robot (add_3puu), the sensors a real controller has (add_slider_sensors,
a JointSensors system), the KDHDc controller (ImpedanceController around the pure-NumPy law), a
reference from Drake's trajectories (TrajectorySource), an external wrench sampled every Ts
(WrenchSource.sampled), loggers (LogVectorOutput) and a Simulator.
"""

import argparse
from pathlib import Path

import numpy as np
from pydrake.multibody.plant import MultibodyPlantConfig
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from kdhd_drake.core.control import ImpedanceControlLaw, Puu3Kinematics
from kdhd_drake.core.impedance import make_gains
from kdhd_drake.robots.puu3 import add_3puu, add_slider_sensors, set_platform_position
from kdhd_drake.systems.impedance_controller import ImpedanceController
from kdhd_drake.systems.wrench_source import WrenchSource

CENTRE_W = np.array([0.0, 0.0, -0.35])  # m
RADIUS = 0.05  # m
PERIOD = 2.0  # s


def circle(duration):
    """x_d(t): a horizontal circle of RADIUS about CENTRE_W, starting at its centre-side point."""
    t = np.linspace(0.0, duration, 201)
    phase = 2 * np.pi * t / PERIOD
    pts = CENTRE_W[:, None] + RADIUS * np.vstack([np.cos(phase) - 1.0, np.sin(phase), np.zeros_like(t)])
    return PiecewisePolynomial.CubicWithContinuousSecondDerivatives(t, pts, np.zeros(3), np.zeros(3))


def push(t):
    """A 20 N push along z_W at 1.5 Hz, and no torque (W frame)."""
    return np.array([0.0, 0.0, 20.0 * np.sin(2 * np.pi * 1.5 * t)]), np.zeros(3)


def build(duration, Ts=0.005, h=0.001):
    builder = DiagramBuilder()
    robot = add_3puu(builder, MultibodyPlantConfig(time_step=h, discrete_contact_approximation="sap"))
    gains = make_gains("KDHDc", [2e3, 2e3, 5e2], comparison="II", Ts=Ts)
    controller = builder.AddSystem(ImpedanceController(ImpedanceControlLaw(gains, Puu3Kinematics())))
    sensors = add_slider_sensors(builder, robot)
    reference = builder.AddSystem(TrajectorySource(circle(duration)))
    wrench = builder.AddSystem(WrenchSource.sampled(robot.plant, robot.platform, push, Ts))
    builder.Connect(sensors.GetOutputPort("q_measured"), controller.GetInputPort("q_measured"))
    builder.Connect(reference.get_output_port(), controller.GetInputPort("x_desired"))
    builder.Connect(controller.GetOutputPort("actuation"), robot.actuation_input_port)
    builder.Connect(wrench.GetOutputPort("spatial_forces"), robot.plant.get_applied_spatial_force_input_port())
    logs = {
        "x_d": LogVectorOutput(reference.get_output_port(), builder, Ts),
        "x": LogVectorOutput(controller.GetOutputPort("x_measured"), builder, Ts),
        "tau": LogVectorOutput(controller.GetOutputPort("actuation"), builder, Ts),
        "F": LogVectorOutput(wrench.GetOutputPort("wrench_W"), builder, Ts),
    }
    return builder.Build(), robot, logs


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="examples_out/custom")
    ap.add_argument("--duration", type=float, default=4.0)
    args = ap.parse_args(argv)
    diagram, robot, logs = build(args.duration)
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    set_platform_position(robot, robot.plant.GetMyMutableContextFromRoot(context), circle(1).value(0).ravel())
    simulator.AdvanceTo(args.duration)
    data = {k: (lg.FindLog(context).sample_times(), lg.FindLog(context).data()) for k, lg in logs.items()}

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.5))
    a.plot(data["x_d"][1][0] * 1e3, data["x_d"][1][1] * 1e3, "k--", label="reference")
    a.plot(data["x"][1][0] * 1e3, data["x"][1][1] * 1e3, label="KDHDc")
    a.set_aspect("equal")
    a.set_xlabel("x_W [mm]")
    a.set_ylabel("y_W [mm]")
    a.legend()
    b.plot(data["x"][0], (data["x"][1][2] - CENTRE_W[2]) * 1e3, label="z_W - centre [mm]")
    b.plot(data["F"][0], data["F"][1][2], label="push F_z [N]")
    b.set_xlabel("t [s]")
    b.legend()
    fig.tight_layout()
    fig.savefig(out / "custom_diagram.png", dpi=110)
    # The controller's x of sample k is logged at t_{k+1} (a logger publishes before the updates).
    err = np.max(np.linalg.norm(data["x"][1][:2, 1:] - data["x_d"][1][:2, :-1], axis=0))
    print(f"wrote {out / 'custom_diagram.png'}; largest horizontal tracking error {err * 1e3:.2f} mm")
    return err


if __name__ == "__main__":
    main()
