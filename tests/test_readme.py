"""The README's examples run as written, on the files a fresh clone has.

Every fenced block of README.md is taken in document order: the shell blocks' commands go
through the command line in-process (``intervalsysid.cli.main``), the Python blocks are
executed, all in one temporary working directory, so that a later example may read what an
earlier one wrote (the Mini-Mast demo's ``minimast-run/data.csv``, say).  The directory
links ``src`` and ``docs`` to the repository's, because the README's commands are run from
the root of a clone and name the records the package ships
(``src/intervalsysid/examples/data/``) and the example family files (``docs/examples/``).
"""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest

from intervalsysid.cli import main

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"

SHELL = {"", "bash", "sh", "shell", "console"}
PYTHON = {"python", "py"}
FENCE = re.compile(r"^```([\w-]*)[ \t]*\n(.*?)^```[ \t]*$", re.MULTILINE | re.DOTALL)
PLACEHOLDER = re.compile(r"<[A-Za-z_][\w .-]*>")
TEST_COMMAND = "pip install -e '.[test]' && python -m pytest"


def _blocks() -> list[tuple[str, str]]:
    """``(language, text)`` of every fenced block, in document order."""
    return [(m.group(1).lower(), m.group(2)) for m in FENCE.finditer(README.read_text())]


def _shell_lines(text: str) -> list[str]:
    """The command lines of a shell block: continuations joined, prompts and comments off."""
    text = re.sub(r"\\\n[ \t]*", " ", text)
    out = []
    for line in text.splitlines():
        line = line.strip().removeprefix("$ ")
        if line and not line.startswith("#"):
            out.append(line)
    return out


def _cli_args(part: str) -> list[str] | None:
    """The arguments of an ``intervalsysid ...`` command; None for a line not to run here.

    Skipped, and only these: ``pip install ...`` (the test runs in the installed
    environment already) and ``python -m pytest`` (it would run the suite from inside
    itself).  Any other command is an error, so that the README cannot gain an example
    this test silently leaves out.
    """
    words = shlex.split(part)
    if words[:2] == ["pip", "install"] or words[:3] == ["python", "-m", "pytest"]:
        return None
    if words[:1] == ["intervalsysid"]:
        return words[1:]
    if words[:3] == ["python", "-m", "intervalsysid"]:
        return words[3:]
    raise AssertionError(f"README command this test does not know how to run: {part!r}")


def _steps() -> list[tuple[str, object]]:
    """``("cli", args)`` and ``("python", code)`` in the README's order."""
    steps: list[tuple[str, object]] = []
    for lang, text in _blocks():
        if lang in PYTHON:
            steps.append(("python", text))
        elif lang in SHELL:
            for line in _shell_lines(text):
                for part in line.split("&&"):
                    args = _cli_args(part.strip())
                    if args is not None:
                        steps.append(("cli", args))
    return steps


def _out_dir(args: list[str]) -> str:
    for i, a in enumerate(args):
        if a == "--out" and i + 1 < len(args):
            return args[i + 1]
        if a.startswith("--out="):
            return a.removeprefix("--out=")
    raise AssertionError(f"README command without --out: intervalsysid {shlex.join(args)}")


def test_the_readme_has_runnable_blocks_only():
    blocks = _blocks()
    assert blocks, "no fenced code blocks found in README.md"
    for lang, text in blocks:
        assert lang in SHELL | PYTHON, f"fenced block of unknown language {lang!r}"
        assert not PLACEHOLDER.search(text), f"placeholder in a runnable block:\n{text}"
    lines = [line for lang, text in blocks if lang in SHELL for line in _shell_lines(text)]
    assert TEST_COMMAND in lines  # the quick start's test command, verbatim
    quick = [line for line in lines if "demo minimast" in line and line.startswith("pip ")]
    assert quick, "the quick start installs and runs the Mini-Mast demo in one command"
    steps = _steps()
    assert any(kind == "python" for kind, _ in steps)
    assert sum(kind == "cli" for kind, _ in steps) >= 5


@pytest.mark.slow
def test_every_readme_example_runs_as_written(tmp_path, monkeypatch, capsys):
    for name in ("src", "docs"):
        (tmp_path / name).symlink_to(ROOT / name, target_is_directory=True)
    monkeypatch.chdir(tmp_path)
    for i, (kind, step) in enumerate(_steps()):
        if kind == "python":
            code = compile(step, f"README.md, Python block at step {i}", "exec")
            exec(code, {"__name__": "__readme__"})
            continue
        args = list(step)
        shown = f"intervalsysid {shlex.join(args)}"
        code = main(args)
        captured = capsys.readouterr()
        assert code == 0, f"{shown}\nexit status {code}\n{captured.err}"
        out = _out_dir(args)
        assert (tmp_path / out).is_dir(), f"{shown}: no folder {out!r}\n{captured.err}"
