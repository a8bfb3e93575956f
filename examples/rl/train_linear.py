"""A learner that runs with the test tools only (numpy; no neural network, CPU only): learn a linear
dispatching rule by a pattern search (or the cross-entropy method), then compare its T_total with
every built-in strategy on held-out seeds (Welch's t-test at 95%, and paired by seed). See
docs/rl.md, "A learner".

    python examples/rl/train_linear.py [--layout paper-1] [--robots 4] [--iterations 16] [--save W.json]
    python examples/rl/train_linear.py --layout paper-1 --weights W.json   # evaluate saved weights only

The policy scores every allowed candidate by a weighted sum of features computed from its
observation (path cost; how far the candidate is from the robot in x and y; how far the cargo still
is from its destination in x and y; how many other robots are in the alley it is handled from;
which candidate it is), with separate weights for picks and drops; it takes the best allowed
candidate, and parks only when none is allowed (a parked robot is not asked again until new work
appears, so parking with work left can stall the fleet).

``--method pattern`` (the default) changes one weight at a time: each iteration scores the current
weights and every move of one weight by +-step on fresh training seeds (all on the same seeds) and
takes the best move when it beats the current weights there, else halves the step. ``--method
cem``, the cross-entropy method, samples whole weight vectors around a Gaussian, keeps the best
quarter and refits the Gaussian to them (most of its samples change every weight at once and are
worse than their centre). Either way the result is the best of the iterations' weights on separate
validation seeds (a rule kept for its luck on one draw of seeds does poorly on others; 100 of them,
as 30 let a rule worse than the start win by its luck). Held-out seeds (3001-3200: 200, so a gain
of about 3% is detectable) are used only for the final comparison. ``--start relay`` (the default)
starts from the weights of the built-in relay rule (candidate 0 on a pick, candidate 1 on a drop
when allowed), so the search looks for what improves on the best built-in; ``--start zero``
starts from nothing.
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

HEAD, AROUND, PER = 7, 8, 7
K = 4
#: Per candidate: cost, dx to it, |dy| to it, its cargo's x still to go, |y| still to go, the
#: other robots in the alley it is handled from, and which candidate it is (one-hot).
NF = 6 + K
#: Weights: picks, then drops. The rule parks only when no candidate is allowed: a parked robot
#: is not asked again until new work appears, so a rule that parks while work is left can stall
#: the fleet (in training, such rules ran whole episodes into the step budget).
NW = 2 * NF


def features(o: list[float], i: int) -> tuple[float, ...]:
    """Candidate ``i``'s first six features (before the one-hot) from an observation ``o`` (as a
    list): cost, dx to it, |dy| to it, its cargo's x still to go, |y| still to go, the other
    robots in the alley it is handled from; each on a scale of about 1 per unit."""
    allowed, cost, x, y, dx, dy, alley = o[HEAD + AROUND + PER * i: HEAD + AROUND + PER * (i + 1)]
    return (cost * 10, (x - o[1]) * 10, abs(y - o[2]) * 10, (dx - x) * 10, abs(dy - y) * 10, alley * 10)


def act(w: np.ndarray, obs: dict[str, np.ndarray], wl: list[float] | None = None) -> int:
    """The allowed action with the best score under weights ``w`` (``wl``: ``w`` as a list, to
    skip converting it at every decision)."""
    o, mask = obs["observation"].tolist(), obs["action_mask"].tolist()
    wl = w.tolist() if wl is None else wl
    base = NF if o[0] > 0.5 else 0
    best, arg = -np.inf, K
    for i in range(K):
        if mask[i]:
            score = sum(a * b for a, b in zip(wl[base:base + 6], features(o, i))) + wl[base + 6 + i]
            if score > best:
                best, arg = score, i
    return arg


def t_total(env: DispatchEnv, w: np.ndarray, seed: int) -> float:
    """One episode's T_total (the steps run when it did not finish)."""
    obs, _ = env.reset(seed=seed)
    done, wl = False, w.tolist()
    while not done:
        obs, _, term, trunc, info = env.step(act(w, obs, wl))
        done = term or trunc
    return float(info["t"])


