"""Command line: argument parsing, the terminal summary, and error reporting only.

Every command is a thin layer over the Python API (:mod:`intervalsysid.pipeline`).  A
problem the user can fix (:class:`~intervalsysid.errors.InputError`, or a usage error)
prints one line ``error: ...`` on stderr and exits with status 2; ``--debug`` (anywhere on
the command line, or ``INTERVALSYSID_DEBUG=1``) shows the traceback instead.  Results are
written to a temporary folder and moved into place only when the run succeeded.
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
from .errors import InputError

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
_RUN_CONTROL = {"out", "force", "quiet", "timings", "config", "debug"}


def _load_config(ctx: click.Context, param: click.Parameter, value: Path | None) -> None:
    """``--config`` callback: the settings file becomes the command's defaults."""
    if value is None:
        return
    from .config import read_settings, settings_for_command

    ctx.meta[_CONFIG_KEY] = value
    options: dict[str, str] = {}
    multiple = []
    kinds: dict[str, Any] = {}
    for p in ctx.command.params:
        if p.name is None or p.name in _RUN_CONTROL:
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
    mapped = settings_for_command(read_settings(value), options, multiple, str(value), kinds)
    ctx.default_map = {**(ctx.default_map or {}), **mapped}


def _param_kind(p: click.Parameter) -> Any:
    """The Python type a settings-file value of ``p`` must have (see ``settings_for_command``)."""
    if getattr(p, "is_flag", False):
        return bool
    t = p.type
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


def _settings_used(ctx: click.Context) -> dict[str, Any]:
    """The command's options as finally resolved (file, command line, defaults)."""
    out: dict[str, Any] = {}
    for p in ctx.command.params:
        if p.name is None or p.name in _RUN_CONTROL or p.name not in ctx.params:
            continue
        value = ctx.params[p.name]
        if isinstance(value, tuple):
            value = list(value)
        if isinstance(value, Path):
            value = str(value.resolve())
        out["data" if p.name == "data_file" else p.name] = value
    return out


def _resolved(result: Any) -> dict[str, Any]:
    """The defaults a run resolved, to fill the options left at 'default' in the record."""
    nom = result.nominal
    out: dict[str, Any] = {
        "num_degree": nom.num_degree,
        "observer_order": nom.observer_order,
        "hankel_rows": nom.hankel_rows,
        "hankel_cols": nom.hankel_cols,
    }
    unc = getattr(result, "settings", None)
    if hasattr(result, "selection"):
        out["level"] = result.selection.level
        if unc.bound is not None:
            out["bound"] = unc.bound
        out["weighting"] = unc.weighting
        out["input_floor"] = unc.input_floor
        out["bootstrap"] = unc.bootstrap
    return out


def _write_settings(
    tmp: Path, ctx: click.Context, command: str, resolved: dict[str, Any] | None = None
) -> dict[str, Any]:
    """Write ``settings.toml`` (re-runnable) and return the settings for ``result.json``.

    Options left at their default are recorded with the value the run resolved for them
    (observer order, Hankel size, numerator degree, bound, weighting), so the file repeats
    the run even if a later version changes a default.
    """
    from .config import dump_toml

    used = _settings_used(ctx)
    for key, value in (resolved or {}).items():
        if key in used and used[key] is None:
            used[key] = value
    header = (
        f"Settings of 'intervalsysid {command}' as run; repeat with\n"
        f"intervalsysid {command} --config settings.toml --out NEW_DIR"
    )
    (tmp / "settings.toml").write_text(dump_toml(used, header), encoding="utf-8")
    # No paths in result.json: the data file is named in 'data' and in 'provenance'.
    return {k: v for k, v in used.items() if k != "data"}


def _with_settings_used(record: dict[str, Any], used: dict[str, Any]) -> dict[str, Any]:
    """``record`` with ``settings_used`` right after ``settings``."""
    out: dict[str, Any] = {}
    for k, v in record.items():
        out[k] = v
        if k == "settings":
            out["settings_used"] = used
    return out


def _out_options(f: Callable[..., Any]) -> Callable[..., Any]:
    f = click.option(
        "--force", is_flag=True, help="Replace an existing output folder (only on success)."
    )(f)
    f = click.option(
        "--out",
        "out",
        required=True,
        type=click.Path(file_okay=False, path_type=Path),
        help="Output folder (created; must not hold a result unless --force).",
    )(f)
    return f


