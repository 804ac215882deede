"""Run folders, written by the library: what ``identify``, ``run``, ``demo`` and ``analyze``
write, from Python as from the command line.

:func:`write_run` writes, into a claimed output folder (``docs/reliability.md``, "Output
folders": refused if it holds anything but an earlier result, atomic, signal-safe):

- ``settings.toml``: every setting as resolved, so that ``--config settings.toml``
  repeats the run;
- ``result.json`` (``docs/result-schema.md``) and, for long records, ``spectra.npz``;
- for ``run`` and ``demo``: the figures (PNG and SVG), ``report.html`` and ``model.mat``;
  for the demo also ``data.csv``;
- the manifest ``.intervalsysid``.

:func:`write_analysis` writes what ``analyze`` writes.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Mapping
from concurrent.futures import Executor
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .config import dump_toml
from .errors import InputError
from .outputs import OutputFolder, claim_output_dir, safe_stem, write_json
from .results import IdentifyResult, QuantifyResult
from .settings import (
    BenchmarkSettings,
    DataSettings,
    IdentifySettings,
    UncertaintySettings,
    cli_fields,
)

if TYPE_CHECKING:
    from .examples.demo import DemoRun
    from .identify.orders import StabilizationDiagram
    from .interval import Controller, FamilyAnalysis

__all__ = [
    "FIGURES",
    "RunSettings",
    "figure_count",
    "printable",
    "settings_used",
    "write_analysis",
    "write_orders",
    "write_run",
]


@dataclass(frozen=True)
class RunSettings:
    """Everything a run was asked to do, for its ``settings.toml`` and ``result.json``.

    Attributes
    ----------
    identify : IdentifySettings
    uncertainty : UncertaintySettings, optional
        None for ``identify``.
    data : DataSettings, optional
        None for the benchmark.
    benchmark : BenchmarkSettings, optional
        The demo's record.
    auto_ranges : bool
        Whether ``--auto-ranges`` was given (recorded as given; the ranges are chosen
        around the modes whenever ``uncertainty.ranges`` is None).
    order_selection : dict, optional
        With ``--order auto``: how the order was chosen (``StabilizationDiagram.brief()``),
        recorded as ``order_selection`` in ``result.json``; the order itself is
        ``identify.order``, so ``settings.toml`` repeats the run with it.
    """

    identify: IdentifySettings
    uncertainty: UncertaintySettings | None = None
    data: DataSettings | None = None
    benchmark: BenchmarkSettings | None = None
    auto_ranges: bool = False
    order_selection: Mapping[str, Any] | None = None

    @property
    def command(self) -> str:
        """The command these settings belong to."""
        if self.benchmark is not None:
            return "demo minimast"
        return "identify" if self.uncertainty is None else "run"


FIGURES: dict[str, tuple[str, ...]] = {"all": ("png", "svg"), "png": ("png",), "none": ()}
"""``--figures``: the formats each figure is written in (``all`` is
:data:`~intervalsysid.report.figures.FORMATS`)."""


def _ranges_text(ranges: Any) -> str | None:
    if ranges is None:
        return None
    return ",".join(f"{float(lo)!r}:{float(hi)!r}" for lo, hi in ranges)


def settings_used(settings: RunSettings, result: IdentifyResult | QuantifyResult) -> dict[str, Any]:
    """Every option of the command as resolved, in the command's order (with ``data``).

    A setting left at "the documented default" (None) is recorded with the value the run
    resolved for it (observer order, Hankel size, numerator degree, level), so that the
    settings repeat the run even if a later version changes a default.

    Examples
    --------
    >>> from intervalsysid.examples import minimast
    >>> from intervalsysid.pipeline import identify
    >>> res = identify(minimast.generate(seed=0).data, IdentifySettings(6))
    >>> used = settings_used(RunSettings(IdentifySettings(6), data=DataSettings("d.csv")), res)
    >>> used["observer_order"], list(used)[:3]
    (24, ['data', 'dt', 'inputs'])
    """
    nom = result.nominal
    resolved: dict[str, Any] = {
        "num_degree": nom.num_degree,
        "observer_order": nom.observer_order,
        "hankel_rows": nom.hankel_rows,
        "hankel_cols": nom.hankel_cols,
    }
    selection = getattr(result, "selection", None)
    if selection is not None:  # a whole run, one channel or several
        resolved["level"] = selection.level
    out: dict[str, Any] = {}
    groups: list[Any] = [settings.benchmark, settings.data, settings.identify, settings.uncertainty]
    for group in groups:
        if group is None:
            continue
        for f in cli_fields(type(group)):
            value = getattr(group, f.name)
            key = f.param
            if f.name == "path":
                key, value = "data", None if value is None else str(Path(value).resolve())
            elif f.name == "records":
                if value:  # a single-record run's settings stay as they were
                    out["records"] = [str(Path(v).resolve()) for v in value]
                continue
            elif f.name == "ranges":
                out["ranges"] = _ranges_text(value)
                out["auto_ranges"] = settings.auto_ranges
                continue
            elif isinstance(value, tuple):
                value = list(value)
            if value is None:
                value = resolved.get(key)
            out[key] = value
    return out


def _header(command: str) -> str:
    return (
        f"Settings of 'intervalsysid {command}' as run; repeat with\n"
        f"intervalsysid {command} --config settings.toml --out NEW_DIR"
    )


def _with_settings_used(record: dict[str, Any], used: dict[str, Any]) -> dict[str, Any]:
    """``record`` with ``settings_used`` right after ``settings``."""
    out: dict[str, Any] = {}
    for k, v in record.items():
        out[k] = v
        if k == "settings":
            out["settings_used"] = used
    return out


def write_run(
    folder: str | os.PathLike[str] | OutputFolder,
    result: IdentifyResult | QuantifyResult,
    settings: RunSettings,
    benchmark: DemoRun | None = None,
    force: bool = False,
    progress: Callable[[str], None] | None = None,
    jobs: int | None = None,
    executor: Executor | None = None,
    figures: str = "all",
) -> Path:
    """Write the run folder of ``result`` (what ``identify``, ``run`` or ``demo`` write).

    Parameters
    ----------
    folder : path or OutputFolder
        The output folder; a path is claimed here (the rules of ``docs/reliability.md``),
        an :class:`~intervalsysid.outputs.OutputFolder` already claimed is written into.
    result : IdentifyResult or QuantifyResult
    settings : RunSettings
        What the run was asked to do (``settings.toml`` and ``settings_used``).
    benchmark : DemoRun, optional
        The demo's record and comparison with the actual system.
    force : bool
        Replace an earlier result of this tool in ``folder``.
    progress : callable, optional
        Called with each figure's name once it is drawn.
    jobs, executor
        Where the figures are drawn (see
        :func:`~intervalsysid.report.run.write_run_figures`).
    figures : {"all", "png", "none"}
        The figures' formats (:data:`FIGURES`): PNG and SVG, PNG alone, or no figure (a
        batch of records, a run on a server; ``report.html`` says so).

    Returns
    -------
    Path
        The folder written.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from intervalsysid.examples import minimast
    >>> from intervalsysid.pipeline import identify
    >>> res = identify(minimast.generate(seed=0).data, IdentifySettings(6))
    >>> out = write_run(pathlib.Path(tempfile.mkdtemp()) / "id", res,
    ...                 RunSettings(IdentifySettings(6)))
    >>> sorted(p.name for p in out.iterdir())
    ['.intervalsysid', 'result.json', 'settings.toml']
    """
    if figures not in FIGURES:
        raise InputError(f"unknown figures '{figures}': use {', '.join(FIGURES)}")
    formats = FIGURES[figures]
    if isinstance(folder, OutputFolder):
        return _write(folder, result, settings, benchmark, progress, jobs, executor, formats)
    inputs = [] if settings.data is None or settings.data.path is None else [settings.data.path]
    if settings.data is not None:
        inputs += list(settings.data.records)
    with claim_output_dir(folder, force, inputs) as claimed:
        return _write(claimed, result, settings, benchmark, progress, jobs, executor, formats)


def _command(settings: RunSettings, benchmark: DemoRun | None) -> str:
    # A demo's command names its benchmark ("demo modal"), so that settings.toml repeats it.
    if benchmark is not None:
        return f"demo {benchmark.benchmark.get('name', 'minimast')}"
    return settings.command


def _write(
    folder: OutputFolder,
    result: IdentifyResult | QuantifyResult,
    settings: RunSettings,
    benchmark: DemoRun | None,
    progress: Callable[[str], None] | None,
    jobs: int | None,
    executor: Executor | None,
    formats: tuple[str, ...] = ("png", "svg"),
) -> Path:
    from .record import ARRAYS_FILE, identify_record, provenance_record, quantify_record

    command = _command(settings, benchmark)
    data_path = None if settings.data is None else settings.data.path
    extra: dict[str, Any] = {}
    if benchmark is not None:
        extra["benchmark"] = benchmark.benchmark
    if settings.order_selection is not None:
        extra["order_selection"] = dict(settings.order_selection)
    extra["provenance"] = provenance_record(
        None if data_path is None else {"data_path": str(Path(data_path).resolve())}
    )
    arrays: dict[str, Any] = {}
    from .multichannel import MultichannelResult

    if isinstance(result, MultichannelResult):
        return _write_multichannel(folder, result, settings, extra, benchmark, formats)
    if isinstance(result, QuantifyResult):
        record = quantify_record(result, command, extra=extra, arrays=arrays)
    else:
        record = identify_record(result, command, extra=extra)
    used = settings_used(settings, result)
    with folder.writing(command) as tmp:
        (tmp / "settings.toml").write_text(dump_toml(used, _header(command)), encoding="utf-8")
        # No paths in result.json: the data file is named in 'data' and in 'provenance'.
        final = _with_settings_used(record, {k: v for k, v in used.items() if k != "data"})
        if isinstance(result, QuantifyResult):
            if benchmark is not None:
                from .data import write_csv

                write_csv(tmp / "data.csv", benchmark.record.data)
            if arrays:
                np.savez_compressed(tmp / ARRAYS_FILE, **arrays)
            _write_report(tmp, result, final, benchmark, progress, jobs, executor, formats)
        write_json(tmp / "result.json", final)
    return folder.path


def _write_multichannel(
    folder: OutputFolder,
    result: Any,
    settings: RunSettings,
    extra: dict[str, Any],
    benchmark: DemoRun | None = None,
    formats: tuple[str, ...] = ("png", "svg"),
) -> Path:
    """A multi-channel run: settings, result.json, the families, the figures, report.html and
    the model in MATLAB form."""
    from .record import multichannel_record

    command = _command(settings, benchmark)
    arrays: dict[str, Any] = {}
    record = multichannel_record(result, command, extra=extra, arrays=arrays)
    used = settings_used(settings, result)
    final = _with_settings_used(record, {k: v for k, v in used.items() if k != "data"})
    with folder.writing(command) as tmp:
        (tmp / "settings.toml").write_text(dump_toml(used, _header(command)), encoding="utf-8")
        if benchmark is not None:
            from .data import write_csv

            write_csv(tmp / "data.csv", benchmark.record.data)
        fam_dir = tmp / "families"
        fam_dir.mkdir()
        for name, fam in result.families.items():
            write_json(fam_dir / f"{safe_stem(name)}.json", fam.to_dict())
        from .report.mimo import export_mimo_mat, write_mimo_figures, write_mimo_report

        # The figures, then report.html (which embeds them), then model.mat (the nominal
        # model, every family and the modal intervals).
        figures = write_mimo_figures(tmp, result, formats=formats)
        write_mimo_report(tmp / "report.html", final, figures)
        export_mimo_mat(tmp / "model.mat", result)
        if arrays:
            from .record import CHANNEL_ARRAYS_FILE

            np.savez_compressed(tmp / CHANNEL_ARRAYS_FILE, **arrays)
        write_json(tmp / "result.json", final)
    return folder.path


def _write_report(
    tmp: Path,
    result: QuantifyResult,
    record: dict[str, Any],
    benchmark: DemoRun | None,
    progress: Callable[[str], None] | None,
    jobs: int | None,
    executor: Executor | None,
    formats: tuple[str, ...] = ("png", "svg"),
) -> None:
    """The figures, then ``report.html`` (which embeds them), then ``model.mat``."""
    from .report import export_mat, write_report, write_run_figures

    extras = None if benchmark is None else benchmark.figure_inputs
    figures = write_run_figures(tmp, result, extras, progress, jobs, executor, formats)
    study = None
    if benchmark is not None:  # the benchmark: show the published coverage study
        from .examples.minimast import coverage_study

        study = coverage_study()
    write_report(tmp / "report.html", record, figures, study)
    export_mat(tmp / "model.mat", result)


def figure_count(result: QuantifyResult, benchmark: DemoRun | None = None) -> int:
    """How many figures :func:`write_run` draws (for a progress bar).

    Examples
    --------
    >>> from intervalsysid.examples.demo import example_run
    >>> figure_count(example_run())
    6
    """
    from .multichannel import MultichannelResult
    from .report.run import figure_jobs

    if isinstance(result, MultichannelResult):
        return 0
    if benchmark is None:
        return len(figure_jobs(result))
    from .examples.minimast import calibration_curve_study

    return len(figure_jobs(result, {"noise": None, "calibration_curve": calibration_curve_study()}))


def write_analysis(
    folder: str | os.PathLike[str] | OutputFolder,
    results: Mapping[str, FamilyAnalysis],
    family_path: str | os.PathLike[str],
    controller: Controller | None = None,
    force: bool = False,
) -> Path:
    """Write what ``analyze`` writes: ``analysis.json`` and two figures per family.

    Family names come from a file: they name figures only through a sanitised stem
    (:func:`~intervalsysid.outputs.safe_stem`), and ``analysis.json`` keeps the name as
    written with the stems of its figures.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from intervalsysid.interval import analyze_family
    >>> from intervalsysid.interval.examples import minimast_standin
    >>> out = pathlib.Path(tempfile.mkdtemp()) / "an"
    >>> folder = write_analysis(out, {"standin": analyze_family(minimast_standin())}, "f.json")
    >>> sorted(p.name for p in folder.iterdir())  # doctest: +NORMALIZE_WHITESPACE
    ['.intervalsysid', 'analysis.json', 'envelope.png', 'envelope.svg', 'root_clusters.png',
     'root_clusters.svg']
    """
    if not isinstance(folder, OutputFolder):
        with claim_output_dir(folder, force, [family_path]) as claimed:
            return write_analysis(claimed, results, family_path, controller)
    from .analysis_figures import analysis_figure_names, analysis_figures
    from .record import provenance_record
    from .report.figures import save_figure

    single = len(results) == 1
    stems: dict[str, str] = {}
    for name in results:
        stems[name] = "" if single else safe_stem(name, stems.values()) + "_"
    record: dict[str, Any] = {"schema": "intervalsysid.analysis/1"}
    if controller is not None:
        record["controller"] = controller.to_dict()
    if single:
        ((name, res),) = results.items()
        record["family"] = name
        record.update(res.to_dict())
        record["figures"] = list(analysis_figure_names(res))
    else:
        record["families"] = {
            name: {
                **res.to_dict(),
                "figures": [f"{stems[name]}{fig}" for fig in analysis_figure_names(res)],
            }
            for name, res in results.items()
        }
    record["provenance"] = provenance_record({"family_path": str(Path(family_path).resolve())})
    with folder.writing("analyze") as tmp:
        write_json(tmp / "analysis.json", record)
        for name, res in results.items():
            for fig_name, fig in analysis_figures(res, printable(name)).items():
                save_figure(fig, tmp / f"{stems[name]}{fig_name}")
    return folder.path


def write_orders(
    folder: str | os.PathLike[str] | OutputFolder,
    diagram: StabilizationDiagram,
    data: DataSettings,
    force: bool = False,
) -> Path:
    """Write what ``orders`` writes: ``orders.json`` and the figure ``stabilization``.

    ``orders.json`` holds the schema, the data settings, the diagram
    (:meth:`~intervalsysid.identify.orders.StabilizationDiagram.to_dict`) and the provenance.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from intervalsysid.examples import minimast
    >>> from intervalsysid.identify.orders import stabilization_diagram
    >>> dg = stabilization_diagram(minimast.generate(seed=0).data, range(2, 11, 2))
    >>> out = write_orders(pathlib.Path(tempfile.mkdtemp()) / "o", dg, DataSettings("d.csv"))
    >>> sorted(p.name for p in out.iterdir())
    ['.intervalsysid', 'orders.json', 'stabilization.png', 'stabilization.svg']
    """
    inputs = [] if data.path is None else [data.path, *data.records]
    if not isinstance(folder, OutputFolder):
        with claim_output_dir(folder, force, inputs) as claimed:
            return write_orders(claimed, diagram, data)
    from .record import provenance_record
    from .report.figures import save_figure
    from .report.orders import stabilization_figure

    used = {
        f.param: list(v) if isinstance(v := getattr(data, f.name), tuple) else v
        for f in cli_fields(DataSettings)
        if f.name not in ("path", "records")
    }
    record: dict[str, Any] = {
        "schema": "intervalsysid.orders/1",
        "data": used,
        **diagram.to_dict(),
        "provenance": provenance_record(
            None if data.path is None else {"data_path": str(Path(data.path).resolve())}
        ),
    }
    with folder.writing("orders") as tmp:
        write_json(tmp / "orders.json", record)
        save_figure(stabilization_figure(diagram), tmp / "stabilization")
    return folder.path


def printable(text: str) -> str:
    """``text`` with control characters written as escapes (``\\n``, ``\\x1b``): a name read
    from a file can neither break a line nor send a terminal control sequence.

    Examples
    --------
    >>> printable("a\\nb\\x1b")
    'a\\\\nb\\\\x1b'
    """
    return "".join(ch if ch.isprintable() else repr(ch)[1:-1] for ch in str(text))
