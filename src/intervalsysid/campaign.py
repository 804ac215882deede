"""Campaigns: many independent tasks (records, seeds), stored one by one, resumable, mergeable.

A campaign is a mapping ``key -> arguments`` and a top-level function; each task's outcome
goes into a :class:`TaskStore` as soon as it arrives, one JSON file per task written
atomically (a temporary file renamed into place), so that:

- a campaign killed at any moment (Ctrl-C, SIGKILL, a lost machine) loses only the tasks
  that were running, and :func:`run_campaign` with ``resume=True`` (the default) computes
  only the tasks it does not find finished;
- shards run on different machines (disjoint or overlapping sets of keys) merge by
  copying their task files into one store (:meth:`TaskStore.merge`; a key present in both
  must hold the same result);
- a summary depends only on the set of tasks stored: :meth:`TaskStore.results` reads them
  in key order, whatever the number of workers or the order in which they finished.

A task that raises is stored as failed, with its error, and does not stop the campaign; it
is run again by a resumed campaign only with ``retry_failed=True``.  Where the tasks run is
any :class:`concurrent.futures.Executor`: none (in this process), a process pool, or a Dask
cluster's (:func:`dask_executor`: a ``LocalCluster`` of one process per core, or an
existing scheduler), whose workers a killed worker's tasks are retried on.
"""

from __future__ import annotations

import json
import os
import re
import time
import traceback
from collections.abc import Callable, Iterator, Mapping
from concurrent.futures import Executor, Future, as_completed
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .errors import InputError
from .outputs import dumps_json, write_text_atomic

__all__ = [
    "STUDY_BENCHMARKS",
    "STUDY_FAMILIES",
    "STUDY_LEVELS",
    "CampaignReport",
    "DaskExecutor",
    "TaskStore",
    "dask_executor",
    "merge_stores",
    "minimast_seed",
    "modal_seed",
    "run_campaign",
    "study_summary",
    "study_tasks",
    "task_key",
]

_KEY = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.=+-]{0,199}$")


def task_key(*parts: Any) -> str:
    """A file-safe task key from its parts: ``task_key("seed", 7)`` -> ``"seed-0000007"``.

    Integers are zero-padded so that the key order is the numeric order.

    Examples
    --------
    >>> task_key("seed", 7), task_key("noise", 3.0, "seed", 12)
    ('seed-0000007', 'noise-3.0-seed-0000012')
    """
    text = "-".join(f"{p:07d}" if isinstance(p, int) else str(p) for p in parts)
    if not _KEY.match(text):
        raise InputError(f"task key {text!r} is not file-safe: use letters, digits, '-_.=+'")
    return text


@dataclass(frozen=True)
class CampaignReport:
    """What :func:`run_campaign` did: tasks found finished, computed, failed, and the time."""

    found: int
    computed: int
    failed: int
    seconds: float

    def summary(self) -> str:
        """One line."""
        return (
            f"{self.computed} task(s) computed ({self.failed} failed), {self.found} found "
            f"finished, in {self.seconds:.1f} s"
        )


