"""
Does the stated level hold? The calibration study in small
==========================================================

The calibrated family is sized from a bootstrap of the identification so that it holds
the system's parameters with a stated probability (95 % by default).  Whether it does can
only be measured where the system is known: on the Mini-Mast benchmark, over many seeded
records.  The published study (:doc:`/calibration`, "Calibration curve") ran 100 seeds at
two noise levels; this example runs **5 seeds** with the same settings, to show how the
curve is measured, and then draws the published curve.

What an engineer learns here: what "95 %" means for a calibrated family, how one
bootstrap sizes the family at every level at once, and how far the delivered coverage
falls short of the stated one on a structure like this.
"""

# %%
# One run, every level
# --------------------
# The box's axes and spreads do not depend on the level; only its factor ``k`` does: the
# level quantile of the run's calibration ratios (the double bootstrap's: how far the
# nominal parameters lie in units of each redrawn record's own box).  The actual
# parameters are inside the family at level ``L`` when their own ratio, the smallest
# factor of the same box that holds them, is at most ``k(L)``.
import numpy as np

import intervalsysid as isd
from intervalsysid.examples import minimast
from intervalsysid.examples.demo import paper_bound
from intervalsysid.families.calibration_curve import (
    box_ratio,
    calibration_curve,
    calibration_ratios,
    level_factors,
)
from intervalsysid.families.continuous import continuous_parameters
from intervalsysid.report.figures import calibration_curve_figure

LEVELS = [0.8, 0.9, 0.95, 0.99]
SEEDS = range(5)

actual = minimast.actual_system()
truth = {
    "discrete_calibrated": actual.parameters,
    "continuous_calibrated": continuous_parameters(actual.parameters, 6, 5, actual.dt),
}


def one_run(seed):
    """The benchmark's record of this seed, the default run (analysis left out)."""
    record = minimast.generate(seed=seed)
    return isd.quantify(
        record.data,
        isd.IdentifySettings(order=6, num_degree=5),
        isd.UncertaintySettings(bound=paper_bound(), bootstrap_seed=seed),
        analyze=False,
    )


result = one_run(0)
ratios = calibration_ratios(result)["discrete_calibrated"]
family = result.families["discrete_calibrated"]
k95 = result.calibration["discrete_calibrated"].factor
truth_ratio = box_ratio(family, truth["discrete_calibrated"], k95)
print(f"{ratios.size} calibration ratios; k at 0.95 = {k95:.3f} (the run's own factor)")
factors = np.round(level_factors(ratios, LEVELS), 3).tolist()
print("k at each level:", dict(zip(LEVELS, factors, strict=True)))
print(f"the actual parameters' ratio: {truth_ratio:.3f}")

# %%
# Many runs: the calibration curve
# --------------------------------
# Per seed, a new record, a new bootstrap (seeded by the seed), and the two ratios per
# family.  The delivered coverage at each level is the share of runs inside, with its
# Monte Carlo standard error ``sqrt(c (1 - c) / n)``: with 5 runs that is up to 22 points,
# so the curve below says how the study works, not how well the family is calibrated.
truth_ratios = {name: [] for name in truth}
run_ratios = {name: [] for name in truth}
for seed in SEEDS:
    res = result if seed == 0 else one_run(seed)
    seed_ratios = calibration_ratios(res)
    for name, p in truth.items():
        k = res.calibration[name].factor
        truth_ratios[name].append(box_ratio(res.families[name], p, k))
        run_ratios[name].append(seed_ratios[name])
    print(
        f"seed {seed}: discrete ratio {truth_ratios['discrete_calibrated'][-1]:.2f}, "
        f"k(0.95) {res.calibration['discrete_calibrated'].factor:.2f}"
    )

small = {
    name: calibration_curve(truth_ratios[name], run_ratios[name], LEVELS).to_dict()
    for name in truth
}
for name, curve in small.items():
    shares = ", ".join(
        f"{100 * lv:.0f} %: {100 * c:.0f} %"
        for lv, c in zip(curve["levels"], curve["coverage"], strict=True)
    )
    print(f"{name} ({curve['runs']} runs): {shares}")

# %%
# The 5 seeds beside the published study (100 seeds at the default noise and at three
# times it).  Bars are +-1.96 standard errors; the short horizontal marks are what the
# finite-sample rank of 40 ratios promises, 97.6 % at most: 0.99 cannot be promised with
# 40 double-bootstrap draws.
published = minimast.calibration_curve_study()
fig_curve = calibration_curve_figure({"5 seeds (this page)": small, **published})

# %%
# What the published study found: the stated level is delivered at 80 % and 90 %; at
# 95 % the calibrated families fall 2 to 5 points short, at 99 % 4 to 9 points
# (:doc:`/calibration`).  A user who needs the level to hold can ask for a higher one
# (``--coverage-level 0.99``), or read the delivered figures as what a calibrated family
# gives on a structure like this one.  The whole study is ``studies/coverage.py``.
for setting, curves in published.items():
    curve = curves["discrete_calibrated"]
    at95 = curve["coverage"][curve["levels"].index(0.95)]
    print(
        f"{setting}: discrete calibrated family holds the truth in {100 * at95:.0f} % "
        f"of {curve['runs']} runs at a stated 95 %"
    )
