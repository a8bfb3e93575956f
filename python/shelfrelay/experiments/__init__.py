"""Experiments: grids of runs (:mod:`.grid`), run locally or on Dask (:mod:`.runner`), written as
a tidy ``results.csv`` with one row per run (every row records its seed).

:func:`sweep` is the Python entry point; :func:`run_experiment` also writes the table, figures and
report (what ``shelfrelay reproduce`` and ``shelfrelay sweep`` do).

>>> import shelfrelay
>>> rows = shelfrelay.sweep(layouts=["paper-1"], strategies=["cooperative"], robots=[4], seeds=2)
>>> [r["seed"] for r in rows], rows[0]["finished"]
([1, 2], True)
"""

from __future__ import annotations

import os
from collections.abc import Callable, Mapping, Sequence
from contextlib import ExitStack
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from shelfrelay import _core
from shelfrelay.exceptions import ParameterError
from shelfrelay.experiments.grid import (
    DEFAULT_LAYOUTS,
    DEFAULT_ROBOTS,
    DEFAULT_STRATEGIES,
    Grid,
    load_sweep_file,
    make_grid,
)
from shelfrelay.experiments.runner import (
    ResultsFile,
    check_backend,
    check_output_dir,
    columns_for,
    output_lock,
    read_results,
    run_grid,
)
from shelfrelay.checks import require_pandas

__all__ = [
    "Experiment",
    "Grid",
    "load_sweep_file",
    "make_grid",
    "read_results",
    "run_experiment",
    "six_robot_grid",
    "sweep",
]


def sweep(
    layouts: Sequence[str | os.PathLike[str]] | str = DEFAULT_LAYOUTS,
    strategies: Sequence[str] | str = DEFAULT_STRATEGIES,
    robots: Any = DEFAULT_ROBOTS,
    seeds: Any = 10,
    params: Mapping[str, Any] | None = None,
    jobs: int | None = None,
    backend: str = "local",
    scheduler: str | None = None,
    *,
    as_frame: bool = False,
    out: str | os.PathLike[str] | None = None,
    resume: bool = False,
    force: bool = False,
    python_strategies: bool = True,
    flows: Sequence[str] | str | None = None,
) -> Any:
    """Runs every combination of layouts x parameter values x strategies x robots x seeds.

    Args:
        layouts: shipped layout names or map/TOML files.
        strategies: strategy tags (``"individual"``, ``"cooperative"``), or Python strategies
            named ``FILE.py:NAME`` / ``MODULE:NAME``: naming one runs that file's or module's code.
        robots: robot counts: ``3``, ``"1-5"``, ``"1,2,5"`` or a list.
        seeds: ``N`` for seeds 1..N, or a list of seeds.
        params: model parameters, each one value or a list of values (cartesian product).
        jobs: parallel workers (default: every core).
        backend: ``"local"`` (threads on this machine) or ``"dask"``.
        scheduler: a Dask scheduler address (``"tcp://host:8786"``); without it the dask backend
            starts a ``LocalCluster`` of ``jobs`` workers.
        as_frame: return a pandas ``DataFrame`` instead of a list of dicts (needs pandas).
        out: a directory to write ``results.csv`` into as runs finish (held for this process
            while it runs: a second sweep into the same directory is refused), and
            ``summary.csv`` (one row per cell: mean, sd and 95% CI of each metric) when they are
            done, as ``shelfrelay sweep`` writes them (not for a grid with arriving orders).
        resume: with ``out``, keep the rows already in its ``results.csv`` and run only the rest
            (refused if that file holds runs that are not part of this grid).
        force: with ``out``, replace an existing ``results.csv`` (without ``resume`` or ``force``
            an existing file with rows is refused, so that no results are lost by mistake).
        python_strategies: False refuses Python strategies named by file or module (for grids
            from others: loading one runs its code).
        flows: ``"one-way"``, ``"two-way"`` or both: every (family) layout in each flow, called
            ``NAME (FLOW)`` in the rows (a sweep file's ``flows``); ``None``: as its file says.

    Returns:
        One dict per run in grid order (``run``, ``layout``, ``strategy``, ``robots``, ``seed``,
        the parameters that differ from the defaults, then the metrics, see ``docs/sweeps.md``);
        the same rows and order with either backend.

    Raises:
        UnknownNameError, ParameterError, LayoutError: bad input, before any run starts.
    """
    if as_frame:
        require_pandas("sweep(as_frame=True)")
    grid = make_grid(layouts, strategies, robots, seeds, params, python_strategies=python_strategies,
                     flows=flows)
    jobs = check_backend(backend, jobs, scheduler)
    results = None
    with ExitStack() as stack:
        if out is not None:
            d = stack.enter_context(output_lock(check_output_dir(out)))
            results = ResultsFile(d / "results.csv", columns_for(grid), resume=resume, force=force)
            stack.callback(results.close)
        rows = run_grid(grid, jobs=jobs, backend=backend, scheduler=scheduler, results=results)
        if out is not None and not grid.lifelong:
            # A grid with arriving orders has no batch summary (the command writes capacity.csv).
            from shelfrelay.report import write_summary_csv

            write_summary_csv(d / "summary.csv", rows, grid.param_columns)
    if as_frame:
        return require_pandas("sweep(as_frame=True)").DataFrame(rows, columns=columns_for(grid))
    return rows