class TaskStore:
    """One folder, one JSON file per task: ``tasks/KEY.json`` (see the module docstring).

    Examples
    --------
    >>> import tempfile
    >>> store = TaskStore(tempfile.mkdtemp())
    >>> store.put("a", {"status": "ok", "result": 1})
    >>> store.keys(), store.results()
    (['a'], {'a': 1})
    """

    def __init__(self, folder: str | os.PathLike[str], what: str = "campaign") -> None:
        self.folder = Path(folder)
        self.tasks = self.folder / "tasks"
        if self.folder.exists() and not self.folder.is_dir():
            raise InputError(f"store '{self.folder}' is a file: give a folder for the campaign")
        self.refuse_foreign(self.folder, what)
        self.tasks.mkdir(parents=True, exist_ok=True)

    @staticmethod
    def refuse_foreign(folder: str | os.PathLike[str], what: str = "campaign") -> None:
        """Refuse ``folder`` if it holds files but no store: a campaign writes only into a
        new or empty folder or its own store, never among files it did not write.

        Examples
        --------
        >>> import tempfile
        >>> d = Path(tempfile.mkdtemp())
        >>> _ = (d / "notes.txt").write_text("mine")
        >>> TaskStore.refuse_foreign(d, "study")
        Traceback (most recent call last):
        ...
        intervalsysid.errors.InputError: --out '...' holds files that are not a study's: ...
        """
        p = Path(folder)
        if p.is_dir() and not (p / "tasks").is_dir() and any(p.iterdir()):
            raise InputError(
                f"--out '{p}' holds files that are not a {what}'s: give a new folder, or the "
                f"folder of an earlier {what} to resume it"
            )

    def _path(self, key: str) -> Path:
        if not _KEY.match(key):
            raise InputError(f"task key {key!r} is not file-safe: use letters, digits, '-_.=+'")
        return self.tasks / f"{key}.json"

    def put(self, key: str, record: Mapping[str, Any]) -> None:
        """Store a task's record atomically (a complete file or none, never half of one)."""
        write_text_atomic(self._path(key), dumps_json({"key": key, **record}) + "\n")

    def discard(self, key: str) -> None:
        """Remove a task's record (one this store wrote), so that the task runs again."""
        self._path(key).unlink(missing_ok=True)

    def get(self, key: str) -> dict[str, Any] | None:
        """A task's record, or None if it is not stored."""
        p = self._path(key)
        if not p.exists():
            return None
        return json.loads(p.read_text(encoding="utf-8"))  # type: ignore[no-any-return]

    def records(self) -> Iterator[dict[str, Any]]:
        """Every stored record, in key order."""
        for p in sorted(self.tasks.glob("*.json")):
            yield json.loads(p.read_text(encoding="utf-8"))

    def keys(self, status: str | None = None) -> list[str]:
        """The stored keys (with ``status`` ``"ok"`` or ``"failed"`` only, if given)."""
        return [r["key"] for r in self.records() if status is None or r["status"] == status]

    def results(self) -> dict[str, Any]:
        """``key -> result`` of the tasks that succeeded, in key order."""
        return {r["key"]: r["result"] for r in self.records() if r["status"] == "ok"}

    def failures(self) -> dict[str, str]:
        """``key -> error`` of the tasks that failed."""
        return {r["key"]: r["error"] for r in self.records() if r["status"] == "failed"}

    def merge(self, other: TaskStore | str | os.PathLike[str]) -> int:
        """Copy ``other``'s tasks into this store; returns how many were new.

        A key in both stores must hold the same outcome (the same task run twice); a
        successful outcome replaces a failed one.
        """
        src = other if isinstance(other, TaskStore) else TaskStore(other)
        new = 0
        for rec in src.records():
            mine = self.get(rec["key"])
            if mine is None or (mine["status"] == "failed" and rec["status"] == "ok"):
                self.put(rec["key"], {k: v for k, v in rec.items() if k != "key"})
                new += 1
            elif rec["status"] == "ok" and mine["status"] == "ok":
                if mine["result"] != rec["result"]:
                    raise InputError(
                        f"task {rec['key']!r} has different results in '{src.folder}' and "
                        f"'{self.folder}': the shards ran different settings; merge stores "
                        "of one campaign"
                    )
        return new


