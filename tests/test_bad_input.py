"""Every bad input of docs/bad-input.md: exit status 2, one line naming problem and fix.

The table in ``docs/bad-input.md`` lists the same cases with the same messages; a test
below keeps the two in step.  Each case also runs with ``--debug``, which must show the
traceback, and must leave no output folder behind.
"""

from __future__ import annotations

import json
import os
import re
from collections.abc import Callable, Iterator
from contextlib import ExitStack, contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from intervalsysid.data import IOData, write_csv
from intervalsysid.examples import minimast
from intervalsysid.outputs import claim_output_dir
from intervalsysid.simulate import simulate

DOC = Path(__file__).resolve().parents[1] / "docs" / "bad-input.md"


class Files:
    """Input files built on demand in one temporary folder."""

    def __init__(self, root: Path) -> None:
        self.root = root

    def text(self, name: str, content: str) -> Path:
        p = self.root / name
        p.write_text(content)
        return p

    def raw(self, name: str, content: bytes) -> Path:
        p = self.root / name
        p.write_bytes(content)
        return p

    def table(
        self,
        name: str,
        n: int = 100,
        bad_row: int | None = None,
        bad: str = "nan",
        u: Callable[[int], float] = lambda k: (-1.0) ** k,
        t: Callable[[int], float] = lambda k: k * 0.02,
    ) -> Path:
        lines = ["t,u,y"]
        for k in range(n):
            y = bad if k == bad_row else str(k % 5)
            lines.append(f"{t(k):.4f},{u(k)},{y}")
        return self.text(name, "\n".join(lines))

    def minimast(self, name: str = "mm.csv", scale: float = 1.0, clean: bool = False) -> Path:
        p = self.root / name
        p.parent.mkdir(exist_ok=True)
        if not p.exists():
            rec = minimast.generate(
                seed=1,
                process_noise_std=0 if clean else 1e-5,
                measurement_noise_std=0 if clean else 1e-8,
            )
            if scale == 1.0:
                write_csv(p, rec.data)
            else:  # beyond what IOData accepts: write the table directly
                t = np.arange(rec.data.samples) * 0.02
                table = np.column_stack([t, rec.data.u, scale * rec.data.y])
                np.savetxt(p, table, delimiter=",", fmt="%.17g", header="t,u,y", comments="")
        return p

    def multisine(self) -> Path:
        # energy on bins 3, 8, 13, ... of a 512-sample record only
        p = self.root / "multisine.csv"
        N = 512
        k = np.arange(N)
        bins = np.arange(3, 200, 5)
        u = np.sum(np.cos(2 * np.pi * np.outer(bins, k) / N), axis=0)
        s = minimast.actual_system()
        y = simulate(s.A, s.B, s.C, s.D, u) + 1e-9 * np.random.default_rng(0).standard_normal(
            (N, 1)
        )
        write_csv(p, IOData(u=u, y=y, dt=0.02))
        return p

    def uff(self, name: str, *records: tuple[str, int, float]) -> Path:
        """A UFF file of data-set 58 time records ``(ID line 1, samples, dt)``, by pyuff."""
        import pyuff

        p = self.root / name
        rng = np.random.default_rng(2)
        sets = [
            pyuff.prepare_58(
                binary=0,
                id1=rid,
                func_type=1,
                rsp_node=k + 1,
                rsp_dir=3,
                ref_node=1,
                ref_dir=3,
                data=rng.standard_normal(n),
                x=np.arange(n) * dt,
                abscissa_spacing=1,
                abscissa_spec_data_type=17,
                ordinate_spec_data_type=12,
                orddenom_spec_data_type=13,
            )
            for k, (rid, n, dt) in enumerate(records)
        ]
        pyuff.UFF(str(p)).write_sets(sets, mode="add")
        return p

    def npz(self, name: str, **arrays: np.ndarray) -> Path:
        p = self.root / name
        np.savez(p, **arrays)
        return p

    def json(self, name: str, obj: object) -> Path:
        return self.text(name, json.dumps(obj))

    def folder(self, name: str, **files: str) -> Path:
        p = self.root / name
        p.mkdir(exist_ok=True)
        for fname, text in files.items():
            (p / fname).write_text(text)
        return p

    def fifo(self, name: str) -> Path:
        p = self.root / name
        if not p.exists():
            os.mkfifo(p)
        return p

    def link(self, name: str, to: str) -> Path:
        p = self.root / name
        if not p.is_symlink():
            p.symlink_to(self.root / to)
        return p

    def npz_declaring(self, name: str, shape: tuple[int, ...]) -> Path:
        """An .npz whose member declares ``shape`` but holds 8 bytes of data."""
        import io
        import zipfile

        buf = io.BytesIO()
        np.lib.format.write_array_header_1_0(
            buf, {"descr": "<f8", "fortran_order": False, "shape": shape}
        )
        p = self.root / name
        with zipfile.ZipFile(p, "w", compression=zipfile.ZIP_DEFLATED) as zf:
            zf.writestr("u.npy", buf.getvalue() + b"\0" * 8)
            zf.writestr("y.npy", buf.getvalue() + b"\0" * 8)
        return p

    def mat(self, name: str, **variables: object) -> Path:
        from scipy import io as sio

        p = self.root / name
        sio.savemat(p, variables)
        return p


