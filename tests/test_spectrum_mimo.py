"""The MIMO benchmark (examples/modal.py) and the model-error spectrum with r inputs."""

import numpy as np
import pytest
from scipy import signal
from scipy.linalg import expm

from intervalsysid.data import IOData
from intervalsysid.errors import InputError
from intervalsysid.examples import minimast, modal
from intervalsysid.identify.nominal import NominalModel, identify_nominal
from intervalsysid.simulate import simulate
from intervalsysid.spectrum import (
    MatrixErrorSpectrum,
    error_spectrum,
    matrix_error_spectrum,
)
from intervalsysid.transfer import ss_to_tf

SYS = modal.actual_system()
Q, R = SYS.C.shape[0], SYS.B.shape[1]


def _nominal(A, B, C, D, dt=SYS.dt):
    num, den = ss_to_tf(A, B, C, D)
    return NominalModel(
        A=np.asarray(A, float),
        B=np.asarray(B, float),
        C=np.asarray(C, float),
        D=np.asarray(D, float),
        num=num,
        den=den,
        dt=dt,
        hankel_singular_values=np.zeros(0),
        modes=[],
        observer_order=0,
        hankel_rows=0,
        hankel_cols=0,
    )


# A "zero" nominal model (yhat = 0, g0 = 0): then ghat = g_e must be the true G.
ZERO = _nominal([[0.5]], np.zeros((1, R)), np.zeros((Q, 1)), np.zeros((Q, R)))


def _wrong_nominal():
    """The benchmark with every stiffness and damping 5 % high: a wrong model."""
    Ac = SYS.continuous_A.copy()
    Ac[1::2] *= 1.05
    n = Ac.shape[0]
    M = np.zeros((n + R, n + R))
    M[:n, :n], M[:n, n:] = Ac, SYS.continuous_B
    E = expm(M * SYS.dt)
    return _nominal(E[:n, :n], E[:n, n:], SYS.C, SYS.D)


# ------------------------------------------------------------------------ the benchmark
def test_true_poles_have_the_stated_frequencies_and_dampings():
    lam = np.log(np.linalg.eigvals(SYS.A)) / SYS.dt
    order = np.argsort(np.abs(lam) + 1e-9 * np.sign(lam.imag))
    freq = np.abs(lam[order]) / (2 * np.pi)
    damp = -lam[order].real / np.abs(lam[order])
    np.testing.assert_allclose(freq, np.repeat(modal.MODE_FREQUENCIES_HZ, 2), rtol=1e-10)
    np.testing.assert_allclose(damp, np.repeat(modal.DAMPING_RATIOS, 2), rtol=1e-8)
    np.testing.assert_allclose(
        np.sort_complex(np.linalg.eigvals(SYS.A)), np.sort_complex(SYS.poles), atol=1e-12
    )
    np.testing.assert_allclose(np.real(np.poly(SYS.poles)), SYS.den, atol=1e-12)
    assert SYS.den[0] == 1.0 and SYS.order == 10
    for md, f, z in zip(SYS.modes, modal.MODE_FREQUENCIES_HZ, modal.DAMPING_RATIOS, strict=True):
        assert md.frequency_hz == f and md.damping_ratio == z
        assert md.pole == pytest.approx(np.exp(md.continuous_pole * SYS.dt), abs=1e-15)
        assert md.shape.shape == (Q,) and md.participation.shape == (R,)
        assert np.min(np.abs(md.shape)) > 0.4 and np.min(np.abs(md.participation)) > 0.3
    assert all(0.5 <= f <= 10 for f in modal.MODE_FREQUENCIES_HZ)
    assert all(0.005 <= z <= 0.05 for z in modal.DAMPING_RATIOS)


