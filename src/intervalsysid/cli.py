"""Command line: argument parsing, the terminal summary, and error reporting only.

Every command is a thin layer over the library: the options are generated from the settings
dataclasses (:mod:`intervalsysid.settings`, the one source of defaults and help), the work
is :func:`~intervalsysid.pipeline.quantify` and friends, and the run folder is written by
:func:`~intervalsysid.run_folder.write_run`.  A problem the user can fix
(:class:`~intervalsysid.errors.InputError`, or a usage error) prints one line
``error: ...`` on stderr and exits with status 2; ``--debug`` (anywhere on the command line,
or ``INTERVALSYSID_DEBUG=1``) shows the traceback instead.
"""

from __future__ import annotations

import os
import signal
import sys
import threading
import traceback
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import click
import numpy as np

from . import __version__
from .campaign import STUDY_BENCHMARKS, STUDY_FAMILIES
from .errors import InputError
from .settings import (
    BenchmarkSettings,
    DataSettings,
    IdentifySettings,
    UncertaintySettings,
    cli_fields,
)

__all__ = ["cli", "main"]

EXIT_INPUT = 2
EXIT_INTERNAL = 1
EXIT_INTERRUPT = 130


def _common(f: Callable[..., Any]) -> Callable[..., Any]:
    """Options every command takes."""
    f = click.option(
        "--debug",
        is_flag=True,
        expose_value=False,
        is_eager=True,
        help="Show the full traceback of an error.",
    )(f)
    f = click.option("--quiet", "-q", is_flag=True, help="Print nothing but errors.")(f)
    f = click.option("--timings", is_flag=True, help="Print the time each stage took.")(f)
    return f


# Options that say how to run, not what to compute: never part of the recorded settings.
_RUN_CONTROL = {
    "out", "force", "quiet", "timings", "config", "debug", "jobs", "figures", "scheduler",
}  # fmt: skip


def _load_config(ctx: click.Context, param: click.Parameter, value: Path | None) -> None:
    """``--config`` callback: the settings file becomes the command's defaults."""
    if value is None:
        return
    from .config import read_settings

    ctx.meta[_CONFIG_KEY] = value
    mapped = _command_defaults(ctx.command, read_settings(value), str(value))
    ctx.default_map = {**(ctx.default_map or {}), **mapped}


def _command_defaults(
    command: click.Command, data: dict[str, Any], source: str, data_key: bool = True
) -> dict[str, Any]:
    """Settings-file keys mapped onto ``command``'s parameters (a click ``default_map``),
    checked as ``--config`` checks them; ``data_key``: a ``data`` key names the data file."""
    from .config import settings_for_command

    options: dict[str, str] = {}
    multiple = []
    kinds: dict[str, Any] = {}
    for p in command.params:
        if p.name is None or p.name in _RUN_CONTROL:
            continue
        if p.name == "data_file" and not data_key:
            continue
        options[p.name] = p.name
        kinds[p.name] = _param_kind(p)
        for opt in getattr(p, "opts", []):
            if opt.startswith("--"):
                options[opt[2:].replace("-", "_")] = p.name
        if getattr(p, "multiple", False):
            multiple.append(p.name)
    if "data_file" in options:
        options["data"] = "data_file"
    return settings_for_command(data, options, multiple, source, kinds)


class _OrderType(click.ParamType):
    """``--order``: a positive integer, or ``auto`` (the stabilisation diagram's suggestion)."""

    name = "M|auto"

    def convert(self, value: Any, param: Any, ctx: Any) -> Any:
        if isinstance(value, str) and value.strip().lower() == "auto":
            return "auto"
        if isinstance(value, bool) or isinstance(value, float):
            self.fail(f"{value!r} is not an order: give a positive integer or 'auto'", param, ctx)
        try:
            return int(value)
        except (TypeError, ValueError):
            self.fail(f"{value!r} is not an order: give a positive integer or 'auto'", param, ctx)


_ORDER = _OrderType()


def _param_kind(p: click.Parameter) -> Any:
    """The Python type a settings-file value of ``p`` must have (see ``settings_for_command``)."""
    if getattr(p, "is_flag", False):
        return bool
    t = p.type
    if isinstance(t, _OrderType):
        from .config import ORDER_KIND

        return ORDER_KIND
    if isinstance(t, click.Choice):
        return tuple(t.choices)
    if isinstance(t, click.types.IntParamType):
        return int
    if isinstance(t, click.types.FloatParamType):
        return float
    return str


def _config_option(f: Callable[..., Any]) -> Callable[..., Any]:
    return click.option(
        "--config",
        type=click.Path(path_type=Path, dir_okay=False),
        is_eager=True,
        expose_value=False,
        callback=_load_config,
        help="TOML settings file; options on the command line override it.",
    )(f)


def _out_options(f: Callable[..., Any]) -> Callable[..., Any]:
    f = click.option(
        "--force", is_flag=True, help="Replace an earlier result of this tool (only on success)."
    )(f)
    f = click.option(
        "--out",
        "out",
        required=True,
        type=click.Path(file_okay=False, path_type=Path),
        help="Output folder (claimed before the work; see docs/reliability.md).",
    )(f)
    return f


def _jobs_option(f: Callable[..., Any]) -> Callable[..., Any]:
    return click.option(
        "--jobs",
        type=click.IntRange(min=1, max=1024),
        default=None,
        help="Worker processes for the bootstrap and the figures (default: the cores).",
    )(f)


def _figures_option(f: Callable[..., Any]) -> Callable[..., Any]:
    return click.option(
        "--figures",
        type=click.Choice(["all", "png", "none"]),
        default="all",
        show_default=True,
        help="Figures in PNG and SVG, in PNG alone, or none (report.html then has no figures).",
    )(f)


def _settings_options(
    *groups: type,
    defaults: dict[str, Any] | None = None,
    required: tuple[str, ...] = (),
    auto_order: bool = False,
) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    """The click options (and argument) of settings classes, in field order.

    ``defaults`` overrides a field's default for this command (the demo's order 6);
    ``required`` names fields without a default here.  ``--auto-ranges``, a flag with no
    field of its own (``ranges`` None means automatic), follows ``--ranges``.  With
    ``auto_order``, ``--order`` also takes ``auto``.
    """
    decorators: list[Callable[[Callable[..., Any]], Callable[..., Any]]] = []
    for group in groups:
        for fld in cli_fields(group):
            default = (defaults or {}).get(fld.name, fld.default)
            if fld.flag is None:
                decorators.append(
                    click.argument(fld.param, metavar="DATA", type=click.Path(path_type=Path))
                )
                continue
            if isinstance(fld.type, tuple):
                kind: Any = click.Choice(list(fld.type))
            elif auto_order and fld.name == "order":
                kind = _ORDER
            else:
                kind = fld.type
            extra: dict[str, Any] = {}
            if fld.name not in required:
                extra["default"] = default  # a required option has none (click >= 8.2)
            decorators.append(
                click.option(
                    fld.flag,
                    fld.param,
                    type=None if fld.multiple else kind,
                    multiple=fld.multiple,
                    required=fld.name in required,
                    show_default=fld.show_default or fld.name in (defaults or {}),
                    metavar=fld.metavar,
                    help=fld.help,
                    **extra,
                )
            )
            if fld.name == "ranges":
                decorators.append(
                    click.option(
                        "--auto-ranges",
                        is_flag=True,
                        help="Choose the ranges around the identified modes (the default "
                        "without --ranges).",
                    )
                )

    def apply(f: Callable[..., Any]) -> Callable[..., Any]:
        for dec in reversed(decorators):  # click lists options in decorator order
            f = dec(f)
        return f

    return apply


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="intervalsysid")
@click.option("--debug", is_flag=True, expose_value=False, help="Show tracebacks of errors.")
def cli() -> None:
    """Interval models of linear systems from input/output data.

    \b
    Quick start:
      intervalsysid demo minimast --out minimast-run
      intervalsysid identify data.csv --dt 0.02 --order 6 --out my-run
    """


