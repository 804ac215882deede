"""The data flow of a run, stage by stage.

``data -> nominal (OKID, ERA) -> error spectrum -> chosen frequencies -> realisations ->
families (structures 1-3, discrete and continuous) -> analysis``.  Each stage is one call into the
numerical modules; this module strings them together, collects the warnings a user must
read, and times the stages.  ``record.py`` lays the results out as ``result.json``; the
command line is a thin layer over :func:`identify` and :func:`quantify`.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .data import IOData
from .errors import InputError
from .families.bound import DEFAULT_COVERAGE, NonparametricBound, design_bound
from .families.calibrated import Calibration, calibrated_family
from .families.continuous import bilinear_deltas, frequency_scales
from .families.structures import (
    ParameterFamily,
    structure1_family,
    structure2_family,
    structure3_modes,
)
from .identify.bootstrap import (
    MAX_DRAWS,
    MAX_IDENTIFICATIONS,
    MIN_DRAWS,
    BootstrapDraws,
    bootstrap_nominal,
)
from .identify.nominal import NominalModel, fit_percent, identify_nominal
from .interval import AffineFamily, FamilyAnalysis, analyze_family
from .realize.lsfit import WEIGHTINGS, realisation_problem, realise
from .realize.points import PointRealisations, realise_chosen_points
from .resources import (
    BASE_BYTES,
    IDENTIFY_BYTES_PER_SAMPLE,
    RUN_BYTES_PER_SAMPLE,
    check_memory,
)
from .selection import Selection, choose_frequencies, default_level
from .spectrum import DEFAULT_INPUT_FLOOR, ErrorSpectrum, error_spectrum

__all__ = [
    "DEFAULT_BOOTSTRAP",
    "DEFAULT_CALIBRATION",
    "DEFAULT_WEIGHTING",
    "MAX_FAMILIES",
    "MAX_GRID_POINTS",
    "IdentifyResult",
    "IdentifySettings",
    "QuantifyResult",
    "StageTimer",
    "UncertaintySettings",
    "analyze_families",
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

REALISATION_CONDITION_LIMIT = 1e10
"""Above this condition number of the scaled problem of ``R``, its results are rounding."""

DEFAULT_BOOTSTRAP = 100
"""Default bootstrap redraws, chosen by the coverage study (``docs/coverage.md``)."""

DEFAULT_CALIBRATION = "double"
"""Default rule for the calibrated family's width, chosen by the coverage study."""

MAX_FAMILIES = 64
"""Most families one ``analyze`` takes from a file (each is analysed and drawn)."""

MAX_GRID_POINTS = 1_000_000
"""Most frequencies of a ``--freq-hz`` grid (about 1 GB and 20 s per family at the limit)."""

ANALYSIS_BYTES_PER_FREQUENCY = 1000
"""Peak memory of an analysis per frequency of its grid (1.1 GB measured at 1e6)."""

DEFAULT_WEIGHTING = "sk"
"""Default weighting of ``R``, chosen by the coverage study (``docs/coverage.md``)."""


@dataclass(frozen=True)
class IdentifySettings:
    """Settings of the nominal identification (``None`` = the documented default)."""

    order: int
    num_degree: int | None = None
    observer_order: int | None = None
    hankel_rows: int | None = None
    hankel_cols: int | None = None

    def to_dict(self) -> dict[str, Any]:
        return {
            "order": self.order,
            "num_degree": self.num_degree,
            "observer_order": self.observer_order,
            "hankel_rows": self.hankel_rows,
            "hankel_cols": self.hankel_cols,
        }


