import numpy as np
import pytest

from intervalsysid.errors import InputError
from intervalsysid.identify.okid import (
    _BLOCK_ROWS,
    GRAM_CONDITION_LIMIT,
    _gram_factor,
    default_observer_order,
    okid,
    system_markov,
)
from intervalsysid.simulate import markov_parameters, simulate


def _mimo_system():
    # Two lightly damped modes, 2 inputs x 2 outputs.
    blocks = []
    for r, th in ((0.97, 0.3), (0.9, 1.2)):
        blocks.append(r * np.array([[np.cos(th), np.sin(th)], [-np.sin(th), np.cos(th)]]))
    A = np.zeros((4, 4))
    A[:2, :2], A[2:, 2:] = blocks
    B = np.array([[1.0, 0.2], [0.0, 0.5], [0.3, 1.0], [0.7, -0.4]])
    C = np.array([[1.0, 0.0, 0.5, 0.1], [0.2, -0.3, 0.0, 1.0]])
    D = np.array([[0.1, 0.0], [0.0, -0.2]])
    return A, B, C, D


def test_noise_free_mimo_markov_parameters_are_exact():
    A, B, C, D = _mimo_system()
    rng = np.random.default_rng(0)
    u = rng.standard_normal((1500, 2))
    y = simulate(A, B, C, D, u)
    res = okid(u, y, observer_order=6)
    np.testing.assert_allclose(res.markov(30), markov_parameters(A, B, C, D, 30), rtol=0, atol=1e-9)


def test_strictly_proper_fit_imposes_zero_feedthrough():
    A, B, C, _ = _mimo_system()
    D = np.zeros((2, 2))
    rng = np.random.default_rng(1)
    u = rng.standard_normal((800, 2))
    y = simulate(A, B, C, D, u)
    res = okid(u, y, observer_order=4, feedthrough=False)
    assert not res.feedthrough and res.d_std is None
    np.testing.assert_array_equal(res.D, 0.0)
    np.testing.assert_allclose(res.markov(10), markov_parameters(A, B, C, D, 10), atol=1e-9)


