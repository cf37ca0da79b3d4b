"""The package's architecture: imports go one way, there is no import cycle, and the layers that
must work without Taichi (config, io, viz, analysis, and scene set-up) import without it.

Layers (a package may import only from the packages listed for it, and from itself):

    app -> scenes, viz -> io, analysis, reference -> config, sph -> backend -> errors
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[1] / "laserdrop"

ALLOWED = {
    "errors": set(),
    "backend": {"errors"},
    "config": {"errors"},
    "sph": {"errors", "backend"},
    "reference": {"errors", "sph"},
    "analysis": {"errors", "sph"},
    "io": {"errors", "config"},
    "viz": {"errors", "config", "io", "analysis"},
    "scenes": {"errors", "config", "sph", "reference", "analysis"},
    "app": {"errors", "backend", "config", "sph", "reference", "analysis", "io", "viz", "scenes"},
}
TOP = {"__init__", "__main__"}  # the package's own entry files may import anything


def _module(path: Path) -> str:
    rel = path.relative_to(PKG.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _imports(path: Path) -> set[str]:
    """Every laserdrop module ``path`` imports, at module level or inside functions."""
    mod = _module(path)
    pkg = mod if path.name == "__init__.py" else mod.rsplit(".", 1)[0]
    out = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names if a.name.split(".")[0] == "laserdrop"}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg.split(".")
                base = base[: len(base) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.split(".")[0] != "laserdrop":
                continue
            for a in node.names:  # ``from . import x`` imports the module x
                sub = f"{target}.{a.name}"
                out.add(sub if (PKG.parent / Path(*sub.split("."))).with_suffix(".py").exists()
                        or (PKG.parent / Path(*sub.split("."))).is_dir() else target)
    return out


MODULES = {_module(p): p for p in sorted(PKG.rglob("*.py"))}
GRAPH = {m: {t for t in _imports(p) if t in MODULES and t != m} for m, p in MODULES.items()}


def _layer(mod: str) -> str:
    parts = mod.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


def test_imports_follow_the_layer_order():
    bad = []
    for mod, targets in GRAPH.items():
        layer = _layer(mod)
        if layer in TOP:
            continue
        for t in targets:
            tl = _layer(t)
            if tl == layer or (tl == "__init__" and t == "laserdrop"):
                continue
            if tl not in ALLOWED[layer]:
                bad.append(f"{mod} -> {t}")
    assert not bad, "imports against the layer order:\n" + "\n".join(sorted(bad))


def test_every_package_has_a_layer():
    assert {_layer(m) for m in MODULES} - TOP == set(ALLOWED)


def test_no_import_cycle():
    state: dict[str, int] = {}
    stack: list[str] = []
    cycles = []

    def visit(m: str) -> None:
        state[m] = 1
        stack.append(m)
        for t in sorted(GRAPH[m]):
            if t == "laserdrop" or _layer(t) in TOP:
                continue
            if state.get(t) == 1:
                cycles.append(" -> ".join(stack[stack.index(t):] + [t]))
            elif t not in state:
                visit(t)
        stack.pop()
        state[m] = 2

    for m in sorted(GRAPH):
        if m not in state:
            visit(m)
    assert not cycles, "import cycles:\n" + "\n".join(cycles)


def test_the_walk_sees_imports():
    """The checks above are only as good as the import walk: it must find known edges."""
    assert "laserdrop.sph.eos" in GRAPH["laserdrop.reference.tait_riemann"]
    assert "laserdrop.io.atomic" in GRAPH["laserdrop.io.vtk"]
    assert "laserdrop.app.runner" in GRAPH["laserdrop.app.cli"]  # a lazy import inside a function


def test_no_module_is_too_long():
    long = {m: n for m, p in MODULES.items() if (n := len(p.read_text(encoding="utf-8").splitlines())) > 420}
    assert not long, f"modules over ~400 lines (split them): {long}"


@pytest.mark.parametrize("mods", ["laserdrop.config, laserdrop.io, laserdrop.viz, laserdrop.analysis",
                                  "laserdrop.config.load, laserdrop.io.vtk, laserdrop.io.checkpoint, "
                                  "laserdrop.io.export, laserdrop.viz.slice, laserdrop.viz.view3d, "
                                  "laserdrop.viz.rerender, laserdrop.analysis.probes, laserdrop.analysis.cavitation, "
                                  "laserdrop.scenes, laserdrop.reference.tait_riemann"])
def test_layers_import_without_taichi(mods):
    code = f"import sys; import {mods}; print('taichi' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "False"
