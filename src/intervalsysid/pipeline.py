"""The paper's method as a short composition of named stages.

``data -> identify (OKID/ERA) -> error_spectrum -> choose_frequencies -> realize_points ->
build_families -> calibrate -> design_bound -> analyze``: each stage is one function in the
module named after it (the table in ``docs/method.md``), with a typed result that can be
called, inspected and tested alone; :func:`quantify` strings them together and times them.
``record.py`` lays the results out as ``result.json``, :func:`~intervalsysid.run_folder.write_run`
writes a run folder, and the command line is a thin layer over these.
"""

from __future__ import annotations

import contextlib
import time
import warnings
from collections.abc import Callable, Iterator
from concurrent.futures import Executor
from contextlib import contextmanager
from dataclasses import dataclass, field

import numpy as np

from . import analysis as _analysis
from ._deprecated import aliases
from .analysis import combined_envelope_check, true_response_check
from .data import IOData
from .errors import InputError
from .families.bound import design_bound
from .families.build import build_families
from .families.calibrated import calibrate
from .family_io import MAX_FAMILIES, MAX_GRID_POINTS, load_families, parse_frequency_grid
from .identify.nominal import NominalModel, fit_percent, identify_nominal
from .realize.points import REALIZATION_CONDITION_LIMIT, realize_points
from .resources import (
    ANALYSIS_BYTES_PER_FREQUENCY,
    IDENTIFY_BYTES_PER_SAMPLE,
    check_analysis_memory,
    check_run_memory,
)
from .results import IdentifyResult, QuantifyResult
from .selection import choose_frequencies, default_level
from .settings import (
    DEFAULT_BOOTSTRAP,
    DEFAULT_CALIBRATION,
    DEFAULT_WEIGHTING,
    IdentifySettings,
    UncertaintySettings,
)
from .spectrum import error_spectrum

__all__ = [
    "ANALYSIS_BYTES_PER_FREQUENCY",
    "DEFAULT_BOOTSTRAP",
    "DEFAULT_CALIBRATION",
    "DEFAULT_WEIGHTING",
    "MAX_FAMILIES",
    "MAX_GRID_POINTS",
    "REALIZATION_CONDITION_LIMIT",
    "IdentifyResult",
    "IdentifySettings",
    "Progress",
    "QuantifyResult",
    "StageTimer",
    "UncertaintySettings",
    "check_analysis_memory",
    "check_run_memory",
    "combined_envelope_check",
    "identify",
    "load_families",
    "nominal_warnings",
    "parse_frequency_grid",
    "quantify",
    "true_response_check",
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
        )
    with timer.stage("simulation fit"):
        fit = fit_percent(nominal, data)
    return IdentifyResult(
        data=data,
        settings=settings,
        nominal=nominal,
        fit_percent=fit,
        warnings=nominal_warnings(nominal),
    )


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


def _reporting(
    timer: StageTimer, progress: Progress | None
) -> Callable[..., contextlib.AbstractContextManager[None]]:
    """A stage context that times (when labelled) and reports the start and the end."""

    @contextmanager
    def stage(key: str, label: str | None = None) -> Iterator[None]:
        if progress is not None:
            progress(key, 0, 1)
        with timer.stage(label) if label else contextlib.nullcontext():
            yield
        if progress is not None:
            progress(key, 1, 1)

    return stage


