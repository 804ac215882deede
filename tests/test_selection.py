import numpy as np
import pytest

from intervalsysid.errors import InputError
from intervalsysid.examples import minimast
from intervalsysid.identify.nominal import identify_nominal
from intervalsysid.selection import choose_frequencies, default_level, parse_ranges
from intervalsysid.spectrum import error_spectrum


@pytest.fixture(scope="module")
def spec_and_modes():
    rec = minimast.generate(seed=0)
    nom = identify_nominal(rec.data, 6, num_degree=5)
    return error_spectrum(rec.data, nom), nom.modes


def test_given_ranges_choose_the_points_above_the_level(spec_and_modes):
    spec, _ = spec_and_modes
    sel = choose_frequencies(spec, 5e-8, ranges=parse_ranges("0.6:1.0,4.2:4.5"))
    assert sel.method == "ranges" and len(sel.ranges) == 2
    f = spec.frequency_hz[sel.indices]
    assert np.all(((f >= 0.6) & (f <= 1.0)) | ((f >= 4.2) & (f <= 4.5)))
    assert np.all(np.abs(spec.g_e[sel.indices]) > 5e-8)
    inside = ((spec.frequency_hz >= 0.6) & (spec.frequency_hz <= 1.0)) | (
        (spec.frequency_hz >= 4.2) & (spec.frequency_hz <= 4.5)
    )
    assert sel.n_points == int(np.sum(inside & (np.abs(spec.g_e) > 5e-8)))
    np.testing.assert_array_equal(sel.frequency_hz, f)
    assert np.all(np.diff(sel.indices) > 0)


def test_auto_ranges_surround_every_mode(spec_and_modes):
    spec, modes = spec_and_modes
    sel = choose_frequencies(spec, 5e-8, modes=modes)
    assert sel.method == "auto" and len(sel.ranges) == 3 and not sel.notes
    for r, mode in zip(sel.ranges, modes, strict=True):
        assert r.lo_hz <= mode.frequency_hz <= r.hi_hz
        # no wider than 20 half-power half-widths on either side
        assert r.hi_hz - r.lo_hz <= 2 * 20 * mode.damping_ratio * mode.frequency_hz + 0.05


def test_auto_ranges_report_a_mode_below_the_level(spec_and_modes):
    spec, modes = spec_and_modes
    # a level above the third mode's error peak but below the others'
    near3 = np.abs(spec.frequency_hz - modes[2].frequency_hz) < 0.1
    level = 1.01 * np.max(np.abs(spec.g_e[near3]))
    assert np.max(np.abs(spec.g_e[spec.frequency_hz < 5])) > level
    sel = choose_frequencies(spec, level, modes=modes)
    assert len(sel.ranges) == 2
    assert any(
        f"{modes[2].frequency_hz:.4g}" in n and "no parametric range" in n for n in sel.notes
    )


def test_default_level_is_five_times_the_median(spec_and_modes):
    spec, _ = spec_and_modes
    mags = np.abs(spec.g_e[1:])
    assert default_level(spec) == pytest.approx(5 * np.median(mags))


@pytest.mark.parametrize(
    "ranges, message",
    [
        ([(0.0, 1.0)], "outside"),
        ([(20.0, 30.0)], "outside"),
        ([(1.0, 0.5)], "inverted"),
        ([(2.01, 2.02)], r"no DFT point where .*\(0 point\(s\) inside"),
    ],
)
def test_bad_ranges(spec_and_modes, ranges, message):
    spec, _ = spec_and_modes
    with pytest.raises(InputError, match=message):
        choose_frequencies(spec, 5e-8, ranges=ranges)


def test_range_with_points_but_none_above_the_level(spec_and_modes):
    spec, _ = spec_and_modes
    with pytest.raises(InputError, match=r"\(9 point\(s\) inside.*lower --level"):
        choose_frequencies(spec, 1e-6, ranges=[(2.0, 2.2)])


@pytest.mark.parametrize("level", [0.0, -1.0, float("nan"), float("inf")])
def test_bound_must_be_positive(spec_and_modes, level):
    spec, modes = spec_and_modes
    with pytest.raises(InputError, match="positive"):
        choose_frequencies(spec, level, modes=modes)


def test_a_level_above_everything_is_refused(spec_and_modes):
    spec, modes = spec_and_modes
    with pytest.raises(InputError, match="no identified mode"):
        choose_frequencies(spec, 1.0, modes=modes)


def test_parse_ranges_errors():
    with pytest.raises(InputError, match="LO:HI"):
        parse_ranges("0.6-1.0")
    assert parse_ranges(["0.6:1", "2:3"]) == [(0.6, 1.0), (2.0, 3.0)]


def test_a_range_of_a_single_point_is_warned_about():
    from intervalsysid.examples.demo import example_run

    res = example_run()
    f = res.spectrum.frequency_hz
    k = int(np.argmax(np.abs(res.spectrum.g_e) * (f > 5.5) * (f < 7)))
    half = 0.4 * (f[1] - f[0])
    sel = choose_frequencies(res.spectrum, 1e-12, ranges=[(f[k] - half, f[k] + half)])
    assert sel.n_points == 1
    assert any("holds a single point" in n for n in sel.notes)


def test_a_mode_outside_the_excited_band_gets_no_range_and_a_reason():
    from intervalsysid.data import load_data
    from intervalsysid.examples import robot_arm_path
    from intervalsysid.identify.nominal import identify_nominal
    from intervalsysid.spectrum import error_spectrum

    data = load_data(robot_arm_path(), inputs="robot_arm_dat:1", outputs="robot_arm_dat:2", dt=1)
    nom = identify_nominal(data, 6)
    spec = error_spectrum(data, nom)
    sel = choose_frequencies(spec, 0.7, modes=nom.modes)
    assert [round(r.mode_frequency_hz, 3) for r in sel.ranges] == [0.058, 0.127]
    assert any("0.3386 cycles/sample: outside the input's excited band" in n for n in sel.notes)
