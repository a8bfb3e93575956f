//! Handing the order over (beyond the paper; issue 26, docs/model.md "Crowds that never
//! gridlock"). A robot going to pick finds, its wait over, the cell it needs still held by a robot
//! with nothing to do that tried to give way and is held up, and stepping aside (`step_aside.rs`)
//! does not free it. On a single line of track the idle robot stands between the working robot
//! and its work cell (or on it) and can never get behind it: only the idle robot can do that
//! work (the jam sweep's `handover` ends). The working robot then gives its order back to the
//! global orders list (state free again, with the alley it held) and plans again; the robot in
//! its way, asked by nobody now, plans its next task, finds the free cargo nearest, and takes
//! it. The robot that gave the order away does not choose that cargo again until a pick or a
//! drop is made somewhere (the orders list changed), so the two do not take it from each other
//! in turn. The first time a robot is held up so it withdraws, as the paper's robot does (on the
//! paper's layouts such a robot mostly gets out of the way); the second time, for the same order
//! and by the same robot, it hands the order over.
//!
//! Read from the orders list (which robot has work: an order taken or cargo carried; how many
//! picks and drops were made) and the occupied tracks alone. No message.

use super::robot::Task;
use super::World;
use crate::layout::Pos;
use crate::state::{CargoId, Place, RobotId};

impl World {
    /// Robot `i`, going to pick, its wait over and stepping aside not possible, still finds
    /// `cell` taken by a robot with nothing to do (no cargo, no order) that tried to give way and
    /// is held up (withdrawing, waiting or its wait just over), for the second time on this order
    /// by that robot: it gives its order back and plans again without it.
    /// Returns whether it did.
    pub(super) fn hand_over(&mut self, i: usize, cell: Pos) -> bool {
        // Part of `zone_control` (as release control is): off, the paper's rules alone.
        let Task::GotoPick(c) = self.robots[i].task else {
            return false;
        };
        if !self.env.params.zone_control {
            return false;
        }
        if self.robots[i].carrying.is_some() || self.robots[i].in_depot {
            return false;
        }
        let Some(j) = self.state.occupant(&self.env, cell) else {
            return false;
        };
        let r = &self.robots[j.0 as usize];
        let idle = r.carrying.is_none() && !matches!(r.task, Task::GotoPick(_));
        let boxed = r.task == Task::Withdraw && (r.wait > 0 || r.waited);
        if j.0 as usize == i || !idle || !boxed {
            return false;
        }
        // The first time, it withdraws as the paper's robot does; held up again by the same robot
        // for the same order, it hands the order over.
        if self.robots[i].held_up != Some((j, c)) {
            self.robots[i].held_up = Some((j, c));
            return false;
        }
        self.robots[i].held_up = None;
        self.release(i);
        self.robots[i].gave_away = Some((c, self.handlings_made()));
        self.robots[i].moves.clear();
        self.robots[i].task = Task::Idle;
        self.plan(i, Some(cell));
        // Left on its parking place with nothing to do: parked, as the trace says it (the plan
        // notes PARKED only for a robot that was not idle).
        let r = &self.robots[i];
        if r.task == Task::Idle && r.moves.is_empty() && r.is_parked(&self.env) {
            let here = self.env.graph.cell_of(r.node);
            self.note_task(i, "PARKED", Some(here), false);
        }
        true
    }

    /// Robot `i` stays where it is (`here`) with nothing to do, as a robot that gave way and stays
    /// off until the robot it gave way to has got on: `Idle`, and on a parking place parked, as
    /// the trace says it (the viewer counts a robot parked after a PARKED task, the series one on
    /// a parking place with nothing to do).
    pub(super) fn idle_in_place(&mut self, i: usize, here: Pos) {
        if self.robots[i].task != Task::Idle {
            self.robots[i].task = Task::Idle;
            if self.robots[i].is_parked(&self.env) {
                self.note_task(i, "PARKED", Some(here), false);
            }
        }
    }

    /// Picks and drops started by all robots so far: what the orders list shows of the work done.
    fn handlings_made(&self) -> u64 {
        self.robots.iter().map(|r| r.handlings()).sum()
    }

    /// The cargo robot `i` gave away and does not choose now: still free on its shelf, and no
    /// pick or drop made since. Forgets it otherwise.
    fn given_away(&mut self, i: usize) -> Option<CargoId> {
        let (c, then) = self.robots[i].gave_away?;
        let still = self.state.has_cargo(c) && {
            let cargo = self.state.cargo(c);
            cargo.taken_by.is_none() && matches!(cargo.place, Place::Shelf(_))
        };
        if still && self.handlings_made() == then {
            Some(c)
        } else {
            self.robots[i].gave_away = None;
            None
        }
    }

    /// Runs `f` with the cargo robot `i` gave away hidden from its strategy (marked taken by it
    /// for the while), so that the strategy chooses among the others.
    pub(super) fn without_given<T>(&mut self, i: usize, f: impl FnOnce(&mut World) -> T) -> T {
        let hidden = self.given_away(i);
        let rid = RobotId(i as u32);
        if let Some(c) = hidden {
            self.state.take(&self.env, c, rid);
        }
        let out = f(self);
        if let Some(c) = hidden {
            self.state.give_back(&self.env, c, rid);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use crate::config::Params;
    use crate::layout::map::parse_map;
    use crate::world::{Outcome, RunConfig, World};

    /// The jam sweep's map 709 (`....` / `|S|D` / `PP+D`), two cooperative robots: one line of
    /// track from the parking places up the alley `(2, *)`. Robot 0, going to pick from `(2,1)`,
    /// waits behind robot 1, which has nothing to do and cannot get out of its way into the alley
    /// robot 0 holds. Without the hand-over both withdraw from each other until the jam check
    /// ends the run (0 of 1 delivered); with it robot 1 takes the order and delivers it.
    #[test]
    fn the_robot_in_the_way_takes_the_order_over() {
        let layout = parse_map("m709", "test", "....\n|S|D\nPP+D\n").unwrap();
        let mut params = Params::default();
        params.set("jam_steps", "5000").unwrap();
        params.set("max_steps", "100000").unwrap();
        let cfg = RunConfig {
            layout,
            strategies: vec!["cooperative".to_string(); 2],
            seed: 1920043302342089899,
            params,
            trace: false,
            orders: Default::default(),
        };
        let mut w = World::new(&cfg).unwrap();
        assert_eq!(w.run(), Outcome::Finished);
        assert_eq!(w.state.delivered(), 1);
        assert_eq!(w.robots[1].stats.picks, 1, "robot 1 took the order over");
    }
}