def quantify(
    data: IOData,
    ident: IdentifySettings,
    unc: UncertaintySettings | None = None,
    timer: StageTimer | None = None,
    analyze: bool = True,
    progress: Progress | None = None,
    executor: Executor | None = None,
    *,
    analyse: bool | None = None,
) -> QuantifyResult:
    """The paper's algorithm end to end: nominal model, error spectrum, families, analysis.

    Parameters
    ----------
    data : IOData
        One input and one output (the paper's setting).
    ident : IdentifySettings
    unc : UncertaintySettings, optional
    timer : StageTimer, optional
    analyze : bool
        Run the interval analysis (envelopes, root clusters, stability) of every family;
        studies that only need the families skip it.
    progress : callable, optional
        ``progress(stage, done, total)`` as the stages run, for a progress bar: every
        stage reports ``(0, 1)`` when it starts and ``(1, 1)`` when it ends, and the long
        ones report as they go (``"bootstrap"``: redraws, ``"analysis"``: families).
    executor : concurrent.futures.Executor, optional
        Where to run the bootstrap's redraws (default: a process pool of ``unc.jobs``
        workers); the result does not depend on it.

    Returns
    -------
    QuantifyResult

    Raises
    ------
    InputError
        For every problem the user can fix (see the stages' own checks).

    Examples
    --------
    >>> from intervalsysid.examples import minimast
    >>> res = quantify(minimast.generate(seed=0).data, IdentifySettings(6, num_degree=5),
    ...                UncertaintySettings(bound=5e-8))
    >>> sorted(res.families)  # doctest: +NORMALIZE_WHITESPACE
    ['continuous_calibrated', 'continuous_structure1', 'continuous_structure2',
     'discrete_calibrated', 'discrete_structure1', 'discrete_structure2']
    >>> res.realizations.n_points, res.analysis["discrete_structure2"].stability.robustly_stable
    (75, True)
    """
    if analyse is not None:
        warnings.warn(
            "quantify(analyse=...) is now quantify(analyze=...); the old name will be removed "
            "in 0.3",
            DeprecationWarning,
            stacklevel=2,
        )
        analyze = analyse
    unc = unc or UncertaintySettings()
    timer = timer or StageTimer()
    check_run_memory(data.samples)
    if data.inputs != 1 or data.outputs != 1:
        raise InputError(
            f"the interval model is built for one input and one output; the record has "
            f"{data.inputs} x {data.outputs}: choose a pair with --input and --output "
            "(use 'identify' for the multi-channel nominal model)"
        )
    if unc.calibration not in ("double", "loo"):
        raise InputError(f"unknown calibration '{unc.calibration}': use 'double' or 'loo'")
    stage = _reporting(timer, progress)
    with stage("identification"):
        identified = identify(data, ident, timer)
    nominal = identified.nominal
    with stage("error spectrum", "model-error spectrum"):
        spectrum = error_spectrum(
            data,
            nominal,
            estimator=unc.estimator,
            input_floor=unc.input_floor,
            segment_length=unc.segment_length,
        )
    with stage("frequencies", "chosen frequencies"):
        level = unc.level if unc.level is not None else unc.bound
        selection = choose_frequencies(
            spectrum,
            level if level is not None else default_level(spectrum),
            ranges=unc.ranges,
            modes=nominal.modes,
            gap=unc.auto_gap,
            max_halfwidths=unc.auto_halfwidths,
        )
    with stage("realizations", "realisations (Eq. 12-19)"):
        realizations = realize_points(spectrum, selection, nominal, unc.weighting)
    with stage("families", "families (structures 1-3, continuous)"):
        structures = build_families(realizations, nominal)
    calibrated = None
    if unc.bootstrap:
        label = f"bootstrap ({unc.bootstrap} redraws"
        if unc.calibration == "double":
            label += f", {unc.calibration_draws} of them redrawn {unc.inner_bootstrap} times"
        with timer.stage(label + ") and calibrated families"):
            calibrated = calibrate(data, nominal, structures, unc, executor, progress)
    with stage("bound", "nonparametric bound"):
        bound = design_bound(
            spectrum,
            selection,
            kind=unc.bound_kind,
            value=unc.bound,
            coverage=unc.bound_coverage,
            order=unc.weight_order,
        )
    run_analysis = None
    if analyze:
        families = {**structures.families, **(calibrated.families if calibrated else {})}
        with timer.stage("analysis (envelopes, root clusters, stability)"):
            run_analysis = _analysis.analyze(families, spectrum, bound, progress)
    return QuantifyResult(
        identified,
        unc,
        spectrum,
        selection,
        realizations,
        structures,
        bound,
        calibrated,
        run_analysis,
    )


__getattr__ = aliases(
    __name__,
    {"REALISATION_CONDITION_LIMIT": "REALIZATION_CONDITION_LIMIT"},
    globals(),
)
