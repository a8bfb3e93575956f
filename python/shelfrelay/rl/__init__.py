"""Environments for learning allocation policies (the ``shelfrelay[rl]`` extra: gymnasium,
pettingzoo). See ``docs/rl.md``.

* :func:`aec_env` — a PettingZoo AEC environment: an agent is a robot (``robot_0``, ...). The
  simulation runs until a robot must decide — what to pick, or where to drop — and that robot is
  ``agent_selection``. Its action picks one of ``candidates`` options or, on a pick, ``candidates``
  itself: "no work now, return to parking".
* :class:`DispatchEnv` — a Gymnasium environment: one central dispatcher decides for whichever
  robot asks.

Observations are ``{"observation": float32 array, "action_mask": int8 array}``. On a pick,
candidate 0 is the cargo the built-in ``individual`` strategy takes (so always answering 0 is
``individual``, exactly), then the next free cargo nearest by path cost; on a drop, candidate 0 is
the cargo's destination, then the nearest empty shelves on alleys' right sides on the way there (a
hand-over, as the bucket brigade does). The default reward is minus the steps elapsed for the team
since the previous decision, to every agent, so each agent's episode return is ``-T_total``;
``reward="deliveries"`` gives +1 per cargo delivered instead. An episode ends (``terminated``)
when every cargo is delivered, or is ``truncated`` by a jam or the step budget.
"""

from __future__ import annotations

from shelfrelay.rl.core import OBSERVATION_FIELDS, Episode
from shelfrelay.rl.envs import DispatchEnv, ShelfrelayAEC, aec_env

__all__ = ["OBSERVATION_FIELDS", "DispatchEnv", "Episode", "ShelfrelayAEC", "aec_env"]
