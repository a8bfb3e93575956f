"""The summary table: the shape of the paper's Table 3 (``T_total``, ``TR``, ``TRtotal``, ``%EU``
for Ind and Coop, one row per robot count ``RN``), one table per layout and parameter setting.

Each cell is the mean over the finished runs, the sample standard deviation and the number of
runs, e.g. ``1653 ± 120 (n=10)``. Runs that hit their step budget are left out of the means and
counted in the ``unfinished`` column. The same :class:`Section` objects render as Markdown, HTML
and a rich table, so the three never disagree.

:func:`comparison_sections` are the side-by-side tables of the reproduce report (ours with a 95%
confidence interval against the paper's Table 3, one per metric), and :func:`paper_markdown` the
part of ``table.md`` that faces the paper (targets, those tables, the paper's contradictions).
"""

from __future__ import annotations

import html
import statistics
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from shelfrelay.experiments.grid import display_name, short_strategy
from shelfrelay.report.paper import CONTRADICTIONS, Cell, Targets, unreached_lines

__all__ = [
    "METRICS",
    "Section",
    "Stat",
    "comparison_sections",
    "format_cell",
    "group_key",
    "paper_markdown",
    "sections",
    "stat",
    "to_html",
    "to_markdown",
    "to_rich",
]


@dataclass(frozen=True)
class Metric:
    """A metric of the table and figures: its results.csv column, the paper's name, its unit."""

    column: str
    label: str
    unit: str
    decimals: int
    what: str


#: The paper's four quantities, in the order of Table 3 and Figures 8-11.
METRICS = [
    Metric("T_total", "T_total", "steps", 0, "steps until every cargo was delivered"),
    Metric("TR", "TR", "moves", 0, "mean moves per robot: MOVEs + 2 per pick or drop (tr_count)"),
    Metric("TRtotal", "TRtotal", "moves", 0, "moves of all robots (tr_count)"),
    Metric("EU", "%EU", "%", 1, "share of the moves made without cargo"),
]


@dataclass(frozen=True)
class Stat:
    """Mean, sample standard deviation (``None`` below 2 runs) and number of finished runs."""

    mean: float | None
    sd: float | None
    n: int


def stat(values: Sequence[float]) -> Stat:
    """The :class:`Stat` of some values (the finished runs' values of one metric)."""
    vals = [float(v) for v in values]
    if not vals:
        return Stat(None, None, 0)
    return Stat(statistics.fmean(vals), statistics.stdev(vals) if len(vals) > 1 else None, len(vals))


def format_cell(s: Stat, decimals: int) -> str:
    """``"1653 ± 120 (n=10)"``; ``"1653 (n=1)"`` for one run; ``"- (n=0)"`` for none."""
    if s.mean is None:
        return "- (n=0)"
    if s.sd is None:
        return f"{s.mean:.{decimals}f} (n={s.n})"
    return f"{s.mean:.{decimals}f} ± {s.sd:.{decimals}f} (n={s.n})"


#: How an unfinished run's ``outcome`` reads in a table.
OUTCOME_WORDS = {"jam": "jam", "livelock": "livelock", "step_budget": "step budget"}


def outcomes_of(unfinished: Sequence[dict[str, Any]]) -> str:
    """`` (2 jam, 1 step budget)`` for some unfinished runs, ``""`` for none."""
    counts: dict[str, int] = {}
    for r in unfinished:
        word = OUTCOME_WORDS.get(str(r.get("outcome")), str(r.get("outcome")))
        counts[word] = counts.get(word, 0) + 1
    return f" ({', '.join(f'{n} {w}' for w, n in counts.items())})" if counts else ""


def summary_rows(rows: Sequence[dict[str, Any]], params: Sequence[str] | None = None) -> list[dict[str, Any]]:
    """One row per (layout, parameter setting, strategy, robots): the runs, the finished runs, and
    for each metric of the table the mean, the sample standard deviation and the 95% confidence
    interval of the mean over the finished runs (``summary.csv``)."""
    from shelfrelay.report.stats import mean_ci

    pcols = param_columns_of(rows, params)
    groups: dict[tuple[Any, ...], list[dict[str, Any]]] = {}
    for r in rows:
        groups.setdefault((r["layout"], *(r[p] for p in pcols), r["strategy"], r["robots"]), []).append(r)
    out = []
    for key, runs in groups.items():
        done = [r for r in runs if r["finished"]]
        # The identity columns in the order of results.csv: layout, strategy, robots, parameters.
        row: dict[str, Any] = {"layout": key[0], "strategy": key[-2], "robots": key[-1],
                               **dict(zip(pcols, key[1:-2], strict=True)), "runs": len(runs), "n": len(done),
                               "unfinished": len(runs) - len(done)}
        for m in METRICS:
            vals = [float(r[m.column]) for r in done]
            ci = mean_ci(vals)
            row[f"{m.column}_mean"] = ci.mean
            row[f"{m.column}_sd"] = statistics.stdev(vals) if len(vals) > 1 else None
            row[f"{m.column}_ci_low"] = ci.low
            row[f"{m.column}_ci_high"] = ci.high
        out.append(row)
    return out


