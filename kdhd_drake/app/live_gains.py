"""The controller's gains moved while it runs, by key, each change blended in without a bump: one
mechanism for the interactive page (:class:`~kdhd_drake.app.session.Session`) and the bus
controller (``kdhd-drake controller --live-gains``).

The control values are the scenario's: the principal stiffnesses (``controller.k_P[i]``, and
``controller.k_R[i]`` for a full pose), ``controller.zeta``, ``controller.psi``, ``controller.law``,
``controller.alpha`` and ``controller.n``. The gains follow from them by the scenario's own rule
(:func:`~kdhd_drake.scenario.gains.controller_gains`: Table 2's with the new zeta and psi) and are
blended in from those applied at the moment over ``transition_s`` by the schedule's quintic
(:func:`~kdhd_drake.core.schedule.blend_gains`: K stays positive definite, a new alpha blended for
GL, the controller's history kept).
"""

from __future__ import annotations

import numpy as np

from ..core.errors import ConfigError
from ..core.impedance import LAWS

ORDER_KEYS = ("controller.alpha", "controller.n")


class LiveGains:
    """The control values of the resolved scenario ``r`` and the gains they give, moved by
    :meth:`set` and read sample by sample with :meth:`at` (a new ImpedanceGains object only when
    the gains change: the controller takes a new one at its next sample)."""

    def __init__(self, r, transition_s: float, n_max: int | None = None):
        from ..core.impedance import TABLE2, table2_ratios

        if not (isinstance(transition_s, (int, float)) and not isinstance(transition_s, bool) and transition_s >= 0):
            raise ConfigError("--transition", transition_s, "a duration in s >= 0 (0: a change at once)")
        self.r, self.transition_s, self.n_max = r, float(transition_s), n_max
        c = r.scenario.controller
        self.task = r.law.kinematics.task
        self.gain_keys = ([f"controller.k_R[{i}]" for i in range(3)] if self.task.full_pose else []) + \
            [f"controller.k_P[{i}]" for i in range(len(c.k_P))] + ["controller.zeta", "controller.psi", "controller.law"]
        zeta_t2, psi_t2 = table2_ratios(c.law, c.comparison) if c.comparison in TABLE2 else (0.7, 0.8)
        self.values = np.array((list(c.k_R) if self.task.full_pose else []) + list(c.k_P) + [
            c.zeta if c.zeta is not None else zeta_t2, c.psi if c.psi is not None else psi_t2, LAWS.index(c.law)], float)
        self.order = {"controller.alpha": float(c.alpha), "controller.n": int(c.n)}
        self.applied = self.gains_of(self.values)
        self._blend = None  # (gains from, time from, gains to) while a change blends in

    @property
    def keys(self) -> list:
        return self.gain_keys + list(ORDER_KEYS)

    def gains_of(self, v, order=None):
        """The controller's gains for the control values ``v`` (stiffnesses, zeta, psi, law) and
        ``order`` (alpha, n; None: those in force), by the scenario's rule and its filter's kind."""
        from ..scenario.files import with_changes
        from ..scenario.gains import controller_gains, iir_dc_gain

        order = self.order if order is None else order
        changes = {k: float(x) for k, x in zip(self.gain_keys[:-1], v[:-1])}
        changes.update({"controller.law": LAWS[int(round(v[-1]))], "controller.comparison": "", **order})
        return controller_gains(with_changes(self.r.scenario, changes).controller, self.task,
                                iir_dc_gain(self.r.law.filter.with_order(order["controller.alpha"], order["controller.n"])),
                                self.r.tuning_Lambda_W)

    def value(self, key: str):
        """A control value as the log writes it (the law by its name)."""
        if key in ORDER_KEYS:
            return self.order[key]
        v = self.values[self.gain_keys.index(key)]
        return LAWS[int(v)] if key == "controller.law" else float(v)

    def set(self, key: str, value, t: float) -> bool:
        """``key`` = ``value`` from the sample at ``t`` on, blended in from the gains applied then;
        False when nothing changes. A bad key or value raises ConfigError naming it (the gains it
        would give are computed, and checked, before anything changes)."""
        if key not in self.keys:
            raise ConfigError(key, value, f"one of the live keys {self.keys}")
        values, order = self.values, self.order
        if key in ORDER_KEYS:
            v = _order_value(key, value, self.n_max)
            if order[key] == v:
                return False
            order = {**order, key: v}
        else:
            if key == "controller.law":
                if value not in LAWS and value not in range(len(LAWS)):
                    raise ConfigError(key, value, f"one of {LAWS}")
                v = float(LAWS.index(value) if isinstance(value, str) else value)
            else:
                v = _number(key, value)
            i = self.gain_keys.index(key)
            if values[i] == v:
                return False
            values = values.copy()
            values[i] = v
        target = self.gains_of(values, order)  # (raises on a value the rule refuses: nothing has changed)
        self.values, self.order = values, order
        if self.transition_s > 0:
            self._blend = (self.applied, float(t), target)
        else:
            self.applied = target
        return True

    def set_many(self, changes: dict, t: float) -> dict:
        """:meth:`set` of each ``key: value`` of ``changes``, all or none (a refused one leaves
        everything as it was); returns those that changed something."""
        before = (self.values, self.order, self._blend, self.applied)
        try:
            return {k: v for k, v in changes.items() if self.set(k, v, t)}
        except ConfigError:
            self.values, self.order, self._blend, self.applied = before
            raise

    def at(self, t: float):
        """The gains for the sample at ``t``: those applied, or the blend's there."""
        from ..core.schedule import blend_gains, smooth_step

        if self._blend is not None:
            g0, t0, g1 = self._blend
            u = (t - t0) / self.transition_s
            if u > 0:
                done = u >= 1.0 - 1e-9  # (the last sample of the blend, whatever the round-off of t)
                self.applied = g1 if done else blend_gains(g0, g1, smooth_step(u))
                if done:
                    self._blend = None
        return self.applied


def _number(key, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not np.isfinite(value):
        raise ConfigError(key, value, "a finite number")
    return float(value)


def _order_value(key, value, n_max):
    if key == "controller.alpha":
        from ..scenario.gains import check_damper_order

        return check_damper_order(value, key)
    v = int(round(_number(key, value)))
    if not 1 <= v <= (n_max or 10_000):
        raise ConfigError(key, value, f"a memory of 1 to {n_max or 10_000} samples (the history the controller keeps)")
    return v
