//! `individual` (Algorithm 1 of the paper): take the cargo closest to the robot that no other robot
//! has taken, and deliver it straight to its destination.

use super::{Ctx, DropTarget, PickChoice, Strategy};
use crate::graph::planner::NEAREST_ASTAR_MAX_GOALS;
use crate::graph::Node;
use crate::state::{CargoId, Place};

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
        // measured along the weighted graph, as the robot would drive (ties: the smallest node
        // id, as Dijkstra's search settles them). With few free cargo left, A* towards each of
        // them; with many, A* towards their pick cells.
        let (env, state) = (ctx.env, ctx.state);
        let blocked = super::avoids(env, state, ctx.robot, ctx.avoid);
        let (goal, _) = if state.free_on_shelves() * 2 <= NEAREST_ASTAR_MAX_GOALS {
            let mut goals: Vec<Node> = Vec::with_capacity(2 * state.free_on_shelves());
            for &c in state.free_cargo() {
                if let Place::Shelf(p) = state.cargo(c).place {
                    goals.extend_from_slice(env.pick_nodes_of(p));
                }
            }
            ctx.planner.nearest(&env.graph, ctx.at, &goals, blocked)?
        } else {
            // Many: A* whose heuristic is the distance to the pick cells of the cargo on shelves (a
            // superset of the free ones that changes only when a cargo leaves or reaches a shelf).
            ctx.planner.nearest_in_cells(
                &env.graph,
                ctx.at,
                state.shelf_pick_cells(),
                |n| {
                    env.pick_shelf(n)
                        .is_some_and(|p| state.free_cargo_on(env, p).is_some())
                },
                blocked,
            )?
        };
        let shelf = env.pick_shelf(goal)?;
        let cargo = state.free_cargo_on(env, shelf)?;
        Some(PickChoice { cargo, hold: None })
    }

    fn choose_drop(&mut self, ctx: &mut Ctx, cargo: CargoId, _held: Option<usize>) -> DropTarget {
        DropTarget::Destination(ctx.state.cargo(cargo).to)
    }
}
