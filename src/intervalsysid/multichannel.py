"""The method for several inputs and outputs: the stages composed for a ``q x r`` record.

``data -> identify (OKID/ERA, output-error B and D) -> matrix_error_spectrum ->
choose_frequencies (on the largest singular value of G_e) -> realize_matrix_points ->
matrix structure families (1, 2, 3; continuous) -> per-channel bound -> analysis``.

Each stage is the function of its own module (:mod:`.spectrum`, :mod:`.realize.matrix`,
:mod:`.families.matrix`, :mod:`.interval.mimo`); :func:`quantify_multichannel` strings them
together as :func:`~intervalsysid.pipeline.quantify` does for one channel, which calls it for
a multi-channel record.  Not yet for several channels: the double bootstrap (the calibrated
families are sized by leave-one-out) and the frequency-shaped bound (docs/mimo.md says what
is and is not done).
"""

from __future__ import annotations

from collections.abc import Sequence
from concurrent.futures import Executor
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .analysis import analyses_on_a_shared_pool
from .data import IOData
from .errors import InputError
from .families.bound import constant_bound
from .families.continuous import frequency_scales
from .families.matrix import (
    matrix_bilinear_deltas,
    matrix_calibrated_family,
    matrix_continuous_parameters,
    matrix_structure1_family,
    matrix_structure2_family,
    matrix_structure3_modes,
)
from .identify.bootstrap import bootstrap_nominal
from .interval._display import Display
from .interval.mimo import MIMOFamily
from .realize.matrix import matrix_realization_problem, realize_matrix_points
from .selection import Selection, choose_frequencies, default_level
from .settings import IdentifySettings, UncertaintySettings
from .spectrum import ErrorSpectrum, MatrixErrorSpectrum, matrix_error_spectrum
from .stages import (
    GIVEN_NOMINAL_BOOTSTRAP,
    StageTimer,
    bootstrap_stage,
    given_nominal,
    identify,
    reporting,
)
from .units import frequency_unit

__all__ = [
    "MatrixPointRealizations",
    "MultichannelResult",
    "entry_spectrum",
    "quantify_multichannel",
    "scalar_spectrum",
]


def entry_spectrum(spectrum: MatrixErrorSpectrum, output: int, input: int) -> ErrorSpectrum:
    """The SISO view of one channel of a matrix spectrum (for the per-channel bound).

    Examples
    --------
    >>> from intervalsysid.examples.demo import example_mimo_run
    >>> res = example_mimo_run()
    >>> entry_spectrum(res.spectrum, 0, 1).g_e.shape == res.spectrum.frequency_hz.shape
    True
    """
    return ErrorSpectrum(
        frequency_hz=spectrum.frequency_hz,
        z=spectrum.z,
        g0=spectrum.g0[:, output, input],
        g_e=spectrum.g_e[:, output, input],
        valid=spectrum.valid,
        input_magnitude=spectrum.input_magnitude[:, input],
        y_e=spectrum.y_e[0][:, output],
        estimator=spectrum.estimator,
        dt=spectrum.dt,
    )


def scalar_spectrum(spectrum: MatrixErrorSpectrum) -> ErrorSpectrum:
    """A SISO view whose ``|g_e|`` is the largest singular value of ``G_e`` at each frequency.

    The frequency choice (Eq. 11) asks where the model error rises above the nonparametric
    level; with several channels the natural size of the error matrix is its spectral norm.

    Examples
    --------
    >>> from intervalsysid.examples.demo import example_mimo_run
    >>> res = example_mimo_run()
    >>> bool(np.all(scalar_spectrum(res.spectrum).g_e.real >= 0))
    True
    """
    sig = np.linalg.svd(spectrum.g_e, compute_uv=False)[:, 0]
    sig0 = np.linalg.svd(spectrum.g0, compute_uv=False)[:, 0]
    return ErrorSpectrum(
        frequency_hz=spectrum.frequency_hz,
        z=spectrum.z,
        g0=sig0.astype(complex),
        g_e=sig.astype(complex),
        valid=spectrum.valid,
        input_magnitude=np.linalg.norm(spectrum.input_magnitude, axis=1),
        y_e=spectrum.y_e[0][:, 0],
        estimator=spectrum.estimator,
        dt=spectrum.dt,
    )


