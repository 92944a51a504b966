"""The paper's figures, from simulated runs (used by ``reproduce``)."""

from __future__ import annotations

import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..core.metrics import TABLE3_COLUMNS  # noqa: E402
from ..core.paper import TABLE3  # noqa: E402
from .outputs import save_figure  # noqa: E402
from .plotting import plot_actuation_forces, plot_external_coordinates, plot_weight_sum  # noqa: E402


def figure1(out):
    return plot_weight_sum(100, out / "fig01_weight_sum.png").name


def case_a_figures(out, runs_k1e3, runs_k1e4):
    f = {}
    for tag, runs, k in (("04", runs_k1e3, "1e3"), ("06", runs_k1e4, "1e4")):
        title = f"Case A, k = {k} N/m, comparison I, t_ramp = 0.5 s, t_stop = 3 s"
        f[f"fig{tag}"] = plot_external_coordinates(runs, out / f"fig{tag}_case_a_k{k}_coordinates.png",
                                                   title + ": external coordinates").name
        nxt = f"{int(tag) + 1:02d}"
        f[f"fig{nxt}"] = plot_actuation_forces(runs, out / f"fig{nxt}_case_a_k{k}_forces.png",
                                               title + ": actuation forces").name
    return f


def case_b_figures(out, runs):
    title = "Case B, comparison II, F = (100, 100, 100) N"
    return {
        "fig08": plot_external_coordinates(runs, out / "fig08_case_b_coordinates.png", title + ": external coordinates").name,
        "fig09": plot_actuation_forces(runs, out / "fig09_case_b_forces.png", title + ": actuation forces").name,
    }


def case_c_figures(out, runs_by_force):
    f = {}
    for force, runs in runs_by_force.items():
        F = runs[0].scenario.wrench.force_W
        name = "fig10_case_c_coordinates.png" if force == "discussion" else "fig10b_case_c_text_force_coordinates.png"
        f["fig10" if force == "discussion" else "fig10b"] = plot_external_coordinates(
            runs, out / name, f"Case C, comparison II, F = ({F[0]:g}, {F[1]:g}, {F[2]:g}) N "
                              f"({'fits the discussion' if force == 'discussion' else 'as printed'})").name
    f["fig11"] = case_c_plane(out, runs_by_force)
    return f


def case_c_plane(out, runs_by_force):
    """Figure 11: x-y plane, force and steady-state displacement, with the principal axes."""
    fig, axes = plt.subplots(1, len(runs_by_force), figsize=(5.2 * len(runs_by_force), 5))
    for ax, (force, runs) in zip(np.atleast_1d(axes), runs_by_force.items()):
        F = np.asarray(runs[0].scenario.wrench.force_W)
        kd = next(r for r in runs if r.scenario.controller.law == "KD")
        d = (kd["x"][-1] - kd["xd"][-1]) * 1e3  # mm
        scale = 60.0 / max(np.linalg.norm(F[:2]), 1e-9)
        ax.annotate("", xy=(F[0] * scale, F[1] * scale), xytext=(0, 0),
                    arrowprops=dict(arrowstyle="-|>", color="tab:red", lw=2))
        ax.text(F[0] * scale * 1.05, F[1] * scale * 1.05 + 3, "F (scaled)", color="tab:red")
        ax.annotate("", xy=(d[0], d[1]), xytext=(0, 0), arrowprops=dict(arrowstyle="-|>", color="tab:blue", lw=2))
        ax.text(-70, -68, f"$x_{{ss}}$ = ({d[0]:.1f}, {d[1]:.1f}) mm", color="tab:blue")
        for ang, lab in ((45, "$x_P$ (1e3 N/m)"), (135, "$y_P$ (2e4 N/m)")):
            u = np.array([math.cos(math.radians(ang)), math.sin(math.radians(ang))]) * 70
            ax.plot([-u[0], u[0]], [-u[1], u[1]], color="grey", ls=":", lw=1)
            ax.text(u[0] * 0.95, u[1] * 0.95, lab, color="grey", fontsize=8)
        ax.set_aspect("equal")
        ax.set_xlim(-75, 75)
        ax.set_ylim(-75, 75)
        ax.axhline(0, color="k", lw=0.5)
        ax.axvline(0, color="k", lw=0.5)
        ax.set_xlabel("$x_W$ [mm]")
        ax.set_ylabel("$y_W$ [mm]")
        ax.set_title(f"F = ({F[0]:g}, {F[1]:g}, {F[2]:g}) N: "
                     f"{'fits the discussion' if force == 'discussion' else 'as printed'}", fontsize=9)
        ax.grid(alpha=0.3)
    fig.suptitle("Figure 11: case C, x-y plane, force and steady-state displacement (KD)", fontsize=10)
    fig.tight_layout()
    name = "fig11_case_c_xy_plane.png"
    save_figure(fig, out / name, dpi=110)
    plt.close(fig)
    return name


def table3_difference_map(out, diffs_by_label):
    """Heat map of the percent differences from Table 3, one panel per reading."""
    rows = [f"{c} {law} {tr:g}s" for (c, law, tr) in TABLE3]
    fig, axes = plt.subplots(1, len(diffs_by_label), figsize=(7.2 * len(diffs_by_label), 5.6))
    for ax, (label, d) in zip(np.atleast_1d(axes), diffs_by_label.items()):
        im = ax.imshow(d, cmap="RdBu_r", vmin=-12, vmax=12, aspect="auto")
        ax.set_xticks(range(len(TABLE3_COLUMNS)), [c.rsplit("_", 1)[0] for c in TABLE3_COLUMNS], rotation=60, fontsize=7)
        ax.set_yticks(range(len(rows)), rows, fontsize=7)
        for i in range(d.shape[0]):
            for j in range(d.shape[1]):
                ax.text(j, i, f"{d[i, j]:.1f}", ha="center", va="center", fontsize=5.5,
                        color="white" if abs(d[i, j]) > 8 else "black")
        ax.set_title(label if len(label) < 70 else label[:67] + "...", fontsize=8)
    fig.colorbar(im, ax=axes, shrink=0.7, label="difference from Table 3 [%]")
    name = "table3_differences.png"
    save_figure(fig, out / name, dpi=120)
    plt.close(fig)
    return name


def latency_figure(path, edges, counts, lat: dict, missed: int, Ts=None):
    """The bus's latency histogram (status sent -> its command at the robot), with the period Ts
    (a deadline) marked: ``edges`` [ms] and ``counts`` of the histogram, ``lat`` its statistics [s]."""
    fig, ax = plt.subplots(figsize=(6, 3.2))
    ax.bar(edges[:-1], counts, width=np.diff(edges), align="edge", color="tab:blue")
    if Ts:
        ax.axvline(Ts * 1e3, color="tab:red", lw=1, label=f"Ts = {Ts * 1e3:g} ms (a deadline)")
        ax.legend()
    ax.set_xlabel("status sent -> its command at the robot [ms]")
    ax.set_ylabel("commands")
    ax.set_yscale("log")
    ax.set_title(f"latency: median {lat['median'] * 1e3:.2f} ms, 99th percentile {lat['p99'] * 1e3:.2f} ms, "
                 f"{missed} missed", fontsize=9)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    plt.close(fig)
