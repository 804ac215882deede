"""The nominal model ``g(z, p0)`` of a record: OKID, then ERA, then the transfer function.

This is the first stage of the data flow (the paper's Eq. 6-7) and the only place that
decides the settings the identification runs with: observer order, Hankel shape and
numerator degree, each defaulted from the order and the record when not given.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..data import IOData
from ..errors import InputError
from ..interval._display import Display, number
from ..simulate import decay_samples, free_response, simulate
from ..transfer import params_from_tf, ss_to_tf
from .era import MAX_HANKEL_SIZE, ERAResult, Mode, default_hankel_shape, era, modal_table
from .okid import OKIDResult, default_observer_order, okid, system_markov
from .outputerror import output_error_input_matrices

__all__ = [
    "MAX_HANKEL_SIZE",
    "MAX_OKID_UNKNOWNS",
    "MAX_ORDER",
    "NominalModel",
    "fit_percent",
    "identify_nominal",
    "response_with_initial_state",
    "validation_fit_percent",
]

MAX_ORDER = 100
"""Highest model order: the families' analysis is limited to this degree as well."""

MAX_OKID_UNKNOWNS = 4000
"""Most unknowns of one OKID least squares (``p (r + q) + r``): a million samples then cost
about 4e12 operations."""

# |D| below this many standard errors is indistinguishable from zero (about 0.3 % of
# draws of a truly zero D pass it by chance).
_FEEDTHROUGH_SIGNIFICANCE = 3.0


