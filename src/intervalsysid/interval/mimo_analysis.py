"""Analysis of a MIMO interval family: per-channel envelopes, the singular-value envelope,
the shared denominator's root clusters and stability, and the closed loop with a controller.

* **Per-channel envelopes** (exact): entry ``(i, j)`` is a SISO affine family sharing the
  denominator box (:meth:`~intervalsysid.interval.mimo.MIMOFamily.entry`), so its envelope is
  :func:`~intervalsysid.interval.envelope.frequency_envelope` of that entry, computed on
  the channel's own coordinates (the basis polynomials that are zero in the channel
  dropped: a structure-1 family of a ``28 x 2`` model has 1176 coordinates, 21 per
  channel), the shared denominator's value sets once for all channels.
* **The singular-value envelope** (:func:`singular_value_envelope`): because the boxes are
  independent, ``max_{a,b} sigma_max(N(a)) / |d(b)| = max_a sigma_max(N(a)) / min_b |d(b)|``;
  ``min_b |d(b)|`` is the exact distance of the denominator's value set (a zonotope) from 0
  and ``max_a sigma_max(N(a))`` is bounded by
  :func:`~intervalsysid.interval.sigma.affine_sigma_max` (exact by vertex enumeration when
  ``2**kN <= 4096``, else a guaranteed upper bound with an attained lower bound), or by
  :func:`~intervalsysid.interval.sigma.entrywise_sigma_max` when every numerator basis
  element lives in one channel (structure 1, the calibrated families).  Both on the same
  grid as the channels.
* **Denominator**: root clusters and robust stability of the shared denominator, by the
  SISO functions (:func:`~intervalsysid.interval.roots.family_root_clusters`,
  :func:`~intervalsysid.interval.stability.family_stability`).
* **Closed loop** with a :class:`~intervalsysid.interval.mimo.MIMOController`:
  :func:`~intervalsysid.interval.mimo_stability.mimo_closed_loop_stability`.

:func:`analyze_mimo_family` does all of it; ``analyze_family`` calls it for a MIMO family.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass, replace
from dataclasses import fields as dataclass_fields
from typing import Any, TypeVar, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray
from threadpoolctl import threadpool_limits

from intervalsysid.interval._display import Display, number, text_rows
from intervalsysid.interval._poly import polyval
from intervalsysid.interval._scaling import check_terms, frequency_scaled
from intervalsysid.interval.envelope import (
    _CHUNK as _ENV_CHUNK,
)
from intervalsysid.interval.envelope import (
    _CHUNK_VERTICES as _ENV_CHUNK_VERTICES,
)
from intervalsysid.interval.envelope import (
    _COORD_PARTS,
    Envelope,
    _check_grid,
    _required_grid,
    _times,
    _unwrapped_angle,
    _value_set_parts,
    default_frequency_grid,
    frequency_envelope,
)
from intervalsysid.interval.family import AffineFamily, AffinePolynomial, grid_hz
from intervalsysid.interval.interop import frequency_hz_of
from intervalsysid.interval.mimo import (
    AffineMatrixPolynomial,
    MIMOController,
    MIMOFamily,
    frequency_scaled_mimo,
)
from intervalsysid.interval.mimo_stability import (
    MIMOStability,
    as_mimo_controller,
    mimo_closed_loop_stability,
)
from intervalsysid.interval.roots import RootClusters, family_root_clusters, plot_root_clusters
from intervalsysid.interval.sigma import (
    MAX_EXACT_VERTICES,
    affine_sigma_max,
    entrywise_sigma_max,
    sigma_max,
)
from intervalsysid.interval.stability import StabilityResult, family_stability
from intervalsysid.interval.valueset import _segment_distance, value_set, zonotope
from intervalsysid.jsonutil import float_list, float_or_none

__all__ = [
    "ChannelEnvelope",
    "MIMOFamilyAnalysis",
    "SingularValueEnvelope",
    "analyze_mimo_family",
    "channel_envelope",
    "channel_envelopes",
    "response_inside",
    "singular_value_envelope",
    "widened",
]

_CHUNK = 4096
"""Most frequencies per value-set / singular-value evaluation."""

_F = TypeVar("_F", bound=Callable[..., Any])


def _one_blas_thread(fn: _F) -> _F:
    """Run ``fn`` with one BLAS thread.

    Its products are many and small; on two cores a multithreaded BLAS call leaves a worker
    spinning that slowed the numpy work after it about twofold (measured on the
    ``28 x 2`` families: 1.0 s against 1.7 s for a singular-value envelope), as for the
    bootstrap (``intervalsysid.identify.bootstrap``).
    """

    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        with threadpool_limits(1):
            return fn(*args, **kwargs)

    return cast(_F, wrapper)


_CHUNK_NUMBERS = 1 << 18
"""Generator values (frequencies x coordinates x entries) per chunk: 4 MB, so that the
work arrays stay small enough to be reused rather than mapped afresh (measured faster)."""


def _values(coeffs: NDArray[np.float64], x: NDArray[np.complex128]) -> NDArray[np.complex128]:
    """Values ``(R, P)`` of the polynomials ``coeffs`` ``(R, L)`` (descending) at ``x``.

    A product with the powers of ``x`` (two real matrix products): many polynomials of a
    moderate degree at once, with the rounding of Horner's rule in order of magnitude
    (``O(L eps sum_j |c_j| |x|^j)``), much faster than Horner's rule on a large stack.
    """
    n = coeffs.shape[1]
    powers = np.ones((n, x.size), dtype=complex)
    for j in range(n - 2, -1, -1):
        powers[j] = powers[j + 1] * x
    return coeffs @ powers.real + 1j * (coeffs @ powers.imag)


def _entry_basis(
    num: AffineMatrixPolynomial,
) -> tuple[NDArray[np.float64], NDArray[np.intp], NDArray[np.bool_]] | None:
    """The numerator basis as one polynomial per element, if each lives in one entry.

    Returns ``(rows, entries, used)``: ``rows[i]`` is the half width times the nonzero
    entry of the ``i``-th used basis element, ``entries[i]`` its flat index
    ``output * r + input``, ``used`` marks the basis elements that are not zero.  None when
    some element has two or more nonzero entries.
    """
    k, q, r, n = num.basis.shape
    support = np.any(num.basis != 0.0, axis=-1).reshape(k, q * r)
    counts = support.sum(axis=1)
    if np.any(counts > 1):
        return None
    used = counts == 1
    ent = np.argmax(support[used], axis=1) if np.any(used) else np.zeros(0, dtype=np.intp)
    flat = num.basis.reshape(k, q * r, n)[used]
    rows = num.half_width[used, None] * flat[np.arange(flat.shape[0]), ent]
    return rows, ent.astype(np.intp), used


@dataclass(frozen=True, eq=False, repr=False)
class SingularValueEnvelope(Display):
    """The largest singular value of ``G`` over the family, per frequency (arrays of ``F``).

    Attributes
    ----------
    frequency_hz : ndarray
    upper : ndarray
        Guaranteed upper bound of ``max_{a,b} sigma_max(G)`` (``inf`` where unbounded).
    attained : ndarray
        ``sigma_max(G)`` of the member ``member(i)``: a lower bound that is attained.
    exact : ndarray of bool
        ``upper`` is the maximum (vertex enumeration, or the bounds met).
    unbounded : ndarray of bool
        0 in the denominator's value set: a member has a pole on the boundary there.
    center : ndarray
        ``sigma_max`` of the box-centre member.
    numerator_upper, numerator_attained, denominator_min : ndarray
        ``max_a sigma_max(N)`` (bound and attained) and ``min_b |d|`` (in the family's units).
    numerator_coords, denominator_coords : ndarray
        ``(F, kN)`` and ``(F, kD)``: the attaining members.
    bound_frobenius : float or None
        ``sqrt(sum_ij |Delta G_ij|^2)`` of the family's nonparametric bound: ``upper`` plus it
        bounds ``sigma_max(G + Delta)`` for every ``|Delta_ij| <= |Delta G_ij|``.
    """

    frequency_hz: NDArray[np.float64]
    upper: NDArray[np.float64]
    attained: NDArray[np.float64]
    exact: NDArray[np.bool_]
    unbounded: NDArray[np.bool_]
    center: NDArray[np.float64]
    numerator_upper: NDArray[np.float64]
    numerator_attained: NDArray[np.float64]
    denominator_min: NDArray[np.float64]
    numerator_coords: NDArray[np.float64]
    denominator_coords: NDArray[np.float64]
    bound_frobenius: float | None = None

    def member(self, index: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Coordinates ``(a, b)`` of the member attaining ``attained[index]``."""
        return self.numerator_coords[index], self.denominator_coords[index]

    @property
    def unbounded_frequency_hz(self) -> NDArray[np.float64]:
        """Frequencies where the envelope is unbounded."""
        return self.frequency_hz[self.unbounded]

    @property
    def omega(self) -> NDArray[np.float64]:
        """The grid in rad/s, ``2 pi frequency_hz`` (python-control's unit)."""
        return 2 * np.pi * self.frequency_hz

    def _display_rows(self) -> list[tuple[str, str]]:
        f = self.frequency_hz
        up = self.upper[~self.unbounded]
        return [
            ("grid", f"{f.size} frequencies, {number(f.min())} to {number(f.max())} Hz"),
            ("max sigma_max(G) at most", number(float(np.max(up))) if up.size else "unbounded"),
            ("upper/attained gap", f"{100 * self.relative_gap:.2g} %"),
            ("exact at", f"{int(np.sum(self.exact))} frequencies"),
            ("unbounded at", f"{int(np.sum(self.unbounded))} frequencies"),
        ]

    def summary(self) -> str:
        """A few lines: the grid, the largest upper bound, the gap to the attained value.

        Examples
        --------
        >>> from intervalsysid.interval.mimo_examples import mimo_example
        >>> print(singular_value_envelope(mimo_example(), [1.0]).summary().splitlines()[0])
        grid: 1 frequencies, 1 to 1 Hz
        """
        return text_rows(self._display_rows())

    def __repr__(self) -> str:
        f = self.frequency_hz
        return (
            f"<SingularValueEnvelope: {f.size} frequencies, {number(f.min())} to "
            f"{number(f.max())} Hz, gap {100 * self.relative_gap:.2g} %>"
        )

    @property
    def relative_gap(self) -> float:
        """Largest ``upper / attained - 1`` over the bounded frequencies (0 when exact)."""
        ok = ~self.unbounded & (self.attained > 0) & np.isfinite(self.attained)
        if not np.any(ok):
            return 0.0
        return float(np.max(self.upper[ok] / self.attained[ok] - 1.0))

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: ``upper`` / ``attained`` null where unbounded."""
        return {
            "frequency_hz": float_list(self.frequency_hz),
            "upper": float_list(self.upper),
            "attained": float_list(self.attained),
            "exact": [bool(e) for e in self.exact],
            "center": float_list(self.center),
            "unbounded_frequency_hz": float_list(self.unbounded_frequency_hz),
            "relative_gap": float_or_none(self.relative_gap),
            "bound_frobenius": None
            if self.bound_frobenius is None
            else float_or_none(self.bound_frobenius),
        }


@_one_blas_thread
def singular_value_envelope(
    family: MIMOFamily,
    frequency_hz: ArrayLike | None = None,
    *,
    omega: ArrayLike | None = None,
    max_vertices: int = MAX_EXACT_VERTICES,
    seed: int = 0,
    structured: bool = True,
) -> SingularValueEnvelope:
    """Bounds of ``max sigma_max(G)`` over the family at each frequency, and attaining members.

    ``max_{a,b} sigma_max(N(a)) / |d(b)| = max_a sigma_max(N(a)) / min_b |d(b)|`` (independent
    boxes).  The denominator part is exact (zonotope distance).  The numerator part is exact
    by enumerating the ``2**kN`` vertices when that is at most ``max_vertices``
    (``sigma_max`` is convex in ``a``); otherwise ``upper`` is a guaranteed bound (the least of
    the triangle-inequality, entrywise and partial-enumeration bounds; for a numerator whose
    basis elements each live in one channel, the entrywise Gram bound of
    :func:`~intervalsysid.interval.sigma.entrywise_sigma_max`) and ``attained`` the value at
    a vertex found by sign-ascent iterations: the true maximum lies between them
    (``docs/interval.md`` gives the gap measured on an example: a few per cent).
    ``structured=False`` forces the general path (for comparison: same guarantees, slower
    on entry-sparse numerators: its generators are dense ``q x r`` matrices).  The grid is
    ``frequency_hz`` (Hz) or ``omega`` (rad/s).

    Examples
    --------
    >>> from intervalsysid.interval.mimo_examples import mimo_example
    >>> sv = singular_value_envelope(mimo_example(), [0.0, 1.0, 5.0])
    >>> bool(np.all(sv.exact)), bool(np.all(sv.upper >= sv.center))
    (True, True)
    >>> a, b = sv.member(0)
    >>> g = mimo_example().frequency_response(a, b, [0.0])[0]
    >>> bool(np.isclose(np.linalg.norm(g, 2), sv.attained[0], rtol=1e-12))
    True
    """
    entry = family.entry(0, 0)
    f = _check_grid(_required_grid(frequency_hz, omega, "singular_value_envelope"), entry)
    fam, w0 = frequency_scaled_mimo(family)
    x = family.points(f) / w0
    q, r = family.shape
    num = fam.numerator
    polys = [num.entry(i, j) for i in range(q) for j in range(r)] + [fam.denominator]
    check_terms(
        polys,
        float(np.max(np.abs(x))),
        "singular-value envelope",
        fam.domain,
        w0,
        f" ({float(np.max(f)):.3g} Hz, the top of the frequency grid)",
    )
    kn, kd = family.n_params
    n_upper = np.empty(f.size)
    n_att = np.empty(f.size)
    exact = np.empty(f.size, dtype=bool)
    coords_a = np.empty((f.size, kn))
    d_min = np.empty(f.size)
    d_in = np.empty(f.size, dtype=bool)
    coords_b = np.empty((f.size, kd))
    center = np.empty(f.size)
    sparse = _entry_basis(num) if structured else None
    if sparse is None:
        width = max(kn, 1) * q * r
    else:
        width = max(int(np.bincount(sparse[1], minlength=q * r).max(initial=1)), 1) * q * r
    # Frequencies per chunk: the generators of a chunk stay near _CHUNK_NUMBERS numbers.
    chunk = int(np.clip(_CHUNK_NUMBERS // width, 64, _CHUNK))
    center_coeffs = num.coefficients(num.center).reshape(q * r, -1)
    gen_coeffs = (
        (num.half_width[:, None, None, None] * num.basis).reshape(kn * q * r, num.degree + 1)
        if sparse is None
        else sparse[0]
    )
    for s in range(0, f.size, chunk):
        xs = x[s : s + chunk]
        c = _values(center_coeffs, xs).T.reshape(xs.size, q, r)
        if sparse is None:
            g = _values(gen_coeffs, xs).T.reshape(xs.size, kn, q, r)
            b = affine_sigma_max(c, g, max_vertices=max_vertices, seed=seed, structured=structured)
        else:
            vals = _values(gen_coeffs, xs).T
            b = entrywise_sigma_max(c, vals, sparse[1], max_vertices=max_vertices, seed=seed)
        vertex = np.ones((xs.size, kn))  # basis elements that are zero: any vertex
        vertex[:, slice(None) if sparse is None else sparse[2]] = b.vertex
        n_upper[s : s + chunk] = b.upper
        n_att[s : s + chunk] = b.attained
        exact[s : s + chunk] = b.exact
        coords_a[s : s + chunk] = num.center + vertex * num.half_width
        vd = value_set(fam.denominator, xs)
        d_min[s : s + chunk] = vd.distance
        d_in[s : s + chunk] = vd.contains_origin
        coords_b[s : s + chunk] = vd.argmin_coords
        with np.errstate(divide="ignore", invalid="ignore"):
            center[s : s + chunk] = sigma_max(c) / np.abs(vd.center)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        upper = np.where(d_in, np.inf, n_upper / d_min)
        attained = np.where(d_in & (n_att > 0), np.inf, n_att / d_min)
        unit = float(np.power(np.float64(w0), family.denominator.degree))
    bound = family.bound_matrix
    return SingularValueEnvelope(
        frequency_hz=f,
        upper=upper,
        attained=attained,
        exact=exact,
        unbounded=d_in,
        center=center,
        numerator_upper=n_upper * unit,
        numerator_attained=n_att * unit,
        denominator_min=d_min * unit,
        numerator_coords=coords_a,
        denominator_coords=coords_b,
        bound_frobenius=None if bound is None else float(np.sqrt(np.sum(bound**2))),
    )


@dataclass(frozen=True, eq=False, repr=False)
class ChannelEnvelope(Envelope):
    """The :class:`~intervalsysid.interval.envelope.Envelope` of one channel of a MIMO family.

    Computed on the channel's own coordinates (``reduced``: the entry family without the
    numerator basis polynomials that are zero in this channel; a structure-1 family of a
    ``28 x 2`` model carries 1176 coordinates, 21 per channel), which changes no value set.
    ``family`` is the full entry (``MIMOFamily.entry``): the attaining members
    (:attr:`upper_coords`, :attr:`lower_coords`, :meth:`member`) are in its coordinates, the
    dropped ones at their box centre.
    """

    reduced: AffineFamily | None = None
    kept: NDArray[np.bool_] | None = None

    def _full(self, coords: NDArray[np.float64]) -> NDArray[np.float64]:
        if self.kept is None:
            return coords
        out = np.broadcast_to(
            self.family.numerator.center, (*coords.shape[:-1], self.kept.size)
        ).copy()
        out[..., self.kept] = coords
        return out

    def _parts(self, f: NDArray[np.float64]) -> dict[str, NDArray[Any]]:
        fam = self.family if self.reduced is None else self.reduced
        return _value_set_parts(fam, f, _COORD_PARTS)[0]

    @property
    def upper_coords(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``(A, B)``: the members attaining the upper envelope, one row per frequency."""
        got = self._parts(self.frequency_hz)
        return self._full(got["n_argmax"]), got["d_argmin"]

    @property
    def lower_coords(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``(A, B)``: the members attaining the lower envelope, one row per frequency."""
        got = self._parts(self.frequency_hz)
        return self._full(got["n_argmin"]), got["d_argmax"]

    def member(
        self, index: int, which: str = "upper"
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Coordinates ``(a, b)`` of the member attaining the ``"upper"``/``"lower"`` envelope."""
        got = self._parts(self.frequency_hz[[index]])
        if which == "upper":
            return self._full(got["n_argmax"])[0], got["d_argmin"][0]
        return self._full(got["n_argmin"])[0], got["d_argmax"][0]


def _channel_family(
    family: MIMOFamily, i: int, j: int
) -> tuple[AffineFamily, AffineFamily | None, NDArray[np.bool_] | None]:
    """``(entry, reduced entry or None, kept basis elements or None)`` of channel ``(i, j)``."""
    full = family.entry(i, j)
    num = full.numerator
    kept = np.any(num.basis != 0.0, axis=1)
    if np.all(kept):
        return full, None, None
    reduced = replace(
        full,
        numerator=AffinePolynomial(num.nominal, num.basis[kept], num.lower[kept], num.upper[kept]),
    )
    return full, reduced, kept


def channel_envelope(
    family: MIMOFamily,
    output: int | str,
    input: int | str,
    frequency_hz: ArrayLike | None = None,
    *,
    omega: ArrayLike | None = None,
) -> ChannelEnvelope:
    """Exact envelope of one channel: :func:`frequency_envelope` of ``family.entry(i, j)``.

    The basis polynomials that are zero in the channel are dropped first (they change no
    value set); the result is a :class:`ChannelEnvelope` whose members are in the full
    family's coordinates.  The grid is ``frequency_hz`` (Hz) or ``omega`` (rad/s).

    Examples
    --------
    >>> from intervalsysid.interval.mimo_examples import mimo_example
    >>> env = channel_envelope(mimo_example(), "y2", "u1", [0.0, 1.0])
    >>> a, b = env.member(1)
    >>> len(a) == mimo_example().n_params[0]
    True
    """
    i = family._index(output, family.outputs, "output")
    j = family._index(input, family.inputs, "input")
    full, reduced, kept = _channel_family(family, i, j)
    grid = _required_grid(frequency_hz, omega, "channel_envelope")
    env = frequency_envelope(full if reduced is None else reduced, grid)
    return _as_channel(env, full, reduced, kept)


def _as_channel(
    env: Envelope,
    full: AffineFamily,
    reduced: AffineFamily | None,
    kept: NDArray[np.bool_] | None,
) -> ChannelEnvelope:
    fields = {f.name: getattr(env, f.name) for f in dataclass_fields(Envelope)}
    fields["family"] = full
    return ChannelEnvelope(**fields, reduced=reduced, kept=kept)


@_one_blas_thread
def channel_envelopes(
    family: MIMOFamily, frequency_hz: ArrayLike | None = None, *, omega: ArrayLike | None = None
) -> tuple[tuple[ChannelEnvelope, ...], ...]:
    """Exact envelopes of every channel: ``[outputs][inputs]`` of :class:`ChannelEnvelope`.

    The same numbers as :func:`channel_envelope` (:func:`frequency_envelope` of each
    channel's own family, bit for bit: tested), computed together: the shared
    denominator's value sets once, and of the numerators' only what an envelope keeps.
    The grid is ``frequency_hz`` (Hz) or ``omega`` (rad/s).

    Examples
    --------
    >>> from intervalsysid.interval.mimo_examples import mimo_example
    >>> env = channel_envelopes(mimo_example(), [0.0, 1.0])
    >>> len(env), len(env[0]), env[1][0].magnitude_upper.shape
    (3, 2, (2,))
    """
    q, r = family.shape
    f = _check_grid(_required_grid(frequency_hz, omega, "channel_envelopes"), family.entry(0, 0))
    parts = [_channel_family(family, i, j) for i in range(q) for j in range(r)]
    own = [full if reduced is None else reduced for full, reduced, _ in parts]
    scaled = [frequency_scaled(e) for e in own]
    x = family.points(f) / scaled[0][1]
    top = float(np.max(np.abs(x)))
    for fam, w0 in scaled:  # what frequency_envelope checks, with its messages
        check_terms(
            [fam.numerator, fam.denominator],
            top,
            "envelope",
            fam.domain,
            w0,
            f" ({float(np.max(f)):.3g} Hz, the top of the frequency grid)",
            "give a grid of lower frequencies, analyse the discrete family, or lower the order"
            if fam.domain == "s"
            else None,
        )
    den = _den_parts(scaled[0][0].denominator, x)
    envs = []
    for (full, reduced, kept), (fam, w0) in zip(parts, scaled, strict=True):
        n_max, n_dist, n_center, n_lo, n_hi = _numerator_parts(fam.numerator, x)
        env = _assemble(f, fam, w0, n_max, n_dist, n_center, n_lo, n_hi, den)
        envs.append(_as_channel(env, full, reduced, kept))
    return tuple(tuple(envs[i * r : (i + 1) * r]) for i in range(q))


def _den_parts(poly: AffinePolynomial, x: NDArray[np.complex128]) -> dict[str, NDArray[Any]]:
    """The denominator fields an envelope takes from its value sets, along the grid."""
    keys = ("max_modulus", "distance", "center", "arg_offset_lower", "arg_offset_upper")
    chunk = int(np.clip(_ENV_CHUNK_VERTICES // max(poly.n_params, 1), 64, _ENV_CHUNK))
    got: dict[str, list[NDArray[Any]]] = {k: [] for k in (*keys, "contains_origin")}
    for s in range(0, x.size, chunk):
        vs = value_set(poly, x[s : s + chunk])
        for key in got:
            got[key].append(getattr(vs, key))
    return {k: np.concatenate(v) for k, v in got.items()}


def _numerator_parts(poly: AffinePolynomial, x: NDArray[np.complex128]) -> tuple[NDArray[Any], ...]:
    """``(max_modulus, distance, center, arg_offset_lower, arg_offset_upper)`` along the grid.

    The arithmetic of :func:`~intervalsysid.interval.valueset.value_set` (so the same
    numbers, bit for bit: tested), without the attaining coordinates an envelope does not
    keep.  (One polynomial at a time: batching the channels gave no speed and different
    roundings.)
    """
    k = poly.n_params
    rows = np.vstack(
        [(poly.nominal + poly.center @ poly.basis)[None, :], poly.half_width[:, None] * poly.basis]
    )
    chunk = int(np.clip(_ENV_CHUNK_VERTICES // max(k, 1), 64, _ENV_CHUNK))
    acc: list[list[NDArray[Any]]] = [[] for _ in range(5)]
    for s in range(0, x.size, chunk):
        vals = polyval(rows, x[s : s + chunk])
        c, g = vals[0], vals[1:].T
        v, edges, _, _ = zonotope(c, g)
        dist, _, _, inside = _segment_distance(v, edges)
        mod = np.abs(v)
        m_max = np.argmax(mod, axis=1)
        max_mod = np.take_along_axis(mod, m_max[:, None], axis=1)[:, 0]
        with np.errstate(invalid="ignore", divide="ignore"):
            unit = np.where(c != 0, np.conj(c) / np.abs(c), np.nan)
            rel = np.angle(v * unit[:, None]) if v.shape[1] else np.zeros_like(v.real)
        lo = np.where(inside, np.nan, np.min(rel, axis=1))
        hi = np.where(inside, np.nan, np.max(rel, axis=1))
        for a, val in zip(acc, (max_mod, np.where(inside, 0.0, dist), c, lo, hi), strict=True):
            a.append(val)
    return tuple(np.concatenate(a) for a in acc)


def _assemble(
    f: NDArray[np.float64],
    fam: AffineFamily,
    w0: float,
    n_max: NDArray[np.float64],
    n_dist: NDArray[np.float64],
    n_center: NDArray[np.complex128],
    n_lo: NDArray[np.float64],
    n_hi: NDArray[np.float64],
    den: dict[str, NDArray[Any]],
) -> Envelope:
    """The :class:`Envelope` from the value sets' fields, as :func:`frequency_envelope` does."""
    unbounded = den["contains_origin"]
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        upper = np.where(unbounded, np.inf, n_max / den["distance"])
        lower = n_dist / den["max_modulus"]
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        center = n_center / den["center"]
        unit = float(np.power(np.float64(w0), fam.denominator.degree))
    ref = _unwrapped_angle(center)
    lo = ref + n_lo - den["arg_offset_upper"]
    hi = ref + n_hi - den["arg_offset_lower"]
    return Envelope(
        frequency_hz=f,
        magnitude_lower=lower,
        magnitude_upper=upper,
        phase_lower_deg=np.degrees(lo),
        phase_upper_deg=np.degrees(hi),
        unbounded=unbounded,
        center_response=center,
        numerator_max=_times(n_max, unit),
        numerator_min=_times(n_dist, unit),
        denominator_max=_times(den["max_modulus"], unit),
        denominator_min=_times(den["distance"], unit),
        family=fam,
    )


@dataclass(frozen=True, eq=False, repr=False)
class MIMOFamilyAnalysis(Display):
    """Everything :func:`analyze_mimo_family` computes for one MIMO family.

    Attributes
    ----------
    family : MIMOFamily
    controller : MIMOController or None
    envelopes : tuple of tuple of Envelope
        ``[outputs][inputs]``, exact.
    singular_values : SingularValueEnvelope
    root_clusters : RootClusters
        Of the shared denominator (the poles of every entry).
    stability : StabilityResult
        Robust stability of the shared denominator (open loop).
    closed_loop : MIMOStability or None
        With a controller: the closed-loop verdict.

    Examples
    --------
    >>> from intervalsysid.interval.mimo_examples import mimo_example
    >>> res = analyze_mimo_family(mimo_example(), frequency_hz=[0.1, 1.0])
    >>> sorted(res.to_dict())  # doctest: +NORMALIZE_WHITESPACE
    ['channels', 'closed_loop', 'frequency_hz', 'inputs', 'outputs', 'root_clusters',
     'singular_values', 'stability']
    """

    family: MIMOFamily
    controller: MIMOController | None
    envelopes: tuple[tuple[Envelope, ...], ...]
    singular_values: SingularValueEnvelope
    root_clusters: RootClusters
    stability: StabilityResult
    closed_loop: MIMOStability | None

    figure_names = ("envelope", "singular_values", "root_clusters")
    """The figures :meth:`figures` draws (file stems)."""

    def summary(self) -> str:
        """The verdicts, the singular-value envelope's reach and the clusters, in a few lines."""
        st = self.stability
        q, r = self.family.shape
        den = "robustly stable" if st.robustly_stable else "NOT robustly stable"
        sv = self.singular_values
        top = float(np.max(np.where(sv.unbounded, np.nan, sv.upper), initial=0.0))
        lines = [
            f"{q} x {r} family: shared denominator {den} ({st.method}), margin {st.margin:.4g}",
            f"largest singular value at most {top:.4g} on {sv.frequency_hz.size} frequencies "
            f"(unbounded at {int(sv.unbounded.sum())}; upper/attained gap "
            f"{100 * sv.relative_gap:.2g} %); {len(self.root_clusters.to_list())} root clusters",
        ]
        if self.closed_loop is not None:
            lines.append(self.closed_loop.summary())
        return "\n".join(lines)

    def __repr__(self) -> str:
        return f"<MIMOFamilyAnalysis: {self.summary().splitlines()[0]}>"

    def _display_rows(self) -> list[tuple[str, str]]:
        st = self.stability
        rows = [
            ("family", self.family.summary()),
            (
                "shared denominator",
                "robustly stable" if st.robustly_stable else "NOT robustly stable",
            ),
            ("method", st.method),
            ("stability margin", number(st.margin)),
            *self.singular_values._display_rows(),
            ("root clusters", str(len(self.root_clusters.clusters))),
        ]
        if self.closed_loop is not None:
            rows.append(("closed loop", self.closed_loop.summary()))
        return rows

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary (the MIMO ``analysis.json`` layout, ``docs/interval.md``)."""
        channels = []
        for i, out in enumerate(self.family.outputs):
            for j, inp in enumerate(self.family.inputs):
                env = self.envelopes[i][j].to_dict()
                env.pop("frequency_hz")
                channels.append({"output": out, "input": inp, **env})
        return {
            "inputs": list(self.family.inputs),
            "outputs": list(self.family.outputs),
            "frequency_hz": float_list(self.singular_values.frequency_hz),
            "channels": channels,
            "singular_values": self.singular_values.to_dict(),
            "root_clusters": self.root_clusters.to_list(),
            "stability": self.stability.to_dict(),
            "closed_loop": None if self.closed_loop is None else self.closed_loop.to_dict(),
        }

    def plot_envelope(self, **kwargs: Any) -> Any:
        """Grid of the channels' envelopes (:func:`~.mimo_plot.plot_channel_envelopes`).

        Takes its keywords: ``axes=`` (a ``q x r`` array, e.g. a python-control
        ``bode_plot``'s magnitude rows, with ``frequency_unit="rad/s"``) returns the artists.
        """
        from intervalsysid.interval.mimo_plot import plot_channel_envelopes

        kwargs.setdefault("bound", self.family.bound_matrix)
        return plot_channel_envelopes(
            self.envelopes, self.family.outputs, self.family.inputs, **kwargs
        )

    def plot_singular_values(self, **kwargs: Any) -> Any:
        """The singular-value envelope (:func:`~.mimo_plot.plot_singular_value_envelope`).

        Takes its keywords: ``ax=`` draws into a given Axes and returns the artists.
        """
        from intervalsysid.interval.mimo_plot import plot_singular_value_envelope

        return plot_singular_value_envelope(self.singular_values, **kwargs)

    def plot_root_clusters(self, **kwargs: Any) -> Any:
        """Root clusters of the shared denominator (:func:`~.roots.plot_root_clusters`)."""
        return plot_root_clusters(self.root_clusters, **kwargs)

    def figures(self, title: str | None = None) -> dict[str, Any]:
        """``{stem: Figure}`` for :attr:`figure_names` (what ``analyze`` writes)."""
        return {
            "envelope": self.plot_envelope(title=title),
            "singular_values": self.plot_singular_values(title=title),
            "root_clusters": self.plot_root_clusters(),
        }


@_one_blas_thread
def analyze_mimo_family(
    family: MIMOFamily,
    controller: Any = None,
    frequency_hz: ArrayLike | None = None,
    *,
    omega: ArrayLike | None = None,
) -> MIMOFamilyAnalysis:
    """Analyse a MIMO interval family (and its closed loop with a controller).

    Parameters
    ----------
    family : MIMOFamily
    controller : MIMOController, optional
        ``r x q``, same domain and ``dt`` (a SISO Controller for a ``1 x 1`` family), or a
        python-control ``TransferFunction`` / ``StateSpace`` with ``r`` outputs and ``q``
        inputs (:func:`~intervalsysid.interval.interop.controller_from_control`).
    frequency_hz : array_like, optional
        Default: :func:`~intervalsysid.interval.envelope.default_frequency_grid` of the
        shared denominator.
    omega : array_like, optional
        The grid in rad/s instead; not both.

    Examples
    --------
    >>> from intervalsysid.interval.mimo_examples import mimo_example, mimo_example_controller
    >>> res = analyze_mimo_family(mimo_example(), mimo_example_controller(), [0.1, 1.0])
    >>> res.closed_loop.verdict, res.stability.robustly_stable
    ('robustly stable (proved)', True)
    """
    ctrl = None if controller is None else as_mimo_controller(family, controller)
    entry = family.entry(0, 0)
    given = frequency_hz_of(frequency_hz, omega, "analyze_mimo_family")
    grid = default_frequency_grid(entry) if given is None else given
    envelopes = channel_envelopes(family, grid)
    sv = singular_value_envelope(family, grid)
    clusters = family_root_clusters(entry)  # the shared denominator's (entry's numerator unused)
    stability = family_stability(entry)
    closed = None if ctrl is None else mimo_closed_loop_stability(family, ctrl)
    return MIMOFamilyAnalysis(family, ctrl, envelopes, sv, clusters, stability, closed)


def widened(envelope: Any, bound: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """An envelope of ``|G|`` widened by a constant bound ``|Delta G| <= bound``.

    ``[max(min |G| - bound, 0), max |G| + bound]``, the upper ``inf`` where the family is
    unbounded.

    Examples
    --------
    >>> from intervalsysid.interval.mimo_examples import mimo_example
    >>> env = channel_envelopes(mimo_example(), [1.0])[0][0]
    >>> lo, hi = widened(env, 0.1)
    >>> bool(hi[0] - lo[0] >= env.magnitude_upper[0] - env.magnitude_lower[0])
    True
    """
    upper = np.where(envelope.unbounded, np.inf, envelope.magnitude_upper) + bound
    lower = np.maximum(envelope.magnitude_lower - bound, 0.0)
    return lower, upper


def response_inside(
    family: MIMOFamily,
    frequency_hz: ArrayLike | None,
    response: ArrayLike,
    bound: ArrayLike | None = None,
    envelopes: Any = None,
    *,
    omega: ArrayLike | None = None,
) -> tuple[NDArray[np.bool_], NDArray[np.float64], NDArray[np.float64]]:
    """Where ``|response|`` lies in each channel's envelope widened by its bound.

    Parameters
    ----------
    family : MIMOFamily
    frequency_hz : array_like, shape (F,)
    response : array_like of complex, shape (F, q, r)
        E.g. a measured spectrum or the true system's frequency response.
    bound : array_like, optional
        ``(q, r)`` (or one number); default the family's own (0 without one).
    envelopes : optional
        :func:`channel_envelopes` of the family on the same grid, if already computed.
    omega : array_like, optional
        The grid in rad/s instead (``frequency_hz`` None).

    Returns
    -------
    inside : ndarray of bool, shape (F, q, r)
        With a relative tolerance of 1e-12 at both edges.
    lower, upper : ndarray, shape (F, q, r)
        The widened envelopes.

    Examples
    --------
    >>> import numpy as np
    >>> from intervalsysid.interval.mimo_examples import mimo_example
    >>> fam = mimo_example()
    >>> a, b = fam.center()
    >>> g = fam.frequency_response(a, b, [0.5, 1.0])
    >>> bool(response_inside(fam, [0.5, 1.0], g)[0].all())
    True
    """
    q, r = family.shape
    f = np.atleast_1d(grid_hz(frequency_hz, omega, "response_inside"))
    if bound is None:
        bound = family.bound_matrix if family.bound_matrix is not None else 0.0
    b = np.broadcast_to(np.asarray(bound, dtype=float), (q, r))
    envs = channel_envelopes(family, f) if envelopes is None else envelopes
    lower = np.empty((f.size, q, r))
    upper = np.empty((f.size, q, r))
    for i in range(q):
        for j in range(r):
            lower[:, i, j], upper[:, i, j] = widened(envs[i][j], float(b[i, j]))
    mag = np.abs(np.asarray(response))
    inside = (mag >= lower * (1 - 1e-12)) & (mag <= upper * (1 + 1e-12))
    return inside, lower, upper
