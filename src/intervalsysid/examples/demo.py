"""The paper's Mini-Mast example end to end, with the actual system to compare against.

:func:`minimast_demo` is what ``intervalsysid demo minimast`` computes; write it to a run
folder with :func:`~intervalsysid.run_folder.write_run` (``benchmark=``).
"""

from __future__ import annotations

import functools
from concurrent.futures import Executor
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from ..errors import InputError
from ..settings import BenchmarkSettings, IdentifySettings, UncertaintySettings
from . import minimast

if TYPE_CHECKING:
    from ..pipeline import Progress, StageTimer

from ..results import QuantifyResult

__all__ = [
    "MODAL_MAX_HZ",
    "DemoRun",
    "example_mimo_run",
    "example_run",
    "minimast_demo",
    "modal_benchmark_record",
    "modal_demo",
    "modal_true_response",
    "modal_truth",
    "paper_bound",
]


def paper_bound() -> float:
    """The paper's constant nonparametric bound ``|Delta G| = 5e-8`` (the demo's default).

    Examples
    --------
    >>> paper_bound()
    5e-08
    """
    return float(minimast.paper_tables()["nonparametric_bound_constant"])


@functools.cache
def example_run() -> QuantifyResult:
    """A small analysed run for examples: Mini-Mast seed 0, the paper's bound, no bootstrap.

    Computed once per process (about a second) and shared by the documentation's examples.

    Examples
    --------
    >>> res = example_run()
    >>> res.nominal.order, sorted(res.families)[:2]
    (6, ['continuous_structure1', 'continuous_structure2'])
    """
    from ..pipeline import quantify

    data = minimast.generate(seed=0).data
    return quantify(
        data,
        IdentifySettings(6, num_degree=5),
        UncertaintySettings(bound=paper_bound(), bootstrap=0),
    )


@functools.cache
def example_mimo_run(analyze: bool = False) -> Any:
    """A small multi-channel run for examples: the modal benchmark (2 x 6), seed 0.

    Order 10 (the benchmark's five modes), 4096 samples, the H1 spectrum, no bootstrap;
    computed once per process.

    Examples
    --------
    >>> res = example_mimo_run()
    >>> res.spectrum.shape, res.nominal.order
    ((6, 2), 10)
    """
    from ..multichannel import quantify_multichannel
    from . import modal

    data = modal.generate(seed=0, samples=4096).data
    return quantify_multichannel(
        data, IdentifySettings(10), UncertaintySettings(bootstrap=0), analyze=analyze
    )


@dataclass(frozen=True, repr=False)
class DemoRun:
    """A run on the benchmark, with what only a benchmark has.

    Attributes
    ----------
    result : QuantifyResult
    record : MiniMastData
        The generated record (written to ``data.csv``) and its noise-free parts.
    benchmark : dict
        The ``benchmark`` section of ``result.json``: the actual system, parameter and
        pole errors, the paper's Tables 1-3 for this run, membership of the actual model
        in each family, and the check of the actual response against each envelope.
    settings : BenchmarkSettings
        With the noise levels resolved.
    """

    result: QuantifyResult
    record: Any
    benchmark: dict[str, Any]
    settings: BenchmarkSettings

    @property
    def figure_inputs(self) -> dict[str, Any]:
        """What the figures show of the benchmark: the actual response, the noise parts and
        the calibration curve of the published coverage study (when it has one)."""
        rec = self.record
        out = {
            "actual_response": minimast.actual_system().frequency_response(
                self.result.spectrum.frequency_hz
            ),
            "noise": (rec.noise_free_output, rec.process_noise_output, rec.measurement_noise),
        }
        curve = minimast.calibration_curve_study()
        if curve:
            out["calibration_curve"] = curve
        return out

    def summary(self) -> str:
        inside = ", ".join(
            f"{name}: {'inside' if v['inside'] else 'OUTSIDE'}"
            for name, v in self.benchmark.get("membership", {}).items()
        )
        return f"{self.result.summary()}\nactual model vs families: {inside}"

    def __repr__(self) -> str:
        return f"<DemoRun: seed {self.settings.seed}, {self.result!r}>"


