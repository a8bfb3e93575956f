"""A world you step: :class:`World` runs one simulation a step (or many steps) at a time, and shows
its state (:meth:`World.snapshot`), its metrics so far and its time series (:class:`TimeSeries`).

The loop runs in the native core with the GIL released: ``w.step(100_000)`` is one call.
``World(...).run()`` gives the same :class:`~shelfrelay.simulation.RunResult` as
:func:`~shelfrelay.simulate` with the same arguments.

>>> import shelfrelay
>>> w = shelfrelay.World("paper-1", "individual", robots=2, seed=1)
>>> w.step(100)
100
>>> w.t, w.done
(100, False)
>>> r = w.run()
>>> r.finished, w.done, w.outcome
(True, True, 'finished')
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from typing import Any

from shelfrelay import _core
from shelfrelay._core import Layout
from shelfrelay.checks import (
    check_robots,
    check_seed,
    check_trace,
    param_pairs,
    resolve_fleet,
    resolve_layout,
    shown,
)
from shelfrelay.exceptions import ParameterError
from shelfrelay.result import RunResult
from shelfrelay.series import ORDER_SERIES_COLUMNS, SERIES_COLUMNS, TimeSeries  # noqa: F401  (re-exported)

__all__ = ["SERIES_COLUMNS", "TimeSeries", "World"]

class World:
    """One run you step through.

    Args:
        layout, strategy, robots, seed, flow, **params: as :func:`shelfrelay.simulate`; a strategy may
            be one written in Python (``docs/stepping.md``), wherever a tag goes.
        series_every: record the time series every this many steps (0: not at all). Recording
            costs a few counters per sampled step and changes nothing in the run.
        trace, trace_flush: record the event trace for the viewer, as :func:`shelfrelay.simulate`
            does: ``True`` keeps it in memory (the :class:`RunResult` of :meth:`run` or
            :meth:`result` carries it once the run is over), the path of a ``.gz`` file streams it
            there as the world steps (version 2), flushed at least every ``trace_flush`` seconds
            if not 0. The trace ends when the run does.

    Raises:
        UnknownNameError, ParameterError, LayoutError: bad input, as :func:`shelfrelay.simulate`.
    """

    def __init__(
        self,
        layout: str | os.PathLike[str] | Layout = "paper-1",
        strategy: str | Sequence[Any] = "cooperative",
        robots: int = 4,
        seed: int = 1,
        *,
        series_every: int = 1,
        trace: bool | str | os.PathLike[str] = False,
        trace_flush: float = 0,
        flow: str | None = None,
        **params: Any,
    ) -> None:
        lay = resolve_layout(layout, flow)
        items, labels = resolve_fleet(strategy, check_robots(robots, lay))
        check_seed(seed)
        live_ms = check_trace(trace, trace_flush)
        if isinstance(series_every, bool) or not isinstance(series_every, int) or series_every < 0:
            raise ParameterError(
                f"invalid parameter series_every: {shown(series_every)}; allowed: a whole number, "
                "0 (no series) or more"
            )
        self.layout = lay
        self._w = _core.World(lay, items, seed, param_pairs(params), series_every, labels, trace or None, live_ms)

    def step(self, n: int = 1) -> int:
        """Advances the world by up to ``n`` steps (one call into the core, however large ``n``),
        stopping early when the run ends. Returns the steps made.

        Raises:
            ParameterError: ``n`` is not a whole number from 1.
            ShelfrelayError: the world is already over (:attr:`done`); make a new one.
            StrategyError: a Python strategy raised or answered against the rules; the world
                ends after that step (:attr:`outcome` ``"strategy_error"``), its invariants kept.
        """
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise ParameterError(f"invalid parameter n: {shown(n)}; allowed: a whole number, 1 or more")
        return self._w.step(min(n, 2**64 - 1))

    def run(self) -> RunResult:
        """Steps to the end of the run and returns its :class:`RunResult` (on a world that is
        already over: its result, nothing stepped)."""
        self._w.run()
        return self.result()

    @property
    def done(self) -> bool:
        """Whether the run is over: finished, jammed, or out of its step budget."""
        return self._w.done

    @property
    def outcome(self) -> str | None:
        """``"finished"``, ``"jam"``, ``"livelock"``, ``"step_budget"`` or ``"strategy_error"`` once
        :attr:`done`,
        else ``None``."""
        return self._w.outcome

    @property
    def t(self) -> int:
        """The current step (0 before the first)."""
        return self._w.t

    def result(self) -> RunResult:
        """The :class:`RunResult` as it stands (the final one once :attr:`done`, with the trace
        if one is kept in memory)."""
        return RunResult.from_json(self._w.result(), self._w.trace_json())

    def metrics(self) -> dict[str, Any]:
        """The paper's metrics so far (``RunResult.metrics``: ``t_total``, ``tr``, ``eu``, ...)."""
        return self.result().metrics

    def snapshot(self) -> dict[str, Any]:
        """The state now, as plain data: ``t``, ``delivered``; ``robots`` (each one's ``x``, ``y``,
        turntable ``port`` or ``None``, ``heading`` ``"x"``/``"y"``, ``task`` and ``task_cargo``,
        ``carrying``, ``activity``, held alley ``hold``, ``moves``, ``waits``, ...); ``cargo``
        (``place`` ``"shelf"``/``"robot"``/``"delivered"`` with its cell, ``robot``, destination
        ``to``, ``taken_by``; a run with arriving orders lists the orders from the oldest one not
        delivered on, as it keeps no others); ``alleys`` (column ``x`` and ``holder``)."""
        return json.loads(self._w.snapshot())

    def series(self, every: int | None = None) -> TimeSeries:
        """The time series so far (see :class:`TimeSeries`), every ``every`` steps (a multiple of
        ``series_every``; ``None``: as recorded).

        Raises:
            ShelfrelayError: the world records no series (``series_every=0``).
        """
        text = self._w.series()
        if text is None:
            raise ParameterError("this World records no time series (series_every=0); make it with series_every=1 or more")
        return TimeSeries.from_json(text, every)

    def check_invariants(self) -> None:
        """Raises ``InternalError`` if an invariant of the world is broken (one robot per track
        cell, every cargo in exactly one place). For tests."""
        self._w.check_invariants()

    def __repr__(self) -> str:
        return f"World(layout={self.layout.name!r}, t={self.t}, done={self.done})"