def _fields_of(group: type, kw: dict[str, Any]) -> dict[str, Any]:
    return {f.name: kw[f.param] for f in cli_fields(group)}


def _identify_settings(kw: dict[str, Any], num_degree: int | None = None) -> IdentifySettings:
    values = _fields_of(IdentifySettings, kw)
    if values["num_degree"] is None:
        values["num_degree"] = num_degree
    return IdentifySettings(**values)


def _uncertainty_settings(
    kw: dict[str, Any], default_bound: float | None = None
) -> UncertaintySettings:
    from .selection import parse_ranges

    values = _fields_of(UncertaintySettings, kw)
    if kw["ranges"] and kw["auto_ranges"]:
        raise InputError("--ranges and --auto-ranges exclude each other: give one of them")
    ranges = parse_ranges(kw["ranges"]) if kw["ranges"] else None
    if kw["ranges"] is not None and not ranges:
        raise InputError("--ranges is empty: give LO:HI in Hz, e.g. --ranges 0.6:1.0")
    values["ranges"] = tuple(ranges) if ranges else None
    if values["bound"] is None:
        values["bound"] = default_bound
    if values["bootstrap"] is not None and values["bootstrap"] < 0:
        raise InputError(f"--bootstrap {values['bootstrap']} must be >= 0 (0 leaves it out)")
    return UncertaintySettings(**values, jobs=kw.get("jobs"))


def _data_settings(kw: dict[str, Any]) -> DataSettings:
    values = _fields_of(DataSettings, kw)
    for key in ("inputs", "outputs"):
        values[key] = tuple(values[key])
    return DataSettings(**values)


def _start(kw: dict[str, Any], *inputs: Any) -> tuple[_Say, Any, Any]:
    """Claim the output folder before any work (checked and locked until the command ends);
    the terminal and the timer.

    ``inputs`` are the files the command reads: a folder that holds one is never replaced.
    """
    from .outputs import claim_output_dir
    from .pipeline import StageTimer

    ctx = click.get_current_context()
    config = ctx.meta.get(_CONFIG_KEY)
    files = [f for f in (*inputs, config) if f is not None]
    folder = ctx.with_resource(claim_output_dir(kw["out"], kw["force"], files))
    if isinstance(ctx.obj, dict):
        ctx.obj["out"] = folder  # main() says whether an interrupted run had written it
    say = _Say(kw["quiet"])
    return say, StageTimer(on_stage=say.stage), folder


_CONFIG_KEY = "intervalsysid.config"


@cli.group()
def demo() -> None:
    """Built-in examples with a known actual system."""


@demo.command("minimast")
@_settings_options(BenchmarkSettings, IdentifySettings, UncertaintySettings, defaults={"order": 6})
@_jobs_option
@_figures_option
@_out_options
@_config_option
@_common
def demo_minimast_cmd(**kw: Any) -> None:
    """The paper's Mini-Mast example: data, nominal model, interval families.

    Writes DIR/data.csv and DIR/result.json.  The bound defaults to the paper's 5e-8.
    """
    from .examples.demo import minimast_demo, paper_bound
    from .run_folder import RunSettings, figure_count, write_run

    say, timer, folder = _start(kw)
    bench = BenchmarkSettings(**_fields_of(BenchmarkSettings, kw))
    ident = _identify_settings(kw, num_degree=kw["order"] - 1)
    unc = _uncertainty_settings(kw, default_bound=paper_bound())
    with say.bars() as bars:
        run = minimast_demo(bench, ident, unc, timer, progress=bars.step)
        settings = RunSettings(ident, unc, benchmark=run.settings, auto_ranges=kw["auto_ranges"])
        with timer.stage("write outputs"):
            bars.start("figures", figure_count(run.result, run) if kw["figures"] != "none" else 0)
            write_run(
                folder,
                run.result,
                settings,
                run,
                progress=bars.figure,
                jobs=kw["jobs"],
                figures=kw["figures"],
            )
    say.summary(run.result.identified, kw["out"], quantified=run.result, benchmark=run.benchmark)
    say.timings(timer, kw["timings"])


@demo.command("modal")
@_settings_options(
    BenchmarkSettings,
    IdentifySettings,
    UncertaintySettings,
    defaults={"order": 10, "samples": 8192, "calibration": "loo"},
)
@_jobs_option
@_figures_option
@_out_options
@_config_option
@_common
def demo_modal_cmd(**kw: Any) -> None:
    """A modal structure with 2 shakers and 6 accelerometers: the method on 2 x 6 data.

    Writes DIR/data.csv, DIR/result.json (with the truth against every family) and the
    families.  Noise defaults to the benchmark's (docs/mimo.md).
    """
    from .examples.demo import modal_demo
    from .run_folder import RunSettings, write_run

    say, timer, folder = _start(kw)
    bench = BenchmarkSettings(**_fields_of(BenchmarkSettings, kw))
    ident = _identify_settings(kw)
    unc = _uncertainty_settings(kw)
    with say.bars() as bars:
        run = modal_demo(bench, ident, unc, timer, progress=bars.step)
        settings = RunSettings(ident, unc, benchmark=run.settings, auto_ranges=kw["auto_ranges"])
        with timer.stage("write outputs"):
            write_run(folder, run.result, settings, run, jobs=kw["jobs"], figures=kw["figures"])
    say.summary(run.result.identified, kw["out"], quantified=run.result)
    if not say.quiet:
        for name, v in run.benchmark["membership"].items():
            say.console.print(
                f"true system in {_plain(name)}: {'inside' if v['inside'] else 'OUTSIDE'}"
            )
    say.timings(timer, kw["timings"])


def _auto_order(kw: dict[str, Any], records: Sequence[Any], timer: Any, say: Any) -> Any:
    """``--order auto``: the stabilisation diagram's suggestion replaces it in ``kw``; the
    diagram's record (what ``result.json`` keeps under ``order_selection``), else None."""
    if kw["order"] != "auto":
        return None
    from .identify.orders import stabilization_diagram
    from .multichannel import concatenated_records

    with timer.stage("order selection (stabilisation diagram)"):
        diagram = stabilization_diagram(
            concatenated_records(list(records)),
            observer_order=kw.get("observer_order"),
            hankel_rows=kw.get("hankel_rows"),
            hankel_cols=kw.get("hankel_cols"),
        )
    kw["order"] = diagram.suggested_order
    if not say.quiet:
        say.console.print(f"order {diagram.suggested_order} (--order auto): {diagram.reason}")
    return diagram.brief()


