"""Batch runs: one settings file, many records, one run folder each, one summary table.

``intervalsysid batch`` runs ``intervalsysid run`` on every record of a folder, a glob or a
manifest, as the tasks of a campaign (:mod:`intervalsysid.campaign`: stored one by one,
resumable, on a Dask cluster or in this process).  This module holds what does not depend
on the command line:

- :func:`find_records`: the records, from folders, globs, files and a manifest (a TOML or
  JSON list of records, each with its data file, a name and its own settings);
- :func:`summary_row`: one row of the summary table, read from a run folder's
  ``result.json`` (and ``channel_summary.json`` for several channels) alone;
- :func:`write_summary`: ``summary.csv``, ``summary.html`` and ``summary.json``, each
  written atomically.

A record's name (from the manifest, else the file's stem) becomes the name of its run
folder and of its task only through :func:`~intervalsysid.outputs.safe_stem`: a name read
from a file never becomes a path unsanitised.
"""

from __future__ import annotations

import csv
import glob
import html
import io
import json
import os
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .errors import InputError
from .outputs import dumps_json, safe_stem, write_text_atomic

__all__ = [
    "DATA_SUFFIXES",
    "BatchRecord",
    "failed_row",
    "find_records",
    "read_manifest",
    "summary_columns",
    "summary_row",
    "write_summary",
]

DATA_SUFFIXES = (".csv", ".txt", ".tsv", ".dat", ".npz", ".mat", ".uff", ".unv")
"""The files a folder contributes as records (the formats ``load_data`` reads)."""

_RESERVED = ("data", "name")


@dataclass(frozen=True)
class BatchRecord:
    """One record of a batch: its run folder's name, its data file, its own settings.

    ``overrides`` are settings-file keys (those of ``intervalsysid run``) that replace the
    batch's settings for this record.
    """

    name: str
    data: Path
    overrides: Mapping[str, Any] = field(default_factory=dict)


def _name(text: str, taken: Iterable[str]) -> str:
    stem = safe_stem(text or "record", taken)
    return stem if stem[0].isalnum() else f"r{stem}"


def read_manifest(path: str | os.PathLike[str]) -> list[BatchRecord]:
    """The records of a manifest: TOML ``[[record]]`` tables or JSON ``{"record": [...]}``.

    Each record has ``data`` (a path, relative to the manifest's folder), optionally
    ``name`` (its run folder's, sanitised), and any settings of ``intervalsysid run`` for
    this record alone.

    Examples
    --------
    >>> import tempfile
    >>> d = Path(tempfile.mkdtemp())
    >>> _ = (d / "m.toml").write_text('[[record]]\\ndata = "a.csv"\\norder = 4\\n')
    >>> [(r.name, r.data.name, dict(r.overrides)) for r in read_manifest(d / "m.toml")]
    [('a', 'a.csv', {'order': 4})]
    """
    from .files import check_input_file

    p = check_input_file(path, "manifest", max_bytes=50_000_000)
    text = p.read_text(encoding="utf-8")
    try:
        if p.suffix.lower() == ".json":
            doc = json.loads(text)
        else:
            import tomllib

            doc = tomllib.loads(text)
    except ValueError as exc:
        raise InputError(
            f"manifest '{p}' is not valid {'JSON' if p.suffix.lower() == '.json' else 'TOML'} "
            f"({' '.join(str(exc).split())}): fix the file"
        ) from None
    items = doc.get("record") if isinstance(doc, dict) else None
    if not isinstance(items, list) or not items:
        raise InputError(
            f"manifest '{p}' lists no record: give [[record]] tables (TOML) or "
            '{"record": [...]} (JSON), each with a data = "FILE"'
        )
    out: list[BatchRecord] = []
    for i, item in enumerate(items, start=1):
        if not isinstance(item, dict) or not isinstance(item.get("data"), str):
            raise InputError(
                f"record {i} of manifest '{p}' has no data file: give data = \"FILE\" in it"
            )
        data = Path(item["data"])
        data = data if data.is_absolute() else p.parent / data
        name = _name(str(item.get("name") or data.stem), [r.name for r in out])
        overrides = {k: v for k, v in item.items() if k not in _RESERVED}
        out.append(BatchRecord(name, data, overrides))
    return out


