"""The RL environments: PettingZoo's and Gymnasium's own checks, seeding, rollouts, the
always-candidate-0 policy equal to the built-in individual strategy, and bad actions."""

from __future__ import annotations

import numpy as np
import pytest
import shelfrelay
from shelfrelay import ParameterError
from shelfrelay.rl import DispatchEnv, aec_env

pytest.importorskip("pettingzoo")


def rollout(env, policy, seed):
    """Plays one AEC episode; returns (decisions, robot_0's return, the env's result)."""
    env.reset(seed=seed)
    n, ret = 0, 0.0
    for agent in env.agent_iter():
        obs, reward, term, trunc, info = env.last()
        if agent == "robot_0":
            ret += reward
        if term or trunc:
            env.step(None)
            continue
        env.step(policy(obs, info))
        n += 1
    return n, ret, env.unwrapped.result


def test_pettingzoo_api_test():
    from pettingzoo.test import api_test

    api_test(aec_env("paper-1", 3), num_cycles=300)


def test_gymnasium_check_env():
    from gymnasium.utils.env_checker import check_env

    check_env(DispatchEnv("paper-1", 2, invalid_action="first_valid"), skip_render_check=True)


@pytest.mark.parametrize(("layout", "robots", "seed"), [("paper-1", 4, 3), ("paper-2", 2, 1), ("paper-1", 1, 7)])
def test_always_candidate_0_is_the_builtin_individual(layout, robots, seed):
    n, ret, result = rollout(aec_env(layout, robots), lambda obs, info: 0, seed)
    builtin = shelfrelay.simulate(layout, "individual", robots, seed)
    assert n > 0
    assert result["metrics"]["t_total"] == builtin.t_total
    assert ret == -builtin.t_total, "the return is minus T_total"
    assert result["delivered"] == builtin.delivered


def test_random_rollouts_are_reproducible_and_end():
    def random_policy(seed):
        rng = np.random.default_rng(seed)
        return lambda obs, info: int(rng.choice(np.flatnonzero(obs["action_mask"])))

    env = aec_env("paper-1", 4, max_steps=20_000)
    a = rollout(env, random_policy(0), seed=5)
    b = rollout(env, random_policy(0), seed=5)
    c = rollout(env, random_policy(1), seed=5)
    assert a == b, "the same seeds give the same episode"
    assert a != c
    n, ret, result = a
    # (A robot told to park is not asked again until new work appears: a random fleet parks
    # itself out in a few dozen decisions and the world ends on its jam budget.)
    assert n > 10 and ret < 0
    assert result["delivered"] == 50 or result["outcome"] in ("jam", "step_budget")


def test_the_dispatcher_env_seeds_and_ends_with_minus_t_total():
    env = DispatchEnv("paper-2", 3)
    obs, info = env.reset(seed=2)
    assert env.observation_space.contains(obs) and info["kind"] == "pick"
    total, done = 0.0, False
    while not done:
        obs, r, term, trunc, info = env.step(0)
        total += r
        done = term or trunc
    assert term and info["outcome"] == "finished"
    assert total == -shelfrelay.simulate("paper-2", "individual", 3, 2).t_total
    # Reset without a seed draws the next one from the seeded generator: reproducible.
    env.reset(seed=9)
    first = env.reset()[1]["t"], env.step(0)[4].get("robot")
    env.reset(seed=9)
    assert (env.reset()[1]["t"], env.step(0)[4].get("robot")) == first


def test_per_delivery_reward_sums_to_the_cargo():
    env = DispatchEnv("paper-1", 2, reward="deliveries")
    env.reset(seed=1)
    total, done = 0.0, False
    while not done:
        _, r, term, trunc, _ = env.step(0)
        total += r
        done = term or trunc
    assert total == 50