def resolved_benchmark(settings: BenchmarkSettings) -> BenchmarkSettings:
    """``settings`` with the default noise levels filled in, checked."""
    pn = minimast.PROCESS_NOISE_STD if settings.process_noise is None else settings.process_noise
    mn = (
        minimast.MEASUREMENT_NOISE_STD
        if settings.measurement_noise is None
        else settings.measurement_noise
    )
    if settings.samples < 2:
        raise InputError(f"--samples {settings.samples} is too small: the demo needs N >= 2")
    if not (pn >= 0 and mn >= 0):
        raise InputError("noise levels must be >= 0: pass --process-noise/--measurement-noise")
    minimast.check_request(settings.seed, settings.samples)
    return BenchmarkSettings(settings.seed, settings.samples, pn, mn)


def minimast_demo(
    benchmark: BenchmarkSettings | None = None,
    ident: IdentifySettings | None = None,
    unc: UncertaintySettings | None = None,
    timer: StageTimer | None = None,
    progress: Progress | None = None,
    executor: Executor | None = None,
) -> DemoRun:
    """Generate a Mini-Mast record, run the whole method on it, compare with the truth.

    Defaults: seed 0, 2000 samples, the documented noise levels (``docs/minimast.md``),
    order 6 with numerator degree 5, and the paper's bound ``5e-8``.

    Examples
    --------
    >>> demo = minimast_demo(unc=UncertaintySettings(bound=paper_bound(), bootstrap=0))
    >>> demo.benchmark["membership"]["discrete_structure2"]["inside"]
    True
    """
    from ..analysis import true_response_check
    from ..pipeline import StageTimer, quantify
    from ..record import benchmark_record
    from ..resources import check_run_memory

    settings = resolved_benchmark(benchmark or BenchmarkSettings())
    check_run_memory(settings.samples)
    ident = ident or IdentifySettings(6, num_degree=5)
    unc = unc or UncertaintySettings(bound=paper_bound())
    timer = timer or StageTimer()
    with timer.stage("data (Mini-Mast benchmark)"):
        rec = minimast.generate(
            seed=settings.seed,
            samples=settings.samples,
            process_noise_std=settings.process_noise,
            measurement_noise_std=settings.measurement_noise,
        )
    result = quantify(rec.data, ident, unc, timer, progress=progress, executor=executor)
    actual = minimast.actual_system()
    g_actual = actual.frequency_response(result.spectrum.frequency_hz)
    bench = {
        "name": "minimast",
        "seed": settings.seed,
        "process_noise_std": settings.process_noise,
        "measurement_noise_std": settings.measurement_noise,
        **benchmark_record(result.nominal, actual.num, actual.den, actual.poles, result),
        "true_response_check": true_response_check(result, g_actual),
    }
    return DemoRun(result, rec, bench, settings)


def modal_benchmark_record(result: Any, seed: int, noise: tuple[float, float]) -> dict[str, Any]:
    """The ``benchmark`` section of a modal-benchmark run: the truth against every family.

    Per family: the true parameter vector a member (denominator, numerator), and on the
    spectrum's grid up to 12 Hz the share of (channel, frequency) pairs where the true response
    lies in the envelope widened by the channel's bound (when the run was analysed); the
    identified poles' largest error.

    Examples
    --------
    >>> rec = modal_benchmark_record(example_mimo_run(), 0, (0.05, 0.05))
    >>> sorted(rec["membership"])[:2], rec["name"]
    (['continuous_structure1', 'continuous_structure2'], 'modal')
    """
    import numpy as np

    from ..families.matrix import matrix_parameter_membership
    from ..realize.matrix import matrix_parameters
    from . import modal

    actual = modal.actual_system()
    nom = result.nominal
    p, ps = modal_truth(result)
    membership = {}
    for name, fam in result.families.items():
        den_in, num_in = matrix_parameter_membership(fam, ps if fam.domain == "s" else p)
        membership[name] = {"inside": den_in and num_in, "denominator": den_in, "numerator": num_in}
    poles = np.sort_complex(nom.poles)
    true_poles = np.sort_complex(actual.poles)
    out: dict[str, Any] = {
        "name": "modal",
        "seed": int(seed),
        "process_noise_std": float(noise[0]),
        "measurement_noise_std": float(noise[1]),
        "true_parameters": [float(v) for v in matrix_parameters(actual.num, actual.den)],
        "max_pole_error": float(np.max(np.abs(poles - true_poles)))
        if poles.size == true_poles.size
        else None,
        "membership": membership,
    }
    if result.analysis is not None:
        out["true_response_coverage"] = {
            name: float(np.mean(inside))
            for name, (inside, _, _) in modal_true_response(result)["families"].items()
        }
    return out


MODAL_MAX_HZ = 12.0
"""The modal benchmark's band of interest: its highest mode is 8.7 Hz (Nyquist 25 Hz)."""