def _model_options(f: Callable[..., Any]) -> Callable[..., Any]:
    f = click.option(
        "--hankel-cols",
        type=int,
        default=None,
        help="ERA block columns (default: see docs/identification.md).",
    )(f)
    f = click.option(
        "--hankel-rows",
        type=int,
        default=None,
        help="ERA block rows (default: max(10 m/q, 2 p, 20)).",
    )(f)
    f = click.option(
        "--observer-order",
        type=int,
        default=None,
        help="OKID observer order p (default: max(4 m/q, 10), capped by N).",
    )(f)
    f = click.option(
        "--num-degree",
        type=int,
        default=None,
        help="Numerator degree: m (biproper) or m-1 (strictly proper). "
        "Default: m-1 unless the direct term D is significant.",
    )(f)
    return f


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


def _uncertainty_options(f: Callable[..., Any]) -> Callable[..., Any]:
    f = click.option(
        "--calibration-draws",
        type=int,
        default=40,
        show_default=True,
        help="Double bootstrap: how many redraws get a second level.",
    )(f)
    f = click.option(
        "--inner-bootstrap",
        type=int,
        default=20,
        show_default=True,
        help="Double bootstrap: redraws of each of those.",
    )(f)
    f = click.option(
        "--calibration",
        type=click.Choice(["double", "loo"]),
        default="double",
        show_default=True,
        help="Width rule of the calibrated family: double bootstrap or leave-one-out.",
    )(f)
    f = click.option(
        "--coverage-level",
        type=float,
        default=0.95,
        show_default=True,
        help="Joint coverage the calibrated family is sized for, in (0, 1).",
    )(f)
    f = click.option(
        "--block-length",
        type=int,
        default=None,
        help="Block length of --resampling block (default 4 N^(1/3)).",
    )(f)
    f = click.option(
        "--resampling",
        type=click.Choice(["phase", "block"]),
        default="phase",
        show_default=True,
        help="Bootstrap redraws of the output error: phase-randomised or moving blocks.",
    )(f)
    f = click.option(
        "--bootstrap-seed",
        type=int,
        default=0,
        show_default=True,
        help="Seed of the bootstrap redraws.",
    )(f)
    f = click.option(
        "--bootstrap",
        "bootstrap",
        type=int,
        default=None,
        help="Bootstrap redraws B for the calibrated family (default 100; 0 leaves it out).",
    )(f)
    f = click.option(
        "--weight-order",
        type=int,
        default=2,
        show_default=True,
        help="Order of the fitted weight (with --bound-kind weight).",
    )(f)
    f = click.option(
        "--bound-coverage",
        type=float,
        default=0.95,
        show_default=True,
        help="Share of the frequencies outside the ranges a chosen bound must cover.",
    )(f)
    f = click.option(
        "--bound-kind",
        type=click.Choice(["constant", "weight"]),
        default="constant",
        show_default=True,
        help="Nonparametric bound: a constant |Delta G|, or a fitted weight W(z).",
    )(f)
    f = click.option(
        "--input-floor",
        type=float,
        default=None,
        help="Input-DFT level (relative to its RMS) below which a frequency is flagged "
        "(default 1e-6).",
    )(f)
    f = click.option(
        "--segment-length", type=int, default=None, help="Welch segment for --estimator h1."
    )(f)
    f = click.option(
        "--estimator",
        type=click.Choice(["dft", "h1"]),
        default="dft",
        show_default=True,
        help="Model-error spectrum: the paper's DFT ratio, or Welch-averaged H1.",
    )(f)
    f = click.option(
        "--weighting",
        type=click.Choice(["levy", "sk"]),
        default=None,
        help="Weighting of the least-squares realisation (default sk, see docs/coverage.md).",
    )(f)
    f = click.option(
        "--level",
        type=float,
        default=None,
        help="Level |g_e| must exceed at a chosen point (default: --bound if given, "
        "else 5 x median |g_e|).",
    )(f)
    f = click.option(
        "--bound",
        type=float,
        default=None,
        help="Constant nonparametric bound |Delta G| (default: the --bound-coverage "
        "quantile of |g_e| outside the ranges); also the level unless --level is given.",
    )(f)
    f = click.option(
        "--auto-ranges",
        is_flag=True,
        help="Choose the ranges around the identified modes (the default without --ranges).",
    )(f)
    f = click.option(
        "--ranges",
        default=None,
        metavar="LO:HI,...",
        help="Frequency ranges in Hz for the parametric uncertainty, e.g. 0.6:1.0,4.2:4.5.",
    )(f)
    return f


