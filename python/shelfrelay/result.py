"""The result of one run, :class:`RunResult` (what :func:`~shelfrelay.simulate` and
:meth:`World.run <shelfrelay.World.run>` return), and :data:`METRIC_NAMES`, its metrics' columns in
the results files. Uses :mod:`shelfrelay.checks`, :mod:`shelfrelay.series` and
:mod:`shelfrelay.notebook_tables`.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import Any

from shelfrelay.checks import require_pandas
from shelfrelay.exceptions import ParameterError

__all__ = ["METRIC_NAMES", "RunResult"]

#: The metric columns of the results files (``results.csv``, parquet, ``sweep()`` rows,
#: ``RunResult.to_frame()``) and the key of each in ``RunResult.metrics``: the files use the
#: paper's names (``T_total``, ``TR``, ``EU``), Python the lowercase ones (``t_total``, ``tr``,
#: ``eu``). Also exported as ``shelfrelay.METRIC_NAMES``.
METRIC_NAMES = {
    "T_total": "t_total",
    "T_parked": "t_parked",
    "TR": "tr",
    "TRtotal": "tr_total",
    "EU": "eu",
    "TR_moves": "tr_moves",
    "TR_busy": "tr_busy",
    "moves": "moves",
    "waits": "waits",
    "wait_steps": "wait_steps",
    "replans": "replans",
    "withdrawals": "withdrawals",
    "deadlocks": "deadlocks",
    "handovers": "handovers",
    "deliveries": "deliveries",
}
"""The metric columns of the results files (``T_total``, ``TR``, ``EU``, ...) and the key of each
in ``RunResult.metrics`` (``t_total``, ``tr``, ``eu``, ...): ``{"T_total": "t_total", ...}``."""


@dataclass(frozen=True)
class RunResult:
    """The result of one run: its inputs, how it ended, the paper's metrics, per-robot counters.

    ``metrics`` holds ``t_total`` (steps until the last cargo was delivered, ``None`` if the run
    did not finish), ``t_parked`` (until every robot was parked too), ``tr`` (mean moves per
    robot, as the ``tr_count`` reading counts them), ``tr_total``, ``eu`` (% of those moves without cargo) and sums of waits, replans,
    withdrawals and hand-overs. ``trace`` is the event trace (a dict) when it was asked for.
    """

    layout: str
    strategies: list[str]
    robots: int
    seed: int
    params: dict[str, Any]
    finished: bool
    outcome: str
    reason: str
    steps: int
    cargo: int
    delivered: int
    metrics: dict[str, Any]
    stranded: int
    robot_stats: list[dict[str, Any]]
    plans: int
    plan_nodes: int
    #: The lifelong metrics of a run with arriving orders (``None``: the batch model): throughput
    #: and offered load (per 1000 steps after the warm-up), lead times (``lead_mean``,
    #: ``lead_p50``, ``lead_p95``, ``lead_max``), backlog, ``saturated``, ``utilization`` by state.
    orders: dict[str, Any] | None = None
    trace_json: str | None = field(default=None, repr=False, compare=False)
    series_json: str | None = field(default=None, repr=False, compare=False)

    @classmethod
    def from_json(cls, text: str, trace_json: str | None = None) -> RunResult:
        """Builds a result from the core's JSON."""
        d = json.loads(text)
        series = d.pop("series", None)
        return cls(
            **d,
            trace_json=trace_json,
            series_json=None if series is None else json.dumps(series),
        )

    def series(self, every: int | None = None) -> Any:
        """The run's time series (a :class:`~shelfrelay.world.TimeSeries`: deliveries so far,
        robots moving/handling/waiting/idle/parked, waits so far, as columns; ``as_frame()`` for
        pandas), every ``every`` steps (a multiple of the recorded interval; ``None``: as
        recorded).

        Raises:
            ParameterError: the run recorded no series: pass ``series=N`` to ``simulate``.
        """
        from shelfrelay.series import TimeSeries

        if self.series_json is None:
            raise ParameterError(
                "this run recorded no time series; run it with simulate(..., series=1) "
                "(or series=N for a row every N steps)"
            )
        return TimeSeries.from_json(self.series_json, every)

    @property
    def t_total(self) -> int | None:
        """``T_total``: steps until every cargo was delivered (``None`` if not)."""
        return self.metrics["t_total"]

    @property
    def tr(self) -> float:
        """``TR``: mean moves per robot (what the ``tr_count`` reading counts; docs/model.md)."""
        return self.metrics["tr"]

    @property
    def tr_total(self) -> int:
        """``TRtotal``: the moves of all robots (``tr_count``)."""
        return self.metrics["tr_total"]

    @property
    def eu(self) -> float:
        """``%EU``: percentage of those moves performed without cargo."""
        return self.metrics["eu"]

    @property
    def trace(self) -> dict[str, Any] | None:
        """The event trace as a dict, if the run recorded one."""
        return None if self.trace_json is None else json.loads(self.trace_json)

    def to_dict(self) -> dict[str, Any]:
        """The result as plain data (without the trace): a copy, so changing it leaves the result
        as it was."""
        import copy

        return copy.deepcopy(
            {k: getattr(self, k) for k in self.__dataclass_fields__ if k not in ("trace_json", "series_json")}
        )

    def to_row(self) -> dict[str, Any]:
        """The run as one row of ``results.csv``: ``layout``, ``strategy`` (the fleet's tags
        joined by commas), ``robots``, ``seed``, then the metric columns with the files' names
        (``T_total``, ``TR``, ``EU``, ... ``deadlocks`` ...; ``shelfrelay.METRIC_NAMES`` maps them
        to the keys of ``metrics``), ``delivered``, ``cargo``, ``robots_working``, ``steps``,
        ``finished``, ``outcome``, ``reason``."""
        fleet = sorted(set(self.strategies))
        row: dict[str, Any] = {
            "layout": self.layout,
            "strategy": fleet[0] if len(fleet) == 1 else ",".join(self.strategies),
            "robots": self.robots,
            "seed": self.seed,
        }
        row.update({col: self.metrics[key] for col, key in METRIC_NAMES.items()})
        row.update(
            delivered=self.delivered,
            cargo=self.cargo,
            robots_working=sum(1 for s in self.robot_stats if s["picks"] > 0),
            steps=self.steps,
            finished=self.finished,
            outcome=self.outcome,
            reason=self.reason,
        )
        return row

    def to_frame(self) -> Any:
        """The run as a one-row pandas ``DataFrame`` with the columns of ``results.csv``
        (:meth:`to_row`), so that runs concatenate into a table as a sweep's rows do (the
        ``shelfrelay[frames]`` extra). The per-robot counters are :meth:`robots_frame`.

        Raises:
            ShelfrelayError: pandas is not installed, naming the extra.
        """
        pd = require_pandas("RunResult.to_frame()")
        return pd.DataFrame([self.to_row()])

    def _repr_html_(self) -> str:
        """A table of the run for a notebook (:func:`shelfrelay.notebook.run_html`)."""
        from shelfrelay.notebook_tables import run_html

        return run_html(self)

    def robots_frame(self) -> Any:
        """The per-robot counters (``robot_stats``) as a pandas ``DataFrame``, one row per robot
        (the ``shelfrelay[frames]`` extra).

        Raises:
            ShelfrelayError: pandas is not installed, naming the extra.
        """
        pd = require_pandas("RunResult.robots_frame()")
        return pd.DataFrame(self.robot_stats)
