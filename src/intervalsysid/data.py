"""Measured input/output records: :class:`IOData`, its loaders and its checks.

A record is an input ``u`` (samples x inputs), an output ``y`` (samples x outputs), the
sampling period ``dt`` and channel names.  Files are CSV with a header row, NumPy
``.npz``, MATLAB ``.mat`` (v5/v7; v7.3 is HDF5 and is refused with the fix) or Universal
File Format ``.uff``/``.unv`` time records (data-set 58, :mod:`intervalsysid.uff`).

Channels are chosen by *specs*:

- CSV: a column name from the header, e.g. ``u`` or ``force``.
- ``.npz`` / ``.mat``: a variable name, optionally with 1-based columns as in MATLAB:
  ``robot_arm_dat:1``, ``flexible_structure_dat:3-30``, ``X:1+4``.  A vector or a whole
  matrix variable without columns gives all its columns; samples are the longer
  dimension of a matrix (channels may be stored in rows or in columns).
- ``.uff`` / ``.unv``: a record's ID line 1 (its channel name) or its number among the
  file's data-set 58 records, from 1: ``force``, ``3``.

Several specs (separated by commas, or given repeatedly) make a multi-channel input or
output.  Every problem a user can fix raises :class:`~intervalsysid.errors.InputError`.

Examples
--------
>>> import numpy as np
>>> d = IOData(u=np.ones((4, 1)) * [[1], [0], [0], [1]], y=np.zeros((4, 1)), dt=0.1)
>>> d.samples, d.inputs, d.outputs
(4, 1, 1)
"""

from __future__ import annotations

import codecs
import csv
import io
import os
import re
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .errors import InputError
from .files import check_input_file
from .interval._display import Display, number, text_rows
from .resources import check_memory, format_bytes

__all__ = ["IOData", "load_data", "parse_specs", "write_csv"]

# Relative spread of time steps accepted as uniform: covers times printed with a few
# digits (e.g. 1/1024 s written as 0.000977) and no real jitter.
_UNIFORM_TOLERANCE = 1e-3

_TIME_NAMES = ("t", "time")

MAGNITUDE_RANGE = (1e-100, 1e100)
"""Accepted peak magnitude of a channel: squares and products stay within double range."""

DT_RANGE = (1e-12, 1e12)
"""Accepted sampling period in seconds."""


