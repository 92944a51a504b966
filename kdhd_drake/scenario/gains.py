"""The controller section of a scenario -> its world-frame gains (eqs. 8, 9, 11, 17, 21, 22, 24): the
principal frames, the tuning masses (or the robot's own: ``controller.auto_mass``), a full pose's
blocks, the modal damping design, and the schedule's gains. A bad value raises a ConfigError that
names the scenario key (:func:`scenario_section`). :mod:`.resolve` assembles the rest of a run."""

from __future__ import annotations

import math
from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np

from ..core.errors import ConfigError
from ..core.impedance import ImpedanceGains, check_law, law_terms, make_gains
from .reference import reference_trajectory


@contextmanager
def scenario_section(section: str):
    """Re-raise a ConfigError from the code below as the scenario key it comes from: ``alpha`` in
    the controller's code is ``controller.alpha`` in the scenario (a name already prefixed stays)."""
    try:
        yield
    except ConfigError as err:
        if err.parameter.startswith(section + "."):
            raise
        raise ConfigError(f"{section}.{err.parameter}", err.value, err.expected) from err


def principal_frame_P(c) -> np.ndarray:
    """R_WP of a ControllerConfig (rows: the P axes in W, eq. 8): its R_WP, or a rotation of
    principal_rotation_z_deg about z_W (eq. 25's form)."""
    if c.R_WP:
        R_WP = np.asarray(c.R_WP, dtype=float)
        if R_WP.shape != (3, 3):
            raise ConfigError("R_WP", c.R_WP, "a 3 x 3 rotation matrix (rows: the P axes in W)")
        return R_WP
    th = math.radians(c.principal_rotation_z_deg)
    return np.array([[math.cos(th), math.sin(th), 0.0], [-math.sin(th), math.cos(th), 0.0], [0, 0, 1.0]])


DAMPING_DESIGNS = ("principal", "modal")


def controller_gains(controller, task=3, dc_gain=None, tuning_Lambda_W=None) -> ImpedanceGains:
    """World-frame gains of a ControllerConfig (eqs. 8, 9, 11, 17, 21, 22) for a task space (a
    :class:`~kdhd_drake.core.task_space.TaskSpace`, or the number of its coordinates: 3 for a
    translation, 4 for Schoenflies motion). A full pose's are block-diagonal in [w; v]: the
    rotational block from ``k_R`` in R_WR, the translational one from ``k_P`` in R_WP. With
    ``damping_design: modal`` D and HD damp each mode of ``tuning_Lambda_W`` (the robot's
    task-space inertia, W frame; None: the masses' diagonal in the principal frames) and K.

    A bad value raises ConfigError naming it as a scenario key (``controller.k_P[1]``, ...).
    """
    g = _principal_gains(controller, task, dc_gain)
    c = controller
    if c.damping_design not in DAMPING_DESIGNS:
        raise ConfigError("controller.damping_design", c.damping_design, f"one of {DAMPING_DESIGNS}")
    if c.damping_design == "principal":
        return g
    return _modal_gains(g, c, task, tuning_Lambda_W)


def _modal_gains(g, c, task, Lambda_W) -> ImpedanceGains:
    """``g`` with D and HD from :func:`~kdhd_drake.core.impedance.modal_damping` (zeta and psi of the
    controller section or its comparison)."""
    import dataclasses

    from ..core.impedance import modal_damping, table2_ratios

    explicit = [name for name in ("d_P", "hd_P", "d_R", "hd_R") if getattr(c, name)]
    if explicit:
        raise ConfigError("controller.damping_design", "modal", f"zeta and psi (or a comparison), not explicit {', '.join(explicit)}")
    zeta, psi = table2_ratios(c.law, c.comparison) if c.comparison else (c.zeta, c.psi)
    if zeta is None or (psi is None and law_terms(c.law).half_derivative):
        raise ConfigError("controller.zeta", zeta, "zeta and psi (or a comparison) for the modal design")
    if Lambda_W is None:
        num_e = task if isinstance(task, int) else task.num_e
        R = principal_rotation(c, task if not isinstance(task, int) else _TaskSize(num_e))
        Lambda_W = R.T @ np.diag(_tuning_masses(c, task)) @ R
    D, HD = modal_damping(g.K, Lambda_W, zeta, psi or 0.0, c.alpha)
    return dataclasses.replace(g, D=D, HD=HD if g.terms.half_derivative else np.zeros_like(HD))


@dataclass(frozen=True)
class _TaskSize:
    """A task space known by its size only (3: a translation, 4: Schoenflies motion)."""

    num_e: int
    full_pose: bool = False


