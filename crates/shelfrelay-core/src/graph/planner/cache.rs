//! The path cache of [`Planner::astar_avoiding`]: the paths found, by question (start, goals, the
//! one cell avoided), in two generations so memory stays bounded.

use super::{Path, Planner};
use crate::graph::{Graph, Node};
use crate::layout::Pos;
use std::collections::HashMap;
use std::hash::Hasher;

/// Paths a generation of [`PathCache`] holds before it becomes the old one, and their nodes
/// (at most about 15 MB per generation; large-100x50 with 50 robots peaks at about 33 MB).
const CACHE_ENTRIES: usize = 1 << 15;
const CACHE_NODES: usize = 1 << 21;

/// The path cache's keys are hashes already ([`PathCache::key`]): its map uses them as they are.
#[derive(Debug, Clone, Copy, Default)]
struct KeyHasher(u64);

impl Hasher for KeyHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0 << 8) | b as u64;
        }
    }
    fn write_u64(&mut self, v: u64) {
        self.0 = v;
    }
}

type KeyHash = std::hash::BuildHasherDefault<KeyHasher>;

/// One answer of [`Planner::astar_avoiding`]: the question (to check the key's hash), the path (or
/// none) and the nodes its search settled.
#[derive(Debug, Clone)]
struct CacheEntry {
    start: Node,
    avoid: Option<Pos>,
    goals: Box<[Node]>,
    path: Option<Path>,
    settled: u64,
}

/// A bounded cache of the paths [`Planner::astar_avoiding`] found, close to least-recently-used:
/// two generations of at most [`CACHE_ENTRIES`] paths (and [`CACHE_NODES`] nodes); when the
/// current one is full it becomes the old one and the old one is dropped, and a path found in the
/// old one moves to the current one. So memory stays bounded (two generations) and paths asked
/// for again and again stay.
#[derive(Debug, Clone, Default)]
pub(super) struct PathCache {
    cur: HashMap<u64, CacheEntry, KeyHash>,
    old: HashMap<u64, CacheEntry, KeyHash>,
    cur_nodes: usize,
    /// The graph the paths are of (its node slots and weights); another graph clears the cache.
    graph: Option<(usize, crate::graph::Weights)>,
}

impl PathCache {
    /// The question's hash (FxHash's mixing step per word, then a finalizer that spreads every
    /// bit, as the map uses it unhashed: see [`KeyHasher`]).
    fn key(start: Node, goals: &[Node], avoid: Option<Pos>) -> u64 {
        let mut h = 0u64;
        let mut mix = |v: u64| h = (h.rotate_left(5) ^ v).wrapping_mul(0x517c_c1b7_2722_0a95);
        mix(start.0 as u64);
        mix(avoid.map_or(0, |p| (1 << 63) | ((p.x as u64) << 32) | p.y as u64));
        for g in goals {
            mix(g.0 as u64);
        }
        h ^= h >> 33;
        h = h.wrapping_mul(0xff51_afd7_ed55_8ccd);
        h ^ (h >> 33)
    }

    fn get(
        &mut self,
        key: u64,
        start: Node,
        goals: &[Node],
        avoid: Option<Pos>,
    ) -> Option<&CacheEntry> {
        let same = |e: &CacheEntry| e.start == start && e.avoid == avoid && *e.goals == *goals;
        if !self.cur.get(&key).is_some_and(same) {
            let e = self.old.remove(&key).filter(same)?;
            self.insert(key, e);
        }
        self.cur.get(&key)
    }

    fn insert(&mut self, key: u64, e: CacheEntry) {
        if self.cur.len() >= CACHE_ENTRIES || self.cur_nodes >= CACHE_NODES {
            let fresh = HashMap::with_capacity_and_hasher(self.cur.len(), KeyHash::default());
            self.old = std::mem::replace(&mut self.cur, fresh);
            self.cur_nodes = 0;
        }
        self.cur_nodes += e.path.as_ref().map_or(0, |p| p.nodes.len()) + e.goals.len();
        if let Some(prev) = self.cur.insert(key, e) {
            self.cur_nodes -= prev.path.as_ref().map_or(0, |p| p.nodes.len()) + prev.goals.len();
        }
    }
}

