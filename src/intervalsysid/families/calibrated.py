"""A calibrated interval family from bootstrap draws of the identification.

The paper's families are per-frequency sensitivities of an exact fit; they say nothing of
how far the identified model may be from the system.  The bootstrap draws ``p*_b`` of
:mod:`intervalsysid.identify.bootstrap` do: their spread around ``p0`` estimates the
spread of ``p0`` around the system's ``p``.  The calibrated family is::

    p0 + U_d b (denominator), n0 + U_n a (numerator),
    |b_i| <= k s_i,   |a_j| <= k t_j,

with ``U_d``, ``U_n`` the principal axes of the draws' deviations ``p*_b - p0``
(numerator and denominator separately), ``s_i``, ``t_j`` the root-mean-square deviation
along each axis (about ``p0``, so a bias of the estimator widens the box), and one factor
``k`` for all axes, chosen from evidence: **leave-one-out** on the draws.  For each draw
``j`` the axes and spreads are recomputed without it and ``r_j`` is the smallest ``k``
whose box holds it; ``k`` is the ``level`` quantile of the ``r_j`` (the smallest value with
at least ``level`` of the held-out draws inside), so that the stated level is the share of
new draws the box holds *jointly* in all coordinates.  The box is symmetric about ``p0``,
so the nominal model is a member.
"""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import Executor
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError
from ..identify.bootstrap import BootstrapDraws, bootstrap_nominal
from ..interval._display import Display
from ..interval.family import AffineFamily, AffinePolynomial
from ..settings import UncertaintySettings
from .calibrated_modes import calibrated_modes
from .continuous import bilinear_deltas

if TYPE_CHECKING:
    from ..data import IOData
    from ..identify.nominal import NominalModel
    from .build import StructureFamilies

__all__ = [
    "BIAS_RULES",
    "CalibratedFamilies",
    "Calibration",
    "calibrate",
    "calibrated_family",
    "double_factor",
    "double_ratios",
    "loo_factor",
    "size_calibrated",
]

BIAS_RULES = ("rms", "correct", "widen")
"""How a calibrated box treats the bootstrap's estimate of the estimator's bias ``b``, the
mean of the draws' deviations from the estimate (docs/calibration.md):

- ``rms``: centred on the estimate, widths from the RMS deviation about it (a bias only
  widens the box);
- ``correct``: centred on the estimate minus ``b`` (the bias-corrected estimate), widths
  from the standard deviation, and extended to hold the estimate itself (the nominal model
  stays a member);
- ``widen``: centred on the estimate, each half-width ``k`` standard deviations plus the
  bias along that axis."""


@dataclass(frozen=True)
class Calibration:
    """How a calibrated family was sized.

    Attributes
    ----------
    level : float
        Joint coverage asked for.
    factor : float
        ``k``.
    draws : int
        Bootstrap draws used.
    loo_coverage : float
        Share of held-out draws inside at ``k`` (>= ``level`` for the leave-one-out rule).
    rule : str
    method : str
        ``"leave-one-out"`` or ``"double bootstrap"``.
    double_coverage : float or None
        Double bootstrap: share of the redrawn records whose own box holds ``p0`` at ``k``.
    bias_rule : str
        One of :data:`BIAS_RULES`.
    bias_to_spread : float
        The largest ratio, over the box's axes, of the bootstrap's bias estimate to the
        draws' standard deviation along that axis.
    """

    level: float
    factor: float
    draws: int
    loo_coverage: float
    rule: str
    method: str = "leave-one-out"
    double_coverage: float | None = None
    bias_rule: str = "rms"
    bias_to_spread: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        return {
            "method": self.method,
            "level": self.level,
            "factor": self.factor,
            "draws": self.draws,
            "loo_coverage": self.loo_coverage,
            "double_coverage": self.double_coverage,
            "rule": self.rule,
            "bias_rule": self.bias_rule,
            "bias_to_spread": self.bias_to_spread,
        }


