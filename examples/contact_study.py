"""KD, KDHD and KDHDc in contact: the contact force of each law in the three shipped contact
scenarios, and a coupled-stability map against the environment's stiffness.

    python examples/contact_study.py --out examples_out/contact [--jobs 2] [--n-stiffnesses 9]

Writes contact_forces.png (normal force against time, one panel per scenario, and the slide's
tangential error and friction force), contact_map.png (peak-force overshoot and bounces against
the wall's stiffness, 1e3 to 1e7 N/m, for the three laws with the three Table 2 tunings, on the
impact at 0.2 m/s), contact_map.csv, contact_metrics.csv, and contact_impact.html (a Meshcat
recording of the impact with KDHDc, the contact force drawn by Drake's contact visualizer).
"""

from pathlib import Path

import numpy as np

from kdhd_drake.app.cli import script_parser
from kdhd_drake.app.outputs import atomic_write_text, ensure_writable_dir, save_figure, write_csv
from kdhd_drake.app.plotting import law_colour
from kdhd_drake.app.reproduce import run_all
from kdhd_drake.core.contact_metrics import contact_metrics, normal_force
from kdhd_drake.scenario.cases import shipped_scenario
from kdhd_drake.scenario.files import with_changes

LAWS = ("KD", "KDHD", "KDHDc")
SCENARIOS = ("contact_press", "contact_impact", "contact_slide")
COMPARISONS = ("I", "II", "III")
STYLES = {"I": "-", "II": "--", "III": ":"}


def runs(n_stiffness: int):
    """{key: scenario}: the three scenarios with each law, and the map's impacts."""
    out = {}
    for name in SCENARIOS:
        for law in LAWS:
            out[(name, law)] = with_changes(shipped_scenario(name), {"controller.law": law, "name": f"{name}_{law}"})
    for k_e in np.logspace(3, 7, n_stiffness):
        for law in LAWS:
            for comp in COMPARISONS:
                out[("map", law, comp, float(k_e))] = with_changes(shipped_scenario("contact_impact"), {
                    "controller.law": law, "controller.comparison": comp, "environment[0].stiffness": float(k_e),
                    "name": f"contact_map_{law}_{comp}_{k_e:.3g}"})
    return out


def main(argv=None):
    ap = script_parser(__doc__)
    ap.add_argument("--out", default="examples_out/contact", help="output folder")
    ap.add_argument("--jobs", type=int, default=None, help="parallel runs (default: all cores)")
    ap.add_argument("--n-stiffnesses", type=int, default=9, metavar="N",
                    help="how many wall stiffnesses the map has, spaced logarithmically from 1e3 to 1e7 N/m")
    ap.add_argument("--no-recording", action="store_true", help="skip contact_impact.html")
    args = ap.parse_args(argv)
    out = ensure_writable_dir(Path(args.out))
    scenarios = runs(args.n_stiffnesses)
    results = run_all(list(scenarios.values()), args.jobs, progress=True)
    sig = {key: results[repr(s)] for key, s in scenarios.items()}
    metrics = {key: contact_metrics(r.t, r["Fc"], r["nc"], r["penetration"], r["in_contact"]) for key, r in sig.items()}
    names = list(next(iter(metrics.values())))
    write_csv(out / "contact_metrics.csv", ["scenario", "law", *names],
              [[k[0], k[1], *[metrics[k][n] for n in names]] for k in metrics if k[0] != "map"])
    write_csv(out / "contact_map.csv", ["law", "comparison", "stiffness_N_per_m", *names],
              [[k[1], k[2], k[3], *[metrics[k][n] for n in names]] for k in metrics if k[0] == "map"])
    _forces_figure(out, sig)
    _map_figure(out, metrics)
    lines = ["| scenario | law | peak normal force (N) | steady (N) | overshoot | bounces | settling (s) |",
             "|---|---|---|---|---|---|---|"]
    for k, m in metrics.items():
        if k[0] != "map":
            lines.append(f"| {k[0]} | {k[1]} | {m['peak_normal_force_N']:.1f} | {m['steady_normal_force_N']:.2f} | "
                         f"{m['overshoot']:.2f} | {m['bounces']} | {m['settling_time_s']:.3f} |")
    atomic_write_text(out / "contact_metrics.md", "\n".join(lines) + "\n")
    print("\n".join(lines))
    if not args.no_recording:
        peak = float(np.max(normal_force(sig[("contact_impact", "KDHDc")]["Fc"], sig[("contact_impact", "KDHDc")]["nc"])))
        record_impact(out / "contact_impact.html", peak_force_N=peak)
    print(f"wrote {out}/")
    return metrics


