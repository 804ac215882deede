"""Multi-input multi-output (MIMO) interval families: the format, validation, members.

A MIMO family with ``r`` inputs and ``q`` outputs is the matrix of transfer functions

``G(x, a, b) = N(x, a) / d(x, b)``,  ``N(x, a) = N_0(x) + sum_i a_i N_i(x)`` (``q x r``),
``d(x, b) = d_0(x) + sum_j b_j q_j(x)`` (one denominator shared by every entry),

with ``a`` in the box ``[numerator.lower, numerator.upper]`` and ``b`` in
``[denominator.lower, denominator.upper]``, the two boxes independent, exactly as for the
single-input single-output :class:`~intervalsysid.interval.family.AffineFamily`.  Entry
``(i, j)`` (output ``i``, input ``j``) is itself such a family
(:meth:`MIMOFamily.entry`): numerator basis ``N_k[i, j]``, the same boxes.

The JSON layout (``docs/interval.md``, "MIMO families") is the SISO one plus the channel
names; the numerator's ``nominal`` is ``[outputs][inputs][coefficients]`` and every basis
element has that shape; coefficients are in descending powers::

    {"domain": "z", "dt": 0.1, "inputs": ["u1", "u2"], "outputs": ["y1", "y2", "y3"],
     "numerator": {"nominal": [[[...], [...]], ...], "basis": [[[[...], ...], ...], ...],
                   "lower": [...], "upper": [...]},
     "denominator": {"nominal": [1, ...], "basis": [[0, ...], ...], "lower": [...],
                     "upper": [...]},
     "bound": 1e-3 or [[...], ...], "name": "optional", "description": "optional"}

``bound`` (optional) is a constant nonparametric bound ``|Delta G_ij|``: one number for every
channel, or one per channel ``[outputs][inputs]``.  A MIMO controller (:class:`MIMOController`)
has a matrix numerator ``[controller outputs][controller inputs][coefficients]`` (``r x q``:
from the plant's outputs to its inputs) over one common denominator.

Everything a user can get wrong in a hand-written file raises
:class:`~intervalsysid.errors.InputError` with a one-line message naming the problem and the
fix.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from intervalsysid.errors import InputError
from intervalsysid.interval._display import Display
from intervalsysid.interval._poly import polyval
from intervalsysid.interval._scaling import check_terms, polynomial_scale, scale_coefficients
from intervalsysid.interval.family import (
    _MIMO_READERS,
    MAX_BASIS,
    MAX_DEGREE,
    MAX_MAGNITUDE,
    MAX_VERTICES,
    AffineFamily,
    AffinePolynomial,
    Controller,
    Domain,
    _check_domain,
    _effective_degree,
    _number,
    _number_list,
    _parse_domain,
    _readonly,
    _set_box,
)

__all__ = [
    "MAX_CHANNELS",
    "MAX_MATRIX_NUMBERS",
    "AffineMatrixPolynomial",
    "MIMOController",
    "MIMOFamily",
    "is_mimo_controller_data",
    "is_mimo_family_data",
]

MAX_CHANNELS = 64
"""Most inputs, and most outputs, of a MIMO family or controller (a structure's test carries
tens of sensors: the DaISy flexible structure has 28)."""

MAX_MATRIX_NUMBERS = 1_000_000
"""Most numbers in a matrix numerator (nominal and basis together): about 8 MB of floats
and a few seconds of validation."""

MAX_NAME_LENGTH = 200
"""Longest channel name accepted."""


# ---------------------------------------------------------------------------- JSON helpers
def is_mimo_family_data(data: Any) -> bool:
    """Whether parsed JSON is meant as a MIMO family (it names ``inputs`` or ``outputs``).

    Examples
    --------
    >>> is_mimo_family_data({"inputs": ["u"], "outputs": ["y"]}), is_mimo_family_data({})
    (True, False)
    """
    return isinstance(data, Mapping) and ("inputs" in data or "outputs" in data)


def is_mimo_controller_data(data: Any) -> bool:
    """Whether parsed JSON is meant as a MIMO controller: channel names or a matrix numerator.

    Examples
    --------
    >>> is_mimo_controller_data({"numerator": [[[1.0]]], "denominator": [1.0]})
    True
    >>> is_mimo_controller_data({"numerator": [1.0], "denominator": [1.0]})
    False
    """
    if not isinstance(data, Mapping):
        return False
    if "inputs" in data or "outputs" in data:
        return True
    num = data.get("numerator")
    return isinstance(num, (list, tuple)) and len(num) > 0 and isinstance(num[0], (list, tuple))


def _names(value: Any, where: str) -> tuple[str, ...]:
    """Validated channel names: a non-empty list of distinct non-empty strings."""
    if isinstance(value, (str, bytes)) or not isinstance(value, (list, tuple)):
        raise InputError(
            f"{where} must be a list of channel names (strings), got {type(value).__name__}: "
            'write e.g. ["u1", "u2"]'
        )
    if len(value) == 0:
        raise InputError(f"{where} is empty: name at least one channel")
    if len(value) > MAX_CHANNELS:
        raise InputError(
            f"{where} has {len(value)} names, above the limit of {MAX_CHANNELS} channels: "
            "analyse a subsystem with fewer channels"
        )
    seen: dict[str, int] = {}
    for i, name in enumerate(value):
        if not isinstance(name, str) or not name.strip():
            raise InputError(
                f"{where}[{i}] must be a non-empty string, got {name!r}: name every channel"
            )
        if len(name) > MAX_NAME_LENGTH:
            raise InputError(
                f"{where}[{i}] is {len(name)} characters long, above the limit of "
                f"{MAX_NAME_LENGTH}: use a shorter channel name"
            )
        if name in seen:
            raise InputError(
                f"{where} names {name!r} twice (entries {seen[name]} and {i}): give every "
                "channel a distinct name"
            )
        seen[name] = i
    return tuple(value)


def _as_list(value: Any) -> Any:
    return value.tolist() if isinstance(value, np.ndarray) else value


def _matrix(
    value: Any, where: str, rows: int, cols: int, row_what: str, col_what: str, floor: float = 0.0
) -> NDArray[np.float64]:
    """A ``[rows][cols][coefficients]`` nested list as an array ``(rows, cols, L)``."""
    value = _as_list(value)
    layout = f"[{row_what}s][{col_what}s][coefficients]"
    if not isinstance(value, (list, tuple)):
        raise InputError(
            f"{where} must be a list of {rows} rows of {cols} coefficient lists {layout}, got "
            f"{type(value).__name__}"
        )
    if len(value) != rows:
        raise InputError(
            f"{where} has {len(value)} rows but there are {rows} {row_what}s: give one row "
            f"per {row_what} {layout}"
        )
    out: list[list[NDArray[np.float64]]] = []
    length = None
    for i, row in enumerate(value):
        row = _as_list(row)
        if not isinstance(row, (list, tuple)):
            raise InputError(
                f"{where}[{i}] must be a list of {cols} coefficient lists (one per {col_what}), "
                f"got {type(row).__name__}"
            )
        if len(row) != cols:
            raise InputError(
                f"{where}[{i}] has {len(row)} entries but there are {cols} {col_what}s: give "
                f"one coefficient list per {col_what} {layout}"
            )
        out_row = []
        for j, entry in enumerate(row):
            if isinstance(_as_list(entry), (list, tuple)) and any(
                isinstance(v, (list, tuple)) for v in _as_list(entry)
            ):
                raise InputError(
                    f"{where}[{i}][{j}] is nested too deeply: each entry is one coefficient "
                    f"list {layout}"
                )
            arr = _number_list(entry, f"{where}[{i}][{j}]", allow_empty=False, floor=floor)
            if length is None:
                length = arr.size
            elif arr.size != length:
                raise InputError(
                    f"{where}[{i}][{j}] has {arr.size} coefficients but {where}[0][0] has "
                    f"{length}: every entry needs the same length (pad with leading zeros)"
                )
            out_row.append(arr)
        out.append(out_row)
    return np.array(out, dtype=float).reshape(rows, cols, -1)


# ---------------------------------------------------------------------------- matrix polynomial
@dataclass(frozen=True, eq=False, repr=False)
class AffineMatrixPolynomial:
    """An affine matrix polynomial family ``P(x, a) = nominal(x) + sum_i a_i basis_i(x)``.

    Parameters
    ----------
    nominal : array_like, shape (q, r, n + 1)
        Entry ``[i, j]`` is a coefficient array in descending powers.
    basis : array_like, shape (k, q, r, n + 1)
        One basis matrix polynomial per coordinate (``k = 0``: a fixed matrix).
    lower, upper : array_like, shape (k,)
        The box ``lower <= a <= upper``.

    Examples
    --------
    >>> p = AffineMatrixPolynomial([[[1.0, 0.0], [0.0, 2.0]]], [[[[0.0, 1.0], [0.0, 0.0]]]],
    ...                            [-0.5], [0.5])
    >>> p.shape, p.n_params, p.degree
    ((1, 2), 1, 1)
    >>> p.coefficients([0.5]).tolist()
    [[[1.0, 0.5], [0.0, 2.0]]]
    >>> p.entry(0, 0).basis.tolist()
    [[0.0, 1.0]]
    """

    nominal: NDArray[np.float64]
    basis: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 1, 1, 1)))
    lower: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    upper: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))

    def __post_init__(self) -> None:
        try:
            nominal = np.asarray(self.nominal, dtype=float)
            basis = np.asarray(self.basis, dtype=float)
        except (TypeError, ValueError):
            raise InputError(
                "a matrix polynomial needs numbers [outputs][inputs][coefficients] with entries "
                "of one length: fix its nesting (pad with leading zeros)"
            ) from None
        if nominal.ndim != 3 or nominal.size == 0:
            raise InputError(
                f"a matrix polynomial's nominal must have shape (outputs, inputs, coefficients), "
                f"got {nominal.shape}: give [outputs][inputs][coefficients]"
            )
        if basis.size == 0:
            basis = np.zeros((0, *nominal.shape))
        if basis.ndim != 4 or basis.shape[1:] != nominal.shape:
            raise InputError(
                f"basis has shape {basis.shape} but the nominal has shape {nominal.shape}: every "
                "basis element must have the nominal's shape"
            )
        _set_box(self, nominal, basis, "basis element")

    def __repr__(self) -> str:
        q, r = self.shape
        return (
            f"<AffineMatrixPolynomial: {q} x {r}, degree {self.degree}, "
            f"{self.n_params} coordinates>"
        )

    @property
    def shape(self) -> tuple[int, int]:
        """``(q, r)``: rows (outputs) and columns (inputs)."""
        return int(self.nominal.shape[0]), int(self.nominal.shape[1])

    @property
    def n_params(self) -> int:
        """Number of box coordinates ``k``."""
        return int(self.basis.shape[0])

    @property
    def degree(self) -> int:
        """Length of the coefficient arrays minus one (leading entries may be zero)."""
        return int(self.nominal.shape[2] - 1)

    @property
    def center(self) -> NDArray[np.float64]:
        """Box centre ``(lower + upper) / 2``."""
        return 0.5 * (self.lower + self.upper)

    @property
    def half_width(self) -> NDArray[np.float64]:
        """Box half widths ``(upper - lower) / 2``."""
        return 0.5 * (self.upper - self.lower)

    def entry(self, i: int, j: int) -> AffinePolynomial:
        """Entry ``[i, j]`` as an :class:`AffinePolynomial` over the same box."""
        return AffinePolynomial(self.nominal[i, j], self.basis[:, i, j, :], self.lower, self.upper)

    def coefficients(self, coords: ArrayLike) -> NDArray[np.float64]:
        """Coefficients of the member(s) at ``coords``, shape ``(..., q, r, n + 1)``."""
        a = np.asarray(coords, dtype=float)
        k = self.n_params
        if a.shape[-1:] != (k,) and not (k == 0 and a.size == 0):
            raise InputError(
                f"coordinates have shape {a.shape}, expected (..., {k}): give one coordinate "
                "per basis element"
            )
        if k == 0:
            return np.broadcast_to(self.nominal, a.shape[:-1] + self.nominal.shape).copy()
        flat = self.nominal.reshape(-1) + a @ self.basis.reshape(k, -1)
        return flat.reshape(a.shape[:-1] + self.nominal.shape)

    def contains(self, coords: ArrayLike, rtol: float = 1e-12) -> bool:
        """Whether ``coords`` lie in the box (with a relative tolerance for rounding)."""
        return AffinePolynomial(
            np.zeros(1), np.zeros((self.n_params, 1)), self.lower, self.upper
        ).contains(coords, rtol)

    def vertex_coordinates(self, max_vertices: int = MAX_VERTICES) -> NDArray[np.float64]:
        """All ``2**k`` box vertices, shape ``(2**k, k)`` (refused above ``max_vertices``)."""
        return self.entry(0, 0).vertex_coordinates(max_vertices)

    def sample_coordinates(
        self, n: int, seed: int | np.random.Generator = 0
    ) -> NDArray[np.float64]:
        """``n`` coordinates drawn uniformly from the box with a seeded generator."""
        return self.entry(0, 0).sample_coordinates(n, seed)

    def values(self, points: ArrayLike) -> tuple[NDArray[np.complex128], NDArray[np.complex128]]:
        """Centre values ``(P, q, r)`` and half-width generators ``(P, k, q, r)`` at points.

        The values over the box at ``x`` are ``centre + sum_i t_i generators[i]``,
        ``t in [-1, 1]^k``.
        """
        x = np.atleast_1d(np.asarray(points, dtype=complex))
        center = self.coefficients(self.center)
        c = np.moveaxis(polyval(center, x), -1, 0)
        g = np.moveaxis(polyval(self.half_width[:, None, None, None] * self.basis, x), -1, 0)
        return c, g

    @classmethod
    def from_dict(
        cls,
        data: Any,
        where: str,
        rows: int,
        cols: int,
        row_what: str = "output",
        col_what: str = "input",
    ) -> AffineMatrixPolynomial:
        """Validate ``{"nominal", "basis", "lower", "upper"}`` with a ``rows x cols`` nominal.

        A bare nested list is a fixed matrix polynomial.

        Examples
        --------
        >>> p = AffineMatrixPolynomial.from_dict({"nominal": [[[1, 2]]], "basis": [[[[0, 1]]]],
        ...                                       "lower": [-1], "upper": [1]}, "num", 1, 1)
        >>> p.to_dict()["basis"]
        [[[[0.0, 1.0]]]]
        >>> AffineMatrixPolynomial.from_dict({"nominal": [[[1]], [[2]]]}, "num", 1, 1)
        ... # doctest: +ELLIPSIS
        Traceback (most recent call last):
        ...
        intervalsysid.errors.InputError: num.nominal has 2 rows but there are 1 outputs: ...
        """
        data = _as_list(data)
        if isinstance(data, (list, tuple)):
            data = {"nominal": data}
        if not isinstance(data, Mapping):
            raise InputError(
                f"{where} must be an object with nominal, basis, lower, upper, "
                f"got {type(data).__name__}"
            )
        if "nominal" not in data:
            raise InputError(
                f"{where} has no 'nominal': give the nominal coefficients "
                f"[{row_what}s][{col_what}s][coefficients]"
            )
        nominal = _matrix(data["nominal"], f"{where}.nominal", rows, cols, row_what, col_what)
        present = [key for key in ("basis", "lower", "upper") if data.get(key) is not None]
        if present and len(present) != 3:
            missing = sorted({"basis", "lower", "upper"} - set(present))
            raise InputError(
                f"{where} gives {', '.join(present)} but not {', '.join(missing)}: "
                "give basis, lower and upper together (or none of them for a fixed polynomial)"
            )
        if not present:
            return cls(nominal)
        raw = _as_list(data["basis"])
        if not isinstance(raw, (list, tuple)):
            raise InputError(
                f"{where}.basis must be a list of coefficient matrices, got {type(raw).__name__}"
            )
        if len(raw) > MAX_BASIS:
            raise InputError(
                f"{where}.basis has {len(raw)} elements, above the limit of {MAX_BASIS} "
                "coordinates per polynomial: use a smaller basis"
            )
        numbers = (len(raw) + 1) * nominal.size
        if numbers > MAX_MATRIX_NUMBERS:
            raise InputError(
                f"{where} holds {numbers} numbers, above the limit of {MAX_MATRIX_NUMBERS}: use "
                "fewer coordinates, channels or coefficients"
            )
        elems = []
        for m, elem in enumerate(raw):
            arr = _matrix(elem, f"{where}.basis[{m}]", rows, cols, row_what, col_what)
            if arr.shape != nominal.shape:
                raise InputError(
                    f"{where}.basis[{m}] has {arr.shape[2]} coefficients per entry but the "
                    f"nominal has {nominal.shape[2]}: every basis element must have the "
                    "nominal's length (pad with leading zeros)"
                )
            elems.append(arr)
        lower = _number_list(data["lower"], f"{where}.lower", bounds=True)
        upper = _number_list(data["upper"], f"{where}.upper", bounds=True)
        for name, arr in (("lower", lower), ("upper", upper)):
            if arr.size != len(elems):
                raise InputError(
                    f"{where}.{name} has {arr.size} entries but there are {len(elems)} basis "
                    "elements: give one bound per basis element"
                )
        for i in range(len(elems)):
            if lower[i] > upper[i]:
                raise InputError(
                    f"{where}.lower[{i}] = {lower[i]:g} exceeds {where}.upper[{i}] = "
                    f"{upper[i]:g}: swap or fix the bounds"
                )
        basis = np.array(elems) if elems else np.zeros((0, *nominal.shape))
        return cls(nominal, basis, lower, upper)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready ``{"nominal", "basis", "lower", "upper"}`` with plain floats."""
        return {
            "nominal": self.nominal.tolist(),
            "basis": self.basis.tolist(),
            "lower": [float(c) for c in self.lower],
            "upper": [float(c) for c in self.upper],
        }


