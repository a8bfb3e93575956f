//! Shortest paths over the [`Graph`]: plain functions with goal and obstacle closures.
//!
//! Two planners answer the same question. [`Planner::shortest_path`] is Dijkstra's algorithm, the
//! reference: it settles nodes in `(distance, node id)` order and stops at the first goal.
//! [`Planner::astar`] is A* with an admissible, consistent heuristic read off the grid (see
//! [`Planner::astar`]); it returns the very same path, not just one of the same cost, so a run is
//! bit-identical whichever planner the world uses. [`Planner::nearest`] finds the first goal of a
//! many-goal search (the individual strategy's "closest cargo") with A* towards the few goals when
//! they are few, and with Dijkstra when they are many (a near goal then ends the search early).
//!
//! Why the paths are the same: Dijkstra's predecessor of a node `v` is the first node `u`, in
//! settling order, that reaches `v` at its final distance, that is the smallest `(d(u), u)` among
//! the "tight" neighbours (`d(u) + w(u, v) = d(v)`), or the largest `w(u, v)` and then the smallest
//! id. Its goal is the smallest `(d(g), g)`. A* with a consistent heuristic knows the exact distance
//! of every node it closes; it keeps going until the smallest estimate left exceeds the goal's
//! distance, which closes every node on every shortest path, and then walks back from the goal
//! choosing predecessors by that same rule among the edges into each node.

mod astar;
mod cache;
mod cells;
mod dijkstra;
mod priced;

pub use cells::GoalCells;

use super::{Graph, Node};
use crate::layout::Pos;
use astar::{AState, CellField, GoalFields, MonotoneQueue, Net, Targets};
use cache::PathCache;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// Number of goal nodes up to which [`Planner::nearest`] runs A* towards every goal; above it,
/// Dijkstra (many goals are usually near, and the heuristic costs one term per goal).
pub const NEAREST_ASTAR_MAX_GOALS: usize = 48;