@dataclass(frozen=True, repr=False)
class IOData(Display):
    """A validated input/output record.

    Parameters
    ----------
    u : array_like
        Input, shape ``(N, r)`` or ``(N,)``.
    y : array_like
        Output, shape ``(N, q)`` or ``(N,)``.
    dt : float
        Sampling period in seconds, finite and positive.
    input_names, output_names : tuple of str, optional
        Channel names (default ``u1, u2, ...`` / ``y1, ...``, or ``u`` / ``y`` for one).
    source : str, optional
        Where the record came from (a path, or the example that made it).

    Raises
    ------
    InputError
        For mismatched lengths, non-finite values, ``dt <= 0``, too few samples, an input
        that is zero or constant on some channel.

    Notes
    -----
    A python-control simulation (``control.TimeResponseData``) is read by
    :meth:`from_control`, which takes inputs, outputs, ``dt`` and names from it.

    Examples
    --------
    >>> d = IOData(u=[1.0, -1.0, 0.5], y=[0.0, 0.2, -0.1], dt=0.5, source="bench")
    >>> d
    <IOData: 3 samples x 1 input(s), 1 output(s), dt = 0.5 s, from bench>
    >>> print(d.summary())  # doctest: +NORMALIZE_WHITESPACE
    samples: 3 (1.5 s)
    dt: 0.5 s
    inputs: u
    outputs: y
    source: bench
    """

    u: NDArray[np.float64]
    y: NDArray[np.float64]
    dt: float
    input_names: tuple[str, ...] = field(default=())
    output_names: tuple[str, ...] = field(default=())
    source: str | None = None

    def __post_init__(self) -> None:
        for role in ("u", "y"):
            if type(getattr(self, role)).__name__ == "TimeResponseData":
                raise InputError(
                    f"{role} is a python-control TimeResponseData: read it with "
                    "IOData.from_control(response), which takes u, y, dt and the names from it"
                )
        u = _as_channels(self.u, "input")
        y = _as_channels(self.y, "output")
        if u.shape[0] != y.shape[0]:
            raise InputError(
                f"input has {u.shape[0]} samples but output has {y.shape[0]}: "
                "give input and output columns of the same length"
            )
        _check_samples(u.shape[0])
        try:
            dt = float(self.dt)
        except (TypeError, ValueError) as exc:
            raise InputError(
                f"sampling period {self.dt!r} is not a number: give --dt SECONDS"
            ) from exc
        if not np.isfinite(dt) or dt <= 0:
            raise InputError(f"sampling period dt = {dt!r} must be positive: give --dt SECONDS")
        if not (DT_RANGE[0] <= dt <= DT_RANGE[1]):
            raise InputError(
                f"sampling period dt = {dt:g} s is outside {DT_RANGE[0]:g} .. {DT_RANGE[1]:g} s: "
                "give --dt in seconds"
            )
        for name, arr in (("input", u), ("output", y)):
            bad = ~np.isfinite(arr)
            if bad.any():
                k, c = np.argwhere(bad)[0]
                raise InputError(
                    f"{name} has a non-finite value ({arr[k, c]}) at sample {k + 1}, "
                    f"channel {c + 1}: remove or interpolate missing samples first"
                )
        in_names = _names(self.input_names, u.shape[1], "u")
        out_names = _names(self.output_names, y.shape[1], "y")
        for role, arr, names in (("input", u, in_names), ("output", y, out_names)):
            for c, pk in enumerate(np.max(np.abs(arr), axis=0)):
                if pk > MAGNITUDE_RANGE[1] or (0 < pk < MAGNITUDE_RANGE[0]):
                    raise InputError(
                        f"{role} '{names[c]}' reaches {pk:.3g}, too close to the floating-point "
                        "limits for the least squares (its squares over- or underflow): "
                        f"rescale it to within {MAGNITUDE_RANGE[0]:g} .. {MAGNITUDE_RANGE[1]:g} "
                        "(e.g. other units)"
                    )
        for c in range(u.shape[1]):
            col = u[:, c]
            if not np.any(col):
                raise InputError(
                    f"input '{in_names[c]}' is zero everywhere: the record carries no "
                    "information about the system; choose the excited input column"
                )
            if np.ptp(col) <= 1e-12 * np.max(np.abs(col)):
                raise InputError(
                    f"input '{in_names[c]}' is constant: a constant input excites no "
                    "dynamics; use a record with a varying (e.g. random) input"
                )
        object.__setattr__(self, "u", u)
        object.__setattr__(self, "y", y)
        object.__setattr__(self, "dt", dt)
        object.__setattr__(self, "input_names", in_names)
        object.__setattr__(self, "output_names", out_names)

    @property
    def samples(self) -> int:
        """Number of samples ``N``."""
        return int(self.u.shape[0])

    @property
    def inputs(self) -> int:
        """Number of input channels ``r``."""
        return int(self.u.shape[1])

    @property
    def outputs(self) -> int:
        """Number of output channels ``q``."""
        return int(self.y.shape[1])

    @classmethod
    def from_control(
        cls,
        response: Any,
        *,
        inputs: Any = None,
        outputs: Any = None,
        dt: float | None = None,
        trace: int | None = None,
    ) -> IOData:
        """A record from a python-control simulation (``control.TimeResponseData``).

        Parameters
        ----------
        response : control.TimeResponseData
            From ``control.forced_response``, ``input_output_response``, ...: ``response.time``
            (uniform: the sampling period is its step), ``response.inputs``,
            ``response.outputs``, and the names ``input_labels`` / ``output_labels``.
        inputs, outputs : str, int or sequence, optional
            Channels to keep, by name or 0-based index (default: all).
        dt : float, optional
            The sampling period, if you want it checked against the time vector's step.
        trace : int, optional
            Which trace of a multi-trace response (one trace needs none).

        Raises
        ------
        InputError
            Non-uniform time, no inputs in the response, an unknown channel or trace, a
            ``dt`` that disagrees with the time vector, and everything :class:`IOData`
            checks.

        Examples
        --------
        >>> import control
        >>> t = np.arange(100) * 0.02
        >>> u = np.random.default_rng(0).standard_normal(100)
        >>> resp = control.forced_response(control.tf([0.2], [1.0, -0.8], 0.02), t, u)
        >>> d = IOData.from_control(resp)
        >>> d.samples, d.dt, bool(np.array_equal(d.u[:, 0], u))
        (100, 0.02, True)
        """
        from .interop import time_response_arrays

        u, y, step, in_names, out_names = time_response_arrays(
            response, inputs=inputs, outputs=outputs, trace=trace
        )
        if dt is not None and abs(float(dt) - step) > _UNIFORM_TOLERANCE * step:
            raise InputError(
                f"dt = {dt!r} disagrees with the response's time step {step!r}: drop dt or "
                "simulate on that sampling period"
            )
        label = getattr(response, "sysname", None)
        return cls(
            u=u,
            y=y,
            dt=step if dt is None else float(dt),
            input_names=in_names,
            output_names=out_names,
            source="python-control response" + (f" of {label}" if label else ""),
        )

    # ------------------------------------------------------------------ display
    def _display_rows(self) -> list[tuple[str, str]]:
        rows = [
            ("samples", f"{self.samples} ({number(self.samples * self.dt)} s)"),
            ("dt", f"{number(self.dt, 6)} s"),
            ("inputs", _listed(self.input_names)),
            ("outputs", _listed(self.output_names)),
        ]
        if self.source:
            rows.append(("source", self.source))
        return rows

    def summary(self) -> str:
        """A few lines: the length, the sampling period, the channels and the source."""
        return text_rows(self._display_rows())

    def __repr__(self) -> str:
        where = f", from {self.source}" if self.source else ""
        return (
            f"<IOData: {self.samples} samples x {self.inputs} input(s), {self.outputs} "
            f"output(s), dt = {number(self.dt, 6)} s{where}>"
        )

    def segment(self, start: int, stop: int) -> IOData:
        """The samples ``start:stop`` as a new record (e.g. for cross-validation)."""
        return IOData(
            u=self.u[start:stop],
            y=self.y[start:stop],
            dt=self.dt,
            input_names=self.input_names,
            output_names=self.output_names,
            source=self.source,
        )


