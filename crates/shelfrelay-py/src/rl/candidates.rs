//! The candidate lists of a dispatched decision: the free cargo nearest to the robot (a pick) and
//! the destination with the nearest hand-over shelves (a drop), each by one bounded search.

use shelfrelay_core as core;

use core::env::Env;
use core::graph::planner::Planner;
use core::graph::Node;
use core::layout::Pos;
use core::state::{CargoId, Place, State};
use core::strategy::relay::handover_candidates;

/// A candidate: its cell, its cargo's destination cell, its path cost.
#[derive(Clone, Copy)]
pub(super) struct Candidate {
    pub(super) cell: Pos,
    pub(super) dest: Pos,
    pub(super) cost: u32,
}

/// The pick candidates from node `at`: `first` and then the other free cargo nearest by path cost
/// (ties: the smaller cargo id), `k` at most, each with its cost (the cheapest of its pick nodes,
/// obstacles ignored). One Dijkstra's search from `at`, stopped once `first` and `k - 1` others
/// are settled and every node at that last distance too (so a tie at the bound is sorted by id as
/// a whole-graph search would), or once every free cargo is found: the same list as sorting every
/// free cargo by its cost (tested against that), but it searches only the part of the graph nearer
/// than the k-th cargo.
pub(super) fn nearest_free(
    planner: &mut Planner,
    env: &Env,
    state: &State,
    at: Node,
    first: CargoId,
    k: usize,
) -> Vec<(u32, CargoId)> {
    let want = k - 1;
    let free = state.free_on_shelves();
    let mut first_cost = u32::MAX;
    let mut others: Vec<(u32, CargoId)> = Vec::with_capacity(k + 4);
    let mut bound = u32::MAX;
    planner.settle_until(
        &env.graph,
        at,
        |n, d| {
            if d > bound {
                return true;
            }
            if let Some(c) = env.pick_shelf(n).and_then(|p| state.free_cargo_on(env, p)) {
                if c == first {
                    first_cost = first_cost.min(d);
                } else if !others.iter().any(|&(_, o)| o == c) {
                    others.push((d, c));
                }
            }
            if first_cost != u32::MAX && others.len() + 1 >= free {
                // Every free cargo is found: no later node can change the list.
                return true;
            }
            if bound == u32::MAX && first_cost != u32::MAX && others.len() >= want {
                bound = d;
            }
            false
        },
        |_| false,
    );
    others.sort_unstable_by_key(|&(cost, c)| (cost, c.0));
    let mut chosen = vec![(first_cost, first)];
    chosen.extend(others.into_iter().take(want));
    chosen
}

/// The drop candidates of a robot on node `at` carrying a cargo for destination `to`: the
/// destination first, then up to `k - 1` empty shelves on alleys' right sides between the robot
/// and the destination, nearest by path cost: the core's
/// [`handover_candidates`](core::strategy::relay::handover_candidates), the list the built-in
/// `relay` strategy takes its second entry from.
pub(super) fn drop_candidates(
    planner: &mut Planner,
    env: &Env,
    state: &State,
    at: Node,
    to: u32,
    avoid: Option<Pos>,
    k: usize,
) -> Vec<Candidate> {
    let dest = env.layout.destinations()[to as usize];
    handover_candidates(planner, env, state, at, to, avoid, k)
        .into_iter()
        .map(|(cell, cost)| Candidate { cell, dest, cost })
        .collect()
}