def _uncertainty_settings(kw: dict[str, Any], default_bound: float | None = None) -> Any:
    from .pipeline import DEFAULT_BOOTSTRAP, DEFAULT_WEIGHTING, UncertaintySettings
    from .selection import parse_ranges
    from .spectrum import DEFAULT_INPUT_FLOOR

    if kw["ranges"] and kw["auto_ranges"]:
        raise InputError("--ranges and --auto-ranges exclude each other: give one of them")
    ranges = parse_ranges(kw["ranges"]) if kw["ranges"] else None
    if kw["ranges"] is not None and not ranges:
        raise InputError("--ranges is empty: give LO:HI in Hz, e.g. --ranges 0.6:1.0")
    bound = kw["bound"] if kw["bound"] is not None else default_bound
    for flag, value in (("--bound", bound), ("--level", kw["level"])):
        if value is not None and not (value > 0 and value < float("inf")):
            raise InputError(f"{flag} {value!r} must be a positive number")
    if not (0.0 < kw["coverage_level"] < 1.0):
        raise InputError(
            f"--coverage-level {kw['coverage_level']!r} must be strictly between 0 and 1 "
            "(e.g. 0.95)"
        )
    if kw["bootstrap"] is not None and kw["bootstrap"] < 0:
        raise InputError(f"--bootstrap {kw['bootstrap']} must be >= 0 (0 leaves it out)")
    return UncertaintySettings(
        ranges=tuple(ranges) if ranges else None,
        bound=bound,
        level=kw["level"],
        weighting=kw["weighting"] or DEFAULT_WEIGHTING,
        estimator=kw["estimator"],
        segment_length=kw["segment_length"],
        input_floor=DEFAULT_INPUT_FLOOR if kw["input_floor"] is None else kw["input_floor"],
        bound_kind=kw["bound_kind"],
        bound_coverage=kw["bound_coverage"],
        weight_order=kw["weight_order"],
        bootstrap=DEFAULT_BOOTSTRAP if kw["bootstrap"] is None else kw["bootstrap"],
        bootstrap_seed=kw["bootstrap_seed"],
        resampling=kw["resampling"],
        block_length=kw["block_length"],
        coverage_level=kw["coverage_level"],
        calibration=kw["calibration"],
        inner_bootstrap=kw["inner_bootstrap"],
        calibration_draws=kw["calibration_draws"],
    )


def _identify_settings(kw: dict[str, Any], num_degree: int | None = None) -> Any:
    from .pipeline import IdentifySettings

    return IdentifySettings(
        order=kw["order"],
        num_degree=kw["num_degree"] if kw["num_degree"] is not None else num_degree,
        observer_order=kw["observer_order"],
        hankel_rows=kw["hankel_rows"],
        hankel_cols=kw["hankel_cols"],
    )


def _data_options(f: Callable[..., Any]) -> Callable[..., Any]:
    f = click.option("--time", "time_col", default=None, help="Time column/variable (default t).")(
        f
    )
    f = click.option(
        "--output", "outputs", multiple=True, help="Output channel(s), as --input. Default: y."
    )(f)
    f = click.option(
        "--input",
        "inputs",
        multiple=True,
        help="Input channel(s): CSV column name, or VAR / VAR:COL for .npz/.mat "
        "(1-based columns). Repeat or separate by commas. Default: u.",
    )(f)
    f = click.option("--dt", type=float, default=None, help="Sampling period in seconds.")(f)
    f = click.argument("data_file", metavar="DATA", type=click.Path(path_type=Path))(f)
    return f


def _load(kw: dict[str, Any]) -> Any:
    from .data import load_data

    return load_data(
        kw["data_file"],
        inputs=list(kw["inputs"]) or None,
        outputs=list(kw["outputs"]) or None,
        dt=kw["dt"],
        time=kw["time_col"],
    )


