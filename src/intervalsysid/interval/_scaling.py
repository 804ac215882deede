"""Frequency scaling of continuous-time families and the numerical limit (private).

A continuous-time polynomial of high order spans many decades in the monomial basis (an
order-20 structure with modes between 1 and 41 Hz has coefficients from 1 to 6e38), and
``s^20`` overflows double precision long before the edge of the region an analysis visits.
Every public analysis function therefore works in ``sigma = s / w0``: the coefficient of
``s^p`` becomes ``c_p w0^(p - n)`` (``n`` the degree of the denominator, a common divisor
``w0^n``), so ``N / D`` is unchanged, the box coordinates are unchanged and the roots are
divided by ``w0``.  ``w0`` (:func:`frequency_scale`) is the geometric mean of the moduli of
the non-zero roots of the nominal, ``|c_m / c_0|^(1 / m)``, which makes the scaled
polynomial's first and last non-zero coefficients equal in modulus; it scales with the
family (the family of ``G(s / T)`` has ``T w0``), so the analysis of a time-scaled family is
the same computation.

Limit: an analysis evaluates a polynomial at ``|x| <= r`` only if every term
``S_k r^k <= TERM_LIMIT = 1e100`` (``S_k``: modulus of the box-centre coefficient of
``x^k`` plus those of all half-width generators, so that every member's and every value-set
generator's terms are bounded by it; squares and products of such values stay far from
overflow).  Beyond it :func:`check_terms` raises :class:`~intervalsysid.errors.InputError`.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from intervalsysid.errors import InputError
from intervalsysid.interval._poly import roots_batch

if TYPE_CHECKING:
    # Annotations only: family.py imports this module (AffineFamily.frequency_response), so
    # new polynomials and families are made with dataclasses.replace, never by name.
    from intervalsysid.interval.family import AffineFamily, AffinePolynomial, Domain

__all__ = [
    "TERM_LIMIT",
    "check_terms",
    "frequency_scale",
    "frequency_scaled",
    "log_terms",
    "polynomial_scale",
    "root_bound",
    "scale_coefficients",
    "scale_polynomial",
    "scaled_roots",
    "spread",
]

TERM_LIMIT = 1e100
"""Largest term ``|c_k| |x|^k`` any analysis evaluates (see the module docstring)."""

_LOG_LIMIT = math.log(TERM_LIMIT)


def root_bound(poly: AffinePolynomial, rho: float = 1.0) -> float:
    """Fujiwara bound on the root moduli of every member over ``rho [lower, upper]``.

    ``|x| <= 2 max_j (C_j / m_0)^(1/j)`` (last term halved), ``C_j = max |c_j|`` over the box
    and ``m_0 = min |c_0|`` the smallest leading coefficient (Fujiwara 1916).

    Examples
    --------
    >>> from intervalsysid.interval.family import AffinePolynomial
    >>> round(root_bound(AffinePolynomial([1.0, 0.0, -4.0])), 12)  # roots +-2
    2.828427124746
    """
    lo, hi = poly.coefficient_bounds(rho)
    if lo[0] <= 0.0 <= hi[0]:
        return float("inf")
    m0 = min(abs(lo[0]), abs(hi[0]))
    cmax = np.maximum(np.abs(lo), np.abs(hi))[1:]
    n = cmax.size
    if n == 0:
        return 0.0
    # In logarithms: (C_j / m_0)^(1/j) without overflow for wide-ranging coefficients.
    j = np.arange(1, n + 1, dtype=float)
    pos = cmax > 0
    if not np.any(pos):
        return 0.0
    logs = np.log(cmax[pos]) - math.log(m0)
    if pos[-1]:
        logs[-1] -= math.log(2.0)
    with np.errstate(over="ignore"):
        return float(2.0 * np.exp(np.max(logs / j[pos])))


def frequency_scale(coefficients: ArrayLike) -> float:
    """``w0``: geometric mean of the moduli of the non-zero roots, ``|c_m / c_0|^(1 / m)``.

    ``c_0`` is the first and ``c_m`` the last non-zero coefficient (descending powers): the
    product of the non-zero roots is ``+-c_m / c_0``.  ``1.0`` when there is no non-zero
    root.

    Examples
    --------
    >>> round(frequency_scale([1.0, 110.0, 1000.0]), 10)  # roots -10, -100
    31.6227766017
    >>> frequency_scale([2.0, 0.0, 0.0]), frequency_scale([1.0, 5.0, 0.0])  # (s^2, s (s + 5))
    (1.0, 5.0)
    """
    c = np.asarray(coefficients, dtype=float).ravel()
    nz = np.flatnonzero(c)
    if nz.size < 2:
        return 1.0
    first, last = int(nz[0]), int(nz[-1])
    ratio = abs(float(c[last])) / abs(float(c[first]))
    if 1e-300 < ratio < 1e300:
        w0 = ratio ** (1.0 / (last - first))
    else:  # in logarithms
        w0 = math.exp((math.log(abs(c[last])) - math.log(abs(c[first]))) / (last - first))
    return w0 if math.isfinite(w0) and w0 > 0.0 else 1.0


def polynomial_scale(poly: AffinePolynomial) -> float:
    """``w0`` of an affine family: from its nominal (from the box centre if the nominal's
    leading coefficient is 0, i.e. the nominal is not of the family's degree)."""
    c = poly.nominal if poly.nominal[0] != 0.0 else poly.coefficients(poly.center)
    return frequency_scale(c)


def scale_coefficients(coefficients: ArrayLike, w0: float, n: int) -> NDArray[np.float64]:
    """Coefficients (descending, last axis) of ``c(w0 sigma) / w0^n``.

    The coefficient of ``s^p`` is divided by ``w0^(n - p)`` (one correctly rounded power and
    one division per coefficient).  Raises InputError if a scaled coefficient leaves the
    floating-point range.

    Examples
    --------
    >>> scale_coefficients([1.0, 110.0, 1000.0], 10.0, 2).tolist()  # roots -1, -10
    [1.0, 11.0, 10.0]
    """
    c = np.asarray(coefficients, dtype=float)
    if w0 == 1.0:
        return c.copy()
    powers = np.arange(c.shape[-1] - 1, -1, -1, dtype=float)
    with np.errstate(over="ignore", under="ignore", divide="ignore", invalid="ignore"):
        out = c / np.power(float(w0), n - powers)
    if not np.all(np.isfinite(out)):
        raise InputError(
            f"frequency scaling by w0 = {w0:.4g} rad/s takes a coefficient beyond the "
            "floating-point range: analyse the discrete family, or lower the order"
        )
    return np.asarray(out)


def scale_polynomial(poly: AffinePolynomial, w0: float, n: int | None = None) -> AffinePolynomial:
    """The family ``p(w0 sigma, a) / w0^n`` (same coordinates and box; ``n`` default: degree).

    Examples
    --------
    >>> from intervalsysid.interval.family import AffinePolynomial
    >>> p = AffinePolynomial([1.0, 110.0, 1000.0], [[0.0, 10.0, 0.0]], [-1.0], [1.0])
    >>> q = scale_polynomial(p, 10.0)
    >>> q.nominal.tolist(), q.basis.tolist()
    ([1.0, 11.0, 10.0], [[0.0, 1.0, 0.0]])
    """
    deg = poly.degree if n is None else n
    if w0 == 1.0:
        return poly
    return replace(
        poly,
        nominal=scale_coefficients(poly.nominal, w0, deg),
        basis=scale_coefficients(poly.basis, w0, deg),
    )


def frequency_scaled(family: AffineFamily) -> tuple[AffineFamily, float]:
    """``(scaled family, w0)``: numerator and denominator in ``sigma = s / w0`` with the common
    divisor ``w0^n`` (``n`` = denominator degree), so ``N / D`` and the boxes are unchanged.

    ``w0`` comes from the nominal denominator; a ``"z"`` family is returned as it is (``1.0``).

    Examples
    --------
    >>> from intervalsysid.interval.family import AffineFamily
    >>> fam = AffineFamily.from_dict({"domain": "s", "numerator": [1000.0],
    ...                               "denominator": [1.0, 110.0, 1000.0]})
    >>> scaled, w0 = frequency_scaled(fam)
    >>> round(w0, 6), scaled.denominator.nominal.round(6).tolist()
    (31.622777, [1.0, 3.478505, 1.0])
    """
    if family.domain != "s":
        return family, 1.0
    w0 = polynomial_scale(family.denominator)
    if w0 == 1.0:
        return family, 1.0
    n = family.denominator.degree
    num = scale_polynomial(family.numerator, w0, n)
    den = scale_polynomial(family.denominator, w0, n)
    # Domain "s", dt None (an "s" family has none), name and description carried over.
    return replace(family, numerator=num, denominator=den), w0


def scaled_roots(coefficients: ArrayLike, domain: Domain) -> NDArray[np.complex128]:
    """Roots of a stack of polynomials ``(M, n + 1)``; for ``"s"`` computed in ``s / w0``.

    Examples
    --------
    >>> np.sort(scaled_roots([[1.0, 1.1e6, 1e11]], "s")[0].real).round(6).tolist()
    [-1000000.0, -100000.0]
    """
    c = np.atleast_2d(np.asarray(coefficients, dtype=float))
    if domain != "s" or c.shape[1] < 2:
        return roots_batch(c)
    out = np.empty((c.shape[0], c.shape[1] - 1), dtype=complex)
    for i, row in enumerate(c):
        w0 = frequency_scale(row)
        out[i] = roots_batch(scale_coefficients(row, w0, row.size - 1)[None, :])[0] * w0
    return out


def spread(poly: AffinePolynomial) -> NDArray[np.float64]:
    """``S_k = |c_k(centre)| + sum_i |g_ik|`` per coefficient (descending): every member's and
    every value-set generator's coefficient is bounded by it."""
    center = poly.nominal + poly.center @ poly.basis
    return np.asarray(np.abs(center) + np.abs(poly.half_width[:, None] * poly.basis).sum(axis=0))


def log_terms(s: NDArray[np.float64], radius: float) -> float:
    """``log max_k S_k r^k`` (``-inf`` when every ``S_k`` is 0), without overflow."""
    powers = np.arange(s.size - 1, -1, -1, dtype=float)
    pos = s > 0
    if not np.any(pos):
        return -math.inf
    if radius <= 0.0:
        return float(math.log(s[-1])) if s[-1] > 0 else -math.inf
    return float(np.max(np.log(s[pos]) + powers[pos] * math.log(radius)))


def check_terms(
    polys: list[AffinePolynomial],
    radius: float,
    what: str,
    domain: Domain | None,
    w0: float = 1.0,
    region: str = "",
    fix: str | None = None,
) -> None:
    """Raise InputError if some term ``S_k r^k`` of the polynomials exceeds ``TERM_LIMIT``.

    ``radius`` is in the analysed (scaled) variable; the message gives it in the original
    units (``w0 radius`` rad/s for ``"s"``) with ``region`` saying where it comes from.
    ``domain`` None: points given by the caller.  ``fix`` replaces the default fix.

    Examples
    --------
    >>> from intervalsysid.interval.family import AffinePolynomial
    >>> p = AffinePolynomial([1.0] + [0.0] * 29 + [1.0])
    >>> check_terms([p], 1e3, "root clusters", "s")
    >>> check_terms([p], 1e4, "root clusters", "s")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    intervalsysid.errors.InputError: root clusters: the terms |c_k| |s|^k reach 1e+120 at ...
    """
    extra = fix
    if not math.isfinite(radius):
        worst = math.inf
    else:
        worst = max((log_terms(spread(p), radius) for p in polys), default=-math.inf)
    if worst <= _LOG_LIMIT:
        return
    size = "infinity" if not math.isfinite(worst) else f"1e{worst / math.log(10):+.0f}"
    if domain == "s":
        var, fix = "s", "analyse the discrete family, or lower the order"
        where = f"|s| = {radius * w0:.3g} rad/s{region}, even in s / w0 (w0 = {w0:.4g} rad/s)"
    elif domain == "z":
        var, fix = "z", "shrink the box, or lower the order"
        where = f"|z| = {radius:.3g}{region}"
    else:
        var, fix = "x", "use points of smaller modulus, or lower the order"
        where = f"|x| = {radius:.3g}{region}"
    raise InputError(
        f"{what}: the terms |c_k| |{var}|^k reach {size} at {where}, beyond the limit "
        f"{TERM_LIMIT:.0e} of double-precision analysis: {fix if extra is None else extra}"
    )
