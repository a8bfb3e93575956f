"""A learner that runs with the test tools only (numpy; no neural network, CPU only): learn a linear
dispatching rule with the cross-entropy method, then compare its T_total with every built-in
strategy on held-out seeds (Welch's t-test at 95%). See docs/rl.md, "A learner".

    python examples/rl/train_linear.py [--layout paper-1] [--robots 4] [--iterations 16] [--save W.json]
    python examples/rl/train_linear.py --layout paper-1 --weights W.json   # evaluate saved weights only

The policy scores every allowed candidate by a weighted sum of features computed from its
observation (path cost; how far the candidate is from the robot in x and y; how far the cargo still
is from its destination in x and y; which candidate it is), with separate weights for picks and
drops, and a score for "return to parking" (a bias and the share of free cargo); it takes the best
allowed action. The cross-entropy method samples weight vectors around a Gaussian, keeps the best
quarter by mean T_total on fresh training seeds each iteration (every sample on the same seeds),
and refits the Gaussian to them; the result is the best of the iterations' means on separate
validation seeds (a sample kept for its luck on one draw of seeds does poorly on others; 100 of
them, as 30 let a mean worse than the start win by its luck). Held-out
seeds (101-130) are used only for the final comparison. ``--start relay`` (the default) centres the first Gaussian on the weights of the
built-in relay rule (candidate 0 on a pick, candidate 1 on a drop when allowed), so the search
looks for what improves on the best built-in; ``--start zero`` starts from nothing.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import numpy as np
import shelfrelay
from shelfrelay.report.stats import mean_ci, welch
from shelfrelay.rl import DispatchEnv

HEAD, AROUND, PER = 7, 8, 6
K = 4
#: Per candidate: cost, dx to it, |dy| to it, its cargo's x still to go, |y| still to go, and
#: which candidate it is (one-hot).
NF = 5 + K
#: Weights: picks, drops, then parking (bias, free share).
NW = 2 * NF + 2


def features(obs: np.ndarray) -> np.ndarray:
    """The ``(K, NF)`` candidate features of one observation."""
    c = obs[HEAD + AROUND:].reshape(K, PER)
    rx, ry = obs[1], obs[2]
    f = np.empty((K, NF), np.float64)
    f[:, 0] = c[:, 1] * 10
    f[:, 1] = (c[:, 2] - rx) * 10
    f[:, 2] = np.abs(c[:, 3] - ry) * 10
    f[:, 3] = (c[:, 4] - c[:, 2]) * 10
    f[:, 4] = np.abs(c[:, 5] - c[:, 3]) * 10
    f[:, 5:] = np.eye(K)
    return f


def act(w: np.ndarray, obs: dict[str, np.ndarray]) -> int:
    """The allowed action with the best score under weights ``w``."""
    o, mask = obs["observation"], obs["action_mask"]
    drop = o[0] > 0.5
    wc = w[NF:2 * NF] if drop else w[:NF]
    scores = np.empty(K + 1)
    scores[:K] = features(o) @ wc
    scores[K] = w[2 * NF] + w[2 * NF + 1] * o[4]
    scores[mask == 0] = -np.inf
    return int(np.argmax(scores))


def t_total(env: DispatchEnv, w: np.ndarray, seed: int) -> float:
    """One episode's T_total (the steps run when it did not finish)."""
    obs, _ = env.reset(seed=seed)
    done = False
    while not done:
        obs, _, term, trunc, info = env.step(act(w, obs))
        done = term or trunc
    return float(info["t"])


def relay_weights() -> np.ndarray:
    """Weights under which :func:`act` is the relay rule: candidate 0 on a pick, candidate 1 on a
    drop when allowed, never park while a candidate is allowed."""
    w = np.zeros(NW)
    w[5] = 1.0  # pick: candidate 0
    w[NF + 6] = 1.0  # drop: candidate 1 (the nearest hand-over shelf)
    w[2 * NF] = -1.0  # parking
    return w


def mean_t(env: DispatchEnv, w: np.ndarray, seeds: list[int]) -> float:
    """Mean T_total of weights ``w`` over ``seeds``."""
    return statistics.fmean(t_total(env, w, s) for s in seeds)


