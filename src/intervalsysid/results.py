"""What :func:`~intervalsysid.pipeline.identify` and :func:`~intervalsysid.pipeline.quantify`
return: each stage's typed result, kept as it came out of its stage.

``result.json`` (``docs/result-schema.md``) is laid out from these by
:mod:`intervalsysid.record`; a run folder is written by
:func:`~intervalsysid.run_folder.write_run`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from .interval._display import Display, number

if TYPE_CHECKING:
    from .analysis import RunAnalysis
    from .data import IOData
    from .families.bound import NonparametricBound
    from .families.build import StructureFamilies
    from .families.calibrated import CalibratedFamilies, Calibration
    from .identify.bootstrap import BootstrapDraws
    from .identify.nominal import NominalModel
    from .interval import AffineFamily, FamilyAnalysis
    from .realize.points import PointRealizations
    from .selection import Selection
    from .settings import IdentifySettings, UncertaintySettings
    from .spectrum import ErrorSpectrum

__all__ = ["IdentifyResult", "QuantifyResult"]


def _fits(names: tuple[str, ...], values: np.ndarray) -> str:
    shown = [f"{name} {f:.2f} %" for name, f in zip(names, values, strict=True)]
    return ", ".join(shown[:6]) + (f" and {len(shown) - 6} more" if len(shown) > 6 else "")


@dataclass(frozen=True, repr=False)
class IdentifyResult(Display):
    """The nominal model of a record and what a user checks first."""

    data: IOData
    settings: IdentifySettings
    nominal: NominalModel
    fit_percent: np.ndarray
    warnings: list[str]
    cross_validated_fit: np.ndarray | None = None

    def summary(self) -> str:
        """The nominal model, its simulation fit and warnings."""
        fits = ", ".join(
            f"{name} {f:.2f} %"
            for name, f in zip(self.data.output_names, self.fit_percent, strict=True)
        )
        lines = [self.nominal.summary(), f"simulation fit: {fits}"]
        if self.cross_validated_fit is not None:
            cv = ", ".join(
                f"{name} {f:.2f} %"
                for name, f in zip(self.data.output_names, self.cross_validated_fit, strict=True)
            )
            lines.append(f"cross-validated fit: {cv}")
        lines += [f"warning: {w}" for w in self.warnings]
        return "\n".join(lines)

    def __repr__(self) -> str:
        return f"<IdentifyResult: {self.nominal.summary().splitlines()[0]}>"

    def _display_rows(self) -> list[tuple[str, str]]:
        rows = [
            ("data", repr(self.data).strip("<>").partition(": ")[2]),
            ("nominal model", self.nominal.summary().splitlines()[0]),
            ("origin", self.nominal.origin),
            ("simulation fit", _fits(self.data.output_names, self.fit_percent)),
        ]
        if self.cross_validated_fit is not None:
            rows.append(
                ("cross-validated fit", _fits(self.data.output_names, self.cross_validated_fit))
            )
        rows += [("warning", w) for w in self.warnings]
        return rows


@dataclass(frozen=True, repr=False)
class QuantifyResult(Display):
    """Everything a run computes, stage by stage.

    Attributes
    ----------
    identified : IdentifyResult
        Stage 1: the nominal model (OKID/ERA) and its fit.
    settings : UncertaintySettings
    spectrum : ErrorSpectrum
        Stage 2: the model-error spectrum.
    selection : Selection
        Stage 3: the chosen frequencies.
    realizations : PointRealizations
        Stage 4: one exactly fitting model per chosen point (Eq. 12-19).
    structures : StructureFamilies
        Stage 5: structures 1-3, discrete and continuous.
    nonparametric : NonparametricBound
        Stage 6: ``Delta G`` for the error outside the parametric ranges.
    calibrated : CalibratedFamilies or None
        Stage 7: the calibrated families from a bootstrap (None with ``bootstrap = 0``).
    run_analysis : RunAnalysis or None
        Stage 8: the analysis of every family (None when it was not asked for).
    """

    identified: IdentifyResult
    settings: UncertaintySettings
    spectrum: ErrorSpectrum
    selection: Selection
    realizations: PointRealizations
    structures: StructureFamilies
    nonparametric: NonparametricBound
    calibrated: CalibratedFamilies | None = None
    run_analysis: RunAnalysis | None = None

    # ------------------------------------------------------------------ shortcuts
    @property
    def nominal(self) -> NominalModel:
        return self.identified.nominal

    @property
    def data(self) -> IOData:
        return self.identified.data

    @property
    def families(self) -> dict[str, AffineFamily]:
        """Every family of the run: structures 1 and 2 (discrete, continuous), calibrated."""
        out = dict(self.structures.families)
        if self.calibrated is not None:
            out.update(self.calibrated.families)
        return out

    @property
    def analysis(self) -> dict[str, FamilyAnalysis]:
        return {} if self.run_analysis is None else self.run_analysis.analyses

    @property
    def analysis_skipped(self) -> dict[str, str]:
        return {} if self.run_analysis is None else self.run_analysis.skipped

    @property
    def envelope_check(self) -> dict[str, dict[str, Any]]:
        return {} if self.run_analysis is None else self.run_analysis.envelope_check

    @property
    def bootstrap(self) -> BootstrapDraws | None:
        return None if self.calibrated is None else self.calibrated.bootstrap

    @property
    def calibration(self) -> dict[str, Calibration]:
        return {} if self.calibrated is None else self.calibrated.calibration

    @property
    def structure3(self) -> dict[str, Any]:
        return self.structures.structure3

    @property
    def p_s0(self) -> np.ndarray:
        return self.structures.p_s0

    @property
    def realization_condition(self) -> float:
        return self.realizations.condition

    @property
    def nominal_refit_error(self) -> float:
        return self.realizations.nominal_refit_error

    @property
    def warnings(self) -> list[str]:
        """Every stage's warnings, in the order of the stages."""
        stages: list[Any] = [
            self.identified,
            self.spectrum,
            self.selection,
            self.realizations,
            self.calibrated,
            self.nonparametric,
            self.run_analysis,
        ]
        return [w for st in stages if st is not None for w in st.warnings]

    # ------------------------------------------------------------------ display
    def summary(self) -> str:
        """Every stage in a few lines, then every warning."""
        stages: list[Any] = [
            self.nominal,
            self.spectrum,
            self.selection,
            self.realizations,
            self.structures,
            self.calibrated,
            self.nonparametric,
            self.run_analysis,
        ]
        lines = [st.summary() for st in stages if st is not None]
        lines += [f"warning: {w}" for w in self.warnings]
        return "\n".join(lines)

    def _display_rows(self) -> list[tuple[str, str]]:
        rows = [
            ("data", repr(self.data).strip("<>").partition(": ")[2]),
            ("nominal model", self.nominal.summary().splitlines()[0]),
            ("origin", self.nominal.origin),
            ("simulation fit", _fits(self.data.output_names, self.identified.fit_percent)),
            ("spectrum", self.spectrum.summary().splitlines()[0]),
            ("chosen frequencies", f"{self.selection.n_points} points"),
            ("realisations", self.realizations.summary().splitlines()[0]),
        ]
        for name in self.families:
            an = self.analysis.get(name)
            if an is None:
                why = self.analysis_skipped.get(name)
                rows.append((name, "not analysed" + (f": {why}" if why else "")))
            else:
                st = an.stability
                rows.append((name, f"{st.verdict} (margin {number(st.margin)})"))
        rows.append(("nonparametric bound", self.nonparametric.summary().splitlines()[0]))
        rows += [("warning", w) for w in self.warnings]
        return rows

    def __repr__(self) -> str:
        verdicts = ""
        if self.run_analysis is not None:
            stable = sum(an.stability.robustly_stable for an in self.analysis.values())
            verdicts = f", {stable} of {len(self.analysis)} robustly stable"
        return (
            f"<QuantifyResult: order {self.nominal.order}, {self.selection.n_points} points, "
            f"{len(self.families)} families{verdicts}, {len(self.warnings)} warning(s)>"
        )


def _realisations(self: QuantifyResult) -> PointRealizations:
    import warnings

    warnings.warn(
        "QuantifyResult.realisations is now QuantifyResult.realizations; the old name will be "
        "removed in 0.3",
        DeprecationWarning,
        stacklevel=2,
    )
    return self.realizations


QuantifyResult.realisations = property(_realisations)  # type: ignore[attr-defined]
