"""Campaigns (campaign.py): stored task by task, resumable, mergeable, the same on a cluster."""

from __future__ import annotations

import json
import math
import os
import signal
import time

import pytest

from intervalsysid.campaign import (
    STUDY_FAMILIES,
    TaskStore,
    dask_executor,
    minimast_seed,
    modal_seed,
    run_campaign,
    study_summary,
    task_key,
)
from intervalsysid.errors import InputError


def _seeds(seeds, noise=1.0):
    return {task_key("noise", noise, "seed", s): (s, 0, noise) for s in seeds}


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    """Three seeds of the Mini-Mast study (the paper's four families), one after the other."""
    store = TaskStore(tmp_path_factory.mktemp("serial"))
    report = run_campaign(_seeds(range(3)), minimast_seed, store)
    assert (report.found, report.computed, report.failed) == (0, 3, 0)
    return store


def test_a_local_dask_cluster_gives_the_serial_summary_and_survives_a_killed_worker(
    serial, tmp_path, minimast_csv, fast_run_settings
):
    from intervalsysid.cli import main

    store = TaskStore(tmp_path / "dask")
    slow = TaskStore(tmp_path / "slow")
    tasks = {task_key("t", k): (0.4,) for k in range(8)}
    for seed in (1, 2):
        minimast_csv(tmp_path / f"r{seed}.csv", seed, samples=600)
    (tmp_path / "fast.toml").write_text(fast_run_settings)
    batch = [str(tmp_path / f"r{seed}.csv") for seed in (1, 2)]
    batch += ["--settings", str(tmp_path / "fast.toml"), "--figures", "none", "--quiet"]
    assert main(["batch", *batch, "--out", str(tmp_path / "b1"), "--workers", "1"]) == 0
    modal_args = (0, 0, 1.0, "double", "leverage", None, None, 2048)
    with dask_executor(workers=2) as ex:
        report = run_campaign(_seeds(range(3)), minimast_seed, store, ex)
        # A seed of the modal (2 x 6) study on a worker: this process's result, exactly.
        modal_store = TaskStore(tmp_path / "modal")
        run_campaign({"modal-0": modal_args}, modal_seed, modal_store, ex)
        # The batch command against the cluster's scheduler: the same summary.
        address = ex.client.scheduler.address
        assert main(["batch", *batch, "--out", str(tmp_path / "b2"), "--scheduler", address]) == 0
        # The study command against the same scheduler: the serial run's seeds.
        study = ["study", "--seeds", "0:2", "--bootstrap", "0", "-q", "--scheduler", address]
        assert main([*study, "--out", str(tmp_path / "st")]) == 0
        # A run's redraws and analyses on the cluster: the run of this process, exactly.
        one_run = [str(tmp_path / "r1.csv"), "--config", str(tmp_path / "fast.toml")]
        one_run += ["--figures", "none", "-q"]
        assert main(["run", *one_run, "--out", str(tmp_path / "rd"), "--scheduler", address]) == 0
        # Then one of the two workers is killed while a campaign runs: its task is
        # rescheduled and every task finishes.
        pids = ex.client.run(os.getpid)  # worker address -> process id

        def kill_one(done, total):
            if done == 1:
                os.kill(next(iter(pids.values())), signal.SIGKILL)

        t0 = time.perf_counter()
        killed = run_campaign(tasks, time.sleep, slow, ex, progress=kill_one)
    assert report.computed == 3 and report.failed == 0
    assert store.results() == serial.results()
    studied = list(TaskStore(tmp_path / "st").results().values())
    assert studied == list(serial.results().values())[:2]
    assert modal_store.results() == {"modal-0": json.loads(json.dumps(modal_seed(*modal_args)))}
    summary = study_summary(store)
    assert summary == study_summary(serial)
    table = summary["settings"]["1.0"]
    assert table["seeds"] == 3 and table["families"]["discrete_structure2"]["seeds"] == 3
    assert 0 < table["median_max_pole_error"] < 1e-3
    assert killed.computed == 8 and killed.failed == 0 and len(slow.results()) == 8
    assert time.perf_counter() - t0 < 120
    assert main(["run", *one_run, "--out", str(tmp_path / "rl"), "--jobs", "1"]) == 0
    here, there = (json.loads((tmp_path / d / "result.json").read_text()) for d in ("rl", "rd"))
    for key in ("families", "calibration", "analysis"):
        assert here[key] == there[key], key
    one, two = ((tmp_path / b / "summary.csv").read_text() for b in ("b1", "b2"))
    assert one == two and one.count("\n") == 3 and ",failed," not in one


