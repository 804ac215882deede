"""Coverage study: how often the paper's interval models hold the actual Mini-Mast model.

Runs the benchmark (``intervalsysid demo minimast`` settings: N = 2000, order 6, numerator
degree 5, bound 5e-8, automatic ranges) over many seeds, for each weighting of ``R``, and
prints per family:

- ``inside``: the share of runs whose actual model lies in the family (every coordinate of
  ``p - p0`` inside its interval, numerator and denominator); ``den`` and ``num`` alone;
- ``len/err``: the median over runs and coefficients of interval length over the error it
  should cover (structure 1: ``(p+ - p-) / |p - p0|``; structure 2: ``(beta+ - beta-) /
  |Delta q_true|``), the paper's "about ten times";
- ``sv decades``: the median spread ``log10(s_1 / s_m)`` of the singular values of
  ``Delta_d`` (the paper: 4.6);
- ``N_p`` and the median ``|Delta g_perp| / |g_e|`` (the paper: below 0.01 everywhere);
- per discrete family, whether the true frequency response lies inside the family widened
  by the nonparametric bound ``|Delta G| = 5e-8``: the median share of frequencies
  covered, the share of runs covered at every frequency, the median width of the widened
  envelope relative to ``|g0|``, and the share of runs with unbounded frequencies;
- with ``--bootstrap B --levels 0.8 0.9 0.95 0.99``, the calibration curve of the calibrated
  families: each run's families sized at every level from its one bootstrap (the rule's
  ratios, :mod:`intervalsysid.families.calibration_curve`), the share of runs holding the
  actual parameters at each level with its Monte Carlo standard error.

Usage: ``python studies/coverage.py [--seeds 100] [--halfwidths 20] [--jobs 2]``.
"""

from __future__ import annotations

import argparse
import json
import os

# One BLAS thread per worker: the study runs one process per core.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
import sys
import time
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from intervalsysid.families.structures import parameter_coordinates, parameter_membership
from intervalsysid.settings import UncertaintySettings

FAMILIES = (
    "discrete_structure1",
    "discrete_structure2",
    "continuous_structure1",
    "continuous_structure2",
)
CALIBRATED = ("discrete_calibrated", "continuous_calibrated")


@dataclass(frozen=True)
class Config:
    weighting: str
    halfwidths: float = 20.0
    bound: float = 5e-8
    process_noise_scale: float = 1.0
    responses: bool = True
    clusters: bool = False
    bootstrap: int = 0
    resampling: str = "phase"
    residual_correction: str = "leverage"
    warm_up: int = 0
    calibration: str = "double"
    inner: int = 20
    calibration_draws: int = 60
    levels: tuple[float, ...] = ()