def _start(kw: dict[str, Any], *inputs: Any) -> tuple[_Say, Any]:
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
    ctx.meta[_OUT_KEY] = folder
    if isinstance(ctx.obj, dict):
        ctx.obj["out"] = folder  # main() says whether an interrupted run had written it
    say = _Say(kw["quiet"])
    return say, StageTimer(on_stage=say.stage)


_OUT_KEY = "intervalsysid.out"
_CONFIG_KEY = "intervalsysid.config"


def _write_outputs(
    kw: dict[str, Any],
    timer: Any,
    command: str,
    record: dict[str, Any],
    resolved: dict[str, Any],
    write_more: Callable[[Path, dict[str, Any]], None] | None = None,
) -> None:
    """Everything goes into a temporary folder that replaces ``--out`` only on success.

    ``write_more(folder, record)`` writes what else the command produces (figures, the
    report) from the final record.
    """
    from .outputs import write_json

    ctx = click.get_current_context()
    with timer.stage("write outputs"), ctx.meta[_OUT_KEY].writing(command) as tmp:
        used = _write_settings(tmp, ctx, command, resolved)
        final = _with_settings_used(record, used)
        if write_more is not None:
            write_more(tmp, final)
        write_json(tmp / "result.json", final)


def _data_provenance(kw: dict[str, Any]) -> dict[str, Any]:
    from .record import provenance_record

    return provenance_record({"data_path": str(Path(kw["data_file"]).resolve())})


@cli.group()
def demo() -> None:
    """Built-in examples with a known actual system."""


@demo.command("minimast")
@click.option("--seed", type=int, default=0, show_default=True, help="Seed of the data.")
@click.option("--samples", type=int, default=2000, show_default=True, help="Samples N.")
@click.option(
    "--process-noise",
    type=float,
    default=None,
    help="Std of the process noise on each state (default 1e-5).",
)
@click.option(
    "--measurement-noise",
    type=float,
    default=None,
    help="Std of the output measurement noise (default 1e-8).",
)
@click.option("--order", type=int, default=6, show_default=True, help="Model order m.")
@_model_options
@_uncertainty_options
@_out_options
@_config_option
@_common
def demo_minimast_cmd(**kw: Any) -> None:
    """The paper's Mini-Mast example: data, nominal model, interval families.

    Writes DIR/data.csv and DIR/result.json.  The bound defaults to the paper's 5e-8.
    """
    from .data import write_csv
    from .examples import minimast
    from .pipeline import check_run_memory, quantify, true_response_check
    from .record import ARRAYS_FILE, benchmark_record, provenance_record, quantify_record

    say, timer = _start(kw)
    if kw["samples"] < 2:
        raise InputError(f"--samples {kw['samples']} is too small: the demo needs N >= 2")
    pn = minimast.PROCESS_NOISE_STD if kw["process_noise"] is None else kw["process_noise"]
    mn = (
        minimast.MEASUREMENT_NOISE_STD
        if kw["measurement_noise"] is None
        else kw["measurement_noise"]
    )
    if not (pn >= 0 and mn >= 0):
        raise InputError("noise levels must be >= 0: pass --process-noise/--measurement-noise")
    minimast.check_request(kw["seed"], kw["samples"])
    check_run_memory(kw["samples"])
    ident = _identify_settings(kw, num_degree=kw["order"] - 1)
    unc = _uncertainty_settings(
        kw, default_bound=minimast.paper_tables()["nonparametric_bound_constant"]
    )
    with timer.stage("data (Mini-Mast benchmark)"):
        rec = minimast.generate(
            seed=kw["seed"],
            samples=kw["samples"],
            process_noise_std=pn,
            measurement_noise_std=mn,
        )
    result = quantify(rec.data, ident, unc, timer)
    actual = minimast.actual_system()
    g_actual = actual.frequency_response(result.spectrum.frequency_hz)
    bench = {
        "name": "minimast",
        "seed": kw["seed"],
        "process_noise_std": pn,
        "measurement_noise_std": mn,
        **benchmark_record(result.nominal, actual.num, actual.den, actual.poles, result),
        "true_response_check": true_response_check(result, g_actual),
    }
    arrays: dict[str, Any] = {}
    record = quantify_record(
        result,
        "demo minimast",
        extra={"benchmark": bench, "provenance": provenance_record()},
        arrays=arrays,
    )
    extras = {
        "actual_response": g_actual,
        "noise": (rec.noise_free_output, rec.process_noise_output, rec.measurement_noise),
    }

    def write_more(tmp: Path, final: dict[str, Any]) -> None:
        write_csv(tmp / "data.csv", rec.data)
        if arrays:
            np.savez_compressed(tmp / ARRAYS_FILE, **arrays)
        say.figures(tmp, result, final, extras)

    resolved = {**_resolved(result), "process_noise": pn, "measurement_noise": mn}
    _write_outputs(kw, timer, "demo minimast", record, resolved, write_more)
    say.summary(result.identified, kw["out"], quantified=result, benchmark=bench)
    say.timings(timer, kw["timings"])


