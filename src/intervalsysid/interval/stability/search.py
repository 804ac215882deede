"""The search for a verifiably unstable member of a box (a destabilising member).

Candidates are checked by their roots: preimages of 0 just outside the stability boundary near
given boundary points, the box centre, the vertices (or a seeded sample of them) and points
where the leading coefficient degenerates or a coefficient takes the wrong sign.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from intervalsysid.interval._poly import instability
from intervalsysid.interval._scaling import polynomial_scale, scale_polynomial
from intervalsysid.interval.family import MAX_VERTICES, AffinePolynomial, Domain
from intervalsysid.interval.valueset import value_set

__all__ = ["find_destabilizing"]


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
