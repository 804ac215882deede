"""Run folders written by the library: the same folder from Python as from the command line."""

from __future__ import annotations

import json

import pytest

import intervalsysid as isd
from intervalsysid.data import write_csv
from intervalsysid.examples import minimast
from intervalsysid.examples.demo import minimast_demo, paper_bound
from intervalsysid.pipeline import identify
from intervalsysid.run_folder import RunSettings, settings_used, write_run


@pytest.fixture(scope="module")
def record_csv(tmp_path_factory):
    path = tmp_path_factory.mktemp("data") / "mm.csv"
    write_csv(path, minimast.generate(seed=1).data)
    return path


def _folder(path):
    files = sorted(p.name for p in path.iterdir())
    rec = json.loads((path / "result.json").read_text())
    rec.pop("provenance")
    return files, rec, (path / "settings.toml").read_text()


def test_write_run_from_python_is_what_run_writes(run_cli, record_csv, tmp_path):
    args = ["--order", "6", "--ranges", "0.6:1.0,4.2:4.5", "--bound", "5e-8", "--bootstrap", "20"]
    # No figures on either side: the demo's test below compares folders with their figures.
    out = ("--out", tmp_path / "cli", "-q", "--figures", "none")
    r = run_cli("run", record_csv, *args, "--calibration", "loo", *out)
    assert r.code == 0, r.err
    data = isd.DataSettings(str(record_csv))
    ident = isd.IdentifySettings(6)
    unc = isd.UncertaintySettings(
        ranges=((0.6, 1.0), (4.2, 4.5)), bound=5e-8, bootstrap=20, calibration="loo"
    )
    result = isd.quantify(data.load(), ident, unc)
    write_run(tmp_path / "py", result, RunSettings(ident, unc, data=data), figures="none")
    assert _folder(tmp_path / "py") == _folder(tmp_path / "cli")


def test_write_run_of_the_demo_is_what_demo_writes(run_cli, tmp_path):
    r = run_cli("demo", "minimast", "--seed", "2", "--bootstrap", "0", "--out", tmp_path / "cli")
    assert r.code == 0, r.err
    bench = isd.BenchmarkSettings(seed=2)
    ident = isd.IdentifySettings(6, num_degree=5)
    unc = isd.UncertaintySettings(bound=paper_bound(), bootstrap=0)
    demo = minimast_demo(bench, ident, unc)
    write_run(tmp_path / "py", demo.result, RunSettings(ident, unc, benchmark=demo.settings), demo)
    files, rec, toml = _folder(tmp_path / "py")
    assert (files, rec, toml) == _folder(tmp_path / "cli")
    assert "data.csv" in files and "report.html" in files and "model.mat" in files


def test_write_run_of_an_identification(run_cli, record_csv, tmp_path):
    r = run_cli("identify", record_csv, "--order", "6", "--out", tmp_path / "cli", "-q")
    assert r.code == 0, r.err
    data = isd.DataSettings(str(record_csv))
    result = identify(data.load(), isd.IdentifySettings(6))
    out = write_run(tmp_path / "py", result, RunSettings(isd.IdentifySettings(6), data=data))
    assert out == (tmp_path / "py").resolve()
    assert _folder(tmp_path / "py") == _folder(tmp_path / "cli")


def test_write_run_keeps_the_folder_rules(record_csv, tmp_path):
    data = isd.DataSettings(str(record_csv))
    result = identify(data.load(), isd.IdentifySettings(6))
    settings = RunSettings(isd.IdentifySettings(6), data=data)
    write_run(tmp_path / "a", result, settings)
    with pytest.raises(isd.InputError, match="already holds a result"):
        write_run(tmp_path / "a", result, settings)
    write_run(tmp_path / "a", result, settings, force=True)
    with pytest.raises(isd.InputError, match="holds the input"):
        write_run(record_csv.parent, result, settings, force=True)


def test_settings_used_are_in_the_command_order(minimast_run):
    ident = isd.IdentifySettings(6, num_degree=5)
    used = settings_used(
        RunSettings(ident, minimast_run.settings, data=isd.DataSettings("x.csv")), minimast_run
    )
    assert list(used)[:6] == ["data", "dt", "inputs", "outputs", "time_col", "order"]
    assert list(used)[-3:] == ["calibration", "inner_bootstrap", "calibration_draws"]
    assert used["level"] == minimast_run.selection.level and used["observer_order"] == 24
    assert used["ranges"] is None and used["auto_ranges"] is False


def test_figures_in_png_alone_or_none(run_cli, record_csv, minimast_run, tmp_path):
    args = ["--order", "6", "--ranges", "0.6:1.0", "--bound", "5e-8", "--bootstrap", "0"]
    r = run_cli("run", record_csv, *args, "--figures", "png", "--out", tmp_path / "png", "-q")
    assert r.code == 0, r.err
    names = {p.name for p in (tmp_path / "png").iterdir()}
    assert "envelope_discrete_structure2.png" in names and not any(
        n.endswith(".svg") for n in names
    )
    r = run_cli("run", record_csv, *args, "--figures", "none", "--out", tmp_path / "none", "-q")
    assert r.code == 0, r.err
    files, rec, toml = _folder(tmp_path / "none")
    assert not any(n.endswith((".png", ".svg")) for n in files)
    assert {"result.json", "report.html", "model.mat"} <= set(files)
    assert "--figures none" in (tmp_path / "none" / "report.html").read_text()
    assert "figures" not in toml  # how to write the outputs, not what to compute
    # The numbers do not depend on the figures.
    assert rec["families"] == _folder(tmp_path / "png")[1]["families"]
    r = run_cli("run", record_csv, *args, "--figures", "eps", "--out", tmp_path / "x", "-q")
    assert r.code == 2 and "'eps' is not one of 'all', 'png', 'none'" in r.err
    with pytest.raises(isd.InputError, match="unknown figures 'eps': use all, png, none"):
        write_run(
            tmp_path / "y",
            minimast_run,
            RunSettings(isd.IdentifySettings(6)),
            figures="eps",
        )
    assert not (tmp_path / "y").exists()
