"""Settings files: every option of a command from TOML, the command line overriding it.

A settings file is flat TOML whose keys are the command's option names (``num_degree`` or
``num-degree``), e.g.::

    data = "experiment.csv"
    dt = 0.02
    order = 6
    num_degree = 5
    ranges = [[0.6, 1.0], [4.2, 4.5]]    # or "0.6:1.0,4.2:4.5"
    bound = 5e-8
    weighting = "sk"

Each run writes the settings it used to ``DIR/settings.toml`` (and to ``result.json``), so
``intervalsysid run --config DIR/settings.toml --out DIR2`` repeats it.
"""

from __future__ import annotations

import math
import os
import tomllib
from collections.abc import Iterable, Mapping
from typing import Any

import tomli_w

from .errors import InputError
from .files import check_input_file

MAX_SETTINGS_BYTES = 1 << 20
"""Largest settings file read (a settings file is a few hundred bytes)."""

__all__ = ["dump_toml", "read_settings", "settings_for_command"]


def read_settings(path: str | os.PathLike[str]) -> dict[str, Any]:
    """Parse a settings file.

    Raises
    ------
    InputError
        Missing file, malformed TOML, or a table where a flat key was expected.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> f = pathlib.Path(tempfile.mkdtemp()) / "s.toml"
    >>> _ = f.write_text('order = 6\\nweighting = "levy"\\n')
    >>> read_settings(f)
    {'order': 6, 'weighting': 'levy'}
    """
    p = check_input_file(path, "settings file", MAX_SETTINGS_BYTES)
    try:
        data = tomllib.loads(p.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise InputError(
            f"settings file '{p.name}' is not valid TOML ({exc}): fix it (keys like "
            "order = 6, strings in quotes)"
        ) from exc
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot read settings file '{p}' ({exc})") from exc
    except RecursionError:
        raise InputError(f"settings file '{p.name}' is nested too deeply: fix it") from None
    for key, value in data.items():
        if isinstance(value, dict):
            raise InputError(
                f"settings file '{p.name}' has a table [{key}]: settings are flat keys "
                "(order = 6, bound = 5e-8, ...)"
            )
    return data


def _ranges_text(value: Any, where: str) -> str:
    if isinstance(value, str):
        return value
    try:
        pairs = [(float(lo), float(hi)) for lo, hi in value]
    except (TypeError, ValueError):
        raise InputError(
            f'{where}: ranges must be "LO:HI,..." or a list of [lo, hi] pairs in Hz'
        ) from None
    return ",".join(f"{lo!r}:{hi!r}" for lo, hi in pairs)


_KIND_NAMES = {bool: "a boolean", int: "an integer", float: "a number", str: "a string"}

ORDER_KIND = "order"
"""The kind of ``--order`` where it also takes ``auto`` (``identify``, ``run``)."""


def _type_name(value: Any) -> str:
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, int):
        return "an integer"
    if isinstance(value, float):
        return "a number"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, list):
        return "an array"
    return f"a {type(value).__name__}"  # TOML dates and times


def _shown(value: Any) -> str:
    """A value as it is written in TOML (``true``, ``1979-05-27``, ``[6]``)."""
    iso = getattr(value, "isoformat", None)
    if callable(iso):
        return str(iso())
    try:
        return _toml_value(value)
    except (TypeError, ValueError):
        return repr(value)


def _check_kind(key: str, value: Any, kind: Any, multiple: bool, source: str) -> None:
    """Refuse a value of the wrong type (``order = 6.5``, ``order = true``, ``dt = 1979-05-27``)."""
    if multiple:
        if isinstance(value, str) or (
            isinstance(value, list) and all(isinstance(v, str) for v in value)
        ):
            return
        raise InputError(
            f"setting '{key}' in '{source}' must be a string or an array of strings, got "
            f'{_type_name(value)} ({_shown(value)}): e.g. {key} = "u" or {key} = ["u1", "u2"]'
        )
    if isinstance(kind, (list, tuple)):  # a choice
        if isinstance(value, str) and value in kind:
            return
        choices = ", ".join(f'"{c}"' for c in kind)
        raise InputError(
            f"setting '{key}' in '{source}' must be one of {choices}, got {_shown(value)}"
        )
    if kind == ORDER_KIND:  # an integer, or "auto" (the stabilisation diagram's order)
        if value == "auto" or (isinstance(value, int) and not isinstance(value, bool)):
            return
        raise InputError(
            f"setting '{key}' in '{source}' must be an integer, got {_type_name(value)} "
            f'({_shown(value)}): fix the value (or order = "auto")'
        )
    if kind is int:
        ok = isinstance(value, int) and not isinstance(value, bool)
    elif kind is float:
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
    elif kind is bool:
        ok = isinstance(value, bool)
    elif kind is str:
        ok = isinstance(value, str)
    else:
        return
    if not ok:
        raise InputError(
            f"setting '{key}' in '{source}' must be {_KIND_NAMES[kind]}, got "
            f"{_type_name(value)} ({_shown(value)}): fix the value"
        )


