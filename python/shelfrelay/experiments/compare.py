"""Compares one strategy against others cell by cell, with Welch's t-test:
``python -m shelfrelay.experiments.compare --help``.

For each layout and fleet size it runs every strategy on the same seeds and prints a markdown table:
the mean ``T_total`` of each strategy, the ratio of the tested strategy's mean to the best of the
strategies listed after it, and the verdict of Welch's two-sided test at 95% of "the tested
strategy's mean equals that best one's": ``better``, ``worse`` or ``n.s.`` (not significant).
``--tested K`` tests each of the first K strategies so (``adaptive,relay,individual,cooperative``
with ``--tested 2``: adaptive against the best of the other three, relay against the paper's two). A run that does not finish
counts with the steps it was given (its ``steps``) and is marked in the table.
"""

from __future__ import annotations

import argparse
import statistics
import sys
from collections.abc import Sequence
from typing import Any

import shelfrelay
from shelfrelay.report.stats import welch

__all__ = ["Cell", "compare", "main"]


class Cell:
    """One layout and fleet size: the ``T_total`` of every strategy on each seed (a run that did
    not finish counts its steps) and how many runs did not finish."""

    def __init__(self, layout: str, robots: int) -> None:
        self.layout, self.robots = layout, robots
        self.t: dict[str, list[float]] = {}
        self.unfinished: dict[str, int] = {}

    def add(self, strategy: str, result: Any) -> None:
        """Records one run's result."""
        t = result.t_total if result.t_total is not None else result.steps
        self.t.setdefault(strategy, []).append(float(t))
        self.unfinished[strategy] = self.unfinished.get(strategy, 0) + (result.t_total is None)

    def mean(self, strategy: str) -> float:
        """The mean ``T_total`` of ``strategy``."""
        return statistics.fmean(self.t[strategy])

    def verdict(self, tested: str, others: Sequence[str]) -> tuple[str, float, str]:
        """The best other strategy, the ratio of means and Welch's verdict (better/worse/n.s.)."""
        best = min(others, key=self.mean)
        a, b = self.t[tested], self.t[best]
        ratio = self.mean(tested) / self.mean(best)
        if a == b:
            return best, ratio, "n.s."
        c = welch(a, b)
        word = "n.s." if c.p >= 0.05 else ("better" if c.estimate < 0 else "worse")
        return best, ratio, word


def compare(
    layouts: Sequence[str],
    robots: Sequence[int],
    seeds: Sequence[int],
    strategies: Sequence[str],
    params: dict[str, Any],
) -> list[Cell]:
    """Runs every (layout, robots, strategy, seed) and returns the cells."""
    cells = []
    for layout in layouts:
        for n in robots:
            cell = Cell(layout, n)
            for s in strategies:
                for seed in seeds:
                    cell.add(s, shelfrelay.simulate(layout, s, n, seed, **params))
            cells.append(cell)
    return cells


def table(cells: Sequence[Cell], strategies: Sequence[str], tested: int = 1) -> str:
    """The markdown table: per cell the mean of each strategy (``*k`` after it: k runs did not
    finish), then each of the first ``tested`` strategies against the best of the strategies
    listed after it (its ratio of means and Welch's verdict)."""
    pairs = [(strategies[i], list(strategies[i + 1:])) for i in range(tested) if strategies[i + 1:]]
    head = ["layout", "robots", *strategies]
    for i, (t, _) in enumerate(pairs):
        head += [f"{t} / best {'other' if i == 0 else 'after it'}", "Welch 95%"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * 2 + "---:|" * (len(head) - 2)]
    for c in cells:
        row = [c.layout, str(c.robots)]
        for s in strategies:
            u = c.unfinished[s]
            row.append(f"{c.mean(s):.0f}" + (f" *{u}" if u else ""))
        for t, others in pairs:
            best, ratio, word = c.verdict(t, others)
            row += [f"{ratio:.2f} ({best})", word]
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)


def _range(text: str) -> list[int]:
    out: list[int] = []
    for part in text.split(","):
        lo, _, hi = part.partition("-")
        out += list(range(int(lo), int(hi or lo) + 1))
    return out


def main(argv: Sequence[str] | None = None) -> int:
    """The command line (see ``--help``)."""
    ap = argparse.ArgumentParser(
        prog="python -m shelfrelay.experiments.compare",
        description="Mean T_total of strategies cell by cell, the first against the best of the others "
        "(ratio of means, Welch's two-sided t-test at 95%).",
    )
    ap.add_argument("--layouts", default="paper-1,paper-2", help="layouts, comma-separated (default paper-1,paper-2)")
    ap.add_argument("--robots", default="1-5", help="fleet sizes, e.g. 1-5 or 5,10,20 (default 1-5)")
    ap.add_argument("--seeds", default="1-10", help="seeds, e.g. 1-10 or 11-20 (default 1-10)")
    ap.add_argument("--strategies", default="relay,individual,cooperative",
                    help="the tested strategy first, then the others (default relay,individual,cooperative)")
    ap.add_argument("--tested", type=int, default=1, metavar="K",
                    help="the first K strategies are each tested against the best of those listed after it "
                    "(default 1: the first against all the others)")
    ap.add_argument("--param", action="append", default=[], metavar="NAME=VALUE", help="a model parameter (repeatable)")
    args = ap.parse_args(argv)
    try:
        params = {}
        for p in args.param:
            k, sep, v = p.partition("=")
            if not sep:
                raise shelfrelay.ParameterError(f"invalid --param {p!r}; allowed: NAME=VALUE")
            params[k] = v
        robots, seeds = _range(args.robots), _range(args.seeds)
        strategies = [s for s in args.strategies.split(",") if s]
        if not 1 <= args.tested <= max(1, len(strategies) - 1):
            raise shelfrelay.ParameterError(
                f"invalid --tested {args.tested}; allowed: 1 to {max(1, len(strategies) - 1)} "
                f"(each tested strategy needs one listed after it)")
        cells = compare(args.layouts.split(","), robots, seeds, strategies, params)
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except shelfrelay.ShelfrelayError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(table(cells, strategies, args.tested))
    return 0


if __name__ == "__main__":
    sys.exit(main())