def _listed(names: Sequence[str], most: int = 8) -> str:
    shown = ", ".join(names[:most])
    return shown + (f" and {len(names) - most} more" if len(names) > most else "")


def _check_samples(n: int) -> None:
    if n < 2:
        raise InputError(
            f"the record has {n} sample(s): identification needs many samples "
            "(at least a few hundred for a low-order model)"
        )


def _as_channels(arr: ArrayLike, what: str) -> NDArray[np.float64]:
    try:
        a = np.asarray(arr, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"the {what} is not numeric: give numeric columns") from exc
    if a.ndim == 1:
        a = a[:, None]
    if a.ndim != 2 or a.shape[1] == 0:
        raise InputError(
            f"the {what} must be a vector or a samples x channels matrix, got shape {a.shape}"
        )
    return np.ascontiguousarray(a)


def _names(names: Sequence[str], count: int, stem: str) -> tuple[str, ...]:
    if names:
        if len(names) != count:
            raise InputError(f"{len(names)} {stem}-channel names given for {count} channels")
        return tuple(str(n) for n in names)
    return (stem,) if count == 1 else tuple(f"{stem}{i + 1}" for i in range(count))


def parse_specs(specs: str | Sequence[str] | None) -> list[str]:
    """Split channel specs given as ``"a,b"`` or ``["a", "b"]`` into a list.

    Examples
    --------
    >>> parse_specs("u1, u2")
    ['u1', 'u2']
    >>> parse_specs(["arm:1", "arm:2"])
    ['arm:1', 'arm:2']
    >>> parse_specs(None)
    []
    """
    if specs is None:
        return []
    if isinstance(specs, str):
        specs = [specs]
    out: list[str] = []
    for s in specs:
        out.extend(part.strip() for part in str(s).split(",") if part.strip())
    return out


def load_data(
    path: str | os.PathLike[str] | Any,
    inputs: str | Sequence[str] | None = None,
    outputs: str | Sequence[str] | None = None,
    dt: float | None = None,
    time: str | None = None,
) -> IOData:
    """Load a record from CSV, ``.npz`` or ``.mat`` and validate it.

    Parameters
    ----------
    path : path-like or control.TimeResponseData
        The file. The format follows the suffix (``.csv``/``.txt``/``.tsv``, ``.npz``,
        ``.mat``, ``.uff``/``.unv``).  A python-control simulation is read by
        :meth:`IOData.from_control` (``inputs``/``outputs`` then name its signals, default all
        of them).
    inputs, outputs : str or sequence of str, optional
        Channel specs (see the module docstring). Default ``u`` and ``y``.
    dt : float, optional
        Sampling period in seconds. Needed unless the file has a uniform time column
        (CSV ``t``/``time``), a ``dt``/``Ts``/``t`` variable (``.npz``/``.mat``) or UFF
        records (their abscissa increment); when both are given they must agree.
    time : str, optional
        Name of the time column/variable (default: ``t`` or ``time`` if present).

    Returns
    -------
    IOData

    Raises
    ------
    InputError
        Missing or unreadable file, unknown column/variable, non-numeric cell, non-uniform
        or non-increasing time, missing ``dt``, and everything :class:`IOData` checks.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> f = pathlib.Path(tempfile.mkdtemp()) / "d.csv"
    >>> _ = f.write_text("t,u,y\\n0,1,0\\n0.1,-1,0.5\\n0.2,1,0.2\\n")
    >>> d = load_data(f)
    >>> d.samples, d.dt, d.input_names
    (3, 0.1, ('u',))
    """
    if type(path).__name__ == "TimeResponseData":
        if time is not None:
            raise InputError(
                "time= names a column of a file; a python-control response carries its own "
                "time vector: drop time="
            )
        return IOData.from_control(
            path,
            inputs=parse_specs(inputs) or None,
            outputs=parse_specs(outputs) or None,
            dt=dt,
        )
    p = check_input_file(path, "data file")
    in_specs = parse_specs(inputs) or ["u"]
    out_specs = parse_specs(outputs) or ["y"]
    suffix = p.suffix.lower()
    if suffix in (".csv", ".txt", ".tsv", ".dat"):
        u, y, in_names, out_names, t, file_dt = _load_csv(p, in_specs, out_specs, time)
    elif suffix in (".npz", ".mat"):
        u, y, in_names, out_names, t, file_dt = _load_arrays(p, in_specs, out_specs, time)
    elif suffix in (".uff", ".unv"):
        from .uff import read_uff

        if time is not None:
            raise InputError(f"'{p.name}' is a UFF file: its records carry dt, drop --time")
        u, y, in_names, out_names, file_dt = read_uff(p, in_specs, out_specs)
        t = None
    else:
        raise InputError(
            f"unknown data format '{p.suffix}' of '{p.name}': use .csv (with a header), "
            ".npz, .mat or .uff/.unv"
        )
    _check_samples(u.shape[0])
    sample_dt = _resolve_dt(dt, t, file_dt, u.shape[0], p.name)
    return IOData(
        u=u, y=y, dt=sample_dt, input_names=in_names, output_names=out_names, source=str(p)
    )


