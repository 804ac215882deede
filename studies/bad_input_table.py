"""Regenerate the table of docs/bad-input.md from the cases of tests/test_bad_input.py.

Usage: ``python studies/bad_input_table.py`` (rewrites the table in place; the test
``test_the_docs_table_lists_every_case_with_its_message`` checks the two agree).
"""

from __future__ import annotations

import contextlib
import importlib.util
import io
import os
import pathlib
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parents[1]


def main() -> None:
    spec = importlib.util.spec_from_file_location("tbi", ROOT / "tests" / "test_bad_input.py")
    m = importlib.util.module_from_spec(spec)
    sys.modules["tbi"] = m
    spec.loader.exec_module(m)
    from intervalsysid.cli import main as cli

    rows = []
    here = os.getcwd()
    for case in m.CASES:
        d = pathlib.Path(tempfile.mkdtemp())
        os.chdir(d)  # as the test does: "--out ." is the case's own folder
        err = io.StringIO()
        try:
            with m.prepared(case, m.Files(d), d / "out") as args:
                with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
                    code = cli(args)
        finally:
            os.chdir(here)
        msg = err.getvalue().strip().splitlines()[-1]
        env = "".join(f"{k}={v} " for k, v in case.env)
        shown = " ".join(a.replace(str(d) + "/", "").replace(str(d), ".") for a in args)
        msg = msg.replace(str(d) + "/", "").replace(str(d), ".")
        assert code == 2 and case.message in msg, (case.name, msg)
        rows.append(
            f"| {case.name} | `{env}intervalsysid {shown}` | {msg.replace('|', chr(92) + '|')} |"
        )
    doc = (ROOT / "docs" / "bad-input.md").read_text().splitlines()
    head = doc[: doc.index("|---|---|---|") + 1]
    tail = next(i for i, line in enumerate(doc) if line.startswith("Besides these"))
    (ROOT / "docs" / "bad-input.md").write_text("\n".join([*head, *rows, "", *doc[tail:]]) + "\n")
    print(f"{len(rows)} rows")


if __name__ == "__main__":
    main()
