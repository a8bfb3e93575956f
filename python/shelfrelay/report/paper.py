"""The paper's given values, and our results side by side with them.

``paper_table3.csv`` (shipped in this package) holds the paper's whole Table 3: T_total, TR and
TRtotal for both configurations, both strategies and 1-5 robots (60 cells; every TRtotal cell is
RN x TR, so 40 independent values). %EU has no table (only Figure 11): its cells are "not given".
:func:`paper_values` maps ``(metric, strategy, layout, robots)`` to the paper's value, with the
metric named as the column of ``results.csv`` (``T_total``, ``TR``, ``TRtotal``) and the layout as
ours (``paper-1``, ``paper-2``).

:func:`compare` gives, for every cell of a grid, our mean with its 95% confidence interval, the
paper's value, the deviation and whether the paper's value lies inside the interval;
:func:`targets` counts the cells that meet the reproduction's targets (every cell within 15%, the
one-robot cells within 5%). :data:`CONTRADICTIONS` lists where the paper's text and its Table 3
disagree, each with its size; :data:`UNREACHED` the cells of Table 3 that no reading of the text
brings within the targets, with the evidence.
"""

from __future__ import annotations

import csv
import functools
import io
from collections.abc import Sequence
from dataclasses import dataclass
from importlib import resources
from typing import Any

from shelfrelay.report.stats import Interval, mean_ci

__all__ = [
    "CONTRADICTIONS",
    "UNREACHED",
    "Cell",
    "Contradiction",
    "Unreached",
    "Targets",
    "compare",
    "paper_values",
    "targets",
]

#: Table 3's metric names -> the columns of ``results.csv``.
METRIC_COLUMN = {"T_total": "T_total", "TR": "TR", "TRtotal": "TRtotal"}
#: Table 3's configurations -> our layouts.
LAYOUT = {"1": "paper-1", "2": "paper-2"}
#: The metrics of the side-by-side table (results.csv columns), in the order of Table 3.
COMPARED = ["T_total", "TR", "TRtotal", "EU"]

Key = tuple[str, str, str, int]


@functools.cache
def paper_values() -> dict[Key, float]:
    """The cells of the paper's Table 3: ``(metric, strategy, layout, robots) -> value``,
    e.g. ``("T_total", "cooperative", "paper-1", 4) -> 1853.0``."""
    text = resources.files("shelfrelay.report").joinpath("paper_table3.csv").read_text(encoding="utf-8")
    out: dict[Key, float] = {}
    for row in csv.DictReader(io.StringIO(text)):
        key = (METRIC_COLUMN[row["metric"]], row["strategy"], LAYOUT[row["configuration"]], int(row["robots"]))
        out[key] = float(row["value"])
    return out


@dataclass(frozen=True)
class Cell:
    """One cell of the grid against the paper: our mean and 95% CI over the finished runs, the
    paper's value (``None``: not given), the deviation in % and whether the paper's value lies in
    our interval (``None`` when either is missing)."""

    metric: str
    layout: str
    strategy: str
    robots: int
    ours: Interval
    paper: float | None

    @property
    def deviation(self) -> float | None:
        """``100 * (ours - paper) / paper``, signed."""
        if self.paper is None or self.ours.mean is None:
            return None
        return 100.0 * (self.ours.mean - self.paper) / self.paper

    @property
    def inside(self) -> bool | None:
        """Whether the paper's value lies inside our 95% confidence interval."""
        return None if self.paper is None else self.ours.contains(self.paper)

    def within(self, percent: float) -> bool:
        """Whether the paper gives this cell and our mean is within ``percent`` % of it."""
        d = self.deviation
        return d is not None and abs(d) <= percent


def compare(rows: Sequence[dict[str, Any]], metrics: Sequence[str] = COMPARED) -> list[Cell]:
    """Every (metric, layout, strategy, robots) cell of the rows against the paper, in grid order
    (metric, then layout, strategy, robots). Unfinished runs are left out of the means."""
    paper = paper_values()
    groups: dict[tuple[str, str, int], list[dict[str, Any]]] = {}
    for r in rows:
        groups.setdefault((r["layout"], r["strategy"], r["robots"]), []).append(r)
    out = []
    for m in metrics:
        for lay, s, rn in groups:  # first appearance: the grid order
            vals = [r[m] for r in groups[(lay, s, rn)] if r["finished"] and r[m] is not None]
            out.append(Cell(m, lay, s, rn, mean_ci(vals), paper.get((m, s, lay, rn))))
    return out


