"""Input matrices ``B`` and ``D`` by output-error least squares, given ``A`` and ``C``.

ERA reads ``B`` from the first block column of the Hankel matrix of the Markov parameters,
which on a noisy multi-channel record is where their error is largest: on the DaISy CD-player
arm (2 x 2, order 8) the ERA model's cross-validated fit is -460 % while its ``A`` and ``C``
are good.  With ``A`` and ``C`` fixed the simulated output is *linear* in ``B``, ``D`` and the
initial state ``x0``,

    y(k) = C A^k x0 + sum_ij B_ij R_ij(k) + D u(k),

so they follow from one linear least-squares problem over the whole record (the second step
of SRIM and of N4SID's "simulation" variant).  Each output channel is weighted by the
inverse of its RMS, so that every sensor counts alike, as the fit per channel does.  The
problem is reduced block by block by QR (memory of one block whatever the record length).
The same model then reproduces the record from zero state as well as the data allow: the
model-error spectrum (Eq. 8) is computed from zero state, and ``x0`` only keeps the start
of the record from biasing ``B``.  docs/method.md, section 1, and docs/mimo.md.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import scipy.linalg as sla
from numpy.typing import ArrayLike, NDArray

from ..simulate import free_response, input_regressors

__all__ = ["output_error_input_matrices"]

# Above this condition number of the column-scaled Gram matrix (the square of the
# regression's), the normal equations lose too many digits and the QR is used.
_GRAM_CONDITION_LIMIT = 1e10

# Samples per chunk of the state responses of the Gram path (n x n r doubles each).
_GRAM_CHUNK = 2048

# Samples per QR block: the regressors of one block are samples x q x (n r + q r + n).
_BLOCK_SAMPLES = 2048


def output_error_input_matrices(
    A: ArrayLike,
    C: ArrayLike,
    u: ArrayLike,
    y: ArrayLike,
    feedthrough: bool = True,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """``(B, D, x0)`` minimising the simulated output error of ``(A, B, C, D)`` from ``x0``.

    Parameters
    ----------
    A, C : array_like
        Fixed state and output matrices, shapes ``(n, n)`` and ``(q, n)``.
    u, y : array_like
        The record, shapes ``(N, r)`` and ``(N, q)``.
    feedthrough : bool
        Estimate ``D`` (otherwise ``D = 0``).

    Returns
    -------
    B : ndarray, shape (n, r)
    D : ndarray, shape (q, r)
    x0 : ndarray, shape (n,)

    Examples
    --------
    >>> from intervalsysid.simulate import simulate
    >>> A, C = np.array([[0.9, 0.2], [-0.2, 0.9]]), np.array([[1.0, 0.0]])
    >>> B, D = np.array([[1.0], [0.5]]), np.array([[0.3]])
    >>> u = np.random.default_rng(0).standard_normal((200, 1))
    >>> Bh, Dh, x0 = output_error_input_matrices(A, C, u, simulate(A, B, C, D, u))
    >>> bool(np.allclose(Bh, B) and np.allclose(Dh, D) and np.allclose(x0, 0))
    True
    """
    A = np.atleast_2d(np.asarray(A, dtype=float))
    C = np.atleast_2d(np.asarray(C, dtype=float))
    u = np.asarray(u, dtype=float)
    y = np.asarray(y, dtype=float)
    if u.ndim == 1:
        u = u[:, None]
    if y.ndim == 1:
        y = y[:, None]
    N, r = u.shape
    n, q = A.shape[0], C.shape[0]
    weight = 1.0 / np.maximum(np.sqrt(np.mean(y**2, axis=0)), np.finfo(float).tiny)
    su = np.maximum(np.sqrt(np.mean(u**2, axis=0)), np.finfo(float).tiny)
    n_theta = n * r + (q * r if feedthrough else 0) + n
    if q > n and n > 0:
        gram = _gram_solve(A, C, u / su, y, weight, feedthrough)
        if gram is not None:
            return _unpack(gram, n, q, r, su, feedthrough)
    R = np.zeros((0, n_theta + 1))
    free = free_response(A, C, N)  # (N, q, n)
    for start in range(0, N, _BLOCK_SAMPLES):
        stop = min(start + _BLOCK_SAMPLES, N)
        k = stop - start
        reg_b = input_regressors(A, C, u / su, start, stop)  # (k, q, n, r)
        cols = [reg_b.transpose(0, 1, 3, 2).reshape(k, q, r * n)]  # (j, i) order
        if feedthrough:
            # D_ij multiplies u_j at output i only.
            reg_d = np.zeros((k, q, q, r))
            reg_d[:, np.arange(q), np.arange(q), :] = (u[start:stop] / su)[:, None, :]
            cols.append(reg_d.reshape(k, q, q * r))
        cols.append(free[start:stop])
        block = np.concatenate(cols, axis=2) * weight[None, :, None]
        rhs = (y[start:stop] * weight)[:, :, None]
        stacked = np.concatenate([block, rhs], axis=2).reshape(k * q, n_theta + 1)
        R = sla.qr(np.vstack([R, stacked]), mode="r", check_finite=False)[0][: n_theta + 1]
    theta = np.linalg.lstsq(R[:n_theta, :n_theta], R[:n_theta, n_theta], rcond=None)[0]
    return _unpack(theta, n, q, r, su, feedthrough)


def _unpack(
    theta: NDArray[np.float64], n: int, q: int, r: int, su: NDArray[np.float64], feedthrough: bool
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    B = theta[: n * r].reshape(r, n).T / su[None, :]
    at = n * r
    if feedthrough:
        D = theta[at : at + q * r].reshape(q, r) / su[None, :]
        at += q * r
    else:
        D = np.zeros((q, r))
    x0 = theta[at : at + n]
    return B, D, x0


def _state_chunks(
    A: NDArray[np.float64], u: NDArray[np.float64], chunk: int = _GRAM_CHUNK
) -> Iterator[tuple[int, NDArray[np.float64], NDArray[np.float64]]]:
    """``(start, X, P)`` for consecutive chunks of samples: ``X[k] = [X_1 .. X_r](start + k)``
    (n x n r) with ``X_j(k) = sum_{t<k} A^(k-1-t) u_j(t)``, and ``P[k] = A^(start + k)``.

    By the state recursion, in real arithmetic (a defective ``A`` is fine), one chunk in
    memory at a time; powers below 1e-250 are flushed to zero (subnormals are slow).
    """
    N, r = u.shape
    n = A.shape[0]
    X = np.zeros((n, n * r))
    Pk = np.eye(n)
    eye_r = np.tile(np.eye(n), (1, r))  # [I .. I]
    decayed = False
    for start in range(0, N, chunk):
        stop = min(start + chunk, N)
        Xs = np.empty((stop - start, n, n * r))
        Ps = np.zeros((stop - start, n, n))
        for k in range(start, stop):
            Xs[k - start] = X
            X = A @ X + eye_r * np.repeat(u[k], n)[None, :]
            if not decayed:
                Ps[k - start] = Pk
                Pk = A @ Pk
                decayed = bool(np.abs(Pk).max() < 1e-250)
        yield start, Xs, Ps


def _gram_solve(
    A: NDArray[np.float64],
    C: NDArray[np.float64],
    u: NDArray[np.float64],
    y: NDArray[np.float64],
    weight: NDArray[np.float64],
    feedthrough: bool,
) -> NDArray[np.float64] | None:
    """The same least squares from its Gram matrix, built through the states.

    With more outputs than states the regression's rows (samples x outputs) are many and
    its columns few: ``sum_k X(k)^T C^T W^2 C X(k)`` and its relatives need only products of
    ``n``-vectors, whatever ``q`` is.  Solved with column scaling; None (the caller then
    uses the QR) if the scaled Gram matrix is too ill-conditioned.
    """
    r = u.shape[1]
    n, q = A.shape[0], C.shape[0]
    W2 = weight**2
    Cw = C.T @ (W2[:, None] * C)  # (n, n)
    CtW2 = C.T * W2[None, :]  # (n, q)
    nb, nd = n * r, (q * r if feedthrough else 0)
    nt = nb + nd + n
    xs = slice(nb + nd, nt)
    G = np.zeros((nt, nt))
    b = np.zeros(nt)
    for start, X, Ak in _state_chunks(A, u):
        k = X.shape[0]
        uc, yc = u[start : start + k], y[start : start + k]
        v = (yc * W2) @ C  # (k, n): C^T W^2 y
        XC = Cw @ X  # batched
        AC = Cw @ Ak
        Xf, Af = X.reshape(-1, nb), Ak.reshape(-1, n)
        G[:nb, :nb] += Xf.T @ XC.reshape(-1, nb)
        G[:nb, xs] += Xf.T @ AC.reshape(-1, n)
        G[xs, xs] += Af.T @ AC.reshape(-1, n)
        b[:nb] += Xf.T @ v.reshape(-1)
        b[xs] += Af.T @ v.reshape(-1)
        if feedthrough:
            for j in range(r):
                cols = nb + np.arange(q) * r + j  # D_oj sits at o * r + j
                G[:nb, cols] += np.tensordot(uc[:, j], X, axes=1).T @ CtW2
                G[cols, xs] += (C @ np.tensordot(uc[:, j], Ak, axes=1)) * W2[:, None]
            b[nb : nb + nd] += ((yc * W2).T @ uc).reshape(-1)
    if feedthrough:
        uu = u.T @ u
        for o in range(q):
            sl = slice(nb + o * r, nb + (o + 1) * r)
            G[sl, sl] = W2[o] * uu
    G = np.triu(G) + np.triu(G, 1).T
    d = np.sqrt(np.maximum(np.diag(G), np.finfo(float).tiny))
    Gs = G / np.outer(d, d)
    try:
        cond = np.linalg.cond(Gs)
    except np.linalg.LinAlgError:
        return None
    if not cond < _GRAM_CONDITION_LIMIT:
        return None
    return np.linalg.solve(Gs, b / d) / d