/// The shelf a cargo lies on, if it lies on one.
pub(super) fn shelf_of(state: &State, c: CargoId) -> Option<Pos> {
    match state.cargo(c).place {
        Place::Shelf(p) => Some(p),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use shelfrelay_core::strategy::relay::handover_shelves;

    /// The cheapest of `nodes` in the distance table (`u32::MAX`: none reachable).
    fn cheapest(dist: &[u32], nodes: &[Node]) -> u32 {
        nodes
            .iter()
            .map(|n| dist[n.0 as usize])
            .min()
            .unwrap_or(u32::MAX)
    }

    /// The reference: every shelf's cost from a whole-graph distance table, sorted.
    fn drop_candidates_full(
        planner: &mut Planner,
        env: &Env,
        state: &State,
        at: Node,
        to: u32,
        avoid: Option<Pos>,
        k: usize,
    ) -> Vec<(Pos, u32)> {
        let dest = env.layout.destinations()[to as usize];
        let x = env.graph.cell_of(at).x;
        let dist = planner.distances(&env.graph, at);
        let mut cands = vec![(dest, cheapest(&dist, &env.handling_nodes(dest, -1)))];
        let mut shelves: Vec<(Pos, u32)> = handover_shelves(env, state, x, dest, avoid)
            .into_iter()
            .map(|p| (p, cheapest(&dist, &env.handling_nodes(p, -1))))
            .filter(|&(_, c)| c != u32::MAX)
            .collect();
        shelves.sort_unstable_by_key(|&(p, c)| (c, p.y, p.x));
        cands.extend(shelves.into_iter().take(k - 1));
        cands
    }

    /// Runs `strategy` robots on each `(layout, robots)` with `seed` for `steps` steps and, every
    /// `every` steps, calls `check(world, planner, node, what)` for every `stride`-th node (`what`
    /// names the place for a failure's message). Returns how many nodes were checked.
    fn at_sampled_nodes(
        runs: &[(&str, usize)],
        strategy: &str,
        seed: u64,
        (steps, every, stride): (u32, u32, usize),
        mut check: impl FnMut(&core::world::World, &mut Planner, Node, &str),
    ) -> usize {
        let mut checked = 0;
        for &(name, robots) in runs {
            let cfg = core::world::RunConfig {
                layout: core::layout::named::get(name).unwrap(),
                strategies: vec![strategy.to_string(); robots],
                seed,
                params: core::config::Params::default(),
                trace: false,
                orders: Default::default(),
            };
            let mut w = core::world::World::new(&cfg).unwrap();
            let mut p = Planner::new(w.env.graph.node_slots());
            let slots = w.env.graph.node_slots();
            for step in 0..steps {
                if step % every == 0 {
                    for i in (0..slots).step_by(stride) {
                        let at = Node(i as u32);
                        if w.env.graph.is_node(at) {
                            check(&w, &mut p, at, &format!("{name} step {step} node {i}"));
                            checked += 1;
                        }
                    }
                }
                w.step();
            }
        }
        checked
    }

    #[test]
    fn bounded_drop_candidates_equal_the_whole_graph_sort() {
        let runs = [("paper-1", 4), ("paper-2", 5), ("large-20x20", 20)];
        let checked = at_sampled_nodes(&runs, "cooperative", 5, (600, 60, 37), |w, p, at, what| {
            let here = w.env.graph.cell_of(at);
            let beside = Pos::new(here.x + 1, here.y);
            for to in 0..w.env.layout.destinations().len() as u32 {
                for avoid in [None, Some(beside)] {
                    for k in [1, 2, 4, 9] {
                        let got = drop_candidates(p, &w.env, &w.state, at, to, avoid, k);
                        let got: Vec<(Pos, u32)> = got.iter().map(|c| (c.cell, c.cost)).collect();
                        let want = drop_candidates_full(p, &w.env, &w.state, at, to, avoid, k);
                        assert_eq!(got, want, "{what} to {to} k {k}");
                    }
                }
            }
        });
        assert!(checked > 100, "{checked}");
    }

    /// The reference: every free cargo's cost from a whole-graph distance table, sorted.
    fn nearest_free_full(
        planner: &mut Planner,
        env: &Env,
        state: &State,
        at: Node,
        first: CargoId,
        k: usize,
    ) -> Vec<(u32, CargoId)> {
        let dist = planner.distances(&env.graph, at);
        let cost = |c: CargoId| cheapest(&dist, &env.pick_nodes(shelf_of(state, c).unwrap()));
        let mut others: Vec<(u32, CargoId)> = state
            .free_cargo()
            .iter()
            .filter(|&&c| c != first && shelf_of(state, c).is_some())
            .map(|&c| (cost(c), c))
            .filter(|&(d, _)| d != u32::MAX)
            .collect();
        others.sort_unstable_by_key(|&(d, c)| (d, c.0));
        let mut chosen = vec![(cost(first), first)];
        chosen.extend(others.into_iter().take(k - 1));
        chosen
    }

    #[test]
    fn bounded_candidates_equal_the_whole_graph_sort() {
        let runs = [("paper-1", 4), ("large-20x20", 20)];
        let checked = at_sampled_nodes(&runs, "individual", 3, (400, 40, 41), |w, p, at, what| {
            // `first`: as individual's choice could be any free cargo; take a far one too, so
            // the bound must reach past the k nearest.
            let free = w.state.free_cargo();
            for first in [free.first(), free.last()].into_iter().flatten().copied() {
                for k in [1, 2, 4, 9] {
                    let got = nearest_free(p, &w.env, &w.state, at, first, k);
                    let want = nearest_free_full(p, &w.env, &w.state, at, first, k);
                    assert_eq!(got, want, "{what} k {k}");
                }
            }
        });
        assert!(checked > 100, "{checked}");
    }
}
