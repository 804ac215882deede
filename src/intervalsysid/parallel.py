"""Parallel work that is safe everywhere: executors, start methods, workers that die with us.

Work is spread as tasks of plain top-level functions whose state travels as arguments (or,
in a pool made here, through the pool's initializer, once per worker), never through
module globals of the parent: any :class:`concurrent.futures.Executor` can run them (a
process pool, a thread pool, a distributed client's executor), two calls in one process
cannot disturb each other, and the results do not depend on how tasks are spread.

The pools made here (:func:`process_pool`) fork only when the calling process runs a single
thread (forking a multi-threaded process may deadlock, and Python 3.12+ warns about it);
otherwise they use ``forkserver`` where the platform has it, else ``spawn``.  Their workers
ignore Ctrl-C (the parent handles it), take SIGTERM/SIGHUP's default action, run one BLAS
thread each, and on Linux die with their parent (``prctl(PR_SET_PDEATHSIG)``).
"""

from __future__ import annotations

import contextlib
import ctypes
import multiprocessing as mp
import os
import signal
import sys
import threading
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import Executor, Future, ProcessPoolExecutor, as_completed
from typing import Any, TypeVar

__all__ = [
    "JOBS_ENV",
    "chunks",
    "default_jobs",
    "init_worker",
    "process_pool",
    "run_tasks",
    "shared",
    "start_method",
    "stop_pool",
    "worker_state",
]

T = TypeVar("T")

_PR_SET_PDEATHSIG = 1

# Per-worker state installed by a pool's initializer (in the worker process only).
_WORKER_STATE: dict[str, Any] = {}
_LIMITS: list[Any] = []


JOBS_ENV = "INTERVALSYSID_JOBS"
"""An environment variable that sets :func:`default_jobs` (a positive integer): for a
process that is itself one of several workers (a test runner's, a cluster's)."""


def shared(executor: Executor | None, value: T) -> T:
    """``value`` as the tasks of ``executor`` should receive it: placed once on every
    worker of a cluster whose executor can (``executor.share``, a
    :func:`~intervalsysid.campaign.dask_executor`), so that many tasks on a long record do
    not each carry its arrays; else ``value`` itself (it travels with each task).

    Examples
    --------
    >>> shared(None, [1, 2])
    [1, 2]
    """
    put = getattr(executor, "share", None)
    return value if put is None else put(value)  # type: ignore[no-any-return]


def default_jobs() -> int:
    """The cores this process may use (or :data:`JOBS_ENV`, when set to a positive integer).

    Examples
    --------
    >>> default_jobs() >= 1
    True
    """
    text = os.environ.get(JOBS_ENV, "").strip()
    if text.isdigit() and int(text) >= 1:
        return int(text)
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def start_method() -> str:
    """``fork`` when it is safe (one thread, a platform that has it), else ``forkserver`` or
    ``spawn``.

    Examples
    --------
    >>> start_method() in ("fork", "forkserver", "spawn")
    True
    """
    methods = mp.get_all_start_methods()
    if "fork" in methods and threading.active_count() == 1 and sys.platform != "darwin":
        return "fork"
    return "forkserver" if "forkserver" in methods else "spawn"


def init_worker(parent_pid: int | None, state: dict[str, Any] | None = None) -> None:
    """Pool initializer: signals to the parent, die with it, one BLAS thread, ``state``.

    On Linux the kernel sends the worker SIGKILL when its parent dies
    (``prctl(PR_SET_PDEATHSIG)``); a parent that died before the call is caught by comparing
    ``getppid`` with ``parent_pid`` (None under ``forkserver``, whose workers are the
    server's children: the server ends, and so they, when its client ends).

    Examples
    --------
    >>> from concurrent.futures import ProcessPoolExecutor
    >>> import os
    >>> args = (os.getpid(), {"k": 3})
    >>> with ProcessPoolExecutor(1, initializer=init_worker, initargs=args) as pool:
    ...     pool.submit(worker_state, "k").result()
    3
    """
    # Ctrl-C reaches the whole process group: only the main process handles it.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    # A forked worker inherits the parent's handlers (which turn SIGTERM into a clean
    # exit of the command): a worker just ends.
    for name in ("SIGTERM", "SIGHUP"):
        if hasattr(signal, name):
            signal.signal(getattr(signal, name), signal.SIG_DFL)
    if sys.platform.startswith("linux"):
        with contextlib.suppress(OSError, AttributeError):
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
    if parent_pid is not None and os.getppid() != parent_pid:
        os._exit(1)
    from threadpoolctl import threadpool_limits

    _LIMITS.append(threadpool_limits(1))
    _WORKER_STATE.clear()
    if state:
        _WORKER_STATE.update(state)


