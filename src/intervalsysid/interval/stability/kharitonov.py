"""Kharitonov's theorem: robust Hurwitz stability of a continuous interval polynomial.

For an interval polynomial (every basis polynomial a scaled unit vector, so each coefficient
ranges over an interval independently of the others) the family is Hurwitz iff its four
Kharitonov polynomials are (Kharitonov 1978; Barmish 1994; Bhattacharyya, Chapellat and Keel
1995).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from intervalsysid.errors import InputError
from intervalsysid.interval._poly import instability
from intervalsysid.interval._scaling import polynomial_scale, scale_coefficients
from intervalsysid.interval.family import AffinePolynomial

__all__ = ["kharitonov_polynomials", "kharitonov_test"]


def kharitonov_polynomials(poly: AffinePolynomial) -> NDArray[np.float64]:
    """The four Kharitonov polynomials (descending coefficients, shape ``(4, n + 1)``).

    With ascending coefficients ``c_0, c_1, ...`` in ``[c_j^-, c_j^+]`` the bound patterns
    are ``(-,-,+,+)``, ``(+,+,-,-)``, ``(+,-,-,+)`` and ``(-,+,+,-)`` repeated (Kharitonov
    1978).

    Examples
    --------
    >>> p = AffinePolynomial([1.0, 2.0, 3.0], np.eye(3)[1:], [-1.0, -1.0], [1.0, 1.0])
    >>> kharitonov_polynomials(p).tolist()
    [[1.0, 1.0, 2.0], [1.0, 3.0, 4.0], [1.0, 1.0, 4.0], [1.0, 3.0, 2.0]]
    """
    if not poly.is_interval():
        raise InputError(
            "Kharitonov's theorem needs an interval polynomial (each basis polynomial a "
            "scaled unit vector): use the zero-exclusion test for this family"
        )
    lo, hi = poly.coefficient_bounds()
    n = poly.degree
    asc = np.arange(n + 1)  # ascending power of each position, reversed below
    patterns = np.array([[0, 0, 1, 1], [1, 1, 0, 0], [1, 0, 0, 1], [0, 1, 1, 0]])
    use_hi = patterns[:, asc % 4]  # (4, n+1) in ascending order
    asc_lo, asc_hi = lo[::-1], hi[::-1]
    polys_asc = np.where(use_hi == 1, asc_hi, asc_lo)
    return polys_asc[:, ::-1].copy()


def _kharitonov_coords(poly: AffinePolynomial, target_hi: NDArray[np.bool_]) -> NDArray[np.float64]:
    """Box coordinates whose member has every coefficient at the requested bound."""
    coords = poly.center.copy()
    for i, row in enumerate(poly.basis):
        nz = np.flatnonzero(row)
        if nz.size:
            j = int(nz[0])
            want_hi = bool(target_hi[j])
            coords[i] = poly.upper[i] if (row[j] > 0) == want_hi else poly.lower[i]
    return coords


def kharitonov_test(
    poly: AffinePolynomial,
) -> tuple[bool, NDArray[np.float64], NDArray[np.float64]]:
    """Hurwitz stability of a continuous interval polynomial by Kharitonov's theorem.

    Returns ``(stable, polynomials, instability)``: the four polynomials and their
    ``max Re(root)``.

    Examples
    --------
    >>> # s^3 + [2,3] s^2 + [3,4] s + [5,5.9]: degree 3 needs a2- a1- > a0+ (6 > 5.9)
    >>> p = AffinePolynomial([1.0, 2.5, 3.5, 5.45], np.eye(4)[1:], [-0.5, -0.5, -0.45],
    ...                      [0.5, 0.5, 0.45])
    >>> kharitonov_test(p)[0]
    True
    """
    lo, hi = poly.leading_range()
    if lo <= 0.0 <= hi:
        raise InputError("the leading coefficient can vanish over the box: degree is not constant")
    polys = kharitonov_polynomials(poly)
    # Roots in s / w0 (frequency scaling): max Re(root) scales by w0 > 0.
    w0 = polynomial_scale(poly)
    meas = instability(scale_coefficients(polys, w0, poly.degree), "s") * w0
    return bool(np.all(meas < 0.0)), polys, meas
