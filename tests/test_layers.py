"""The layers stay apart: the interval analysis knows nothing of how a model was obtained."""

import ast
from pathlib import Path

import intervalsysid

PACKAGE = Path(intervalsysid.__file__).parent
ALLOWED_IN_INTERVAL = {
    "intervalsysid.interval",
    "intervalsysid.errors",
    "intervalsysid.jsonutil",
    "intervalsysid.files",  # imported by jsonutil
}


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    out: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:  # relative: resolve against the package
                base = ".".join(
                    path.relative_to(PACKAGE.parent).with_suffix("").parts[: -node.level]
                )
                out.add(f"{base}.{node.module}" if node.module else base)
            elif node.module:
                out.add(node.module)
    return out


def test_interval_imports_nothing_from_the_identification_code():
    paths = sorted((PACKAGE / "interval").rglob("*.py"))
    assert PACKAGE / "interval" / "stability" / "__init__.py" in paths  # subpackages too
    for path in paths:
        where = path.relative_to(PACKAGE)
        for name in _imports(path):
            if name.startswith("intervalsysid"):
                assert any(name == a or name.startswith(a + ".") for a in ALLOWED_IN_INTERVAL), (
                    f"{where} imports {name}"
                )
            else:
                root = name.split(".")[0]
                assert root in {
                    "numpy",
                    "scipy",
                    "matplotlib",
                    "control",
                    "threadpoolctl",  # a declared dependency: one BLAS thread for small problems
                    "__future__",
                    "math",
                    "json",
                    "dataclasses",
                    "typing",
                    "pathlib",
                    "collections",
                    "itertools",
                    "functools",
                    "warnings",
                    # the notebook tables (_display) and python-control's recognition (interop)
                    "html",
                    "re",
                    "sys",
                }, f"{where} imports {name}"


def test_numerical_kernels_do_not_import_the_command_line():
    for path in sorted(PACKAGE.rglob("*.py")):
        if path.name in ("cli.py", "__main__.py"):
            continue
        for name in _imports(path):
            assert not name.endswith(".cli") and "click" not in name, f"{path} imports {name}"


# ---------------------------------------------------------------------------- import cycles
def _module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _import_edges(tree: ast.Module, name: str, is_package: bool, modules: set[str]) -> set[str]:
    """Modules of ``modules`` that module ``name`` imports anywhere (functions included).

    ``import a.b`` and ``from a.b import x`` are edges to ``a.b`` (for a package: its
    ``__init__``), plus one to ``a.b.x`` when ``x`` is a submodule; relative imports are
    resolved, and ``from . import x`` is an edge to the submodule ``x`` if it is one, else to
    the package.  The body of ``if TYPE_CHECKING:`` is skipped: it never runs, so it cannot
    make a cycle at import time (the package's way to name types of a module that imports
    this one).
    """
    package = name if is_package else name.rpartition(".")[0]
    out: set[str] = set()

    def visit(node: ast.AST) -> None:
        if isinstance(node, ast.If) and _is_type_checking(node.test):
            for child in node.orelse:
                visit(child)
            return
        if isinstance(node, ast.Import):
            out.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                parts = package.split(".")
                base = ".".join(parts[: len(parts) - (node.level - 1)])
                target = f"{base}.{node.module}" if node.module else base
            else:
                target = node.module or ""
            subs = [f"{target}.{alias.name}" for alias in node.names]
            if node.module is None:  # from . import x: the submodule x, else the package
                out.update(sub if sub in modules else target for sub in subs)
            else:
                out.add(target)
                out.update(subs)  # those that are submodules
        for child in ast.iter_child_nodes(node):
            visit(child)

    visit(tree)
    return (out & modules) - {name}


def _import_graph() -> dict[str, set[str]]:
    paths = {_module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}
    modules = set(paths)
    return {
        name: _import_edges(ast.parse(path.read_text()), name, path.name == "__init__.py", modules)
        for name, path in paths.items()
    }


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """One cycle (``[a, b, ..., a]``) per back edge of a depth-first search, each found once."""
    found: dict[tuple[str, ...], list[str]] = {}
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    path: list[str] = []

    def dfs(node: str) -> None:
        state[node] = 1
        path.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                cycle = path[path.index(nxt) :]
                start = cycle.index(min(cycle))
                key = tuple(cycle[start:] + cycle[:start])
                found.setdefault(key, [*key, key[0]])
            elif nxt not in state:
                dfs(nxt)
        path.pop()
        state[node] = 2

    for node in sorted(graph):
        if node not in state:
            dfs(node)
    return list(found.values())


# Cycles known and accepted for now, each with the reason (none today).
KNOWN_CYCLES: set[tuple[str, ...]] = set()


def test_import_edges_and_cycles_are_found():
    source = """
from typing import TYPE_CHECKING
from . import b, VERSION
from .. import errors
from p import q
import p.s as s
if TYPE_CHECKING:
    from p.t import T
def f():
    from .c import g
"""
    modules = {"p", "p.x", "p.x.a", "p.x.b", "p.x.c", "p.errors", "p.q", "p.s", "p.t"}
    edges = _import_edges(ast.parse(source), "p.x.a", False, modules)
    assert edges == {"p.x.b", "p.x", "p.errors", "p", "p.q", "p.s", "p.x.c"}
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c", "a"]]


def test_no_module_of_the_package_imports_itself_back():
    graph = _import_graph()
    # The package __init__s' imports of their submodules are edges too.
    assert "intervalsysid.interval.stability" in graph["intervalsysid.interval"]
    assert "intervalsysid.interval.stability.robust" in graph["intervalsysid.interval.stability"]
    cycles = [c for c in _cycles(graph) if tuple(c[:-1]) not in KNOWN_CYCLES]
    assert not cycles, "import cycles:\n" + "\n".join(" -> ".join(c) for c in cycles)
