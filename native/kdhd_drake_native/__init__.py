"""The compiled impedance laws of kdhd-drake (C++17, Eigen, Pinocchio, nanobind).

Not used on its own: :mod:`kdhd_drake.core.compiled` builds a :class:`Law` from a Python
``ImpedanceControlLaw``, which is its specification.
"""

from ._laws import Law

__all__ = ["Law"]