def merge_stores(
    shards: list[str | os.PathLike[str]], out: str | os.PathLike[str]
) -> tuple[TaskStore, list[tuple[int, int]]]:
    """Merge campaign shards into the store at ``out`` (:meth:`TaskStore.merge`), a
    batch's run folders along: the store, and per shard the tasks and run folders added.

    Every shard must be a store and ``out`` new, empty or a store (checked before anything
    is written).  A shard's run folder (``runs/KEY``) whose task the merged store holds and
    whose folder it lacks is copied whole under a temporary name and renamed into place:
    never over another folder, never half.  ``out`` itself among the shards is skipped.

    Examples
    --------
    >>> import tempfile
    >>> a, b = TaskStore(tempfile.mkdtemp()), TaskStore(tempfile.mkdtemp())
    >>> a.put("x", {"status": "ok", "result": 1}); b.put("y", {"status": "ok", "result": 2})
    >>> store, added = merge_stores([a.folder, b.folder], tempfile.mkdtemp())
    >>> store.results(), added
    ({'x': 1, 'y': 2}, [(1, 0), (1, 0)])
    """
    import shutil
    import tempfile

    folders = [Path(s) for s in shards]
    for shard in folders:
        if not (shard / "tasks").is_dir():
            raise InputError(
                f"'{shard}' is not a campaign's store (no tasks/ folder): give the --out "
                "folders of study or batch runs"
            )
    store = TaskStore(out)
    added = []
    for shard in folders:
        if shard.resolve() == store.folder.resolve():
            added.append((0, 0))
            continue
        new, copied = store.merge(shard), 0
        runs = shard / "runs"
        for run in sorted(runs.iterdir()) if runs.is_dir() else ():
            target = store.folder / "runs" / run.name
            if run.is_dir() and not target.exists() and store.get(run.name) is not None:
                target.parent.mkdir(exist_ok=True)
                tmp = Path(tempfile.mkdtemp(prefix=f".{run.name}.", dir=target.parent))
                try:
                    shutil.copytree(run, tmp, dirs_exist_ok=True)
                    tmp.rename(target)
                except BaseException:
                    shutil.rmtree(tmp, ignore_errors=True)  # our own copy, half made
                    raise
                copied += 1
        added.append((new, copied))
    return store, added


def _run_one(fn: Callable[..., Any], args: tuple[Any, ...]) -> tuple[str, Any, float]:
    """Run one task where the executor puts it: ``("ok", result, s)`` or ``("failed", ...)``."""
    t0 = time.perf_counter()
    try:
        return "ok", fn(*args), time.perf_counter() - t0
    except Exception as exc:  # a task's failure is its record, not the campaign's end
        text = "".join(traceback.format_exception_only(type(exc), exc)).strip()
        return "failed", text, time.perf_counter() - t0


def run_campaign(
    tasks: Mapping[str, tuple[Any, ...]],
    fn: Callable[..., Any],
    store: TaskStore,
    executor: Executor | None = None,
    resume: bool = True,
    retry_failed: bool = False,
    progress: Callable[[int, int], None] | None = None,
) -> CampaignReport:
    """Run ``fn(*args)`` for each ``key -> args`` not yet in ``store``, storing each outcome.

    Parameters
    ----------
    tasks : mapping
        ``key -> args`` (keys file-safe, e.g. from :func:`task_key`).
    fn : callable
        A top-level function (it travels to the workers); its result must be JSON-ready.
    store : TaskStore
    executor : concurrent.futures.Executor, optional
        Where the tasks run (default: here, one after the other).
    resume : bool
        Skip the tasks the store holds (False: compute and replace them all).
    retry_failed : bool
        With ``resume``, run the tasks stored as failed again.
    progress : callable, optional
        ``progress(done, total)`` after each task.

    Returns
    -------
    CampaignReport

    Examples
    --------
    >>> import tempfile
    >>> store = TaskStore(tempfile.mkdtemp())
    >>> run_campaign({task_key("x", k): (k,) for k in range(3)}, abs, store).computed
    3
    >>> run_campaign({task_key("x", k): (k,) for k in range(4)}, abs, store).summary()
    '1 task(s) computed (0 failed), 3 found finished, in 0.0 s'
    """
    t0 = time.perf_counter()
    done_keys = set(store.keys("ok")) | (set() if retry_failed else set(store.keys("failed")))
    todo = {k: a for k, a in tasks.items() if not (resume and k in done_keys)}
    found = len(tasks) - len(todo)
    failed = 0
    count = 0

    def record(key: str, outcome: tuple[str, Any, float]) -> None:
        nonlocal failed, count
        status, value, seconds = outcome
        entry: dict[str, Any] = {"status": status, "seconds": round(seconds, 6)}
        entry["result" if status == "ok" else "error"] = value
        store.put(key, entry)
        failed += status == "failed"
        count += 1
        if progress is not None:
            progress(found + count, len(tasks))

    if executor is None:
        for key, args in todo.items():
            record(key, _run_one(fn, tuple(args)))
    else:
        futures: dict[Future[Any], str] = {
            executor.submit(_run_one, fn, tuple(args)): key for key, args in todo.items()
        }
        try:
            for fut in as_completed(futures):
                record(futures[fut], fut.result())
        except BaseException:
            for fut in futures:
                fut.cancel()
            raise
    return CampaignReport(found, count, failed, time.perf_counter() - t0)


