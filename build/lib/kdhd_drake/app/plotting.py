"""Figures: external coordinates and actuation forces of one or more runs (Matplotlib, no screen)."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .outputs import save_figure  # noqa: E402

LAW_COLORS = {"KD": "tab:blue", "KDHD": "tab:purple", "KDHDc": "goldenrod"}


def _label(sig):
    return sig.scenario.controller.law


def _coordinate(j, sig):
    """(axis label, scale) of external coordinate j: mm for translations, degrees for the yaw."""
    if j == 3:
        return "yaw - start [deg]", 180.0 / np.pi
    return f"{'xyz'[j]}$_W$ - start [mm]", 1e3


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
    """x, y, z of each run (and the reference of the first), one panel per axis [mm]."""
    ref = runs[0]
    n = ref["x"].shape[1]
    fig, axes = plt.subplots(n, 1, figsize=(7.5, 2.35 * n), sharex=True)
    x0 = np.asarray(ref.scenario.trajectory.start_W) if relative else np.zeros(n)
    for j, ax in enumerate(axes):
        label, scale = _coordinate(j, ref)
        ax.plot(ref.t, (ref["xd"][:, j] - x0[j]) * scale, "k--", lw=1, label="reference $x_d$")
        for sig in runs:
            ax.plot(sig.t, (sig["x"][:, j] - x0[j]) * scale, color=LAW_COLORS.get(_label(sig)), lw=1.2,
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
            ax.step(sig.t, sig["tau"][:, j], where="post", color=LAW_COLORS.get(_label(sig)), lw=1.0,
                    label=_label(sig))
        ax.set_ylabel(_effort_label(j, runs[0]))
        ax.grid(alpha=0.3)
    return _finish(fig, axes, path, title)


def plot_run(sig, path):
    """One scenario: external coordinates (left) and actuation forces (right)."""
    n = max(sig["x"].shape[1], sig["tau"].shape[1])
    fig, axes = plt.subplots(n, 2, figsize=(11, 2.35 * n), sharex=True, squeeze=False)
    x0 = np.asarray(sig.scenario.trajectory.start_W)
    for j in range(n):
        ax = axes[j, 0]
        if j < sig["x"].shape[1]:
            label, scale = _coordinate(j, sig)
            ax.plot(sig.t, (sig["xd"][:, j] - x0[j]) * scale, "k--", lw=1, label="reference")
            ax.plot(sig.t, (sig["x"][:, j] - x0[j]) * scale, color=LAW_COLORS.get(_label(sig)), label=_label(sig))
            ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        ax = axes[j, 1]
        if j < sig["tau"].shape[1]:
            ax.step(sig.t, sig["tau"][:, j], where="post", color=LAW_COLORS.get(_label(sig)))
            ax.set_ylabel(_effort_label(j, sig))
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    axes[0, 0].set_title(f"{sig.scenario.name}: external coordinates", fontsize=10)
    axes[0, 1].set_title("actuation forces", fontsize=10)
    axes[-1, 0].set_xlabel("t [s]")
    axes[-1, 1].set_xlabel("t [s]")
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
