"""Modal intervals of the calibrated family against pyOMA-2's input/output SSI; prints figures.

On fresh Mini-Mast records (seeds 1000 and up, used nowhere else), at the default noise and
at three times the process and measurement noise, every record is run through

- the pipeline with its defaults (``quantify``: 100 redraws, double bootstrap 40 x 20,
  level 0.95), whose calibrated family carries its modal intervals
  (``CalibratedFamilies.modes``, ``"source": "redraws"``, one factor for all modes); the
  same redraws with one factor per mode (``pool_modes=False``); and, with ``--box``, the
  ranges over the calibrated family's root clusters (``"source": "box"``);
- pyOMA-2's input/output covariance SSI with its uncertainty
  (``SSI(method="IOcov", calc_unc=True)``, order 6, the hard criteria that need several
  channels switched off), 95 % intervals ``+-1.96`` standard deviations of frequency and
  damping, for each ``--nb`` (blocks of its uncertainty estimate; 50 is its default, 20
  gives the figures quoted in issue 15) and ``--br`` (block rows, default 20).

and the script prints, per noise level and method, the share of seed x mode cases whose
true frequency and damping both lie inside (and each alone, and per mode), the median
relative widths ``(hi - lo) / true value`` and the time per record.

Run: ``python benchmarks/bench_modal_intervals.py [--seeds 100] [--box] [--save FILE]``;
needs ``pip install pyOMA-2`` (``pip install -e .[bench]``) for the SSI rows.
"""

from __future__ import annotations

import argparse
import json
import logging
import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("TQDM_DISABLE", "1")  # pyOMA-2's progress bars
import platform
import time
import warnings
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

ORDER = 6


def true_modes() -> tuple[np.ndarray, np.ndarray]:
    """The Mini-Mast's three modes (frequency Hz, damping ratio), increasing frequency."""
    from intervalsysid.examples import minimast

    act = minimast.actual_system()
    s = np.log(act.poles[act.poles.imag > 0]) / act.dt
    f, zeta = np.abs(s) / (2 * np.pi), -s.real / np.abs(s)
    order = np.argsort(f)
    return f[order], zeta[order]


def _intervals(modes: list[dict[str, Any]]) -> dict[str, list[list[float]]]:
    return {
        "f": [list(md["frequency_hz"]) for md in modes],
        "zeta": [list(md["damping_ratio"]) for md in modes],
    }


def pyoma_intervals(data: Any, f_true: np.ndarray, br: int, nb: int) -> dict[str, Any]:
    """pyOMA-2's IOcov SSI at order 6: 95 % intervals (+-1.96 std), increasing frequency."""
    from pyoma2.algorithms import SSI
    from pyoma2.setup import SingleSetup

    setup = SingleSetup(data.y, fs=1.0 / data.dt)
    alg = SSI(
        name="ssi",
        method="IOcov",
        br=br,
        ordmax=max(2 * ORDER, 12),
        calc_unc=True,
        U=data.u,
        nb=nb,
        # MPC, MPD and the frequency CoV judge mode shapes over several channels: with one
        # output they reject every pole.
        hc={"xi_max": 0.2, "mpc_lim": None, "mpd_lim": None, "CoV_max": None},
    )
    setup.add_algorithms(alg)
    setup.run_by_name("ssi")
    alg.mpe(sel_freq=list(f_true), order_in=ORDER)
    r = alg.result
    fn, fs, xi, xs = (np.asarray(v, dtype=float) for v in (r.Fn, r.Fn_std, r.Xi, r.Xi_std))
    o = np.argsort(fn)
    fn, fs, xi, xs = fn[o], fs[o], xi[o], xs[o]
    return {
        "f": np.column_stack([fn - 1.96 * fs, fn + 1.96 * fs]).tolist(),
        "zeta": np.column_stack([xi - 1.96 * xs, xi + 1.96 * xs]).tolist(),
    }


