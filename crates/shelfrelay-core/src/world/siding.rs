//! Giving way off the asker's path (beyond the paper; issue 26, docs/model.md "Crowds that never
//! gridlock"). A robot with nothing to do that another robot waits for used to give way straight
//! away from it for a random number of cells, never into a pocket; on a single lane, or with a
//! dead end as the only cell off the lane, it stayed in the other's way (the jam sweep's
//! `idle-boxed` and `livelock` classes). Here it drives to the nearest free cell that is not on
//! the asker's way to its work, a siding, and stays there until the asker has got on (the rule of
//! [`World::return_to_origin`] for a robot that gave way).
//!
//! What a robot uses is what the paper lets it observe: the occupied tracks (`EMPTY(T)`) and the
//! global orders list, which says which cargo the asker has taken (its shelf) or carries (its
//! destination, or the shelf it hands the cargo over onto); the asker's way is the shortest path
//! from its cell to that work on the map, which every robot can compute alike. No message.

use super::robot::Task;
use super::zones::{is_dead_end, is_pocket};
use super::World;
use crate::graph::planner::Path;
use crate::graph::{EdgeKind, Node};
use crate::layout::Pos;
use crate::state::Place;
use crate::strategy::DropTarget;

impl World {
    /// The nodes robot `o` works toward, as the orders list shows them: where it drops the cargo
    /// it carries, or where it picks the cargo it has taken. `None` for a robot without work.
    fn work_goals(&self, o: usize) -> Option<Vec<Node>> {
        let r = &self.robots[o];
        if let Some(c) = r.carrying {
            let cell = match r.drop_target {
                Some(DropTarget::Shelf(p)) => p,
                Some(DropTarget::Destination(k)) => self.env.layout.destinations()[k as usize],
                None => self.env.layout.destinations()[self.state.cargo(c).to as usize],
            };
            return Some(self.env.handling_nodes(cell, -1));
        }
        if let Task::GotoPick(c) = r.task {
            if let Place::Shelf(p) = self.state.cargo(c).place {
                return Some(self.env.handling_nodes(p, 1));
            }
        }
        None
    }

    /// The cells of robot `o`'s way to its work (see [`World::work_goals`]), its own cell first,
    /// as a mask over the layout: the shortest path on the map. `None` for a robot without work.
    pub(super) fn way_cells(&mut self, o: usize) -> Option<Vec<bool>> {
        let goals = self.work_goals(o)?;
        let mut way = Path::default();
        let g = &self.env.graph;
        if !self
            .planner
            .astar_avoiding_into(g, self.robots[o].node, &goals, None, &mut way)
        {
            return None;
        }
        let layout = &self.env.layout;
        let mut on_way = vec![false; layout.len()];
        for &n in &way.nodes {
            on_way[layout.index(g.cell_of(n))] = true;
        }
        Some(on_way)
    }

    /// Robot `i`, with nothing to do, gives way to the working robot on `from` that waits for its
    /// cell: it plans the shortest way, over free tracks, to the nearest free cell off that
    /// robot's way to its work (see the module), and queues it as a `WITHDRAWAL_MOVE`. Returns
    /// whether it did; `false` (the asker has no work, or no such cell is reachable) leaves the
    /// give-way rule of before, a withdrawal straight away from `from`.
    pub(super) fn withdraw_off_path(&mut self, i: usize, from: Pos) -> bool {
        // The look at the other's way is not counted where the rule does not act (the planner's
        // `plans` and `plan_nodes` stay those of the rule of before there).
        self.robots[i].sided = false;
        self.counted_if_acted(|w| w.siding(i, from))
    }

    /// Runs `rule` (a crowd rule that looks ahead with the planner before it decides) and keeps
    /// the planner's `searches` and `settled` counts of that look only if the rule acted (returned
    /// `true`), so that where it does not act, `plans` and `plan_nodes` stay those of the rule of
    /// before. Returns what `rule` returned.
    pub(super) fn counted_if_acted(&mut self, rule: impl FnOnce(&mut World) -> bool) -> bool {
        let counted = (self.planner.searches, self.planner.settled);
        let acted = rule(self);
        if !acted {
            (self.planner.searches, self.planner.settled) = counted;
        }
        acted
    }

