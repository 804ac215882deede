"""Interval families of a ``q x r`` model: structures 1-3 over the stacked parameters.

The realised models of :mod:`intervalsysid.realize.matrix` differ from the nominal by
``Delta p = [Delta d, Delta n_11, ..., Delta n_qr]``.  As for one channel (Eq. 20-28), the
denominator and the numerator get independent boxes:

- **structure 1**: coefficient intervals, one coordinate per denominator coefficient and one
  per coefficient of every numerator entry;
- **structure 2**: the left singular vectors of ``Delta_d`` (``m x N_p``) and of the stacked
  ``Delta_n`` (``q r (M + 1) x N_p``) as bases, with the tightest boxes.  With many channels
  the numerator has far more coefficients than there are realised points: its basis is the
  ``rank(Delta_n) <= N_p`` singular vectors that carry spread, and the other directions,
  along which no realised model moved, are left out (a zero-width box would add nothing
  but size to the family file);
- **structure 3**: per mode, the frequency and damping intervals of the shared poles and the
  intervals of each channel's residue (the mode shape), from each entry's partial fractions;
- the **continuous** families by the bilinear map, entry by entry (the map of the shared
  denominator is the same in every entry).

Coordinates whose interval is ``[0, 0]`` in structure 1 (coefficients no realised model
changed) are dropped for the same reason.  The families are
:class:`~intervalsysid.interval.mimo.MIMOFamily` objects, the format of docs/interval.md.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..interval.family import AffinePolynomial
from ..interval.mimo import AffineMatrixPolynomial, MIMOFamily
from .continuous import bilinear_deltas
from .structures import _svd_basis, structure3_modes

__all__ = [
    "matrix_bilinear_deltas",
    "matrix_calibrated_family",
    "matrix_continuous_parameters",
    "matrix_parameter_coordinates",
    "matrix_parameter_membership",
    "matrix_structure1_family",
    "matrix_structure2_family",
    "matrix_structure3_modes",
]

# A singular value below this fraction of the largest carries rounding, not spread.
_RANK_TOLERANCE = 1e-12


def _bounds(coords: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    # Eq. 21 / 28: the realised values and 0 (the nominal itself) in every interval.
    if coords.shape[0] == 0:
        zero = np.zeros(coords.shape[1])
        return zero, zero.copy()
    return np.minimum(coords.min(axis=0), 0.0), np.maximum(coords.max(axis=0), 0.0)


def _family(
    name: str,
    domain: str,
    dt: float | None,
    inputs: Sequence[str],
    outputs: Sequence[str],
    num0: NDArray[np.float64],
    num_axes: NDArray[np.float64],
    num_coords: NDArray[np.float64],
    den0: NDArray[np.float64],
    den_axes: NDArray[np.float64],
    den_coords: NDArray[np.float64],
) -> MIMOFamily:
    q, r, n1 = num0.shape
    m = den0.size - 1
    n_lo, n_hi = _bounds(num_coords)
    d_lo, d_hi = _bounds(den_coords)
    keep_n = (n_hi - n_lo) > 0
    keep_d = (d_hi - d_lo) > 0
    num_basis = num_axes.T[keep_n].reshape(-1, q, r, n1)
    # A leading 0 keeps the family monic (Eq. 27).
    den_basis = np.hstack([np.zeros((den_axes.shape[1], 1)), den_axes.T])[keep_d]
    return MIMOFamily(
        domain,  # type: ignore[arg-type]
        dt,
        tuple(inputs),
        tuple(outputs),
        AffineMatrixPolynomial(num0, num_basis, n_lo[keep_n], n_hi[keep_n]),
        AffinePolynomial(den0, den_basis.reshape(-1, m + 1), d_lo[keep_d], d_hi[keep_d]),
        name=name,
    )


def matrix_structure1_family(
    delta_p: ArrayLike,
    num0: ArrayLike,
    den0: ArrayLike,
    inputs: Sequence[str],
    outputs: Sequence[str],
    domain: str = "z",
    dt: float | None = None,
    name: str = "structure1",
) -> MIMOFamily:
    """Structure 1 (Eq. 20-22) of a ``q x r`` model: coefficient intervals.

    Examples
    --------
    >>> fam = matrix_structure1_family([[0.1, 0.02, 0.0], [-0.05, 0.01, 0.0]],
    ...                                [[[0.02]], [[0.5]]], [1.0, -0.9], ["u"], ["y1", "y2"],
    ...                                "z", 1.0)
    >>> fam.denominator.lower.tolist(), fam.numerator.upper.tolist(), fam.shape
    ([-0.05], [0.02], (2, 1))
    """
    num0 = np.asarray(num0, dtype=float)
    den0 = np.asarray(den0, dtype=float)
    m = den0.size - 1
    dp = np.atleast_2d(np.asarray(delta_p, dtype=float))
    n = num0.size
    return _family(
        name, domain, dt, inputs, outputs, num0, np.eye(n), dp[:, m:], den0, np.eye(m), dp[:, :m]
    )


def _rank_axes(delta: NDArray[np.float64]) -> NDArray[np.float64]:
    """Left singular vectors of ``delta`` (columns) that carry spread."""
    U, s = _svd_basis(delta)
    if s.size == 0 or s[0] == 0:
        return U[:, :0]
    return U[:, s > _RANK_TOLERANCE * s[0]]


def matrix_structure2_family(
    delta_p: ArrayLike,
    num0: ArrayLike,
    den0: ArrayLike,
    inputs: Sequence[str],
    outputs: Sequence[str],
    domain: str = "z",
    dt: float | None = None,
    name: str = "structure2",
    den_scale: ArrayLike | None = None,
    num_scale: ArrayLike | None = None,
) -> MIMOFamily:
    """Structure 2 (Eq. 23-28) of a ``q x r`` model: SVD bases of ``Delta_d`` and ``Delta_n``.

    ``den_scale`` (m,) and ``num_scale`` (M + 1,) take the SVD in scaled coefficients, as
    :func:`~intervalsysid.families.structures.structure2_family` does for the continuous
    families (the same numerator scale in every entry).

    Examples
    --------
    >>> fam = matrix_structure2_family([[0.1, 0.0, 1.0, 2.0], [0.2, 0.0, 2.0, 4.0]],
    ...                                [[[1.0]], [[2.0]]], [1.0, 0.5, 0.1], ["u"], ["a", "b"], "s")
    >>> fam.numerator.n_params, fam.denominator.n_params
    (1, 1)
    """
    num0 = np.asarray(num0, dtype=float)
    den0 = np.asarray(den0, dtype=float)
    m = den0.size - 1
    dp = np.atleast_2d(np.asarray(delta_p, dtype=float))
    cd, cn = _scales(den_scale, num_scale, m, num0.shape)
    dd, dn = dp[:, :m] / cd, dp[:, m:] / cn
    Ud = _rank_axes(dd.T)  # Eq. 25
    Un = _rank_axes(dn.T)
    return _family(
        name,
        domain,
        dt,
        inputs,
        outputs,
        num0,
        Un * cn[:, None],
        dn @ Un,  # Eq. 26
        den0,
        Ud * cd[:, None],
        dd @ Ud,
    )


def _scales(
    den_scale: ArrayLike | None, num_scale: ArrayLike | None, m: int, shape: tuple[int, ...]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    q, r, n1 = shape
    cd = np.ones(m) if den_scale is None else np.asarray(den_scale, dtype=float)
    cn1 = np.ones(n1) if num_scale is None else np.asarray(num_scale, dtype=float)
    return cd, np.tile(cn1, q * r)


def _entry_params(p: NDArray[np.float64], m: int, entries: int) -> list[NDArray[np.float64]]:
    """SISO parameter vectors ``[d, n_e]`` of each entry from stacked rows ``[d, n_1..n_E]``."""
    n1 = (p.shape[1] - m) // entries
    return [
        np.concatenate([p[:, :m], p[:, m + e * n1 : m + (e + 1) * n1]], axis=1)
        for e in range(entries)
    ]


def matrix_bilinear_deltas(
    delta_p: ArrayLike, p0: ArrayLike, order: int, num_degree: int, entries: int, dt: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The continuous nominal and deltas of stacked ``q x r`` parameters (Eq. 29-30).

    Entry by entry with :func:`~intervalsysid.families.continuous.bilinear_deltas`; the
    denominator part is the same in every entry.

    Examples
    --------
    >>> p0 = np.array([-0.9, 0.1, 0.2])  # den z - 0.9, numerators 0.1 and 0.2
    >>> ps0, dps = matrix_bilinear_deltas([[0.01, 0.0, 0.0]], p0, 1, 0, 2, 0.1)
    >>> ps0.size, dps.shape  # the continuous numerators have degree m
    (5, (1, 5))
    """
    m, E = int(order), int(entries)
    dp = np.atleast_2d(np.asarray(delta_p, dtype=float))
    p0v = np.asarray(p0, dtype=float)
    s0_parts, d_parts = [], []
    for e, (pe0, dpe) in enumerate(
        zip(_entry_params(p0v[None, :], m, E), _entry_params(dp, m, E), strict=True)
    ):
        s0, ds = bilinear_deltas(dpe, pe0[0], m, num_degree, dt)
        if e == 0:
            s0_parts.append(s0[:m])
            d_parts.append(ds[:, :m])
        s0_parts.append(s0[m:])
        d_parts.append(ds[:, m:])
    return np.concatenate(s0_parts), np.concatenate(d_parts, axis=1)


