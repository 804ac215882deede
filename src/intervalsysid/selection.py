"""The frequencies chosen for parametric uncertainty (Eq. 11).

Ranges ``w_i = [w_i^-, w_i^+]`` (in Hz here) around the error peaks near the identified
modes; inside them, the DFT points where ``|g_e|`` exceeds the nonparametric level are the
``N_p`` chosen points ``z_{i_gamma}``.  Two ways to get the ranges:

- **given**: ``parse_ranges("0.6:1.0,4.2:4.5")``;
- **auto** (:func:`auto_ranges`): for each identified lightly damped mode (a complex pair),
  the run of DFT points around its natural frequency where ``|g_e|`` stays above the level,
  allowing ``gap`` points below it (the raw spectrum is noisy), and never wider than
  ``max_halfwidths`` half-power half-widths ``zeta f_n`` (at least ``min_bins`` bins) or
  than half the distance to the next mode.  A mode whose error does not rise above the
  level gets no range, and the selection says so.

The level is a given constant for now (the bound's design is a later stage); without one,
:func:`default_level` takes five times the median of ``|g_e|``, which for white noise on
the output leaves about 4 % of the noise-only points above it.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from .errors import InputError
from .identify.era import Mode
from .interval._display import Display
from .spectrum import ErrorSpectrum
from .units import frequency_unit

__all__ = [
    "FrequencyRange",
    "Selection",
    "auto_ranges",
    "choose_frequencies",
    "default_level",
    "parse_ranges",
]

DEFAULT_LEVEL_FACTOR = 5.0


@dataclass(frozen=True)
class FrequencyRange:
    """One range ``[lo_hz, hi_hz]`` and the chosen points inside it."""

    lo_hz: float
    hi_hz: float
    indices: NDArray[np.int64]
    source: str  # "given" or "auto"
    mode_frequency_hz: float | None = None


@dataclass(frozen=True, repr=False)
class Selection(Display):
    """The chosen frequency points ``z_{i_gamma}``, ascending, and how they were chosen.

    Attributes
    ----------
    ranges : list of FrequencyRange
    indices : ndarray of int
        DFT indices ``i_gamma`` of the chosen points, ascending and unique.
    frequency_hz : ndarray
    level : float
        The level ``|g_e|`` had to exceed.
    method : str
        ``"ranges"`` or ``"auto"``.
    notes : list of str
        What the automatic choice left out, and why, and ranges of a single point.
    frequency_unit : str
        ``"Hz"``, or ``"cycles/sample"`` for a record without a time base.
    """

    ranges: list[FrequencyRange]
    indices: NDArray[np.int64]
    frequency_hz: NDArray[np.float64]
    level: float
    method: str
    notes: list[str] = field(default_factory=list)
    frequency_unit: str = "Hz"

    @property
    def n_points(self) -> int:
        """``N_p``."""
        return int(self.indices.size)

    @property
    def warnings(self) -> list[str]:
        """What the choice left out (the notes)."""
        return list(self.notes)

    def summary(self) -> str:
        """A few lines for a terminal or a notebook."""
        ranges = ", ".join(
            f"{r.lo_hz:.4g}-{r.hi_hz:.4g} {self.frequency_unit} ({r.indices.size})"
            for r in self.ranges
        )
        return (
            f"{self.n_points} points above |g_e| > {self.level:.3g} ({self.method})\n"
            f"ranges: {ranges or 'none'}"
        )

    def __repr__(self) -> str:
        return f"<Selection: {self.summary().splitlines()[0]}>"


def parse_ranges(text: str | Sequence[str] | None) -> list[tuple[float, float]]:
    """``"0.6:1.0,4.2:4.5"`` -> ``[(0.6, 1.0), (4.2, 4.5)]`` (Hz).

    Examples
    --------
    >>> parse_ranges("0.6:1.0, 4.2:4.5")
    [(0.6, 1.0), (4.2, 4.5)]
    """
    if text is None:
        return []
    parts = [text] if isinstance(text, str) else list(text)
    out: list[tuple[float, float]] = []
    for item in ",".join(parts).split(","):
        item = item.strip()
        if not item:
            continue
        m = re.fullmatch(r"([^:]+):([^:]+)", item)
        try:
            if not m:
                raise ValueError
            lo, hi = float(m.group(1)), float(m.group(2))
        except ValueError:
            raise InputError(
                f"cannot read the frequency range '{item}': write LO:HI in Hz, several "
                "separated by commas, e.g. --ranges 0.6:1.0,4.2:4.5"
            ) from None
        out.append((lo, hi))
    return out


def default_level(spectrum: ErrorSpectrum) -> float:
    """Five times the median ``|g_e|`` over the valid frequencies (provisional rule).

    Examples
    --------
    >>> from intervalsysid.examples import minimast
    >>> from intervalsysid.identify.nominal import identify_nominal
    >>> from intervalsysid.spectrum import error_spectrum
    >>> rec = minimast.generate(seed=0)
    >>> spec = error_spectrum(rec.data, identify_nominal(rec.data, 6, num_degree=5))
    >>> 1e-8 < default_level(spec) < 2e-7
    True
    """
    mags = np.abs(spectrum.g_e[spectrum.valid & (spectrum.frequency_hz > 0)])
    return float(DEFAULT_LEVEL_FACTOR * np.median(mags)) if mags.size else 0.0


def _check_level(level: float) -> float:
    try:
        lv = float(level)
    except (TypeError, ValueError):
        raise InputError(f"the bound {level!r} is not a number: pass --bound VALUE") from None
    if not np.isfinite(lv) or lv <= 0:
        raise InputError(
            f"the bound {level!r} must be a positive number (the level |g_e| must exceed to "
            "be treated as parametric): pass --bound VALUE > 0"
        )
    return lv


def choose_frequencies(
    spectrum: ErrorSpectrum,
    level: float,
    ranges: Sequence[tuple[float, float]] | None = None,
    modes: Sequence[Mode] | None = None,
    gap: int = 2,
    max_halfwidths: float = 20.0,
    min_bins: int = 3,
) -> Selection:
    """Choose the points of Eq. 11: in the given ranges, or automatically around modes.

    Parameters
    ----------
    spectrum : ErrorSpectrum
    level : float
        ``|g_e|`` must exceed this (> 0).
    ranges : sequence of (lo_hz, hi_hz), optional
        Explicit ranges; when absent, ``modes`` are used (automatic choice).
    modes : sequence of Mode, optional
        Identified modes for the automatic choice.
    gap, max_halfwidths, min_bins
        Parameters of the automatic rule (module docstring).

    Returns
    -------
    Selection

    Raises
    ------
    InputError
        A range outside ``(0, Nyquist]`` or inverted, a range with no point above the
        level, an automatic choice that finds nothing, a level that is not positive.

    Examples
    --------
    >>> from intervalsysid.examples.demo import example_run
    >>> res = example_run()
    >>> sel = choose_frequencies(res.spectrum, 5e-8, ranges=[(0.6, 1.0)])
    >>> sel.method, bool(np.all((sel.frequency_hz >= 0.6) & (sel.frequency_hz <= 1.0)))
    ('ranges', True)
    """
    lv = _check_level(level)
    unit = frequency_unit(spectrum.dt)
    f = spectrum.frequency_hz
    above = spectrum.valid & (np.abs(spectrum.g_e) > lv) & (f > 0)
    nyq = spectrum.nyquist_hz
    chosen: list[FrequencyRange] = []
    notes: list[str] = []
    if ranges:
        for lo, hi in ranges:
            if not (np.isfinite(lo) and np.isfinite(hi)):
                raise InputError(f"range {lo}:{hi} {unit} is not finite: give LO:HI in {unit}")
            if lo >= hi:
                raise InputError(
                    f"range {lo:g}:{hi:g} {unit} is inverted or empty: write LO:HI with LO < HI"
                )
            if lo <= 0 or hi > nyq:
                raise InputError(
                    f"range {lo:g}:{hi:g} {unit} is outside (0, {nyq:g}] {unit} (the Nyquist "
                    f"frequency of dt = {spectrum.dt:g} s): give ranges inside it"
                )
            inside = (f >= lo) & (f <= hi)
            idx = np.flatnonzero(inside & above)
            n_flagged = int(np.sum(inside & ~spectrum.valid))
            if idx.size == 0 and n_flagged and n_flagged == int(np.sum(inside)):
                raise InputError(
                    f"the input has no energy in range {lo:g}:{hi:g} {unit} (its {n_flagged} DFT "
                    "point(s) are all flagged): choose a range the input excites"
                )
            if idx.size == 0:
                n_in = int(np.sum(inside & spectrum.valid))
                raise InputError(
                    f"range {lo:g}:{hi:g} {unit} has no DFT point where |g_e| exceeds the level "
                    f"{lv:.3g} ({n_in} point(s) inside, resolution "
                    f"{spectrum.resolution_hz:.3g} {unit}): widen it, lower --level (or "
                    "--bound), or drop it"
                )
            chosen.append(FrequencyRange(float(lo), float(hi), idx, "given"))
        method = "ranges"
    else:
        chosen, notes = auto_ranges(spectrum, lv, modes or [], gap, max_halfwidths, min_bins)
        method = "auto"
        if not chosen:
            # Modes outside the excited band: then the level is not the cause.
            unexcited = [n.split(":")[0].removeprefix("mode at ") for n in notes if "excited" in n]
            why = (
                f" ({', '.join(unexcited)} lie outside the input's excited band: the record "
                "does not determine them)"
                if unexcited
                else ""
            )
            raise InputError(
                f"no identified mode has a model error above the level {lv:.3g}{why}: "
                "nothing to treat as parametric uncertainty; lower --level (or --bound) or "
                "give --ranges"
            )
    indices = np.unique(np.concatenate([r.indices for r in chosen])).astype(np.int64)
    for rg in chosen:
        if rg.indices.size == 1:
            notes.append(
                f"the range {rg.lo_hz:.4g}-{rg.hi_hz:.4g} {unit} holds a single point: one "
                "realised model is all the data say about that mode there; widen the range, "
                "use a longer record (finer resolution), or leave it out"
            )
    return Selection(
        ranges=chosen,
        indices=indices,
        frequency_hz=f[indices],
        level=lv,
        method=method,
        notes=notes,
        frequency_unit=unit,
    )


def auto_ranges(
    spectrum: ErrorSpectrum,
    level: float,
    modes: Sequence[Mode],
    gap: int = 2,
    max_halfwidths: float = 20.0,
    min_bins: int = 3,
) -> tuple[list[FrequencyRange], list[str]]:
    """The automatic ranges around each lightly damped mode (see the module docstring).

    Examples
    --------
    >>> from intervalsysid.examples.demo import example_run
    >>> res = example_run()
    >>> ranges, notes = auto_ranges(res.spectrum, 5e-8, res.nominal.modes)
    >>> [round(r.mode_frequency_hz, 2) for r in ranges]
    [0.8, 4.36, 6.16]
    """
    f = spectrum.frequency_hz
    df = spectrum.resolution_hz
    unit = frequency_unit(spectrum.dt)
    mag = np.where(spectrum.valid, np.abs(spectrum.g_e), 0.0)
    above = spectrum.valid & (mag > level) & (f > 0)
    pairs = sorted(
        (m for m in modes if m.kind == "pair" and np.isfinite(m.frequency_hz)),
        key=lambda m: m.frequency_hz,
    )
    freqs = [m.frequency_hz for m in pairs]
    out: list[FrequencyRange] = []
    notes: list[str] = []
    for k, mode in enumerate(pairs):
        fn = mode.frequency_hz
        half = max(max_halfwidths * abs(mode.damping_ratio) * fn, min_bins * df)
        lo_lim = fn - half
        hi_lim = fn + half
        if k > 0:
            lo_lim = max(lo_lim, 0.5 * (freqs[k - 1] + fn))
        if k + 1 < len(pairs):
            hi_lim = min(hi_lim, 0.5 * (fn + freqs[k + 1]))
        lo_lim = max(lo_lim, df * 0.5)
        window = np.flatnonzero((f >= lo_lim) & (f <= hi_lim))
        if window.size == 0 or fn >= spectrum.nyquist_hz:
            notes.append(f"mode at {fn:.4g} {unit}: outside the DFT grid, no range")
            continue
        centre = int(np.argmin(np.abs(f - fn)))
        # The peak may sit a bin or two off the natural frequency: start from the largest
        # error within the gap tolerance.
        near = window[np.abs(window - centre) <= gap]
        if not np.any(spectrum.valid[window]):
            notes.append(
                f"mode at {fn:.4g} {unit}: outside the input's excited band (or where the "
                "input has no energy), no parametric range: the record does not determine it"
            )
            continue
        if near.size == 0 or not np.any(above[near]):
            notes.append(
                f"mode at {fn:.4g} {unit}: |g_e| does not exceed the level {level:.3g} near it, "
                "no parametric range"
            )
            continue
        start = int(near[np.argmax(mag[near])])
        lo_i = _walk(above, start, -1, gap, int(window[0]))
        hi_i = _walk(above, start, +1, gap, int(window[-1]))
        idx = np.flatnonzero(above[lo_i : hi_i + 1]) + lo_i
        out.append(
            FrequencyRange(float(f[lo_i]), float(f[hi_i]), idx.astype(np.int64), "auto", float(fn))
        )
    return out, notes


def _walk(above: NDArray[np.bool_], start: int, step: int, gap: int, limit: int) -> int:
    """Last index from ``start`` in direction ``step`` before more than ``gap`` misses."""
    last = start
    misses = 0
    i = start
    while True:
        i += step
        if (step > 0 and i > limit) or (step < 0 and i < limit):
            break
        if above[i]:
            last = i
            misses = 0
        else:
            misses += 1
            if misses > gap:
                break
    return last
