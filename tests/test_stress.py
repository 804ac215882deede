"""Numerical stress: high orders, extreme scales, close modes, a mode near Nyquist, poor data."""

import numpy as np
import pytest

from intervalsysid.data import IOData
from intervalsysid.errors import InputError
from intervalsysid.examples import minimast
from intervalsysid.families.structures import parameter_contains
from intervalsysid.identify.nominal import identify_nominal
from intervalsysid.pipeline import IdentifySettings, UncertaintySettings, quantify
from intervalsysid.simulate import simulate


def modal_system(freqs, zetas, dt, seed=0):
    """Real modal realisation of lightly damped modes (2 states each)."""
    rng = np.random.default_rng(seed)
    n = 2 * len(freqs)
    A = np.zeros((n, n))
    poles = []
    for k, (f, z) in enumerate(zip(freqs, zetas, strict=True)):
        w = 2 * np.pi * f
        p = np.exp((-z * w + 1j * w * np.sqrt(1 - z * z)) * dt)
        A[2 * k : 2 * k + 2, 2 * k : 2 * k + 2] = [[p.real, p.imag], [-p.imag, p.real]]
        poles += [p, np.conj(p)]
    return A, rng.standard_normal((n, 1)), rng.standard_normal((1, n)), np.array(poles)


def record(A, B, C, N=6000, dt=0.01, noise=0.0, seed=1):
    rng = np.random.default_rng(seed)
    u = rng.standard_normal((N, 1))
    y = simulate(A, B, C, np.zeros((1, 1)), u)
    y = y + noise * np.std(y) * rng.standard_normal(y.shape)
    return IOData(u=u, y=y, dt=dt)


def nearest(est, true):
    return np.array([np.abs(np.asarray(est) - z).min() for z in true])


FREQS20 = [1.3, 3.1, 5.7, 8.2, 11.9, 16.4, 21.0, 27.5, 33.8, 41.2]


