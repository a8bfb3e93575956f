"""``shelfrelay readings --sets N``: the sensitivity table over several seed sets at once.

A reading that wins on one seed set only is noise, so the readings are judged on several: the
seeds given (``--seeds 1-10``), then the next sets of as many seeds (``11-20``, ``21-30``, ...).
:func:`seed_sets` makes the sets, :func:`write_sets` writes ``sets.md``, ``sets.csv`` and
``cells-by-set.csv`` (every cell of Table 3 per alternative with its deviation on each set), and
:func:`sets_to_rich` prints the per-set counts, e.g. ``47/47/45/47/40`` cells within 15% of 60.
:func:`cells_out` gives, per cell of Table 3 outside its band with the defaults on some set (15%,
5% for one robot), on how many sets it is out, which alternatives bring it inside on every set
and which cells each of those pushes out; :func:`cells_out_to_rich` prints it.
"""

from __future__ import annotations

import csv
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from dataclasses import dataclass

from shelfrelay.exceptions import ParameterError
from shelfrelay.experiments.grid import MAX_SEED

__all__ = ["MAX_SETS", "OutCell", "cells_out", "cells_out_to_rich", "seed_sets", "set_label", "sets_to_rich",
           "write_sets"]

#: The most seed sets one command runs.
MAX_SETS = 20


def seed_sets(seeds: list[int], sets: int) -> list[list[int]]:
    """``sets`` seed sets: ``seeds``, then ``seeds`` shifted on by their span (``max - min + 1``)
    each time: seeds 1-10 with 3 sets are 1-10, 11-20, 21-30.

    Raises :class:`ParameterError` when ``sets`` is not 1 to :data:`MAX_SETS` or a shifted seed
    passes the largest seed allowed.
    """
    if not 1 <= sets <= MAX_SETS:
        raise ParameterError(f"invalid sets: {sets}; allowed: 1 to {MAX_SETS}")
    span = max(seeds) - min(seeds) + 1
    out = [[s + k * span for s in seeds] for k in range(sets)]
    if max(out[-1]) > MAX_SEED:
        raise ParameterError(f"invalid sets: {sets} sets of seeds {set_label(seeds)} reach seed {max(out[-1])}; "
                             f"the largest seed is {MAX_SEED}")
    return out


def set_label(seeds: Sequence[int]) -> str:
    """``1-10`` for a range, else the seeds comma-separated."""
    s = list(seeds)
    return f"{s[0]}-{s[-1]}" if len(s) > 1 and s == list(range(s[0], s[-1] + 1)) else ",".join(map(str, s))


def _per_set(values: Sequence[Any]) -> str:
    return "/".join(str(v) for v in values)


def _mad_range(per_set: Sequence[Any], unit: str = "%") -> str:
    mads = [r.targets.mad_all for r in per_set if r.targets.mad_all is not None]
    if not mads:
        return "-"
    lo, hi = min(mads), max(mads)
    return f"{lo:.1f}{unit}" if f"{lo:.1f}" == f"{hi:.1f}" else f"{lo:.1f}-{hi:.1f}{unit}"


SET_COLUMNS = ["reading", "alternative", "changes", "seeds", "cells_within_15", "cells", "one_robot_within_5",
               "one_robot_cells", "t_total_within_15", "t_total_cells", "mad_all_pct", "unfinished", "runs"]