def one_run(seed: int, cfg: Config) -> dict[str, Any]:
    """One seed of the benchmark; what the study aggregates."""
    from intervalsysid.errors import InputError
    from intervalsysid.examples import minimast
    from intervalsysid.families.continuous import continuous_parameters
    from intervalsysid.pipeline import IdentifySettings, quantify

    rec = minimast.generate(
        seed=seed,
        process_noise_std=cfg.process_noise_scale * minimast.PROCESS_NOISE_STD,
        measurement_noise_std=cfg.process_noise_scale * minimast.MEASUREMENT_NOISE_STD,
        warm_up=cfg.warm_up,
    )
    try:
        res = quantify(
            rec.data,
            IdentifySettings(order=6, num_degree=5),
            UncertaintySettings(
                bound=cfg.bound * cfg.process_noise_scale,
                weighting=cfg.weighting,
                auto_halfwidths=cfg.halfwidths,
                bootstrap=cfg.bootstrap,
                bootstrap_seed=seed,
                resampling=cfg.resampling,
                residual_correction=cfg.residual_correction,
                calibration=cfg.calibration,
                inner_bootstrap=cfg.inner,
                calibration_draws=cfg.calibration_draws,
                jobs=1,
            ),
            analyze=False,
        )
    except InputError as exc:
        return {"seed": seed, "failed": str(exc)}
    actual = minimast.actual_system()
    p = actual.parameters
    p0 = res.nominal.parameters()
    ps = continuous_parameters(p, 6, 5, actual.dt)
    out: dict[str, Any] = {"seed": seed, "n_points": res.selection.n_points}
    if cfg.bootstrap:
        out["factor"] = res.calibration["discrete_calibrated"].factor
    for name in [n for n in (*FAMILIES, *CALIBRATED) if n in res.families]:
        fam = res.families[name]
        truth = ps if name.startswith("continuous") else p
        ref = res.p_s0 if name.startswith("continuous") else p0
        a, b = parameter_coordinates(fam, truth)
        a_in, b_in = parameter_membership(fam, truth)
        den_in, num_in = bool(np.all(b_in)), bool(np.all(a_in))
        lengths = np.concatenate(
            [
                fam.denominator.upper - fam.denominator.lower,
                fam.numerator.upper - fam.numerator.lower,
            ]
        )
        if name.endswith("structure1"):
            err = np.abs(truth - ref)
        else:
            err = np.abs(np.concatenate([b, a]))
        del ref
        with np.errstate(divide="ignore"):
            ratio = lengths / err
        out[name] = {
            "inside": den_in and num_in,
            "den": den_in,
            "num": num_in,
            "ratio": float(np.median(ratio)),
            "den_ratio": float(np.median(ratio[: b.size])),
        }
    if cfg.bootstrap and cfg.levels:
        curve_inputs(res, out, {"discrete_calibrated": p, "continuous_calibrated": ps})
    if cfg.responses:
        out["response"] = response_coverage(res, actual)
    if cfg.clusters:
        out["clusters_hold_poles"] = clusters_hold_poles(res)
    sv = res.structures.singular_values["discrete_structure2"][1]
    out["sv_decades"] = float(np.log10(sv[0] / sv[-1])) if sv[-1] > 0 else float("inf")
    out["perp_median"] = float(np.median(res.realizations.perp_ratio))
    out["perp_max"] = float(np.max(res.realizations.perp_ratio))
    if cfg.bootstrap:
        out["modes"] = modal_coverage(res, actual)
    return out


def curve_inputs(res: Any, out: dict[str, Any], truths: dict[str, Any]) -> None:
    """Per calibrated family: the actual parameters' box ratio and the rule's ratios.

    The family at level ``L`` holds the actual parameters when the ratio is at most the
    ``L`` quantile of the ratios (:func:`~intervalsysid.families.calibration_curve.
    calibration_curve`); at the run's own level this must agree with ``inside``.
    """
    from intervalsysid.families.calibration_curve import box_ratio, calibration_ratios

    ratios = calibration_ratios(res)
    for name, truth in truths.items():
        k = res.calibration[name].factor
        r = box_ratio(res.families[name], truth, k)
        if (r <= k * (1.0 + 1e-12)) != out[name]["inside"]:
            raise RuntimeError(
                f"seed {out['seed']}, {name}: box ratio {r!r} against k = {k!r} disagrees "
                f"with the membership test ({out[name]['inside']})"
            )
        out[name]["truth_ratio"] = r
        out[name]["ratios"] = ratios[name].tolist()


def response_coverage(res: Any, actual: Any) -> dict[str, Any]:
    """Per discrete family: is the true frequency response inside the envelope + |dG|?

    On the spectrum's grid: the share of frequencies covered, whether every frequency is,
    and the median width of the widened envelope relative to ``|g0|`` (``inf`` where a
    member has a pole on the unit circle).
    """
    from intervalsysid.interval import frequency_envelope
    from intervalsysid.pipeline import combined_envelope_check

    spec = res.spectrum
    g_true = actual.frequency_response(spec.frequency_hz)
    dG = res.nonparametric.magnitude(spec.frequency_hz)
    everywhere = np.ones(spec.frequency_hz.size, dtype=bool)
    out = {}
    names = [
        n
        for n in ("discrete_structure1", "discrete_structure2", "discrete_calibrated")
        if n in res.families
    ]
    for name in names:
        fam = res.families[name]
        env = frequency_envelope(fam, spec.frequency_hz)
        chk = combined_envelope_check(env, g_true, everywhere, dG)
        ghat = combined_envelope_check(env, spec.g_hat, spec.valid, dG)
        width = (env.magnitude_upper + dG - np.maximum(env.magnitude_lower - dG, 0)) / np.abs(
            spec.g0
        )
        out[name] = {
            "fraction": chk["fraction"],
            "all": chk["fraction"] == 1.0,
            "ghat_fraction": ghat["fraction"],
            "ghat_all": ghat["fraction"] == 1.0,
            "width": float(np.median(width)),
            "unbounded": chk["unbounded_points"] > 0,
        }
    return out


