"""Per-frequency realizations: the least-squares realization ``R`` and Eq. 12-19."""

from .._deprecated import aliases
from .lsfit import (
    WEIGHTINGS,
    RealizationProblem,
    realization_problem,
    realize,
    realize_at_points,
    realize_at_points_full,
)
from .points import PointRealizations, realize_chosen_points, realize_points

__all__ = [
    "WEIGHTINGS",
    "PointRealizations",
    "RealizationProblem",
    "realization_problem",
    "realize",
    "realize_at_points",
    "realize_at_points_full",
    "realize_chosen_points",
    "realize_points",
]

__getattr__ = aliases(
    __name__,
    {
        "PointRealisations": "PointRealizations",
        "RealisationProblem": "RealizationProblem",
        "realisation_problem": "realization_problem",
        "realise": "realize",
        "realise_chosen_points": "realize_chosen_points",
        "realise_points": "realize_at_points",
        "realise_points_full": "realize_at_points_full",
    },
    globals(),
)
