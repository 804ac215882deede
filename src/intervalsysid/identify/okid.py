"""Observer/Kalman filter identification (OKID): Markov parameters from input/output data.

docs/method.md, section 1 (Juang, Phan, Horta and Longman, 1993).  With ``v(k) = [u(k); y(k)]``
and observer order ``p``, the observer Markov parameters ``Ybar_i`` solve, in the least-
squares sense over ``k = p .. N-1``,

    y(k) = D u(k) + sum_{i=1..p} Ybar_i v(k-i),

and the system Markov parameters follow from ``Ybar_i = [Ybar_i^(1), Ybar_i^(2)]``
(u- and y-columns) by the recursion

    Y_0 = D,   Y_k = Ybar_k^(1) + sum_{i=1..min(k,p)} Ybar_i^(2) Y_{k-i}

(``Ybar_k^(1) = 0`` for ``k > p``).  Two numerical choices are ours:

- The columns are scaled to unit RMS per channel before the fit, because outputs and
  inputs may differ by many orders of magnitude (1e-8 against 1 in the Mini-Mast), and the
  Markov parameters are unscaled at the end.
- The regression is never formed whole: it is reduced block by block by QR, so memory stays
  at one block (about 64k rows) whatever ``N`` is, and the least-squares problem is solved
  from the triangular factor (no normal equations).  The ``D`` columns come last, so the
  strictly proper fit (``D = 0``) is the leading block of the same factor.
- For the many re-identifications of a bootstrap, ``solver="gram"`` builds the same
  triangular factor from the Gram matrix of the regression instead: every column is a
  lagged copy of one signal, so the Gram matrix follows from ``(r + q)^2 (p + 1)`` inner
  products and a recursion along its diagonals (``O(N p)`` work instead of the QR's
  ``O(N p^2)``), and its Cholesky factor is the QR's ``R``.  Squaring the condition number
  is harmless while it is small; above :data:`GRAM_CONDITION_LIMIT` (noise-free or
  nearly collinear data) the QR is used after all.
- The recursion is the impulse response of the ARX model the fit estimated.  On noisy
  records with many outputs (the DaISy flexible structure at 2 x 4 and beyond) that ARX
  model can have roots outside the unit circle that are (nearly) cancelled in its transfer
  function: exactly cancelled they would not show, but in floating point the recursion grows
  like ``|lambda|^k`` and swamps the Hankel matrix (one or two singular values "above rounding
  level", unstable ERA models).  When the ARX model has such roots,
  :func:`causal_system_markov` is used instead: the impulse response of its stable part,
  separated by an ordered Schur form, which is what the model's frequency response on the
  unit circle determines as a causal sequence (docs/method.md, section 1).  A stable ARX model
  (the usual single-channel case) keeps the recursion, bit for bit.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError

__all__ = [
    "DEFAULT_OKID_UNKNOWNS",
    "GRAM_CONDITION_LIMIT",
    "OKIDResult",
    "arx_system",
    "causal_system_markov",
    "default_observer_order",
    "okid",
    "system_markov",
]

_BLOCK_ROWS = 1 << 16

# Singular values of the (scaled) triangular factor below this fraction of the largest are
# treated as zero; they appear only for noise-free data, where the observer is not unique.
_RCOND = 1e-11

#: Largest condition number of the (scaled) regression for which ``solver="gram"`` keeps
#: its Cholesky factor: the normal equations then lose at most about ``eps * 1e10 = 2e-6``
#: relative (measured: 1.4e-10 on the flexible structure's 2 x 28 record, condition
#: 1.06e4), far below any spread a bootstrap measures.  Above it the QR is used.
GRAM_CONDITION_LIMIT = 1e5

#: Most unknowns per output the *default* observer order spends on memory beyond
#: ``4 ceil(m / q)`` lags (see :func:`default_observer_order`).
DEFAULT_OKID_UNKNOWNS = 400


def default_observer_order(order: int, outputs: int, samples: int, inputs: int = 1) -> int:
    """The observer order used when none is given.

    Four times the number of output blocks needed to observe ``order`` states (``p q >= m``
    is the minimum for a deadbeat observer; noisy data need a longer observer to approach
    the Kalman filter), and at least 10; then, where that is more, up to twice the order as
    long as the least squares keeps at most :data:`DEFAULT_OKID_UNKNOWNS` unknowns per output;
    always small enough that the least squares stays overdetermined by a factor of 10.  The
    "twice the order" matters with many outputs only: the Kalman filter of a lightly damped
    structure needs a memory of its slowest mode whatever the number of sensors (on the modal
    benchmark at 2 x 6 and order 10, ``p = 10`` gives the slowest mode 3.2 % damping for a
    true 2.0 %, ``p = 20`` 2.08 %; docs/mimo.md), and the unknowns cap keeps 28 sensors
    affordable (the cost grows as ``N (p (r + q))^2`` and every bootstrap redraw pays it).
    With one output ``4 m >= 2 m``: the rule is the single-channel one, unchanged.

    Examples
    --------
    >>> default_observer_order(6, 1, 2000)
    24
    >>> default_observer_order(10, 6, 4096, inputs=2)
    20
    >>> default_observer_order(20, 28, 8523, inputs=2)
    13
    """
    minimum = -(-order // outputs)
    budget = DEFAULT_OKID_UNKNOWNS // (inputs + outputs)
    p = max(4 * minimum, 10, min(2 * order, budget))
    per_lag = inputs + outputs
    # Keep (N - p) >= 10 * (unknowns per output) = 10 * (r + p (r + q)).
    cap = (samples - 10 * inputs) // (10 * per_lag + 1)
    return int(max(min(p, cap), minimum))


@dataclass(frozen=True)
class OKIDResult:
    """Observer and system Markov parameters estimated from one record.

    Attributes
    ----------
    observer_markov : ndarray, shape (p + 1, q, r + q)
        ``[D, 0]`` at index 0, then ``Ybar_i = [Ybar_i^(1), Ybar_i^(2)]``.
    observer_order : int
        ``p``.
    feedthrough : bool
        Whether ``D`` was estimated (False: ``D = 0`` imposed, strictly proper).
    residual_rms : ndarray, shape (q,)
        RMS of the one-step prediction residual per output channel.
    d_std : ndarray or None, shape (q, r)
        Standard error of the ``D`` estimate (when estimated), for a significance check.
    rank : int
        Numerical rank of the regression (full rank unless the data are noise-free and
        the observer order exceeds what the data determine).
    unknowns : int
        Number of regression coefficients per output.
    condition : float
        Condition number of the (column-scaled) regression.
    samples : int
        Record length ``N`` (0: unknown).
    growth : float
        How much the output grows over the record: the RMS of its last tenth over that of
        its first tenth, largest over the channels (1 for a stationary record).
    """

    observer_markov: NDArray[np.float64]
    observer_order: int
    feedthrough: bool
    residual_rms: NDArray[np.float64]
    d_std: NDArray[np.float64] | None
    rank: int
    unknowns: int
    condition: float = 1.0
    samples: int = 0
    growth: float = 1.0

    @property
    def D(self) -> NDArray[np.float64]:
        """The direct feedthrough estimate, shape ``(q, r)``."""
        q = self.observer_markov.shape[1]
        r = self.observer_markov.shape[2] - q
        return self.observer_markov[0, :, :r]

    @functools.cached_property
    def arx_radius(self) -> float:
        """Largest modulus of the ARX model's roots (its poles: below 1 when stable)."""
        A = arx_system(self.observer_markov)[0]
        return float(np.max(np.abs(np.linalg.eigvals(A)), initial=0.0))

    @property
    def plausible_radius(self) -> float:
        """The largest ARX root modulus a mode of the recorded system can have.

        A mode ``lambda`` excited over ``N`` samples grows by ``|lambda|^N``; a record that
        grows by ``growth`` shows at most that, with two decades of margin: roots beyond
        ``(100 max(growth, 1))^(1/N)`` would have blown the record up and belong to the ARX
        model's fit of the noise, not to the system (1.23 and 3.06 on the DaISy flexible
        structure, against 1.0012 for its 8523 samples).  A genuinely unstable mode (the
        stress test's 1.0005 over 2000 samples) stays.
        """
        if self.samples <= 0:
            return 1.0
        return float((100.0 * max(self.growth, 1.0)) ** (1.0 / self.samples))

    def markov(self, count: int) -> NDArray[np.float64]:
        """System Markov parameters ``Y_0 .. Y_count``.

        The recursion of :func:`system_markov` when every ARX root is a plausible mode of
        the recorded system (:attr:`plausible_radius`; a stable ARX model always), otherwise
        the impulse response of its part inside that radius (:func:`causal_system_markov`).
        """
        radius = max(self.plausible_radius, 1.0)
        if self.arx_radius < radius:
            return system_markov(self.observer_markov, count)
        return causal_system_markov(self.observer_markov, count, radius)


