"""The task space of a robot: how its end-effector pose is written, and which of its motions the
impedance controls. One description for every robot (pure NumPy).

Ordering and frames, once for the whole package. A spatial vector is in Drake's order [w; v]:
angular part first, then translational, in the world frame W (the angular velocity w_W and the
velocity v_W of the end-effector point; a wrench [tau_W; f_W] about that point). A task space
controls a *selection* of those six coordinates, by their indices into [w; v]:

=============== ========================= ============================= =======================
task space      pose x (what FK returns)  error, twist, wrench (order)  selection of [w; v]
=============== ========================= ============================= =======================
``translation`` p_W (3)                   x, y, z                       (3, 4, 5)
``schoenflies`` p_W, yaw about z_W (4)    x, y, z, yaw                  (3, 4, 5, 2)
``pose``        quaternion (w, x, y, z),  rx, ry, rz, x, y, z           (0, 1, 2, 3, 4, 5)
                then p_W (7)
=============== ========================= ============================= =======================

The error of the desired pose x_d from the measured x: p_d - p for the translation; the yaw
difference wrapped to [-pi, pi); for a full pose [e_R; p_d - p], e_R the orientation error of
:func:`~kdhd_drake.core.rotation.orientation_error` (rotation vector or quaternion vector part).
The gains, the damping and the fractional filter act on this error vector, of ``num_e`` entries.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .checks import check_choice
from .errors import ConfigError
from .rotation import ORIENTATION_ERRORS, orientation_error

SPATIAL = ("rx", "ry", "rz", "x", "y", "z")  # [w; v], Drake's order
TASK_SPACES = ("translation", "schoenflies", "pose")


def wrap_angle(a):
    """Angle(s) wrapped to [-pi, pi)."""
    return (np.asarray(a) + math.pi) % (2 * math.pi) - math.pi


@dataclass(frozen=True)
class TaskSpace:
    """A robot's task space (see the module docstring): ``name``, ``selection`` (indices into the
    spatial [w; v] of the controlled coordinates) and, for a full pose, the ``orientation_error``.
    ``size``: a translation of fewer coordinates (1: x only, 2: x and y), for a model of lower dimension."""

    name: str
    orientation_error: str = "rotation_vector"
    size: int = 3

    def __post_init__(self):
        check_choice(self.name, "task space", TASK_SPACES)
        check_choice(self.orientation_error, "orientation_error", ORIENTATION_ERRORS)
        if self.size not in (1, 2, 3) or (self.size != 3 and self.name != "translation"):
            raise ConfigError("task space size", self.size, "1, 2 or 3 coordinates of a translation")

    @cached_property  # (read at every sample: computed once)
    def selection(self) -> tuple:
        return {"translation": (3, 4, 5)[:self.size], "schoenflies": (3, 4, 5, 2), "pose": (0, 1, 2, 3, 4, 5)}[self.name]

    @cached_property  # (read at every sample: computed once)
    def num_e(self) -> int:
        """Size of the error, twist, wrench and gains."""
        return len(self.selection)

    @cached_property  # (read at every sample: computed once)
    def pose_size(self) -> int:
        """Size of the pose x (the reference x_d, the forward kinematics)."""
        return {"translation": self.size, "schoenflies": 4, "pose": 7}[self.name]

    @cached_property
    def full_pose(self) -> bool:
        """The whole pose: an orientation on SO(3) (a quaternion in x, three rotational coordinates)."""
        return self.name == "pose"

    @cached_property
    def yaw(self) -> bool:
        """Schoenflies motion: one rotational coordinate, the yaw about z_W (in x and in e)."""
        return self.name == "schoenflies"

    def position(self, x) -> np.ndarray:
        """The position part of a pose x (the tool point or platform origin in W)."""
        x = np.asarray(x)
        return x[4:7] if self.full_pose else x[:min(3, self.size)]

    def translation_error(self, e) -> np.ndarray:
        """The translational coordinates of an error (or twist, wrench) in the task coordinates."""
        return np.asarray(e)[~self.rotational]

    def rotation_error(self, e) -> np.ndarray:
        """The rotational coordinates of an error (a rotation vector for a full pose, the yaw)."""
        return np.asarray(e)[self.rotational]

    @property
    def rotational(self) -> np.ndarray:
        """Which error coordinates are rotations (rad) rather than translations (m)."""
        return np.array([i < 3 for i in self.selection])

    @property
    def error_components(self) -> tuple:
        """Names of the error (and twist, wrench) coordinates."""
        return tuple("yaw" if (self.name == "schoenflies" and i == 2) else SPATIAL[i] for i in self.selection)

    @property
    def pose_components(self) -> tuple:
        """Names and units of the pose coordinates."""
        if self.name == "translation":
            return (("x", "m"), ("y", "m"), ("z", "m"))[:self.size]
        if self.name == "schoenflies":
            return (("x", "m"), ("y", "m"), ("z", "m"), ("yaw", "rad"))
        return (("qw", ""), ("qx", ""), ("qy", ""), ("qz", ""), ("x", "m"), ("y", "m"), ("z", "m"))

    def units(self, linear: str, angular: str) -> list:
        """[(component, unit)] of the error coordinates with the given linear and angular units."""
        return [(c, angular if r else linear) for c, r in zip(self.error_components, self.rotational)]

    def error(self, x_d, x) -> np.ndarray:
        """e = x_d (-) x: the desired pose relative to the measured one, W frame."""
        if self.name == "translation":
            return np.subtract(x_d, x, dtype=float)
        x_d, x = np.asarray(x_d, dtype=float), np.asarray(x, dtype=float)
        if self.name == "schoenflies":
            e = x_d - x
            e[3] = wrap_angle(e[3])
            return e
        return np.concatenate([orientation_error(x_d[:4], x[:4], self.orientation_error), x_d[4:] - x[4:]])

    def select(self, spatial) -> np.ndarray:
        """The controlled coordinates of a spatial 6-vector (or of the rows of a 6 x n matrix)."""
        return np.asarray(spatial)[list(self.selection)]

    def generalized_force(self, force_W, torque_W) -> np.ndarray:
        """An external wrench (F_W, torque_W) on the end effector in the task coordinates."""
        return self.select(np.concatenate([np.asarray(torque_W, dtype=float), np.asarray(force_W, dtype=float)]))
