"""JSON-ready values: plain Python numbers, complex as ``[re, im]``, non-finite as ``None``.

Shared by the analysis (:mod:`intervalsysid.interval`) and the run record
(:mod:`intervalsysid.record`); it knows nothing of either.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import fields, is_dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .errors import InputError
from .files import check_input_file

__all__ = [
    "MAX_JSON_BYTES",
    "complex_list",
    "complex_pair",
    "float_list",
    "float_or_none",
    "jsonable",
    "read_json_file",
]

MAX_JSON_BYTES = 512 * 2**20
"""Largest JSON file read (a family, a controller, a ``result.json``)."""


def read_json_file(path: str | os.PathLike[str], what: str) -> Any:
    """The parsed content of a JSON file; every problem is a one-line InputError.

    Examples
    --------
    >>> read_json_file("/nonexistent/family.json", "family file")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    intervalsysid.errors.InputError: family file '/nonexistent/family.json' does not exist: ...
    """
    p = check_input_file(path, what, MAX_JSON_BYTES)
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot read {what} '{p}' ({exc}): check the file") from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(
            f"cannot read '{p.name}' as JSON (line {exc.lineno}, column {exc.colno}: "
            f"{exc.msg}): fix the syntax, or give a family file or a result.json"
        ) from None
    except RecursionError:
        raise InputError(f"{what} '{p}' is nested too deeply to be a valid file: fix it") from None


def float_or_none(x: Any) -> float | None:
    """A finite float, or None for NaN/inf (JSON has no non-finite numbers).

    Examples
    --------
    >>> float_or_none(np.float64(2.5)), float_or_none(np.inf)
    (2.5, None)
    """
    value = float(x)
    return value if math.isfinite(value) else None


def float_list(values: ArrayLike) -> list[float | None]:
    """A 1-D array as a list of finite floats or None.

    Examples
    --------
    >>> float_list(np.array([[1.5, np.nan]]))
    [1.5, None]
    """
    return [float_or_none(v) for v in np.asarray(values, dtype=float).ravel()]


def complex_pair(z: Any) -> list[float | None] | None:
    """A complex number as ``[re, im]`` (``None`` stays ``None``).

    Examples
    --------
    >>> complex_pair(1 - 2j), complex_pair(None)
    ([1.0, -2.0], None)
    """
    if z is None:
        return None
    zc = complex(z)
    return [float_or_none(zc.real), float_or_none(zc.imag)]


def complex_list(values: ArrayLike) -> list[list[float | None] | None]:
    """A 1-D complex array as a list of ``[re, im]`` pairs.

    Examples
    --------
    >>> complex_list([1 + 2j, 3])
    [[1.0, 2.0], [3.0, 0.0]]
    """
    return [complex_pair(z) for z in np.asarray(values, dtype=complex).ravel()]


def jsonable(obj: Any) -> Any:
    """Plain JSON-ready Python from numpy arrays and scalars, complex numbers, mappings,
    sequences and dataclasses (recursively).

    Examples
    --------
    >>> jsonable({"a": np.array([1.0, np.nan]), "b": 1 + 2j, "c": (np.int64(3), None)})
    {'a': [1.0, None], 'b': [1.0, 2.0], 'c': [3, None]}
    >>> jsonable(np.array([[1j, 2]]))
    [[[0.0, 1.0], [2.0, 0.0]]]
    """
    if obj is None or isinstance(obj, (bool, str)):
        return obj
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        return float_or_none(obj)
    if isinstance(obj, (complex, np.complexfloating)):
        return complex_pair(obj)
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist()) if obj.ndim else jsonable(obj.item())
    if is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: jsonable(getattr(obj, f.name)) for f in fields(obj)}
    if isinstance(obj, Mapping):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, Sequence):
        return [jsonable(v) for v in obj]
    raise TypeError(f"cannot convert {type(obj).__name__} to JSON")
