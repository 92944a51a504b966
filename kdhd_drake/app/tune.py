"""``kdhd-drake tune SPEC.yaml --out DIR``: scenario parameters optimised with Optuna for an
objective under constraints, the trials spread over the sweep's backends (local pool or Ray).

The spec (YAML)::

    base: ../scenarios/case_a.yaml          # as for a sweep (file or inline), with optional changes
    changes: {controller.law: KDHD, controller.comparison: ""}
    parameters:                             # dotted paths with bounds (log: true for a log scale)
      - {path: controller.zeta, low: 0.2, high: 1.2}
      - {path: controller.psi, low: 0.2, high: 3.0}
    objective: {iae_total_mm_s: 1.0}        # a weighted sum of run metrics, minimised
    constraints:                            # each metric at most `max` (or at least `min`)
      - {metric: tau_max_overall_N, max: 33.7}
      - {metric: closed_loop_max_abs_z, max: 1.0}   # a stable loop, linearised at the start pose
    trials: 40
    seed: 0

A run that fails or stops unhealthy is an infeasible trial. Writes best.yaml (the best feasible
scenario: ``kdhd-drake run best.yaml`` runs it), trials.csv / trials.parquet and convergence.png.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..core.errors import ConfigError
from ..scenario.files import dump_scenario, with_changes
from ..scenario.schema import Scenario
from .backends import Progress, make_backend
from .outputs import atomic_write_text, ensure_writable_dir
from .sweep import read_spec_file, run_point, spec_from_dict, write_table


@dataclass(eq=False)
class Parameter:
    path: str
    low: float
    high: float
    log: bool = False


@dataclass(eq=False)
class TuneSpec:
    base: Scenario
    parameters: list
    objective: dict
    constraints: list = field(default_factory=list)
    trials: int = 40
    seed: int = 0


def load_tune_spec(path) -> TuneSpec:
    """A TuneSpec from a YAML file; every key checked (ConfigError naming it)."""
    return tune_spec_from_dict(read_spec_file(path), Path(path).parent)


def tune_spec_from_dict(data: dict, folder: Path = Path(".")) -> TuneSpec:
    known = {"base", "changes", "parameters", "objective", "constraints", "trials", "seed"}
    if not isinstance(data, dict) or set(data) - known:
        raise ConfigError("spec", sorted(set(data or {}) - known) if isinstance(data, dict) else data,
                          f"a mapping of {sorted(known)}")
    params = []
    for i, p in enumerate(data.get("parameters") or []):
        if not (isinstance(p, dict) and {"path", "low", "high"} <= set(p) and float(p["low"]) < float(p["high"])):
            raise ConfigError(f"parameters[{i}]", p, "{path, low < high, log}")
        params.append(Parameter(p["path"], float(p["low"]), float(p["high"]), bool(p.get("log", False))))
    if not params:
        raise ConfigError("parameters", data.get("parameters"), "at least one parameter with bounds")
    # The base and the paths are checked as a sweep's are (one axis per parameter, at its low bound).
    sweep = spec_from_dict({"base": data.get("base"), "changes": data.get("changes"),
                            "axes": [{"path": p.path, "values": [p.low]} for p in params]}, folder)
    objective = data.get("objective")
    if not (isinstance(objective, dict) and objective and all(isinstance(w, (int, float)) for w in objective.values())):
        raise ConfigError("objective", objective, "{metric: weight, ...}, a weighted sum to minimise")
    constraints = data.get("constraints") or []
    for i, c in enumerate(constraints):
        if not (isinstance(c, dict) and "metric" in c and ({"max", "min"} & set(c))):
            raise ConfigError(f"constraints[{i}]", c, "{metric, max} or {metric, min}")
    trials = data.get("trials", 40)
    if not (isinstance(trials, int) and trials >= 1):
        raise ConfigError("trials", trials, "a number of trials >= 1")
    return TuneSpec(sweep.base, params, dict(objective), list(constraints), trials, int(data.get("seed", 0)))


def constraint_values(row: dict, constraints) -> list[float]:
    """Optuna's convention: each value <= 0 when satisfied."""
    out = []
    for c in constraints:
        v = row.get(c["metric"], float("nan"))
        if "max" in c:
            out.append(v - float(c["max"]))
        if "min" in c:
            out.append(float(c["min"]) - v)
    return [float("inf") if not np.isfinite(v) else v for v in out]


