"""Continuous-time models by the bilinear map (Eq. 29-30).

``z = (1 + s T/2) / (1 - s T/2)`` turns ``g(z, p)`` into ``g_s(s, p_s)``: with
``D(z) = sum_j d_j z^j``, the continuous denominator is ``sum_j d_j (1 + sT/2)^j
(1 - sT/2)^(m-j)`` and the numerator likewise, both divided by the leading coefficient of
the denominator so that it is monic in ``s``.  The continuous numerator has degree ``m``
even when the discrete one has ``m - 1`` (the map puts a zero at ``s = 2/T``), so
``p_s = [a_{m-1}, ..., a_0, b_m, ..., b_0]`` has ``2m + 1`` entries.

The map is linear before the normalisation, so the parameter errors
``Delta p_s^gamma = p_s^gamma - p_s^0`` (Eq. 30) are computed from ``Delta p^gamma``
directly, without subtracting two nearly equal vectors.  The bilinear map warps
frequencies: a mode at ``f`` Hz in ``z`` appears at ``tan(pi f T) / (pi T)`` Hz in ``s``
(6.16 Hz -> 6.47 Hz for the Mini-Mast); the paper uses it as is, and so does this module.
"""

from __future__ import annotations

from functools import cache

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError

__all__ = [
    "bilinear_deltas",
    "bilinear_map_matrix",
    "continuous_parameters",
    "discrete_parameters",
    "frequency_scales",
]


@cache
def _binomial_products(m: int, a: float, b: float) -> NDArray[np.float64]:
    """Column j: coefficients of ``(1 + a x)^j (1 + b x)^(m-j)`` in descending powers of x."""
    cols = []
    for j in range(m + 1):
        p = np.polynomial.polynomial.polypow([1.0, a], j) if j else np.ones(1)
        q = np.polynomial.polynomial.polypow([1.0, b], m - j) if m - j else np.ones(1)
        prod = np.polynomial.polynomial.polymul(p, q)  # ascending powers of x
        full = np.zeros(m + 1)
        full[: prod.size] = prod
        cols.append(full[::-1])  # descending
    return np.array(cols).T


def bilinear_map_matrix(order: int, dt: float, direction: str = "z->s") -> NDArray[np.float64]:
    """The linear part of the map on coefficient vectors (descending, length ``m + 1``).

    ``"z->s"``: column ``k`` holds ``(1 + sT/2)^(m-k) (1 - sT/2)^k``, so that a
    ``z``-polynomial ``c`` (descending) maps to ``M @ c`` before normalisation.
    ``"s->z"``: ``(2/T)^(m-k) (z - 1)^(m-k) (z + 1)^k``.

    Examples
    --------
    >>> bilinear_map_matrix(1, 2.0).tolist()   # z -> s with T/2 = 1: z + c -> (1+s) + c(1-s)
    [[1.0, -1.0], [1.0, 1.0]]
    """
    m = int(order)
    h = 0.5 * float(dt)
    if direction == "z->s":
        B = _binomial_products(m, h, -h)  # column j: (1 + h s)^j (1 - h s)^(m-j)
        return B[:, ::-1].copy()
    if direction == "s->z":
        # (z - 1)^j (z + 1)^(m-j) in powers of z: write x = z, factors (x - 1) = -(1 - x).
        cols = []
        for j in range(m + 1):
            p = np.polynomial.polynomial.polypow([-1.0, 1.0], j) if j else np.ones(1)
            q = np.polynomial.polynomial.polypow([1.0, 1.0], m - j) if m - j else np.ones(1)
            prod = np.polynomial.polynomial.polymul(p, q)
            full = np.zeros(m + 1)
            full[: prod.size] = prod
            cols.append((1.0 / h) ** j * full[::-1])
        return np.array(cols).T[:, ::-1].copy()
    raise ValueError("direction must be 'z->s' or 's->z'")


def _pad(c: NDArray[np.float64], n: int) -> NDArray[np.float64]:
    out = np.zeros(n)
    out[n - c.size :] = c
    return out


def _map(
    p: ArrayLike, order: int, num_degree: int, dt: float, direction: str
) -> tuple[NDArray[np.float64], NDArray[np.float64], float]:
    p = np.asarray(p, dtype=float)
    m = int(order)
    L = bilinear_map_matrix(m, dt, direction)
    den = L @ np.concatenate([[1.0], p[:m]])
    num = L @ _pad(p[m:], m + 1)
    lead = float(den[0])
    if lead == 0 or not np.isfinite(lead):
        where = "z = -1" if direction == "z->s" else "s = 2/T"
        raise InputError(
            f"the model has a pole at {where}, which the bilinear map sends to infinity: "
            "no continuous equivalent of this order exists"
        )
    return den, num, lead


