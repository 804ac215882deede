"""Mini-Mast: OKID/ERA, OKID/ERA refined by output error, SRIM and N4SID over many seeds.

Run: ``python benchmarks/bench_nominal.py`` (100 seeds at the default noise and at three times
it, about five minutes on 2 cores); ``--seeds 100 --first-seed 1000`` picks the records,
``--noise 1 3`` the noise levels (multiples of both of ``minimast.generate``'s default
standard deviations, process 1e-5 and measurement 1e-8), ``--jobs 2`` the worker processes
(one record at a time each; the figures do not depend on it, the times a little),
``--save FILE`` writes the summary and the per-seed figures as JSON.

The first seed is 1000: the project's defaults (observer order, Hankel size) were chosen on
seeds 0-99, so these records are fresh.  Order 6, numerator degree 5 (``D = 0``), 2000
samples, as in the demo.

Methods (each on the whole record):

- ``okid-era``: ``identify_nominal(data, 6, num_degree=5)``;
- ``okid-era+oe``: the same, then ``refine_output_error`` (the time is the sum);
- ``srim-h300``: mdof's SRIM (``mdof.realize.srim``, ``horizon`` 300: its default
  ``min(300, N)``; ``B``, ``D`` and the initial state by its own least squares);
- ``n4sid-i20``: nfoursid's N4SID (PO-MOESP), ``num_block_rows`` 20.

The peers are called as in ``bench_mimo.py`` (``srim_model``, ``n4sid_model``).  They
estimate ``D``; their transfer function is that of their strictly proper part
(``ss_to_tf(A, B, C, 0, strictly_proper=True)``, the same numerator degree as ours), and
their parameters ``[d_5..d_0, n_5..n_0]`` come from ``params_from_tf`` as ours do.

Figures per method and noise level, over the seeds:

- ``pole err``: per record, for each true pole the relative error ``|p - p_true| / |p_true|``
  of the identified pole matched to it (``linear_sum_assignment`` on ``|p - p_true|``),
  the median over the six poles; over the records its median and 90th percentile;
  ``largest``: the same with the largest of the six instead of the median (the median
  over poles does not see one mode lost);
- ``missed``: share of records where the pole matched to a mode has its frequency off by
  more than the mode's half-power bandwidth ``2 zeta f``: the mode was not found;
- ``f err`` / ``zeta err``: per mode (0.80, 4.36, 6.16 Hz) the median over records of the
  |relative error| of the matched pole's natural frequency / damping ratio; ``zeta bias``
  the mean over records of the signed relative error of the damping;
- per parameter the bias (mean error) and RMS error over records; summarised per group
  (denominator, numerator) by the median of ``RMS / |p_true|`` and the largest
  ``|bias| / RMS`` (with ``n`` records a bias is significant at about 2 standard errors
  when ``|bias| / RMS > 2 / sqrt(n)``: 0.2 for 100);
- ``time``: median over records of the identification's wall time (min of 3 runs);
- ``fail`` / ``unstable``: share of records where the method raised or gave non-finite
  numbers / gave a pole with ``|z| >= 1``; the accuracy figures are over the records
  without failure (unstable models included).

The ``target`` line: OKID/ERA + OE's median pole error against SRIM's on the same records
(issue 15: no worse), with the paired share of records where one beats the other.
"""

from __future__ import annotations

import argparse
import datetime
import inspect
import json
import math
import os
import re
import time
from concurrent.futures import ProcessPoolExecutor
from typing import Any

import numpy as np

from bench_mimo import _machine, _source, _timed, _versions, n4sid_model, srim_model

ORDER = 6
NUM_DEGREE = 5
METHODS = ("okid-era", "okid-era+oe", "srim-h300", "n4sid-i20")
SRIM_HORIZON = 300
N4SID_ROWS = 20

_BLAS_LIMIT: Any = None  # the worker's threadpoolctl limiter, kept alive