def _resolve_dt(
    dt: float | None, t: NDArray[np.float64] | None, file_dt: float | None, n: int, name: str
) -> float:
    from_time = None
    if t is not None:
        if t.shape[0] != n:
            raise InputError(f"the time column of '{name}' has {t.shape[0]} values for {n} samples")
        if not np.all(np.isfinite(t)):
            raise InputError(f"the time column of '{name}' has non-finite values: fix or drop it")
        steps = np.diff(t)
        if n >= 2:
            if np.any(steps <= 0):
                k = int(np.argmax(steps <= 0))
                raise InputError(
                    f"time in '{name}' does not increase at sample {k + 2} "
                    f"(t = {t[k]!r} then {t[k + 1]!r}): sort the record or remove repeats"
                )
            mean = (t[-1] - t[0]) / (n - 1)
            spread = np.max(np.abs(steps - mean))
            if spread > _UNIFORM_TOLERANCE * mean:
                k = int(np.argmax(np.abs(steps - mean)))
                raise InputError(
                    f"time steps in '{name}' are not uniform (step {steps[k]!r} at sample "
                    f"{k + 2}, mean {mean!r}): resample the record to a uniform grid first"
                )
            from_time = float(mean)
    known = from_time if from_time is not None else file_dt
    if dt is not None:
        if known is not None and abs(dt - known) > _UNIFORM_TOLERANCE * known:
            raise InputError(
                f"--dt {dt!r} disagrees with the file's sampling period {known!r}: "
                "drop --dt or fix the file"
            )
        return float(dt)
    if known is None:
        raise InputError(
            f"the sampling period of '{name}' is unknown: give --dt SECONDS "
            "(or a 't' column / 'dt' variable in the file)"
        )
    return float(known)


MAX_LINE_BYTES = 1 << 20
"""Longest line of a CSV file (a row of thousands of channels is far below)."""


def _text_encoding(p: Path) -> str:
    """UTF-8 (with or without a byte-order mark) when the file decodes as it, else Latin-1.

    A file with NUL bytes is binary, not a table.
    """
    try:
        with p.open("rb") as fh:
            head = fh.read(MAX_LINE_BYTES)
    except PermissionError as exc:
        raise InputError(f"cannot read '{p}': permission denied") from exc
    if b"\x00" in head:
        raise InputError(f"'{p.name}' is not a text file: give a CSV file, .npz, .mat or .uff/.unv")
    try:
        # A head cut inside a character is fine; the end of a whole file is not.
        codecs.getincrementaldecoder("utf-8")().decode(head, final=len(head) < MAX_LINE_BYTES)
    except UnicodeDecodeError:
        return "latin-1"  # e.g. a header with 'é' written by a Windows program
    return "utf-8-sig"


