"""Output-error refinement of the OKID/ERA model (``--refine oe``).

ERA's model is the realisation of OKID's Markov parameters, which come from an ARX fit:
its error is what the ARX fit and the Hankel truncation leave, not what the model's own
simulated output misses.  The refinement minimises the simulated output error

    V(theta) = || y - yhat(theta) ||^2,   yhat = C (zI - A)^-1 (B u + z x0) + D u,

over the model, started at ERA, with the initial state estimated: the prediction-error
estimate of an output-error model, which for white measurement noise is the maximum
likelihood estimate and has no bias from the ARX stage.

Parameterisation (one input and one output): the real modal form.  ``A`` is block
diagonal with a block ``[[a, b], [-b, a]]`` per complex pair and ``lambda`` per real pole;
``C`` is fixed at ``[1, 0]`` per pair and ``1`` per real pole, which leaves exactly one
model per transfer function with those poles.  For fixed poles the output is linear in
``B``, ``D`` and ``x0``, so these are solved by least squares and only the ``m`` pole
coordinates are iterated (variable projection; Golub and Pereyra, 1973, with Kaufman's
Jacobian, 1975): ``m`` unknowns instead of ``3 m + 1``, and each column of the linear
basis is one second-order recursive filter of the input.  The iteration is
Levenberg-Marquardt (``scipy.optimize.least_squares``), which never accepts a step that
raises the cost; the refined model is returned only if its cost is below ERA's.

The pole coordinates keep ERA's pairing: a complex pair stays a pair and a real pole
real, so the refined model has ERA's modes, moved.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError
from ..transfer import ss_to_tf

if TYPE_CHECKING:
    from ..data import IOData
    from .nominal import NominalModel

__all__ = [
    "REFINEMENTS",
    "ModalBasis",
    "OutputErrorRefit",
    "RefineResult",
    "check_refinable",
    "modal_basis",
    "modal_coordinates",
    "refine_output_error",
]

REFINEMENTS = ("none", "oe")
"""``--refine`` values: the OKID/ERA model as it is, or refined by output error."""

REFIT_STEPS = 2
"""Gauss-Newton steps of a redraw's refit (:class:`OutputErrorRefit`)."""

MAX_ITERATIONS = 50
"""Levenberg-Marquardt iterations at most (Mini-Mast converges in 5 to 10)."""


@dataclass(frozen=True)
class ModalBasis:
    """The linear part of the output for fixed poles: ``yhat = Phi c``.

    Attributes
    ----------
    phi : ndarray, shape (N, n_c)
        Columns: per mode its ``B`` entries (2 for a pair, 1 for a real pole), then ``D``
        (when estimated), then per mode its initial-state entries.
    dphi : list of (int, ndarray)
        Per pole coordinate ``theta_i``: the columns it moves and their derivatives,
        ``(column index array, ndarray (N, k))``.
    """

    phi: NDArray[np.float64]
    dphi: list[tuple[NDArray[np.intp], NDArray[np.float64]]]


def modal_coordinates(A: NDArray[np.float64]) -> tuple[NDArray[np.float64], list[str]]:
    """``theta`` and the kind of each mode (``"pair"``/``"real"``) from the poles of ``A``.

    ``theta`` holds ``(a, b)`` with ``a + i b`` the pole of positive imaginary part for a
    pair, ``lambda`` for a real pole, pairs first by increasing angle, then real poles.

    Examples
    --------
    >>> theta, kinds = modal_coordinates(np.array([[0.9, 0.2], [-0.2, 0.9]]))
    >>> np.round(theta, 12).tolist(), kinds
    ([0.9, 0.2], ['pair'])
    """
    lam = np.linalg.eigvals(np.atleast_2d(A))
    scale = max(float(np.max(np.abs(lam))), 1e-300)
    upper = lam[lam.imag > 1e-12 * scale]
    real = np.sort(lam[np.abs(lam.imag) <= 1e-12 * scale].real)
    pairs = upper[np.argsort(np.angle(upper))]
    theta = np.concatenate([np.column_stack([pairs.real, pairs.imag]).ravel(), real])
    return theta, ["pair"] * pairs.size + ["real"] * real.size