@cli.command("identify")
@_settings_options(DataSettings, IdentifySettings, required=("order",), auto_order=True)
@_out_options
@_config_option
@_common
def identify_cmd(**kw: Any) -> None:
    """Identify the nominal model of a record (OKID/ERA) and write DIR/result.json."""
    from .pipeline import identify
    from .run_folder import RunSettings, write_run

    say, timer, folder = _start(kw, kw["data_file"])
    data_settings = _data_settings(kw)
    with timer.stage("load data"):
        data = data_settings.load()
    selection = _auto_order(kw, [data], timer, say)
    settings = RunSettings(_identify_settings(kw), data=data_settings, order_selection=selection)
    result = identify(data, settings.identify, timer)
    with timer.stage("write outputs"):
        write_run(folder, result, settings)
    say.summary(result, kw["out"])
    say.timings(timer, kw["timings"])


@cli.command("run")
@_settings_options(
    DataSettings, IdentifySettings, UncertaintySettings, required=("order",), auto_order=True
)
@_jobs_option
@click.option(
    "--scheduler",
    default=None,
    metavar="ADDRESS",
    help="Run the bootstrap's redraws and the families' analyses on this Dask cluster "
    "(e.g. tcp://10.0.0.5:8786; the result is the same as here).",
)
@_figures_option
@_out_options
@_config_option
@_common
def run_cmd(**kw: Any) -> None:
    """The whole method on a record: nominal model, error spectrum, interval families."""
    if kw["scheduler"] is None:
        _run_record(kw, None)
        return
    from .campaign import dask_executor

    with dask_executor(scheduler=kw["scheduler"]) as ex:
        _run_record(kw, ex)


def _run_record(kw: dict[str, Any], executor: Any) -> None:
    """``run``'s work, its redraws and analyses on ``executor`` (None: a pool of its own)."""
    from .pipeline import quantify
    from .run_folder import RunSettings, figure_count, write_run

    say, timer, folder = _start(kw, kw["data_file"])
    unc = _uncertainty_settings(kw)
    data_settings = _data_settings(kw)
    with timer.stage("load data"):
        records = data_settings.load_all()
    selection = _auto_order(kw, records, timer, say)
    settings = RunSettings(
        _identify_settings(kw),
        unc,
        data=data_settings,
        auto_ranges=kw["auto_ranges"],
        order_selection=selection,
    )
    with say.bars() as bars:
        if len(records) > 1:
            from .multichannel import quantify_multichannel

            result = quantify_multichannel(
                records, settings.identify, unc, timer, progress=bars.step, executor=executor
            )
        else:
            result = quantify(
                records[0], settings.identify, unc, timer, progress=bars.step, executor=executor
            )
        with timer.stage("write outputs"):
            bars.start("figures", figure_count(result) if kw["figures"] != "none" else 0)
            write_run(
                folder,
                result,
                settings,
                progress=bars.figure,
                jobs=kw["jobs"],
                figures=kw["figures"],
            )
    say.summary(result.identified, kw["out"], quantified=result)
    say.timings(timer, kw["timings"])


@cli.command("orders")
@_settings_options(DataSettings)
@click.option(
    "--orders",
    "orders_text",
    default=None,
    metavar="LO:HI[:STEP]",
    help="Model orders to realise (default 2:30, every even order, as the record allows).",
)
@click.option("--observer-order", type=int, default=None, help="OKID observer order p.")
@click.option("--hankel-rows", type=int, default=None, help="ERA block rows.")
@click.option("--hankel-cols", type=int, default=None, help="ERA block columns.")
@_out_options
@_common
def orders_cmd(**kw: Any) -> None:
    """Stabilisation diagram: the modes of every order, and a suggested order.

    Writes DIR/orders.json and DIR/stabilization.png/.svg; `run --order auto` uses the
    suggestion.
    """
    from .identify.orders import parse_orders, stabilization_diagram
    from .multichannel import concatenated_records
    from .run_folder import write_orders

    say, timer, folder = _start(kw, kw["data_file"])
    data_settings = _data_settings(kw)
    with timer.stage("load data"):
        records = data_settings.load_all()
    with timer.stage("stabilisation diagram"):
        diagram = stabilization_diagram(
            concatenated_records(list(records)),
            None if kw["orders_text"] is None else parse_orders(kw["orders_text"]),
            observer_order=kw["observer_order"],
            hankel_rows=kw["hankel_rows"],
            hankel_cols=kw["hankel_cols"],
        )
    with timer.stage("write outputs"):
        write_orders(folder, diagram, data_settings)
    if not say.quiet:
        say.orders(diagram, kw["out"])
    say.timings(timer, kw["timings"])


def _run_tasks(
    say: _Say,
    label: str,
    tasks: dict[str, tuple[Any, ...]],
    fn: Any,
    store: Any,
    kw: dict[str, Any],
) -> Any:
    """A command's campaign (``study``, ``batch``) with its progress bar: here, one task
    after the other, with ``--workers 1``; else on a local Dask cluster or ``--scheduler``.
    Failed tasks of an earlier run are tried again."""
    from .campaign import dask_executor, run_campaign

    with say.bars() as bars:
        bars.start(label, len(tasks))

        def step(done: int, total: int) -> None:
            bars.step(label, done, total)

        if kw["scheduler"] is None and kw["workers"] == 1:
            return run_campaign(tasks, fn, store, None, kw["resume"], True, step)
        with dask_executor(kw["workers"], kw["scheduler"]) as ex:
            return run_campaign(tasks, fn, store, ex, kw["resume"], True, step)


