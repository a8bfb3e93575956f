//! The distance field of [`Planner::nearest_in_cells`]: for every node, the exact cost of the
//! cheapest path to the nearest source (a node facing along y on a cell of the [`GoalCells`], a
//! superset of the goals: the caller passes the pick cells of every cargo on a shelf, taken or
//! not, a set that changes when a cargo leaves a shelf, not with every reservation) over the whole
//! graph, other robots ignored. It is A*'s heuristic there: admissible (robots only make
//! paths longer) and consistent (a distance satisfies `h(u) <= w(u, v) + h(v)` on every edge), so
//! the search returns what Dijkstra's would, closing few nodes besides the path (the taken cargo
//! and the robots in the way add some).
//!
//! The field follows the set by its changes: each node remembers the source its distance leads
//! to (its label). A removed source resets only the nodes labelled with it (found by walking
//! back from it over nodes of that label), which are then seeded from their neighbours outside
//! and settled again; an added source starts a search that stops where it improves nothing. So a
//! change costs about the region of the source it concerns, not the warehouse.

use super::{Net, Planner};
use crate::graph::planner::GoalCells;
use crate::graph::{Graph, Node};
use crate::layout::Pos;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

const NONE: u32 = u32::MAX;

/// The field and the goal set it is of.
#[derive(Debug, Clone, Default)]
pub(in crate::graph::planner) struct CellField {
    /// The goal set `h` is of; `None` before the first search (or for another graph).
    known: Option<GoalCells>,
    /// The [`Net`] the field is of (its node slots).
    slots: usize,
    /// Per dense node: the cost to the nearest goal (`NONE`: none reachable), and that goal.
    pub(super) h: Vec<u32>,
    label: Vec<u32>,
    heap: BinaryHeap<Reverse<(u32, u32)>>,
    stack: Vec<u32>,
    reset: Vec<u32>,
}

impl CellField {
    /// The goal nodes of cell `(x, y)`: its real nodes facing along y.
    fn sources(net: &Net, width: usize, x: usize, y: usize) -> impl Iterator<Item = u32> + '_ {
        let slot = (y * width + x) * 4;
        (slot..slot + 4).filter_map(move |s| {
            let d = *net.dense.get(s)?;
            (d != NONE && net.geo[d as usize].vertical).then_some(d)
        })
    }

    /// Brings the field up to date with `cells`; returns the nodes it settled (the work done).
    pub(super) fn sync(&mut self, net: &Net, cells: &GoalCells) -> u64 {
        let fresh = self.slots != net.slots
            || self.h.len() != net.node.len()
            || !self.known.as_ref().is_some_and(|k| k.same_grid(cells));
        if fresh {
            self.slots = net.slots;
            self.h = vec![NONE; net.node.len()];
            self.label = vec![NONE; net.node.len()];
            self.heap.clear();
            for x in 0..cells.width() {
                for y in 0..cells.height() {
                    if cells.contains(x, y) {
                        self.add_sources(net, cells.width(), x, y);
                    }
                }
            }
            let mut known = cells.clone();
            known.copy_from(cells);
            self.known = Some(known);
            return self.settle(net);
        }
        if self
            .known
            .as_ref()
            .is_some_and(|k| k.is_current_copy_of(cells))
        {
            return 0; // no change since the last search
        }
        let known = self.known.take().expect("checked above");
        let width = cells.width();
        // Removed goals first: reset the nodes labelled with them.
        self.reset.clear();
        for x in 0..width {
            for (y, on) in cells.changes_since(&known, x) {
                if !on {
                    for s in Self::sources(net, width, x, y) {
                        self.reset_region(net, s);
                    }
                }
            }
        }
        // Seed the reset nodes from their neighbours whose distance still holds.
        self.heap.clear();
        for k in 0..self.reset.len() {
            let r = self.reset[k];
            let mut best = (NONE, NONE);
            for a in net.out(r) {
                let hv = self.h[a.node as usize];
                if hv != NONE && hv.saturating_add(a.cost()) < best.0 {
                    best = (hv.saturating_add(a.cost()), self.label[a.node as usize]);
                }
            }
            if best.0 != NONE {
                (self.h[r as usize], self.label[r as usize]) = best;
                self.heap.push(Reverse((best.0, r)));
            }
        }
        for x in 0..width {
            for (y, on) in cells.changes_since(&known, x) {
                if on {
                    self.add_sources(net, width, x, y);
                }
            }
        }
        let mut known = known;
        known.copy_from(cells);
        self.known = Some(known);
        self.settle(net)
    }

    fn add_sources(&mut self, net: &Net, width: usize, x: usize, y: usize) {
        for s in Self::sources(net, width, x, y) {
            self.h[s as usize] = 0;
            self.label[s as usize] = s;
            self.heap.push(Reverse((0, s)));
        }
    }

    /// Resets goal `s` and every node whose distance leads to it (they form a tree of shortest
    /// paths into `s`, all labelled `s`).
    fn reset_region(&mut self, net: &Net, s: u32) {
        if self.label[s as usize] != s {
            return;
        }
        self.stack.clear();
        self.stack.push(s);
        self.h[s as usize] = NONE;
        self.label[s as usize] = NONE;
        while let Some(v) = self.stack.pop() {
            self.reset.push(v);
            for a in net.inn(v) {
                let u = a.node as usize;
                if self.label[u] == s {
                    self.h[u] = NONE;
                    self.label[u] = NONE;
                    self.stack.push(a.node);
                }
            }
        }
    }

    /// Dijkstra's search backwards from the queued nodes, lowering distances where it can.
    fn settle(&mut self, net: &Net) -> u64 {
        let mut settled = 0u64;
        while let Some(Reverse((d, v))) = self.heap.pop() {
            if d > self.h[v as usize] {
                continue;
            }
            settled += 1;
            let l = self.label[v as usize];
            for a in net.inn(v) {
                let u = a.node as usize;
                let nd = d.saturating_add(a.cost());
                if nd < self.h[u] {
                    self.h[u] = nd;
                    self.label[u] = l;
                    self.heap.push(Reverse((nd, a.node)));
                }
            }
        }
        settled
    }
}

