"""Sweeps and tuning: axes, resuming, failures as rows, interruption, Ray, Optuna."""

import numpy as np
import pytest
from conftest import SCENARIOS
from helpers import require_module

from kdhd_drake.app.sweep import axis_values, pareto_front, points, read_table, run_sweep, spec_from_dict
from kdhd_drake.app.tune import run_tuning, tune_spec_from_dict
from kdhd_drake.core.errors import ConfigError
from kdhd_drake.core.metrics import total_effort
from kdhd_drake.scenario.files import load_scenario, with_changes
from kdhd_drake.scenario.run import simulate

BASE = str(SCENARIOS / "case_b.yaml")


def _spec(**extra):
    return spec_from_dict({"base": BASE, "changes": {"duration": 0.3},
                           "axes": [{"path": "controller.law", "values": ["KD", "KDHDc"]},
                                    {"path": "controller.k_P[2]", "values": [1e3, 2e3]}],
                           "metrics": ["E_tot_N2s", "iae_total_mm_s"], **extra})


def test_axis_values_by_hand():
    assert axis_values({"linspace": [0.0, 1.0, 5]}, "a") == [0.0, 0.25, 0.5, 0.75, 1.0]
    assert axis_values({"logspace": [3, 5, 3]}, "a") == pytest.approx([1e3, 1e4, 1e5])
    r1 = axis_values({"random": {"low": 1.0, "high": 10.0, "n": 4, "seed": 3, "log": True}}, "a")
    r2 = axis_values({"random": {"low": 1.0, "high": 10.0, "n": 4, "seed": 3, "log": True}}, "a")
    assert r1 == r2 and all(1.0 <= v <= 10.0 for v in r1)
    assert r1 != axis_values({"random": {"low": 1.0, "high": 10.0, "n": 4, "seed": 4, "log": True}}, "a")
    with pytest.raises(ConfigError, match="axes"):
        axis_values({"linspace": [0, 1]}, "axes[0]")


def test_grid_and_zip():
    grid = points(_spec())
    assert grid == [{"controller.law": a, "controller.k_P[2]": b} for a in ("KD", "KDHDc") for b in (1e3, 2e3)]
    assert points(_spec(combine="zip")) == [{"controller.law": "KD", "controller.k_P[2]": 1e3},
                                            {"controller.law": "KDHDc", "controller.k_P[2]": 2e3}]
    with pytest.raises(ConfigError, match="controller.kp"):
        spec_from_dict({"base": BASE, "axes": [{"path": "controller.kp", "values": [1.0]}]})
    with pytest.raises(ConfigError, match="zip"):
        points(spec_from_dict({"base": BASE, "combine": "zip", "axes": [{"path": "duration", "values": [1.0, 2.0]},
                                                                     {"path": "controller.n", "values": [3]}]}))


def test_pareto_front_by_hand():
    v = np.array([[1.0, 5.0], [2.0, 2.0], [3.0, 3.0], [5.0, 1.0], [2.0, 6.0]])
    assert sorted(pareto_front(v).tolist()) == [0, 1, 3]


def test_sweep_rows_resume_failures_and_interruption(tmp_path):
    spec = _spec()
    spec.axes[1].values.append(-1.0)  # a bad stiffness: an error row, the sweep goes on
    seen = []

    def interrupt_after_two(row):
        seen.append(row)
        if len(seen) == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_sweep(spec, tmp_path, jobs=1, progress=False, on_row=interrupt_after_two)
    assert len(read_table(tmp_path / "results.parquet")) == 2  # whole, with what finished
    done = []
    rows = run_sweep(spec, tmp_path, jobs=2, progress=False, on_row=done.append)
    assert len(done) == 4 and len(rows) == 6  # only the missing runs ran
    bad = [r for r in rows if r["controller.k_P[2]"] == -1.0]
    assert len(bad) == 2 and all(r["status"] == "error" and "controller.k_P[2]" in r["error"] for r in bad)
    # A row's metric against the same run made directly.
    row = next(r for r in rows if r["controller.law"] == "KD" and r["controller.k_P[2]"] == 2e3)
    s = with_changes(load_scenario(BASE), {"duration": 0.3, "controller.law": "KD", "controller.k_P[2]": 2e3})
    sig = simulate(s)
    assert row["E_tot_N2s"] == pytest.approx(total_effort(sig.t, sig["tau"]), rel=1e-12)
    assert (tmp_path / "heatmap.png").stat().st_size > 0 and (tmp_path / "results.csv").exists()


@pytest.mark.slow
def test_ray_gives_the_local_table(tmp_path):
    require_module("ray")
    import ray

    local = run_sweep(_spec(), tmp_path / "local", jobs=2, progress=False)
    try:
        on_ray = run_sweep(_spec(), tmp_path / "ray", ray="local", jobs=2, progress=False)
    finally:
        if ray.is_initialized():
            ray.shutdown()
    strip = lambda rows: sorted(({k: v for k, v in r.items() if k != "wall_s"} for r in rows), key=lambda r: r["hash"])  # noqa: E731
    assert strip(local) == strip(on_ray)
    assert not ray.is_initialized()  # the instance the sweep started is stopped


def test_tuning_respects_its_constraint_and_writes_a_runnable_best(tmp_path):
    spec = tune_spec_from_dict({"base": BASE, "changes": {"duration": 0.3, "controller.comparison": "",
                                                          "controller.law": "KD"},
                                "parameters": [{"path": "controller.zeta", "low": 0.2, "high": 2.0}],
                                "objective": {"iae_total_mm_s": 1.0},
                                # IAE falls with zeta over the range, the peak force has a minimum near zeta = 1:
                                # the best feasible zeta is where the force limit binds, not the top bound.
                                "constraints": [{"metric": "tau_max_overall_N", "max": 170.0}], "trials": 8, "seed": 1})
    best = run_tuning(spec, tmp_path, jobs=2, progress=False)
    trials = read_table(tmp_path / "trials.parquet")
    assert len(trials) == 8 and (tmp_path / "convergence.png").exists()
    feasible = [t for t in trials if t["feasible"]]
    assert feasible and all(t["tau_max_overall_N"] <= 170.0 for t in feasible)
    assert any(not t["feasible"] for t in trials)  # the constraint really cut
    assert best["controller.zeta"] == min(feasible, key=lambda t: t["objective"])["controller.zeta"]
    again = simulate(load_scenario(tmp_path / "best.yaml"))  # best.yaml runs as it was tuned
    assert np.max(np.abs(again["tau"])) <= 170.0


def test_a_point_is_named_after_what_the_sweep_set_only():
    from kdhd_drake.app.sweep import point_name

    # The base (case_b, KDHDc) does not lend its law to a KD point's name.
    assert point_name({"controller.law": "KD", "controller.zeta": 0.3, "controller.k_P[2]": 2000.0}) == \
        "sweep_law=KD_zeta=0.3_k_P[2]=2000"


def test_an_interrupted_sweep_says_its_finished_rows_are_kept(tmp_path, monkeypatch, capsys):
    import kdhd_drake.app.sweep as sweep
    from kdhd_drake.app.cli import main

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(sweep, "run_sweep", interrupted)
    spec = tmp_path / "spec.yaml"
    spec.write_text(f"base: {BASE}\naxes: [{{path: controller.law, values: [KD]}}]\n")
    assert main(["sweep", str(spec), "--out", str(tmp_path / "out")]) == 130
    err = capsys.readouterr().err
    assert "runs that finished are kept" in err and "no partial results" not in err
