"""Bootstrap of the nominal identification: redraw the record, re-identify, collect ``p*``.

Each redraw keeps the input and the nominal model's response ``yhat`` and replaces the
output error ``y_e = y - yhat`` by a surrogate that keeps what the residual looks like:

- ``"phase"`` (default): the same DFT magnitude with independent uniform random phases
  (a phase-randomised surrogate: same power spectrum, hence the same colour of noise);
- ``"block"``: a moving-block bootstrap, blocks of ``block_length`` samples drawn with
  replacement (keeps short-range dependence and any non-Gaussian shape).

``yhat`` is the nominal response from the least-squares initial state (a record rarely
starts at rest, and an initial transient left in ``y_e`` would be spread over every
redraw).  The nominal model is then identified afresh from ``(u, yhat + y_e*)`` with exactly the
settings of the original (order, numerator degree, observer order, Hankel shape).  Draw
``b`` uses the generator ``default_rng([seed, b])``, so a draw's data do not depend on how
the draws are spread over processes.  A redraw whose identification fails is counted with
its reason, an unstable one is kept and counted; neither is dropped silently.
"""

from __future__ import annotations

import copy
from collections.abc import Callable
from concurrent.futures import Executor, as_completed
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray
from threadpoolctl import threadpool_limits

from ..data import IOData
from ..errors import InputError
from ..interval._display import Display
from ..parallel import chunks, default_jobs, process_pool, shared, stop_pool, worker_state
from . import leverage
from .nominal import NominalModel, identify_nominal, response_with_initial_state

__all__ = [
    "CORRECTIONS",
    "MAX_DRAWS",
    "MAX_FAILED_SHARE",
    "MAX_IDENTIFICATIONS",
    "MIN_DRAWS",
    "RESAMPLINGS",
    "BootstrapDraws",
    "bootstrap_nominal",
    "restored_residual",
    "surrogate_residual",
]

RESAMPLINGS = ("phase", "block", "gaussian")

CORRECTIONS = ("none", "linear", "leverage")
"""How the output error is restored before it is resampled (:mod:`.leverage`): not at all,
the power a refit of ``B``, ``D`` and the initial state absorbs (``"linear"``), or that and
what a refit of the poles absorbs (``"leverage"``)."""

MIN_DRAWS = 20

MAX_DRAWS = 100_000
"""Most redraws of one bootstrap level."""

MAX_IDENTIFICATIONS = 1_000_000
"""Most identifications of a whole (double) bootstrap; at 1.5 ms each on Mini-Mast and
0.1 s each on a million samples, the limit is about 25 minutes and 28 hours."""
"""Fewer redraws cannot estimate a spread, let alone a 95 % bound: refused."""

MAX_FAILED_SHARE = 0.1
"""More failed re-identifications than this share and the bootstrap is refused."""


