"""The sampled impedance controller and the robot linearised at a pose, as a discrete-time linear
system (pure NumPy): eigenvalues, damping of each mode, and the impedance it renders.

Model: at rest at a pose, the robot is M_x x'' = f + F in the platform coordinates (M_x its inertia
there, from the plant's mass matrix and Jacobian), f the controller's force, F an external force;
the controller samples x_k = x(k Ts) and holds f_k on [t_k, t_{k+1}) (zero-order hold, as
:class:`~kdhd_drake.systems.impedance_controller.ImpedanceController` does), with e_k = -x_k:

    f_k = K_eff e_k + D (e_k - e_{k-1})/Ts + HD y_k,   y_k: the fractional filter of e.

The zero-order hold of a double integrator is exact: x_{k+1} = x_k + Ts v_k + Ts^2/2 M^-1 (f + F),
v_{k+1} = v_k + Ts M^-1 (f + F); a discrete plant's steps are modelled as Drake takes them
(:func:`held_force_gains`), which matters near the Nyquist frequency.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


def controller_state_space(gains, frac_filter=None, dim: int = 3):
    """(Ac, Bc, Cc, Dc) of the control law from e_k to f_k (``dim`` coordinates).

    A GL filter (``frac_filter`` None: the truncated GL of the gains; or one with ``weights``): the
    state is e_{k-1}, ..., e_{k-n}. An IIR filter: the state is e_{k-1} and the filter's, per
    coordinate."""
    Ts, I = gains.Ts, np.eye(dim)
    K, D, HD = gains.K_effective, gains.D, gains.HD
    if not gains.terms.half_derivative:
        HD = np.zeros((dim, dim))
    if frac_filter is None or hasattr(frac_filter, "weights"):
        from .fractional import gl_weights

        weights = gl_weights(gains.alpha, gains.n) if frac_filter is None else frac_filter.weights
        n = len(weights) - 1
        w = weights / Ts**gains.alpha
        N = n * dim
        Ac = np.zeros((N, N))
        Ac[dim:, :-dim] = np.eye(N - dim)  # shift: e_{k-1} -> e_{k-2} ...
        Bc = np.zeros((N, dim))
        Bc[:dim] = I
        Cc = np.hstack([HD * w[j] for j in range(1, n + 1)])
        Cc[:, :dim] += -D / Ts
        Dc = K + D / Ts + HD * w[0]
        return Ac, Bc, Cc, Dc
    f = frac_filter
    r = f.order
    N = dim + r * dim
    Ac, Bc = np.zeros((N, N)), np.zeros((N, dim))
    Bc[:dim] = I  # e_{k-1} <- e_k
    # Filter states laid per coordinate: s[i*r:(i+1)*r] for coordinate i.
    for i in range(dim):
        sl = slice(dim + i * r, dim + (i + 1) * r)
        Ac[sl, sl] = f.A
        Bc[sl, i] = f.B
    Cc = np.zeros((dim, N))
    Cc[:, :dim] = -D / Ts
    for i in range(dim):
        Cc[:, dim + i * r:dim + (i + 1) * r] = np.outer(HD[:, i], f.C)
    Dc = K + D / Ts + HD * f.D
    return Ac, Bc, Cc, Dc


@dataclass(eq=False)
class ClosedLoop:
    """x_{k+1} = A x_k + B F_k, x_k = C state_k: the sampled closed loop at a pose (state: x, v, controller)."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    Ts: float
    dim: int

    def eigenvalues(self) -> np.ndarray:
        return np.linalg.eigvals(self.A)

    @property
    def stable(self) -> bool:
        return bool(np.max(np.abs(self.eigenvalues())) < 1.0)

    def modes(self):
        """[(eigenvalue, |eigenvalue|, natural frequency [rad/s], damping ratio)] of the discrete
        eigenvalues, through s = ln(z)/Ts (complex pairs listed once, real ones as they are, the
        deadbeat z = 0 of a shift register left out)."""
        out = []
        for z in self.eigenvalues():
            if z.imag < -1e-12 or abs(z) < 1e-9:  # a pair once; no deadbeat (z = 0) history states
                continue
            s = np.log(z) / self.Ts if abs(z) > 0 else -np.inf
            wn = abs(s)
            zeta = -s.real / wn if np.isfinite(wn) and wn > 0 else 1.0
            out.append((z, abs(z), wn, zeta))
        return out

    def slowest_mode(self, oscillating: bool = False, min_hz: float = 0.01):
        """(natural frequency [rad/s], damping ratio, the position part of its eigenvector) of the
        mode of the smallest natural frequency above ``min_hz``, s = ln(z)/Ts: any mode (a real one
        has damping ratio 1), or with ``oscillating`` a complex pair's; None if there is none."""
        z, V = np.linalg.eig(self.A)
        best = None
        for i in range(len(z)):
            if abs(z[i]) < 1e-9 or (z[i].imag <= 1e-9 if oscillating else z[i].imag < -1e-12):
                continue  # (a pair once; no deadbeat history state)
            s = np.log(z[i]) / self.Ts
            wn = abs(s)
            if wn / (2 * math.pi) > min_hz and (best is None or wn < best[0]):
                best = (wn, -s.real / wn, V[:self.dim, i])
        return best

    def response(self, omega) -> np.ndarray:
        """G(e^{j w Ts}) = X/F (dim x dim) at each angular frequency [rad/s]."""
        n = self.A.shape[0]
        out = []
        for w in np.atleast_1d(np.asarray(omega, dtype=float)):
            z = np.exp(1j * w * self.Ts)
            out.append(self.C @ np.linalg.solve(z * np.eye(n) - self.A, self.B))
        return np.array(out)

    def rendered_impedance(self, omega) -> np.ndarray:
        """Z_i(j w) = F_i / x_i per axis, the force along axis i alone (len(omega) x dim)."""
        G = self.response(omega)
        return 1.0 / np.array([np.diag(g) for g in G])