def _init_worker() -> None:
    """Load every library that brings a BLAS, then limit them all to one thread."""
    global _BLAS_LIMIT
    import mdof.realize  # noqa: F401
    import nfoursid.nfoursid  # noqa: F401
    import pandas  # noqa: F401
    import scipy.linalg
    import scipy.optimize
    import scipy.signal  # noqa: F401
    from threadpoolctl import threadpool_limits

    import intervalsysid.identify.nominal
    import intervalsysid.identify.refine  # noqa: F401

    _BLAS_LIMIT = threadpool_limits(1)


def default_noise() -> tuple[float, float]:
    """``minimast.generate``'s default process and measurement noise std (the demo's)."""
    from intervalsysid.examples import minimast

    params = inspect.signature(minimast.generate).parameters
    return (
        float(params["process_noise_std"].default),
        float(params["measurement_noise_std"].default),
    )


def _statespace(model: Any) -> tuple[np.ndarray, np.ndarray]:
    """Poles and parameters of a peer's ``(A, B, C, D)``, its strictly proper part."""
    from intervalsysid.transfer import params_from_tf, ss_to_tf

    A, B, C, _ = (np.atleast_2d(np.asarray(x, dtype=float)) for x in model)
    num, den = ss_to_tf(A, B, C, np.zeros((C.shape[0], B.shape[1])), strictly_proper=True)
    return np.linalg.eigvals(A), params_from_tf(num[0, 0], den)


def identify_record(task: tuple[int, float]) -> dict[str, Any]:
    """Every method on one record: per method its parameters, time, stability or error."""
    from intervalsysid.examples import minimast
    from intervalsysid.identify.nominal import identify_nominal
    from intervalsysid.identify.refine import refine_output_error

    seed, scale = task
    w_std, v_std = default_noise()
    rec = minimast.generate(
        seed=seed, process_noise_std=scale * w_std, measurement_noise_std=scale * v_std
    )
    data, u, y = rec.data, rec.data.u, rec.data.y

    def okid_era() -> Any:
        return identify_nominal(data, ORDER, num_degree=NUM_DEGREE)

    def okid_era_oe() -> Any:
        return refine_output_error(identify_nominal(data, ORDER, num_degree=NUM_DEGREE), data)

    calls = {
        "okid-era": okid_era,
        "okid-era+oe": okid_era_oe,
        "srim-h300": lambda: srim_model(u, y, ORDER, SRIM_HORIZON),
        "n4sid-i20": lambda: n4sid_model(u, y, ORDER, N4SID_ROWS),
    }
    out: dict[str, Any] = {"seed": seed, "noise": scale}
    for label in METHODS:
        row: dict[str, Any] = {}
        try:
            with np.errstate(all="ignore"):
                result, seconds = _timed(calls[label])
                if label == "okid-era":
                    poles, params = result.poles, result.parameters()
                elif label == "okid-era+oe":
                    poles, params = result.model.poles, result.model.parameters()
                    row["oe"] = {
                        "iterations": result.iterations,
                        "converged": result.converged,
                        "cost_ratio": result.cost / result.cost_initial,
                    }
                else:
                    poles, params = _statespace(result)
                    row["D"] = float(np.atleast_2d(result[3])[0, 0])
        except Exception as exc:  # a method failing is a result, not a crash of the benchmark
            row["error"] = repr(exc)
            out[label] = row
            continue
        if not (np.all(np.isfinite(poles)) and np.all(np.isfinite(params))):
            row["error"] = "non-finite model"
            out[label] = row
            continue
        row.update(
            seconds=seconds,
            stable=bool(np.max(np.abs(poles)) < 1.0),
            params=[float(f"{p:.10g}") for p in params],
        )
        out[label] = row
    return out


def _matched(poles: np.ndarray, true: np.ndarray) -> np.ndarray:
    """The identified pole matched to each true pole (minimal total distance)."""
    from scipy.optimize import linear_sum_assignment

    cost = np.abs(true[:, None] - poles[None, :])
    rows, cols = linear_sum_assignment(cost)
    out = np.empty_like(true)
    out[rows] = poles[cols]
    return out


