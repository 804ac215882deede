"""One call for the whole analysis of an interval family: envelope, root clusters, stability.

:func:`analyze_family` is what the command line's ``analyze`` and the pipeline call; its
:meth:`FamilyAnalysis.to_dict` is exactly the ``analysis.json`` layout of issue 4::

    {"envelope": {"frequency_hz", "magnitude_lower", "magnitude_upper" (null where
                  unbounded), "phase_lower_deg", "phase_upper_deg", "unbounded_frequency_hz"},
     "root_clusters": [{"polygon": [[re, im], ...], "frequency_hz": [lo, hi],
                        "damping_ratio": [lo, hi]}, ...],
     "stability": {"robustly_stable", "method", "margin",
                   "destabilizing_member": {"numerator": [a_i], "denominator": [b_i],
                                            "characteristic": [coefficients]} or null}}
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, overload

import numpy as np
from numpy.typing import ArrayLike

from intervalsysid.errors import InputError
from intervalsysid.interval._display import Display, number
from intervalsysid.interval.envelope import (
    Envelope,
    default_frequency_grid,
    frequency_envelope,
    plot_envelope,
)
from intervalsysid.interval.family import AffineFamily, Controller
from intervalsysid.interval.interop import as_controller, frequency_hz_of
from intervalsysid.interval.mimo import MIMOController, MIMOFamily
from intervalsysid.interval.mimo_analysis import MIMOFamilyAnalysis, analyze_mimo_family
from intervalsysid.interval.roots import RootClusters, family_root_clusters, plot_root_clusters
from intervalsysid.interval.stability import StabilityResult, family_stability

__all__ = ["FamilyAnalysis", "analyze_family"]


@dataclass(frozen=True, eq=False, repr=False)
class FamilyAnalysis(Display):
    """Envelope, root clusters (of the denominator) and robust stability of one family.

    Examples
    --------
    >>> from intervalsysid.interval.examples import minimast_standin
    >>> res = analyze_family(minimast_standin())
    >>> sorted(res.to_dict())
    ['envelope', 'root_clusters', 'stability']
    >>> res.to_dict()["stability"]["robustly_stable"], len(res.to_dict()["root_clusters"])
    (True, 6)
    """

    family: AffineFamily
    controller: Controller | None
    envelope: Envelope
    root_clusters: RootClusters
    stability: StabilityResult

    def summary(self) -> str:
        """The verdict, the margin, the envelope's reach and the clusters, in a few lines."""
        st = self.stability
        verdict = "robustly stable" if st.robustly_stable else "NOT robustly stable"
        what = "closed loop" if self.controller is not None else "family"
        env = self.envelope
        return (
            f"{what} {verdict} ({st.method}), stability margin {st.margin:.4g}\n"
            f"envelope on {env.frequency_hz.size} frequencies, unbounded at "
            f"{int(env.unbounded.sum())}; {len(self.root_clusters.to_list())} root clusters"
        )

    def __repr__(self) -> str:
        return f"<FamilyAnalysis: {self.summary().splitlines()[0]}>"

    def _display_rows(self) -> list[tuple[str, str]]:
        st = self.stability
        env = self.envelope
        f = env.frequency_hz
        return [
            ("family", self.family.summary()),
            ("controller", "none (open loop)" if self.controller is None else "closed loop"),
            ("robustly stable", {True: "yes", False: "NO", None: "undecided"}[st.robustly_stable]),
            ("method", st.method),
            ("stability margin", number(st.margin)),
            (
                "envelope",
                f"{f.size} frequencies, {number(f.min())} to {number(f.max())} Hz, unbounded "
                f"at {int(env.unbounded.sum())}",
            ),
            ("root clusters", str(len(self.root_clusters.clusters))),
        ]

    def to_dict(self, envelope: bool = True) -> dict[str, Any]:
        """JSON-ready dictionary in the ``analysis.json`` layout.

        ``envelope=False`` leaves the envelope out (``None``): a caller that stores a long
        envelope's arrays elsewhere need not turn half a million points into lists first.
        """
        return {
            "envelope": self.envelope.to_dict() if envelope else None,
            "root_clusters": self.root_clusters.to_list(),
            "stability": self.stability.to_dict(),
        }

    def plot_envelope(self, **kwargs: Any) -> Any:
        """Bode plot of the envelope (:func:`~intervalsysid.interval.envelope.plot_envelope`).

        Takes its keywords: ``axes=`` to draw into given axes (e.g. a python-control
        ``bode_plot``'s, with ``frequency_unit="rad/s"``), which returns the artists.
        """
        return plot_envelope(self.envelope, **kwargs)

    def plot_root_clusters(self, **kwargs: Any) -> Any:
        """Root-cluster figure (see :func:`~intervalsysid.interval.roots.plot_root_clusters`).

        Takes its keywords: ``axes=`` to draw into given axes, which returns the artists.
        """
        return plot_root_clusters(self.root_clusters, **kwargs)


