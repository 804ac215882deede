import numpy as np
import pytest

from intervalsysid.data import IOData
from intervalsysid.errors import InputError
from intervalsysid.examples import minimast
from intervalsysid.identify.nominal import identify_nominal
from intervalsysid.simulate import simulate
from intervalsysid.spectrum import error_spectrum


@pytest.fixture(scope="module")
def noisy():
    rec = minimast.generate(seed=2)
    return rec, identify_nominal(rec.data, 6, num_degree=5)


def test_error_spectrum_is_the_dft_ratio_of_eq_9(noisy):
    rec, nom = noisy
    spec = error_spectrum(rec.data, nom)
    N = rec.data.samples
    assert spec.frequency_hz.size == N // 2 + 1
    assert spec.frequency_hz[-1] == pytest.approx(25.0)
    yhat = simulate(nom.A, nom.B, nom.C, nom.D, rec.data.u)[:, 0]
    ye = rec.data.y[:, 0] - yhat
    np.testing.assert_allclose(spec.y_e, ye, rtol=0, atol=1e-20)
    expected = np.fft.rfft(ye) / np.fft.rfft(rec.data.u[:, 0])
    np.testing.assert_allclose(spec.g_e, expected, rtol=1e-12)
    z = np.exp(2j * np.pi * spec.frequency_hz * 0.02)
    np.testing.assert_allclose(spec.g0, np.polyval(nom.num[0, 0], z) / np.polyval(nom.den, z))
    np.testing.assert_allclose(spec.g_hat, spec.g0 + spec.g_e)
    assert spec.valid.all()


def test_noise_free_error_is_at_rounding_level(noise_free_minimast):
    nom = identify_nominal(noise_free_minimast.data, 6, num_degree=5)
    spec = error_spectrum(noise_free_minimast.data, nom)
    assert np.max(np.abs(spec.g_e)) < 1e-9 * np.max(np.abs(spec.g0))


def test_frequencies_without_input_energy_are_flagged_and_never_divided():
    # A multisine on 40 bins of a 512-sample record: every other bin has no input at all.
    N = 512
    k = np.arange(N)
    bins = np.arange(3, 200, 5)
    u = np.sum(np.cos(2 * np.pi * np.outer(bins, k) / N + np.arange(bins.size)[:, None]), axis=0)
    s = minimast.actual_system()
    y = simulate(s.A, s.B, s.C, s.D, u) + 1e-9 * np.random.default_rng(0).standard_normal((N, 1))
    data = IOData(u=u, y=y, dt=0.02)
    nom = identify_nominal(data, 6, num_degree=5)
    spec = error_spectrum(data, nom)  # warnings are errors in the tests: no division by 0
    assert set(np.flatnonzero(spec.valid)) == set(bins.tolist())
    assert np.all(spec.g_e[~spec.valid] == 0)
    assert np.all(np.isfinite(spec.g_e))


def test_h1_estimator_changes_the_grid(noisy):
    rec, nom = noisy
    spec = error_spectrum(rec.data, nom, estimator="h1", segment_length=256)
    assert spec.estimator == "h1" and spec.frequency_hz.size == 129
    assert np.all(np.isfinite(spec.g_e))
    # averaging lowers the noise floor of |g_e| away from the modes
    raw = error_spectrum(rec.data, nom)
    far = (raw.frequency_hz > 10) & (raw.frequency_hz < 20)
    far_h1 = (spec.frequency_hz > 10) & (spec.frequency_hz < 20)
    assert np.median(np.abs(spec.g_e[far_h1])) < np.median(np.abs(raw.g_e[far]))


def test_bad_inputs(noisy):
    rec, nom = noisy
    with pytest.raises(InputError, match="unknown estimator"):
        error_spectrum(rec.data, nom, estimator="fft")
    two = IOData(u=np.hstack([rec.data.u, rec.data.u[::-1]]), y=rec.data.y, dt=0.02)
    with pytest.raises(InputError, match="one input and one output"):
        error_spectrum(two, nom)
    # a nominal model with a pole on the unit circle
    from dataclasses import replace

    A = np.array([[1.0]])
    bad = replace(
        nom,
        A=A,
        B=np.ones((1, 1)),
        C=np.ones((1, 1)),
        D=np.zeros((1, 1)),
        num=np.ones((1, 1, 1)),
        den=np.array([1.0, -1.0]),
    )
    with pytest.raises(InputError, match="pole on the unit circle"):
        error_spectrum(rec.data, bad)


def test_a_swept_sine_is_informative_only_in_its_band():
    # DaISy robot arm: a periodic sweep with no energy above about 0.22 cycles/sample.
    from intervalsysid.data import load_data
    from intervalsysid.examples import robot_arm_path
    from intervalsysid.identify.nominal import identify_nominal
    from intervalsysid.spectrum import excited_band

    data = load_data(robot_arm_path(), inputs="robot_arm_dat:1", outputs="robot_arm_dat:2", dt=1)
    spec = error_spectrum(data, identify_nominal(data, 6))
    f = spec.frequency_hz
    assert not spec.valid[f > 0.23].any() and spec.valid[(f > 0.01) & (f < 0.2)].all()
    assert any(
        "outside the input's excited band" in w and "cycles/sample" in w for w in spec.warnings
    )
    # A random input's smoothed power is flat: nothing is outside its band.
    rng = np.random.default_rng(0)
    assert excited_band(np.abs(np.fft.rfft(rng.standard_normal(4096))) ** 2).all()


def test_h1_flags_frequencies_where_the_output_is_mostly_noise(noisy_minimast):
    from intervalsysid.spectrum import DEFAULT_COHERENCE_FLOOR

    data = noisy_minimast.data
    spec = error_spectrum(data, identify_nominal(data, 6, num_degree=5), estimator="h1")
    low = spec.low_coherence
    assert low is not None and low.any() and not (low & spec.valid).any()
    f = spec.frequency_hz
    # The Mini-Mast responds little above its modes: the noise wins there, not at the modes.
    assert not low[(f > 0.7) & (f < 0.9)].any() and low[f > 15].any() and not low[f < 15].any()
    assert any(f"below {DEFAULT_COHERENCE_FLOOR:g}" in w for w in spec.warnings)
    assert error_spectrum(data, identify_nominal(data, 6, num_degree=5)).low_coherence is None
