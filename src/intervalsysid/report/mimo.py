"""The report of a multi-channel (``q x r``) run: figures, ``report.html`` and ``model.mat``.

What a structural engineer reads of a 28-sensor, 2-shaker test (``docs/mimo.md``, "The
report for many channels"):

- :func:`channel_summary`: one number per channel (the relative width of the widened
  envelope, the share of the measured spectrum inside it, the peak model error) and the
  mode-shape intervals (the range of each mode's residue magnitude per channel);
- :func:`write_mimo_figures`: the channel matrix of envelopes (a chosen subset of the
  channels, :func:`choose_channels`), the per-channel width and coverage maps, the
  largest-singular-value envelopes and the mode shapes, as PNG and SVG, and
  ``channel_summary.json``;
- :func:`write_mimo_report`: the self-contained ``report.html`` (every string escaped,
  the PNGs inline);
- :func:`export_mimo_mat`: ``model.mat`` with the nominal model, every family and the
  modal intervals;
- :func:`to_control_members`: members of a MIMO family as python-control
  ``TransferFunction`` objects.

Matplotlib is used through its object API as in :mod:`.figures` (no pyplot, no display);
names are drawn as written (``parse_math=False``); the files carry no date.
"""

from __future__ import annotations

import html
import json
import keyword
import math
import re
import warnings
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError
from ..interval.mimo_analysis import channel_envelopes, widened
from ..jsonutil import float_list, float_or_none
from .export import box_fields
from .figures import FORMATS, save_figure
from .html import _MARGIN_NOTE  # one text for both reports

if TYPE_CHECKING:
    from ..interval.mimo import MIMOFamily
    from ..multichannel import MultichannelResult

__all__ = [
    "ALL_CHANNELS_UP_TO",
    "MIMO_FIGURES",
    "SHOWN_CHANNELS",
    "ChannelSummary",
    "channel_maps_figure",
    "channel_matrix_figure",
    "channel_summary",
    "choose_channels",
    "display_names",
    "export_mimo_mat",
    "matlab_name",
    "mimo_mat_contents",
    "mode_shape_intervals",
    "mode_shapes_figure",
    "render_mimo_report",
    "report_family",
    "singular_values_figure",
    "to_control_members",
    "write_mimo_figures",
    "write_mimo_report",
]

ALL_CHANNELS_UP_TO = 16
"""The channel matrix shows every channel when there are at most this many (``q r``)."""

SHOWN_CHANNELS = 8
"""Otherwise it shows this many: the channels with the largest error or width."""

MAX_MODE_PANELS = 16
"""The mode-shape figure shows at most this many modes (the report's table has them all)."""

MIMO_FIGURES = ("channel_envelopes", "channel_maps", "singular_values", "mode_shapes")
"""The figures :func:`write_mimo_figures` draws (file stems), in order."""

SUMMARY_FILE = "channel_summary.json"
"""The per-channel numbers, written beside the figures (read by :func:`write_mimo_report`)."""

_TICK = 7.0
"""Tick-label size in points: readable at 28 rows."""


# ---------------------------------------------------------------------------- the numbers
def report_family(result: MultichannelResult) -> str:
    """The family the report shows per channel: the calibrated one when present.

    Examples
    --------
    >>> from intervalsysid.examples.demo import example_mimo_run
    >>> report_family(example_mimo_run())
    'discrete_structure2'
    """
    return (
        "discrete_calibrated"
        if "discrete_calibrated" in result.families
        else ("discrete_structure2")
    )


def _channel_labels(outputs: Sequence[str], inputs: Sequence[str]) -> list[str]:
    return [f"{o}/{i}" for o in outputs for i in inputs]


def choose_channels(
    outputs: Sequence[str],
    inputs: Sequence[str],
    channels: str | Iterable[Any] | None = None,
    *,
    error: ArrayLike | None = None,
    width: ArrayLike | None = None,
    limit: int = SHOWN_CHANNELS,
    all_up_to: int = ALL_CHANNELS_UP_TO,
) -> list[tuple[int, int]]:
    """The channels ``(output, input)`` the channel matrix shows, in row-major order.

    Parameters
    ----------
    outputs, inputs : sequence of str
    channels : str or iterable, optional
        ``"y3/u1,y7/u2"`` (``output/input`` names, comma separated), or an iterable of such
        names or of ``(output, input)`` pairs (names or indices).  Default: every channel
        when ``q r <= all_up_to``, else ``limit`` of them: half (rounded up) with the largest
        ``error``, the rest with the largest ``width`` (each ``(q, r)``; NaN and ``inf``
        rank last and first).

    Examples
    --------
    >>> choose_channels(["y1", "y2"], ["u"])
    [(0, 0), (1, 0)]
    >>> choose_channels(["y1", "y2", "y3"], ["u1", "u2"], "y3/u1, y1/u2")
    [(0, 1), (2, 0)]
    >>> err = np.arange(6.0).reshape(3, 2); wid = -err
    >>> choose_channels(["a", "b", "c"], ["u", "v"], error=err, width=wid, limit=3, all_up_to=4)
    [(0, 0), (2, 0), (2, 1)]
    """
    q, r = len(outputs), len(inputs)
    if channels is not None:
        return _parse_channels(outputs, inputs, channels)
    if q * r <= all_up_to:
        return [(i, j) for i in range(q) for j in range(r)]
    n = max(1, min(int(limit), q * r))
    picked: list[int] = []
    ranks = []
    for values in (error, width):
        if values is None:
            continue
        v = np.broadcast_to(np.asarray(values, dtype=float), (q, r)).reshape(-1)
        v = np.where(np.isnan(v), -np.inf, v)
        ranks.append([int(k) for k in np.argsort(-v, kind="stable")])
    if not ranks:
        ranks = [list(range(q * r))]
    quotas = [(n + 1) // 2, n] if len(ranks) == 2 else [n]
    for order, quota in zip(ranks, quotas, strict=True):
        for k in order:
            if len(picked) >= quota:
                break
            if k not in picked:
                picked.append(k)
    return sorted(divmod(k, r) for k in picked)


def _parse_channels(
    outputs: Sequence[str], inputs: Sequence[str], channels: str | Iterable[Any]
) -> list[tuple[int, int]]:
    labels = {
        label: divmod(k, len(inputs)) for k, label in enumerate(_channel_labels(outputs, inputs))
    }
    items: list[Any]
    if isinstance(channels, str):
        items = [c.strip() for c in channels.split(",") if c.strip()]
        if not items:
            raise InputError("no channel given: write e.g. 'y3/u1,y7/u2' (output/input)")
    else:
        items = list(channels)
    out: set[tuple[int, int]] = set()
    for item in items:
        if isinstance(item, str):
            label = item.strip()
            if label not in labels:
                raise InputError(
                    f"no channel {label!r}: write output/input names, e.g. "
                    f"{_channel_labels(outputs, inputs)[0]!r}"
                )
            out.add(labels[label])
            continue
        try:
            o, i = item
        except (TypeError, ValueError):
            raise InputError(
                f"a channel must be 'output/input' or a pair (output, input), got {item!r}"
            ) from None
        out.add((_index(o, outputs, "output"), _index(i, inputs, "input")))
    return sorted(out)


def _index(key: Any, names: Sequence[str], what: str) -> int:
    if isinstance(key, str):
        if key not in names:
            raise InputError(f"no {what} named {key!r}: the {what}s are {', '.join(names)}")
        return list(names).index(key)
    if (
        isinstance(key, bool)
        or not isinstance(key, (int, np.integer))
        or not (0 <= int(key) < len(names))
    ):
        raise InputError(f"{what} {key!r} is not a name or an index below {len(names)}")
    return int(key)


def mode_shape_intervals(result: MultichannelResult) -> dict[str, Any]:
    """Per mode of the discrete structure-3 table, the residue magnitude range per channel.

    Every realised model (and the nominal) shares one denominator; the residue of channel
    ``(i, j)`` at pole ``p`` is ``N_ij(p) / d'(p)``.  Each model's poles are matched to the
    modes' nominal poles (minimum total distance, as for structure 3); a model whose pair
    split into real poles is left out of that mode's range.

    Returns
    -------
    dict
        ``modes`` (the shared table: frequency and damping ranges), ``lower``, ``upper``,
        ``nominal``: arrays ``(modes, q, r)`` of ``|residue|``.

    Examples
    --------
    >>> from intervalsysid.examples.demo import example_mimo_run
    >>> ms = mode_shape_intervals(example_mimo_run())
    >>> ms["lower"].shape, bool(np.all(ms["lower"] <= ms["nominal"] + 1e-12))
    ((5, 6, 2), True)
    """
    from scipy.optimize import linear_sum_assignment

    nom = result.nominal
    m = int(nom.order)
    q, r, length = np.asarray(nom.num).shape
    p0 = np.asarray(nom.parameters(), dtype=float)
    models = np.vstack([p0[None, :], p0[None, :] + result.realizations.delta_p])
    modes = list((result.structure3.get("discrete") or {}).get("modes", []))
    k = len(modes)
    mags = np.full((models.shape[0], k, q, r), np.nan)
    if k:
        targets = np.array([complex(*md["nominal_pole"]) for md in modes])
        pair = np.array([md.get("kind") == "pair" for md in modes])
        powers = np.arange(length - 1, -1, -1)
        for g, p in enumerate(models):
            den = np.concatenate([[1.0], p[:m]])
            poles = np.roots(den)
            rows, cols = linear_sum_assignment(np.abs(targets[:, None] - poles[None, :]))
            zp = np.empty(k, dtype=complex)
            zp[rows] = poles[cols]
            split = pair & (np.abs(zp.imag) <= 1e-12 * np.maximum(np.abs(zp), 1e-300))
            zp = np.where(zp.imag < 0, np.conj(zp), zp)
            num = p[m:].reshape(q, r, length)
            with np.errstate(all="ignore"):
                nz = np.einsum("ijl,kl->kij", num, zp[:, None] ** powers[None, :])
                dd = np.polyval(np.polyder(den), zp)
                res = np.abs(nz / dd[:, None, None])
            res[split] = np.nan
            mags[g] = np.where(np.isfinite(res), res, np.nan)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # a mode no model matched: NaN
        lower = np.nanmin(mags, axis=0)
        upper = np.nanmax(mags, axis=0)
    return {"modes": modes, "lower": lower, "upper": upper, "nominal": mags[0]}


Curve = tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_]]
"""``(frequency_hz, lower, upper, unbounded)`` of an envelope widened by a channel's bound."""