def param_columns_of(rows: Sequence[dict[str, Any]], known: Sequence[str] | None = None) -> list[str]:
    """The parameter columns of result rows (every column that is not an id or a metric)."""
    from shelfrelay.experiments.runner import ID_COLUMNS, METRIC_COLUMNS

    if known is not None:
        return list(known)
    if not rows:
        return []
    fixed = set(ID_COLUMNS) | set(METRIC_COLUMNS)
    return [c for c in rows[0] if c not in fixed]


def group_key(row: dict[str, Any], params: Sequence[str]) -> tuple[Any, ...]:
    """``(layout, parameter values...)``: the rows of one table."""
    return (row["layout"], *(row[p] for p in params))


@dataclass
class Section:
    """One table: a heading, the column names, the rows of cell texts, and a note below it."""

    heading: str
    header: list[str]
    rows: list[list[str]]
    note: str
    layout: str
    params: dict[str, Any]
    left: int = 1  # the first ``left`` columns are text (left-aligned)


def sections(rows: Sequence[dict[str, Any]], params: Sequence[str] | None = None) -> list[Section]:
    """The tables of a set of result rows: one per layout and parameter setting, in grid order."""
    pcols = param_columns_of(rows, params)
    groups: dict[tuple[Any, ...], list[dict[str, Any]]] = {}
    for r in rows:
        groups.setdefault(group_key(r, pcols), []).append(r)
    out = []
    for key, grows in groups.items():
        layout = key[0]
        setting = dict(zip(pcols, key[1:], strict=True))
        strategies = list(dict.fromkeys(r["strategy"] for r in grows))
        robots = sorted({r["robots"] for r in grows})
        header = ["RN"] + [f"{m.label} {short_strategy(s)}" for m in METRICS for s in strategies]
        header.append("unfinished")
        body = []
        total_unfinished = 0
        for rn in robots:
            cells = [str(rn)]
            for m in METRICS:
                for s in strategies:
                    runs = [r for r in grows if r["robots"] == rn and r["strategy"] == s]
                    cells.append(format_cell(stat([r[m.column] for r in runs if r["finished"]]), m.decimals))
            parts = []
            for s in strategies:
                runs = [r for r in grows if r["robots"] == rn and r["strategy"] == s]
                bad = [r for r in runs if not r["finished"]]
                total_unfinished += len(bad)
                parts.append(f"{short_strategy(s)} {len(bad)}/{len(runs)}{outcomes_of(bad)}")
            cells.append(", ".join(parts))
            body.append(cells)
        heading = display_name(layout)
        if setting:
            heading += ", " + ", ".join(f"{k}={v}" for k, v in setting.items())
        note = (
            "Each cell: mean ± sample standard deviation (n = number of finished runs). "
            "Unfinished runs (a jam, or the step budget ran out) are excluded from the means and "
            "counted in the 'unfinished' column (unfinished/all runs, with their outcomes): "
            f"{total_unfinished} unfinished in this table."
        )
        out.append(Section(heading, header, body, note, layout, setting))
    return out


def to_markdown(secs: Sequence[Section], title: str = "Results") -> str:
    """The tables as a Markdown document."""
    lines = [f"# {title}", ""]
    lines.append(
        "Shape of the paper's Table 3: " + "; ".join(f"{m.label} ({m.unit}, {m.what})" for m in METRICS)
        + ". Ind = individual strategy, Coop = cooperative strategy, RN = number of robots."
    )
    lines.append("")
    for s in secs:
        lines += [f"## {s.heading}", "", *_md_table(s), "", s.note, ""]
    return "\n".join(lines)


def _md_table(s: Section) -> list[str]:
    """A section's table as Markdown lines (numbers right-aligned, the first column left)."""
    lines = ["| " + " | ".join(s.header) + " |"]
    lines.append("|" + "|".join("---:" if i >= s.left else "---" for i in range(len(s.header))) + "|")
    lines += ["| " + " | ".join(row) + " |" for row in s.rows]
    return lines


