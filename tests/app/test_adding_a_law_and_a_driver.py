"""A new law and a new bus driver, each added from this module alone, without touching the package
(docs/robots.md, "Adding a robot, a law, a driver"): the law is its declaration (LawTerms), the
driver its dataclass and the message set it speaks. Each is then checked from outside: the law's
static stiffness against the truncated filter's DC gain by hand and its two implementations against
each other, the driver by a lock-step session of the two programs against the in-process run."""

import json
import math
import os
import random
import subprocess
import sys
import textwrap
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

import numpy as np
import pytest
from conftest import SCENARIOS

from kdhd_drake.core.errors import ConfigError
from kdhd_drake.core.fields import documented, with_resolved_types
from kdhd_drake.core.impedance import LAWS, LawTerms, declare_law, withdraw_law
from kdhd_drake.scenario.drivers import BusDriver, declare_driver, withdraw_driver

# A PD^(1/2) law: stiffness and the half-order damping alone, no integer damping (D = 0).
KHD = LawTerms("KHD", half_derivative=True, compensated=False, colour="tab:green", damping=False)


@with_resolved_types
@dataclass
class BenchDriver(BusDriver):
    """A bench's own driver: the iiwa's messages on its own channels, with a longer command expiry."""

    messages: ClassVar[str] = "bench"

    channel_prefix: str = documented("BENCH", doc="The channels BENCH_STATUS and BENCH_COMMAND.")
    command_expiry_s: float = documented(0.2, unit="s", doc="The bench's watchdog.")


def bench_messages():
    from kdhd_drake.app.bus.messages import IiwaMessages

    class BenchMessages(IiwaMessages):
        name = "bench"

    return BenchMessages


def declare():
    """What a user's own module does before it runs anything (and what the programs below do)."""
    from kdhd_drake.app.bus.messages import declare_message_set

    declare_law(KHD)
    declare_driver(BenchDriver)
    declare_message_set(BenchDriver, bench_messages())


@pytest.fixture
def declared():
    from kdhd_drake.app.bus.messages import MESSAGES

    declare()
    yield
    withdraw_law(KHD.name)
    withdraw_driver(BenchDriver)
    MESSAGES.pop(BenchDriver)


def test_a_law_declared_here_runs_with_its_static_stiffness_and_both_implementations_agree(declared):
    from kdhd_drake.app.frequency import linear_loop
    from kdhd_drake.app.plotting import law_colour
    from kdhd_drake.scenario.files import load_scenario, with_changes
    from kdhd_drake.scenario.resolve import resolve
    from kdhd_drake.scenario.run import simulate

    assert "KHD" in LAWS and law_colour("KHD") == "tab:green"
    s = with_changes(load_scenario(SCENARIOS / "case_b.yaml"), {"controller.law": "KHD", "duration": 8.0})
    r = resolve(s)
    assert not r.gains.D.any() and r.gains.HD.any()  # its terms: K and HD, no D
    # By hand: HD from psi (eq. 21, comparison II, m = 5 kg) and the static stiffness K + H(1) HD,
    # H(1) = W_1/2(n)/Ts^1/2 from the GL weights' closed form, Gamma(n + 1/2)/(Gamma(1/2) Gamma(n + 1)).
    k, m, psi, n, Ts = np.array([2e4, 2e4, 1e3]), 5.0, 1.4266, 10, 0.005
    hd = psi * k**0.75 * m**0.25  # eq. 22 at alpha = 1/2
    np.testing.assert_allclose(np.diag(r.gains.HD), hd, rtol=1e-12)
    H1 = math.gamma(n + 0.5) / (math.gamma(0.5) * math.gamma(n + 1)) / math.sqrt(Ts)
    expected = np.array([100.0, 100.0, 100.0]) / (k + H1 * hd)
    assert np.max(np.abs(linear_loop(r)[0].eigenvalues())) < 1  # the sampled loop is stable
    sig = simulate(s)
    np.testing.assert_allclose(sig["x"][-1] - sig["x"][0], expected, rtol=2e-3)
    # The compiled law against its specification, the Python law, over the first second (round-off
    # then grows through the plant's lightly damped slowest mode, |z| 0.991).
    python = simulate(with_changes(s, {"controller.implementation": "python", "duration": 1.0}))
    k1 = len(python.t)
    assert np.max(np.abs(python["tau"] - sig["tau"][:k1])) < 1e-9 * np.max(np.abs(sig["tau"]))
    withdraw_law("KHD")
    with pytest.raises(ConfigError, match="law"):
        resolve(s)
    declare_law(KHD)