def test_an_interrupted_campaign_resumes_without_running_a_task_twice(tmp_path):
    store = TaskStore(tmp_path / "s")
    tasks = {task_key("x", k): (float(k),) for k in range(6)}

    def stop_after_two(done, total):
        if done == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_campaign(tasks, math.sqrt, store, progress=stop_after_two)
    assert len(store.keys()) == 2  # what finished is kept
    kept = {p.name: p.stat().st_mtime_ns for p in store.tasks.iterdir()}
    report = run_campaign(tasks, math.sqrt, store)
    assert (report.found, report.computed) == (2, 4)
    now = {p.name: p.stat().st_mtime_ns for p in store.tasks.glob("*.json")}
    assert all(now[name] == t for name, t in kept.items())  # not run again
    assert store.results() == {k: math.sqrt(a[0]) for k, a in tasks.items()}
    assert not list(store.tasks.glob(".*.tmp"))  # no half-written file left


def test_shards_merge_into_the_single_run(serial, tmp_path):
    # Two overlapping shards of the serial run (as two machines would have stored them).
    a, b, merged = (TaskStore(tmp_path / n) for n in ("a", "b", "m"))
    keys = serial.keys()
    for shard, part in ((a, keys[:2]), (b, keys[1:])):
        for key in part:
            shard.put(key, {k: v for k, v in serial.get(key).items() if k != "key"})
    assert merged.merge(a) == 2 and merged.merge(b) == 1
    assert merged.results() == serial.results()
    assert study_summary(merged) == study_summary(serial)
    other = TaskStore(tmp_path / "o")
    other.put(keys[0], {"status": "ok", "result": {"changed": True}})
    with pytest.raises(InputError, match="different results .* merge stores of one campaign"):
        merged.merge(other)


def test_a_failing_task_is_recorded_and_the_campaign_goes_on(tmp_path):
    store = TaskStore(tmp_path)
    tasks = {task_key("x", k): (v,) for k, v in enumerate([4.0, -1.0, 9.0])}
    report = run_campaign(tasks, math.sqrt, store)
    assert (report.computed, report.failed) == (3, 1)
    assert store.results() == {"x-0000000": 2.0, "x-0000002": 3.0}
    assert store.failures() == {"x-0000001": "ValueError: math domain error"}
    # Resumed, a failure stays (it would fail again) unless asked to retry it.
    assert run_campaign(tasks, math.sqrt, store).computed == 0
    assert run_campaign(tasks, math.sqrt, store, retry_failed=True).computed == 1
    with pytest.raises(InputError, match="not file-safe"):
        task_key("../x")


def test_the_study_command_stores_resumes_and_summarises(run_cli, serial, tmp_path):
    import json

    # Two shards (as two machines would run them), merged, then the whole study on the
    # merged store: nothing left to compute, and the single run's summary.
    shard = ("study", "--bootstrap", "0", "--workers", "1", "-q")
    for seeds, name in (("0:2", "a"), ("2:3", "b")):
        r = run_cli(*shard, "--seeds", seeds, "--out", tmp_path / name)
        assert r.code == 0, r.err
    r = run_cli("merge-stores", tmp_path / "a", tmp_path / "b", "--out", tmp_path / "st")
    assert r.code == 0 and "3 finished and 0 failed task(s)" in r.out, r.err
    args = ("study", "--seeds", "0:3", "--bootstrap", "0", "--workers", "1")
    r = run_cli(*args, "--out", tmp_path / "st")
    assert r.code == 0 and "0 task(s) computed (0 failed), 3 found finished" in r.out
    summary = json.loads((tmp_path / "st" / "summary.json").read_text())
    how = summary.pop("study")  # how it was produced, and the table of the tasks alone
    assert how["benchmark"] == "minimast" and how["seeds"] == [0, 3] and how["bootstrap"] == 0
    assert summary == study_summary(serial)  # the same seeds as the module's campaign
    assert (tmp_path / "st" / "coverage.png").is_file()
    r = run_cli("study", "--seeds", "5:2", "--out", tmp_path / "x")
    assert r.code == 2 and "--seeds 5:2 holds no seed" in r.err
    r = run_cli("study", "--seeds", "0:1", "--levels", "0.9,1.5", "--out", tmp_path / "x")
    assert r.code == 2 and "strictly between 0 and 1" in r.err
    r = run_cli("study", "--families", "discrete_structure9", "--out", tmp_path / "x")
    assert r.code == 2 and "discrete_structure9 is not a family of the study" in r.err
    # With the calibrated families: their calibration curve, in the summary and a figure.
    cal = ("study", "--seeds", "0:2", "--bootstrap", "20", "--calibration", "loo")
    r = run_cli(*cal, "--workers", "1", "--levels", "0.8,0.95", "--out", tmp_path / "cal")
    assert r.code == 0, r.err
    assert "discrete_calibrated, stated -> delivered: 80 % ->" in r.out
    table = json.loads((tmp_path / "cal" / "summary.json").read_text())["settings"]["1.0"]
    curve = table["calibration_curve"]["discrete_calibrated"]
    assert curve["levels"] == [0.8, 0.95] and curve["runs"] == 2
    # At the run's own level (0.95) the curve is the membership count.
    assert curve["coverage"][1] == table["families"]["discrete_calibrated"]["coverage"]
    assert (tmp_path / "cal" / "calibration_curve.png").is_file()
    stored = sorted(p.name for p in (tmp_path / "cal" / "tasks").iterdir())
    assert stored == [
        "noise-1.0-bootstrap-0000020-loo-leverage-seed-0000000.json",
        "noise-1.0-bootstrap-0000020-loo-leverage-seed-0000001.json",
    ]


