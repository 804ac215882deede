"""Robust Schur (z) and Hurwitz (s) stability of affine polynomial families, margins, closed loop.

Methods
-------
* **Kharitonov** (continuous interval polynomials, every basis polynomial a scaled unit
  vector): the family is Hurwitz iff its four Kharitonov polynomials are (Kharitonov 1978;
  Barmish 1994; Bhattacharyya, Chapellat and Keel 1995).
* **Zero exclusion** (any polytope, both domains): a family of constant degree over a
  connected box with one stable member is robustly stable iff ``0`` is outside its value set
  at every point of the stability boundary (unit circle / imaginary axis) -- the boundary
  crossing theorem and the zero exclusion condition (Frazer and Duncan 1929; Barmish 1994;
  Bhattacharyya et al. 1995).  The sweep is certified: on a frequency interval of half width
  ``h`` around ``w_m`` the distance from 0 to the value set is bounded below over the whole
  interval (see :func:`zero_exclusion_sweep` for the two bounds used), and intervals are
  bisected until every one is certified or a point with 0 in the value set is found.  A
  rounding allowance ``16 (n + k + 2) eps sum_j s_j |x|^j`` (``s_j``: modulus of the
  centre's ``j``-th coefficient plus those of all generators) is added to every bound; on
  the imaginary axis only ``|w| <= R`` is swept, ``R`` the Fujiwara root bound of the whole
  box (no member has a root beyond it).
* **Edge theorem with segment tests** (any polytope, small boxes): all exposed edges are
  among the ``k 2**(k-1)`` box edges (Bartlett, Hollot and Lin, 1988); each segment is
  tested exactly by an algebraic segment lemma (a polynomial whose unit-circle / real roots
  are the only frequencies where the segment can cross).  Used as an independent check.

Margin: the largest ``rho`` such that every family over ``rho' [lower, upper]``,
``0 <= rho' < rho``, is stable.  Per boundary point the smallest scaling that puts 0 into the
value set is closed-form (:func:`~intervalsysid.interval.valueset.crossing_scale`); the
minimum over the boundary is located on a grid refined near the roots of the nominal, and is
then certified from below by a zero-exclusion sweep at ``rho (1 - rtol)``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import minimize_scalar

from intervalsysid.errors import InputError
from intervalsysid.interval._poly import instability, polyval, roots_batch
from intervalsysid.interval._scaling import (
    TERM_LIMIT,
    check_terms,
    frequency_scale,
    log_terms,
    polynomial_scale,
    root_bound,
    scale_coefficients,
    scale_polynomial,
    scaled_roots,
    spread,
)
from intervalsysid.interval.family import (
    MAX_VERTICES,
    AffineFamily,
    AffinePolynomial,
    Controller,
    Domain,
    closed_loop_polynomial,
)
from intervalsysid.interval.valueset import (
    _crossing_scale,
    nearest_point,
    value_set,
    zonotope,
    zonotope_vertices,
)
from intervalsysid.jsonutil import complex_pair, float_list, float_or_none

__all__ = [
    "DestabilizingMember",
    "MarginResult",
    "PolynomialStability",
    "StabilityResult",
    "ZeroExclusionCertificate",
    "edge_theorem_test",
    "family_stability",
    "find_destabilizing",
    "kharitonov_polynomials",
    "kharitonov_test",
    "robust_stability",
    "root_bound",
    "segment_crosses_boundary",
    "stability_margin",
    "zero_exclusion_sweep",
]

_EPS = np.finfo(float).eps
# Margins beyond this are reported as infinite (no finite scaling destabilises the family).
RHO_CAP = 1e6


# ---------------------------------------------------------------------------- helpers
def _ascending_powers(n: int) -> NDArray[np.float64]:
    return np.arange(n, -1, -1, dtype=float)  # power of each descending coefficient


@dataclass(frozen=True, eq=False)
class ZeroExclusionCertificate:
    """Outcome of a certified zero-exclusion sweep along the stability boundary.

    Attributes
    ----------
    excluded : bool or None
        True: 0 is outside the value set at every boundary point (proved up to the rounding
        allowance).  False: a boundary point with 0 inside the value set was found.  None: the
        evaluation budget ran out first (the family is within rounding of the boundary).
    crossing_point : complex or None
        Boundary point where 0 is in the value set (``excluded`` False).
    n_intervals, n_evaluations : int
        Intervals in the final cover; value-set evaluations spent.
    sweep_limit : float
        ``pi`` for z (angle range ``[0, pi]``); the root bound ``R`` for s (``[0, R]`` rad/s).
    min_distance : float
        Smallest distance from 0 to a value set seen.
    """

    excluded: bool | None
    crossing_point: complex | None
    n_intervals: int
    n_evaluations: int
    sweep_limit: float
    min_distance: float

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary (complex as ``[re, im]``, non-finite as None)."""
        return {
            "excluded": self.excluded,
            "crossing_point": None
            if self.crossing_point is None
            else complex_pair(self.crossing_point),
            "n_intervals": int(self.n_intervals),
            "n_evaluations": int(self.n_evaluations),
            "sweep_limit": float_or_none(self.sweep_limit),
            "min_distance": float_or_none(self.min_distance),
        }


_J_POWERS = np.array([1.0, 1j, -1.0, -1j])  # j^k, exactly


def _boundary_derivatives(
    rows: NDArray[np.float64],
    param: NDArray[np.float64],
    domain: Domain,
    orders: tuple[int, ...],
) -> list[NDArray[np.complex128]]:
    """Derivatives along the boundary of polynomials (descending rows) at ``x(t)``, ``(P, r)``.

    ``x = e^{j t}`` (z) or ``x = j t`` (s); the ``m``-th derivative with respect to ``t`` is
    ``sum_p c_p (j p)^m x^p`` (z) or ``j^m sum_p c_p p (p-1) ... (p-m+1) x^(p-m)`` (s).  The
    powers are formed directly (``e^{j p t}``, ``j^p t^p``: relative error ``eps``) and summed
    by matrix products, so every value errs by at most about ``(n + 2) eps`` times the sum of
    the moduli of its terms: within the sweep's rounding allowance.
    """
    n = rows.shape[1] - 1
    e = np.arange(n + 1, dtype=float)  # ascending powers
    if domain == "z":
        w = np.exp(1j * np.outer(param, e))
    else:
        w = np.power(param[:, None], e) * _J_POWERS[np.arange(n + 1) % 4]
    wr, wi = np.ascontiguousarray(w.real), np.ascontiguousarray(w.imag)
    asc = rows[:, ::-1]  # ascending
    out = []
    for m in orders:
        if domain == "z":
            factor = e**m
            cols = slice(0, n + 1)
            shift = 0
        else:
            factor = np.ones(n + 1)
            for i in range(m):
                factor = factor * (e - i)
            cols = slice(m, n + 1)
            shift = m
        coef = (asc * factor)[:, cols]
        if coef.shape[1] == 0:
            out.append(np.zeros((param.size, rows.shape[0]), dtype=complex))
            continue
        span = slice(0, n + 1 - shift)
        val = (wr[:, span] @ coef.T) + 1j * (wi[:, span] @ coef.T)
        out.append(val * _J_POWERS[m % 4])
    return out