@dataclass(frozen=True, repr=False)
class MatrixPointRealizations(Display):
    """The realised ``q x r`` models, one row per kept point (Eq. 12-19 generalised)."""

    indices: NDArray[np.int64]
    frequency_hz: NDArray[np.float64]
    delta_p: NDArray[np.float64]
    fit_error: NDArray[np.float64]
    tau: NDArray[np.float64]
    perp_ratio: NDArray[np.float64]
    weighting: str
    condition: float
    skipped: list[dict[str, Any]] = field(default_factory=list)

    @property
    def n_points(self) -> int:
        return int(self.indices.size)

    def summary(self) -> str:
        return (
            f"{self.n_points} realised models ({self.weighting}), largest misfit at their "
            f"points {float(np.max(self.fit_error, initial=0.0)):.1e}, condition "
            f"{self.condition:.2g}, {len(self.skipped)} skipped"
        )

    def __repr__(self) -> str:
        return f"<MatrixPointRealizations: {self.summary()}>"


@dataclass(frozen=True, repr=False)
class MultichannelResult(Display):
    """What :func:`quantify_multichannel` found, stage by stage."""

    identified: Any  # pipeline.IdentifyResult
    settings: UncertaintySettings
    spectrum: MatrixErrorSpectrum
    selection: Selection
    realizations: MatrixPointRealizations
    families: dict[str, MIMOFamily]
    structure3: dict[str, Any]
    bound: NDArray[np.float64]
    analysis: dict[str, Any] | None = None
    warnings: list[str] = field(default_factory=list)
    calibration: dict[str, Any] = field(default_factory=dict)
    bootstrap: Any = None  # identify.bootstrap.BootstrapDraws

    @property
    def nominal(self) -> Any:
        return self.identified.nominal

    def summary(self) -> str:
        """A few lines: channels, stages, families."""
        q, r = self.spectrum.shape
        lines = [
            f"{q} outputs x {r} inputs, order {self.nominal.order}",
            self.spectrum.summary().splitlines()[0],
            self.selection.summary().splitlines()[0],
            self.realizations.summary(),
            f"families: {', '.join(self.families)}",
            f"nonparametric bound per channel: {self.bound.min():.3g} .. {self.bound.max():.3g}",
        ]
        return "\n".join(lines)

    def __repr__(self) -> str:
        return f"<MultichannelResult: {self.summary().splitlines()[0]}>"


def concatenated_records(records: list[IOData]) -> IOData:
    """The records one after the other (what the nominal model is identified from); one
    record as it is.

    Raises
    ------
    InputError
        Records of different channels or sampling.
    """
    if len(records) == 1:
        return records[0]
    first = records[0]
    for rec in records[1:]:
        if rec.dt != first.dt or (rec.inputs, rec.outputs) != (first.inputs, first.outputs):
            raise InputError(
                f"record '{rec.source}' has {rec.inputs} x {rec.outputs} channels at dt = "
                f"{rec.dt:g} s, the first {first.inputs} x {first.outputs} at dt = "
                f"{first.dt:g} s: give records of the same channels and sampling"
            )
    return IOData(
        u=np.vstack([r.u for r in records]),
        y=np.vstack([r.y for r in records]),
        dt=first.dt,
        input_names=first.input_names,
        output_names=first.output_names,
        source=first.source,
    )


def _estimator(unc: UncertaintySettings, records: int, inputs: int) -> str | None:
    # The paper's DFT ratio needs as many records as inputs; otherwise H1 (one record with
    # uncorrelated inputs) unless the user asked for something else.
    if unc.estimator == "dft" and records < inputs:
        return None
    return unc.estimator


def _calibrated_families(
    identified: Any,
    unc: UncertaintySettings,
    p0: NDArray[np.float64],
    ps0: NDArray[np.float64],
    shape_s: tuple[int, ...],
    cd: float,
    cn: float,
    names: tuple[Sequence[str], Sequence[str]],
    progress: Any,
    pool: Executor | None,
) -> tuple[Any, dict[str, MIMOFamily], dict[str, Any]]:
    """The bootstrap of the identification and the calibrated families, ``z`` and ``s``.

    Sized by the double bootstrap (``unc.calibration == "double"``, the default: the first
    ``calibration_draws`` redraws each redrawn ``inner_bootstrap`` times) or by
    leave-one-out, as for one channel.
    """
    nominal = identified.nominal
    m, M = nominal.order, nominal.num_degree
    q, r = nominal.num.shape[:2]
    double = unc.calibration == "double"
    draws = bootstrap_nominal(
        identified.data,
        nominal,
        draws=unc.bootstrap,
        seed=unc.bootstrap_seed,
        resampling=unc.resampling,
        block_length=unc.block_length,
        correction=unc.residual_correction,
        jobs=unc.jobs,
        progress=None
        if progress is None
        else (lambda done: progress("bootstrap", done, unc.bootstrap)),
        inner=unc.inner_bootstrap if double else 0,
        inner_for=unc.calibration_draws if double else 0,
        executor=pool,
    )
    inner, inner_of = draws.second_level()

    def to_s(rows: NDArray[np.float64]) -> NDArray[np.float64]:
        return matrix_continuous_parameters(rows, p0, m, M, q * r, nominal.dt)

    fams: dict[str, MIMOFamily] = {}
    calibration: dict[str, Any] = {}
    fams["discrete_calibrated"], calibration["discrete_calibrated"] = matrix_calibrated_family(
        draws.parameters,
        p0,
        m,
        nominal.num.shape,
        *names,
        "z",
        nominal.dt,
        unc.coverage_level,
        name="discrete_calibrated",
        inner=inner,
        inner_of=inner_of,
    )
    fams["continuous_calibrated"], calibration["continuous_calibrated"] = matrix_calibrated_family(
        to_s(draws.parameters),
        ps0,
        m,
        shape_s,
        *names,
        "s",
        None,
        unc.coverage_level,
        cd,
        cn,
        name="continuous_calibrated",
        inner=None if inner is None else [to_s(x) for x in inner],
        inner_of=None if inner_of is None else to_s(inner_of),
    )
    return draws, fams, calibration


