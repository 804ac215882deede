"""Interval models from the realised parameter errors: structures 1, 2 and 3.

- **Structure 1** (Eq. 2, 20-22): independent coefficient intervals
  ``beta_k^-/+ = min/max(Delta d_k^1..Delta d_k^Np, 0)``, likewise ``alpha_j`` for the
  numerator.
- **Structure 2** (Eq. 4, 23-28): ``Delta_d = U S V^T``; coordinates ``Delta q = U^T Delta d``,
  basis polynomials ``q_i(z) = sum_j U_i(j) z^(m-j)``, bounds the min/max of the
  coordinates and 0; the same for the numerator.  Each singular vector's sign is fixed so
  that its largest entry is positive (LAPACK may return either sign).
- **Structure 3** (Eq. 5): partial fractions of every realised model, modes matched to the
  nominal's, intervals of each coefficient, and natural-frequency and damping ranges.

Each family is an :class:`~intervalsysid.interval.AffineFamily`, the one family type of the
project (its ``to_dict`` is the family format), polynomials in descending powers, the basis
as full-length polynomials (a denominator basis polynomial has a leading 0, so every member
stays monic).  The same functions build the continuous families from the bilinear-mapped
parameters (:mod:`intervalsysid.families.continuous`).  A model given by its parameter
vector (Eq. 16 order) is located in a family by :func:`parameter_coordinates`.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import linear_sum_assignment

from ..interval._poly import companion_roots, polyval_rows
from ..interval.family import AffineFamily, AffinePolynomial
from ..interval.poles import continuous_pole

__all__ = [
    "box_family",
    "family_dict",
    "parameter_contains",
    "parameter_coordinates",
    "parameter_membership",
    "structure1_family",
    "structure2_family",
    "structure2_singular_values",
    "structure3_modes",
]


# ---------------------------------------------------------------------------- membership
def _solve_basis(basis: NDArray[np.float64], delta: NDArray[np.float64]) -> NDArray[np.float64]:
    # Rows of ``basis`` are the basis polynomials: delta = basis^T x.
    if basis.size == 0:
        return np.zeros(0)
    return np.linalg.solve(basis.T, delta)


def _in_box(
    x: NDArray[np.float64],
    lo: NDArray[np.float64],
    hi: NDArray[np.float64],
    rtol: float,
    slack: float = 0.0,
) -> NDArray[np.bool_]:
    tol = rtol * np.maximum(np.abs(lo), np.abs(hi)) + slack
    return (x >= lo - tol) & (x <= hi + tol)


def parameter_coordinates(
    family: AffineFamily, p: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Coordinates ``(a, b)`` in ``family`` of the model with parameters ``p`` (Eq. 16 order).

    The families of this module have square, invertible bases (unit vectors, singular
    vectors, or singular vectors of frequency-scaled coefficients; a denominator basis
    polynomial has a leading 0), so ``p - p0 = basis^T (a, b)`` has one solution.

    Examples
    --------
    >>> fam = structure1_family([[0.1, 0.02], [-0.05, 0.01]], [0.02], [1.0, -0.9], "z", 1.0)
    >>> [np.round(c, 12).tolist() for c in parameter_coordinates(fam, [-0.85, 0.03])]
    [[0.01], [0.05]]
    """
    p = np.asarray(p, dtype=float)
    num, den = family.numerator, family.denominator
    m = den.nominal.size - 1
    dd = p[:m] - den.nominal[1:]
    dn = p[m:] - num.nominal
    return _solve_basis(num.basis, dn), _solve_basis(den.basis[:, 1:], dd)


def parameter_membership(
    family: AffineFamily, p: ArrayLike, rtol: float = 1e-12
) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
    """Per coordinate, whether ``p`` lies within the bounds: ``(numerator, denominator)``.

    The tolerance is ``rtol`` of each bound plus the rounding of forming ``p - p0`` (a few
    ulps of the nominal coefficients), so that a realized point that defines a bound always
    tests inside.

    Examples
    --------
    >>> fam = structure1_family([[0.1, 0.02], [-0.05, 0.01]], [0.02], [1.0, -0.9], "z", 1.0)
    >>> [c.tolist() for c in parameter_membership(fam, [-0.85, 0.05])]
    [[False], [True]]
    """
    a, b = parameter_coordinates(family, p)
    num, den = family.numerator, family.denominator
    eps = np.finfo(float).eps
    num_slack = 8 * eps * float(np.max(np.abs(num.nominal), initial=0.0))
    den_slack = 8 * eps * float(np.max(np.abs(den.nominal), initial=0.0))
    return (
        _in_box(a, num.lower, num.upper, rtol, num_slack),
        _in_box(b, den.lower, den.upper, rtol, den_slack),
    )


