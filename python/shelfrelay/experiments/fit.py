"""The fit to the paper's Table 3 and its findings, over several seed sets, as Markdown tables:
``python -m shelfrelay.experiments.fit --seeds 1-10 --sets 5``.

For each seed set (the seeds given, then the next sets of as many seeds, as ``shelfrelay readings
--sets``) it runs the paper's grid (both configurations x both strategies x 1-5 robots, plus the
cooperative 6-robot runs of Configuration 1 the "one robot per alley" finding needs) with the
defaults, or with ``--param`` set, and prints two tables: the reproduction's targets per set (the
cells of Table 3 within 15%, the one-robot cells within 5%, the T_total cells within 15%, the mean
absolute deviation, the unfinished runs), then every finding of the paper with its verdict on each
set (each decided by a test at 95%, :mod:`shelfrelay.report.findings`) and, for the "about 30%"
finding, the measured decrease. With ``--cells`` it prints instead every cell of Table 3 outside its
band (15%, 5% for one robot) on some set, with its deviation on each set and the entry of the
reproduce report's list of cells no reading reaches that names it (:func:`cells_table`). The docs
show its output (tools/docs.py regenerates it), so their
figures are what the current build gives.
"""

from __future__ import annotations

import argparse
import statistics
import sys
from collections.abc import Sequence
from typing import Any

from shelfrelay.exceptions import ShelfrelayError

__all__ = ["SetFit", "cells_table", "fit_sets", "main", "tables"]


class SetFit:
    """One seed set's fit: its label, the targets (:class:`~shelfrelay.report.paper.Targets`) and
    the findings (:class:`~shelfrelay.report.findings.Finding`), the cells of Table 3 it gives
    (:class:`~shelfrelay.report.paper.Cell`), and the cooperative decrease of T_total against
    individual in Configuration 1 with 4 robots (the paper's "30%")."""

    def __init__(self, label: str, rows: Sequence[dict[str, Any]], six: Sequence[dict[str, Any]]) -> None:
        from shelfrelay.report.findings import check_findings
        from shelfrelay.report.paper import compare, targets

        self.label = label
        cells = [c for c in compare(rows, ["T_total", "TR", "TRtotal"]) if c.paper is not None]
        self.cells = cells
        self.targets = targets(rows, cells)
        self.findings = check_findings(rows, six)

        def t4(strategy: str) -> list[float]:
            return [float(r["T_total"]) for r in rows if r["layout"] == "paper-1" and r["strategy"] == strategy
                    and r["robots"] == 4 and r["finished"]]

        ind, coop = t4("individual"), t4("cooperative")
        self.decrease = (100.0 * (statistics.fmean(ind) - statistics.fmean(coop)) / statistics.fmean(ind)
                         if ind and coop else None)


def fit_sets(seeds: Any, sets: int, params: dict[str, str], jobs: int | None = None) -> list[SetFit]:
    """Runs the paper's grid (and the 6-robot extra runs) on each seed set and scores it.

    Raises :class:`~shelfrelay.ShelfrelayError` on a bad seed range, set count or parameter,
    before any run.
    """
    from shelfrelay.experiments import six_robot_grid
    from shelfrelay.experiments.grid import make_grid, parse_seeds
    from shelfrelay.experiments.runner import run_grid
    from shelfrelay.experiments.seedsets import seed_sets, set_label

    seed_list = parse_seeds(seeds, "invalid --seeds")
    grids = [make_grid(seeds=s, params=params) for s in seed_sets(seed_list, sets)]
    out = []
    for g in grids:
        rows = run_grid(g, jobs=jobs)
        extra = six_robot_grid(g)
        six = run_grid(extra, jobs=jobs) if extra is not None else []
        out.append(SetFit(set_label(list(g.seeds)), rows, six))
    return out