def matrix_continuous_parameters(
    rows: ArrayLike, p0: ArrayLike, order: int, num_degree: int, entries: int, dt: float
) -> NDArray[np.float64]:
    """Stacked ``q x r`` parameter rows mapped to continuous time (Eq. 29-30), one row each:
    the coordinates in which the continuous families are built (``ps0 + deltas``).

    Examples
    --------
    >>> p0 = np.array([-0.9, 0.1, 0.2])
    >>> ps = matrix_continuous_parameters([p0], p0, 1, 0, 2, 0.1)
    >>> bool(np.allclose(ps[0], matrix_bilinear_deltas(np.zeros((1, 3)), p0, 1, 0, 2, 0.1)[0]))
    True
    """
    p0v = np.asarray(p0, dtype=float)
    rows_v = np.atleast_2d(np.asarray(rows, dtype=float))
    ps0, deltas = matrix_bilinear_deltas(rows_v - p0v, p0v, order, num_degree, entries, dt)
    return ps0[None, :] + deltas


def matrix_structure3_modes(
    p_list: ArrayLike,
    p0: ArrayLike,
    order: int,
    inputs: Sequence[str],
    outputs: Sequence[str],
    domain: str = "z",
    dt: float | None = None,
) -> dict[str, Any]:
    """Structure 3 of a ``q x r`` model: shared mode intervals and residues per channel.

    Each entry's partial fractions (:func:`~intervalsysid.families.structures.structure3_modes`)
    give the same pole, frequency and damping ranges (the denominator is shared); the
    residues differ per channel and are the mode-shape intervals.

    Returns
    -------
    dict
        ``{"modes": [...], "channels": {"y/u": entry_table, ...}}``: the modes of the first
        entry (poles, frequency, damping) and every entry's full table.

    Examples
    --------
    >>> p0 = np.array([-1.6, 0.8, 0.1, 0.2, 0.3, 0.1])
    >>> s3 = matrix_structure3_modes(p0[None] * 1.001, p0, 2, ["u"], ["a", "b"], "z", 0.1)
    >>> sorted(s3["channels"]), len(s3["modes"])
    (['a/u', 'b/u'], 1)
    """
    m = int(order)
    q, r = len(outputs), len(inputs)
    P = np.atleast_2d(np.asarray(p_list, dtype=float))
    p0v = np.asarray(p0, dtype=float)
    entries = _entry_params(P, m, q * r)
    nominal = _entry_params(p0v[None, :], m, q * r)
    channels: dict[str, Any] = {}
    for e, (pe, pe0) in enumerate(zip(entries, nominal, strict=True)):
        i, j = divmod(e, r)
        channels[f"{outputs[i]}/{inputs[j]}"] = structure3_modes(pe, pe0[0], m, domain, dt)
    first = next(iter(channels.values()))
    shared = [
        {k: v for k, v in mode.items() if k not in ("a", "b", "residue")}
        for mode in first.get("modes", [])
    ]
    return {"modes": shared, "channels": channels}


