import numpy as np
import pytest

from intervalsysid.errors import InputError
from intervalsysid.families.bound import (
    constant_bound,
    design_bound,
    fit_weight,
    nonparametric_mask,
)


@pytest.fixture(scope="module")
def run(minimast_run):
    return minimast_run


def test_mask_excludes_the_ranges_dc_and_flagged_points(run):
    mask = nonparametric_mask(run.spectrum, run.selection)
    f = run.spectrum.frequency_hz
    assert not mask[0]
    for r in run.selection.ranges:
        assert not np.any(mask & (f >= r.lo_hz) & (f <= r.hi_hz))
    assert mask.sum() == f.size - 1 - sum(
        int(np.sum((f >= r.lo_hz) & (f <= r.hi_hz))) for r in run.selection.ranges
    )


def test_constant_rule_is_the_stated_quantile(run):
    b = constant_bound(run.spectrum, run.selection, coverage=0.9)
    mask = nonparametric_mask(run.spectrum, run.selection)
    ge = np.abs(run.spectrum.g_e[mask])
    assert b.value == pytest.approx(np.quantile(ge, 0.9, method="higher"))
    assert b.covered_fraction == pytest.approx(np.mean(ge <= b.value))
    assert b.covered_fraction >= 0.9
    np.testing.assert_array_equal(
        np.sort(b.uncovered_hz), np.sort(run.spectrum.frequency_hz[mask][ge > b.value])
    )


def test_given_constant_reports_its_coverage(run):
    b = constant_bound(run.spectrum, run.selection, value=5e-8)
    assert b.rule == "given" and b.coverage_target is None
    assert 0.8 < b.covered_fraction < 0.95  # the paper's 5e-8 against our noise floor
    assert b.to_dict()["value"] == 5e-8


def test_a_bound_covering_nothing_is_refused(run):
    with pytest.raises(InputError, match="covers nothing"):
        constant_bound(run.spectrum, run.selection, value=1e-15)


@pytest.mark.parametrize("order", [1, 2, 3, 4])
def test_weight_is_stable_minimum_phase_and_covers_what_it_says(run, order):
    w = fit_weight(run.spectrum, run.selection, order=order, coverage=0.95)
    assert w.num.size == w.den.size == order + 1 and w.den[0] == 1.0
    assert np.all(np.abs(np.roots(w.den)) < 1) and np.all(np.abs(np.roots(w.num)) < 1)
    mask = nonparametric_mask(run.spectrum, run.selection)
    f = run.spectrum.frequency_hz[mask]
    covered = w.magnitude(f) >= np.abs(run.spectrum.g_e[mask])
    assert covered.mean() == pytest.approx(w.covered_fraction)
    assert w.covered_fraction >= 0.95
    # the continuous weight is the bilinear image: same magnitude at the warped frequency
    T = run.data.dt
    fs = np.tan(np.pi * f[:20] * T) / (np.pi * T)
    s = 2j * np.pi * fs
    mag_s = np.abs(np.polyval(w.num_s, s) / np.polyval(w.den_s, s))
    np.testing.assert_allclose(mag_s, w.magnitude(f[:20]), rtol=1e-9)
    assert np.all(np.roots(w.den_s).real < 0) and np.all(np.roots(w.num_s).real < 0)


def test_bad_bound_settings(run):
    with pytest.raises(InputError, match="order"):
        fit_weight(run.spectrum, run.selection, order=0)
    with pytest.raises(InputError, match="coverage"):
        constant_bound(run.spectrum, run.selection, coverage=1.5)
    with pytest.raises(InputError, match="unknown bound kind"):
        design_bound(run.spectrum, run.selection, kind="hinf")


def test_weight_needs_enough_frequencies(run):
    from dataclasses import replace

    from intervalsysid.selection import FrequencyRange

    # ranges that leave almost nothing outside them
    f = run.spectrum.frequency_hz
    wide = replace(
        run.selection, ranges=[FrequencyRange(0.01, float(f[-3]), run.selection.indices, "given")]
    )
    with pytest.raises(InputError, match="too few to fit a weight"):
        fit_weight(run.spectrum, wide, order=4)
    with pytest.raises(InputError, match="no frequency is left"):
        constant_bound(
            run.spectrum, replace(wide, ranges=[FrequencyRange(0.0, 26.0, wide.indices, "given")])
        )


def test_a_bound_above_the_nominal_response_is_warned_about():
    from intervalsysid.examples.demo import example_run

    res = example_run()
    big = design_bound(res.spectrum, res.selection, value=1e3)
    assert big.above_nominal_fraction > 0.99
    assert any("exceeds |g0|" in w for w in big.warnings)
    assert res.nonparametric.above_nominal_fraction < 0.5
    assert not any("exceeds |g0|" in w for w in res.nonparametric.warnings)
    assert big.to_dict()["above_nominal_fraction"] == big.above_nominal_fraction
