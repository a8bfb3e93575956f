//! The queue of the planner's A* searches: buckets in a ring over the keys (Dial's queue), with
//! an overflow heap for keys beyond the ring.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// A* keys grow monotonically and, with a consistent heuristic on a symmetric graph (or one with
/// moves left out, as one-way tracks do: the grid heuristics are consistent on every move), a key pushed
/// is at most `2 * max edge cost` above the key popped last: a ring of that many buckets gives
/// O(1) pushes and pops (Dial's queue). Within a key, the order does not matter to A*'s result
/// (every node whose key is at most the goal's distance is closed, each at its exact distance).
/// A key beyond the ring (an exact heuristic may rise along a one-way edge by more than the edge
/// costs, and weights may be too large for a small ring) waits in an overflow heap until the ring
/// reaches it: keys still come out in order, and each key moves from the heap to the ring once.
#[derive(Debug, Clone, Default)]
pub(in crate::graph::planner) struct MonotoneQueue {
    buckets: Vec<Vec<u32>>,
    /// The key of the bucket being emptied; every key in the ring is in `cur..cur + buckets.len()`,
    /// every key in `over` at least `cur + buckets.len()` once moved past.
    cur: u64,
    /// `buckets.len() - 1` (the length is a power of two).
    mask: u64,
    /// Entries in the ring.
    len: usize,
    /// The largest key put in the ring since the last reset.
    top: u64,
    /// Keys beyond the ring, smallest first.
    over: BinaryHeap<Reverse<(u64, u32)>>,
}

/// Largest ring [`MonotoneQueue`] uses (a power of two); keys beyond it overflow into its heap.
const MAX_BUCKETS: u64 = 4096;

/// Smallest ring: searches with an exact heuristic (keys may jump by more than an edge's cost
/// along a one-way edge) overflow little, and one ring size for every search means no ring is
/// allocated again between searches.
const MIN_BUCKETS: u64 = 1024;

impl MonotoneQueue {
    /// Empties the queue for keys from `first` on; a key pushed may be any key at least the one
    /// popped last (those more than the ring above it overflow).
    pub(super) fn reset(&mut self, max_edge: u64, first: u64) {
        // A power of two, so a key's bucket is `key & mask` (no division per push and pop).
        let ring = (2 * max_edge + 1)
            .next_power_of_two()
            .clamp(MIN_BUCKETS, MAX_BUCKETS);
        self.over.clear();
        if self.buckets.len() as u64 != ring {
            self.buckets = vec![Vec::new(); ring as usize];
        } else if self.len > 0 {
            // What the last search left: keys from `cur` to `top` (at most a ring).
            for k in self.cur..=self.top.min(self.cur + self.mask) {
                self.buckets[(k & self.mask) as usize].clear();
            }
        }
        self.mask = ring - 1;
        self.cur = first;
        self.top = first;
        self.len = 0;
    }

    #[inline]
    pub(super) fn push(&mut self, key: u64, n: u32) {
        debug_assert!(key >= self.cur, "A* keys do not fall");
        if key - self.cur > self.mask {
            self.over.push(Reverse((key, n)));
            return;
        }
        self.buckets[(key & self.mask) as usize].push(n);
        self.len += 1;
        self.top = self.top.max(key);
    }

    /// Moves the overflowed keys the ring now reaches into it.
    #[inline]
    fn take_in(&mut self) {
        while let Some(&Reverse((k, n))) = self.over.peek() {
            if k - self.cur > self.mask {
                break;
            }
            self.over.pop();
            self.buckets[(k & self.mask) as usize].push(n);
            self.len += 1;
            self.top = self.top.max(k);
        }
    }

    #[inline]
    pub(super) fn pop(&mut self) -> Option<(u64, u32)> {
        if self.len == 0 {
            // The ring is empty: on to the smallest overflowed key.
            let &Reverse((k, _)) = self.over.peek()?;
            self.cur = k;
            self.take_in();
        }
        loop {
            if let Some(n) = self.buckets[(self.cur & self.mask) as usize].pop() {
                self.len -= 1;
                return Some((self.cur, n));
            }
            self.cur += 1;
            if !self.over.is_empty() {
                self.take_in();
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// Property: whatever the jumps of the keys pushed (within the ring, past it, far past it),
    /// the keys come out in order, every entry once, and a reset empties what a search left.
    #[test]
    fn keys_come_out_in_order_past_the_ring_and_after_a_reset() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
        let mut q = MonotoneQueue::default();
        for round in 0..200 {
            let first = rng.random_range(0..5000u64);
            q.reset(22, first);
            let mut pushed = vec![(first, 0u32)];
            q.push(first, 0);
            let mut last = first;
            let mut popped = Vec::new();
            // A search: pop, push a few keys at least the one popped; stop early on some rounds.
            while let Some((k, n)) = q.pop() {
                assert!(k >= last, "round {round}: {k} after {last}");
                last = k;
                popped.push((k, n));
                if popped.len() > 300 || (round % 3 == 0 && popped.len() > 40) {
                    break;
                }
                for _ in 0..rng.random_range(0..4) {
                    let jump = match rng.random_range(0..10) {
                        0 => rng.random_range(0..100_000),
                        1..=2 => rng.random_range(0..3000),
                        _ => rng.random_range(0..45),
                    };
                    let id = pushed.len() as u32;
                    pushed.push((k + jump, id));
                    q.push(k + jump, id);
                }
            }
            if round % 3 != 0 && popped.len() <= 300 {
                popped.sort_unstable();
                pushed.sort_unstable();
                assert_eq!(popped, pushed, "round {round}: every entry once");
            }
        }
    }
}
