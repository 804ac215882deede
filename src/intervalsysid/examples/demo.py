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

__all__ = ["DemoRun", "example_mimo_run", "example_run", "minimast_demo", "paper_bound"]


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
        """What the figures show of the benchmark: the actual response and the noise parts."""
        rec = self.record
        return {
            "actual_response": minimast.actual_system().frequency_response(
                self.result.spectrum.frequency_hz
            ),
            "noise": (rec.noise_free_output, rec.process_noise_output, rec.measurement_noise),
        }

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
