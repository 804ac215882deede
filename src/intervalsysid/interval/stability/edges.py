"""The edge theorem with exact segment tests (any polytope, small boxes).

All exposed edges of the polytope of coefficients are among the ``k 2**(k-1)`` box edges
(Bartlett, Hollot and Lin, 1988); each segment is tested exactly by an algebraic segment
lemma (a polynomial whose unit-circle / real roots are the only frequencies where the
segment can cross).  Exponential in ``k``: used as an independent check of the
zero-exclusion sweep.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from intervalsysid.interval._poly import instability, polyval
from intervalsysid.interval._scaling import (
    check_terms,
    frequency_scale,
    polynomial_scale,
    root_bound,
    scale_coefficients,
    scale_polynomial,
)
from intervalsysid.interval.family import AffinePolynomial, Domain
from intervalsysid.interval.stability._common import descending_powers

__all__ = ["edge_theorem_test", "segment_crosses_boundary"]


def segment_crosses_boundary(
    p1: ArrayLike, p2: ArrayLike, domain: Domain, tol: float = 1e-9
) -> bool:
    """Whether some member of the segment ``(1 - t) p1 + t p2``, ``t in [0, 1]``, has a root
    on the stability boundary (or drops degree).

    The segment lemma in algebraic form: ``(1-t) P1(x) + t P2(x) = 0`` needs ``P1(x)`` and
    ``P2(x)`` to be real multiples of opposite sign, ``Im(P1 conj P2) = 0`` and
    ``Re(P1 conj P2) <= 0``.  On the unit circle ``Im(P1 conj P2)`` is, up to the factor
    ``e^{j n theta}``, the polynomial ``P1 rev(P2) - rev(P1) P2`` (``rev`` = reversed
    coefficients); on the imaginary axis it is a real polynomial in ``w``.  Its roots on the
    boundary are the only candidate crossing frequencies (the segment lemma; Bhattacharyya,
    Chapellat and Keel 1995, on the stability of a line segment of polynomials).

    Examples
    --------
    >>> # s^3 + a s^2 + a s + c: stable iff a^2 > c; both ends stable, the middle is not
    >>> segment_crosses_boundary([1, 1, 1, 0.99], [1, 3, 3, 8.9], "s")
    True
    >>> segment_crosses_boundary([1, 1, 1, 0.5], [1, 3, 3, 4.0], "s")
    False
    """
    a = np.asarray(p1, dtype=float).ravel()
    b = np.asarray(p2, dtype=float).ravel()
    length = max(a.size, b.size)
    a = np.concatenate([np.zeros(length - a.size), a])
    b = np.concatenate([np.zeros(length - b.size), b])
    if domain == "s":
        # Frequency scaling: the segment in s / w0 crosses iff the original one does.
        w0 = frequency_scale(a)
        a, b = scale_coefficients(a, w0, length - 1), scale_coefficients(b, w0, length - 1)
        check_terms(
            [AffinePolynomial(a), AffinePolynomial(b)],
            max(root_bound(AffinePolynomial(a)), root_bound(AffinePolynomial(b))),
            "segment test",
            domain,
            w0,
        )
    return _segment_crosses(a, b, domain, tol)


def _segment_crosses(
    a: NDArray[np.float64], b: NDArray[np.float64], domain: Domain, tol: float
) -> bool:
    """:func:`segment_crosses_boundary` on padded (and, for s, frequency-scaled) coefficients."""
    n = a.size - 1
    if a[0] * b[0] <= 0.0:
        return True  # the leading coefficient passes through 0: the degree drops on the segment
    candidates: list[complex] = []
    if domain == "z":
        h = np.polymul(a, b[::-1]) - np.polymul(a[::-1], b)
        candidates += [1.0 + 0j, -1.0 + 0j]
        hz = np.trim_zeros(h, "f")
        if hz.size > 1 and np.max(np.abs(hz)) > 1e-14 * np.max(np.abs(np.polymul(a, b))):
            r = np.roots(hz)
            on = r[np.abs(np.abs(r) - 1.0) < 1e-6]
            candidates += list(on / np.abs(on))
        else:
            candidates += list(np.exp(1j * np.linspace(0, np.pi, 4097)))
    else:
        jp = 1j ** descending_powers(n)
        ca, cb = a * jp, b * jp  # P(jw) as a polynomial in real w
        f = np.polymul(ca, np.conj(cb))
        imf = np.trim_zeros(f.imag, "f")
        candidates.append(0j)
        if imf.size > 1 and np.max(np.abs(imf)) > 1e-14 * np.max(np.abs(f)):
            r = np.roots(imf)
            real = r[np.abs(r.imag) < 1e-7 * np.maximum(1.0, np.abs(r))].real
            candidates += [1j * w for w in real if w >= 0]
        else:
            bound = max(root_bound(AffinePolynomial(a)), root_bound(AffinePolynomial(b)))
            candidates += list(1j * np.linspace(0, bound, 4097))
    x = np.array(candidates, dtype=complex)
    v1 = polyval(a, x)
    v2 = polyval(b, x)
    prod = v1 * np.conj(v2)
    scale = np.abs(v1) * np.abs(v2)
    for i in range(x.size):
        if np.abs(v1[i]) == 0.0 or np.abs(v2[i]) == 0.0:
            return True
        if prod[i].real <= tol * scale[i] and abs(prod[i].imag) <= 1e-6 * scale[i]:
            t = abs(v1[i]) / (abs(v1[i]) + abs(v2[i]))
            if abs((1 - t) * v1[i] + t * v2[i]) <= 1e-7 * (abs(v1[i]) + abs(v2[i])):
                return True
    return False


def edge_theorem_test(
    poly: AffinePolynomial, domain: Domain, max_vertices: int = 1024
) -> tuple[bool, list[tuple[int, int]]]:
    """Robust stability by the edge theorem: one stable vertex and no box edge crossing.

    Enumerates the ``k 2**(k-1)`` edges of the box (which contain the polytope's exposed
    edges, Bartlett, Hollot and Lin 1988) and tests each with
    :func:`segment_crosses_boundary`.  Exponential in ``k``: meant as an independent check on
    small families.  Returns ``(stable, crossing_edges)`` with each edge as
    ``(vertex_index, coordinate)``.

    Examples
    --------
    >>> # s^3 + a2 s^2 + a1 s + a0 is Hurwitz iff all a > 0 and a2 a1 > a0
    >>> p = AffinePolynomial([1.0, 2.0, 2.0, 1.5], np.eye(4)[1:], [-0.5, -0.5, -0.5],
    ...                      [0.5, 0.5, 0.5])
    >>> edge_theorem_test(p, "s")[0]  # 1.5 * 1.5 > 2
    True
    >>> edge_theorem_test(p.scaled(1.2), "s")[0]  # 1.4 * 1.4 < 2.1
    False
    """
    if domain == "s":
        w0 = polynomial_scale(poly)
        return _edge_theorem_test(scale_polynomial(poly, w0), domain, max_vertices, w0)
    return _edge_theorem_test(poly, domain, max_vertices)


def _edge_theorem_test(
    poly: AffinePolynomial, domain: Domain, max_vertices: int, w0: float = 1.0
) -> tuple[bool, list[tuple[int, int]]]:
    """:func:`edge_theorem_test` on an (already frequency-scaled) family."""
    verts = poly.vertex_coordinates(max_vertices)
    if domain == "s":
        check_terms([poly], root_bound(poly), "edge-theorem test", domain, w0)
    coeffs = poly.coefficients(verts)
    meas = instability(coeffs, domain)
    if not meas[0] < 0.0:
        return False, []
    crossing: list[tuple[int, int]] = []
    k = poly.n_params
    for i in range(k):
        for v in range(verts.shape[0]):
            if (v >> i) & 1:
                continue
            w = v | (1 << i)
            if _segment_crosses(coeffs[v], coeffs[w], domain, 1e-9):
                crossing.append((v, i))
    return (not crossing) and bool(np.all(meas < 0.0)), crossing