def parameter_contains(family: AffineFamily, p: ArrayLike, rtol: float = 1e-12) -> bool:
    """Whether the model with parameters ``p`` is a member (every coordinate in its box).

    Examples
    --------
    >>> fam = structure1_family([[0.1, 0.02], [-0.05, 0.01]], [0.02], [1.0, -0.9], "z", 1.0)
    >>> parameter_contains(fam, [-0.9, 0.02]), parameter_contains(fam, [-0.5, 0.02])
    (True, False)
    """
    a_in, b_in = parameter_membership(family, p, rtol)
    return bool(np.all(a_in) and np.all(b_in))


def family_dict(
    domain: str,
    dt: float | None,
    num0: ArrayLike,
    num_basis: ArrayLike,
    num_lower: ArrayLike,
    num_upper: ArrayLike,
    den0: ArrayLike,
    den_basis: ArrayLike,
    den_lower: ArrayLike,
    den_upper: ArrayLike,
    name: str | None = None,
) -> dict[str, Any]:
    """Assemble the family format (the same as ``AffineFamily(...).to_dict()``).

    Examples
    --------
    >>> d = family_dict("z", 0.1, [1.0], [[1.0]], [-0.1], [0.2], [1.0, -0.5], [[0.0, 1.0]],
    ...                 [-0.01], [0.01])
    >>> d["denominator"]["basis"], d["numerator"]["upper"]
    ([[0.0, 1.0]], [0.2])
    """
    return _affine(
        name,
        domain,
        dt,
        num0,
        num_basis,
        num_lower,
        num_upper,
        den0,
        den_basis,
        den_lower,
        den_upper,
    ).to_dict()


def _affine(
    name: str | None,
    domain: str,
    dt: float | None,
    num0: ArrayLike,
    num_basis: ArrayLike,
    num_lower: ArrayLike,
    num_upper: ArrayLike,
    den0: ArrayLike,
    den_basis: ArrayLike,
    den_lower: ArrayLike,
    den_upper: ArrayLike,
) -> AffineFamily:
    return AffineFamily(
        domain,  # type: ignore[arg-type]
        None if dt is None else float(dt),
        AffinePolynomial(num0, num_basis, num_lower, num_upper),
        AffinePolynomial(den0, den_basis, den_lower, den_upper),
        name=name,
    )