def continuous_parameters(
    p: ArrayLike, order: int, num_degree: int, dt: float
) -> NDArray[np.float64]:
    """``p_s`` of the bilinear image of ``g(z, p)`` (Eq. 29), monic in ``s``.

    Examples
    --------
    >>> T = 0.1
    >>> ps = continuous_parameters([-0.5, 1.0], 1, 0, T)  # 1 / (z - 0.5)
    >>> s = 0.3j; z = (1 + s * T / 2) / (1 - s * T / 2)
    >>> bool(np.isclose(np.polyval(ps[1:], s) / (s + ps[0]), 1 / (z - 0.5)))
    True
    """
    den, num, lead = _map(p, order, num_degree, dt, "z->s")
    return np.concatenate([den[1:] / lead, num / lead])


def discrete_parameters(
    p_s: ArrayLike, order: int, num_degree: int, dt: float
) -> NDArray[np.float64]:
    """Inverse of :func:`continuous_parameters`: ``p`` of ``g_s`` mapped back to ``z``.

    The result has ``m + 1`` numerator coefficients; its leading one is zero (to rounding)
    when the continuous model came from a strictly proper discrete one.

    Examples
    --------
    >>> p_s = continuous_parameters([-1.2, 0.5, 0.3, 0.1], 2, 1, 0.1)
    >>> np.round(discrete_parameters(p_s, 2, 1, 0.1), 12).tolist()  # numerator of degree m
    [-1.2, 0.5, 0.0, 0.3, 0.1]
    """
    den, num, lead = _map(p_s, order, num_degree, dt, "s->z")
    return np.concatenate([den[1:] / lead, num / lead])


def bilinear_deltas(
    delta_p: ArrayLike, p0: ArrayLike, order: int, num_degree: int, dt: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``p_s^0`` and the rows ``Delta p_s^gamma = p_s^gamma - p_s^0`` (Eq. 30).

    With ``L`` the linear part and ``l(.)`` the leading denominator coefficient,
    ``Delta p_s = (L Delta p - p_s^0 l(L Delta p)) / l(L p^gamma)``: exact, no cancellation.

    Examples
    --------
    >>> p0 = np.array([-1.5, 0.7, 0.2, 0.1])
    >>> dp = np.array([[1e-6, -2e-6, 3e-9, 0.0]])
    >>> ps0, dps = bilinear_deltas(dp, p0, 2, 1, 0.05)
    >>> direct = continuous_parameters(p0 + dp[0], 2, 1, 0.05) - ps0
    >>> bool(np.allclose(dps[0], direct, rtol=1e-6, atol=0))
    True
    """
    m = int(order)
    dp = np.atleast_2d(np.asarray(delta_p, dtype=float))
    den0, num0, lead0 = _map(p0, order, num_degree, dt, "z->s")
    ps0 = np.concatenate([den0[1:] / lead0, num0 / lead0])
    L = bilinear_map_matrix(m, dt, "z->s")
    dden = np.hstack([np.zeros((dp.shape[0], 1)), dp[:, :m]]) @ L.T  # L applied to rows
    dnum = (
        np.array([_pad(row, m + 1) for row in dp[:, m:]]) @ L.T if dp.size else np.zeros((0, m + 1))
    )
    dlead = dden[:, 0]
    lead = lead0 + dlead
    if np.any(lead == 0):
        raise InputError("a realised model has a pole at z = -1: no continuous equivalent")
    d_den = (dden[:, 1:] - (den0[1:] / lead0)[None, :] * dlead[:, None]) / lead[:, None]
    d_num = (dnum - (num0 / lead0)[None, :] * dlead[:, None]) / lead[:, None]
    return ps0, np.hstack([d_den, d_num])


def frequency_scales(
    den_s: ArrayLike, num_size: int
) -> tuple[float, NDArray[np.float64], NDArray[np.float64]]:
    """``w0`` and the coefficient scales of the frequency-scaled model ``s = w0 sigma``.

    ``w0 = |a_0|^(1/m)`` (the geometric mean of the pole moduli of the monic ``den_s``);
    the coefficient of ``s^(m-k)`` of the denominator and of the numerator (both over the
    common ``w0^m``) scales by ``w0^k``.  In the scaled coefficients a continuous model of
    high order has entries of order one, where its own span dozens of decades (1 to 6e38
    for a 20th-order structure at 0.01 s): principal axes must be taken there.

    Examples
    --------
    >>> w0, cd, cn = frequency_scales([1.0, 3.0, 100.0], 3)
    >>> w0, cd.tolist(), cn.tolist()
    (10.0, [10.0, 100.0], [1.0, 10.0, 100.0])
    """
    den = np.asarray(den_s, dtype=float)
    m = den.size - 1
    a0 = abs(den[-1]) if m else 1.0
    w0 = float(a0 ** (1.0 / m)) if m and a0 > 0 else 1.0
    num_powers = np.arange(num_size)[::-1]  # the numerator's s^k, descending
    return (
        w0,
        w0 ** np.arange(1.0, m + 1),
        w0 ** (m - num_powers.astype(float)),
    )