def system_markov(observer_markov: ArrayLike, count: int) -> NDArray[np.float64]:
    """System Markov parameters from observer Markov parameters (docs/method.md, section 1).

    Parameters
    ----------
    observer_markov : array_like, shape (p + 1, q, r + q)
        Index 0 holds ``[D, anything]``; index ``i >= 1`` holds ``Ybar_i``.
    count : int
        Highest index ``k`` wanted.

    Returns
    -------
    ndarray, shape (count + 1, q, r)

    Examples
    --------
    A first-order system y(k) = 0.5 y(k-1) + u(k-1) has Ybar_1 = [1, 0.5]:

    >>> ybar = np.array([[[0.0, 0.0]], [[1.0, 0.5]]])
    >>> system_markov(ybar, 4)[:, 0, 0].tolist()
    [0.0, 1.0, 0.5, 0.25, 0.125]
    """
    obs = np.asarray(observer_markov, dtype=float)
    p = obs.shape[0] - 1
    q = obs.shape[1]
    r = obs.shape[2] - q
    ybar_u = obs[1:, :, :r]  # (p, q, r)
    ybar_y = obs[1:, :, r:]  # (p, q, q)
    Y = np.zeros((count + 1, q, r))
    Y[0] = obs[0, :, :r]
    if q == 1 and count >= 1:
        # One output: a scalar recursion per input, i.e. an all-pole filter of the
        # sequence D, Ybar_1^(1), ..., Ybar_p^(1) (a fifth of a bootstrap redraw's time
        # went to the loop below).
        from scipy.signal import lfilter

        drive = np.zeros((count + 1, r))
        drive[0] = obs[0, 0, :r]
        k_max = min(p, count)
        drive[1 : k_max + 1] = ybar_u[:k_max, 0, :]
        Y[:, 0, :] = lfilter([1.0], np.r_[1.0, -ybar_y[:, 0, 0]], drive, axis=0)
        return Y
    for k in range(1, count + 1):
        lags = min(k, p)
        # sum_{i=1..lags} Ybar_i^(2) Y_{k-i}
        acc = np.einsum("iab,ibc->ac", ybar_y[:lags], Y[k - 1 :: -1][:lags]) if lags else 0.0
        Y[k] = (ybar_u[k - 1] if k <= p else 0.0) + acc
    return Y