@dataclass(frozen=True)
class UncertaintySettings:
    """Settings of the parametric-uncertainty stages (``None`` = the documented default).

    Attributes
    ----------
    ranges : tuple of (lo_hz, hi_hz), optional
        Explicit frequency ranges; None chooses them around the modes (auto).
    bound : float, optional
        The constant nonparametric bound ``|Delta G|``; None chooses it by the quantile rule
        of :func:`~intervalsysid.families.bound.constant_bound` (or fits a weight).
    level : float, optional
        The level ``|g_e|`` must exceed at a chosen point; None takes ``bound`` when it is
        given (the paper uses one constant for both), else
        :func:`~intervalsysid.selection.default_level`.
    weighting : str
        ``"levy"`` or ``"sk"`` (default :data:`DEFAULT_WEIGHTING`).
    estimator : str
        ``"dft"`` (the paper) or ``"h1"`` (Welch-averaged, a departure).
    segment_length : int, optional
        Welch segment for ``"h1"``.
    input_floor : float
        Relative input-DFT level below which a frequency is flagged.
    auto_halfwidths : float
        Largest half-width of an automatic range, in half-power half-widths of its mode.
    auto_gap : int
        Points below the level an automatic range may step over.
    bound_kind : str
        Nonparametric bound: ``"constant"`` or ``"weight"``.
    bound_coverage : float
        Share of the nonparametric frequencies a chosen bound covers.
    weight_order : int
        Order of the fitted weight.
    bootstrap : int
        Redraws ``B`` for the calibrated family (0: no calibrated family).
    bootstrap_seed : int
    resampling : str
        ``"phase"`` (phase-randomised residual) or ``"block"`` (moving blocks).
    block_length : int, optional
    coverage_level : float
        Joint coverage the calibrated family is sized for.
    calibration : str
        How its width factor is set: ``"double"`` (double bootstrap, the default) or
        ``"loo"`` (leave-one-out on the draws); see ``docs/calibration.md``.
    inner_bootstrap : int
        Double bootstrap: redraws of each calibration draw.
    calibration_draws : int
        Double bootstrap: how many of the draws get a second level.
    jobs : int, optional
        Processes for the bootstrap (default: the machine's cores).
    """

    ranges: tuple[tuple[float, float], ...] | None = None
    bound: float | None = None
    level: float | None = None
    weighting: str = DEFAULT_WEIGHTING
    estimator: str = "dft"
    segment_length: int | None = None
    input_floor: float = DEFAULT_INPUT_FLOOR
    auto_halfwidths: float = 20.0
    auto_gap: int = 2
    bound_kind: str = "constant"
    bound_coverage: float = DEFAULT_COVERAGE
    weight_order: int = 2
    bootstrap: int = DEFAULT_BOOTSTRAP
    bootstrap_seed: int = 0
    resampling: str = "phase"
    block_length: int | None = None
    coverage_level: float = 0.95
    calibration: str = DEFAULT_CALIBRATION
    inner_bootstrap: int = 20
    calibration_draws: int = 40
    jobs: int | None = None

    def __post_init__(self) -> None:
        counts = (
            ("--bootstrap", self.bootstrap, 0, MAX_DRAWS),
            ("--bootstrap-seed", self.bootstrap_seed, 0, None),
            ("--inner-bootstrap", self.inner_bootstrap, 0, MAX_DRAWS),
            ("--calibration-draws", self.calibration_draws, 0, MAX_DRAWS),
            ("--block-length", self.block_length, 1, None),
            ("--segment-length", self.segment_length, 2, None),
            ("--weight-order", self.weight_order, 0, 20),
            ("auto_gap", self.auto_gap, 0, None),
            ("jobs", self.jobs, 1, 1024),
        )
        for flag, value, lo, hi in counts:
            if value is None:
                continue
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
                raise InputError(f"{flag} {value!r} must be an integer")
            if value < lo:
                extra = " (0 leaves it out)" if flag == "--bootstrap" else ""
                raise InputError(f"{flag} {value} must be >= {lo}{extra}")
            if hi is not None and value > hi:
                raise InputError(f"{flag} {value} is above the limit of {hi}: give at most {hi}")
        if 0 < self.bootstrap < MIN_DRAWS:
            raise InputError(
                f"{self.bootstrap} bootstrap redraws are too few to estimate a spread: use at "
                f"least {MIN_DRAWS} (--bootstrap B)"
            )
        if self.bootstrap and self.calibration == "double":
            if self.inner_bootstrap < 2:
                raise InputError(
                    f"--inner-bootstrap {self.inner_bootstrap} must be at least 2: the double "
                    "bootstrap redraws each calibration draw several times (default 20)"
                )
            total = self.bootstrap + min(self.calibration_draws, self.bootstrap) * (
                self.inner_bootstrap
            )
            if total > MAX_IDENTIFICATIONS:
                raise InputError(
                    f"the bootstrap would identify {total} records, above the limit of "
                    f"{MAX_IDENTIFICATIONS}: lower --bootstrap, --calibration-draws or "
                    "--inner-bootstrap"
                )
        for flag, x in (
            ("--input-floor", self.input_floor),
            ("--bound-coverage", self.bound_coverage),
            ("auto_halfwidths", self.auto_halfwidths),
        ):
            if isinstance(x, bool) or not isinstance(x, (int, float)) or not (0 <= x < np.inf):
                raise InputError(f"{flag} {x!r} must be a finite number >= 0")
        if not 0 < self.bound_coverage <= 1:
            raise InputError(f"--bound-coverage {self.bound_coverage!r} must be in (0, 1]")

    def to_dict(self) -> dict[str, Any]:
        return {
            "ranges": None if self.ranges is None else [list(r) for r in self.ranges],
            "auto_ranges": self.ranges is None,
            "bound": self.bound,
            "level": self.level,
            "weighting": self.weighting,
            "estimator": self.estimator,
            "segment_length": self.segment_length,
            "input_floor": self.input_floor,
            "auto_halfwidths": self.auto_halfwidths,
            "auto_gap": self.auto_gap,
            "bound_kind": self.bound_kind,
            "bound_coverage": self.bound_coverage,
            "weight_order": self.weight_order,
            "bootstrap": self.bootstrap,
            "bootstrap_seed": self.bootstrap_seed,
            "resampling": self.resampling,
            "block_length": self.block_length,
            "coverage_level": self.coverage_level,
            "calibration": self.calibration,
            "inner_bootstrap": self.inner_bootstrap,
            "calibration_draws": self.calibration_draws,
        }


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


