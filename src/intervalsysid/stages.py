"""The stage helpers every composition shares: timing, progress, the identification stage.

:func:`identify` is the first stage of the method (OKID/ERA and the simulation fit) for one
channel or several; :class:`StageTimer` and :func:`reporting` time the stages and report
their progress.  :mod:`.pipeline` (one channel) and :mod:`.multichannel` (several) compose
them with the later stages.
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .data import IOData
from .errors import InputError
from .identify.nominal import (
    NominalModel,
    fit_percent,
    identify_nominal,
    validation_fit_percent,
)
from .resources import IDENTIFY_BYTES_PER_SAMPLE, check_run_memory
from .results import IdentifyResult
from .settings import IdentifySettings, UncertaintySettings

__all__ = [
    "Progress",
    "StageTimer",
    "bootstrap_stage",
    "given_nominal",
    "identify",
    "nominal_warnings",
    "reporting",
]


Progress = Callable[[str, int, int], None]
"""``progress(stage, done, total)``: how far a long stage is (the bootstrap, the analysis)."""


@dataclass
class StageTimer:
    """Wall-clock time per stage, in the order the stages ran (for ``--timings``)."""

    stages: list[tuple[str, float]] = field(default_factory=list)
    on_stage: Callable[[str], None] | None = None

    @contextmanager
    def stage(self, name: str) -> Iterator[None]:
        if self.on_stage is not None:
            self.on_stage(name)
        t0 = time.perf_counter()
        try:
            yield
        finally:
            self.stages.append((name, time.perf_counter() - t0))

    @property
    def total(self) -> float:
        return sum(t for _, t in self.stages)


def identify(
    data: IOData, settings: IdentifySettings, timer: StageTimer | None = None
) -> IdentifyResult:
    """Identify the nominal model of ``data`` and measure its simulation fit.

    Examples
    --------
    >>> from intervalsysid.examples import minimast
    >>> res = identify(minimast.generate(seed=0).data, IdentifySettings(order=6, num_degree=5))
    >>> res.nominal.order, bool(res.fit_percent[0] > 90)
    (6, True)
    """
    timer = timer or StageTimer()
    check_run_memory(data.samples, IDENTIFY_BYTES_PER_SAMPLE)
    with timer.stage("nominal model (OKID/ERA)"):
        nominal = identify_nominal(
            data,
            settings.order,
            num_degree=settings.num_degree,
            observer_order=settings.observer_order,
            hankel_rows=settings.hankel_rows,
            hankel_cols=settings.hankel_cols,
            refine=settings.refine,
        )
    with timer.stage("simulation fit"):
        fit = fit_percent(nominal, data)
    with timer.stage("cross-validated fit"):
        cv, cv_note = cross_validated_fit(data, settings, nominal)
    warnings = nominal_warnings(nominal) + fit_warnings(data.output_names, fit, cv)
    if cv_note:
        warnings.append(cv_note)
    return IdentifyResult(
        data=data,
        settings=settings,
        nominal=nominal,
        fit_percent=fit,
        warnings=warnings,
        cross_validated_fit=cv,
    )


def given_nominal(
    data: IOData,
    nominal: Any,
    settings: IdentifySettings | None = None,
    timer: StageTimer | None = None,
) -> IdentifyResult:
    """The identification stage for a nominal model given, not identified: its fit, warnings.

    ``nominal`` is a :class:`~intervalsysid.identify.nominal.NominalModel` (e.g. from
    :func:`~intervalsysid.identify.nominal.identify_nominal` with settings of your own) or a
    python-control ``StateSpace`` / ``TransferFunction``, converted by
    :meth:`~intervalsysid.identify.nominal.NominalModel.from_control`.  There is no
    cross-validated fit (nothing was identified on a part of the record).  ``settings``, if
    given, must name the model's order; by default they are its order and numerator degree.

    Raises
    ------
    InputError
        A model of other channels or another sampling period than the record, or settings
        of another order or numerator degree.

    Examples
    --------
    >>> from intervalsysid.examples import minimast
    >>> data = minimast.generate(seed=0).data
    >>> model = identify_nominal(data, 6, num_degree=5)
    >>> res = given_nominal(data, model.to_statespace())
    >>> res.nominal.origin, res.settings.order, bool(res.fit_percent[0] > 90)
    ('python-control', 6, True)
    """
    timer = timer or StageTimer()
    with timer.stage("nominal model (given)"):
        if not isinstance(nominal, NominalModel):
            nominal = NominalModel.from_control(nominal, data)
        _check_given(nominal, data)
    if settings is None:
        settings = IdentifySettings(order=nominal.order, num_degree=nominal.num_degree)
    elif settings.order != nominal.order or settings.num_degree not in (None, nominal.num_degree):
        raise InputError(
            f"the settings ask for order {settings.order} (numerator degree "
            f"{settings.num_degree}) but the given nominal model has order {nominal.order} "
            f"(numerator degree {nominal.num_degree}): drop the settings or match them"
        )
    with timer.stage("simulation fit"):
        fit = fit_percent(nominal, data)
    warnings = nominal_warnings(nominal) + fit_warnings(data.output_names, fit, None)
    return IdentifyResult(
        data=data, settings=settings, nominal=nominal, fit_percent=fit, warnings=warnings
    )


def _check_given(nominal: NominalModel, data: IOData) -> None:
    q, r = nominal.num.shape[:2]
    if (q, r) != (data.outputs, data.inputs):
        raise InputError(
            f"the nominal model has {q} output(s) x {r} input(s) but the record "
            f"{data.outputs} x {data.inputs}: give a model of the record's channels"
        )
    if abs(nominal.dt - data.dt) > 1e-9 * data.dt:
        raise InputError(
            f"the nominal model's dt = {nominal.dt:g} s differs from the record's dt = "
            f"{data.dt:g} s: give a model of this record"
        )


GIVEN_NOMINAL_BOOTSTRAP = (
    "no calibrated families: the bootstrap re-identifies every redraw by OKID/ERA, and the "
    "given {origin} model was not identified that way (its spread would not be its "
    "estimator's); to keep them, give a NominalModel from identify_nominal, or set "
    "bootstrap to 0 to silence this"
)
"""The note of a run around a given model that is not OKID/ERA's: calibration skipped."""