def _program(args, log):
    """A robot or controller program that first declares this module's law and driver, as a user's
    own script would, then runs kdhd-drake's command line."""
    code = textwrap.dedent(f"""
        import sys
        sys.path.insert(0, {str(Path(__file__).parent)!r})
        import test_adding_a_law_and_a_driver as mine
        mine.declare()
        from kdhd_drake.app.cli import main
        sys.exit(main({args!r}))
        """)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(Path(__file__).parent.parent), os.environ.get("PYTHONPATH", "")]))
    return subprocess.Popen([sys.executable, "-c", code], stdout=open(log, "w"), stderr=subprocess.STDOUT, env=env)


def test_a_driver_declared_here_is_a_variant_a_messages_choice_and_runs_on_the_bus(declared, tmp_path):
    from kdhd_drake.app.bus.messages import bus_setup
    from kdhd_drake.app.cli import build_parser
    from kdhd_drake.scenario.files import load_scenario, load_scenario_text
    from kdhd_drake.scenario.run import simulate

    text = (SCENARIOS / "case_b.yaml").read_text().replace("duration: 3.0", "duration: 0.5") + \
        "driver: !BenchDriver {channel_prefix: TOY, command_expiry_s: 0.3}\n"
    s = load_scenario_text(text)
    assert type(s.driver) is BenchDriver and (s.driver.channel_prefix, s.driver.command_expiry_s) == ("TOY", 0.3)
    _, msgs, driver = bus_setup(s)
    assert msgs.name == "bench" and driver.channel_prefix == "TOY"
    assert build_parser().parse_args(["robot", "x.yaml", "--messages", "bench"]).messages == "bench"
    with pytest.raises(ConfigError, match="BenchDrivr"):
        load_scenario_text(text.replace("!BenchDriver", "!BenchDrivr"))

    scenario_file = tmp_path / "bench.yaml"
    scenario_file.write_text(text)
    url = f"udpm://239.241.129.92:{random.randint(21000, 29000)}?ttl=0"
    robot = _program(["robot", str(scenario_file), "--lockstep", "--lcm", url, "--out", str(tmp_path / "robot")], tmp_path / "r.log")
    try:
        ctrl = _program(["controller", str(scenario_file), "--lockstep", "--lcm", url, "--out", str(tmp_path / "ctrl")],
                        tmp_path / "c.log")
        assert ctrl.wait(timeout=300) == 0, (tmp_path / "c.log").read_text()
        assert robot.wait(timeout=120) == 0, (tmp_path / "r.log").read_text()
    finally:
        if robot.poll() is None:  # (a robot left waiting by a failed controller)
            robot.kill()
            robot.wait(timeout=10)
    log = json.loads((tmp_path / "robot" / "robot_log.json").read_text())
    assert log["channels"] == ["TOY_STATUS", "TOY_COMMAND"] and not log["rejected"]
    # The same efforts at the same instants on the same plant: the in-process run to round-off.
    sig = simulate(load_scenario(scenario_file))
    import csv

    rows = list(csv.reader(open(tmp_path / "ctrl" / "signals.csv")))
    header, data = rows[0], np.array(rows[1:], dtype=float)
    hdr, tab = sig.columns()
    assert len(data) == len(tab)
    assert np.max(np.abs(data - tab[:, [hdr.index(h) for h in header]])) < 1e-9
