"""Analysis of affine interval families of transfer functions (docs/method.md, section 9).

A family ``G = (n_0 + sum a_i r_i) / (d_0 + sum b_i q_i)`` with ``a`` and ``b`` in independent
boxes (the family format of ``result.json``; see :mod:`.family`) is analysed exactly:

* value sets at any points (zonotopes): :func:`value_set`, :func:`crossing_scale`;
* magnitude / phase envelopes on a frequency grid: :func:`frequency_envelope`,
  :func:`plot_envelope`;
* root clusters (Fig. 8): :func:`root_clusters`, :func:`family_root_clusters`,
  :func:`plot_root_clusters`;
* robust Schur / Hurwitz stability, margins, destabilising members, closed loop:
  :func:`family_stability`, :func:`robust_stability`, :func:`kharitonov_test`,
  :func:`zero_exclusion_sweep`, :func:`stability_margin`, :func:`edge_theorem_test`;
* everything at once, in the ``analysis.json`` layout: :func:`analyze_family`.

Continuous (``"s"``) families are analysed in ``s / w0`` (frequency scaling, so that high
orders do not overflow) and every result is mapped back; beyond a stated numerical limit an
analysis raises :class:`~intervalsysid.errors.InputError` instead of returning numbers (see
``docs/interval.md``, "Continuous families of high order").

This subpackage depends only on numpy, scipy and matplotlib (python-control only inside
:func:`to_control`) and on :class:`intervalsysid.errors.InputError`.
"""

from intervalsysid.interval.analysis import FamilyAnalysis, analyze_family
from intervalsysid.interval.envelope import (
    Envelope,
    default_frequency_grid,
    edge_enumeration_envelope,
    frequency_envelope,
    plot_envelope,
)
from intervalsysid.interval.examples import minimast_standin
from intervalsysid.interval.family import (
    AffineFamily,
    AffinePolynomial,
    Controller,
    closed_loop_polynomial,
    load_controller,
    load_family,
    to_control,
)
from intervalsysid.interval.roots import (
    RootCluster,
    RootClusters,
    family_root_clusters,
    plot_root_clusters,
    root_clusters,
)
from intervalsysid.interval.stability import (
    DestabilizingMember,
    MarginResult,
    PolynomialStability,
    StabilityResult,
    ZeroExclusionCertificate,
    edge_theorem_test,
    family_stability,
    find_destabilizing,
    kharitonov_polynomials,
    kharitonov_test,
    robust_stability,
    segment_crosses_boundary,
    stability_margin,
    zero_exclusion_sweep,
)
from intervalsysid.interval.valueset import ValueSet, crossing_scale, value_set

__all__ = [
    "AffineFamily",
    "AffinePolynomial",
    "Controller",
    "DestabilizingMember",
    "Envelope",
    "FamilyAnalysis",
    "MarginResult",
    "PolynomialStability",
    "RootCluster",
    "RootClusters",
    "StabilityResult",
    "ValueSet",
    "ZeroExclusionCertificate",
    "analyze_family",
    "closed_loop_polynomial",
    "crossing_scale",
    "default_frequency_grid",
    "edge_enumeration_envelope",
    "edge_theorem_test",
    "family_root_clusters",
    "family_stability",
    "find_destabilizing",
    "frequency_envelope",
    "kharitonov_polynomials",
    "kharitonov_test",
    "load_controller",
    "load_family",
    "minimast_standin",
    "plot_envelope",
    "plot_root_clusters",
    "robust_stability",
    "root_clusters",
    "segment_crosses_boundary",
    "stability_margin",
    "to_control",
    "value_set",
    "zero_exclusion_sweep",
]
