"""Simulation of discrete state-space models, fast and exact for long records.

``scipy.signal.dlsim`` steps the state in a Python loop, which takes seconds at a million
samples.  A diagonalisable ``A`` decouples into first-order modes, each of which is a
one-pole recursive filter that ``scipy.signal.lfilter`` runs in C; that is what
:func:`simulate` does, falling back to the plain state recursion only when the
eigenvectors are too badly conditioned for the modal split to be trusted.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import signal

__all__ = ["decay_samples", "free_response", "input_regressors", "markov_parameters", "simulate"]

# Above this eigenvector condition number the modal split loses more digits than the
# state recursion does, so the plain loop is used instead.
_MODAL_CONDITION_LIMIT = 1e8

# Free responses below this are set to zero: a decaying response would otherwise sink into
# subnormal numbers, on which every operation is about a hundred times slower.
_NEGLIGIBLE = 1e-250
_CHUNK = 1 << 16


def simulate(
    A: ArrayLike,
    B: ArrayLike,
    C: ArrayLike,
    D: ArrayLike,
    u: ArrayLike,
    x0: ArrayLike | None = None,
    process_noise: ArrayLike | None = None,
) -> NDArray[np.float64]:
    """Output of ``x(k+1) = A x(k) + B u(k) + w(k)``, ``y(k) = C x(k) + D u(k)``.

    Parameters
    ----------
    A, B, C, D : array_like
        Real state-space matrices, shapes ``(n, n)``, ``(n, r)``, ``(q, n)``, ``(q, r)``.
    u : array_like
        Input, shape ``(N, r)`` (or ``(N,)`` for one input).
    x0 : array_like, optional
        Initial state (zero by default, as in the paper's Eq. 8).
    process_noise : array_like, optional
        ``w(k)``, shape ``(N, n)``, added to the state update.

    Returns
    -------
    ndarray
        Output, shape ``(N, q)``.

    Examples
    --------
    >>> import numpy as np
    >>> y = simulate([[0.5]], [[1.0]], [[1.0]], [[0.0]], np.array([1.0, 0.0, 0.0, 0.0]))
    >>> y[:, 0].tolist()
    [0.0, 1.0, 0.5, 0.25]
    """
    A = np.atleast_2d(np.asarray(A, dtype=float))
    B = np.atleast_2d(np.asarray(B, dtype=float))
    C = np.atleast_2d(np.asarray(C, dtype=float))
    D = np.atleast_2d(np.asarray(D, dtype=float))
    u = np.asarray(u, dtype=float)
    if u.ndim == 1:
        u = u[:, None]
    n = A.shape[0]
    # Process noise is a second input with the identity as its input matrix.
    if process_noise is not None:
        w = np.asarray(process_noise, dtype=float).reshape(u.shape[0], n)
        drive = u @ B.T + w
    else:
        drive = u @ B.T
    y = u @ D.T
    if n == 0:
        return y
    x0v = np.zeros(n) if x0 is None else np.asarray(x0, dtype=float).reshape(n)

    lam, V = np.linalg.eig(A)
    if np.linalg.cond(V) < _MODAL_CONDITION_LIMIT:
        Vinv = np.linalg.inv(V)
        keep, weight = _one_of_each_pair(lam)
        modal_drive = drive @ Vinv[keep].T  # (N, modes kept) complex
        xi0 = Vinv[keep] @ x0v
        xi = np.empty_like(modal_drive)
        for col, i in enumerate(keep):
            # xi(k+1) = lam xi(k) + e(k) is the filter z^-1 / (1 - lam z^-1); its state
            # in transposed direct form is xi(0).
            xi[:, col], _ = signal.lfilter(
                [0.0, 1.0], [1.0, -lam[i]], modal_drive[:, col], zi=np.array([xi0[col]])
            )
        return y + np.real(xi @ ((C @ V[:, keep]) * weight).T)

    # Defective or nearly defective A: the state recursion, in Python but exact.
    x = x0v.copy()
    out = np.empty((u.shape[0], C.shape[0]))
    for k in range(u.shape[0]):
        out[k] = C @ x
        x = A @ x + drive[k]
    return y + out


def _one_of_each_pair(lam: NDArray[np.complex128]) -> tuple[NDArray[np.intp], NDArray[np.float64]]:
    """The modes to simulate and their weights: one of each complex-conjugate pair, twice.

    A real system's modal states come in conjugate pairs, whose sum is twice the real part
    of one of them: half the filters and half the complex products (a million-sample
    response of six modes in half the time).  A mode whose conjugate is not among the
    eigenvalues (a real one, or an unpaired one from rounding) is kept with weight one.

    Examples
    --------
    >>> keep, w = _one_of_each_pair(np.array([0.5 + 0.5j, 0.5 - 0.5j, 0.9 + 0j]))
    >>> keep.tolist(), w.tolist()
    ([0, 2], [2.0, 1.0])
    """
    keep: list[int] = []
    weight: list[float] = []
    used = np.zeros(lam.size, dtype=bool)
    for i in range(lam.size):
        if used[i]:
            continue
        used[i] = True
        if lam[i].imag != 0.0:
            partner = [
                j for j in range(i + 1, lam.size) if not used[j] and lam[j] == np.conj(lam[i])
            ]
            if partner:
                used[partner[0]] = True
                keep.append(i)
                weight.append(2.0)
                continue
        keep.append(i)
        weight.append(1.0)
    return np.array(keep, dtype=np.intp), np.array(weight)


def decay_samples(A: ArrayLike, samples: int) -> int:
    """How many leading samples of :func:`free_response` can be non-zero (at most ``samples``).

    The free response's powers ``lam^k`` are flushed to zero below ``1e-250``: a stable
    mode of radius ``|lam|`` is zero from ``k = log(1e-250) / log|lam|`` on (575 000 samples
    at ``|lam| = 0.999``), so a least squares over the free responses of a long record needs
    only the rows before that.

    Examples
    --------
    >>> decay_samples([[0.5]], 10_000)
    832
    >>> decay_samples([[1.0]], 10_000)
    10000
    """
    A = np.atleast_2d(np.asarray(A, dtype=float))
    N = int(samples)
    if A.shape[0] == 0:
        return N  # no state: nothing decays, and the (empty) regressors keep their rows
    lam, V = np.linalg.eig(A)
    if not np.linalg.cond(V) < _MODAL_CONDITION_LIMIT:
        return N
    mag = np.abs(lam)
    if np.any(mag >= 1.0):
        return N
    with np.errstate(divide="ignore"):
        log_mag = np.log(mag)
    # The same test as free_response's (k log|lam| < log(1e-250) is flushed), with a row
    # to spare for the rounding of the product there: a zero row changes no least squares.
    last = np.where(np.isfinite(log_mag), np.floor(np.log(_NEGLIGIBLE) / log_mag), 0.0)
    return int(min(N, np.max(last) + 2))


def free_response(A: ArrayLike, C: ArrayLike, samples: int) -> NDArray[np.float64]:
    """The free responses ``C A^k`` of the unit initial states, shape ``(samples, q, n)``.

    ``y(k) = C A^k x0`` is ``free_response(A, C, N) @ x0``: the regressors of an initial
    state.  Computed from the modes' powers (vectorised), values below ``1e-250`` of the
    largest flushed to zero.

    Examples
    --------
    >>> np.round(free_response([[0.5]], [[2.0]], 4)[:, 0, 0], 12).tolist()
    [2.0, 1.0, 0.5, 0.25]
    """
    A = np.atleast_2d(np.asarray(A, dtype=float))
    C = np.atleast_2d(np.asarray(C, dtype=float))
    n, q, N = A.shape[0], C.shape[0], int(samples)
    out = np.zeros((N, q, n))
    if n == 0 or N == 0:
        return out
    lam, V = np.linalg.eig(A)
    if np.linalg.cond(V) < _MODAL_CONDITION_LIMIT:
        # C A^k = (C V) diag(lam^k) V^-1; lam^k from its logarithm, so that a decayed power
        # is an exact zero rather than a subnormal.
        with np.errstate(divide="ignore"):
            log_mag = np.log(np.abs(lam))
        CV = C @ V
        Vinv = np.linalg.inv(V)
        for start in range(0, N, _CHUNK):  # chunks keep the complex temporaries small
            k = np.arange(start, min(start + _CHUNK, N))[:, None]
            with np.errstate(over="ignore", invalid="ignore"):
                mag = np.where(k * log_mag < np.log(_NEGLIGIBLE), 0.0, np.exp(k * log_mag))
                powers = mag * np.exp(1j * k * np.angle(lam))
                for j in range(q):
                    out[k[:, 0], j, :] = np.real((powers * CV[j]) @ Vinv)
        return out
    # Defective or nearly defective A: the powers one by one, stopping once they vanish.
    Ak = np.eye(n)
    for k in range(N):
        out[k] = C @ Ak
        Ak = A @ Ak
        if np.abs(Ak).max() < _NEGLIGIBLE:
            break
    return out


def input_regressors(
    A: ArrayLike, C: ArrayLike, u: ArrayLike, start: int = 0, stop: int | None = None
) -> NDArray[np.float64]:
    """Responses to the unit input matrices: ``y = sum_ij B_ij R[:, :, i, j]`` from zero state.

    ``R[k, :, i, j]`` is the output at sample ``k`` of ``x(k+1) = A x(k) + e_i u_j(k)``,
    ``y = C x``: the output is linear in ``B``, and these are its regressors (shape
    ``(stop - start, q, n, r)`` for the samples ``start .. stop - 1``).  Computed through the
    modes (one ``lfilter`` per mode and input) like :func:`simulate`.

    Examples
    --------
    >>> R = input_regressors([[0.5]], [[2.0]], np.array([1.0, 0.0, 0.0]))
    >>> R[:, 0, 0, 0].tolist()
    [0.0, 2.0, 1.0]
    """
    A = np.atleast_2d(np.asarray(A, dtype=float))
    C = np.atleast_2d(np.asarray(C, dtype=float))
    u = np.asarray(u, dtype=float)
    if u.ndim == 1:
        u = u[:, None]
    n, q, r = A.shape[0], C.shape[0], u.shape[1]
    stop = u.shape[0] if stop is None else int(stop)
    out = np.zeros((stop - start, q, n, r))
    if n == 0:
        return out
    lam, V = np.linalg.eig(A)
    if np.linalg.cond(V) < _MODAL_CONDITION_LIMIT:
        CV = C @ V
        Vinv = np.linalg.inv(V)
        for j in range(r):
            # w_l(k) = sum_{t<k} lam_l^(k-1-t) u_j(t): the modal state of a unit input.
            w = np.empty((stop, n), dtype=complex)
            for lnum in range(n):
                w[:, lnum] = signal.lfilter([0.0, 1.0], [1.0, -lam[lnum]], u[:stop, j])
            # R_j(k) = C V diag(w(k)) V^-1
            out[:, :, :, j] = np.real(np.einsum("ql,kl,li->kqi", CV, w[start:], Vinv))
        return out
    for j in range(r):
        Z = np.zeros((n, n))
        for k in range(stop):
            if k >= start:
                out[k - start, :, :, j] = C @ Z
            Z = A @ Z + np.eye(n) * u[k, j]
    return out


def markov_parameters(
    A: ArrayLike, B: ArrayLike, C: ArrayLike, D: ArrayLike, count: int
) -> NDArray[np.float64]:
    """The pulse response ``Y_0 = D``, ``Y_k = C A^(k-1) B``, shape ``(count + 1, q, r)``.

    Examples
    --------
    >>> markov_parameters([[0.5]], [[1.0]], [[2.0]], [[3.0]], 3)[:, 0, 0].tolist()
    [3.0, 2.0, 1.0, 0.5]
    """
    A = np.atleast_2d(np.asarray(A, dtype=float))
    B = np.atleast_2d(np.asarray(B, dtype=float))
    C = np.atleast_2d(np.asarray(C, dtype=float))
    D = np.atleast_2d(np.asarray(D, dtype=float))
    Y = np.empty((count + 1, C.shape[0], B.shape[1]))
    Y[0] = D
    AkB = B
    for k in range(1, count + 1):
        Y[k] = C @ AkB
        AkB = A @ AkB
    return Y
