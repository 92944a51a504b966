"""The layers: core never loads pydrake, and no module imports a layer above its own."""

import ast
import subprocess
import sys
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[2] / "kdhd_drake"
LAYERS = ["core", "systems", "robots", "scenario", "app"]  # each may import only those before it


def test_importing_core_loads_no_pydrake():
    code = ("import sys, pkgutil, importlib, kdhd_drake.core as core\n"
            "for m in pkgutil.iter_modules(core.__path__): importlib.import_module('kdhd_drake.core.' + m.name)\n"
            "print(sorted(n for n in sys.modules if n == 'pydrake' or n.startswith('pydrake.')))\n"
            "print(len([n for n in sys.modules if n.startswith('kdhd_drake.core.')]))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split("\n")
    assert out[0] == "[]", f"core loaded {out[0]}"
    assert int(out[1]) >= 7  # the modules really were imported


def _imports(path: Path):
    """(line, imported kdhd_drake layer or 'pydrake') of every import in a module."""
    tree = ast.parse(path.read_text())
    rel = path.relative_to(PACKAGE).parts
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level:  # relative: resolve against the module's package
                base = list(rel[:-1])[: len(rel) - node.level]
                target = base + (node.module.split(".") if node.module else [])
                names = [target + [a.name] for a in node.names] if not node.module else [target]
            else:
                names = [node.module.split(".")]
                if names[0][0] == "kdhd_drake":
                    names = [names[0][1:]]
            for n in names:
                yield node.lineno, ("pydrake" if n and n[0] == "pydrake" else (n[0] if n else ""))
        elif isinstance(node, ast.Import):
            for a in node.names:
                parts = a.name.split(".")
                yield node.lineno, "pydrake" if parts[0] == "pydrake" else (parts[1] if parts[0] == "kdhd_drake" and len(parts) > 1 else "")


@pytest.mark.parametrize("layer", LAYERS)
def test_no_import_points_up_a_layer(layer):
    allowed = set(LAYERS[:LAYERS.index(layer) + 1])
    files = sorted((PACKAGE / layer).rglob("*.py"))  # (every subpackage too: app/bus)
    assert files
    bad = []
    for f in files:
        for line, target in _imports(f):
            if target in LAYERS and target not in allowed:
                bad.append(f"{f.relative_to(PACKAGE)}:{line} imports {target}")
            if layer == "core" and target == "pydrake":
                bad.append(f"{f.relative_to(PACKAGE)}:{line} imports pydrake")
    assert not bad, bad