def quantify_multichannel(
    data: IOData | Sequence[IOData],
    ident: IdentifySettings | None = None,
    unc: UncertaintySettings | None = None,
    timer: Any = None,
    analyze: bool = True,
    progress: Any = None,
    executor: Executor | None = None,
    *,
    nominal: Any = None,
) -> MultichannelResult:
    """The interval model of a ``q x r`` record (or of several records, one per experiment).

    Parameters
    ----------
    data : IOData or sequence of IOData
        One record with uncorrelated inputs (H1 spectrum), or several with the same channels
        (the DFT least squares over the records).  The nominal model is identified from the
        records one after the other (a record of one shaker at a time excites one input
        only); the few OKID rows whose lags cross from one record into the next are a
        small error of that concatenation.  The bootstrap redraws the same concatenated record.
    ident, unc : settings as for :func:`~intervalsysid.pipeline.quantify`
    nominal : NominalModel or control.StateSpace, optional
        Quantify around this model instead of identifying one (as for
        :func:`~intervalsysid.pipeline.quantify`; its channels are the records').
    analyze : bool
        Analyse every family (per-channel envelopes, singular-value bound, root clusters).

    Examples
    --------
    >>> from intervalsysid.examples.demo import example_mimo_run
    >>> res = example_mimo_run()
    >>> sorted(res.families)  # doctest: +NORMALIZE_WHITESPACE
    ['continuous_structure1', 'continuous_structure2', 'discrete_structure1',
     'discrete_structure2']
    >>> bool(np.all(res.realizations.fit_error < 1e-6))
    True
    """
    records = [data] if isinstance(data, IOData) else list(data)
    if not records:
        raise InputError("no record given: pass at least one data file")
    unc = unc or UncertaintySettings()
    if unc.bound_kind != "constant":
        raise InputError(
            f"--bound-kind {unc.bound_kind} is for one input and one output: several channels "
            "take one constant bound per channel; leave --bound-kind out (or give --bound)"
        )
    timer = timer or StageTimer()
    stage = reporting(timer, progress)
    first = records[0]
    with stage("identification"):
        joined = concatenated_records(records)
        if nominal is None:
            if ident is None:
                raise InputError(
                    "quantify needs identification settings (IdentifySettings(order=...)) or "
                    "a given nominal model (nominal=...)"
                )
            identified = identify(joined, ident, timer)
        else:
            identified = given_nominal(joined, nominal, ident, timer)
    nominal = identified.nominal
    bootstrap = unc.bootstrap
    if bootstrap and nominal.origin != "OKID/ERA":
        bootstrap = 0
        note = GIVEN_NOMINAL_BOOTSTRAP.format(origin=nominal.origin)
        identified = replace(identified, warnings=[*identified.warnings, note])
    q, r = first.outputs, first.inputs
    with stage("error spectrum", "model-error spectrum (q x r)"):
        spectrum = matrix_error_spectrum(
            records,
            nominal,
            estimator=_estimator(unc, len(records), r),
            input_floor=unc.input_floor,
            segment_length=unc.segment_length,
        )
    with stage("frequencies", "chosen frequencies"):
        view = scalar_spectrum(spectrum)
        level = unc.level if unc.level is not None else unc.bound
        selection = choose_frequencies(
            view,
            level if level is not None else default_level(view),
            ranges=unc.ranges,
            modes=nominal.modes,
            gap=unc.auto_gap,
            max_halfwidths=unc.auto_halfwidths,
        )
    with stage("realizations", "realisations (Eq. 12-19, q x r)"):
        problem = matrix_realization_problem(spectrum.z, nominal.num, nominal.den, unc.weighting)
        pts = realize_matrix_points(problem, selection.indices, spectrum.g_e)
        keep = ~pts["singular"]
        freqs = spectrum.frequency_hz[selection.indices]
        skipped = [
            {
                "index": int(selection.indices[k]),
                "frequency_hz": float(freqs[k]),
                "reason": "the system of Eq. 17 over all entries is singular at this point",
            }
            for k in np.flatnonzero(~keep)
        ]
        if not np.any(keep):
            raise InputError(
                "no chosen frequency point could be realised (every system of Eq. 17 was "
                "singular): choose other ranges"
            )
        realizations = MatrixPointRealizations(
            indices=selection.indices[keep],
            frequency_hz=freqs[keep],
            delta_p=pts["delta_p"][keep],
            fit_error=pts["fit_error"][keep],
            tau=pts["tau"][keep],
            perp_ratio=pts["perp_ratio"][keep],
            weighting=unc.weighting,
            condition=problem.condition,
            skipped=skipped,
        )
    with stage("bound", "nonparametric bound (per channel)"):
        bound = np.zeros((q, r))
        for i in range(q):
            for j in range(r):
                b = constant_bound(
                    entry_spectrum(spectrum, i, j),
                    selection,
                    value=unc.bound,
                    coverage=unc.bound_coverage,
                )
                bound[i, j] = b.value
    with stage("families", "families (structures 1-3, continuous; q x r)"):
        m, M = nominal.order, nominal.num_degree
        names = (first.input_names, first.output_names)
        dp = realizations.delta_p
        p0 = problem.p0
        fams = {
            "discrete_structure1": matrix_structure1_family(
                dp, nominal.num, nominal.den, *names, "z", nominal.dt, "discrete_structure1"
            ),
            "discrete_structure2": matrix_structure2_family(
                dp, nominal.num, nominal.den, *names, "z", nominal.dt, "discrete_structure2"
            ),
        }
        ps0, dps = matrix_bilinear_deltas(dp, p0, m, M, q * r, nominal.dt)  # Eq. 29-30
        den_s0 = np.concatenate([[1.0], ps0[:m]])
        num_s0 = ps0[m:].reshape(q, r, -1)
        fams["continuous_structure1"] = matrix_structure1_family(
            dps, num_s0, den_s0, *names, "s", None, "continuous_structure1"
        )
        _, cd, cn = frequency_scales(den_s0, num_s0.shape[-1])
        fams["continuous_structure2"] = matrix_structure2_family(
            dps, num_s0, den_s0, *names, "s", None, "continuous_structure2", cd, cn
        )
        s3 = {
            "discrete": matrix_structure3_modes(p0[None] + dp, p0, m, *names, "z", nominal.dt),
            "continuous": matrix_structure3_modes(ps0[None] + dps, ps0, m, *names, "s", None),
        }
    calibration: dict[str, Any] = {}
    draws = None
    notes: list[str] = []
    fams = {k: replace(f, bound=bound.copy()) for k, f in fams.items()}
    # The structure families' analyses go first into the pool that the bootstrap then
    # shares, so that both cores stay busy to the end (at 28 x 2 the six analyses take half
    # as long as the bootstrap).
    shared = analyses_on_a_shared_pool(executor, unc.jobs, analyze, bootstrap=bool(bootstrap))
    with shared as (pool, analyses):
        for name, fam in fams.items() if analyses is not None else ():
            analyses.submit(name, fam)
        if bootstrap:
            with timer.stage(bootstrap_stage(unc)):
                draws, calibrated, calibration = _calibrated_families(
                    identified, unc, p0, ps0, num_s0.shape, cd, cn, names, progress, pool
                )
            fams.update(calibrated)
            for name in ("discrete_calibrated", "continuous_calibrated"):
                fams[name] = replace(fams[name], bound=bound.copy())
                if analyses is not None:
                    analyses.submit(name, fams[name])
        analysis = None
        if analyses is not None:
            with timer.stage("analysis (per-channel envelopes, singular values, clusters)"):
                analysis, skipped = analyses.results(progress)
            if skipped:  # several channels: a family beyond double precision stops the run
                raise InputError(next(iter(skipped.values())))
    if analysis is not None:
        from .analysis import not_robust_warning

        unit = frequency_unit(nominal.dt)
        notes += [
            not_robust_warning(name, an.stability, unit)
            for name, an in analysis.items()
            if not an.stability.robustly_stable
        ]
    warnings = list(identified.warnings) + list(spectrum.warnings) + notes
    return MultichannelResult(
        identified=identified,
        settings=unc,
        spectrum=spectrum,
        selection=selection,
        realizations=realizations,
        families=fams,
        structure3=s3,
        bound=bound,
        analysis=analysis,
        warnings=warnings,
        calibration=calibration,
        bootstrap=draws,
    )
