"""Running one simulation from Python: :func:`simulate` and its :class:`RunResult`."""

from __future__ import annotations

import json
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from shelfrelay import _core
from shelfrelay._core import Layout
from shelfrelay.exceptions import ParameterError

__all__ = ["RunResult", "param_pairs", "resolve_layout", "resolve_strategies", "simulate"]

MAX_SEED = 2**64 - 1


def resolve_layout(layout: str | os.PathLike[str] | Layout) -> Layout:
    """Turns a layout argument into a :class:`Layout`.

    Accepts a ``Layout``, the name of a shipped layout (``"paper-1"``), or the path of a map or
    TOML file. A string that names an existing file, or ends in ``.toml``/``.txt``/``.map`` (any
    case) or contains a path separator, is read as a file (at most 16 MiB; errors name the file);
    any other string as a shipped name.
    """
    if isinstance(layout, Layout):
        return layout
    if isinstance(layout, os.PathLike):
        return Layout.from_file(Path(layout))
    if not isinstance(layout, str):
        raise ParameterError(
            f"invalid parameter layout: {layout!r} is a {type(layout).__name__}; "
            "allowed: a shipped layout name, a file path or a Layout"
        )
    looks_like_path = (
        os.sep in layout or "/" in layout or layout.lower().endswith((".toml", ".txt", ".map"))
    )
    if looks_like_path or (os.path.isfile(layout) and layout not in _core.layout_names()):
        return Layout.from_file(Path(layout))
    return Layout.named(layout)


def resolve_strategies(strategy: str | Sequence[str], robots: int) -> list[str]:
    """The per-robot strategy list: one tag for every robot, or one tag per robot.

    ``"cooperative"`` gives every robot that strategy; ``"individual,cooperative"`` or a list gives
    robot ``i`` the ``i``-th tag (the list's length must equal ``robots``).
    """
    if isinstance(robots, bool) or not isinstance(robots, int):
        raise ParameterError(
            f"invalid parameter robots: {robots!r} is not a whole number; allowed: 1 or more"
        )
    if robots < 1:
        raise ParameterError(f"invalid parameter robots: {robots}; a run needs at least 1 robot")
    if isinstance(strategy, str):
        tags = [s.strip() for s in strategy.split(",")] if "," in strategy else [strategy]
    elif isinstance(strategy, Sequence):
        tags = list(strategy)
    else:
        raise ParameterError(
            f"invalid parameter strategy: {strategy!r}; allowed: a strategy tag or a list of tags"
        )
    for t in tags:
        if not isinstance(t, str):
            raise ParameterError(f"invalid parameter strategy: {t!r} is not a strategy tag")
    if len(tags) == 1:
        return tags * robots
    if len(tags) != robots:
        raise ParameterError(
            f"invalid parameter strategy: {len(tags)} strategies for {robots} robots; "
            "give one for all robots or one per robot"
        )
    return tags


def param_pairs(params: Mapping[str, Any]) -> list[tuple[str, str]]:
    """Model parameters as ``(name, text)`` pairs for the core, rejecting values of a wrong type."""
    out = []
    for k, v in params.items():
        if isinstance(v, bool) or not isinstance(v, (int, str)):
            raise ParameterError(
                f"invalid parameter {k}: {v!r} is a {type(v).__name__}; "
                "allowed: a whole number, or a word for after_wait/coop_pick"
            )
        out.append((str(k), str(v)))
    return out


@dataclass(frozen=True)
class RunResult:
    """The result of one run: its inputs, how it ended, the paper's metrics, per-robot counters.

    ``metrics`` holds ``t_total`` (steps until the last cargo was delivered, ``None`` if the run
    did not finish), ``t_parked`` (until every robot was parked too), ``tr`` (mean busy steps per
    robot), ``tr_total``, ``eu`` (% of busy steps without cargo) and sums of waits, replans,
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
    trace_json: str | None = field(default=None, repr=False, compare=False)

    @classmethod
    def from_json(cls, text: str, trace_json: str | None = None) -> RunResult:
        """Builds a result from the core's JSON."""
        d = json.loads(text)
        return cls(**d, trace_json=trace_json)

    @property
    def t_total(self) -> int | None:
        """``T_total``: steps until every cargo was delivered (``None`` if not)."""
        return self.metrics["t_total"]

    @property
    def tr(self) -> float:
        """``TR``: mean busy steps per robot."""
        return self.metrics["tr"]

    @property
    def tr_total(self) -> int:
        """``TRtotal``: busy steps of all robots."""
        return self.metrics["tr_total"]

    @property
    def eu(self) -> float:
        """``%EU``: percentage of busy steps performed without cargo."""
        return self.metrics["eu"]

    @property
    def trace(self) -> dict[str, Any] | None:
        """The event trace as a dict, if the run recorded one."""
        return None if self.trace_json is None else json.loads(self.trace_json)

    def to_dict(self) -> dict[str, Any]:
        """The result as plain data (without the trace)."""
        return {
            k: getattr(self, k)
            for k in self.__dataclass_fields__
            if k != "trace_json"
        }


def simulate(
    layout: str | os.PathLike[str] | Layout = "paper-1",
    strategy: str | Sequence[str] = "cooperative",
    robots: int = 4,
    seed: int = 1,
    *,
    trace: bool = False,
    **params: Any,
) -> RunResult:
    """Runs one simulation and returns its :class:`RunResult`.

    A run is a pure function of its arguments: the same arguments give the same result.

    Args:
        layout: a shipped layout name, a map/TOML file path, or a :class:`Layout`.
        strategy: ``"individual"`` or ``"cooperative"`` for every robot, or one tag per robot.
        robots: number of robots (at least 1, at most the layout's parking places).
        seed: the seed of the run's random numbers (cargo destinations, waits), 0 to 2**64-1.
        trace: also record the event trace (``result.trace``) for the viewer.
        **params: model parameters by name, e.g. ``gt=22``, ``max_steps=50000``
            (``shelfrelay.params()`` lists them).

    Raises:
        UnknownNameError, ParameterError, LayoutError: bad input, with a message saying which.
    """
    lay = resolve_layout(layout)
    tags = resolve_strategies(strategy, robots)
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed <= MAX_SEED:
        raise ParameterError(
            f"invalid parameter seed: {seed!r}; allowed: a whole number from 0 to {MAX_SEED}"
        )
    result, trace_text = _core.simulate(lay, tags, seed, param_pairs(params), trace)
    return RunResult.from_json(result, trace_text)
