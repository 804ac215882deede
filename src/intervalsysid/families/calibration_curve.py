"""A calibration curve: the calibrated family sized at several levels from one bootstrap.

A calibrated family (:mod:`~intervalsysid.families.calibrated`) is a box about the nominal
parameters whose shape (principal axes and RMS spread of the bootstrap deviations) does not
depend on the level asked for: only its factor ``k`` does, the finite-sample-rank quantile
of a set of *calibration ratios* (the double bootstrap's: how far ``p0`` lies in units of
each redrawn record's own box; leave-one-out's: how far each held-out draw lies).  So one
run's draws size the family at every level at once: at level ``L`` the box holds the
actual parameters when their own ratio, the smallest factor of the same box that holds
them (:func:`box_ratio`), is at most ``k(L)`` (:func:`level_factors`).  Over many runs,
:func:`calibration_curve` gives the delivered coverage at each stated level with its Monte
Carlo standard error ``sqrt(c (1 - c) / n)``.

The ratios of a run come from its draws by the rule that sized it
(:func:`calibration_ratios`, checked to give the run's own factor back at its level), so
the curve can be measured with any rule ``studies/coverage.py --calibration`` offers.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError
from .calibrated import _loo_ratios, _quantile_factor, double_ratios
from .continuous import bilinear_deltas, frequency_scales
from .structures import parameter_coordinates

if TYPE_CHECKING:
    from ..interval.family import AffineFamily
    from ..interval.mimo import MIMOFamily
    from ..multichannel import MultichannelResult
    from ..results import QuantifyResult

__all__ = [
    "CalibrationCurve",
    "box_ratio",
    "calibration_curve",
    "calibration_ratios",
    "double_ratios",
    "level_factors",
    "matrix_box_ratio",
    "matrix_calibration_ratios",
    "rank_coverage",
]


def _levels(levels: ArrayLike) -> NDArray[np.float64]:
    lv = np.atleast_1d(np.asarray(levels, dtype=float))
    if lv.ndim != 1 or not lv.size or not np.all((lv > 0.0) & (lv < 1.0)):
        raise InputError(
            f"coverage levels {levels!r} must be strictly between 0 and 1 (e.g. 0.8 0.95)"
        )
    return lv


def level_factors(ratios: ArrayLike, levels: ArrayLike) -> NDArray[np.float64]:
    """The factor ``k`` at each level: the finite-sample-rank quantile of the ratios.

    The ``ceil(L (n + 1))``-th smallest of the ``n`` ratios (the largest when there are too
    few for the level), as the calibrated family's rules take it.

    Parameters
    ----------
    ratios : array_like
        One run's calibration ratios.
    levels : array_like
        Stated coverage levels, each in (0, 1).

    Returns
    -------
    ndarray
        ``k`` per level.

    Examples
    --------
    >>> level_factors(np.arange(1.0, 41.0), [0.8, 0.9, 0.95, 0.99]).tolist()
    [33.0, 37.0, 39.0, 40.0]
    """
    r = np.asarray(ratios, dtype=float).ravel()
    if not r.size:
        raise InputError("no calibration ratios to set a factor from")
    return np.array([_quantile_factor(r, float(lv))[0] for lv in _levels(levels)])


def rank_coverage(n: int, levels: ArrayLike) -> NDArray[np.float64]:
    """The coverage the finite-sample rank promises with ``n`` exchangeable ratios.

    A new ratio from the same distribution falls at or below the ``j``-th smallest of
    ``n`` with probability ``j / (n + 1)``, ``j = min(ceil(L (n + 1)), n)``: a level above
    ``n / (n + 1)`` cannot be promised (0.99 needs at least 99 ratios; with the double
    bootstrap's default 40, it gets ``40 / 41 = 0.976``).

    Examples
    --------
    >>> np.round(rank_coverage(40, [0.8, 0.9, 0.95, 0.99]), 4).tolist()
    [0.8049, 0.9024, 0.9512, 0.9756]
    >>> np.round(rank_coverage(100, [0.99]), 4).tolist()
    [0.9901]
    """
    n = int(n)
    if n < 1:
        raise InputError("the rank needs at least one ratio")
    lv = _levels(levels)
    # As _quantile_factor: index ceil(L (n + 1)) - 1, clipped to the ratios there are.
    j = np.clip(np.ceil(lv * (n + 1)).astype(int), 1, n)
    return j / (n + 1)


def calibration_ratios(result: QuantifyResult) -> dict[str, NDArray[np.float64]]:
    """A run's calibration ratios, discrete and continuous, by the rule that sized it.

    The same draws and scalings as :func:`~intervalsysid.families.calibrated.calibrate`:
    the double bootstrap's second level (:func:`double_ratios`) or the leave-one-out
    ratios of the draws; for the continuous family, mapped by the bilinear transform and
    frequency-scaled.

    Raises
    ------
    InputError
        A run without calibrated families, a rule this function does not know, or ratios
        that do not give the run's own factor back at its level (the rule changed: this
        function must follow it).

    Examples
    --------
    >>> from dataclasses import replace
    >>> from intervalsysid.examples.demo import example_run
    >>> from intervalsysid.families.calibrated import calibrate
    >>> from intervalsysid.settings import UncertaintySettings
    >>> res = example_run()
    >>> cal = calibrate(res.data, res.nominal, res.structures,
    ...                 UncertaintySettings(bootstrap=20, calibration="loo", jobs=1))
    >>> ratios = calibration_ratios(replace(res, calibrated=cal))
    >>> sorted(ratios), ratios["discrete_calibrated"].shape
    (['continuous_calibrated', 'discrete_calibrated'], (20,))
    """
    cal = result.calibrated
    if cal is None:
        raise InputError("the run has no calibrated families (bootstrap 0)")
    draws = cal.bootstrap
    nominal = result.nominal
    p0 = nominal.parameters()
    m = nominal.order
    dt = result.data.dt
    st = result.structures

    def to_s(rows: NDArray[np.float64]) -> NDArray[np.float64]:
        deltas = bilinear_deltas(np.atleast_2d(rows) - p0, p0, m, nominal.num_degree, dt)[1]
        return st.p_s0[None, :] + deltas

    n_num = p0.size - m
    spaces = {
        "discrete_calibrated": (np.atleast_2d, p0, np.ones(m), np.ones(n_num)),
        "continuous_calibrated": (to_s, st.p_s0, st.den_scale, st.num_scale),
    }
    out: dict[str, NDArray[np.float64]] = {}
    for name, (space, centre, cd, cn) in spaces.items():
        how = cal.calibration[name]
        if how.bias_rule != "rms":
            # box_ratio scales the box about p0, which is the rms rule's box at every level.
            raise InputError(
                f"{name}: the calibration curve follows the rms bias rule, not "
                f"'{how.bias_rule}' (studies/bias_rules.py sizes every rule at every level)"
            )
        if how.method == "double bootstrap":
            inner, inner_of = draws.second_level()
            if inner is None or inner_of is None:
                raise InputError(f"{name}: a double bootstrap without its second level")
            ratios = double_ratios([space(r) for r in inner], space(inner_of), centre, m, cd, cn)
        elif how.method == "leave-one-out":
            dev = space(draws.parameters) - centre[None, :]
            ratios = _loo_ratios([dev[:, :m] / cd, dev[:, m:] / cn])
        else:
            raise InputError(f"{name}: no calibration curve for the rule '{how.method}'")
        k = level_factors(ratios, [how.level])[0]
        if not np.isclose(k, how.factor, rtol=1e-9, atol=0.0):
            raise InputError(
                f"{name}: the {how.method} ratios give k = {k:.6g} at level {how.level:g}, "
                f"the run's family has k = {how.factor:.6g}: calibration_ratios no longer "
                "follows the rule"
            )
        out[name] = ratios
    return out


def box_ratio(family: AffineFamily, truth: ArrayLike, factor: float) -> float:
    """The smallest factor of a calibrated family's box that holds ``truth``.

    The family's bounds are ``factor`` times its spreads; the box of the same axes at a
    factor ``k'`` holds ``truth`` exactly when ``box_ratio(...) <= k'``.  A coordinate along
    an axis without a spread (a structural constraint, zero bound) must be zero to within
    rounding, as in :func:`~intervalsysid.families.structures.parameter_membership`;
    otherwise no factor holds ``truth`` (``inf``).

    Examples
    --------
    >>> from intervalsysid.families.calibrated import calibrated_family
    >>> rng = np.random.default_rng(1)
    >>> draws = np.array([0.5, 0.2]) + 0.01 * rng.standard_normal((200, 2))
    >>> fam, cal = calibrated_family(draws, [0.5, 0.2], order=1, dt=1.0, level=0.9)
    >>> from intervalsysid.families.structures import parameter_contains
    >>> [(box_ratio(fam, p, cal.factor) <= cal.factor, parameter_contains(fam, p))
    ...  for p in ([0.505, 0.2], [0.55, 0.2])]
    [(True, True), (False, False)]
    >>> box_ratio(fam, [0.5, 0.2], cal.factor)
    0.0
    """
    a, b = parameter_coordinates(family, truth)
    return _ratio_in_box(((b, family.denominator), (a, family.numerator)), factor)


def _ratio_in_box(blocks: Any, factor: float) -> float:
    """``factor`` times the largest ``|coordinate| / bound`` over the blocks' coordinates
    (``inf`` where an axis without a spread has a coordinate beyond rounding)."""
    eps = np.finfo(float).eps
    parts = []
    for c, blk in blocks:
        slack = 8 * eps * float(np.max(np.abs(blk.nominal), initial=0.0))
        bound = np.where(c > 0, blk.upper, -blk.lower)
        small = np.abs(c) <= slack
        free = bound > 0
        if np.any(~free & ~small):
            return float("inf")
        with np.errstate(divide="ignore", invalid="ignore"):
            parts.append(np.where(free & ~small, np.abs(c) / np.where(free, bound, 1.0), 0.0))
    scale = np.concatenate(parts)
    return float(factor) * float(np.max(scale, initial=0.0))


def matrix_box_ratio(family: MIMOFamily, truth: ArrayLike, factor: float) -> float:
    """:func:`box_ratio` for a ``q x r`` calibrated family (the stacked parameter vector
    of :func:`~intervalsysid.families.matrix.matrix_parameter_membership`): the smallest
    factor of its box that holds ``truth`` (``inf`` off the family's span).

    Examples
    --------
    >>> from intervalsysid.families.matrix import matrix_calibrated_family
    >>> rng = np.random.default_rng(0)
    >>> p0 = np.array([-0.9, 0.1, 0.2])
    >>> draws = p0 + 0.01 * rng.standard_normal((60, 3))
    >>> fam, cal = matrix_calibrated_family(draws, p0, 1, (2, 1, 1), ["u"], ["a", "b"],
    ...                                     "z", 1.0, 0.9)
    >>> matrix_box_ratio(fam, p0, cal["factor"])
    0.0
    >>> from intervalsysid.families.matrix import matrix_parameter_membership
    >>> p = p0 + [0.0, 0.05, 0.0]
    >>> (matrix_box_ratio(fam, p, cal["factor"]) <= cal["factor"]) == all(
    ...     matrix_parameter_membership(fam, p))
    True
    """
    from .matrix import matrix_parameter_coordinates

    (b, den_span), (a, num_span) = matrix_parameter_coordinates(family, truth)
    if not (den_span and num_span):
        return float("inf")
    return _ratio_in_box(((b, family.denominator), (a, family.numerator)), factor)


def matrix_calibration_ratios(result: MultichannelResult) -> dict[str, NDArray[np.float64]]:
    """:func:`calibration_ratios` of a multi-channel run: the ratios, discrete and
    continuous, of the rule that sized its calibrated families (the denominator and every
    channel's numerator in blocks of their own, as
    :func:`~intervalsysid.families.matrix.matrix_calibrated_family` sizes them), checked to
    give the run's own factors back.

    Raises
    ------
    InputError
        A run without calibrated families, or ratios that miss the run's factor.

    Examples
    --------
    >>> from intervalsysid.examples.demo import modal_demo
    >>> from intervalsysid.settings import BenchmarkSettings, UncertaintySettings
    >>> run = modal_demo(BenchmarkSettings(samples=2048), analyze=False,
    ...                  unc=UncertaintySettings(bootstrap=20, calibration="loo", jobs=1))
    >>> ratios = matrix_calibration_ratios(run.result)
    >>> sorted(ratios), ratios["discrete_calibrated"].shape
    (['continuous_calibrated', 'discrete_calibrated'], (20,))
    """
    from .matrix import matrix_bilinear_deltas, matrix_continuous_parameters

    draws = result.bootstrap
    if draws is None or not result.calibration:
        raise InputError("the run has no calibrated families (bootstrap 0)")
    nominal = result.nominal
    m, M = nominal.order, nominal.num_degree
    q, r = nominal.num.shape[:2]
    p0 = nominal.parameters()
    ps0 = matrix_bilinear_deltas(np.zeros((1, p0.size)), p0, m, M, q * r, nominal.dt)[0]
    n1, n1_s = M + 1, (ps0.size - m) // (q * r)
    _, cd_s, cn_s = frequency_scales(np.concatenate([[1.0], ps0[:m]]), n1_s)

    def to_s(rows: NDArray[np.float64]) -> NDArray[np.float64]:
        return matrix_continuous_parameters(rows, p0, m, M, q * r, nominal.dt)

    spaces = {
        "discrete_calibrated": (np.atleast_2d, p0, np.ones(m), np.ones(q * r * n1), n1),
        "continuous_calibrated": (to_s, ps0, cd_s, np.tile(cn_s, q * r), n1_s),
    }
    out: dict[str, NDArray[np.float64]] = {}
    for name, (space, centre, cd, cn, size) in spaces.items():
        how = result.calibration[name]
        if how["method"] == "double bootstrap":
            inner, inner_of = draws.second_level()
            if inner is None or inner_of is None:
                raise InputError(f"{name}: a double bootstrap without its second level")
            ratios = double_ratios(
                [space(x) for x in inner], space(inner_of), centre, m, cd, cn, q * r
            )
        else:
            dev = space(draws.parameters) - centre[None, :]
            dd, dn = dev[:, :m] / cd, dev[:, m:] / cn
            blocks = [dn[:, e * size : (e + 1) * size] for e in range(q * r)]
            ratios = _loo_ratios([dd, *blocks])
        k = level_factors(ratios, [how["level"]])[0]
        if not np.isclose(k, how["factor"], rtol=1e-9, atol=0.0):
            raise InputError(
                f"{name}: the {how['method']} ratios give k = {k:.6g} at level "
                f"{how['level']:g}, the run's family has k = {how['factor']:.6g}: "
                "matrix_calibration_ratios no longer follows the rule"
            )
        out[name] = ratios
    return out


@dataclass(frozen=True)
class CalibrationCurve:
    """Delivered against stated coverage over many runs.

    Attributes
    ----------
    levels : tuple of float
        Stated levels.
    coverage : tuple of float
        Share of runs whose box at each level held the truth.
    standard_error : tuple of float
        Monte Carlo standard error of each share, ``sqrt(c (1 - c) / runs)``.
    promised : tuple of float
        What the finite-sample rank promises with the runs' numbers of ratios (their mean
        :func:`rank_coverage`): the curve's target were the ratios exchangeable with the
        truth's.
    median_factor : tuple of float
        Median ``k`` over runs at each level.
    needed_factor : tuple of float
        The ``L`` quantile of the truth's ratios over the runs: the one factor that, in
        every run, would have held the truth in a share ``L`` of them (against
        ``median_factor``, how far the rule's factors fall short or exceed).
    runs : int
    """

    levels: tuple[float, ...]
    coverage: tuple[float, ...]
    standard_error: tuple[float, ...]
    promised: tuple[float, ...]
    median_factor: tuple[float, ...]
    needed_factor: tuple[float, ...]
    runs: int

    def to_dict(self) -> dict[str, Any]:
        """Plain lists, as the studies save them."""
        return {
            "levels": list(self.levels),
            "coverage": list(self.coverage),
            "standard_error": list(self.standard_error),
            "promised": list(self.promised),
            "median_factor": list(self.median_factor),
            "needed_factor": list(self.needed_factor),
            "runs": self.runs,
        }


def calibration_curve(
    truth_ratios: ArrayLike, ratios: Sequence[ArrayLike], levels: ArrayLike
) -> CalibrationCurve:
    """The calibration curve of many runs, each sized at every level from its own ratios.

    Parameters
    ----------
    truth_ratios : array_like
        Per run, :func:`box_ratio` of the truth (the smallest factor that holds it).
    ratios : sequence of array_like
        Per run, its calibration ratios (:func:`calibration_ratios`; their numbers may
        differ between runs).
    levels : array_like
        Stated levels.

    Returns
    -------
    CalibrationCurve
        Run ``i`` holds the truth at level ``L`` when ``truth_ratios[i] <= k_i(L)``
        (:func:`level_factors`, with the same relative tolerance ``1e-12`` as the
        membership test).

    Examples
    --------
    Ratios exchangeable with the truth's deliver the rank's promise:

    >>> rng = np.random.default_rng(0)
    >>> runs = 4000
    >>> curve = calibration_curve(np.abs(rng.standard_normal(runs)),
    ...                           np.abs(rng.standard_normal((runs, 40))), [0.8, 0.95])
    >>> np.round(curve.promised, 3).tolist()
    [0.805, 0.951]
    >>> bool(np.all(np.abs(np.subtract(curve.coverage, curve.promised))
    ...             < 3 * np.array(curve.standard_error)))
    True
    """
    lv = _levels(levels)
    truth = np.asarray(truth_ratios, dtype=float).ravel()
    if truth.size != len(ratios):
        raise InputError(f"{truth.size} truth ratios for {len(ratios)} runs of ratios")
    if not truth.size:
        raise InputError("a calibration curve needs at least one run")
    factors = np.array([level_factors(r, lv) for r in ratios]).reshape(truth.size, lv.size)
    promised = np.mean([rank_coverage(np.size(r), lv) for r in ratios], axis=0)
    inside = truth[:, None] <= factors * (1.0 + 1e-12)
    c = inside.mean(axis=0)
    se = np.sqrt(c * (1.0 - c) / truth.size)
    return CalibrationCurve(
        levels=tuple(float(x) for x in lv),
        coverage=tuple(float(x) for x in c),
        standard_error=tuple(float(x) for x in se),
        promised=tuple(float(x) for x in promised),
        median_factor=tuple(float(x) for x in np.median(factors, axis=0)),
        needed_factor=tuple(float(x) for x in np.quantile(truth, lv, method="inverted_cdf")),
        runs=int(truth.size),
    )
