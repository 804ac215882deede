"""The analysis stage of a run: every family analysed, and checked against the spectrum.

Each family gets :func:`~intervalsysid.interval.analyze_family` (envelopes, root clusters,
robust stability and margin; ``docs/interval.md``): the discrete ones on the DFT grid of
the error spectrum, so that the envelope sits on the same points as ``ghat``, the
continuous ones on their default grid.  Each discrete family is then checked against the
estimated spectrum widened by the nonparametric bound (:func:`combined_envelope_check`).
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator, Mapping
from concurrent.futures import Executor
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from .errors import InputError
from .interval import AffineFamily, FamilyAnalysis, analyze_family
from .interval._display import Display
from .parallel import default_jobs, process_pool, stop_pool
from .units import frequency_unit

if TYPE_CHECKING:
    from .families.bound import NonparametricBound
    from .results import QuantifyResult
    from .spectrum import ErrorSpectrum

__all__ = [
    "AnalysisJobs",
    "RunAnalysis",
    "analyses_on_a_shared_pool",
    "analyze",
    "combined_envelope_check",
    "not_robust_warning",
    "true_response_check",
]


@dataclass(frozen=True, repr=False)
class RunAnalysis(Display):
    """The analysis of every family of a run.

    Attributes
    ----------
    analyses : dict of str to FamilyAnalysis
    skipped : dict of str to str
        Families that could not be analysed (their coefficients are beyond what double
        precision analyses), with the reason: the run reports it instead of numbers.
    envelope_check : dict
        Per discrete family, where ``|ghat|`` lies inside the widened envelope.
    """

    analyses: dict[str, FamilyAnalysis]
    skipped: dict[str, str] = field(default_factory=dict)
    envelope_check: dict[str, dict[str, Any]] = field(default_factory=dict)
    frequency_unit: str = "Hz"

    @property
    def warnings(self) -> list[str]:
        """Families not analysed, then families that are not robustly stable (and why)."""
        out = [f"{name} was not analysed: {reason}" for name, reason in self.skipped.items()]
        for name, an in self.analyses.items():
            if not an.stability.robustly_stable:
                out.append(not_robust_warning(name, an.stability, self.frequency_unit))
        return out

    def summary(self) -> str:
        """One line per family: verdict, margin, envelope check."""
        lines = [f"analysis of {len(self.analyses)} families"]
        for name, an in self.analyses.items():
            st = an.stability
            verdict = "robustly stable" if st.robustly_stable else "NOT robustly stable"
            check = self.envelope_check.get(name, {}).get("fraction")
            inside = "" if check is None else f", |ghat| inside at {100 * check:.1f} %"
            lines.append(f"  {name}: {verdict} (margin {st.margin:.4g}){inside}")
        lines += [f"  {name}: not analysed" for name in self.skipped]
        return "\n".join(lines)

    def __repr__(self) -> str:
        return f"<RunAnalysis: {self.summary().splitlines()[0]}>"


def not_robust_warning(name: str, stability: Any, unit: str = "Hz") -> str:
    """Why family ``name`` is not robustly stable, and what to do, in one sentence.

    From ``stability.explanation``
    (:func:`~intervalsysid.interval.stability.robust.instability_explanation`): the box
    scaling at which it first reaches the boundary (the margin), the mode that gets there
    and the box coordinates that take it there, then advice for the kind of family.

    Examples
    --------
    >>> from intervalsysid.interval import AffineFamily, family_stability
    >>> fam = AffineFamily.from_dict({"domain": "z", "dt": 0.1, "numerator": [1.0],
    ...     "denominator": {"nominal": [1.0, 0.0, 0.81], "basis": [[0, 1, 0], [0, 0, 1]],
    ...                     "lower": [-0.1, -0.5], "upper": [0.1, 0.5]}})
    >>> print(not_robust_warning("discrete_structure2", family_stability(fam))[:70])
    discrete_structure2 is not robustly stable (stability margin 0.38: its
    """
    ex = getattr(stability, "explanation", None) or {}
    rho = stability.margin
    head = (
        f"{name} is not robustly stable (stability margin {rho:.3g}: its box would have to "
        f"shrink to {rho:.3g} of its size for every member to be stable)"
    )
    reason = ex.get("reason")
    dirs = ex.get("directions") or []
    moved = (
        ", moved there mostly by coordinate "
        + " and ".join(f"{d['coordinate']} ({100 * d['share']:.0f} %)" for d in dirs[:2])
        if dirs
        else ""
    )
    if reason == "nominal":
        where = "the nominal model itself is not stable"
    elif ex.get("mode") is not None:
        mode = ex["mode"]
        boundary = "the imaginary axis" if ex["boundary_point"][0] == 0.0 else "the unit circle"
        where = (
            f"a pole of the mode at {mode['frequency_hz']:.4g} {unit} (damping "
            f"{100 * mode['damping_ratio']:.2g} %) reaches {boundary} first{moved}"
        )
    else:
        where = f"a coefficient of the denominator reaches zero first{moved}"
    if "calibrated" in name:
        advice = (
            "the bootstrap spreads that mode across the stability boundary, so the record "
            "determines it poorly: excite it more or record longer, or leave it out with a "
            "lower --order (intervalsysid orders)"
        )
    elif "structure1" in name:
        advice = (
            "a box of independent coefficients lets a lightly damped mode leave the stable "
            "region at small widths: structure 2 or the calibrated family describe the same "
            "data along the directions they move"
        )
    else:
        advice = (
            "narrow the ranges around that mode (--ranges, or a higher --level) so that fewer "
            "points widen the box, use the calibrated family, or a lower --order"
        )
    return f"{head}: {where}; {advice} (analysis.{name}.stability.explanation)"


def _analyze_or_skip(family: Any, frequency_hz: Any) -> tuple[Any, str | None]:
    """One family's analysis, or why it cannot be analysed (a task for a pool)."""
    try:
        return analyze_family(family, frequency_hz=frequency_hz), None
    except InputError as exc:
        return None, str(exc)


class AnalysisJobs:
    """The families' analyses of a run, each started as it is submitted.

    On ``executor`` (a process pool, a distributed client's executor) the analyses run
    while the caller goes on: the structure families' start before the bootstrap that
    shares the pool, so both cores stay busy to the end.  Without one they run here, in
    submission order, when :meth:`results` is called.  A family whose analysis is beyond
    double precision is reported in ``skipped`` instead of stopping the run.

    Parameters
    ----------
    executor : concurrent.futures.Executor, optional
    frequency_hz : array_like, optional
        The grid of the discrete families (the error spectrum's); the continuous ones and
        the several-channel families get their default grid.

    Examples
    --------
    >>> from intervalsysid.interval.examples import minimast_standin
    >>> jobs = AnalysisJobs(None, [0.5, 1.0])
    >>> jobs.submit("standin", minimast_standin())
    >>> analyses, skipped = jobs.results()
    >>> analyses["standin"].envelope.frequency_hz.size, skipped
    (2, {})
    """

    def __init__(self, executor: Executor | None = None, frequency_hz: Any = None) -> None:
        self.executor = executor
        self.frequency_hz = frequency_hz
        self.pending: dict[str, Any] = {}

    def submit(self, name: str, family: Any) -> None:
        """Start the analysis of ``family`` (on the executor) under ``name``."""
        siso_z = isinstance(family, AffineFamily) and family.domain == "z"
        task = (family, self.frequency_hz if siso_z else None)
        self.pending[name] = (
            task if self.executor is None else self.executor.submit(_analyze_or_skip, *task)
        )

    def results(
        self, progress: Callable[[str, int, int], None] | None = None
    ) -> tuple[dict[str, Any], dict[str, str]]:
        """``(analyses, skipped)`` in submission order; ``progress("analysis", done, total)``
        after each family."""
        analyses: dict[str, Any] = {}
        skipped: dict[str, str] = {}
        total = len(self.pending)
        for k, (name, job) in enumerate(self.pending.items()):
            an, why = _analyze_or_skip(*job) if self.executor is None else job.result()
            if an is None:
                skipped[name] = str(why)
            else:
                analyses[name] = an
            if progress is not None:
                progress("analysis", k + 1, total)
        return analyses, skipped

    def cancel(self) -> None:
        """Drop the analyses not yet started (a failure or an interrupt elsewhere)."""
        if self.executor is not None:
            for job in self.pending.values():
                job.cancel()


@contextlib.contextmanager
def analyses_on_a_shared_pool(
    executor: Executor | None,
    jobs: int | None,
    analyze: bool,
    frequency_hz: Any = None,
    bootstrap: bool = False,
) -> Iterator[tuple[Executor | None, AnalysisJobs | None]]:
    """The pool a run's analyses and bootstrap share, and the analyses' :class:`AnalysisJobs`
    (None when the run does not analyse).

    ``executor`` when given; else a process pool of ``jobs`` workers (default: the cores)
    when there are several and something to run on it (the analyses, or with ``bootstrap``
    the redraws too); else None (everything here).  The structure families' analyses are
    submitted first and the bootstrap shares the pool, so both cores stay busy to the end.
    An interrupt or a failure drops the analyses not yet started and stops a pool of its
    own at once, without waiting for its workers.

    Examples
    --------
    >>> from intervalsysid.interval.examples import minimast_standin
    >>> with analyses_on_a_shared_pool(None, 1, True, [0.5]) as (pool, jobs):
    ...     jobs.submit("standin", minimast_standin())
    ...     analyses, skipped = jobs.results()
    >>> pool is None, sorted(analyses)
    (True, ['standin'])
    """
    n_jobs = max(1, int(jobs) if jobs else default_jobs())
    own = executor is None and n_jobs > 1 and (analyze or bootstrap)
    with process_pool(n_jobs) if own else contextlib.nullcontext(executor) as pool:
        analyses = AnalysisJobs(pool, frequency_hz) if analyze else None
        try:
            yield pool, analyses
        except BaseException:
            if analyses is not None:
                analyses.cancel()
            if own and pool is not None:
                stop_pool(pool)  # an interrupt or a failure: do not wait for the workers
            raise


def analyze(
    families: Mapping[str, AffineFamily],
    spectrum: ErrorSpectrum | None = None,
    bound: NonparametricBound | None = None,
    progress: Callable[[str, int, int], None] | None = None,
    jobs: AnalysisJobs | None = None,
) -> RunAnalysis:
    """The analysis stage: :func:`~intervalsysid.interval.analyze_family` of every family.

    Parameters
    ----------
    families : mapping of str to AffineFamily
    spectrum : ErrorSpectrum, optional
        Its grid is the discrete families' grid, and with ``bound`` its ``ghat`` is checked
        against each discrete envelope widened by ``|Delta G|``.
    bound : NonparametricBound, optional
    progress : callable, optional
        ``progress("analysis", done, total)`` after each family.
    jobs : AnalysisJobs, optional
        Analyses already started (on a pool); the families it does not hold are added to
        it.  Default: every family analysed here.

    Examples
    --------
    >>> from intervalsysid.interval.examples import minimast_standin
    >>> run = analyze({"standin": minimast_standin()})
    >>> run.analyses["standin"].stability.robustly_stable, run.skipped
    (True, {})
    """
    grid = None if spectrum is None else spectrum.frequency_hz
    jobs = jobs if jobs is not None else AnalysisJobs(None, grid)
    for name, fam in families.items():
        if name not in jobs.pending:
            jobs.submit(name, fam)
    analyses, skipped = jobs.results(progress)
    check: dict[str, dict[str, Any]] = {}
    if spectrum is not None and bound is not None:
        dG = bound.magnitude(spectrum.frequency_hz)
        check = {
            name: combined_envelope_check(
                an.envelope, spectrum.g_hat, spectrum.valid, dG, spectrum.g0
            )
            for name, an in analyses.items()
            if an.family.domain == "z"
        }
    unit = frequency_unit(None if spectrum is None else spectrum.dt)
    return RunAnalysis(analyses, skipped, check, unit)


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

    Examples
    --------
    >>> from intervalsysid.interval import frequency_envelope
    >>> from intervalsysid.interval.examples import minimast_standin
    >>> env = frequency_envelope(minimast_standin(), [1.0, 2.0])
    >>> check = combined_envelope_check(env, env.center_response, [True, True], [0.0, 0.0])
    >>> check["fraction"], check["points"]
    (1.0, 2)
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
    widened by the bound, on the spectrum's grid (every frequency counts).

    Examples
    --------
    >>> from intervalsysid.examples import minimast
    >>> from intervalsysid.examples.demo import example_run
    >>> res = example_run()
    >>> g = minimast.actual_system().frequency_response(res.spectrum.frequency_hz)
    >>> check = true_response_check(res, g)
    >>> sorted(check), check["discrete_structure2"]["fraction"] == 1.0
    (['discrete_structure1', 'discrete_structure2'], True)
    """
    spec = result.spectrum
    dG = result.nonparametric.magnitude(spec.frequency_hz) if result.nonparametric else 0.0
    everywhere = np.ones(spec.frequency_hz.size, dtype=bool)
    return {
        name: combined_envelope_check(an.envelope, actual_response, everywhere, dG)
        for name, an in result.analysis.items()
        if an.family.domain == "z"
    }