@dataclass(frozen=True)
class Targets:
    """The reproduction's targets, counted over the cells the paper gives (and present in the
    grid): every cell within 15% (``all_15`` of ``all_cells``), the one-robot cells within 5%
    (``one_5`` of ``one_cells``: T_total, TR and TRtotal), and the same split by metric."""

    t_total_15: int
    t_total_cells: int
    one_t_total_5: int
    one_t_total_cells: int
    one_tr_5: int
    one_tr_cells: int
    mad_t_total: float | None
    mad_all: float | None
    all_cells: int
    unfinished: int
    jams: int
    runs: int
    all_15: int = 0
    one_5: int = 0
    one_cells: int = 0

    def lines(self) -> list[str]:
        """One compact line per target."""
        def pct(v: float | None) -> str:
            return "-" if v is None else f"{v:.1f}%"

        return [
            f"cells within 15% of the paper: {self.all_15} of {self.all_cells}",
            f"one-robot cells within 5%: {self.one_5} of {self.one_cells} (T_total, TR, TRtotal)",
            f"T_total cells within 15% of the paper: {self.t_total_15} of {self.t_total_cells}",
            f"one-robot T_total cells within 5%: {self.one_t_total_5} of {self.one_t_total_cells}",
            f"one-robot TR cells within 5%: {self.one_tr_5} of {self.one_tr_cells}",
            f"mean absolute deviation: {pct(self.mad_t_total)} over the {self.t_total_cells} T_total cells, "
            f"{pct(self.mad_all)} over all {self.all_cells} given cells",
            f"unfinished runs: {self.unfinished} of {self.runs} ({self.jams} jammed)",
        ]


def _mad(cells: Sequence[Cell]) -> float | None:
    devs = [abs(c.deviation) for c in cells if c.deviation is not None]
    return sum(devs) / len(devs) if devs else None


def targets(rows: Sequence[dict[str, Any]], cells: Sequence[Cell] | None = None) -> Targets:
    """Counts the targets: every given cell within 15%, the one-robot cells within 5% (all of
    them, and T_total and TR apart), the T_total cells within 15%, the mean absolute deviation
    (over the given cells that have a finished run) and the unfinished runs. A given cell without
    a finished run counts as not within."""
    cells = compare(rows) if cells is None else cells
    given = [c for c in cells if c.paper is not None]
    tt = [c for c in given if c.metric == "T_total"]
    one_tt = [c for c in tt if c.robots == 1]
    one_tr = [c for c in given if c.metric == "TR" and c.robots == 1]
    one = [c for c in given if c.robots == 1]
    return Targets(
        t_total_15=sum(c.within(15) for c in tt),
        t_total_cells=len(tt),
        one_t_total_5=sum(c.within(5) for c in one_tt),
        one_t_total_cells=len(one_tt),
        one_tr_5=sum(c.within(5) for c in one_tr),
        one_tr_cells=len(one_tr),
        mad_t_total=_mad(tt),
        mad_all=_mad(given),
        all_cells=len(given),
        unfinished=sum(1 for r in rows if not r["finished"]),
        jams=sum(1 for r in rows if r.get("outcome") == "jam"),
        runs=len(rows),
        all_15=sum(c.within(15) for c in given),
        one_5=sum(c.within(5) for c in one),
        one_cells=len(one),
    )


@dataclass(frozen=True)
class Contradiction:
    """Where the paper's text and its Table 3 disagree: the text (quoted), what the table has, and
    the size of the disagreement."""

    text: str
    other: str
    size: str

    def line(self) -> str:
        """``The text says ...; but Table 3 ... (size: ...)``."""
        return f"{self.text}; but {self.other} (size: {self.size})."


#: The places where the paper's text contradicts its own Table 3, each with its size (a test
#: recomputes every number from ``paper_table3.csv``). Not listed: "cooperative needs at least 4
#: robots to beat individual on TRtotal in Configuration 2", which Table 3 misses by 1.0% at 3
#: robots (2592 against 2619), a gap no 10-run mean can tell from a tie.
CONTRADICTIONS = [
    Contradiction(
        "The text says a small number of robots in Configuration 1 gives a shorter total time for "
        'the individual strategy ("small number of robots in Configuration 1 results in shorter '
        'total time for the independent strategy")',
        "Table 3 has cooperative faster at every robot count of Configuration 1 (T_total Coop vs "
        "Ind: 4621 vs 5145, 2961 vs 3441, 2364 vs 3000, 1853 vs 2756, 1957 vs 2820 for 1-5 robots)",
        "cooperative 10.2% lower with 1 robot and 13.9% lower with 2",
    ),
    Contradiction(
        'The text says individual is faster with 5 robots in Configuration 2 ("for 5 robots Ttotal '
        'time is smaller if robots work in the independent mode")',
        "Table 3 has T_total 3134 (Ind) against 2736 (Coop) with 5 robots",
        "cooperative 12.7% lower",
    ),
]


