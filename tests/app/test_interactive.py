"""The interactive mode: gains changed live through the controller's gains port, a push, the
replay of a session; through Meshcat's Python API and through a real browser (Chromium)."""

import threading
import time

import numpy as np
import pytest
from conftest import SCENARIOS
from helpers import chromium, skip_or_fail

from kdhd_drake.app.interactive import MeshcatControls, Session, replay
from kdhd_drake.scenario.schema import load_scenario

# Case B (KDHDc: the static stiffness is K) at rest under its 100 N; the x stiffness is set to
# 5000 N/m and a 10 N push along x_W displaces the platform by F / k = 2 mm (within 5%).
K_NEW, PUSH_N = 5000.0, 10.0


def _session(name, tmp_path, **kw):
    from pydrake.geometry import Meshcat, MeshcatParams

    meshcat = Meshcat(MeshcatParams(host="localhost"))
    s = Session(load_scenario(SCENARIOS / name), meshcat=meshcat, **kw)
    return s, MeshcatControls(s, meshcat, tmp_path), meshcat


def _displacement_during_push(session, x_before):
    return session.signals()["x"][-1, 0] - x_before


def test_a_slider_changes_the_gain_at_the_next_sample_and_the_push_yields_f_over_k(tmp_path):
    s, controls, meshcat = _session("case_b.yaml", tmp_path, push_N=PUSH_N)
    s.advance(0.5, poll=controls.poll)
    meshcat.SetSliderValue("controller.k_P[0]", K_NEW)  # as the page would
    t_moved = s.t
    s.advance(1.5, poll=controls.poll)
    (t_taken, old, new), = s.handles.controller.gain_changes
    assert t_taken == pytest.approx(t_moved) and new[0] == K_NEW and old[0] == 2e4  # at the next sample
    assert any(c.key == "controller.k_P[0]" and c.value == K_NEW for c in s.changes)
    x_before = s.signals()["x"][-1, 0]
    controls.on_push()  # what the push button does
    s.advance(0.2, poll=controls.poll)
    assert _displacement_during_push(s, x_before) == pytest.approx(PUSH_N / K_NEW, rel=0.05)
    s.advance(0.5, poll=controls.poll)
    # The session's log replays as the same run.
    again = replay(s.log())
    for k in ("q", "tau", "e"):
        np.testing.assert_array_equal(again.signals()[k], s.signals()[k])


@pytest.mark.slow
def test_in_a_real_browser_the_stiffness_slider_and_push_button_act(tmp_path):
    exe = chromium()
    try:
        from selenium import webdriver
        from selenium.webdriver.chrome.options import Options
        from selenium.webdriver.chrome.service import Service
        from selenium.webdriver.common.by import By
    except ImportError as err:
        skip_or_fail(f"selenium is not installed ({err})")
    import shutil

    driver_exe = shutil.which("chromedriver")
    if driver_exe is None:
        skip_or_fail("no chromedriver (Debian package chromium-driver)")
    s, controls, meshcat = _session("case_b.yaml", tmp_path, push_N=PUSH_N)
    url = meshcat.web_url()  # Meshcat is used from this thread only; the browser runs in another
    result, done = {}, threading.Event()
    find_row = """const rows = [...document.querySelectorAll('li.cr')];
                  return rows.find(r => (r.querySelector('.property-name') || {}).textContent === arguments[0]) || null;"""

    def browse():
        options = Options()
        options.binary_location = exe
        for a in ("--headless=new", "--no-sandbox", "--disable-gpu", "--no-first-run", "--disable-dev-shm-usage"):
            options.add_argument(a)
        browser = webdriver.Chrome(service=Service(driver_exe), options=options)
        try:
            browser.get(url)
            deadline = time.time() + 30
            row = None
            while row is None and time.time() < deadline:
                time.sleep(0.2)
                row = browser.execute_script(find_row, "controller.k_P[0]")
            assert row is not None, "no slider for controller.k_P[0] on the page"
            box = row.find_element(By.TAG_NAME, "input")  # the slider's number box: typed in, as a user would
            browser.execute_script("arguments[0].value = arguments[1];"
                                   "arguments[0].dispatchEvent(new Event('change', {bubbles: true}));", box, str(K_NEW))
            deadline = time.time() + 20
            while not s.handles.controller.gain_changes and time.time() < deadline:
                time.sleep(0.05)
            assert s.handles.controller.gain_changes, "the slider did not reach the controller"
            time.sleep(2.5)  # settle at the new stiffness (real time)
            result["x_before"], result["t_push"] = s.signals()["x"][-1, 0], s.t
            browser.execute_script("arguments[0].click();", browser.execute_script(find_row, "push"))
            deadline = time.time() + 10
            while not any(c.key == "wrench_W" and c.t >= result["t_push"] for c in s.changes) and time.time() < deadline:
                time.sleep(0.02)
            result["pushed"] = next(c for c in s.changes if c.key == "wrench_W" and c.t >= result["t_push"])
            while s.t < result["pushed"].t + 0.25 and time.time() < deadline + 10:
                time.sleep(0.02)
        except BaseException as err:  # noqa: BLE001 - reported by the main thread
            result["error"] = err
        finally:
            browser.quit()
            done.set()

    worker = threading.Thread(target=browse, daemon=True)
    worker.start()
    while not done.is_set() and s.t < 60.0:
        s.advance(0.05, realtime=True, poll=controls.poll)
    worker.join(timeout=10)
    if "error" in result:
        raise result["error"]
    t_taken, old, new = s.handles.controller.gain_changes[0]
    assert new[0] == pytest.approx(K_NEW, rel=1e-3) and old[0] == 2e4
    k = int(round((result["pushed"].t + 0.19) / s.r.Ts))
    assert s.signals()["x"][k, 0] - result["x_before"] == pytest.approx(PUSH_N / new[0], rel=0.05)


