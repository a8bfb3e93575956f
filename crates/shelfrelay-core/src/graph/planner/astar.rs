//! The A* machinery of the [`Planner`]: the grid table the heuristics read ([`Geo`]), the
//! bucket queue of monotone keys, the search ([`Planner::astar_search`], and the column heuristic
//! of [`Planner::nearest_in_columns`]) and the walk back from the goal that returns Dijkstra's own
//! path (see the opening comment of `planner.rs` for why the paths are the same).

use super::{Path, Planner};
use crate::graph::{Graph, Node};
use crate::layout::Pos;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// The axis a robot on a node faces: along x (a horizontal track, a turntable's E or W side) or
/// along y. Moving along x needs the first, along y the second; a turn switches them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct Geo {
    pub(super) x: i32,
    pub(super) y: i32,
    pub(super) vertical: bool,
}

/// A* keys grow monotonically and, with a consistent heuristic on a symmetric graph, a key pushed
/// is at most `2 * max edge cost` above the key popped last: a ring of that many buckets gives
/// O(1) pushes and pops (Dial's queue). Within a key, the order does not matter to A*'s result.
/// Weights too large for a small ring fall back to a binary heap.
#[derive(Debug, Clone, Default)]
pub(super) struct MonotoneQueue {
    buckets: Vec<Vec<u32>>,
    /// The key of the bucket being emptied; every key queued is in `cur..cur + buckets.len()`.
    cur: u64,
    /// `buckets.len() - 1` (the length is a power of two).
    mask: u64,
    len: usize,
    heap: BinaryHeap<Reverse<(u64, u32)>>,
    use_heap: bool,
}

/// Largest ring [`MonotoneQueue`] uses (a power of two); above it, the heap.
const MAX_BUCKETS: u64 = 4096;

impl MonotoneQueue {
    fn reset(&mut self, max_edge: u64, first: u64) {
        // A power of two, so a key's bucket is `key & mask` (no division per push and pop).
        let ring = (2 * max_edge + 1).next_power_of_two();
        self.use_heap = ring > MAX_BUCKETS;
        self.heap.clear();
        for b in &mut self.buckets {
            b.clear();
        }
        if !self.use_heap && self.buckets.len() as u64 != ring {
            self.buckets = vec![Vec::new(); ring as usize];
        }
        self.mask = ring - 1;
        self.cur = first;
        self.len = 0;
    }

    #[inline]
    fn push(&mut self, key: u64, n: u32) {
        if self.use_heap {
            self.heap.push(Reverse((key, n)));
            return;
        }
        debug_assert!(
            key >= self.cur && key < self.cur + self.buckets.len() as u64,
            "A* keys stay in the ring"
        );
        self.buckets[(key & self.mask) as usize].push(n);
        self.len += 1;
    }

    #[inline]
    fn pop(&mut self) -> Option<(u64, u32)> {
        if self.use_heap {
            return self.heap.pop().map(|Reverse(x)| x);
        }
        if self.len == 0 {
            return None;
        }
        loop {
            if let Some(n) = self.buckets[(self.cur & self.mask) as usize].pop() {
                self.len -= 1;
                return Some((self.cur, n));
            }
            self.cur += 1;
        }
    }
}

/// What A* knows of one node in the current search (one record, so one cache line per node):
/// `stamp == generation` when it has been reached (then `dist` and `estimate` hold), `closed ==
/// generation` when its distance is final.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct AState {
    pub(super) stamp: u32,
    pub(super) closed: u32,
    pub(super) dist: u32,
    pub(super) estimate: u32,
}

/// A goal of an A* search, with its place on the grid for the heuristic.
#[derive(Debug, Clone, Copy)]
pub(super) struct Target {
    node: Node,
    geo: Geo,
}

impl Planner {
    pub(super) fn build_geo(&mut self, graph: &Graph) {
        let slots = graph.node_slots();
        self.geo = (0..slots)
            .map(|i| {
                let n = Node(i as u32);
                let c = graph.cell_of(n);
                let turntable = graph.is_node(n)
                    && (i % 4 != 0 || (i + 1 < slots && graph.is_node(Node(i as u32 + 1))));
                let vertical = if turntable {
                    graph.port_of(n).is_vertical()
                } else {
                    graph.edges(n).iter().any(|e| graph.cell_of(e.to).y != c.y)
                };
                Geo {
                    x: c.x as i32,
                    y: c.y as i32,
                    vertical,
                }
            })
            .collect();
    }

