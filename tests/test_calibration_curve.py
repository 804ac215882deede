"""The calibration curve: one bootstrap sizes the calibrated family at every stated level."""

from dataclasses import replace

import numpy as np
import pytest

from intervalsysid.errors import InputError
from intervalsysid.families.calibrated import calibrated_family, double_factor
from intervalsysid.families.calibration_curve import (
    box_ratio,
    calibration_curve,
    calibration_ratios,
    double_ratios,
    level_factors,
    rank_coverage,
)
from intervalsysid.families.structures import parameter_contains

LEVELS = [0.8, 0.9, 0.95, 0.99]
ORDER = 2
TRUTH = np.array([-1.6, 0.8, 0.3, 0.1])  # denominator (2), numerator (2)
# A known covariance with correlations inside and across the blocks.
_F = np.array(
    [[1.0, 0.0, 0.0, 0.0], [0.8, 0.6, 0.0, 0.0], [0.3, -0.2, 0.5, 0.0], [0, 0.4, 0.7, 0.2]]
)
SIGMA_ROOT = 0.01 * _F
ONES = np.ones(ORDER)


def _gaussian(rng, centre, *shape):
    """``N(centre, Sigma)`` draws of the given shape (independent along every axis)."""
    return centre + rng.standard_normal((*shape, TRUTH.size)) @ SIGMA_ROOT.T


def _box_of_sigma_ratio(x):
    """The box ratio of deviations ``x`` (rows) in the box of infinitely many draws from
    ``N(0, Sigma)``: per block, the principal axes and RMS are the eigenvectors and square
    roots of the eigenvalues of that block's covariance."""
    sigma = SIGMA_ROOT @ SIGMA_ROOT.T
    r = np.zeros(x.shape[:-1])
    for blk in (slice(0, ORDER), slice(ORDER, None)):
        lam, V = np.linalg.eigh(sigma[blk, blk])
        r = np.maximum(r, np.max(np.abs(x[..., blk] @ V) / np.sqrt(lam), axis=-1))
    return r


def _exact_runs(runs, sets, seed):
    """Exactly Gaussian estimates ``N(truth, Sigma)``, each run's ``sets`` redrawn records
    ``N(estimate, Sigma)``, boxes from the exact bootstrap distribution ``N(., Sigma)``: the
    truth's ratio (in units of the run's box) and the records' ratios (the estimate in units
    of theirs) are exchangeable, so the rank promises its level exactly."""
    rng = np.random.default_rng(seed)
    est = _gaussian(rng, TRUTH, runs)
    records = _gaussian(rng, est[:, None, :], runs, sets)
    return _box_of_sigma_ratio(TRUTH - est), list(_box_of_sigma_ratio(est[:, None, :] - records))


def _bootstrap_runs(runs, sets, draws, seed):
    """As :func:`_exact_runs`, with each box from ``draws`` Gaussian bootstrap draws about
    its estimate (the double bootstrap's boxes, through the tool's own box code)."""
    rng = np.random.default_rng(seed)
    truth_ratios, ratios = [], []
    for _ in range(runs):
        est = _gaussian(rng, TRUTH)
        first = _gaussian(rng, est, draws)
        truth_ratios.append(double_ratios([first], est[None, :], TRUTH, ORDER, ONES, ONES)[0])
        records = _gaussian(rng, est, sets)
        inner = _gaussian(rng, records[:, None, :], sets, draws)
        ratios.append(double_ratios(list(inner), records, est, ORDER, ONES, ONES))
    return np.array(truth_ratios), ratios


def _within(curve, target, sigmas=3.0):
    se = np.sqrt(np.multiply(target, np.subtract(1, target)) / curve.runs)
    return bool(np.all(np.abs(np.subtract(curve.coverage, target)) <= sigmas * se))


def test_exactly_gaussian_estimates_deliver_the_stated_levels():
    runs = 4000
    curve = calibration_curve(*_exact_runs(runs, sets=100, seed=7), LEVELS)
    assert curve.runs == runs and curve.levels == tuple(LEVELS)
    # With 100 ratios the rank promises each level to within 1/101.
    np.testing.assert_allclose(curve.promised, LEVELS, atol=1 / 101)
    assert _within(curve, curve.promised), curve
    assert _within(curve, LEVELS, sigmas=4.0), curve
    # The reported standard error is sqrt(c (1 - c) / n) of the delivered share.
    c = np.array(curve.coverage)
    np.testing.assert_allclose(curve.standard_error, np.sqrt(c * (1 - c) / runs))
    assert np.all(np.diff(curve.median_factor) > 0)
    # Exchangeable ratios: each run's factor is about the one factor the levels needed.
    np.testing.assert_allclose(curve.median_factor, curve.needed_factor, rtol=0.1)


