"""Interval models built from the realized parameter errors (structures 1-3, continuous).

The stage :func:`~intervalsysid.families.build.build_families` builds them all; the
calibrated family (:mod:`~intervalsysid.families.calibrated`) and the nonparametric bound
(:mod:`~intervalsysid.families.bound`) are stages of their own.
"""

from .continuous import (
    bilinear_deltas,
    bilinear_map_matrix,
    continuous_parameters,
    discrete_parameters,
)
from .structures import (
    box_family,
    family_dict,
    parameter_contains,
    parameter_coordinates,
    parameter_membership,
    structure1_family,
    structure2_family,
    structure2_singular_values,
    structure3_modes,
)

__all__ = [
    "bilinear_deltas",
    "bilinear_map_matrix",
    "box_family",
    "continuous_parameters",
    "discrete_parameters",
    "family_dict",
    "parameter_contains",
    "parameter_coordinates",
    "parameter_membership",
    "structure1_family",
    "structure2_family",
    "structure2_singular_values",
    "structure3_modes",
]
