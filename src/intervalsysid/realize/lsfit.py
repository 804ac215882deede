"""The least-squares realization ``R`` of a spectrum (docs/method.md, section 5).

``R(ghat) = argmin_p sum_k w_k^2 |ghat(z_k) D(z_k; p) - N(z_k; p)|^2`` over real ``p`` with
``D`` monic: Levy's linearised form of Eq. 17 (``w_k = 1``), or with the
Sanathanan-Koerner weighting ``w_k = 1 / |D(z_k; p0)|`` fixed at the nominal denominator,
which turns the equation error into (approximately) the output error ``ghat - N/D``.
Real and imaginary parts are stacked; ``p = [d_{m-1}, ..., d_0, n_M, ..., n_0]``.

Conditioning.  The columns are scaled to unit norm before a QR factorisation (the ``d``
columns carry ``ghat``, 1e-8 of the ``n`` columns in the Mini-Mast); this brings the
condition number from 1e9 to 1e4 (Levy) or 2e5 (SK) and ``R(g(z, p0))`` back to ``p0`` to
1e-13 / 1e-10 relative.

Low-rank updates.  The spectrum of Eq. 12 is the nominal one except at one point, so its
least-squares problem is the nominal one with one complex row (two real rows) changed.
Written for the deviation ``Delta p = p - p0`` the nominal residual vanishes, and the
perturbed problem is ``min |A' Delta p + rho|`` with ``A' = A0 + P F`` and ``rho = P r``
non-zero in those two rows only.  With ``A0 S = Q R`` (one factorisation for all points),
``V = Q[rows]^T`` and ``V' = V + R^-T (F S)^T``:

    Delta p = -S R^-1 M^-1 V' r,   M = I - V V^T + V' V'^T,

and ``M^-1`` follows from Woodbury's identity with a 4 x 4 solve
(``M^-1 = I - W (C + W^T W)^-1 W^T``, ``W = [V, V']``, ``C = diag(-1, -1, 1, 1)``).  The
cost per point is ``O(n_p^2)`` against ``O(N_s n_p^2)`` for a fresh solve;
:func:`realize_at_points_full` does the fresh solves, for tests and benchmarks.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
from numpy.typing import ArrayLike, NDArray

from .._deprecated import aliases
from ..errors import InputError

__all__ = [
    "WEIGHTINGS",
    "RealizationProblem",
    "realization_problem",
    "realize",
    "realize_at_points",
    "realize_at_points_full",
    "regression",
]

WEIGHTINGS = ("levy", "sk")
"""Weightings of ``R``: plain Levy, or Sanathanan-Koerner ``1 / |D(z_k; p0)|``."""

# Above this condition number the 4 x 4 Woodbury system is solved afresh instead.
_WOODBURY_COND_LIMIT = 1e8


def regression(
    ghat: ArrayLike, z: ArrayLike, order: int, num_degree: int, weights: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The real least-squares system ``A p ~ t`` of ``R`` (Eq. 17 summed over all points).

    Row ``k`` (real part) and row ``N_s + k`` (imaginary part) are
    ``w_k [ghat_k z_k^(m-1), ..., ghat_k, -z_k^M, ..., -1] p = -w_k ghat_k z_k^m``.

    Examples
    --------
    >>> A, t = regression([0.5 + 0j], [1.0 + 0j], 1, 0, [1.0])
    >>> A[0].tolist(), float(t[0])
    ([0.5, -1.0], -0.5)
    """
    g = np.asarray(ghat, dtype=complex)
    zz = np.asarray(z, dtype=complex)
    w = np.asarray(weights, dtype=float)
    m, M = int(order), int(num_degree)
    Ns = zz.size
    # Column by column into the real matrix: no complex N_s x n_p temporaries (a million
    # samples give N_s = 500001 points).
    A = np.empty((2 * Ns, m + M + 1))
    wg = w * g
    for j, power in enumerate(range(m - 1, -1, -1)):
        col = wg * zz**power
        A[:Ns, j], A[Ns:, j] = col.real, col.imag
    for j, power in enumerate(range(M, -1, -1)):
        col = -w * zz**power
        A[:Ns, m + j], A[Ns:, m + j] = col.real, col.imag
    t = -wg * zz**m
    return A, np.concatenate([t.real, t.imag])


def _weights(
    z: NDArray[np.complex128], den0: NDArray[np.float64], weighting: str
) -> NDArray[np.float64]:
    if weighting == "levy":
        return np.ones(z.size)
    if weighting == "sk":
        return 1.0 / np.abs(np.polyval(den0, z))
    raise InputError(f"unknown weighting '{weighting}': use 'levy' or 'sk'")


def _scaled_qr(A: NDArray[np.float64]) -> tuple[NDArray[np.float64], ...]:
    """Column scaling (in place: ``A`` is scaled) and the economic QR of the result."""
    norms = np.linalg.norm(A, axis=0)
    scale = np.where(norms > 0, 1.0 / np.where(norms > 0, norms, 1.0), 1.0)
    A *= scale
    Q, R = np.linalg.qr(A)
    return scale, Q, R


