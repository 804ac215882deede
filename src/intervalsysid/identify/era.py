"""Eigensystem realisation algorithm (ERA) and the modal table (docs/method.md, section 1).

From Markov parameters ``Y_k`` (``Y_0 = D``) the block Hankel matrices

    H(0)_{ij} = Y_{i+j+1},   H(1)_{ij} = Y_{i+j+2},   i < rows, j < cols

give ``H(0) = U S V^T``; truncated to order ``m``, ``P = U_m S_m^(1/2)`` and
``Q = S_m^(1/2) V_m^T`` are the observability and controllability factors and

    A = S_m^(-1/2) U_m^T H(1) V_m S_m^(-1/2),  B = Q[:, :r],  C = P[:q, :],  D = Y_0

(Juang and Pappa, 1985).  The full list of Hankel singular values is the user's evidence
for the order.  The modal table adds, per mode, the frequency and damping of the pole and
three quality indicators users of ERA expect: EMAC, MPC and the modal singular value
(see :func:`modal_table`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError
from ..interval.poles import continuous_pole, damping_ratio, natural_frequency

__all__ = [
    "MAX_HANKEL_SIZE",
    "ERAResult",
    "Mode",
    "default_hankel_shape",
    "era",
    "era_orders",
    "modal_table",
]

# Singular values below this fraction of the largest are rounding, not states.
_RANK_TOLERANCE = 1e-13


MAX_HANKEL_SIZE = 5000
"""Most rows or columns of the ERA Hankel matrix (its SVD then takes about a minute)."""


def default_hankel_shape(
    order: int, outputs: int, inputs: int, observer_order: int = 0
) -> tuple[int, int]:
    """Default block rows and block columns of ``H(0)``.

    Ten times the order in each direction, at least twice the OKID observer order, and at
    least 20, whatever the number of channels; the rows are capped at
    ``MAX_HANKEL_SIZE / outputs`` and the columns at ``MAX_HANKEL_SIZE / inputs`` (never below
    what the order needs).  A Hankel matrix much larger than the order averages the noise in
    the Markov parameters over many lags (Juang's guidance is rows ``>= 10 m / q``); a window
    shorter than about ``2 p`` lags throws away what an observer of order ``p`` determined.
    The window is the same number of *lags* with one sensor or 28: lightly damped structures
    need a long window in time, which dividing by the number of channels would shorten (on
    the DaISy flexible structure at 2 x 4 and order 20, 50 x 100 blocks give a cross-validated
    fit of 75 %, 200 x 200 blocks 84 %, docs/mimo.md).  Measured on the Mini-Mast benchmark
    (``docs/identification.md``): with ``p = 24``, 30 block rows give a median pole error of
    2.1e-4, 60 give 2.0e-4, 20 give 4.1e-4.

    Examples
    --------
    >>> default_hankel_shape(6, 1, 1)
    (60, 60)
    >>> default_hankel_shape(6, 1, 1, observer_order=48)
    (96, 96)
    >>> default_hankel_shape(20, 28, 2)
    (178, 200)
    """
    base = max(10 * int(order), 2 * int(observer_order), 20)
    rows = max(min(base, MAX_HANKEL_SIZE // max(outputs, 1)), -(-order // max(outputs, 1)))
    cols = max(min(base, MAX_HANKEL_SIZE // max(inputs, 1)), -(-order // max(inputs, 1)))
    return rows, cols


@dataclass(frozen=True)
class ERAResult:
    """A realisation of order ``m`` and what it was made from.

    Attributes
    ----------
    A, B, C, D : ndarray
        The realised model (balanced in the Hankel sense).
    hankel_singular_values : ndarray
        All singular values of ``H(0)``, descending.
    rows, cols : int
        Block rows and block columns of ``H(0)``.
    observability, controllability : ndarray
        ``P`` (rows q x m) and ``Q`` (m x cols r), kept for the modal indicators.
    """

    A: NDArray[np.float64]
    B: NDArray[np.float64]
    C: NDArray[np.float64]
    D: NDArray[np.float64]
    hankel_singular_values: NDArray[np.float64]
    rows: int
    cols: int
    observability: NDArray[np.float64]
    controllability: NDArray[np.float64]

    @property
    def order(self) -> int:
        return int(self.A.shape[0])


def era(
    markov: ArrayLike,
    order: int,
    rows: int | None = None,
    cols: int | None = None,
    observer_order: int = 0,
) -> ERAResult:
    """Realise ``order`` states from Markov parameters.

    Parameters
    ----------
    markov : array_like, shape (L + 1, q, r)
        ``Y_0 = D, Y_1, ..., Y_L`` with ``L >= rows + cols``.
    order : int
        ``m``.
    rows, cols : int, optional
        Block rows/columns of ``H(0)`` (default :func:`default_hankel_shape`).
    observer_order : int
        The OKID observer order behind the Markov parameters (sets the default shape).

    Raises
    ------
    InputError
        When ``order`` is not positive, larger than the Hankel matrix, or larger than the
        number of singular values above rounding level.

    Examples
    --------
    >>> Y = np.array([0.0] + [0.5 ** (k - 1) for k in range(1, 50)])[:, None, None]
    >>> res = era(Y, 1, rows=20, cols=20)
    >>> round(float(res.A[0, 0]), 12)
    0.5
    """
    return era_orders(markov, [order], rows, cols, observer_order)[0]


def era_orders(
    markov: ArrayLike,
    orders: Sequence[int],
    rows: int | None = None,
    cols: int | None = None,
    observer_order: int = 0,
    clip: bool = False,
) -> list[ERAResult]:
    """Realisations of several orders from one Hankel matrix and one SVD (in ``orders``' order).

    What a stabilisation diagram needs: the realisation of order ``m`` is the leading ``m``
    singular triplets of the same ``H(0)``, so the orders cost one SVD.  The default shape
    is :func:`default_hankel_shape` of the largest order.  With ``clip``, orders above the
    number of singular values above rounding level are left out instead of refused.

    Examples
    --------
    >>> Y = np.array([0.0] + [0.5 ** (k - 1) + (-0.3) ** (k - 1) for k in range(1, 50)])
    >>> [r.order for r in era_orders(Y[:, None, None], [1, 2], rows=20, cols=20)]
    [1, 2]
    """
    Y = np.asarray(markov, dtype=float)
    _, q, r = Y.shape
    ms = [_check_order(m) for m in orders]
    if not ms:
        raise InputError("no model order given: pass at least one order")
    top = max(ms)
    d_rows, d_cols = default_hankel_shape(top, q, r, observer_order)
    rows = d_rows if rows is None else int(rows)
    cols = d_cols if cols is None else int(cols)
    if rows * q < top or cols * r < top:
        raise InputError(
            f"order {top} needs a Hankel matrix of at least {top} rows and columns, but "
            f"{rows} x {cols} blocks give {rows * q} x {cols * r}: enlarge the Hankel matrix"
        )
    if Y.shape[0] < rows + cols + 1:
        raise ValueError(f"ERA needs Y_0..Y_{rows + cols}, got {Y.shape[0]} Markov parameters")
    H0 = _block_hankel(Y, 1, rows, cols)
    H1 = _block_hankel(Y, 2, rows, cols)
    s, Vt, left = _hankel_svd(H0)
    if s[0] == 0 or not np.isfinite(s[0]):
        raise InputError(
            "the Markov parameters are all zero: the output does not respond to the input; "
            "check that the right input and output channels are chosen"
        )
    supported = int(np.sum(s > _RANK_TOLERANCE * s[0]))
    if clip and any(m <= supported for m in ms):
        ms = [m for m in ms if m <= supported]
        top = max(ms)
    if top > supported:
        raise InputError(
            f"order {top} is above what the data support: only {supported} Hankel singular "
            f"values exceed rounding level (s_{supported + 1}/s_1 = "
            f"{s[supported] / s[0]:.1e}); lower --order to at most {supported}"
        )
    U_top = left(top)
    out = []
    for m in ms:
        sq = np.sqrt(s[:m])
        Um = U_top[:, :m]
        P = Um * sq
        Qc = sq[:, None] * Vt[:m]
        A = (Um.T @ H1 @ Vt[:m].T) / np.outer(sq, sq)
        out.append(
            ERAResult(
                A=A,
                B=Qc[:, :r].copy(),
                C=P[:q].copy(),
                D=Y[0].copy(),
                hankel_singular_values=s,
                rows=rows,
                cols=cols,
                observability=P,
                controllability=Qc,
            )
        )
    return out


def _hankel_svd(
    H: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64], Callable[[int], NDArray[np.float64]]]:
    """Singular values, right singular vectors and ``m -> U[:, :m]`` of ``H``.

    A Hankel matrix of many outputs is tall (4984 x 400 for the flexible structure's 28
    outputs and 2 inputs): the SVD of its triangular factor (R-SVD) gives the same values
    and ``V``, and the leading left vectors follow as ``H V_m / s_m`` (while
    ``s_m / s_1 >= 1e-6``), in 60 % of the thin SVD's time (a bootstrap does it a hundred
    times).  Other shapes (one output and one input) take the thin SVD as before.
    """
    rows, cols = H.shape
    if rows < 2 * cols:
        U, s, Vt = np.linalg.svd(H, full_matrices=False)
        return s, Vt, lambda m: U[:, :m]
    R = sla.qr(H, mode="r", check_finite=False)[0][:cols]
    _, s, Vt = np.linalg.svd(R)

    def left(m: int) -> NDArray[np.float64]:
        if s[m - 1] < _RSVD_RATIO * s[0]:
            # H V / s loses eps s_1 / s_m of accuracy: the thin SVD for nearly singular H.
            return np.linalg.svd(H, full_matrices=False)[0][:, :m]
        return (H @ Vt[:m].T) / s[:m]

    return s, Vt, left


_RSVD_RATIO = 1e-6
"""``s_m / s_1`` below which the left singular vectors are taken from a thin SVD."""


def _check_order(order: int) -> int:
    try:
        m = int(order)
    except (TypeError, ValueError) as exc:
        raise InputError(f"order {order!r} is not an integer: pass --order M with M >= 1") from exc
    if m != order or m < 1:
        raise InputError(f"order {order!r} must be a positive integer: pass --order M with M >= 1")
    return m


def _block_hankel(Y: NDArray[np.float64], shift: int, rows: int, cols: int) -> NDArray[np.float64]:
    _, q, r = Y.shape
    # idx[i, j] = i + j + shift; gather once and reorder to (rows q) x (cols r).
    idx = np.arange(rows)[:, None] + np.arange(cols)[None, :] + shift
    blocks = Y[idx]  # (rows, cols, q, r)
    return blocks.transpose(0, 2, 1, 3).reshape(rows * q, cols * r)


@dataclass(frozen=True)
class Mode:
    """One identified mode: a real pole or a complex-conjugate pair (upper pole kept).

    Attributes
    ----------
    pole : complex
        Discrete pole ``z`` (upper half plane for a pair).
    continuous_pole : complex or None
        ``log(z) / T`` (None for a pole at the origin).
    frequency_hz : float
        Natural frequency ``|log(z)| / (2 pi T)`` (inf for a pole at the origin).
    damping_ratio : float
        ``-Re(log z) / |log z|``; negative for an unstable pole.
    kind : str
        ``"pair"`` or ``"real"``.
    msv : float
        Modal singular value: the norm of the mode's share of the pulse response over the
        Hankel window, ``|c_i| |b_i| sqrt(sum_k |z|^(2k))`` (doubled for a pair).
    emac : float
        Extended modal amplitude coherence in ``[0, 1]`` (Pappa, Elliott and Schenk, 1993):
        how well the mode's observability and controllability histories in the Hankel
        matrix follow ``z^k``; near 1 for a physical mode, near 0 for a noise mode.
    mpc : float or None
        Modal phase collinearity of the mode shape ``C psi_i`` over the outputs (1 for a
        real normal mode); None with a single output, where it says nothing.
    """

    pole: complex
    continuous_pole: complex | None
    frequency_hz: float
    damping_ratio: float
    kind: str
    msv: float
    emac: float
    mpc: float | None


def modal_table(result: ERAResult, dt: float) -> list[Mode]:
    """The modes of a realisation, sorted by natural frequency.

    Examples
    --------
    >>> T = 0.02
    >>> z = np.exp((-0.1 + 5j) * T)
    >>> Y = np.array([0.0] + [2 * (z ** (k - 1)).real for k in range(1, 200)])[:, None, None]
    >>> modes = modal_table(era(Y, 2), T)
    >>> round(modes[0].frequency_hz * 2 * np.pi, 6), round(modes[0].damping_ratio, 6)
    (5.001, 0.019996)
    """
    lam, Psi = np.linalg.eig(result.A)
    Psi_inv = np.linalg.inv(Psi)
    q = result.C.shape[0]
    r = result.B.shape[1]
    Pm = result.observability @ Psi  # (rows q, m): block row k is C Psi Lambda^k
    Qm = Psi_inv @ result.controllability  # (m, cols r): block column k is Lambda^k Psi^-1 B
    cm = Pm[:q]  # C Psi
    bm = Qm[:, :r]  # Psi^-1 B
    rows, cols = result.rows, result.cols
    window = rows + cols - 1

    modes: list[Mode] = []
    used = np.zeros(lam.size, dtype=bool)
    order = np.argsort(np.abs(np.angle(lam)) + 1e-12 * np.abs(lam))
    for i in order:
        if used[i]:
            continue
        used[i] = True
        z = lam[i]
        is_pair = abs(z.imag) > 1e-12 * max(abs(z), 1e-300)
        if is_pair:
            # Its conjugate: the closest unused eigenvalue to conj(z).
            rest = np.flatnonzero(~used)
            if rest.size:
                j = rest[np.argmin(np.abs(lam[rest] - np.conj(z)))]
                used[j] = True
            if z.imag < 0:
                z = np.conj(z)
                i_use = j if rest.size else i
            else:
                i_use = i
        else:
            z = complex(z.real, 0.0)
            i_use = i
        lam_i = lam[i_use]
        emac_out = _emac(Pm[(rows - 1) * q :, i_use], cm[:, i_use] * lam_i ** (rows - 1))
        emac_in = _emac(Qm[i_use, (cols - 1) * r :], bm[i_use] * lam_i ** (cols - 1))
        mag = abs(lam_i)
        decay = np.sqrt(np.sum(mag ** (2 * np.arange(window))))
        msv = float(np.linalg.norm(cm[:, i_use]) * np.linalg.norm(bm[i_use]) * decay)
        if is_pair:
            msv *= 2.0
        modes.append(
            Mode(
                pole=complex(z),
                continuous_pole=None if z == 0 else complex(continuous_pole(z, "z", dt)),
                frequency_hz=float(natural_frequency(z, "z", dt)),
                damping_ratio=float(damping_ratio(z, "z", at_origin=-1.0)),
                kind="pair" if is_pair else "real",
                msv=msv,
                emac=float(emac_out * emac_in),
                mpc=_mpc(cm[:, i_use]) if q > 1 else None,
            )
        )
    modes.sort(key=lambda md: (md.frequency_hz, md.damping_ratio))
    return modes


def _emac(identified: NDArray[np.complex128], predicted: NDArray[np.complex128]) -> float:
    """Amplitude-and-phase coherence of two complex vectors (Pappa et al., 1993)."""
    a = np.abs(identified)
    b = np.abs(predicted)
    weight = b**2
    if not np.any(weight > 0):
        return 0.0
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where((a > 0) & (b > 0), np.minimum(a / b, b / a), 0.0)
    phase = np.abs(np.angle(identified * np.conj(predicted)))
    # Full credit for equal phase, none beyond 45 degrees.
    w_phase = np.clip(1.0 - phase / (np.pi / 4), 0.0, 1.0)
    return float(np.sum(weight * ratio * w_phase) / np.sum(weight))


def _mpc(shape: NDArray[np.complex128]) -> float:
    """Modal phase collinearity: 1 when all components share one phase (a real mode)."""
    re, im = shape.real, shape.imag
    S = np.array([[re @ re, re @ im], [re @ im, im @ im]])
    e = np.linalg.eigvalsh(S)
    total = e.sum()
    if total <= 0:
        return 0.0
    return float(((e[1] - e[0]) / total) ** 2)
