//! A shortest path with a price on cells: Dijkstra's search where entering a cell costs its
//! edge weight plus what `price(cell)` says (the reading `occupied_cost`: an occupied track costs
//! the mean of the wait a robot takes there).

use super::{Path, Planner};
use crate::graph::{Graph, Node};
use crate::layout::Pos;
use std::cmp::Reverse;

impl Planner {
    /// The cheapest path from `start` to one of `goals`, where the cost of a path is twice its
    /// edge weights plus `price(cell)` for every other cell it enters (prices in half steps, so
    /// that a mean of 7.5 cycles is exact). Ties go to the smaller `(cost, node id)`, as in
    /// [`Planner::shortest_path`]; with every price 0 the path has the same cost as that one.
    ///
    /// Arguments: `blocked(cell)` the cells the path may not enter (the start cell is always
    /// allowed); `price(cell)` the half steps added for entering `cell`.
    /// Returns: whether a path was found; the path, with its cost in steps (edge weights only),
    /// is written over `out` (left as it was when none is found).
    /// Complexity: O((V + E) log V) in the part of the graph cheaper than the goal.
    ///
    /// Example:
    /// ```
    /// use shelfrelay_core::{graph::{Graph, Weights, Port, planner::{Path, Planner}}, layout::{named, Pos}};
    /// let layout = named::get("paper-1").unwrap();
    /// let g = Graph::new(&layout, Weights::default());
    /// let mut planner = Planner::new(g.node_slots());
    /// let a = g.node(&layout, Pos::new(2, 1), Port::N);
    /// let b = g.node(&layout, Pos::new(2, 5), Port::N);
    /// let mut out = Path::default();
    /// assert!(planner.priced_path_into(&g, a, &[b], |_| false, |_| 0, &mut out));
    /// assert_eq!(out.cost, 4);
    /// ```
    pub fn priced_path_into(
        &mut self,
        graph: &Graph,
        start: Node,
        goals: &[Node],
        blocked: impl Fn(Pos) -> bool,
        price: impl Fn(Pos) -> u32,
        out: &mut Path,
    ) -> bool {
        self.timed(|p| p.priced_search(graph, start, goals, &blocked, &price, out))
    }

    fn priced_search(
        &mut self,
        graph: &Graph,
        start: Node,
        goals: &[Node],
        blocked: &impl Fn(Pos) -> bool,
        price: &impl Fn(Pos) -> u32,
        out: &mut Path,
    ) -> bool {
        self.searches += 1;
        let gen = self.next_generation();
        self.heap.clear();
        let s = start.0 as usize;
        self.stamp[s] = gen;
        self.dist[s] = 0;
        self.prev[s] = u32::MAX;
        self.heap.push(Reverse((0, start.0)));
        let mut found = None;
        while let Some(Reverse((d, n))) = self.heap.pop() {
            let ni = n as usize;
            if d > self.dist[ni] {
                continue;
            }
            self.settled += 1;
            let node = Node(n);
            if goals.contains(&node) {
                found = Some(node);
                break;
            }
            let here = graph.cell_of(node);
            for e in graph.edges(node) {
                let there = graph.cell_of(e.to);
                let mut nd = d.saturating_add(e.cost.saturating_mul(2));
                if there != here {
                    if blocked(there) {
                        continue;
                    }
                    nd = nd.saturating_add(price(there));
                }
                let ti = e.to.0 as usize;
                if self.stamp[ti] == gen && self.dist[ti] <= nd {
                    continue;
                }
                self.stamp[ti] = gen;
                self.dist[ti] = nd;
                self.prev[ti] = n;
                self.heap.push(Reverse((nd, e.to.0)));
            }
        }
        let Some(goal) = found else {
            return false;
        };
        out.nodes.clear();
        out.nodes.push(goal);
        let mut n = goal.0;
        while self.prev[n as usize] != u32::MAX {
            n = self.prev[n as usize];
            out.nodes.push(Node(n));
        }
        out.nodes.reverse();
        out.cost = out
            .nodes
            .windows(2)
            .map(|w| {
                graph
                    .edges(w[0])
                    .iter()
                    .filter(|e| e.to == w[1])
                    .map(|e| e.cost)
                    .min()
                    .unwrap_or(0)
            })
            .sum();
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::graph::{Port, Weights};
    use crate::layout::named;

    #[test]
    fn a_priced_cell_is_passed_while_cheaper_than_the_way_round() {
        let l = named::get("paper-1").unwrap();
        let g = Graph::new(&l, Weights::default());
        let mut p = Planner::new(g.node_slots());
        let a = g.node(&l, Pos::new(2, 1), Port::N);
        let b = g.node(&l, Pos::new(2, 5), Port::N);
        let mid = Pos::new(2, 3);
        let mut out = Path::default();
        // No prices: Dijkstra's own path, node for node.
        assert!(p.priced_path_into(&g, a, &[b], |_| false, |_| 0, &mut out));
        assert_eq!(out, p.shortest_path(&g, a, |n| n == b, |_| false).unwrap());
        // A wait's price (7.5 cycles = 15 half steps) is cheaper than any way round.
        let wait = |c: Pos| if c == mid { 15 } else { 0 };
        assert!(p.priced_path_into(&g, a, &[b], |_| false, wait, &mut out));
        assert_eq!(out.cost, 4);
        assert!(out.nodes.iter().any(|&n| g.cell_of(n) == mid));
        // A price above the way round's cost sends the path round, and `cost` counts only the
        // edge weights; the same path as the one that keeps out of the cell.
        let dear = |c: Pos| if c == mid { 100_000 } else { 0 };
        assert!(p.priced_path_into(&g, a, &[b], |_| false, dear, &mut out));
        let round = p.shortest_path(&g, a, |n| n == b, |c| c == mid).unwrap();
        assert_eq!(out, round);
        assert!(out.cost > 4);
        // A blocked cell stays blocked whatever the prices.
        assert!(p.priced_path_into(&g, a, &[b], |c| c == mid, |_| 0, &mut out));
        assert_eq!(out, round);
    }
}