def _read_header(p: Path, encoding: str) -> tuple[list[str], str | None, int]:
    """Column names, delimiter (None = whitespace) and the header's line number."""
    with p.open("r", encoding=encoding, newline="") as fh:
        lineno = 0
        while True:
            line = fh.readline(MAX_LINE_BYTES)
            if not line:
                raise InputError(f"'{p.name}' is empty: give a CSV file with a header row and data")
            lineno += 1
            if len(line) >= MAX_LINE_BYTES and not line.endswith("\n"):
                raise InputError(
                    f"line {lineno} of '{p.name}' is longer than {MAX_LINE_BYTES // 2**20} MB: "
                    "a header row names the columns; check the file"
                )
            if line.strip() and not line.lstrip().startswith("#"):
                break
    header = line.strip()
    delim: str | None
    if "," in header:
        delim = ","
    elif "\t" in header:
        delim = "\t"
    elif ";" in header:
        delim = ";"
    else:
        delim = None
    if delim is None:
        names = header.split()
    else:
        names = next(csv.reader(io.StringIO(header), delimiter=delim))
    names = [n.strip() for n in names]
    return names, delim, lineno


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _check_row_lengths(
    p: Path, delim: str | None, header_line: int, n_fields: int, block: int = 1 << 20
) -> None:
    """Every data row has as many fields as the header (numpy would ignore extra ones).

    The file is scanned in binary blocks with numpy, so a row of 1e8 fields is found without
    building it; comment text after ``#`` and blank lines are skipped as the reader does.
    """
    sep = None if delim is None else ord(delim)
    lineno = 0
    carry = b""
    with p.open("rb") as fh:
        for _ in range(header_line):
            if len(fh.readline(MAX_LINE_BYTES + 1)) > MAX_LINE_BYTES:
                return  # reported by the header reader
        lineno = header_line
        while True:
            chunk = fh.read(block)
            data = carry + chunk
            if not chunk:
                if not data:
                    return
                data += b"\n"
            cut = data.rfind(b"\n") + 1
            if cut == 0:
                if len(data) > MAX_LINE_BYTES:
                    raise InputError(
                        f"line {lineno + 1} of '{p.name}' is longer than "
                        f"{MAX_LINE_BYTES // 2**20} MB: make every row as long as the header"
                    )
                carry = data
                continue
            lines, carry = data[:cut], data[cut:]
            arr = np.frombuffer(lines, dtype=np.uint8)
            ends = np.flatnonzero(arr == 10)
            starts = np.r_[0, ends[:-1] + 1]
            if np.max(ends - starts) > MAX_LINE_BYTES:
                k = int(np.argmax(ends - starts))
                raise InputError(
                    f"line {lineno + k + 1} of '{p.name}' is longer than "
                    f"{MAX_LINE_BYTES // 2**20} MB: make every row as long as the header"
                )
            counted: NDArray[np.bool_] | None = None
            hashes = arr == 35
            if hashes.any():
                # Drop what follows a '#' on its line.
                seen = np.cumsum(hashes)
                before = np.r_[0, seen][starts]
                counted = (seen - np.repeat(before, ends - starts + 1)) == 0
            if sep is None:
                ws = arr <= 32  # blanks and control characters
                marks = ~ws
                marks[1:] &= ws[:-1]  # token starts
            else:
                marks = arr == sep
            if counted is not None:
                marks &= counted
            # Marks per line from their positions (a reduceat would cast the block to int64).
            before_end = np.searchsorted(np.flatnonzero(marks), ends)
            fields = np.diff(before_end, prepend=0) + (sep is not None)
            for k in np.flatnonzero(fields != n_fields):
                text = arr[starts[k] : ends[k]]
                if counted is not None:
                    text = text[counted[starts[k] : ends[k]]]
                if np.any(text > 32):  # not a blank or comment line
                    raise InputError(
                        f"line {lineno + k + 1} of '{p.name}' has {int(fields[k])} fields where "
                        f"the header row has {n_fields}: make every row as long as the header"
                    )
            lineno += ends.size


def _load_csv(
    p: Path, in_specs: list[str], out_specs: list[str], time: str | None
) -> tuple[
    NDArray[np.float64],
    NDArray[np.float64],
    tuple[str, ...],
    tuple[str, ...],
    NDArray[np.float64] | None,
    float | None,
]:
    encoding = _text_encoding(p)
    names, delim, header_line = _read_header(p, encoding)
    if all(n and _is_number(n) for n in names):
        raise InputError(
            f"'{p.name}' has no header row (its first line is numbers): add a header naming "
            "the columns, e.g. 't,u,y'"
        )
    index: dict[str, list[int]] = {}
    for i, n in enumerate(names):
        index.setdefault(n, []).append(i)

    def col(spec: str, role: str) -> int:
        if spec not in index:
            raise InputError(
                f"no column '{spec}' in '{p.name}' (columns: {', '.join(names)}): "
                f"choose the {role} with --{role} NAME"
            )
        if len(index[spec]) > 1:
            where = " and ".join(str(i + 1) for i in index[spec])
            raise InputError(
                f"'{p.name}' has {len(index[spec])} columns named '{spec}' (columns {where}): "
                "rename them so that each name is one column"
            )
        return index[spec][0]

    in_cols = [col(s, "input") for s in in_specs]
    out_cols = [col(s, "output") for s in out_specs]
    time_col: int | None = None
    if time is not None:
        time_col = col(time, "time")
    else:
        for cand in _TIME_NAMES:
            if cand in index and cand not in in_specs + out_specs:
                time_col = col(cand, "time")
                break
    use = sorted(set(in_cols + out_cols + ([time_col] if time_col is not None else [])))
    _check_row_lengths(p, delim, header_line, len(names))
    size = p.stat().st_size
    # The parsed columns and numpy's parser buffers: a measured peak of 64 MB for a 59 MB
    # file of three columns, all used (docs/reliability.md).
    check_memory(
        1.2 * size * len(use) / len(names),
        f"reading '{p.name}' ({format_bytes(size)})",
        "split the record, or keep only the columns you need",
    )
    try:
        with warnings.catch_warnings():
            # "input contained no data" is reported below as an error of its own.
            warnings.simplefilter("ignore", UserWarning)
            table = np.loadtxt(
                p,
                delimiter=delim,
                skiprows=header_line,
                usecols=use,
                dtype=float,
                ndmin=2,
                comments="#",
                encoding=encoding,
            )
    except UnicodeDecodeError as exc:
        raise InputError(
            f"'{p.name}' mixes text encodings ({exc.reason} at byte {exc.start}): save it as UTF-8"
        ) from exc
    except ValueError as exc:
        raise InputError(_csv_value_error(str(exc), p.name, header_line, use, names)) from exc
    if table.shape[0] == 0:
        raise InputError(f"'{p.name}' has a header but no data rows: add the samples")
    pos = {c: i for i, c in enumerate(use)}
    u = table[:, [pos[c] for c in in_cols]]
    y = table[:, [pos[c] for c in out_cols]]
    t = table[:, pos[time_col]] if time_col is not None else None
    return u, y, tuple(in_specs), tuple(out_specs), t, None