@dataclass
class Experiment:
    """The outcome of :func:`run_experiment`: the rows, the written report and the wall time."""

    grid: Grid
    rows: list[dict[str, Any]]
    report: Any
    out: Path
    results_csv: Path
    seconds: float
    #: Runs made beside the grid's (the paper report's cooperative 6-robot runs of paper-1).
    extra_runs: int = 0


def all_param_values(grid: Grid) -> dict[str, str]:
    """Every model parameter's value in a grid, as text (a swept one lists its values)."""
    values = {name: default for name, default, _ in _core.param_info()}
    for name, vals in grid.params.items():
        values[name] = ", ".join(vals)
    return values


def six_robot_grid(grid: Grid) -> Grid | None:
    """The extra runs the finding "cooperative uses at most 5 robots in Configuration 1" needs when
    a paper grid has no 6-robot runs: ``paper-1`` (the grid's own spec of it), cooperative, 6
    robots, the grid's seeds and parameters. ``None`` when not needed or not applicable."""
    labels = [s.label for s in grid.layouts]
    if "paper-1" not in labels or "cooperative" not in grid.strategies or 6 in grid.robots \
            or len(grid.param_combos()) != 1:
        return None
    return Grid([grid.layout("paper-1")], ["cooperative"], [6], list(grid.seeds), dict(grid.params))


#: Steps between the rows of the representative runs' series in the report.
SERIES_EVERY = 10


def representative_series(grid: Grid) -> list[tuple[str, str, int, int, Any]]:
    """One run per layout and strategy of the grid, with its time series, for the report's
    ``fig_series.png``: 4 robots (or the grid's largest count below that, or its smallest), the
    grid's first seed and first parameter setting; ``(layout, strategy, robots, seed,
    TimeSeries)``. Grids with more than 8 such panels draw none (the figure would be unreadable)."""
    from shelfrelay.simulation import simulate

    if len(grid.layouts) * len(grid.strategies) > 8:
        return []
    below = [n for n in grid.robots if n <= 4]
    robots = max(below) if below else min(grid.robots)
    seed = grid.seeds[0]
    params = dict(grid.param_combos()[0])
    out = []
    for spec in grid.layouts:
        lay = spec.load()
        for strategy in grid.strategies:
            r = simulate(lay, strategy, robots, seed, series=SERIES_EVERY, **params)
            out.append((spec.label, strategy, robots, seed, r.series()))
    return out


