"""All figures of a run, written into its output folder (in parallel where it helps)."""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import Executor
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..parallel import default_jobs, process_pool, run_tasks, stop_pool, worker_state
from .figures import (
    FORMATS,
    calibration_curve_figure,
    cluster_figure,
    envelope_figure,
    error_figure,
    fit_figure,
    noise_figure,
    save_figure,
)

if TYPE_CHECKING:
    from ..results import QuantifyResult

__all__ = ["figure_jobs", "write_run_figures"]


def figure_jobs(result: QuantifyResult, benchmark: dict[str, Any] | None = None) -> list[str]:
    """The names of a run's figures, in the order they are drawn.

    ``error`` (Figs. 4, 6), ``fit`` (the measured against the simulated output),
    ``noise`` (Fig. 5, with a benchmark), ``envelope_<family>`` for
    the discrete families (Fig. 7), ``clusters_<family>`` for structure 2 and the
    calibrated families (Fig. 8; the structure-1 clusters are in the record and the
    report's tables), ``calibration_curve`` (with a benchmark whose published coverage
    study has one: drawn from its numbers).

    Examples
    --------
    >>> from intervalsysid.examples.demo import example_run
    >>> figure_jobs(example_run())  # doctest: +NORMALIZE_WHITESPACE
    ['error', 'fit', 'envelope_discrete_structure1', 'envelope_discrete_structure2',
     'clusters_discrete_structure2', 'clusters_continuous_structure2']
    """
    names = ["error", "fit"]
    if benchmark and "noise" in benchmark:
        names.append("noise")
    names += [f"envelope_{n}" for n in result.analysis if n.startswith("discrete")]
    names += [f"clusters_{n}" for n in result.analysis if n.endswith(("structure2", "calibrated"))]
    if benchmark and benchmark.get("calibration_curve"):
        names.append("calibration_curve")
    return names


def draw_figure(
    result: QuantifyResult,
    benchmark: dict[str, Any] | None,
    folder: Path,
    name: str,
    formats: tuple[str, ...] = FORMATS,
) -> str:
    """Draw the figure ``name`` of :func:`figure_jobs` into ``folder`` (PNG and SVG)."""
    bench = benchmark or {}
    if name == "error":
        fig = error_figure(result, bench.get("actual_response"))
    elif name == "fit":
        fig = fit_figure(result)
    elif name == "noise":
        fig = noise_figure(result.spectrum.frequency_hz, *bench["noise"])
    elif name.startswith("envelope_"):
        fig = envelope_figure(result, name.removeprefix("envelope_"))
    elif name == "calibration_curve":
        fig = calibration_curve_figure(bench["calibration_curve"])
    else:
        fig = cluster_figure(result, name.removeprefix("clusters_"))
    save_figure(fig, Path(folder) / name, formats)
    return name


def _by_cost(names: list[str]) -> list[str]:
    """``names`` with the figures that take longest to draw first.

    Examples
    --------
    >>> _by_cost(["error", "fit", "clusters_a", "envelope_a"])
    ['envelope_a', 'clusters_a', 'error', 'fit']
    """
    rank = ("envelope_", "clusters_", "error", "noise", "fit")
    return sorted(
        names, key=lambda n: next((i for i, p in enumerate(rank) if n.startswith(p)), len(rank))
    )


def _draw_in_worker(name: str) -> str:
    st = worker_state("figures")
    return draw_figure(st["result"], st["benchmark"], st["folder"], name, st["formats"])


def write_run_figures(
    folder: str | Path,
    result: QuantifyResult,
    benchmark: dict[str, Any] | None = None,
    progress: Callable[[str], None] | None = None,
    jobs: int | None = None,
    executor: Executor | None = None,
    formats: tuple[str, ...] = FORMATS,
) -> dict[str, Path]:
    """Write the Figs. 4-8 analogs (PNG and SVG) into ``folder``; returns name -> PNG path.

    Parameters
    ----------
    folder : path
    result : QuantifyResult
    benchmark : dict, optional
        ``{"actual_response": g on the spectrum's grid, "noise": (noise_free, from_process,
        measurement)}`` for a benchmark with a known actual system.
    progress : callable, optional
        Called with each figure's name once it is drawn.
    jobs : int, optional
        Processes of a pool made for the figures (default: up to 4 of the machine's cores;
        1 draws here).  Drawing is most of the time of a run.
    executor : concurrent.futures.Executor, optional
        Where to draw instead (the result travels with each task).
    formats : tuple of str
        The formats of each figure (default PNG and SVG; ``("png",)`` for PNG alone).  Empty:
        no figure is drawn (``{}``).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from intervalsysid.examples.demo import example_run
    >>> out = write_run_figures(pathlib.Path(tempfile.mkdtemp()), example_run(), jobs=1)
    >>> sorted(out)[:2], out["error"].exists()
    (['clusters_continuous_structure2', 'clusters_discrete_structure2'], True)
    """
    folder = Path(folder)
    names = figure_jobs(result, benchmark) if formats else []
    out = {name: folder / f"{name}.png" for name in names}

    def step(name: str) -> None:
        if progress is not None:
            progress(name)

    if executor is not None:
        tasks = [(result, benchmark, folder, name, formats) for name in names]
        done = run_tasks(draw_figure, tasks, executor)
        for name in done:
            step(name)
        return out
    workers = min(jobs or min(default_jobs(), 4), len(names))
    if workers > 1:
        state = {"result": result, "benchmark": benchmark, "folder": folder, "formats": formats}
        with process_pool(workers, {"figures": state}) as pool:
            try:
                # The slowest first (envelopes, then clusters): the workers end together.
                futures = [pool.submit(_draw_in_worker, name) for name in _by_cost(names)]
                for f in futures:
                    step(f.result())
            except BaseException:
                # Ctrl-C or a failure (even while the pool starts): stop it at once.
                stop_pool(pool)
                raise
        return out
    for name in names:
        draw_figure(result, benchmark, folder, name, formats)
        step(name)
    return out
