//! `cooperative` (Algorithm 2 of the paper), a bucket brigade: a robot holds one alley, shifts
//! cargo from the shelves on its left to the nearest empty shelf on its right, where the robot of
//! the next alley picks it up; the right-most alley delivers into the destinations.

use super::{Ctx, DropTarget, PickChoice, Strategy};
use crate::state::CargoId;

/// Algorithm 2. Its state is the alley the robot last held (`coop_hold = "alley"` keeps it).
#[derive(Debug, Clone, Copy, Default)]
pub struct Cooperative {
    alley: Option<usize>,
}

impl Cooperative {
    /// "Find alley xa with max(Σ ON_SHELF(C*, S(xa-1, *)) - Σ ON_SHELF(C*, S(xa+1, *)))" among the
    /// alleys no other robot holds and with a cargo left to pick; ties go to the left-most alley.
    ///
    /// Complexity: O(alleys), from the per-alley counters of [`State::alley_counts`](crate::state::State::alley_counts).
    fn best_alley(ctx: &Ctx) -> Option<usize> {
        let mut best: Option<(i64, usize)> = None;
        for i in 0..ctx.env.alleys.len() {
            if ctx.state.alley_holder(i).is_some_and(|r| r != ctx.robot) {
                continue;
            }
            let (left, right, free_left) = ctx.state.alley_counts(i);
            if free_left == 0 {
                continue;
            }
            let score = left as i64 - right as i64;
            if best.is_none_or(|(s, _)| score > s) {
                best = Some((score, i));
            }
        }
        best.map(|(_, i)| i)
    }
}

impl Strategy for Cooperative {
    fn name(&self) -> &'static str {
        "cooperative"
    }

    fn has_work(&self, ctx: &Ctx) -> bool {
        // `best_alley(ctx).is_some()` in O(1): an open alley (free cargo on its left, no holder),
        // or the alley this robot holds with free cargo on its left. Called every step for idle
        // robots.
        ctx.state.free_on_shelves() > 0
            && (ctx.state.open_alleys() > 0
                || ctx.state.held_by(ctx.robot).is_some_and(|a| {
                    ctx.state.alley_holder(a) == Some(ctx.robot) && ctx.state.alley_counts(a).2 > 0
                }))
    }

    fn choose_pick(&mut self, ctx: &mut Ctx) -> Option<PickChoice> {
        if ctx.state.free_on_shelves() == 0 {
            return None;
        }
        // `coop_hold = "alley"`: "a robot with cooperative strategy heads to one alley and shift
        // cargo from left to right": it keeps its alley while cargo is left to pick there.
        let keep = self.alley.filter(|&a| {
            ctx.env.params.coop_hold_alley
                && ctx.state.alley_holder(a).is_none_or(|r| r == ctx.robot)
                && ctx.state.alley_counts(a).2 > 0
        });
        let a = match keep {
            Some(a) => a,
            None => Cooperative::best_alley(ctx)?,
        };
        self.alley = Some(a);
        let alley = &ctx.env.alleys[a];
        // "Find m that indicates first Cm with xCm = xa - 1": shelves are listed top to bottom,
        // or the nearest one to the robot when `coop_pick = "nearest"`.
        let y = ctx.env.graph.cell_of(ctx.at).y as i64;
        let free = alley
            .left
            .iter()
            .filter_map(|&p| ctx.state.free_cargo_on(ctx.env, p).map(|c| (p, c)));
        let cargo = if ctx.env.params.coop_pick_nearest {
            free.min_by_key(|(p, _)| ((p.y as i64 - y).abs(), p.y))
                .map(|(_, c)| c)
        } else {
            free.map(|(_, c)| c).next()
        }?;
        Some(PickChoice {
            cargo,
            hold: Some(a),
        })
    }

    fn stay(&self, ctx: &Ctx) -> Option<usize> {
        // The bucket brigade waits for the bucket: with `coop_hold = "alley"`, a robot whose
        // alley has nothing to pick keeps it while cargo on shelves further left may still be
        // handed on to its left shelves. (Cargo on robots does not count: a robot carrying the
        // last cargo may need the waiting robot's cell to pass.)
        let a = self.alley?;
        (ctx.env.params.coop_hold_alley
            && ctx.state.alley_holder(a).is_none_or(|r| r == ctx.robot)
            && ctx.state.cargo_upstream_of(ctx.env.alleys[a].x))
        .then_some(a)
    }

    fn choose_drop(&mut self, ctx: &mut Ctx, cargo: CargoId, held: Option<usize>) -> DropTarget {
        let to = ctx.state.cargo(cargo).to;
        let dest = ctx.env.layout.destinations()[to as usize];
        let y = ctx.env.graph.cell_of(ctx.at).y as i64;
        let start = held.unwrap_or(0);
        // TRY_DROP_RIGHT from the held alley; "if TRY_DROP_RIGHT failed then repeat with
        // xa = xa + 2": the next alley to the right, until the alley beside the cargo's destination.
        for alley in &ctx.env.alleys[start..] {
            if alley.dests.contains(&to) {
                return DropTarget::Destination(to);
            }
            if alley.x + 1 >= dest.x {
                break;
            }
            let empty = alley
                .right
                .iter()
                .filter(|&&p| {
                    ctx.state.on_shelf(ctx.env, p).is_none()
                        && ctx.env.layout.handling_cell(p, -1) != ctx.avoid
                })
                .min_by_key(|p| ((p.y as i64 - y).abs(), p.y));
            if let Some(&p) = empty {
                return DropTarget::Shelf(p);
            }
        }
        // "In case of every shelve occupied, it moves to the most right alley with a drop zone."
        DropTarget::Destination(to)
    }
}
