"""The paper's Tables 1-3 side by side with one seeded run of the benchmark (markdown).

Usage: ``python studies/paper_tables.py [--seed 0] [--weighting sk] [--ranges LO:HI,...]``.
The run uses the ``demo minimast`` settings (order 6, numerator degree 5, bound 5e-8,
automatic ranges unless ``--ranges`` is given).
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence

import numpy as np

from intervalsysid.examples import minimast
from intervalsysid.families.structures import parameter_coordinates
from intervalsysid.pipeline import IdentifySettings, UncertaintySettings, quantify
from intervalsysid.selection import parse_ranges


def tables(seed: int, weighting: str, ranges: str | None) -> str:
    tab = minimast.paper_tables()
    rec = minimast.generate(seed=seed)
    unc = UncertaintySettings(
        bound=5e-8,
        weighting=weighting,
        ranges=tuple(parse_ranges(ranges)) if ranges else None,
    )
    res = quantify(rec.data, IdentifySettings(order=6, num_degree=5), unc)
    actual = minimast.actual_system()
    p = actual.parameters
    p0 = res.nominal.parameters()
    s1 = res.families["discrete_structure1"]
    s2 = res.families["discrete_structure2"]
    den_sv = res.structures.singular_values["discrete_structure2"][1]
    lo = p0 + np.concatenate([s1.denominator.lower, s1.numerator.lower])
    hi = p0 + np.concatenate([s1.denominator.upper, s1.numerator.upper])
    t1 = tab["table1_structure1"]
    paper_rows = (
        t1["denominator_descending_z5_to_z0_monic_z6_omitted"] + t1["numerator_descending_z5_to_z0"]
    )
    names = [f"d (z^{k})" for k in range(5, -1, -1)] + [f"n (z^{k})" for k in range(5, -1, -1)]
    out = [
        f"Run: seed {seed}, {weighting} weighting, {res.selection.n_points} chosen points "
        f"({res.selection.method}: "
        + ", ".join(f"{r.lo_hz:.3f}-{r.hi_hz:.3f} Hz" for r in res.selection.ranges)
        + "); the paper: 35 points.",
        "",
        "Table 1 (structure 1). Paper: p, p0, p-, p+ | this run: p0, p-, p+, inside",
        "",
        "| coefficient | paper p | paper p0 | paper p- | paper p+ "
        "| run p0 | run p- | run p+ | p inside |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for k, name in enumerate(names):
        pr = paper_rows[k]
        inside = lo[k] <= p[k] <= hi[k]
        out.append(
            f"| {name} | {pr[0]:.5g} | {pr[1]:.5g} | {pr[2]:.5g} | {pr[3]:.5g} | "
            f"{p0[k]:.5g} | {lo[k]:.5g} | {hi[k]:.5g} | {'yes' if inside else 'NO'} |"
        )
    t2 = tab["table2_singular_values_vs_interval_lengths"]
    lengths = np.sort(s1.denominator.upper - s1.denominator.lower)[::-1]
    out += [
        "",
        "Table 2 (singular values of Delta_d next to structure-1 denominator interval lengths)",
        "",
        "| # | paper SVD | paper length | run SVD | run length |",
        "|---|---|---|---|---|",
    ]
    for k in range(6):
        out.append(
            f"| {k + 1} | {t2['svd_of_Delta_d_descending'][k]:.4e} | "
            f"{t2['structure1_denominator_interval_lengths_descending'][k]:.4e} | "
            f"{den_sv[k]:.4e} | {lengths[k]:.4e} |"
        )
    a_true, b_true = parameter_coordinates(s2, p)
    t3 = tab["table3_structure2"]
    out += [
        "",
        "Table 3 (structure 2): beta-, beta+, true coordinate, singular value; paper | run",
        "",
        "| basis | paper beta- | paper beta+ | paper Dq true "
        "| run beta- | run beta+ | run Dq true | inside |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for k in range(6):
        pr = t3["denominator_rows_q1_to_q6"]["rows"][k]
        inside = s2.denominator.lower[k] <= b_true[k] <= s2.denominator.upper[k]
        out.append(
            f"| q{k + 1} | {pr[0]:.3e} | {pr[1]:.3e} | {pr[2]:.3e} | "
            f"{s2.denominator.lower[k]:.3e} | {s2.denominator.upper[k]:.3e} | {b_true[k]:.3e} | "
            f"{'yes' if inside else 'NO'} |"
        )
    for k in range(6):
        pr = t3["numerator_rows_r1_to_r6"]["rows"][k]
        inside = s2.numerator.lower[k] <= a_true[k] <= s2.numerator.upper[k]
        out.append(
            f"| r{k + 1} | {pr[0]:.3e} | {pr[1]:.3e} | {pr[2]:.3e} | {s2.numerator.lower[k]:.3e} | "
            f"{s2.numerator.upper[k]:.3e} | {a_true[k]:.3e} | {'yes' if inside else 'NO'} |"
        )
    return "\n".join(out)


def main(argv: Sequence[str] | None = None) -> str:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--weighting", default="sk")
    parser.add_argument("--ranges", default=None)
    args = parser.parse_args(argv)
    text = tables(args.seed, args.weighting, args.ranges)
    print(text)
    return text


if __name__ == "__main__":
    main()