def find_records(
    sources: Sequence[str | os.PathLike[str]], manifest: str | os.PathLike[str] | None = None
) -> list[BatchRecord]:
    """The batch's records: each source a data file, a folder (its data files, sorted) or a
    glob pattern (its matches, sorted); then the manifest's records.

    Names are unique (a repeated stem gets ``-2``, ``-3``, ...) and file-safe.

    Raises
    ------
    InputError
        A source that matches nothing, or no record at all.

    Examples
    --------
    >>> import tempfile
    >>> d = Path(tempfile.mkdtemp())
    >>> for n in ("b.csv", "a.csv", "notes.md"):
    ...     _ = (d / n).write_text("u,y\\n")
    >>> [r.name for r in find_records([d])], [r.name for r in find_records([d / "*.csv"])]
    (['a', 'b'], ['a', 'b'])
    """
    paths: list[Path] = []
    for src in sources:
        s = os.fspath(src)
        p = Path(s)
        if p.is_dir():
            found = sorted(
                q for q in p.iterdir() if q.is_file() and q.suffix.lower() in DATA_SUFFIXES
            )
            if not found:
                raise InputError(
                    f"folder '{p}' holds no data file ({', '.join(DATA_SUFFIXES)}): give a "
                    "folder of records, a glob or a manifest"
                )
            paths.extend(found)
        elif glob.has_magic(s):
            found = sorted(Path(q) for q in glob.glob(s) if Path(q).is_file())
            if not found:
                raise InputError(f"no file matches '{s}': check the pattern (quote it in a shell)")
            paths.extend(found)
        else:
            paths.append(p)  # a missing file is refused by its run, with the run's message
    records: list[BatchRecord] = []
    for p in paths:
        records.append(BatchRecord(_name(p.stem, [r.name for r in records]), p))
    if manifest is not None:
        for r in read_manifest(manifest):
            records.append(
                BatchRecord(_name(r.name, [q.name for q in records]), r.data, r.overrides)
            )
    if not records:
        raise InputError("no record to run: give data files, folders, globs or --manifest FILE")
    return records


