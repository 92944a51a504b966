"""``kdhd-drake reproduce``: the paper's case studies A, B, C, its Table 3 and Figures 1, 4–11.

Everything is written to a staging folder next to ``out`` and swapped in only when complete, so
a failed or interrupted run leaves no half-written results and never mixes two runs in one folder.
"""

from __future__ import annotations

import os
import platform
import shutil
import sys
import time
from concurrent.futures import as_completed
from pathlib import Path

import numpy as np

from ..core.errors import ConfigError
from ..core.extrapolation import richardson_first_order
from ..core.metrics import TABLE3_COLUMNS, table3_metrics
from ..core.paper import TABLE3
from ..core.table3 import differences, group_summary
from ..scenario import cases
from ..scenario.resolve import refined
from .backends import Progress
from .outputs import atomic_write_text, ensure_writable_dir, write_csv, write_json
from .readings import AS_WRITTEN, SENSITIVITY

MARKER = ".kdhd-reproduce"
LAWS_A = ("KD", "KDHD")
LAWS_BC = ("KD", "KDHD", "KDHDc")


def _run_key(s):
    """Identical scenarios share one run: the key is the whole scenario, field by field."""
    return repr(s)


def _simulate(scenario):
    from ..scenario.run import simulate

    return simulate(scenario)


def _timed(fn, *args):
    """(fn(*args), its wall time [s]) where it ran (a worker): the pool's ledger of work."""
    t0 = time.perf_counter()
    out = fn(*args)
    return out, time.perf_counter() - t0


def worker_pool(jobs=None):
    """The package's worker pool (:func:`~kdhd_drake.app.backends.process_pool`) of ``jobs`` workers
    (default: all cores), or None for one job (run here)."""
    from .backends import process_pool

    jobs = jobs or os.cpu_count() or 1
    return process_pool(jobs) if jobs > 1 else None


def run_label(s) -> str:
    """A run's name in the progress lines, with its plant step (or CENIC accuracy): the
    extrapolation's runs at h/2 read apart from those at h."""
    h = s.plant_config.time_step
    return f"{s.name} (h = {h * 1e3:g} ms)" if h > 0 else f"{s.name} (cenic, accuracy {s.simulator_config.accuracy:g})"


def run_all(scenarios, jobs=None, progress=True, pool=None, work_s=None):
    """Simulate the unique scenarios in parallel (in ``pool``, or a pool of ``jobs`` made here);
    return {run key: Signals}. ``work_s``: a list that gets each run's wall time [s]."""
    work_s = [] if work_s is None else work_s
    unique = {}
    for s in scenarios:
        unique.setdefault(_run_key(s), s)
    bar = Progress(len(unique)) if progress else None
    results = {}
    # Longest runs first keeps both cores busy to the end.
    order = sorted(unique.items(), key=lambda kv: -kv[1].end_time)
    own = pool is None and (jobs or os.cpu_count() or 1) > 1
    pool = worker_pool(jobs) if own else pool
    if pool is None:
        for key, s in order:
            results[key], dt = _timed(_simulate, s)
            work_s.append(dt)
            bar and bar.tick(run_label(s))
        return results
    try:
        futures = {pool.submit(_timed, _simulate, s): (key, s) for key, s in order}
        for fut in as_completed(futures):
            key, s = futures[fut]
            results[key], dt = fut.result()
            work_s.append(dt)
            bar and bar.tick(run_label(s))
    finally:
        if own:
            pool.shutdown(cancel_futures=True)
    return results


def write_run_scenarios(folder: Path, results) -> None:
    """Every run's scenario as it ran (``kdhd-drake run`` runs it again), one YAML file per run,
    named after the scenario and a hash of the whole of it."""
    from ..scenario.files import dump_scenario, scenario_hash

    folder.mkdir()
    for key, sig in sorted(results.items()):
        atomic_write_text(folder / f"{sig.scenario.name}-{scenario_hash(sig.scenario)}.yaml", dump_scenario(sig.scenario))