def held_force_gains(Ts: float, plant_step: float = 0.0) -> tuple[float, float]:
    """(a, b) of x_{k+1} = x_k + Ts v_k + a M^-1 f, v_{k+1} = v_k + b M^-1 f for a force f held over
    one sample: a continuous plant (``plant_step`` 0) Ts^2/2 and Ts (the exact zero-order hold); a
    discrete one, N = Ts/h steps of Drake's semi-implicit Euler (v += h a, then q += h v),
    h^2 N (N + 1)/2 and N h."""
    return split_held_force_gains(Ts, plant_step, 0.0)[1]


def split_held_force_gains(Ts: float, plant_step: float = 0.0, switch: float = 0.0):
    """((a_old, b_old), (a_new, b_new)): :func:`held_force_gains` of a sample whose force switches
    at ``switch`` in [0, Ts) from the one before (on [0, switch)) to the new one (on [switch, Ts)),
    as a computation delay makes it. Continuous: the old force adds Ts s - s^2/2 to x and s to v,
    the new (Ts - s)^2/2 and Ts - s. Discrete: the plant's steps j = 0 .. N-1 (step j adds
    h^2 (N - j) to a and h to b) that start before ``switch`` (rounded up to a step, as a discrete
    plant samples its actuation at its steps) take the old force."""
    s = float(switch)
    if plant_step <= 0:
        return (Ts * s - s * s / 2, s), ((Ts - s) ** 2 / 2, Ts - s)
    h, N = plant_step, int(round(Ts / plant_step))
    p = min(N, int(math.ceil(s / h - 1e-9)))  # the steps that start before the switch
    old = (h * h * sum(N - j for j in range(p)), p * h)
    new = (h * h * sum(N - j for j in range(p, N)), (N - p) * h)
    return old, new


