"""The nonparametric bound ``Delta G`` for the rest of the error (docs/method.md, section 7).

The model error ``g_e`` at the frequencies outside the parametric ranges (and with input
energy) is treated as nonparametric.  Two kinds of bound:

- **constant** ``|Delta G|``: given, or chosen by the stated rule "the ``coverage``
  quantile (default 95 %) of ``|g_e|`` over those frequencies";
- **weight** ``W(z)``: a low-order stable, minimum-phase transfer function fitted to
  ``log |g_e|`` there (least squares over second-order sections parametrised so that
  every pole and zero stays inside the unit circle), its gain then raised until
  ``|W| >= |g_e|`` at the ``coverage`` share of the frequencies.  Its continuous
  counterpart is the bilinear image, which keeps both properties and the magnitude at the
  corresponding (warped) frequencies.

The raw DFT ratio has heavy tails (a ratio of two noisy DFTs), so a bound that covers
every frequency would be set by the worst outlier; the quantile rule states the share it
covers instead, and the bound reports where it does not.  A bound that covers none of the
frequencies is refused.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import least_squares

from ..errors import InputError
from ..interval._display import Display
from ..selection import Selection
from ..spectrum import ErrorSpectrum
from .continuous import continuous_parameters

__all__ = [
    "BOUND_KINDS",
    "DEFAULT_COVERAGE",
    "NonparametricBound",
    "above_nominal",
    "constant_bound",
    "design_bound",
    "fit_weight",
    "nonparametric_mask",
]

BOUND_KINDS = ("constant", "weight")
DEFAULT_COVERAGE = 0.95
"""Share of the nonparametric frequencies a chosen bound covers by default."""

# Poles and zeros of the weight stay within this radius (strictly stable, minimum phase).
_RADIUS = 0.995


@dataclass(frozen=True, repr=False)
class NonparametricBound(Display):
    """A bound ``|Delta G(f)|`` and how well it covers ``|g_e|`` where it must.

    Attributes
    ----------
    kind : str
        ``"constant"`` or ``"weight"``.
    value : float or None
        The constant (``kind == "constant"``).
    num, den : ndarray or None
        The weight ``W(z)``, descending powers, ``den`` monic.
    num_s, den_s : ndarray or None
        Its bilinear image ``W_s(s)``, ``den_s`` monic.
    dt : float
    rule : str
        How the bound was obtained, in words.
    coverage_target : float or None
        The share asked for (None for a given constant).
    must_cover_hz : ndarray
        The frequencies it must cover (outside the parametric ranges, with input energy).
    covered_fraction : float
        Share of those where ``|Delta G| >= |g_e|``.
    uncovered_hz : ndarray
        Where it does not.
    above_nominal_fraction : float
        Share of the modal band's informative frequencies where ``|Delta G|`` exceeds
        ``|g0|`` (:func:`above_nominal`; set by :func:`design_bound`).
    """

    kind: str
    value: float | None
    num: NDArray[np.float64] | None
    den: NDArray[np.float64] | None
    num_s: NDArray[np.float64] | None
    den_s: NDArray[np.float64] | None
    dt: float
    rule: str
    coverage_target: float | None
    must_cover_hz: NDArray[np.float64] = field(repr=False)
    covered_fraction: float = 0.0
    uncovered_hz: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0), repr=False)
    above_nominal_fraction: float = 0.0

    def magnitude(
        self, frequency_hz: ArrayLike | None = None, omega: ArrayLike | None = None
    ) -> NDArray[np.float64]:
        """``|Delta G|`` at the given frequencies (Hz, or ``omega`` in rad/s)."""
        from ..interval.family import grid_hz

        f = grid_hz(frequency_hz, omega, "the bound's magnitude")
        if self.kind == "constant":
            assert self.value is not None
            return np.full(f.shape, float(self.value))
        assert self.num is not None and self.den is not None
        z = np.exp(2j * np.pi * f * self.dt)
        return np.abs(np.polyval(self.num, z) / np.polyval(self.den, z))

    @property
    def warnings(self) -> list[str]:
        """What a user must know about the bound."""
        out = []
        if self.covered_fraction < 0.5:
            out.append(
                f"the nonparametric bound covers |g_e| at only "
                f"{100 * self.covered_fraction:.0f} % of the frequencies outside the "
                "parametric ranges"
            )
        if self.above_nominal_fraction > 0.5:
            what = f"|Delta G| = {self.value:.3g}" if self.kind == "constant" else "|W|"
            out.append(
                f"the nonparametric bound {what} exceeds |g0| at "
                f"{100 * self.above_nominal_fraction:.0f} % of the informative frequencies of "
                "the modal band: "
                "there the bound, not the parametric family, is the model's uncertainty; a "
                "frequency-shaped bound (--bound-kind weight) follows |g_e| instead, or check "
                "the order and the input's band"
            )
        return out

    def summary(self) -> str:
        """A few lines for a terminal or a notebook."""
        what = (
            f"|Delta G| = {self.value:.3g}" if self.kind == "constant" else "a fitted weight W(z)"
        )
        return (
            f"nonparametric bound: {what}, covering |g_e| at "
            f"{100 * self.covered_fraction:.1f} % of {self.must_cover_hz.size} frequencies\n"
            f"rule: {self.rule}"
        )

    def __repr__(self) -> str:
        return f"<NonparametricBound: {self.summary().splitlines()[0]}>"

    def to_dict(self) -> dict[str, Any]:
        """The ``nonparametric`` entry of ``result.json``."""
        return {
            "kind": self.kind,
            "value": self.value,
            "weight": None
            if self.num is None
            else {
                "domain": "z",
                "dt": self.dt,
                "numerator": [float(c) for c in self.num],
                "denominator": [float(c) for c in self.den],
            },
            "continuous_weight": None
            if self.num_s is None
            else {
                "domain": "s",
                "numerator": [float(c) for c in self.num_s],
                "denominator": [float(c) for c in self.den_s],
            },
            "rule": self.rule,
            "coverage_target": self.coverage_target,
            "must_cover_points": int(self.must_cover_hz.size),
            "covered_fraction": self.covered_fraction,
            "uncovered_frequency_hz": [float(f) for f in self.uncovered_hz],
            "above_nominal_fraction": self.above_nominal_fraction,
        }


def nonparametric_mask(spectrum: ErrorSpectrum, selection: Selection) -> NDArray[np.bool_]:
    """The frequencies the bound must cover: valid, above 0 Hz, outside every range.

    Examples
    --------
    >>> from intervalsysid.examples.demo import example_run
    >>> res = example_run()
    >>> mask = nonparametric_mask(res.spectrum, res.selection)
    >>> bool(mask[res.selection.indices].any()), int(mask.sum()) > 900
    (False, True)
    """
    f = spectrum.frequency_hz
    outside = np.ones(f.size, dtype=bool)
    for r in selection.ranges:
        outside &= ~((f >= r.lo_hz) & (f <= r.hi_hz))
    return spectrum.valid & (f > 0) & outside


def _coverage(target: NDArray[np.float64], bound: NDArray[np.float64]) -> NDArray[np.bool_]:
    return bound >= target


def _check_coverage(coverage: float) -> float:
    c = float(coverage)
    if not (0.0 < c <= 1.0):
        raise InputError(f"bound coverage {coverage!r} must be in (0, 1]: e.g. 0.95")
    return c


def constant_bound(
    spectrum: ErrorSpectrum,
    selection: Selection,
    value: float | None = None,
    coverage: float = DEFAULT_COVERAGE,
) -> NonparametricBound:
    """A constant ``|Delta G|``: the given value, or the ``coverage`` quantile rule.

    Raises
    ------
    InputError
        When no frequency is left to bound, or a given value covers none of them.

    Examples
    --------
    >>> from intervalsysid.examples.demo import example_run
    >>> res = example_run()
    >>> b = constant_bound(res.spectrum, res.selection, coverage=0.95)
    >>> b.kind, bool(b.covered_fraction >= 0.95)
    ('constant', True)
    """
    mask = nonparametric_mask(spectrum, selection)
    f = spectrum.frequency_hz[mask]
    target = np.abs(spectrum.g_e[mask])
    if target.size == 0:
        raise InputError(
            "no frequency is left outside the parametric ranges for the nonparametric bound: "
            "narrow the ranges"
        )
    if value is None:
        cov = _check_coverage(coverage)
        v = float(np.quantile(target, cov, method="higher"))
        rule = (
            f"the {100 * cov:g} % quantile of |g_e| over the {target.size} frequencies outside "
            "the parametric ranges"
        )
        cov_target: float | None = cov
    else:
        v = float(value)
        if not (np.isfinite(v) and v > 0):
            raise InputError(f"the bound {value!r} must be a positive number")
        rule = "given"
        cov_target = None
    ok = _coverage(target, np.full(target.shape, v))
    if not ok.any():
        raise InputError(
            f"the bound {v:.3g} is below |g_e| at every frequency outside the parametric ranges "
            f"(smallest {target.min():.3g}): it covers nothing; raise --bound"
        )
    return NonparametricBound(
        kind="constant",
        value=v,
        num=None,
        den=None,
        num_s=None,
        den_s=None,
        dt=spectrum.dt,
        rule=rule,
        coverage_target=cov_target,
        must_cover_hz=f,
        covered_fraction=float(ok.mean()),
        uncovered_hz=f[~ok],
    )


def _sections(x: NDArray[np.float64], order: int) -> list[NDArray[np.float64]]:
    """Monic polynomials with every root inside radius ``_RADIUS`` from free parameters."""
    polys = []
    k = 0
    for _ in range(order // 2):
        c0 = _RADIUS**2 * np.tanh(x[k])
        c1 = np.tanh(x[k + 1]) * _RADIUS * (1.0 + c0 / _RADIUS**2)
        polys.append(np.array([1.0, c1, c0]))
        k += 2
    if order % 2:
        polys.append(np.array([1.0, -_RADIUS * np.tanh(x[k])]))
    return polys


def _poly(polys: list[NDArray[np.float64]]) -> NDArray[np.float64]:
    out = np.ones(1)
    for p in polys:
        out = np.polymul(out, p)
    return out


def fit_weight(
    spectrum: ErrorSpectrum,
    selection: Selection,
    order: int = 2,
    coverage: float = DEFAULT_COVERAGE,
) -> NonparametricBound:
    """Fit a stable, minimum-phase weight ``W(z)`` of ``order`` to ``|g_e|`` (see module).

    Raises
    ------
    InputError
        No frequency to bound, an order outside 1..8, or a fit that fails.

    Examples
    --------
    >>> from intervalsysid.examples.demo import example_run
    >>> res = example_run()
    >>> w = fit_weight(res.spectrum, res.selection, order=2)
    >>> w.kind, len(w.den), bool(np.all(np.abs(np.roots(w.den)) < 1))
    ('weight', 3, True)
    """
    cov = _check_coverage(coverage)
    n = int(order)
    if n != order or not 1 <= n <= 8:
        raise InputError(f"weight order {order!r} must be an integer from 1 to 8")
    mask = nonparametric_mask(spectrum, selection)
    f = spectrum.frequency_hz[mask]
    target = np.abs(spectrum.g_e[mask])
    positive = target > 0
    if np.count_nonzero(positive) < 2 * n + 2:
        raise InputError(
            f"only {np.count_nonzero(positive)} frequencies outside the parametric ranges: too "
            f"few to fit a weight of order {n}; use --bound-kind constant"
        )
    f, target = f[positive], target[positive]
    z = np.exp(2j * np.pi * f * spectrum.dt)
    log_t = np.log(target)
    n_sec = n // 2 * 2 + n % 2  # parameters per polynomial

    def log_mag(x: NDArray[np.float64]) -> NDArray[np.float64]:
        num = _poly(_sections(x[1 : 1 + n_sec], n))
        den = _poly(_sections(x[1 + n_sec :], n))
        return x[0] + np.log(np.abs(np.polyval(num, z))) - np.log(np.abs(np.polyval(den, z)))

    best = None
    # A few deterministic starts: flat, and pole/zero pairs low and high in frequency.
    for start in (0.0, 0.5, -0.5):
        x0 = np.concatenate([[np.mean(log_t)], np.full(n_sec, start), np.full(n_sec, -start)])
        try:
            sol = least_squares(lambda x: log_mag(x) - log_t, x0, method="trf", max_nfev=400)
        except (ValueError, np.linalg.LinAlgError):
            continue
        if np.all(np.isfinite(sol.x)) and (best is None or sol.cost < best.cost):
            best = sol
    if best is None:
        raise InputError(
            f"the weight fit of order {n} failed: use --bound-kind constant or another "
            "--weight-order"
        )
    num = _poly(_sections(best.x[1 : 1 + n_sec], n))
    den = _poly(_sections(best.x[1 + n_sec :], n))
    fitted = np.exp(log_mag(best.x))
    # Raise the gain so that the stated share of the frequencies is covered.
    # (1 + 1e-9): the point that sets the quantile must test covered after rounding.
    gain = np.exp(best.x[0]) * float(np.quantile(target / fitted, cov, method="higher"))
    gain *= 1.0 + 1e-9
    num = gain * num
    p = np.concatenate([den[1:], num])
    ps = continuous_parameters(p, n, n, spectrum.dt)
    all_f = spectrum.frequency_hz[mask]
    all_z = np.exp(2j * np.pi * all_f * spectrum.dt)
    weight = np.abs(np.polyval(num, all_z) / np.polyval(den, all_z))
    ok = _coverage(np.abs(spectrum.g_e[mask]), weight)
    return NonparametricBound(
        kind="weight",
        value=None,
        num=num,
        den=den,
        num_s=ps[n:],
        den_s=np.concatenate([[1.0], ps[:n]]),
        dt=spectrum.dt,
        rule=(
            f"order-{n} stable minimum-phase weight fitted to log|g_e| over the {all_f.size} "
            f"frequencies outside the parametric ranges, gain raised to cover "
            f"{100 * cov:g} % of them"
        ),
        coverage_target=cov,
        must_cover_hz=all_f,
        covered_fraction=float(ok.mean()),
        uncovered_hz=all_f[~ok],
    )


def design_bound(
    spectrum: ErrorSpectrum,
    selection: Selection,
    kind: str = "constant",
    value: float | None = None,
    coverage: float = DEFAULT_COVERAGE,
    order: int = 2,
) -> NonparametricBound:
    """The bound of the requested ``kind`` (``"constant"`` or ``"weight"``).

    Examples
    --------
    >>> from intervalsysid.examples.demo import example_run
    >>> res = example_run()
    >>> design_bound(res.spectrum, res.selection, value=5e-8).value
    5e-08
    """
    if kind == "constant":
        bound = constant_bound(spectrum, selection, value, coverage)
    elif kind == "weight":
        bound = fit_weight(spectrum, selection, order, coverage)
    else:
        raise InputError(f"unknown bound kind '{kind}': use 'constant' or 'weight'")
    return replace(bound, above_nominal_fraction=above_nominal(bound, spectrum, selection))


def above_nominal(
    bound: NonparametricBound, spectrum: ErrorSpectrum, selection: Selection
) -> float:
    """Share of the modal band's informative frequencies where ``|Delta G| > |g0|``.

    The modal band is from half the lowest parametric range's start to twice the highest
    one's end (the band a designer uses the model in; far above the modes ``|g0|`` falls
    below any constant bound, as the paper's Mini-Mast bound does above 10 Hz), and only
    frequencies with input energy count.  Above one half, the bound, not the parametric
    family, carries most of the uncertainty: :attr:`NonparametricBound.warnings` says so.

    Examples
    --------
    >>> from intervalsysid.examples.demo import example_run
    >>> res = example_run()
    >>> above_nominal(res.nonparametric, res.spectrum, res.selection) < 0.5
    True
    """
    f = spectrum.frequency_hz
    lo = 0.5 * min(r.lo_hz for r in selection.ranges) if selection.ranges else 0.0
    hi = 2.0 * max(r.hi_hz for r in selection.ranges) if selection.ranges else np.inf
    band = spectrum.valid & (f >= lo) & (f <= hi)
    if not band.any():
        return 0.0
    return float(np.mean(bound.magnitude(f[band]) > np.abs(spectrum.g0[band])))
