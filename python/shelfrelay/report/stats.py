"""The statistics of the report, in plain Python (no SciPy): Student's t distribution, the 95%
confidence interval of a mean, Welch's test of a difference of means (and of any linear contrast of
independent group means), a seeded bootstrap interval, and the exact interval of a share.

The t distribution's CDF is the regularized incomplete beta function, evaluated by its continued
fraction (the modified Lentz method, as in Numerical Recipes, section 6.4); its quantile is found by
bisection on the CDF. Both are exact to about 1e-10, far below what a report prints.
"""

from __future__ import annotations

import math
import random
import statistics
from collections.abc import Callable, Sequence
from dataclasses import dataclass

__all__ = [
    "Contrast",
    "Interval",
    "bootstrap_ci",
    "clopper_pearson",
    "contrast",
    "mean_ci",
    "t_cdf",
    "t_quantile",
    "welch",
]


def _betacf(a: float, b: float, x: float) -> float:
    """The continued fraction of the incomplete beta function (modified Lentz)."""
    tiny = 1e-300
    qab, qap, qam = a + b, a + 1.0, a - 1.0
    c, d = 1.0, 1.0 - qab * x / qap
    d = 1.0 / (d if abs(d) > tiny else tiny)
    h = d
    for m in range(1, 500):
        m2 = 2 * m
        aa = m * (b - m) * x / ((qam + m2) * (a + m2))
        d = 1.0 + aa * d
        d = 1.0 / (d if abs(d) > tiny else tiny)
        c = 1.0 + aa / c
        c = c if abs(c) > tiny else tiny
        h *= d * c
        aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2))
        d = 1.0 + aa * d
        d = 1.0 / (d if abs(d) > tiny else tiny)
        c = 1.0 + aa / c
        c = c if abs(c) > tiny else tiny
        delta = d * c
        h *= delta
        if abs(delta - 1.0) < 1e-15:
            break
    return h


def _betai(a: float, b: float, x: float) -> float:
    """The regularized incomplete beta function I_x(a, b)."""
    if x <= 0.0:
        return 0.0
    if x >= 1.0:
        return 1.0
    ln_front = math.lgamma(a + b) - math.lgamma(a) - math.lgamma(b) + a * math.log(x) + b * math.log1p(-x)
    front = math.exp(ln_front)
    if x < (a + 1.0) / (a + b + 2.0):
        return front * _betacf(a, b, x) / a
    return 1.0 - front * _betacf(b, a, 1.0 - x) / b


def t_cdf(t: float, df: float) -> float:
    """P(T <= t) for Student's t distribution with ``df`` (> 0, need not be whole) degrees of freedom."""
    if df <= 0:
        raise ValueError(f"degrees of freedom must be positive, not {df}")
    if math.isinf(t):
        return 1.0 if t > 0 else 0.0
    tail = 0.5 * _betai(df / 2.0, 0.5, df / (df + t * t))
    return 1.0 - tail if t > 0 else tail


def t_quantile(p: float, df: float) -> float:
    """The ``p`` quantile of Student's t distribution with ``df`` degrees of freedom
    (``t_quantile(0.975, 9)`` = 2.2622)."""
    if not 0.0 < p < 1.0:
        raise ValueError(f"a quantile needs 0 < p < 1, not {p}")
    if p < 0.5:
        return -t_quantile(1.0 - p, df)
    if p == 0.5:
        return 0.0
    hi = 1.0
    while t_cdf(hi, df) < p:
        hi *= 2.0
    lo = 0.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if t_cdf(mid, df) < p:
            lo = mid
        else:
            hi = mid
        if hi - lo <= 1e-12 * hi:
            break
    return 0.5 * (lo + hi)


def _beta_quantile(p: float, a: float, b: float) -> float:
    """The ``p`` quantile of the Beta(a, b) distribution (bisection on the CDF)."""
    lo, hi = 0.0, 1.0
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        if _betai(a, b, mid) < p:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def clopper_pearson(k: int, n: int, level: float = 0.95) -> tuple[float, float]:
    """The exact (Clopper-Pearson) confidence interval of a share from ``k`` successes in ``n``."""
    if not 0 <= k <= n or n < 1:
        raise ValueError(f"need 0 <= k <= n and n >= 1, not k={k}, n={n}")
    alpha = 1.0 - level
    low = 0.0 if k == 0 else _beta_quantile(alpha / 2.0, k, n - k + 1)
    high = 1.0 if k == n else _beta_quantile(1.0 - alpha / 2.0, k + 1, n - k)
    return low, high


