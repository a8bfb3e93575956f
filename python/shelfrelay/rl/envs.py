"""The PettingZoo AEC environment (:func:`aec_env`, :class:`ShelfrelayAEC`) and the Gymnasium
single-agent dispatcher (:class:`DispatchEnv`) over one :class:`~shelfrelay.rl.core.Episode`."""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from shelfrelay._core import Layout
from shelfrelay.exceptions import ParameterError, ShelfrelayError
from shelfrelay.rl.core import REWARDS, Decision, End, Episode
from shelfrelay.simulation import shown

try:
    import gymnasium
    from gymnasium import spaces
    from pettingzoo import AECEnv
except ImportError:  # pragma: no cover - exercised only without the extra
    raise ShelfrelayError(
        "shelfrelay.rl needs gymnasium and pettingzoo, which are not installed; install the rl "
        "extra: pip install 'shelfrelay[rl]'"
    ) from None

__all__ = ["DispatchEnv", "ShelfrelayAEC", "aec_env"]

INVALID_ACTIONS = ("raise", "first_valid")


def _check_reward(reward: Any) -> str:
    if reward not in REWARDS:
        raise ParameterError(f"invalid parameter reward: {shown(reward)}; allowed: {', '.join(REWARDS)}")
    return reward


def _spaces(ep: Episode) -> tuple[Any, Any]:
    obs = spaces.Dict(
        {
            "observation": spaces.Box(-1.0, 1.0, (ep.obs_size,), np.float32),
            "action_mask": spaces.Box(0, 1, (ep.k + 1,), np.int8),
        }
    )
    return obs, spaces.Discrete(ep.k + 1)


def _first_observation(ep: Episode, robot: int) -> dict[str, np.ndarray]:
    """What a robot is known to see before its first decision: its parking place, all cargo free,
    no candidates (nothing allowed but parking)."""
    o = np.zeros(ep.obs_size, np.float32)
    x, y = ep.layout.parking[robot]
    o[1], o[2], o[4] = x / ep.layout.width, y / ep.layout.height, 1.0
    o[7:15] = -1.0
    mask = np.zeros(ep.k + 1, np.int8)
    mask[ep.k] = 1
    return {"observation": o, "action_mask": mask}


def _reward(kind: str, dt: int, dd: int) -> float:
    return -float(dt) if kind == "steps" else float(dd)


