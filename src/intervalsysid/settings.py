"""What a run computes, as plain frozen dataclasses: the one source of defaults and help.

- :class:`DataSettings`: which file, channels and sampling period;
- :class:`IdentifySettings`: the nominal model (OKID/ERA);
- :class:`UncertaintySettings`: the parametric and nonparametric uncertainty, the
  calibrated family;
- :class:`BenchmarkSettings`: the built-in Mini-Mast record of ``demo minimast``.

Every field carries its help text (and, for the command line, its flag) in its metadata;
the command line generates its options from these fields (:func:`cli_fields`), so a
default is written once, here.  ``None`` means "the documented default, resolved by the
run" (e.g. the observer order, which depends on the order and the record); the run records
the value it resolved.

Examples
--------
>>> s = UncertaintySettings(bound=5e-8)
>>> s.weighting, s.bootstrap
('sk', 100)
>>> field_help(UncertaintySettings, "bootstrap_seed")
'Seed of the bootstrap redraws.'
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import MISSING, dataclass, field, fields
from typing import Any

import numpy as np

from .data import IOData, load_data
from .errors import InputError
from .identify.bootstrap import MAX_DRAWS, MAX_IDENTIFICATIONS, MIN_DRAWS
from .spectrum import DEFAULT_INPUT_FLOOR

__all__ = [
    "DEFAULT_BOOTSTRAP",
    "DEFAULT_CALIBRATION",
    "DEFAULT_INPUT_FLOOR",
    "DEFAULT_WEIGHTING",
    "BenchmarkSettings",
    "CliField",
    "DataSettings",
    "IdentifySettings",
    "UncertaintySettings",
    "cli_fields",
    "field_help",
]

DEFAULT_BOOTSTRAP = 100
"""Default bootstrap redraws, chosen by the coverage study (``docs/coverage.md``)."""

DEFAULT_CALIBRATION = "double"
"""Default rule for the calibrated family's width, chosen by the coverage study."""

DEFAULT_WEIGHTING = "sk"
"""Default weighting of ``R``, chosen by the coverage study (``docs/coverage.md``)."""


def _opt(help: str, **cli: Any) -> dict[str, Any]:
    """Field metadata: the help text and how the command line shows the field."""
    return {"help": help, "cli": cli}


@dataclass(frozen=True)
class DataSettings:
    """Where the record comes from (``load_data``'s arguments)."""

    path: str | None = field(
        default=None, metadata=_opt("The data file.", argument=True, param="data_file")
    )
    dt: float | None = field(default=None, metadata=_opt("Sampling period in seconds.", type=float))
    inputs: tuple[str, ...] = field(
        default=(),
        metadata=_opt(
            "Input channel(s): CSV column name, or VAR / VAR:COL for .npz/.mat (1-based "
            "columns). Repeat or separate by commas. Default: u.",
            flag="--input",
            multiple=True,
        ),
    )
    outputs: tuple[str, ...] = field(
        default=(),
        metadata=_opt("Output channel(s), as --input. Default: y.", flag="--output", multiple=True),
    )
    time: str | None = field(
        default=None,
        metadata=_opt("Time column/variable (default t).", flag="--time", param="time_col"),
    )
    records: tuple[str, ...] = field(
        default=(),
        metadata=_opt(
            "A further record of the same channels (one experiment per shaker, say); repeat "
            "for more. The spectrum is then the least squares over all records.",
            flag="--record",
            multiple=True,
            metavar="FILE",
        ),
    )

    def load_all(self) -> list[IOData]:
        """The record and the further ``records`` (same channel specs and ``dt``)."""
        first = self.load()
        return [first] + [
            load_data(
                path,
                inputs=list(self.inputs) or None,
                outputs=list(self.outputs) or None,
                dt=self.dt,
                time=self.time,
            )
            for path in self.records
        ]

    def load(self) -> IOData:
        """The record (:func:`~intervalsysid.data.load_data`)."""
        if self.path is None:
            raise InputError("no data file given: name one (DATA, or data = ... in --config)")
        return load_data(
            self.path,
            inputs=list(self.inputs) or None,
            outputs=list(self.outputs) or None,
            dt=self.dt,
            time=self.time,
        )


