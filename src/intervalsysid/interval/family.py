"""Affine interval families of transfer functions: the family format, validation, members.

A family is ``G(x) = N(x, a) / D(x, b)`` with

``N(x, a) = n_0(x) + sum_i a_i r_i(x)``,  ``a`` in the box ``[num.lower, num.upper]``,
``D(x, b) = d_0(x) + sum_i b_i q_i(x)``,  ``b`` in the box ``[den.lower, den.upper]``,

the two boxes independent, ``x`` the variable of the domain (``z`` or ``s``).  Polynomials are
coefficient arrays in *descending* powers, as in :func:`numpy.polyval`.  This is the format of
docs/method.md, section 6 (structures 1 and 2; structure 1 has unit-vector bases).

Everything a user can get wrong in a hand-written family raises
:class:`~intervalsysid.errors.InputError` with a one-line message naming the problem and the fix.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from intervalsysid.errors import InputError
from intervalsysid.interval._display import Display
from intervalsysid.interval._poly import polyval
from intervalsysid.interval._scaling import check_terms, frequency_scaled
from intervalsysid.jsonutil import read_json_file

if TYPE_CHECKING:
    from intervalsysid.interval.mimo import MIMOController, MIMOFamily

__all__ = [
    "MAX_BASIS",
    "MAX_DEGREE",
    "AffineFamily",
    "AffinePolynomial",
    "Controller",
    "Domain",
    "closed_loop_polynomial",
    "grid_hz",
    "load_controller",
    "load_family",
    "to_control",
]

Domain = Literal["z", "s"]

# A box with more vertices than this is never enumerated (2**12 = 4096 vertices).
MAX_VERTICES = 4096


MAX_MAGNITUDE = 1e100
"""Largest coefficient or bound accepted: its square and products stay far from overflow."""

MIN_MAGNITUDE = float(np.finfo(float).tiny)
"""Smallest non-zero coefficient or bound accepted: the smallest normal double (2.2e-308);
subnormal numbers lose their precision and overflow the quotients of the analysis."""

MAX_DEGREE = 100
"""Highest polynomial degree a family or controller file may have.  The analysis of a
degree-100 family with 100 coordinates takes about a minute (its root clusters dominate,
``docs/reliability.md``); beyond that, double precision gives up on the roots anyway."""

MAX_BASIS = 5000
"""Most basis polynomials (coordinates) a polynomial of a family file may have."""

# Readers of MIMO family and controller files, registered by :mod:`.mimo` when it is
# imported (the package imports it): the MIMO module builds on this one, so this one may not
# import it, not even inside a function (no import cycles).
_MIMO_READERS: dict[str, Callable[[Any], Any]] = {}


def _readonly(array: NDArray[Any]) -> NDArray[Any]:
    # C order always: the same coefficients give the same sums to the last bit, however
    # the array was built (a transposed basis sums in another order otherwise).
    out = np.array(array, dtype=float, copy=True, order="C")
    out.setflags(write=False)
    return out


def _number(value: Any, where: str, floor: float = 0.0) -> float:
    # bool is an int subclass in Python: a JSON ``true`` is not a coefficient.
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise InputError(f"{where} must be a number, got {type(value).__name__}: fix the value")
    try:
        number = float(value)
    except OverflowError:
        raise InputError(f"{where} is too large for a float: rescale the family") from None
    if not math.isfinite(number):
        raise InputError(f"{where} is {number}: every coefficient and bound must be finite")
    if number != 0.0 and abs(number) < floor:
        raise InputError(
            f"{where} is {number:.3g}, below {floor:.0e} but not zero: rescale it (numerator "
            "and denominator together), or write 0"
        )
    if number != 0.0 and abs(number) < MIN_MAGNITUDE:
        raise InputError(
            f"{where} is {number:.3g}, a subnormal number (below {MIN_MAGNITUDE:.2g}, the "
            "smallest normal double): rescale the family (e.g. other units), or write 0"
        )
    if abs(number) > MAX_MAGNITUDE:
        # Value sets square moduli: beyond this they overflow double precision.
        raise InputError(
            f"{where} is {number:.3g}, beyond {MAX_MAGNITUDE:.0e}: rescale the family "
            "(e.g. express the numerator in other units)"
        )
    return number


def _number_list(
    value: Any, where: str, *, allow_empty: bool = True, floor: float = 0.0, bounds: bool = False
) -> NDArray[np.float64]:
    # ``bounds``: a box's lower or upper list, one value per coordinate (up to MAX_BASIS),
    # not a polynomial's coefficients (up to MAX_DEGREE + 1).
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if not isinstance(value, (list, tuple)):
        raise InputError(
            f"{where} must be a list of numbers, got {type(value).__name__}: "
            "write coefficients as a JSON list in descending powers"
        )
    if not allow_empty and len(value) == 0:
        raise InputError(f"{where} is empty: give at least one coefficient")
    if bounds and len(value) > MAX_BASIS:
        raise InputError(
            f"{where} has {len(value)} bounds, above the limit of {MAX_BASIS} coordinates: "
            "use fewer basis polynomials"
        )
    if not bounds and len(value) > MAX_DEGREE + 1:
        raise InputError(
            f"{where} has {len(value)} coefficients, above the limit of {MAX_DEGREE + 1} "
            f"(degree {MAX_DEGREE}): lower the order of the model"
        )
    return np.array([_number(v, f"{where}[{i}]", floor) for i, v in enumerate(value)], dtype=float)


def _set_box(
    family: Any, nominal: NDArray[np.float64], basis: NDArray[np.float64], element: str
) -> None:
    """Check the box of an affine (matrix) polynomial and store its arrays read-only.

    One bound pair per basis ``element``, every number finite, ``lower <= upper``; shared by
    :class:`AffinePolynomial` and :class:`~intervalsysid.interval.mimo.AffineMatrixPolynomial`.
    """
    lower = np.asarray(family.lower, dtype=float).reshape(-1)
    upper = np.asarray(family.upper, dtype=float).reshape(-1)
    k = basis.shape[0]
    if lower.size != k or upper.size != k:
        raise InputError(
            f"{k} {element}s but {lower.size} lower and {upper.size} upper bounds: "
            f"give one bound pair per {element}"
        )
    for name, arr in (("nominal", nominal), ("basis", basis), ("lower", lower), ("upper", upper)):
        if not np.all(np.isfinite(arr)):
            raise InputError(f"{name} has non-finite entries: every number must be finite")
    bad = np.flatnonzero(lower > upper)
    if bad.size:
        i = int(bad[0])
        raise InputError(
            f"lower[{i}] = {lower[i]:g} exceeds upper[{i}] = {upper[i]:g}: swap or fix the bounds"
        )
    for name, arr in (("nominal", nominal), ("basis", basis), ("lower", lower), ("upper", upper)):
        object.__setattr__(family, name, _readonly(arr))


@dataclass(frozen=True, eq=False, repr=False)
class AffinePolynomial:
    """An affine polynomial family ``p(x, a) = nominal(x) + sum_i a_i basis_i(x)`` over a box.

    Parameters
    ----------
    nominal : array_like, shape (n + 1,)
        Coefficients in descending powers (the member at coordinates ``a = 0``).
    basis : array_like, shape (k, n + 1)
        One basis polynomial per row, same length as ``nominal``.  ``k = 0`` is a fixed
        polynomial.
    lower, upper : array_like, shape (k,)
        The box ``lower <= a <= upper``.

    Examples
    --------
    >>> p = AffinePolynomial([1.0, 3.0, 2.0], [[0.0, 1.0, 0.0]], [-0.5], [0.5])
    >>> p.n_params, p.degree
    (1, 2)
    >>> p.coefficients([0.5]).tolist()
    [1.0, 3.5, 2.0]
    >>> [c.tolist() for c in p.coefficient_bounds()]
    [[1.0, 2.5, 2.0], [1.0, 3.5, 2.0]]
    """

    nominal: NDArray[np.float64]
    basis: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 1)))
    lower: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    upper: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))

    def __post_init__(self) -> None:
        nominal = np.asarray(self.nominal, dtype=float).reshape(-1)
        if nominal.size == 0:
            raise InputError("a polynomial needs at least one coefficient: give the nominal")
        basis = np.asarray(self.basis, dtype=float)
        if basis.size == 0:
            basis = np.zeros((0, nominal.size))
        if basis.ndim != 2 or basis.shape[1] != nominal.size:
            raise InputError(
                f"basis has shape {basis.shape} but the nominal has {nominal.size} coefficients: "
                "every basis polynomial must have the nominal's length"
            )
        _set_box(self, nominal, basis, "basis polynomial")

    def __repr__(self) -> str:
        return f"<AffinePolynomial: degree {self.degree}, {self.n_params} coordinates>"

    # ------------------------------------------------------------------ basic properties
    @property
    def n_params(self) -> int:
        """Number of box coordinates ``k``."""
        return int(self.basis.shape[0])

    @property
    def degree(self) -> int:
        """Length of the coefficient arrays minus one (leading entries may be zero)."""
        return int(self.nominal.size - 1)

    @property
    def center(self) -> NDArray[np.float64]:
        """Box centre ``(lower + upper) / 2``."""
        return 0.5 * (self.lower + self.upper)

    @property
    def half_width(self) -> NDArray[np.float64]:
        """Box half widths ``(upper - lower) / 2``."""
        return 0.5 * (self.upper - self.lower)

    def coefficients(self, coords: ArrayLike) -> NDArray[np.float64]:
        """Coefficients (descending) of the member(s) at ``coords``, shape ``(..., n + 1)``."""
        a = np.asarray(coords, dtype=float)
        if a.shape[-1:] != (self.n_params,) and not (self.n_params == 0 and a.size == 0):
            raise InputError(
                f"coordinates have shape {a.shape}, expected (..., {self.n_params}): "
                "give one coordinate per basis polynomial"
            )
        if self.n_params == 0:
            return np.broadcast_to(self.nominal, a.shape[:-1] + self.nominal.shape).copy()
        return self.nominal + a @ self.basis

    def contains(self, coords: ArrayLike, rtol: float = 1e-12) -> bool:
        """Whether ``coords`` lie in the box (with a relative tolerance for rounding)."""
        a = np.asarray(coords, dtype=float)
        tol = rtol * np.maximum(1.0, np.maximum(np.abs(self.lower), np.abs(self.upper)))
        return bool(np.all(a >= self.lower - tol) and np.all(a <= self.upper + tol))

    def coefficient_bounds(self, rho: float = 1.0) -> tuple[NDArray[np.float64], ...]:
        """Interval hull ``(lo, hi)`` of every coefficient over the box scaled by ``rho``."""
        lo_t = rho * self.lower[:, None] * self.basis
        hi_t = rho * self.upper[:, None] * self.basis
        lo = self.nominal + np.minimum(lo_t, hi_t).sum(axis=0)
        hi = self.nominal + np.maximum(lo_t, hi_t).sum(axis=0)
        return lo, hi

    def coefficient_abs_max(self, rho: float = 1.0) -> NDArray[np.float64]:
        """``max |c_j|`` over the box scaled by ``rho``, per coefficient (descending)."""
        lo, hi = self.coefficient_bounds(rho)
        return np.maximum(np.abs(lo), np.abs(hi))

    def leading_range(self, rho: float = 1.0) -> tuple[float, float]:
        """Range of the leading coefficient over the box scaled by ``rho``."""
        lo, hi = self.coefficient_bounds(rho)
        return float(lo[0]), float(hi[0])

    def scaled(self, rho: float) -> AffinePolynomial:
        """The family over the box ``rho * [lower, upper]`` (scaled about coordinate 0)."""
        return AffinePolynomial(self.nominal, self.basis, rho * self.lower, rho * self.upper)

    def derivative(self, order: int = 1) -> AffinePolynomial:
        """The family of ``order``-th derivatives (same coordinates, same box)."""
        n = self.degree
        if order > n:
            return AffinePolynomial(
                np.zeros(1), np.zeros((self.n_params, 1)), self.lower, self.upper
            )
        powers = np.arange(n, -1, -1, dtype=float)
        factor = np.ones(n + 1)
        for j in range(order):
            factor = factor * (powers - j)
        keep = slice(0, n + 1 - order)
        return AffinePolynomial(
            (self.nominal * factor)[keep], (self.basis * factor)[:, keep], self.lower, self.upper
        )

    def is_interval(self) -> bool:
        """True when every basis polynomial is a scaled unit vector (independent coefficients).

        Such a family is an interval polynomial (Kharitonov's setting): each coefficient ranges
        over an interval independently of the others.
        """
        nonzero = np.count_nonzero(self.basis, axis=1)
        return bool(np.all(nonzero <= 1))

    def vertex_coordinates(self, max_vertices: int = MAX_VERTICES) -> NDArray[np.float64]:
        """All ``2**k`` box vertices, shape ``(2**k, k)`` (coordinate 0 varies fastest)."""
        k = self.n_params
        if 2**k > max_vertices:
            raise InputError(
                f"the box has 2**{k} vertices, more than {max_vertices}: "
                "use a seeded sample of members instead"
            )
        bits = (np.arange(2**k)[:, None] >> np.arange(k)[None, :]) & 1
        return np.where(bits == 1, self.upper, self.lower)

    def sample_coordinates(
        self, n: int, seed: int | np.random.Generator = 0
    ) -> NDArray[np.float64]:
        """``n`` coordinates drawn uniformly from the box with a seeded generator."""
        rng = np.random.default_rng(seed)
        return self.lower + rng.random((int(n), self.n_params)) * (self.upper - self.lower)

    def nearest_in_box(self, coords: ArrayLike | None = None) -> NDArray[np.float64]:
        """The box point nearest to ``coords`` (default: coordinate 0, the nominal)."""
        a = np.zeros(self.n_params) if coords is None else np.asarray(coords, dtype=float)
        return np.clip(a, self.lower, self.upper)

    # ------------------------------------------------------------------ JSON
    @classmethod
    def from_dict(cls, data: Any, where: str = "polynomial") -> AffinePolynomial:
        """Build from ``{"nominal", "basis", "lower", "upper"}`` (``basis`` etc. optional together).

        Examples
        --------
        >>> p = AffinePolynomial.from_dict({"nominal": [1, 2], "basis": [[0, 1]],
        ...                                 "lower": [-1], "upper": [1]})
        >>> p.to_dict()["basis"]
        [[0.0, 1.0]]
        >>> AffinePolynomial.from_dict({"nominal": [1, 2], "basis": [[1]], "lower": [0],
        ...                             "upper": [1]}, "family.denominator")
        ... # doctest: +ELLIPSIS
        Traceback (most recent call last):
        ...
        intervalsysid.errors.InputError: family.denominator.basis[0] has 1 coefficients but ...
        """
        if isinstance(data, (list, tuple, np.ndarray)):
            # A bare coefficient list is a fixed polynomial: convenient for hand-written files.
            data = {"nominal": data}
        if not isinstance(data, Mapping):
            raise InputError(
                f"{where} must be an object with nominal, basis, lower, upper, "
                f"got {type(data).__name__}"
            )
        if "nominal" not in data:
            raise InputError(f"{where} has no 'nominal': give the nominal coefficients")
        nominal = _number_list(data["nominal"], f"{where}.nominal", allow_empty=False)
        present = [key for key in ("basis", "lower", "upper") if data.get(key) is not None]
        if present and len(present) != 3:
            missing = sorted({"basis", "lower", "upper"} - set(present))
            raise InputError(
                f"{where} gives {', '.join(present)} but not {', '.join(missing)}: "
                "give basis, lower and upper together (or none of them for a fixed polynomial)"
            )
        if not present:
            return cls(nominal)
        raw_basis = data["basis"]
        if isinstance(raw_basis, np.ndarray):
            raw_basis = raw_basis.tolist()
        if not isinstance(raw_basis, (list, tuple)):
            raise InputError(
                f"{where}.basis must be a list of coefficient lists, got {type(raw_basis).__name__}"
            )
        if len(raw_basis) > MAX_BASIS:
            raise InputError(
                f"{where}.basis has {len(raw_basis)} polynomials, above the limit of {MAX_BASIS} "
                "coordinates per polynomial: use a smaller basis (e.g. structure 2's principal "
                "directions)"
            )
        rows = []
        for i, row in enumerate(raw_basis):
            arr = _number_list(row, f"{where}.basis[{i}]")
            if arr.size != nominal.size:
                raise InputError(
                    f"{where}.basis[{i}] has {arr.size} coefficients but the nominal has "
                    f"{nominal.size}: every basis polynomial must have the nominal's length "
                    "(pad with leading zeros)"
                )
            rows.append(arr)
        lower = _number_list(data["lower"], f"{where}.lower", bounds=True)
        upper = _number_list(data["upper"], f"{where}.upper", bounds=True)
        for name, arr in (("lower", lower), ("upper", upper)):
            if arr.size != len(rows):
                raise InputError(
                    f"{where}.{name} has {arr.size} entries but there are {len(rows)} basis "
                    f"polynomials: give one bound per basis polynomial"
                )
        for i in range(len(rows)):
            if lower[i] > upper[i]:
                raise InputError(
                    f"{where}.lower[{i}] = {lower[i]:g} exceeds {where}.upper[{i}] = "
                    f"{upper[i]:g}: swap or fix the bounds"
                )
        basis = np.array(rows) if rows else np.zeros((0, nominal.size))
        return cls(nominal, basis, lower, upper)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready ``{"nominal", "basis", "lower", "upper"}`` with plain floats."""
        return {
            "nominal": [float(c) for c in self.nominal],
            "basis": [[float(c) for c in row] for row in self.basis],
            "lower": [float(c) for c in self.lower],
            "upper": [float(c) for c in self.upper],
        }


def _parse_domain(data: Mapping[str, Any], where: str) -> tuple[Domain, float | None]:
    domain = data.get("domain")
    if domain not in ("z", "s"):
        raise InputError(
            f'{where}.domain must be "z" (discrete) or "s" (continuous), got {domain!r}'
        )
    dt_raw = data.get("dt")
    if domain == "z":
        if dt_raw is None:
            raise InputError(
                f'{where}.dt is missing: a discrete ("z") {where} needs the sampling period '
                "in seconds"
            )
        dt = _number(dt_raw, f"{where}.dt")
        if dt <= 0:
            raise InputError(f"{where}.dt = {dt:g} must be positive: give the sampling period")
        return "z", dt
    if dt_raw is not None:
        raise InputError(
            f'{where}.dt = {dt_raw!r} but the domain is "s": continuous-time data has no '
            "sampling period, set dt to null or remove it"
        )
    return "s", None


def _check_domain(domain: str, dt: float | None, where: str) -> None:
    _parse_domain({"domain": domain, "dt": dt}, where)


def _effective_degree(poly: AffinePolynomial) -> int:
    """Degree of the highest power that some member can reach (leading all-zero columns skipped)."""
    used = (poly.nominal != 0) | np.any(poly.basis != 0, axis=0)
    idx = np.flatnonzero(used)
    return -1 if idx.size == 0 else int(poly.degree - idx[0])


def grid_hz(
    frequency_hz: ArrayLike | None, omega: ArrayLike | None, where: str = "the call"
) -> NDArray[np.float64]:
    """A frequency grid in Hz from ``frequency_hz`` (Hz, kept as given) or ``omega`` (rad/s).

    Exactly one of them (InputError otherwise, naming ``where``).

    Examples
    --------
    >>> grid_hz(None, [np.pi]).tolist(), float(grid_hz(0.5, None))
    ([0.5], 0.5)
    >>> grid_hz([1.0], [6.28])  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    intervalsysid.errors.InputError: the call got both frequency_hz and omega: give one ...
    """
    if frequency_hz is not None and omega is not None:
        raise InputError(
            f"{where} got both frequency_hz and omega: give one grid, in Hz (frequency_hz) "
            "or in rad/s (omega)"
        )
    if omega is not None:
        return np.atleast_1d(_numbers(omega, "omega")) / (2 * np.pi)
    if frequency_hz is None:
        raise InputError(f"{where} needs frequencies: give frequency_hz (Hz) or omega (rad/s)")
    return _numbers(frequency_hz, "frequency_hz")


def _numbers(values: ArrayLike, name: str) -> NDArray[np.float64]:
    try:
        return np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a list of numbers: give the frequency grid") from None


@dataclass(frozen=True, eq=False, repr=False)
class AffineFamily(Display):
    """An interval family ``G = N(x, a) / D(x, b)`` with independent boxes for ``a`` and ``b``.

    Parameters
    ----------
    domain : {"z", "s"}
        ``"z"``: discrete time, ``x = z``, requires ``dt``; ``"s"``: continuous time.
    dt : float or None
        Sampling period in seconds (``"z"`` only).
    numerator, denominator : AffinePolynomial
        The two affine polynomial families.  The denominator's leading coefficient must not
        vanish anywhere in its box (constant degree: the premise of the edge theorem and of
        zero exclusion).
    name, description : str, optional

    Examples
    --------
    >>> fam = AffineFamily.from_dict({
    ...     "domain": "z", "dt": 0.1,
    ...     "numerator": {"nominal": [0.0, 1.0], "basis": [[0.0, 1.0]],
    ...                   "lower": [-0.1], "upper": [0.1]},
    ...     "denominator": {"nominal": [1.0, -0.5], "basis": [[0.0, 1.0]],
    ...                     "lower": [-0.1], "upper": [0.2]}})
    >>> fam.n_params
    (1, 1)
    >>> num, den = fam.member([0.1], [0.2])
    >>> num.tolist(), den.tolist()
    ([0.0, 1.1], [1.0, -0.3])
    >>> AffineFamily.from_dict({"domain": "z", "numerator": [1.0], "denominator": [1.0, 0.5]})
    ... # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    intervalsysid.errors.InputError: family.dt is missing: a discrete ("z") family needs ...
    """

    domain: Domain
    dt: float | None
    numerator: AffinePolynomial
    denominator: AffinePolynomial
    name: str | None = None
    description: str | None = None

    def __post_init__(self) -> None:
        _check_domain(self.domain, self.dt, "family")
        if self.dt is not None:
            object.__setattr__(self, "dt", float(self.dt))
        lo, hi = self.denominator.leading_range()
        if lo <= 0.0 <= hi:
            if lo == hi == 0.0:
                raise InputError(
                    "the denominator's leading coefficient is zero for every member: remove the "
                    "leading zeros from the denominator nominal and basis"
                )
            raise InputError(
                f"the denominator's leading coefficient ranges over [{lo:g}, {hi:g}], which "
                "contains 0, so the degree can drop inside the box: keep the leading "
                "coefficient fixed (basis polynomials with a leading 0) or shrink the bounds"
            )
        deg_num = _effective_degree(self.numerator)
        if deg_num > self.denominator.degree:
            raise InputError(
                f"the numerator reaches degree {deg_num} but the denominator has degree "
                f"{self.denominator.degree}: the family must be proper (drop leading numerator "
                "terms or raise the denominator order)"
            )
        for label, value in (("name", self.name), ("description", self.description)):
            if value is not None and not isinstance(value, str):
                raise InputError(f"family.{label} must be a string, got {type(value).__name__}")

    def summary(self) -> str:
        """One line: domain, degrees, coordinates.

        Examples
        --------
        >>> from intervalsysid.interval.examples import minimast_standin
        >>> minimast_standin().summary()  # doctest: +ELLIPSIS
        "family 'minimast_standin...' in z (dt = 0.02 s): numerator degree 5 with 6 ..."
        """
        num, den = self.numerator, self.denominator
        where = f"z (dt = {self.dt:g} s)" if self.domain == "z" else "s"
        label = "family" if self.name is None else f"family {self.name!r}"
        return (
            f"{label} in {where}: numerator degree {num.degree} with {num.n_params} "
            f"coordinates, denominator degree {den.degree} with {den.n_params}"
        )

    def __repr__(self) -> str:
        return f"<AffineFamily: {self.summary()}>"

    def _display_rows(self) -> list[tuple[str, str]]:
        rows = [("name", self.name or "(unnamed)")]
        rows.append(("domain", f"z, dt = {self.dt:g} s" if self.domain == "z" else "s"))
        for label, poly in (("numerator", self.numerator), ("denominator", self.denominator)):
            rows.append((label, f"degree {poly.degree}, {poly.n_params} coordinates"))
        if self.description:
            rows.append(("description", self.description))
        return rows

    # ------------------------------------------------------------------ properties
    @property
    def n_params(self) -> tuple[int, int]:
        """``(k_numerator, k_denominator)``."""
        return self.numerator.n_params, self.denominator.n_params

    def points(
        self, frequency_hz: ArrayLike | None = None, omega: ArrayLike | None = None
    ) -> NDArray[np.complex128]:
        """Boundary points at the frequencies: ``exp(j 2 pi f dt)`` for z, ``j 2 pi f`` for s.

        The frequencies in Hz (``frequency_hz``) or in rad/s (``omega``), one of them.
        """
        f = grid_hz(frequency_hz, omega, "points")
        if self.domain == "z":
            assert self.dt is not None
            z = np.exp(2j * np.pi * f * self.dt)
            # exp(j pi) is -1 + 1.2e-16j in floating point: snap the Nyquist frequency to the
            # real axis, where real polynomials take real values (flat value sets).
            return np.where(np.abs(f * self.dt - 0.5) <= 1e-15, -1.0 + 0j, z)
        return 2j * np.pi * f

    def member(self, a: ArrayLike, b: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Numerator and denominator coefficients of the member at coordinates ``(a, b)``."""
        return self.numerator.coefficients(a), self.denominator.coefficients(b)

    def center(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Coordinates of the box centre ``(a_c, b_c)`` (always a member, unlike the nominal)."""
        return self.numerator.center, self.denominator.center

    def frequency_response(
        self,
        a: ArrayLike,
        b: ArrayLike,
        frequency_hz: ArrayLike | None = None,
        omega: ArrayLike | None = None,
    ) -> NDArray[np.complex128]:
        """Frequency response of one member (or a stack of members) on the grid.

        The grid in Hz (``frequency_hz``) or in rad/s (``omega``).  For ``"s"`` both
        polynomials are evaluated in ``s / w0`` (frequency scaling with the family's ``w0``,
        see :mod:`._scaling`): the same quotient, without overflow for high orders.
        """
        fam, w0 = frequency_scaled(self)
        num, den = fam.member(a, b)
        x = self.points(grid_hz(frequency_hz, omega, "frequency_response")) / w0
        radius = float(np.max(np.abs(x), initial=0.0))
        # Bound every member's terms by the largest coefficient moduli over the members.
        bounds = [AffinePolynomial(np.abs(np.atleast_2d(c)).max(axis=0)) for c in (num, den)]
        check_terms(bounds, radius, "the frequency response", fam.domain, w0)
        with np.errstate(divide="ignore", invalid="ignore"):
            return polyval(num, x) / polyval(den, x)

    def vertex_members(
        self, max_members: int = MAX_VERTICES
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Coordinates ``(A, B)`` of every vertex of the joint box, shapes ``(M, kN)``, ``(M, kD)``.

        ``M = 2**(kN + kD)``; refused (InputError) above ``max_members``.
        """
        kn, kd = self.n_params
        if 2 ** (kn + kd) > max_members:
            raise InputError(
                f"the family has 2**{kn + kd} vertex members, more than {max_members}: "
                "use sample_members or raise max_members"
            )
        va = self.numerator.vertex_coordinates(max_members)
        vb = self.denominator.vertex_coordinates(max_members)
        ia, ib = np.meshgrid(np.arange(va.shape[0]), np.arange(vb.shape[0]), indexing="ij")
        return va[ia.ravel()], vb[ib.ravel()]

    def sample_members(
        self, n: int, seed: int = 0
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``n`` seeded uniform members of the joint box: coordinates ``(A, B)``."""
        rng = np.random.default_rng(seed)
        a = self.numerator.sample_coordinates(n, rng)
        return a, self.denominator.sample_coordinates(n, rng)

    def check_controller(self, controller: Controller) -> None:
        """Raise InputError if ``controller`` is not of the family's domain and sampling period."""
        if controller.domain != self.domain:
            raise InputError(
                f"the controller is in domain {controller.domain!r} but the family is in "
                f"{self.domain!r}: give a controller of the family's domain"
            )
        if self.domain == "z":
            assert self.dt is not None and controller.dt is not None
            if not math.isclose(controller.dt, self.dt, rel_tol=1e-9, abs_tol=0.0):
                raise InputError(
                    f"the controller's dt = {controller.dt:g} s differs from the family's "
                    f"dt = {self.dt:g} s: discretise the controller at the family's sampling period"
                )

    # ------------------------------------------------------------------ JSON
    @classmethod
    def from_dict(cls, data: Any) -> AffineFamily:
        """Validate and build a family from the JSON layout (see the module docstring)."""
        if not isinstance(data, Mapping):
            raise InputError(
                f"a family must be a JSON object with domain, dt, numerator and denominator, "
                f"got {type(data).__name__}"
            )
        domain, dt = _parse_domain(data, "family")
        for key in ("numerator", "denominator"):
            if key not in data:
                raise InputError(f"family has no {key!r}: give {{nominal, basis, lower, upper}}")
        num = AffinePolynomial.from_dict(data["numerator"], "family.numerator")
        den = AffinePolynomial.from_dict(data["denominator"], "family.denominator")
        for key in ("name", "description"):
            if data.get(key) is not None and not isinstance(data[key], str):
                raise InputError(
                    f"family.{key} must be a string, got {type(data[key]).__name__}: fix it"
                )
        return cls(domain, dt, num, den, data.get("name"), data.get("description"))

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary in the family format."""
        out: dict[str, Any] = {} if self.name is None else {"name": self.name}
        out.update(
            domain=self.domain,
            dt=self.dt,
            numerator=self.numerator.to_dict(),
            denominator=self.denominator.to_dict(),
        )
        if self.description is not None:
            out["description"] = self.description
        return out


@dataclass(frozen=True, eq=False, repr=False)
class Controller(Display):
    """A fixed controller ``C = N_c / D_c`` in the domain ``"z"`` (with ``dt``) or ``"s"``.

    Examples
    --------
    >>> c = Controller.from_dict({"domain": "s", "numerator": [2.0, 1.0], "denominator": [1.0]})
    >>> c.to_dict()
    {'domain': 's', 'dt': None, 'numerator': [2.0, 1.0], 'denominator': [1.0]}
    """

    domain: Domain
    dt: float | None
    numerator: NDArray[np.float64]
    denominator: NDArray[np.float64]

    def __post_init__(self) -> None:
        _check_domain(self.domain, self.dt, "controller")
        # A controller is a ratio: within 1e-100 .. 1e100 its gain cannot overflow the loop.
        floor = 1 / MAX_MAGNITUDE
        num = _number_list(
            np.asarray(self.numerator, dtype=float).reshape(-1).tolist(),
            "controller.numerator",
            allow_empty=False,
            floor=floor,
        )
        den = _number_list(
            np.asarray(self.denominator, dtype=float).reshape(-1).tolist(),
            "controller.denominator",
            allow_empty=False,
            floor=floor,
        )
        if den[0] == 0.0:
            raise InputError(
                "controller.denominator has a zero leading coefficient: remove leading zeros "
                "(and do not give an all-zero denominator)"
            )
        object.__setattr__(self, "numerator", _readonly(num))
        object.__setattr__(self, "denominator", _readonly(den))
        if self.dt is not None:
            object.__setattr__(self, "dt", float(self.dt))

    def __repr__(self) -> str:
        where = f"z (dt = {self.dt:g} s)" if self.domain == "z" else "s"
        return (
            f"<Controller in {where}: numerator {self.numerator.tolist()}, denominator "
            f"{self.denominator.tolist()}>"
            if self.numerator.size + self.denominator.size <= 8
            else f"<Controller in {where}: numerator degree {self.numerator.size - 1}, "
            f"denominator degree {self.denominator.size - 1}>"
        )

    def _display_rows(self) -> list[tuple[str, str]]:
        return [
            ("domain", f"z, dt = {self.dt:g} s" if self.domain == "z" else "s"),
            ("numerator", str(self.numerator.tolist())),
            ("denominator", str(self.denominator.tolist())),
        ]

    @classmethod
    def from_dict(cls, data: Any) -> Controller:
        """Validate ``{"domain", "dt", "numerator": [...], "denominator": [...]}``."""
        if not isinstance(data, Mapping):
            raise InputError(
                "a controller must be a JSON object with domain, dt, numerator, denominator, "
                f"got {type(data).__name__}"
            )
        domain, dt = _parse_domain(data, "controller")
        for key in ("numerator", "denominator"):
            if key not in data:
                raise InputError(f"controller has no {key!r}: give its coefficient list")
        num = _number_list(data["numerator"], "controller.numerator", allow_empty=False)
        den = _number_list(data["denominator"], "controller.denominator", allow_empty=False)
        return cls(domain, dt, num, den)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary."""
        return {
            "domain": self.domain,
            "dt": self.dt,
            "numerator": [float(c) for c in self.numerator],
            "denominator": [float(c) for c in self.denominator],
        }


def load_family(path: str | Path) -> AffineFamily | MIMOFamily:
    """Read and validate a family JSON file.

    A file naming ``inputs`` and ``outputs`` is a MIMO family
    (:class:`~intervalsysid.interval.mimo.MIMOFamily`); any other is a SISO
    :class:`AffineFamily`, in the format above.

    Examples
    --------
    >>> load_family("/nonexistent/family.json")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    intervalsysid.errors.InputError: family file '/nonexistent/family.json' does not exist: ...
    """
    data = read_json_file(path, "family file")
    if isinstance(data, Mapping) and ("inputs" in data or "outputs" in data):
        return _MIMO_READERS["family"](data)  # type: ignore[no-any-return]
    return AffineFamily.from_dict(data)


def load_controller(path: str | Path) -> Controller | MIMOController:
    """Read and validate a controller JSON file ``{"domain", "dt", "numerator", "denominator"}``.

    A matrix numerator ``[outputs][inputs][coefficients]`` (or channel names) makes a MIMO
    controller (:class:`~intervalsysid.interval.mimo.MIMOController`).

    Examples
    --------
    >>> import json, tempfile, pathlib
    >>> f = pathlib.Path(tempfile.mkdtemp()) / "c.json"
    >>> _ = f.write_text(json.dumps({"domain": "s", "numerator": [2.0], "denominator": [1.0, 1.0]}))
    >>> load_controller(f).numerator.tolist()
    [2.0]
    """
    data = read_json_file(path, "controller file")
    num = data.get("numerator") if isinstance(data, Mapping) else None
    if isinstance(data, Mapping) and (
        "inputs" in data
        or "outputs" in data
        or (isinstance(num, list) and len(num) > 0 and isinstance(num[0], list))
    ):
        return _MIMO_READERS["controller"](data)  # type: ignore[no-any-return]
    return Controller.from_dict(data)


def _pad_left(c: NDArray[np.float64], length: int) -> NDArray[np.float64]:
    return np.concatenate([np.zeros((*c.shape[:-1], length - c.shape[-1])), c], axis=-1)


def closed_loop_polynomial(family: AffineFamily, controller: Controller) -> AffinePolynomial:
    """The closed-loop characteristic family ``D D_c + N N_c`` (negative feedback).

    It is affine in the joint coordinates ``(a, b)`` in that order (``a``: numerator,
    ``b``: denominator), with the joint box; leading columns that vanish for every member are
    dropped.

    Examples
    --------
    >>> fam = AffineFamily.from_dict({"domain": "s",
    ...     "numerator": {"nominal": [1.0], "basis": [[1.0]], "lower": [-0.5], "upper": [0.5]},
    ...     "denominator": {"nominal": [1.0, 1.0], "basis": [], "lower": [], "upper": []}})
    >>> cl = closed_loop_polynomial(fam, Controller("s", None, [2.0], [1.0]))
    >>> cl.nominal.tolist(), cl.basis.tolist()
    ([1.0, 3.0], [[0.0, 2.0]])
    """
    family.check_controller(controller)
    num, den = family.numerator, family.denominator
    nc, dc = controller.numerator, controller.denominator
    length = max(den.degree + dc.size, num.degree + nc.size)
    nominal = _pad_left(np.convolve(den.nominal, dc), length) + _pad_left(
        np.convolve(num.nominal, nc), length
    )
    rows = [_pad_left(np.convolve(r, nc), length) for r in num.basis]
    rows += [_pad_left(np.convolve(q, dc), length) for q in den.basis]
    basis = np.array(rows) if rows else np.zeros((0, length))
    used = (nominal != 0) | np.any(basis != 0, axis=0)
    first = int(np.argmax(used)) if np.any(used) else length - 1
    peak = float(max(np.max(np.abs(nominal)), np.max(np.abs(basis), initial=0.0)))
    if peak > 0 and not (1 / MAX_MAGNITUDE <= peak <= MAX_MAGNITUDE):
        # A tiny or huge controller: a positive power of two (exact) changes neither the
        # roots nor the margin, and keeps the analysis' products within double range.
        scale = 2.0 ** -math.floor(math.log2(peak))
        nominal, basis = nominal * scale, basis * scale
    return AffinePolynomial(
        nominal[first:],
        basis[:, first:],
        np.concatenate([num.lower, den.lower]),
        np.concatenate([num.upper, den.upper]),
    )


def to_control(
    family: AffineFamily,
    members: Literal["vertices", "sample"] = "vertices",
    n: int = 64,
    seed: int = 0,
    max_members: int = MAX_VERTICES,
) -> list[Any]:
    """Members of the family as :class:`control.TransferFunction` objects (python-control).

    Parameters
    ----------
    family : AffineFamily
    members : {"vertices", "sample"}
        Every vertex of the joint box (refused above ``max_members``) or ``n`` seeded uniform
        members.
    n, seed : int
        Sample size and seed for ``members="sample"``.

    Returns
    -------
    list of control.TransferFunction
        With ``dt`` = the family's sampling period for ``"z"`` and continuous (``dt = 0``)
        for ``"s"``.

    Examples
    --------
    >>> fam = AffineFamily.from_dict({"domain": "z", "dt": 0.5,
    ...     "numerator": [1.0],
    ...     "denominator": {"nominal": [1.0, -0.5], "basis": [[0.0, 1.0]],
    ...                     "lower": [-0.1], "upper": [0.1]}})
    >>> tfs = to_control(fam)
    >>> len(tfs), tfs[0].dt
    (2, 0.5)
    """
    import control  # lazy: python-control is needed only for this interoperability helper

    if members == "vertices":
        a, b = family.vertex_members(max_members)
    elif members == "sample":
        a, b = family.sample_members(n, seed)
    else:
        raise InputError(f"members must be 'vertices' or 'sample', got {members!r}")
    nums, dens = family.member(a, b)
    dt = family.dt if family.domain == "z" else 0
    out = []
    for num_c, den_c in zip(np.atleast_2d(nums), np.atleast_2d(dens), strict=True):
        out.append(control.tf(_strip(num_c), _strip(den_c), dt))
    return out


def _strip(c: Iterable[float]) -> list[float]:
    values = [float(v) for v in c]
    while len(values) > 1 and values[0] == 0.0:
        values.pop(0)
    return values