@dataclass(frozen=True)
class Unreached:
    """Cells of Table 3 that no reading of the text brings within the targets: which cells and by
    how much (``cells``), what the paper's own numbers show (``paper``) and the evidence that no
    reading of the text reaches them (``evidence``, naming the command that shows it)."""

    cells: str
    paper: str
    evidence: str

    def line(self) -> str:
        """``cells: the paper ...; evidence``."""
        return f"{self.cells}: {self.paper}. {self.evidence}."


#: The cells no reading of the text reaches, with the evidence (``shelfrelay readings --seeds S``
#: for the seed sets 1-10, 11-20, 21-30, 31-40 and 41-50 shows every alternative's effect on every
#: cell in ``cells.csv``; the paper's numbers are recomputed from ``paper_table3.csv`` by a test).
UNREACHED = [
    Unreached(
        "TR and TRtotal with 5 robots: Configuration 1 individual 35-38% and cooperative 36-42% below the "
        "paper on every seed set, Configuration 2 individual 13-18% below (out on 4 of 5 sets) and "
        "cooperative 12-16% below (out on 2 of 5)",
        "the paper's TR rises from 4 to 5 robots in every series (Configuration 1 Ind 906 -> 1198, "
        "+32.2%; Coop 531 -> 671, +26.4%; Configuration 2 Ind 875 -> 1041, +19.0%; Coop 708 -> 787, "
        "+11.2%) while its T_total barely moves or rises (Configuration 1 Ind 2756 -> 2820, Coop "
        "1853 -> 1957): the fifth robot adds 2366, 1231, 1705 and 1103 moves to TRtotal and no speed",
        "Ours falls from 4 to 5 robots under every reading offered (shelfrelay readings --seeds 1-10 "
        "--sets 5, every alternative, the text's withdrawal and return to each robot's own parking "
        "place included); no sentence of the text gives a fifth robot extra moves, and "
        "the text has the cooperative robots of Configuration 1 one per alley (\"only 5 corridors "
        "are available for the robots working in a cooperative mode\"), so the fifth works an alley "
        "of its own",
    ),
    Unreached(
        "Cooperative, 1 robot: T_total 14% (Configuration 1) and 13% (Configuration 2) below the "
        "paper, TR 7-10% above, on every seed set (within 15%, not within 5%)",
        "a lone robot never waits, so these cells are geometry and cost alone; the paper's "
        "individual robot matches ours within 1% (T_total 5145, TR 1156 in Configuration 1)",
        "The paper's lone cooperative robot takes about 4.3 steps more per pick than ours in both "
        "configurations, about half a handling edge ((gp + gm)/2 = 4.5), while the text gives one "
        "handling cost for every pick and drop of both strategies (\"cargo handling = 9 (where "
        "positioning gp = 5 and manipulation gm = 4)\"): no reading of the text adds a cost to "
        "cooperative handling only; the one sentence on the cost of cooperating counts operations, not "
        "their cost (\"requires the available robot to perform unnecessary drop and pick operations\", "
        "which the model does). Of the readings of how a cooperative robot chooses, coop_hold = task "
        "doubles the time and coop_pick = nearest shortens it (shelfrelay readings)",
    ),
    Unreached(
        "Individual, Configuration 2, 3-5 robots: T_total 16-36% above the paper on every seed set "
        "(2 robots, out under the defaults too, is reached by the reading occupied_cost = plans)",
        "the paper's individual robots in Configuration 2 gain 13.0% from 2 to 3 robots and 3.4% and "
        "1.2% more with 4 and 5 (T_total 3776 -> 3285 -> 3172 -> 3134), the same 2-robot speed-up as "
        "in Configuration 1 (T(2)/T(1) 0.669 there, 0.667 here)",
        "Plans that price each occupied track at the mean of the wait there (occupied_cost = plans, "
        "the text's \"counter set to random number of cycles that immobilizes robot\") bring 2 robots "
        "from 27-37% above to 4-9% above, and leave 3 robots 15-25%, 4 robots 18-24% and 5 robots "
        "16-21% above; keeping every plan out of occupied tracks makes 3-5 robots worse (39-52% "
        "above); the time goes to meetings and detours in the one-lane alleys of the long, low "
        "Configuration 2 and to waits at the alley ends (shelfrelay readings --seeds 1-10 --sets 5 "
        "--only occupied_cost)",
    ),
]
