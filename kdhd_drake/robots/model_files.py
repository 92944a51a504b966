"""Where the robot models are: the ``kdhd_drake.models`` package, which setuptools maps onto the
repository's top-level ``models/`` folder (so an installed wheel carries the ``.sdf`` files); and
what the SDF writers of the models share."""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path

from ..core.errors import ConfigError


def models_dir() -> Path:
    """The folder of the installed models (``models/`` of the repository in an editable install)."""
    return Path(str(files("kdhd_drake.models")))


def model_file(name: str, parameter: str = "robot.model") -> Path:
    """``name`` as an existing model file: absolute, relative to the working folder, or in the
    package's models; else a ConfigError naming ``parameter``."""
    p = Path(name)
    if not p.is_absolute() and not p.exists():
        p = models_dir() / name
    if not p.is_file():
        shipped = ", ".join(sorted(f.name for f in models_dir().iterdir() if f.suffix in (".sdf", ".urdf")))
        raise ConfigError(parameter, name, f"an existing model file: not found as given (from {Path.cwd()}) nor in the "
                                           f"package's models/ folder; SDFormat (.sdf) and URDF (.urdf) are both accepted, "
                                           f"and the package ships {shipped}")
    return p


def sdf_visual(name, pose, geometry, rgba) -> str:
    """An SDFormat ``<visual>`` element: ``pose``, ``geometry`` (inner SDF) and ``rgba`` as text."""
    return (f"<visual name='{name}'><pose>{pose}</pose><geometry>{geometry}</geometry>"
            f"<material><diffuse>{rgba}</diffuse></material></visual>")
