"""The interactive mode: gains changed live through the controller's gains port, a push, the
replay of a session; through Meshcat's Python API and through a real browser (Chromium)."""

import math
import threading
import time

import numpy as np
import pytest
from conftest import SCENARIOS
from helpers import chromium, skip_or_fail

from kdhd_drake.app.interactive import MeshcatControls, Session, replay
from kdhd_drake.scenario.files import load_scenario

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
    # (transition_s = 0: the change at once; the page's default blends it in, tested below)
    s, controls, meshcat = _session("case_b.yaml", tmp_path, push_N=PUSH_N, transition_s=0.0)
    s.advance(0.5, poll=controls.poll)
    meshcat.SetSliderValue("controller.k_P[0]", K_NEW)  # as the page would
    t_moved = s.t
    s.advance(1.5, poll=controls.poll)
    (t_taken, old, new), = s.handles.controller.gain_changes
    # At the next sample, as ImpedanceGains on the port (case B's principal frame is W: K[0, 0] = k_x).
    assert t_taken == pytest.approx(t_moved) and new.K[0, 0] == K_NEW and old.K[0, 0] == 2e4
    assert s.r.law.gains.K[0, 0] == 2e4  # the scenario's own law keeps its gains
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


def _in_chromium(session, controls, meshcat, browse, *flags):
    """Run ``browse(browser, result)`` in a headless Chromium (selenium, Debian's chromium-driver) on
    the session's page while the session runs in real time here (Meshcat is used from this thread
    only; the browser runs in another); return ``result``, or raise what the browser side raised."""
    import shutil

    exe = chromium()
    try:
        from selenium import webdriver
        from selenium.webdriver.chrome.options import Options
        from selenium.webdriver.chrome.service import Service
    except ImportError as err:
        skip_or_fail(f"selenium is not installed ({err})")
    driver_exe = shutil.which("chromedriver")
    if driver_exe is None:
        skip_or_fail("no chromedriver (Debian package chromium-driver)")
    url, result, done = meshcat.web_url(), {}, threading.Event()

    def run():
        options = Options()
        options.binary_location = exe
        for a in ("--headless=new", "--no-sandbox", "--no-first-run", "--disable-dev-shm-usage", *flags):
            options.add_argument(a)
        browser = webdriver.Chrome(service=Service(driver_exe), options=options)
        try:
            browser.get(url)
            browse(browser, result)
        except BaseException as err:  # noqa: BLE001 - reported by the main thread
            result["error"] = err
        finally:
            browser.quit()
            done.set()

    worker = threading.Thread(target=run, daemon=True)
    worker.start()
    while not done.is_set() and session.t < 60.0:
        session.advance(0.05, realtime=True, poll=controls.poll)
    worker.join(timeout=10)
    if "error" in result:
        raise result["error"]
    return result


@pytest.mark.slow
def test_in_a_real_browser_the_stiffness_slider_and_push_button_act(tmp_path):
    from selenium.webdriver.common.by import By

    s, controls, meshcat = _session("case_b.yaml", tmp_path, push_N=PUSH_N, transition_s=0.0)
    find_row = """const rows = [...document.querySelectorAll('li.cr')];
                  return rows.find(r => (r.querySelector('.property-name') || {}).textContent === arguments[0]) || null;"""

    def browse(browser, result):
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

    result = _in_chromium(s, controls, meshcat, browse, "--disable-gpu")
    t_taken, old, new = s.handles.controller.gain_changes[0]
    assert new.K[0, 0] == pytest.approx(K_NEW, rel=1e-3) and old.K[0, 0] == 2e4
    k = int(round((result["pushed"].t + 0.19) / s.r.Ts))
    assert s.signals()["x"][k, 0] - result["x_before"] == pytest.approx(PUSH_N / new.K[0, 0], rel=0.05)


