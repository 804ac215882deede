"""The self-contained ``report.html`` of a run: tables from ``result.json``, figures inline.

The report reads only the record (the ``result.json`` dictionary) and the PNG figures,
which it embeds as ``data:`` URIs: the file opens anywhere, with no network and nothing
beside it.
"""

from __future__ import annotations

import base64
import html
import io
import math
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from ..units import frequency_unit

__all__ = ["render_report", "write_report"]

_MARGIN_NOTE = (
    "The margin is the largest factor by which the parameter box can be scaled about the "
    "nominal model with the verdict still holding: above 1 the box is robustly stable with "
    "room to spare; below 1 the box itself is not robustly stable."
)
"""The stability margin in words (the multi-channel report, :mod:`.mimo`, uses it too)."""

# What a reader needs to interpret each table and figure, shown beside it: (term, text).
_DEFINITIONS = {
    "margin": (
        "Stability margin",
        _MARGIN_NOTE + " So a verdict and a margin below 1 do not contradict each other: \u201cnot "
        "robustly stable (margin 0.875)\u201d means that the box scaled about the nominal "
        "model by any factor below 0.875 is robustly stable, and the box itself (factor 1) "
        "is not. A margin shown as unbounded means no scaling up to a million destabilises "
        "the family.",
    ),
    "envelope": (
        "Envelope",
        "At each frequency, the range of |G| over every member of the "
        "family (the shaded band between min|G| and max|G|); widened by the nonparametric bound "
        "|\u0394G| it gives the lines max|G| + |\u0394G| and min|G| \u2212 |\u0394G|, which "
        "should hold the estimated spectrum |ghat|. \u201cUnbounded points\u201d are "
        "frequencies where some member has a pole on the unit circle at that very "
        "frequency, so that max|G| is infinite there.",
    ),
    "clusters": (
        "Root cluster",
        "A connected region of the complex plane where some member of "
        "the family has a pole (the roots of the denominator over the whole parameter box), "
        "drawn filled as an outer approximation; its frequency and damping ranges are those of "
        "the poles it holds. A cluster reaching past the unit circle (z) or the imaginary axis "
        "(s) holds unstable members (damping ratio below 0). Clusters are numbered by "
        "increasing frequency, as the figure's panels; their conjugate mirror images are left "
        "out.",
    ),
    "nonparametric": (
        "Nonparametric bound",
        "The additive uncertainty |\u0394G| that covers "
        "the model error |g_e| at the frequencies outside the parametric ranges (where the "
        "interval family does not account for it); the model set is the interval family plus "
        "any error of magnitude at most |\u0394G|.",
    ),
}


def _definition(key: str) -> str:
    term, text = _DEFINITIONS[key]
    return f'<p class="def"><b>{html.escape(term)}.</b> {html.escape(text)}</p>'


_CSS = """
body { font-family: system-ui, sans-serif; margin: 2em auto; max-width: 70em; color: #222;
       line-height: 1.4; padding: 0 1em; }
h1 { font-size: 1.6em; } h2 { font-size: 1.25em; margin-top: 2em; border-bottom: 1px solid #ccc; }
table { border-collapse: collapse; margin: 0.8em 0; font-size: 0.9em; }
th, td { border: 1px solid #ccc; padding: 0.25em 0.6em; text-align: right; }
th { background: #f3f3f3; } td.l, th.l { text-align: left; }
.warn { background: #fff4d6; border-left: 4px solid #e0a800; padding: 0.5em 1em; }
.bad { color: #b00020; font-weight: 600; } .good { color: #1b6e20; font-weight: 600; }
figure { margin: 1em 0; } figure img { max-width: 100%; border: 1px solid #eee; }
figcaption { font-size: 0.9em; color: #555; }
code { background: #f5f5f5; padding: 0 0.2em; }
p.def { font-size: 0.9em; color: #444; background: #f7f9fc; border-left: 3px solid #9ab;
        padding: 0.3em 0.8em; }
"""