def write_sets(results: Sequence[Sequence[Any]], sets: Sequence[Sequence[int]], out: Path, *,
               command: str) -> tuple[Path, Path]:
    """Writes ``sets.md`` (the per-set table; per alternative every cell outside 15% on some set
    with its deviations; and :func:`cells_out`'s cells outside their band with the defaults, with
    the readings that bring them in), ``sets.csv`` (one row per alternative and set),
    ``cells-by-set.csv`` (every cell per alternative, its deviation on each set) and
    ``cells-out.csv`` (:func:`cells_out`, one row per cell) into ``out``.

    ``results[k]`` are the :class:`~shelfrelay.experiments.readings.ReadingRow` of set ``k``, in
    the same order for every set. Returns the paths of ``sets.md`` and ``sets.csv``.
    """
    labels = [set_label(s) for s in sets]
    rows = list(zip(*results))  # per alternative: its row on each set
    csv_path, md_path = out / "sets.csv", out / "sets.md"
    with csv_path.open("w", encoding="utf-8", newline="") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(SET_COLUMNS)
        for per_set in rows:
            for label, r in zip(labels, per_set):
                t = r.targets
                w.writerow([r.reading, r.alternative, r.changes, label, t.all_15, t.all_cells, t.one_5,
                            t.one_cells, t.t_total_15, t.t_total_cells,
                            "" if t.mad_all is None else f"{t.mad_all:.2f}", t.unfinished, t.runs])
    with (out / "cells-by-set.csv").open("w", encoding="utf-8", newline="") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(["reading", "alternative", "metric", "layout", "strategy", "robots", "paper",
                    *(f"deviation_pct_{lab}" for lab in labels)])
        for per_set in rows:
            for cells in zip(*(r.cells for r in per_set)):
                c = cells[0]
                devs = ["" if x.deviation is None else f"{x.deviation:.2f}" for x in cells]
                w.writerow([per_set[0].reading, per_set[0].alternative, c.metric, c.layout, c.strategy, c.robots,
                            f"{c.paper:g}", *devs])
    lines = [
        "# The readings of the paper on several seed sets",
        "",
        f"`{command}`: the paper's grid with the defaults and once per alternative of each reading, on the "
        f"seed sets {', '.join(labels)}, against the paper's whole Table 3 (60 cells; 12 one-robot cells). "
        "Each count is per seed set, in that order.",
        "",
        f"Defaults: {rows[0][0].changes}.",
        "",
        "| reading | alternative | changes from the defaults | cells within 15% | one-robot cells within 5% "
        "| T_total cells within 15% | mean abs. deviation (all cells) | unfinished runs |",
        "|---|---|---|---:|---:|---:|---:|---:|",
    ]
    for per_set in rows:
        r = per_set[0]
        changes = "-" if r.reading == "defaults" else r.changes
        lines.append(f"| {r.reading} | {r.alternative} | {changes} | " + " | ".join(_set_cells(per_set, long=True))
                     + " |")
    lines += ["", f"Cells outside 15% on at least one seed set (deviation from the paper in %, sets "
                  f"{' / '.join(labels)}):", ""]
    for per_set in rows:
        r = per_set[0]
        out_cells = []
        for cells in zip(*(x.cells for x in per_set)):
            devs = [x.deviation for x in cells]
            if any(d is None or abs(d) > 15 for d in devs):
                c = cells[0]
                shown = " / ".join("-" if d is None else f"{d:+.1f}" for d in devs)
                n_out = sum(d is None or abs(d) > 15 for d in devs)
                out_cells.append(f"{c.metric} {c.layout} {c.strategy} {c.robots}: {shown} (out on {n_out} of "
                                 f"{len(devs)})")
        name = r.reading if r.reading == "defaults" else f"{r.reading} {r.alternative}"
        lines.append(f"- **{name}**: " + ("none" if not out_cells else f"{len(out_cells)} cells"))
        lines += [f"  - {x}" for x in out_cells]
    out_cells = cells_out(results)
    lines += cells_out_lines(out_cells, len(sets))
    md_path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    with (out / "cells-out.csv").open("w", encoding="utf-8", newline="") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(["metric", "layout", "strategy", "robots", "paper", "band_pct",
                    *(f"deviation_pct_{lab}" for lab in labels), "sets_out", "reached_by", "pushes_out", "listed"])
        for c in out_cells:
            m, st, lay, rn = c.key
            w.writerow([m, lay, st, rn, f"{c.paper:g}", f"{c.band:g}",
                        *("" if d is None else f"{d:.2f}" for d in c.deviations), c.sets_out,
                        "; ".join(c.reached_by), "; ".join(str(len(p)) for p in c.reached_by.values()),
                        "" if c.listed is None else c.listed + 1])
    return md_path, csv_path