def _term_sums(
    s: NDArray[np.float64], param: NDArray[np.float64], domain: Domain, m: int
) -> NDArray[np.float64]:
    """``sum_p S_p |d^m x^p / dt^m|`` at ``|t| <= param`` (bound of the ``m``-th derivatives)."""
    n = s.size - 1
    p = np.arange(n, -1, -1, dtype=float)
    if domain == "z":
        return np.full(param.size, float(np.sum(p**m * s)))
    factor = np.ones(n + 1)
    for i in range(m):
        factor = factor * (p - i)
    keep = factor > 0
    if not np.any(keep):
        return np.zeros(param.size)
    return np.asarray(
        np.power(param[:, None], (p - m)[keep][None, :]) @ (factor * s)[keep], dtype=float
    )


def zero_exclusion_sweep(
    poly: AffinePolynomial,
    domain: Domain,
    rho: float = 1.0,
    *,
    initial: int = 512,
    max_evaluations: int = 1_000_000,
) -> ZeroExclusionCertificate:
    """Certified check that 0 is outside the value set along the whole stability boundary.

    With ``t`` the boundary parameter (angle ``theta``, ``z = e^{j theta}``, or ``w``,
    ``s = j w``), on each interval ``[t_m - h, t_m + h]`` two lower bounds of the distance
    ``d(t)`` from 0 to the value set ``V(t)`` are tried (both valid over the whole interval):

    1. Taylor / Lipschitz: ``d(t_m) - h M_1 - h^2 M_2 / 2 - h^3 L_3 / 6``, ``M_1`` the exact
       largest modulus of the derivative family at ``t_m``, ``M_2`` a bound of the second
       derivatives at ``t_m`` and ``L_3`` a bound of the third derivatives over the interval
       and the box.
    2. Separating direction: with ``n`` the unit vector from the nearest point of ``V(t_m)``
       towards 0, ``d(t) >= -h_{V(t)}(n)`` where ``h_V(n) = Re(n* c) + sum_i |Re(n* g_i)|`` is
       the support function.  Expanding ``c`` and ``g_i`` to second order (exact derivatives
       at ``t_m``) gives a convex piecewise-linear function of the offset, maximal at
       ``+-h``, plus ``h^2 / 2`` times the projected second derivatives and ``h^3 / 6``
       times a bound on the third derivatives.  This one is sharp where the value set slides
       along 0 (a tangency), which the Lipschitz bound is not.

    Intervals are bisected until every one is certified, or a point is found where 0 is in
    the value set or within the rounding allowance of it (then ``excluded`` is False).  For
    ``"s"`` the sweep runs in ``s / w0`` (frequency scaling, :mod:`._scaling`); the returned
    points and limits are in rad/s.

    Parameters
    ----------
    poly : AffinePolynomial
        Family of constant degree (leading coefficient bounded away from 0 over the box).
    domain : {"z", "s"}
        Unit circle (angles ``[0, pi]``, conjugate symmetry) or imaginary axis
        (``[0, R]``, ``R`` = :func:`root_bound`).
    rho : float
        Box scaling about coordinate 0.

    Raises
    ------
    InputError
        If the region swept needs terms beyond the numerical limit
        (:data:`~intervalsysid.interval._scaling.TERM_LIMIT`).

    Examples
    --------
    >>> p = AffinePolynomial([1.0, 3.0, 2.0], [[0.0, 1.0, 0.0]], [-1.0], [1.0])
    >>> zero_exclusion_sweep(p, "s").excluded
    True
    >>> zero_exclusion_sweep(p, "s", rho=4.0).excluded  # s^2 + (3 + a) s + 2, a = -3 reachable
    False
    """
    if domain == "s":
        w0 = polynomial_scale(poly)
        cert = _sweep(scale_polynomial(poly, w0), domain, rho, initial, max_evaluations, w0)
        return _unscale_certificate(cert, w0, poly.degree)
    return _sweep(poly, domain, rho, initial, max_evaluations)


def _unscale_certificate(
    cert: ZeroExclusionCertificate, w0: float, n: int
) -> ZeroExclusionCertificate:
    if w0 == 1.0:
        return cert
    dist = cert.min_distance
    if 0.0 < dist < np.inf:
        with np.errstate(over="ignore"):
            dist = float(np.float64(dist) * np.power(np.float64(w0), n))
    return ZeroExclusionCertificate(
        cert.excluded,
        None if cert.crossing_point is None else cert.crossing_point * w0,
        cert.n_intervals,
        cert.n_evaluations,
        cert.sweep_limit * w0,
        float(dist),
    )