    /// The heuristic of `n` towards `targets`.
    #[inline]
    fn estimate_of(geo: &[Geo], targets: &[Target], gf: u64, gt: u64, n: Node) -> u64 {
        let v = geo[n.0 as usize];
        let mut best = u64::MAX;
        for t in targets {
            let (dx, dy) = (
                (v.x - t.geo.x).unsigned_abs(),
                (v.y - t.geo.y).unsigned_abs(),
            );
            let turns = if v.vertical != t.geo.vertical {
                1
            } else if (v.vertical && dx != 0) || (!v.vertical && dy != 0) {
                2
            } else {
                0
            };
            best = best.min(gf * (dx as u64 + dy as u64) + gt * turns);
        }
        best
    }

    /// Counts a search and builds the cell-geometry table for `graph` if needed; returns the
    /// weights the heuristics use, `(gf, gt)`.
    fn begin_geo_search(&mut self, graph: &Graph) -> (u64, u64) {
        self.searches += 1;
        if self.geo.len() != graph.node_slots() {
            self.build_geo(graph);
        }
        let w = graph.weights();
        (w.gf as u64, w.gt as u64)
    }

    /// A* towards the current `targets` (see [`Planner::astar`]).
    pub(super) fn astar_search(
        &mut self,
        graph: &Graph,
        start: Node,
        goals: &[Node],
        blocked: &impl Fn(Pos) -> bool,
    ) -> Option<(Node, u32)> {
        let (gf, gt) = self.begin_geo_search(graph);
        let mut targets = std::mem::take(&mut self.targets);
        targets.clear();
        for &g in goals {
            targets.push(Target {
                node: g,
                geo: self.geo[g.0 as usize],
            });
        }
        let geo = std::mem::take(&mut self.geo);
        let found = {
            let estimate = |n: Node| Planner::estimate_of(&geo, &targets, gf, gt, n);
            let is_goal = |n: Node| targets.iter().any(|t| t.node == n);
            self.astar_core(graph, &geo, start, estimate, is_goal, blocked)
        };
        self.geo = geo;
        self.targets = targets;
        found
    }

    /// The search of [`Planner::nearest_in_columns`], with its column heuristic.
    pub(super) fn nearest_in_columns_search(
        &mut self,
        graph: &Graph,
        start: Node,
        columns: &[bool],
        is_goal: impl Fn(Node) -> bool,
        blocked: impl Fn(Pos) -> bool,
    ) -> Option<(Node, u32)> {
        let (gf, gt) = self.begin_geo_search(graph);
        // near[x]: columns to the nearest goal column (0 if x is one); other[x]: to the nearest
        // goal column other than x. u32::MAX / 4 where there is none.
        const FAR: u64 = u32::MAX as u64 / 4;
        let width = columns.len();
        let mut near = std::mem::take(&mut self.col_near);
        let mut other = std::mem::take(&mut self.col_other);
        near.clear();
        near.resize(width, FAR);
        other.clear();
        other.resize(width, FAR);
        let mut last: Option<usize> = None;
        for x in 0..width {
            if let Some(l) = last {
                other[x] = (x - l) as u64;
            }
            if columns[x] {
                last = Some(x);
            }
        }
        last = None;
        for x in (0..width).rev() {
            if let Some(l) = last {
                other[x] = other[x].min((l - x) as u64);
            }
            if columns[x] {
                last = Some(x);
            }
            near[x] = if columns[x] { 0 } else { other[x] };
        }
        let geo_owned = std::mem::take(&mut self.geo);
        let (geo, near_r, other_r) = (&geo_owned, &near, &other);
        let estimate = |n: Node| -> u64 {
            let v = geo[n.0 as usize];
            let x = v.x as usize;
            if v.vertical {
                let here = if columns[x] { 0 } else { u64::MAX };
                here.min(gf * other_r[x] + 2 * gt)
            } else {
                gt + gf * near_r[x]
            }
        };
        let found = self.astar_core(graph, geo, start, estimate, is_goal, &blocked);
        self.last_nearest = found.map(|(g, d)| (self.searches, start, g, d));
        self.geo = geo_owned;
        self.col_near = near;
        self.col_other = other;
        found
    }

