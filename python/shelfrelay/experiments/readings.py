"""``shelfrelay readings``: the sensitivity table of the reproduction.

Where the paper's text allows more than one reading, the model has a parameter (or a layout, or a
way of measuring). This command runs the paper's grid (``paper-1``, ``paper-2`` x individual,
cooperative x 1-5 robots x the seeds) once with the defaults and once per alternative of each
reading, changing one thing at a time, and measures each against the paper's whole Table 3: the
cells within 15% (of 60), the one-robot cells within 5% (of 12), the T_total cells within 15%, the
one-robot T_total and TR cells within 5%, the mean absolute deviations, the jammed and unfinished
runs, and how many of the paper's findings hold; ``cells.csv`` has every cell's deviation per
alternative.

:data:`READINGS` is the list of readings and their alternatives (data, one line each). An entry
whose change equals the defaults is the defaults' own reading: it is not run again, and the
defaults row names it.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import re
import shlex
import time
import tomllib
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from shelfrelay._core import Layout
from shelfrelay._options import add_jobs, add_out, add_seeds, whole_number
from shelfrelay.exceptions import ParameterError
from shelfrelay.experiments.grid import (
    DEFAULT_LAYOUTS,
    DEFAULT_ROBOTS,
    DEFAULT_STRATEGIES,
    Grid,
    LayoutSpec,
    make_grid,
    param_defaults,
    parse_seeds,
)
from shelfrelay.experiments.runner import (
    ResultsFile,
    check_backend,
    check_output_dir,
    columns_for,
    default_jobs,
    run_grid,
)
from shelfrelay.experiments.seedsets import cells_out, cells_out_to_rich, seed_sets, set_label, sets_to_rich, write_sets

if TYPE_CHECKING:
    from shelfrelay.report.paper import Cell, Targets

__all__ = [
    "PAPER_2_SEVEN",
    "READINGS",
    "Alternative",
    "ReadingRow",
    "cmd_readings",
    "defaults_description",
    "register",
    "run_readings",
    "select",
    "to_rich",
    "write_files",
]

#: Configuration 2 with one destination per row (7 rows) instead of the paper's 6:
#: ``layouts/paper-2.toml`` with ``destinations = 7`` (a test checks that nothing else differs).
PAPER_2_SEVEN = """\
name = "paper-2"
description = "Configuration 2 of the paper with one destination per row: 10 tables x 5 places, W = (21, 7), 7 destinations"
tables = 10
places = 5
destinations = 7
"""


@dataclass(frozen=True)
class Alternative:
    """One alternative of a reading: what changes from the defaults.

    ``params``: model parameters set (``shelfrelay run --help`` lists them); ``layouts``: a layout
    label of the grid -> the TOML text that replaces it (the results keep the label); ``metric``:
    the results column compared with the paper's T_total (``T_parked``: until every robot is
    parked, instead of until the last delivery).
    """

    reading: str
    label: str
    params: Mapping[str, int | str] = field(default_factory=dict)
    layouts: Mapping[str, str] = field(default_factory=dict)
    metric: str = "T_total"

    def is_default(self) -> bool:
        """Whether this alternative changes nothing (it is the defaults' reading)."""
        return self.metric == "T_total" and not self.changes_runs()

    def changes_runs(self) -> bool:
        """Whether the runs differ from the defaults' (not only how they are measured)."""
        d = param_defaults()
        return bool(self.layouts) or any(str(v) != d.get(k) for k, v in self.params.items())

    def changes(self) -> str:
        """What differs from the defaults, e.g. ``coop_hold=alley``."""
        d = param_defaults()
        parts = [f"{k}={v}" for k, v in self.params.items() if str(v) != d.get(k)]
        parts += [f"{lay} as {_family_keys(text)}" for lay, text in self.layouts.items()]
        if self.metric != "T_total":
            parts.append(f"compare {self.metric} with the paper's T_total")
        return "; ".join(parts) or "none"


def _family_keys(text: str) -> str:
    """The keys of a layout's TOML text but its name and description: ``tables=10, places=5, ...``."""
    data = tomllib.loads(text)
    return ", ".join(f"{k}={v}" for k, v in data.items() if k not in ("name", "description"))


#: The readings of the paper and their alternatives, one line each; every value must be one the
#: current build accepts. Runs change one thing at a time from the defaults.
READINGS: list[Alternative] = [
    Alternative("tr_count", "busy", {"tr_count": "busy"}),
    Alternative("tr_count", "ops", {"tr_count": "ops"}),
    Alternative("tr_count", "move", {"tr_count": "move"}),
    Alternative("tr_count", "move_handling", {"tr_count": "move_handling"}),
    Alternative("turntable_handling", "facing", {"turntable_handling": "facing"}),
    Alternative("turntable_handling", "any", {"turntable_handling": "any"}),
    Alternative("parking", "corridor", {"parking": "corridor"}),
    Alternative("parking", "depot", {"parking": "depot"}),
    Alternative("coop_hold", "task", {"coop_hold": "task"}),
    Alternative("coop_hold", "alley", {"coop_hold": "alley"}),
    Alternative("replan_avoid", "blocked", {"replan_avoid": "blocked"}),
    Alternative("replan_avoid", "occupied", {"replan_avoid": "occupied"}),
    Alternative("zone_control", "off", {"zone_control": "off"}),
    Alternative("zone_control", "on", {"zone_control": "on"}),
    Alternative("boxed_replan", "wait", {"boxed_replan": "wait"}),
    Alternative("boxed_replan", "path", {"boxed_replan": "path"}),
    Alternative("after_wait", "retry", {"after_wait": "retry"}),
    Alternative("after_wait", "replan", {"after_wait": "replan"}),
    Alternative("withdraw_after", "0", {"withdraw_after": 0}),
    Alternative("withdraw_after", "1", {"withdraw_after": 1}),
    Alternative("withdraw_after", "2", {"withdraw_after": 2}),
    Alternative("withdraw length", "1-5", {"withdraw_min": 1, "withdraw_max": 5}),
    Alternative("withdraw length", "1-10", {"withdraw_min": 1, "withdraw_max": 10}),
    Alternative("withdraw length", "1-2", {"withdraw_min": 1, "withdraw_max": 2}),
    Alternative("withdrawal", "deadlock", {"withdrawal": "deadlock"}),
    Alternative("withdrawal", "conflict", {"withdrawal": "conflict"}),
    Alternative("withdraw_away", "destination", {"withdraw_away": "destination"}),
    Alternative("withdraw_away", "blocked", {"withdraw_away": "blocked"}),
    Alternative("return_to", "own", {"return_to": "own"}),
    Alternative("return_to", "first", {"return_to": "first"}),
    Alternative("occupied_cost", "plans", {"occupied_cost": "plans"}),
    Alternative("occupied_cost", "all", {"occupied_cost": "all"}),
    Alternative("occupied_cost", "none", {"occupied_cost": "none"}),
    Alternative("eu_count", "steps", {"eu_count": "steps"}),
    Alternative("eu_count", "tr", {"eu_count": "tr"}),
    Alternative("coop_pick", "first", {"coop_pick": "first"}),
    Alternative("coop_pick", "nearest", {"coop_pick": "nearest"}),
    Alternative("T_total", "last delivery"),
    Alternative("T_total", "all parked", metric="T_parked"),
    Alternative("C2 destinations", "6"),
    Alternative("C2 destinations", "7", layouts={"paper-2": PAPER_2_SEVEN}),
]


@dataclass(frozen=True)
class ReadingRow:
    """One row of the sensitivity table: an alternative (or the defaults), its fit with the paper
    (the same :class:`~shelfrelay.report.paper.Targets` ``reproduce`` prints), and the keys of the
    paper's findings that hold, of ``findings`` checked."""

    reading: str
    alternative: str
    changes: str
    targets: Targets
    holding: tuple[str, ...]
    findings: int
    cells: tuple[Cell, ...] = ()


def _layout_spec(label: str, text: str) -> LayoutSpec:
    lay = Layout.from_text(text, fmt="toml", name=label)
    return LayoutSpec(label=label, text=text, fmt="toml", layout_name=label, parking=len(lay.parking))


def _grid(alt: Alternative, seeds: list[int]) -> Grid:
    """The paper's grid with this alternative's parameters and layouts (validated now)."""
    where = f"reading {alt.reading} {alt.label}"
    grid = make_grid(DEFAULT_LAYOUTS, DEFAULT_STRATEGIES, DEFAULT_ROBOTS, seeds, dict(alt.params), where=where)
    if alt.layouts:
        unknown = sorted(set(alt.layouts) - set(DEFAULT_LAYOUTS))
        if unknown:
            raise ParameterError(f"{where}: layout {unknown[0]!r} is not in the paper's grid")
        grid = dataclasses.replace(grid, layouts=[
            _layout_spec(s.label, alt.layouts[s.label]) if s.label in alt.layouts else s for s in grid.layouts])
    return grid


def _evaluate(alt: Alternative, name: str, label: str, changes: str, rows: list[dict[str, Any]],
              six: list[dict[str, Any]]) -> ReadingRow:
    from shelfrelay.report.findings import HOLDS, check_findings
    from shelfrelay.report.paper import compare, targets

    if alt.metric != "T_total":
        rows = [{**r, "T_total": r[alt.metric]} for r in rows]
        six = [{**r, "T_total": r[alt.metric]} for r in six]
    found = check_findings(rows, six)
    holding = tuple(f.key for f in found if f.status == HOLDS)
    cells = [c for c in compare(rows, ["T_total", "TR", "TRtotal"]) if c.paper is not None]
    return ReadingRow(name, label, changes, targets(rows, cells), holding, len(found), tuple(cells))


def select(only: Sequence[str] | None) -> list[Alternative]:
    """The alternatives of the readings named in ``only`` (all when ``None``), defaults left out.

    ``defaults`` names no alternative (the defaults always run): ``only=["defaults"]`` selects
    none. Raises :class:`ParameterError` for an unknown reading name, listing the valid ones.
    """
    names = list(dict.fromkeys(a.reading for a in READINGS))
    if only is not None:
        for n in only:
            if n != "defaults" and n not in names:
                raise ParameterError(f"unknown reading {n!r}; valid readings are: {', '.join(names)} "
                                     "(or defaults: the defaults only)")
    return [a for a in READINGS if (only is None or a.reading in only) and not a.is_default()]


def defaults_description() -> str:
    """The defaults of every reading: the label of its entry that changes nothing, else the
    current values of its parameters."""
    d = param_defaults()
    parts = []
    for name in dict.fromkeys(a.reading for a in READINGS):
        mine = [a for a in READINGS if a.reading == name]
        same = [a for a in mine if a.is_default()]
        if same:
            parts.append(f"{name} {same[0].label}")
        else:
            keys = list(dict.fromkeys(k for a in mine for k in a.params))
            parts.append(f"{name} " + ", ".join(f"{k}={d[k]}" for k in keys))
    return "; ".join(parts)


def run_readings(
    seeds: Any = 10,
    *,
    only: Sequence[str] | None = None,
    jobs: int | None = None,
    out: str | Path | None = None,
    progress: Callable[[int], None] | None = None,
    on_start: Callable[[int], None] | None = None,
) -> list[ReadingRow]:
    """Runs the paper's grid with the defaults and once per alternative of each reading.

    Args:
        seeds: ``N`` for seeds 1..N, or a list/range of seeds (``"11-20"``).
        only: reading names to run (default: every reading); the defaults always run.
        jobs: parallel workers (default: every core).
        out: a directory; each grid's runs are written to ``out/runs/<n>-<reading>-<label>.csv``.
        progress: called with the number of runs finished each time some finish.
        on_start: called with the number of runs in total before the first run.

    Returns:
        The defaults row first, then one row per alternative, in the order of :data:`READINGS`.

    Raises:
        ParameterError, UnknownNameError, LayoutError: a bad option or an alternative the current
        build does not accept, before any run starts.
    """
    from shelfrelay.experiments import six_robot_grid

    seed_list = parse_seeds(seeds, "invalid seeds")
    jobs = check_backend("local", jobs, None)
    alts = select(only)
    # Every grid is built (and so validated) before the first run.
    plan: list[tuple[Alternative, Grid | None]] = [(Alternative("defaults", "-"), _grid(Alternative("", ""), seed_list))]
    for a in alts:
        plan.append((a, _grid(a, seed_list) if a.changes_runs() else None))
    total = 0
    for _, g in plan:
        if g is not None:
            extra = six_robot_grid(g)
            total += len(g) + (len(extra) if extra else 0)
    runs_dir = check_output_dir(Path(out) / "runs") if out is not None else None
    if on_start is not None:
        on_start(total)
    base: tuple[list[dict[str, Any]], list[dict[str, Any]]] = ([], [])
    result = []
    for i, (alt, grid) in enumerate(plan):
        if grid is None:
            rows, six = base  # only the evaluation differs: the defaults' runs
        else:
            slug = re.sub(r"[^a-z0-9]+", "-", f"{i}-{alt.reading}-{alt.label}".lower()).strip("-")
            rows = _run(grid, jobs, runs_dir / f"{slug}.csv" if runs_dir else None, progress)
            extra = six_robot_grid(grid)
            six = _run(extra, jobs, runs_dir / f"{slug}-6-robots.csv" if runs_dir else None, progress) \
                if extra else []
        if i == 0:
            base = (rows, six)
            result.append(_evaluate(alt, "defaults", "-", defaults_description(), rows, six))
        else:
            result.append(_evaluate(alt, alt.reading, alt.label, alt.changes(), rows, six))
    return result


def _run(grid: Grid, jobs: int, path: Path | None, progress: Callable[[int], None] | None) -> list[dict[str, Any]]:
    results = ResultsFile(path, columns_for(grid)) if path is not None else None
    try:
        return run_grid(grid, jobs=jobs, results=results, progress=progress)
    finally:
        if results is not None:
            results.close()


CSV_COLUMNS = [
    "reading", "alternative", "changes", "cells_within_15", "cells", "one_robot_within_5", "one_robot_cells",
    "mad_all_pct", "t_total_within_15", "t_total_cells", "one_robot_t_total_within_5",
    "one_robot_t_total_cells", "one_robot_tr_within_5", "one_robot_tr_cells", "mad_t_total_pct", "jams",
    "unfinished", "runs", "findings_hold", "findings", "findings_holding",
]


def _csv_row(r: ReadingRow) -> list[str]:
    t = r.targets
    mad = "" if t.mad_t_total is None else f"{t.mad_t_total:.2f}"
    mad_all = "" if t.mad_all is None else f"{t.mad_all:.2f}"
    return [r.reading, r.alternative, r.changes, str(t.all_15), str(t.all_cells), str(t.one_5), str(t.one_cells),
            mad_all, str(t.t_total_15), str(t.t_total_cells), str(t.one_t_total_5),
            str(t.one_t_total_cells), str(t.one_tr_5), str(t.one_tr_cells), mad, str(t.jams), str(t.unfinished),
            str(t.runs), str(len(r.holding)), str(r.findings), " ".join(r.holding)]


def _pct(v: float | None) -> str:
    return "-" if v is None else f"{v:.{0 if v >= 100 else 1}f}%"


def _cells(r: ReadingRow) -> list[str]:
    """The cells of a row in ``readings.md``: the targets as x/N, the MADs, jams/unfinished,
    findings x/N."""
    t = r.targets
    return [f"{t.all_15}/{t.all_cells}", f"{t.one_5}/{t.one_cells}", _pct(t.mad_all),
            f"{t.t_total_15}/{t.t_total_cells}", f"{t.one_t_total_5}/{t.one_t_total_cells}",
            f"{t.one_tr_5}/{t.one_tr_cells}", _pct(t.mad_t_total), f"{t.jams}/{t.unfinished}",
            f"{len(r.holding)}/{r.findings}"]


def _short_cells(r: ReadingRow) -> list[str]:
    """The cells of a row for the terminal: the whole table's targets, T_total's, jams, findings."""
    t = r.targets
    return [f"{t.all_15}/{t.all_cells}", f"{t.one_5}/{t.one_cells}", _pct(t.mad_all),
            f"{t.t_total_15}/{t.t_total_cells}", f"{t.jams}/{t.unfinished}", f"{len(r.holding)}/{r.findings}"]


SHORT_HEADER = ["≤15%", "1R≤5%", "MAD", "T≤15%", "jam/unf", "holds"]
LONG_HEADER = ["cells within 15%", "one-robot cells within 5%", "mean abs. deviation (all cells)",
               "T_total cells within 15%", "one-robot T_total within 5%", "one-robot TR within 5%",
               "mean abs. deviation of T_total", "jams / unfinished runs", "findings that hold"]

#: The columns of ``cells.csv``: one row per alternative and cell of Table 3.
CELL_COLUMNS = ["reading", "alternative", "metric", "layout", "strategy", "robots", "paper", "ours", "n",
                "deviation_pct"]


def write_files(rows: Sequence[ReadingRow], out: Path, *, command: str, seeds: list[int]) -> tuple[Path, Path]:
    """Writes ``readings.md``, ``readings.csv`` and ``cells.csv`` (every cell of Table 3 per
    alternative: the paper's value, our mean, its runs, the deviation) into ``out``; returns the
    paths of the first two."""
    csv_path, md_path = out / "readings.csv", out / "readings.md"
    with csv_path.open("w", encoding="utf-8", newline="") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(CSV_COLUMNS)
        w.writerows(_csv_row(r) for r in rows)
    with (out / "cells.csv").open("w", encoding="utf-8", newline="") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(CELL_COLUMNS)
        for r in rows:
            for c in r.cells:
                mean, dev = c.ours.mean, c.deviation
                w.writerow([r.reading, r.alternative, c.metric, c.layout, c.strategy, c.robots, f"{c.paper:g}",
                            "" if mean is None else f"{mean:.1f}", c.ours.n, "" if dev is None else f"{dev:.2f}"])
    seeds_text = f"{seeds[0]}-{seeds[-1]}" if seeds == list(range(seeds[0], seeds[-1] + 1)) else ", ".join(map(str, seeds))
    lines = [
        "# The readings of the paper, one change at a time",
        "",
        f"`{command}`: the paper's grid (paper-1, paper-2 x individual, cooperative x 1-5 robots x "
        f"seeds {seeds_text}) with the defaults, then once per alternative of each reading, against the "
        "paper's whole Table 3 (60 cells: T_total, TR, TRtotal; the one-robot cells are 12). A cell is "
        "within x% when the mean of its finished runs is; `cells.csv` has every cell's deviation.",
        "",
        f"Defaults: {rows[0].changes}.",
        "",
        "| reading | alternative | changes from the defaults | " + " | ".join(LONG_HEADER) + " |",
        "|---|---|---|" + "---:|" * len(LONG_HEADER),
    ]
    for r in rows:
        changes = "-" if r.reading == "defaults" else r.changes
        lines.append(f"| {r.reading} | {r.alternative} | {changes} | " + " | ".join(_cells(r)) + " |")
    lines += ["", "Findings that hold (each decided by a test at 95%; see the reproduce report):", ""]
    for r in rows:
        lines.append(f"- {r.reading} {r.alternative}: " + (", ".join(r.holding) or "none"))
    md_path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return md_path, csv_path


def to_rich(rows: Sequence[ReadingRow]) -> Any:
    """The sensitivity table for the terminal (fits 80 columns)."""
    from rich import box
    from rich.table import Table

    t = Table(box=box.SIMPLE_HEAD, padding=(0, 1), pad_edge=False, show_edge=False, collapse_padding=True,
              title="readings against the paper's Table 3")
    t.add_column("reading", no_wrap=True)
    t.add_column("alternative", no_wrap=True)
    for h in SHORT_HEADER:
        t.add_column(h, justify="right", no_wrap=True)
    for r in rows:
        t.add_row(r.reading, r.alternative, *_short_cells(r))
    return t


def register(subparsers: Any) -> None:
    """Adds the ``readings`` subcommand to the ``shelfrelay`` parser."""
    p = subparsers.add_parser(
        "readings",
        help="the sensitivity table: the paper's grid once per reading of the paper, against Table 3",
        description=(
            "Where the paper's text allows more than one reading (a model parameter, a layout, or what "
            "T_total counts), show what each reading does to the fit with the paper. Runs the paper's grid "
            "(paper-1, paper-2 x individual, cooperative x 1-5 robots x seeds) once with the defaults and "
            "once per alternative of each reading, one change at a time, and prints and writes "
            "DIR/readings.md and DIR/readings.csv: per alternative the cells of the paper's whole Table 3 "
            "within 15% (of 60: T_total, TR, TRtotal), the one-robot cells within 5% (of 12), the T_total "
            "cells within 15% (of 20), the one-robot T_total and TR cells within 5% (of 4 each), the mean "
            "absolute deviations, the jammed/unfinished runs and how many of the paper's findings hold; "
            "DIR/cells.csv has every cell's deviation per alternative. Each grid's runs go to DIR/runs/."
        ),
        epilog="readings and alternatives:\n" + "\n".join(
            f"  {name}: " + ", ".join(a.label for a in READINGS if a.reading == name)
            for name in dict.fromkeys(a.reading for a in READINGS)),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_seeds(p)
    p.add_argument("--only", metavar="A,B",
                   help="run only these readings (comma-separated names, see below; the defaults always run; "
                        "--only defaults runs the defaults alone)")
    p.add_argument("--sets", type=whole_number, default=1, metavar="N",
                   help="run N seed sets: the seeds of --seeds, then the next ones of as many seeds "
                        "(--seeds 1-10 --sets 5: 1-10, 11-20, 21-30, 31-40, 41-50); prints the counts per set "
                        "and writes DIR/sets.md, DIR/sets.csv, DIR/cells-by-set.csv, DIR/cells-out.csv (per cell "
                        "outside its band with the defaults: the readings that bring it inside on every set) "
                        "and each set's files "
                        "into DIR/seeds-A-B/ (default 1)")
    add_jobs(p)
    add_out(p, "out/readings")
    p.set_defaults(func=cmd_readings)


def cmd_readings(args: argparse.Namespace) -> int:
    """``shelfrelay readings``: the sensitivity table of the readings."""
    from rich.console import Console

    from shelfrelay.experiments.cli import progress_bar

    only = None if args.only is None else [n.strip() for n in args.only.split(",") if n.strip()]
    if only is not None and not only:
        raise ParameterError("invalid --only: no reading names; write e.g. --only coop_hold,T_total")
    seeds = parse_seeds(args.seeds, "invalid seeds")
    check_backend("local", args.jobs, None)
    select(only)  # bad options fail before the output directory is touched
    sets = seed_sets(seeds, args.sets)
    out = check_output_dir(args.out)
    if args.sets > 1:
        return _cmd_sets(args, only, sets, out)
    console, err = Console(), Console(stderr=True)
    t0 = time.perf_counter()
    with progress_bar(err) as (bar, task):
        def on_start(total: int) -> None:
            bar.update(task, total=total)
            err.print(f"{total} runs on {args.jobs or default_jobs()} local cores", highlight=False)

        rows = run_readings(seeds, only=only, jobs=args.jobs, out=out,
                            progress=lambda n: bar.advance(task, n), on_start=on_start)
    parts = ["shelfrelay", "readings", "--seeds", args.seeds]
    if only is not None:
        parts += ["--only", ",".join(only)]
    md, csv_path = write_files(rows, out, command=shlex.join(parts), seeds=seeds)
    console.print(to_rich(rows))
    console.print(f"defaults: {rows[0].changes}", highlight=False)
    console.print("≤15% = cells of Table 3 within 15% of the paper (T_total, TR, TRtotal); 1R≤5% = one-robot "
                  "cells within 5%; MAD = mean absolute deviation over those cells; T≤15% = T_total cells "
                  "within 15%; jam/unf = jammed/unfinished runs; holds = the paper's findings that hold",
                  highlight=False)
    console.print(f"table: {md}\ncsv: {csv_path}", highlight=False)
    console.print(f"wall time: {time.perf_counter() - t0:.1f} s", highlight=False)
    return 0


def _cmd_sets(args: argparse.Namespace, only: list[str] | None, sets: list[list[int]], out: Path) -> int:
    """``shelfrelay readings --sets N``: every set's grids, each set's files in ``out/seeds-A-B/``,
    then the per-set table."""
    from rich.console import Console

    from shelfrelay.experiments.cli import progress_bar

    console, err = Console(), Console(stderr=True)
    t0 = time.perf_counter()
    results = []
    for seeds in sets:
        label = set_label(seeds)
        set_out = check_output_dir(out / f"seeds-{label.replace(',', '_')}")
        with progress_bar(err) as (bar, task):
            def on_start(total: int, label: str = label) -> None:
                bar.update(task, total=total)
                err.print(f"seeds {label}: {total} runs on {args.jobs or default_jobs()} local cores", highlight=False)

            rows = run_readings(seeds, only=only, jobs=args.jobs, out=set_out,
                                progress=lambda n: bar.advance(task, n), on_start=on_start)
        write_files(rows, set_out, command=shlex.join(_command(label, only)), seeds=seeds)
        results.append(rows)
    parts = _command(args.seeds, only) + ["--sets", str(args.sets)]
    md, csv_path = write_sets(results, sets, out, command=shlex.join(parts))
    console.print(sets_to_rich(results, sets))
    console.print(cells_out_to_rich(cells_out(results), len(sets)))
    console.print(f"defaults: {results[0][0].changes}", highlight=False)
    console.print("≤15% per set = cells of Table 3 (T_total, TR, TRtotal; 60) within 15% of the paper on each "
                  "seed set, in order; 1R≤5% = one-robot cells (12) within 5% on each set; MAD % = the range of "
                  "the mean absolute deviation over the sets; unf = unfinished runs of all sets", highlight=False)
    console.print("cells outside their band: out = sets on which the defaults put the cell outside 15% (5% for "
                  "one robot); reached by = the alternatives under which it is inside on every set, each with the "
                  "number of cells (inside on every set with the defaults) it puts out; listed = its entry in the "
                  "reproduce report's list of cells no reading reaches (sets.md and cells-out.csv: which cells)",
                  highlight=False)
    console.print(f"table: {md}\ncsv: {csv_path}", highlight=False)
    console.print(f"wall time: {time.perf_counter() - t0:.1f} s", highlight=False)
    return 0


def _command(seeds: str, only: list[str] | None) -> list[str]:
    parts = ["shelfrelay", "readings", "--seeds", seeds]
    if only is not None:
        parts += ["--only", ",".join(only)]
    return parts
