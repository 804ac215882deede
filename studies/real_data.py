"""The three DaISy records end to end: which settings give a robustly stable family.

For each record (robot arm 1 -> 1, CD-player arm input 1 -> output 1 (`CD_player_arm_dat:3`),
flexible structure input 1 -> accelerometer 1 (`flexible_structure_dat:3`)) this runs the
interval model with the defaults of ``run`` (the order the issue names, and the order the
stabilisation diagram suggests), then with settings a user would try next: a higher level
(fewer, narrower ranges); on the robot arm also its first mode alone (``--ranges
0.057:0.0595``) and a lower order (4).  Per run it prints the fit, the cross-validated
fit, the chosen ranges, and per family whether it is robustly stable, its margin and, if
not, the mode that reaches the boundary (the explanation the run gives).

Usage: ``python studies/real_data.py [--bootstrap 100] [--save FILE]`` (the table of
docs/real-data.md comes from this script, its figures from the command lines shown there;
the calibrated families use leave-one-out here to keep the study short, ``--calibration
double`` for the default rule).
"""

from __future__ import annotations

import argparse
import json
import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
import time
from typing import Any

RECORDS = {
    "robot arm": ("robot_arm_path", "robot_arm_dat:1", "robot_arm_dat:2", 6),
    "CD-player arm 1->1": ("cd_player_arm_path", "CD_player_arm_dat:1", "CD_player_arm_dat:3", 8),
    "flexible structure 1->1": (
        "flexible_structure_path",
        "flexible_structure_dat:1",
        "flexible_structure_dat:3",
        20,
    ),
}


# Settings a user tries next on the robot arm (its rows of docs/real-data.md): the first
# mode alone, and a lower order.
EXTRA: tuple[tuple[str, int, tuple[tuple[float, float], ...] | None], ...] = (
    ("robot arm", 6, ((0.057, 0.0595),)),
    ("robot arm", 4, None),
)


def one(
    name: str,
    order: int | str,
    level_factor: float | None,
    args: Any,
    ranges: tuple[tuple[float, float], ...] | None = None,
) -> dict[str, Any]:
    from intervalsysid import examples
    from intervalsysid.data import load_data
    from intervalsysid.errors import InputError
    from intervalsysid.identify.orders import stabilization_diagram
    from intervalsysid.pipeline import quantify
    from intervalsysid.selection import default_level
    from intervalsysid.settings import IdentifySettings, UncertaintySettings
    from intervalsysid.spectrum import error_spectrum
    from intervalsysid.stages import identify

    path_fn, inp, out, _ = RECORDS[name]
    dt = 1 / 1024 if "flexible" in name else 1.0
    data = load_data(getattr(examples, path_fn)(), inputs=inp, outputs=out, dt=dt)
    row: dict[str, Any] = {
        "record": name,
        "order": order,
        "level_factor": level_factor,
        "given_ranges": ranges,
    }
    if order == "auto":
        dg = stabilization_diagram(data)
        order = dg.suggested_order
        row["order"] = f"auto ({order})"
    level = None
    if level_factor is not None:
        ident = identify(data, IdentifySettings(int(order)))
        level = level_factor * default_level(error_spectrum(data, ident.nominal))
    unc = UncertaintySettings(
        bootstrap=args.bootstrap,
        calibration=args.calibration,
        level=level,
        ranges=ranges,
        jobs=args.jobs,
    )
    t0 = time.perf_counter()
    try:
        res = quantify(data, IdentifySettings(int(order)), unc)
    except InputError as exc:
        row["error"] = str(exc)
        return row
    row["seconds"] = time.perf_counter() - t0
    row["fit"] = float(res.identified.fit_percent[0])
    cv = res.identified.cross_validated_fit
    row["cv_fit"] = None if cv is None else float(cv[0])
    row["ranges"] = [
        (round(r.lo_hz, 4), round(r.hi_hz, 4), int(r.indices.size)) for r in res.selection.ranges
    ]
    row["bound"] = res.nonparametric.value
    row["families"] = {}
    for fam, an in res.analysis.items():
        st = an.stability
        ex = st.explanation or {}
        mode = ex.get("mode") or {}
        row["families"][fam] = {
            "robust": bool(st.robustly_stable),
            "margin": float(st.margin),
            "mode_hz": mode.get("frequency_hz"),
            "reason": ex.get("reason"),
        }
    row["warnings"] = res.warnings
    return row


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bootstrap", type=int, default=100)
    ap.add_argument("--calibration", default="loo", choices=("loo", "double"))
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--save", default=None)
    args = ap.parse_args()
    plan: list[tuple[str, int | str, float | None, Any]] = [
        (name, o, lf, None)
        for name, (_, _, _, order) in RECORDS.items()
        for o, lf in ((order, None), ("auto", None), (order, 3.0), ("auto", 3.0))
    ]
    plan[4:4] = [(name, o, None, rg) for name, o, rg in EXTRA]
    runs = []
    for name, o, lf, rg in plan:
        row = one(name, o, lf, args, rg)
        runs.append(row)
        how = f"level x{lf}" if rg is None else "ranges " + ",".join(f"{a}:{b}" for a, b in rg)
        if "error" in row:
            print(f"{name:24s} order {row['order']!s:9s} {how}: error: {row['error']}")
            continue
        fams = ", ".join(
            f"{k.replace('discrete_', 'd_').replace('continuous_', 'c_')} "
            f"{'STABLE' if v['robust'] else 'no'} {v['margin']:.3g}"
            + ("" if v["robust"] or v["mode_hz"] is None else f" @{v['mode_hz']:.4g}")
            for k, v in row["families"].items()
        )
        print(
            f"{name:24s} order {row['order']!s:9s} {how}: fit {row['fit']:.1f} "
            f"cv {row['cv_fit'] if row['cv_fit'] is None else round(row['cv_fit'], 1)} "
            f"ranges {row['ranges']} bound {row['bound']:.3g} ({row['seconds']:.1f} s)\n"
            f"    {fams}"
        )
    if args.save:
        with open(args.save, "w") as fh:
            json.dump(runs, fh, indent=1)


if __name__ == "__main__":
    main()
