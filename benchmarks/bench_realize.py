"""Speed of the parametric-uncertainty stages; prints figures.

Run: ``python benchmarks/bench_realize.py``.

- the whole pipeline (``quantify``: OKID/ERA, error spectrum, choice, realisations,
  structures 1-3, continuous, bound, analysis of every family) on the Mini-Mast benchmark,
  N = 2000, in-process, with the paper's 35-point size and with the automatic choice, without
  the bootstrap and then with the default calibrated family (double bootstrap);
- the per-point step (Eq. 12-19) alone at N_p = 35 and N_p = 1000, by low-rank updates of
  one factorisation and by full re-solves, with their ratio (target >= 10x at 1000) and
  the largest difference between the two.
"""

from __future__ import annotations

import os
import platform
import statistics
import time

import numpy as np

from intervalsysid.examples import minimast
from intervalsysid.identify.nominal import identify_nominal
from intervalsysid.pipeline import IdentifySettings, UncertaintySettings, quantify
from intervalsysid.realize.lsfit import realization_problem
from intervalsysid.realize.points import realize_chosen_points
from intervalsysid.spectrum import error_spectrum


def _time(fn, repeat: int) -> float:
    fn()
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def _block_error(a: np.ndarray, b: np.ndarray) -> float:
    out = 0.0
    for sl in (slice(0, 6), slice(6, None)):
        rel = np.linalg.norm(a[:, sl] - b[:, sl], axis=1) / np.linalg.norm(b[:, sl], axis=1)
        out = max(out, float(rel.max()))
    return out


def main() -> None:
    print(
        f"machine: {platform.platform()}, {os.cpu_count()} CPU(s), "
        f"Python {platform.python_version()}"
    )
    data = minimast.generate(seed=0).data
    ident = IdentifySettings(order=6, num_degree=5)
    # Ranges giving about the paper's 35 points at the paper's bound.
    # The paper's pipeline alone (bootstrap=0), then with the default calibrated family.
    paper = UncertaintySettings(
        bound=5e-8, ranges=((0.65, 0.95), (4.2, 4.5), (6.0, 6.35)), bootstrap=0
    )
    auto = UncertaintySettings(bound=5e-8, bootstrap=0)
    calibrated = UncertaintySettings(bound=5e-8)
    cases = (
        ("paper-sized ranges", paper, 10),
        ("automatic ranges", auto, 10),
        ("automatic ranges + default calibrated family", calibrated, 3),
    )
    for label, unc, repeats in cases:
        res = quantify(data, ident, unc, analyze=False)
        t_fam = _time(lambda unc=unc: quantify(data, ident, unc, analyze=False), repeats)
        t_all = _time(lambda unc=unc: quantify(data, ident, unc), repeats)
        print(
            f"quantify, Mini-Mast N=2000, {label}: N_p = {res.selection.n_points}, "
            f"{len(res.families)} families; median {t_fam * 1e3:.1f} ms to the families, "
            f"{t_all * 1e3:.1f} ms with the analysis of every family"
        )

    for samples, n_points in ((2000, 35), (4000, 1000)):
        rec = minimast.generate(seed=1, samples=samples)
        nom = identify_nominal(rec.data, 6, num_degree=5)
        spec = error_spectrum(rec.data, nom)
        idx = np.flatnonzero(spec.valid)[1:]
        # the N_p points with the largest error (the chosen ones are of that kind)
        idx = np.sort(idx[np.argsort(-np.abs(spec.g_e[idx]))[:n_points]])
        prob = realization_problem(spec.z, nom.num[0, 0], nom.den, "sk")
        args = (prob, idx, spec.g_e, spec.frequency_hz)
        fast = realize_chosen_points(*args)
        full = realize_chosen_points(*args, method="full")
        t_fast = _time(lambda args=args: realize_chosen_points(*args), 5)
        t_full = _time(
            lambda args=args: realize_chosen_points(*args, method="full"),
            1 if n_points > 100 else 3,
        )
        diff = _block_error(fast.delta_p, full.delta_p)
        print(
            f"per-point step, N_s = {spec.z.size}, N_p = {n_points}: low-rank "
            f"{t_fast * 1e3:.2f} ms, full re-solves {t_full * 1e3:.1f} ms, ratio "
            f"{t_full / t_fast:.0f}x; largest relative difference {diff:.1e}"
        )


if __name__ == "__main__":
    main()
