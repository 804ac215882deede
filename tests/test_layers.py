"""The layers stay apart: the interval analysis knows nothing of how a model was obtained."""

import ast
from pathlib import Path

import intervalsysid

PACKAGE = Path(intervalsysid.__file__).parent
ALLOWED_IN_INTERVAL = {"intervalsysid.interval", "intervalsysid.errors", "intervalsysid.jsonutil"}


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
    for path in sorted((PACKAGE / "interval").glob("*.py")):
        for name in _imports(path):
            if name.startswith("intervalsysid"):
                assert any(name == a or name.startswith(a + ".") for a in ALLOWED_IN_INTERVAL), (
                    f"{path.name} imports {name}"
                )
            else:
                root = name.split(".")[0]
                assert root in {
                    "numpy",
                    "scipy",
                    "matplotlib",
                    "control",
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
                }, f"{path.name} imports {name}"


def test_numerical_kernels_do_not_import_the_command_line():
    for path in sorted(PACKAGE.rglob("*.py")):
        if path.name in ("cli.py", "__main__.py"):
            continue
        for name in _imports(path):
            assert not name.endswith(".cli") and "click" not in name, f"{path} imports {name}"
