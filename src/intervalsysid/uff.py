"""Universal File Format (``.uff``, ``.unv``) time records: data-set 58, read with pyuff.

A test lab's acquisition software exports each measured channel as one data-set 58
("function at nodal DOF") record.  The records read here are *time responses* (function
type 1), evenly sampled and real, one record per channel; FRFs, spectra and the other
data-set types in the same file are left alone.

Channels are chosen by *specs*, as for the other formats (``docs/identification.md``,
"Data files"):

- a **name**: the record's ID line 1 (``id1``, the first of its five free-text lines, where
  exporters put the channel's name), compared after stripping blanks;
- or a **number**: the record's position among the file's data-set 58 records, from 1, in
  file order (what a UFF viewer lists).

A name wins over a number (a record named ``"3"`` is chosen by ``3``); a name that several
records share must be chosen by number.  The sampling period is the records' abscissa
increment (``abscissa_inc``; an uneven abscissa is accepted when its steps are uniform), and
every chosen record must have the same length and sampling period.

pyuff is imported on first use, so that ``import intervalsysid`` stays quick.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .errors import InputError
from .files import check_input_file

__all__ = ["UFFChannel", "read_uff", "uff_channels"]

TIME_RESPONSE = 1
"""Function type of a time response (data-set 58, record 6, field 1)."""

# Relative difference of two records' abscissa increments taken as the same sampling period:
# ASCII records print it with six significant digits (E13.5), so equal periods agree to 5e-6.
_DT_TOLERANCE = 1e-5

# Relative spread of the steps of an uneven abscissa accepted as uniform sampling.
_STEP_TOLERANCE = 1e-3

_FUNCTION_TYPES = {
    0: "general or unknown",
    1: "time response",
    2: "auto spectrum",
    3: "cross spectrum",
    4: "frequency response function",
    5: "transmissibility",
    6: "coherence",
    9: "power spectral density",
}


@dataclass(frozen=True)
class UFFChannel:
    """One data-set 58 record of a UFF file (its header).

    Attributes
    ----------
    number : int
        Position among the file's data-set 58 records, from 1.
    name : str
        ID line 1 (``id1``), stripped; ``""`` when the exporter left it empty or ``NONE``.
    description : str
        ID line 2 (``id2``), stripped.
    node, direction : int
        Response node and direction (``rsp_node``, ``rsp_dir``).
    function_type : int
        1 for a time response (the only kind :func:`read_uff` reads).
    points : int
        Number of samples.
    dt : float or None
        Sampling period in seconds: the abscissa increment, or the uniform step of an uneven
        abscissa; None when the abscissa is not uniform.
    """

    number: int
    name: str
    description: str
    node: int
    direction: int
    function_type: int
    points: int
    dt: float | None

    @property
    def label(self) -> str:
        """The channel's name in the record (``name``, or ``record N`` without one)."""
        return self.name or f"record {self.number}"

    def describe(self) -> str:
        """``3 'acc2'`` (number and name), for messages."""
        return f"{self.number} {self.name!r}" if self.name else str(self.number)


def _pyuff() -> Any:
    try:
        import pyuff
    except ImportError:
        raise InputError(
            "reading UFF/UNV files needs the package pyuff, which is not installed: "
            "pip install pyuff"
        ) from None
    return pyuff


def _text(value: Any) -> str:
    text = str(value or "").strip()
    return "" if text.upper() == "NONE" else text


def _uniform_step(x: NDArray[np.float64]) -> float | None:
    if x.size < 2 or not np.all(np.isfinite(x)):
        return None
    steps = np.diff(x)
    mean = float((x[-1] - x[0]) / (x.size - 1))
    if mean <= 0 or np.max(np.abs(steps - mean)) > _STEP_TOLERANCE * mean:
        return None
    return mean


def _channel(number: int, header: dict[str, Any]) -> UFFChannel:
    points = int(header.get("num_pts") or 0)
    dt: float | None = None
    if int(header.get("abscissa_spacing") or 0) == 1:
        inc = float(header.get("abscissa_inc") or 0.0)
        dt = inc if math.isfinite(inc) and inc > 0 else None
    elif "x" in header:
        dt = _uniform_step(np.asarray(header["x"], dtype=float))
    return UFFChannel(
        number=number,
        name=_text(header.get("id1")),
        description=_text(header.get("id2")),
        node=int(header.get("rsp_node") or 0),
        direction=int(header.get("rsp_dir") or 0),
        function_type=int(header.get("func_type") or 0),
        points=points,
        dt=dt,
    )