def test_transfer_function_is_the_state_space_model():
    f = np.linspace(0, 25, 2001)
    G = SYS.frequency_response(f)
    assert G.shape == (f.size, Q, R)
    z = np.exp(2j * np.pi * f * SYS.dt)
    # The degree-10 polynomials lose a few digits at the resonances, no more.
    np.testing.assert_allclose(SYS.transfer_function(z), G, rtol=0, atol=1e-7 * np.abs(G).max())
    num, den = ss_to_tf(SYS.A, SYS.B, SYS.C, SYS.D)
    np.testing.assert_allclose(den, SYS.den, atol=1e-12)
    np.testing.assert_allclose(num, SYS.num, rtol=1e-8, atol=1e-10)
    np.testing.assert_array_equal(SYS.num[..., 0], SYS.D)  # biproper: accelerometers
    assert np.max(np.abs(G[0])) < 1e-10  # zero-order hold keeps the zero DC gain


def test_parameter_vector_ordering():
    p = SYS.parameters
    m, M = SYS.order, SYS.num.shape[-1] - 1
    assert p.size == m + Q * R * (M + 1) == 142
    np.testing.assert_array_equal(p[:m], SYS.den[1:])
    names = SYS.parameter_names()
    assert len(names) == p.size
    for i in range(Q):
        for j in range(R):
            for k in range(M + 1):
                idx = m + (i * R + j) * (M + 1) + k
                assert p[idx] == SYS.num[i, j, k]
                assert names[idx] == f"n[a{i + 1},f{j + 1}]{M - k}"


def test_noise_free_record_is_the_continuous_structure_under_a_zero_order_hold():
    rec = modal.generate(seed=4, samples=600, process_noise_std=0, measurement_noise_std=0)
    np.testing.assert_array_equal(rec.y, rec.noise_free_output)
    np.testing.assert_array_equal(rec.u, rec.force)
    t = np.arange(600) * SYS.dt
    cont = signal.StateSpace(SYS.continuous_A, SYS.continuous_B, SYS.C, SYS.D)
    _, y, _ = signal.lsim(cont, rec.u, t, interp=False)
    np.testing.assert_allclose(rec.y, y, rtol=0, atol=1e-9 * np.abs(y).max())


def test_generators_are_seeded_and_parts_add_up():
    a = modal.generate(seed=5, samples=300)
    b = modal.generate(seed=5, samples=300)
    c = modal.generate(seed=6, samples=300)
    np.testing.assert_array_equal(a.y, b.y)
    assert not np.array_equal(a.u, c.u)
    np.testing.assert_allclose(
        a.y, a.noise_free_output + a.process_noise_output + a.measurement_noise, atol=1e-13
    )
    clean = modal.generate(seed=5, samples=300, process_noise_std=0, measurement_noise_std=0)
    np.testing.assert_array_equal(clean.u, a.u)
    warm = modal.generate(seed=5, samples=300, warm_up=100)
    np.testing.assert_array_equal(warm.u, a.u)  # the warm-up draws come last
    assert not np.array_equal(warm.y, a.y)
    runs = modal.generate_per_shaker(seed=5, samples=300)
    again = modal.generate_per_shaker(seed=5, samples=300)
    assert [r.driven for r in runs] == [0, 1]
    for x, y in zip(runs, again, strict=True):
        np.testing.assert_array_equal(x.y, y.y)
    assert not np.array_equal(runs[0].measurement_noise, runs[1].measurement_noise)


def test_per_shaker_records_drive_one_shaker_and_keep_the_idle_one_small():
    runs = modal.generate_per_shaker(seed=0, samples=4096, idle_level=0.02)
    for j, run in enumerate(runs):
        rms = run.u.std(axis=0)
        assert rms[j] == pytest.approx(1.0, rel=0.05)
        assert rms[1 - j] == pytest.approx(0.02, rel=0.05)
        assert run.data.input_names == ("f1", "f2")
    absent = modal.generate_per_shaker(seed=0, samples=256, idle_level=0.0)
    assert [r.data.input_names for r in absent] == [("f1",), ("f2",)]
    np.testing.assert_array_equal(absent[0].force[:, 1], 0.0)
    np.testing.assert_array_equal(absent[0].data.u[:, 0], absent[0].force[:, 0])


