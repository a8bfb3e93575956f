//! The lead times of a lifelong run in memory that does not grow with the run ([`Leads`], issue
//! 25 item 6): an exact histogram (a count per lead time) with the number, sum and largest of the
//! leads kept as they come, and the arrival step of each cargo still in the warehouse
//! ([`ArrivalSteps`], a window over cargo ids that drops delivered cargo from its front). Every
//! statistic the lifelong metrics print (mean, nearest-rank percentiles, maximum) comes out as it
//! did from the full list of leads: the histogram keeps every value, and a sum of whole numbers
//! below 2^53 is exact in `f64` in any order. Uses `state` (cargo ids).

use crate::state::CargoId;
use std::collections::{BTreeMap, VecDeque};

/// Leads below this many steps are counted in a dense array (at most 512 KiB, grown to the
/// largest lead seen); longer ones, rare in a run that keeps up, in an ordered map.
const DENSE: usize = 1 << 16;

/// An exact histogram of lead times (steps from an order's arrival to its delivery).
#[derive(Debug, Clone, Default)]
pub(super) struct Leads {
    /// `dense[l]`: how many leads of `l` steps (`l < DENSE`).
    dense: Vec<u64>,
    /// Leads of `DENSE` steps or more, and how many of each.
    sparse: BTreeMap<u32, u64>,
    /// How many leads, their sum, the largest.
    n: u64,
    sum: u128,
    max: Option<u32>,
}

/// The lead statistics of a histogram together with some more leads (the ages of the orders
/// still waiting).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct LeadSummary {
    pub mean: Option<f64>,
    pub p50: Option<u32>,
    pub p95: Option<u32>,
    pub max: Option<u32>,
}

impl Leads {
    /// Counts one lead of `l` steps.
    pub(super) fn push(&mut self, l: u32) {
        let i = l as usize;
        if i < DENSE {
            if self.dense.len() <= i {
                self.dense.resize(i + 1, 0);
            }
            self.dense[i] += 1;
        } else {
            *self.sparse.entry(l).or_default() += 1;
        }
        self.n += 1;
        self.sum += l as u128;
        self.max = self.max.max(Some(l));
    }

    /// The values counted, in increasing order, each with its count.
    fn counts(&self) -> impl Iterator<Item = (u32, u64)> + '_ {
        self.dense
            .iter()
            .enumerate()
            .filter(|&(_, &k)| k > 0)
            .map(|(l, &k)| (l as u32, k))
            .chain(self.sparse.iter().map(|(&l, &k)| (l, k)))
    }

    /// The mean, nearest-rank 50th and 95th percentiles and the maximum of the counted leads and
    /// `more` (any order): what sorting all of them into one list would give.
    pub(super) fn summary(&self, mut more: Vec<u32>) -> LeadSummary {
        more.sort_unstable();
        let n = self.n + more.len() as u64;
        if n == 0 {
            return LeadSummary {
                mean: None,
                p50: None,
                p95: None,
                max: None,
            };
        }
        let sum = self.sum + more.iter().map(|&l| l as u128).sum::<u128>();
        // The nearest-rank percentile: the value at 1-based rank ceil(q n), clamped to 1..=n.
        let rank = |q: f64| ((q * n as f64).ceil() as u64).clamp(1, n);
        let (r50, r95) = (rank(0.5), rank(0.95));
        let (mut p50, mut p95) = (None, None);
        // Walk the merge of the histogram and the sorted extra leads by rank.
        let mut seen = 0u64;
        let mut extra = more.iter().copied().peekable();
        let mut hist = self.counts().peekable();
        while p95.is_none() {
            let (value, count) = match (hist.peek().copied(), extra.peek().copied()) {
                (Some((h, k)), Some(e)) if h <= e => {
                    hist.next();
                    (h, k)
                }
                (_, Some(e)) => {
                    extra.next();
                    (e, 1)
                }
                (Some((h, k)), None) => {
                    hist.next();
                    (h, k)
                }
                (None, None) => unreachable!("ranks are at most the number of leads"),
            };
            seen += count;
            if p50.is_none() && seen >= r50 {
                p50 = Some(value);
            }
            if seen >= r95 {
                p95 = Some(value);
            }
        }
        LeadSummary {
            mean: Some(sum as f64 / n as f64),
            p50,
            p95,
            max: self.max.max(more.last().copied()),
        }
    }
}

