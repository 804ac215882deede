"""The stability margin: the largest scaling of the box about the nominal that keeps it stable.

The margin is the largest ``rho`` such that every family over ``rho' [lower, upper]``,
``0 <= rho' < rho``, is stable.  Per boundary point the smallest scaling that puts 0 into the
value set is closed-form (:func:`~intervalsysid.interval.valueset.crossing_scale`); the
minimum over the boundary is located on a grid refined near the roots of the nominal, and is
then certified from below by a zero-exclusion sweep at ``rho (1 - rtol)``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import minimize_scalar

from intervalsysid.interval._poly import instability, polyval, roots_batch
from intervalsysid.interval._scaling import (
    TERM_LIMIT,
    log_terms,
    polynomial_scale,
    root_bound,
    scale_polynomial,
    spread,
)
from intervalsysid.interval.family import AffinePolynomial, Domain
from intervalsysid.interval.stability._common import descending_powers
from intervalsysid.interval.stability.zero_exclusion import ZeroExclusionCertificate, _sweep
from intervalsysid.interval.valueset import _crossing_scale
from intervalsysid.jsonutil import complex_pair, float_or_none

__all__ = ["RHO_CAP", "MarginResult", "stability_margin"]

# Margins beyond this are reported as infinite (no finite scaling destabilises the family).
RHO_CAP = 1e6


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
        jp = 1j ** descending_powers(n)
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
