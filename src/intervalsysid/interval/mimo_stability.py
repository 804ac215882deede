"""Closed-loop robust stability of a MIMO interval family with a fixed MIMO controller.

Plant ``G = N(a) / d(b)`` (``q x r``, shared denominator; a left matrix fraction
``(d I_q)^-1 N``), controller ``K = P / c`` (``r x q``, common denominator; a right fraction
``P (c I_q)^-1``), negative feedback.  The closed-loop characteristic polynomial is

``phi(x; a, b) = det Phi(x; a, b)``,  ``Phi = d(b) c I_q + N(a) P``  (``q x q``),

the matrix ``Phi`` being affine in the joint coordinates ``(a, b)``
(:func:`closed_loop_matrix`) while ``phi`` is not (it has degree ``q`` in them).  For a
diagonal plant with a diagonal controller ``phi`` is the product of the SISO loops'
``d c + n_i p_i``.

:func:`mimo_closed_loop_stability` reports exactly one of

* ``"robustly stable (proved)"``: a certified small-gain sweep (below) succeeded;
* ``"not robustly stable (member found)"``: a member whose closed loop has a root outside
  the stability region (``|x| >= 1`` or ``Re x >= 0``), verified by its roots;
* ``"undecided"``: neither.

**The sufficient test.**  With ``Phi_c`` the box centre's matrix and ``t in [-1, 1]^k`` the
joint coordinates about the centre, ``Phi(x, t) = Phi_c(x) (I + Y(x, t))`` with
``Y = Phi_c^-1 (Phi - Phi_c) = sum_i t_i Y_i`` linear in ``t``.  If
``max_t sigma_max(Y(x, t)) < 1`` then ``Phi(x, t)`` is nonsingular for every member
(small gain on the return difference: ``Phi = d c (I + G K)``, so this is
``(I + G_c K)^-1 (I + G K)`` up to a scalar, and needs no division by ``d`` or ``c``, so a
controller pole on the boundary, an integrator, is fine).  The maximum is bounded with
:func:`~intervalsysid.interval.sigma.affine_sigma_max` (exact by vertices when ``2**k <= 4096``).
Between grid points a Taylor bound is used: on ``[t_m - h, t_m + h]`` of the boundary
parameter (angle or frequency), ``Phi`` is nonsingular for every member if

``rho_m + h M_1 + h^2 L_2 / (2 sigma_min(Phi_c(x_m))) < 1``,

``rho_m`` the bound at the midpoint, ``M_1`` a bound of ``max_t ||Phi_c^-1 dPhi/dt||`` at the
midpoint (triangle / Frobenius) and ``L_2`` a bound of ``||d^2 Phi / dt^2||`` over the interval
and the box (from the coefficients).  Intervals are bisected until all are certified; the
test fails (no proof) where the bound at a point reaches 1.  Then, by continuity over the
connected box (the boundary crossing argument): for ``z``, no member's ``phi`` vanishes on
the unit circle, so each has as many roots inside as the centre, whose ``q m`` roots are all
inside (checked by its roots, ``m`` the degree of ``Phi``) -- so every member is stable; for
``s``, the leading coefficient matrix is shown nonsingular over the box (the same small-gain
bound), which bounds every member's roots by a radius ``W``, and ``[0, W]`` is swept.  What
is proved is the stability of the closed loop of these matrix fractions (order ``q m``),
up to floating-point rounding (ordinary arithmetic, with a safety margin, not interval
arithmetic).  The test is conservative: it treats ``Y`` as an unstructured perturbation, so
a robustly stable loop may be reported ``"undecided"``.

**The search.**  The centre, every vertex of the joint box (or 4096 seeded vertices), 256
seeded uniform members and the vertices where the small-gain bound failed, ranked by their
closed-loop roots (eigenvalues of the block companion matrix of ``Phi``); then a bounded
local optimisation (Powell) of the largest root modulus (z) or real part (s) from the best
three.  A member is reported only when its roots show it unstable.

Continuous families are analysed in ``s / w0`` (``w0`` from the open-loop ``d c``) and the
results mapped back.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from intervalsysid.errors import InputError
from intervalsysid.interval._display import Display
from intervalsysid.interval._poly import polyval
from intervalsysid.interval._scaling import frequency_scale, scale_coefficients
from intervalsysid.interval.family import MAX_MAGNITUDE, MAX_VERTICES, Controller
from intervalsysid.interval.interop import as_controller
from intervalsysid.interval.mimo import AffineMatrixPolynomial, MIMOController, MIMOFamily
from intervalsysid.interval.sigma import (
    affine_sigma_max,
    sigma_max_upper_bound,
)
from intervalsysid.jsonutil import complex_pair, float_list, float_or_none

__all__ = [
    "VERDICTS",
    "MIMODestabilizingMember",
    "MIMOStability",
    "SmallGainCertificate",
    "as_mimo_controller",
    "closed_loop_characteristic",
    "closed_loop_matrix",
    "closed_loop_roots",
    "mimo_closed_loop_stability",
]

VERDICTS = (
    "robustly stable (proved)",
    "not robustly stable (member found)",
    "undecided",
)
"""The three verdicts of :func:`mimo_closed_loop_stability`."""

_EPS = float(np.finfo(float).eps)


# ---------------------------------------------------------------------------- the loop
def as_mimo_controller(family: MIMOFamily, controller: Any) -> MIMOController:
    """The controller as a checked :class:`MIMOController` for ``family``.

    A SISO :class:`~intervalsysid.interval.family.Controller` is accepted for a ``1 x 1``
    family, and a python-control ``TransferFunction`` or ``StateSpace`` is converted
    (:func:`~intervalsysid.interval.interop.controller_from_control`).

    Examples
    --------
    >>> from intervalsysid.interval.mimo_examples import mimo_example, mimo_example_controller
    >>> as_mimo_controller(mimo_example(), mimo_example_controller()).shape
    (2, 3)
    """
    controller = as_controller(controller, family.dt)
    if isinstance(controller, Controller):
        if family.shape != (1, 1):
            raise InputError(
                f"a SISO controller cannot close the loop around a {family.shape[0]} x "
                f"{family.shape[1]} family: give a MIMO controller (numerator "
                "[plant inputs][plant outputs][coefficients])"
            )
        controller = MIMOController.from_siso(controller)
    if not isinstance(controller, MIMOController):
        raise InputError(
            f"the controller must be a Controller or MIMOController, got "
            f"{type(controller).__name__}"
        )
    controller.check_family(family)
    return controller


def _pad_left(c: NDArray[np.float64], length: int) -> NDArray[np.float64]:
    pad = [(0, 0)] * (c.ndim - 1) + [(length - c.shape[-1], 0)]
    return np.pad(c, pad)


def _matmul_poly(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """Product of polynomial matrices: ``(..., q, r, La) x (r, s, Lb) -> (..., q, s, La+Lb-1)``."""
    la, lb = a.shape[-1], b.shape[-1]
    out = np.zeros((*a.shape[:-2], b.shape[1], la + lb - 1))
    for m in range(lb):
        out[..., m : m + la] += np.einsum("...qrk,rs->...qsk", a, b[:, :, m])
    return out


def closed_loop_matrix(
    family: MIMOFamily, controller: MIMOController | Controller
) -> AffineMatrixPolynomial:
    """``Phi(x; a, b) = d(b) c I_q + N(a) P``: affine in the joint coordinates ``(a, b)``.

    Coordinates in that order (``a`` numerator, ``b`` denominator), with the joint box;
    leading coefficients that vanish for every member are dropped.  ``det Phi`` is the
    closed-loop characteristic polynomial (negative feedback).

    Examples
    --------
    >>> from intervalsysid.interval.mimo import AffineMatrixPolynomial
    >>> from intervalsysid.interval.family import AffinePolynomial
    >>> fam = MIMOFamily("s", None, ["u"], ["y"],
    ...                  AffineMatrixPolynomial([[[1.0]]], [[[[1.0]]]], [-0.5], [0.5]),
    ...                  AffinePolynomial([1.0, 1.0]))
    >>> phi = closed_loop_matrix(fam, Controller("s", None, [2.0], [1.0]))
    >>> phi.nominal.tolist(), phi.basis.tolist()  # (s + 1) + 2 (1 + a): as D D_c + N N_c
    ([[[1.0, 3.0]]], [[[[0.0, 2.0]]]])
    """
    k = as_mimo_controller(family, controller)
    num, den = family.numerator, family.denominator
    p, c = k.numerator, k.denominator
    q = family.shape[0]
    eye = np.eye(q)
    dc = np.convolve(den.nominal, c)
    length = max(dc.size, num.nominal.shape[-1] + p.shape[-1] - 1)
    nominal = _pad_left(eye[:, :, None] * dc, length) + _pad_left(
        _matmul_poly(num.nominal, p), length
    )
    rows = [_pad_left(_matmul_poly(ni, p), length) for ni in num.basis]
    rows += [_pad_left(eye[:, :, None] * np.convolve(qj, c), length) for qj in den.basis]
    basis = np.array(rows) if rows else np.zeros((0, q, q, length))
    used = np.any(nominal != 0, axis=(0, 1)) | np.any(basis != 0, axis=(0, 1, 2))
    first = int(np.argmax(used)) if np.any(used) else length - 1
    peak = float(max(np.max(np.abs(nominal)), np.max(np.abs(basis), initial=0.0)))
    if peak > 0 and not (1 / MAX_MAGNITUDE <= peak <= MAX_MAGNITUDE):
        # A positive power of two (exact) changes no root and keeps products in range.
        scale = 2.0 ** -np.floor(np.log2(peak))
        nominal, basis = nominal * scale, basis * scale
    return AffineMatrixPolynomial(
        nominal[..., first:],
        basis[..., first:],
        np.concatenate([num.lower, den.lower]),
        np.concatenate([num.upper, den.upper]),
    )


def _scale(phi: AffineMatrixPolynomial, w0: float) -> AffineMatrixPolynomial:
    """``Phi(w0 sigma) / w0^m`` (same coordinates)."""
    if w0 == 1.0:
        return phi
    m = phi.degree
    return replace(
        phi,
        nominal=scale_coefficients(phi.nominal, w0, m),
        basis=scale_coefficients(phi.basis, w0, m),
    )


def _loop_scale(family: MIMOFamily, controller: MIMOController) -> float:
    """``w0`` of the loop for ``"s"``: from the open-loop product ``d c`` (1 for ``"z"``)."""
    if family.domain != "s":
        return 1.0
    return frequency_scale(np.convolve(family.denominator.nominal, controller.denominator))


def _roots(coeffs: NDArray[np.float64]) -> NDArray[np.complex128]:
    """Roots of ``det Phi`` for a stack ``(M, q, q, m + 1)``: block-companion eigenvalues.

    A member whose leading coefficient matrix is singular (its degree drops: an ill-posed
    loop) gets ``inf`` for the missing roots.
    """
    c = np.asarray(coeffs, dtype=float)
    n_m, q, _, length = c.shape
    m = length - 1
    out = np.full((n_m, q * m), np.inf + 0j, dtype=complex)
    if m == 0:
        return out
    lead = c[..., 0]
    sv = np.linalg.svd(lead, compute_uv=False)
    ok = sv[:, -1] > 1e-13 * np.maximum(sv[:, 0], 1e-300)
    if np.any(ok):
        b = np.linalg.solve(lead[ok][:, None], np.moveaxis(c[ok][..., 1:], -1, 1))  # (M, m, q, q)
        comp = np.zeros((int(ok.sum()), q * m, q * m))
        comp[:, :q, :] = -np.concatenate(list(np.moveaxis(b, 1, 0)), axis=-1)
        if m > 1:
            idx = np.arange(q * (m - 1))
            comp[:, q + idx, idx] = 1.0
        out[ok] = np.linalg.eigvals(comp)
    for i in np.flatnonzero(~ok):
        from scipy.linalg import eigvals

        a_mat = np.zeros((q * m, q * m))
        b_mat = np.eye(q * m)
        b_mat[:q, :q] = lead[i]
        a_mat[:q, :] = -np.concatenate([c[i][..., p] for p in range(1, length)], axis=-1)
        if m > 1:
            idx = np.arange(q * (m - 1))
            a_mat[q + idx, idx] = 1.0
        with np.errstate(divide="ignore", invalid="ignore"):
            ev = eigvals(a_mat, b_mat)
        out[i] = np.where(np.isfinite(ev), ev, np.inf)
    return out


def _instability(roots: NDArray[np.complex128], domain: str) -> NDArray[np.float64]:
    """``max |root| - 1`` (z) or ``max Re(root)`` (s) per row; ``inf`` for a degree drop."""
    if roots.shape[1] == 0:
        return np.full(roots.shape[0], -np.inf)
    with np.errstate(invalid="ignore"):
        meas = np.max(np.abs(roots), axis=1) - 1.0 if domain == "z" else np.max(roots.real, axis=1)
    return np.where(np.any(~np.isfinite(roots), axis=1), np.inf, meas)


def closed_loop_roots(
    family: MIMOFamily, controller: MIMOController | Controller, a: ArrayLike, b: ArrayLike
) -> NDArray[np.complex128]:
    """Closed-loop roots (of ``det Phi``) of the member(s) at ``(a, b)``: ``(..., q m)``.

    Examples
    --------
    >>> from intervalsysid.interval.mimo_examples import mimo_example, mimo_example_controller
    >>> fam, k = mimo_example(), mimo_example_controller()
    >>> roots = closed_loop_roots(fam, k, *fam.center())
    >>> roots.shape, bool(np.max(np.abs(roots)) < 1)
    ((9,), True)
    """
    ctrl = as_mimo_controller(family, controller)
    phi = closed_loop_matrix(family, ctrl)
    w0 = _loop_scale(family, ctrl)
    coords = _joint(a, b)
    flat = coords.reshape(int(np.prod(coords.shape[:-1])), phi.n_params)
    roots = _roots(_scale(phi, w0).coefficients(flat)) * w0
    return roots.reshape((*coords.shape[:-1], roots.shape[-1]))


def _joint(a: ArrayLike, b: ArrayLike) -> NDArray[np.float64]:
    aa, bb = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    lead = np.broadcast_shapes(aa.shape[:-1], bb.shape[:-1])
    aa = np.broadcast_to(aa, (*lead, aa.shape[-1]))
    bb = np.broadcast_to(bb, (*lead, bb.shape[-1]))
    return np.concatenate([aa, bb], axis=-1)


def closed_loop_characteristic(
    family: MIMOFamily, controller: MIMOController | Controller, a: ArrayLike, b: ArrayLike
) -> NDArray[np.float64]:
    """Coefficients (descending, degree ``q m``) of ``phi = det Phi`` of one member.

    Computed by evaluating ``det Phi`` at ``q m + 1`` points of the unit circle (of
    ``s / w0`` for ``"s"``) and inverting the discrete Fourier transform: well conditioned
    when the roots are of moderate modulus there.

    Examples
    --------
    >>> from intervalsysid.interval.mimo import AffineMatrixPolynomial
    >>> from intervalsysid.interval.family import AffinePolynomial
    >>> num = AffineMatrixPolynomial([[[0.0, 1.0], [0.0, 0.0]], [[0.0, 0.0], [0.0, 2.0]]])
    >>> fam = MIMOFamily("z", 1.0, ["u1", "u2"], ["y1", "y2"], num, AffinePolynomial([1.0, -0.5]))
    >>> k = MIMOController("z", 1.0, [[[0.1], [0.0]], [[0.0], [0.1]]], [1.0])
    >>> closed_loop_characteristic(fam, k, [], []).round(12).tolist()  # (z - 0.4)(z - 0.3)
    [1.0, -0.7, 0.12]
    """
    ctrl = as_mimo_controller(family, controller)
    phi = closed_loop_matrix(family, ctrl)
    w0 = _loop_scale(family, ctrl)
    coeffs = _scale(phi, w0).coefficients(_joint(a, b))
    if coeffs.ndim != 3:
        raise InputError("closed_loop_characteristic takes the coordinates of one member")
    q, m = coeffs.shape[0], phi.degree
    n = q * m + 1
    x = np.exp(2j * np.pi * np.arange(n) / n)
    values = np.linalg.det(np.moveaxis(polyval(coeffs, x), -1, 0))
    asc = (np.fft.fft(values) / n).real
    powers = np.arange(n, dtype=float)
    asc = asc * np.power(float(w0), q * m - powers) if w0 != 1.0 else asc
    return np.asarray(asc[::-1])


# ---------------------------------------------------------------------------- results
@dataclass(frozen=True, eq=False)
class MIMODestabilizingMember:
    """A member whose closed loop is unstable, verified by its roots.

    ``numerator`` / ``denominator``: the coordinates ``a`` / ``b``; ``characteristic``: the
    coefficients of ``det Phi``; ``unstable_root``: its root farthest outside (``inf`` for a
    degree drop); ``instability``: ``max |root| - 1`` (z) or ``max Re(root)`` (s), > 0.
    """

    numerator: NDArray[np.float64]
    denominator: NDArray[np.float64]
    characteristic: NDArray[np.float64]
    roots: NDArray[np.complex128]
    unstable_root: complex
    instability: float

    def to_dict(self) -> dict[str, Any]:
        """``{"numerator", "denominator", "characteristic", "unstable_root", "instability"}``."""
        return {
            "numerator": float_list(self.numerator),
            "denominator": float_list(self.denominator),
            "characteristic": float_list(self.characteristic),
            "unstable_root": complex_pair(self.unstable_root),
            "instability": float_or_none(self.instability),
        }


@dataclass(frozen=True, eq=False)
class SmallGainCertificate:
    """Outcome of the certified small-gain sweep along the stability boundary.

    Attributes
    ----------
    proved : bool
        Every boundary interval was certified (and the centre loop is stable of full degree;
        for ``"s"`` the leading coefficient matrix is nonsingular over the box).
    reason : str
        Why not, when not proved ("" otherwise).
    n_intervals, n_evaluations : int
        Intervals of the final cover (all certified when proved); boundary points evaluated.
    sweep_limit : float
        ``pi`` (z, angles ``[0, pi]``) or ``W`` in rad/s (s, ``[0, W]``).
    max_gain : float
        Largest upper bound of ``max_t sigma_max(Y)`` at the points evaluated.
    worst_frequency_hz : float or None
        Where it was reached (or where the bound reached 1).
    exact : bool
        The bounds at the points came from vertex enumeration (``2**k <= 4096``).
    """

    proved: bool
    reason: str
    n_intervals: int
    n_evaluations: int
    sweep_limit: float
    max_gain: float
    worst_frequency_hz: float | None
    exact: bool

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary."""
        return {
            "proved": self.proved,
            "reason": self.reason,
            "n_intervals": int(self.n_intervals),
            "n_evaluations": int(self.n_evaluations),
            "sweep_limit": float_or_none(self.sweep_limit),
            "max_gain": float_or_none(self.max_gain),
            "worst_frequency_hz": None
            if self.worst_frequency_hz is None
            else float_or_none(self.worst_frequency_hz),
            "exact": self.exact,
        }