def _axes(dev: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Principal axes (columns) of deviations (rows) and the RMS along each."""
    n = dev.shape[1]
    if dev.shape[0] == 0 or not np.any(dev):
        return np.eye(n), np.zeros(n)
    # All n axes even with fewer draws than coefficients (then some have no spread).
    Vt = np.linalg.svd(dev, full_matrices=dev.shape[0] < n)[2]
    U = Vt.T
    # Deterministic signs: the largest entry of each axis positive.
    pivot = np.argmax(np.abs(U), axis=0)
    U = U * np.sign(U[pivot, np.arange(n)])[None, :]
    rms = np.sqrt(np.mean((dev @ U) ** 2, axis=0))
    return U, rms


_STRUCTURAL = 1e-9
"""Axes whose spread is below this fraction of the block's largest carry none: a structural
constraint of the model class (e.g. the zero at s = 2/T that the bilinear map gives every
strictly proper discrete model), which holds for the system too; they get a zero bound
and do not enter the ratios."""


def _ratio(x: NDArray[np.float64], U: NDArray[np.float64], rms: NDArray[np.float64]) -> float:
    """The smallest ``k`` with ``|U^T x| <= k rms`` along the axes that have a spread."""
    if not rms.size or not np.any(rms > 0):
        return 0.0
    spread = rms > _STRUCTURAL * np.max(rms)
    c = np.abs(x @ U)[spread]
    return float(np.max(c / rms[spread]))


def _box(
    dev: NDArray[np.float64], bias: str = "rms"
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """The box of deviations ``dev`` (rows, about the estimate) under a bias rule: its axes
    (columns), the spread along each and the bias estimate along each (zero for ``rms``)."""
    if bias == "rms":
        U, spread = _axes(dev)
        return U, spread, np.zeros(U.shape[1])
    b = dev.mean(axis=0) if dev.shape[0] else np.zeros(dev.shape[1])
    U, spread = _axes(dev - b[None, :])
    return U, spread, b @ U


def _box_ratio(
    x: NDArray[np.float64],
    U: NDArray[np.float64],
    spread: NDArray[np.float64],
    c: NDArray[np.float64],
    bias: str = "rms",
) -> float:
    """The smallest ``k`` whose box (see :func:`_box`) holds the deviation ``x``."""
    if bias == "rms":
        return _ratio(x, U, spread)
    if bias == "correct":
        # Centred on -b: |U^T (x + b)| <= k s.
        return _ratio(x + U @ c, U, spread)
    if not spread.size or not np.any(spread > 0):
        return 0.0
    keep = spread > _STRUCTURAL * np.max(spread)
    excess = np.maximum(np.abs(x @ U)[keep] - np.abs(c[keep]), 0.0)
    return float(np.max(excess / spread[keep]))


def _box_bounds(
    k: float, spread: NDArray[np.float64], c: NDArray[np.float64], bias: str
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Lower and upper bounds of the box's coordinates at factor ``k``."""
    spread = spread.copy()
    if spread.size and np.max(spread) > 0:  # structural axes: no spread, no bound
        structural = spread <= _STRUCTURAL * np.max(spread)
        spread[structural] = 0.0
        c = np.where(structural, 0.0, c)
    if bias == "correct":
        # Extended to hold 0, the estimate itself: the nominal model stays a member.
        return np.minimum(-c - k * spread, 0.0), np.maximum(-c + k * spread, 0.0)
    if bias == "widen":
        half = k * spread + np.abs(c)
        return -half, half
    return -k * spread, k * spread


def _bias_rule(bias: str) -> str:
    if bias not in BIAS_RULES:
        raise InputError(f"unknown bias rule '{bias}': use --bias-rule {', '.join(BIAS_RULES)}")
    return bias


def _loo_ratios(deviations: list[NDArray[np.float64]], bias: str = "rms") -> NDArray[np.float64]:
    B = deviations[0].shape[0]
    ratios = np.zeros(B)
    for j in range(B):
        keep = np.arange(B) != j
        r = 0.0
        for dev in deviations:
            U, spread, c = _box(dev[keep], bias)
            r = max(r, _box_ratio(dev[j], U, spread, c, bias))
        ratios[j] = r
    return ratios


def _quantile_factor(ratios: NDArray[np.float64], level: float) -> tuple[float, float]:
    """The ``ceil(level (n + 1))``-th smallest of ``n`` ratios.

    A new ratio from the same distribution falls below the ``j``-th smallest of ``n`` with
    probability ``j / (n + 1)``: the plain ``ceil(level n)``-th would give 92.7 % instead of
    95 % with 40 ratios (the finite-sample rank of conformal prediction).  With too few
    ratios for the level, the largest is used.
    """
    r = np.sort(np.asarray(ratios, dtype=float))
    rank = int(np.ceil(level * (r.size + 1))) - 1
    k = float(r[min(max(rank, 0), r.size - 1)])
    return k, float(np.mean(r <= k))


def double_ratios(
    inner: list[NDArray[np.float64]],
    inner_of: ArrayLike | None,
    p0: NDArray[np.float64],
    order: int,
    den_scale: NDArray[np.float64],
    num_scale: NDArray[np.float64],
    channels: int = 1,
    bias: str = "rms",
) -> NDArray[np.float64]:
    """The double bootstrap's ratios: per redrawn record with a second level, the smallest
    factor of the box its own redraws build around its estimate (``bias`` rule) that holds
    ``p0``, the truth of the redrawn records.

    The box has its own principal axes for the denominator and for the numerator, or, with
    ``channels > 1`` (a ``q x r`` model, ``channels = q r``), for each channel's numerator
    (the numerator coefficients then fall into ``channels`` equal consecutive blocks, as in
    :func:`~intervalsysid.families.matrix.matrix_calibrated_family`).  Records with fewer
    than two second-level redraws are left out.

    Examples
    --------
    >>> p0 = np.array([0.5, 0.2])
    >>> centre = p0 + np.array([0.02, 0.0])  # a redrawn record's estimate
    >>> rows = centre + np.array([[0.01, 0.01], [-0.01, -0.01], [0.01, -0.01], [-0.01, 0.01]])
    >>> double_ratios([rows], [centre], p0, 1, np.ones(1), np.ones(1)).round(6).tolist()
    [2.0]
    """
    bias = _bias_rule(bias)
    centres = np.atleast_2d(np.asarray(inner_of, dtype=float))
    m = int(order)
    width = (centres.shape[1] - m) // int(channels)
    blocks = [(slice(0, m), den_scale)] + [
        (slice(m + e * width, m + (e + 1) * width), num_scale[e * width : (e + 1) * width])
        for e in range(int(channels))
    ]
    ratios = []
    for rows, c in zip(inner, centres, strict=True):
        rows = np.atleast_2d(rows)
        if rows.shape[0] < 2:
            continue
        dev = rows - c[None, :]
        x = p0 - c
        r = 0.0
        for blk, scale in blocks:
            U, spread, cb = _box(dev[:, blk] / scale, bias)
            r = max(r, _box_ratio(x[blk] / scale, U, spread, cb, bias))
        ratios.append(r)
    return np.array(ratios)


def double_factor(
    inner: list[NDArray[np.float64]],
    inner_of: ArrayLike | None,
    p0: NDArray[np.float64],
    order: int,
    level: float,
    den_scale: NDArray[np.float64],
    num_scale: NDArray[np.float64],
    channels: int = 1,
    bias: str = "rms",
) -> tuple[float, float]:
    """Double-bootstrap factor: the ``level`` quantile of :func:`double_ratios`.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> p0 = np.array([0.5, 0.2])
    >>> centres = p0 + 0.01 * rng.standard_normal((30, 2))
    >>> inner = [c + 0.01 * rng.standard_normal((20, 2)) for c in centres]
    >>> k, coverage = double_factor(inner, centres, p0, 1, 0.9, np.ones(1), np.ones(1))
    >>> bool(k > 0), bool(coverage >= 0.9)
    (True, True)
    """
    ratios = double_ratios(inner, inner_of, p0, order, den_scale, num_scale, channels, bias)
    if len(ratios) < 10:
        raise InputError(
            f"only {len(ratios)} redraws carry a second level: too few to set the double-"
            "bootstrap factor; raise --calibration-draws"
        )
    return _quantile_factor(ratios, level)


def loo_factor(
    deviations: list[NDArray[np.float64]], level: float, bias: str = "rms"
) -> tuple[float, float]:
    """Leave-one-out factor ``k`` for blocks of deviations (rows = draws) sized jointly.

    Parameters
    ----------
    deviations : list of ndarray
        One ``(B, n_i)`` array per independently rotated block (e.g. denominator and
        numerator); a draw is inside when it is inside every block's box.
    level : float
    bias : str
        One of :data:`BIAS_RULES`.

    Returns
    -------
    factor, loo_coverage : float

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> k, cov = loo_factor([rng.standard_normal((400, 1))], 0.95)
    >>> 1.8 < k < 2.2, cov >= 0.95
    (True, True)
    """
    return _quantile_factor(_loo_ratios(deviations, _bias_rule(bias)), level)


def calibrated_family(
    parameters: ArrayLike,
    p0: ArrayLike,
    order: int,
    domain: str = "z",
    dt: float | None = None,
    level: float = 0.95,
    den_scale: ArrayLike | None = None,
    num_scale: ArrayLike | None = None,
    inner: list[NDArray[np.float64]] | None = None,
    inner_of: ArrayLike | None = None,
    bias: str = "rms",
) -> tuple[AffineFamily, Calibration]:
    """The calibrated family of bootstrap draws ``parameters`` (rows, Eq. 16 order).

    ``den_scale``/``num_scale`` take the principal axes in scaled coefficients (the
    frequency-scaled continuous model, as for structure 2); the basis polynomials are then
    ``scale * axis`` in the model's own coefficients.

    With ``inner`` (the second level of a double bootstrap: for draw ``j`` with parameters
    ``inner_of[j]``, the parameters of its own redraws), ``k`` is set instead by how often
    the box a redrawn record would build around *its* estimate holds the *original*
    ``p0``, the truth of the redraws: ``r_j`` is the smallest factor of the box from
    ``inner[j]`` (axes and RMS about ``inner_of[j]``) that holds ``p0``, and ``k`` the
    ``level`` quantile of the ``r_j``.  This sees what leave-one-out cannot: that the
    spread a single record's bootstrap shows may be smaller than the spread of estimates
    across records.

    ``bias`` (:data:`BIAS_RULES`) says how the box treats the bootstrap's estimate of the
    estimator's bias; every rule is calibrated the same way, by the ratios of its own box.

    Raises
    ------
    InputError
        A level outside (0, 1), too few draws, or an unknown bias rule.

    Examples
    --------
    >>> rng = np.random.default_rng(1)
    >>> draws = np.array([0.5, 0.2]) + 0.01 * rng.standard_normal((200, 2))
    >>> fam, cal = calibrated_family(draws, [0.5, 0.2], order=1, dt=1.0, level=0.9)
    >>> fam.denominator.nominal.tolist(), round(cal.loo_coverage, 2) >= 0.9
    ([1.0, 0.5], True)
    """
    lv = float(level)
    if not (0.0 < lv < 1.0):
        raise InputError(f"coverage level {level!r} must be strictly between 0 and 1 (e.g. 0.95)")
    P = np.atleast_2d(np.asarray(parameters, dtype=float))
    p0 = np.asarray(p0, dtype=float)
    B = P.shape[0]
    if B < 2:
        raise InputError("a calibrated family needs at least two bootstrap draws")
    m = int(order)
    dev = P - p0[None, :]
    cd = np.ones(m) if den_scale is None else np.asarray(den_scale, dtype=float)
    cn = np.ones(P.shape[1] - m) if num_scale is None else np.asarray(num_scale, dtype=float)
    dd, dn = dev[:, :m] / cd, dev[:, m:] / cn
    bias = _bias_rule(bias)
    k, loo = loo_factor([dd, dn], lv, bias)
    rule_name = "leave-one-out"
    double_coverage = None
    if inner is not None:
        k, double_coverage = double_factor(inner, inner_of, p0, m, lv, cd, cn, bias=bias)
        rule_name = "double bootstrap"
        loo = float(np.mean(_loo_ratios([dd, dn], bias) <= k))
    Ud, sd, cdb = _box(dd, bias)
    Un, sn, cnb = _box(dn, bias)
    lo_d, hi_d = _box_bounds(k, sd, cdb, bias)
    lo_n, hi_n = _box_bounds(k, sn, cnb, bias)
    den0 = np.concatenate([[1.0], p0[:m]])
    num0 = p0[m:]
    fam = AffineFamily(
        domain,  # type: ignore[arg-type]
        dt,
        AffinePolynomial(num0, (Un * cn[:, None]).T.copy(), lo_n, hi_n),
        AffinePolynomial(den0, np.hstack([np.zeros((m, 1)), (Ud * cd[:, None]).T]), lo_d, hi_d),
        name="calibrated",
    )
    # The bias estimate against the spread, whatever the rule (the rms box ignores it).
    bias_to_spread = 0.0
    for block in (dd, dn):
        _, spread, c = _box(block, "correct")
        live = spread > _STRUCTURAL * max(float(np.max(spread, initial=0.0)), 1e-300)
        if np.any(live):
            bias_to_spread = max(bias_to_spread, float(np.max(np.abs(c[live]) / spread[live])))
    how = (
        "the leave-one-out ratios (joint coverage of held-out draws)"
        if inner is None
        else f"the double-bootstrap ratios ({len(inner)} redraws, each redrawn again: how often "
        "a redrawn record's own box holds p0)"
    )
    box = {
        "rms": "bounds +-k times the RMS deviation along each axis",
        "correct": "centred on p0 minus the draws' mean deviation (the bias-corrected "
        "estimate), bounds +-k standard deviations along each axis, extended to hold p0",
        "widen": "bounds +-(k standard deviations + the draws' mean deviation) along each axis",
    }[bias]
    cal = Calibration(
        level=lv,
        factor=k,
        draws=B,
        loo_coverage=loo,
        rule=(
            "principal axes of the bootstrap deviations p* - p0 (numerator and denominator "
            f"apart), {box}, k the {100 * lv:g} % quantile of {how}"
        ),
        method=rule_name,
        double_coverage=double_coverage,
        bias_rule=bias,
        bias_to_spread=bias_to_spread,
    )
    return fam, cal


@dataclass(frozen=True, repr=False)
class CalibratedFamilies(Display):
    """The calibration stage: discrete and continuous calibrated families and their draws.

    Attributes
    ----------
    families : dict
        ``{"discrete_calibrated": AffineFamily, "continuous_calibrated": AffineFamily}``.
    calibration : dict
        How each was sized (:class:`Calibration`), same keys.
    bootstrap : BootstrapDraws
        The re-identified redraws behind them.
    modes : dict or None
        Per-mode frequency and damping intervals from the redraws' poles
        (:func:`~intervalsysid.families.calibrated_modes.calibrated_modes`).
    """

    families: dict[str, AffineFamily]
    calibration: dict[str, Calibration]
    bootstrap: BootstrapDraws
    modes: dict[str, Any] | None = None

    @property
    def warnings(self) -> list[str]:
        """Redraws that failed or identified an unstable model."""
        draws = self.bootstrap
        out = []
        if draws.failed:
            out.append(
                f"{len(draws.failed)} of {draws.draws} bootstrap redraws failed to identify "
                f"(first: {draws.failed[0]['reason']}); the calibrated families use the rest"
            )
        if draws.unstable:
            out.append(
                f"{draws.unstable} of {draws.draws} bootstrap redraws identified an unstable "
                "model (kept in the calibrated families)"
            )
        if draws.estimator == "oe-refit":
            out.append(
                "the calibrated families of a model refined by output error held the actual "
                "Mini-Mast parameters in 77 % of records at a stated 95 % (the bootstrap saw "
                "0.5 to 0.7 of that estimator's spread; docs/calibration.md): for calibrated "
                "intervals prefer --refine none"
            )
        return out

    def summary(self) -> str:
        """A few lines for a terminal or a notebook."""
        lines = [f"calibrated families from {self.bootstrap.summary()}"]
        for name, cal in self.calibration.items():
            lines.append(
                f"  {name}: {100 * cal.level:g} % ({cal.method}), factor k = {cal.factor:.3g}"
            )
        return "\n".join(lines)

    def __repr__(self) -> str:
        return f"<CalibratedFamilies: {self.summary().splitlines()[0]}>"


def size_calibrated(
    draws: BootstrapDraws,
    nominal: NominalModel,
    structures: StructureFamilies,
    level: float = 0.95,
    bias: str = "rms",
) -> tuple[dict[str, AffineFamily], dict[str, Calibration]]:
    """The calibrated families (discrete, and continuous by the bilinear map) of ``draws``.

    The sizing half of :func:`calibrate`: a study can size the families of one bootstrap at
    several levels or bias rules without redrawing.  The double bootstrap is used when the
    draws carry a second level, else leave-one-out.

    Examples
    --------
    >>> from intervalsysid.examples.demo import example_run
    >>> res = example_run()
    >>> cal = calibrate(res.data, res.nominal, res.structures,
    ...                 UncertaintySettings(bootstrap=20, calibration="loo", jobs=1))
    >>> fams, how = size_calibrated(cal.bootstrap, res.nominal, res.structures, 0.9, "widen")
    >>> how["discrete_calibrated"].bias_rule, how["discrete_calibrated"].level
    ('widen', 0.9)
    """
    p0 = nominal.parameters()
    m = nominal.order
    dt = nominal.dt
    p_s0, cd, cn = structures.p_s0, structures.den_scale, structures.num_scale
    families: dict[str, AffineFamily] = {}
    calibration: dict[str, Calibration] = {}
    families["discrete_calibrated"], calibration["discrete_calibrated"] = calibrated_family(
        draws.parameters,
        p0,
        m,
        "z",
        dt,
        level,
        inner=draws.inner,
        inner_of=draws.inner_parameters_of,
        bias=bias,
    )

    def to_s(rows: NDArray[np.float64]) -> NDArray[np.float64]:
        deltas = bilinear_deltas(np.atleast_2d(rows) - p0, p0, m, nominal.num_degree, dt)[1]
        return p_s0[None, :] + deltas

    inner, inner_of = draws.second_level()
    inner_s = None if inner is None else [to_s(r) for r in inner]
    inner_of_s = None if inner_of is None else to_s(inner_of)
    families["continuous_calibrated"], calibration["continuous_calibrated"] = calibrated_family(
        to_s(draws.parameters),
        p_s0,
        m,
        "s",
        None,
        level,
        cd,
        cn,
        inner=inner_s,
        inner_of=inner_of_s,
        bias=bias,
    )
    return families, calibration


def calibrate(
    data: IOData,
    nominal: NominalModel,
    structures: StructureFamilies,
    settings: UncertaintySettings | None = None,
    executor: Executor | None = None,
    progress: Callable[[str, int, int], None] | None = None,
) -> CalibratedFamilies:
    """The calibration stage: a bootstrap of the identification and the calibrated families.

    The record is redrawn ``settings.bootstrap`` times (phase-randomised or block residuals
    about the nominal response from its least-squares initial state), each redraw
    re-identified with the nominal model's settings, and the calibrated families (discrete,
    and continuous by the bilinear map) sized for ``settings.coverage_level`` by the double
    bootstrap or leave-one-out (``docs/calibration.md``).

    Parameters
    ----------
    data, nominal
        The record and its nominal model.
    structures : StructureFamilies
        The continuous nominal and its frequency scaling (from :func:`build_families`).
    settings : UncertaintySettings, optional
        ``bootstrap``, ``bootstrap_seed``, ``resampling``, ``block_length``,
        ``coverage_level``, ``calibration``, ``inner_bootstrap``, ``calibration_draws``,
        ``jobs``.
    executor : concurrent.futures.Executor, optional
        Where to run the redraws (the results are the same however they are spread).
    progress : callable, optional
        ``progress("bootstrap", done, total)`` as redraws complete.

    Examples
    --------
    >>> from intervalsysid.examples.demo import example_run
    >>> res = example_run()
    >>> cal = calibrate(res.data, res.nominal, res.structures,
    ...                 UncertaintySettings(bootstrap=20, calibration="loo", jobs=1))
    >>> sorted(cal.families), cal.bootstrap.draws
    (['continuous_calibrated', 'discrete_calibrated'], 20)
    """
    unc = settings or UncertaintySettings()
    if unc.calibration not in ("double", "loo"):
        raise InputError(f"unknown calibration '{unc.calibration}': use 'double' or 'loo'")
    double = unc.calibration == "double"

    def step(done: int) -> None:
        if progress is not None:
            progress("bootstrap", done, unc.bootstrap)

    draws = bootstrap_nominal(
        data,
        nominal,
        draws=unc.bootstrap,
        seed=unc.bootstrap_seed,
        resampling=unc.resampling,
        block_length=unc.block_length,
        correction=unc.residual_correction,
        jobs=unc.jobs,
        progress=step,
        inner=unc.inner_bootstrap if double else 0,
        inner_for=unc.calibration_draws if double else 0,
        executor=executor,
    )
    families, calibration = size_calibrated(
        draws, nominal, structures, unc.coverage_level, unc.bias_rule
    )
    # Modal intervals from the same redraws, at the same level (calibrated_modes).
    modes = calibrated_modes(
        draws.parameters,
        nominal.parameters(),
        nominal.order,
        data.dt,
        unc.coverage_level,
        *draws.second_level(),
    )
    return CalibratedFamilies(families, calibration, draws, modes)