def test_alpha_on_its_slider_changes_the_order_history_kept_said_on_the_page_and_the_session_replays(tmp_path):
    s, controls, meshcat = _session("case_b.yaml", tmp_path, push_N=PUSH_N)
    s.advance(0.3, poll=controls.poll)
    meshcat.SetSliderValue("controller.alpha", 0.7)
    meshcat.SetSliderValue("controller.k_P[0]", K_NEW)
    t_moved = s.t
    s.advance(1.5, poll=controls.poll)
    assert s.handles.controller.law.filter.alpha == 0.7
    assert any(c.key == "controller.alpha" and c.value == 0.7 and c.t == pytest.approx(t_moved) for c in s.changes)
    assert any("history kept" in b and "alpha = 0.7" in b for b in meshcat.GetButtonNames())
    # The controller at the new order is a working KDHDc (static stiffness K whatever alpha): F / k again.
    x_before = s.signals()["x"][-1, 0]
    controls.on_push()
    s.advance(0.2, poll=controls.poll)
    assert _displacement_during_push(s, x_before) == pytest.approx(PUSH_N / K_NEW, rel=0.05)
    s.advance(0.3, poll=controls.poll)
    signals = s.signals()
    assert len(signals["t"]) == s.k - 1  # one row per sample (the last logged at the next)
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
    yaw0 = meshcat.GetSliderValue("yaw [deg]")
    meshcat.SetSliderValue("yaw [deg]", yaw0 + 10.0)
    s.advance(2.5, poll=controls.poll)
    q_end, q_start = s.signals()["x"][-1, :4], s.start_x[:4]
    R = Rotation.from_quat([*q_end[1:], q_end[0]]) * Rotation.from_quat([*q_start[1:], q_start[0]]).inv()
    turned = R.as_rotvec()  # yaw of Drake's RollPitchYaw turns about z_W: R_new = Rz(10 deg) R_start
    assert turned[2] == pytest.approx(np.radians(10.0), rel=0.02)
    assert np.max(np.abs(turned[:2])) < 1e-3
    assert np.max(np.abs(s.signals()["x"][-1, 4:] - s.start_x[4:])) < 1e-3  # the tool point stays (to a mm)


def test_the_page_shows_the_error_and_effort_and_draws_the_external_wrench(tmp_path):
    # The numbers on the page against the logged sample they show (logged at the next sample).
    s, controls, meshcat = _session("case_b.yaml", tmp_path, push_N=PUSH_N)
    s.advance(0.3, poll=controls.poll)
    controls.on_push()
    s.advance(0.1, poll=controls.poll)
    controls.show()
    shown = {n: meshcat.GetSliderValue(n) for n in ("now: |e_p| [mm]", "max |tau| [N]")}
    wrench = s.wrench_W.copy()
    s.advance(s.r.Ts)
    sig = s.signals()
    assert shown["now: |e_p| [mm]"] == pytest.approx(np.linalg.norm(sig["xd"][-1] - sig["x"][-1]) * 1e3, abs=2e-3)
    assert shown["max |tau| [N]"] == pytest.approx(np.max(np.abs(sig["tau"][-1])), abs=2e-3)
    assert np.linalg.norm(wrench[:3]) == pytest.approx(PUSH_N) and meshcat.HasPath("/kdhd/external_wrench/shaft")


def test_record_writes_the_session_and_the_last_seconds_signals_and_recording(tmp_path):
    import csv
    import json

    from helpers import meshcat_commands

    s, controls, meshcat = _session("case_b.yaml", tmp_path)
    controls.record_s = 0.5
    s.push(200.0, (1.0, 0.0, 0.0), duration_s=10.0)  # held: the platform 1 cm off its start
    s.advance(1.2, poll=controls.poll)
    controls.on_record()
    rows = list(csv.reader(open(tmp_path / "signals.csv")))
    t = np.array([float(r[0]) for r in rows[1:]])
    sig = s.signals()
    assert rows[0][0] == "t_s" and t[-1] == pytest.approx(sig["t"][-1]) and t[-1] - t[0] == pytest.approx(0.5, abs=1e-9)
    x_col = rows[0].index("x_x_m")
    np.testing.assert_allclose([float(r[x_col]) for r in rows[1:]], sig["x"][-len(t):, 0], rtol=0, atol=1e-12)
    # The recording: the last 0.5 s of the logged motion, the platform where the log has it.
    (animation,) = [c for c in meshcat_commands((tmp_path / "recording.html").read_text()) if c["type"] == "set_animation"]
    (platform,) = [a["clip"] for a in animation["animations"] if a["path"].endswith("/platform")]
    (position,) = [tr for tr in platform["tracks"] if tr["name"] == ".position"]
    assert position["keys"][-1]["time"] / platform["fps"] == pytest.approx(0.5, abs=2.0 / platform["fps"])
    np.testing.assert_allclose(position["keys"][-1]["value"], sig["x"][-1], atol=2e-4)
    np.testing.assert_allclose(position["keys"][0]["value"], sig["x"][-len(t)], atol=2e-4)
    assert sig["x"][-1, 0] - s.start_x[0] > 5e-3  # (far from the start: a recording of the start pose would fail)
    log = json.loads((tmp_path / "session.json").read_text())
    assert log["duration_s"] == pytest.approx(s.t) and any(c["key"] == "wrench_W" for c in log["changes"])
    assert any("recorded" in b for b in meshcat.GetButtonNames())