def _tuning_masses(c, task) -> list:
    """The tuning rule's m per principal axis, in the order of the task coordinates ([w; v] for a pose)."""
    if not isinstance(task, int) and task.full_pose:
        return list(c.inertia_R or [1.0] * 3) + list(c.mass_P or [c.mass] * 3)
    num_e = task if isinstance(task, int) else task.num_e
    return list(c.mass_P or [c.mass] * num_e)


def _principal_gains(controller, task, dc_gain) -> ImpedanceGains:
    c = controller
    num_e = task if isinstance(task, int) else task.num_e
    full_pose = not isinstance(task, int) and task.full_pose
    with scenario_section("controller"):
        R_WP = principal_frame_P(c)
        if num_e < 3:  # (a translation of fewer coordinates, a planar robot's: the principal frame's block in them)
            R_WP = R_WP[:num_e, :num_e]
        num_p = 3 if full_pose else num_e
        if len(c.k_P) != num_p:
            names = getattr(task, "error_components", None)
            space = (f" of the task space {getattr(task, 'name', '')} ({', '.join(names)}), which robot.coordinates chooses "
                     "(translation, schoenflies or pose)") if names else ""
            raise ConfigError("k_P", c.k_P, f"{num_p} principal stiffnesses, one per {'translation' if full_pose else 'external coordinate'}"
                              + space)
        for name in ("d_P", "hd_P", "mass_P"):
            if getattr(c, name) and len(getattr(c, name)) != num_p:
                raise ConfigError(name, getattr(c, name), f"{num_p} principal values, or nothing")
        if not full_pose:
            for name in ("k_R", "R_WR", "inertia_R", "d_R", "hd_R"):
                if getattr(c, name):
                    raise ConfigError(name, getattr(c, name), "nothing: rotational gains are for a full pose (robot: !Serial {coordinates: pose})")
            return make_gains(
                check_law(c.law), c.k_P, R_WP, mass=c.mass_P or c.mass, comparison=c.comparison or None, zeta=c.zeta,
                psi=c.psi, d_P=c.d_P or None, hd_P=c.hd_P or None, alpha=c.alpha, n=c.n, Ts=c.Ts, dc_gain=dc_gain)
        return _pose_gains(c, dc_gain)


def _pose_gains(c, dc_gain) -> ImpedanceGains:
    """The 6 x 6 gains of a full pose, [w; v] order: blockdiag(R_WR^T diag(k_R) R_WR, R_WP^T diag(k_P) R_WP)."""
    from ..core.checks import check_positive

    if len(c.k_R) != 3:
        raise ConfigError("k_R", c.k_R, "3 principal rotational stiffnesses [N m/rad] for a full pose")
    for name in ("inertia_R", "d_R", "hd_R"):
        if getattr(c, name) and len(getattr(c, name)) != 3:
            raise ConfigError(name, getattr(c, name), "3 principal values, or nothing")
    if not c.inertia_R and not (c.d_R and (c.hd_R or not law_terms(c.law).half_derivative)):
        raise ConfigError("inertia_R", c.inertia_R, "3 inertias [kg m^2] of the rotational axes (the m of eqs. 17, 21, 22), "
                                                    "or explicit d_R and hd_R")
    k_R = [check_positive(k, f"k_R[{i}]") for i, k in enumerate(c.k_R)]
    # Each element checked under the key the user wrote, before k_R and k_P (d_R and d_P, ...) are
    # joined into one 6-vector whose index would name the wrong key.
    [check_positive(k, f"k_P[{i}]") for i, k in enumerate(c.k_P)]
    for name in ("d_R", "d_P", "hd_R", "hd_P"):
        [check_positive(v, f"{name}[{i}]", allow_zero=True) for i, v in enumerate(getattr(c, name))]
    inertia = [check_positive(m, f"inertia_R[{i}]") for i, m in enumerate(c.inertia_R or [1.0] * 3)]
    mass = c.mass_P or [c.mass] * 3
    [check_positive(m, f"mass_P[{i}]" if c.mass_P else "mass") for i, m in enumerate(mass)]
    R = principal_rotation(c, _TaskSize(6, full_pose=True))  # (blockdiag(R_WR, R_WP), [w; v])
    explicit = lambda rot, lin: (list(rot) + list(lin)) if (rot and lin) else None  # noqa: E731
    return make_gains(check_law(c.law), k_R + list(c.k_P), R, mass=inertia + list(mass), comparison=c.comparison or None,
                      zeta=c.zeta, psi=c.psi, d_P=explicit(c.d_R, c.d_P), hd_P=explicit(c.hd_R, c.hd_P),
                      alpha=c.alpha, n=c.n, Ts=c.Ts, dc_gain=dc_gain)


def check_damper_order(alpha, key: str) -> float:
    """``alpha`` as a float, or a ConfigError naming ``key``: the fractional damper's order, a
    number in (0, 2)."""
    if isinstance(alpha, bool) or not isinstance(alpha, (int, float)) or not 0 < alpha < 2:
        raise ConfigError(key, alpha, "a differentiation order in (0, 2)")
    return float(alpha)


