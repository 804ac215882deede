"""python-control in and out of the interval analysis: controllers in, frequency responses out.

* :func:`controller_from_control`: a ``control.TransferFunction`` or ``control.StateSpace``
  as a :class:`~intervalsysid.interval.family.Controller` (one input, one output) or a
  :class:`~intervalsysid.interval.mimo.MIMOController` (several), the domain read from
  ``sys.dt`` (``0`` or ``None``: ``"s"``; a sampling period: ``"z"``);
  :func:`as_controller` is what :func:`~intervalsysid.interval.analysis.analyze_family`
  calls on whatever it is given.
* :func:`frequency_response_data`: a response on a grid in Hz as a
  ``control.FrequencyResponseData`` (``omega`` in rad/s, as python-control speaks);
  :meth:`~intervalsysid.interval.envelope.Envelope.to_frd` uses it.
* :func:`frequency_hz_of`: the grid of a call that takes ``frequency_hz`` (Hz) or ``omega``
  (rad/s), exactly one of them.
* Members of a family as systems: :func:`~intervalsysid.interval.family.to_control`.

python-control is imported only when one of its objects is converted or made: the command
line never loads it.  An object is recognised as python-control's without importing it
(if ``control`` was never imported, nothing can be one of its systems).

Examples
--------
>>> import control
>>> c = controller_from_control(control.tf([2.0, 1.0], [1.0, 0.5], 0.1))
>>> c.domain, c.dt, c.numerator.tolist()
('z', 0.1, [2.0, 1.0])
"""

from __future__ import annotations

import math
import re
import sys
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from intervalsysid.errors import InputError
from intervalsysid.interval.family import Controller, grid_hz
from intervalsysid.interval.mimo import MIMOController

__all__ = [
    "as_controller",
    "controller_from_control",
    "frequency_hz_of",
    "frequency_response_data",
    "is_control_object",
]

# python-control's default signal names (u[0], y[1], ...): carried over they would have to
# match the family's channel names, which they never do; user-given names are kept.
_DEFAULT_LABEL = re.compile(r"^[uyx]\[\d+\]$")


def _control() -> Any:
    import control  # lazy: the command line and the plain numpy API never need it

    return control


def is_control_object(obj: Any, kind: str = "LTI") -> bool:
    """Whether ``obj`` is a python-control object of class ``kind`` (without importing it).

    Examples
    --------
    >>> import control
    >>> is_control_object(control.tf([1.0], [1.0, 1.0])), is_control_object([1.0])
    (True, False)
    >>> is_control_object(control.tf([1.0], [1.0, 1.0]), "StateSpace")
    False
    """
    module = sys.modules.get("control")
    cls = getattr(module, kind, None) if module is not None else None
    return cls is not None and isinstance(obj, cls)


def frequency_hz_of(
    frequency_hz: ArrayLike | None = None,
    omega: ArrayLike | None = None,
    where: str = "the call",
) -> NDArray[np.float64] | None:
    """The grid in Hz of a call given ``frequency_hz`` (Hz) or ``omega`` (rad/s), or None.

    Examples
    --------
    >>> frequency_hz_of(omega=[2 * np.pi, 4 * np.pi]).tolist()
    [1.0, 2.0]
    >>> frequency_hz_of() is None
    True
    >>> frequency_hz_of([1.0], [6.28])  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    intervalsysid.errors.InputError: the call got both frequency_hz and omega: give one ...
    """
    if frequency_hz is None and omega is None:
        return None
    return np.atleast_1d(grid_hz(frequency_hz, omega, where))


def _timebase(system: Any, dt: float | None, what: str) -> tuple[str, float | None]:
    """``("s", None)`` or ``("z", dt)`` from python-control's ``dt`` (0, None, True, T)."""
    sys_dt = system.dt
    if sys_dt is None or (not isinstance(sys_dt, bool) and sys_dt == 0):
        return "s", None
    if sys_dt is True:
        if dt is None:
            raise InputError(
                f"the {what} is discrete with an unspecified sampling period (dt=True): give "
                "it one, e.g. control.tf(num, den, dt=0.02)"
            )
        return "z", float(dt)
    return "z", float(sys_dt)


