"""The columns of ``results.csv`` and its rows: the run's identity (:data:`ID_COLUMNS`), the
parameter columns of a grid (:func:`columns_for`), the metrics (:data:`METRIC_COLUMNS`), a lifelong
run's order columns (:data:`ORDER_COLUMNS`), a result turned into a row (:func:`row_from_result`)
and a row's text read back typed. Uses :mod:`shelfrelay.result` and the grid's types.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from typing import Any

from shelfrelay import _core
from shelfrelay.experiments.grid import Grid, Run
from shelfrelay.result import METRIC_NAMES

#: Metric columns of ``results.csv`` after the run's identity and its parameter columns.
METRIC_COLUMNS = [
    "T_total",
    "T_parked",
    "TR",
    "TRtotal",
    "EU",
    "TR_moves",
    "TR_busy",
    "moves",
    "waits",
    "wait_steps",
    "replans",
    "withdrawals",
    "deadlocks",
    "handovers",
    "deliveries",
    "delivered",
    "cargo",
    "robots_working",
    "steps",
    "finished",
    "outcome",
    "reason",
]
ID_COLUMNS = ["run", "layout", "strategy", "robots", "seed"]
#: The columns a sweep with arriving orders adds after the metrics (see ``RunResult.orders``;
#: empty in a batch run's row).
ORDER_COLUMNS = [
    "throughput",
    "offered",
    "lead_mean",
    "lead_p50",
    "lead_p95",
    "lead_max",
    "backlog",
    "backlog_mean",
    "backlog_max",
    "oldest_waiting",
    "saturated",
    "util_moving",
    "util_handling",
    "util_waiting",
    "util_idle",
    "util_parked",
]
_ORDER_FLOAT = {"throughput", "offered", "lead_mean", "backlog_mean", "util_moving", "util_handling",
                "util_waiting", "util_idle", "util_parked"}
_METRIC_KEYS = METRIC_NAMES

_INT = {"run", "robots", "seed", "TRtotal", "moves", "waits", "wait_steps", "replans", "withdrawals", "deadlocks",
        "handovers", "deliveries", "delivered", "cargo", "robots_working", "steps"}
_OPT_INT = {"T_total", "T_parked"}
_FLOAT = {"TR", "EU", "TR_moves", "TR_busy"}


def columns_for(grid: Grid) -> list[str]:
    """The columns of ``results.csv`` for this grid."""
    extra = ORDER_COLUMNS if grid.lifelong else []
    return [*ID_COLUMNS, *grid.param_columns, *METRIC_COLUMNS, *extra]


def _param_value(text: str) -> int | float | str:
    if text.lstrip("-").isdigit():
        return int(text)
    try:
        return float(text) if "." in text else text
    except ValueError:
        return text


def row_from_result(run: Run, result_json: str, param_columns: Sequence[str]) -> dict[str, Any]:
    """One row of the results (typed values) from a run and the core's result JSON."""
    d = json.loads(result_json)
    m = d["metrics"]
    row: dict[str, Any] = {
        "run": run.index,
        "layout": run.layout,
        "strategy": run.strategy,
        "robots": run.robots,
        "seed": run.seed,
    }
    for c in param_columns:
        # Order parameters are not among the model's: the run's own setting or the default.
        value = d["params"].get(c, dict(run.params).get(c, core_default(c)))
        row[c] = _param_value(str(value))
    for col, key in _METRIC_KEYS.items():
        row[col] = m[key]
    for col in _FLOAT:
        row[col] = float(row[col])
    row["delivered"] = d["delivered"]
    row["cargo"] = d["cargo"]
    row["robots_working"] = sum(1 for s in d["robot_stats"] if s["picks"] > 0)
    row["steps"] = d["steps"]
    row["finished"] = bool(d["finished"])
    row["outcome"] = d["outcome"]
    row["reason"] = d["reason"]
    o = d.get("orders")
    if o is not None:
        for c in ORDER_COLUMNS:
            if c.startswith("util_"):
                row[c] = o["utilization"][c[len("util_"):]]
            else:
                row[c] = o[c]
    return row


def core_default(name: str) -> str:
    """A parameter's default value as text."""
    return next(d for n, d, _ in _core.param_info() if n == name)


def _to_text(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    return str(value)


def _from_text(column: str, text: str) -> Any:
    if column in _INT:
        return int(text)
    if column in _OPT_INT:
        return int(text) if text else None
    if column in _FLOAT:
        return float(text)
    if column in ORDER_COLUMNS:
        if text == "":
            return None
        if column == "saturated":
            return text == "true"
        return float(text) if column in _ORDER_FLOAT else int(text)
    if column == "finished":
        if text not in ("true", "false"):
            raise ValueError(f"finished is {text!r}")
        return text == "true"
    if column in ID_COLUMNS or column in METRIC_COLUMNS:
        return text
    return _param_value(text)  # a parameter column