def iir_dc_gain(frac_filter):
    """The DC gain the gains carry for ``frac_filter``: H(1) of an IIR discretisation; None for the
    GL ones (None included), whose W_alpha(n)/Ts^alpha the gains compute from their alpha and n."""
    return None if frac_filter is None or frac_filter.spec["kind"].startswith("gl") else frac_filter.dc_gain()


def with_auto_masses(scenario, robot, task):
    """``controller.auto_mass``: the scenario with mass_P (and inertia_R) replaced by the diagonal of the
    robot's task-space inertia at the start pose in the gains' principal frames, and that
    :class:`~kdhd_drake.core.task_inertia.PrincipalInertia` (the off-diagonal share reported)."""
    import dataclasses

    from ..core.task_inertia import principal_inertia

    c = scenario.controller  # (mass, mass_P and inertia_R, if given, are replaced by what the robot has)
    x0 = reference_trajectory(scenario.trajectory, task, scenario.end_time + 2 * c.Ts, c.Ts).value(0.0).ravel()
    Lambda = robot.inertia_at(x0, plant_config=scenario.plant_config)
    if Lambda is None:
        raise ConfigError("controller.auto_mass", True, "a robot that gives its task-space inertia (inertia_at)")
    with scenario_section("controller"):
        pi = principal_inertia(Lambda, principal_rotation(c, task))
    m = [float(v) for v in pi.masses]
    changes = {"mass_P": m[3:], "inertia_R": m[:3]} if task.full_pose else {"mass_P": m}
    return dataclasses.replace(scenario, controller=dataclasses.replace(c, **changes)), pi


def principal_rotation(c, task) -> np.ndarray:
    """R (num_e x num_e, rows: the principal axes in W) of the gains of ``c``: R_WP, for a full pose
    blockdiag(R_WR, R_WP) in [w; v], for Schoenflies motion R_WP with the yaw."""
    from ..core.impedance import schoenflies_rotation
    from ..core.rotation import check_rotation_matrix

    R_WP = principal_frame_P(c)
    if task.full_pose:
        R = np.zeros((6, 6))
        R[:3, :3] = check_rotation_matrix(c.R_WR, "R_WR") if c.R_WR else np.eye(3)
        R[3:, 3:] = R_WP
        return R
    if task.num_e == 4:
        return schoenflies_rotation(R_WP)
    return R_WP[:task.num_e, :task.num_e]


def scheduled_gains(c, task, gains, frac_filter, changes, Lambda_W=None):
    """The ScheduledGains of ``changes`` (the scenario's schedule) from the controller ``c``'s
    ``gains`` (and its filter ``frac_filter``, None for the paper's GL): each change's gains from
    the controller section as it then stands, or None."""
    import dataclasses

    from ..core.impedance import table2_ratios
    from ..core.schedule import ScheduledGains

    if not changes:
        return None
    out, current, end = [], c, 0.0
    for i, ch in enumerate(changes):
        key = f"schedule[{i}]"
        if not ch.t >= end - 1e-12:
            raise ConfigError(f"{key}.t", ch.t, f"a time >= {end:g} s (after the previous change's transition)")
        if not ch.transition_s >= 0:
            raise ConfigError(f"{key}.transition_s", ch.transition_s, "a duration in s >= 0 (0: a step)")
        edit = {}
        if ch.k_P:
            edit["k_P"] = list(ch.k_P)
        if ch.k_R:
            edit["k_R"] = list(ch.k_R)
        if ch.zeta is not None or ch.psi is not None:
            zeta, psi = (table2_ratios(current.law, current.comparison) if current.comparison else (current.zeta, current.psi))
            edit.update(comparison="", zeta=ch.zeta if ch.zeta is not None else zeta, psi=ch.psi if ch.psi is not None else psi)
        if ch.alpha is not None:
            edit["alpha"] = check_damper_order(ch.alpha, f"{key}.alpha")
        if ch.n is not None:
            edit["n"] = ch.n
        if not edit:
            raise ConfigError(key, "a change", "k_P, k_R, zeta, psi, alpha or n: something that changes")
        current = dataclasses.replace(current, **edit)
        dc_gain = iir_dc_gain(frac_filter and frac_filter.with_order(current.alpha, current.n))
        try:
            g = controller_gains(current, task, dc_gain, Lambda_W)
        except ConfigError as err:
            raise ConfigError(err.parameter.replace("controller.", f"{key}.", 1), err.value, err.expected) from err
        out.append((float(ch.t), float(ch.transition_s), g))
        end = ch.t + ch.transition_s
    return ScheduledGains(gains, tuple(out))

