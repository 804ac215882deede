"""Using intervalsysid with python-control: data and models in, frequency responses out.

The identification side of the conversions (``docs/python-control.md``):

* **data in**: a ``control.TimeResponseData`` (from ``forced_response``,
  ``input_output_response``, ...) as a record: :meth:`IOData.from_control
  <intervalsysid.data.IOData.from_control>` or :func:`~intervalsysid.data.load_data`, both
  reading it with :func:`time_response_arrays` (inputs, outputs, the sampling period of a
  uniform time vector, the signal names);
* **nominal model in**: a discrete ``control.StateSpace`` or ``TransferFunction`` as the model
  to quantify around: :meth:`NominalModel.from_control
  <intervalsysid.identify.nominal.NominalModel.from_control>` (its matrices read by
  :func:`state_space_arrays`), or ``quantify(data, nominal=sys)``;
* **spectra out**: :meth:`ErrorSpectrum.to_frd <intervalsysid.spectrum.ErrorSpectrum.to_frd>`
  (``g0``, ``g_e``, ``g_hat`` on the DFT grid, omega in rad/s).

The interval side lives in :mod:`intervalsysid.interval.interop` (controllers in, envelopes
out) and is re-exported here: :func:`controller_from_control`,
:func:`frequency_response_data`; members of a family as systems:
:func:`~intervalsysid.interval.family.to_control`.

python-control is imported only when one of its objects is converted or made.

Examples
--------
>>> import control
>>> from intervalsysid.data import IOData
>>> t = np.arange(200) * 0.05
>>> u = np.sin(0.7 * t) + np.sin(2.3 * t)
>>> resp = control.forced_response(control.tf([0.1], [1.0, -0.9], 0.05), t, u)
>>> data = IOData.from_control(resp)
>>> data.samples, data.dt, data.input_names
(200, 0.05, ('u[0]',))
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .errors import InputError
from .interval.interop import (
    controller_from_control,
    frequency_hz_of,
    frequency_response_data,
    is_control_object,
)

__all__ = [
    "TIME_UNIFORMITY",
    "controller_from_control",
    "frequency_hz_of",
    "frequency_response_data",
    "is_control_object",
    "state_space_arrays",
    "time_response_arrays",
]

TIME_UNIFORMITY = 1e-6
"""Largest relative spread of the time steps of a response read as uniformly sampled (a
time vector built in memory has rounding errors of 1e-15, not 1e-6)."""


def _names(labels: Any, count: int) -> tuple[str, ...]:
    if labels is None:
        return ()
    names = tuple(str(n) for n in labels)
    return names if len(names) == count else ()


def _pick(
    signals: NDArray[np.float64], names: tuple[str, ...], wanted: Any, role: str
) -> tuple[NDArray[np.float64], tuple[str, ...]]:
    """The channels ``wanted`` (names or 0-based indices) of ``signals`` (channels x N)."""
    if wanted is None:
        return signals, names
    chosen = [wanted] if isinstance(wanted, (str, int, np.integer)) else list(wanted)
    idx = []
    for w in chosen:
        if isinstance(w, str):
            if w not in names:
                raise InputError(
                    f"the response has no {role} named {w!r} (its {role}s are "
                    f"{', '.join(names) or 'unnamed'}): choose one of them, or a 0-based index"
                )
            idx.append(names.index(w))
        elif isinstance(w, (int, np.integer)) and not isinstance(w, bool):
            if not 0 <= int(w) < signals.shape[0]:
                raise InputError(
                    f"{role} index {w} is out of range: the response has {signals.shape[0]} "
                    f"{role}s (0-based)"
                )
            idx.append(int(w))
        else:
            raise InputError(f"a {role} must be a signal name or a 0-based index, got {w!r}")
    return signals[idx], tuple(names[i] for i in idx) if names else ()


def time_response_arrays(
    response: Any,
    *,
    inputs: Any = None,
    outputs: Any = None,
    trace: int | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64], float, tuple[str, ...], tuple[str, ...]]:
    """``(u, y, dt, input_names, output_names)`` of a ``control.TimeResponseData``.

    Parameters
    ----------
    response : control.TimeResponseData
        Its ``time`` must be uniformly spaced (relative spread of the steps at most
        :data:`TIME_UNIFORMITY`); ``dt`` is the mean step.  ``u`` is
        ``(samples, inputs)``, ``y`` ``(samples, outputs)``, the names the response's
        ``input_labels`` / ``output_labels``.
    inputs, outputs : str, int or sequence of them, optional
        Channels to keep, by name or 0-based index (default: all).
    trace : int, optional
        Which trace of a multi-trace response (e.g. ``step_response`` of a system with
        several inputs); a response with one trace needs none.

    Raises
    ------
    InputError
        Not a TimeResponseData, no inputs recorded (e.g. ``initial_response``), a
        non-uniform or decreasing time vector, a missing or out-of-range trace or channel.

    Examples
    --------
    >>> import control
    >>> t = np.arange(5) * 0.1
    >>> resp = control.TimeResponseData(t, np.ones((1, 5)), inputs=np.arange(5.0)[None],
    ...                                 input_labels=["force"], output_labels=["tip"])
    >>> u, y, dt, ins, outs = time_response_arrays(resp)
    >>> u.shape, round(dt, 12), ins, outs
    ((5, 1), 0.1, ('force',), ('tip',))
    >>> bad = control.TimeResponseData(np.array([0.0, 0.1, 0.3]), np.ones(3), inputs=np.ones(3))
    >>> time_response_arrays(bad)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    intervalsysid.errors.InputError: the response's time steps are not uniform (step 0.1 s ...
    """
    if not is_control_object(response, "TimeResponseData"):
        raise InputError(
            f"expected a control.TimeResponseData (e.g. from control.forced_response), got "
            f"{type(response).__name__}"
        )
    if response.u is None:
        raise InputError(
            "the response records no inputs (e.g. an initial_response): identification needs "
            "the input, give a forced_response or input_output_response"
        )
    t = np.asarray(response.time, dtype=float).ravel()
    u = np.asarray(response.u, dtype=float)
    y = np.asarray(response.y, dtype=float)
    if u.ndim == 3 or y.ndim == 3:
        n_traces = (u if u.ndim == 3 else y).shape[1]
        if trace is None and n_traces == 1:
            trace = 0
        if trace is None:
            raise InputError(
                f"the response has {n_traces} traces: choose one with trace=K (0-based), the "
                "trace of one experiment"
            )
        if not 0 <= int(trace) < n_traces:
            raise InputError(f"trace {trace} is out of range: the response has {n_traces} traces")
        u = u[:, int(trace)] if u.ndim == 3 else u
        y = y[:, int(trace)] if y.ndim == 3 else y
    elif trace not in (None, 0):
        raise InputError(f"trace {trace} is out of range: the response has one trace")
    u, y = np.atleast_2d(u), np.atleast_2d(y)
    if t.size < 2:
        raise InputError(f"the response has {t.size} time point(s): give a longer simulation")
    if u.shape[-1] != t.size or y.shape[-1] != t.size:
        raise InputError(
            f"the response has {t.size} times but inputs of {u.shape[-1]} and outputs of "
            f"{y.shape[-1]} samples: give a response whose signals share its time vector"
        )
    steps = np.diff(t)
    if not np.all(np.isfinite(t)) or np.any(steps <= 0):
        raise InputError(
            "the response's time does not increase: give a response on an increasing time grid"
        )
    dt = float((t[-1] - t[0]) / (t.size - 1))
    k = int(np.argmax(np.abs(steps - dt)))
    if abs(steps[k] - dt) > TIME_UNIFORMITY * dt:
        raise InputError(
            f"the response's time steps are not uniform (step {steps[k]:.6g} s at sample "
            f"{k + 2}, mean {dt:.6g} s): simulate on a uniform grid, e.g. np.arange(N) * dt"
        )
    in_names = _names(response.input_labels, u.shape[0])
    out_names = _names(response.output_labels, y.shape[0])
    u, in_names = _pick(u, in_names, inputs, "input")
    y, out_names = _pick(y, out_names, outputs, "output")
    return u.T.copy(), y.T.copy(), dt, in_names, out_names


def state_space_arrays(
    system: Any, dt: float
) -> tuple[
    NDArray[np.float64],
    NDArray[np.float64],
    NDArray[np.float64],
    NDArray[np.float64],
    tuple[NDArray[np.float64], NDArray[np.float64]] | None,
]:
    """``(A, B, C, D, tf)`` of a discrete python-control model sampled at ``dt`` seconds.

    A ``StateSpace`` gives its matrices and ``tf = None``; a ``TransferFunction`` (one input,
    one output) gives ``tf = (num, den)`` with ``den`` monic and ``num`` over it, exactly as
    written, and the matrices of its controllable canonical form (``scipy.signal.tf2ss``).
    The model must be discrete with the record's sampling period (or ``dt=True``,
    unspecified: then it is taken to be ``dt``).

    Raises
    ------
    InputError
        A continuous model, another sampling period, a MIMO transfer function, an FRD.

    Examples
    --------
    >>> import control
    >>> A, B, C, D, tf = state_space_arrays(control.tf([2.0], [2.0, -1.0], 0.1), 0.1)
    >>> A.tolist(), [c.tolist() for c in tf]
    ([[0.5]], [[1.0], [1.0, -0.5]])
    >>> state_space_arrays(control.tf([1.0], [1.0, 1.0]), 0.1)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    intervalsysid.errors.InputError: the nominal model is continuous (dt = 0): discretise it ...
    """
    import control

    if not isinstance(system, (control.StateSpace, control.TransferFunction)):
        raise InputError(
            "a nominal model must be a control.StateSpace or control.TransferFunction, got "
            f"{type(system).__name__}"
        )
    sys_dt = system.dt
    if sys_dt is None or (not isinstance(sys_dt, bool) and sys_dt == 0):
        raise InputError(
            f"the nominal model is continuous (dt = {sys_dt}): discretise it at the record's "
            f"sampling period, e.g. sys.sample({dt:g})"
        )
    if sys_dt is not True and not math.isclose(float(sys_dt), dt, rel_tol=1e-9, abs_tol=0.0):
        raise InputError(
            f"the nominal model's dt = {float(sys_dt):g} s differs from the record's dt = "
            f"{dt:g} s: resample the model (e.g. sys.sample({dt:g}) of its continuous form)"
        )
    if isinstance(system, control.StateSpace):
        A, B, C, D = (
            np.atleast_2d(np.asarray(m, dtype=float))
            for m in (system.A, system.B, system.C, system.D)
        )
        return A, B, C, D, None
    if system.ninputs != 1 or system.noutputs != 1:
        raise InputError(
            f"a {system.noutputs} x {system.ninputs} transfer function has no state space "
            "here (python-control needs slycot for it): give the model as a control.StateSpace"
        )
    from scipy.signal import tf2ss

    num = np.asarray(system.num[0][0], dtype=float).ravel()
    den = np.asarray(system.den[0][0], dtype=float).ravel()
    num, den = num / den[0], den / den[0]
    A, B, C, D = (np.atleast_2d(np.asarray(m, dtype=float)) for m in tf2ss(num, den))
    return A, B, C, D, (num, den)
