"""The code of docs/python-control.md runs as written, and the results it shows are the ones
it gets: every ``python`` block in page order, in one namespace (a later block uses what an
earlier one made), in a temporary working directory.  A line ``expr  # <repr>`` (or
``# 'text'``) states the value's repr; it is checked."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
FENCE = re.compile(r"^```python[ \t]*\n(.*?)^```[ \t]*$", re.MULTILINE | re.DOTALL)
SHOWN = re.compile(r"^(?P<expr>[^#]+?)\s+# (?P<repr>[<'].*)$")


def _blocks(page: str) -> list[str]:
    return FENCE.findall((ROOT / "docs" / page).read_text())


def _expression(text: str) -> str | None:
    try:
        ast.parse(text, mode="eval")
    except SyntaxError:
        return None
    return text


def _stated(code: str) -> list[tuple[str, str]]:
    """``(expression, stated repr)`` of the lines that show a value: ``expr  # <repr>``, or
    an expression with ``# <repr>`` alone on the next line."""
    out = []
    lines = code.splitlines()
    for k, line in enumerate(lines):
        m = SHOWN.match(line)
        if m is not None and _expression(m.group("expr").strip()):
            out.append((m.group("expr").strip(), m.group("repr").strip()))
        elif line.strip().startswith("# <") and k > 0 and _expression(lines[k - 1].strip()):
            out.append((lines[k - 1].strip(), line.strip()[2:]))
    return out


def test_python_control_page_runs_and_shows_what_it_gets(tmp_path, monkeypatch):
    pytest.importorskip("control")
    import matplotlib

    matplotlib.use("Agg")
    monkeypatch.chdir(tmp_path)
    blocks = _blocks("python-control.md")
    assert len(blocks) >= 5
    namespace: dict = {}
    checked = 0
    for code in blocks:
        exec(compile(code, "docs/python-control.md", "exec"), namespace)
        for expr, stated in _stated(code):
            assert repr(eval(expr, namespace)) == stated, expr
            checked += 1
    assert checked >= 3
    assert (tmp_path / "overlay.png").stat().st_size > 0
    import matplotlib.pyplot as plt

    plt.close("all")
