"""Per-point realisations of a q x r spectrum (Eq. 12-19 for several inputs and outputs).

The model is ``G(z; p) = N(z; p) / D(z; p)``: one monic denominator of degree ``m`` shared by
every channel and a ``q x r`` numerator matrix of degree ``M``.  The parameter vector is
``p = [d_{m-1}, ..., d_0, n_11, n_12, ..., n_qr]`` with each ``n_ij`` in descending powers,
outputs first (row-major): for one input and one output it is the paper's Eq. 16.

The least-squares realisation ``R`` sums Levy's (or the SK-weighted) equation error over all
entries, ``sum_k w_k^2 sum_ij |ghat_ij(z_k) D(z_k) - N_ij(z_k)|^2``.  The numerator of each
entry enters its own rows only, with the same regressor ``B_n`` (powers of ``z`` times
``w``) in every entry, so for a given denominator change ``Delta d`` every ``Delta n_ij`` is
the least-squares fit of its entry alone, ``Delta n_ij = B_n^+ a_ij``, and ``Delta d`` solves
the projected problem ``min sum_ij |(I - P) (G_ij Delta d + h_ij)|^2`` (``P`` the projector on
``B_n``; variable projection).  One point's change moves two real rows of every ``G_ij`` and
``h_ij``, so the projected normal matrix changes by terms of rank ``<= 4 q r`` that need only
those rows: with the nominal factor ``R_d`` (one QR of the stacked ``(I - P) G_ij``) each
point costs ``O(q r m^2)`` instead of the ``O(N_s q r m (M + 1))`` of a fresh solve
(:func:`realize_matrix_deltas_full`).

Eq. 12-19 generalised.  At a chosen point ``z_i`` the data give ``2 q r`` real equations
(Eq. 17 for every entry); the paper's construction spans the change by two realisations
(``Delta p_1`` of the whole error, ``Delta p_2`` of the part ``Delta g_perp`` of the error
orthogonal to what ``Delta p_1`` achieved).  With ``q r`` entries, ``Delta p`` is spanned by
``2 q r`` realisations: ``Delta p_1``, ``Delta p_2`` as in the paper (orthogonality in
``R^(2 q r)``), and one for each further direction of an orthonormal basis of the
complement of ``{Delta g, Delta g_perp}``, scaled to ``|g_e(z_i)|``; the coefficients solve
the ``2 q r`` equations of Eq. 17 exactly.  For ``q = r = 1`` there are no further
directions and this is the paper's Eq. 12-19.  docs/method.md section 5 and docs/mimo.md.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError

__all__ = [
    "MatrixRealizationProblem",
    "matrix_parameters",
    "matrix_realization_problem",
    "realize_matrix_deltas",
    "realize_matrix_deltas_full",
    "realize_matrix_deltas_projected",
    "realize_matrix_points",
]

# |det| (relative) of the 2qr x 2qr system of Eq. 17 below which a point counts as singular.
_SINGULAR = 1e-12


def matrix_parameters(num: ArrayLike, den: ArrayLike) -> NDArray[np.float64]:
    """``p = [d_{m-1}, ..., d_0, n_11, ..., n_qr]`` of a monic ``den`` and ``num`` (q, r, M+1).

    Examples
    --------
    >>> matrix_parameters([[[1.0, 2.0], [3.0, 4.0]]], [1.0, -0.5]).tolist()
    [-0.5, 1.0, 2.0, 3.0, 4.0]
    """
    num = np.asarray(num, dtype=float)
    den = np.asarray(den, dtype=float)
    if den[0] != 1.0:
        raise ValueError("the denominator must be monic")
    return np.concatenate([den[1:], num.reshape(-1)])


def _stack(c: NDArray[np.complex128]) -> NDArray[np.float64]:
    """Real and imaginary parts stacked along the first axis."""
    return np.concatenate([c.real, c.imag], axis=0)


@dataclass(frozen=True, repr=False)
class MatrixRealizationProblem:
    """The nominal problem of ``R`` for a ``q x r`` model, factorised once for all points.

    Attributes
    ----------
    z : ndarray, shape (N_s,)
    order, num_degree, outputs, inputs : int
    weighting : str
    weights : ndarray, shape (N_s,)
    num0 : ndarray, shape (q, r, M + 1)
    den0 : ndarray, shape (m + 1,)
    p0 : ndarray
        :func:`matrix_parameters` of the nominal model.
    """

    z: NDArray[np.complex128]
    order: int
    num_degree: int
    outputs: int
    inputs: int
    weighting: str
    weights: NDArray[np.float64]
    num0: NDArray[np.float64]
    den0: NDArray[np.float64]
    p0: NDArray[np.float64]
    # Factors (scaled units): B_n S_n = Q_n R_n; stacked (I - P) G0_ij S_d = Q_d R_d.
    Qn: NDArray[np.float64]
    Rn: NDArray[np.float64]
    sn: NDArray[np.float64]
    Rd: NDArray[np.float64]
    sd: NDArray[np.float64]
    QnG0: NDArray[np.float64]  # (E, M + 1, m): Q_n^T G0_e S_d
    g0: NDArray[np.complex128]  # (N_s, E)

    def __repr__(self) -> str:
        return (
            f"<MatrixRealizationProblem: {self.outputs} x {self.inputs}, order {self.order}, "
            f"{self.z.size} points, {self.weighting}>"
        )

    @property
    def n_points(self) -> int:
        return int(self.z.size)

    @property
    def n_params(self) -> int:
        return int(self.p0.size)

    @property
    def condition(self) -> float:
        """Condition number of the scaled projected denominator problem."""
        return float(np.linalg.cond(self.Rd)) if self.Rd.size else 1.0

    def _g0_rows(self, rows: NDArray[np.int64]) -> NDArray[np.float64]:
        """``G0_e S_d`` at the given points: (P, E, 2, m)."""
        m = self.order
        zi = self.z[rows]
        zd = zi[:, None] ** np.arange(m - 1, -1, -1)[None, :]  # (P, m)
        c = (self.weights[rows][:, None, None] * self.g0[rows][:, :, None]) * zd[:, None, :]
        return np.stack([c.real, c.imag], axis=2) * self.sd

    def _a_rows(self, rows: NDArray[np.int64]) -> NDArray[np.float64]:
        """``(I - P) G0_e S_d`` at the given points: (P, E, 2, m)."""
        Qi = self._qn_rows(rows)  # (P, 2, M+1)
        return self._g0_rows(rows) - np.einsum("pak,ekm->peam", Qi, self.QnG0)

    def _qn_rows(self, rows: NDArray[np.int64]) -> NDArray[np.float64]:
        Ns = self.n_points
        return np.stack([self.Qn[rows], self.Qn[Ns + rows]], axis=1)


def _weights(z: NDArray[np.complex128], den0: NDArray[np.float64], weighting: str) -> NDArray:
    if weighting == "levy":
        return np.ones(z.size)
    if weighting == "sk":
        return 1.0 / np.abs(np.polyval(den0, z))
    raise InputError(f"unknown weighting '{weighting}': use 'levy' or 'sk'")


def _column_scale(norms: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.where(norms > 0, 1.0 / np.where(norms > 0, norms, 1.0), 1.0)


def matrix_realization_problem(
    z: ArrayLike, num0: ArrayLike, den0: ArrayLike, weighting: str = "levy"
) -> MatrixRealizationProblem:
    """Set up and factorise the nominal problem ``R(G(z, p0))`` of a ``q x r`` model.

    Examples
    --------
    >>> z = np.exp(1j * np.linspace(0, np.pi, 40))
    >>> prob = matrix_realization_problem(z, [[[0.3, 0.1], [1.0, 0.0]]], [1.0, -1.2, 0.5])
    >>> prob.p0.tolist(), prob.outputs, prob.inputs
    ([-1.2, 0.5, 0.3, 0.1, 1.0, 0.0], 1, 2)
    """
    zz = np.asarray(z, dtype=complex)
    num0 = np.asarray(num0, dtype=float)
    den0 = np.asarray(den0, dtype=float)
    if num0.ndim != 3:
        raise ValueError("num0 must have shape (q, r, M + 1)")
    q, r, n1 = num0.shape
    m = den0.size - 1
    E = q * r
    w = _weights(zz, den0, weighting)
    D0 = np.polyval(den0, zz)
    flat = num0.reshape(E, n1)
    g0 = np.stack([np.polyval(flat[e], zz) for e in range(E)], axis=1) / D0[:, None]
    # Numerator regressor B_n = w z^(M..0), the same in every entry (scaled, then QR).
    Bn = _stack(w[:, None] * zz[:, None] ** np.arange(n1 - 1, -1, -1)[None, :])
    sn = _column_scale(np.linalg.norm(Bn, axis=0))
    Qn, Rn = np.linalg.qr(Bn * sn)
    # Denominator regressors G0_e = w g0_e z^(m-1..0); projected and stacked over entries,
    # reduced entry by entry so that memory stays at one entry.
    zd = zz[:, None] ** np.arange(m - 1, -1, -1)[None, :]

    def g0_block(e: int) -> NDArray[np.float64]:
        return _stack((w * g0[:, e])[:, None] * zd)

    norms2 = np.zeros(m)
    for e in range(E):
        G = g0_block(e)
        a = G - Qn @ (Qn.T @ G)
        norms2 += np.sum(a**2, axis=0)
    sd = _column_scale(np.sqrt(norms2))
    Rd = np.zeros((0, m))
    QnG0 = np.zeros((E, n1, m))
    for e in range(E):
        G = g0_block(e) * sd
        QnG0[e] = Qn.T @ G
        a = G - Qn @ QnG0[e]
        Rd = sla.qr(np.vstack([Rd, a]), mode="r", check_finite=False)[0][:m]
    return MatrixRealizationProblem(
        z=zz,
        order=m,
        num_degree=n1 - 1,
        outputs=q,
        inputs=r,
        weighting=weighting,
        weights=w,
        num0=num0,
        den0=den0,
        p0=matrix_parameters(num0, den0),
        Qn=Qn,
        Rn=Rn,
        sn=sn,
        Rd=Rd,
        sd=sd,
        QnG0=QnG0,
        g0=g0,
    )


def _point_terms(
    problem: MatrixRealizationProblem, idx: NDArray[np.int64], deltas: NDArray[np.complex128]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Row changes ``Delta_e`` (P, K, E, 2, m) and residuals ``h_e`` (P, K, E, 2), scaled."""
    m = problem.order
    zi = problem.z[idx]
    wi = problem.weights[idx]
    zd = zi[:, None] ** np.arange(m - 1, -1, -1)[None, :]  # (P, m)
    wd = wi[:, None, None] * deltas  # (P, K, E)
    dc = wd[..., None] * zd[:, None, None, :]  # (P, K, E, m)
    Delta = np.stack([dc.real, dc.imag], axis=3) * problem.sd
    hc = wd * np.polyval(problem.den0, zi)[:, None, None]
    h = np.stack([hc.real, hc.imag], axis=3)
    return Delta, h