impl Planner {
    /// [`Planner::astar`] around one cell at most, `avoid`: the path is a function of `start`,
    /// `goals` and `avoid` alone (the graph never changes), so with [`Planner::cache_on`] a
    /// question asked before is answered with the path found then, without searching. Call it
    /// only where the path may depend on nothing else (not where it keeps out of the cells other
    /// robots are on), and with one graph (another graph clears the cache).
    ///
    /// Arguments: `goals` as [`Planner::astar`] (the same goals in another order are another
    /// question); `avoid`: the one cell the path may not enter (the start's cell is allowed).
    /// Returns: what [`Planner::astar`] returns. It counts as one search of the nodes that search
    /// settled in [`Planner::searches`] and [`Planner::settled`] whether cached or not; a cached
    /// answer does not change [`Planner::closed_in_last_search`].
    /// Complexity: O(|goals|) for a cached path plus copying it; else that of [`Planner::astar`].
    /// Memory: at most 2 x 2^15 paths and 2 x 2^21 of their nodes.
    ///
    /// Example:
    /// ```
    /// use shelfrelay_core::{graph::{Graph, Weights, Port, planner::Planner}, layout::{named, Pos}};
    /// let layout = named::get("paper-1").unwrap();
    /// let g = Graph::new(&layout, Weights::default());
    /// let mut planner = Planner::new(g.node_slots());
    /// let a = g.node(&layout, Pos::new(0, 11), Port::E);
    /// let b = g.node(&layout, Pos::new(6, 5), Port::N);
    /// let first = planner.astar_avoiding(&g, a, &[b], None);
    /// assert_eq!(planner.astar_avoiding(&g, a, &[b], None), first);
    /// assert_eq!((planner.searches, planner.cache_hits), (2, 1));
    /// assert_eq!(first, planner.astar(&g, a, &[b], |_| false));
    /// ```
    pub fn astar_avoiding(
        &mut self,
        graph: &Graph,
        start: Node,
        goals: &[Node],
        avoid: Option<Pos>,
    ) -> Option<Path> {
        let mut path = Path::default();
        self.astar_avoiding_into(graph, start, goals, avoid, &mut path)
            .then_some(path)
    }

    /// [`Planner::astar_avoiding`] into `out`: the same path written over `out`, whose node
    /// buffer is reused (a cached answer is copied, not allocated); `out` is left as it was when
    /// no goal can be reached.
    ///
    /// Returns: whether a path was found.
    pub fn astar_avoiding_into(
        &mut self,
        graph: &Graph,
        start: Node,
        goals: &[Node],
        avoid: Option<Pos>,
        out: &mut Path,
    ) -> bool {
        if !self.cache_on {
            return self.astar_into(graph, start, goals, |c| Some(c) == avoid, out);
        }
        self.timed(|p| {
            let id = (graph.node_slots(), graph.weights());
            if p.cache.graph != Some(id) {
                p.cache = PathCache {
                    graph: Some(id),
                    ..PathCache::default()
                };
            }
            let key = PathCache::key(start, goals, avoid);
            if let Some(e) = p.cache.get(key, start, goals, avoid) {
                p.searches += 1;
                p.settled += e.settled;
                p.cache_hits += 1;
                return match &e.path {
                    Some(path) => {
                        out.cost = path.cost;
                        out.nodes.clear();
                        out.nodes.extend_from_slice(&path.nodes);
                        true
                    }
                    None => false,
                };
            }
            let settled0 = p.settled;
            let blocked = |c: Pos| Some(c) == avoid;
            let found = match p.astar_search(graph, start, goals, &blocked) {
                Some((g, d)) => {
                    p.walk_back_into(graph, start, g, d, &blocked, out);
                    true
                }
                None => false,
            };
            let e = CacheEntry {
                start,
                avoid,
                goals: goals.into(),
                path: found.then(|| out.clone()),
                settled: p.settled - settled0,
            };
            p.cache.insert(key, e);
            found
        })
    }
}

impl Planner {
    /// Readies this planner for another run over the same graph (`world/carry.rs`): the counters
    /// and timing start again from zero and nothing of the last run's searches is asked about
    /// (the last nearest search, the lately-walled counter); what it learnt of the graph stays (the
    /// path cache, the distance fields, the buffers). Every answer is then the one a new planner
    /// gives, and so are the counters: a cached path counts as the search that found it.
    pub fn next_run(&mut self) {
        self.last_nearest = None;
        self.walled_lately = 4;
        self.cache_on = true;
        self.cache_hits = 0;
        self.searches = 0;
        self.settled = 0;
        self.timing = false;
        self.time_ns = 0;
    }
}
