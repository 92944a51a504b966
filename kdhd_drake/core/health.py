"""The health check a controller makes in its own sample, on what the sample computed (q, the pose
x, the Jacobian): a joint at its limit, a singular arm, a leg out of its stroke or cone. The robot
gives it (:meth:`~kdhd_drake.robots.base.Robot.controller_health`); the compiled call makes the
same check where J and the pose already are (``native/``: ``Kinematics::health``, the codes below
as ``FaultCode``, held equal by a test), and only a fault reaches Python, which says it in words.
What a controller cannot see (the 3-PUU's and the Stewart platform's loop closure, the plant's own
state) stays with the plant's observer."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Optional

import numpy as np

# The fault codes (the compiled call's FaultCode, in this order).
FAULT_CODES = ("healthy", "joint_limit", "singular", "leg_stroke", "leg_cone", "near_singular")
HEALTHY, JOINT_LIMIT, SINGULAR, LEG_STROKE, LEG_CONE, NEAR_SINGULAR = range(len(FAULT_CODES))


@dataclass(frozen=True)
class Fault:
    """What a check found: its code (:data:`FAULT_CODES`), the joint or leg it names (0-based; -1:
    none) and the value that broke the limit."""

    code: int
    index: int = -1
    value: float = 0.0


@dataclass(frozen=True)
class HealthCheck:
    """A robot's check for its controller: ``check(q, x)`` -> a :class:`Fault` or None (the Python
    specification), ``words(fault)`` what to say, ``limits`` the same limits as a vector for the
    compiled twin; made every ``every`` samples from a run's first (the first included). (A q that
    is not finite never reaches it: it has no pose, a WorkspaceError of the law.)"""

    every: int
    limits: np.ndarray
    check: Callable[[np.ndarray, np.ndarray], Optional[Fault]]
    words: Callable[[Fault], str]


def samples_between_checks(check_period: float, Ts: float) -> int:
    """health.check_period in whole samples of Ts (at least 1)."""
    return max(1, int(round(check_period / Ts)))