GOOD_FAMILY = {
    "domain": "z",
    "dt": 0.1,
    "numerator": [1.0],
    "denominator": {"nominal": [1.0, -0.5], "basis": [[0.0, 1.0]], "lower": [-0.1], "upper": [0.1]},
}


@dataclass(frozen=True)
class Case:
    name: str
    args: Callable[[Files], list]
    message: str
    env: tuple[tuple[str, str], ...] = ()


RNG = np.random.default_rng(0)
U1 = np.random.default_rng(1).standard_normal((600, 1))

CASES = [
    # --- files and columns
    Case(
        "missing file",
        lambda f: ["identify", f.root / "none.csv", "--order", "2"],
        "does not exist",
    ),
    Case(
        "unreadable file",
        lambda f: ["identify", f.raw("bin.csv", b"\x00\x01\xff\xfe"), "--order", "2"],
        "is not a text file",
    ),
    Case(
        "directory instead of a file",
        lambda f: ["identify", f.root, "--order", "2"],
        "is a directory",
    ),
    Case("empty file", lambda f: ["identify", f.text("e.csv", ""), "--order", "2"], "is empty"),
    Case(
        "UFF record name not in the file",
        lambda f: [
            "identify",
            f.uff("lab.uff", ("force", 200, 0.01), ("acc", 200, 0.01)),
            "--input",
            "force",
            "--output",
            "accel",
            "--order",
            "2",
        ],
        "no record named 'accel' in 'lab.uff' for the output",
    ),
    Case(
        "UFF records of different rates",
        lambda f: [
            "identify",
            f.uff("rates.uff", ("force", 200, 0.01), ("acc", 200, 0.005)),
            "--input",
            "force",
            "--output",
            "acc",
            "--order",
            "2",
        ],
        "have different sampling periods",
    ),
    Case(
        "UFF records of different lengths",
        lambda f: [
            "identify",
            f.uff("lengths.uff", ("force", 200, 0.01), ("acc", 180, 0.01)),
            "--input",
            "1",
            "--output",
            "2",
            "--order",
            "2",
        ],
        "have different lengths (1 'force': 200, 2 'acc': 180 samples)",
    ),
    Case(
        "header only",
        lambda f: ["identify", f.text("h.csv", "t,u,y\n"), "--order", "2"],
        "has a header but no data rows",
    ),
    Case(
        "no header",
        lambda f: ["identify", f.text("n.csv", "1,2,3\n4,5,6\n"), "--order", "2"],
        "has no header row",
    ),
    Case(
        "unknown column",
        lambda f: ["identify", f.minimast(), "--order", "6", "--input", "force"],
        "no column 'force'",
    ),
    Case(
        "unknown variable",
        lambda f: ["identify", f.npz("v.npz", arm=np.ones((9, 2))), "--order", "2", "--dt", "1"],
        "no variable 'u'",
    ),
    Case(
        "non-numeric cell",
        lambda f: ["identify", f.table("x.csv", bad_row=9, bad="1.2.3"), "--order", "2"],
        "non-numeric cell '1.2.3'",
    ),
    Case(
        "NaN",
        lambda f: ["identify", f.table("nan.csv", bad_row=7, bad="nan"), "--order", "2"],
        "non-finite value",
    ),
    Case(
        "Inf",
        lambda f: ["identify", f.table("inf.csv", bad_row=7, bad="inf"), "--order", "2"],
        "non-finite value",
    ),
    Case(
        "single sample",
        lambda f: ["identify", f.table("one.csv", n=1), "--order", "2"],
        "the record has 1 sample(s)",
    ),
    Case(
        "mismatched lengths",
        lambda f: _identify_archive(f.npz("l.npz", u=RNG.standard_normal(100), y=np.zeros(90))),
        "different lengths",
    ),
    Case(
        "non-uniform time",
        lambda f: [
            "identify",
            f.table("nu.csv", t=lambda k: k * 0.02 + (0.005 if k == 50 else 0.0)),
            "--order",
            "2",
        ],
        "are not uniform",
    ),
    Case(
        "non-increasing time",
        lambda f: [
            "identify",
            f.table("ni.csv", t=lambda k: (38 if k == 40 else k) * 0.02),
            "--order",
            "2",
        ],
        "does not increase",
    ),
    Case(
        "dt zero",
        lambda f: [
            "identify",
            f.npz("z.npz", u=RNG.standard_normal(100), y=RNG.standard_normal(100)),
            "--order",
            "2",
            "--dt",
            "0",
        ],
        "must be positive",
    ),
    Case(
        "dt negative",
        lambda f: [
            "identify",
            f.npz("z2.npz", u=RNG.standard_normal(100), y=RNG.standard_normal(100)),
            "--order",
            "2",
            "--dt",
            "-0.1",
        ],
        "must be positive",
    ),
    Case(
        "dt disagreeing with the time column",
        lambda f: ["identify", f.minimast(), "--order", "6", "--dt", "0.01"],
        "disagrees",
    ),
    Case(
        "all-zero input",
        lambda f: ["identify", f.table("zu.csv", u=lambda k: 0.0), "--order", "2"],
        "is zero everywhere",
    ),
    Case(
        "constant input",
        lambda f: ["identify", f.table("cu.csv", u=lambda k: 3.0), "--order", "2"],
        "is constant",
    ),
    # --- model settings
    Case("order zero", lambda f: ["identify", f.minimast(), "--order", "0"], "integer >= 1"),
    Case("order negative", lambda f: ["identify", f.minimast(), "--order", "-2"], "integer >= 1"),
    Case(
        "order above what the data support",
        lambda f: ["identify", f.minimast(clean=True), "--order", "9"],
        "above what the data support",
    ),
    Case(
        "order above what the observer supports",
        lambda f: ["identify", f.minimast(), "--order", "8", "--observer-order", "3"],
        "raise --observer-order",
    ),
    Case(
        "observer order too large",
        lambda f: ["identify", f.minimast(), "--order", "6", "--observer-order", "900"],
        "are too few",
    ),
    Case(
        "too few samples for the order",
        lambda f: ["identify", f.table("s.csv", n=30), "--order", "6"],
        "are too few",
    ),
    Case(
        "numerator degree out of range",
        lambda f: ["identify", f.minimast(), "--order", "6", "--num-degree", "3"],
        "must be the order 6",
    ),
    # --- parametric uncertainty
    Case(
        "range beyond Nyquist",
        lambda f: ["run", f.minimast(), "--order", "6", "--ranges", "20:30"],
        "is outside (0, 25]",
    ),
    Case(
        "inverted range",
        lambda f: ["run", f.minimast(), "--order", "6", "--ranges", "1.0:0.6"],
        "is inverted",
    ),
    Case(
        "unreadable range",
        lambda f: ["run", f.minimast(), "--order", "6", "--ranges", "0.6-1.0"],
        "write LO:HI",
    ),
    Case(
        "input with no energy in the chosen range",
        lambda f: ["run", f.multisine(), "--order", "6", "--ranges", "0.38:0.70"],
        "the input has no energy in range",
    ),
    Case(
        "range with no point above the bound",
        lambda f: ["run", f.minimast(), "--order", "6", "--ranges", "2.0:2.2", "--bound", "1e-6"],
        "no DFT point where",
    ),
    Case(
        "bound zero",
        lambda f: ["run", f.minimast(), "--order", "6", "--bound", "0"],
        "must be a positive number",
    ),
    Case(
        "bound negative",
        lambda f: ["run", f.minimast(), "--order", "6", "--bound", "-1e-8"],
        "must be a positive number",
    ),
    Case(
        "bound above every error",
        lambda f: ["run", f.minimast(), "--order", "6", "--bound", "1"],
        "no identified mode",
    ),
    Case(
        "bound that covers nothing",
        lambda f: [
            "run",
            f.minimast(),
            "--order",
            "6",
            "--ranges",
            "0.6:1.0",
            "--level",
            "5e-8",
            "--bound",
            "1e-300",
        ],
        "covers nothing",
    ),
    Case(
        "unknown weighting",
        lambda f: ["run", f.minimast(), "--order", "6", "--weighting", "ls"],
        "Invalid value for '--weighting'",
    ),
    Case(
        "ranges and auto-ranges together",
        lambda f: ["run", f.minimast(), "--order", "6", "--ranges", "0.6:1.0", "--auto-ranges"],
        "exclude each other",
    ),
    Case(
        "too few bootstrap redraws",
        lambda f: ["run", f.minimast(), "--order", "6", "--bootstrap", "5"],
        "are too few to estimate a spread",
    ),
    Case(
        "coverage level outside (0, 1)",
        lambda f: ["run", f.minimast(), "--order", "6", "--coverage-level", "1.5"],
        "must be strictly between 0 and 1",
    ),
    Case(
        "negative bootstrap count",
        lambda f: ["run", f.minimast(), "--order", "6", "--bootstrap", "-3"],
        "must be >= 0",
    ),
    Case(
        "too few calibration draws",
        lambda f: ["run", f.minimast(), "--order", "6", "--calibration-draws", "3"],
        "too few to set the double-bootstrap factor",
    ),
    Case(
        "two inputs, one excitation (u2 = 2 u1)",
        lambda f: [
            "run",
            f.npz(
                "m.npz",
                u=np.hstack([U1, 2 * U1]),
                y=RNG.standard_normal((600, 2)),
                dt=0.1,
            ),
            "--order",
            "2",
            "--bootstrap",
            "0",
        ],
        "not independently excited",
    ),
    Case(
        "a repeated input channel",
        lambda f: [
            "run",
            f.npz(
                "m.npz", u=RNG.standard_normal((600, 2)), y=RNG.standard_normal((600, 2)), dt=0.1
            ),
            "--input",
            "u:1,u:1",
            "--order",
            "2",
            "--bootstrap",
            "0",
        ],
        "repeated channel",
    ),
    Case(
        "a frequency-shaped bound for several channels",
        lambda f: [
            "run",
            f.npz(
                "m.npz", u=RNG.standard_normal((600, 2)), y=RNG.standard_normal((600, 2)), dt=0.1
            ),
            "--order",
            "2",
            "--bound-kind",
            "weight",
        ],
        "is for one input and one output",
    ),
    # --- settings and options
    Case(
        "malformed TOML",
        lambda f: [
            "run",
            f.minimast(),
            "--order",
            "6",
            "--config",
            f.text("bad.toml", "order = = 6\n"),
        ],
        "not valid TOML",
    ),
    Case(
        "unknown setting in TOML",
        lambda f: [
            "run",
            f.minimast(),
            "--order",
            "6",
            "--config",
            f.text("u.toml", "colour = 3\n"),
        ],
        "unknown setting 'colour'",
    ),
    Case(
        "unknown option",
        lambda f: ["identify", f.minimast(), "--order", "6", "--bogus"],
        "No such option '--bogus'",
    ),
    Case(
        "missing required option", lambda f: ["identify", f.minimast()], "Missing option '--order'"
    ),
    Case(
        "existing output folder",
        lambda f: ["identify", f.minimast(), "--order", "6", "--out-exists"],
        "already holds a result",
    ),
    # --- families and controllers
    Case(
        "family JSON with wrong lengths",
        lambda f: [
            "analyze",
            f.json(
                "wl.json",
                {
                    "domain": "z",
                    "dt": 0.1,
                    "numerator": [1.0],
                    "denominator": {
                        "nominal": [1.0, 0.5],
                        "basis": [[0.0, 1.0, 0.0]],
                        "lower": [-0.1],
                        "upper": [0.1],
                    },
                },
            ),
        ],
        "has 3 coefficients",
    ),
    Case(
        "non-monic denominator",
        lambda f: [
            "analyze",
            f.json(
                "nm.json",
                {"domain": "z", "dt": 0.1, "numerator": [1.0], "denominator": [2.0, -0.5]},
            ),
        ],
        "is not monic",
    ),
    Case(
        "zero denominator",
        lambda f: [
            "analyze",
            f.json(
                "zd.json", {"domain": "z", "dt": 0.1, "numerator": [1.0], "denominator": [0.0, 0.0]}
            ),
        ],
        "leading coefficient is zero",
    ),
    Case(
        "family file that is not JSON",
        lambda f: ["analyze", f.text("x.json", "{oops")],
        "cannot read",
    ),
    Case(
        "controller of the wrong domain",
        lambda f: [
            "analyze",
            f.json("g.json", GOOD_FAMILY),
            "--controller",
            f.json("c.json", {"domain": "s", "numerator": [1.0], "denominator": [1.0, 1.0]}),
        ],
        "domain",
    ),
    Case(
        "unknown family in a result file",
        lambda f: ["analyze", f.json("r.json", {"families": {"a": GOOD_FAMILY}}), "--family", "b"],
        "no family 'b'",
    ),
    Case(
        "inverted frequency grid",
        lambda f: ["analyze", f.json("g3.json", GOOD_FAMILY), "--freq-hz", "1:0.5:10"],
        "LO < HI",
    ),
    Case(
        "--log without a grid",
        lambda f: ["analyze", f.json("g4.json", GOOD_FAMILY), "--log"],
        "--log needs --freq-hz",
    ),
    Case(
        "frequency grid above Nyquist",
        lambda f: ["analyze", f.json("g2.json", GOOD_FAMILY), "--freq-hz", "0.1:9:10"],
        "Nyquist",
    ),
    # --- values near the floating-point limits
    Case(
        "data near 1e300",
        lambda f: ["identify", f.minimast("big.csv", 1e300), "--order", "6"],
        "too close to the floating-point limits",
    ),
    Case(
        "data near 1e-300",
        lambda f: ["identify", f.minimast("small.csv", 1e-300), "--order", "6"],
        "too close to the floating-point limits",
    ),
    Case(
        "dt near 1e-300",
        lambda f: [
            "identify",
            f.npz("tiny.npz", u=RNG.standard_normal(100), y=RNG.standard_normal(100)),
            "--order",
            "2",
            "--dt",
            "1e-300",
        ],
        "is outside",
    ),
    Case(
        "family coefficient near 1e300",
        lambda f: [
            "analyze",
            f.json(
                "big.json",
                {"domain": "z", "dt": 0.1, "numerator": [1e300], "denominator": [1.0, -0.5]},
            ),
        ],
        "beyond 1e+100",
    ),
    Case(
        "bound near 1e300",
        lambda f: ["run", f.minimast(), "--order", "6", "--bound", "1e300"],
        "no identified mode",
    ),
    # --- the demo
    Case("demo with one sample", lambda f: ["demo", "minimast", "--samples", "1"], "too small"),
    Case(
        "demo with negative noise",
        lambda f: ["demo", "minimast", "--process-noise", "-1"],
        "must be >= 0",
    ),
    # --- output folders (docs/reliability.md, "Output folders")
    Case(
        "output folder holding the input data",
        lambda f: [
            "identify",
            f.minimast("mydata/experiment.csv"),
            "--order",
            "6",
            "--out",
            f.root / "mydata",
            "--force",
        ],
        "holds the input",
    ),
    Case(
        "output folder holding other files",
        lambda f: [
            "identify",
            f.minimast(),
            "--order",
            "6",
            "--out",
            f.folder("notes", **{"notes.txt": "mine"}),
        ],
        "holds files that intervalsysid did not write (notes.txt)",
    ),
    Case(
        "output folder holding other files, with --force",
        lambda f: [
            "identify",
            f.minimast(),
            "--order",
            "6",
            "--out",
            f.folder("notes2", **{"notes.txt": "mine"}),
            "--force",
        ],
        "--force replaces only an earlier result",
    ),
    Case(
        "output path that is a file",
        lambda f: ["identify", f.minimast(), "--order", "6", "--out", f.text("o.txt", "x")],
        "is a file",
    ),
    Case(
        "dangling symbolic link as output folder",
        lambda f: ["identify", f.minimast(), "--order", "6", "--out", f.link("dl", "gone")],
        "which does not exist",
    ),
    Case(
        "current folder as output folder",
        lambda f: ["identify", f.minimast(), "--order", "6", "--out", ".", "--force"],
        "the current folder or one that holds it",
    ),
    Case(
        "output folder name too long",
        lambda f: ["identify", f.minimast(), "--order", "6", "--out", "x" * 300],
        "longer than file systems allow (255)",
    ),
    Case(
        "output folder claimed by another run",
        lambda f: ["identify", f.minimast(), "--order", "6", "--out-locked"],
        "is being written by another intervalsysid run",
    ),
    # --- crashes of version 0.1
    Case(
        "deeply nested family JSON",
        lambda f: ["analyze", f.text("deep.json", "[" * 100_000 + "]" * 100_000)],
        "nested too deeply",
    ),
    Case(
        "negative bootstrap seed",
        lambda f: ["run", f.minimast(), "--order", "6", "--bootstrap-seed", "-1"],
        "--bootstrap-seed -1 must be >= 0",
    ),
    Case(
        "negative demo seed",
        lambda f: ["demo", "minimast", "--seed", "-1"],
        "seed -1 must be an integer >= 0",
    ),
    Case(
        "TOML array where a number belongs",
        lambda f: ["run", f.minimast(), "--config", f.text("a.toml", "order = [6]\n")],
        "setting 'order' in",
    ),
    Case(
        "TOML date where a number belongs",
        lambda f: [
            "identify",
            f.minimast(),
            "--order",
            "6",
            "--config",
            f.text("d.toml", "dt = 1979-05-27\n"),
        ],
        "must be a number, got a date",
    ),
    Case(
        "TOML fraction where an integer belongs",
        lambda f: ["identify", f.minimast(), "--config", f.text("f.toml", "order = 6.5\n")],
        "must be an integer, got a number (6.5)",
    ),
    Case(
        "TOML boolean where an integer belongs",
        lambda f: ["identify", f.minimast(), "--config", f.text("b.toml", "order = true\n")],
        "must be an integer, got a boolean",
    ),
    Case(
        "TOML setting in both spellings",
        lambda f: [
            "identify",
            f.minimast(),
            "--order",
            "6",
            "--config",
            f.text("two.toml", "num-degree = 5\nnum_degree = 5\n"),
        ],
        "are the same setting",
    ),
    Case(
        "negative inner bootstrap in TOML",
        lambda f: [
            "run",
            f.minimast(),
            "--order",
            "6",
            "--config",
            f.text("ib.toml", "inner_bootstrap = -5\n"),
        ],
        "--inner-bootstrap -5 must be >= 0",
    ),
    Case(
        "frequency grid of too many points",
        lambda f: [
            "analyze",
            f.json("g5.json", GOOD_FAMILY),
            "--freq-hz",
            "0:1:99999999999999999999",
        ],
        "above the limit of 1000000",
    ),
    Case(
        "frequency grid up to 1e308 Hz",
        lambda f: [
            "analyze",
            f.json("s1.json", {**GOOD_FAMILY, "domain": "s", "dt": None}),
            "--freq-hz",
            "0:1e308:10",
        ],
        "at most 1e+99 Hz",
    ),
    # --- resource limits
    Case(
        "bootstrap above the limit",
        lambda f: ["run", f.minimast(), "--order", "6", "--bootstrap", "1000000000"],
        "above the limit of 100000",
    ),
    Case(
        "double bootstrap above the limit",
        lambda f: [
            "run",
            f.minimast(),
            "--order",
            "6",
            "--bootstrap",
            "100000",
            "--calibration-draws",
            "100000",
        ],
        "above the limit of 1000000",
    ),
    Case(
        "demo with too many samples",
        lambda f: ["demo", "minimast", "--samples", "2000000000"],
        "above the limit of 10000000 samples",
    ),
    Case(
        "record needing more memory than is available",
        lambda f: ["identify", f.minimast(), "--order", "6"],
        "more than the 1.0 MB available",
        env=(("INTERVALSYSID_MAX_MEMORY", "1M"),),
    ),
    Case(
        "analysis needing more memory than is available",
        lambda f: ["analyze", f.json("g6.json", GOOD_FAMILY), "--freq-hz", "0:5:1000000"],
        "more than the 104.9 MB available",
        env=(("INTERVALSYSID_MAX_MEMORY", "100M"),),
    ),
    Case(
        "order above the limit",
        lambda f: ["identify", f.minimast(), "--order", "500"],
        "above the limit of 100",
    ),
    Case(
        "observer order above the limit",
        lambda f: ["identify", f.minimast(), "--order", "6", "--observer-order", "100000"],
        "above the limit of 4000",
    ),
    Case(
        "family with too many basis polynomials",
        lambda f: [
            "analyze",
            f.json(
                "kb.json",
                {
                    **GOOD_FAMILY,
                    "denominator": {
                        "nominal": [1.0, -0.5],
                        "basis": [[0.0, 1.0]] * 5001,
                        "lower": [0.0] * 5001,
                        "upper": [0.0] * 5001,
                    },
                },
            ),
        ],
        "above the limit of 5000",
    ),
    Case(
        "family of too high a degree",
        lambda f: [
            "analyze",
            f.json("kd.json", {**GOOD_FAMILY, "denominator": [1.0] + [0.0] * 100_000}),
        ],
        "above the limit of 101",
    ),
    Case(
        "too many families in one file",
        lambda f: [
            "analyze",
            f.json("many.json", {"families": {f"f{k}": GOOD_FAMILY for k in range(65)}}),
        ],
        "above the limit of 64",
    ),
    Case(
        ".npz member declaring more data than it holds",
        lambda f: ["identify", f.npz_declaring("zb.npz", (10**9,)), "--order", "2", "--dt", "1"],
        "the file is damaged",
    ),
    Case(
        "/dev/zero as data",
        lambda f: ["identify", "/dev/zero", "--order", "2"],
        "is a character device",
    ),
    Case(
        "FIFO as data",
        lambda f: ["identify", f.fifo("pipe.csv"), "--order", "2"],
        "is a FIFO",
    ),
    # --- silent misbehaviour of version 0.1
    Case(
        "CSV row longer than the header",
        lambda f: ["identify", f.text("lr.csv", "t,u,y\n0,1,2\n0.02,1,2,3\n"), "--order", "1"],
        "has 4 fields where the header row has 3",
    ),
    Case(
        "two columns of the same name",
        lambda f: ["identify", f.text("dup.csv", "t,u,u,y\n0,1,2,3\n"), "--order", "1"],
        "has 2 columns named 'u'",
    ),
    Case(
        "complex variable",
        lambda f: _identify_archive(
            f.npz("cx.npz", u=RNG.standard_normal(50) + 1j, y=RNG.standard_normal(50))
        ),
        "is complex",
    ),
    Case(
        "text variable",
        lambda f: _identify_archive(
            f.npz("tx.npz", u=np.array(["a", "b"]), y=RNG.standard_normal(50))
        ),
        "is text",
    ),
    Case(
        "empty variable",
        lambda f: _identify_archive(f.npz("em.npz", u=np.zeros(0), y=RNG.standard_normal(50))),
        "is empty",
    ),
    Case(
        "MATLAB struct",
        lambda f: _identify_archive(
            f.mat("st.mat", u={"a": np.ones(3)}, y=RNG.standard_normal(50))
        ),
        "is a struct",
    ),
    Case(
        "MATLAB cell array",
        lambda f: _identify_archive(
            f.mat("ce.mat", u=np.array([np.ones(2), "x"], dtype=object), y=RNG.standard_normal(50))
        ),
        "is a cell array",
    ),
    Case(
        "MATLAB sparse matrix",
        lambda f: _identify_archive(f.mat("sp.mat", u=_sparse_eye(50), y=RNG.standard_normal(50))),
        "is a sparse matrix",
    ),
    # --- campaigns (study, merge-stores)
    Case(
        "study: unknown family",
        lambda f: ["study", "--families", "discrete_structure9"],
        "discrete_structure9 is not a family of the study",
    ),
    Case("study: no seed", lambda f: ["study", "--seeds", "5:2"], "--seeds 5:2 holds no seed"),
    Case(
        "study: calibrated family without a bootstrap",
        lambda f: ["study", "--families", "discrete_calibrated", "--bootstrap", "0"],
        "needs the bootstrap: give --bootstrap B",
    ),
    Case(
        "study: foreign output folder",
        lambda f: ["study", "--bootstrap", "0", "--out", f.folder("mine", **{"notes.txt": "x"})],
        "holds files that are not a study's",
    ),
    Case(
        "merge-stores: not a store",
        lambda f: ["merge-stores", f.folder("shard", **{"a.txt": "x"})],
        "is not a campaign's store (no tasks/ folder)",
    ),
    Case(
        "merge-stores: foreign output folder",
        lambda f: [
            "merge-stores",
            (f.folder("sh"), f.folder("sh/tasks"))[0],
            "--out",
            f.folder("mine", **{"notes.txt": "mine"}),
        ],
        "holds files that are not a campaign's",
    ),
]