def _csv_value_error(
    msg: str, name: str, header_line: int, use: list[int], names: list[str]
) -> str:
    # numpy: "could not convert string 'abc' to float64 at row 5, column 2."
    m = re.search(r"could not convert string '(.*)' to \w+ at row (\d+), column (\d+)", msg)
    if m:
        cell, row, column = m.group(1), int(m.group(2)), int(m.group(3))
        col_name = names[use[column - 1]] if 0 < column <= len(use) else f"#{column}"
        what = "empty cell" if cell == "" else f"non-numeric cell '{cell}'"
        # numpy counts data rows from 0 here
        return (
            f"{what} in column '{col_name}' at line {header_line + row + 1} of '{name}': "
            "every sample must be a number; fix or remove that row"
        )
    # ... and from 1 here
    m = re.search(r"invalid column index \d+ at row (\d+) with (\d+) columns", msg)
    if m:
        return (
            f"line {header_line + int(m.group(1))} of '{name}' has {m.group(2)} fields where "
            f"the header row has {len(names)}: make every row as long as the header"
        )
    return f"cannot read '{name}' as a numeric table ({msg.rstrip('.')}): check the file's format"


def _load_arrays(
    p: Path, in_specs: list[str], out_specs: list[str], time: str | None
) -> tuple[
    NDArray[np.float64],
    NDArray[np.float64],
    tuple[str, ...],
    tuple[str, ...],
    NDArray[np.float64] | None,
    float | None,
]:
    variables = _Variables(p)
    if not variables.usable():
        kinds = ", ".join(f"{k} ({why})" for k, (_, why, _) in variables.info.items())
        raise InputError(
            f"'{p.name}' holds no numeric arrays"
            + (f" (only {kinds})" if kinds else "")
            + ": give a file with the data"
        )

    def select(spec: str, role: str) -> tuple[NDArray[np.float64], list[str]]:
        name, _, cols = spec.partition(":")
        hint = ""
        big = [k for k in variables.usable() if len(variables.shape(k)) == 2]
        big = [k for k in big if min(variables.shape(k)) > 1]
        if big:
            hint = f", e.g. --{role} {big[0]}:1"
        if name in variables and len(variables.shape(name)) > 2:
            raise InputError(
                f"variable '{name}' in '{p.name}' has shape {variables.shape(name)}: need a matrix"
            )
        arr = variables.get(name, role, hint)
        if arr.ndim == 0:
            arr = arr.reshape(1, 1)
        elif arr.ndim == 1:
            arr = arr[:, None]
        elif arr.ndim == 2 and arr.shape[0] < arr.shape[1]:
            # Channels stored in rows: samples are always the long dimension.
            arr = arr.T
        if not cols:
            idx = list(range(arr.shape[1]))
        else:
            idx = _column_indices(cols, arr.shape[1], spec, p.name)
        labels = [name] if arr.shape[1] == 1 and not cols else [f"{name}:{i + 1}" for i in idx]
        return arr[:, idx], labels

    chosen = [s.partition(":")[0] for s in in_specs + out_specs]
    variables.load([n for n in chosen if n in variables])
    u_parts, in_names = [], []
    for s in in_specs:
        a, lab = select(s, "input")
        u_parts.append(a)
        in_names += lab
    y_parts, out_names = [], []
    for s in out_specs:
        a, lab = select(s, "output")
        y_parts.append(a)
        out_names += lab
    lengths = {a.shape[0] for a in u_parts + y_parts}
    if len(lengths) > 1:
        raise InputError(
            f"the chosen variables of '{p.name}' have different lengths {sorted(lengths)}: "
            "choose input and output channels with the same number of samples"
        )
    u = np.hstack(u_parts)
    y = np.hstack(y_parts)
    t = None
    file_dt = None
    if time is not None:
        t = variables.get(time, "time").ravel()
    else:
        for cand in ("dt", "Ts", "ts", "T"):
            if cand in variables and variables.shape(cand) == ():
                file_dt = float(variables.get(cand, "time").ravel()[0])
                if not np.isfinite(file_dt) or file_dt <= 0:
                    raise InputError(
                        f"variable '{cand}' in '{p.name}' is {file_dt!r}: a sampling period "
                        "must be positive; fix it or give --dt"
                    )
                break
        else:
            for cand in _TIME_NAMES:
                if cand in variables and int(np.prod(variables.shape(cand))) == u.shape[0]:
                    t = variables.get(cand, "time").ravel()
                    break
    return u, y, tuple(in_names), tuple(out_names), t, file_dt