@cli.command("study")
@click.option(
    "--benchmark",
    type=click.Choice(list(STUDY_BENCHMARKS)),
    default="minimast",
    show_default=True,
    help="Mini-Mast (one input, one output; the paper's) or the modal benchmark (2 x 6).",
)
@click.option(
    "--seeds",
    "seeds_text",
    default="0:100",
    show_default=True,
    metavar="LO:HI",
    help="Seeds of the benchmark's records, LO to HI - 1.",
)
@click.option(
    "--noise-scales",
    default="1",
    show_default=True,
    metavar="S[,S...]",
    help="Multiples of the benchmark's noise levels, one study per scale.",
)
@click.option(
    "--samples",
    type=click.IntRange(min=16, max=10_000_000),
    default=None,
    help="Samples of each record (default: the benchmark's, 2000 Mini-Mast, 8192 modal).",
)
@click.option(
    "--families",
    "families_text",
    default=None,
    metavar="NAME[,NAME...]",
    help="Families to report (default: all; without a calibrated one no bootstrap is run).",
)
@click.option(
    "--bootstrap",
    type=click.IntRange(min=0, max=100_000),
    default=100,
    show_default=True,
    help="Redraws of each seed's calibrated families (0: the structure families only).",
)
@click.option(
    "--calibration",
    type=click.Choice(["double", "loo"]),
    default="double",
    show_default=True,
    help="Width rule of the calibrated families: double bootstrap or leave-one-out.",
)
@click.option(
    "--calibration-draws",
    type=click.IntRange(min=1, max=100_000),
    default=None,
    help="Redraws the double bootstrap redraws again (default: run's, 40).",
)
@click.option(
    "--inner-bootstrap",
    type=click.IntRange(min=2, max=100_000),
    default=None,
    help="Second-level redraws of each (default: run's, 20).",
)
@click.option(
    "--residual-correction",
    type=click.Choice(["leverage", "linear", "none"]),
    default="leverage",
    show_default=True,
    help="How the redraws restore what the fit absorbed (docs/calibration.md).",
)
@click.option(
    "--levels",
    "levels_text",
    default="0.8,0.9,0.95,0.99",
    show_default=True,
    metavar="L[,L...]",
    help="Stated levels of the calibration curve (each in (0, 1)).",
)
@click.option(
    "--out",
    "store_dir",
    required=True,
    type=click.Path(file_okay=False, path_type=Path),
    help="The study's store: one file per finished seed (a rerun resumes it).",
)
@click.option(
    "--resume/--no-resume",
    default=True,
    show_default=True,
    help="Skip the seeds the store holds (--no-resume: compute them all again).",
)
@click.option(
    "--workers",
    type=click.IntRange(min=1, max=4096),
    default=None,
    help="Worker processes of a local Dask cluster (default: the cores; 1: in this process).",
)
@click.option(
    "--scheduler",
    default=None,
    metavar="ADDRESS",
    help="Run on an existing Dask cluster (e.g. tcp://10.0.0.5:8786) instead.",
)
@_common
def study_cmd(**kw: Any) -> None:
    """A coverage study of a built-in benchmark: how often each family holds the actual model.

    Every seed is one task, stored as soon as it finishes in DIR/tasks/ (a killed study
    loses only the seeds that were running; a rerun computes only the others, and tries
    failed ones again; the stores of shards merge with ``intervalsysid merge-stores``).
    The table, DIR/summary.json, the coverage figure (DIR/coverage.png/.svg) and, with the
    calibrated families, their calibration curve (DIR/calibration_curve.png/.svg) depend
    only on the seeds stored.
    """
    from .campaign import TaskStore, study_summary, study_tasks
    from .outputs import write_json
    from .report.figures import calibration_curve_figure, save_figure, study_coverage_figure

    say = _Say(kw["quiet"])
    lo, hi = _seed_range(kw["seeds_text"])
    scales = _number_list(kw["noise_scales"], "--noise-scales", "1,3")
    if any(not (0 < x < 1e6) for x in scales):
        raise InputError("--noise-scales must be positive (multiples of the benchmark's noise)")
    levels = tuple(_number_list(kw["levels_text"], "--levels", "0.8,0.9,0.95"))
    if not all(0 < x < 1 for x in levels):
        raise InputError(f"--levels {kw['levels_text']} must lie strictly between 0 and 1")
    families = _study_families(kw["families_text"])
    cal, corr = kw["calibration"], kw["residual_correction"]
    calibrated = [f for f in families if f.endswith("_calibrated")]
    if calibrated and kw["bootstrap"] == 0 and kw["families_text"] is not None:
        raise InputError(
            f"--families {','.join(calibrated)} needs the bootstrap: give --bootstrap B "
            "(e.g. 100), or leave the calibrated families out"
        )
    # Without a calibrated family to report, its bootstrap would be computed for nothing.
    boot = kw["bootstrap"] if calibrated else 0
    sizes = (kw["calibration_draws"], kw["inner_bootstrap"])
    tasks, fn = study_tasks(
        kw["benchmark"], range(lo, hi), scales, boot, cal, corr, *sizes, kw["samples"]
    )
    store = TaskStore(kw["store_dir"], "study")
    report = _run_tasks(say, "study", tasks, fn, store, kw)
    summary = study_summary(store, keys=set(tasks), levels=levels, families=families)
    summary["study"] = {  # how the table was produced: the command's settings
        "benchmark": kw["benchmark"],
        "seeds": [lo, hi],
        "noise_scales": scales,
        "samples": kw["samples"],
        "families": list(families),
        "bootstrap": boot,
        "calibration": cal,
        "residual_correction": corr,
        "calibration_draws": sizes[0],
        "inner_bootstrap": sizes[1],
        "levels": list(levels),
    }
    write_json(store.folder / "summary.json", summary)
    if summary["settings"]:
        save_figure(study_coverage_figure(summary), store.folder / "coverage")
    curves = {
        f"noise x{float(scale):g}": table["calibration_curve"]
        for scale, table in summary["settings"].items()
        if table.get("calibration_curve")
    }
    if curves:
        save_figure(calibration_curve_figure(curves), store.folder / "calibration_curve")
    if not say.quiet:
        say.console.print(report.summary())
        say.study(summary)


@cli.command("merge-stores")
@click.argument("shards", nargs=-1, required=True, type=click.Path(file_okay=False, path_type=Path))
@click.option(
    "--out",
    "store_dir",
    required=True,
    type=click.Path(file_okay=False, path_type=Path),
    help="The store the shards' tasks go into (new, or a store of the same campaign).",
)
@_common
def merge_stores_cmd(**kw: Any) -> None:
    """Merge the task stores of a campaign's shards (run on different machines) into one.

    Each shard's tasks are copied into DIR/tasks/ (a task stored in two shards must hold the
    same result; a finished task replaces a failed one).  Then run the same ``study`` (or
    ``batch``) with ``--out DIR``: it finds the merged tasks finished and writes the
    summary of them all.
    """
    from .campaign import merge_stores

    say = _Say(kw["quiet"])
    store, added = merge_stores(list(kw["shards"]), kw["store_dir"])
    for shard, (new, copied) in zip(kw["shards"], added, strict=True):
        if not say.quiet:
            more = f" and {copied} run folder(s)" if copied else ""
            say.console.print(f"{shard}: {new} task(s){more} added")
    if not say.quiet:
        ok, failed = len(store.keys("ok")), len(store.keys("failed"))
        say.console.print(f"{store.folder}: {ok} finished and {failed} failed task(s)")


def _seed_range(text: str) -> tuple[int, int]:
    """``LO:HI`` of ``--seeds``."""
    try:
        lo, hi = (int(x) for x in text.split(":"))
    except ValueError:
        raise InputError(f"--seeds {text!r} is not LO:HI: e.g. --seeds 0:100") from None
    if not 0 <= lo < hi:
        raise InputError(f"--seeds {lo}:{hi} holds no seed: give LO < HI, LO >= 0")
    return lo, hi


def _number_list(text: str, option: str, example: str) -> list[float]:
    """A comma-separated list of numbers."""
    try:
        return [float(x) for x in text.split(",")]
    except ValueError:
        raise InputError(f"{option} {text!r} is not a list of numbers: e.g. {example}") from None