def surrogate_residual(
    y_e: NDArray[np.float64],
    rng: np.random.Generator,
    method: str = "phase",
    block_length: int | None = None,
    spectrum: NDArray[np.complex128] | None = None,
) -> NDArray[np.float64]:
    """One surrogate of the output error (see the module docstring).

    ``spectrum``, when given, is ``numpy.fft.rfft(y_e, axis=0)``: the redraws around one
    output error share it (one transform instead of one per redraw: a fifth of a redraw's
    time on a million samples), and the surrogate is the same as without it.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> e = rng.standard_normal(64)
    >>> s = surrogate_residual(e, np.random.default_rng(1))
    >>> bool(np.allclose(np.abs(np.fft.rfft(s)), np.abs(np.fft.rfft(e))))
    True
    """
    e = np.asarray(y_e, dtype=float)
    if e.ndim == 2:
        return _surrogate_channels(e, rng, method, block_length, spectrum)
    n = e.size
    if method == "phase":
        E = np.fft.rfft(e) if spectrum is None else spectrum
        phases = rng.uniform(0.0, 2.0 * np.pi, E.size)
        phases[0] = 0.0 if E[0].real >= 0 else np.pi  # DC stays real
        if n % 2 == 0:
            phases[-1] = 0.0 if E[-1].real >= 0 else np.pi  # so does Nyquist
        return np.fft.irfft(np.abs(E) * np.exp(1j * phases), n=n)
    if method == "gaussian":
        # Complex Gaussian DFT with the observed power as its variance: the power of each
        # bin varies from redraw to redraw, as it does between records.
        E = np.fft.rfft(e) if spectrum is None else spectrum
        xi = (rng.standard_normal(E.size) + 1j * rng.standard_normal(E.size)) / np.sqrt(2)
        xi[0] = xi[0].real * np.sqrt(2)
        if n % 2 == 0:
            xi[-1] = xi[-1].real * np.sqrt(2)
        return np.fft.irfft(np.abs(E) * xi, n=n)
    if method == "block":
        L = int(block_length) if block_length else max(1, round(4 * n ** (1.0 / 3.0)))
        L = min(L, n)
        starts = rng.integers(0, n - L + 1, size=-(-n // L))
        return np.concatenate([e[s : s + L] for s in starts])[:n]
    raise InputError(f"unknown resampling '{method}': use 'phase' or 'block'")


def _surrogate_channels(
    e: NDArray[np.float64],
    rng: np.random.Generator,
    method: str,
    block_length: int | None,
    spectrum: NDArray[np.complex128] | None = None,
) -> NDArray[np.float64]:
    """A surrogate of several output channels at once, shape ``(N, q)``.

    Every frequency's DFT values are turned by one random phase common to all channels (or
    multiplied by one common Gaussian factor), and blocks are common too, so that the
    surrogate keeps the channels' cross-spectra as well as each one's spectrum: the output
    errors of a structure's sensors are correlated (one unmeasured force drives them all).
    """
    n = e.shape[0]
    if method in ("phase", "gaussian"):
        E = np.fft.rfft(e, axis=0) if spectrum is None else spectrum
        if method == "phase":
            factor = np.exp(1j * rng.uniform(0.0, 2.0 * np.pi, E.shape[0]))
            factor[0] = 1.0  # DC and Nyquist stay real
            if n % 2 == 0:
                factor[-1] = 1.0
            return np.fft.irfft(E * factor[:, None], n=n, axis=0)
        xi = (rng.standard_normal(E.shape[0]) + 1j * rng.standard_normal(E.shape[0])) / np.sqrt(2)
        xi[0] = xi[0].real * np.sqrt(2)
        if n % 2 == 0:
            xi[-1] = xi[-1].real * np.sqrt(2)
        return np.fft.irfft(E * xi[:, None], n=n, axis=0)
    if method == "block":
        L = int(block_length) if block_length else max(1, round(4 * n ** (1.0 / 3.0)))
        L = min(L, n)
        starts = rng.integers(0, n - L + 1, size=-(-n // L))
        return np.concatenate([e[s : s + L] for s in starts], axis=0)[:n]
    raise InputError(f"unknown resampling '{method}': use 'phase' or 'block'")


@dataclass(frozen=True, repr=False)
class BootstrapDraws(Display):
    """The re-identified parameter vectors and what happened to every redraw.

    Attributes
    ----------
    parameters : ndarray, shape (B_ok, n_p)
        ``p*`` of the redraws that identified (Eq. 16 order), unstable ones included.
    draws : int
        ``B`` asked for.
    failed : list of dict
        ``{"draw", "reason"}`` of the redraws whose identification failed.
    unstable : int
        Redraws that gave an unstable model (kept in ``parameters``).
    resampling : str
    block_length : int or None
    seed : int
    jobs : int
        Processes used.
    inner : list of ndarray or None
        Double bootstrap: for each of the first draws, the re-identified parameters of its
        own redraws (rows).
    inner_parameters_of : ndarray or None
        The first-level parameters those inner redraws were made around (rows).
    okid_solver : str
        How the redraws' OKID solved its least squares (``"gram"``, with the QR as fallback).
    estimator : str
        ``"okid-era"`` (each redraw identified afresh) or ``"oe-refit"`` (a nominal model
        refined by output error: each redraw refit from it, ``refine.OutputErrorRefit``).
    correction : str
        How the output error was restored before resampling (:data:`CORRECTIONS`), at both
        levels of a double bootstrap.
    kept_power : float or None
        The share of the noise's power the nominal model's fit kept in its output error
        (:func:`~.leverage.kept_power`; None: not corrected).
    """

    parameters: NDArray[np.float64]
    draws: int
    failed: list[dict[str, Any]] = field(default_factory=list)
    unstable: int = 0
    resampling: str = "phase"
    block_length: int | None = None
    seed: int = 0
    jobs: int = 1
    inner: list[NDArray[np.float64]] | None = None
    inner_parameters_of: NDArray[np.float64] | None = None
    okid_solver: str = "qr"
    estimator: str = "okid-era"
    correction: str = "none"
    kept_power: float | None = None

    def second_level(
        self,
    ) -> tuple[list[NDArray[np.float64]] | None, NDArray[np.float64] | None]:
        """``(inner, inner_of)`` of the redraws whose own redraws identified (at least one);
        ``(None, None)`` without a double bootstrap.  What the double-bootstrap factor takes.

        Examples
        --------
        >>> d = BootstrapDraws(np.zeros((2, 1)), 2, [], 0, "phase", None, 0, 1,
        ...                    [np.ones((3, 1)), np.zeros((0, 1))], np.array([[1.0], [2.0]]))
        >>> inner, of = d.second_level()
        >>> len(inner), of.tolist()
        (1, [[1.0]])
        """
        if self.inner is None or self.inner_parameters_of is None:
            return None, None
        keep = [len(x) > 0 for x in self.inner]
        inner = [np.atleast_2d(x) for x, k in zip(self.inner, keep, strict=True) if k]
        return inner, self.inner_parameters_of[keep]

    def summary(self) -> str:
        """One line for a terminal or a notebook."""
        inner = (
            ""
            if self.inner is None
            else f", {len(self.inner)} redrawn {max((len(x) for x in self.inner), default=0)} times"
        )
        return (
            f"{self.parameters.shape[0]} of {self.draws} redraws identified ({self.resampling}, "
            f"seed {self.seed}{inner}; {len(self.failed)} failed, {self.unstable} unstable)"
        )

    def __repr__(self) -> str:
        return f"<BootstrapDraws: {self.summary()}>"

    def to_dict(self) -> dict[str, Any]:
        return {
            "draws": self.draws,
            "identified": int(self.parameters.shape[0]),
            "failed": len(self.failed),
            "failed_reasons": self.failed[:10],
            "unstable": self.unstable,
            "resampling": self.resampling,
            "block_length": self.block_length,
            "seed": self.seed,
            "okid_solver": self.okid_solver,
            "estimator": self.estimator,
            "correction": self.correction,
            "kept_power": self.kept_power,
            "inner_draws": None
            if self.inner is None
            else {
                "outer": len(self.inner),
                "each": int(max((len(x) for x in self.inner), default=0)),
            },
        }


# How every redraw's OKID solves its least squares (identify.okid: same estimate to ~1e-8).
OKID_SOLVER = "gram"


@dataclass(frozen=True)
class DrawState:
    """What every redraw needs (read-only): passed to the tasks, never kept in a global."""

    u: NDArray[np.float64]
    dt: float
    yhat: NDArray[np.float64]
    y_e: NDArray[np.float64]
    seed: int
    method: str
    block_length: int | None
    inner: int
    inner_for: int
    settings: dict[str, Any]
    # A nominal model refined by output error: its pole coordinates, their kinds and
    # whether D is estimated; every redraw is then refit from there (refine.OutputErrorRefit).
    refit: tuple[NDArray[np.float64], tuple[str, ...], bool] | None = None
    template: NominalModel | None = None
    # rfft of y_e, shared by the first-level surrogates (None: computed per redraw).
    y_e_spectrum: NDArray[np.complex128] | None = None
    # The checked record (its u and dt are the redraws'): each redraw swaps in its output.
    base: IOData | None = None
    # Per DFT bin (and output), 1 / sqrt(kept share) of the nominal model's fit: the
    # second level's residuals are restored with it (None: not corrected).
    gain: NDArray[np.float64] | None = None


DrawResult = tuple[int, NDArray[np.float64] | None, bool, str, Any]


def _residual_spectrum(st: DrawState, y_e: NDArray[np.float64]) -> NDArray[np.complex128] | None:
    """What every surrogate of ``y_e`` shares: its transform (None for block resampling)."""
    return None if st.method == "block" else np.fft.rfft(y_e, axis=0)


def _redraw(
    st: DrawState,
    yhat: NDArray[np.float64],
    y_e: NDArray[np.float64],
    rng: np.random.Generator,
    spectrum: NDArray[np.complex128] | None = None,
) -> NDArray[np.float64]:
    return yhat + surrogate_residual(y_e, rng, st.method, st.block_length, spectrum)


_REFITS: dict[bytes, Any] = {}
"""This process's output-error refits, by their starting poles (a few: the nominal model's
and the current outer draw's)."""


def _refit(st: DrawState, theta: NDArray[np.float64]) -> Any:
    from .refine import OutputErrorRefit

    key = np.asarray(theta, dtype=float).tobytes()
    if key not in _REFITS:
        if len(_REFITS) >= 4:
            _REFITS.pop(next(iter(_REFITS)))
        assert st.refit is not None and st.template is not None
        _, kinds, feedthrough = st.refit
        _REFITS[key] = OutputErrorRefit(theta, list(kinds), st.u[:, 0], feedthrough, st.template)
    return _REFITS[key]


def _identify(
    st: DrawState, y: NDArray[np.float64], start: NDArray[np.float64] | None = None
) -> tuple[NominalModel | None, str]:
    """A redraw's estimate: OKID/ERA with the nominal model's settings, or, for a refined
    nominal model, the output-error refit from ``start`` (default: the nominal model's
    poles), its poles kept in ``refinement["theta"]`` for a second level."""
    if st.refit is not None:
        theta0 = st.refit[0] if start is None else start
        model, theta = _refit(st, theta0).model(y if y.ndim == 1 else y[:, 0])
        if not np.all(np.isfinite(model.parameters())):
            return None, "non-finite parameters"
        return replace(model, refinement={"method": "oe", "theta": theta}), ""
    try:
        # The Gram-matrix OKID: 20 times faster than the QR on a million samples.
        model = identify_nominal(
            _redraw_data(st, y),
            **st.settings,
            solver=OKID_SOLVER,
            modes=False,  # only the parameters and the stability of a redraw are kept
        )
    except InputError as exc:
        return None, str(exc)
    if not np.all(np.isfinite(model.parameters())):
        return None, "non-finite parameters"
    return model, ""


def one_draw(st: DrawState, b: int) -> DrawResult:
    """Draw ``b``: its re-identified parameters and, for the first ``inner_for`` draws,
    the parameters of its own ``inner`` redraws (the second level of a double bootstrap).

    Every draw has a generator of its own, seeded by ``(seed, b)``: the draws do not depend
    on how they are spread over workers.
    """
    y = _redraw(st, st.yhat, st.y_e, np.random.default_rng([st.seed, b]), st.y_e_spectrum)
    model, reason = _identify(st, y)
    if model is None:
        return b, None, False, reason, None
    inner = None
    if b < st.inner_for:
        data_b = _redraw_data(st, y)
        try:
            yhat_b = _response_with_initial_state(model, data_b)
        except InputError:
            # No second level around an overflowing redraw: it counts as failed.
            return b, None, False, "unstable redraw whose response overflows", None
        e_b = y - yhat_b
        if st.gain is not None:
            # An outer redraw's fit absorbs what the nominal model's did (the same model
            # space, the same noise spectrum to first order): its residual is restored by
            # the same gain.  (Restoring each outer residual by its own redraw's fit
            # instead gave the same factors, median k 3.23 against 3.25 over 100 records at
            # three times the noise, for 40 % more time: docs/calibration.md.)
            e_b = _restored_by(e_b, st.gain)
        spectrum_b = _residual_spectrum(st, e_b)
        rows = []
        start = model.refinement.get("theta") if model.refinement else None
        for i in range(st.inner):
            rng = np.random.default_rng([st.seed, b, i])
            m_i, _ = _identify(st, _redraw(st, yhat_b, e_b, rng, spectrum_b), start)
            if m_i is not None:
                rows.append(m_i.parameters())
        inner = np.array(rows)
    return b, model.parameters(), model.stable, "", inner


def _restored_by(y_e: NDArray[np.float64], gain: NDArray[np.float64]) -> NDArray[np.float64]:
    spectrum = np.fft.rfft(y_e, axis=0) * gain
    return np.fft.irfft(spectrum, n=y_e.shape[0], axis=0)


def restored_residual(
    correction: str,
    model: NominalModel,
    data: IOData,
    y_e: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64] | None]:
    """``y_e`` with what ``model``'s fit to ``data`` absorbed put back (:mod:`.leverage`),
    and the kept share per DFT bin (and output); unchanged (and None) for ``"none"`` or
    past :data:`~.leverage.MAX_SAMPLES`.

    Examples
    --------
    >>> from intervalsysid.examples.demo import example_run
    >>> res = example_run()
    >>> y_e = res.data.y[:, 0] - response_with_initial_state(res.nominal, res.data)
    >>> fixed, kept = restored_residual("leverage", res.nominal, res.data, y_e)
    >>> bool(np.sum(fixed**2) > np.sum(y_e**2)), kept.shape
    (True, (1001,))
    """
    if correction == "none" or data.samples * data.outputs > leverage.MAX_SAMPLES:
        return y_e, None
    # The outputs weighted as the fit of the initial state weighs them.
    weights = 1.0 / np.maximum(np.sqrt(np.mean(data.y**2, axis=0)), np.finfo(float).tiny)
    space = leverage.response_space(
        model.A,
        model.B,
        model.C,
        model.D,
        data.u,
        data.y,
        feedthrough=model.num_degree == model.order,
        poles=correction == "leverage",
        weights=weights,
    )
    return leverage.restore_absorbed(y_e, space, weights=weights)


def _redraw_data(st: DrawState, y: NDArray[np.float64]) -> IOData:
    """The record of a redraw: the checked record's input with the output ``y``.

    Only the output is new, and it is the model's response plus a surrogate of a residual:
    it is checked for finiteness only, not validated again as a user's record is (a
    hundredth of a second per redraw of a million samples).
    """
    y2 = _columns(y)
    if st.base is None:
        return IOData(u=st.u, y=y2, dt=st.dt)
    if not np.all(np.isfinite(y2)):
        bad = np.argwhere(~np.isfinite(y2))[0]
        raise InputError(
            f"output has a non-finite value ({y2[bad[0], bad[1]]}) at sample {bad[0] + 1}, "
            f"channel {bad[1] + 1}: the redraw overflowed"
        )
    out = copy.copy(st.base)
    object.__setattr__(out, "y", y2)
    return out


def _columns(y: NDArray[np.float64]) -> NDArray[np.float64]:
    return y[:, None] if y.ndim == 1 else y


def draw_range(st: DrawState | None, draws: range) -> list[DrawResult]:
    """The draws ``draws`` (a task); ``st`` None: the state of this worker's pool."""
    state = worker_state("bootstrap") if st is None else st
    with threadpool_limits(1):  # small problems: one BLAS thread beats several contending
        return [one_draw(state, b) for b in draws]


def _response_with_initial_state(nominal: NominalModel, data: IOData) -> NDArray[np.float64]:
    """:func:`~intervalsysid.identify.nominal.response_with_initial_state`, refused when the
    model's response overflows (no redraw can be made around it)."""
    yhat = response_with_initial_state(nominal, data)
    if yhat is None:
        radius = float(np.max(np.abs(nominal.poles)))
        raise InputError(
            f"the model is unstable (pole radius {radius:.4g}) and its response overflows "
            f"over {data.samples} samples, so no redraw can be made around it: lower "
            "--order, use a shorter record, or leave the calibrated family out (--bootstrap 0)"
        )
    return yhat


def bootstrap_nominal(
    data: IOData,
    nominal: NominalModel,
    draws: int = 200,
    seed: int = 0,
    resampling: str = "phase",
    block_length: int | None = None,
    jobs: int | None = None,
    progress: Callable[[int], None] | None = None,
    inner: int = 0,
    inner_for: int = 0,
    executor: Executor | None = None,
    correction: str = "leverage",
) -> BootstrapDraws:
    """``B`` redraws of a SISO record, each re-identified with the nominal model's settings.

    Parameters
    ----------
    data : IOData
    nominal : NominalModel
        Identified from ``data``; its settings are reused for every redraw.
    draws : int
        ``B >= MIN_DRAWS``.
    seed : int
    resampling : {"phase", "block"}
    block_length : int, optional
        For ``"block"`` (default ``4 N^(1/3)``).
    jobs : int, optional
        Processes of a pool made for this call (default: the machine's cores); 1 runs in
        this process.  Ignored with ``executor``.
    progress : callable, optional
        Called with the number of redraws done so far.
    inner, inner_for : int
        Double bootstrap: ``inner`` redraws of each of the first ``inner_for`` draws, each
        re-identified (``inner * inner_for`` more identifications).
    executor : concurrent.futures.Executor, optional
        Where to run the redraws (a process pool of any start method, a thread pool, a
        distributed client's executor).  The draws are the same however they are spread.
    correction : {"none", "linear", "leverage"}
        Restore what the fit absorbed from the output error before resampling it, at
        each level (:data:`CORRECTIONS`, :mod:`.leverage`).

    Raises
    ------
    InputError
        ``B`` too small, unknown resampling, or more than ``MAX_FAILED_SHARE`` of the
        redraws failing to identify.

    Examples
    --------
    >>> from intervalsysid.examples.demo import example_run
    >>> res = example_run()
    >>> draws = bootstrap_nominal(res.data, res.nominal, draws=20, seed=1, jobs=1)
    >>> draws.parameters.shape, draws.failed
    ((20, 12), [])
    """
    B = int(draws)
    if B != draws or B < MIN_DRAWS:
        raise InputError(
            f"{draws!r} bootstrap redraws are too few to estimate a spread: use at least "
            f"{MIN_DRAWS} (--bootstrap B)"
        )
    if resampling not in RESAMPLINGS:
        raise InputError(f"unknown resampling '{resampling}': use 'phase' or 'block'")
    if correction not in CORRECTIONS:
        raise InputError(
            f"unknown residual correction '{correction}': use one of {', '.join(CORRECTIONS)}"
        )
    if block_length is not None and not (1 <= int(block_length) <= data.samples):
        raise InputError(f"block length {block_length!r} must be between 1 and the record length")
    siso = data.inputs == 1 and data.outputs == 1
    yhat = _response_with_initial_state(nominal, data)
    # One output: shape (N,) (the single-channel path, unchanged); several: (N, q).
    y_e_fit = (data.y[:, 0] if data.outputs == 1 else data.y) - yhat
    y_e, kept = restored_residual(correction, nominal, data, y_e_fit)
    settings: dict[str, Any] = {
        "order": nominal.order,
        "num_degree": nominal.num_degree,
        "observer_order": nominal.observer_order,
        "hankel_rows": nominal.hankel_rows,
        "hankel_cols": nominal.hankel_cols,
    }
    if not siso:  # the same estimator of B and D as the nominal model
        settings["input_matrices"] = nominal.input_matrices
    refit = None
    if nominal.refinement:  # the same estimator: each redraw refit by output error
        from .refine import modal_coordinates

        theta, kinds = modal_coordinates(nominal.A)
        feedthrough = nominal.num_degree == nominal.order
        refit = (theta, tuple(kinds), feedthrough)
    state = DrawState(
        u=data.u,
        dt=data.dt,
        yhat=yhat,
        y_e=y_e,
        seed=int(seed),
        method=resampling,
        block_length=block_length,
        inner=int(inner),
        inner_for=min(int(inner_for), B) if inner else 0,
        settings=settings,
        refit=refit,
        template=nominal if refit is not None else None,
        y_e_spectrum=None if resampling == "block" else np.fft.rfft(y_e, axis=0),
        base=data,
        gain=None if kept is None else 1.0 / np.sqrt(kept),
    )
    # Tasks: one per draw with a second level (heavy), the light ones in chunks small
    # enough that the workers finish together (8 per worker; a 2 x 28 draw takes 0.5 s).
    heavy = [range(b, b + 1) for b in range(state.inner_for)]
    n_jobs = max(1, min(int(jobs) if jobs else default_jobs(), B))
    light = list(chunks(B - state.inner_for, 8 * n_jobs))
    tasks = heavy + [range(r.start + state.inner_for, r.stop + state.inner_for) for r in light]
    done = [0]

    def step(results: list[DrawResult]) -> list[DrawResult]:
        done[0] += len(results)
        if progress is not None:
            progress(done[0])
        return results

    results: list[DrawResult] = []
    if executor is not None:
        # Any executor (threads, processes, a cluster): the state travels with each task,
        # or, on a cluster that can, reaches every worker once.
        futures = []
        try:
            sent = shared(executor, state)
            futures.extend(executor.submit(draw_range, sent, r) for r in tasks)
            for f in as_completed(futures):
                results.extend(step(f.result()))
        except BaseException:
            for f in futures:
                f.cancel()
            raise
        n_jobs = 0
    elif n_jobs > 1:
        # A pool of our own: the state reaches each worker once, through its initializer.
        with process_pool(n_jobs, {"bootstrap": state}) as pool:
            try:
                futures = [pool.submit(draw_range, None, r) for r in tasks]
                for f in as_completed(futures):
                    results.extend(step(f.result()))
            except BaseException:
                stop_pool(pool)  # even while the pool starts: never wait for its workers
                raise
    else:
        for r in tasks:
            results.extend(step(draw_range(state, r)))
    results.sort(key=lambda r: r[0])
    params = [r[1] for r in results if r[1] is not None]
    failed = [{"draw": r[0], "reason": r[3]} for r in results if r[1] is None]
    unstable = sum(1 for r in results if r[1] is not None and not r[2])
    if len(failed) > MAX_FAILED_SHARE * B:
        raise InputError(
            f"{len(failed)} of {B} bootstrap redraws failed to identify (first: "
            f"{failed[0]['reason']}): the identification is not robust for this record; "
            "lower --order or use a longer record"
        )
    n_p = nominal.parameters().size
    inner_sets = [r[4] for r in results if r[4] is not None]
    inner_of = [r[1] for r in results if r[4] is not None]
    return BootstrapDraws(
        parameters=np.array(params).reshape(len(params), n_p),
        draws=B,
        failed=failed,
        unstable=unstable,
        resampling=resampling,
        block_length=block_length,
        seed=int(seed),
        jobs=n_jobs,  # 0: the caller's executor
        inner=inner_sets if inner else None,
        inner_parameters_of=np.array(inner_of).reshape(len(inner_of), n_p) if inner else None,
        okid_solver=OKID_SOLVER,
        estimator="okid-era" if refit is None else "oe-refit",
        correction=correction if kept is not None else "none",
        kept_power=None if kept is None else leverage.kept_power(y_e_fit, kept),
    )
