"""intervalsysid batch (batch.py and the command): many records, one run folder each, a summary."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest

from intervalsysid import examples
from intervalsysid.batch import find_records, read_manifest, summary_row
from intervalsysid.campaign import TaskStore
from intervalsysid.errors import InputError


def daisy_manifest(folder: Path, write_csv) -> Path:
    """The three DaISy records of the shipped manifest (docs/real-data.md) and two
    Mini-Mast records."""
    text = ""
    for rec in read_manifest(examples.daisy_batch_path()):
        flexible = "flexible" in rec.name
        # A name that would climb out of runs/ (it must be sanitised).
        name = "../flexible structure" if flexible else rec.name
        text += f'[[record]]\ndata = "{rec.data}"\nname = "{name}"\n'
        settings = dict(rec.overrides)
        # Strictly proper, whatever the settings file (fast.toml's num_degree is Mini-Mast's).
        settings.setdefault("num_degree", settings["order"] - 1)
        if flexible:  # quicker: the order the diagram's rule suggests, no calibrated family
            settings.update(
                order=8, num_degree=7, bootstrap=0
            )  # (its row has no calibrated columns)
        text += "".join(f"{k} = {json.dumps(v)}\n" for k, v in settings.items()) + "\n"
    for seed in (1, 2):
        write_csv(folder / f"minimast_{seed}.csv", seed)
        text += f'[[record]]\ndata = "minimast_{seed}.csv"\n\n'
    path = folder / "manifest.toml"
    path.write_text(text)
    return path


def test_the_shipped_daisy_manifest_names_the_three_records():
    records = read_manifest(examples.daisy_batch_path())
    assert [r.name for r in records] == ["robot_arm", "CD_player_1-_1", "flexible_structure"]
    assert all(r.data.is_file() for r in records)
    assert [r.overrides["order"] for r in records] == [6, 8, 20]


@pytest.fixture(scope="module")
def batch(tmp_path_factory, minimast_csv, fast_run_settings):
    """One batch over the three DaISy records and two Mini-Mast records, in this process."""
    from intervalsysid.cli import main

    folder = tmp_path_factory.mktemp("batch")
    manifest = daisy_manifest(folder, minimast_csv)
    (folder / "fast.toml").write_text(fast_run_settings)
    out = folder / "out"
    args = ["batch", "--manifest", manifest, "--settings", folder / "fast.toml", "--out", out]
    args += ["--workers", "1", "--figures", "none", "--quiet"]
    code = main([str(a) for a in args])
    return folder, out, args, code


def _rows(out: Path) -> list[dict[str, str]]:
    with open(out / "summary.csv", newline="") as f:
        return list(csv.DictReader(f))


def test_every_record_gets_its_run_folder_and_a_row(batch):
    folder, out, _, code = batch
    assert code == 0
    rows = _rows(out)
    names = [r["record"] for r in rows]
    # Names from the manifest, sanitised ("../flexible structure" stays inside runs/).
    assert names == [
        "robot_arm",
        "CD_player_1-_1",
        "flexible_structure",
        "minimast_1",
        "minimast_2",
    ]
    by = {r["record"]: r for r in rows}
    # The CD-player record gives no usable model (docs/real-data.md): recorded, not fatal.
    assert by["CD_player_1-_1"]["status"] == "failed"
    assert by["CD_player_1-_1"]["error"].startswith("error: no identified mode has a model error")
    for name in ("robot_arm", "flexible_structure", "minimast_1", "minimast_2"):
        row = by[name]
        assert row["status"] == "ok", row["error"]
        assert (out / "runs" / name / "result.json").is_file()
        result = json.loads((out / "runs" / name / "result.json").read_text())
        assert int(row["order"]) == result["nominal"]["order"]
        assert row["discrete_structure2.stable"] in ("yes", "no")
        assert float(row["discrete_structure2.margin"]) > 0
        assert float(row["fit_percent_min"]) == pytest.approx(min(result["fit_percent"]), rel=1e-5)
    assert by["robot_arm"]["order"] == "6" and by["flexible_structure"]["order"] == "8"
    # The benchmark's records hold a stable, narrow structure-2 family; the width is there.
    assert by["minimast_1"]["discrete_structure2.stable"] == "yes"
    assert 0 < float(by["minimast_1"]["discrete_structure2.width"]) < 20
    assert not (folder / "flexible structure").exists()
    assert sorted(p.name for p in (out / "runs").iterdir()) == sorted(
        n for n in names if n != "CD_player_1-_1"
    )
    page = (out / "summary.html").read_text()
    assert "CD_player_1-_1" in page and "&gt;" not in page.split("<table>")[0]
    assert '<a href="runs/minimast_1/report.html">' in page
    summary = json.loads((out / "summary.json").read_text())
    assert [r["record"] for r in summary["records"]] == names


def test_the_rows_come_from_the_run_folders_alone(batch):
    _, out, _, _ = batch
    row = summary_row("minimast_1", out / "runs" / "minimast_1")
    stored = json.loads((out / "tasks" / "minimast_1.json").read_text())["result"]
    assert {k: v for k, v in stored.items() if k != "fingerprint"} == row


def test_merged_shards_of_a_batch_hold_its_tasks_and_run_folders(batch, run_cli, tmp_path):
    _, out, _, _ = batch
    merged = tmp_path / "merged"
    r = run_cli("merge-stores", out, "--out", merged)
    assert r.code == 0, r.err
    assert "5 task(s) and 4 run folder(s) added" in r.out  # the failed record has no folder
    runs = sorted(p.name for p in (out / "runs").iterdir() if p.is_dir())
    assert sorted(p.name for p in (merged / "runs").iterdir()) == runs
    for name in runs:
        a, b = (d / "runs" / name / "result.json" for d in (out, merged))
        assert a.read_bytes() == b.read_bytes()
    assert TaskStore(merged).results() == TaskStore(out).results()
    again = run_cli("merge-stores", out, "--out", merged)
    assert again.code == 0 and "0 task(s) added" in again.out  # nothing twice
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "notes.txt").write_text("mine")
    r = run_cli("merge-stores", out, "--out", tmp_path / "other")
    assert r.code == 2 and "not a campaign's" in r.err
    assert [p.name for p in (tmp_path / "other").iterdir()] == ["notes.txt"]
    r = run_cli("merge-stores", tmp_path / "other", "--out", merged)
    assert r.code == 2 and "no tasks/ folder" in r.err


def test_a_rerun_resumes_and_a_changed_setting_reruns_its_record(batch, run_cli):
    folder, out, args, _ = batch
    before = {p.name: p.stat().st_mtime_ns for p in (out / "tasks").glob("*.json")}
    again = run_cli(*[a for a in args if a != "--quiet"])
    assert again.code == 0
    assert "1 task(s) computed (1 failed), 4 found finished" in again.out
    # Only the failed record was tried again (its task file rewritten).
    after = {p.name: p.stat().st_mtime_ns for p in (out / "tasks").glob("*.json")}
    changed = {k for k in after if after[k] != before.get(k)}
    assert changed == {"CD_player_1-_1.json"}
    # A record whose settings changed runs again; the others stay as they were.
    manifest = folder / "manifest.toml"
    text = manifest.read_text().replace(
        'data = "minimast_2.csv"', 'data = "minimast_2.csv"\nbound = 1e-7'
    )
    manifest.write_text(text)
    third = run_cli(*[a for a in args if a != "--quiet"])
    assert third.code == 0 and "2 task(s) computed (1 failed), 3 found finished" in third.out
    last = {p.name: p.stat().st_mtime_ns for p in (out / "tasks").glob("*.json")}
    assert {k for k in last if last[k] != after[k]} == {"minimast_2.json", "CD_player_1-_1.json"}
    result = json.loads((out / "runs" / "minimast_2" / "result.json").read_text())
    assert result["settings"]["bound"] == 1e-7


def test_records_from_folders_globs_and_manifests(tmp_path):
    for n in ("b.csv", "a.mat", "skip.md", "c d.txt"):
        (tmp_path / n).write_text("x")
    assert [r.name for r in find_records([tmp_path])] == ["a", "b", "c_d"]
    assert [r.data.name for r in find_records([str(tmp_path / "*.csv")])] == ["b.csv"]
    # The same stem twice gets a suffix; a manifest's names are sanitised.
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "b.csv").write_text("x")
    recs = find_records([tmp_path / "b.csv", tmp_path / "sub" / "b.csv"])
    assert [r.name for r in recs] == ["b", "b-2"]
    (tmp_path / "m.json").write_text(
        json.dumps({"record": [{"data": "b.csv", "name": "/etc/passwd", "order": 4}]})
    )
    (rec,) = read_manifest(tmp_path / "m.json")
    assert rec.name == "etc_passwd" and rec.data == tmp_path / "b.csv"
    assert dict(rec.overrides) == {"order": 4}


@pytest.mark.parametrize(
    "content, message",
    [
        ("", "lists no record"),
        ("[[record]]\norder = 4\n", "record 1 of manifest"),
        ("[[record]\n", "is not valid TOML"),
    ],
)
def test_a_bad_manifest_is_refused_in_one_line(tmp_path, content, message):
    (tmp_path / "m.toml").write_text(content)
    with pytest.raises(InputError, match=message):
        read_manifest(tmp_path / "m.toml")


def test_bad_batches_are_refused_before_any_record_runs(run_cli, tmp_path, minimast_csv):
    minimast_csv(tmp_path / "r.csv", 1, samples=500)
    (tmp_path / "s.toml").write_text("bootstrap = 20\n")  # no order
    r = run_cli(
        "batch", tmp_path / "r.csv", "--settings", tmp_path / "s.toml", "--out", tmp_path / "o"
    )
    assert r.code == 2 and "record 'r'" in r.err and "--order" in r.err
    assert not (tmp_path / "o").exists()
    (tmp_path / "s.toml").write_text("order = 6\ncolour = 1\n")
    r = run_cli(
        "batch", tmp_path / "r.csv", "--settings", tmp_path / "s.toml", "--out", tmp_path / "o"
    )
    assert r.code == 2 and "unknown setting 'colour'" in r.err
    r = run_cli("batch", tmp_path / "nothing*.csv", "--out", tmp_path / "o")
    assert r.code == 2 and "no file matches" in r.err
    # A folder that is not a batch's is not written into.
    other = tmp_path / "other"
    other.mkdir()
    (other / "keep.txt").write_text("mine")
    (tmp_path / "s.toml").write_text("order = 6\n")
    r = run_cli("batch", tmp_path / "r.csv", "--settings", tmp_path / "s.toml", "--out", other)
    assert r.code == 2 and "not a batch's" in r.err
    assert sorted(p.name for p in other.iterdir()) == ["keep.txt"]
    (tmp_path / "d.toml").write_text('order = 6\ndata = "x.csv"\n')
    r = run_cli(
        "batch", tmp_path / "r.csv", "--settings", tmp_path / "d.toml", "--out", tmp_path / "o"
    )
    assert r.code == 2 and "remove 'data'" in r.err