@overload
def analyze_family(
    family: AffineFamily,
    controller: Any = None,
    frequency_hz: ArrayLike | None = None,
    *,
    omega: ArrayLike | None = None,
) -> FamilyAnalysis: ...


@overload
def analyze_family(
    family: MIMOFamily,
    controller: Any = None,
    frequency_hz: ArrayLike | None = None,
    *,
    omega: ArrayLike | None = None,
) -> MIMOFamilyAnalysis: ...


def analyze_family(
    family: AffineFamily | MIMOFamily,
    controller: Any = None,
    frequency_hz: ArrayLike | None = None,
    *,
    omega: ArrayLike | None = None,
) -> FamilyAnalysis | MIMOFamilyAnalysis:
    """Analyse an interval family: exact envelopes, root clusters, robust stability and margin.

    Parameters
    ----------
    family : AffineFamily or MIMOFamily
        A MIMO family is analysed by
        :func:`~intervalsysid.interval.mimo_analysis.analyze_mimo_family` (per-channel
        envelopes, the singular-value envelope, the shared denominator, the closed loop).
    controller : Controller, MIMOController or a python-control system, optional
        Same domain (and ``dt``) as the family; then ``stability`` is that of the closed-loop
        characteristic family ``D D_c + N N_c`` (negative feedback) and its margin scales
        both boxes together.  The envelope and the root clusters stay those of the plant.
        A python-control system is converted by
        :func:`~intervalsysid.interval.interop.controller_from_control` (``dt = 0``: ``"s"``;
        ``dt = T``: ``"z"``, ``T`` the family's).
    frequency_hz : array_like, optional
        Grid in Hz; default :func:`~intervalsysid.interval.envelope.default_frequency_grid`.
    omega : array_like, optional
        The grid in rad/s instead (python-control's unit); not both.

    Returns
    -------
    FamilyAnalysis or MIMOFamilyAnalysis

    Raises
    ------
    InputError
        If a part of the analysis is beyond the numerical limit even after frequency scaling
        (continuous families of very high order, or boxes whose members have poles far beyond
        the nominal's); the message names the part and the fix.

    Examples
    --------
    >>> from intervalsysid.interval.examples import minimast_standin
    >>> res = analyze_family(minimast_standin(), frequency_hz=[0.5, 1.0])
    >>> res.stability.robustly_stable, res.envelope.frequency_hz.size
    (True, 2)
    >>> import control
    >>> gain = control.tf([100.0], [1.0], 0.02)  # python-control, discrete at the family's dt
    >>> analyze_family(minimast_standin(), gain, omega=[3.0, 6.0]).stability
    <StabilityResult: closed loop robustly stable (zero-exclusion), margin 5.872>
    """
    frequency_hz = frequency_hz_of(frequency_hz, omega, "analyze_family")
    if isinstance(family, MIMOFamily):
        return analyze_mimo_family(family, controller, frequency_hz)
    controller = as_controller(controller, family.dt)
    if isinstance(controller, MIMOController):
        raise InputError(
            "a MIMO controller needs a MIMO family: give a SISO controller "
            '{"domain", "dt", "numerator": [...], "denominator": [...]}'
        )
    if controller is not None:
        family.check_controller(controller)
    grid = (
        default_frequency_grid(family)
        if frequency_hz is None
        else np.asarray(frequency_hz, dtype=float)
    )
    envelope = frequency_envelope(family, grid)
    clusters = family_root_clusters(family)
    stability = family_stability(family, controller)
    return FamilyAnalysis(family, controller, envelope, clusters, stability)
