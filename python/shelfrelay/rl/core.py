"""The episode both environments drive: the native dispatch loop (``_core.Dispatch``, a world
whose robots hand every decision to Python) with its arguments checked and its answers decoded."""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from typing import Any

import numpy as np

from shelfrelay import _core
from shelfrelay._core import Layout
from shelfrelay.exceptions import ParameterError
from shelfrelay.simulation import (
    check_robots,
    check_seed,
    param_pairs,
    resolve_layout,
    shown,
)

__all__ = ["OBSERVATION_FIELDS", "REWARDS", "Decision", "End", "Episode"]

#: What each value of the observation is, in order, for ``k`` candidates (see ``docs/rl.md``).
OBSERVATION_FIELDS = (
    "kind (0 pick, 1 drop)", "x / width", "y / height", "waits / 50 (at most 1)",
    "free cargo / cargo", "delivered / cargo", "step / max_steps",
    "around: NW", "N", "NE", "W", "E", "SW", "S", "SE (1 robot, 0 free track, -1 no track)",
)
#: Per candidate, after those: allowed, cost / scale, cell x / width, y / height, destination x / width, y / height.
CANDIDATE_FIELDS = ("allowed", "cost", "x", "y", "dest_x", "dest_y")
#: The reward schemes.
REWARDS = ("steps", "deliveries")


@dataclass(frozen=True)
class Decision:
    """A robot that must decide: its id, pick or drop, the step, cargo delivered so far, its
    observation and action mask."""

    robot: int
    drop: bool
    t: int
    delivered: int
    obs: np.ndarray
    mask: np.ndarray


@dataclass(frozen=True)
class End:
    """The episode's end: ``finished`` (every cargo delivered: ``t`` is ``T_total``), ``jam`` or
    ``step_budget``; the step, cargo delivered, and the run's result (a dict)."""

    outcome: str
    t: int
    delivered: int
    result: dict[str, Any]


class Episode:
    """One episode of a dispatched world: ``Episode(...).start()`` runs to the first decision,
    ``act(a)`` answers it and runs to the next (a :class:`Decision`) or the end (an :class:`End`).

    Args:
        layout: a shipped layout name, a file path or a :class:`~shelfrelay.Layout`.
        robots: robots (agents), 1 to the layout's parking places.
        candidates: options per decision (``k``); the action space has ``k + 1`` actions.
        **params: model parameters, as :func:`shelfrelay.simulate` takes them.
    """

    def __init__(
        self,
        layout: str | os.PathLike[str] | Layout = "paper-1",
        robots: int = 4,
        candidates: int = 4,
        **params: Any,
    ) -> None:
        self.layout = resolve_layout(layout)
        self.robots = check_robots(robots, self.layout)
        if isinstance(candidates, bool) or not isinstance(candidates, int) or not 1 <= candidates <= 64:
            raise ParameterError(f"invalid parameter candidates: {shown(candidates)}; allowed: 1 to 64")
        self.k = candidates
        self.params = param_pairs(params)
        _core.check_params(self.params)
        self.obs_size = _core.dispatch_observation_size(candidates)
        self._d: Any = None

    def start(self, seed: int) -> Decision | End:
        """A new episode with this seed, run to its first decision."""
        check_seed(seed)
        self._d = None  # drops the previous episode's world first
        self._d = _core.Dispatch(self.layout, self.robots, seed, self.params, self.k)
        return self._decode(self._d.next(None))

    def act(self, action: int) -> Decision | End:
        """Answers the pending decision; raises ``ParameterError`` for an action the mask does not
        allow (naming the allowed ones)."""
        if self._d is None:
            raise ParameterError("no episode is running; reset the environment first")
        if isinstance(action, (bool, np.bool_)) or not isinstance(action, (int, np.integer)):
            raise ParameterError(f"invalid action {shown(action)}; allowed: a whole number the action mask allows")
        return self._decode(self._d.next(int(action)))

    def _decode(self, msg: tuple[Any, ...]) -> Decision | End:
        if msg[0] == "end":
            _, outcome, t, delivered, result = msg
            self._d = None
            return End(outcome, t, delivered, json.loads(result))
        _, robot, drop, t, delivered, obs, mask = msg
        return Decision(
            robot, drop, t, delivered,
            np.frombuffer(obs, dtype="<f4").copy(),
            np.frombuffer(mask, dtype=np.uint8).astype(np.int8),
        )
