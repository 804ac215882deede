"""Does the bootstrap see the estimator's spread?  The residual against the noise it stands for.

For each Mini-Mast record (N = 2000, order 6, the benchmark's settings) the nominal model's
parameters ``p0`` are compared with the actual ones, in units of one bootstrap's spread
(100 single-level redraws, phase-randomised): along each principal axis ``i`` of the
redraws' deviations about ``p0``, ``z_i = v_i . (p0 - p) / sqrt(lambda_i)``.  A bootstrap
that sees the spread gives an RMS ``z`` of 1 on every axis.  Redraws of:

- ``none``: the output error ``y - yhat`` as it is (the bootstrap before 2026-12-16);
- ``oracle``: the record's actual noise (known in a simulation, never in a measurement);
- ``linear``: the output error with what a refit of ``B``, ``D`` and the initial state
  absorbs put back (:mod:`intervalsysid.identify.leverage`);
- ``leverage``: and what a refit of the poles absorbs (the default).

It also prints the share of the actual noise's power left in the output error in the bins
of the three modes (median over records), and what the correction estimates it to be.

Usage: ``python studies/residual_leverage.py [--seeds 200] [--noise-scale 1] [--jobs 2]
[--save FILE]``.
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

VARIANTS = ("none", "oracle", "linear", "leverage")
MODES_HZ = (0.80, 4.36, 6.16)
DRAWS = 100


def one_record(args: tuple[int, float]) -> dict[str, Any]:
    from intervalsysid.examples import minimast
    from intervalsysid.identify import bootstrap as bs
    from intervalsysid.identify.nominal import identify_nominal

    seed, scale = args
    rec = minimast.generate(
        seed=seed,
        process_noise_std=scale * minimast.PROCESS_NOISE_STD,
        measurement_noise_std=scale * minimast.MEASUREMENT_NOISE_STD,
    )
    data = rec.data
    nom = identify_nominal(data, order=6, num_degree=5)
    yhat = bs._response_with_initial_state(nom, data)
    y_e = data.y[:, 0] - yhat
    noise = (rec.process_noise_output + rec.measurement_noise)[:, 0]
    settings = {
        "order": nom.order,
        "num_degree": nom.num_degree,
        "observer_order": nom.observer_order,
        "hankel_rows": nom.hankel_rows,
        "hankel_cols": nom.hankel_cols,
    }
    out: dict[str, Any] = {"error": (nom.parameters() - minimast.actual_system().parameters)}
    bins = [round(f * data.samples * data.dt) for f in MODES_HZ]
    V = np.abs(np.fft.rfft(noise)) ** 2
    out["left"] = (np.abs(np.fft.rfft(y_e)) ** 2 / V)[bins]
    for name in VARIANTS:
        if name == "oracle":
            e = noise
        else:
            e, kept = bs.restored_residual(name, nom, data, y_e)
            if kept is not None:
                out[f"kept_{name}"] = kept[bins]
        st = bs.DrawState(
            u=data.u,
            dt=data.dt,
            yhat=yhat,
            y_e=e,
            seed=seed,
            method="phase",
            block_length=None,
            inner=0,
            inner_for=0,
            settings=settings,
            y_e_spectrum=np.fft.rfft(e),
            base=data,
        )
        rows = [r[1] for r in bs.draw_range(st, range(DRAWS)) if r[1] is not None]
        dev = np.array(rows) - nom.parameters()
        lam, vec = np.linalg.eigh(dev.T @ dev / len(dev))
        out[name] = (vec.T @ out["error"]) / np.sqrt(lam)  # smallest spread first
    return out


def summarise(runs: list[dict[str, Any]]) -> dict[str, Any]:
    s: dict[str, Any] = {"records": len(runs)}
    for name in VARIANTS:
        z = np.array([r[name] for r in runs])
        s[name] = {
            "rms_z_per_axis": np.sqrt(np.mean(z**2, axis=0)).round(3).tolist(),
            "median_sum_z2_over_axes": float(np.median(np.mean(z**2, axis=1))),
            "share_max_abs_z_below_3.2": float(np.mean(np.max(np.abs(z), axis=1) < 3.2)),
        }
    s["noise_power_left_in_residual"] = dict(
        zip(
            map(str, MODES_HZ),
            np.median([r["left"] for r in runs], axis=0).round(3).tolist(),
            strict=True,
        )
    )
    for name in ("linear", "leverage"):
        s[f"kept_estimated_{name}"] = dict(
            zip(
                map(str, MODES_HZ),
                np.mean([r[f"kept_{name}"] for r in runs], axis=0).round(3).tolist(),
                strict=True,
            )
        )
    return s


def main(argv: Sequence[str] | None = None) -> dict[str, Any]:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=200)
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--noise-scale", type=float, default=1.0)
    ap.add_argument("--jobs", type=int, default=min(2, os.cpu_count() or 1))
    ap.add_argument("--save", type=Path, default=None)
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    tasks = [(s, args.noise_scale) for s in range(args.first_seed, args.first_seed + args.seeds)]
    if args.jobs > 1:
        with ProcessPoolExecutor(args.jobs) as pool:
            runs = list(pool.map(one_record, tasks, chunksize=4))
    else:
        runs = [one_record(t) for t in tasks]
    s = summarise(runs)
    s["seeds"] = [tasks[0][0], tasks[-1][0]]
    s["noise_scale"] = args.noise_scale
    print(f"{s['records']} records, noise x{args.noise_scale:g}, {DRAWS} redraws each")
    print(f"{'redraws of':10s} {'median mean z^2':>15s} {'max|z|<3.2':>10s}  RMS z per axis")
    for name in VARIANTS:
        v = s[name]
        print(
            f"{name:10s} {v['median_sum_z2_over_axes']:15.2f} "
            f"{v['share_max_abs_z_below_3.2']:10.1%}  {v['rms_z_per_axis']}"
        )
    print("noise power left in the residual (median):", s["noise_power_left_in_residual"])
    for name in ("linear", "leverage"):
        print(f"kept share estimated ({name}):", s[f"kept_estimated_{name}"])
    print(f"({time.perf_counter() - t0:.0f} s on {args.jobs} processes)")
    if args.save:
        args.save.write_text(json.dumps(s, indent=1) + "\n")
    return s


if __name__ == "__main__":
    main()