def _changes(
    problem: MatrixRealizationProblem, indices: ArrayLike, deltas: ArrayLike
) -> tuple[NDArray[np.int64], NDArray[np.complex128]]:
    """The points ``(P,)`` and their changes as ``(P, K, q r)``, entries outputs first."""
    idx = np.atleast_1d(np.asarray(indices, dtype=np.int64))
    dl = np.asarray(deltas, dtype=complex)
    P, K = dl.shape[:2]
    return idx, dl.reshape(P, K, problem.outputs * problem.inputs)


def realize_matrix_deltas(
    problem: MatrixRealizationProblem, indices: ArrayLike, deltas: ArrayLike
) -> NDArray[np.float64]:
    """``R(ghat) - p0`` for spectra that differ from the nominal at one point each.

    Parameters
    ----------
    problem : MatrixRealizationProblem
    indices : array_like of int, shape (P,)
        The point of each change.
    deltas : array_like of complex, shape (P, K, q, r)
        ``K`` spectral changes (``q x r`` each) at each point.

    Returns
    -------
    ndarray, shape (P, K, n_p)

    Examples
    --------
    >>> z = np.exp(1j * np.linspace(0, np.pi, 40))
    >>> prob = matrix_realization_problem(z, [[[0.3, 0.1], [1.0, 0.0]]], [1.0, -1.2, 0.5])
    >>> dl = np.array([[[[1e-3j, 2e-3]]]])
    >>> fast = realize_matrix_deltas(prob, [5], dl)
    >>> bool(np.allclose(fast, realize_matrix_deltas_full(prob, [5], dl), rtol=1e-9, atol=0))
    True
    """
    idx, dl = _changes(problem, indices, deltas)
    P, K, E = dl.shape
    m = problem.order
    Delta, h = _point_terms(problem, idx, dl)
    S = problem._a_rows(idx)  # (P, E, 2, m): rows i of (I - P) G0_e
    Qi = problem._qn_rows(idx)  # (P, 2, M+1)
    Pi = np.eye(2)[None] - np.einsum("pak,pbk->pab", Qi, Qi)  # (P, 2, 2)
    # H - H0 and b, summed over entries (scaled denominator coordinates).
    SD = np.einsum("peam,pkean->pkmn", S, Delta)
    PD = np.einsum("pab,pkebn->pkean", Pi, Delta)
    dH = SD + SD.transpose(0, 1, 3, 2) + np.einsum("pkeam,pkean->pkmn", Delta, PD)
    b = np.einsum("peam,pkea->pkm", S, h) + np.einsum("pkean,pkea->pkn", PD, h)
    Rd = problem.Rd
    # Solve (Rd^T Rd + dH) y = -b as (I + Rd^-T dH Rd^-1) x = -Rd^-T b, y = Rd^-1 x.
    Rinv = sla.solve_triangular(Rd, np.eye(m), check_finite=False)
    Mmat = np.eye(m)[None, None] + np.einsum("im,pkmn,nj->pkij", Rinv.T, dH, Rinv)
    rhs = -np.einsum("im,pkm->pki", Rinv.T, b)
    x = np.linalg.solve(Mmat, rhs[..., None])[..., 0]
    y = np.einsum("ij,pkj->pki", Rinv, x)  # scaled Delta d
    # Delta n_e = B_n^+ (G_e Delta d + h_e) = S_n R_n^-1 (Q_n^T G0_e y + Q_i^T (Delta_e y + h_e)).
    local = np.einsum("pkeam,pkm->pkea", Delta, y) + h
    qn = np.einsum("ejm,pkm->pkej", problem.QnG0, y) + np.einsum("paj,pkea->pkej", Qi, local)
    dn = sla.solve_triangular(problem.Rn, qn.reshape(-1, qn.shape[-1]).T, check_finite=False).T
    dn = dn.reshape(P, K, E, -1) * problem.sn
    dd = y * problem.sd
    return np.concatenate([dd, dn.reshape(P, K, -1)], axis=2)