# A held 20 N push along x_W under KDHDc (the static stiffness is K): the tool point settles at
# K^-1 F, by hand. SCARA: k_P = (3000, 1000, 2000) N/m in P turned 30 deg about z, so x = F (cos^2/k1
# + sin^2/k2) and y = F cos sin (1/k1 - 1/k2); the Stewart platform 1000 N/m and the Panda 1500 N/m
# along every axis of W; the Delta and the five-bar 1000 N/m.
C30, S30 = math.cos(math.radians(30)), math.sin(math.radians(30))
HELD_PUSH = {"scara_step.yaml": (20 * (C30 ** 2 / 3e3 + S30 ** 2 / 1e3), 20 * C30 * S30 * (1 / 3e3 - 1 / 1e3)),
             "stewart_case_a.yaml": (20 / 1e3, 0.0), "arm_pose_step.yaml": (20 / 1500.0, 0.0),
             "delta_case_a.yaml": (20 / 1e3, 0.0), "five_bar_case_a.yaml": (20 / 1e3, 0.0)}  # (the closed chains: 1000 N/m)


@pytest.mark.parametrize("name", sorted(HELD_PUSH))
def test_every_robot_runs_interactively_and_yields_to_a_held_push_by_k_inverse_f(tmp_path, name):
    s, controls, meshcat = _session(name, tmp_path)
    meshcat.SetSliderValue("law 0/1/2", 2)  # KDHDc, as the page would
    s.advance(0.3, poll=controls.poll)
    p = 4 if s.task.name == "pose" else 0  # where the tool point's x is in the pose
    start = s.signals()["x"][-1, p:p + 2]
    s.push(20.0, (1.0, 0.0, 0.0), duration_s=100.0)
    s.advance(4.0, poll=controls.poll)
    moved = s.signals()["x"][-1, p:p + 2] - start
    np.testing.assert_allclose(moved, HELD_PUSH[name], rtol=2e-3, atol=2e-6)
    if s.task.name != "translation":
        assert any(n.endswith("[deg]") for n in meshcat.GetSliderNames())  # it turns: orientation sliders


def test_the_push_sliders_set_the_next_push_size_sign_and_axis(tmp_path):
    s, controls, meshcat = _session("case_b.yaml", tmp_path)
    s.advance(0.3, poll=controls.poll)
    meshcat.SetSliderValue("push force [N]", -10.0)
    meshcat.SetSliderValue("push axis 0/1/2", 1)
    s.advance(0.05, poll=controls.poll)
    y_before = s.signals()["x"][-1, 1]
    controls.on_push()
    s.advance(0.2, poll=controls.poll)
    assert any(c.key == "wrench_W" and c.value[:3] == [0.0, -10.0, 0.0] for c in s.changes)
    k_y = s.gains_vector[s.gain_keys.index("controller.k_P[1]")]  # KDHDc: the static stiffness is k
    assert s.signals()["x"][-1, 1] - y_before == pytest.approx(-10.0 / k_y, rel=0.05)


def test_signals_stay_one_row_per_sample_across_order_changes_and_resets(tmp_path):
    s, controls, meshcat = _session("case_b.yaml", tmp_path)
    for step in (lambda: s.set_order("controller.alpha", 0.6), s.reset, lambda: s.set_order("controller.n", 20), s.reset):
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