def _column_indices(cols: str, ncols: int, spec: str, name: str) -> list[int]:
    out: list[int] = []
    for part in cols.split("+"):
        m = re.fullmatch(r"\s*(\d+)\s*(?:-\s*(\d+)\s*)?", part)
        if not m:
            raise InputError(
                f"cannot read the columns of '{spec}': write VARIABLE:3 or VARIABLE:3-30 "
                "(1-based, as in MATLAB)"
            )
        lo = int(m.group(1))
        hi = int(m.group(2)) if m.group(2) else lo
        if lo < 1 or hi > ncols or lo > hi:
            raise InputError(
                f"columns {cols} of '{spec}' are outside 1..{ncols} in '{name}': columns are "
                "1-based, as in MATLAB"
            )
        out.extend(range(lo - 1, hi))
    return out


def _squeezed_shape(shape: tuple[int, ...]) -> tuple[int, ...]:
    """The shape the loader gives: a scalar for one value, a vector for a row or column."""
    size = int(np.prod(shape)) if shape else 1
    if size == 1:
        return ()
    if len(shape) == 2 and 1 in shape:
        return (size,)
    return tuple(shape)


_NPY_KINDS = {
    "c": "complex",
    "U": "text (strings)",
    "S": "text (bytes)",
    "O": "Python objects (pickled, not read for safety)",
    "V": "a structured (record) array",
    "M": "dates",
    "m": "time differences",
}

_MAT_KINDS = {
    "char": "text (a char array)",
    "struct": "a struct",
    "cell": "a cell array",
    "sparse": "a sparse matrix (convert it with full() in MATLAB)",
    "object": "a MATLAB object",
    "function_handle": "a function handle",
    "opaque": "a MATLAB object",
}


