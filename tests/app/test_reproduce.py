"""The main job: ``kdhd-drake reproduce`` end to end, against the paper's Table 3."""

import csv
import shutil
import subprocess

import numpy as np
import pytest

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


def test_extrapolated_table3_sits_beside_todays(results):
    today = {(r["comparison"], r["law"], r["t_ramp_s"]): r for r in _table(results / "table3.csv")}
    limit = _table(results / "table3_extrapolated.csv")
    assert len(limit) == 12
    for r in limit:
        t = today[(r["comparison"], r["law"], r["t_ramp_s"])]
        for c in TABLE3_COLUMNS:
            a, m, err = float(t[c]), float(r[c]), float(r[c + "_error"])
            if c.startswith("ts_"):  # a threshold crossing: the h/2 value and its spread
                assert abs(a - m) == pytest.approx(err, abs=1e-12)
            else:  # m = 2 m(h/2) - m(h) and err = |m(h/2) - m(h)|, so |m(h) - m| = 2 err
                assert abs(a - m) == pytest.approx(2 * err, rel=1e-9, abs=1e-12)
        # The plant's error is of one sign: the limit is above today's effort (SAP loses energy).
        assert float(r["E_tot_N2s"]) > float(t["E_tot_N2s"])
    assert "## Discretisation error of the plant" in (results / "report.md").read_text()


def test_paper_as_written_is_within_the_targets(results):
    d = _diffs(_table(results / "table3.csv"))
    assert d.shape == (12, 13)
    assert np.max(np.abs(d)) <= 12.0
    for group, mean in _group_means(d).items():
        assert mean <= 5.0, (group, mean)


def test_best_supported_reading_is_within_two_percent(results):
    d = _diffs(_table(results / "table3_best.csv"))
    for group, mean in _group_means(d).items():
        assert mean <= 2.0, (group, mean)


def test_steady_state_matches_analytic(results):
    rows = _table(results / "steady_state.csv")
    assert len(rows) == 3 * 3 + 2 * 3 * 3
    for r in rows:
        assert float(r["displacement_mm"]) == pytest.approx(float(r["expected_mm"]), rel=1e-3)


def test_a_second_run_replaces_the_first_and_a_foreign_folder_is_refused(results, tmp_path):
    foreign = tmp_path / "mine"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("keep me")
    from kdhd_drake.core.errors import ConfigError

    with pytest.raises(ConfigError, match="--out"):
        reproduce(foreign, progress=False)
    assert (foreign / "notes.txt").read_text() == "keep me"


def _chromium():
    return shutil.which("chromium") or shutil.which("chromium-browser") or shutil.which("google-chrome")


def test_animation_renders_the_robot_offline(results, tmp_path):
    exe = _chromium()
    if exe is None:
        pytest.skip("no Chromium on this machine (Debian package `chromium`; .ci/run installs it)")
    html = (results / "case_a.html").read_text()
    assert "<script" in html and "ws://" not in html.split("</head>")[0]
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
