//! The A* machinery of the [`Planner`]: the grid table the heuristics read ([`Geo`]), the
//! bucket queue of monotone keys, the search ([`Planner::astar_search`], and the column heuristic
//! of [`Planner::nearest_in_columns`]) and the walk back from the goal that returns Dijkstra's own
//! path (see the opening comment of `planner.rs` for why the paths are the same).

mod field;
mod goal_field;
mod queue;

use super::{Path, Planner};
use crate::graph::{Graph, Node};
use crate::layout::Pos;
pub(super) use field::CellField;
pub(super) use goal_field::GoalFields;
pub(super) use queue::MonotoneQueue;

/// The axis a robot on a node faces: along x (a horizontal track, a turntable's E or W side) or
/// along y. Moving along x needs the first, along y the second; a turn switches them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct Geo {
    pub(super) x: i32,
    pub(super) y: i32,
    pub(super) vertical: bool,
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

/// The goals of an A* search: marked by dense id (`mark[d] == gen`, so the goal test is one
/// read), and their places on the grid for the heuristic, each place once (goals on one place
/// and axis, such as a turntable's N and S nodes, give the same term of the minimum).
#[derive(Debug, Clone, Default)]
pub(super) struct Targets {
    geo: Vec<Geo>,
    mark: Vec<u32>,
    gen: u32,
}

impl Targets {
    /// Makes `goals` (nodes of `net`; those that are no node are left out) the targets.
    fn set(&mut self, net: &Net, goals: &[Node]) {
        self.gen = self.gen.wrapping_add(1);
        if self.gen == 0 || self.mark.len() != net.len() {
            self.mark = vec![0; net.len()];
            self.gen = 1;
        }
        self.geo.clear();
        for &g in goals {
            let d = net.id(g);
            if d == u32::MAX {
                continue; // not a node: never reached
            }
            self.mark[d as usize] = self.gen;
            self.geo.push(net.geo[d as usize]);
        }
        if self.geo.len() > 1 {
            self.geo.sort_unstable_by_key(|g| (g.x, g.y, g.vertical));
            self.geo.dedup();
        }
    }

    /// Whether dense node `d` is a target.
    #[inline]
    fn has(&self, d: u32) -> bool {
        self.mark[d as usize] == self.gen
    }
}

/// An arc of [`Net`]: the node at its other end (dense id) and its cost, whose top bit says that
/// it leaves the cell (a `MOVE`; turns and crossings stay on one turntable).
#[derive(Debug, Clone, Copy)]
pub(super) struct Arc {
    node: u32,
    packed: u32,
}

const LEAVES_CELL: u32 = 1 << 31;

impl Arc {
    #[inline]
    fn cost(self) -> u32 {
        self.packed & !LEAVES_CELL
    }
    #[inline]
    pub(super) fn leaves_cell(self) -> bool {
        self.packed & LEAVES_CELL != 0
    }
    /// The node at the arc's other end (dense id).
    #[inline]
    pub(super) fn node(self) -> u32 {
        self.node
    }
}

/// The graph as A* reads it: dense ids for the real nodes only (in node order, so comparing
/// ids compares nodes), their grid places, and their arcs out and in, 8 bytes each. A graph has
/// up to 4 node slots per cell but most cells are plain tracks with one node: the search's
/// per-node records stay a quarter of the size and closer together. Arcs in are the edges into
/// a node, for the walk back (edges are not assumed symmetric).
#[derive(Debug, Clone, Default)]
pub(super) struct Net {
    /// The graph's node slots (to see that a planner is asked about another graph).
    slots: usize,
    /// Per node slot its dense id, `u32::MAX` where the slot is no node.
    dense: Vec<u32>,
    /// Per dense id its node.
    node: Vec<Node>,
    pub(super) geo: Vec<Geo>,
    out_at: Vec<u32>,
    out: Vec<Arc>,
    in_at: Vec<u32>,
    inn: Vec<Arc>,
    /// [`Graph::edges_in`] per node, in its order (their `to` as the arc's node), for
    /// [`Planner::cut_off`]'s fill; cost left out.
    fill_at: Vec<u32>,
    fill_arcs: Vec<Arc>,
}