def run_experiment(
    grid: Grid,
    out: str | os.PathLike[str],
    *,
    paper: bool,
    command: str,
    jobs: int | None = None,
    backend: str = "local",
    scheduler: str | None = None,
    resume: bool = False,
    force: bool = False,
    progress: Callable[[int], None] | None = None,
    on_start: Callable[[int, int], None] | None = None,
    formats: Sequence[str] = ("png",),
) -> Experiment:
    """Runs a grid and writes ``results.csv`` (as runs finish), ``table.md``, the figures and
    ``report.html`` into ``out``.

    Args:
        grid: the validated grid.
        out: the output directory (created if needed; checked before any run).
        paper: the reproduce report: figures numbered as the paper's, the paper's findings checked
            (with extra cooperative 6-robot runs of paper-1 if the grid has none).
        command: the exact command, written into the report.
        jobs, backend, scheduler: as for :func:`sweep`.
        resume: keep the rows already in ``out/results.csv`` and run only the missing ones.
        force: replace an existing ``out/results.csv`` (as for :func:`sweep`).
        progress: called with the number of runs finished each time some finish.
        on_start: called with (runs in total, rows of results.csv kept) before the first run.
        formats: ``"png"`` (always), ``"svg"`` (each figure also as SVG), ``"parquet"``
            (``results.parquet`` too; needs the frames extra, checked before any run).

    ``out`` is held for this process while it runs (:func:`~.runner.output_lock`).
    """
    import time

    from shelfrelay.report import write_report

    if grid.lifelong:
        raise ParameterError(
            "invalid params: orders other than batch end at a horizon, and this report is of batch "
            "runs (T_total, TR against robots); run the grid with shelfrelay sweep FILE.toml (it "
            "writes capacity.csv and the capacity figures), shelfrelay capacity, or "
            "shelfrelay.sweep(..., out=DIR)"
        )
    from shelfrelay.report.plots import require_plotting

    require_plotting()  # before the first run, not after the last
    if "parquet" in formats:
        from shelfrelay.report import require_pyarrow

        require_pyarrow()
    t0 = time.perf_counter()
    jobs = check_backend(backend, jobs, scheduler)
    with output_lock(check_output_dir(out)) as d:
        csv_path = d / "results.csv"
        results = ResultsFile(csv_path, columns_for(grid), resume=resume, force=force)
        kept = len(results.kept_rows(grid.runs(), grid.param_columns))  # refuses another grid's file
        six_rows: list[dict[str, Any]] = []
        notes: list[str] = []
        extra = six_robot_grid(grid) if paper else None
        try:
            if on_start is not None:
                on_start(len(grid) + (len(extra) if extra else 0), kept)
            rows = run_grid(grid, jobs=jobs, backend=backend, scheduler=scheduler, results=results,
                            progress=progress)
            if extra is not None:
                # Derived from the grid and cheap: run again each time, replacing the old file.
                extra_file = ResultsFile(d / "extra_6_robots.csv", columns_for(extra), force=True)
                try:
                    six_rows = run_grid(extra, jobs=jobs, backend=backend, scheduler=scheduler,
                                        results=extra_file, progress=progress)
                finally:
                    extra_file.close()
                notes.append(
                    f"The grid has no 6-robot runs, so the finding 'cooperative uses at most 5 robots "
                    f"in Configuration 1' was checked with {len(six_rows)} extra runs (paper-1, "
                    f"cooperative, 6 robots, the same seeds and parameters), written to "
                    f"extra_6_robots.csv."
                )
        finally:
            results.close()
        series = representative_series(grid)
        title = "shelfrelay reproduce: the paper's experiment" if paper else (
            f"shelfrelay sweep{': ' + grid.title if grid.title else ''}")
        report = write_report(
            d, rows, params=grid.varied_columns, all_params=all_param_values(grid), command=command,
            version=_core.__version__, paper=paper, title=title, six_robot_rows=six_rows, notes=notes,
            formats=formats, series=series,
        )
    return Experiment(grid, rows, report, d, csv_path, time.perf_counter() - t0, len(six_rows))
