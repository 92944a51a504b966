"""Does the half-derivative's benefit survive real hardware? Case A, KD against KDHD, with a
realistic encoder, a force limit below the KD peak, and 1 to 4 ms of computation delay.

    python examples/hardware_study.py --out examples_out/hardware [--jobs 2]

Writes hardware_study.csv / .md (the Table 3 metrics and the effort noise per law and variant) and
three figures: the metrics against the computation delay, the effort with and without the encoder
during a hold, and the motions under the force limit.
"""

from pathlib import Path

import numpy as np

from kdhd_drake.app.cli import script_parser
from kdhd_drake.app.outputs import atomic_write_text, ensure_writable_dir, save_figure, write_csv
from kdhd_drake.app.reproduce import run_all
from kdhd_drake.core.fractional import gl_weights
from kdhd_drake.core.hardware import noise_effort_std
from kdhd_drake.core.metrics import table3_metrics
from kdhd_drake.core.puu3_kinematics import jacobian
from kdhd_drake.scenario import cases
from kdhd_drake.scenario.files import with_changes

LAWS = ("KD", "KDHD")
ENCODER = {"sensors.resolution": [1e-6], "sensors.noise_sigma": [0.5e-6], "sensors.seed": 1}
FORCE_LIMIT_N = 30.0  # Table 3, comparison I, t_ramp 0.5 s: KD peaks at 34.74 N, KDHD at 28.52 N
DELAYS_S = (0.0, 0.001, 0.002, 0.003, 0.004)
COLUMNS = ["tau1_max_N", "tau2_max_N", "tau3_max_N", "E_tot_N2s", "emax_x_mm", "emax_y_mm", "emax_z_mm",
           "iae_x_mm_s", "iae_y_mm_s", "iae_z_mm_s", "ts_x_s", "ts_y_s", "ts_z_s"]


def variants():
    """{(variant, law): scenario}."""
    out = {}
    for law in LAWS:
        base = cases.case_a("I", law, 0.5)
        out[("ideal", law)] = base
        out[("encoder 1 um, noise 0.5 um", law)] = with_changes(base, ENCODER)
        out[(f"force limit {FORCE_LIMIT_N:g} N", law)] = with_changes(base, {"actuators.force_limit": [FORCE_LIMIT_N]})
        for d in DELAYS_S[1:]:
            out[(f"delay {d * 1e3:g} ms", law)] = with_changes(base, {"controller.computation_delay": d})
        out[("all: encoder, limit, 2 ms", law)] = with_changes(base, dict(ENCODER, **{
            "actuators.force_limit": [FORCE_LIMIT_N], "controller.computation_delay": 0.002}))
    for (v, law), s in out.items():
        s.name = f"hardware_{law}_{v.replace(' ', '_').replace(',', '').replace(':', '')}"
    return out


def effort_noise(sig, ideal, t_from=None):
    """What the encoder adds to each motor's effort: the standard deviation of tau - tau_ideal during
    the final hold (the reference is still) [N]."""
    keep = sig.t >= (5.0 if t_from is None and sig.t[-1] > 5.0 else (t_from or 0.5 * sig.t[-1]))
    return np.std(sig["tau"][keep] - ideal["tau"][keep], axis=0)


def predicted_noise(sig, sigma=0.5e-6, resolution=1e-6):
    """The closed form of the effort noise for white noise on q at the hold pose (isotropic gains),
    the counts taken as independent uniform noise of variance r^2/12 added to it."""
    sigma = np.hypot(sigma, resolution / np.sqrt(12.0))
    g = sig.resolved.gains
    c = g.HD[0, 0] * gl_weights(g.alpha, g.n) / g.Ts**g.alpha if g.law != "KD" else np.zeros(g.n + 1)
    c[0] += g.K_effective[0, 0] + g.D[0, 0] / g.Ts
    c[1] -= g.D[0, 0] / g.Ts
    J = jacobian(np.asarray(sig.scenario.trajectory.start_W))
    M = np.linalg.inv(J @ J.T)
    return noise_effort_std(c, sigma) * np.sqrt(np.diag(M @ M))