# ---------------------------------------------------------------------------- structures
def _bounds(coords: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    # Eq. 21 / 28: the realized values and 0 (the nominal itself) in every interval.
    if coords.shape[0] == 0:
        z = np.zeros(coords.shape[1])
        return z, z.copy()
    return np.minimum(coords.min(axis=0), 0.0), np.maximum(coords.max(axis=0), 0.0)


def _split(delta_p: ArrayLike, order: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    dp = np.atleast_2d(np.asarray(delta_p, dtype=float))
    return dp[:, :order], dp[:, order:]


def box_family(
    name: str,
    delta_p: ArrayLike,
    num0: ArrayLike,
    den0: ArrayLike,
    den_axes: ArrayLike,
    num_axes: ArrayLike,
    domain: str = "z",
    dt: float | None = None,
    den_scale: ArrayLike | None = None,
    num_scale: ArrayLike | None = None,
) -> AffineFamily:
    """The family spanned by orthonormal axes with the tightest box holding every point.

    ``den_axes`` (m x m) and ``num_axes`` ((M+1) x (M+1)) hold the axes as columns; the
    coordinates of each ``Delta d_i`` are ``den_axes^T Delta d_i`` and the bounds their
    min/max together with 0 (Eq. 21 and 28 alike).  Structure 1 is this with identity axes,
    structure 2 with the left singular vectors.

    With ``den_scale``/``num_scale`` the axes live in scaled coefficients
    ``Delta d / den_scale`` (e.g. of a frequency-scaled continuous model, where the
    coefficients of ``s^k`` span dozens of decades); the basis polynomials are then
    ``den_scale * axis`` in the model's own coefficients.

    Examples
    --------
    >>> fam = box_family("box", [[0.1, 0.02]], [0.02], [1.0, -0.9], [[1.0]], [[1.0]], "z", 1.0)
    >>> fam.name, fam.denominator.upper.tolist(), fam.numerator.upper.tolist()
    ('box', [0.1], [0.02])
    """
    num0 = np.asarray(num0, dtype=float)
    den0 = np.asarray(den0, dtype=float)
    m = den0.size - 1
    dd, dn = _split(delta_p, m)
    Ud = np.asarray(den_axes, dtype=float)
    Un = np.asarray(num_axes, dtype=float)
    cd = np.ones(m) if den_scale is None else np.asarray(den_scale, dtype=float)
    cn = np.ones(num0.size) if num_scale is None else np.asarray(num_scale, dtype=float)
    qd = (dd / cd) @ Ud  # Eq. 26: Delta q_i = U^T Delta d_i, as rows
    qn = (dn / cn) @ Un
    d_lo, d_hi = _bounds(qd)  # Eq. 21 / 28
    n_lo, n_hi = _bounds(qn)
    # Eq. 27: q_i(z) = sum_j U_i(j) z^(m-j): a leading 0 keeps the family monic.
    den_basis = np.hstack([np.zeros((m, 1)), (Ud * cd[:, None]).T])
    num_basis = (Un * cn[:, None]).T
    return _affine(name, domain, dt, num0, num_basis, n_lo, n_hi, den0, den_basis, d_lo, d_hi)


def structure1_family(
    delta_p: ArrayLike,
    num0: ArrayLike,
    den0: ArrayLike,
    domain: str = "z",
    dt: float | None = None,
) -> AffineFamily:
    """Structure 1 (Eq. 20-22): coefficient intervals over the realized points.

    Parameters
    ----------
    delta_p : array_like, shape (N_p, n_p)
        ``Delta p^gamma`` rows in the Eq. 16 order.
    num0, den0 : array_like
        Nominal numerator and monic denominator.
    domain, dt
        ``"z"`` with the sampling period, or ``"s"`` with None.

    Examples
    --------
    >>> fam = structure1_family([[0.1, 0.02], [-0.05, 0.01]], [0.02], [1.0, -0.9], "z", 1.0)
    >>> fam.denominator.lower.tolist(), fam.denominator.upper.tolist()
    ([-0.05], [0.1])
    >>> fam.numerator.lower.tolist(), fam.numerator.upper.tolist()
    ([0.0], [0.02])
    """
    m = np.size(den0) - 1
    n = np.size(num0)
    return box_family("structure1", delta_p, num0, den0, np.eye(m), np.eye(n), domain, dt)


def _svd_basis(delta: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Left singular vectors (columns, full set) and singular values padded to the size."""
    n = delta.shape[0]
    if delta.shape[1] == 0:
        return np.eye(n), np.zeros(n)
    # The full set of left vectors only matters when there are fewer points than axes.
    U, s, _ = np.linalg.svd(delta, full_matrices=delta.shape[1] < n)
    U = U[:, :n]
    # Deterministic signs: the largest entry of each vector positive.
    pivot = np.argmax(np.abs(U), axis=0)
    U = U * np.sign(U[pivot, np.arange(n)])[None, :]
    return U, np.concatenate([s, np.zeros(n - s.size)])


def _scaled_deltas(
    delta_p: ArrayLike,
    order: int,
    n_num: int,
    den_scale: ArrayLike | None,
    num_scale: ArrayLike | None,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    dd, dn = _split(delta_p, order)
    cd = np.ones(order) if den_scale is None else np.asarray(den_scale, dtype=float)
    cn = np.ones(n_num) if num_scale is None else np.asarray(num_scale, dtype=float)
    return dd / cd, dn / cn, cd, cn


def structure2_family(
    delta_p: ArrayLike,
    num0: ArrayLike,
    den0: ArrayLike,
    domain: str = "z",
    dt: float | None = None,
    den_scale: ArrayLike | None = None,
    num_scale: ArrayLike | None = None,
) -> AffineFamily:
    """Structure 2 (Eq. 23-28): the SVD bases of ``Delta_d`` and ``Delta_n`` and boxes.

    ``den_scale``/``num_scale`` take the SVD of scaled coefficients (see
    :func:`box_family`); the continuous families use the frequency scaling of
    :func:`~intervalsysid.families.continuous.frequency_scales`.  The singular values are
    :func:`structure2_singular_values`.

    Examples
    --------
    >>> fam = structure2_family([[0.1, 0.0, 1.0], [0.2, 0.0, 2.0]], [1.0], [1.0, 0.5, 0.1], "s")
    >>> np.round(fam.denominator.basis, 12).tolist()
    [[0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
    >>> fam.denominator.upper.round(6).tolist()
    [0.2, 0.0]
    """
    m = np.size(den0) - 1
    dd, dn, cd, cn = _scaled_deltas(delta_p, m, np.size(num0), den_scale, num_scale)
    Ud, _ = _svd_basis(dd.T)  # Eq. 25
    Un, _ = _svd_basis(dn.T)
    return box_family("structure2", delta_p, num0, den0, Ud, Un, domain, dt, cd, cn)


def structure2_singular_values(
    delta_p: ArrayLike,
    order: int,
    den_scale: ArrayLike | None = None,
    num_scale: ArrayLike | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Singular values ``(numerator, denominator)`` of ``Delta_n`` and ``Delta_d`` (Eq. 25),
    padded with zeros to the basis size: the paper's Table 2 beside structure 2.

    Examples
    --------
    >>> num_sv, den_sv = structure2_singular_values([[0.1, 0.0, 1.0], [0.2, 0.0, 2.0]], 2)
    >>> den_sv.round(6).tolist(), num_sv.round(6).tolist()
    ([0.223607, 0.0], [2.236068])
    """
    dp = np.atleast_2d(np.asarray(delta_p, dtype=float))
    dd, dn, _, _ = _scaled_deltas(dp, order, dp.shape[1] - order, den_scale, num_scale)
    return _svd_basis(dn.T)[1], _svd_basis(dd.T)[1]


def _partial_fractions(
    num: NDArray[np.float64], den: NDArray[np.float64]
) -> tuple[NDArray[np.complex128], NDArray[np.complex128], NDArray[np.float64]]:
    """Poles, residues and direct terms of ``num/den`` for many models at once (rows).

    ``den`` rows are monic of degree ``m``; the poles are the eigenvalues of the companion
    matrices (one batched call, as ``numpy.roots`` does one by one), the residues
    ``rem(z_i) / den'(z_i)`` for simple poles.
    """
    num = np.atleast_2d(num)
    den = np.atleast_2d(den)
    n_models, m1 = den.shape
    m = m1 - 1
    poles = companion_roots(den[:, 1:])
    direct = num[:, 0] if num.shape[1] == m1 else np.zeros(n_models)
    rem = num - direct[:, None] * den if num.shape[1] == m1 else num
    dden = den[:, :-1] * np.arange(m, 0, -1)[None, :]
    return poles, polyval_rows(rem, poles) / polyval_rows(dden, poles), direct


def structure3_modes(
    p_list: ArrayLike,
    p0: ArrayLike,
    order: int,
    domain: str = "z",
    dt: float | None = None,
) -> dict[str, Any]:
    """Structure 3 (Eq. 5): per-mode partial-fraction intervals over the realised models.

    Every model (the nominal and each ``p^gamma``) is expanded as
    ``b + sum b_i / (z + a_i) + sum (b_1i z + b_0i) / (z^2 + a_1i z + a_0i)``; its poles are
    matched to the nominal's by a minimum-distance assignment (so a mode keeps its identity
    when the poles move), and for each nominal mode the ranges of ``a``, ``b``, the pole,
    the natural frequency (Hz) and the damping ratio are taken over all models.

    Parameters
    ----------
    p_list : array_like, shape (N_p, n_p)
        Realised parameter vectors ``p^gamma`` (Eq. 19).
    p0 : array_like
        Nominal parameter vector.
    order : int
        ``m``.
    domain, dt
        ``"z"`` (frequencies via ``log(z)/T``) or ``"s"``.

    Returns
    -------
    dict
        ``{"direct": [lo, hi], "modes": [...], "unmatched": int}`` with, per mode, ``kind``,
        ``nominal_pole``, ``a`` and ``b`` intervals (lists of ``[lo, hi]``),
        ``frequency_hz``, ``damping_ratio``, ``pole_real`` and ``pole_imag`` ranges.

    Examples
    --------
    >>> p0 = np.array([-1.8, 0.9, 0.1, 0.05])  # one lightly damped pair, dt = 0.1 s
    >>> s3 = structure3_modes(p0[None, :] + [[1e-3, 0.0, 0.0, 0.0]], p0, 2, "z", 0.1)
    >>> s3["models"], [m["kind"] for m in s3["modes"]], s3["modes"][0]["frequency_hz"][0] > 0
    (2, ['pair'], True)
    """
    P = np.atleast_2d(np.asarray(p_list, dtype=float))
    p0 = np.asarray(p0, dtype=float)
    models = np.vstack([p0[None, :], P])
    m = int(order)
    nominal_poles = _partial_fractions(p0[m:], np.concatenate([[1.0], p0[:m]]))[0][0]
    # Modes of the nominal: pairs (upper pole) and real poles.
    modes_idx: list[tuple[str, int]] = []
    seen = np.zeros(nominal_poles.size, dtype=bool)
    for k in np.argsort(np.abs(np.angle(nominal_poles))):
        if seen[k]:
            continue
        z = nominal_poles[k]
        if abs(z.imag) > 1e-12 * max(abs(z), 1e-300):
            j = int(np.argmin(np.where(seen, np.inf, np.abs(nominal_poles - np.conj(z)))))
            seen[k] = seen[j] = True
            modes_idx.append(("pair", int(k if z.imag > 0 else j)))
        else:
            seen[k] = True
            modes_idx.append(("real", int(k)))

    values: dict[int, dict[str, list[float]]] = {
        n: {key: [] for key in ("a1", "a0", "b1", "b0", "re", "im", "f", "zeta")}
        for n in range(len(modes_idx))
    }
    direct: list[float] = []
    unmatched = 0
    all_poles, all_res, all_direct = _partial_fractions(
        models[:, m:], np.hstack([np.ones((models.shape[0], 1)), models[:, :m]])
    )
    for poles, res, b in zip(all_poles, all_res, all_direct, strict=True):
        direct.append(float(b))
        cost = np.abs(nominal_poles[:, None] - poles[None, :])
        rows, cols = linear_sum_assignment(cost)
        assign = dict(zip(rows.tolist(), cols.tolist(), strict=True))
        for n, (kind, k) in enumerate(modes_idx):
            zp, r = poles[assign[k]], res[assign[k]]
            if kind == "pair":
                if abs(zp.imag) <= 1e-12 * max(abs(zp), 1e-300):
                    unmatched += 1  # the pair split into two real poles in this model
                    continue
                if zp.imag < 0:
                    zp, r = np.conj(zp), np.conj(r)
                a1, a0 = -2 * zp.real, abs(zp) ** 2
                b1, b0 = 2 * r.real, -2 * (r * np.conj(zp)).real
            else:
                zp = complex(zp.real, 0.0)
                a1, a0, b1, b0 = -zp.real, np.nan, float(np.real(r)), np.nan
            s = complex(continuous_pole(zp, domain, dt))
            v = values[n]
            v["a1"].append(a1)
            v["a0"].append(a0)
            v["b1"].append(b1)
            v["b0"].append(b0)
            v["re"].append(zp.real)
            v["im"].append(zp.imag)
            v["f"].append(abs(s) / (2 * np.pi))
            v["zeta"].append(-s.real / abs(s) if abs(s) > 0 else 1.0)

    def rng(x: list[float]) -> list[float] | None:
        arr = np.asarray(x, dtype=float)
        arr = arr[np.isfinite(arr)]
        return [float(arr.min()), float(arr.max())] if arr.size else None

    out_modes = []
    for n, (kind, k) in enumerate(modes_idx):
        v = values[n]
        zp = nominal_poles[k]
        entry: dict[str, Any] = {
            "kind": kind,
            "nominal_pole": [float(zp.real), float(abs(zp.imag) if kind == "pair" else 0.0)],
            "frequency_hz": rng(v["f"]),
            "damping_ratio": rng(v["zeta"]),
            "pole_real": rng(v["re"]),
            "pole_imag": rng(v["im"]),
        }
        if kind == "pair":
            entry["a"] = [rng(v["a1"]), rng(v["a0"])]  # z^2 + a1 z + a0
            entry["b"] = [rng(v["b1"]), rng(v["b0"])]  # b1 z + b0
        else:
            entry["a"] = [rng(v["a1"])]  # z + a
            entry["b"] = [rng(v["b1"])]
        out_modes.append(entry)
    out_modes.sort(key=lambda e: e["frequency_hz"][0] if e["frequency_hz"] else np.inf)
    return {
        "direct": rng(direct),
        "modes": out_modes,
        "unmatched": unmatched,
        "models": len(models),
    }
