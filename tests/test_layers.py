"""The package's layers (issue 17, part A), read from the source with ``ast``.

``aeotts_mj`` is six layers, bottom up, and the command line on top::

    core < laws < control < engines < loop < apps < cli

* **Imports point down.** A module imports only modules of its own layer or of the layers
  below it; counting every import, the ones inside functions too.
* **No import cycle**, inside a layer either.
* **The two engines are independent.** The analytic engine (``engines/analytic.py``)
  reaches none of the MuJoCo engine's modules (``engines/model.py``, ``plant.py``,
  ``callbacks.py``) through any chain of imports, and the MuJoCo engine does not import
  the analytic one; nor does the analytic run reach the MuJoCo engine.
* **No MuJoCo on the analytic path.** Importing the analytic engine, its run above it
  (``engines/physics.py``, ``loop/period.py``, ``loop/analytic.py``), or any module of
  core, laws or control, leaves ``mujoco`` out of ``sys.modules`` (checked in a fresh
  interpreter: the interpreter's own state, not the source).
* **No function-local imports of the package's own modules outside ``cli.py``** (the
  command line imports each command's modules when that command runs). Heavy third-party
  libraries may be imported late (``core/lazy.py``).
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[1] / "aeotts_mj"

LAYERS = ("core", "laws", "control", "engines", "loop", "apps")
"""The layers, bottom up: a module of ``LAYERS[i]`` imports only from ``LAYERS[:i + 1]``."""

MUJOCO_ENGINE = ("aeotts_mj.engines.model", "aeotts_mj.engines.plant", "aeotts_mj.engines.callbacks",
                 "aeotts_mj.engines.mujoco_physics")
ANALYTIC_ENGINE = "aeotts_mj.engines.analytic"
ANALYTIC_RUN = ("aeotts_mj.engines.physics", "aeotts_mj.loop.period", "aeotts_mj.loop.analytic")
"""The analytic engine's run above it: the engine interface, the loop both engines share and
the analytic builder; like the engine, none of them may reach MuJoCo."""


def _module_name(path: Path) -> str:
    rel = path.relative_to(PKG.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


MODULES = {_module_name(p): p for p in sorted(PKG.rglob("*.py"))}
"""Every module and package of ``aeotts_mj``, by dotted name."""


def layer_of(module: str) -> int:
    """The layer index of a module (``len(LAYERS)`` for the top: ``cli``, ``__main__``, the package)."""
    parts = module.split(".")
    return LAYERS.index(parts[1]) if len(parts) > 1 and parts[1] in LAYERS else len(LAYERS)


def _resolve(name: str) -> str | None:
    """The package module a dotted name refers to (the longest prefix that is one)."""
    parts = name.split(".")
    while parts:
        cand = ".".join(parts)
        if cand in MODULES:
            return cand
        parts.pop()
    return None


def _targets(node: ast.AST, here: str) -> list[str]:
    """The package modules one import statement names."""
    names: list[str] = []
    if isinstance(node, ast.ImportFrom):
        if node.level:
            base = here.split(".")
            if not MODULES[here].name == "__init__.py":
                base = base[:-1]
            base = base[:len(base) - node.level + 1]
            mod = ".".join(base + ([node.module] if node.module else []))
        else:
            mod = node.module or ""
        if mod.split(".")[0] != "aeotts_mj":
            return []
        names = [f"{mod}.{a.name}" if f"{mod}.{a.name}" in MODULES else mod for a in node.names]
    elif isinstance(node, ast.Import):
        names = [a.name for a in node.names if a.name.split(".")[0] == "aeotts_mj"]
    out = []
    for n in names:
        r = _resolve(n)
        # importing a subpackage's module also runs the subpackage's __init__: not an edge
        # of interest (they import nothing), so only the module itself is counted
        if r is not None:
            out.append(r)
    return out


def _imports() -> tuple[dict[str, set[str]], set[tuple[str, str]]]:
    """Every module's imported package modules, and the (module, target) pairs of imports
    inside functions."""
    edges: dict[str, set[str]] = {m: set() for m in MODULES}
    local: set[tuple[str, str]] = set()
    for m, path in MODULES.items():
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            edges[m].update(_targets(node, m))
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                for sub in ast.walk(node):
                    local.update((m, t) for t in _targets(sub, m))
        edges[m].discard(m)
    return edges, local


def _cycle(edges: dict[str, set[str]]) -> list[str] | None:
    """One import cycle as a list of modules, or None (depth-first search)."""
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(v: str) -> list[str] | None:
        state[v] = 1
        stack.append(v)
        for w in sorted(edges[v]):
            if state.get(w) == 1:
                return stack[stack.index(w):] + [w]
            if w not in state:
                found = visit(w)
                if found:
                    return found
        stack.pop()
        state[v] = 2
        return None

    for v in sorted(edges):
        if v not in state:
            found = visit(v)
            if found:
                return found
    return None


def _reach(edges: dict[str, set[str]], start: str) -> set[str]:
    seen, todo = set(), [start]
    while todo:
        for t in edges[todo.pop()] - seen:
            seen.add(t)
            todo.append(t)
    return seen


def test_the_parser_sees_known_imports():
    # the checks below are only as good as the parser: imports read by eye
    edges, local = _imports()
    assert "aeotts_mj.core.params" in edges["aeotts_mj.core.presets"]
    assert "aeotts_mj.core.errors" in edges["aeotts_mj.core.params"]
    assert "aeotts_mj.laws.tire" in edges["aeotts_mj.control.controllers"]     # from aeotts_mj.laws import tire
    assert ("aeotts_mj.cli", "aeotts_mj.loop.simulation") in local             # cli's per-command imports
    assert {layer_of(m) for m in MODULES} == set(range(len(LAYERS) + 1))     # every layer has modules


def test_every_module_is_in_a_layer():
    top = sorted(m for m in MODULES if layer_of(m) == len(LAYERS))
    assert top == ["aeotts_mj", "aeotts_mj.__main__", "aeotts_mj.cli"], top


def test_imports_point_down():
    edges, _ = _imports()
    up = sorted((a, b) for a, bs in edges.items() for b in bs if layer_of(b) > layer_of(a))
    assert not up, "imports that point up a layer: " + ", ".join(f"{a} -> {b}" for a, b in up)


def test_no_import_cycles():
    edges, _ = _imports()
    cyc = _cycle(edges)
    assert cyc is None, f"import cycle: {' -> '.join(cyc)}"


def test_no_function_local_imports_of_the_package_outside_cli():
    _, local = _imports()
    extra = sorted(p for p in local if p[0] != "aeotts_mj.cli")
    assert not extra, f"function-local imports of aeotts_mj modules: {extra}; import them at the top"


def test_the_engines_do_not_import_each_other():
    edges, _ = _imports()
    assert not _reach(edges, ANALYTIC_ENGINE) & set(MUJOCO_ENGINE), "the analytic engine reaches MuJoCo's"
    for m in MUJOCO_ENGINE:
        assert ANALYTIC_ENGINE not in _reach(edges, m), f"{m} reaches the analytic engine"
    for m in ANALYTIC_RUN:
        assert m in MODULES, m
        assert not _reach(edges, m) & set(MUJOCO_ENGINE), f"{m} reaches the MuJoCo engine"


def test_no_mujoco_import_below_the_engines():
    # the source: no module of core, laws or control names mujoco at all
    bad = []
    for m, path in MODULES.items():
        if layer_of(m) < LAYERS.index("engines"):
            for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
                if isinstance(node, ast.Import) and any(a.name.split(".")[0] == "mujoco" for a in node.names):
                    bad.append(m)
                elif isinstance(node, ast.ImportFrom) and (node.module or "").split(".")[0] == "mujoco":
                    bad.append(m)
    assert not bad, f"modules below the engines that import mujoco: {sorted(set(bad))}"


@pytest.mark.parametrize("layer", ["core", "laws", "control", "analytic", "analytic-run"])
def test_importing_leaves_mujoco_out(layer):
    mods = ([ANALYTIC_ENGINE] if layer == "analytic" else list(ANALYTIC_RUN) if layer == "analytic-run" else
            sorted(m for m in MODULES if layer_of(m) == LAYERS.index(layer)))
    code = (f"import sys, importlib; [importlib.import_module(m) for m in {mods!r}]; "
            f"print(sorted(m for m in sys.modules if m == 'mujoco' or m.startswith('mujoco.')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         cwd=PKG.parent).stdout.strip()
    assert out == "[]", f"importing {layer} loads {out}"
