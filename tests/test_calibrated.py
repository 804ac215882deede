"""The calibrated family: what its level says, on a case where the truth is known."""

import numpy as np
import pytest

from intervalsysid.errors import InputError
from intervalsysid.families.calibrated import calibrated_family, loo_factor
from intervalsysid.families.structures import parameter_contains


def _regression_draws(rng, X, theta, sigma, B):
    """A linear fit y = X theta + e and B residual-bootstrap refits of it."""
    y = X @ theta + sigma * rng.standard_normal(X.shape[0])
    est, *_ = np.linalg.lstsq(X, y, rcond=None)
    resid = y - X @ est
    draws = []
    for _ in range(B):
        ys = X @ est + rng.choice(resid, size=resid.size, replace=True)
        draws.append(np.linalg.lstsq(X, ys, rcond=None)[0])
    return est, np.array(draws)


def test_loo_box_reaches_its_level_on_a_linear_fit():
    """Residual bootstrap of a linear fit with known Gaussian noise: the estimator's spread
    is what the bootstrap sees, so a 90 % calibrated box must hold the true parameters in
    90 % of the records (within Monte Carlo error: 400 records, 3 standard errors = 4.5 %).
    """
    rng = np.random.default_rng(0)
    n, reps, level = 60, 400, 0.9
    X = np.column_stack(
        [
            np.ones(n),
            np.linspace(-1, 1, n),
            np.linspace(-1, 1, n) ** 2,
            np.sin(np.linspace(0, 3, n)),
        ]
    )
    theta = np.array([0.5, -1.0, 2.0, 0.3])
    inside = 0
    for _ in range(reps):
        est, draws = _regression_draws(rng, X, theta, 0.2, 100)
        # parameters split as "denominator" (first 2) and "numerator" (last 2) blocks
        fam, cal = calibrated_family(draws, est, order=2, dt=1.0, level=level)
        inside += parameter_contains(fam, theta)
        assert cal.loo_coverage >= level
    coverage = inside / reps
    assert abs(coverage - level) < 0.045, coverage


def test_double_bootstrap_rule_on_a_linear_fit():
    """The same with the width set by the double bootstrap (60 records, 30 draws each)."""
    rng = np.random.default_rng(1)
    n, reps, level = 60, 150, 0.9
    X = np.column_stack([np.ones(n), np.linspace(-1, 1, n)])
    theta = np.array([0.5, -1.0])
    inside = 0
    for _ in range(reps):
        y = X @ theta + 0.2 * rng.standard_normal(n)
        est = np.linalg.lstsq(X, y, rcond=None)[0]
        resid = y - X @ est
        outer, inner = [], []
        for _ in range(60):
            ys = X @ est + rng.choice(resid, size=n, replace=True)
            e1 = np.linalg.lstsq(X, ys, rcond=None)[0]
            r1 = ys - X @ e1
            outer.append(e1)
            inner.append(
                np.array(
                    [
                        np.linalg.lstsq(
                            X, X @ e1 + rng.choice(r1, size=n, replace=True), rcond=None
                        )[0]
                        for _ in range(30)
                    ]
                )
            )
        fam, cal = calibrated_family(
            np.array(outer),
            est,
            order=1,
            dt=1.0,
            level=level,
            inner=inner,
            inner_of=np.array(outer),
        )
        assert cal.method == "double bootstrap"
        inside += parameter_contains(fam, theta)
    assert abs(inside / reps - level) < 0.075, inside / reps  # 3 standard errors


def test_box_is_symmetric_about_the_nominal_and_scales_with_the_spread():
    rng = np.random.default_rng(2)
    p0 = np.array([-1.2, 0.5, 0.3, 0.1])
    draws = p0 + 1e-3 * rng.standard_normal((200, 4))
    fam, cal = calibrated_family(draws, p0, order=2, dt=1.0)
    assert parameter_contains(fam, p0)
    np.testing.assert_allclose(fam.denominator.lower, -fam.denominator.upper)
    wide, cal2 = calibrated_family(p0 + 10 * (draws - p0), p0, order=2, dt=1.0)
    np.testing.assert_allclose(wide.denominator.upper, 10 * fam.denominator.upper, rtol=1e-9)
    assert cal2.factor == pytest.approx(cal.factor)


def test_gaussian_draws_give_the_textbook_factor():
    rng = np.random.default_rng(3)
    k, cov = loo_factor([rng.standard_normal((2000, 1))], 0.95)
    assert k == pytest.approx(1.96, abs=0.1) and cov >= 0.95


@pytest.mark.parametrize("level", [0.0, 1.0, -0.5, 1.5])
def test_level_outside_the_open_interval(level):
    with pytest.raises(InputError, match="strictly between 0 and 1"):
        calibrated_family(np.zeros((30, 2)), np.zeros(2), order=1, dt=1.0, level=level)