def closed_loop(M_x, controller, Ts: float, plant_step: float = 0.0, delay: float = 0.0) -> ClosedLoop:
    """The sampled closed loop of a robot of inertia ``M_x`` (dim x dim) under ``controller`` =
    (Ac, Bc, Cc, Dc) from e to f, e = -x, with an external force F held over each sample; the plant
    continuous (``plant_step`` 0) or stepped at ``plant_step`` (:func:`held_force_gains`).

    ``delay`` [s] (computation and communication, as ``actuation_delay_samples`` Ts +
    ``computation_delay``): the force computed at t_k acts from t_k + delay, so that with delay =
    m Ts + s (0 <= s < Ts) sample k's interval holds f_(k-m-1) until t_k + s and f_(k-m) after
    (:func:`split_held_force_gains`). State: x, v, the controller's, then the forces not yet
    applied, f_(k-1) .. f_(k-L), L = m (+1 if s > 0)."""
    Ac, Bc, Cc, Dc = controller
    dim = M_x.shape[0]
    Mi = np.linalg.inv(M_x)
    nc = Ac.shape[0]
    I = np.eye(dim)
    if not (math.isfinite(delay) and delay >= 0):
        raise ValueError(f"delay {delay!r}: a delay >= 0 [s]")
    m = int(math.floor(delay / Ts + 1e-9))
    s = max(0.0, delay - m * Ts)
    if s < 1e-12 * Ts:
        s = 0.0
    L = m + (1 if s > 0 else 0)
    n = 2 * dim + nc + L * dim
    X, V, Z = slice(0, dim), slice(dim, 2 * dim), slice(2 * dim, 2 * dim + nc)

    def held(j):  # f_(k-j) as a row block of the state (j = 0: computed now, f = Cc z - Dc x)
        row = np.zeros((dim, n))
        if j == 0:
            row[:, X], row[:, Z] = -Dc, Cc
        else:
            row[:, 2 * dim + nc + (j - 1) * dim:2 * dim + nc + j * dim] = I
        return row

    (ao, bo), (an, bn) = split_held_force_gains(Ts, plant_step, s)
    force_x = an * Mi @ held(m) + (ao * Mi @ held(m + 1) if s > 0 else 0.0)
    force_v = bn * Mi @ held(m) + (bo * Mi @ held(m + 1) if s > 0 else 0.0)
    A = np.zeros((n, n))
    A[X, X], A[X, V] = I, Ts * I
    A[V, V] = I
    A[X] += force_x
    A[V] += force_v
    A[Z, X], A[Z, Z] = -Bc, Ac
    for j in range(1, L + 1):  # f_(k-j) <- f_(k-j+1)
        A[2 * dim + nc + (j - 1) * dim:2 * dim + nc + j * dim] = held(j - 1)
    ga, gb = held_force_gains(Ts, plant_step)
    B = np.vstack([ga * Mi, gb * Mi, np.zeros((n - 2 * dim, dim))])
    C = np.hstack([I, np.zeros((dim, n - dim))])
    return ClosedLoop(A, B, C, Ts, dim)


def delay_margin(M_x, controller, Ts: float, plant_step: float = 0.0, max_delay: float | None = None,
                 resolution: float | None = None) -> float:
    """The largest delay [s] (:func:`closed_loop`'s ``delay``) below which the sampled loop stays
    stable: 0 if it is unstable without one, ``inf`` if it is stable at every whole sample up to
    ``max_delay`` (default 50 Ts). Whole samples first, then within the first that fails: a discrete
    plant's steps (where it samples its actuation, so that a delay between two acts as the later)
    by bisection; a continuous plant's delay bisected to ``resolution`` (default Ts/1000). This is
    the first loss of stability as the delay grows (assumed, within one sample, not to come back)."""
    max_delay = 50 * Ts if max_delay is None else max_delay

    def stable(tau):
        return closed_loop(M_x, controller, Ts, plant_step, tau).stable

    if not stable(0.0):
        return 0.0
    k = 1
    while k * Ts <= max_delay + 1e-12 and stable(k * Ts):
        k += 1
    if k * Ts > max_delay + 1e-12:
        return math.inf
    if plant_step > 0:  # the last stable step of the plant's in [(k - 1) Ts, k Ts)
        lo, hi = 0, int(round(Ts / plant_step))  # in steps from (k - 1) Ts; hi unstable
        while hi - lo > 1:
            mid = (lo + hi) // 2
            lo, hi = (mid, hi) if stable((k - 1) * Ts + mid * plant_step) else (lo, mid)
        return (k - 1) * Ts + lo * plant_step
    resolution = Ts / 1000 if resolution is None else resolution
    lo, hi = (k - 1) * Ts, k * Ts
    while hi - lo > resolution:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if stable(mid) else (lo, mid)
    return lo


def ideal_impedance(k, d, hd, alpha, omega) -> np.ndarray:
    """K + D s + HD s^alpha at s = j w: what the controller should render (per axis)."""
    s = 1j * np.asarray(omega, dtype=float)
    return k + d * s + hd * s**alpha


def kd_mass_stability_limit(m: float, d: float, Ts: float) -> float:
    """The largest stiffness k for which a mass m under the sampled PD f_k = -k x_k - d (x_k - x_{k-1})/Ts
    (zero-order hold) is stable, from Jury's criterion on its characteristic polynomial
    z^3 + (a (k + d/Ts) - 2) z^2 + (1 + a k) z - a d/Ts, a = Ts^2/(2m): the binding condition is
    1 - a0^2 > |a0 a2 - a1| (the others hold for d < 2m/Ts and k > 0). Closed form for k, or nan."""
    a = Ts * Ts / (2 * m)
    c = d / Ts
    a0 = -a * c
    if abs(a0) >= 1:
        return float("nan")
    # a0 a2 - a1 = a0 (a k + a c - 2) - (1 + a k) = (a0 a - a) k + a0 (a c - 2) - 1: linear in k; solve |.| = 1 - a0^2.
    slope, const = a0 * a - a, a0 * (a * c - 2) - 1
    bound = 1 - a0 * a0
    ks = [(bound - const) / slope, (-bound - const) / slope]
    ks = [k for k in ks if k > 0]
    return float(min(ks)) if ks else float("nan")


