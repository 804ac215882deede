"""Parallel work that is safe everywhere: the same draws and families however they are run."""

from __future__ import annotations

import multiprocessing as mp
import os
import threading
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor

import numpy as np
import pytest

from intervalsysid import parallel
from intervalsysid.families.build import build_families
from intervalsysid.families.calibrated import calibrate
from intervalsysid.identify.bootstrap import bootstrap_nominal
from intervalsysid.pipeline import UncertaintySettings

DRAWS = {"draws": 20, "seed": 3, "inner": 3, "inner_for": 4}


@pytest.fixture(scope="module")
def serial(minimast_run):
    return bootstrap_nominal(minimast_run.data, minimast_run.nominal, jobs=1, **DRAWS)


def _same(a, b):
    np.testing.assert_array_equal(a.parameters, b.parameters)
    np.testing.assert_array_equal(a.inner_parameters_of, b.inner_parameters_of)
    assert len(a.inner) == len(b.inner)
    for x, y in zip(a.inner, b.inner, strict=True):
        np.testing.assert_array_equal(x, y)
    assert a.failed == b.failed and a.unstable == b.unstable


def test_a_spawn_pool_gives_the_serial_draws(minimast_run, serial):
    ctx = mp.get_context("spawn")
    with ProcessPoolExecutor(2, mp_context=ctx) as pool:
        draws = bootstrap_nominal(minimast_run.data, minimast_run.nominal, executor=pool, **DRAWS)
    _same(draws, serial)


def test_a_thread_pool_and_our_own_pool_give_the_serial_draws(minimast_run, serial):
    with ThreadPoolExecutor(2) as pool:
        draws = bootstrap_nominal(minimast_run.data, minimast_run.nominal, executor=pool, **DRAWS)
    _same(draws, serial)
    _same(bootstrap_nominal(minimast_run.data, minimast_run.nominal, jobs=2, **DRAWS), serial)


def test_calibrated_families_do_not_depend_on_the_executor(minimast_run):
    structures = build_families(minimast_run.realizations, minimast_run.nominal)
    unc = UncertaintySettings(bound=5e-8, bootstrap=20, inner_bootstrap=3, calibration_draws=12)
    results = []
    for executor in (None, ThreadPoolExecutor(2)):
        results.append(
            calibrate(minimast_run.data, minimast_run.nominal, structures, unc, executor)
        )
        if executor is not None:
            executor.shutdown()
    for name in ("discrete_calibrated", "continuous_calibrated"):
        assert results[0].families[name].to_dict() == results[1].families[name].to_dict()


def test_two_concurrent_calls_do_not_disturb_each_other(minimast_run, serial):
    out: dict[int, object] = {}

    def work(k: int) -> None:
        out[k] = bootstrap_nominal(minimast_run.data, minimast_run.nominal, jobs=1, **DRAWS)

    threads = [threading.Thread(target=work, args=(k,)) for k in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for k in range(2):
        _same(out[k], serial)


def test_the_start_method_is_safe():
    # One thread here (pytest's): fork is safe where the platform has it.  With another
    # thread alive, a pool of ours must not fork.
    started = threading.Event()
    release = threading.Event()

    def idle() -> None:
        started.set()
        release.wait()

    t = threading.Thread(target=idle)
    t.start()
    started.wait()
    try:
        assert parallel.start_method() in ("forkserver", "spawn")
        with parallel.process_pool(1) as pool:
            assert pool.submit(abs, -2).result() == 2
    finally:
        release.set()
        t.join()


def test_run_tasks_keeps_the_task_order():
    with ThreadPoolExecutor(3) as ex:
        assert parallel.run_tasks(pow, [(k, 2) for k in range(10)], ex) == [
            k * k for k in range(10)
        ]
    assert [list(r) for r in parallel.chunks(7, 3)] == [[0, 1, 2], [3, 4], [5, 6]]


def test_stop_pool_ends_the_workers_without_waiting_for_their_work(tmp_path):
    # What an interrupt does to a pool: the running task is not waited for, the worker ends.
    import time

    from intervalsysid.parallel import process_pool, stop_pool

    pool = process_pool(1)
    fut = pool.submit(time.sleep, 600)
    marker = tmp_path / "ran"
    queued = pool.submit(os.mkdir, str(marker))  # leaves a trace if it ever runs
    while not fut.running():
        time.sleep(0.01)
    procs = list(pool._processes.values())
    stop_pool(pool)
    assert procs and not any(p.is_alive() for p in procs)
    # The queued task never runs (its only worker is gone), and its future never reports
    # a success: it is cancelled, or, if the pool had already handed it to the worker's
    # queue (under load it may have), pending until the pool's manager fails it (which
    # can take a while under load; nothing waits for it).
    time.sleep(0.2)
    assert not marker.exists()
    assert not (queued.done() and not queued.cancelled() and queued.exception() is None)


def test_a_run_on_two_workers_gives_the_serial_families_and_analyses(noisy_minimast, minimast_run):
    # quantify's own pool: the structure families' analyses start first, the bootstrap
    # shares the pool, then the calibrated families' analyses.  minimast_run is serial.
    from intervalsysid.pipeline import IdentifySettings, quantify

    two = quantify(
        noisy_minimast.data,
        IdentifySettings(6, num_degree=5),
        UncertaintySettings(bound=5e-8, jobs=2),
    )
    assert list(two.analysis) == list(minimast_run.analysis)
    for name, an in minimast_run.analysis.items():
        other = two.analysis[name]
        assert other.family.to_dict() == an.family.to_dict(), name
        assert other.stability.margin == an.stability.margin, name
        np.testing.assert_array_equal(other.envelope.magnitude_upper, an.envelope.magnitude_upper)
        assert other.root_clusters.to_dict() == an.root_clusters.to_dict(), name
    assert two.run_analysis.envelope_check == minimast_run.run_analysis.envelope_check