def test_one_channel_through_the_matrix_path_is_the_single_channel_family():
    """``matrix_calibrated_family`` of a 1 x 1 model, leave-one-out and double bootstrap:
    the factor and coverages of ``calibrated_family``, the same box."""
    from intervalsysid.families.matrix import matrix_calibrated_family

    rng = np.random.default_rng(3)
    p0 = np.array([-1.2, 0.5, 0.1, 0.3, -0.2])  # order 2: d1, d0, n2, n1, n0
    draws = p0 + 0.01 * rng.standard_normal((60, 5))
    centres = draws[:15]
    inner = [c + 0.012 * rng.standard_normal((12, 5)) for c in centres]
    for kw in ({}, {"inner": inner, "inner_of": centres}):
        siso, cal = calibrated_family(draws, p0, 2, "z", 1.0, 0.9, **kw)
        mimo, mcal = matrix_calibrated_family(
            draws, p0, 2, (1, 1, 3), ["u"], ["y"], "z", 1.0, 0.9, **kw
        )
        assert mcal["factor"] == pytest.approx(cal.factor, rel=1e-12)
        assert mcal["loo_coverage"] == pytest.approx(cal.loo_coverage, rel=1e-12)
        assert mcal["method"] == cal.method
        assert mcal.get("double_coverage") == cal.double_coverage
        entry = mimo.entry(0, 0)
        for part in ("numerator", "denominator"):
            a, b = getattr(entry, part), getattr(siso, part)
            np.testing.assert_array_equal(a.nominal, b.nominal)
            # The same box: the same half-widths along the same axes (signs may differ).
            ha = np.sort(np.abs(a.upper - a.lower) * np.linalg.norm(a.basis, axis=1))
            hb = np.sort(np.abs(b.upper - b.lower) * np.linalg.norm(b.basis, axis=1))
            np.testing.assert_allclose(ha[-hb.size :], hb, rtol=1e-9)


def test_double_factor_of_several_channels_takes_every_channel_block():
    """A draw that is inside the denominator's and channel 1's box but far out in channel
    2's must raise the factor: the channel blocks are sized jointly."""
    from intervalsysid.families.calibrated import double_factor

    rng = np.random.default_rng(4)
    m, width = 1, 2
    p0 = np.zeros(m + 2 * width)
    centres = 0.01 * rng.standard_normal((12, p0.size))
    inner = [c + 0.01 * rng.standard_normal((30, p0.size)) for c in centres]
    ones = np.ones(2 * width)
    k_joint, _ = double_factor(inner, centres, p0, m, 0.9, np.ones(m), ones, channels=2)
    shifted = centres.copy()
    shifted[:, m + width :] += 0.2  # channel 2 of every redrawn record is far from p0
    inner_s = [x + (s - c) for x, s, c in zip(inner, shifted, centres, strict=True)]
    k_far, _ = double_factor(inner_s, shifted, p0, m, 0.9, np.ones(m), ones, channels=2)
    assert k_far > 5 * k_joint


def _biased_draws(seed=4, B=400):
    """Draws about an estimate p0 with a known mean offset (a bias estimate) and spread."""
    rng = np.random.default_rng(seed)
    p0 = np.array([-1.2, 0.5, 0.3, 0.1])
    bias = np.array([2e-3, -1e-3, 5e-4, 0.0])
    spread = np.array([1e-3, 1e-3, 2e-4, 2e-4])
    return p0, bias, p0 + bias + spread * rng.standard_normal((B, 4))


def test_bias_rules_keep_the_nominal_model_a_member():
    p0, _, draws = _biased_draws()
    for rule in ("rms", "correct", "widen"):
        fam, cal = calibrated_family(draws, p0, order=2, dt=1.0, level=0.5, bias=rule)
        assert parameter_contains(fam, p0), rule
        assert cal.bias_rule == rule and cal.bias_to_spread > 1.5  # 2e-3 against 1e-3


def test_the_corrected_box_is_centred_on_the_bias_corrected_estimate():
    from intervalsysid.families.structures import parameter_coordinates

    p0, _, draws = _biased_draws()
    # At 99 % the box about the corrected estimate already holds p0: no extension.
    fam, cal = calibrated_family(draws, p0, order=2, dt=1.0, level=0.99, bias="correct")
    corrected = p0 - (draws.mean(axis=0) - p0)
    _, b = parameter_coordinates(fam, corrected)
    mid = (fam.denominator.upper + fam.denominator.lower) / 2
    np.testing.assert_allclose(b, mid, atol=1e-12)
    half = (fam.denominator.upper - fam.denominator.lower) / 2
    sd = np.linalg.svd(draws[:, :2] - draws[:, :2].mean(axis=0), compute_uv=False)
    np.testing.assert_allclose(np.sort(half), np.sort(cal.factor * sd / np.sqrt(len(draws))))


def test_the_widened_box_adds_the_bias_to_each_half_width():
    p0, _, draws = _biased_draws()
    _, cal_r = calibrated_family(draws, p0, order=2, dt=1.0, level=0.9, bias="rms")
    wide, cal_w = calibrated_family(draws, p0, order=2, dt=1.0, level=0.9, bias="widen")
    # Symmetric about p0, and wider than k standard deviations by the bias along the axis.
    np.testing.assert_allclose(wide.denominator.lower, -wide.denominator.upper)
    dev = draws[:, :2] - p0[:2]
    sd_axes = np.linalg.svd(dev - dev.mean(axis=0), full_matrices=False)[2]
    along = np.abs(dev.mean(axis=0) @ sd_axes.T)
    assert np.all(np.sort(wide.denominator.upper) >= np.sort(along) - 1e-15)
    assert cal_w.factor < cal_r.factor  # the bias no longer has to be covered by k


def test_an_unknown_bias_rule_is_refused():
    p0, _, draws = _biased_draws()
    with pytest.raises(InputError, match="unknown bias rule"):
        calibrated_family(draws, p0, order=2, dt=1.0, bias="shrink")
