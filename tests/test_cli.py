"""The command line: the demo, identify, and one clear line for every bad input."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from intervalsysid.data import write_csv
from intervalsysid.examples import minimast
from intervalsysid.schemas import validate


@pytest.fixture(scope="module")
def demo_csv(tmp_path_factory):
    path = tmp_path_factory.mktemp("data") / "minimast.csv"
    write_csv(path, minimast.generate(seed=1).data)
    return path


@pytest.fixture(scope="module")
def noise_free_csv(tmp_path_factory):
    path = tmp_path_factory.mktemp("data") / "clean.csv"
    write_csv(path, minimast.generate(seed=1, process_noise_std=0, measurement_noise_std=0).data)
    return path


def test_demo_writes_data_and_result(run_cli, tmp_path):
    out = tmp_path / "run"
    r = run_cli("demo", "minimast", "--seed", "3", "--out", out)
    assert r.code == 0, r.err
    assert "Identified modes" in r.out and "Simulation fit" in r.out
    names = {p.name for p in out.iterdir()}
    assert {"data.csv", "result.json", "report.html", "model.mat", "settings.toml"} <= names
    for fig in (
        "error",
        "fit",
        "noise",
        "envelope_discrete_structure2",
        "clusters_discrete_structure2",
    ):
        assert {f"{fig}.png", f"{fig}.svg"} <= names
    rec = json.loads((out / "result.json").read_text())
    validate("result", rec)
    assert rec["schema"].startswith("intervalsysid.result/")
    assert rec["data"]["samples"] == 2000 and rec["data"]["dt"] == 0.02
    nom = rec["nominal"]
    assert nom["den"][0] == 1.0 and len(nom["den"]) == 7 and len(nom["num"]) == 6
    assert len(nom["modes"]) == 3
    for mode in nom["modes"]:
        assert len(mode["pole"]) == 2 and 0 < mode["damping_ratio"] < 0.05
    assert rec["fit_percent"][0] > 90
    assert max(rec["benchmark"]["pole_error"]) < 1e-3
    assert rec["benchmark"]["seed"] == 3


def test_identify_on_a_csv(run_cli, demo_csv, tmp_path):
    out = tmp_path / "id"
    r = run_cli("identify", demo_csv, "--order", "6", "--out", out, "--timings")
    assert r.code == 0, r.err
    assert "ms  total" in r.out
    rec = json.loads((out / "result.json").read_text())
    validate("result", rec)
    assert rec["command"] == "identify"
    assert rec["nominal"]["num_degree"] == 5  # D found insignificant
    assert rec["data"]["source"] == "minimast.csv"  # no directories outside provenance
    assert rec["provenance"]["data_path"].endswith("minimast.csv")


def test_python_dash_m_and_help():
    r = subprocess.run(
        [sys.executable, "-m", "intervalsysid", "--help"], capture_output=True, text=True
    )
    assert r.returncode == 0 and "identify" in r.stdout and "demo" in r.stdout


def test_output_folder_is_refused_then_replaced_with_force(run_cli, demo_csv, tmp_path):
    out = tmp_path / "o"
    assert run_cli("identify", demo_csv, "--order", "6", "--out", out).code == 0
    first = (out / "result.json").read_bytes()
    r = run_cli("identify", demo_csv, "--order", "4", "--out", out)
    assert r.code == 2 and "--force" in r.err
    assert (out / "result.json").read_bytes() == first
    r = run_cli("identify", demo_csv, "--order", "4", "--out", out, "--force")
    assert r.code == 0
    assert json.loads((out / "result.json").read_text())["nominal"]["order"] == 4
    # a failing run with --force leaves the previous result in place
    r = run_cli("identify", demo_csv, "--order", "0", "--out", out, "--force")
    assert r.code == 2
    assert json.loads((out / "result.json").read_text())["nominal"]["order"] == 4
    assert [p.name for p in tmp_path.iterdir()] == ["o"]  # no temporary folders left


def test_debug_shows_the_traceback(run_cli, tmp_path, demo_csv):
    r = run_cli("identify", demo_csv, "--order", "0", "--out", tmp_path / "x", "--debug")
    assert r.code == 2
    assert "Traceback" in r.err and r.err.strip().splitlines()[-1].startswith("error: ")


def test_mat_file_identification_from_the_command_line(run_cli, tmp_path):
    from importlib import resources

    path = resources.files("intervalsysid.examples").joinpath("data/robot_arm_dat.mat")
    r = run_cli(
        "identify",
        path,
        "--input",
        "robot_arm_dat:1",
        "--output",
        "robot_arm_dat:2",
        "--dt",
        "1",
        "--order",
        "6",
        "--out",
        tmp_path / "arm",
        "-q",
    )
    assert r.code == 0, r.err
    assert r.out == ""
    rec = json.loads((tmp_path / "arm" / "result.json").read_text())
    assert rec["nominal"]["stable"] and rec["fit_percent"][0] > 80


def test_interrupt_leaves_nothing(run_cli, tmp_path, demo_csv, monkeypatch):
    import intervalsysid.stages as stages

    def boom(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(stages, "fit_percent", boom)
    r = run_cli("identify", demo_csv, "--order", "6", "--out", tmp_path / "x")
    assert r.code == 130 and "interrupted" in r.err
    assert list(tmp_path.iterdir()) == []


def test_mimo_identify_from_npz(run_cli, tmp_path):
    rng = np.random.default_rng(5)
    A = np.diag([0.9, -0.5, 0.7])
    B = rng.standard_normal((3, 2))
    C = rng.standard_normal((2, 3))
    u = rng.standard_normal((800, 2))
    from intervalsysid.simulate import simulate

    y = simulate(A, B, C, np.zeros((2, 2)), u)
    np.savez(tmp_path / "m.npz", u=u, y=y, dt=0.1)
    r = run_cli("identify", tmp_path / "m.npz", "--order", "3", "--out", tmp_path / "o")
    assert r.code == 0, r.err
    rec = json.loads((tmp_path / "o" / "result.json").read_text())
    validate("result", rec)
    assert np.array(rec["nominal"]["num"]).shape == (2, 2, 3)
    assert rec["nominal"]["parameters"] is None
    poles = sorted(p[0] for p in rec["nominal"]["poles"])
    np.testing.assert_allclose(poles, [-0.5, 0.7, 0.9], atol=1e-8)


def test_run_writes_the_whole_record(run_cli, demo_csv, tmp_path):
    out = tmp_path / "run"
    r = run_cli(
        "run",
        demo_csv,
        "--order",
        "6",
        "--num-degree",
        "5",
        "--ranges",
        "0.6:1.0,4.2:4.5,5.9:6.4",
        "--bound",
        "5e-8",
        "--figures",
        "none",  # the record is checked here; the demo's test checks the figures
        "--out",
        out,
    )
    assert r.code == 0, r.err
    assert "Parametric uncertainty" in r.out
    rec = json.loads((out / "result.json").read_text())
    for key in (
        "error_spectrum",
        "selected",
        "realizations",
        "families",
        "structure2_singular_values",
        "structure3",
        "continuous_nominal",
    ):
        assert key in rec, key
    assert rec["settings"]["ranges"] == [[0.6, 1.0], [4.2, 4.5], [5.9, 6.4]]
    assert rec["settings"]["weighting"] == "sk"
    es = rec["error_spectrum"]
    assert len(es["frequency_hz"]) == 1001 and len(es["g_e"]) == 1001
    sel = rec["selected"]
    assert sel["n_points"] == len(sel["index"]) == len(sel["frequency_hz"])
    real = rec["realizations"]
    assert len(real["delta_p"]) == real["n_points"] == len(real["mu"]) == len(real["perp_ratio"])
    assert all(len(row) == 12 for row in real["delta_p"])
    assert max(real["fit_error"]) < 1e-9
    assert sorted(rec["families"]) == [
        "continuous_calibrated",
        "continuous_structure1",
        "continuous_structure2",
        "discrete_calibrated",
        "discrete_structure1",
        "discrete_structure2",
    ]
    fam = rec["families"]["discrete_structure2"]
    assert fam["domain"] == "z" and fam["dt"] == pytest.approx(0.02)
    assert len(rec["structure2_singular_values"]["den"]) == 6


def test_run_with_automatic_ranges_and_levy(run_cli, demo_csv, tmp_path):
    r = run_cli(
        "run",
        demo_csv,
        "--order",
        "6",
        "--auto-ranges",
        "--weighting",
        "levy",
        "--out",
        tmp_path / "a",
        "-q",
        "--figures",
        "none",
    )
    assert r.code == 0, r.err
    rec = json.loads((tmp_path / "a" / "result.json").read_text())
    assert rec["selected"]["method"] == "auto" and len(rec["selected"]["ranges"]) == 3
    assert rec["realizations"]["weighting"] == "levy"
    # the default level: five times the median |g_e|
    ge = np.array([g for g in rec["error_spectrum"]["g_e"][1:] if g is not None])
    assert rec["selected"]["level"] == pytest.approx(5 * np.median(np.hypot(ge[:, 0], ge[:, 1])))


def test_run_on_dependent_inputs_says_why_with_the_fix(run_cli, tmp_path):
    # Two inputs driven by one signal: no spectrum can tell their effects apart.
    rng = np.random.default_rng(0)
    u = rng.standard_normal((600, 1))
    np.savez(tmp_path / "m.npz", u=np.hstack([u, -u]), y=rng.standard_normal((600, 1)), dt=0.1)
    r = run_cli(
        "run", tmp_path / "m.npz", "--order", "2", "--bootstrap", "0", "--out", tmp_path / "o"
    )
    assert r.code == 2 and "not independently excited" in r.err
    assert "record one experiment per shaker" in r.err
    assert not (tmp_path / "o").exists()


# ------------------------------------------------------------------ hostile but valid input
def _files_outside(root: Path, out: Path) -> dict[str, tuple[int, int]]:
    return {
        str(p): (p.stat().st_size, p.stat().st_mtime_ns)
        for p in root.rglob("*")
        if p.is_file() and out not in p.parents
    }


def test_family_names_from_a_file_never_become_paths(run_cli, tmp_path):
    fam = {
        "domain": "z",
        "dt": 0.1,
        "numerator": [1.0],
        "denominator": {"nominal": [1.0, -0.5], "basis": [[0, 1]], "lower": [-0.1], "upper": [0.1]},
    }
    victim = tmp_path / "some" / "dir"
    victim.mkdir(parents=True)
    (victim / "victim.png").write_text("precious")
    (victim / "victim.svg").write_text("precious")
    names = [
        f"{victim}/victim.x",  # with_suffix once turned this into victim.png
        "../../escaped",
        "a/b/does/not/exist",
        "plant $\\frac{a}{$ v2",  # invalid mathtext as a title
        "[bold]markup[/]",
        "ok",
    ]
    src = tmp_path / "families.json"
    src.write_text(json.dumps({"families": {n: fam for n in names}}))
    out = tmp_path / "run" / "analysis"
    before = _files_outside(tmp_path, out)
    r = run_cli("analyze", src, "--out", out, "--freq-hz", "0.1:5:50")
    assert r.code == 0, r.err
    assert _files_outside(tmp_path, out) == before  # nothing outside --out touched
    assert (victim / "victim.png").read_text() == "precious"
    assert not list(tmp_path.parent.glob("escaped*"))
    rec = json.loads((out / "analysis.json").read_text())
    validate("analysis", rec)
    assert list(rec["families"]) == names  # the names are kept as data
    stems = [rec["families"][n]["figures"][0].removesuffix("_envelope") for n in names]
    assert len(set(stems)) == len(names)
    for stem in stems:
        assert (out / f"{stem}_envelope.png").is_file() and "/" not in stem
    assert "[bold]markup[/]" in r.out  # printed as written, not as markup


def test_markup_in_a_column_name_and_in_out_is_printed_as_written(run_cli, tmp_path):
    rng = np.random.default_rng(0)
    lines = ["t,u,y[/]"] + [f"{k * 0.1},{rng.standard_normal()},{k % 3}" for k in range(200)]
    (tmp_path / "m.csv").write_text("\n".join(lines))
    out = tmp_path / "res[/]x"
    r = run_cli("identify", tmp_path / "m.csv", "--output", "y[/]", "--order", "2", "--out", out)
    assert r.code == 0, r.err
    assert "y[/] " in r.out and "res[/]x" in r.out
    assert (out / "result.json").exists()


def test_settings_with_control_characters_read_back(run_cli, tmp_path):
    # A variable name read from an .npz file may hold a newline: settings.toml must still
    # be valid TOML that --config reads back.
    rng = np.random.default_rng(0)
    np.savez(
        tmp_path / "d.npz",
        **{"in\nput": rng.standard_normal(300), "y\x01": rng.standard_normal(300)},
    )
    args = ["--input", "in\nput", "--output", "y\x01", "--dt", "0.1", "--order", "2"]
    r = run_cli("identify", tmp_path / "d.npz", *args, "--out", tmp_path / "a", "-q")
    assert r.code == 0, r.err
    r = run_cli("identify", "--config", tmp_path / "a" / "settings.toml", "--out", tmp_path / "b")
    assert r.code == 0, r.err
    a = json.loads((tmp_path / "a" / "result.json").read_text())
    b = json.loads((tmp_path / "b" / "result.json").read_text())
    assert b["data"]["inputs"] == ["in\nput"] and b["data"]["outputs"] == ["y\x01"]
    assert a["nominal"]["den"] == b["nominal"]["den"] and a["nominal"]["num"] == b["nominal"]["num"]


def test_running_out_of_memory_is_reported_as_such(run_cli, demo_csv, tmp_path, monkeypatch):
    from intervalsysid import stages

    def exhausted(*args, **kwargs):
        raise MemoryError("Unable to allocate 9.3 GiB for an array")

    monkeypatch.setattr(stages, "identify_nominal", exhausted)
    r = run_cli("identify", demo_csv, "--order", "6", "--out", tmp_path / "o")
    assert r.code == 2, r.err
    assert r.err.strip().splitlines() == [
        "error: out of memory (Unable to allocate 9.3 GiB for an array): the run needs more "
        "memory than this machine has free; shorten the record, lower --order or --bootstrap, "
        "or use a machine with more memory"
    ]
    assert not (tmp_path / "o").exists()
