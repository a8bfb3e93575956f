//! Release control (beyond the paper; docs/model.md, "Crowds that never gridlock"). A robot
//! that has not picked or dropped since it last parked (it starts out from parking, or has only
//! given way) takes an order only while fewer robots than the warehouse has destinations (the
//! places where a loaded robot's task can end) are at work: robots that picked or dropped since
//! they last parked, or carry, or have taken an order. A robot at work takes its next order as
//! before, until it parks. With more robots at work, the loaded robots that cannot be at a drop
//! place wait for one around the destinations' alley and wall in the robots that have dropped
//! (two-way `large-50x50` with 100 individual robots: 90 of 100 loaded around the alley at step
//! 150,000; `large-100x50` with 200: 188 of 200). The release rule of AGV systems and CONWIP
//! lines: the work in progress is capped, the rest of the fleet waits parked, out of the way.
//! Read from what a robot sees (the robots out of the parking places, the orders list); no
//! message between robots. Not on layouts with a one-way track, whose crowds finish without it
//! (their flow and the one-way drop rule of `one_way.rs`), and where it made 200 robots on
//! one-way `large-100x50` end in a jam of the parking phase.

use super::World;
use crate::graph::Node;
use crate::layout::Pos;
use crate::state::RobotId;
use crate::strategy::{Ctx, PickChoice};

/// The robots at work as counted at the start of a step, plus those released in it.
#[derive(Debug, Clone, Default)]
pub(super) struct Release {
    t: u64,
    at_work: usize,
}

impl World {
    /// Whether robot `i` may take a new order under release control (always with
    /// `zone_control = off`, on a layout with a one-way track, and when the fleet is no larger
    /// than the destinations, where the cap cannot bind): it is at work already, or fewer robots
    /// than destinations are.
    pub(super) fn released(&mut self, i: usize) -> bool {
        let cap = self.env.layout.destinations().len();
        let skip = !self.env.params.zone_control || self.env.layout.is_one_way();
        if skip || self.robots[i].worked || self.robots.len() <= cap {
            return true;
        }
        let t = self.state.t;
        if self.release.t != t || t == 0 {
            self.release.t = t;
            self.release.at_work = self
                .robots
                .iter()
                .filter(|r| {
                    r.worked || r.carrying.is_some() || matches!(r.task, super::Task::GotoPick(_))
                })
                .count();
        }
        self.release.at_work < cap
    }

    /// The strategy's choice of an order for robot `i` on `at` (`avoid`: the cell it found
    /// blocked), if release control lets it take one and its strategy sees work.
    pub(super) fn choose_released(
        &mut self,
        i: usize,
        at: Node,
        avoid: Option<Pos>,
    ) -> Option<PickChoice> {
        if !self.released(i) {
            return None;
        }
        // Not at work before (no order taken, nothing picked or dropped since it parked): taking
        // an order, it is at work for the rest of the step.
        let new =
            !self.robots[i].worked && !matches!(self.robots[i].task, super::Task::GotoPick(_));
        let mut ctx = Ctx {
            env: &self.env,
            state: &self.state,
            planner: &mut self.planner,
            robot: RobotId(i as u32),
            at,
            avoid,
            waits: self.robots[i].stats.waits,
        };
        if !self.strategies[i].has_work(&ctx) {
            return None;
        }
        let choice = self.strategies[i].choose_pick(&mut ctx);
        if choice.is_some() && new {
            self.release.at_work += 1;
        }
        choice
    }
}

#[cfg(test)]
mod tests {
    use crate::config::Params;
    use crate::layout::named;
    use crate::world::{RunConfig, Task, World};

    fn at_work_after_steps(zone_control: &str, robots: usize, steps: u64) -> usize {
        let mut params = Params::default();
        params.set("zone_control", zone_control).unwrap();
        let cfg = RunConfig {
            layout: named::get("large-20x20").unwrap(),
            strategies: vec!["individual".to_string(); robots],
            seed: 1,
            params,
            trace: false,
            orders: Default::default(),
        };
        let mut w = World::new(&cfg).unwrap();
        for _ in 0..steps {
            w.step();
        }
        w.robots
            .iter()
            .filter(|r| r.worked || r.carrying.is_some() || matches!(r.task, Task::GotoPick(_)))
            .count()
    }

    /// large-20x20 has 20 destinations: of 40 robots, 20 leave parking for an order and the
    /// rest wait parked; without the rule (zone_control = off) more do.
    #[test]
    fn no_more_robots_than_destinations_are_at_work() {
        assert_eq!(at_work_after_steps("on", 40, 1), 20);
        assert_eq!(at_work_after_steps("on", 40, 2000), 20);
        assert!(at_work_after_steps("off", 40, 2000) > 20);
    }
}