def matrix_calibrated_family(
    parameters: ArrayLike,
    p0: ArrayLike,
    order: int,
    num_shape: tuple[int, int, int],
    inputs: Sequence[str],
    outputs: Sequence[str],
    domain: str = "z",
    dt: float | None = None,
    level: float = 0.95,
    den_scale: ArrayLike | None = None,
    num_scale: ArrayLike | None = None,
    name: str = "calibrated",
    inner: list[NDArray[np.float64]] | None = None,
    inner_of: ArrayLike | None = None,
) -> tuple[MIMOFamily, dict[str, Any]]:
    """The calibrated family of ``q x r`` bootstrap draws: per-channel principal axes.

    With 28 x 2 channels the stacked numerator has 1176 coefficients and a bootstrap a
    hundred draws: the principal axes of the whole stack would be 100 directions fitted to
    100 points, each spread estimated from a single draw.  Instead the numerator of every
    channel gets its own principal axes (``M + 1`` directions from all the draws, as many
    as a single-channel family has) and the denominator its own; the box is ``+- k`` times
    the RMS deviation about ``p0`` along every axis, with one ``k`` for all blocks chosen by
    leave-one-out: the ``level`` quantile of the smallest factor that holds each held-out
    draw in *every* block (:func:`~intervalsysid.families.calibrated.loo_factor`).  The
    nominal model is a member (the box is symmetric about it).

    With ``inner`` (a double bootstrap: for draw ``j`` with parameters ``inner_of[j]``, the
    parameters of its own redraws) ``k`` is instead the ``level`` quantile of the smallest
    factor of each redrawn record's own box (the same blocks about ``inner_of[j]``) that
    holds ``p0`` (:func:`~intervalsysid.families.calibrated.double_factor`), as for one
    channel.

    Returns
    -------
    family : MIMOFamily
    calibration : dict
        ``level``, ``factor``, ``draws``, ``loo_coverage``, ``method``, ``rule``,
        ``double_coverage`` (None without ``inner``): the keys of a single-channel
        :class:`~intervalsysid.families.calibrated.Calibration`.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> p0 = np.array([-0.9, 0.1, 0.2])
    >>> draws = p0 + 0.01 * rng.standard_normal((60, 3))
    >>> fam, cal = matrix_calibrated_family(draws, p0, 1, (2, 1, 1), ["u"], ["a", "b"],
    ...                                     "z", 1.0, 0.9)
    >>> fam.shape, cal["method"], bool(cal["loo_coverage"] >= 0.9)
    ((2, 1), 'leave-one-out', True)
    """
    from .calibrated import _STRUCTURAL, _axes, _loo_ratios, double_factor, loo_factor

    lv = float(level)
    P = np.atleast_2d(np.asarray(parameters, dtype=float))
    p0v = np.asarray(p0, dtype=float)
    m = int(order)
    q, r, n1 = num_shape
    cd, cn = _scales(den_scale, num_scale, m, num_shape)
    dev = P - p0v[None, :]
    dd = dev[:, :m] / cd
    dn = dev[:, m:] / cn
    blocks = [dd] + [dn[:, e * n1 : (e + 1) * n1] for e in range(q * r)]
    k, loo = loo_factor(blocks, lv)
    double_coverage = None
    if inner is not None:
        k, double_coverage = double_factor(inner, inner_of, p0v, m, lv, cd, cn, q * r)
        loo = float(np.mean(_loo_ratios(blocks) <= k))
    axes, spreads = [], []
    for blk in blocks:
        U, rms = _axes(blk)
        if rms.size and np.max(rms) > 0:
            rms = np.where(rms <= _STRUCTURAL * np.max(rms), 0.0, rms)
        axes.append(U)
        spreads.append(rms)
    Ud = axes[0] * cd[:, None]
    # Block-diagonal numerator axes: each channel's axes in its own coefficients.
    Un = np.zeros((q * r * n1, q * r * n1))
    for e in range(q * r):
        sl = slice(e * n1, (e + 1) * n1)
        Un[sl, sl] = axes[1 + e] * cn[sl, None]
    sn = np.concatenate(spreads[1:])
    num0 = p0v[m:].reshape(q, r, n1)
    den0 = np.concatenate([[1.0], p0v[:m]])
    # Bounds +-k rms: the coordinates of the box corners (the helper takes min/max with 0).
    fam = _family(
        name,
        domain,
        dt,
        inputs,
        outputs,
        num0,
        Un,
        np.stack([-k * sn, k * sn]),
        den0,
        Ud,
        np.stack([-k * spreads[0], k * spreads[0]]),
    )
    how = (
        "the leave-one-out ratios (joint over all blocks)"
        if inner is None
        else f"the double-bootstrap ratios ({len(inner)} redraws, each redrawn again: how often "
        "a redrawn record's own box holds p0, jointly over all blocks)"
    )
    calibration: dict[str, Any] = {
        "level": lv,
        "factor": float(k),
        "draws": int(P.shape[0]),
        "loo_coverage": float(loo),
        "method": "leave-one-out" if inner is None else "double bootstrap",
        "rule": (
            "principal axes of the bootstrap deviations p* - p0, the denominator and every "
            "channel's numerator apart, bounds +-k times the RMS deviation along each axis, k "
            f"the {100 * lv:g} % quantile of {how}"
        ),
    }
    calibration["double_coverage"] = None if double_coverage is None else float(double_coverage)
    return fam, calibration