def realize_matrix_deltas_projected(
    problem: MatrixRealizationProblem, indices: ArrayLike, deltas: ArrayLike
) -> NDArray[np.float64]:
    """The same as :func:`realize_matrix_deltas` by a fresh solve of each projected problem.

    For each change the projected denominator problem ``min sum_e |(I - P) (G_e y + h_e)|``
    is rebuilt over the whole grid and solved by QR, then every ``Delta n_e`` by its own
    least squares: ``O(N_s q r m (M + 1))`` per change, with memory of one entry, where the
    dense problem of :func:`realize_matrix_deltas_full` has ``2 N_s q r`` rows and
    ``m + q r (M + 1)`` columns (4.6 GB at 2 x 28, order 20).  The benchmark's reference.

    Examples
    --------
    >>> z = np.exp(1j * np.linspace(0, np.pi, 40))
    >>> prob = matrix_realization_problem(z, [[[0.3, 0.1], [1.0, 0.0]]], [1.0, -1.2, 0.5])
    >>> dl = np.array([[[[1e-3j, 2e-3]]]])
    >>> a = realize_matrix_deltas_projected(prob, [5], dl)
    >>> bool(np.allclose(a, realize_matrix_deltas_full(prob, [5], dl), rtol=1e-9, atol=0))
    True
    """
    idx, dl = _changes(problem, indices, deltas)
    P, K, E = dl.shape
    m = problem.order
    zz, w, Ns = problem.z, problem.weights, problem.z.size
    zd = zz[:, None] ** np.arange(m - 1, -1, -1)[None, :]
    D0 = np.polyval(problem.den0, zz)
    Qn = problem.Qn
    out = np.zeros((P, K, problem.n_params))
    for pnum in range(P):
        i = idx[pnum]
        for k in range(K):
            blocks, rhs, Gs, hs = [], [], [], []
            for e in range(E):
                ghat = problem.g0[:, e].copy()
                ghat[i] += dl[pnum, k, e]
                G = _stack((w * ghat)[:, None] * zd) * problem.sd
                h = np.zeros(2 * Ns)
                hc = w[i] * dl[pnum, k, e] * D0[i]
                h[i], h[Ns + i] = hc.real, hc.imag
                blocks.append(G - Qn @ (Qn.T @ G))
                rhs.append(h - Qn @ (Qn.T @ h))
                Gs.append(G)
                hs.append(h)
            y = np.linalg.lstsq(np.vstack(blocks), -np.concatenate(rhs), rcond=None)[0]
            dn = [
                sla.solve_triangular(problem.Rn, Qn.T @ (Gs[e] @ y + hs[e]), check_finite=False)
                * problem.sn
                for e in range(E)
            ]
            out[pnum, k] = np.concatenate([y * problem.sd, np.concatenate(dn)])
    return out


