"""Installed as a user installs it: a built wheel, not editable, run from a folder outside the
repository: one distribution, the compiled laws inside it."""

import json
import shutil
import site
import subprocess
import sys
import sysconfig
import venv
from pathlib import Path

import pytest
from conftest import ROOT

pytestmark = pytest.mark.slow  # builds a wheel, compiling the laws, and a virtual environment (about 3 minutes)


def test_wheel_carries_the_models_and_the_compiled_laws_and_runs_a_shipped_scenario(tmp_path):
    # Built from a copy of the sources (no build/ folder left in the checkout), offline: the build
    # requirements are the test environment's (pyproject.toml's, pinned).
    src = tmp_path / "src"
    shutil.copytree(ROOT, src, ignore=shutil.ignore_patterns(".git", ".venv", "build", "dist", "results", "*.egg-info",
                                                             "__pycache__", ".pytest_cache", "examples_out"))
    dist = tmp_path / "dist"
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q", "-w", str(dist),
                    str(src)], check=True, capture_output=True, cwd=tmp_path)
    (wheel,) = dist.glob("kdhd_drake-*.whl")
    env_dir = tmp_path / "venv"
    venv.create(env_dir, with_pip=True)
    py = env_dir / "bin" / "python"
    # The dependencies (drake, numpy, ...) come from this environment's site-packages through a .pth
    # file, which adds the folder but runs none of its own .pth files, so this checkout's editable
    # install is not seen: kdhd_drake can only come from the wheel.
    purelib = subprocess.run([py, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                             check=True, capture_output=True, text=True).stdout.strip()
    here = sysconfig.get_paths()["purelib"]
    (Path(purelib) / "deps.pth").write_text(here + "\n" + "\n".join(site.getsitepackages()) + "\n")
    subprocess.run([py, "-m", "pip", "install", "--no-deps", "-q", str(wheel)], check=True, capture_output=True)
    outside = tmp_path / "elsewhere"
    outside.mkdir()
    shutil.copy(ROOT / "scenarios" / "case_b.yaml", outside / "b.yaml")
    where = subprocess.run([py, "-c", "import kdhd_drake, kdhd_drake_native, importlib.resources as r; print(kdhd_drake.__file__); "
                            "print(sorted(p.name for p in r.files('kdhd_drake.models').iterdir())); "
                            "print(kdhd_drake_native.__file__)"],
                           check=True, capture_output=True, text=True, cwd=outside).stdout.splitlines()
    assert str(ROOT) not in where[0] and "site-packages" in where[0]
    assert "3puu.sdf" in where[1] and "scara.sdf" in where[1]
    assert where[2].startswith(str(env_dir)), where[2]  # (the wheel's own compiled laws, not this checkout's)
    # The Franka's C++ loop is in the wheel (built where pylibfranka is), and loads the wheel's
    # libfranka from wherever pylibfranka is installed (here: not beside it)
    if sys.version_info < (3, 13):
        loop = subprocess.run([py, "-c", "from kdhd_drake.app.franka import franka_loop_module as f; m = f(); "
                               "print(m.__file__, m.LIBFRANKA_HEADERS, m.limit_rate([5.0] * 7, [0.0] * 7)[0])"],
                              capture_output=True, text=True, cwd=outside)
        assert loop.returncode == 0 and loop.stdout.split()[0].startswith(str(env_dir)), loop.stdout + loop.stderr
        assert loop.stdout.split()[1:] == ["0.21.2", "0.9999990000000001"], loop.stdout
    exe = env_dir / "bin" / "kdhd-drake"
    run = subprocess.run([exe, "run", "b.yaml", "--out", "out"], capture_output=True, text=True, cwd=outside)
    assert run.returncode == 0, run.stderr  # (controller.implementation: compiled, the default)
    m = json.loads((outside / "out" / "metrics.json").read_text())
    # Case B's KDHDc steady state is K^-1 F = (100/2e4, 100/2e4, 100/1e3) m, from the installed model.
    assert m["final_displacement_mm"] == pytest.approx([5.0, 5.0, 100.0], rel=1e-3)
