"""What the distributions carry, checked from the source tree (fast; .ci/check_dist builds
and installs them for real)."""

from __future__ import annotations

import ast
import fnmatch
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "src" / "intervalsysid"
PROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())


def test_one_version_source() -> None:
    project = PROJECT["project"]
    assert "version" not in project and "version" in project["dynamic"]
    attr = PROJECT["tool"]["setuptools"]["dynamic"]["version"]["attr"]
    assert attr == "intervalsysid.__version__"
    # setuptools reads it from the source without importing: it must stay a literal
    tree = ast.parse((PACKAGE / "__init__.py").read_text())
    literal = [
        n.value.value
        for n in tree.body
        if isinstance(n, ast.Assign)
        and [t.id for t in n.targets if isinstance(t, ast.Name)] == ["__version__"]
        and isinstance(n.value, ast.Constant)
    ]
    assert len(literal) == 1 and literal[0].count(".") >= 2


def test_every_data_file_of_the_package_is_package_data() -> None:
    patterns = PROJECT["tool"]["setuptools"]["package-data"]["intervalsysid"]
    data = [
        p.relative_to(PACKAGE).as_posix()
        for p in PACKAGE.rglob("*")
        if p.is_file() and p.suffix not in (".py", ".pyc") and "__pycache__" not in p.parts
    ]
    assert any(d.startswith("schemas/") for d in data)
    missing = [d for d in data if not any(fnmatch.fnmatchcase(d, pat) for pat in patterns)]
    assert not missing, f"not in [tool.setuptools.package-data]: {missing}"


def test_the_sdist_carries_the_changelog_and_the_metadata_is_complete() -> None:
    assert (ROOT / "CHANGELOG.md").read_text().startswith("# Changelog")
    assert "include CHANGELOG.md" in (ROOT / "MANIFEST.in").read_text().splitlines()
    project = PROJECT["project"]
    assert set(project["urls"]) >= {"Homepage", "Documentation", "Changelog", "Issues"}
    assert project["keywords"] and project["classifiers"]
    assert PROJECT["build-system"]["requires"] == ["setuptools>=77"]  # license expression
    names = {d.split(">")[0].split("=")[0].strip() for d in project["dependencies"]}
    assert {"matplotlib", "tomli-w", "pyuff"} <= names