def realize_matrix_deltas_full(
    problem: MatrixRealizationProblem, indices: ArrayLike, deltas: ArrayLike
) -> NDArray[np.float64]:
    """The same as :func:`realize_matrix_deltas` by a fresh dense solve of every problem.

    Builds the whole regression (``2 N_s q r`` rows) for each change: for tests and the
    benchmark of the low-rank path.

    Examples
    --------
    >>> z = np.exp(1j * np.linspace(0, np.pi, 40))
    >>> prob = matrix_realization_problem(z, [[[0.3, 0.1]]], [1.0, -1.2, 0.5])
    >>> realize_matrix_deltas_full(prob, [5], np.full((1, 1, 1, 1), 1e-3j)).shape
    (1, 1, 4)
    """
    idx, dl = _changes(problem, indices, deltas)
    P, K, E = dl.shape
    m, n1 = problem.order, problem.num_degree + 1
    zz, w = problem.z, problem.weights
    Ns = zz.size
    zd = zz[:, None] ** np.arange(m - 1, -1, -1)[None, :]
    zn = zz[:, None] ** np.arange(n1 - 1, -1, -1)[None, :]
    D0 = np.polyval(problem.den0, zz)
    out = np.zeros((P, K, problem.n_params))
    for pnum in range(P):
        for k in range(K):
            ghat = problem.g0.copy()
            ghat[idx[pnum]] += dl[pnum, k]
            A = np.zeros((2 * Ns * E, m + E * n1))
            t = np.zeros(2 * Ns * E)
            for e in range(E):
                rows = slice(2 * Ns * e, 2 * Ns * (e + 1))
                A[rows, :m] = _stack((w * ghat[:, e])[:, None] * zd)
                A[rows, m + e * n1 : m + (e + 1) * n1] = -_stack(w[:, None] * zn)
                num_e = np.polyval(problem.num0.reshape(E, n1)[e], zz)
                t[rows] = -_stack(w * (ghat[:, e] * D0 - num_e))
            norms = np.linalg.norm(A, axis=0)
            s = _column_scale(norms)
            out[pnum, k] = s * np.linalg.lstsq(A * s, t, rcond=None)[0]
    return out