def table3_rows(reading, results, transform=None):
    """The 12 rows of Table 3 under ``reading`` (its scenarios changed by ``transform``, if given)."""
    rows = []
    for (comp, law, t_ramp) in TABLE3:
        s = reading.scenario(comp, law, t_ramp)
        s = transform(s) if transform else s
        sig = results[_run_key(s)]
        m = table3_metrics(sig.t, sig["xd"], sig["x"], sig["tau"], t_ramp, s.trajectory.t_stop,
                           tau1_reading=reading.tau1_kdhd if law == "KDHD" else "max_abs")
        rows.append({"comparison": comp, "law": law, "t_ramp_s": t_ramp, **m})
    return rows


def _steady_rows(results, steady_specs):
    from .runner import steady_state_displacement

    rows = []
    for case, label, s in steady_specs:
        disp, expected = steady_state_displacement(results[_run_key(s)])
        for j, axis in enumerate("xyz"):
            rows.append([case, s.controller.law, *s.wrench.force_W, axis, disp[j] * 1e3, expected[j] * 1e3])
    return rows


def reproduce(out="results", jobs=None, animation=True, progress=True, extrapolate=True) -> Path:
    """Run everything and write it to ``out``; return the folder."""
    out = Path(out)
    if out.exists() and any(out.iterdir()) and not (out / MARKER).exists():
        raise ConfigError("--out", str(out), "a new or empty folder, or one written by an earlier reproduce")
    parent = ensure_writable_dir(out.parent if str(out.parent) else Path("."))
    stage = Path(parent) / f".{out.name}.partial-{os.getpid()}"
    if stage.exists():
        shutil.rmtree(stage)
    stage.mkdir()
    t0 = time.perf_counter()
    work_s = []  # the wall time of every piece of the work, wherever it ran
    try:
        summary = _reproduce_into(stage, jobs, animation, progress, extrapolate, work_s)
        summary["wall_time_s"] = wall = time.perf_counter() - t0
        n_jobs = jobs or os.cpu_count() or 1
        # What the pool costs: the wall time against the work spread evenly on the jobs (1 = no cost).
        summary["pool"] = {"jobs": n_jobs, "work_s": float(sum(work_s)), "pieces": len(work_s),
                           "wall_over_work_per_job": wall / (sum(work_s) / n_jobs) if work_s else None}
        write_json(stage / "run.json", summary)
        atomic_write_text(stage / MARKER, "written by kdhd-drake reproduce\n")
        if out.exists():
            old = Path(parent) / f".{out.name}.old-{os.getpid()}"
            out.rename(old)
            stage.rename(out)
            shutil.rmtree(old)
        else:
            stage.rename(out)
    except BaseException:
        shutil.rmtree(stage, ignore_errors=True)
        raise
    if progress:
        print(f"kdhd-drake reproduce: wrote {out}/ in {time.perf_counter() - t0:.1f} s "
              f"(report: {out / 'report.md'})", file=sys.stderr)
    return out


def extrapolated_table3(coarse_rows, fine_rows):
    """Rows of Table 3 at the plant-step limit: each metric 2 m(h/2) - m(h) with the error
    |m(h/2) - m(h)| (``<metric>_error``); settling times keep m(h/2) and report their spread."""
    out = []
    for a, b in zip(coarse_rows, fine_rows):
        row = {k: a[k] for k in ("comparison", "law", "t_ramp_s")}
        for c in TABLE3_COLUMNS:
            if c.startswith("ts_"):
                row[c], row[c + "_error"] = b[c], abs(b[c] - a[c])
            else:
                limit, err = richardson_first_order(a[c], b[c])
                row[c], row[c + "_error"] = float(limit), float(err)
        out.append(row)
    return out