def _study_families(text: str | None) -> tuple[str, ...]:
    """The families ``--families`` names (all by default), each one a study builds."""
    if text is None:
        return STUDY_FAMILIES
    names = tuple(dict.fromkeys(x.strip() for x in text.split(",") if x.strip()))
    unknown = [n for n in names if n not in STUDY_FAMILIES]
    if unknown or not names:
        raise InputError(
            f"--families {text!r}: {', '.join(unknown) or 'no family'} is not a family of the "
            f"study; choose among {', '.join(STUDY_FAMILIES)}"
        )
    return names


def batch_record(
    data: str,
    defaults: dict[str, Any],
    folder: str,
    figures: str,
    jobs: int | None,
    name: str,
    fingerprint: str,
) -> dict[str, Any]:
    """One task of ``intervalsysid batch``: ``intervalsysid run`` on one record into its own
    folder (exactly as the command runs it: the same checks, the same atomic writing), and
    the record's row of the summary (:func:`~intervalsysid.batch.summary_row`).

    A record that the run refuses raises its ``InputError`` (the task's stored failure).
    """
    from threadpoolctl import threadpool_limits

    from .batch import summary_row

    # ``defaults``: the record's settings mapped onto run's options (_command_defaults, as
    # checked by the batch before any record ran).
    # --force replaces only an earlier result of this tool (a retried or re-run record's).
    args = [data, "--out", folder, "--quiet", "--force", "--figures", figures]
    if jobs is not None:
        args += ["--jobs", str(jobs)]
    with threadpool_limits(1):
        try:
            run_cmd.main(
                args=args,
                prog_name="intervalsysid run",
                standalone_mode=False,
                default_map=defaults,
                obj={},
            )
        except click.exceptions.ClickException as exc:
            raise InputError(" ".join(exc.format_message().split())) from None
    return {**summary_row(name, folder), "fingerprint": fingerprint}


def _fingerprint(data: str, settings: dict[str, Any], figures: str) -> str:
    """What a stored record was computed from: a changed setting reruns it on resume."""
    import hashlib

    from .outputs import dumps_json

    text = dumps_json({"data": data, "settings": settings, "figures": figures})
    return hashlib.sha256(text.encode()).hexdigest()[:16]


@cli.command("batch")
@click.argument("sources", nargs=-1, metavar="[RECORD|FOLDER|GLOB]...")
@click.option(
    "--settings",
    "settings_file",
    type=click.Path(path_type=Path, dir_okay=False),
    default=None,
    help="TOML settings of 'run' for every record (the keys of 'run --config').",
)
@click.option(
    "--manifest",
    type=click.Path(path_type=Path, dir_okay=False),
    default=None,
    help='TOML or JSON list of records: [[record]] with data = "FILE", a name, and settings '
    "of its own.",
)
@click.option(
    "--out",
    "out_dir",
    required=True,
    type=click.Path(file_okay=False, path_type=Path),
    help="The batch's folder: runs/RECORD/ per record, tasks/, summary.csv/.html/.json "
    "(a rerun resumes it).",
)
@click.option(
    "--resume/--no-resume",
    default=True,
    show_default=True,
    help="Skip the records the folder holds finished (--no-resume: run them all again).",
)
@click.option(
    "--workers",
    type=click.IntRange(min=1, max=4096),
    default=None,
    help="Worker processes of a local Dask cluster (default: the cores; 1: here, one record "
    "after the other, each run using the cores).",
)
@click.option(
    "--scheduler",
    default=None,
    metavar="ADDRESS",
    help="Run on an existing Dask cluster (e.g. tcp://10.0.0.5:8786) instead.",
)
@_figures_option
@_common
def batch_cmd(**kw: Any) -> None:
    """Run every record of folders, globs or a manifest with one settings file.

    Each record is one task: 'intervalsysid run' into DIR/runs/RECORD/, its row of the
    summary stored in DIR/tasks/ as soon as it finishes (a killed batch loses only the
    records that were running; a rerun computes the others, tries failed ones again, and
    reruns a record whose settings changed).  DIR/summary.csv, .html and .json: per record
    the order, fits, stability verdicts and margins, widths and warnings.
    """
    from .batch import failed_row, find_records, write_summary
    from .campaign import TaskStore
    from .config import read_settings

    say = _Say(kw["quiet"])
    records = find_records(list(kw["sources"]), kw["manifest"])
    settings: dict[str, Any] = {}
    source = "the batch"
    if kw["settings_file"] is not None:
        settings = read_settings(kw["settings_file"])
        source = str(kw["settings_file"])
        if "data" in settings or "data_file" in settings:
            raise InputError(
                f"'{source}' names a data file: a batch gives each record's own; remove "
                "'data' from the settings"
            )
    out = Path(kw["out_dir"])
    if out.exists() and not out.is_dir():
        raise InputError(f"--out '{out}' is a file: give a folder for the batch")
    TaskStore.refuse_foreign(out, "batch")  # before any record is checked or run
    # Every record's settings are checked (and mapped onto run's options) before any record
    # runs; what a record is computed from is its fingerprint.
    defaults: dict[str, dict[str, Any]] = {}
    prints: dict[str, str] = {}
    for r in records:
        merged = {**settings, **r.overrides}
        where = source if not r.overrides else f"{source} with record '{r.name}' of the manifest"
        defaults[r.name] = _command_defaults(run_cmd, merged, where, data_key=False)
        prints[r.name] = _fingerprint(str(r.data), merged, kw["figures"])
        try:
            run_cmd.make_context(
                "run",
                [str(r.data), "--out", str(out / "runs" / r.name)],
                default_map=defaults[r.name],
            )
        except click.exceptions.ClickException as exc:
            raise InputError(
                f"record '{r.name}': {' '.join(exc.format_message().split())} (give it in "
                "--settings or the record's manifest entry)"
            ) from None
    store = TaskStore(out, "batch")
    (out / "runs").mkdir(exist_ok=True)
    local = kw["scheduler"] is None and kw["workers"] == 1
    tasks = {
        r.name: (
            str(r.data),
            defaults[r.name],
            str(out / "runs" / r.name),
            kw["figures"],
            None if local else 1,  # on a cluster each run has one process
            r.name,
            prints[r.name],
        )
        for r in records
    }
    for r in records:  # a record whose settings changed since it was stored runs again
        rec = store.get(r.name)
        if (
            rec is not None
            and rec.get("status") == "ok"
            and rec["result"].get("fingerprint") != prints[r.name]
        ):
            store.discard(r.name)
    report = _run_tasks(say, "batch", tasks, batch_record, store, kw)
    results, failures = store.results(), store.failures()
    rows = [
        {k: v for k, v in results[r.name].items() if k != "fingerprint"}
        if r.name in results
        else failed_row(r.name, failures.get(r.name, "not run"))
        for r in records
    ]
    write_summary(out, rows, title=f"intervalsysid batch: {len(rows)} record(s)")
    if not say.quiet:
        say.console.print(report.summary())
        for row in rows:
            if row["status"] == "ok":
                stable = [
                    k[: -len(".stable")] for k, v in row.items() if k.endswith(".stable") and v
                ]
                say.console.print(
                    f"{row['record']}: order {row['order']}, fit {_g(row['fit_percent_min'])} %, "
                    f"robustly stable: {', '.join(stable) or 'none'}"
                    + (f", {row['warnings']} warning(s)" if row["warnings"] else "")
                )
            else:
                say.console.print(f"{row['record']}: failed: {row['error']}")
        say.console.print(f"Wrote {out / 'summary.csv'} and {out / 'summary.html'}")
    failed = sum(1 for row in rows if row["status"] != "ok")
    if failed:
        click.echo(f"warning: {failed} record(s) failed (see {out / 'summary.csv'})", err=True)