class _Variables:
    """The variables of a .npz or .mat file: listed from their headers, loaded on demand.

    Listing first lets the loader name a variable that exists but cannot be used (complex,
    text, struct, cell, sparse, empty) instead of calling it missing, check a declared size
    against the file and against the memory before allocating it, and read only the chosen
    variables of a large file.
    """

    def __init__(self, p: Path) -> None:
        self.p = p
        self.npz = p.suffix.lower() == ".npz"
        # name -> (declared shape, why it cannot be used or None, bytes as float64)
        self.info: dict[str, tuple[tuple[int, ...], str | None, int]] = {}
        self._cache: dict[str, NDArray[np.float64]] = {}
        try:
            self._list_npz() if self.npz else self._list_mat()
        except InputError:
            raise
        except NotImplementedError as exc:
            raise InputError(
                f"'{p.name}' is a MATLAB v7.3 (HDF5) file, which this tool does not read: "
                "re-save it in MATLAB with save(..., '-v7') or export the data to .npz or .csv"
            ) from exc
        except Exception as exc:  # the parsers raise anything on corrupt bytes
            raise self._corrupt(exc) from exc

    def _corrupt(self, exc: BaseException) -> InputError:
        detail = " ".join(f"{type(exc).__name__}: {exc}".split())[:200]
        if self.npz:
            return InputError(
                f"cannot read '{self.p.name}' as a NumPy .npz archive ({detail}): check the file"
            )
        return InputError(
            f"cannot read '{self.p.name}' as a MATLAB .mat file ({detail}): check the file, "
            "or re-save it from MATLAB with save(..., '-v7')"
        )

    def _list_npz(self) -> None:
        import zipfile

        from numpy.lib import format as npy

        with zipfile.ZipFile(self.p) as zf:
            for item in zf.infolist():
                name = item.filename.removesuffix(".npy")
                if not item.filename.endswith(".npy"):
                    self.info[name] = ((), "not a NumPy array", 0)
                    continue
                with zf.open(item) as fh:
                    version = npy.read_magic(fh)
                    if version == (1, 0):
                        shape, _, dtype = npy.read_array_header_1_0(fh)
                    else:  # 2.0 and 3.0 share the layout (a longer header length field)
                        shape, _, dtype = npy.read_array_header_2_0(fh)
                    header = fh.tell()
                size = int(np.prod(shape)) if shape else 1
                declared = size * dtype.itemsize
                if declared > item.file_size - header:
                    raise InputError(
                        f"variable '{name}' in '{self.p.name}' declares shape {shape} "
                        f"({format_bytes(declared)}) but holds {format_bytes(item.file_size)}: "
                        "the file is damaged; save it again"
                    )
                problem = _NPY_KINDS.get(dtype.kind)
                if problem is None and size == 0:
                    problem = "empty"
                self.info[name] = (tuple(shape), problem, size * 8)

    def _list_mat(self) -> None:
        from scipy import io as sio

        for name, shape, cls in sio.whosmat(self.p):
            if name.startswith("__"):
                continue
            size = int(np.prod(shape)) if shape else 1
            problem = _MAT_KINDS.get(cls)
            if problem is None and size == 0:
                problem = "empty"
            self.info[name] = (tuple(shape), problem, size * 8)

    # ------------------------------------------------------------------ queries
    def usable(self) -> list[str]:
        return [k for k, (_, why, _) in self.info.items() if why is None]

    def __contains__(self, name: str) -> bool:
        return name in self.info and self.info[name][1] is None

    def shape(self, name: str) -> tuple[int, ...]:
        return _squeezed_shape(self.info[name][0])

    def listing(self) -> str:
        return ", ".join(
            f"{k} {'x'.join(map(str, self.info[k][0])) or 'scalar'}" for k in self.usable()
        )

    def missing(self, name: str, role: str, hint: str) -> InputError:
        if name in self.info:
            shape, why, _ = self.info[name]
            dims = "x".join(map(str, shape)) or "scalar"
            return InputError(
                f"variable '{name}' in '{self.p.name}' ({dims}) is {why}: the {role} must be "
                "a real numeric vector or matrix; convert it, or choose another variable"
            )
        return InputError(
            f"no variable '{name}' in '{self.p.name}' (variables: {self.listing()}): choose the "
            f"{role} with --{role} VARIABLE or VARIABLE:COLUMN (1-based){hint}"
        )

    def load(self, names: list[str]) -> None:
        """Read ``names`` (numeric, real) as float arrays, after a memory check."""
        todo = [n for n in dict.fromkeys(names) if n not in self._cache]
        if not todo:
            return
        need = 2 * sum(self.info[n][2] for n in todo)  # the values, and a float copy
        check_memory(
            need,
            f"reading {', '.join(todo)} from '{self.p.name}'",
            "choose fewer channels, or split the record",
        )
        try:
            raw = self._read_npz(todo) if self.npz else self._read_mat(todo)
        except InputError:
            raise
        except Exception as exc:  # the parsers raise anything on corrupt bytes
            raise self._corrupt(exc) from exc
        for name in todo:
            arr = np.asarray(raw[name])
            if arr.dtype.kind == "c":
                shape, _, nbytes = self.info[name]
                self.info[name] = (shape, "complex", nbytes)
                continue
            if arr.dtype.kind not in "biuf":
                shape, _, nbytes = self.info[name]
                self.info[name] = (shape, f"of type {arr.dtype}", nbytes)
                continue
            self._cache[name] = (
                np.asarray(arr, dtype=float).squeeze() if arr.size == 1 else _squeeze2(arr)
            )

    def _read_npz(self, names: list[str]) -> dict[str, np.ndarray]:
        import zipfile

        from numpy.lib import format as npy

        out = {}
        with zipfile.ZipFile(self.p) as zf:
            for name in names:
                with zf.open(name + ".npy") as fh:
                    out[name] = npy.read_array(fh, allow_pickle=False)
        return out

    def _read_mat(self, names: list[str]) -> dict[str, np.ndarray]:
        from scipy import io as sio

        return sio.loadmat(self.p, variable_names=names)

    def get(self, name: str, role: str, hint: str = "") -> NDArray[np.float64]:
        if name in self:
            self.load([name])
        if name not in self or name not in self._cache:
            raise self.missing(name, role, hint)
        return self._cache[name]


def _squeeze2(arr: np.ndarray) -> NDArray[np.float64]:
    a = np.asarray(arr, dtype=float)
    if a.ndim == 2 and 1 in a.shape:
        return a.ravel()
    return a


def write_csv(path: str | os.PathLike[str], data: IOData) -> None:
    """Write a record as CSV with a header (``t`` then inputs then outputs), all digits.

    :func:`load_data` reads the file back to the same numbers and ``dt``.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> f = pathlib.Path(tempfile.mkdtemp()) / "d.csv"
    >>> write_csv(f, IOData(u=[1.0, -1.0, 2.0], y=[0.0, 0.5, 0.25], dt=0.5))
    >>> f.read_text().splitlines()[:2]
    ['t,u,y', '0,1,0']
    >>> load_data(f).dt
    0.5
    """
    names = ["t", *data.input_names, *data.output_names]
    t = np.arange(data.samples) * data.dt
    table = np.column_stack([t, data.u, data.y])
    with open(path, "w", encoding="utf-8", newline="") as fh:
        fh.write(",".join(names) + "\n")
        np.savetxt(fh, table, delimiter=",", fmt="%.17g")