HOLDOUT_FRACTION = 0.7
"""The cross-validated fit identifies on this first share of the record, validates on the rest."""

FIT_WARNING_PERCENT = 50.0
"""A fit (whole record or cross-validated) below this is warned about: the model then
explains less than half of the output's variation about its mean."""

OVERFIT_POINTS = 20.0
"""A cross-validated fit this many points below the whole record's is warned about."""


def cross_validated_fit(
    data: IOData, settings: IdentifySettings, nominal: NominalModel
) -> tuple[NDArray[np.float64] | None, str | None]:
    """Fit per output of a model identified on the first :data:`HOLDOUT_FRACTION` of the
    record and validated on the rest (initial state fitted there), with the nominal model's
    order and numerator degree; ``(None, why)`` when the first part is too short.

    Examples
    --------
    >>> from intervalsysid.examples import minimast
    >>> data = minimast.generate(seed=0).data
    >>> res = identify(data, IdentifySettings(order=6, num_degree=5))
    >>> cv, note = cross_validated_fit(data, res.settings, res.nominal)
    >>> bool(cv[0] > 90), note
    (True, None)
    """
    n_est = int(HOLDOUT_FRACTION * data.samples)

    def part(rows: slice) -> IOData:
        return IOData(
            u=data.u[rows],
            y=data.y[rows],
            dt=data.dt,
            input_names=data.input_names,
            output_names=data.output_names,
            source=data.source,
        )

    try:
        model = identify_nominal(
            part(slice(0, n_est)),
            nominal.order,
            num_degree=nominal.num_degree,
            observer_order=settings.observer_order,
            hankel_rows=settings.hankel_rows,
            hankel_cols=settings.hankel_cols,
            refine=settings.refine,
        )
    except InputError as exc:
        return None, (
            f"no cross-validated fit: the first {100 * HOLDOUT_FRACTION:.0f} % of the record "
            f"({n_est} samples) does not identify order {nominal.order} ({exc})"
        )
    return validation_fit_percent(model, part(slice(n_est, data.samples))), None


