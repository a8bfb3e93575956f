//! The topological model: the weighted graph a [`Layout`] becomes, as in the paper's Figure 3.
//!
//! A plain track cell is one node. A turntable is split into 4 nodes, one per side (`N`, `E`, `S`,
//! `W`): going straight across (opposite sides) costs `gs`, turning 90 degrees (adjacent sides)
//! costs `gt`. Moving forward to the next track costs `gf`. Handling a cargo (pick or drop) costs
//! `gp + gm` and happens from a node where the robot faces along y, so that its side manipulator
//! reaches the shelf at x-1 or x+1.

pub mod planner;

use crate::error::{Error, Result};
use crate::layout::{Axis, Cell, Layout, Pos};
use serde::{Deserialize, Serialize};

/// The measured edge weights of the paper, in simulation steps (unit cycles).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Weights {
    /// `gt`: a 90-degree turn on a turntable.
    pub gt: u32,
    /// `gs`: passing straight across a turntable.
    pub gs: u32,
    /// `gf`: moving forward to the next track.
    pub gf: u32,
    /// `gp`: positioning before a pick or a drop.
    pub gp: u32,
    /// `gm`: manipulator operation of a pick or a drop.
    pub gm: u32,
}

impl Default for Weights {
    /// The paper's values: `gt = 22`, `gs = 1`, `gf = 1`, `gp = 5`, `gm = 4`.
    fn default() -> Self {
        Weights {
            gt: 22,
            gs: 1,
            gf: 1,
            gp: 5,
            gm: 4,
        }
    }
}

impl Weights {
    /// The cost of one pick or drop: positioning plus manipulation, `gp + gm` (9 by default).
    pub fn handling(&self) -> u32 {
        self.gp + self.gm
    }

    /// Checks that every weight is at least 1 and at most 1,000,000.
    pub fn check(&self) -> Result<()> {
        for (name, v) in [
            ("gt", self.gt),
            ("gs", self.gs),
            ("gf", self.gf),
            ("gp", self.gp),
            ("gm", self.gm),
        ] {
            if !(1..=1_000_000).contains(&v) {
                return Err(Error::param(name, format!("{v} is out of range; a weight is a whole number of steps from 1 to 1000000")));
            }
        }
        Ok(())
    }
}

/// A side of a turntable, and the direction a robot leaves it by.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Port {
    N = 0,
    E = 1,
    S = 2,
    W = 3,
}

impl Port {
    /// All four, in index order.
    pub const ALL: [Port; 4] = [Port::N, Port::E, Port::S, Port::W];

    /// The (dx, dy) of the neighbour this side faces.
    pub fn delta(self) -> (i64, i64) {
        match self {
            Port::N => (0, -1),
            Port::E => (1, 0),
            Port::S => (0, 1),
            Port::W => (-1, 0),
        }
    }

    /// The side facing the neighbour at (dx, dy).
    pub fn from_delta(dx: i64, dy: i64) -> Port {
        match (dx, dy) {
            (0, -1) => Port::N,
            (1, 0) => Port::E,
            (0, 1) => Port::S,
            _ => Port::W,
        }
    }

    /// The opposite side.
    pub fn opposite(self) -> Port {
        Port::ALL[(self as usize + 2) % 4]
    }

    /// Whether a robot on this side of a turntable faces along y.
    pub fn is_vertical(self) -> bool {
        matches!(self, Port::N | Port::S)
    }
}

/// A node of the graph: a track cell, and for a turntable one of its four sides.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct Node(pub u32);

/// What a robot does along an edge: the primary operation it becomes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EdgeKind {
    /// `MOVE` to the next track cell (`gf`).
    Forward,
    /// Straight across a turntable (`gs`).
    Straight,
    /// A 90-degree turn on a turntable (`gt`).
    Turn,
}

