"""A real experiment: the DaISy robot arm, identified on one half, checked on the other.

The record (DaISy 96-009, 1024 samples, dt taken as 1) is a periodic sine sweep with a
period of 512 samples, so its two halves carry the same excitation and independent noise.
The pipeline runs on the first half with its defaults (order 6, automatic ranges, SK
weighting, the default level and the 95 % quantile bound); then:

- ``ghat_val = DFT(y2) / DFT(u2)`` of the second half is compared with each discrete
  family's envelope widened by ``|Delta G|`` (the share of frequencies inside);
- the nominal model identified on the second half is tested for membership of the first
  half's families (its coordinates in their boxes);
- the figure ``docs/figures/robot_arm_validation.png`` shows the structure-2 envelope with
  both halves' spectra.

Usage: ``python studies/robot_arm.py [--order 6] [--weighting sk|levy] [--bound-kind
constant|weight] [--weight-order 2] [--figure PATH]``.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from intervalsysid.data import load_data
from intervalsysid.examples import robot_arm_path
from intervalsysid.families.structures import parameter_contains
from intervalsysid.identify.nominal import identify_nominal
from intervalsysid.pipeline import (
    IdentifySettings,
    UncertaintySettings,
    combined_envelope_check,
    quantify,
)


def experiment(
    order: int = 6, weighting: str = "sk", bound_kind: str = "constant", weight_order: int = 2
) -> dict[str, Any]:
    data = load_data(robot_arm_path(), inputs="robot_arm_dat:1", outputs="robot_arm_dat:2", dt=1.0)
    half = data.samples // 2
    ident, val = data.segment(0, half), data.segment(half, data.samples)
    unc = UncertaintySettings(weighting=weighting, bound_kind=bound_kind, weight_order=weight_order)
    res = quantify(ident, IdentifySettings(order), unc)
    g_val = np.fft.rfft(val.u[:, 0])
    g_val = np.fft.rfft(val.y[:, 0]) / g_val
    dG = res.nonparametric.magnitude(res.spectrum.frequency_hz)
    everywhere = np.ones(g_val.size, dtype=bool)
    out: dict[str, Any] = {
        "result": res,
        "g_val": g_val,
        "n_points": res.selection.n_points,
        "ranges": [(r.lo_hz, r.hi_hz) for r in res.selection.ranges],
        "level": res.selection.level,
        "bound": res.nonparametric.value,
        "bound_magnitude": (float(np.median(dG)), float(np.min(dG)), float(np.max(dG))),
        "bound_covered": res.nonparametric.covered_fraction,
        "fit_ident": float(res.identified.fit_percent[0]),
        "families": {},
    }
    other = identify_nominal(val, order, num_degree=res.nominal.num_degree)
    p_other = other.parameters()
    from intervalsysid.families.continuous import continuous_parameters

    p_s_other = continuous_parameters(p_other, order, other.num_degree, data.dt)
    for name, fam in res.families.items():
        an = res.analysis[name]
        entry: dict[str, Any] = {
            "stable": an.stability.robustly_stable,
            "margin": an.stability.margin,
            "other_half_model_inside": parameter_contains(
                fam, p_s_other if name.startswith("continuous") else p_other
            ),
        }
        if name.startswith("discrete"):
            entry["ident_inside"] = res.envelope_check[name]["fraction"]
            chk = combined_envelope_check(an.envelope, g_val, everywhere, dG)
            entry["validation_inside"] = chk["fraction"]
            entry["unbounded"] = chk["unbounded_points"]
            width = (
                an.envelope.magnitude_upper + dG - np.maximum(an.envelope.magnitude_lower - dG, 0)
            ) / np.abs(res.spectrum.g0)
            entry["median_width"] = float(np.median(width))
        out["families"][name] = entry
    return out


def figure(out: dict[str, Any], path: Path) -> None:
    from intervalsysid.report.figures import envelope_figure, save_figure

    res = out["result"]
    fig = envelope_figure(res, "discrete_structure2")
    ax = fig.axes[0]
    f = res.spectrum.frequency_hz
    ax.plot(
        f[f > 0],
        np.abs(out["g_val"])[f > 0],
        "C3-",
        lw=0.7,
        alpha=0.8,
        label="second half (validation)",
    )
    ax.legend(loc="best", fontsize="small")
    ax.set_title("Robot arm: structure 2 from the first half, |ghat| of both halves")
    save_figure(fig, path.with_suffix(""), ("png",))


def main(argv: Sequence[str] | None = None) -> dict[str, Any]:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--order", type=int, default=6)
    parser.add_argument("--weighting", default="sk")
    parser.add_argument("--bound-kind", default="constant", choices=("constant", "weight"))
    parser.add_argument("--weight-order", type=int, default=2)
    parser.add_argument("--figure", type=Path, default=None)
    args = parser.parse_args(argv)
    out = experiment(args.order, args.weighting, args.bound_kind, args.weight_order)
    bound = out["bound"]
    med, lo, hi = out["bound_magnitude"]
    print(
        f"first half: {out['n_points']} chosen points in "
        + ", ".join(f"{lo:.4f}-{hi:.4f}" for lo, hi in out["ranges"])
        + f" (cycles/sample), level {out['level']:.3g}, "
        + ("|Delta G| " + (f"{bound:.3g}" if bound is not None else "weighted"))
        + f" (median {med:.3g}, {lo:.3g} to {hi:.3g} on the grid; "
        f"covers {100 * out['bound_covered']:.1f} % outside the ranges), simulation fit "
        f"{out['fit_ident']:.1f} %"
    )
    print(
        "| family | robustly stable | margin | other half's model inside | "
        "ghat inside (identification half) | ghat inside (validation half) | "
        "median width / abs(g0) |"
    )
    print("|---|---|---|---|---|---|---|")
    for name, e in out["families"].items():
        ident = f"{100 * e['ident_inside']:.1f} %" if "ident_inside" in e else "-"
        valid = f"{100 * e['validation_inside']:.1f} %" if "validation_inside" in e else "-"
        width = f"{e['median_width']:.3g}" if "median_width" in e else "-"
        print(
            f"| {name} | {e['stable']} | {e['margin']:.3g} | {e['other_half_model_inside']} | "
            f"{ident} | {valid} | {width} |"
        )
    if args.figure:
        figure(out, args.figure)
    return out


if __name__ == "__main__":
    main()