# The recording: the robot lifted above Meshcat's ground grid (as in case_a.html), the camera on
# the tool and the wall, the largest contact force drawn this long (Drake draws the force on both
# bodies: an arrow each way from the contact point, 2 F / (N per m) end to end).
LIFT_M = 0.9
ARROW_M = 0.3


def record_impact(path, law="KDHDc", peak_force_N=None):
    """A Meshcat recording of the impact, with Drake's illustration and contact visualizers
    (ApplyVisualizationConfig, ContactVisualizer), saved as a page that plays offline. The force
    arrows are scaled so that ``peak_force_N`` (default: measured by a first run) is ARROW_M long
    end to end.
    Returns the scale [N per m of arrow]."""
    from kdhd_drake.app.animation import record_scenario
    from kdhd_drake.scenario.run import simulate

    s = with_changes(shipped_scenario("contact_impact"), {"controller.law": law})
    if peak_force_N is None:
        r = simulate(s)
        peak_force_N = float(np.max(normal_force(r["Fc"], r["nc"])))
    newtons_per_meter = 2.0 * peak_force_N / ARROW_M
    wall_W = np.array(s.environment[0].position_W)
    record_scenario(path, s, camera_W=wall_W + [0.8, -1.1, 0.45], target_W=wall_W + [0.0, 0.0, 0.2], lift_m=LIFT_M,
                    contact_newtons_per_meter=newtons_per_meter)
    return newtons_per_meter


def _forces_figure(out, sig):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(12, 7))
    for ax, name in zip(axes.flat[:3], SCENARIOS):
        for law in LAWS:
            r = sig[(name, law)]
            ax.plot(r.t, normal_force(r["Fc"], r["nc"]), color=law_colour(law), lw=1, label=law)
        ax.set_title(name, fontsize=10)
        ax.set_ylabel("normal contact force [N]")
        ax.set_xlabel("t [s]")
        ax.grid(alpha=0.3)
        top = max(np.max(normal_force(sig[(name, law)]["Fc"], sig[(name, law)]["nc"])) for law in LAWS)
        ax.set_ylim(-0.05 * top, 1.05 * top)
    axes[0, 0].legend()
    ax = axes[1, 1]
    for law in LAWS:
        r = sig[("contact_slide", law)]
        ax.plot(r.t, (r["xd"][:, 0] - r["x"][:, 0]) * 1e3, color=law_colour(law), lw=1, label=f"{law}: x_d - x [mm]")
        ax.plot(r.t, -r["Fc"][:, 0], color=law_colour(law), lw=1, ls="--", label=f"{law}: friction force [N]")
    ax.set_title("contact_slide: tangential error and friction force (x_W)", fontsize=10)
    ax.set_xlabel("t [s]")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    save_figure(fig, out / "contact_forces.png", dpi=110)
    plt.close(fig)


def _map_figure(out, metrics):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(12, 4.3))
    for law in LAWS:
        for comp in COMPARISONS:
            keys = sorted((k for k in metrics if k[0] == "map" and k[1] == law and k[2] == comp), key=lambda k: k[3])
            k_e = [k[3] for k in keys]
            kw = dict(color=law_colour(law), ls=STYLES[comp], marker="o", ms=3, lw=1.2, label=f"{law}, comparison {comp}")
            axes[0].semilogx(k_e, [metrics[k]["overshoot"] for k in keys], **kw)
            axes[1].semilogx(k_e, [metrics[k]["bounces"] for k in keys], **kw)
    axes[0].set_ylabel("peak normal force / steady - 1")
    axes[0].set_yscale("log")
    axes[1].set_ylabel("contact losses after the first contact")
    for ax in axes:
        ax.set_xlabel("wall stiffness k_e [N/m]")
        ax.grid(alpha=0.3, which="both")
    axes[1].legend(fontsize=7, ncol=3)
    fig.suptitle("Coupled stability: the impact at 0.2 m/s into walls of growing stiffness (Table 2 tunings)",
                 fontsize=10)
    fig.tight_layout()
    save_figure(fig, out / "contact_map.png", dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    main()