/// A path `P = [T(x0, y0), ..., T(xi, yi)]` through the graph, the start node first.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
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
    /// A*'s queue, keyed by the estimate `f = g + h` (in u64: `h` may exceed u32 on huge grids).
    aheap: MonotoneQueue,
    /// A*: the heuristic of a node (valid where `stamp` is current), and whether it is closed
    /// (`closed[n] == generation`).
    astate: Vec<AState>,
    /// Goal marks of [`Planner::nearest`]'s many-goal search.
    marks: Vec<u32>,
    /// The graph as A* reads it (dense node ids, grid places, arcs out and in), built on the first
    /// A* search over a graph.
    net: Net,
    /// The walk back's buffer of dense ids.
    back: Vec<u32>,
    targets: Targets,
    /// Per column, for [`Planner::nearest_in_columns`]: distance to the nearest goal column, and
    /// to the nearest other than itself.
    col_near: Vec<u64>,
    col_other: Vec<u64>,
    /// The last many-goal A* search (`nearest`, `nearest_in_columns`): its serial number (the
    /// `searches` count after it), start, goal found and distance.
    last_nearest: Option<(u64, Node, Node, u32)>,
    /// The distance field of [`Planner::nearest_in_cells`] (its heuristic).
    field: CellField,
    /// The exact distance fields of [`Planner::astar_to`], to the goal sets asked for last.
    goal_fields: GoalFields,
    /// [`Planner::cut_off`]'s marks and stack.
    fill: Vec<u32>,
    fill_gen: u32,
    fill_stack: Vec<u32>,
    /// [`Planner::astar_into_unless_walled`]: how often its questions had no answer lately (0 to
    /// 8; from 4 on, it fills first).
    walled_lately: u8,
    /// The paths of [`Planner::astar_avoiding`], when `cache_on`.
    cache: PathCache,
    /// Whether [`Planner::astar_avoiding`] answers from its cache (on by default; off searches
    /// every time: the same paths, for tests).
    pub cache_on: bool,
    /// Number of [`Planner::astar_avoiding`] questions answered from the cache.
    pub cache_hits: u64,
    /// Number of searches made (a metric of the planner's work; a path answered from the cache
    /// counts as the search that found it, so the count does not depend on `cache_on`).
    pub searches: u64,
    /// Number of nodes settled (closed) over all searches (a cached path: its search's nodes).
    pub settled: u64,
    /// Whether to time searches (see [`Planner::time_ns`]); off by default.
    pub timing: bool,
    /// Nanoseconds spent in searches while `timing` was on.
    pub time_ns: u64,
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
            aheap: MonotoneQueue::default(),
            astate: Vec::new(),
            marks: vec![0; slots],
            net: Net::default(),
            back: Vec::new(),
            targets: Targets::default(),
            col_near: Vec::new(),
            col_other: Vec::new(),
            last_nearest: None,
            field: CellField::default(),
            goal_fields: GoalFields::default(),
            fill: Vec::new(),
            fill_gen: 0,
            fill_stack: Vec::new(),
            walled_lately: 4,
            cache: PathCache::default(),
            cache_on: true,
            cache_hits: 0,
            searches: 0,
            settled: 0,
            timing: false,
            time_ns: 0,
        }
    }

    fn next_generation(&mut self) -> u32 {
        self.generation = self.generation.wrapping_add(1);
        if self.generation == 0 {
            self.stamp.iter_mut().for_each(|s| *s = 0);
            self.astate.iter_mut().for_each(|s| *s = AState::default());
            self.marks.iter_mut().for_each(|s| *s = 0);
            self.generation = 1;
        }
        self.generation
    }

    /// Runs one search, adding its time to [`Planner::time_ns`] when timing is on.
    pub(super) fn timed<T>(&mut self, search: impl FnOnce(&mut Self) -> T) -> T {
        let t0 = self.timing.then(std::time::Instant::now);
        let found = search(self);
        if let Some(t0) = t0 {
            self.time_ns += t0.elapsed().as_nanos() as u64;
        }
        found
    }

    /// A* from `start` to the nearest of `goals`: the same path as
    /// `shortest_path(graph, start, |n| goals.contains(&n), blocked)`, node for node.
    ///
    /// The heuristic is a lower bound read off the grid: `gf` per cell of Manhattan distance, plus
    /// `gt` per 90-degree turn the robot cannot avoid (moving along x needs a robot facing along x,
    /// along y one facing along y, and it must end facing as the goal node does), the smallest over
    /// the goals. It never overestimates (turntable crossings, `gs`, and detours to a turntable are
    /// left out) and it is consistent: a forward move changes the Manhattan term by one cell and
    /// keeps the axis, a turn changes the turn count by at most one.
    ///
    /// Arguments: `goals` are the goal nodes (duplicates allowed); `blocked(cell)` the cells the
    /// path may not enter (the start cell is always allowed).
    /// Returns: the path, or `None` when no goal can be reached (then every node reachable from
    /// `start` has been closed: see [`Planner::closed_in_last_search`]).
    /// Complexity: O((V' + E') log V') where V' are the nodes whose estimate through them is at
    /// most the goal's distance (the nodes of shortest paths, and a margin around them), plus
    /// O(|goals|) per node pushed for the heuristic; O(V) memory held by the planner. Never more
    /// nodes than Dijkstra's search of the same path, up to its ties.
    ///
    /// Example:
    /// ```
    /// use shelfrelay_core::{graph::{Graph, Weights, Port, planner::Planner}, layout::{named, Pos}};
    /// let layout = named::get("paper-1").unwrap();
    /// let g = Graph::new(&layout, Weights::default());
    /// let mut planner = Planner::new(g.node_slots());
    /// let a = g.node(&layout, Pos::new(0, 11), Port::E);
    /// let b = g.node(&layout, Pos::new(6, 5), Port::N);
    /// let fast = planner.astar(&g, a, &[b], |_| false).unwrap();
    /// let reference = planner.shortest_path(&g, a, |n| n == b, |_| false).unwrap();
    /// assert_eq!(fast, reference);
    /// ```
    pub fn astar(
        &mut self,
        graph: &Graph,
        start: Node,
        goals: &[Node],
        blocked: impl Fn(Pos) -> bool,
    ) -> Option<Path> {
        self.timed(|p| {
            p.astar_search(graph, start, goals, &blocked)
                .map(|(g, d)| p.walk_back(graph, start, g, d, &blocked))
        })
    }

    /// [`Planner::astar`] into `out`: the same path, written over `out` (whose node buffer is
    /// reused, so a run's plans allocate nothing once it has grown); `out` is left as it was
    /// when no goal can be reached.
    ///
    /// Returns: whether a path was found.
    pub fn astar_into(
        &mut self,
        graph: &Graph,
        start: Node,
        goals: &[Node],
        blocked: impl Fn(Pos) -> bool,
        out: &mut Path,
    ) -> bool {
        self.timed(|p| match p.astar_search(graph, start, goals, &blocked) {
            Some((g, d)) => {
                p.walk_back_into(graph, start, g, d, &blocked, out);
                true
            }
            None => false,
        })
    }

    /// [`Planner::astar_into`] for questions whose answer is often "no path" (a failed A* search
    /// closes every node `start` reaches): while most of them failed lately, a plain fill from
    /// `start` over the moves `blocked` leaves looks for a goal first, in any order and without a
    /// queue. A fill that reaches no goal is the answer, counted as the failed search it stands
    /// for (one search, every node it reached settled: the nodes that search closes); one that
    /// reaches a goal stops there and A* runs as in [`Planner::astar_into`]. So the answer, the
    /// path and the counters are those of [`Planner::astar_into`]; a failure found by the fill
    /// leaves [`Planner::closed_in_last_search`] as it was.
    ///
    /// Arguments and Returns: as [`Planner::astar_into`].
    /// Complexity: O(V' + E') for the V' nodes the fill reaches (where the failed A* search
    /// queues them all), then A* when a goal is reached. Memory: the planner's fill buffers.
    pub fn astar_into_unless_walled(
        &mut self,
        graph: &Graph,
        start: Node,
        goals: &[Node],
        blocked: impl Fn(Pos) -> bool,
        out: &mut Path,
    ) -> bool {
        if self.walled_lately >= 4 {
            if let Some(reached) = self.timed(|p| p.fill_misses(graph, start, goals, &blocked)) {
                self.searches += 1;
                self.settled += reached;
                self.walled_lately = (self.walled_lately + 1).min(8);
                return false;
            }
        }
        let found = self.astar_into(graph, start, goals, &blocked, out);
        self.walled_lately = if found {
            self.walled_lately.saturating_sub(2)
        } else {
            (self.walled_lately + 1).min(8)
        };
        found
    }

    /// Starts a new fill over the `Net`: the generation that marks this fill's visited nodes in
    /// `fill` (sized to the `Net`, and cleared only when the generation wraps around).
    fn next_fill_gen(&mut self) -> u32 {
        self.fill_gen = self.fill_gen.wrapping_add(1);
        if self.fill_gen == 0 || self.fill.len() != self.net.len() {
            self.fill = vec![0; self.net.len()];
            self.fill_gen = 1;
        }
        self.fill_gen
    }

    /// The nodes a fill from `start` reaches over the moves `blocked` leaves (a move into another
    /// cell only where that cell is not blocked, as in A*), when it reaches none of `goals`;
    /// `None` as soon as it reaches one.
    fn fill_misses(
        &mut self,
        graph: &Graph,
        start: Node,
        goals: &[Node],
        blocked: &impl Fn(Pos) -> bool,
    ) -> Option<u64> {
        self.ensure_net(graph);
        let gen = self.next_fill_gen();
        let net = &self.net;
        let fill = &mut self.fill;
        let mut targets = std::mem::take(&mut self.back);
        targets.clear();
        targets.extend(goals.iter().map(|&g| net.id(g)).filter(|&d| d != u32::MAX));
        let mut stack = std::mem::take(&mut self.fill_stack);
        stack.clear();
        let s = net.id(start);
        fill[s as usize] = gen;
        stack.push(s);
        let mut reached = 0u64;
        let mut hit = false;
        while let Some(d) = stack.pop() {
            reached += 1;
            if targets.contains(&d) {
                hit = true;
                break;
            }
            for a in net.arcs_out(d) {
                let t = a.node();
                if fill[t as usize] == gen || (a.leaves_cell() && blocked(net.pos(t))) {
                    continue;
                }
                fill[t as usize] = gen;
                stack.push(t);
            }
        }
        self.fill_stack = stack;
        self.back = targets;
        (!hit).then_some(reached)
    }

    /// The goal [`Planner::first_goal`] would find among `goals` (the nearest, ties to the smallest
    /// node id) and its distance: by A* towards every goal when there are at most
    /// [`NEAREST_ASTAR_MAX_GOALS`], by Dijkstra otherwise.
    ///
    /// Arguments: as [`Planner::astar`]. Returns: the goal and its distance, or `None`.
    /// Complexity: that of [`Planner::astar`] (its heuristic costs O(|goals|) per node) or of
    /// [`Planner::first_goal`].
    pub fn nearest(
        &mut self,
        graph: &Graph,
        start: Node,
        goals: &[Node],
        blocked: impl Fn(Pos) -> bool,
    ) -> Option<(Node, u32)> {
        self.timed(|p| {
            if goals.len() <= NEAREST_ASTAR_MAX_GOALS {
                let found = p.astar_search(graph, start, goals, &blocked);
                p.last_nearest = found.map(|(g, d)| (p.searches, start, g, d));
                found
            } else {
                // The goal test of a many-goal search: a mark per goal node, so it costs O(1).
                let mark = p.next_generation();
                for g in goals {
                    p.marks[g.0 as usize] = mark;
                }
                let marks = std::mem::take(&mut p.marks);
                let found = p.dijkstra(graph, start, |n| marks[n.0 as usize] == mark, &blocked);
                p.marks = marks;
                found
            }
        })
    }

    /// The goal [`Planner::first_goal`] would find (the nearest node for which `is_goal` holds,
    /// ties to the smallest id) by A* with a heuristic that knows only the goals' columns: the
    /// search for the nearest of very many goals, such as every free cargo's pick position.
    ///
    /// The heuristic is the grid bound of [`Planner::astar`] without its y term, which makes it
    /// depend on a goal's column only: a robot facing along y in a goal column may be there
    /// already (0); elsewhere it needs `gf` per column to the nearest goal column and two turns
    /// (`2 gt`) to face along x and back; a robot facing along x needs one turn (`gt`) and the
    /// columns. Consistent for the same reasons, and cheap: two sweeps over the width per search.
    ///
    /// Arguments: `columns[x]` says whether column `x` holds a goal (its length the grid width);
    /// every node with `is_goal` must lie in such a column and face along y (a handling node),
    /// otherwise the result may differ from Dijkstra's. `blocked` as [`Planner::astar`].
    /// Returns: the goal and its distance, or `None`.
    /// Complexity: O(W) for the heuristic table plus O((V' + E') log V') for the nodes whose
    /// estimate is at most the goal's distance; at worst Dijkstra's O((V + E) log V).
    pub fn nearest_in_columns(
        &mut self,
        graph: &Graph,
        start: Node,
        columns: &[bool],
        is_goal: impl Fn(Node) -> bool,
        blocked: impl Fn(Pos) -> bool,
    ) -> Option<(Node, u32)> {
        self.timed(|p| p.nearest_in_columns_search(graph, start, columns, is_goal, blocked))
    }

    /// The path of the last search, when it was a many-goal A* search ([`Planner::nearest`] or
    /// [`Planner::nearest_in_columns`]) from `start`, the only search made since the caller read
    /// `searches_before` from [`Planner::searches`], and its goal is among `goals`: then it is the
    /// path [`Planner::astar`] would return for `goals`, without searching again (Dijkstra's
    /// path to a node does not depend on the other goals, and that search closed every node of
    /// every shortest path to its goal).
    ///
    /// Arguments: `blocked` must be the cells that search avoided.
    /// Returns: the path, or `None` when the last search cannot answer.
    /// Complexity: O(path length x degree).
    pub fn path_of_last_nearest(
        &mut self,
        graph: &Graph,
        start: Node,
        goals: &[Node],
        blocked: impl Fn(Pos) -> bool,
        searches_before: u64,
    ) -> Option<Path> {
        let (serial, s, g, d) = self.last_nearest?;
        if serial != self.searches
            || serial != searches_before + 1
            || s != start
            || !goals.contains(&g)
        {
            return None;
        }
        Some(self.walk_back(graph, start, g, d, &blocked))
    }

    /// [`Planner::path_of_last_nearest`] into `out` (its buffer reused); whether it could answer
    /// (`out` untouched when not).
    pub fn path_of_last_nearest_into(
        &mut self,
        graph: &Graph,
        start: Node,
        goals: &[Node],
        blocked: impl Fn(Pos) -> bool,
        searches_before: u64,
        out: &mut Path,
    ) -> bool {
        let Some((serial, s, g, d)) = self.last_nearest else {
            return false;
        };
        if serial != self.searches
            || serial != searches_before + 1
            || s != start
            || !goals.contains(&g)
        {
            return false;
        }
        self.walk_back_into(graph, start, g, d, &blocked, out);
        true
    }

    /// Whether the nodes `from` are cut off from the cell `target`: a flood fill from `from` over
    /// the cells `blocked` leaves open (and into `target`), following edges backwards
    /// ([`Graph::edges_in`]), stopped after `budget` nodes. Returns
    /// `Some(true)` when the fill ends without reaching `target` (no path from `target` to `from`
    /// avoiding `blocked` cells), `Some(false)` when it reaches it, `None` when the budget runs
    /// out first. So it answers the search from `target`: a cheap
    /// proof that a goal in a small pocket (a parking place between parked robots) is
    /// unreachable, where a search from the robot would exhaust the whole warehouse.
    ///
    /// Complexity: O(budget). Does not disturb [`Planner::closed_in_last_search`].
    pub fn cut_off(
        &mut self,
        graph: &Graph,
        from: &[Node],
        target: Pos,
        blocked: impl Fn(Pos) -> bool,
        budget: usize,
    ) -> Option<bool> {
        self.searches += 1;
        self.ensure_net(graph);
        let gen = self.next_fill_gen();
        let net = &self.net;
        let fill = &mut self.fill;
        // The fill over the dense ids of the `Net` and its edges in (in `Graph::edges_in`'s order,
        // so the nodes are visited in the same order, and the count is the same, as over the
        // graph). A slot of `from` that is no node (a plain track's turntable sides) has no edges:
        // it is stacked as its slot, with the top bit set, and only counted when it comes off.
        const SLOT: u32 = 1 << 31;
        let mut stack = std::mem::take(&mut self.fill_stack);
        stack.clear();
        for (k, &n) in from.iter().enumerate() {
            let d = net.id(n);
            if d == u32::MAX {
                if !from[..k].contains(&n) {
                    stack.push(SLOT | n.0);
                }
            } else if fill[d as usize] != gen {
                fill[d as usize] = gen;
                stack.push(d);
            }
        }
        let mut seen = 0usize;
        let mut answer = Some(true);
        while let Some(d) = stack.pop() {
            seen += 1;
            self.settled += 1;
            let here = if d & SLOT != 0 {
                graph.cell_of(Node(d & !SLOT))
            } else {
                net.pos(d)
            };
            if here == target {
                answer = Some(false);
                break;
            }
            if seen > budget {
                answer = None;
                break;
            }
            if d & SLOT != 0 {
                continue;
            }
            for a in net.fill_in(d) {
                let ti = a.node() as usize;
                if fill[ti] == gen {
                    continue;
                }
                if a.leaves_cell() {
                    let there = net.pos(a.node());
                    if there != target && blocked(there) {
                        continue;
                    }
                }
                fill[ti] = gen;
                stack.push(a.node());
            }
        }
        self.fill_stack = stack;
        answer
    }

    /// A test of which nodes the last [`Planner::astar`] or [`Planner::nearest`] search closed (its
    /// exact distance known); after a search that found no goal, which nodes `start` reaches.
    pub fn closed_in_last_search(&self) -> impl Fn(Node) -> bool + '_ {
        move |n: Node| self.closed_in_last(n)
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
        assert_eq!(
            p.shortest_path(&g, w, |n| n == e, |_| false).unwrap().cost,
            1
        );
        assert_eq!(
            p.shortest_path(&g, w, |n| n == s, |_| false).unwrap().cost,
            22
        );
    }

    /// Property: on one-way and two-way layouts, with many random walls (so that most answers
    /// are "no path"), the fill-first search gives A*'s answer, path and counters.
    #[test]
    fn the_fill_first_search_answers_and_counts_as_astar() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(26);
        for flow in ["one-way", "two-way"] {
            let l = named::get_with_flow("large-20x20", Some(flow)).unwrap();
            let g = Graph::new(&l, Weights::default());
            let nodes: Vec<Node> = (0..g.node_slots() as u32)
                .map(Node)
                .filter(|&n| g.is_node(n))
                .collect();
            let (mut a, mut b) = (Planner::new(g.node_slots()), Planner::new(g.node_slots()));
            let (mut pa, mut pb) = (Path::default(), Path::default());
            let mut misses = 0;
            for _ in 0..300 {
                let start = nodes[rng.random_range(0..nodes.len())];
                let goals: Vec<Node> = (0..rng.random_range(1..4))
                    .map(|_| nodes[rng.random_range(0..nodes.len())])
                    .collect();
                let walls: Vec<Pos> = (0..rng.random_range(0..40))
                    .map(|_| g.cell_of(nodes[rng.random_range(0..nodes.len())]))
                    .collect();
                let blocked = |c: Pos| walls.contains(&c);
                let want = a.astar_into(&g, start, &goals, blocked, &mut pa);
                let got = b.astar_into_unless_walled(&g, start, &goals, blocked, &mut pb);
                assert_eq!(got, want);
                if want {
                    assert_eq!(pb, pa);
                } else {
                    misses += 1;
                }
                assert_eq!((b.searches, b.settled), (a.searches, a.settled));
            }
            assert!(misses > 20, "{flow}: {misses} questions without a path");
        }
    }
}