@cli.command("identify")
@_data_options
@click.option("--order", type=int, required=True, help="Model order m.")
@_model_options
@_out_options
@_config_option
@_common
def identify_cmd(**kw: Any) -> None:
    """Identify the nominal model of a record (OKID/ERA) and write DIR/result.json."""
    from .pipeline import identify
    from .record import identify_record

    say, timer = _start(kw, kw["data_file"])
    with timer.stage("load data"):
        data = _load(kw)
    result = identify(data, _identify_settings(kw), timer)
    record = identify_record(result, "identify", extra={"provenance": _data_provenance(kw)})
    _write_outputs(kw, timer, "identify", record, _resolved(result))
    say.summary(result, kw["out"])
    say.timings(timer, kw["timings"])


@cli.command("run")
@_data_options
@click.option("--order", type=int, required=True, help="Model order m.")
@_model_options
@_uncertainty_options
@_out_options
@_config_option
@_common
def run_cmd(**kw: Any) -> None:
    """The whole method on a record: nominal model, error spectrum, interval families."""
    from .pipeline import quantify
    from .record import ARRAYS_FILE, quantify_record

    say, timer = _start(kw, kw["data_file"])
    unc = _uncertainty_settings(kw)
    ident = _identify_settings(kw)
    with timer.stage("load data"):
        data = _load(kw)
    result = quantify(data, ident, unc, timer)
    arrays: dict[str, Any] = {}
    record = quantify_record(
        result, "run", extra={"provenance": _data_provenance(kw)}, arrays=arrays
    )

    def write_more(tmp: Path, final: dict[str, Any]) -> None:
        if arrays:
            np.savez_compressed(tmp / ARRAYS_FILE, **arrays)
        say.figures(tmp, result, final, None)

    _write_outputs(kw, timer, "run", record, _resolved(result), write_more)
    say.summary(result.identified, kw["out"], quantified=result)
    say.timings(timer, kw["timings"])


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
    help='Controller JSON {"domain", "dt", "numerator", "denominator"}: closed-loop stability.',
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
    from .interval import analyze_family, load_controller
    from .outputs import safe_stem, write_json
    from .pipeline import check_analysis_memory, load_families, parse_frequency_grid
    from .record import provenance_record
    from .report.figures import save_figure

    say, timer = _start(kw, kw["family_file"], kw["controller"])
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
    single = len(results) == 1
    # Family names come from a file: they name figures only through a sanitised stem.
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
        record["figures"] = ["envelope", "root_clusters"]
    else:
        record["families"] = {
            name: {
                **res.to_dict(),
                "figures": [f"{stems[name]}envelope", f"{stems[name]}root_clusters"],
            }
            for name, res in results.items()
        }
    record["provenance"] = provenance_record(
        {"family_path": str(Path(kw["family_file"]).resolve())}
    )
    ctx = click.get_current_context()
    with timer.stage("write outputs"), ctx.meta[_OUT_KEY].writing("analyze") as tmp:
        write_json(tmp / "analysis.json", record)
        for name, res in results.items():
            title = _printable(name)
            save_figure(res.plot_envelope(title=title), tmp / f"{stems[name]}envelope")
            save_figure(res.plot_root_clusters(), tmp / f"{stems[name]}root_clusters")
    say.analysis(results, kw["out"], controller is not None)
    say.timings(timer, kw["timings"])


def _g(x: float | None) -> str:
    """A number of a record for the terminal (``None`` is JSON's infinity)."""
    return "inf" if x is None else f"{x:.4g}"


def _printable(text: str) -> str:
    """``text`` with control characters written as escapes (``\\n``, ``\\x1b``): a name read
    from a file can neither break a line nor send a terminal control sequence."""
    return "".join(ch if ch.isprintable() else repr(ch)[1:-1] for ch in str(text))


