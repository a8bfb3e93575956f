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
brings within the targets, with the evidence (:func:`unreached_lines` gives them for a report, with
each cell outside its band on that run, and any such cell no entry lists).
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
    "INCONSISTENT",
    "MISSED",
    "UNREACHED",
    "Cell",
    "Contradiction",
    "Unreached",
    "Targets",
    "compare",
    "band_of",
    "paper_values",
    "targets",
    "unlisted",
    "unreached_lines",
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

    @property
    def key(self) -> Key:
        """``(metric, strategy, layout, robots)``, the key of :func:`paper_values`."""
        return (self.metric, self.strategy, self.layout, self.robots)

    @property
    def band(self) -> float:
        """The target's band in %: 5 for a one-robot cell, 15 for the others."""
        return band_of(self.robots)

    @property
    def in_band(self) -> bool:
        """Whether the paper gives this cell and our mean is within its band (:attr:`band`)."""
        return self.within(self.band)


def band_of(robots: int) -> float:
    """The target's band in % for a cell of ``robots`` robots: 5 for one robot, else 15."""
    return 5.0 if robots == 1 else 15.0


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
    """Cells of Table 3 that the defaults leave outside their band (15%, 5% for one robot) on some
    seed set and that no reading of the text brings inside without contradicting the text or
    pushing other cells out: its ``kind`` (:data:`INCONSISTENT`: the paper's own numbers or text
    are at odds with these cells; :data:`MISSED`: the model misses them), which cells (``keys``,
    ``(metric, strategy, layout, robots)`` as :func:`paper_values`; ``cells`` says which and by how
    much), what the paper's own numbers show (``paper``) and the evidence that no reading reaches
    them (``evidence``, naming the command that shows it)."""

    kind: str
    keys: tuple[Key, ...]
    cells: str
    paper: str
    evidence: str

    def line(self) -> str:
        """``kind. cells: the paper ...; evidence``."""
        return f"{self.kind}. {self.cells}: {self.paper}. {self.evidence}."


#: :attr:`Unreached.kind` of cells at odds with the paper's own numbers or text.
INCONSISTENT = "Inconsistency of the paper"
#: :attr:`Unreached.kind` of cells the model misses under every reading the text allows.
MISSED = "Missed by the model"


def _keys(metrics: str, strategy: str, layout: str, robots: Sequence[int]) -> tuple[Key, ...]:
    return tuple((m, strategy, layout, rn) for m in metrics.split() for rn in robots)