@dataclass(frozen=True, eq=False, repr=False)
class MIMOStability(Display):
    """Closed-loop robust stability of a MIMO family with a controller: one verdict.

    Attributes
    ----------
    verdict : str
        One of :data:`VERDICTS`.
    robustly_stable : bool or None
        True (proved), False (member found) or None (undecided).
    certificate : SmallGainCertificate
    destabilizing_member : MIMODestabilizingMember or None
    center_roots : ndarray of complex
        Closed-loop roots of the box centre.
    n_candidates : int
        Members the search evaluated (0 when the proof succeeded).

    Examples
    --------
    >>> from intervalsysid.interval.mimo_examples import mimo_example, mimo_example_controller
    >>> res = mimo_closed_loop_stability(mimo_example(), mimo_example_controller())
    >>> res.verdict
    'robustly stable (proved)'
    """

    verdict: str
    robustly_stable: bool | None
    certificate: SmallGainCertificate
    destabilizing_member: MIMODestabilizingMember | None
    center_roots: NDArray[np.complex128]
    n_candidates: int

    def summary(self) -> str:
        """One line: the verdict and what shows it."""
        if self.robustly_stable is True:
            c = self.certificate
            return (
                f"closed loop {self.verdict}: small-gain bound at most {c.max_gain:.3g} < 1 "
                f"over {c.n_intervals} certified boundary intervals"
            )
        if self.robustly_stable is False:
            m = self.destabilizing_member
            assert m is not None
            return (
                f"closed loop {self.verdict}: root {complex(m.unstable_root):.4g} "
                f"(instability {m.instability:.3g})"
            )
        return (
            f"closed loop {self.verdict}: {self.certificate.reason}; no unstable member among "
            f"{self.n_candidates} searched"
        )

    def __repr__(self) -> str:
        return f"<MIMOStability: {self.summary()}>"

    def _display_rows(self) -> list[tuple[str, str]]:
        return [
            ("verdict", self.verdict),
            ("why", self.summary().partition(": ")[2]),
            ("centre member's roots", str(self.center_roots.size)),
        ]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary (the ``closed_loop`` entry of a MIMO ``analysis.json``)."""
        return {
            "verdict": self.verdict,
            "robustly_stable": self.robustly_stable,
            "method": "small-gain sweep",
            "certificate": self.certificate.to_dict(),
            "destabilizing_member": None
            if self.destabilizing_member is None
            else self.destabilizing_member.to_dict(),
            "center_roots": [complex_pair(z) for z in self.center_roots],
            "n_candidates": int(self.n_candidates),
        }


# ---------------------------------------------------------------------------- the sweep
def _coef_norms(phi: AffineMatrixPolynomial) -> NDArray[np.float64]:
    """``S_e >= max_t ||C_e(t)||_2`` per power ``e`` (ascending): Frobenius, triangle."""
    center = phi.coefficients(phi.center)  # (q, q, m + 1) descending
    s = np.sqrt(np.sum(center**2, axis=(0, 1)))
    if phi.n_params:
        gen = phi.half_width[:, None, None, None] * phi.basis
        s = s + np.sqrt(np.sum(gen**2, axis=(1, 2))).sum(axis=0)
    return np.asarray(s[::-1])


def _derivative_values(
    phi: AffineMatrixPolynomial, tau: NDArray[np.float64], domain: str
) -> tuple[NDArray[np.complex128], ...]:
    """Centre / generator values of ``Phi`` and of ``dPhi / dtau`` along the boundary.

    ``x = e^{j tau}`` (z) or ``x = j tau`` (s).  Returns ``(c, g, dc, dg)`` with shapes
    ``(P, q, q)``, ``(P, k, q, q)``, ``(P, q, q)``, ``(P, k, q, q)``.
    """
    x = np.exp(1j * tau) if domain == "z" else 1j * tau
    m = phi.degree
    center = phi.coefficients(phi.center)
    rows = np.concatenate([center[None], phi.half_width[:, None, None, None] * phi.basis])
    powers = np.arange(m, -1, -1, dtype=float)
    deriv = (rows * powers)[..., :-1] if m > 0 else np.zeros((*rows.shape[:-1], 1))
    val = np.moveaxis(polyval(rows, x), -1, 0)  # (P, 1 + k, q, q)
    dval = np.moveaxis(polyval(deriv, x), -1, 0)
    # d/dtau p(e^{j tau}) = j x p'(x); d/dw p(j w) = j p'(x).
    factor = 1j * x if domain == "z" else np.full(x.shape, 1j)
    dval = dval * factor[:, None, None, None]
    return val[:, 0], val[:, 1:], dval[:, 0], dval[:, 1:]


def _second_bound(
    s: NDArray[np.float64], top: NDArray[np.float64], domain: str
) -> NDArray[np.float64]:
    """``sum_e S_e |d^2 x^e / dtau^2|`` for ``|tau| <= top`` (ascending ``S``)."""
    e = np.arange(s.size, dtype=float)
    if domain == "z":
        return np.full(top.shape, float(np.sum(e**2 * s)))
    keep = e >= 2
    if not np.any(keep):
        return np.zeros(top.shape)
    return np.asarray(
        np.power(top[:, None], (e - 2)[keep][None, :]) @ (e * (e - 1) * s)[keep], dtype=float
    )


def _to_hz(tau: float, domain: str, dt: float | None, w0: float) -> float:
    if domain == "z":
        assert dt is not None
        return float(tau / (2 * np.pi * dt))
    return float(tau * w0 / (2 * np.pi))


def _sweep(
    phi: AffineMatrixPolynomial,
    domain: str,
    dt: float | None,
    w0: float,
    initial: int = 256,
    max_evaluations: int = 200_000,
) -> tuple[SmallGainCertificate, list[NDArray[np.float64]]]:
    """The certified small-gain sweep on the (scaled) closed-loop matrix ``phi``.

    Returns the certificate and the joint-box vertices where the bound failed (search hints).
    """
    k = phi.n_params
    exact = 2**k <= MAX_VERTICES
    hints: list[NDArray[np.float64]] = []
    s_asc = _coef_norms(phi)
    m = phi.degree

    def fail(reason: str, n_eval: int, limit: float, gain: float, where: float | None):
        return SmallGainCertificate(False, reason, 0, n_eval, limit, gain, where, exact), hints

    center = phi.coefficients(phi.center)
    if domain == "z":
        limit = float(np.pi)
        edges = np.linspace(0.0, limit, initial + 1)
    else:
        lead_c = center[..., 0]
        smin = np.linalg.svd(lead_c, compute_uv=False)[-1]
        if not smin > 0:
            return fail("the centre's leading coefficient matrix is singular", 0, 0.0, np.inf, None)
        inv = np.linalg.inv(lead_c)
        gens = np.einsum("ab,kbc->kac", inv, phi.half_width[:, None, None] * phi.basis[..., 0])
        rho = (
            float(affine_sigma_max(np.zeros((1, *lead_c.shape)), gens[None]).upper[0]) if k else 0.0
        )
        if not rho < 1.0 - 1e-9:
            return fail(
                f"the leading coefficient matrix is not shown nonsingular over the box (bound "
                f"{rho:.3g})",
                0,
                0.0,
                rho,
                None,
            )
        m_top = float(smin * (1.0 - rho))
        terms = s_asc[:-1][::-1]  # powers m-1, m-2, ..., 0 -> 1/x, 1/x^2, ...
        p = np.arange(1, m + 1, dtype=float)
        with np.errstate(divide="ignore"):
            radius = np.max(np.where(terms > 0, (m * terms / m_top) ** (1.0 / p), 0.0), initial=0.0)
        limit = float(radius) * 1.01 + 1e-300
        edges = np.concatenate([[0.0], np.geomspace(limit * 1e-4, limit, initial)])
    left, width = edges[:-1], np.diff(edges)
    n_eval = 0
    n_cert = 0
    max_gain = 0.0
    worst: float | None = None
    gamma = 1e-9
    while left.size:
        hw = 0.5 * width
        mid = left + hw
        c, g, dc, dg = _derivative_values(phi, mid, domain)
        n_eval += mid.size
        sv = np.linalg.svd(c, compute_uv=False)
        smin, smax = sv[:, -1], sv[:, 0]
        bad = ~(smin > 1e-13 * smax)
        if np.any(bad):
            i = int(np.flatnonzero(bad)[0])
            return fail(
                "the centre's closed loop has a root on the boundary",
                n_eval,
                limit,
                np.inf,
                _to_hz(float(mid[i]), domain, dt, w0),
            )
        inv = np.linalg.inv(c)
        y = np.einsum("pab,pkbc->pkac", inv, g)
        zero = np.zeros_like(c)
        rho = sigma_max_upper_bound(zero, y)
        m1 = sigma_max_upper_bound(
            np.einsum("pab,pbc->pac", inv, dc), np.einsum("pab,pkbc->pkac", inv, dg)
        )
        l2 = _second_bound(s_asc, mid + hw, domain)
        # Rounding: Y and the bounds err by a few eps times the condition of Phi_c.
        allowance = gamma + 64.0 * (phi.shape[0] + k + m + 2) * _EPS * (smax / smin)

        # Certified where rho + h M_1 + h^2 L_2 / (2 sigma_min) < 1 - allowance.
        taylor = hw * (m1 + 0.5 * hw * l2 / smin)
        ok = rho + taylor < 1.0 - allowance
        if np.any(~ok):
            # The cheap bound did not do: the exact maximum (vertices) or the tighter bound.
            idx = np.flatnonzero(~ok)
            b = affine_sigma_max(zero[idx], y[idx], max_vertices=MAX_VERTICES)
            rho = rho.copy()
            rho[idx] = np.minimum(rho[idx], b.upper)
            ok = rho + taylor < 1.0 - allowance
            reached = b.upper >= 1.0 - allowance[idx]
            if np.any(reached):
                j = int(np.argmax(b.upper))
                i = int(idx[j])
                vert = phi.center + b.vertex[j] * phi.half_width
                hints.append(vert)
                word = "reaches" if b.exact[j] else "is bounded only by"
                return fail(
                    f"the small-gain bound {word} {b.upper[j]:.4g} >= 1 at "
                    f"{_to_hz(float(mid[i]), domain, dt, w0):.4g} Hz: not provable by this test",
                    n_eval,
                    limit,
                    float(b.upper[j]),
                    _to_hz(float(mid[i]), domain, dt, w0),
                )
        g_max = float(np.max(rho))
        if g_max > max_gain:
            max_gain = g_max
            worst = _to_hz(float(mid[int(np.argmax(rho))]), domain, dt, w0)
        n_cert += int(np.sum(ok))
        todo = ~ok
        if not np.any(todo):
            break
        if n_eval > max_evaluations or np.any(width[todo] < 1e-12 * limit):
            return fail(
                "the sweep did not certify every interval within its budget",
                n_eval,
                limit,
                max_gain,
                worst,
            )
        left, width = left[todo], width[todo]
        left = np.concatenate([left, left + 0.5 * width])
        width = np.concatenate([0.5 * width, 0.5 * width])
    limit_out = limit if domain == "z" else limit * w0
    return SmallGainCertificate(True, "", n_cert, n_eval, limit_out, max_gain, worst, exact), hints


# ---------------------------------------------------------------------------- the search
def _search(
    phi: AffineMatrixPolynomial,
    domain: str,
    hints: list[NDArray[np.float64]],
    seed: int,
) -> tuple[NDArray[np.float64] | None, int]:
    """The most unstable member found (joint coordinates), or None; and the members tried."""
    k = phi.n_params
    rng = np.random.default_rng(seed)
    cands = [phi.center[None, :]]
    cands += [h[None, :] for h in hints]
    if k and 2**k <= MAX_VERTICES:
        cands.append(phi.entry(0, 0).vertex_coordinates(MAX_VERTICES))
    elif k:
        bits = rng.integers(0, 2, size=(MAX_VERTICES, k))
        cands.append(np.where(bits == 1, phi.upper, phi.lower))
    if k:
        cands.append(phi.lower + rng.random((256, k)) * (phi.upper - phi.lower))
    coords = np.concatenate(cands, axis=0)
    meas = _instability(_roots(phi.coefficients(coords)), domain)
    tried = coords.shape[0]
    # Prefer a member with a finite unstable root over one whose degree drops.
    finite = np.where(np.isfinite(meas), meas, -np.inf)
    if np.max(finite) > 0.0:
        return coords[int(np.argmax(finite))], tried
    if np.max(meas) > 0.0:
        return coords[int(np.argmax(meas))], tried
    if k == 0:
        return None, tried
    from scipy.optimize import minimize

    def objective(t: NDArray[np.float64]) -> float:
        val = _instability(_roots(phi.coefficients(np.clip(t, phi.lower, phi.upper))[None]), domain)
        return -float(val[0]) if np.isfinite(val[0]) else -1e300

    bounds = list(zip(phi.lower.tolist(), phi.upper.tolist(), strict=True))
    for i in np.argsort(-meas)[:3]:
        with warnings.catch_warnings():
            # Whatever the optimiser says, its result is judged by its roots below.
            warnings.simplefilter("ignore")
            res = minimize(
                objective,
                np.clip(coords[i], phi.lower, phi.upper),
                method="Powell",
                bounds=bounds,
                options={"maxfev": 400, "xtol": 1e-8, "ftol": 1e-12},
            )
        tried += int(res.nfev)
        x = np.clip(res.x, phi.lower, phi.upper)
        if -objective(x) > 0.0:
            return x, tried
    return None, tried


# ---------------------------------------------------------------------------- entry point
def mimo_closed_loop_stability(
    family: MIMOFamily,
    controller: MIMOController | Controller,
    *,
    seed: int = 0,
    max_evaluations: int = 200_000,
) -> MIMOStability:
    """Robust stability of the closed loop ``det(d c I + N P)`` over the joint box.

    Parameters
    ----------
    family : MIMOFamily
    controller : MIMOController
        ``r x q`` (a SISO Controller for a ``1 x 1`` family).
    seed : int
        Seed of the search's random members.
    max_evaluations : int
        Budget of boundary points of the sweep.

    Returns
    -------
    MIMOStability
        Exactly one of the three :data:`VERDICTS` (module docstring: what each one means).

    Examples
    --------
    >>> from intervalsysid.interval.mimo_examples import mimo_example, mimo_example_controller
    >>> res = mimo_closed_loop_stability(mimo_example(), mimo_example_controller())
    >>> res.robustly_stable, res.certificate.exact
    (True, True)
    """
    ctrl = as_mimo_controller(family, controller)
    phi0 = closed_loop_matrix(family, ctrl)
    w0 = _loop_scale(family, ctrl)
    phi = _scale(phi0, w0)
    center_roots = _roots(phi.coefficients(phi.center)[None])[0]
    center_meas = float(_instability(center_roots[None], family.domain)[0])
    hints: list[NDArray[np.float64]] = []
    if center_meas < 0.0:
        cert, hints = _sweep(phi, family.domain, family.dt, w0, max_evaluations=max_evaluations)
    else:
        cert = SmallGainCertificate(
            False, "the centre's closed loop is not stable", 0, 0, 0.0, np.inf, None, False
        )
    center_roots = center_roots * w0
    if cert.proved:
        return MIMOStability(VERDICTS[0], True, cert, None, center_roots, 0)
    found, tried = _search(phi, family.domain, hints, seed)
    if found is None:
        return MIMOStability(VERDICTS[2], None, cert, None, center_roots, tried)
    kn = family.numerator.n_params
    a, b = found[:kn], found[kn:]
    roots = closed_loop_roots(family, ctrl, a, b)
    meas = float(_instability(roots[None], family.domain)[0])
    if not meas > 0.0:  # the search's own roots said unstable; these must agree
        return MIMOStability(VERDICTS[2], None, cert, None, center_roots, tried)
    score = np.abs(roots) if family.domain == "z" else roots.real
    worst = complex(roots[int(np.nanargmax(np.where(np.isfinite(roots), score, np.inf)))])
    member = MIMODestabilizingMember(
        numerator=np.asarray(a, dtype=float),
        denominator=np.asarray(b, dtype=float),
        characteristic=closed_loop_characteristic(family, ctrl, a, b),
        roots=roots,
        unstable_root=worst,
        instability=meas,
    )
    return MIMOStability(VERDICTS[1], False, cert, member, center_roots, tried)
