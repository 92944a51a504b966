"""Kinematics and statics of the Gough–Stewart platform (6-UPS), pure NumPy.

World frame W = the base frame: origin at the centre of the base joints' circle, z up. Leg i runs
from its base joint A_i (a universal joint, on the base) to its platform joint B_i (a spherical
joint, on the platform); its actuated prismatic joint sets its length q_i = |B_i - A_i|.

* A_i = R_b (cos a_i, sin a_i, 0): base joints on a circle of radius R_b, in pairs at +-10 deg about
  0, 120, 240 deg;
* B_i = p + R b_i, b_i = r_p (cos c_i, sin c_i, 0) in the platform frame P: platform joints on a
  circle of radius r_p, in pairs at +-10 deg about 60, 180, 300 deg; leg i joins each base joint to
  the nearest platform joint of the neighbouring pair.

The pose x = [quaternion of R_WP (w, x, y, z); p_W] (the task space ``pose``). Inverse kinematics
is closed form: q_i = |p + R b_i - A_i|. Its Jacobian maps the platform's twist [w; v] (W frame, at
its origin) to the leg rates: q_dot_i = n_i . (v + w x R b_i), so row i is [(R b_i x n_i)^T, n_i^T]
with n_i the leg's unit vector. Forward kinematics is Newton's method on the inverse kinematics,
from a guess (the previous sample's pose). Gravity compensation follows from the potential of the
platform and legs by virtual work, tau_g = J_p^-T dV/dxi.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .control import RobotKinematics
from .errors import WorkspaceError
from .fields import documented, with_resolved_types
from .linalg import solve
from .rotation import axis_angle_to_matrix, matrix_to_quat, quat_to_matrix
from .task_space import TaskSpace

G = 9.81  # m/s^2


@with_resolved_types
@dataclass
class StewartDesign:
    """The platform's design, SI units and degrees (the reference design by default): each field
    declared here once, with its unit; :func:`geometry_of` derives the frozen :class:`StewartGeometry`."""

    base_radius: float = documented(0.20, unit="m", doc="The circle of the base joints, in pairs at +-pair_half_angle_deg about 0, 120 and 240 deg.")
    platform_radius: float = documented(0.10, unit="m", doc="The circle of the platform joints, in pairs about 60, 180 and 300 deg.")
    pair_half_angle_deg: float = documented(10.0, unit="deg", doc="Half the angle between the two joints of a pair.")
    home_height: float = documented(0.30, unit="m", doc="The home pose's height above the base (level).")
    m_platform: float = documented(3.0, unit="kg", doc="The platform's mass, a uniform disc.")
    platform_disc_radius: float = documented(0.12, unit="m", doc="The platform disc's radius.")
    platform_thickness: float = documented(0.01, unit="m", doc="The platform disc's thickness.")
    m_cylinder: float = documented(0.8, unit="kg", doc="Each leg's cylinder mass (uniform, from its base joint).")
    cylinder_length: float = documented(0.20, unit="m", doc="Each leg's cylinder length.")
    m_rod: float = documented(0.4, unit="kg", doc="Each leg's rod mass (uniform, to its platform joint).")
    rod_length: float = documented(0.20, unit="m", doc="Each leg's rod length.")
    stroke_min: float = documented(0.25, unit="m", doc="The shortest leg length.")
    stroke_max: float = documented(0.42, unit="m", doc="The longest leg length.")
    cone_limit_deg: float = documented(50.0, unit="deg", doc="A leg's largest angle from the base normal (its universal joint's cone).")


MAX_CONDITION = 1e3  # a pose with cond(J_p) above this is refused as near-singular


class _GeometryOfDesign:
    """What follows from a design (the joints, the home pose, the platform's inertia), computed once."""

    @cached_property
    def base_angles(self) -> np.ndarray:
        h = self.pair_half_angle_deg
        return np.radians([-h, h, 120 - h, 120 + h, 240 - h, 240 + h])

    @cached_property
    def platform_angles(self) -> np.ndarray:
        h = self.pair_half_angle_deg
        return np.radians([300 + h, 60 - h, 60 + h, 180 - h, 180 + h, 300 - h])

    @cached_property
    def A(self) -> np.ndarray:
        """Base joints A_i (rows), W frame."""
        a = self.base_angles
        return self.base_radius * np.stack([np.cos(a), np.sin(a), np.zeros(6)], axis=1)

    @cached_property
    def b(self) -> np.ndarray:
        """Platform joints b_i (rows), platform frame."""
        c = self.platform_angles
        return self.platform_radius * np.stack([np.cos(c), np.sin(c), np.zeros(6)], axis=1)

    @cached_property
    def home(self) -> np.ndarray:
        """The home pose: level, ``home_height`` above the base."""
        return np.array([1.0, 0.0, 0.0, 0.0, 0.0, 0.0, self.home_height])

    @cached_property
    def platform_inertia(self) -> np.ndarray:
        """Principal inertias of the platform disc about x, y, z [kg m^2]."""
        m, r, h = self.m_platform, self.platform_disc_radius, self.platform_thickness
        return np.array([m * (3 * r * r + h * h) / 12, m * (3 * r * r + h * h) / 12, m * r * r / 2])


# The frozen geometry: the design's fields (declared once, in StewartDesign) and max_condition,
# with what follows from them computed once; hashable, so that it can key caches.
StewartGeometry = dataclasses.make_dataclass(
    "StewartGeometry", [(f.name, f.type, dataclasses.field(default=f.default, metadata=f.metadata))
                        for f in dataclasses.fields(StewartDesign)] + [("max_condition", float, MAX_CONDITION)],
    bases=(_GeometryOfDesign,), frozen=True, module=__name__)
StewartGeometry.__doc__ = "The platform's frozen geometry (:class:`StewartDesign`'s fields and ``max_condition``)."


def geometry_of(design: StewartDesign) -> StewartGeometry:
    """The frozen geometry of a design (the reference design: :data:`DEFAULT_GEOMETRY`)."""
    return StewartGeometry(**{f.name: getattr(design, f.name) for f in dataclasses.fields(StewartDesign)})


DEFAULT_GEOMETRY = StewartGeometry()


def _pose_parts(pose):
    pose = np.asarray(pose, dtype=float)
    return quat_to_matrix(pose[:4]), pose[4:]


def leg_vectors(pose, geom: StewartGeometry = DEFAULT_GEOMETRY) -> np.ndarray:
    """L_i = p + R b_i - A_i (rows), W frame."""
    R, p = _pose_parts(pose)
    return p + geom.b @ R.T - geom.A


def inverse_kinematics(pose, geom: StewartGeometry = DEFAULT_GEOMETRY) -> np.ndarray:
    """q_i = |p + R b_i - A_i|: the six leg lengths [m] of a pose."""
    return np.linalg.norm(leg_vectors(pose, geom), axis=1)


def jacobian(pose, geom: StewartGeometry = DEFAULT_GEOMETRY) -> np.ndarray:
    """J_p (6 x 6), q_dot = J_p [w; v]: row i = [(R b_i x n_i)^T, n_i^T]."""
    R, _ = _pose_parts(pose)
    L = leg_vectors(pose, geom)
    n = L / np.linalg.norm(L, axis=1)[:, None]
    return np.hstack([np.cross(geom.b @ R.T, n), n])


def displace(pose, xi) -> np.ndarray:
    """The pose moved by a twist displacement xi = [dtheta; dp] (W frame): R -> exp(dtheta) R, p -> p + dp."""
    R, p = _pose_parts(pose)
    xi = np.asarray(xi, dtype=float)
    return np.concatenate([matrix_to_quat(axis_angle_to_matrix(xi[:3]) @ R), p + xi[3:]])


def forward_kinematics(q, guess, geom: StewartGeometry = DEFAULT_GEOMETRY, tol: float = 1e-13,
                       max_iter: int = 30) -> np.ndarray:
    """The pose whose leg lengths are ``q``, by Newton's method on the inverse kinematics from
    ``guess`` (a pose); converged when the largest leg-length residual is below ``tol`` [m].
    WorkspaceError if it does not converge within ``max_iter`` iterations or J_p is singular."""
    q = np.asarray(q, dtype=float)
    x = np.asarray(guess, dtype=float)
    for _ in range(max_iter):
        r = inverse_kinematics(x, geom) - q
        if np.max(np.abs(r)) < tol:
            return x
        J = jacobian(x, geom)
        if np.linalg.cond(J) > 1e10:
            break
        x = displace(x, solve(J, -r))
    raise WorkspaceError(f"the leg lengths {np.round(q, 6).tolist()} m give no pose near "
                         f"{np.round(guess, 4).tolist()}: forward kinematics did not converge to {tol:g} m "
                         f"in {max_iter} iterations")


def potential(pose, geom: StewartGeometry = DEFAULT_GEOMETRY) -> float:
    """V = g sum m z of the platform (at its origin), each cylinder (its centre l_c/2 along the leg
    from A_i) and each rod (its centre l_r/2 back from B_i) [J]."""
    R, p = _pose_parts(pose)
    B = p + geom.b @ R.T
    L = B - geom.A
    n = L / np.linalg.norm(L, axis=1)[:, None]
    z_cyl = geom.A[:, 2] + 0.5 * geom.cylinder_length * n[:, 2]
    z_rod = B[:, 2] - 0.5 * geom.rod_length * n[:, 2]
    return G * (geom.m_platform * p[2] + geom.m_cylinder * np.sum(z_cyl) + geom.m_rod * np.sum(z_rod))


def gravity_effort(pose, geom: StewartGeometry = DEFAULT_GEOMETRY, eps: float = 1e-6) -> np.ndarray:
    """tau_g = J_p^-T dV/dxi: the leg forces that hold the platform and legs still against gravity
    (virtual work; dV/dxi by central differences along the six twist directions)."""
    grad = np.array([(potential(displace(pose, eps * d), geom) - potential(displace(pose, -eps * d), geom)) / (2 * eps)
                     for d in np.eye(6)])
    return solve(jacobian(pose, geom).T, grad)


def pose_fault(pose, geom: StewartGeometry = DEFAULT_GEOMETRY):
    """(a :class:`~kdhd_drake.core.health.Fault` or None, cond(J_p)) of a pose: each leg, in order,
    within its stroke, then within its cone; then cond(J_p) at most ``max_condition``. The
    compiled call's twin: ``Stewart::health`` (native/src/parallel.hpp)."""
    from .health import LEG_CONE, LEG_STROKE, NEAR_SINGULAR, Fault

    L = leg_vectors(pose, geom)
    q = np.linalg.norm(L, axis=1)
    for i in range(6):
        if not geom.stroke_min <= q[i] <= geom.stroke_max:
            return Fault(LEG_STROKE, i, float(q[i])), None
        cone = math.degrees(math.acos(max(-1.0, min(1.0, L[i, 2] / q[i]))))
        if cone > geom.cone_limit_deg:
            return Fault(LEG_CONE, i, cone), None
    c = float(np.linalg.cond(jacobian(pose, geom)))
    if c > geom.max_condition:
        return Fault(NEAR_SINGULAR, -1, c), c
    return None, c


def pose_fault_words(fault, geom: StewartGeometry = DEFAULT_GEOMETRY) -> str:
    """What :func:`pose_fault`'s ``fault`` says."""
    from .health import LEG_CONE, LEG_STROKE

    if fault.code == LEG_STROKE:
        return (f"leg {fault.index + 1} would be {fault.value:.4f} m long, outside its stroke "
                f"[{geom.stroke_min:g}, {geom.stroke_max:g}] m")
    if fault.code == LEG_CONE:
        return (f"leg {fault.index + 1} would lean {fault.value:.1f} deg from the base normal, beyond its joint's "
                f"cone of {geom.cone_limit_deg:g} deg")
    return f"the pose is near a singularity: cond(J_p) = {fault.value:.3g} > {geom.max_condition:g}"


def check_pose(pose, geom: StewartGeometry = DEFAULT_GEOMETRY) -> float:
    """cond(J_p) of a reachable pose, or WorkspaceError naming the leg out of stroke, beyond its
    cone, or the near-singularity (:func:`pose_fault`)."""
    fault, c = pose_fault(pose, geom)
    if fault is not None:
        raise WorkspaceError(pose_fault_words(fault, geom))
    return c


class StewartKinematics(RobotKinematics):
    """The controller's view of the platform: x = its pose (task space ``pose``), forward
    kinematics from the previous sample's pose (the home pose before the first)."""

    kind = "parallel"
    num_q = 6

    def __init__(self, geom: StewartGeometry = DEFAULT_GEOMETRY, gravity: bool = False,
                 orientation_error: str = "rotation_vector"):
        self.geom = geom
        self.task = TaskSpace("pose", orientation_error)
        self._gravity = gravity
        self._last = geom.home.copy()

    def reset(self, pose=None) -> None:
        """Start the forward kinematics' guesses from ``pose`` (default: home)."""
        self._last = self.geom.home.copy() if pose is None else np.asarray(pose, dtype=float).copy()

    def forward(self, q):
        self._last = forward_kinematics(q, self._last, self.geom)
        return self._last.copy()

    def jacobian(self, q, x):
        return jacobian(x, self.geom)

    def gravity_effort(self, q, x):
        return gravity_effort(x, self.geom) if self._gravity else np.zeros(6)

    def compile_into(self, native) -> None:
        """This model in a compiled law (:mod:`kdhd_drake.core.compiled`); G and the Newton
        tolerances are this module's."""
        g = self.geom
        native.set_stewart(np.ascontiguousarray(g.A), np.ascontiguousarray(g.b), g.m_platform, g.m_cylinder, g.m_rod,
                           g.cylinder_length, g.rod_length, bool(self._gravity), np.ascontiguousarray(g.home))

    def compiled_start(self, native) -> None:
        """The compiled forward kinematics start from this model's guess (see :meth:`reset`)."""
        native.stewart_start(np.ascontiguousarray(self._last, dtype=float))
