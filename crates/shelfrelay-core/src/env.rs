//! The map a run happens in: the warehouse `W[XW, YW]` with its tracks `T`, shelves `S` and
//! destinations `D` (the checked [`Layout`]), the paper's topological model of it (the weighted
//! [`Graph`], where a turntable is four nodes joined by straight ahead `gs` and a 90° turn `gt`, a
//! move to the next track costs `gf` and picking or dropping `(gp + gm)/2`), the alleys `xa` with
//! the shelves `S(xa-1, *)` on their left and `S(xa+1, *)` on their right that Algorithm 2 counts,
//! the parking places robots start on and return to (`RETURN_TO_ORIGIN`), and the run's
//! [`Params`]. None of it changes during a run; the world and the strategies both read it, and it
//! depends on neither.

use crate::config::Params;
use crate::graph::{Graph, Node};
use crate::layout::{Cell, Layout, Pos};

/// An alley: a column of track from which robots handle the shelves beside it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Alley {
    /// Its column `xa`.
    pub x: u32,
    /// Shelves at `xa - 1` a robot in this alley picks from, top to bottom.
    pub left: Vec<Pos>,
    /// Shelves at `xa + 1` a robot in this alley drops onto, top to bottom.
    pub right: Vec<Pos>,
    /// Destinations at `xa + 1` a robot in this alley drops into.
    pub dests: Vec<u32>,
}

/// What does not change during a run: the layout, its graph, the parameters, the alleys.
#[derive(Debug, Clone)]
pub struct Env {
    pub layout: Layout,
    pub graph: Graph,
    pub params: Params,
    /// Alleys, left to right.
    pub alleys: Vec<Alley>,
    /// For each node slot: 1 + the cell index of the shelf a robot there picks from, or 0.
    pick_from: Vec<u32>,
    /// For each cell: whether it is a parking place.
    is_parking: Vec<bool>,
    /// For each cell: the alley whose `left` (`right`) list holds the shelf there, or `u32::MAX`
    /// (a shelf is on the left of at most one alley and on the right of at most one).
    left_of: Vec<u32>,
    right_of: Vec<u32>,
    /// [`Env::pick_nodes`] of every shelf, by cell index: those of cell `i` are
    /// `picks[picks_at[i]..picks_at[i + 1]]` (none for a cell that is no shelf).
    picks_at: Vec<u32>,
    picks: Vec<Node>,
}

impl Env {
    /// Builds the graph and the alleys of a layout.
    pub fn new(layout: Layout, params: Params) -> Env {
        let graph = Graph::new(&layout, params.weights);
        let mut pick_from = vec![0u32; graph.node_slots()];
        for &s in layout.shelves() {
            for n in graph.handling_nodes(&layout, s, 1, params.turntable_handling_any) {
                pick_from[n.0 as usize] = layout.index(s) as u32 + 1;
            }
        }
        let (mut picks_at, mut picks) = (Vec::with_capacity(layout.len() + 1), Vec::new());
        for i in 0..layout.len() {
            picks_at.push(picks.len() as u32);
            let p = layout.pos(i);
            if matches!(layout.cell(p), Cell::Shelf { .. }) {
                picks.extend(graph.handling_nodes(&layout, p, 1, params.turntable_handling_any));
            }
        }
        picks_at.push(picks.len() as u32);
        let mut alleys: Vec<Alley> = Vec::new();
        for x in 0..layout.width() {
            let mut a = Alley {
                x,
                left: vec![],
                right: vec![],
                dests: vec![],
            };
            for y in 0..layout.height() {
                let here = Pos::new(x, y);
                if !layout.cell(here).can_face_vertical() {
                    continue;
                }
                if x > 0 {
                    let l = Pos::new(x - 1, y);
                    if matches!(layout.cell(l), Cell::Shelf { .. }) {
                        a.left.push(l);
                    }
                }
                if x + 1 < layout.width() {
                    let r = Pos::new(x + 1, y);
                    match layout.cell(r) {
                        Cell::Shelf { .. } => a.right.push(r),
                        Cell::Destination(d) => a.dests.push(d),
                        _ => {}
                    }
                }
            }
            if !(a.left.is_empty() && a.right.is_empty() && a.dests.is_empty()) {
                alleys.push(a);
            }
        }
        let mut is_parking = vec![false; layout.len()];
        for &p in layout.parking() {
            is_parking[layout.index(p)] = true;
        }
        let (mut left_of, mut right_of) =
            (vec![u32::MAX; layout.len()], vec![u32::MAX; layout.len()]);
        for (i, a) in alleys.iter().enumerate() {
            for &p in &a.left {
                left_of[layout.index(p)] = i as u32;
            }
            for &p in &a.right {
                right_of[layout.index(p)] = i as u32;
            }
        }
        Env {
            layout,
            graph,
            params,
            alleys,
            pick_from,
            is_parking,
            left_of,
            right_of,
            picks_at,
            picks,
        }
    }

