"""Figures of a run (the paper's Figs. 4-8), written as PNG and SVG.

Matplotlib is used through its object API (``matplotlib.figure.Figure``), never through
``pyplot``, so no display or global state is involved, and the files carry no date, so that
identical runs give identical files.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from ..interval._poly import companion_roots
from ..units import frequency_unit

if TYPE_CHECKING:
    from ..results import QuantifyResult

__all__ = [
    "FIGURE_DPI",
    "FORMATS",
    "PNG_COLOURS",
    "calibration_curve_figure",
    "cluster_figure",
    "envelope_figure",
    "error_figure",
    "fit_figure",
    "noise_figure",
    "save_figure",
    "study_coverage_figure",
]

FORMATS = ("png", "svg")
"""Every figure is written in these formats."""


def save_figure(fig: Any, stem: str | Path, formats: tuple[str, ...] = FORMATS) -> list[Path]:
    """Write ``fig`` as ``stem.png`` and ``stem.svg``; returns the paths.

    The figure is laid out once, for the PNG, and the SVG reuses that layout.  The PNG has
    a palette of 128 colours (:data:`PNG_COLOURS`; no dithering): a third of the size of a
    full-colour file and the same to the eye, so that a report embedding ten figures stays
    under 1 MB; the SVG keeps every colour.  The SVG's date and the PNG's software tag are
    left out, and SVG ids are derived from a fixed hash salt, so that identical runs give
    identical files.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from matplotlib.figure import Figure
    >>> fig = Figure(); _ = fig.subplots().plot([0, 1], [1, 0])
    >>> paths = save_figure(fig, pathlib.Path(tempfile.mkdtemp()) / "line")
    >>> [p.suffix for p in paths]
    ['.png', '.svg']
    """
    import matplotlib

    _plain_log_labels(fig)
    _minor_log_grid_as_lines(fig)
    stem = Path(stem)
    out = []
    with matplotlib.rc_context({"svg.hashsalt": "intervalsysid", "svg.fonttype": "none"}):
        for fmt in formats:
            # Appended, not with_suffix: a stem such as "victim.x_envelope" keeps its name.
            path = stem.parent / f"{stem.name}.{fmt}"
            if fmt == "png":
                _save_palette_png(fig, path)
            else:
                meta: dict[str, Any] = {"Date": None} if fmt == "svg" else {}
                fig.savefig(path, format=fmt, dpi=FIGURE_DPI, metadata=meta)
            out.append(path)
            # The layout found for the first format holds for the next: drawing it again
            # (constrained layout measures every tick label) was half of a figure's time.
            fig.set_layout_engine("none")
    return out


FIGURE_DPI = 110
"""Resolution of the PNG figures (dots per inch)."""

PNG_COLOURS = 128
"""Colours in a PNG figure's palette."""


