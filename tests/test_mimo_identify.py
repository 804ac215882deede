"""Identification with several inputs and outputs: the DaISy records, OKID's stable part,
the output-error input matrices and the unchanged single-channel default (docs/mimo.md)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.io as sio
from threadpoolctl import threadpool_limits

from intervalsysid.data import IOData
from intervalsysid.examples import flexible_structure_path, minimast
from intervalsysid.identify.nominal import identify_nominal
from intervalsysid.identify.okid import causal_system_markov, okid, system_markov
from intervalsysid.identify.outputerror import output_error_input_matrices
from intervalsysid.simulate import free_response, markov_parameters, simulate

DT_FLEXIBLE = 1 / 1024


@pytest.fixture(scope="module", autouse=True)
def _one_blas_thread():
    """One BLAS thread, as the command line runs (cli.py): on a busy 2-core machine two
    contending OpenBLAS threads made this module 35 times slower (51 s against 1.5 s)."""
    with threadpool_limits(1):
        yield


@pytest.fixture(scope="module")
def flexible() -> np.ndarray:
    """The DaISy flexible structure: columns 0-1 shaker forces, 2-29 accelerometers."""
    return sio.loadmat(flexible_structure_path())["flexible_structure_dat"]


def _cross_validated_fit(model, u: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Fit per channel on ``(u, y)`` from a least-squares initial state (channels weighted
    by the inverse of their RMS), as benchmarks/bench_mimo.py computes it."""
    yhat0 = simulate(model.A, model.B, model.C, model.D, u)
    F = free_response(model.A, model.C, y.shape[0])
    w = 1.0 / np.sqrt(np.mean(y**2, axis=0))
    x0 = np.linalg.lstsq(
        (F * w[None, :, None]).reshape(-1, model.order), ((y - yhat0) * w).ravel(), rcond=None
    )[0]
    yhat = yhat0 + F @ x0
    return 100 * (1 - np.linalg.norm(y - yhat, axis=0) / np.linalg.norm(y - y.mean(0), axis=0))


def test_flexible_structure_2x4_cross_validates(flexible):
    u, y = flexible[:, :2], flexible[:, 2:6]
    n_id = int(0.7 * len(u))
    model = identify_nominal(IOData(u[:n_id], y[:n_id], DT_FLEXIBLE), 20)
    assert model.input_matrices == "output-error"
    assert model.stable
    fit = _cross_validated_fit(model, u[n_id:], y[n_id:])
    assert fit.shape == (4,)
    assert np.all(fit >= 70.0), fit


def test_flexible_structure_2x28_hankel_singular_values_do_not_collapse(flexible):
    # The plain Markov recursion of this ARX model (roots up to about 3 in modulus) grew
    # without bound, and ERA then saw one singular value above rounding level.
    order = 20
    n_id = int(0.7 * len(flexible))
    data = IOData(flexible[:n_id, :2], flexible[:n_id, 2:30], DT_FLEXIBLE)
    # Observer order 10 (the former default here; the default is now 19 on this record and
    # gives the same picture, 3 times slower: the ARX model has p q = 532 states) and ERA's
    # B (the singular values do not depend on how B is chosen) keep the test fast.
    model = identify_nominal(data, order, observer_order=10, input_matrices="era")
    assert model.okid.arx_radius > 2.5  # about 3.0: the case the stable part is for
    s = model.hankel_singular_values
    assert np.all(np.isfinite(s))
    assert np.sum(s > 1e-10 * s[0]) >= order
    assert model.stable


def test_causal_markov_equals_recursion_on_a_stable_arx_model():
    data = minimast.generate(seed=0).data
    fit = okid(data.u, data.y, 24)
    assert fit.arx_radius < 1.0
    ref = system_markov(fit.observer_markov, 200)
    got = causal_system_markov(fit.observer_markov, 200)
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-9 * np.abs(ref).max())
    np.testing.assert_array_equal(fit.markov(200), ref)  # the recursion is what markov() uses