def _identify_archive(path: Path) -> list:
    return ["identify", path, "--order", "2", "--dt", "1"]


def _sparse_eye(n: int):
    from scipy import sparse

    return sparse.csr_matrix(np.eye(n))


# A result folder as version 0.1 wrote it (no manifest): still one of ours.
PREVIOUS_RESULT = '{"schema": "intervalsysid.result/1"}'


@pytest.fixture
def files(tmp_path):
    return Files(tmp_path)


@contextmanager
def prepared(case: Case, files: Files, out: Path) -> Iterator[list[str]]:
    """The command line of ``case`` (with ``--out out`` unless it names its own), with the
    state it needs around it: an earlier result, a claim held by "another run", variables
    of the environment."""
    args = [str(a) for a in case.args(files)]
    with ExitStack() as stack:
        if "--out-exists" in args:
            args.remove("--out-exists")
            out.mkdir()
            (out / "result.json").write_text(PREVIOUS_RESULT)
        if "--out-locked" in args:
            args.remove("--out-locked")
            stack.enter_context(claim_output_dir(out))
        saved = {k: os.environ.get(k) for k, _ in case.env}
        os.environ.update(dict(case.env))
        stack.callback(_restore, saved)
        yield args if "--out" in args else [*args, "--out", str(out)]


