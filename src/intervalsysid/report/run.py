"""All figures of a run, written into its output folder."""

from __future__ import annotations

import multiprocessing as mp
import os
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .._workers import init_worker
from .figures import cluster_figure, envelope_figure, error_figure, noise_figure, save_figure

if TYPE_CHECKING:
    from ..pipeline import QuantifyResult

__all__ = ["write_run_figures"]


def write_run_figures(
    folder: str | Path,
    result: QuantifyResult,
    benchmark: dict[str, Any] | None = None,
    progress: Callable[[str], None] | None = None,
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
        Called with each figure's name before it is drawn.
    """
    folder = Path(folder)
    bench = benchmark or {}
    jobs: list[tuple[str, Callable[[], Any]]] = [
        ("error", lambda: error_figure(result, bench.get("actual_response")))
    ]
    if "noise" in bench:
        jobs.append(("noise", lambda: noise_figure(result.spectrum.frequency_hz, *bench["noise"])))
    for name in result.analysis:
        if name.startswith("discrete"):
            jobs.append((f"envelope_{name}", lambda n=name: envelope_figure(result, n)))
    # Fig. 8 is drawn for structure 2 (as in the paper, z and s) and the calibrated families;
    # the structure-1 clusters are in the record and the report's tables.
    for name in result.analysis:
        if name.endswith(("structure2", "calibrated")):
            jobs.append((f"clusters_{name}", lambda n=name: cluster_figure(result, n)))
    out = {name: folder / f"{name}.png" for name, _ in jobs}
    workers = min(os.cpu_count() or 1, len(jobs), 4)
    if workers > 1 and "fork" in mp.get_all_start_methods():
        # Drawing is most of the time of a run: spread it over the cores.  Forked workers
        # see the jobs (closures over the result) without pickling them.
        global _JOBS
        _JOBS = [(name, make, folder) for name, make in jobs]
        pool = ProcessPoolExecutor(
            workers,
            mp_context=mp.get_context("fork"),
            initializer=init_worker,
            initargs=(os.getpid(),),
        )
        try:
            for name in pool.map(_draw, range(len(jobs))):
                if progress is not None:
                    progress(name)
        except BaseException:
            # Ctrl-C or a failure: drop the queued figures, let the running ones end.
            pool.shutdown(wait=True, cancel_futures=True)
            raise
        finally:
            _JOBS = []
        pool.shutdown(wait=True)
        return out
    for name, make in jobs:
        if progress is not None:
            progress(name)
        save_figure(make(), folder / name)
    return out


_JOBS: list[tuple[str, Callable[[], Any], Path]] = []


def _draw(index: int) -> str:
    name, make, folder = _JOBS[index]
    save_figure(make(), folder / name)
    return name
