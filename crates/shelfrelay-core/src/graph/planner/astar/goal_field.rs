//! Exact distance fields to fixed goal sets, the heuristic of [`Planner::astar_to`]: for one set
//! of goal nodes (the nodes of a parking place, say), the cost of the cheapest path from every
//! node to the nearest of them over the whole graph, other robots ignored. Robots on tracks only
//! remove moves, so the field is admissible, and a distance is consistent (`h(u) <= w(u, v) +
//! h(v)` on every edge): the search returns Dijkstra's goal and path and closes little more than
//! the nodes of the shortest paths when nothing is in the way. A field costs one backward
//! Dijkstra over the graph; the planner keeps the [`KEPT`] used last.

use super::{Net, Planner};
use crate::graph::planner::Path;
use crate::graph::{Graph, Node};
use crate::layout::Pos;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// Fields kept at most (the least recently used goes first): 4 bytes per node each.
pub(in crate::graph::planner) const KEPT: usize = 16;

const NONE: u32 = u32::MAX;

/// One field: its goal set (dense ids, sorted, deduplicated), the distances, its last use.
#[derive(Debug, Clone)]
struct Field {
    goals: Box<[u32]>,
    h: Vec<u32>,
    used: u64,
}

/// The fields the planner keeps, for the [`Net`] of one graph.
#[derive(Debug, Clone, Default)]
pub(in crate::graph::planner) struct GoalFields {
    slots: usize,
    fields: Vec<Field>,
    clock: u64,
    key: Vec<u32>,
    heap: BinaryHeap<Reverse<(u32, u32)>>,
}

impl GoalFields {
    /// The index of the field of `goals` (dense ids; built if not kept).
    fn field(&mut self, net: &Net, goals: &[u32]) -> usize {
        if self.slots != net.slots
            || self
                .fields
                .first()
                .is_some_and(|f| f.h.len() != net.node.len())
        {
            self.fields.clear();
            self.slots = net.slots;
        }
        self.clock += 1;
        self.key.clear();
        self.key.extend_from_slice(goals);
        self.key.sort_unstable();
        self.key.dedup();
        if let Some(i) = self.fields.iter().position(|f| *f.goals == *self.key) {
            self.fields[i].used = self.clock;
            return i;
        }
        let mut h = if self.fields.len() >= KEPT {
            let (i, _) = self
                .fields
                .iter()
                .enumerate()
                .min_by_key(|(_, f)| f.used)
                .expect("KEPT > 0");
            let mut old = self.fields.swap_remove(i).h;
            old.iter_mut().for_each(|d| *d = NONE);
            old
        } else {
            vec![NONE; net.node.len()]
        };
        self.heap.clear();
        for &g in &self.key {
            h[g as usize] = 0;
            self.heap.push(Reverse((0, g)));
        }
        while let Some(Reverse((d, v))) = self.heap.pop() {
            if d > h[v as usize] {
                continue;
            }
            for a in net.inn(v) {
                let nd = d.saturating_add(a.cost());
                if nd < h[a.node as usize] {
                    h[a.node as usize] = nd;
                    self.heap.push(Reverse((nd, a.node)));
                }
            }
        }
        self.fields.push(Field {
            goals: self.key.as_slice().into(),
            h,
            used: self.clock,
        });
        self.fields.len() - 1
    }
}

impl Planner {
    /// [`Planner::astar`] with an exact heuristic: the same path (and, when no goal can be
    /// reached, the same closed nodes: every node `start` reaches), closing about the nodes of
    /// the shortest paths where [`Planner::astar`]'s grid bound explores a region around them (a
    /// one-way warehouse's detours). For goals asked for again and again, such as a parking
    /// place: the field of `goals` is built on first use (one backward search of the graph) and
    /// kept with the [`KEPT`] used last.
    ///
    /// Arguments and Returns: as [`Planner::astar`].
    /// Complexity: O((V + E) log V) for a field not kept; then O((V' + E') log V') for the nodes
    /// whose estimate is at most the goal's distance. Memory: 4 bytes per node per field kept.
    ///
    /// Example:
    /// ```
    /// use shelfrelay_core::{graph::{Graph, Weights, Port, planner::Planner}, layout::{named, Pos}};
    /// let layout = named::get("paper-1").unwrap();
    /// let g = Graph::new(&layout, Weights::default());
    /// let mut planner = Planner::new(g.node_slots());
    /// let a = g.node(&layout, Pos::new(0, 11), Port::E);
    /// let b = g.node(&layout, Pos::new(6, 5), Port::N);
    /// let exact = planner.astar_to(&g, a, &[b], |_| false);
    /// assert_eq!(exact, planner.astar(&g, a, &[b], |_| false));
    /// ```
    pub fn astar_to(
        &mut self,
        graph: &Graph,
        start: Node,
        goals: &[Node],
        blocked: impl Fn(Pos) -> bool,
    ) -> Option<Path> {
        self.timed(|p| {
            p.astar_to_search(graph, start, goals, &blocked)
                .map(|(g, d)| p.walk_back(graph, start, g, d, &blocked))
        })
    }