class ShelfrelayAEC(AECEnv):
    """PettingZoo AEC environment: an agent is a robot (``robot_0``, ...); see :mod:`shelfrelay.rl`.

    Args:
        layout: a shipped layout name, a file path or a :class:`~shelfrelay.Layout`.
        robots: the number of robots (agents).
        candidates: options per decision, ``k`` (actions ``0..k-1``: a candidate; ``k``: return
            to parking, allowed on a pick only).
        reward: ``"steps"`` (minus the team's steps since the last decision: the return is
            ``-T_total``) or ``"deliveries"`` (+1 per cargo delivered).
        **params: model parameters, as :func:`shelfrelay.simulate` takes them.

    ``reset(seed=s)`` runs the world of seed ``s`` (the same as ``simulate(seed=s)``); ``reset()``
    draws the next seed from the last seeded one. An action the mask does not allow is a
    ``ParameterError`` naming the allowed ones. ``result`` holds the run's result at the end.
    """

    metadata = {"name": "shelfrelay_v0", "render_modes": [], "is_parallelizable": False}

    def __init__(
        self,
        layout: str | os.PathLike[str] | Layout = "paper-1",
        robots: int = 4,
        candidates: int = 4,
        reward: str = "steps",
        render_mode: None = None,
        **params: Any,
    ) -> None:
        super().__init__()
        if render_mode is not None:
            raise ParameterError(f"invalid parameter render_mode: {shown(render_mode)}; allowed: None (use shelfrelay view)")
        self._ep = Episode(layout, robots, candidates, **params)
        self._reward = _check_reward(reward)
        self.render_mode = None
        self.possible_agents = [f"robot_{i}" for i in range(robots)]
        obs, act = _spaces(self._ep)
        self.observation_spaces = dict.fromkeys(self.possible_agents, obs)
        self.action_spaces = dict.fromkeys(self.possible_agents, act)
        self._rng: np.random.Generator | None = None
        self.result: dict[str, Any] | None = None
        self._has_reset = False

    def _check_reset(self, what: str) -> None:
        if not self._has_reset:
            raise ParameterError(f"{what} before reset(): reset the environment first")

    def observation_space(self, agent: str) -> Any:
        """The observation space of ``agent`` (the same for every robot)."""
        return self.observation_spaces[agent]

    def action_space(self, agent: str) -> Any:
        """The action space of ``agent``: ``Discrete(candidates + 1)``."""
        return self.action_spaces[agent]

    def observe(self, agent: str) -> dict[str, np.ndarray]:
        """The last observation of ``agent`` (at its last decision)."""
        self._check_reset("observe()")
        return self._obs[agent]

    def last(self, observe: bool = True) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        """``(observation, cumulative reward, terminated, truncated, info)`` of ``agent_selection``."""
        self._check_reset("last()")
        return super().last(observe)

    def agent_iter(self, max_iter: int = 2**63) -> Any:
        """The agents in the order they must decide (PettingZoo's iterator)."""
        self._check_reset("agent_iter()")
        return super().agent_iter(max_iter)

    def reset(self, seed: int | None = None, options: dict[str, Any] | None = None) -> None:
        """Starts an episode (see the class's doc for seeds) and runs to the first decision."""
        if seed is not None:
            self._rng = np.random.default_rng(seed)
            world_seed = seed
        else:
            if self._rng is None:
                self._rng = np.random.default_rng()
            world_seed = int(self._rng.integers(0, 2**63))
        self._has_reset = True
        self.agents = self.possible_agents[:]
        self.rewards = dict.fromkeys(self.agents, 0.0)
        self._cumulative_rewards = dict.fromkeys(self.agents, 0.0)
        self.terminations = dict.fromkeys(self.agents, False)
        self.truncations = dict.fromkeys(self.agents, False)
        self.infos: dict[str, dict[str, Any]] = {a: {} for a in self.agents}
        self._obs = {a: _first_observation(self._ep, i) for i, a in enumerate(self.agents)}
        self._t = self._delivered = 0
        self.result = None
        self._show(self._ep.start(world_seed))

    def _show(self, out: Decision | End) -> None:
        if isinstance(out, Decision):
            agent = self.possible_agents[out.robot]
            self._obs[agent] = {"observation": out.obs, "action_mask": out.mask}
            self.infos[agent] = {"kind": "drop" if out.drop else "pick", "t": out.t}
            self.agent_selection = agent
        else:
            self.result = out.result
            for a in self.agents:
                self.terminations[a] = out.outcome == "finished"
                self.truncations[a] = out.outcome != "finished"
                self.infos[a] = {"outcome": out.outcome, "t": out.t}
            self.agent_selection = self.agents[0]

    def step(self, action: int | None) -> None:
        """Answers the decision of ``agent_selection`` and runs to the next one (a finished agent
        takes ``None``)."""
        self._check_reset("step()")
        agent = self.agent_selection
        if self.terminations[agent] or self.truncations[agent]:
            self._was_dead_step(action)
            return
        self._cumulative_rewards[agent] = 0.0
        out = self._ep.act(action)  # type: ignore[arg-type]
        r = _reward(self._reward, out.t - self._t, out.delivered - self._delivered)
        self._t, self._delivered = out.t, out.delivered
        # The team's reward goes to every agent (what _accumulate_rewards does, without its loop).
        self.rewards = dict.fromkeys(self.agents, r)
        self._cumulative_rewards = {a: v + r for a, v in self._cumulative_rewards.items()}
        self._show(out)

    def render(self) -> None:
        """No rendering here: record a trace with ``shelfrelay run --trace`` and ``shelfrelay view``."""
        return

    def close(self) -> None:
        """Ends a running episode (its world is dropped)."""
        self._ep._d = None