def clusters_hold_poles(res: Any) -> bool:
    """Fig. 8's claim: the structure-2 root clusters contain every realised model's poles."""
    from intervalsysid.interval import family_root_clusters

    fam = res.families["discrete_structure2"]
    clusters = family_root_clusters(fam)
    p0 = res.nominal.parameters()
    m = res.nominal.order
    poles = np.concatenate([np.roots(np.r_[1.0, (p0 + dp)[:m]]) for dp in res.realizations.delta_p])
    return bool(np.all(clusters.contains(poles, tol=1e-9)))


def modal_coverage(res: Any, actual: Any) -> dict[str, list[float]]:
    """Per true mode: inside the calibrated modal intervals (frequency and damping), widths.

    Each true mode (``log(z) / T`` of the actual upper poles) is compared with the
    calibrated family's discrete entry of the nearest nominal pole
    (``CalibratedFamilies.modes``); widths are relative to the true values.
    """
    modes = res.calibrated.modes["discrete"]["modes"]
    out: dict[str, list[float]] = {"f_in": [], "zeta_in": [], "both": [], "wf": [], "wz": []}
    for z in sorted(actual.poles[actual.poles.imag > 0], key=lambda z: abs(np.log(z))):
        s = np.log(z) / actual.dt
        f, zeta = abs(s) / (2 * np.pi), -s.real / abs(s)
        md = min(modes, key=lambda e: abs(complex(*e["nominal_pole"]) - z))
        (f_lo, f_hi), (z_lo, z_hi) = md["frequency_hz"], md["damping_ratio"]
        out["f_in"].append(f_lo <= f <= f_hi)
        out["zeta_in"].append(z_lo <= zeta <= z_hi)
        out["both"].append(out["f_in"][-1] and out["zeta_in"][-1])
        out["wf"].append((f_hi - f_lo) / f)
        out["wz"].append((z_hi - z_lo) / zeta)
    return out


def study(seeds: Sequence[int], cfg: Config, jobs: int) -> list[dict[str, Any]]:
    if jobs > 1:
        with ProcessPoolExecutor(max_workers=jobs) as pool:
            return list(pool.map(one_run, seeds, [cfg] * len(seeds), chunksize=8))
    return [one_run(s, cfg) for s in seeds]