    /// [`Env::pick_nodes`] of the shelf at `p`, kept from the start (no allocation); empty where
    /// `p` is no shelf.
    pub fn pick_nodes_of(&self, p: Pos) -> &[Node] {
        let i = self.layout.index(p);
        &self.picks[self.picks_at[i] as usize..self.picks_at[i + 1] as usize]
    }

    /// The nodes from which a robot picks the cargo of the shelf at `p` (the alley on its right).
    pub fn pick_nodes(&self, p: Pos) -> Vec<Node> {
        self.handling_nodes(p, 1)
    }

    /// The nodes from which a robot handles the shelf or destination at `p` standing at
    /// x + `side`, under this run's `turntable_handling` reading.
    pub fn handling_nodes(&self, p: Pos, side: i64) -> Vec<Node> {
        self.graph
            .handling_nodes(&self.layout, p, side, self.params.turntable_handling_any)
    }

    /// The shelf a robot on node `n` picks from (the shelf on its left, facing along y).
    pub fn pick_shelf(&self, n: Node) -> Option<Pos> {
        match self.pick_from[n.0 as usize] {
            0 => None,
            i => Some(self.layout.pos(i as usize - 1)),
        }
    }

    /// Whether cell `p` is a parking place.
    pub fn is_parking(&self, p: Pos) -> bool {
        self.is_parking[self.layout.index(p)]
    }

    /// The alley whose left shelves (`S(xa-1, *)`) hold the shelf of cell index `pi`, if any.
    pub(crate) fn alley_left_of(&self, pi: usize) -> Option<usize> {
        match self.left_of[pi] {
            u32::MAX => None,
            a => Some(a as usize),
        }
    }

    /// The alley whose right shelves (`S(xa+1, *)`) hold the shelf of cell index `pi`, if any.
    pub(crate) fn alley_right_of(&self, pi: usize) -> Option<usize> {
        match self.right_of[pi] {
            u32::MAX => None,
            a => Some(a as usize),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::layout::named;

    /// The kept pick nodes are `pick_nodes` of every shelf, under both handling readings, and
    /// none elsewhere.
    #[test]
    fn kept_pick_nodes_are_those_computed() {
        for name in ["paper-1", "paper-2", "large-20x20"] {
            for reading in ["any", "facing"] {
                let mut params = Params::default();
                params.set("turntable_handling", reading).unwrap();
                let env = Env::new(named::get(name).unwrap(), params);
                for i in 0..env.layout.len() {
                    let p = env.layout.pos(i);
                    let shelf = matches!(env.layout.cell(p), Cell::Shelf { .. });
                    let want = if shelf { env.pick_nodes(p) } else { vec![] };
                    assert_eq!(env.pick_nodes_of(p), &want[..], "{name} {reading} {p}");
                }
            }
        }
    }
}