def _sweep(
    poly: AffinePolynomial,
    domain: Domain,
    rho: float = 1.0,
    initial: int = 512,
    max_evaluations: int = 1_000_000,
    w0: float = 1.0,
) -> ZeroExclusionCertificate:
    """:func:`zero_exclusion_sweep` on an (already frequency-scaled) family."""
    p = poly.scaled(rho)
    n = p.degree
    if root_bound(p) == float("inf"):
        raise InputError("the leading coefficient can vanish over the box: degree is not constant")
    cmax = p.coefficient_abs_max()
    # Coefficient moduli of the centre and generator polynomials ("spread", >= every |c_j(a)|).
    sp = spread(p)
    gamma = 16.0 * (n + p.n_params + 2) * _EPS
    if domain == "z":
        limit = float(np.pi)
        check_terms([p], 1.0, "zero-exclusion sweep", domain)
        edges = np.linspace(0.0, limit, initial + 1)
    else:
        limit = root_bound(p) * 1.01 + 1e-300
        check_terms([p], limit, "zero-exclusion sweep", domain, w0, " (the root bound of the box)")
        edges = np.concatenate([[0.0], np.geomspace(limit * 1e-4, limit, initial)])
    rows = np.vstack([(p.nominal + p.center @ p.basis)[None, :], p.half_width[:, None] * p.basis])
    left, width = edges[:-1], np.diff(edges)
    n_eval = 0
    min_dist = float("inf")
    while left.size:
        hw = 0.5 * width
        mid = left + hw
        x = np.exp(1j * mid) if domain == "z" else 1j * mid
        v0, v1, v2 = _boundary_derivatives(rows, mid, domain, (0, 1, 2))
        c, g = v0[:, 0], v0[:, 1:]
        verts, sides, _, _ = zonotope(c, g)
        dist, nearest, inside = nearest_point(verts, sides)
        n_eval += mid.size
        # Rounding allowance: the values, the vertex sums and the distance each err by a few
        # eps times sum_j S_j |x|^j (S = spread); likewise for the derivatives.
        err = gamma * _term_sums(sp, mid, domain, 0)
        if np.any(inside):
            i = int(np.flatnonzero(inside)[0])
            return ZeroExclusionCertificate(False, complex(x[i]), 0, n_eval, limit, 0.0)
        # A distance within the rounding allowance is zero inclusion for all we can tell: a
        # member has a root within rounding of the boundary (flat value sets reach 0 only at
        # isolated frequencies, which bisection converges to).
        touch = dist <= err
        if np.any(touch):
            i = int(np.flatnonzero(touch)[0])
            return ZeroExclusionCertificate(False, complex(x[i]), 0, n_eval, limit, float(dist[i]))
        min_dist = min(min_dist, float(dist.min()))
        top = mid + hw
        err1 = gamma * _term_sums(sp, mid, domain, 1)
        err2 = gamma * _term_sums(sp, mid, domain, 2)
        l3 = _term_sums(cmax, top, domain, 3)  # third derivative of any member on the interval
        s3 = _term_sums(sp, top, domain, 3)  # ... of the centre plus all generators
        # Bound 1: Taylor with the exact largest derivative modulus at the midpoint.
        dverts, _, _ = zonotope_vertices(v1[:, 0], v1[:, 1:])
        m1 = np.max(np.abs(dverts), axis=1) * (1.0 + 1e-12) + err1
        m2 = (np.abs(v2[:, 0]) + np.abs(v2[:, 1:]).sum(axis=1)) * (1.0 + 1e-12) + err2
        ok = dist - hw * (m1 + hw * (0.5 * m2 + hw * l3 / 6.0)) > err
        # Bound 2: support function in the separating direction n = -nearest / |nearest|.
        nconj = np.conj(-nearest / dist)
        a0 = np.real(nconj * c)
        a1 = np.real(nconj * v1[:, 0])
        a2 = np.real(nconj * v2[:, 0])
        b0 = np.real(nconj[:, None] * g)
        b1 = np.real(nconj[:, None] * v1[:, 1:])
        b2 = np.abs(np.real(nconj[:, None] * v2[:, 1:])).sum(axis=1)
        h_plus = a0 + a1 * hw + np.sum(np.abs(b0 + b1 * hw[:, None]), axis=1)
        h_minus = a0 - a1 * hw + np.sum(np.abs(b0 - b1 * hw[:, None]), axis=1)
        curv = np.maximum(a2 + b2, 0.0) + 1e-12 * (np.abs(a2) + b2) + err2
        slack = (1e-12 * (np.abs(a1) + np.sum(np.abs(b1), axis=1)) + err1) * hw
        bound = np.maximum(h_plus, h_minus) + hw**2 * (0.5 * curv + hw * s3 / 6.0) + slack
        ok |= -bound > err
        todo = ~ok
        if not np.any(todo):
            break
        if n_eval > max_evaluations or np.any(width[todo] < 1e-15 * limit):
            return ZeroExclusionCertificate(None, None, int(todo.sum()), n_eval, limit, min_dist)
        left, width = left[todo], width[todo]
        left = np.concatenate([left, left + 0.5 * width])
        width = np.concatenate([0.5 * width, 0.5 * width])
    return ZeroExclusionCertificate(True, None, 0, n_eval, limit, min_dist)


# ---------------------------------------------------------------------------- Kharitonov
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


# ---------------------------------------------------------------------------- segments / edges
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
        jp = 1j ** _ascending_powers(n)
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


# ---------------------------------------------------------------------------- destabilising
def _leading_candidates(poly: AffinePolynomial, rho: float) -> list[NDArray[np.float64]]:
    """Box points whose leading coefficient is tiny or of the wrong sign (degree drop nearby)."""
    p = poly.scaled(rho)
    lead = p.basis[:, 0]
    lc_center = float(p.coefficients(p.center)[0])
    sign = 1.0 if lc_center >= 0 else -1.0
    # The vertex that pushes the leading coefficient hardest towards the other sign.
    far = np.where(sign * lead > 0, p.lower, p.upper)
    lc_far = float(p.coefficients(far)[0])
    out = [far]
    if sign * lc_far < 0:
        # Points on the segment centre -> far where the leading coefficient is small.
        t0 = lc_center / (lc_center - lc_far)
        for frac in (0.999, 0.99, 0.9):
            out.append(p.center + (t0 * frac) * (far - p.center))
    return out


def find_destabilizing(
    poly: AffinePolynomial,
    domain: Domain,
    rho: float = 1.0,
    hints: list[complex] | None = None,
    *,
    seed: int = 0,
    max_candidates: int = MAX_VERTICES,
) -> tuple[NDArray[np.float64], NDArray[np.float64], float] | None:
    """Look for a member of the box ``rho [lower, upper]`` that is verifiably unstable.

    Candidates: preimages of 0 at points just outside the boundary near each ``hint``
    (boundary points where 0 is in the value set: by continuity 0 stays inside slightly
    outside the boundary, so the member found has a root there), the box centre, every
    vertex (or a seeded sample of ``max_candidates`` vertices) and points where the leading
    coefficient degenerates.  Each candidate is checked by its roots; the most unstable is
    returned as ``(coords, coefficients, instability)``, or None if none is unstable.

    Examples
    --------
    >>> p = AffinePolynomial([1.0, 1.0, 2.0], [[0.0, 1.0, 0.0]], [-2.0], [0.0])  # s^2+(1+a)s+2
    >>> coords, coeffs, meas = find_destabilizing(p, "s")
    >>> bool(meas > 0), bool(coeffs[1] < 0)
    (True, True)
    """
    if domain == "s":
        # In s / w0 (frequency scaling); the member's coefficients are recomputed from the
        # original family and max Re(root) scales by w0.
        w0 = polynomial_scale(poly)
        found = _find_destabilizing(
            scale_polynomial(poly, w0),
            domain,
            rho,
            [h / w0 for h in hints or []],
            seed=seed,
            max_candidates=max_candidates,
        )
        if found is None:
            return None
        return found[0], poly.scaled(rho).coefficients(found[0]), found[2] * w0
    return _find_destabilizing(poly, domain, rho, hints, seed=seed, max_candidates=max_candidates)


