"""The tables a notebook shows for a :class:`~shelfrelay.RunResult` and a
:class:`~shelfrelay.TimeSeries` (their ``_repr_html_``). Imports nothing of the package, so the
result and the series can use it while :mod:`shelfrelay.notebook` (``show``) uses them.
"""

from __future__ import annotations

import html
from typing import Any

__all__ = ["MAX_ROWS", "run_html", "series_html"]

#: Rows of a time series shown in full; a longer one shows its first and last half of this.
MAX_ROWS = 20


def _table(header: list[str], rows: list[list[Any]]) -> str:
    head = "".join(f"<th>{html.escape(str(h))}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(_cell(v))}</td>" for v in r) + "</tr>" for r in rows)
    return f'<table class="shelfrelay"><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>'


def _cell(v: Any) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.1f}"
    return str(v)


def run_html(result: Any) -> str:
    """The HTML a notebook shows for a :class:`~shelfrelay.RunResult`: what ran and how it ended,
    then its row of ``results.csv`` (the paper's metric names, ``RunResult.to_row()``)."""
    row = result.to_row()
    fleet = html.escape(str(row["strategy"]))
    title = (
        f"<p><b>shelfrelay run</b>: layout {html.escape(result.layout)}, {result.robots} robot(s) "
        f"({fleet}), seed {result.seed}: {html.escape(result.reason)}</p>"
    )
    shown = [k for k in row if k not in ("layout", "strategy", "robots", "seed", "reason")]
    return title + _table(shown, [[row[k] for k in shown]])


def series_html(series: Any) -> str:
    """The HTML a notebook shows for a :class:`~shelfrelay.TimeSeries`: its columns, the first and
    last rows when it has more than :data:`MAX_ROWS`."""
    cols = list(series)
    n = series.rows
    idx = list(range(n)) if n <= MAX_ROWS else [*range(MAX_ROWS // 2), -1, *range(n - MAX_ROWS // 2, n)]
    rows = [["..."] * len(cols) if i < 0 else [series[c][i] for c in cols] for i in idx]
    note = f"<p>TimeSeries: {n} rows, every {series.every} step(s)</p>"
    return note + _table(cols, rows)
