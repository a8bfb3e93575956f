"""Running a :class:`~shelfrelay.experiments.grid.Grid`: the local and Dask backends, and the
incremental ``results.csv``.

Both backends cut the grid into chunks of runs of one layout and call the core's
``simulate_many`` once per chunk. The local backend uses threads: ``simulate_many`` releases the
GIL (checked: Python code keeps running while a thread is inside it), so threads run in parallel
without the start-up and pickling cost of processes. Measured on a 2-core machine, the paper's 200
runs (median of 5): 2 threads 0.55 s, a 2-process ``ProcessPoolExecutor`` 0.66 s (the other core
was partly busy, so neither gained much over 1 thread, 0.49 s). The
Dask backend sends the same chunks as tasks to a scheduler. Either way a finished chunk's rows are
appended to ``results.csv`` at once (fsynced, after the rows already there), and the file is
replaced atomically by the grid-ordered one at the end, so an interrupted or killed sweep keeps
every finished row and ``resume`` runs only the missing ones. One process at a time writes into an
output directory (:func:`output_lock`).

The results file's columns are in :mod:`shelfrelay.experiments.columns`, its writing in
:mod:`shelfrelay.experiments.results` (their names re-exported here).
"""


from __future__ import annotations

import math
import os
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ThreadPoolExecutor, wait
from contextlib import contextmanager
from typing import Any

from shelfrelay import _core
from shelfrelay.checks import resolve_fleet, shown
from shelfrelay.exceptions import ParameterError, ShelfrelayError, StrategyError
from shelfrelay.experiments.grid import Grid, LayoutSpec, Run
from shelfrelay.plugins import is_spec
from shelfrelay.result import METRIC_NAMES  # noqa: F401  (re-exported)
from shelfrelay.experiments.columns import (  # noqa: F401  (re-exported: they were defined here)
    ID_COLUMNS,
    METRIC_COLUMNS,
    ORDER_COLUMNS,
    columns_for,
    core_default,
    row_from_result,
)
from shelfrelay.experiments.results import (  # noqa: F401  (re-exported: they were defined here)
    LOCK_NAME,
    ResultsFile,
    atomic_write,
    check_output_dir,
    check_output_file,
    output_lock,
    read_results,
)

__all__ = [
    "BACKENDS",
    "LOCK_NAME",
    "METRIC_COLUMNS",
    "METRIC_NAMES",
    "ORDER_COLUMNS",
    "ResultsFile",
    "atomic_write",
    "check_backend",
    "check_output_dir",
    "check_output_file",
    "columns_for",
    "dask_client",
    "default_jobs",
    "import_distributed",
    "output_lock",
    "row_from_result",
    "run_chunk",
    "run_grid",
]

BACKENDS = ("local", "dask")

ProgressFn = Callable[[int], None]