def _sign_candidates(poly: AffinePolynomial) -> list[NDArray[np.float64]]:
    """Per coefficient, the box vertex pushing it hardest against the leading coefficient's sign.

    A Hurwitz polynomial has all coefficients of one sign, so a member with a coefficient of
    the other sign (or 0) is not Hurwitz.
    """
    sign = 1.0 if float(poly.coefficients(poly.center)[0]) >= 0 else -1.0
    return [np.where(sign * col > 0, poly.lower, poly.upper) for col in poly.basis.T]


def _find_destabilizing(
    poly: AffinePolynomial,
    domain: Domain,
    rho: float = 1.0,
    hints: list[complex] | None = None,
    *,
    seed: int = 0,
    max_candidates: int = MAX_VERTICES,
) -> tuple[NDArray[np.float64], NDArray[np.float64], float] | None:
    """:func:`find_destabilizing` on an (already frequency-scaled) family."""
    p = poly.scaled(rho)
    cands: list[NDArray[np.float64]] = [p.center]
    for x0 in hints or []:
        if domain == "z":
            shifts = [x0 * (1.0 + e) for e in (0.3, 0.1, 0.03, 0.01, 3e-3, 1e-3, 1e-4, 1e-5, 1e-6)]
        else:
            sc = max(1.0, abs(x0))
            shifts = [x0 + e * sc for e in (0.3, 0.1, 0.03, 0.01, 3e-3, 1e-3, 1e-4, 1e-5, 1e-6)]
        vs = value_set(p, np.array(shifts))
        for i in np.flatnonzero(vs.contains_origin):
            cands.append(vs.argmin_coords[i])
    k = p.n_params
    if k and 2**k <= max_candidates:
        cands.extend(p.vertex_coordinates(max_candidates))
    elif k:
        rng = np.random.default_rng(seed)
        bits = rng.integers(0, 2, size=(max_candidates, k))
        cands.extend(np.where(bits == 1, p.upper, p.lower))
    lo, hi = p.leading_range()
    if lo <= 0.0 <= hi or domain == "s":
        cands.extend(_leading_candidates(poly, rho))
    if domain == "s" and k:
        cands.extend(_sign_candidates(p))
    coords = np.array(cands).reshape(len(cands), k)
    coeffs = p.coefficients(coords)
    meas = instability(coeffs, domain)
    # Prefer a member with a finite unstable root over one whose degree drops (a root "at
    # infinity" is an ill-posed member rather than a convincing unstable one).
    finite = np.where(np.isfinite(meas), meas, -np.inf)
    best = int(np.argmax(finite)) if np.max(finite) > 0.0 else int(np.argmax(meas))
    if not meas[best] > 0.0:
        return None
    return coords[best], coeffs[best], float(meas[best])


# ---------------------------------------------------------------------------- margin
@dataclass(frozen=True, eq=False)
class MarginResult:
    """Stability margin of a family: the largest box scaling (about coordinate 0) keeping it stable.

    Attributes
    ----------
    margin : float
        Best estimate (the upper end of the bracket: a member at this scaling has a root on
        the boundary, or its degree drops).  ``inf`` if no scaling up to ``RHO_CAP`` does.
    lower, upper : float
        Certified bracket: stable for every scaling below ``lower``; not stable at ``upper``.
    boundary_point : complex or None
        Where the crossing happens (None for a degree drop or no crossing).
    reason : str
        ``"boundary"``, ``"degree"``, ``"coefficient"`` (s: a coefficient reaches 0 at
        ``upper``, so a member there is not Hurwitz), ``"nominal"`` (the nominal itself is
        not stable), ``"none"``, or ``"numeric-limit"``: the certified ``lower`` is the
        largest scaling whose sweep stays within the numerical limit
        (:data:`~intervalsysid.interval._scaling.TERM_LIMIT`), below the smallest
        destabilising scaling found (``upper``, ``inf`` if none).
    """

    margin: float
    lower: float
    upper: float
    boundary_point: complex | None
    reason: str

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary (``inf`` as None)."""
        return {
            "margin": float_or_none(self.margin),
            "lower": float_or_none(self.lower),
            "upper": float_or_none(self.upper),
            "boundary_point": None
            if self.boundary_point is None
            else complex_pair(self.boundary_point),
            "reason": self.reason,
        }


def _leading_rho(poly: AffinePolynomial) -> float:
    """Smallest scaling at which the leading coefficient can reach 0."""
    lc0 = float(poly.nominal[0])
    terms_lo = np.minimum(poly.lower * poly.basis[:, 0], poly.upper * poly.basis[:, 0]).sum()
    terms_hi = np.maximum(poly.lower * poly.basis[:, 0], poly.upper * poly.basis[:, 0]).sum()
    if lc0 == 0.0:
        return 0.0
    if lc0 > 0:
        return float(-lc0 / terms_lo) if terms_lo < 0 else float("inf")
    return float(-lc0 / terms_hi) if terms_hi > 0 else float("inf")


def _boundary_grid(
    poly: AffinePolynomial, domain: Domain, limit: float, n: int
) -> NDArray[np.float64]:
    """Grid of boundary parameters (angle or rad/s), refined near the nominal's roots."""
    if domain == "z":
        base = np.linspace(0.0, np.pi, n)
    else:
        base = np.concatenate([[0.0], np.geomspace(limit * 1e-6, limit, n - 1)])
    roots = roots_batch(poly.nominal[None, :])[0]
    roots = roots[np.isfinite(roots)]
    extra = []
    offsets = np.geomspace(1e-7, 0.3, 48)
    for r in roots:
        if domain == "z":
            centre, width = abs(np.angle(r)), max(abs(1.0 - abs(r)), 1e-9)
            pts = centre + np.concatenate([-offsets, [0.0], offsets]) * max(width * 30, 1e-6)
            extra.append(pts[(pts >= 0) & (pts <= np.pi)])
        else:
            centre, width = abs(r.imag), max(abs(r.real), 1e-9 * max(1.0, abs(r)))
            pts = centre + np.concatenate([-offsets, [0.0], offsets]) * max(width * 30, 1e-9)
            extra.append(pts[(pts >= 0) & (pts <= limit)])
    return np.unique(np.concatenate([base, *extra])) if extra else base


def _param_point(t: NDArray[np.float64] | float, domain: Domain) -> NDArray[np.complex128]:
    tt = np.atleast_1d(np.asarray(t, dtype=float))
    return np.exp(1j * tt) if domain == "z" else 1j * tt


