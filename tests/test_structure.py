"""The package's structure (DESIGN.md "Layout and import direction"), from its source alone.

The import graph is built from the AST of every module of exuflap/: module-level and
function-level (lazy) imports, relative and absolute, and ``importlib.import_module`` with a
constant name. An edge goes to the module named (``from .a import b`` -> ``exuflap.a``, and to
``exuflap.a.b`` when that is a module too); the implicit import of a module's parent packages
is not an edge (it would make every package ``__init__`` that re-exports its modules a circle).
"""
import ast
import sys
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[1] / "exuflap"
MAX_LINES = 600
FILE_MODULES = {"csv", "tempfile", "shutil", "pathlib", "tomllib", "tomli", "tomlkit", "io"}


def _module_name(path: Path) -> str:
    rel = path.relative_to(PKG.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


MODULES = {_module_name(p): p for p in sorted(PKG.rglob("*.py"))}


def _is_package(name):
    return MODULES[name].name == "__init__.py"


def _resolve(current: str, level: int, module: str | None) -> str:
    if level == 0:
        return module or ""
    base = current.split(".") if _is_package(current) else current.split(".")[:-1]
    base = base[:len(base) - (level - 1)]
    return ".".join(base + ([module] if module else []))


def _imports(name: str):
    """(target module, imported name or None, line) of every import in module ``name``."""
    tree = ast.parse(MODULES[name].read_text(), filename=str(MODULES[name]))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                yield a.name, None, node.lineno
        elif isinstance(node, ast.ImportFrom):
            target = _resolve(name, node.level, node.module)
            for a in node.names:
                yield target, a.name, node.lineno
        elif (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and node.func.attr == "import_module"
              and node.args and isinstance(node.args[0], ast.Constant) and isinstance(node.args[0].value, str)):
            yield node.args[0].value, None, node.lineno


def _graph():
    edges = {}
    for name in MODULES:
        out = edges.setdefault(name, set())
        for target, imported, _ in _imports(name):
            if imported is not None and f"{target}.{imported}" in MODULES:
                out.add(f"{target}.{imported}")
            elif target in MODULES:
                out.add(target)
    return edges


def test_import_graph_has_no_cycle():
    edges = _graph()
    state, stack, cycles = {}, [], []

    def visit(n):
        state[n] = 1
        stack.append(n)
        for m in sorted(edges[n]):
            if state.get(m) == 1:
                cycles.append(stack[stack.index(m):] + [m])
            elif m not in state:
                visit(m)
        stack.pop()
        state[n] = 2

    for n in sorted(edges):
        if n not in state:
            visit(n)
    assert not cycles, "import cycles: " + "; ".join(" -> ".join(c) for c in cycles)
    assert sum(len(v) for v in edges.values()) > 60, "the graph must see the package's imports"


def test_no_module_imports_a_private_name_of_another():
    bad = []
    for name in MODULES:
        for target, imported, line in _imports(name):
            if not target.startswith("exuflap") or target == name:
                continue
            parts = target.split(".") + ([imported] if imported else [])
            private = [p for p in parts if p.startswith("_") and not (p.startswith("__") and p.endswith("__"))]
            if private:
                bad.append(f"{name}:{line} imports {'.'.join(parts)}")
    assert not bad, bad


def test_no_module_over_600_lines():
    long = {n: len(p.read_text().splitlines()) for n, p in MODULES.items()}
    assert not {n: k for n, k in long.items() if k > MAX_LINES}, long


def test_kernel_imports_only_numpy_scipy_stdlib_and_itself():
    """exuflap/aero: no exudyn, no config, no file modules, nothing above it; no open()."""
    def in_kernel(n):
        return n == "exuflap.aero" or n.startswith("exuflap.aero.")

    for name, path in MODULES.items():
        if not in_kernel(name):
            continue
        for target, imported, line in _imports(name):
            root = target.split(".")[0]
            assert not target.startswith("exuflap") or in_kernel(target), \
                f"{name}:{line} imports {target} (imports run toward the kernel)"
            assert root not in ("exudyn",) and "config" not in target, f"{name}:{line} imports {target}"
            assert root not in FILE_MODULES, f"{name}:{line} imports {target}: file handling belongs to the edge"
        tree = ast.parse(path.read_text())
        calls = {n.func.id for n in ast.walk(tree) if isinstance(n, ast.Call) and isinstance(n.func, ast.Name)}
        assert "open" not in calls, f"{name} opens files"


def test_config_imports_nothing_of_the_rig_and_nothing_imports_the_cli():
    """config knows the kernel's model names (aero.params, toward the kernel) and nothing of the
    rig or the layers above it; the CLI is a leaf."""
    # config's own parts (its cross-field rules, the planform table's file and geometry) import
    # no more than config may
    parts = ("exuflap.config_checks", "exuflap.config_wing", "exuflap.planform_file", "exuflap.planform")
    for name in ("exuflap.config",) + parts:
        for target, _, line in _imports(name):
            if target.startswith("exuflap."):
                assert target in ("exuflap.errors", "exuflap.aero.params") + parts, f"{name}:{line} imports {target}"
    edges = _graph()
    users = [n for n, out in edges.items() if "exuflap.cli" in out and n != "exuflap.__main__"]
    assert not users, f"only __main__ (and the console script) may import the CLI: {users}"


def test_plots_import_nothing_above_them():
    for target, _, line in _imports("exuflap.plots"):
        assert not target.startswith("exuflap"), f"plots:{line} imports {target}"


def test_the_graph_sees_lazy_and_relative_imports():
    """The builder itself: a lazy relative import inside a function is an edge, so is a constant
    importlib.import_module name (checked on modules that have them)."""
    edges = _graph()
    assert "exuflap.simulate" in edges["exuflap.api"], "api imports simulate inside run()"
    assert "exuflap.rig.wings.base" in edges["exuflap.rig.wings.rigid"], "relative import"
    assert "exuflap.rig.wings.registry" in edges["exuflap.rig.wings"], "package __init__ re-export"


def test_import_exuflap_is_cheap_and_the_commands_are_functions():
    """``import exuflap`` loads neither numpy nor Exudyn (the heavy parts load on first use),
    and exuflap.run / sweep / info / identify / compare / plot are plain functions."""
    import subprocess

    code = ("import sys, types, exuflap; "
            "assert all(isinstance(getattr(exuflap, n), types.FunctionType) for n in "
            "('run', 'sweep', 'info', 'identify', 'compare', 'plot')); "
            "print(sorted(m for m in ('numpy', 'exudyn', 'scipy', 'matplotlib') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], cwd=PKG.parent, capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]", out.stdout


@pytest.mark.parametrize("name", sorted(n for n in MODULES if n.startswith("exuflap")))
def test_every_module_imports(name):
    import importlib

    importlib.import_module(name if not name.endswith("__main__") else "exuflap.cli")