def test_the_study_command_runs_the_modal_benchmark(run_cli, tmp_path):
    """The MIMO benchmark as a study: every family, the response and pole columns, and the
    calibrated families' calibration curve (ratios checked to give each run's factor)."""
    args = ("study", "--benchmark", "modal", "--seeds", "0:2", "--samples", "2048")
    args += ("--bootstrap", "20", "--calibration", "loo", "--workers", "1")
    r = run_cli(*args, "--out", tmp_path / "mo")
    assert r.code == 0, r.err
    assert "discrete_calibrated, stated -> delivered" in r.out and "resp" in r.out
    summary = json.loads((tmp_path / "mo" / "summary.json").read_text())
    assert summary["benchmark"] == "modal" and summary["study"]["samples"] == 2048
    table = summary["settings"]["1.0"]
    fams = table["families"]
    assert list(fams) == list(STUDY_FAMILIES)  # all six, in the table's order
    cal = fams["discrete_calibrated"]
    assert cal["seeds"] == 2 and cal["factor_median"] > 1
    assert {"denominator", "numerator", "response_median", "response_all", "poles"} <= set(cal)
    assert 0 < cal["width_median"] < 5
    assert "poles" not in fams["discrete_structure1"]  # its box holds unstable members
    assert "response_median" not in fams["continuous_structure2"]  # discrete families only
    for name in ("discrete_calibrated", "continuous_calibrated"):
        curve = table["calibration_curve"][name]
        # At the runs' own level (0.95) the curve is the membership count.
        assert curve["coverage"][curve["levels"].index(0.95)] == fams[name]["coverage"]
    stored = sorted(p.name for p in (tmp_path / "mo" / "tasks").iterdir())
    assert (
        stored[0]
        == "modal-noise-1.0-bootstrap-0000020-loo-leverage-samples-0002048-seed-0000000.json"
    )
    assert (tmp_path / "mo" / "coverage.png").is_file()
    assert (tmp_path / "mo" / "calibration_curve.png").is_file()
    # Structure families only: no bootstrap is run, and the summary holds what was asked.
    r = run_cli(*args, "--families", "discrete_structure2", "--out", tmp_path / "s2", "-q")
    assert r.code == 0, r.err
    summary = json.loads((tmp_path / "s2" / "summary.json").read_text())
    assert list(summary["settings"]["1.0"]["families"]) == ["discrete_structure2"]
    assert summary["study"]["bootstrap"] == 0
    assert "calibration_curve" not in summary["settings"]["1.0"]


def test_a_killed_study_process_resumes_losing_nothing(serial, tmp_path):
    """The command itself killed (SIGKILL, then SIGINT) mid-study and run again: every
    finished seed kept and never recomputed, the rest computed, the serial results."""
    import subprocess
    import sys

    out = tmp_path / "killed"
    cmd = [sys.executable, "-m", "intervalsysid", "study", "--seeds", "0:4", "--bootstrap", "0"]
    cmd += ["--workers", "1", "--out", str(out)]
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1"}

    def finished() -> dict[str, int]:
        folder = out / "tasks"
        return (
            {p.name: p.stat().st_mtime_ns for p in folder.glob("*.json")} if folder.is_dir() else {}
        )

    kept: dict[str, int] = {}
    for sig, stop_at in ((signal.SIGKILL, 1), (signal.SIGINT, 2)):
        proc = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        t0 = time.perf_counter()
        while len(finished()) < stop_at and proc.poll() is None:
            assert time.perf_counter() - t0 < 120, "the study stored no seed in 120 s"
            time.sleep(0.02)
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=60)
        assert proc.returncode != 0, err  # stopped, not finished
        now = finished()
        assert all(now[name] == t for name, t in kept.items())  # never rewritten
        for name in now:  # every stored file whole
            json.loads((out / "tasks" / name).read_text())
        kept = now
    assert 2 <= len(kept) < 4
    done = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert f"{4 - len(kept)} task(s) computed (0 failed), {len(kept)} found finished" in done.stdout
    store = TaskStore(out)
    assert all(finished()[name] == t for name, t in kept.items())
    results = list(store.results().values())  # key order: the seeds' order
    assert [r["seed"] for r in results] == [0, 1, 2, 3]
    assert results[:3] == list(serial.results().values())