@pytest.mark.slow
def test_the_first_view_shows_the_robot_whole_labels_the_numbers_in_view_and_no_warning(tmp_path, capfd):
    """What a newcomer sees at 1400 x 900 px: the camera on the robot (the red platform and the
    orange legs large in the picture), a push that shows (1 cm of static deflection: for case B's
    KDHDc, F = 0.01 m x k_x = 200 N), every control's label whole once the controls are opened, the
    numbers above the fold, and no Drake warning at start."""
    import matplotlib.image

    s, controls, meshcat = _session("case_b.yaml", tmp_path)
    assert "warn" not in capfd.readouterr().err.lower()  # (Drake's mouse_interaction_stiffness warning was one)
    assert s.push_N == pytest.approx(0.01 * 2e4)

    def browse(browser, result):
        deadline = time.time() + 30
        while time.time() < deadline and not browser.execute_script(
                "return [...document.querySelectorAll('.property-name')].some(e => e.textContent === 'push force [N]')"):
            time.sleep(0.2)
        time.sleep(3.0)  # the scene drawn
        browser.save_screenshot(str(tmp_path / "first.png"))
        browser.execute_script("const b = document.querySelector('.dg.main .close-button'); b.click();")  # Open Controls
        time.sleep(0.5)
        result["labels"] = browser.execute_script(
            "return [...document.querySelectorAll('.dg.main li.cr .property-name')].map(e => "
            "[e.textContent, e.scrollWidth, e.clientWidth, e.getBoundingClientRect().bottom]);")
        result["height"] = browser.execute_script("return window.innerHeight;")

    result = _in_chromium(s, controls, meshcat, browse, "--window-size=1400,900", "--use-gl=angle", "--use-angle=swiftshader",
                          "--enable-unsafe-swiftshader")
    img = matplotlib.image.imread(tmp_path / "first.png")[..., :3]
    red = (img[..., 0] > 0.6) & (img[..., 1] < 0.3) & (img[..., 2] < 0.3)  # the platform
    orange = (img[..., 0] > 0.6) & (img[..., 1] > 0.35) & (img[..., 1] < 0.75) & (img[..., 2] < 0.3)  # the legs
    assert red.sum() > 2000, "the platform is small or missing"
    cols, rows = np.flatnonzero(orange.any(axis=0)), np.flatnonzero(orange.any(axis=1))
    # The legs span a third of the width and of the height (the old view, far away, spanned a fifth).
    assert cols.size and cols[-1] - cols[0] > 0.33 * img.shape[1], "the robot is small in the view"
    assert rows[-1] - rows[0] > 0.25 * img.shape[0], "the robot is small in the view"
    labels = {name: (scroll, client, bottom) for name, scroll, client, bottom in result["labels"]}
    for name in ("now: |e_p| [mm]", "max |tau| [N]", "push force [N]", "law 0/1/2", "controller.k_P[0]", "target z [m]"):
        assert name in labels, name
    cut = [name for name, (scroll, client, _) in labels.items() if scroll > client]
    assert not cut, f"labels cut: {cut}"
    assert all(labels[n][2] <= result["height"] for n in ("now: |e_p| [mm]", "max |tau| [N]")), "the numbers are below the fold"


W_GL = math.gamma(10.5) / (math.gamma(0.5) * math.gamma(11))  # W_1/2(10), closed form


def test_a_gain_set_at_sample_k_under_a_standing_error_acts_at_sample_k(tmp_path):
    # Case B (KDHDc, m = 5 kg, alpha 1/2, n = 10, Ts 5 ms) at rest under a held 100 N push along x:
    # a standing error of 5 mm. The law's wrench at a sample, axis by axis by hand from the slider
    # values (principal frame = W): (k - W_1/2(10)/Ts^1/2 hd) e + d e' + hd e^(1/2), d = 2 zeta (k m)^1/2,
    # hd = psi k^3/4 m^1/4, its efforts J_p^-T F; with the new k_x from the sample the change is
    # taken at, the old one before.
    s, controls, meshcat = _session("case_b.yaml", tmp_path, transition_s=0.0)
    s.push(100.0, (1.0, 0.0, 0.0), duration_s=100.0)  # held: the standing wrench of the run
    s.advance(1.5, poll=controls.poll)
    zeta, psi = s.gains_vector[-3], s.gains_vector[-2]

    def tau(k_x, i, sig):  # tau = J_p^-T F (no gravity in case B), F axis by axis by hand
        k = np.array([k_x, 2e4, 1e3])
        d, hd = 2 * zeta * np.sqrt(k * 5.0), psi * k ** 0.75 * 5.0 ** 0.25
        F = (k - W_GL / np.sqrt(0.005) * hd) * sig["e"][i] + d * sig["edot"][i] + hd * sig["efrac"][i]
        J_p = s.r.law.kinematics.jacobian(sig["q"][i], sig["x"][i])
        return np.linalg.solve(J_p.T, F)

    meshcat.SetSliderValue("controller.k_P[0]", K_NEW)
    k_moved = s.k  # the next sample to be taken
    s.advance(0.05, poll=controls.poll)
    sig = s.signals()
    assert abs(sig["e"][k_moved, 0]) > 4e-3  # a standing error: a late gain would show
    np.testing.assert_allclose(sig["tau"][k_moved], tau(K_NEW, k_moved, sig), rtol=1e-9)
    np.testing.assert_allclose(sig["tau"][k_moved - 1], tau(2e4, k_moved - 1, sig), rtol=1e-9)
    assert np.max(np.abs(tau(K_NEW, k_moved, sig) - tau(2e4, k_moved, sig))) > 10.0  # (the two differ by newtons)


