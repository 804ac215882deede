import numpy as np
import pytest

from intervalsysid.errors import InputError
from intervalsysid.examples import minimast
from intervalsysid.identify.era import default_hankel_shape, era, modal_table
from intervalsysid.identify.nominal import identify_nominal
from intervalsysid.simulate import markov_parameters


def _minimast_markov(count):
    s = minimast.actual_system()
    return markov_parameters(s.A, s.B, s.C, s.D, count)


def test_realisation_reproduces_the_markov_parameters():
    Y = _minimast_markov(200)
    res = era(Y, 6)
    Yr = markov_parameters(res.A, res.B, res.C, res.D, 200)
    np.testing.assert_allclose(Yr, Y, rtol=0, atol=1e-10 * np.abs(Y).max())
    assert res.hankel_singular_values.size == min(res.rows, res.cols)
    # exactly six states: the seventh singular value is rounding
    hsv = res.hankel_singular_values
    assert hsv[5] / hsv[0] > 1e-3 and hsv[6] / hsv[0] < 1e-12


def test_order_above_the_data_support_is_refused():
    with pytest.raises(InputError, match="above what the data support.*at most 6"):
        era(_minimast_markov(200), 7)


@pytest.mark.parametrize("order", [0, -3])
def test_order_must_be_positive(order):
    with pytest.raises(InputError, match="positive integer"):
        era(_minimast_markov(200), order)


def test_hankel_matrix_too_small_for_the_order():
    with pytest.raises(InputError, match="enlarge the Hankel matrix"):
        era(_minimast_markov(50), 6, rows=3, cols=10)


def test_default_shape():
    assert default_hankel_shape(6, 1, 1, 24) == (60, 60)
    # The same window in lags whatever the channel count, capped at MAX_HANKEL_SIZE rows.
    assert default_hankel_shape(6, 2, 3, 0) == (60, 60)
    assert default_hankel_shape(20, 28, 2) == (178, 200)
    assert default_hankel_shape(60, 100, 1) == (50, 600)
    assert default_hankel_shape(1, 1, 1) == (20, 20)


def test_modal_table_of_the_actual_system():
    res = era(_minimast_markov(200), 6)
    modes = modal_table(res, minimast.SAMPLING_PERIOD)
    lam = minimast.CONTINUOUS_EIGENVALUES
    expected = sorted(zip(np.abs(lam) / (2 * np.pi), -lam.real / np.abs(lam), strict=True))
    assert [m.kind for m in modes] == ["pair"] * 3
    for md, (f, zeta) in zip(modes, expected, strict=True):
        assert md.frequency_hz == pytest.approx(f, rel=1e-9)
        assert md.damping_ratio == pytest.approx(zeta, rel=1e-7)
        assert md.pole.imag > 0
        assert md.emac == pytest.approx(1.0, abs=1e-6)
        assert md.mpc is None  # one output: collinearity says nothing
        assert md.msv > 0


def test_emac_separates_physical_modes_from_a_noise_mode():
    rec = minimast.generate(seed=3)
    model = identify_nominal(rec.data, 8, num_degree=7)
    physical = [
        m
        for m in model.modes
        if abs(m.frequency_hz - 0.8) < 0.05
        or abs(m.frequency_hz - 4.36) < 0.05
        or abs(m.frequency_hz - 6.16) < 0.05
    ]
    extra = [m for m in model.modes if m not in physical]
    assert len(physical) == 3 and len(extra) == 1
    assert min(m.emac for m in physical) > 0.95
    assert extra[0].emac < 0.5


def test_real_poles_and_mode_shape_collinearity_with_two_outputs():
    # a real pole at 0.5 and a pair, two outputs with real (collinear) mode shapes
    A = np.diag([0.5, 0.0, 0.0])
    A[1:, 1:] = 0.95 * np.array([[np.cos(0.4), np.sin(0.4)], [-np.sin(0.4), np.cos(0.4)]])
    B = np.array([[1.0], [0.3], [1.0]])
    C = np.array([[1.0, 1.0, 0.0], [2.0, 0.0, 1.0]])
    Y = markov_parameters(A, B, C, np.zeros((2, 1)), 120)
    modes = modal_table(era(Y, 3, rows=30, cols=40), 1.0)
    kinds = sorted(m.kind for m in modes)
    assert kinds == ["pair", "real"]
    real = next(m for m in modes if m.kind == "real")
    assert real.pole.real == pytest.approx(0.5, rel=1e-9)
    assert real.damping_ratio == pytest.approx(1.0)
    assert real.mpc == pytest.approx(1.0, abs=1e-9)  # a real pole has a real mode shape