def modal_truth(result: Any) -> tuple[Any, Any]:
    """The modal benchmark's actual parameters in a run's coordinates: ``(p, p_s)``, the
    stacked discrete vector and its bilinear map (the continuous families' coordinates).

    Examples
    --------
    >>> p, ps = modal_truth(example_mimo_run())
    >>> p.shape, ps.shape
    ((142,), (142,))
    """
    from ..families.matrix import matrix_continuous_parameters
    from . import modal

    nom = result.nominal
    q, r = nom.num.shape[:2]
    p = modal.actual_system().parameters
    ps = matrix_continuous_parameters(p, nom.parameters(), nom.order, nom.num_degree, q * r, nom.dt)
    return p, ps[0]


def modal_true_response(result: Any, max_hz: float = MODAL_MAX_HZ) -> dict[str, Any]:
    """The true response of a modal-benchmark run's channels against its discrete families,
    on the spectrum's grid up to ``max_hz``: ``frequency_hz``, the nominal response ``g0``
    there, and per discrete family (``families``) ``(inside, lo, hi)`` of
    :func:`~intervalsysid.interval.mimo_analysis.response_inside` (the envelope widened by
    the channel's bound).

    Examples
    --------
    >>> out = modal_true_response(example_mimo_run())
    >>> inside, lo, hi = out["families"]["discrete_structure2"]
    >>> inside.shape == out["g0"].shape == (out["frequency_hz"].size, 6, 2)
    True
    """
    from ..interval.mimo_analysis import response_inside
    from . import modal

    spec = result.spectrum
    keep = (spec.frequency_hz > 0) & (spec.frequency_hz <= max_hz)
    f = spec.frequency_hz[keep]
    g_true = modal.actual_system().frequency_response(f)
    families = {
        name: response_inside(fam, f, g_true, result.bound)
        for name, fam in result.families.items()
        if fam.domain == "z"
    }
    return {"frequency_hz": f, "g0": spec.g0[keep], "families": families}


def modal_demo(
    benchmark: BenchmarkSettings | None = None,
    ident: IdentifySettings | None = None,
    unc: UncertaintySettings | None = None,
    timer: StageTimer | None = None,
    progress: Progress | None = None,
    executor: Executor | None = None,
    analyze: bool = True,
) -> DemoRun:
    """The modal benchmark (2 shakers, 6 accelerometers) end to end, compared with the truth.

    Defaults: seed 0, the benchmark's 8192 samples and noise levels (docs/mimo.md), order 10
    (five modes), a bootstrap of 100 redraws sized by leave-one-out.

    Examples
    --------
    >>> run = modal_demo(BenchmarkSettings(samples=2048),
    ...                  unc=UncertaintySettings(bootstrap=0), analyze=False)
    >>> run.result.spectrum.shape, run.benchmark["name"]
    ((6, 2), 'modal')
    """
    from ..multichannel import quantify_multichannel
    from ..pipeline import StageTimer
    from ..resources import check_run_memory
    from . import modal

    bench = benchmark or BenchmarkSettings(samples=modal.SAMPLES)
    pn = modal.PROCESS_NOISE_STD if bench.process_noise is None else bench.process_noise
    mn = modal.MEASUREMENT_NOISE_STD if bench.measurement_noise is None else bench.measurement_noise
    if not (pn >= 0 and mn >= 0):
        raise InputError("noise levels must be >= 0: pass --process-noise/--measurement-noise")
    if bench.seed < 0:
        raise InputError(f"--seed {bench.seed} must be >= 0")
    if not (2 <= bench.samples <= modal.MAX_SAMPLES):
        raise InputError(
            f"--samples {bench.samples} must be between 2 and {modal.MAX_SAMPLES}: the demo "
            "generates the record in memory"
        )
    settings = BenchmarkSettings(bench.seed, bench.samples, pn, mn)
    check_run_memory(settings.samples)
    ident = ident or IdentifySettings(10)
    unc = unc or UncertaintySettings(calibration="loo")
    timer = timer or StageTimer()
    with timer.stage("data (modal benchmark)"):
        rec = modal.generate(
            seed=settings.seed,
            samples=settings.samples,
            process_noise_std=pn,
            measurement_noise_std=mn,
        )
    result = quantify_multichannel(
        rec.data, ident, unc, timer, analyze=analyze, progress=progress, executor=executor
    )
    record = modal_benchmark_record(result, settings.seed, (pn, mn))
    return DemoRun(result, rec, record, settings)
