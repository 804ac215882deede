"""Fuzzing the readers: whatever the file holds, only InputError may escape.

Bounded in the default suite (150 examples per reader, deterministic); explore longer with
``python -m pytest tests/test_fuzz.py --fuzz-examples 20000`` (random seeds).
"""

from __future__ import annotations

import contextlib
import json
import os
import string

import numpy as np
import pytest
from hypothesis import event, given, settings
from hypothesis import strategies as st

from intervalsysid.config import read_settings
from intervalsysid.data import load_data
from intervalsysid.errors import InputError
from intervalsysid.interval import AffineFamily, Controller, frequency_envelope, load_controller
from intervalsysid.pipeline import load_families

EXAMPLES = int(os.environ.get("INTERVALSYSID_FUZZ_EXAMPLES", "150"))
fuzz = settings(max_examples=EXAMPLES)

NUMBERS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(-(10**400), 10**400),
    st.sampled_from([0.0, 1.0, -1.0, 1e-300, 1e300, 1e100, 1e-100]),
)
CELLS = st.one_of(
    NUMBERS.map(str),
    st.sampled_from(["", "nan", "inf", "-inf", "1e999", "abc", "1,2", '"3"', "  4  ", "0x10"]),
    st.text(alphabet=string.printable + "äé€", max_size=6),
)


@st.composite
def csv_texts(draw):
    names = draw(
        st.lists(
            st.sampled_from(["t", "u", "y", "time", "x", "", "u y", '"u"']), min_size=0, max_size=4
        )
    )
    sep = draw(st.sampled_from([",", ";", "\t", " ", ", "]))
    n = draw(st.integers(0, 30))
    width = draw(st.integers(0, 5))
    rows = [sep.join(draw(st.lists(CELLS, min_size=width, max_size=width))) for _ in range(n)]
    lead = draw(st.sampled_from(["", "# comment\n", "\n\n", "\ufeff"]))
    return lead + sep.join(names) + "\n" + "\n".join(rows)


def _only_input_error(call):
    try:
        call()
    except InputError as exc:
        assert "\n" not in str(exc) and str(exc)


@fuzz
@given(text=csv_texts(), dt=st.one_of(st.none(), NUMBERS.filter(lambda x: isinstance(x, float))))
def test_csv_loader(tmp_path_factory, text, dt):
    p = tmp_path_factory.mktemp("csv") / "d.csv"
    p.write_text(text, encoding="utf-8")
    _only_input_error(lambda: load_data(p, dt=dt))


@fuzz
@given(data=st.binary(max_size=400), suffix=st.sampled_from([".csv", ".npz", ".mat"]))
def test_binary_garbage(tmp_path_factory, data, suffix):
    p = tmp_path_factory.mktemp("bin") / f"d{suffix}"
    p.write_bytes(data)
    _only_input_error(lambda: load_data(p, dt=1.0))


ARRAYS = st.one_of(
    st.lists(NUMBERS.filter(lambda x: isinstance(x, float)), max_size=20).map(np.array),
    st.integers(0, 4)
    .flatmap(
        lambda n: st.lists(
            st.lists(st.floats(allow_nan=True, width=64), min_size=n, max_size=n), max_size=10
        )
    )
    .map(lambda rows: np.array(rows, dtype=float)),
    st.sampled_from(
        [
            np.array("text"),
            np.array([True, False]),
            np.zeros((2, 2, 2)),
            np.array([1 + 2j, 3j]),
            np.zeros(0),
        ]
    ),
)


@fuzz
@given(
    arrays=st.dictionaries(st.sampled_from(["u", "y", "t", "dt", "Ts", "rec"]), ARRAYS, max_size=5),
    inputs=st.sampled_from([None, "u", "rec:1", "rec:2-3", "rec:0", "rec:x", "u:1+2"]),
    fmt=st.sampled_from(["npz", "mat"]),
)
def test_array_loaders(tmp_path_factory, arrays, inputs, fmt):
    from scipy import io as sio

    folder = tmp_path_factory.mktemp("arr")
    p = folder / f"d.{fmt}"
    if fmt == "npz":
        np.savez(p, **arrays)
    else:
        try:
            sio.savemat(p, {k: v for k, v in arrays.items()})
        except (ValueError, TypeError):
            return  # scipy cannot write it: nothing for the reader to read
    _only_input_error(lambda: load_data(p, inputs=inputs, dt=None))


