"""Kinematics and statics of the 3-PUU translational parallel robot (paper Section 4, Table 1).

Pure NumPy; no Drake. World frame W = the base frame O(x, y, z): origin at the centre of the base
triangle B1 B2 B3, z along the prismatic axis e. Layout (Figure 2 is missing from our copy of the
paper; this layout reproduces its per-motor forces):

* ``B_i = R u_i`` with ``u_i`` at 240°, 120°, 0° from +x about +z for i = 1, 2, 3;
* ``C_i = B_i + q_i e + d (O - B_i)/R`` (lower U-joint centre, shifted toward O);
* ``A_i = x + r u_i`` (upper U-joint centre on the platform, x = platform origin O');
* ``|A_i - C_i| = l``, the platform hanging below the sliders:
  ``q_i = z + sqrt(l^2 - |h_i|^2)``, ``h_i`` the horizontal part of ``A_i - C_i``.

So the geometry reduces to three spheres of radius l about ``P_i = (rho u_i, q_i)`` with
``rho = R - d - r``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .control import RobotKinematics
from .errors import WorkspaceError
from .task_space import TaskSpace

E_Z = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True)
class Puu3Geometry:
    """Geometrical and inertial parameters of the 3-PUU robot (Table 1). SI units."""

    r: float = 0.0693  # moving platform radius [m]
    R: float = 0.3864  # base platform radius [m]
    d: float = 0.04  # slider centre to lower U-joint centre [m]
    l: float = 0.5  # leg length [m]
    m_platform: float = 5.0  # moving platform, with its three U joints [kg]
    m_leg: float = 1.0  # one leg [kg]
    m_slider: float = 1.5  # one slider, with its U joint [kg]
    angles_deg: tuple = (240.0, 120.0, 0.0)  # directions of B_1, B_2, B_3 about +z from +x
    # A pose is refused when the condition number of J_p exceeds this (near a singularity).
    max_condition: float = 1e3
    # A pose is refused when a leg is this close to horizontal: |h_i| > l cos(min_leg_angle).
    min_leg_elevation_deg: float = 5.0

    @cached_property
    def rho(self) -> float:
        """Horizontal distance of the sphere centres P_i from the z axis: R - d - r [m]."""
        return self.R - self.d - self.r

    @cached_property
    def u(self) -> np.ndarray:
        """Unit vectors u_i of B_i (rows), W frame."""
        a = np.deg2rad(np.asarray(self.angles_deg))
        return np.stack([np.cos(a), np.sin(a), np.zeros(3)], axis=1)

    @cached_property
    def t(self) -> np.ndarray:
        """Horizontal tangents t_i = e x u_i (rows), W frame: the first axis of both U joints."""
        return np.cross(E_Z, self.u)

    @cached_property
    def B(self) -> np.ndarray:
        return self.R * self.u

    @cached_property
    def rho_u_xy(self) -> np.ndarray:
        """rho u_i, horizontal components (rows) [m]."""
        return self.rho * self.u[:, :2]

    @cached_property
    def rho_u_xy_rows(self) -> tuple:
        """rho u_i, horizontal components, as Python floats (the controller's scalar fast path)."""
        return tuple(tuple(row) for row in self.rho_u_xy.tolist())

    @cached_property
    def rho_u0_xy(self) -> tuple:
        """rho u_1, horizontal components, as Python floats (rho * u computed as NumPy does)."""
        return tuple((self.rho * self.u[0, :2]).tolist())

    @cached_property
    def fk_matrix(self) -> np.ndarray:
        """Inverse of the 2x2 matrix 2 rho (u_i - u_1), i = 2, 3 (horizontal parts) of the FK."""
        U = self.u[:, :2]
        return np.linalg.inv(2.0 * self.rho * (U[1:] - U[0]))

    @cached_property
    def total_moving_mass(self) -> float:
        return self.m_platform + 3 * (self.m_leg + self.m_slider)


DEFAULT_GEOMETRY = Puu3Geometry()


def _as_position(x, name="x") -> np.ndarray:
    x = np.asarray(x, dtype=float)
    if x.shape != (3,) or not np.all(np.isfinite(x)):
        raise WorkspaceError(f"{name} = {np.asarray(x).tolist()}: expected three finite coordinates [m]")
    return x


def horizontal_offsets(x, geom: Puu3Geometry = DEFAULT_GEOMETRY) -> np.ndarray:
    """h_i: horizontal part of A_i - C_i (rows), W frame [m]."""
    x = np.asarray(x, dtype=float)
    h = x[None, :] - geom.rho * geom.u
    h[:, 2] = 0.0
    return h


def leg_heights(x, geom: Puu3Geometry = DEFAULT_GEOMETRY, *, check: bool = True) -> np.ndarray:
    """s_i = sqrt(l^2 - |h_i|^2): vertical extent of each leg [m]; raise outside the workspace."""
    h = horizontal_offsets(x, geom)
    s2 = geom.l**2 - np.sum(h**2, axis=1)
    if check:
        s_min = geom.l * math.sin(math.radians(geom.min_leg_elevation_deg))
        bad = np.flatnonzero(s2 < s_min**2)
        if bad.size:
            i = int(bad[0])
            raise WorkspaceError(
                f"x = {np.round(np.asarray(x), 6).tolist()} m is outside the workspace: leg {i + 1} "
                f"would need a horizontal reach of {math.sqrt(np.sum(h[i] ** 2)):.4f} m, more than "
                f"l cos({geom.min_leg_elevation_deg:g}°) = {geom.l * math.cos(math.radians(geom.min_leg_elevation_deg)):.4f} m")
    return np.sqrt(np.maximum(s2, 0.0))


def inverse_kinematics(x, geom: Puu3Geometry = DEFAULT_GEOMETRY) -> np.ndarray:
    """q_i = z + sqrt(l^2 - |h_i|^2)  (Section 4): slider displacements [m] for platform position x_W."""
    x = _as_position(x)
    return x[2] + leg_heights(x, geom)


def jacobian(x, geom: Puu3Geometry = DEFAULT_GEOMETRY) -> np.ndarray:
    """J_p(x) with q_dot = J_p x_dot  # eq. 7. Row i: [-h_i,x/s_i, -h_i,y/s_i, 1]."""
    x = _as_position(x)
    h = horizontal_offsets(x, geom)
    s = leg_heights(x, geom)
    J = -h / s[:, None]
    J[:, 2] = 1.0
    return J


def check_pose(x, geom: Puu3Geometry = DEFAULT_GEOMETRY) -> float:
    """Raise WorkspaceError if x is outside the workspace or near a singularity; return cond(J_p)."""
    J = jacobian(x, geom)
    cond = float(np.linalg.cond(J))
    if not math.isfinite(cond) or cond > geom.max_condition:
        raise WorkspaceError(
            f"x = {np.round(np.asarray(x, dtype=float), 6).tolist()} m is too close to a singularity: "
            f"cond(J_p) = {cond:.4g} > {geom.max_condition:g}")
    return cond


def first_bad_pose(xs, geom: Puu3Geometry = DEFAULT_GEOMETRY):
    """Index of the first row of ``xs`` (N x 3 positions, W frame) that :func:`check_pose` refuses,
    and its WorkspaceError; (None, None) if every pose is fine. Vectorized: the scalar check runs
    only on rows within a 1% margin of a limit, so the answer is the scalar check's."""
    xs = np.asarray(xs, dtype=float).reshape(-1, 3)
    h = xs[:, None, :2] - geom.rho * geom.u[None, :, :2]  # N x 3 legs x 2
    s2 = geom.l**2 - np.sum(h**2, axis=2)
    s_min = geom.l * math.sin(math.radians(geom.min_leg_elevation_deg))
    near = np.any(s2 < 1.01 * s_min**2, axis=1) | ~np.all(np.isfinite(xs), axis=1)
    ok = ~near
    J = np.empty((len(xs), 3, 3))
    J[:, :, :2] = -h / np.sqrt(np.where(ok[:, None], s2, 1.0))[:, :, None]
    J[:, :, 2] = 1.0
    cond = np.full(len(xs), np.inf)
    cond[ok] = np.linalg.cond(J[ok])
    flagged = np.flatnonzero(near | ~np.isfinite(cond) | (cond > 0.99 * geom.max_condition))
    for i in flagged:
        try:
            check_pose(xs[i], geom)
        except WorkspaceError as err:
            return int(i), err
    return None, None


def forward_kinematics(q, geom: Puu3Geometry = DEFAULT_GEOMETRY, newton_steps: int = 0) -> np.ndarray:
    """Platform position x_W from slider displacements q [m]: intersection of three spheres.

    Subtracting sphere 1 from spheres 2, 3 gives the horizontal position as an affine function of
    z; sphere 1 then gives a quadratic in z whose lower root is the assembly branch of the model
    (platform below the sliders). The closed form is at round-off over the workspace (tested to
    1e-12 m); ``newton_steps`` Newton steps on IK(x) = q can polish it further near singularities.
    """
    # (Scalar arithmetic where it gives the same bits as NumPy's: a few microseconds a sample. The
    # two 2x2 products stay NumPy's, whose fused multiply-adds scalar Python cannot repeat.)
    q = np.asarray(q, dtype=float)
    if q.shape != (3,) or not all(math.isfinite(v) for v in q.tolist()):
        raise WorkspaceError(f"q = {q.tolist()}: expected three finite slider positions [m]")
    q0, q1, q2 = q.tolist()
    l = geom.l
    F = geom.fk_matrix
    q0_sq = float(q[0] ** 2)  # (NumPy's scalar power, not always q0 * q0 to the last bit)
    p0 = (F @ np.array([q1 * q1 - q0_sq, q2 * q2 - q0_sq])).tolist()  # A p = b + c z with A = 2 rho (U[1:] - U[0])
    p1 = (F @ np.array([-2.0 * (q1 - q0), -2.0 * (q2 - q0)])).tolist()
    u0x, u0y = geom.rho_u0_xy
    w0, w1 = p0[0] - u0x, p0[1] - u0y
    qa = (p1[0] * p1[0] + p1[1] * p1[1]) + 1.0
    qb = 2.0 * ((w0 * p1[0] + w1 * p1[1]) - q0)
    qc = (w0 * w0 + w1 * w1) + q0_sq - l**2
    disc = qb * qb - 4.0 * qa * qc
    if disc < 0:
        raise WorkspaceError(f"q = {q.tolist()} m: the legs cannot close (no forward-kinematics solution)")
    z = (-qb - math.sqrt(disc)) / (2.0 * qa)
    x = np.array([p0[0] + p1[0] * z, p0[1] + p1[1] * z, z])
    for _ in range(newton_steps):
        x = x - np.linalg.solve(jacobian(x, geom), inverse_kinematics(x, geom) - q)
    return x


def jacobian_at(q, x, geom: Puu3Geometry = DEFAULT_GEOMETRY) -> np.ndarray:
    """J_p at a consistent pair (q, x = FK(q)), using s_i = q_i - z: the same matrix as
    :func:`jacobian`, without recomputing the square roots (the controller's fast path)."""
    (q0, q1, q2), (x0, x1, x2) = np.asarray(q, dtype=float).tolist(), np.asarray(x, dtype=float).tolist()
    (a0, b0), (a1, b1), (a2, b2) = geom.rho_u_xy_rows
    s0, s1, s2 = q0 - x2, q1 - x2, q2 - x2
    return np.array([[(a0 - x0) / s0, (b0 - x1) / s0, 1.0], [(a1 - x0) / s1, (b1 - x1) / s1, 1.0],
                     [(a2 - x0) / s2, (b2 - x1) / s2, 1.0]])


def leg_directions(x, geom: Puu3Geometry = DEFAULT_GEOMETRY) -> np.ndarray:
    """Unit vectors (A_i - C_i)/l (rows), W frame."""
    h = horizontal_offsets(x, geom)
    s = leg_heights(x, geom)
    v = h.copy()
    v[:, 2] = -s
    return v / geom.l


def lower_u_angles(x, geom: Puu3Geometry = DEFAULT_GEOMETRY) -> np.ndarray:
    """Angles (theta_1, theta_2) of each lower U joint (rows) [rad].

    Joint convention (that of Drake's UniversalJoint and of models/3puu.sdf): the slider frame F has
    x = t_i, y = u_i, z = -e; the leg points along the leg frame's +z; R_FM = Rx(theta_1) Ry(theta_2),
    so the leg direction in F is (sin th2, -sin th1 cos th2, cos th1 cos th2).
    """
    ell = leg_directions(x, geom)
    out = np.empty((3, 2))
    for i in range(3):
        fx, fy, fz = ell[i] @ geom.t[i], ell[i] @ geom.u[i], -ell[i][2]
        out[i] = math.atan2(-fy, fz), math.asin(max(-1.0, min(1.0, fx)))
    return out


def gravity_effort(x, g_W=(0.0, 0.0, -9.81), geom: Puu3Geometry = DEFAULT_GEOMETRY) -> np.ndarray:
    """Actuator forces tau_g [N] that hold the robot still against gravity g_W, by virtual work.

    V(x) = -g . (m_p x + sum_i [m_s q_i e + m_l (C_i + A_i)/2]); J_p^T tau_g = grad V, so
    tau_g = J_p^-T [-(m_p + 3 m_l/2) g - (g.e)(m_s + m_l/2) J_p^T 1]. The leg's mass enters only
    through its centre of mass, which is mid-length for the thin rod and for the point mass alike.
    """
    g = np.asarray(g_W, dtype=float)
    J = jacobian(x, geom)
    grad_V = -(geom.m_platform + 1.5 * geom.m_leg) * g \
        - (g @ E_Z) * (geom.m_slider + 0.5 * geom.m_leg) * (J.T @ np.ones(3))
    return np.linalg.solve(J.T, grad_V)


class Puu3Kinematics(RobotKinematics):
    """Closed-form kinematics of the 3-PUU (this module), x = platform origin, W frame (translation)."""

    kind = "parallel"
    num_q = 3
    task = TaskSpace("translation")

    def __init__(self, geom: Puu3Geometry = DEFAULT_GEOMETRY, g_W=(0.0, 0.0, 0.0)):
        self.geom = geom
        self.g_W = np.asarray(g_W, dtype=float)
        self._gravity = bool(np.any(self.g_W != 0))

    def forward(self, q):
        return forward_kinematics(q, self.geom)

    def jacobian(self, q, x):
        return jacobian_at(q, x, self.geom)

    def gravity_effort(self, q, x):
        return gravity_effort(x, self.g_W, self.geom) if self._gravity else np.zeros(3)

    def compile_into(self, native) -> None:
        """This model in a compiled law (:mod:`kdhd_drake.core.compiled`): the geometry as computed here."""
        g = self.geom
        s_min = g.l * math.sin(math.radians(g.min_leg_elevation_deg))
        native.set_puu3(g.l, g.rho, np.ascontiguousarray(g.fk_matrix), np.array(g.rho_u0_xy), np.ascontiguousarray(g.rho_u_xy),
                        np.ascontiguousarray(g.u), g.m_platform, g.m_leg, g.m_slider, s_min, np.ascontiguousarray(self.g_W))