def one_record(seed: int, scale: float, cfg: dict[str, Any]) -> dict[str, Any]:
    """Every method's intervals on one record, and their times."""
    logging.disable(logging.INFO)
    warnings.simplefilter("ignore")
    from intervalsysid.examples import minimast
    from intervalsysid.families.calibrated_modes import box_modes, calibrated_modes
    from intervalsysid.interval import family_root_clusters
    from intervalsysid.pipeline import IdentifySettings, UncertaintySettings, quantify

    f_true, _ = true_modes()
    rec = minimast.generate(
        seed=seed,
        process_noise_std=scale * minimast.PROCESS_NOISE_STD,
        measurement_noise_std=scale * minimast.MEASUREMENT_NOISE_STD,
    )
    out: dict[str, Any] = {"seed": seed, "methods": {}, "time": {}}
    t0 = time.perf_counter()
    res = quantify(
        rec.data,
        IdentifySettings(ORDER, num_degree=5),
        UncertaintySettings(bound=5e-8 * scale, bootstrap_seed=seed, jobs=1),
        analyze=False,
    )
    out["time"]["calibrated (whole run)"] = time.perf_counter() - t0
    cal = res.calibrated
    assert cal is not None and cal.modes is not None
    out["methods"]["calibrated, redraws"] = _intervals(cal.modes["discrete"]["modes"])
    draws, p0 = cal.bootstrap, res.nominal.parameters()
    t0 = time.perf_counter()
    per_mode = calibrated_modes(
        draws.parameters, p0, ORDER, rec.data.dt, 0.95, *draws.second_level(), pool_modes=False
    )
    out["time"]["calibrated, redraws (modal step alone)"] = time.perf_counter() - t0
    out["methods"]["calibrated, redraws, a factor per mode"] = _intervals(
        per_mode["discrete"]["modes"]
    )
    s3 = sorted(res.structure3["discrete"]["modes"], key=lambda md: md["frequency_hz"][0])
    out["methods"]["structure 3"] = _intervals(s3)
    if cfg["box"]:
        t0 = time.perf_counter()
        clusters = family_root_clusters(res.families["discrete_calibrated"])
        out["methods"]["calibrated, box"] = _intervals(box_modes(clusters, p0, ORDER, rec.data.dt))
        out["time"]["calibrated, box (root clusters)"] = time.perf_counter() - t0
    if cfg["pyoma"]:
        for br in cfg["br"]:
            for nb in cfg["nb"]:
                name = f"pyOMA-2 SSI IOcov, br {br}, nb {nb}"
                t0 = time.perf_counter()
                try:
                    out["methods"][name] = pyoma_intervals(rec.data, f_true, br, nb)
                except Exception as exc:  # a failed SSI is a figure too
                    out.setdefault("failed", {})[name] = f"{type(exc).__name__}: {exc}"
                out["time"][name] = time.perf_counter() - t0
    return out


def _worker(args: tuple[int, float, dict[str, Any]]) -> dict[str, Any]:
    return one_record(*args)


def summarise(runs: list[dict[str, Any]]) -> dict[str, Any]:
    """Coverage (both, each alone, per mode) and median relative widths per method."""
    f_true, z_true = true_modes()
    names = list(dict.fromkeys(n for r in runs for n in r["methods"]))
    out: dict[str, Any] = {"records": len(runs), "methods": {}}
    for name in names:
        have = [r["methods"][name] for r in runs if name in r["methods"]]
        f = np.array([h["f"] for h in have])  # (runs, modes, 2)
        z = np.array([h["zeta"] for h in have])
        in_f = (f[..., 0] <= f_true) & (f_true <= f[..., 1])
        in_z = (z[..., 0] <= z_true) & (z_true <= z[..., 1])
        both = in_f & in_z
        wf = (f[..., 1] - f[..., 0]) / f_true
        wz = (z[..., 1] - z[..., 0]) / z_true
        times = [r["time"][name] for r in runs if name in r.get("time", {})]
        out["methods"][name] = {
            "records": len(have),
            "coverage": float(both.mean()),
            "coverage_per_mode": both.mean(axis=0).tolist(),
            "frequency_coverage": float(in_f.mean()),
            "damping_coverage": float(in_z.mean()),
            "median_relative_width_frequency": float(np.median(wf)),
            "median_relative_width_damping": float(np.median(wz)),
            "median_relative_width_frequency_per_mode": np.median(wf, axis=0).tolist(),
            "median_relative_width_damping_per_mode": np.median(wz, axis=0).tolist(),
            "seconds_per_record": float(np.mean(times)) if times else None,
        }
    out["times"] = {
        k: float(np.mean([r["time"][k] for r in runs if k in r["time"]]))
        for k in dict.fromkeys(k for r in runs for k in r["time"])
    }
    out["failed"] = {
        k: sum(1 for r in runs if k in r.get("failed", {}))
        for k in dict.fromkeys(k for r in runs for k in r.get("failed", {}))
    }
    return out