@dataclass(frozen=True)
class IdentifyResult:
    """The nominal model of a record and what a user checks first."""

    data: IOData
    settings: IdentifySettings
    nominal: NominalModel
    fit_percent: np.ndarray
    warnings: list[str]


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


def check_run_memory(samples: int, per_sample: int = RUN_BYTES_PER_SAMPLE) -> None:
    """Refuse a record whose run would need more memory than this machine has free.

    Examples
    --------
    >>> check_run_memory(2000)  # the Mini-Mast benchmark fits anywhere
    """
    check_memory(
        BASE_BYTES + per_sample * samples,
        f"a run on {samples} samples",
        "shorten the record (e.g. decimate it, or analyse a segment), or use a machine with "
        "more memory",
    )


def check_analysis_memory(
    families: dict[str, AffineFamily], grids: dict[str, np.ndarray | None]
) -> None:
    """Refuse analyses whose envelopes would not fit in the memory available."""
    from .interval import default_frequency_grid

    points = sum(
        (default_frequency_grid(fam).size if grids.get(name) is None else grids[name].size)
        for name, fam in families.items()
    )
    check_memory(
        BASE_BYTES + ANALYSIS_BYTES_PER_FREQUENCY * points,
        f"analysing {len(families)} famil{'y' if len(families) == 1 else 'ies'} on {points} "
        "frequencies in all",
        "give fewer frequencies (--freq-hz LO:HI:N) or one family (--family)",
    )


def nominal_warnings(nominal: NominalModel) -> list[str]:
    """What a user must know about the nominal model before trusting the next stages."""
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


@dataclass(frozen=True)
class QuantifyResult:
    """Everything a run computes: the nominal model, the spectra, the families.

    Attributes
    ----------
    identified : IdentifyResult
    settings : UncertaintySettings
    spectrum : ErrorSpectrum
    selection : Selection
    realisations : PointRealisations
    realisation_condition : float
        Condition number of the scaled nominal least-squares problem of ``R``.
    nominal_refit_error : float
        ``max |R(g(z, p0)) - p0| / |p0|`` (an identity of the method: rounding level).
    families : dict of str to ParameterFamily
        ``discrete_structure1``, ``discrete_structure2``, ``continuous_structure1``,
        ``continuous_structure2``.
    structure3 : dict
        ``{"discrete": ..., "continuous": ...}`` per-mode intervals.
    p_s0 : ndarray
        Continuous nominal parameters.
    warnings : list of str
    nonparametric : NonparametricBound
        ``Delta G`` for the error outside the parametric ranges.
    analysis : dict of str to FamilyAnalysis
        Envelope, root clusters and robust stability of each family (the discrete ones on
        the spectrum's frequency grid, the continuous ones on their default grid).
    envelope_check : dict
        Per discrete family, where ``|ghat|`` lies inside the combined envelope
        (:func:`combined_envelope_check`).
    analysis_skipped : dict
        Families that could not be analysed, with the reason.
    bootstrap : BootstrapDraws or None
        The re-identified redraws behind the calibrated families.
    calibration : dict
        ``{"discrete_calibrated": Calibration, "continuous_calibrated": Calibration}``.
    """

    identified: IdentifyResult
    settings: UncertaintySettings
    spectrum: ErrorSpectrum
    selection: Selection
    realisations: PointRealisations
    realisation_condition: float
    nominal_refit_error: float
    families: dict[str, ParameterFamily]
    structure3: dict[str, Any]
    p_s0: np.ndarray
    warnings: list[str]
    nonparametric: NonparametricBound | None = None
    analysis: dict[str, FamilyAnalysis] = field(default_factory=dict)
    envelope_check: dict[str, dict[str, Any]] = field(default_factory=dict)
    analysis_skipped: dict[str, str] = field(default_factory=dict)
    bootstrap: BootstrapDraws | None = None
    calibration: dict[str, Calibration] = field(default_factory=dict)

    @property
    def nominal(self) -> NominalModel:
        return self.identified.nominal

    @property
    def data(self) -> IOData:
        return self.identified.data