class _File:
    """A UFF file opened with pyuff: its data-set 58 records, every pyuff error one line."""

    def __init__(self, path: Path) -> None:
        self.path = path
        pyuff = _pyuff()
        try:
            self.uff = pyuff.UFF(str(path))
            types = [int(t) for t in self.uff.get_set_types()]
        except Exception as exc:  # pyuff raises bare Exceptions
            raise self._unreadable(exc) from None
        self.indices = [i for i, t in enumerate(types) if t == 58]
        if not self.indices:
            kinds = ", ".join(str(t) for t in sorted(set(types))) or "none"
            raise InputError(
                f"'{path.name}' holds no data-set 58 records (data-set types: {kinds}): "
                "export the measured time records as data-set 58 (function at nodal DOF)"
            )

    def _unreadable(self, exc: BaseException) -> InputError:
        why = " ".join(str(exc).split())[:200] or type(exc).__name__
        return InputError(
            f"cannot read '{self.path.name}' as a universal file ({why}): check that it is "
            "a UFF/UNV file with data-set 58 records"
        )

    def read(self, index: int, header_only: bool) -> dict[str, Any]:
        try:
            out = self.uff.read_sets(index, header_only=header_only)
        except Exception as exc:
            raise self._unreadable(exc) from None
        if not isinstance(out, dict):
            raise self._unreadable(TypeError(f"record {index + 1} did not parse"))
        return out

    def channels(self) -> list[UFFChannel]:
        return [_channel(k + 1, self.read(i, True)) for k, i in enumerate(self.indices)]


def uff_channels(path: str | os.PathLike[str]) -> list[UFFChannel]:
    """The data-set 58 records of a UFF file: number, name, node, type, length, dt.

    Raises
    ------
    InputError
        Missing or unreadable file, or a file without data-set 58 records.

    Examples
    --------
    >>> import tempfile, pathlib, numpy as np, pyuff
    >>> f = pathlib.Path(tempfile.mkdtemp()) / "rec.uff"
    >>> t = np.arange(8) * 0.01
    >>> pyuff.UFF(str(f)).write_sets([
    ...     pyuff.prepare_58(binary=0, id1=name, func_type=1, rsp_node=k + 1, rsp_dir=3,
    ...                      ref_node=1, ref_dir=3, data=np.sin(t * (k + 1)), x=t,
    ...                      abscissa_spacing=1, abscissa_spec_data_type=17,
    ...                      ordinate_spec_data_type=12, orddenom_spec_data_type=13)
    ...     for k, name in enumerate(["force", "acc1"])], mode="add")
    >>> [(c.number, c.name, c.points, c.dt) for c in uff_channels(f)]
    [(1, 'force', 8, 0.01), (2, 'acc1', 8, 0.01)]
    """
    p = check_input_file(path, "data file")
    return _File(p).channels()


def _listing(channels: Sequence[UFFChannel], limit: int = 12) -> str:
    shown = ", ".join(c.describe() for c in channels[:limit])
    more = len(channels) - limit
    return shown + (f" and {more} more" if more > 0 else "")


def _pick(spec: str, role: str, channels: Sequence[UFFChannel], name: str) -> UFFChannel:
    key = spec.strip()
    named = [c for c in channels if c.name == key]
    if len(named) == 1:
        return named[0]
    if len(named) > 1:
        numbers = ", ".join(str(c.number) for c in named)
        raise InputError(
            f"{len(named)} records of '{name}' are named {key!r} (records {numbers}): "
            f"choose the {role} by number, e.g. --{role} {named[0].number}"
        )
    if key.isdigit():
        number = int(key)
        if 1 <= number <= len(channels):
            return channels[number - 1]
        raise InputError(
            f"--{role} {key}: '{name}' has data-set 58 records 1 to {len(channels)}: "
            "choose one of them"
        )
    raise InputError(
        f"no record named {key!r} in '{name}' for the {role} (records: {_listing(channels)}): "
        f"choose the {role} by the record's ID line 1 or its number, e.g. --{role} 1"
    )


def _check_time_record(channel: UFFChannel, name: str) -> None:
    if channel.function_type != TIME_RESPONSE:
        kind = _FUNCTION_TYPES.get(channel.function_type, "not a time response")
        raise InputError(
            f"record {channel.describe()} of '{name}' is function type "
            f"{channel.function_type} ({kind}), not a time response (type 1): choose the "
            "time records of the measurement"
        )
    if channel.dt is None:
        raise InputError(
            f"record {channel.describe()} of '{name}' is not sampled uniformly (no positive "
            "abscissa increment): resample it to a uniform time grid first"
        )


