"""What ``--refine oe`` costs: the refinement, a redraw's refit, the double bootstrap.

Run: ``python benchmarks/bench_refine.py [--samples 2000 1000000] [--repeat 3]`` (prints
figures, no asserts).  Per record length (Mini-Mast benchmark, seed 0): OKID/ERA alone,
the output-error refinement after it (``refine_output_error``, started at ERA), one
redraw's refit (``OutputErrorRefit``, two Gauss-Newton steps from the refined estimate,
its basis shared) against a full refinement of the same redraw, and at N = 2000 the
default double bootstrap (100 + 40 x 20) with either estimator, one process and two.
Best of ``--repeat``; one BLAS thread per process.
"""

from __future__ import annotations

import argparse
import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
import platform
import time
from collections.abc import Callable
from typing import Any


def best(fn: Callable[[], Any], repeat: int) -> tuple[float, Any]:
    out, t_best = None, float("inf")
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        t_best = min(t_best, time.perf_counter() - t)
    return t_best, out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, nargs="+", default=[2000, 1_000_000])
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    print(f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}")
    for n in args.samples:
        one_length(n, args.repeat)


def one_length(n: int, repeat: int) -> None:
    """The figures at one record length."""
    import numpy as np

    from intervalsysid.data import IOData
    from intervalsysid.examples import minimast
    from intervalsysid.identify.bootstrap import bootstrap_nominal, surrogate_residual
    from intervalsysid.identify.nominal import identify_nominal, response_with_initial_state
    from intervalsysid.identify.refine import (
        OutputErrorRefit,
        modal_coordinates,
        refine_output_error,
    )

    rec = minimast.generate(seed=0, samples=n)
    reps = repeat if n <= 100_000 else 1
    t_era, era = best(lambda: identify_nominal(rec.data, 6, num_degree=5), reps)
    t_oe, res = best(lambda: refine_output_error(era, rec.data), reps)
    model = res.model
    theta, kinds = modal_coordinates(model.A)
    t_setup, refit = best(
        lambda: OutputErrorRefit(theta, kinds, rec.data.u[:, 0], False, model), reps
    )
    yhat = np.ravel(response_with_initial_state(model, rec.data))
    yb = yhat + surrogate_residual(rec.data.y[:, 0] - yhat, np.random.default_rng(1), "phase", None)
    t_refit, (fast, _) = best(lambda: refit.model(yb), reps)
    data_b = IOData(u=rec.data.u, y=yb[:, None], dt=rec.data.dt)
    t_full, full = best(
        lambda: identify_nominal(data_b, 6, num_degree=5, refine="oe"), 1 if n > 1e5 else reps
    )
    gap = np.max(np.abs(fast.parameters() - full.parameters()) / np.abs(full.parameters()))
    print(f"\nN = {n}")
    print(f"  OKID/ERA                              {t_era:9.3f} s")
    print(
        f"  refinement after it                   {t_oe:9.3f} s  ({res.iterations} "
        f"evaluations, cost {res.cost_initial:.4g} -> {res.cost:.4g})"
    )
    print(f"  a redraw's refit: shared basis        {t_setup:9.3f} s  (once per start)")
    print(
        f"  a redraw's refit: two steps           {t_refit:9.3f} s  (full refinement "
        f"{t_full:.3f} s; largest relative difference {gap:.2g})"
    )
    if n <= 10_000:
        for refine in ("none", "oe"):
            nominal = era if refine == "none" else model
            for jobs in (1, 2):
                t_b, _ = best(
                    lambda nominal=nominal, jobs=jobs: bootstrap_nominal(
                        rec.data, nominal, draws=100, inner=20, inner_for=40, jobs=jobs
                    ),
                    reps,
                )
                print(f"  double bootstrap, --refine {refine:<4} {jobs} process(es) {t_b:6.2f} s")


if __name__ == "__main__":
    main()