def _reproduce_into(stage: Path, jobs, animation, progress, extrapolate, work_s) -> dict:
    from . import figures  # noqa: F401  (Matplotlib is loaded before the workers fork)

    case_a_runs = [r.scenario(c, law, tr) for r in SENSITIVITY for (c, law, tr) in TABLE3]
    if extrapolate:  # Table 3 as written, again at half the plant step
        case_a_runs += [refined(AS_WRITTEN.scenario(c, law, tr)) for (c, law, tr) in TABLE3]
    k1e4 = [cases.case_a("I", law, 0.5, 1e4) for law in LAWS_A]
    steady = [("B", "B", cases.case_b(law)) for law in LAWS_BC]
    steady += [("C", f, cases.case_c(law, f)) for f in cases.CASE_C_FORCES for law in LAWS_BC]
    pool = worker_pool(jobs)
    try:
        results = run_all(case_a_runs + k1e4 + [s for _, _, s in steady], jobs, progress, pool, work_s)
        return _analyse(stage, pool, results, k1e4, steady, animation, extrapolate, work_s)
    finally:
        if pool is not None:
            pool.shutdown(cancel_futures=True)


def _analyse(stage: Path, pool, results, k1e4, steady, animation, extrapolate, work_s) -> dict:
    """Tables, figures (in the pool's workers, while the tables are written here), report."""
    from . import figures

    t_here = time.perf_counter()  # (the work done in this process, between the pool's)
    write_run_scenarios(stage / "scenarios", results)

    tables = {r.key: table3_rows(r, results) for r in SENSITIVITY}
    header = ["comparison", "law", "t_ramp_s", *TABLE3_COLUMNS]
    for name, key in (("table3.csv", "as_written"), ("table3_best.csv", "best")):
        write_csv(stage / name, header, [[r[c] for c in header] for r in tables[key]])
    extrapolated = None
    if extrapolate:
        fine = table3_rows(AS_WRITTEN, results, refined)
        extrapolated = extrapolated_table3(tables["as_written"], fine)
        ex_header = header + [c + "_error" for c in TABLE3_COLUMNS]
        write_csv(stage / "table3_extrapolated.csv", ex_header, [[r[c] for c in ex_header] for r in extrapolated])
    steady_rows = _steady_rows(results, steady)
    write_csv(stage / "steady_state.csv",
              ["case", "law", "force_x_N", "force_y_N", "force_z_N", "axis", "displacement_mm", "expected_mm"],
              steady_rows)

    # Figures: the per-case ones in the workers, the others here meanwhile.
    get = lambda s: results[_run_key(s)]
    a_kd, a_hd = (get(AS_WRITTEN.scenario("I", law, 0.5)) for law in LAWS_A)
    jobs = [(figures.case_a_figures, (stage, [a_kd, a_hd], [get(s) for s in k1e4])),
            (figures.case_c_figures, (stage, {f: [get(s) for c, ff, s in steady if ff == f] for f in cases.CASE_C_FORCES})),
            (figures.case_b_figures, (stage, [get(s) for _, _, s in steady[:3]]))]
    pending = [pool.submit(_timed, f, *args) for f, args in jobs] if pool is not None else []
    figs = {} if pool is not None else {k: v for f, args in jobs for k, v in f(*args).items()}
    figs["fig01"] = figures.figure1(stage)
    figs["table3_diff"] = figures.table3_difference_map(
        stage, {"paper as written": differences(tables["as_written"]),
                "best-supported reading": differences(tables["best"])})
    work_s.append(time.perf_counter() - t_here)
    for fut in pending:
        done, dt = fut.result()
        figs.update(done)
        work_s.append(dt)
    t_here = time.perf_counter()
    if animation:
        from .animation import record_runs

        figs["animation"] = record_runs(stage / "case_a.html", {"KD": a_kd, "KDHD": a_hd})

    from .report import write_report

    write_report(stage, tables, steady_rows, figs, SENSITIVITY, extrapolated)
    work_s.append(time.perf_counter() - t_here)
    diff_w, diff_b = differences(tables["as_written"]), differences(tables["best"])
    return {
        "runs": len(results),
        "as_written_mean_abs_diff_pct": group_summary(diff_w),
        "as_written_worst_cell_pct": float(np.max(np.abs(diff_w))),
        "best_mean_abs_diff_pct": group_summary(diff_b),
        "best_worst_cell_pct": float(np.max(np.abs(diff_b))),
        "python": platform.python_version(),
        "machine": platform.machine(),
        "cpus": os.cpu_count(),
    }
