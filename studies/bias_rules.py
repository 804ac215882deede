"""Bias-aware calibration: every rule of the calibrated family, with its coverage and width.

For each seed of the Mini-Mast benchmark (``demo minimast`` settings: N = 2000, order 6,
numerator degree 5, bound ``5e-8`` times the noise scale, the default double bootstrap
100 + 40 x 20), the record is identified with the OKID/ERA estimator and with the same
refined by output error (``--refine oe``); each run's one bootstrap then sizes the
calibrated families under every bias rule (``rms``, ``correct``, ``widen``;
``families.calibrated.BIAS_RULES``) at the levels 0.80, 0.90, 0.95 and 0.99.  Per
estimator, rule, family (discrete, continuous) and level it reports the share of runs
whose actual parameters lie inside, with its Monte Carlo standard error; at 0.95 also the
median width of the discrete family's envelope widened by ``abs(Delta G)``, relative to
``abs(g0)`` (the figure docs/calibration.md compares with 2.29 and 4.91), and the median
bootstrap bias estimate against the spread.

Usage: ``python studies/bias_rules.py [--seeds 100] [--noise 1 3] [--jobs 2] [--save F]``
(prints tables; the saved JSON holds every run).
"""

from __future__ import annotations

import argparse
import json
import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
import time
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

LEVELS = (0.8, 0.9, 0.95, 0.99)
ESTIMATORS = ("none", "oe")
FAMILIES = ("discrete_calibrated", "continuous_calibrated")


def one_run(seed: int, scale: float, estimators: Sequence[str] = ESTIMATORS) -> dict[str, Any]:
    """One seed at one noise scale: the estimators (both by default), every rule and level."""
    from intervalsysid.errors import InputError
    from intervalsysid.examples import minimast
    from intervalsysid.families.calibrated import BIAS_RULES, size_calibrated
    from intervalsysid.families.continuous import continuous_parameters
    from intervalsysid.families.structures import parameter_membership
    from intervalsysid.interval import frequency_envelope
    from intervalsysid.pipeline import IdentifySettings, UncertaintySettings, quantify

    rec = minimast.generate(
        seed=seed,
        process_noise_std=scale * minimast.PROCESS_NOISE_STD,
        measurement_noise_std=scale * minimast.MEASUREMENT_NOISE_STD,
    )
    actual = minimast.actual_system()
    p = actual.parameters
    ps = continuous_parameters(p, 6, 5, actual.dt)
    out: dict[str, Any] = {"seed": seed, "noise": scale}
    for est in estimators:
        t0 = time.perf_counter()
        try:
            res = quantify(
                rec.data,
                IdentifySettings(order=6, num_degree=5, refine=est),
                UncertaintySettings(bound=5e-8 * scale, bootstrap_seed=seed, jobs=1),
                analyze=False,
            )
        except InputError as exc:
            out[est] = {"failed": str(exc)}
            continue
        row: dict[str, Any] = {"seconds": time.perf_counter() - t0}
        draws = res.calibrated.bootstrap
        spec = res.spectrum
        dG = res.nonparametric.magnitude(spec.frequency_hz)
        for rule in BIAS_RULES:
            r: dict[str, Any] = {}
            for lv in LEVELS:
                fams, cal = size_calibrated(draws, res.nominal, res.structures, lv, rule)
                for name in FAMILIES:
                    truth = ps if name.startswith("continuous") else p
                    a_in, b_in = parameter_membership(fams[name], truth)
                    r.setdefault(name, {})[str(lv)] = bool(np.all(a_in) and np.all(b_in))
                if lv == 0.95:
                    env = frequency_envelope(fams["discrete_calibrated"], spec.frequency_hz)
                    width = (
                        env.magnitude_upper + dG - np.maximum(env.magnitude_lower - dG, 0.0)
                    ) / np.abs(spec.g0)
                    r["width"] = float(np.median(width))
                    r["factor"] = cal["discrete_calibrated"].factor
                    r["bias_to_spread"] = cal["discrete_calibrated"].bias_to_spread
            row[rule] = r
        out[est] = row
    return out