class _Raw(str):
    """Markup that goes into a table cell as it is."""


def _fmt(x: Any, digits: int = 5) -> str:
    if isinstance(x, _Raw):
        return str(x)
    if x is None:
        return "&ndash;"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, int):
        return str(x)
    if isinstance(x, float):
        if not math.isfinite(x):
            return "&infin;" if x > 0 else "&ndash;"
        return f"{x:.{digits}g}"
    return html.escape(str(x))


def _table(
    header: Sequence[str], rows: Iterable[Sequence[Any]], left: int = 1, cls: str = ""
) -> str:
    head = "".join(
        f'<th class="l">{html.escape(h)}</th>' if i < left else f"<th>{html.escape(h)}</th>"
        for i, h in enumerate(header)
    )
    body = []
    for row in rows:
        cells = "".join(
            f'<td class="l">{_fmt(c)}</td>' if i < left else f"<td>{_fmt(c)}</td>"
            for i, c in enumerate(row)
        )
        body.append(f"<tr>{cells}</tr>")
    return (
        f'<table class="{cls}"><thead><tr>{head}</tr></thead><tbody>{"".join(body)}</tbody></table>'
    )


def _inline_png(path: Path) -> bytes:
    """The PNG of ``path`` as the report embeds it: with a palette of at most 128 colours
    (no dithering), as :func:`~intervalsysid.report.figures.save_figure` writes them (then
    the file itself), so that a report of ten figures stays under 1 MB."""
    from PIL import Image

    from .figures import PNG_COLOURS

    data = Path(path).read_bytes()
    with Image.open(io.BytesIO(data)) as im:
        if im.mode == "P":
            return data
        pal = im.convert("RGB").quantize(
            colors=PNG_COLOURS, method=Image.Quantize.FASTOCTREE, dither=Image.Dither.NONE
        )
    out = io.BytesIO()
    pal.save(out, format="PNG", compress_level=6)
    return out.getvalue()


def _figure(path: Path | None, caption: str) -> str:
    if path is None or not Path(path).exists():
        return ""
    data = base64.b64encode(_inline_png(Path(path))).decode("ascii")
    return (
        f'<figure><img src="data:image/png;base64,{data}" alt="{html.escape(caption)}">'
        f"<figcaption>{html.escape(caption)}</figcaption></figure>"
    )


def _verdict(ok: bool | None, yes: str, no: str) -> _Raw:
    if ok is None:
        return _Raw("&ndash;")
    return _Raw(f'<span class="good">{yes}</span>' if ok else f'<span class="bad">{no}</span>')


