"""Benchmark: per-point realisations of a q x r spectrum, low-rank updates against fresh solves.

On the DaISy flexible structure with all 28 accelerometers and both shakers (q x r = 56),
order 20: the nominal model, the H1 model-error spectrum, the automatic frequency choice, then
Eq. 12-19 generalised at every chosen point (``2 q r = 112`` realisations per point) by

- ``low-rank``: the projected normal equations updated in the point's rows
  (``realize_matrix_deltas``, the default), and
- ``projected``: the projected problem rebuilt and solved by QR for every realisation
  (``realize_matrix_deltas_projected``), timed on a few points and scaled to all.

The dense problem (``realize_matrix_deltas_full``) would have 2 N_s q r = 477 000 rows and
1196 columns (4.6 GB) per realisation and is not run here; the tests compare all three on
small problems.  Usage: ``python benchmarks/bench_realize_matrix.py [--outputs 28]``.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np

from intervalsysid.data import load_data
from intervalsysid.examples import flexible_structure_path
from intervalsysid.identify.nominal import identify_nominal
from intervalsysid.multichannel import scalar_spectrum
from intervalsysid.realize.matrix import (
    matrix_realization_problem,
    realize_matrix_deltas,
    realize_matrix_deltas_projected,
    realize_matrix_points,
)
from intervalsysid.selection import choose_frequencies, default_level
from intervalsysid.spectrum import matrix_error_spectrum


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--outputs", type=int, default=28)
    ap.add_argument("--order", type=int, default=20)
    ap.add_argument("--reference-points", type=int, default=2)
    args = ap.parse_args()
    print(
        f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, "
        f"Python {platform.python_version()}, numpy {np.__version__}"
    )
    data = load_data(
        flexible_structure_path(),
        inputs="flexible_structure_dat:1-2",
        outputs=f"flexible_structure_dat:3-{2 + args.outputs}",
        dt=1 / 1024,
    )
    t0 = time.perf_counter()
    nominal = identify_nominal(data, args.order)
    t1 = time.perf_counter()
    spec = matrix_error_spectrum(data, nominal)
    view = scalar_spectrum(spec)
    sel = choose_frequencies(view, default_level(view), modes=nominal.modes)
    t2 = time.perf_counter()
    prob = matrix_realization_problem(spec.z, nominal.num, nominal.den, "sk")
    t3 = time.perf_counter()
    res = realize_matrix_points(prob, sel.indices, spec.g_e)
    t4 = time.perf_counter()
    q, r = spec.shape
    print(
        f"{q} x {r} (q r = {q * r}), order {args.order}, {spec.frequency_hz.size} frequencies, "
        f"{sel.n_points} chosen points, {prob.n_params} parameters"
    )
    print(
        f"identification {t1 - t0:.2f} s, spectrum and choice {t2 - t1:.2f} s, "
        f"factorisation {t3 - t2:.2f} s"
    )
    print(
        f"Eq. 12-19 at all {sel.n_points} points (low-rank, {2 * q * r} realisations each): "
        f"{t4 - t3:.2f} s; largest misfit {np.max(res['fit_error']):.1e}"
    )
    # The same realisations one way and the other on a few points.
    k = min(args.reference_points, sel.n_points)
    idx = sel.indices[:k]
    rng = np.random.default_rng(0)
    dl = rng.standard_normal((k, 2 * q * r, q, r)) + 1j * rng.standard_normal((k, 2 * q * r, q, r))
    dl *= np.abs(spec.g_e[idx]).max()
    t5 = time.perf_counter()
    fast = realize_matrix_deltas(prob, idx, dl)
    t6 = time.perf_counter()
    slow = realize_matrix_deltas_projected(prob, idx, dl)
    t7 = time.perf_counter()
    per_fast = (t6 - t5) / (k * 2 * q * r)
    per_slow = (t7 - t6) / (k * 2 * q * r)
    rel = np.abs(fast - slow).max() / np.abs(slow).max()
    print(
        f"per realisation: low-rank {1e3 * per_fast:.3f} ms, fresh projected solve "
        f"{1e3 * per_slow:.1f} ms: ratio {per_slow / per_fast:.0f}x; agreement {rel:.1e}"
    )
    print(
        f"all points by fresh solves would take about {per_slow * sel.n_points * 2 * q * r:.0f} s"
    )


if __name__ == "__main__":
    main()