@cli.command("analyze")
@click.argument("family_file", metavar="FAMILY.json", type=click.Path(path_type=Path))
@click.option(
    "--family",
    "family_name",
    default=None,
    help="With a result.json: the family to analyse (default: all of them).",
)
@click.option(
    "--controller",
    type=click.Path(path_type=Path),
    default=None,
    help='Controller JSON {"domain", "dt", "numerator", "denominator"}: closed-loop stability '
    "(a MIMO family takes a matrix numerator [plant inputs][plant outputs][coefficients]).",
)
@click.option(
    "--freq-hz",
    "freq_hz",
    default=None,
    metavar="LO:HI:N",
    help="N frequencies from LO to HI Hz (default: a grid around the family's modes).",
)
@click.option("--log", "log_grid", is_flag=True, help="Space --freq-hz logarithmically.")
@_out_options
@_common
def analyze_cmd(**kw: Any) -> None:
    """Envelopes, root clusters and robust stability of an interval family."""
    from .family_io import load_families, parse_frequency_grid
    from .interval import analyze_family, load_controller
    from .resources import check_analysis_memory
    from .run_folder import write_analysis

    say, timer, folder = _start(kw, kw["family_file"], kw["controller"])
    with timer.stage("load family"):
        families = load_families(kw["family_file"], kw["family_name"])
        controller = load_controller(kw["controller"]) if kw["controller"] else None
        if controller is not None and kw["family_name"] is None and len(families) > 1:
            # A controller lives in one domain: analyse the families of that domain.
            families = {k: f for k, f in families.items() if f.domain == controller.domain}
            if not families:
                raise InputError(
                    f"no family in '{kw['family_file']}' is in the controller's domain "
                    f"'{controller.domain}': give a controller of the families' domain"
                )
    grids = {
        name: parse_frequency_grid(kw["freq_hz"], kw["log_grid"], fam)
        for name, fam in families.items()
    }
    check_analysis_memory(families, grids)
    results = {}
    for name, fam in families.items():
        with timer.stage(f"analysis of {name}"):
            results[name] = analyze_family(fam, controller, grids[name])
    with timer.stage("write outputs"):
        write_analysis(folder, results, kw["family_file"], controller)
    say.analysis(results, kw["out"], controller is not None)
    say.timings(timer, kw["timings"])


def _g(x: float | None) -> str:
    """A number of a record for the terminal (``None`` is JSON's infinity)."""
    return "inf" if x is None else f"{x:.4g}"


def _plain(value: Any) -> str:
    """``value`` as literal text in a rich string: a name like ``y[/]`` is not markup, and
    control characters are shown as escapes."""
    from rich.markup import escape

    from .run_folder import printable

    return escape(printable(str(value)))


class _Bars:
    """Progress bars of the long stages (the bootstrap, the analysis, the figures)."""

    def __init__(self, progress: Any) -> None:
        self.progress = progress
        self.tasks: dict[str, Any] = {}

    def start(self, stage: str, total: int) -> None:
        if self.progress is not None and stage not in self.tasks:
            self.tasks[stage] = self.progress.add_task(stage, total=total)
            self.progress.refresh()

    def step(self, stage: str, done: int, total: int) -> None:
        """``progress(stage, done, total)`` of :func:`~intervalsysid.pipeline.quantify`: the
        running stages show a bar, a finished one gives way."""
        if self.progress is None:
            return
        self.start(stage, total)
        if done >= total:
            self.progress.remove_task(self.tasks.pop(stage))
            self.progress.refresh()
        else:
            self.progress.update(self.tasks[stage], completed=done, refresh=True)

    def figure(self, name: str) -> None:
        if self.progress is not None and "figures" in self.tasks:
            self.progress.update(
                self.tasks["figures"], advance=1, description=f"figures ({name})", refresh=True
            )


