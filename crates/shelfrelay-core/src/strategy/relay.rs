//! `relay`: a strategy beyond the paper. A robot picks as `individual` does (the free cargo
//! nearest to it) and, carrying it, hands it over on the nearest empty shelf on an alley's right
//! side between its column and the cargo's destination, when there is one; else it delivers.
//! The robot that picks the cargo up next carries it further right, so every cargo travels in
//! short legs towards the destinations, each by the robot nearest to it, without any robot
//! holding an alley (see docs/model.md, "The relay strategy").
//!
//! It is the rule a learner's candidate list rewarded: in the RL environments (`shelfrelay.rl`)
//! answering candidate 0 on a pick and candidate 1 on a drop when allowed (else 0) is this
//! strategy, exactly (the same searches: [`handover_candidates`] is their drop list).

use super::individual::Individual;
use super::{Ctx, DropTarget, PickChoice, Strategy};
use crate::env::Env;
use crate::graph::planner::Planner;
use crate::graph::Node;
use crate::layout::Pos;
use crate::state::{CargoId, State};
use std::collections::HashMap;

/// Individual picks, hand-overs on the nearest shelf towards the destination.
#[derive(Debug, Clone, Copy, Default)]
pub struct Relay;

/// The shelves a robot in column `x` may hand a cargo for `dest` over onto: empty, on an alley's
/// right side strictly between `x` and the destination's column, not dropped onto from `avoid`.
pub fn handover_shelves(
    env: &Env,
    state: &State,
    x: u32,
    dest: Pos,
    avoid: Option<Pos>,
) -> Vec<Pos> {
    env.alleys
        .iter()
        .flat_map(|a| a.right.iter().copied())
        .filter(|p| p.x > x && p.x < dest.x && state.on_shelf(env, *p).is_none())
        .filter(|&p| env.layout.handling_cell(p, -1) != avoid)
        .collect()
}

/// The drop candidates of a robot on node `at` carrying a cargo for destination `to`: the
/// destination first, then up to `k - 1` of the [`handover_shelves`], nearest by path cost (ties:
/// y, then x), each as `(cell, cost)` (obstacles ignored; `u32::MAX` for an unreachable
/// destination; unreachable shelves are left out). One Dijkstra's search from `at`, stopped once
/// the destination and `k - 1` shelves are settled and every node at that distance too, or once
/// every shelf is: the same list as costing every shelf from a whole-graph distance table and
/// sorting (tested against that in the binding's `rl.rs`).
///
/// Complexity: O((V + E) log V) in the part of the graph nearer than the k-th shelf.
pub fn handover_candidates(
    planner: &mut Planner,
    env: &Env,
    state: &State,
    at: Node,
    to: u32,
    avoid: Option<Pos>,
    k: usize,
) -> Vec<(Pos, u32)> {
    let dest = env.layout.destinations()[to as usize];
    let shelves = handover_shelves(env, state, env.graph.cell_of(at).x, dest, avoid);
    // Which targets each node drops onto: index 0 the destination, i + 1 shelf i.
    let mut targets: HashMap<u32, Vec<usize>> = HashMap::new();
    for (i, p) in std::iter::once(dest)
        .chain(shelves.iter().copied())
        .enumerate()
    {
        for n in env.handling_nodes(p, -1) {
            targets.entry(n.0).or_default().push(i);
        }
    }
    let mut cost = vec![u32::MAX; shelves.len() + 1];
    let (want, mut found, mut bound) = (k.saturating_sub(1), 0usize, u32::MAX);
    planner.settle_until(
        &env.graph,
        at,
        |n, d| {
            if d > bound {
                return true;
            }
            for &i in targets.get(&n.0).map(Vec::as_slice).unwrap_or(&[]) {
                if cost[i] == u32::MAX {
                    cost[i] = d;
                    found += (i > 0) as usize;
                }
            }
            if cost[0] != u32::MAX && found == shelves.len() {
                return true;
            }
            if bound == u32::MAX && cost[0] != u32::MAX && found >= want {
                bound = d;
            }
            false
        },
        |_| false,
    );
    let mut near: Vec<(Pos, u32)> = shelves
        .iter()
        .zip(&cost[1..])
        .filter(|(_, &c)| c != u32::MAX)
        .map(|(&p, &c)| (p, c))
        .collect();
    near.sort_unstable_by_key(|&(p, c)| (c, p.y, p.x));
    let mut cands = vec![(dest, cost[0])];
    cands.extend(near.into_iter().take(want));
    cands
}