/// One edge of the graph.
#[derive(Debug, Clone, Copy)]
pub struct Edge {
    pub to: Node,
    pub cost: u32,
    pub kind: EdgeKind,
}

/// The weighted graph of a layout, in compressed adjacency form. Edges are symmetric unless the
/// layout has one-way tracks: then a move against a track's direction has no edge.
#[derive(Debug, Clone)]
pub struct Graph {
    width: u32,
    /// Edges of node `n` are `edges[offsets[n]..offsets[n + 1]]`.
    offsets: Vec<u32>,
    edges: Vec<Edge>,
    /// The edges into each node, in the same form (`to` is the node an edge comes from); empty
    /// when the graph is symmetric (then a node's edges in are its edges out).
    in_offsets: Vec<u32>,
    in_edges: Vec<Edge>,
    /// Whether node `n` exists (a plain cell has only its side-0 node).
    valid: Vec<bool>,
    weights: Weights,
}

impl Graph {
    /// Builds the graph of `layout` with `weights`.
    ///
    /// Complexity: O(cells).
    pub fn new(layout: &Layout, weights: Weights) -> Graph {
        let n_nodes = layout.len() * 4;
        let mut valid = vec![false; n_nodes];
        let mut adj: Vec<Vec<Edge>> = vec![Vec::new(); n_nodes];
        for i in 0..layout.len() {
            let p = layout.pos(i);
            match layout.cell(p) {
                Cell::Track(axis, _) => {
                    let from = Graph::node_at(layout.width(), p, Port::N);
                    valid[from.0 as usize] = true;
                    let sides: [Port; 2] = match axis {
                        Axis::Horizontal => [Port::E, Port::W],
                        Axis::Vertical => [Port::N, Port::S],
                    };
                    for side in sides {
                        if let Some(to) = Graph::entry(layout, p, side) {
                            adj[from.0 as usize].push(Edge {
                                to,
                                cost: weights.gf,
                                kind: EdgeKind::Forward,
                            });
                        }
                    }
                }
                Cell::Turntable => {
                    for side in Port::ALL {
                        let from = Graph::node_at(layout.width(), p, side);
                        valid[from.0 as usize] = true;
                        for other in Port::ALL {
                            if other == side {
                                continue;
                            }
                            let (cost, kind) = if other == side.opposite() {
                                (weights.gs, EdgeKind::Straight)
                            } else {
                                (weights.gt, EdgeKind::Turn)
                            };
                            adj[from.0 as usize].push(Edge {
                                to: Graph::node_at(layout.width(), p, other),
                                cost,
                                kind,
                            });
                        }
                        if let Some(to) = Graph::entry(layout, p, side) {
                            adj[from.0 as usize].push(Edge {
                                to,
                                cost: weights.gf,
                                kind: EdgeKind::Forward,
                            });
                        }
                    }
                }
                _ => {}
            }
        }
        let (mut in_offsets, mut in_edges) = (Vec::new(), Vec::new());
        if layout.is_one_way() {
            let mut rev: Vec<Vec<Edge>> = vec![Vec::new(); n_nodes];
            for (from, list) in adj.iter().enumerate() {
                for e in list {
                    rev[e.to.0 as usize].push(Edge {
                        to: Node(from as u32),
                        ..*e
                    });
                }
            }
            (in_offsets, in_edges) = Graph::compress(rev);
        }
        let (offsets, edges) = Graph::compress(adj);
        Graph {
            width: layout.width(),
            offsets,
            edges,
            in_offsets,
            in_edges,
            valid,
            weights,
        }
    }

    /// Adjacency lists in compressed form: offsets (one more than lists) and the edges.
    fn compress(adj: Vec<Vec<Edge>>) -> (Vec<u32>, Vec<Edge>) {
        let mut offsets = Vec::with_capacity(adj.len() + 1);
        let mut edges = Vec::new();
        offsets.push(0);
        for list in adj {
            edges.extend(list);
            offsets.push(edges.len() as u32);
        }
        (offsets, edges)
    }