def _refine_min(
    poly: AffinePolynomial,
    domain: Domain,
    t_grid: NDArray[np.float64],
    g: NDArray[np.float64],
    limit: float,
) -> tuple[float, float]:
    """Refine the smallest crossing scales found on the grid; returns ``(rho, t)``."""
    order = np.argsort(g)
    best_rho, best_t = float(g[order[0]]), float(t_grid[order[0]])
    seen: list[int] = []
    for i in order[:8]:
        if not np.isfinite(g[i]) or any(abs(int(i) - j) <= 1 for j in seen):
            continue
        seen.append(int(i))
        a = t_grid[max(int(i) - 1, 0)]
        b = t_grid[min(int(i) + 1, t_grid.size - 1)]
        if b <= a:
            continue
        local = np.linspace(a, b, 65)
        gl = _crossing_scale(poly, _param_point(local, domain))
        j = int(np.argmin(gl))
        a2, b2 = local[max(j - 1, 0)], local[min(j + 1, local.size - 1)]
        if np.isfinite(gl[j]) and b2 > a2:
            # Capped objective: Brent's parabolic steps must not see inf (no crossing there).
            with np.errstate(all="ignore"):
                res = minimize_scalar(
                    lambda t: min(float(_crossing_scale(poly, _param_point(t, domain))[0]), 1e12),
                    bounds=(a2, b2),
                    method="bounded",
                    options={"xatol": 1e-13 * max(1.0, abs(b2)), "maxiter": 200},
                )
            cand = [(float(gl[j]), float(local[j]))]
            if res.fun < 1e12:
                cand.append((float(res.fun), float(res.x)))
            rho_c, t_c = min(cand)
            if rho_c < best_rho:
                best_rho, best_t = rho_c, t_c
    return best_rho, best_t


def _active(poly: AffinePolynomial) -> NDArray[np.bool_]:
    """Coordinates that move the polynomial under scaling about 0 (box and basis non-zero)."""
    return ((np.abs(poly.lower) + np.abs(poly.upper)) > 0) & np.any(poly.basis != 0, axis=1)


def _single_parameter_crossings(poly: AffinePolynomial, domain: Domain) -> tuple[float, float]:
    """Exact smallest crossing scale of a one-parameter family ``p_0 + a q``: ``(rho, t)``.

    Its value sets are segments, on the line through 0 only where ``Im(P_0 conj Q) = 0``:
    the polynomial of the segment lemma, whose boundary roots are the only candidates.  At
    each, ``a = -P_0 / Q`` is real and needs the scaling ``a / u`` or ``a / l``.
    """
    i = int(np.flatnonzero(_active(poly))[0])
    p0 = poly.nominal  # the other coordinates are 0 (or have a zero basis polynomial)
    q = poly.basis[i]
    lo, hi = float(poly.lower[i]), float(poly.upper[i])
    n = poly.degree
    cands: list[complex] = []
    if domain == "z":
        # np.convolve, not np.polymul: q usually has a leading 0 that must not be trimmed.
        h = np.convolve(p0, q[::-1]) - np.convolve(p0[::-1], q)
        cands += [1.0 + 0j, -1.0 + 0j]
        hz = np.trim_zeros(h, "f")
        if hz.size > 1:
            r = np.roots(hz)
            on = r[np.abs(np.abs(r) - 1.0) < 1e-6]
            cands += list(on / np.abs(on))
    else:
        jp = 1j ** _ascending_powers(n)
        f = np.convolve(p0 * jp, np.conj(q * jp)).imag
        f = np.trim_zeros(f, "f")
        cands.append(0j)
        if f.size > 1:
            r = np.roots(f)
            real = r[np.abs(r.imag) < 1e-7 * np.maximum(1.0, np.abs(r))].real
            cands += [1j * abs(w) for w in real]
    x = np.array(cands, dtype=complex)
    vp, vq = polyval(p0, x), polyval(q, x)
    best, best_t = float("inf"), 0.0
    for k in range(x.size):
        if vq[k] == 0:
            continue
        a = -vp[k] / vq[k]
        if abs(a.imag) > 1e-8 * max(abs(a), 1e-300):
            continue
        ar = float(a.real)
        rho = (
            0.0
            if ar == 0
            else (
                ar / hi if ar > 0 and hi > 0 else (ar / lo if ar < 0 and lo < 0 else float("inf"))
            )
        )
        t = float(np.angle(x[k])) if domain == "z" else float(x[k].imag)
        if rho < best:
            best, best_t = rho, abs(t)
    return best, best_t


def _sign_rho(poly: AffinePolynomial) -> float:
    """Smallest scaling at which some coefficient can reach 0 or the leading one's opposite sign.

    A Hurwitz polynomial has all coefficients of one sign, so this bounds the margin of an
    s-family from above (``0`` if the nominal itself violates it).
    """
    sign = 1.0 if float(poly.nominal[0]) >= 0 else -1.0
    nom = sign * poly.nominal
    terms = sign * poly.basis * poly.lower[:, None], sign * poly.basis * poly.upper[:, None]
    down = np.minimum(*terms).sum(axis=0)  # most negative change per unit scaling
    if np.any(nom <= 0.0):
        return 0.0
    with np.errstate(divide="ignore"):
        rho = np.where(down < 0, nom / np.where(down < 0, -down, 1.0), np.inf)
    return float(np.min(rho))


def _numeric_rho(hull: AffinePolynomial, domain: Domain) -> float:
    """Largest scaling (up to ``RHO_CAP``) whose zero-exclusion sweep stays within the limit."""

    def within(rho: float) -> bool:
        p = hull.scaled(rho)
        radius = 1.0 if domain == "z" else root_bound(p) * 1.01
        return bool(np.isfinite(radius)) and log_terms(spread(p), radius) <= np.log(TERM_LIMIT)

    if within(RHO_CAP):
        return float("inf")
    lo, hi = 0.0, RHO_CAP
    for _ in range(80):
        mid = 0.5 * (lo + hi) if hi < 4.0 * max(lo, 1e-300) else np.sqrt(max(lo, 1e-30) * hi)
        if within(mid):
            lo = mid
        else:
            hi = mid
        if hi - lo <= 1e-9 * hi:
            break
    return float(lo)