def combined_envelope_check(
    envelope: Any,
    response: np.ndarray,
    valid: np.ndarray,
    delta_g: np.ndarray,
    reference: np.ndarray | None = None,
) -> dict[str, Any]:
    """Where ``|response|`` lies inside ``[max(min|G| - |dG|, 0), max|G| + |dG|]``.

    Parameters
    ----------
    envelope : Envelope
        On the same grid as ``response``.
    response : ndarray of complex
        ``ghat`` (or, on the benchmark, the actual frequency response).
    valid : ndarray of bool
        Frequencies to count (``ghat`` is undefined where the input has no energy).
    delta_g : ndarray
        ``|Delta G|`` on the grid.
    reference : ndarray, optional
        A response (``g0``) to measure the widened envelope's width against.

    Returns
    -------
    dict
        ``fraction`` (of the counted frequencies), ``points``, ``outside_frequency_hz``,
        ``unbounded_points`` (counted as inside: the family has a pole there), and with a
        reference ``median_width``: the median over the counted frequencies of
        ``(max|G| + |dG| - max(min|G| - |dG|, 0)) / |reference|`` (``inf`` when the envelope
        is unbounded at more than half of them).
    """
    mag = np.abs(response)
    upper = envelope.magnitude_upper + delta_g
    lower = np.maximum(envelope.magnitude_lower - delta_g, 0.0)
    inside = (mag <= upper) & (mag >= lower)
    counted = np.asarray(valid, dtype=bool)
    n = int(counted.sum())
    out: dict[str, Any] = {
        "fraction": float(inside[counted].mean()) if n else None,
        "points": n,
        "outside_frequency_hz": [float(f) for f in envelope.frequency_hz[counted & ~inside]],
        "unbounded_points": int(np.sum(envelope.unbounded & counted)),
    }
    if reference is not None and n:
        with np.errstate(divide="ignore", invalid="ignore"):
            width = (upper - lower) / np.abs(reference)
        out["median_width"] = float(np.median(width[counted]))
    return out


def true_response_check(result: QuantifyResult, actual_response: np.ndarray) -> dict[str, Any]:
    """On a benchmark: where the actual frequency response lies inside each discrete family
    widened by the bound, on the spectrum's grid (every frequency counts)."""
    spec = result.spectrum
    dG = result.nonparametric.magnitude(spec.frequency_hz) if result.nonparametric else 0.0
    everywhere = np.ones(spec.frequency_hz.size, dtype=bool)
    return {
        name: combined_envelope_check(an.envelope, actual_response, everywhere, dG)
        for name, an in result.analysis.items()
        if an.family.domain == "z"
    }


def analyze_families(
    families: dict[str, ParameterFamily], discrete_frequency_hz: np.ndarray | None = None
) -> tuple[dict[str, FamilyAnalysis], dict[str, str]]:
    """:func:`~intervalsysid.interval.analyze_family` of every family, keyed by name.

    Discrete families are analysed on ``discrete_frequency_hz`` (the DFT grid, so that the
    envelope sits on the same points as ``ghat``), continuous ones on their default grid.

    Returns
    -------
    analyses : dict
        Name -> FamilyAnalysis.
    skipped : dict
        Name -> the reason a family could not be analysed (e.g. its coefficients are beyond
        what double precision analyses): the run reports it instead of printing numbers.
    """
    out: dict[str, FamilyAnalysis] = {}
    skipped: dict[str, str] = {}
    for name, fam in families.items():
        try:
            family = AffineFamily.from_dict(fam.to_dict())
            grid = discrete_frequency_hz if family.domain == "z" else None
            out[name] = analyze_family(family, frequency_hz=grid)
        except InputError as exc:
            skipped[name] = str(exc)
    return out, skipped


