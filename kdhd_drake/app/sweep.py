"""``kdhd-drake sweep SPEC.yaml --out DIR``: a scenario run over axes of any of its keys, on a local
process pool or on Ray, one row per run in a Parquet table that a rerun resumes.

The spec (YAML)::

    base: ../scenarios/case_a.yaml      # a scenario file (relative to the spec), or a scenario inline
    changes: {duration: 2.0}            # optional: applied to the base first
    axes:                               # dotted scenario paths; each a list, a linspace, a logspace,
      - {path: controller.zeta, values: [0.3, 0.5, 0.8]}        # or random samples with a seed
      - {path: controller.psi, linspace: [0.5, 1.5, 5]}
      - {path: "environment[0].stiffness", logspace: [3, 7, 9]}   # 10^3 .. 10^7 (quote a path with [i])
      - {path: "controller.k_P[2]", random: {low: 1.0e3, high: 1.0e4, n: 10, seed: 1, log: true}}
    combine: grid                       # or zip (axes of one length)
    metrics: [table3, E_tot_N2s]        # names, or prefixes of names, of the run metrics
    extrapolate: false                  # also each metric at the plant-step limit (two runs a point)
    heatmap: table3.iae_x_mm_s          # two axes: the metric of heatmap.png (default: the first)
    pareto: [iae_total_mm_s, E_tot_N2s] # two metrics to minimise: pareto.png
    group_by: controller.law            # optional: one colour and one front per value of an axis

Rows: the axis values, ``hash`` (of the whole resolved scenario, as YAML), ``status`` ("ok",
"error" for a bad value, "unhealthy" for a stopped simulation), ``error``, the metrics, ``wall_s``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..core.errors import ConfigError, KdhdError, SimulationHealthError, WorkspaceError
from ..scenario.files import dump_scenario, load_scenario, load_scenario_text, scenario_hash, with_changes
from ..scenario.schema import Scenario
from .backends import Progress, make_backend
from .outputs import atomic_write_bytes, ensure_writable_dir, write_csv

COMBINE = ("grid", "zip")
CSV_MAX_ROWS = 10_000


@dataclass(eq=False)
class Axis:
    path: str
    values: list


@dataclass(eq=False)
class SweepSpec:
    base: Scenario
    axes: list
    combine: str = "grid"
    metrics: list = field(default_factory=lambda: ["table3"])
    extrapolate: bool = False
    heatmap: str | None = None
    pareto: list | None = None
    group_by: str | None = None


def axis_values(spec: dict, key: str) -> list:
    """The values of one axis from its spec: ``values``, ``linspace`` [a, b, n], ``logspace``
    [a, b, n] (10^a .. 10^b), to 15 significant digits, or ``random`` {low, high, n, seed, log}."""
    kinds = [k for k in ("values", "linspace", "logspace", "random") if k in spec]
    if len(kinds) != 1:
        raise ConfigError(f"{key}", spec, "one of values, linspace, logspace, random")
    kind, v = kinds[0], spec[kinds[0]]
    if kind == "values":
        if not isinstance(v, list) or not v:
            raise ConfigError(f"{key}.values", v, "a non-empty list")
        return list(v)
    if kind in ("linspace", "logspace"):
        if not (isinstance(v, list) and len(v) == 3 and float(v[2]).is_integer() and v[2] >= 1):
            raise ConfigError(f"{key}.{kind}", v, "[start, stop, number of values >= 1]")
        fn = np.linspace if kind == "linspace" else np.logspace
        # To 15 significant digits: the grid's values as a person writes them (0.45, not the
        # 0.44999999999999996 that a + i (b - a)/(n - 1) gives), run and written alike.
        return [float(f"{x:.15g}") for x in fn(float(v[0]), float(v[1]), int(v[2]))]
    need = {"low", "high", "n"}
    if not isinstance(v, dict) or not need <= set(v) or not float(v["n"]).is_integer() or v["n"] < 1:
        raise ConfigError(f"{key}.random", v, "{low, high, n >= 1, seed, log}")
    rng = np.random.default_rng(int(v.get("seed", 0)))
    lo, hi = float(v["low"]), float(v["high"])
    if v.get("log", False):
        if not 0 < lo < hi:
            raise ConfigError(f"{key}.random", v, "0 < low < high for log samples")
        return [float(x) for x in np.exp(rng.uniform(math.log(lo), math.log(hi), int(v["n"])))]
    return [float(x) for x in rng.uniform(lo, hi, int(v["n"]))]


def points(spec: SweepSpec) -> list[dict]:
    """Every point of the sweep, {path: value}, in order (grid: the last axis fastest)."""
    if spec.combine == "zip":
        n = {len(a.values) for a in spec.axes}
        if len(n) != 1:
            raise ConfigError("combine", "zip", f"axes of one length (they have {sorted(n)})")
        return [{a.path: a.values[i] for a in spec.axes} for i in range(n.pop())]
    import itertools

    return [dict(zip((a.path for a in spec.axes), combo)) for combo in itertools.product(*(a.values for a in spec.axes))]


def read_spec_file(path) -> dict:
    """The YAML of a sweep or tuning spec, untyped (the spec functions check every key)."""
    import yaml

    path = Path(path)
    try:
        return yaml.safe_load(path.read_text())
    except FileNotFoundError as err:
        raise ConfigError("spec", str(path), "an existing YAML file") from err
    except yaml.YAMLError as err:
        raise ConfigError("spec", str(path), f"valid YAML ({str(err).splitlines()[0]})") from err


def load_spec(path) -> SweepSpec:
    """A SweepSpec from a YAML file; every key checked (ConfigError naming it)."""
    return spec_from_dict(read_spec_file(path), Path(path).parent)


def spec_from_dict(data: dict, folder: Path = Path(".")) -> SweepSpec:
    known = {"base", "changes", "axes", "combine", "metrics", "extrapolate", "heatmap", "pareto", "group_by"}
    if not isinstance(data, dict) or set(data) - known:
        raise ConfigError("spec", sorted(set(data or {}) - known) if isinstance(data, dict) else data,
                          f"a mapping of {sorted(known)}")
    base = data.get("base")
    if isinstance(base, str):
        p = Path(base) if Path(base).is_absolute() else folder / base
        scenario = load_scenario(p)
    elif isinstance(base, dict):
        import yaml

        scenario = load_scenario_text(yaml.safe_dump(base), source="spec base")
    else:
        raise ConfigError("base", base, "a scenario file's path or a scenario mapping")
    scenario = with_changes(scenario, data.get("changes") or {})
    axes = []
    for i, a in enumerate(data.get("axes") or []):
        if not isinstance(a, dict) or "path" not in a:
            raise ConfigError(f"axes[{i}]", a, "a mapping with a path and its values")
        values = axis_values(a, f"axes[{i}]")
        with_changes(scenario, {a["path"]: values[0]})  # the path exists (ConfigError naming it otherwise)
        axes.append(Axis(a["path"], values))
    if not axes:
        raise ConfigError("axes", data.get("axes"), "at least one axis")
    combine = data.get("combine", "grid")
    if combine not in COMBINE:
        raise ConfigError("combine", combine, f"one of {COMBINE}")
    metrics = data.get("metrics", ["table3"])
    if not isinstance(metrics, list) or not all(isinstance(m, str) for m in metrics):
        raise ConfigError("metrics", metrics, "a list of metric names")
    pareto = data.get("pareto")
    if pareto is not None and (not isinstance(pareto, list) or len(pareto) != 2):
        raise ConfigError("pareto", pareto, "two metric names")
    group_by = data.get("group_by")
    if group_by is not None and group_by not in [a.path for a in axes]:
        raise ConfigError("group_by", group_by, f"one of the axes {[a.path for a in axes]}")
    return SweepSpec(scenario, axes, combine, metrics, bool(data.get("extrapolate", False)), data.get("heatmap"),
                     pareto, group_by)


def select_metrics(all_metrics: dict, wanted) -> dict:
    """The metrics named in ``wanted``, by exact name or as a prefix (``table3`` -> ``table3.*``)."""
    return {k: v for k, v in all_metrics.items()
            if any(k == w or k.startswith(w + ".") or k.startswith(w + "[") for w in wanted)}


def run_point(task) -> dict:
    """One run of a sweep, in a worker: (scenario YAML, metrics, extrapolate) -> row of metrics,
    with status "ok", "error" or "unhealthy" (never raises for a bad scenario)."""
    text, wanted, extrapolate = task
    from ..scenario.resolve import refined
    from ..scenario.run import simulate
    from .runner import extrapolated_metrics, run_metrics, scalar_metrics

    t0 = time.perf_counter()
    try:
        s = load_scenario_text(text, source="sweep point")
        metrics = run_metrics(simulate(s))
        row = select_metrics(scalar_metrics(metrics), wanted)
        if extrapolate:
            ex = extrapolated_metrics(metrics, run_metrics(simulate(refined(s))))
            for k, v in ex.items():
                if k in row:
                    row[k + ":limit"], row[k + ":error"] = v["limit"], v["error"]
        row.update(status="ok", error="")
    except SimulationHealthError as err:
        row = {"status": "unhealthy", "error": str(err)}
    except (ConfigError, WorkspaceError, KdhdError) as err:
        row = {"status": "error", "error": str(err)}
    except Exception as err:  # a worker never takes the sweep down: the row says what happened
        row = {"status": "error", "error": f"{type(err).__name__}: {err}"}
    row["wall_s"] = time.perf_counter() - t0
    return row


def point_name(point: dict) -> str:
    """A run's name from what the sweep set, and only that (the base scenario's own name may say a
    law or a comparison that the point changes): ``sweep_law=KD_zeta=0.3``."""
    return "sweep" + "".join(f"_{k.split('.')[-1]}={v:.4g}" if isinstance(v, float) else f"_{k.split('.')[-1]}={v}"
                             for k, v in point.items())


def read_table(path: Path) -> list[dict]:
    if not path.exists():
        return []
    import pyarrow.parquet as pq

    return pq.read_table(path).to_pylist()


def write_table(out: Path, rows: list[dict], columns: list[str]) -> None:
    """results.parquet (and results.csv for small sweeps), each written whole and swapped in."""
    import io

    import pyarrow as pa
    import pyarrow.parquet as pq

    keys = columns + sorted({k for r in rows for k in r} - set(columns))
    table = pa.Table.from_pylist([{k: r.get(k) for k in keys} for r in rows])
    buf = io.BytesIO()
    pq.write_table(table, buf)
    atomic_write_bytes(out / "results.parquet", buf.getvalue())
    if len(rows) <= CSV_MAX_ROWS:
        write_csv(out / "results.csv", keys, [["" if r.get(k) is None else r.get(k) for k in keys] for r in rows])


def run_sweep(spec: SweepSpec, out, jobs=None, ray=None, progress=True, on_row=None) -> list[dict]:
    """Run every point not yet in ``out``/results.parquet; return all rows. The table is rewritten
    after every finished run, so an interruption loses only the runs in flight."""
    out = ensure_writable_dir(out)
    pts = points(spec)
    scenarios = [with_changes(spec.base, p) for p in pts]
    for p, s in zip(pts, scenarios):
        s.name = point_name(p)
    hashes = [scenario_hash(s) for s in scenarios]
    done = {r["hash"]: r for r in read_table(out / "results.parquet")}
    todo = [i for i, h in enumerate(hashes) if h not in done]
    rows = list(done.values())
    columns = [a.path for a in spec.axes] + ["hash", "status", "error"]
    bar = Progress(len(todo), count_failures=True) if progress else None
    if progress and done:
        print(f"kdhd-drake sweep: {len(pts) - len(todo)} of {len(pts)} runs already in {out}/results.parquet",
              flush=True)
    if todo:
        backend = make_backend(jobs, ray)
        try:
            tasks = [(dump_scenario(scenarios[i]), spec.metrics, spec.extrapolate) for i in todo]
            for j, row in backend.imap_unordered(run_point, tasks):
                i = todo[j]
                rows.append({**pts[i], "hash": hashes[i], **row})
                write_table(out, rows, columns)
                if bar:
                    bar.tick(scenarios[i].name, row["status"] == "ok")
                if on_row:
                    on_row(rows[-1])
        finally:
            backend.close()
    write_table(out, rows, columns)
    if spec.heatmap is not None or len(spec.axes) == 2:
        heatmap(out / "heatmap.png", spec, rows)
    if spec.pareto:
        pareto_plot(out / "pareto.png", spec, rows)
    return rows


def pareto_front(values: np.ndarray) -> np.ndarray:
    """Indices of the non-dominated rows of ``values`` (n x 2, both minimised)."""
    keep = []
    for i, v in enumerate(values):
        dominated = np.any(np.all(values <= v, axis=1) & np.any(values < v, axis=1))
        if not dominated:
            keep.append(i)
    return np.array(keep, dtype=int)


def _metric_names(rows):
    return sorted({k for r in rows for k in r if isinstance(r.get(k), float) and k != "wall_s"})


def heatmap(path, spec: SweepSpec, rows) -> None:
    """A metric over two axes (the spec's ``heatmap``, else the first metric)."""
    if len(spec.axes) != 2:
        return
    ok = [r for r in rows if r.get("status") == "ok"]
    names = _metric_names(ok)
    metric = spec.heatmap or (names[0] if names else None)
    if metric is None:
        return
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .outputs import save_figure

    a, b = spec.axes
    grid = np.full((len(a.values), len(b.values)), np.nan)
    for r in ok:
        if r[a.path] in a.values and r[b.path] in b.values and metric in r:
            grid[a.values.index(r[a.path]), b.values.index(r[b.path])] = r[metric]
    fig, ax = plt.subplots(figsize=(1.2 * len(b.values) + 3, 0.6 * len(a.values) + 2.5))
    im = ax.imshow(grid, origin="lower", aspect="auto", cmap="viridis")
    ax.set_xticks(range(len(b.values)), [f"{v:.3g}" if isinstance(v, float) else str(v) for v in b.values],
                  rotation=45, fontsize=8)
    ax.set_yticks(range(len(a.values)), [f"{v:.3g}" if isinstance(v, float) else str(v) for v in a.values], fontsize=8)
    ax.set_xlabel(b.path)
    ax.set_ylabel(a.path)
    for i in range(grid.shape[0]):
        for j in range(grid.shape[1]):
            if np.isfinite(grid[i, j]):
                ax.text(j, i, f"{grid[i, j]:.3g}", ha="center", va="center", fontsize=7, color="w")
    fig.colorbar(im, ax=ax, label=metric)
    ax.set_title(f"{metric} over {a.path} and {b.path} (blank: failed)", fontsize=9)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    plt.close(fig)


def pareto_plot(path, spec: SweepSpec, rows) -> None:
    """Every run in the plane of the two ``pareto`` metrics, the non-dominated front of each group."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .outputs import save_figure

    m1, m2 = spec.pareto
    ok = [r for r in rows if r.get("status") == "ok" and m1 in r and m2 in r]
    groups = sorted({str(r[spec.group_by]) for r in ok}) if spec.group_by else ["all runs"]
    fig, ax = plt.subplots(figsize=(6.5, 4.8))
    for g in groups:
        sel = [r for r in ok if not spec.group_by or str(r[spec.group_by]) == g]
        v = np.array([[r[m1], r[m2]] for r in sel])
        if not len(v):
            continue
        label = f"{spec.group_by.split('.')[-1]} = {g}" if spec.group_by else g
        line = ax.plot(v[:, 0], v[:, 1], "o", ms=4, alpha=0.5, label=label)[0]
        front = pareto_front(v)
        f = v[front[np.argsort(v[front, 0])]]
        ax.plot(f[:, 0], f[:, 1], "-", color=line.get_color(), lw=1.5)
    ax.set_xlabel(m1)
    ax.set_ylabel(m2)
    ax.set_title("Pareto fronts (both minimised)", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    plt.close(fig)