class _Say:
    """The terminal side of a run: stage lines, the summary table, timings."""

    def __init__(self, quiet: bool) -> None:
        from rich.console import Console

        self.quiet = quiet
        self.console = Console(highlight=False, soft_wrap=True)

    def stage(self, name: str) -> None:
        if not self.quiet:
            self.console.print(f"[dim]-[/dim] {_plain(name)}")

    def orders(self, diagram: Any, out: Path) -> None:
        from rich.table import Table

        unit = diagram.frequency_unit
        table = Table(title="Stable columns", title_justify="left")
        for col in (f"frequency {unit}", "damping %", "stable in orders", "first"):
            table.add_column(col, justify="right")
        for c in diagram.columns:
            table.add_row(
                f"{c['frequency_hz']:.4g}",
                f"{100 * c['damping_ratio']:.3f}",
                f"{len(c['stable_in'])} of {len(diagram.orders)}",
                str(c["first_order"]),
            )
        self.console.print(table)
        self.console.print(f"Suggested order: [bold]{diagram.suggested_order}[/bold]")
        self.console.print(_plain(diagram.reason))
        self.console.print(f"Wrote {_plain(str(out / 'orders.json'))}")

    def _multichannel(self, q: Any) -> None:
        c = self.console
        c.print(f"\n[bold]Interval model ({_plain(q.summary().splitlines()[0])})[/bold]")
        for line in q.summary().splitlines()[1:]:
            c.print(_plain(line))
        if q.analysis is not None:
            for name, a in q.analysis.items():
                c.print(f"{_plain(name)}: {_plain(a.summary().splitlines()[0])}")

    def summary(
        self, result: Any, out: Path, quantified: Any = None, benchmark: Any = None
    ) -> None:
        if self.quiet:
            return
        from rich.table import Table

        nom = result.nominal
        data = result.data
        c = self.console
        from .units import frequency_unit

        unit = frequency_unit(data.dt)
        timebase = (
            "no time base (dt = 1: frequencies in cycles/sample)"
            if unit != "Hz"
            else f"dt = {data.dt:g} s"
        )
        c.print(
            f"\n[bold]Nominal model[/bold]: order {nom.order}, numerator degree "
            f"{nom.num_degree}, {data.inputs} input(s) x {data.outputs} output(s), "
            f"{data.samples} samples, {timebase}"
        )
        c.print(
            f"OKID observer order {nom.observer_order}, ERA Hankel "
            f"{nom.hankel_rows} x {nom.hankel_cols} blocks"
        )
        ref = getattr(nom, "refinement", None)
        if ref:
            c.print(
                f"Refined by output error: squared output error {ref['cost_initial']:.4g} at "
                f"ERA's poles -> {ref['cost']:.4g} ({ref['iterations']} evaluations"
                f"{'' if ref['converged'] else ', not converged'})"
            )
        table = Table(title="Identified modes", title_justify="left")
        for col in ("#", f"frequency {unit}", "damping %", "|z|", "EMAC", "MSV"):
            table.add_column(col, justify="right")
        for i, md in enumerate(nom.modes, 1):
            table.add_row(
                str(i),
                f"{md.frequency_hz:.4f}",
                f"{100 * md.damping_ratio:.3f}",
                f"{abs(md.pole):.6f}",
                f"{md.emac:.3f}",
                f"{md.msv:.3e}",
            )
        c.print(table)
        fits = ", ".join(
            f"{_plain(name)} {f:.2f} %"
            for name, f in zip(data.output_names, result.fit_percent, strict=True)
        )
        c.print(f"Simulation fit: {fits}")
        if getattr(result, "cross_validated_fit", None) is not None:
            cv = ", ".join(
                f"{_plain(name)} {f:.2f} %"
                for name, f in zip(data.output_names, result.cross_validated_fit, strict=True)
            )
            c.print(f"Cross-validated fit (first 70 % identifies, last 30 % validates): {cv}")
        warnings = result.warnings
        if quantified is not None:
            self._uncertainty(quantified, benchmark)
            warnings = quantified.warnings
        for w in warnings:
            c.print(f"[yellow]warning:[/yellow] {_plain(w)}")
        c.print(f"Wrote {_plain(out / 'result.json')}")

    def _uncertainty(self, q: Any, benchmark: Any) -> None:
        from .multichannel import MultichannelResult

        if isinstance(q, MultichannelResult):
            self._multichannel(q)
            return
        c = self.console
        sel = q.selection
        ranges = ", ".join(
            f"{r.lo_hz:.4g}-{r.hi_hz:.4g} {sel.frequency_unit} ({r.indices.size})"
            for r in sel.ranges
        )
        c.print(
            f"\n[bold]Parametric uncertainty[/bold]: {sel.n_points} points above "
            f"|g_e| > {sel.level:.3g} ({sel.method}): {ranges}"
        )
        pts = q.realizations
        c.print(
            f"Realisations ({q.settings.weighting} weighting): {pts.n_points} models, "
            f"exact fit to {pts.fit_error.max():.1e}, |dg_perp|/|g_e| median "
            f"{np.median(pts.perp_ratio):.3f}, R(nominal) = p0 to {q.nominal_refit_error:.1e}"
        )
        sv = q.structures.singular_values["discrete_structure2"][1]
        c.print("Structure 2 singular values of Delta_d: " + " ".join(f"{v:.2e}" for v in sv))
        self._calibrated_modes(q, sel.frequency_unit)
        if benchmark and "membership" in benchmark:
            inside = ", ".join(
                f"{name.replace('_structure', ' s')}: {'inside' if v['inside'] else 'OUTSIDE'}"
                for name, v in benchmark["membership"].items()
            )
            c.print(f"Actual model vs families: {inside}")

    def _calibrated_modes(self, q: Any, unit: str) -> None:
        """The calibrated family's modal intervals beside structure 3's ranges."""
        cal = getattr(q, "calibrated", None)
        modes = None if cal is None or not cal.modes else cal.modes["discrete"]["modes"]
        if not modes:
            return
        from rich.table import Table

        s3 = q.structure3.get("discrete", {}).get("modes", [])
        table = Table(
            title=f"Modal intervals of the calibrated family ({100 * cal.modes['level']:g} %, "
            f"{cal.modes['method']}, from the redraws' poles) beside structure 3",
            title_justify="left",
        )
        # A row per mode and quantity: side by side, the two quantities' intervals made a
        # table of 100 characters, squeezed unreadable in an 80-column terminal or log.
        for col in ("#", "", "nominal", "interval", "structure 3"):
            table.add_column(col, justify="right", no_wrap=True)

        def span(r: Any, scale: float = 1.0, digits: int = 4) -> str:
            return "-" if not r else f"[{scale * r[0]:.{digits}g}, {scale * r[1]:.{digits}g}]"

        for i, md in enumerate(modes, 1):
            # Structure 3's entry of the same nominal pole (both tables come from p0).
            near = min(
                s3,
                key=lambda e: abs(complex(*e["nominal_pole"]) - complex(*md["nominal_pole"])),
                default=None,
            )
            table.add_row(
                str(i),
                f"f {unit}",
                f"{md['nominal_frequency_hz']:.4f}",
                span(md["frequency_hz"], digits=5),
                span(near["frequency_hz"] if near else None, digits=5),
            )
            table.add_row(
                "",
                "zeta %",
                f"{100 * md['nominal_damping_ratio']:.3f}",
                span(md["damping_ratio"], 100.0),
                span(near["damping_ratio"] if near else None, 100.0),
                end_section=i < len(modes),
            )
        self.console.print(table)

    @contextmanager
    def bars(self) -> Iterator[_Bars]:
        """Progress bars for the stages that take seconds; none with ``--quiet``.

        The bars refresh when a stage reports progress, not from a thread of their own: a
        process with one thread may fork its workers (``intervalsysid.parallel``).
        """
        if self.quiet:
            yield _Bars(None)
            return
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn

        with Progress(
            TextColumn("  {task.description}"),
            BarColumn(),
            MofNCompleteColumn(),
            console=self.console,
            transient=True,
            auto_refresh=False,
        ) as progress:
            yield _Bars(progress)

    def analysis(self, results: dict[str, Any], out: Path, closed_loop: bool) -> None:
        if self.quiet:
            return
        from rich.table import Table

        c = self.console
        for name, res in results.items():
            if hasattr(res, "singular_values"):  # a MIMO family: its verdicts in a few lines
                c.print(f"\n[bold]{_plain(name)}[/bold] ({res.family.domain}):")
                for line in res.summary().splitlines():
                    c.print(f"  {_plain(line)}")
                continue
            st = res.stability
            what = "closed loop" if closed_loop else "family"
            verdict = "robustly stable" if st.robustly_stable else "[red]NOT robustly stable[/red]"
            c.print(
                f"\n[bold]{_plain(name)}[/bold] ({res.family.domain}): {what} {verdict} "
                f"({st.method}), stability margin {st.margin:.4g}"
            )
            table = Table(title="Root clusters (upper half plane)", title_justify="left")
            for col in ("#", "frequency Hz", "damping ratio"):
                table.add_column(col, justify="right")
            k = 0
            for cl in res.root_clusters.to_list():
                if max(p[1] for p in cl["polygon"]) < 0:
                    continue
                k += 1
                f, z = cl["frequency_hz"], cl["damping_ratio"]
                table.add_row(str(k), f"{_g(f[0])} - {_g(f[1])}", f"{_g(z[0])} - {_g(z[1])}")
            c.print(table)
            env = res.envelope
            if env.unbounded.any():
                c.print(
                    f"[yellow]warning:[/yellow] the envelope is unbounded at "
                    f"{int(env.unbounded.sum())} of {env.frequency_hz.size} frequencies "
                    "(a member has a pole on the boundary there)"
                )
        c.print(f"Wrote {_plain(out / 'analysis.json')} and the figures")

    def study(self, summary: dict[str, Any]) -> None:
        """A study's coverage table per noise scale, and its calibration curves."""
        from rich.table import Table

        optional = (  # the modal benchmark's columns, where the tasks measured them
            ("denominator", "den", "{:.2f}"),
            ("numerator", "num", "{:.2f}"),
            ("response_median", "resp", "{:.3f}"),
            ("response_all", "all", "{:.2f}"),
            ("width_median", "width", "{:.2f}"),
            ("poles", "poles", "{:.2f}"),
            ("factor_median", "k", "{:.3g}"),
        )
        for scale, table in summary["settings"].items():
            rows = table["families"]
            shown = [o for o in optional if any(o[0] in v for v in rows.values())]
            t = Table(
                title=f"noise x{float(scale):g}: {table['seeds']} seeds",
                title_justify="left",
                box=None,
                padding=(0, 1),
                collapse_padding=True,  # the modal columns fit in 80 columns
            )
            t.add_column("family", no_wrap=True)
            t.add_column("inside % (SE)", justify="right", no_wrap=True)
            for _, head, _ in shown:
                t.add_column(head, justify="right", no_wrap=True)
            for name, v in rows.items():
                cells = [f"{100 * v['coverage']:.1f} ({100 * v['standard_error']:.1f})"]
                for key, _, fmt in shown:
                    x = v.get(key, "")
                    cells.append("" if x == "" else ("inf" if x is None else fmt.format(x)))
                t.add_row(name, *cells)
            self.console.print(t)
            for fam, c in table.get("calibration_curve", {}).items():
                cells_text = ", ".join(
                    f"{100 * lv:g} % -> {100 * cv:.1f} % (SE {100 * se:.1f})"
                    for lv, cv, se in zip(
                        c["levels"], c["coverage"], c["standard_error"], strict=True
                    )
                )
                self.console.print(f"  {fam}, stated -> delivered: {cells_text}")
        if summary["failed"]:
            self.console.print(f"warning: {summary['failed']} seed(s) failed (see DIR/tasks)")

    def timings(self, timer: Any, show: bool = True) -> None:
        if not show:
            return
        for name, t in timer.stages:
            self.console.print(f"  {t * 1e3:9.1f} ms  {_plain(name)}")
        self.console.print(f"  {timer.total * 1e3:9.1f} ms  total")


