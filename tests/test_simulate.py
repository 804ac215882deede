import numpy as np
import pytest
from scipy import signal

from intervalsysid.simulate import decay_samples, free_response, markov_parameters, simulate


def _random_system(rng, n, r, q, radius=0.95):
    A = rng.standard_normal((n, n))
    A *= radius / max(abs(np.linalg.eigvals(A)))
    return A, rng.standard_normal((n, r)), rng.standard_normal((q, n)), rng.standard_normal((q, r))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_simulate_matches_dlsim(seed):
    rng = np.random.default_rng(seed)
    A, B, C, D = _random_system(rng, 5, 2, 3)
    u = rng.standard_normal((300, 2))
    x0 = rng.standard_normal(5)
    _, ref, _ = signal.dlsim((A, B, C, D, 1.0), u, x0=x0)
    np.testing.assert_allclose(simulate(A, B, C, D, u, x0=x0), ref, rtol=1e-10, atol=1e-10)


def test_process_noise_enters_the_state_update():
    rng = np.random.default_rng(3)
    A, B, C, D = _random_system(rng, 4, 1, 1)
    u = rng.standard_normal((200, 1))
    w = rng.standard_normal((200, 4))
    # w as a second input with the identity as input matrix
    _, ref, _ = signal.dlsim(
        (A, np.hstack([B, np.eye(4)]), C, np.hstack([D, np.zeros((1, 4))]), 1.0), np.hstack([u, w])
    )
    np.testing.assert_allclose(
        simulate(A, B, C, D, u, process_noise=w), ref, rtol=1e-10, atol=1e-10
    )


def test_defective_matrix_uses_the_exact_recursion():
    A = np.array([[0.9, 1.0], [0.0, 0.9]])  # a Jordan block: no eigenvector basis
    B = np.array([[0.0], [1.0]])
    C = np.array([[1.0, 0.0]])
    D = np.zeros((1, 1))
    u = np.zeros((6, 1))
    u[0] = 1.0
    y = simulate(A, B, C, D, u)[:, 0]
    # pulse response of 1/(z-0.9)^2: y(k) = (k-1) 0.9^(k-2) for k >= 2
    expected = [0.0, 0.0] + [(k - 1) * 0.9 ** (k - 2) for k in range(2, 6)]
    np.testing.assert_allclose(y, expected, rtol=1e-12, atol=1e-15)


def test_markov_parameters_are_the_pulse_response():
    rng = np.random.default_rng(4)
    A, B, C, D = _random_system(rng, 3, 2, 2)
    Y = markov_parameters(A, B, C, D, 5)
    u = np.zeros((6, 2))
    u[0, 1] = 1.0
    y = simulate(A, B, C, D, u)
    np.testing.assert_allclose(Y[:, :, 1], y, rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("defective", [False, True])
def test_free_response_is_the_zero_input_simulation_of_each_unit_state(defective):
    if defective:
        A = np.array([[0.9, 1.0, 0.0], [0.0, 0.9, 0.0], [0.0, 0.0, -0.5]])
    else:
        A = 0.99 * np.array(
            [[np.cos(0.3), np.sin(0.3), 0.0], [-np.sin(0.3), np.cos(0.3), 0.0], [0, 0, -0.5]]
        )
    C = np.array([[1.0, 2.0, -1.0], [0.5, -1.0, 0.3]])
    F = free_response(A, C, 400)
    assert F.shape == (400, 2, 3)
    for i in range(3):
        ref = simulate(A, np.zeros((3, 1)), C, np.zeros((2, 1)), np.zeros(400), x0=np.eye(3)[i])
        np.testing.assert_allclose(F[:, :, i], ref, rtol=0, atol=1e-12)


def test_free_response_flushes_decayed_values_to_zero_not_subnormals():
    # A fast-decaying mode over a long record: no subnormal numbers (they are slow).
    F = free_response([[0.5]], [[1.0]], 5000)[:, 0, 0]
    tiny = F[(F != 0) & (np.abs(F) < np.finfo(float).tiny)]
    assert tiny.size == 0
    assert F[0] == 1.0 and F[-1] == 0.0
    np.testing.assert_allclose(F[:30], 0.5 ** np.arange(30), rtol=1e-13)


@pytest.mark.parametrize("radius", [0.5, 0.9, 0.999])
def test_decay_samples_bounds_the_rows_where_a_free_response_is_not_zero(radius):
    rng = np.random.default_rng(5)
    A, _, C, _ = _random_system(rng, 6, 1, 2, radius=radius)
    N = 700_000 if radius > 0.99 else 20_000
    K = decay_samples(A, N)
    F = free_response(A, C, N)
    assert 0 < K < N
    assert np.all(F[K:] == 0.0)  # exact zeros: a least squares over them may stop at K
    assert np.any(F[K - 3 :] != 0.0)  # and the bound is tight, to its spare rows
    assert decay_samples(A / radius * 1.001, N) == N  # a growing mode never decays