    /// The node a robot reaches when it leaves cell `p` by `side`, if a track continues there.
    fn entry(layout: &Layout, p: Pos, side: Port) -> Option<Node> {
        let (dx, dy) = side.delta();
        let q = layout.neighbour(p, dx, dy)?;
        if !layout.allows(p, q) {
            return None;
        }
        Some(match layout.cell(q) {
            // A robot entering a turntable from the west is on its west side.
            Cell::Turntable => Graph::node_at(layout.width(), q, side.opposite()),
            _ => Graph::node_at(layout.width(), q, Port::N),
        })
    }

    fn node_at(width: u32, p: Pos, side: Port) -> Node {
        Node(((p.y * width + p.x) * 4) + side as u32)
    }

    /// The node of cell `p`: its `side` on a turntable, the only node of a plain track.
    pub fn node(&self, layout: &Layout, p: Pos, side: Port) -> Node {
        match layout.cell(p) {
            Cell::Turntable => Graph::node_at(self.width, p, side),
            _ => Graph::node_at(self.width, p, Port::N),
        }
    }

    /// The cell a node is on.
    pub fn cell_of(&self, n: Node) -> Pos {
        let i = n.0 / 4;
        Pos::new(i % self.width, i / self.width)
    }

    /// The turntable side of a node (`N` for plain tracks).
    pub fn port_of(&self, n: Node) -> Port {
        Port::ALL[(n.0 % 4) as usize]
    }

    /// The edges out of `n`.
    pub fn edges(&self, n: Node) -> &[Edge] {
        let i = n.0 as usize;
        &self.edges[self.offsets[i] as usize..self.offsets[i + 1] as usize]
    }

    /// The edges into `n`, each with `to` naming the node it comes from (its cost and kind are
    /// the edge's). On a layout without one-way tracks these are [`Graph::edges`]`(n)`.
    pub fn edges_in(&self, n: Node) -> &[Edge] {
        if self.in_offsets.is_empty() {
            return self.edges(n);
        }
        let i = n.0 as usize;
        &self.in_edges[self.in_offsets[i] as usize..self.in_offsets[i + 1] as usize]
    }

    /// Number of node slots (4 per cell; see [`Graph::is_node`]).
    pub fn node_slots(&self) -> usize {
        self.valid.len()
    }

    /// Whether the slot is a node of the graph.
    pub fn is_node(&self, n: Node) -> bool {
        self.valid[n.0 as usize]
    }

    /// The weights the graph was built with.
    pub fn weights(&self) -> Weights {
        self.weights
    }

    /// The nodes from which a robot handles the shelf or destination at `p` from side `side`
    /// (`1`: standing at x+1, `-1`: standing at x-1): facing along y, or on a turntable from any
    /// side when `turntable_any` (the `turntable_handling = any` reading).
    pub fn handling_nodes(
        &self,
        layout: &Layout,
        p: Pos,
        side: i64,
        turntable_any: bool,
    ) -> Vec<Node> {
        match layout.handling_cell(p, side) {
            None => Vec::new(),
            Some(q) => match layout.cell(q) {
                Cell::Turntable => {
                    let ports: &[Port] = if turntable_any {
                        &Port::ALL
                    } else {
                        &[Port::N, Port::S]
                    };
                    ports.iter().map(|&s| self.node(layout, q, s)).collect()
                }
                _ => vec![self.node(layout, q, Port::N)],
            },
        }
    }

    /// Whether a robot on node `n` faces along y (can handle cargo at x-1 and x+1).
    pub fn faces_vertical(&self, layout: &Layout, n: Node) -> bool {
        let p = self.cell_of(n);
        match layout.cell(p) {
            Cell::Turntable => self.port_of(n).is_vertical(),
            Cell::Track(Axis::Vertical, _) => true,
            _ => false,
        }
    }
}
