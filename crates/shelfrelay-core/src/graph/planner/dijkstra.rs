//! Dijkstra's searches of the [`Planner`]: the reference shortest path, searches bounded by what
//! the caller looks for, reachability and distance tables.

use super::{Path, Planner};
use crate::graph::{Graph, Node};
use crate::layout::Pos;
use std::cmp::Reverse;

impl Planner {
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
        self.timed(|p| {
            p.dijkstra(graph, start, is_goal, blocked)
                .map(|(g, d)| p.path_to(g, d))
        })
    }

    /// Dijkstra's search proper: the first goal settled and its distance.
    pub(super) fn dijkstra(
        &mut self,
        graph: &Graph,
        start: Node,
        is_goal: impl Fn(Node) -> bool,
        blocked: impl Fn(Pos) -> bool,
    ) -> Option<(Node, u32)> {
        self.dijkstra_visit(graph, start, |n, _| is_goal(n), blocked)
    }

    /// Dijkstra's search from `start` that shows `stop(node, distance)` every node as it settles
    /// them, in `(distance, node id)` order, and ends at the first node for which it returns
    /// `true` (that node and its distance), or `None` when every reachable node was shown: a
    /// search bounded by what the caller is looking for, such as the `k` nearest of many goals.
    ///
    /// Arguments: `blocked(cell)` as [`Planner::shortest_path`].
    /// Complexity: O((V + E) log V) in the part of the graph nearer than where it stops.
    ///
    /// Example:
    /// ```
    /// use shelfrelay_core::{graph::{Graph, Weights, Port, planner::Planner}, layout::{named, Pos}};
    /// let layout = named::get("paper-1").unwrap();
    /// let g = Graph::new(&layout, Weights::default());
    /// let mut planner = Planner::new(g.node_slots());
    /// let a = g.node(&layout, Pos::new(2, 1), Port::N);
    /// let mut order = Vec::new();
    /// planner.settle_until(&g, a, |n, d| { order.push(d); order.len() == 5 }, |_| false);
    /// assert_eq!(order.len(), 5);
    /// assert!(order.windows(2).all(|w| w[0] <= w[1]));
    /// ```
    pub fn settle_until(
        &mut self,
        graph: &Graph,
        start: Node,
        stop: impl FnMut(Node, u32) -> bool,
        blocked: impl Fn(Pos) -> bool,
    ) -> Option<(Node, u32)> {
        self.timed(|p| p.dijkstra_visit(graph, start, stop, blocked))
    }

    fn dijkstra_visit(
        &mut self,
        graph: &Graph,
        start: Node,
        mut stop: impl FnMut(Node, u32) -> bool,
        blocked: impl Fn(Pos) -> bool,
    ) -> Option<(Node, u32)> {
        self.searches += 1;
        let gen = self.next_generation();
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
            if stop(node, d) {
                return Some((node, d));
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

    /// The first goal Dijkstra's search settles (the smallest `(distance, node id)` among the
    /// reachable goals), without building its path.
    ///
    /// Arguments and Returns: as [`Planner::shortest_path`], but the goal node and its distance.
    /// Complexity: O((V + E) log V) in the part of the graph nearer than the goal.
    pub fn first_goal(
        &mut self,
        graph: &Graph,
        start: Node,
        is_goal: impl Fn(Node) -> bool,
        blocked: impl Fn(Pos) -> bool,
    ) -> Option<(Node, u32)> {
        self.timed(|p| p.dijkstra(graph, start, is_goal, blocked))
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
    pub fn reachable(
        &mut self,
        graph: &Graph,
        start: Node,
        blocked: impl Fn(Pos) -> bool,
    ) -> impl Fn(Node) -> bool + '_ {
        let _ = self.dijkstra(graph, start, |_| false, blocked);
        let generation = self.generation;
        move |n: Node| self.stamp[n.0 as usize] == generation
    }

    /// The cost from `start` to every node (`u32::MAX` where unreachable), ignoring obstacles:
    /// a distance table, used to compare planners and to find the nearest of many targets.
    ///
    /// Complexity: O((V + E) log V).
    pub fn distances(&mut self, graph: &Graph, start: Node) -> Vec<u32> {
        let _ = self.dijkstra(graph, start, |_| false, |_| false);
        (0..graph.node_slots())
            .map(|i| {
                if self.stamp[i] == self.generation {
                    self.dist[i]
                } else {
                    u32::MAX
                }
            })
            .collect()
    }
}
