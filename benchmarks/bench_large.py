"""A million-sample record through the command line: time and peak memory; prints figures.

Run: ``python benchmarks/bench_large.py [--samples 1000000]``.  Writes the Mini-Mast
benchmark to a CSV, then runs ``intervalsysid run`` on it in a fresh process and reports
its wall time, its peak resident memory (the foundation issue's budget: 1 GB) and the
size of what it wrote.
"""

from __future__ import annotations

import argparse
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--samples", type=int, default=1_000_000)
    args = parser.parse_args()
    from intervalsysid.data import write_csv
    from intervalsysid.examples import minimast

    print(
        f"machine: {platform.platform()}, {os.cpu_count()} CPU(s), "
        f"Python {platform.python_version()}"
    )
    with tempfile.TemporaryDirectory() as tmp:
        csv = Path(tmp) / "big.csv"
        write_csv(csv, minimast.generate(seed=0, samples=args.samples).data)
        print(f"CSV: {args.samples} samples, {csv.stat().st_size / 1e6:.1f} MB")
        out = Path(tmp) / "run"
        cmd = [
            sys.executable,
            "-m",
            "intervalsysid",
            "run",
            str(csv),
            "--order",
            "6",
            "--num-degree",
            "5",
            "--bound",
            "5e-8",
            "--out",
            str(out),
            "--timings",
            "-q",
        ]
        t0 = time.perf_counter()
        proc = subprocess.run(cmd, capture_output=True, text=True)
        wall = time.perf_counter() - t0
        usage = resource.getrusage(resource.RUSAGE_CHILDREN)
        peak_mb = usage.ru_maxrss / 1e3
        cpu = usage.ru_utime + usage.ru_stime  # the machine may be shared: CPU seconds too
        if proc.returncode != 0:
            print(proc.stderr)
            raise SystemExit(proc.returncode)
        print(proc.stdout.rstrip())
        sizes = {p.name: p.stat().st_size for p in out.iterdir()}
        print(
            f"wall time {wall:.1f} s, CPU {cpu:.1f} s (all processes), peak resident memory "
            f"{peak_mb:.0f} MB (budget 1000 MB)"
        )
        print(
            f"result.json {sizes['result.json'] / 1e6:.2f} MB, spectra.npz "
            f"{sizes.get('spectra.npz', 0) / 1e6:.1f} MB, {len(sizes)} files"
        )


if __name__ == "__main__":
    main()