def aec_env(
    layout: str | os.PathLike[str] | Layout = "paper-1",
    robots: int = 4,
    **kwargs: Any,
) -> ShelfrelayAEC:
    """A :class:`ShelfrelayAEC` (keyword arguments as its own). It checks the order of calls itself
    (``step``, ``last``, ``observe`` or ``agent_iter`` before ``reset`` is a ``ParameterError``), so
    it is not wrapped in PettingZoo's ``OrderEnforcingWrapper``, whose attribute forwarding cost a
    fifth of a decision's time."""
    return ShelfrelayAEC(layout, robots, **kwargs)


class DispatchEnv(gymnasium.Env):
    """Gymnasium environment: one central dispatcher decides for whichever robot asks.

    Arguments as :class:`ShelfrelayAEC`, and ``invalid_action``: ``"raise"`` (an action the mask
    does not allow is a ``ParameterError``) or ``"first_valid"`` (it is replaced by the first
    allowed action, for learners that ignore masks). The observation is
    ``{"observation", "action_mask"}``; ``info`` has ``robot``, ``kind`` (``pick``/``drop``),
    ``t`` and the ``action_mask``, and at the end ``outcome`` and ``result``. ``terminated`` when
    every cargo is delivered (the return is then ``-T_total``), ``truncated`` on a jam or the step
    budget. ``reset(seed=s)`` runs the world of seed ``s``.
    """

    metadata = {"render_modes": []}

    def __init__(
        self,
        layout: str | os.PathLike[str] | Layout = "paper-1",
        robots: int = 4,
        candidates: int = 4,
        reward: str = "steps",
        invalid_action: str = "raise",
        render_mode: None = None,
        **params: Any,
    ) -> None:
        if render_mode is not None:
            raise ParameterError(f"invalid parameter render_mode: {shown(render_mode)}; allowed: None")
        if invalid_action not in INVALID_ACTIONS:
            raise ParameterError(
                f"invalid parameter invalid_action: {shown(invalid_action)}; allowed: {', '.join(INVALID_ACTIONS)}"
            )
        self._ep = Episode(layout, robots, candidates, **params)
        self._reward = _check_reward(reward)
        self._invalid = invalid_action
        self.render_mode = None
        self.observation_space, self.action_space = _spaces(self._ep)
        self._last: dict[str, np.ndarray] = _first_observation(self._ep, 0)
        self.result: dict[str, Any] | None = None

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[Any, dict[str, Any]]:
        """Starts an episode and runs to the first decision."""
        super().reset(seed=seed)
        world_seed = seed if seed is not None else int(self.np_random.integers(0, 2**63))
        self._t = self._delivered = 0
        self.result = None
        out = self._ep.start(world_seed)
        obs, info, _, _ = self._show(out)
        return obs, info

    def _show(self, out: Decision | End) -> tuple[Any, dict[str, Any], bool, bool]:
        if isinstance(out, Decision):
            self._last = {"observation": out.obs, "action_mask": out.mask}
            info = {"robot": out.robot, "kind": "drop" if out.drop else "pick", "t": out.t, "action_mask": out.mask}
            return self._last, info, False, False
        self.result = out.result
        info = {"outcome": out.outcome, "t": out.t, "result": out.result, "action_mask": self._last["action_mask"]}
        return self._last, info, out.outcome == "finished", out.outcome != "finished"

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        """Answers the pending decision; returns ``(obs, reward, terminated, truncated, info)``."""
        if self._invalid == "first_valid":
            mask = self._last["action_mask"]
            a = int(action)
            if not (0 <= a < len(mask) and mask[a]):
                action = int(np.flatnonzero(mask)[0])
        out = self._ep.act(action)
        r = _reward(self._reward, out.t - self._t, out.delivered - self._delivered)
        self._t, self._delivered = out.t, out.delivered
        obs, info, terminated, truncated = self._show(out)
        return obs, r, terminated, truncated, info

    def close(self) -> None:
        """Ends a running episode (its world is dropped)."""
        self._ep._d = None
