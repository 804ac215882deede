"""Robust Schur (z) and Hurwitz (s) stability of affine polynomial families, margins, closed loop.

Methods
-------
* **Kharitonov** (continuous interval polynomials, every basis polynomial a scaled unit
  vector): the family is Hurwitz iff its four Kharitonov polynomials are (Kharitonov 1978;
  Barmish 1994; Bhattacharyya, Chapellat and Keel 1995).
* **Zero exclusion** (any polytope, both domains): a family of constant degree over a
  connected box with one stable member is robustly stable iff ``0`` is outside its value set
  at every point of the stability boundary (unit circle / imaginary axis) -- the boundary
  crossing theorem and the zero exclusion condition (Frazer and Duncan 1929; Barmish 1994;
  Bhattacharyya et al. 1995).  The sweep is certified: on a frequency interval of half width
  ``h`` around ``w_m`` the distance from 0 to the value set is bounded below over the whole
  interval (see :func:`zero_exclusion_sweep` for the two bounds used), and intervals are
  bisected until every one is certified or a point with 0 in the value set is found.  A
  rounding allowance ``16 (n + k + 2) eps sum_j s_j |x|^j`` (``s_j``: modulus of the
  centre's ``j``-th coefficient plus those of all generators) is added to every bound; on
  the imaginary axis only ``|w| <= R`` is swept, ``R`` the Fujiwara root bound of the whole
  box (no member has a root beyond it).
* **Edge theorem with segment tests** (any polytope, small boxes): all exposed edges are
  among the ``k 2**(k-1)`` box edges (Bartlett, Hollot and Lin, 1988); each segment is
  tested exactly by an algebraic segment lemma (a polynomial whose unit-circle / real roots
  are the only frequencies where the segment can cross).  Used as an independent check.

Margin: the largest ``rho`` such that every family over ``rho' [lower, upper]``,
``0 <= rho' < rho``, is stable.  Per boundary point the smallest scaling that puts 0 into the
value set is closed-form (:func:`~intervalsysid.interval.valueset.crossing_scale`); the
minimum over the boundary is located on a grid refined near the roots of the nominal, and is
then certified from below by a zero-exclusion sweep at ``rho (1 - rtol)``.

Modules
-------
* :mod:`.zero_exclusion`: :func:`zero_exclusion_sweep` and its certificate;
* :mod:`.kharitonov`: :func:`kharitonov_polynomials`, :func:`kharitonov_test`;
* :mod:`.edges`: :func:`segment_crosses_boundary`, :func:`edge_theorem_test`;
* :mod:`.margin`: :func:`stability_margin` and :class:`MarginResult`;
* :mod:`.search`: :func:`find_destabilizing`;
* :mod:`.robust`: the entry points :func:`robust_stability` (one polynomial family) and
  :func:`family_stability` (a transfer-function family, open or closed loop);
* :mod:`._common`: what they share (private).

Everything public is re-exported here (``from intervalsysid.interval.stability import X``),
as is :func:`~intervalsysid.interval._scaling.root_bound`.
"""

from intervalsysid.interval._scaling import root_bound
from intervalsysid.interval.stability.edges import edge_theorem_test, segment_crosses_boundary
from intervalsysid.interval.stability.kharitonov import kharitonov_polynomials, kharitonov_test
from intervalsysid.interval.stability.margin import RHO_CAP as RHO_CAP  # never in __all__
from intervalsysid.interval.stability.margin import MarginResult, stability_margin
from intervalsysid.interval.stability.robust import (
    DestabilizingMember,
    PolynomialStability,
    StabilityResult,
    family_stability,
    robust_stability,
)
from intervalsysid.interval.stability.search import find_destabilizing
from intervalsysid.interval.stability.zero_exclusion import (
    ZeroExclusionCertificate,
    zero_exclusion_sweep,
)

__all__ = [
    "DestabilizingMember",
    "MarginResult",
    "PolynomialStability",
    "StabilityResult",
    "ZeroExclusionCertificate",
    "edge_theorem_test",
    "family_stability",
    "find_destabilizing",
    "kharitonov_polynomials",
    "kharitonov_test",
    "robust_stability",
    "root_bound",
    "segment_crosses_boundary",
    "stability_margin",
    "zero_exclusion_sweep",
]