def stability_margin(
    poly: AffinePolynomial,
    domain: Domain,
    *,
    rtol: float = 1e-6,
    grid: int = 4096,
    max_evaluations: int = 2_000_000,
) -> MarginResult:
    """Largest ``rho`` such that the family over ``rho' [lower, upper]`` is stable for all
    ``rho' < rho`` (scaled about coordinate 0, i.e. about the nominal polynomial).

    For ``"s"`` the computation runs in ``s / w0`` (frequency scaling, which preserves the
    Hurwitz property); ``boundary_point`` is in rad/s.

    Examples
    --------
    >>> # s^2 + (1 + a) s + 2, a in [-0.5, 0.5]: the s coefficient reaches 0 at rho = 2
    >>> m = stability_margin(AffinePolynomial([1.0, 1.0, 2.0], [[0.0, 1.0, 0.0]], [-0.5],
    ...                                       [0.5]), "s")
    >>> round(m.margin, 6), m.reason
    (2.0, 'boundary')
    """
    if domain == "s":
        w0 = polynomial_scale(poly)
        return _unscale_margin(
            _stability_margin(scale_polynomial(poly, w0), domain, rtol, grid, max_evaluations), w0
        )
    return _stability_margin(poly, domain, rtol, grid, max_evaluations)


def _unscale_margin(m: MarginResult, w0: float) -> MarginResult:
    if w0 == 1.0 or m.boundary_point is None:
        return m
    return MarginResult(m.margin, m.lower, m.upper, m.boundary_point * w0, m.reason)


def _stability_margin(
    poly: AffinePolynomial, domain: Domain, rtol: float, grid: int, max_evaluations: int
) -> MarginResult:
    """:func:`stability_margin` on an (already frequency-scaled) family."""
    nominal_meas = float(instability(poly.nominal[None, :], domain)[0])
    if not nominal_meas < 0.0:
        return MarginResult(0.0, 0.0, 0.0, None, "nominal")
    # Certification needs nested boxes: use the smallest box containing 0 and the box (it
    # contains every rho' [l, u], rho' <= rho), exact when the box contains 0 as usual.
    hull = AffinePolynomial(
        poly.nominal, poly.basis, np.minimum(poly.lower, 0.0), np.maximum(poly.upper, 0.0)
    )
    # Over all rho' <= rho the leading coefficient ranges over exactly the hull's range.
    rho_lead = _leading_rho(hull)
    # s: a coefficient reaching 0 bounds the margin (all coefficients of a Hurwitz polynomial
    # have one sign), and keeps the region searched small for badly posed boxes.
    rho_sign = _sign_rho(hull) if domain == "s" else float("inf")
    rho_num = _numeric_rho(hull, domain)
    probe = min(rho_lead * 0.5, 1.0, rho_sign) if np.isfinite(rho_lead) else min(1.0, rho_sign)
    if domain == "z":
        limit = np.pi
    else:
        limit = root_bound(poly.scaled(probe)) * 4.0 + 1e-300
        # The search grid stays where the terms are within the numerical limit.
        limit = min(limit, _term_radius(spread(poly.scaled(max(probe, 1e-300)))))
    t_grid = _boundary_grid(poly, domain, limit, grid)
    g = _crossing_scale(poly, _param_point(t_grid, domain))
    rho_b, t_b = _refine_min(poly, domain, t_grid, g, limit)
    if np.count_nonzero(_active(poly)) == 1:
        # One effective parameter: flat value sets cross 0 only at isolated frequencies,
        # which a grid misses; they are the boundary roots of one polynomial.
        rho_1, t_1 = _single_parameter_crossings(poly, domain)
        if rho_1 < rho_b:
            rho_b, t_b = rho_1, t_1
    for _ in range(30):
        rho_hat = min(rho_b, rho_lead)
        reason = "boundary" if rho_b <= rho_lead else "degree"
        if rho_sign < rho_hat and not rho_b <= rho_sign * (1.0 + 1e-9):
            rho_hat, reason = rho_sign, "coefficient"
        if not np.isfinite(rho_hat) or rho_hat > RHO_CAP:
            rho_test, rho_hat, reason = RHO_CAP, float("inf"), "none"
        else:
            rho_test = rho_hat * (1.0 - rtol)
        capped = rho_test > rho_num
        if capped:
            rho_test = rho_num
        cert = _sweep(hull, domain, rho_test, max_evaluations=max_evaluations)
        point = complex(_param_point(t_b, domain)[0]) if reason == "boundary" else None
        if cert.excluded:
            if capped:
                return MarginResult(rho_hat, rho_test, rho_hat, point, "numeric-limit")
            return MarginResult(rho_hat, rho_test, rho_hat, point, reason)
        if cert.excluded is False:
            assert cert.crossing_point is not None
            # 0 entered the value set before rho_hat where the grid did not look: refine.
            xc = cert.crossing_point
            tc = float(np.angle(xc)) if domain == "z" else float(xc.imag)
            span = (np.pi if domain == "z" else limit) * 1e-3
            local = np.unique(
                np.concatenate([[tc], np.linspace(max(tc - span, 0.0), tc + span, 257)])
            )
            gl = _crossing_scale(poly, _param_point(local, domain))
            rho_new, t_new = _refine_min(poly, domain, local, gl, limit)
            if rho_new < rho_b and rho_new < rho_test:
                rho_b, t_b = rho_new, t_new
                continue
        # No closed-form progress (a flat value set touches 0 only at isolated frequencies,
        # a crossing within the rounding allowance, or the sweep ran out of budget): bisect
        # on the certified sweep.
        return _bisect_margin(hull, domain, rho_test, rho_hat, reason, rtol, max_evaluations, cert)
    return MarginResult(rho_hat, 0.0, rho_hat, None, reason)


def _term_radius(s: NDArray[np.float64]) -> float:
    """Largest ``r`` with every term ``S_k r^k <= TERM_LIMIT``."""
    powers = np.arange(s.size - 1, -1, -1, dtype=float)
    pos = (s > 0) & (powers > 0)
    if not np.any(pos):
        return float("inf")
    return float(np.exp(np.min((np.log(TERM_LIMIT) - np.log(s[pos])) / powers[pos])))


def _bisect_margin(
    hull: AffinePolynomial,
    domain: Domain,
    rho_fail: float,
    rho_hat: float,
    reason: str,
    rtol: float,
    max_evaluations: int,
    cert: ZeroExclusionCertificate,
) -> MarginResult:
    """Bisection on the certified sweep between 0 (nominal stable) and a failing scaling.

    The failing scaling is usually just above the margin (a crossing within the rounding
    allowance, or one the grid missed nearby): scalings ``rho_fail (1 - 10^-k)`` are tried
    first, from ``k = 5`` down, so the bracket is found in a few sweeps.
    """
    lo, hi = 0.0, rho_fail
    point = cert.crossing_point
    steps = [1e-5, 1e-4, 1e-3, 1e-2, 1e-1]
    for _ in range(200):
        if hi - lo <= rtol * hi:
            break
        if lo == 0.0 and steps:
            mid = rho_fail * (1.0 - steps.pop(0))
            if mid <= lo or mid >= hi:
                continue
        elif lo == 0.0:
            mid = hi / 4.0
        else:
            mid = np.sqrt(lo * hi) if hi > 4.0 * lo else 0.5 * (lo + hi)
        c = _sweep(hull, domain, mid, max_evaluations=max_evaluations)
        if c.excluded:
            lo = mid
        else:
            hi = mid
            if c.crossing_point is not None:
                point = c.crossing_point
    if hi < rho_hat or not np.isfinite(rho_hat):
        reason = "boundary" if point is not None else reason
        return MarginResult(float(hi), float(lo), float(hi), point, reason)
    return MarginResult(rho_hat, float(lo), rho_hat, point, reason)