def render_report(
    record: Mapping[str, Any],
    figures: Mapping[str, Path] | None = None,
    study: Mapping[str, Any] | None = None,
) -> str:
    """HTML text of the report of ``record`` with the PNG ``figures`` (name -> path) inline.

    Figure names used: ``error``, ``noise``, ``envelope_<family>``, ``clusters_<family>``.
    ``study``: the published coverage study of the benchmark (shown for a benchmark run).

    Examples
    --------
    >>> text = render_report({"command": "identify", "data": {"samples": 10, "dt": 0.1,
    ...                        "inputs": ["u"], "outputs": ["y"], "source": "x.csv"}})
    >>> text.startswith("<!DOCTYPE html>") and "x.csv" in text
    True
    """
    figs = dict(figures or {})
    out: list[str] = []
    data = record.get("data", {})
    title = f"intervalsysid {record.get('command', '')}: {data.get('source') or ''}"
    out.append(f"<h1>{html.escape(title)}</h1>")
    dt = data.get("dt")
    fu = frequency_unit(dt) if isinstance(dt, (int, float)) else "Hz"
    per_sample = fu != "Hz"
    out.append(
        "<p>"
        + _fmt(data.get("samples"))
        + (
            " samples at dt = 1, taken as a record without a time base (one sample is the "
            "unit of time): every frequency in this report is in cycles/sample (Hz only if "
            "the samples are 1 s apart)"
            if per_sample
            else f" samples at dt = {_fmt(dt)} s"
        )
        + "; inputs "
        + html.escape(", ".join(data.get("inputs", [])))
        + "; outputs "
        + html.escape(", ".join(data.get("outputs", [])))
        + ".</p>"
    )
    warnings = record.get("warnings") or []
    if warnings:
        items = "".join(f"<li>{html.escape(w)}</li>" for w in warnings)
        out.append(f'<div class="warn"><b>Warnings</b><ul>{items}</ul></div>')
    if record.get("families") and not figs:
        out.append(
            "<p><i>No figures: the run was written without them (<code>--figures none</code>); "
            "every number is in the tables below and in result.json.</i></p>"
        )

    nom = record.get("nominal")
    if nom:
        out.append("<h2>Nominal model (OKID/ERA)</h2>")
        fits = record.get("fit_percent") or []
        out.append(
            f"<p>Order {nom['order']}, numerator degree {nom['num_degree']}, OKID observer "
            f"order {nom['observer_order']}, ERA Hankel {nom['hankel_shape'][0]} x "
            f"{nom['hankel_shape'][1]} blocks; simulation fit "
            + ", ".join(f"{_fmt(f, 4)} %" for f in fits)
            + (
                "; cross-validated fit (identified on the first 70 %, validated on the rest) "
                + ", ".join(f"{_fmt(f, 4)} %" for f in record["fit_percent_cross_validated"])
                if record.get("fit_percent_cross_validated")
                else ""
            )
            + "; "
            + _verdict(nom.get("stable"), "stable", "unstable")
            + ".</p>"
        )
        out.append(
            _table(
                ["mode", f"frequency ({fu})", "damping ratio", "|z|", "EMAC", "MSV"],
                (
                    [
                        k + 1,
                        md["frequency_hz"],
                        md["damping_ratio"],
                        math.hypot(*md["pole"]),
                        md["emac"],
                        md["msv"],
                    ]
                    for k, md in enumerate(nom.get("modes", []))
                ),
            )
        )
        out.append(
            _figure(figs.get("fit"), "Measured output and the nominal model's simulated output")
        )
        hsv = nom.get("hankel_singular_values", [])[: 2 * nom["order"] + 2]
        out.append(
            "<p>Hankel singular values (first "
            + str(len(hsv))
            + "): "
            + ", ".join(_fmt(v, 4) for v in hsv)
            + "</p>"
        )

    sel = record.get("selected")
    if sel:
        out.append("<h2>Model error and chosen frequencies</h2>")
        out.append(
            f"<p>{sel['n_points']} points where |g_e| exceeds {_fmt(sel['level'])} "
            f"({html.escape(sel['method'])} ranges; estimator "
            f"{html.escape(record['error_spectrum']['estimator'])}).</p>"
        )
        out.append(
            _table(
                [f"range ({fu})", "points", f"mode ({fu})", "source"],
                (
                    [
                        _Raw(f"{r['lo_hz']:.4g} &ndash; {r['hi_hz']:.4g}"),
                        r["points"],
                        r["mode_frequency_hz"],
                        r["source"],
                    ]
                    for r in sel["ranges"]
                ),
            )
        )
        for note in sel.get("notes", []):
            out.append(f"<p>{html.escape(note)}</p>")
        out.append(_figure(figs.get("error"), "Identified model and model error (Figs. 4, 6)"))
        out.append(_figure(figs.get("noise"), "Error from process and measurement noise (Fig. 5)"))
    real = record.get("realizations")
    if real:
        med = real.get("median_perp_ratio")
        worst_fit = real.get("max_fit_error")
        out.append(
            f"<p>Realisations ({html.escape(real['weighting'])} weighting, "
            f"{html.escape(real['method'])}): {real['n_points']} models, each fitting "
            f"ghat at its point to {_fmt(worst_fit, 2)}; "
            f"median |&Delta;g&#8869;|/|g_e| = {_fmt(med, 3)}; R(nominal) returns p0 to "
            f"{_fmt(real['nominal_refit_error'], 2)}.</p>"
        )
        if real.get("skipped"):
            out.append(f"<p>{len(real['skipped'])} point(s) skipped (Eq. 17 singular).</p>")

    bench = record.get("benchmark") or {}
    fams = record.get("families")
    if fams:
        out.append("<h2>Interval models</h2>")
        out.append(_tables_1_to_3(record, bench))
        s3 = (record.get("structure3") or {}).get("discrete")
        if s3:
            out.append("<h3>Structure 3: modal intervals</h3>")
            out.append(
                _table(
                    ["mode", f"frequency ({fu})", "damping ratio", "a intervals", "b intervals"],
                    (
                        [
                            k + 1,
                            _range(md["frequency_hz"]),
                            _range(md["damping_ratio"]),
                            _Raw("; ".join(_range(a) for a in md["a"])),
                            _Raw("; ".join(_range(b) for b in md["b"])),
                        ]
                        for k, md in enumerate(s3["modes"])
                    ),
                )
            )
        cm = record.get("calibrated_modes")
        if cm and cm.get("discrete"):
            out.append(_calibrated_modes_section(cm, fu))
    npb = record.get("nonparametric")
    if npb:
        out.append("<h2>Nonparametric bound</h2>")
        what = (
            f"constant |&Delta;G| = {_fmt(npb['value'])}"
            if npb["kind"] == "constant"
            else "weight W(z) = " + html.escape(_poly_text(npb["weight"]))
        )
        out.append(
            f"<p>{what} ({html.escape(npb['rule'])}); covers |g_e| at "
            f"{_fmt(100 * npb['covered_fraction'], 4)} % of the {npb['must_cover_points']} "
            f"frequencies outside the parametric ranges"
            + (
                f"; not at {len(npb['uncovered_frequency_hz'])} of them "
                f"(e.g. {', '.join(_fmt(f, 4) for f in npb['uncovered_frequency_hz'][:8])} {fu})"
                if npb["uncovered_frequency_hz"]
                else ""
            )
            + ".</p>"
        )
        out.append(_definition("nonparametric"))
    analysis = record.get("analysis")
    if analysis:
        out.append("<h2>Analysis of the families</h2>")
        check = record.get("envelope_check", {})
        true_check = bench.get("true_response_check", {})
        rows = []
        for name, an in analysis.items():
            if "skipped" in an:
                rows.append(
                    [
                        name,
                        _Raw('<span class="bad">not analysed</span>'),
                        an["skipped"],
                        None,
                        None,
                        None,
                        None,
                        None,
                    ]
                )
                continue
            st = an["stability"]
            ec = check.get(name, {})
            tc = true_check.get(name, {})
            rows.append(
                [
                    name,
                    _verdict(st["robustly_stable"], "robustly stable", "not robustly stable"),
                    st["method"],
                    _margin(st["margin"]),
                    len(an["root_clusters"]),
                    an["envelope"].get(
                        "unbounded_points", len(an["envelope"].get("unbounded_frequency_hz", []))
                    ),
                    None if not ec else f"{100 * ec['fraction']:.1f} %",
                    None if not tc else f"{100 * tc['fraction']:.1f} %",
                ]
            )
        out.append(
            _table(
                [
                    "family",
                    "stability",
                    "method",
                    "stability margin",
                    "clusters",
                    "unbounded points",
                    "|ghat| inside envelope + |ΔG|",
                    "true |g| inside (benchmark)",
                ],
                rows,
            )
        )
        out.append(_definition("margin"))
        envelopes = [
            _figure(figs.get(f"envelope_{name}"), f"{name}: envelopes (Fig. 7)")
            for name in analysis
            if name.startswith("discrete")
        ]
        if any(envelopes):
            out.append(_definition("envelope"))
            out += envelopes
        shown = [n for n in analysis if "skipped" not in analysis[n]]
        if shown:
            out.append(_definition("clusters"))
        for name in shown:
            out.append(_figure(figs.get(f"clusters_{name}"), f"{name}: root clusters (Fig. 8)"))
            domain = (record.get("families") or {}).get(name, {}).get("domain")
            if domain not in ("z", "s"):
                domain = "s" if name.startswith("continuous") else "z"
            out.append(_cluster_table(name, analysis[name]["root_clusters"], fu, domain))
    if bench.get("membership"):
        out.append("<h2>Benchmark: is the actual system inside?</h2>")
        out.append(
            _table(
                ["family", "actual parameters inside", "denominator", "numerator"],
                (
                    [
                        name,
                        v["inside"],
                        f"{sum(v['denominator_inside'])}/{len(v['denominator_inside'])}",
                        f"{sum(v['numerator_inside'])}/{len(v['numerator_inside'])}",
                    ]
                    for name, v in bench["membership"].items()
                ),
            )
        )
    out.append(_side_by_side(record, bench, study, figs))
    used = record.get("settings_used") or record.get("settings")
    if used:
        out.append("<h2>Settings used</h2>")
        out.append(
            _table(["setting", "value"], _settings_rows(used, record.get("selected")), left=2)
        )
    body = "\n".join(x for x in out if x)
    return (
        '<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
        f"<title>{html.escape(title)}</title><style>{_CSS}</style></head>"
        f"<body>\n{body}\n</body></html>\n"
    )