def _labels(labels: Any) -> tuple[str, ...] | None:
    names = tuple(str(n) for n in labels)
    return None if all(_DEFAULT_LABEL.match(n) for n in names) else names


def _monic(
    num: NDArray[np.float64], den: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    return num / den[0], den / den[0]


def _common_denominator(
    nums: list[list[NDArray[np.float64]]], dens: list[list[NDArray[np.float64]]]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``(numerator (rows, cols, n + 1), denominator)`` over the product of distinct denominators.

    The entries are made monic first; equal denominators (to the last bit) count once, so a
    matrix written over one denominator keeps it unchanged.
    """
    rows, cols = len(nums), len(nums[0])
    entries = [[_monic(nums[i][j], dens[i][j]) for j in range(cols)] for i in range(rows)]
    distinct: list[NDArray[np.float64]] = []
    for row in entries:
        for _, d in row:
            if not any(d.shape == e.shape and np.array_equal(d, e) for e in distinct):
                distinct.append(d)
    common = np.ones(1)
    for d in distinct:
        common = np.convolve(common, d)
    out = []
    for row in entries:
        out_row = []
        for n, d in row:
            k = n
            for e in distinct:
                if not (d.shape == e.shape and np.array_equal(d, e)):
                    k = np.convolve(k, e)
            out_row.append(k)
        out.append(out_row)
    length = max(common.size, *(k.size for row in out for k in row))
    num = np.zeros((rows, cols, length))
    for i, row in enumerate(out):
        for j, k in enumerate(row):
            num[i, j, length - k.size :] = k
    return num, common


def _polynomials(system: Any) -> tuple[list[list[Any]], list[list[Any]]]:
    """Numerators and denominators ``[outputs][inputs]`` of a TransferFunction or StateSpace."""
    control = _control()
    if isinstance(system, control.TransferFunction):
        shape = range(system.noutputs), range(system.ninputs)
        nums = [
            [np.asarray(system.num[i][j], dtype=float).ravel() for j in shape[1]] for i in shape[0]
        ]
        dens = [
            [np.asarray(system.den[i][j], dtype=float).ravel() for j in shape[1]] for i in shape[0]
        ]
        return nums, dens
    if isinstance(system, control.StateSpace):
        from scipy.signal import ss2tf

        A, B, C, D = (np.asarray(m, dtype=float) for m in (system.A, system.B, system.C, system.D))
        nums = [[np.zeros(0)] * system.ninputs for _ in range(system.noutputs)]
        dens = [[np.zeros(0)] * system.ninputs for _ in range(system.noutputs)]
        for j in range(system.ninputs):
            if A.size == 0:  # a static gain
                col, den = D[:, j : j + 1], np.ones(1)
            else:
                col, den = ss2tf(A, B, C, D, input=j)
            for i in range(system.noutputs):
                nums[i][j] = np.asarray(col[i], dtype=float)
                dens[i][j] = np.asarray(den, dtype=float)
        return nums, dens
    raise InputError(
        f"a controller must be a control.TransferFunction or control.StateSpace, got "
        f"{type(system).__name__} (which has no polynomials): give it as control.tf or control.ss"
    )


def _strip(c: NDArray[np.float64]) -> NDArray[np.float64]:
    nz = np.flatnonzero(c)
    return c[nz[0] :] if nz.size else c[-1:]


def controller_from_control(system: Any, dt: float | None = None) -> Controller | MIMOController:
    """A python-control system as a controller of the interval analysis.

    Parameters
    ----------
    system : control.TransferFunction or control.StateSpace
        One input and one output gives a :class:`~intervalsysid.interval.family.Controller`
        with the same coefficients (descending powers, as python-control stores them);
        several give a :class:`~intervalsysid.interval.mimo.MIMOController` (``outputs x
        inputs``: from the plant's outputs to its inputs) over one common denominator: the
        product of the distinct entry denominators, each made monic (a state space's is
        its characteristic polynomial).  Signal names other than python-control's defaults
        (``u[0]``, ``y[0]``) are kept, and then must match the family's.
    dt : float, optional
        The sampling period of a system created with ``dt=True`` (discrete, period
        unspecified); otherwise the domain and period come from ``system.dt``: ``0`` or
        ``None`` is continuous (``"s"``), a period ``T`` is discrete (``"z"``, ``dt = T``).

    Raises
    ------
    InputError
        Not a TransferFunction or StateSpace (e.g. an FRD, which has no polynomials), or a
        discrete system without a sampling period.

    Examples
    --------
    >>> import control
    >>> c = controller_from_control(control.tf([2.0], [1.0, 1.0]))
    >>> c.domain, c.dt, c.denominator.tolist()
    ('s', None, [1.0, 1.0])
    >>> k = controller_from_control(control.ss([[0.5]], [[1.0, 0.0]], [[1.0], [2.0]],
    ...                                        [[0.0, 0.0], [0.0, 0.0]], 0.1))
    >>> k.shape, k.denominator.tolist()
    ((2, 2), [1.0, -0.5])
    """
    if isinstance(system, (Controller, MIMOController)):
        return system
    if not is_control_object(system):
        raise InputError(
            f"a controller must be a Controller, a MIMOController or a python-control "
            f"TransferFunction or StateSpace, got {type(system).__name__}"
        )
    domain, period = _timebase(system, dt, "controller")
    nums, dens = _polynomials(system)
    if system.ninputs == 1 and system.noutputs == 1:
        return Controller(domain, period, _strip(nums[0][0]), _strip(dens[0][0]))  # type: ignore[arg-type]
    num, den = _common_denominator(nums, dens)
    return MIMOController(
        domain,  # type: ignore[arg-type]
        period,
        num,
        den,
        inputs=_labels(system.input_labels),
        outputs=_labels(system.output_labels),
    )


def as_controller(controller: Any, dt: float | None = None) -> Controller | MIMOController | None:
    """``controller`` as the analysis takes it: None, native, or converted from python-control.

    ``dt`` is the family's sampling period, used only for a system made with ``dt=True``.

    Examples
    --------
    >>> import control
    >>> as_controller(None) is None, as_controller(control.tf([1.0], [1.0, 2.0])).domain
    (True, 's')
    >>> as_controller("PID")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    intervalsysid.errors.InputError: a controller must be a Controller, a MIMOController or ...
    """
    if controller is None:
        return None
    return controller_from_control(controller, dt)


def frequency_response_data(
    response: ArrayLike,
    frequency_hz: ArrayLike,
    dt: float | None,
    *,
    inputs: Any = None,
    outputs: Any = None,
    name: str | None = None,
) -> Any:
    """A response on a grid in Hz as a ``control.FrequencyResponseData`` (omega in rad/s).

    Parameters
    ----------
    response : array_like of complex, shape (F,) or (F, q, r)
        One value per frequency (SISO) or one ``q x r`` matrix per frequency.
    frequency_hz : array_like, shape (F,)
        Increasing; stored as ``omega = 2 pi f``.
    dt : float or None
        The timebase of the FRD: the sampling period of a discrete model, None or 0 for a
        continuous one.
    inputs, outputs : sequence of str, optional
        Signal names.
    name : str, optional
        The system's name.

    Examples
    --------
    >>> frd = frequency_response_data([1.0, 0.5j], [1.0, 2.0], 0.02, name="g")
    >>> frd.omega.round(4).tolist(), frd.dt, frd.frdata.shape
    ([6.2832, 12.5664], 0.02, (1, 1, 2))
    """
    control = _control()
    f = np.asarray(frequency_hz, dtype=float).ravel()
    g = np.asarray(response, dtype=complex)
    if g.shape[0] != f.size:
        raise InputError(
            f"the response has {g.shape[0]} values for {f.size} frequencies: give one per frequency"
        )
    if g.ndim == 3:
        g = np.moveaxis(g, 0, -1)  # (q, r, F), python-control's order
    kwargs: dict[str, Any] = {"dt": 0 if dt is None or (not math.isnan(dt) and dt == 0) else dt}
    if inputs is not None:
        kwargs["inputs"] = list(inputs)
    if outputs is not None:
        kwargs["outputs"] = list(outputs)
    if name is not None:
        kwargs["name"] = name
    return control.frd(g, 2 * np.pi * f, **kwargs)
