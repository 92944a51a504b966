import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SCENARIOS = ROOT / "scenarios"
sys.path.insert(0, str(Path(__file__).resolve().parent))
os.environ.setdefault("MPLBACKEND", "Agg")

import pytest  # noqa: E402

# The tests of what the law does (statics against K^-1 F, the arm against Pinocchio, hardware,
# contact, the controller system) run on both implementations of the law: the compiled one (the
# default) and the Python one, its specification. Every ImpedanceController an in-process test
# builds takes the implementation of the test's parameter.
LAW_TESTS = {"test_steady_state", "test_arm", "test_serial", "test_stewart", "test_puu3", "test_impedance_controller",
             "test_hardware", "test_contact", "test_scenarios"}


def pytest_generate_tests(metafunc):
    if Path(metafunc.module.__file__).stem in LAW_TESTS:
        metafunc.parametrize("law_implementation", ["compiled", "python"], indirect=True)


@pytest.fixture(autouse=True)
def law_implementation(request, monkeypatch):
    """The implementation of the law the test's controllers use (parametrized in LAW_TESTS)."""
    implementation = getattr(request, "param", "compiled")
    if implementation == "python":
        from kdhd_drake.systems import impedance_controller

        original = impedance_controller.ImpedanceController.__init__

        def with_python_law(self, *args, **kwargs):
            original(self, *args, **{**kwargs, "implementation": "python"})

        monkeypatch.setattr(impedance_controller.ImpedanceController, "__init__", with_python_law)
    return implementation