def test_forty_ratios_deliver_what_the_rank_promises_not_099():
    """The double bootstrap's default 40 draws: 0.99 asks for more than the rank can give."""
    curve = calibration_curve(*_exact_runs(4000, sets=40, seed=3), LEVELS)
    np.testing.assert_allclose(curve.promised, [33 / 41, 37 / 41, 39 / 41, 40 / 41])
    assert _within(curve, curve.promised), curve
    assert not _within(curve, LEVELS)  # 97.6 % at 0.99
    # The plain rank ceil(L n) would promise 92.7 % at 0.95: measurably less.
    assert not _within(curve, np.ceil(np.multiply(LEVELS, 40)) / 41)


def test_gaussian_bootstrap_boxes_deliver_the_stated_levels():
    """The same through the tool's box code, each box from 20 bootstrap draws (a few runs:
    the Monte Carlo error is larger)."""
    curve = calibration_curve(*_bootstrap_runs(150, sets=40, draws=20, seed=5), LEVELS)
    assert _within(curve, curve.promised), curve


def test_the_ratios_are_the_rules_and_resize_the_family_at_every_level():
    rng = np.random.default_rng(11)
    est = _gaussian(rng, TRUTH)
    draws = _gaussian(rng, est, 100)
    centres = draws[:40]
    inner = [_gaussian(rng, c, 20) for c in centres]
    ratios = double_ratios(inner, centres, est, ORDER, ONES, ONES)
    factors = level_factors(ratios, LEVELS)
    assert np.all(np.diff(factors) > 0)
    for level, k in zip(LEVELS, factors, strict=True):
        assert k == double_factor(inner, centres, est, ORDER, level, ONES, ONES)[0]
    # The box of the run's family at each level holds a point exactly when its box ratio
    # is at most that level's factor: the family resized from the same draws.
    fam0, cal0 = calibrated_family(
        draws, est, ORDER, dt=1.0, level=0.95, inner=inner, inner_of=centres
    )
    points = [TRUTH, est + 0.02 * np.array([1, -1, 0.5, 0]), est + np.array([0, 0, 0.05, 0])]
    for level, k in zip(LEVELS, factors, strict=True):
        fam, cal = calibrated_family(
            draws, est, ORDER, dt=1.0, level=level, inner=inner, inner_of=centres
        )
        assert cal.factor == k
        for p in points:
            assert (box_ratio(fam0, p, cal0.factor) <= k) == parameter_contains(fam, p)
    assert len({parameter_contains(fam, p) for p in points}) == 2  # both sides seen


def test_a_run_gives_its_factor_back_and_a_changed_rule_is_refused():
    from intervalsysid.examples.demo import example_run
    from intervalsysid.families.calibrated import calibrate
    from intervalsysid.settings import UncertaintySettings

    res = example_run()
    unc = UncertaintySettings(
        bootstrap=20, calibration="double", calibration_draws=10, inner_bootstrap=5, jobs=1
    )
    cal = calibrate(res.data, res.nominal, res.structures, unc)
    run = replace(res, calibrated=cal)
    ratios = calibration_ratios(run)
    for name, r in ratios.items():
        assert r.size == 10
        assert level_factors(r, [0.95])[0] == cal.calibration[name].factor
    moved = dict(cal.calibration)
    moved["continuous_calibrated"] = replace(moved["continuous_calibrated"], factor=1.5)
    with pytest.raises(InputError, match="no longer follows the rule"):
        calibration_ratios(replace(res, calibrated=replace(cal, calibration=moved)))
    with pytest.raises(InputError, match="no calibrated families"):
        calibration_ratios(res)


def test_levels_are_checked():
    with pytest.raises(InputError, match="strictly between 0 and 1"):
        level_factors([1.0, 2.0], [0.9, 1.0])
    with pytest.raises(InputError, match="truth ratios"):
        calibration_curve([1.0], [[1.0], [2.0]], [0.9])
    assert rank_coverage(1, [0.5]).tolist() == [0.5]


def test_calibration_curve_figure(tmp_path):
    from intervalsysid.report.figures import calibration_curve_figure, save_figure

    curve = calibration_curve(*_exact_runs(20, sets=40, seed=0), LEVELS).to_dict()
    fig = calibration_curve_figure(
        {"noise x1": {"discrete_calibrated": curve, "continuous_calibrated": curve}}
    )
    ax = fig.axes[0]
    assert len(ax.containers) == 2  # one errorbar per family
    diagonal = ax.lines[0].get_xydata()
    np.testing.assert_array_equal(diagonal[:, 0], diagonal[:, 1])
    assert {p.suffix for p in save_figure(fig, tmp_path / "curve")} == {".png", ".svg"}