def _calibrated_modes_section(cm: Mapping[str, Any], fu: str) -> str:
    """The calibrated family's modal intervals (``result.json`` ``calibrated_modes``)."""
    source = "the redraws' poles" if cm.get("source") == "redraws" else "the family's box"
    rows = (
        [
            k + 1,
            md["nominal_frequency_hz"],
            _range(md["frequency_hz"]),
            md["nominal_damping_ratio"],
            _range(md["damping_ratio"]),
            _Raw(_fmt(md["factor"], 3)),
        ]
        for k, md in enumerate(cm["discrete"]["modes"])
    )
    return "".join(
        [
            f"<h3>Calibrated family: modal intervals ({_fmt(100 * cm['level'], 3)} %, "
            f"from {source})</h3>",
            f"<p>{html.escape(cm['rule'])} ({html.escape(cm['method'])}, {cm['draws']} "
            "redraws). Each mode's pair of intervals holds its frequency and damping together "
            "at the stated level; structure 3 above gives ranges over the realised models, "
            "which carry no level.</p>",
            _table(
                [
                    "mode",
                    f"nominal frequency ({fu})",
                    f"frequency ({fu})",
                    "nominal damping ratio",
                    "damping ratio",
                    "factor k",
                ],
                rows,
            ),
        ]
    )