# ---------------------------------------------------------------------------- the summary
def _median(values: Sequence[float]) -> float | None:
    clean = sorted(v for v in values if v is not None)
    if not clean:
        return None
    n = len(clean)
    return clean[n // 2] if n % 2 else 0.5 * (clean[n // 2 - 1] + clean[n // 2])


def summary_row(name: str, folder: str | os.PathLike[str]) -> dict[str, Any]:
    """One row of the summary table, from a run folder's ``result.json`` (and, for several
    channels, ``channel_summary.json``): the model, its fits, and per family its robust
    stability, margin and the median width of its envelope widened by the bound over
    ``abs(g0)`` (for several channels, the median over the channels of the family the
    channel summary shows).

    Examples
    --------
    >>> import tempfile
    >>> d = Path(tempfile.mkdtemp())
    >>> _ = (d / "result.json").write_text(json.dumps({"data": {"samples": 10, "inputs": 1,
    ...     "outputs": 1}, "nominal": {"order": 2, "num_degree": 1}, "fit_percent": [90.0],
    ...     "warnings": [], "analysis": {"discrete_structure2": {"stability": {
    ...     "robustly_stable": True, "margin": 2.0}}}, "envelope_check": {
    ...     "discrete_structure2": {"median_width": 1.5}}}))
    >>> row = summary_row("r", d)
    >>> row["order"], row["discrete_structure2.stable"], row["discrete_structure2.width"]
    (2, True, 1.5)
    """
    base = Path(folder)
    result = json.loads((base / "result.json").read_text(encoding="utf-8"))
    data = result.get("data", {})
    nominal = result.get("nominal", {})
    fits = result.get("fit_percent") or []
    cv = result.get("fit_percent_cross_validated") or []
    warnings = result.get("warnings") or []
    bootstrap = (result.get("calibration") or {}).get("bootstrap") or {}
    row: dict[str, Any] = {
        "record": name,
        "status": "ok",
        "error": "",
        "samples": data.get("samples"),
        "inputs": data.get("inputs")
        if isinstance(data.get("inputs"), int)
        else len(data.get("inputs") or []),
        "outputs": data.get("outputs")
        if isinstance(data.get("outputs"), int)
        else len(data.get("outputs") or []),
        "order": nominal.get("order"),
        "num_degree": nominal.get("num_degree"),
        "fit_percent_min": min(fits) if fits else None,
        "fit_cv_percent_min": min(cv) if cv else None,
        "warnings": len(warnings),
        "first_warning": (warnings[0][:240] if warnings else ""),
        "bootstrap_kept_power": bootstrap.get("kept_power"),
    }
    widths: dict[str, float | None] = {
        fam: check.get("median_width")
        for fam, check in (result.get("envelope_check") or {}).items()
        if isinstance(check, dict)
    }
    channels = base / "channel_summary.json"
    if channels.exists():
        cs = json.loads(channels.read_text(encoding="utf-8"))
        widths[cs.get("family", "")] = _median(
            [c.get("relative_width") for c in cs.get("channels", [])]
        )
    for fam, an in sorted((result.get("analysis") or {}).items()):
        stab = (an or {}).get("stability") or {}
        row[f"{fam}.stable"] = stab.get("robustly_stable")
        row[f"{fam}.margin"] = stab.get("margin")
        if fam in widths:
            row[f"{fam}.width"] = widths[fam]
    return row


def failed_row(name: str, error: str) -> dict[str, Any]:
    """The row of a record whose run failed: its name and the error, nothing else.

    Examples
    --------
    >>> failed_row("a", "intervalsysid.errors.InputError: no such file")["error"]
    'error: no such file'
    """
    text = " ".join(str(error).split())
    for prefix in ("intervalsysid.errors.InputError: ", "InputError: "):
        if text.startswith(prefix):
            text = "error: " + text[len(prefix) :]
    return {"record": name, "status": "failed", "error": text[:400]}


def summary_columns(rows: Sequence[Mapping[str, Any]]) -> list[str]:
    """The table's columns: the fixed ones of :func:`summary_row`, then every family's
    (stability, margin, width) in the order of the families' names.

    Examples
    --------
    >>> cols = summary_columns([{"record": "a", "z_family.margin": 1.0, "a_family.stable": True}])
    >>> cols[:2], cols[-2:]
    (['record', 'status'], ['a_family.stable', 'z_family.margin'])
    """
    fixed = [
        "record", "status", "error", "samples", "inputs", "outputs", "order", "num_degree",
        "fit_percent_min", "fit_cv_percent_min", "warnings", "first_warning",
        "bootstrap_kept_power",
    ]  # fmt: skip
    fams = sorted({k.rsplit(".", 1)[0] for r in rows for k in r if "." in k})
    extra = [f"{f}.{part}" for f in fams for part in ("stable", "margin", "width")]
    present = {k for r in rows for k in r}
    return fixed + [c for c in extra if c in present]


def _cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


def write_summary(
    folder: str | os.PathLike[str], rows: Sequence[Mapping[str, Any]], title: str = "batch"
) -> dict[str, Path]:
    """``summary.csv``, ``summary.html`` and ``summary.json`` of the rows, in ``folder``.

    Examples
    --------
    >>> import tempfile
    >>> d = Path(tempfile.mkdtemp())
    >>> paths = write_summary(d, [failed_row("a", "error: no such file")])
    >>> sorted(paths), (d / "summary.csv").read_text().splitlines()[1][:12]
    (['csv', 'html', 'json'], 'a,failed,err')
    """
    out = Path(folder)
    cols = summary_columns(rows)
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(cols)
    for r in rows:
        writer.writerow([_cell(r.get(c)) for c in cols])
    ok = sum(1 for r in rows if r.get("status") == "ok")
    head = "".join(f"<th>{html.escape(c)}</th>" for c in cols)

    def cells(r: Mapping[str, Any]) -> str:
        out = []
        for c in cols:
            text = html.escape(_cell(r.get(c)))
            if c == "record" and r.get("status") == "ok":
                # The name is a sanitised stem (find_records): safe in a relative link.
                text = f'<a href="runs/{text}/report.html">{text}</a>'
            out.append(f"<td>{text}</td>")
        return "".join(out)

    body = "\n".join(f"<tr>{cells(r)}</tr>" for r in rows)
    page = (
        '<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
        f"<title>{html.escape(title)}: summary</title><style>"
        "body{font-family:sans-serif;margin:1.5em}table{border-collapse:collapse;font-size:90%}"
        "td,th{border:1px solid #ccc;padding:2px 6px;text-align:right}"
        "td:first-child,th:first-child{text-align:left}</style></head><body>\n"
        f"<h1>{html.escape(title)}</h1>\n<p>{ok} of {len(rows)} record(s) ran; each run's "
        "folder is runs/RECORD (its report.html says more).</p>\n"
        f"<table><thead><tr>{head}</tr></thead><tbody>\n{body}\n</tbody></table>\n</body></html>\n"
    )
    paths = {"csv": out / "summary.csv", "html": out / "summary.html", "json": out / "summary.json"}
    write_text_atomic(paths["csv"], buf.getvalue())
    write_text_atomic(paths["html"], page)
    write_text_atomic(paths["json"], dumps_json({"records": list(rows)}, indent=1) + "\n")
    return paths
