"""Impedance laws KD, KDHD and KDHDc (paper Section 3, eqs. 6–14, 17, 21, 22, 24).

Pure NumPy; no Drake. Every vector and matrix here is in the world frame W unless its name says
otherwise (``_P`` for the principal frame P). Units SI: stiffness N/m, damping N s/m,
half-derivative damping N s^(1/2)/m (for a rotational coordinate: N m/rad, N m s/rad, ...).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .checks import check_choice, check_positive
from .errors import ConfigError
from .fractional import check_memory, check_order, check_sample_time, gl_dc_gain
from .linalg import solve


@dataclass(frozen=True)
class LawTerms:
    """A law's one declaration, which the rest reads: its name, whether it has the fractional term
    HD e^(alpha) (eq. 10), whether its stiffness is compensated, K - H(1) HD in place of K, so that
    its static stiffness stays K (eq. 24), its colour in every figure, and whether it has the
    integer damping D e^(1) (the paper's three do; a K + HD law, PD^alpha, does not: its D is 0)."""

    name: str
    half_derivative: bool
    compensated: bool
    colour: str
    damping: bool = True

    @property
    def static_stiffness_adds_hd(self) -> bool:
        """The static stiffness is K + H(1) HD (the fractional term's DC gain not taken back)."""
        return self.half_derivative and not self.compensated


# The laws, in their order (the interactive slider's codes): lists, so that a law declared later
# (declare_law) is seen by every module that imported them.
LAW_TERMS = [LawTerms("KD", False, False, "tab:blue"),  # eq. 6
             LawTerms("KDHD", True, False, "tab:purple"),  # eq. 10
             LawTerms("KDHDc", True, True, "goldenrod")]  # eq. 24
LAWS = [t.name for t in LAW_TERMS]
_PAPERS = tuple(LAWS)  # (the laws withdraw_law keeps)


def declare_law(terms: LawTerms) -> LawTerms:
    """Add a law from its declaration alone: the Python and compiled laws, the gains, the tuning, the
    linear analysis, the Z-width and the figures then take ``controller.law: NAME`` (docs/robots.md)."""
    if not isinstance(terms, LawTerms):
        raise ConfigError("law", terms, "a LawTerms declaration")
    if terms.name in LAWS:
        raise ConfigError("law", terms.name, f"a name not declared already ({', '.join(LAWS)})")
    LAW_TERMS.append(terms)
    LAWS.append(terms.name)
    return terms


def withdraw_law(name: str) -> None:
    """Take back a law :func:`declare_law` added (the paper's three stay)."""
    if name in _PAPERS or name not in LAWS:
        raise ConfigError("law", name, "a law added with declare_law")
    del LAW_TERMS[LAWS.index(name)]
    LAWS.remove(name)


def law_terms(law: str) -> LawTerms:
    """The declaration of ``law`` (one of :data:`LAWS`)."""
    return LAW_TERMS[LAWS.index(check_law(law))]


@dataclass(frozen=True)
class Tuning:
    """One KD/KDHD comparison of Table 2: the PD damping ratio and the PDD^(1/2) pair."""

    zeta_kd: float
    zeta_kdhd: float
    psi_kdhd: float


# Table 2: nondimensional parameters of the compared PD and PDD^(1/2) tunings.
TABLE2 = {
    "I": Tuning(zeta_kd=0.8, zeta_kdhd=0.46, psi_kdhd=0.7990),
    "II": Tuning(zeta_kd=1.0, zeta_kdhd=0.45, psi_kdhd=1.4266),
    "III": Tuning(zeta_kd=1.2, zeta_kdhd=0.48, psi_kdhd=2.1510),
}


def check_law(law: str) -> str:
    return check_choice(law, "law", LAWS)


def check_rotation(R, name: str = "R_WP", tol: float = 1e-9) -> np.ndarray:
    """Return ``R`` as a 3x3 array, or raise if it is not a proper rotation (orthonormal, det +1)."""
    R = np.asarray(R, dtype=float)
    if R.ndim != 2 or R.shape[0] != R.shape[1]:
        raise ConfigError(name, R.tolist(), "a square rotation matrix")
    if not np.all(np.isfinite(R)):
        raise ConfigError(name, R.tolist(), "a rotation matrix with finite entries")
    err = np.max(np.abs(R.T @ R - np.eye(R.shape[0])))
    if err > tol or np.linalg.det(R) < 0:
        raise ConfigError(name, R.tolist(),
                          f"a rotation matrix (R^T R = I to {tol:g}, det = +1); "
                          f"|R^T R - I| = {err:.3g}, det = {np.linalg.det(R):.6g}")
    return R


def check_spd(M, name: str, allow_zero: bool = False, tol: float = 1e-9) -> np.ndarray:
    """Return ``M`` as an array, or raise if it is not symmetric positive (semi)definite."""
    M = np.asarray(M, dtype=float)
    if M.ndim != 2 or M.shape[0] != M.shape[1] or not np.all(np.isfinite(M)):
        raise ConfigError(name, M.tolist(), "a finite square matrix")
    scale = max(1.0, float(np.max(np.abs(M))))
    if np.max(np.abs(M - M.T)) > tol * scale:
        raise ConfigError(name, M.tolist(), "a symmetric matrix")
    eig_min = float(np.min(np.linalg.eigvalsh(M)))
    if eig_min < 0 or (not allow_zero and eig_min <= 0):
        kind = "positive semidefinite" if allow_zero else "positive definite"
        raise ConfigError(name, M.tolist(), f"a {kind} matrix (smallest eigenvalue {eig_min:.6g})")
    return M


def principal_to_world(diag_P, R_WP, name: str = "K") -> np.ndarray:
    """M_W = (R_W^P)^T diag(M^P) R_W^P  # eqs. 8, 9, 11"""
    R_WP = check_rotation(R_WP)
    diag_P = np.asarray(diag_P, dtype=float)
    if diag_P.shape != (R_WP.shape[0],):
        raise ConfigError(f"{name}_P", diag_P.tolist(), f"{R_WP.shape[0]} principal values")
    return R_WP.T @ np.diag(diag_P) @ R_WP


def schoenflies_rotation(R_WP_3) -> np.ndarray:
    """The 4 x 4 block-diagonal rotation of Schoenflies coordinates (x, y, z, yaw): the 3 x 3 block
    for the translation and 1 for the rotation about z (Section 3: the rotational behaviour is
    decoupled from the translational one)."""
    R = np.eye(4)
    R[:3, :3] = check_rotation(R_WP_3)
    return R


def damping_from_zeta(k, m, zeta):
    """d = 2 zeta sqrt(k m)  # eqs. 17, 21"""
    return 2.0 * np.asarray(zeta, dtype=float) * np.sqrt(np.asarray(k, dtype=float) * np.asarray(m, dtype=float))


def half_damping_from_psi(k, m, psi, alpha: float = 0.5):
    """hd = psi k^(1 - alpha/2) m^(alpha/2)  # eq. 22 (alpha = 1/2: psi k^(3/4) m^(1/4), the k^(3/4) lost in print)

    The dimensionally consistent form for any order: hd s^alpha has the units of k, and the time
    scale of the mass-spring is sqrt(m/k)."""
    return (np.asarray(psi, dtype=float) * np.asarray(k, dtype=float) ** (1.0 - alpha / 2.0)
            * np.asarray(m, dtype=float) ** (alpha / 2.0))


def modal_damping(K, Lambda, zeta, psi=0.0, alpha: float = 0.5):
    """(D, HD) that damp each mode of Lambda x'' + K x = 0 as the tuning rule damps one axis: with
    K Phi = Lambda Phi diag(lam), Phi^T Lambda Phi = I (a mode of unit mass and stiffness lam_i),
    D = Phi^-T diag(2 zeta sqrt(lam_i)) Phi^-1, HD = Phi^-T diag(psi lam_i^(1 - alpha/2)) Phi^-1
    # eqs. 17, 21, 22 mode by mode (the double diagonalisation of Albu-Schaeffer et al. 2003)

    For a diagonal Lambda = diag(m_i) in K's principal frame it is the rule axis by axis,
    d_i = 2 zeta sqrt(k_i m_i) and hd_i = psi k_i^(1 - alpha/2) m_i^(alpha/2)."""
    from scipy.linalg import eigh

    lam, Phi = eigh(np.asarray(K, dtype=float), np.asarray(Lambda, dtype=float))
    if np.min(lam) <= 0:
        raise ConfigError("K", np.round(lam, 6).tolist(), "a positive definite stiffness (every mode's lam > 0)")
    P_inv = np.linalg.inv(Phi)

    def congruent(d):
        A = P_inv.T @ np.diag(d) @ P_inv
        return 0.5 * (A + A.T)

    return congruent(damping_from_zeta(lam, 1.0, zeta)), congruent(half_damping_from_psi(lam, 1.0, psi, alpha))


@dataclass(frozen=True, eq=False)
class ImpedanceGains:
    """World-frame gains of one law, with the fractional filter that goes with them.

    ``K``, ``D``, ``HD``: stiffness, first-order and fractional-order damping (W frame).
    ``alpha``, ``n``, ``Ts``: the fractional filter (order, memory, sample time); ``dc_gain``: the
    filter's DC gain H(1) when it is not the truncated GL sum (whose is W_alpha(n)/Ts^alpha).
    """

    law: str
    K: np.ndarray
    D: np.ndarray
    HD: np.ndarray
    alpha: float = 0.5
    n: int = 10
    Ts: float = 0.005
    dc_gain: float | None = None

    @cached_property
    def filter_dc_gain(self) -> float:
        """The fractional filter's DC gain: W_alpha(n) / Ts^alpha for truncated GL, else H(1)."""
        return self.dc_gain if self.dc_gain is not None else gl_dc_gain(self.alpha, self.n, self.Ts)

    @cached_property
    def terms(self) -> LawTerms:
        """The law's declaration (:data:`LAW_TERMS`; looked up once: the Python law reads it each sample)."""
        return law_terms(self.law)

    @cached_property
    def K_effective(self) -> np.ndarray:
        """The stiffness matrix that multiplies the error in the control law."""
        if self.terms.compensated:
            return compensated_stiffness(self.K, self.HD, dc_gain=self.filter_dc_gain)
        return self.K

    @property
    def static_stiffness(self) -> np.ndarray:
        """Steady-state stiffness seen from outside: K for KD and KDHDc, K + H(1) HD for KDHD
        (H(1) = W_alpha(n)/Ts^alpha for truncated GL)."""
        if self.terms.static_stiffness_adds_hd:
            return self.K + self.filter_dc_gain * self.HD
        return self.K


def compensated_stiffness(K, HD, alpha: float = 0.5, n: int = 10, Ts: float = 0.005, dc_gain=None) -> np.ndarray:
    """K - W_alpha(n)/Ts^alpha HD  # eq. 24 (generalised to any order, and to any filter: K - H(1) HD)"""
    dc = gl_dc_gain(alpha, n, Ts) if dc_gain is None else dc_gain
    return np.asarray(K) - dc * np.asarray(HD)


def table2_ratios(law: str, comparison: str) -> tuple[float, float]:
    """(zeta, psi) of ``law`` in a Table 2 comparison (psi = 0 for KD)."""
    if comparison not in TABLE2:
        raise ConfigError("comparison", comparison, f"one of {tuple(TABLE2)} (Table 2)")
    t = TABLE2[comparison]
    return (t.zeta_kdhd, t.psi_kdhd) if law_terms(law).half_derivative else (t.zeta_kd, 0.0)


def make_gains(law: str, k_P, R_WP=None, *, mass: float = 5.0, comparison: str | None = None,
               zeta: float | None = None, psi: float | None = None, d_P=None, hd_P=None,
               alpha: float = 0.5, n: int = 10, Ts: float = 0.005, dc_gain=None) -> ImpedanceGains:
    """Gains of ``law`` from principal stiffnesses and either a Table 2 comparison, (zeta, psi) or
    explicit principal dampings. ``mass`` [kg] is the m of eqs. 17, 21, 22 (the platform mass), or
    one value per principal axis (kg, or kg m^2 for a rotational coordinate).

    The per-axis damping uses each principal stiffness (Section 5.3: "separately for each axis").
    """
    terms = law_terms(law)
    dim = len(k_P)
    R_WP = np.eye(dim) if R_WP is None else check_rotation(R_WP)
    if R_WP.shape == (3, 3) and dim == 4:
        R_WP = schoenflies_rotation(R_WP)
    k_P = np.array([check_positive(k, f"k_P[{i}]") for i, k in enumerate(k_P)])
    masses = np.broadcast_to(np.asarray(mass, dtype=float), (dim,))
    masses = np.array([check_positive(m, "mass" if np.ndim(mass) == 0 else f"mass_P[{i}]")
                       for i, m in enumerate(masses)])
    alpha, n, Ts = check_order(alpha), check_memory(n), check_sample_time(Ts)
    if comparison is not None and comparison != "":
        zeta, psi = table2_ratios(law, comparison)
    if d_P is None:
        if zeta is None:
            raise ConfigError("zeta", zeta, "a damping ratio >= 0, a comparison name, or d_P")
        d_P = damping_from_zeta(k_P, masses, check_positive(zeta, "zeta", allow_zero=True))
    if hd_P is None:
        psi = 0.0 if (psi is None or not terms.half_derivative) else check_positive(psi, "psi", allow_zero=True)
        hd_P = half_damping_from_psi(k_P, masses, psi, alpha)
    d_P = np.array([check_positive(v, f"d_P[{i}]", allow_zero=True) for i, v in enumerate(d_P)])
    hd_P = np.array([check_positive(v, f"hd_P[{i}]", allow_zero=True) for i, v in enumerate(hd_P)])
    if not terms.half_derivative:
        hd_P = np.zeros(dim)
    if not terms.damping:
        d_P = np.zeros(dim)
    K = check_spd(principal_to_world(k_P, R_WP, "k"), "K")
    D = principal_to_world(d_P, R_WP, "d")
    HD = principal_to_world(hd_P, R_WP, "hd")
    return ImpedanceGains(law, K, D, HD, alpha, n, Ts, dc_gain)


def impedance_wrench(gains: ImpedanceGains, e, e_dot, e_frac) -> np.ndarray:
    """Cartesian control wrench on the end-effector, W frame.

    KD:    K e + D e^(1)                                           # eq. 6
    KDHD:  K e + D e^(1) + HD e^(1/2)                              # eq. 10
    KDHDc: (K - W_{1/2}(n)/Ts^{1/2} HD) e + D e^(1) + HD e^(1/2)   # eq. 24
    """
    f = gains.K_effective @ e + gains.D @ e_dot
    if gains.terms.half_derivative:
        f = f + gains.HD @ e_frac
    return f


def parallel_joint_effort(J_p, wrench, tau_g=None) -> np.ndarray:
    """tau = (J_p^T)^-1 wrench + tau_g, for q_dot = J_p x_dot  # eqs. 6, 10, 24"""
    tau = solve(np.asarray(J_p).T, wrench)
    return tau if tau_g is None else tau + tau_g


def serial_joint_effort(J_s, wrench, tau_g=None) -> np.ndarray:
    """tau = J_s^T wrench + tau_g, for x_dot = J_s q_dot  # eqs. 13, 14"""
    tau = np.asarray(J_s).T @ wrench
    return tau if tau_g is None else tau + tau_g
