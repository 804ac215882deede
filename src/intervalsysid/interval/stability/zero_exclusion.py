"""The certified zero-exclusion sweep along the stability boundary (any polytope, both domains).

A family of constant degree over a connected box with one stable member is robustly stable
iff ``0`` is outside its value set at every point of the stability boundary (unit circle /
imaginary axis) -- the boundary crossing theorem and the zero exclusion condition (Frazer and
Duncan 1929; Barmish 1994; Bhattacharyya, Chapellat and Keel 1995).  The sweep is certified:
on a frequency interval of half width ``h`` around ``w_m`` the distance from 0 to the value
set is bounded below over the whole interval (see :func:`zero_exclusion_sweep` for the two
bounds used), and intervals are bisected until every one is certified or a point with 0 in
the value set is found.  A rounding allowance ``16 (n + k + 2) eps sum_j s_j |x|^j``
(``s_j``: modulus of the centre's ``j``-th coefficient plus those of all generators) is added
to every bound; on the imaginary axis only ``|w| <= R`` is swept, ``R`` the Fujiwara root
bound of the whole box (no member has a root beyond it).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from intervalsysid.errors import InputError
from intervalsysid.interval._scaling import (
    check_terms,
    polynomial_scale,
    root_bound,
    scale_polynomial,
    spread,
)
from intervalsysid.interval.family import AffinePolynomial, Domain
from intervalsysid.interval.valueset import nearest_point, zonotope, zonotope_vertices
from intervalsysid.jsonutil import complex_pair, float_or_none

__all__ = ["ZeroExclusionCertificate", "zero_exclusion_sweep"]

_EPS = np.finfo(float).eps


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
    ``"s"`` the sweep runs in ``s / w0`` (frequency scaling,
    :mod:`~intervalsysid.interval._scaling`); the returned points and limits are in rad/s.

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