    /// A* proper: the goal Dijkstra would settle first and its distance. Keeps closing nodes until
    /// the smallest estimate left exceeds that distance, so every node of every shortest path to
    /// it is closed for [`Planner::walk_back`], and every goal as near as the first is seen.
    /// `estimate` must be consistent and zero on goals.
    fn astar_core(
        &mut self,
        graph: &Graph,
        geo: &[Geo],
        start: Node,
        estimate: impl Fn(Node) -> u64,
        is_goal: impl Fn(Node) -> bool,
        blocked: &impl Fn(Pos) -> bool,
    ) -> Option<(Node, u32)> {
        let gen = self.next_generation();
        let mut heap = std::mem::take(&mut self.aheap);
        let w = graph.weights();
        let s = start.0 as usize;
        // Clamped as every estimate is (the clamp keeps it consistent).
        let h = estimate(start).min(u32::MAX as u64);
        self.astate[s] = AState {
            stamp: gen,
            closed: 0,
            dist: 0,
            estimate: h as u32,
        };
        heap.reset(w.gt.max(w.gs).max(w.gf) as u64, h);
        heap.push(h, start.0);
        let mut found: Option<(Node, u32)> = None;
        while let Some((f, n)) = heap.pop() {
            if let Some((_, d)) = found {
                if f > d as u64 {
                    break;
                }
            }
            let ni = n as usize;
            if self.astate[ni].closed == gen {
                continue;
            }
            self.astate[ni].closed = gen;
            self.settled += 1;
            let d = self.astate[ni].dist;
            let node = Node(n);
            if is_goal(node) {
                match found {
                    None => found = Some((node, d)),
                    Some((g, gd)) if d == gd && node.0 < g.0 => found = Some((node, d)),
                    _ => {}
                }
            }
            // A node's cell is its id / 4 (see `Graph::cell_of`); positions from the table.
            let here = n >> 2;
            for e in graph.edges(node) {
                let ti = e.to.0 as usize;
                let st = self.astate[ti];
                if st.closed == gen {
                    continue;
                }
                let nd = d + e.cost;
                let seen = st.stamp == gen;
                if seen && st.dist <= nd {
                    continue;
                }
                if e.to.0 >> 2 != here {
                    let g = geo[ti];
                    if blocked(Pos::new(g.x as u32, g.y as u32)) {
                        continue;
                    }
                }
                let est = if seen {
                    st.estimate
                } else {
                    estimate(e.to).min(u32::MAX as u64) as u32
                };
                self.astate[ti] = AState {
                    stamp: gen,
                    closed: st.closed,
                    dist: nd,
                    estimate: est,
                };
                heap.push(nd as u64 + est as u64, e.to.0);
            }
        }
        self.aheap = heap;
        found
    }

    /// The path Dijkstra would return to `goal`, from the exact distances of the closed nodes:
    /// from the goal back to `start`, each node's predecessor is its tight neighbour with the
    /// smallest `(distance, id)`, as Dijkstra's first relaxation at the final distance.
    pub(super) fn walk_back(
        &self,
        graph: &Graph,
        start: Node,
        goal: Node,
        cost: u32,
        blocked: &impl Fn(Pos) -> bool,
    ) -> Path {
        let gen = self.generation;
        let mut nodes = vec![goal];
        let mut v = goal;
        while v != start {
            let dv = self.astate[v.0 as usize].dist;
            let cv = graph.cell_of(v);
            let enter_ok = !blocked(cv);
            let mut best: Option<(u32, u32)> = None;
            for e in graph.edges(v) {
                let u = e.to;
                let ui = u.0 as usize;
                let su = self.astate[ui];
                if su.closed != gen || su.dist.checked_add(e.cost) != Some(dv) {
                    continue;
                }
                if graph.cell_of(u) != cv && !enter_ok {
                    continue;
                }
                let key = (su.dist, u.0);
                if best.is_none_or(|b| key < b) {
                    best = Some(key);
                }
            }
            let (_, u) =
                best.expect("a closed node other than the start has a tight closed predecessor");
            v = Node(u);
            nodes.push(v);
        }
        nodes.reverse();
        Path { cost, nodes }
    }
}