def test_alpha_on_its_slider_restarts_the_controller_said_on_the_page_and_the_session_replays(tmp_path):
    s, controls, meshcat = _session("case_b.yaml", tmp_path, push_N=PUSH_N)
    s.advance(0.3, poll=controls.poll)
    meshcat.SetSliderValue("controller.alpha (restarts)", 0.7)
    meshcat.SetSliderValue("controller.k_P[0]", K_NEW)
    t_moved = s.t
    s.advance(1.5, poll=controls.poll)
    assert s.r.scenario.controller.alpha == 0.7
    assert any(c.key == "controller.alpha" and c.value == 0.7 and c.t == pytest.approx(t_moved) for c in s.changes)
    assert any("restarted" in b and "alpha = 0.7" in b for b in meshcat.GetButtonNames())
    # The restarted controller is a working KDHDc (static stiffness K whatever alpha): F / k again.
    x_before = s.signals()["x"][-1, 0]
    controls.on_push()
    s.advance(0.2, poll=controls.poll)
    assert _displacement_during_push(s, x_before) == pytest.approx(PUSH_N / K_NEW, rel=0.05)
    s.advance(0.3, poll=controls.poll)
    signals = s.signals()
    assert len(signals["t"]) == s.k - 1  # one row per sample across the restart (the last logged at the next)
    np.testing.assert_allclose(np.diff(signals["t"]), s.r.Ts, rtol=1e-9)
    again = replay(s.log())
    for k in ("q", "tau", "e", "efrac"):
        np.testing.assert_array_equal(again.signals()[k], signals[k])


def test_reset_puts_the_robot_at_its_start_and_clears_the_history(tmp_path):
    s, controls, meshcat = _session("case_b.yaml", tmp_path)
    controls.on_push()
    meshcat.SetSliderValue("target x [m]", meshcat.GetSliderValue("target x [m]") + 0.01)
    s.advance(0.6, poll=controls.poll)
    k_reset = s.k
    controls.on_reset()
    s.advance(0.3, poll=controls.poll)
    fresh, _, _ = _session("case_b.yaml", tmp_path)
    fresh.advance(0.3)
    # From the reset on, the run is a fresh start's, sample for sample (nothing of the history left).
    after = {k: v[k_reset:] for k, v in s.signals().items()}
    for k in ("q", "tau", "efrac"):
        np.testing.assert_allclose(after[k], fresh.signals()[k], rtol=0, atol=1e-12 * max(1.0, np.max(np.abs(fresh.signals()[k]))))
    assert any("reset" in b for b in meshcat.GetButtonNames())


def test_the_panda_turns_to_the_orientation_on_the_yaw_slider(tmp_path):
    from scipy.spatial.transform import Rotation

    s, controls, meshcat = _session("arm_reorient.yaml", tmp_path)
    s.advance(0.1, poll=controls.poll)
    yaw0 = meshcat.GetSliderValue("target yaw [deg]")
    meshcat.SetSliderValue("target yaw [deg]", yaw0 + 10.0)
    s.advance(2.5, poll=controls.poll)
    q_end, q_start = s.signals()["x"][-1, :4], s.start_x[:4]
    R = Rotation.from_quat([*q_end[1:], q_end[0]]) * Rotation.from_quat([*q_start[1:], q_start[0]]).inv()
    turned = R.as_rotvec()  # yaw of Drake's RollPitchYaw turns about z_W: R_new = Rz(10 deg) R_start
    assert turned[2] == pytest.approx(np.radians(10.0), rel=0.02)
    assert np.max(np.abs(turned[:2])) < 1e-3
    assert np.max(np.abs(s.signals()["x"][-1, 4:] - s.start_x[4:])) < 1e-3  # the tool point stays (to a mm)


