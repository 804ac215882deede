"""A long record's redraws on a Dask cluster: the redraw state sent once, or with every task.

``bootstrap_nominal(..., executor=...)`` splits the redraws into tasks (one per redraw with
a second level, the others in chunks of 8 per worker).  Each task needs the record's
redraw state (the input, the nominal response, the residual and its spectrum: about 48 MB
at 10^6 samples).  With the executor of ``campaign.dask_executor`` the state is scattered
to every worker once (``parallel.shared``); a plain executor sends it with every task.

For a Mini-Mast record of ``--samples`` samples and ``--draws`` leave-one-out redraws on a
``LocalCluster`` of ``--workers`` processes, this prints the wall time of the redraws both
ways, the number of tasks, the state's pickled size and what the plain way sends in all,
and checks that both give the same draws.

Run: ``python benchmarks/bench_shared_state.py [--samples 1000000] [--draws 32]``.
"""

from __future__ import annotations

import argparse
import os
import pickle
import platform
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")


class PlainExecutor:
    """The cluster's executor without ``share``: the state travels with every task."""

    def __init__(self, inner):
        self._inner = inner

    def submit(self, fn, /, *args, **kwargs):
        return self._inner.submit(fn, *args, **kwargs)


def main() -> None:
    import numpy as np

    from intervalsysid.campaign import dask_executor
    from intervalsysid.examples import minimast
    from intervalsysid.identify import bootstrap as bs
    from intervalsysid.identify.nominal import identify_nominal

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=1_000_000)
    ap.add_argument("--draws", type=int, default=32)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--repeats", type=int, default=2)
    args = ap.parse_args()
    data = minimast.generate(seed=0, samples=args.samples).data
    nominal = identify_nominal(data, 6)
    original = bs.draw_range

    def timed(plain: bool, ex) -> tuple[float, np.ndarray]:
        t0 = time.perf_counter()
        out = bs.bootstrap_nominal(
            data, nominal, draws=args.draws, seed=1, executor=PlainExecutor(ex) if plain else ex
        )
        return time.perf_counter() - t0, out.parameters

    with dask_executor(workers=args.workers) as ex:
        # The state's size, as pickled for a task (what the plain way sends each time).
        captured = {}

        def capture(st, r):
            captured.setdefault("size", len(pickle.dumps(st, protocol=5)))
            return original(st, r)

        bs.draw_range = capture
        try:
            bs.bootstrap_nominal(data, nominal, draws=20, seed=1, jobs=1)  # in process
        finally:
            bs.draw_range = original
        tasks = len(list(bs.chunks(args.draws, 8 * args.workers)))
        timed(False, ex)  # warm the workers (imports, first arrays)
        results = {"shared": [], "plain": []}
        for _ in range(args.repeats):  # interleaved, against the machine's drift
            for how in ("shared", "plain"):
                t, p = timed(how == "plain", ex)
                results[how].append((t, p))
    same = np.array_equal(results["shared"][0][1], results["plain"][0][1])
    print(
        f"{platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, "
        f"{args.workers} workers; Mini-Mast record of {args.samples} samples, "
        f"{args.draws} redraws in {tasks} tasks"
    )
    print(
        f"redraw state pickled: {captured['size'] / 1e6:.1f} MB; sent in all the plain way: "
        f"{tasks * captured['size'] / 1e6:.0f} MB"
    )
    for how, rows in results.items():
        times = ", ".join(f"{t:.2f}" for t, _ in rows)
        print(f"{how:>6}: {times} s (best {min(t for t, _ in rows):.2f} s)")
    best = {how: min(t for t, _ in rows) for how, rows in results.items()}
    print(f"plain / shared: {best['plain'] / best['shared']:.2f}; same draws: {same}")
    if not same:
        raise SystemExit("the two ways gave different draws")


if __name__ == "__main__":
    main()