def print_summary(label: str, s: dict[str, Any], reference: str | None) -> None:
    print(f"\n{label}: {s['records']} records")
    print(
        f"  {'method':<38} {'f and zeta':>10} {'per mode':>18} {'f':>6} {'zeta':>6} "
        f"{'width f':>9} {'width zeta':>10} {'x ref f':>8} {'x ref z':>8}"
    )
    ref = s["methods"].get(reference) if reference else None
    for name, m in s["methods"].items():
        per = " ".join(f"{100 * c:.0f}" for c in m["coverage_per_mode"])
        rf = rz = ""
        if ref is not None:
            wf, wz = "median_relative_width_frequency", "median_relative_width_damping"
            rf, rz = f"{m[wf] / ref[wf]:.2f}", f"{m[wz] / ref[wz]:.2f}"
        print(
            f"  {name:<38} {100 * m['coverage']:>9.1f}% {per:>18} "
            f"{100 * m['frequency_coverage']:>5.0f}% {100 * m['damping_coverage']:>5.0f}% "
            f"{m['median_relative_width_frequency']:>9.3g} "
            f"{m['median_relative_width_damping']:>10.3g} {rf:>8} {rz:>8}"
        )
    for k, t in s["times"].items():
        print(f"  time: {k}: {t:.3g} s per record")
    for k, n in s["failed"].items():
        print(f"  failed: {k}: {n} records")


def main(argv: Sequence[str] | None = None) -> dict[str, Any]:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--seeds", type=int, default=50)
    parser.add_argument("--first-seed", type=int, default=1000)
    parser.add_argument("--noise-scales", type=float, nargs="*", default=[1.0, 3.0])
    parser.add_argument("--jobs", type=int, default=min(2, os.cpu_count() or 1))
    parser.add_argument("--br", type=int, nargs="*", default=[20])
    parser.add_argument("--nb", type=int, nargs="*", default=[20, 50])
    parser.add_argument("--box", action="store_true", help="also the root clusters' ranges")
    parser.add_argument("--save", type=Path, default=None, help="write the summaries as JSON")
    args = parser.parse_args(argv)
    try:
        import pyoma2  # noqa: F401

        pyoma = True
    except ImportError:
        print("pyOMA-2 is not installed (pip install pyOMA-2): its rows are left out")
        pyoma = False
    cfg = {"box": args.box, "pyoma": pyoma, "br": args.br, "nb": args.nb}
    print(
        f"machine: {platform.platform()}, {os.cpu_count()} CPU(s), Python "
        f"{platform.python_version()}, {args.jobs} process(es), one BLAS thread each"
    )
    seeds = list(range(args.first_seed, args.first_seed + args.seeds))
    reference = f"pyOMA-2 SSI IOcov, br {args.br[0]}, nb {args.nb[0]}" if pyoma else None
    results: dict[str, Any] = {}
    t0 = time.perf_counter()
    for scale in args.noise_scales:
        tasks = [(s, scale, cfg) for s in seeds]
        if args.jobs > 1:
            with ProcessPoolExecutor(max_workers=args.jobs) as pool:
                runs = list(pool.map(_worker, tasks, chunksize=2))
        else:
            runs = [_worker(t) for t in tasks]
        label = f"noise x{scale:g}, seeds {seeds[0]}-{seeds[-1]}"
        results[label] = summarise(runs)
        print_summary(label, results[label], reference)
    print(f"\n({time.perf_counter() - t0:.0f} s in all; widths relative to the true values)")
    if args.save:
        args.save.write_text(json.dumps(results, indent=1) + "\n")
    return results


if __name__ == "__main__":
    main()