def worker_state(key: str) -> Any:
    """What this worker's pool initializer installed under ``key``.

    Examples
    --------
    >>> with process_pool(1, {"answer": 42}) as pool:
    ...     pool.submit(worker_state, "answer").result()
    42
    """
    return _WORKER_STATE[key]


def process_pool(workers: int, state: dict[str, Any] | None = None) -> ProcessPoolExecutor:
    """A process pool of ``workers`` workers, each initialised with ``state`` (once).

    Examples
    --------
    >>> with process_pool(1) as pool:
    ...     pool.submit(abs, -3).result()
    3
    """
    method = start_method()
    return ProcessPoolExecutor(
        max_workers=workers,
        mp_context=mp.get_context(method),
        initializer=init_worker,
        initargs=(None if method == "forkserver" else os.getpid(), state),
    )


def stop_pool(pool: Executor) -> None:
    """Stop ``pool`` at once after an interrupt or a failure: queued tasks are dropped and, for
    a process pool, its workers terminated (their work is discarded with the run's
    temporary folder).

    Waiting for the workers instead can hang: a signal that lands while the pool is still
    starting (inside ``submit``) leaves workers that no manager thread will ever stop.

    Examples
    --------
    >>> pool = process_pool(1)
    >>> _ = pool.submit(abs, -1)
    >>> stop_pool(pool)
    """
    procs = list((getattr(pool, "_processes", None) or {}).values())  # gone after shutdown
    pool.shutdown(wait=False, cancel_futures=True)
    for proc in procs:
        with contextlib.suppress(Exception):
            proc.terminate()
    for proc in procs:
        with contextlib.suppress(Exception):
            proc.join(timeout=5)


def run_tasks(
    fn: Callable[..., T],
    tasks: Sequence[tuple[Any, ...]],
    executor: Executor | None = None,
    progress: Callable[[int], None] | None = None,
) -> list[T]:
    """``[fn(*task) for task in tasks]``, on ``executor`` when given, in task order.

    ``progress`` is called with the number of tasks done as they complete.  An interrupt
    or a failure cancels the tasks not yet started.

    Examples
    --------
    >>> from concurrent.futures import ThreadPoolExecutor
    >>> with ThreadPoolExecutor(2) as ex:
    ...     run_tasks(pow, [(2, 3), (3, 2)], ex)
    [8, 9]
    """
    if executor is None:
        out = []
        for k, task in enumerate(tasks):
            out.append(fn(*task))
            if progress is not None:
                progress(k + 1)
        return out
    futures: list[Future[T]] = []
    try:
        futures.extend(executor.submit(fn, *task) for task in tasks)
        for k, _ in enumerate(as_completed(futures)):
            if progress is not None:
                progress(k + 1)
        return [f.result() for f in futures]
    except BaseException:
        for f in futures:
            f.cancel()
        raise


def chunks(n: int, parts: int) -> Iterable[range]:
    """``range(n)`` cut into ``parts`` consecutive pieces of nearly equal size.

    Examples
    --------
    >>> [list(r) for r in chunks(5, 2)]
    [[0, 1, 2], [3, 4]]
    """
    parts = max(1, min(parts, n))
    size, extra = divmod(n, parts)
    start = 0
    for k in range(parts):
        stop = start + size + (k < extra)
        yield range(start, stop)
        start = stop
