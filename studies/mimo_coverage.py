"""Coverage study of the multi-channel interval model on the modal benchmark (2 x 6).

For every seed: a record of :mod:`intervalsysid.examples.modal` (defaults: 8192 samples,
the benchmark's noise), the interval model of order 10 with the defaults of ``run``
(H1 spectrum, automatic ranges, SK weighting, a bootstrap of 100 redraws sized by
leave-one-out, or with ``--calibration double`` by the double bootstrap, the default of
``run``), and per family:

- ``inside``: the true parameter vector (denominator and every channel's numerator) is a
  member: its deviation from the nominal lies in the span of the family's bases (to 1e-6
  relative) and its coordinates inside the box; ``den`` and ``num`` alone;
- ``response``: the share of (channel, frequency) pairs where the true frequency response
  lies inside the envelope widened by the channel's nonparametric bound, on the spectrum's
  grid up to 12 Hz; ``all``: every pair covered; ``width``: the median width of the
  widened envelope relative to ``|G0|``;
- ``poles``: every true pole inside the denominator's root clusters (structure 2 and the
  calibrated family).

Usage: ``python studies/mimo_coverage.py [--seeds 100] [--jobs 2] [--calibration loo]
[--save FILE]``.  The
figures of docs/mimo.md come from this script.
"""

from __future__ import annotations

import argparse
import json
import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
import time
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from typing import Any

import numpy as np

FAMILIES = ("discrete_structure1", "discrete_structure2", "discrete_calibrated")
MAX_HZ = 12.0


def one_run(seed: int, samples: int, bootstrap: int, calibration: str = "loo") -> dict[str, Any]:
    from intervalsysid.errors import InputError
    from intervalsysid.examples import modal
    from intervalsysid.families.matrix import matrix_parameter_membership
    from intervalsysid.interval import family_root_clusters
    from intervalsysid.interval.mimo_analysis import response_inside
    from intervalsysid.multichannel import quantify_multichannel
    from intervalsysid.settings import IdentifySettings, UncertaintySettings

    rec = modal.generate(seed=seed, samples=samples)
    try:
        res = quantify_multichannel(
            rec.data,
            IdentifySettings(10),
            UncertaintySettings(
                bootstrap=bootstrap, bootstrap_seed=seed, calibration=calibration, jobs=1
            ),
            analyze=False,
        )
    except InputError as exc:
        return {"seed": seed, "failed": str(exc)}
    actual = modal.actual_system()
    p = actual.parameters
    spec = res.spectrum
    keep = (spec.frequency_hz > 0) & (spec.frequency_hz <= MAX_HZ)
    f = spec.frequency_hz[keep]
    g_true = actual.frequency_response(f)  # (F, q, r)
    g0 = spec.g0[keep]
    out: dict[str, Any] = {"seed": seed, "n_points": int(res.realizations.n_points)}
    if "discrete_calibrated" in res.calibration:
        out["factor"] = res.calibration["discrete_calibrated"]["factor"]
    for name in [n for n in FAMILIES if n in res.families]:
        fam = res.families[name]
        den_in, num_in = matrix_parameter_membership(fam, p)
        cov, lo, hi = response_inside(fam, f, g_true, res.bound)
        entry = {
            "inside": den_in and num_in,
            "den": den_in,
            "num": num_in,
            "response": float(cov.mean()),
            "all": bool(cov.all()),
            "width": float(np.median((hi - lo) / np.abs(g0))),
        }
        if name != "discrete_structure1":
            clusters = family_root_clusters(fam.entry(0, 0))
            entry["poles"] = bool(np.all(clusters.contains(actual.poles, tol=1e-9)))
        out[name] = entry
    return out


def summarise(runs: list[dict[str, Any]]) -> dict[str, Any]:
    ok = [r for r in runs if "failed" not in r]
    out: dict[str, Any] = {"runs": len(runs), "failed": len(runs) - len(ok)}
    for name in FAMILIES:
        rows = [r[name] for r in ok if name in r]
        if not rows:
            continue
        s = {
            "inside": float(np.mean([x["inside"] for x in rows])),
            "den": float(np.mean([x["den"] for x in rows])),
            "num": float(np.mean([x["num"] for x in rows])),
            "response_median": float(np.median([x["response"] for x in rows])),
            "response_all": float(np.mean([x["all"] for x in rows])),
            "width_median": float(np.median([x["width"] for x in rows])),
        }
        if "poles" in rows[0]:
            s["poles"] = float(np.mean([x["poles"] for x in rows]))
        out[name] = s
    if ok and "factor" in ok[0]:
        out["calibration_factor_median"] = float(np.median([r["factor"] for r in ok]))
    out["n_points_median"] = float(np.median([r["n_points"] for r in ok])) if ok else None
    return out


def main(argv: Sequence[str] | None = None) -> dict[str, Any]:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=100)
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--samples", type=int, default=8192)
    ap.add_argument("--bootstrap", type=int, default=100)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--calibration", choices=("loo", "double"), default="loo")
    ap.add_argument("--save", default=None, help="Write the summary and per-seed rows (JSON).")
    args = ap.parse_args(argv)
    seeds = list(range(args.first_seed, args.first_seed + args.seeds))
    t0 = time.perf_counter()
    if args.jobs > 1:
        with ProcessPoolExecutor(max_workers=args.jobs) as pool:
            n = len(seeds)
            runs = list(
                pool.map(
                    one_run,
                    seeds,
                    [args.samples] * n,
                    [args.bootstrap] * n,
                    [args.calibration] * n,
                )
            )
    else:
        runs = [one_run(s, args.samples, args.bootstrap, args.calibration) for s in seeds]
    elapsed = time.perf_counter() - t0
    summary = summarise(runs)
    summary["seconds"] = elapsed
    summary["settings"] = vars(args)
    print(f"{len(seeds)} seeds, {elapsed:.0f} s on {args.jobs} processes")
    print(
        f"{'family':22} {'inside':>7} {'den':>6} {'num':>6} {'resp med':>9} "
        f"{'resp all':>9} {'width':>8} {'poles':>6}"
    )
    for name in FAMILIES:
        if name not in summary:
            continue
        s = summary[name]
        print(
            f"{name:22} {s['inside']:7.2f} {s['den']:6.2f} {s['num']:6.2f} "
            f"{s['response_median']:9.3f} {s['response_all']:9.2f} {s['width_median']:8.3f} "
            f"{s.get('poles', float('nan')):6.2f}"
        )
    print(json.dumps({k: v for k, v in summary.items() if k not in FAMILIES}, indent=1))
    if args.save:
        with open(args.save, "w", encoding="utf-8") as fh:
            json.dump({"summary": summary, "runs": runs}, fh, indent=1)
    return summary


if __name__ == "__main__":
    main()