# ---------------------------------------------------------------------------- robust stability
@dataclass(frozen=True, eq=False)
class PolynomialStability:
    """Robust stability of one affine polynomial family.

    Attributes
    ----------
    robustly_stable : bool or None
        None only if the certified sweep ran out of budget (a family within rounding of the
        boundary).
    method : str
        ``"kharitonov"``, ``"zero-exclusion"`` or ``"degree-drop"`` (leading coefficient
        vanishes inside the box, so the family is not of constant degree).
    margin : MarginResult
    destabilizing_coords, destabilizing_coefficients : ndarray or None
    destabilizing_instability : float or None
        ``max |root| - 1`` (z) or ``max Re(root)`` (s) of that member (> 0: verified).
    certificate : ZeroExclusionCertificate or None
    kharitonov : ndarray or None
        The four Kharitonov polynomials when that method applied.
    """

    robustly_stable: bool | None
    method: str
    margin: MarginResult
    destabilizing_coords: NDArray[np.float64] | None
    destabilizing_coefficients: NDArray[np.float64] | None
    destabilizing_instability: float | None
    certificate: ZeroExclusionCertificate | None
    kharitonov: NDArray[np.float64] | None = None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary of everything above."""
        return {
            "robustly_stable": self.robustly_stable,
            "method": self.method,
            "margin": self.margin.to_dict(),
            "destabilizing_coords": None
            if self.destabilizing_coords is None
            else float_list(self.destabilizing_coords),
            "destabilizing_coefficients": None
            if self.destabilizing_coefficients is None
            else float_list(self.destabilizing_coefficients),
            "destabilizing_instability": None
            if self.destabilizing_instability is None
            else float_or_none(self.destabilizing_instability),
            "certificate": None if self.certificate is None else self.certificate.to_dict(),
            "kharitonov": None
            if self.kharitonov is None
            else [float_list(k) for k in self.kharitonov],
        }


def robust_stability(
    poly: AffinePolynomial,
    domain: Domain,
    *,
    method: Literal["auto", "zero-exclusion", "kharitonov", "edge-theorem"] = "auto",
    rtol: float = 1e-6,
    seed: int = 0,
) -> PolynomialStability:
    """Robust stability, margin and (if any) a destabilising member of a polynomial family.

    ``method="auto"`` uses Kharitonov's theorem for a continuous interval polynomial and the
    certified zero-exclusion sweep otherwise (any polytope, both domains).  Two exact
    necessary conditions come first, whatever the method: a leading coefficient that can
    vanish (``"degree-drop"``) and, for ``"s"``, a coefficient that can reach 0 or the sign
    opposite to the leading one (``"coefficient-sign"``: all coefficients of a Hurwitz
    polynomial have one sign).  For ``"s"`` everything runs in ``s / w0`` (frequency scaling,
    :mod:`._scaling`); points are reported in rad/s, the destabilising member's coefficients
    are recomputed from ``poly`` and its ``max Re(root)`` is in 1/s.

    Examples
    --------
    >>> # z^2 + a1 z + a0 is Schur iff |a0| < 1 and |a1| < 1 + a0 (the stability triangle)
    >>> p = AffinePolynomial([1.0, 0.0, 0.5], np.eye(3)[1:], [-0.2, -0.2], [0.2, 0.2])
    >>> r = robust_stability(p, "z")
    >>> r.robustly_stable, r.method, round(r.margin.margin, 6)
    (True, 'zero-exclusion', 2.5)
    >>> # s^2 + (1 + a) s + 1 with a in [-1.5, 0.5]: a member has a negative s coefficient
    >>> q = AffinePolynomial([1.0, 1.0, 1.0], [[0.0, 1.0, 0.0]], [-1.5], [0.5])
    >>> r = robust_stability(q, "s")
    >>> r.robustly_stable, r.method, r.destabilizing_coefficients.tolist()
    (False, 'coefficient-sign', [1.0, -0.5, 1.0])
    """
    if method not in ("auto", "zero-exclusion", "kharitonov", "edge-theorem"):
        raise InputError(f"unknown stability method {method!r}")
    if method == "kharitonov" and domain != "s":
        raise InputError("Kharitonov's theorem is for Hurwitz (s-domain) stability")
    if method == "kharitonov":
        kharitonov_polynomials(poly)  # InputError unless an interval polynomial
    if domain != "s":
        return _robust_stability(poly, domain, method, rtol, seed)
    w0 = polynomial_scale(poly)
    res = _robust_stability(scale_polynomial(poly, w0), domain, method, rtol, seed, w0)
    if w0 == 1.0:
        return res
    coords = res.destabilizing_coords
    return PolynomialStability(
        robustly_stable=res.robustly_stable,
        method=res.method,
        margin=_unscale_margin(res.margin, w0),
        destabilizing_coords=coords,
        destabilizing_coefficients=None if coords is None else poly.coefficients(coords),
        destabilizing_instability=None
        if res.destabilizing_instability is None
        else res.destabilizing_instability * w0,
        certificate=None
        if res.certificate is None
        else _unscale_certificate(res.certificate, w0, poly.degree),
        kharitonov=None if res.kharitonov is None else kharitonov_polynomials(poly),
    )


def _robust_stability(
    poly: AffinePolynomial,
    domain: Domain,
    method: str,
    rtol: float,
    seed: int,
    w0: float = 1.0,
) -> PolynomialStability:
    """:func:`robust_stability` on an (already frequency-scaled) family."""
    if method == "auto":
        method = "kharitonov" if domain == "s" and poly.is_interval() else "zero-exclusion"
    margin = _stability_margin(poly, domain, rtol, 4096, 2_000_000)
    lo, hi = poly.leading_range()
    hints: list[complex] = []
    if margin.boundary_point is not None and margin.margin <= 1.0:
        hints.append(margin.boundary_point)
    cert: ZeroExclusionCertificate | None = None
    kh: NDArray[np.float64] | None = None
    stable: bool | None
    if lo <= 0.0 <= hi:
        method_used = "degree-drop"
        stable = False
    elif domain == "s" and _sign_violated(poly):
        # Exact: some member has a coefficient of the wrong sign (or 0), so it is not
        # Hurwitz; no sweep is needed (and none could run on a badly posed box whose
        # members have roots far beyond the nominal's).
        method_used = "coefficient-sign"
        stable = False
    else:
        method_used = method
        center_stable = bool(instability(poly.coefficients(poly.center)[None, :], domain)[0] < 0)
        if method == "kharitonov":
            stable, kh, _ = kharitonov_test(poly)
        elif method == "edge-theorem":
            stable, _ = _edge_theorem_test(poly, domain, 1024, w0)
        else:
            cert = _sweep(poly, domain, w0=w0)
            if cert.crossing_point is not None:
                hints.insert(0, cert.crossing_point)
            stable = None if cert.excluded is None else (bool(cert.excluded) and center_stable)
    found = None
    if stable is not True:
        found = _find_destabilizing(poly, domain, hints=hints, seed=seed)
        if found is None and margin.margin < 1.0 and margin.boundary_point is not None:
            # Just above the margin the crossing point lies strictly inside the value set.
            rho_up = min(1.0, margin.margin * (1.0 + 1e-3))
            found = _find_destabilizing(
                poly, domain, rho=rho_up, hints=[margin.boundary_point], seed=seed
            )
            # A point of the rho_up box is a member only if it lies in the unit box (always
            # when the box contains 0: then rho_up [l, u] is inside [l, u]).
            if found is not None and not poly.contains(found[0]):
                found = None
        if found is not None and stable is None:
            stable = False
    return PolynomialStability(
        robustly_stable=stable,
        method=method_used,
        margin=margin,
        destabilizing_coords=None if found is None else found[0],
        destabilizing_coefficients=None if found is None else found[1],
        destabilizing_instability=None if found is None else found[2],
        certificate=cert,
        kharitonov=kh,
    )


def _sign_violated(poly: AffinePolynomial) -> bool:
    """Whether some member of the box has a coefficient of the leading one's opposite sign or 0."""
    lo, hi = poly.coefficient_bounds()
    if lo[0] > 0:
        return bool(np.any(lo <= 0.0))
    return bool(np.any(hi >= 0.0))


