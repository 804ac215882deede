"""Settings files: TOML gives the defaults, the command line overrides, the run records both."""

import json
import tomllib

import pytest
import tomli_w
from hypothesis import given, settings
from hypothesis import strategies as st

from intervalsysid.config import dump_toml, read_settings


@pytest.fixture(scope="module")
def demo_csv(tmp_path_factory):
    from intervalsysid.data import write_csv
    from intervalsysid.examples import minimast

    path = tmp_path_factory.mktemp("data") / "minimast.csv"
    write_csv(path, minimast.generate(seed=1).data)
    return path


def test_toml_then_command_line_precedence(run_cli, demo_csv, tmp_path):
    cfg = tmp_path / "s.toml"
    cfg.write_text(
        f'data = "{demo_csv}"\norder = 4\nnum-degree = 3\nweighting = "levy"\n'
        "ranges = [[0.6, 1.0], [4.2, 4.5]]\nbound = 6e-8\n"
    )
    # --figures none: this test reads the record (how to write is not a setting either).
    r = run_cli(
        "run",
        "--config",
        cfg,
        "--order",
        "6",
        "--num-degree",
        "5",
        "--out",
        tmp_path / "o",
        "-q",
        "--figures",
        "none",
    )
    assert r.code == 0, r.err
    rec = json.loads((tmp_path / "o" / "result.json").read_text())
    assert rec["settings"]["order"] == 6 and rec["settings"]["num_degree"] == 5  # command line
    assert rec["settings"]["weighting"] == "levy"  # file
    assert rec["settings"]["ranges"] == [[0.6, 1.0], [4.2, 4.5]]
    assert rec["settings_used"]["bound"] == 6e-8 and rec["settings_used"]["level"] == 6e-8
    assert rec["settings_used"]["observer_order"] == 24  # the resolved default is recorded
    assert "data" not in rec["settings_used"]  # no paths in result.json
    written = read_settings(tmp_path / "o" / "settings.toml")
    assert written["order"] == 6 and written["weighting"] == "levy"
    assert written["data"] == str(demo_csv.resolve())


def test_settings_file_of_a_run_repeats_it(run_cli, demo_csv, tmp_path):
    # A small double bootstrap (the default rule, fewer redraws): every setting goes to the file.
    small = ("--bootstrap", "20", "--calibration-draws", "10", "--inner-bootstrap", "3")
    quick = ("-q", "--figures", "none")  # the records are compared, not the figures
    r = run_cli("run", demo_csv, "--order", "6", *small, "--out", tmp_path / "a", *quick)
    assert r.code == 0, r.err
    r = run_cli(
        "run", "--config", tmp_path / "a" / "settings.toml", "--out", tmp_path / "b", *quick
    )
    assert r.code == 0, r.err
    a = json.loads((tmp_path / "a" / "result.json").read_text())
    b = json.loads((tmp_path / "b" / "result.json").read_text())
    for key in ("families", "realizations", "nonparametric", "analysis", "envelope_check"):
        assert a[key] == b[key], key
    # the same model; only how the numerator degree was decided differs (auto -> given)
    assert a["nominal"]["feedthrough"]["rule"] == "auto"
    assert b["nominal"]["feedthrough"]["rule"] == "given"
    a["nominal"].pop("feedthrough")
    b["nominal"].pop("feedthrough")
    assert a["nominal"] == b["nominal"]


@pytest.mark.parametrize(
    "text, message",
    [
        ("order = = 6\n", "not valid TOML"),
        ("colour = 3\n", "unknown setting 'colour'"),
        ("[run]\norder = 6\n", "has a table"),
        ('ranges = "x"\norder = 6\n', "LO:HI"),
    ],
)
def test_bad_settings_files(run_cli, demo_csv, tmp_path, text, message):
    cfg = tmp_path / "bad.toml"
    cfg.write_text(text)
    r = run_cli("run", demo_csv, "--config", cfg, "--order", "6", "--out", tmp_path / "o")
    assert r.code == 2, r.err
    line = r.err.strip()
    assert line.startswith("error: ") and message in line and "\n" not in line


def test_missing_settings_file(run_cli, demo_csv, tmp_path):
    r = run_cli(
        "run", demo_csv, "--config", tmp_path / "none.toml", "--order", "6", "--out", tmp_path / "o"
    )
    assert r.code == 2 and "does not exist" in r.err


def test_dump_round_trip(tmp_path):
    settings = {
        "order": 6,
        "bound": 5e-08,
        "inputs": ["u1", "u2"],
        "path": 'a"b\\c',
        "flag": True,
        "none": None,
    }
    (tmp_path / "s.toml").write_text(dump_toml(settings, "header\nlines"))
    back = read_settings(tmp_path / "s.toml")
    settings.pop("none")
    assert back == settings


def test_any_string_round_trips_through_tomllib():
    # tomli_w writes the strings: a newline, a tab, control characters, quotes, a
    # backslash and non-ASCII text all read back as written (one key per line).
    value = "line1\nline2\ttab\x00\x01\x1b\x7f \"quoted\" 'single' back\\slash é ✓ 𝔘"
    settings = {"data": value, "inputs": [value, "u2"], "ranges": [[0.6, 1.0]], "order": 6}
    text = dump_toml(settings, "header")
    assert tomllib.loads(text) == settings
    lines = text.splitlines()
    assert lines[1] == f"data = {_toml(value)}"
    assert lines[2] == f'inputs = [{_toml(value)}, "u2"]'


@given(st.lists(st.text(), min_size=1, max_size=4))
@settings(max_examples=50)
def test_generated_strings_round_trip(texts):
    values = {"data": texts[0], "inputs": texts}
    assert tomllib.loads(dump_toml(values)) == values


def _toml(text):
    return tomli_w.dumps({"v": text})[4:-1]
