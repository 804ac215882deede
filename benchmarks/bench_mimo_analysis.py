"""Speed and tightness of the MIMO family analysis (prints figures, no asserts).

Run: ``python benchmarks/bench_mimo_analysis.py`` (the ``28 x 2`` families are identified
once, about 90 s with the bootstrap, and cached as JSON; ``--sets 6x2`` skips them;
``--before`` also runs the general singular-value path, ``structured=False``, on every
``--step``-th frequency; ``--blas-threads 0`` leaves the BLAS thread count alone, the
default is one thread as for the command line).

Families:

* ``6x2``: ``example_mimo_run()`` (the demo: order 10, structure 1 with 132 numerator
  coordinates, structure 2 with 20; discrete and continuous);
* ``28x2``: the DaISy flexible structure (inputs 1-2, outputs 3-30, ``dt = 1/1024``),
  ``quantify_multichannel(data, IdentifySettings(20), UncertaintySettings(bootstrap=30,
  calibration="loo", jobs=2), analyze=False)``: structure 1 (1176 coordinates),
  structure 2 (19), discrete and continuous, and the two calibrated families (per-channel
  bases, 1176 and 1171 coordinates).

For each family, on its default grid (``default_frequency_grid`` of the shared
denominator): the wall time of ``analyze_mimo_family`` and of its parts (channel envelopes,
singular-value envelope, root clusters and stability of the shared denominator: the last
two are the SISO functions, unchanged), and the singular-value bound's gap
``upper / attained - 1`` (median and largest over the bounded frequencies; the true
maximum lies in ``[attained, upper]``).

Before this benchmark's changes (HEAD 0d9fa34, same machine, 2 cores; 28 x 2 singular values
timed on every 8th frequency and scaled up, channel envelopes on the full grid)::

    family                   channels   sigma      gap median / max
    6x2 discrete_structure1    2.5 s      9.6 s    5.1 % / 17 %
    6x2 discrete_structure2    0.25 s     2.8 s    2.4 % / 32 %
    6x2 continuous_structure1  1.6 s      8.7 s    0.9 % / 12 %
    6x2 continuous_structure2  0.26 s     2.6 s    1.3 % / 17 %
    28x2 discrete_structure1   163 s   ~ 860 s     4.5 % / 15 %
    28x2 discrete_structure2   2.8 s   ~  10 s     0.5 % / 1.6 %
    28x2 continuous_structure1 133 s   ~ 680 s     6.4 % / 14 %
    28x2 continuous_structure2 6.3 s   ~  25 s     0.5 % / 4.5 %
    28x2 discrete_calibrated   131 s   ~ 710 s     1.3 % / 14 %
    28x2 continuous_calibrated 153 s   ~ 710 s     1.5 % / 12 %
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from intervalsysid.interval import AffineMatrixPolynomial, AffinePolynomial, MIMOFamily
from intervalsysid.interval.envelope import default_frequency_grid
from intervalsysid.interval.mimo_analysis import (
    analyze_mimo_family,
    channel_envelopes,
    singular_value_envelope,
)
from intervalsysid.interval.roots import family_root_clusters
from intervalsysid.interval.stability import family_stability


def _family(data: dict[str, Any]) -> MIMOFamily:
    """A cached family, built directly from its arrays.

    (``MIMOFamily.from_dict`` refuses more than 101 numerator bounds: it reads ``lower`` and
    ``upper`` with the coefficient-list limit, so these families do not read back.)
    """
    num, den = data["numerator"], data["denominator"]
    nominal = np.asarray(num["nominal"], dtype=float)
    basis = np.asarray(num["basis"], dtype=float).reshape(-1, *nominal.shape)
    dnom = np.asarray(den["nominal"], dtype=float)
    return MIMOFamily(
        data["domain"],
        data["dt"],
        data["inputs"],
        data["outputs"],
        AffineMatrixPolynomial(nominal, basis, num["lower"], num["upper"]),
        AffinePolynomial(
            dnom, np.asarray(den["basis"], float).reshape(-1, dnom.size), den["lower"], den["upper"]
        ),
        data.get("bound"),
        data.get("name"),
    )


def families_6x2() -> dict[str, MIMOFamily]:
    from intervalsysid.examples.demo import example_mimo_run

    return dict(example_mimo_run().families)


def families_28x2(cache: Path) -> dict[str, MIMOFamily]:
    if cache.exists():
        return {k: _family(v) for k, v in json.loads(cache.read_text()).items()}
    from intervalsysid.data import load_data
    from intervalsysid.examples import flexible_structure_path
    from intervalsysid.multichannel import quantify_multichannel
    from intervalsysid.settings import IdentifySettings, UncertaintySettings

    t0 = time.perf_counter()
    data = load_data(
        flexible_structure_path(),
        inputs="flexible_structure_dat:1-2",
        outputs="flexible_structure_dat:3-30",
        dt=1 / 1024,
    )
    res = quantify_multichannel(
        data,
        IdentifySettings(20),
        UncertaintySettings(bootstrap=30, calibration="loo", jobs=2),
        analyze=False,
    )
    print(f"(28 x 2 families identified in {time.perf_counter() - t0:.0f} s, cached in {cache})")
    cache.write_text(json.dumps({k: f.to_dict() for k, f in res.families.items()}))
    return dict(res.families)


def timed(fn: Callable[[], Any]) -> tuple[Any, float]:
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def gap(sv: Any, index: Any = slice(None)) -> tuple[float, float]:
    up, att, unb = sv.upper[index], sv.attained[index], sv.unbounded[index]
    ok = ~unb & (att > 0) & np.isfinite(att)
    if not np.any(ok):
        return 0.0, 0.0
    g = up[ok] / att[ok] - 1.0
    return float(np.median(g)), float(np.max(g))


def run(args: argparse.Namespace) -> None:
    sets: dict[str, Callable[[], dict[str, MIMOFamily]]] = {
        "6x2": families_6x2,
        "28x2": lambda: families_28x2(Path(args.cache)),
    }
    print(f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores")
    print(
        f"{'family':28s} {'F':>5s} {'kN':>5s} {'total':>7s} {'chan':>6s} {'sigma':>6s} "
        f"{'clust':>6s} {'stab':>5s}  gap median / max"
    )
    grand = {}
    for name in args.sets.split(","):
        fams = sets[name]()
        total = 0.0
        for key, fam in fams.items():
            grid = default_frequency_grid(fam.entry(0, 0))
            entry = fam.entry(0, 0)
            _, t_all = timed(lambda fam=fam: analyze_mimo_family(fam))
            _, t_ch = timed(lambda fam=fam, grid=grid: channel_envelopes(fam, grid))
            sv, t_sv = timed(lambda fam=fam, grid=grid: singular_value_envelope(fam, grid))
            _, t_rc = timed(lambda entry=entry: family_root_clusters(entry))
            _, t_st = timed(lambda entry=entry: family_stability(entry))
            med, top = gap(sv)
            total += t_all
            print(
                f"{name + ' ' + key:28s} {grid.size:5d} {fam.n_params[0]:5d} {t_all:6.2f}s "
                f"{t_ch:5.2f}s {t_sv:5.2f}s {t_rc:5.2f}s {t_st:4.2f}s  "
                f"{100 * med:.2f} % / {100 * top:.2f} %"
            )
            if args.before:
                sub = grid[:: args.step]
                slow, t_slow = timed(
                    lambda fam=fam, sub=sub: singular_value_envelope(fam, sub, structured=False)
                )
                idx = np.arange(0, grid.size, args.step)
                smed, stop = gap(slow)
                fmed, ftop = gap(sv, idx)
                print(
                    f"{'':28s} general path on {sub.size} frequencies: {t_slow:.2f} s "
                    f"(x{grid.size / sub.size:.1f}: {t_slow * grid.size / sub.size:.1f} s), "
                    f"gap {100 * smed:.2f} % / {100 * stop:.2f} % "
                    f"(structured there: {100 * fmed:.2f} % / {100 * ftop:.2f} %)"
                )
        grand[name] = total
        print(f"{name}: analyze_mimo_family of all {len(fams)} families {total:.1f} s")
    print("totals:", ", ".join(f"{k} {v:.1f} s" for k, v in grand.items()))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sets", default="6x2,28x2", help="comma-separated: 6x2, 28x2")
    parser.add_argument(
        "--cache",
        default=str(Path(tempfile.gettempdir()) / "intervalsysid_bench_mimo_28x2.json"),
        help="JSON cache of the 28 x 2 families",
    )
    parser.add_argument("--before", action="store_true", help="also the general path")
    parser.add_argument("--step", type=int, default=8, help="--before: every step-th frequency")
    parser.add_argument(
        "--blas-threads", type=int, default=1, help="BLAS threads (0: the library default)"
    )
    args = parser.parse_args()
    from threadpoolctl import threadpool_limits

    if args.blas_threads > 0:
        with threadpool_limits(args.blas_threads):
            run(args)
    else:
        run(args)


if __name__ == "__main__":
    main()