JSON_VALUES = st.recursive(
    st.one_of(
        st.none(),
        st.booleans(),
        NUMBERS.filter(lambda x: not isinstance(x, int) or abs(x) < 10**300),
        st.text(max_size=5),
    ),
    lambda children: st.one_of(
        st.lists(children, max_size=5), st.dictionaries(st.text(max_size=5), children, max_size=4)
    ),
    max_leaves=20,
)
POLYS = st.one_of(
    JSON_VALUES,
    st.lists(st.floats(-10, 10), min_size=0, max_size=4),
    st.fixed_dictionaries(
        {
            "nominal": st.lists(st.floats(-10, 10), min_size=0, max_size=4),
            "basis": st.lists(st.lists(st.floats(-1, 1), max_size=4), max_size=3),
            "lower": st.lists(st.floats(-1, 0), max_size=3),
            "upper": st.lists(st.floats(0, 1), max_size=3),
        }
    ),
)
FAMILIES = st.fixed_dictionaries(
    {},
    optional={
        "domain": st.one_of(st.sampled_from(["z", "s", "q", ""]), JSON_VALUES),
        "dt": st.one_of(st.none(), st.floats(allow_nan=True), st.sampled_from([0.1, -1.0, 0.0])),
        "numerator": POLYS,
        "denominator": POLYS,
        "name": JSON_VALUES,
    },
)


@fuzz
@given(family=FAMILIES)
def test_family_reader_and_analysis(tmp_path_factory, family):
    folder = tmp_path_factory.mktemp("fam")
    p = folder / "f.json"
    p.write_text(json.dumps(family, allow_nan=True))

    def read_and_analyse():
        fams = load_families(p)
        for fam in fams.values():
            grid = [0.0, 0.5] if fam.domain == "z" else [0.0, 1.0, 10.0]
            frequency_envelope(fam, grid)

    _only_input_error(read_and_analyse)
    _only_input_error(lambda: AffineFamily.from_dict(family))


@fuzz
@given(
    controller=st.fixed_dictionaries(
        {},
        optional={
            "domain": st.sampled_from(["z", "s", "w"]),
            "dt": st.one_of(st.none(), st.floats(allow_nan=True)),
            "numerator": POLYS,
            "denominator": POLYS,
        },
    )
)
def test_controller_reader(tmp_path_factory, controller):
    p = tmp_path_factory.mktemp("ctrl") / "c.json"
    p.write_text(json.dumps(controller, allow_nan=True))
    _only_input_error(lambda: load_controller(p))
    _only_input_error(lambda: Controller.from_dict(controller))


@fuzz
@given(text=st.text(max_size=200))
def test_settings_reader(tmp_path_factory, text):
    p = tmp_path_factory.mktemp("toml") / "s.toml"
    p.write_text(text, encoding="utf-8")
    _only_input_error(lambda: read_settings(p))


@fuzz
@given(ranges=st.text(alphabet="0123456789.:,-e ", max_size=20))
def test_range_parser(ranges):
    from intervalsysid.selection import parse_ranges

    _only_input_error(lambda: parse_ranges(ranges))