def _plain(value: Any) -> str:
    """``value`` as literal text in a rich string: a name like ``y[/]`` is not markup."""
    from rich.markup import escape

    return escape(_printable(str(value)))


class _Say:
    """The terminal side of a run: stage lines, the summary table, timings."""

    def __init__(self, quiet: bool) -> None:
        from rich.console import Console

        self.quiet = quiet
        self.console = Console(highlight=False, soft_wrap=True)

    def stage(self, name: str) -> None:
        if not self.quiet:
            self.console.print(f"[dim]-[/dim] {_plain(name)}")

    def summary(
        self, result: Any, out: Path, quantified: Any = None, benchmark: Any = None
    ) -> None:
        if self.quiet:
            return
        from rich.table import Table

        nom = result.nominal
        data = result.data
        c = self.console
        c.print(
            f"\n[bold]Nominal model[/bold]: order {nom.order}, numerator degree "
            f"{nom.num_degree}, {data.inputs} input(s) x {data.outputs} output(s), "
            f"{data.samples} samples at dt = {data.dt:g} s"
        )
        c.print(
            f"OKID observer order {nom.observer_order}, ERA Hankel "
            f"{nom.hankel_rows} x {nom.hankel_cols} blocks"
        )
        table = Table(title="Identified modes", title_justify="left")
        for col in ("#", "frequency Hz", "damping %", "|z|", "EMAC", "MSV"):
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
        warnings = result.warnings
        if quantified is not None:
            self._uncertainty(quantified, benchmark)
            warnings = quantified.warnings
        for w in warnings:
            c.print(f"[yellow]warning:[/yellow] {_plain(w)}")
        c.print(f"Wrote {_plain(out / 'result.json')}")

    def _uncertainty(self, q: Any, benchmark: Any) -> None:
        c = self.console
        sel = q.selection
        ranges = ", ".join(f"{r.lo_hz:.3f}-{r.hi_hz:.3f} Hz ({r.indices.size})" for r in sel.ranges)
        c.print(
            f"\n[bold]Parametric uncertainty[/bold]: {sel.n_points} points above "
            f"|g_e| > {sel.level:.3g} ({sel.method}): {ranges}"
        )
        pts = q.realisations
        c.print(
            f"Realisations ({q.settings.weighting} weighting): {pts.n_points} models, "
            f"exact fit to {pts.fit_error.max():.1e}, |dg_perp|/|g_e| median "
            f"{np.median(pts.perp_ratio):.3f}, R(nominal) = p0 to {q.nominal_refit_error:.1e}"
        )
        sv = q.families["discrete_structure2"].den_singular_values
        c.print("Structure 2 singular values of Delta_d: " + " ".join(f"{v:.2e}" for v in sv))
        if benchmark and "membership" in benchmark:
            inside = ", ".join(
                f"{name.replace('_structure', ' s')}: {'inside' if v['inside'] else 'OUTSIDE'}"
                for name, v in benchmark["membership"].items()
            )
            c.print(f"Actual model vs families: {inside}")

    def figures(self, tmp: Path, result: Any, record: dict[str, Any], extras: Any) -> None:
        """Write the figures with a progress bar, then report.html (which embeds them)."""
        from rich.progress import BarColumn, Progress, TextColumn

        from .report import export_mat, write_report, write_run_figures

        with Progress(
            TextColumn("  figures"),
            BarColumn(),
            TextColumn("{task.description}"),
            console=self.console,
            transient=True,
            disable=self.quiet,
        ) as bar:
            n_jobs = 1 + (extras is not None) + len(result.analysis)
            task = bar.add_task("", total=int(n_jobs))

            def step(name: str) -> None:
                bar.update(task, advance=1, description=name)

            self._figures = write_run_figures(tmp, result, extras, progress=step)
        study = None
        if extras is not None:  # the benchmark: show the published coverage study
            from .examples.minimast import coverage_study

            study = coverage_study()
        write_report(tmp / "report.html", record, self._figures, study)
        export_mat(tmp / "model.mat", result)

    def analysis(self, results: dict[str, Any], out: Path, closed_loop: bool) -> None:
        if self.quiet:
            return
        from rich.table import Table

        c = self.console
        for name, res in results.items():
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
    """Entry point of the ``intervalsysid`` command; returns the exit status."""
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