@dataclass(frozen=True)
class Interval:
    """A mean and its two-sided confidence interval (``low``/``high`` are ``None`` below 2 values)."""

    mean: float | None
    low: float | None
    high: float | None
    n: int

    def contains(self, value: float) -> bool | None:
        """Whether ``value`` lies inside the interval (``None`` when there is no interval)."""
        if self.low is None or self.high is None:
            return None
        return self.low <= value <= self.high


def mean_ci(values: Sequence[float], level: float = 0.95) -> Interval:
    """The mean and its t-based confidence interval: mean ± t_{(1+level)/2, n-1} · sd / √n."""
    vals = [float(v) for v in values]
    n = len(vals)
    if n == 0:
        return Interval(None, None, None, 0)
    mean = statistics.fmean(vals)
    if n == 1:
        return Interval(mean, None, None, 1)
    half = t_quantile((1.0 + level) / 2.0, n - 1) * statistics.stdev(vals) / math.sqrt(n)
    return Interval(mean, mean - half, mean + half, n)


@dataclass(frozen=True)
class Contrast:
    """The estimate of a linear contrast of group means, its confidence interval and the two-sided
    p-value of "the contrast is 0" (Welch-Satterthwaite degrees of freedom ``df``; ``inf`` when
    every group has zero variance)."""

    estimate: float
    low: float
    high: float
    p: float
    df: float

    def p_text(self) -> str:
        """``p=0.012`` or ``p<0.001``."""
        return "p<0.001" if self.p < 0.001 else f"p={self.p:.3f}"


def contrast(groups: Sequence[Sequence[float]], weights: Sequence[float], level: float = 0.95) -> Contrast:
    """Welch's test generalized to ``sum(w_i * mean_i)`` over independent groups: standard error
    ``sqrt(sum(w_i² s_i² / n_i))``, Welch-Satterthwaite degrees of freedom.

    ``contrast([a, b], [1, -1])`` is Welch's t-test of ``mean(a) - mean(b)``. Every group needs at
    least 2 values (raises ``ValueError`` otherwise).
    """
    if len(groups) != len(weights):
        raise ValueError("one weight per group")
    terms, dfs, est = [], [], 0.0
    for g, w in zip(groups, weights, strict=True):
        vals = [float(v) for v in g]
        if len(vals) < 2:
            raise ValueError("every group needs at least 2 values")
        est += w * statistics.fmean(vals)
        v = w * w * statistics.variance(vals) / len(vals)
        terms.append(v)
        dfs.append(len(vals) - 1)
    var = sum(terms)
    if var == 0.0:
        return Contrast(est, est, est, 1.0 if est == 0 else 0.0, math.inf)
    df = var * var / sum(t * t / d for t, d in zip(terms, dfs, strict=True) if t > 0)
    se = math.sqrt(var)
    half = t_quantile((1.0 + level) / 2.0, df) * se
    t = est / se
    p = 2.0 * (1.0 - t_cdf(abs(t), df))
    return Contrast(est, est - half, est + half, max(0.0, min(1.0, p)), df)


def welch(a: Sequence[float], b: Sequence[float], level: float = 0.95) -> Contrast:
    """Welch's t-test of ``mean(a) - mean(b)``: the difference, its interval and the p-value."""
    return contrast([a, b], [1.0, -1.0], level)


def bootstrap_ci(
    a: Sequence[float],
    b: Sequence[float],
    statistic: Callable[[float, float], float],
    *,
    level: float = 0.95,
    resamples: int = 2000,
    seed: int = 0,
) -> tuple[float, float, float]:
    """``statistic(mean(a), mean(b))`` and its percentile bootstrap interval (each group resampled
    with replacement, ``resamples`` times, from ``random.Random(seed)``: the same inputs give the
    same interval). Returns ``(estimate, low, high)``."""
    if len(a) < 2 or len(b) < 2:
        raise ValueError("every group needs at least 2 values")
    rng = random.Random(seed)
    av, bv = [float(v) for v in a], [float(v) for v in b]
    stats = sorted(
        statistic(statistics.fmean(rng.choices(av, k=len(av))), statistics.fmean(rng.choices(bv, k=len(bv))))
        for _ in range(resamples)
    )
    tail = (1.0 - level) / 2.0
    lo = stats[int(math.floor(tail * (resamples - 1)))]
    hi = stats[int(math.ceil((1.0 - tail) * (resamples - 1)))]
    return statistic(statistics.fmean(av), statistics.fmean(bv)), lo, hi