def matrix_parameter_coordinates(
    family: MIMOFamily, p: ArrayLike
) -> tuple[tuple[NDArray[np.float64], bool], tuple[NDArray[np.float64], bool]]:
    """The coordinates of ``p - p0`` in the family's bases: ``(den, num)``, each
    ``(coords, in_span)``.

    ``in_span``: the least-squares coordinates reproduce the deviation to ``1e-6`` of its
    length (a structure-2 family spans only the directions its realised models moved in).

    Examples
    --------
    >>> fam = matrix_structure1_family([[0.1, 0.02, 0.0]], [[[0.02]], [[0.5]]], [1.0, -0.9],
    ...                                ["u"], ["a", "b"], "z", 1.0)
    >>> (b, den_ok), (a, num_ok) = matrix_parameter_coordinates(fam, [-0.85, 0.03, 0.5])
    >>> b.round(6).tolist(), den_ok, num_ok
    ([0.05], True, True)
    """
    pv = np.asarray(p, dtype=float)
    m = family.denominator.degree
    out = []
    for dev, basis in (
        (pv[:m] - family.denominator.nominal[1:], family.denominator.basis[:, 1:]),
        (
            pv[m:] - family.numerator.nominal.reshape(-1),
            family.numerator.basis.reshape(family.numerator.n_params, -1),
        ),
    ):
        if basis.shape[0] == 0:
            out.append((np.zeros(0), bool(np.allclose(dev, 0.0, atol=0.0))))
            continue
        c, *_ = np.linalg.lstsq(basis.T, dev, rcond=None)
        gap = np.linalg.norm(basis.T @ c - dev)
        out.append((c, bool(gap <= 1e-6 * max(float(np.linalg.norm(dev)), np.finfo(float).tiny))))
    return out[0], out[1]