def _model_change(
    problem: MatrixRealizationProblem, dp: NDArray[np.float64], zi: NDArray[np.complex128]
) -> tuple[NDArray[np.complex128], NDArray[np.complex128]]:
    """``Delta D(z_i)`` (P, K) and ``Delta N_e(z_i)`` (P, K, E) of parameter changes."""
    m, n1 = problem.order, problem.num_degree + 1
    E = problem.outputs * problem.inputs
    dD = np.einsum("pkj,pj->pk", dp[..., :m], zi[:, None] ** np.arange(m - 1, -1, -1)[None, :])
    dnum = dp[..., m:].reshape(dp.shape[0], dp.shape[1], E, n1)
    dN = np.einsum("pkej,pj->pke", dnum, zi[:, None] ** np.arange(n1 - 1, -1, -1)[None, :])
    return dD, dN


def realize_matrix_points(
    problem: MatrixRealizationProblem,
    indices: ArrayLike,
    g_e: ArrayLike,
    method: str = "low-rank",
) -> dict[str, NDArray]:
    """Eq. 12-19 generalised at every chosen point: models that fit all ``q x r`` entries.

    Parameters
    ----------
    problem : MatrixRealizationProblem
    indices : array_like of int, shape (P,)
    g_e : array_like of complex, shape (N_s, q, r)
        The model-error spectrum on the whole grid.
    method : {"low-rank", "projected", "full"}
        How each perturbed problem is solved: the low-rank update (default), a fresh solve of
        the projected problem, or a fresh dense solve (same numbers; for checks).

    Returns
    -------
    dict
        ``delta_p`` (P, n_p), ``fit_error`` (P,) (largest relative misfit over the entries at
        the point), ``tau`` (P,), ``perp_ratio`` (P,), ``singular`` (P,) bool, ``coefficients``
        (P, 2 q r): the weights of the spanning realisations.

    Examples
    --------
    >>> z = np.exp(1j * np.linspace(0, np.pi, 60))
    >>> prob = matrix_realization_problem(z, [[[0.3, 0.1], [1.0, 0.2]]], [1.0, -1.2, 0.5])
    >>> ge = np.zeros((60, 1, 2), complex); ge[[10, 20]] = [[0.01 + 0.02j, 0.01]], [[-0.03j, 0]]
    >>> res = realize_matrix_points(prob, [10, 20], ge)
    >>> bool(np.all(res["fit_error"] < 1e-9))
    True
    """
    solve = {
        "low-rank": realize_matrix_deltas,
        "projected": realize_matrix_deltas_projected,
        "full": realize_matrix_deltas_full,
    }.get(method)
    if solve is None:
        raise ValueError(f"unknown method {method!r}")
    idx = np.atleast_1d(np.asarray(indices, dtype=np.int64))
    q, r = problem.outputs, problem.inputs
    E = q * r
    P = idx.size
    ge = np.asarray(g_e, dtype=complex).reshape(-1, E)[idx]  # (P, E)
    zi = problem.z[idx]
    D0 = np.polyval(problem.den0, zi)
    N0 = problem.g0[idx] * D0[:, None]
    ghat = problem.g0[idx] + ge

    dp1 = solve(problem, idx, ge.reshape(P, 1, q, r))[:, 0]  # Eq. 12-13
    dD1, dN1 = _model_change(problem, dp1[:, None], zi)
    # Eq. 14 without cancellation, per entry.
    dg = (dN1[:, 0] * D0[:, None] - N0 * dD1) / (D0 * (D0 + dD1[:, 0]))[:, None]
    vec = lambda c: np.concatenate([c.real, c.imag], axis=-1)  # noqa: E731
    dgv, gev = vec(dg), vec(ge)  # (P, 2E)
    n2 = np.sum(dgv**2, axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        tau = np.where(n2 > 0, np.sum(gev * dgv, axis=1) / n2, 0.0)
    perp = gev - tau[:, None] * dgv  # Fig. 2, in R^(2qr)
    # Further directions: an orthonormal basis of the complement of {dg, perp}, |g_e| long.
    dirs = [perp]
    if E > 1:
        extra = np.zeros((P, 2 * E - 2, 2 * E))
        for pnum in range(P):
            span = np.stack([dgv[pnum], perp[pnum]], axis=1)
            Qfull = np.linalg.qr(np.hstack([span, np.eye(2 * E)]), mode="complete")[0]
            extra[pnum] = Qfull[:, 2:].T * np.linalg.norm(gev[pnum])
        dirs.append(extra.transpose(1, 0, 2).reshape(-1, 2 * E))
    D = np.concatenate([d.reshape(-1, P, 2 * E) for d in dirs], axis=0).transpose(1, 0, 2)
    dcomplex = (D[..., :E] + 1j * D[..., E:]).reshape(P, -1, q, r)
    dps = np.concatenate([dp1[:, None], solve(problem, idx, dcomplex)], axis=1)  # (P, 2E, n_p)

    # Eq. 17 for every entry: c0 + sum_k mu_k c_k = 0, real and imaginary parts.
    dDk, dNk = _model_change(problem, dps, zi)
    c0 = ge * D0[:, None]  # (P, E)
    ck = ghat[:, None, :] * dDk[..., None] - dNk  # (P, K, E)
    Amat = np.concatenate([ck.real, ck.imag], axis=2).transpose(0, 2, 1)  # (P, 2E, K)
    rhs = -np.concatenate([c0.real, c0.imag], axis=1)
    mu = np.zeros((P, 2 * E))
    singular = np.zeros(P, dtype=bool)
    for pnum in range(P):
        s = np.linalg.svd(Amat[pnum], compute_uv=False)
        if not np.all(np.isfinite(s)) or s[-1] <= _SINGULAR * s[0]:
            singular[pnum] = True
            continue
        mu[pnum] = np.linalg.solve(Amat[pnum], rhs[pnum])
    dp = np.einsum("pk,pkn->pn", mu, dps)  # Eq. 18
    dD, dN = _model_change(problem, dp[:, None], zi)
    fit = (N0 + dN[:, 0]) / (D0 + dD[:, 0])[:, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        fit_error = np.max(np.abs(fit - ghat), axis=1) / np.max(np.abs(ghat), axis=1)
        perp_ratio = np.linalg.norm(perp, axis=1) / np.linalg.norm(gev, axis=1)
    singular |= ~np.isfinite(fit_error) | ~np.all(np.isfinite(dp), axis=1)
    return {
        "delta_p": dp,
        "fit_error": fit_error,
        "tau": tau,
        "perp_ratio": perp_ratio,
        "singular": singular,
        "coefficients": mu,
    }