# ---------------------------------------------------------------------------- family level
@dataclass(frozen=True, eq=False)
class DestabilizingMember:
    """A member of the family shown unstable by its roots.

    ``numerator`` / ``denominator`` are the box coordinates ``a`` / ``b``; ``characteristic``
    the coefficients of the open-loop denominator (or of ``D D_c + N N_c`` in closed loop).
    """

    numerator: NDArray[np.float64]
    denominator: NDArray[np.float64]
    characteristic: NDArray[np.float64]
    roots: NDArray[np.complex128]
    instability: float

    def to_dict(self) -> dict[str, Any]:
        """``{"numerator": [a_i], "denominator": [b_i], "characteristic": [coeffs]}``."""
        return {
            "numerator": float_list(self.numerator),
            "denominator": float_list(self.denominator),
            "characteristic": float_list(self.characteristic),
        }


@dataclass(frozen=True, eq=False)
class StabilityResult:
    """Robust stability of a family's poles (open loop) or of its closed loop with a controller.

    ``to_dict()`` is the ``stability`` entry of ``analysis.json``:
    ``{robustly_stable, method, margin, destabilizing_member}`` (``margin`` null when
    infinite; ``destabilizing_member`` null when the family is stable).
    """

    robustly_stable: bool | None
    method: str
    margin: float
    margin_lower: float
    margin_upper: float
    destabilizing_member: DestabilizingMember | None
    closed_loop: bool
    characteristic_family: AffinePolynomial
    details: PolynomialStability = field(repr=False)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary in the ``analysis.json`` layout."""
        return {
            "robustly_stable": self.robustly_stable,
            "method": self.method,
            "margin": float_or_none(self.margin),
            "destabilizing_member": (
                None if self.destabilizing_member is None else self.destabilizing_member.to_dict()
            ),
        }


def family_stability(
    family: AffineFamily,
    controller: Controller | None = None,
    *,
    rtol: float = 1e-6,
    seed: int = 0,
) -> StabilityResult:
    """Robust stability of the family's denominator, or of ``D D_c + N N_c`` with a controller.

    In closed loop the characteristic family is affine in the joint coordinates ``(a, b)``
    (:func:`~intervalsysid.interval.family.closed_loop_polynomial`) and the margin scales
    both boxes together.  In open loop the numerator does not matter; a destabilising
    member is reported with the numerator coordinates nearest to 0 in its box (the nominal
    numerator when its box contains 0).

    Examples
    --------
    >>> fam = AffineFamily.from_dict({"domain": "s", "numerator": [1.0],
    ...     "denominator": {"nominal": [1.0, 1.0, 1.0], "basis": [[0, 1, 0], [0, 0, 1]],
    ...                     "lower": [-0.5, -0.5], "upper": [0.5, 0.5]}})
    >>> res = family_stability(fam)
    >>> res.to_dict()["robustly_stable"], res.method, round(res.margin, 6)
    (True, 'kharitonov', 2.0)
    >>> cl = family_stability(fam, Controller("s", None, [-0.8], [1.0]))  # u = 0.8 y: positive
    >>> cl.robustly_stable, cl.destabilizing_member.characteristic.tolist()
    (False, [1.0, 0.5, -0.30000000000000004])
    """
    if controller is not None:
        poly = closed_loop_polynomial(family, controller)
    else:
        poly = family.denominator
    res = robust_stability(poly, family.domain, rtol=rtol, seed=seed)
    member = None
    if res.destabilizing_coords is not None:
        assert res.destabilizing_coefficients is not None
        coords = res.destabilizing_coords
        kn = family.numerator.n_params
        if controller is not None:
            a, b = coords[:kn], coords[kn:]
        else:
            a, b = family.numerator.nearest_in_box(), coords
        chars = res.destabilizing_coefficients
        member = DestabilizingMember(
            numerator=np.asarray(a, dtype=float),
            denominator=np.asarray(b, dtype=float),
            characteristic=np.asarray(chars, dtype=float),
            roots=scaled_roots(chars[None, :], family.domain)[0],
            instability=float(res.destabilizing_instability or 0.0),
        )
    return StabilityResult(
        robustly_stable=res.robustly_stable,
        method=res.method,
        margin=res.margin.margin,
        margin_lower=res.margin.lower,
        margin_upper=res.margin.upper,
        destabilizing_member=member,
        closed_loop=controller is not None,
        characteristic_family=poly,
        details=res,
    )