def fit_sinusoid(t, y, omega) -> complex:
    """The complex amplitude Y of y(t) ~ c + Re(Y e^{j w t}) by least squares."""
    t, y = np.asarray(t, dtype=float), np.asarray(y, dtype=float)
    A = np.column_stack([np.ones_like(t), np.cos(omega * t), -np.sin(omega * t)])
    c, re, im = np.linalg.lstsq(A, y, rcond=None)[0]
    return complex(re, im)


def mode_table(loop: ClosedLoop):
    """Rows (|z|, natural frequency [Hz], damping ratio) of the loop's modes, slowest first."""
    rows = [(abs_z, wn / (2 * math.pi), zeta) for _, abs_z, wn, zeta in loop.modes()]
    return sorted(rows, key=lambda r: r[1])


def wall_plant_step(m: float, k_e: float, Ts: float, plant_step: float = 0.0):
    """(Ad, Bd) of m x'' + k_e x = f over one sample with f held: exact (``plant_step`` 0, the matrix
    exponential), or N = Ts/h steps of the implicit Euler Drake's SAP takes on a compliant contact
    (v+ = v + h/m (f - k_e x+), x+ = x + h v+: stiff contact is damped by the step)."""
    if plant_step <= 0:
        from scipy.linalg import expm

        F = np.array([[0.0, 1.0], [-k_e / m, 0.0]])
        G = np.array([[0.0], [1.0 / m]])
        E = expm(np.block([[F, G], [np.zeros((1, 3))]]) * Ts)
        return E[:2, :2], E[:2, 2:]
    h, c = plant_step, 1.0 + plant_step**2 * k_e / m
    P = np.array([[1.0 - h * h * k_e / (m * c), h / c], [-h * k_e / (m * c), 1.0 / c]])
    Q = np.array([[h * h / (m * c)], [h / (m * c)]])
    Ad, Bd = np.eye(2), np.zeros((2, 1))
    for _ in range(int(round(Ts / h))):
        Ad, Bd = P @ Ad, P @ Bd + Q
    return Ad, Bd


def force_loop_on_wall(m: float, k_e: float, controller, Ts: float, ki: float, plant_step: float = 0.0) -> np.ndarray:
    """The discrete-time state matrix of one axis pressing a wall under the impedance and the force
    loop (integral of order 1, kp = 0), linearised about its contact equilibrium: the plant
    m x'' + k_e x = f (x along the push, the wall a spring) held over each sample (exact, through
    the matrix exponential, or stepped as SAP steps it: :func:`wall_plant_step`), the controller (Ac, Bc, Cc, Dc) on e_k = Delta_(k-1) - x_k (the
    tracker's offset, from its state, is the previous sample's), and the loop
    Delta_k = Delta_(k-1) + ki Ts (F_d - k_e x_k). State: [x, v, controller, Delta]. Quasi-static,
    its slowest eigenvalue is 1 - ki Ts k_eff, k_eff = k k_e/(k + k_e)."""
    Ac, Bc, Cc, Dc = (np.atleast_2d(np.asarray(a, dtype=float)) for a in controller)
    nc = Ac.shape[0]
    Ad, Bd = wall_plant_step(m, k_e, Ts, plant_step)
    n = 2 + nc + 1
    A = np.zeros((n, n))
    # e_k = Delta - x: its row in the state, and f_k = Cc z + Dc e.
    e_row = np.zeros((1, n))
    e_row[0, 0], e_row[0, -1] = -1.0, 1.0
    f_row = np.hstack([np.zeros((1, 2)), Cc, np.zeros((1, 1))]) + Dc @ e_row
    A[:2, :2] = Ad
    A[:2] += Bd @ f_row
    A[2:2 + nc, 2:2 + nc] = Ac
    A[2:2 + nc] += Bc @ e_row
    A[-1, -1] = 1.0
    A[-1, 0] = -ki * Ts * k_e
    return A
