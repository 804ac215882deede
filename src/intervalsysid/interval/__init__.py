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
* everything at once, in the ``analysis.json`` layout: :func:`analyze_family`;
* multi-input multi-output families with a shared denominator (:class:`MIMOFamily`,
  :class:`MIMOController`): per-channel envelopes, the singular-value envelope
  (:func:`singular_value_envelope`) and closed-loop robust stability
  (:func:`mimo_closed_loop_stability`); :func:`analyze_family` takes them too.

Continuous (``"s"``) families are analysed in ``s / w0`` (frequency scaling, so that high
orders do not overflow) and every result is mapped back; beyond a stated numerical limit an
analysis raises :class:`~intervalsysid.errors.InputError` instead of returning numbers (see
``docs/interval.md``, "Continuous families of high order").

* python-control both ways (:mod:`.interop`): its systems as controllers
  (:func:`controller_from_control`; :func:`analyze_family` converts them itself), envelopes
  as FRDs (:meth:`Envelope.to_frd`), members as systems (:func:`to_control`); grids in rad/s
  (``omega=``) wherever Hz (``frequency_hz=``) is taken; every figure draws into given axes.

This subpackage depends only on numpy, scipy and matplotlib (python-control only when one of
its objects is converted or made) and on :class:`intervalsysid.errors.InputError`.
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
from intervalsysid.interval.interop import controller_from_control
from intervalsysid.interval.mimo import AffineMatrixPolynomial, MIMOController, MIMOFamily
from intervalsysid.interval.mimo_analysis import (
    MIMOFamilyAnalysis,
    SingularValueEnvelope,
    analyze_mimo_family,
    channel_envelopes,
    singular_value_envelope,
)
from intervalsysid.interval.mimo_examples import mimo_example, mimo_example_controller
from intervalsysid.interval.mimo_plot import plot_channel_envelopes, plot_singular_value_envelope
from intervalsysid.interval.mimo_stability import (
    MIMOStability,
    closed_loop_characteristic,
    closed_loop_matrix,
    closed_loop_roots,
    mimo_closed_loop_stability,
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
    "AffineMatrixPolynomial",
    "AffinePolynomial",
    "Controller",
    "DestabilizingMember",
    "Envelope",
    "FamilyAnalysis",
    "MIMOController",
    "MIMOFamily",
    "MIMOFamilyAnalysis",
    "MIMOStability",
    "MarginResult",
    "PolynomialStability",
    "RootCluster",
    "RootClusters",
    "SingularValueEnvelope",
    "StabilityResult",
    "ValueSet",
    "ZeroExclusionCertificate",
    "analyze_family",
    "analyze_mimo_family",
    "channel_envelopes",
    "closed_loop_characteristic",
    "closed_loop_matrix",
    "closed_loop_polynomial",
    "closed_loop_roots",
    "controller_from_control",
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
    "mimo_closed_loop_stability",
    "mimo_example",
    "mimo_example_controller",
    "minimast_standin",
    "plot_channel_envelopes",
    "plot_envelope",
    "plot_root_clusters",
    "plot_singular_value_envelope",
    "robust_stability",
    "root_clusters",
    "segment_crosses_boundary",
    "singular_value_envelope",
    "stability_margin",
    "to_control",
    "value_set",
    "zero_exclusion_sweep",
]