def run_tuning(spec: TuneSpec, out, jobs=None, ray=None, progress=True) -> dict:
    """Run the study; return the best feasible parameters ({path: value}) and write the outputs."""
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    out = ensure_writable_dir(out)
    sampler = optuna.samplers.TPESampler(seed=spec.seed)
    study = optuna.create_study(direction="minimize", sampler=sampler)
    metrics = sorted(set(spec.objective) | {c["metric"] for c in spec.constraints})
    backend = make_backend(jobs, ray)
    bar = Progress(spec.trials, count_failures=True) if progress else None
    rows = []
    try:
        while len(rows) < spec.trials:
            batch = [study.ask() for _ in range(min(backend.jobs, spec.trials - len(rows)))]
            chosen = [{p.path: t.suggest_float(p.path, p.low, p.high, log=p.log) for p in spec.parameters} for t in batch]
            tasks = [(dump_scenario(with_changes(spec.base, c)), metrics, False) for c in chosen]
            for j, row in backend.imap_unordered(run_point, tasks):
                trial, ok = batch[j], row["status"] == "ok"
                value = sum(w * row.get(m, float("nan")) for m, w in spec.objective.items()) if ok else float("nan")
                cons = constraint_values(row, spec.constraints) if ok else [float("inf")] * max(1, len(spec.constraints))
                for k, c in enumerate(cons):  # Optuna's TPE models feasibility from these
                    trial.set_constraint(f"c{k}", c)
                feasible = ok and all(c <= 0 for c in cons) and np.isfinite(value)
                if ok and np.isfinite(value):
                    study.tell(trial, value)
                else:
                    study.tell(trial, state=optuna.trial.TrialState.FAIL)
                rows.append({"trial": trial.number, **chosen[j], "objective": value, "feasible": feasible, **row})
                if bar:
                    bar.tick(f"trial {trial.number}: objective {value:.4g}{'' if feasible else ' (infeasible)'}", ok)
    finally:
        backend.close()
    rows.sort(key=lambda r: r["trial"])
    write_table(out, rows, ["trial", *[p.path for p in spec.parameters], "objective", "feasible", "status", "error"])
    for name in ("results.parquet", "results.csv"):
        if (out / name).exists():
            (out / name).replace(out / name.replace("results", "trials"))
    feasible = [r for r in rows if r["feasible"]]
    _convergence(out / "convergence.png", rows)
    if not feasible:
        raise ConfigError("constraints", spec.constraints, f"constraints some trial meets (none of {len(rows)} did)")
    best = min(feasible, key=lambda r: r["objective"])
    params = {p.path: best[p.path] for p in spec.parameters}
    best_scenario = with_changes(spec.base, params)
    best_scenario.name = spec.base.name + "_tuned"
    atomic_write_text(out / "best.yaml", f"# kdhd-drake tune: trial {best['trial']}, objective {best['objective']:.6g}\n"
                      + dump_scenario(best_scenario))
    return params


def _convergence(path, rows):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .outputs import save_figure

    fig, ax = plt.subplots(figsize=(6.5, 4))
    n = np.array([r["trial"] for r in rows])
    v = np.array([r["objective"] for r in rows], dtype=float)
    f = np.array([r["feasible"] for r in rows])
    ax.plot(n[f], v[f], "o", ms=4, color="tab:blue", label="feasible trial")
    ax.plot(n[~f], v[~f], "x", ms=5, color="tab:red", label="infeasible trial")
    best = np.minimum.accumulate(np.where(f, v, np.inf))
    ax.step(n, np.where(np.isfinite(best), best, np.nan), where="post", color="k", label="best feasible so far")
    ax.set_xlabel("trial")
    ax.set_ylabel("objective")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    plt.close(fig)