#: The cells outside their band with the defaults on some seed set that no reading of the text
#: reaches, with the evidence. ``shelfrelay readings --seeds 1-10 --sets 5`` shows, per cell outside
#: its band, on how many sets it is out, which alternatives bring it inside on every set and which
#: cells each of those pushes out (``sets.md``, ``cells-out.csv``); the figures quoted are of that
#: command on seeds 1-50 (main 2fca4c4), the paper's numbers are recomputed from ``paper_table3.csv``
#: by a test, and a test fails when the reproduce run puts a cell outside its band that no entry lists.
UNREACHED = [
    Unreached(
        INCONSISTENT,
        _keys("TR TRtotal", "individual", "paper-1", [5]) + _keys("TR TRtotal", "cooperative", "paper-1", [5])
        + _keys("TR TRtotal", "individual", "paper-2", [5]) + _keys("TR TRtotal", "cooperative", "paper-2", [5])
        + _keys("T_total", "cooperative", "paper-1", [5]),
        "Five robots: TR and TRtotal, Configuration 1 individual 33-36% and cooperative 35-41% below the "
        "paper on every seed set, Configuration 2 individual 15-20% below (out on 4 of 5 sets) and "
        "cooperative 12-16% below (out on 2 of 5); T_total of Configuration 1 cooperative 5-18% below "
        "(out on 1 of 5)",
        "the paper's TR rises from 4 to 5 robots in every series (Configuration 1 Ind 906 -> 1198, "
        "+32.2%; Coop 531 -> 671, +26.4%; Configuration 2 Ind 875 -> 1041, +19.0%; Coop 708 -> 787, "
        "+11.2%) while its T_total barely moves or rises (Configuration 1 Ind 2756 -> 2820, Coop "
        "1853 -> 1957): the fifth robot adds 2366, 1231, 1705 and 1103 moves to TRtotal and no speed",
        "Our TR from 4 to 5 robots, on any seed set under any reading offered: Configuration 1 "
        "individual at most +13.3% (withdraw length 1-2, which puts 13 other cells out), cooperative "
        "always falling (by 15-27% under the defaults); Configuration 2 individual at most +6.9%, "
        "cooperative at most +14.2% (withdraw_after = 0 on one set, 8 cells out; else at most +0.3%). "
        "The readings that bring "
        "one of these cells inside on every set push others out: Configuration 2 individual TR by "
        "tr_count = ops (10 cells out), parking = depot (4) or withdrawal = deadlock (19); Configuration 2 "
        "cooperative TR by tr_count = ops, replan_avoid = blocked (2: T_total Configuration 1 cooperative "
        "4 and individual 5) or withdrawal = deadlock; Configuration 1 cooperative T_total by "
        "replan_avoid = blocked, withdraw_after = 2, withdraw length 1-5 or occupied_cost = all (2 to 6 "
        "out); none brings a Configuration 1 TR cell inside (shelfrelay readings --seeds 1-10 --sets 5, "
        "the text's withdrawal and the return to each robot's own parking place included). No sentence "
        "of the text gives a fifth robot extra moves, and the text has the cooperative robots of "
        "Configuration 1 one per alley (\"only 5 corridors are available for the robots working in a "
        "cooperative mode\"), so the fifth works an alley of its own",
    ),
    Unreached(
        INCONSISTENT,
        _keys("T_total TR TRtotal", "cooperative", "paper-1", [1]) + _keys("T_total TR TRtotal", "cooperative",
                                                                            "paper-2", [1]),
        "Cooperative, 1 robot: T_total 14% (Configuration 1) and 13% (Configuration 2) below the "
        "paper, TR and TRtotal 7-10% above, on every seed set (within 15%, not within 5%)",
        "a lone robot never waits, so these cells are geometry and cost alone; the paper's "
        "individual robot matches ours within 1% (T_total 5145, TR 1156 in Configuration 1): the paper's "
        "lone cooperative robot takes more time than ours with fewer moves",
        "The paper's lone cooperative robot takes about 4.3 steps more per pick than ours in both "
        "configurations, about half a handling edge ((gp + gm)/2 = 4.5), while the text gives one "
        "handling cost for every pick and drop of both strategies (\"cargo handling = 9 (where "
        "positioning gp = 5 and manipulation gm = 4)\"; \"the edge value is set to average of those two "
        "time measures as (gp + gm)/2\"): no reading of the text adds a cost to cooperative handling "
        "only; the one sentence on the cost of cooperating counts operations, not their cost (\"requires "
        "the available robot to perform unnecessary drop and pick operations\", which the model does). "
        "Of the readings of how a cooperative robot chooses, coop_hold = task doubles the time and "
        "coop_pick = nearest shortens it further (T_total 18% and 15% below) while bringing TR of "
        "Configuration 2 within 5% and pushing 4 cells of Configuration 1 out (shelfrelay readings)",
    ),
    Unreached(
        INCONSISTENT,
        _keys("T_total", "individual", "paper-2", [1]),
        "Individual, Configuration 2, 1 robot: T_total 7.4-7.8% above the paper on every seed set "
        "(within 15%, not within 5%)",
        "the paper's lone individual robot of Configuration 2 (T_total 5657, TR 1443) is what ours does "
        "with 7 destinations, one per row as the 12 of Configuration 1 are one per row of its 12 rows",
        "With 7 destinations (shelfrelay readings, C2 destinations = 7) the cell is 2.9-4.3% above and "
        "its TR within 0.4% of 1443 on every seed set, and no cell goes out; but the text names 6 "
        "(\"12 in setup 1 and 6 in setup 2\"), so reaching the cell contradicts the text",
    ),
    Unreached(
        MISSED,
        _keys("T_total", "individual", "paper-2", [2, 3, 4, 5]) + _keys("TR TRtotal", "individual", "paper-2", [2, 3]),
        "Individual, Configuration 2, 2-5 robots: T_total 14-38% above the paper (2-4 robots out on every "
        "seed set, 5 robots on 4 of 5), TR and TRtotal with 2 robots 10-19% above (out on 2 of 5) and "
        "with 3 robots 6-16% above (out on 1 of 5)",
        "the paper's individual robots in Configuration 2 gain 13.0% from 2 to 3 robots and 3.4% and "
        "1.2% more with 4 and 5 (T_total 3776 -> 3285 -> 3172 -> 3134), the same 2-robot speed-up as "
        "in Configuration 1 (T(2)/T(1) 0.669 there, 0.667 here)",
        "Plans that price each occupied track at the mean of the wait there (occupied_cost = plans, "
        "the text's \"counter set to random number of cycles that immobilizes robot\") bring 2 robots "
        "to 4-9% above and TR with 2 and 3 robots inside on every set, but put TR and TRtotal of "
        "Configuration 1 individual 4 robots out (11-19% below) and leave 3 robots 17-26%, 4 robots 17-22% "
        "and 5 robots 14-19% above (TR with 2 and 3 robots also comes inside under 5 to 9 other readings, "
        "each putting 2 to 20 cells out, and with 3 robots under 7 destinations, which the text "
        "contradicts); that reading is not the default (docs/model.md, \"Where a default is "
        "the model's\"); keeping every plan out of occupied tracks makes 3-5 robots worse (39-52% "
        "above); the time goes to meetings and detours in the one-lane alleys of the long, low "
        "Configuration 2 and to waits at the alley ends (shelfrelay readings --seeds 1-10 --sets 5)",
    ),
    Unreached(
        MISSED,
        _keys("T_total", "individual", "paper-1", [3, 4]),
        "Individual, Configuration 1, 3-4 robots: T_total 7-15% above the paper with 3 robots (out on 1 "
        "of 5 seed sets: +15.02% on seeds 1-10) and 14-18% with 4 (out on 3 of 5)",
        "the paper's individual robots of Configuration 1 make more moves each as they get faster (TR "
        "867 -> 887 -> 906 with 2 -> 3 -> 4 robots, T_total 3441 -> 3000 -> 2756)",
        "Every reading that brings 4 robots inside on every set puts TR and TRtotal with 4 robots out: "
        "zone_control = off (beyond the paper, needed by the crowds; T_total 1-8% above, TR 18-23% "
        "below), occupied_cost = plans (T_total 5-15% above, TR 11-19% below), boxed_replan = wait "
        "(9-14% above, TR 12-17% below); our faster runs make fewer moves per robot, the paper's more. "
        "3 robots, out by 0.02 points on one set, come inside under zone_control = off, occupied_cost = "
        "plans or withdraw_away = destination (the text's \"drives away from its destination\", which "
        "puts T_total of Configuration 1 cooperative 4 robots out and jams a run the default finishes) "
        "(shelfrelay readings --seeds 1-10 --sets 5)",
    ),
    Unreached(
        MISSED,
        _keys("T_total", "cooperative", "paper-2", [4, 5]),
        "Cooperative, Configuration 2, 4-5 robots: T_total 13-22% above the paper with 4 robots and "
        "11-18% with 5 (each out on 3 of 5 seed sets)",
        "the paper's cooperative robots of Configuration 2 gain 21.8% from 3 to 4 robots and 7.1% more "
        "with 5 (T_total 3764 -> 2944 -> 2736)",
        "Only zone_control = off, a rule beyond the paper that the crowds need, brings 5 robots inside "
        "on every set (10-14% above), putting TR and TRtotal of Configuration 1 individual 3-4 robots out; "
        "no reading brings 4 robots inside on every set (zone_control = off and occupied_cost = plans: "
        "out on 2 of 5) (shelfrelay readings --seeds 1-10 --sets 5)",
    ),
]


