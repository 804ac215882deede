"""The families stage: structures 1-3 from the realized models, discrete and continuous.

From the parameter errors ``Delta p^gamma`` of the realized models (Eq. 18-20) and the
nominal model it builds, in the order the record lists them:

- ``discrete_structure1`` and ``discrete_structure2`` (Eq. 20-22, 23-28);
- the same in continuous time, from the bilinear map of every realized model (Eq. 29-30),
  structure 2 in frequency-scaled coefficients (``docs/uncertainty.md``);
- structure 3, the per-mode intervals (Eq. 5), discrete and continuous.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from ..interval._display import Display
from ..interval.family import AffineFamily
from .continuous import bilinear_deltas, frequency_scales
from .structures import (
    structure1_family,
    structure2_family,
    structure2_singular_values,
    structure3_modes,
)

if TYPE_CHECKING:
    from ..identify.nominal import NominalModel
    from ..realize.points import PointRealizations

__all__ = ["StructureFamilies", "build_families"]


@dataclass(frozen=True, repr=False)
class StructureFamilies(Display):
    """The paper's interval models of one run.

    Attributes
    ----------
    families : dict of str to AffineFamily
        ``discrete_structure1``, ``discrete_structure2``, ``continuous_structure1``,
        ``continuous_structure2``.
    singular_values : dict
        Structure 2: ``{name: (numerator, denominator)}`` singular values of ``Delta_n`` and
        ``Delta_d`` (Eq. 25), padded with zeros to the basis size (Table 2 of the paper).
    structure3 : dict
        ``{"discrete": ..., "continuous": ...}`` per-mode intervals
        (:func:`~intervalsysid.families.structures.structure3_modes`).
    p_s0 : ndarray
        The continuous nominal parameters (Eq. 29-30).
    den_scale, num_scale : ndarray
        The frequency scaling of the continuous coefficients.
    """

    families: dict[str, AffineFamily]
    singular_values: dict[str, tuple[NDArray[np.float64], NDArray[np.float64]]]
    structure3: dict[str, Any]
    p_s0: NDArray[np.float64]
    den_scale: NDArray[np.float64]
    num_scale: NDArray[np.float64]

    @property
    def continuous_nominal(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``(numerator, denominator)`` of the continuous nominal model, descending powers."""
        fam = self.families["continuous_structure1"]
        return fam.numerator.nominal, fam.denominator.nominal

    def summary(self) -> str:
        """A few lines for a terminal or a notebook."""
        lines = [f"{len(self.families)} families: {', '.join(self.families)}"]
        if "discrete_structure2" in self.singular_values:
            sv = self.singular_values["discrete_structure2"][1]
            lines.append(
                "structure 2 singular values of Delta_d: " + " ".join(f"{v:.2e}" for v in sv)
            )
        modes = self.structure3.get("discrete", {}).get("modes", [])
        lines.append(f"structure 3: {len(modes)} modes")
        return "\n".join(lines)

    def __repr__(self) -> str:
        return f"<StructureFamilies: {self.summary().splitlines()[0]}>"


def build_families(realizations: PointRealizations, nominal: NominalModel) -> StructureFamilies:
    """Structures 1-3, discrete and continuous, from the realized models.

    Examples
    --------
    >>> from intervalsysid.examples import minimast
    >>> from intervalsysid.pipeline import IdentifySettings, UncertaintySettings, quantify
    >>> res = quantify(minimast.generate(seed=0).data, IdentifySettings(6, num_degree=5),
    ...                UncertaintySettings(bound=5e-8, bootstrap=0), analyze=False)
    >>> fams = build_families(res.realizations, res.nominal)
    >>> list(fams.families)  # doctest: +NORMALIZE_WHITESPACE
    ['discrete_structure1', 'discrete_structure2', 'continuous_structure1',
     'continuous_structure2']
    >>> name = "discrete_structure2"
    >>> fams.families[name].to_dict() == res.families[name].to_dict()
    True
    """
    dt = nominal.dt
    m = nominal.order
    M = nominal.num_degree
    p0 = nominal.parameters()
    num0 = nominal.num[0, 0]
    den0 = nominal.den
    dp = realizations.delta_p
    fams = {
        "discrete_structure1": structure1_family(dp, num0, den0, "z", dt),
        "discrete_structure2": structure2_family(dp, num0, den0, "z", dt),
    }
    p_s0, dps = bilinear_deltas(dp, p0, m, M, dt)  # Eq. 29-30
    num_s0 = p_s0[m:]
    den_s0 = np.concatenate([[1.0], p_s0[:m]])
    fams["continuous_structure1"] = structure1_family(dps, num_s0, den_s0, "s", None)
    _, cd, cn = frequency_scales(den_s0, num_s0.size)
    fams["continuous_structure2"] = structure2_family(
        dps, num_s0, den_s0, "s", None, den_scale=cd, num_scale=cn
    )
    singular = {
        "discrete_structure2": structure2_singular_values(dp, m),
        "continuous_structure2": structure2_singular_values(dps, m, cd, cn),
    }
    s3 = {
        "discrete": structure3_modes(p0[None, :] + dp, p0, m, "z", dt),
        "continuous": structure3_modes(p_s0[None, :] + dps, p_s0, m, "s", None),
    }
    return StructureFamilies(fams, singular, s3, p_s0, np.asarray(cd), np.asarray(cn))