def main(argv=None):
    ap = script_parser(__doc__)
    ap.add_argument("--out", default="examples_out/hardware", help="output folder")
    ap.add_argument("--jobs", type=int, default=None, help="parallel runs (default: all cores)")
    ap.add_argument("--duration", type=float, default=0.0, help="shorter runs [s] (default: case A's 7 s)")
    args = ap.parse_args(argv)
    out = ensure_writable_dir(Path(args.out))
    runs = variants()
    if args.duration:
        runs = {k: with_changes(s, {"duration": args.duration}) for k, s in runs.items()}
    results = run_all(list(runs.values()), args.jobs, progress=True)
    sig = {key: results[repr(s)] for key, s in runs.items()}
    rows = []
    for (v, law), r in sig.items():
        m = table3_metrics(r.t, r["xd"], r["x"], r["tau"], 0.5, 3.0)
        noise = effort_noise(r, sig[("ideal", law)]) if r.resolved.encoder.noise is not None else [np.nan] * 3
        rows.append([v, law, *[m[c] for c in COLUMNS], *noise])
    header = ["variant", "law", *COLUMNS, "tau_noise_1_N", "tau_noise_2_N", "tau_noise_3_N"]
    write_csv(out / "hardware_study.csv", header, rows)
    lines = ["| variant | law | max force (N) | E_tot (N²s) | max error (mm) | IAE (mm s) | settling (s) | "
             "effort noise from the encoder (N) |",
             "|---|---|---|---|---|---|---|---|"]
    for row in rows:
        f = lambda a, b, p: ", ".join(f"{x:.{p}f}" for x in row[a:b])  # noqa: E731
        noise = f(15, 18, 4) if np.isfinite(row[15]) else "-"
        lines.append(f"| {row[0]} | {row[1]} | {f(2, 5, 2)} | {row[5]:.1f} | {f(6, 9, 1)} | {f(9, 12, 2)} | "
                     f"{f(12, 15, 3)} | {noise} |")
    enc = {law: sig[("encoder 1 um, noise 0.5 um", law)] for law in LAWS}
    lines += ["", "Effort noise from the encoder during the final hold, against the closed form (white noise of "
              "sigma^2 + r^2/12, the counts taken as uniform noise): " + "; ".join(
                  f"{law} {np.round(effort_noise(enc[law], sig[('ideal', law)]), 4).tolist()} N (closed form "
                  f"{np.round(predicted_noise(enc[law]), 4).tolist()} N)" for law in LAWS)]
    atomic_write_text(out / "hardware_study.md", "\n".join(lines) + "\n")
    print("\n".join(lines))
    _figures(out, sig, rows)
    print(f"wrote {out}/")
    return rows


def _figures(out, sig, rows):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    colors = {"KD": "tab:blue", "KDHD": "tab:purple"}
    by = {(r[0], r[1]): r for r in rows}
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
    for law in LAWS:
        keys = ["ideal"] + [f"delay {d * 1e3:g} ms" for d in DELAYS_S[1:]]
        d_ms = np.array(DELAYS_S) * 1e3
        axes[0].plot(d_ms, [sum(by[(k, law)][9:12]) for k in keys], "o-", color=colors[law], label=law)
        axes[1].plot(d_ms, [max(by[(k, law)][2:5]) for k in keys], "o-", color=colors[law], label=law)
        axes[2].plot(d_ms, [by[(k, law)][5] for k in keys], "o-", color=colors[law], label=law)
    for ax, lab in zip(axes, ("IAE x + y + z [mm s]", "largest motor force [N]", "E_tot [N² s]")):
        ax.set_xlabel("computation delay [ms]")
        ax.set_ylabel(lab)
        ax.grid(alpha=0.3)
    axes[0].legend()
    fig.suptitle("Case A, comparison I: Table 3 metrics against the computation delay", fontsize=10)
    fig.tight_layout()
    save_figure(fig, out / "hardware_delay.png", dpi=110)
    plt.close(fig)

    fig, axes = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    for ax, law in zip(axes, LAWS):
        for v, color in (("ideal", "k"), ("encoder 1 um, noise 0.5 um", colors[law])):
            r = sig[(v, law)]
            keep = r.t >= 6.0
            ax.plot(r.t[keep], r["tau"][keep, 2], "-", lw=0.8, label=f"{law}, {v}", color=color)
        ax.set_ylabel(r"$\tau_3$ [N]")
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("t [s] (final hold)")
    fig.suptitle("Effort noise from a 1 µm encoder with 0.5 µm noise", fontsize=10)
    fig.tight_layout()
    save_figure(fig, out / "hardware_noise.png", dpi=110)
    plt.close(fig)

    fig, axes = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    for law in LAWS:
        for v, ls in (("ideal", "--"), (f"force limit {FORCE_LIMIT_N:g} N", "-")):
            r = sig[(v, law)]
            axes[0].plot(r.t, (r["x"][:, 2] - r.scenario.trajectory.start_W[2]) * 1e3, ls, color=colors[law], lw=1,
                         label=f"{law}, {v}")
            axes[1].step(r.t, r["tau"][:, 2], ls, where="post", color=colors[law], lw=1)
    axes[1].axhline(FORCE_LIMIT_N, color="grey", lw=0.8, ls=":")
    axes[1].axhline(-FORCE_LIMIT_N, color="grey", lw=0.8, ls=":")
    axes[0].set_ylabel("z_W - start [mm]")
    axes[1].set_ylabel(r"$\tau_3$ applied [N]")
    axes[1].set_xlabel("t [s]")
    axes[0].legend(fontsize=7)
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.set_xlim(0, 1.5)
    fig.suptitle(f"A force limit of {FORCE_LIMIT_N:g} N (below KD's peak, above KDHD's)", fontsize=10)
    fig.tight_layout()
    save_figure(fig, out / "hardware_force_limit.png", dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    main()