def unlisted(cells: Sequence[Cell]) -> list[Cell]:
    """The given cells outside their band (:attr:`Cell.in_band`) that no entry of
    :data:`UNREACHED` lists."""
    listed = {k for u in UNREACHED for k in u.keys}
    return [c for c in cells if c.paper is not None and not c.in_band and c.key not in listed]


def unreached_lines(cells: Sequence[Cell]) -> list[str]:
    """The report's lines on the cells no reading reaches: each entry of :data:`UNREACHED` with its
    cells outside their band on this run (deviation in %), then the cells outside their band that
    no entry lists, if any."""
    out = []
    for u in UNREACHED:
        here = [c for c in cells if c.key in u.keys and c.paper is not None and not c.in_band]
        shown = ", ".join(f"{c.metric} C{c.layout[-1]} {c.strategy} {c.robots} {c.deviation:+.1f}%"
                          if c.deviation is not None else f"{c.metric} C{c.layout[-1]} {c.strategy} {c.robots} "
                          "(no finished run)" for c in here)
        out.append(f"{u.line()} On this run outside their band: {shown or 'none'}.")
    missing = unlisted(cells)
    if missing:
        out.append("Outside their band on this run and listed above by no entry: " + ", ".join(
            f"{c.metric} C{c.layout[-1]} {c.strategy} {c.robots}" for c in missing) + ".")
    return out