class DaskExecutor(Executor):
    """A Dask client's :class:`~concurrent.futures.Executor` (tasks impure, retried
    ``retries`` times), which can also place a value on every worker once (:meth:`share`).

    ``client`` is the :class:`distributed.Client` (its ``scheduler.address``, ``run``).
    """

    def __init__(self, client: Any, retries: int = 2) -> None:
        self.client = client
        self._executor = client.get_executor(retries=retries, pure=False)

    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> Future[Any]:
        """Run ``fn(*args, **kwargs)`` on a worker (a shared value given as its future)."""
        return self._executor.submit(fn, *args, **kwargs)  # type: ignore[no-any-return]

    def share(self, value: Any) -> Any:
        """``value`` on every worker, once: a future that a task's arguments may hold."""
        return self.client.scatter(value, broadcast=True, hash=False)

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        self._executor.shutdown(wait=wait)


@contextmanager
def dask_executor(
    workers: int | None = None, scheduler: str | None = None, retries: int = 2
) -> Iterator[Executor]:
    """A Dask cluster's executor: an existing ``scheduler`` (an address) or a ``LocalCluster``
    of ``workers`` processes (default: the cores), one thread each.

    A task whose worker dies is rescheduled on another by the scheduler (up to its allowed
    failures, 3 by default); ``retries`` are Dask's retries of a task that raised outside
    the task function (a task's own error is its record, :func:`run_campaign`).  Needs
    ``dask[distributed]`` (``pip install 'intervalsysid[cluster]'``).

    Examples
    --------
    >>> with dask_executor(workers=1) as ex:
    ...     ex.submit(abs, -2).result()
    2
    """
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise InputError(
            "campaigns on a cluster need dask.distributed, which is not installed: "
            "pip install 'dask[distributed]'"
        ) from None
    from .parallel import JOBS_ENV, default_jobs

    if scheduler:
        try:
            client = Client(scheduler, set_as_default=False, timeout=20)
        except (OSError, TimeoutError, ValueError) as exc:
            raise InputError(
                f"cannot reach the Dask scheduler at '{scheduler}' ({' '.join(str(exc).split())}): "
                "check the address (tcp://HOST:PORT) and that the scheduler runs"
            ) from None
        cluster = None
    else:
        n = int(workers or default_jobs())
        cluster = LocalCluster(
            n_workers=n,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            # Its HTTP server (metrics, health) on a free port, not 8787: two campaigns on
            # one machine (or a test runner beside a study) must not collide or warn.
            scheduler_kwargs={"dashboard_address": ":0"},
            # One BLAS thread and one process per task: the cluster is the parallelism.
            env={"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", JOBS_ENV: "1"},
        )
        client = Client(cluster, set_as_default=False)
    try:
        yield DaskExecutor(client, retries)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


# ---------------------------------------------------------------------------- the Mini-Mast study
def _double_settings(calibration_draws: int | None, inner: int | None) -> dict[str, int]:
    """The double bootstrap's sizes a study asked for (None: ``run``'s defaults)."""
    out = {}
    if calibration_draws is not None:
        out["calibration_draws"] = int(calibration_draws)
    if inner is not None:
        out["inner_bootstrap"] = int(inner)
    return out