def matrix_parameter_membership(
    family: MIMOFamily, p: ArrayLike, rtol: float = 1e-9
) -> tuple[bool, bool]:
    """Is the stacked parameter vector ``p`` a member: ``(denominator, numerator)``?

    ``p - p0`` must lie in the span of the family's bases (to ``1e-6`` of its length: a
    structure-2 family spans only the directions its realised models moved in) with its
    coordinates inside the box (:func:`matrix_parameter_coordinates`).

    Examples
    --------
    >>> fam = matrix_structure1_family([[0.1, 0.02, 0.0]], [[[0.02]], [[0.5]]], [1.0, -0.9],
    ...                                ["u"], ["a", "b"], "z", 1.0)
    >>> matrix_parameter_membership(fam, [-0.85, 0.03, 0.5])
    (True, True)
    >>> matrix_parameter_membership(fam, [-0.85, 0.03, 0.6])  # the second channel moved
    (True, False)
    """
    (b, den_span), (a, num_span) = matrix_parameter_coordinates(family, p)
    polys = (family.denominator, family.numerator)
    return tuple(  # type: ignore[return-value]
        bool(span and (c.size == 0 or poly.contains(c, rtol=rtol)))
        for (c, span), poly in zip(((b, den_span), (a, num_span)), polys, strict=True)
    )