def _set_cells(per_set: Sequence[Any], *, long: bool = False) -> list[str]:
    ts = [r.targets for r in per_set]
    unfinished = sum(t.unfinished for t in ts)
    runs = sum(t.runs for t in ts)
    cells = [_per_set([t.all_15 for t in ts]), _per_set([t.one_5 for t in ts])]
    if long:
        cells += [_per_set([t.t_total_15 for t in ts]), _mad_range(per_set), f"{unfinished} of {runs}"]
    else:
        cells += [_mad_range(per_set, ""), f"{unfinished}"]
    return cells


def sets_to_rich(results: Sequence[Sequence[Any]], sets: Sequence[Sequence[int]]) -> Any:
    """The per-set table for the terminal: per alternative the cells within 15% and the one-robot
    cells within 5% on each set (``47/47/45``), the range of the mean absolute deviation and the
    unfinished runs of all sets."""
    from rich import box
    from rich.table import Table

    labels = [set_label(s) for s in sets]
    t = Table(box=box.SIMPLE_HEAD, padding=(0, 1), pad_edge=False, show_edge=False, collapse_padding=True,
              title=f"readings on seed sets {', '.join(labels)}")
    t.add_column("reading", no_wrap=True)
    t.add_column("alternative", no_wrap=True)
    for h in ("≤15% per set", "1R≤5%", "MAD %", "unf"):
        t.add_column(h, justify="right", no_wrap=True)
    for per_set in zip(*results):
        t.add_row(per_set[0].reading, per_set[0].alternative, *_set_cells(per_set))
    return t


@dataclass(frozen=True)
class OutCell:
    """A cell of Table 3 outside its band (15%, 5% for one robot) with the defaults on some seed
    set: its key ``(metric, strategy, layout, robots)``, the paper's value, the band, the
    defaults' deviation on each set (``None``: no finished run), on how many sets it is out, the
    alternatives that bring it inside on every set (``reached_by``: name -> the cells, inside on
    every set with the defaults, that the alternative puts out on some set), those that only put
    it out on fewer sets (``closer``: name -> sets out), and the entry of
    :data:`~shelfrelay.report.paper.UNREACHED` that lists it (``None``: not listed)."""

    key: tuple[str, str, str, int]
    paper: float
    band: float
    deviations: tuple[float | None, ...]
    sets_out: int
    reached_by: dict[str, tuple[tuple[str, str, str, int], ...]]
    closer: dict[str, int]
    listed: int | None

    def name(self) -> str:
        """``T_total paper-2 individual 2``."""
        m, s, lay, rn = self.key
        return f"{m} {lay} {s} {rn}"


def _alt_name(r: Any) -> str:
    return r.reading if r.reading == "defaults" else f"{r.reading} {r.alternative}"


def _out(devs: Sequence[float | None], band: float) -> int:
    return sum(d is None or abs(d) > band for d in devs)