def minimast_seed(
    seed: int,
    bootstrap: int = 100,
    noise_scale: float = 1.0,
    calibration: str = "double",
    correction: str = "leverage",
    calibration_draws: int | None = None,
    inner: int | None = None,
    samples: int | None = None,
) -> dict[str, Any]:
    """One task of the Mini-Mast coverage study: the demo on ``seed`` against the truth.

    The record has ``samples`` samples (default the demo's 2000); ``noise_scale``
    multiplies both noise levels of the benchmark (``docs/minimast.md``); ``bootstrap`` is
    the calibrated families' (0: the paper's four families only), sized by ``calibration``
    (``"double"`` or ``"loo"``; the double bootstrap's ``calibration_draws`` redraws each
    redrawn ``inner`` times, default ``run``'s) from redraws restored by ``correction``
    (``UncertaintySettings.residual_correction``).  Returns per family whether the actual
    model's parameters lie in it, the largest pole error of the nominal model, and per
    calibrated family what its calibration curve needs (``curves``: the actual parameters'
    box ratio and the rule's ratios,
    :mod:`intervalsysid.families.calibration_curve`).

    Examples
    --------
    >>> out = minimast_seed(0, bootstrap=0)
    >>> out["inside"]["discrete_structure2"], sorted(out["inside"])[0], out["curves"]
    (True, 'continuous_structure1', {})
    """
    from .examples import minimast
    from .examples.demo import minimast_demo, paper_bound
    from .families.calibration_curve import box_ratio, calibration_ratios
    from .families.continuous import continuous_parameters
    from .settings import BenchmarkSettings, UncertaintySettings

    bench = BenchmarkSettings(
        seed=int(seed),
        samples=int(samples or BenchmarkSettings().samples),
        process_noise=minimast.PROCESS_NOISE_STD * noise_scale,
        measurement_noise=minimast.MEASUREMENT_NOISE_STD * noise_scale,
    )
    # One process per task: the campaign spreads the tasks over the cores (and a Dask
    # worker, a daemon process, may not start a pool of its own).
    unc = UncertaintySettings(
        bound=paper_bound(),
        bootstrap=bootstrap,
        calibration=calibration,
        residual_correction=correction,
        jobs=1,
        **_double_settings(calibration_draws, inner),
    )
    run = minimast_demo(bench, unc=unc)
    membership = run.benchmark["membership"]
    curves: dict[str, Any] = {}
    if bootstrap:
        res = run.result
        actual = minimast.actual_system()
        p = actual.parameters
        truths = {
            "discrete_calibrated": p,
            "continuous_calibrated": continuous_parameters(
                p, res.nominal.order, res.nominal.num_degree, actual.dt
            ),
        }
        ratios = calibration_ratios(res)
        for name, truth in truths.items():
            k = res.calibration[name].factor
            curves[name] = {
                "truth_ratio": float(box_ratio(res.families[name], truth, k)),
                "ratios": [float(x) for x in ratios[name]],
            }
    return {
        "seed": int(seed),
        "noise_scale": float(noise_scale),
        "bootstrap": int(bootstrap),
        "calibration": calibration,
        "correction": correction,
        "inside": {name: bool(v["inside"]) for name, v in sorted(membership.items())},
        "max_pole_error": float(max(run.benchmark["pole_error"])),
        "curves": curves,
    }


STUDY_LEVELS = (0.8, 0.9, 0.95, 0.99)
"""The stated levels of the study's calibration curve (docs/calibration.md)."""

STUDY_FAMILIES = (
    "discrete_structure1",
    "discrete_structure2",
    "continuous_structure1",
    "continuous_structure2",
    "discrete_calibrated",
    "continuous_calibrated",
)
"""The families a study measures, in the order its table shows them."""