def summarise(runs: list[dict[str, Any]], estimators: Sequence[str] = ESTIMATORS) -> dict[str, Any]:
    """Per estimator and rule: coverage (and its standard error) per family and level."""
    from intervalsysid.families.calibrated import BIAS_RULES

    out: dict[str, Any] = {}
    for est in estimators:
        ok = [r[est] for r in runs if "failed" not in r[est]]
        out[est] = {"runs": len(ok), "seconds": float(np.median([r["seconds"] for r in ok]))}
        for rule in BIAS_RULES:
            s: dict[str, Any] = {
                "width": float(np.median([r[rule]["width"] for r in ok])),
                "factor": float(np.median([r[rule]["factor"] for r in ok])),
                "bias_to_spread": float(np.median([r[rule]["bias_to_spread"] for r in ok])),
            }
            for name in FAMILIES:
                cov = {}
                for lv in LEVELS:
                    c = float(np.mean([r[rule][name][str(lv)] for r in ok]))
                    cov[str(lv)] = {"coverage": c, "se": float(np.sqrt(c * (1 - c) / len(ok)))}
                s[name] = cov
            out[est][rule] = s
    return out


def print_summary(label: str, s: dict[str, Any]) -> None:
    estimators = [e for e in ESTIMATORS if e in s]
    from intervalsysid.families.calibrated import BIAS_RULES

    print(f"\n{label}")
    head = " ".join(f"{100 * lv:>11.0f}%" for lv in LEVELS)
    print(f"  {'estimator':<9} {'rule':<8} {'family':<10} {head}   width  k(0.95)  bias/sd")
    for est in estimators:
        for rule in BIAS_RULES:
            r = s[est][rule]
            for name in FAMILIES:
                cov = [r[name][str(lv)] for lv in LEVELS]
                cells = " ".join(f"{100 * c['coverage']:>6.1f}+-{100 * c['se']:<4.1f}" for c in cov)
                tail = (
                    f"{r['width']:7.2f}  {r['factor']:7.3g}  {r['bias_to_spread']:7.2f}"
                    if name == FAMILIES[0]
                    else ""
                )
                print(f"  {est:<9} {rule:<8} {name.split('_')[0]:<10} {cells}   {tail}")
        print(f"  {est}: {s[est]['runs']} runs, median {s[est]['seconds']:.2f} s per run")


def main(argv: Sequence[str] | None = None) -> dict[str, Any]:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=100)
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--noise", type=float, nargs="+", default=[1.0, 3.0])
    ap.add_argument("--jobs", type=int, default=min(2, os.cpu_count() or 1))
    ap.add_argument("--estimators", nargs="+", default=list(ESTIMATORS), choices=ESTIMATORS)
    ap.add_argument("--save", type=Path, default=None)
    args = ap.parse_args(argv)
    est = tuple(args.estimators)
    seeds = range(args.first_seed, args.first_seed + args.seeds)
    results: dict[str, Any] = {}
    t0 = time.perf_counter()
    for scale in args.noise:
        tasks = [(s, scale, est) for s in seeds]
        if args.jobs > 1:
            with ProcessPoolExecutor(args.jobs) as ex:
                runs = list(ex.map(one_run, *zip(*tasks, strict=True)))
        else:
            runs = [one_run(*t) for t in tasks]
        summary = summarise(runs, est)
        print_summary(f"noise x{scale:g}, {args.seeds} seeds", summary)
        results[f"x{scale:g}"] = {"summary": summary, "runs": runs}
    print(f"\n{time.perf_counter() - t0:.0f} s")
    if args.save is not None:
        args.save.write_text(json.dumps(results, indent=1) + "\n", encoding="utf-8")
    return results


if __name__ == "__main__":
    main()