@dataclass(frozen=True)
class IdentifySettings:
    """Settings of the nominal identification (``None`` = the documented default)."""

    order: int = field(
        metadata=_opt(
            "Model order m (identify and run also take auto: the order the stabilisation "
            "diagram suggests, see intervalsysid orders).",
            type=int,
        )
    )
    num_degree: int | None = field(
        default=None,
        metadata=_opt(
            "Numerator degree: m (biproper) or m-1 (strictly proper). Default: m-1 unless "
            "the direct term D is significant.",
            type=int,
        ),
    )
    observer_order: int | None = field(
        default=None,
        metadata=_opt("OKID observer order p (default: max(4 m/q, 10), capped by N).", type=int),
    )
    hankel_rows: int | None = field(
        default=None,
        metadata=_opt("ERA block rows (default: max(10 m/q, 2 p, 20)).", type=int),
    )
    hankel_cols: int | None = field(
        default=None,
        metadata=_opt("ERA block columns (default: see docs/identification.md).", type=int),
    )
    refine: str = field(
        default="none",
        metadata=_opt(
            "Refine the OKID/ERA model by output error (oe: least squares of the simulated "
            "output, one input and one output; see docs/identification.md), or not (none).",
            choices=("none", "oe"),
        ),
    )

    def to_dict(self) -> dict[str, Any]:
        return {f.name: getattr(self, f.name) for f in fields(self)}


