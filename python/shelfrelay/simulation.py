"""Running one simulation from Python: :func:`simulate` and its :class:`RunResult`.

The argument checks it shares with :class:`~shelfrelay.World` live in :mod:`shelfrelay.checks`
and the result in :mod:`shelfrelay.result` (both re-exported here, as before).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Any

from shelfrelay import _core
from shelfrelay._core import Layout
from shelfrelay.checks import (  # noqa: F401  (re-exported: they were defined here)
    FLOAT_PARAMS,
    FLOWS,
    MAX_ROBOTS,
    MAX_SEED,
    check_flow,
    check_robots,
    check_seed,
    check_strategy_object,
    check_text,
    check_trace,
    is_strategy_object,
    param_pairs,
    require_extra,
    require_pandas,
    resolve_fleet,
    resolve_layout,
    resolve_strategies,
    shown,
    strategy_label,
)
from shelfrelay.exceptions import ParameterError
from shelfrelay.result import RunResult

__all__ = [
    "RunResult",
    "check_robots",
    "check_seed",
    "check_text",
    "param_pairs",
    "require_extra",
    "require_pandas",
    "resolve_fleet",
    "FLOWS",
    "check_flow",
    "resolve_layout",
    "resolve_strategies",
    "shown",
    "simulate",
]


def simulate(
    layout: str | os.PathLike[str] | Layout = "paper-1",
    strategy: str | Sequence[str] = "cooperative",
    robots: int = 4,
    seed: int = 1,
    *,
    trace: bool | str | os.PathLike[str] = False,
    series: int = 0,
    trace_flush: float = 0,
    cancel: Any = None,
    flow: str | None = None,
    **params: Any,
) -> RunResult:
    """Runs one simulation and returns its :class:`RunResult`.

    A run is a pure function of its arguments: the same arguments give the same result.

    Args:
        layout: a shipped layout name, a map/TOML file path, or a :class:`Layout`.
        flow: ``"one-way"`` or ``"two-way"``: the flow of a family layout (every shipped preset,
            or a TOML file of tables/places/destinations) over what its file says; ``None``: as
            the file says. Refused for a drawn map and a :class:`Layout` object.
        strategy: ``"individual"``, ``"cooperative"``, ``"adaptive"`` or ``"relay"`` for every robot, or one tag
            per robot (a mixed fleet: a list, or tags separated by commas). A strategy written in
            Python (an object with ``choose_pick(view)`` and ``choose_drop(view, cargo)``, see
            ``docs/stepping.md``) goes wherever a tag goes: ``[MyRule(), "cooperative"]``, or by
            name, ``"my_rules.py:MyRule"`` or ``"my_package.rules:MyRule"``
            (:mod:`shelfrelay.plugins`).
        robots: number of robots (at least 1, at most the layout's parking places).
        seed: the seed of the run's random numbers (cargo destinations, waits), 0 to 2**64-1.
        trace: also record the event trace for the viewer: ``True`` keeps it in memory
            (``result.trace``, version 1 JSON, at most 1,000,000 events), the path of a ``.gz``
            file writes it there as the run goes (version 2, gzip-compressed lines of JSON, any length, constant
            memory; ``docs/trace.md``).
        series: record the time series (``result.series()``) every this many steps; 0: none.
        trace_flush: with a trace file, flush it at least every this many seconds, so it can be
            read while the run goes on (the viewer's server does); 0: only at the end.
        cancel: a ``shelfrelay._core.Cancel``: its ``cancel()``, from any thread, stops the run
            at its next block of steps with a ``ShelfrelayError`` (the viewer's server cancels
            the run of a client that has gone). Built-in strategies only.
        **params: model parameters by name, e.g. ``gt=22``, ``max_steps=50000``
            (``shelfrelay.params()`` lists them), and the order model: ``orders="poisson"``
            (with ``order_rate=`` cargo per 1000 steps, ``initial_fill=``, ``horizon=``,
            ``warmup=``, ``inbound=``) or ``orders="my_orders.csv"``; the default ``"batch"`` is the
            paper's. A run with arriving orders ends at its horizon; ``result.orders`` holds its
            throughput, lead times and backlog (docs/model.md, "Orders over time").

    Raises:
        UnknownNameError, ParameterError, LayoutError: bad input, with a message saying which.
        StrategyError: a Python strategy raised or answered against the rules (the run ends).
        KeyboardInterrupt: Ctrl-C, within about a second, also while the core runs.
    """
    lay = resolve_layout(layout, flow)
    robots = check_robots(robots, lay)
    from shelfrelay.plugins import is_spec

    if (isinstance(strategy, str) and is_spec(strategy)) or (
        not isinstance(strategy, str)
        and (not isinstance(strategy, Sequence) or any(is_strategy_object(s) or is_spec(s) for s in strategy))
    ):
        from shelfrelay.world import World

        if cancel is not None:
            raise ParameterError("invalid parameter cancel: a run with Python strategies cannot be cancelled this way")
        return World(lay, strategy, robots, seed, series_every=series, trace=trace, trace_flush=trace_flush,
                     **params).run()
    tags = resolve_strategies(strategy, robots)
    check_seed(seed)
    live_ms = check_trace(trace, trace_flush)
    if isinstance(series, bool) or not isinstance(series, int) or series < 0:
        raise ParameterError(
            f"invalid parameter series: {shown(series)}; allowed: a whole number, 0 (none) or more"
        )
    if series and trace:
        raise ParameterError("invalid parameters: series and trace cannot be recorded in one run; run twice")
    if not isinstance(trace, bool):
        result = _core.simulate_to_file(lay, tags, seed, param_pairs(params), trace, live_ms, cancel)
        return RunResult.from_json(result)
    result, trace_text = _core.simulate(lay, tags, seed, param_pairs(params), trace, series, cancel)
    return RunResult.from_json(result, trace_text)