def _range(r: Sequence[float] | None, digits: int = 5) -> _Raw:
    if not r:
        return _Raw("&ndash;")
    return _Raw(f"{_fmt(r[0], digits)} &ndash; {_fmt(r[1], digits)}")


def _margin(value: float | None) -> Any:
    """The stability margin; JSON null (no destabilising scaling up to 1e6) in words."""
    if value is None:
        return "unbounded"
    return value


def _order_key(cluster: Mapping[str, Any]) -> tuple[float, float]:
    """Increasing frequency, as the panels of the root-cluster figure (null: unbounded)."""
    lo, hi = cluster["frequency_hz"]
    return (math.inf if lo is None else lo, math.inf if hi is None else hi)


def _cluster_table(
    name: str, clusters: Sequence[Mapping[str, Any]], fu: str, domain: str = "z"
) -> str:
    """The clusters in the upper half plane, by increasing frequency, ranges in words.

    A frequency range from 0 means the cluster holds ``z = 1`` (``s = 0``), on the stability
    boundary; an unbounded one (JSON null) that it holds ``z = 0``, where ``s = log(z) / dt``
    runs off to minus infinity.
    """
    boundary = "z = 1" if domain == "z" else "s = 0"
    upper = sorted((c for c in clusters if max(p[1] for p in c["polygon"]) >= 0), key=_order_key)
    if not upper:
        return ""
    rows = []
    for k, c in enumerate(upper):
        f_lo, f_hi = c["frequency_hz"]
        z_lo, z_hi = c["damping_ratio"]
        notes = []
        if f_lo == 0:
            notes.append(
                f"holds {boundary}, on the stability boundary: frequency down to 0 and every "
                "damping ratio from -1 to 1"
            )
        if f_hi is None and f_lo is not None and domain == "z":
            notes.append(
                "holds z = 0 (a pole at the origin, where the natural frequency is unbounded)"
            )
        if z_lo is not None and z_lo < 0 and f_lo != 0:
            notes.append("damping below 0: holds unstable members")
        rows.append(
            [
                k + 1,
                _words_range(f_lo, f_hi, "frequency"),
                _words_range(z_lo, z_hi, "damping"),
                "; ".join(notes),
            ]
        )
    return _table([f"{name} cluster", f"frequency ({fu})", "damping ratio", "note"], rows)


