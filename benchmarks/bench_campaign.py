"""The Mini-Mast study as a campaign on a Dask cluster: time on 1 and 2 workers, overhead.

For each number of workers (a ``LocalCluster`` of that many processes, one thread each),
the study of ``--seeds`` seeds with the calibrated family (``campaign.minimast_seed``,
``--bootstrap`` redraws, the default double bootstrap) runs into a fresh store, and this
prints:

- the wall time, and the sum of the tasks' own times (measured inside each task);
- the **per-task overhead**: ``(workers x wall - sum of task times) / tasks``, everything
  a task costs beyond its own work (scheduling, sending the arguments and the result,
  storing it, idle workers at the end), as a share of the mean task time (target: under
  5 %);
- the client's own time per stored task (writing its JSON file), which no number of
  workers shares;
- a projection to 32 and 256 workers: ``rounds x (mean task + overhead) + start-up``, with
  ``rounds = ceil(tasks / workers)`` (the tasks are of nearly equal size), bounded below by
  the client's serial time per task; said for ``--seeds`` tasks and for 10 times as many.

The summaries of all runs must be equal (they depend only on the tasks stored).

Run: ``python benchmarks/bench_campaign.py [--seeds 200] [--workers 1 2] [--bootstrap 100]``.
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")


def one(workers: int, seeds: int, bootstrap: int, folder: Path) -> dict:
    from intervalsysid.campaign import (
        TaskStore,
        dask_executor,
        minimast_seed,
        run_campaign,
        study_summary,
        task_key,
    )

    store = TaskStore(folder / f"w{workers}")
    tasks = {task_key("seed", s): (s, bootstrap, 1.0) for s in range(seeds)}
    t0 = time.perf_counter()
    with dask_executor(workers=workers) as ex:
        startup = time.perf_counter() - t0
        # The client's own work per task: storing its record (timed around put).
        put = store.put
        spent = [0.0]

        def timed_put(key, record):
            t = time.perf_counter()
            put(key, record)
            spent[0] += time.perf_counter() - t

        store.put = timed_put  # type: ignore[method-assign]
        t1 = time.perf_counter()
        report = run_campaign(tasks, minimast_seed, store, ex)
        wall = time.perf_counter() - t1
    task_times = [r["seconds"] for r in store.records()]
    total = sum(task_times)
    overhead = (workers * wall - total) / len(task_times)
    mean = total / len(task_times)
    return {
        "workers": workers,
        "startup": startup,
        "wall": wall,
        "task_sum": total,
        "mean_task": mean,
        "overhead_per_task": overhead,
        "overhead_share": overhead / mean,
        "client_per_task": spent[0] / len(task_times),
        "failed": report.failed,
        "summary": study_summary(store),
    }


def projection(r: dict, workers: int, tasks: int) -> float:
    rounds = math.ceil(tasks / workers)
    compute = rounds * (r["mean_task"] + r["overhead_per_task"])
    return r["startup"] + max(compute, tasks * r["client_per_task"])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=200)
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--bootstrap", type=int, default=100)
    args = ap.parse_args()
    print(
        f"machine: {platform.platform()}, {os.cpu_count()} CPU(s), Python "
        f"{platform.python_version()}; {args.seeds} seeds, bootstrap {args.bootstrap}"
    )
    with tempfile.TemporaryDirectory() as d:
        runs = [one(w, args.seeds, args.bootstrap, Path(d)) for w in args.workers]
    for r in runs:
        print(
            f"{r['workers']} worker(s): wall {r['wall']:.1f} s (+{r['startup']:.1f} s to start "
            f"the cluster), tasks {r['task_sum']:.1f} s in all, {r['mean_task']:.2f} s each; "
            f"overhead {1e3 * r['overhead_per_task']:.0f} ms per task "
            f"({100 * r['overhead_share']:.1f} % of a task), the client's storing "
            f"{1e3 * r['client_per_task']:.1f} ms per task; {r['failed']} failed"
        )
    if len(runs) > 1:
        base = runs[0]
        for r in runs[1:]:
            print(f"speed-up {base['wall'] / r['wall']:.2f} on {r['workers']} workers")
    same = all(r["summary"] == runs[0]["summary"] for r in runs)
    print(f"summaries equal across runs: {same}")
    ref = runs[-1]
    for n in (32, 256):
        for tasks in (args.seeds, 10 * args.seeds):
            print(
                f"projection, {n} workers, {tasks} tasks: {projection(ref, n, tasks):.0f} s "
                f"(from the {ref['workers']}-worker run's task time and overhead)"
            )
    if not same:
        raise SystemExit("the summaries differ")


if __name__ == "__main__":
    main()