def load_families(path: Any, name: str | None = None) -> dict[str, AffineFamily]:
    """Families from a family JSON file, or from a ``result.json`` (its ``families``).

    Raises
    ------
    InputError
        Missing or unreadable file, malformed family, unknown ``name``.
    """
    from pathlib import Path

    from .jsonutil import read_json_file

    p = Path(path)
    data = read_json_file(p, "family file")

    def monic(family: AffineFamily, name: str) -> AffineFamily:
        # The family format is monic: the leading denominator coefficient is 1 everywhere.
        den = family.denominator
        lead = float(den.nominal[0])
        varies = bool(den.basis.size and np.any(den.basis[:, 0] != 0))
        if lead != 1.0 or varies:
            what = "varies over the box" if varies else f"is {lead:g}"
            raise InputError(
                f"the denominator of family '{name}' is not monic (its leading coefficient "
                f"{what}): divide numerator and denominator by it, so that the nominal starts "
                "with 1 and every denominator basis polynomial with 0"
            )
        return family

    if isinstance(data, dict) and isinstance(data.get("families"), dict):
        fams = data["families"]
        if name is not None:
            if name not in fams:
                raise InputError(
                    f"no family '{name}' in '{p.name}' (families: {', '.join(fams)}): "
                    "choose one with --family"
                )
            fams = {name: fams[name]}
        if not fams:
            raise InputError(f"'{p.name}' holds no families: run 'intervalsysid run' first")
        if len(fams) > MAX_FAMILIES:
            raise InputError(
                f"'{p.name}' holds {len(fams)} families, above the limit of {MAX_FAMILIES} per "
                "analysis: choose one with --family, or split the file"
            )
        return {k: monic(AffineFamily.from_dict(v), k) for k, v in fams.items()}
    if name is not None:
        raise InputError(f"'{p.name}' is a single family: drop --family")
    family = AffineFamily.from_dict(data)
    label = family.name or p.stem
    return {label: monic(family, label)}


def parse_frequency_grid(text: str | None, log: bool, family: AffineFamily) -> np.ndarray | None:
    """``"LO:HI:N"`` -> N frequencies in Hz, evenly or (``log``) logarithmically spaced.

    None when ``text`` is None (the analysis then uses the family's default grid).

    Examples
    --------
    >>> from intervalsysid.interval.examples import minimast_standin
    >>> parse_frequency_grid("0.1:10:3", True, minimast_standin()).tolist()
    [0.1, 1.0, 10.0]
    """
    if text is None:
        if log:
            raise InputError("--log needs --freq-hz LO:HI:N")
        return None
    parts = text.split(":")
    try:
        if len(parts) != 3:
            raise ValueError
        lo, hi, n = float(parts[0]), float(parts[1]), int(parts[2])
    except ValueError:
        raise InputError(
            f"cannot read --freq-hz '{text}': write LO:HI:N, e.g. 0.1:25:1000"
        ) from None
    if not (np.isfinite(lo) and np.isfinite(hi)) or lo < 0 or hi <= lo or n < 2:
        raise InputError(
            f"--freq-hz {text}: need 0 <= LO < HI and N >= 2 (N frequencies from LO to HI Hz)"
        )
    if n > MAX_GRID_POINTS:
        raise InputError(
            f"--freq-hz {text}: {n} frequencies are above the limit of {MAX_GRID_POINTS} "
            "(each takes about 1 kB and 20 us to analyse, per family): give N <= "
            f"{MAX_GRID_POINTS}, or analyse a narrower band"
        )
    if log and lo <= 0:
        raise InputError(f"--freq-hz {text} with --log: LO must be above 0")
    if family.domain == "z" and family.dt is not None and hi > 0.5 / family.dt * (1 + 1e-12):
        raise InputError(
            f"--freq-hz {text}: HI is above the Nyquist frequency {0.5 / family.dt:g} Hz of "
            f"dt = {family.dt:g} s"
        )
    return np.geomspace(lo, hi, n) if log else np.linspace(lo, hi, n)


