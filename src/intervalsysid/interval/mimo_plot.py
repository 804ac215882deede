"""Figures of a MIMO analysis: a grid of per-channel envelopes, the singular-value envelope.

Both return a :class:`matplotlib.figure.Figure` (no pyplot state, never shown).  Names from
a file (channels, titles) are drawn as written, never parsed as mathtext.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from intervalsysid.interval.envelope import Envelope

__all__ = ["plot_channel_envelopes", "plot_singular_value_envelope"]


def _band(ax: Any, f: Any, lo: Any, up: Any, color: str = "C0") -> None:
    """The band between two magnitude curves on log axes, with a readable range.

    A lower envelope that reaches 0 (a numerator zero on the boundary) would stretch the
    axis over hundreds of decades: the view starts six decades below the top instead.
    """
    pos = f > 0
    shown = np.concatenate([lo[pos], up[pos]])
    shown = shown[np.isfinite(shown) & (shown > 0)]
    top = float(shown.max()) if shown.size else 1.0
    floor = max(float(shown.min()) if shown.size else top, 1e-6 * top)
    ax.fill_between(
        f[pos], np.maximum(lo[pos], floor / 10.0), up[pos], color=color, alpha=0.25, linewidth=0
    )
    ax.plot(f[pos], up[pos], color=color, linewidth=0.8)
    ax.plot(f[pos], np.where(lo[pos] > 0, lo[pos], np.nan), color=color, linewidth=0.8)
    if top > floor * (1 + 1e-6):
        ax.set_ylim(floor / 1.5, top * 1.5)
    else:  # a flat envelope: a decade around it
        ax.set_ylim(top / 3.0, top * 3.0)


def plot_channel_envelopes(
    envelopes: Sequence[Sequence[Envelope]],
    outputs: Sequence[str],
    inputs: Sequence[str],
    *,
    bound: ArrayLike | None = None,
    title: str | None = None,
    panel_size: tuple[float, float] = (2.6, 2.0),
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

    q, r = len(outputs), len(inputs)
    fig = Figure(figsize=(panel_size[0] * r + 0.6, panel_size[1] * q + 0.6), layout="constrained")
    axes = np.asarray(fig.subplots(q, r, squeeze=False, sharex=True))
    dg = None if bound is None else np.broadcast_to(np.asarray(bound, dtype=float), (q, r))
    for i in range(q):
        for j in range(r):
            ax = axes[i, j]
            env = envelopes[i][j]
            f = env.frequency_hz
            up = np.where(env.unbounded, np.nan, env.magnitude_upper)
            lo = env.magnitude_lower
            _band(ax, f, lo, up)
            pos = f > 0
            if dg is not None and dg[i, j] > 0:
                low = lo - dg[i, j]
                ax.plot(f[pos], (up + dg[i, j])[pos], "k--", linewidth=0.7)
                ax.plot(f[pos], np.where(low > 0, low, np.nan)[pos], "k--", linewidth=0.7)
            if env.unbounded.any():
                ax.vlines(
                    env.unbounded_frequency_hz,
                    0,
                    1,
                    transform=ax.get_xaxis_transform(),
                    color="C3",
                    alpha=0.3,
                    linewidth=0.6,
                )
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.yaxis.set_minor_formatter(NullFormatter())
            ax.grid(True, which="both", alpha=0.3)
            ax.set_title(f"{outputs[i]} <- {inputs[j]}", fontsize="small", parse_math=False)
            ax.tick_params(labelsize="x-small")
            if i == q - 1:
                ax.set_xlabel("frequency (Hz)", fontsize="small")
            if j == 0:
                ax.set_ylabel("magnitude", fontsize="small")
    if title:
        fig.suptitle(title, parse_math=False)
    return fig


def plot_singular_value_envelope(
    sv: Any,
    *,
    title: str | None = None,
    figsize: tuple[float, float] = (8.0, 4.5),
) -> Any:
    """The upper bound and the attained value of ``max sigma_max(G)``, and the centre member.

    ``sv`` is a :class:`~intervalsysid.interval.mimo_analysis.SingularValueEnvelope`; with a
    nonparametric bound, ``upper + ||Delta G||_F`` is drawn dashed.

    Examples
    --------
    >>> from intervalsysid.interval.mimo_examples import mimo_example
    >>> from intervalsysid.interval.mimo_analysis import singular_value_envelope
    >>> fig = plot_singular_value_envelope(singular_value_envelope(mimo_example(), [0.1, 1.0]))
    >>> len(fig.axes)
    1
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, layout="constrained")
    ax = fig.subplots(1, 1)
    f = sv.frequency_hz
    pos = f > 0
    up = np.where(sv.unbounded, np.nan, sv.upper)
    att = np.where(sv.unbounded, np.nan, sv.attained)
    ax.plot(f[pos], up[pos], "C0-", linewidth=1.2, label="upper bound of max σ_max(G)")
    ax.plot(f[pos], att[pos], "C1--", linewidth=1.0, label="attained by a member")
    ax.plot(f[pos], sv.center[pos], "k:", linewidth=1.0, label="box-centre member")
    if sv.bound_frobenius:
        ax.plot(
            f[pos], (up + sv.bound_frobenius)[pos], "C0:", linewidth=1.0, label="upper + ||ΔG||_F"
        )
    if sv.unbounded.any():
        ax.vlines(
            sv.unbounded_frequency_hz,
            0,
            1,
            transform=ax.get_xaxis_transform(),
            color="C3",
            alpha=0.3,
            linewidth=0.8,
        )
        ax.plot([], [], color="C3", alpha=0.5, label="unbounded (pole on boundary)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("largest singular value")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="best", fontsize="small")
    if title:
        ax.set_title(title, parse_math=False)
    return fig
