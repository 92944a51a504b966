"""The main job: ``kdhd-drake reproduce`` end to end, against the paper's Table 3."""

import csv
import shutil
import subprocess

import numpy as np
import pytest
from helpers import CASE_GAINS, chromium, meshcat_commands, static_displacement_by_hand

from kdhd_drake.app.reproduce import reproduce
from kdhd_drake.core.metrics import TABLE3_COLUMNS
from kdhd_drake.core.paper import METRIC_GROUPS, TABLE3

pytestmark = pytest.mark.slow  # the whole reproduce: about 30 s

HEADER = ["comparison", "law", "t_ramp_s", *TABLE3_COLUMNS]


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    return reproduce(tmp_path_factory.mktemp("repro") / "results", progress=False)


def _table(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    return rows


def _diffs(rows):
    out = []
    for r in rows:
        paper = TABLE3[(r["comparison"], r["law"], float(r["t_ramp_s"]))]
        out.append([(float(r[c]) - p) / p * 100 for c, p in zip(TABLE3_COLUMNS, paper)])
    return np.array(out)


def _group_means(d):
    return {g: np.mean(np.abs(d[:, [TABLE3_COLUMNS.index(c) for c in cols]])) for g, cols in METRIC_GROUPS.items()}


def test_every_output_is_written(results):
    for name in ["table3.csv", "table3_best.csv", "table3.md", "steady_state.csv", "report.md", "case_a.html",
                 "fig01_weight_sum.png", "fig04_case_a_k1e3_coordinates.png", "fig05_case_a_k1e3_forces.png",
                 "fig06_case_a_k1e4_coordinates.png", "fig07_case_a_k1e4_forces.png", "fig08_case_b_coordinates.png",
                 "fig09_case_b_forces.png", "fig10_case_c_coordinates.png", "fig11_case_c_xy_plane.png"]:
        assert (results / name).stat().st_size > 0, name
    with open(results / "table3.csv") as f:
        assert next(csv.reader(f)) == HEADER
    with open(results / "steady_state.csv") as f:
        assert next(csv.reader(f)) == ["case", "law", "force_x_N", "force_y_N", "force_z_N", "axis",
                                       "displacement_mm", "expected_mm"]
    report = (results / "report.md").read_text()
    for png in results.glob("*.png"):
        assert f"]({png.name})" in report, f"{png.name} not embedded in report.md"
    assert not list(results.parent.glob(".results.partial-*"))
    # Every run's scenario, as it ran: 62 unique runs, and Table 3 again at half the plant step.
    assert len(list((results / "scenarios").glob("*.yaml"))) == 62 + 12


def test_extrapolated_table3_is_closer_to_a_finer_plant_than_todays(results):
    # Independent of the extrapolation's algebra: one row run again at h/4 = 0.25 ms. The plant's
    # error is first order, so m(h/4) lies a quarter of m(h)'s distance from the limit: the
    # extrapolated value must be nearer m(h/4) than today's m(h) is, by about four times, and
    # within its own error estimate |m(h/2) - m(h)| of it.
    from kdhd_drake.app.readings import AS_WRITTEN
    from kdhd_drake.core.metrics import table3_metrics
    from kdhd_drake.scenario.files import with_changes
    from kdhd_drake.scenario.run import simulate

    today = {(r["comparison"], r["law"], r["t_ramp_s"]): r for r in _table(results / "table3.csv")}
    limit = {(r["comparison"], r["law"], r["t_ramp_s"]): r for r in _table(results / "table3_extrapolated.csv")}
    assert len(limit) == 12 and set(limit) == set(today)
    key = ("I", "KDHD", "0.5")
    s = with_changes(AS_WRITTEN.scenario("I", "KDHD", 0.5), {"plant_config.time_step": 0.00025})
    sig = simulate(s)
    fine = table3_metrics(sig.t, sig["xd"], sig["x"], sig["tau"], 0.5, 3.0, 0.1)
    for c in ("E_tot_N2s", "iae_x_mm_s", "iae_z_mm_s", "emax_x_mm", "tau3_max_N"):
        a, m, err, f = float(today[key][c]), float(limit[key][c]), float(limit[key][c + "_error"]), fine[c]
        assert abs(m - f) < 0.5 * abs(a - f), c
        assert abs(m - f) <= err, c
    for r in limit.values():  # the plant's error is of one sign: SAP loses energy, the limit is above
        assert float(r["E_tot_N2s"]) > float(today[(r["comparison"], r["law"], r["t_ramp_s"])]["E_tot_N2s"])
    assert "## Discretisation error of the plant" in (results / "report.md").read_text()


def test_paper_as_written_is_within_the_targets(results):
    d = _diffs(_table(results / "table3.csv"))
    assert d.shape == (12, 13)
    assert np.max(np.abs(d)) <= 12.0
    for group, mean in _group_means(d).items():
        assert mean <= 5.0, (group, mean)


def test_fit_of_the_best_supported_reading_to_table3_is_within_two_percent(results):
    """A fit, not a test of correctness: the best-supported reading (readings.BEST) was chosen
    because it matches the paper's Table 3; this keeps it matching (see report.md's sensitivity)."""
    d = _diffs(_table(results / "table3_best.csv"))
    for group, mean in _group_means(d).items():
        assert mean <= 2.0, (group, mean)


def test_steady_state_matches_the_gains_by_hand(results):
    rows = _table(results / "steady_state.csv")
    assert len(rows) == 3 * 3 + 2 * 3 * 3
    for r in rows:
        k_P, R_WP = CASE_GAINS[r["case"]]
        F = [float(r[f"force_{a}_N"]) for a in "xyz"]
        expected = static_displacement_by_hand(r["law"], k_P, R_WP, F)["xyz".index(r["axis"])] * 1e3
        assert float(r["displacement_mm"]) == pytest.approx(expected, rel=1e-3, abs=1e-6)
        assert float(r["expected_mm"]) == pytest.approx(expected, rel=1e-9, abs=1e-9)


def test_a_second_run_replaces_the_first_and_a_foreign_folder_is_refused(results, tmp_path):
    foreign = tmp_path / "mine"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("keep me")
    from kdhd_drake.core.errors import ConfigError

    with pytest.raises(ConfigError, match="--out"):
        reproduce(foreign, progress=False)
    assert (foreign / "notes.txt").read_text() == "keep me"
    # A second reproduce into the first one's folder (a copy) replaces it whole: what only the first
    # wrote (the extrapolation, the recording) is gone, what both write is the same to the byte.
    again = tmp_path / "again"
    shutil.copytree(results, again)
    reproduce(again, progress=False, animation=False, extrapolate=False)
    assert not (again / "table3_extrapolated.csv").exists() and not (again / "case_a.html").exists()
    for name in ("table3.csv", "table3_best.csv", "steady_state.csv"):
        assert (again / name).read_bytes() == (results / name).read_bytes(), name
    assert not list(tmp_path.glob(".again.*"))


def test_animation_is_a_self_contained_page_of_both_robots(results):
    # No browser needed: the page carries the scene and its animation, and opens no connection.
    html = (results / "case_a.html").read_text()
    assert "<script" in html and "ws://" not in html.split("</head>")[0]
    commands = meshcat_commands(html)
    paths = {c.get("path", "") for c in commands}
    assert any(p.startswith("/drake/KD/") for p in paths) and any(p.startswith("/drake/KDHD/") for p in paths)
    (animation,) = [c for c in commands if c["type"] == "set_animation"]
    assert len(animation["animations"]) > 10


def test_animation_renders_the_robot_offline(results, tmp_path):
    exe = chromium()
    shot = tmp_path / "shot.png"
    for attempt in range(2):  # headless Chromium very rarely hangs on a loaded machine: one retry
        try:
            subprocess.run([exe, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                            "--disable-background-networking", "--disable-component-update", "--disable-sync",
                            f"--user-data-dir={tmp_path / f'profile{attempt}'}", "--window-size=1000,700",
                            "--virtual-time-budget=8000", f"--screenshot={shot}", (results / "case_a.html").as_uri()],
                           check=True, capture_output=True, timeout=90)
            break
        except (subprocess.TimeoutExpired, subprocess.CalledProcessError):
            if attempt == 1:
                raise
    import matplotlib.image

    img = matplotlib.image.imread(shot)[..., :3]
    # Not blank: the page has structure, and the robot's red platforms are drawn.
    assert img.std() > 0.02
    red = (img[..., 0] > 0.6) & (img[..., 1] < 0.3) & (img[..., 2] < 0.3)
    assert red.sum() > 50


# The committed tables (tests/expected/, written by `kdhd-drake reproduce` with the tested set of
# constraints.txt): a regression pin of the published numbers, beside the tests of correctness
# above. The tolerances are the spread measured between OpenBLAS's kernels on one machine
# (OPENBLAS_CORETYPE Haswell against Sandybridge, the same versions): Table 3 moved by 1.4e-13
# relative, the extrapolated table by 1.8e-7, the steady states by 4.5e-6 (KDHDc's last digits
# are rounding, amplified by the loop over 20 s); table3.md, at its printed precision, not at all.
PINNED_TOLERANCE = {"table3.csv": 1e-9, "table3_best.csv": 1e-9, "table3_extrapolated.csv": 1e-5, "steady_state.csv": 1e-5}


@pytest.mark.parametrize("name", sorted(PINNED_TOLERANCE))
def test_reproduce_gives_the_committed_tables(results, name):
    from helpers import EXPECTED

    today, pinned = _table(results / name), _table(EXPECTED / name)
    assert len(today) == len(pinned) and list(today[0]) == list(pinned[0])
    for new, old in zip(today, pinned):
        for key, value in old.items():
            try:
                x = float(value)
            except ValueError:
                assert new[key] == value, (name, key)
                continue
            assert float(new[key]) == pytest.approx(x, rel=PINNED_TOLERANCE[name], abs=1e-12), (name, key, old)


def test_reproduce_gives_the_committed_table3_markdown_exactly(results):
    from helpers import EXPECTED

    assert (results / "table3.md").read_text() == (EXPECTED / "table3.md").read_text()
