"""Reports of experiments: the summary table (:mod:`.table`), the figures (:mod:`.plots`), the
paper's findings checked (:mod:`.findings`) and the self-contained HTML page (:mod:`.html`).

:func:`write_report` writes all of them for a set of result rows.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from shelfrelay.report.findings import Finding, check_findings
from shelfrelay.report.paper import (
    CONTRADICTIONS,
    Cell,
    Targets,
    compare,
    paper_values,
    targets,
    unreached_lines,
)
from shelfrelay.report.plots import (
    PAPER_FIGURES,
    SWEEP_FIGURES,
    series_figure,
    write_figures,
)
from shelfrelay.report.table import (
    Section,
    comparison_sections,
    paper_markdown,
    sections,
    summary_rows,
    to_markdown,
    to_rich,
)

__all__ = [
    "Cell",
    "Finding",
    "Report",
    "Section",
    "Targets",
    "check_findings",
    "compare",
    "comparison_sections",
    "paper_values",
    "require_pyarrow",
    "sections",
    "summary_rows",
    "targets",
    "to_markdown",
    "to_rich",
    "unfinished_runs",
    "write_parquet",
    "write_report",
    "write_summary_csv",
]


@dataclass
class Report:
    """What :func:`write_report` wrote: the tables, the files and the findings."""

    sections: list[Section]
    table_md: Path
    figures: list[Path]
    html: Path
    findings: list[Finding] | None = None
    unfinished: list[str] = field(default_factory=list)
    cells: list[Cell] = field(default_factory=list)
    targets: Targets | None = None


def unfinished_runs(rows: Sequence[dict[str, Any]], params: Sequence[str] = ()) -> list[str]:
    """A description of each unfinished run: its identity and the reason it stopped."""
    out = []
    for r in rows:
        if not r["finished"]:
            setting = "".join(f", {p}={r[p]}" for p in params)
            out.append(
                f"run {r['run']}: {r['layout']}, {r['strategy']}, {r['robots']} robot(s), "
                f"seed {r['seed']}{setting}: {r['reason']}"
            )
    return out


def write_summary_csv(path: Path, rows: Sequence[dict[str, Any]], params: Sequence[str]) -> Path:
    """Writes :func:`~.table.summary_rows` as ``summary.csv`` (empty cells where a value is
    missing: no finished run, or one run and so no standard deviation or interval)."""
    import csv

    summary = summary_rows(rows, params)
    with path.open("w", newline="", encoding="utf-8") as f:
        if summary:
            w = csv.DictWriter(f, fieldnames=list(summary[0]))
            w.writeheader()
            for r in summary:
                w.writerow({k: "" if v is None else v for k, v in r.items()})
    return path


def write_parquet(path: Path, rows: Sequence[dict[str, Any]]) -> Path:
    """Writes the result rows as a Parquet file (pyarrow, the ``frames`` extra), the columns of
    ``results.csv`` with their types."""
    pq, pa = require_pyarrow()
    pq.write_table(pa.Table.from_pylist(list(rows)), path)
    return path


def require_pyarrow() -> tuple[Any, Any]:
    """``(pyarrow.parquet, pyarrow)``, or a :class:`~shelfrelay.ShelfrelayError` naming the
    ``frames`` extra."""
    from shelfrelay.simulation import require_extra

    pq = require_extra("pyarrow.parquet", "frames", "--format parquet needs")
    return pq, require_extra("pyarrow", "frames", "--format parquet needs")


def write_report(
    out_dir: str | Path,
    rows: Sequence[dict[str, Any]],
    *,
    params: Sequence[str],
    all_params: dict[str, str],
    command: str,
    version: str,
    paper: bool,
    title: str,
    six_robot_rows: Sequence[dict[str, Any]] = (),
    notes: Sequence[str] = (),
    formats: Sequence[str] = ("png",),
    series: Sequence[tuple[str, str, int, int, Any]] = (),
) -> Report:
    """Writes ``table.md``, ``summary.csv``, the four figures and ``report.html`` into ``out_dir``.

    The reproduce report (``paper``) also puts every cell beside the paper's Table 3 (ours with a
    95% CI, the paper's value, the deviation), the targets, the findings (each decided by a test)
    and where the paper contradicts itself into both ``table.md`` and ``report.html``, and marks
    the paper's values in the figures.

    Args:
        out_dir: the output directory (it exists and is writable).
        rows: the result rows, in grid order.
        params: the parameter columns of the rows.
        all_params: every model parameter's value used, for the report.
        command: the exact command that produced the rows.
        version: the software version.
        paper: the reproduce report (figures numbered as the paper's, findings checked) rather
            than a sweep's.
        title: the report's title.
        six_robot_rows: extra cooperative 6-robot runs of paper-1 for the "one per alley" finding.
        notes: remarks for the report (e.g. that extra runs were made).
        formats: output formats: ``"svg"`` adds an SVG beside each figure's PNG, ``"parquet"``
            writes ``results.parquet`` beside ``results.csv`` (the ``frames`` extra).
        series: representative runs' time series, ``(layout, strategy, robots, seed,
            TimeSeries)``, drawn as ``fig_series.png`` (none: no such figure).
    """
    from shelfrelay.report import html as html_mod

    out = Path(out_dir)
    secs = sections(rows, params)
    cells = compare(rows) if paper else []
    goals = targets(rows, cells) if paper else None
    text = to_markdown(secs, title)
    if goals is not None:
        text += "\n" + paper_markdown(cells, goals)
    table_md = out / "table.md"
    table_md.write_text(text, encoding="utf-8")
    write_summary_csv(out / "summary.csv", rows, params)
    names = PAPER_FIGURES if paper else SWEEP_FIGURES
    figures = write_figures(rows, out, names, paper=paper_values() if paper else None, params=params,
                            formats=formats)
    if "parquet" in formats:
        write_parquet(out / "results.parquet", rows)
    captions = [f"{names[c][1] or c}: {c} against the number of robots" for c in names]
    if series:
        figures.append(series_figure(series, out / "fig_series.png", formats))
        captions.append("Over time, one run per configuration and strategy: the robots by state "
                        "(moving, handling, waiting, idle, parked; stacked) and the cargo delivered so far")
    findings = check_findings(rows, six_robot_rows) if paper else None
    unfinished = unfinished_runs(rows, params)
    page = html_mod.render(
        title=title,
        sections=secs,
        figures=list(zip(figures, captions, strict=True)),
        command=command,
        params=all_params,
        version=version,
        runs=len(rows),
        unfinished=unfinished,
        findings=findings,
        notes=notes,
        targets=goals.lines() if goals is not None else (),
        comparison=comparison_sections(cells),
        contradictions=CONTRADICTIONS if paper else (),
        unreached=unreached_lines(cells) if paper else (),
    )
    report = out / "report.html"
    report.write_text(page, encoding="utf-8")
    return Report(secs, table_md, figures, report, findings, unfinished, cells, goals)
