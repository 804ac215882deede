"""Magnitude and phase envelopes of an interval family's frequency response.

At each frequency the numerator and denominator value sets are independent zonotopes
(:mod:`~intervalsysid.interval.valueset`), so, exactly (docs/method.md, section 9; Fig. 7 of
the paper):

* ``max |G| = max |N| / min |D|`` and ``min |G| = min |N| / max |D|``;
* where ``0`` is in the denominator's value set some member has a pole on the boundary at
  that frequency: the upper envelope is unbounded there (``inf``; ``null`` in JSON) and the
  phase is undefined;
* the phase of ``G`` ranges over ``arg N - arg D`` with both ranges exact (each value set is
  convex and, when it excludes 0, lies in a half plane; the ranges of independent sets add),
  unless a value set contains 0 (then every phase occurs: NaN / ``null``).

Each envelope value is attained: ``upper_coords`` / ``lower_coords`` give the box point
``(a, b)`` of a member with exactly that magnitude (a vertex for ``max |N|`` and
``max |D|``, a point on a box edge for ``min |N|`` and ``min |D|``).

Continuous families are evaluated in ``s / w0`` (:mod:`._scaling`): ``N`` and ``D`` share
the divisor ``w0^n``, so the quotients, the phases and the attaining members are unchanged.
A grid whose terms ``|c_k| |s|^k`` exceed the numerical limit even then raises InputError.

:func:`edge_enumeration_envelope` is the naive reading of the edge theorem (every edge of
the joint box), kept as a reference for tests and the benchmark.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from intervalsysid.errors import InputError
from intervalsysid.interval._display import (
    Display,
    frequency_factor,
    given_axes,
    number,
    text_rows,
)
from intervalsysid.interval._poly import polyval
from intervalsysid.interval._scaling import check_terms, frequency_scaled, scaled_roots
from intervalsysid.interval.family import AffineFamily
from intervalsysid.interval.interop import frequency_hz_of, frequency_response_data
from intervalsysid.interval.poles import continuous_pole
from intervalsysid.interval.valueset import value_set
from intervalsysid.jsonutil import float_list

__all__ = [
    "Envelope",
    "default_frequency_grid",
    "edge_enumeration_envelope",
    "frequency_envelope",
    "plot_envelope",
    "unbounded_lines",
]


@dataclass(frozen=True, eq=False, repr=False)
class Envelope(Display):
    """Envelopes of ``|G|`` and ``arg G`` on a frequency grid (arrays of length ``F``).

    An envelope is not one response: at each frequency its bounds are attained by
    different members.  :meth:`to_frd` exports the box-centre member's response, or the
    upper or the lower magnitude as a curve, as a ``control.FrequencyResponseData``.

    Attributes
    ----------
    frequency_hz : ndarray
        The grid in Hz (:attr:`omega`: in rad/s).
    magnitude_lower, magnitude_upper : ndarray
        ``magnitude_upper`` is ``inf`` where ``unbounded``.
    phase_lower_deg, phase_upper_deg : ndarray
        Around the unwrapped phase of the box-centre member; NaN where undefined.
    unbounded : ndarray of bool
        0 in the denominator value set: a member has a pole on the boundary there.
    center_response : ndarray of complex
        Frequency response of the box-centre member.
    numerator_max, numerator_min, denominator_max, denominator_min : ndarray
        Extreme moduli of the two value sets.
    upper_coords, lower_coords : tuple of ndarray
        ``(A, B)`` with shapes ``(F, kN)`` and ``(F, kD)``: the member attaining each envelope.
        Recomputed from the family when asked for (they are most of an envelope's memory,
        five times its other arrays on a 6 + 6 parameter family); :meth:`member` recomputes
        one frequency only.
    """

    frequency_hz: NDArray[np.float64]
    magnitude_lower: NDArray[np.float64]
    magnitude_upper: NDArray[np.float64]
    phase_lower_deg: NDArray[np.float64]
    phase_upper_deg: NDArray[np.float64]
    unbounded: NDArray[np.bool_]
    center_response: NDArray[np.complex128]
    numerator_max: NDArray[np.float64]
    numerator_min: NDArray[np.float64]
    denominator_max: NDArray[np.float64]
    denominator_min: NDArray[np.float64]
    family: AffineFamily

    @property
    def upper_coords(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``(A, B)``: the members attaining the upper envelope, one row per frequency."""
        got = _value_set_parts(self.family, self.frequency_hz, _COORD_PARTS)[0]
        return got["n_argmax"], got["d_argmin"]

    @property
    def lower_coords(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``(A, B)``: the members attaining the lower envelope, one row per frequency."""
        got = _value_set_parts(self.family, self.frequency_hz, _COORD_PARTS)[0]
        return got["n_argmin"], got["d_argmax"]

    def member(
        self, index: int, which: str = "upper"
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Coordinates ``(a, b)`` of the member attaining the ``"upper"``/``"lower"`` envelope."""
        f = self.frequency_hz[[index]]
        got = _value_set_parts(self.family, f, _COORD_PARTS)[0]
        if which == "upper":
            return got["n_argmax"][0], got["d_argmin"][0]
        return got["n_argmin"][0], got["d_argmax"][0]

    @property
    def unbounded_frequency_hz(self) -> NDArray[np.float64]:
        """Frequencies where the upper envelope is unbounded."""
        return self.frequency_hz[self.unbounded]

    @property
    def omega(self) -> NDArray[np.float64]:
        """The grid in rad/s, ``2 pi frequency_hz`` (python-control's unit)."""
        return 2 * np.pi * self.frequency_hz

    # ------------------------------------------------------------------ display
    def _display_rows(self) -> list[tuple[str, str]]:
        f = self.frequency_hz
        up = np.where(self.unbounded, np.nan, self.magnitude_upper)
        finite = np.isfinite(up)
        rows = [
            ("family", self.family.summary()),
            ("grid", f"{f.size} frequencies, {number(f.min())} to {number(f.max())} Hz"),
            (
                "|G|",
                f"{number(float(np.min(self.magnitude_lower)))} to "
                + (number(float(np.max(up[finite]))) if finite.any() else "unbounded"),
            ),
        ]
        if finite.any():
            k = int(np.argmax(np.where(finite, up, -np.inf)))
            rows.append(("peak of max |G|", f"{number(up[k])} at {number(f[k])} Hz"))
        rows.append(("unbounded at", f"{int(self.unbounded.sum())} frequencies"))
        return rows

    def summary(self) -> str:
        """A few lines: the family, the grid, the range of ``|G|``, where it is unbounded.

        Examples
        --------
        >>> from intervalsysid.interval.examples import minimast_standin
        >>> env = frequency_envelope(minimast_standin(), [1.0, 2.0])
        >>> print(env.summary().splitlines()[1])
        grid: 2 frequencies, 1 to 2 Hz
        """
        return text_rows(self._display_rows())

    def __repr__(self) -> str:
        f = self.frequency_hz
        name = "" if self.family.name is None else f" of {self.family.name!r}"
        return (
            f"<{type(self).__name__}{name}: {f.size} frequencies, {number(f.min())} to "
            f"{number(f.max())} Hz, unbounded at {int(self.unbounded.sum())}>"
        )

    # ------------------------------------------------------------------ python-control
    def to_frd(self, which: str = "center") -> Any:
        """One curve of the envelope as a ``control.FrequencyResponseData`` (omega in rad/s).

        Parameters
        ----------
        which : {"center", "upper", "lower"}
            ``"center"``: the frequency response of the box-centre member (a member of the
            family: magnitude and phase).  ``"upper"`` / ``"lower"``: the magnitude bounds
            ``max |G|`` / ``min |G|`` as real, positive data (phase 0): curves to draw or to
            compare magnitudes with, not the response of any one system (each frequency's
            bound is attained by another member); ``inf`` where the family is unbounded.

        Returns
        -------
        control.FrequencyResponseData
            Discrete with the family's ``dt`` for ``"z"``, continuous for ``"s"``.

        Examples
        --------
        >>> from intervalsysid.interval.examples import minimast_standin
        >>> env = frequency_envelope(minimast_standin(), [1.0, 2.0])
        >>> upper = env.to_frd("upper")
        >>> bool(np.allclose(upper.magnitude, env.magnitude_upper)), upper.dt
        (True, 0.02)
        >>> bool(np.allclose(env.to_frd().omega, 2 * np.pi * env.frequency_hz))
        True
        """
        curves = {
            "center": self.center_response,
            "upper": np.where(self.unbounded, np.inf, self.magnitude_upper),
            "lower": self.magnitude_lower,
        }
        if which not in curves:
            raise InputError(
                f"which = {which!r} is not a curve of the envelope: use 'center', 'upper' or "
                "'lower'"
            )
        label = {"center": "box-centre member", "upper": "max |G|", "lower": "min |G|"}[which]
        name = label if self.family.name is None else f"{self.family.name}: {label}"
        return frequency_response_data(
            curves[which].astype(complex),
            self.frequency_hz,
            self.family.dt if self.family.domain == "z" else None,
            name=name,
        )

    def to_dict(self) -> dict[str, Any]:
        """The ``envelope`` entry of ``analysis.json`` (null where unbounded / undefined)."""
        return {
            "frequency_hz": float_list(self.frequency_hz),
            "magnitude_lower": float_list(self.magnitude_lower),
            "magnitude_upper": float_list(self.magnitude_upper),
            "phase_lower_deg": float_list(self.phase_lower_deg),
            "phase_upper_deg": float_list(self.phase_upper_deg),
            "unbounded_frequency_hz": float_list(self.unbounded_frequency_hz),
        }


def _required_grid(
    frequency_hz: ArrayLike | None, omega: ArrayLike | None, where: str
) -> NDArray[np.float64]:
    f = frequency_hz_of(frequency_hz, omega, where)
    if f is None:
        raise InputError(f"{where} needs a frequency grid: give frequency_hz (Hz) or omega (rad/s)")
    return f


def _check_grid(frequency_hz: ArrayLike, family: AffineFamily) -> NDArray[np.float64]:
    f = np.atleast_1d(np.asarray(frequency_hz, dtype=float))
    if f.ndim != 1 or f.size == 0:
        raise InputError("the frequency grid must be a non-empty 1-D list of frequencies in Hz")
    if not np.all(np.isfinite(f)) or np.any(f < 0) or np.any(f > MAX_FREQUENCY_HZ):
        raise InputError(
            f"frequencies must be finite, >= 0 and at most {MAX_FREQUENCY_HZ:g} Hz: fix the "
            "frequency grid"
        )
    if family.domain == "z":
        assert family.dt is not None
        nyquist = 0.5 / family.dt
        if np.any(f > nyquist * (1 + 1e-12)):
            raise InputError(
                f"frequencies above the Nyquist frequency {nyquist:g} Hz (dt = {family.dt:g} s): "
                "keep the grid within [0, 1/(2 dt)]"
            )
    return f


def _unwrapped_angle(z: NDArray[np.complex128]) -> NDArray[np.float64]:
    """Unwrapped argument along the grid, skipping (and keeping) non-finite entries."""
    with np.errstate(invalid="ignore"):
        ang = np.angle(z)
    ok = np.isfinite(z) & (z != 0)
    out = np.full(z.shape, np.nan)
    if np.any(ok):
        out[ok] = np.unwrap(ang[ok])
    return out


def frequency_envelope(
    family: AffineFamily,
    frequency_hz: ArrayLike | None = None,
    *,
    omega: ArrayLike | None = None,
) -> Envelope:
    """Exact magnitude and phase envelopes of the family on a frequency grid in Hz.

    Parameters
    ----------
    family : AffineFamily
    frequency_hz : array_like, optional
        Frequencies in Hz (``0 <= f <= 1/(2 dt)`` for z).  Boundary points are
        ``z = exp(j 2 pi f dt)`` or ``s = j 2 pi f``.
    omega : array_like, optional
        The grid in rad/s instead (python-control's unit): exactly one of the two.

    Examples
    --------
    >>> from intervalsysid.interval.family import AffineFamily
    >>> fam = AffineFamily.from_dict({"domain": "s",
    ...     "numerator": {"nominal": [1.0], "basis": [[1.0]], "lower": [-0.5], "upper": [0.5]},
    ...     "denominator": {"nominal": [1.0, 1.0], "basis": [[0.0, 1.0]],
    ...                     "lower": [-0.5], "upper": [1.0]}})
    >>> env = frequency_envelope(fam, [0.0])
    >>> env.magnitude_lower.tolist(), env.magnitude_upper.tolist()  # [0.5/2, 1.5/0.5]
    ([0.25], [3.0])
    >>> env.member(0, "upper")
    (array([0.5]), array([-0.5]))
    >>> frequency_envelope(fam, omega=[0.0]).magnitude_upper.tolist()
    [3.0]
    """
    f = _check_grid(_required_grid(frequency_hz, omega, "frequency_envelope"), family)
    got, w0 = _value_set_parts(family, f, _PARTS)
    unbounded = got["d_contains"]
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        upper = np.where(unbounded, np.inf, got["n_max"] / got["d_dist"])
        lower = got["n_dist"] / got["d_max"]
    # Phase: offsets relative to the box-centre member, whose phase is unwrapped along f.
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        center = got["n_center"] / got["d_center"]
        # The moduli of the original N and D are w0^n times those of the scaled ones.
        unit = float(np.power(np.float64(w0), family.denominator.degree))
    ref = _unwrapped_angle(center)
    lo = ref + got["n_arg_lo"] - got["d_arg_hi"]
    hi = ref + got["n_arg_hi"] - got["d_arg_lo"]
    return Envelope(
        frequency_hz=f,
        magnitude_lower=lower,
        magnitude_upper=upper,
        phase_lower_deg=np.degrees(lo),
        phase_upper_deg=np.degrees(hi),
        unbounded=unbounded,
        center_response=center,
        numerator_max=_times(got["n_max"], unit),
        numerator_min=_times(got["n_dist"], unit),
        denominator_max=_times(got["d_max"], unit),
        denominator_min=_times(got["d_dist"], unit),
        family=family,
    )


def _value_set_parts(
    family: AffineFamily, f: NDArray[np.float64], keys: tuple[str, ...]
) -> tuple[dict[str, NDArray[Any]], float]:
    """The fields ``keys`` of the value sets of N and D along the grid, and the scale ``w0``."""
    # s: value sets of N(w0 sigma) / w0^n and D(w0 sigma) / w0^n at sigma = j 2 pi f / w0
    # (frequency scaling): the same quotients, so the same envelopes and members.
    fam, w0 = frequency_scaled(family)
    x = family.points(f) / w0
    check_terms(
        [fam.numerator, fam.denominator],
        float(np.max(np.abs(x))),
        "envelope",
        fam.domain,
        w0,
        f" ({float(np.max(f)):.3g} Hz, the top of the frequency grid)",
        "give a grid of lower frequencies, analyse the discrete family, or lower the order"
        if fam.domain == "s"
        else None,
    )
    # In chunks of frequencies: the value sets of a long DFT grid (500 001 points for a
    # million samples) would otherwise hold gigabytes of vertices at once.
    # The vertices of a chunk number (coordinates x frequencies): many coordinates, fewer
    # frequencies per chunk, so that memory stays bounded whatever the family.
    n_coords = max(fam.numerator.n_params, fam.denominator.n_params, 1)
    chunk = int(np.clip(_CHUNK_VERTICES // n_coords, 64, _CHUNK))
    parts: dict[str, list[NDArray[Any]]] = {k: [] for k in keys}
    for start in range(0, x.size, chunk):
        vn = value_set(fam.numerator, x[start : start + chunk])
        vd = value_set(fam.denominator, x[start : start + chunk])
        for key in keys:
            which, attr = _FIELDS[key]
            parts[key].append(getattr(vn if which == "n" else vd, attr))
    return {k: np.concatenate(v) if v else np.zeros(0) for k, v in parts.items()}, w0


_CHUNK = 16384
"""Most frequencies per value-set evaluation in :func:`frequency_envelope`."""

_CHUNK_VERTICES = 1 << 19
"""Coordinates x frequencies per chunk: about 150 MB of value-set work arrays."""

MAX_FREQUENCY_HZ = 1e99
"""Highest frequency of a grid: ``2 pi f`` and its powers stay far from overflow."""

# What the envelope takes from each chunk's value sets: key -> (numerator/denominator, field).
_FIELDS = {
    "n_max": ("n", "max_modulus"),
    "n_dist": ("n", "distance"),
    "n_center": ("n", "center"),
    "n_arg_lo": ("n", "arg_offset_lower"),
    "n_arg_hi": ("n", "arg_offset_upper"),
    "n_argmax": ("n", "argmax_coords"),
    "n_argmin": ("n", "argmin_coords"),
    "d_max": ("d", "max_modulus"),
    "d_dist": ("d", "distance"),
    "d_center": ("d", "center"),
    "d_arg_lo": ("d", "arg_offset_lower"),
    "d_arg_hi": ("d", "arg_offset_upper"),
    "d_argmax": ("d", "argmax_coords"),
    "d_argmin": ("d", "argmin_coords"),
    "d_contains": ("d", "contains_origin"),
}
# The attaining members are recomputed on demand (Envelope.member), not kept.
_COORD_PARTS = ("n_argmax", "n_argmin", "d_argmax", "d_argmin")
_PARTS = tuple(k for k in _FIELDS if k not in _COORD_PARTS)


def _times(values: NDArray[np.float64], factor: float) -> NDArray[np.float64]:
    if factor == 1.0:
        return values
    with np.errstate(over="ignore"):
        return np.asarray(values * factor)


def _segment_origin_distance(
    p: NDArray[np.complex128], q: NDArray[np.complex128]
) -> NDArray[np.float64]:
    e = q - p
    ee = np.abs(e) ** 2
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(ee > 0, -(np.conj(e) * p).real / ee, 0.0)
    return np.abs(p + np.clip(t, 0.0, 1.0) * e)


def _hull_contains_origin(values: NDArray[np.complex128]) -> NDArray[np.bool_]:
    """Naive test: 0 in the convex hull of points iff no angular gap exceeds pi (per column)."""
    zero = np.any(values == 0, axis=0)
    ang = np.sort(np.angle(values), axis=0)
    gaps = np.diff(np.concatenate([ang, ang[:1] + 2 * np.pi], axis=0), axis=0)
    return zero | (np.max(gaps, axis=0) <= np.pi)


def edge_enumeration_envelope(
    family: AffineFamily,
    frequency_hz: ArrayLike | None = None,
    chunk: int = 64,
    max_vertices: int = 4096,
    *,
    omega: ArrayLike | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Reference envelope by enumerating every edge of the joint ``(kN + kD)``-dimensional box.

    The naive reading of the edge theorem: along each box edge ``|G|`` has closed-form
    extremes (``N`` or ``D`` moves on a segment, the other is fixed), and the extremes over
    the box are attained on edges; 0 inside a value set is detected from the vertex values
    (largest angular gap).  ``(kN + kD) 2**(kN + kD - 1)`` edges per frequency.  The grid is
    ``frequency_hz`` (Hz) or ``omega`` (rad/s).  Returns ``(lower, upper)``.

    Examples
    --------
    >>> from intervalsysid.interval.family import AffineFamily
    >>> fam = AffineFamily.from_dict({"domain": "s",
    ...     "numerator": {"nominal": [1.0], "basis": [[1.0]], "lower": [-0.5], "upper": [0.5]},
    ...     "denominator": {"nominal": [1.0, 1.0], "basis": [[0.0, 1.0]],
    ...                     "lower": [-0.5], "upper": [1.0]}})
    >>> [v.tolist() for v in edge_enumeration_envelope(fam, [0.0])]
    [[0.25], [3.0]]
    """
    f = _check_grid(_required_grid(frequency_hz, omega, "edge_enumeration_envelope"), family)
    family, w0 = frequency_scaled(family)  # s: in s / w0 (the same quotients)
    x = family.points(f) / w0
    num, den = family.numerator, family.denominator
    check_terms([num, den], float(np.max(np.abs(x))), "edge enumeration", family.domain, w0)
    kn, kd = num.n_params, den.n_params
    if 2 ** (kn + kd) > max_vertices:
        raise InputError(f"2**{kn + kd} vertices: too many for edge enumeration")
    va, vb = num.vertex_coordinates(max_vertices), den.vertex_coordinates(max_vertices)
    ia, ib = np.arange(va.shape[0]), np.arange(vb.shape[0])
    # Every edge of the joint box: one coordinate free, all others at a vertex value.
    num_edges = [(i, j) for d in range(kn) for i in ia if not (i >> d) & 1 for j in [i | 1 << d]]
    den_edges = [(i, j) for d in range(kd) for i in ib if not (i >> d) & 1 for j in [i | 1 << d]]
    lower = np.empty(f.size)
    upper = np.empty(f.size)
    for start in range(0, f.size, chunk):
        xs = x[start : start + chunk]
        nv = polyval(num.coefficients(va), xs)  # (2^kN, F)
        dv = polyval(den.coefficients(vb), xs)  # (2^kD, F)
        absn, absd = np.abs(nv), np.abs(dv)
        up = np.zeros(xs.size)
        lo = np.full(xs.size, np.inf)
        if num_edges:
            e = np.array(num_edges)
            p, q = nv[e[:, 0]], nv[e[:, 1]]  # (E, F): numerator edge, each combined with
            emax = np.maximum(np.abs(p), np.abs(q))  # every denominator vertex below
            emin = _segment_origin_distance(p, q)
            with np.errstate(divide="ignore"):
                up = np.maximum(up, np.max(emax[:, None, :] / absd[None, :, :], axis=(0, 1)))
            lo = np.minimum(lo, np.min(emin[:, None, :] / absd[None, :, :], axis=(0, 1)))
        if den_edges:
            e = np.array(den_edges)
            p, q = dv[e[:, 0]], dv[e[:, 1]]
            emax = np.maximum(np.abs(p), np.abs(q))
            emin = _segment_origin_distance(p, q)
            with np.errstate(divide="ignore"):
                up = np.maximum(up, np.max(absn[:, None, :] / emin[None, :, :], axis=(0, 1)))
            lo = np.minimum(lo, np.min(absn[:, None, :] / emax[None, :, :], axis=(0, 1)))
        if not num_edges and not den_edges:
            up = absn[0] / absd[0]
            lo = up.copy()
        up = np.where(_hull_contains_origin(dv), np.inf, up)
        lo = np.where(_hull_contains_origin(nv), 0.0, lo)
        upper[start : start + chunk] = up
        lower[start : start + chunk] = lo
    return lower, upper


def default_frequency_grid(family: AffineFamily, n: int = 1000) -> NDArray[np.float64]:
    """A log-spaced grid in Hz with extra points around the family's pole frequencies.

    For z: from a decade below the lowest pole frequency of the box-centre member to the
    Nyquist frequency; for s: a decade below the lowest to a decade above the highest.
    Around each resonance (damped frequency ``f_d``, half-power half-width
    ``b = |Re s| / (2 pi)``) 121 points cover ``f_d +- 15 b`` so that lightly damped peaks are
    resolved.

    Examples
    --------
    >>> from intervalsysid.interval.examples import minimast_standin
    >>> f = default_frequency_grid(minimast_standin())
    >>> round(float(f[0]), 4), float(f[-1]), f.size  # lowest mode 0.80 Hz, Nyquist 25 Hz
    (0.0801, 25.0, 1363)
    """
    den = family.denominator.coefficients(family.denominator.center)
    roots = scaled_roots(den[None, :], family.domain)[0]
    roots = roots[np.isfinite(roots)]
    if family.domain == "z":
        assert family.dt is not None
        s = continuous_pole(roots[roots != 0], "z", family.dt)
        f_hi = 0.5 / family.dt
    else:
        s = roots
        f_hi = np.inf
    fn = np.abs(s) / (2 * np.pi)
    fn = fn[np.isfinite(fn) & (fn > 0)]
    if family.domain == "z":
        f_lo = min(fn.min() / 10.0, f_hi / 100.0) if fn.size else f_hi / 1000.0
    else:
        f_lo = fn.min() / 10.0 if fn.size else 1e-3
        f_hi = fn.max() * 10.0 if fn.size else 1e3
    base = np.geomspace(f_lo, f_hi, int(n))
    extra = []
    for r in s[np.isfinite(s)]:
        fd, b = abs(r.imag) / (2 * np.pi), abs(r.real) / (2 * np.pi)
        if fd > 0 and b > 0:
            pts = fd + np.linspace(-15.0, 15.0, 121) * b
            extra.append(pts[(pts >= f_lo) & (pts <= f_hi)])
    grid = np.unique(np.concatenate([base, *extra])) if extra else base
    if family.domain == "z":
        grid[-1] = min(grid[-1], f_hi)
    return grid


def _phase_shift(
    center: NDArray[np.complex128], shown: NDArray[np.bool_], initial_deg: float
) -> float:
    """The multiple of 360 that puts the first shown phase within 180 of ``initial_deg``.

    The reference is the envelope's own: the centre member's phase unwrapped along the
    whole grid, as :func:`frequency_envelope` computed it.
    """
    ref = np.degrees(_unwrapped_angle(center))
    ok = np.flatnonzero(np.isfinite(ref) & shown)
    if ok.size == 0:
        return 0.0
    return -360.0 * round((float(ref[ok[0]]) - initial_deg) / 360.0)


def _band(ax: Any, x: Any, lower: Any, upper: Any, label: str, lower_edge: Any = None) -> list[Any]:
    """A shaded band between ``lower`` and ``upper`` with its two edges drawn; ``lower_edge``
    replaces the lower edge's line (e.g. left out where the band was clipped)."""
    edge = lower if lower_edge is None else lower_edge
    return [
        ax.fill_between(x, lower, upper, color="C0", alpha=0.25, linewidth=0, label=label),
        *ax.plot(x, edge, color="C0", linewidth=0.8),
        *ax.plot(x, upper, color="C0", linewidth=0.8),
    ]


def unbounded_lines(ax: Any, frequencies: ArrayLike, linewidth: float = 0.8) -> Any:
    """Mark the frequencies where the envelope is unbounded on ``ax``: one collection of
    vertical lines (hundreds of separate lines make a figure slow to draw).

    Examples
    --------
    >>> from matplotlib.figure import Figure
    >>> ax = Figure().subplots()
    >>> len(unbounded_lines(ax, [1.0, 2.0]).get_segments())
    2
    """
    return ax.vlines(
        np.asarray(frequencies, dtype=float),
        0,
        1,
        transform=ax.get_xaxis_transform(),
        color="C3",
        alpha=0.3,
        linewidth=linewidth,
    )


def plot_envelope(
    envelope: Envelope,
    *,
    measured: ArrayLike | None = None,
    measured_frequency_hz: ArrayLike | None = None,
    measured_omega: ArrayLike | None = None,
    additive_bound: float | ArrayLike | None = None,
    nominal: ArrayLike | None = None,
    phase: bool = True,
    title: str | None = None,
    figsize: tuple[float, float] = (8.0, 6.0),
    axes: Any = None,
    frequency_unit: str = "Hz",
    initial_phase: float | None = None,
) -> Any:
    """Bode plot of the envelopes (Fig. 7 style), in a new figure or into given axes.

    Parameters
    ----------
    envelope : Envelope
    measured : array_like, optional
        A measured spectrum (complex or magnitude), e.g. ``ghat``, on
        ``measured_frequency_hz`` (Hz) or ``measured_omega`` (rad/s) (default: the envelope
        grid).  Drawn dotted.
    additive_bound : float or array_like, optional
        A nonparametric bound ``|Delta G|`` (on the envelope grid): the curves
        ``max|G| + |Delta G|`` (solid) and ``min|G| - |Delta G|`` (dashed) are drawn.
    nominal : array_like of complex, optional
        A nominal frequency response on the envelope grid.
    phase : bool
        Add the phase-range panel (degrees).
    axes : matplotlib Axes or sequence of Axes, optional
        Draw into these instead of a new figure: ``(magnitude, phase)``, or one Axes for the
        magnitude alone.  The axes are set to log scales and otherwise left as they are (no
        labels, limits or legend: the artists carry labels for ``ax.legend()``).  To overlay
        on python-control, pass ``control.bode_plot(sys).axes[:, 0]`` with
        ``frequency_unit="rad/s"`` (its default unit; magnitude as a ratio, phase in
        degrees).
    frequency_unit : {"Hz", "rad/s"}
        Unit of the frequency axis.
    initial_phase : float, optional
        Degrees: the phase band is moved by a multiple of 360 so that the box-centre
        member's phase at the lowest plotted frequency lies within 180 of it (as
        python-control's ``bode_plot(initial_phase=...)``).  Default: as computed (the
        centre member's phase starting in (-180, 180]) in a new figure, and -180 (python-
        control's default) when drawing into given axes, so that the band lands on a
        ``bode_plot``'s curves.

    Returns
    -------
    matplotlib.figure.Figure or list of matplotlib artists
        A new figure (no pyplot state), or, with ``axes``, the artists drawn into them.

    Examples
    --------
    >>> from intervalsysid.interval.examples import minimast_standin
    >>> fam = minimast_standin()
    >>> env = frequency_envelope(fam, default_frequency_grid(fam, 200))
    >>> fig = plot_envelope(env, additive_bound=5e-8)
    >>> len(fig.axes)
    2
    >>> from matplotlib.figure import Figure
    >>> ax = Figure().subplots()
    >>> artists = plot_envelope(env, axes=ax, frequency_unit="rad/s")
    >>> artists[0].get_label(), ax.get_xscale()
    ('interval family', 'log')
    """
    factor = frequency_factor(frequency_unit)
    given = given_axes(axes, 1, "plot_envelope")
    fig = None
    if given is None:
        from matplotlib.figure import Figure

        fig = Figure(figsize=figsize, layout="constrained")
        panels = fig.subplots(2, 1, sharex=True) if phase else [fig.subplots(1, 1)]
    else:
        panels = given[:2] if phase else given[:1]
    ax = panels[0]
    artists: list[Any] = []
    f = envelope.frequency_hz
    x = f * factor
    pos = f > 0
    up = np.where(envelope.unbounded, np.nan, envelope.magnitude_upper)
    lo = envelope.magnitude_lower
    top = up[pos][np.isfinite(up[pos])]
    # A lower envelope that reaches 0 (a numerator zero on the boundary) would stretch the
    # log axis over hundreds of decades: the band stops ten decades below the top.
    floor = 1e-10 * float(top.max()) if top.size and top.max() > 0 else 1e-300
    artists += _band(
        ax,
        x[pos],
        np.maximum(lo[pos], floor),
        up[pos],
        "interval family",
        np.where(lo >= floor, lo, np.nan)[pos],
    )
    if additive_bound is not None:
        dg = np.broadcast_to(np.abs(np.asarray(additive_bound, dtype=float)), f.shape)
        artists += ax.plot(x[pos], (up + dg)[pos], "k-", linewidth=1.0, label="max|G| + |ΔG|")
        low = lo - dg
        low = np.where(low > 0, low, np.nan)
        artists += ax.plot(x[pos], low[pos], "k--", linewidth=1.0, label="min|G| - |ΔG|")
    if nominal is not None:
        artists += ax.plot(
            x[pos], np.abs(np.asarray(nominal))[pos], "C1-", linewidth=1.0, label="nominal"
        )
    if measured is not None:
        fm = frequency_hz_of(measured_frequency_hz, measured_omega, "plot_envelope's measured")
        fm = f if fm is None else fm
        mag = np.abs(np.asarray(measured))
        ok = fm > 0
        artists += ax.plot(fm[ok] * factor, mag[ok], "k:", linewidth=1.0, label="measured")
    fu = envelope.unbounded_frequency_hz
    if fu.size:
        # One collection per axis: hundreds of separate lines make the figure slow to draw.
        for a in panels:
            artists.append(unbounded_lines(a, fu * factor))
        # A proxy: the legend names the lines once, not once per frequency.
        artists += ax.plot([], [], color="C3", alpha=0.5, label="unbounded (pole on boundary)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    if phase and len(panels) > 1:
        axp = panels[1]
        ph_lo, ph_hi = envelope.phase_lower_deg, envelope.phase_upper_deg
        if initial_phase is None and fig is None:
            initial_phase = -180.0  # python-control's bode_plot: the phase starts in [-360, 0]
        if initial_phase is not None:
            shift = _phase_shift(envelope.center_response, pos, float(initial_phase))
            ph_lo, ph_hi = ph_lo + shift, ph_hi + shift
        artists += _band(axp, x[pos], ph_lo[pos], ph_hi[pos], "phase range")
        axp.set_xscale("log")
    if fig is None:
        return artists
    shown = np.concatenate([up[pos], lo[pos]])
    shown = shown[np.isfinite(shown) & (shown > 0)]
    if shown.size and shown.max() <= shown.min() * (1 + 1e-6):
        # A flat envelope (a constant family): a decade around it, not a singular view.
        ax.set_ylim(shown.min() / 3.0, shown.max() * 3.0)
    ax.set_ylabel("magnitude")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="best", fontsize="small")
    if title:
        # A title may be a name from a file: shown as written, never parsed as mathtext.
        ax.set_title(title, parse_math=False)
    if phase:
        panels[1].set_ylabel("phase (deg)")
        panels[1].grid(True, which="both", alpha=0.3)
    panels[-1].set_xlabel(f"frequency ({frequency_unit})")
    return fig