def record_errors(params: list[float]) -> dict[str, Any]:
    """Pole error (median and largest over poles), per mode the signed relative errors of
    frequency and damping, and whether a mode was missed."""
    from intervalsysid.examples import minimast
    from intervalsysid.identify.era import damping_ratio, natural_frequency

    true = minimast.actual_system()
    poles = np.roots(np.concatenate([[1.0], params[:ORDER]]))
    p = _matched(poles, true.poles)
    rel = np.abs(p - true.poles) / np.abs(true.poles)
    upper = true.poles[: ORDER // 2]  # the upper pole of each pair (0.80, 6.16, 4.36 Hz)
    f_true = natural_frequency(upper, "z", true.dt)
    z_true = damping_ratio(upper, "z")
    got = p[: ORDER // 2]
    f_err = (natural_frequency(got, "z", true.dt) - f_true) / f_true
    z_err = (damping_ratio(got, "z", at_origin=-1.0) - z_true) / z_true
    order = np.argsort(f_true)
    return {
        "pole": float(np.median(rel)),
        "pole_max": float(np.max(rel)),
        # Off by more than the mode's half-power bandwidth 2 zeta f: not that mode.
        "missed": bool(np.any(np.abs(f_err) > 2.0 * z_true)),
        "f": f_err[order].tolist(),
        "zeta": z_err[order].tolist(),
        "f_true": f_true[order].tolist(),
    }


def summarise(records: list[dict[str, Any]], label: str) -> dict[str, Any]:
    """The figures of one method over the records of one noise level."""
    from intervalsysid.examples import minimast

    true = minimast.actual_system().parameters
    rows = [r[label] for r in records]
    ok = [r for r in rows if "error" not in r]
    n = len(rows)
    out: dict[str, Any] = {
        "records": n,
        "failed": n - len(ok),
        "fail_share": (n - len(ok)) / n,
        "unstable_share": sum(not r["stable"] for r in ok) / n,
        "errors": sorted({r["error"] for r in rows if "error" in r}),
    }
    if not ok:
        return out
    errs = [record_errors(r["params"]) for r in ok]
    pole = np.array([e["pole"] for e in errs])
    pole_max = np.array([e["pole_max"] for e in errs])
    f = np.array([e["f"] for e in errs])
    z = np.array([e["zeta"] for e in errs])
    P = np.array([r["params"] for r in ok]) - true
    bias = P.mean(axis=0)
    rms = np.sqrt(np.mean(P**2, axis=0))
    ratio = np.abs(bias) / rms
    rel_rms = rms / np.abs(true)
    den, num = slice(0, ORDER), slice(ORDER, None)
    out.update(
        pole_err_median=float(np.median(pole)),
        pole_err_p90=float(np.percentile(pole, 90)),
        pole_max_err_median=float(np.median(pole_max)),
        pole_max_err_p90=float(np.percentile(pole_max, 90)),
        missed_share=sum(e["missed"] for e in errs) / n,
        mode_hz=[round(x, 4) for x in errs[0]["f_true"]],
        f_err_median=np.median(np.abs(f), axis=0).tolist(),
        zeta_err_median=np.median(np.abs(z), axis=0).tolist(),
        f_bias=f.mean(axis=0).tolist(),
        zeta_bias=z.mean(axis=0).tolist(),
        bias=bias.tolist(),
        rms=rms.tolist(),
        bias_over_rms=ratio.tolist(),
        den_rms_rel_median=float(np.median(rel_rms[den])),
        den_bias_over_rms_max=float(np.max(ratio[den])),
        num_rms_rel_median=float(np.median(rel_rms[num])),
        num_bias_over_rms_max=float(np.max(ratio[num])),
        seconds_median=float(np.median([r["seconds"] for r in ok])),
    )
    if label == "okid-era+oe":
        oe = [r["oe"] for r in ok]
        out["oe_iterations_median"] = float(np.median([o["iterations"] for o in oe]))
        out["oe_converged_share"] = sum(o["converged"] for o in oe) / len(oe)
        out["oe_cost_ratio_median"] = float(np.median([o["cost_ratio"] for o in oe]))
    return out


def _e(x: float) -> str:
    return f"{x:.2e}" if math.isfinite(x) else "nan"


def print_tables(scale: float, summary: dict[str, dict[str, Any]], n_rec: int) -> None:
    w_std, v_std = default_noise()
    print()
    print(
        f"noise x{scale:g} (process {scale * w_std:.1e}, measurement {scale * v_std:.1e}), "
        f"{n_rec} records"
    )
    print(
        f"{'method':<12} {'pole err med':>12} {'p90':>9} {'largest med':>11} {'p90':>9} "
        f"{'missed':>6} {'fail':>5} {'unst.':>5} {'time ms':>8}"
    )
    for label, s in summary.items():
        if "pole_err_median" not in s:
            print(f"{label:<12} all failed: {s['errors']}")
            continue
        print(
            f"{label:<12} {_e(s['pole_err_median']):>12} {_e(s['pole_err_p90']):>9} "
            f"{_e(s['pole_max_err_median']):>11} {_e(s['pole_max_err_p90']):>9} "
            f"{100 * s['missed_share']:>5.0f}% {100 * s['fail_share']:>4.0f}% "
            f"{100 * s['unstable_share']:>4.0f}% {1e3 * s['seconds_median']:>8.1f}"
        )
    first = next((s for s in summary.values() if "mode_hz" in s), None)
    hz = "/".join(f"{h:.2f}" for h in first["mode_hz"]) if first else "?"
    print(
        f"per mode ({hz} Hz): median |rel. error| of frequency and damping, mean signed "
        "rel. error (bias) of damping"
    )
    print(f"{'method':<12} {'f err':>26} {'zeta err':>26} {'zeta bias':>29}")
    for label, s in summary.items():
        if "pole_err_median" not in s:
            continue
        f = "/".join(_e(x) for x in s["f_err_median"])
        z = "/".join(_e(x) for x in s["zeta_err_median"])
        zb = "/".join(f"{x:+.2e}" for x in s["zeta_bias"])
        print(f"{label:<12} {f:>26} {z:>26} {zb:>29}")
    print(
        f"{'method':<12} {'den RMS/|p|':>11} {'den max|b|/RMS':>14} {'num RMS/|p|':>11} "
        f"{'num max|b|/RMS':>14}   (median over the group's coefficients / largest)"
    )
    for label, s in summary.items():
        if "pole_err_median" not in s:
            continue
        print(
            f"{label:<12} {_e(s['den_rms_rel_median']):>11} {s['den_bias_over_rms_max']:>14.2f} "
            f"{_e(s['num_rms_rel_median']):>11} {s['num_bias_over_rms_max']:>14.2f}"
        )
    names = [f"d{ORDER - 1 - i}" for i in range(ORDER)] + [
        f"n{NUM_DEGREE - i}" for i in range(NUM_DEGREE + 1)
    ]
    print("|bias|/RMS per coefficient: " + " ".join(f"{n:>5}" for n in names))
    for label, s in summary.items():
        if "bias_over_rms" in s:
            print(f"  {label:<25} " + " ".join(f"{x:5.2f}" for x in s["bias_over_rms"]))
    for label, s in summary.items():
        if s["errors"]:
            print(f"  {label} failed on {s['failed']} record(s): {'; '.join(s['errors'])}")
    oe = summary.get("okid-era+oe", {})
    if "oe_iterations_median" in oe:
        print(
            f"  OE: median {oe['oe_iterations_median']:.0f} residual evaluations, converged on "
            f"{100 * oe['oe_converged_share']:.0f} % of records, cost / ERA's cost median "
            f"{oe['oe_cost_ratio_median']:.4f}"
        )


def paired(records: list[dict[str, Any]], a: str, b: str) -> tuple[float, int]:
    """Share of records (where both succeeded) on which ``a``'s pole error is below ``b``'s."""
    wins = n = 0
    for r in records:
        if "error" in r[a] or "error" in r[b]:
            continue
        n += 1
        wins += record_errors(r[a]["params"])["pole"] < record_errors(r[b]["params"])["pole"]
    return (wins / n if n else math.nan), n


def print_targets(scale: float, records: list[dict[str, Any]], summary: dict[str, Any]) -> None:
    oe, srim = summary["okid-era+oe"], summary["srim-h300"]
    if "pole_err_median" not in oe or "pole_err_median" not in srim:
        print(f"target x{scale:g}: cannot compare (a method failed on every record)")
        return
    met = oe["pole_err_median"] <= srim["pole_err_median"]
    share, n = paired(records, "okid-era+oe", "srim-h300")
    print(
        f"target x{scale:g}: OE median pole error {_e(oe['pole_err_median'])} vs SRIM "
        f"{_e(srim['pole_err_median'])} ({'met' if met else 'MISSED'}: no worse); OE better "
        f"on {100 * share:.0f} % of {n} records"
    )
    pairs = (("okid-era+oe", "okid-era"), ("okid-era", "srim-h300"), ("n4sid-i20", "srim-h300"))
    for a, b in pairs:
        share, n = paired(records, a, b)
        print(f"  paired x{scale:g}: {a} better than {b} on {100 * share:.0f} % of {n} records")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=100, help="records per noise level")
    parser.add_argument("--first-seed", type=int, default=1000, help="seed of the first record")
    parser.add_argument(
        "--noise", type=float, nargs="+", default=[1.0, 3.0], help="noise multiples"
    )
    parser.add_argument("--jobs", type=int, default=2, help="worker processes")
    parser.add_argument("--save", metavar="FILE", help="write the figures as JSON")
    args = parser.parse_args()
    if args.seeds < 1 or args.jobs < 1 or args.first_seed < 0:
        parser.error("--seeds and --jobs must be >= 1, --first-seed >= 0")

    started = time.perf_counter()
    w_std, v_std = default_noise()
    print(f"machine: {_machine()}")
    print(f"date: {datetime.date.today().isoformat()}; {_versions()}")
    print(f"source: {_source()}; load average at start {os.getloadavg()[0]:.2f}")
    print(
        f"Mini-Mast, order {ORDER}, numerator degree {NUM_DEGREE}, seeds {args.first_seed} to "
        f"{args.first_seed + args.seeds - 1}, noise x{' x'.join(f'{s:g}' for s in args.noise)} "
        f"(x1: process {w_std:g}, measurement {v_std:g}); {args.jobs} worker(s), BLAS 1 thread"
    )
    seeds = range(args.first_seed, args.first_seed + args.seeds)
    tasks = [(seed, float(scale)) for scale in args.noise for seed in seeds]
    if args.jobs == 1:
        _init_worker()
        results = [identify_record(t) for t in tasks]
    else:
        with ProcessPoolExecutor(max_workers=args.jobs, initializer=_init_worker) as pool:
            results = list(pool.map(identify_record, tasks))
    elapsed = time.perf_counter() - started

    saved: dict[str, Any] = {
        "command": "python benchmarks/bench_nominal.py "
        f"--seeds {args.seeds} --first-seed {args.first_seed} "
        f"--noise {' '.join(f'{s:g}' for s in args.noise)} --jobs {args.jobs}",
        "date": datetime.date.today().isoformat(),
        "machine": _machine(),
        "versions": _versions(),
        "source": _source(),
        "order": ORDER,
        "num_degree": NUM_DEGREE,
        "noise_x1": {"process": w_std, "measurement": v_std},
        "seconds_total": elapsed,
        "levels": [],
    }
    for scale in args.noise:
        records = [r for r in results if r["noise"] == float(scale)]
        summary = {label: summarise(records, label) for label in METHODS}
        print_tables(scale, summary, len(records))
        print_targets(scale, records, summary)
        saved["levels"].append(
            {
                "noise": scale,
                "summary": summary,
                "records": records,
            }
        )
    print()
    print(f"total {elapsed:.0f} s; load average at end {os.getloadavg()[0]:.2f} (1 min)")
    if args.save:
        text = json.dumps(saved, indent=1)
        # Lists of numbers on one line each: the file stays readable and a quarter the size.
        text = re.sub(
            r"\[\s+([-+0-9.eE,\s]+?)\s+\]", lambda m: "[" + " ".join(m[1].split()) + "]", text
        )
        with open(args.save, "w", encoding="utf-8") as fh:
            fh.write(text + "\n")
        print(f"saved {args.save}")


if __name__ == "__main__":
    main()