def test_bad_actions_and_arguments_are_clear_errors():
    env = aec_env("paper-1", 2, candidates=60)  # more candidates than the 50 cargo
    env.reset(seed=1)
    mask = env.observe(env.agent_selection)["action_mask"]
    bad = int(np.flatnonzero(mask == 0)[0])
    with pytest.raises(ParameterError, match=rf"invalid action {bad}: not allowed now; allowed: \["):
        env.step(bad)
    with pytest.raises(ParameterError, match="invalid action 99"):
        env.step(99)
    with pytest.raises(ParameterError, match="invalid action 'x'"):
        env.step("x")
    env.step(0)  # still usable after a refused action
    with pytest.raises(ParameterError, match="invalid parameter reward"):
        aec_env("paper-1", 2, reward="money")
    with pytest.raises(ParameterError, match="invalid parameter candidates"):
        DispatchEnv("paper-1", 2, candidates=0)
    with pytest.raises(ParameterError, match="invalid parameter robots"):
        DispatchEnv("paper-1", 0)
    with pytest.raises(shelfrelay.UnknownNameError):
        DispatchEnv("paper-1", 2, no_such_param=1)
    fresh = aec_env("paper-1", 2)
    for call in (lambda: fresh.step(0), fresh.last, lambda: fresh.observe("robot_0"), fresh.agent_iter):
        with pytest.raises(ParameterError, match=r"before reset\(\): reset the environment first"):
            call()
    g = DispatchEnv("paper-1", 2)
    with pytest.raises(ParameterError, match="no episode is running"):
        g.step(0)


def test_episodes_abandoned_mid_way_and_resumed_from_another_thread():
    """An episode is a suspended world (a coroutine on the caller's thread): resetting in the
    middle drops it cleanly, and the next episode is the same as on a fresh environment; an
    episode may be continued from another Python thread."""
    import threading

    from shelfrelay.rl.core import End, Episode

    env = aec_env("paper-1", 4)
    for seed in range(1, 30):
        env.reset(seed=seed)
        for _ in range(seed % 7):
            env.step(0)
    fresh = rollout(aec_env("paper-1", 4), lambda obs, info: 0, seed=3)
    assert rollout(env, lambda obs, info: 0, seed=3) == fresh

    ep = Episode("paper-1", 4)
    out = ep.start(3)
    for _ in range(5):
        out = ep.act(0)
    box = []

    def finish(episode, d):
        while not isinstance(d, End):
            d = episode.act(0)
        box.append(d)

    th = threading.Thread(target=finish, args=(ep, out))
    th.start()
    th.join()
    assert box and box[0].outcome == "finished"
    assert box[0].t == shelfrelay.simulate("paper-1", "individual", 4, 3).t_total
    del ep  # a finished episode; and one dropped while suspended:
    ep2 = Episode("paper-1", 4)
    ep2.start(3)
    ep2.act(0)
    del ep2


@pytest.mark.parametrize(("layout", "robots", "seed"), [("paper-1", 4, 3), ("paper-2", 5, 8)])
def test_alley_robots_field_counts_the_other_robots_in_the_handling_alley(layout, robots, seed):
    """Each candidate's last field is the other robots on the vertical tracks (``|`` on the map) of
    the column it is handled from (a pick from the shelf's right, a drop from its left) / 10,
    checked against the picture of the world at every decision."""
    from shelfrelay.rl.core import CANDIDATE_FIELDS, End, Episode

    ep = Episode(layout, robots, 4, frames=True)
    rows = ep.layout.to_map().splitlines()
    per, head = len(CANDIDATE_FIELDS), 7 + 8
    d, seen = ep.start(seed), 0
    while not isinstance(d, End):
        cands = d.obs[head:].reshape(4, per)
        for i in range(4):
            if not d.mask[i]:
                continue
            col = int(round(cands[i, 2] * len(rows[0]))) + (-1 if d.drop else 1)
            others = {r for x, y, r in d.frame.occupied if x == col and rows[y][x] == "|" and r != d.robot}
            assert round(float(cands[i, 6]) * 10) == len(others)
            seen += len(others)
        d = ep.act(1 if d.drop and d.mask[1] else 0)
    assert seen > 0, "some candidate had another robot in its alley"