@pytest.mark.parametrize("order", [10, 16, 20])
def test_high_orders_noise_free(order):
    modes = FREQS20[: order // 2]
    A, B, C, poles = modal_system(modes, np.linspace(0.005, 0.02, len(modes)), 0.01)
    model = identify_nominal(record(A, B, C), order, num_degree=order - 1)
    assert nearest(model.poles, poles).max() < 1e-7
    assert len(model.modes) == order // 2


def test_order_20_with_noise_runs_end_to_end_and_fits_exactly():
    A, B, C, poles = modal_system(FREQS20, np.linspace(0.005, 0.02, 10), 0.01)
    data = record(A, B, C, noise=0.01)
    # The realisations and their families are the subject here: no calibrated family.
    res = quantify(
        data, IdentifySettings(20, num_degree=19), UncertaintySettings(bootstrap=0), analyze=False
    )
    assert res.nominal.stable
    assert nearest(res.nominal.poles, poles).max() < 1e-2
    assert res.realizations.n_points > 0
    assert np.all(res.realizations.fit_error < 1e-8)
    # R(nominal) = p0 to the realisation's conditioning: at order 20 rounding alone (BLAS
    # threads, the order of a sum) moves it between 1.5e-7 and 1.8e-6.
    assert res.nominal_refit_error < 1e-5
    s2 = res.families["discrete_structure2"]
    assert all(
        parameter_contains(s2, res.nominal.parameters() + dp) for dp in res.realizations.delta_p
    )


@pytest.mark.parametrize("scale", [1e-9, 1e9])
def test_results_scale_with_the_output(scale):
    rec = minimast.generate(seed=0).data
    scaled = IOData(u=rec.u, y=scale * rec.y, dt=rec.dt)
    ident = IdentifySettings(6, num_degree=5)
    a = quantify(rec, ident, UncertaintySettings(bound=5e-8), analyze=False)
    b = quantify(scaled, ident, UncertaintySettings(bound=scale * 5e-8), analyze=False)
    np.testing.assert_allclose(b.nominal.den, a.nominal.den, rtol=1e-9)
    np.testing.assert_allclose(b.nominal.num, scale * a.nominal.num, rtol=1e-8)
    np.testing.assert_array_equal(b.selection.indices, a.selection.indices)
    for name in a.families:
        fa, fb = a.families[name], b.families[name]
        np.testing.assert_allclose(
            fb.denominator.upper, fa.denominator.upper, rtol=1e-6, atol=1e-12
        )
        np.testing.assert_allclose(
            fb.numerator.upper,
            scale * fa.numerator.upper,
            rtol=1e-6,
            atol=1e-12 * scale * np.abs(fa.numerator.upper).max(),
        )
    assert b.nonparametric.value == pytest.approx(scale * a.nonparametric.value)


@pytest.mark.parametrize("scale", [1e-9, 1e9])
def test_results_scale_with_the_input(scale):
    rec = minimast.generate(seed=0).data
    scaled = IOData(u=scale * rec.u, y=rec.y, dt=rec.dt)
    a = identify_nominal(rec, 6, num_degree=5)
    b = identify_nominal(scaled, 6, num_degree=5)
    np.testing.assert_allclose(b.den, a.den, rtol=1e-9)
    np.testing.assert_allclose(b.num, a.num / scale, rtol=1e-8)


def test_nearly_repeated_modes_are_told_apart():
    A, B, C, poles = modal_system([2.00, 2.02, 7.0], [0.01, 0.01, 0.02], 0.01)
    model = identify_nominal(record(A, B, C, N=8000), 6, num_degree=5)
    assert nearest(model.poles, poles).max() < 1e-8
    freqs = sorted(m.frequency_hz for m in model.modes)
    # natural frequencies |lambda| / (2 pi): the modes' own, 1 % apart
    assert freqs[0] == pytest.approx(2.00, rel=1e-8)
    assert freqs[1] == pytest.approx(2.02, rel=1e-8)


def test_a_mode_near_nyquist():
    dt = 0.01  # Nyquist 50 Hz
    A, B, C, poles = modal_system([5.0, 47.5], [0.02, 0.01], dt)
    data = record(A, B, C, dt=dt, noise=0.001)
    model = identify_nominal(data, 4, num_degree=3)
    assert nearest(model.poles, poles).max() < 1e-3
    assert max(m.frequency_hz for m in model.modes) == pytest.approx(47.5, rel=2e-3)
    res = quantify(data, IdentifySettings(4, num_degree=3), UncertaintySettings(), analyze=False)
    assert res.realizations.n_points > 0 and np.all(res.realizations.fit_error < 1e-8)


def test_an_unstable_nominal_model_is_reported(run_cli, tmp_path):
    # An actual system with a slowly growing mode: the nominal model is unstable, and the run
    # says so in its warnings instead of hiding it.
    pole = 1.0005 * np.exp(0.3j)
    A = np.array([[pole.real, pole.imag], [-pole.imag, pole.real]])
    data = record(A, np.array([[1.0], [0.5]]), np.array([[1.0, 0.0]]), N=2000, noise=0.01)
    model = identify_nominal(data, 2, num_degree=1)
    assert not model.stable
    from intervalsysid.pipeline import nominal_warnings

    assert any("unstable" in w for w in nominal_warnings(model))
    res = quantify(data, IdentifySettings(2, num_degree=1), UncertaintySettings(), analyze=False)
    assert any("the nominal model is unstable" in w for w in res.warnings)


def test_a_diverging_nominal_model_is_refused():
    pole = 1.05 * np.exp(0.3j)
    A = np.array([[pole.real, pole.imag], [-pole.imag, pole.real]])
    # the data come from a stable system, the model forced onto an unstable one below
    data = record(0.9 * A / 1.05, np.array([[1.0], [0.5]]), np.array([[1.0, 0.0]]), N=2000)
    from dataclasses import replace

    from intervalsysid.spectrum import error_spectrum

    model = identify_nominal(data, 2, num_degree=1)
    bad = replace(model, A=A * 1.4)
    with np.errstate(over="ignore", invalid="ignore"), pytest.raises(InputError, match="diverges"):
        error_spectrum(data, bad)