def test_causal_markov_keeps_the_stable_part_exactly():
    # y(k) = 2 y(k-1) - 0.75 y(k-2) + u(k-2): 1 / ((z - 0.5)(z - 1.5)) = 1/(z - 1.5) - 1/(z - 0.5),
    # whose stable part -1/(z - 0.5) has the impulse response -0.5^(k-1).
    obs = np.zeros((3, 1, 2))
    obs[1, 0] = [0.0, 2.0]
    obs[2, 0] = [1.0, -0.75]
    k = np.arange(1, 81)
    got = causal_system_markov(obs, 80)[:, 0, 0]
    assert got[0] == 0.0
    np.testing.assert_allclose(got[1:], -(0.5 ** (k - 1)), rtol=1e-10, atol=1e-14)
    rec = system_markov(obs, 80)[:, 0, 0]
    assert abs(rec[-1]) > 1e12  # the recursion follows the root at 1.5


def test_causal_markov_stays_bounded_where_the_recursion_explodes(flexible):
    u, y = flexible[:, :2], flexible[:, 2:6]
    fit = okid(u, y, 20)
    assert fit.arx_radius > 1.1  # measured 1.23 on the whole record
    count = 400
    rec = system_markov(fit.observer_markov, count)
    causal = causal_system_markov(fit.observer_markov, count)
    early = np.abs(causal[1:100]).max()
    assert np.abs(rec[-100:]).max() > 1e10 * early  # the recursion blows up
    assert np.all(np.isfinite(causal))
    assert np.abs(causal[-100:]).max() < early  # the stable part decays
    np.testing.assert_array_equal(fit.markov(count), causal)


def _random_stable_system(rng, n=6, r=2, q=3):
    A = np.zeros((n, n))
    for i in range(0, n, 2):
        rho, th = rng.uniform(0.7, 0.95), rng.uniform(0.2, 2.8)
        A[i : i + 2, i : i + 2] = rho * np.array(
            [[np.cos(th), np.sin(th)], [-np.sin(th), np.cos(th)]]
        )
    T = np.eye(n) + 0.3 * rng.standard_normal((n, n))
    A = T @ A @ np.linalg.inv(T)
    B = rng.standard_normal((n, r))
    C = rng.standard_normal((q, n))
    D = rng.standard_normal((q, r))
    return A, B, C, D


def test_output_error_recovers_b_and_d_on_noise_free_mimo_data():
    rng = np.random.default_rng(1)
    A, B, C, D = _random_stable_system(rng)
    u = rng.standard_normal((1200, 2))
    x0 = rng.standard_normal(A.shape[0])
    y = simulate(A, B, C, D, u, x0=x0)
    Bh, Dh, x0h = output_error_input_matrices(A, C, u, y)
    np.testing.assert_allclose(Bh, B, rtol=0, atol=1e-9)
    np.testing.assert_allclose(Dh, D, rtol=0, atol=1e-9)
    np.testing.assert_allclose(x0h, x0, rtol=0, atol=1e-9)


def test_identified_mimo_model_is_exact_on_noise_free_data():
    # Through ERA's basis: the identified (A, C) differ from the true ones by a similarity,
    # so compare the Markov parameters, which the output-error B, D must reproduce.
    rng = np.random.default_rng(2)
    A, B, C, D = _random_stable_system(rng)
    u = rng.standard_normal((1500, 2))
    y = simulate(A, B, C, D, u)
    model = identify_nominal(IOData(u, y, 1.0), A.shape[0])
    assert model.input_matrices == "output-error"
    ref = markov_parameters(A, B, C, D, 60)
    got = markov_parameters(model.A, model.B, model.C, model.D, 60)
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-7 * np.abs(ref).max())


def test_siso_default_is_era_input_matrices():
    data = minimast.generate(seed=0).data
    auto = identify_nominal(data, 6)
    era = identify_nominal(data, 6, input_matrices="era")
    assert auto.input_matrices == era.input_matrices == "era"
    for name in ("A", "B", "C", "D", "num", "den"):
        np.testing.assert_array_equal(getattr(auto, name), getattr(era, name))
