//! `adaptive`: the strategy the paper's conclusion asks for. A robot switches between a relay mode
//! (individual picks, hand-overs) and the cooperative strategy on the basis of what it observes
//! itself: the robots it sees on the tracks (the occupied tracks, `EMPTY(T)`). No communication,
//! no central planner.
//!
//! > "Future work should investigate whether it is possible to enhance the logic of a robot in
//! > such a way, that changes in strategies are made only on the basis of observations the robot
//! > can make (frequency of collisions for example). Such a robot could switch between the
//! > individual and cooperative strategies automatically, adapting to the current conditions."
//!
//! A robot starts in relay mode: it picks as `individual` does and hands cargo over as `relay`
//! does when it sees another robot at work (off its parking place) that may take the next leg;
//! alone, only when its own path costs say the hand-over saves travel ([`handover_if_it_pays`]:
//! it must come back for the cargo it left, and carrying the cargo on from shelf to shelf all the
//! way must cost less than delivering it and coming back). At each task it looks at the tracks: when it sees
//! as many robots as the layout has alleys a brigade robot can hold (alleys with shelves on their
//! left), the brigade is fully staffed and the robot turns cooperative ("if the increasing number
//! of robots causes congestion and collisions, it is better to use the cooperative strategy");
//! nearest-cargo robots would crowd the alleys. In cooperative mode a robot that finds no alley
//! free returns to parking and is asked again only when an alley opens, as a cooperative robot.
//! Its waits (the collisions it observed, the paper's example) are not used: turning cooperative
//! on them made it slower than relay (docs/model.md); the parameters of that rule (`adapt_window`,
//! `adapt_up`, `adapt_down`) are retired.

use super::cooperative::Cooperative;
use super::individual::Individual;
use super::relay::{handover_candidates, handover_if_it_pays};
use super::{Ctx, DropTarget, PickChoice, Strategy};
use crate::layout::Pos;
use crate::state::{CargoId, RobotId};

/// The mode an adaptive robot is in: `Individual` picks as `individual` and hands over as
/// described in the module's doc (relay mode), `Cooperative` is Algorithm 2.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    Individual,
    Cooperative,
}

/// The robots robot `ctx.robot` sees on the tracks, itself included, parked or not (in the depot
/// they are not seen). Stops counting at `enough`.
fn robots_seen(ctx: &Ctx, enough: usize) -> usize {
    let (env, l) = (ctx.env, &ctx.env.layout);
    let mut seen: Vec<RobotId> = vec![ctx.robot];
    for y in 0..l.height() {
        for x in 0..l.width() {
            if let Some(r) = ctx.state.occupant(env, Pos::new(x, y)) {
                if !seen.contains(&r) {
                    seen.push(r);
                    if seen.len() >= enough {
                        return seen.len();
                    }
                }
            }
        }
    }
    seen.len()
}

/// Other robots at work that robot `me` sees: on a track that is not a parking place (the
/// occupied tracks are what every robot observes, `EMPTY(T)`). Stops counting at `enough`.
fn others_at_work(ctx: &Ctx, me: RobotId, enough: usize) -> usize {
    let (env, l) = (ctx.env, &ctx.env.layout);
    let mut seen: Vec<RobotId> = Vec::new();
    for y in 0..l.height() {
        for x in 0..l.width() {
            let p = Pos::new(x, y);
            if let Some(r) = ctx.state.occupant(env, p) {
                if r != me && !env.is_parking(p) && !seen.contains(&r) {
                    seen.push(r);
                    if seen.len() >= enough {
                        return seen.len();
                    }
                }
            }
        }
    }
    seen.len()
}

/// The alleys a cooperative robot can hold: those with shelves on their left (its cargo comes
/// from there).
fn brigade_alleys(ctx: &Ctx) -> usize {
    ctx.env.alleys.iter().filter(|a| !a.left.is_empty()).count()
}

/// The adaptive strategy's per-robot state: its mode and its cooperative half's alley.
#[derive(Debug, Clone)]
pub struct Adaptive {
    mode: Mode,
    /// The mode the carried cargo was picked in (its drop follows that mode).
    picked_as: Mode,
    individual: Individual,
    cooperative: Cooperative,
}

impl Default for Adaptive {
    fn default() -> Self {
        Adaptive {
            mode: Mode::Individual,
            picked_as: Mode::Individual,
            individual: Individual,
            cooperative: Cooperative::default(),
        }
    }
}

impl Adaptive {
    /// The current mode.
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// Looks at the tracks and chooses the mode: cooperative when the brigade is fully staffed.
    fn observe(&mut self, ctx: &Ctx) {
        // As many robots as the brigade has alleys to hold (every robot is seen, parked ones too):
        // the brigade is fully staffed, so no robot waits in a held alley for cargo that is not
        // there yet, while nearest-cargo robots crowd the alleys (40 on `large-20x20` gridlock).
        // One alley makes no brigade (nothing to hand on): there every robot works as relay.
        let alleys = brigade_alleys(ctx);
        self.mode = if alleys >= 2 && robots_seen(ctx, alleys) >= alleys {
            Mode::Cooperative
        } else {
            Mode::Individual
        };
    }
}

impl Strategy for Adaptive {
    fn name(&self) -> &'static str {
        "adaptive"
    }

    fn has_work(&self, ctx: &Ctx) -> bool {
        // A cooperative robot is asked only when it could take an alley (as a cooperative robot
        // is): asked every step, a robot returning to parking would plan its way again each step.
        if self.mode == Mode::Cooperative {
            return self.cooperative.has_work(ctx);
        }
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
        if self.picked_as == Mode::Cooperative {
            return self.cooperative.choose_drop(ctx, cargo, held);
        }
        let to = ctx.state.cargo(cargo).to;
        // Another robot at work may take the next leg: hand over as relay does. Alone, the robot
        // must come back for what it leaves: only where its path costs say it saves travel.
        let shelf = if others_at_work(ctx, ctx.robot, 1) >= 1 {
            handover_candidates(ctx.planner, ctx.env, ctx.state, ctx.at, to, ctx.avoid, 2)
                .get(1)
                .map(|&(p, _)| p)
        } else {
            handover_if_it_pays(ctx, to, true)
        };
        match shelf {
            Some(p) => DropTarget::Shelf(p),
            None => DropTarget::Destination(to),
        }
    }
}