@dataclass(frozen=True, repr=False)
class NominalModel(Display):
    """An identified discrete-time model with its transfer function and modal table.

    :func:`identify_nominal` identifies one (OKID/ERA); :meth:`from_control` takes a
    python-control model instead, for the rest of the method to quantify around.

    Attributes
    ----------
    A, B, C, D : ndarray
        State space (ERA's balanced realisation).
    num : ndarray, shape (q, r, M + 1)
        Numerators over the common denominator, descending powers of ``z``.
    den : ndarray, shape (m + 1,)
        Monic denominator.
    dt : float
        Sampling period, seconds.
    hankel_singular_values : ndarray
        All singular values of ``H(0)``.
    modes : list of Mode
        Sorted by frequency.
    observer_order, hankel_rows, hankel_cols : int
        Settings used.
    feedthrough : dict
        How the numerator degree was chosen: ``{"estimated": bool, "D": ..., "D_std": ...,
        "rule": str}``.
    okid : OKIDResult
        The Markov-parameter fit behind the model.
    input_matrices : str
        Where ``B`` and ``D`` came from: ``"era"`` or ``"output-error"``.
    refinement : dict
        Empty for the OKID/ERA model; for a model refined by output error
        (:func:`~intervalsysid.identify.refine.refine_output_error`) ``{"method": "oe",
        "cost_initial", "cost", "iterations", "converged"}``; ``A, B, C, D`` are then in real
        modal form.
    origin : str
        ``"OKID/ERA"`` (identified) or ``"python-control"`` (:meth:`from_control`: then
        ``okid`` is None, and ``observer_order`` and the Hankel shape are the defaults for
        the record, used for the modal table only).
    """

    A: NDArray[np.float64]
    B: NDArray[np.float64]
    C: NDArray[np.float64]
    D: NDArray[np.float64]
    num: NDArray[np.float64]
    den: NDArray[np.float64]
    dt: float
    hankel_singular_values: NDArray[np.float64]
    modes: list[Mode]
    observer_order: int
    hankel_rows: int
    hankel_cols: int
    feedthrough: dict[str, Any] = field(default_factory=dict)
    okid: OKIDResult | None = None
    input_matrices: str = "era"
    refinement: dict[str, Any] = field(default_factory=dict)
    origin: str = "OKID/ERA"

    @classmethod
    def from_control(
        cls, system: Any, data: IOData, *, num_degree: int | None = None
    ) -> NominalModel:
        """A python-control model as the nominal model of ``data``, to quantify around.

        The later stages (error spectrum, chosen frequencies, realisations, families) take it
        as they take an identified model: ``quantify(data, nominal=system)`` does this
        conversion.  The modal table (frequencies, damping, MSV) and the Hankel singular
        values are the model's own, from its Hankel matrix with the default shape for the
        record (EMAC is then 1 for every mode: it measures an identification, and there was
        none).

        Parameters
        ----------
        system : control.StateSpace or control.TransferFunction
            Discrete, with the record's sampling period (``dt=True`` is taken as it), and as
            many inputs and outputs as the record.  A state space keeps its matrices, and its
            transfer function is computed as :func:`identify_nominal` computes an identified
            one's (so a :meth:`to_statespace` round trip gives the same numbers); a transfer
            function (one input, one output) keeps its coefficients (made monic) and gets the
            matrices of its controllable canonical form.
        data : IOData
            The record the model is the nominal of.
        num_degree : int, optional
            ``m`` (biproper) or ``m - 1`` (strictly proper); default ``m - 1`` when ``D = 0``.

        Raises
        ------
        InputError
            A continuous model or another sampling period (discretise it first), channels
            that differ from the record's, an order out of range, ``num_degree = m - 1``
            with ``D != 0``.

        Examples
        --------
        >>> from intervalsysid.examples import minimast
        >>> rec = minimast.generate(seed=0, process_noise_std=0, measurement_noise_std=0)
        >>> model = identify_nominal(rec.data, 6, num_degree=5)
        >>> again = NominalModel.from_control(model.to_statespace(), rec.data)
        >>> again.origin, bool(np.array_equal(again.parameters(), model.parameters()))
        ('python-control', True)
        """
        from ..interop import state_space_arrays

        A, B, C, D, tf = state_space_arrays(system, data.dt)
        m, r, q = A.shape[0], B.shape[1], C.shape[0]
        if (q, r) != (data.outputs, data.inputs):
            raise InputError(
                f"the nominal model has {q} output(s) x {r} input(s) but the record "
                f"{data.outputs} x {data.inputs}: give a model of the record's channels"
            )
        if not 1 <= m <= MAX_ORDER:
            raise InputError(
                f"the nominal model has {m} states: give a model of order 1 to {MAX_ORDER}"
            )
        if num_degree is not None and num_degree not in (m, m - 1):
            raise InputError(
                f"numerator degree {num_degree} must be the order {m} (biproper) or {m - 1} "
                "(strictly proper)"
            )
        feedthrough = bool(np.any(D != 0))
        strictly = (not feedthrough) if num_degree is None else num_degree == m - 1
        if strictly and feedthrough:
            raise InputError(
                f"num_degree {m - 1} makes the model strictly proper but its D is not zero: "
                f"give num_degree {m} (or a model with D = 0)"
            )
        if tf is None:
            num, den = ss_to_tf(A, B, C, D, strictly_proper=strictly)
        else:
            num1, den = tf
            full = np.concatenate([np.zeros(m + 1 - num1.size), num1])
            num = (full[1:] if strictly else full)[None, None, :]
        p = default_observer_order(m, q, data.samples, r)
        rows, cols = default_hankel_shape(m, q, r, p)
        # The model's own Hankel factors: observability [C; CA; ...], controllability [B AB ...].
        obs = np.vstack([C @ np.linalg.matrix_power(A, k) for k in range(rows)])
        ctr = np.hstack([np.linalg.matrix_power(A, k) @ B for k in range(cols)])
        own = ERAResult(
            A=A,
            B=B,
            C=C,
            D=D,
            hankel_singular_values=np.linalg.svd(obs @ ctr, compute_uv=False),
            rows=rows,
            cols=cols,
            observability=obs,
            controllability=ctr,
        )
        return cls(
            A=A,
            B=B,
            C=C,
            D=D,
            num=num,
            den=den,
            dt=data.dt,
            hankel_singular_values=own.hankel_singular_values,
            modes=modal_table(own, data.dt),
            observer_order=p,
            hankel_rows=rows,
            hankel_cols=cols,
            feedthrough={"estimated": not strictly, "rule": "given", "D": D, "D_std": None},
            okid=None,
            input_matrices="given",
            origin="python-control",
        )

    @property
    def order(self) -> int:
        """Model order ``m``."""
        return int(self.A.shape[0])

    @property
    def num_degree(self) -> int:
        """Numerator degree ``M`` (``m`` or ``m - 1``)."""
        return int(self.num.shape[-1] - 1)

    @property
    def is_siso(self) -> bool:
        return self.num.shape[0] == 1 and self.num.shape[1] == 1

    @property
    def poles(self) -> NDArray[np.complex128]:
        return np.linalg.eigvals(self.A)

    @property
    def stable(self) -> bool:
        """All poles strictly inside the unit circle."""
        return bool(np.all(np.abs(self.poles) < 1.0))

    def parameters(self) -> NDArray[np.float64]:
        """``p0 = [d_{m-1}, ..., d_0, n_M, ..., n_0]`` (Eq. 7); with several channels
        ``[d_{m-1}, ..., d_0, n_11, n_12, ..., n_qr]``, each numerator in descending powers,
        outputs first (:func:`~intervalsysid.realize.matrix.matrix_parameters`)."""
        if not self.is_siso:
            return np.concatenate([self.den[1:], self.num.reshape(-1)])
        return params_from_tf(self.num[0, 0], self.den)

    def summary(self) -> str:
        """A few lines for a terminal or a notebook: orders and the modal table."""
        q, r = self.num.shape[:2]
        lines = [
            f"order {self.order}, numerator degree {self.num_degree}, {r} input(s) x {q} "
            f"output(s), dt = {self.dt:g} s, {'stable' if self.stable else 'UNSTABLE'}",
            f"OKID observer order {self.observer_order}, ERA Hankel {self.hankel_rows} x "
            f"{self.hankel_cols} blocks"
            if self.origin == "OKID/ERA"
            else f"given as a {self.origin} model (not identified here)",
        ]
        for k, md in enumerate(self.modes, 1):
            lines.append(
                f"  mode {k}: {md.frequency_hz:.4f} Hz, damping {100 * md.damping_ratio:.3f} %, "
                f"EMAC {md.emac:.3f}, MSV {md.msv:.3e}"
            )
        return "\n".join(lines)

    def __repr__(self) -> str:
        return f"<NominalModel: {self.summary().splitlines()[0]}>"

    def _display_rows(self) -> list[tuple[str, str]]:
        q, r = self.num.shape[:2]
        rows = [
            ("order", f"{self.order} (numerator degree {self.num_degree})"),
            ("channels", f"{r} input(s) x {q} output(s)"),
            ("dt", f"{self.dt:g} s"),
            ("stable", "yes" if self.stable else "NO"),
            ("origin", self.origin),
        ]
        if self.origin == "OKID/ERA":
            rows.append(
                (
                    "OKID / ERA",
                    f"observer order {self.observer_order}, Hankel {self.hankel_rows} x "
                    f"{self.hankel_cols} blocks",
                )
            )
        for k, md in enumerate(self.modes, 1):
            rows.append(
                (
                    f"mode {k}",
                    f"{number(md.frequency_hz)} Hz, damping {number(100 * md.damping_ratio)} %",
                )
            )
        return rows

    def frequency_response(
        self, frequency_hz: ArrayLike | None = None, *, omega: ArrayLike | None = None
    ) -> NDArray[np.complex128]:
        """``g(exp(j 2 pi f dt), p0)``, shape ``(len(f), q, r)``; the grid in Hz or rad/s."""
        from ..interval.interop import frequency_hz_of

        f = frequency_hz_of(frequency_hz, omega, "frequency_response")
        if f is None:
            raise InputError("frequency_response needs frequency_hz (Hz) or omega (rad/s)")
        z = np.exp(2j * np.pi * f * self.dt)
        return _freqresp(self.num, self.den, z)

    def to_statespace(self) -> Any:
        """The model as a ``control.StateSpace`` with its sampling period."""
        import control

        return control.ss(self.A, self.B, self.C, self.D, self.dt)

    def to_transfer_function(self) -> Any:
        """The model as a ``control.TransferFunction`` (common denominator)."""
        import control

        q, r = self.num.shape[:2]
        nums = [[list(self.num[i, j]) for j in range(r)] for i in range(q)]
        dens = [[list(self.den) for _ in range(r)] for _ in range(q)]
        return control.tf(nums, dens, self.dt)