def comparison_sections(cells: Sequence[Cell]) -> list[Section]:
    """The side-by-side tables, one per metric: every cell of the grid with our mean and 95% CI,
    the paper's value ("not given" where Table 3 has none), the deviation and whether the paper's
    value lies inside our interval."""
    out = []
    for m in METRICS:
        mine = [c for c in cells if c.metric == m.column]
        if not mine:
            continue
        body = []
        for c in mine:
            i, dec = c.ours, m.decimals
            ci = "-" if i.low is None or i.high is None else f"[{i.low:.{dec}f}, {i.high:.{dec}f}]"
            dev = c.deviation
            inside = {True: "yes", False: "no", None: "-"}[c.inside]
            body.append([
                c.layout, short_strategy(c.strategy), str(c.robots),
                "-" if i.mean is None else f"{i.mean:.{dec}f}", ci, str(i.n),
                "not given" if c.paper is None else f"{c.paper:.{dec}f}",
                "-" if dev is None else f"{dev:+.1f}%", inside,
            ])
        given = [c for c in mine if c.paper is not None]
        inside_n = sum(1 for c in given if c.inside)
        note = (f"{len(given)} of {len(mine)} cells given by the paper; the paper's value lies inside our "
                f"95% CI in {inside_n} of them. " + COMPARISON_NOTE)
        out.append(Section(f"{m.label} ({FIGURE_OF[m.column]}): ours against the paper's Table 3",
                           COMPARISON_HEADER, body, note, "", {}, left=3))
    return out


#: The columns of the side-by-side tables.
COMPARISON_HEADER = ["layout", "strategy", "RN", "ours (mean)", "95% CI", "n", "paper", "deviation",
                     "paper inside CI"]
COMPARISON_NOTE = (
    "ours: the mean over the finished runs and the 95% confidence interval of the mean "
    "(mean ± t_{0.975,n-1}·sd/√n; none with fewer than 2 runs); paper: Table 3 (not given: a cell "
    "the paper's table does not have, every %EU cell); deviation: (ours - paper) / paper."
)
FIGURE_OF = {"T_total": "Figure 8", "TR": "Figure 9", "TRtotal": "Figure 10", "EU": "Figure 11"}


#: The heading of the cells no reading of the text reaches (table.md and report.html).
UNREACHED_HEADING = ("Cells of Table 3 no reading of the text reaches: inconsistencies of the paper, and cells the "
                     "model misses")


def paper_markdown(cells: Sequence[Cell], goals: Targets) -> str:
    """The Markdown sections of the reproduce report that face the paper: the targets, the
    side-by-side tables, where the paper contradicts itself and the cells no reading reaches (with
    those outside their band on this run)."""
    lines = ["## Targets against the paper's Table 3", "", *(f"- {t}" for t in goals.lines()), ""]
    for s in comparison_sections(cells):
        lines += [f"## {s.heading}", "", *_md_table(s), "", s.note, ""]
    lines += ["## Where the paper contradicts itself", ""]
    lines += [f"- {c.line()}" for c in CONTRADICTIONS]
    lines += ["", f"## {UNREACHED_HEADING}", ""]
    lines += [f"- {u}" for u in unreached_lines(cells)]
    lines.append("")
    return "\n".join(lines)


def to_html(secs: Sequence[Section]) -> str:
    """The tables as HTML fragments (a heading, a ``<table>`` and its note each)."""
    parts = []
    for s in secs:
        head = "".join(f"<th>{html.escape(h)}</th>" for h in s.header)
        body = "".join(
            "<tr>" + "".join(
                f'<td class="text">{html.escape(c)}</td>' if 0 < i < s.left else f"<td>{html.escape(c)}</td>"
                for i, c in enumerate(row)
            ) + "</tr>"
            for row in s.rows
        )
        parts.append(
            f"<h3>{html.escape(s.heading)}</h3>\n<table><thead><tr>{head}</tr></thead>"
            f"<tbody>{body}</tbody></table>\n<p class=\"note\">{html.escape(s.note)}</p>"
        )
    return "\n".join(parts)


def to_rich(secs: Sequence[Section], width: int = 80) -> list[Any]:
    """The tables as ``rich.table.Table`` objects for a terminal ``width`` columns wide.

    A table too wide for it is split into several, each repeating the key columns (the first
    ``left`` ones) with as many of the others as fit; a cell is never cut or wrapped. Each
    section's note follows its tables as text."""
    from rich.table import Table
    from rich.text import Text

    out: list[Any] = []
    for s in secs:
        widths = [max([len(h), *(len(r[i]) for r in s.rows)]) for i, h in enumerate(s.header)]
        budget = width - 1 - sum(widths[i] + 3 for i in range(s.left))
        groups: list[list[int]] = [[]]
        used = 0
        for i in range(s.left, len(s.header)):
            if groups[-1] and used + widths[i] + 3 > budget:
                groups.append([])
                used = 0
            groups[-1].append(i)
            used += widths[i] + 3
        for k, group in enumerate(groups):
            title = s.heading if len(groups) == 1 else f"{s.heading} ({k + 1} of {len(groups)})"
            t = Table(title=title, title_justify="left")
            cols = [*range(s.left), *group]
            for i in cols:
                t.add_column(s.header[i], justify="left" if i < s.left else "right", no_wrap=True,
                             min_width=widths[i])
            for row in s.rows:
                t.add_row(*(row[i] for i in cols))
            out.append(t)
        if s.note:
            out.append(Text(s.note))
    return out