impl Planner {
    /// [`Planner::nearest_in_columns`] with a heuristic that knows the goals themselves: the same
    /// goal and distance (and [`Planner::path_of_last_nearest`]), with far fewer nodes closed once
    /// goals are sparse.
    ///
    /// The heuristic is a distance field the planner keeps: per node, the cost of the cheapest
    /// path to the nearest node facing along y on a cell of `cells`, over the whole graph (other
    /// robots ignored). Exact distances are admissible and consistent, so the search returns what
    /// Dijkstra's would (ties to the smallest node id). The field follows `cells` by its changes
    /// since the last search: a goal removed or added costs about the region nearest to it.
    ///
    /// Arguments: `cells` holds the cell of every node for which `is_goal` holds (more cells only
    /// weaken the bound); every such node must face along y. `blocked` as [`Planner::astar`].
    /// Returns: the goal and its distance, or `None`.
    /// Complexity: O(width x words per column) to see the changes, plus their regions; then
    /// O((V' + E') log V') for the nodes whose estimate is at most the goal's distance (about the
    /// path's nodes when no robot is in the way). Memory: two u32 per node.
    ///
    /// Example:
    /// ```
    /// use shelfrelay_core::{graph::{Graph, Weights, Port, planner::{GoalCells, Planner}}, layout::{named, Pos}};
    /// let layout = named::get("paper-1").unwrap();
    /// let g = Graph::new(&layout, Weights::default());
    /// let mut planner = Planner::new(g.node_slots());
    /// let a = g.node(&layout, Pos::new(0, 11), Port::E);
    /// let b = g.node(&layout, Pos::new(6, 5), Port::N);
    /// let mut cells = GoalCells::new(layout.width() as usize, layout.height() as usize);
    /// cells.set(6, 5, true);
    /// let found = planner.nearest_in_cells(&g, a, &cells, |n| n == b, |_| false);
    /// assert_eq!(found, planner.first_goal(&g, a, |n| n == b, |_| false));
    /// ```
    pub fn nearest_in_cells(
        &mut self,
        graph: &Graph,
        start: Node,
        cells: &GoalCells,
        is_goal: impl Fn(Node) -> bool,
        blocked: impl Fn(Pos) -> bool,
    ) -> Option<(Node, u32)> {
        self.timed(|p| p.nearest_in_cells_search(graph, start, cells, is_goal, blocked))
    }