def _words_range(lo: float | None, hi: float | None, what: str) -> _Raw:
    """``lo – hi``, an end that JSON stores as null written as a word."""
    if lo is None and hi is None:
        return _Raw(f"undefined (no finite {what} in the cluster)")
    if hi is None:
        return _Raw(f"{_fmt(lo)} &ndash; unbounded")
    if lo is None:
        return _Raw(f"unbounded &ndash; {_fmt(hi)}")
    return _Raw(f"{_fmt(lo)} &ndash; {_fmt(hi)}")


def _settings_rows(
    used: Mapping[str, Any], selected: Mapping[str, Any] | None
) -> Iterable[list[Any]]:
    """The settings as given, except how the ranges were chosen: the method actually used.

    ``auto_ranges`` records whether ``--auto-ranges`` was given; without ``--ranges`` the
    ranges are chosen automatically all the same, and the table says so.
    """
    method = (selected or {}).get("method")
    for key, value in used.items():
        if key == "auto_ranges" and method is not None:
            if method == "auto":
                value = "yes (--auto-ranges)" if value else "yes (the default: no --ranges given)"
            else:
                value = "no (--ranges given)"
        elif key == "ranges" and value is None and method == "auto":
            value = "none given (chosen around the identified modes)"
        yield [key, value]


def _poly_text(tf: Mapping[str, Any]) -> str:
    num = " ".join(f"{c:+.4g}" for c in tf["numerator"])
    den = " ".join(f"{c:+.4g}" for c in tf["denominator"])
    return f"[{num}] / [{den}]"