STUDY_BENCHMARKS = ("minimast", "modal")
"""The built-in benchmarks of ``intervalsysid study``: the paper's Mini-Mast (SISO) and the
modal benchmark (2 shakers, 6 accelerometers; :mod:`intervalsysid.examples.modal`)."""


# ---------------------------------------------------------------------------- the modal study
def modal_seed(
    seed: int,
    bootstrap: int = 100,
    noise_scale: float = 1.0,
    calibration: str = "double",
    correction: str = "leverage",
    calibration_draws: int | None = None,
    inner: int | None = None,
    samples: int | None = None,
    order: int = 10,
) -> dict[str, Any]:
    """One task of the modal-benchmark (2 x 6) coverage study: a record against the truth.

    The record of :func:`intervalsysid.examples.modal.generate` (``samples``, default the
    benchmark's 8192; both noise levels times ``noise_scale``), the interval model of
    ``order`` with the defaults of ``run`` (the H1 spectrum, automatic ranges, SK weighting,
    ``bootstrap`` redraws with the bootstrap seed ``seed``, sized by ``calibration`` as in
    :func:`minimast_seed`; no analysis), and per family:

    - ``inside``: the actual parameter vector (denominator and all 12 numerators, in the
      family's domain) is a member; ``parts``: the denominator and the numerators alone;
    - ``response`` (discrete families): ``share``, the share of (channel, frequency) pairs
      up to 12 Hz where the true response lies in the envelope widened by the channel's
      bound; ``all``, every pair covered; ``width``, the median width of the widened
      envelope relative to ``|G0|`` (None where unbounded);
    - ``poles`` (discrete families but structure 1, whose box holds unstable members):
      every true pole inside the denominator's root clusters;
    - ``curves`` (calibrated families): the actual parameters' box ratio and the rule's
      ratios, for the calibration curve (:func:`matrix_calibration_ratios`).

    Examples
    --------
    >>> out = modal_seed(0, bootstrap=0, samples=2048)
    >>> out["inside"]["discrete_structure2"], sorted(out["response"]), out["curves"]
    (False, ['discrete_structure1', 'discrete_structure2'], {})
    """
    import numpy as np

    from .examples import modal
    from .examples.demo import modal_demo, modal_true_response, modal_truth
    from .families.calibration_curve import matrix_box_ratio, matrix_calibration_ratios
    from .families.matrix import matrix_parameter_membership
    from .interval import family_root_clusters
    from .jsonutil import float_or_none
    from .settings import BenchmarkSettings, IdentifySettings, UncertaintySettings

    bench = BenchmarkSettings(
        seed=int(seed),
        samples=int(samples or modal.SAMPLES),
        process_noise=modal.PROCESS_NOISE_STD * noise_scale,
        measurement_noise=modal.MEASUREMENT_NOISE_STD * noise_scale,
    )
    unc = UncertaintySettings(
        bootstrap=bootstrap,
        bootstrap_seed=int(seed),
        calibration=calibration,
        residual_correction=correction,
        jobs=1,  # one process per task, as minimast_seed
        **_double_settings(calibration_draws, inner),
    )
    run = modal_demo(bench, IdentifySettings(int(order)), unc, analyze=False)
    res = run.result
    p, ps = modal_truth(res)
    true_poles = modal.actual_system().poles
    inside, parts, response, poles, curves = {}, {}, {}, {}, {}
    for name, fam in sorted(res.families.items()):
        den_in, num_in = matrix_parameter_membership(fam, ps if fam.domain == "s" else p)
        inside[name] = bool(den_in and num_in)
        parts[name] = {"denominator": bool(den_in), "numerator": bool(num_in)}
        if fam.domain == "z" and name != "discrete_structure1":
            clusters = family_root_clusters(fam.entry(0, 0))
            poles[name] = bool(np.all(clusters.contains(true_poles, tol=1e-9)))
    truth_response = modal_true_response(res)
    g0 = np.abs(truth_response["g0"])
    for name, (cov, lo, hi) in sorted(truth_response["families"].items()):
        response[name] = {
            "share": float(np.mean(cov)),
            "all": bool(np.all(cov)),
            "width": float_or_none(np.median((hi - lo) / g0)),
        }
    if bootstrap:
        ratios = matrix_calibration_ratios(res)
        for name, truth in (("discrete_calibrated", p), ("continuous_calibrated", ps)):
            k = res.calibration[name]["factor"]
            curves[name] = {
                "truth_ratio": float_or_none(matrix_box_ratio(res.families[name], truth, k)),
                "ratios": [float(x) for x in ratios[name]],
            }
    return {
        "benchmark": "modal",
        "seed": int(seed),
        "noise_scale": float(noise_scale),
        "bootstrap": int(bootstrap),
        "calibration": calibration,
        "correction": correction,
        "samples": bench.samples,
        "order": int(order),
        "n_points": int(res.realizations.n_points),
        "factors": {name: float(c["factor"]) for name, c in sorted(res.calibration.items())},
        "inside": inside,
        "parts": parts,
        "response": response,
        "poles": poles,
        "max_pole_error": float_or_none(run.benchmark["max_pole_error"]),
        "curves": curves,
    }


