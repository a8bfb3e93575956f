//! The asker steps aside (beyond the paper; issue 26, docs/model.md "Crowds that never
//! gridlock"). A robot with nothing to do that a working robot waits for makes room off the
//! working robot's way (`siding.rs`); where every free cell off that way lies behind the working
//! robot (a one-lane corridor, the asker between the idle robot and every siding), the idle robot
//! stays boxed in and the two withdraw from each other for ever (the jam sweep's `head-on` and
//! `idle-boxed` ends). Here the working robot, its wait over and the idle robot still on the cell
//! it needs, sees that: it then drives to the nearest free cell off the idle robot's way out (a
//! siding behind it), and plans its task again from there; the idle robot, asked again, now finds
//! its way out free.
//!
//! Read from the map, the occupied tracks and the orders list alone (which robot has work: an
//! order taken or cargo carried); each robot computes the other's ways as its own. No message.

use super::robot::Task;
use super::World;
use crate::graph::Node;
use crate::layout::Pos;

impl World {
    /// Robot `i`, its wait over, still finds `cell` taken by a robot with nothing to do (no cargo,
    /// no order taken). If that robot's shortest way out to a free cell off `i`'s way to its work
    /// leads through `i`'s own cell, `i` drives to the nearest free cell off that way out (not
    /// through the other robot) as a `WITHDRAWAL_MOVE`. Returns whether it did. Its searches are
    /// not counted where it does not act.
    pub(super) fn step_aside(&mut self, i: usize, cell: Pos) -> bool {
        self.counted_if_acted(|w| w.step_aside_now(i, cell))
    }

    /// [`World::step_aside`] itself.
    fn step_aside_now(&mut self, i: usize, cell: Pos) -> bool {
        if self.robots[i].in_depot {
            return false;
        }
        let Some(j) = self.state.occupant(&self.env, cell) else {
            return false;
        };
        let j = j.0 as usize;
        let idle = |r: &super::Robot| r.carrying.is_none() && !matches!(r.task, Task::GotoPick(_));
        // Only a robot that tried to give way and found itself boxed in (waiting, withdrawing).
        let boxed = |r: &super::Robot| r.task == Task::Withdraw && r.wait > 0 && r.moves.is_empty();
        if j == i || !idle(&self.robots[j]) || !boxed(&self.robots[j]) || idle(&self.robots[i]) {
            return false;
        }
        let Some(on_way) = self.way_cells(i) else {
            return false;
        };
        let g = &self.env.graph;
        let here = g.cell_of(self.robots[i].node);
        let (env, state) = (&self.env, &self.state);
        let idx = |c: Pos| env.layout.index(c);
        // The idle robot's way out, as if this robot were not there.
        let taken_but_me = |c: Pos| c != here && c != cell && state.occupant(env, c).is_some();
        let out = |n: Node| {
            let c = env.graph.cell_of(n);
            !on_way[idx(c)] && !taken_but_me(c)
        };
        let from = self.robots[j].node;
        let Some(way_out) = self.planner.shortest_path(g, from, out, taken_but_me) else {
            return false;
        };
        let mut on_out = vec![false; env.layout.len()];
        for &n in &way_out.nodes {
            on_out[idx(g.cell_of(n))] = true;
        }
        if !on_out[idx(here)] {
            return false;
        }
        // Aside: the nearest free cell off the idle robot's way out, not through it.
        let taken = |c: Pos| c != here && state.occupant(env, c).is_some();
        let aside = |n: Node| {
            let c = env.graph.cell_of(n);
            !on_out[idx(c)] && !taken(c)
        };
        let Some(path) = self
            .planner
            .shortest_path(g, self.robots[i].node, aside, taken)
        else {
            return false;
        };
        if self.robots[i].carrying.is_none() {
            self.release_cargo(i);
        }
        self.robots[i].moves.clear();
        self.queue_path(i, &path);
        self.robots[i].task = Task::Withdraw;
        self.robots[i].stats.withdrawals += 1;
        self.note_task(i, "WITHDRAWAL_MOVE", Some(cell), true);
        true
    }
}
