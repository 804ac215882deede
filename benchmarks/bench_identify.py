"""Speed and memory of the nominal identification (OKID + ERA); prints figures.

Run: ``python benchmarks/bench_identify.py`` (add ``--quick`` to skip N = 1e6).

- ``identify`` on the Mini-Mast benchmark, N = 2000, in-process (target: well under 0.1 s);
- OKID + ERA at N = 1e5 and 1e6, SISO (target: linear growth; N = 1e6 under 5 s and
  under 1 GB peak).  Each size runs in a fresh process so that its peak memory is its own:
  ``traced peak`` is what numpy allocated during the identification (tracemalloc), ``max
  RSS`` the whole process high-water mark (interpreter, libraries and the generated data
  included).
- OKID alone at N = 2000, 1e5 and 1e6 by its two solvers: the block QR (the nominal
  model's) and the Gram-matrix Cholesky (the bootstrap redraws'), their time ratio and the
  largest relative difference of the observer Markov parameters.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import time
import tracemalloc


def _machine() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return (
        f"{platform.platform()}, {os.cpu_count()} CPU(s), {cpu}, Python {platform.python_version()}"
    )


def child(samples: int) -> None:
    from intervalsysid.examples import minimast
    from intervalsysid.identify.nominal import identify_nominal

    rec = minimast.generate(seed=0, samples=samples)
    data = rec.data
    del rec
    tracemalloc.start()
    t0 = time.perf_counter()
    model = identify_nominal(data, 6, num_degree=5)
    elapsed = time.perf_counter() - t0
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    # A second, untraced run: tracemalloc slows allocation-heavy code down.
    t0 = time.perf_counter()
    identify_nominal(data, 6, num_degree=5)
    untraced = time.perf_counter() - t0
    rss_kb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    print(
        json.dumps(
            {
                "samples": samples,
                "seconds": untraced,
                "seconds_traced": elapsed,
                "traced_peak_mb": peak / 1e6,
                "max_rss_mb": rss_kb / 1e3,
                "stable": model.stable,
            }
        )
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="skip N = 1e6")
    parser.add_argument("--child", type=int, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        child(args.child)
        return

    from intervalsysid.examples import minimast
    from intervalsysid.pipeline import IdentifySettings, identify

    print(f"machine: {_machine()}")
    data = minimast.generate(seed=0).data
    settings = IdentifySettings(order=6, num_degree=5)
    identify(data, settings)  # warm-up (imports, caches)
    times = []
    for _ in range(20):
        t0 = time.perf_counter()
        identify(data, settings)
        times.append(time.perf_counter() - t0)
    print(
        f"identify, Mini-Mast N=2000 (OKID p=24, ERA 60x60, fit): median "
        f"{statistics.median(times) * 1e3:.1f} ms, min {min(times) * 1e3:.1f} ms "
        f"over {len(times)} runs (target < 100 ms)"
    )

    sizes = [100_000] if args.quick else [100_000, 1_000_000]
    rows = []
    for n in sizes:
        out = subprocess.run(
            [sys.executable, __file__, "--child", str(n)],
            check=True,
            capture_output=True,
            text=True,
        ).stdout
        rows.append(json.loads(out.strip().splitlines()[-1]))
    print(f"{'N':>10} {'OKID+ERA s':>11} {'traced peak MB':>15} {'max RSS MB':>11}  stable")
    for r in rows:
        print(
            f"{r['samples']:>10} {r['seconds']:>11.3f} {r['traced_peak_mb']:>15.1f} "
            f"{r['max_rss_mb']:>11.1f}  {r['stable']}"
        )
    if len(rows) == 2:
        ratio = rows[1]["seconds"] / rows[0]["seconds"]
        print(f"time ratio N=1e6 / N=1e5: {ratio:.1f} (linear growth: 10)")
        print("targets: N=1e6 under 5 s and under 1 GB peak")
    solvers(sizes)


def solvers(sizes: list[int]) -> None:
    """OKID by block QR against the Gram-matrix Cholesky, same records, same run."""
    import numpy as np

    from intervalsysid.examples import minimast
    from intervalsysid.identify.okid import okid

    print("OKID p=24 with D: block QR / Gram-matrix Cholesky (median of 3)")
    for n in [2000, *sizes]:
        d = minimast.generate(seed=0, samples=n).data
        res = {}
        for solver in ("qr", "gram"):
            okid(d.u, d.y, 24, solver=solver)
            t = []
            for _ in range(3):
                t0 = time.perf_counter()
                res[solver] = okid(d.u, d.y, 24, solver=solver)
                t.append(time.perf_counter() - t0)
            res[solver + "_s"] = statistics.median(t)
        a, b = res["qr"].observer_markov, res["gram"].observer_markov
        rel = float(np.abs(a - b).max() / np.abs(a).max())
        print(
            f"  N={n:>8}: {res['qr_s'] * 1e3:8.1f} ms / {res['gram_s'] * 1e3:7.1f} ms, "
            f"ratio {res['qr_s'] / res['gram_s']:5.1f}x, largest relative difference "
            f"{rel:.1e} (condition {res['qr'].condition:.0f})"
        )


if __name__ == "__main__":
    main()