def study_tasks(
    benchmark: str,
    seeds: range,
    noise_scales: list[float],
    bootstrap: int = 100,
    calibration: str = "double",
    correction: str = "leverage",
    calibration_draws: int | None = None,
    inner: int | None = None,
    samples: int | None = None,
) -> tuple[dict[str, tuple[Any, ...]], Callable[..., dict[str, Any]]]:
    """A study's tasks (``key -> args``) and their function, one task per noise scale and
    seed (:func:`minimast_seed` or :func:`modal_seed`).

    A key names what its task computes: the benchmark (``modal-`` first; none for Mini-Mast,
    as the first studies stored it), the noise scale, the bootstrap, the rule and the
    correction, and the record length and the double bootstrap's sizes only when given, so
    that the stores of earlier studies (defaults) resume.

    Examples
    --------
    >>> tasks, fn = study_tasks("modal", range(2), [1.0], bootstrap=0, samples=2048)
    >>> list(tasks)[0], fn.__name__
    ('modal-noise-1.0-bootstrap-0000000-double-leverage-samples-0002048-seed-0000000', 'modal_seed')
    """
    if benchmark not in STUDY_BENCHMARKS:
        raise InputError(f"no benchmark {benchmark!r}: choose among {', '.join(STUDY_BENCHMARKS)}")
    prefix, fn = ([], minimast_seed) if benchmark == "minimast" else (["modal"], modal_seed)
    sizes = (calibration_draws, inner)
    extra: list[Any] = (
        [] if sizes == (None, None) else ["draws", sizes[0] or 0, "inner", sizes[1] or 0]
    )
    if samples is not None:
        extra += ["samples", samples]
    head = [*prefix, "noise"]
    tail = ["bootstrap", bootstrap, calibration, correction, *extra, "seed"]
    tasks = {
        task_key(*head, x, *tail, s): (s, bootstrap, x, calibration, correction, *sizes, samples)
        for x in noise_scales
        for s in seeds
    }
    return tasks, fn


def _share(values: list[bool]) -> dict[str, Any]:
    """A share of seeds with its Monte Carlo standard error ``sqrt(p (1 - p) / n)``."""
    import numpy as np

    hits = np.asarray(values, dtype=float)
    p = float(hits.mean())
    return {
        "coverage": p,
        "standard_error": float(np.sqrt(p * (1 - p) / hits.size)),
        "seeds": int(hits.size),
    }


