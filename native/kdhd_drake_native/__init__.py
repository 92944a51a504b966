"""The compiled impedance laws of kdhd-drake (C++17, Eigen, Pinocchio, nanobind).

Not used on its own: :mod:`kdhd_drake.core.compiled` builds a :class:`Law` from a Python
``ImpedanceControlLaw``, which is its specification; :mod:`kdhd_drake.app.bus.controller` answers
the bus's statuses with a :class:`BusAnswerer` around one.
"""

from ._laws import (BEYOND, CLOCK_BACK, CLOCK_JUMP, NO_POSE, REPEAT, UNREADABLE, BusAnswerer, Fault, Law, Nullspace, Orientation, Task,
                    puu3_closure, sample_of)

__all__ = ["Law", "BusAnswerer", "REPEAT", "CLOCK_BACK", "CLOCK_JUMP", "UNREADABLE", "NO_POSE", "BEYOND", "Task", "Orientation",
           "Nullspace", "Fault", "puu3_closure", "sample_of"]
