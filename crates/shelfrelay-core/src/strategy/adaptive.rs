//! `adaptive`: the strategy the paper's conclusion asks for. A robot switches between the
//! individual and the cooperative strategy on the basis of what it observes itself: how often its
//! way was blocked (its waits) over its last few tasks. No communication, no central planner.
//!
//! > "Future work should investigate whether it is possible to enhance the logic of a robot in
//! > such a way, that changes in strategies are made only on the basis of observations the robot
//! > can make (frequency of collisions for example). Such a robot could switch between the
//! > individual and cooperative strategies automatically, adapting to the current conditions."
//!
//! A robot starts individual (few robots: "it is better to use the individual strategy"). After
//! each pick decision it counts the waits of its last `adapt_window` tasks: at `adapt_up` or more
//! it turns cooperative ("if the increasing number of robots causes congestion and collisions, it
//! is better to use the cooperative strategy"), at `adapt_down` or fewer it turns individual
//! again. In cooperative mode a robot that finds no alley free returns to parking, as a
//! cooperative robot does (taking the nearest cargo instead crowded large fleets: README).

use super::cooperative::Cooperative;
use super::individual::Individual;
use super::{Ctx, DropTarget, PickChoice, Strategy};
use crate::state::CargoId;
use std::collections::VecDeque;

/// The mode an adaptive robot is in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    Individual,
    Cooperative,
}

/// The adaptive strategy's per-robot state: its mode and the waits of its last tasks.
#[derive(Debug, Clone)]
pub struct Adaptive {
    mode: Mode,
    /// The mode the carried cargo was picked in (its drop follows that mode).
    picked_as: Mode,
    individual: Individual,
    cooperative: Cooperative,
    waits_seen: u64,
    window: VecDeque<u64>,
}

impl Default for Adaptive {
    fn default() -> Self {
        Adaptive {
            mode: Mode::Individual,
            picked_as: Mode::Individual,
            individual: Individual,
            cooperative: Cooperative::default(),
            waits_seen: 0,
            window: VecDeque::new(),
        }
    }
}

impl Adaptive {
    /// The current mode.
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// Records the waits since the last decision and switches mode if the window says so.
    fn observe(&mut self, ctx: &Ctx) {
        let p = &ctx.env.params;
        let new = ctx.waits.saturating_sub(self.waits_seen);
        self.waits_seen = ctx.waits;
        self.window.push_back(new);
        while self.window.len() > p.adapt_window as usize {
            self.window.pop_front();
        }
        let recent: u64 = self.window.iter().sum();
        self.mode = match self.mode {
            Mode::Individual if recent >= p.adapt_up as u64 => Mode::Cooperative,
            Mode::Cooperative if recent <= p.adapt_down as u64 => Mode::Individual,
            m => m,
        };
    }
}

impl Strategy for Adaptive {
    fn name(&self) -> &'static str {
        "adaptive"
    }

    fn has_work(&self, ctx: &Ctx) -> bool {
        self.individual.has_work(ctx)
    }

    fn choose_pick(&mut self, ctx: &mut Ctx) -> Option<PickChoice> {
        // A replan after a blocked move is the same task: observe once per task.
        if ctx.avoid.is_none() {
            self.observe(ctx);
        }
        let choice = match self.mode {
            Mode::Cooperative => self
                .cooperative
                .choose_pick(ctx)
                .map(|c| (c, Mode::Cooperative)),
            Mode::Individual => None,
        };
        let (choice, mode) = match (choice, self.mode) {
            (Some(c), _) => c,
            (None, Mode::Cooperative) => return None,
            (None, Mode::Individual) => (self.individual.choose_pick(ctx)?, Mode::Individual),
        };
        self.picked_as = mode;
        Some(choice)
    }

    fn stay(&self, ctx: &Ctx) -> Option<usize> {
        match self.mode {
            Mode::Cooperative => self.cooperative.stay(ctx),
            Mode::Individual => None,
        }
    }

    fn choose_drop(&mut self, ctx: &mut Ctx, cargo: CargoId, held: Option<usize>) -> DropTarget {
        match self.picked_as {
            Mode::Cooperative => self.cooperative.choose_drop(ctx, cargo, held),
            Mode::Individual => self.individual.choose_drop(ctx, cargo, held),
        }
    }
}