def arx_system(
    observer_markov: ArrayLike,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """The ARX model behind the observer Markov parameters as a state space ``(A, B, C, D)``.

    Block observer form of order ``p q``: ``x_1(k+1) = x_2(k) + Ybar_1 v(k)``, ...,
    ``x_p(k+1) = Ybar_p v(k)``, ``y(k) = x_1(k) + D u(k)`` with ``v = [u; y]``, the
    ``y``-feedback closed: ``A = Abar + Bbar^(2) C``, ``B = Bbar^(1) + Bbar^(2) D``.  Its
    Markov parameters ``C A^(k-1) B`` are the recursion of :func:`system_markov`, and its
    eigenvalues are the ARX roots.

    Examples
    --------
    >>> ybar = np.array([[[0.0, 0.0]], [[1.0, 0.5]]])
    >>> A, B, C, D = arx_system(ybar)
    >>> A.tolist(), B.tolist()
    ([[0.5]], [[1.0]])
    """
    obs = np.asarray(observer_markov, dtype=float)
    p = obs.shape[0] - 1
    q = obs.shape[1]
    r = obs.shape[2] - q
    n = p * q
    A = np.zeros((n, n))
    if p > 1:
        A[: n - q, q:] = np.eye(n - q)
    Bbar = obs[1:].reshape(n, r + q)  # rows: Ybar_1, ..., Ybar_p stacked
    C = np.zeros((q, n))
    C[:, :q] = np.eye(q)
    D = obs[0, :, :r].copy()
    A[:, :q] += Bbar[:, r:]
    B = Bbar[:, :r] + Bbar[:, r:] @ D
    return A, B, C, D


def causal_system_markov(
    observer_markov: ArrayLike, count: int, radius: float = 1.0
) -> NDArray[np.float64]:
    """Markov parameters of the stable part of the ARX model (its causal impulse response).

    The ARX state space (:func:`arx_system`) is brought to real Schur form with the roots
    inside the circle of ``radius`` (the unit circle by default) first,
    ``A = Q [[T11, T12], [0, T22]] Q^T``, and decoupled by the Sylvester equation
    ``T11 X - X T22 = -T12``; the kept part ``(T11, B1 - X B2, C Q1)`` gives
    ``Y_k = C Q1 T11^(k-1) (B1 - X B2)``.  The rest is dropped: on the unit circle an
    unstable part is an anti-causal sequence, not a response of a stable system.  With a stable ARX
    model this equals :func:`system_markov` up to rounding.

    Examples
    --------
    y(k) = 0.5 y(k-1) + u(k-1) has a stable ARX model: the same as the recursion.

    >>> ybar = np.array([[[0.0, 0.0]], [[1.0, 0.5]]])
    >>> np.round(causal_system_markov(ybar, 4)[:, 0, 0], 12).tolist()
    [0.0, 1.0, 0.5, 0.25, 0.125]
    """
    A, B, C, D = arx_system(observer_markov)
    q, r = D.shape
    r2 = float(radius) ** 2
    T, Q, ns = sla.schur(A, output="real", sort=lambda re, im: re * re + im * im < r2)
    Y = np.zeros((count + 1, q, r))
    Y[0] = D
    if ns == 0:
        return Y
    Bq = Q.T @ B
    B1, B2 = Bq[:ns], Bq[ns:]
    if ns < A.shape[0]:
        X = sla.solve_sylvester(T[:ns, :ns], -T[ns:, ns:], -T[:ns, ns:])
        B1 = B1 - X @ B2
    Cs = C @ Q[:, :ns]
    T11 = T[:ns, :ns]
    state = B1
    for k in range(1, count + 1):
        Y[k] = Cs @ state
        state = T11 @ state
    return Y


def okid(
    u: ArrayLike,
    y: ArrayLike,
    observer_order: int,
    feedthrough: bool = True,
    solver: str = "qr",
) -> OKIDResult:
    """Least-squares observer Markov parameters of order ``p`` (multi-channel).

    Parameters
    ----------
    u : array_like, shape (N, r)
    y : array_like, shape (N, q)
    observer_order : int
        ``p >= 1``; the model order the result can support is at most ``p q``.
    feedthrough : bool
        Estimate ``D`` (True) or impose ``D = 0`` (strictly proper model).
    solver : {"qr", "gram"}
        How the triangular factor of the regression is obtained: block QR of the data
        (the default) or, faster on long records, the Cholesky factor of its Gram matrix
        built from lagged inner products, with the QR as fallback beyond
        :data:`GRAM_CONDITION_LIMIT`.  Both give the same estimate to about ``1e-8``.

    Returns
    -------
    OKIDResult

    Raises
    ------
    InputError
        When ``p < 1`` or the record is too short for ``p``.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> u = rng.standard_normal((400, 1))
    >>> y = np.zeros((400, 1))
    >>> for k in range(1, 400):
    ...     y[k] = 0.5 * y[k - 1] + 2.0 * u[k - 1]
    >>> res = okid(u, y, observer_order=2, feedthrough=False)
    >>> np.round(res.markov(3)[:, 0, 0], 10).tolist()
    [0.0, 2.0, 1.0, 0.5]
    """
    u = np.asarray(u, dtype=float)
    y = np.asarray(y, dtype=float)
    if u.ndim == 1:
        u = u[:, None]
    if y.ndim == 1:
        y = y[:, None]
    N, r = u.shape
    q = y.shape[1]
    p = int(observer_order)
    if p < 1:
        raise InputError(f"observer order {p} must be at least 1: pass --observer-order P")
    n_lag = p * (r + q)
    n_theta = n_lag + (r if feedthrough else 0)
    rows = N - p
    if rows < 2 * n_theta:
        raise InputError(
            f"{N} samples are too few for observer order {p}: the OKID least squares has "
            f"{n_theta} unknowns per output and needs at least {2 * n_theta + p} samples; "
            "lower --observer-order (and --order) or supply a longer record"
        )

    su = _rms(u)
    sy = _rms(y)
    us = u / su
    ys = y / sy

    if solver not in ("qr", "gram"):
        raise InputError(f"unknown OKID solver '{solver}': use 'qr' or 'gram'")
    # Column layout: [v(k-1), ..., v(k-p)] with v = [u; y], then u(k) (the D block), then y(k).
    solved = None
    if solver == "gram":
        R = _gram_factor(np.hstack([us, ys]), p)
        if R is not None:
            solved = _solve_factor(R, n_lag, n_theta, r)
            if solved[3] > GRAM_CONDITION_LIMIT:
                solved = None
    if solved is None:
        solved = _solve_factor(_qr_factor(us, ys, p), n_lag, n_theta, r)
    theta, resid_ss, rank, condition, R11 = solved

    obs = np.zeros((p + 1, q, r + q))
    for i in range(1, p + 1):
        c = (i - 1) * (r + q)
        obs[i] = theta[c : c + r + q].T
    d_std = None
    if feedthrough:
        obs[0, :, :r] = theta[n_lag : n_lag + r].T
        # Standard error of D from the triangular factor: sigma^2 * diag((R11^T R11)^-1).
        dof = max(rows - n_theta, 1)
        sigma2 = resid_ss / dof  # per output, scaled units
        try:
            Rinv = sla.solve_triangular(R11, np.eye(n_theta), check_finite=False)
            var_rows = np.sum(Rinv[n_lag : n_lag + r] ** 2, axis=1)  # (r,)
        except (np.linalg.LinAlgError, ValueError):
            var_rows = np.full(r, np.inf)
        with np.errstate(invalid="ignore", over="ignore"):
            d_std_scaled = np.sqrt(np.outer(sigma2, var_rows))  # (q, r)
        d_std = d_std_scaled * sy[:, None] / su[None, :]

    # Back to physical units: Ybar1 maps scaled u to scaled y, Ybar2 scaled y to scaled y.
    obs[:, :, :r] *= sy[None, :, None] / su[None, None, :]
    obs[:, :, r:] *= sy[None, :, None] / sy[None, None, :]
    residual_rms = np.sqrt(resid_ss / rows) * sy
    tenth = max(N // 10, 1)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratios = np.sqrt(np.mean(y[-tenth:] ** 2, axis=0) / np.mean(y[:tenth] ** 2, axis=0))
    growth = float(np.nanmax(np.where(np.isfinite(ratios), ratios, np.inf), initial=1.0))
    return OKIDResult(
        observer_markov=obs,
        observer_order=p,
        feedthrough=feedthrough,
        residual_rms=residual_rms,
        d_std=d_std,
        rank=rank,
        unknowns=n_theta,
        condition=condition,
        samples=N,
        growth=growth,
    )


def _qr_factor(us: NDArray[np.float64], ys: NDArray[np.float64], p: int) -> NDArray[np.float64]:
    """Triangular factor of the whole regression ``[lags, u(k), y(k)]`` by block QR."""
    N, r = us.shape
    q = ys.shape[1]
    n_lag = p * (r + q)
    n_cols = n_lag + r + q
    R: NDArray[np.float64] | None = None
    for start in range(p, N, _BLOCK_ROWS):
        stop = min(start + _BLOCK_ROWS, N)
        block = np.empty((stop - start, n_cols))
        for i in range(1, p + 1):
            c = (i - 1) * (r + q)
            block[:, c : c + r] = us[start - i : stop - i]
            block[:, c + r : c + r + q] = ys[start - i : stop - i]
        block[:, n_lag : n_lag + r] = us[start:stop]
        block[:, n_lag + r :] = ys[start:stop]
        stacked = block if R is None else np.vstack([R, block])
        R = sla.qr(stacked, mode="r", overwrite_a=True, check_finite=False)[0][:n_cols]
    assert R is not None
    return R


_GRAM_BLOCK = 16384
"""Samples per block of the Gram matrix's lag sums (a block of a few channels fits the cache)."""


def _gram_factor(v: NDArray[np.float64], p: int) -> NDArray[np.float64] | None:
    """The same triangular factor as :func:`_qr_factor`, from the Gram matrix.

    ``v`` holds the scaled signals ``[u, y]`` (``N x c``).  With
    ``S[a, i, b, j] = sum_{k=p}^{N-1} v_a(k-i) v_b(k-j)``, the lag-0 sums are inner
    products, and a shift of both lags by one moves the window by one sample:
    ``S[a, i+1, b, j+1] = S[a, i, b, j] + v_a(p-1-i) v_b(p-1-j) - v_a(N-1-i) v_b(N-1-j)``.
    Returns None when the Gram matrix is not numerically positive definite.
    """
    N, c = v.shape
    S = np.empty((p + 1, p + 1, c, c))  # S[i, j, a, b]
    # The lag-0 sums block by block, channels as contiguous rows: each block and its lagged
    # windows stay in the cache for all p + 1 lags (six times faster on a million samples
    # than p + 1 passes over the whole record).
    vt = np.ascontiguousarray(v.T)
    S0 = np.zeros((p + 1, c, c))
    for start in range(p, N, _GRAM_BLOCK):
        stop = min(start + _GRAM_BLOCK, N)
        block = vt[:, start:stop]
        for j in range(p + 1):
            S0[j] += block @ vt[:, start - j : stop - j].T
    for j in range(p + 1):
        S[0, j] = S0[j]
        S[j, 0] = S0[j].T
    early = v[p - 1 :: -1][:p]  # v(p-1-i), i = 0..p-1
    late = v[N - 1 : N - 1 - p : -1]  # v(N-1-i), i = 0..p-1
    corr = np.einsum("ia,jb->ijab", early, early) - np.einsum("ia,jb->ijab", late, late)
    for i in range(p):
        S[i + 1, 1:] = S[i, :-1] + corr[i, :]
    # Column order of the regression: lags 1..p (each [u; y]), then lag 0.
    lags = np.r_[np.repeat(np.arange(1, p + 1), c), np.zeros(c, dtype=int)]
    chans = np.tile(np.arange(c), p + 1)
    G = S[lags[:, None], lags[None, :], chans[:, None], chans[None, :]]
    try:
        R = sla.cholesky(G, lower=False, check_finite=False)
    except np.linalg.LinAlgError:
        return None
    return R if np.all(np.isfinite(R)) and np.all(np.diag(R) > 0) else None


def _solve_factor(
    R: NDArray[np.float64], n_lag: int, n_theta: int, r: int
) -> tuple[NDArray[np.float64], NDArray[np.float64], int, float, NDArray[np.float64]]:
    """Estimate, residual sum of squares, rank, condition and ``R11`` from the factor."""
    R11 = R[:n_theta, :n_theta]
    R12 = R[:n_theta, n_lag + r :]
    # Residual of the fit: the part of the output columns orthogonal to the regressors.
    resid_ss = np.sum(R[n_theta:, n_lag + r :] ** 2, axis=0)
    theta, rank, condition = _solve_triangular_ls(R11, R12)
    return theta, resid_ss, rank, condition, R11


def _rms(a: NDArray[np.float64]) -> NDArray[np.float64]:
    s = np.sqrt(np.mean(a**2, axis=0))
    return np.where(s > 0, s, 1.0)


def _solve_triangular_ls(
    R11: NDArray[np.float64], R12: NDArray[np.float64]
) -> tuple[NDArray[np.float64], int, float]:
    """Minimum-norm solution of ``R11 x = R12`` with small singular values dropped.

    An SVD of the small triangular factor costs nothing next to the QR of the data, and it
    handles the rank-deficient noise-free case, where back substitution would amplify
    rounding along the observer's free directions.
    """
    x, _, rank, sv = sla.lstsq(R11, R12, cond=_RCOND, check_finite=False)
    cond = float(sv[0] / sv[-1]) if sv.size and sv[-1] > 0 else float("inf")
    return x, int(rank), cond
