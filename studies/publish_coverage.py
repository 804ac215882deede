"""Collect saved coverage studies into the published table (docs and the demo's report).

Usage: ``python studies/publish_coverage.py OUT.json STUDY.json [STUDY.json ...] [--figure
STEM]``, where each ``STUDY.json`` was written by ``studies/coverage.py --save``; prints the
markdown table of ``docs/coverage.md`` and writes ``OUT.json`` (shipped as
``src/intervalsysid/examples/data/coverage_study.json`` for the report of ``demo minimast``).
Studies run with ``--levels`` add their calibration curve (``calibration_curve``: the rule,
and per setting and calibrated family the delivered coverage at each stated level with its
Monte Carlo standard error), with the markdown table of ``docs/calibration.md`` and, with
``--figure``, its figure.
"""

from __future__ import annotations

import argparse
import json
import re
from pathlib import Path
from typing import Any

DISCRETE = ("discrete_structure1", "discrete_structure2", "discrete_calibrated")
CALIBRATED = ("discrete_calibrated", "continuous_calibrated")


def collect(paths: list[Path]) -> dict[str, Any]:
    out: dict[str, Any] = {"seeds": None, "configurations": {}}
    curves: dict[str, Any] = {}
    rules = set()
    for path in paths:
        for label, s in json.loads(path.read_text()).items():
            out["seeds"] = s["runs"]
            fams = {}
            for name in DISCRETE:
                if name not in s:
                    continue
                resp = s.get("response", {}).get(name, {})
                fams[name] = {
                    "inside": s[name]["inside"],
                    "response_all": resp.get("all"),
                    "response_share": resp.get("fraction"),
                    "ghat_share": resp.get("ghat_fraction"),
                    "width": resp.get("width"),
                    "unbounded_runs": resp.get("unbounded"),
                    "interval_over_error": s[name]["ratio"],
                }
            short = re.search(r"noise x[\d.]+", label)
            key = (
                f"{short.group(0)} (the default)"
                if short and short.group(0) == "noise x1"
                else (short.group(0) if short else label)
            )
            out["configurations"][key] = {
                "families": fams,
                "factor": s.get("factor"),
                "study": label,
            }
            curve = {name: s[name]["curve"] for name in CALIBRATED if "curve" in s.get(name, {})}
            if curve:
                curves[key] = curve
                rule = re.search(r"bootstrap B=\d+ \(\w+, (\w+)", label)
                rules.add(rule.group(1) if rule else "unknown")
    if curves:
        if len(rules) != 1:
            raise SystemExit(f"calibration curves measured with different rules: {sorted(rules)}")
        out["calibration_curve"] = {"rule": rules.pop(), "configurations": curves}
    return out


def markdown(pub: dict[str, Any]) -> str:
    lines = [
        "| setting | family | actual parameters inside | true response inside everywhere "
        "| median share of frequencies | median width / abs(g0) | interval / error |",
        "|---|---|---|---|---|---|---|",
    ]
    for label, conf in pub["configurations"].items():
        for name, f in conf["families"].items():
            lines.append(
                f"| {label} | {name} | {100 * f['inside']:.0f} % | "
                f"{100 * f['response_all']:.0f} % | {100 * f['response_share']:.1f} % | "
                f"{f['width']:.3g} | {f['interval_over_error']:.3g} |"
            )
    return "\n".join(lines)


def curve_markdown(pub: dict[str, Any]) -> str:
    """The calibration curve's table: delivered coverage +- its standard error per level."""
    confs = pub.get("calibration_curve", {}).get("configurations", {})
    if not confs:
        return ""
    levels = next(iter(next(iter(confs.values())).values()))["levels"]
    lines = [
        "| noise | family | "
        + " | ".join(f"stated {100 * lv:g} %" for lv in levels)
        + " | median factor k | factor needed |",
        "|---|---|" + "---|" * len(levels) + "---|---|",
    ]
    for label, fams in confs.items():
        for name, c in sorted(fams.items(), key=lambda fc: fc[0].startswith("continuous")):
            cells = [
                f"{100 * cov:.0f} % ± {100 * se:.1f}"
                for cov, se in zip(c["coverage"], c["standard_error"], strict=True)
            ]
            ks = " / ".join(f"{k:.3g}" for k in c["median_factor"])
            need = " / ".join(f"{k:.3g}" for k in c.get("needed_factor", []))
            lines.append(f"| {label} | {name} | " + " | ".join(cells) + f" | {ks} | {need} |")
    first = next(iter(next(iter(confs.values())).values()))
    lines.append(
        "| | finite-sample rank's promise | "
        + " | ".join(f"{100 * p:.1f} %" for p in first["promised"])
        + " | | |"
    )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("out", type=Path, help="the published JSON")
    parser.add_argument("studies", type=Path, nargs="+", help="saved studies")
    parser.add_argument(
        "--figure",
        type=Path,
        default=None,
        help="also draw the calibration curve as FIGURE.png (e.g. docs/figures/calibration_curve)",
    )
    args = parser.parse_args(argv)
    pub = collect(args.studies)
    args.out.write_text(json.dumps(pub, indent=1, sort_keys=True) + "\n")
    print(markdown(pub))
    if "calibration_curve" in pub:
        print()
        print(curve_markdown(pub))
        if args.figure:
            from intervalsysid.report.figures import calibration_curve_figure, save_figure

            fig = calibration_curve_figure(pub["calibration_curve"]["configurations"])
            save_figure(fig, args.figure, formats=("png",))


if __name__ == "__main__":
    main()