    /// [`World::withdraw_off_path`] itself.
    fn siding(&mut self, i: usize, from: Pos) -> bool {
        if self.robots[i].in_depot {
            return false;
        }
        let Some(o) = self.state.occupant(&self.env, from) else {
            return false;
        };
        let o = o.0 as usize;
        if o == i {
            return false;
        }
        let Some(mut on_way) = self.way_cells(o) else {
            return false;
        };
        let (g, layout) = (&self.env.graph, &self.env.layout);
        let here = g.cell_of(self.robots[i].node);
        on_way[layout.index(here)] = true;
        on_way[layout.index(from)] = true;
        let (env, state) = (&self.env, &self.state);
        let taken = |c: Pos| c != here && state.occupant(env, c).is_some();
        // A working robot leaves its withdrawal as before unless straight on ends in a dead end
        // on the other's way (two robots swapping ends of a dead-end column, each backing off into
        // the other's destination cell).
        let giving_way = self.robots[i].is_idle();
        match self.straight_run(i, from, &on_way) {
            Straight::Leaves => return false,
            Straight::Stays if !giving_way => return false,
            _ => {}
        }
        let siding = |n: Node| {
            let c = env.graph.cell_of(n);
            !on_way[env.layout.index(c)] && !taken(c)
        };
        let Some(path) = self
            .planner
            .shortest_path(&env.graph, self.robots[i].node, siding, taken)
        else {
            return false;
        };
        self.robots[i].moves.clear();
        self.queue_path(i, &path);
        self.robots[i].task = Task::Withdraw;
        self.robots[i].sided = giving_way;
        self.robots[i].stats.withdrawals += 1;
        self.note_task(i, "WITHDRAWAL_MOVE", Some(from), true);
        true
    }

    /// Where the withdrawal of before, straight away from `from` for up to `withdraw_max` cells
    /// (ahead, or straight across a turntable and on), goes: past a free cell off the asker's way
    /// `on_way` (then that rule can make room, and it stays), or only along it, to a dead end or
    /// not.
    fn straight_run(&self, i: usize, from: Pos, on_way: &[bool]) -> Straight {
        let g = &self.env.graph;
        let giving_way = self.robots[i].is_idle();
        let (mut prev, mut cur) = (from, self.robots[i].node);
        for _ in 0..self.env.params.withdraw_max {
            let cur_cell = g.cell_of(cur);
            let free = |n: Node| self.may_withdraw_into(n, prev, cur_cell, from, giving_way);
            let ahead = g
                .edges(cur)
                .iter()
                .find(|e| e.kind == EdgeKind::Forward && free(e.to))
                .map(|e| e.to)
                .or_else(|| {
                    g.edges(cur)
                        .iter()
                        .filter(|e| e.kind == EdgeKind::Straight)
                        .flat_map(|e| g.edges(e.to))
                        .find(|e| e.kind == EdgeKind::Forward && free(e.to))
                        .map(|e| e.to)
                });
            let Some(n) = ahead else { break };
            let c = g.cell_of(n);
            if !on_way[self.env.layout.index(c)] {
                return Straight::Leaves;
            }
            if is_dead_end(&self.env, c) {
                return Straight::DeadEnd;
            }
            prev = cur_cell;
            cur = n;
        }
        Straight::Stays
    }
}

impl World {
    /// Whether robot `i` could start a withdrawal away from `blocked`: some cell it would drive
    /// onto first is free.
    pub(super) fn can_drive_away(&self, i: usize, blocked: Option<Pos>) -> bool {
        let Some(b) = blocked else { return false };
        if self.robots[i].in_depot {
            return false;
        }
        let here = self.env.graph.cell_of(self.robots[i].node);
        let giving_way = self.robots[i].is_idle();
        self.away_cells(self.robots[i].node, b).iter().any(|&c| {
            self.state.occupant(&self.env, c).is_none()
                && !(giving_way && is_pocket(&self.env, c, here, b))
        })
    }

    /// The cells a robot on node `n` could drive onto with its first move of a withdrawal away
    /// from `blocked`: ahead, straight across a turntable and on, or turned to a side and on, in
    /// the order [`World::withdraw`] tries them (not `blocked` nor its own cell).
    pub(super) fn away_cells(&self, n: Node, blocked: Pos) -> Vec<Pos> {
        let g = &self.env.graph;
        let here = g.cell_of(n);
        let out = |m: Node| {
            g.edges(m)
                .iter()
                .filter(|e| e.kind == EdgeKind::Forward)
                .map(|e| g.cell_of(e.to))
                .collect::<Vec<_>>()
        };
        let mut cells = out(n);
        for e in g.edges(n) {
            if matches!(e.kind, EdgeKind::Straight) {
                cells.extend(out(e.to));
            }
        }
        for e in g.edges(n) {
            if matches!(e.kind, EdgeKind::Turn) {
                cells.extend(out(e.to));
            }
        }
        cells.retain(|&c| c != blocked && c != here);
        cells.dedup();
        cells
    }
}

/// Where a straight withdrawal goes (see [`World::straight_run`]).
enum Straight {
    /// Past a free cell off the other robot's way.
    Leaves,
    /// Only along the other's way, into a dead end on it.
    DeadEnd,
    /// Only along the other's way.
    Stays,
}