def realize(
    ghat: ArrayLike,
    z: ArrayLike,
    order: int,
    num_degree: int,
    weights: ArrayLike | None = None,
) -> NDArray[np.float64]:
    """``R(ghat)``: the parameter vector fitted to a whole spectrum (absolute form).

    Parameters
    ----------
    ghat : array_like, complex
        Spectrum values at ``z``.
    z : array_like, complex
        Points (usually ``exp(j w_k T)`` on the DFT grid).
    order, num_degree : int
        ``m`` and ``M``.
    weights : array_like, optional
        ``w_k`` (default 1: Levy).

    Returns
    -------
    ndarray
        ``p = [d_{m-1}, ..., d_0, n_M, ..., n_0]``.

    Examples
    --------
    >>> z = np.exp(1j * np.linspace(0, np.pi, 50))
    >>> g = (0.3 * z + 0.1) / (z**2 - 1.2 * z + 0.5)
    >>> np.round(realize(g, z, 2, 1), 12).tolist()
    [-1.2, 0.5, 0.3, 0.1]
    """
    zz = np.asarray(z, dtype=complex)
    w = np.ones(zz.size) if weights is None else np.asarray(weights, dtype=float)
    A, t = regression(ghat, zz, order, num_degree, w)
    scale, Q, R = _scaled_qr(A)
    return scale * sla.solve_triangular(R, Q.T @ t, check_finite=False)


@dataclass(frozen=True)
class RealizationProblem:
    """The nominal least-squares problem of ``R``, factorised once for all points.

    Attributes
    ----------
    z : ndarray
        The ``N_s`` points.
    order, num_degree : int
    weighting : str
        ``"levy"`` or ``"sk"``.
    weights : ndarray
        ``w_k``.
    num0, den0, p0 : ndarray
        Nominal model and its parameter vector.
    scale : ndarray
        Column scaling ``S``.
    Q, R : ndarray
        ``A0 S = Q R``.
    """

    z: NDArray[np.complex128]
    order: int
    num_degree: int
    weighting: str
    weights: NDArray[np.float64]
    num0: NDArray[np.float64]
    den0: NDArray[np.float64]
    p0: NDArray[np.float64]
    scale: NDArray[np.float64]
    Q: NDArray[np.float64]
    R: NDArray[np.float64]

    @property
    def n_points(self) -> int:
        return int(self.z.size)

    @property
    def n_params(self) -> int:
        return int(self.p0.size)

    @property
    def condition(self) -> float:
        """Condition number of the scaled regression."""
        return float(np.linalg.cond(self.R))


def realization_problem(
    z: ArrayLike, num0: ArrayLike, den0: ArrayLike, weighting: str = "levy"
) -> RealizationProblem:
    """Set up and factorise the nominal problem ``R(g(z, p0))``.

    Examples
    --------
    >>> z = np.exp(1j * np.linspace(0, np.pi, 50))
    >>> prob = realization_problem(z, [0.3, 0.1], [1.0, -1.2, 0.5], "sk")
    >>> prob.p0.tolist()
    [-1.2, 0.5, 0.3, 0.1]
    """
    zz = np.asarray(z, dtype=complex)
    num0 = np.asarray(num0, dtype=float)
    den0 = np.asarray(den0, dtype=float)
    m = den0.size - 1
    M = num0.size - 1
    w = _weights(zz, den0, weighting)
    g0 = np.polyval(num0, zz) / np.polyval(den0, zz)
    A, _ = regression(g0, zz, m, M, w)
    scale, Q, R = _scaled_qr(A)
    del A  # the full re-solves rebuild it: it is as large as Q
    return RealizationProblem(
        z=zz,
        order=m,
        num_degree=M,
        weighting=weighting,
        weights=w,
        num0=num0,
        den0=den0,
        p0=np.concatenate([den0[1:], num0]),
        scale=scale,
        Q=Q,
        R=R,
    )


