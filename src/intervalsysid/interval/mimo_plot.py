"""Figures of a MIMO analysis: a grid of per-channel envelopes, the singular-value envelope.

Both return a :class:`matplotlib.figure.Figure` (no pyplot state, never shown), or draw into
given axes (``axes=`` / ``ax=``, e.g. a python-control ``bode_plot``'s with
``frequency_unit="rad/s"``) and return the artists.  Names from a file (channels, titles)
are drawn as written, never parsed as mathtext.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from intervalsysid.interval._display import frequency_factor, given_axes
from intervalsysid.interval.envelope import Envelope, unbounded_lines

__all__ = ["plot_channel_envelopes", "plot_singular_value_envelope"]


def _band(
    ax: Any, f: Any, lo: Any, up: Any, color: str = "C0", x: Any = None, limits: bool = True
) -> list[Any]:
    """The band between two magnitude curves on log axes, with a readable range.

    A lower envelope that reaches 0 (a numerator zero on the boundary) would stretch the
    axis over hundreds of decades: the view starts six decades below the top instead
    (``limits``: only on axes of our own figure).  ``x``: the frequencies in the axis' unit.
    """
    x = f if x is None else x
    pos = f > 0
    shown = np.concatenate([lo[pos], up[pos]])
    shown = shown[np.isfinite(shown) & (shown > 0)]
    top = float(shown.max()) if shown.size else 1.0
    floor = max(float(shown.min()) if shown.size else top, 1e-6 * top)
    artists = [
        ax.fill_between(
            x[pos],
            np.maximum(lo[pos], floor / 10.0),
            up[pos],
            color=color,
            alpha=0.25,
            linewidth=0,
            label="interval family",
        )
    ]
    artists += ax.plot(x[pos], up[pos], color=color, linewidth=0.8)
    artists += ax.plot(x[pos], np.where(lo[pos] > 0, lo[pos], np.nan), color=color, linewidth=0.8)
    if not limits:
        return artists
    if top > floor * (1 + 1e-6):
        ax.set_ylim(floor / 1.5, top * 1.5)
    else:  # a flat envelope: a decade around it
        ax.set_ylim(top / 3.0, top * 3.0)
    return artists


def plot_channel_envelopes(
    envelopes: Sequence[Sequence[Envelope]],
    outputs: Sequence[str],
    inputs: Sequence[str],
    *,
    bound: ArrayLike | None = None,
    title: str | None = None,
    panel_size: tuple[float, float] = (2.6, 2.0),
    axes: Any = None,
    frequency_unit: str = "Hz",
) -> Any:
    """One small magnitude-envelope panel per channel, outputs down and inputs across.

    Parameters
    ----------
    envelopes : sequence of sequence of Envelope
        ``[outputs][inputs]``.
    outputs, inputs : sequence of str
        Channel names (panel titles ``output <- input``).
    bound : array_like, optional
        A nonparametric bound per channel ``(q, r)`` (or one number): the curves
        ``max|G| + bound`` and ``min|G| - bound`` are drawn dashed.
    axes : array of matplotlib Axes, optional
        ``q x r`` axes to draw into (any shape with ``q r`` Axes, read row by row), e.g.
        ``control.bode_plot(sys).axes[0::2]`` (the magnitude rows of a MIMO Bode plot) with
        ``frequency_unit="rad/s"``; log scales are set, labels and limits left alone.
    frequency_unit : {"Hz", "rad/s"}

    Returns
    -------
    matplotlib.figure.Figure or list of artists
        A new figure, or the artists drawn into ``axes``.

    Examples
    --------
    >>> from intervalsysid.interval.mimo_examples import mimo_example
    >>> from intervalsysid.interval.mimo_analysis import channel_envelopes
    >>> fam = mimo_example()
    >>> fig = plot_channel_envelopes(channel_envelopes(fam, [0.1, 1.0, 4.0]), fam.outputs,
    ...                              fam.inputs, bound=fam.bound)
    >>> len(fig.axes)
    6
    """
    from matplotlib.figure import Figure
    from matplotlib.ticker import NullFormatter

    factor = frequency_factor(frequency_unit)
    q, r = len(outputs), len(inputs)
    given = given_axes(axes, q * r, "plot_channel_envelopes")
    fig = None
    if given is None:
        fig = Figure(
            figsize=(panel_size[0] * r + 0.6, panel_size[1] * q + 0.6), layout="constrained"
        )
        grid = np.asarray(fig.subplots(q, r, squeeze=False, sharex=True))
    else:
        grid = np.asarray(given[: q * r], dtype=object).reshape(q, r)
    dg = None if bound is None else np.broadcast_to(np.asarray(bound, dtype=float), (q, r))
    artists: list[Any] = []
    for i in range(q):
        for j in range(r):
            ax = grid[i, j]
            env = envelopes[i][j]
            f = env.frequency_hz
            x = f * factor
            up = np.where(env.unbounded, np.nan, env.magnitude_upper)
            lo = env.magnitude_lower
            artists += _band(ax, f, lo, up, x=x, limits=fig is not None)
            pos = f > 0
            if dg is not None and dg[i, j] > 0:
                low = lo - dg[i, j]
                artists += ax.plot(x[pos], (up + dg[i, j])[pos], "k--", linewidth=0.7)
                artists += ax.plot(
                    x[pos], np.where(low > 0, low, np.nan)[pos], "k--", linewidth=0.7
                )
            if env.unbounded.any():
                artists.append(unbounded_lines(ax, env.unbounded_frequency_hz * factor, 0.6))
            ax.set_xscale("log")
            ax.set_yscale("log")
            if fig is None:
                continue
            ax.yaxis.set_minor_formatter(NullFormatter())
            ax.grid(True, which="both", alpha=0.3)
            ax.set_title(f"{outputs[i]} <- {inputs[j]}", fontsize="small", parse_math=False)
            ax.tick_params(labelsize="x-small")
            if i == q - 1:
                ax.set_xlabel(f"frequency ({frequency_unit})", fontsize="small")
            if j == 0:
                ax.set_ylabel("magnitude", fontsize="small")
    if fig is None:
        return artists
    if title:
        fig.suptitle(title, parse_math=False)
    return fig


def plot_singular_value_envelope(
    sv: Any,
    *,
    title: str | None = None,
    figsize: tuple[float, float] = (8.0, 4.5),
    ax: Any = None,
    frequency_unit: str = "Hz",
) -> Any:
    """The upper bound and the attained value of ``max sigma_max(G)``, and the centre member.

    ``sv`` is a :class:`~intervalsysid.interval.mimo_analysis.SingularValueEnvelope`; with a
    nonparametric bound, ``upper + ||Delta G||_F`` is drawn dashed.  With ``ax`` (e.g. a
    python-control ``singular_values_plot``'s, with ``frequency_unit="rad/s"``) the curves
    are drawn into it and the artists returned (no labels, limits or legend set: the
    artists carry labels); else a new figure is returned.

    Examples
    --------
    >>> from intervalsysid.interval.mimo_examples import mimo_example
    >>> from intervalsysid.interval.mimo_analysis import singular_value_envelope
    >>> fig = plot_singular_value_envelope(singular_value_envelope(mimo_example(), [0.1, 1.0]))
    >>> len(fig.axes)
    1
    """
    from matplotlib.figure import Figure

    factor = frequency_factor(frequency_unit)
    given = given_axes(ax, 1, "plot_singular_value_envelope")
    fig = None
    if given is None:
        fig = Figure(figsize=figsize, layout="constrained")
        ax = fig.subplots(1, 1)
    else:
        ax = given[0]
    f = sv.frequency_hz
    x = f * factor
    pos = f > 0
    up = np.where(sv.unbounded, np.nan, sv.upper)
    att = np.where(sv.unbounded, np.nan, sv.attained)
    artists: list[Any] = []
    artists += ax.plot(x[pos], up[pos], "C0-", linewidth=1.2, label="upper bound of max σ_max(G)")
    artists += ax.plot(x[pos], att[pos], "C1--", linewidth=1.0, label="attained by a member")
    artists += ax.plot(x[pos], sv.center[pos], "k:", linewidth=1.0, label="box-centre member")
    if sv.bound_frobenius:
        artists += ax.plot(
            x[pos], (up + sv.bound_frobenius)[pos], "C0:", linewidth=1.0, label="upper + ||ΔG||_F"
        )
    if sv.unbounded.any():
        artists.append(unbounded_lines(ax, sv.unbounded_frequency_hz * factor))
        artists += ax.plot([], [], color="C3", alpha=0.5, label="unbounded (pole on boundary)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    if fig is None:
        return artists
    ax.set_xlabel(f"frequency ({frequency_unit})")
    ax.set_ylabel("largest singular value")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="best", fontsize="small")
    if title:
        ax.set_title(title, parse_math=False)
    return fig