    /// The search of [`Planner::nearest_in_cells`], with the distance field as its heuristic.
    fn nearest_in_cells_search(
        &mut self,
        graph: &Graph,
        start: Node,
        cells: &GoalCells,
        is_goal: impl Fn(Node) -> bool,
        blocked: impl Fn(Pos) -> bool,
    ) -> Option<(Node, u32)> {
        let _ = self.begin_geo_search(graph);
        let net = std::mem::take(&mut self.net);
        let mut field = std::mem::take(&mut self.field);
        field.sync(&net, cells);
        let (geo, nodes, h) = (&net.geo, &net.node, &field.h);
        let estimate = |n: u32| h[n as usize] as u64;
        let goal = |n: u32| {
            let v = geo[n as usize];
            v.vertical && cells.contains(v.x as usize, v.y as usize) && is_goal(nodes[n as usize])
        };
        // An exact distance may rise by more than an edge's cost along an edge (one-way tracks):
        // keys may jump past the queue's ring (they overflow into its heap).
        let found = self.astar_core(graph, &net, start, estimate, goal, &blocked);
        self.last_nearest = found.map(|(g, d)| (self.searches, start, g, d));
        self.net = net;
        self.field = field;
        found
    }
}

#[cfg(test)]
mod tests {
    use crate::graph::planner::{GoalCells, Planner};
    use crate::graph::{Graph, Node, Weights};
    use crate::layout::{named, Pos};
    use rand::{Rng, SeedableRng};

    /// Property: with one set of source cells that changes between searches (cells added and
    /// removed, as cargo leave and reach shelves), the field's A* finds Dijkstra's goal, distance
    /// and path, the goals being any subset of the sources' pick nodes and a cell blocked.
    #[test]
    fn nearest_in_cells_follows_changes_and_agrees_with_dijkstra() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(25);
        for name in ["paper-1", "paper-2", "large-20x20"] {
            let l = named::get(name).unwrap();
            for weights in [
                Weights::default(),
                Weights {
                    gt: 3,
                    gs: 2,
                    gf: 2,
                    ..Weights::default()
                },
            ] {
                let g = Graph::new(&l, weights);
                let nodes: Vec<Node> = (0..g.node_slots() as u32)
                    .map(Node)
                    .filter(|&n| g.is_node(n))
                    .collect();
                let shelves = l.shelves().to_vec();
                let mut cells = GoalCells::new(l.width() as usize, l.height() as usize);
                let mut on = vec![false; shelves.len()];
                let mut p = Planner::new(g.node_slots());
                for round in 0..60 {
                    // Flip some shelves (many at first, few later: both of the field's updates).
                    for _ in 0..if round == 0 {
                        shelves.len() / 2
                    } else {
                        rng.random_range(0..6)
                    } {
                        let k = rng.random_range(0..shelves.len());
                        on[k] = !on[k];
                        if let Some(q) = l.handling_cell(shelves[k], 1) {
                            cells.set(q.x as usize, q.y as usize, on[k]);
                        }
                    }
                    // The goals: the pick nodes of a random part of the stocked shelves.
                    let goals: Vec<Node> = (0..shelves.len())
                        .filter(|&k| on[k] && rng.random_range(0..3) != 0)
                        .flat_map(|k| g.handling_nodes(&l, shelves[k], 1, false))
                        .collect();
                    let start = nodes[rng.random_range(0..nodes.len())];
                    let wall = g.cell_of(nodes[rng.random_range(0..nodes.len())]);
                    let blocked = |c: Pos| c == wall && c != g.cell_of(start);
                    let want = p.first_goal(&g, start, |n| goals.contains(&n), blocked);
                    let before = p.searches;
                    let got =
                        p.nearest_in_cells(&g, start, &cells, |n| goals.contains(&n), blocked);
                    assert_eq!(got, want, "{name} round {round} from {start:?}");
                    if let Some((goal, _)) = got {
                        let path = p.path_of_last_nearest(&g, start, &[goal], blocked, before);
                        let reference = p.shortest_path(&g, start, |n| n == goal, blocked);
                        assert_eq!(path, reference, "{name} round {round}: the same path");
                    }
                }
            }
        }
    }
}