def _perturbation(
    problem: RealizationProblem, indices: NDArray[np.int64], deltas: NDArray[np.complex128]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Scaled row change ``F S`` (N_p, 2, n_p) and residual ``r`` (N_p, 2) per point."""
    m = problem.order
    zi = problem.z[indices]
    wd = problem.weights[indices] * deltas
    # ghat changes by delta at z_i: the d-columns of the row change by w delta z^j.
    fd = wd[:, None] * zi[:, None] ** np.arange(m - 1, -1, -1)[None, :]
    F = np.zeros((indices.size, 2, problem.n_params))
    F[:, 0, :m] = fd.real
    F[:, 1, :m] = fd.imag
    F *= problem.scale[None, None, :]
    # Residual at p0: w (ghat D0 - N0) = w delta D0(z_i), since g0 D0 = N0.
    rc = wd * np.polyval(problem.den0, zi)
    r = np.stack([rc.real, rc.imag], axis=1)
    return F, r


def _check_points(
    problem: RealizationProblem, indices: ArrayLike, deltas: ArrayLike
) -> tuple[NDArray[np.int64], NDArray[np.complex128]]:
    idx = np.atleast_1d(np.asarray(indices, dtype=np.int64))
    dl = np.atleast_1d(np.asarray(deltas, dtype=complex))
    if idx.shape != dl.shape:
        raise ValueError("one spectral change per index is needed")
    if idx.size and (idx.min() < 0 or idx.max() >= problem.n_points):
        raise ValueError("point index outside the frequency grid")
    return idx, dl


def realize_at_points(
    problem: RealizationProblem, indices: ArrayLike, deltas: ArrayLike
) -> NDArray[np.float64]:
    """``R(ghat^gamma) - p0`` for many one-point changes, by low-rank updates (Eq. 12-13).

    Parameters
    ----------
    problem : RealizationProblem
    indices : array_like of int
        The points ``i_gamma``.
    deltas : array_like of complex
        ``ghat^gamma(z_i) - g(z_i, p0)`` at each (``g_e`` for Eq. 12, ``Delta g_perp``
        for ``Delta p_2``).

    Returns
    -------
    ndarray, shape (N_p, n_p)
        One ``Delta p`` per point.

    Examples
    --------
    >>> z = np.exp(1j * np.linspace(0, np.pi, 40))
    >>> prob = realization_problem(z, [0.3, 0.1], [1.0, -1.2, 0.5])
    >>> fast = realize_at_points(prob, [5, 9], [1e-3j, 2e-3])
    >>> full = realize_at_points_full(prob, [5, 9], [1e-3j, 2e-3])
    >>> bool(np.allclose(fast, full, rtol=1e-10, atol=0))
    True
    """
    idx, dl = _check_points(problem, indices, deltas)
    if idx.size == 0:
        return np.zeros((0, problem.n_params))
    Ns = problem.n_points
    F, r = _perturbation(problem, idx, dl)
    R = problem.R
    V = np.stack([problem.Q[idx], problem.Q[Ns + idx]], axis=2)  # (N_p, n_p, 2)
    # R^-T F^T for every point at once: (n_p, 2 N_p)
    Ft = F.transpose(2, 0, 1).reshape(problem.n_params, -1)
    RtF = sla.solve_triangular(R, Ft, trans="T", check_finite=False)
    Vp = V + RtF.reshape(problem.n_params, idx.size, 2).transpose(1, 0, 2)
    W = np.concatenate([V, Vp], axis=2)  # (N_p, n_p, 4)
    C = np.diag([-1.0, -1.0, 1.0, 1.0])
    K = C[None] + np.einsum("pai,paj->pij", W, W)
    b = np.einsum("pai,pi->pa", Vp, r)  # V' r
    Wb = np.einsum("pai,pa->pi", W, b)
    cond = np.linalg.cond(K)
    ok = np.isfinite(cond) & (cond < _WOODBURY_COND_LIMIT)
    y = np.zeros_like(Wb)
    if np.any(ok):
        y[ok] = np.linalg.solve(K[ok], Wb[ok][..., None])[..., 0]
    c = b - np.einsum("pai,pi->pa", W, y)  # M^-1 V' r
    x = -sla.solve_triangular(R, c.T, check_finite=False).T  # (N_p, n_p), scaled units
    out = x * problem.scale[None, :]
    if not np.all(ok):
        # A point that alone determines a direction of the nominal fit: solve it afresh.
        bad = np.flatnonzero(~ok)
        out[bad] = realize_at_points_full(problem, idx[bad], dl[bad])
    return out


def realize_at_points_full(
    problem: RealizationProblem, indices: ArrayLike, deltas: ArrayLike
) -> NDArray[np.float64]:
    """The same as :func:`realize_at_points`, solving each perturbed problem from scratch.

    Examples
    --------
    >>> z = np.exp(1j * np.linspace(0, np.pi, 40))
    >>> prob = realization_problem(z, [0.3, 0.1], [1.0, -1.2, 0.5])
    >>> realize_at_points_full(prob, [5], [1e-3j]).shape
    (1, 4)
    """
    idx, dl = _check_points(problem, indices, deltas)
    Ns = problem.n_points
    F, r = _perturbation(problem, idx, dl)
    out = np.zeros((idx.size, problem.n_params))
    rhs = np.zeros(2 * Ns)
    g0 = np.polyval(problem.num0, problem.z) / np.polyval(problem.den0, problem.z)
    A0, _ = regression(g0, problem.z, problem.order, problem.num_degree, problem.weights)
    A0 *= problem.scale
    for k, i in enumerate(idx):
        A = A0.copy()
        A[i] += F[k, 0]
        A[Ns + i] += F[k, 1]
        rhs[:] = 0.0
        rhs[i] = -r[k, 0]
        rhs[Ns + i] = -r[k, 1]
        Qk, Rk = np.linalg.qr(A)
        out[k] = problem.scale * sla.solve_triangular(Rk, Qk.T @ rhs, check_finite=False)
    return out


__getattr__ = aliases(
    __name__,
    {
        "RealisationProblem": "RealizationProblem",
        "realisation_problem": "realization_problem",
        "realise": "realize",
        "realise_points": "realize_at_points",
        "realise_points_full": "realize_at_points_full",
    },
    globals(),
)