def _curve(env: Any, bound: float) -> Curve:
    lo, up = widened(env, bound)
    return env.frequency_hz, lo, up, np.asarray(env.unbounded, dtype=bool)


@dataclass(frozen=True, eq=False, repr=False)
class ChannelSummary:
    """The per-channel numbers of a multi-channel run (arrays ``(q, r)``).

    Attributes
    ----------
    family : str
        The family summarised (:func:`report_family`).
    outputs, inputs : tuple of str
    bound : ndarray
        The constant nonparametric bound of each channel.
    peak_error, relative_error : ndarray
        ``max |g_e|`` over the valid frequencies, and that over ``max |g0|``.
    relative_width : ndarray
        Median over the valid frequencies of ``(upper - lower) / |g0|`` of the envelope
        widened by the bound (``upper = max|G| + bound``, ``lower = max(min|G| - bound, 0)``).
    coverage : ndarray
        Share of the valid frequencies where ``|g_hat|`` lies in ``[lower, upper]``
        (a frequency where the family is unbounded counts as inside).
    points : int
        Valid frequencies counted.
    shown : list of (int, int)
        The channels of the channel matrix (:func:`choose_channels`).
    chosen_by : str
        ``"all"``, ``"given"`` or ``"largest error and width"``.
    modes : list of dict
        The shared discrete structure-3 mode table (frequency and damping ranges).
    mode_lower, mode_upper, mode_nominal : ndarray
        ``(modes, q, r)``: the residue-magnitude intervals (:func:`mode_shape_intervals`).
    curves : dict
        The shown channels' widened envelopes at the valid frequencies,
        ``(i, j) -> (frequency_hz, lower, upper, unbounded)`` (for the figures).
    """

    family: str
    outputs: tuple[str, ...]
    inputs: tuple[str, ...]
    bound: NDArray[np.float64]
    peak_error: NDArray[np.float64]
    relative_error: NDArray[np.float64]
    relative_width: NDArray[np.float64]
    coverage: NDArray[np.float64]
    points: int
    shown: list[tuple[int, int]]
    chosen_by: str
    modes: list[dict[str, Any]]
    mode_lower: NDArray[np.float64]
    mode_upper: NDArray[np.float64]
    mode_nominal: NDArray[np.float64]
    curves: dict[tuple[int, int], Curve] = field(default_factory=dict, repr=False)

    def __repr__(self) -> str:
        q, r = self.bound.shape
        return (
            f"<ChannelSummary of {self.family}: {q} x {r}, {len(self.shown)} shown, "
            f"median coverage {float(np.nanmedian(self.coverage)):.2f}>"
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready (``channel_summary.json``): one entry per channel, row-major."""

        def nested(a: NDArray[np.float64]) -> list[Any]:
            return [float_list(row) for row in a]

        rows = []
        for i, out in enumerate(self.outputs):
            for j, inp in enumerate(self.inputs):
                rows.append(
                    {
                        "output": out,
                        "input": inp,
                        "bound": float_or_none(self.bound[i, j]),
                        "peak_error": float_or_none(self.peak_error[i, j]),
                        "relative_error": float_or_none(self.relative_error[i, j]),
                        "relative_width": float_or_none(self.relative_width[i, j]),
                        "coverage": float_or_none(self.coverage[i, j]),
                        "shown": (i, j) in self.shown,
                    }
                )
        return {
            "family": self.family,
            "outputs": list(self.outputs),
            "inputs": list(self.inputs),
            "points": self.points,
            "chosen_by": self.chosen_by,
            "shown": [f"{self.outputs[i]}/{self.inputs[j]}" for i, j in self.shown],
            "channels": rows,
            "modes": [
                {
                    "kind": md.get("kind"),
                    "frequency_hz": md.get("frequency_hz"),
                    "damping_ratio": md.get("damping_ratio"),
                    "residue_magnitude": {
                        "lower": nested(self.mode_lower[k]),
                        "upper": nested(self.mode_upper[k]),
                        "nominal": nested(self.mode_nominal[k]),
                    },
                }
                for k, md in enumerate(self.modes)
            ],
        }


def channel_summary(
    result: MultichannelResult,
    channels: str | Iterable[Any] | None = None,
    family: str | None = None,
) -> ChannelSummary:
    """Per-channel width, coverage and error, and the mode-shape intervals, of a run.

    The envelopes are evaluated exactly at the spectrum's valid frequencies
    (:func:`~intervalsysid.interval.mimo_analysis.channel_envelopes`: every channel's exact
    envelope, the shared denominator's value sets computed once), so the coverage compares
    like with like.

    Examples
    --------
    >>> from intervalsysid.examples.demo import example_mimo_run
    >>> s = channel_summary(example_mimo_run())
    >>> s.coverage.shape, len(s.shown), s.chosen_by
    ((6, 2), 12, 'all')
    """
    name = family or report_family(result)
    if name not in result.families:
        raise InputError(f"no family {name!r}: choose one of {', '.join(result.families)}")
    fam = result.families[name]
    spec = result.spectrum
    q, r = spec.shape
    outputs, inputs = tuple(spec.output_names), tuple(spec.input_names)
    bound = np.broadcast_to(np.asarray(result.bound, dtype=float), (q, r)).copy()
    valid = np.asarray(spec.valid, dtype=bool)
    f = spec.frequency_hz[valid]
    ghat = np.abs(spec.g_hat[valid])
    g0 = np.abs(spec.g0[valid])
    ge = np.abs(spec.g_e[valid])
    width = np.full((q, r), np.nan)
    coverage = np.full((q, r), np.nan)
    peak = np.full((q, r), np.nan)
    rel_err = np.full((q, r), np.nan)
    envs: Any = ()
    if f.size:
        envs = channel_envelopes(fam, f)
        peak = ge.max(axis=0)
        with np.errstate(divide="ignore", invalid="ignore"):
            rel_err = peak / g0.max(axis=0)
        for i in range(q):
            for j in range(r):
                lo, up = widened(envs[i][j], bound[i, j])
                inside = ((ghat[:, i, j] >= lo) & (ghat[:, i, j] <= up)) | envs[i][j].unbounded
                coverage[i, j] = float(np.mean(inside))
                with np.errstate(divide="ignore", invalid="ignore"):
                    width[i, j] = float(np.median((up - lo) / g0[:, i, j]))
    if channels is not None:
        chosen_by = "given"
    elif q * r <= ALL_CHANNELS_UP_TO:
        chosen_by = "all"
    else:
        chosen_by = "largest error and width"
    shown = choose_channels(outputs, inputs, channels, error=rel_err, width=width)
    curves = {(i, j): _curve(envs[i][j], bound[i, j]) for i, j in shown} if f.size else {}
    ms = mode_shape_intervals(result)
    return ChannelSummary(
        family=name,
        outputs=outputs,
        inputs=inputs,
        bound=bound,
        peak_error=peak,
        relative_error=rel_err,
        relative_width=width,
        coverage=coverage,
        points=int(f.size),
        shown=shown,
        chosen_by=chosen_by,
        modes=ms["modes"],
        mode_lower=ms["lower"],
        mode_upper=ms["upper"],
        mode_nominal=ms["nominal"],
        curves=curves,
    )


# ---------------------------------------------------------------------------- figures
def display_names(names: Sequence[str]) -> tuple[list[str], str]:
    """Names without their common prefix (cut after a separator), and that prefix.

    ``flexible_structure_dat:3 .. :30`` are drawn as ``3 .. 30``; names stay as written when
    cutting would leave one empty or two alike.

    Examples
    --------
    >>> display_names(["data:3", "data:12"])
    (['3', '12'], 'data:')
    >>> display_names(["a1", "a2"])
    (['a1', 'a2'], '')
    """
    names = [str(n) for n in names]
    if len(names) < 2:
        return names, ""
    prefix = names[0]
    for n in names[1:]:
        while not n.startswith(prefix):
            prefix = prefix[:-1]
    cut = max((prefix.rfind(c) for c in ":_-./ "), default=-1)
    if cut < 0:
        return names, ""
    prefix = prefix[: cut + 1]
    short = [n[len(prefix) :] for n in names]
    if any(not s for s in short) or len(set(short)) != len(short):
        return names, ""
    return short, prefix


def _log_axes(ax: Any) -> None:
    """Log-log axes with major ticks and grid only: minor ticks on log axes are most of the
    time a small-multiples figure takes to lay out and draw (4 s instead of 1 at 6 x 2)."""
    from matplotlib.ticker import NullLocator

    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.xaxis.set_minor_locator(NullLocator())
    ax.yaxis.set_minor_locator(NullLocator())
    ax.grid(True, which="major", alpha=0.3)


def _frequency_label(dt: float) -> str:
    return "frequency (cycles/sample)" if dt == 1.0 else "frequency (Hz)"


def _names_note(out_prefix: str, in_prefix: str) -> str:
    parts = []
    if out_prefix:
        parts.append(f"outputs {out_prefix}…")
    if in_prefix:
        parts.append(f"inputs {in_prefix}…")
    # On a line of its own: long prefixes (``flexible_structure_dat:``) fit the width.
    return f"\n(names shortened: {', '.join(parts)})" if parts else ""


def _merged(*curves: Curve) -> Curve:
    """One curve on the union of the grids (the analysis's dense grid near the modes and
    the spectrum's, which reaches the lowest measured frequency)."""
    f, lo, up, unb = (np.concatenate(parts) for parts in zip(*curves, strict=True))
    order = np.argsort(f, kind="stable")
    return f[order], lo[order], up[order], unb[order]


def _shown_curves(
    result: MultichannelResult, summary: ChannelSummary
) -> dict[tuple[int, int], Curve]:
    """The shown channels' widened envelopes: the analysis's grid merged with the spectrum's."""
    an = (result.analysis or {}).get(summary.family)
    out = {}
    for i, j in summary.shown:
        parts = [summary.curves[(i, j)]] if (i, j) in summary.curves else []
        if an is not None:
            parts.append(_curve(an.envelopes[i][j], summary.bound[i, j]))
        if parts:
            out[(i, j)] = _merged(*parts)
    return out


def _unbounded_spans(ax: Any, f: NDArray[np.float64], mask: NDArray[np.bool_]) -> bool:
    """Shade each run of unbounded frequencies (one patch per run, not one line per point)."""
    mask = np.asarray(mask, dtype=bool)
    if not mask.any():
        return False
    edges = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    starts, stops = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1
    for a, b in zip(starts, stops, strict=True):
        lo = f[a - 1] if a > 0 else f[a]
        hi = f[b + 1] if b + 1 < f.size else f[b]
        ax.axvspan(
            0.5 * (lo + f[a]) if lo > 0 else f[a],
            0.5 * (hi + f[b]),
            color="C3",
            alpha=0.15,
            linewidth=0,
        )
    return True


_UNBOUNDED_LABEL = "unbounded (a member has a pole on the unit circle)"


def channel_matrix_figure(result: MultichannelResult, summary: ChannelSummary) -> Any:
    """The channel matrix: the widened envelope, ``|g0|`` and ``|g_hat|`` of each shown channel.

    Outputs down, inputs across (only the rows and columns of the shown channels), shared
    log axes; the envelope bands are rasterised in the SVG.

    Examples
    --------
    >>> from intervalsysid.examples.demo import example_mimo_run
    >>> res = example_mimo_run()
    >>> fig = channel_matrix_figure(res, channel_summary(res, "a1/f1,a6/f2"))
    >>> sum(ax.get_visible() for ax in fig.axes)
    2
    """
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch
    from matplotlib.ticker import LogLocator

    spec = result.spectrum
    shown = summary.shown
    rows = sorted({i for i, _ in shown})
    cols = sorted({j for _, j in shown})
    out_names, out_prefix = display_names(summary.outputs)
    in_names, in_prefix = display_names(summary.inputs)
    nr, nc = len(rows), len(cols)
    fig = Figure(figsize=(max(3.0 * nc, 5.0) + 0.6, 1.55 * nr + 1.4), layout="constrained")
    axes = np.asarray(fig.subplots(nr, nc, squeeze=False, sharex=True, sharey=True))
    curves = _shown_curves(result, summary)
    valid = spec.valid & (spec.frequency_hz > 0)
    fs = spec.frequency_hz[valid]
    tops, floors = [], []
    unbounded = False
    for a, i in enumerate(rows):
        for b, j in enumerate(cols):
            ax = axes[a, b]
            if (i, j) not in curves:
                ax.set_visible(False)
                continue
            f, lo, up, unb = curves[(i, j)]
            pos = f > 0
            up = np.where(np.isfinite(up), up, np.nan)
            gh = np.abs(spec.g_hat[valid, i, j])
            g0 = np.abs(spec.g0[valid, i, j])
            shown_mag = np.concatenate([up[pos], gh, g0])
            shown_mag = shown_mag[np.isfinite(shown_mag) & (shown_mag > 0)]
            if shown_mag.size:
                tops.append(float(shown_mag.max()))
                floors.append(float(np.percentile(shown_mag, 1)))
            ax.fill_between(
                f[pos],
                np.maximum(lo[pos], 1e-300),
                up[pos],
                color="C0",
                alpha=0.3,
                linewidth=0,
                rasterized=True,
            )
            ax.plot(fs, g0, color="k", linewidth=0.6)
            ax.plot(fs, gh, color="C1", linewidth=0.7)
            unbounded |= _unbounded_spans(ax, f[pos], unb[pos])
            _log_axes(ax)
            ax.yaxis.set_major_locator(LogLocator(numticks=4))
            cov = summary.coverage[i, j]
            ax.set_title(
                f"{out_names[i]} <- {in_names[j]}"
                + ("" if math.isnan(cov) else f"  ({100 * cov:.0f} % inside)"),
                fontsize=_TICK + 1,
                parse_math=False,
            )
            ax.tick_params(labelsize=_TICK)
    for ax in axes.flat:
        ax.label_outer()
    visible = np.array([[ax.get_visible() for ax in row] for row in axes])
    for b in range(nc):  # the lowest panel of each column carries the frequency axis
        a = int(np.flatnonzero(visible[:, b])[-1])
        axes[a, b].tick_params(labelbottom=True)
        axes[a, b].set_xlabel(_frequency_label(spec.dt), fontsize=_TICK + 1)
    for a in range(nr):  # and the leftmost of each row its magnitudes
        axes[a, int(np.flatnonzero(visible[a])[0])].tick_params(labelleft=True)
    if tops:
        top = max(tops)
        floor = max(min(floors), 1e-6 * top)
        axes[0, 0].set_ylim(floor / 2.0, top * 2.0)
    if fs.size:
        axes[0, 0].set_xlim(float(fs.min()), float(spec.frequency_hz.max()))
    fig.supylabel("magnitude", fontsize=_TICK + 2)
    handles = [
        Patch(color="C0", alpha=0.3, label=f"{summary.family} envelope ± channel bound"),
        Line2D([], [], color="C1", linewidth=0.8, label="|G_hat| (measured)"),
        Line2D([], [], color="k", linewidth=0.6, label="|G0| (nominal)"),
    ]
    if unbounded:
        handles.append(Patch(color="C3", alpha=0.15, label=_UNBOUNDED_LABEL))
    legend = fig.legend(
        handles=handles, loc="outside lower center", ncols=min(len(handles), 3), fontsize=_TICK + 1
    )
    for t in legend.get_texts():
        t.set_parse_math(False)
    how = {"all": "every channel", "given": "the chosen channels"}.get(
        summary.chosen_by, f"the {len(shown)} channels with the largest error and width"
    )
    fig.suptitle(
        f"Channel envelopes: {how}{_names_note(out_prefix, in_prefix)}",
        fontsize=_TICK + 3,
        parse_math=False,
    )
    return fig


def _heatmap(
    fig: Any,
    ax: Any,
    values: NDArray[np.float64],
    kind: str,
    ylabels: list[str],
    xlabels: list[str],
) -> None:
    from matplotlib.colors import LogNorm, Normalize

    q, r = values.shape
    data = np.ma.masked_invalid(values)
    if kind == "coverage":
        cmap, norm, label = "RdYlGn", Normalize(0.0, 1.0), "share of |G_hat| inside"
    else:
        finite = values[np.isfinite(values) & (values > 0)]
        lo, hi = (float(finite.min()), float(finite.max())) if finite.size else (1.0, 1.0)
        if finite.size and hi > 10 * lo:
            norm = LogNorm(lo, hi)
        else:
            norm = Normalize(0.0, max(hi, 1e-300))
        cmap, label = "viridis", "median width / |G0|"
    import matplotlib

    cm = matplotlib.colormaps[cmap].with_extremes(bad="0.8")  # NaN (no valid frequency)
    im = ax.imshow(data, aspect="auto", cmap=cm, norm=norm, interpolation="nearest")
    cb = fig.colorbar(im, ax=ax, shrink=0.9)
    cb.set_label(label, fontsize=_TICK + 1)
    cb.ax.tick_params(labelsize=_TICK)
    # Names from a file are drawn as written, never parsed as mathtext.
    ax.set_xticks(range(r), xlabels, fontsize=_TICK, rotation=90 if r > 4 else 0, parse_math=False)
    ax.set_yticks(range(q), ylabels, fontsize=_TICK, parse_math=False)
    ax.set_xlabel("input", fontsize=_TICK + 1)
    ax.set_ylabel("output", fontsize=_TICK + 1)
    if q * r <= 160:
        for i in range(q):
            for j in range(r):
                v = values[i, j]
                if kind == "coverage":
                    text = "–" if math.isnan(v) else f"{100 * v:.0f}%"
                else:
                    text = "∞" if v == np.inf else ("–" if math.isnan(v) else f"{v:.2g}")
                shade = norm(v) if np.isfinite(v) else 0.5
                dark = kind == "coverage" or (np.ma.is_masked(shade) or float(shade) > 0.55)
                ax.text(
                    j,
                    i,
                    text,
                    ha="center",
                    va="center",
                    fontsize=_TICK - 1,
                    color="k" if dark else "w",
                )


def channel_maps_figure(summary: ChannelSummary) -> Any:
    """Two maps, outputs by inputs: the relative width and the coverage of every channel.

    Examples
    --------
    >>> from intervalsysid.examples.demo import example_mimo_run
    >>> fig = channel_maps_figure(channel_summary(example_mimo_run()))
    >>> [ax.get_xlabel() for ax in fig.axes[:2]]
    ['input', 'input']
    """
    from matplotlib.figure import Figure

    q, r = summary.bound.shape
    out_names, out_prefix = display_names(summary.outputs)
    in_names, in_prefix = display_names(summary.inputs)
    fig = Figure(
        figsize=(2 * (1.6 + 0.55 * r) + 1.6, max(3.2, 0.19 * q + 1.9)), layout="constrained"
    )
    ax1, ax2 = fig.subplots(1, 2)
    _heatmap(fig, ax1, summary.relative_width, "width", out_names, in_names)
    _heatmap(fig, ax2, summary.coverage, "coverage", out_names, in_names)
    ax1.set_title("relative width", fontsize=_TICK + 2)
    ax2.set_title("coverage of the measured spectrum", fontsize=_TICK + 2)
    fig.suptitle(
        f"{summary.family} widened by each channel's bound{_names_note(out_prefix, in_prefix)}",
        fontsize=_TICK + 3,
        parse_math=False,
    )
    return fig


def singular_values_figure(result: MultichannelResult) -> Any | None:
    """``max sigma_max(G)`` of each discrete family (upper bound and attained) and
    ``sigma_max(G_hat)``; None without an analysis.

    Examples
    --------
    >>> from intervalsysid.examples.demo import example_mimo_run
    >>> singular_values_figure(example_mimo_run()) is None  # not analysed
    True
    """
    from matplotlib.figure import Figure

    names = [n for n, a in (result.analysis or {}).items() if a.family.domain == "z"]
    if not names:
        return None
    spec = result.spectrum
    valid = spec.valid & (spec.frequency_hz > 0)
    fs = spec.frequency_hz[valid]
    sig_hat = np.linalg.svd(spec.g_hat[valid], compute_uv=False)[:, 0] if fs.size else fs
    n = len(names)
    fig = Figure(figsize=(max(4.2 * n, 6.0), 3.6), layout="constrained")
    axes = np.asarray(fig.subplots(1, n, squeeze=False, sharex=True, sharey=True))[0]
    for ax, name in zip(axes, names, strict=True):
        sv = result.analysis[name].singular_values  # type: ignore[index]
        f = sv.frequency_hz
        pos = f > 0
        up = np.where(sv.unbounded | ~np.isfinite(sv.upper), np.nan, sv.upper)
        att = np.where(sv.unbounded | ~np.isfinite(sv.attained), np.nan, sv.attained)
        ax.plot(f[pos], up[pos], "C0-", linewidth=1.0, label="upper bound of max σ_max(G)")
        ax.plot(f[pos], att[pos], "C2--", linewidth=0.9, label="attained by a member")
        if sv.bound_frobenius:
            ax.plot(
                f[pos],
                (up + sv.bound_frobenius)[pos],
                "C0:",
                linewidth=0.9,
                label="upper + ||ΔG||_F",
            )
        ax.plot(fs, sig_hat, color="C1", linewidth=0.7, label="σ_max(G_hat) (measured)")
        if _unbounded_spans(ax, f[pos], sv.unbounded[pos]):
            ax.fill_between([], [], color="C3", alpha=0.15, linewidth=0, label=_UNBOUNDED_LABEL)
        ax.legend(loc="best", fontsize=_TICK)
        _log_axes(ax)
        ax.tick_params(labelsize=_TICK)
        ax.set_title(name, fontsize=_TICK + 2, parse_math=False)
        ax.set_xlabel(_frequency_label(spec.dt), fontsize=_TICK + 1)
    axes[0].set_ylabel("largest singular value", fontsize=_TICK + 1)
    fig.suptitle("Largest singular value over each discrete family", fontsize=_TICK + 3)
    return fig


def _range_text(r: Sequence[float] | None, scale: float = 1.0, digits: int = 4) -> str:
    if not r:
        return "–"
    return f"{scale * r[0]:.{digits}g}–{scale * r[1]:.{digits}g}"


def mode_shapes_figure(summary: ChannelSummary, max_modes: int = MAX_MODE_PANELS) -> Any | None:
    """Per mode (up to ``max_modes``), the residue-magnitude range of every channel.

    Outputs across; one range bar per input, side by side, with the nominal model's value
    marked.  None when the model has no modes.

    Examples
    --------
    >>> from intervalsysid.examples.demo import example_mimo_run
    >>> len(mode_shapes_figure(channel_summary(example_mimo_run())).axes)
    5
    """
    from matplotlib.figure import Figure

    k = min(len(summary.modes), int(max_modes))
    if k == 0:
        return None
    q, r = summary.bound.shape
    out_names, out_prefix = display_names(summary.outputs)
    in_names, in_prefix = display_names(summary.inputs)
    fig = Figure(
        figsize=(max(6.5, 0.3 * q * max(r, 2) / 2 + 2.0), 1.25 * k + 1.4), layout="constrained"
    )
    axes = np.asarray(fig.subplots(k, 1, squeeze=False, sharex=True))[:, 0]
    x = np.arange(q, dtype=float)
    offsets = (np.arange(r) - (r - 1) / 2) * min(0.7 / max(r, 1), 0.3)
    for n, ax in enumerate(axes):
        md = summary.modes[n]
        for j in range(r):
            lo, hi = summary.mode_lower[n, :, j], summary.mode_upper[n, :, j]
            xs = x + offsets[j]
            ax.vlines(xs, lo, hi, color=f"C{j % 10}", linewidth=3.0, alpha=0.6)
            ax.plot(
                xs,
                summary.mode_nominal[n, :, j],
                linestyle="none",
                marker="o",
                markersize=2.5,
                color=f"C{j % 10}",
            )
        ax.set_ylim(bottom=0.0)
        ax.tick_params(labelsize=_TICK)
        ax.grid(True, axis="y", alpha=0.3)
        zeta = _range_text(md.get("damping_ratio"), 100.0, 3)
        ax.set_title(
            f"mode {n + 1}: {_range_text(md.get('frequency_hz'), digits=5)} Hz, damping {zeta} %",
            fontsize=_TICK + 1,
            loc="left",
        )
    axes[-1].set_xticks(x, out_names, fontsize=_TICK, rotation=90 if q > 8 else 0, parse_math=False)
    axes[-1].set_xlim(-0.7, q - 0.3)
    axes[-1].set_xlabel("output", fontsize=_TICK + 1)
    fig.supylabel("|residue|", fontsize=_TICK + 2)
    from matplotlib.lines import Line2D

    handles = [
        Line2D(
            [],
            [],
            color=f"C{j % 10}",
            linewidth=3.0,
            alpha=0.6,
            marker="o",
            markersize=2.5,
            label=f"input {in_names[j]}: range (bar), nominal (dot)",
        )
        for j in range(r)
    ]
    fig.legend(handles=handles, loc="outside lower center", ncols=min(r, 4), fontsize=_TICK)
    more = f", first {k} of {len(summary.modes)} modes" if k < len(summary.modes) else ""
    fig.suptitle(
        f"Mode shapes: each channel's residue magnitude over the realised models{more}"
        f"{_names_note(out_prefix, in_prefix)}",
        fontsize=_TICK + 3,
        parse_math=False,
    )
    for t in fig.legends[0].get_texts():
        t.set_parse_math(False)
    return fig


def write_mimo_figures(
    folder: str | Path,
    result: MultichannelResult,
    channels: str | Iterable[Any] | None = None,
    family: str | None = None,
    formats: tuple[str, ...] = FORMATS,
) -> dict[str, Path]:
    """Write the figures of a multi-channel run (PNG and SVG) and ``channel_summary.json``.

    Parameters
    ----------
    folder : path
    result : MultichannelResult
    channels : str or iterable, optional
        The channel matrix's channels (:func:`choose_channels`; e.g. ``"y3/u1,y7/u2"``).
    family : str, optional
        The family shown per channel (default: :func:`report_family`).
    formats : tuple of str
        The figures' formats (default PNG and SVG); empty: no figure, only the summary.

    Returns
    -------
    dict
        ``name -> path``: the PNG of each figure of :data:`MIMO_FIGURES` drawn
        (``singular_values`` needs an analysis, ``mode_shapes`` modes) and
        ``channel_summary`` (the JSON file).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from intervalsysid.examples.demo import example_mimo_run
    >>> out = write_mimo_figures(pathlib.Path(tempfile.mkdtemp()), example_mimo_run())
    >>> sorted(out)  # doctest: +NORMALIZE_WHITESPACE
    ['channel_envelopes', 'channel_maps', 'channel_summary', 'mode_shapes']
    """
    folder = Path(folder)
    summary = channel_summary(result, channels, family)
    out: dict[str, Path] = {}
    drawers = {
        "channel_envelopes": lambda: channel_matrix_figure(result, summary),
        "channel_maps": lambda: channel_maps_figure(summary),
        "singular_values": lambda: singular_values_figure(result),
        "mode_shapes": lambda: mode_shapes_figure(summary),
    }
    for name in MIMO_FIGURES if formats else ():
        fig = drawers[name]()
        if fig is None:
            continue
        save_figure(fig, folder / name, formats)
        out[name] = folder / f"{name}.png"
    path = folder / SUMMARY_FILE
    path.write_text(
        json.dumps(summary.to_dict(), indent=1, allow_nan=False) + "\n", encoding="utf-8"
    )
    out["channel_summary"] = path
    return out


# ---------------------------------------------------------------------------- report.html


def _e(text: Any) -> str:
    return html.escape(str(text))


def render_mimo_report(
    record: Mapping[str, Any],
    figures: Mapping[str, Path] | None = None,
    summary: Mapping[str, Any] | None = None,
) -> str:
    """HTML text of the report of a multi-channel ``record`` (``result.json``).

    ``figures``: name -> PNG path (inlined as ``data:`` URIs; missing ones are left out);
    ``summary``: :meth:`ChannelSummary.to_dict` (default: read from
    ``figures["channel_summary"]`` when given).

    Examples
    --------
    >>> text = render_mimo_report({"command": "run", "data": {"samples": 8, "dt": 0.5,
    ...     "inputs": ["u"], "outputs": ["<y>"], "source": "d.csv"}})
    >>> "&lt;y&gt;" in text and "<y>" not in text
    True
    """
    from .html import _CSS, _fmt, _Raw, _table, _verdict
    from .html import _figure as _embed

    figs = dict(figures or {})
    if summary is None and figs.get("channel_summary") is not None:
        p = Path(figs["channel_summary"])
        if p.exists():
            summary = json.loads(p.read_text(encoding="utf-8"))
    data = record.get("data", {}) or {}
    outputs = list((record.get("channels") or {}).get("outputs") or data.get("outputs") or [])
    inputs = list((record.get("channels") or {}).get("inputs") or data.get("inputs") or [])
    q, r = len(outputs), len(inputs)
    out: list[str] = []
    title = f"intervalsysid {record.get('command', '')}: {data.get('source') or ''}"
    out.append(f"<h1>{_e(title)}</h1>")
    dt = data.get("dt")
    out.append(
        f"<p>{q} outputs &times; {r} inputs ({q * r} channels), {_fmt(data.get('samples'))} "
        f"samples at dt = {_fmt(dt)} s"
        + (" (no sampling period given: frequencies in cycles per sample)" if dt == 1 else "")
        + ".</p>"
    )
    out.append(
        _table(
            ["", "channels"],
            [["inputs", ", ".join(inputs)], ["outputs", ", ".join(outputs)]],
            left=2,
        )
    )
    warnings = record.get("warnings") or []
    if warnings:
        items = "".join(f"<li>{_e(w)}</li>" for w in warnings)
        out.append(f'<div class="warn"><b>Warnings</b><ul>{items}</ul></div>')

    nom = record.get("nominal")
    if nom:
        out.append("<h2>Nominal model (OKID/ERA)</h2>")
        hs = nom.get("hankel_shape") or [None, None]
        out.append(
            f"<p>Order {_fmt(nom.get('order'))}, numerator degree {_fmt(nom.get('num_degree'))}, "
            f"OKID observer order {_fmt(nom.get('observer_order'))}, ERA Hankel "
            f"{_fmt(hs[0])} &times; {_fmt(hs[1])} blocks; "
            + _verdict(nom.get("stable"), "stable", "unstable")
            + ".</p>"
        )
        out.append(
            _table(
                ["mode", "frequency (Hz)", "damping ratio", "|z|", "EMAC", "MSV", "MPC"],
                (
                    [
                        k + 1,
                        md.get("frequency_hz"),
                        md.get("damping_ratio"),
                        math.hypot(*md["pole"]) if md.get("pole") else None,
                        md.get("emac"),
                        md.get("msv"),
                        md.get("mpc"),
                    ]
                    for k, md in enumerate(nom.get("modes", []))
                ),
            )
        )
        fits = record.get("fit_percent") or []
        if fits:
            out.append("<p>Simulation fit per output:</p>")
            out.append(
                _table(
                    ["output", "fit (%)"],
                    ([name, fits[k] if k < len(fits) else None] for k, name in enumerate(outputs)),
                )
            )

    es = record.get("error_spectrum")
    if es:
        out.append("<h2>Model-error spectrum</h2>")
        out.append(
            f"<p>Estimator {_e(es.get('estimator'))} from {_fmt(es.get('records'))} record(s): "
            f"{_fmt(es.get('frequencies'))} frequencies, resolution "
            f"{_fmt(es.get('resolution_hz'), 4)} Hz; {_fmt(es.get('flagged'))} left out "
            f"({_fmt(es.get('ill_conditioned'))} with ill-conditioned inputs).</p>"
        )
        coh = es.get("coherence")
        if coh:
            out.append("<p>Multiple coherence of each output with the inputs:</p>")
            out.append(
                _table(
                    ["output", "median coherence", "least coherence"],
                    (
                        [name, _at(coh.get("median"), k), _at(coh.get("min"), k)]
                        for k, name in enumerate(outputs)
                    ),
                )
            )
        else:
            out.append("<p>No coherence (the DFT estimator gives none).</p>")

    sel = record.get("selection")
    if sel:
        out.append("<h2>Chosen frequencies and realisations</h2>")
        out.append(
            f"<p>{_fmt(sel.get('n_points'))} points where the largest singular value of G_e "
            f"exceeds {_fmt(sel.get('level'))} ({_e(sel.get('method'))} ranges).</p>"
        )
        out.append(
            _table(
                ["range (Hz)", "points"],
                (
                    [_Raw(f"{_fmt(rg['lo_hz'], 4)} &ndash; {_fmt(rg['hi_hz'], 4)}"), rg["points"]]
                    for rg in sel.get("ranges", [])
                ),
            )
        )
    real = record.get("realizations")
    if real:
        out.append(
            f"<p>{_fmt(real.get('n_points'))} realised models ({_e(real.get('weighting'))} "
            f"weighting), each fitting G_hat at its point to "
            f"{_fmt(real.get('max_fit_error'), 2)}; condition {_fmt(real.get('condition'), 3)}"
            + (
                f"; {len(real['skipped'])} point(s) skipped (Eq. 17 singular)"
                if real.get("skipped")
                else ""
            )
            + ".</p>"
        )

    out.append(_families_section(record))
    out.append(_channels_section(summary, figs, _embed, _table, _fmt))
    if figs.get("singular_values") is not None:
        out.append("<h2>Largest singular value</h2>")
        out.append(
            _embed(
                figs.get("singular_values"),
                "Largest singular value over each discrete family (upper bound and attained) "
                "with that of G_hat",
            )
        )
    out.append(_modes_section(summary, figs, _embed, _table))

    used = record.get("settings_used") or record.get("settings")
    if used:
        out.append("<h2>Settings used</h2>")
        out.append(_table(["setting", "value"], ([k, v] for k, v in used.items()), left=2))
    body = "\n".join(x for x in out if x)
    return (
        '<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
        f"<title>{_e(title)}</title><style>{_CSS}</style></head>"
        f"<body>\n{body}\n</body></html>\n"
    )


def _at(values: Any, k: int) -> Any:
    if isinstance(values, (list, tuple)) and k < len(values):
        return values[k]
    return None


def _families_section(record: Mapping[str, Any]) -> str:
    from .html import _fmt, _Raw, _table, _verdict

    fams = record.get("families") or {}
    if not fams:
        return ""
    analysis = record.get("analysis") or {}
    rows = []
    for name, fam in fams.items():
        num, den = fam.get("numerator", {}), fam.get("denominator", {})
        # A run's record names each family's file and its coordinate counts instead.
        counts = fam.get("coordinates") or [len(num.get("lower", [])), len(den.get("lower", []))]
        domain = fam.get("domain", "s" if name.startswith("continuous") else "z")
        an = analysis.get(name) if isinstance(analysis, Mapping) else None
        if an is None:
            verdict: Any = _Raw("&ndash; (not analysed)")
            method = margin = clusters = gap = None
        else:
            st = an.get("stability", {})
            verdict = _verdict(st.get("robustly_stable"), "robustly stable", "not robustly stable")
            method, margin = st.get("method"), st.get("margin")
            clusters = len(an.get("root_clusters", []))
            gap = (an.get("singular_values") or {}).get("relative_gap")
        rows.append(
            [
                name,
                domain,
                counts[0],
                counts[1],
                verdict,
                method,
                margin,
                clusters,
                None if gap is None else f"{100 * gap:.2g} %",
            ]
        )
    bound = (record.get("bound") or {}).get("value")
    flat = [v for row in bound for v in row] if isinstance(bound, list) and bound else []
    return "\n".join(
        [
            "<h2>Interval families</h2>",
            _table(
                [
                    "family",
                    "domain",
                    "numerator coordinates",
                    "denominator coordinates",
                    "shared denominator",
                    "method",
                    "margin",
                    "root clusters",
                    "σ_max upper / attained - 1",
                ],
                rows,
            ),
            f"<p>{html.escape(_MARGIN_NOTE)}</p>",
            (
                f"<p>Nonparametric bound per channel (constant): {_fmt(min(flat), 4)} to "
                f"{_fmt(max(flat), 4)}.</p>"
                if flat
                else ""
            ),
        ]
    )


def _channels_section(
    summary: Mapping[str, Any] | None, figs: Mapping[str, Path], embed: Any, table: Any, fmt: Any
) -> str:
    parts = ["<h2>Channels</h2>"]
    if summary:
        shown = summary.get("shown", [])
        how = {
            "all": "every channel",
            "given": "the channels asked for",
        }.get(
            summary.get("chosen_by"),
            f"the {len(shown)} channels with the largest relative error (peak |g_e| / peak "
            "|g0|) and the largest relative width (choose others with channels=, e.g. "
            "'y3/u1,y7/u2')",
        )
        parts.append(
            f"<p>Family {_e(summary.get('family'))} widened by each channel's bound, "
            f"on {fmt(summary.get('points'))} valid frequencies. The channel matrix shows "
            f"{_e(how)}: {_e(', '.join(shown))}.</p>"
        )
    parts.append(
        embed(figs.get("channel_envelopes"), "Channel envelopes with the measured spectrum")
    )
    parts.append(
        embed(figs.get("channel_maps"), "Relative width and coverage of the measured spectrum")
    )
    if summary:
        rows = [
            [
                c["output"],
                c["input"],
                c["bound"],
                c["peak_error"],
                c["relative_error"],
                c["relative_width"] if c["relative_width"] is not None else None,
                None if c["coverage"] is None else f"{100 * c['coverage']:.1f} %",
                c["shown"],
            ]
            for c in summary.get("channels", [])
        ]
        parts.append(
            table(
                [
                    "output",
                    "input",
                    "bound |ΔG|",
                    "peak |g_e|",
                    "peak |g_e| / peak |g0|",
                    "median width / |g0|",
                    "|G_hat| inside",
                    "in the matrix",
                ],
                rows,
                left=2,
            )
        )
    return "\n".join(p for p in parts if p)


def _modes_section(
    summary: Mapping[str, Any] | None,
    figs: Mapping[str, Path],
    embed: Any,
    table: Any,
) -> str:
    from .html import _range

    if not summary or not summary.get("modes"):
        return ""
    modes = summary["modes"]
    parts = [
        "<h2>Modes and mode shapes (structure 3, discrete)</h2>",
        table(
            ["mode", "kind", "frequency (Hz)", "damping ratio"],
            (
                [
                    k + 1,
                    md.get("kind"),
                    _range(md.get("frequency_hz"), 6),
                    _range(md.get("damping_ratio"), 4),
                ]
                for k, md in enumerate(modes)
            ),
        ),
        "<p>Mode-shape intervals: the range of each channel's residue magnitude |N(p)/d'(p)| "
        "over the realised models (and the nominal), per mode.</p>",
    ]
    outputs, inputs = summary.get("outputs", []), summary.get("inputs", [])
    rows = []
    for i, o in enumerate(outputs):
        for j, u in enumerate(inputs):
            row: list[Any] = [o, u]
            for md in modes:
                rm = md["residue_magnitude"]
                lo, hi = rm["lower"][i][j], rm["upper"][i][j]
                row.append(_range(None if lo is None or hi is None else [lo, hi], 4))
            rows.append(row)
    parts.append(
        table(["output", "input"] + [f"mode {k + 1}" for k in range(len(modes))], rows, left=2)
    )
    parts.append(
        embed(figs.get("mode_shapes"), "Mode shapes: residue-magnitude ranges per channel")
    )
    return "\n".join(parts)


def write_mimo_report(
    path: str | Path,
    record: Mapping[str, Any],
    figures: Mapping[str, Path] | None = None,
    summary: Mapping[str, Any] | None = None,
) -> Path:
    """Write the ``report.html`` of a multi-channel run (:func:`render_mimo_report`).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from intervalsysid.examples.demo import example_mimo_run
    >>> from intervalsysid.record import multichannel_record
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "report.html"
    >>> _ = write_mimo_report(path, multichannel_record(example_mimo_run(), "run"))
    >>> path.read_text().startswith("<!DOCTYPE html>")
    True
    """
    p = Path(path)
    p.write_text(render_mimo_report(record, figures, summary), encoding="utf-8")
    return p


# ---------------------------------------------------------------------------- model.mat
_MATLAB_KEYWORDS = frozenset(
    "break case catch classdef continue else elseif end for function global if otherwise "
    "parfor persistent return spmd switch try while".split()
)
_TOP_LEVEL = frozenset(
    {"A", "B", "C", "D", "num", "den", "dt", "inputs", "outputs", "bound", "nominal"}
    | {"families", "modes"}
)


def matlab_name(name: str, taken: Iterable[str] = ()) -> str:
    """A valid MATLAB identifier for ``name``, distinct from ``taken``.

    Letters, digits and underscores only, starting with a letter, at most 63 characters,
    not a keyword; a clash gets ``_2``, ``_3``, ...

    Examples
    --------
    >>> matlab_name("discrete structure-2"), matlab_name("2nd"), matlab_name("end")
    ('discrete_structure_2', 'f_2nd', 'f_end')
    >>> matlab_name("a", ["a"])
    'a_2'
    """
    base = re.sub(r"[^A-Za-z0-9_]", "_", str(name))
    if not base or not base[0].isalpha():
        base = "f_" + base
    if base in _MATLAB_KEYWORDS or keyword.iskeyword(base):
        base = "f_" + base
    base = base[:63]
    used = set(taken)
    out, k = base, 1
    while out in used:
        k += 1
        suffix = f"_{k}"
        out = base[: 63 - len(suffix)] + suffix
    return out


def _cell(names: Sequence[str]) -> NDArray[np.object_]:
    cell = np.empty((len(names),), dtype=object)
    cell[:] = [str(n) for n in names]
    return cell


def mimo_mat_contents(result: MultichannelResult) -> dict[str, Any]:
    """The variables of a multi-channel ``model.mat`` (see :func:`export_mimo_mat`).

    Examples
    --------
    >>> from intervalsysid.examples.demo import example_mimo_run
    >>> c = mimo_mat_contents(example_mimo_run())
    >>> c["discrete_structure2"]["num_basis"].shape[1:], c["families"]["discrete_structure2"]
    ((6, 2, 11), 'discrete_structure2')
    """
    nom = result.nominal
    spec = result.spectrum
    out: dict[str, Any] = {
        "A": nom.A,
        "B": nom.B,
        "C": nom.C,
        "D": nom.D,
        "num": nom.num,
        "den": nom.den,
        "dt": nom.dt,
        "inputs": _cell(spec.input_names),
        "outputs": _cell(spec.output_names),
        "bound": np.asarray(result.bound, dtype=float),
    }
    names: dict[str, str] = {}
    for name, fam in result.families.items():
        key = matlab_name(name, set(names) | _TOP_LEVEL)
        names[key] = name
        out[key] = {
            "name": name,
            "domain": fam.domain,
            "dt": np.nan if fam.dt is None else float(fam.dt),
            **box_fields(fam),
            "bound": np.zeros(fam.shape) if fam.bound_matrix is None else fam.bound_matrix,
        }
    out["families"] = names
    ms = mode_shape_intervals(result)
    k = len(ms["modes"])
    q, r = result.spectrum.shape

    def ranges(key: str) -> NDArray[np.float64]:
        return np.array(
            [md.get(key) or [np.nan, np.nan] for md in ms["modes"]], dtype=float
        ).reshape(k, 2)

    out["modes"] = {
        "frequency_hz": ranges("frequency_hz"),
        "damping_ratio": ranges("damping_ratio"),
        "residue_lower": np.asarray(ms["lower"], dtype=float).reshape(k, q, r),
        "residue_upper": np.asarray(ms["upper"], dtype=float).reshape(k, q, r),
        "residue_nominal": np.asarray(ms["nominal"], dtype=float).reshape(k, q, r),
    }
    return out


def export_mimo_mat(path: str | Path, result: MultichannelResult) -> Path:
    """Write the ``model.mat`` (MATLAB v5) of a multi-channel run.

    Variables: the nominal ``A, B, C, D``, ``num`` (``[outputs][inputs][coefficients]``),
    ``den``, ``dt``; ``inputs`` and ``outputs`` (cell arrays of names); ``bound``
    (``q x r``); one struct per family under a valid MATLAB name (``families`` maps each
    to the name as written) with ``num_nominal`` (``q x r x L``), ``num_basis``
    (``k x q x r x L``), ``num_lower``, ``num_upper``, ``den_nominal``, ``den_basis``
    (rows), ``den_lower``, ``den_upper``, ``bound``, ``domain``, ``dt``: a member is
    ``num_nominal + sum_k a_k num_basis(k, :, :, :)`` over ``den_nominal + b' den_basis``,
    coefficients in descending powers; ``modes``: frequency and damping ranges
    (``modes x 2``) and the residue-magnitude intervals (``modes x q x r``).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from scipy.io import loadmat
    >>> from intervalsysid.examples.demo import example_mimo_run
    >>> f = export_mimo_mat(pathlib.Path(tempfile.mkdtemp()) / "model.mat", example_mimo_run())
    >>> loadmat(f)["discrete_structure2"]["num_nominal"][0, 0].shape
    (6, 2, 11)
    """
    import io

    from scipy.io import savemat

    from .export import MAT_HEADER_TEXT, MAT_HEADER_TEXT_BYTES

    p = Path(path)
    buf = io.BytesIO()
    savemat(buf, mimo_mat_contents(result), do_compression=True, oned_as="row")
    data = bytearray(buf.getvalue())
    # A fixed header text instead of the creation date: identical runs, identical files.
    data[:MAT_HEADER_TEXT_BYTES] = MAT_HEADER_TEXT.ljust(MAT_HEADER_TEXT_BYTES).encode("ascii")
    p.write_bytes(bytes(data))
    return p


# ---------------------------------------------------------------------------- python-control
def to_control_members(
    family: MIMOFamily, members: Iterable[tuple[ArrayLike, ArrayLike]] | None = None
) -> list[Any]:
    """Members of a MIMO family as ``q x r`` python-control ``TransferFunction`` objects.

    Parameters
    ----------
    family : MIMOFamily
    members : iterable of (a, b), optional
        Box coordinates (numerator, denominator) of each member, e.g. from
        :meth:`~intervalsysid.interval.mimo.MIMOFamily.sample_members` zipped, or the
        attaining members of an analysis; default: the box centre.  Coordinates outside the
        box are refused.

    Returns
    -------
    list of control.TransferFunction
        Entry ``[i][j]`` is ``N_ij / d`` over the member's common denominator (leading zero
        coefficients dropped), ``dt`` the family's sampling period for ``"z"``, continuous
        for ``"s"``.

    Examples
    --------
    >>> from intervalsysid.interval.mimo_examples import mimo_example
    >>> fam = mimo_example()
    >>> (g,) = to_control_members(fam)
    >>> g.noutputs, g.ninputs, g.dt
    (3, 2, 0.1)
    """
    import control

    if members is None:
        members = [family.center()]
    kn, kd = family.n_params
    dt = family.dt if family.domain == "z" else 0
    out = []
    for k, member in enumerate(members):
        try:
            a_raw, b_raw = member
        except (TypeError, ValueError):
            raise InputError(
                f"member {k} must be a pair (a, b) of box coordinates, got {type(member).__name__}"
            ) from None
        a = np.asarray(a_raw, dtype=float).reshape(-1)
        b = np.asarray(b_raw, dtype=float).reshape(-1)
        if a.size != kn or b.size != kd:
            raise InputError(
                f"member {k} has {a.size} numerator and {b.size} denominator coordinates, the "
                f"family {kn} and {kd}: give one coordinate per basis element"
            )
        if not (family.numerator.contains(a) and family.denominator.contains(b)):
            raise InputError(
                f"member {k} lies outside the family's box: give coordinates inside it"
            )
        num, den = family.member(a, b)
        d = _strip(den)
        q, r = family.shape
        out.append(
            control.tf(
                [[_strip(num[i, j]) for j in range(r)] for i in range(q)],
                [[d for _ in range(r)] for _ in range(q)],
                dt,
            )
        )
    return out


def _strip(c: Iterable[float]) -> list[float]:
    values = [float(v) for v in c]
    while len(values) > 1 and values[0] == 0.0:
        values.pop(0)
    return values