def _filter_columns(
    num: list[NDArray[np.float64]],
    dnum: list[list[NDArray[np.float64]]],
    den: NDArray[np.float64],
    dden: list[NDArray[np.float64]],
    s: NDArray[np.float64],
) -> tuple[NDArray[np.float64], list[NDArray[np.float64]]]:
    """Columns ``N_j(z)/D(z) s`` and their derivatives along each coordinate ``k``:
    ``(dN_jk D - N_j dD_k) / D^2 s``, as short FIR filters of ``s / D`` and ``s / D^2``
    (no derivatives when ``dden`` is empty)."""
    from scipy.signal import lfilter

    w = lfilter([1.0], den, s)
    cols = np.column_stack([lfilter(n, [1.0], w) for n in num])
    derivs: list[NDArray[np.float64]] = []
    if not dden:
        return cols, derivs
    w2 = lfilter([1.0], np.convolve(den, den), s)
    for k, dd in enumerate(dden):
        derivs.append(
            np.column_stack(
                [
                    lfilter(np.convolve(dnum[j][k], den) - np.convolve(num[j], dd), [1.0], w2)
                    for j in range(len(num))
                ]
            )
        )
    return cols, derivs


def modal_basis(
    theta: NDArray[np.float64],
    kinds: list[str],
    u: NDArray[np.float64],
    feedthrough: bool,
    derivatives: bool = True,
) -> ModalBasis:
    """The basis ``Phi(theta)`` of the output and its derivatives (see :class:`ModalBasis`).

    Examples
    --------
    One real pole at 0.5, no feedthrough: the ``B`` column is the input filtered by
    ``1/(z - 0.5)``, the initial-state column ``0.5^t``.

    >>> basis = modal_basis(np.array([0.5]), ["real"], np.array([1.0, 0, 0, 0]), False)
    >>> basis.phi.tolist()
    [[0.0, 1.0], [1.0, 0.5], [0.5, 0.25], [0.25, 0.125]]
    """
    n = u.size
    impulse = np.zeros(n)
    impulse[0] = 1.0
    b_cols: list[NDArray[np.float64]] = []
    x_cols: list[NDArray[np.float64]] = []
    # Per coordinate: (which of the b/x column lists, position, derivative columns).
    owners: list[list[tuple[str, int, NDArray[np.float64]]]] = []
    i = 0
    for kind in kinds:
        if kind == "pair":
            a, b = theta[i], theta[i + 1]
            den = np.array([1.0, -2.0 * a, a * a + b * b])
            dden = [np.array([0.0, -2.0, 2.0 * a]), np.array([0.0, 0.0, 2.0 * b])]
            # C (zI - A)^-1 e_1 = (z - a)/D, C (zI - A)^-1 e_2 = b/D (times z for x0).
            nb = [np.array([0.0, 1.0, -a]), np.array([0.0, 0.0, b])]
            dnb = [[np.array([0.0, 0.0, -1.0]), np.zeros(3)], [np.zeros(3), np.array([0, 0, 1.0])]]
            nx = [np.array([1.0, -a, 0.0]), np.array([0.0, b, 0.0])]
            dnx = [[np.array([0.0, -1.0, 0.0]), np.zeros(3)], [np.zeros(3), np.array([0, 1.0, 0])]]
            n_coord = 2
        else:
            lam = theta[i]
            den = np.array([1.0, -lam])
            dden = [np.array([0.0, -1.0])]
            nb, dnb = [np.array([0.0, 1.0])], [[np.zeros(2)]]
            nx, dnx = [np.array([1.0, 0.0])], [[np.zeros(2)]]
            n_coord = 1
        dd = dden if derivatives else []
        cb, dcb = _filter_columns(nb, dnb, den, dd, u)
        cx, dcx = _filter_columns(nx, dnx, den, dd, impulse)
        start_b, start_x = len(b_cols), len(x_cols)
        b_cols += list(cb.T)
        x_cols += list(cx.T)
        for k in range(n_coord if derivatives else 0):
            owners.append(
                [("b", start_b + j, dcb[k][:, j]) for j in range(cb.shape[1])]
                + [("x", start_x + j, dcx[k][:, j]) for j in range(cx.shape[1])]
            )
        i += n_coord
    nbc = len(b_cols)
    cols = b_cols + ([u.astype(float)] if feedthrough else []) + x_cols
    x_offset = nbc + (1 if feedthrough else 0)
    dphi = []
    for own in owners:
        idx = np.array([j if w == "b" else x_offset + j for w, j, _ in own], dtype=np.intp)
        dphi.append((idx, np.column_stack([d for _, _, d in own])))
    return ModalBasis(np.column_stack(cols), dphi)