def relay_weights() -> np.ndarray:
    """Weights under which :func:`act` is the relay rule: candidate 0 on a pick, candidate 1 on a
    drop when allowed."""
    w = np.zeros(NW)
    w[6] = 1.0  # pick: candidate 0
    w[NF + 7] = 1.0  # drop: candidate 1 (the nearest hand-over shelf)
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


def pattern(env: DispatchEnv, pool: list[int], per_iteration: int, validation: list[int], iterations: int,
            start: np.ndarray, step0: float) -> np.ndarray:
    """A pattern search (one weight at a time) from ``start``: each iteration scores the current
    weights and every single-weight move of ``+-step`` on the next ``per_iteration`` seeds of
    ``pool`` (all on the same seeds, fresh each iteration) and takes the best move when it beats
    the current weights there, else halves the step. Returns the best, by mean T_total on the
    ``validation`` seeds, of the start and each iteration's weights."""
    w, step = start.copy(), step0
    kept = [start.copy()]
    for it in range(iterations):
        lo = (it * per_iteration) % max(1, len(pool) - per_iteration + 1)
        seeds = pool[lo:lo + per_iteration]
        here = mean_t(env, w, seeds)
        moves = [(j, sign * step) for j in range(NW) for sign in (1.0, -1.0)]
        scores = []
        for j, dw in moves:
            v = w.copy()
            v[j] += dw
            scores.append(mean_t(env, v, seeds))
        best = int(np.argmin(scores))
        if scores[best] < here:
            j, dw = moves[best]
            w = w.copy()
            w[j] += dw
            kept.append(w.copy())
            what = f"weight {j} {dw:+.2f}: {scores[best]:.0f}"
        else:
            step /= 2
            what = f"no move better; step now {step:.2f}"
        print(f"iteration {it + 1}: current {here:.0f}, {what} (seeds {seeds[0]}-{seeds[-1]})", flush=True)
    valid = [mean_t(env, v, validation) for v in kept]
    best = int(np.argmin(valid))
    print(f"validation (seeds {validation[0]}-{validation[-1]}): start {valid[0]:.0f}, "
          f"chosen: {'the start' if best == 0 else f'move {best}'}'s weights, {valid[best]:.0f}", flush=True)
    return kept[best]


def main() -> None:
    """Trains, then prints T_total of the learned rule and of the built-ins on held-out seeds."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--layout", default="paper-1", help="layout (default paper-1)")
    p.add_argument("--robots", type=int, default=4, help="robots (default 4)")
    p.add_argument("--method", choices=("pattern", "cem"), default="pattern",
                   help="the search: one weight at a time (pattern, the default) or the cross-entropy method")
    p.add_argument("--iterations", type=int, default=16, help="iterations of the search (default 16)")
    p.add_argument("--population", type=int, default=24, help="CEM: weight vectors per iteration (default 24)")
    p.add_argument("--train-seeds", default="1001-1256", help="the pool of training seeds (default 1001-1256)")
    p.add_argument("--seeds-per-iteration", type=int, default=32,
                   help="fresh training seeds each iteration scores its samples on (default 32)")
    p.add_argument("--validation-seeds", default="2001-2100",
                   help="seeds that choose among the iterations' means (default 2001-2100)")
    p.add_argument("--start", choices=("relay", "zero"), default="relay",
                   help="the first Gaussian's centre: the relay rule's weights (default) or zero")
    p.add_argument("--test-seeds", default="3001-3200", help="held-out seeds (default 3001-3200)")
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
        if a.method == "pattern":
            w = pattern(env, train_seeds, a.seeds_per_iteration, validation, a.iterations, start, 1.0)
        else:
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