    fn astar_to_search(
        &mut self,
        graph: &Graph,
        start: Node,
        goals: &[Node],
        blocked: &impl Fn(Pos) -> bool,
    ) -> Option<(Node, u32)> {
        let _ = self.begin_geo_search(graph);
        let net = std::mem::take(&mut self.net);
        let mut targets = std::mem::take(&mut self.back);
        targets.clear();
        targets.extend(goals.iter().map(|&g| net.id(g)).filter(|&d| d != NONE));
        let mut fields = std::mem::take(&mut self.goal_fields);
        let found = if targets.is_empty() {
            // No goal is a node: nothing to find; every node `start` reaches is closed.
            let estimate = |_: u32| 0u64;
            self.astar_core(graph, &net, start, estimate, |_| false, blocked)
        } else {
            let f = fields.field(&net, &targets);
            let h = &fields.fields[f].h;
            let estimate = |n: u32| h[n as usize] as u64;
            let is_goal = |n: u32| h[n as usize] == 0 && targets.contains(&n);
            // Exact distances may rise by more than an edge's cost along an edge (one-way
            // tracks): keys may jump past the queue's ring (they overflow into its heap).
            let found = self.astar_core(graph, &net, start, estimate, is_goal, blocked);
            found
        };
        self.goal_fields = fields;
        self.back = targets;
        self.net = net;
        found
    }
}

#[cfg(test)]
mod tests {
    use crate::graph::planner::Planner;
    use crate::graph::{Graph, Node, Port, Weights};
    use crate::layout::{named, Pos};
    use rand::{Rng, SeedableRng};

    /// Property: on paper and family layouts, with random blocked cells, `astar_to` returns
    /// Dijkstra's path (or none), for more goal sets than the planner keeps fields of, and a
    /// failed search closes what Dijkstra's search reaches.
    #[test]
    fn astar_to_agrees_with_dijkstra_and_closes_the_reachable_when_it_fails() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(25);
        let (mut found, mut failed) = (0, 0);
        for name in ["paper-1", "paper-2", "large-20x20"] {
            let l = named::get(name).unwrap();
            let g = Graph::new(&l, Weights::default());
            let mut p = Planner::new(g.node_slots());
            let nodes: Vec<Node> = (0..g.node_slots() as u32)
                .map(Node)
                .filter(|&n| g.is_node(n))
                .collect();
            let cells: Vec<Pos> = {
                let mut c: Vec<Pos> = nodes.iter().map(|&n| g.cell_of(n)).collect();
                c.dedup();
                c
            };
            for round in 0..120 {
                let start = nodes[rng.random_range(0..nodes.len())];
                let place = cells[rng.random_range(0..cells.len())];
                let goals: Vec<Node> = Port::ALL.iter().map(|&s| g.node(&l, place, s)).collect();
                let walls: Vec<Pos> = (0..rng.random_range(0..30))
                    .map(|_| cells[rng.random_range(0..cells.len())])
                    .collect();
                let blocked = |c: Pos| walls.contains(&c);
                let want = p.shortest_path(&g, start, |n| goals.contains(&n), blocked);
                let got = p.astar_to(&g, start, &goals, blocked);
                assert_eq!(got, want, "{name} round {round}: {start:?} to {place:?}");
                if want.is_some() {
                    found += 1;
                } else {
                    failed += 1;
                    let reach: Vec<bool> = {
                        let r = p.reachable(&g, start, blocked);
                        nodes.iter().map(|&n| r(n)).collect()
                    };
                    let _ = p.astar_to(&g, start, &goals, blocked);
                    let closed = p.closed_in_last_search();
                    for (k, &n) in nodes.iter().enumerate() {
                        assert_eq!(closed(n), reach[k], "{name} round {round}: node {n:?}");
                    }
                }
            }
        }
        assert!(
            found > 100 && failed > 10,
            "both cases seen: {found} found, {failed} failed"
        );
    }
}