def _tables_1_to_3(record: Mapping[str, Any], bench: Mapping[str, Any]) -> str:
    fams = record["families"]
    s1 = fams["discrete_structure1"]
    s2 = fams["discrete_structure2"]
    nom = record["nominal"]
    m = nom["order"]
    p0 = nom["parameters"]
    actual = (bench.get("actual") or {}).get("parameters")
    lo = s1["denominator"]["lower"] + s1["numerator"]["lower"]
    hi = s1["denominator"]["upper"] + s1["numerator"]["upper"]
    names = [f"d{k}" for k in range(m - 1, -1, -1)] + [
        f"n{k}" for k in range(nom["num_degree"], -1, -1)
    ]
    header = ["coefficient", "p0", "p-", "p+"] + (["p (actual)", "inside"] if actual else [])
    rows = []
    for k, name in enumerate(names):
        row: list[Any] = [name, p0[k], p0[k] + lo[k], p0[k] + hi[k]]
        if actual:
            row += [actual[k], p0[k] + lo[k] <= actual[k] <= p0[k] + hi[k]]
        rows.append(row)
    out = ["<h3>Table 1: structure 1 (discrete)</h3>", _table(header, rows)]
    sv = record["structure2_singular_values"]["den"]
    lengths = sorted(
        (u - lo_)
        for lo_, u in zip(s1["denominator"]["lower"], s1["denominator"]["upper"], strict=True)
    )[::-1]
    out += [
        "<h3>Table 2: singular values of &Delta;<sub>d</sub> and structure-1 interval lengths</h3>",
        _table(["#", "SVD(Δd)", "length"], ([k + 1, sv[k], lengths[k]] for k in range(m))),
    ]
    table3 = bench.get("table3")
    rows3 = []
    for part, key in (("q", "denominator"), ("r", "numerator")):
        poly = s2[key]
        svs = record["structure2_singular_values"]["den" if key == "denominator" else "num"]
        truth = [row[2] for row in table3[key]] if table3 else None
        for k in range(len(poly["lower"])):
            row = [f"{part}{k + 1}", poly["lower"][k], poly["upper"][k], svs[k]]
            if truth is not None:
                row += [truth[k], poly["lower"][k] <= truth[k] <= poly["upper"][k]]
            rows3.append(row)
    header3 = ["basis", "lower", "upper", "singular value"] + (
        ["true coordinate", "inside"] if table3 else []
    )
    out += ["<h3>Table 3: structure 2 (discrete)</h3>", _table(header3, rows3)]
    return "\n".join(out)


def _side_by_side(
    record: Mapping[str, Any],
    bench: Mapping[str, Any],
    study: Mapping[str, Any] | None,
    figures: Mapping[str, Path] | None = None,
) -> str:
    """Every family next to each other: discrete and continuous, analysed or not."""
    analysis = record.get("analysis") or {}
    check = record.get("envelope_check") or {}
    names = list(analysis)
    if not names:
        return ""
    membership = bench.get("membership") or {}
    true_check = bench.get("true_response_check") or {}
    header = [
        "family",
        "median width of envelope + |ΔG| / |g0|",
        "robustly stable",
        "stability margin",
        "|ghat| inside",
    ]
    if membership:
        header += ["actual parameters inside (this run)", "true |g| inside (this run)"]
    rows = []
    for n in names:
        if "skipped" in analysis[n]:
            rows.append(
                [n, _Raw('<span class="bad">not analysed</span>'), None, None, None]
                + ([None, None] if membership else [])
            )
            continue
        st = analysis[n]["stability"]
        width = check.get(n, {}).get("median_width")
        row: list[Any] = [
            n,
            "unbounded" if n in check and width is None else width,
            st["robustly_stable"],
            _margin(st["margin"]),
            None if n not in check else f"{100 * check[n]['fraction']:.1f} %",
        ]
        if membership:
            row += [
                membership.get(n, {}).get("inside"),
                None if n not in true_check else f"{100 * true_check[n]['fraction']:.1f} %",
            ]
        rows.append(row)
    out = ["<h2>Families side by side</h2>", _table(header, rows)]
    if any(n not in check for n in names):
        out.append(
            "<p>The envelope columns are for the discrete families, whose envelopes are on "
            "the DFT grid of |ghat|; a continuous family is analysed on its own frequency "
            "grid (&ndash;).</p>"
        )
    cal = record.get("calibration") or {}
    if "discrete_calibrated" in cal:
        c = cal["discrete_calibrated"]
        out.append(
            f"<p>The calibrated family: {html.escape(c['rule'])}; level {_fmt(c['level'])}, "
            f"factor k = {_fmt(c['factor'], 4)}, {c['draws']} draws.</p>"
        )
    if study and membership:
        out.append(_study_table(study))
        out.append(_curve_section(study, (figures or {}).get("calibration_curve")))
    return "\n".join(out)