def summarise(runs: list[dict[str, Any]], levels: Sequence[float] = ()) -> dict[str, Any]:
    ok = [r for r in runs if "failed" not in r]
    out: dict[str, Any] = {"runs": len(runs), "failed": len(runs) - len(ok)}
    if ok and "factor" in ok[0]:
        out["factor"] = float(np.median([r["factor"] for r in ok]))
    for name in [n for n in (*FAMILIES, *CALIBRATED) if ok and n in ok[0]]:
        out[name] = {
            "inside": float(np.mean([r[name]["inside"] for r in ok])),
            "den": float(np.mean([r[name]["den"] for r in ok])),
            "num": float(np.mean([r[name]["num"] for r in ok])),
            "ratio": float(np.median([r[name]["ratio"] for r in ok])),
            "den_ratio": float(np.median([r[name]["den_ratio"] for r in ok])),
        }
        if levels and "truth_ratio" in ok[0][name]:
            from intervalsysid.families.calibration_curve import calibration_curve

            curve = calibration_curve(
                [r[name]["truth_ratio"] for r in ok], [r[name]["ratios"] for r in ok], levels
            )
            out[name]["curve"] = curve.to_dict()
    if ok and "response" in ok[0]:
        out["response"] = {
            name: {
                "fraction": float(np.median([r["response"][name]["fraction"] for r in ok])),
                "all": float(np.mean([r["response"][name]["all"] for r in ok])),
                "ghat_fraction": float(
                    np.median([r["response"][name]["ghat_fraction"] for r in ok])
                ),
                "ghat_all": float(np.mean([r["response"][name]["ghat_all"] for r in ok])),
                "width": float(np.median([r["response"][name]["width"] for r in ok])),
                "unbounded": float(np.mean([r["response"][name]["unbounded"] for r in ok])),
            }
            for name in ok[0]["response"]
        }
    if ok and "clusters_hold_poles" in ok[0]:
        out["clusters_hold_poles"] = float(np.mean([r["clusters_hold_poles"] for r in ok]))
    if ok and "modes" in ok[0]:  # seed x mode cases of the calibrated modal intervals
        cases = {k: np.concatenate([r["modes"][k] for r in ok]) for k in ok[0]["modes"]}
        out["modes"] = {
            "both": float(np.mean(cases["both"])),
            "frequency": float(np.mean(cases["f_in"])),
            "damping": float(np.mean(cases["zeta_in"])),
            "width_frequency": float(np.median(cases["wf"])),
            "width_damping": float(np.median(cases["wz"])),
            "cases": int(cases["both"].size),
        }
    out["sv_decades"] = float(np.median([r["sv_decades"] for r in ok]))
    out["n_points"] = float(np.median([r["n_points"] for r in ok]))
    out["perp_median"] = float(np.median([r["perp_median"] for r in ok]))
    out["perp_below_001"] = float(np.mean([r["perp_max"] < 0.01 for r in ok]))
    return out


def print_table(label: str, s: dict[str, Any]) -> None:
    print(
        f"\n{label}: {s['runs']} runs ({s['failed']} failed), median N_p {s['n_points']:.0f}, "
        f"sv spread {s['sv_decades']:.2f} decades, median |dg_perp|/|g_e| "
        f"{s['perp_median']:.3f}, runs with every ratio < 0.01: {100 * s['perp_below_001']:.0f} %"
    )
    print(
        f"  {'family':<24} {'inside':>7} {'den':>6} {'num':>6} {'len/err':>9} {'den len/err':>12}"
    )
    for name in [n for n in (*FAMILIES, *CALIBRATED) if n in s]:
        f = s[name]
        print(
            f"  {name:<24} {100 * f['inside']:>6.0f}% {100 * f['den']:>5.0f}% "
            f"{100 * f['num']:>5.0f}% {f['ratio']:>9.1f} {f['den_ratio']:>12.1f}"
        )
    if "modes" in s:
        m = s["modes"]
        print(
            f"  calibrated modal intervals: true frequency and damping inside in "
            f"{100 * m['both']:.1f} % of {m['cases']} seed x mode cases (frequency "
            f"{100 * m['frequency']:.1f} %, damping {100 * m['damping']:.1f} %), median "
            f"relative widths {m['width_frequency']:.3g} and {m['width_damping']:.3g}"
        )


def print_curve(s: dict[str, Any]) -> None:
    """The calibration curve: delivered coverage at each stated level, +- its standard error."""
    names = [n for n in CALIBRATED if "curve" in s.get(n, {})]
    if not names:
        return
    print(
        f"  {'calibration curve':<24} {'stated':>7} {'delivered':>10} {'+-SE':>6} "
        f"{'rank promise':>12} {'median k':>9} {'k needed':>9}"
    )
    for name in names:
        c = s[name]["curve"]
        for lv, cov, se, pr, k, need in zip(
            c["levels"],
            c["coverage"],
            c["standard_error"],
            c["promised"],
            c["median_factor"],
            c["needed_factor"],
            strict=True,
        ):
            print(
                f"  {name:<24} {100 * lv:>6.0f}% {100 * cov:>9.1f}% {100 * se:>5.1f} "
                f"{100 * pr:>11.1f}% {k:>9.3g} {need:>9.3g}"
            )