def _restore(saved: dict[str, str | None]) -> None:
    for k, v in saved.items():
        if v is None:
            os.environ.pop(k, None)
        else:
            os.environ[k] = v


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
@pytest.mark.parametrize("debug", [False, True], ids=["plain", "debug"])
def test_bad_input(case, debug, files, run_cli, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # "--out ." must mean this folder
    out = tmp_path / "out"
    with prepared(case, files, out) as args:
        if debug:
            args.append("--debug")
        before = _listing(tmp_path)
        r = run_cli(*args)
        after = _listing(tmp_path)
    assert r.code == 2, (r.code, r.err)
    lines = r.err.strip().splitlines()
    assert lines and lines[-1].startswith("error: "), r.err
    assert case.message in lines[-1], lines[-1]
    if debug:
        assert "Traceback" in r.err
    else:
        assert len(lines) == 1 and "Traceback" not in r.err
    # Nothing written, nothing removed, nothing changed: the folder is as it was.
    assert after == before, set(after.items()) ^ set(before.items())
    if case.name == "existing output folder":
        assert (out / "result.json").read_text() == PREVIOUS_RESULT


def _listing(root: Path) -> dict[str, object]:
    """Every path below ``root`` with its kind, size and modification time."""
    out: dict[str, object] = {}
    for p in sorted(root.rglob("*")):
        st = p.lstat()
        out[str(p.relative_to(root))] = (st.st_mode, st.st_size, st.st_mtime_ns)
    return out


def _doc_rows() -> dict[str, str]:
    rows = {}
    for line in DOC.read_text().split("## Faults of the machine")[0].splitlines():
        m = re.match(r"^\| (?!case\b|---)([^|]+?) \| `[^|]*` \| (.+) \|$", line)
        if m:
            rows[m.group(1).strip()] = m.group(2).strip()
    return rows


def test_the_docs_table_lists_every_case_with_its_message():
    rows = _doc_rows()
    assert set(rows) == {c.name for c in CASES}
    for c in CASES:
        assert c.message.replace("|", "\\|") in rows[c.name], (c.name, rows[c.name])


def test_the_faults_of_the_machine_are_tested_where_the_docs_say():
    """The second table of docs/bad-input.md names tests of tests/test_outputs.py."""
    faults = DOC.read_text().split("## Faults of the machine")[1]
    source = (Path(__file__).parent / "test_outputs.py").read_text()
    names = re.findall(r"^\| [^|]+ \| `(test_\w+)` \|", faults, flags=re.M)
    assert len(names) >= 6
    for name in names:
        assert f"def {name}(" in source, name