def train(env: DispatchEnv, pool: list[int], per_iteration: int, validation: list[int], iterations: int,
          population: int, rng: np.random.Generator, start: np.ndarray, sd0: float) -> np.ndarray:
    """The cross-entropy method from a Gaussian at ``start`` with deviation ``sd0``. Each iteration
    scores its samples on the next ``per_iteration`` seeds of ``pool`` (all samples on the same
    seeds; fresh seeds each iteration, so no sample is kept for a lucky draw of seeds). Returns the
    best, by mean T_total on the ``validation`` seeds, of the start and each iteration's refitted
    mean."""
    mean, sd = start.copy(), np.full(NW, sd0)
    means = [start.copy()]
    for it in range(iterations):
        lo = (it * per_iteration) % max(1, len(pool) - per_iteration + 1)
        seeds = pool[lo:lo + per_iteration]
        ws = mean + sd * rng.standard_normal((population, NW))
        ws[0] = mean
        scores = np.array([mean_t(env, w, seeds) for w in ws])
        order = np.argsort(scores)
        elite = ws[order[: max(2, population // 4)]]
        mean, sd = elite.mean(axis=0), elite.std(axis=0) + 0.02
        means.append(mean.copy())
        print(f"iteration {it + 1}: best sample {scores[order[0]]:.0f}, previous mean's {scores[0]:.0f} "
              f"(seeds {seeds[0]}-{seeds[-1]})", flush=True)
    valid = [mean_t(env, w, validation) for w in means]
    best = int(np.argmin(valid))
    print(f"validation (seeds {validation[0]}-{validation[-1]}): start {valid[0]:.0f}, "
          f"chosen: {'the start' if best == 0 else f'iteration {best}'}'s mean, {valid[best]:.0f}", flush=True)
    return means[best]


def main() -> None:
    """Trains, then prints T_total of the learned rule and of the built-ins on held-out seeds."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--layout", default="paper-1", help="layout (default paper-1)")
    p.add_argument("--robots", type=int, default=4, help="robots (default 4)")
    p.add_argument("--iterations", type=int, default=16, help="CEM iterations (default 16)")
    p.add_argument("--population", type=int, default=24, help="weight vectors per iteration (default 24)")
    p.add_argument("--train-seeds", default="1001-1256", help="the pool of training seeds (default 1001-1256)")
    p.add_argument("--seeds-per-iteration", type=int, default=32,
                   help="fresh training seeds each iteration scores its samples on (default 32)")
    p.add_argument("--validation-seeds", default="2001-2100",
                   help="seeds that choose among the iterations' means (default 2001-2100)")
    p.add_argument("--start", choices=("relay", "zero"), default="relay",
                   help="the first Gaussian's centre: the relay rule's weights (default) or zero")
    p.add_argument("--test-seeds", default="101-130", help="held-out seeds (default 101-130)")
    p.add_argument("--save", metavar="FILE", help="write the learned weights to FILE (JSON)")
    p.add_argument("--weights", metavar="FILE",
                   help="skip training: evaluate the weights in FILE (written by --save) on the held-out seeds")
    a = p.parse_args()
    lo, _, hi = a.train_seeds.partition("-")
    train_seeds = list(range(int(lo), int(hi or lo) + 1))
    lo, _, hi = a.test_seeds.partition("-")
    test = list(range(int(lo), int(hi or lo) + 1))
    lo, _, hi = a.validation_seeds.partition("-")
    validation = list(range(int(lo), int(hi or lo) + 1))
    env = DispatchEnv(a.layout, a.robots, candidates=K, max_steps=20_000)
    if a.weights:
        try:
            with open(a.weights, encoding="utf-8") as f:
                w = np.array(json.load(f)["weights"], dtype=np.float64)
        except (OSError, ValueError, KeyError, TypeError) as e:
            raise SystemExit(f"error: cannot read weights from {a.weights}: {e}") from None
        if w.shape != (NW,):
            raise SystemExit(f"error: {a.weights} holds {w.size} weights; allowed: {NW} (this script's features)")
        print(f"weights from {a.weights}")
    else:
        cpu = time.process_time()
        start, sd0 = (relay_weights(), 0.3) if a.start == "relay" else (np.zeros(NW), 1.0)
        w = train(env, train_seeds, a.seeds_per_iteration, validation, a.iterations, a.population,
                  np.random.default_rng(0), start, sd0)
        print(f"training: {time.process_time() - cpu:.0f} CPU-seconds")
        print("weights:", np.array2string(w, precision=2, max_line_width=200))
        if a.save:
            with open(a.save, "w", encoding="utf-8") as f:
                json.dump({"layout": a.layout, "robots": a.robots, "train_seeds": a.train_seeds,
                           "weights": [float(x) for x in w]}, f, indent=1)
            print(f"weights written to {a.save}")
    learned = [t_total(env, w, s) for s in test]
    print(f"\nmean T_total on held-out seeds {test[0]}-{test[-1]} ({a.layout}, {a.robots} robots):")
    print(f"  learned linear rule  {statistics.fmean(learned):8.1f}")
    for strategy in shelfrelay.strategies():
        runs = [float(shelfrelay.simulate(a.layout, strategy, a.robots, s).t_total or 20_000) for s in test]
        c = welch(learned, runs)
        verdict = "n.s." if c.p >= 0.05 else ("learned better" if c.estimate < 0 else "learned worse")
        # The same seeds for both: the paired difference (its 95% interval) is the sharper test.
        d = mean_ci([x - y for x, y in zip(learned, runs, strict=True)])
        paired = "n.s." if d.low is None or d.low <= 0 <= d.high else ("better" if d.high < 0 else "worse")
        print(f"  {strategy:<20} {statistics.fmean(runs):8.1f}   learned - it: {c.estimate:+.0f} "
              f"[{c.low:+.0f}, {c.high:+.0f}], Welch {c.p_text()}: {verdict}; "
              f"paired by seed [{d.low:+.0f}, {d.high:+.0f}]: {paired}")


if __name__ == "__main__":
    main()