def print_responses(s: dict[str, Any]) -> None:
    if "response" not in s:
        return
    print(
        f"  {'in envelope + |dG|:':<24} {'true: median share':>18} {'runs, all f':>11} "
        f"{'ghat: median':>12} {'runs, all f':>11} {'width/|g0|':>10} {'runs unbounded':>14}"
    )
    for name, r in s["response"].items():
        print(
            f"  {name:<24} {100 * r['fraction']:>17.1f}% {100 * r['all']:>10.0f}% "
            f"{100 * r['ghat_fraction']:>11.1f}% {100 * r['ghat_all']:>10.0f}% "
            f"{r['width']:>10.3g} {100 * r['unbounded']:>13.0f}%"
        )
    if "factor" in s:
        print(f"  calibrated family: median leave-one-out factor k = {s['factor']:.3g}")
    if "clusters_hold_poles" in s:
        print(
            "  structure-2 root clusters hold every realised pole in "
            f"{100 * s['clusters_hold_poles']:.0f} % of runs"
        )


def main(argv: Sequence[str] | None = None) -> dict[str, Any]:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--seeds", type=int, default=100)
    parser.add_argument("--first-seed", type=int, default=0)
    parser.add_argument("--halfwidths", type=float, nargs="*", default=[20.0])
    parser.add_argument("--weightings", nargs="*", default=["levy", "sk"])
    parser.add_argument("--noise-scale", type=float, default=1.0)
    parser.add_argument("--jobs", type=int, default=min(2, os.cpu_count() or 1))
    parser.add_argument(
        "--no-responses", action="store_true", help="skip the frequency-response coverage"
    )
    parser.add_argument(
        "--clusters", action="store_true", help="also check Fig. 8's claim on every run"
    )
    parser.add_argument("--bootstrap", type=int, default=0, help="B for the calibrated family")
    parser.add_argument("--resampling", default="phase")
    parser.add_argument(
        "--residual-correction",
        default=UncertaintySettings().residual_correction,
        choices=("none", "linear", "leverage"),
    )
    parser.add_argument("--calibration", default="double", choices=["double", "loo"])
    parser.add_argument("--inner", type=int, default=20)
    parser.add_argument("--calibration-draws", type=int, default=60)
    parser.add_argument(
        "--warm-up", type=int, default=0, help="start the records in steady state (samples)"
    )
    parser.add_argument(
        "--levels",
        type=float,
        nargs="+",
        default=(),
        help="with --bootstrap: the calibration curve at these stated levels (0.8 0.9 0.95 0.99)",
    )
    parser.add_argument("--save", type=Path, default=None, help="write the summaries as JSON")
    args = parser.parse_args(argv)
    if args.levels and not args.bootstrap:
        parser.error("--levels needs --bootstrap B (the calibrated families)")
    seeds = list(range(args.first_seed, args.first_seed + args.seeds))
    results: dict[str, Any] = {}
    t0 = time.perf_counter()
    for hw in args.halfwidths:
        for w in args.weightings:
            cfg = Config(
                weighting=w,
                halfwidths=hw,
                process_noise_scale=args.noise_scale,
                responses=not args.no_responses,
                clusters=args.clusters,
                bootstrap=args.bootstrap,
                resampling=args.resampling,
                residual_correction=args.residual_correction,
                warm_up=args.warm_up,
                calibration=args.calibration,
                inner=args.inner,
                calibration_draws=args.calibration_draws,
                levels=tuple(args.levels),
            )
            s = summarise(study(seeds, cfg, args.jobs), args.levels)
            label = (
                f"weighting {w}, auto ranges {hw:g} half-widths, noise x{args.noise_scale:g}"
                + (
                    f", bootstrap B={args.bootstrap} ({args.resampling}, {args.calibration}"
                    + (
                        f" {args.calibration_draws}x{args.inner}"
                        if args.calibration == "double"
                        else ""
                    )
                    + ")"
                    if args.bootstrap
                    else ""
                )
                + (f", warm-up {args.warm_up}" if args.warm_up else "")
            )
            print_table(label, s)
            print_responses(s)
            print_curve(s)
            results[label] = s
    print(f"\n({time.perf_counter() - t0:.1f} s on {os.cpu_count()} CPU(s))", file=sys.stderr)
    if args.save:
        args.save.write_text(json.dumps(results, indent=1, sort_keys=True) + "\n")
    return results


if __name__ == "__main__":
    main()