@dataclass(frozen=True)
class UncertaintySettings:
    """Settings of the parametric-uncertainty stages (``None`` = the documented default).

    Every field's meaning is its help text (``field_help(UncertaintySettings, name)``);
    ``docs/uncertainty.md`` and ``docs/calibration.md`` say how the defaults were chosen.
    ``ranges`` holds ``(lo_hz, hi_hz)`` pairs; None chooses them around the modes.
    ``jobs`` is how to run, not what: it never changes a result.
    """

    ranges: tuple[tuple[float, float], ...] | None = field(
        default=None,
        metadata=_opt(
            "Frequency ranges in Hz for the parametric uncertainty, e.g. 0.6:1.0,4.2:4.5.",
            metavar="LO:HI,...",
            text=True,
        ),
    )
    bound: float | None = field(
        default=None,
        metadata=_opt(
            "Constant nonparametric bound |Delta G| (default: the --bound-coverage quantile "
            "of |g_e| outside the ranges); also the level unless --level is given.",
            type=float,
        ),
    )
    level: float | None = field(
        default=None,
        metadata=_opt(
            "Level |g_e| must exceed at a chosen point (default: --bound if given, else "
            "5 x median |g_e|).",
            type=float,
        ),
    )
    weighting: str = field(
        default=DEFAULT_WEIGHTING,
        metadata=_opt(
            "Weighting of the least-squares realisation (see docs/coverage.md).",
            choices=("levy", "sk"),
        ),
    )
    estimator: str = field(
        default="dft",
        metadata=_opt(
            "Model-error spectrum: the paper's DFT ratio, or Welch-averaged H1.",
            choices=("dft", "h1"),
        ),
    )
    segment_length: int | None = field(
        default=None, metadata=_opt("Welch segment for --estimator h1.", type=int)
    )
    input_floor: float = field(
        default=DEFAULT_INPUT_FLOOR,
        metadata=_opt(
            "Input-DFT level (relative to its RMS) below which a frequency is flagged.",
            type=float,
        ),
    )
    auto_halfwidths: float = field(
        default=20.0,
        metadata=_opt(
            "Largest half-width of an automatic range, in half-power half-widths of its mode.",
            hidden=True,
        ),
    )
    auto_gap: int = field(
        default=2,
        metadata=_opt("Points below the level an automatic range may step over.", hidden=True),
    )
    bound_kind: str = field(
        default="constant",
        metadata=_opt(
            "Nonparametric bound: a constant |Delta G|, or a fitted weight W(z).",
            choices=("constant", "weight"),
        ),
    )
    bound_coverage: float = field(
        default=0.95,
        metadata=_opt(
            "Share of the frequencies outside the ranges a chosen bound must cover.", type=float
        ),
    )
    weight_order: int = field(
        default=2, metadata=_opt("Order of the fitted weight (with --bound-kind weight).", type=int)
    )
    bootstrap: int = field(
        default=DEFAULT_BOOTSTRAP,
        metadata=_opt("Bootstrap redraws B for the calibrated family (0 leaves it out).", type=int),
    )
    bootstrap_seed: int = field(
        default=0, metadata=_opt("Seed of the bootstrap redraws.", type=int)
    )
    resampling: str = field(
        default="phase",
        metadata=_opt(
            "Bootstrap redraws of the output error: phase-randomised or moving blocks.",
            choices=("phase", "block"),
        ),
    )
    block_length: int | None = field(
        default=None,
        metadata=_opt("Block length of --resampling block (default 4 N^(1/3)).", type=int),
    )
    residual_correction: str = field(
        default="leverage",
        metadata=_opt(
            "Before the output error is resampled, put back the noise power the model's fit "
            "absorbed: of B, D and the initial state (linear), and of the poles too "
            "(leverage); see docs/calibration.md.",
            choices=("none", "linear", "leverage"),
        ),
    )
    coverage_level: float = field(
        default=0.95,
        metadata=_opt("Joint coverage the calibrated family is sized for, in (0, 1).", type=float),
    )
    bias_rule: str = field(
        default="rms",
        metadata=_opt(
            "How the calibrated box treats the bootstrap's bias estimate: widths from the "
            "RMS deviation (rms), centre bias-corrected (correct), or widths plus the bias "
            "(widen); see docs/calibration.md.",
            choices=("rms", "correct", "widen"),
        ),
    )
    calibration: str = field(
        default=DEFAULT_CALIBRATION,
        metadata=_opt(
            "Width rule of the calibrated family: double bootstrap or leave-one-out.",
            choices=("double", "loo"),
        ),
    )
    inner_bootstrap: int = field(
        default=20, metadata=_opt("Double bootstrap: redraws of each of those.", type=int)
    )
    calibration_draws: int = field(
        default=40,
        metadata=_opt("Double bootstrap: how many redraws get a second level.", type=int),
    )
    jobs: int | None = field(
        default=None,
        metadata=_opt("Worker processes (default: the machine's cores).", hidden=True),
    )

    def __post_init__(self) -> None:
        for f in fields(self):
            choices = f.metadata["cli"].get("choices")
            if choices and getattr(self, f.name) not in choices:
                raise InputError(
                    f"unknown {f.name.replace('_', ' ')} '{getattr(self, f.name)}': use one of "
                    f"{', '.join(choices)}"
                )
        for flag, value in (("--bound", self.bound), ("--level", self.level)):
            if value is not None and not (value > 0 and value < float("inf")):
                raise InputError(f"{flag} {value!r} must be a positive number")
        if not (0.0 < self.coverage_level < 1.0):
            raise InputError(
                f"--coverage-level {self.coverage_level!r} must be strictly between 0 and 1 "
                "(e.g. 0.95)"
            )
        counts = (
            ("--bootstrap", self.bootstrap, 0, MAX_DRAWS),
            ("--bootstrap-seed", self.bootstrap_seed, 0, None),
            ("--inner-bootstrap", self.inner_bootstrap, 0, MAX_DRAWS),
            ("--calibration-draws", self.calibration_draws, 0, MAX_DRAWS),
            ("--block-length", self.block_length, 1, None),
            ("--segment-length", self.segment_length, 2, None),
            ("--weight-order", self.weight_order, 0, 20),
            ("auto_gap", self.auto_gap, 0, None),
            ("jobs", self.jobs, 1, 1024),
        )
        for flag, value, lo, hi in counts:
            if value is None:
                continue
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
                raise InputError(f"{flag} {value!r} must be an integer")
            if value < lo:
                extra = " (0 leaves it out)" if flag == "--bootstrap" else ""
                raise InputError(f"{flag} {value} must be >= {lo}{extra}")
            if hi is not None and value > hi:
                raise InputError(f"{flag} {value} is above the limit of {hi}: give at most {hi}")
        if 0 < self.bootstrap < MIN_DRAWS:
            raise InputError(
                f"{self.bootstrap} bootstrap redraws are too few to estimate a spread: use at "
                f"least {MIN_DRAWS} (--bootstrap B)"
            )
        if self.bootstrap and self.calibration == "double":
            if self.inner_bootstrap < 2:
                raise InputError(
                    f"--inner-bootstrap {self.inner_bootstrap} must be at least 2: the double "
                    "bootstrap redraws each calibration draw several times (default 20)"
                )
            total = self.bootstrap + min(self.calibration_draws, self.bootstrap) * (
                self.inner_bootstrap
            )
            if total > MAX_IDENTIFICATIONS:
                raise InputError(
                    f"the bootstrap would identify {total} records, above the limit of "
                    f"{MAX_IDENTIFICATIONS}: lower --bootstrap, --calibration-draws or "
                    "--inner-bootstrap"
                )
        for flag, x in (
            ("--input-floor", self.input_floor),
            ("--bound-coverage", self.bound_coverage),
            ("auto_halfwidths", self.auto_halfwidths),
        ):
            if isinstance(x, bool) or not isinstance(x, (int, float)) or not (0 <= x < np.inf):
                raise InputError(f"{flag} {x!r} must be a finite number >= 0")
        if not 0 < self.bound_coverage <= 1:
            raise InputError(f"--bound-coverage {self.bound_coverage!r} must be in (0, 1]")

    def to_dict(self) -> dict[str, Any]:
        """The ``settings`` of ``result.json`` (``jobs`` is how to run, not what: left out)."""
        out: dict[str, Any] = {}
        for f in fields(self):
            if f.name == "jobs":
                continue
            value = getattr(self, f.name)
            if f.name == "ranges":
                out["ranges"] = None if value is None else [list(r) for r in value]
                out["auto_ranges"] = value is None
            else:
                out[f.name] = value
        return out