def test_a_slider_change_is_blended_in_by_the_quintic_without_a_bump_and_replays(tmp_path):
    # The page's default: k_x 2e4 -> 5000 over TRANSITION_S, K at each sample (1 - s) K_0 + s K_1
    # with s = 10u^3 - 15u^4 + 6u^5 (by hand), under a held 100 N push (a standing 5 mm error): the
    # effort's largest change a sample is a small part of the step's at once.
    from kdhd_drake.app.session import TRANSITION_S

    runs = {}
    for T in (TRANSITION_S, 0.0):
        s, controls, meshcat = _session("case_b.yaml", tmp_path, transition_s=T)
        s.push(100.0, (1.0, 0.0, 0.0), duration_s=100.0)
        s.advance(1.5, poll=controls.poll)
        meshcat.SetSliderValue("controller.k_P[0]", K_NEW)
        k_moved = s.k
        s.advance(0.5, poll=controls.poll)
        runs[T] = s
    s = runs[TRANSITION_S]
    taken = s.handles.controller.gain_changes
    assert len(taken) == round(TRANSITION_S / s.r.Ts)
    for t_taken, _, g in taken:
        u = (t_taken - k_moved * s.r.Ts) / TRANSITION_S
        assert g.K[0, 0] == pytest.approx(2e4 + (K_NEW - 2e4) * (10 * u**3 - 15 * u**4 + 6 * u**5), rel=1e-12)
    assert taken[-1][2].K[0, 0] == K_NEW
    jump = {T: np.max(np.abs(np.diff(r.signals()["tau"][k_moved - 2:], axis=0))) for T, r in runs.items()}
    assert jump[TRANSITION_S] < 0.1 * jump[0.0]
    again = replay(s.log())
    np.testing.assert_array_equal(again.signals()["tau"], s.signals()["tau"])


def test_a_push_lasts_its_stated_duration_and_a_reset_ends_it(tmp_path):
    s, controls, meshcat = _session("case_b.yaml", tmp_path)
    s.advance(0.3, poll=controls.poll)
    k0 = s.k
    controls.on_push()
    s.advance(0.5, poll=controls.poll)
    # The wrench the plant got, as its logger saw it at each sample (force, then torque, W frame).
    wrench = s.handles.loggers["wrench"].FindLog(s.ctx).data().T
    applied = np.linalg.norm(wrench[:, :3], axis=1) > 1e-9
    # 0.2 s at Ts = 5 ms: exactly 40 samples in a row, from the sample of the click (the logger's
    # row of a sample shows what the plant got since the previous one: one row later).
    rows = np.flatnonzero(applied).tolist()
    assert rows == list(range(rows[0], rows[0] + 40)) and rows[0] in (k0, k0 + 1), rows
    s.advance(0.1, poll=controls.poll)
    controls.on_push()
    s.advance(0.05, poll=controls.poll)
    controls.on_reset()  # mid-push
    s.advance(0.3, poll=controls.poll)
    assert not np.any(s.wrench_W)
    after = s.handles.loggers["wrench"].FindLog(s.ctx).data().T  # the reset's own diagram
    assert len(after) > 50 and not np.any(after)


