//! Zone control of one-lane stretches (beyond the paper; parameter `zone_control`). A *zone* is a
//! maximal run of plain track cells (not turntables, not parking places) joined end to end: a
//! one-lane stretch of an alley or a corridor between two junctions, where robots cannot pass
//! each other. The classic rule of AGV guide paths: a robot enters a zone only when no robot in it
//! entered from the other end. The end the first robot entered an empty zone by is written in the
//! zone's record (a reservation of the shared list, as alleys are reserved); every robot reads it
//! and the zone's occupied tracks (`EMPTY(T)`), nothing else. Without it a crowd fills the
//! destinations' alley from both ends and no robot in it can move (docs/model.md, "Zone control").

use crate::env::Env;
use crate::layout::{Cell, Pos};
use crate::state::{RobotId, State};

/// The zones of a layout and the end each one is entered by now.
#[derive(Debug, Clone)]
pub(crate) struct Zones {
    /// The zone of each cell (by `Layout::index`), `u32::MAX` for none.
    of: Vec<u32>,
    /// The cells of each zone.
    cells: Vec<Vec<Pos>>,
    /// The cell outside the zone the robots now in it came from (valid while one is in it).
    from: Vec<Option<Pos>>,
}

const NONE: u32 = u32::MAX;

impl Zones {
    /// Finds the zones of `env`'s layout: plain track cells joined through a move of the graph
    /// (either way), longer than one cell (a single cell is held by its occupant already).
    pub(crate) fn new(env: &Env) -> Zones {
        let l = &env.layout;
        let (w, h) = (l.width(), l.height());
        let plain = |p: Pos| matches!(l.cell(p), Cell::Track(..)) && !env.is_parking(p);
        let mut of = vec![NONE; (w * h) as usize];
        let mut cells: Vec<Vec<Pos>> = Vec::new();
        for y in 0..h {
            for x in 0..w {
                let p = Pos::new(x, y);
                if !plain(p) || of[l.index(p)] != NONE {
                    continue;
                }
                let id = cells.len() as u32;
                let mut zone = vec![p];
                of[l.index(p)] = id;
                let mut k = 0;
                while k < zone.len() {
                    let c = zone[k];
                    k += 1;
                    for q in Self::joined(env, c) {
                        if plain(q) && of[l.index(q)] == NONE {
                            of[l.index(q)] = id;
                            zone.push(q);
                        }
                    }
                }
                cells.push(zone);
            }
        }
        // A zone of one cell needs no control (its occupant holds it): clear it.
        for z in cells.iter().filter(|z| z.len() < 2) {
            for &c in z {
                of[l.index(c)] = NONE;
            }
        }
        let from = vec![None; cells.len()];
        Zones { of, cells, from }
    }

    /// The cells a move of the graph joins to `c`, either way.
    pub(crate) fn joined(env: &Env, c: Pos) -> Vec<Pos> {
        let g = &env.graph;
        let mut out = Vec::new();
        for side in crate::graph::Port::ALL {
            let n = g.node(&env.layout, c, side);
            if !g.is_node(n) {
                continue;
            }
            for e in g.edges(n).iter().chain(g.edges_in(n)) {
                let q = g.cell_of(e.to);
                if q != c && !out.contains(&q) {
                    out.push(q);
                }
            }
        }
        out
    }

    /// The zone of `c`, if it is in one.
    fn zone(&self, env: &Env, c: Pos) -> Option<usize> {
        let z = self.of[env.layout.index(c)];
        (z != NONE).then_some(z as usize)
    }

    /// Whether a robot on `here` may enter the cell `to` under zone control: `to` is in no zone,
    /// or the robot is in that zone already, or no working robot is in it (`working`: it has an
    /// order or cargo; one resting there gives way as usual), or the robots in it came in by the
    /// same cell `here`.
    pub(crate) fn may_enter(
        &self,
        env: &Env,
        state: &State,
        here: Pos,
        to: Pos,
        working: impl Fn(RobotId) -> bool,
    ) -> bool {
        let Some(z) = self.zone(env, to) else {
            return true;
        };
        if self.zone(env, here) == Some(z) {
            return true;
        }
        let someone = self.cells[z]
            .iter()
            .any(|&c| state.occupant(env, c).is_some_and(&working));
        !someone || self.from[z] == Some(here)
    }

    /// Notes a move from `here` to `to`, before it is made: entering a zone with no working robot
    /// in it sets the end it is entered by.
    pub(crate) fn entered(
        &mut self,
        env: &Env,
        state: &State,
        here: Pos,
        to: Pos,
        working: impl Fn(RobotId) -> bool,
    ) {
        let Some(z) = self.zone(env, to) else {
            return;
        };
        if self.zone(env, here) == Some(z) {
            return;
        }
        let others = self.cells[z]
            .iter()
            .any(|&c| state.occupant(env, c).is_some_and(&working));
        if !others {
            self.from[z] = Some(here);
        }
    }
}

/// Whether the cell `c` a robot on `here` would withdraw (or give way) onto is a *pocket* for it
/// (beyond the paper, issue 19's WR-1): every move out of `c` leads back to its own cell `here`
/// or to the cell `blocked` of the robot it makes room for. There the robot can only come back
/// out through the robot it made room for, which may need the very cell it now holds: on a
/// one-way map a `|` cell above a `^` is one. Read from the map alone (the moves of the graph).
pub(crate) fn is_pocket(env: &Env, c: Pos, here: Pos, blocked: Pos) -> bool {
    exits(env, c).all(|y| y == here || y == blocked)
}

/// The cells the moves out of `c` reach (some more than once).
fn exits(env: &Env, c: Pos) -> impl Iterator<Item = Pos> + '_ {
    let g = &env.graph;
    crate::graph::Port::ALL
        .into_iter()
        .map(move |side| g.node(&env.layout, c, side))
        .filter(move |&n| g.is_node(n))
        .flat_map(move |n| g.edges(n).iter())
        .filter(|e| e.kind == crate::graph::EdgeKind::Forward)
        .map(move |e| g.cell_of(e.to))
        .filter(move |&y| y != c)
}

/// Whether `c` is a dead end: the moves out of it reach one cell at most. A robot resting there
/// walls that cell off for every robot that needs it, and can leave only through the cell in
/// front of it, where such a robot then waits (on a one-way map, a `|` cell above a `^`).
pub(crate) fn is_dead_end(env: &Env, c: Pos) -> bool {
    let mut out = exits(env, c);
    let first = out.next();
    out.all(|y| Some(y) == first)
}