class _Projection:
    """The least squares ``Phi c = y`` of one basis, for any ``y``: a QR factorisation of
    ``Phi`` with its columns scaled to unit norm first (``B`` columns of a structure are of
    the size of its response, the initial-state ones of order one)."""

    def __init__(self, basis: ModalBasis) -> None:
        self.basis = basis
        norms = np.linalg.norm(basis.phi, axis=0)
        norms[norms == 0] = 1.0
        self.norms = norms
        self.q, self.r = np.linalg.qr(basis.phi / norms)

    def solve(self, y: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``c`` and the residual ``y - Phi c``."""
        c = np.linalg.lstsq(self.r, self.q.T @ y, rcond=None)[0] / self.norms
        return c, y - self.basis.phi @ c

    def jacobian(self, c: NDArray[np.float64]) -> NDArray[np.float64]:
        """Kaufman's Jacobian of the projected residual: ``-P_perp (dPhi/dtheta_i) c``."""
        q = self.q
        J = np.empty((self.basis.phi.shape[0], len(self.basis.dphi)))
        for i, (idx, d) in enumerate(self.basis.dphi):
            v = d @ c[idx]
            J[:, i] = -(v - q @ (q.T @ v))
        return J


@dataclass(frozen=True)
class RefineResult:
    """What :func:`refine_output_error` did.

    Attributes
    ----------
    model : NominalModel
        The refined model (the input model when the refinement did not lower the cost).
    cost_initial, cost : float
        ``sum((y - yhat)^2)`` of ERA's model (with its least-squares ``B``, ``D``, ``x0``
        in modal form) and of the refined one.
    iterations : int
        Residual evaluations.
    converged : bool
        The optimiser's own stopping test was met (not the iteration limit).
    theta : ndarray
        The refined pole coordinates (:func:`modal_coordinates`).
    """

    model: NominalModel
    cost_initial: float
    cost: float
    iterations: int
    converged: bool
    theta: NDArray[np.float64]
    kinds: list[str]

    def to_dict(self) -> dict[str, Any]:
        return {
            "method": "oe",
            "cost_initial": float(self.cost_initial),
            "cost": float(self.cost),
            "iterations": int(self.iterations),
            "converged": bool(self.converged),
        }


def _model_from(
    nominal: NominalModel,
    theta: NDArray[np.float64],
    kinds: list[str],
    c: NDArray[np.float64],
    feedthrough: bool,
) -> NominalModel:
    """The refined model in real modal form, its transfer function and modal table."""
    from scipy.linalg import block_diag

    from .era import continuous_pole, damping_ratio, natural_frequency

    blocks, cs = [], []
    i = 0
    for kind in kinds:
        if kind == "pair":
            a, b = theta[i], theta[i + 1]
            blocks.append(np.array([[a, b], [-b, a]]))
            cs += [1.0, 0.0]
            i += 2
        else:
            blocks.append(np.array([[theta[i]]]))
            cs.append(1.0)
            i += 1
    A = block_diag(*blocks)
    m = A.shape[0]
    B = c[:m].reshape(m, 1)
    D = np.array([[c[m]]]) if feedthrough else np.zeros((1, 1))
    C = np.array([cs])
    num, den = ss_to_tf(A, B, C, D, strictly_proper=not feedthrough)
    # ERA's modal table, each mode moved to its refined pole (EMAC and MSV say how well
    # ERA's Hankel matrix carried the mode; the refinement does not change that).
    modes = list(nominal.modes)
    if modes:
        refined = [complex(theta[k], theta[k + 1]) for k in range(0, 2 * kinds.count("pair"), 2)]
        refined += [complex(x, 0.0) for x in theta[2 * kinds.count("pair") :]]
        modes = _moved_modes(
            modes, refined, nominal.dt, continuous_pole, natural_frequency, damping_ratio
        )
    return replace(nominal, A=A, B=B, C=C, D=D, num=num, den=den, modes=modes)


def _moved_modes(
    modes: list[Any], poles: list[complex], dt: float, cp: Any, nf: Any, dr: Any
) -> list[Any]:
    from scipy.optimize import linear_sum_assignment

    old = np.array([md.pole for md in modes])
    new = np.array(poles)
    rows, cols = linear_sum_assignment(np.abs(old[:, None] - new[None, :]))
    out = list(modes)
    for i, j in zip(rows, cols, strict=True):
        z = complex(new[j])
        out[i] = replace(
            modes[i],
            pole=z,
            continuous_pole=None if z == 0 else complex(cp(z, "z", dt)),
            frequency_hz=float(nf(z, "z", dt)),
            damping_ratio=float(dr(z, "z", at_origin=-1.0)),
        )
    out.sort(key=lambda md: (md.frequency_hz, md.damping_ratio))
    return out


def check_refinable(data: IOData) -> None:
    """Refuse a record the refinement does not handle (several inputs or outputs).

    Examples
    --------
    >>> from intervalsysid.data import IOData
    >>> u = np.array([[1.0], [-1.0], [2.0], [0.5]])
    >>> check_refinable(IOData(u=u, y=2 * u, dt=1.0))
    """
    if data.inputs != 1 or data.outputs != 1:
        raise InputError(
            "--refine oe is for one input and one output so far: use --refine none for a "
            f"record with {data.inputs} input(s) and {data.outputs} output(s)"
        )


def refine_output_error(
    nominal: NominalModel, data: IOData, max_iterations: int = MAX_ITERATIONS
) -> RefineResult:
    """Refine ``nominal`` by minimising its simulated output error on ``data``.

    Parameters
    ----------
    nominal : NominalModel
        The OKID/ERA model of ``data`` (one input, one output): the start, and the source
        of the pairing of poles into modes and of the numerator degree (``D`` estimated or
        zero).
    data : IOData
    max_iterations : int
        Residual evaluations at most.

    Returns
    -------
    RefineResult

    Raises
    ------
    InputError
        For a record with several inputs or outputs (not yet refined), or a model with a
        repeated pole (its modal form is not unique).

    Examples
    --------
    >>> from intervalsysid.examples import minimast
    >>> from intervalsysid.identify.nominal import identify_nominal
    >>> rec = minimast.generate(seed=0)
    >>> era_model = identify_nominal(rec.data, 6, num_degree=5)
    >>> res = refine_output_error(era_model, rec.data)
    >>> bool(res.cost < res.cost_initial), res.model.order
    (True, 6)
    """
    from scipy.optimize import least_squares

    check_refinable(data)
    u = np.asarray(data.u[:, 0], dtype=float)
    y = np.asarray(data.y[:, 0], dtype=float)
    feedthrough = nominal.num_degree == nominal.order  # D estimated
    theta0, kinds = modal_coordinates(nominal.A)
    lam = np.linalg.eigvals(nominal.A)
    gaps = np.abs(lam[:, None] - lam[None, :]) + np.eye(lam.size)
    if np.min(gaps) <= 1e-8 * max(1.0, float(np.max(np.abs(lam)))):
        raise InputError(
            "the model has a repeated pole, whose modal form is not unique: use --refine none "
            "or another --order"
        )
    cache: dict[bytes, tuple[Any, ...]] = {}

    def solved(theta: NDArray[np.float64]) -> tuple[Any, ...]:
        key = theta.tobytes()
        if key not in cache:
            cache.clear()  # the optimiser asks for the residual, then the Jacobian, at a point
            proj = _Projection(modal_basis(theta, kinds, u, feedthrough))
            cache[key] = (proj, *proj.solve(y))
        return cache[key]

    def residual(theta: NDArray[np.float64]) -> NDArray[np.float64]:
        return solved(theta)[2]

    def jacobian(theta: NDArray[np.float64]) -> NDArray[np.float64]:
        proj, c, _ = solved(theta)
        return proj.jacobian(c)

    cost0 = float(residual(theta0) @ residual(theta0))
    fit = least_squares(
        residual,
        theta0,
        jac=jacobian,
        method="lm",
        x_scale="jac",
        max_nfev=max_iterations,
        xtol=1e-12,
        ftol=1e-12,
        gtol=1e-12,
    )
    cost = float(fit.fun @ fit.fun)
    if not np.isfinite(cost) or cost >= cost0:
        # Never worse than the start: ERA's poles with their least-squares B, D and x0.
        theta, cost = theta0, cost0
    else:
        theta = fit.x
    c = solved(theta)[1]
    model = _model_from(nominal, theta, kinds, c, feedthrough)
    return RefineResult(
        model=model,
        cost_initial=cost0,
        cost=cost,
        iterations=int(fit.nfev),
        converged=bool(fit.status > 0),
        theta=np.asarray(theta, dtype=float),
        kinds=kinds,
    )


class OutputErrorRefit:
    """The refined estimator for other outputs of the same input, from a refined estimate.

    The bootstrap must redraw with the estimator of the nominal model, or it calibrates
    another one.  A redraw changes only ``y``; the basis ``Phi(theta)`` of the output and
    its derivatives depend on the input and the poles alone, so they are computed once at
    ``theta`` and shared by every redraw: each refit is one Gauss-Newton step of the
    variable-projection problem from ``theta`` (the one-step estimator, which from a start
    within the estimator's spread agrees with the converged minimum to second order in
    that spread; measured against full refinements in ``tests/test_refine.py``), then the
    linear part solved exactly at the new poles.

    Parameters
    ----------
    theta, kinds
        The start (:func:`modal_coordinates` of the refined model).
    u : ndarray, shape (N,)
        The input.
    feedthrough : bool
        ``D`` estimated.
    template : NominalModel
        Where the refits take ``dt``, the orders and the settings from.

    Examples
    --------
    >>> from intervalsysid.examples import minimast
    >>> from intervalsysid.identify.nominal import identify_nominal
    >>> rec = minimast.generate(seed=0)
    >>> model = identify_nominal(rec.data, 6, num_degree=5, refine="oe")
    >>> theta, kinds = modal_coordinates(model.A)
    >>> refit = OutputErrorRefit(theta, kinds, rec.data.u[:, 0], False, model)
    >>> again, _ = refit.model(rec.data.y[:, 0])
    >>> bool(np.allclose(again.den, model.den, atol=1e-9))
    True
    """

    def __init__(
        self,
        theta: NDArray[np.float64],
        kinds: list[str],
        u: NDArray[np.float64],
        feedthrough: bool,
        template: NominalModel,
    ) -> None:
        self.theta = np.asarray(theta, dtype=float)
        self.kinds = list(kinds)
        self.u = np.asarray(u, dtype=float)
        self.feedthrough = bool(feedthrough)
        self.template = replace(template, modes=[], refinement={})
        self._start = _Projection(modal_basis(self.theta, self.kinds, self.u, self.feedthrough))

    def model(
        self, y: NDArray[np.float64], steps: int = REFIT_STEPS
    ) -> tuple[NominalModel, NDArray[np.float64]]:
        """The refit to output ``y``: its model and its pole coordinates.

        The first Gauss-Newton step uses the shared basis; each further step builds the
        basis at the new poles (the cost of one residual and Jacobian evaluation).
        """
        y = np.asarray(y, dtype=float)
        theta = self.theta
        for step in range(steps):
            proj = self._start if step == 0 else _Projection(self._basis(theta))
            c, res = proj.solve(y)
            theta = theta - np.linalg.lstsq(proj.jacobian(c), res, rcond=None)[0]
        c_new, _ = _Projection(self._basis(theta, derivatives=False)).solve(y)
        return _model_from(self.template, theta, self.kinds, c_new, self.feedthrough), theta

    def _basis(self, theta: NDArray[np.float64], derivatives: bool = True) -> ModalBasis:
        return modal_basis(theta, self.kinds, self.u, self.feedthrough, derivatives)
