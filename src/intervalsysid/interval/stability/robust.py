"""Robust stability of a polynomial family and of a transfer-function family (open or closed loop).

:func:`robust_stability` combines the methods of this package for one affine polynomial
family: exact necessary conditions first (degree drop, coefficient signs), then Kharitonov's
theorem, the certified zero-exclusion sweep or the edge theorem, the margin and, if the family
is not shown stable, a destabilising member.  :func:`family_stability` applies it to the
denominator of an :class:`~intervalsysid.interval.family.AffineFamily` (open loop) or to the
closed-loop characteristic family ``D D_c + N N_c`` with a fixed controller.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from intervalsysid.errors import InputError
from intervalsysid.interval._display import Display, number
from intervalsysid.interval._poly import instability
from intervalsysid.interval._scaling import polynomial_scale, scale_polynomial, scaled_roots
from intervalsysid.interval.family import (
    AffineFamily,
    AffinePolynomial,
    Controller,
    Domain,
    closed_loop_polynomial,
)
from intervalsysid.interval.interop import as_controller
from intervalsysid.interval.poles import damping_ratio, natural_frequency
from intervalsysid.interval.stability.edges import _edge_theorem_test
from intervalsysid.interval.stability.kharitonov import kharitonov_polynomials, kharitonov_test
from intervalsysid.interval.stability.margin import (
    MarginResult,
    _stability_margin,
    _unscale_margin,
)
from intervalsysid.interval.stability.search import _find_destabilizing
from intervalsysid.interval.stability.zero_exclusion import (
    ZeroExclusionCertificate,
    _sweep,
    _unscale_certificate,
)
from intervalsysid.jsonutil import float_list, float_or_none

__all__ = [
    "DestabilizingMember",
    "PolynomialStability",
    "StabilityResult",
    "family_stability",
    "instability_explanation",
    "robust_stability",
]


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
    :mod:`~intervalsysid.interval._scaling`); points are reported in rad/s, the destabilising
    member's coefficients are recomputed from ``poly`` and its ``max Re(root)`` is in 1/s.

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


@dataclass(frozen=True, eq=False, repr=False)
class StabilityResult(Display):
    """Robust stability of a family's poles (open loop) or of its closed loop with a controller.

    ``to_dict()`` is the ``stability`` entry of ``analysis.json``:
    ``{robustly_stable, method, margin, destabilizing_member}`` (``margin`` null when
    infinite; ``destabilizing_member`` null when the family is stable).

    Examples
    --------
    >>> from intervalsysid.interval.examples import minimast_standin
    >>> family_stability(minimast_standin())
    <StabilityResult: family robustly stable (zero-exclusion), margin 5.908>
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
    explanation: dict[str, Any] | None = None

    @property
    def verdict(self) -> str:
        """``"robustly stable"``, ``"NOT robustly stable"`` or ``"undecided"``."""
        return {True: "robustly stable", False: "NOT robustly stable", None: "undecided"}[
            self.robustly_stable
        ]

    def _display_rows(self) -> list[tuple[str, str]]:
        rows = [
            ("what", "closed loop" if self.closed_loop else "family (open loop)"),
            ("verdict", self.verdict),
            ("method", self.method),
            (
                "stability margin",
                f"{number(self.margin)} (bracket {number(self.margin_lower)} to "
                f"{number(self.margin_upper)})",
            ),
        ]
        m = self.destabilizing_member
        if m is not None:
            worst = m.roots[np.argmax(np.abs(m.roots))] if m.roots.size else None
            rows.append(
                (
                    "destabilizing member",
                    f"instability {number(m.instability)}"
                    + ("" if worst is None else f", root {complex(worst):.4g}"),
                )
            )
        return rows

    def summary(self) -> str:
        """The verdict, the method and the margin (and a destabilizing member), a few lines."""
        return "\n".join(f"{key}: {value}" for key, value in self._display_rows())

    def __repr__(self) -> str:
        what = "closed loop" if self.closed_loop else "family"
        margin = number(self.margin)
        return f"<StabilityResult: {what} {self.verdict} ({self.method}), margin {margin}>"

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary in the ``analysis.json`` layout."""
        return {
            "robustly_stable": self.robustly_stable,
            "method": self.method,
            "margin": float_or_none(self.margin),
            "destabilizing_member": (
                None if self.destabilizing_member is None else self.destabilizing_member.to_dict()
            ),
            "explanation": self.explanation,
        }


def instability_explanation(
    poly: AffinePolynomial, domain: Domain, dt: float | None, margin: MarginResult
) -> dict[str, Any]:
    """Where and why a family that is not robustly stable first reaches the boundary.

    ``reason`` is the margin's (``"boundary"``: a root reaches the unit circle or the
    imaginary axis at the box scaling ``margin``; ``"coefficient"``, ``"degree"``,
    ``"nominal"``: the nominal polynomial itself is not stable).  At a boundary crossing
    ``z*``, the **mode** is the nominal root nearest to ``z*`` (its frequency in Hz, or in
    cycles per sample when ``dt = 1``, and damping), and the **directions** are the box
    coordinates that move ``p(z*)`` towards zero most: coordinate ``i`` can contribute
    ``max over x_i in margin [l_i, u_i] of -Re(x_i b_i(z*) conj(p0(z*))) / |p0(z*)|``, and its
    share of the sum over the coordinates is reported (the largest three).  Without a
    crossing point the directions are the coordinates' reach on the coefficient that
    vanishes first (the leading one for a degree drop).

    Examples
    --------
    >>> from intervalsysid.interval import AffineFamily
    >>> fam = AffineFamily.from_dict({"domain": "z", "dt": 1.0, "numerator": [1.0],
    ...     "denominator": {"nominal": [1.0, 0.0, 0.81], "basis": [[0, 1, 0], [0, 0, 1]],
    ...                     "lower": [-0.1, -0.5], "upper": [0.1, 0.5]}})
    >>> ex = family_stability(fam).explanation
    >>> ex["reason"], ex["mode"]["frequency_hz"] > 0, ex["directions"][0]["coordinate"]
    ('boundary', True, 1)
    """
    rho = float(margin.margin)
    nominal = np.asarray(poly.nominal, dtype=float)
    roots = np.roots(nominal) if nominal.size > 1 else np.zeros(0, dtype=complex)
    lo, hi = rho * poly.lower, rho * poly.upper
    point = margin.boundary_point
    out: dict[str, Any] = {
        "reason": margin.reason,
        "margin": float_or_none(rho),
        "boundary_point": None if point is None else [float(point.real), float(point.imag)],
        "mode": None,
        "directions": [],
    }
    if point is not None and roots.size:
        z = complex(point)
        k = int(np.argmin(np.abs(roots - z)))
        pole = complex(roots[k].real, abs(roots[k].imag))
        out["mode"] = {
            "pole": [pole.real, pole.imag],
            "frequency_hz": float(natural_frequency(pole, domain, dt)),
            "damping_ratio": float(damping_ratio(pole, domain, at_origin=-1.0)),
        }
        c = complex(np.polyval(nominal, z))
        b = np.array([np.polyval(row, z) for row in poly.basis], dtype=complex)
        toward = -(b * np.conj(c)).real / max(abs(c), np.finfo(float).tiny)
        reach = np.maximum(toward * hi, toward * lo).clip(min=0.0)
    else:
        # The coefficient that vanishes: the leading one for a degree drop, else the
        # smallest relative to its reach (a sign change of an s-polynomial).
        col = 0
        if margin.reason != "degree" and poly.basis.size:
            span = np.abs(poly.basis).T @ np.maximum(np.abs(lo), np.abs(hi))
            with np.errstate(divide="ignore", invalid="ignore"):
                col = int(np.nanargmin(np.where(span > 0, np.abs(nominal) / span, np.inf)))
        toward = -poly.basis[:, col] * np.sign(nominal[col] if nominal[col] else 1.0)
        reach = np.maximum(toward * hi, toward * lo).clip(min=0.0)
    total = float(np.sum(reach))
    if total > 0:
        top = np.argsort(-reach, kind="stable")[:3]
        out["directions"] = [
            {"coordinate": int(i), "share": float(reach[i] / total)} for i in top if reach[i] > 0
        ]
    return out


def _siso_controller(controller: Any) -> Controller | None:
    if controller is not None and not isinstance(controller, Controller):
        raise InputError(
            f"a {controller.shape[0]} x {controller.shape[1]} controller needs a MIMO family: "
            "give a controller with one input and one output"
        )
    return controller


def family_stability(
    family: AffineFamily,
    controller: Any = None,
    *,
    rtol: float = 1e-6,
    seed: int = 0,
) -> StabilityResult:
    """Robust stability of the family's denominator, or of ``D D_c + N N_c`` with a controller.

    ``controller`` is a :class:`~intervalsysid.interval.family.Controller` or a
    python-control ``TransferFunction`` / ``StateSpace`` with one input and one output.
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
    controller = _siso_controller(as_controller(controller, family.dt))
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
    explanation = (
        None
        if res.robustly_stable
        else instability_explanation(poly, family.domain, family.dt, res.margin)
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
        explanation=explanation,
    )
