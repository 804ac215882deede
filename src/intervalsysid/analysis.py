"""The analysis stage of a run: every family analysed, and checked against the spectrum.

Each family gets :func:`~intervalsysid.interval.analyze_family` (envelopes, root clusters,
robust stability and margin; ``docs/interval.md``): the discrete ones on the DFT grid of
the error spectrum, so that the envelope sits on the same points as ``ghat``, the
continuous ones on their default grid.  Each discrete family is then checked against the
estimated spectrum widened by the nonparametric bound (:func:`combined_envelope_check`).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from .errors import InputError
from .interval import AffineFamily, FamilyAnalysis, analyze_family

if TYPE_CHECKING:
    from .families.bound import NonparametricBound
    from .results import QuantifyResult
    from .spectrum import ErrorSpectrum

__all__ = ["RunAnalysis", "analyze", "combined_envelope_check", "true_response_check"]


@dataclass(frozen=True, repr=False)
class RunAnalysis:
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

    @property
    def warnings(self) -> list[str]:
        """Families not analysed, then families that are not robustly stable."""
        out = [f"{name} was not analysed: {reason}" for name, reason in self.skipped.items()]
        for name, an in self.analyses.items():
            st = an.stability
            if not st.robustly_stable:
                out.append(
                    f"{name} is not robustly stable: it contains unstable members (stability "
                    f"margin {st.margin:.3g}); see analysis.{name}.stability"
                )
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


def analyze(
    families: Mapping[str, AffineFamily],
    spectrum: ErrorSpectrum | None = None,
    bound: NonparametricBound | None = None,
    progress: Callable[[str, int, int], None] | None = None,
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

    Examples
    --------
    >>> from intervalsysid.interval.examples import minimast_standin
    >>> run = analyze({"standin": minimast_standin()})
    >>> run.analyses["standin"].stability.robustly_stable, run.skipped
    (True, {})
    """
    grid = None if spectrum is None else spectrum.frequency_hz
    analyses: dict[str, FamilyAnalysis] = {}
    skipped: dict[str, str] = {}
    for k, (name, fam) in enumerate(families.items()):
        try:
            analyses[name] = analyze_family(fam, frequency_hz=grid if fam.domain == "z" else None)
        except InputError as exc:
            skipped[name] = str(exc)
        if progress is not None:
            progress("analysis", k + 1, len(families))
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
    return RunAnalysis(analyses, skipped, check)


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