def tables(fits: Sequence[SetFit], findings: bool = True) -> str:
    """The two Markdown tables: the targets per seed set, then (``findings``) each finding's
    verdict per set."""
    t = [f.targets for f in fits]
    lines = [
        f"| seeds | cells within 15% (of {t[0].all_cells}) | one-robot cells within 5% (of {t[0].one_cells}) | "
        f"T_total cells within 15% (of {t[0].t_total_cells}) | mean abs. deviation, all cells | unfinished |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for f, g in zip(fits, t, strict=True):
        mad = "-" if g.mad_all is None else f"{g.mad_all:.1f}%"
        lines.append(f"| {f.label} | {g.all_15} | {g.one_5} | {g.t_total_15} | {mad} | "
                     f"{g.unfinished} of {g.runs} |")
    if not findings:
        return "\n".join(lines)
    lines.append("")
    lines.append("| finding | " + " | ".join(f.label for f in fits) + " |")
    lines.append("|---|" + "---|" * len(fits))
    for k, first in enumerate(fits[0].findings):
        row = [f.findings[k].status for f in fits]
        if first.key == "c1_4_thirty_percent":
            row = [s if f.decrease is None else f"{s} ({f.decrease:.1f}%)" for s, f in zip(row, fits, strict=True)]
        lines.append(f"| `{first.key}` | " + " | ".join(row) + " |")
    return "\n".join(lines)


def cells_table(fits: Sequence[SetFit]) -> str:
    """The Markdown table of the cells outside their band (15%, 5% for one robot) on at least one
    set: the cell, the paper's value, the band, the deviation on each set (bold where out), on how
    many sets it is out, and the entry of :data:`~shelfrelay.report.paper.UNREACHED` that lists it
    (its number and kind; "not listed" if none)."""
    from shelfrelay.report.paper import UNREACHED

    lines = ["| cell | paper | band | " + " | ".join(f.label for f in fits) + " | out | listed as |",
             "|---|---:|---:|" + "---:|" * len(fits) + "---:|---|"]
    for cells in zip(*(f.cells for f in fits), strict=True):
        c = cells[0]
        out = [not x.in_band for x in cells]
        if not any(out):
            continue
        devs = ["-" if x.deviation is None else (f"**{x.deviation:+.1f}%**" if o else f"{x.deviation:+.1f}%")
                for x, o in zip(cells, out, strict=True)]
        n = next((i for i, u in enumerate(UNREACHED) if c.key in u.keys), None)
        listed = "not listed" if n is None else f"{n + 1}: {UNREACHED[n].kind.lower()}"
        lines.append(f"| {c.metric} C{c.layout[-1]} {c.strategy} {c.robots} | {c.paper:g} | {c.band:g}% | "
                     + " | ".join(devs) + f" | {sum(out)} of {len(fits)} | {listed} |")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    """The command line (see ``--help``)."""
    ap = argparse.ArgumentParser(
        prog="python -m shelfrelay.experiments.fit",
        description="The paper's grid on several seed sets: the targets of the fit to Table 3 per set and "
        "each of the paper's findings with its verdict per set (a test at 95%), as Markdown tables.",
    )
    ap.add_argument("--seeds", default="1-10", help="the first seed set, e.g. 1-10 (default 1-10)")
    ap.add_argument("--sets", type=int, default=5, help="seed sets: the first, then the next sets of as many "
                    "seeds (default 5: 1-10, 11-20, ..., 41-50)")
    ap.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                    help="a model parameter for every run (repeatable)")
    ap.add_argument("--targets-only", action="store_true", help="print the targets table only, not the findings")
    ap.add_argument("--cells", action="store_true", help="print instead every cell outside its band (15%%, 5%% "
                    "for one robot) on some set, with its deviation per set and its entry in the list of cells no "
                    "reading reaches")
    ap.add_argument("--jobs", type=int, default=None, help="parallel workers (default: all cores)")
    args = ap.parse_args(argv)
    try:
        params = {}
        for p in args.param:
            k, sep, v = p.partition("=")
            if not sep or not k:
                raise ShelfrelayError(f"invalid --param {p!r}; allowed: NAME=VALUE")
            params[k] = v
        fits = fit_sets(args.seeds, args.sets, params, jobs=args.jobs)
    except ShelfrelayError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(cells_table(fits) if args.cells else tables(fits, findings=not args.targets_only))
    return 0


if __name__ == "__main__":
    sys.exit(main())