def test_the_page_shows_the_error_and_effort_and_draws_the_external_wrench(tmp_path):
    s, controls, meshcat = _session("case_b.yaml", tmp_path, push_N=PUSH_N)
    s.advance(0.3, poll=controls.poll)
    controls.on_push()
    s.advance(0.1, poll=controls.poll)
    controls.show()
    now = s.now()
    assert meshcat.GetSliderValue("now: |e_p| [mm]") == pytest.approx(np.linalg.norm(now["e"][:3]) * 1e3, abs=2e-3)
    assert meshcat.GetSliderValue("now: max |tau|") == pytest.approx(np.max(np.abs(now["tau"])), abs=2e-3)
    assert np.linalg.norm(now["wrench_W"][:3]) == pytest.approx(PUSH_N) and meshcat.HasPath("/kdhd/external_wrench/shaft")


def test_record_writes_the_session_and_the_last_seconds_signals_and_recording(tmp_path):
    import csv

    s, controls, meshcat = _session("case_b.yaml", tmp_path)
    controls.record_s = 0.5
    s.advance(1.2, poll=controls.poll)
    controls.on_record()
    rows = list(csv.reader(open(tmp_path / "signals.csv")))
    t = np.array([float(r[0]) for r in rows[1:]])
    assert rows[0][0] == "t_s" and any(h.startswith("tau_") for h in rows[0])
    assert t[-1] == pytest.approx(s.signals()["t"][-1]) and t[-1] - t[0] == pytest.approx(0.5, abs=1e-9)
    html = (tmp_path / "recording.html").read_text()
    assert "<html" in html.lower() and len(html) > 10_000  # Meshcat's page, with the animation in it
    assert (tmp_path / "session.json").exists() and any("recorded" in b for b in meshcat.GetButtonNames())


@pytest.mark.parametrize("name", ["scara_step.yaml", "stewart_case_a.yaml", "arm_pose_step.yaml"])
def test_every_robot_runs_interactively_and_yields_to_a_push_along_it(tmp_path, name):
    s, controls, meshcat = _session(name, tmp_path, push_N=20.0)
    s.advance(0.3, poll=controls.poll)
    p = 4 if s.task.name == "pose" else 0  # the x coordinate of the tool point in x
    x_before = s.signals()["x"][-1, p]
    controls.on_push()  # 20 N along x_W
    s.advance(0.15, poll=controls.poll)
    moved = s.signals()["x"][-1, p] - x_before
    k_x = s.gains_vector[s.gain_keys.index("controller.k_P[0]")]
    assert 0.2 * 20.0 / k_x < moved < 3.0 * 20.0 / k_x  # along the push, of the order of F / k (not settled)
    assert any(n.startswith("target") and "deg" in n for n in meshcat.GetSliderNames())  # it turns: orientation sliders


def test_the_push_sliders_set_the_next_push_size_sign_and_axis(tmp_path):
    s, controls, meshcat = _session("case_b.yaml", tmp_path)
    s.advance(0.3, poll=controls.poll)
    meshcat.SetSliderValue("push force [N]", -10.0)
    meshcat.SetSliderValue("push along (0 x, 1 y, 2 z)", 1)
    s.advance(0.05, poll=controls.poll)
    y_before = s.signals()["x"][-1, 1]
    controls.on_push()
    s.advance(0.2, poll=controls.poll)
    assert any(c.key == "wrench_W" and c.value[:3] == [0.0, -10.0, 0.0] for c in s.changes)
    k_y = s.gains_vector[s.gain_keys.index("controller.k_P[1]")]  # KDHDc: the static stiffness is k
    assert s.signals()["x"][-1, 1] - y_before == pytest.approx(-10.0 / k_y, rel=0.05)


def test_signals_stay_one_row_per_sample_across_several_restarts(tmp_path):
    s, controls, meshcat = _session("case_b.yaml", tmp_path)
    for step in (lambda: s.restart("controller.alpha", 0.6), s.reset, lambda: s.restart("controller.n", 20), s.reset):
        s.advance(0.2, poll=controls.poll)
        step()
    s.advance(0.2, poll=controls.poll)
    sig = s.signals()
    assert len(sig["t"]) == s.k - 1
    np.testing.assert_allclose(np.diff(sig["t"]), s.r.Ts, rtol=1e-9)
    assert all(len(v) == len(sig["t"]) for v in sig.values())
    again = replay(s.log())
    for k in ("q", "tau", "efrac"):
        np.testing.assert_array_equal(again.signals()[k], sig[k])