# ---------------------------------------------------------------------------- the family
def _bound(value: Any, rows: int, cols: int) -> float | NDArray[np.float64]:
    value = _as_list(value)
    if isinstance(value, (list, tuple)):
        if len(value) != rows or any(
            not isinstance(_as_list(row), (list, tuple)) or len(_as_list(row)) != cols
            for row in value
        ):
            raise InputError(
                f"family.bound must be one number or {rows} rows of {cols} numbers "
                "[outputs][inputs]: fix its shape"
            )
        arr = np.array(
            [
                [_number(v, f"family.bound[{i}][{j}]") for j, v in enumerate(_as_list(row))]
                for i, row in enumerate(value)
            ],
            dtype=float,
        )
        if np.any(arr < 0):
            raise InputError("family.bound has a negative entry: a bound on |Delta G| is >= 0")
        return _readonly(arr)
    number = _number(value, "family.bound")
    if number < 0:
        raise InputError(f"family.bound = {number:g} is negative: a bound on |Delta G| is >= 0")
    return number


@dataclass(frozen=True, eq=False, repr=False)
class MIMOFamily(Display):
    """A MIMO interval family ``G = N(x, a) / d(x, b)`` (``q x r``) with a shared denominator.

    Parameters
    ----------
    domain : {"z", "s"}
    dt : float or None
        Sampling period in seconds (``"z"`` only).
    inputs, outputs : sequence of str
        Channel names: ``r`` inputs (columns) and ``q`` outputs (rows).
    numerator : AffineMatrixPolynomial
        Shape ``(q, r)``.
    denominator : AffinePolynomial
        Shared by every entry; its leading coefficient must not vanish in its box.
    bound : float or ndarray of shape (q, r), optional
        A constant nonparametric bound ``|Delta G_ij|`` (one for all channels or one each).
    name, description : str, optional

    Examples
    --------
    >>> fam = MIMOFamily.from_dict({
    ...     "domain": "z", "dt": 0.1, "inputs": ["u"], "outputs": ["y1", "y2"],
    ...     "numerator": {"nominal": [[[0.0, 1.0]], [[0.0, 0.5]]],
    ...                   "basis": [[[[0.0, 1.0]], [[0.0, 0.0]]]], "lower": [-0.1], "upper": [0.1]},
    ...     "denominator": {"nominal": [1.0, -0.5], "basis": [[0.0, 1.0]],
    ...                     "lower": [-0.1], "upper": [0.1]}})
    >>> fam.shape, fam.n_params
    ((2, 1), (1, 1))
    >>> fam.entry("y2", "u").numerator.nominal.tolist()
    [0.0, 0.5]
    >>> fam.frequency_response([0.0], [0.0], [0.0]).shape  # (frequencies, outputs, inputs)
    (1, 2, 1)
    """

    domain: Domain
    dt: float | None
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    numerator: AffineMatrixPolynomial
    denominator: AffinePolynomial
    bound: float | NDArray[np.float64] | None = None
    name: str | None = None
    description: str | None = None

    def __post_init__(self) -> None:
        _check_domain(self.domain, self.dt, "family")
        if self.dt is not None:
            object.__setattr__(self, "dt", float(self.dt))
        inputs = _names(self.inputs, "family.inputs")
        outputs = _names(self.outputs, "family.outputs")
        object.__setattr__(self, "inputs", inputs)
        object.__setattr__(self, "outputs", outputs)
        if not isinstance(self.numerator, AffineMatrixPolynomial):
            raise InputError(
                f"the numerator must be an AffineMatrixPolynomial, got "
                f"{type(self.numerator).__name__}: build it with AffineMatrixPolynomial(...)"
            )
        if not isinstance(self.denominator, AffinePolynomial):
            raise InputError(
                f"the denominator must be an AffinePolynomial, got "
                f"{type(self.denominator).__name__}: build it with AffinePolynomial(...)"
            )
        if self.numerator.shape != (len(outputs), len(inputs)):
            q, r = self.numerator.shape
            raise InputError(
                f"the numerator is {q} x {r} but the family has {len(outputs)} outputs and "
                f"{len(inputs)} inputs: give [outputs][inputs][coefficients]"
            )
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
        for i, out in enumerate(outputs):
            for j, inp in enumerate(inputs):
                deg = _effective_degree(self.numerator.entry(i, j))
                if deg > self.denominator.degree:
                    raise InputError(
                        f"the numerator entry [{out}, {inp}] (output {i}, input {j}) reaches "
                        f"degree {deg} but the denominator has degree {self.denominator.degree}: "
                        "every entry must be proper (drop leading numerator terms or raise the "
                        "denominator order)"
                    )
        if self.bound is not None:
            object.__setattr__(self, "bound", _bound(self.bound, len(outputs), len(inputs)))
        for label, value in (("name", self.name), ("description", self.description)):
            if value is not None and not isinstance(value, str):
                raise InputError(f"family.{label} must be a string, got {type(value).__name__}")

    # ------------------------------------------------------------------ description
    def summary(self) -> str:
        """One line: domain, channels, degrees, coordinates.

        Examples
        --------
        >>> from intervalsysid.interval.mimo_examples import mimo_example
        >>> mimo_example().summary()  # doctest: +ELLIPSIS
        "MIMO family 'mimo_example' in z (dt = 0.1 s): 3 outputs x 2 inputs, numerator ..."
        """
        num, den = self.numerator, self.denominator
        where = f"z (dt = {self.dt:g} s)" if self.domain == "z" else "s"
        label = "MIMO family" if self.name is None else f"MIMO family {self.name!r}"
        q, r = self.shape
        return (
            f"{label} in {where}: {q} output{'s' * (q != 1)} x {r} input{'s' * (r != 1)}, "
            f"numerator degree {num.degree} with {num.n_params} coordinates, shared "
            f"denominator degree {den.degree} with {den.n_params}"
        )

    def __repr__(self) -> str:
        return f"<MIMOFamily: {self.summary()}>"

    def _display_rows(self) -> list[tuple[str, str]]:
        rows = [
            ("name", self.name or "(unnamed)"),
            ("domain", f"z, dt = {self.dt:g} s" if self.domain == "z" else "s"),
            ("outputs", ", ".join(self.outputs)),
            ("inputs", ", ".join(self.inputs)),
            (
                "numerator",
                f"{self.shape[0]} x {self.shape[1]}, degree {self.numerator.degree}, "
                f"{self.numerator.n_params} coordinates",
            ),
            (
                "shared denominator",
                f"degree {self.denominator.degree}, {self.denominator.n_params} coordinates",
            ),
        ]
        if self.description:
            rows.append(("description", self.description))
        return rows

    @property
    def shape(self) -> tuple[int, int]:
        """``(q, r)``: number of outputs and of inputs."""
        return len(self.outputs), len(self.inputs)

    @property
    def n_params(self) -> tuple[int, int]:
        """``(k_numerator, k_denominator)``."""
        return self.numerator.n_params, self.denominator.n_params

    @property
    def bound_matrix(self) -> NDArray[np.float64] | None:
        """The bound as a ``(q, r)`` array (a constant repeated), or None."""
        if self.bound is None:
            return None
        return np.broadcast_to(np.asarray(self.bound, dtype=float), self.shape).copy()

    def _index(self, key: int | str, names: tuple[str, ...], what: str) -> int:
        if isinstance(key, str):
            if key not in names:
                raise InputError(
                    f"no {what} named {key!r} (the {what}s are {', '.join(names)}): pick one"
                )
            return names.index(key)
        if isinstance(key, bool) or not isinstance(key, (int, np.integer)):
            raise InputError(f"{what} must be an index or a name, got {type(key).__name__}")
        if not 0 <= int(key) < len(names):
            raise InputError(
                f"{what} index {key} is out of range: the family has {len(names)} {what}s"
            )
        return int(key)

    def entry(self, output: int | str, input: int | str) -> AffineFamily:
        """The SISO family from ``input`` to ``output`` (indices or names).

        Its numerator basis is ``basis[:, i, j, :]`` with the numerator box, and its
        denominator is the shared one: an :class:`~intervalsysid.interval.family.AffineFamily`
        every SISO analysis accepts.
        """
        i = self._index(output, self.outputs, "output")
        j = self._index(input, self.inputs, "input")
        label = f"{self.outputs[i]} <- {self.inputs[j]}"
        name = label if self.name is None else f"{self.name}: {label}"
        return AffineFamily(
            self.domain, self.dt, self.numerator.entry(i, j), self.denominator, name
        )

    def points(
        self, frequency_hz: ArrayLike | None = None, omega: ArrayLike | None = None
    ) -> NDArray[np.complex128]:
        """Boundary points at the frequencies (Hz, or ``omega`` in rad/s): ``exp(j 2 pi f dt)``
        for z, ``j 2 pi f`` for s."""
        return self.entry(0, 0).points(frequency_hz, omega)

    def center(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Coordinates of the box centre ``(a_c, b_c)``."""
        return self.numerator.center, self.denominator.center

    def member(self, a: ArrayLike, b: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Numerator ``(..., q, r, M + 1)`` and denominator ``(..., n + 1)`` coefficients."""
        return self.numerator.coefficients(a), self.denominator.coefficients(b)

    def frequency_response(
        self,
        a: ArrayLike,
        b: ArrayLike,
        frequency_hz: ArrayLike | None = None,
        omega: ArrayLike | None = None,
    ) -> NDArray[np.complex128]:
        """Frequency response of one member (or a stack), shape ``(..., F, q, r)``.

        The grid in Hz (``frequency_hz``) or rad/s (``omega``).  For ``"s"`` both polynomials
        are evaluated in ``s / w0`` (the frequency scaling of the SISO family), which changes
        no quotient.
        """
        fam, w0 = frequency_scaled_mimo(self)
        num, den = fam.member(a, b)
        x = self.points(frequency_hz, omega) / w0
        radius = float(np.max(np.abs(x), initial=0.0))
        bounds = [
            AffinePolynomial(np.abs(num.reshape(-1, num.shape[-1])).max(axis=0)),
            AffinePolynomial(np.abs(np.atleast_2d(den)).max(axis=0)),
        ]
        check_terms(bounds, radius, "the frequency response", fam.domain, w0)
        with np.errstate(divide="ignore", invalid="ignore"):
            g = polyval(num, x) / polyval(den, x)[..., None, None, :]
        return np.moveaxis(g, -1, -3)

    def vertex_members(
        self, max_members: int = MAX_VERTICES
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Coordinates ``(A, B)`` of every joint-box vertex (refused above ``max_members``)."""
        return self.entry(0, 0).vertex_members(max_members)

    def sample_members(
        self, n: int, seed: int = 0
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``n`` seeded uniform members of the joint box: coordinates ``(A, B)``."""
        return self.entry(0, 0).sample_members(n, seed)

    # ------------------------------------------------------------------ JSON
    @classmethod
    def from_dict(cls, data: Any) -> MIMOFamily:
        """Validate and build a MIMO family from the JSON layout (module docstring).

        Examples
        --------
        >>> MIMOFamily.from_dict({"domain": "s", "inputs": ["u"], "numerator": [[[1.0]]],
        ...                       "denominator": [1.0, 1.0]})  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        ...
        intervalsysid.errors.InputError: family gives 'inputs' but not 'outputs': ...
        """
        if not isinstance(data, Mapping):
            raise InputError(
                "a family must be a JSON object with domain, dt, inputs, outputs, numerator and "
                f"denominator, got {type(data).__name__}"
            )
        for have, need in (("inputs", "outputs"), ("outputs", "inputs")):
            if have in data and need not in data:
                raise InputError(
                    f"family gives {have!r} but not {need!r}: a MIMO family needs both (or "
                    "neither, for a single-input single-output family)"
                )
        domain, dt = _parse_domain(data, "family")
        inputs = _names(data["inputs"], "family.inputs")
        outputs = _names(data["outputs"], "family.outputs")
        for key in ("numerator", "denominator"):
            if key not in data:
                raise InputError(f"family has no {key!r}: give {{nominal, basis, lower, upper}}")
        num = AffineMatrixPolynomial.from_dict(
            data["numerator"], "family.numerator", len(outputs), len(inputs)
        )
        den = AffinePolynomial.from_dict(data["denominator"], "family.denominator")
        for key in ("name", "description"):
            if data.get(key) is not None and not isinstance(data[key], str):
                raise InputError(
                    f"family.{key} must be a string, got {type(data[key]).__name__}: fix it"
                )
        bound = None if data.get("bound") is None else _bound(data["bound"], *num.shape)
        return cls(
            domain, dt, inputs, outputs, num, den, bound, data.get("name"), data.get("description")
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary in the MIMO family format (round trip exact)."""
        out: dict[str, Any] = {} if self.name is None else {"name": self.name}
        out.update(
            domain=self.domain,
            dt=self.dt,
            inputs=list(self.inputs),
            outputs=list(self.outputs),
            numerator=self.numerator.to_dict(),
            denominator=self.denominator.to_dict(),
        )
        if self.bound is not None:
            out["bound"] = (
                float(self.bound) if np.ndim(self.bound) == 0 else np.asarray(self.bound).tolist()
            )
        if self.description is not None:
            out["description"] = self.description
        return out


def frequency_scaled_mimo(family: MIMOFamily) -> tuple[MIMOFamily, float]:
    """``(scaled family, w0)``: numerator and denominator in ``s / w0`` over ``w0^n``.

    ``w0`` comes from the nominal denominator (as for the SISO family), ``n`` is its degree;
    every quotient and both boxes are unchanged.  A ``"z"`` family is returned as it is.

    Examples
    --------
    >>> fam = MIMOFamily("s", None, ["u"], ["y"], AffineMatrixPolynomial([[[1000.0]]]),
    ...                  AffinePolynomial([1.0, 110.0, 1000.0]))
    >>> scaled, w0 = frequency_scaled_mimo(fam)
    >>> round(w0, 6), scaled.numerator.nominal.round(6).tolist()
    (31.622777, [[[1.0]]])
    """
    if family.domain != "s":
        return family, 1.0
    w0 = polynomial_scale(family.denominator)
    if w0 == 1.0:
        return family, 1.0
    n = family.denominator.degree
    num = family.numerator
    den = family.denominator
    num_s = replace(
        num,
        nominal=scale_coefficients(num.nominal, w0, n),
        basis=scale_coefficients(num.basis, w0, n),
    )
    den_s = replace(
        den,
        nominal=scale_coefficients(den.nominal, w0, n),
        basis=scale_coefficients(den.basis, w0, n),
    )
    return replace(family, numerator=num_s, denominator=den_s), w0


# ---------------------------------------------------------------------------- the controller
@dataclass(frozen=True, eq=False, repr=False)
class MIMOController(Display):
    """A fixed MIMO controller ``K = P / c``: an ``r x q`` polynomial matrix over one denominator.

    ``K`` maps the plant's ``q`` outputs to its ``r`` inputs (negative feedback, ``u = -K y``
    as for the SISO :class:`~intervalsysid.interval.family.Controller`).  The JSON layout::

        {"domain": "z", "dt": 0.1,
         "inputs": ["y1", "y2", "y3"], "outputs": ["u1", "u2"],   (optional)
         "numerator": [[[...], [...], [...]], [[...], [...], [...]]],   [outputs][inputs][coeffs]
         "denominator": [...]}

    The controller's inputs are the plant's outputs and its outputs the plant's inputs; if
    named, the names must match the family's in order.  One common denominator: write a
    controller with different entry denominators over their product (or least common
    multiple).

    Examples
    --------
    >>> k = MIMOController.from_dict({"domain": "s", "numerator": [[[2.0], [0.0]]],
    ...                               "denominator": [1.0, 1.0]})
    >>> k.shape, k.to_dict()["numerator"]
    ((1, 2), [[[2.0], [0.0]]])
    """

    domain: Domain
    dt: float | None
    numerator: NDArray[np.float64]
    denominator: NDArray[np.float64]
    inputs: tuple[str, ...] | None = None
    outputs: tuple[str, ...] | None = None

    def __post_init__(self) -> None:
        _check_domain(self.domain, self.dt, "controller")
        if self.dt is not None:
            object.__setattr__(self, "dt", float(self.dt))
        floor = 1 / MAX_MAGNITUDE
        try:
            num = np.asarray(self.numerator, dtype=float)
        except (TypeError, ValueError):
            raise InputError(
                "controller.numerator must be numbers [outputs][inputs][coefficients] with "
                "entries of one length: fix its nesting (pad with leading zeros)"
            ) from None
        if num.ndim != 3 or num.size == 0:
            raise InputError(
                f"controller.numerator must have shape (outputs, inputs, coefficients), got "
                f"{num.shape}: give [outputs][inputs][coefficients]"
            )
        rows, cols = num.shape[:2]
        if rows > MAX_CHANNELS or cols > MAX_CHANNELS:
            raise InputError(
                f"the controller is {rows} x {cols}, above the limit of {MAX_CHANNELS} channels: "
                "analyse a subsystem with fewer channels"
            )
        num = _matrix(num.tolist(), "controller.numerator", rows, cols, "output", "input", floor)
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
        if num.shape[2] > MAX_DEGREE + 1:
            raise InputError(
                f"controller.numerator entries have {num.shape[2]} coefficients, above the limit "
                f"of {MAX_DEGREE + 1}: lower the controller order"
            )
        object.__setattr__(self, "numerator", _readonly(num))
        object.__setattr__(self, "denominator", _readonly(den))
        for key, count in (("inputs", cols), ("outputs", rows)):
            names = getattr(self, key)
            if names is None:
                continue
            names = _names(names, f"controller.{key}")
            if len(names) != count:
                raise InputError(
                    f"controller.{key} names {len(names)} channels but the numerator has "
                    f"{count} {'columns' if key == 'inputs' else 'rows'}: give one name per "
                    f"{key[:-1]} ([outputs][inputs][coefficients])"
                )
            object.__setattr__(self, key, names)

    def __repr__(self) -> str:
        r, q = self.shape
        deg = self.denominator.size - 1
        return f"<MIMOController: {r} x {q} in {self.domain}, denominator degree {deg}>"

    def _display_rows(self) -> list[tuple[str, str]]:
        r, q = self.shape
        rows = [
            ("domain", f"z, dt = {self.dt:g} s" if self.domain == "z" else "s"),
            ("shape", f"{r} outputs x {q} inputs"),
            ("denominator", str(self.denominator.tolist())),
        ]
        for key in ("inputs", "outputs"):
            names = getattr(self, key)
            if names is not None:
                rows.append((key, ", ".join(names)))
        return rows

    @property
    def shape(self) -> tuple[int, int]:
        """``(r, q)``: controller outputs (plant inputs) and controller inputs (plant outputs)."""
        return int(self.numerator.shape[0]), int(self.numerator.shape[1])

    @classmethod
    def from_siso(cls, controller: Controller) -> MIMOController:
        """The ``1 x 1`` MIMO controller of a SISO one (same coefficients)."""
        return cls(
            controller.domain,
            controller.dt,
            np.asarray(controller.numerator)[None, None, :],
            controller.denominator,
        )

    @classmethod
    def from_dict(cls, data: Any) -> MIMOController:
        """Validate ``{"domain", "dt", "numerator": [[[...]]], "denominator": [...]}``."""
        if not isinstance(data, Mapping):
            raise InputError(
                "a controller must be a JSON object with domain, dt, numerator, denominator, "
                f"got {type(data).__name__}"
            )
        domain, dt = _parse_domain(data, "controller")
        for key in ("numerator", "denominator"):
            if key not in data:
                raise InputError(f"controller has no {key!r}: give its coefficients")
        raw = _as_list(data["numerator"])
        if (
            not isinstance(raw, (list, tuple))
            or not raw
            or not isinstance(_as_list(raw[0]), (list, tuple))
        ):
            raise InputError(
                "controller.numerator of a MIMO controller must be [outputs][inputs][coefficients]"
                ", a list of rows of coefficient lists: fix its nesting"
            )
        rows, cols = len(raw), len(_as_list(raw[0]))
        if rows > MAX_CHANNELS or cols > MAX_CHANNELS:
            raise InputError(
                f"the controller is {rows} x {cols}, above the limit of {MAX_CHANNELS} channels: "
                "analyse a subsystem with fewer channels"
            )
        num = _matrix(raw, "controller.numerator", rows, cols, "output", "input")
        den = _number_list(data["denominator"], "controller.denominator", allow_empty=False)
        inputs = None if data.get("inputs") is None else _names(data["inputs"], "controller.inputs")
        outputs = (
            None if data.get("outputs") is None else _names(data["outputs"], "controller.outputs")
        )
        return cls(domain, dt, num, den, inputs, outputs)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary (round trip exact)."""
        out: dict[str, Any] = {"domain": self.domain, "dt": self.dt}
        if self.inputs is not None:
            out["inputs"] = list(self.inputs)
        if self.outputs is not None:
            out["outputs"] = list(self.outputs)
        out["numerator"] = self.numerator.tolist()
        out["denominator"] = [float(c) for c in self.denominator]
        return out

    def check_family(self, family: MIMOFamily) -> None:
        """Raise InputError unless the controller closes a loop around ``family``.

        Same domain and ``dt`` (relative tolerance 1e-9), ``r x q`` for a ``q x r`` plant, and
        (if named) inputs equal to the plant's outputs and outputs equal to its inputs.
        """
        if self.domain != family.domain:
            raise InputError(
                f"the controller is in domain {self.domain!r} but the family is in "
                f"{family.domain!r}: give a controller of the family's domain"
            )
        if family.domain == "z":
            assert self.dt is not None and family.dt is not None
            if not math.isclose(self.dt, family.dt, rel_tol=1e-9, abs_tol=0.0):
                raise InputError(
                    f"the controller's dt = {self.dt:g} s differs from the family's "
                    f"dt = {family.dt:g} s: discretise the controller at the family's sampling "
                    "period"
                )
        q, r = family.shape
        if self.shape != (r, q):
            raise InputError(
                f"the controller is {self.shape[0]} x {self.shape[1]} but the plant has {q} "
                f"outputs and {r} inputs: the controller must be {r} x {q}, from the plant's "
                "outputs to its inputs ([plant inputs][plant outputs][coefficients])"
            )
        for key, want, what in (
            ("inputs", family.outputs, "the plant's outputs"),
            ("outputs", family.inputs, "the plant's inputs"),
        ):
            names = getattr(self, key)
            if names is not None and tuple(names) != tuple(want):
                raise InputError(
                    f"controller.{key} {list(names)} differ from {what} {list(want)}: name them "
                    "alike, in the same order"
                )


def _read_family(data: Any) -> MIMOFamily:
    return MIMOFamily.from_dict(data)


def _read_controller(data: Any) -> MIMOController:
    return MIMOController.from_dict(data)


# family.load_family and family.load_controller read MIMO files through these readers
# (registered here, so that family.py need not import this module: no import cycle).
_MIMO_READERS.update(family=_read_family, controller=_read_controller)