def _debug_requested(argv: Sequence[str]) -> bool:
    return "--debug" in argv or os.environ.get("INTERVALSYSID_DEBUG", "") not in ("", "0")


class Terminated(BaseException):
    """SIGTERM or SIGHUP: unwinds like Ctrl-C, so that temporary outputs are removed."""

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = signum


@contextmanager
def _clean_exit_on_signals() -> Iterator[None]:
    """Turn SIGTERM and SIGHUP into :class:`Terminated` while a command runs."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    names = [n for n in ("SIGTERM", "SIGHUP") if hasattr(signal, n)]
    sigs = [getattr(signal, n) for n in names]

    def handler(signum: int, frame: Any) -> None:
        for sig in sigs:  # a second signal must not interrupt the cleanup
            signal.signal(sig, signal.SIG_IGN)
        raise Terminated(signum)

    old = {sig: signal.signal(sig, handler) for sig in sigs}
    try:
        yield
    finally:
        for sig, h in old.items():
            signal.signal(sig, h)


def _matplotlib_config_dir() -> None:
    """A private, reused matplotlib folder when the user's cannot be written (read-only HOME).

    Matplotlib would otherwise make a new temporary folder on every run and say so on
    stderr, even under ``--quiet``.
    """
    if "MPLCONFIGDIR" in os.environ:
        return
    home = Path.home() if "HOME" in os.environ else None
    for env, default in (("XDG_CONFIG_HOME", ".config"), ("XDG_CACHE_HOME", ".cache")):
        base = os.environ.get(env) or (str(home / default) if home else "")
        d = Path(base, "matplotlib")
        try:
            d.mkdir(parents=True, exist_ok=True)
        except OSError:
            break
        if not (d.is_dir() and os.access(d, os.W_OK)):
            break
    else:
        return
    import tempfile

    uid = os.getuid() if hasattr(os, "getuid") else 0
    private = Path(tempfile.gettempdir(), f"intervalsysid-matplotlib-{uid}")
    try:
        private.mkdir(mode=0o700, exist_ok=True)
        st = os.lstat(private)
        ours = not os.path.islink(private) and (not hasattr(os, "getuid") or st.st_uid == uid)
    except OSError:
        ours = False
    if not ours:
        import atexit
        import shutil

        private = Path(tempfile.mkdtemp(prefix="intervalsysid-matplotlib-"))
        atexit.register(shutil.rmtree, private, True)
    os.environ["MPLCONFIGDIR"] = str(private)


def _interrupted(state: dict[str, Any], what: str) -> str:
    folder = state.get("out")
    if folder is not None and folder.committed:
        return f"error: {what} after the results were written to '{folder.shown}'"
    return f"error: {what}; no output was written"


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``intervalsysid`` command; returns the exit status.

    Examples
    --------
    >>> main(["--version"])
    intervalsysid, version 0.1.0
    0
    """
    args = list(sys.argv[1:] if argv is None else argv)
    debug = _debug_requested(args)
    _matplotlib_config_dir()
    from threadpoolctl import threadpool_limits

    state: dict[str, Any] = {}
    try:
        # The linear algebra here is many small problems: one BLAS thread is several times
        # faster than threads contending (measured 4 ms against 18 ms per identification on
        # two busy cores), and the commands spread their own work over the cores.
        with threadpool_limits(1), _clean_exit_on_signals():
            rv = cli.main(args=args, prog_name="intervalsysid", standalone_mode=False, obj=state)
        code = rv if isinstance(rv, int) else 0
    except InputError as exc:
        if debug:
            traceback.print_exc()
        click.echo(f"error: {exc}", err=True)
        code = EXIT_INPUT
    except click.exceptions.ClickException as exc:
        if debug:
            traceback.print_exc()
        hint = ""
        ctx = getattr(exc, "ctx", None)
        if ctx is not None:
            hint = f" (see '{ctx.command_path} --help')"
        click.echo(f"error: {' '.join(exc.format_message().split())}{hint}", err=True)
        code = EXIT_INPUT
    except (click.exceptions.Abort, KeyboardInterrupt):
        click.echo(_interrupted(state, "interrupted"), err=True)
        code = EXIT_INTERRUPT
    except Terminated as exc:
        name = signal.Signals(exc.signum).name
        click.echo(_interrupted(state, f"stopped by {name}"), err=True)
        code = 128 + exc.signum
    except MemoryError as exc:
        if debug:
            traceback.print_exc()
        detail = " ".join(str(exc).split())
        click.echo(
            "error: out of memory"
            + (f" ({detail})" if detail else "")
            + ": the run needs more memory than this machine has free; shorten the record, "
            "lower --order or --bootstrap, or use a machine with more memory",
            err=True,
        )
        code = EXIT_INPUT
    except Exception as exc:  # a bug, not bad input: say so, keep it to one line
        if debug:
            traceback.print_exc()
        msg = " ".join(str(exc).split())
        click.echo(
            f"error: internal error ({type(exc).__name__}: {msg}); rerun with --debug for the "
            "traceback and please report it",
            err=True,
        )
        code = EXIT_INTERNAL
    return code