impl Net {
    fn new(graph: &Graph) -> Net {
        let slots = graph.node_slots();
        let mut dense = vec![u32::MAX; slots];
        let mut node = Vec::new();
        for (i, d) in dense.iter_mut().enumerate() {
            if graph.is_node(Node(i as u32)) {
                *d = node.len() as u32;
                node.push(Node(i as u32));
            }
        }
        let geo = node
            .iter()
            .map(|&n| {
                let i = n.0 as usize;
                let c = graph.cell_of(n);
                let turntable = i % 4 != 0 || (i + 1 < slots && graph.is_node(Node(i as u32 + 1)));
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
        let arc = |from: Node, to: Node, cost: u32| {
            debug_assert!(cost < LEAVES_CELL, "weights are at most 1,000,000");
            let leaves = if graph.cell_of(from) != graph.cell_of(to) {
                LEAVES_CELL
            } else {
                0
            };
            (cost | leaves, dense[to.0 as usize], dense[from.0 as usize])
        };
        let (mut out_at, mut out) = (vec![0u32], Vec::new());
        let mut ins: Vec<Vec<Arc>> = vec![Vec::new(); node.len()];
        for &n in &node {
            for e in graph.edges(n) {
                let (packed, to, from) = arc(n, e.to, e.cost);
                out.push(Arc { node: to, packed });
                ins[to as usize].push(Arc { node: from, packed });
            }
            out_at.push(out.len() as u32);
        }
        let (mut in_at, mut inn) = (vec![0u32], Vec::new());
        for list in ins {
            inn.extend(list);
            in_at.push(inn.len() as u32);
        }
        let (mut fill_at, mut fill_arcs) = (vec![0u32], Vec::new());
        for &n in &node {
            for e in graph.edges_in(n) {
                let leaves = graph.cell_of(n) != graph.cell_of(e.to);
                fill_arcs.push(Arc {
                    node: dense[e.to.0 as usize],
                    packed: if leaves { LEAVES_CELL } else { 0 },
                });
            }
            fill_at.push(fill_arcs.len() as u32);
        }
        Net {
            slots,
            dense,
            node,
            geo,
            out_at,
            out,
            in_at,
            inn,
            fill_at,
            fill_arcs,
        }
    }

    /// The arcs out of dense node `d`.
    #[inline]
    pub(super) fn arcs_out(&self, d: u32) -> &[Arc] {
        self.out(d)
    }

    /// Number of nodes (dense ids `0..len`).
    pub(super) fn len(&self) -> usize {
        self.node.len()
    }

    /// The cell of dense node `d`.
    #[inline]
    pub(super) fn pos(&self, d: u32) -> Pos {
        let g = self.geo[d as usize];
        Pos::new(g.x as u32, g.y as u32)
    }

    /// [`Graph::edges_in`] of dense node `d`, in its order, as arcs (their cost left out).
    #[inline]
    pub(super) fn fill_in(&self, d: u32) -> &[Arc] {
        &self.fill_arcs[self.fill_at[d as usize] as usize..self.fill_at[d as usize + 1] as usize]
    }

    #[inline]
    fn out(&self, d: u32) -> &[Arc] {
        &self.out[self.out_at[d as usize] as usize..self.out_at[d as usize + 1] as usize]
    }

    #[inline]
    fn inn(&self, d: u32) -> &[Arc] {
        &self.inn[self.in_at[d as usize] as usize..self.in_at[d as usize + 1] as usize]
    }

    /// The dense id of a node.
    #[inline]
    pub(super) fn id(&self, n: Node) -> u32 {
        self.dense[n.0 as usize]
    }
}

impl Planner {
    /// The heuristic of dense node `n` towards `targets`.
    #[inline]
    fn estimate_of(geo: &[Geo], targets: &[Geo], gf: u64, gt: u64, n: u32) -> u64 {
        let v = geo[n as usize];
        let mut best = u64::MAX;
        for t in targets {
            let (dx, dy) = ((v.x - t.x).unsigned_abs(), (v.y - t.y).unsigned_abs());
            let turns = if v.vertical != t.vertical {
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

    /// Counts a search and builds the [`Net`] of `graph` if needed; returns the weights the
    /// heuristics use, `(gf, gt)`.
    fn begin_geo_search(&mut self, graph: &Graph) -> (u64, u64) {
        self.searches += 1;
        self.ensure_net(graph);
        let w = graph.weights();
        (w.gf as u64, w.gt as u64)
    }

    /// Builds the [`Net`] of `graph` (and A*'s records) if the planner has none of it yet.
    pub(super) fn ensure_net(&mut self, graph: &Graph) {
        if self.net.slots != graph.node_slots() || self.net.node.is_empty() {
            self.net = Net::new(graph);
            self.astate = vec![AState::default(); self.net.node.len()];
        }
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
        let net = std::mem::take(&mut self.net);
        let mut targets = std::mem::take(&mut self.targets);
        targets.set(&net, goals);
        let found = {
            let estimate = |n: u32| Planner::estimate_of(&net.geo, &targets.geo, gf, gt, n);
            let is_goal = |n: u32| targets.has(n);
            self.astar_core(graph, &net, start, estimate, is_goal, blocked)
        };
        self.net = net;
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
        let net = std::mem::take(&mut self.net);
        let (geo, near_r, other_r) = (&net.geo, &near, &other);
        let estimate = |n: u32| -> u64 {
            let v = geo[n as usize];
            let x = v.x as usize;
            if v.vertical {
                let here = if columns[x] { 0 } else { u64::MAX };
                here.min(gf * other_r[x] + 2 * gt)
            } else {
                gt + gf * near_r[x]
            }
        };
        // Goals face along y in goal columns (the contract): test those only, the caller's test
        // is the dearer one.
        let nodes = &net.node;
        let goal = |n: u32| {
            let v = geo[n as usize];
            v.vertical && columns[v.x as usize] && is_goal(nodes[n as usize])
        };
        let found = self.astar_core(graph, &net, start, estimate, goal, &blocked);
        self.last_nearest = found.map(|(g, d)| (self.searches, start, g, d));
        self.net = net;
        self.col_near = near;
        self.col_other = other;
        found
    }

    /// A* proper over the dense ids of `net`: the goal Dijkstra would settle first and its
    /// distance. Keeps closing nodes until the smallest estimate left exceeds that distance, so
    /// every node of every shortest path to it is closed for [`Planner::walk_back`], and every
    /// goal as near as the first is seen. `estimate` must be consistent and zero on goals.
    fn astar_core(
        &mut self,
        graph: &Graph,
        net: &Net,
        start: Node,
        estimate: impl Fn(u32) -> u64,
        is_goal: impl Fn(u32) -> bool,
        blocked: &impl Fn(Pos) -> bool,
    ) -> Option<(Node, u32)> {
        let gen = self.next_generation();
        let mut heap = std::mem::take(&mut self.aheap);
        let astate = &mut self.astate;
        let w = graph.weights();
        let s = net.id(start);
        // Clamped as every estimate is (the clamp keeps it consistent).
        let h = estimate(s).min(u32::MAX as u64);
        astate[s as usize] = AState {
            stamp: gen,
            closed: 0,
            dist: 0,
            estimate: h as u32,
        };
        heap.reset(w.gt.max(w.gs).max(w.gf) as u64, h);
        heap.push(h, s);
        let mut found: Option<(u32, u32)> = None;
        let mut settled = 0u64;
        while let Some((f, n)) = heap.pop() {
            if let Some((_, d)) = found {
                if f > d as u64 {
                    break;
                }
            }
            let ni = n as usize;
            if astate[ni].closed == gen {
                continue;
            }
            astate[ni].closed = gen;
            settled += 1;
            let d = astate[ni].dist;
            if is_goal(n) {
                match found {
                    None => found = Some((n, d)),
                    Some((g, gd)) if d == gd && n < g => found = Some((n, d)),
                    _ => {}
                }
            }
            for a in net.out(n) {
                let ti = a.node as usize;
                let st = astate[ti];
                if st.closed == gen {
                    continue;
                }
                let nd = d + a.cost();
                let seen = st.stamp == gen;
                if seen && st.dist <= nd {
                    continue;
                }
                if a.leaves_cell() {
                    let g = net.geo[ti];
                    if blocked(Pos::new(g.x as u32, g.y as u32)) {
                        continue;
                    }
                }
                let est = if seen {
                    st.estimate
                } else {
                    estimate(a.node).min(u32::MAX as u64) as u32
                };
                astate[ti] = AState {
                    stamp: gen,
                    closed: st.closed,
                    dist: nd,
                    estimate: est,
                };
                heap.push(nd as u64 + est as u64, a.node);
            }
        }
        self.settled += settled;
        self.aheap = heap;
        found.map(|(g, d)| (net.node[g as usize], d))
    }

    /// Whether node `n` was closed by the last A* search.
    pub(super) fn closed_in_last(&self, n: Node) -> bool {
        let d = self
            .net
            .dense
            .get(n.0 as usize)
            .copied()
            .unwrap_or(u32::MAX);
        d != u32::MAX && self.astate[d as usize].closed == self.generation
    }

    /// The path Dijkstra would return to `goal`, from the exact distances of the closed nodes:
    /// from the goal back to `start`, each node's predecessor is the node of its edges in that is
    /// tight and closed with the smallest `(distance, id)`, as Dijkstra's first relaxation at the
    /// final distance. The nodes are gathered in a reused buffer; the path is one allocation.
    pub(super) fn walk_back(
        &mut self,
        graph: &Graph,
        start: Node,
        goal: Node,
        cost: u32,
        blocked: &impl Fn(Pos) -> bool,
    ) -> Path {
        let mut path = Path::default();
        self.walk_back_into(graph, start, goal, cost, blocked, &mut path);
        path
    }

    /// [`Planner::walk_back`] into `out` (its node buffer reused: no allocation once it has
    /// grown to the longest path).
    pub(super) fn walk_back_into(
        &mut self,
        _graph: &Graph,
        start: Node,
        goal: Node,
        cost: u32,
        blocked: &impl Fn(Pos) -> bool,
        out: &mut Path,
    ) {
        let gen = self.generation;
        let net = &self.net;
        let mut back = std::mem::take(&mut self.back);
        back.clear();
        let (s, mut v) = (net.id(start), net.id(goal));
        back.push(v);
        while v != s {
            let sv = self.astate[v as usize];
            let g = net.geo[v as usize];
            let enter_ok = !blocked(Pos::new(g.x as u32, g.y as u32));
            let mut best: Option<(u32, u32)> = None;
            for a in net.inn(v) {
                let su = self.astate[a.node as usize];
                if su.closed != gen || su.dist.checked_add(a.cost()) != Some(sv.dist) {
                    continue;
                }
                if a.leaves_cell() && !enter_ok {
                    continue;
                }
                let key = (su.dist, a.node);
                if best.is_none_or(|b| key < b) {
                    best = Some(key);
                }
            }
            let (_, u) =
                best.expect("a closed node other than the start has a tight closed predecessor");
            v = u;
            back.push(v);
        }
        out.cost = cost;
        out.nodes.clear();
        out.nodes
            .extend(back.iter().rev().map(|&d| net.node[d as usize]));
        self.back = back;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::graph::Weights;
    use crate::layout::named;

    /// Dense ids follow node order (so ties broken by id are broken as by node), every real node
    /// has one, and the arcs in are exactly the edges out, turned round, with their costs.
    #[test]
    fn net_ids_keep_node_order_and_arcs_in_mirror_the_edges_out() {
        let l = named::get("paper-2").unwrap();
        let g = Graph::new(
            &l,
            Weights {
                gt: 7,
                gs: 3,
                ..Weights::default()
            },
        );
        let net = Net::new(&g);
        let real: Vec<Node> = (0..g.node_slots() as u32)
            .map(Node)
            .filter(|&n| g.is_node(n))
            .collect();
        assert_eq!(net.node, real);
        assert!(real.iter().enumerate().all(|(d, &n)| net.id(n) == d as u32));
        let mut out: Vec<(u32, u32, u32, bool)> = Vec::new();
        for &n in &real {
            for e in g.edges(n) {
                out.push((
                    net.id(n),
                    net.id(e.to),
                    e.cost,
                    g.cell_of(n) != g.cell_of(e.to),
                ));
            }
        }
        let mut inn: Vec<(u32, u32, u32, bool)> = (0..real.len() as u32)
            .flat_map(|v| {
                net.inn(v)
                    .iter()
                    .map(move |a| (a.node, v, a.cost(), a.leaves_cell()))
            })
            .collect();
        out.sort_unstable();
        inn.sort_unstable();
        assert!(out.len() > 100);
        assert_eq!(out, inn);
    }
}