def _study_table(study: Mapping[str, Any]) -> str:
    """The published coverage study of the benchmark (docs/coverage.md)."""
    rows = []
    for label, res in study.get("configurations", {}).items():
        for fam, f in res.get("families", {}).items():
            rows.append([label, fam, f.get("inside"), f.get("response_all"), f.get("width")])
    if not rows:
        return ""
    pct = [
        [
            r[0],
            r[1],
            None if r[2] is None else f"{100 * r[2]:.0f} %",
            None if r[3] is None else f"{100 * r[3]:.0f} %",
            r[4],
        ]
        for r in rows
    ]
    return (
        f"<h3>Coverage study of the benchmark ({html.escape(str(study.get('seeds')))} seeds "
        "per setting; docs/coverage.md)</h3>"
        + _table(
            [
                "setting",
                "family",
                "runs with the actual parameters inside",
                "runs with the true response inside envelope + |ΔG| at every frequency",
                "median width / |g0|",
            ],
            pct,
            left=2,
        )
    )


def _curve_section(study: Mapping[str, Any], figure: Path | None) -> str:
    """The published study's calibration curve: delivered against stated coverage.

    Examples
    --------
    >>> curve = {"levels": [0.8, 0.95], "coverage": [0.78, 0.93],
    ...          "standard_error": [0.041, 0.026], "promised": [0.805, 0.951]}
    >>> text = _curve_section({"seeds": 100, "calibration_curve": {"rule": "double",
    ...     "configurations": {"noise x1": {"discrete_calibrated": curve}}}}, None)
    >>> "78 % &plusmn; 4.1" in text and "<th>95 %</th>" in text
    True
    >>> _curve_section({}, None)
    ''
    """
    curve = study.get("calibration_curve") or {}
    confs = curve.get("configurations") or {}
    shown = [
        (s, f, c)
        for s, fams in confs.items()
        for f, c in sorted(fams.items(), key=lambda fc: fc[0].startswith("continuous"))
    ]
    if not shown:
        return ""
    levels = shown[0][2]["levels"]
    rows = []
    for setting, family, c in shown:
        cells = [
            _Raw(f"{100 * cov:.0f} % &plusmn; {100 * se:.1f}")
            for cov, se in zip(c["coverage"], c["standard_error"], strict=True)
        ]
        rows.append([setting, family, *cells])
    promised = shown[0][2].get("promised")
    rule = curve.get("rule")
    return (
        "<h3>Calibration curve: the calibrated families sized at each stated level from the "
        f"same bootstrap ({html.escape(str(study.get('seeds')))} seeds per setting"
        + (f"; rule {html.escape(str(rule))}" if rule else "")
        + "; docs/calibration.md)</h3>"
        + _table(
            ["setting", "family", *(f"{100 * lv:g} %" for lv in levels)],
            rows,
            left=2,
        )
        + "<p>Share of runs whose family at that level holds the actual parameters, "
        "&plusmn; its Monte Carlo standard error sqrt(c (1 - c) / n)"
        + (
            "; the finite-sample rank of the factor's ratios promises "
            + ", ".join(f"{100 * p:.1f} %" for p in promised)
            + " at these levels"
            if promised
            else ""
        )
        + ".</p>"
        + _figure(figure, "calibration curve: delivered against stated coverage, bars +-1.96 SE")
    )


def write_report(
    path: str | Path,
    record: Mapping[str, Any],
    figures: Mapping[str, Path] | None = None,
    study: Mapping[str, Any] | None = None,
) -> Path:
    """Write ``report.html``; returns its path.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from intervalsysid.examples.demo import example_run
    >>> from intervalsysid.record import quantify_record
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "report.html"
    >>> _ = write_report(path, quantify_record(example_run(), "run"), {})
    >>> path.read_text().startswith("<!DOCTYPE html>")
    True
    """
    p = Path(path)
    p.write_text(render_report(record, figures, study), encoding="utf-8")
    return p