def test_default_noise_levels_as_documented():
    rec = modal.generate(seed=0)
    assert np.all(
        (rec.noise_free_output.std(axis=0) > 5) & (rec.noise_free_output.std(axis=0) < 10)
    )
    assert np.all(rec.process_noise_output.std(axis=0) > 0.2)
    assert np.all(rec.process_noise_output.std(axis=0) < 0.4)
    np.testing.assert_allclose(rec.measurement_noise.std(axis=0), 0.05, rtol=0.05)


def test_multisine_is_flat_and_a_warmed_up_record_periodic():
    N = 1024
    rec = modal.generate(
        seed=2,
        samples=N,
        excitation="multisine",
        warm_up=16 * N,
        process_noise_std=0,
        measurement_noise_std=0,
    )
    U = np.fft.rfft(rec.u, axis=0)
    np.testing.assert_allclose(np.abs(U[1:-1]) / np.abs(U[1]), 1.0, rtol=1e-10)
    assert np.all(np.abs(U[[0, -1]]) < 1e-9)
    Y = np.fft.rfft(rec.y, axis=0)
    f = np.fft.rfftfreq(N, SYS.dt)
    GU = np.einsum("kij,kj->ki", SYS.frequency_response(f), U)
    np.testing.assert_allclose(Y, GU, rtol=0, atol=1e-10 * np.abs(GU).max())


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"seed": -1}, "seed -1 must be an integer >= 0"),
        ({"samples": 4}, "samples 4 must be between 16"),
        ({"excitation": "chirp"}, "unknown excitation 'chirp'"),
        ({"process_noise_std": -1.0}, "process_noise_std -1.0 must be finite and >= 0"),
        ({"input_std": 0.0}, "input_std 0.0 must be positive"),
        ({"warm_up": -3}, "warm_up -3 must be an integer >= 0"),
        ({"idle_level": -0.1}, "idle_level -0.1 must be finite and >= 0"),
    ],
)
def test_generator_bad_arguments(kwargs, match):
    with pytest.raises(InputError, match=match):
        modal.generate_per_shaker(**{"samples": 64, **kwargs})


# ----------------------------------------------------------------- the matrix spectrum
@pytest.fixture(scope="module")
def siso():
    rec = minimast.generate(seed=2)
    return rec.data, identify_nominal(rec.data, 6, num_degree=5)


@pytest.mark.parametrize("estimator", ["dft", "h1"])
def test_one_siso_record_gives_exactly_the_siso_numbers(siso, estimator):
    data, nom = siso
    kw = {"segment_length": 256} if estimator == "h1" else {}
    one = error_spectrum(data, nom, estimator=estimator, **kw)
    mat = matrix_error_spectrum(data, nom, estimator=estimator, **kw)
    assert mat.estimator == estimator and mat.shape == (1, 1) and mat.records == 1
    np.testing.assert_array_equal(mat.frequency_hz, one.frequency_hz)
    np.testing.assert_array_equal(mat.z, one.z)
    np.testing.assert_array_equal(mat.g_e[:, 0, 0], one.g_e)
    np.testing.assert_array_equal(mat.g0[:, 0, 0], one.g0)
    np.testing.assert_array_equal(mat.g_hat[:, 0, 0], one.g_hat)
    np.testing.assert_array_equal(mat.valid, one.valid)
    np.testing.assert_array_equal(mat.input_magnitude[:, 0], one.input_magnitude)
    np.testing.assert_array_equal(mat.y_e[0][:, 0], one.y_e)
    if estimator == "h1":
        assert np.all((mat.coherence[mat.valid] >= 0) & (mat.coherence[mat.valid] <= 1 + 1e-12))
    else:
        assert mat.coherence is None
    assert matrix_error_spectrum([data], nom).estimator == "dft"  # the paper's by default