/// The step each cargo's order arrived, for the cargo not delivered yet: a window over cargo ids
/// (which are given in arrival order) from the oldest cargo still in the warehouse on.
#[derive(Debug, Clone, Default)]
pub(super) struct ArrivalSteps {
    /// The id of `steps[0]`.
    base: u32,
    /// Per cargo from `base` on: its arrival step, or `DELIVERED`.
    steps: VecDeque<u32>,
}

/// The mark of a delivered cargo in [`ArrivalSteps`] (no arrival step is this large: the horizon
/// is at most `MAX_HORIZON`).
const DELIVERED: u32 = u32::MAX;

impl ArrivalSteps {
    /// The next cargo (id `base + len`) arrived at step `t`.
    pub(super) fn push(&mut self, t: u64) {
        self.steps.push_back(t as u32);
    }

    /// The arrival step of cargo `c`, not delivered yet.
    pub(super) fn get(&self, c: CargoId) -> u64 {
        let s = self.steps[(c.0 - self.base) as usize];
        debug_assert_ne!(s, DELIVERED, "cargo {} was delivered", c.0);
        s as u64
    }

    /// Cargo `c` is delivered: returns its arrival step and forgets it (the window moves on past
    /// the delivered cargo at its front).
    pub(super) fn deliver(&mut self, c: CargoId) -> u64 {
        let i = (c.0 - self.base) as usize;
        let s = std::mem::replace(&mut self.steps[i], DELIVERED);
        while self.steps.front() == Some(&DELIVERED) {
            self.steps.pop_front();
            self.base += 1;
        }
        s as u64
    }

    /// Cargo ids in the window (the oldest undelivered cargo and every later one).
    #[cfg(test)]
    pub(super) fn len(&self) -> usize {
        self.steps.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// What `stats` computed before the histogram: sort every lead into one list.
    fn by_sorting(mut all: Vec<u32>) -> LeadSummary {
        all.sort_unstable();
        let pct = |q: f64| {
            (!all.is_empty())
                .then(|| all[((q * all.len() as f64).ceil() as usize).clamp(1, all.len()) - 1])
        };
        LeadSummary {
            mean: (!all.is_empty())
                .then(|| all.iter().map(|&l| l as f64).sum::<f64>() / all.len() as f64),
            p50: pct(0.5),
            p95: pct(0.95),
            max: all.last().copied(),
        }
    }

    #[test]
    fn the_histogram_gives_what_sorting_the_list_gives() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for case in 0..200 {
            let n = rng.random_range(0..300);
            let top = [10u32, 1000, 70_000, 2_000_000][case % 4];
            let leads: Vec<u32> = (0..n).map(|_| rng.random_range(0..top)).collect();
            let more: Vec<u32> = (0..rng.random_range(0..20))
                .map(|_| rng.random_range(0..top))
                .collect();
            let mut h = Leads::default();
            for &l in &leads {
                h.push(l);
            }
            let all: Vec<u32> = leads.iter().chain(&more).copied().collect();
            assert_eq!(h.summary(more), by_sorting(all), "case {case}");
        }
        assert_eq!(Leads::default().summary(vec![]), by_sorting(vec![]));
    }

    #[test]
    fn arrival_steps_keep_only_the_cargo_not_delivered_yet() {
        let mut a = ArrivalSteps::default();
        for t in [0, 0, 5, 9] {
            a.push(t);
        }
        assert_eq!(a.deliver(CargoId(1)), 0);
        assert_eq!(a.len(), 4, "cargo 0 is still there");
        assert_eq!(a.deliver(CargoId(0)), 0);
        assert_eq!(a.len(), 2, "0 and 1 dropped from the front");
        assert_eq!(a.get(CargoId(2)), 5);
        a.push(12);
        assert_eq!(a.deliver(CargoId(3)), 9);
        assert_eq!(a.deliver(CargoId(2)), 5);
        assert_eq!(a.len(), 1);
        assert_eq!(a.get(CargoId(4)), 12);
    }
}