def _save_palette_png(fig: Any, path: Path) -> None:
    """Render ``fig`` with Agg at :data:`FIGURE_DPI` and write it as a palette PNG."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from PIL import Image

    canvas = FigureCanvasAgg(fig)
    dpi = fig.dpi
    fig.set_dpi(FIGURE_DPI)
    try:
        canvas.draw()
        rgba = np.asarray(canvas.buffer_rgba())
    finally:
        fig.set_dpi(dpi)
    image = Image.fromarray(rgba[..., :3].copy(), "RGB").quantize(
        colors=PNG_COLOURS, method=Image.Quantize.FASTOCTREE, dither=Image.Dither.NONE
    )
    image.save(path, format="PNG", compress_level=6)


_SUPERSCRIPT = str.maketrans("0123456789-", "⁰¹²³⁴⁵⁶⁷⁸⁹⁻")


def _superscript_label(label: str) -> str:
    r"""Matplotlib's mathtext log label as plain text: ``$\mathdefault{10^{-4}}$`` -> ``10⁻⁴``.

    Examples
    --------
    >>> _superscript_label(r"$\mathdefault{10^{-4}}$")
    '10⁻⁴'
    >>> _superscript_label(r"$\mathdefault{2\times10^{1}}$")
    '2×10¹'
    >>> _superscript_label("")
    ''
    """
    import re

    body = label.strip("$").removeprefix(r"\mathdefault{").removesuffix("}")
    body = body.replace(r"\times", "×")
    return re.sub(r"\^\{([-0-9]+)\}", lambda m: m.group(1).translate(_SUPERSCRIPT), body)


def _plain_log_labels(fig: Any) -> None:
    """Label every log axis of ``fig`` in plain text with superscripts.

    The labels, and which ticks get one, are matplotlib's own; only the typesetting
    changes: parsing each ``10^{k}`` as mathtext, twice per figure (PNG and SVG), was a
    third of an envelope figure's time.
    """
    from matplotlib.ticker import LogFormatterSciNotation

    class PlainLogFormatter(LogFormatterSciNotation):
        def __call__(self, x: float, pos: int | None = None) -> str:
            return _superscript_label(super().__call__(x, pos))

    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            if axis.get_scale() != "log":
                continue
            for minor in (False, True):
                old = axis.get_minor_formatter() if minor else axis.get_major_formatter()
                if type(old) is not LogFormatterSciNotation:
                    continue  # a formatter the figure chose itself stays
                new = PlainLogFormatter(
                    base=old._base,
                    labelOnlyBase=old.labelOnlyBase,
                    minor_thresholds=old.minor_thresholds,
                    linthresh=old._linthresh,
                )
                (axis.set_minor_formatter if minor else axis.set_major_formatter)(new)


def _minor_log_grid_as_lines(fig: Any) -> None:
    """Draw the minor grid of each log axis as one line collection instead of ticks.

    A log axis over several decades has eight minor ticks per decade, and each is a tick
    object (two marks, a gridline, two labels) measured by the layout and drawn per format:
    they were half of an envelope figure's time.  The gridlines are drawn where the ticks'
    were, with the ticks' own style, at the final view limits, so the figure looks the same
    save for the short minor marks on the spines.  Axes without a minor grid keep their
    ticks.
    """
    from matplotlib.collections import LineCollection
    from matplotlib.ticker import NullLocator

    grids = []
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            if axis.get_scale() != "log" or not axis._minor_tick_kw.get("gridOn", False):
                continue
            lo, hi = sorted(axis.get_view_interval())
            locs = [v for v in axis.get_minor_locator()() if lo <= v <= hi]
            grids.append((ax, axis, locs, axis.get_minor_ticks(1)[0].gridline))
    # Shared axes share their locators: every location is read before any is replaced.
    for ax, axis, locs, style in grids:
        if axis is ax.xaxis:
            segments = [[(v, 0.0), (v, 1.0)] for v in locs]
            transform = ax.get_xaxis_transform()
        else:
            segments = [[(0.0, v), (1.0, v)] for v in locs]
            transform = ax.get_yaxis_transform()
        lines = LineCollection(
            segments,
            transform=transform,
            colors=style.get_color(),
            alpha=style.get_alpha(),
            linewidths=style.get_linewidth(),
            linestyles=style.get_linestyle(),
            zorder=style.get_zorder(),
        )
        ax.add_collection(lines, autolim=False)  # the view stays where the data put it
        axis.set_minor_locator(NullLocator())


_PLOT_POINTS = 4000
"""Lines are drawn with at most about this many points (peaks kept): a figure of a long
record renders in a second instead of minutes."""


def _decimate(f: ArrayLike, *ys: ArrayLike, points: int = _PLOT_POINTS) -> tuple[Any, ...]:
    """Keep, per bucket of consecutive points, the smallest and largest value of each line.

    Examples
    --------
    >>> f = np.arange(10.0); y = np.array([0, 5, 1, 1, 1, 1, 1, 1, -3, 1.0])
    >>> fd, yd = _decimate(f, y, points=4)
    >>> float(yd.max()), float(yd.min())
    (5.0, -3.0)
    """
    f = np.asarray(f, dtype=float)
    arrays = [np.asarray(y) for y in ys]
    n = f.size
    if n <= points:
        return (f, *arrays)
    bucket = int(np.ceil(2 * n / points))
    starts = np.arange(0, n, bucket)
    keep: set[int] = set()
    for y in arrays:
        mag = np.abs(y)
        mag = np.where(np.isfinite(mag), mag, 0.0)
        for st in starts:
            seg = mag[st : st + bucket]
            keep.add(int(st + np.argmin(seg)))
            keep.add(int(st + np.argmax(seg)))
    idx = np.array(sorted(keep))
    return (f[idx], *(y[idx] for y in arrays))


def _figure(rows: int = 1, cols: int = 1, size: tuple[float, float] = (8.0, 4.5)) -> Any:
    from matplotlib.figure import Figure

    fig = Figure(figsize=size, layout="constrained")
    return fig, fig.subplots(rows, cols, squeeze=False)


def _shade_ranges(ax: Any, result: QuantifyResult) -> None:
    for k, r in enumerate(result.selection.ranges):
        ax.axvspan(
            r.lo_hz,
            r.hi_hz,
            color="C2",
            alpha=0.12,
            linewidth=0,
            label="parametric ranges" if k == 0 else None,
        )


def error_figure(result: QuantifyResult, actual_response: ArrayLike | None = None) -> Any:
    """Fig. 4/6 analog: ``|g0|``, ``|g_e|`` and, on a benchmark, the true error ``|g - g0|``.

    Examples
    --------
    >>> from intervalsysid.examples.demo import example_run
    >>> error_figure(example_run()).axes[0].get_title()
    'Identified model and model error (Figs. 4, 6)'
    """
    spec = result.spectrum
    fig, axes = _figure()
    ax = axes[0, 0]
    pos = spec.frequency_hz > 0
    f = spec.frequency_hz[pos]
    ge = np.where(spec.valid, np.abs(spec.g_e), np.nan)[pos]
    lines = [np.abs(spec.g0[pos]), ge]
    if actual_response is not None:
        lines.append(np.abs(np.asarray(actual_response) - spec.g0)[pos])
    f, *lines = _decimate(f, *lines)
    ax.semilogy(f, lines[0], "C0-", lw=1.2, label="identified model |g0|")
    ax.semilogy(f, lines[1], "C1:", lw=1.0, label="estimated model error |g_e|")
    if actual_response is not None:
        ax.semilogy(f, lines[2], "k-", lw=0.8, label="true model error |g - g0|")
    ax.axhline(
        result.selection.level,
        color="C3",
        lw=0.8,
        ls="--",
        label=f"level {result.selection.level:.2g}",
    )
    _shade_ranges(ax, result)
    ax.set_xlabel(f"frequency ({frequency_unit(result.spectrum.dt)})")
    ax.set_ylabel("magnitude")
    ax.set_title("Identified model and model error (Figs. 4, 6)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="best", fontsize="small")
    return fig


def fit_figure(result: QuantifyResult) -> Any:
    """The measured output against the nominal model's simulated one (zero initial state,
    as the fit is scored), over the record: what the fit percentage means.

    Examples
    --------
    >>> from intervalsysid.examples.demo import example_run
    >>> fig = fit_figure(example_run())
    >>> fig.axes[0].get_title()[:33], [t.get_text() for t in fig.axes[0].get_legend().texts]
    ('Measured and simulated output (fi', ['measured y', 'simulated by the nominal model'])
    """
    ident = result.identified
    data = ident.data
    y = data.y[:, 0]
    yhat = y - result.spectrum.y_e  # y_e = y - yhat (Eq. 8)
    t = np.arange(data.samples) * data.dt
    unit = "samples" if frequency_unit(data.dt) != "Hz" else "s"
    t, y, yhat = _decimate(t, y, yhat)
    fig, axes = _figure(size=(8.0, 3.6))
    ax = axes[0, 0]
    ax.plot(t, y, "k-", lw=0.6, label="measured y")
    ax.plot(t, yhat, "C0-", lw=0.8, alpha=0.85, label="simulated by the nominal model")
    cv = ident.cross_validated_fit
    title = f"Measured and simulated output (fit {ident.fit_percent[0]:.1f} %"
    title += ")" if cv is None else f", cross-validated {cv[0]:.1f} %)"
    ax.set_title(title)
    ax.set_xlabel(f"time ({unit})")
    ax.set_ylabel(data.output_names[0] if data.output_names else "y")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper right", fontsize="small")
    return fig


def noise_figure(
    frequency_hz: ArrayLike,
    noise_free: ArrayLike,
    from_process: ArrayLike,
    measurement: ArrayLike,
) -> Any:
    """Fig. 5 analog: output spectra of the noise-free model and of the two noise sources.

    Examples
    --------
    >>> f = np.linspace(0, 25, 101)
    >>> rng = np.random.default_rng(0)
    >>> parts = [rng.standard_normal((200, 1)) for _ in range(3)]
    >>> noise_figure(f, *parts).axes[0].get_title()
    'Error from process and measurement noise (Fig. 5)'
    """
    f = np.asarray(frequency_hz, dtype=float)
    fig, axes = _figure()
    ax = axes[0, 0]
    pos = f > 0
    mags = [
        np.abs(np.fft.rfft(np.asarray(sig, dtype=float).ravel()))[pos]
        for sig in (noise_free, from_process, measurement)
    ]
    fd, *mags = _decimate(f[pos], *mags)
    for mag, style, label in zip(
        mags,
        ("C0-", "C1-", "C2-"),
        ("noise-free output", "output error from process noise", "measurement noise"),
        strict=True,
    ):
        ax.semilogy(fd, mag, style, lw=0.8, label=label)
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("|DFT|")
    ax.set_title("Error from process and measurement noise (Fig. 5)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="best", fontsize="small")
    return fig


def envelope_figure(result: QuantifyResult, family: str = "discrete_structure2") -> Any:
    """Fig. 7 analog: the combined envelope ``max|G| + |dG|``, ``min|G| - |dG|`` and ``|ghat|``.

    Examples
    --------
    >>> from intervalsysid.examples.demo import example_run
    >>> envelope_figure(example_run(), "discrete_structure2").axes[0].get_yscale()
    'log'
    """
    from ..interval import frequency_envelope, plot_envelope

    analysis = result.analysis[family]
    spec = result.spectrum
    envelope = analysis.envelope
    if envelope.frequency_hz.size > _PLOT_POINTS:
        # A long record: the figure gets its own grid, every k-th DFT point.
        step = int(np.ceil(envelope.frequency_hz.size / _PLOT_POINTS))
        envelope = frequency_envelope(analysis.family, envelope.frequency_hz[::step])
    dG = result.nonparametric.magnitude(envelope.frequency_hz) if result.nonparametric else None
    ghat = np.where(spec.valid, spec.g_hat, np.nan)
    fm, ghat = _decimate(spec.frequency_hz, ghat)
    fig = plot_envelope(
        envelope,
        measured=ghat,
        measured_frequency_hz=fm,
        additive_bound=dG,
        title=f"{family}: envelopes with |ΔG| and the estimated spectrum (Fig. 7)",
    )
    _shade_ranges(fig.axes[0], result)
    fig.axes[0].legend(loc="best", fontsize="small")
    fig.axes[-1].set_xlabel(f"frequency ({frequency_unit(result.spectrum.dt)})")
    upper = envelope.magnitude_upper
    finite = upper[np.isfinite(upper) & (upper > 0)]
    if finite.size:
        # Keep the view on the family, not on a lower envelope that touches zero.
        fig.axes[0].set_ylim(finite.min() / 30.0, finite.max() * 3.0)
    return fig


def cluster_figure(result: QuantifyResult, family: str = "discrete_structure2") -> Any:
    """Fig. 8 analog: root clusters of each mode with the poles of the realised models.

    The panels go by increasing frequency (the order of the report's cluster tables); the
    legend names the markers: the realised models' poles ``p^gamma`` (``*``), the nominal
    model's poles (``x``) and the box-centre member's (``+``).  A calibrated family is not
    built from the realised models, so the figure says so when some of their poles are
    outside its clusters.  A record without a time base (``dt = 1``) is labelled in cycles
    per sample.

    Examples
    --------
    >>> from intervalsysid.examples.demo import example_run
    >>> fig = cluster_figure(example_run(), "discrete_structure2")
    >>> len(fig.axes) >= 3, fig.axes[0].get_xlabel()
    (True, 'Re z')
    """
    analysis = result.analysis[family]
    m = result.nominal.order
    p0 = result.nominal.parameters()
    rows = result.realizations.delta_p
    if family.startswith("continuous"):
        from ..families.continuous import bilinear_deltas

        p_s0, rows = bilinear_deltas(rows, p0, m, result.nominal.num_degree, result.data.dt)
        p0 = p_s0
    # One batched eigenvalue call: a long record realises thousands of models.
    poles = companion_roots((p0 + np.atleast_2d(rows))[:, :m]).astype(complex).ravel()
    why = (
        "a calibrated family is sized by the bootstrap, not built from the realised models"
        if family.endswith("calibrated")
        else None
    )
    return analysis.plot_root_clusters(
        extra_roots=poles,
        extra_label="poles of the realised models p^γ",
        nominal_roots=np.roots(np.r_[1.0, p0[:m]]),
        title=f"{family}: root clusters and poles of the realised models (Fig. 8)",
        time_unit=_time_unit(result.data.dt),
        outside_note=why,
    )


def _time_unit(dt: float) -> str:
    """``"sample"`` for a record without a time base (``dt = 1``), else ``"s"``.

    Examples
    --------
    >>> _time_unit(1.0), _time_unit(0.02)
    ('sample', 's')
    """
    return "s" if frequency_unit(dt) == "Hz" else "sample"


def calibration_curve_figure(curves: Mapping[str, Mapping[str, Mapping[str, Any]]]) -> Any:
    """A calibration curve: delivered against stated coverage, with the diagonal.

    Parameters
    ----------
    curves : mapping
        ``{setting: {family: curve}}``, each curve a
        :meth:`~intervalsysid.families.calibration_curve.CalibrationCurve.to_dict`
        (``levels``, ``coverage``, ``standard_error``, optionally ``promised``), as the
        published coverage study keeps them: one colour per setting, one marker per family,
        bars of +-1.96 Monte Carlo standard errors, and (``promised``, of the first curve
        that has it) what the finite-sample rank of the calibration ratios promises.

    Examples
    --------
    >>> curve = {"levels": [0.8, 0.95], "coverage": [0.78, 0.93],
    ...          "standard_error": [0.04, 0.025]}
    >>> fig = calibration_curve_figure({"noise x1": {"discrete_calibrated": curve}})
    >>> fig.axes[0].get_xlabel()
    'stated level'
    """
    fig, axes = _figure(size=(6.5, 5.0))
    ax = axes[0, 0]
    shown = [
        (s, f, c)
        for s, fams in curves.items()
        for f, c in sorted(fams.items(), key=lambda fc: fc[0].startswith("continuous"))
    ]
    low = [
        np.min(
            np.r_[c["levels"], np.subtract(c["coverage"], 1.96 * np.asarray(c["standard_error"]))]
        )
        for _, _, c in shown
    ]
    lo = float(np.floor(20 * min([0.8, *low]) - 0.5) / 20)  # a margin below, on a 0.05 step
    ax.plot([lo, 1.0], [lo, 1.0], color="0.5", lw=0.8, ls="--", label="delivered = stated")
    markers = ("o", "s", "^", "D", "v")
    families = list(dict.fromkeys(f for _, f, _ in shown))
    settings = list(curves)
    step = 0.004  # side by side at each level, not on top of each other
    for i, (setting, family, c) in enumerate(shown):
        x = np.asarray(c["levels"], dtype=float) + step * (i - (len(shown) - 1) / 2)
        y = np.asarray(c["coverage"], dtype=float)
        se = np.asarray(c["standard_error"], dtype=float)
        ax.errorbar(
            x,
            y,
            yerr=1.96 * se,
            fmt=markers[families.index(family) % len(markers)],
            color=f"C{settings.index(setting) % 10}",
            ms=5,
            capsize=2,
            lw=0.9,
            label=f"{setting}, {family}",
        )
    promised = [c for _, _, c in shown if c.get("promised")]
    if promised:  # with few ratios the finite-sample rank promises less than the level
        ax.plot(
            promised[0]["levels"],
            promised[0]["promised"],
            ls="none",
            marker="_",
            ms=16,
            mew=1.5,
            color="0.25",
            label="what the rank of the ratios promises",
        )
    ax.set_xlim(lo, 1.0 + step * len(shown))
    ax.set_ylim(lo, 1.01)
    ax.set_xlabel("stated level")
    ax.set_ylabel("delivered coverage (bars: ±1.96 Monte Carlo SE)")
    ax.set_title("Calibration curve of the calibrated families")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="lower right", fontsize="small")
    return fig


def study_coverage_figure(summary: Mapping[str, Any], stated: float = 0.95) -> Any:
    """A coverage study's table as a figure: per family, the share of seeds whose actual
    model it holds, one colour per noise scale, with bars of +-1.96 Monte Carlo standard
    errors, and the calibrated families' stated level.

    Parameters
    ----------
    summary : mapping
        :func:`~intervalsysid.campaign.study_summary`'s (``settings`` ->
        ``families`` -> ``coverage``, ``standard_error``).
    stated : float
        The calibrated families' stated level (``run``'s default 0.95).

    Examples
    --------
    >>> s = {"benchmark": "minimast", "settings": {"1.0": {"seeds": 10, "families": {
    ...     "discrete_structure2": {"coverage": 0.6, "standard_error": 0.15}}}}}
    >>> study_coverage_figure(s).axes[0].get_xlabel()
    'share of seeds holding the actual model (bars: ±1.96 MC SE)'
    """
    settings = summary["settings"]
    families = list(dict.fromkeys(f for t in settings.values() for f in t["families"]))
    fig, axes = _figure(size=(7.0, 1.2 + 0.45 * max(1, len(families)) * max(1, len(settings))))
    ax = axes[0, 0]
    step = 0.8 / max(1, len(settings))
    for i, (scale, table) in enumerate(settings.items()):
        fams = table["families"]
        y = [families.index(f) + step * (i - (len(settings) - 1) / 2) for f in fams]
        c = np.array([v["coverage"] for v in fams.values()], dtype=float)
        se = np.array([v["standard_error"] for v in fams.values()], dtype=float)
        err = np.vstack([np.minimum(1.96 * se, c), np.minimum(1.96 * se, 1.0 - c)])
        ax.errorbar(
            c,
            y,
            xerr=err,
            fmt="o",
            color=f"C{i % 10}",
            ms=5,
            capsize=2,
            lw=0.9,
            label=f"noise x{float(scale):g} ({table['seeds']} seeds)",
        )
    if any(f.endswith("_calibrated") for f in families):
        ax.axvline(stated, color="0.4", ls="--", lw=0.8, label=f"stated level ({100 * stated:g} %)")
    ax.set_yticks(range(len(families)), [f.replace("_", " ") for f in families])
    ax.invert_yaxis()
    ax.set_xlim(-0.02, 1.02)
    ax.set_xlabel("share of seeds holding the actual model (bars: ±1.96 MC SE)")
    name = {"minimast": "Mini-Mast", "modal": "modal benchmark (2 x 6)"}
    title = name.get(str(summary.get("benchmark")), str(summary.get("benchmark")))
    ax.set_title(f"Coverage study: {title}")
    ax.grid(True, axis="x", alpha=0.3)
    ax.legend(loc="lower left", fontsize="small")
    return fig