def cells_out(results: Sequence[Sequence[Any]]) -> list[OutCell]:
    """Every cell outside its band with the defaults on at least one set, in Table 3's order.

    ``results[k]`` are the :class:`~shelfrelay.experiments.readings.ReadingRow` of set ``k`` (the
    defaults first), as for :func:`write_sets`. An alternative reaches a cell when the cell is
    inside its band on every set under it; the cells it pushes out are those inside their band on
    every set with the defaults and outside on some set under it.
    """
    from shelfrelay.report.paper import UNREACHED, band_of

    per_alt = list(zip(*results))
    devs: dict[str, dict[tuple[str, str, str, int], tuple[float | None, ...]]] = {}
    first: dict[tuple[str, str, str, int], Any] = {}
    for per_set in per_alt:
        table = devs.setdefault(_alt_name(per_set[0]), {})
        for cells in zip(*(r.cells for r in per_set)):
            table[cells[0].key] = tuple(c.deviation for c in cells)
            first.setdefault(cells[0].key, cells[0])
    names = list(devs)
    base = devs[names[0]]
    inside = {k for k, d in base.items() if _out(d, band_of(k[3])) == 0}
    out = []
    for k, d in base.items():
        band = band_of(k[3])
        n = _out(d, band)
        if not n:
            continue
        reached, closer = {}, {}
        for name in names[1:]:
            m = _out(devs[name][k], band)
            if m == 0:
                reached[name] = tuple(x for x in base if x in inside and _out(devs[name][x], band_of(x[3])))
            elif m < n:
                closer[name] = m
        listed = next((i for i, u in enumerate(UNREACHED) if k in u.keys), None)
        out.append(OutCell(k, first[k].paper, band, d, n, reached, closer, listed))
    return out


def _devs(devs: Sequence[float | None]) -> str:
    return " / ".join("-" if d is None else f"{d:+.1f}" for d in devs)


def _reached_text(c: OutCell) -> str:
    if not c.reached_by:
        return "none"
    return "; ".join(f"{name} (pushes out {len(p)}: {', '.join(_short(x) for x in p)})" if p else
                     f"{name} (pushes out none)" for name, p in c.reached_by.items())


def _short(key: tuple[str, str, str, int]) -> str:
    m, s, lay, rn = key
    return f"{m} C{lay[-1]} {'Ind' if s == 'individual' else 'Coop'} {rn}"


def cells_out_lines(out_cells: Sequence[OutCell], n_sets: int) -> list[str]:
    """The Markdown section of ``sets.md`` on the cells outside their band with the defaults."""
    lines = ["", "## Cells outside their band with the defaults, and the readings that bring them in", "",
             f"Band: 15%, 5% for one robot. *out*: on how many of the {n_sets} sets the defaults put the cell "
             "outside its band; *reached by*: the alternatives under which it is inside on every set, each with "
             "the cells (inside on every set with the defaults) it puts out on some set; *closer*: alternatives "
             "under which it is out on fewer sets; *listed*: the entry of the reproduce report's list of cells "
             "no default reading reaches (UNREACHED) that names it.", "",
             "| cell | paper | band | deviation per set (%) | out | reached by | closer | listed |",
             "|---|---:|---:|---|---:|---|---|---:|"]
    for c in out_cells:
        closer = "; ".join(f"{k} ({v} of {n_sets})" for k, v in c.closer.items()) or "-"
        listed = "no" if c.listed is None else str(c.listed + 1)
        lines.append(f"| {c.name()} | {c.paper:g} | {c.band:g}% | {_devs(c.deviations)} | {c.sets_out} of "
                     f"{n_sets} | {_reached_text(c)} | {closer} | {listed} |")
    if not out_cells:
        lines.append("| none | | | | | | | |")
    return lines


def cells_out_to_rich(out_cells: Sequence[OutCell], n_sets: int) -> Any:
    """The terminal table of :func:`cells_out`: per cell the sets out, the alternatives that
    bring it inside on every set (with how many cells each pushes out) and its UNREACHED entry."""
    from rich import box
    from rich.table import Table

    t = Table(box=box.SIMPLE_HEAD, padding=(0, 1), pad_edge=False, show_edge=False, collapse_padding=True,
              title="cells outside their band with the defaults (15%; 5% for one robot)")
    t.add_column("cell", no_wrap=True)
    t.add_column("out", justify="right", no_wrap=True)
    t.add_column("reached on every set by (cells it pushes out)")
    t.add_column("listed", justify="right", no_wrap=True)
    for c in out_cells:
        reached = ", ".join(f"{k} ({len(p)})" for k, p in c.reached_by.items()) or "none"
        t.add_row(_short(c.key), f"{c.sets_out}/{n_sets}", reached, "no" if c.listed is None else str(c.listed + 1))
    return t
