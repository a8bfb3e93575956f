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
from shelfrelay.exceptions import ParameterError, ShelfrelayError
from shelfrelay.simulation import (
    check_robots,
    check_seed,
    param_pairs,
    resolve_layout,
    shown,
)

__all__ = ["OBSERVATION_FIELDS", "REWARDS", "Decision", "End", "Episode", "Frame"]

#: What each value of the observation is, in order, for ``k`` candidates (see ``docs/rl.md``).
OBSERVATION_FIELDS = (
    "kind (0 pick, 1 drop)", "x / width", "y / height", "waits / 50 (at most 1)",
    "free cargo / cargo", "delivered / cargo", "step / max_steps",
    "around: NW", "N", "NE", "W", "E", "SW", "S", "SE (1 robot, 0 free track, -1 no track)",
)
#: Per candidate, after those: allowed, cost / scale, cell x / width, y / height, destination x / width, y / height,
#: the other robots on the vertical tracks of the alley it is handled from / 10 (at most 1; a pick from
#: the shelf's right, a drop from its left).
CANDIDATE_FIELDS = ("allowed", "cost", "x", "y", "dest_x", "dest_y", "alley_robots")
#: The reward schemes.
REWARDS = ("steps", "deliveries")


@dataclass(frozen=True)
class Decision:
    """A robot that must decide: its id, pick or drop, the step, cargo delivered so far, its
    observation and action mask, and (with frames on) a picture of the world (:class:`Frame`)."""

    robot: int
    drop: bool
    t: int
    delivered: int
    obs: np.ndarray
    mask: np.ndarray
    frame: Frame | None = None


@dataclass(frozen=True)
class Frame:
    """What a picture of the world shows: the occupied cells ``(x, y, robot)`` (a moving robot
    occupies the cells it moves between), the cells of the cargo on shelves, and per robot
    whether it carries a cargo."""

    occupied: list[tuple[int, int, int]]
    cargo: list[tuple[int, int]]
    carrying: list[bool]

    @staticmethod
    def decode(raw: bytes) -> Frame | None:
        """A frame from the binding's little-endian ``uint32`` words (``None`` when empty)."""
        if not raw:
            return None
        w = np.frombuffer(raw, dtype="<u4").tolist()
        n = w[0]
        occ = [(w[1 + 3 * i], w[2 + 3 * i], w[3 + 3 * i]) for i in range(n)]
        j = 1 + 3 * n
        m = w[j]
        cargo = [(w[j + 1 + 2 * i], w[j + 2 + 2 * i]) for i in range(m)]
        j += 1 + 2 * m
        return Frame(occ, cargo, [bool(v) for v in w[j + 1 : j + 1 + w[j]]])


@dataclass(frozen=True)
class End:
    """The episode's end: ``finished`` (every cargo delivered: ``t`` is ``T_total``), ``jam``,
    ``livelock`` or ``step_budget``; the step, cargo delivered, and the run's result (a dict)."""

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
        frames: whether each decision carries a :class:`Frame` (for ``render``).
        **params: model parameters, as :func:`shelfrelay.simulate` takes them.

    It records the episode's seed and the actions answered (``seed``, ``history``): a run is a
    pure function of them, so :meth:`clone` (and pickling the environments) replays them into a
    new world at the same decision, exactly.
    """

    def __init__(
        self,
        layout: str | os.PathLike[str] | Layout = "paper-1",
        robots: int = 4,
        candidates: int = 4,
        frames: bool = False,
        **params: Any,
    ) -> None:
        self.args = (layout, robots, candidates, frames, dict(params))
        self.frames = bool(frames)
        self.layout = resolve_layout(layout)
        self.robots = check_robots(robots, self.layout)
        if isinstance(candidates, bool) or not isinstance(candidates, int) or not 1 <= candidates <= 64:
            raise ParameterError(f"invalid parameter candidates: {shown(candidates)}; allowed: 1 to 64")
        self.k = candidates
        self.params = param_pairs(params)
        _core.check_params(self.params)
        self.obs_size = _core.dispatch_observation_size(candidates)
        self._d: Any = None
        self.seed: int | None = None
        self.history: list[int] = []
        self.last: Decision | End | None = None
        #: The picture at the last decision (with frames on; kept after the end).
        self.frame: Frame | None = None

    def start(self, seed: int) -> Decision | End:
        """A new episode with this seed, run to its first decision."""
        check_seed(seed)
        self._d = None  # drops the previous episode's world first
        self._d = _core.Dispatch(self.layout, self.robots, seed, self.params, self.k, self.frames)
        self.seed, self.history, self.frame = seed, [], None
        self.last = self._decode(self._next(None))
        return self.last

    def replay(self, seed: int | None, history: list[int]) -> Decision | End | None:
        """Runs the episode of ``seed`` through the answers ``history`` (``seed`` None: no
        episode); returns where it stands, as :meth:`start` and :meth:`act` do."""
        self._d, self.seed, self.history, self.last, self.frame = None, None, [], None, None
        if seed is None:
            return None
        self.start(seed)
        for a in history:
            self.act(a)
        return self.last

    def clone(self) -> Episode:
        """An independent episode at the same decision (the same world, rebuilt by replaying
        the seed and the answers: exact, since a run is a pure function of them)."""
        layout, robots, k, frames, params = self.args
        other = Episode(layout, robots, k, frames, **params)
        other.replay(self.seed, self.history)
        return other

    def act(self, action: int) -> Decision | End:
        """Answers the pending decision; raises ``ParameterError`` for an action the mask does not
        allow (naming the allowed ones)."""
        if self._d is None:
            raise ParameterError("no episode is running; reset the environment first")
        if isinstance(action, (bool, np.bool_)) or not isinstance(action, (int, np.integer)):
            raise ParameterError(f"invalid action {shown(action)}; allowed: a whole number the action mask allows")
        out = self._decode(self._next(int(action)))
        self.history.append(int(action))
        self.last = out
        return out

    def _next(self, action: int | None) -> tuple[Any, ...]:
        try:
            return self._d.next(action)
        except RuntimeError as e:  # PyO3's "Already borrowed": two threads step one episode
            if "borrow" not in str(e).lower():
                raise
            raise ShelfrelayError(
                "this environment is being stepped by another thread at the same time; an "
                "environment serves one thread at a time: make one environment per thread"
            ) from None

    def _decode(self, msg: tuple[Any, ...]) -> Decision | End:
        if msg[0] == "end":
            _, outcome, t, delivered, result = msg
            self._d = None
            return End(outcome, t, delivered, json.loads(result))
        _, robot, drop, t, delivered, obs, mask, frame = msg
        picture = Frame.decode(frame)
        if picture is not None:
            self.frame = picture
        return Decision(
            robot, drop, t, delivered,
            np.frombuffer(obs, dtype="<f4").copy(),
            np.frombuffer(mask, dtype=np.uint8).astype(np.int8),
            picture,
        )