def fit_warnings(
    outputs: Sequence[str], fit: NDArray[np.float64], cv: NDArray[np.float64] | None
) -> list[str]:
    """Warnings for fits below :data:`FIT_WARNING_PERCENT` (or negative), and for a
    cross-validated fit far below the whole record's (:data:`OVERFIT_POINTS`).

    Examples
    --------
    >>> fit_warnings(["y"], np.array([95.0]), np.array([93.0]))
    []
    >>> fit_warnings(["y"], np.array([-42.0]), None)[0][:51]
    'the nominal model fits y at -42.0 % (whole record):'
    """
    out: list[str] = []
    advice = (
        "the families built on it inherit that: check the order (intervalsysid orders), the "
        "channels and the input's energy, or use a longer record"
    )

    def listed(values: NDArray[np.float64], mask: NDArray[np.bool_]) -> str:
        shown = [
            f"{name} at {v:.1f} %" for name, v, m in zip(outputs, values, mask, strict=True) if m
        ]
        return ", ".join(shown[:6]) + (f" and {len(shown) - 6} more" if len(shown) > 6 else "")

    f = np.asarray(fit, dtype=float)
    low = ~(f >= FIT_WARNING_PERCENT)
    if np.any(low):
        worse = " worse than the output's own mean," if np.any(~(f[low] >= 0)) else ""
        out.append(
            f"the nominal model fits {listed(f, low)} (whole record):{worse} below the "
            f"{FIT_WARNING_PERCENT:.0f} % this tool warns at; {advice}"
        )
    if cv is not None:
        c = np.asarray(cv, dtype=float)
        bad = ~(c >= FIT_WARNING_PERCENT) & ~low
        over = (f - c > OVERFIT_POINTS) & ~bad & ~low
        held = f"identified on the first {100 * HOLDOUT_FRACTION:.0f} %, validated on the rest"
        if np.any(bad):
            out.append(
                f"the cross-validated fit ({held}) is {listed(c, bad)}: below the "
                f"{FIT_WARNING_PERCENT:.0f} % this tool warns at; {advice}"
            )
        if np.any(over):
            out.append(
                f"the cross-validated fit ({held}) is {listed(c, over)}, more than "
                f"{OVERFIT_POINTS:.0f} points below the whole record's: the order may fit "
                "the noise; try a lower --order (intervalsysid orders)"
            )
    return out


def nominal_warnings(nominal: NominalModel) -> list[str]:
    """What a user must know about the nominal model before trusting the next stages.

    Examples
    --------
    >>> from intervalsysid.examples.demo import example_run
    >>> nominal_warnings(example_run().nominal)
    []
    """
    out: list[str] = []
    radius = np.abs(nominal.poles)
    if np.any(radius >= 1.0):
        worst = float(radius.max())
        out.append(
            f"the nominal model is unstable (largest pole modulus {worst:.6g} >= 1): the data "
            "may be too short or too noisy for this order; try a lower --order or more data"
        )
    fit = nominal.okid
    if fit is not None and fit.rank < fit.unknowns:
        out.append(
            f"the OKID least squares is rank deficient (rank {fit.rank} of {fit.unknowns} "
            "unknowns): the record determines fewer observer parameters than asked (noise-free "
            "data, or --observer-order too high); the minimum-norm solution was used"
        )
    hsv = nominal.hankel_singular_values
    m = nominal.order
    if hsv.size > m and hsv[m - 1] < 1e-10 * hsv[0]:
        out.append(
            f"Hankel singular value {m} is {hsv[m - 1] / hsv[0]:.1e} of the first: the last "
            "states are barely determined by the data; consider a lower --order"
        )
    return out


def bootstrap_stage(unc: UncertaintySettings) -> str:
    """The name of the bootstrap stage, with the double bootstrap's second level.

    Examples
    --------
    >>> bootstrap_stage(UncertaintySettings(bootstrap=50, calibration="loo"))
    'bootstrap (50 redraws) and calibrated families'
    """
    label = f"bootstrap ({unc.bootstrap} redraws"
    if unc.calibration == "double":
        label += f", {unc.calibration_draws} of them redrawn {unc.inner_bootstrap} times"
    return label + ") and calibrated families"


def reporting(
    timer: StageTimer, progress: Progress | None
) -> Callable[..., contextlib.AbstractContextManager[None]]:
    """A stage context that times (when labelled) and reports the start and the end.

    Examples
    --------
    >>> timer, seen = StageTimer(), []
    >>> stage = reporting(timer, lambda key, done, total: seen.append((key, done)))
    >>> with stage("spectrum", "model-error spectrum"):
    ...     pass
    >>> seen, [name for name, _ in timer.stages]
    ([('spectrum', 0), ('spectrum', 1)], ['model-error spectrum'])
    """

    @contextmanager
    def stage(key: str, label: str | None = None) -> Iterator[None]:
        if progress is not None:
            progress(key, 0, 1)
        with timer.stage(label) if label else contextlib.nullcontext():
            yield
        if progress is not None:
            progress(key, 1, 1)

    return stage