# ------------------------------------------------------------------ the command line
# Whole commands, in-process: fewer examples (each runs a command), the same property plus
# one more: nothing outside --out is ever created, changed or removed.
CLI_EXAMPLES = max(20, EXAMPLES // 5)
cli_fuzz = settings(max_examples=CLI_EXAMPLES)

HOSTILE_TEXT = st.one_of(
    st.text(alphabet=string.printable + "$[]/\\\x01\x7féü€", max_size=16),
    st.sampled_from(
        ["../../x", "/tmp/victim.x", "a/b", "..", ".", "", "[/]", "[bold]x", "$\\frac{a}{$", "-rf"]
    ),
)
# Half of the values are ones a user would give, so that examples get past the first check.
REALISTIC = st.sampled_from(
    ["2", "4", "6", "0.02", "u", "y", "t", "sk", "levy", "dft", "h1", "0.6:1.0", "5e-8",
     "0.95", "phase", "block", "double", "loo", "constant", "weight", "20", "40", "0"]
)  # fmt: skip
OPTION_VALUES = st.one_of(
    REALISTIC,
    REALISTIC,
    REALISTIC,
    st.integers(-(10**25), 10**25).map(str),
    NUMBERS.map(repr),
    st.sampled_from(["0", "1", "-1", "2", "6", "1e308", "-1e-308", "nan", "inf", "0x10", "5e-8"]),
    st.sampled_from(["0.6:1.0", "1:0", "0:1:10", "0:1e308:10", "0.1:10:99999999999999", "a:b"]),
    HOSTILE_TEXT.filter(lambda s: "\x00" not in s),
)


@pytest.fixture(scope="module")
def small_record(tmp_path_factory):
    from intervalsysid.data import write_csv
    from intervalsysid.examples import minimast

    path = tmp_path_factory.mktemp("rec") / "mm.csv"
    write_csv(path, minimast.generate(seed=2, samples=400).data)
    return path


class _Reached(InputError):
    """Raised in place of the computation: the options were accepted up to there."""


def _run_cli_in(folder, args, monkeypatch=None):
    """Run the CLI in-process in ``folder``; the exit code, stderr, and what changed there."""
    import contextlib
    import io
    from pathlib import Path

    from intervalsysid.cli import main

    def listing():
        return {
            str(p.relative_to(folder)): (p.lstat().st_size, p.lstat().st_mtime_ns)
            for p in Path(folder).rglob("*")
            if not str(p.relative_to(folder)).startswith("out")
        }

    before = listing()
    err = io.StringIO()
    cwd = os.getcwd()
    os.chdir(folder)
    try:
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            code = main([str(a) for a in args])
    finally:
        os.chdir(cwd)
    return code, err.getvalue(), before, listing()


def _assert_clean_exit(code, err, before, after, allowed=(0, 2)):
    # --hypothesis-show-statistics shows how the examples ended
    event("reached the computation" if "REACHED" in err else f"exit {code}")
    assert code in allowed, err
    if code == 2:
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("error: "), err
    assert before == after, set(before.items()) ^ set(after.items())


@contextlib.contextmanager
def no_compute():
    """``run`` and ``demo`` stop where the computation would start."""
    from intervalsysid import pipeline
    from intervalsysid.examples import minimast

    def stop(*args, **kwargs):
        raise _Reached("REACHED the computation")

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(pipeline, "quantify", stop)
        mp.setattr(minimast, "generate", stop)
        yield


RUN_OPTIONS = [
    "--order", "--num-degree", "--observer-order", "--hankel-rows", "--hankel-cols", "--dt",
    "--input", "--output", "--time", "--ranges", "--bound", "--level", "--weighting",
    "--estimator", "--segment-length", "--input-floor", "--bound-kind", "--bound-coverage",
    "--weight-order", "--bootstrap", "--bootstrap-seed", "--resampling", "--block-length",
    "--coverage-level", "--calibration", "--inner-bootstrap", "--calibration-draws",
]  # fmt: skip
DEMO_OPTIONS = ["--seed", "--samples", "--process-noise", "--measurement-noise", *RUN_OPTIONS]


@cli_fuzz
@given(
    options=st.dictionaries(st.sampled_from(RUN_OPTIONS[:9]), OPTION_VALUES, max_size=5),
    flags=st.lists(st.sampled_from(["--force", "-q", "--timings"]), unique=True),
)
def test_identify_options(tmp_path_factory, small_record, options, flags):
    folder = tmp_path_factory.mktemp("id")
    args = ["identify", small_record, *[x for kv in options.items() for x in kv], *flags]
    args += ["--out", "out"] if "--order" in options else ["--order", "4", "--out", "out"]
    _assert_clean_exit(*_run_cli_in(folder, args))


@cli_fuzz
@given(
    command=st.sampled_from(["run", "demo"]),
    options=st.dictionaries(st.sampled_from(DEMO_OPTIONS), OPTION_VALUES, max_size=6),
)
def test_run_and_demo_options(tmp_path_factory, small_record, command, options):
    folder = tmp_path_factory.mktemp("run")
    head = ["run", small_record] if command == "run" else ["demo", "minimast"]
    if command == "run":
        options = {k: v for k, v in options.items() if k not in DEMO_OPTIONS[:4]}
        options.setdefault("--order", "6")
    args = [*head, *[x for kv in options.items() for x in kv], "--out", "out"]
    with no_compute():
        _assert_clean_exit(*_run_cli_in(folder, args), allowed=(2,))


TOML_VALUES = st.one_of(
    st.sampled_from([2, 4, 6, 20, 0.02, 5e-8, 0.95, "sk", "levy", "phase", "u", "y", "0.6:1.0"]),
    st.sampled_from([[[0.6, 1.0]], ["u"], True, False, 0, 1, 40]),
    st.integers(-(2**63), 2**63 - 1),
    st.floats(allow_nan=True, allow_infinity=True),
    st.booleans(),
    HOSTILE_TEXT,
    st.lists(st.one_of(st.integers(-5, 50), st.floats(0, 30), HOSTILE_TEXT), max_size=3),
    st.lists(st.lists(st.floats(0, 30), min_size=2, max_size=2), max_size=3),
    st.sampled_from(["1979-05-27", "07:32:00", "1979-05-27T07:32:00Z"]).map(lambda d: ("raw", d)),
)
SETTING_KEYS = st.one_of(
    st.sampled_from([o[2:] for o in DEMO_OPTIONS]),
    st.sampled_from([o[2:].replace("-", "_") for o in DEMO_OPTIONS]),
    st.sampled_from(["data", "inputs", "auto_ranges", "colour", "out", "force"]),
)


def _toml_text(settings_: dict) -> str:
    from intervalsysid.config import _toml_value

    lines = []
    for key, value in settings_.items():
        if isinstance(value, tuple):
            text = value[1]
        elif isinstance(value, float) and not np.isfinite(value):
            text = {"nan": "nan", "inf": "inf", "-inf": "-inf"}[repr(value)]
        else:
            text = _toml_value(value)
        lines.append(f'"{key}" = {text}')
    return "\n".join(lines) + "\n"


@cli_fuzz
@given(
    command=st.sampled_from(["identify", "run", "demo"]),
    settings_=st.dictionaries(SETTING_KEYS, TOML_VALUES, max_size=5),
)
def test_settings_files_through_the_command_line(
    tmp_path_factory, small_record, command, settings_
):
    folder = tmp_path_factory.mktemp("cfg")
    (folder / "s.toml").write_text(_toml_text(settings_), encoding="utf-8")
    head = {"identify": ["identify", small_record], "run": ["run", small_record]}.get(
        command, ["demo", "minimast"]
    )
    args = [*head, "--config", "s.toml", "--out", "out"]
    if command != "demo" and "order" not in settings_:
        args += ["--order", "4"]
    with no_compute():
        allowed = (0, 2) if command == "identify" else (2,)
        _assert_clean_exit(*_run_cli_in(folder, args), allowed=allowed)


SMALL_FAMILY = st.fixed_dictionaries(
    {
        "domain": st.sampled_from(["z", "s"]),
        "numerator": st.lists(st.floats(-2, 2), min_size=1, max_size=3),
        "denominator": st.fixed_dictionaries(
            {
                "nominal": st.lists(st.floats(-0.9, 0.9), min_size=1, max_size=2).map(
                    lambda c: [1.0, *c]
                ),
                "basis": st.just([[0.0, 1.0]]),
                "lower": st.floats(-0.05, 0.0).map(lambda x: [x]),
                "upper": st.floats(0.0, 0.05).map(lambda x: [x]),
            }
        ),
    }
).map(lambda f: {**f, "dt": 0.1 if f["domain"] == "z" else None})


def _fit_basis(fam: dict) -> dict:
    den = fam["denominator"]
    den["basis"] = [[0.0] * (len(den["nominal"]) - 1) + [1.0]]
    return fam


@cli_fuzz
@given(
    families=st.dictionaries(
        HOSTILE_TEXT,
        st.integers(0, 4).flatmap(lambda k: FAMILIES if k == 0 else SMALL_FAMILY.map(_fit_basis)),
        min_size=1,
        max_size=3,
    ),
    controller=st.one_of(
        st.none(), st.fixed_dictionaries({"domain": st.just("z"), "dt": st.just(0.1),
                                          "numerator": POLYS, "denominator": POLYS})
    ),
)  # fmt: skip
def test_analyze_with_hostile_family_and_controller_files(tmp_path_factory, families, controller):
    folder = tmp_path_factory.mktemp("an")
    (folder / "f.json").write_text(json.dumps({"families": families}, allow_nan=True))
    args = ["analyze", "f.json", "--freq-hz", "0:2:16", "--out", "out"]
    if controller is not None:
        (folder / "c.json").write_text(json.dumps(controller, allow_nan=True))
        args += ["--controller", "c.json"]
    _assert_clean_exit(*_run_cli_in(folder, args))