def test_the_page_shows_the_errors_of_the_logged_pose(tmp_path):
    # The Panda under its step wrench: the numbers on the page against |p_d - p| and the angle of
    # R_d R^T from the logged poses (SciPy's rotations), at the sample the page shows.
    from scipy.spatial.transform import Rotation

    s, controls, meshcat = _session("arm_pose_step.yaml", tmp_path)
    s.push(30.0, (1.0, -1.0, 0.5), duration_s=100.0)  # held
    s._set_wrench(np.concatenate([s.wrench_W[:3], [1.0, -0.5, 0.3]]))  # and a torque (the page pushes forces only)
    s.advance(1.0, poll=controls.poll)
    controls.show()
    shown = {n: meshcat.GetSliderValue(n) for n in ("now: |e_p| [mm]", "now: |e_R| mrad", "max |tau| [N m]")}
    s.advance(s.r.Ts)  # that sample is logged at the next
    sig = s.signals()
    x, xd = sig["x"][-1], sig["xd"][-1]
    angle = (Rotation.from_quat([*xd[1:4], xd[0]]) * Rotation.from_quat([*x[1:4], x[0]]).inv()).magnitude()
    assert shown["now: |e_p| [mm]"] == pytest.approx(np.linalg.norm(xd[4:] - x[4:]) * 1e3, abs=2e-3)
    assert shown["now: |e_R| mrad"] == pytest.approx(angle * 1e3, abs=2e-3)
    assert shown["max |tau| [N m]"] == pytest.approx(np.max(np.abs(sig["tau"][-1])), abs=2e-3)
    assert np.linalg.norm(xd[4:] - x[4:]) > 1e-3 and angle > 5e-3  # both errors large enough to tell apart


def test_live_kdhdc_with_an_oustaloup_filter_keeps_the_static_stiffness_k(tmp_path):
    # KDHDc compensates the filter's own DC gain H(1) (Oustaloup over [2, 300] rad/s: H(1) about
    # 2^(1/2), not the truncated GL's W_1/2(10)/Ts^1/2 = 2.49): after k_x -> 5000 N/m live, case B's
    # 100 N along x (held) settles at F/k = 20 mm from x_d whatever the filter.
    from pydrake.geometry import Meshcat, MeshcatParams

    from kdhd_drake.scenario.files import with_changes

    meshcat = Meshcat(MeshcatParams(host="localhost"))
    scenario = with_changes(load_scenario(SCENARIOS / "case_b.yaml"), {"controller.discretization.kind": "oustaloup",
                                                                         "controller.discretization.band_rad_s": [2.0, 300.0]})
    s = Session(scenario, meshcat=meshcat)
    controls = MeshcatControls(s, meshcat, tmp_path)
    s.push(100.0, (1.0, 0.0, 0.0), duration_s=100.0)  # held
    s.advance(0.2, poll=controls.poll)
    meshcat.SetSliderValue("controller.k_P[0]", K_NEW)
    s.advance(6.0, poll=controls.poll)
    assert -s.signals()["e"][-1, 0] == pytest.approx(100.0 / K_NEW, rel=1e-3)


def test_sigterm_stops_the_program_as_ctrl_c_and_says_what_it_wrote_and_a_port_in_use_is_named(tmp_path):
    """`kdhd-drake interactive` on a port: a second one on the same port is refused naming --port
    (no traceback); SIGTERM to the first stops it as Ctrl-C does: exit 130, session.json,
    signals.csv and recording.html written, and the message says so."""
    import json
    import signal
    import socket
    import subprocess
    import sys
    import time

    with socket.socket() as probe:  # a free port on localhost
        probe.bind(("localhost", 0))
        port = probe.getsockname()[1]
    exe = [sys.executable, "-m", "kdhd_drake.app.cli", "interactive", str(SCENARIOS / "case_b.yaml"), "--port", str(port)]
    first = subprocess.Popen(exe + ["--out", str(tmp_path / "a")], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120
        line = ""
        while "open http" not in line:
            assert time.monotonic() < deadline and first.poll() is None, first.communicate(timeout=10)
            line = first.stdout.readline()
        second = subprocess.run(exe + ["--out", str(tmp_path / "b")], capture_output=True, text=True, timeout=120)
        assert second.returncode == 2 and "--port" in second.stderr and "Traceback" not in second.stderr, second.stderr
        time.sleep(1.0)  # (some session time)
        first.send_signal(signal.SIGTERM)
        out, err = first.communicate(timeout=120)
    finally:
        if first.poll() is None:
            first.kill()
    assert first.returncode == 130, err
    assert "interrupted; what the session recorded is in" in err and "session.json, signals.csv, recording.html" in err, err
    for name in ("session.json", "signals.csv", "recording.html"):
        assert (tmp_path / "a" / name).stat().st_size > 0, name
    assert json.loads((tmp_path / "a" / "session.json").read_text())