impl Strategy for Relay {
    fn name(&self) -> &'static str {
        "relay"
    }

    fn has_work(&self, ctx: &Ctx) -> bool {
        Individual.has_work(ctx)
    }

    fn choose_pick(&mut self, ctx: &mut Ctx) -> Option<PickChoice> {
        Individual.choose_pick(ctx)
    }

    fn choose_drop(&mut self, ctx: &mut Ctx, cargo: CargoId, _held: Option<usize>) -> DropTarget {
        let to = ctx.state.cargo(cargo).to;
        let cands = handover_candidates(ctx.planner, ctx.env, ctx.state, ctx.at, to, ctx.avoid, 2);
        match cands.get(1) {
            Some(&(p, _)) => DropTarget::Shelf(p),
            None => DropTarget::Destination(to),
        }
    }
}

/// What carrying a cargo from node `at` to `dest` by hand-overs costs a robot alone, estimated
/// from its first leg: one leg per column with an empty hand-over shelf on the way (the cargo
/// hops to the nearest such shelf each time), each costing the first leg's travel `h1` plus a
/// drop and a pick (`handling`), and a last leg into the destination with a drop only.
fn by_handovers(
    env: &Env,
    state: &State,
    at: Node,
    dest: Pos,
    avoid: Option<Pos>,
    h1: u64,
    handling: u64,
) -> u64 {
    let mut cols: Vec<u32> = handover_shelves(env, state, env.graph.cell_of(at).x, dest, avoid)
        .iter()
        .map(|p| p.x)
        .collect();
    cols.sort_unstable();
    cols.dedup();
    cols.len() as u64 * (h1 + handling) + h1 + handling / 2
}

/// The nearest hand-over shelf when handing over there costs the team less travel than
/// delivering, by the robot's own path costs (obstacles ignored): hand over when
/// `to the shelf + from the shelf to the destination + one more drop and pick + from the shelf to
/// the nearest other free cargo` is less than `to the destination + from the destination to the
/// nearest free cargo`. The first sum is what the cargo and this robot's next trip cost with the
/// hand-over, the second without it. `alone`: no other robot will take the next leg, so the robot
/// must come back for the cargo it left: the trip between the shelf and its next cargo counts
/// twice, and handing the cargo on from shelf to shelf all the way ([`by_handovers`]) must also
/// cost less than the second sum. `None`: deliver.
pub fn handover_if_it_pays(ctx: &mut Ctx, to: u32, alone: bool) -> Option<Pos> {
    let (env, state) = (ctx.env, ctx.state);
    let cands = handover_candidates(ctx.planner, env, state, ctx.at, to, ctx.avoid, 2);
    let (shelf, h1) = *cands.get(1)?;
    let direct = cands[0].1;
    if direct == u32::MAX {
        return Some(shelf);
    }
    let dest = env.layout.destinations()[to as usize];
    let dest_nodes = env.handling_nodes(dest, -1);
    let at_dest = |n: Node| dest_nodes.contains(&n);
    let free_pick = |n: Node| {
        env.pick_shelf(n)
            .is_some_and(|p| state.free_cargo_on(env, p).is_some())
    };
    let mut cheapest = |starts: Vec<Node>, goal: &dyn Fn(Node) -> bool| -> u64 {
        starts
            .into_iter()
            .filter_map(|s| ctx.planner.first_goal(&env.graph, s, goal, |_| false))
            .map(|(_, d)| d as u64)
            .min()
            .unwrap_or(0)
    };
    let h2 = cheapest(env.pick_nodes(shelf), &at_dest);
    let next_after_handover = cheapest(env.handling_nodes(shelf, -1), &free_pick);
    let next_after_delivery = cheapest(dest_nodes.clone(), &free_pick);
    let handling = 2 * env.params.weights.handling() as u64;
    let with = h1 as u64 + h2 + handling + next_after_handover * (1 + alone as u64);
    let without = direct as u64 + next_after_delivery;
    if alone && by_handovers(env, state, ctx.at, dest, ctx.avoid, h1 as u64, handling) >= without {
        // Alone, every leg is this robot's: handing the cargo on from shelf to shelf must cost
        // less than carrying it straight there and coming back.
        return None;
    }
    (with < without).then_some(shelf)
}