def read_uff(
    path: str | os.PathLike[str], inputs: Sequence[str], outputs: Sequence[str]
) -> tuple[NDArray[np.float64], NDArray[np.float64], tuple[str, ...], tuple[str, ...], float]:
    """Input and output channels of a UFF file: ``(u, y, input_names, output_names, dt)``.

    :func:`~intervalsysid.data.load_data` calls this for ``.uff`` and ``.unv`` files (and
    makes the :class:`~intervalsysid.data.IOData`); ``inputs`` and ``outputs`` are specs
    (record names or numbers, see the module docstring).

    Raises
    ------
    InputError
        An unknown or ambiguous spec, a chosen record that is not an evenly sampled real
        time response, or chosen records of different lengths or sampling periods.

    Examples
    --------
    >>> import tempfile, pathlib, numpy as np, pyuff
    >>> f = pathlib.Path(tempfile.mkdtemp()) / "rec.uff"
    >>> t = np.arange(6) * 0.02
    >>> pyuff.UFF(str(f)).write_sets([
    ...     pyuff.prepare_58(binary=0, id1=name, func_type=1, rsp_node=k + 1, rsp_dir=3,
    ...                      ref_node=1, ref_dir=3, data=np.cos(t * k), x=t,
    ...                      abscissa_spacing=1, abscissa_spec_data_type=17,
    ...                      ordinate_spec_data_type=12, orddenom_spec_data_type=13)
    ...     for k, name in enumerate(["force", "acc1", "acc2"])], mode="add")
    >>> u, y, u_names, y_names, dt = read_uff(f, ["force"], ["3", "acc1"])
    >>> u.shape, y.shape, u_names, y_names, dt
    ((6, 1), (6, 2), ('force',), ('acc2', 'acc1'), 0.02)
    """
    p = check_input_file(path, "data file")
    uff = _File(p)
    channels = uff.channels()
    chosen = {
        role: [_pick(s, role, channels, p.name) for s in specs]
        for role, specs in (("input", inputs), ("output", outputs))
    }
    every = chosen["input"] + chosen["output"]
    for channel in every:
        _check_time_record(channel, p.name)
    if len({c.points for c in every}) > 1:
        sizes = ", ".join(f"{c.describe()}: {c.points}" for c in every)
        raise InputError(
            f"the chosen records of '{p.name}' have different lengths ({sizes} samples): "
            "choose channels of one measurement, with the same number of samples"
        )
    dts = [c.dt for c in every if c.dt is not None]
    dt = dts[0]
    if any(abs(d - dt) > _DT_TOLERANCE * dt for d in dts):
        periods = ", ".join(f"{c.describe()}: {c.dt:g} s" for c in every)
        raise InputError(
            f"the chosen records of '{p.name}' have different sampling periods ({periods}): "
            "choose channels sampled at the same rate, or resample them first"
        )

    def values(channel: UFFChannel) -> NDArray[np.float64]:
        data = np.asarray(uff.read(uff.indices[channel.number - 1], False).get("data"))
        if np.iscomplexobj(data):
            raise InputError(
                f"record {channel.describe()} of '{p.name}' holds complex values: a time "
                "response is real; choose the time records of the measurement"
            )
        out = np.asarray(data, dtype=float).reshape(-1)
        if out.size != channel.points:
            raise uff._unreadable(ValueError(f"record {channel.number} has {out.size} values"))
        return out

    # A file's record names may repeat: a repeated name becomes "name (record N)".
    counts: dict[str, int] = {}
    for c in channels:
        counts[c.label] = counts.get(c.label, 0) + 1

    def label(channel: UFFChannel) -> str:
        if counts[channel.label] > 1:
            return f"{channel.label} (record {channel.number})"
        return channel.label

    cache: dict[int, NDArray[np.float64]] = {}
    columns = {}
    for role, picked in chosen.items():
        cols = []
        for c in picked:
            if c.number not in cache:
                cache[c.number] = values(c)
            cols.append(cache[c.number])
        columns[role] = np.column_stack(cols)
    return (
        columns["input"],
        columns["output"],
        tuple(label(c) for c in chosen["input"]),
        tuple(label(c) for c in chosen["output"]),
        float(dt),
    )