def quantify(
    data: IOData,
    ident: IdentifySettings,
    unc: UncertaintySettings | None = None,
    timer: StageTimer | None = None,
    analyse: bool = True,
    progress: Callable[[int], None] | None = None,
) -> QuantifyResult:
    """The paper's algorithm end to end: nominal model, error spectrum, families.

    Parameters
    ----------
    data : IOData
        One input and one output (the paper's setting).
    ident : IdentifySettings
    unc : UncertaintySettings, optional
    timer : StageTimer, optional
    analyse : bool
        Run the interval analysis (envelopes, root clusters, stability) of every family;
        studies that only need the families skip it.
    progress : callable, optional
        Called with the number of bootstrap redraws done (for a progress bar).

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
    """
    unc = unc or UncertaintySettings()
    timer = timer or StageTimer()
    check_run_memory(data.samples)
    if unc.weighting not in WEIGHTINGS:
        raise InputError(f"unknown weighting '{unc.weighting}': use one of {', '.join(WEIGHTINGS)}")
    if data.inputs != 1 or data.outputs != 1:
        raise InputError(
            f"the interval model is built for one input and one output; the record has "
            f"{data.inputs} x {data.outputs}: choose a pair with --input and --output "
            "(use 'identify' for the multi-channel nominal model)"
        )
    identified = identify(data, ident, timer)
    nominal = identified.nominal
    warnings = list(identified.warnings)
    with timer.stage("model-error spectrum"):
        spec = error_spectrum(
            data,
            nominal,
            estimator=unc.estimator,
            input_floor=unc.input_floor,
            segment_length=unc.segment_length,
        )
    if spec.flagged.size:
        warnings.append(
            f"{spec.flagged.size} frequencies carry no input energy and were left out of g_e"
        )
    with timer.stage("chosen frequencies"):
        if unc.level is not None:
            level = unc.level
        elif unc.bound is not None:
            level = unc.bound
        else:
            level = default_level(spec)
        selection = choose_frequencies(
            spec,
            level,
            ranges=unc.ranges,
            modes=nominal.modes,
            gap=unc.auto_gap,
            max_halfwidths=unc.auto_halfwidths,
        )
    warnings.extend(selection.notes)
    with timer.stage("realisations (Eq. 12-19)"):
        num0 = nominal.num[0, 0]
        den0 = nominal.den
        problem = realisation_problem(spec.z, num0, den0, unc.weighting)
        refit = realise(spec.g0, spec.z, problem.order, problem.num_degree, problem.weights)
        refit_error = float(np.max(np.abs(refit - problem.p0) / np.abs(problem.p0)))
        points = realise_chosen_points(problem, selection.indices, spec.g_e, spec.frequency_hz)
    for sk in points.skipped:
        warnings.append(f"point {sk['frequency_hz']:.4g} Hz skipped: {sk['reason']}")
    if points.n_points == 0:
        raise InputError(
            "no chosen frequency point could be realised (every 2 x 2 system of Eq. 17 was "
            "singular): choose other ranges"
        )
    if problem.condition > REALISATION_CONDITION_LIMIT:
        warnings.append(
            f"the realisation least squares is ill conditioned (condition "
            f"{problem.condition:.1e} > {REALISATION_CONDITION_LIMIT:.0e}): the realised "
            "parameter errors are dominated by rounding; use a lower --order"
        )
    if refit_error > 1e-6:
        warnings.append(
            f"the realisation problem is badly conditioned (R(nominal) returns p0 only to "
            f"{refit_error:.1e} relative): the parameter errors carry that much noise"
        )
    with timer.stage("families (structures 1-3, continuous)"):
        dt = data.dt
        m = problem.order
        dp = points.delta_p
        fams = {
            "discrete_structure1": structure1_family(dp, num0, den0, "z", dt),
            "discrete_structure2": structure2_family(dp, num0, den0, "z", dt),
        }
        p_s0, dps = bilinear_deltas(dp, problem.p0, m, problem.num_degree, dt)
        num_s0 = p_s0[m:]
        den_s0 = np.concatenate([[1.0], p_s0[:m]])
        fams["continuous_structure1"] = structure1_family(dps, num_s0, den_s0, "s", None)
        _, cd, cn = frequency_scales(den_s0, num_s0.size)
        fams["continuous_structure2"] = structure2_family(
            dps, num_s0, den_s0, "s", None, den_scale=cd, num_scale=cn
        )
        s3 = {
            "discrete": structure3_modes(problem.p0[None, :] + dp, problem.p0, m, "z", dt),
            "continuous": structure3_modes(p_s0[None, :] + dps, p_s0, m, "s", None),
        }
    draws: BootstrapDraws | None = None
    calibration: dict[str, Calibration] = {}
    if unc.calibration not in ("double", "loo"):
        raise InputError(f"unknown calibration '{unc.calibration}': use 'double' or 'loo'")
    if unc.bootstrap:
        double = unc.calibration == "double"
        label = f"bootstrap ({unc.bootstrap} redraws"
        if double:
            label += f", {unc.calibration_draws} of them redrawn {unc.inner_bootstrap} times"
        with timer.stage(label + ")"):
            draws = bootstrap_nominal(
                data,
                nominal,
                draws=unc.bootstrap,
                seed=unc.bootstrap_seed,
                resampling=unc.resampling,
                block_length=unc.block_length,
                jobs=unc.jobs,
                progress=progress,
                inner=unc.inner_bootstrap if double else 0,
                inner_for=unc.calibration_draws if double else 0,
            )
        with timer.stage("calibrated families"):
            p0 = problem.p0
            fam, calibration["discrete_calibrated"] = calibrated_family(
                draws.parameters,
                p0,
                m,
                "z",
                dt,
                unc.coverage_level,
                inner=draws.inner,
                inner_of=draws.inner_parameters_of,
            )
            fams["discrete_calibrated"] = fam

            def to_s(rows: np.ndarray) -> np.ndarray:
                return (
                    p_s0[None, :]
                    + bilinear_deltas(np.atleast_2d(rows) - p0, p0, m, problem.num_degree, dt)[1]
                )

            fam, calibration["continuous_calibrated"] = calibrated_family(
                to_s(draws.parameters),
                p_s0,
                m,
                "s",
                None,
                unc.coverage_level,
                cd,
                cn,
                inner=None if draws.inner is None else [to_s(r) for r in draws.inner if len(r)],
                inner_of=None
                if draws.inner is None
                else to_s(draws.inner_parameters_of[[len(r) > 0 for r in draws.inner]]),
            )
            fams["continuous_calibrated"] = fam
        if draws.failed:
            warnings.append(
                f"{len(draws.failed)} of {draws.draws} bootstrap redraws failed to identify "
                f"(first: {draws.failed[0]['reason']}); the calibrated families use the rest"
            )
        if draws.unstable:
            warnings.append(
                f"{draws.unstable} of {draws.draws} bootstrap redraws identified an unstable "
                "model (kept in the calibrated families)"
            )
    with timer.stage("nonparametric bound"):
        bound = design_bound(
            spec,
            selection,
            kind=unc.bound_kind,
            value=unc.bound,
            coverage=unc.bound_coverage,
            order=unc.weight_order,
        )
    if bound.covered_fraction < 0.5:
        warnings.append(
            f"the nonparametric bound covers |g_e| at only {100 * bound.covered_fraction:.0f} % "
            "of the frequencies outside the parametric ranges"
        )
    analysis: dict[str, FamilyAnalysis] = {}
    skipped: dict[str, str] = {}
    check: dict[str, dict[str, Any]] = {}
    if analyse:
        with timer.stage("analysis (envelopes, root clusters, stability)"):
            analysis, skipped = analyze_families(fams, spec.frequency_hz)
        for name, reason in skipped.items():
            warnings.append(f"{name} was not analysed: {reason}")
        dG = bound.magnitude(spec.frequency_hz)
        check = {
            name: combined_envelope_check(an.envelope, spec.g_hat, spec.valid, dG, spec.g0)
            for name, an in analysis.items()
            if an.family.domain == "z"
        }
    for name, an in analysis.items():
        st = an.stability
        if not st.robustly_stable:
            warnings.append(
                f"{name} is not robustly stable: it contains unstable members (stability "
                f"margin {st.margin:.3g}); see analysis.{name}.stability"
            )
    return QuantifyResult(
        nonparametric=bound,
        analysis=analysis,
        envelope_check=check,
        analysis_skipped=skipped,
        bootstrap=draws,
        calibration=calibration,
        identified=identified,
        settings=unc,
        spectrum=spec,
        selection=selection,
        realisations=points,
        realisation_condition=problem.condition,
        nominal_refit_error=refit_error,
        families=fams,
        structure3=s3,
        p_s0=p_s0,
        warnings=warnings,
    )