def study_summary(
    store: TaskStore,
    keys: set[str] | None = None,
    levels: tuple[float, ...] = STUDY_LEVELS,
    families: tuple[str, ...] | None = None,
) -> dict[str, Any]:
    """The coverage table of a study's store (Mini-Mast or modal benchmark): per noise scale
    and family, the share of seeds whose actual model lies in the family, with its Monte
    Carlo standard error; the median pole error; the failures counted; with the modal
    benchmark's columns (``parts``, ``response``, ``poles``) their shares and medians; with
    calibrated families, their median factor and their calibration curve at ``levels``
    (``calibration_curve``: delivered coverage, its standard error, the rank's promise, the
    median and needed factors); of ``families`` only, in their order, if given.  It depends
    only on the tasks stored (read in key order), or on those of ``keys`` (one study of a
    shared store).

    Examples
    --------
    >>> import tempfile
    >>> store = TaskStore(tempfile.mkdtemp())
    >>> store.put("a", {"status": "ok", "result": {"noise_scale": 1.0,
    ...     "inside": {"f": True}, "max_pole_error": 1e-4}})
    >>> store.put("b", {"status": "failed", "error": "InputError: ..."})
    >>> s = study_summary(store)
    >>> s["settings"]["1.0"]["families"]["f"], s["failed"], s["benchmark"]
    ({'coverage': 1.0, 'standard_error': 0.0, 'seeds': 1}, 1, 'minimast')
    """
    import numpy as np

    from .families.calibration_curve import calibration_curve

    by_scale: dict[str, list[dict[str, Any]]] = {}
    for key, res in store.results().items():
        if keys is None or key in keys:
            by_scale.setdefault(repr(float(res["noise_scale"])), []).append(res)
    failed = [k for k in store.failures() if keys is None or k in keys]
    marks = sorted({r.get("benchmark", "minimast") for rs in by_scale.values() for r in rs})
    out: dict[str, Any] = {
        "benchmark": marks[0] if len(marks) == 1 else marks,
        "settings": {},
        "failed": len(failed),
    }
    for scale, runs in sorted(by_scale.items(), key=lambda kv: float(kv[0])):
        found = sorted({f for r in runs for f in r["inside"]})
        shown = found if families is None else [f for f in families if f in found]
        table: dict[str, dict[str, Any]] = {}
        for fam in shown:
            table[fam] = _share([r["inside"][fam] for r in runs if fam in r["inside"]])
            with_parts = [r["parts"][fam] for r in runs if fam in r.get("parts", {})]
            for part in ("denominator", "numerator") if with_parts else ():
                table[fam][part] = float(np.mean([x[part] for x in with_parts]))
            resp = [r["response"][fam] for r in runs if fam in r.get("response", {})]
            if resp:
                widths = [np.inf if x["width"] is None else x["width"] for x in resp]
                width = float(np.median(widths))
                table[fam]["response_median"] = float(np.median([x["share"] for x in resp]))
                table[fam]["response_all"] = float(np.mean([x["all"] for x in resp]))
                table[fam]["width_median"] = width if np.isfinite(width) else None
            with_poles = [r["poles"][fam] for r in runs if fam in r.get("poles", {})]
            if with_poles:
                table[fam]["poles"] = float(np.mean(with_poles))
            factors = [r["factors"][fam] for r in runs if fam in r.get("factors", {})]
            if factors:
                table[fam]["factor_median"] = float(np.median(factors))
        errors = [r["max_pole_error"] for r in runs if r.get("max_pole_error") is not None]
        out["settings"][scale] = {
            "seeds": len(runs),
            "median_max_pole_error": float(np.median(errors)) if errors else None,
            "families": table,
        }
        curves = {}
        with_curves = sorted({f for r in runs for f in r.get("curves", {})})
        for fam in with_curves if families is None else [f for f in families if f in with_curves]:
            with_curve = [r["curves"][fam] for r in runs if fam in r.get("curves", {})]
            curve = calibration_curve(
                [np.inf if c["truth_ratio"] is None else c["truth_ratio"] for c in with_curve],
                [c["ratios"] for c in with_curve],
                levels,
            )
            curves[fam] = curve.to_dict()
        if curves:
            out["settings"][scale]["calibration_curve"] = curves
    return out