def settings_for_command(
    data: Mapping[str, Any],
    options: Mapping[str, str],
    multiple: Iterable[str],
    source: str,
    kinds: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """Map settings-file keys onto a command's parameter names (a click ``default_map``).

    Parameters
    ----------
    data : mapping
        Parsed settings.
    options : mapping
        Accepted key (option name with ``_`` or ``-``, or parameter name) -> parameter name.
    multiple : iterable of str
        Parameters that take several values (a string becomes a one-item list).
    source : str
        The file, for messages.
    kinds : mapping, optional
        Parameter name -> the type its value must have: ``int``, ``float``, ``bool``,
        ``str``, or a tuple of the accepted strings.

    Raises
    ------
    InputError
        An unknown key (naming the valid ones), a key given twice under two spellings, or a
        value of the wrong type.

    Examples
    --------
    >>> settings_for_command({"num-degree": 5}, {"num_degree": "num_degree"}, [], "s.toml",
    ...                      {"num_degree": int})
    {'num_degree': 5}
    >>> settings_for_command({"num_degree": 5.5}, {"num_degree": "num_degree"}, [], "s.toml",
    ...                      {"num_degree": int})  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    intervalsysid.errors.InputError: setting 'num_degree' in 's.toml' must be an integer, ...
    """
    multi = set(multiple)
    out: dict[str, Any] = {}
    given: dict[str, str] = {}
    for key, value in data.items():
        name = options.get(key) or options.get(key.replace("-", "_"))
        if name is None:
            valid = ", ".join(sorted({k for k in options if "-" not in k}))
            raise InputError(f"unknown setting '{key}' in '{source}': valid settings are {valid}")
        if name in given:
            raise InputError(
                f"settings '{given[name]}' and '{key}' in '{source}' are the same setting: "
                "keep one of them"
            )
        given[name] = key
        if name == "ranges":
            value = _ranges_text(value, source)
        elif kinds is not None:
            _check_kind(key, value, kinds.get(name), name in multi, source)
        if name in multi and isinstance(value, str):
            value = [value]
        out[name] = value
    return out


def _writable(text: str) -> str:
    # A lone surrogate (from undecodable bytes in a file name) is not text: neither UTF-8 nor
    # TOML can hold it.
    return "".join("\ufffd" if 0xD800 <= ord(ch) <= 0xDFFF else ch for ch in text)


def _toml_value(value: Any) -> str:
    r"""One TOML value on one line, written by ``tomli_w`` (arrays inline, for readability).

    tomli_w does the escaping (every control character, quotes, backslashes) and the
    number formatting; only the layout of arrays is ours: ``[0.6, 1.0]`` on the key's line
    rather than one element per line.

    Examples
    --------
    >>> print(_toml_value('a"b\nc' + chr(1)), _toml_value([["u", 1.5], [True]]))
    "a\"b\nc\u0001" [["u", 1.5], [true]]
    """
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, float) and not math.isfinite(value):
        raise ValueError("TOML settings must be finite")
    if isinstance(value, str):
        value = _writable(value)
    elif not isinstance(value, (bool, int, float)):
        raise TypeError(f"cannot write {type(value).__name__} to TOML")
    return tomli_w.dumps({"v": value}).removeprefix("v = ").removesuffix("\n")


def dump_toml(settings: Mapping[str, Any], header: str | None = None) -> str:
    """Flat TOML text of ``settings`` (``None`` values, meaning "the default", are left out).

    One ``key = value`` line per setting, values written by ``tomli_w`` (so any string,
    with newlines, control characters or quotes, reads back unchanged), after ``header``
    as ``#`` comment lines.

    Examples
    --------
    >>> print(dump_toml({"order": 6, "bound": 5e-08, "weighting": "sk", "dt": None}), end="")
    order = 6
    bound = 5e-08
    weighting = "sk"
    """
    lines = [f"# {line}" for line in (header or "").splitlines()]
    for key, value in settings.items():
        if value is None or (isinstance(value, (list, tuple)) and not value):
            continue
        lines.append(f"{key} = {_toml_value(value)}")
    return "\n".join(lines) + "\n"
