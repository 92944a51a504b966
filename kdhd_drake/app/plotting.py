"""Figures: external coordinates and actuation forces of one or more runs (Matplotlib, no screen)."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..core.impedance import LAWS, law_terms  # noqa: E402
from .outputs import save_figure  # noqa: E402


def law_colour(law: str):
    """The law's own colour (its declaration, core.impedance.LAW_TERMS), None for a label that is no law."""
    return law_terms(law).colour if law in LAWS else None


def _label(sig):
    return sig.scenario.controller.law


def _task(sig):
    return sig.resolved.law.kinematics.task


def _coordinate(j, sig):
    """(axis label, scale) of task coordinate j: mm for a translation, mrad for a rotation (the
    units of the run's summary and metrics.json)."""
    task = _task(sig)
    name = task.error_components[j]
    if task.rotational[j]:  # a component of the rotation vector of R R_start^T, not an RPY angle
        return f"rot. vector {name} - start [mrad]", 1e3
    return f"{name}$_W$ - start [mm]", 1e3


def _displacement(sig, key, x0):
    """The pose signal ``key`` ("x" or "xd") relative to the pose x0, in the task coordinates
    (x (-) x0: for a rotation its rotation vector), one row per sample."""
    task = _task(sig)
    return np.array([task.error(x, x0) for x in sig[key]])


def _effort_label(j, sig):
    unit = sig.joint_units[j][1] if sig.joint_units else "N"
    return f"$\\tau_{j + 1}$ [{unit}]"


def _finish(fig, axes, path, title):
    """Legend, labels and title of a one-column figure; write it and close it."""
    axes[0].legend(loc="best", fontsize=8)
    axes[-1].set_xlabel("t [s]")
    if title:
        axes[0].set_title(title, fontsize=10)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    plt.close(fig)
    return path


def plot_external_coordinates(runs, path, title="", relative=True):
    """The task coordinates of each run (and the reference of the first), one panel per coordinate
    [mm, deg], relative to the reference's start (or, with ``relative`` False, absolute: a
    translation only)."""
    ref = runs[0]
    n = _task(ref).num_e
    fig, axes = plt.subplots(n, 1, figsize=(7.5, 2.35 * n), sharex=True)
    x0 = ref["xd"][0] if relative else np.zeros(ref["xd"].shape[1])
    ref_d = _displacement(ref, "xd", x0)
    for j, ax in enumerate(axes):
        label, scale = _coordinate(j, ref)
        ax.plot(ref.t, ref_d[:, j] * scale, "k--", lw=1, label="reference $x_d$")
        for sig in runs:
            ax.plot(sig.t, _displacement(sig, "x", x0)[:, j] * scale, color=law_colour(_label(sig)), lw=1.2,
                    label=_label(sig))
        ax.set_ylabel(label if relative else label.replace(" - start", ""))
        ax.grid(alpha=0.3)
    return _finish(fig, axes, path, title)


def plot_actuation_forces(runs, path, title=""):
    """tau_1, tau_2, tau_3 of each run [N], one panel per motor."""
    n = runs[0]["tau"].shape[1]
    fig, axes = plt.subplots(n, 1, figsize=(7.5, 2.35 * n), sharex=True)
    for j, ax in enumerate(axes):
        for sig in runs:
            ax.step(sig.t, sig["tau"][:, j], where="post", color=law_colour(_label(sig)), lw=1.0,
                    label=_label(sig))
        ax.set_ylabel(_effort_label(j, runs[0]))
        ax.grid(alpha=0.3)
    return _finish(fig, axes, path, title)


def plot_run(sig, path):
    """One scenario: task coordinates (left) and actuation forces (right)."""
    ne, nq = _task(sig).num_e, sig["tau"].shape[1]
    force = "force" in sig.spec  # force tracking: one more panel, the force against its setpoint
    n = max(ne + force, nq)
    fig, axes = plt.subplots(n, 2, figsize=(11, 2.35 * n), sharex=True, squeeze=False)
    x0 = sig["xd"][0]
    x_d, x = _displacement(sig, "xd", x0), _displacement(sig, "x", x0)
    for j in range(n):
        ax = axes[j, 0]
        if j < ne:
            label, scale = _coordinate(j, sig)
            ax.plot(sig.t, x_d[:, j] * scale, "k--", lw=1, label="reference")
            ax.plot(sig.t, x[:, j] * scale, color=law_colour(_label(sig)), label=_label(sig))
            ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        ax = axes[j, 1]
        if j < nq:
            ax.step(sig.t, sig["tau"][:, j], where="post", color=law_colour(_label(sig)))
            ax.set_ylabel(_effort_label(j, sig))
        ax.grid(alpha=0.3)
    if force:
        ax = axes[ne, 0]
        ax.plot(sig.t, sig["force"][:, 1], "k--", lw=1, label="setpoint")
        ax.plot(sig.t, sig["force"][:, 0], color=law_colour(_label(sig)), label="measured")
        ax.set_ylabel("force along\nthe direction [N]")
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
    for col, used in ((0, ne + force), (1, nq)):  # a column with fewer panels: no empty frame, its time axis on its last
        for j in range(used, n):
            axes[j, col].set_visible(False)
        axes[used - 1, col].xaxis.set_tick_params(labelbottom=True)
        axes[used - 1, col].set_xlabel("t [s]")
    axes[0, 0].legend(fontsize=8)
    axes[0, 0].set_title(f"{sig.scenario.name}: task coordinates", fontsize=10)
    axes[0, 1].set_title("actuation forces", fontsize=10)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    plt.close(fig)
    return path


def plot_weight_sum(n_max, path, alpha=0.5):
    """Figure 1: W_alpha(n) against the filter order n."""
    from ..core.fractional import gl_weights

    w = np.cumsum(gl_weights(alpha, n_max))
    n = np.arange(n_max + 1)
    fig, ax = plt.subplots(figsize=(6.5, 4))
    ax.plot(n, w, "o-", ms=2.5, lw=1)
    ax.axvline(10, color="grey", ls=":", lw=1)
    ax.annotate(f"$W_{{1/2}}(10) = {w[10]:.4f}$", (10, w[10]), xytext=(25, 0.5),
                arrowprops=dict(arrowstyle="->"))
    ax.set_xlabel("filter order n")
    ax.set_ylabel(f"$W_{{{alpha:g}}}(n)$")
    ax.set_title("Figure 1: sum of the truncated Grünwald–Letnikov weights", fontsize=10)
    ax.set_ylim(0, 1.05)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    plt.close(fig)
    return path