def default_jobs() -> int:
    """The number of cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


def _jobs_of(runs: Sequence[Run]) -> list[tuple[list[str], int, list[tuple[str, str]]]]:
    return [([r.strategy] * r.robots, r.seed, list(r.params)) for r in runs]


def simulate_jobs(layout: _core.Layout, jobs: list[tuple[list[str], int, list[tuple[str, str]]]],
                  epoch: int | None = None) -> list[str]:
    """Runs jobs (per-robot tags, seed, parameter pairs) on one layout; returns the core's result
    JSON of each, in order. Tags only: one call into the core, the GIL released throughout. A job
    whose fleet has a Python strategy by name (``FILE.py:NAME``) runs as a world that calls it at
    each decision (holding the GIL then); a ``StrategyError`` names the run's seed. ``epoch``
    (``_core.interrupt_epoch()`` when the jobs were handed out): a Ctrl-C after it stops them.
    """
    if not any(is_spec(t) for tags, _, _ in jobs for t in tags):
        return _core.simulate_many(layout, jobs, epoch)
    out: list[str] = []
    for tags, seed, params in jobs:
        if epoch is not None and _core.interrupt_epoch() != epoch:
            raise KeyboardInterrupt("interrupted (Ctrl-C)")
        if not any(is_spec(t) for t in tags):
            out.extend(_core.simulate_many(layout, [(tags, seed, params)], epoch))
            continue
        items, labels = resolve_fleet(list(tags), len(tags))
        w = _core.World(layout, items, seed, params, 0, labels)
        try:
            w.run()
        except StrategyError as e:
            raise StrategyError(f"the run of {', '.join(sorted(set(labels)))} with seed {seed}: {e}") from e.__cause__
        out.append(w.result())
    return out


def run_chunk(spec: LayoutSpec, jobs: list[tuple[list[str], int, list[tuple[str, str]]]]) -> list[str]:
    """Runs a chunk of runs of one layout (the unit of work of every backend; a Dask task).

    Returns the core's result JSON of each job, in order.
    """
    return simulate_jobs(spec.load(), jobs)


def _chunks(
    grid: Grid, runs: Sequence[Run], workers: int, max_size: int = 8
) -> list[tuple[LayoutSpec, list[Run]]]:
    """Cuts runs into chunks of one layout (at most ``max_size`` runs, about 4 per worker or more);
    each chunk takes every k-th run so that slow and fast runs (many robots, few robots) mix and
    the workers finish together."""
    size = max(1, min(max_size, len(runs) // max(1, workers * 4)))
    out: list[tuple[LayoutSpec, list[Run]]] = []
    for spec in grid.layouts:
        mine = [r for r in runs if r.layout == spec.label]
        if not mine:
            continue
        n = math.ceil(len(mine) / size)
        out.extend((spec, mine[k::n]) for k in range(n))
    return out


def _run_local(
    grid: Grid, runs: Sequence[Run], jobs: int, emit: Callable[[list[Run], list[str]], None]
) -> None:
    chunks = _chunks(grid, runs, jobs)
    layouts = {spec.label: spec.load() for spec in grid.layouts}
    pool = ThreadPoolExecutor(max_workers=jobs, thread_name_prefix="shelfrelay")
    pending: dict[Future[list[str]], list[Run]] = {}
    epoch = _core.interrupt_epoch()
    try:
        for spec, chunk in chunks:
            fut = pool.submit(simulate_jobs, layouts[spec.label], _jobs_of(chunk), epoch)
            pending[fut] = chunk
        while pending:
            done, _ = wait(pending, return_when=FIRST_COMPLETED)
            for fut in done:
                emit(pending.pop(fut), fut.result())
    except KeyboardInterrupt:
        # Ctrl-C reached this thread: the runs of the other threads stop at their next block
        # of steps (else the interpreter would wait for them at exit).
        _core.interrupt_all()
        raise
    finally:
        pool.shutdown(wait=not pending, cancel_futures=True)


def import_distributed() -> Any:
    """The ``distributed`` module, imported lazily; a clear error when Dask is not installed."""
    try:
        import distributed
    except ImportError:
        raise ShelfrelayError("the dask backend needs Dask: pip install shelfrelay[dask]") from None
    return distributed


@contextmanager
def dask_client(scheduler: str | None, jobs: int) -> Iterator[Any]:
    """A ``distributed.Client`` on ``scheduler``, or on a fresh ``LocalCluster`` of ``jobs``
    single-threaded workers; closed (with its cluster) on exit."""
    distributed = import_distributed()
    Client, LocalCluster = distributed.Client, distributed.LocalCluster
    if scheduler:
        try:
            client = Client(scheduler, timeout="10s")
        except (OSError, TimeoutError, ValueError) as e:
            raise ParameterError(f"cannot connect to the Dask scheduler {shown(scheduler)}: {e}") from None
        with client:
            yield client
    else:
        with (
            LocalCluster(
                n_workers=jobs, threads_per_worker=1, dashboard_address=None, processes=True
            ) as cluster,
            Client(cluster) as client,
        ):
            yield client


def _run_dask(
    grid: Grid,
    runs: Sequence[Run],
    jobs: int,
    scheduler: str | None,
    emit: Callable[[list[Run], list[str]], None],
) -> None:
    as_completed = import_distributed().as_completed
    with dask_client(scheduler, jobs) as client:
        workers = len(client.scheduler_info().get("workers", {})) or jobs
        chunk_of: dict[Any, list[Run]] = {}
        # Bigger chunks than locally: a task costs a few milliseconds of scheduling.
        for spec, chunk in _chunks(grid, runs, workers, max_size=64):
            chunk_of[client.submit(run_chunk, spec, _jobs_of(chunk), pure=False)] = chunk
        try:
            for fut in as_completed(list(chunk_of)):
                emit(chunk_of[fut], fut.result())
        finally:
            client.cancel(list(chunk_of))


def check_backend(backend: str, jobs: int | None, scheduler: str | None) -> int:
    """Validates the backend options; returns the number of workers (default: every core)."""
    if backend not in BACKENDS:
        raise ParameterError(f"invalid backend {backend!r}; allowed: {', '.join(BACKENDS)}")
    if jobs is None:
        jobs = default_jobs()
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise ParameterError(f"invalid jobs: {jobs!r}; allowed: 1 or more")
    if scheduler and backend != "dask":
        raise ParameterError("a scheduler address needs the dask backend (--backend dask)")
    if scheduler is not None and not isinstance(scheduler, str):
        raise ParameterError(f"invalid scheduler: {scheduler!r}; allowed: an address like tcp://HOST:8786")
    if backend == "dask":
        distributed = import_distributed()
        if scheduler:
            _check_scheduler_address(distributed, scheduler)
    return jobs


def _check_scheduler_address(distributed: Any, scheduler: str) -> None:
    """Refuses an address Dask cannot parse, before anything runs (``notanaddress``: no port)."""
    addressing = distributed.comm.addressing
    try:
        scheme, location = addressing.parse_address(scheduler)
        if scheme in ("tcp", "tls"):
            addressing.parse_host_port(location)
    except (ValueError, TypeError) as e:
        raise ParameterError(
            f"invalid scheduler address {shown(scheduler)}: {e}; allowed: an address like tcp://HOST:8786"
        ) from None


def run_grid(
    grid: Grid,
    *,
    jobs: int | None = None,
    backend: str = "local",
    scheduler: str | None = None,
    results: ResultsFile | None = None,
    progress: ProgressFn | None = None,
    runs: Sequence[Run] | None = None,
) -> list[dict[str, Any]]:
    """Runs every run of ``grid`` (or just ``runs``) and returns their rows in grid order.

    Args:
        grid: the validated grid.
        jobs: parallel workers (threads locally, LocalCluster workers for Dask); default all cores.
        backend: ``"local"`` or ``"dask"``.
        scheduler: a Dask scheduler address (``tcp://HOST:PORT``); without it a LocalCluster.
        results: a :class:`ResultsFile` to append finished rows to; its existing rows are kept and
            their runs are not run again.
        progress: called with the number of runs each time a chunk finishes.
        runs: a subset of the grid's runs (default all).
    """
    jobs = check_backend(backend, jobs, scheduler)
    all_runs = list(grid.runs() if runs is None else runs)
    columns = grid.param_columns
    rows: dict[int, dict[str, Any]] = {}
    if results is not None:
        rows = results.kept_rows(all_runs, columns)
    todo = [r for r in all_runs if r.index not in rows]
    if progress is not None and rows:
        progress(len(rows))

    def emit(chunk: list[Run], texts: list[str]) -> None:
        new = [row_from_result(r, t, columns) for r, t in zip(chunk, texts, strict=True)]
        for row in new:
            rows[row["run"]] = row
        if results is not None:
            results.append(new)
        if progress is not None:
            progress(len(new))

    if todo:
        if backend == "local":
            _run_local(grid, todo, jobs, emit)
        else:
            _run_dask(grid, todo, jobs, scheduler, emit)
    ordered = [rows[r.index] for r in all_runs]
    if results is not None:
        results.finalize(ordered)
    return ordered
