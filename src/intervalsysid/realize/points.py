"""One realised model per chosen frequency point (Eq. 12-19), all points at once.

For each chosen point ``i = i_gamma``:

1. ``Delta p_1 = R(ghat^gamma) - p0``, ``ghat^gamma`` nominal except ``ghat(z_i)`` (Eq. 12-13);
2. ``Delta g = g(z_i, p0 + Delta p_1) - g(z_i, p0)`` (Eq. 14);
3. ``g_e(z_i) = tau Delta g + Delta g_perp`` with ``Delta g_perp`` orthogonal to
   ``Delta g`` as plane vectors (Fig. 2);
4. ``Delta p_2 = R(nominal with g(z_i, p0) + Delta g_perp at z_i) - p0``;
5. real ``mu, nu`` from Eq. 17 at ``z_i`` (its real and imaginary parts);
6. ``Delta p^gamma = mu Delta p_1 + nu Delta p_2`` (Eq. 18), ``p^gamma = p0 + Delta p^gamma``.

Eq. 17 is ``ghat D(z_i; p) - N(z_i; p) = 0``; with ``g0 D0 = N0`` it reads
``c0 + mu c1 + nu c2 = 0``, ``c0 = g_e D0(z_i)``, ``c_j = ghat Delta D_j(z_i) - Delta N_j(z_i)``.
A point where ``c1`` and ``c2`` are parallel in the complex plane (or either vanishes) has
no unique solution: it is skipped and reported, never returned as NaN.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from .._deprecated import aliases
from ..errors import InputError
from ..interval._display import Display
from .lsfit import (
    WEIGHTINGS,
    RealizationProblem,
    realization_problem,
    realize,
    realize_at_points,
    realize_at_points_full,
)

if TYPE_CHECKING:
    from ..identify.nominal import NominalModel
    from ..selection import Selection
    from ..spectrum import ErrorSpectrum

__all__ = [
    "REALIZATION_CONDITION_LIMIT",
    "PointRealizations",
    "realize_chosen_points",
    "realize_points",
]

REALIZATION_CONDITION_LIMIT = 1e10
"""Above this condition number of the scaled problem of ``R``, its results are rounding."""

# |det| of the 2 x 2 system of Eq. 17 below this fraction of |c1| |c2| counts as singular.
_SINGULAR = 1e-10


@dataclass(frozen=True, repr=False)
class PointRealizations(Display):
    """The realised models of Eq. 12-19, one row per kept point (ascending frequency).

    Attributes
    ----------
    indices : ndarray of int
        DFT indices of the kept points.
    frequency_hz : ndarray
    delta_p1, delta_p2 : ndarray, shape (N_p, n_p)
        The two sensitivities.
    delta_g, delta_g_perp : ndarray of complex
        Eq. 14 and its orthogonal complement in ``g_e``.
    tau : ndarray
        Projection coefficient of ``g_e`` on ``Delta g``.
    mu, nu : ndarray
        Solutions of Eq. 17.
    delta_p : ndarray, shape (N_p, n_p)
        ``Delta p^gamma`` in the Eq. 16 order (Eq. 18, 20).
    perp_ratio : ndarray
        ``|Delta g_perp| / |g_e|``.
    fit_error : ndarray
        ``|g(z_i, p^gamma) - ghat(z_i)| / |ghat(z_i)|``: rounding level (an exact fit).
    skipped : list of dict
        ``{"index", "frequency_hz", "reason"}`` for points dropped.
    method : str
        ``"low-rank"`` or ``"full"``.
    weighting : str
        Of ``R`` (``"levy"`` or ``"sk"``); set by :func:`realize_points`.
    condition : float
        Condition number of the scaled nominal problem of ``R``; set by
        :func:`realize_points`.
    nominal_refit_error : float
        ``max |R(g(z, p0)) - p0| / |p0|``, an identity of the method (rounding level); set
        by :func:`realize_points`.
    """

    indices: NDArray[np.int64]
    frequency_hz: NDArray[np.float64]
    delta_p1: NDArray[np.float64]
    delta_g: NDArray[np.complex128]
    delta_g_perp: NDArray[np.complex128]
    tau: NDArray[np.float64]
    delta_p2: NDArray[np.float64]
    mu: NDArray[np.float64]
    nu: NDArray[np.float64]
    delta_p: NDArray[np.float64]
    perp_ratio: NDArray[np.float64]
    fit_error: NDArray[np.float64]
    skipped: list[dict[str, object]] = field(default_factory=list)
    method: str = "low-rank"
    weighting: str = ""
    condition: float = float("nan")
    nominal_refit_error: float = float("nan")

    @property
    def n_points(self) -> int:
        return int(self.indices.size)

    @property
    def warnings(self) -> list[str]:
        """What a user must know before trusting the realized parameter errors."""
        out = [f"point {sk['frequency_hz']:.4g} Hz skipped: {sk['reason']}" for sk in self.skipped]
        if self.condition > REALIZATION_CONDITION_LIMIT:
            out.append(
                f"the realisation least squares is ill conditioned (condition "
                f"{self.condition:.1e} > {REALIZATION_CONDITION_LIMIT:.0e}): the realised "
                "parameter errors are dominated by rounding; use a lower --order"
            )
        if self.nominal_refit_error > 1e-6:
            out.append(
                f"the realisation problem is badly conditioned (R(nominal) returns p0 only to "
                f"{self.nominal_refit_error:.1e} relative): the parameter errors carry that "
                "much noise"
            )
        return out

    def summary(self) -> str:
        """A few lines for a terminal or a notebook."""
        if not self.n_points:
            return "no realized points"
        lines = [
            f"{self.n_points} realized models ({self.weighting or '?'} weighting, "
            f"{self.method}), exact fit to {np.max(self.fit_error):.1e}",
            f"|dg_perp|/|g_e| median {np.median(self.perp_ratio):.3f}, R(nominal) = p0 to "
            f"{self.nominal_refit_error:.1e}, condition {self.condition:.1e}",
        ]
        if self.skipped:
            lines.append(f"{len(self.skipped)} point(s) skipped (singular Eq. 17)")
        return "\n".join(lines)

    def __repr__(self) -> str:
        return f"<PointRealizations: {self.summary().splitlines()[0]}>"


def _polys(
    problem: RealizationProblem, dp: NDArray[np.float64], z: NDArray[np.complex128]
) -> tuple[NDArray[np.complex128], NDArray[np.complex128]]:
    """``Delta D(z)`` and ``Delta N(z)`` of parameter changes ``dp`` (row-wise)."""
    m = problem.order
    M = problem.num_degree
    dD = np.einsum("pj,pj->p", dp[:, :m], z[:, None] ** np.arange(m - 1, -1, -1)[None, :])
    dN = np.einsum("pj,pj->p", dp[:, m:], z[:, None] ** np.arange(M, -1, -1)[None, :])
    return dD, dN


def realize_chosen_points(
    problem: RealizationProblem,
    indices: NDArray[np.int64],
    g_e: NDArray[np.complex128],
    frequency_hz: NDArray[np.float64],
    method: str = "low-rank",
) -> PointRealizations:
    """Eq. 12-19 at every chosen point.

    Parameters
    ----------
    problem : RealizationProblem
        The nominal problem (its weighting decides ``R``).
    indices : ndarray of int
        Chosen DFT indices ``i_gamma``.
    g_e : ndarray of complex
        The model-error spectrum on the whole grid.
    frequency_hz : ndarray
        The grid's frequencies.
    method : {"low-rank", "full"}
        How the perturbed problems are solved (same numbers; ``"full"`` for checks).

    Returns
    -------
    PointRealizations

    Examples
    --------
    >>> z = np.exp(1j * np.linspace(0, np.pi, 60))
    >>> from intervalsysid.realize.lsfit import realization_problem
    >>> prob = realization_problem(z, [0.3, 0.1], [1.0, -1.2, 0.5])
    >>> ge = np.zeros(60, complex); ge[[10, 20]] = [0.01 + 0.02j, -0.03j]
    >>> res = realize_chosen_points(prob, np.array([10, 20]), ge, np.arange(60.0))
    >>> bool(np.all(res.fit_error < 1e-10))
    True
    """
    solve = {"low-rank": realize_at_points, "full": realize_at_points_full}.get(method)
    if solve is None:
        raise ValueError(f"unknown method {method!r}")
    idx = np.asarray(indices, dtype=np.int64)
    zi = problem.z[idx]
    ge = np.asarray(g_e, dtype=complex)[idx]
    D0 = np.polyval(problem.den0, zi)
    N0 = np.polyval(problem.num0, zi)
    ghat = N0 / D0 + ge

    dp1 = solve(problem, idx, ge)  # Eq. 12-13
    dD1, dN1 = _polys(problem, dp1, zi)
    # Eq. 14 without cancellation: N1/D1 - N0/D0 = (dN D0 - N0 dD) / (D0 D1).
    dg = (dN1 * D0 - N0 * dD1) / (D0 * (D0 + dD1))
    dg_norm2 = np.abs(dg) ** 2
    with np.errstate(divide="ignore", invalid="ignore"):
        tau = np.where(dg_norm2 > 0, (ge * np.conj(dg)).real / dg_norm2, 0.0)
    dg_perp = ge - tau * dg  # Fig. 2
    dp2 = solve(problem, idx, dg_perp)
    dD2, dN2 = _polys(problem, dp2, zi)

    # Eq. 17: c0 + mu c1 + nu c2 = 0, real and imaginary parts.
    c0 = ge * D0
    c1 = ghat * dD1 - dN1
    c2 = ghat * dD2 - dN2
    det = c1.real * c2.imag - c2.real * c1.imag
    scale = np.abs(c1) * np.abs(c2)
    singular = ~(np.abs(det) > _SINGULAR * scale) | ~np.isfinite(det)
    safe = np.where(singular, 1.0, det)
    mu = np.where(singular, 0.0, -(c0.real * c2.imag - c2.real * c0.imag) / safe)
    nu = np.where(singular, 0.0, -(c1.real * c0.imag - c0.real * c1.imag) / safe)
    dp = mu[:, None] * dp1 + nu[:, None] * dp2  # Eq. 18

    dD, dN = _polys(problem, dp, zi)
    fit = (N0 + dN) / (D0 + dD)
    with np.errstate(divide="ignore", invalid="ignore"):
        fit_error = np.abs(fit - ghat) / np.abs(ghat)
        perp_ratio = np.abs(dg_perp) / np.abs(ge)
    bad = singular | ~np.isfinite(fit_error) | ~np.all(np.isfinite(dp), axis=1)
    freqs = np.asarray(frequency_hz, dtype=float)[idx]
    skipped = [
        {
            "index": int(idx[k]),
            "frequency_hz": float(freqs[k]),
            "reason": "the 2 x 2 system of Eq. 17 is singular (the two sensitivities "
            "move g in parallel directions at this point)",
        }
        for k in np.flatnonzero(bad)
    ]
    keep = ~bad
    return PointRealizations(
        indices=idx[keep],
        frequency_hz=freqs[keep],
        delta_p1=dp1[keep],
        delta_g=dg[keep],
        delta_g_perp=dg_perp[keep],
        tau=tau[keep],
        delta_p2=dp2[keep],
        mu=mu[keep],
        nu=nu[keep],
        delta_p=dp[keep],
        perp_ratio=perp_ratio[keep],
        fit_error=fit_error[keep],
        skipped=skipped,
        method=method,
    )


def realize_points(
    spectrum: ErrorSpectrum,
    selection: Selection,
    nominal: NominalModel,
    weighting: str = "sk",
) -> PointRealizations:
    """The realization stage: one exactly fitting model per chosen point (Eq. 12-19).

    Sets up and factorises the nominal least-squares problem of ``R`` (with ``weighting``),
    checks the identity ``R(g(z, p0)) = p0``, and realizes every chosen point with
    :func:`realize_chosen_points`.

    Raises
    ------
    InputError
        Unknown weighting, or no chosen point could be realized.

    Examples
    --------
    >>> from intervalsysid.examples import minimast
    >>> from intervalsysid.identify.nominal import identify_nominal
    >>> from intervalsysid.spectrum import error_spectrum
    >>> from intervalsysid.selection import choose_frequencies
    >>> data = minimast.generate(seed=0).data
    >>> nominal = identify_nominal(data, 6, num_degree=5)
    >>> spec = error_spectrum(data, nominal)
    >>> sel = choose_frequencies(spec, 5e-8, modes=nominal.modes)
    >>> pts = realize_points(spec, sel, nominal)
    >>> pts.n_points == sel.n_points, bool(pts.nominal_refit_error < 1e-9)
    (True, True)
    """
    if weighting not in WEIGHTINGS:
        raise InputError(f"unknown weighting '{weighting}': use one of {', '.join(WEIGHTINGS)}")
    num0 = nominal.num[0, 0]
    problem = realization_problem(spectrum.z, num0, nominal.den, weighting)
    refit = realize(spectrum.g0, spectrum.z, problem.order, problem.num_degree, problem.weights)
    refit_error = float(np.max(np.abs(refit - problem.p0) / np.abs(problem.p0)))
    points = realize_chosen_points(problem, selection.indices, spectrum.g_e, spectrum.frequency_hz)
    if points.n_points == 0:
        raise InputError(
            "no chosen frequency point could be realised (every 2 x 2 system of Eq. 17 was "
            "singular): choose other ranges"
        )
    return replace(
        points,
        weighting=weighting,
        condition=problem.condition,
        nominal_refit_error=refit_error,
    )


__getattr__ = aliases(
    __name__,
    {"PointRealisations": "PointRealizations", "realise_chosen_points": "realize_chosen_points"},
    globals(),
)