def _freqresp(
    num: NDArray[np.float64], den: NDArray[np.float64], z: NDArray[np.complex128]
) -> NDArray[np.complex128]:
    d = np.polyval(den, z)
    q, r, _ = num.shape
    out = np.empty((z.size, q, r), dtype=complex)
    for i in range(q):
        for j in range(r):
            out[:, i, j] = np.polyval(num[i, j], z) / d
    return out


def identify_nominal(
    data: IOData,
    order: int,
    num_degree: int | None = None,
    observer_order: int | None = None,
    hankel_rows: int | None = None,
    hankel_cols: int | None = None,
    solver: str = "qr",
    input_matrices: str = "auto",
    modes: bool = True,
    refine: str = "none",
) -> NominalModel:
    """Identify the nominal model of ``order`` states by OKID and ERA.

    Parameters
    ----------
    data : IOData
    order : int
        ``m >= 1``.
    num_degree : int, optional
        ``m`` (biproper: ``D`` estimated) or ``m - 1`` (strictly proper: ``D = 0``
        imposed).  By default ``D`` is estimated and dropped when it is not significant
        (below three standard errors), which is the usual case for sampled mechanical
        systems with a displacement output.
    observer_order : int, optional
        OKID's ``p`` (default :func:`~intervalsysid.identify.okid.default_observer_order`).
    hankel_rows, hankel_cols : int, optional
        ERA block sizes (default :func:`~intervalsysid.identify.era.default_hankel_shape`).
    solver : {"qr", "gram"}
        How OKID solves its least squares (see :func:`~intervalsysid.identify.okid.okid`);
        the bootstrap uses ``"gram"``, 20 times faster on a million samples.
    input_matrices : {"auto", "era", "output-error"}
        Where ``B`` and ``D`` come from: ERA's first block column and ``Y_0`` (the paper's
        method), or the output-error least squares of
        :func:`~intervalsysid.identify.outputerror.output_error_input_matrices` with ERA's
        ``A`` and ``C`` fixed.  ``"auto"`` (the default) is ``"era"`` for one input and one
        output (the paper's model, unchanged) and ``"output-error"`` for several channels,
        where ERA's ``B`` is the weak part (docs/mimo.md).
    modes : bool
        Compute the modal table (frequency, damping, MSV, EMAC of each mode).  The bootstrap,
        which keeps only each redraw's parameters and stability, passes False: the table
        is then empty, and a fifth of an identification's time is saved.
    refine : {"none", "oe"}
        ``"oe"``: refine the OKID/ERA model by minimising its simulated output error
        (:func:`~intervalsysid.identify.refine.refine_output_error`; one input and one
        output), recorded in ``refinement``.

    Returns
    -------
    NominalModel

    Raises
    ------
    InputError
        Order or numerator degree out of range, observer order too large for the record,
        order beyond what the data support.

    Examples
    --------
    >>> from intervalsysid.examples import minimast
    >>> rec = minimast.generate(seed=0, process_noise_std=0, measurement_noise_std=0)
    >>> model = identify_nominal(rec.data, order=6, num_degree=5)
    >>> bool(np.allclose(model.den, minimast.actual_system().den, atol=1e-9))
    True
    """
    if refine not in ("none", "oe"):
        raise InputError(f"unknown refinement '{refine}': use --refine none or oe")
    if refine == "oe":
        from .refine import check_refinable

        check_refinable(data)
    m = _positive_int(order, "order", "--order M")
    if m > MAX_ORDER:
        raise InputError(
            f"order {m} is above the limit of {MAX_ORDER} (the analysis of a family of that "
            "degree takes minutes, and double precision gives up on its roots beyond it): "
            f"lower --order to at most {MAX_ORDER}"
        )
    q, r = data.outputs, data.inputs
    if num_degree is not None:
        M = _positive_int(num_degree, "numerator degree", "--num-degree", allow_zero=True)
        if M not in (m, m - 1):
            raise InputError(
                f"numerator degree {M} must be the order {m} (biproper) or {m - 1} "
                f"(strictly proper): pass --num-degree {m} or {m - 1}"
            )
    else:
        M = None
    p_min = -(-m // q)
    if observer_order is None:
        p = default_observer_order(m, q, data.samples, r)
    else:
        p = _positive_int(observer_order, "observer order", "--observer-order P")
    if p * q < m:
        raise InputError(
            f"order {m} is above what observer order {p} supports ({p} x {q} output(s) = "
            f"{p * q} states at most): raise --observer-order to at least {p_min}"
        )
    n_unknowns = p * (r + q) + r
    if n_unknowns > MAX_OKID_UNKNOWNS:
        raise InputError(
            f"observer order {p} gives OKID {n_unknowns} unknowns per output ({r + q} "
            f"channels), above the limit of {MAX_OKID_UNKNOWNS}: lower --observer-order"
        )
    if data.samples - p < 2 * n_unknowns:
        raise InputError(
            f"{data.samples} samples are too few for order {m} with observer order {p}: "
            f"OKID needs at least {2 * n_unknowns + p}; supply a longer record, or lower "
            "--observer-order (and --order)"
        )

    rows, cols = default_hankel_shape(m, q, r, p)
    rows = (
        rows if hankel_rows is None else _positive_int(hankel_rows, "Hankel rows", "--hankel-rows")
    )
    cols = (
        cols
        if hankel_cols is None
        else _positive_int(hankel_cols, "Hankel columns", "--hankel-cols")
    )
    if max(rows * q, cols * r) > MAX_HANKEL_SIZE:
        raise InputError(
            f"a Hankel matrix of {rows} x {cols} blocks is {rows * q} x {cols * r}, above the "
            f"limit of {MAX_HANKEL_SIZE} rows or columns: lower --hankel-rows/--hankel-cols"
        )

    how_b = _input_matrices_rule(input_matrices, q, r)
    estimate_d = M != m - 1
    fit = okid(data.u, data.y, p, feedthrough=estimate_d, solver=solver)
    rule = "given" if M is not None else "auto"
    d_est = fit.D.copy()
    d_std = fit.d_std
    if M is None:
        # The size of the first few Markov parameters (the recursion: a scale only).
        scale = np.max(np.abs(system_markov(fit.observer_markov, min(p, 10))[1:]))
        negligible = np.abs(d_est) <= 1e-9 * scale
        insignificant = (
            np.abs(d_est) < _FEEDTHROUGH_SIGNIFICANCE * d_std
            if d_std is not None
            else np.zeros_like(d_est, dtype=bool)
        )
        if np.all(negligible | insignificant):
            fit = okid(data.u, data.y, p, feedthrough=False, solver=solver)
            estimate_d = False
    Y = fit.markov(rows + cols + 1)
    realized = era(Y, m, rows, cols)
    if not estimate_d:
        realized = replace(realized, D=np.zeros((q, r)))
    if how_b == "output-error":
        B, D, _ = output_error_input_matrices(
            realized.A, realized.C, data.u, data.y, feedthrough=estimate_d
        )
        realized = replace(realized, B=B, D=D)
    num, den = ss_to_tf(
        realized.A, realized.B, realized.C, realized.D, strictly_proper=not estimate_d
    )
    D = realized.D
    model = NominalModel(
        A=realized.A,
        B=realized.B,
        C=realized.C,
        D=D,
        num=num,
        den=den,
        dt=data.dt,
        hankel_singular_values=realized.hankel_singular_values,
        modes=modal_table(realized, data.dt) if modes else [],
        observer_order=p,
        hankel_rows=rows,
        hankel_cols=cols,
        feedthrough={
            "estimated": bool(estimate_d),
            "rule": rule,
            "D": d_est,
            "D_std": d_std,
        },
        okid=fit,
        input_matrices=how_b,
    )
    if refine == "oe":
        from .refine import refine_output_error

        refined = refine_output_error(model, data)
        model = replace(refined.model, refinement=refined.to_dict())
    return model


def fit_percent(model: NominalModel, data: IOData) -> NDArray[np.float64]:
    """Simulation fit per output, ``100 (1 - |y - yhat| / |y - mean(y)|)``.

    ``yhat`` is the response of the model to the record's input from zero initial state
    (Eq. 8); 100 is a perfect fit, 0 no better than the mean, negative worse.

    Examples
    --------
    >>> from intervalsysid.examples import minimast
    >>> rec = minimast.generate(seed=0, process_noise_std=0, measurement_noise_std=0)
    >>> bool(fit_percent(identify_nominal(rec.data, 6, num_degree=5), rec.data)[0] > 99.999)
    True
    """
    # An unstable model may diverge over the record: its fit is then -inf (null in JSON).
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        yhat = simulate(model.A, model.B, model.C, model.D, data.u)
        err = np.linalg.norm(data.y - yhat, axis=0)
        err = np.where(np.isfinite(err), err, np.inf)
        spread = np.linalg.norm(data.y - data.y.mean(axis=0), axis=0)
        fit = 100.0 * (1.0 - err / spread)
    return np.where(spread > 0, fit, np.nan)


def response_with_initial_state(model: NominalModel, data: IOData) -> NDArray[np.float64] | None:
    """The model's response to ``u`` from the least-squares initial state (None on overflow).

    A record rarely starts at rest: from a zero state the response misses the initial
    transient, which then sits in the residual (in a bootstrap's surrogate, spread over the
    whole record, it inflates every redraw's noise 25 times on a Mini-Mast record started in
    steady state; in a validation it penalises the model for a state it could not know).
    The free responses ``C A^k e_i`` of the unit initial states are the regressors of the
    initial state.  Shape ``(N,)`` for one output; ``(N, q)`` for several, each channel
    weighted by its RMS in the fit (as the output-error fit of ``B`` and ``D`` is).

    Examples
    --------
    >>> from intervalsysid.examples import minimast
    >>> rec = minimast.generate(seed=0, process_noise_std=0, measurement_noise_std=0)
    >>> model = identify_nominal(rec.data, 6, num_degree=5)
    >>> yhat = response_with_initial_state(model, rec.data)
    >>> bool(np.max(np.abs(yhat - rec.data.y[:, 0])) < 1e-8 * np.max(np.abs(rec.data.y)))
    True
    """
    # An unstable model overflows over a long record: the caller says what that means.
    # Past the free responses' decay (exact zeros) the rows add nothing to the least squares.
    K = decay_samples(model.A, data.samples)
    with np.errstate(over="ignore", invalid="ignore"):
        forced = simulate(model.A, model.B, model.C, model.D, data.u)
        free = free_response(model.A, model.C, K)  # (K, q, n)
    if not (np.all(np.isfinite(forced)) and np.all(np.isfinite(free))):
        return None
    if data.outputs == 1:
        x0, *_ = np.linalg.lstsq(free[:, 0, :], data.y[:K, 0] - forced[:K, 0], rcond=None)
        out = forced[:, 0].copy()
        out[:K] += free[:, 0, :] @ x0
        return out
    w = 1.0 / np.maximum(np.sqrt(np.mean(data.y**2, axis=0)), np.finfo(float).tiny)
    x0, *_ = np.linalg.lstsq(
        (free * w[None, :, None]).reshape(-1, model.order),
        ((data.y[:K] - forced[:K]) * w).reshape(-1),
        rcond=None,
    )
    out = forced.copy()
    out[:K] += free @ x0
    return out


def validation_fit_percent(model: NominalModel, data: IOData) -> NDArray[np.float64]:
    """Fit per output on a record the model was not identified from (``-inf`` if it diverges).

    ``100 (1 - |y - yhat| / |y - mean(y)|)`` with ``yhat`` the response from the initial
    state that fits this record best (:func:`response_with_initial_state`), as a held-out
    validation is scored in the field (MATLAB's ``compare``).

    Examples
    --------
    >>> from intervalsysid.examples import minimast
    >>> rec = minimast.generate(seed=0, process_noise_std=0, measurement_noise_std=0)
    >>> model = identify_nominal(rec.data, 6, num_degree=5)
    >>> bool(validation_fit_percent(model, rec.data)[0] > 99.999)
    True
    """
    yhat = response_with_initial_state(model, data)
    if yhat is None:
        return np.full(data.outputs, -np.inf)
    yhat = yhat.reshape(data.samples, data.outputs)
    with np.errstate(divide="ignore", invalid="ignore"):
        err = np.linalg.norm(data.y - yhat, axis=0)
        spread = np.linalg.norm(data.y - data.y.mean(axis=0), axis=0)
        fit = 100.0 * (1.0 - err / spread)
    return np.where(spread > 0, fit, np.nan)


INPUT_MATRIX_RULES = ("auto", "era", "output-error")


def _input_matrices_rule(rule: str, outputs: int, inputs: int) -> str:
    if rule not in INPUT_MATRIX_RULES:
        raise InputError(
            f"unknown input-matrix rule {rule!r}: use one of {', '.join(INPUT_MATRIX_RULES)}"
        )
    if rule == "auto":
        return "era" if outputs * inputs == 1 else "output-error"
    return rule


def _positive_int(value: Any, what: str, flag: str, allow_zero: bool = False) -> int:
    try:
        v = int(value)
    except (TypeError, ValueError) as exc:
        raise InputError(
            f"{what} {value!r} is not an integer: pass {flag} with an integer"
        ) from exc
    if v != value or v < (0 if allow_zero else 1):
        lo = 0 if allow_zero else 1
        raise InputError(f"{what} {value!r} must be an integer >= {lo}: pass {flag}")
    return v
