//! Shortest paths over the [`Graph`]: plain functions with goal and obstacle closures.

use super::{Graph, Node};
use crate::layout::Pos;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// A path `P = [T(x0, y0), ..., T(xi, yi)]` through the graph, the start node first.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Path {
    /// Sum of the edge weights along the path, in steps.
    pub cost: u32,
    /// The nodes, start first, goal last.
    pub nodes: Vec<Node>,
}

/// Reusable search buffers, so a run plans thousands of paths without allocating each time.
#[derive(Debug, Clone)]
pub struct Planner {
    dist: Vec<u32>,
    prev: Vec<u32>,
    stamp: Vec<u32>,
    generation: u32,
    heap: BinaryHeap<Reverse<(u32, u32)>>,
    /// Number of searches made (a metric of the planner's work).
    pub searches: u64,
    /// Number of nodes settled over all searches.
    pub settled: u64,
}

impl Planner {
    /// Buffers for a graph with `slots` node slots ([`Graph::node_slots`]).
    pub fn new(slots: usize) -> Planner {
        Planner {
            dist: vec![u32::MAX; slots],
            prev: vec![u32::MAX; slots],
            stamp: vec![0; slots],
            generation: 0,
            heap: BinaryHeap::new(),
            searches: 0,
            settled: 0,
        }
    }

    /// Dijkstra's shortest path from `start` to the nearest node for which `is_goal` holds.
    ///
    /// Arguments: `blocked(cell)` says which cells the path may not enter (the start cell is
    /// always allowed). Returns the path, or `None` when no goal can be reached.
    /// Complexity: O((V + E) log V) in the part of the graph nearer than the goal.
    ///
    /// Example:
    /// ```
    /// use shelfrelay_core::{graph::{Graph, Weights, Port, planner::Planner}, layout::{named, Pos}};
    /// let layout = named::get("paper-1").unwrap();
    /// let g = Graph::new(&layout, Weights::default());
    /// let mut planner = Planner::new(g.node_slots());
    /// let a = g.node(&layout, Pos::new(2, 1), Port::N);
    /// let b = g.node(&layout, Pos::new(2, 5), Port::N);
    /// assert_eq!(planner.shortest_path(&g, a, |n| n == b, |_| false).unwrap().cost, 4);
    /// ```
    pub fn shortest_path(
        &mut self,
        graph: &Graph,
        start: Node,
        is_goal: impl Fn(Node) -> bool,
        blocked: impl Fn(Pos) -> bool,
    ) -> Option<Path> {
        self.searches += 1;
        self.generation = self.generation.wrapping_add(1);
        if self.generation == 0 {
            self.stamp.iter_mut().for_each(|s| *s = 0);
            self.generation = 1;
        }
        let gen = self.generation;
        self.heap.clear();
        let s = start.0 as usize;
        self.stamp[s] = gen;
        self.dist[s] = 0;
        self.prev[s] = u32::MAX;
        self.heap.push(Reverse((0, start.0)));
        while let Some(Reverse((d, n))) = self.heap.pop() {
            let ni = n as usize;
            if d > self.dist[ni] {
                continue;
            }
            self.settled += 1;
            let node = Node(n);
            if is_goal(node) {
                return Some(self.path_to(node, d));
            }
            let here = graph.cell_of(node);
            for e in graph.edges(node) {
                let ti = e.to.0 as usize;
                let nd = d + e.cost;
                if self.stamp[ti] == gen && self.dist[ti] <= nd {
                    continue;
                }
                let there = graph.cell_of(e.to);
                if there != here && blocked(there) {
                    continue;
                }
                self.stamp[ti] = gen;
                self.dist[ti] = nd;
                self.prev[ti] = n;
                self.heap.push(Reverse((nd, e.to.0)));
            }
        }
        None
    }

    fn path_to(&self, goal: Node, cost: u32) -> Path {
        let mut nodes = vec![goal];
        let mut n = goal.0;
        while self.prev[n as usize] != u32::MAX {
            n = self.prev[n as usize];
            nodes.push(Node(n));
        }
        nodes.reverse();
        Path { cost, nodes }
    }

    /// Searches the whole graph from `start` (not entering `blocked` cells) and returns a test of
    /// which nodes it reached. The test borrows the planner's buffers until dropped.
    ///
    /// Complexity: O((V + E) log V).
    pub fn reachable(&mut self, graph: &Graph, start: Node, blocked: impl Fn(Pos) -> bool) -> impl Fn(Node) -> bool + '_ {
        let _ = self.shortest_path(graph, start, |_| false, blocked);
        let generation = self.generation;
        move |n: Node| self.stamp[n.0 as usize] == generation
    }

    /// The cost from `start` to every node (`u32::MAX` where unreachable), ignoring obstacles:
    /// a distance table, used to compare planners and to find the nearest of many targets.
    ///
    /// Complexity: O((V + E) log V).
    pub fn distances(&mut self, graph: &Graph, start: Node) -> Vec<u32> {
        let _ = self.shortest_path(graph, start, |_| false, |_| false);
        (0..graph.node_slots())
            .map(|i| if self.stamp[i] == self.generation { self.dist[i] } else { u32::MAX })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::graph::{Port, Weights};
    use crate::layout::named;

    #[test]
    fn turntable_straight_costs_gs_and_turn_costs_gt() {
        let l = named::get("paper-1").unwrap();
        let g = Graph::new(&l, Weights::default());
        let mut p = Planner::new(g.node_slots());
        // (2, 0) is the turntable where alley 2 meets the top corridor.
        let w = g.node(&l, Pos::new(2, 0), Port::W);
        let e = g.node(&l, Pos::new(2, 0), Port::E);
        let s = g.node(&l, Pos::new(2, 0), Port::S);
        assert_eq!(p.shortest_path(&g, w, |n| n == e, |_| false).unwrap().cost, 1);
        assert_eq!(p.shortest_path(&g, w, |n| n == s, |_| false).unwrap().cost, 22);
    }
}