@dataclass(frozen=True)
class BenchmarkSettings:
    """The built-in Mini-Mast record of ``demo minimast`` (``minimast.generate``)."""

    seed: int = field(default=0, metadata=_opt("Seed of the data.", type=int))
    samples: int = field(default=2000, metadata=_opt("Samples N.", type=int))
    process_noise: float | None = field(
        default=None,
        metadata=_opt("Std of the process noise on each state (default 1e-5).", type=float),
    )
    measurement_noise: float | None = field(
        default=None,
        metadata=_opt("Std of the output measurement noise (default 1e-8).", type=float),
    )


@dataclass(frozen=True)
class CliField:
    """How one settings field appears on the command line (see :func:`cli_fields`)."""

    name: str  # the field
    param: str  # click's parameter name
    flag: str | None  # None for an argument
    help: str
    default: Any
    type: Any  # int, float, str, or a tuple of choices
    multiple: bool = False
    metavar: str | None = None
    show_default: bool = False


def cli_fields(settings: type, skip: tuple[str, ...] = ()) -> Iterator[CliField]:
    """The command-line options of a settings class, in field order.

    A field whose default is ``None`` shows no default (its help says how it is resolved);
    any other default is shown.  Fields marked hidden (run internals) have no option.

    Examples
    --------
    >>> [f.flag for f in cli_fields(IdentifySettings)][:2]
    ['--order', '--num-degree']
    >>> next(f for f in cli_fields(UncertaintySettings) if f.name == "weighting").default
    'sk'
    """
    for f in fields(settings):
        cli = f.metadata.get("cli", {})
        if f.name in skip or cli.get("hidden"):
            continue
        default = None if f.default is MISSING else f.default
        if cli.get("multiple"):
            default = ()
        kind: Any = cli.get("choices") or cli.get("type") or str
        yield CliField(
            name=f.name,
            param=cli.get("param", f.name),
            flag=None if cli.get("argument") else cli.get("flag", "--" + f.name.replace("_", "-")),
            help=f.metadata["help"],
            default=default,
            type=kind,
            multiple=bool(cli.get("multiple")),
            metavar=cli.get("metavar"),
            show_default=default not in (None, ()) and f.default is not MISSING,
        )


def field_help(settings: type, name: str) -> str:
    """The help text of one field.

    Examples
    --------
    >>> field_help(IdentifySettings, "order")[:16]
    'Model order m (i'
    """
    for f in fields(settings):
        if f.name == name:
            return str(f.metadata["help"])
    raise KeyError(name)