def test_blockwise_qr_equals_one_least_squares_over_the_whole_record():
    # More rows than one block: the streamed QR must give the plain lstsq answer.
    rng = np.random.default_rng(2)
    N = _BLOCK_ROWS + 5000
    u = rng.standard_normal((N, 1))
    A, B, C, D = _mimo_system()
    y = simulate(A, B[:, :1], C[:1], D[:1, :1], u) + 0.05 * rng.standard_normal((N, 1))
    p = 3
    res = okid(u, y, observer_order=p)
    rows = []
    for i in range(1, p + 1):
        rows += [u[p - i : N - i, 0], y[p - i : N - i, 0]]
    Phi = np.column_stack([*rows, u[p:, 0]])
    theta, *_ = np.linalg.lstsq(Phi, y[p:, 0], rcond=None)
    got = np.concatenate([res.observer_markov[1:, 0, :].ravel(), res.D.ravel()])
    np.testing.assert_allclose(got, theta, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("scale", [1e-9, 1e9])
def test_markov_parameters_scale_with_the_data(scale):
    rng = np.random.default_rng(3)
    A, B, C, D = _mimo_system()
    u = rng.standard_normal((600, 1))
    y = simulate(A, B[:, :1], C[:1], D[:1, :1], u) + 0.01 * rng.standard_normal((600, 1))
    base = okid(u, y, 5).markov(20)
    scaled = okid(u, scale * y, 5).markov(20)
    np.testing.assert_allclose(scaled, scale * base, rtol=1e-9, atol=0)
    in_scaled = okid(scale * u, y, 5).markov(20)
    np.testing.assert_allclose(in_scaled, base / scale, rtol=1e-9, atol=0)


def test_recursion_on_a_known_observer():
    # y(k) = 0.5 y(k-1) + 2 u(k-1) + 0.1 u(k): Y_0 = 0.1, Y_k = 2 * 0.5^(k-1) + 0.1 * 0.5^k
    ybar = np.array([[[0.1, 0.0]], [[2.0, 0.5]]])
    Y = system_markov(ybar, 4)[:, 0, 0]
    expected = [0.1] + [2 * 0.5 ** (k - 1) + 0.1 * 0.5**k for k in range(1, 5)]
    np.testing.assert_allclose(Y, expected, rtol=1e-14)


def test_too_short_a_record_is_refused_with_the_fix():
    rng = np.random.default_rng(4)
    with pytest.raises(InputError, match="too few for observer order 20"):
        okid(rng.standard_normal((50, 1)), rng.standard_normal((50, 1)), 20)
    with pytest.raises(InputError, match="at least 1"):
        okid(rng.standard_normal((50, 1)), rng.standard_normal((50, 1)), 0)


def test_default_observer_order_is_capped_by_the_record():
    assert default_observer_order(6, 1, 2000) == 24
    assert default_observer_order(2, 1, 2000) == 10
    # a short record keeps the least squares ten times overdetermined
    p = default_observer_order(6, 1, 300)
    assert 300 - p >= 10 * (1 + 2 * p)


def _noisy_mimo_record(N: int, seed: int, noise: float = 0.05):
    A, B, C, D = _mimo_system()
    rng = np.random.default_rng(seed)
    u = rng.standard_normal((N, 2))
    return u, simulate(A, B, C, D, u) + noise * rng.standard_normal((N, 2))


@pytest.mark.parametrize("feedthrough", [True, False])
def test_gram_solver_gives_the_qr_estimate(feedthrough):
    # Well-conditioned noisy MIMO data, longer than one QR block: the Gram path is used
    # (condition below the limit) and must reproduce every output of the QR path.
    u, y = _noisy_mimo_record(_BLOCK_ROWS + 3000, seed=3)
    qr = okid(u, y, observer_order=4, feedthrough=feedthrough)
    gram = okid(u, y, observer_order=4, feedthrough=feedthrough, solver="gram")
    assert qr.condition < GRAM_CONDITION_LIMIT
    scale = np.abs(qr.observer_markov).max()
    np.testing.assert_allclose(gram.observer_markov, qr.observer_markov, rtol=0, atol=1e-9 * scale)
    np.testing.assert_allclose(gram.residual_rms, qr.residual_rms, rtol=1e-9)
    np.testing.assert_allclose(gram.condition, qr.condition, rtol=1e-6)
    assert gram.rank == qr.rank
    if feedthrough:
        np.testing.assert_allclose(gram.d_std, qr.d_std, rtol=1e-7)


def test_gram_matrix_equals_the_regression_products():
    # The diagonal recursion against the Gram matrix of the explicit regression.
    u, y = _noisy_mimo_record(300, seed=4)
    p = 5
    v = np.hstack([u, y])
    cols = [v[p - i : 300 - i, c] for i in range(1, p + 1) for c in range(4)]
    cols += [v[p:, c] for c in range(4)]
    W = np.column_stack(cols)
    R = _gram_factor(v, p)
    np.testing.assert_allclose(R.T @ R, W.T @ W, rtol=1e-12, atol=1e-10)


def test_gram_solver_falls_back_to_qr_on_noise_free_data():
    # Noise-free data leave the observer free: the regression is rank deficient, the
    # Gram path must not be used, and the result is the QR's bit for bit.
    A, B, C, D = _mimo_system()
    u = np.random.default_rng(0).standard_normal((1500, 2))
    y = simulate(A, B, C, D, u)
    qr = okid(u, y, observer_order=6)
    gram = okid(u, y, observer_order=6, solver="gram")
    np.testing.assert_array_equal(gram.observer_markov, qr.observer_markov)
    assert gram.condition == qr.condition > GRAM_CONDITION_LIMIT


def test_unknown_solver_is_refused():
    u, y = _noisy_mimo_record(200, seed=5)
    with pytest.raises(InputError, match="unknown OKID solver"):
        okid(u, y, observer_order=2, solver="normal")