def test_one_record_per_shaker_recovers_G_exactly_when_periodic():
    N = 2048
    runs = modal.generate_per_shaker(
        seed=1,
        samples=N,
        process_noise_std=0,
        measurement_noise_std=0,
        excitation="multisine",
        warm_up=16 * N,
    )
    spec = matrix_error_spectrum([r.data for r in runs], ZERO)
    assert isinstance(spec, MatrixErrorSpectrum) and spec.estimator == "dft"
    assert spec.g_e.shape == (N // 2 + 1, Q, R) and spec.coherence is None
    # DC and Nyquist carry no multisine energy: flagged, all else valid and well conditioned.
    assert set(spec.flagged.tolist()) == {0, N // 2} and not spec.ill_conditioned.any()
    assert spec.condition[spec.valid].max() < 1.2
    G = SYS.frequency_response(spec.frequency_hz)
    v = spec.valid
    np.testing.assert_allclose(spec.g_hat[v], G[v], rtol=0, atol=1e-10 * np.abs(G).max())
    np.testing.assert_array_equal(spec.g_e[~v], 0)
    assert spec.warnings == [
        "2 frequencies carry no energy on some input, or lie outside its excited band, and "
        "were left out of g_e"
    ]


def test_more_runs_than_inputs_is_a_least_squares_fit():
    N = 1024
    runs = [
        modal.generate(
            seed=s,
            samples=N,
            process_noise_std=0,
            measurement_noise_std=0,
            excitation="multisine",
            warm_up=32 * N,
        ).data
        for s in range(3)
    ]
    spec = matrix_error_spectrum(runs, ZERO)
    G = SYS.frequency_response(spec.frequency_hz)
    v = spec.valid
    assert v.sum() == N // 2 - 1
    np.testing.assert_allclose(spec.g_hat[v], G[v], rtol=0, atol=1e-10 * np.abs(G).max())
    # and H1 pools the three records' segments
    h1 = matrix_error_spectrum(runs, ZERO, estimator="h1", segment_length=256)
    assert h1.records == 3 and h1.coherence.shape == (129, Q)


def test_h1_of_one_record_recovers_G_to_its_leakage_error():
    """Noise-free H1 with a wrong nominal model: ghat = G up to leakage.

    With no noise the only error of H1 is leakage of the Hann-windowed segments: at a mode
    a bias of order (window bandwidth / half-power band)^2 (1.5 / (L T) = 0.009 Hz at
    L = 8192 against the 0.032 Hz band of the 0.8 Hz mode: about 8 %), plus the random
    leakage of the responses that straddle a segment's edges, averaged over the segments
    (about 1 % away from the modes).  Both fall as record and segments grow together:
    four times longer must at least halve the error at the modes.
    """
    wrong = _wrong_nominal()
    fm, zm = np.array(modal.MODE_FREQUENCIES_HZ), np.array(modal.DAMPING_RATIOS)
    errors = []
    for N, L in ((16384, 2048), (65536, 8192)):
        rec = modal.generate(seed=1, samples=N, process_noise_std=0, measurement_noise_std=0)
        spec = matrix_error_spectrum(rec.data, wrong, segment_length=L)
        # Noise-free: only the lowest bins, where the Hann window's leakage dominates, fall
        # below the coherence floor (flagged and said).
        low = spec.low_coherence
        assert spec.estimator == "h1" and (spec.valid | low).all()
        assert np.flatnonzero(low).max(initial=-1) < 3
        assert all("coherence" in w for w in spec.warnings)
        assert spec.condition.max() < 10  # independent white forces
        f = spec.frequency_hz
        G = SYS.frequency_response(f)
        np.testing.assert_allclose(spec.g0, wrong.frequency_response(f))
        err = (np.abs(spec.g_hat - G) / np.abs(G).max(axis=0)).max(axis=(1, 2))
        near = np.any(np.abs(f[:, None] - fm) < 3 * 2 * zm * fm, axis=1)
        errors.append(err[near].max())
    assert err[~near].max() < 0.02 and errors[1] < 0.15
    assert errors[1] < 0.5 * errors[0]
    assert np.nanmin(spec.coherence[~near & (f > 0.3)]) > 0.99


def test_ill_conditioned_frequencies_are_flagged_not_divided():
    # u2 = u1 + a component only between 5 and 10 Hz: S_uu is singular outside that band.
    N = 8192
    rng = np.random.default_rng(0)
    u1 = rng.standard_normal(N)
    W = np.fft.rfft(rng.standard_normal(N))
    f = np.fft.rfftfreq(N, SYS.dt)
    W[(f < 5) | (f > 10)] = 0
    u = np.column_stack([u1, u1 + np.fft.irfft(W, N)])
    y = simulate(SYS.A, SYS.B, SYS.C, SYS.D, u)
    data = IOData(u=u, y=y, dt=SYS.dt, input_names=("f1", "f2"))
    spec = matrix_error_spectrum(data, ZERO, segment_length=512)
    band = (spec.frequency_hz > 5.5) & (spec.frequency_hz < 9.5)
    f = spec.frequency_hz
    outside = ((f > 0.5) & (f < 3.5)) | (f > 12)  # Hann leakage blurs the band edges
    assert spec.valid[band].all() and spec.ill_conditioned[outside].all()
    assert np.all(spec.g_e[~spec.valid] == 0) and np.all(np.isfinite(spec.g_e))
    assert any("ill-conditioned input matrix" in w for w in spec.warnings)
    assert np.all(np.isnan(spec.coherence[~spec.valid & ~spec.low_coherence]))


def test_summary_and_repr(siso):
    runs = modal.generate_per_shaker(seed=0, samples=512)
    spec = matrix_error_spectrum([r.data for r in runs], ZERO)
    assert repr(spec).startswith("<MatrixErrorSpectrum: model-error spectrum (dft) of 6 output")
    assert len(repr(spec)) < 200
    assert "2 record(s)" in spec.summary() and spec.nyquist_hz == 25.0
    h1 = matrix_error_spectrum(modal.generate(seed=0, samples=1024).data, ZERO)
    assert "median multiple coherence per output: a1" in h1.summary()


# ------------------------------------------------------------------------- bad input
@pytest.fixture(scope="module")
def two_by_six():
    rec = modal.generate(seed=0, samples=512)
    return rec.data


def _data(u, y=None, names=None, dt=SYS.dt):
    u = np.asarray(u, float)
    if y is None:
        y = simulate(SYS.A, SYS.B[:, : u.shape[1]], SYS.C, SYS.D[:, : u.shape[1]], u)
    return IOData(u=u, y=y, dt=dt, input_names=names or ())


def test_bad_input_messages(two_by_six):
    d = two_by_six
    u1 = np.random.default_rng(1).standard_normal(512)
    y = d.y
    cases = [
        (lambda: matrix_error_spectrum([], ZERO), "no records given"),
        (lambda: matrix_error_spectrum([d, "x"], ZERO), "record 2 is a str, not an IOData"),
        (
            lambda: matrix_error_spectrum(_data(np.column_stack([u1, u1]), y), ZERO),
            "inputs 'u1' and 'u2' are identical \\(a repeated channel\\)",
        ),
        (
            lambda: matrix_error_spectrum(_data(np.column_stack([u1, 2 * u1]), y), ZERO),
            "more inputs than independent excitations; record one experiment per shaker",
        ),
        (
            lambda: matrix_error_spectrum(_data(np.column_stack([u1, 3.0 + 1e-11 * u1]), y), ZERO),
            "input 'u2' is constant up to rounding",
        ),
        (
            lambda: matrix_error_spectrum(
                [
                    d,
                    IOData(
                        u=d.u[:400],
                        y=d.y[:400],
                        dt=d.dt,
                        input_names=d.input_names,
                        output_names=d.output_names,
                    ),
                ],
                ZERO,
            ),
            "record 2 has 400 samples, record 1 512: cut the records to a common length",
        ),
        (
            lambda: matrix_error_spectrum(
                [
                    d,
                    IOData(
                        u=d.u,
                        y=d.y,
                        dt=0.01,
                        input_names=d.input_names,
                        output_names=d.output_names,
                    ),
                ],
                ZERO,
            ),
            "record 2 is sampled at dt = 0.01 s, record 1 at 0.02 s",
        ),
        (
            lambda: matrix_error_spectrum([d, _data(d.u, d.y, names=("x", "f2"))], ZERO),
            "give every record the same inputs and outputs",
        ),
        (
            lambda: matrix_error_spectrum(d, ZERO, estimator="dft"),
            "estimator 'dft' needs at least as many records as inputs \\(1 record\\(s\\), 2",
        ),
        (
            lambda: matrix_error_spectrum([d, d], ZERO),
            "not independently excited: the matrix of the records' input DFTs is singular",
        ),
        (
            lambda: matrix_error_spectrum(d, _nominal([[0.5]], [[1.0]], [[1.0]], [[0.0]])),
            "the nominal model has 1 output\\(s\\) x 1 input\\(s\\), the records 6 x 2",
        ),
        (lambda: matrix_error_spectrum(d, ZERO, estimator="fft"), "unknown estimator 'fft'"),
        (
            lambda: matrix_error_spectrum(d, ZERO, condition_limit=0.5),
            "condition limit 0.5 must be a finite number above 1",
        ),
        (
            lambda: matrix_error_spectrum(d, ZERO, segment_length=4),
            "segment length 4 must be between 8",
        ),
        (
            lambda: matrix_error_spectrum(d, ZERO, segment_length=512),
            "gives 1 Welch segment\\(s\\), fewer than the 2 inputs",
        ),
    ]
    for call, match in cases:
        with pytest.raises(InputError, match=match) as info:
            call()
        assert "\n" not in str(info.value)
    unstable = _nominal(np.diag([1.2] + [0.5] * 9), SYS.B, SYS.C, SYS.D)
    with pytest.raises(InputError, match="the nominal model is unstable"):
        matrix_error_spectrum(modal.generate(seed=0, samples=8192).data, unstable)
    circle = _nominal(np.diag([1.0] + [0.5] * 9), SYS.B, SYS.C, SYS.D)
    with pytest.raises(InputError, match="pole on the unit circle"):
        matrix_error_spectrum(d, circle)


def test_h1_leaves_out_frequencies_of_low_coherence():
    # Output noise far above the response at some frequencies: their median multiple
    # coherence falls below the floor, and they are flagged instead of fitted.
    from intervalsysid.spectrum import DEFAULT_COHERENCE_FLOOR

    rec = modal.generate(seed=3, samples=4096).data
    nominal = identify_nominal(rec, 10)
    # Strong sensor noise between 6.5 and 8 Hz only (between the modes at 5.6 and 8.7 Hz).
    rng = np.random.default_rng(0)
    spectrum = rng.standard_normal((2049, 6)) + 1j * rng.standard_normal((2049, 6))
    fk = np.fft.rfftfreq(4096, rec.dt)
    spectrum[(fk < 6.5) | (fk > 8.0)] = 0.0
    noise = np.fft.irfft(spectrum, n=4096, axis=0)
    noise *= 50 * np.std(rec.y) / np.std(noise)
    rec = IOData(
        u=rec.u,
        y=rec.y + noise,
        dt=rec.dt,
        input_names=rec.input_names,
        output_names=rec.output_names,
    )
    spec = matrix_error_spectrum(rec, nominal)
    low = spec.low_coherence
    assert low is not None and low.any() and not (low & spec.valid).any()
    assert np.all((spec.frequency_hz[low] > 6.4) & (spec.frequency_hz[low] < 8.1))
    assert np.all(np.median(spec.coherence[low], axis=1) < DEFAULT_COHERENCE_FLOOR)
    assert np.all(np.median(spec.coherence[spec.valid], axis=1) >= DEFAULT_COHERENCE_FLOOR)
    assert np.all(spec.g_e[low] == 0)
    assert any("median multiple coherence" in w for w in spec.warnings)
