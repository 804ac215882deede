"""Modal intervals of the calibrated family: frequency and damping per mode.

Structure 3 gives per-mode ranges over the realised models, which are sensitivities of an
exact fit, not statements about the system.  The calibrated family has what it lacks: the
bootstrap redraws of the whole identification.  This module turns them into one frequency
interval and one damping-ratio interval per nominal mode, sized so that the pair holds the
mode with the family's ``coverage_level``:

1. every redraw's poles are matched to the nominal poles (a minimum-distance assignment, as
   for structure 3, so a mode keeps its identity when the poles move), and each mode's
   natural frequency ``f_b`` (Hz) and damping ratio ``zeta_b`` are taken from its pole;
2. the intervals are ``f0 +- k s_f`` and ``zeta0 +- k s_zeta``: ``f0``, ``zeta0`` the
   nominal mode's, ``s_f``, ``s_zeta`` the RMS deviation of the redraws about them (about
   the nominal, so a bias of the estimator widens them, as for the family's box);
3. ``k`` is set by the same evidence the family uses.  With a double bootstrap (the
   family's default), each redrawn record ``c`` that was redrawn again gives the ratio
   ``max(|f0 - f_c| / s_f,c, |zeta0 - zeta_c| / s_zeta,c)`` per mode: how far the
   original mode, the truth of the redrawn records, lies in units of that record's own
   modal spreads; ``k`` is the ``level`` quantile of the ratios of all modes together (one
   factor, as the family has one for all its axes; 120 ratios for three modes steady the
   quantile that 40 per mode leave noisy), at the finite-sample rank
   ``ceil(level (n + 1))`` the family uses.  Without a second level, leave-one-out on the
   redraws (each redraw against the others' spreads).  One ratio covers frequency and
   damping together, so the level is that of holding both.

The intervals come **from the redraws' poles** (``"source": "redraws"``), not from the
box: the box is sized to hold all coefficients at once, so the range of ``f`` and ``zeta``
over its root clusters (:func:`box_modes`, ``"source": "box"``) is what every mode at once
and every coefficient may do, several times wider per mode (``docs/calibration.md``,
"Modal intervals of the calibrated family", has the measured coverage and widths of both).

The continuous entries are the same redraws through the bilinear map the continuous
calibrated family uses (``s = (2/T)(z - 1)/(z + 1)``: warped frequencies, as for structure
3's continuous table); the discrete ones use ``s = log(z) / T``, the system's own modes.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import linear_sum_assignment

from ..interval._poly import companion_roots
from ..interval.poles import damping_ratio, natural_frequency

if TYPE_CHECKING:
    from ..interval.roots import RootClusters

__all__ = [
    "MIN_RATIOS",
    "box_modes",
    "calibrated_modes",
    "matched_poles",
    "modal_intervals",
    "mode_frequency_damping",
    "nominal_modes",
]

MIN_RATIOS = 10
"""Fewer double-bootstrap ratios than this and leave-one-out sizes the intervals instead
(the family itself refuses a double bootstrap that short)."""

_SPLIT = 1e-12
"""A pole whose imaginary part is below this fraction of its modulus is real: a pair that
met it in a redraw has split into two real poles there."""


def nominal_modes(poles: ArrayLike) -> list[tuple[str, int]]:
    """The modes of a set of poles: ``("pair", i)`` (``i`` the upper pole) or ``("real", i)``.

    Examples
    --------
    >>> nominal_modes([0.5 + 0.5j, 0.5 - 0.5j, -0.2])
    [('pair', 0), ('real', 2)]
    """
    z = np.asarray(poles, dtype=complex)
    seen = np.zeros(z.size, dtype=bool)
    out: list[tuple[str, int]] = []
    for k in np.argsort(np.abs(np.angle(z))):
        if seen[k]:
            continue
        if abs(z[k].imag) > _SPLIT * max(abs(z[k]), 1e-300):
            j = int(np.argmin(np.where(seen, np.inf, np.abs(z - np.conj(z[k])))))
            seen[k] = seen[j] = True
            out.append(("pair", int(k if z[k].imag > 0 else j)))
        else:
            seen[k] = True
            out.append(("real", int(k)))
    return out


def matched_poles(parameters: ArrayLike, reference: ArrayLike, order: int) -> NDArray[Any]:
    """The poles of each parameter vector (rows), column ``i`` matched to ``reference[i]``.

    The assignment minimises the total distance to the reference poles, as structure 3's
    does, so that a mode keeps its column when the poles move.

    Examples
    --------
    >>> p = [[-1.0, 0.24]]              # z^2 - z + 0.24 = (z - 0.4)(z - 0.6)
    >>> matched_poles(p, [0.61, 0.39], 2).real.round(12).tolist()
    [[0.6, 0.4]]
    """
    P = np.atleast_2d(np.asarray(parameters, dtype=float))
    ref = np.asarray(reference, dtype=complex)
    Z = companion_roots(P[:, : int(order)]).astype(complex)
    out = np.empty_like(Z)
    for b, z in enumerate(Z):
        rows, cols = linear_sum_assignment(np.abs(ref[:, None] - z[None, :]))
        out[b, rows] = z[cols]
    return out


def mode_frequency_damping(
    z: ArrayLike, dt: float, continuous: bool = False
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Natural frequency (Hz) and damping ratio of discrete poles ``z``.

    ``continuous=False``: the pole's own mode, ``s = log(z) / dt``; ``True``: through the
    bilinear map of the continuous families, ``s = (2/dt)(z - 1)/(z + 1)``.

    Examples
    --------
    >>> f, zeta = mode_frequency_damping([np.exp((-0.1 + 2j) * 0.1)], 0.1)
    >>> round(float(f[0]), 6), round(float(zeta[0]), 6)
    (0.318708, 0.049938)
    """
    zz = np.asarray(z, dtype=complex)
    if not continuous:
        return natural_frequency(zz, "z", dt), damping_ratio(zz, "z", at_origin=-1.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        s = (2.0 / dt) * (zz - 1.0) / (zz + 1.0)
    return natural_frequency(s, "s"), damping_ratio(s, "s", at_origin=-1.0)


def _upper(z: NDArray[Any], modes: list[tuple[str, int]]) -> NDArray[np.complex128]:
    """Each mode's pole from matched rows: the upper one of a pair."""
    cols = z[:, [k for _, k in modes]]
    return np.where(cols.imag < 0, np.conj(cols), cols)


def _rms(x: NDArray[np.float64], about: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.sqrt(np.mean((x - about[None, :]) ** 2, axis=0))


def _scaled(d: NDArray[np.float64], s: NDArray[np.float64]) -> NDArray[np.float64]:
    """``|d| / s``, zero where there is no spread (a real pole's damping: always 1)."""
    tiny = 1e-12 * np.maximum(np.max(np.abs(s)), 1e-300)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(s > tiny, np.abs(d) / s, 0.0)


def _rank(ratios: NDArray[np.float64], level: float) -> float:
    """The ``ceil(level (n + 1))``-th smallest ratio: the rank the family's factor uses."""
    r = np.sort(ratios)
    rank = int(np.ceil(level * (r.size + 1))) - 1
    return float(r[min(max(rank, 0), r.size - 1)])


def modal_intervals(
    f0: ArrayLike,
    zeta0: ArrayLike,
    f: ArrayLike,
    zeta: ArrayLike,
    level: float,
    inner: list[
        tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]
    ]
    | None = None,
    pool_modes: bool = True,
) -> dict[str, Any]:
    """Calibrated intervals from modal values (the arithmetic of :func:`calibrated_modes`).

    Parameters
    ----------
    f0, zeta0 : array_like, shape (n_modes,)
        The nominal modes.
    f, zeta : array_like, shape (B, n_modes)
        The redraws' matched modes.
    level : float
        Share of cases in which an interval pair should hold its mode.
    inner : list of tuples, optional
        Double bootstrap: per redrawn record ``(f_c, zeta_c, f_inner, zeta_inner)``, its
        own modes (n_modes,) and those of its redraws (rows).
    pool_modes : bool
        One factor for all modes, the quantile of every mode's ratios together (default, as
        the family has one factor for all its axes), or one factor per mode from its own.

    Returns
    -------
    dict
        ``lo_f``, ``hi_f``, ``lo_zeta``, ``hi_zeta``, ``s_f``, ``s_zeta``, ``factor`` (per
        mode), ``ratios`` (how many per mode), ``method``.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> f = 1.0 + 0.01 * rng.standard_normal((400, 1))
    >>> out = modal_intervals([1.0], [0.02], f, 0.02 + 0.001 * rng.standard_normal((400, 1)), 0.9)
    >>> out["method"], bool(1.8 < out["factor"][0] < 2.4)
    ('leave-one-out', True)
    """
    f0 = np.asarray(f0, dtype=float)
    zeta0 = np.asarray(zeta0, dtype=float)
    F = np.atleast_2d(np.asarray(f, dtype=float))
    Zt = np.atleast_2d(np.asarray(zeta, dtype=float))
    s_f, s_z = _rms(F, f0), _rms(Zt, zeta0)
    usable = [c for c in (inner or []) if np.atleast_2d(c[2]).shape[0] >= 2]
    if len(usable) >= MIN_RATIOS:
        method = "double bootstrap"
        rows = []
        for fc, zc, fi, zi in usable:
            fc, zc = np.asarray(fc, dtype=float), np.asarray(zc, dtype=float)
            sfc, szc = _rms(np.atleast_2d(fi), fc), _rms(np.atleast_2d(zi), zc)
            rows.append(np.maximum(_scaled(f0 - fc, sfc), _scaled(zeta0 - zc, szc)))
        R = np.array(rows)
    else:
        # Leave-one-out: each redraw against the RMS of the others (one subtraction each).
        method = "leave-one-out"
        B = F.shape[0]
        df, dz = F - f0[None, :], Zt - zeta0[None, :]
        loo_f = np.sqrt(np.maximum(B * s_f**2 - df**2, 0.0) / max(B - 1, 1))
        loo_z = np.sqrt(np.maximum(B * s_z**2 - dz**2, 0.0) / max(B - 1, 1))
        R = np.maximum(_scaled(df, loo_f), _scaled(dz, loo_z))
    if pool_modes:
        k = np.full(f0.size, _rank(R.ravel(), level))
    else:
        k = np.array([_rank(R[:, i], level) for i in range(f0.size)])
    return {
        "lo_f": np.maximum(f0 - k * s_f, 0.0),
        "hi_f": f0 + k * s_f,
        "lo_zeta": zeta0 - k * s_z,
        "hi_zeta": zeta0 + k * s_z,
        "s_f": s_f,
        "s_zeta": s_z,
        "factor": k,
        "ratios": int(R.shape[0]),
        "method": method,
    }


def calibrated_modes(
    parameters: ArrayLike,
    p0: ArrayLike,
    order: int,
    dt: float,
    level: float = 0.95,
    inner: list[NDArray[np.float64]] | None = None,
    inner_of: ArrayLike | None = None,
    pool_modes: bool = True,
) -> dict[str, Any]:
    """Per nominal mode, calibrated frequency and damping intervals, discrete and continuous.

    Parameters
    ----------
    parameters : array_like, shape (B, n_p)
        The redraws' parameter vectors (Eq. 16 order), as in
        :attr:`~intervalsysid.identify.bootstrap.BootstrapDraws.parameters`.
    p0 : array_like
        The nominal parameter vector.
    order : int
        ``m``.
    dt : float
        Sampling period.
    level : float
        The family's ``coverage_level``.
    inner, inner_of
        The double bootstrap's second level
        (:meth:`~intervalsysid.identify.bootstrap.BootstrapDraws.second_level`); without it,
        leave-one-out sizes the intervals.
    pool_modes : bool
        One factor for all modes (default) or one per mode (see :func:`modal_intervals`).

    Returns
    -------
    dict
        ``{"source": "redraws", "level", "method", "draws", "rule", "discrete": {...},
        "continuous": {...}}``, each domain ``{"factor": [...], "ratios", "modes": [...]}``
        with, per mode in increasing nominal frequency, ``kind``, ``nominal_pole``
        (``[re, im]``, the upper pole of a pair), ``nominal_frequency_hz``,
        ``nominal_damping_ratio``, ``frequency_hz`` and ``damping_ratio`` (``[lo, hi]``),
        ``frequency_rms``, ``damping_rms``, ``factor`` and ``split`` (redraws in which the
        pair split into two real poles).

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> p0 = np.array([-1.8, 0.9, 0.1, 0.05])   # one lightly damped pair, dt = 0.1 s
    >>> draws = p0 + 1e-4 * rng.standard_normal((100, 4))
    >>> out = calibrated_modes(draws, p0, 2, 0.1)
    >>> md = out["discrete"]["modes"][0]
    >>> out["source"], md["kind"], md["frequency_hz"][0] < md["nominal_frequency_hz"]
    ('redraws', 'pair', True)
    """
    P = np.atleast_2d(np.asarray(parameters, dtype=float))
    p0 = np.asarray(p0, dtype=float)
    m = int(order)
    nominal = companion_roots(p0[None, :m])[0].astype(complex)
    modes = nominal_modes(nominal)
    z0 = _upper(nominal[None, :], modes)[0]
    z = _upper(matched_poles(P, nominal, m), modes)
    split = np.array(
        [
            int(np.sum(np.abs(z[:, i].imag) <= _SPLIT * np.abs(z[:, i]))) if kind == "pair" else 0
            for i, (kind, _) in enumerate(modes)
        ]
    )
    second: list[tuple[NDArray[Any], NDArray[Any]]] = []
    if inner is not None and inner_of is not None:
        centres = np.atleast_2d(np.asarray(inner_of, dtype=float))
        for rows, c in zip(inner, centres, strict=True):
            rows = np.atleast_2d(rows)
            if rows.shape[0] < 2:
                continue
            ref = matched_poles(c[None, :], nominal, m)[0]  # the centre's poles, in our columns
            second.append(
                (_upper(ref[None, :], modes)[0], _upper(matched_poles(rows, ref, m), modes))
            )
    out: dict[str, Any] = {"source": "redraws", "level": float(level), "draws": int(P.shape[0])}
    for name, continuous in (("discrete", False), ("continuous", True)):
        f0, zeta0 = mode_frequency_damping(z0, dt, continuous)
        f, zeta = mode_frequency_damping(z, dt, continuous)
        inner_vals = [
            (
                *mode_frequency_damping(zc, dt, continuous),
                *mode_frequency_damping(zi, dt, continuous),
            )
            for zc, zi in second
        ]
        iv = modal_intervals(f0, zeta0, f, zeta, level, inner_vals or None, pool_modes)
        entries = []
        for i, (kind, _) in enumerate(modes):
            entries.append(
                {
                    "kind": kind,
                    "nominal_pole": [
                        float(z0[i].real),
                        float(abs(z0[i].imag) if kind == "pair" else 0.0),
                    ],
                    "nominal_frequency_hz": float(f0[i]),
                    "nominal_damping_ratio": float(zeta0[i]),
                    "frequency_hz": [float(iv["lo_f"][i]), float(iv["hi_f"][i])],
                    "damping_ratio": [float(iv["lo_zeta"][i]), float(iv["hi_zeta"][i])],
                    "frequency_rms": float(iv["s_f"][i]),
                    "damping_rms": float(iv["s_zeta"][i]),
                    "factor": float(iv["factor"][i]),
                    "split": int(split[i]),
                }
            )
        order_f = np.argsort([e["nominal_frequency_hz"] for e in entries], kind="stable")
        out[name] = {
            "factor": [float(iv["factor"][i]) for i in order_f],
            "ratios": iv["ratios"],
            "modes": [entries[i] for i in order_f],
        }
        out["method"] = iv["method"]
    how = (
        "how far the nominal mode lies in units of each twice-redrawn record's own modal "
        "spreads (double bootstrap)"
        if out["method"] == "double bootstrap"
        else "each redraw against the others' modal spreads (leave-one-out)"
    )
    out["rule"] = (
        "each redraw's poles matched to the nominal's; per mode f0 +- k s_f and zeta0 +- k "
        "s_zeta, s the RMS deviation of the redraws' frequency and damping about the "
        f"nominal's, k the {100 * float(level):g} % quantile of "
        + ("all modes' " if pool_modes else "the mode's ")
        + f"ratios max(|df|/s_f, |dzeta|/s_zeta): {how}"
    )
    return out


def box_modes(clusters: RootClusters, p0: ArrayLike, order: int, dt: float) -> list[dict[str, Any]]:
    """Per nominal mode, the frequency and damping ranges of the root cluster holding its pole.

    The other source of modal intervals, ``"source": "box"``: the range of ``f`` and
    ``zeta`` over the calibrated family's root clusters
    (:func:`~intervalsysid.interval.family_root_clusters`) of its discrete denominator.
    A mode whose cluster also holds other modes gets that cluster's whole range.

    Examples
    --------
    >>> from intervalsysid.interval import AffineFamily, AffinePolynomial, family_root_clusters
    >>> den = AffinePolynomial([1.0, -1.8, 0.9], [[0.0, 1e-3, 0.0]], [-1.0], [1.0])
    >>> fam = AffineFamily("z", 0.1, AffinePolynomial([0.1, 0.05], np.zeros((0, 2)), [], []), den)
    >>> md = box_modes(family_root_clusters(fam), [-1.8, 0.9, 0.1, 0.05], 2, 0.1)[0]
    >>> md["source"], md["frequency_hz"][0] < md["nominal_frequency_hz"] < md["frequency_hz"][1]
    ('box', True)
    """
    p0 = np.asarray(p0, dtype=float)
    m = int(order)
    nominal = companion_roots(p0[None, :m])[0].astype(complex)
    modes = nominal_modes(nominal)
    z0 = _upper(nominal[None, :], modes)[0]
    f0, zeta0 = mode_frequency_damping(z0, dt)
    out = []
    for i, (kind, _) in enumerate(modes):
        holding = [c for c in clusters.clusters if bool(c.contains([z0[i]], tol=1e-12)[0])]
        if not holding:  # the nearest seed's cluster (the centre's root), never none
            holding = [min(clusters.clusters, key=lambda c: float(np.min(np.abs(c.seeds - z0[i]))))]
        c = holding[0]
        out.append(
            {
                "source": "box",
                "kind": kind,
                "nominal_frequency_hz": float(f0[i]),
                "nominal_damping_ratio": float(zeta0[i]),
                "frequency_hz": [float(c.frequency_hz[0]), float(c.frequency_hz[1])],
                "damping_ratio": [float(c.damping_ratio[0]), float(c.damping_ratio[1])],
            }
        )
    out.sort(key=lambda e: e["nominal_frequency_hz"])
    return out
