"""The paper's method as a short composition of named stages.

``data -> identify (OKID/ERA) -> error_spectrum -> choose_frequencies -> realize_points ->
build_families -> calibrate -> design_bound -> analyze``: each stage is one function in the
module named after it (the table in ``docs/method.md``), with a typed result that can be
called, inspected and tested alone; :func:`quantify` strings them together and times them.
``record.py`` lays the results out as ``result.json``, :func:`~intervalsysid.run_folder.write_run`
writes a run folder, and the command line is a thin layer over these.
"""

from __future__ import annotations

import warnings
from concurrent.futures import Executor
from dataclasses import replace
from typing import Any

from . import analysis as _analysis
from ._deprecated import aliases
from .analysis import combined_envelope_check, true_response_check
from .data import IOData
from .errors import InputError
from .families.bound import design_bound
from .families.build import build_families
from .families.calibrated import calibrate
from .family_io import MAX_FAMILIES, MAX_GRID_POINTS, load_families, parse_frequency_grid
from .realize.points import REALIZATION_CONDITION_LIMIT, realize_points
from .resources import (
    ANALYSIS_BYTES_PER_FREQUENCY,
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
from .stages import (
    GIVEN_NOMINAL_BOOTSTRAP,
    Progress,
    StageTimer,
    bootstrap_stage,
    given_nominal,
    identify,
    nominal_warnings,
    reporting,
)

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


def quantify(
    data: IOData,
    ident: IdentifySettings | None = None,
    unc: UncertaintySettings | None = None,
    timer: StageTimer | None = None,
    analyze: bool = True,
    progress: Progress | None = None,
    executor: Executor | None = None,
    *,
    nominal: Any = None,
    analyse: bool | None = None,
) -> QuantifyResult:
    """The paper's algorithm end to end: nominal model, error spectrum, families, analysis.

    Parameters
    ----------
    data : IOData
        One input and one output (the paper's setting); a record with several is handed to
        :func:`~intervalsysid.multichannel.quantify_multichannel`, which returns a
        :class:`~intervalsysid.multichannel.MultichannelResult`.
    ident : IdentifySettings, optional
        How to identify the nominal model; optional with ``nominal``.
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
    nominal : NominalModel, control.StateSpace or control.TransferFunction, optional
        Quantify around this model instead of identifying one
        (:func:`~intervalsysid.stages.given_nominal`): the error spectrum, the chosen
        frequencies, the realisations and the families build on it.  A python-control model
        must be discrete with the record's ``dt``
        (:meth:`~intervalsysid.identify.nominal.NominalModel.from_control`); a
        :class:`~intervalsysid.identify.nominal.NominalModel` from
        :func:`~intervalsysid.identify.nominal.identify_nominal` gives exactly the numbers
        of the run that identifies it.  The calibrated families need OKID/ERA's bootstrap:
        around a python-control model they are left out, with a warning.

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
    >>> given = quantify(res.data, unc=UncertaintySettings(bound=5e-8, bootstrap=0),
    ...                  nominal=res.nominal.to_statespace(), analyze=False)
    >>> given.nominal.origin, given.realizations.n_points
    ('python-control', 75)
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
    if ident is None and nominal is None:
        raise InputError(
            "quantify needs identification settings (IdentifySettings(order=...)) or a given "
            "nominal model (nominal=...)"
        )
    check_run_memory(data.samples)
    if data.inputs != 1 or data.outputs != 1:
        from .multichannel import quantify_multichannel

        return quantify_multichannel(  # type: ignore[return-value]
            data,
            ident,
            unc,
            timer=timer,
            analyze=analyze,
            progress=progress,
            executor=executor,
            nominal=nominal,
        )
    if unc.calibration not in ("double", "loo"):
        raise InputError(f"unknown calibration '{unc.calibration}': use 'double' or 'loo'")
    stage = reporting(timer, progress)
    with stage("identification"):
        if nominal is None:
            assert ident is not None
            identified = identify(data, ident, timer)
        else:
            identified = given_nominal(data, nominal, ident, timer)
    nominal = identified.nominal
    bootstrap = unc.bootstrap
    if bootstrap and nominal.origin != "OKID/ERA":
        bootstrap = 0
        note = GIVEN_NOMINAL_BOOTSTRAP.format(origin=nominal.origin)
        identified = replace(identified, warnings=[*identified.warnings, note])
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
    # The structure families' analyses go first into the pool that the bootstrap then
    # shares (as for several channels).
    shared = _analysis.analyses_on_a_shared_pool(executor, unc.jobs, analyze, spectrum.frequency_hz)
    with shared as (pool, jobs):
        for name, fam in structures.families.items() if jobs is not None else ():
            jobs.submit(name, fam)
        calibrated = None
        if bootstrap:
            with timer.stage(bootstrap_stage(unc)):
                calibrated = calibrate(data, nominal, structures, unc, pool, progress)
            for name, fam in calibrated.families.items() if jobs is not None else ():
                jobs.submit(name, fam)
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
        if jobs is not None:
            families = {**structures.families, **(calibrated.families if calibrated else {})}
            with timer.stage("analysis (envelopes, root clusters, stability)"):
                run_analysis = _analysis.analyze(families, spectrum, bound, progress, jobs)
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
