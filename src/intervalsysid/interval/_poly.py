"""Small polynomial kernels: the one home of the package's polynomial helpers (private).

Shared by the interval modules and by the identification code (which may import the interval
layer, never the reverse).  Coefficients are in descending powers throughout, as in
:func:`numpy.polyval`.
"""

from __future__ import annotations

from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "companion_roots",
    "instability",
    "is_stable",
    "polyval",
    "polyval_rows",
    "roots_batch",
]


def polyval(coeffs: ArrayLike, x: ArrayLike) -> NDArray[np.complex128]:
    """Horner evaluation of a stack of polynomials: ``(..., n+1)`` at ``(P,)`` -> ``(..., P)``.

    Horner (rather than a Vandermonde product) keeps the rounding error at
    ``O(n eps sum_j |c_j| |x|^j)``, the allowance used by the certified sweeps.

    Examples
    --------
    >>> polyval([[1.0, 0.0, -1.0], [0.0, 1.0, 1.0]], [2.0]).real.tolist()
    [[3.0], [3.0]]
    """
    c = np.asarray(coeffs, dtype=float)
    xv = np.asarray(x, dtype=complex)
    lead = c.shape[:-1]
    acc = np.zeros(lead + xv.shape, dtype=complex)
    expand = (Ellipsis,) + (None,) * xv.ndim
    for j in range(c.shape[-1]):
        acc = acc * xv + c[..., j][expand]
    return acc


def polyval_rows(coeffs: ArrayLike, x: ArrayLike) -> NDArray[np.complex128]:
    """Row-wise Horner evaluation: polynomial ``coeffs[i]`` at the points ``x[i]``.

    ``coeffs`` has shape ``(M, n + 1)`` and ``x`` shape ``(M, P)``; the result is ``(M, P)``
    (:func:`polyval` instead evaluates every polynomial at the same points).

    Examples
    --------
    >>> polyval_rows([[1.0, 0.0, -1.0], [0.0, 1.0, 1.0]], [[2.0, 3.0], [2.0, 3.0]]).real.tolist()
    [[3.0, 8.0], [3.0, 4.0]]
    """
    c = np.asarray(coeffs, dtype=float)
    xv = np.asarray(x)
    out = np.zeros(xv.shape, dtype=complex)
    for k in range(c.shape[1]):
        out = out * xv + c[:, k][:, None]
    return out


def companion_roots(tails: ArrayLike) -> NDArray[Any]:
    """Roots of monic polynomials, one batched eigenvalue call on their companion matrices.

    Row ``(t_1, ..., t_n)`` of ``tails`` is the polynomial ``x^n + t_1 x^(n-1) + ... + t_n``
    (the coefficients after the leading 1); the result has shape ``(M, n)``, each row in the
    order :func:`numpy.linalg.eigvals` gives (as :func:`numpy.roots` does one by one).  Like
    ``eigvals`` it is of real dtype when every root of every row is real.

    Examples
    --------
    >>> np.sort(companion_roots([[-3.0, 2.0], [0.0, -4.0]]), axis=1).round(12).tolist()
    [[1.0, 2.0], [-2.0, 2.0]]
    """
    t = np.atleast_2d(np.asarray(tails, dtype=float))
    m, n = t.shape
    if n == 0:
        return np.zeros((m, 0), dtype=complex)
    comp = np.zeros((m, n, n))
    comp[:, 0, :] = -t
    if n > 1:
        idx = np.arange(n - 1)
        comp[:, idx + 1, idx] = 1.0
    return np.linalg.eigvals(comp)


def roots_batch(coeffs: ArrayLike) -> NDArray[np.complex128]:
    """Roots of a stack of polynomials ``(M, n+1)`` as ``(M, n)``, by companion eigenvalues.

    A row whose leading coefficient is zero (degree drop) gets ``inf`` for each missing root:
    in both domains a root escaping to infinity is treated as unstable.

    Examples
    --------
    >>> np.sort_complex(roots_batch([[1.0, -3.0, 2.0]])[0]).real.tolist()
    [1.0, 2.0]
    """
    c = np.atleast_2d(np.asarray(coeffs, dtype=float))
    m, n1 = c.shape
    n = n1 - 1
    out = np.full((m, n), np.inf + 0j, dtype=complex)
    if n == 0:
        return out
    lead = c[:, 0]
    scale = np.max(np.abs(c), axis=1)
    full = np.abs(lead) > 1e-300 * np.maximum(scale, 1e-300)
    if np.any(full):
        cf = c[full]
        out[full] = companion_roots(cf[:, 1:] / cf[:, :1])
    for i in np.flatnonzero(~full):
        row = np.trim_zeros(c[i], "f")
        if row.size > 1:
            r = np.roots(row)
            out[i, : r.size] = r
    return out


def instability(coeffs: ArrayLike, domain: Literal["z", "s"]) -> NDArray[np.float64]:
    """Stability measure per polynomial: ``max |root| - 1`` (z) or ``max Re(root)`` (s).

    Negative means stable (Schur / Hurwitz).  A degree drop gives ``+inf``.

    Examples
    --------
    >>> instability([[1.0, -0.5], [1.0, -2.0]], "z").tolist()
    [-0.5, 1.0]
    >>> instability([[1.0, 3.0, 2.0]], "s").tolist()
    [-1.0]
    """
    r = roots_batch(coeffs)
    if r.shape[1] == 0:
        return np.full(r.shape[0], -np.inf)
    with np.errstate(invalid="ignore"):
        measure = np.max(np.abs(r), axis=1) - 1.0 if domain == "z" else np.max(r.real, axis=1)
    return np.where(np.any(~np.isfinite(r), axis=1), np.inf, measure)


def is_stable(coeffs: ArrayLike, domain: Literal["z", "s"]) -> bool:
    """Whether one polynomial is Schur (z) or Hurwitz (s) stable, from its roots.

    Examples
    --------
    >>> is_stable([1.0, 3.0, 2.0], "s"), is_stable([1.0, 0.0, 0.25], "z")
    (True, True)
    """
    return bool(instability(np.atleast_2d(np.asarray(coeffs, dtype=float)), domain)[0] < 0.0)
