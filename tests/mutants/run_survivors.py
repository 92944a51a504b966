# ruff: noqa: E501  (the mutations are exact source lines)
"""Put each survivor bug of issues #30 and #42 into the code, run the tests meant to catch it, and put the code
back: `.venv/bin/python tests/mutants/run_survivors.py [NAME-PREFIX ...]` prints CAUGHT or SURVIVED
for each (not collected by pytest; it edits the sources while it runs, so run it alone)."""
import pathlib
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[2]
M = [
 ("1a R_WR as R diag R^T", "kdhd_drake/scenario/gains.py", 'R[:3, :3] = check_rotation_matrix(c.R_WR, "R_WR") if c.R_WR else np.eye(3)',
  'R[:3, :3] = check_rotation_matrix(c.R_WR, "R_WR").T if c.R_WR else np.eye(3)',
  "tests/robots/test_arm.py -k 'turned'"),
 ("1b R_WP as R diag R^T", "kdhd_drake/scenario/gains.py", "        R[3:, 3:] = R_WP\n", "        R[3:, 3:] = R_WP.T\n",
  "tests/robots/test_arm.py -k 'turned'"),
 ("2 classic branch broken", "kdhd_drake/robots/serial.py", "J_bar = J.T @ damped_inverse(J @ J.T, s_min)",
  "J_bar = M_inv_c = np.linalg.inv(self.plant.CalcMassMatrix(self._at(q))) @ J.T @ damped_inverse(J @ np.linalg.inv(self.plant.CalcMassMatrix(self._at(q))) @ J.T, s_min)",
  "tests/robots/test_arm.py -k 'projectors or elbow'"),
 ("3 constant lambda^2", "kdhd_drake/robots/serial.py", "lam2 = DAMPING_MAX ** 2 * (1.0 - (s_min / DAMPING_EPS) ** 2) if s_min < DAMPING_EPS else 0.0",
  "lam2 = DAMPING_MAX ** 2 if s_min < DAMPING_EPS else 0.0", "tests/robots/test_arm.py -k damped"),
 ("4 quaternion threshold on sin(theta/2)", "kdhd_drake/systems/impedance_controller.py", "                angle = 2.0 * math.asin(min(angle, 1.0))\n",
  "                pass\n", "tests/robots/test_arm.py -k quaternion_errors"),
 # (5a, a stale command accepted in real time, is retired: the drivers' rule is now the newest arrival, whatever its utime)
 ("5b Panda commands stamped 0.2 s old", "kdhd_drake/app/bus/transport.py", "def wall_utime() -> int:\n    \"\"\"The wall clock [us since the epoch], as the Panda driver stamps its status and checks commands.\"\"\"\n    return time.time_ns() // 1000",
  "def wall_utime() -> int:\n    \"\"\"The wall clock [us since the epoch], as the Panda driver stamps its status and checks commands.\"\"\"\n    return time.time_ns() // 1000 - (200_000 if 'controller' in sys.argv else 0)",
  "tests/app/test_bus.py -k 'real_time and panda'"),
 ("6a watchdog holds the last effort", "kdhd_drake/app/bus/robot.py", "        forward(msgs.zero_command(nq, utime_of(t_now[0])).encode())\n", "",
  "tests/app/test_bus.py -k watchdog"),
 ("6b damping not restored", "kdhd_drake/app/bus/robot.py", "        for j, c in zip(actuated, normal_damping):\n            j.SetDamping(plant_ctx, c)\n", "",
  "tests/app/test_bus.py -k watchdog"),
 # (7, a gain taken a sample late, is retired with the code it mutated: new gains now go through set_gains at the sample)
 ("8a reset keeps the push", "kdhd_drake/app/session.py", "        self.wrench_W, self._push_until = np.zeros(6), -1.0\n        self._build(self.r.scenario, None)",
  "        self._build(self.r.scenario, None)", "tests/app/test_interactive.py -k stated_duration"),
 ("8b push one sample longer", "kdhd_drake/app/session.py", "        self._push_until = self.t + duration_s", "        self._push_until = self.t + duration_s + self.r.Ts",
  "tests/app/test_interactive.py -k stated_duration"),
 ("9 rotation shown as |e_p|", "kdhd_drake/app/interactive.py", "e_p = self.s.task.translation_error(e)", "e_p = e[:3]",
  "tests/app/test_interactive.py -k logged_pose"),
 ("10 live gains with dc_gain None", "kdhd_drake/app/live_gains.py",
  'iir_dc_gain(self.r.law.filter.with_order(order["controller.alpha"], order["controller.n"])),', "None,",
  "tests/app/test_interactive.py -k oustaloup"),
 # Issue #42's survivors (the third audit), each caught by a test against an independent value:
 ("11a Panda expiry 0.05 s", "kdhd_drake/scenario/drivers.py", 'command_expiry_s: float = documented(0.1, unit="s"',
  'command_expiry_s: float = documented(0.05, unit="s"', "tests/app/test_driver_state.py"),
 ("11b a future utime accepted", "kdhd_drake/app/bus/messages.py", "abs(now_utime - msg.utime) > self.COMMAND_EXPIRY_US",
  "now_utime - msg.utime > self.COMMAND_EXPIRY_US", "tests/app/test_driver_state.py"),
 ("11c joint_torque without gravity", "kdhd_drake/app/bus/robot.py", "    builder.Connect(applied, torque_measured)",
  "    builder.Connect(torque, torque_measured)", "tests/app/test_bus.py -k saturated"),
 ("11d recovery keeps the window", "kdhd_drake/app/bus/driver_state.py", "        self.recent.clear()\n", "",
  "tests/app/test_driver_state.py"),
 ("11e recovery leaves the check muted", "kdhd_drake/app/bus/robot.py", "                side.observer.muted = False\n",
  "                pass\n", "tests/app/test_bus.py -k health_fault"),
 ("11f kIdle while holding", "kdhd_drake/app/bus/driver_state.py", 'return "idle" if not self.started else',
  'return "idle" if not self.started or (self.safe and not self.in_reflex) else', "tests/app/test_driver_state.py"),
 ("12a refused gains counted once", "kdhd_drake/app/bus/controller.py",
  'log.rejected["gains message"] = log.rejected.get("gains message", 0) + 1', 'log.rejected["gains message"] = 1',
  "tests/app/test_bus.py -k live_gains"),
 ("12b refused gains not rolled back", "kdhd_drake/app/live_gains.py",
  "            self.values, self.order, self._blend, self.applied = before\n", "", "tests/app/test_bus.py -k live_gains"),
 ("13 wrench from the plain pseudo-inverse", "kdhd_drake/core/force_control.py",
  "    return np.linalg.solve(A, MiJt.T @ np.asarray(tau_ext, dtype=float))",
  "    return np.linalg.solve(J @ J.T + damping**2 * np.eye(J.shape[0]), J @ np.asarray(tau_ext, dtype=float))",
  "tests/systems/test_force.py -k dynamically_consistent"),
 ("14 sensor filter Ts/tau", "kdhd_drake/systems/force_torque_sensor.py", "self._a = Ts / (tau_s + Ts) if tau_s > 0 else 1.0",
  "self._a = Ts / tau_s if tau_s > 0 else 1.0", "tests/systems/test_force.py -k first_order_lag"),
 ("15 a softening does not pay back", "kdhd_drake/core/passivity.py", "return min(energy - c * (s_wanted - s), max_J), s_wanted",
  "return min(energy - max(c, 0.0) * (s_wanted - s), max_J), s_wanted", "tests/systems/test_safe_changes.py -k pays_a_stiffening"),
 ("16 force integral scaled by Ts", "kdhd_drake/core/force_control.py", "return float(self.Ts**self.lam * (self._w[: len(h)] @ h))",
  "return float(self.Ts * (self._w[: len(h)] @ h))", "tests/systems/test_force.py -k weights_sum"),
 ("17 auto_mass ignores R_WR", "kdhd_drake/scenario/gains.py",
  'R[:3, :3] = check_rotation_matrix(c.R_WR, "R_WR") if c.R_WR else np.eye(3)', "R[:3, :3] = np.eye(3)",
  "tests/robots/test_task_inertia.py -k auto_mass_gives"),
 ("18 modal HD at alpha 1/2", "kdhd_drake/scenario/gains.py", "D, HD = modal_damping(g.K, Lambda_W, zeta, psi or 0.0, c.alpha)",
  "D, HD = modal_damping(g.K, Lambda_W, zeta, psi or 0.0)", "tests/robots/test_task_inertia.py -k any_order"),
 ("19 compiled yaw wrap without its negative branch", "native/src/laws.hpp", "      if (m < 0) m += two_pi;\n", "",
  "tests/systems/test_compiled_law.py -k wraps"),
]
NATIVE = "native/"  # a mutation there is built (make native: the editable install again, a few minutes) before its tests, and after


def _build_native():
    subprocess.run(f"{ROOT}/.venv/bin/python -m pip install -q -c constraints.txt --no-deps -e .", shell=True, cwd=ROOT, check=True,
                   capture_output=True)


only = sys.argv[1:]
for name, path, old, new, tests in M:
    if only and not any(name.startswith(o) for o in only):
        continue
    p = ROOT / path
    text = p.read_text()
    assert text.count(old) == 1, (name, text.count(old))
    if name.startswith("5b"):
        new_text = text.replace(old, new)
        if "import sys" not in new_text:
            new_text = new_text.replace("import time\n", "import sys\nimport time\n", 1)
    else:
        new_text = text.replace(old, new)
    p.write_text(new_text)
    try:
        if path.startswith(NATIVE):
            _build_native()
        r = subprocess.run(f"{ROOT}/.venv/bin/python -m pytest -q -x -p no:cacheprovider {tests}", shell=True, cwd=ROOT,
                           capture_output=True, text=True, timeout=900)
        last = [l for l in r.stdout.splitlines() if l.strip()][-1]
        print(f"{'CAUGHT' if r.returncode else 'SURVIVED'}  {name}: {last}", flush=True)
    finally:
        p.write_text(text)
        if path.startswith(NATIVE):
            _build_native()
