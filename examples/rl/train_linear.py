"""A worked example of shelfrelay.rl: learn a linear dispatching rule with the cross-entropy
method (no neural network, CPU only, about a minute) and compare its T_total with the built-in
strategies on the same seeds. See docs/rl.md.

    python examples/rl/train_linear.py [--iterations 6] [--population 12]

The policy scores every allowed candidate by a weighted sum of its observed features (allowed,
path cost, cell x and y, destination x and y) plus a bias for "return to parking", and takes the
best. The cross-entropy method samples weight vectors, keeps the best quarter by mean return
(minus T_total) on the training seeds, and refits a Gaussian to them.
"""

from __future__ import annotations

import argparse
import statistics

import numpy as np
import shelfrelay
from shelfrelay.rl import DispatchEnv

HEAD, AROUND, PER = 7, 8, 6


def act(w: np.ndarray, obs: dict[str, np.ndarray], k: int) -> int:
    """The allowed action with the best score under weights ``w`` (``PER`` per candidate, then
    the parking bias)."""
    o, mask = obs["observation"], obs["action_mask"]
    feats = o[HEAD + AROUND:].reshape(k, PER)
    scores = np.append(feats @ w[:PER], w[PER])
    scores[mask == 0] = -np.inf
    return int(np.argmax(scores))


def episode(env: DispatchEnv, w: np.ndarray, seed: int, k: int) -> float:
    """One episode's return (minus T_total when it finishes)."""
    obs, _ = env.reset(seed=seed)
    total, done = 0.0, False
    while not done:
        obs, r, term, trunc, _ = env.step(act(w, obs, k))
        total += r
        done = term or trunc
    return total


def main() -> None:
    """Trains, then prints T_total of the learned rule and of the built-ins on held-out seeds."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--layout", default="paper-1")
    p.add_argument("--robots", type=int, default=4)
    p.add_argument("--iterations", type=int, default=6)
    p.add_argument("--population", type=int, default=12)
    a = p.parse_args()
    k = 4
    env = DispatchEnv(a.layout, a.robots, candidates=k, max_steps=20_000)
    rng = np.random.default_rng(0)
    train, test = [1, 2], list(range(11, 16))
    mean, sd = np.zeros(PER + 1), np.ones(PER + 1)
    mean[1] = -1.0  # start near "cheapest first"
    for it in range(a.iterations):
        ws = mean + sd * rng.standard_normal((a.population, PER + 1))
        scores = [statistics.mean(episode(env, w, s, k) for s in train) for w in ws]
        elite = ws[np.argsort(scores)[-max(2, a.population // 4):]]
        mean, sd = elite.mean(axis=0), elite.std(axis=0) + 0.05
        print(f"iteration {it + 1}: best mean T_total on the training seeds {-max(scores):.0f}")
    learned = [-episode(env, mean, s, k) for s in test]
    print(f"\nT_total on seeds {test[0]}-{test[-1]} ({a.layout}, {a.robots} robots):")
    print(f"  learned linear rule  {statistics.mean(learned):8.1f}")
    for strategy in ("individual", "cooperative"):
        runs = [shelfrelay.simulate(a.layout, strategy, a.robots, s).t_total for s in test]
        print(f"  {strategy:<20} {statistics.mean(runs):8.1f}")


if __name__ == "__main__":
    main()
