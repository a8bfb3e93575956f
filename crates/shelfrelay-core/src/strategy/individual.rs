//! `individual` (Algorithm 1 of the paper): take the cargo closest to the robot that no other robot
//! has taken, and deliver it straight to its destination.

use super::{Ctx, DropTarget, PickChoice, Strategy};
use crate::world::CargoId;

/// Algorithm 1: "For given n find m that indicates Cm closest to Rn", then `GOTO_PICK` and
/// `GOTO_DROP` to the cargo's own destination.
#[derive(Debug, Clone, Copy, Default)]
pub struct Individual;

impl Strategy for Individual {
    fn name(&self) -> &'static str {
        "individual"
    }

    fn has_work(&self, ctx: &Ctx) -> bool {
        ctx.state.free_on_shelves() > 0
    }

    fn choose_pick(&mut self, ctx: &mut Ctx) -> Option<PickChoice> {
        if ctx.state.free_on_shelves() == 0 {
            return None;
        }
        // One search from the robot to the nearest handling node of a free cargo: "closest" is
        // measured along the weighted graph, as the robot would drive.
        let (env, state) = (ctx.env, ctx.state);
        let avoid = ctx.avoid;
        let path = ctx.planner.shortest_path(
            &env.graph,
            ctx.at,
            |n| env.pick_shelf(n).is_some_and(|p| state.free_cargo_on(env, p).is_some()),
            |c| Some(c) == avoid,
        )?;
        let goal = *path.nodes.last()?;
        let shelf = env.pick_shelf(goal)?;
        let cargo = state.free_cargo_on(env, shelf)?;
        Some(PickChoice { cargo, hold: None })
    }

    fn choose_drop(&mut self, ctx: &mut Ctx, cargo: CargoId, _held: Option<usize>) -> DropTarget {
        DropTarget::Destination(ctx.state.cargo(cargo).to)
    }
}
