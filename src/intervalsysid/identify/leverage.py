"""What a fit takes out of its residual, and putting it back before the residual is resampled.

A model fitted to a record absorbs part of the record's noise: the components of the noise
that look like a change of the model's response (of its poles, of ``B`` and ``D``, of the
initial state) are explained by the fit and missing from the output error ``y_e``.  For a
lightly damped structure they are concentrated in the few DFT bins of each resonance, which
are the bins that decide the poles: on the Mini-Mast benchmark (N = 2000) the residual keeps
a fifth of the noise's power in the bin of the 0.80 Hz mode, 0.75-0.85 in those of the
others, and a bootstrap that resamples it understates the spread of the modes (by 10-40 %
along the least-spread directions of the parameters; ``docs/calibration.md``).

The correction is the frequency-domain form of the leverage-adjusted residuals of a
regression bootstrap (Davison and Hinkley, *Bootstrap Methods and their Application*, 1997,
section 6.2.3: residuals divided by ``sqrt(1 - h_ii)``).  The first-order changes of the
model's response span a space ``Q`` (:func:`response_space`); the share of a noise's power
in DFT bin ``k`` that is left after projecting ``Q`` out, ``kept_k``, depends on the noise's
spectrum ``S``, which is what is being estimated, so the spectrum is found as the fixed
point ``S = |Y_e|^2 / kept(S)``, with ``kept`` the exact expectation over the
phase-randomised noises of spectrum ``S`` that the redraws use (:func:`restore_absorbed`).
The phases of ``y_e`` are kept; only the magnitudes of the absorbed bins are raised.

This module knows the model only as matrices ``A, B, C, D`` and the record as arrays.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.linalg import solve_triangular
from scipy.signal import lfilter

__all__ = [
    "KEPT_FLOOR",
    "MAX_SAMPLES",
    "kept_power",
    "response_space",
    "restore_absorbed",
]

KEPT_FLOOR = 0.05
"""Smallest kept share of a bin's power the correction accepts (a gain of at most 4.5 in
magnitude): where a fit takes out more, the noise there cannot be told from the model."""

MAX_SAMPLES = 200_000
"""Longest record (samples times outputs) corrected.  What a fit absorbs falls as each
resonance spreads over more DFT bins: on Mini-Mast the residual keeps 16 % of the noise's
power in the band of the 0.80 Hz mode at N = 2000, 74 % at 20 000 and 96.5 % at 200 000
(``docs/calibration.md``), while the space ``Q`` takes ``8 N q r`` bytes (29 MB at
200 000 samples and ``r = 18``) and a second of computing; past this length the residual
is resampled as it is (a spread understated by under 2 %)."""

_ITERATIONS = 3


def _modal(
    A: NDArray[np.float64],
) -> tuple[NDArray[np.complex128], NDArray[np.complex128], NDArray[np.complex128]]:
    """Eigenvalues (one of each conjugate pair, the one with ``Im >= 0``), their right
    eigenvectors and the matching rows of the inverse."""
    lam, V = np.linalg.eig(A)
    W = np.linalg.inv(V)
    scale = max(float(np.max(np.abs(lam))), 1e-300)
    keep = lam.imag >= -1e-12 * scale
    # Of a pair whose members both pass (a pole on the real axis split by rounding), one.
    return lam[keep], V[:, keep], W[keep, :]


def _columns_of(z: NDArray[np.complex128], real: bool) -> list[NDArray[np.float64]]:
    return [z.real] if real else [z.real, z.imag]


def response_space(
    A: NDArray[np.float64],
    B: NDArray[np.float64],
    C: NDArray[np.float64],
    D: NDArray[np.float64],
    u: NDArray[np.float64],
    y: NDArray[np.float64],
    feedthrough: bool = True,
    poles: bool = True,
    weights: NDArray[np.float64] | None = None,
) -> NDArray[np.float64]:
    """Orthonormal basis of the first-order changes of the model's response to ``u``.

    Per mode (``lambda_k``, ``c_k = C v_k``, ``b_k = w_k B``), with ``f_k`` the filter
    ``1 / (z - lambda_k)``: the residue's changes ``c_k f_k(u_i)`` (``B``) and ``e_l f_k(b_k u)``
    (``C``, several outputs), the initial state ``c_k lambda_k^t``, and with ``poles`` the
    pole's change ``c_k (f_k^2(b_k u) + x_k t lambda_k^(t-1))`` (``x_k`` the modal initial
    state fitted to ``y``); ``D``'s ``e_l u_i`` with ``feedthrough``.  Complex modes give
    their real and imaginary parts.  Rows are the samples of each output in turn, scaled
    by ``weights`` (one per output, the fit's weighting).

    Returns
    -------
    ndarray, shape (N q, r)
        Orthonormal columns spanning the changes (``r`` their numerical rank).

    Examples
    --------
    One real pole, no feedthrough: ``B`` moves the response along ``f(u)``, the initial
    state along ``0.5^t``, the pole along ``f^2(u) + x t 0.5^(t-1)``.

    >>> u = np.random.default_rng(0).standard_normal(50)
    >>> Q = response_space(np.array([[0.5]]), np.array([[1.0]]), np.array([[1.0]]),
    ...                    np.zeros((1, 1)), u, u, feedthrough=False)
    >>> Q.shape, bool(np.allclose(Q.T @ Q, np.eye(3)))
    ((50, 3), True)
    """
    u2 = np.asarray(u, dtype=float).reshape(len(u), -1)
    y2 = np.asarray(y, dtype=float).reshape(len(y), -1)
    n_s, q = y2.shape
    lam, V, W = _modal(np.atleast_2d(A))
    c = np.asarray(C, dtype=float) @ V  # (q, k)
    b = W @ np.asarray(B, dtype=float)  # (k, m)
    t = np.arange(n_s)
    cols: list[NDArray[np.float64]] = []  # each (N, q)
    is_real = [bool(abs(lk.imag) <= 1e-12 * max(abs(lk), 1e-300)) for lk in lam]
    with np.errstate(over="ignore", under="ignore", invalid="ignore"):
        free = [lk**t for lk in lam]
        filtered = [
            lfilter([0.0, 1.0], [1.0, -lk], (u2 @ b[k]).astype(complex)) for k, lk in enumerate(lam)
        ]
        # The modal initial state of the response fitted to y: it weighs each mode's
        # transient in the changes of the mode's pole and of C (a pair's response is
        # twice a real part).
        twice = np.array([1.0 if r else 2.0 for r in is_real])
        forced = sum(
            (twice[k] * filtered[k][:, None] * c[None, :, k]).real for k in range(lam.size)
        )
        F = np.column_stack(
            [
                (twice[k] * free[k][:, None] * c[None, :, k]).reshape(-1, order="F")
                for k in range(lam.size)
            ]
        )
        rhs = (y2 - forced - u2 @ np.asarray(D, dtype=float).T).reshape(-1, order="F")
        sol, *_ = np.linalg.lstsq(
            np.nan_to_num(np.concatenate([F.real, -F.imag], axis=1)), rhs, rcond=None
        )
        x_modal = sol[: lam.size] + 1j * sol[lam.size :]
        for k, lk in enumerate(lam):
            for i in range(u2.shape[1]):
                fu = lfilter([0.0, 1.0], [1.0, -lk], u2[:, i].astype(complex))
                cols += _columns_of(fu[:, None] * c[None, :, k], is_real[k])  # B
            if q > 1:
                state = filtered[k] + x_modal[k] * free[k]
                for ch in range(q):
                    e = np.zeros(q)
                    e[ch] = 1.0
                    cols += _columns_of(state[:, None] * e[None, :], is_real[k])  # C
            cols += _columns_of(free[k][:, None] * c[None, :, k], is_real[k])  # x0
            if poles:
                g = lfilter([0.0, 1.0], [1.0, -lk], filtered[k])
                dx = x_modal[k] * t * np.concatenate([[0.0], lk ** t[:-1]])
                cols += _columns_of((g + dx)[:, None] * c[None, :, k], is_real[k])
    if feedthrough:
        for i in range(u2.shape[1]):
            for ch in range(q):
                e = np.zeros(q)
                e[ch] = 1.0
                cols.append(u2[:, i][:, None] * e[None, :])
    w = np.ones(q) if weights is None else np.asarray(weights, dtype=float)
    with np.errstate(over="ignore", invalid="ignore"):
        M = np.column_stack([(col * w[None, :]).reshape(-1, order="F") for col in cols])
        # A mode whose response overflows over the record (an unstable pole) is left out.
        M = M[:, np.all(np.isfinite(M), axis=0)]
        big = np.max(np.abs(M), axis=0) if M.size else np.zeros(0)
        M = M[:, big > 0] / big[big > 0]
    M /= np.linalg.norm(M, axis=0)
    if M.shape[1] == 0:
        return np.zeros((M.shape[0], 0))
    # The rank and a basis from the Gram matrix's eigenvectors, made orthonormal to
    # rounding by one Cholesky step (CholeskyQR): a tall SVD or QR costs ten times more
    # (1.3 s and 0.7 s for the 2 x 6 modal benchmark's 49 152 x 102).
    evals, evecs = np.linalg.eigh(M.T @ M)
    keep = evals > max(float(evals[-1]), 0.0) * 1e-10
    if not np.any(keep):
        return np.zeros((M.shape[0], 0))
    basis = (M @ evecs[:, keep]) / np.sqrt(evals[keep])
    chol = np.linalg.cholesky(basis.T @ basis)
    return np.asarray(solve_triangular(chol, basis.T, lower=True).T)


def kept_power(y_e: NDArray[np.float64], kept: NDArray[np.float64]) -> float:
    """The share of the noise's power the fit left in ``y_e``: ``sum |Y_e|^2`` over the
    restored ``sum |Y_e|^2 / kept`` (one figure for a record; 1 when nothing was absorbed).

    Examples
    --------
    >>> kept_power(np.array([1.0, -1.0, 1.0, -1.0]), np.array([1.0, 1.0, 0.5]))
    0.5
    """
    P = np.abs(np.fft.rfft(np.asarray(y_e, dtype=float), axis=0)) ** 2
    restored = float(np.sum(P / np.reshape(kept, P.shape)))
    return float(np.sum(P)) / restored if restored > 0 else 1.0


def _kept_shares(
    spectrum: NDArray[np.complex128], G: NDArray[np.complex128], w: NDArray[np.float64], n_s: int
) -> NDArray[np.float64]:
    """Expected share of each bin's power left when the space is projected out of a
    phase-randomised noise of DFT magnitudes ``|spectrum|`` (phases common to the outputs).

    With ``G`` the unitary DFT of the space's columns, per output block, and ``v_j`` the
    space's coordinates of bin ``j`` of the noise, the projection puts ``sum_c G_kc v_jc``
    of bin ``j`` into bin ``k``; independent uniform phases leave
    ``|X_k|^2 - 2 Re(conj(X_k) G_k v_k) + G_k M G_k^H`` with ``M = sum_j v_j v_j^H``.
    Exact for the surrogates, except at the zero and Nyquist bins (whose phase is fixed).
    """
    X = spectrum * w[None, :]
    v = np.sum(G.conj() * X[:, :, None], axis=1)  # (bins, r)
    both = np.full(X.shape[0], 2.0)  # the two-sided sum: bin j and its mirror -j
    both[0] = 1.0
    if n_s % 2 == 0:
        both[-1] = 1.0
    M = np.real((both[:, None] * v).T @ v.conj())
    moved = np.sum(G * v[:, None, :], axis=-1)
    # G_k M G_k^H per bin and output, by one matrix product (not a three-operand einsum:
    # 300 million products for the 2 x 6 modal benchmark, seconds instead of a tenth).
    back = np.real(np.sum((G @ M) * G.conj(), axis=-1))
    P = np.abs(X) ** 2
    with np.errstate(invalid="ignore", divide="ignore"):
        kept = (P - 2.0 * np.real(X.conj() * moved) + back) / P
    return np.where(P > 0, kept, 1.0)


def restore_absorbed(
    y_e: NDArray[np.float64],
    space: NDArray[np.float64],
    weights: NDArray[np.float64] | None = None,
    iterations: int = _ITERATIONS,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``y_e`` with the power a fit of ``space`` absorbed put back, and the kept shares.

    The kept share of each bin is the one a phase-randomised noise of the current
    estimate's DFT magnitudes would keep after projecting ``space`` out (common phases
    across outputs, as the redraws'), computed exactly rather than sampled
    (:func:`_kept_shares`); the estimate is ``y_e``'s DFT divided by the square root of that
    share, clipped to ``[KEPT_FLOOR, 1]`` (a bin is raised, never lowered), and the fixed
    point ``S = |Y_e|^2 / kept(S)`` is approached by ``iterations`` substitutions.

    Parameters
    ----------
    y_e : ndarray, shape (N,) or (N, q)
        The output error of the fitted model.
    space : ndarray, shape (N q, r)
        :func:`response_space` of the fitted model (rows scaled by ``weights``).
    weights : ndarray, shape (q,), optional
        The rows' scaling of ``space``.
    iterations : int

    Returns
    -------
    (ndarray, ndarray)
        The corrected output error (shape of ``y_e``) and the kept share per bin (and
        output), shape ``(N // 2 + 1,)`` or ``(N // 2 + 1, q)``.

    Examples
    --------
    A decaying sinusoid (a mode's free response) fitted to white noise takes a share of the
    power of the bins about its frequency; those are raised, the bins far from it are left
    as they were.  (A bin the fit emptied entirely cannot be told apart from one the noise
    left empty: bins are raised in proportion to what they kept.)

    >>> n = 256
    >>> t = np.arange(n)
    >>> Q, _ = np.linalg.qr(np.exp(-t / 40)[:, None] * np.column_stack(
    ...     [np.cos(2 * np.pi * 8 * t / n), np.sin(2 * np.pi * 8 * t / n)]))
    >>> e = np.random.default_rng(0).standard_normal(n)
    >>> fixed, kept = restore_absorbed(e - Q @ (Q.T @ e), Q)
    >>> bool(np.min(kept[5:12]) < 0.9), bool(np.all(kept[40:] > 0.999))
    (True, True)
    """
    e = np.asarray(y_e, dtype=float)
    e2 = e.reshape(e.shape[0], -1)
    n_s, q = e2.shape
    w = np.ones(q) if weights is None else np.asarray(weights, dtype=float)
    E = np.fft.rfft(e2, axis=0)
    r = space.shape[1]
    # The space's columns per output block, transformed (unitary DFT): (bins, q, r).
    G = np.fft.rfft(space.reshape(q, n_s, r).transpose(1, 0, 2), axis=0) / np.sqrt(n_s)
    gain = np.ones(E.shape)
    kept = np.ones(E.shape)
    for _ in range(iterations):
        kept = np.clip(_kept_shares(E * gain, G, w, n_s), KEPT_FLOOR, 1.0)
        gain = 1.0 / np.sqrt(kept)
    fixed = np.fft.irfft(E * gain, n=n_s, axis=0)
    if e.ndim == 1:
        return fixed[:, 0], kept[:, 0]
    return fixed, kept
