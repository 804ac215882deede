"""The figures ``analyze`` writes for one analysed family, SISO or MIMO.

A SISO :class:`~intervalsysid.interval.analysis.FamilyAnalysis` gets ``envelope`` and
``root_clusters``; a :class:`~intervalsysid.interval.mimo_analysis.MIMOFamilyAnalysis`
gets ``envelope`` (a grid of per-channel envelopes), ``singular_values`` and
``root_clusters`` (of the shared denominator).  Each is saved as PNG and SVG by
:func:`intervalsysid.run_folder.write_analysis`.
"""

from __future__ import annotations

from typing import Any

from .interval.mimo_analysis import MIMOFamilyAnalysis

__all__ = ["analysis_figure_names", "analysis_figures"]

SISO_FIGURES = ("envelope", "root_clusters")
"""The figures of a SISO analysis (file stems)."""


def analysis_figure_names(result: Any) -> tuple[str, ...]:
    """The file stems of the figures of one analysed family.

    Examples
    --------
    >>> from intervalsysid.interval import analyze_family, mimo_example
    >>> analysis_figure_names(analyze_family(mimo_example(), frequency_hz=[0.1, 1.0]))
    ('envelope', 'singular_values', 'root_clusters')
    """
    if isinstance(result, MIMOFamilyAnalysis):
        return tuple(result.figure_names)
    return SISO_FIGURES


def analysis_figures(result: Any, title: str | None = None) -> dict[str, Any]:
    """``{stem: matplotlib Figure}`` of one analysed family (stems as above).

    Examples
    --------
    >>> from intervalsysid.interval import analyze_family, minimast_standin
    >>> sorted(analysis_figures(analyze_family(minimast_standin(), frequency_hz=[0.5, 1.0])))
    ['envelope', 'root_clusters']
    """
    if isinstance(result, MIMOFamilyAnalysis):
        return result.figures(title)
    return {
        "envelope": result.plot_envelope(title=title),
        "root_clusters": result.plot_root_clusters(),
    }
